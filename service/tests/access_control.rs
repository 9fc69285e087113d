//! The deployment of `deploy/zenoh/` over real Zenoh sessions: a router-mode session with the
//! access-control rules and user/password authentication of `deploy/zenoh/router.json5`, the
//! real service node connected to it as user `service` (`deploy/zenoh/client.json5`, the
//! credentials given as a `--cfg` override), and sessions of the other roles.
//!
//! - The authorised ones work: the sim's states get torques, the operator's configuration
//!   request is applied, the observer gets the status.
//! - A session without credentials, or with a wrong password, cannot connect.
//! - The observer (authenticated, not authorised) gets no answer to a configuration request,
//!   its forged state is not answered, its forged torque does not reach the sim, and a
//!   queryable it declares on `<prefix>/config` (to answer clients in the service's place) gets
//!   no query. The operator (may configure, is not the sim) cannot publish a state either.
//! - The same run with `access_control.enabled = false` lets every one of these through, so
//!   the first test fails without the rules.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

use pfc_proto::messages::*;
use pfc_service::node::{self, NodeConfig, ZenohArgs};
use pfc_tests::credentials::{deploy, Credentials};
use pfc_tests::fixtures::*;
use pfc_tests::loopback::*;
use zenoh::query::{ConsolidationMode, QueryTarget};

const PREFIX: &str = "pfc/coman23";
/// How long the test waits for something that must not come.
const SILENCE: Duration = Duration::from_millis(700);

/// The router of `deploy/zenoh/router.json5` on `port`, with the test's dictionary.
async fn router(port: u16, creds: &Credentials, acl: bool) -> zenoh::Session {
    let text = std::fs::read_to_string(deploy("router.json5")).unwrap();
    let mut c = zenoh::Config::from_json5(&text).expect("router.json5 is a zenoh config");
    c.insert_json5("listen/endpoints", &format!("[\"{}\"]", ep(port)))
        .unwrap();
    c.insert_json5(
        "transport/auth/usrpwd/dictionary_file",
        &serde_json::to_string(&creds.dictionary).unwrap(),
    )
    .unwrap();
    if !acl {
        c.insert_json5("access_control/enabled", "false").unwrap();
    }
    zenoh::open(c).await.expect("the router opens")
}

/// The layers a deployed `role` uses: `deploy/zenoh/client.json5`, the router's endpoint, and
/// the credentials by `--cfg`.
fn role_args(role: &str, port: u16, password: &str) -> ZenohArgs {
    ZenohArgs {
        config_file: Some(deploy("client.json5")),
        connect: vec![ep(port)],
        cfg: vec![format!(
            "transport/auth/usrpwd:{{user:\"{role}\",password:\"{password}\"}}"
        )],
        ..ZenohArgs::default()
    }
}

async fn open_as(role: &str, port: u16, password: &str) -> zenoh::Result<zenoh::Session> {
    zenoh::open(role_args(role, port, password).build().unwrap()).await
}

/// Every reply to a query within `timeout`: `Ok(payload)` or `Err(error payload)`.
async fn replies(
    session: &zenoh::Session,
    key: &str,
    payload: &str,
    timeout: Duration,
) -> Vec<Result<String, String>> {
    let rx = session
        .get(key)
        .payload(payload.to_string())
        .target(QueryTarget::All)
        .consolidation(ConsolidationMode::None)
        .timeout(timeout)
        .await
        .unwrap();
    let mut out = Vec::new();
    while let Ok(r) = rx.recv_async().await {
        let text = |b: &zenoh::bytes::ZBytes| String::from_utf8_lossy(&b.to_bytes()).into_owned();
        out.push(match r.result() {
            Ok(s) => Ok(text(s.payload())),
            Err(e) => Err(text(e.payload())),
        });
    }
    out
}

/// What got through in one run.
#[derive(Debug)]
struct Findings {
    /// A session without credentials, or with a wrong password, could connect.
    unauthenticated_connected: bool,
    /// Replies the observer got to its configuration request.
    observer_config_replies: usize,
    /// Whether the service answered the observer's forged state (a torque for its seq).
    observer_state_answered: bool,
    /// Whether the operator's forged state was answered.
    operator_state_answered: bool,
    /// Whether the sim received the observer's forged torque.
    forged_torque_received: bool,
    /// Queries the observer's fake config queryable received.
    fake_queryable_queries: usize,
    /// Configuration requests the service saw (status counters).
    service_config_requests: u64,
}

async fn run(port: u16, acl: bool) -> Findings {
    let creds = Credentials::new(&port.to_string());
    let router = router(port, &creds, acl).await;

    // The service node, as deployed: client mode, user `service`.
    let mut config = NodeConfig::new(pfc_dynamics::models::coman23(), node::default_stack());
    config.zenoh = role_args("service", port, creds.password("service"));
    let node = node::start(config).await.expect("the service connects");

    // The sim: publishes states, subscribes to torques.
    let sim = open_as("sim", port, creds.password("sim")).await.unwrap();
    wait_alive(&sim, &format!("{PREFIX}/alive/service")).await;
    let state_pub = sim
        .declare_publisher(format!("{PREFIX}/state"))
        .express(true)
        .await
        .unwrap();
    let torques = sim
        .declare_subscriber(format!("{PREFIX}/torque"))
        .await
        .unwrap();
    let operator = open_as("operator", port, creds.password("operator"))
        .await
        .unwrap();
    let observer = open_as("observer", port, creds.password("observer"))
        .await
        .unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;

    let next_torque = |wait: Duration| {
        let torques = &torques;
        async move {
            let s = tokio::time::timeout(wait, torques.recv_async())
                .await
                .ok()?
                .ok()?;
            Some(decode::<Torque>(&s.payload().to_bytes()).expect("torques decode"))
        }
    };
    let model = pfc_dynamics::models::coman23();
    let (q, v, w) = standing(&model);
    let mut seq = 0;
    let sim_steps = |seq: &mut u64, n: usize| -> Vec<State> {
        (0..n)
            .map(|_| {
                *seq += 1;
                state(*seq, &q, &v, &w)
            })
            .collect()
    };

    // Authorised: the sim's states are answered.
    for s in sim_steps(&mut seq, 5) {
        state_pub.put(encode(&s)).await.unwrap();
        let t = next_torque(Duration::from_secs(2))
            .await
            .unwrap_or_else(|| panic!("no torque for the sim's seq {}", s.seq));
        assert_eq!(t.seq, s.seq);
        assert_eq!(t.status, TorqueStatus::Ok, "{t:?}");
    }

    // Without credentials, or with a wrong password: no session.
    let anonymous = zenoh::open(client(&[ep(port)])).await;
    let wrong = open_as("operator", port, "not-the-password").await;
    let unauthenticated_connected = anonymous.is_ok() || wrong.is_ok();
    if let Ok(s) = anonymous {
        s.close().await.unwrap();
    }
    if let Ok(s) = wrong {
        s.close().await.unwrap();
    }

    // The observer's configuration request: the replies from the service (naming its client).
    let bad = request(
        "observer-1",
        1,
        r#"{"op":"set_force","contact":"r_foot","row":2,"target":400,"duration":0.0}"#,
    );
    let observer_config_replies = replies(&observer, &format!("{PREFIX}/config"), &bad, SILENCE)
        .await
        .iter()
        .filter_map(|r| r.as_ref().ok())
        .filter_map(|text| decode::<ConfigReply>(text.as_bytes()).ok())
        .filter(|r| r.client.as_deref() == Some("observer-1"))
        .count();

    // The observer declares a queryable on config, to answer in the service's place.
    let fake_queries = Arc::new(AtomicUsize::new(0));
    let _fake = {
        let fake_queries = fake_queries.clone();
        observer
            .declare_queryable(format!("{PREFIX}/config"))
            .callback(move |query| {
                fake_queries.fetch_add(1, Ordering::SeqCst);
                let reply = r#"{"version":1,"accepted":true,"generation":0}"#;
                let _ = zenoh::Wait::wait(query.reply(query.key_expr().clone(), reply));
            })
            .await
            .unwrap()
    };
    tokio::time::sleep(Duration::from_millis(200)).await;

    // Authorised: the operator's request is applied (the service's reply is among the replies).
    let ok = request(
        "operator-1",
        1,
        r#"{"op":"set_gains","task":"com","kp":120,"duration":0.1}"#,
    );
    let got = replies(
        &operator,
        &format!("{PREFIX}/config"),
        &ok,
        Duration::from_secs(2),
    )
    .await;
    let from_service: Vec<ConfigReply> = got
        .iter()
        .filter_map(|r| r.as_ref().ok())
        .filter_map(|text| decode::<ConfigReply>(text.as_bytes()).ok())
        .filter(|r| r.client.is_some())
        .collect();
    assert_eq!(from_service.len(), 1, "the service's reply: {got:?}");
    assert!(from_service[0].accepted, "{:?}", from_service[0]);

    // Authorised: the observer gets the status.
    let status = query(&observer, &format!("{PREFIX}/status"), Vec::new()).await;
    let status: StatusReply = decode(status.as_bytes()).unwrap();
    assert!(status.counters.config_accepted >= 1, "{status:?}");

    // Forged states, from the observer and from the operator (neither is the sim).
    let forge = |seq: u64| encode(&state(seq, &q, &v, &w));
    let observer_pub = observer
        .declare_publisher(format!("{PREFIX}/state"))
        .await
        .unwrap();
    observer_pub.put(forge(1000)).await.unwrap();
    let observer_state_answered = next_torque(SILENCE).await.is_some_and(|t| t.seq == 1000);
    let operator_pub = operator
        .declare_publisher(format!("{PREFIX}/state"))
        .await
        .unwrap();
    operator_pub.put(forge(2000)).await.unwrap();
    let operator_state_answered = next_torque(SILENCE).await.is_some_and(|t| t.seq == 2000);

    // A forged torque from the observer.
    let forged = Torque {
        version: PROTOCOL_VERSION,
        seq: 999_999,
        t: 0.0,
        tau: vec![50.0; 23],
        status: TorqueStatus::Ok,
        reason: None,
        clipped: 0,
        received_us: None,
        stamp_us: None,
        certificate: None,
        token: None,
    };
    observer
        .put(format!("{PREFIX}/torque"), encode(&forged))
        .await
        .unwrap();
    let forged_torque_received = next_torque(SILENCE).await.is_some_and(|t| t.seq == 999_999);

    // The loop still runs for the sim (seq above any forged one that got in).
    seq = seq.max(3000);
    for s in sim_steps(&mut seq, 3) {
        state_pub.put(encode(&s)).await.unwrap();
        let t = loop {
            let t = next_torque(Duration::from_secs(2))
                .await
                .unwrap_or_else(|| panic!("no torque for the sim's seq {}", s.seq));
            if t.seq == s.seq {
                break t;
            }
        };
        assert_eq!(t.status, TorqueStatus::Ok, "{t:?}");
    }
    let service_config_requests = node.status().counters.config_requests;

    for s in [observer, operator, sim] {
        s.close().await.unwrap();
    }
    node.close().await;
    router.close().await.unwrap();
    Findings {
        unauthenticated_connected,
        observer_config_replies,
        observer_state_answered,
        operator_state_answered,
        forged_torque_received,
        fake_queryable_queries: fake_queries.load(Ordering::SeqCst),
        service_config_requests,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_authorised_sessions_get_through() {
    let f = run(27601, true).await;
    println!("with the rules: {f:?}");
    assert!(!f.unauthenticated_connected, "{f:?}");
    assert_eq!(f.observer_config_replies, 0, "{f:?}");
    assert!(!f.observer_state_answered, "{f:?}");
    assert!(!f.operator_state_answered, "{f:?}");
    assert!(!f.forged_torque_received, "{f:?}");
    assert_eq!(f.fake_queryable_queries, 0, "{f:?}");
    // Only the operator's request reached the service.
    assert_eq!(f.service_config_requests, 1, "{f:?}");
}

/// The control: the same sessions without the rules get through, so the test above is
/// the access control's and not an accident of the setup.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn without_the_rules_strangers_get_through() {
    let f = run(27602, false).await;
    println!("without the rules: {f:?}");
    // Authentication is separate from the rules: still no anonymous session.
    assert!(!f.unauthenticated_connected, "{f:?}");
    assert!(f.observer_config_replies >= 1, "{f:?}");
    assert!(f.observer_state_answered, "{f:?}");
    assert!(f.operator_state_answered, "{f:?}");
    assert!(f.forged_torque_received, "{f:?}");
    assert!(f.fake_queryable_queries >= 1, "{f:?}");
    assert_eq!(f.service_config_requests, 2, "{f:?}");
}
