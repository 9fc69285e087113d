//! Contact limits as linear inequalities on a contact's rows, and the margins of a wrench.
//!
//! A contact's wrench on the robot `(f, m)` (world axes, moment about the contact point) is
//! feasible when, with `n` the contact normal, `t₁, t₂` tangents, `(e_x, e_y, e_z)` the contact
//! frame's axes and the sole a convex polygon `{p : aᵢ·p ≤ bᵢ}` of the frame's x-y plane:
//!
//! ```text
//! friction pyramid (F faces, inscribed):  μ cos(π/F) (n·f) − (cos θₖ t₁ + sin θₖ t₂)·f ≥ 0,  θₖ = 2πk/F
//! minimum normal force:                    n·f ≥ f_min
//! centre of pressure in the sole:          bᵢ (e_z·f) + aᵢₓ (e_y·m) − aᵢᵧ (e_x·m) ≥ 0
//! ```
//!
//! (the last is `aᵢ·p ≤ bᵢ` times `e_z·f > 0`, with the CoP `p = (−e_y·m, e_x·m)/(e_z·f)`).
//! Every row is linear in the wrench, so in the contact's rows (`f = Dᵀ r_f`, `m = Dᵀ r_m` with
//! `D` the row directions), hence in the free part `y` of eq. (2) (`law.rs`). Rows are scaled to
//! a unit coefficient vector, so a violation reads in newtons (N·m for the CoP rows per metre).

use nalgebra::{Matrix3, Vector3};
use pfc_proto::config::{ContactKind, ContactLimits};

use crate::error::ControlError;

/// Most faces of a friction pyramid.
pub const MAX_FACES: usize = 16;
/// Most edges of a sole polygon.
pub const MAX_SOLE_EDGES: usize = 8;
/// Most inequality rows of one contact.
pub const MAX_CONTACT_ROWS: usize = MAX_FACES + 1 + MAX_SOLE_EDGES;

/// A contact's limits, checked and compiled (no allocation, `Copy`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrenchLimits {
    /// Friction coefficient.
    pub mu: f64,
    /// Faces of the pyramid.
    pub faces: usize,
    /// Smallest normal force, N.
    pub min_normal: f64,
    /// Sole edges `[a_x, a_y, b]` (unit outward `a`): the CoP `p` must have `a·p ≤ b`.
    pub edges: [[f64; 3]; MAX_SOLE_EDGES],
    /// Number of sole edges (0: no sole).
    pub n_edges: usize,
    /// The configured normal (world, unit), else the frame's z axis.
    pub normal: Option<Vector3<f64>>,
}

/// One inequality `wf·f + wm·m ≥ e` on a contact's world wrench.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WrenchRow {
    /// Coefficients of the force.
    pub wf: Vector3<f64>,
    /// Coefficients of the moment.
    pub wm: Vector3<f64>,
    /// Bound.
    pub e: f64,
}

/// How close a contact's wrench is to its limits.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Margins {
    /// Normal force, N.
    pub normal: f64,
    /// `μ f_n − ‖f_t‖` (the exact cone, not the pyramid), N.
    pub friction: f64,
    /// Distance of the centre of pressure from the nearest sole edge, m (negative outside);
    /// `None` without a sole or when the normal force is not positive.
    pub cop: Option<f64>,
}

impl WrenchLimits {
    /// Checks and compiles a contact's limits. `normal` is the contact's configured normal.
    pub fn from_config(
        name: &str,
        kind: ContactKind,
        cfg: &ContactLimits,
        normal: Option<[f64; 3]>,
    ) -> Result<Self, ControlError> {
        let invalid = |why: String| ControlError::Invalid {
            what: format!("limits of contact '{name}'"),
            why,
        };
        if !(cfg.friction.is_finite() && cfg.friction >= 0.0) {
            return Err(invalid(format!(
                "friction {} must be finite and not negative",
                cfg.friction
            )));
        }
        if !(3..=MAX_FACES).contains(&cfg.friction_faces) {
            return Err(invalid(format!(
                "friction_faces {} must be 3 to {MAX_FACES}",
                cfg.friction_faces
            )));
        }
        if !(cfg.min_normal_force.is_finite() && cfg.min_normal_force >= 0.0) {
            return Err(invalid(format!(
                "min_normal_force {} must be finite and not negative",
                cfg.min_normal_force
            )));
        }
        let mut edges = [[0.0; 3]; MAX_SOLE_EDGES];
        let mut n_edges = 0;
        if let Some(sole) = &cfg.sole {
            if kind != ContactKind::Surface {
                return Err(invalid("a sole needs a surface contact (6 rows)".into()));
            }
            let v = sole.vertices();
            if !(3..=MAX_SOLE_EDGES).contains(&v.len()) {
                return Err(invalid(format!(
                    "the sole has {} vertices, 3 to {MAX_SOLE_EDGES} expected",
                    v.len()
                )));
            }
            if !v.iter().flatten().all(|x| x.is_finite()) {
                return Err(ControlError::NonFinite(format!(
                    "the sole of contact '{name}'"
                )));
            }
            let area: f64 = (0..v.len())
                .map(|i| {
                    let (p, q) = (v[i], v[(i + 1) % v.len()]);
                    p[0] * q[1] - q[0] * p[1]
                })
                .sum::<f64>()
                / 2.0;
            if area.abs() < 1e-8 {
                return Err(invalid("the sole has no area".into()));
            }
            let sign = area.signum();
            for i in 0..v.len() {
                let (p, q) = (v[i], v[(i + 1) % v.len()]);
                let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
                let len = dx.hypot(dy);
                if len < 1e-9 {
                    return Err(invalid("the sole has a repeated vertex".into()));
                }
                // Outward normal of a counter-clockwise edge: (dy, −dx).
                let (ax, ay) = (sign * dy / len, -sign * dx / len);
                let b = ax * p[0] + ay * p[1];
                if v.iter().any(|w| ax * w[0] + ay * w[1] > b + 1e-9) {
                    return Err(invalid("the sole polygon is not convex".into()));
                }
                edges[i] = [ax, ay, b];
            }
            n_edges = v.len();
        }
        let normal = match normal {
            Some(n) => {
                let n = Vector3::from(n);
                (n.norm() > 1e-9).then(|| n.normalize())
            }
            None => None,
        };
        Ok(Self {
            mu: cfg.friction,
            faces: cfg.friction_faces,
            min_normal: cfg.min_normal_force,
            edges,
            n_edges,
            normal,
        })
    }

    /// The contact normal (world) given the contact frame's rotation (world ← frame).
    pub fn normal(&self, frame: &Matrix3<f64>) -> Vector3<f64> {
        self.normal.unwrap_or_else(|| frame.column(2).into_owned())
    }

    /// Number of inequality rows.
    pub fn nrows(&self) -> usize {
        self.faces + 1 + self.n_edges
    }

    /// The inequality rows into `out` (at least [`WrenchLimits::nrows`] long), each scaled to a unit
    /// coefficient vector; `frame` is the contact frame's rotation (world ← frame). Returns
    /// the number of rows.
    pub fn rows(&self, frame: &Matrix3<f64>, out: &mut [WrenchRow]) -> usize {
        let n = self.normal(frame);
        let (t1, t2) = tangents(&n, frame);
        let mut k = 0;
        let half = std::f64::consts::PI / self.faces as f64;
        let mu = self.mu * half.cos();
        for face in 0..self.faces {
            let theta = 2.0 * half * face as f64;
            let dir = t1 * theta.cos() + t2 * theta.sin();
            out[k] = scaled(n * mu - dir, Vector3::zeros(), 0.0);
            k += 1;
        }
        out[k] = WrenchRow {
            wf: n,
            wm: Vector3::zeros(),
            e: self.min_normal,
        };
        k += 1;
        let (ex, ey, ez) = (
            frame.column(0).into_owned(),
            frame.column(1).into_owned(),
            frame.column(2).into_owned(),
        );
        for &[ax, ay, b] in &self.edges[..self.n_edges] {
            out[k] = scaled(ez * b, ey * ax - ex * ay, 0.0);
            k += 1;
        }
        k
    }

    /// The margins of a world wrench `(f, m)` (moment about the contact point).
    pub fn margins(&self, frame: &Matrix3<f64>, f: &Vector3<f64>, m: &Vector3<f64>) -> Margins {
        let n = self.normal(frame);
        let fn_ = n.dot(f);
        let ft = (f - n * fn_).norm();
        let mut cop = None;
        if self.n_edges > 0 {
            let (ex, ey, ez) = (frame.column(0), frame.column(1), frame.column(2));
            let fz = ez.dot(f);
            if fz > 0.0 {
                let p = [-ey.dot(m) / fz, ex.dot(m) / fz];
                cop = self.edges[..self.n_edges]
                    .iter()
                    .map(|&[ax, ay, b]| b - ax * p[0] - ay * p[1])
                    .reduce(f64::min);
            }
        }
        Margins {
            normal: fn_,
            friction: self.mu * fn_ - ft,
            cop,
        }
    }
}

fn scaled(wf: Vector3<f64>, wm: Vector3<f64>, e: f64) -> WrenchRow {
    let s = (wf.norm_squared() + wm.norm_squared()).sqrt();
    WrenchRow {
        wf: wf / s,
        wm: wm / s,
        e: e / s,
    }
}

/// Two unit tangents of `n`: the frame's x axis made orthogonal to `n` (or its y axis when x
/// is along `n`), and `n × t₁`.
fn tangents(n: &Vector3<f64>, frame: &Matrix3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let mut t = frame.column(0) - n * n.dot(&frame.column(0));
    if t.norm() < 1e-6 {
        t = frame.column(1) - n * n.dot(&frame.column(1));
    }
    let t1 = t.normalize();
    (t1, n.cross(&t1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use pfc_proto::config::{Sole, SolePolygon, SoleRectangle};

    fn foot() -> WrenchLimits {
        let cfg = ContactLimits {
            friction: 0.8,
            friction_faces: 4,
            min_normal_force: 2.0,
            sole: Some(Sole::Rectangle(SoleRectangle {
                x: [-0.07, 0.13],
                y: [-0.05, 0.05],
            })),
        };
        WrenchLimits::from_config("l_foot", ContactKind::Surface, &cfg, None).unwrap()
    }

    /// The wrench of four corner forces (fz each, plus a tangential force on each) about the
    /// sole origin, in a frame rotated by `r`.
    fn wrench(r: &Matrix3<f64>, corners: &[([f64; 2], [f64; 3])]) -> (Vector3<f64>, Vector3<f64>) {
        let mut f = Vector3::zeros();
        let mut m = Vector3::zeros();
        for (p, fl) in corners {
            let pw = r * Vector3::new(p[0], p[1], 0.0);
            let fw = r * Vector3::from(*fl);
            f += fw;
            m += pw.cross(&fw);
        }
        (f, m)
    }

    #[test]
    fn rows_and_margins_agree_on_corner_loads() {
        let l = foot();
        let r = *nalgebra::Rotation3::from_euler_angles(0.1, -0.2, 0.7).matrix();
        let mut rows = [WrenchRow::default(); MAX_CONTACT_ROWS];
        let k = l.rows(&r, &mut rows);
        assert_eq!(k, 4 + 1 + 4);
        let corners = [[-0.07, -0.05], [0.13, -0.05], [0.13, 0.05], [-0.07, 0.05]];
        // All corners loaded, small tangential forces: every row holds, CoP inside.
        let loads: Vec<_> = corners
            .iter()
            .zip([10.0, 20.0, 30.0, 40.0])
            .map(|(p, fz)| (*p, [0.1 * fz, -0.05 * fz, fz]))
            .collect();
        let (f, m) = wrench(&r, &loads);
        for row in &rows[..k] {
            assert!(row.wf.dot(&f) + row.wm.dot(&m) >= row.e, "{row:?}");
        }
        let mg = l.margins(&r, &f, &m);
        assert!((mg.normal - 100.0).abs() < 1e-9);
        // CoP: x = Σ x fz / Σ fz, y likewise.
        let px: f64 = (-0.07 * 10.0 + 0.13 * 20.0 + 0.13 * 30.0 - 0.07 * 40.0) / 100.0;
        let py = (-0.05 * 10.0 - 0.05 * 20.0 + 0.05 * 30.0 + 0.05 * 40.0) / 100.0;
        let expect = (px + 0.07).min(0.13 - px).min(py + 0.05).min(0.05 - py);
        assert!((mg.cop.unwrap() - expect).abs() < 1e-12, "{mg:?} {expect}");
        let ft = (0.1f64.powi(2) + 0.05f64.powi(2)).sqrt() * 100.0;
        assert!((mg.friction - (80.0 - ft)).abs() < 1e-9);
        // A corner pulling: the CoP leaves the sole, and the CoP rows read
        // (bᵢ − aᵢ·p)·f_z/‖(bᵢ, aᵢ)‖.
        let pull: Vec<_> = corners
            .iter()
            .zip([0.0, -30.0, 0.0, 40.0])
            .map(|(p, fz)| (*p, [0.0, 0.0, fz]))
            .collect();
        let (f, m) = wrench(&r, &pull);
        let mg = l.margins(&r, &f, &m);
        let fz = 10.0;
        let (px, py) = (
            (-0.13 * 30.0 - 0.07 * 40.0) / fz,
            (0.05 * 30.0 + 0.05 * 40.0) / fz,
        );
        let mut expect_rows = f64::INFINITY;
        let mut expect_cop = f64::INFINITY;
        for &[ax, ay, b] in &l.edges[..4] {
            let margin = b - ax * px - ay * py;
            expect_cop = expect_cop.min(margin);
            expect_rows = expect_rows.min(margin * fz / (b * b + 1.0).sqrt());
        }
        assert!(expect_cop < 0.0);
        assert!((mg.cop.unwrap() - expect_cop).abs() < 1e-12);
        let worst = rows[5..k]
            .iter()
            .map(|row| row.wf.dot(&f) + row.wm.dot(&m) - row.e)
            .fold(f64::INFINITY, f64::min);
        assert!(
            (worst - expect_rows).abs() < 1e-12,
            "{worst} vs {expect_rows}"
        );
        // A tangential force beyond the pyramid fails a friction row, within the cone or not.
        let (f, m) = wrench(&r, &[([0.0, 0.0], [60.0, 0.0, 100.0])]);
        let fr = rows[..4]
            .iter()
            .map(|row| row.wf.dot(&f) + row.wm.dot(&m) - row.e)
            .fold(f64::INFINITY, f64::min);
        assert!(fr < 0.0, "0.6 > 0.8/√2 must fail the pyramid");
        assert!(
            l.margins(&r, &f, &m).friction > 0.0,
            "but it is inside the cone"
        );
    }

    #[test]
    fn bad_limits_are_refused() {
        let ok = ContactLimits::default();
        let point = ContactKind::Point;
        let bad = |c: ContactLimits, kind| WrenchLimits::from_config("c", kind, &c, None).is_err();
        assert!(!bad(ok.clone(), point));
        assert!(bad(
            ContactLimits {
                friction: -0.1,
                ..ok.clone()
            },
            point
        ));
        assert!(bad(
            ContactLimits {
                friction: f64::NAN,
                ..ok.clone()
            },
            point
        ));
        assert!(bad(
            ContactLimits {
                friction_faces: 2,
                ..ok.clone()
            },
            point
        ));
        assert!(bad(
            ContactLimits {
                min_normal_force: -1.0,
                ..ok.clone()
            },
            point
        ));
    }

    #[test]
    fn bad_soles_are_refused() {
        let ok = ContactLimits::default();
        let point = ContactKind::Point;
        let surface = ContactKind::Surface;
        let bad = |c: ContactLimits, kind| WrenchLimits::from_config("c", kind, &c, None).is_err();
        let rect = Some(Sole::Rectangle(SoleRectangle {
            x: [0.0, 0.1],
            y: [0.0, 0.1],
        }));
        assert!(bad(
            ContactLimits {
                sole: rect.clone(),
                ..ok.clone()
            },
            point
        ));
        assert!(!bad(
            ContactLimits {
                sole: rect,
                ..ok.clone()
            },
            surface
        ));
        let poly = |p: Vec<[f64; 2]>| Some(Sole::Polygon(SolePolygon { polygon: p }));
        let nonconvex = poly(vec![[0.0, 0.0], [1.0, 0.0], [0.2, 0.2], [0.0, 1.0]]);
        assert!(bad(
            ContactLimits {
                sole: nonconvex,
                ..ok.clone()
            },
            surface
        ));
        let flat = poly(vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]);
        assert!(bad(
            ContactLimits {
                sole: flat,
                ..ok.clone()
            },
            surface
        ));
        let clockwise = poly(vec![[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]);
        let l = WrenchLimits::from_config(
            "c",
            surface,
            &ContactLimits {
                sole: clockwise,
                ..ok
            },
            None,
        )
        .unwrap();
        // Either orientation gives outward normals: the centre is inside.
        for e in &l.edges[..4] {
            assert!(e[0] * 0.5 + e[1] * 0.5 < e[2]);
        }
    }
}
