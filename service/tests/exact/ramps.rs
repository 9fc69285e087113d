//! States in the middle of transitions, driven through `Controller::apply`: a contact made
//! from its measured force and ramped to its targets, its supporting rows then handed over; a
//! `support_row` handover; a contact broken from its measured wrench; a `set_force` ramp
//! retargeted midway. The docs promise eq. (2) with the ramp's reference `f_f*(t)` at every
//! step, and, during a handover, `q̈ = q̈₁` under the blend `τ = w τ_new + (1 − w) τ_old`
//! (`w` the minimum-jerk weight over `handover_time`). Each step is taken at a fresh random
//! state; the references are computed here from the documented ramps.

use pfc_dynamics::{models, Model};
use pfc_proto::config::*;
use pfc_proto::ContactWrench;
use pfc_service::{ControlOutput, Controller};
use pfc_tests::fixtures::{com_and_posture, surface};
use pfc_tests::rng::SplitMix64 as Rng;

use crate::rigid::{
    literal_tau, min_jerk, quintic, random_state, rel, rigid, rigid_with, Worst, TOL,
};
use crate::stacks::{offset_tilted_foot, offset_tilted_hand, rotated, settings};

/// Rows being handed over at a step: their indices in the output's rows, the forces they
/// held, and the blend weight `w` the test expects.
pub struct Handover<'a> {
    pub rows: &'a [usize],
    pub held: &'a [f64],
    pub w: f64,
}

pub struct Run {
    pub model: Model,
    pub ctrl: Controller,
    configs: Vec<ContactConfig>,
    rng: Rng,
    worst: Worst,
    worst_blend: f64,
    label: String,
}

impl Run {
    pub fn new(contacts: Vec<ContactConfig>, damping: f64, seed: u64, label: &str) -> Self {
        let model = models::coman23();
        let mut rng = Rng(seed);
        let (q, v) = random_state(&model, &mut rng);
        let stack = StackConfig {
            contacts: contacts.clone(),
            tasks: com_and_posture(Some([0.05, -0.02, 0.0])),
            settings: ControllerSettings {
                constraint_damping: damping,
                ..settings()
            },
        };
        let ctrl = Controller::new(model.clone(), &stack, &q, &v, 0.0).unwrap();
        Self {
            model,
            ctrl,
            configs: contacts,
            rng,
            worst: Worst::default(),
            worst_blend: 0.0,
            label: format!("{label}, K_d = {damping}"),
        }
    }

    pub fn apply(&mut self, change: ConfigChange, t: f64) {
        if let ConfigChange::AddContact { contact, .. } = &change {
            self.configs.push(contact.clone());
        }
        self.ctrl
            .apply(&change, t)
            .unwrap_or_else(|e| panic!("{}: {change:?}: {e}", self.label));
    }

    /// A step at `t` at a random state, checked exact with the references `f_f_star` (row
    /// order) and, during a handover, the blend.
    pub fn step(
        &mut self,
        t: f64,
        wrenches: &[ContactWrench],
        f_f_star: Option<&[f64]>,
        handover: Option<Handover>,
    ) -> ControlOutput {
        let (q, v) = random_state(&self.model, &mut self.rng);
        let out = self.ctrl.step(t, &q, &v, wrenches).unwrap().clone();
        assert_eq!(out.clipped, 0);
        let what = format!("{} at t = {t}", self.label);
        let r = rigid(&self.model, &self.ctrl, &self.configs, &q, &v);
        self.worst
            .check(&what, &r, &out, f_f_star, handover.is_none());
        if let Some(h) = handover {
            // τ_new: the handed-over rows supporting; τ_old: them still holding their force.
            let sup: Vec<bool> = out.rows.iter().map(|x| x.supporting).collect();
            let tau_new = literal_tau(&r, &sup, &out.f_f_star, &out.qdd);
            let mut sup_old = sup.clone();
            let mut f_old = Vec::new();
            let mut fi = 0;
            for (i, x) in out.rows.iter().enumerate() {
                if let Some(j) = h.rows.iter().position(|&k| k == i) {
                    sup_old[i] = false;
                    f_old.push(h.held[j]);
                } else if !x.supporting {
                    f_old.push(out.f_f_star[fi]);
                    fi += 1;
                }
            }
            let tau_old = literal_tau(&r, &sup_old, &f_old, &out.qdd);
            let blend = &tau_new * h.w + &tau_old * (1.0 - h.w);
            let e = rel(&out.tau, &blend);
            assert!(
                e < TOL,
                "{what}: τ is not the blend w τ_new + (1 − w) τ_old ({e:e})"
            );
            // The handed-over rows' forces move between the two: f = w f_new + (1 − w) f_held.
            let damping = self.ctrl.settings().constraint_damping;
            let (j_c, drift) =
                crate::rigid::constraint_rows(&self.model, &self.ctrl, &self.configs, &q, &v);
            let f_new = rigid_with(&self.model, j_c, &drift, &q, &v, &tau_new, damping).f;
            let scale = r.f.amax().max(1.0);
            for (&i, &held) in h.rows.iter().zip(h.held) {
                let want = h.w * f_new[i] + (1.0 - h.w) * held;
                let e = (r.f[i] - want).abs() / scale;
                assert!(
                    e < TOL,
                    "{what}: row {i} force {} ≠ blend {want} ({e:e})",
                    r.f[i]
                );
                self.worst_blend = self.worst_blend.max(e);
            }
            self.worst_blend = self.worst_blend.max(rel(&out.tau, &blend));
        }
        out
    }

    /// `support_row` on `contact` row `row` at `t0`, then a step at each of `times`, each
    /// checked as the handover of output row `out_row` from `held` (the minimum-jerk weight
    /// over the default `handover_time`, 0.3 s); no force-controlled row is left.
    pub fn hand_over(
        &mut self,
        (contact, row): (&str, usize),
        t0: f64,
        (out_row, held): (usize, f64),
        times: &[f64],
    ) {
        self.apply(
            ConfigChange::SupportRow {
                contact: contact.into(),
                row,
            },
            t0,
        );
        for &t in times {
            let w = min_jerk(0.0, 1.0, t0, 0.3, t)[0];
            let h = Handover {
                rows: &[out_row],
                held: &[held],
                w,
            };
            self.step(t, &[], Some(&[]), Some(h));
        }
    }

    /// The output rows of contact `name`.
    pub fn rows_of(&self, out: &ControlOutput, name: &str) -> Vec<usize> {
        let ci = self
            .ctrl
            .contacts()
            .iter()
            .position(|c| c.name == name)
            .unwrap();
        (0..out.rows.len())
            .filter(|&i| out.rows[i].contact == ci)
            .collect()
    }
}

pub fn report(runs: &[Run], what: &str) {
    let mut w = Worst::default();
    let mut blend = 0.0f64;
    for r in runs {
        w.f_f = w.f_f.max(r.worst.f_f);
        w.f_s = w.f_s.max(r.worst.f_s);
        w.qdd = w.qdd.max(r.worst.qdd);
        w.tau = w.tau.max(r.worst.tau);
        blend = blend.max(r.worst_blend);
    }
    w.print(what);
    eprintln!("{what}: worst handover blend error (τ, forces; relative) = {blend:e}");
}

pub fn dot(d: [f64; 3], x: &[f64]) -> f64 {
    d[0] * x[0] + d[1] * x[1] + d[2] * x[2]
}

#[test]
fn a_contact_made_ramped_and_handed_over_stays_exact() {
    let mut runs = Vec::new();
    for (damping, seed) in [(0.0, 21), (50.0, 22)] {
        let feet = vec![surface("l_foot", "l_sole"), surface("r_foot", "r_sole")];
        let mut run = Run::new(feet, damping, seed, "make the offset hand on a tilted wall");
        run.step(0.0, &[], Some(&[]), None);
        // Waits for the touch; made at 0.1 from the measured force, rows ramped over 0.5 s
        // (row 0 to 15 N, rows 1 and 2 to 0 N, then handed over to support).
        let hand = offset_tilted_hand(&[(0, 15.0)]);
        run.apply(
            ConfigChange::AddContact {
                contact: hand,
                duration: 0.5,
                release_task: None,
                immediate: false,
            },
            0.0,
        );
        let f = [2.0, 9.0, 1.0];
        let touch = ContactWrench {
            name: "r_hand".into(),
            force: f,
            moment: [0.0; 3],
        };
        // Made at the touch, each row from the measured force along it (the directions are
        // checked against the configuration in the step).
        let out = run.step(0.1, &[touch], None, None);
        let hand_rows = run.rows_of(&out, "r_hand");
        assert_eq!(hand_rows, [12, 13, 14]);
        let from: Vec<f64> = hand_rows
            .iter()
            .map(|&i| dot(out.rows[i].direction, &f))
            .collect();
        for (a, b) in out.f_f_star.iter().zip(&from) {
            assert!((a - b).abs() < TOL, "at the touch f_f* = {a}, measured {b}");
        }
        for t in [0.25, 0.45] {
            let r = |k: usize, to: f64| min_jerk(from[k], to, 0.1, 0.5, t)[0];
            run.step(t, &[], Some(&[r(0, 15.0), r(1, 0.0), r(2, 0.0)]), None);
        }
        // The make ends at the first step after 0.6 s: rows 1 and 2 (holding 0 N) are handed
        // over from there, over 0.3 s.
        for t in [0.65, 0.77, 0.89] {
            let w = min_jerk(0.0, 1.0, 0.65, 0.3, t)[0];
            let h = Handover {
                rows: &hand_rows[1..],
                held: &[0.0, 0.0],
                w,
            };
            run.step(t, &[], Some(&[15.0]), Some(h));
        }
        run.step(0.96, &[], Some(&[15.0]), None);
        // `support_row` on the 15 N row: handed over from 15 N.
        run.step(1.0, &[], Some(&[15.0]), None);
        run.hand_over(("r_hand", 0), 1.0, (hand_rows[0], 15.0), &[1.0, 1.08, 1.2]);
        run.step(1.35, &[], Some(&[]), None);
        runs.push(run);
    }
    report(&runs, "make and handovers");
}

#[test]
fn a_contact_broken_from_its_measured_wrench_stays_exact() {
    let mut runs = Vec::new();
    for (damping, seed) in [(0.0, 23), (50.0, 24)] {
        let contacts = vec![
            offset_tilted_foot(&[(2, 90.0)]),
            surface("r_foot", "r_sole"),
            offset_tilted_hand(&[]),
        ];
        let mut run = Run::new(contacts, damping, seed, "break the right foot");
        // The right foot measures a wrench; the break ramps each row from it to zero.
        let w = [1.0, -2.0, 150.0, 0.5, -1.0, 0.2];
        let measured = ContactWrench {
            name: "r_foot".into(),
            force: [w[0], w[1], w[2]],
            moment: [w[3], w[4], w[5]],
        };
        run.step(0.0, &[measured], Some(&[90.0]), None);
        run.apply(
            ConfigChange::RemoveContact {
                contact: "r_foot".into(),
                duration: 0.4,
            },
            0.0,
        );
        for t in [0.0, 0.1, 0.2, 0.36] {
            let mut f = vec![90.0];
            f.extend(w.iter().map(|&from| min_jerk(from, 0.0, 0.0, 0.4, t)[0]));
            run.step(t, &[], Some(&f), None);
        }
        // Removed at the first step after 0.4 s; a task then holds the foot's pose.
        let out = run.step(0.45, &[], Some(&[90.0]), None);
        assert_eq!(out.rows.len(), 9);
        assert!(run.ctrl.tasks().iter().any(|t| t.name == "r_foot_hold"));
        runs.push(run);
    }
    report(&runs, "break");
}

#[test]
fn a_set_force_ramp_retargeted_midway_stays_exact() {
    let mut runs = Vec::new();
    for (damping, seed) in [(0.0, 25), (50.0, 26)] {
        let mut l_foot = surface("l_foot", "l_sole");
        l_foot.directions = Some(rotated([0.2, -0.3, 0.5]));
        let contacts = vec![l_foot, surface("r_foot", "r_sole")];
        let mut run = Run::new(contacts, damping, seed, "set_force on rotated rows");
        let out = run.step(0.0, &[], Some(&[]), None);
        // From the predicted supporting force of row 2 (no wrench measured) to 60 N in 1 s.
        let from = out.rows[2].force;
        run.apply(
            ConfigChange::SetForce {
                contact: "l_foot".into(),
                row: 2,
                target: 60.0,
                duration: 1.0,
            },
            0.0,
        );
        run.step(
            0.3,
            &[],
            Some(&[min_jerk(from, 60.0, 0.0, 1.0, 0.3)[0]]),
            None,
        );
        let out = run.step(
            0.4,
            &[],
            Some(&[min_jerk(from, 60.0, 0.0, 1.0, 0.4)[0]]),
            None,
        );
        // At 0.4 s: row 2 retargeted to 100 N over 0.5 s, continuing the ramp's value, rate
        // and acceleration; the moment row 4 from its predicted support moment to 2 N·m.
        let [x0, v0, a0] = min_jerk(from, 60.0, 0.0, 1.0, 0.4);
        let m0 = out.rows[4].force;
        for (row, target) in [(2, 100.0), (4, 2.0)] {
            run.apply(
                ConfigChange::SetForce {
                    contact: "l_foot".into(),
                    row,
                    target,
                    duration: 0.5,
                },
                0.4,
            );
        }
        for t in [0.4, 0.6, 0.8, 0.95] {
            let f2 = quintic(x0, v0, a0, 100.0, 0.4, 0.5, t);
            let f4 = min_jerk(m0, 2.0, 0.4, 0.5, t)[0];
            run.step(t, &[], Some(&[f2, f4]), None);
        }
        runs.push(run);
    }
    report(&runs, "set_force ramps");
}
