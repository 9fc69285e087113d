//! `pfc control`: the partial force controller offline, on a batch of states, as JSON, with the
//! layout of `J_c` row by row, so that anyone can rebuild the rigid-contact dynamics from the
//! model and check the torques (Pinocchio: `scripts/check_pfc_control.py`).
//!
//! ```text
//! pfc control --robot <coman23|PATH.urdf> --config STACK.json --input STATES.json
//! ```
//!
//! `STACK.json` is a [`StackConfig`]. `STATES.json`:
//!
//! ```json
//! {"states": [{"t": 0.0, "q": [...], "v": [...],
//!              "wrenches": [{"name": "l_foot", "force": [0, 0, 150], "moment": [0, 0, 0]}]}],
//!  "changes": [{"t": 0.002, "change": {"op": "set_force", "contact": "r_hand", "row": 0,
//!                                      "target": 25, "duration": 0.01}}]}
//! ```
//!
//! `t` defaults to `index · 0.001` s and must not decrease; `wrenches` (measured contact
//! wrenches, by contact name) are optional; each change is applied (at its own time) before the
//! first step at or after its time. The controller is built from the stack at the first state.
//!
//! Each result holds `τ` (n), `q̈₁` (nv), `f_f*`, the predicted `f_s`, and one entry per row of
//! `J_c` in order (contact, model frame, offset of the contact point in that frame, row within
//! the contact, force or moment row, direction in world axes, mode, force). With `K_d` (also
//! reported) the rigid-contact dynamics
//! `[M −J_cᵀ; J_c 0][q̈; f] = [Sᵀτ − h; −J̇_c q̇ − K_d J_c q̇]` must give back `f_f = f_f*` and
//! `q̈ = q̈₁` (unless torques were clipped: see `clipped`).

use std::path::PathBuf;

use anyhow::Context;
use pfc_dynamics::Model;
use pfc_proto::config::StackConfig;
use pfc_proto::ContactWrench;
use pfc_service::node::core::op_name;
use pfc_service::{ControlError, Controller};
pub use pfc_sim::scenario::TimedChange;
use serde::{Deserialize, Serialize};

use crate::input::{check_state_vector, parse_json, InputError};

/// Arguments of `pfc control`.
#[derive(clap::Args, Debug)]
pub struct ControlArgs {
    /// `coman23` (built in) or a URDF file (a free-flyer is added at its root).
    #[arg(long, default_value = "coman23")]
    pub robot: String,
    /// The stack (contacts, tasks, settings) as a JSON `StackConfig`.
    #[arg(long)]
    pub config: PathBuf,
    /// `{"states": [{"t"?, "q", "v", "wrenches"?}], "changes"?: [{"t", "change"}]}`.
    #[arg(long)]
    pub input: PathBuf,
}

/// The input document.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlInput {
    /// The states, in time order.
    pub states: Vec<ControlState>,
    /// Run-time changes of the stack, each applied before the first step at or after its time.
    #[serde(default)]
    pub changes: Vec<TimedChange>,
}

/// One state of the robot and its measured contact wrenches.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlState {
    /// Time, s (default: index · 0.001).
    #[serde(default)]
    pub t: Option<f64>,
    /// Configuration (nq).
    pub q: Vec<f64>,
    /// Velocity (nv).
    pub v: Vec<f64>,
    /// Measured wrenches by contact name (world axes, moment about the contact point).
    #[serde(default)]
    pub wrenches: Vec<ContactWrench>,
}

/// The output document.
#[derive(Debug, Serialize)]
pub struct ControlReport {
    /// Configuration size.
    pub nq: usize,
    /// Velocity size.
    pub nv: usize,
    /// The movable joints in `q`/`v` (and τ) order, after the free-flyer.
    pub joint_names: Vec<String>,
    /// One result per input state.
    pub results: Vec<StepResult>,
}

/// One control step.
#[derive(Debug, Serialize)]
pub struct StepResult {
    /// Time of the step, s.
    pub t: f64,
    /// Joint torques τ* (n), N·m.
    pub tau: Vec<f64>,
    /// `q̈₁`, the acceleration the hierarchy asks (nv).
    pub qdd: Vec<f64>,
    /// Targets of the force-controlled rows, in row order.
    pub f_f_star: Vec<f64>,
    /// Supporting forces predicted by the rigid-contact model, in row order.
    pub f_s: Vec<f64>,
    /// Every row of `J_c`, in order.
    pub rows: Vec<RowLayout>,
    /// `K_d` (1/s) of the constraint level `J_c q̈ = −J̇_c q̇ − K_d J_c q̇`.
    pub constraint_damping: f64,
    /// `partial_force` or `righetti` (every row supporting).
    pub mode: String,
    /// The tasks in priority order, highest first.
    pub tasks: Vec<String>,
    /// Per task: the norm of its position error.
    pub task_errors: Vec<f64>,
    /// Per task: DoFs it could use (rank of `J_i N_p(i)`).
    pub task_ranks: Vec<usize>,
    /// Contacts waiting to touch.
    pub pending: Vec<String>,
    /// Joints whose torque was clipped to its limit (then τ is not the law's).
    pub clipped: usize,
}

/// One row of `J_c`.
#[derive(Debug, Serialize)]
pub struct RowLayout {
    /// The contact's name.
    pub contact: String,
    /// The model frame of the contact (a URDF link or joint).
    pub frame: String,
    /// The contact point in that frame, m.
    pub offset: [f64; 3],
    /// Row within the contact (0..3 force, 3..6 moment).
    pub row: usize,
    /// `force` (the point's linear velocity) or `moment` (the frame's angular velocity).
    pub kind: &'static str,
    /// Row direction, world axes.
    pub direction: [f64; 3],
    /// `supporting` (in `J_s`) or `force_controlled` (in `J_f`).
    pub mode: &'static str,
    /// `f_f*` of a force-controlled row, the predicted `f_s` of a supporting one.
    pub force: f64,
    /// The measured force along the row, when the state gave the contact's wrench.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub measured: Option<f64>,
}

/// Why `pfc control` stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ControlRunError {
    /// A malformed state.
    #[error(transparent)]
    Input(#[from] InputError),
    /// No states to run.
    #[error("the input has no states")]
    NoStates,
    /// A time that is not a finite number.
    #[error("{what}: the time is not a finite number")]
    NonFiniteTime {
        /// Which state or change.
        what: String,
    },
    /// A state earlier than the one before it.
    #[error("state {state}: t = {t} s is before the previous state's t = {previous} s")]
    TimeGoesBack {
        /// Index of the state.
        state: usize,
        /// Its time.
        t: f64,
        /// The previous state's time.
        previous: f64,
    },
    /// A change after the last state: it would never be applied.
    #[error("change {index} at t = {t} s is after the last state (t = {last} s)")]
    ChangeAfterLastState {
        /// Index of the change.
        index: usize,
        /// Its time.
        t: f64,
        /// The last state's time.
        last: f64,
    },
    /// A measured wrench for no contact of the stack.
    #[error("state {state}: wrench '{name}' names no contact of the stack (contacts: {known})")]
    UnknownWrench {
        /// Index of the state.
        state: usize,
        /// The wrench's name.
        name: String,
        /// The contacts (and pending contacts) at that step.
        known: String,
    },
    /// Two wrenches for one contact.
    #[error("state {state}: two wrenches for contact '{name}'")]
    DuplicateWrench {
        /// Index of the state.
        state: usize,
        /// The contact.
        name: String,
    },
    /// The controller refused the stack at the first state.
    #[error("the stack was refused at the first state: {0}")]
    Stack(#[source] ControlError),
    /// The controller refused a change.
    #[error("change {index} ('{op}' at t = {t} s) was refused: {source}")]
    Change {
        /// Index of the change in the input.
        index: usize,
        /// Its operation (the `op` of its JSON).
        op: &'static str,
        /// Its time.
        t: f64,
        /// Why.
        #[source]
        source: ControlError,
    },
    /// A control step failed.
    #[error("state {state} (t = {t} s): the control step failed: {source}")]
    Step {
        /// Index of the state.
        state: usize,
        /// Its time.
        t: f64,
        /// Why.
        #[source]
        source: ControlError,
    },
}

/// Runs `pfc control`: reads the robot, the stack and the states, prints the report.
pub fn run(args: ControlArgs) -> anyhow::Result<()> {
    let model = pfc_dynamics::models::load(&args.robot)
        .with_context(|| format!("loading robot '{}'", args.robot))?;
    let read = |path: &PathBuf| {
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))
    };
    let stack: StackConfig = parse_json(&read(&args.config)?)
        .with_context(|| format!("parsing the stack {}", args.config.display()))?;
    let input: ControlInput = parse_json(&read(&args.input)?)
        .with_context(|| format!("parsing the states {}", args.input.display()))?;
    let report = evaluate(model, &stack, &input)?;
    println!("{}", serde_json::to_string(&report)?);
    Ok(())
}

/// Builds the controller for `stack` at the first state and runs one step per state.
pub fn evaluate(
    model: Model,
    stack: &StackConfig,
    input: &ControlInput,
) -> Result<ControlReport, ControlRunError> {
    let (nq, nv) = (model.nq, model.nv);
    let joint_names = model
        .actuated_joint_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    // Validate every state (and its time) before anything runs.
    let mut states = Vec::with_capacity(input.states.len());
    let mut previous = f64::NEG_INFINITY;
    for (k, st) in input.states.iter().enumerate() {
        let q = check_state_vector(&model, k, "q", &st.q, nq)?;
        let v = check_state_vector(&model, k, "v", &st.v, nv)?;
        let t = st.t.unwrap_or(k as f64 * 0.001);
        if !t.is_finite() {
            return Err(ControlRunError::NonFiniteTime {
                what: format!("state {k}"),
            });
        }
        if t < previous {
            return Err(ControlRunError::TimeGoesBack {
                state: k,
                t,
                previous,
            });
        }
        previous = t;
        for (i, w) in st.wrenches.iter().enumerate() {
            let values = w.force.iter().chain(w.moment.iter());
            if let Some(index) = values.clone().position(|x| !x.is_finite()) {
                return Err(InputError::NonFinite {
                    state: k,
                    field: format!("wrenches[{i}] ('{}')", w.name),
                    index,
                }
                .into());
            }
            if st.wrenches[..i].iter().any(|x| x.name == w.name) {
                return Err(ControlRunError::DuplicateWrench {
                    state: k,
                    name: w.name.clone(),
                });
            }
        }
        states.push((t, q, v));
    }
    let Some(&(t_first, _, _)) = states.first() else {
        return Err(ControlRunError::NoStates);
    };
    let t_last = previous;
    let mut order: Vec<usize> = (0..input.changes.len()).collect();
    for &i in &order {
        let t = input.changes[i].t;
        if !t.is_finite() {
            return Err(ControlRunError::NonFiniteTime {
                what: format!("change {i}"),
            });
        }
        if t > t_last {
            return Err(ControlRunError::ChangeAfterLastState {
                index: i,
                t,
                last: t_last,
            });
        }
    }
    order.sort_by(|&a, &b| input.changes[a].t.total_cmp(&input.changes[b].t));

    let (_, q0, v0) = &states[0];
    let mut ctrl =
        Controller::new(model, stack, q0, v0, t_first).map_err(ControlRunError::Stack)?;
    let mut next_change = 0;
    let mut results = Vec::with_capacity(states.len());
    for (k, (t, q, v)) in states.iter().enumerate() {
        while next_change < order.len() && input.changes[order[next_change]].t <= *t {
            let index = order[next_change];
            let change = &input.changes[index];
            ctrl.apply(&change.change, change.t)
                .map_err(|source| ControlRunError::Change {
                    index,
                    op: op_name(&change.change),
                    t: change.t,
                    source,
                })?;
            next_change += 1;
        }
        let wrenches = &input.states[k].wrenches;
        check_wrench_names(&ctrl, k, wrenches)?;
        ctrl.step(*t, q, v, wrenches)
            .map_err(|source| ControlRunError::Step {
                state: k,
                t: *t,
                source,
            })?;
        results.push(step_result(&ctrl, *t));
    }
    Ok(ControlReport {
        nq,
        nv,
        joint_names,
        results,
    })
}

/// Every wrench must name a contact (or a contact waiting to touch) of the stack at this step.
fn check_wrench_names(
    ctrl: &Controller,
    state: usize,
    wrenches: &[ContactWrench],
) -> Result<(), ControlRunError> {
    for w in wrenches {
        let known = ctrl.contacts().iter().any(|c| c.name == w.name)
            || ctrl.pending_contacts().any(|p| p == w.name);
        if !known {
            let names: Vec<&str> = ctrl
                .contacts()
                .iter()
                .map(|c| c.name.as_str())
                .chain(ctrl.pending_contacts())
                .collect();
            return Err(ControlRunError::UnknownWrench {
                state,
                name: w.name.clone(),
                known: if names.is_empty() {
                    "none".into()
                } else {
                    names.join(", ")
                },
            });
        }
    }
    Ok(())
}

fn step_result(ctrl: &Controller, t: f64) -> StepResult {
    let out = ctrl.output();
    let model = ctrl.model();
    let rows = out
        .rows
        .iter()
        .map(|info| {
            let contact = &ctrl.contacts()[info.contact];
            RowLayout {
                contact: contact.name.clone(),
                frame: model.frames[contact.point.frame].name.clone(),
                offset: contact.point.offset.into(),
                row: info.row,
                kind: if info.row < 3 { "force" } else { "moment" },
                direction: info.direction,
                mode: if info.supporting {
                    "supporting"
                } else {
                    "force_controlled"
                },
                force: info.force,
                measured: info.measured,
            }
        })
        .collect();
    let settings = ctrl.settings();
    StepResult {
        t,
        tau: out.tau.as_slice().to_vec(),
        qdd: out.qdd.as_slice().to_vec(),
        f_f_star: out.f_f_star.clone(),
        f_s: out.f_s.clone(),
        rows,
        constraint_damping: settings.constraint_damping,
        mode: match settings.mode {
            pfc_proto::config::ControlMode::PartialForce => "partial_force",
            pfc_proto::config::ControlMode::Righetti => "righetti",
        }
        .into(),
        tasks: ctrl.tasks().iter().map(|x| x.name.clone()).collect(),
        task_errors: out.task_errors.clone(),
        task_ranks: out.task_ranks.clone(),
        pending: ctrl.pending_contacts().map(str::to_string).collect(),
        clipped: out.clipped,
    }
}
