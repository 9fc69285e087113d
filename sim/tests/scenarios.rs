//! The paper's two tests, closed-loop in one process, against their regression thresholds
//! (near what is achieved) and the paper's figures; the hard switch against the jump the
//! paper warns of; the forces gated in time (what the scenario does when); the step-size
//! convergence over whole scenarios, transitions included; metrics that cannot pass without
//! samples or with a misspelt name; clipping; the scenarios on IIT's CoMan when its URDF is
//! present.

use pfc_proto::config::TorqueLimit;
use pfc_sim::runner::{run, Series, Summary};
use pfc_sim::scenario::Scenario;
use serde_json::Value;

fn run_named(name: &str) -> Summary {
    let s = run(&Scenario::load(name).unwrap(), Series(None)).unwrap();
    eprintln!("{name}: {}", serde_json::to_string(&s).unwrap());
    s
}

/// The run's summary and its per-step series.
fn with_series(s: &Scenario) -> (Summary, Vec<Value>) {
    let mut buf = Vec::new();
    let summary = run(s, Series(Some(&mut buf))).unwrap();
    let series = String::from_utf8(buf)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str::<Value>(l).unwrap())
        .collect();
    (summary, series)
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

/// The normal force of `sensor` at each record with `from <= t < to`, as (t, force).
fn normal_force(series: &[Value], sensor: &str, from: f64, to: f64) -> Vec<(f64, f64)> {
    series
        .iter()
        .filter(|r| (from..to).contains(&num(&r["t"])))
        .map(|r| {
            let f = r["normal_forces"]
                .as_array()
                .unwrap()
                .iter()
                .find(|p| p[0] == sensor)
                .unwrap_or_else(|| panic!("no sensor {sensor}"));
            (num(&r["t"]), num(&f[1]))
        })
        .collect()
}

/// The largest `|f − target|` over the samples, and where.
fn worst(samples: &[(f64, f64)], target: f64) -> (f64, f64) {
    assert!(!samples.is_empty(), "no samples in the window");
    samples
        .iter()
        .map(|&(t, f)| (t, (f - target).abs()))
        .fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a })
}

#[test]
fn wall_holds_20_n_within_its_thresholds_and_the_papers_figures() {
    let scenario = Scenario::load("wall").unwrap();
    let (s, series) = with_series(&scenario);
    eprintln!("{}", pfc_sim::runner::table(&scenario, &s));
    assert!(s.passed, "{:?}", s.failures);
    // The paper's figures: force RMSE ≈ 0.01 N at 20 N (the normal row), COM RMSE ≈ 0.6 mm.
    assert_eq!(s.normal_row.as_deref(), Some("r_hand row 0"));
    // Ramps included, the normal row's RMSE is about the paper's figure (0.011 N measured).
    assert!(s.force_rmse_n <= 0.022, "force RMSE {}", s.force_rmse_n);
    assert!(s.held_force_rmse_n <= 0.01, "held {}", s.held_force_rmse_n);
    assert!(s.com_rmse_mm <= 0.6, "COM RMSE {}", s.com_rmse_mm);
    // The hand touches after 2 s and holds its target from ~1 s later to the end (11 s).
    assert!(
        s.held_force_samples >= 6500,
        "the 20 N target was held for {} control steps only",
        s.held_force_samples
    );
    assert!(s.force_samples >= s.held_force_samples + 900, "{s:?}");
    // Three force-controlled rows, each with its ramp and its held phase.
    assert_eq!(s.rows.len(), 3, "{:?}", s.rows);
    for r in &s.rows {
        assert!(r.ramp.samples >= 900 && r.held.samples >= 6500, "{r:?}");
        assert_eq!(r.force_controlled.samples, r.ramp.samples + r.held.samples);
    }
    // In time: no hand force before it reaches the wall, then 20 N from the end of the ramp.
    let (t, e) = worst(&normal_force(&series, "r_hand", 0.0, 2.0), 0.0);
    assert!(e < 1e-9, "the hand pushed {e} N at t = {t} before the wall");
    let (t, e) = worst(&normal_force(&series, "r_hand", 4.0, 11.0), 20.0);
    assert!(e < 0.05, "the hand force was 20 N ± {e} at t = {t}");
}

#[test]
fn switch_makes_and_breaks_contact_without_a_force_jump() {
    let scenario = Scenario::load("switch").unwrap();
    let (s, series) = with_series(&scenario);
    eprintln!("{}", pfc_sim::runner::table(&scenario, &s));
    assert!(s.passed, "{:?}", s.failures);
    assert!(
        s.max_force_jump_n <= 1.0,
        "right foot normal force jumped {} N in one step",
        s.max_force_jump_n
    );
    // In time: the foot unloaded (the break ramps 2.5–4 s), released until 5 s, then pressed
    // and ramped to 100 N (done by 7 s), supporting again from 8 s.
    let (t, e) = worst(&normal_force(&series, "r_foot", 4.0, 5.0), 0.0);
    assert!(e < 1.0, "the released foot carried {e} N at t = {t}");
    let (t, e) = worst(&normal_force(&series, "r_foot", 7.2, 8.0), 100.0);
    assert!(e < 1.0, "the foot carried 100 N ± {e} at t = {t}");
    assert!(
        s.min_corner_force_n > 0.5,
        "a supporting corner lifted ({} N)",
        s.min_corner_force_n
    );
    let hard = run_named("switch_hard");
    assert!(hard.passed, "{:?}", hard.failures);
    assert!(
        hard.max_force_jump_n > 20.0 * s.max_force_jump_n.max(1.0),
        "the hard switch jumped only {} N",
        hard.max_force_jump_n
    );
}

/// The largest differences of two series: COM (m), normal forces (N), torques (N·m).
fn series_difference(a: &[Value], b: &[Value]) -> (f64, f64, f64) {
    assert_eq!(a.len(), b.len());
    let (mut com, mut force, mut tau) = (0.0f64, 0.0f64, 0.0f64);
    let pairs = |x: &Value, y: &Value, key: &str| {
        let (x, y) = (x[key].as_array().unwrap(), y[key].as_array().unwrap());
        assert_eq!(x.len(), y.len(), "{key}");
        x.iter().cloned().zip(y.iter().cloned()).collect::<Vec<_>>()
    };
    for (x, y) in a.iter().zip(b) {
        for (p, q) in pairs(x, y, "com") {
            com = com.max((num(&p) - num(&q)).abs());
        }
        for (p, q) in pairs(x, y, "normal_forces") {
            force = force.max((num(&p[1]) - num(&q[1])).abs());
        }
        for (p, q) in pairs(x, y, "tau") {
            tau = tau.max((num(&p) - num(&q)).abs());
        }
    }
    (com, force, tau)
}

#[test]
fn halving_the_step_changes_whole_scenarios_by_less_than_the_tolerance() {
    // Each whole scenario (its makes, breaks and handovers included), closed loop, at the
    // default step and at half of it.
    for (name, com_tol, force_tol, tau_tol) in
        [("wall", 5e-5, 1.0, 0.5), ("switch", 5e-5, 1.0, 0.5)]
    {
        let a = Scenario::load(name).unwrap();
        let mut b = a.clone();
        b.sim_dt = a.sim_dt / 2.0;
        let ((sa, ra), (sb, rb)) = (with_series(&a), with_series(&b));
        assert!(
            sa.passed && sb.passed,
            "{:?} {:?}",
            sa.failures,
            sb.failures
        );
        let (com, force, tau) = series_difference(&ra, &rb);
        eprintln!(
            "{name}: dt {} vs {}: COM {:.2e} mm, normal force {:.3} N, torque {:.3} N·m",
            a.sim_dt,
            b.sim_dt,
            com * 1e3,
            force,
            tau
        );
        assert!(com < com_tol, "{name}: COM differs by {com} m");
        assert!(
            force < force_tol,
            "{name}: normal forces differ by {force} N"
        );
        assert!(tau < tau_tol, "{name}: torques differ by {tau} N·m");
    }
}

#[test]
fn a_threshold_on_a_metric_without_samples_fails() {
    // Stopped before the hand reaches the wall: no force sample.
    let mut s = Scenario::load("wall").unwrap();
    s.duration = 1.5;
    let r = run(&s, Series(None)).unwrap();
    assert_eq!(r.force_samples, 0);
    assert!(!r.passed);
    assert!(
        r.failures
            .iter()
            .any(|f| f.contains("force RMSE") && f.contains("no samples")),
        "{:?}",
        r.failures
    );
    // Without a COM task's error (the metrics' task removed by an event).
    let mut s = Scenario::load("switch").unwrap();
    s.duration = 1.0;
    s.metrics.settle_time = 0.9;
    s.metrics.thresholds = Default::default();
    s.metrics.thresholds.com_rmse_mm = Some(1.0);
    s.events = vec![serde_json::from_value(serde_json::json!(
        {"t": 0.5, "change": {"op": "remove_task", "task": "com"}}
    ))
    .unwrap()];
    let r = run(&s, Series(None)).unwrap();
    assert_eq!(r.com_samples, 0);
    assert!(
        r.failures
            .iter()
            .any(|f| f.contains("COM RMSE") && f.contains("no samples")),
        "{:?}",
        r.failures
    );
}

#[test]
fn metrics_naming_an_unknown_task_or_sensor_are_refused_at_load() {
    let text = include_str!("../scenarios/wall.json");
    for (key, value, expect) in [
        ("com_task", Value::from("comm"), "com_task 'comm'"),
        (
            "jump_sensors",
            serde_json::json!(["r_fot"]),
            "'r_fot', which is not a sensor",
        ),
        (
            "normal_row",
            serde_json::json!({"contact": "r_hnd", "row": 0}),
            "'r_hnd', which is not a sensor",
        ),
        (
            "normal_row",
            serde_json::json!({"contact": "r_hand", "row": 6}),
            "row 6",
        ),
    ] {
        let mut doc: Value = serde_json::from_str(text).unwrap();
        doc["metrics"][key] = value;
        let err = Scenario::from_json(&doc.to_string())
            .unwrap_err()
            .to_string();
        assert!(err.contains(expect), "{key}: {err}");
    }
    // A force threshold needs the row it is for.
    let mut doc: Value = serde_json::from_str(text).unwrap();
    doc["metrics"].as_object_mut().unwrap().remove("normal_row");
    let err = Scenario::from_json(&doc.to_string())
        .unwrap_err()
        .to_string();
    assert!(err.contains("needs metrics.normal_row"), "{err}");
}

#[test]
fn a_clipped_torque_fails_the_run_unless_the_scenario_allows_it() {
    let mut s = Scenario::load("wall").unwrap();
    s.duration = 1.0;
    s.metrics.thresholds = Default::default();
    s.stack.settings.max_torque = Some(TorqueLimit::All(5.0));
    let r = run(&s, Series(None)).unwrap();
    assert!(r.clipped_steps > 900, "{} clipped steps", r.clipped_steps);
    assert!(
        r.failures.iter().any(|f| f.contains("clipped")),
        "{:?}",
        r.failures
    );
    s.metrics.allow_clipping = true;
    let r = run(&s, Series(None)).unwrap();
    assert!(r.clipped_steps > 900);
    assert!(
        !r.failures.iter().any(|f| f.contains("clipped")),
        "{:?}",
        r.failures
    );
    // The shipped scenarios clip nothing.
    let r = run(&Scenario::load("switch").unwrap(), Series(None)).unwrap();
    assert_eq!(r.clipped_steps, 0);
}

/// IIT's CoMan URDF, when `../shared/robots/coman/` is beside the repository.
fn coman_present() -> bool {
    std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/robots/coman/coman_no_forearms.urdf"
    ))
    .exists()
}

#[test]
fn both_scenarios_meet_their_thresholds_on_iit_coman_when_present() {
    if !coman_present() {
        eprintln!("../shared/robots/coman/coman_no_forearms.urdf is absent: skipped");
        return;
    }
    for name in ["wall", "switch"] {
        let path = format!("{}/scenarios/coman/{name}.json", env!("CARGO_MANIFEST_DIR"));
        let scenario = Scenario::load(&path).unwrap();
        let s = run(&scenario, Series(None)).unwrap();
        eprintln!("coman {name}: {}", pfc_sim::runner::table(&scenario, &s));
        assert!(s.passed, "coman {name}: {:?}", s.failures);
        if name == "wall" {
            assert!(s.held_force_rmse_n <= 0.01 && s.com_rmse_mm <= 0.6);
            assert!(s.held_force_samples > 4000, "{}", s.held_force_samples);
        } else {
            assert!(s.max_force_jump_n <= 1.0);
        }
    }
}
