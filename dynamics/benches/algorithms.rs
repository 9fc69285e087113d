//! Criterion benchmarks of every algorithm on `coman23` (nq = 30, nv = 29), random states.
//! Compare with `scripts/bench_pinocchio.sh` (Pinocchio's C++ on the same model and machine).

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, DVector};
use pfc_dynamics::*;
use std::hint::black_box;

fn state(model: &Model) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
    let mut q = model.neutral();
    for (k, x) in q.iter_mut().enumerate().skip(7) {
        *x = 0.3 * ((k as f64) * 1.7).sin();
    }
    let (qx, qw) = (0.2f64.sin(), 0.2f64.cos());
    q[3] = qx;
    q[6] = qw;
    let v = DVector::from_fn(model.nv, |i, _| ((i as f64) * 0.9).cos());
    let a = DVector::from_fn(model.nv, |i, _| ((i as f64) * 1.3).sin());
    (q, v, a)
}

fn bench(c: &mut Criterion) {
    let model = models::coman23();
    let mut data = Data::new(&model);
    let (q, v, a) = state(&model);
    let frame = model.frame_id("r_sole").unwrap();
    let mut jac = DMatrix::zeros(6, model.nv);
    let mut g = c.benchmark_group("coman23");
    g.bench_function("rnea", |b| {
        b.iter(|| black_box(rnea(&model, &mut data, &q, &v, &a)[0]))
    });
    g.bench_function("nonlinear_effects", |b| {
        b.iter(|| black_box(nonlinear_effects(&model, &mut data, &q, &v)[0]))
    });
    g.bench_function("generalized_gravity", |b| {
        b.iter(|| black_box(generalized_gravity(&model, &mut data, &q)[0]))
    });
    g.bench_function("crba", |b| {
        b.iter(|| black_box(crba(&model, &mut data, &q)[(0, 0)]))
    });
    g.bench_function("aba", |b| {
        b.iter(|| black_box(aba(&model, &mut data, &q, &v, &a)[0]))
    });
    g.bench_function("forward_kinematics_acc", |b| {
        b.iter(|| forward_kinematics_acc(&model, &mut data, &q, &v, &a))
    });
    g.bench_function("compute_joint_jacobians", |b| {
        b.iter(|| black_box(compute_joint_jacobians(&model, &mut data, &q)[(0, 0)]))
    });
    compute_joint_jacobians(&model, &mut data, &q);
    g.bench_function("frame_jacobian", |b| {
        b.iter(|| {
            frame_jacobian(
                &model,
                &data,
                frame,
                ReferenceFrame::LocalWorldAligned,
                &mut jac,
            )
        })
    });
    g.bench_function("jacobian_center_of_mass", |b| {
        b.iter(|| black_box(jacobian_center_of_mass(&model, &mut data, &q)[(0, 0)]))
    });
    g.bench_function("kinematics_for_control", |b| {
        b.iter(|| kinematics_for_control(&model, &mut data, &q, &v))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
