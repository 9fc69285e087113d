//! `Controller::step` allocates nothing with the QP on and its limits binding: soles, tight
//! friction, minimum normal forces and torque bounds, over states where the QP is optimal with
//! active limits, infeasible (the least-violating fallback), and warm-started; and with the
//! certificate's rigid-contact force prediction (a clipped torque).

use nalgebra::DVector;
use pfc_dynamics::models;
use pfc_proto::config::*;
use pfc_service::law::QpOutcome;
use pfc_service::Controller;
use pfc_tests::alloc::{allocations_during, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn contact(name: &str, frame: &str, kind: ContactKind, l: ContactLimits) -> ContactConfig {
    ContactConfig {
        name: name.into(),
        frame: FrameRef::Named(frame.into()),
        kind,
        directions: None,
        limits: l,
        normal: (kind == ContactKind::Point).then_some([0.0, 1.0, 0.0]),
        force_control: if kind == ContactKind::Point {
            vec![ForceRow {
                row: 0,
                target: 20.0,
            }]
        } else {
            vec![]
        },
    }
}

fn stack(mu: f64, min_normal: f64, max_torque: f64) -> StackConfig {
    let sole = ContactLimits {
        friction: mu,
        friction_faces: 8,
        min_normal_force: min_normal,
        sole: Some(Sole::Rectangle(SoleRectangle {
            x: [-0.02, 0.05],
            y: [-0.02, 0.02],
        })),
    };
    StackConfig {
        contacts: vec![
            contact("l_foot", "l_sole", ContactKind::Surface, sole.clone()),
            contact("r_foot", "r_sole", ContactKind::Surface, sole),
            contact(
                "r_hand",
                "r_hand",
                ContactKind::Point,
                ContactLimits::default(),
            ),
        ],
        tasks: vec![
            TaskConfig::com("com", "xy", 100.0),
            TaskConfig::posture("posture", 10.0),
        ],
        settings: ControllerSettings {
            constraint_damping: 50.0,
            clip_to_effort_limits: false,
            max_torque: Some(TorqueLimit::All(max_torque)),
            ..ControllerSettings::default()
        },
    }
}

fn state(model: &pfc_dynamics::Model, k: usize) -> (DVector<f64>, DVector<f64>) {
    let mut q = model.neutral();
    q[2] = 0.51;
    for (j, x) in q.iter_mut().enumerate().skip(7) {
        *x = 0.2 * ((j * 5 + k) as f64 * 0.7).sin();
    }
    let v = DVector::from_fn(model.nv, |i, _| 0.3 * ((i * 7 + k * 3) as f64).cos());
    (q, v)
}

#[test]
fn qp_steps_do_not_allocate() {
    let model = models::coman23();
    let states: Vec<_> = (0..30).map(|k| state(&model, k)).collect();
    let mut outcomes = Vec::with_capacity(200);
    let mut total = 0;
    for (mu, min_normal, max_torque) in [(0.8, 20.0, 200.0), (0.2, 80.0, 200.0), (0.05, 140.0, 4.0)]
    {
        let s = stack(mu, min_normal, max_torque);
        let mut ctrl = Controller::new(model.clone(), &s, &states[0].0, &states[0].1, 0.0).unwrap();
        let n = allocations_during(|| {
            for (k, (q, v)) in states.iter().enumerate() {
                // Each state twice: the second step starts warm from the first's active set.
                for rep in 0..2 {
                    let t = (2 * k + rep) as f64 * 0.001;
                    let out = ctrl.step(t, q, v, &[]).unwrap();
                    outcomes.push((
                        out.certificate.qp.outcome,
                        out.certificate.qp.active,
                        out.clipped,
                    ));
                }
            }
        });
        total += n;
    }
    assert_eq!(total, 0, "the steps allocated {total} times");
    // The cases did happen.
    let optimal_active = outcomes
        .iter()
        .filter(|o| o.0 == QpOutcome::Optimal && o.1 > 0)
        .count();
    let infeasible = outcomes
        .iter()
        .filter(|o| o.0 == QpOutcome::Infeasible)
        .count();
    let clipped = outcomes.iter().filter(|o| o.2 > 0).count();
    assert!(optimal_active > 10, "{outcomes:?}");
    assert!(infeasible > 5, "{outcomes:?}");
    assert!(clipped > 0, "{outcomes:?}");
}
