//! A state payload in, a torque out: decode, the node's own checks (seq, time, sizes), the
//! controller's step (which checks the rest), and a hold with the reason when anything fails.

use std::time::Instant;

use pfc_proto::messages::versions;
use pfc_proto::messages::*;

use pfc_net::wall_clock_us;

use super::{Core, StateOutcome, REFUSAL_EVERY};
use crate::controller::validate::check_sizes;
use crate::{ControlError, Controller};

impl Core {
    /// Handles one state payload: decodes and checks it, runs the control step, and returns
    /// the torque to publish (τ*, or a hold when the state is invalid or the step failed).
    pub fn on_state(&mut self, payload: &[u8], now: Instant) -> StateOutcome {
        self.counters.states += 1;
        self.received_us = wall_clock_us();
        let state = match self.admit_state(payload, now) {
            Ok(state) => state,
            Err(outcome) => return outcome,
        };
        if let Err(e) = self.check_own(&state) {
            self.rejected.state_invalid += 1;
            return self.hold(&state, e.to_string());
        }
        let last_t = self.last_t;
        self.last_t = state.t;
        self.q.copy_from_slice(&state.q);
        self.v.copy_from_slice(&state.v);

        let fresh = self.controller.is_none();
        if fresh {
            match Controller::new(
                self.model.clone(),
                &self.initial_stack,
                &self.q,
                &self.v,
                state.t,
            ) {
                Ok(c) => self.controller = Some(c),
                Err(e) => return self.refused_state(&state, e, last_t, fresh),
            }
        }
        let controller = self.controller.as_mut().expect("created above");
        let start = Instant::now();
        let result = controller.step(state.t, &self.q, &self.v, &state.wrenches);
        let us = start.elapsed().as_secs_f64() * 1e6;
        if let Err(e) = result {
            return self.refused_state(&state, e, last_t, fresh);
        }
        self.answer_step(&state, us)
    }

    /// Decodes a state and checks that it is the run's and newer than the last one; else
    /// what to answer (a refusal with the reason, or nothing).
    // The refusal is answered at once, as on_state's own outcome: not boxed.
    #[allow(clippy::result_large_err)]
    fn admit_state(&mut self, payload: &[u8], now: Instant) -> Result<State, StateOutcome> {
        let state = match decode::<State>(payload) {
            Ok(s) => s,
            Err(e @ DecodeError::Version { got, .. }) => {
                self.rejected.state_version += 1;
                let seq = versions::header(payload).and_then(|h| h.seq).unwrap_or(0);
                let reason = format!("state not stepped: {e}; {}", versions::what_to_change(got));
                self.last_error = Some(format!("state seq {seq}: {reason}"));
                return Err(self.refusal(seq, f64::NAN, None, PROTOCOL_VERSION, reason, now));
            }
            Err(e) => {
                self.rejected.state_malformed += 1;
                self.last_error = Some(format!("state ignored: {e}"));
                return Err(StateOutcome::Ignored);
            }
        };
        if let Some(token) = self.run_token {
            if state.token == Some(token) {
                self.run_token_seen = true;
            } else if !self.takes_without_token(&state) {
                self.rejected.state_foreign += 1;
                let reason = "state not stepped: it does not carry the current run's token, so it comes from another session than the run's sim; to control with this service, send a run request on <prefix>/run and put its reply's token into each state".to_string();
                self.last_error = Some(format!("state seq {}: {reason}", state.seq));
                return Err(self.refusal(
                    state.seq,
                    state.t,
                    state.token,
                    state.version,
                    reason,
                    now,
                ));
            }
        } else {
            self.run_version = state.version;
        }
        if let Some(last) = self.last_seq {
            if state.seq <= last {
                self.rejected.state_stale_seq += 1;
                self.last_error = Some(format!(
                    "state ignored: seq {} is not above the last accepted seq {last} (stale or repeated)",
                    state.seq
                ));
                return Err(StateOutcome::Ignored);
            }
        }
        self.last_seq = Some(state.seq);
        self.last_state_at = Some(now);
        Ok(state)
    }

    /// The torque of a successful step of `state` (that took `us` µs), with the diagnostics
    /// when they are due.
    fn answer_step(&mut self, state: &State, us: f64) -> StateOutcome {
        let out = self.controller.as_ref().expect("stepped").output();
        self.timing.push(us);
        self.last_tau.clear();
        self.last_tau.extend(out.tau.iter());
        let clipped = out.clipped as u32;
        self.holding = false;
        self.counters.torques += 1;
        self.steps_ok += 1;
        let every = self.diagnostics_every;
        let c = self.controller.as_ref().expect("stepped above");
        let certificate = Some(crate::certificate::view(
            &c.output().certificate,
            c.contacts(),
        ));
        let diagnostics = (every > 0 && (self.steps_ok - 1).is_multiple_of(every))
            .then(|| Box::new(self.diagnostics(state, us, certificate.clone())));
        let mut torque = Torque {
            version: PROTOCOL_VERSION,
            seq: state.seq,
            t: state.t,
            tau: self.last_tau.clone(),
            status: TorqueStatus::Ok,
            reason: None,
            clipped,
            received_us: Some(self.received_us),
            stamp_us: Some(wall_clock_us()),
            certificate,
            token: state.token,
        };
        torque.set_version(state.version);
        StateOutcome::Answer {
            torque,
            diagnostics,
        }
    }

    /// Whether a state without the run's token is still the run's: in a run started by a
    /// version 1 request, a version 1 state without a token, as long as the run's sim has
    /// never sent the token (a sim written before the token existed).
    fn takes_without_token(&self, s: &State) -> bool {
        s.token.is_none() && s.version == 1 && self.run_version == 1 && !self.run_token_seen
    }

    /// The answer to a state that is not stepped because of its version or its session: a
    /// hold with zero torques and the reason (what the peer must change), written in
    /// `version`, naming the state's `token`, at most once every [`REFUSAL_EVERY`] (else
    /// nothing). It leaves the node's health and torque books alone: the run goes on.
    fn refusal(
        &mut self,
        seq: u64,
        t: f64,
        token: Option<u64>,
        version: u32,
        reason: String,
        now: Instant,
    ) -> StateOutcome {
        if self
            .last_refusal
            .is_some_and(|at| now.saturating_duration_since(at) < REFUSAL_EVERY)
        {
            return StateOutcome::Ignored;
        }
        self.last_refusal = Some(now);
        let t = if t.is_finite() { t } else { 0.0 };
        let tau = vec![0.0; self.last_tau.len()];
        self.hold_answer(seq, t, tau, reason, token, version)
    }

    /// What the node checks itself: the time (finite, not before the last state's once a
    /// controller runs) and the sizes of its buffers. The rest of the state is the
    /// controller's to check.
    fn check_own(&self, s: &State) -> Result<(), ControlError> {
        if !s.t.is_finite() {
            return Err(ControlError::InvalidState("t is not finite".into()));
        }
        check_sizes(&self.model, s.q.len(), s.v.len())?;
        if s.t < self.last_t && self.controller.is_some() {
            return Err(ControlError::InvalidState(format!(
                "t = {} is before the last state's t = {}",
                s.t, self.last_t
            )));
        }
        Ok(())
    }

    /// The hold answering a state the controller refused (`ControlError::InvalidState`: the
    /// state is invalid, and is forgotten) or failed to step. `fresh`: the controller was
    /// built from this state, and goes with it when the state is invalid.
    fn refused_state(
        &mut self,
        state: &State,
        e: ControlError,
        last_t: f64,
        fresh: bool,
    ) -> StateOutcome {
        let reason = match (&e, fresh) {
            (ControlError::InvalidState(_), _) => {
                self.rejected.state_invalid += 1;
                self.last_t = last_t;
                if fresh {
                    self.controller = None;
                }
                return self.hold(state, e.to_string());
            }
            (_, true) if self.controller.is_none() => {
                format!("the initial stack was refused at this state: {e}")
            }
            _ => format!("control step failed: {e}"),
        };
        self.rejected.step_failed += 1;
        self.hold(state, reason)
    }

    /// A hold answering `state`: the last good torque (zeros before the first), flagged.
    fn hold(&mut self, state: &State, reason: String) -> StateOutcome {
        self.counters.holds += 1;
        self.holding = true;
        self.last_error = Some(format!("state seq {}: {reason}", state.seq));
        let t = if state.t.is_finite() {
            state.t
        } else {
            self.last_t
        };
        let tau = self.last_tau.clone();
        self.hold_answer(state.seq, t, tau, reason, state.token, state.version)
    }

    /// A hold torque answering `seq` at `t` with `tau` and the reason, naming `token`, written
    /// in `version`.
    fn hold_answer(
        &self,
        seq: u64,
        t: f64,
        tau: Vec<f64>,
        reason: String,
        token: Option<u64>,
        version: u32,
    ) -> StateOutcome {
        let mut torque = Torque {
            version: PROTOCOL_VERSION,
            seq,
            t,
            tau,
            status: TorqueStatus::Hold,
            reason: Some(reason),
            clipped: 0,
            received_us: Some(self.received_us),
            stamp_us: Some(wall_clock_us()),
            certificate: None,
            token,
        };
        torque.set_version(version);
        StateOutcome::Answer {
            torque,
            diagnostics: None,
        }
    }

    fn diagnostics(
        &self,
        state: &State,
        us: f64,
        certificate: Option<pfc_proto::messages::Certificate>,
    ) -> Diagnostics {
        let c = self.controller.as_ref().expect("a step ran");
        let out = c.output();
        let rows = out
            .rows
            .iter()
            .map(|r| RowDiagnostics {
                contact: c.contacts()[r.contact].name.clone(),
                row: r.row,
                supporting: r.supporting,
                direction: r.direction,
                target: (!r.supporting).then_some(r.force),
                correction: (r.correction != 0.0).then_some(r.correction),
                predicted: r.supporting.then_some(r.force),
                measured: r.measured,
                held: r.held,
            })
            .collect();
        let com = c.data().com;
        let com_target = c.com_reference(state.t);
        let tasks = c
            .tasks()
            .iter()
            .zip(out.task_errors.iter().zip(&out.task_ranks))
            .map(|(t, (e, r))| TaskDiagnostics {
                name: t.name.clone(),
                error: *e,
                rank: *r,
            })
            .collect();
        Diagnostics {
            // Diagnostics have the same fields in both versions: written in the run's.
            version: self.run_version,
            seq: state.seq,
            t: state.t,
            q: state.q.clone(),
            tau: self.last_tau.clone(),
            rows,
            com: [com.x, com.y, com.z],
            com_target,
            tasks,
            compute_us: us,
            clipped: out.clipped as u32,
            clipped_joints: out.clipped_joints.iter().map(|&k| k as u32).collect(),
            feedback_missing: out.feedback_missing as u32,
            certificate,
        }
    }
}
