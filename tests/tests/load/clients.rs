//! The clients of the load test, in a process of their own (the test's binary again,
//! `load_clients_process`): 50 watchers of the diagnostics and 10 writers of configuration
//! changes, talking to the test on stdin and stdout.

use std::collections::HashMap;
use std::io::Write;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use pfc_proto::config::ConfigChange;
use pfc_proto::keys::Keys;
use pfc_proto::messages::{
    decode, encode, ConfigReply, ConfigRequest, Diagnostics, RejectKind, PROTOCOL_VERSION,
};
use pfc_tests::loopback::session_to;
use serde_json::{json, Value};
use zenoh::Wait;

/// Each writer's rate, requests/s.
pub const WRITE_HZ: f64 = 100.0;
/// The marker of the clients process's lines to the test.
pub const MARK: &str = "PFC-LOAD ";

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

/// The writers' books in one JSON object (what the test asserts on).
fn tally(books: &[WriterBook], write_secs: f64) -> Value {
    let sum = |f: fn(&WriterBook) -> u64| books.iter().map(f).sum::<u64>();
    let (mut accepted, mut rate_limited, mut applied_twice) = (0u64, 0u64, 0u64);
    let mut refused_other = Vec::new();
    for replies in books.iter().flat_map(|b| b.replies.values()) {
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
    let mut latency: Vec<f64> = books.iter().flat_map(|b| b.latency_us.clone()).collect();
    json!({
        "sent": sum(|b| b.queries),
        "per_s": sum(|b| b.queries) as f64 / write_secs,
        "ids": sum(|b| b.ids),
        "accepted": accepted,
        "rate_limited": rate_limited,
        "refused_other": refused_other,
        "unanswered": sum(|b| b.unanswered),
        "answered_twice": sum(|b| b.answered_twice),
        "misaddressed": sum(|b| b.misaddressed),
        "applied_twice": applied_twice,
        "reply_p50_us": percentile(&mut latency, 0.5),
        "reply_p99_us": percentile(&mut latency, 0.99),
    })
}

/// The clients process, given `endpoint prefix watchers writers`. It opens the
/// watchers' sessions, says `ready`, starts the writers at `go SECS` (for SECS s), and at
/// `stop` says what every client saw (`book JSON`), all on stdin and stdout.
pub fn run(plan: &str) {
    let plan: Vec<&str> = plan.split_whitespace().collect();
    let (ep, keys) = (plan[0].to_string(), Keys::new(plan[1]).unwrap());
    let (watchers, writers): (usize, usize) = (plan[2].parse().unwrap(), plan[3].parse().unwrap());
    let mut stdin = std::io::stdin().lines();
    let mut expect = |word: &str| loop {
        let line = stdin.next().expect("the test's next line").unwrap();
        if let Some(rest) = line.strip_prefix(word) {
            return rest.trim().to_string();
        }
    };
    let say = |what: &str| {
        let mut out = std::io::stdout().lock();
        writeln!(out, "{MARK}{what}").unwrap();
        out.flush().unwrap();
    };

    // The watchers, each its own session, counting the diagnostics they get.
    let received: Arc<Vec<AtomicU64>> =
        Arc::new((0..watchers).map(|_| AtomicU64::new(0)).collect());
    let (bad, bytes) = (Arc::new(AtomicU64::new(0)), Arc::new(AtomicU64::new(0)));
    let mut sessions = Vec::new();
    for w in 0..watchers {
        let s = session_to(&ep);
        let (received, bad, bytes) = (received.clone(), bad.clone(), bytes.clone());
        let sub = s
            .declare_subscriber(keys.diagnostics())
            .callback(move |sample| {
                // A watcher decodes what it shows (one in ten, as `pfc watch --rate 100` would).
                let n = received[w].fetch_add(1, Ordering::Relaxed);
                bytes.fetch_add(sample.payload().len() as u64, Ordering::Relaxed);
                if n % 10 == 0 && decode::<Diagnostics>(&sample.payload().to_bytes()).is_err() {
                    bad.fetch_add(1, Ordering::Relaxed);
                }
            })
            .wait()
            .unwrap();
        sessions.push((s, sub));
    }
    say("ready");
    let write_secs: f64 = expect("go").parse().unwrap();

    let stop = Arc::new(AtomicBool::new(false));
    let barrier = Arc::new(std::sync::Barrier::new(writers + 1));
    let handles: Vec<_> = (0..writers)
        .map(|k| {
            let (ep, keys, stop, barrier) =
                (ep.clone(), keys.clone(), stop.clone(), barrier.clone());
            std::thread::spawn(move || writer(ep, keys, k, stop, barrier))
        })
        .collect();
    barrier.wait();
    let writing = Instant::now();
    std::thread::sleep(Duration::from_secs_f64(write_secs));
    stop.store(true, Ordering::Relaxed);
    let books: Vec<WriterBook> = handles.into_iter().map(|w| w.join().unwrap()).collect();
    let write_secs = writing.elapsed().as_secs_f64();
    expect("stop");
    let got: Vec<u64> = received.iter().map(|n| n.load(Ordering::Relaxed)).collect();
    drop(sessions);
    let total: u64 = got.iter().sum();
    let book = json!({
        "write_secs": write_secs,
        "requests": tally(&books, write_secs),
        "per_watcher_min": got.iter().min().copied().unwrap_or(0),
        "per_watcher_max": got.iter().max().copied().unwrap_or(0),
        "undecodable": bad.load(Ordering::Relaxed),
        "diagnostics_bytes": bytes.load(Ordering::Relaxed) as f64 / total.max(1) as f64,
    });
    say(&format!("book {book}"));
}
