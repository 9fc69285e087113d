//! The simulator's step allocates nothing: a counting global allocator proves it, with the
//! robot standing on its sole corners (implicit contacts) and in free flight (Runge-Kutta).

use pfc_sim::scenario::Scenario;
use pfc_tests::alloc::{allocations_during, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn simulator_steps_do_not_allocate() {
    let scenario = Scenario::load("wall").unwrap();
    let (mut sim, q, v) = scenario.build().unwrap();
    let tau = vec![0.5; sim.model().nv - 6];
    sim.set_torque(&tau).unwrap();
    sim.step().unwrap(); // warm up
    let standing = allocations_during(|| {
        for _ in 0..200 {
            sim.step().unwrap();
            std::hint::black_box(sim.wrench(0));
        }
    });
    assert_eq!(standing, 0, "standing: {standing} allocations");
    // Lift the robot: free flight.
    let mut q_air = q.clone();
    q_air[2] += 1.0;
    sim.set_state(&q_air, &v, 0.0).unwrap();
    let flying = allocations_during(|| {
        for _ in 0..200 {
            sim.step().unwrap();
        }
    });
    assert_eq!(flying, 0, "free flight: {flying} allocations");
}
