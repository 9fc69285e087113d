//! The one rollback: a refused change, alone ([`Controller::apply`], [`Controller::set_stack`])
//! or in a request of several ([`Controller::apply_all`]), leaves the configuration byte for
//! byte as it was — the status view, the contacts (row modes, phases, force feedback), the
//! pending contacts, the tasks and the torque bounds — and the next step gives bit for bit the
//! torque of a twin controller that never saw the request.

use nalgebra::DVector;
use pfc_dynamics::models;
use pfc_proto::config::*;
use pfc_proto::ContactWrench;
use pfc_service::{ControlError, Controller};
use pfc_tests::fixtures::{com_and_posture, standing, two_feet_stack, wall_hand};

/// coman23 standing on both feet with a COM and a posture task, stepped once; with its state.
fn stepped() -> (Controller, DVector<f64>, DVector<f64>, Vec<ContactWrench>) {
    let model = models::coman23();
    let (q, v, w) = standing(&model);
    let (q, v) = (DVector::from_vec(q), DVector::from_vec(v));
    let stack = two_feet_stack();
    let mut ctrl = Controller::new(model, &stack, &q, &v, 0.0).unwrap();
    ctrl.step(0.0, &q, &v, &w).unwrap();
    (ctrl, q, v, w)
}

/// Everything a change may alter, as bytes.
fn configuration(c: &Controller, t: f64) -> String {
    format!(
        "{}\n{:?}\n{:?}\n{:?}\n{:?}\n{:?}",
        serde_json::to_string(&c.config_view(t)).unwrap(),
        c.contacts(),
        c.pending_contacts().collect::<Vec<_>>(),
        c.tasks(),
        c.torque_limits(),
        c.settings(),
    )
}

/// After a refusal: the same configuration, and the same torque as the twin at the next step.
fn assert_unchanged(mut ctrl: Controller, mut twin: Controller, before: &str, state: &State) {
    assert_eq!(configuration(&ctrl, 0.001), before);
    let (q, v, w) = state;
    let tau = ctrl.step(0.002, q, v, w).unwrap().tau.clone();
    let tau_twin = twin.step(0.002, q, v, w).unwrap().tau.clone();
    let bits = |x: &DVector<f64>| x.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&tau), bits(&tau_twin));
}

type State = (DVector<f64>, DVector<f64>, Vec<ContactWrench>);

fn remove(contact: &str) -> ConfigChange {
    ConfigChange::RemoveContact {
        contact: contact.into(),
        duration: 0.0,
    }
}

#[test]
fn a_refused_request_of_several_changes_leaves_the_configuration_as_it_was() {
    let (mut ctrl, q, v, w) = stepped();
    let twin = ctrl.clone();
    let before = configuration(&ctrl, 0.001);
    // Each change but the last alters the configuration (gains, a contact made at once, a
    // contact removed with its pose held by a new task); the last is refused.
    let changes = [
        ConfigChange::SetGains {
            task: "posture".into(),
            kp: 20.0,
            kd: None,
            duration: 0.5,
        },
        ConfigChange::AddContact {
            contact: wall_hand(&[(1, 10.0)]),
            duration: 0.5,
            release_task: None,
            immediate: true,
        },
        remove("l_foot"),
        ConfigChange::RemoveTask {
            task: "no such task".into(),
        },
    ];
    let err = ctrl.apply_all(&changes, 0.001).unwrap_err();
    assert!(
        matches!(err, (3, ControlError::UnknownTask(ref name)) if name == "no such task"),
        "{err:?}"
    );
    assert_unchanged(ctrl, twin, &before, &(q, v, w));
}

#[test]
fn a_request_refused_because_the_base_cannot_be_held_is_rolled_back() {
    let (mut ctrl, q, v, w) = stepped();
    let twin = ctrl.clone();
    let before = configuration(&ctrl, 0.001);
    // Removing one foot still holds the base; removing the other does not.
    let err = ctrl
        .apply_all(&[remove("l_foot"), remove("r_foot")], 0.001)
        .unwrap_err();
    assert!(
        matches!(err, (1, ControlError::CannotHoldBase { .. })),
        "{err:?}"
    );
    assert_unchanged(ctrl, twin, &before, &(q, v, w));
}

#[test]
fn a_refused_single_change_leaves_the_configuration_as_it_was() {
    let (mut ctrl, q, v, w) = stepped();
    let twin = ctrl.clone();
    let before = configuration(&ctrl, 0.001);
    // Refused by a check, before anything changed.
    let err = ctrl
        .apply(
            &ConfigChange::SetForce {
                contact: "l_foot".into(),
                row: 2,
                target: 1e9,
                duration: 0.1,
            },
            0.001,
        )
        .unwrap_err();
    assert!(matches!(err, ControlError::AboveLimit { .. }), "{err:?}");
    assert_eq!(configuration(&ctrl, 0.001), before);
    // Refused by the support check, after the change was made: a stack without contacts,
    // with new settings (a new pseudo-inverse tolerance, torque bounds).
    let stack = StackConfig {
        contacts: vec![],
        tasks: com_and_posture(None),
        settings: ControllerSettings {
            pinv_rtol: 1e-4,
            max_torque: Some(TorqueLimit::All(10.0)),
            ..ControllerSettings::default()
        },
    };
    let err = ctrl
        .apply(
            &ConfigChange::SetStack {
                stack: stack.clone(),
            },
            0.001,
        )
        .unwrap_err();
    assert!(
        matches!(err, ControlError::CannotHoldBase { .. }),
        "{err:?}"
    );
    assert_eq!(configuration(&ctrl, 0.001), before);
    let err = ctrl.set_stack(&stack).unwrap_err();
    assert!(
        matches!(err, ControlError::CannotHoldBase { .. }),
        "{err:?}"
    );
    assert_unchanged(ctrl, twin, &before, &(q, v, w));
}
