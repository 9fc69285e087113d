//! `pfc demo`, the README's main command, as a user runs it: the service and the sim as two
//! Zenoh sessions over loopback, the summary as a table and as JSON, the same figures as the
//! in-process run.

use std::process::Command;

fn pfc(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pfc"))
        .args(args)
        .output()
        .expect("pfc runs")
}

/// The summary's fields that do not depend on timing.
const EXACT: [&str; 17] = [
    "steps",
    "normal_force_rmse_n",
    "normal_force_samples",
    "force_rmse_n",
    "force_samples",
    "force_rows",
    "com_samples",
    "max_force_jump_by_sensor_n",
    "measured_periods",
    "clipped_steps",
    "com_rmse_mm",
    "max_force_jump_n",
    "max_torque_jump_nm",
    "min_corner_force_n",
    "max_foot_slip_mm",
    "peak_normal_force_n",
    "passed",
];

fn demo_matches_in_process(name: &str) {
    let json = std::env::temp_dir().join(format!("pfc-demo-{name}-{}.json", std::process::id()));
    let out = pfc(&["demo", name, "--json", json.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains(&format!("{name}: PASSED (lock-step")),
        "{stdout}"
    );
    for row in [
        "normal-row force RMSE, held (N)",
        "worst row's force RMSE, ramps incl. (N)",
        "(normal): whole / held (N)",
        "COM RMSE (mm)",
        "loop rate (Hz)",
        "round trip",
    ] {
        assert!(stdout.contains(row), "{row} missing:\n{stdout}");
    }
    let remote: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let _ = std::fs::remove_file(&json);
    let scenario = pfc_sim::scenario::Scenario::load(name).unwrap();
    let local = pfc_sim::runner::run(&scenario, pfc_sim::runner::Series(None)).unwrap();
    let local = serde_json::to_value(&local).unwrap();
    for key in EXACT {
        assert_eq!(remote[key], local[key], "{name}: {key}");
    }
    assert_eq!(remote["link"]["mode"], "lock_step");
    assert_eq!(remote["link"]["torques"], local["steps"]);
    assert!(remote["link"]["loop_hz"].as_f64().unwrap() > 0.0);
}

#[test]
fn demo_wall_passes_with_the_in_process_figures() {
    demo_matches_in_process("wall");
}

#[test]
fn demo_switch_passes_with_the_in_process_figures() {
    demo_matches_in_process("switch");
}

#[test]
fn demo_of_an_unknown_scenario_says_so() {
    let out = pfc(&["demo", "no_such_scenario"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.starts_with("pfc: error:"), "{err}");
    assert!(err.contains("no_such_scenario"), "{err}");
}
