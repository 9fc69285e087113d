//! Criterion benchmarks of the allocation-free decomposition on the controller's shapes: [`Cod`]
//! doing what a level of the hierarchy or the torque solve does with it (decompose, solve
//! `x = A⁺ b` for one right-hand side, build the null-space basis), and nalgebra's SVD (which
//! allocates) doing the same as a yardstick.
//!
//! `cargo bench -p pfc-dynamics --bench linalg`; the medians are in
//! `target/criterion/<group>/<bench>/new/estimates.json`. On a loaded machine run it several
//! times and compare medians.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::{DMatrix, DVector};
use pfc_dynamics::linalg::Cod;
use std::hint::black_box;
use std::time::Duration;

/// Deterministic entries in [−1, 1) (SplitMix64).
fn matrix(seed: u64, m: usize, n: usize) -> DMatrix<f64> {
    let mut g = pfc_tests::rng::SplitMix64(seed);
    DMatrix::from_fn(m, n, |_, _| g.symmetric())
}

/// `(m, n, rank)`: task and constraint Jacobians on CoMan (nv = 29), full row rank, the
/// supporting-row solves of the torque law, and one rank-deficient level.
const SHAPES: [(usize, usize, usize); 6] = [
    (15, 29, 15),
    (12, 29, 12),
    (2, 14, 2),
    (23, 12, 12),
    (6, 12, 6),
    (15, 29, 9),
];

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("linalg");
    g.warm_up_time(Duration::from_millis(500));
    g.measurement_time(Duration::from_secs(2));
    for (k, &(m, n, r)) in SHAPES.iter().enumerate() {
        let a = if r == m.min(n) {
            matrix(k as u64, m, n)
        } else {
            matrix(k as u64, m, r) * matrix(100 + k as u64, r, n)
        };
        let b = DVector::from_fn(m, |i, _| (i as f64 * 0.7).sin());
        let mut x = DVector::zeros(n);
        let label = if r == m.min(n) {
            format!("{m}x{n}")
        } else {
            format!("{m}x{n}_rank{r}")
        };

        g.bench_function(BenchmarkId::new("nalgebra_svd", &label), |bch| {
            bch.iter(|| {
                let svd = black_box(&a).clone().svd(true, true);
                let cut = 1e-10 * svd.singular_values.max();
                let rank = svd.rank(cut);
                let x = svd.solve(&b, cut).unwrap();
                // The null-space basis: the right singular vectors past the rank.
                let null = svd.v_t.as_ref().map(|vt| vt[(vt.nrows() - 1, 0)]);
                black_box((rank, null, x[0]))
            })
        });
        let mut cod = Cod::new(m, n);
        g.bench_function(BenchmarkId::new("cod", &label), |bch| {
            bch.iter(|| {
                cod.compute(black_box(&a)).unwrap();
                cod.solve_min_norm(&b, &mut x).unwrap();
                let rank = cod.rank();
                let null = cod.null_space();
                black_box((rank, null.get(0).copied(), x[0]))
            })
        });
        g.bench_function(BenchmarkId::new("cod_compute_only", &label), |bch| {
            bch.iter(|| {
                cod.compute(black_box(&a)).unwrap();
                black_box(cod.rank())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
