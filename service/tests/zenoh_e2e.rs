//! The real `pfc-service` binary as a separate process over loopback tcp: start-up errors,
//! state → torque, config and status, SIGTERM; and the state → torque round-trip latency
//! (a summary printed as JSON, not a timed assertion).
//!
//! `PFC_LATENCY_N=20000 PFC_LATENCY_JSON=latency.json cargo test --release -p pfc-service
//! --test zenoh_e2e latency -- --nocapture` measures more round trips and writes the summary.

use std::io::Read;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use pfc_proto::messages::*;
use pfc_tests::fake_sim::*;
use pfc_tests::fixtures::*;
use pfc_tests::loopback::*;
use zenoh::Wait;

const BIN: &str = env!("CARGO_BIN_EXE_pfc-service");

struct Service(Child);

impl Service {
    fn spawn(args: &[&str]) -> Self {
        Self(
            Command::new(BIN)
                .args(args)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .expect("pfc-service starts"),
        )
    }

    /// Stops it with SIGTERM and returns its stderr; it must exit cleanly.
    fn terminate(mut self) -> String {
        let status = Command::new("kill")
            .args(["-TERM", &self.0.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success());
        let deadline = Instant::now() + Duration::from_secs(10);
        let exit = loop {
            if let Some(s) = self.0.try_wait().unwrap() {
                break s;
            }
            assert!(
                Instant::now() < deadline,
                "pfc-service did not stop on SIGTERM"
            );
            std::thread::sleep(Duration::from_millis(20));
        };
        let mut err = String::new();
        self.0
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        assert!(exit.success(), "exit {exit:?}: {err}");
        err
    }
}

impl Drop for Service {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn temp_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("pfc-e2e-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs the binary expecting a start-up failure; returns its stderr.
fn fails(args: &[&str]) -> String {
    let out = Command::new(BIN).args(args).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{args:?}");
    String::from_utf8(out.stderr).unwrap()
}

/// Without --stack, the default stack stands on the soles found in the URDF: on G1, which
/// names no sole frame, points of its ankle-roll links (pfc_dynamics::feet).
#[test]
fn without_a_stack_the_service_stands_on_the_soles_found() {
    let root = pfc_tests::outside::example_robot_data();
    let g1 = root.join("g1_description/urdf/g1_29dof_rev_1_0.urdf");
    let port = pfc_tests::procs::free_port();
    let listen = pfc_tests::procs::endpoint(port);
    let service = Service::spawn(&["--robot", g1.to_str().unwrap(), "--listen", &listen]);
    pfc_tests::procs::wait_listening(port);
    let err = service.terminate();
    assert!(
        err.contains(r#"contact 'l_foot' on the left sole {"link":"left_ankle_roll_link""#)
            && err
                .contains(r#"contact 'r_foot' on the right sole {"link":"right_ankle_roll_link""#),
        "{err}"
    );
}

#[test]
fn start_up_errors_are_clear() {
    let bad_json = temp_file("bad.json", "{\"contacts\": [");
    let e = fails(&["--stack", bad_json.to_str().unwrap()]);
    assert!(e.contains("parsing the stack"), "{e}");
    let unknown = temp_file(
        "unknown.json",
        r#"{"contacts":[{"name":"l","frame":"no_such_frame","kind":"surface"}]}"#,
    );
    let e = fails(&["--stack", unknown.to_str().unwrap()]);
    assert!(e.contains("unknown frame 'no_such_frame'"), "{e}");
    let e = fails(&["--stack", "/no/such/file.json"]);
    assert!(e.contains("reading /no/such/file.json"), "{e}");
    let e = fails(&["--robot", "/no/such.urdf"]);
    assert!(e.contains("loading robot"), "{e}");
    // A robot without feet to stand on, and no --stack: told what to pass.
    let all_joints = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../dynamics/tests/models/all_joints.urdf"
    );
    let e = fails(&["--robot", all_joints]);
    assert!(
        e.contains("without --stack: the soles found") && e.contains("pass --stack FILE"),
        "{e}"
    );
    let e = fails(&["--prefix", "pfc/*"]);
    assert!(e.contains("invalid key prefix"), "{e}");
    let e = fails(&["--cfg", "nonsense"]);
    assert!(e.contains("expected KEY:VALUE"), "{e}");
    let e = fails(&["--listen", "tcp/127.0.0.1:27419", "--cfg", "no/such/key:1"]);
    assert!(e.contains("zenoh configuration"), "{e}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_binary_answers_states_config_and_status() {
    let stack = temp_file(
        "stack.json",
        &serde_json::to_string(&pfc_service::node::default_stack()).unwrap(),
    );
    let port = 27411;
    let service = Service::spawn(&[
        "--stack",
        stack.to_str().unwrap(),
        "--listen",
        &ep(port),
        "--cfg",
        "scouting/gossip/enabled:false",
    ]);
    let sim = FakeSim::connect("pfc/coman23", &ep(port)).await;
    let (q, v, w) = standing(&pfc_dynamics::models::coman23());
    for k in 1..=100 {
        let t = sim.step(&state(k, &q, &v, &w)).await;
        assert_eq!(t.status, TorqueStatus::Ok);
    }
    let r = sim
        .config(request(
            "e2e",
            1,
            r#"{"op":"set_com","target":[0.0,0.01,0.5],"duration":1.0}"#,
        ))
        .await;
    // The COM target may be anywhere within max_com_step of the COM: accepted.
    assert!(r.accepted, "{r:?}");
    let r = sim
        .config(request(
            "e2e",
            2,
            r#"{"op":"remove_contact","contact":"l_hand","duration":1.0}"#,
        ))
        .await;
    assert!(r.error.unwrap().contains("unknown contact 'l_hand'"));
    for k in 101..=120 {
        sim.step(&state(k, &q, &v, &w)).await;
    }
    let st = sim.status().await;
    assert_eq!(st.counters.torques, 120);
    assert_eq!(st.rejected.config_refused, 1);
    assert_eq!(st.generation, 1);
    sim.session.close().await.unwrap();
    let err = service.terminate();
    assert!(err.contains("serving pfc/coman23"), "{err}");
    assert!(err.contains("stopping"), "{err}");
}

/// Percentile of sorted samples.
fn pct(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// `n` lock-step round trips (after a warm-up) on `pfc/coman23/{state,torque}`; µs, sorted.
fn round_trips(session: &zenoh::Session, n: usize) -> Vec<f64> {
    let state_pub = session
        .declare_publisher("pfc/coman23/state")
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .priority(zenoh::qos::Priority::RealTime)
        .express(true)
        .wait()
        .unwrap();
    let torques = session
        .declare_subscriber("pfc/coman23/torque")
        .wait()
        .unwrap();
    std::thread::sleep(Duration::from_millis(200));
    let (q, v, w) = standing(&pfc_dynamics::models::coman23());
    let warmup = 200;
    let mut rtt = Vec::with_capacity(n);
    let mut buf = Vec::new();
    for k in 1..=(warmup + n) as u64 {
        let s = state(k, &q, &v, &w);
        let start = Instant::now();
        encode_into(&s, &mut buf);
        state_pub.put(buf.as_slice()).wait().unwrap();
        let sample = torques
            .recv_timeout(Duration::from_secs(2))
            .unwrap()
            .expect("a torque within 2 s");
        let t: Torque = decode(&sample.payload().to_bytes()).unwrap();
        let us = start.elapsed().as_secs_f64() * 1e6;
        assert_eq!(t.seq, k);
        assert_eq!(t.status, TorqueStatus::Ok);
        assert!(t.tau.iter().all(|x| x.is_finite()));
        if k as usize > warmup {
            rtt.push(us);
        }
    }
    state_pub.undeclare().wait().unwrap();
    torques.undeclare().wait().unwrap();
    rtt.sort_by(f64::total_cmp);
    rtt
}

/// The state → torque round trip between two processes over loopback tcp, measured the way a
/// sim would: a blocking loop that publishes a state and waits for the torque answering it.
#[test]
fn latency_state_to_torque_round_trip() {
    let n: usize = std::env::var("PFC_LATENCY_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3000);
    // PFC_LATENCY_LOWLATENCY=1: zenoh's low-latency unicast transport (no batching, no QoS
    // lanes) on every session; all of them must agree on it.
    let low = std::env::var("PFC_LATENCY_LOWLATENCY").is_ok_and(|v| v == "1");
    let low_cfg = [
        "transport/unicast/lowlatency:true",
        "transport/unicast/qos/enabled:false",
    ];
    let tune = |mut c: zenoh::Config| {
        if low {
            for kv in low_cfg {
                let (k, v) = kv.split_once(':').unwrap();
                c.insert_json5(k, v).unwrap();
            }
        }
        c
    };
    let port = 27412;
    let listen = ep(port);
    let mut args = vec!["--listen", &listen, "--diagnostics-every", "0"];
    if low {
        for kv in &low_cfg {
            args.extend(["--cfg", kv]);
        }
    }
    let service = Service::spawn(&args);
    let session = zenoh::open(tune(peer(&[], &[ep(port)]))).wait().unwrap();
    let rt = tokio::runtime::Runtime::new().unwrap();
    rt.block_on(wait_alive(&session, "pfc/coman23/alive/service"));
    let rtt = round_trips(&session, n);
    let status: StatusReply = decode(
        rt.block_on(query(&session, "pfc/coman23/status", Vec::new()))
            .as_bytes(),
    )
    .unwrap();
    drop(service);

    // The same against the node started in this process (no process boundary).
    let inproc_port = port + 2;
    let mut config = pfc_service::node::NodeConfig::new(
        pfc_dynamics::models::coman23(),
        pfc_service::node::default_stack(),
    );
    config.zenoh.listen = vec![ep(inproc_port)];
    if low {
        config.zenoh.cfg = low_cfg.iter().map(|s| s.to_string()).collect();
    }
    config.settings.diagnostics_every = 0;
    let node = rt.block_on(pfc_service::node::start(config)).unwrap();
    let inproc = zenoh::open(tune(peer(&[], &[ep(inproc_port)])))
        .wait()
        .unwrap();
    rt.block_on(wait_alive(&inproc, "pfc/coman23/alive/service"));
    let inproc_rtt = round_trips(&inproc, n);
    inproc.close().wait().unwrap();
    rt.block_on(node.close());

    // Baseline: the same loop against a bare echo (a subscriber that republishes each payload
    // from its callback) in another session, so the figures above split into Zenoh's share
    // and the service's (decode, checks, control step, encode).
    let echo_port = port + 1;
    let echo = zenoh::open(tune(peer(&[ep(echo_port)], &[])))
        .wait()
        .unwrap();
    let echo_pub = echo
        .declare_publisher("pfc/echo/torque")
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .priority(zenoh::qos::Priority::RealTime)
        .express(true)
        .wait()
        .unwrap();
    echo.declare_subscriber("pfc/echo/state")
        .callback(move |s| {
            echo_pub.put(s.payload().clone()).wait().unwrap();
        })
        .background()
        .wait()
        .unwrap();
    session.close().wait().unwrap();
    let session = zenoh::open(tune(peer(&[], &[ep(echo_port)])))
        .wait()
        .unwrap();
    let ping = session
        .declare_publisher("pfc/echo/state")
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .priority(zenoh::qos::Priority::RealTime)
        .express(true)
        .wait()
        .unwrap();
    let pong = session
        .declare_subscriber("pfc/echo/torque")
        .wait()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let (q, v, w) = standing(&pfc_dynamics::models::coman23());
    let (warmup, mut buf) = (200, Vec::new());
    let mut echo_rtt = Vec::with_capacity(n);
    for k in 1..=(warmup + n) as u64 {
        let s = state(k, &q, &v, &w);
        let start = Instant::now();
        encode_into(&s, &mut buf);
        ping.put(buf.as_slice()).wait().unwrap();
        pong.recv_timeout(Duration::from_secs(2))
            .unwrap()
            .expect("an echo within 2 s");
        if k as usize > warmup {
            echo_rtt.push(start.elapsed().as_secs_f64() * 1e6);
        }
    }
    session.close().wait().unwrap();
    echo.close().wait().unwrap();
    echo_rtt.sort_by(f64::total_cmp);
    let summary = serde_json::json!({
        "round_trips": n,
        "lowlatency_transport": low,
        "round_trip_us": {"p50": pct(&rtt, 0.5), "p99": pct(&rtt, 0.99), "max": rtt[n - 1]},
        "in_process_service_round_trip_us": {"p50": pct(&inproc_rtt, 0.5), "p99": pct(&inproc_rtt, 0.99), "max": inproc_rtt[n - 1]},
        "zenoh_echo_round_trip_us": {"p50": pct(&echo_rtt, 0.5), "p99": pct(&echo_rtt, 0.99), "max": echo_rtt[n - 1]},
        "service_step_us": {"p50": status.timing.p50_us, "p99": status.timing.p99_us, "max": status.timing.max_us},
        "state_bytes": encode(&state(1, &q, &v, &w)).len(),
    });
    println!("{summary}");
    if let Ok(path) = std::env::var("PFC_LATENCY_JSON") {
        std::fs::write(path, format!("{summary:#}\n")).unwrap();
    }
}
