//! The complete orthogonal decomposition ([`Cod`]) against the Jacobi SVD on the controller's
//! shapes: same rank, same minimum-norm solutions, a complete orthonormal null space; and no
//! allocation after construction.
//!
//! A counting global allocator (per thread, so the test harness's other threads do not count)
//! wraps the system one; every input is built before counting starts.

use nalgebra::{DMatrix, DVector, Matrix3x4, SMatrix};
use pfc_dynamics::linalg::{Cod, JacobiSvd, LinalgError, Tolerance};
use pfc_tests::alloc::{allocations_in, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// SplitMix64: a tiny deterministic generator, enough for test matrices.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        let mut g = pfc_tests::rng::SplitMix64(self.0);
        let x = g.next_u64();
        self.0 = g.0;
        x
    }

    /// Uniform in [−1, 1).
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (2.0 / (1u64 << 53) as f64) - 1.0
    }

    fn matrix(&mut self, m: usize, n: usize) -> DMatrix<f64> {
        DMatrix::from_fn(m, n, |_, _| self.uniform())
    }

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
fn compare(cod: &mut Cod, svd: &mut JacobiSvd, a: &DMatrix<f64>, seed: u64) -> (usize, Errors) {
    let (m, n) = a.shape();
    let what = format!("{m}×{n}");
    svd.compute(a).unwrap();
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
    let ns = svd.null_space().clone_owned();
    let proj_err = (&nb * nb.transpose() - &ns * ns.transpose()).amax();
    let row = cod.row_space().clone_owned();
    assert_eq!(row.shape(), (n, r));
    let mut full = DMatrix::zeros(n, n);
    full.columns_mut(0, r).copy_from(&row);
    full.columns_mut(r, n - r).copy_from(&nb);
    assert!(orthonormality_error(&full) < tol_orth, "{what}: [Q₁ Q₂]");
    let vr = svd.row_space().clone_owned();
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
    let mut xs = DMatrix::zeros(n, 3);
    cod.solve_min_norm(&b, &mut xc).unwrap();
    svd.solve_min_norm(&b, &mut xs).unwrap();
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
    let mut ps = DMatrix::zeros(n, m);
    cod.pinv_into(&mut pc).unwrap();
    svd.pinv_into(&mut ps).unwrap();
    let norm_p = ps.norm().max(f64::MIN_POSITIVE);
    assert!(
        (&pc - &ps).norm() <= 1e-12 * kappa * kappa * norm_p + 1e-300,
        "{what}: A⁺"
    );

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
    let mut svd = JacobiSvd::new(29, 29);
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
    let mut svd = JacobiSvd::new(29, 29);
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
    let mut svd = JacobiSvd::new(29, 29);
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
    let mut svd = JacobiSvd::new(29, 29);
    let jc = rng.matrix(12, 29);
    svd.compute(&jc).unwrap();
    let z = svd.null_space().clone_owned(); // 29×17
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
    let mut svd = JacobiSvd::new(29, 29);
    for &(m, n) in &[(6, 12), (15, 29), (12, 29), (23, 12)] {
        let mut sv = vec![1.0, 0.3, 0.1, 1e-2, 1e-3];
        sv.resize(m.min(n).min(6), 1e-13);
        let a = with_spectrum(&mut rng, m, n, &sv);
        let b = rng.matrix(m, 1);
        cod.compute(&a).unwrap();
        svd.compute(&a).unwrap();
        assert_eq!((cod.rank(), svd.rank()), (5, 5), "{m}×{n}");
        let (mut xc, mut xs) = (DMatrix::zeros(n, 1), DMatrix::zeros(n, 1));
        cod.solve_min_norm(&b, &mut xc).unwrap();
        svd.solve_min_norm(&b, &mut xs).unwrap();
        let (s_r, s_r1) = (1e-13, 1e-3);
        let c = 10.0 * (m as f64).sqrt();
        let diff = (&xc - &xs).norm();
        assert!(
            diff <= c * s_r / (s_r1 * s_r1) * b.norm(),
            "{m}×{n}: {diff:e}"
        );
        assert!(diff <= 1e-6 * xs.norm());
        let nc = cod.null_space().clone_owned();
        let ns = svd.null_space().clone_owned();
        let angle = (&nc * nc.transpose() - &ns * ns.transpose()).norm();
        assert!(angle <= c * s_r / s_r1, "{m}×{n}: {angle:e}");
        println!(
            "{m}×{n}: ‖Δx‖/‖x‖ = {:.1e}, ‖ΔP_N‖ = {angle:.1e}",
            diff / xs.norm()
        );
    }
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
    let mut svd = JacobiSvd::new(n, n).with_tolerance(t);
    cod.compute(&a).unwrap();
    svd.compute(&a).unwrap();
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
    let mut svd = JacobiSvd::new(29, 29);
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
    let mut svd = JacobiSvd::new(29, 29);
    svd.compute(&a).unwrap();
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
