//! Criterion benchmarks of every algorithm on `coman23` (nq = 30, nv = 29).
//!
//! As in `scripts/bench_pinocchio/bench.cpp` (Pinocchio's C++ on the same model and machine),
//! the calls cycle through 100 random states: joints uniform in ±1.5 rad, a random base pose,
//! `v`, `a` and `τ` standard normal (`τ` × 10), and the statistic to read is the same: the
//! **median** over samples of the mean time per call.
//!
//! The samples are short and of equal length (flat sampling, 1000 samples of about 1 ms in
//! 1 s), like bench.cpp's batches: on a machine shared with other jobs, a long sample always
//! includes time spent descheduled, a short one mostly not, so the median stays the cost of a
//! call rather than a share of the CPU. Compare with `scripts/bench_pinocchio/result.json`;
//! docs/speed.md's "Dynamics speed" table does.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode};
use nalgebra::{DMatrix, DVector};
use pfc_dynamics::*;
use pfc_tests::rng::SplitMix64;

const STATES: usize = 100;

struct State {
    q: DVector<f64>,
    v: DVector<f64>,
    a: DVector<f64>,
    tau: DVector<f64>,
}

fn states(model: &Model) -> Vec<State> {
    let mut rng = SplitMix64::new(42);
    (0..STATES)
        .map(|_| {
            let mut q = model.neutral();
            for k in 0..3 {
                q[k] = 3.0 * rng.uniform01() - 1.5;
            }
            let quat: Vec<f64> = (0..4).map(|_| rng.normal()).collect();
            let n = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
            for k in 0..4 {
                q[3 + k] = quat[k] / n;
            }
            for k in 7..model.nq {
                q[k] = 3.0 * rng.uniform01() - 1.5;
            }
            let v = DVector::from_fn(model.nv, |_, _| rng.normal());
            let a = DVector::from_fn(model.nv, |_, _| rng.normal());
            let tau = DVector::from_fn(model.nv, |_, _| 10.0 * rng.normal());
            State { q, v, a, tau }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let model = models::coman23();
    assert!(model.has_free_flyer() && model.nv == 29);
    let mut data = Data::new(&model);
    let s = states(&model);
    let frame = model.frame_id("r_sole").unwrap();
    let mut jac = DMatrix::zeros(6, model.nv);
    let mut k = 0;
    let mut next = move || {
        k = (k + 1) % STATES;
        k
    };
    let mut g = c.benchmark_group("coman23");
    g.sampling_mode(SamplingMode::Flat)
        .sample_size(1000)
        .measurement_time(Duration::from_secs(1))
        .warm_up_time(Duration::from_millis(500))
        .nresamples(10_000);
    // Pinocchio: rnea
    g.bench_function("rnea", |b| {
        b.iter(|| {
            let x = &s[next()];
            black_box(rnea(&model, &mut data, &x.q, &x.v, &x.a)[0])
        })
    });
    // Pinocchio: nonLinearEffects
    g.bench_function("nonlinear_effects", |b| {
        b.iter(|| {
            let x = &s[next()];
            black_box(nonlinear_effects(&model, &mut data, &x.q, &x.v)[0])
        })
    });
    // Pinocchio: computeGeneralizedGravity
    g.bench_function("generalized_gravity", |b| {
        b.iter(|| black_box(generalized_gravity(&model, &mut data, &s[next()].q)[0]))
    });
    // Pinocchio: crba
    g.bench_function("crba", |b| {
        b.iter(|| black_box(crba(&model, &mut data, &s[next()].q)[(0, 0)]))
    });
    // Pinocchio: aba
    g.bench_function("aba", |b| {
        b.iter(|| {
            let x = &s[next()];
            black_box(aba(&model, &mut data, &x.q, &x.v, &x.tau)[0])
        })
    });
    // Pinocchio: forwardKinematics(q, v, a)
    g.bench_function("forward_kinematics_acc", |b| {
        b.iter(|| {
            let x = &s[next()];
            forward_kinematics_acc(&model, &mut data, &x.q, &x.v, &x.a);
            black_box(data.a[1].linear.x)
        })
    });
    // Pinocchio: computeJointJacobians
    g.bench_function("compute_joint_jacobians", |b| {
        b.iter(|| black_box(compute_joint_jacobians(&model, &mut data, &s[next()].q)[(0, 0)]))
    });
    // Pinocchio: getFrameJacobian (LOCAL_WORLD_ALIGNED), on the joint Jacobians of one state
    compute_joint_jacobians(&model, &mut data, &s[0].q);
    g.bench_function("frame_jacobian", |b| {
        b.iter(|| {
            frame_jacobian(
                &model,
                &data,
                frame,
                ReferenceFrame::LocalWorldAligned,
                &mut jac,
            );
            black_box(jac[(0, 0)])
        })
    });
    // Pinocchio: jacobianCenterOfMass
    g.bench_function("jacobian_center_of_mass", |b| {
        b.iter(|| black_box(jacobian_center_of_mass(&model, &mut data, &s[next()].q)[(0, 0)]))
    });
    // No Pinocchio counterpart: what a controller step needs.
    g.bench_function("kinematics_for_control", |b| {
        b.iter(|| {
            let x = &s[next()];
            kinematics_for_control(&model, &mut data, &x.q, &x.v);
            black_box(data.a[1].linear.x)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
