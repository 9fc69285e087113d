//! `pfc sweep` as a user runs it: the table on stdout, every cell in `--json`, and the figures
//! of the robustness goals (±10 % link errors: the normal row within 0.01 N and the foot's force
//! within 2 N a step with the feedback; eq. (2) alone 0.4 N off); a bad `--errors` refused.

use std::process::Command;

fn pfc(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_pfc"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

#[test]
fn the_sweep_prints_the_table_and_writes_every_cell() {
    let json = std::env::temp_dir().join(format!("pfc-sweep-{}.json", std::process::id()));
    let (code, out, err) = pfc(&[
        "sweep",
        "switch_model_error",
        "--errors",
        "0,10",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let rows: Vec<&str> = out.lines().filter(|l| l.starts_with("| switch")).collect();
    assert_eq!(rows.len(), 8, "{out}");
    let cells: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    std::fs::remove_file(&json).ok();
    assert_eq!(cells.len(), 8);
    let cell = |error: f64, law: &str| {
        cells
            .iter()
            .find(|c| c["error"] == error && c["law"] == law)
            .unwrap_or_else(|| panic!("no cell {error} {law}"))
    };
    let fb = cell(0.1, "feedback");
    assert_eq!(fb["passed"], true, "{fb}");
    assert!(fb["normal_force_rmse_n"].as_f64().unwrap() <= 0.01, "{fb}");
    assert!(fb["max_force_jump_n"].as_f64().unwrap() <= 2.0, "{fb}");
    assert!(fb["min_corner_force_n"].as_f64().unwrap() > 1.0, "{fb}");
    let ff = cell(0.1, "feed_forward");
    assert_eq!(ff["passed"], false);
    assert!(ff["normal_force_rmse_n"].as_f64().unwrap() > 0.1, "{ff}");
    // With an exact model the paper's law meets its figure too.
    assert_eq!(cell(0.0, "feed_forward")["passed"], true);
    assert!(
        out.contains("| switch_model_error | ±10 % | partial force + feedback | 0.0035 |"),
        "{out}"
    );
}

#[test]
fn a_bound_of_100_percent_is_refused() {
    let (code, _, err) = pfc(&["sweep", "wall_model_error", "--errors", "5,100"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--errors: 100 % is not a bound in [0, 100)"),
        "{err}"
    );
}
