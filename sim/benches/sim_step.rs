//! Criterion benchmarks of the simulator: one integration step of coman23 standing on its 8
//! sole corners, and one closed-loop control period (a controller step and the sim steps of
//! one 1 ms period) of the `wall` scenario. Compare with `scripts/mujoco/time_mujoco.py`.

use criterion::{criterion_group, criterion_main, Criterion};
use pfc_proto::ContactWrench;
use pfc_service::Controller;
use pfc_sim::runner::{empty_wrenches, read_wrenches};
use pfc_sim::scenario::Scenario;

fn bench(c: &mut Criterion) {
    let scenario = Scenario::load("wall").unwrap();
    let (mut sim, q0, v0) = scenario.build().unwrap();
    // Settle onto the springs with the controller, then time from there.
    let mut ctrl = Controller::new(
        scenario.controller_model().unwrap(),
        &scenario.stack,
        &q0,
        &v0,
        0.0,
    )
    .unwrap();
    let mut wrenches = empty_wrenches(&sim);
    let sub = scenario.steps_per_control();
    let mut t = 0.0;
    let period = |sim: &mut pfc_sim::Simulator,
                  ctrl: &mut Controller,
                  wrenches: &mut [ContactWrench],
                  t: &mut f64| {
        read_wrenches(sim, wrenches);
        let tau = ctrl
            .step(*t, sim.q(), sim.v(), wrenches)
            .unwrap()
            .tau
            .clone();
        sim.set_torque(tau.as_slice()).unwrap();
        sim.advance(sub).unwrap();
        *t += 1e-3;
    };
    for _ in 0..500 {
        period(&mut sim, &mut ctrl, &mut wrenches, &mut t);
    }
    let mut g = c.benchmark_group("coman23");
    // Each sample steps a fresh copy of the settled state (the torques held would, over
    // millions of steps, take the robot anywhere).
    let settled = sim.clone();
    g.bench_function("sim_step_8_contacts", |b| {
        b.iter_batched_ref(
            || settled.clone(),
            |s| s.step().unwrap(),
            criterion::BatchSize::SmallInput,
        )
    });
    g.bench_function("closed_loop_period_1ms", |b| {
        b.iter(|| period(&mut sim, &mut ctrl, &mut wrenches, &mut t))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
