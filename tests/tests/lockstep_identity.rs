//! Lock-step over Zenoh is the in-process run, bit for bit: the same states reach the
//! controller and the same torques reach the simulator at every control step, the same
//! changes are applied at the same times, and the summaries' figures are the same.

use pfc_cli::DemoService;
use pfc_sim::node::ZenohLink;
use pfc_sim::runner::InProcess;
use pfc_sim::scenario::Scenario;
use pfc_tests::identity::{assert_identical, assert_same_bits, in_process, record, Recorded};

/// The lock-step run of `scenario` over Zenoh with a [`DemoService`].
fn over_zenoh(scenario: &Scenario) -> Recorded {
    let (sim, q0, v0) = scenario.build().unwrap();
    let service = DemoService::start(scenario).unwrap();
    let mut link = ZenohLink::connect(service.link_config(), scenario, &sim, &q0, &v0).unwrap();
    let remote = record(scenario, sim, &mut link);
    drop(link);
    service.stop();
    remote
}

fn over_zenoh_is_in_process(name: &str) {
    let scenario = Scenario::load(name).unwrap();
    assert_identical(name, &in_process(&scenario), &over_zenoh(&scenario));
}

/// A plant that is not the model (inertial errors, sensor noise and bias, encoder noise, a
/// delay, torque errors) is the sim's alone: the service sees the same measurements as the
/// in-process controller. Past the wall's first changes (0.5 s and 2 s).
#[test]
fn wall_on_an_erroneous_plant_over_zenoh_is_the_in_process_run_bit_for_bit() {
    let mut s = Scenario::load("wall").unwrap();
    s.duration = 2.5;
    s.plant = serde_json::from_str(
        r#"{"link_errors": {"mass": 0.05, "inertia": 0.1, "com_m": 0.002, "seed": 3},
            "force_noise_n": 0.5, "moment_noise_nm": 0.05, "force_bias_n": 0.3,
            "encoder_noise_rad": 1e-4, "delay_periods": 2, "torque_scale": 0.97,
            "torque_offset_nm": 0.05, "noise_seed": 1}"#,
    )
    .unwrap();
    let (sim, q0, v0) = s.build().unwrap();
    let model = s.controller_model().unwrap();
    let local = record(&s, sim, &mut InProcess::new(&s, &model, &q0, &v0).unwrap());
    assert_same_bits("wall on a plant", &local, &over_zenoh(&s));
}

#[test]
fn wall_over_zenoh_is_the_in_process_run_bit_for_bit() {
    over_zenoh_is_in_process("wall");
}

#[test]
fn switch_over_zenoh_is_the_in_process_run_bit_for_bit() {
    over_zenoh_is_in_process("switch");
}
