//! Two transition edge cases on `coman23` standing still:
//! - a `set_force` or `support_row` sent while a contact is being broken is refused with the
//!   reason (it would be undone in one step when the contact is removed), the break goes on
//!   and ends smoothly;
//! - a force or COM target retargeted midway continues from the reference's value, velocity
//!   and acceleration: the commanded `f_f*` and the task reference have no jump in their first
//!   and second differences at the retarget.

use nalgebra::DVector;
use pfc_dynamics::models::coman23;
use pfc_proto::config::*;
use pfc_service::contact::{Phase, RowMode};
use pfc_service::task::TaskSpec;
use pfc_service::Controller;

const DT: f64 = 1e-3;

fn standing_controller(force_row: bool) -> (Controller, DVector<f64>, DVector<f64>) {
    let model = coman23();
    let mut q = model.neutral();
    let v = DVector::zeros(model.nv);
    let mut data = pfc_dynamics::Data::new(&model);
    pfc_dynamics::kinematics_for_control(&model, &mut data, &q, &v);
    let sole = model.frame_id("l_sole").unwrap();
    q[2] = -pfc_dynamics::update_frame_placement(&model, &mut data, sole)
        .translation
        .z;
    let mut r_foot = ContactConfig::surface("r_foot", "r_sole");
    if force_row {
        r_foot.force_control = vec![ForceRow {
            row: 2,
            target: 80.0,
        }];
    }
    let stack = StackConfig {
        contacts: vec![ContactConfig::surface("l_foot", "l_sole"), r_foot],
        tasks: vec![
            TaskConfig::com("com", "xy", 100.0),
            TaskConfig::posture("posture", 10.0),
        ],
        settings: ControllerSettings::default(),
    };
    let c = Controller::new(model, &stack, &q, &v, 0.0).unwrap();
    (c, q, v)
}

#[test]
fn a_change_during_a_break_is_refused_and_the_break_ends_smoothly() {
    let (mut c, q, v) = standing_controller(false);
    c.step(0.0, &q, &v, &[]).unwrap();
    c.apply(
        &ConfigChange::RemoveContact {
            contact: "r_foot".into(),
            duration: 0.5,
        },
        0.0,
    )
    .unwrap();
    let mut last = c.step(DT, &q, &v, &[]).unwrap().tau.clone();
    let changes = [
        ConfigChange::SetForce {
            contact: "r_foot".into(),
            row: 2,
            target: 100.0,
            duration: 0.2,
        },
        ConfigChange::SupportRow {
            contact: "r_foot".into(),
            row: 2,
        },
    ];
    let mut largest = 0.0f64;
    let mut k = 1;
    while c.contacts().len() == 2 {
        let t = k as f64 * DT;
        if k == 200 {
            for change in &changes {
                let rows = c.contacts()[1].rows;
                let e = c.apply(change, t).expect_err("a change during a break");
                let msg = e.to_string();
                assert!(
                    msg.contains("being broken") && msg.contains("r_foot"),
                    "{msg}"
                );
                assert_eq!(
                    c.contacts()[1].rows,
                    rows,
                    "the refused change changed the rows"
                );
                assert!(matches!(c.contacts()[1].phase, Phase::Breaking { .. }));
            }
        }
        k += 1;
        let tau = c.step(k as f64 * DT, &q, &v, &[]).unwrap().tau.clone();
        largest = largest.max((&tau - &last).amax());
        last = tau;
    }
    // Removed at the end of its ramp, with its pose held by a task.
    assert!(
        (499..=501).contains(&k),
        "removed at t = 0.5 s, not at step {k}"
    );
    assert!(c.tasks().iter().any(|t| t.name == "r_foot_hold"));
    // No step makes a jump: the largest change per step of a 0.5 s ramp of ~150 N.
    assert!(
        largest < 1.0,
        "largest torque change per step {largest} N·m"
    );
}

/// The value, first and second differences of a sampled signal around sample `at`: the
/// largest change of the second difference there, against its largest change elsewhere.
fn second_difference_jump(x: &[f64], at: usize) -> (f64, f64) {
    let d2: Vec<f64> = x.windows(3).map(|w| w[2] - 2.0 * w[1] + w[0]).collect();
    let jumps: Vec<f64> = d2.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let near = jumps[at.saturating_sub(3)..at + 2]
        .iter()
        .fold(0.0f64, |a, b| a.max(*b));
    let elsewhere = jumps
        .iter()
        .enumerate()
        .filter(|(i, _)| i.abs_diff(at) > 5)
        .fold(0.0f64, |a, (_, b)| a.max(*b));
    (near, elsewhere)
}

#[test]
fn a_force_retarget_midway_continues_from_the_reference() {
    let (mut c, q, v) = standing_controller(true);
    c.apply(
        &ConfigChange::SetForce {
            contact: "r_foot".into(),
            row: 2,
            target: 120.0,
            duration: 0.4,
        },
        0.0,
    )
    .unwrap();
    // Sample f_f* every step; retarget at step 150 (mid-ramp, full speed).
    let mut f = Vec::new();
    for k in 0..400 {
        let t = k as f64 * DT;
        if k == 150 {
            let before = match c.contacts()[1].rows[2] {
                RowMode::Force(r) => r.sample(t),
                m => panic!("{m:?}"),
            };
            assert!(before.dx.abs() > 50.0, "mid-ramp: {before:?}");
            c.apply(
                &ConfigChange::SetForce {
                    contact: "r_foot".into(),
                    row: 2,
                    target: 60.0,
                    duration: 0.3,
                },
                t,
            )
            .unwrap();
            let after = match c.contacts()[1].rows[2] {
                RowMode::Force(r) => r.sample(t),
                m => panic!("{m:?}"),
            };
            assert!((after.x - before.x).abs() < 1e-12, "{before:?} {after:?}");
            assert!((after.dx - before.dx).abs() < 1e-9, "{before:?} {after:?}");
            assert!(
                (after.ddx - before.ddx).abs() < 1e-6,
                "{before:?} {after:?}"
            );
        }
        let out = c.step(t, &q, &v, &[]).unwrap();
        let row = out
            .rows
            .iter()
            .position(|r| r.contact == 1 && r.row == 2)
            .unwrap();
        let fi = out.rows[..row].iter().filter(|r| !r.supporting).count();
        f.push(out.f_f_star[fi]);
    }
    assert!(
        (f[399] - 60.0).abs() < 1e-9,
        "ends at the new target: {}",
        f[399]
    );
    // The second difference (acceleration·dt²) changes at the retarget no more than a ramp's
    // jerk changes it anywhere else.
    let (near, elsewhere) = second_difference_jump(&f, 150);
    assert!(
        near <= 1.5 * elsewhere,
        "f_f*'s second difference jumps by {near} at the retarget, {elsewhere} elsewhere"
    );
}

#[test]
fn a_com_retarget_midway_continues_from_the_reference() {
    let (mut c, q, v) = standing_controller(false);
    let com0 = c.data().com;
    let set_com = |x: f64, duration: f64| ConfigChange::SetCom {
        task: None,
        target: [com0.x + x, com0.y, com0.z],
        duration,
    };
    c.apply(&set_com(0.03, 1.0), 0.0).unwrap();
    let mut x = Vec::new();
    for k in 0..1000 {
        let t = k as f64 * DT;
        if k == 400 {
            c.apply(&set_com(-0.02, 0.5), t).unwrap();
        }
        c.step(t, &q, &v, &[]).unwrap();
        let reference = match &c.tasks()[0].spec {
            TaskSpec::Com { reference, .. } => reference.sample(t)[0],
            s => panic!("{s:?}"),
        };
        x.push(reference.x);
        if k == 400 {
            assert!(reference.dx.abs() > 0.01, "mid-ramp: {reference:?}");
        }
    }
    assert!((x[999] - (com0.x - 0.02)).abs() < 1e-12);
    let (near, elsewhere) = second_difference_jump(&x, 400);
    assert!(
        near <= 1.5 * elsewhere,
        "the COM reference's second difference jumps by {near} at the retarget, {elsewhere} elsewhere"
    );
}
