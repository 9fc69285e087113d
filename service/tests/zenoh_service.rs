//! The service node in-process over real Zenoh sessions (peer mode, explicit tcp endpoints on
//! 127.0.0.1, multicast scouting off, one port per test): a fake sim plays `coman23` standing
//! still; every kind of bad input goes over the wire and gets its documented answer, and the
//! loop keeps answering states afterwards.

use std::time::Duration;

use pfc_proto::messages::*;
use pfc_service::node::{self, CoreSettings, Node, NodeConfig, ZenohArgs};
use pfc_tests::fake_sim::*;
use pfc_tests::fixtures::*;
use pfc_tests::loopback::*;

const PREFIX: &str = "pfc/coman23";

async fn start(port: u16, settings: CoreSettings) -> Node {
    let mut config = NodeConfig::new(pfc_dynamics::models::coman23(), node::default_stack());
    config.zenoh = ZenohArgs {
        listen: vec![ep(port)],
        ..ZenohArgs::default()
    };
    config.settings = settings;
    node::start(config).await.expect("the node starts")
}

struct Rig {
    node: Node,
    sim: FakeSim,
    q: Vec<f64>,
    v: Vec<f64>,
    w: Vec<pfc_proto::ContactWrench>,
    seq: u64,
}

impl Rig {
    async fn new(port: u16, settings: CoreSettings) -> Self {
        let node = start(port, settings).await;
        let sim = FakeSim::connect(PREFIX, &ep(port)).await;
        let (q, v, w) = standing(&pfc_dynamics::models::coman23());
        Self {
            node,
            sim,
            q,
            v,
            w,
            seq: 0,
        }
    }

    fn next_state(&mut self) -> State {
        self.seq += 1;
        state(self.seq, &self.q, &self.v, &self.w)
    }

    /// A good state gets τ* for its seq.
    async fn good_step(&mut self) -> Torque {
        let s = self.next_state();
        let t = self.sim.step(&s).await;
        assert_eq!(t.status, TorqueStatus::Ok, "{t:?}");
        t
    }

    async fn close(self) {
        self.sim.session.close().await.unwrap();
        self.node.close().await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lockstep_torques_answer_each_state() {
    let mut rig = Rig::new(27401, CoreSettings::default()).await;
    let diagnostics = rig
        .sim
        .session
        .declare_subscriber(format!("{PREFIX}/diagnostics"))
        .await
        .unwrap();
    tokio::time::sleep(Duration::from_millis(100)).await;
    let mut first = None;
    for _ in 0..300 {
        let t = rig.good_step().await;
        assert_eq!(t.tau.len(), 23);
        assert_eq!(t.t, rig.seq as f64 * 1e-3);
        first.get_or_insert(t);
    }
    // Standing still: the legs carry the weight (non-zero knee torques).
    let first = first.unwrap();
    assert!(first.tau.iter().any(|x| x.abs() > 0.1), "{first:?}");

    let status = rig.sim.status().await;
    assert_eq!(status.health, Health::Ok);
    assert!(!status.stale);
    assert_eq!(status.counters.states, 300);
    assert_eq!(status.counters.torques, 300);
    assert_eq!(status.counters.holds, 0);
    assert_eq!(status.timing.samples, 300);
    assert!(status.timing.p50_us > 0.0 && status.timing.p50_us <= status.timing.p99_us);
    assert_eq!(status.last_state.as_ref().unwrap().seq, 300);
    let config = status.config.unwrap();
    assert_eq!(config.contacts.len(), 2);
    assert_eq!(config.tasks[0].name, "com");

    // Diagnostics every 10th step: 30 of them, with the 12 supporting rows.
    let mut got = 0;
    while let Ok(Ok(s)) =
        tokio::time::timeout(Duration::from_millis(300), diagnostics.recv_async()).await
    {
        let d: Diagnostics = decode(&s.payload().to_bytes()).unwrap();
        assert_eq!(d.seq % 10, 1, "every 10th step from the first");
        assert_eq!(d.rows.len(), 12);
        assert!(d.rows.iter().all(|r| r.supporting && r.predicted.is_some()));
        assert!(d.rows[2].measured.unwrap() > 100.0);
        assert_eq!(d.q.len(), 30);
        assert!(d.compute_us > 0.0);
        assert!(d.com_target.is_some());
        got += 1;
    }
    assert_eq!(got, 30);
    rig.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_states_are_ignored_or_held_and_the_loop_goes_on() {
    let mut rig = Rig::new(27402, CoreSettings::default()).await;
    let good = rig.good_step().await;
    let quiet = Duration::from_millis(250);

    // Ignored, no torque: malformed JSON, NaN/Inf tokens, unknown fields. A version the
    // service does not speak gets a hold saying which versions it speaks.
    let s = rig.next_state();
    let json = String::from_utf8(encode(&s)).unwrap();
    rig.sim.send_raw("{not json").await;
    rig.sim.expect_silence(quiet).await;
    rig.sim
        .send_raw(json.replacen("0.0,0.0,0.0", "NaN,0.0,0.0", 1))
        .await;
    rig.sim.expect_silence(quiet).await;
    rig.sim
        .send_raw(json.replacen("0.0,0.0,0.0", "1e999,0.0,0.0", 1))
        .await;
    rig.sim.expect_silence(quiet).await;
    rig.sim
        .send_raw(json.replace(r#""version":2"#, r#""version":9"#))
        .await;
    let refusal = rig.sim.next_torque(quiet).await.expect("a refusal");
    assert_eq!((refusal.seq, refusal.status), (s.seq, TorqueStatus::Hold));
    assert!(refusal
        .reason
        .unwrap()
        .contains("unsupported protocol version 9 in State: this side speaks versions 1 to 2"),);
    assert!(refusal.tau.iter().all(|&x| x == 0.0));
    rig.sim
        .send_raw(json.replace(r#""seq":"#, r#""extra":1,"seq":"#))
        .await;
    rig.sim.expect_silence(quiet).await;
    let st = rig.sim.status().await;
    assert_eq!(st.rejected.state_malformed, 4, "{:?}", st.rejected);
    assert_eq!(st.rejected.state_version, 1);
    assert!(st.last_error.unwrap().contains("unknown field `extra`"));
    // The same seq was never accepted, so it still works.
    let t = rig.sim.step(&s).await;
    assert_eq!(t.status, TorqueStatus::Ok);

    // Stale or repeated seq: ignored.
    rig.sim.send(&s).await;
    rig.sim.expect_silence(quiet).await;
    let mut old = s.clone();
    old.seq = 1;
    rig.sim.send(&old).await;
    rig.sim.expect_silence(quiet).await;
    let st = rig.sim.status().await;
    assert_eq!(st.rejected.state_stale_seq, 2);
    assert!(st
        .last_error
        .unwrap()
        .contains("not above the last accepted seq"));

    // Wrong sizes, a non-unit quaternion: answered with a hold (the last good torque).
    let mut short = rig.next_state();
    short.q.pop();
    let hold = rig.sim.step(&short).await;
    assert_eq!(hold.status, TorqueStatus::Hold);
    assert!(
        hold.reason
            .as_deref()
            .unwrap()
            .contains("q: expected 30 values, got 29"),
        "{hold:?}"
    );
    assert_eq!(hold.tau, t.tau, "a hold repeats the last good torque");
    let st = rig.sim.status().await;
    assert_eq!(st.health, Health::Holding);
    let mut v_long = rig.next_state();
    v_long.v.push(0.0);
    let hold = rig.sim.step(&v_long).await;
    assert!(hold
        .reason
        .unwrap()
        .contains("v: expected 29 values, got 30"));
    let mut quat = rig.next_state();
    quat.q[6] = 2.0;
    let hold = rig.sim.step(&quat).await;
    assert!(hold.reason.unwrap().contains("quaternion"));
    let mut back_in_time = rig.next_state();
    back_in_time.t = 0.0;
    let hold = rig.sim.step(&back_in_time).await;
    assert!(hold.reason.unwrap().contains("before the last state"));

    // The loop goes on with its last good configuration.
    let after = rig.good_step().await;
    assert_eq!(after.tau.len(), good.tau.len());
    let st = rig.sim.status().await;
    assert_eq!(st.health, Health::Ok);
    assert_eq!(st.rejected.state_invalid, 4);
    assert_eq!(st.counters.holds, 4);
    assert_eq!(st.counters.torques, 3);
    assert_eq!(st.counters.states, 3 + 5 + 2 + 4);
    rig.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn config_requests_are_acknowledged_or_refused_clearly() {
    let mut rig = Rig::new(27403, CoreSettings::default()).await;
    // Before the first state there is no controller to change.
    let r = rig
        .sim
        .config(request(
            "t",
            1,
            r#"{"op":"set_gains","task":"com","kp":50.0,"duration":0.0}"#,
        ))
        .await;
    assert!(!r.accepted);
    assert_eq!(r.kind, Some(RejectKind::NoState));
    assert!(r.error.unwrap().contains("no state received yet"));
    rig.good_step().await;

    // Accepted: a supporting row becomes force-controlled; the status shows it.
    let r = rig
        .sim
        .config(request(
            "t",
            1,
            r#"{"op":"set_force","contact":"r_foot","row":2,"target":140.0,"duration":0.5}"#,
        ))
        .await;
    assert!(r.accepted, "{r:?}");
    assert_eq!(
        (r.client.as_deref(), r.id, r.generation),
        (Some("t"), Some(1), 1)
    );
    assert_eq!(r.t, Some(0.001), "applied at the last state's time");
    let st = rig.sim.status().await;
    let r_foot = &st.config.as_ref().unwrap().contacts[1];
    assert_eq!(r_foot.rows[2].mode, RowModeView::Force);
    assert_eq!(r_foot.rows[2].goal, Some(140.0));
    rig.good_step().await;

    let refused = |r: &ConfigReply, kind: RejectKind, words: &str| {
        assert!(!r.accepted, "{r:?}");
        assert_eq!(r.kind, Some(kind), "{r:?}");
        let e = r.error.as_deref().unwrap();
        assert!(e.contains(words), "'{e}' should say '{words}'");
        assert!(e.ends_with("the previous configuration is kept"), "{e}");
        assert_eq!(r.generation, 1, "nothing changed");
    };
    let mut id = 1;
    let mut next = || {
        id += 1;
        id
    };
    let cases: Vec<(String, RejectKind, &str)> = vec![
        (
            request(
                "t",
                next(),
                r#"{"op":"set_force","contact":"nope","row":0,"target":1.0,"duration":0.0}"#,
            ),
            RejectKind::Refused,
            "change 0 (set_force) refused: unknown contact 'nope'",
        ),
        (
            request(
                "t",
                next(),
                r#"{"op":"set_gains","task":"nope","kp":1.0,"duration":0.0}"#,
            ),
            RejectKind::Refused,
            "unknown task 'nope'",
        ),
        (
            request(
                "t",
                next(),
                r#"{"op":"set_posture","task":"posture","target":[0.0,0.0],"duration":1.0}"#,
            ),
            RejectKind::Refused,
            "expected 23, got 2",
        ),
        (
            request(
                "t",
                next(),
                r#"{"op":"set_force","contact":"r_foot","row":2,"target":5000.0,"duration":0.0}"#,
            ),
            RejectKind::Refused,
            "beyond the limit 500",
        ),
        (
            request(
                "t",
                next(),
                r#"{"op":"set_force","contact":"r_foot","row":9,"target":1.0,"duration":0.0}"#,
            ),
            RejectKind::Refused,
            "row index of contact 'r_foot'",
        ),
        (
            request(
                "t",
                next(),
                r#"{"op":"set_stack","stack":{"contacts":[],"tasks":[]}}"#,
            ),
            RejectKind::Refused,
            "cannot hold the floating base",
        ),
        (
            request(
                "t",
                next(),
                r#"{"op":"set_gains","task":"com","kp":NaN,"duration":0.0}"#,
            ),
            RejectKind::Malformed,
            "malformed ConfigRequest",
        ),
        (
            request(
                "t",
                next(),
                r#"{"op":"set_gains","task":"com","kp":1.0,"duration":0.0,"typo":1}"#,
            ),
            RejectKind::Malformed,
            "unknown field `typo`",
        ),
        (
            request("t", next(), r#"{"op":"fly"}"#),
            RejectKind::Malformed,
            "unknown variant `fly`",
        ),
        (
            "{oops".into(),
            RejectKind::Malformed,
            "malformed ConfigRequest",
        ),
        (
            r#"{"version":9,"client":"t","id":99,"changes":[]}"#.into(),
            RejectKind::Version,
            "unsupported protocol version 9",
        ),
        (
            format!(
                r#"{{"version":1,"client":"t","id":{},"changes":[]}}"#,
                next()
            ),
            RejectKind::Refused,
            "no changes",
        ),
        (
            format!(
                r#"{{"version":1,"client":"t","id":{},"changes":[{{"op":"set_gains","task":"com","kp":50.0,"duration":0.0}}],"t":0.0}}"#,
                next()
            ),
            RejectKind::Refused,
            "t = 0 is before the last state's t",
        ),
        (
            request(
                "t",
                1,
                r#"{"op":"set_gains","task":"com","kp":50.0,"duration":0.0}"#,
            ),
            RejectKind::OutOfOrder,
            "request id 1 of client 't' is not above its previous id",
        ),
    ];
    for (payload, kind, words) in &cases {
        let r = rig.sim.config(payload.clone()).await;
        refused(&r, *kind, words);
        // Still controlling after each.
        rig.good_step().await;
    }

    // A transaction: the second change cannot hold the base (all 12 rows force-controlled),
    // so the first (a harmless gain change) is undone too.
    let rows: Vec<String> = ["l_foot", "r_foot"]
        .iter()
        .flat_map(|c| {
            (0..6).map(move |row| {
                format!(r#"{{"op":"set_force","contact":"{c}","row":{row},"target":0.0,"duration":0.0}}"#)
            })
        })
        .collect();
    let payload = format!(
        r#"{{"version":1,"client":"t","id":{},"changes":[{{"op":"set_gains","task":"com","kp":50.0,"duration":0.0}},{}]}}"#,
        next(),
        rows.join(",")
    );
    let r = rig.sim.config(payload).await;
    refused(&r, RejectKind::Refused, "cannot hold the floating base");
    assert!(r.failed_change.unwrap() >= 1, "{r:?}");
    let st = rig.sim.status().await;
    assert_eq!(
        st.config.as_ref().unwrap().tasks[0].kp,
        100.0,
        "rolled back"
    );
    rig.good_step().await;

    // At a given time (a lock-step sim passes its next state's).
    let later = format!(
        r#"{{"version":1,"client":"t","id":{},"changes":[{{"op":"set_gains","task":"posture","kp":10.0,"duration":0.0}}],"t":5.0}}"#,
        next()
    );
    let r = rig.sim.config(later).await;
    assert!(r.accepted && r.t == Some(5.0), "{r:?}");

    let st = rig.sim.status().await;
    let rej = &st.rejected;
    assert_eq!(rej.config_no_state, 1);
    assert_eq!(rej.config_refused, 9);
    assert_eq!(rej.config_malformed, 4);
    assert_eq!(rej.config_version, 1);
    assert_eq!(rej.config_out_of_order, 1);
    assert_eq!(st.counters.config_accepted, 2);
    assert_eq!(st.counters.config_requests, 2 + cases.len() as u64 + 2);
    assert_eq!(st.health, Health::Ok);
    assert_eq!(st.counters.holds, 0);
    rig.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_flood_of_requests_is_rate_limited_and_control_goes_on() {
    let settings = CoreSettings {
        config_rate: 50.0,
        config_burst: 20.0,
        ..CoreSettings::default()
    };
    let mut rig = Rig::new(27404, settings).await;
    rig.good_step().await;
    let n = 300;
    let mut replies = Vec::new();
    for id in 1..=n {
        let payload = request(
            "flood",
            id,
            r#"{"op":"set_gains","task":"posture","kp":10.0,"duration":0.0}"#,
        );
        replies.push(
            rig.sim
                .session
                .get(format!("{PREFIX}/config"))
                .payload(payload)
                .timeout(Duration::from_secs(5))
                .await
                .unwrap(),
        );
    }
    // Another client, right behind the flood: its own bucket is full and the flood took at
    // most its own burst (and refill) from the shared one, so it is accepted.
    let other = rig
        .sim
        .session
        .get(format!("{PREFIX}/config"))
        .payload(request(
            "operator",
            1,
            r#"{"op":"set_gains","task":"posture","kp":12.0,"duration":0.0}"#,
        ))
        .timeout(Duration::from_secs(5))
        .await
        .unwrap();
    // States are answered during the flood.
    for _ in 0..20 {
        rig.good_step().await;
    }
    let (mut accepted, mut limited) = (0, 0);
    for r in replies {
        let reply = r.recv_async().await.expect("every request gets a reply");
        let reply: ConfigReply = decode(&reply.result().unwrap().payload().to_bytes()).unwrap();
        if reply.accepted {
            accepted += 1;
        } else {
            assert_eq!(reply.kind, Some(RejectKind::RateLimited), "{reply:?}");
            let error = reply.error.unwrap();
            assert!(error.contains("requests per second"), "{error}");
            assert!(
                error.contains("client 'flood' sent more than"),
                "the flood is refused by its own limit, not the shared one: {error}"
            );
            limited += 1;
        }
    }
    assert_eq!(accepted + limited, n);
    assert!(
        accepted >= 20 && limited > 0,
        "{accepted} accepted, {limited} limited"
    );
    let other = other
        .recv_async()
        .await
        .expect("the other client gets a reply");
    let other: ConfigReply = decode(&other.result().unwrap().payload().to_bytes()).unwrap();
    assert!(
        other.accepted,
        "the flood refused another client: {other:?}"
    );
    let st = rig.sim.status().await;
    assert_eq!(st.rejected.config_rate_limited, limited);
    assert_eq!(st.counters.config_accepted, accepted + 1);
    assert_eq!(st.health, Health::Ok);
    rig.good_step().await;
    rig.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stale_state_is_flagged_in_status() {
    let settings = CoreSettings {
        stale_after: Duration::from_millis(50),
        ..CoreSettings::default()
    };
    let mut rig = Rig::new(27405, settings).await;
    assert_eq!(rig.sim.status().await.health, Health::WaitingForState);
    rig.good_step().await;
    assert!(!rig.sim.status().await.stale);
    tokio::time::sleep(Duration::from_millis(150)).await;
    let st = rig.sim.status().await;
    assert!(st.stale);
    assert_eq!(st.health, Health::Stale);
    assert!(st.last_state.unwrap().age_ms > 50.0);
    assert_eq!(rig.node.status().health, Health::Stale);
    rig.good_step().await;
    let st = rig.sim.status().await;
    assert!(!st.stale);
    assert_eq!(st.health, Health::Ok);
    rig.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn run_requests_restart_the_controller_or_say_why_not() {
    let mut rig = Rig::new(27431, CoreSettings::default()).await;
    for _ in 0..20 {
        rig.good_step().await;
    }
    let q = serde_json::to_string(&rig.q).unwrap();
    let v = serde_json::to_string(&rig.v).unwrap();
    let refused = [
        ("{not json".to_string(), "malformed RunRequest"),
        (
            r#"{"version":9,"sim":"s","robot":"coman23","nq":30,"nv":29}"#.into(),
            "unsupported protocol version 9",
        ),
        (
            r#"{"version":1,"sim":"s","robot":"talos","nq":39,"nv":38}"#.into(),
            "robot 'talos' (nq 39, nv 38) is not this service's 'coman23' (nq 30, nv 29)",
        ),
        (
            r#"{"version":1,"sim":"s","robot":"coman23","nq":30,"nv":29,"stack":{"contacts":[{"name":"f","frame":"no_such_frame","kind":"surface"}]}}"#.into(),
            "the stack is refused",
        ),
        (
            format!(r#"{{"version":1,"sim":"s","robot":"coman23","nq":30,"nv":29,"q":{q}}}"#),
            "give both 'q' and 'v'",
        ),
        (
            format!(r#"{{"version":1,"sim":"s","robot":"coman23","nq":30,"nv":29,"q":[0.0],"v":{v}}}"#),
            "initial state: q: expected 30 values, got 1",
        ),
        (
            r#"{"version":1,"sim":"","robot":"coman23","nq":30,"nv":29}"#.into(),
            "'sim' must be 1 to 128 characters",
        ),
    ];
    for (payload, why) in &refused {
        let r = run(&rig.sim, payload.clone()).await;
        assert!(!r.accepted, "{payload}");
        let error = r.error.unwrap();
        assert!(error.contains(why), "{payload}: {error}");
        assert!(error.ends_with("the current run goes on"), "{error}");
        assert_eq!(r.run, 0);
    }
    // The current run went on.
    rig.good_step().await;
    let status = rig.sim.status().await;
    assert_eq!(status.rejected.run_refused, refused.len() as u64);
    assert!(status.last_error.unwrap().starts_with("run refused:"));

    // A new run from the standing state: seq starts again at 0 and is answered, the stack is
    // the request's (a COM task only), diagnostics come at every step.
    let diagnostics = rig
        .sim
        .session
        .declare_subscriber(format!("{PREFIX}/diagnostics"))
        .await
        .unwrap();
    tokio::time::sleep(Duration::from_millis(100)).await;
    let r = run(
        &rig.sim,
        format!(
        r#"{{"version":1,"sim":"s","robot":"coman23","nq":30,"nv":29,"stack":{{"contacts":[{{"name":"l_foot","frame":"l_sole","kind":"surface"}},{{"name":"r_foot","frame":"r_sole","kind":"surface"}}],"tasks":[{{"name":"only_com","type":"com","axes":"xy","kp":50.0}}]}},"diagnostics_every":1,"t":0.0,"q":{q},"v":{v}}}"#
        ),
    )
    .await;
    assert!(r.accepted, "{:?}", r.error);
    assert_eq!(r.run, 1);
    assert!(r.subscribed, "the fake sim subscribes to the torque");
    // The controller exists before the first state: a change is accepted at t = 0.
    let reply = rig
        .sim
        .config(request(
            "c",
            1,
            r#"{"op":"set_gains","task":"only_com","kp":60.0,"duration":0.0}"#,
        ))
        .await;
    assert!(reply.accepted, "{reply:?}");
    rig.seq = 0;
    assert!(r.token.is_some(), "the run has a token");
    // A state without the run's token is another session's: not stepped, counted, and
    // answered with a hold that names the token.
    let stranger = state(100, &rig.q, &rig.v, &rig.w);
    rig.sim.send(&stranger).await;
    let refusal = rig.sim.next_torque(Duration::from_secs(1)).await.unwrap();
    assert_eq!(
        (refusal.seq, refusal.status, refusal.token),
        (100, TorqueStatus::Hold, None)
    );
    assert!(refusal.reason.unwrap().contains("the current run's token"));
    for k in 0..5 {
        let mut s = state(k, &rig.q, &rig.v, &rig.w);
        s.token = r.token;
        let t = rig.sim.step(&s).await;
        assert_eq!(t.status, TorqueStatus::Ok);
    }
    let mut seqs = Vec::new();
    while let Ok(Ok(s)) =
        tokio::time::timeout(Duration::from_millis(300), diagnostics.recv_async()).await
    {
        let d: Diagnostics = decode(&s.payload().to_bytes()).unwrap();
        if d.seq > 4 {
            // The old run's (seqs 0 to 20, its two tasks): one of its last steps may still be
            // on its way when the subscriber is declared (seen once in 20 runs beside two CPU
            // hogs). The new run has seqs 0 to 4 only.
            continue;
        }
        assert_eq!(d.tasks.len(), 1, "seq {}: {:?}", d.seq, d.tasks);
        assert_eq!(d.tasks[0].name, "only_com");
        seqs.push(d.seq);
    }
    assert_eq!(seqs, [0, 1, 2, 3, 4]);
    let status = rig.sim.status().await;
    assert_eq!(status.counters.runs, 1);
    assert_eq!(status.last_state.unwrap().seq, 4);
    assert_eq!(status.rejected.state_foreign, 1);
    rig.close().await;
}

async fn run(sim: &FakeSim, payload: String) -> RunReply {
    let text = sim.query("run", payload).await;
    decode::<RunReply>(text.as_bytes()).unwrap_or_else(|e| panic!("{e}: {text}"))
}
