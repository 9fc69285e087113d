//! Supporting contacts that hold: with the QP over eq. (2)'s internal forces,
//! the paper's own Test 1 layout (one force-controlled row at the hand, its tangential rows
//! supporting) keeps every sole corner loaded and meets the paper's figures, where the
//! least-norm law unloads a corner; and the COM leans further towards the wall before a
//! corner unloads.

use pfc_proto::config::ConfigChange;
use pfc_sim::runner::{run, Series, Summary};
use pfc_sim::scenario::Scenario;

fn run_scenario(s: &Scenario, what: &str) -> Summary {
    let summary = run(s, Series(None)).unwrap();
    eprintln!(
        "{} ({what}): force RMSE {:.5} N, COM RMSE {:.5} mm, smallest corner {:.2} N, lean {:?}",
        s.name, summary.force_rmse_n, summary.com_rmse_mm, summary.min_corner_force_n, summary.lean
    );
    summary
}

#[test]
fn the_one_row_wall_holds_every_corner_with_the_qp_and_not_without() {
    let s = Scenario::load("wall_1row").unwrap();
    // The layout is the paper's: one force-controlled row, at the hand.
    let force_rows: usize = s
        .events
        .iter()
        .filter_map(|e| match &e.change {
            ConfigChange::AddContact { contact, .. } => Some(contact.force_control.len()),
            _ => None,
        })
        .sum();
    assert_eq!(force_rows, 1);
    assert!(s.stack.settings.internal_forces.constrained);

    let qp = run_scenario(&s, "QP");
    assert!(qp.passed, "{:?}", qp.failures);
    assert!(qp.force_rmse_n <= 0.002 && qp.force_samples > 0);
    assert!(qp.com_rmse_mm <= 0.01 && qp.com_samples > 0);
    assert!(qp.min_corner_force_n >= 1.0 && qp.measured_periods > 0);
    assert_eq!(qp.clipped_steps + qp.holds + qp.non_finite_torques, 0);

    let least_norm = run_scenario(&s.with_least_norm_internal_forces(), "least-norm");
    assert!(!least_norm.passed);
    assert!(least_norm.min_corner_force_n < 1.0);
}

#[test]
fn the_com_leans_further_towards_the_wall_with_the_qp() {
    // The one-row layout: the least-norm law has unloaded a corner before the lean starts.
    let s = Scenario::load("wall_lean").unwrap();
    let qp = run_scenario(&s, "QP").lean.expect("metrics.lean");
    let ln = run_scenario(&s.clone().with_least_norm_internal_forces(), "least-norm")
        .lean
        .expect("metrics.lean");
    assert!(qp.limit.starts_with("a corner of"), "{qp:?}");
    assert!(qp.com_shift_mm > 100.0, "{qp:?}");
    assert!(
        ln.com_shift_mm < 1.0 && ln.limit.starts_with("a corner of"),
        "{ln:?}"
    );

    // The committed wall's layout (all three hand rows force-controlled, as the least-norm
    // law needs): the QP still leans further.
    let mut three = s;
    for e in &mut three.events {
        if let ConfigChange::AddContact { contact, .. } = &mut e.change {
            let normal = contact.force_control[0];
            contact.force_control = (0..3)
                .map(|row| pfc_proto::config::ForceRow {
                    row,
                    target: if row == 0 { normal.target } else { 0.0 },
                })
                .collect();
        }
    }
    three.name = "wall_lean (3 force rows)".into();
    let qp3 = run_scenario(&three, "QP").lean.expect("metrics.lean");
    let ln3 = run_scenario(&three.with_least_norm_internal_forces(), "least-norm")
        .lean
        .expect("metrics.lean");
    assert!(qp3.limit.starts_with("a corner of") && ln3.limit.starts_with("a corner of"));
    assert!(
        qp3.com_shift_mm > ln3.com_shift_mm + 20.0,
        "QP {qp3:?}, least-norm {ln3:?}"
    );
}
