//! Lock-step over Zenoh is the in-process run, bit for bit: the same states reach the
//! controller and the same torques reach the simulator at every control step, the same
//! changes are applied at the same times, and the summaries' figures are the same.

use pfc_client::net::DemoService;
use pfc_sim::node::ZenohLink;
use pfc_sim::scenario::Scenario;
use pfc_tests::identity::{assert_identical, in_process, record};

fn over_zenoh_is_in_process(name: &str) {
    let scenario = Scenario::load(name).unwrap();
    let local = in_process(&scenario);
    let (sim, q0, v0) = scenario.build().unwrap();
    let service = DemoService::start(&scenario, &sim).unwrap();
    let mut link = ZenohLink::connect(service.link_config(), &scenario, &sim, &q0, &v0).unwrap();
    let remote = record(&scenario, sim, &mut link);
    drop(link);
    service.stop();
    assert_identical(name, &local, &remote);
}

#[test]
fn wall_over_zenoh_is_the_in_process_run_bit_for_bit() {
    over_zenoh_is_in_process("wall");
}

#[test]
fn switch_over_zenoh_is_the_in_process_run_bit_for_bit() {
    over_zenoh_is_in_process("switch");
}
