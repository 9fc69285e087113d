//! The `pfc` CLI's service commands against a service node over real Zenoh sessions (peer
//! mode, explicit tcp endpoints on 127.0.0.1, multicast scouting off), while a fake sim keeps
//! `coman23` standing in lock-step: changes are acknowledged or refused with a clear message,
//! status and diagnostics come through.

use std::process::Command;

use pfc_proto::messages::{decode, ConfigReply, Diagnostics, StatusReply};
use pfc_service::node::{self, NodeConfig};
use pfc_tests::fake_sim::Standing;
use pfc_tests::loopback::ep;

const PREFIX: &str = "pfc/coman23";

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
    let mut config = NodeConfig::new(pfc_dynamics::models::coman23(), node::default_stack());
    config.zenoh = node::ZenohArgs {
        listen: vec![ep(port)],
        ..Default::default()
    };
    let node = node::start(config).await.unwrap();
    let sim = Standing::start(PREFIX, &ep(port)).await;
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
    assert!(sim.stop().await > 10);
    node.close().await;
}
