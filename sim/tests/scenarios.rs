//! The paper's two tests, closed-loop in one process, against their figures (and the hard
//! switch against the jump the paper warns of); the step-size convergence test that
//! justifies the default step; the scenarios on IIT's CoMan when its URDF is present.

use pfc_sim::runner::{run, ForceRowSummary, Series, Summary};
use pfc_sim::scenario::Scenario;

fn run_named(name: &str) -> Summary {
    let s = run(&Scenario::load(name).unwrap(), Series(None)).unwrap();
    eprintln!("{name}: {}", serde_json::to_string(&s).unwrap());
    s
}

/// The row of `s`'s force figures for `contact` row `row`.
fn force_row<'a>(s: &'a Summary, contact: &str, row: usize) -> &'a ForceRowSummary {
    s.force_rows
        .iter()
        .find(|r| r.contact == contact && r.row == row)
        .unwrap_or_else(|| panic!("no force row {contact} {row} in {:?}", s.force_rows))
}

#[test]
fn wall_meets_the_papers_figures() {
    let s = run_named("wall");
    assert!(s.passed, "{:?}", s.failures);
    // The paper: force RMSE ≈ 0.01 N at 20 N (one row, the wall's normal), COM RMSE ≈ 0.6 mm.
    let normal = force_row(&s, "r_hand", 0);
    assert!(
        normal.normal,
        "row 0 of the hand is along the wall's normal"
    );
    assert!(
        !force_row(&s, "r_hand", 1).normal && !force_row(&s, "r_hand", 2).normal,
        "the tangential rows are not normal rows"
    );
    assert!(
        normal.held_samples > 6000,
        "the 20 N target was held for {} steps only",
        normal.held_samples
    );
    assert_eq!(s.normal_force_samples, normal.held_samples);
    assert_eq!(s.normal_force_rmse_n, normal.held_rmse_n);
    assert!(s.normal_force_rmse_n <= 0.01, "{}", s.normal_force_rmse_n);
    // Its ramp, 1 s at 1 kHz from the touch (its last step in it or not, as the touch's
    // instant rounds), is in the whole figure and not in the held one.
    let ramp = normal.samples - normal.held_samples;
    assert!((1000..=1001).contains(&ramp), "{normal:?}");
    assert!(normal.rmse_n > normal.held_rmse_n);
    assert!(s.com_rmse_mm <= 0.6, "COM RMSE {}", s.com_rmse_mm);
    assert_eq!(s.com_samples, 10_500, "every step after the 0.5 s settling");
    // The robot leans on the wall: the hand carried its 20 N (it touches nothing else).
    let hand = s
        .peak_normal_force_n
        .iter()
        .find(|(n, _)| n == "r_hand")
        .unwrap()
        .1;
    assert!((hand - 20.0).abs() < 0.5, "peak hand force {hand}");
    assert!(s.min_corner_force_n > 1.0 && s.max_foot_slip_mm < 1.0);
    assert_eq!(s.clipped_steps, 0, "τ is eq. (2)'s at every step");
    // With no jump sensors named, the largest jump is the largest of every sensor's.
    let largest = s
        .max_force_jump_by_sensor_n
        .iter()
        .map(|(_, x)| *x)
        .fold(0.0, f64::max);
    assert_eq!(s.max_force_jump_n, largest);
    // The hand's touch is gentle: a compliant contact's force jumps by its damping times the
    // approach speed, and the hand closes in on the wall at about 0.3 mm/s (the scenario's
    // approach), so no force jumps by 2 N a step (the real-time goal), the touch included:
    // 0.35 N measured (the hand; the feet 0.27 N). Away from impacts (a touch and the 20
    // periods after it) the forces change by hundredths of a newton a step (0.043 N measured).
    assert!(s.max_force_jump_n < 0.4, "{}", s.max_force_jump_n);
    assert!(
        s.max_force_jump_off_impact_n < 0.06,
        "{}",
        s.max_force_jump_off_impact_n
    );
}

/// A torque clipped to the safety limits is not eq. (2)'s: a scenario whose controller clips
/// fails, saying so, unless it allows clipping. The wall, 0.3 s of it, with every joint's torque
/// bounded by 4 N·m (standing needs more at the knees and ankles).
#[test]
fn a_clipped_torque_fails_the_scenario_unless_it_allows_clipping() {
    use pfc_proto::config::TorqueLimit;
    let mut scenario = Scenario::load("wall").unwrap();
    scenario.duration = 0.3;
    scenario.stack.settings.max_torque = Some(TorqueLimit::All(4.0));
    let s = run(&scenario, Series(None)).unwrap();
    eprintln!("clipped at 4 N·m: {} of {} steps", s.clipped_steps, s.steps);
    assert!(s.clipped_steps > 0, "{s:?}");
    assert!(!s.passed);
    let says = |s: &Summary| s.failures.iter().any(|f| f.contains("clipped torque"));
    assert!(says(&s), "{:?}", s.failures);
    scenario.metrics.thresholds.allow_clipping = true;
    let allowed = run(&scenario, Series(None)).unwrap();
    assert_eq!(allowed.clipped_steps, s.clipped_steps, "the same run");
    assert!(!says(&allowed), "{:?}", allowed.failures);
}

/// `(t, the normal force of `sensor`, its row `row`'s record if any)` for each step of a
/// series.
fn sensor_and_row(
    series: &[serde_json::Value],
    sensor: &str,
    row: usize,
) -> Vec<(f64, f64, Option<serde_json::Value>)> {
    series
        .iter()
        .map(|rec| {
            let force = rec["normal_forces"]
                .as_array()
                .unwrap()
                .iter()
                .find(|p| p[0] == sensor)
                .unwrap()[1]
                .as_f64()
                .unwrap();
            let r = rec["rows"]
                .as_array()
                .unwrap()
                .iter()
                .find(|r| r["contact"] == sensor && r["row"] == row)
                .cloned();
            (rec["t"].as_f64().unwrap(), force, r)
        })
        .collect()
}

#[test]
fn switch_makes_and_breaks_contact_without_a_force_jump() {
    let scenario = Scenario::load("switch").unwrap();
    let mut buf = Vec::new();
    let s = run(&scenario, Series(Some(&mut buf))).unwrap();
    eprintln!("switch: {}", serde_json::to_string(&s).unwrap());
    assert!(s.passed, "{:?}", s.failures);
    assert!(
        s.max_force_jump_n <= 1.0,
        "right foot normal force jumped {} N in one step",
        s.max_force_jump_n
    );
    // Only the right foot's jumps count (`jump_sensors`); the left foot's are reported apart.
    let by = |name: &str| {
        s.max_force_jump_by_sensor_n
            .iter()
            .find(|(n, _)| n == name)
            .unwrap()
            .1
    };
    assert_eq!(s.max_force_jump_n, by("r_foot"));
    assert!(by("l_foot") > 0.0);
    // The foot's normal row is force-controlled through the break, the make and the hold at
    // 100 N, then handed over to support at 8 s.
    let r = force_row(&s, "r_foot", 2);
    assert!(r.normal, "{r:?}");
    assert!(
        r.held_samples > 1200,
        "100 N held for {} steps only",
        r.held_samples
    );
    assert!(r.samples > r.held_samples + 2900, "the two ramps: {r:?}");
    // Gated in time, from the series: released (no force) between the break and the make,
    // 100 N while the target is held, supporting after the handover.
    let series: Vec<serde_json::Value> = String::from_utf8(buf)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let steps = sensor_and_row(&series, "r_foot", 2);
    let window = |from: f64, to: f64| steps.iter().filter(move |(t, _, _)| *t >= from && *t < to);
    assert_eq!(window(4.1, 5.0).count(), 900);
    for (t, f, row) in window(4.1, 5.0) {
        // (The foot rests on the ground's spring: 0 to 0.4 mN, against 150 N loaded.)
        assert!(f.abs() < 1e-3, "t = {t}: the released foot carries {f} N");
        assert!(row.is_none(), "t = {t}: the broken contact still has rows");
    }
    assert_eq!(window(6.8, 8.0).count(), 1200);
    for (t, f, row) in window(6.8, 8.0) {
        assert!(
            (f - 100.0).abs() < 0.02,
            "t = {t}: the foot carries {f} N, not 100 N"
        );
        let row = row.as_ref().unwrap();
        assert_eq!(row["supporting"], false, "t = {t}");
        assert_eq!(row["target"], 100.0, "t = {t}");
    }
    for (t, _, row) in window(8.0, 11.0) {
        assert_eq!(row.as_ref().unwrap()["supporting"], true, "t = {t}");
    }
    let hard = run_named("switch_hard");
    assert!(hard.passed, "{:?}", hard.failures);
    assert!(
        hard.max_force_jump_n > 20.0 * s.max_force_jump_n.max(1.0),
        "the hard switch jumped only {} N",
        hard.max_force_jump_n
    );
    // A switch's jump is no impact: leaving out touches does not hide it.
    assert_eq!(hard.max_force_jump_off_impact_n, hard.max_force_jump_n);
}

/// The largest differences between two runs' per-control-step series: COM (m), contact normal
/// forces (N), joint torques (N·m).
fn series_differences(ra: &[serde_json::Value], rb: &[serde_json::Value]) -> (f64, f64, f64) {
    assert_eq!(ra.len(), rb.len());
    let num = |v: &serde_json::Value| v.as_f64().unwrap();
    let (mut com, mut force, mut tau) = (0.0f64, 0.0f64, 0.0f64);
    for (x, y) in ra.iter().zip(rb) {
        for k in 0..3 {
            com = com.max((num(&x["com"][k]) - num(&y["com"][k])).abs());
        }
        for (p, q) in x["normal_forces"]
            .as_array()
            .unwrap()
            .iter()
            .zip(y["normal_forces"].as_array().unwrap())
        {
            force = force.max((num(&p[1]) - num(&q[1])).abs());
        }
        for (p, q) in x["tau"]
            .as_array()
            .unwrap()
            .iter()
            .zip(y["tau"].as_array().unwrap())
        {
            tau = tau.max((num(p) - num(q)).abs());
        }
    }
    (com, force, tau)
}

/// The per-control-step series of a run of `s`.
fn series(s: &Scenario) -> Vec<serde_json::Value> {
    let mut buf = Vec::new();
    run(s, Series(Some(&mut buf))).unwrap();
    String::from_utf8(buf)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .collect()
}

/// The differences (COM m, normal force N, torque N·m) between `a` at its step and at half
/// of it, and between the half and the quarter, printed under `what`.
fn step_halvings(a: &Scenario, what: &str) -> ((f64, f64, f64), (f64, f64, f64)) {
    let mut b = a.clone();
    b.sim_dt = a.sim_dt / 2.0;
    let mut c = a.clone();
    c.sim_dt = a.sim_dt / 4.0;
    let (ra, rb, rc) = (series(a), series(&b), series(&c));
    let (d1, d2) = (series_differences(&ra, &rb), series_differences(&rb, &rc));
    for ((x, y), (com, force, tau)) in [((a, &b), d1), ((&b, &c), d2)] {
        eprintln!(
            "{what}: dt {} vs {}: COM {:.2e} mm, normal force {:.3} N, torque {:.3} N·m",
            x.sim_dt,
            y.sim_dt,
            com * 1e3,
            force,
            tau
        );
    }
    (d1, d2)
}

#[test]
fn halving_the_step_changes_a_two_second_run_by_less_than_the_tolerance() {
    // The wall scenario's first 2 s (standing, then the hand moving out), closed loop, at the
    // default step (1 ms, one step per control period), at half of it and at a quarter: the
    // default against its half within 0.05 mm (COM), 1 N (normal forces, of 150 N per foot),
    // 0.1 N·m (torques), and the half against the quarter closer still (the differences
    // shrink as the step does).
    let ((com, force, tau), (com2, force2, tau2)) =
        step_halvings(&pfc_tests::link::wall(2.0), "first 2 s");
    assert!(com < 5e-5, "COM differs by {com} m");
    assert!(force < 1.0, "normal forces differ by {force} N");
    assert!(tau < 0.1, "torques differ by {tau} N·m");
    assert!(
        com2 < com && force2 < force && tau2 < tau,
        "halving the step again did not bring the runs closer"
    );
}

/// The whole built-in scenario `name` at its step and at half of it within `tol` (COM m,
/// normal forces N, torques N·m); the half against the quarter closer in the COM and the
/// forces.
fn whole_run_halves_within(name: &str, (com_tol, force_tol, tau_tol): (f64, f64, f64)) {
    let ((com, force, tau), (com2, force2, _)) =
        step_halvings(&Scenario::load(name).unwrap(), &format!("whole {name}"));
    assert!(com < com_tol, "COM differs by {com} m");
    assert!(force < force_tol, "normal forces differ by {force} N");
    assert!(tau < tau_tol, "torques differ by {tau} N·m");
    assert!(
        com2 < com && force2 < force,
        "halving the step again did not bring the runs closer"
    );
}

#[test]
fn halving_the_step_changes_the_whole_wall_run_by_less_than_the_tolerance() {
    // The whole wall scenario (the hand's touch on the wall, the 20 N push, the COM shift and
    // back): the COM within 0.01 mm, the normal forces within 1 N, the torques within
    // 0.1 N·m (measured 2026-12-21: 0.0052 mm, 0.60 N, 0.045 N·m; with the touch's impact at
    // about 6 mm/s of an earlier approach, the forces differed by up to 6 N).
    whole_run_halves_within("wall", (1e-5, 1.0, 0.1));
}

#[test]
fn halving_the_step_changes_the_whole_switch_run_by_less_than_the_tolerance() {
    // The whole switch scenario (the break, single support, the make, the 100 N hold and the
    // handover): the COM within 0.01 mm, the normal forces within 1 N, the torques within
    // 0.1 N·m (measured 2026-12-21: 0.0052 mm, 0.60 N, 0.048 N·m).
    whole_run_halves_within("switch", (1e-5, 1.0, 0.1));
}

#[test]
fn both_scenarios_meet_the_figures_on_iit_coman() {
    pfc_tests::outside::coman_urdf(); // fails, saying so, when it is absent
    for name in ["wall", "switch"] {
        let path = format!("{}/scenarios/coman/{name}.json", env!("CARGO_MANIFEST_DIR"));
        let s = run(&Scenario::load(&path).unwrap(), Series(None)).unwrap();
        eprintln!("coman {name}: {}", serde_json::to_string(&s).unwrap());
        assert!(s.passed, "coman {name}: {:?}", s.failures);
        if name == "wall" {
            let normal = force_row(&s, "r_hand", 0);
            assert!(normal.normal && normal.held_samples > 6000, "{normal:?}");
            assert!(s.normal_force_rmse_n <= 0.01 && s.com_rmse_mm <= 0.6);
        } else {
            assert!(force_row(&s, "r_foot", 2).held_samples > 1200);
            assert!(s.max_force_jump_n <= 1.0);
        }
    }
}

/// A metric that names no task or sensor would measure nothing and pass its threshold: such a
/// scenario is refused when it loads, naming the culprit.
#[test]
fn a_metric_naming_nothing_is_refused_when_the_scenario_loads() {
    let wall = serde_json::to_value(Scenario::load("wall").unwrap()).unwrap();
    let with = |path: &str, value: serde_json::Value| {
        let mut doc = wall.clone();
        doc["metrics"][path] = value;
        Scenario::from_json(&doc.to_string())
    };
    let e = with("com_task", "comm".into()).expect_err("a misspelt COM task");
    assert!(
        e.to_string()
            .contains("metrics.com_task: 'comm' names no task"),
        "{e}"
    );
    let e = with("jump_sensors", serde_json::json!(["r_hand", "r_hnd"])).expect_err("a sensor");
    assert!(
        e.to_string()
            .contains("metrics.jump_sensors[1]: 'r_hnd' is no sensor"),
        "{e}"
    );
    // The right names load.
    let task = Scenario::load("wall")
        .unwrap()
        .com_task()
        .unwrap()
        .to_string();
    with("com_task", task.into()).unwrap();
    with("jump_sensors", serde_json::json!(["r_hand"])).unwrap();
}

/// A threshold is a limit of the metric table: a misspelt one is refused when the scenario
/// loads, naming the known ones; `null` sets none; and each shipped scenario's threshold sets
/// are written back as its file has them.
#[test]
fn a_misspelt_threshold_is_refused_when_the_scenario_loads() {
    let wall = serde_json::to_value(Scenario::load("wall").unwrap()).unwrap();
    let mut doc = wall.clone();
    doc["metrics"]["regression"]["com_rmse"] = 0.1.into();
    let e = Scenario::from_json(&doc.to_string())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("unknown field `com_rmse`") && e.contains("`com_rmse_mm`"),
        "{e}"
    );
    let mut doc = wall.clone();
    doc["metrics"]["thresholds"]["com_rmse_mm"] = serde_json::Value::Null;
    let s = Scenario::from_json(&doc.to_string()).unwrap();
    assert_eq!(s.metrics.thresholds.get("com_rmse_mm"), None);
    for (name, text) in pfc_sim::scenario::BUILT_IN {
        let file: serde_json::Value = serde_json::from_str(text).unwrap();
        let written = serde_json::to_value(Scenario::load(name).unwrap()).unwrap();
        for set in ["thresholds", "regression", "real_time_regression"] {
            let mut ours = written["metrics"][set].clone();
            if let Some(o) = ours.as_object_mut() {
                o.remove("allow_clipping");
            }
            assert_eq!(ours, file["metrics"][set], "{name}: metrics.{set}");
        }
    }
}

/// A COM RMSE over no samples is no figure: its threshold fails (as the force RMSE's does).
#[test]
fn a_com_threshold_with_no_samples_fails() {
    let mut scenario = Scenario::load("wall").unwrap();
    scenario.duration = 0.3;
    scenario.metrics.settle_time = 1.0; // after the end: nothing is measured
    assert!(scenario.metrics.thresholds.get("com_rmse_mm").is_some());
    let s = run(&scenario, Series(None)).unwrap();
    assert_eq!(s.com_samples, 0);
    assert!(
        s.failures
            .iter()
            .any(|f| f.starts_with("COM RMSE") && f.contains("no samples")),
        "{:?}",
        s.failures
    );
    // So do the sensor figures' (nothing was measured).
    assert_eq!(s.measured_periods, 0);
    assert!(
        s.failures
            .iter()
            .any(|f| f.starts_with("a supporting foot slipped")),
        "{:?}",
        s.failures
    );
    // Measured, it has samples and passes.
    let s = run_named("wall");
    assert!(s.com_samples > 10_000 - 1_000, "{}", s.com_samples);
}

/// A regression guard near the measured figure fails a run that misses it, saying which guard;
/// the scenario's committed guards hold.
#[test]
fn a_regression_guard_fails_a_run_that_misses_it() {
    use pfc_sim::scenario::Thresholds;
    let mut scenario = Scenario::load("wall").unwrap();
    let guard = scenario
        .metrics
        .regression
        .clone()
        .expect("wall has guards");
    let measured = run(&scenario, Series(None)).unwrap();
    assert!(measured.passed, "{:?}", measured.failures);
    // Each committed guard is above its figure, and within 3× of it.
    let pairs = [
        (
            guard.get("normal_force_rmse_n"),
            measured.normal_force_rmse_n,
        ),
        (guard.get("force_rmse_n"), measured.force_rmse_n),
        (guard.get("com_rmse_mm"), measured.com_rmse_mm),
        (guard.get("max_force_jump_n"), measured.max_force_jump_n),
        (
            guard.get("max_force_jump_off_impact_n"),
            measured.max_force_jump_off_impact_n,
        ),
        (guard.get("max_foot_slip_mm"), measured.max_foot_slip_mm),
    ];
    for (g, x) in pairs {
        let g = g.expect("a guard on each figure");
        assert!(x <= g && g <= 3.0 * x, "guard {g} for the figure {x}");
    }
    let worst_row = measured
        .force_rows
        .iter()
        .map(|r| r.rmse_n)
        .fold(0.0, f64::max);
    let g = guard.get("row_force_rmse_n").unwrap();
    assert!(
        worst_row <= g && g <= 3.0 * worst_row,
        "{g} for {worst_row}"
    );
    // A guard 10 % under the figure fails the same run.
    scenario.metrics.regression =
        Some(Thresholds::default().with("normal_force_rmse_n", 0.9 * measured.normal_force_rmse_n));
    let s = run(&scenario, Series(None)).unwrap();
    assert!(!s.passed);
    assert_eq!(
        s.failures.len(),
        1,
        "only the tightened guard fails: {:?}",
        s.failures
    );
    assert!(
        s.failures[0].starts_with("regression guard: normal-row force RMSE"),
        "{:?}",
        s.failures
    );
}

/// A force figure over no samples is no figure: the wall cut at 3 s, before the hand touches
/// the wall, has no force-controlled row, and each force threshold on it fails.
#[test]
fn force_thresholds_with_no_samples_fail() {
    let mut scenario = Scenario::load("wall").unwrap();
    scenario.duration = 3.0;
    scenario.metrics.regression = None;
    let th = &mut scenario.metrics.thresholds;
    th.set("normal_force_rmse_n", Some(0.01));
    th.set("force_rmse_n", Some(0.01));
    th.set("row_force_rmse_n", Some(1.0));
    let s = run(&scenario, Series(None)).unwrap();
    assert!(s.force_rows.is_empty(), "{:?}", s.force_rows);
    assert_eq!((s.normal_force_samples, s.force_samples), (0, 0));
    for start in [
        "normal-row force RMSE",
        "force RMSE",
        "no force-controlled row",
    ] {
        assert!(
            s.failures
                .iter()
                .any(|f| f.starts_with(start) && (f.contains("no samples") || f.starts_with("no"))),
            "{start}: {:?}",
            s.failures
        );
    }
}
