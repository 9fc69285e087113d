//! A fall is a verdict, not a crash: a run whose robot falls ends there with a summary that
//! says when and why (`Summary::fall`, the first failure), the exit status 3, and the JSON
//! written; a run that stands has no fall.

use std::process::Command;

use pfc_sim::runner::{exit_code, run, FallKind, Series};
use pfc_sim::scenario::Scenario;

/// `switch` standing for `duration` s, nothing else happening.
fn standing(duration: f64) -> Scenario {
    let mut s = Scenario::load("switch").unwrap();
    s.duration = duration;
    s.events.clear();
    s
}

/// [`standing`], its soles 0.3 m above the ground: 0.25 s of free fall.
fn dropped(duration: f64) -> Scenario {
    let mut s = standing(duration);
    for p in &mut s.planes {
        if p.name == "ground" {
            p.point[2] = -0.3;
        }
    }
    s
}

#[test]
fn a_robot_dropped_from_above_the_ground_falls() {
    let s = dropped(2.0);
    let summary = run(&s, Series(None)).unwrap();
    let fall = summary.fall.as_ref().expect("a fall");
    // The controller, which believes both feet are on the ground, spins the robot in the air:
    // it tilts over before the 0.2 s of lost support (or the ground, at 0.25 s) are reached.
    assert_eq!(fall.kind, FallKind::Tilt, "{fall:?}");
    assert!(fall.t < 0.2, "{fall:?}");
    assert!(fall.why.contains("tilted"), "{fall:?}");
    assert!(!summary.passed);
    assert!(
        summary.failures[0].starts_with(&format!("fell at t = {:.3} s: ", fall.t)),
        "{:?}",
        summary.failures
    );
    assert_eq!(exit_code(&summary), 3);
}

#[test]
fn a_robot_that_stands_has_no_fall() {
    // (Its thresholds fail: `switch` without its events has no force row to hold.)
    let summary = run(&standing(1.0), Series(None)).unwrap();
    assert_eq!(summary.fall, None);
    assert!(summary.failures.iter().all(|f| !f.starts_with("fell")));
    assert_eq!(exit_code(&summary), 1);
}

#[test]
fn pfc_scenario_writes_the_summary_of_a_fall_and_exits_3() {
    let s = dropped(1.0);
    let dir = std::env::temp_dir().join(format!("pfc-fall-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("dropped.json");
    std::fs::write(&file, serde_json::to_string(&s).unwrap()).unwrap();
    let json = dir.join("summary.json");
    let series = dir.join("series.jsonl");
    let out = Command::new(env!("CARGO_BIN_EXE_pfc-scenario"))
        .arg(&file)
        .arg("--json")
        .arg(&json)
        .arg("--series")
        .arg(&series)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(summary["fall"]["kind"], "tilt");
    assert_eq!(summary["passed"], false);
    // The series ends at the fall, and carries the plant's q and v.
    let text = std::fs::read_to_string(&series).unwrap();
    let last: serde_json::Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    assert_eq!(last["t"], summary["fall"]["t"]);
    assert_eq!(last["q"].as_array().unwrap().len(), 30);
    assert_eq!(last["v"].as_array().unwrap().len(), 29);
    let _ = std::fs::remove_dir_all(&dir);
}
