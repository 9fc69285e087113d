//! The paper's tests with MuJoCo as the plant (plants/mujoco/): `pfc-service` and the Python
//! MuJoCo node as separate processes over Zenoh (loopback tcp, lock-step), on coman23 and on
//! IIT's CoMan.
//!
//! Needs the venv of plants/mujoco/requirements.txt, at `$PFC_MUJOCO_VENV` (default
//! `/var/tmp/venv-mujoco`); each test is skipped, saying so, when it is absent (and the CoMan
//! ones when `../shared/robots/coman` is absent). Create it with
//!
//! ```sh
//! python3 -m venv /var/tmp/venv-mujoco
//! /var/tmp/venv-mujoco/bin/pip install -r plants/mujoco/requirements.txt
//! ```

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use pfc_tests::procs::{endpoint, free_port, wait_listening, Proc};

const REPO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

fn python() -> Option<PathBuf> {
    let venv = std::env::var_os("PFC_MUJOCO_VENV")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/var/tmp/venv-mujoco"));
    let py = venv.join("bin/python");
    if py.exists() {
        Some(py)
    } else {
        eprintln!(
            "SKIPPED: no MuJoCo venv at {} (set PFC_MUJOCO_VENV, or create it: python3 -m venv \
             /var/tmp/venv-mujoco && /var/tmp/venv-mujoco/bin/pip install -r \
             plants/mujoco/requirements.txt)",
            venv.display()
        );
        None
    }
}

/// Runs `scenario` (a file under sim/scenarios) with the service on `robot` and MuJoCo as the
/// plant, with the node's extra `args`; returns the summary, or None when skipped.
fn run_mujoco(scenario: &str, robot: &str, args: &[&str]) -> Option<serde_json::Value> {
    let py = python()?;
    let repo = Path::new(REPO);
    let robot_arg = if robot == "coman23" {
        robot.to_string()
    } else {
        let urdf = repo.join(robot);
        if !urdf.exists() {
            eprintln!("SKIPPED: {} is absent", urdf.display());
            return None;
        }
        urdf.to_string_lossy().into_owned()
    };
    let port = free_port();
    let ep = endpoint(port);
    let service = Proc::spawn(
        "pfc-service",
        &[
            "--robot",
            &robot_arg,
            "--prefix",
            "pfc/mujoco",
            "--listen",
            &ep,
        ],
    );
    wait_listening(port);
    let json = std::env::temp_dir().join(format!("pfc-mujoco-{}-{port}.json", std::process::id()));
    let log = json.with_extension("log");
    let file = std::fs::File::create(&log).expect("a log file");
    let mut child = Command::new(&py)
        .arg(repo.join("plants/mujoco/pfc_mujoco.py"))
        .arg(repo.join("sim/scenarios").join(scenario))
        .args(["--connect", &ep, "--prefix", "pfc/mujoco", "--json"])
        .arg(&json)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::from(file))
        .spawn()
        .expect("starting the MuJoCo plant");
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("try_wait") {
            break status;
        }
        if start.elapsed() > Duration::from_secs(600) {
            let _ = child.kill();
            panic!(
                "the MuJoCo plant did not finish {scenario} within 600 s:\n{}",
                std::fs::read_to_string(&log).unwrap_or_default()
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let plant_log = std::fs::read_to_string(&log).unwrap_or_default();
    let _ = std::fs::remove_file(&log);
    // 0: passed, 1: a threshold failed (the summary says which); anything else is an error.
    assert!(
        matches!(status.code(), Some(0 | 1)),
        "the MuJoCo plant failed on {scenario} ({status}):\n{plant_log}\nservice:\n{}",
        service.log()
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("the summary")).unwrap();
    let _ = std::fs::remove_file(&json);
    assert_eq!(summary["link"]["mode"], "lock_step");
    assert_eq!(summary["link"]["missing_reports"], 0);
    eprintln!(
        "{scenario}: {}",
        serde_json::to_string(&serde_json::json!({
            "passed": summary["passed"],
            "failures": summary["failures"],
            "normal_force_rmse_n": summary["normal_force_rmse_n"],
            "force_rmse_n": summary["force_rmse_n"],
            "force_rows": summary["force_rows"],
            "com_rmse_mm": summary["com_rmse_mm"],
            "max_force_jump_n": summary["max_force_jump_n"],
            "min_corner_force_n": summary["min_corner_force_n"],
            "max_foot_slip_mm": summary["max_foot_slip_mm"],
        }))
        .unwrap()
    );
    Some(summary)
}

fn assert_passed(scenario: &str, s: &serde_json::Value) {
    assert_eq!(s["passed"], true, "{scenario} in MuJoCo: {}", s["failures"]);
    let steps = s["steps"].as_u64().unwrap();
    assert_eq!(s["link"]["torques"].as_u64(), Some(steps));
}

#[test]
fn switch_coman23_in_mujoco() {
    if let Some(s) = run_mujoco("switch.json", "coman23", &[]) {
        assert_passed("switch", &s);
    }
}

#[test]
fn wall_coman23_in_mujoco() {
    if let Some(s) = run_mujoco("wall.json", "coman23", &[]) {
        assert_passed("wall", &s);
    }
}

#[test]
fn switch_coman_iit_in_mujoco() {
    if let Some(s) = run_mujoco(
        "coman/switch.json",
        "../shared/robots/coman/coman_no_forearms.urdf",
        &[],
    ) {
        assert_passed("coman/switch", &s);
    }
}

#[test]
fn wall_coman_iit_in_mujoco() {
    if let Some(s) = run_mujoco(
        "coman/wall.json",
        "../shared/robots/coman/coman_no_forearms.urdf",
        &[],
    ) {
        assert_passed("coman/wall", &s);
    }
}
