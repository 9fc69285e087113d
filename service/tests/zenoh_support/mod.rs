//! Helpers of the Zenoh tests: a standing `coman23`, a fake sim, raw queries.
#![allow(dead_code)]

use std::time::{Duration, Instant};

use nalgebra::DVector;
use pfc_dynamics::{kinematics_for_control, update_frame_placement, Data, Model};
use pfc_proto::messages::*;
use pfc_proto::ContactWrench;
use zenoh::handlers::FifoChannelHandler;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::Sample;

/// `coman23` standing still: neutral joints, the base at the height that puts the soles at
/// z = 0, and each sole measuring half the weight.
pub fn standing(model: &Model) -> (Vec<f64>, Vec<f64>, Vec<ContactWrench>) {
    let mut q = model.neutral();
    let v = DVector::zeros(model.nv);
    let mut data = Data::new(model);
    kinematics_for_control(model, &mut data, &q, &v);
    let sole = model.frame_id("l_sole").expect("coman23 has l_sole");
    let z = update_frame_placement(model, &mut data, sole).translation.z;
    q[2] = -z;
    let half = model.total_mass() * 9.81 / 2.0;
    let w = |name: &str| ContactWrench {
        name: name.into(),
        force: [0.0, 0.0, half],
        moment: [0.0; 3],
    };
    (
        q.iter().copied().collect(),
        v.iter().copied().collect(),
        vec![w("l_foot"), w("r_foot")],
    )
}

/// Peer-mode configuration with explicit tcp endpoints and multicast scouting off.
pub fn peer(listen: &[String], connect: &[String]) -> zenoh::Config {
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", "\"peer\"").unwrap();
    c.insert_json5("scouting/multicast/enabled", "false")
        .unwrap();
    c.insert_json5("listen/endpoints", &serde_json::to_string(listen).unwrap())
        .unwrap();
    c.insert_json5(
        "connect/endpoints",
        &serde_json::to_string(connect).unwrap(),
    )
    .unwrap();
    c
}

/// `tcp/127.0.0.1:<port>`.
pub fn ep(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

/// A sim played by the test: publishes states, receives torques.
pub struct FakeSim {
    pub session: zenoh::Session,
    pub state: Publisher<'static>,
    pub torque: Subscriber<FifoChannelHandler<Sample>>,
    pub prefix: String,
}

impl FakeSim {
    /// Connects to `connect` and waits until the service's liveliness token is visible.
    pub async fn connect(prefix: &str, connect: &str) -> Self {
        let session = zenoh::open(peer(&[], &[connect.to_string()]))
            .await
            .unwrap();
        wait_alive(&session, &format!("{prefix}/alive/service")).await;
        let state = session
            .declare_publisher(format!("{prefix}/state"))
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .express(true)
            .await
            .unwrap();
        let torque = session
            .declare_subscriber(format!("{prefix}/torque"))
            .await
            .unwrap();
        // Let the subscription reach the service before the first state.
        tokio::time::sleep(Duration::from_millis(100)).await;
        Self {
            session,
            state,
            torque,
            prefix: prefix.to_string(),
        }
    }

    /// Publishes a payload on the state key.
    pub async fn send_raw(&self, payload: impl Into<Vec<u8>>) {
        self.state.put(payload.into()).await.unwrap();
    }

    /// Publishes a state.
    pub async fn send(&self, s: &State) {
        self.send_raw(encode(s)).await;
    }

    /// The next torque, within `timeout`.
    pub async fn next_torque(&self, timeout: Duration) -> Option<Torque> {
        let sample = tokio::time::timeout(timeout, self.torque.recv_async())
            .await
            .ok()?
            .ok()?;
        Some(decode(&sample.payload().to_bytes()).expect("the service's torques decode"))
    }

    /// Sends the state and returns the torque answering it; fails the test on a torque for
    /// another seq, a non-finite torque, or none within 2 s.
    pub async fn step(&self, s: &State) -> Torque {
        self.send(s).await;
        let t = self
            .next_torque(Duration::from_secs(2))
            .await
            .unwrap_or_else(|| panic!("no torque for seq {}", s.seq));
        assert_eq!(t.seq, s.seq, "the torque answers the state's seq");
        assert!(t.tau.iter().all(|x| x.is_finite()), "finite torque: {t:?}");
        t
    }

    /// Asserts that no torque arrives within `wait`.
    pub async fn expect_silence(&self, wait: Duration) {
        if let Some(t) = self.next_torque(wait).await {
            panic!("unexpected torque {t:?}");
        }
    }

    /// A raw query on `<prefix>/<suffix>`; the reply's payload as text.
    pub async fn query(&self, suffix: &str, payload: impl Into<Vec<u8>>) -> String {
        query(
            &self.session,
            &format!("{}/{suffix}", self.prefix),
            payload.into(),
        )
        .await
    }

    /// The status.
    pub async fn status(&self) -> StatusReply {
        let text = self.query("status", Vec::new()).await;
        decode(text.as_bytes()).unwrap()
    }

    /// A configuration request; the decoded reply.
    pub async fn config(&self, payload: impl Into<Vec<u8>>) -> ConfigReply {
        let text = self.query("config", payload).await;
        decode(text.as_bytes()).unwrap_or_else(|e| panic!("{e}: {text}"))
    }
}

/// A query on `key` and its first reply's payload as text (panics after 3 s).
pub async fn query(session: &zenoh::Session, key: &str, payload: Vec<u8>) -> String {
    let replies = session
        .get(key)
        .payload(payload)
        .timeout(Duration::from_secs(3))
        .await
        .unwrap();
    let reply = replies
        .recv_async()
        .await
        .unwrap_or_else(|_| panic!("no reply on {key}"));
    let sample = reply.result().expect("an ok reply");
    String::from_utf8(sample.payload().to_bytes().into_owned()).unwrap()
}

/// Waits (up to 5 s) until a liveliness token on `key` is visible.
pub async fn wait_alive(session: &zenoh::Session, key: &str) {
    let deadline = Instant::now() + Duration::from_secs(5);
    while Instant::now() < deadline {
        let replies = session
            .liveliness()
            .get(key)
            .timeout(Duration::from_millis(300))
            .await
            .unwrap();
        if let Ok(r) = replies.recv_async().await {
            if r.result().is_ok() {
                return;
            }
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    panic!("no liveliness token on {key}");
}

/// The `k`-th state of a robot standing still at 1 kHz.
pub fn state(k: u64, q: &[f64], v: &[f64], w: &[ContactWrench]) -> State {
    State {
        version: PROTOCOL_VERSION,
        seq: k,
        t: k as f64 * 1e-3,
        q: q.to_vec(),
        v: v.to_vec(),
        wrenches: w.to_vec(),
        stamp_us: None,
        token: None,
    }
}

/// A configuration request of one change, as JSON.
pub fn request(client: &str, id: u64, change_json: &str) -> String {
    format!(r#"{{"version":1,"client":"{client}","id":{id},"changes":[{change_json}]}}"#)
}
