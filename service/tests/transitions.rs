//! Edge cases of contact transitions and retargets: a change during a break
//! is refused with a reason (it would end in a hard switch when the contact is removed), a
//! change during a make is kept when the make ends, and a retarget continues the reference's
//! value, velocity and acceleration.

use nalgebra::DVector;
use pfc_dynamics::models;
use pfc_proto::config::*;
use pfc_proto::ContactWrench;
use pfc_service::Controller;
use pfc_service::TaskSpec;
use pfc_service::{Phase, RowMode};
use pfc_tests::fixtures::{standing, two_feet_stack, wall_hand};

/// coman23 standing on both feet (each measuring half the weight), a COM task and a posture
/// task, the default settings; with its state.
fn standing_controller() -> (Controller, DVector<f64>, DVector<f64>, Vec<ContactWrench>) {
    let model = models::coman23();
    let (q, v, w) = standing(&model);
    let (q, v) = (DVector::from_vec(q), DVector::from_vec(v));
    let stack = two_feet_stack();
    let ctrl = Controller::new(model, &stack, &q, &v, 0.0).unwrap();
    (ctrl, q, v, w)
}

/// The hand touching the wall (a point contact, normal +y), made at once over `duration`.
fn add_hand(force_rows: &[(usize, f64)], duration: f64) -> ConfigChange {
    ConfigChange::AddContact {
        contact: wall_hand(force_rows),
        duration,
        release_task: None,
        immediate: true,
    }
}

fn contact<'a>(ctrl: &'a Controller, name: &str) -> Option<&'a pfc_service::Contact> {
    ctrl.contacts().iter().find(|c| c.name == name)
}

#[test]
fn a_change_of_a_breaking_contact_is_refused_and_the_break_goes_on() {
    let (mut ctrl, q, v, w) = standing_controller();
    ctrl.step(0.0, &q, &v, &w).unwrap();
    ctrl.apply(
        &ConfigChange::RemoveContact {
            contact: "l_foot".into(),
            duration: 1.0,
        },
        0.0,
    )
    .unwrap();
    ctrl.step(0.5, &q, &v, &w).unwrap();
    let before = ctrl.clone();
    let changes = [
        ConfigChange::SetForce {
            contact: "l_foot".into(),
            row: 2,
            target: 100.0,
            duration: 0.2,
        },
        ConfigChange::SupportRow {
            contact: "l_foot".into(),
            row: 2,
        },
    ];
    for change in &changes {
        let e = ctrl
            .apply(change, 0.5)
            .expect_err("a change of a breaking contact");
        let text = e.to_string();
        for part in [
            "'l_foot'",
            "breaking",
            "t = 1.000 s",
            "add the contact again",
        ] {
            assert!(text.contains(part), "'{text}' should say '{part}'");
        }
    }
    // Nothing changed: the same torque now and at every step of the rest of the break, and
    // the contact removed at its end.
    let mut probe = before;
    for k in 0..=60 {
        let t = 0.5 + k as f64 * 0.01;
        let a = ctrl.step(t, &q, &v, &w).unwrap().tau.clone();
        let b = probe.step(t, &q, &v, &w).unwrap().tau.clone();
        assert_eq!(a, b, "t = {t}");
    }
    assert!(
        contact(&ctrl, "l_foot").is_none(),
        "removed at the end of its break"
    );
    // A contact that is not breaking may still change (the right foot, now alone, supports).
    ctrl.apply(
        &ConfigChange::SupportRow {
            contact: "r_foot".into(),
            row: 2,
        },
        1.1,
    )
    .unwrap();
}

#[test]
fn a_force_asked_while_a_contact_is_made_stays_force_controlled() {
    let (mut ctrl, q, v, w) = standing_controller();
    ctrl.step(0.0, &q, &v, &w).unwrap();
    // All three rows ramp from the measured force (none here) to 0, then support.
    ctrl.apply(&add_hand(&[], 1.0), 0.0).unwrap();
    ctrl.step(0.001, &q, &v, &w).unwrap();
    let hand = contact(&ctrl, "r_hand").expect("made at once");
    assert!(
        matches!(hand.phase, Phase::Making { .. }),
        "{:?}",
        hand.phase
    );
    // Midway, the normal row is asked for 5 N.
    ctrl.apply(
        &ConfigChange::SetForce {
            contact: "r_hand".into(),
            row: 1,
            target: 5.0,
            duration: 0.2,
        },
        0.5,
    )
    .unwrap();
    ctrl.step(1.2, &q, &v, &w).unwrap();
    let hand = contact(&ctrl, "r_hand").unwrap();
    assert_eq!(hand.phase, Phase::Active);
    match hand.rows[1] {
        RowMode::Force(r) => assert_eq!(r.sample(1.2).x, 5.0),
        other => panic!("the normal row was handed over: {other:?}"),
    }
    // The other rows support, as they were to.
    for k in [0, 2] {
        assert!(
            matches!(hand.rows[k], RowMode::Handover { .. }),
            "row {k}: {:?}",
            hand.rows[k]
        );
    }
}

#[test]
fn a_row_handed_over_while_its_contact_is_made_is_not_cut_short() {
    let (mut ctrl, q, v, w) = standing_controller();
    let handover = ctrl.settings().handover_time;
    assert!(
        handover > 0.2,
        "the test needs a handover longer than 0.2 s"
    );
    ctrl.step(0.0, &q, &v, &w).unwrap();
    ctrl.apply(&add_hand(&[(1, 10.0)], 1.0), 0.0).unwrap();
    ctrl.step(0.001, &q, &v, &w).unwrap();
    // At 0.9 s, 0.1 s before the make ends, row 0 (meant to support at the end) is handed
    // over: its handover runs until 0.9 s + handover_time.
    ctrl.apply(
        &ConfigChange::SupportRow {
            contact: "r_hand".into(),
            row: 0,
        },
        0.9,
    )
    .unwrap();
    ctrl.step(1.05, &q, &v, &w).unwrap();
    let hand = contact(&ctrl, "r_hand").unwrap();
    assert_eq!(hand.phase, Phase::Active);
    match hand.rows[0] {
        RowMode::Handover { t0, duration, .. } => {
            assert_eq!((t0, duration), (0.9, handover));
        }
        other => panic!("the handover was cut short at the end of the make: {other:?}"),
    }
    // Row 2 was handed over when the make ended, row 1 keeps its force.
    match hand.rows[2] {
        RowMode::Handover { t0, .. } => assert_eq!(t0, 1.05),
        other => panic!("{other:?}"),
    }
    assert!(matches!(hand.rows[1], RowMode::Force(_)));
}

#[test]
fn a_retarget_continues_the_reference_velocity_and_acceleration() {
    let (mut ctrl, q, v, w) = standing_controller();
    ctrl.step(0.0, &q, &v, &w).unwrap();
    let com_ref = |ctrl: &Controller, t: f64| {
        ctrl.tasks()
            .iter()
            .find_map(|task| match &task.spec {
                TaskSpec::Com { reference, .. } => Some(reference.sample(t)),
                _ => None,
            })
            .unwrap()
    };
    let start = com_ref(&ctrl, 0.0);
    let goal = [start[0].x + 0.03, start[1].x - 0.02, start[2].x];
    ctrl.apply(
        &ConfigChange::SetCom {
            task: None,
            target: goal,
            duration: 1.0,
        },
        0.0,
    )
    .unwrap();
    // Midway, a new goal: the reference's x, ẋ and ẍ do not jump.
    let before = com_ref(&ctrl, 0.4);
    assert!(before[0].dx.abs() > 0.01, "{before:?}");
    let back = [start[0].x, start[1].x, start[2].x];
    ctrl.apply(
        &ConfigChange::SetCom {
            task: None,
            target: back,
            duration: 0.5,
        },
        0.4,
    )
    .unwrap();
    let after = com_ref(&ctrl, 0.4);
    for axis in 0..2 {
        let (b, a) = (before[axis], after[axis]);
        assert_eq!(a.x, b.x, "axis {axis}");
        assert!((a.dx - b.dx).abs() < 1e-12, "axis {axis}: {b:?} → {a:?}");
        assert!((a.ddx - b.ddx).abs() < 1e-9, "axis {axis}: {b:?} → {a:?}");
        let end = com_ref(&ctrl, 0.9)[axis];
        assert!((end.x - back[axis]).abs() < 1e-12 && end.dx.abs() < 1e-9);
    }
    // A force row's reference too: the wall's normal row retargeted midway.
    let (mut ctrl, q, v, w) = standing_controller();
    ctrl.step(0.0, &q, &v, &w).unwrap();
    ctrl.apply(&add_hand(&[(1, 20.0)], 1.0), 0.0).unwrap();
    ctrl.step(0.001, &q, &v, &w).unwrap();
    let force = |ctrl: &Controller, t: f64| match contact(ctrl, "r_hand").unwrap().rows[1] {
        RowMode::Force(r) => r.sample(t),
        other => panic!("{other:?}"),
    };
    let before = force(&ctrl, 0.5);
    assert!(before.dx > 1.0, "{before:?}");
    ctrl.apply(
        &ConfigChange::SetForce {
            contact: "r_hand".into(),
            row: 1,
            target: 10.0,
            duration: 0.5,
        },
        0.5,
    )
    .unwrap();
    let after = force(&ctrl, 0.5);
    assert_eq!(after.x, before.x);
    assert!(
        (after.dx - before.dx).abs() < 1e-12,
        "{before:?} → {after:?}"
    );
    assert!(
        (after.ddx - before.ddx).abs() < 1e-9,
        "{before:?} → {after:?}"
    );
    assert!((force(&ctrl, 1.0).x - 10.0).abs() < 1e-12);
}
