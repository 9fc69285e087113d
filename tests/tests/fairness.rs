//! Other sessions on the service's keys do not change a lock-step
//! run, which stays the undisturbed in-process one bit for bit.
//!
//! - A flooding client (thousands of configuration requests under its own name, far over its
//!   rate limit, and garbage on the state, config and run keys) beside a lock-step `wall` run:
//!   its flood empties its own rate bucket only, so each of the sim's scenario changes is
//!   accepted at its time.
//! - A second session publishing well-formed states on the same key (seqs far above the
//!   sim's, without the run's token or with a wrong one): the service ignores and counts them
//!   (`rejected.state_foreign`), so they cannot take the loop over.
//!
//! Real Zenoh sessions on loopback: the service of `DemoService` (tcp on a free port,
//! multicast scouting off), the sim's link and the intruder each in a session of their own.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use pfc_cli::DemoService;
use pfc_proto::config::ConfigChange;
use pfc_proto::keys::Keys;
use pfc_proto::messages::{encode, ConfigRequest, State, PROTOCOL_VERSION};
use pfc_sim::node::{ZenohArgs, ZenohLink};
use pfc_sim::scenario::Scenario;
use pfc_tests::identity;
use zenoh::Wait;

/// The two tests one after the other: each loads both cores.
static SERIAL: Mutex<()> = Mutex::new(());

/// Configuration requests the flooder sends at least, and at most (a safeguard: it floods
/// until the run ends).
const FLOOD_MIN: u64 = 3000;
const FLOOD_MAX: u64 = 5_000_000;

/// A session of its own, connected to the service's endpoint.
fn intruder(endpoint: &str) -> zenoh::Session {
    let args = ZenohArgs {
        connect: vec![endpoint.to_string()],
        ..ZenohArgs::default()
    };
    zenoh::open(args.build().unwrap()).wait().unwrap()
}

/// Runs `wall` in lock-step over Zenoh while `disturb(endpoint, keys, stop)` runs in a thread
/// (started once the run is accepted, stopped when the run ends); returns the run and the
/// service's status after it.
fn disturbed<T: Send + 'static>(
    disturb: impl FnOnce(String, Keys, Arc<AtomicBool>) -> T + Send + 'static,
) -> (identity::Recorded, identity::Recorded, T, DemoService) {
    let scenario = Scenario::load("wall").unwrap();
    let local = identity::in_process(&scenario);
    let (sim, q0, v0) = scenario.build().unwrap();
    let service = DemoService::start(&scenario).unwrap();
    let cfg = service.link_config();
    let keys = cfg.keys.clone();
    let mut link = ZenohLink::connect(cfg, &scenario, &sim, &q0, &v0).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let thread: JoinHandle<T> = {
        let (endpoint, stop) = (service.endpoint().to_string(), stop.clone());
        std::thread::spawn(move || disturb(endpoint, keys, stop))
    };
    let remote = identity::record(&scenario, sim, &mut link);
    stop.store(true, Ordering::SeqCst);
    let out = thread.join().unwrap();
    drop(link);
    (local, remote, out, service)
}

/// What the flooder sent.
#[derive(Debug)]
struct Flood {
    config: u64,
    garbage: u64,
}

fn flood(endpoint: String, keys: Keys, stop: Arc<AtomicBool>) -> Flood {
    let session = intruder(&endpoint);
    let request = |id: u64| {
        encode(&ConfigRequest {
            version: PROTOCOL_VERSION,
            client: "flooder".into(),
            id,
            // Refused by the controller when it gets through the rate limit: the flood
            // changes nothing, so the run can be compared bit for bit.
            changes: vec![ConfigChange::SetGains {
                task: "no_such_task".into(),
                kp: 1.0,
                kd: None,
                duration: 0.0,
            }],
            t: None,
            token: None,
        })
    };
    let (mut id, mut garbage) = (0, 0);
    while id < FLOOD_MIN || (!stop.load(Ordering::SeqCst) && id < FLOOD_MAX) {
        // A burst not waited for, far over the rate limit...
        for _ in 0..100 {
            id += 1;
            session
                .get(keys.config())
                .payload(request(id))
                .callback(|_| {})
                .wait()
                .unwrap();
        }
        // ... garbage on the state, config and run keys ...
        session.put(keys.state(), "{not a state").wait().unwrap();
        for (key, payload) in [
            (keys.config(), "garbage"),
            (keys.run(), r#"{"version":1,"sim":"flooder"}"#),
        ] {
            session
                .get(key)
                .payload(payload)
                .callback(|_| {})
                .wait()
                .unwrap();
        }
        garbage += 3;
        // ... and one request waited for, so the flood goes at the service's pace.
        id += 1;
        let rx = session
            .get(keys.config())
            .payload(request(id))
            .timeout(Duration::from_secs(5))
            .wait()
            .unwrap();
        let _ = rx.recv();
    }
    session.close().wait().unwrap();
    Flood {
        config: id,
        garbage,
    }
}

#[test]
fn a_flooding_client_leaves_a_lockstep_run_bit_for_bit_unchanged() {
    let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    let (local, remote, sent, service) = disturbed(flood);
    let status = service.status().expect("the service answers its status");
    println!("flood {sent:?}; service {:?}", status.rejected);
    identity::assert_identical("wall beside a flood", &local, &remote);
    assert!(sent.config >= FLOOD_MIN && sent.garbage > 0, "{sent:?}");
    let r = &status.rejected;
    // The flood was over its limit (the sim's changes were accepted all the same), and what
    // got through was refused by the controller.
    assert!(r.config_rate_limited > 0, "{r:?}");
    assert!(r.config_refused > 0, "{r:?}");
    assert!(r.state_malformed > 0 && r.config_malformed > 0, "{r:?}");
    assert!(r.run_refused > 0, "{r:?}");
    assert!(
        status.counters.config_requests >= sent.config,
        "{:?}",
        status.counters
    );
    service.stop();
}

fn foreign_states(endpoint: String, keys: Keys, stop: Arc<AtomicBool>) -> u64 {
    let session = intruder(&endpoint);
    let publisher = session.declare_publisher(keys.state()).wait().unwrap();
    let (_, q0, v0) = Scenario::load("wall").unwrap().build().unwrap();
    let mut sent = 0;
    while !stop.load(Ordering::SeqCst) {
        // Well-formed, the robot's sizes, seqs far above the sim's: without the check, each
        // would be stepped, and the sim's next states would be stale.
        let s = State {
            version: PROTOCOL_VERSION,
            seq: 1_000_000 + sent,
            t: sent as f64 * 1e-3,
            q: q0.as_slice().to_vec(),
            v: v0.as_slice().to_vec(),
            wrenches: vec![],
            stamp_us: None,
            token: (sent % 2 == 1).then_some(sent),
        };
        publisher.put(encode(&s)).wait().unwrap();
        sent += 1;
        std::thread::sleep(Duration::from_millis(1));
    }
    session.close().wait().unwrap();
    sent
}

#[test]
fn foreign_states_are_ignored_and_counted_and_the_run_is_unchanged() {
    let _serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
    let (local, remote, sent, service) = disturbed(foreign_states);
    identity::assert_identical("wall beside a second sim", &local, &remote);
    assert!(sent >= 100, "only {sent} foreign states were published");
    // Every foreign state reaches the service (reliable transport) and is counted.
    let deadline = Instant::now() + Duration::from_secs(5);
    let status = loop {
        let status = service.status().expect("the service answers its status");
        if status.rejected.state_foreign >= sent || Instant::now() > deadline {
            break status;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    println!("{sent} foreign states; service {:?}", status.rejected);
    assert_eq!(status.rejected.state_foreign, sent, "{:?}", status.rejected);
    assert_eq!(status.rejected.state_stale_seq, 0, "{:?}", status.rejected);
    let steps = remote.summary.steps as u64;
    assert_eq!(status.counters.torques, steps, "{:?}", status.counters);
    service.stop();
}
