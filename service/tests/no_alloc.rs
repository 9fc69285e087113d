//! `Controller::step` allocates nothing after construction: a counting global allocator proves
//! it over steps that include every transition a step can perform (a contact break ramp that
//! ends in the contact's removal and a pose-holding task, a pending contact made on a measured
//! force above the threshold, its making ramp ending with rows handed over to support, the
//! handover's blended torques, and its end), with the force feedback on every force-controlled
//! row.
//!
//! The changes are applied before the counted steps: `Controller::apply` may allocate (it
//! builds contacts and tasks), the step that carries them out must not.
//!
//! With the QP on (the default) and its limits binding — small soles (a rectangle, a
//! polygon), tight friction, large minimum normal forces, torque bounds — a step allocates
//! nothing either, over states where the QP is optimal with active limits, infeasible (the
//! least-violating fallback), warm-started from the previous step's active set, and where the
//! torque is clipped (the certificate's rigid-contact force prediction).

use nalgebra::DVector;
use pfc_dynamics::models;
use pfc_proto::config::*;
use pfc_proto::ContactWrench;
use pfc_service::Controller;
use pfc_service::RowMode;
use pfc_service::{QpInfo, QpOutcome};
use pfc_tests::alloc::{allocations_during, CountingAllocator};
use pfc_tests::fixtures::surface;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn point(name: &str, frame: &str, force_control: Vec<ForceRow>) -> ContactConfig {
    ContactConfig {
        name: name.into(),
        frame: FrameRef::Named(frame.into()),
        kind: ContactKind::Point,
        directions: None,
        normal: Some([0.0, 1.0, 0.0]),
        force_control,
        force_gains: None,
        limits: Default::default(),
    }
}

fn stack() -> StackConfig {
    StackConfig {
        contacts: vec![
            surface("l_foot", "l_sole"),
            surface("r_foot", "r_sole"),
            point(
                "r_hand",
                "r_hand",
                vec![ForceRow {
                    row: 0,
                    target: 20.0,
                }],
            ),
        ],
        tasks: vec![
            TaskConfig::com("com", "xy", 100.0),
            TaskConfig::posture("posture", 10.0),
        ],
        settings: ControllerSettings {
            constraint_damping: 50.0,
            clip_to_effort_limits: false,
            // Short, so that the handover of the made contact's rows ends within the steps.
            handover_time: 0.005,
            // The force feedback on every force-controlled row.
            force_kp: 0.2,
            force_ki: 100.0,
            ..ControllerSettings::default()
        },
    }
}

/// A standing state with small deterministic velocities.
fn state(model: &pfc_dynamics::Model, k: usize) -> (DVector<f64>, DVector<f64>) {
    let mut q = model.neutral();
    q[2] = 0.51;
    let v = DVector::from_fn(model.nv, |i, _| 0.01 * ((i * 7 + k * 3) % 11) as f64 - 0.05);
    (q, v)
}

fn wrench(name: &str, force: [f64; 3]) -> ContactWrench {
    ContactWrench {
        name: name.into(),
        force,
        moment: [0.0; 3],
    }
}

#[test]
fn control_steps_with_transitions_do_not_allocate() {
    let model = models::coman23();
    let (q0, v0) = state(&model, 0);
    let mut ctrl = Controller::new(model.clone(), &stack(), &q0, &v0, 0.0).unwrap();
    // Break the right hand over 10 ms (its force ramps to zero, then it is removed and a task
    // holds its pose); wait for the left hand to touch, then make it over 10 ms.
    ctrl.apply(
        &ConfigChange::RemoveContact {
            contact: "r_hand".into(),
            duration: 0.010,
        },
        0.0,
    )
    .unwrap();
    ctrl.apply(
        &ConfigChange::AddContact {
            contact: point(
                "l_hand",
                "l_hand",
                vec![ForceRow {
                    row: 0,
                    target: 15.0,
                }],
            ),
            duration: 0.010,
            release_task: None,
            immediate: false,
        },
        0.0,
    )
    .unwrap();
    assert_eq!(ctrl.pending_contacts().collect::<Vec<_>>(), ["l_hand"]);
    // A refused change restores the previous configuration; the room a step needs stays.
    let mut only_hand = stack();
    only_hand.contacts.truncate(0);
    only_hand.contacts.push(point("r_hand", "r_hand", vec![]));
    assert!(ctrl
        .apply(&ConfigChange::SetStack { stack: only_hand }, 0.0)
        .is_err());

    // Everything the steps read is built before counting.
    let states: Vec<_> = (0..40).map(|k| state(&model, k)).collect();
    let untouched = vec![
        wrench("l_foot", [0.0, 0.0, 150.0]),
        wrench("r_foot", [0.0, 0.0, 150.0]),
        wrench("l_hand", [0.0, 0.5, 0.0]),
    ];
    let touching = vec![
        wrench("l_foot", [0.0, 0.0, 150.0]),
        wrench("r_foot", [0.0, 0.0, 150.0]),
        wrench("l_hand", [0.0, 5.0, 0.0]),
    ];
    let mut seen = Vec::with_capacity(states.len());
    let mut failures = 0;
    let mut per_step = [0usize; 40];
    let mut handing_over = [false; 40];
    let n = allocations_during(|| {
        for (k, (q, v)) in states.iter().enumerate() {
            let t = k as f64 * 0.001;
            let wrenches = if k < 15 { &untouched } else { &touching };
            let before = pfc_tests::alloc::count();
            let r = ctrl.step(t, q, v, wrenches);
            per_step[k] = pfc_tests::alloc::count() - before;
            match r {
                Ok(out) => seen.push((out.rows.len(), out.f_f_star.len(), out.task_errors.len())),
                Err(_) => failures += 1,
            }
            handing_over[k] = ctrl
                .contacts()
                .get(2)
                .is_some_and(|c| matches!(c.rows[1], RowMode::Handover { .. }));
        }
    });
    assert_eq!(failures, 0);
    // The transitions did happen: 15 rows (two feet, one hand) while the right hand breaks,
    // 12 once it is removed (and its hold task added), 15 again from the left hand's touch at
    // step 15; its ramp ends at step 25 and its two target-less rows are handed over to
    // support (their torques blended) for 5 ms.
    assert_eq!(seen[0], (15, 3, 2));
    assert_eq!(seen[9], (15, 3, 2));
    assert_eq!(seen[10], (12, 0, 3));
    assert_eq!(seen[15], (15, 3, 3));
    assert_eq!(seen[39], (15, 1, 3));
    let handover: Vec<usize> = (0..40).filter(|&k| handing_over[k]).collect();
    assert_eq!(
        handover.first(),
        Some(&25),
        "steps handing over: {handover:?}"
    );
    assert!(
        handover.len() >= 4 && !handing_over[39],
        "steps handing over: {handover:?}"
    );
    assert_eq!(ctrl.pending_contacts().count(), 0);
    let names: Vec<_> = ctrl.contacts().iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["l_foot", "r_foot", "l_hand"]);
    assert_eq!(ctrl.tasks()[0].name, "r_hand_hold");
    assert_eq!(
        n, 0,
        "Controller::step allocated {n} times; per step: {per_step:?}"
    );
}

/// Two feet on small soles (`sole`) with friction `mu` and a minimum normal force
/// `min_normal`, 8 friction faces, the right hand with a normal force row, torques within
/// `max_torque`.
fn limited_stack(mu: f64, min_normal: f64, sole: Sole, max_torque: f64) -> StackConfig {
    let limits = ContactLimits {
        friction: mu,
        friction_faces: 8,
        min_normal_force: min_normal,
        sole: Some(sole),
    };
    let mut s = stack();
    for c in &mut s.contacts[..2] {
        c.limits = limits.clone();
    }
    s.settings.max_torque = Some(TorqueLimit::All(max_torque));
    // No wrench is measured in these steps: the paper's law, without the force feedback.
    s.settings.force_kp = 0.0;
    s.settings.force_ki = 0.0;
    s
}

/// A state with the joints away from the neutral and larger velocities than [`state`]'s.
fn varied_state(model: &pfc_dynamics::Model, k: usize) -> (DVector<f64>, DVector<f64>) {
    let mut q = model.neutral();
    q[2] = 0.51;
    for (j, x) in q.iter_mut().enumerate().skip(7) {
        *x = 0.2 * ((j * 5 + k) as f64 * 0.7).sin();
    }
    let v = DVector::from_fn(model.nv, |i, _| 0.3 * ((i * 7 + k * 3) as f64).cos());
    (q, v)
}

/// What a QP step did.
#[derive(Debug)]
struct Outcome {
    qp: QpInfo,
    clipped: usize,
    /// A repeated state solved from the warm start with no search.
    warm: bool,
}

#[test]
fn qp_steps_with_binding_limits_do_not_allocate() {
    let model = models::coman23();
    let states: Vec<_> = (0..30).map(|k| varied_state(&model, k)).collect();
    let small = Sole::Rectangle(SoleRectangle {
        x: [-0.02, 0.05],
        y: [-0.02, 0.02],
    });
    let pentagon = Sole::Polygon(SolePolygon {
        polygon: vec![
            [0.05, 0.0],
            [0.02, 0.02],
            [-0.02, 0.02],
            [-0.02, -0.02],
            [0.02, -0.02],
        ],
    });
    let cases = [
        (0.8, 20.0, small.clone(), 200.0),
        (0.3, 60.0, small.clone(), 200.0),
        (0.2, 80.0, pentagon, 200.0),
        (0.05, 140.0, small, 4.0),
    ];
    // Room for every step's outcome, reserved before counting.
    let mut outcomes = Vec::with_capacity(2 * states.len() * cases.len());
    for (mu, min_normal, sole, max_torque) in cases {
        let s = limited_stack(mu, min_normal, sole, max_torque);
        let (q0, v0) = &states[0];
        let mut ctrl = Controller::new(model.clone(), &s, q0, v0, 0.0).unwrap();
        let mut failures = 0;
        let n = allocations_during(|| {
            for (k, (q, v)) in states.iter().enumerate() {
                // Each state twice: the second step starts warm from the first's active set.
                for rep in 0..2 {
                    let t = (2 * k + rep) as f64 * 0.001;
                    match ctrl.step(t, q, v, &[]) {
                        Ok(out) => {
                            let qp = out.certificate.qp;
                            outcomes.push(Outcome {
                                qp,
                                clipped: out.clipped,
                                warm: rep == 1 && qp.iterations == qp.active,
                            });
                        }
                        Err(_) => failures += 1,
                    }
                }
            }
        });
        let case = format!("μ {mu}, f_min {min_normal} N, |τ| ≤ {max_torque} N·m");
        assert_eq!(failures, 0, "{case}: failed steps");
        assert_eq!(n, 0, "{case}: the steps allocated {n} times");
    }
    // The cases did happen.
    let count = |f: &dyn Fn(&Outcome) -> bool| outcomes.iter().filter(|o| f(o)).count();
    let active = |o: &Outcome| o.qp.outcome == QpOutcome::Optimal && o.qp.active > 0;
    let optimal_active = count(&active);
    let warm = count(&|o| active(o) && o.warm);
    let infeasible = count(&|o| o.qp.outcome == QpOutcome::Infeasible);
    let clipped = count(&|o| o.clipped > 0);
    eprintln!(
        "{} QP steps: {optimal_active} optimal with active limits ({warm} of them warm-started \
         with no search), {infeasible} infeasible, {clipped} clipped",
        outcomes.len()
    );
    assert!(optimal_active > 10, "{outcomes:?}");
    assert!(warm > 5, "{outcomes:?}");
    assert!(infeasible > 5, "{outcomes:?}");
    assert!(clipped > 0, "{outcomes:?}");
}

#[test]
fn the_counter_counts() {
    pfc_tests::alloc::assert_the_counter_counts();
}
