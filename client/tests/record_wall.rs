//! A real run of the wall scenario (the paper's Test 1, shortened to 4.6 s: the hand is sent
//! to the wall at 2 s, touches it at about 3.1 s, and its force ramps to 20 N over 1 s) published over a real
//! Zenoh session on loopback, recorded by `pfc_client::record::Bridge` from another session
//! into an `.rrd` file, which is then decoded with the rerun crate's own decoder and checked:
//! entity paths, number of samples, the 20 N target, the blueprint.

mod record_support;

use std::time::Duration;

use pfc_client::record::{Bridge, RecordOptions, Sink};
use pfc_proto::keys::Keys;
use pfc_tests::loopback::{ep, peer};
use record_support::*;

const DURATION: f64 = 4.6;
/// Traces (one per control step) and diagnostics (one in 10) of the run.
const TRACES: u64 = 4600;
const DIAGNOSTICS: u64 = 460;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_wall_run_over_zenoh_is_saved_and_reads_back() {
    let port = 27631;
    let keys = Keys::for_robot("coman23").unwrap();
    let sim = zenoh::open(peer(&[ep(port)], &[])).await.unwrap();
    let recorder = zenoh::open(peer(&[], &[ep(port)])).await.unwrap();
    // Let the two sessions meet before anything is published.
    tokio::time::sleep(Duration::from_millis(300)).await;

    let dir = std::env::temp_dir().join(format!("pfc-record-wall-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join("wall.rrd");
    let opts = RecordOptions {
        // The scene comes from its put at the start of the run.
        scene_timeout: Duration::from_millis(200),
        ..RecordOptions::default()
    };
    let bridge = Bridge::start(&recorder, &keys, Sink::Rrd(rrd.clone()), opts)
        .await
        .unwrap();
    let progress = bridge.progress();
    // The sim's session publishes only once it sees the recorder's subscribers.
    wait_for_subscribers(&sim, &keys).await;

    let sim_session = sim.clone();
    let k = keys.clone();
    let (summary, published) =
        tokio::task::spawn_blocking(move || run_published("wall", DURATION, sim_session, k))
            .await
            .unwrap();
    assert!(
        summary.refused_events.is_empty(),
        "{:?}",
        summary.refused_events
    );
    let expected = 1 + published.traces + published.diagnostics + published.events;
    assert_eq!(published.traces, TRACES);
    assert_eq!(published.diagnostics, DIAGNOSTICS);
    assert!(
        wait_for(Duration::from_secs(20), || progress.received() >= expected).await,
        "the bridge received {} of {expected} messages",
        progress.received()
    );
    let rec = bridge.finish().await.unwrap();
    assert_eq!(rec.malformed, 0, "{rec:?}");
    assert_eq!(rec.invalid, 0, "{rec:?}");
    assert_eq!(rec.log_errors, 0, "{rec:?}");
    assert_eq!(rec.scenes, 1);
    assert_eq!(rec.traces, published.traces);
    assert_eq!(rec.diagnostics, published.diagnostics);
    assert_eq!(rec.events, published.events);
    // 100 poses per second of sim time.
    assert!(rec.poses.abs_diff(DIAGNOSTICS) <= 1, "{} poses", rec.poses);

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
            (pose.temporal as u64).abs_diff(DIAGNOSTICS) <= 1,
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
    let samples = ((DURATION - t0) * 100.0).round() as usize;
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
    assert_eq!(run.texts.len() as u64, 1 + published.events);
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

    sim.close().await.unwrap();
    recorder.close().await.unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}
