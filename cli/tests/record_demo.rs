//! What `pfc demo --rrd FILE` does: the real service node and the real sim node
//! (`pfc_sim::node::ZenohLink`) as separate Zenoh sessions on loopback, and a
//! `pfc_cli::record::Recording` on a third, which the sim connects to. The `.rrd` is read
//! back: the scene and traces came from the sim, the diagnostics from the service.

use std::time::Duration;

use pfc_cli::record::{RecordOptions, Recording, Sink};
use pfc_cli::DemoService;
use pfc_sim::node::ZenohLink;
use pfc_sim::runner::{run_with, Series};
use pfc_sim::scenario::Scenario;
use pfc_tests::rrd::read_rrd;

#[test]
fn the_demo_run_of_the_switch_scenario_is_recorded_from_the_real_nodes() {
    let mut scenario = Scenario::load("switch").unwrap();
    scenario.duration = 1.0;
    let (sim, q0, v0) = scenario.build().unwrap();
    let service = DemoService::start(&scenario).unwrap();
    let dir = std::env::temp_dir().join(format!("pfc-record-demo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join("switch.rrd");
    let mut cfg = service.link_config();
    let recording = Recording::start(
        &[service.endpoint()],
        &cfg.keys,
        Sink::Rrd(rrd.clone()),
        RecordOptions {
            scene_timeout: Duration::from_millis(100),
            ..RecordOptions::default()
        },
    )
    .unwrap();
    cfg.zenoh.connect.push(recording.endpoint().to_string());
    // Let the recording's session meet the service's before the run starts.
    std::thread::sleep(Duration::from_millis(300));
    let mut link = ZenohLink::connect(cfg, &scenario, &sim, &q0, &v0).unwrap();
    let summary = run_with(&scenario, sim, &mut link, Series(None)).unwrap();
    link.close();
    let steps = (scenario.duration * scenario.control_hz).round() as u64;
    // Scene, a trace per step, diagnostics every 10th step, an event per scenario change
    // applied by then.
    let at_least = 1 + steps + steps / 10;
    assert!(
        recording.wait_for(at_least, Duration::from_secs(10)),
        "received {} of at least {at_least}",
        recording.progress().received()
    );
    let rec = recording.finish().unwrap();
    service.stop();
    assert!(summary.refused_events.is_empty());
    assert_eq!(rec.malformed, 0, "{rec:?}");
    assert_eq!(rec.invalid, 0, "{rec:?}");
    assert_eq!(rec.scenes, 1, "{rec:?}");
    assert_eq!(rec.traces, steps, "{rec:?}");
    assert!(rec.diagnostics >= steps / 10, "{rec:?}");

    let file = read_rrd(&rrd);
    let e = |p: &str| {
        file.entities
            .get(p)
            .unwrap_or_else(|| panic!("no {p} in {:?}", file.entities.keys()))
    };
    assert!(e("events/run").texts[0].starts_with("scene: scenario switch, robot coman23"));
    assert_eq!(e("world/robot/pelvis").temporal as u64, steps / 10);
    assert!(e("world/planes/ground").statics >= 1);
    // The applied torque of every step, from its trace, whatever the order in which the
    // service's diagnostics and the sim's traces arrived.
    let tau = e("plots/torque").scalars.len() as u64;
    assert_eq!(tau, steps, "torque samples");
    assert!(e("plots/timing/latency_us").scalars.len() as u64 >= steps - 1);
    assert!(e("plots/timing/compute_us").scalars.len() as u64 >= steps / 10);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn pfc_demo_with_rrd_writes_a_recording() {
    let dir = std::env::temp_dir().join(format!("pfc-record-demo-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The wall scenario cut at 0.5 s.
    let mut scenario: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../sim/scenarios/wall.json"
        ))
        .unwrap(),
    )
    .unwrap();
    scenario["duration"] = 0.5.into();
    let file = dir.join("wall.json");
    std::fs::write(&file, scenario.to_string()).unwrap();
    let rrd = dir.join("wall.rrd");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_pfc"))
        .args(["demo", file.to_str().unwrap(), "--quiet", "--rrd"])
        .arg(&rrd)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    // Too short to pass the scenario's checks (exit 1), but no error (exit 2).
    assert!(matches!(out.status.code(), Some(0 | 1)), "{stderr}");
    // 0.5 s at 1 kHz: a trace and a diagnostics message per step, none lost at the end.
    assert!(
        stderr.contains("recorded 1001 messages (500 traces, 500 diagnostics, 0 events)")
            && stderr.contains(" 0 malformed"),
        "{stderr}"
    );
    let file = read_rrd(&rrd);
    // One applied torque per step, the last step's included (it once read 500 or 502: the
    // diagnostics' torque was plotted until the first trace came, so the count depended on
    // which publisher's message arrived first).
    let tau = &file.entities["plots/torque"].scalars;
    assert_eq!(tau.len(), 500);
    for (k, (t, values)) in tau.iter().enumerate() {
        let t = t.expect("on the sim_time timeline");
        assert!((t - k as f64 * 1e-3).abs() < 1e-6, "sample {k} at {t} s");
        assert_eq!(values.len(), 23);
    }
    assert_eq!(file.entities["world/robot/pelvis"].temporal, 50);
    assert!(file.blueprint_chunks > 0);
    let _ = std::fs::remove_dir_all(&dir);
}
