//! The control quality of real-time runs, not only their pacing. `wall` and `switch`
//! on the wall clock over Zenoh pass their thresholds and their real-time regression guards
//! (`metrics.real_time_regression` in the scenario: near what real time achieves on a 2-core
//! machine), with hardly a step left to the fallback:
//! - in one process, two sessions (the service node of `pfc demo`, the sim's link), as `pfc
//!   demo --real-time` runs them;
//! - in two processes, `pfc-service` and `pfc-sim --real-time`, as a robot's deployment does.
//!
//! Each run prints its figures. `PFC_RT_RUNS=N` repeats each test N times (the stress a timing test
//! gets: 20 in a row, and beside a build); `PFC_RT_JSON=DIR` writes each run's summary there:
//!
//! ```sh
//! PFC_RT_RUNS=20 PFC_RT_JSON=/tmp/rt cargo test --release --workspace --test realtime_quality -- --nocapture
//! ```
//!
//! The service and the sim talk over zenoh's low-latency transport, their default;
//! `PFC_RT_ALTERNATE=1` makes every other run on its ordinary one (`--no-low-latency`), for a
//! comparison in the same conditions, kept as `<name>-ordinary-<k>.json`.
//!
//! The loop runs at `SCHED_FIFO` priority 10 where the system allows it, as `pfc demo` and
//! `pfc-sim` do (`pfc_realtime::priority`); one test at a time, as the round trips are the test's.

use std::path::PathBuf;
use std::time::Duration;

use pfc_cli::DemoService;
use pfc_sim::node::ZenohLink;
use pfc_sim::runner::{LinkError, StepReport};
use pfc_sim::scenario::Scenario;
use pfc_tests::link::{real_time, real_time_priority, run_over_link, StepCall, Watch};
use pfc_tests::procs::{endpoint, free_port, wait_listening, Procs};
use serde_json::Value;

/// How many runs each test makes (`PFC_RT_RUNS`, default 1).
fn runs() -> usize {
    std::env::var("PFC_RT_RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
        .max(1)
}

/// Whether run `k` is on zenoh's low-latency transport (see the module's doc), and the name
/// its summary is kept under.
fn transport(name: &str, k: usize) -> (bool, String) {
    let alternate = std::env::var("PFC_RT_ALTERNATE").is_ok_and(|v| v == "1");
    if alternate && k % 2 == 1 {
        (false, format!("{name}-ordinary"))
    } else {
        (true, name.to_string())
    }
}

/// Writes `s` as `<PFC_RT_JSON>/<name>-<k>.json` when asked to.
fn keep(s: &Value, name: &str, k: usize) {
    if let Ok(dir) = std::env::var("PFC_RT_JSON") {
        let dir = PathBuf::from(dir);
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("{name}-{k}.json"));
        std::fs::write(&path, serde_json::to_string_pretty(s).unwrap()).unwrap();
    }
}

/// A number of the summary (`pfc-scenario --json`'s fields), by its JSON pointer.
fn num(s: &Value, at: &str) -> f64 {
    s.pointer(at)
        .and_then(Value::as_f64)
        .unwrap_or_else(|| panic!("no number at {at} in the summary"))
}

/// The figures of a run, one line.
fn figures(s: &Value) -> String {
    format!(
        "{}: {} normal-row force RMSE {:.5} N, force RMSE {:.5} N, COM RMSE {:.4} mm, largest force jump {:.3} N ({:.3} N off impacts); \
         torques {} stale {} (oldest {}) fallback {} (blending out {}); round trip p50 {:.0} p99 {:.0} max {:.0} us",
        s["scenario"],
        if s["passed"] == true { "passed" } else { "FAILED" },
        num(s, "/normal_force_rmse_n"),
        num(s, "/force_rmse_n"),
        num(s, "/com_rmse_mm"),
        num(s, "/max_force_jump_n"),
        num(s, "/max_force_jump_off_impact_n"),
        num(s, "/link/torques"),
        num(s, "/link/stale_torque_steps"),
        num(s, "/link/max_stale_periods"),
        num(s, "/link/fallback_steps"),
        num(s, "/link/blended_out_steps"),
        num(s, "/link/round_trip_us/p50"),
        num(s, "/link/round_trip_us/p99"),
        num(s, "/link/round_trip_us/max"),
    )
}

/// What every real-time run of a scenario must show.
fn check(s: &Value, steps: f64) {
    assert_eq!(s["link"]["mode"], "real_time");
    assert!(s["passed"] == true, "{}: {}", figures(s), s["failures"]);
    // The real-time goal: no force jump over 2 N a step, the wall's touch included (its hand
    // closes in slowly: 0.35 N in lock-step); off impacts, a few tenths at most.
    assert!(num(s, "/max_force_jump_n") <= 2.0, "{}", figures(s));
    assert!(
        num(s, "/max_force_jump_off_impact_n") <= 1.0,
        "{}",
        figures(s)
    );
    let n = |k: &str| num(s, &format!("/link/{k}"));
    assert_eq!(n("states"), steps);
    assert_eq!(
        n("torques") + n("stale_torque_steps") + n("fallback_steps"),
        steps
    );
    // A gap of over 20 ms (the service gone, as far as the sim can tell) blends the torque
    // out into the fallback: seen once in 72 runs on a 2-core machine (13 steps, the run
    // passing). More than 0.5 % of the steps is not a hiccup.
    assert!(
        n("fallback_steps") * 200.0 <= steps,
        "at most 0.5 % of the steps left to the fallback: {}",
        figures(s)
    );
    assert_eq!(n("holds"), 0.0);
    assert!((n("loop_hz") - 1000.0).abs() < 50.0, "{}", n("loop_hz"));
}

struct NoWatch;
impl Watch<ZenohLink> for NoWatch {
    fn stepped(&mut self, _: &ZenohLink, _: StepCall<'_>, _: Result<&StepReport, &LinkError>) {}
}

/// `name` in real time in this process: the service node and the sim's link, two sessions.
fn one_process(name: &str) {
    let _serial = pfc_tests::one_at_a_time();
    real_time_priority();
    let scenario = Scenario::load(name).unwrap();
    let steps = (scenario.duration * scenario.control_hz).round();
    for k in 0..runs() {
        let (low_latency, kept) = transport(&format!("{name}-one-process"), k);
        let service = DemoService::start_with(&scenario, low_latency).unwrap();
        let (s, _) = run_over_link(&scenario, real_time(service.link_config()), NoWatch, || {});
        service.stop();
        let s = serde_json::to_value(&s).unwrap();
        println!("one process ({kept}), run {k}: {}", figures(&s));
        keep(&s, &kept, k);
        check(&s, steps);
    }
}

/// `name` in real time over two processes: `pfc-service` and `pfc-sim --real-time`.
fn two_processes(name: &str) {
    let _serial = pfc_tests::one_at_a_time();
    let scenario = Scenario::load(name).unwrap();
    let steps = (scenario.duration * scenario.control_hz).round();
    for k in 0..runs() {
        let (low_latency, kept) = transport(&format!("{name}-two-processes"), k);
        let port = free_port();
        let ep = endpoint(port);
        let mut service_args = vec!["--listen", &ep, "--priority", "10"];
        let mut sim_args = vec![name, "--real-time", "--connect", &ep];
        if !low_latency {
            service_args.push("--no-low-latency");
            sim_args.push("--no-low-latency");
        }
        let mut procs = Procs::new();
        procs.spawn("pfc-service", &service_args);
        wait_listening(port);
        let json = std::env::temp_dir().join(format!("pfc-rt-{}-{port}.json", std::process::id()));
        let json_arg = json.to_string_lossy().to_string();
        sim_args.extend(["--json", &json_arg]);
        let sim = procs.spawn("pfc-sim", &sim_args);
        let status = procs.wait(sim, Duration::from_secs(60));
        let text = std::fs::read_to_string(&json)
            .unwrap_or_else(|e| panic!("no summary ({e}), status {status}:\n{}", procs.logs()));
        let _ = std::fs::remove_file(&json);
        let s: Value = serde_json::from_str(&text).unwrap();
        println!("two processes ({kept}), run {k}: {}", figures(&s));
        keep(&s, &kept, k);
        assert_eq!(
            status.success(),
            s["passed"] == true,
            "exit status {status}: {}",
            figures(&s)
        );
        check(&s, steps);
        drop(procs);
    }
}

#[test]
fn wall_in_real_time_in_one_process() {
    one_process("wall");
}

#[test]
fn switch_in_real_time_in_one_process() {
    one_process("switch");
}

#[test]
fn wall_in_real_time_in_two_processes() {
    two_processes("wall");
}

#[test]
fn switch_in_real_time_in_two_processes() {
    two_processes("switch");
}
