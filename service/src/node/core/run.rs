//! A sim's run request: a new controller from the request's stack, the books reset.

use nalgebra::DVector;
use pfc_proto::messages::*;

use super::{check_stack, Core, MAX_CONFIG_BYTES};
use crate::controller::validate::check_sizes;
use crate::{ControlError, Controller};

impl Core {
    /// Handles a [`RunRequest`] payload: on success the controller is dropped and rebuilt
    /// from the request's stack, at the request's initial state if it has one, else at the
    /// next state (whatever its `seq`). `subscribed(every_step)` tells whether the torque
    /// publisher (and the diagnostics one, when `every_step`) sees a subscriber.
    pub fn on_run(&mut self, payload: &[u8], subscribed: impl Fn(bool) -> bool) -> RunReply {
        let mut reply = RunReply {
            version: PROTOCOL_VERSION,
            accepted: false,
            error: None,
            run: self.counters.runs,
            subscribed: false,
            token: None,
        };
        let refuse = |this: &mut Self, mut reply: RunReply, why: String| {
            this.rejected.run_refused += 1;
            this.last_error = Some(format!("run refused: {why}"));
            reply.error = Some(format!("{why}; the current run goes on"));
            reply
        };
        if payload.len() > MAX_CONFIG_BYTES {
            let why = format!("request of {} bytes is over the limit", payload.len());
            return refuse(self, reply, why);
        }
        let req = match decode::<RunRequest>(payload) {
            Ok(r) => r,
            Err(e) => return refuse(self, reply, e.to_string()),
        };
        // Answered in the version the sim wrote (RunReply has the same fields in both).
        reply.version = req.version;
        let controller = match self.check_run(&req) {
            Ok(c) => c,
            Err(why) => return refuse(self, reply, why),
        };
        self.begin_run(req, controller);
        reply.token = self.run_token;
        reply.accepted = true;
        reply.run = self.counters.runs;
        reply.subscribed = subscribed(self.diagnostics_every == 1);
        reply
    }

    /// Checks a run request against this service (the robot, the stack, the initial state);
    /// returns the controller at the initial state when the request gives one.
    fn check_run(&self, req: &RunRequest) -> Result<Option<Controller>, String> {
        let m = &self.model;
        if req.robot != self.robot || req.nq != m.nq || req.nv != m.nv {
            let why = format!(
                "robot '{}' (nq {}, nv {}) is not this service's '{}' (nq {}, nv {})",
                req.robot, req.nq, req.nv, self.robot, m.nq, m.nv
            );
            return Err(why);
        }
        if req.sim.is_empty() || req.sim.len() > 128 {
            return Err("'sim' must be 1 to 128 characters".into());
        }
        let stack = req.stack.as_ref().unwrap_or(&self.initial_stack);
        if let Err(e) = check_stack(&self.model, stack) {
            return Err(format!("the stack is refused: {e}"));
        }
        let joints = self.model.nv.saturating_sub(6);
        if let Err(e) =
            crate::controller::check_limits_within(&stack.settings, &self.ceiling, joints)
        {
            return Err(format!("the stack is refused: {e}"));
        }
        let t0 = req.t.unwrap_or(0.0);
        let controller = match (&req.q, &req.v) {
            (Some(q), Some(v)) => {
                if !t0.is_finite() {
                    return Err("initial state: t is not finite".into());
                }
                if let Err(e) = check_sizes(&self.model, q.len(), v.len()) {
                    return Err(initial_state(e));
                }
                let (q, v) = (DVector::from_column_slice(q), DVector::from_column_slice(v));
                match Controller::new(self.model.clone(), stack, &q, &v, t0) {
                    Ok(c) => Some(c),
                    Err(e @ ControlError::InvalidState(_)) => {
                        return Err(initial_state(e));
                    }
                    Err(e) => {
                        let why = format!("the stack is refused at the initial state: {e}");
                        return Err(why);
                    }
                }
            }
            (None, None) => None,
            _ => return Err("give both 'q' and 'v', or neither".into()),
        };
        Ok(controller)
    }

    /// Starts the run of `req` with `controller` (None: built at the next state): the books
    /// reset, a new token.
    fn begin_run(&mut self, req: RunRequest, controller: Option<Controller>) {
        let t0 = req.t.unwrap_or(0.0);
        if let Some(stack) = req.stack {
            self.initial_stack = stack;
        }
        self.diagnostics_every = req
            .diagnostics_every
            .unwrap_or(self.settings.diagnostics_every);
        self.controller = controller;
        self.last_seq = None;
        self.last_t = t0;
        self.last_tau.iter_mut().for_each(|x| *x = 0.0);
        self.holding = false;
        self.steps_ok = 0;
        self.generation += 1;
        self.counters.runs += 1;
        self.run_token = Some(new_token(self.counters.runs));
        self.run_version = req.version;
        self.run_token_seen = false;
        self.run_last_id = None;
        self.limits.new_run(std::time::Instant::now());
    }
}

/// A run token: a random number (std's randomly keyed hasher over the run count and the
/// clock), new at each run. It tells the run's sim from other sessions; it is no secret
/// against a session that can read the state key (the router's access control is).
fn new_token(run: u64) -> u64 {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u64(run);
    h.write_u64(pfc_net::wall_clock_us());
    h.finish()
}

/// Why a run's initial state is refused, in the controller's words.
fn initial_state(e: ControlError) -> String {
    match e {
        ControlError::InvalidState(why) => format!("initial state: {why}"),
        e => format!("initial state: {e}"),
    }
}
