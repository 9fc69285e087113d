//! `pfc dynamics` end to end: the real binary against the Pinocchio fixtures, and its refusals
//! of bad input (a clear message on stderr, exit status 2).

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::{json, Value};

fn fixture(name: &str) -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../dynamics/tests/fixtures")
        .join(name);
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn write_temp(name: &str, doc: &Value) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pfc-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, doc.to_string()).unwrap();
    path
}

fn pfc(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pfc"))
        .args(args)
        .output()
        .expect("pfc runs")
}

fn max_rel_err(a: &Value, b: &Value) -> f64 {
    match (a, b) {
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len());
            x.iter()
                .zip(y)
                .map(|(p, q)| max_rel_err(p, q))
                .fold(0.0, f64::max)
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            (x - y).abs() / y.abs().max(1.0)
        }
        _ => panic!("shape mismatch: {a} vs {b}"),
    }
}

#[test]
fn dynamics_command_agrees_with_pinocchio_on_coman23() {
    let fx = fixture("coman23.json");
    let states: Vec<Value> = fx["states"].as_array().unwrap()[..5]
        .iter()
        .map(|s| json!({"q": s["q"], "v": s["v"], "a": s["a"], "tau": s["tau"]}))
        .collect();
    let input = write_temp("states.json", &json!({ "states": states }));
    let out = pfc(&[
        "dynamics",
        "--robot",
        "coman23",
        "--input",
        input.to_str().unwrap(),
        "--frames",
        "r_sole,l_hand,WaistYaw",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["nq"], 30);
    assert_eq!(doc["nv"], 29);
    assert_eq!(doc["joint_names"], fx["joint_names"]);
    for (k, r) in doc["results"].as_array().unwrap().iter().enumerate() {
        let s = &fx["states"][k];
        for key in [
            "rnea",
            "h",
            "g",
            "mass_matrix",
            "aba",
            "com",
            "com_jacobian",
            "com_drift",
        ] {
            let e = max_rel_err(&r[key], &s[key]);
            assert!(e < 1e-9, "state {k}: {key} off by {e}");
        }
        for frame in ["r_sole", "l_hand", "WaistYaw"] {
            for key in [
                "translation",
                "rotation",
                "jacobian",
                "classical_acceleration",
            ] {
                let e = max_rel_err(&r["frames"][frame][key], &s["frames"][frame][key]);
                assert!(e < 1e-9, "state {k}: {frame} {key} off by {e}");
            }
        }
    }
}

fn refused(doc: &Value, extra: &[&str], expect: &str) {
    let input = write_temp(&format!("bad-{}.json", expect.len()), doc);
    let mut args = vec![
        "dynamics",
        "--robot",
        "coman23",
        "--input",
        input.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let out = pfc(&args);
    assert_eq!(out.status.code(), Some(2), "expected exit 2 for {expect}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(expect),
        "stderr '{stderr}' should mention '{expect}'"
    );
}

#[test]
fn dynamics_command_refuses_bad_input() {
    let mut q = vec![0.0; 30];
    q[6] = 1.0;
    let v = vec![0.0; 29];
    refused(
        &json!({"states": [{"q": q[..29], "v": v, "a": v}]}),
        &[],
        "'q' has 29 values, the robot needs 30",
    );
    let mut bad_quat = q.clone();
    bad_quat[6] = 2.0;
    refused(
        &json!({"states": [{"q": bad_quat, "v": v, "a": v}]}),
        &[],
        "quaternion",
    );
    // JSON has no NaN: a huge exponent parses as infinity.
    let text = format!(
        r#"{{"states": [{{"q": {q:?}, "v": {v:?}, "a": [1e999{}]}}]}}"#,
        ", 0.0".repeat(28)
    );
    let input = write_temp(
        "inf.json",
        &serde_json::from_str::<Value>(&text)
            .unwrap_or(json!({"states": [{"q": q, "v": v, "a": [f64::INFINITY]}]})),
    );
    let out = pfc(&["dynamics", "--input", input.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    refused(
        &json!({"states": [{"q": q, "v": v, "a": v}]}),
        &["--frames", "no_such_frame"],
        "no frame (link or joint) named 'no_such_frame'",
    );
    refused(
        &json!({"states": [{"q": q, "v": v, "a": v, "extra": 1}]}),
        &[],
        "unknown field",
    );
    let broken = write_temp("broken.json", &json!("not a states document"));
    let out = pfc(&["dynamics", "--input", broken.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let out = pfc(&[
        "dynamics",
        "--robot",
        "/no/such.urdf",
        "--input",
        broken.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read URDF file"));
}
