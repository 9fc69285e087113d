//! The controller's safety limits on `coman23` standing still: force targets (`max_force`),
//! COM targets (`max_com_step`, `com_bounds`), gains (`max_kp`) and torques per joint
//! (`max_torque`, `clip_to_effort_limits`). A request beyond a limit is refused with an error
//! naming the setting, and the configuration stays as it was; torques are clipped and the
//! clipped joints reported; a later stack cannot loosen the limits the controller started
//! with. The same refusals through the node's core (`Core::on_config`) reach the client's
//! reply. A state with a non-finite number anywhere is refused by the step, naming it.

use std::time::Instant;

use nalgebra::DVector;
use pfc_proto::config::*;
use pfc_proto::messages::*;
use pfc_service::node::{default_stack, Core, CoreSettings};
use pfc_service::{ControlError, Controller};
use pfc_tests::fixtures;

struct Standing {
    q: DVector<f64>,
    v: DVector<f64>,
    w: Vec<pfc_proto::ContactWrench>,
}

fn standing() -> Standing {
    let (q, v, w) = fixtures::standing(&pfc_dynamics::models::coman23());
    Standing {
        q: DVector::from_vec(q),
        v: DVector::from_vec(v),
        w,
    }
}

fn controller(settings: ControllerSettings) -> (Controller, Standing) {
    let s = standing();
    let mut stack = default_stack();
    stack.settings = settings;
    let c = Controller::new(pfc_dynamics::models::coman23(), &stack, &s.q, &s.v, 0.0)
        .expect("the default stack holds coman23 standing");
    (c, s)
}

/// Applies `change` and expects a refusal naming `needle`; the settings, contacts and tasks
/// are unchanged and the next step gives the same torque as before.
fn refused(c: &mut Controller, s: &Standing, change: &ConfigChange, needle: &str) -> String {
    let before = c.step(0.001, &s.q, &s.v, &s.w).unwrap().tau.clone();
    let settings = c.settings().clone();
    let names: Vec<String> = c.tasks().iter().map(|t| t.name.clone()).collect();
    let rows: Vec<_> = c.contacts().iter().map(|k| k.rows).collect();
    let e = c
        .apply(change, 0.001)
        .expect_err(&format!("{change:?} must be refused"));
    let msg = e.to_string();
    assert!(msg.contains(needle), "'{msg}' should name '{needle}'");
    assert_eq!(c.settings(), &settings);
    assert_eq!(
        c.tasks().iter().map(|t| t.name.clone()).collect::<Vec<_>>(),
        names
    );
    assert_eq!(
        c.contacts().iter().map(|k| k.rows).collect::<Vec<_>>(),
        rows
    );
    let after = c.step(0.001, &s.q, &s.v, &s.w).unwrap().tau.clone();
    assert_eq!(before, after, "the refused change changed nothing");
    msg
}

fn set_force(target: f64) -> ConfigChange {
    ConfigChange::SetForce {
        contact: "r_foot".into(),
        row: 2,
        target,
        duration: 0.5,
    }
}

fn set_com(target: [f64; 3]) -> ConfigChange {
    ConfigChange::SetCom {
        task: None,
        target,
        duration: 1.0,
    }
}

#[test]
fn force_targets_beyond_max_force_are_refused() {
    let (mut c, s) = controller(ControllerSettings {
        max_force: 200.0,
        ..Default::default()
    });
    let msg = refused(&mut c, &s, &set_force(200.5), "settings.max_force");
    assert!(msg.contains("beyond the limit 200"), "{msg}");
    refused(&mut c, &s, &set_force(-250.0), "settings.max_force");
    refused(&mut c, &s, &set_force(f64::NAN), "non-finite");
    // A contact made with a target beyond the limit.
    let mut hand = ContactConfig::surface("r_hand", "r_hand");
    hand.kind = ContactKind::Point;
    hand.force_control = vec![ForceRow {
        row: 0,
        target: 300.0,
    }];
    refused(
        &mut c,
        &s,
        &ConfigChange::AddContact {
            contact: hand,
            duration: 1.0,
            release_task: None,
            immediate: false,
        },
        "settings.max_force",
    );
    c.apply(&set_force(200.0), 0.001)
        .expect("at the limit is allowed");
}

#[test]
fn com_targets_outside_the_step_or_the_box_are_refused() {
    let (c0, s) = controller(ControllerSettings::default());
    let com = c0.data().com;
    let (mut c, _) = controller(ControllerSettings {
        max_com_step: 0.05,
        com_bounds: Some(ComBounds {
            min: [com.x - 0.03, com.y - 0.04, 0.3],
            max: [com.x + 0.03, com.y + 0.04, 0.7],
        }),
        ..Default::default()
    });
    // Too far from the COM now.
    refused(
        &mut c,
        &s,
        &set_com([com.x, com.y + 0.06, com.z]),
        "settings.max_com_step",
    );
    // Within the step, outside the box (x above its max, y below its min).
    let msg = refused(
        &mut c,
        &s,
        &set_com([com.x + 0.035, com.y, com.z]),
        "settings.com_bounds",
    );
    assert!(msg.contains("COM target x"), "{msg}");
    refused(
        &mut c,
        &s,
        &set_com([com.x, com.y - 0.045, com.z]),
        "settings.com_bounds",
    );
    // The task controls x and y only: z is not checked.
    c.apply(&set_com([com.x + 0.02, com.y - 0.03, 5.0]), 0.001)
        .expect("inside the box on the task's axes");
    // A new COM task with an explicit target is checked too.
    let mut task = TaskConfig::com("com2", "xyz", 50.0);
    task.kind = TaskKind::Com {
        axes: Axes::XYZ,
        target: Some([com.x + 0.035, com.y, com.z]),
    };
    refused(
        &mut c,
        &s,
        &ConfigChange::AddTask {
            task,
            priority: None,
        },
        "settings.com_bounds",
    );
    // Bad boxes are refused as settings.
    let mut stack = default_stack();
    stack.settings = c.settings().clone();
    stack.settings.com_bounds = Some(ComBounds {
        min: [0.1, 0.0, 0.0],
        max: [0.0, 0.1, 1.0],
    });
    refused(
        &mut c,
        &s,
        &ConfigChange::SetStack {
            stack: stack.clone(),
        },
        "com_bounds.min[0]",
    );
    stack.settings.com_bounds = Some(ComBounds {
        min: [f64::NEG_INFINITY, 0.0, 0.0],
        max: [0.0, 0.1, 1.0],
    });
    refused(&mut c, &s, &ConfigChange::SetStack { stack }, "com_bounds");
}

/// Force-feedback gains beyond `max_force_kp` / `max_force_ki` (which would make the loop
/// through the measured force oscillate) are refused, naming the setting, wherever they are
/// asked: `set_force_gains`, a contact's `force_gains`, the settings' defaults; and a stack
/// may not loosen those limits.
#[test]
fn force_gains_beyond_their_limits_are_refused() {
    let (mut c, s) = controller(ControllerSettings::default());
    let d = ControllerSettings::default();
    let set = |kp: f64, ki: f64| ConfigChange::SetForceGains {
        contact: "l_foot".into(),
        gains: ForceGains { kp, ki },
    };
    refused(
        &mut c,
        &s,
        &set(d.max_force_kp * 1.01, 0.0),
        "settings.max_force_kp",
    );
    refused(
        &mut c,
        &s,
        &set(0.1, d.max_force_ki + 1.0),
        "settings.max_force_ki",
    );
    refused(&mut c, &s, &set(-0.1, 0.0), "must not be negative");
    refused(
        &mut c,
        &s,
        &set(f64::NAN, 0.0),
        "force kp of contact 'l_foot'",
    );
    let unknown = ConfigChange::SetForceGains {
        contact: "l_fot".into(),
        gains: ForceGains::default(),
    };
    refused(&mut c, &s, &unknown, "l_fot");
    let mut stack = default_stack();
    stack.contacts[1].force_gains = Some(ForceGains { kp: 0.0, ki: 1e4 });
    let msg = refused(
        &mut c,
        &s,
        &ConfigChange::SetStack {
            stack: stack.clone(),
        },
        "settings.max_force_ki",
    );
    assert!(msg.contains("r_foot"), "{msg}");
    stack.contacts[1].force_gains = None;
    stack.settings.force_kp = 0.9;
    let change = ConfigChange::SetStack {
        stack: stack.clone(),
    };
    refused(&mut c, &s, &change, "settings.max_force_kp");
    stack.settings.force_kp = 0.0;
    stack.settings.max_force_ki = 2.0 * d.max_force_ki;
    let change = ConfigChange::SetStack { stack };
    refused(&mut c, &s, &change, "settings.max_force_ki");
    c.apply(&set(d.max_force_kp, d.max_force_ki), 0.001)
        .unwrap();
}

#[test]
fn gains_beyond_max_kp_are_refused() {
    let (mut c, s) = controller(ControllerSettings {
        max_kp: 400.0,
        ..Default::default()
    });
    let gains = |kp: f64, kd: Option<f64>| ConfigChange::SetGains {
        task: "com".into(),
        kp,
        kd,
        duration: 0.1,
    };
    refused(&mut c, &s, &gains(401.0, None), "settings.max_kp");
    refused(&mut c, &s, &gains(100.0, Some(41.0)), "settings.max_kp");
    refused(&mut c, &s, &gains(-1.0, None), "must not be negative");
    let mut task = TaskConfig::posture("posture2", 1000.0);
    task.kp = 1000.0;
    refused(
        &mut c,
        &s,
        &ConfigChange::AddTask {
            task,
            priority: None,
        },
        "settings.max_kp",
    );
    c.apply(&gains(400.0, Some(40.0)), 0.001).unwrap();
}

/// The joint of coman23 with the largest standing torque, and that torque.
/// Steps `c` at a state that must be refused as invalid, with a message naming `needle`.
fn refuses_state(
    c: &mut Controller,
    t: f64,
    q: &DVector<f64>,
    v: &DVector<f64>,
    w: &[pfc_proto::ContactWrench],
    needle: &str,
) {
    match c.step(t, q, v, w) {
        Err(ControlError::InvalidState(m)) => {
            assert!(m.contains(needle), "'{m}' should name '{needle}'");
        }
        other => panic!(
            "a state with '{needle}' was not refused as an invalid state: {:?}",
            other.map(|o| o.tau.clone())
        ),
    }
}

/// A non-finite wrench component is no measurement: the step runs as if that contact's
/// wrench were missing (bit for bit), with a finite torque; a force-controlled row with
/// feedback on it is counted in `feedback_missing` (`exact/feedback.rs`).
#[test]
fn a_non_finite_measured_wrench_counts_as_missing() {
    let (mut c, s) = controller(ControllerSettings::default());
    c.step(0.001, &s.q, &s.v, &s.w).unwrap();
    let bits = |tau: &DVector<f64>| tau.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let mut tried = 0;
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for k in 0..s.w.len() {
            let mut without = s.w.clone();
            without.remove(k);
            let want = bits(&c.clone().step(0.002, &s.q, &s.v, &without).unwrap().tau);
            for j in 0..6 {
                let mut w = s.w.clone();
                if j < 3 {
                    w[k].force[j] = bad;
                } else {
                    w[k].moment[j - 3] = bad;
                }
                let out = c.clone().step(0.002, &s.q, &s.v, &w).unwrap().clone();
                assert!(out.tau.iter().all(|x| x.is_finite()));
                assert_eq!(bits(&out.tau), want, "{bad} in {}[{j}]", w[k].name);
                tried += 1;
            }
        }
    }
    assert_eq!(tried, 3 * 12);
}

/// A non-finite number anywhere in the time, q or v of a state is refused by the step as an
/// invalid state naming the entry, and changes nothing: the next good step's torque is, bit
/// for bit, that of a controller that never saw the bad states. (Over Zenoh a non-finite
/// number cannot arrive, JSON has none; an in-process caller can pass one.)
#[test]
fn a_non_finite_number_anywhere_in_a_state_is_refused() {
    let (mut c, s) = controller(ControllerSettings::default());
    c.step(0.001, &s.q, &s.v, &s.w).unwrap();
    let mut untouched = c.clone();
    assert!(!s.w.is_empty(), "the standing state has measured wrenches");
    let mut tried = 0;
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        refuses_state(&mut c, bad, &s.q, &s.v, &s.w, "t is not finite");
        for i in 0..s.q.len() {
            let mut q = s.q.clone();
            q[i] = bad;
            refuses_state(
                &mut c,
                0.002,
                &q,
                &s.v,
                &s.w,
                &format!("q[{i}] is not finite"),
            );
        }
        for i in 0..s.v.len() {
            let mut v = s.v.clone();
            v[i] = bad;
            refuses_state(
                &mut c,
                0.002,
                &s.q,
                &v,
                &s.w,
                &format!("v[{i}] is not finite"),
            );
        }
        tried += 1 + s.q.len() + s.v.len();
    }
    assert_eq!(tried, 3 * (1 + 30 + 29));
    let bits = |tau: &DVector<f64>| tau.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let a = bits(&c.step(0.002, &s.q, &s.v, &s.w).unwrap().tau);
    let b = bits(&untouched.step(0.002, &s.q, &s.v, &s.w).unwrap().tau);
    assert_eq!(a, b, "the refused states changed the next torque");
}

fn loaded_joint() -> (usize, f64) {
    let (mut c, s) = controller(ControllerSettings::default());
    let tau = c.step(0.0, &s.q, &s.v, &s.w).unwrap().tau.clone();
    assert_eq!(c.output().clipped, 0, "standing needs no clipping");
    let k = tau.iamax();
    (k, tau[k])
}

#[test]
fn torques_are_clipped_per_joint_and_reported() {
    let (k, tau_k) = loaded_joint();
    assert!(tau_k.abs() > 1.0, "joint {k} carries {tau_k} N·m");
    let n = 23;
    let mut limits = vec![1000.0; n];
    limits[k] = 0.5 * tau_k.abs();
    let (mut c, s) = controller(ControllerSettings {
        max_torque: Some(TorqueLimit::PerJoint(limits.clone())),
        ..Default::default()
    });
    assert_eq!(c.torque_limits()[k], limits[k]);
    let out = c.step(0.0, &s.q, &s.v, &s.w).unwrap();
    assert_eq!(
        out.tau[k],
        limits[k] * tau_k.signum(),
        "clipped to its bound"
    );
    assert_eq!(out.clipped, 1);
    assert_eq!(out.clipped_joints, vec![k]);
    // The URDF's effort limits still apply where they are lower than max_torque.
    let effort: Vec<f64> = c.model().joints[2..]
        .iter()
        .map(|j| j.limits.effort)
        .collect();
    for j in 0..n {
        assert_eq!(c.torque_limits()[j], limits[j].min(effort[j]), "joint {j}");
    }
    // One bound for every joint.
    let (mut c, s) = controller(ControllerSettings {
        max_torque: Some(TorqueLimit::All(0.5 * tau_k.abs())),
        clip_to_effort_limits: false,
        ..Default::default()
    });
    let out = c.step(0.0, &s.q, &s.v, &s.w).unwrap();
    assert!(out.clipped >= 1 && out.clipped_joints.contains(&k));
    assert_eq!(out.clipped_joints.len(), out.clipped);
    assert!(out.tau.iter().all(|x| x.abs() <= 0.5 * tau_k.abs()));
}

#[test]
fn bad_torque_bounds_are_refused() {
    let s = standing();
    let model = pfc_dynamics::models::coman23();
    let build = |m: TorqueLimit| {
        let mut stack = default_stack();
        stack.settings.max_torque = Some(m);
        Controller::new(model.clone(), &stack, &s.q, &s.v, 0.0).map(|_| ())
    };
    let e = build(TorqueLimit::PerJoint(vec![10.0; 5])).unwrap_err();
    assert!(
        matches!(
            e,
            ControlError::WrongDimension {
                expected: 23,
                got: 5,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("max_torque"), "{e}");
    let mut bad = vec![10.0; 23];
    bad[4] = f64::INFINITY;
    let e = build(TorqueLimit::PerJoint(bad.clone())).unwrap_err();
    assert!(e.to_string().contains("max_torque[4]"), "{e}");
    bad[4] = -1.0;
    let e = build(TorqueLimit::PerJoint(bad)).unwrap_err();
    assert!(e.to_string().contains("max_torque[4]"), "{e}");
    assert!(build(TorqueLimit::All(0.0)).is_err());
    assert!(build(TorqueLimit::All(f64::NAN)).is_err());
    // The JSON forms: a number, a list, anything else explained.
    let parse = |json: &str| serde_json::from_str::<ControllerSettings>(json);
    assert_eq!(
        parse(r#"{"max_torque": 40}"#).unwrap().max_torque,
        Some(TorqueLimit::All(40.0))
    );
    assert_eq!(
        parse(r#"{"max_torque": [1, 2.5]}"#).unwrap().max_torque,
        Some(TorqueLimit::PerJoint(vec![1.0, 2.5]))
    );
    let e = parse(r#"{"max_torque": "high"}"#).unwrap_err().to_string();
    assert!(e.contains("a torque bound"), "{e}");
    let e = parse(r#"{"com_bounds": {"min": [0, 0, 0]}}"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("max"), "{e}");
}

#[test]
fn a_new_stack_cannot_loosen_the_starting_limits() {
    let start = ControllerSettings {
        max_force: 100.0,
        max_kp: 500.0,
        max_com_step: 0.1,
        max_torque: Some(TorqueLimit::All(80.0)),
        com_bounds: Some(ComBounds {
            min: [-0.2, -0.2, 0.2],
            max: [0.2, 0.2, 0.8],
        }),
        ..Default::default()
    };
    let (mut c, s) = controller(start.clone());
    let with = |f: &dyn Fn(&mut ControllerSettings)| {
        let mut stack = default_stack();
        stack.settings = start.clone();
        f(&mut stack.settings);
        ConfigChange::SetStack { stack }
    };
    // A stack without settings asks the defaults, which are looser.
    refused(
        &mut c,
        &s,
        &ConfigChange::SetStack {
            stack: default_stack(),
        },
        "not loosened",
    );
    for (change, setting) in [
        (with(&|s| s.max_force = 150.0), "settings.max_force"),
        (with(&|s| s.max_kp = 1e4), "settings.max_kp"),
        (with(&|s| s.max_com_step = 0.2), "settings.max_com_step"),
        (with(&|s| s.max_torque = None), "settings.max_torque"),
        (
            with(&|s| {
                let mut v = vec![80.0; 23];
                v[7] = 81.0;
                s.max_torque = Some(TorqueLimit::PerJoint(v));
            }),
            "joint 7",
        ),
        (
            with(&|s| s.clip_to_effort_limits = false),
            "settings.clip_to_effort_limits",
        ),
        (with(&|s| s.com_bounds = None), "settings.com_bounds"),
        (
            with(&|s| s.com_bounds.as_mut().unwrap().max[2] = 0.9),
            "settings.com_bounds",
        ),
    ] {
        refused(&mut c, &s, &change, setting);
    }
    // Tighter is fine, and back up to the starting limits too.
    c.apply(
        &with(&|s| {
            s.max_force = 50.0;
            s.max_torque = Some(TorqueLimit::PerJoint(vec![60.0; 23]));
        }),
        0.001,
    )
    .unwrap();
    assert_eq!(c.settings().max_force, 50.0);
    refused(&mut c, &s, &set_force(60.0), "settings.max_force");
    c.apply(&with(&|_| {}), 0.001).unwrap();
    c.apply(&set_force(60.0), 0.001).unwrap();
}

/// The node's core on coman23 with `stack`, at `now`.
fn core_with(stack: StackConfig, settings: CoreSettings, now: Instant) -> Core {
    Core::new(
        pfc_dynamics::models::coman23(),
        "coman23".into(),
        "pfc/coman23".into(),
        stack,
        settings,
        now,
    )
}

/// `core`'s reply to a request of client "c" with one change (JSON).
fn configure(core: &mut Core, id: u64, change: &str, now: Instant) -> ConfigReply {
    core.on_config(fixtures::request("c", id, change).as_bytes(), now)
}

#[test]
fn the_reply_names_the_bound() {
    let model = pfc_dynamics::models::coman23();
    let mut stack = default_stack();
    stack.settings.max_force = 150.0;
    let now = Instant::now();
    let mut core = core_with(stack, CoreSettings::default(), now);
    let (q, v, w) = fixtures::standing(&model);
    let answer = core.on_state(&encode(&fixtures::state(1, &q, &v, &w)), now);
    assert!(matches!(
        answer,
        pfc_service::node::StateOutcome::Answer { .. }
    ));
    let before = core.status(now).config;
    let reply = configure(
        &mut core,
        1,
        r#"{"op":"set_force","contact":"r_foot","row":2,"target":151,"duration":1}"#,
        now,
    );
    assert!(!reply.accepted);
    assert_eq!(reply.kind, Some(RejectKind::Refused));
    let error = reply.error.unwrap();
    assert!(
        error.contains("beyond the limit 150 (settings.max_force)")
            && error.contains("the previous configuration is kept"),
        "{error}"
    );
    assert_eq!(core.status(now).config, before);
    // Loosening through set_stack: refused, naming the setting.
    let reply = configure(
        &mut core,
        2,
        r#"{"op":"set_stack","stack":{"contacts":[{"name":"l_foot","frame":"l_sole","kind":"surface"},{"name":"r_foot","frame":"r_sole","kind":"surface"}],"tasks":[]}}"#,
        now,
    );
    assert!(!reply.accepted);
    let error = reply.error.unwrap();
    assert!(error.contains("settings.max_force"), "{error}");
    assert_eq!(core.status(now).config, before);
}

/// Through the node: a force row with feedback whose contact's wrench is missing from a state
/// is answered with a finite torque, and the diagnostics (decoded from their JSON) count it in
/// `feedback_missing` and carry the row's `correction`.
#[test]
fn the_diagnostics_report_a_missing_force_measurement() {
    let model = pfc_dynamics::models::coman23();
    let mut stack = default_stack();
    stack.settings.force_ki = 100.0;
    let now = Instant::now();
    let settings = CoreSettings {
        diagnostics_every: 1,
        ..CoreSettings::default()
    };
    let mut core = core_with(stack, settings, now);
    let (q, v, w) = fixtures::standing(&model);
    let diagnostics = |core: &mut Core, k: u64, w: &[pfc_proto::ContactWrench]| match core
        .on_state(&encode(&fixtures::state(k, &q, &v, w)), now)
    {
        pfc_service::node::StateOutcome::Answer {
            torque,
            diagnostics,
        } => {
            assert_eq!(torque.status, TorqueStatus::Ok, "{:?}", torque.reason);
            assert!(torque.tau.iter().all(|x| x.is_finite()));
            let d = diagnostics.expect("diagnostics at every step");
            decode::<Diagnostics>(&encode(&*d)).unwrap()
        }
        other => panic!("state {k} not answered: {other:?}"),
    };
    diagnostics(&mut core, 1, &w);
    let reply = configure(
        &mut core,
        1,
        r#"{"op":"set_force","contact":"r_foot","row":2,"target":160,"duration":0}"#,
        now,
    );
    assert!(reply.accepted, "{:?}", reply.error);
    let row = |d: &Diagnostics| {
        d.rows
            .iter()
            .find(|r| r.contact == "r_foot" && r.row == 2)
            .unwrap()
            .clone()
    };
    let d = diagnostics(&mut core, 2, &w);
    assert_eq!(d.feedback_missing, 0);
    let measured = row(&d).measured.unwrap();
    assert!(
        (row(&d).correction.unwrap() - 100.0 * (160.0 - measured) * 1e-3).abs() < 1e-9,
        "{:?}",
        row(&d)
    );
    let without: Vec<_> = w.iter().filter(|x| x.name != "r_foot").cloned().collect();
    let d = diagnostics(&mut core, 3, &without);
    assert_eq!(d.feedback_missing, 1);
    assert_eq!(row(&d).measured, None);
}
