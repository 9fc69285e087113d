//! The Goldfarb–Idnani solver (`pfc_service::ActiveSetQp`) against independent references:
//! - PyPI's `quadprog` (Turlach's Fortran Goldfarb–Idnani) on 160 committed problems
//!   (`scripts/qp/make_fixtures.py` → `tests/fixtures/qp_quadprog.json`): random, ill-conditioned,
//!   degenerate (many constraints through one point, repeated and parallel rows), box and
//!   infeasible ones;
//! - a brute-force enumeration of every active set (each subset's equality-constrained KKT system
//!   solved by LU, kept if primal and dual feasible) on every fixture small enough and on random
//!   small problems;
//! - the KKT conditions themselves (stationarity, primal and dual feasibility, complementarity);
//! - warm starts from the optimal set, from random sets and from stale sets give the same optimum.

use nalgebra::{DMatrix, DVector};
use pfc_service::{ActiveSetQp, QpProblem, QpStatus};
use pfc_tests::rng::SplitMix64 as Rng;
use serde::Deserialize;

#[derive(Deserialize)]
struct Fixtures {
    cases: Vec<Case>,
}

#[derive(Deserialize)]
struct Reference {
    x: Vec<f64>,
    objective: f64,
}

#[derive(Deserialize)]
struct Case {
    name: String,
    n: usize,
    m: usize,
    h: Vec<f64>,
    g: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
    feasible: bool,
    quadprog: Option<Reference>,
}

impl Case {
    fn problem(&self) -> QpProblem<'_> {
        QpProblem {
            n: self.n,
            h: &self.h,
            g: &self.g,
            c: &self.c,
            d: &self.d,
        }
    }
}

fn fixtures() -> Vec<Case> {
    let text = include_str!("fixtures/qp_quadprog.json");
    let f: Fixtures = serde_json::from_str(text).expect("fixture JSON");
    assert_eq!(f.cases.len(), 160);
    f.cases
}

fn objective(p: &QpProblem, x: &[f64]) -> f64 {
    let n = p.n;
    let h = DMatrix::from_column_slice(n, n, &p.h[..n * n]);
    let x = DVector::from_column_slice(x);
    0.5 * x.dot(&(&h * &x)) + DVector::from_column_slice(&p.g[..n]).dot(&x)
}

fn row<'a>(p: &'a QpProblem, i: usize) -> &'a [f64] {
    &p.c[i * p.n..(i + 1) * p.n]
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A scale for tolerances: the largest magnitude in the data and the solution.
fn scale(p: &QpProblem, x: &[f64]) -> f64 {
    let m = |s: &[f64]| s.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    1.0f64
        .max(m(p.h))
        .max(m(p.g))
        .max(m(p.d))
        .max(m(x) * m(p.c))
}

/// The worst errors a test met, each relative to its scale, for the test to print.
#[derive(Debug, Default)]
struct Worst {
    /// A negative multiplier, the slack of an active constraint, the stationarity residual,
    /// the violation of a constraint (relative to [`scale`]).
    kkt: [f64; 4],
    /// `x` against the reference (relative to its largest entry, at least 1).
    x: f64,
    /// The objective against quadprog's (relative to 1 + |f|).
    objective: f64,
}

impl Worst {
    fn kkt(&mut self, k: [f64; 4]) {
        for (w, e) in self.kkt.iter_mut().zip(k) {
            *w = w.max(e);
        }
    }
}

/// Checks the KKT conditions of the solver's answer, with its own active set and multipliers;
/// returns the worst relative errors (as [`Worst::kkt`]).
fn check_kkt(p: &QpProblem, qp: &ActiveSetQp, what: &str) -> [f64; 4] {
    let n = p.n;
    let x = qp.x();
    let s = scale(p, x);
    let h = DMatrix::from_column_slice(n, n, &p.h[..n * n]);
    let xv = DVector::from_column_slice(x);
    // Stationarity: H x + g = Σ u_i c_i over the active set.
    let mut grad = &h * &xv + DVector::from_column_slice(&p.g[..n]);
    let mut worst = [0.0f64; 4];
    for (&i, &u) in qp.active_set().iter().zip(qp.multipliers()) {
        assert!(u >= -1e-10 * s, "{what}: negative multiplier {u} on {i}");
        worst[0] = worst[0].max(-u / s);
        for k in 0..n {
            grad[k] -= u * row(p, i)[k];
        }
        let slack = dot(row(p, i), x) - p.d[i];
        assert!(
            slack.abs() <= 1e-9 * s,
            "{what}: active constraint {i} has slack {slack}"
        );
        worst[1] = worst[1].max(slack.abs() / s);
    }
    let umax = qp.multipliers().iter().fold(1.0f64, |a, u| a.max(u.abs()));
    assert!(
        grad.amax() <= 1e-9 * s * umax,
        "{what}: stationarity residual {}",
        grad.amax()
    );
    worst[2] = grad.amax() / (s * umax);
    for i in 0..p.m() {
        let slack = dot(row(p, i), x) - p.d[i];
        assert!(
            slack >= -1e-9 * s,
            "{what}: constraint {i} violated by {slack}"
        );
        worst[3] = worst[3].max(-slack / s);
    }
    worst
}

/// The optimum by enumeration of every subset of at most n constraints: the equality-
/// constrained KKT system of each subset, kept if primal and dual feasible. None if infeasible.
fn brute_force(p: &QpProblem) -> Option<Vec<f64>> {
    let mut best: Option<(f64, Vec<f64>)> = None;
    let mut subset = Vec::new();
    fn rec(
        p: &QpProblem,
        start: usize,
        subset: &mut Vec<usize>,
        best: &mut Option<(f64, Vec<f64>)>,
    ) {
        let (n, m) = (p.n, p.m());
        if let Some(x) = kkt_point(p, subset) {
            let f = objective(p, &x);
            if best.as_ref().is_none_or(|(b, _)| f < *b) {
                *best = Some((f, x));
            }
        }
        if subset.len() == n {
            return;
        }
        for i in start..m {
            subset.push(i);
            rec(p, i + 1, subset, best);
            subset.pop();
        }
    }
    rec(p, 0, &mut subset, &mut best);
    best.map(|(_, x)| x)
}

fn kkt_point(p: &QpProblem, set: &[usize]) -> Option<Vec<f64>> {
    let (n, q) = (p.n, set.len());
    let mut k = DMatrix::zeros(n + q, n + q);
    let mut rhs = DVector::zeros(n + q);
    for i in 0..n {
        for j in 0..n {
            k[(i, j)] = p.h[i + j * n];
        }
        rhs[i] = -p.g[i];
    }
    for (a, &ci) in set.iter().enumerate() {
        for j in 0..n {
            k[(n + a, j)] = row(p, ci)[j];
            k[(j, n + a)] = -row(p, ci)[j];
        }
        rhs[n + a] = p.d[ci];
    }
    // Independent normals only (a dependent subset's point is found by a smaller subset).
    if q > 0 {
        let cs = DMatrix::from_fn(q, n, |a, j| row(p, set[a])[j]);
        let sv = cs.singular_values();
        if sv.min() <= 1e-9 * sv.max() {
            return None;
        }
    }
    let sol = k.lu().solve(&rhs)?;
    let x: Vec<f64> = sol.rows(0, n).iter().copied().collect();
    let s = scale(p, &x);
    if sol.rows(n, q).iter().any(|&u| u < -1e-9 * s) {
        return None;
    }
    if (0..p.m()).any(|i| dot(row(p, i), &x) - p.d[i] < -1e-9 * s) {
        return None;
    }
    Some(x)
}

fn subsets_up_to(m: usize, n: usize) -> f64 {
    let mut total = 0.0;
    let mut c = 1.0;
    for k in 0..=n.min(m) {
        total += c;
        c = c * (m - k) as f64 / (k + 1) as f64;
    }
    total
}

/// `max |a − b| / max(1, ‖b‖∞)`.
fn distance(a: &[f64], b: &[f64]) -> f64 {
    let s = b.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0, |m, (x, y)| m.max((x - y).abs() / s))
}

/// Whether `a` is within `tol` of `b` ([`distance`]), recording the distance in `worst`.
fn close(a: &[f64], b: &[f64], tol: f64, worst: &mut f64) -> bool {
    let d = distance(a, b);
    *worst = worst.max(d);
    d <= tol
}

#[test]
fn matches_quadprog_and_the_kkt_conditions() {
    let mut qp = ActiveSetQp::new(10, 40);
    let mut worst = Worst::default();
    let mut against_quadprog = 0;
    for case in fixtures() {
        let p = case.problem();
        let report = qp.solve(&p, &[]).unwrap();
        if !case.feasible {
            assert_eq!(report.status, QpStatus::Infeasible, "{}", case.name);
            continue;
        }
        assert_eq!(report.status, QpStatus::Optimal, "{}", case.name);
        worst.kkt(check_kkt(&p, &qp, &case.name));
        if let Some(r) = &case.quadprog {
            assert!(
                close(qp.x(), &r.x, 1e-9, &mut worst.x),
                "{}: x {:?} vs quadprog {:?}",
                case.name,
                qp.x(),
                r.x
            );
            let f = objective(&p, qp.x());
            let e = (f - r.objective).abs() / (1.0 + r.objective.abs());
            worst.objective = worst.objective.max(e);
            assert!(e <= 1e-8, "{}: objective {f} vs {}", case.name, r.objective);
            against_quadprog += 1;
        }
    }
    assert_eq!(against_quadprog, 147);
    eprintln!("against quadprog (x, objective) and KKT: worst {worst:?}");
}

#[test]
fn matches_brute_force_enumeration_on_the_fixtures() {
    let mut qp = ActiveSetQp::new(10, 40);
    let mut worst = 0.0;
    let mut checked = 0;
    for case in fixtures() {
        if subsets_up_to(case.m, case.n) > 3e4 {
            continue;
        }
        let p = case.problem();
        let report = qp.solve(&p, &[]).unwrap();
        match brute_force(&p) {
            None => {
                assert!(!case.feasible, "{}", case.name);
                assert_eq!(report.status, QpStatus::Infeasible, "{}", case.name);
            }
            Some(x) => {
                assert_eq!(report.status, QpStatus::Optimal, "{}", case.name);
                assert!(
                    close(qp.x(), &x, 1e-9, &mut worst),
                    "{}: {:?} vs {:?}",
                    case.name,
                    qp.x(),
                    x
                );
            }
        }
        checked += 1;
    }
    assert!(checked >= 80, "only {checked} fixtures small enough");
    eprintln!("{checked} fixtures against the enumeration: worst |x − x_bf| {worst:e}");
}

/// A random strictly convex problem with n variables and m constraints, feasible around a
/// random point (about a third of the constraints tight there).
fn random_problem(rng: &mut Rng, n: usize, m: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let a = DMatrix::from_fn(n, n, |_, _| rng.symmetric());
    let h = &a * a.transpose() + DMatrix::identity(n, n) * 0.05;
    let g: Vec<f64> = (0..n).map(|_| 4.0 * rng.symmetric()).collect();
    let c: Vec<f64> = (0..m * n).map(|_| rng.symmetric()).collect();
    let xf: Vec<f64> = (0..n).map(|_| rng.symmetric()).collect();
    let d: Vec<f64> = (0..m)
        .map(|i| {
            let slack = if rng.symmetric() < -0.3 {
                0.0
            } else {
                0.5 * (rng.symmetric() + 1.0)
            };
            dot(&c[i * n..(i + 1) * n], &xf) - slack
        })
        .collect();
    (h.as_slice().to_vec(), g, c, d)
}

#[test]
fn matches_brute_force_on_random_small_problems() {
    let mut rng = Rng(7);
    let mut qp = ActiveSetQp::new(6, 12);
    let mut worst = Worst::default();
    let mut active_total = 0;
    for trial in 0..400 {
        let n = 1 + (trial % 6);
        let m = (trial * 7) % 13;
        let (h, g, c, d) = random_problem(&mut rng, n, m);
        let p = QpProblem {
            n,
            h: &h,
            g: &g,
            c: &c,
            d: &d,
        };
        let report = qp.solve(&p, &[]).unwrap();
        assert_eq!(report.status, QpStatus::Optimal, "trial {trial}");
        worst.kkt(check_kkt(&p, &qp, &format!("trial {trial}")));
        let x = brute_force(&p).expect("feasible by construction");
        assert!(
            close(qp.x(), &x, 1e-11, &mut worst.x),
            "trial {trial}: {:?} vs {x:?}",
            qp.x()
        );
        active_total += report.active;
    }
    // The test is not vacuous: constraints are active at many optima.
    assert!(active_total > 300, "{active_total}");
    eprintln!(
        "400 random problems: worst |x − x_bf| {:e}, KKT {:?}",
        worst.x, worst.kkt
    );
}

#[test]
fn warm_starts_give_the_same_optimum() {
    let mut rng = Rng(11);
    let mut qp = ActiveSetQp::new(10, 40);
    let mut cold_iterations = 0;
    let mut warm_iterations = 0;
    let (mut from_optimal, mut from_random, mut from_stale) = (0.0, 0.0, 0.0);
    // The optimal set of the previous fixture: a stale warm start.
    let mut previous: Vec<usize> = Vec::new();
    let mut kkt = Worst::default();
    for case in fixtures().iter().filter(|c| c.feasible) {
        let p = case.problem();
        let cold = qp.solve(&p, &[]).unwrap();
        assert_eq!(cold.status, QpStatus::Optimal, "{}", case.name);
        let x: Vec<f64> = qp.x().to_vec();
        let optimal_set: Vec<usize> = qp.active_set().to_vec();
        cold_iterations += cold.iterations;
        // From the optimal set: the same x, no constraint added or dropped beyond it.
        let warm = qp.solve(&p, &optimal_set).unwrap();
        assert_eq!(warm.status, QpStatus::Optimal);
        assert!(
            close(qp.x(), &x, 1e-9, &mut from_optimal),
            "{} (warm from optimal)",
            case.name
        );
        assert_eq!(warm.warm, optimal_set.len(), "{}", case.name);
        warm_iterations += warm.iterations - warm.warm;
        kkt.kkt(check_kkt(&p, &qp, &case.name));
        // From a random set (some constraints wrongly active, some indices out of range).
        let random: Vec<usize> = (0..case.n)
            .map(|_| ((rng.symmetric() + 1.0) * 0.5 * (case.m + 3) as f64) as usize)
            .collect();
        let r = qp.solve(&p, &random).unwrap();
        assert_eq!(r.status, QpStatus::Optimal, "{}", case.name);
        assert!(
            close(qp.x(), &x, 1e-9, &mut from_random),
            "{} (warm from {random:?})",
            case.name
        );
        kkt.kkt(check_kkt(&p, &qp, &case.name));
        // From the previous problem's optimal set.
        let r = qp.solve(&p, &previous).unwrap();
        assert_eq!(r.status, QpStatus::Optimal, "{}", case.name);
        assert!(
            close(qp.x(), &x, 1e-9, &mut from_stale),
            "{} (warm from {previous:?})",
            case.name
        );
        kkt.kkt(check_kkt(&p, &qp, &case.name));
        previous = optimal_set;
    }
    assert_eq!(
        warm_iterations, 0,
        "a warm start from the optimal set needs no iteration"
    );
    assert!(cold_iterations > 200);
    eprintln!(
        "warm starts: worst |x − x_cold| from the optimal set {from_optimal:e}, from random sets \
         {from_random:e}, from the previous problem's set {from_stale:e}; KKT {:?}",
        kkt.kkt
    );
}

#[test]
fn infeasible_problems_are_reported() {
    let mut qp = ActiveSetQp::new(3, 4);
    // x₀ ≥ 1 and −x₀ ≥ 0.
    let h = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let c = [1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let d = [1.0, 0.0, -5.0];
    let p = QpProblem {
        n: 3,
        h: &h,
        g: &[0.0; 3],
        c: &c,
        d: &d,
    };
    assert_eq!(qp.solve(&p, &[]).unwrap().status, QpStatus::Infeasible);
    assert_eq!(qp.solve(&p, &[0, 1]).unwrap().status, QpStatus::Infeasible);
    // A constant constraint (zero row) that fails: 0 ≥ 1.
    let c0 = [0.0; 3];
    let p0 = QpProblem {
        n: 3,
        h: &h,
        g: &[1.0; 3],
        c: &c0,
        d: &[1.0],
    };
    assert_eq!(qp.solve(&p0, &[]).unwrap().status, QpStatus::Infeasible);
}

#[test]
fn bad_input_is_an_error() {
    let mut qp = ActiveSetQp::new(2, 2);
    let p = QpProblem {
        n: 3,
        h: &[1.0; 9],
        g: &[0.0; 3],
        c: &[],
        d: &[],
    };
    assert!(qp.solve(&p, &[]).is_err());
    let p = QpProblem {
        n: 2,
        h: &[1.0, 0.0, 0.0, -1.0],
        g: &[0.0; 2],
        c: &[],
        d: &[],
    };
    assert!(matches!(
        qp.solve(&p, &[]),
        Err(pfc_service::QpError::NotPositiveDefinite { .. })
    ));
    let p = QpProblem {
        n: 2,
        h: &[1.0, 0.0, 0.0, 1.0],
        g: &[f64::NAN, 0.0],
        c: &[],
        d: &[],
    };
    assert!(matches!(
        qp.solve(&p, &[]),
        Err(pfc_service::QpError::NonFinite)
    ));
}
