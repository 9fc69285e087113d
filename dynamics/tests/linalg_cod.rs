//! The complete orthogonal decomposition ([`Cod`]) against nalgebra's SVD (Golub–Kahan, an
//! independent algorithm) truncated by the same [`Tolerance`] rule, on the controller's shapes:
//! same rank, same minimum-norm solutions, a complete orthonormal null space; and no allocation
//! after construction.
//!
//! A counting global allocator (per thread, so the test harness's other threads do not count)
//! wraps the system one; every input is built before counting starts.

use nalgebra::{DMatrix, DVector, Matrix3x4, SMatrix};
use pfc_dynamics::linalg::{Cod, LinalgError, Tolerance};
use pfc_tests::alloc::{allocations_in, CountingAllocator};
use pfc_tests::rng::SplitMix64 as Rng;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Random test matrices, entries uniform in `[−1, 1)`, drawn from the shared generator.
trait RandomMatrices {
    /// `m×n`.
    fn matrix(&mut self, m: usize, n: usize) -> DMatrix<f64>;

    /// `m×k` with orthonormal columns (`k ≤ m`).
    fn orthonormal(&mut self, m: usize, k: usize) -> DMatrix<f64> {
        self.matrix(m, k).qr().q().columns(0, k).clone_owned()
    }

    /// `m×n` of rank `r` (a product of random `m×r` and `r×n` factors).
    fn of_rank(&mut self, m: usize, n: usize, r: usize) -> DMatrix<f64> {
        if r == 0 {
            return DMatrix::zeros(m, n);
        }
        self.matrix(m, r) * self.matrix(r, n)
    }
}

impl RandomMatrices for Rng {
    fn matrix(&mut self, m: usize, n: usize) -> DMatrix<f64> {
        DMatrix::from_fn(m, n, |_, _| self.symmetric())
    }
}

/// The reference SVD, from nalgebra's symmetric eigensolver (Householder tridiagonalisation and
/// implicit QR: an algorithm independent of the COD's Householder QR with column pivoting) on the
/// Jordan–Wielandt matrix
///
/// ```text
/// H = [0  A; Aᵀ 0]   ((m+n)×(m+n)),   H [uᵢ; ±vᵢ] = ±σᵢ [uᵢ; ±vᵢ],
/// ```
///
/// whose `min(m, n)` largest eigenvalues are the singular values of `A`, with the eigenvectors
/// `[uᵢ; vᵢ]/√2`. Truncated by the rule of [`Tolerance`] (`σᵢ > max(rtol·σ_max, atol)` are kept),
/// the same rule `Cod` applies to `|R_kk|`. It allocates, which only the reference may.
///
/// Why not `nalgebra::SVD`: nalgebra 0.35's Golub–Kahan SVD is not backward stable once the
/// bidiagonal has (near-)zero diagonal entries, i.e. on every rank-deficient matrix and on a wide
/// one padded with zero rows: `‖U Σ Vᵀ − A‖` measured up to `O(‖A‖)` on random products of rank
/// 1 and 2 (2×20, 5×23, …), `1e-11` on a zero-padded 25×25 of rank 5 (dimforge/nalgebra#1172).
/// Through it the minimum-norm solve differed from the COD's by up to 4e-5 on such shapes, the
/// reference's error and not the COD's. The eigensolver is backward stable on the same inputs
/// (`‖Q Λ Qᵀ − H‖ ≤ 47ε·max|A|`, `‖QᵀQ − I‖ ≤ 26ε` over the rank-deficient test matrices), and
/// [`RefSvd::compute`] checks its own result before any comparison.
struct RefSvd {
    tolerance: Tolerance,
    /// The `min(m, n)` singular values, descending.
    s: DVector<f64>,
    /// `m×min(m, n)`: the left singular vectors, in the order of `s`.
    u: DMatrix<f64>,
    /// `n×min(m, n)`: the right singular vectors, in the order of `s`.
    v: DMatrix<f64>,
}

impl RefSvd {
    fn new() -> Self {
        Self {
            tolerance: Tolerance::DEFAULT,
            s: DVector::zeros(0),
            u: DMatrix::zeros(0, 0),
            v: DMatrix::zeros(0, 0),
        }
    }

    fn with_tolerance(mut self, tolerance: Tolerance) -> Self {
        self.tolerance = tolerance;
        self
    }

    fn set_tolerance(&mut self, tolerance: Tolerance) {
        self.tolerance = tolerance;
    }

    /// Decomposes `a` and checks the reference itself: `‖A − U_r Σ_r V_rᵀ‖_F ≤ 1e-13·‖A‖_F +
    /// 2·‖σ_{≥r}‖` (backward stability with a margin of about 100 at these sizes; the second
    /// term is what dropping `σ_{≥r}` leaves) and `‖V_rᵀV_r − I‖ ≤ 1e-13·n·κ_r`,
    /// `κ_r = σ₀/σ_{r−1}`: an eigenvector of `H` is accurate to `ε‖H‖/gap` in angle, and the gap
    /// between `σ_{r−1}` and the (dropped) values near zero is about `σ_{r−1}`, so `vᵢ` (and
    /// `uᵢ`) are orthonormal to about `κ_r·ε` — the order of the error of any backward-stable
    /// minimum-norm solve, `κ_r·ε·‖x‖`.
    fn compute(&mut self, a: &DMatrix<f64>) {
        let (m, n) = a.shape();
        let k = m.min(n);
        let mut h = DMatrix::zeros(m + n, m + n);
        h.view_mut((0, m), (m, n)).copy_from(a);
        h.view_mut((m, 0), (n, m)).copy_from(&a.transpose());
        let eig = h.symmetric_eigen();
        let mut order: Vec<usize> = (0..m + n).collect();
        order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
        // The k largest eigenvalues are σ₀ ≥ … ≥ σ_{k−1} ≥ 0; the exact zeros among them come
        // out at ±ε·σ₀.
        self.s = DVector::from_fn(k, |i, _| eig.eigenvalues[order[i]].max(0.0));
        let q = &eig.eigenvectors;
        let sqrt2 = std::f64::consts::SQRT_2;
        self.u = DMatrix::from_fn(m, k, |i, j| sqrt2 * q[(i, order[j])]);
        self.v = DMatrix::from_fn(n, k, |i, j| sqrt2 * q[(m + i, order[j])]);

        let r = self.rank();
        let rec = self.u.columns(0, r)
            * DMatrix::from_diagonal(&self.s.rows(0, r))
            * self.v.columns(0, r).transpose();
        let truncated = self.s.iter().skip(r).map(|x| x * x).sum::<f64>().sqrt();
        let err = (a - rec).norm();
        assert!(
            err <= 1e-13 * a.norm() + 2.0 * truncated,
            "{m}×{n}: the reference's ‖A − U_r Σ_r V_rᵀ‖ = {err:e}"
        );
        let vr = self.v.columns(0, r).clone_owned();
        let kappa = if r > 0 {
            self.s[0] / self.s[r - 1]
        } else {
            1.0
        };
        let orth = orthonormality_error(&vr);
        assert!(
            orth < 1e-13 * (n as f64).max(1.0) * kappa,
            "{m}×{n}: the reference's V_r is not orthonormal ({orth:e}, κ = {kappa:e})"
        );
    }

    fn singular_values(&self) -> &DVector<f64> {
        &self.s
    }

    fn rank(&self) -> usize {
        let Some(&s0) = self.s.as_slice().first() else {
            return 0;
        };
        let cut = self.tolerance.threshold(s0);
        self.s.iter().take_while(|&&s| s > cut).count()
    }

    /// An orthonormal basis of `null(A)`, `n×(n−r)`: the eigenvectors of `I − V_r V_rᵀ` of
    /// eigenvalue 1 (eigenvalues 0 and 1, a gap of 1, so they are accurate to rounding).
    fn null_space(&self) -> DMatrix<f64> {
        let (n, r) = (self.v.nrows(), self.rank());
        let vr = self.v.columns(0, r);
        let p = DMatrix::identity(n, n) - vr * vr.transpose();
        let eig = p.symmetric_eigen();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
        DMatrix::from_fn(n, n - r, |i, j| eig.eigenvectors[(i, order[j])])
    }

    fn row_space(&self) -> DMatrix<f64> {
        self.v.columns(0, self.rank()).clone_owned()
    }

    /// `A⁺ = V_r Σ_r⁻¹ U_rᵀ`.
    fn pinv(&self) -> DMatrix<f64> {
        let r = self.rank();
        let inv = DMatrix::from_diagonal(&self.s.rows(0, r).map(|s| 1.0 / s));
        self.v.columns(0, r) * inv * self.u.columns(0, r).transpose()
    }

    /// `x = V_r Σ_r⁻¹ U_rᵀ b`, without forming `A⁺`.
    fn solve_min_norm(&self, b: &DMatrix<f64>) -> DMatrix<f64> {
        let r = self.rank();
        let mut c = self.u.columns(0, r).transpose() * b;
        for (i, mut row) in c.row_iter_mut().enumerate() {
            row /= self.s[i];
        }
        self.v.columns(0, r) * c
    }
}

/// `A = Q₁ diag(s) Q₂ᵀ`, `m×n`, with `s.len() ≤ min(m, n)`.
fn with_spectrum(rng: &mut Rng, m: usize, n: usize, s: &[f64]) -> DMatrix<f64> {
    let k = s.len();
    let q1 = rng.orthonormal(m, k);
    let q2 = rng.orthonormal(n, k);
    q1 * DMatrix::from_diagonal(&DVector::from_column_slice(s)) * q2.transpose()
}

fn orthonormality_error(q: &DMatrix<f64>) -> f64 {
    (q.transpose() * q - DMatrix::identity(q.ncols(), q.ncols())).amax()
}

/// What one comparison measured, for the reports of the tests.
#[derive(Debug, Default, Clone, Copy)]
struct Errors {
    /// `‖x_cod − x_svd‖ / (κ·ε·(‖x_svd‖ + ‖b‖/σ₀))`, the worst column.
    solve: f64,
    /// `‖N_cod N_codᵀ − N_svd N_svdᵀ‖ / (κ·ε)`.
    projector: f64,
}

/// Decomposes `a` with both workspaces and checks that the COD matches the SVD: rank,
/// `solve_min_norm` (to `1e-12·κ`, relative), the null space (orthonormal, `A N ≈ 0`, the same
/// subspace, complementary to the row space). Returns the rank and the measured errors.
fn compare(cod: &mut Cod, svd: &mut RefSvd, a: &DMatrix<f64>, seed: u64) -> (usize, Errors) {
    let (m, n) = a.shape();
    let what = format!("{m}×{n}");
    svd.compute(a);
    cod.compute(a).unwrap();
    assert_eq!((cod.nrows(), cod.ncols()), (m, n));
    let r = svd.rank();
    assert_eq!(cod.rank(), r, "{what}: rank, |R_kk| = {}", cod.r_diagonal());
    let s = svd.singular_values().clone_owned();
    let kappa = if r > 0 { s[0] / s[r - 1] } else { 1.0 };
    let norm_a = a.norm().max(f64::MIN_POSITIVE);
    let truncated = s.iter().skip(r).map(|x| x * x).sum::<f64>().sqrt();

    // The rank-revealing diagonal: descending (to rounding), `rank` entries above the cut.
    let d = cod.r_diagonal().clone_owned();
    assert!(d.len() >= r && d.len() <= m.min(n));
    assert!(d.iter().take(r).all(|&x| x > cod.threshold()));
    for w in d.as_slice().windows(2) {
        assert!(
            w[1] <= w[0] * (1.0 + 1e-12),
            "{what}: |R_kk| not descending: {d}"
        );
    }
    let mut perm = cod.permutation().to_vec();
    perm.sort_unstable();
    assert!(perm.iter().copied().eq(0..m), "{what}: not a permutation");

    // Null space: orthonormal, A N = 0, the SVD's subspace, and [Q₁ Q₂] orthogonal.
    let nb = cod.null_space().clone_owned();
    assert_eq!(nb.shape(), (n, n - r));
    let tol_orth = 1e-13 * (n as f64).max(1.0);
    assert!(
        orthonormality_error(&nb) < tol_orth,
        "{what}: N not orthonormal"
    );
    assert!(
        (a * &nb).norm() <= 1e-13 * norm_a + 2.0 * truncated * (m as f64).sqrt(),
        "{what}: ‖A N‖ = {:e}",
        (a * &nb).norm()
    );
    let ns = svd.null_space();
    let proj_err = (&nb * nb.transpose() - &ns * ns.transpose()).amax();
    let row = cod.row_space().clone_owned();
    assert_eq!(row.shape(), (n, r));
    let mut full = DMatrix::zeros(n, n);
    full.columns_mut(0, r).copy_from(&row);
    full.columns_mut(r, n - r).copy_from(&nb);
    assert!(orthonormality_error(&full) < tol_orth, "{what}: [Q₁ Q₂]");
    let vr = svd.row_space();
    let proj_row = (&row * row.transpose() - &vr * vr.transpose()).amax();
    let mut n_into = DMatrix::zeros(n, n - r);
    cod.null_space_into(&mut n_into).unwrap();
    assert_eq!(n_into, nb);

    // Solves: several right-hand sides at once, consistent (b = A y) and not.
    let mut rng = Rng(seed);
    let mut b = rng.matrix(m, 3);
    let y = rng.matrix(n, 1);
    b.set_column(0, &(a * y).column(0));
    let mut xc = DMatrix::zeros(n, 3);
    cod.solve_min_norm(&b, &mut xc).unwrap();
    let xs = svd.solve_min_norm(&b);
    let mut solve_err = 0.0_f64;
    for k in 0..3 {
        let scale = xs.column(k).norm()
            + if r > 0 {
                b.column(k).norm() / s[0]
            } else {
                0.0
            };
        let diff = (xc.column(k) - xs.column(k)).norm();
        let rel = diff / (kappa * f64::EPSILON * scale.max(f64::MIN_POSITIVE));
        solve_err = solve_err.max(rel);
        assert!(
            diff <= 1e-12 * kappa * scale + 1e-300,
            "{what} (r = {r}, κ = {kappa:.1e}): ‖x_cod − x_svd‖ = {diff:e}, ‖x‖ = {:e}",
            xs.column(k).norm()
        );
    }
    // One column as a vector gives the same as in the block.
    let b1 = b.column(1).clone_owned();
    let mut x1 = DVector::zeros(n);
    cod.solve_min_norm(&b1, &mut x1).unwrap();
    assert_eq!(x1, xc.column(1));
    // The pseudo-inverse, formed.
    let mut pc = DMatrix::zeros(n, m);
    cod.pinv_into(&mut pc).unwrap();
    let ps = svd.pinv();
    let norm_p = ps.norm().max(f64::MIN_POSITIVE);
    assert!(
        (&pc - &ps).norm() <= 1e-12 * kappa * kappa * norm_p + 1e-300,
        "{what}: A⁺"
    );
    penrose(a, &pc, r, &s);

    let tol_proj = 1e-12 * kappa;
    assert!(
        proj_err <= tol_proj,
        "{what}: null-space projectors differ by {proj_err:e}"
    );
    assert!(
        proj_row <= tol_proj,
        "{what}: row-space projectors differ by {proj_row:e}"
    );
    (
        r,
        Errors {
            solve: solve_err,
            projector: proj_err.max(proj_row) / (kappa * f64::EPSILON),
        },
    )
}

/// The Penrose conditions of the COD's truncated pseudo-inverse `P` of `a` (of rank `r`, with
/// the reference's singular values `s`), which involve no reference: `A P A = A` up to the
/// dropped part, `P A P = P`, `A P` and `P A` symmetric. A backward-stable truncated
/// pseudo-inverse meets them to `c·κ_r·ε` with `c` of the order of the dimension: here
/// `1e-13·κ_r·(m+n)`, `κ_r = σ₀/σ_{r−1}` (the tolerance of the Jacobi SVD's tests these replace).
fn penrose(a: &DMatrix<f64>, p: &DMatrix<f64>, r: usize, s: &DVector<f64>) {
    let (m, n) = a.shape();
    let what = format!("{m}×{n} of rank {r}");
    let kappa = if r > 0 { s[0] / s[r - 1] } else { 1.0 };
    let truncated = s.iter().skip(r).map(|x| x * x).sum::<f64>().sqrt();
    let norm_a = a.norm().max(f64::MIN_POSITIVE);
    let norm_p = p.norm().max(f64::MIN_POSITIVE);
    let tol = 1e-13 * kappa * (m + n) as f64;
    let k = m.min(n) as f64;
    assert!(
        (a * p * a - a).norm() <= tol * norm_a + 2.0 * truncated * k.sqrt(),
        "{what}: A A⁺ A ≠ A"
    );
    assert!(
        (p * a * p - p).norm() <= tol * norm_p,
        "{what}: A⁺ A A⁺ ≠ A⁺"
    );
    let ap = a * p;
    let pa = p * a;
    assert!(
        (&ap - ap.transpose()).norm() <= tol,
        "{what}: A A⁺ not symmetric"
    );
    assert!(
        (&pa - pa.transpose()).norm() <= tol,
        "{what}: A⁺ A not symmetric"
    );
}

/// The controller's exact shapes (CoMan: nv = 29, 23 joints; k_s supporting rows).
const CONTROLLER_SHAPES: [(usize, usize); 10] = [
    (15, 29),
    (12, 29),
    (2, 14),
    (2, 17),
    (3, 15),
    (23, 12),
    (29, 12),
    (6, 12),
    (6, 15),
    (23, 6),
];

#[test]
fn random_matrices_of_the_controller_sizes_match_the_svd() {
    let mut rng = Rng(1);
    let mut cod = Cod::new(29, 29);
    let mut svd = RefSvd::new();
    let mut worst = Errors::default();
    for m in 1..=29 {
        for n in 6..=29 {
            let a = rng.matrix(m, n);
            let (r, e) = compare(&mut cod, &mut svd, &a, (m * 100 + n) as u64);
            assert_eq!(r, m.min(n), "{m}×{n}");
            worst.solve = worst.solve.max(e.solve);
            worst.projector = worst.projector.max(e.projector);
        }
    }
    println!("full rank, worst in units of κ·ε: {worst:?}");
}

#[test]
fn rank_deficient_matrices_of_the_controller_sizes_match_the_svd() {
    let mut rng = Rng(2);
    let mut cod = Cod::new(29, 29);
    let mut svd = RefSvd::new();
    let mut worst = Errors::default();
    for m in 1..=29 {
        for n in 6..=29 {
            let k: usize = m.min(n);
            for r in [0, 1, k / 2, k.saturating_sub(1)] {
                if r >= k {
                    continue;
                }
                let a = rng.of_rank(m, n, r);
                let (rank, e) = compare(&mut cod, &mut svd, &a, (m * 100 + n + r) as u64);
                assert_eq!(rank, r, "{m}×{n} of rank {r}");
                worst.solve = worst.solve.max(e.solve);
                worst.projector = worst.projector.max(e.projector);
            }
        }
    }
    println!("rank-deficient, worst in units of κ·ε: {worst:?}");
}

#[test]
fn exact_controller_shapes_full_rank_and_deficient() {
    let mut rng = Rng(3);
    let mut cod = Cod::new(29, 29);
    let mut svd = RefSvd::new();
    for &(m, n) in &CONTROLLER_SHAPES {
        let k = m.min(n);
        for trial in 0..20 {
            let r = if trial % 2 == 0 { k } else { trial % k };
            let a = if r == k {
                rng.matrix(m, n)
            } else {
                rng.of_rank(m, n, r)
            };
            let (rank, _) = compare(&mut cod, &mut svd, &a, trial as u64);
            assert_eq!(rank, r, "{m}×{n} of rank {r}");
        }
        // A prescribed spectrum: genuine values down to 1e-6 kept, 1e-16 noise dropped.
        let mut sv: Vec<f64> = (0..k)
            .map(|i| 10f64.powf(-6.0 * i as f64 / k as f64))
            .collect();
        let keep = k - k / 3;
        for s in &mut sv[keep..] {
            *s = 1e-16;
        }
        let a = with_spectrum(&mut rng, m, n, &sv);
        let (rank, _) = compare(&mut cod, &mut svd, &a, 7);
        assert_eq!(rank, keep, "{m}×{n}, prescribed spectrum");
    }
}

#[test]
fn jacobians_projected_into_a_null_space() {
    // The hierarchy's A = J Z with Z an orthonormal null-space basis of the levels above, and
    // the fully conflicting case J Z ≈ 1e-16 (the absolute floor of the tolerance).
    let mut rng = Rng(4);
    let mut cod = Cod::new(29, 29);
    let mut svd = RefSvd::new();
    let jc = rng.matrix(12, 29);
    svd.compute(&jc);
    let z = svd.null_space(); // 29×17
    for (m, r_expected) in [(6, 6), (15, 15), (17, 17), (23, 17)] {
        let j = rng.matrix(m, 29);
        let a = &j * &z;
        let (r, _) = compare(&mut cod, &mut svd, &a, m as u64);
        assert_eq!(r, r_expected);
    }
    // J in the row space of the constraints: J Z is rounding noise.
    let j = rng.matrix(6, 12) * &jc;
    let a = &j * &z;
    assert!(a.amax() < 1e-13);
    let (r, _) = compare(&mut cod, &mut svd, &a, 5);
    assert_eq!(r, 0);
    // Partly in it: rank 3 of 6.
    let mut j = rng.matrix(6, 29);
    j.rows_mut(0, 3).copy_from(&(rng.matrix(3, 12) * &jc));
    let (r, _) = compare(&mut cod, &mut svd, &(&j * &z), 6);
    assert_eq!(r, 3);
}

#[test]
fn a_dropped_singular_value_above_rounding_perturbs_by_its_size() {
    // σ = 1, …, 1e-3 kept; 1e-13 dropped by both (cut 1e-10, clear gap on both sides). The SVD
    // removes exactly the 1e-13 direction, the COD the block R₂₂ (of the same size, a
    // different direction), so the results differ by O(σ_r/σ_{r−1}) in angle and
    // O(σ_r/σ_{r−1}²)·‖b‖ in the solution, far above rounding (κ·ε ≈ 2e-13), and far below the
    // solution itself.
    let mut rng = Rng(12);
    let mut cod = Cod::new(29, 29);
    let mut svd = RefSvd::new();
    for &(m, n) in &[(6, 12), (15, 29), (12, 29), (23, 12)] {
        let mut sv = vec![1.0, 0.3, 0.1, 1e-2, 1e-3];
        sv.resize(m.min(n).min(6), 1e-13);
        let a = with_spectrum(&mut rng, m, n, &sv);
        let b = rng.matrix(m, 1);
        cod.compute(&a).unwrap();
        svd.compute(&a);
        assert_eq!((cod.rank(), svd.rank()), (5, 5), "{m}×{n}");
        let mut xc = DMatrix::zeros(n, 1);
        cod.solve_min_norm(&b, &mut xc).unwrap();
        let xs = svd.solve_min_norm(&b);
        let (s_r, s_r1) = (1e-13, 1e-3);
        let c = 10.0 * (m as f64).sqrt();
        let diff = (&xc - &xs).norm();
        assert!(
            diff <= c * s_r / (s_r1 * s_r1) * b.norm(),
            "{m}×{n}: {diff:e}"
        );
        assert!(diff <= 1e-6 * xs.norm());
        let nc = cod.null_space().clone_owned();
        let ns = svd.null_space();
        let angle = (&nc * nc.transpose() - &ns * ns.transpose()).norm();
        assert!(angle <= c * s_r / s_r1, "{m}×{n}: {angle:e}");
        println!(
            "{m}×{n}: ‖Δx‖/‖x‖ = {:.1e}, ‖ΔP_N‖ = {angle:.1e}",
            diff / xs.norm()
        );
    }
}

#[test]
fn rank_deficient_products_of_thin_factors() {
    // Exact construction: (B C)⁺ = C⁺ B⁺ = Cᵀ(C Cᵀ)⁻¹ (BᵀB)⁻¹Bᵀ for full-rank thin factors.
    let mut rng = Rng(13);
    let mut cod = Cod::new(40, 40);
    let mut svd = RefSvd::new();
    for &(m, n, r) in &[
        (29, 23, 17),
        (23, 29, 17),
        (15, 29, 9),
        (29, 15, 9),
        (40, 40, 1),
        (40, 40, 39),
        (12, 29, 6),
        (2, 14, 1),
        (1, 29, 1),
        (29, 1, 1),
        (6, 6, 3),
    ] {
        let (b, c) = (rng.matrix(m, r), rng.matrix(r, n));
        let a = &b * &c;
        let (rank, _) = compare(&mut cod, &mut svd, &a, (m * 100 + n) as u64);
        assert_eq!(rank, r, "{m}×{n} of rank {r}");
        let b_pinv = (b.transpose() * &b)
            .cholesky()
            .unwrap()
            .solve(&b.transpose());
        let c_pinv = c.transpose() * (&c * c.transpose()).cholesky().unwrap().inverse();
        let exact = c_pinv * b_pinv;
        let mut p = DMatrix::zeros(n, m);
        cod.pinv_into(&mut p).unwrap();
        let s = svd.singular_values();
        let kappa = s[0] / s[r - 1];
        // The normal equations of the exact construction square the factors' condition
        // numbers: κ² (this tolerance was the Jacobi SVD's).
        assert!(
            (&p - &exact).norm() <= 1e-14 * kappa * kappa * exact.norm(),
            "{m}×{n} of rank {r}: A⁺ vs C⁺B⁺ {:e}",
            (&p - &exact).norm() / exact.norm()
        );
        // The dropped values are at round-off level.
        assert!(s.iter().skip(r).all(|&x| x < 1e-14 * s[0]), "{s}");
    }
}

#[test]
fn prescribed_spectrum_keeps_1e_6_and_truncates_1e_16() {
    // 29×23 of rank 17, like N_sᵀSᵀ in double support, but with small genuine values.
    let mut rng = Rng(14);
    let mut cod = Cod::new(29, 29);
    let mut svd = RefSvd::new();
    let mut spectrum = vec![3.0, 2.0, 1.0, 0.5, 0.2, 0.1, 0.05, 1e-2, 1e-3, 1e-4];
    spectrum.extend_from_slice(&[1e-5, 3e-6, 2e-6, 1.5e-6, 1.2e-6, 1.1e-6, 1e-6]);
    spectrum.extend_from_slice(&[1e-16, 5e-17, 3e-16, 1e-17, 2e-16, 0.0]);
    for &(m, n) in &[(29, 23), (23, 29)] {
        let a = with_spectrum(&mut rng, m, n, &spectrum);
        let (rank, _) = compare(&mut cod, &mut svd, &a, 15);
        assert_eq!(rank, 17, "{m}×{n}");
    }
}

#[test]
fn many_random_shapes_ranks_and_scales() {
    let mut rng = Rng(15);
    let mut cod = Cod::new(40, 40).with_tolerance(Tolerance::relative(1e-10));
    let mut svd = RefSvd::new().with_tolerance(Tolerance::relative(1e-10));
    for case in 0..150 {
        let m = 1 + (rng.next_u64() % 40) as usize;
        let n = 1 + (rng.next_u64() % 40) as usize;
        let r = (rng.next_u64() % (m.min(n) as u64 + 1)) as usize;
        let scale = 10f64.powi((rng.next_u64() % 9) as i32 - 4);
        let a = rng.of_rank(m, n, r) * scale;
        let (rank, _) = compare(&mut cod, &mut svd, &a, case);
        assert_eq!(rank, r, "case {case}: {m}×{n} of rank {r}, scale {scale}");
    }
}

#[test]
fn special_matrices() {
    let mut rng = Rng(16);
    let mut cod = Cod::new(29, 29);
    let mut svd = RefSvd::new();
    // Identity and orthogonal matrices: all σ = 1.
    for &n in &[1, 6, 29] {
        assert_eq!(
            compare(&mut cod, &mut svd, &DMatrix::identity(n, n), 1).0,
            n
        );
        let q = rng.orthonormal(n, n);
        assert_eq!(compare(&mut cod, &mut svd, &q, 2).0, n);
        let mut p = DMatrix::zeros(n, n);
        cod.pinv_into(&mut p).unwrap();
        assert!((p - q.transpose()).amax() < 1e-14, "Q⁺ = Qᵀ");
    }
    // Columns of wildly different norms (σ ≈ 1e8, 1e3, 1, 1e-4, 1e-7): the cut 1e-10·σ₀ drops
    // the last two, which are far above rounding, so the COD's truncation differs from the
    // SVD's by their size (see a_dropped_singular_value_above_rounding_perturbs_by_its_size)
    // and only the reference-free checks apply.
    let mut a = rng.matrix(12, 5);
    for (j, f) in [1e8, 1.0, 1e-4, 1e3, 1e-7].iter().enumerate() {
        a.column_mut(j).scale_mut(*f);
    }
    for a in [a.clone(), a.transpose()] {
        let (m, n) = a.shape();
        svd.compute(&a);
        cod.compute(&a).unwrap();
        assert_eq!((cod.rank(), svd.rank()), (3, 3));
        let mut p = DMatrix::zeros(n, m);
        cod.pinv_into(&mut p).unwrap();
        penrose(&a, &p, 3, svd.singular_values());
    }
    // A cluster of equal singular values next to distinct ones.
    let a = with_spectrum(
        &mut rng,
        20,
        15,
        &[5.0, 2.0, 2.0, 2.0, 2.0, 1e-3, 1e-3, 1e-9],
    );
    assert_eq!(compare(&mut cod, &mut svd, &a, 3).0, 8);
    // Selection-like matrices, as the actuation matrix S = [0 I].
    let mut s_mat = DMatrix::zeros(23, 29);
    s_mat.view_mut((0, 6), (23, 23)).fill_with_identity();
    assert_eq!(compare(&mut cod, &mut svd, &s_mat, 4).0, 23);
    let null = cod.null_space().clone_owned();
    assert!(null.rows(6, 23).norm() < 1e-15);
}

#[test]
fn kahan_matrix_hides_its_rank_from_column_pivoting() {
    // Kahan's matrix (θ = 1.2, 29×29, columns shrunk by (1 − 1e-10)^j so that pivoting keeps
    // their order): |R_kk| = sin(θ)^k ≥ 0.139 while σ_min = 4.5e-5, so with a relative cut of
    // 1e-3 the SVD drops one direction and the rank-revealing QR none. The documented case
    // where the two differ (and why the COD is for matrices with a clear gap).
    let n = 29;
    let (s, c) = (1.2_f64.sin(), 1.2_f64.cos());
    let kahan = DMatrix::from_fn(n, n, |i, j| {
        let v = match j.cmp(&i) {
            std::cmp::Ordering::Less => 0.0,
            std::cmp::Ordering::Equal => 1.0,
            std::cmp::Ordering::Greater => -c,
        };
        v * s.powi(i as i32) * (1.0 - 1e-10_f64).powi(j as i32)
    });
    // G = Aᵀ is Kahan's matrix.
    let a = kahan.transpose();
    let t = Tolerance::relative(1e-3);
    let mut cod = Cod::new(n, n).with_tolerance(t);
    let mut svd = RefSvd::new().with_tolerance(t);
    cod.compute(&a).unwrap();
    svd.compute(&a);
    let sigma_min = svd.singular_values()[n - 1];
    assert!(sigma_min < 1e-4, "σ_min = {sigma_min:e}");
    assert!(cod.r_diagonal().min() > 0.1);
    assert_eq!((cod.rank(), svd.rank()), (n, n - 1));
    // With a cut in the gap both agree again: no cut below 4.5e-5·…, above the rounding.
    cod.set_tolerance(Tolerance::relative(1e-12));
    svd.set_tolerance(Tolerance::relative(1e-12));
    assert_eq!((cod.rank(), svd.rank()), (n, n));
}

#[test]
fn zero_empty_and_single_row_or_column() {
    let mut cod = Cod::new(29, 29);
    let mut svd = RefSvd::new();
    for &(m, n) in &[(6, 12), (29, 29), (1, 29), (29, 1), (1, 1)] {
        let (r, _) = compare(&mut cod, &mut svd, &DMatrix::zeros(m, n), 1);
        assert_eq!(r, 0);
        assert_eq!(cod.null_space().clone_owned(), DMatrix::identity(n, n));
    }
    let mut rng = Rng(5);
    for &(m, n) in &[(1, 29), (29, 1), (1, 6), (1, 1)] {
        let (r, _) = compare(&mut cod, &mut svd, &rng.matrix(m, n), 2);
        assert_eq!(r, 1);
    }
    // Empty shapes: nothing to solve, the null space of a 0×n matrix is everything.
    for &(m, n) in &[(0, 5), (5, 0), (0, 0)] {
        cod.compute(&DMatrix::<f64>::zeros(m, n)).unwrap();
        assert_eq!(cod.rank(), 0);
        assert_eq!(cod.null_space().clone_owned(), DMatrix::identity(n, n));
        let mut x = DVector::zeros(n);
        cod.solve_min_norm(&DVector::zeros(m), &mut x).unwrap();
        assert!(x.iter().all(|&v| v == 0.0));
    }
    // Zero rows and columns inside a matrix.
    let mut a = rng.matrix(8, 12);
    a.row_mut(3).fill(0.0);
    a.column_mut(5).fill(0.0);
    let twice = 2.0 * a.row(1);
    a.row_mut(6).copy_from(&twice);
    let (r, _) = compare(&mut cod, &mut svd, &a, 3);
    assert_eq!(r, 6);
}

#[test]
fn extreme_scales_are_exact_multiples() {
    let mut rng = Rng(6);
    let a = rng.of_rank(12, 29, 7);
    let b = rng.matrix(12, 1);
    let mut cod = Cod::new(29, 29).with_tolerance(Tolerance::relative(1e-10));
    cod.compute(&a).unwrap();
    let mut x = DMatrix::zeros(29, 1);
    cod.solve_min_norm(&b, &mut x).unwrap();
    let n0 = cod.null_space().clone_owned();
    for e in [-600, -300, 300, 600] {
        let s = 2f64.powi(e);
        cod.compute(&(&a * s)).unwrap();
        assert_eq!(cod.rank(), 7, "2^{e}");
        let mut xs = DMatrix::zeros(29, 1);
        cod.solve_min_norm(&b, &mut xs).unwrap();
        assert_eq!(xs * s, x, "2^{e}");
        assert_eq!(cod.null_space().clone_owned(), n0, "2^{e}");
    }
}

#[test]
fn tolerance_changes_without_recomputation() {
    let mut rng = Rng(7);
    let a = with_spectrum(&mut rng, 12, 29, &[1.0, 0.5, 1e-3, 1e-5, 1e-7, 1e-9, 1e-11]);
    let b = rng.matrix(12, 2);
    let tolerances = [
        Tolerance::relative(1e-2),
        Tolerance::DEFAULT,
        Tolerance::relative(1e-4),
        Tolerance::relative(1e-13),
        Tolerance::new(0.0, 1e-6),
        Tolerance::relative(1e-8),
    ];
    let mut cod = Cod::new(29, 29).with_tolerance(Tolerance::relative(0.9));
    cod.compute(&a).unwrap();
    assert_eq!(cod.rank(), 1);
    for t in tolerances {
        cod.set_tolerance(t);
        let mut fresh = Cod::new(29, 29).with_tolerance(t);
        fresh.compute(&a).unwrap();
        assert_eq!(cod.rank(), fresh.rank(), "{t:?}");
        assert_eq!(cod.threshold(), fresh.threshold());
        let (mut x1, mut x2) = (DMatrix::zeros(29, 2), DMatrix::zeros(29, 2));
        cod.solve_min_norm(&b, &mut x1).unwrap();
        fresh.solve_min_norm(&b, &mut x2).unwrap();
        assert!((&x1 - &x2).norm() <= 1e-12 * x2.norm(), "{t:?}");
        assert_eq!(
            cod.null_space().clone_owned(),
            fresh.null_space().clone_owned()
        );
    }
    // The spectrum has gaps of 100 between the values: each cut is in a clear gap, so the
    // ranks are the SVD's.
    let mut svd = RefSvd::new();
    svd.compute(&a);
    for t in tolerances {
        svd.set_tolerance(t);
        cod.set_tolerance(t);
        assert_eq!(cod.rank(), svd.rank(), "{t:?}");
    }
}

#[test]
fn any_storage_is_accepted() {
    let mut rng = Rng(8);
    let mut cod = Cod::new(6, 29);
    let a = rng.matrix(10, 31);
    let view = a.view((2, 1), (6, 29));
    cod.compute(&view).unwrap();
    let owned = view.clone_owned();
    let mut again = Cod::new(6, 29);
    again.compute(&owned).unwrap();
    let b = rng.matrix(6, 1);
    let mut big = DMatrix::zeros(40, 3);
    cod.solve_min_norm(&b.column(0), &mut big.view_mut((3, 1), (29, 1)))
        .unwrap();
    let mut x = DVector::zeros(29);
    again.solve_min_norm(&b, &mut x).unwrap();
    assert_eq!(big.view((3, 1), (29, 1)).clone_owned(), x);
    // Static matrices.
    let s = Matrix3x4::new(1.0, 2.0, 3.0, 4.0, 2.0, 4.0, 6.0, 8.0, 0.0, 1.0, 0.0, 1.0);
    let mut c = Cod::new(3, 4);
    c.compute(&s).unwrap();
    assert_eq!(c.rank(), 2);
    let mut xs = SMatrix::<f64, 4, 1>::zeros();
    c.solve_min_norm(&SMatrix::<f64, 3, 1>::new(1.0, 2.0, 1.0), &mut xs)
        .unwrap();
    assert!((s * xs - SMatrix::<f64, 3, 1>::new(1.0, 2.0, 1.0)).norm() < 1e-14);
}

#[test]
fn bad_dimensions_are_errors_not_panics() {
    let mut cod = Cod::new(6, 12);
    let mut x = DVector::zeros(12);
    assert!(matches!(
        cod.solve_min_norm(&DVector::zeros(6), &mut x),
        Err(LinalgError::NotFactored { .. })
    ));
    assert!(matches!(
        cod.null_space_into(&mut DMatrix::zeros(12, 12)),
        Err(LinalgError::NotFactored { .. })
    ));
    assert_eq!(cod.null_space().shape(), (0, 0));
    assert!(matches!(
        cod.compute(&DMatrix::zeros(7, 12)),
        Err(LinalgError::CapacityExceeded {
            rows: 7,
            cols: 12,
            ..
        })
    ));
    assert!(matches!(
        cod.compute(&DMatrix::zeros(6, 13)),
        Err(LinalgError::CapacityExceeded { .. })
    ));
    let mut bad = DMatrix::zeros(3, 4);
    bad[(1, 2)] = f64::NAN;
    assert!(matches!(
        cod.compute(&bad),
        Err(LinalgError::NonFinite { .. })
    ));
    assert!(!cod.is_valid());
    bad[(1, 2)] = f64::INFINITY;
    assert!(matches!(
        cod.compute(&bad),
        Err(LinalgError::NonFinite { .. })
    ));

    let a = Rng(9).matrix(4, 10);
    cod.compute(&a).unwrap();
    assert!(cod.is_valid());
    for (bs, xs) in [((5, 1), (10, 1)), ((4, 1), (9, 1)), ((4, 2), (10, 1))] {
        let b = DMatrix::zeros(bs.0, bs.1);
        let mut x = DMatrix::zeros(xs.0, xs.1);
        assert!(matches!(
            cod.solve_min_norm(&b, &mut x),
            Err(LinalgError::DimensionMismatch { .. })
        ));
    }
    assert!(matches!(
        cod.null_space_into(&mut DMatrix::zeros(10, 5)),
        Err(LinalgError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        cod.pinv_into(&mut DMatrix::zeros(4, 10)),
        Err(LinalgError::DimensionMismatch { .. })
    ));
    // A failed compute leaves no decomposition behind.
    assert!(cod.compute(&DMatrix::zeros(9, 9)).is_err());
    assert!(matches!(
        cod.solve_min_norm(&DVector::zeros(4), &mut x.rows_mut(0, 10)),
        Err(LinalgError::NotFactored { .. })
    ));
}

#[test]
fn workspace_reuse_matches_fresh_workspaces() {
    let mut rng = Rng(10);
    let mut shared = Cod::new(29, 29);
    for &(m, n) in CONTROLLER_SHAPES
        .iter()
        .chain(CONTROLLER_SHAPES.iter().rev())
    {
        let a = rng.of_rank(m, n, m.min(n) - 1);
        let b = rng.matrix(m, 2);
        let mut fresh = Cod::new(m, n);
        shared.compute(&a).unwrap();
        fresh.compute(&a).unwrap();
        let (mut x1, mut x2) = (DMatrix::zeros(n, 2), DMatrix::zeros(n, 2));
        shared.solve_min_norm(&b, &mut x1).unwrap();
        fresh.solve_min_norm(&b, &mut x2).unwrap();
        assert_eq!(x1, x2, "{m}×{n}");
        assert_eq!(
            shared.null_space().clone_owned(),
            fresh.null_space().clone_owned()
        );
    }
}

/// Shapes of the controller, in an order that grows and shrinks both dimensions, with
/// full-rank and rank-deficient inputs.
const ALLOC_SHAPES: [(usize, usize, usize); 12] = [
    (15, 29, 15),
    (2, 14, 2),
    (29, 23, 17),
    (23, 12, 12),
    (1, 29, 1),
    (29, 29, 29),
    (29, 1, 1),
    (12, 29, 6),
    (6, 6, 0),
    (6, 15, 6),
    (23, 6, 6),
    (29, 12, 11),
];

#[test]
fn cod_and_its_products_do_not_allocate() {
    let mut cod = Cod::new(29, 29);
    let mut rng = Rng(11);
    let mut inputs: Vec<_> = ALLOC_SHAPES
        .iter()
        .map(|&(m, n, r)| {
            let a = rng.of_rank(m, n, r);
            let b = rng.matrix(m, 3);
            let x = DMatrix::zeros(n, 3);
            let bv = DVector::from_element(m, 1.0);
            let xv = DVector::zeros(n);
            let pinv = DMatrix::zeros(n, m);
            let null = DMatrix::zeros(n, n - r);
            (a, b, x, bv, xv, pinv, null, r)
        })
        .collect();
    let mut big = DMatrix::zeros(50, 50);
    let too_big = DMatrix::zeros(30, 3);

    for round in 0..2 {
        let (count, ()) = allocations_in(|| {
            for (a, b, x, bv, xv, pinv, null, r) in inputs.iter_mut() {
                cod.compute(&*a).unwrap();
                assert_eq!(cod.rank(), *r);
                cod.solve_min_norm(&*b, x).unwrap();
                cod.solve_min_norm(&*bv, xv).unwrap();
                cod.pinv_into(pinv).unwrap();
                let _ = cod.r_diagonal().sum() + cod.permutation().len() as f64;
                let _ = cod.null_space().norm() + cod.row_space().norm();
                cod.null_space_into(null).unwrap();
                // Inputs and outputs as views into other buffers.
                let (m, n) = a.shape();
                cod.compute(&a.view((0, 0), (m, n))).unwrap();
                cod.solve_min_norm(&b.column(0), &mut big.view_mut((1, 2), (n, 1)))
                    .unwrap();
                cod.set_tolerance(Tolerance::relative(1e-8));
                cod.set_tolerance(Tolerance::relative(1e-14));
                cod.set_tolerance(Tolerance::DEFAULT);
                let _ = cod.null_space().norm();
            }
            // Refusals allocate nothing either.
            assert!(matches!(
                cod.compute(&too_big),
                Err(LinalgError::CapacityExceeded { .. })
            ));
            assert!(cod.solve_min_norm(&too_big, &mut big).is_err());
        });
        assert_eq!(count, 0, "round {round}: {count} allocations");
    }
}

#[test]
fn the_counter_sees_allocations() {
    let (count, v) = allocations_in(|| vec![1.0_f64; 16]);
    assert!(count >= 1 && v.len() == 16);
}
