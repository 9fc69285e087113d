//! Peers of other protocol versions against today's service, over real Zenoh sessions on
//! loopback: a peer written to version 1 works unchanged and gets answers in version 1's
//! form; a peer the service cannot take (another version, another session than the run's)
//! gets a refusal naming what to change within 1 s of its first message, never a silent drop.
//!
//! The version 1 peers write their messages as plain JSON, the way a plant written from the
//! version 1 docs does, and check every answer against the frozen version 1 fixtures
//! (`proto/tests/fixtures/v1`): no field that version 1 has not.

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use pfc_proto::messages::*;
use pfc_service::node::{self, Node, NodeConfig, ZenohArgs};
use pfc_tests::fake_sim::FakeSim;
use pfc_tests::fixtures::standing;
use pfc_tests::loopback::{ep, free_port};
use serde_json::Value;

const PREFIX: &str = "pfc/coman23";

async fn start(port: u16) -> Node {
    let mut config = NodeConfig::new(pfc_dynamics::models::coman23(), node::default_stack());
    config.zenoh = ZenohArgs {
        listen: vec![ep(port)],
        ..ZenohArgs::default()
    };
    node::start(config).await.expect("the node starts")
}

/// Every key path of a JSON value (`certificate.contacts[].cop_margin`).
fn key_paths(v: &Value, at: &str, out: &mut BTreeSet<String>) {
    match v {
        Value::Object(m) => {
            for (k, v) in m {
                let p = format!("{at}.{k}");
                out.insert(p.clone());
                key_paths(v, &p, out);
            }
        }
        Value::Array(a) => a.iter().for_each(|v| key_paths(v, &format!("{at}[]"), out)),
        _ => {}
    }
}

/// The key paths version 1's messages of `kind` have (its frozen fixtures).
fn v1_fields(kind: &str) -> BTreeSet<String> {
    let path = format!(
        "{}/../proto/tests/fixtures/v1/{kind}.jsonl",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut out = BTreeSet::new();
    for line in std::fs::read_to_string(&path).unwrap().lines() {
        key_paths(&serde_json::from_str(line).unwrap(), "", &mut out);
    }
    out
}

/// Asserts that `json` is a version 1 `kind` with only version 1's fields, and decodes it.
fn as_v1<M: Message>(json: &str) -> M {
    let mut paths = BTreeSet::new();
    key_paths(&serde_json::from_str(json).unwrap(), "", &mut paths);
    let known = v1_fields(M::KIND);
    let unknown: Vec<_> = paths.difference(&known).collect();
    assert!(unknown.is_empty(), "{} not in version 1: {json}", M::KIND);
    let m: M = decode(json.as_bytes()).unwrap();
    assert_eq!(m.version(), 1, "{json}");
    m
}

fn numbers(x: &[f64]) -> String {
    serde_json::to_string(x).unwrap()
}

/// A version 1 state as a plant written from the version 1 docs writes it.
fn v1_state(seq: u64, token: Option<u64>) -> String {
    let (q, v, w) = standing(&pfc_dynamics::models::coman23());
    let token = token.map_or(String::new(), |t| format!(r#","token":{t}"#));
    format!(
        r#"{{"version":1,"seq":{seq},"t":{t},"q":{q},"v":{v},"wrenches":{w}{token}}}"#,
        t = seq as f64 * 1e-3,
        q = numbers(&q),
        v = numbers(&v),
        w = serde_json::to_string(&w).unwrap(),
    )
}

/// The next torque's raw JSON, within `timeout`.
async fn next_raw(sim: &FakeSim, timeout: Duration) -> Option<String> {
    let sample = tokio::time::timeout(timeout, sim.torque.recv_async())
        .await
        .ok()?
        .ok()?;
    Some(String::from_utf8(sample.payload().to_bytes().into_owned()).unwrap())
}

/// Sends a raw state and returns the first answer, failing after 1 s.
async fn answer(sim: &FakeSim, state: String) -> String {
    let sent = Instant::now();
    sim.send_raw(state).await;
    let reply = next_raw(sim, Duration::from_secs(1))
        .await
        .expect("an answer within 1 s of the state");
    assert!(sent.elapsed() < Duration::from_secs(1));
    reply
}

const V1_RUN: &str =
    r#"{"version":1,"sim":"plant-v1","robot":"coman23","nq":30,"nv":29,"diagnostics_every":1}"#;

/// A plant written before the run token (version 1: a run request, then states without a
/// token) gets version 1 torques with only version 1's fields, and its client's
/// configuration and status queries are answered in version 1.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_version_1_plant_works_unchanged() {
    let port = free_port();
    let node = start(port).await;
    let plant = FakeSim::connect(PREFIX, &ep(port)).await;

    let reply: RunReply = as_v1(&plant.query("run", V1_RUN).await);
    assert!(reply.accepted, "{reply:?}");
    for seq in 1..=20 {
        let torque: Torque = as_v1(&answer(&plant, v1_state(seq, None)).await);
        assert_eq!(
            (torque.seq, torque.status),
            (seq, TorqueStatus::Ok),
            "{torque:?}"
        );
        assert!(torque.tau.iter().all(|x| x.is_finite()));
    }

    let config = plant
        .query(
            "config",
            r#"{"version":1,"client":"py-v1","id":1,"changes":[{"op":"set_gains","task":"com","kp":120.0,"duration":0.0}]}"#,
        )
        .await;
    let config: ConfigReply = as_v1(&config);
    assert!(config.accepted, "{config:?}");
    // A version 1 status query has no payload.
    let status: StatusReply = as_v1(&plant.query("status", Vec::new()).await);
    assert_eq!(status.counters.torques, 20);
    assert_eq!(status.rejected.state_foreign, 0);
    // A version 2 status query gets version 2, which says what the service speaks.
    let v2 = plant.query("status", r#"{"version":2}"#).await;
    let v2: StatusReply = decode(v2.as_bytes()).unwrap();
    assert_eq!((v2.version, v2.protocol), (2, Some(ProtocolVersions::THIS)));
    node.close().await;
}

/// A version 1 plant that puts the run's token into its states (written to the last
/// version 1 docs) keeps the foreign-state guard: once it sent the token, a state without
/// it is refused, in version 1, with a reason that names the token.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_version_1_plant_with_the_token_keeps_its_guard() {
    let port = free_port();
    let node = start(port).await;
    let plant = FakeSim::connect(PREFIX, &ep(port)).await;
    let reply: RunReply = as_v1(&plant.query("run", V1_RUN).await);
    let token = reply.token.expect("a version 1 run reply names the token");
    let torque: Torque = as_v1(&answer(&plant, v1_state(1, Some(token))).await);
    assert_eq!(torque.status, TorqueStatus::Ok);

    let refusal: Torque = as_v1(&answer(&plant, v1_state(2, None)).await);
    assert_eq!((refusal.seq, refusal.status), (2, TorqueStatus::Hold));
    let reason = refusal.reason.unwrap();
    assert!(
        reason.contains("token") && reason.contains("run request"),
        "{reason}"
    );
    assert!(refusal.tau.iter().all(|&x| x == 0.0));
    // The run goes on.
    let torque: Torque = as_v1(&answer(&plant, v1_state(3, Some(token))).await);
    assert_eq!((torque.seq, torque.status), (3, TorqueStatus::Ok));
    node.close().await;
}

/// A peer of a version the service does not speak is told which versions it speaks, within
/// 1 s of its first state and in its reply to a query; the refusals of a flood are at most
/// ten a second.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_peer_of_another_version_is_told_what_to_change() {
    let port = free_port();
    let node = start(port).await;
    let peer = FakeSim::connect(PREFIX, &ep(port)).await;
    let v3 = v1_state(7, None).replacen(r#""version":1"#, r#""version":3"#, 1);
    let refusal: Torque = decode(answer(&peer, v3.clone()).await.as_bytes()).unwrap();
    assert_eq!(
        (refusal.version, refusal.seq, refusal.status),
        (PROTOCOL_VERSION, 7, TorqueStatus::Hold)
    );
    assert_eq!(
        refusal.reason.as_deref(),
        Some(
            "state not stepped: unsupported protocol version 3 in State: this side speaks \
             versions 1 to 2; this side speaks versions 1 to 2: write version 2 messages, or \
             upgrade this side"
        )
    );
    for _ in 0..50 {
        peer.send_raw(v3.clone()).await;
    }
    let mut refusals = 0;
    while next_raw(&peer, Duration::from_millis(300)).await.is_some() {
        refusals += 1;
    }
    assert!(
        refusals <= 2,
        "{refusals} refusals of 50 states sent at once"
    );

    let reply = peer
        .query(
            "config",
            r#"{"version":3,"client":"c","id":1,"changes":[]}"#,
        )
        .await;
    let reply: ConfigReply = decode(reply.as_bytes()).unwrap();
    assert_eq!(reply.kind, Some(RejectKind::Version));
    assert!(
        reply
            .error
            .as_deref()
            .unwrap()
            .contains("this side speaks versions 1 to 2"),
        "{reply:?}"
    );
    let run = peer
        .query(
            "run",
            V1_RUN.replacen(r#""version":1"#, r#""version":3"#, 1),
        )
        .await;
    let run: RunReply = decode(run.as_bytes()).unwrap();
    assert!(!run.accepted && run.error.unwrap().contains("versions 1 to 2"));
    let status = node.status();
    assert_eq!(status.rejected.state_version, 51);
    node.close().await;
}

/// During a version 2 run, a second session's states (a version 1 plant started by
/// mistake) are refused, in version 1, naming the token; the run's sim never takes that
/// refusal for its own answer, since version 2 torques name the state's token.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn another_session_is_refused_and_the_run_goes_on() {
    let port = free_port();
    let node = start(port).await;
    let sim = FakeSim::connect(PREFIX, &ep(port)).await;
    let other = FakeSim::connect(PREFIX, &ep(port)).await;
    let run = sim
        .query(
            "run",
            V1_RUN.replacen(r#""version":1"#, r#""version":2"#, 1),
        )
        .await;
    let run: RunReply = decode(run.as_bytes()).unwrap();
    assert_eq!(run.version, 2);
    let token = run.token.unwrap();
    let v2_state = |seq| v1_state(seq, Some(token)).replacen(r#""version":1"#, r#""version":2"#, 1);

    let ok: Torque = decode(answer(&sim, v2_state(1)).await.as_bytes()).unwrap();
    assert_eq!(
        (ok.version, ok.token, ok.status),
        (2, Some(token), TorqueStatus::Ok)
    );
    let _ = next_raw(&other, Duration::from_millis(200)).await; // the run's torque, seen by all

    let refusal: Torque = as_v1(&answer(&other, v1_state(2, None)).await);
    assert_eq!(refusal.status, TorqueStatus::Hold);
    assert!(refusal.reason.unwrap().contains("the current run's token"));
    // The run's sim sees that refusal on the torque key too: it names no token.
    let seen: Torque = decode(
        next_raw(&sim, Duration::from_secs(1))
            .await
            .unwrap()
            .as_bytes(),
    )
    .unwrap();
    assert_eq!((seen.seq, seen.token), (2, None));

    let ok: Torque = decode(answer(&sim, v2_state(3)).await.as_bytes()).unwrap();
    assert_eq!(
        (ok.seq, ok.token, ok.status),
        (3, Some(token), TorqueStatus::Ok)
    );
    let status = node.status();
    assert_eq!(
        (status.rejected.state_foreign, status.counters.torques),
        (1, 2)
    );
    node.close().await;
}
