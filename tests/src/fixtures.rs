//! Fixtures on the wire types: messages and configurations the tests of several files build
//! the same way. [`standing`] (feature `robot`) needs a model.

use pfc_proto::config::{
    Axes, ContactConfig, ContactKind, ControllerSettings, ForceRow, FrameRef, StackConfig,
    TaskConfig, TaskKind,
};
use pfc_proto::messages::*;
use pfc_proto::ContactWrench;

/// The `k`-th state of a robot standing still at 1 kHz (`t = k` ms).
pub fn state(k: u64, q: &[f64], v: &[f64], w: &[ContactWrench]) -> State {
    State {
        version: PROTOCOL_VERSION,
        seq: k,
        t: k as f64 * 1e-3,
        q: q.to_vec(),
        v: v.to_vec(),
        wrenches: w.to_vec(),
        stamp_us: None,
        token: None,
    }
}

/// A configuration request of one change, as JSON.
pub fn request(client: &str, id: u64, change_json: &str) -> String {
    format!(r#"{{"version":1,"client":"{client}","id":{id},"changes":[{change_json}]}}"#)
}

/// A surface contact `name` on the frame `frame`, all rows supporting.
pub fn surface(name: &str, frame: &str) -> ContactConfig {
    ContactConfig {
        name: name.into(),
        frame: FrameRef::Named(frame.into()),
        kind: ContactKind::Surface,
        directions: None,
        normal: None,
        force_control: vec![],
        force_gains: None,
        limits: Default::default(),
    }
}

/// The right hand on the wall (a point contact on `r_hand`, normal +y), with `(row, target)`
/// force-controlled rows and the others supporting.
pub fn wall_hand(force_rows: &[(usize, f64)]) -> ContactConfig {
    ContactConfig {
        name: "r_hand".into(),
        frame: FrameRef::Named("r_hand".into()),
        kind: ContactKind::Point,
        directions: None,
        normal: Some([0.0, 1.0, 0.0]),
        force_control: force_rows
            .iter()
            .map(|&(row, target)| ForceRow { row, target })
            .collect(),
        force_gains: None,
        limits: Default::default(),
    }
}

/// A COM task `com` on x and y (kp 100, target `com_target` or the COM where it starts) above
/// a posture task `posture` (kp 10): the stack's tasks of the controller tests.
pub fn com_and_posture(com_target: Option<[f64; 3]>) -> Vec<TaskConfig> {
    vec![
        TaskConfig {
            name: "com".into(),
            kind: TaskKind::Com {
                axes: Axes::XY,
                target: com_target,
            },
            kp: 100.0,
            kd: None,
        },
        TaskConfig {
            name: "posture".into(),
            kind: TaskKind::Posture {
                joints_only: false,
                target: None,
            },
            kp: 10.0,
            kd: None,
        },
    ]
}

/// Both soles of `coman23` as supporting surfaces under [`com_and_posture`]`(None)`, with the
/// default settings: the stack of the controller tests that start standing.
pub fn two_feet_stack() -> StackConfig {
    StackConfig {
        contacts: vec![surface("l_foot", "l_sole"), surface("r_foot", "r_sole")],
        tasks: com_and_posture(None),
        settings: ControllerSettings::default(),
    }
}

/// A status reply with every part filled: a healthy service, a left foot with a supporting
/// and a force-controlled row, a pending hand, a COM task, counters, one rejection, timing.
pub fn status_reply() -> StatusReply {
    StatusReply {
        version: PROTOCOL_VERSION,
        robot: "coman23".into(),
        prefix: "pfc/coman23".into(),
        health: Health::Ok,
        stale: false,
        stale_after_ms: 100,
        last_state: Some(LastState {
            seq: 1000,
            t: 1.0,
            age_ms: 0.4,
        }),
        config: Some(ConfigView {
            contacts: vec![ContactView {
                name: "l_foot".into(),
                frame: "l_sole".into(),
                kind: ContactKind::Surface,
                phase: PhaseView::Active,
                rows: vec![
                    RowView {
                        row: 0,
                        mode: RowModeView::Supporting,
                        target: None,
                        goal: None,
                    },
                    RowView {
                        row: 2,
                        mode: RowModeView::Force,
                        target: Some(50.0),
                        goal: Some(100.0),
                    },
                ],
            }],
            pending_contacts: vec!["r_hand".into()],
            tasks: vec![TaskView {
                name: "com".into(),
                kind: "com".into(),
                kp: 100.0,
                kd: 20.0,
                target: Some([0.0, 0.0, 0.52]),
            }],
            settings: ControllerSettings::default(),
        }),
        generation: 2,
        counters: Counters {
            states: 1000,
            torques: 999,
            holds: 1,
            ..Counters::default()
        },
        rejected: Rejections {
            state_invalid: 1,
            ..Rejections::default()
        },
        timing: Timing {
            samples: 1000,
            p50_us: 21.5,
            p99_us: 30.25,
            max_us: 61.0,
        },
        last_error: Some("state seq 5: invalid state: q: expected 30 values, got 29".into()),
        uptime_s: 12.5,
        protocol: Some(ProtocolVersions::THIS),
    }
}

#[cfg(feature = "robot")]
pub use robot::standing;

#[cfg(feature = "robot")]
mod robot {
    use nalgebra::DVector;
    use pfc_dynamics::{kinematics_for_control, update_frame_placement, Data, Model};
    use pfc_proto::ContactWrench;

    /// `model` (`coman23`) standing still: neutral joints, the base at the height that puts
    /// the soles at z = 0, and each sole measuring half the weight; `(q, v, wrenches)`.
    pub fn standing(model: &Model) -> (Vec<f64>, Vec<f64>, Vec<ContactWrench>) {
        let mut q = model.neutral();
        let v = DVector::zeros(model.nv);
        let mut data = Data::new(model);
        kinematics_for_control(model, &mut data, &q, &v);
        let sole = model.frame_id("l_sole").expect("coman23 has l_sole");
        let z = update_frame_placement(model, &mut data, sole).translation.z;
        q[2] = -z;
        let half = model.total_mass() * 9.81 / 2.0;
        let w = |name: &str| ContactWrench {
            name: name.into(),
            force: [0.0, 0.0, half],
            moment: [0.0; 3],
        };
        (
            q.iter().copied().collect(),
            v.iter().copied().collect(),
            vec![w("l_foot"), w("r_foot")],
        )
    }
}
