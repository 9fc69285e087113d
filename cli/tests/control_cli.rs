//! `pfc control` end to end: the real binary on the example stack and states (output shape,
//! the row layout, the force targets and the change applied on time), and its refusals of bad
//! input (a clear message on stderr, exit status 2).

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::{json, Value};

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(path)
}

fn read(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn write_temp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pfc-control-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn pfc_control(stack: &Path, states: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pfc"))
        .args(["control", "--robot", "coman23", "--config"])
        .arg(stack)
        .arg("--input")
        .arg(states)
        .output()
        .expect("pfc runs")
}

fn example_stack() -> PathBuf {
    repo("examples/stacks/two_feet_hand.json")
}

fn example_states() -> PathBuf {
    repo("examples/control_states.json")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("{v} is not an array"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn control_command_runs_the_example() {
    let out = pfc_control(&example_stack(), &example_states());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    let states = read(&example_states());
    assert_eq!(doc["nq"], 30);
    assert_eq!(doc["nv"], 29);
    assert_eq!(doc["joint_names"].as_array().unwrap().len(), 23);
    let results = doc["results"].as_array().unwrap();
    assert_eq!(results.len(), states["states"].as_array().unwrap().len());
    for (k, r) in results.iter().enumerate() {
        assert_eq!(floats(&r["tau"]).len(), 23);
        assert_eq!(floats(&r["qdd"]).len(), 29);
        assert!(floats(&r["tau"]).iter().all(|x| x.is_finite()));
        assert_eq!(r["constraint_damping"], 50.0);
        assert_eq!(r["clipped"], 0, "state {k}: torques clipped");
        assert_eq!(r["tasks"], json!(["com", "posture"]));
        assert_eq!(floats(&r["task_errors"]).len(), 2);
        // Two feet (6 rows each) and the hand (3 rows, all force-controlled), in order.
        let rows = r["rows"].as_array().unwrap();
        assert_eq!(rows.len(), 15);
        for (i, row) in rows.iter().enumerate() {
            let (contact, frame, within) = match i {
                0..6 => ("l_foot", "l_sole", i),
                6..12 => ("r_foot", "r_sole", i - 6),
                _ => ("r_hand", "r_hand", i - 12),
            };
            assert_eq!(row["contact"], contact);
            assert_eq!(row["frame"], frame);
            assert_eq!(row["row"], within);
            assert_eq!(floats(&row["offset"]), [0.0; 3]);
            assert_eq!(row["kind"], if within < 3 { "force" } else { "moment" });
            let d = floats(&row["direction"]);
            assert!((d.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-12);
            let mode = if contact == "r_hand" {
                "force_controlled"
            } else {
                "supporting"
            };
            assert_eq!(row["mode"], mode);
        }
        // The hand's first row is along the wall normal.
        assert_eq!(floats(&rows[12]["direction"]), [0.0, 1.0, 0.0]);
        let f_star = floats(&r["f_f_star"]);
        assert_eq!(f_star.len(), 3);
        assert_eq!(floats(&r["f_s"]).len(), 12);
        for (i, f) in f_star.iter().enumerate() {
            assert_eq!(rows[12 + i]["force"].as_f64().unwrap(), *f);
        }
        // The feet carry the robot's weight (about 31 kg) minus what the hand takes: their
        // normal forces are rows 2 and 8.
        let fz = rows[2]["force"].as_f64().unwrap() + rows[8]["force"].as_f64().unwrap();
        assert!((250.0..350.0).contains(&fz), "state {k}: feet carry {fz} N");
    }
    // The normal force target is 20 N until the change at t = 2 ms ramps it towards 25 N.
    let normal: Vec<f64> = results
        .iter()
        .map(|r| r["f_f_star"][0].as_f64().unwrap())
        .collect();
    assert_eq!(&normal[..3], &[20.0, 20.0, 20.0]);
    assert!(normal[3] > 20.0 && normal[4] > normal[3] && normal[4] < 25.0);
    // The measured wrench of states 3 and 4 is reported along the rows.
    assert_eq!(results[3]["rows"][12]["measured"], 24.6);
    assert!(results[0]["rows"][12].get("measured").is_none());
}

fn refused(stack: &Path, states: &Path, expect: &str) {
    let out = pfc_control(stack, states);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(2),
        "expected exit 2 ({expect}); stderr: {stderr}"
    );
    assert!(out.stdout.is_empty(), "no output on a refusal");
    assert!(
        stderr.contains(expect),
        "stderr '{stderr}' should mention '{expect}'"
    );
}

fn state(q: &[f64], v: &[f64]) -> Value {
    json!({"q": q, "v": v})
}

#[test]
fn control_command_refuses_bad_input() {
    let mut q = vec![0.0; 30];
    q[2] = 0.51;
    q[6] = 1.0;
    let v = vec![0.0; 29];
    let good = write_temp("good.json", &json!({"states": [state(&q, &v)]}).to_string());
    let stack = read(&example_stack());

    // An unknown frame in the stack.
    let mut bad = stack.clone();
    bad["contacts"][2]["frame"] = json!("r_palm");
    let path = write_temp("unknown-frame.json", &bad.to_string());
    refused(&path, &good, "unknown frame 'r_palm'");

    // A stack whose supporting rows cannot hold the base: the feet gone, the hand supporting.
    let mut bad = stack.clone();
    bad["contacts"] = json!([{"name": "r_hand", "frame": "r_hand", "kind": "point"}]);
    let path = write_temp("cannot-hold.json", &bad.to_string());
    refused(
        &path,
        &good,
        "the supporting rows cannot hold the floating base",
    );
    // Nor when every row of the feet is force-controlled.
    let mut bad = stack.clone();
    for c in 0..2 {
        bad["contacts"][c]["force_control"] = json!((0..6)
            .map(|row| json!({"row": row, "target": 0.0}))
            .collect::<Vec<_>>());
    }
    let path = write_temp("all-force.json", &bad.to_string());
    refused(&path, &good, "cannot hold the floating base");

    // A malformed stack.
    let path = write_temp("typo.json", r#"{"contacts": [], "taskz": []}"#);
    refused(&path, &good, "unknown field `taskz`");

    // Wrong q length.
    let path = write_temp(
        "short-q.json",
        &json!({"states": [state(&q, &v), state(&q[..29], &v)]}).to_string(),
    );
    refused(
        &example_stack(),
        &path,
        "state 1: 'q' has 29 values, the robot needs 30",
    );

    // NaN, as Python's json writes it (JSON has none), and a number out of range.
    let text = json!({"states": [state(&q, &v)]})
        .to_string()
        .replacen("0.51", "NaN", 1);
    let path = write_temp("nan.json", &text);
    refused(&example_stack(), &path, "'NaN' is not a finite number");
    let text = json!({"states": [state(&q, &v)]})
        .to_string()
        .replacen("0.51", "1e999", 1);
    let path = write_temp("inf.json", &text);
    refused(&example_stack(), &path, "is not a finite number");

    // A NaN in a measured wrench.
    let text = json!({"states": [{"q": q, "v": v, "wrenches": [
        {"name": "r_hand", "force": [0.0, 7.25, 0.0], "moment": [0.0, 0.0, 0.0]}]}]})
    .to_string()
    .replacen("7.25", "NaN", 1);
    let path = write_temp("nan-wrench.json", &text);
    refused(&example_stack(), &path, "not a finite number");

    // A wrench for no contact, time going back, a change never applied, a refused change.
    let path = write_temp(
        "wrench-name.json",
        &json!({"states": [{"q": q, "v": v, "wrenches": [
            {"name": "l_hand", "force": [0.0, 0.0, 0.0], "moment": [0.0, 0.0, 0.0]}]}]})
        .to_string(),
    );
    refused(
        &example_stack(),
        &path,
        "wrench 'l_hand' names no contact of the stack (contacts: l_foot, r_foot, r_hand)",
    );
    let mut late = state(&q, &v);
    late["t"] = json!(0.5);
    let mut early = state(&q, &v);
    early["t"] = json!(0.1);
    let path = write_temp("time.json", &json!({"states": [late, early]}).to_string());
    refused(&example_stack(), &path, "state 1: t = 0.1 s is before");
    let change = |t: f64, change: Value| json!({"states": [state(&q, &v)], "changes": [{"t": t, "change": change}]});
    let set_force =
        json!({"op": "set_force", "contact": "r_hand", "row": 0, "target": 30.0, "duration": 0.1});
    let path = write_temp("late-change.json", &change(1.0, set_force).to_string());
    refused(&example_stack(), &path, "is after the last state");
    let remove =
        json!({"op": "set_force", "contact": "r_elbow", "row": 0, "target": 30.0, "duration": 0.1});
    let path = write_temp("bad-change.json", &change(0.0, remove).to_string());
    refused(
        &example_stack(),
        &path,
        "change 0 ('set_force' at t = 0 s) was refused: unknown contact 'r_elbow'",
    );

    // No states; a missing file.
    let path = write_temp("empty.json", r#"{"states": []}"#);
    refused(&example_stack(), &path, "the input has no states");
    refused(
        &example_stack(),
        Path::new("/no/such/states.json"),
        "reading /no/such/states.json",
    );
}
