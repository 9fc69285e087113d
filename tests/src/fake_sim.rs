//! A sim played by the test (feature `zenoh`): it publishes states and receives torques on a
//! real Zenoh session, and queries the service's status and configuration.

use std::time::Duration;

use pfc_proto::messages::*;
use zenoh::handlers::FifoChannelHandler;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::Sample;

use crate::loopback::{peer, query, wait_alive};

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

/// A [`FakeSim`] keeping `coman23` standing in lock-step (one state a millisecond, each
/// torque checked `Ok`) until [`Standing::stop`]: the loop a client test needs running while
/// it changes the service.
pub struct Standing {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    task: tokio::task::JoinHandle<u64>,
}

impl Standing {
    /// Connects to the service under `prefix` at `connect` and starts stepping it; returns
    /// once the first state has had time to create the controller.
    pub async fn start(prefix: &str, connect: &str) -> Self {
        use std::sync::atomic::{AtomicBool, Ordering};
        let sim = FakeSim::connect(prefix, connect).await;
        let stop = std::sync::Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let task = tokio::spawn(async move {
            let (q, v, w) = crate::fixtures::standing(&pfc_dynamics::models::coman23());
            let mut seq = 0;
            while !flag.load(Ordering::Relaxed) {
                seq += 1;
                let t = sim.step(&crate::fixtures::state(seq, &q, &v, &w)).await;
                assert_eq!(t.status, TorqueStatus::Ok, "{t:?}");
                tokio::time::sleep(Duration::from_millis(1)).await;
            }
            sim.session.close().await.unwrap();
            seq
        });
        tokio::time::sleep(Duration::from_millis(100)).await;
        Self { stop, task }
    }

    /// Stops stepping; the number of steps taken (the task panics, and this with it, if a
    /// torque was not `Ok`).
    pub async fn stop(self) -> u64 {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        self.task.await.expect("the sim never saw a bad torque")
    }
}
