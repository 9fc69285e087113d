//! The linear-algebra kernels allocate nothing after construction, whatever the sizes in turn.
//!
//! A counting global allocator (per thread, so the test harness's other threads do not count)
//! wraps the system one; every input is built before counting starts.

use nalgebra::{DMatrix, DVector};
use pfc_dynamics::linalg::{Cholesky, JacobiSvd, LinalgError, Tolerance};
use pfc_tests::alloc::{allocations_in, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Deterministic entries in [−1, 1) (SplitMix64).
fn matrix(seed: u64, m: usize, n: usize) -> DMatrix<f64> {
    let mut g = pfc_tests::rng::SplitMix64(seed);
    DMatrix::from_fn(m, n, |_, _| g.uniform())
}

/// Shapes of the controller (CoMan: nv = 29, 23 actuated joints), in an order that grows and
/// shrinks both dimensions, with full-rank and rank-deficient inputs.
const SHAPES: [(usize, usize, usize); 10] = [
    (15, 29, 15),
    (2, 14, 2),
    (29, 23, 17),
    (23, 12, 12),
    (1, 29, 1),
    (40, 40, 40),
    (29, 1, 1),
    (12, 29, 6),
    (6, 6, 0),
    (29, 29, 23),
];

#[test]
fn jacobi_svd_and_its_products_do_not_allocate() {
    let mut svd = JacobiSvd::new(40, 40);
    let inputs: Vec<_> = SHAPES
        .iter()
        .enumerate()
        .map(|(k, &(m, n, r))| {
            let a = if r == 0 {
                DMatrix::zeros(m, n)
            } else {
                matrix(k as u64, m, r) * matrix(100 + k as u64, r, n)
            };
            let b = matrix(200 + k as u64, m, 3);
            let x = DMatrix::zeros(n, 3);
            let bv = DVector::from_element(m, 1.0);
            let xv = DVector::zeros(n);
            let pinv = DMatrix::zeros(n, m);
            let null = DMatrix::zeros(n, n - r);
            (a, b, x, bv, xv, pinv, null, r)
        })
        .collect();
    let mut big = DMatrix::zeros(50, 50);
    let too_big = DMatrix::zeros(41, 3);
    let mut inputs = inputs;

    for round in 0..2 {
        let (count, ()) = allocations_in(|| {
            for (a, b, x, bv, xv, pinv, null, r) in inputs.iter_mut() {
                svd.compute(&*a).unwrap();
                assert_eq!(svd.rank(), *r);
                svd.solve_min_norm(&*b, x).unwrap();
                svd.solve_min_norm(&*bv, xv).unwrap();
                svd.pinv_into(pinv).unwrap();
                let _ = svd.singular_values().sum();
                let _ = svd.u().norm() + svd.v().norm();
                let _ = svd.row_space().norm() + svd.column_space().norm();
                let _ = svd.null_space().norm();
                svd.null_space_into(null).unwrap();
                // Inputs and outputs as views into other buffers.
                let (m, n) = a.shape();
                svd.compute(&a.view((0, 0), (m, n))).unwrap();
                svd.solve_min_norm(&b.column(0), &mut big.view_mut((1, 2), (n, 1)))
                    .unwrap();
                svd.set_tolerance(Tolerance::relative(1e-8));
                svd.set_tolerance(Tolerance::DEFAULT);
            }
            // Refusals allocate nothing either.
            assert!(matches!(
                svd.compute(&too_big),
                Err(LinalgError::CapacityExceeded { .. })
            ));
            assert!(svd.solve_min_norm(&too_big, &mut big).is_err());
        });
        assert_eq!(count, 0, "round {round}: {count} allocations");
    }
}

#[test]
fn cholesky_does_not_allocate() {
    let mut chol = Cholesky::new(40);
    let inputs: Vec<_> = [29usize, 6, 40, 1, 12, 29]
        .iter()
        .enumerate()
        .map(|(k, &n)| {
            let b = matrix(300 + k as u64, n, n);
            let a = &b * b.transpose() + DMatrix::identity(n, n);
            (
                a,
                matrix(400 + k as u64, n, 5),
                DVector::from_element(n, 1.0),
            )
        })
        .collect();
    let mut inputs = inputs;
    let not_pd = -DMatrix::<f64>::identity(5, 5);
    let (count, ()) = allocations_in(|| {
        for (a, rhs, v) in inputs.iter_mut() {
            chol.factor(&*a).unwrap();
            chol.solve_in_place(rhs).unwrap();
            chol.solve_in_place(v).unwrap();
            let n = a.nrows();
            chol.solve_in_place(&mut rhs.view_mut((0, 1), (n, 2)))
                .unwrap();
            let _ = chol.l().norm();
        }
        assert!(matches!(
            chol.factor(&not_pd),
            Err(LinalgError::NotPositiveDefinite { pivot: 0 })
        ));
    });
    assert_eq!(count, 0, "{count} allocations");
}

#[test]
fn the_counter_sees_allocations() {
    let (count, v) = allocations_in(|| vec![1.0_f64; 16]);
    assert!(count >= 1 && v.len() == 16);
}
