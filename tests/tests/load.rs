//! Load held: 50 clients watch the diagnostics and 10 clients send configuration changes at
//! 100 Hz each while the sim's loop runs at 1 kHz in real-time mode against the service, over
//! real Zenoh sessions on loopback, each party a process of its own as on a deployment: the
//! service (`pfc-service`), the sim (this test's process), the clients (this test's binary
//! again, [`load_clients_process`]) and, by default, a router between the clients and the
//! service (`pfc router`), so that the service publishes each diagnostics once (a peer writes
//! each message to every transport that subscribes: 50 copies with 50 watchers connected to
//! it). The service and the sim, the loop's two parties, run under SCHED_FIFO (as a robot's
//! controller would; `chrt`, so as root), the clients and the router at the normal priority.
//! Every request gets exactly one reply, none is applied twice, the service's counters add up,
//! and the loop misses at most `PFC_LOAD_MAX_MISSED` of its deadlines (default 1 %, the goal: it
//! held 0.1-0.9 % in the runs where the hypervisor stole under 0.5 % of the cores, and missed
//! about twice the steal otherwise: see docs/faults-and-load.md).
//! The figures (the loop, the requests, the CPU time per control step of each process and of
//! the service's threads, the service's tcp bytes per step) are printed as JSON.
//!
//! - `PFC_LOAD_SECS=N`: the run's length, s (default 3);
//! - `PFC_LOAD_WATCHERS=N`, `PFC_LOAD_WRITERS=N`: the clients (default 50 and 10);
//! - `PFC_LOAD_VIA=router|direct`: the clients connect to a router (default) or to the service;
//! - `PFC_LOAD_NICE=N`: the router and the clients run under `nice -n N` (default 0);
//! - `PFC_LOAD_RT=N`: the service and the sim run under SCHED_FIFO at priority N (`chrt`, as
//!   root; default 10; 0: the normal priority);
//! - `PFC_LOAD_WATCH_HZ=F`: the router sends each watcher the diagnostics at most F times a
//!   second (zenoh's egress downsampling; default 0, every one);
//! - `PFC_LOAD_MAX_MISSED=F`: the share of missed deadlines asserted (default 0.01);
//! - `PFC_LOAD_JSON=FILE`: the figures written there too.
//!
//! ```sh
//! PFC_LOAD_SECS=10 PFC_LOAD_JSON=load.json \
//!   cargo test --release --workspace --test load -- --nocapture
//! ```
//!
//! `tests/load_sweep.sh` runs it over watchers = 0, 10, 25, 50, direct and via the router.
//!
//! The service runs with its defaults, a rate limit of 1000 requests/s with a burst of 200 per
//! client: a client that gets `rate_limited` retries with the same id (as the reply says); a
//! retried id is still applied once.

use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::time::{Duration, Instant};

use pfc_net::ZenohArgs;
use pfc_proto::keys::Keys;
use pfc_proto::messages::{decode, StatusReply};
use pfc_sim::node::{LinkConfig, ZenohLink};
use pfc_sim::runner::{run_with, Series};
use pfc_tests::cpu::{machine, process_cpu_us, threads, threads_since, TcpSampler};
use pfc_tests::link::{real_time, wall};
use pfc_tests::loopback::session_to;
use pfc_tests::procs::{bin, endpoint, free_port, wait_listening, Proc};
use serde_json::{json, Value};

#[path = "load/clients.rs"]
mod clients;

use clients::{MARK, WRITE_HZ};

fn env<T: std::str::FromStr>(name: &str, default: T) -> T {
    match std::env::var(name) {
        Ok(s) => s
            .parse()
            .unwrap_or_else(|_| panic!("{name}={s} does not parse")),
        Err(_) => default,
    }
}

/// The clients process (`PFC_LOAD_CLIENTS` = `endpoint prefix watchers writers`): see
/// [`clients::run`].
#[test]
#[ignore = "the clients of the load test, which starts them as a process of their own"]
fn load_clients_process() {
    if let Ok(plan) = std::env::var("PFC_LOAD_CLIENTS") {
        clients::run(&plan);
    }
}

/// A child process killed when dropped.
struct Kid(Child);

impl Drop for Kid {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `program`, under `nice -n nice` unless 0.
fn command(program: &std::path::Path, nice: i32) -> Command {
    if nice == 0 {
        return Command::new(program);
    }
    let mut c = Command::new("nice");
    c.arg("-n").arg(nice.to_string()).arg(program);
    c
}

/// The clients process ([`load_clients_process`]) and its stdin and stdout.
struct Clients {
    kid: Kid,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
}

impl Clients {
    fn spawn(ep: &str, keys: &Keys, watchers: usize, writers: usize, nice: i32) -> Clients {
        let exe = std::env::current_exe().unwrap();
        let mut c = command(&exe, nice);
        c.args([
            "load_clients_process",
            "--exact",
            "--ignored",
            "--nocapture",
        ])
        .env(
            "PFC_LOAD_CLIENTS",
            format!("{ep} {} {watchers} {writers}", keys.prefix()),
        )
        .stdin(Stdio::piped())
        .stdout(Stdio::piped());
        let mut kid = Kid(c.spawn().expect("the clients process"));
        let stdin = kid.0.stdin.take().unwrap();
        let stdout = BufReader::new(kid.0.stdout.take().unwrap());
        Clients { kid, stdin, stdout }
    }

    fn send(&mut self, line: &str) {
        writeln!(self.stdin, "{line}").unwrap();
        self.stdin.flush().unwrap();
    }

    /// The rest of the clients' next line saying `word`.
    fn expect(&mut self, word: &str) -> String {
        let mut line = String::new();
        loop {
            line.clear();
            let n = self.stdout.read_line(&mut line).unwrap();
            assert!(n > 0, "the clients process ended before saying {word}");
            if let Some(rest) = line.find(MARK).map(|i| &line[i + MARK.len()..]) {
                if let Some(rest) = rest.strip_prefix(word) {
                    return rest.trim().to_string();
                }
            }
        }
    }
}

/// Every thread of `pid` under SCHED_FIFO at `priority` (`chrt`, which needs CAP_SYS_NICE).
fn realtime(pid: u32, priority: u32) {
    let ok = Command::new("chrt")
        .args(["-a", "-f", "-p", &priority.to_string(), &pid.to_string()])
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        ok,
        "chrt -a -f -p {priority} {pid} failed (PFC_LOAD_RT needs CAP_SYS_NICE)"
    );
}

fn status(session: &zenoh::Session, keys: &Keys) -> Option<StatusReply> {
    let bytes = pfc_net::query(session, &keys.status(), vec![], Duration::from_secs(2)).ok()?;
    decode(&bytes).ok()
}

#[test]
#[ignore = "deadlines under load on 2 shared cores, needs root (chrt): on 2026-12-21 behind the router under SCHED_FIFO the loop missed 0.1-0.9 % when the hypervisor stole under 0.5 % of the cores (18 and 17 of 20 runs in a row passed at 04:00 and 04:08, 4 of 5 beside a build; the others: steal of 1-7 % or the writers under 800 requests/s), about twice the steal otherwise (0 of 20 at 03:43, up to 65 % missed, 5 sims diverged); see docs/faults-and-load.md; run with --ignored"]
fn fifty_watchers_and_ten_writers_at_100_hz_while_the_loop_runs_at_1_khz() {
    let secs: f64 = env("PFC_LOAD_SECS", 3.0);
    let watchers: usize = env("PFC_LOAD_WATCHERS", 50);
    let writers: usize = env("PFC_LOAD_WRITERS", 10);
    let via: String = env("PFC_LOAD_VIA", "router".to_string());
    let nice: i32 = env("PFC_LOAD_NICE", 0);
    let max_missed: f64 = env("PFC_LOAD_MAX_MISSED", 0.01);
    let rt: u32 = env("PFC_LOAD_RT", 10);
    let watch_hz: f64 = env("PFC_LOAD_WATCH_HZ", 0.0);
    assert!(
        watch_hz == 0.0 || via == "router",
        "PFC_LOAD_WATCH_HZ needs the router"
    );
    assert!(via == "router" || via == "direct", "PFC_LOAD_VIA={via}");
    let scenario = wall(secs);
    let (sim, q0, v0) = scenario.build().unwrap();
    let keys = Keys::for_robot("coman23").unwrap();

    // The service, then the router connected to it, each a process.
    let port = free_port();
    let ep = endpoint(port);
    // Its real-time defaults off: `PFC_LOAD_RT` sets the priority (`chrt`), and CPU pollers
    // would count in the service's CPU time.
    let service = Proc::spawn(
        "pfc-service",
        &["--listen", &ep, "--priority", "0", "--no-keep-awake"],
    );
    wait_listening(port);
    let probe = session_to(&ep);
    let (router, clients_ep) = if via == "router" {
        let rport = free_port();
        let rep = endpoint(rport);
        let mut c = command(&bin("pfc"), nice);
        c.args(["router", "--listen", &rep, "--connect", &ep]);
        if watch_hz > 0.0 {
            // The router sends each face the diagnostics at most `watch_hz` times a second.
            let rule = format!(
                "downsampling:[{{messages:[\"put\"],flows:[\"egress\"],rules:[{{key_expr:\"{}\",freq:{watch_hz:?}}}]}}]",
                keys.diagnostics()
            );
            c.args(["--cfg", &rule]);
        }
        c.stdout(Stdio::null());
        let router = Kid(c.spawn().expect("the router"));
        wait_listening(rport);
        let through = session_to(&rep);
        pfc_tests::wait_until(
            "the router reaches the service",
            Duration::from_secs(10),
            || status(&through, &keys).is_some(),
        );
        (Some(router), rep)
    } else {
        (None, ep.clone())
    };
    let mut clients = Clients::spawn(&clients_ep, &keys, watchers, writers, nice);
    clients.expect("ready");
    // The loop's two parties under SCHED_FIFO when asked (the service's threads, then this
    // process's: the sim's thread and sessions inherit it), once the others are started.
    let tcp = TcpSampler::new(port);
    if rt > 0 {
        realtime(service.child.id(), rt);
        realtime(std::process::id(), rt);
    }

    // The sim, real-time at 1 kHz, a peer of the service.
    let mut cfg = LinkConfig::new(
        keys.clone(),
        ZenohArgs {
            connect: vec![ep.clone()],
            ..ZenohArgs::default()
        },
    );
    cfg.name = format!("pfc-load-sim-{}", std::process::id());
    let cfg = real_time(cfg);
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
    let mut st0 = None;
    pfc_tests::wait_until("the run starts", Duration::from_secs(20), || {
        st0 = status(&probe, &keys).filter(|s| s.counters.torques > 0);
        st0.is_some()
    });

    // The window: from the writers' start to the run's end.
    let pids = [
        ("service", Some(service.child.id())),
        ("router", router.as_ref().map(|r| r.0.id())),
        ("clients", Some(clients.kid.0.id())),
        ("sim", Some(std::process::id())),
    ];
    let cpu = || pids.map(|(_, p)| p.and_then(process_cpu_us));
    let me = std::process::id();
    let (cpu0, threads0, sim0) = (cpu(), threads(service.child.id()), threads(me));
    let machine0 = machine();
    tcp.begin();
    let st0 = st0.unwrap();
    let write_secs = (secs - 0.3 - start.elapsed().as_secs_f64()).max(0.5);
    clients.send(&format!("go {write_secs}"));
    let summary = sim_thread.join().unwrap();
    let (cpu1, threads1, sim1) = (cpu(), threads(service.child.id()), threads(me));
    let machine1 = machine();
    let tcp = tcp.finish();
    std::thread::sleep(Duration::from_millis(100));
    let st = status(&probe, &keys).expect("the service's status");
    clients.send("stop");
    let book: Value = serde_json::from_str(&clients.expect("book")).unwrap();
    drop((probe, clients, router, service));

    let steps = (st.counters.states - st0.counters.states).max(1) as f64;
    let per_step = |us: f64| (us / steps * 10.0).round() / 10.0;
    let cpu_per_step: serde_json::Map<String, Value> = pids
        .iter()
        .zip(cpu0.iter().zip(&cpu1))
        .filter_map(|((name, _), (a, b))| {
            Some((name.to_string(), json!(per_step(b.as_ref()? - a.as_ref()?))))
        })
        .collect();
    let by_thread = |before, after| -> serde_json::Map<String, Value> {
        threads_since(before, after)
            .into_iter()
            .filter(|(_, t)| t.run_us + t.wait_us > 0.0)
            .map(|(name, t)| {
                let t = json!({"run": per_step(t.run_us), "wait": per_step(t.wait_us)});
                (name, t)
            })
            .collect()
    };
    let diag_bytes = book["diagnostics_bytes"].as_f64().unwrap_or(0.0);
    let tcp = tcp.map(|sent| {
        let per_socket: Vec<f64> = sent.iter().map(|&b| (b as f64 / steps).round()).collect();
        let total: f64 = per_socket.iter().sum();
        json!({
            "bytes_per_step": total,
            "bytes_per_step_per_socket": per_socket,
            "diagnostics_bytes": diag_bytes.round(),
            "diagnostics_per_step": (diag_bytes > 0.0).then(|| (total / diag_bytes * 10.0).round() / 10.0),
        })
    });
    // The machine over the window: the share of its cores busy, idle, and stolen.
    let cores = machine0.zip(machine1).map(|(a, b)| {
        let (busy, idle, steal) = (b.busy - a.busy, b.idle - a.idle, b.steal - a.steal);
        let all = (busy + idle + steal).max(1.0);
        let share = |x: f64| (x / all * 1000.0).round() / 1000.0;
        json!({"busy": share(busy), "idle": share(idle), "steal": share(steal)})
    });
    let l = summary.link.clone().unwrap();
    let missed = l.stale_torque_steps + l.fallback_steps;
    let missed_fraction = missed as f64 / l.states as f64;
    let uptime = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let req = &book["requests"];
    let figures = json!({
        "seconds": secs,
        "watchers": watchers,
        "writers": writers,
        "writer_hz": WRITE_HZ,
        "via": via,
        "nice": nice,
        "realtime_priority": rt,
        "watch_hz": watch_hz,
        "loadavg": uptime.trim(),
        "machine": cores,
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
            "missed_fraction": missed_fraction,
            "control_step_p50_us": st.timing.p50_us,
            "control_step_p99_us": st.timing.p99_us,
        },
        "cpu_us_per_step": cpu_per_step,
        "service_threads_us_per_step": by_thread(&threads0, &threads1),
        "sim_threads_us_per_step": by_thread(&sim0, &sim1),
        "service_tcp": tcp,
        "requests": req,
        "diagnostics": {
            "published": st.counters.diagnostics,
            "dropped": st.counters.diagnostics_dropped,
            "per_watcher_min": book["per_watcher_min"],
            "per_watcher_max": book["per_watcher_max"],
        },
        "service": { "counters": st.counters, "rejected": st.rejected },
    });
    println!("{}", serde_json::to_string_pretty(&figures).unwrap());
    if let Ok(path) = std::env::var("PFC_LOAD_JSON") {
        std::fs::write(&path, serde_json::to_string_pretty(&figures).unwrap()).unwrap();
    }

    // Correctness, strictly.
    let n = |v: &Value| v.as_u64().unwrap();
    let (queries, ids, accepted) = (n(&req["sent"]), n(&req["ids"]), n(&req["accepted"]));
    let rate_limited = n(&req["rate_limited"]);
    assert_eq!(n(&req["unanswered"]), 0, "a request got no reply");
    assert_eq!(n(&req["answered_twice"]), 0, "a request was answered twice");
    assert_eq!(
        n(&req["misaddressed"]),
        0,
        "a reply named another client or id"
    );
    assert_eq!(n(&req["applied_twice"]), 0, "an id was applied twice");
    assert_eq!(req["refused_other"], json!([]));
    assert_eq!(accepted, ids, "every id applied exactly once");
    assert_eq!(accepted + rate_limited, queries);
    assert!(
        summary.refused_events.is_empty(),
        "{:?}",
        summary.refused_events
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
        n(&book["undecodable"]),
        0,
        "a watcher got diagnostics it could not decode"
    );
    // The load itself was there: about 1000 requests/s, and every watcher was served.
    let per_s = req["per_s"].as_f64().unwrap();
    assert!(
        writers == 0 || per_s > 0.8 * writers as f64 * WRITE_HZ,
        "{queries} requests at {per_s:.0}/s"
    );
    if watchers > 0 {
        assert!(
            n(&book["per_watcher_min"]) > 0,
            "a watcher got no diagnostics"
        );
    }
    // The loop.
    assert_eq!(l.states as f64, (secs * 1000.0).round());
    assert_eq!(
        l.torques + l.stale_torque_steps + l.fallback_steps,
        l.states
    );
    assert_eq!(l.resumes, 0);
    assert!((l.loop_hz - 1000.0).abs() < 50.0, "{}", l.loop_hz);
    assert!(
        missed_fraction <= max_missed,
        "{missed} of {} deadlines missed ({:.2} %, at most {:.2} % asserted): {l:?}",
        l.states,
        100.0 * missed_fraction,
        100.0 * max_missed
    );
}
