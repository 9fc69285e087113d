//! The client library and the `pfc` CLI against a service node over real Zenoh sessions
//! (peer mode, explicit tcp endpoints on 127.0.0.1, multicast scouting off), while a fake sim
//! keeps `coman23` standing in lock-step: changes are acknowledged or refused with a clear
//! message, status and diagnostics come through.

use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use pfc_client::net::{ClientConfig, ClientError, PfcClient, ZenohArgs};
use pfc_proto::config::{ContactConfig, ContactKind, ForceGains, ForceRow, FrameRef};
use pfc_proto::messages::*;
use pfc_service::node::{self, NodeConfig};
use pfc_tests::fake_sim::*;
use pfc_tests::fixtures::*;
use pfc_tests::loopback::*;

const PREFIX: &str = "pfc/coman23";

/// A service node and a sim stepping it until dropped.
struct Rig {
    node: Option<node::Node>,
    stop: Arc<AtomicBool>,
    sim: Option<tokio::task::JoinHandle<u64>>,
}

impl Rig {
    async fn start(port: u16) -> Self {
        let mut config = NodeConfig::new(pfc_dynamics::models::coman23(), node::default_stack());
        config.zenoh = pfc_service::node::ZenohArgs {
            listen: vec![ep(port)],
            ..Default::default()
        };
        let node = node::start(config).await.unwrap();
        let sim = FakeSim::connect(PREFIX, &ep(port)).await;
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let sim = tokio::spawn(async move {
            let (q, v, w) = standing(&pfc_dynamics::models::coman23());
            let mut seq = 0;
            while !flag.load(Ordering::Relaxed) {
                seq += 1;
                let t = sim.step(&state(seq, &q, &v, &w)).await;
                assert_eq!(t.status, TorqueStatus::Ok, "{t:?}");
                tokio::time::sleep(Duration::from_millis(1)).await;
            }
            sim.session.close().await.unwrap();
            seq
        });
        // Let the first state create the controller.
        tokio::time::sleep(Duration::from_millis(100)).await;
        Self {
            node: Some(node),
            stop,
            sim: Some(sim),
        }
    }

    async fn stop(mut self) -> u64 {
        self.stop.store(true, Ordering::Relaxed);
        let steps = self
            .sim
            .take()
            .unwrap()
            .await
            .expect("the sim never saw a bad torque");
        self.node.take().unwrap().close().await;
        steps
    }
}

fn client_config(port: u16) -> ClientConfig {
    let mut c = ClientConfig::for_robot("coman23");
    c.zenoh = ZenohArgs {
        connect: vec![ep(port)],
        ..ZenohArgs::default()
    };
    c
}

fn rejected(r: Result<ConfigReply, ClientError>, words: &str) {
    match r {
        Err(ClientError::Rejected(reply)) => {
            let e = reply.error.as_deref().unwrap();
            assert!(e.contains(words), "'{e}' should say '{words}'");
            assert!(e.contains("the previous configuration is kept"));
        }
        other => panic!("expected a refusal saying '{words}', got {other:?}"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_library_changes_the_running_controller() {
    let port = 27501;
    let rig = Rig::start(port).await;
    let client = PfcClient::connect(client_config(port)).await.unwrap();

    let r = client.set_force("r_foot", 2, 140.0, 0.5).await.unwrap();
    assert!(r.accepted && r.id == Some(1) && r.generation == 1, "{r:?}");
    rejected(
        client.set_force("nope", 0, 1.0, 0.0).await,
        "unknown contact 'nope'",
    );
    rejected(
        client.set_force("r_foot", 2, 1e4, 0.0).await,
        "beyond the limit 500",
    );
    client.support_row("r_foot", 2).await.unwrap();
    client.set_com([0.0, 0.01, 0.5], 1.0, None).await.unwrap();
    rejected(
        client.set_com([0.0, 0.01, 0.5], 1.0, Some("nope")).await,
        "unknown task 'nope'",
    );
    client.set_gains("com", 80.0, None, 0.2).await.unwrap();
    rejected(
        client.set_gains("com", -1.0, None, 0.2).await,
        "kp of task 'com': -1 (gains must not be negative)",
    );
    let force_gains = |kp: f64, ki: f64| ForceGains { kp, ki };
    client
        .set_force_gains("r_foot", force_gains(0.2, 100.0))
        .await
        .unwrap();
    rejected(
        client
            .set_force_gains("r_foot", force_gains(0.2, 1e4))
            .await,
        "beyond the limit 200 (settings.max_force_ki)",
    );
    let hand = ContactConfig {
        name: "r_hand".into(),
        frame: FrameRef::Named("r_hand".into()),
        kind: ContactKind::Point,
        directions: None,
        normal: Some([0.0, 1.0, 0.0]),
        force_control: vec![ForceRow {
            row: 0,
            target: 20.0,
        }],
        force_gains: None,
        limits: Default::default(),
    };
    client
        .add_contact(hand.clone(), 1.0, None, false)
        .await
        .unwrap();
    rejected(
        client.add_contact(hand, 1.0, None, false).await,
        "the name 'r_hand' is used twice",
    );
    rejected(
        client.remove_contact("nope", 1.0).await,
        "unknown contact 'nope'",
    );

    let st = client.status().await.unwrap();
    assert_eq!(st.health, Health::Ok);
    let cfg = st.config.unwrap();
    assert_eq!(cfg.pending_contacts, vec!["r_hand".to_string()]);
    // Back to supporting, through a handover of the force it held.
    assert!(matches!(
        cfg.contacts[1].rows[2].mode,
        RowModeView::Supporting | RowModeView::Handover
    ));
    assert_eq!(cfg.tasks[0].target.unwrap()[1], 0.01);
    assert_eq!(st.counters.config_accepted, 6);
    assert_eq!(st.rejected.config_refused, 7);

    let mut watch = client.watch().await.unwrap();
    for _ in 0..3 {
        let d = tokio::time::timeout(Duration::from_secs(3), watch.next())
            .await
            .expect("diagnostics within 3 s")
            .unwrap()
            .unwrap();
        assert_eq!(d.rows.len(), 12);
        assert!(d.tau.iter().all(|x| x.is_finite()));
    }
    client.close().await.unwrap();
    assert!(rig.stop().await > 10);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn connecting_without_a_service_says_so() {
    let mut c = client_config(27509);
    c.wait_for_service = Duration::from_millis(300);
    let e = PfcClient::connect(c).await.err().expect("no service there");
    let text = e.to_string();
    assert!(
        text.contains("no pfc-service is alive under 'pfc/coman23'"),
        "{text}"
    );
}

/// Runs `pfc ARGS --connect <port>`; (exit code, stdout, stderr).
fn pfc(port: u16, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_pfc"))
        .args(args)
        .args(["--connect", &ep(port)])
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_cli_changes_the_running_controller() {
    let port = 27502;
    let rig = Rig::start(port).await;
    let ok = move |args: &[&str], words: &str| {
        let (code, out, err) = pfc(port, args);
        assert_eq!(code, 0, "pfc {args:?}: {err}");
        assert!(
            out.contains(words),
            "pfc {args:?} printed '{out}', not '{words}'"
        );
        out
    };
    let refused = move |args: &[&str], words: &str| {
        let (code, out, err) = pfc(port, args);
        assert_eq!(code, 2, "pfc {args:?} should fail: {out}");
        assert!(
            err.contains(words),
            "pfc {args:?}: '{err}' should say '{words}'"
        );
        assert!(err.contains("the previous configuration is kept"), "{err}");
    };
    let args = |s: &'static str| s.split_whitespace().collect::<Vec<_>>();
    tokio::task::spawn_blocking(move || {
        ok(
            &args("force --contact r_foot --row 2 --target 140 --duration 0.5"),
            "accepted: force target of 'r_foot' row 2 → 140 over 0.5 s",
        );
        refused(
            &args("force --contact nope --row 0 --target 1"),
            "unknown contact 'nope'",
        );
        ok(
            &args("force --contact r_foot --row 2 --support"),
            "supporting",
        );
        ok(
            &args("com --target -0.01,0.01,0.5 --duration 1"),
            "accepted: COM target",
        );
        refused(
            &args("com --target 0.5,0.5,0.5 --duration 1"),
            "COM target distance",
        );
        ok(&args("gains --task posture --kp 20"), "accepted: gains");
        refused(&args("gains --task nope --kp 20"), "unknown task 'nope'");
        ok(
            &args("gains --contact r_foot --kp 0.2 --ki 100"),
            "accepted: force feedback of 'r_foot'",
        );
        refused(
            &args("gains --contact r_foot --kp 0.2 --ki 1e4"),
            "settings.max_force_ki",
        );
        ok(
            &args("contact add --name r_hand --frame r_hand --normal 0,1,0 --force 0=20"),
            "contact 'r_hand' on 'r_hand' added once touching",
        );
        refused(
            &args("contact add --name l_hand --frame nowhere"),
            "unknown frame 'nowhere'",
        );
        refused(
            &args("contact remove --name nope --duration 1"),
            "unknown contact 'nope'",
        );
        let json = ok(
            &args("gains --task com --kp 90 --json"),
            "\"accepted\":true",
        );
        let reply: ConfigReply = decode(json.trim().as_bytes()).unwrap();
        assert!(reply.accepted);

        let out = ok(&args("status --json"), "\"health\":\"ok\"");
        let st: StatusReply = decode(out.trim().as_bytes()).unwrap();
        assert_eq!(st.counters.config_accepted, 7);
        assert_eq!(st.rejected.config_refused, 6);
        assert_eq!(st.config.unwrap().pending_contacts, vec!["r_hand"]);
        let text = ok(&args("status"), "pfc/coman23 (robot coman23): Ok");
        assert!(text.contains("rejected: config_refused 6"), "{text}");
        assert!(text.contains("task 0 com (com)"), "{text}");

        let out = ok(&args("watch --count 3 --json"), "\"rows\"");
        let lines: Vec<_> = out.lines().collect();
        assert_eq!(lines.len(), 3);
        for l in lines {
            let d: Diagnostics = decode(l.as_bytes()).unwrap();
            assert!(d.tau.iter().all(|x| x.is_finite()));
        }
        ok(&args("watch --count 2"), "step");

        // Argument errors are caught before anything is sent.
        let (code, _, err) = pfc(port, &args("com --target 1,2"));
        assert_eq!(code, 2);
        assert!(err.contains("expected 3 comma-separated numbers"), "{err}");
        // No service behind the endpoint.
        let (code, _, err) = pfc(27508, &args("status --timeout-ms 300"));
        assert_eq!(code, 2);
        assert!(err.contains("no pfc-service is alive"), "{err}");
    })
    .await
    .unwrap();
    rig.stop().await;
}
