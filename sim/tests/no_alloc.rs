//! The simulator's step allocates nothing: a counting global allocator proves it, with the
//! robot standing on its sole corners (implicit contacts) and in free flight (Runge-Kutta),
//! and on a plant with every option on (perturbed model, sensing, torque errors).

use pfc_proto::ContactWrench;
use pfc_sim::plant::{LinkErrors, PlantConfig, Sensing};
use pfc_sim::runner::{empty_wrenches, read_wrenches};
use pfc_sim::scenario::Scenario;
use pfc_sim::Simulator;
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

/// A plant with every option on: the simulator on a perturbed (and explicitly named) robot,
/// and the sensing (noise, bias, encoder noise, delay, torque errors) of each period.
#[test]
fn a_perturbed_plant_and_its_sensing_do_not_allocate() {
    let mut scenario = Scenario::load("wall").unwrap();
    scenario.plant = PlantConfig {
        robot: Some("coman23".into()),
        link_errors: Some(LinkErrors {
            mass: 0.1,
            inertia: 0.1,
            com_m: 0.003,
            seed: 5,
        }),
        force_noise_n: 0.5,
        moment_noise_nm: 0.05,
        force_bias_n: 0.3,
        encoder_noise_rad: 1e-4,
        delay_periods: 4,
        torque_scale: 0.95,
        torque_offset_nm: 0.1,
        noise_seed: 2,
    };
    let (mut sim, _, _) = scenario.build().unwrap();
    let mut wrenches = empty_wrenches(&sim);
    let tau = vec![0.5; sim.model().nv - 6];
    let mut sensing = Sensing::new(&scenario.plant, sim.q(), sim.v(), &wrenches, tau.len());
    let mut period = |sim: &mut Simulator, wrenches: &mut [ContactWrench], k: usize| {
        read_wrenches(sim, wrenches);
        let given = sensing.measure(k as f64 * 1e-3, sim.q(), sim.v(), wrenches);
        std::hint::black_box(given.wrenches[0].force);
        sim.set_torque(sensing.applied(&tau)).unwrap();
        sim.step().unwrap();
    };
    period(&mut sim, &mut wrenches, 0); // warm up
    let n = allocations_during(|| {
        for k in 1..200 {
            period(&mut sim, &mut wrenches, k);
        }
    });
    assert_eq!(n, 0, "plant: {n} allocations");
}
