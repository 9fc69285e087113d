//! Partial force control on plants the model does not match: the robustness
//! scenarios (±10 % link errors, 0.5 N force noise, one period of delay) pass with the force
//! feedback and fail without it; with link errors alone the feedback meets the paper's
//! 0.01 N on several draws, where eq. (2) alone does not; the sweep's variants are what they
//! say.

use pfc_proto::config::{ControlMode, TransitionMode};
use pfc_sim::runner::{run, Series, Summary};
use pfc_sim::scenario::Scenario;
use pfc_sim::sweep::{table, variant, Cell, Law};

fn run_scenario(s: &Scenario) -> Summary {
    let summary = run(s, Series(None)).unwrap();
    eprintln!(
        "{} (link errors {:?}): normal-row RMSE {:.5} N, jump {:.3} N, corner {:.2} N",
        s.name,
        s.plant.link_errors.map(|e| (e.mass, e.seed)),
        summary.normal_force_rmse_n,
        summary.max_force_jump_n,
        summary.min_corner_force_n
    );
    summary
}

#[test]
fn the_robust_scenarios_pass_with_the_force_feedback_and_not_without() {
    for name in ["wall_robust", "switch_robust"] {
        let s = Scenario::load(name).unwrap();
        assert!(s.plant.link_errors.is_some() && s.plant.force_noise_n == 0.5);
        assert_eq!(s.plant.delay_periods, 1);
        assert!(s.stack.settings.force_ki > 0.0);
        let with = run_scenario(&s);
        assert!(with.passed, "{name}: {:?}", with.failures);
        assert!(
            with.normal_force_samples > 1000,
            "{name}: the normal row was held"
        );
        assert_eq!(with.clipped_steps + with.non_finite_torques, 0);
        // The same plant under eq. (2) alone: the switch's foot is 0.4 N off its 100 N.
        let without = run_scenario(&variant(&s, 0.1, Law::FeedForward, true));
        if name == "switch_robust" {
            assert!(!without.passed, "{name} passes without the feedback");
            assert!(
                without.normal_force_rmse_n > 5.0 * with.normal_force_rmse_n,
                "{} vs {}",
                without.normal_force_rmse_n,
                with.normal_force_rmse_n
            );
        }
    }
}

#[test]
fn the_model_error_scenarios_meet_the_papers_force_figure() {
    for name in ["wall_model_error", "switch_model_error"] {
        let s = Scenario::load(name).unwrap();
        assert!(s.plant.link_errors.is_some() && s.plant.force_noise_n == 0.0);
        let summary = run_scenario(&s);
        assert!(summary.passed, "{name}: {:?}", summary.failures);
        assert!(summary.normal_force_rmse_n <= 0.01);
    }
}

/// The goals of robust force control, with ±10 % link errors on four draws of the errors: the normal row's
/// force RMSE at most the paper's 0.01 N, the switch's foot force changing by at most 2 N a
/// step, no sole corner unloaded; eq. (2) alone misses the force figure on the switch.
#[test]
fn with_link_errors_alone_the_feedback_meets_the_goals() {
    for name in ["wall_robust", "switch_robust"] {
        let base = Scenario::load(name).unwrap();
        for seed in [1, 2, 3, 4] {
            let mut s = base.clone();
            s.plant.link_errors.as_mut().unwrap().seed = seed;
            let fb = run_scenario(&variant(&s, 0.1, Law::Feedback, false));
            assert!(fb.normal_force_samples > 1000);
            assert!(
                fb.normal_force_rmse_n <= 0.01,
                "{name}, seed {seed}: {} N",
                fb.normal_force_rmse_n
            );
            assert!(
                fb.min_corner_force_n > 1.0,
                "{name}, seed {seed}: a corner unloads"
            );
            if name == "switch_robust" {
                assert!(
                    fb.max_force_jump_n <= 2.0,
                    "{name}, seed {seed}: a {} N step",
                    fb.max_force_jump_n
                );
                let ff = run_scenario(&variant(&s, 0.1, Law::FeedForward, false));
                assert!(
                    ff.normal_force_rmse_n > 0.01,
                    "{name}, seed {seed}: eq. (2) alone gives {} N",
                    ff.normal_force_rmse_n
                );
            }
        }
    }
}

#[test]
fn the_sweeps_variants_are_what_they_say() {
    let base = Scenario::load("switch_robust").unwrap();
    let fb = variant(&base, 0.2, Law::Feedback, false);
    let e = fb.plant.link_errors.unwrap();
    assert_eq!((e.mass, e.inertia), (0.2, 0.2));
    assert_eq!(e.seed, base.plant.link_errors.unwrap().seed);
    assert_eq!((fb.plant.force_noise_n, fb.plant.delay_periods), (0.0, 0));
    assert_eq!(fb.stack.settings.force_ki, base.stack.settings.force_ki);
    assert!(fb.metrics.regression.is_none());
    let kept = variant(&base, 0.0, Law::Feedback, true);
    assert!(kept.plant.link_errors.is_none());
    assert_eq!(kept.plant.force_noise_n, base.plant.force_noise_n);
    let ff = variant(&base, 0.1, Law::FeedForward, false);
    assert_eq!(
        (ff.stack.settings.force_kp, ff.stack.settings.force_ki),
        (0.0, 0.0)
    );
    let r = variant(&base, 0.1, Law::Righetti, false);
    assert_eq!(r.stack.settings.mode, ControlMode::Righetti);
    let h = variant(&base, 0.1, Law::HardSwitch, false);
    assert_eq!(h.stack.settings.transitions, TransitionMode::Hard);
    assert_eq!(h.stack.settings.force_ki, 0.0);
    let cell = Cell {
        scenario: "switch_robust".into(),
        error: 0.1,
        law: Law::Righetti,
        passed: false,
        normal_force_rmse_n: None,
        com_rmse_mm: f64::NAN,
        max_force_jump_n: f64::NAN,
        min_corner_force_n: f64::NAN,
        failures: vec!["the run stopped: diverged".into()],
    };
    let t = table(&[cell]);
    assert!(
        t.contains(
            "| switch_robust | ±10 % | Righetti | — (no force row) | — | — | — | diverged |"
        ),
        "{t}"
    );
}
