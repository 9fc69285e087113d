//! Refused configurations keep the previous one.

use nalgebra::DVector;
use pfc_dynamics::models;
use pfc_proto::config::*;
use pfc_service::{ControlError, Controller};
use pfc_tests::fixtures::{com_and_posture, surface, wall_hand};

#[test]
fn refused_configurations_keep_the_previous_one() {
    let model = models::coman23();
    let q = {
        let mut q = model.neutral();
        q[2] = 0.6;
        q
    };
    let v = DVector::zeros(model.nv);
    let stack = StackConfig {
        contacts: vec![surface("l_foot", "l_sole"), surface("r_foot", "r_sole")],
        tasks: com_and_posture(Some([0.05, -0.02, 0.0])),
        settings: ControllerSettings::default(),
    };
    let mut ctrl = Controller::new(model.clone(), &stack, &q, &v, 0.0).unwrap();
    let before = ctrl.step(0.0, &q, &v, &[]).unwrap().tau.clone();
    let mut only_hand = stack.clone();
    only_hand.contacts = vec![wall_hand(&[])];
    // A single point cannot hold the base.
    match Controller::new(model.clone(), &only_hand, &q, &v, 0.0) {
        Err(ControlError::CannotHoldBase { rank: 3 }) => {}
        other => panic!("expected CannotHoldBase {{ rank: 3 }}, got {other:?}"),
    }
    let refusals: Vec<(ConfigChange, &str)> = vec![
        (
            ConfigChange::SetStack { stack: only_hand },
            "cannot hold the floating base",
        ),
        (
            ConfigChange::SetForce {
                contact: "l_foot".into(),
                row: 2,
                target: 50.0,
                duration: 1.0,
            },
            "",
        ),
        (
            ConfigChange::SetForce {
                contact: "nope".into(),
                row: 2,
                target: 50.0,
                duration: 1.0,
            },
            "unknown contact 'nope'",
        ),
        (
            ConfigChange::SetForce {
                contact: "r_foot".into(),
                row: 7,
                target: 50.0,
                duration: 1.0,
            },
            "row index",
        ),
        (
            ConfigChange::SetForce {
                contact: "r_foot".into(),
                row: 2,
                target: 5000.0,
                duration: 1.0,
            },
            "beyond the limit",
        ),
        (
            ConfigChange::SetForce {
                contact: "r_foot".into(),
                row: 2,
                target: f64::NAN,
                duration: 1.0,
            },
            "non-finite",
        ),
        (
            ConfigChange::SetGains {
                task: "com".into(),
                kp: -1.0,
                kd: None,
                duration: 0.0,
            },
            "must not be negative",
        ),
        (
            ConfigChange::SetGains {
                task: "nope".into(),
                kp: 1.0,
                kd: None,
                duration: 0.0,
            },
            "unknown task",
        ),
        (
            ConfigChange::SetCom {
                task: None,
                target: [5.0, 0.0, 0.5],
                duration: 1.0,
            },
            "beyond the limit",
        ),
        (
            ConfigChange::SetPosture {
                task: "posture".into(),
                target: vec![0.0; 3],
                duration: 1.0,
            },
            "expected 23",
        ),
        (
            ConfigChange::RemoveContact {
                contact: "l_foot".into(),
                duration: 0.0,
            },
            "",
        ),
        (
            ConfigChange::AddContact {
                contact: surface("l_foot", "l_sole"),
                duration: 1.0,
                release_task: None,
                immediate: true,
            },
            "used twice",
        ),
        (
            ConfigChange::AddContact {
                contact: surface("x", "no_frame"),
                duration: 1.0,
                release_task: None,
                immediate: true,
            },
            "unknown frame",
        ),
    ];
    // Removing the left foot leaves the right foot: allowed. Everything else here is refused
    // or, for the first SetForce (the left foot's normal row force-controlled), allowed.
    let mut refused = 0;
    for (change, expect) in refusals {
        let mut probe = ctrl.clone();
        match probe.apply(&change, 0.0) {
            Ok(()) => assert!(expect.is_empty(), "{change:?} should have been refused"),
            Err(e) => {
                assert!(!expect.is_empty(), "{change:?} refused: {e}");
                assert!(
                    e.to_string().contains(expect),
                    "'{e}' should say '{expect}'"
                );
                // Nothing changed.
                let after = probe.step(0.0, &q, &v, &[]).unwrap().tau.clone();
                assert_eq!(after, before);
                refused += 1;
            }
        }
    }
    assert_eq!(refused, 11);
    // Breaking both feet leaves nothing to hold the base: the second is refused.
    ctrl.apply(
        &ConfigChange::RemoveContact {
            contact: "l_foot".into(),
            duration: 1.0,
        },
        0.0,
    )
    .unwrap();
    let err = ctrl
        .apply(
            &ConfigChange::RemoveContact {
                contact: "r_foot".into(),
                duration: 1.0,
            },
            0.0,
        )
        .unwrap_err();
    assert!(matches!(err, ControlError::CannotHoldBase { .. }), "{err}");
    // Non-finite state is refused by the step, with no torque.
    let mut bad = q.clone();
    bad[10] = f64::NAN;
    assert!(matches!(
        ctrl.step(0.0, &bad, &v, &[]),
        Err(ControlError::InvalidState(_))
    ));
}
