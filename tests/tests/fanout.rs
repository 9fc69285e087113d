//! The service publishes each diagnostics once, whatever the number of watchers: watchers
//! behind a router cost the router, not the service. A Zenoh peer writes each
//! message to every transport with a matching subscriber, so W watchers connected to the
//! service directly cost it W copies of every diagnostics; behind `pfc router` it writes one
//! copy to the router, which writes the W.
//!
//! The test runs the wall scenario in lock-step (no deadline: the sim waits for each step's
//! torque and diagnostics) against `pfc-service`, with W client sessions watching the
//! diagnostics, connected to a router or to the service, and reads the bytes the service's
//! tcp sockets sent (`ss -tin`, [`pfc_tests::cpu::tcp_sent`]) at two steps of the run. Between
//! them, bytes per step ÷ the diagnostics' size is the copies the service writes per step;
//! the sim's own copy and its torques are in it too. The figures are printed.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use pfc_net::ZenohArgs;
use pfc_proto::keys::Keys;
use pfc_sim::node::{LinkConfig, ZenohLink};
use pfc_sim::runner::{LinkError, StepReport};
use pfc_tests::cpu::tcp_sent;
use pfc_tests::link::{run_over_link, wall, StepCall, Watch};
use pfc_tests::loopback::session_to;
use pfc_tests::procs::{endpoint, free_port, wait_listening, Proc};
use zenoh::Wait;

/// The steps between which the service's bytes are read (the run is 1.5 s at 1 kHz).
const FROM_STEP: usize = 300;
const TO_STEP: usize = 1300;

/// What the watchers received: diagnostics per watcher, and their bytes in all.
#[derive(Default)]
struct Received {
    count: Vec<AtomicU64>,
    bytes: AtomicU64,
}

/// The bytes each of the service's sockets had sent at [`FROM_STEP`] and [`TO_STEP`], and
/// what each watcher had received then.
struct Reads {
    port: u16,
    steps: usize,
    received: Arc<Received>,
    at: Vec<(BTreeMap<String, u64>, Vec<u64>)>,
}

impl Reads {
    fn read(&mut self) {
        let sent = tcp_sent(self.port).unwrap_or_else(|| {
            panic!("`ss -tinH` failed or is missing (iproute2): the test reads the service's tcp bytes sent with it")
        });
        let got = self
            .received
            .count
            .iter()
            .map(|n| n.load(Ordering::Relaxed))
            .collect();
        self.at.push((sent, got));
    }
}

impl Watch<ZenohLink> for Reads {
    fn stepped(&mut self, _: &ZenohLink, _: StepCall<'_>, r: Result<&StepReport, &LinkError>) {
        r.expect("a lock-step step");
        self.steps += 1;
        if self.steps == FROM_STEP {
            // Every watcher's subscription has reached the service before the window opens
            // (the sim waits meanwhile: lock-step).
            pfc_tests::wait_until(
                "every watcher gets diagnostics",
                Duration::from_secs(20),
                || {
                    self.received
                        .count
                        .iter()
                        .all(|n| n.load(Ordering::Relaxed) > 0)
                },
            );
            self.read();
        } else if self.steps == TO_STEP {
            self.read();
        }
    }
}

/// What one case measured.
struct Case {
    /// Bytes the service's sockets sent per step, all of them.
    bytes_per_step: f64,
    /// The service's sockets.
    sockets: usize,
    /// Diagnostics each watcher received in the window, least and most.
    per_watcher: (u64, u64),
    /// The diagnostics' mean size, bytes (0 without watchers).
    diagnostics_bytes: f64,
}

/// The wall scenario in lock-step against a new service, with `watchers` client sessions
/// watching the diagnostics, through a new router if `via_router`.
fn run_case(watchers: usize, via_router: bool) -> Case {
    let keys = Keys::for_robot("coman23").unwrap();
    let port = free_port();
    let ep = endpoint(port);
    let _service = Proc::spawn("pfc-service", &["--listen", &ep]);
    wait_listening(port);
    let (_router, watch_ep) = if via_router {
        let rport = free_port();
        let rep = endpoint(rport);
        let router = Proc::spawn("pfc", &["router", "--listen", &rep, "--connect", &ep]);
        wait_listening(rport);
        (Some(router), rep)
    } else {
        (None, ep.clone())
    };

    let received = Arc::new(Received {
        count: (0..watchers).map(|_| AtomicU64::new(0)).collect(),
        bytes: AtomicU64::new(0),
    });
    let sessions: Vec<_> = (0..watchers)
        .map(|w| {
            let s = session_to(&watch_ep);
            let received = received.clone();
            let sub = s
                .declare_subscriber(keys.diagnostics())
                .callback(move |sample| {
                    received.count[w].fetch_add(1, Ordering::Relaxed);
                    let n = sample.payload().len() as u64;
                    received.bytes.fetch_add(n, Ordering::Relaxed);
                })
                .wait()
                .unwrap();
            (s, sub)
        })
        .collect();

    let mut cfg = LinkConfig::new(
        keys,
        ZenohArgs {
            connect: vec![ep.clone()],
            ..ZenohArgs::default()
        },
    );
    cfg.name = format!("pfc-fanout-sim-{}", std::process::id());
    let reads = Reads {
        port,
        steps: 0,
        received: received.clone(),
        at: Vec::new(),
    };
    let (summary, reads) = run_over_link(&wall(1.5), cfg, reads, || {});
    drop(sessions);
    assert!(
        summary.refused_events.is_empty(),
        "{:?}",
        summary.refused_events
    );
    let [(sent0, got0), (sent1, got1)] = &reads.at[..] else {
        panic!(
            "the run ended before step {TO_STEP} ({} steps)",
            reads.steps
        )
    };
    // The same sockets at both reads: none opened or closed in the window.
    assert_eq!(
        sent0.keys().collect::<Vec<_>>(),
        sent1.keys().collect::<Vec<_>>(),
        "the service's sockets changed in the window"
    );
    let steps = (TO_STEP - FROM_STEP) as f64;
    let bytes: u64 = sent1.iter().map(|(k, b)| b - sent0[k]).sum();
    let in_window: Vec<u64> = got1.iter().zip(got0).map(|(b, a)| b - a).collect();
    let total: u64 = received
        .count
        .iter()
        .map(|n| n.load(Ordering::Relaxed))
        .sum();
    Case {
        bytes_per_step: bytes as f64 / steps,
        sockets: sent1.len(),
        per_watcher: (
            in_window.iter().copied().min().unwrap_or(0),
            in_window.iter().copied().max().unwrap_or(0),
        ),
        diagnostics_bytes: received.bytes.load(Ordering::Relaxed) as f64 / total.max(1) as f64,
    }
}

#[test]
fn the_service_writes_each_diagnostics_once_behind_a_router_whatever_the_watchers() {
    let routed_0 = run_case(0, true);
    let routed_1 = run_case(1, true);
    let routed_50 = run_case(50, true);
    let direct_50 = run_case(50, false);
    let size = routed_50.diagnostics_bytes;
    assert!(size > 1000.0, "diagnostics of {size} bytes");
    let copies = |c: &Case| c.bytes_per_step / size;
    let steps = (TO_STEP - FROM_STEP) as u64;
    let cases = [
        ("router, 0 watchers", &routed_0),
        ("router, 1 watcher", &routed_1),
        ("router, 50 watchers", &routed_50),
        ("direct, 50 watchers", &direct_50),
    ];
    for (name, c) in cases {
        println!(
            "{name}: the service sent {:.0} bytes/step on {} sockets = {:.2} diagnostics of {size:.0} bytes; each watcher got {}-{} of the window's {steps}",
            c.bytes_per_step,
            c.sockets,
            copies(c),
            c.per_watcher.0,
            c.per_watcher.1
        );
    }
    // Every watcher was served: the router's cases are not vacuous.
    for (name, c) in &cases[1..] {
        assert!(
            c.per_watcher.0 >= steps * 9 / 10,
            "{name}: a watcher got {} diagnostics of {steps}",
            c.per_watcher.0
        );
    }
    // The service's sockets: the sim and the router, or the sim and each watcher.
    for (_, c) in &cases[..3] {
        assert_eq!(c.sockets, 2);
    }
    assert_eq!(direct_50.sockets, 51);
    // Behind the router: the sim's copy (and its torques) without a watcher, one more for the
    // router with any, the same with 50 as with 1.
    assert!(copies(&routed_0) <= 1.5, "{:.2}", copies(&routed_0));
    let router_copy = copies(&routed_1) - copies(&routed_0);
    assert!((router_copy - 1.0).abs() <= 0.1, "{router_copy:.2}");
    let more = copies(&routed_50) - copies(&routed_1);
    assert!(
        more.abs() <= 0.1,
        "{more:.2} copies more with 50 than with 1"
    );
    // Directly, one copy per watcher: the same measurement fails with the router removed.
    let direct = copies(&direct_50) - copies(&routed_0);
    assert!(direct >= 49.5, "{direct:.2} copies for 50 direct watchers");
}
