//! Faults survived, each over real Zenoh sessions on loopback: the sim restarting mid-run,
//! the router restarting under a real-time loop, a network that delays, stalls and cuts
//! (through the fault-injecting relay of `pfc_tests::relay`), and a client vanishing in the
//! middle of a request. Nothing panics, the loop goes on or resumes, and every fault shows in
//! the service's status or the sim's link summary. (A service restart is in `realtime.rs`.)

use std::time::{Duration, Instant};

use pfc_cli::DemoService;
use pfc_proto::config::ConfigChange;
use pfc_proto::keys::Keys;
use pfc_proto::messages::{
    decode, encode, ConfigReply, ConfigRequest, RejectKind, StatusReply, PROTOCOL_VERSION,
};
use pfc_sim::node::{LinkConfig, Mode, ZenohArgs, ZenohLink};
use pfc_sim::runner::{ControlLink, LinkError, StepReport, Summary};
use pfc_sim::scenario::Scenario;
use pfc_tests::identity::{assert_same_bits, record_over_link};
use pfc_tests::link::{real_time, run_over_link, wall, StepCall, Watch};
use pfc_tests::loopback::session_to;
use pfc_tests::procs::{endpoint, free_port, run, wait_listening, Proc};
use pfc_tests::relay::{Dir, Relay};
use pfc_tests::wait_until;
use zenoh::Wait;

/// Whether each step applied the fallback.
#[derive(Default)]
struct FellBack(Vec<bool>);

impl Watch<ZenohLink> for FellBack {
    fn stepped(
        &mut self,
        link: &ZenohLink,
        step: StepCall<'_>,
        _: Result<&StepReport, &LinkError>,
    ) {
        let f = link.last_step_fell_back();
        if std::env::var_os("PFC_FAULTS_DEBUG").is_some() && self.0.last() != Some(&f) {
            let l = link.summary().unwrap();
            eprintln!(
                "step {} t {:.3}: fallback {f} (holds {}, resumes {})",
                self.0.len(),
                step.t,
                l.holds,
                l.resumes
            );
        }
        self.0.push(f);
    }
}

/// The wall scenario's robot standing, without its events: a resumed run replays the changes
/// applied so far from the moment it resumes, so after a long outage the scenario's timed
/// hand contact would come before the hand reached the wall; a fault test is about the link.
fn standing(duration: f64) -> Scenario {
    let mut s = wall(duration);
    s.events.clear();
    s
}

/// Runs `scenario` over `cfg` (its pacing as given) on a thread, calling `during` on this
/// one meanwhile; the summary and, per step, whether it fell back.
fn run_link(scenario: &Scenario, cfg: LinkConfig, during: impl FnOnce()) -> (Summary, Vec<bool>) {
    let (summary, fell_back) = run_over_link(scenario, cfg, FellBack::default(), during);
    (summary, fell_back.0)
}

/// A link configuration reaching `endpoint` in `mode`.
fn link_to(endpoint: &str, mode: Option<Mode>) -> LinkConfig {
    let zenoh = ZenohArgs {
        mode,
        connect: vec![endpoint.to_string()],
        ..ZenohArgs::default()
    };
    let mut cfg = LinkConfig::new(Keys::for_robot("coman23").unwrap(), zenoh);
    cfg.name = format!("pfc-faults-sim-{}", std::process::id());
    cfg
}

fn status(service: &DemoService) -> StatusReply {
    service.status().expect("the service runs")
}

/// The fallback steps in the last `n` steps.
fn late_in_last(fell_back: &[bool], n: usize) -> usize {
    fell_back[fell_back.len() - n..]
        .iter()
        .filter(|f| **f)
        .count()
}

// ------------------------------------------------------------------------------------------
// (a) The sim restarts mid-run.

#[test]
fn a_restarted_sim_gets_a_new_run_and_its_sequence_numbers_are_answered() {
    let _serial = pfc_tests::one_at_a_time();
    let scenario = wall(3.5);
    let service = DemoService::start(&scenario).unwrap();
    let ep = service.endpoint().to_string();

    // The first sim: a pfc-sim process in lock-step, killed (SIGKILL) in the middle of its run.
    let mut first = Proc::spawn("pfc-sim", &["wall", "--connect", &ep]);
    wait_until("the first sim's torques", Duration::from_secs(20), || {
        status(&service).counters.torques >= 800
    });
    first.kill();
    // The service notices that the states stopped. Only then are its counts final: a state
    // the killed sim sent just before it died may still be on its way (one was, on
    // 2026-12-21: 4301 torques counted for 4300).
    wait_until(
        "the service to see the states stop",
        Duration::from_secs(2),
        || status(&service).stale,
    );
    let after_kill = status(&service);
    let first_torques = after_kill.counters.torques;
    let first_last_seq = after_kill.last_state.as_ref().unwrap().seq;
    println!("first sim killed after {first_torques} torques (last seq {first_last_seq})");
    assert_eq!(after_kill.counters.runs, 1);

    // The second sim starts from the scenario's initial state, seq 0 again.
    let second = record_over_link(&scenario, service.link_config(), || {});
    let s = &second.summary;
    let l = s.link.clone().unwrap();
    let st = status(&service);
    println!(
        "second run: passed {}, force RMSE {:.4} N, {l:?}\nstatus: {:?} {:?}",
        s.passed, s.force_rmse_n, st.counters, st.rejected
    );
    assert_eq!(st.counters.runs, 2, "the restarted sim started a new run");
    assert_eq!(l.states, 3500);
    assert_eq!(l.torques, 3500, "every new seq (from 0) answered");
    assert_eq!(st.counters.torques, first_torques + 3500);
    assert_eq!(st.last_state.as_ref().unwrap().seq, 3499);
    assert_eq!(
        st.rejected.state_stale_seq, 0,
        "the new seqs are below the old run's {first_last_seq} but none counted stale"
    );
    assert_eq!(st.counters.holds, 0);
    assert!(!st.stale);
    service.stop();
    // And it is the run a fresh service gives, bit for bit: every step's state and torque,
    // every change and its acceptance, the summary's figures.
    let fresh_service = DemoService::start(&scenario).unwrap();
    let fresh = record_over_link(&scenario, fresh_service.link_config(), || {});
    fresh_service.stop();
    assert!(
        !fresh.applied.is_empty() && fresh.applied.iter().all(|(_, r)| r.is_ok()),
        "the scenario's changes before 3.5 s, each accepted: {:?}",
        fresh.applied
    );
    assert_same_bits("the restarted sim's run", &fresh, &second);
}

// ------------------------------------------------------------------------------------------
// (b) The router restarts mid-run.

#[test]
fn a_router_restart_is_bridged_by_the_fallback_and_the_run_resumes() {
    let _serial = pfc_tests::one_at_a_time();
    let port = free_port();
    let router_ep = endpoint(port);
    let mut router = Proc::spawn("pfc", &["router", "--listen", &router_ep]);
    wait_listening(port);
    let retry = "connect/retry:{period_init_ms:50,period_max_ms:200,period_increase_factor:2}";
    let client = ["--mode", "client", "--connect", router_ep.as_str()];
    let mut service_args = client.to_vec();
    service_args.extend(["--cfg", retry]);
    let service = Proc::spawn("pfc-service", &service_args);

    let scenario = standing(3.0);
    let cfg = real_time(link_to(&router_ep, Some(Mode::Client)));
    let mut down_for = Duration::ZERO;
    let (s, fell_back) = run_link(&scenario, cfg, || {
        std::thread::sleep(Duration::from_millis(900));
        let down = Instant::now();
        router.kill();
        std::thread::sleep(Duration::from_millis(150));
        router = Proc::spawn("pfc", &["router", "--listen", &router_ep]);
        wait_listening(port);
        down_for = down.elapsed();
    });
    let l = s.link.clone().unwrap();
    println!("router down for {down_for:?}; {l:?}");
    let mut args = vec!["status", "--json"];
    args.extend(client);
    let out = run("pfc", &args);
    assert!(
        out.status.success(),
        "status through the new router: {}\nservice:\n{}",
        String::from_utf8_lossy(&out.stderr),
        service.log()
    );
    let st: StatusReply = decode(&out.stdout).unwrap();
    println!("status: {:?} {:?}", st.counters, st.rejected);
    assert_eq!(l.states, 3000, "the loop kept its clock through the outage");
    assert_eq!(
        l.resumes, 1,
        "the sim resumed once the service was reachable again"
    );
    assert!(l.fallback_steps >= 100, "{l:?}");
    assert_eq!(
        l.torques + l.stale_torque_steps + l.fallback_steps,
        3000,
        "every step applied a torque, an older one or the fallback"
    );
    assert!(
        late_in_last(&fell_back, 1000) < 500,
        "the last second is mostly the service's (a loaded machine adds late steps)"
    );
    assert_eq!(st.counters.runs, 2, "the resumed run");
    assert_eq!(st.rejected.state_stale_seq, 0);
    assert!(st.counters.torques >= 1000, "{:?}", st.counters);
    let log = service.log();
    assert!(
        log.contains("stale"),
        "the service said the states stopped:\n{log}"
    );
    assert!(!log.contains("panick"), "{log}");
}

// ------------------------------------------------------------------------------------------
// (c) Delayed, stalled and cut connections, through a relay.

#[test]
fn delays_beyond_the_deadline_are_counted_stale_then_fallback_and_a_stall_too() {
    let _serial = pfc_tests::one_at_a_time();
    let scenario = wall(2.5);
    let service = DemoService::start(&scenario).unwrap();
    let relay = Relay::to_port(service.port());
    let cfg = real_time(link_to(&relay.endpoint(), None));
    let (s, fell_back) = run_link(&scenario, cfg, || {
        wait_until("the run", Duration::from_secs(10), || {
            status(&service).counters.torques > 0
        });
        std::thread::sleep(Duration::from_millis(300));
        // 0.7 ms each way: a round trip of about 1.5 to 2 periods, past the 0.8-period
        // deadline; then 4 ms each way: both within the 20 periods an older torque may
        // stand in.
        relay.set_delay(Duration::from_micros(700));
        std::thread::sleep(Duration::from_millis(300));
        relay.set_delay(Duration::from_millis(4));
        std::thread::sleep(Duration::from_millis(100));
        // 15 ms each way: no torque is recent enough, the fallback.
        relay.set_delay(Duration::from_millis(15));
        std::thread::sleep(Duration::from_millis(150));
        relay.set_delay(Duration::ZERO);
        std::thread::sleep(Duration::from_millis(300));
        // A stall of 80 ms towards the sim: nothing arrives, then it all arrives late.
        relay.set_stall(Dir::Down, true);
        std::thread::sleep(Duration::from_millis(80));
        relay.set_stall(Dir::Down, false);
    });
    let l = s.link.clone().unwrap();
    let st = status(&service);
    println!(
        "{l:?}\nrelay {:?}\nstatus: {:?} {:?}",
        relay.stats(),
        st.counters,
        st.rejected
    );
    assert_eq!(l.states, 2500);
    assert!(l.stale_torque_steps >= 150, "older torques stood in: {l:?}");
    assert!(
        l.fallback_steps >= 120,
        "the 15 ms delay and the stall: {l:?}"
    );
    assert_eq!(l.resumes, 0, "the session never dropped");
    assert_eq!(relay.stats().accepted, 1);
    assert!(late_in_last(&fell_back, 500) < 50);
    // The service answered every state: lateness is the network's, not a lost state.
    assert_eq!(st.counters.states, 2500);
    assert_eq!(st.counters.torques, 2500);
    assert_eq!(st.rejected.state_stale_seq, 0);
    service.stop();
}

#[test]
fn a_cut_connection_is_reconnected_and_the_run_resumes() {
    let _serial = pfc_tests::one_at_a_time();
    let scenario = standing(2.5);
    let service = DemoService::start(&scenario).unwrap();
    let relay = Relay::to_port(service.port());
    let cfg = real_time(link_to(&relay.endpoint(), None));
    let (s, fell_back) = run_link(&scenario, cfg, || {
        wait_until("the run", Duration::from_secs(10), || {
            status(&service).counters.torques > 0
        });
        std::thread::sleep(Duration::from_millis(600));
        relay.set_down(true);
        assert_eq!(relay.cut(), 1);
        std::thread::sleep(Duration::from_millis(250));
        relay.set_down(false);
    });
    let l = s.link.clone().unwrap();
    let st = status(&service);
    println!(
        "{l:?}\nrelay {:?}\nstatus: {:?} {:?}",
        relay.stats(),
        st.counters,
        st.rejected
    );
    let r = relay.stats();
    assert_eq!(r.cut, 1);
    assert!(r.accepted >= 2, "the sim reconnected: {r:?}");
    assert_eq!(l.states, 2500);
    assert_eq!(l.resumes, 1, "{l:?}");
    assert!(l.fallback_steps >= 200, "{l:?}");
    assert!(
        late_in_last(&fell_back, 800) < 400,
        "the end of the run is mostly the service's (a loaded machine adds late steps)"
    );
    assert_eq!(st.counters.runs, 2, "the resumed run");
    assert_eq!(st.rejected.state_stale_seq, 0);
    assert!(
        st.counters.states < 2500,
        "the states sent while cut are lost"
    );
    service.stop();
}

#[test]
fn in_lock_step_a_delay_only_slows_the_loop() {
    let _serial = pfc_tests::one_at_a_time();
    let scenario = wall(0.6);
    let service = DemoService::start(&scenario).unwrap();
    let direct = record_over_link(&scenario, service.link_config(), || {});
    let relay = Relay::to_port(service.port());
    relay.set_delay(Duration::from_millis(1));
    let delayed = record_over_link(&scenario, link_to(&relay.endpoint(), None), || {});
    let (a, b) = (
        direct.summary.link.clone().unwrap(),
        delayed.summary.link.clone().unwrap(),
    );
    println!("direct {a:?}\ndelayed {b:?}");
    assert_eq!(b.torques, 600);
    assert_eq!(b.holds, 0);
    assert!(b.round_trip_us.p50 >= 2000.0, "{b:?}");
    assert!(b.loop_hz < 500.0, "{}", b.loop_hz);
    // Bit for bit the same run, only slower: every step's state and torque, the change at
    // 0.5 s and its acceptance, the summary's figures.
    assert!(
        !direct.applied.is_empty() && direct.applied.iter().all(|(_, r)| r.is_ok()),
        "{:?}",
        direct.applied
    );
    assert_same_bits("the delayed run", &direct, &delayed);
    service.stop();
}

// ------------------------------------------------------------------------------------------
// (d) A client disconnects in the middle of a request.

fn wait_for_service(s: &zenoh::Session, keys: &Keys) {
    wait_until("the service's token", Duration::from_secs(5), || {
        let replies = s
            .liveliness()
            .get(keys.alive_service())
            .timeout(Duration::from_millis(200))
            .wait()
            .unwrap();
        replies.recv().is_ok_and(|r| r.result().is_ok())
    });
}

fn request(client: &str, id: u64, kp: f64) -> Vec<u8> {
    encode(&ConfigRequest {
        version: PROTOCOL_VERSION,
        client: client.into(),
        id,
        changes: vec![ConfigChange::SetGains {
            task: "posture".into(),
            kp,
            kd: None,
            duration: 0.1,
        }],
        t: None,
        token: None,
    })
}

/// Every reply to one configuration request.
fn configure(s: &zenoh::Session, keys: &Keys, payload: Vec<u8>) -> Vec<ConfigReply> {
    let replies = s
        .get(keys.config())
        .payload(payload)
        .timeout(Duration::from_secs(2))
        .wait()
        .unwrap();
    let mut out = Vec::new();
    while let Ok(r) = replies.recv() {
        out.push(decode(&r.result().unwrap().payload().to_bytes()).unwrap());
    }
    out
}

#[test]
fn a_client_vanishing_mid_request_leaves_the_service_serving() {
    let _serial = pfc_tests::one_at_a_time();
    // No scenario events: the sim's own requests would count too.
    let scenario = standing(2.0);
    let service = DemoService::start(&scenario).unwrap();
    let keys = Keys::for_robot("coman23").unwrap();
    let cfg = real_time(service.link_config());
    let (s, _) = run_link(&scenario, cfg, || {
        wait_until("the run", Duration::from_secs(10), || {
            status(&service).counters.torques > 0
        });
        let before = status(&service).counters;

        // A client through the relay sends a request; its reply is held back by the relay,
        // and the connection is cut (the client gone) before the reply gets through.
        let relay = Relay::to_port(service.port());
        let a = session_to(&relay.endpoint());
        wait_for_service(&a, &keys);
        relay.set_stall(Dir::Down, true);
        let pending = a
            .get(keys.config())
            .payload(request("flaky", 1, 26.0))
            .timeout(Duration::from_millis(800))
            .wait()
            .unwrap();
        wait_until(
            "the request to reach the service",
            Duration::from_secs(2),
            || status(&service).counters.config_requests == before.config_requests + 1,
        );
        assert_eq!(relay.cut(), 1);
        assert!(
            pending.recv().is_err(),
            "the reply never reached the client"
        );
        drop(a);

        // Raw tcp connections cut mid-handshake: nothing, half a frame, garbage.
        for bytes in [&b""[..], &[0x20, 0x00, 0x01][..], &[0xff; 4096][..]] {
            use std::io::Write;
            let mut raw = std::net::TcpStream::connect(("127.0.0.1", service.port())).unwrap();
            let _ = raw.write_all(bytes);
            drop(raw);
        }

        // The same client, back: its retry is recognised (applied once, not twice), its
        // next request is applied.
        let b = session_to(service.endpoint());
        wait_for_service(&b, &keys);
        let retry = configure(&b, &keys, request("flaky", 1, 26.0));
        assert_eq!(retry.len(), 1);
        assert_eq!(
            retry[0].kind,
            Some(RejectKind::OutOfOrder),
            "{:?}",
            retry[0]
        );
        let next = configure(&b, &keys, request("flaky", 2, 27.0));
        assert_eq!(next.len(), 1);
        assert!(next[0].accepted, "{:?}", next[0]);
        // And another client.
        let c = session_to(service.endpoint());
        wait_for_service(&c, &keys);
        let other = configure(&c, &keys, request("other", 1, 25.0));
        assert!(other.len() == 1 && other[0].accepted, "{other:?}");

        let after = status(&service);
        println!(
            "before {before:?}\nafter {:?} {:?}",
            after.counters, after.rejected
        );
        assert_eq!(after.counters.config_requests, before.config_requests + 4);
        assert_eq!(after.counters.config_accepted, before.config_accepted + 3);
        assert_eq!(after.rejected.config_out_of_order, 1);
        assert_eq!(after.rejected.config_malformed, 0);
        let posture = after
            .config
            .as_ref()
            .and_then(|c| c.tasks.iter().find(|t| t.name == "posture"))
            .map(|t| t.kp);
        // Ramping from 27 to 25, the last accepted gain.
        assert!(
            posture.is_some_and(|kp| (25.0..27.0).contains(&kp)),
            "{posture:?}"
        );
    });
    let l = s.link.unwrap();
    println!("{l:?}");
    assert_eq!(l.states, 2000);
    assert_eq!(l.resumes, 0, "the sim's session was not disturbed");
    // Our status query travels on its own connection and may overtake the sim's last states
    // (a loaded machine queues them): every one of them is counted once it is through.
    wait_until(
        "the service to count every state",
        Duration::from_secs(10),
        || status(&service).counters.states >= 2000,
    );
    assert_eq!(status(&service).counters.states, 2000);
    service.stop();
}
