//! The simulator: a floating-base robot with compliant contacts, stepped at a fixed `dt`.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use pfc_dynamics::{
    aba, crba, integrate, nonlinear_effects, tree_cholesky, update_joint_jacobians, Data, Model,
};

use crate::contact::{ContactParams, ContactPoint, PairState, Plane, SensorGroup};
use crate::error::SimError;

/// Default integration step, s: the 1 kHz control period, one step per control update
/// (justified by the step-size convergence tests in `sim/tests/scenarios.rs`: halving it
/// changes the `wall` run by less than their stated tolerances).
pub const DEFAULT_DT: f64 = 1e-3;

/// A compliant-contact simulator for one robot.
///
/// Each [`step`](Self::step) integrates `dt` with the joint torques held: semi-implicit Euler
/// in the rigid-body dynamics, **implicit** in the contact springs and dampers. With the
/// contact force linearised about the step's end, `F = F₀ − K·J·v⁺` (`K` gathering the normal
/// `(k·dt + d)·n nᵀ` and the sticking tangential `(k_t·dt + d_t)·(E − n nᵀ)` terms), the new
/// velocity solves
///
/// ```text
/// (M + dt·Σ JᵢᵀKᵢJᵢ)·v⁺ = M·v + dt·(Sᵀτ − h(q, v) + Σ JᵢᵀF₀ᵢ),      q⁺ = q ⊕ dt·v⁺
/// ```
///
/// by a Cholesky factorisation that keeps the tree's sparsity; an active-set pass then drops points whose normal force would pull and puts
/// points beyond the friction cone on it (sliding friction explicit), and solves again. With
/// no contact active, the step is ABA in a Runge-Kutta 4. The stiff contact modes (a sole corner of a few hundred
/// grams on a 2e5 N/m spring) are thus unconditionally stable, and the step is chosen for
/// accuracy only.
#[derive(Clone, Debug)]
pub struct Simulator {
    model: Model,
    data: Data,
    planes: Vec<Plane>,
    points: Vec<ContactPoint>,
    groups: Vec<SensorGroup>,
    params: ContactParams,
    dt: f64,
    q: DVector<f64>,
    v: DVector<f64>,
    t: f64,
    tau: DVector<f64>,
    pairs: Vec<PairState>,
    // Workspace.
    jac6: DMatrix<f64>,
    jp: DMatrix<f64>,
    /// For each contact point, the velocity indices that move it (its joint's support).
    support: Vec<Vec<usize>>,
    pos: Vec<Vector3<f64>>,
    a: DMatrix<f64>,
    rhs: DVector<f64>,
    v_next: DVector<f64>,
    q_next: DVector<f64>,
    dq: DVector<f64>,
    kj: DMatrix<f64>,
    rk: RkWorkspace,
    steps: u64,
}

/// Buffers of the Runge-Kutta free-flight step.
#[derive(Clone, Debug)]
struct RkWorkspace {
    q_stage: DVector<f64>,
    v_stage: DVector<f64>,
    v_sum: DVector<f64>,
    a_sum: DVector<f64>,
    dq: DVector<f64>,
}

impl Simulator {
    /// A simulator for `model` (with a free-flyer root) among `planes`, with contact `points`
    /// grouped into force/torque sensors `groups`, at the neutral configuration.
    pub fn new(
        model: Model,
        planes: Vec<Plane>,
        points: Vec<ContactPoint>,
        groups: Vec<SensorGroup>,
        params: ContactParams,
        dt: f64,
    ) -> Result<Self, SimError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SimError::InvalidParameter(format!("time step {dt}")));
        }
        let unphysical: Vec<String> = model
            .warnings
            .iter()
            .filter(|w| w.prevents_simulation())
            .map(ToString::to_string)
            .collect();
        if !unphysical.is_empty() {
            return Err(SimError::NotSimulable(unphysical));
        }
        for (what, x) in [
            ("stiffness", params.stiffness),
            ("damping", params.damping),
            ("tangential stiffness", params.tangential_stiffness),
            ("tangential damping", params.tangential_damping),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(SimError::InvalidParameter(format!("contact {what} {x}")));
            }
        }
        if params.tangential_stiffness <= 0.0 {
            return Err(SimError::InvalidParameter(
                "the tangential stiffness must be positive".into(),
            ));
        }
        for p in &planes {
            if !(p.friction.is_finite()
                && p.friction >= 0.0
                && p.normal.iter().all(|x| x.is_finite()))
            {
                return Err(SimError::InvalidParameter(format!("plane '{}'", p.name)));
            }
        }
        for p in &points {
            if p.group >= groups.len() || p.point.frame >= model.frames.len() {
                return Err(SimError::InvalidParameter(format!(
                    "contact point '{}'",
                    p.name
                )));
            }
        }
        let nv = model.nv;
        let np = points.len();
        let data = Data::new(&model);
        let q = model.neutral();
        Ok(Self {
            jac6: DMatrix::zeros(6, nv),
            jp: DMatrix::zeros(3 * np.max(1), nv),
            support: points
                .iter()
                .map(|p| support_columns(&model, model.frames[p.point.frame].parent))
                .collect(),
            pos: vec![Vector3::zeros(); np],
            a: DMatrix::zeros(nv, nv),
            rhs: DVector::zeros(nv),
            v_next: DVector::zeros(nv),
            q_next: q.clone(),
            dq: DVector::zeros(nv),
            kj: DMatrix::zeros(3, nv),
            rk: RkWorkspace {
                q_stage: q.clone(),
                v_stage: DVector::zeros(nv),
                v_sum: DVector::zeros(nv),
                a_sum: DVector::zeros(nv),
                dq: DVector::zeros(nv),
            },
            pairs: vec![PairState::default(); np * planes.len()],
            tau: DVector::zeros(nv),
            v: DVector::zeros(nv),
            q,
            t: 0.0,
            dt,
            params,
            planes,
            points,
            groups,
            data,
            model,
            steps: 0,
        })
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The integration step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Configuration (nq).
    pub fn q(&self) -> &DVector<f64> {
        &self.q
    }

    /// Velocity (nv).
    pub fn v(&self) -> &DVector<f64> {
        &self.v
    }

    /// The planes.
    pub fn planes(&self) -> &[Plane] {
        &self.planes
    }

    /// The contact points.
    pub fn points(&self) -> &[ContactPoint] {
        &self.points
    }

    /// The sensor groups.
    pub fn groups(&self) -> &[SensorGroup] {
        &self.groups
    }

    /// The state of every (point, plane) pair, point-major.
    pub fn pairs(&self) -> &[PairState] {
        &self.pairs
    }

    /// Sets the state (and forgets the friction anchors).
    pub fn set_state(
        &mut self,
        q: &DVector<f64>,
        v: &DVector<f64>,
        t: f64,
    ) -> Result<(), SimError> {
        if q.len() != self.model.nq || v.len() != self.model.nv {
            return Err(SimError::Dimension {
                what: "state".into(),
                expected: self.model.nq,
                got: q.len(),
            });
        }
        if !q.iter().chain(v.iter()).all(|x| x.is_finite()) || !t.is_finite() {
            return Err(SimError::NonFinite("state".into()));
        }
        self.q.copy_from(q);
        pfc_dynamics::normalize(&self.model, &mut self.q);
        self.v.copy_from(v);
        self.t = t;
        pfc_dynamics::forward_kinematics(&self.model, &mut self.data, &self.q);
        for p in &mut self.pairs {
            *p = PairState::default();
        }
        Ok(())
    }

    /// Holds the joint torques `tau` (n = nv − 6, N·m) until the next call.
    pub fn set_torque(&mut self, tau: &[f64]) -> Result<(), SimError> {
        let n = self.model.nv - 6;
        if tau.len() != n {
            return Err(SimError::Dimension {
                what: "torque".into(),
                expected: n,
                got: tau.len(),
            });
        }
        if !tau.iter().all(|x| x.is_finite()) {
            return Err(SimError::NonFinite("torque".into()));
        }
        self.tau.rows_mut(6, n).copy_from_slice(tau);
        Ok(())
    }

    /// The torques held (n).
    pub fn torque(&self) -> nalgebra::DVectorView<'_, f64> {
        self.tau.rows(6, self.model.nv - 6)
    }

    /// Advances by `steps` integration steps.
    pub fn advance(&mut self, steps: usize) -> Result<(), SimError> {
        for _ in 0..steps {
            self.step()?;
        }
        Ok(())
    }

    /// One integration step of `dt`. Allocates nothing.
    pub fn step(&mut self) -> Result<(), SimError> {
        let (model, dt) = (&self.model, self.dt);
        let nv = model.nv;
        // Dynamics terms and the kinematics of the contact points at (q, v).
        crba(model, &mut self.data, &self.q);
        nonlinear_effects(model, &mut self.data, &self.q, &self.v);
        update_joint_jacobians(model, &mut self.data);
        let npl = self.planes.len();
        let mut any_near = false;
        for (i, cp) in self.points.iter().enumerate() {
            self.pos[i] = cp.point.placement(model, &self.data).translation;
            cp.point.jacobian(model, &self.data, &mut self.jac6);
            self.jp
                .view_mut((3 * i, 0), (3, nv))
                .copy_from(&self.jac6.rows(0, 3));
            let vel = row_velocity(&self.jp, i, &self.v);
            for (j, plane) in self.planes.iter().enumerate() {
                let pair = &mut self.pairs[i * npl + j];
                // Within the plane now, or reaching it within this step.
                let gap = plane.distance(&self.pos[i]);
                let near = gap + dt * plane.normal.dot(&vel).min(0.0) < 0.0;
                if near && !pair.touching {
                    // Touch-down: the friction spring starts here.
                    *pair = PairState {
                        touching: true,
                        anchor: self.pos[i] - plane.normal * gap,
                        ..PairState::default()
                    };
                }
                if !near {
                    *pair = PairState::default();
                }
                pair.active = near;
                any_near |= near;
            }
        }
        if !any_near {
            return self.free_flight_step();
        }
        // Active-set passes: each pass solves with the current modes, then switches pairs
        // that pull off (inactive), that leave the friction cone (sliding) or whose sliding
        // velocity reverses (sticking, at most once a step). The modes only change a bounded
        // number of times, and the last solve is always the one whose forces are kept.
        let max_passes = 2 + 2 * self.pairs.len();
        for pass in 0..max_passes {
            self.solve_velocity()?;
            let last = pass + 1 == max_passes;
            if !self.update_modes(last) {
                break;
            }
        }
        self.finish()
    }

    /// A step without contact: ABA in a classical Runge-Kutta 4 on `(q, v)` (the increments of
    /// `q` composed on the configuration manifold), which keeps the energy of an unactuated
    /// robot in flight (a first-order step would slowly pump energy into fast links through
    /// the explicit Coriolis terms).
    fn free_flight_step(&mut self) -> Result<(), SimError> {
        let dt = self.dt;
        let model = &self.model;
        let w = &mut self.rk;
        w.v_sum.fill(0.0);
        w.a_sum.fill(0.0);
        w.v_stage.copy_from(&self.v);
        w.q_stage.copy_from(&self.q);
        for (stage, weight, next) in [(0, 1.0, 0.5), (1, 2.0, 0.5), (2, 2.0, 1.0), (3, 1.0, 0.0)] {
            let _ = stage;
            aba(model, &mut self.data, &w.q_stage, &w.v_stage, &self.tau);
            w.v_sum.axpy(weight, &w.v_stage, 1.0);
            w.a_sum.axpy(weight, &self.data.ddq, 1.0);
            if next > 0.0 {
                // Next stage: q ⊕ (next·dt)·v_stage, v + (next·dt)·a_stage.
                w.dq.copy_from(&w.v_stage);
                w.dq *= next * dt;
                integrate(model, &self.q, &w.dq, &mut w.q_stage);
                w.v_stage.copy_from(&self.v);
                w.v_stage.axpy(next * dt, &self.data.ddq, 1.0);
            }
        }
        self.v_next.copy_from(&self.v);
        self.v_next.axpy(dt / 6.0, &w.a_sum, 1.0);
        if !self.v_next.iter().all(|x| x.is_finite()) {
            return Err(SimError::NonFinite(
                "velocity after the step (diverged)".into(),
            ));
        }
        w.dq.copy_from(&w.v_sum);
        w.dq *= dt / 6.0;
        integrate(model, &self.q, &w.dq, &mut self.q_next);
        std::mem::swap(&mut self.q, &mut self.q_next);
        std::mem::swap(&mut self.v, &mut self.v_next);
        self.t += dt;
        self.steps += 1;
        Ok(())
    }

    /// Solves `(M + dt Σ JᵀKJ) v⁺ = M v + dt (Sᵀτ − h + Σ JᵀF₀)` with the current modes.
    fn solve_velocity(&mut self) -> Result<(), SimError> {
        let dt = self.dt;
        let npl = self.planes.len();
        self.a.copy_from(&self.data.m);
        self.rhs.gemv(1.0, &self.data.m, &self.v, 0.0);
        self.rhs.axpy(dt, &self.tau, 1.0);
        self.rhs.axpy(-dt, &self.data.nle, 1.0);
        for i in 0..self.points.len() {
            for j in 0..npl {
                let pair = self.pairs[i * npl + j];
                if !pair.active {
                    continue;
                }
                let (k_mat, f0) = self.linearised_force(i, j, &pair);
                // A += dt·JᵀKJ and rhs += dt·JᵀF₀ over the DoFs that move the point only.
                let cols = &self.support[i];
                for &c in cols {
                    let jc = Vector3::new(
                        self.jp[(3 * i, c)],
                        self.jp[(3 * i + 1, c)],
                        self.jp[(3 * i + 2, c)],
                    );
                    let kjc = k_mat * jc * dt;
                    self.kj[(0, c)] = kjc.x;
                    self.kj[(1, c)] = kjc.y;
                    self.kj[(2, c)] = kjc.z;
                    self.rhs[c] += dt * jc.dot(&f0);
                }
                for &r in cols {
                    let jr = Vector3::new(
                        self.jp[(3 * i, r)],
                        self.jp[(3 * i + 1, r)],
                        self.jp[(3 * i + 2, r)],
                    );
                    for &c in cols {
                        self.a[(r, c)] += jr.x * self.kj[(0, c)]
                            + jr.y * self.kj[(1, c)]
                            + jr.z * self.kj[(2, c)];
                    }
                }
            }
        }
        if let Err(source) = tree_cholesky::factor(&mut self.a, &self.model.parent_dof) {
            let finite = |x: &DVector<f64>| x.iter().all(|v| v.is_finite());
            return Err(SimError::Numerical {
                source,
                t: self.t,
                q_finite: finite(&self.q),
                v_max: self.v.amax(),
                tau_finite: finite(&self.tau),
                tau_max: self.tau.amax(),
            });
        }
        self.v_next.copy_from(&self.rhs);
        tree_cholesky::solve(&self.a, &self.model.parent_dof, &mut self.v_next);
        Ok(())
    }

    /// Evaluates every active pair's force at `v⁺` and switches modes; returns whether any
    /// mode changed (never when `frozen`).
    fn update_modes(&mut self, frozen: bool) -> bool {
        let npl = self.planes.len();
        let mut changed = false;
        for i in 0..self.points.len() {
            let vel = row_velocity(&self.jp, i, &self.v_next);
            for j in 0..npl {
                let idx = i * npl + j;
                let pair = self.pairs[idx];
                if !pair.active {
                    continue;
                }
                let (k_mat, f0) = self.linearised_force(i, j, &pair);
                let force = f0 - k_mat * vel;
                let plane = &self.planes[j];
                let n = plane.normal;
                let fn_ = force.dot(&n);
                let ft = force - n * fn_;
                let vt = vel - n * n.dot(&vel);
                let limit = plane.friction * fn_.max(0.0);
                let pair = &mut self.pairs[idx];
                pair.force = force;
                if frozen {
                    continue;
                }
                if fn_ < 0.0 {
                    // Would pull: no force from this pair in this step.
                    pair.active = false;
                    pair.sliding = false;
                    pair.force = Vector3::zeros();
                    changed = true;
                } else if !pair.sliding && ft.norm() > limit * (1.0 + 1e-12) + 1e-12 {
                    pair.sliding = true;
                    pair.slide_dir = -ft / ft.norm();
                    changed = true;
                } else if pair.sliding && vt.dot(&pair.slide_dir) <= 0.0 {
                    // Friction would reverse the motion: the point sticks where it is.
                    pair.sliding = false;
                    pair.anchor = self.pos[i] - n * plane.distance(&self.pos[i]);
                    changed = true;
                } else if pair.sliding {
                    // Keep the friction estimate in step with the normal force.
                    let expected = -pair.slide_dir * limit;
                    if (ft - expected).norm() > 1e-9 * (1.0 + limit) {
                        changed = true;
                    }
                }
            }
        }
        changed
    }

    /// `K` and `F₀` of the linearised force of pair (point `i`, plane `j`):
    /// `F(v⁺) = F₀ − K·J·v⁺`.
    fn linearised_force(
        &self,
        i: usize,
        j: usize,
        pair: &PairState,
    ) -> (Matrix3<f64>, Vector3<f64>) {
        let plane = &self.planes[j];
        let p = &self.params;
        let dt = self.dt;
        let n = plane.normal;
        let depth = -plane.distance(&self.pos[i]);
        let nn = n * n.transpose();
        let mut k_mat = nn * (p.stiffness * dt + p.damping);
        let mut f0 = n * (p.stiffness * depth);
        let pt = plane.tangent_projector();
        if pair.sliding {
            // Sliding friction on the cone, against the sliding direction, with the normal
            // force of the previous pass (explicit: the passes converge it).
            let fn_est = pair.force.dot(&n).max(0.0);
            f0 -= pair.slide_dir * (plane.friction * fn_est);
        } else {
            let s = pt * (self.pos[i] - pair.anchor);
            f0 -= s * p.tangential_stiffness;
            k_mat += pt * (p.tangential_stiffness * dt + p.tangential_damping);
        }
        (k_mat, f0)
    }

    /// `q⁺ = q ⊕ dt·v⁺`, friction anchors dragged for sliding points.
    fn finish(&mut self) -> Result<(), SimError> {
        if !self.v_next.iter().all(|x| x.is_finite()) {
            return Err(SimError::NonFinite(
                "velocity after the step (diverged)".into(),
            ));
        }
        self.dq.copy_from(&self.v_next);
        self.dq *= self.dt;
        integrate(&self.model, &self.q, &self.dq, &mut self.q_next);
        std::mem::swap(&mut self.q, &mut self.q_next);
        std::mem::swap(&mut self.v, &mut self.v_next);
        self.t += self.dt;
        self.steps += 1;
        let npl = self.planes.len();
        for i in 0..self.points.len() {
            // Position after the step, to first order.
            let p_next = self.pos[i] + row_velocity(&self.jp, i, &self.v) * self.dt;
            for j in 0..npl {
                let pair = &mut self.pairs[i * npl + j];
                if pair.touching && pair.sliding {
                    // A sliding point drags its anchor along.
                    let plane = &self.planes[j];
                    pair.anchor = p_next - plane.normal * plane.distance(&p_next);
                }
            }
        }
        Ok(())
    }

    /// The wrench measured by sensor group `g`: `[Σ F; Σ (p − r) × F]`, world axes, moment
    /// about the group's reference point `r`, from the forces of the last step.
    pub fn wrench(&self, g: usize) -> [f64; 6] {
        let npl = self.planes.len();
        let r = self.groups[g]
            .reference
            .placement(&self.model, &self.data)
            .translation;
        let (mut f, mut m) = (Vector3::zeros(), Vector3::zeros());
        for (i, cp) in self.points.iter().enumerate() {
            if cp.group != g {
                continue;
            }
            for j in 0..npl {
                let pair = &self.pairs[i * npl + j];
                if pair.active {
                    f += pair.force;
                    m += (self.pos[i] - r).cross(&pair.force);
                }
            }
        }
        [f.x, f.y, f.z, m.x, m.y, m.z]
    }

    /// World position of a point of the robot, from the kinematics of the last step.
    pub fn point_position(&self, p: &pfc_dynamics::FramePoint) -> Vector3<f64> {
        p.placement(&self.model, &self.data).translation
    }

    /// Total mechanical energy (kinetic + gravitational potential), J. Needs a step or
    /// [`Simulator::set_state`] first; recomputes `M`.
    pub fn energy(&mut self) -> f64 {
        crba(&self.model, &mut self.data, &self.q);
        let kinetic = 0.5 * self.v.dot(&(&self.data.m * &self.v));
        let zero = DVector::zeros(self.model.nv);
        let com = pfc_dynamics::center_of_mass(&self.model, &mut self.data, &self.q, &zero, &zero);
        kinetic + self.data.mass * pfc_dynamics::STANDARD_GRAVITY * com.z
    }
}

/// The velocity indices of joint `j` and its ancestors, in increasing order.
fn support_columns(model: &Model, mut j: usize) -> Vec<usize> {
    let mut cols = Vec::new();
    while j > 0 {
        let joint = &model.joints[j];
        cols.extend(joint.idx_v..joint.idx_v + joint.model.nv());
        j = joint.parent;
    }
    cols.sort_unstable();
    cols
}

/// `J_i·v` for the 3 rows of point `i` in the stacked point Jacobian, without allocating.
#[inline]
fn row_velocity(jp: &DMatrix<f64>, i: usize, v: &DVector<f64>) -> Vector3<f64> {
    let mut out = Vector3::zeros();
    for c in 0..v.len() {
        // (Columns outside the point's support are zero.)
        let vc = v[c];
        out.x += jp[(3 * i, c)] * vc;
        out.y += jp[(3 * i + 1, c)] * vc;
        out.z += jp[(3 * i + 2, c)] * vc;
    }
    out
}
