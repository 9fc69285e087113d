//! The exact rigid-contact model, rebuilt in the test from `pfc_dynamics` and the contact
//! configurations alone (not from the controller's resolved contacts): the rows of `J_c` and
//! `J̇_c q̇`, the KKT solve, the literal eq. (2), and minimum-jerk references.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use pfc_dynamics::*;
use pfc_proto::config::{ContactConfig, FrameRef};
use pfc_service::{ControlOutput, Controller};
use pfc_tests::rng::SplitMix64 as Rng;

/// A random state near standing: joints within ±0.4 rad, a tilted base, random velocities.
pub fn random_state(model: &Model, rng: &mut Rng) -> (DVector<f64>, DVector<f64>) {
    let mut q = model.neutral();
    q[2] = 0.6;
    let (ax, ay, az) = (
        0.2 * rng.symmetric(),
        0.2 * rng.symmetric(),
        0.5 * rng.symmetric(),
    );
    let quat = nalgebra::UnitQuaternion::from_euler_angles(ax, ay, az);
    q[3] = quat.i;
    q[4] = quat.j;
    q[5] = quat.k;
    q[6] = quat.w;
    for k in 7..model.nq {
        q[k] = 0.4 * rng.symmetric();
    }
    let v = DVector::from_fn(model.nv, |_, _| 0.5 * rng.symmetric());
    (q, v)
}

/// `data` ready for [`point_rows`]: joint Jacobians and the drift accelerations (`q̈ = 0`).
pub fn kinematics(model: &Model, q: &DVector<f64>, v: &DVector<f64>) -> Data {
    let mut data = Data::new(model);
    compute_joint_jacobians(model, &mut data, q);
    forward_kinematics_acc(model, &mut data, q, v, &DVector::zeros(model.nv));
    data
}

/// The Jacobian (6 × nv: the point's linear velocity, then the frame's angular velocity, world
/// axes) and the drift `J̇·q̇` (6) of the point `offset` (frame axes) of frame `frame`.
///
/// Built from the WORLD Jacobian and the WORLD spatial velocity `(v_O, ω)` and acceleration
/// `(a_O, α)` at the world origin: the point `p` moves at `v_O + ω × p` and accelerates at
/// `a_O + α × p + ω × (v_O + ω × p)` — another route than the controller's (the frame's
/// LOCAL_WORLD_ALIGNED quantities shifted by the offset).
pub fn point_rows(
    model: &Model,
    data: &mut Data,
    frame: usize,
    offset: &Vector3<f64>,
) -> (DMatrix<f64>, [f64; 6]) {
    let p = update_frame_placement(model, data, frame).act_point(offset);
    let mut jac = DMatrix::zeros(6, model.nv);
    frame_jacobian(model, data, frame, ReferenceFrame::World, &mut jac);
    for c in 0..model.nv {
        let (lin, ang) = (
            Vector3::new(jac[(0, c)], jac[(1, c)], jac[(2, c)]),
            Vector3::new(jac[(3, c)], jac[(4, c)], jac[(5, c)]),
        );
        let l = lin + ang.cross(&p);
        jac[(0, c)] = l.x;
        jac[(1, c)] = l.y;
        jac[(2, c)] = l.z;
    }
    let vel = frame_velocity(model, data, frame, ReferenceFrame::World);
    let acc = frame_acceleration(model, data, frame, ReferenceFrame::World);
    let w = vel.angular;
    let a = acc.linear + acc.angular.cross(&p) + w.cross(&(vel.linear + w.cross(&p)));
    let drift = [a.x, a.y, a.z, acc.angular.x, acc.angular.y, acc.angular.z];
    (jac, drift)
}

/// The frame and the offset a configuration's frame reference names.
pub fn point_of(model: &Model, frame: &FrameRef) -> (usize, Vector3<f64>) {
    let id = model
        .frame_id(frame.base_name())
        .expect("a frame of coman23");
    let offset = match frame {
        FrameRef::Named(_) => Vector3::zeros(),
        FrameRef::Offset { offset, .. } => Vector3::from(*offset),
    };
    (id, offset)
}

/// The row directions (rows of the matrix, world axes) of a contact configuration, checked
/// against the ones the controller reports (`reported[k]`, row `k`): the given `directions`
/// exactly, the identity without any, and for a `normal` the normalised normal as row 0 with
/// two tangents that make a right-handed orthonormal frame (which tangents is a convention:
/// the reported ones are used once they pass).
pub fn directions_of(cfg: &ContactConfig, reported: &[[f64; 3]]) -> Matrix3<f64> {
    let rep = |k: usize| Vector3::from(reported[k]);
    let d = match (&cfg.directions, &cfg.normal) {
        (Some(d), None) => Matrix3::from_row_slice(&[d[0], d[1], d[2]].concat()),
        (None, Some(n)) => {
            let n = Vector3::from(*n).normalize();
            let (t1, t2) = (rep(1), rep(2));
            let frame = Matrix3::from_rows(&[n.transpose(), t1.transpose(), t2.transpose()]);
            let ortho = (frame * frame.transpose() - Matrix3::identity()).amax();
            assert!(
                ortho < 1e-12,
                "{}: the tangents are not orthonormal ({ortho:e})",
                cfg.name
            );
            assert!(
                (frame.determinant() - 1.0).abs() < 1e-12,
                "{}: the row frame is not right-handed",
                cfg.name
            );
            frame
        }
        (None, None) => Matrix3::identity(),
        (Some(_), Some(_)) => panic!("{}: both directions and normal", cfg.name),
    };
    for (k, r) in reported.iter().enumerate().take(3) {
        let e = (d.row(k).transpose() - Vector3::from(*r)).amax();
        assert!(e < 1e-12, "{}: row {k} direction differs ({e:e})", cfg.name);
    }
    d
}

/// The rows of `J_c` and `J̇_c q̇` for the rows of the controller's last output, each built from
/// its contact's configuration (found by name in `configs`): the point (frame plus offset) and
/// the row directions.
pub fn constraint_rows(
    model: &Model,
    ctrl: &Controller,
    configs: &[ContactConfig],
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> (DMatrix<f64>, DVector<f64>) {
    let mut data = kinematics(model, q, v);
    let rows = &ctrl.output().rows;
    let mut j_c = DMatrix::zeros(rows.len(), model.nv);
    let mut drift = DVector::zeros(rows.len());
    let mut r = 0;
    while r < rows.len() {
        let ci = rows[r].contact;
        let name = &ctrl.contacts()[ci].name;
        let cfg = configs
            .iter()
            .rev()
            .find(|c| &c.name == name)
            .unwrap_or_else(|| panic!("no configuration of contact '{name}'"));
        let nrows = rows[r..].iter().take_while(|x| x.contact == ci).count();
        assert_eq!(nrows, cfg.kind.rows(), "{name}: rows of the layout");
        let reported: Vec<[f64; 3]> = rows[r..r + nrows].iter().map(|x| x.direction).collect();
        let dirs = directions_of(cfg, &reported);
        let (frame, offset) = point_of(model, &cfg.frame);
        let (jac, a) = point_rows(model, &mut data, frame, &offset);
        for k in 0..nrows {
            assert_eq!(rows[r + k].row, k);
            let d = dirs.row(k % 3);
            let base = if k < 3 { 0 } else { 3 };
            for c in 0..model.nv {
                j_c[(r + k, c)] =
                    d[0] * jac[(base, c)] + d[1] * jac[(base + 1, c)] + d[2] * jac[(base + 2, c)];
            }
            drift[r + k] = d[0] * a[base] + d[1] * a[base + 1] + d[2] * a[base + 2];
        }
        r += nrows;
    }
    (j_c, drift)
}

/// The configured force targets of `contacts`, in row order (contacts in order, each
/// contact's force-controlled rows by row index): the `f_f*` of a step without feedback or
/// ramps.
pub fn targets(contacts: &[ContactConfig]) -> Vec<f64> {
    contacts
        .iter()
        .flat_map(|c| {
            let mut t: Vec<_> = c.force_control.iter().map(|f| (f.row, f.target)).collect();
            t.sort_by_key(|x| x.0);
            t.into_iter().map(|x| x.1)
        })
        .collect()
}

/// The rigid-contact dynamics under a torque τ: `M`, `h`, `J_c` and the solution of
/// `[M −J_cᵀ; J_c 0][q̈; f] = [Sᵀτ − h; −J̇_c q̇ − K_d J_c q̇]`.
pub struct Rigid {
    pub m: DMatrix<f64>,
    pub h: DVector<f64>,
    pub j_c: DMatrix<f64>,
    pub qdd: DVector<f64>,
    pub f: DVector<f64>,
}

/// [`Rigid`] for the controller's last step at `(q, v)`, under its torque.
pub fn rigid(
    model: &Model,
    ctrl: &Controller,
    configs: &[ContactConfig],
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Rigid {
    let (j_c, drift) = constraint_rows(model, ctrl, configs, q, v);
    rigid_with(
        model,
        j_c,
        &drift,
        q,
        v,
        &ctrl.output().tau,
        ctrl.settings().constraint_damping,
    )
}

/// [`Rigid`] for given rows `J_c`, drift and τ.
pub fn rigid_with(
    model: &Model,
    j_c: DMatrix<f64>,
    drift: &DVector<f64>,
    q: &DVector<f64>,
    v: &DVector<f64>,
    tau: &DVector<f64>,
    damping: f64,
) -> Rigid {
    let (nv, k) = (model.nv, j_c.nrows());
    let mut data = Data::new(model);
    let m = crba(model, &mut data, q).clone();
    let h = nonlinear_effects(model, &mut data, q, v).clone();
    let mut kkt = DMatrix::zeros(nv + k, nv + k);
    kkt.view_mut((0, 0), (nv, nv)).copy_from(&m);
    kkt.view_mut((0, nv), (nv, k))
        .copy_from(&(-j_c.transpose()));
    kkt.view_mut((nv, 0), (k, nv)).copy_from(&j_c);
    let mut rhs = DVector::zeros(nv + k);
    let mut st_tau = DVector::zeros(nv);
    st_tau.rows_mut(6, nv - 6).copy_from(tau);
    rhs.rows_mut(0, nv).copy_from(&(st_tau - &h));
    rhs.rows_mut(nv, k)
        .copy_from(&(-drift - &j_c * v * damping));
    let sol = kkt.lu().solve(&rhs).expect("J_c has full row rank");
    Rigid {
        qdd: sol.rows(0, nv).clone_owned(),
        f: sol.rows(nv, k).clone_owned(),
        m,
        h,
        j_c,
    }
}

/// The literal eq. (2), `τ = (N_sᵀSᵀ)⁺ N_sᵀ (M q̈₁ + h − J_fᵀ f_f*)`, `N_s = I − J_s⁺J_s`, with
/// the rows `supporting` of `J_c` in `J_s` and the others in `J_f` (forces `f_f_star`, in row
/// order), by nalgebra's SVD.
pub fn literal_tau(
    rigid: &Rigid,
    supporting: &[bool],
    f_f_star: &[f64],
    qdd_1: &DVector<f64>,
) -> DVector<f64> {
    let (nv, k) = (rigid.m.nrows(), rigid.j_c.nrows());
    let n = nv - 6;
    let sup: Vec<usize> = (0..k).filter(|&r| supporting[r]).collect();
    let frc: Vec<usize> = (0..k).filter(|&r| !supporting[r]).collect();
    assert_eq!(frc.len(), f_f_star.len());
    let j_s = rigid.j_c.select_rows(sup.iter());
    let j_f = rigid.j_c.select_rows(frc.iter());
    let b = &rigid.m * qdd_1 + &rigid.h - j_f.transpose() * DVector::from_column_slice(f_f_star);
    let n_s = DMatrix::identity(nv, nv) - pinv(&j_s) * &j_s;
    // (N_sᵀSᵀ)⁺ = (Z ZᵀSᵀ)⁺ = (ZᵀSᵀ)⁺ Zᵀ for an orthonormal basis Z of null(J_s) (N_s = Z Zᵀ),
    // and ZᵀSᵀ (r × n) has full row rank when the supporting rows hold the base (a z ≠ 0 in
    // null(J_s) with no joint part would have J_b z_b = 0): its pseudo-inverse is a plain
    // inverse. Z: the eigenvectors of the projector N_s of eigenvalue 1.
    let eig = n_s.clone().symmetric_eigen();
    let ones: Vec<usize> = (0..nv).filter(|&i| eig.eigenvalues[i] > 0.5).collect();
    for (i, &l) in eig.eigenvalues.iter().enumerate() {
        let off = if ones.contains(&i) { l - 1.0 } else { l };
        assert!(off.abs() < 1e-9, "N_s is not a projector (eigenvalue {l})");
    }
    let z = eig.eigenvectors.select_columns(ones.iter());
    let zt_st = z.transpose().columns(6, n).clone_owned();
    pinv(&zt_st) * z.transpose() * b
}

/// The pseudo-inverse `aᵀ(a aᵀ)⁻¹` of a matrix of full row rank (asserted by the Cholesky
/// factorisation). Not nalgebra's SVD, which is sometimes inaccurate on such matrices
/// (dimforge/nalgebra issues 1072 and 1172: on `N_sᵀSᵀ` at one state of the ramps test its
/// `U Σ Vᵀ` missed the matrix by 8e-7, which first made this test fail with a correct τ).
pub fn pinv(a: &DMatrix<f64>) -> DMatrix<f64> {
    let gram = a * a.transpose();
    let chol = gram.cholesky().expect("a matrix of full row rank");
    a.transpose() * chol.inverse()
}

/// Relative difference `‖a − b‖∞ / max(‖b‖∞, 1)`.
pub fn rel(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).amax() / b.amax().max(1.0)
}

/// The worst errors of the checks, for the test to print.
#[derive(Clone, Copy, Debug, Default)]
pub struct Worst {
    /// `|f_f − f_f*|`, N.
    pub f_f: f64,
    /// The supporting forces against the controller's prediction (relative).
    pub f_s: f64,
    /// `q̈` against `q̈₁` (relative).
    pub qdd: f64,
    /// τ against the literal eq. (2) (relative).
    pub tau: f64,
}

impl Worst {
    /// Asserts the controller's last step is exact under rigid contacts (to `TOL`): `q̈ = q̈₁`,
    /// the force-controlled rows get `f_f*` (the controller's, and `expected` when given: the
    /// reference the test computed), the supporting rows get the forces the controller
    /// predicts, and (with `literal`) τ is the literal eq. (2) of the reported layout.
    pub fn check(
        &mut self,
        what: &str,
        rigid: &Rigid,
        out: &ControlOutput,
        expected: Option<&[f64]>,
        literal: bool,
    ) {
        let qdd = rel(&rigid.qdd, &out.qdd);
        assert!(qdd < TOL, "{what}: q̈ ≠ q̈₁ ({qdd:e})");
        self.qdd = self.qdd.max(qdd);
        if let Some(x) = expected {
            assert_eq!(x.len(), out.f_f_star.len(), "{what}: force rows");
            for (a, b) in out.f_f_star.iter().zip(x) {
                assert!(
                    (a - b).abs() < TOL,
                    "{what}: f_f* = {a}, the reference is {b}"
                );
            }
        }
        let scale = rigid.f.amax().max(1.0);
        let mut fi = 0;
        for (r, info) in out.rows.iter().enumerate() {
            if info.supporting {
                let e = (rigid.f[r] - info.force).abs() / scale;
                assert!(e < TOL, "{what}: f_s prediction off by {e:e} on row {r}");
                self.f_s = self.f_s.max(e);
            } else {
                let e = (rigid.f[r] - out.f_f_star[fi]).abs();
                assert!(
                    e < TOL,
                    "{what}: f_f = {} ≠ f_f* = {} ({e:e})",
                    rigid.f[r],
                    out.f_f_star[fi]
                );
                self.f_f = self.f_f.max(e);
                fi += 1;
            }
        }
        assert_eq!(fi, out.f_f_star.len());
        if literal {
            let sup: Vec<bool> = out.rows.iter().map(|r| r.supporting).collect();
            let tau_ref = literal_tau(rigid, &sup, &out.f_f_star, &out.qdd);
            let e = rel(&out.tau, &tau_ref);
            assert!(
                e < TOL,
                "{what}: τ differs from the literal eq. (2) by {e:e}"
            );
            self.tau = self.tau.max(e);
        }
    }

    /// Prints the worst errors.
    pub fn print(&self, what: &str) {
        eprintln!(
            "{what}: worst |f_f − f_f*| = {:e} N, f_s = {:e}, q̈ = {:e}, τ vs literal eq. (2) = {:e}",
            self.f_f, self.f_s, self.qdd, self.tau
        );
    }
}

/// The tolerance of every exactness check (relative, or N for `f_f`).
pub const TOL: f64 = 1e-8;

/// A minimum-jerk ramp from `from` at `t0` to `to` at `t0 + d` (the docs' `s = 10τ³ − 15τ⁴ +
/// 6τ⁵`): value, velocity, acceleration at `t`.
pub fn min_jerk(from: f64, to: f64, t0: f64, d: f64, t: f64) -> [f64; 3] {
    let s = ((t - t0) / d).clamp(0.0, 1.0);
    let h = to - from;
    [
        from + h * (10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5)),
        h * (30.0 * s.powi(2) - 60.0 * s.powi(3) + 30.0 * s.powi(4)) / d,
        h * (60.0 * s - 180.0 * s.powi(2) + 120.0 * s.powi(3)) / (d * d),
    ]
}

/// The retargeted ramp of `service/src/trajectory.rs`'s documentation: from `(x0, v0, a0)` at
/// `t0` to `x1` at rest at `t0 + d`; its value at `t`.
pub fn quintic(x0: f64, v0: f64, a0: f64, x1: f64, t0: f64, d: f64, t: f64) -> f64 {
    let h = x1 - x0;
    let c3 = (20.0 * h - 12.0 * v0 * d - 3.0 * a0 * d * d) / (2.0 * d.powi(3));
    let c4 = (-30.0 * h + 16.0 * v0 * d + 3.0 * a0 * d * d) / (2.0 * d.powi(4));
    let c5 = (12.0 * h - 6.0 * v0 * d - a0 * d * d) / (2.0 * d.powi(5));
    let s = (t - t0).clamp(0.0, d);
    x0 + v0 * s + 0.5 * a0 * s * s + c3 * s.powi(3) + c4 * s.powi(4) + c5 * s.powi(5)
}
