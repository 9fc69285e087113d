//! Bad input, exhaustively, on the configuration validator: property tests (proptest) of
//! random `ConfigChange`s (every op, names that exist and names that do not, rows out of
//! range, huge, negative, NaN and infinite numbers, vectors of any length, whole random
//! `StackConfig`s with random settings) on `coman23` standing still.
//!
//! - On a [`Controller`]: sequences of changes, each applied and then stepped. No panic; a
//!   refusal has a message and leaves the settings, contacts, pending contacts and tasks as
//!   they were, and the next step gives bit for bit the torque of a controller that never saw
//!   the change; every torque is finite.
//! - On the node's core, [`Core::on_config`], with the requests as JSON (NaN written as
//!   `null`, and sometimes a byte flipped or the text cut): no panic; a refused reply says
//!   why and the status's configuration view is unchanged; the next state is answered with a
//!   finite torque, bit for bit the torque of a twin core given the same states and only the
//!   accepted requests.
//!
//! Each test prints how many inputs it tried (`-- --nocapture`); `PFC_PROPTEST_SCALE`
//! multiplies the counts.

use std::cell::Cell;
use std::time::Instant;

use nalgebra::DVector;
use pfc_proto::config::*;
use pfc_proto::messages::*;
use pfc_service::node::core::op_name;
use pfc_service::node::{default_stack, Core, CoreSettings, StateOutcome};
use pfc_service::Controller;
use pfc_tests::fixtures;
use pfc_tests::props::{runner, scale};
use proptest::prelude::*;

// ------------------------------------------------------------------------------------------
// Strategies.

/// Mostly plausible numbers, often wild ones.
fn num() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -2.0..2.0f64,
        3 => -1000.0..1000.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(1e300),
        1 => Just(-1e-300),
        1 => Just(f64::MAX),
        1 => Just(500.0),
        1 => Just(500.0000001),
    ]
}

fn vec3() -> impl Strategy<Value = [f64; 3]> {
    prop_oneof![
        // Near coman23's COM.
        3 => (-0.3..0.3f64, -0.3..0.3f64, 0.2..0.8f64).prop_map(|(x, y, z)| [x, y, z]),
        2 => [num(), num(), num()],
        1 => Just([0.0, 0.0, 1.0]),
    ]
}

fn duration() -> impl Strategy<Value = f64> {
    prop_oneof![4 => 0.0..2.0f64, 1 => num()]
}

fn contact_name() -> impl Strategy<Value = String> {
    prop::sample::select(vec!["l_foot", "r_foot", "r_hand", "l_hand", "nope", ""])
        .prop_map(String::from)
}

fn task_name() -> impl Strategy<Value = String> {
    prop::sample::select(vec!["com", "posture", "hand", "r_foot_hold", "nope", ""])
        .prop_map(String::from)
}

fn frame() -> impl Strategy<Value = FrameRef> {
    let name = prop::sample::select(vec![
        "l_sole", "r_sole", "r_hand", "l_hand", "torso", "pelvis", "bogus", "",
    ])
    .prop_map(String::from);
    prop_oneof![
        3 => name.clone().prop_map(FrameRef::Named),
        1 => (name, vec3()).prop_map(|(link, offset)| FrameRef::Offset { link, offset }),
    ]
}

fn contact() -> impl Strategy<Value = ContactConfig> {
    (
        contact_name(),
        frame(),
        prop::bool::ANY,
        prop::option::of(prop_oneof![
            Just([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
            [vec3(), vec3(), vec3()],
        ]),
        prop::option::of(vec3()),
        prop::collection::vec(
            (0usize..8, num()).prop_map(|(row, target)| ForceRow { row, target }),
            0..4,
        ),
        prop::option::of(
            (
                prop_oneof![0.0..1.0f64, num()],
                prop_oneof![0.0..400.0f64, num()],
            )
                .prop_map(|(kp, ki)| ForceGains { kp, ki }),
        ),
        limits(),
    )
        .prop_map(
            |(name, frame, point, directions, normal, force_control, force_gains, limits)| {
                ContactConfig {
                    name,
                    frame,
                    kind: if point {
                        ContactKind::Point
                    } else {
                        ContactKind::Surface
                    },
                    directions,
                    normal,
                    force_control,
                    force_gains,
                    limits,
                }
            },
        )
}

/// Contact limits: mostly the defaults or plausible ones, else hostile (NaN or negative
/// friction, too few or many faces, a degenerate, non-convex or oversized sole).
fn limits() -> impl Strategy<Value = ContactLimits> {
    let sole = prop_oneof![
        ([num(), num()], [num(), num()]).prop_map(|(x, y)| Sole::Rectangle(SoleRectangle { x, y })),
        prop::collection::vec([num(), num()], 0..10)
            .prop_map(|polygon| Sole::Polygon(SolePolygon { polygon })),
    ];
    prop_oneof![
        3 => Just(ContactLimits::default()),
        2 => (0.2..1.2f64, 3usize..8, 0.0..20.0f64).prop_map(|(friction, friction_faces, min_normal_force)| {
            ContactLimits {
                friction,
                friction_faces,
                min_normal_force,
                sole: None,
            }
        }),
        2 => (num(), 0usize..20, num(), prop::option::of(sole)).prop_map(
            |(friction, friction_faces, min_normal_force, sole)| ContactLimits {
                friction,
                friction_faces,
                min_normal_force,
                sole,
            }
        ),
    ]
}

fn task() -> impl Strategy<Value = TaskConfig> {
    // Axes are typed at decode (a bad string is not a `TaskConfig`): five of them.
    let axes = prop::sample::select(vec!["xy", "xyz", "z", "x", "yz"])
        .prop_map(|a| a.parse::<Axes>().unwrap());
    let rows =
        prop::sample::select(vec!["xyz", "xyz rx ry rz", "rz", "", "w"]).prop_map(String::from);
    let kind = prop_oneof![
        (axes, prop::option::of(vec3())).prop_map(|(axes, target)| TaskKind::Com { axes, target }),
        (
            frame(),
            rows,
            prop::option::of(vec3()),
            prop::option::of(vec3())
        )
            .prop_map(|(frame, rows, position, rpy)| TaskKind::Frame {
                frame,
                rows,
                position,
                rpy
            }),
        (
            prop::bool::ANY,
            prop::option::of(prop::collection::vec(num(), 0..30))
        )
            .prop_map(|(joints_only, target)| TaskKind::Posture {
                joints_only,
                target
            }),
    ];
    (
        task_name(),
        kind,
        prop_oneof![3 => 0.0..2000.0f64, 1 => num()],
        prop::option::of(num()),
    )
        .prop_map(|(name, kind, kp, kd)| TaskConfig { name, kind, kp, kd })
}

fn settings() -> impl Strategy<Value = ControllerSettings> {
    let maybe = |s: BoxedStrategy<f64>| prop::option::weighted(0.2, s);
    (
        (
            prop::bool::ANY,
            prop::bool::ANY,
            maybe(prop_oneof![Just(1e-10), num()].boxed()),
            maybe(prop_oneof![0.0..100.0f64, num()].boxed()),
            maybe(num().boxed()),
            maybe(prop_oneof![0.0..1000.0f64, num()].boxed()),
        ),
        (
            maybe(prop_oneof![0.0..2e4f64, num()].boxed()),
            prop::option::weighted(
                0.2,
                prop_oneof![
                    num().prop_map(TorqueLimit::All),
                    prop::collection::vec(prop_oneof![3 => 1.0..100.0f64, 1 => num()], 20..26)
                        .prop_map(TorqueLimit::PerJoint),
                ],
            ),
            prop::bool::weighted(0.9),
            maybe(num().boxed()),
            prop::option::weighted(
                0.2,
                (vec3(), vec3()).prop_map(|(min, max)| ComBounds { min, max }),
            ),
            maybe(prop_oneof![0.0..1.0f64, num()].boxed()),
        ),
        (
            maybe(prop_oneof![0.0..1.0f64, num()].boxed()),
            maybe(prop_oneof![0.0..400.0f64, num()].boxed()),
            maybe(num().boxed()),
        ),
    )
        .prop_map(
            |(
                (righetti, hard, rtol, damping, threshold, max_force),
                (max_kp, max_torque, clip, com_step, com_bounds, handover),
                (force_kp, force_ki, max_correction),
            )| {
                let d = ControllerSettings::default();
                ControllerSettings {
                    mode: if righetti {
                        ControlMode::Righetti
                    } else {
                        ControlMode::PartialForce
                    },
                    transitions: if hard {
                        TransitionMode::Hard
                    } else {
                        TransitionMode::Smooth
                    },
                    pinv_rtol: rtol.unwrap_or(d.pinv_rtol),
                    constraint_damping: damping.unwrap_or(d.constraint_damping),
                    contact_threshold: threshold.unwrap_or(d.contact_threshold),
                    max_force: max_force.unwrap_or(d.max_force),
                    max_kp: max_kp.unwrap_or(d.max_kp),
                    max_torque,
                    clip_to_effort_limits: clip,
                    max_com_step: com_step.unwrap_or(d.max_com_step),
                    com_bounds,
                    hold_kp: d.hold_kp,
                    handover_time: handover.unwrap_or(d.handover_time),
                    force_kp: force_kp.unwrap_or(d.force_kp),
                    force_ki: force_ki.unwrap_or(d.force_ki),
                    max_force_correction: max_correction.unwrap_or(d.max_force_correction),
                    ..d
                }
            },
        )
}

fn stack() -> impl Strategy<Value = StackConfig> {
    let feet = prop::bool::weighted(0.7);
    (
        feet,
        prop::collection::vec(contact(), 0..3),
        prop::collection::vec(task(), 0..4),
        settings(),
    )
        .prop_map(|(feet, mut contacts, tasks, settings)| {
            if feet {
                contacts.splice(0..0, default_stack().contacts);
            }
            StackConfig {
                contacts,
                tasks,
                settings,
            }
        })
}

fn change() -> impl Strategy<Value = ConfigChange> {
    prop_oneof![
        3 => (contact_name(), 0usize..8, num(), duration()).prop_map(|(contact, row, target, duration)| {
            ConfigChange::SetForce { contact, row, target, duration }
        }),
        2 => (contact_name(), 0usize..8).prop_map(|(contact, row)| ConfigChange::SupportRow { contact, row }),
        2 => (contact_name(), prop_oneof![0.0..1.0f64, num()], prop_oneof![0.0..400.0f64, num()]).prop_map(
            |(contact, kp, ki)| ConfigChange::SetForceGains { contact, gains: ForceGains { kp, ki } }
        ),
        3 => (prop::option::of(task_name()), vec3(), duration()).prop_map(|(task, target, duration)| {
            ConfigChange::SetCom { task, target, duration }
        }),
        1 => (task_name(), vec3(), prop::option::of(vec3()), duration()).prop_map(
            |(task, position, rpy, duration)| ConfigChange::SetFrame { task, position, rpy, duration }
        ),
        2 => (task_name(), prop::collection::vec(num(), 20..26), duration()).prop_map(
            |(task, target, duration)| ConfigChange::SetPosture { task, target, duration }
        ),
        3 => (task_name(), prop_oneof![0.0..2e4f64, num()], prop::option::of(num()), duration()).prop_map(
            |(task, kp, kd, duration)| ConfigChange::SetGains { task, kp, kd, duration }
        ),
        2 => (contact(), duration(), prop::option::of(task_name()), prop::bool::ANY).prop_map(
            |(contact, duration, release_task, immediate)| ConfigChange::AddContact {
                contact, duration, release_task, immediate
            }
        ),
        2 => (contact_name(), duration()).prop_map(|(contact, duration)| ConfigChange::RemoveContact { contact, duration }),
        1 => task_name().prop_map(|task| ConfigChange::RemoveTask { task }),
        2 => (task(), prop::option::of(0usize..6)).prop_map(|(task, priority)| ConfigChange::AddTask { task, priority }),
        3 => stack().prop_map(|stack| ConfigChange::SetStack { stack }),
    ]
}

// ------------------------------------------------------------------------------------------
// The properties.

/// What a refusal must leave unchanged.
fn snapshot(
    c: &Controller,
) -> (
    ControllerSettings,
    Vec<pfc_service::Contact>,
    Vec<String>,
    Vec<pfc_service::Task>,
) {
    (
        c.settings().clone(),
        c.contacts().to_vec(),
        c.pending_contacts().map(String::from).collect(),
        c.tasks().to_vec(),
    )
}

#[derive(Default, Debug)]
struct Tally {
    changes: Cell<u64>,
    accepted: Cell<u64>,
    refused: Cell<u64>,
    steps: Cell<u64>,
    steps_failed: Cell<u64>,
}

fn bump(c: &Cell<u64>) {
    c.set(c.get() + 1);
}

#[test]
fn random_changes_on_the_controller() {
    let model = pfc_dynamics::models::coman23();
    let (q, v, w) = fixtures::standing(&model);
    let (q, v) = (DVector::from_vec(q), DVector::from_vec(v));
    let mut base = Controller::new(model, &default_stack(), &q, &v, 0.0).unwrap();
    base.step(0.0, &q, &v, &w).unwrap();
    let tally = Tally::default();
    let start = Instant::now();
    let cases = 6000;
    runner(cases)
        .run(&prop::collection::vec(change(), 1..5), |changes| {
            let mut c = base.clone();
            for (i, change) in changes.iter().enumerate() {
                let t = 0.001 * (i + 1) as f64;
                bump(&tally.changes);
                let before = snapshot(&c);
                let untouched = c.clone();
                match c.apply(change, t) {
                    Ok(()) => bump(&tally.accepted),
                    Err(e) => {
                        bump(&tally.refused);
                        prop_assert!(!e.to_string().trim().is_empty());
                        prop_assert!(
                            snapshot(&c) == before,
                            "{change:?} refused ({e}) changed the configuration"
                        );
                        // The next step is the one of a controller that never saw the change,
                        // bit for bit (its torque's bits, or both fail).
                        let mut u = untouched;
                        let bits = |tau: &DVector<f64>| -> Vec<u64> {
                            tau.iter().map(|x| x.to_bits()).collect()
                        };
                        let a = c.step(t, &q, &v, &w).map(|o| bits(&o.tau));
                        let b = u.step(t, &q, &v, &w).map(|o| bits(&o.tau));
                        prop_assert_eq!(a.ok(), b.ok());
                    }
                }
                bump(&tally.steps);
                match c.step(t, &q, &v, &w) {
                    Ok(out) => prop_assert!(
                        out.tau.iter().all(|x| x.is_finite()),
                        "non-finite torque after {change:?}"
                    ),
                    Err(e) => {
                        bump(&tally.steps_failed);
                        prop_assert!(!e.to_string().trim().is_empty());
                    }
                }
            }
            Ok(())
        })
        .unwrap();
    println!(
        "Controller::apply: {} random changes in {} sequences ({} accepted, {} refused), {} steps ({} failed with an error, no non-finite torque), {:.1} s",
        tally.changes.get(),
        cases * scale(),
        tally.accepted.get(),
        tally.refused.get(),
        tally.steps.get(),
        tally.steps_failed.get(),
        start.elapsed().as_secs_f64()
    );
    assert!(
        tally.accepted.get() > 0 && tally.refused.get() > 0,
        "{tally:?}"
    );
}

/// A request's JSON, sometimes damaged.
#[derive(Clone, Debug)]
enum Damage {
    None,
    Flip(usize, u8),
    Cut(usize),
}

#[test]
fn random_requests_on_the_core() {
    let model = pfc_dynamics::models::coman23();
    let (q, v, w) = fixtures::standing(&model);
    let now = Instant::now();
    let settings = CoreSettings {
        config_rate: 1e12,
        config_burst: 1e12,
        ..CoreSettings::default()
    };
    let new_core = || {
        Core::new(
            model.clone(),
            "coman23".into(),
            "pfc/coman23".into(),
            default_stack(),
            settings.clone(),
            now,
        )
    };
    // The twin is given the same states and only the requests the core accepted: it never
    // sees a refused one, so the core's every torque must be the twin's, bit for bit.
    let (mut core, mut twin) = (new_core(), new_core());
    let mut seq = 1u64;
    for c in [&mut core, &mut twin] {
        let answer = c.on_state(&encode(&fixtures::state(seq, &q, &v, &w)), now);
        assert!(matches!(answer, StateOutcome::Answer { .. }));
    }
    let id = Cell::new(0u64);
    let (tried, accepted, refused, holds) = (
        Cell::new(0u64),
        Cell::new(0u64),
        Cell::new(0u64),
        Cell::new(0u64),
    );
    let core = std::cell::RefCell::new(core);
    let twin = std::cell::RefCell::new(twin);
    let seq = std::cell::RefCell::new(&mut seq);
    let start = Instant::now();
    let damage = prop_oneof![
        6 => Just(Damage::None),
        1 => (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Damage::Flip(i, b)),
        1 => any::<usize>().prop_map(Damage::Cut),
    ];
    let t_field = prop::option::weighted(0.1, num());
    runner(8000)
        .run(
            &(prop::collection::vec(change(), 1..4), t_field, damage),
            |(changes, t, damage)| {
                bump(&tried);
                id.set(id.get() + 1);
                let mut core = core.borrow_mut();
                let mut twin = twin.borrow_mut();
                let mut seq = seq.borrow_mut();
                let req = ConfigRequest {
                    version: PROTOCOL_VERSION,
                    client: "proptest".into(),
                    id: id.get(),
                    changes,
                    t: t.map(|x| x + **seq as f64 * 1e-3),
                    token: None,
                };
                let mut payload = encode(&req);
                match damage {
                    Damage::None => {}
                    Damage::Flip(i, b) => {
                        let n = payload.len();
                        payload[i % n] = b;
                    }
                    Damage::Cut(i) => payload.truncate(i % payload.len()),
                }
                let before = core.status(now).config;
                let reply = core.on_config(&payload, now);
                if reply.accepted {
                    bump(&accepted);
                    prop_assert!(reply.error.is_none());
                    let r = twin.on_config(&payload, now);
                    prop_assert!(r.accepted, "the twin refused what the core accepted: {r:?}");
                } else {
                    bump(&refused);
                    let error = reply.error.clone().unwrap_or_default();
                    prop_assert!(
                        error.ends_with("the previous configuration is kept"),
                        "{error}"
                    );
                    prop_assert!(reply.kind.is_some());
                    prop_assert!(
                        core.status(now).config == before,
                        "refused ({error}) but changed"
                    );
                }
                **seq += 1;
                let state = fixtures::state(**seq, &q, &v, &w);
                let payload = encode(&state);
                let bits = |tau: &[f64]| tau.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                match (core.on_state(&payload, now), twin.on_state(&payload, now)) {
                    (
                        StateOutcome::Answer { torque, .. },
                        StateOutcome::Answer { torque: other, .. },
                    ) => {
                        prop_assert!(torque.tau.iter().all(|x| x.is_finite()));
                        if torque.status == TorqueStatus::Hold {
                            bump(&holds);
                        }
                        prop_assert_eq!(torque.status, other.status);
                        prop_assert_eq!(
                            bits(&torque.tau),
                            bits(&other.tau),
                            "the torque differs from the twin's, which never saw the refused requests"
                        );
                    }
                    _ => prop_assert!(false, "a good state was ignored"),
                }
                Ok(())
            },
        )
        .unwrap();
    println!(
        "Core::on_config: {} random requests ({} accepted, {} refused), each followed by a state answered with a finite torque ({} holds), {:.1} s",
        tried.get(),
        accepted.get(),
        refused.get(),
        holds.get(),
        start.elapsed().as_secs_f64()
    );
    assert!(accepted.get() > 0 && refused.get() > 0);
}

/// The name a refusal and `pfc control` give a change is the `op` of its JSON.
#[test]
fn op_name_is_the_json_op() {
    runner(2000)
        .run(&change(), |change| {
            let json = serde_json::to_value(&change).unwrap();
            prop_assert_eq!(json["op"].as_str(), Some(op_name(&change)));
            Ok(())
        })
        .unwrap();
}
