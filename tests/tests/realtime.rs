//! Real-time mode over Zenoh: the loop keeps the wall clock, late torques are counted, and a
//! service that dies and comes back is bridged by the sim's safe fallback (joint damping),
//! then blended back in without a torque jump above the stated bound.

use std::time::{Duration, Instant};

use pfc_cli::DemoService;
use pfc_sim::node::{LinkConfig, ZenohLink};
use pfc_sim::runner::{LinkError, StepReport, Summary};
use pfc_sim::scenario::Scenario;
use pfc_tests::link::{real_time, real_time_priority, run_over_link, wall, StepCall, Watch};

/// The torque applied at each step, and whether it was the fallback.
#[derive(Default)]
struct Taus(Vec<(Vec<f64>, bool)>);

impl Watch<ZenohLink> for Taus {
    fn stepped(&mut self, link: &ZenohLink, _: StepCall<'_>, r: Result<&StepReport, &LinkError>) {
        if let Ok(report) = r {
            self.0
                .push((report.tau.clone(), link.last_step_fell_back()));
        }
    }
}

/// Runs `scenario` in real time against `service`, calling `during` on this thread while
/// it runs.
fn run_real_time(
    scenario: &Scenario,
    cfg: LinkConfig,
    during: impl FnOnce(),
) -> (Summary, Vec<(Vec<f64>, bool)>) {
    let (summary, taus) = run_over_link(scenario, real_time(cfg), Taus::default(), during);
    (summary, taus.0)
}

#[test]
fn real_time_keeps_the_wall_clock() {
    let _serial = pfc_tests::one_at_a_time();
    // Before the first session opens, so that zenoh's threads inherit it.
    real_time_priority();
    let scenario = wall(2.0);
    let service = DemoService::start(&scenario).unwrap();
    let (s, _) = run_real_time(&scenario, service.link_config(), || {});
    service.stop();
    let l = s.link.unwrap();
    println!(
        "real-time: {l:?}, real-time factor {:.3}",
        s.realtime_factor
    );
    assert!(l.mode.is_real_time(), "{:?}", l.mode);
    assert_eq!(l.states, 2000);
    assert_eq!(
        l.torques + l.stale_torque_steps + l.fallback_steps,
        2000,
        "every step applied a torque, an older one or the fallback"
    );
    assert!(l.torques >= 1800, "most torques in time: {l:?}");
    assert!(
        (0.9..1.02).contains(&s.realtime_factor),
        "{}",
        s.realtime_factor
    );
    assert!((l.loop_hz - 1000.0).abs() < 50.0, "{}", l.loop_hz);
    assert!(l.round_trip_us.p50 > 0.0 && l.up_us.p50 > 0.0 && l.down_us.p50 > 0.0);
}

/// The largest change of a joint torque from one step to the next, from step `from` on.
fn largest_jump(taus: &[(Vec<f64>, bool)], from: usize) -> f64 {
    taus[from..]
        .windows(2)
        .flat_map(|w| w[0].0.iter().zip(&w[1].0).map(|(a, b)| (a - b).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn a_service_restart_is_bridged_by_the_fallback_and_blended_back() {
    let _serial = pfc_tests::one_at_a_time();
    // Before the first session opens, so that zenoh's threads inherit it.
    real_time_priority();
    let scenario = wall(4.0);
    let service = DemoService::start(&scenario).unwrap();
    let port = service.port();
    let cfg = service.link_config();
    let mut service = Some(service);
    let (s, taus) = run_real_time(&scenario, cfg, || {
        std::thread::sleep(Duration::from_millis(800));
        let down = Instant::now();
        service.take().unwrap().stop();
        std::thread::sleep(Duration::from_millis(200));
        service = Some(DemoService::start_on(&scenario, port, true).unwrap());
        println!("service down for {:?}", down.elapsed());
    });
    let l = s.link.clone().unwrap();
    println!("{l:?}");
    if let Some(service) = service {
        let status = service.status().unwrap();
        assert_eq!(status.counters.runs, 1, "the new service got a run");
        assert!(status.counters.torques > 500, "{:?}", status.counters);
        service.stop();
    }
    assert_eq!(l.resumes, 1);
    assert!(l.fallback_steps >= 150, "{l:?}");
    assert!(l.blended_steps >= 50, "{l:?}");
    // The outage: the longest run of fallback steps (a loaded machine may add a few
    // isolated late steps elsewhere).
    let (mut best, mut run) = ((0, 0), 0);
    for (k, (_, fell_back)) in taus.iter().enumerate() {
        run = if *fell_back { run + 1 } else { 0 };
        if run > best.1 {
            best = (k + 1 - run, run);
        }
    }
    let (outage_start, outage_len) = best;
    let resumed = outage_start + outage_len;
    println!("outage: steps {outage_start}..{resumed}");
    assert!(outage_len >= 150, "{outage_len}");
    let after = &taus[resumed..];
    assert!(after.len() > 1000, "resumed for the rest of the run");
    let late = after.iter().filter(|(_, f)| *f).count();
    assert!(
        late * 20 < after.len(),
        "{late} fallback steps after resuming"
    );
    // The blend back: over its 100 steps the torque changes by at most the bound a step.
    let jump = largest_jump(&taus[..resumed + 100], resumed - 1);
    println!("largest torque jump per step while blending back: {jump:.3} N m");
    assert!(
        jump <= 2.0,
        "resuming jumped {jump} N m in one step (bound 2 N m)"
    );
}
