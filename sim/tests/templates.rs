//! The paper's tests generated for four robots (`pfc scenario new`), with no per-robot edit:
//! coman23, IIT's CoMan (`../shared/robots/coman`), TALOS and G1 (example-robot-data 6.0.0,
//! from the venv `scripts/test` makes). Each template passes its thresholds in our simulator
//! on each: 0.01 N on the force-controlled rows held, at most 2 N per step on the sensor that
//! makes and breaks contact (touches included), every supporting sole corner loaded (1 N), feet
//! that do not slip (1 mm), the COM within 1 mm RMS of its target; no fall.

use std::path::Path;

use pfc_sim::runner::{run, Series, Summary};
use pfc_sim::template::{generate, RobotOptions, Template};

/// Generates and runs every template on `robot`; panics with every failure.
fn all_templates_pass(robot: &str) {
    let mut failed = Vec::new();
    for template in Template::ALL {
        let scenario = generate(robot, template, &RobotOptions::default())
            .unwrap_or_else(|e| panic!("{robot} {}: {e}", template.name()));
        let s: Summary = run(&scenario, Series(None))
            .unwrap_or_else(|e| panic!("{robot} {}: {e}", template.name()));
        eprintln!(
            "{robot} {}: normal-row RMSE {:.5} N, every row {:.5} N, jump {:.3} N, corner \
             {:.2} N, slip {:.4} mm, COM {:.4} mm, fall {:?}",
            template.name(),
            s.normal_force_rmse_n,
            s.force_rmse_n,
            s.max_force_jump_n,
            s.min_corner_force_n,
            s.max_foot_slip_mm,
            s.com_rmse_mm,
            s.fall
        );
        if !s.failures.is_empty() || s.fall.is_some() {
            failed.push(format!("{}: {:?}", template.name(), s.failures));
        }
        // The thresholds judged are the templates' own: the paper's, on every robot.
        let th = &scenario.metrics.thresholds;
        assert_eq!(th.get("max_force_jump_n"), Some(2.0));
        assert_eq!(th.get("min_corner_force_n"), Some(1.0));
        if template != Template::Stand {
            assert_eq!(th.get("force_rmse_n"), Some(0.01));
            assert!(
                s.force_samples > 0,
                "{} measured no force row",
                template.name()
            );
        }
    }
    assert!(failed.is_empty(), "{robot}: {failed:#?}");
}

#[test]
fn coman23_templates_pass() {
    all_templates_pass("coman23");
}

#[test]
fn iit_coman_templates_pass() {
    all_templates_pass(pfc_tests::outside::coman_urdf().to_str().unwrap());
}

#[test]
fn talos_templates_pass() {
    let root = pfc_tests::outside::example_robot_data();
    let urdf = Path::new(&root).join("talos_data/robots/talos_reduced.urdf");
    all_templates_pass(urdf.to_str().unwrap());
}

#[test]
fn g1_templates_pass() {
    let root = pfc_tests::outside::example_robot_data();
    let urdf = Path::new(&root).join("g1_description/urdf/g1_29dof_rev_1_0.urdf");
    all_templates_pass(urdf.to_str().unwrap());
}

/// A template is refused, naming what to pass, when the robot has no feet: a fixed arm.
#[test]
fn a_robot_without_feet_is_refused_naming_the_flag() {
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../dynamics/tests/models/all_joints.urdf"
    );
    let e = generate(urdf, Template::Switch, &RobotOptions::default()).unwrap_err();
    let why = e.to_string();
    assert!(why.contains("--"), "{why}");
}
