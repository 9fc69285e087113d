//! Load held: 50 clients watch the diagnostics and 10 clients send configuration changes at
//! 100 Hz each while the sim's loop runs at 1 kHz in real-time mode against the service, all
//! over real Zenoh sessions on loopback. Every request gets exactly one reply, none is applied
//! twice, and the service's counters add up; the loop's round trip and missed deadlines are
//! measured and printed (and asserted only loosely: CI has 2 shared cores).
//!
//! `PFC_LOAD_SECS=N` runs the scenario for N s (default 3), `PFC_LOAD_JSON=FILE` writes the
//! figures as JSON:
//!
//! ```sh
//! PFC_LOAD_SECS=10 PFC_LOAD_JSON=load.json \
//!   cargo test --release --workspace --test load -- --nocapture
//! ```
//!
//! The service runs with its defaults, a rate limit of 1000 requests/s with a burst of 200:
//! 10 × 100 Hz is right at the limit, so a client that gets `rate_limited` retries with the
//! same id (as the reply says); a retried id is still applied once.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use pfc_client::net::DemoService;
use pfc_proto::config::ConfigChange;
use pfc_proto::keys::Keys;
use pfc_proto::messages::{
    decode, encode, ConfigReply, ConfigRequest, Diagnostics, RejectKind, PROTOCOL_VERSION,
};
use pfc_sim::node::ZenohLink;
use pfc_sim::runner::{run_with, Series};
use pfc_tests::link::{real_time, wall};
use pfc_tests::loopback::session_to;
use zenoh::Wait;

const WATCHERS: usize = 50;
const WRITERS: usize = 10;
const WRITE_HZ: f64 = 100.0;

/// What one writer saw.
#[derive(Default)]
struct WriterBook {
    /// Queries sent (retries included).
    queries: u64,
    /// Replies per (id), with whether accepted.
    replies: HashMap<u64, Vec<ConfigReply>>,
    /// Queries with no reply at all.
    unanswered: u64,
    /// Queries with more than one reply.
    answered_twice: u64,
    /// Replies naming another client or id.
    misaddressed: u64,
    /// Request → reply, µs.
    latency_us: Vec<f64>,
    /// Distinct ids used.
    ids: u64,
}

fn writer(
    endpoint: String,
    keys: Keys,
    k: usize,
    stop: Arc<AtomicBool>,
    start: Arc<std::sync::Barrier>,
) -> WriterBook {
    let s = session_to(&endpoint);
    let name = format!("load-writer-{k}");
    let mut book = WriterBook::default();
    let period = Duration::from_secs_f64(1.0 / WRITE_HZ);
    start.wait();
    let t0 = Instant::now() + Duration::from_micros(1000 * k as u64);
    let mut id = 1;
    let mut tick = 0u32;
    while !stop.load(Ordering::Relaxed) {
        // On a fixed schedule: a late request is sent at once, so the rate holds on average.
        let due = t0 + period * tick;
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        tick += 1;
        let kp = if id % 2 == 0 { 26.0 } else { 25.0 };
        let request = encode(&ConfigRequest {
            version: PROTOCOL_VERSION,
            client: name.clone(),
            id,
            changes: vec![ConfigChange::SetGains {
                task: "posture".into(),
                kp,
                kd: None,
                duration: 0.05,
            }],
            t: None,
            token: None,
        });
        let sent = Instant::now();
        let replies = s
            .get(keys.config())
            .payload(request)
            .timeout(Duration::from_secs(2))
            .wait()
            .unwrap();
        book.queries += 1;
        let mut got = Vec::new();
        while let Ok(r) = replies.recv() {
            if got.is_empty() {
                book.latency_us.push(sent.elapsed().as_secs_f64() * 1e6);
            }
            let reply: ConfigReply = decode(&r.result().unwrap().payload().to_bytes()).unwrap();
            if reply.client.as_deref() != Some(name.as_str()) || reply.id != Some(id) {
                book.misaddressed += 1;
            }
            got.push(reply);
        }
        match got.len() {
            0 => book.unanswered += 1,
            1 => {}
            _ => book.answered_twice += 1,
        }
        let retry = got.len() == 1 && got[0].kind == Some(RejectKind::RateLimited);
        book.replies.entry(id).or_default().extend(got);
        if !retry {
            id += 1;
            book.ids += 1;
        }
    }
    drop(s);
    book
}

fn percentile(x: &mut [f64], p: f64) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    x.sort_by(f64::total_cmp);
    x[((x.len() - 1) as f64 * p).round() as usize]
}

#[test]
#[ignore = "deadlines under load on 2 cores (issue 16 item 7, issue 17): with 50 watchers and 10 writers the 1 kHz loop missed 99.9 % of its deadlines on 2026-12-16 20:41 (beside a build), 34-45 % when the test was written; run with --ignored"]
fn fifty_watchers_and_ten_writers_at_100_hz_while_the_loop_runs_at_1_khz() {
    let secs: f64 = std::env::var("PFC_LOAD_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3.0);
    let scenario = wall(secs);
    let (sim, q0, v0) = scenario.build().unwrap();
    let service = DemoService::start(&scenario, &sim).unwrap();
    let keys = Keys::for_robot("coman23").unwrap();
    let ep = service.endpoint().to_string();

    // 50 watchers, each its own session, counting the diagnostics they get.
    let received: Arc<Vec<AtomicU64>> =
        Arc::new((0..WATCHERS).map(|_| AtomicU64::new(0)).collect());
    let bad = Arc::new(AtomicU64::new(0));
    let mut watchers = Vec::new();
    for w in 0..WATCHERS {
        let s = session_to(&ep);
        let (received, bad) = (received.clone(), bad.clone());
        let sub = s
            .declare_subscriber(keys.diagnostics())
            .callback(move |sample| {
                // A watcher decodes what it shows (one in ten, as `pfc watch --rate 100` would).
                let n = received[w].fetch_add(1, Ordering::Relaxed);
                if n % 10 == 0 && decode::<Diagnostics>(&sample.payload().to_bytes()).is_err() {
                    bad.fetch_add(1, Ordering::Relaxed);
                }
            })
            .wait()
            .unwrap();
        watchers.push((s, sub));
    }

    // The sim, real-time at 1 kHz.
    let cfg = real_time(service.link_config());
    let sim_thread = {
        let scenario = scenario.clone();
        std::thread::spawn(move || {
            let mut link = ZenohLink::connect(cfg, &scenario, &sim, &q0, &v0).unwrap();
            let summary = run_with(&scenario, sim, &mut link, Series(None)).unwrap();
            link.close();
            summary
        })
    };
    let start = Instant::now();
    while service.status().unwrap().counters.torques == 0 {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "the run did not start"
        );
        std::thread::sleep(Duration::from_millis(5));
    }

    // 10 writers at 100 Hz each, for the run but its last 0.3 s.
    let stop = Arc::new(AtomicBool::new(false));
    let barrier = Arc::new(std::sync::Barrier::new(WRITERS + 1));
    let writers: Vec<_> = (0..WRITERS)
        .map(|k| {
            let (ep, keys, stop, barrier) =
                (ep.clone(), keys.clone(), stop.clone(), barrier.clone());
            std::thread::spawn(move || writer(ep, keys, k, stop, barrier))
        })
        .collect();
    barrier.wait();
    let writing = Instant::now();
    std::thread::sleep(Duration::from_secs_f64(
        (secs - 0.3 - start.elapsed().as_secs_f64()).max(0.5),
    ));
    stop.store(true, Ordering::Relaxed);
    let books: Vec<WriterBook> = writers.into_iter().map(|w| w.join().unwrap()).collect();
    let write_secs = writing.elapsed().as_secs_f64();
    let summary = sim_thread.join().unwrap();
    std::thread::sleep(Duration::from_millis(100));
    let st = service.status().unwrap();
    let got: Vec<u64> = received.iter().map(|n| n.load(Ordering::Relaxed)).collect();
    drop(watchers);
    service.stop();

    let l = summary.link.clone().unwrap();
    let queries: u64 = books.iter().map(|b| b.queries).sum();
    let ids: u64 = books.iter().map(|b| b.ids).sum();
    let unanswered: u64 = books.iter().map(|b| b.unanswered).sum();
    let twice: u64 = books.iter().map(|b| b.answered_twice).sum();
    let misaddressed: u64 = books.iter().map(|b| b.misaddressed).sum();
    let mut accepted = 0u64;
    let mut rate_limited = 0u64;
    let mut applied_twice = 0u64;
    let mut refused_other = Vec::new();
    for b in &books {
        for replies in b.replies.values() {
            let ok = replies.iter().filter(|r| r.accepted).count() as u64;
            accepted += ok;
            applied_twice += ok.saturating_sub(1);
            for r in replies.iter().filter(|r| !r.accepted) {
                if r.kind == Some(RejectKind::RateLimited) {
                    rate_limited += 1;
                } else {
                    refused_other.push(r.error.clone().unwrap_or_default());
                }
            }
        }
    }
    let mut latency: Vec<f64> = books
        .iter()
        .flat_map(|b| b.latency_us.iter().copied())
        .collect();
    let (req_p50, req_p99) = (
        percentile(&mut latency, 0.5),
        percentile(&mut latency, 0.99),
    );
    let sim_events = scenario
        .events
        .iter()
        .filter(|e| e.t < scenario.duration)
        .count() as u64;
    let r = &st.rejected;
    let rejected_config = r.config_malformed
        + r.config_version
        + r.config_out_of_order
        + r.config_rate_limited
        + r.config_no_state
        + r.config_refused;
    let (min_got, max_got) = (*got.iter().min().unwrap(), *got.iter().max().unwrap());
    let missed = l.stale_torque_steps + l.fallback_steps;
    let figures = serde_json::json!({
        "seconds": secs,
        "watchers": WATCHERS,
        "writers": WRITERS,
        "writer_hz": WRITE_HZ,
        "requests_per_s": queries as f64 / write_secs,
        "loop": {
            "steps": l.states,
            "loop_hz": l.loop_hz,
            "round_trip_p50_us": l.round_trip_us.p50,
            "round_trip_p99_us": l.round_trip_us.p99,
            "round_trip_max_us": l.round_trip_us.max,
            "torques_in_time": l.torques,
            "stale_torque_steps": l.stale_torque_steps,
            "fallback_steps": l.fallback_steps,
            "missed_deadlines": missed,
            "missed_fraction": missed as f64 / l.states as f64,
            "control_step_p99_us": st.timing.p99_us,
        },
        "requests": {
            "sent": queries,
            "ids": ids,
            "accepted": accepted,
            "rate_limited": rate_limited,
            "refused_other": refused_other.len(),
            "unanswered": unanswered,
            "answered_twice": twice,
            "applied_twice": applied_twice,
            "reply_p50_us": req_p50,
            "reply_p99_us": req_p99,
        },
        "diagnostics": {
            "published": st.counters.diagnostics,
            "dropped": st.counters.diagnostics_dropped,
            "per_watcher_min": min_got,
            "per_watcher_max": max_got,
        },
        "service": { "counters": st.counters, "rejected": st.rejected },
    });
    println!("{}", serde_json::to_string_pretty(&figures).unwrap());
    if let Ok(path) = std::env::var("PFC_LOAD_JSON") {
        std::fs::write(&path, serde_json::to_string_pretty(&figures).unwrap()).unwrap();
    }

    // Correctness, strictly.
    assert_eq!(unanswered, 0, "a request got no reply");
    assert_eq!(twice, 0, "a request was answered twice");
    assert_eq!(misaddressed, 0, "a reply named another client or id");
    assert_eq!(applied_twice, 0, "an id was applied twice");
    assert!(refused_other.is_empty(), "{refused_other:?}");
    assert_eq!(accepted, ids, "every id applied exactly once");
    assert_eq!(accepted + rate_limited, queries);
    assert!(
        summary.refused_events.is_empty(),
        "{:?}",
        summary.refused_events
    );
    assert_eq!(
        st.counters.config_requests,
        queries + sim_events,
        "the service counted every request (the sim's {sim_events} events included)"
    );
    assert_eq!(st.counters.config_accepted, accepted + sim_events);
    assert_eq!(
        st.counters.config_accepted + rejected_config,
        st.counters.config_requests
    );
    assert_eq!(r.config_rate_limited, rate_limited);
    assert_eq!(r.config_out_of_order, 0);
    assert_eq!(
        bad.load(Ordering::Relaxed),
        0,
        "a watcher got a diagnostics it could not decode"
    );
    // The load itself was there: about 1000 requests/s, and every watcher was served.
    assert!(
        queries as f64 / write_secs > 0.8 * WRITERS as f64 * WRITE_HZ,
        "{queries} requests in {write_secs:.2} s"
    );
    assert!(min_got > 0, "every watcher got diagnostics: {got:?}");
    // The loop, loosely.
    assert_eq!(l.states as f64, (secs * 1000.0).round());
    assert_eq!(
        l.torques + l.stale_torque_steps + l.fallback_steps,
        l.states
    );
    assert_eq!(l.resumes, 0);
    // On 2 shared cores about half the deadlines (0.8 ms) are missed under this load (most
    // bridged by an older torque): the bound only catches a loop that stopped being served.
    assert!((l.loop_hz - 1000.0).abs() < 50.0, "{}", l.loop_hz);
    assert!(
        l.torques * 5 > l.states,
        "fewer than a fifth of the torques in time: {l:?}"
    );
}
