//! A real run of the wall scenario (the paper's Test 1, shortened to 4.6 s: the hand is sent
//! to the wall at 2 s, touches it at about 3.1 s, and its force ramps to 20 N over 1 s) by the
//! real service node and the real sim node (`pfc_sim::node::ZenohLink`) over loopback, recorded
//! by `pfc_cli::record::Recording` on a session of its own into an `.rrd` file, as `pfc demo
//! wall --rrd FILE` does; the file is then decoded with the rerun crate's own decoder and
//! checked: entity paths, number of samples, the 20 N target, the blueprint.

use std::time::Duration;

use pfc_cli::commands::demo::run_scenario_recorded;
use pfc_cli::record::{RecordOptions, Sink};
use pfc_sim::node::Pacing;
use pfc_sim::scenario::Scenario;
use pfc_tests::rrd::read_rrd;

const DURATION: f64 = 4.6;
/// Traces and diagnostics of the run (one of each per control step, as the demo's service
/// publishes them), and the robot's poses drawn (100 a second of sim time).
const TRACES: u64 = 4600;
const DIAGNOSTICS: u64 = 4600;
const POSES: u64 = 460;
/// Diagnostics a second of sim time.
const DIAGNOSTICS_HZ: f64 = 1000.0;

#[test]
fn a_wall_run_over_zenoh_is_saved_and_reads_back() {
    let mut scenario = Scenario::load("wall").unwrap();
    scenario.duration = DURATION;
    let changes = scenario.events.iter().filter(|e| e.t <= DURATION).count() as u64;
    let dir = std::env::temp_dir().join(format!("pfc-record-wall-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join("wall.rrd");
    let opts = RecordOptions {
        scene_timeout: Duration::from_millis(200),
        ..RecordOptions::default()
    };
    let (summary, rec) = run_scenario_recorded(
        &scenario,
        Pacing::LockStep,
        true,
        Some((Sink::Rrd(rrd.clone()), opts)),
        |_| {},
    )
    .unwrap();
    let rec = rec.expect("a recording");
    assert!(
        summary.refused_events.is_empty(),
        "{:?}",
        summary.refused_events
    );
    assert_eq!(rec.malformed, 0, "{rec:?}");
    assert_eq!(rec.invalid, 0, "{rec:?}");
    assert_eq!(rec.log_errors, 0, "{rec:?}");
    assert_eq!(rec.scenes, 1, "{rec:?}");
    assert_eq!(rec.traces, TRACES, "{rec:?}");
    assert_eq!(rec.diagnostics, DIAGNOSTICS, "{rec:?}");
    // 100 poses per second of sim time.
    assert!(rec.poses.abs_diff(POSES) <= 1, "{} poses", rec.poses);

    let file = read_rrd(&rrd);
    assert_eq!(file.recordings.len(), 1);
    for t in ["sim_time", "step"] {
        assert!(file.timelines.contains(t), "timelines {:?}", file.timelines);
    }
    let e = |path: &str| {
        file.entities
            .get(path)
            .unwrap_or_else(|| panic!("no entity {path} in {:?}", file.entities.keys()))
    };

    // The 3D scene: planes, links (static shapes, a pose per 10 ms), contacts, COM.
    for plane in ["world/planes/ground", "world/planes/wall"] {
        assert!(e(plane).statics >= 1, "{plane}");
        assert!(e(plane)
            .components
            .iter()
            .any(|c| c.starts_with("Boxes3D:")));
    }
    for link in ["pelvis", "torso", "r_forearm", "l_foot", "r_shank"] {
        let pose = e(&format!("world/robot/{link}"));
        assert!(
            (pose.temporal as u64).abs_diff(POSES) <= 1,
            "{link}: {} poses",
            pose.temporal
        );
        assert!(pose.components.contains("Transform3D:quaternion"));
        let visual = e(&format!("world/robot/{link}/visual_0"));
        assert!(visual.statics >= 1, "{link} visual");
    }
    for sensor in ["l_foot", "r_foot", "r_hand"] {
        assert_eq!(
            e(&format!("world/contacts/{sensor}")).temporal as u64,
            TRACES
        );
        assert_eq!(
            e(&format!("world/contacts/{sensor}/measured")).temporal as u64,
            TRACES
        );
    }
    // Plots: every force-controlled row of the hand, target and measured, from the contact
    // (made when the hand touches, after 3 s) to the end of the run, where the target is 20 N.
    let target = e("plots/force/r_hand/row0/target");
    let (t0, v0) = &target.scalars[0];
    let t0 = t0.unwrap();
    assert!((3.0..3.5).contains(&t0), "contact made at {t0} s");
    assert!(
        v0[0] < 20.0,
        "the target ramps up from the measured force: {v0:?}"
    );
    let samples = ((DURATION - t0) * DIAGNOSTICS_HZ).round() as usize;
    assert!(
        target.scalars.len().abs_diff(samples) <= 1,
        "{} samples, expected {samples}",
        target.scalars.len()
    );
    let (t_end, v_end) = target.scalars.last().unwrap();
    assert!(t_end.unwrap() > DURATION - 0.011);
    assert_eq!(v_end.as_slice(), [20.0]);
    // The target arrow in 3D, drawn with every target.
    assert_eq!(
        e("world/contacts/r_hand/target").temporal,
        target.scalars.len()
    );
    let measured = e("plots/force/r_hand/row0/measured");
    let (_, m_end) = measured.scalars.last().unwrap();
    assert!(
        (m_end[0] - 20.0).abs() < 0.5,
        "measured {m_end:?} N at the end"
    );
    for row in ["row1", "row2"] {
        let t = e(&format!("plots/force/r_hand/{row}/target"));
        assert_eq!(t.scalars.last().unwrap().1.as_slice(), [0.0]);
    }
    for p in [
        "plots/com/x",
        "plots/com/y",
        "plots/com/x_target",
        "plots/task_error/com",
        "plots/timing/compute_us",
        "plots/margins/l_foot/friction_n",
        "plots/margins/r_foot/normal_n",
        "plots/qp/violation_n",
        "plots/qp/active",
    ] {
        assert_eq!(e(p).scalars.len() as u64, DIAGNOSTICS, "{p}");
    }
    // The certificate's margins: both feet carry the robot, inside their friction cones; no
    // sole is configured, so there is no CoP margin.
    for foot in ["l_foot", "r_foot"] {
        let (_, n) = e(&format!("plots/margins/{foot}/normal_n"))
            .scalars
            .last()
            .unwrap()
            .clone();
        let (_, f) = e(&format!("plots/margins/{foot}/friction_n"))
            .scalars
            .last()
            .unwrap()
            .clone();
        assert!(
            n[0] > 100.0 && f[0] > 0.5 * n[0],
            "{foot}: normal {n:?} N, margin {f:?} N"
        );
        assert!(!file
            .entities
            .contains_key(&format!("plots/margins/{foot}/cop_m")));
    }
    assert!(e("plots/qp/violation_n")
        .scalars
        .iter()
        .all(|(_, v)| v[0] <= 1e-9));
    // Torques: one entity, 23 joints per sample, the applied torque of every trace (not the
    // diagnostics', though the first one is published before the first trace).
    let tau = e("plots/torque");
    assert_eq!(tau.scalars.len() as u64, TRACES);
    assert!(tau.scalars.iter().all(|(_, v)| v.len() == 23));
    assert!(tau.components.iter().any(|c| c.starts_with("SeriesLines:")));
    assert_eq!(e("plots/timing/latency_us").scalars.len() as u64, TRACES);

    // Events: the scene, every scenario change, the hand touching and its contact made.
    let run = e("events/run");
    assert!(
        run.texts[0].starts_with("scene: scenario wall, robot coman23"),
        "{:?}",
        run.texts
    );
    assert_eq!(run.texts.len() as u64, 1 + changes, "{:?}", run.texts);
    let contacts = &e("events/contacts").texts;
    assert!(
        contacts
            .iter()
            .any(|t| t.starts_with("contact r_hand made")),
        "{contacts:?}"
    );
    assert!(
        contacts.iter().any(|t| t == "sensor r_hand touches"),
        "{contacts:?}"
    );
    assert!(!file.entities.contains_key("events/warnings"));

    // The blueprint store came with the file.
    assert!(file.blueprint_chunks > 0);
    assert!(file
        .blueprint_entities
        .iter()
        .any(|p| p.contains("viewport")));

    let _ = std::fs::remove_dir_all(&dir);
}
