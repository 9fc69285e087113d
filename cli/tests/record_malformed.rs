//! Bad input to the Rerun bridge is reported and does not stop the recording: malformed and
//! truncated payloads over a real Zenoh session, and well-formed messages that cannot be
//! drawn (wrong lengths, times out of range, a zero quaternion, odd names), fed to the
//! recorder directly. Each recording is read back from its `.rrd`.

use std::time::Duration;

use pfc_cli::record::{Bridge, Kind, RecordOptions, Recorder, Sink};
use pfc_proto::keys::Keys;
use pfc_proto::messages::*;
use pfc_tests::loopback::{ep, peer};
use pfc_tests::loopback::{wait_for, wait_for_subscribers};
use pfc_tests::rrd::read_rrd;

fn trace(seq: u64, t: f64, q: Vec<f64>) -> Trace {
    Trace {
        version: PROTOCOL_VERSION,
        seq,
        t,
        q,
        tau: vec![0.5; 23],
        fallback: false,
        contacts: vec![ContactTrace {
            name: "r_hand".into(),
            point: [0.17, -0.3, 0.46],
            force: [0.0, 20.0, 0.0],
            moment: [0.0; 3],
            touching: true,
        }],
        latency_us: Some(80.0),
    }
}

fn standing_q() -> Vec<f64> {
    let mut q = pfc_dynamics::models::coman23().neutral();
    q[2] = 0.51;
    q.iter().copied().collect()
}

/// Built from JSON (optional fields left out), so that new optional fields need no change here.
fn diagnostics(seq: u64, t: f64) -> Diagnostics {
    let json = serde_json::json!({
        "version": PROTOCOL_VERSION, "seq": seq, "t": t, "q": standing_q(), "tau": vec![0.0; 23],
        "rows": [{"contact": "r_hand", "row": 0, "supporting": false, "direction": [0.0, 1.0, 0.0],
                  "target": 20.0, "measured": 19.9, "held": true}],
        "com": [0.01, 0.0, 0.5], "com_target": [0.01, 0.0, 0.0],
        "tasks": [{"name": "com", "error": 1e-4, "rank": 2}],
        "compute_us": 20.0, "clipped": 0
    });
    decode(json.to_string().as_bytes()).unwrap()
}

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("pfc-record-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A put that a busy machine does not drop (blocking congestion control: the test counts
/// every message; with the default, which may drop, 2 of 31 went missing once in 20 runs beside
/// a build).
async fn put(sim: &zenoh::Session, key: String, payload: Vec<u8>) {
    sim.put(key, payload)
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .await
        .unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_and_truncated_payloads_are_reported_and_the_recording_goes_on() {
    let port = 27632;
    let keys = Keys::for_robot("coman23").unwrap();
    let sim = zenoh::open(peer(&[ep(port)], &[])).await.unwrap();
    let recorder = zenoh::open(peer(&[], &[ep(port)])).await.unwrap();
    tokio::time::sleep(Duration::from_millis(300)).await;
    let rrd = temp("bad.rrd");
    let opts = RecordOptions {
        robot: Some("coman23".into()),
        pose_hz: 0.0,
        ..RecordOptions::default()
    };
    let bridge = Bridge::start(&recorder, &keys, Sink::Rrd(rrd.clone()), opts)
        .await
        .unwrap();
    let progress = bridge.progress();
    // Publish only once the sim's session sees the recorder's subscribers.
    wait_for_subscribers(&sim, &keys).await;

    let good_trace = encode(&trace(1, 0.001, standing_q()));
    let good_diag = encode(&diagnostics(1, 0.001));
    let mut bad: Vec<(String, Vec<u8>)> = vec![
        (keys.trace(), b"not json".to_vec()),
        (keys.trace(), good_trace[..good_trace.len() / 2].to_vec()),
        (keys.trace(), Vec::new()),
        (
            keys.diagnostics(),
            good_diag[..good_diag.len() - 1].to_vec(),
        ),
        (keys.diagnostics(), br#"{"version":9,"seq":1}"#.to_vec()),
        (
            keys.events(),
            br#"{"version":1,"t":1.0,"source":"x","txt":"typo"}"#.to_vec(),
        ),
        (keys.scene(), b"\xff\xfe\x00 binary".to_vec()),
        (keys.trace(), br#"{"version":1,"seq":1,"t":NaN}"#.to_vec()),
        (keys.trace(), br#"{"version":1,"seq":1,"t":1e999}"#.to_vec()),
    ];
    // A big truncated payload too.
    let mut big = encode(&trace(9, 0.009, vec![0.0; 100_000]));
    big.truncate(big.len() - 10);
    bad.push((keys.trace(), big));
    let n_bad = bad.len() as u64;
    // Good, bad, good, ...: every good message after a bad one must still be recorded.
    let mut n_good = 0u64;
    for (k, (key, payload)) in bad.into_iter().enumerate() {
        let seq = k as u64 + 1;
        let t = seq as f64 * 0.01;
        put(&sim, keys.trace(), encode(&trace(seq, t, standing_q()))).await;
        put(&sim, keys.diagnostics(), encode(&diagnostics(seq, t))).await;
        n_good += 2;
        put(&sim, key, payload).await;
    }
    let last = Event {
        version: PROTOCOL_VERSION,
        t: 0.5,
        source: "sim".into(),
        text: "the end".into(),
    };
    put(&sim, keys.events(), encode(&last)).await;
    n_good += 1;
    assert!(
        wait_for(Duration::from_secs(10), || progress.received()
            >= n_good + n_bad)
        .await,
        "received {} of {}",
        progress.received(),
        n_good + n_bad
    );
    let summary = bridge.finish().await.unwrap();
    assert_eq!(summary.malformed, n_bad, "{summary:?}");
    assert_eq!(summary.messages(), n_good, "{summary:?}");
    assert_eq!(summary.traces, n_bad);
    assert_eq!(summary.diagnostics, n_bad);
    assert_eq!(summary.events, 1);
    assert!(summary
        .first_problem
        .as_deref()
        .unwrap()
        .contains("malformed Trace"));

    let file = read_rrd(&rrd);
    let warnings = &file.entities["events/warnings"].texts;
    assert_eq!(warnings.len() as u64, n_bad, "{warnings:?}");
    assert!(warnings
        .iter()
        .any(|w| w.starts_with("trace: malformed Trace")));
    assert!(warnings
        .iter()
        .any(|w| w.starts_with("diagnostics: unsupported protocol version 9")));
    assert!(warnings.iter().any(|w| w.contains("unknown field `txt`")));
    assert_eq!(file.entities["plots/torque"].scalars.len() as u64, n_bad);
    assert_eq!(
        file.entities["plots/force/r_hand/row0/target"]
            .scalars
            .len() as u64,
        n_bad
    );
    assert_eq!(file.entities["world/robot/pelvis"].temporal as u64, n_bad);
    assert_eq!(file.entities["events/run"].texts, ["[sim] the end"]);

    sim.close().await.unwrap();
    recorder.close().await.unwrap();
    let _ = std::fs::remove_file(&rrd);
}

#[test]
fn messages_that_cannot_be_drawn_are_skipped_without_a_panic() {
    let rrd = temp("odd.rrd");
    let stream = rerun::RecordingStreamBuilder::new("pfc-test")
        .save(&rrd)
        .unwrap();
    let opts = RecordOptions {
        robot: Some("coman23".into()),
        pose_hz: 0.0,
        ..RecordOptions::default()
    };
    let mut r = Recorder::new(Sink::Stream(stream).open("pfc-test").unwrap(), opts);
    let mut zero_quat = standing_q();
    zero_quat[3..7].copy_from_slice(&[0.0; 4]);
    let mut unnormalised = standing_q();
    unnormalised[6] = 3.0;
    r.trace(&trace(1, 0.001, vec![0.0; 3])); // wrong length: not drawn
    r.trace(&trace(2, -1.0, standing_q())); // negative time: skipped
    r.trace(&trace(3, 1e300, standing_q())); // time out of range: skipped
    r.trace(&trace(4, 0.004, zero_quat)); // zero quaternion: not drawn
    r.trace(&trace(5, 0.005, unnormalised)); // normalised and drawn
    let mut odd = trace(6, 0.006, standing_q());
    odd.contacts[0].name = "a/b c/ü/../".into();
    odd.contacts[0].force = [1e300, -1e300, 0.0];
    odd.tau = vec![];
    r.trace(&odd);
    let mut d = diagnostics(7, 0.007);
    d.q = vec![1.0; 31];
    d.rows[0].contact = String::new();
    d.tasks[0].name = "/".into();
    r.diagnostics(&d);
    r.scene(&Scene {
        version: PROTOCOL_VERSION,
        scenario: "odd".into(),
        robot: "/no/such/robot.urdf".into(),
        nq: 0,
        nv: 0,
        control_hz: 0.0,
        duration: 0.0,
        lock_step: false,
        planes: vec![PlaneView {
            name: "flat".into(),
            point: [0.0; 3],
            normal: [0.0; 3],
        }],
    });
    r.handle(Kind::Trace, &[0xff; 7]);
    r.handle(Kind::Scene, b"{}");
    let summary = r.finish();
    assert_eq!(summary.traces, 6);
    assert_eq!(summary.diagnostics, 1);
    assert_eq!(summary.malformed, 2);
    // Wrong length, two times, the zero quaternion, the plane (the diagnostics' q is only
    // drawn before any trace, so it is not checked).
    assert_eq!(summary.invalid, 5, "{summary:?}");
    assert_eq!(summary.poses, 2, "{summary:?}");
    assert_eq!(summary.log_errors, 0);

    let file = read_rrd(&rrd);
    assert_eq!(file.entities["world/robot/pelvis"].temporal, 2);
    // The odd name is one entity path part (escaped), not a path of its own.
    let odd: Vec<&String> = file
        .entities
        .keys()
        .filter(|k| k.starts_with("world/contacts/") && !k.contains("r_hand"))
        .collect();
    assert_eq!(odd.len(), 2, "{odd:?}"); // the point and its measured arrow
    assert!(odd.iter().all(|k| k.contains(r"a\/b")), "{odd:?}");
    let warnings = &file.entities["events/warnings"].texts;
    assert!(warnings
        .iter()
        .any(|w| w.contains("q has 3 values, the model 'coman23' takes nq = 30")));
    assert!(warnings
        .iter()
        .any(|w| w.contains("sim time -1 out of range")));
    assert!(warnings.iter().any(|w| w.contains("zero base quaternion")));
    assert!(warnings.iter().any(|w| w.contains("plane 'flat'")));
    let _ = std::fs::remove_file(&rrd);
}
