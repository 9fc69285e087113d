//! The control step of eq. (2): transitions, the hierarchy from `J_c` down to the last
//! task, one RNEA call, the handover blend and the safety clip. Each part is handed what it
//! reads (split borrows); the step allocates nothing.

use nalgebra::DVector;
use pfc_dynamics::rnea;
use pfc_proto::ContactWrench;

use super::configuration::Configuration;
use super::{check_state, ControlOutput, Controller};
use crate::error::ControlError;

impl Controller {
    /// One control step at time `t` for the state `(q, v)` with the measured contact wrenches
    /// (by contact name; missing ones are taken as unknown).
    ///
    /// Advances the transitions (contacts made when touching, broken contacts removed once
    /// their force reached zero), updates the force feedback of the force-controlled rows
    /// from the measured wrenches (a wrench that is not finite counts as missing), runs the
    /// hierarchy from `J_c` down to the last task, and computes
    /// `τ* = (N_sᵀSᵀ)⁺ N_sᵀ (RNEA(q, v, q̈₁) − J_fᵀ f_f*)`. Allocates nothing.
    pub fn step(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
    ) -> Result<&ControlOutput, ControlError> {
        check_state(&self.model, t, q.as_slice(), v.as_slice())?;
        self.q.copy_from(q);
        self.v.copy_from(v);
        let dt = t - self.time;
        self.time = t;
        self.update_kinematics();
        let Configuration {
            settings,
            contacts,
            tasks,
        } = &mut self.config;
        let ws = &mut self.ws;
        let (model, q, v) = (&self.model, &self.q, &self.v);
        contacts.read_measurements(wrenches);
        contacts.advance_transitions(t, &settings.current, tasks, model, &self.data);
        ws.out.feedback_missing = contacts.update_feedback(&settings.current, t, dt);

        // The hierarchy: constraints first, then the tasks in priority order.
        let kd = settings.current.constraint_damping;
        let kc = ws.fill_constraints(contacts.as_slice(), model, &self.data, v, kd);
        ws.solve_hierarchy(kc, tasks.as_slice(), t, model, &self.data, q, v)?;

        // b = M q̈₁ + h − J_fᵀ f_f* by one RNEA call.
        let tau_full = rnea(model, &mut self.data, q, v, &ws.out.qdd);
        ws.b_rnea.copy_from(tau_full);
        let data = &self.data;
        let blend = contacts.advance_handovers(t);
        let ks = ws.solve_layout(t, false, contacts, settings, model, data)?;
        ws.out.certificate.base_rank = ws.torque.last_base_rank();
        ws.out.certificate.qp = ws.torque.qp_info();
        if blend < 1.0 {
            let ks_old = ws.solve_layout(t, true, contacts, settings, model, data)?;
            ws.blend_layouts(blend, contacts, ks, ks_old);
        }
        // Safety: clip to the limits, never return a non-finite torque.
        ws.clip(&settings.torque_bounds)?;
        ws.certify(kc, model, data, q, contacts.as_slice());
        Ok(&self.ws.out)
    }
}
