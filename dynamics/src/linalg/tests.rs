//! Checks of the SVD and Cholesky kernels against exact constructions and nalgebra.

use nalgebra::{DMatrix, DVector, Matrix3x4, SMatrix};

use super::{Cholesky, JacobiSvd, LinalgError, Tolerance};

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

    /// `m×k` with orthonormal columns (`k ≤ m`), from the QR of a random matrix.
    fn orthonormal(&mut self, m: usize, k: usize) -> DMatrix<f64> {
        self.matrix(m, k).qr().q()
    }
}

const SIZES: [usize; 11] = [1, 2, 3, 4, 5, 7, 12, 15, 23, 29, 40];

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

/// All the properties of one decomposition of `a`; returns the rank.
fn check(svd: &mut JacobiSvd, a: &DMatrix<f64>) -> usize {
    let (m, n) = a.shape();
    let k = m.min(n);
    svd.compute(a).unwrap();
    assert_eq!((svd.nrows(), svd.ncols()), (m, n));
    let norm_a = a.norm().max(f64::MIN_POSITIVE);
    let u = svd.u().clone_owned();
    let v = svd.v().clone_owned();
    let s = svd.singular_values().clone_owned();
    assert_eq!(u.shape(), (m, k));
    assert_eq!(v.shape(), (n, if m >= n { n } else { k }));
    assert!(s.iter().all(|&x| x >= 0.0));
    assert!(
        s.as_slice().windows(2).all(|w| w[0] >= w[1]),
        "unsorted: {s}"
    );
    assert!(
        orthonormality_error(&u) < 1e-13,
        "U: {}",
        orthonormality_error(&u)
    );
    assert!(
        orthonormality_error(&v) < 1e-13,
        "V: {}",
        orthonormality_error(&v)
    );
    let rec = &u * DMatrix::from_diagonal(&s) * v.columns(0, k).transpose();
    assert!((a - rec).norm() <= 1e-13 * norm_a, "‖A − UΣVᵀ‖");

    // Singular values against nalgebra's Golub–Kahan SVD.
    if k > 0 {
        let mut reference: Vec<f64> = a
            .clone()
            .svd(false, false)
            .singular_values
            .iter()
            .copied()
            .collect();
        reference.sort_by(|x, y| y.total_cmp(x));
        for (x, y) in s.iter().zip(&reference) {
            assert!((x - y).abs() <= 1e-13 * norm_a, "σ {x} vs nalgebra {y}");
        }
    }

    // Rank and the four bases.
    let r = svd.rank();
    assert_eq!(r, Tolerance::DEFAULT.rank(s.as_slice()));
    let cut = svd.threshold();
    assert!(s.iter().take(r).all(|&x| x > cut) && s.iter().skip(r).all(|&x| x <= cut));
    let ur = svd.column_space().clone_owned();
    let vr = svd.row_space().clone_owned();
    assert_eq!((ur.shape(), vr.shape()), ((m, r), (n, r)));
    let nb = svd.null_space().clone_owned();
    assert_eq!(nb.shape(), (n, n - r));
    assert!(
        orthonormality_error(&nb) < 1e-13,
        "N: {}",
        orthonormality_error(&nb)
    );
    let truncated = s.get(r).copied().unwrap_or(0.0);
    assert!((a * &nb).norm() <= 1e-13 * norm_a + 2.0 * truncated * (n as f64).sqrt());
    // null ⊕ row space = ℝⁿ: [V_r N] is orthogonal.
    let mut full = DMatrix::zeros(n, n);
    full.columns_mut(0, r).copy_from(&vr);
    full.columns_mut(r, n - r).copy_from(&nb);
    assert!(orthonormality_error(&full) < 1e-13, "[V_r N]");
    let mut n_into = DMatrix::zeros(n, n - r);
    svd.null_space_into(&mut n_into).unwrap();
    assert_eq!(n_into, nb);
    // range(A) = range(U_r): (I − U_r U_rᵀ) A ≈ 0.
    let off = a - &ur * (ur.transpose() * a);
    assert!(off.norm() <= 1e-13 * norm_a + 2.0 * truncated * (k as f64).sqrt());

    // Penrose conditions of the truncated pseudo-inverse; errors grow with κ_r = σ₀/σ_{r−1}.
    let mut p = DMatrix::zeros(n, m);
    svd.pinv_into(&mut p).unwrap();
    let kappa = if r > 0 { s[0] / s[r - 1] } else { 1.0 };
    let norm_p = p.norm().max(f64::MIN_POSITIVE);
    let tol = 1e-13 * kappa * (m + n) as f64;
    assert!((a * &p * a - a).norm() <= tol * norm_a + 2.0 * truncated * (k as f64).sqrt());
    assert!((&p * a * &p - &p).norm() <= tol * norm_p);
    let ap = a * &p;
    let pa = &p * a;
    assert!((&ap - ap.transpose()).norm() <= tol);
    assert!((&pa - pa.transpose()).norm() <= tol);
    // Against nalgebra's pseudo-inverse with the same cut (unique when the cut is in a gap),
    // when nalgebra's own result passes the same Penrose checks: its SVD is not reliable on
    // rank-deficient input (seen here: a 34×32 matrix of rank 4 with residuals of 6e-2, a 10×30
    // of rank 2 with an asymmetric A⁺A at 1.6e-11).
    if k > 0 && r > 0 && s[r - 1] > 1e3 * cut {
        let reference = a.clone().pseudo_inverse(cut).unwrap();
        let norm_ref = reference.norm().max(f64::MIN_POSITIVE);
        let ar = a * &reference;
        let ra = &reference * a;
        let trusted = (&ar * a - a).norm() <= tol * norm_a
            && (&ra * &reference - &reference).norm() <= tol * norm_ref
            && (&ar - ar.transpose()).norm() <= tol
            && (&ra - ra.transpose()).norm() <= tol;
        if trusted {
            let diff = (&p - &reference).norm();
            assert!(
                diff <= tol * norm_p,
                "A⁺ vs nalgebra: {m}×{n}, r = {r}, diff {diff:e}"
            );
        }
    }

    // solve_min_norm against A⁺ b, for one and for several right-hand sides.
    let mut rng = Rng(m as u64 * 1000 + n as u64);
    let b = rng.matrix(m, 3);
    let mut x = DMatrix::zeros(n, 3);
    svd.solve_min_norm(&b, &mut x).unwrap();
    assert!((&x - &p * &b).norm() <= tol * norm_p * b.norm());
    let b1 = b.column(1).clone_owned();
    let mut x1 = DVector::zeros(n);
    svd.solve_min_norm(&b1, &mut x1).unwrap();
    assert!((&x1 - x.column(1)).norm() <= 1e-15 * (1.0 + x.norm()));
    r
}

#[test]
fn random_matrices_of_many_shapes() {
    let mut rng = Rng(1);
    let mut svd = JacobiSvd::new(40, 40);
    for &m in &SIZES {
        for &n in &SIZES {
            for _ in 0..2 {
                let a = rng.matrix(m, n);
                assert_eq!(check(&mut svd, &a), m.min(n), "{m}×{n}");
            }
        }
    }
}

#[test]
fn rank_deficient_products_of_thin_factors() {
    let mut rng = Rng(2);
    let mut svd = JacobiSvd::new(40, 40);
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
        assert_eq!(check(&mut svd, &a), r, "{m}×{n} of rank {r}");
        // Exact construction: (B C)⁺ = C⁺ B⁺ = Cᵀ(C Cᵀ)⁻¹ (BᵀB)⁻¹Bᵀ for full-rank thin factors.
        let b_pinv = (b.transpose() * &b)
            .cholesky()
            .unwrap()
            .solve(&b.transpose());
        let c_pinv = c.transpose() * (&c * c.transpose()).cholesky().unwrap().inverse();
        let exact = c_pinv * b_pinv;
        let mut p = DMatrix::zeros(n, m);
        svd.pinv_into(&mut p).unwrap();
        let s = svd.singular_values();
        let kappa = s[0] / s[r - 1];
        assert!(
            (&p - &exact).norm() <= 1e-14 * kappa * kappa * exact.norm(),
            "{m}×{n} of rank {r}: A⁺ vs C⁺B⁺ {:e}",
            (&p - &exact).norm() / exact.norm()
        );
        // The truncated values are at round-off level.
        let s = svd.singular_values();
        assert!(s.iter().skip(r).all(|&x| x < 1e-14 * s[0]), "{s}");
    }
}

#[test]
fn prescribed_spectrum_keeps_1e_6_and_truncates_1e_16() {
    let mut rng = Rng(3);
    let mut svd = JacobiSvd::new(29, 29);
    // 29×23 of rank 17, like N_sᵀSᵀ in double support, but with small genuine values.
    let mut spectrum = vec![3.0, 2.0, 1.0, 0.5, 0.2, 0.1, 0.05, 1e-2, 1e-3, 1e-4];
    spectrum.extend_from_slice(&[1e-5, 3e-6, 2e-6, 1.5e-6, 1.2e-6, 1.1e-6, 1e-6]);
    spectrum.extend_from_slice(&[1e-16, 5e-17, 3e-16, 1e-17, 2e-16, 0.0]);
    for &(m, n) in &[(29, 23), (23, 29)] {
        let a = with_spectrum(&mut rng, m, n, &spectrum);
        assert_eq!(check(&mut svd, &a), 17, "{m}×{n}");
        let s = svd.singular_values();
        for (i, &expected) in spectrum.iter().take(17).enumerate() {
            assert!(
                (s[i] - expected).abs() <= 1e-14 * 3.0,
                "σ{i} = {} vs {expected}",
                s[i]
            );
            // The small ones to high relative accuracy.
            assert!(
                (s[i] - expected).abs() <= 1e-9 * expected,
                "σ{i} = {} vs {expected}",
                s[i]
            );
        }
    }
}

#[test]
fn graded_spectrum_is_computed_to_relative_accuracy() {
    // A = B D with B well conditioned and D = diag(1, 1e-2, …, 1e-14): the regime where
    // one-sided Jacobi is accurate in every singular value (a bidiagonalising SVD is accurate
    // only to ε·σ₀ in absolute terms, so it would get the small ones wrong).
    let mut rng = Rng(4);
    let b = rng.matrix(8, 8) + DMatrix::identity(8, 8) * 3.0;
    let d = DVector::from_fn(8, |i, _| 10f64.powi(-2 * i as i32));
    let a = &b * DMatrix::from_diagonal(&d);
    let mut svd = JacobiSvd::new(8, 8).with_tolerance(Tolerance::relative(0.0));
    svd.compute(&a).unwrap();
    let s = svd.singular_values().clone_owned();
    assert_eq!(svd.rank(), 8);
    // Π σᵢ = |det A| = |det B|·Π dᵢ, with det B from a well-conditioned LU.
    let product: f64 = s.iter().product();
    let det = b.clone().lu().determinant().abs() * d.iter().product::<f64>();
    assert!(
        (product / det - 1.0).abs() < 1e-12,
        "Π σ = {product:e} vs {det:e}"
    );
    // Each σᵢ is within a modest factor of dᵢ (the grading is kept).
    for i in 0..8 {
        assert!((0.1..10.0).contains(&(s[i] / d[i])), "σ{i} = {:e}", s[i]);
    }
    // The exactly transposed input gives the same values to relative accuracy.
    svd.compute(&a.transpose()).unwrap();
    for i in 0..8 {
        let st = svd.singular_values()[i];
        assert!((s[i] - st).abs() <= 1e-12 * s[i], "σ{i} {} vs {st}", s[i]);
    }
}

#[test]
fn many_random_shapes_ranks_and_scales() {
    let mut rng = Rng(12);
    let mut svd = JacobiSvd::new(40, 40);
    for case in 0..150 {
        let m = 1 + (rng.next_u64() % 40) as usize;
        let n = 1 + (rng.next_u64() % 40) as usize;
        let r = (rng.next_u64() % (m.min(n) as u64 + 1)) as usize;
        let scale = 10f64.powi((rng.next_u64() % 9) as i32 - 4);
        let a = if r == 0 {
            DMatrix::zeros(m, n)
        } else {
            rng.matrix(m, r) * rng.matrix(r, n) * scale
        };
        assert_eq!(
            check(&mut svd, &a),
            r,
            "case {case}: {m}×{n} of rank {r}, scale {scale}"
        );
    }
}

#[test]
fn special_matrices() {
    let mut rng = Rng(13);
    let mut svd = JacobiSvd::new(40, 40);
    // Identity and orthogonal matrices: all σ = 1.
    for &n in &[1, 6, 29] {
        assert_eq!(check(&mut svd, &DMatrix::identity(n, n)), n);
        let q = rng.orthonormal(n, n);
        assert_eq!(check(&mut svd, &q), n);
        assert!(svd
            .singular_values()
            .iter()
            .all(|&x| (x - 1.0).abs() < 1e-14));
    }
    // Columns of wildly different norms.
    let mut a = rng.matrix(12, 5);
    for (j, f) in [1e8, 1.0, 1e-4, 1e3, 1e-7].iter().enumerate() {
        a.column_mut(j).scale_mut(*f);
    }
    check(&mut svd, &a);
    check(&mut svd, &a.transpose());
    // A cluster of equal singular values next to distinct ones.
    let a = with_spectrum(
        &mut rng,
        20,
        15,
        &[5.0, 2.0, 2.0, 2.0, 2.0, 1e-3, 1e-3, 1e-9],
    );
    assert_eq!(check(&mut svd, &a), 8);
    // Selection-like matrices, as the actuation matrix S = [0 I].
    let mut s_mat = DMatrix::zeros(23, 29);
    s_mat.view_mut((0, 6), (23, 23)).fill_with_identity();
    assert_eq!(check(&mut svd, &s_mat), 23);
    let null = svd.null_space().clone_owned();
    assert!((null.rows(6, 23).norm()) < 1e-15);
}

#[test]
fn zero_matrix_has_rank_zero_and_complete_bases() {
    let mut svd = JacobiSvd::new(40, 40);
    for &(m, n) in &[(1, 1), (1, 29), (29, 1), (15, 29), (29, 23), (40, 40)] {
        let a = DMatrix::zeros(m, n);
        assert_eq!(check(&mut svd, &a), 0);
        assert!(svd.singular_values().iter().all(|&x| x == 0.0));
        assert_eq!(svd.null_space().ncols(), n);
        let mut x = DVector::from_element(n, 7.0);
        svd.solve_min_norm(&DVector::from_element(m, 1.0), &mut x)
            .unwrap();
        assert!(x.iter().all(|&v| v == 0.0));
    }
}

#[test]
fn matrices_with_zero_rows_and_columns() {
    let mut rng = Rng(5);
    let mut svd = JacobiSvd::new(12, 12);
    let mut a = rng.matrix(9, 7);
    a.column_mut(2).fill(0.0);
    a.column_mut(5).fill(0.0);
    a.row_mut(4).fill(0.0);
    assert_eq!(check(&mut svd, &a), 5);
    let at = a.transpose();
    assert_eq!(check(&mut svd, &at), 5);
    // Exactly repeated columns.
    let mut b = rng.matrix(6, 6);
    let c0 = b.column(0).clone_owned();
    b.column_mut(3).copy_from(&c0);
    assert_eq!(check(&mut svd, &b), 5);
}

#[test]
fn single_row_and_single_column() {
    let mut svd = JacobiSvd::new(29, 29);
    let row = DMatrix::from_fn(1, 29, |_, j| (j as f64 - 10.0) * 0.1);
    assert_eq!(check(&mut svd, &row), 1);
    assert!((svd.singular_values()[0] - row.norm()).abs() < 1e-15 * row.norm());
    assert_eq!(svd.null_space().ncols(), 28);
    let col = row.transpose();
    assert_eq!(check(&mut svd, &col), 1);
    assert_eq!(svd.null_space().ncols(), 0);
}

#[test]
fn extreme_scales_are_exact_multiples() {
    let mut rng = Rng(6);
    let a = rng.matrix(7, 5);
    let mut svd = JacobiSvd::new(7, 5).with_tolerance(Tolerance::relative(1e-10));
    svd.compute(&a).unwrap();
    let s = svd.singular_values().clone_owned();
    for &scale in &[1e-250, 1e-100, 1e100, 1e250] {
        svd.compute(&(&a * scale)).unwrap();
        for (x, y) in svd.singular_values().iter().zip(s.iter()) {
            assert!(
                (x / scale - y).abs() <= 1e-14 * y,
                "scale {scale}: {x} vs {y}"
            );
        }
        assert_eq!(svd.rank(), 5);
    }
}

#[test]
fn any_storage_is_accepted() {
    let mut rng = Rng(7);
    let big = rng.matrix(20, 30);
    let mut svd = JacobiSvd::new(20, 30);
    let view = big.view((3, 4), (11, 17));
    svd.compute(&view).unwrap();
    let owned = view.clone_owned();
    let s_view = svd.singular_values().clone_owned();
    check(&mut svd, &owned);
    assert_eq!(s_view, svd.singular_values().clone_owned());
    // Transposed view (non-unit row stride).
    svd.compute(&big.transpose().view((1, 1), (10, 12)))
        .unwrap();
    let stat = Matrix3x4::new(
        1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.5,
    );
    svd.compute(&stat).unwrap();
    assert_eq!(svd.rank(), 3);
    // Right-hand sides and outputs as views into bigger buffers.
    let mut out = DMatrix::zeros(10, 10);
    let b = SMatrix::<f64, 3, 2>::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
    svd.solve_min_norm(&b, &mut out.view_mut((2, 3), (4, 2)))
        .unwrap();
    let mut p = DMatrix::zeros(4, 3);
    svd.pinv_into(&mut p).unwrap();
    assert!((out.view((2, 3), (4, 2)) - &p * b).norm() < 1e-13);
}

#[test]
fn workspace_reuse_across_sizes_matches_fresh_workspaces() {
    let mut rng = Rng(8);
    let mut shared = JacobiSvd::new(40, 40);
    for &(m, n) in &[
        (29, 23),
        (2, 14),
        (40, 40),
        (1, 1),
        (15, 29),
        (23, 12),
        (29, 29),
    ] {
        let a = rng.matrix(m, 3.min(n)) * rng.matrix(3.min(n), n) + rng.matrix(m, n) * 1e-3;
        shared.compute(&a).unwrap();
        let mut fresh = JacobiSvd::new(m, n);
        fresh.compute(&a).unwrap();
        assert_eq!(shared.singular_values(), fresh.singular_values());
        assert_eq!(shared.u(), fresh.u());
        assert_eq!(shared.v(), fresh.v());
        assert_eq!(
            shared.null_space().clone_owned(),
            fresh.null_space().clone_owned()
        );
    }
}

#[test]
fn tolerance_rule_and_its_changes() {
    let t = Tolerance::DEFAULT;
    assert_eq!(t, Tolerance::default());
    assert_eq!(t.threshold(2.0), 2e-10);
    assert_eq!(t.threshold(1e-5), 1e-12);
    assert_eq!(t.rank(&[2.0, 1e-6, 2e-10, 1e-16]), 2);
    assert_eq!(t.rank(&[0.0, 0.0]), 0);
    assert_eq!(t.rank(&[]), 0);
    // A matrix that is only noise (a fully conflicting projected task) has rank 0.
    let mut rng = Rng(9);
    let noise = rng.matrix(3, 29) * 1e-16;
    let mut svd = JacobiSvd::new(3, 29);
    svd.compute(&noise).unwrap();
    assert_eq!(svd.rank(), 0);
    svd.set_tolerance(Tolerance::relative(1e-10));
    assert_eq!(svd.rank(), 3);
    assert_eq!(svd.null_space().ncols(), 26);
    svd.set_tolerance(Tolerance::new(0.0, 1.0));
    assert_eq!(svd.null_space().ncols(), 29);
}

#[test]
fn bad_dimensions_are_errors_not_panics() {
    let mut svd = JacobiSvd::new(4, 6);
    let mut x = DVector::zeros(6);
    assert!(matches!(
        svd.solve_min_norm(&DVector::zeros(4), &mut x),
        Err(LinalgError::NotFactored { .. })
    ));
    assert!(matches!(
        svd.compute(&DMatrix::zeros(5, 6)),
        Err(LinalgError::CapacityExceeded {
            rows: 5,
            cols: 6,
            max_rows: 4,
            max_cols: 6,
            ..
        })
    ));
    assert!(matches!(
        svd.compute(&DMatrix::zeros(6, 4)),
        Err(LinalgError::CapacityExceeded { .. })
    ));
    let mut a = DMatrix::from_element(3, 5, 1.0);
    a[(1, 2)] = f64::NAN;
    assert!(matches!(
        svd.compute(&a),
        Err(LinalgError::NonFinite { .. })
    ));
    assert!(!svd.is_valid());
    assert_eq!(svd.u().shape(), (0, 0));
    a[(1, 2)] = f64::INFINITY;
    assert!(matches!(
        svd.compute(&a),
        Err(LinalgError::NonFinite { .. })
    ));
    a[(1, 2)] = 2.0;
    svd.compute(&a).unwrap();
    let mut x5 = DVector::zeros(5);
    assert!(matches!(
        svd.solve_min_norm(&DVector::zeros(4), &mut x5),
        Err(LinalgError::DimensionMismatch {
            expected_rows: 3,
            rows: 4,
            ..
        })
    ));
    assert!(matches!(
        svd.solve_min_norm(&DVector::zeros(3), &mut x),
        Err(LinalgError::DimensionMismatch {
            expected_rows: 5,
            rows: 6,
            ..
        })
    ));
    assert!(matches!(
        svd.solve_min_norm(&DMatrix::zeros(3, 2), &mut x5),
        Err(LinalgError::DimensionMismatch {
            expected_cols: 2,
            cols: 1,
            ..
        })
    ));
    assert!(svd.pinv_into(&mut DMatrix::zeros(3, 5)).is_err());
    assert!(svd.null_space_into(&mut DMatrix::zeros(5, 5)).is_err());
    assert_eq!(svd.rank(), 2);
    svd.null_space_into(&mut DMatrix::zeros(5, 3)).unwrap();
    // Empty matrices are fine.
    svd.compute(&DMatrix::zeros(0, 4)).unwrap();
    assert_eq!(svd.null_space().shape(), (4, 4));
    assert!(orthonormality_error(&svd.null_space().clone_owned()) == 0.0);
    svd.compute(&DMatrix::zeros(3, 0)).unwrap();
    assert_eq!(svd.u().shape(), (3, 0));
    let e = LinalgError::NotPositiveDefinite { pivot: 3 };
    assert_eq!(
        e.to_string(),
        "matrix is not positive definite: pivot 3 is not strictly positive"
    );
}

fn random_spd(rng: &mut Rng, n: usize) -> DMatrix<f64> {
    let b = rng.matrix(n, n);
    &b * b.transpose() + DMatrix::identity(n, n) * 0.1
}

#[test]
fn cholesky_matches_nalgebra_for_many_sizes() {
    let mut rng = Rng(10);
    let mut chol = Cholesky::new(40);
    for &n in &SIZES {
        let a = random_spd(&mut rng, n);
        chol.factor(&a).unwrap();
        let l = chol.l().clone_owned();
        assert!((0..n).all(|j| (0..j).all(|i| l[(i, j)] == 0.0)));
        assert!((&l * l.transpose() - &a).norm() <= 1e-14 * a.norm());
        let reference = a.clone().cholesky().unwrap();
        assert!((&l - reference.l()).norm() <= 1e-12 * l.norm());
        let b = rng.matrix(n, 4);
        let mut x = b.clone();
        chol.solve_in_place(&mut x).unwrap();
        let x_ref = reference.solve(&b);
        let kappa = {
            let s = a.clone().svd(false, false).singular_values;
            s.max() / s.min()
        };
        assert!(
            (&x - &x_ref).norm() <= 1e-14 * kappa * x_ref.norm(),
            "n = {n}"
        );
        assert!((&a * &x - &b).norm() <= 1e-13 * a.norm() * x.norm());
        // A vector right-hand side, and a strided view.
        let mut x1 = b.column(2).clone_owned();
        chol.solve_in_place(&mut x1).unwrap();
        assert!((&x1 - x.column(2)).norm() <= 1e-15 * x.norm());
        // Rows interleaved with others (row stride 2).
        let mut strided = DMatrix::zeros(2 * n, 4);
        strided.rows_with_step_mut(0, n, 1).copy_from(&b);
        chol.solve_in_place(&mut strided.rows_with_step_mut(0, n, 1))
            .unwrap();
        assert_eq!(strided.rows_with_step(0, n, 1), x);
        let mut wide = DMatrix::zeros(n + 3, 5);
        wide.view_mut((2, 1), (n, 4)).copy_from(&b);
        chol.solve_in_place(&mut wide.view_mut((2, 1), (n, 4)))
            .unwrap();
        assert_eq!(wide.view((2, 1), (n, 4)), x);
        assert_eq!(
            wide.row(0).norm() + wide.row(1).norm() + wide.row(n + 2).norm(),
            0.0
        );
    }
}

#[test]
fn cholesky_reads_only_the_lower_triangle() {
    let mut rng = Rng(11);
    let a = random_spd(&mut rng, 9);
    let mut garbage = a.clone();
    for j in 0..9 {
        for i in 0..j {
            garbage[(i, j)] = f64::NAN;
        }
    }
    let mut c1 = Cholesky::new(9);
    let mut c2 = Cholesky::new(9);
    c1.factor(&a).unwrap();
    c2.factor(&garbage).unwrap();
    assert_eq!(c1.l(), c2.l());
}

#[test]
fn cholesky_refuses_bad_input() {
    let mut chol = Cholesky::new(5);
    let mut b = DVector::zeros(3);
    assert!(matches!(
        chol.solve_in_place(&mut b),
        Err(LinalgError::NotFactored { .. })
    ));
    assert!(matches!(
        chol.factor(&DMatrix::identity(3, 4)),
        Err(LinalgError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        chol.factor(&DMatrix::identity(6, 6)),
        Err(LinalgError::CapacityExceeded { .. })
    ));
    // Indefinite: diag(1, 2, −1).
    let a = DMatrix::from_diagonal(&DVector::from_column_slice(&[1.0, 2.0, -1.0]));
    assert_eq!(
        chol.factor(&a),
        Err(LinalgError::NotPositiveDefinite { pivot: 2 })
    );
    assert!(!chol.is_valid());
    assert!(chol.solve_in_place(&mut b).is_err());
    // Semidefinite: [[1, 1], [1, 1]].
    let a = DMatrix::from_element(2, 2, 1.0);
    assert_eq!(
        chol.factor(&a),
        Err(LinalgError::NotPositiveDefinite { pivot: 1 })
    );
    let mut a = DMatrix::identity(4, 4);
    a[(3, 1)] = f64::NAN;
    assert!(matches!(
        chol.factor(&a),
        Err(LinalgError::NotPositiveDefinite { pivot: 3 })
    ));
    chol.factor(&DMatrix::identity(3, 3)).unwrap();
    assert!(matches!(
        chol.solve_in_place(&mut DVector::zeros(4)),
        Err(LinalgError::DimensionMismatch { .. })
    ));
    chol.factor(&DMatrix::zeros(0, 0)).unwrap();
    chol.solve_in_place(&mut DVector::zeros(0)).unwrap();
}
