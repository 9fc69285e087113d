//! What a process costs, from Linux's `/proc` and `ss`: its CPU time, each thread's time on a
//! core and waiting for one, and the bytes a listener's tcp sockets sent. The load test divides them by
//! the control steps of a window to say where the time goes.

use std::collections::BTreeMap;
use std::process::Command;

/// Clock ticks per second of `/proc/<pid>/stat` (`getconf CLK_TCK`: 100 on Linux).
const TICKS_PER_S: f64 = 100.0;

/// The fields after the command's name in a `stat` line (the name may hold spaces).
fn stat_fields(text: &str) -> Option<Vec<&str>> {
    let after = &text[text.rfind(')')? + 1..];
    Some(after.split_whitespace().collect())
}

/// CPU time (user + system) of process `pid`, all its threads, the ended ones included, µs
/// (10 ms resolution).
pub fn process_cpu_us(pid: u32) -> Option<f64> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let f = stat_fields(&text)?;
    // utime and stime are fields 14 and 15 of stat, 12th and 13th after the name.
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / TICKS_PER_S * 1e6)
}

/// The machine's CPU time so far, all cores (`/proc/stat`), in ticks: busy (user, nice,
/// system, irq, softirq), idle (idle, iowait), and stolen by the hypervisor.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MachineTimes {
    /// Ticks running something.
    pub busy: f64,
    /// Ticks idle.
    pub idle: f64,
    /// Ticks the hypervisor gave another guest (a virtual machine's cores are not its own).
    pub steal: f64,
}

/// The [`MachineTimes`] now, or `None` when `/proc/stat` is not there.
pub fn machine() -> Option<MachineTimes> {
    let text = std::fs::read_to_string("/proc/stat").ok()?;
    let line = text.lines().find(|l| l.starts_with("cpu "))?;
    let t: Vec<f64> = line
        .split_whitespace()
        .skip(1)
        .map(|x| x.parse().unwrap_or(0.0))
        .collect();
    let at = |i: usize| t.get(i).copied().unwrap_or(0.0);
    Some(MachineTimes {
        busy: at(0) + at(1) + at(2) + at(5) + at(6),
        idle: at(3) + at(4),
        steal: at(7),
    })
}

/// One thread's scheduler times so far (`/proc/<pid>/task/<tid>/schedstat`), µs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ThreadTimes {
    /// On a core.
    pub run_us: f64,
    /// Runnable, waiting for a core.
    pub wait_us: f64,
}

/// The live threads of `pid`, summed by name with the trailing digits and separators cut
/// (zenoh's `rx-0` and `rx-1` are `rx`, tokio's workers `tokio-runtime-worker`).
pub fn threads(pid: u32) -> BTreeMap<String, ThreadTimes> {
    let mut out = BTreeMap::<String, ThreadTimes>::new();
    let Ok(dir) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return out;
    };
    for task in dir.flatten() {
        let path = task.path();
        let name = std::fs::read_to_string(path.join("comm")).unwrap_or_default();
        let name = name
            .trim()
            .trim_end_matches(|c: char| c.is_ascii_digit() || c == '-' || c == '_' || c == ':');
        let Ok(sched) = std::fs::read_to_string(path.join("schedstat")) else {
            continue;
        };
        let mut ns = sched
            .split_whitespace()
            .map(|x| x.parse::<f64>().unwrap_or(0.0));
        let (run, wait) = (ns.next().unwrap_or(0.0), ns.next().unwrap_or(0.0));
        let t = out.entry(name.to_string()).or_default();
        t.run_us += run / 1e3;
        t.wait_us += wait / 1e3;
    }
    out
}

/// The difference of two [`threads`] samples, per name (threads started in between counted
/// from zero).
pub fn threads_since(
    before: &BTreeMap<String, ThreadTimes>,
    after: &BTreeMap<String, ThreadTimes>,
) -> BTreeMap<String, ThreadTimes> {
    after
        .iter()
        .map(|(name, a)| {
            let b = before.get(name).copied().unwrap_or_default();
            let d = ThreadTimes {
                run_us: (a.run_us - b.run_us).max(0.0),
                wait_us: (a.wait_us - b.wait_us).max(0.0),
            };
            (name.clone(), d)
        })
        .collect()
}

/// The established tcp sockets whose local port is `port` (what a listener accepted: a
/// server's side of its connections), named by their peer addresses, and the bytes each sent
/// so far (`ss -tin`), or `None` when `ss` is not there.
pub fn tcp_sent(port: u16) -> Option<BTreeMap<String, u64>> {
    let filter = format!("( sport = :{port} )");
    let out = Command::new("ss").args(["-tinH", &filter]).output().ok()?;
    if !out.status.success() {
        return None;
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let mut sockets = BTreeMap::new();
    let mut mine: Option<String> = None;
    for line in text.lines() {
        // A socket's line (state, queues, local and peer addresses), then its details on an
        // indented line.
        if !line.starts_with(char::is_whitespace) {
            mine = line.split_whitespace().nth(4).map(str::to_string);
            continue;
        }
        if let Some(name) = mine.take() {
            let sent = line
                .split_whitespace()
                .find_map(|w| w.strip_prefix("bytes_sent:"))
                .and_then(|n| n.parse::<u64>().ok());
            sockets.insert(name, sent.unwrap_or(0));
        }
    }
    Some(sockets)
}

/// Samples [`tcp_sent`] from `port` every 100 ms on a thread of its own, from
/// [`TcpSampler::begin`] to [`TcpSampler::finish`], so that the bytes of a socket closed
/// before the end still count. The thread is started by [`TcpSampler::new`], before the
/// caller's threads change their scheduling (a real-time policy would pass to `ss`).
pub struct TcpSampler {
    begin: std::sync::mpsc::Sender<()>,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    thread: std::thread::JoinHandle<Option<BTreeMap<String, (u64, u64)>>>,
}

impl TcpSampler {
    /// A sampler of `port`, waiting for [`TcpSampler::begin`].
    pub fn new(port: u16) -> TcpSampler {
        use std::sync::atomic::{AtomicBool, Ordering};
        let stop = std::sync::Arc::new(AtomicBool::new(false));
        let (begin, begun) = std::sync::mpsc::channel::<()>();
        let thread = {
            let stop = stop.clone();
            std::thread::spawn(move || {
                begun.recv().ok()?;
                // Per socket: bytes at the first and at the last sample.
                let mut seen = BTreeMap::<String, (u64, u64)>::new();
                loop {
                    let done = stop.load(Ordering::Relaxed);
                    for (name, bytes) in tcp_sent(port)? {
                        seen.entry(name).or_insert((bytes, bytes)).1 = bytes;
                    }
                    if done {
                        return Some(seen);
                    }
                    std::thread::sleep(std::time::Duration::from_millis(100));
                }
            })
        };
        TcpSampler {
            begin,
            stop,
            thread,
        }
    }

    /// Starts sampling.
    pub fn begin(&self) {
        let _ = self.begin.send(());
    }

    /// Stops sampling: the bytes each socket sent while sampled, largest first (`None` without
    /// `ss`, or if it never began).
    pub fn finish(self) -> Option<Vec<u64>> {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        drop(self.begin);
        let seen = self.thread.join().ok()??;
        let mut sent: Vec<u64> = seen.values().map(|(a, b)| b.saturating_sub(*a)).collect();
        sent.sort_unstable_by(|a, b| b.cmp(a));
        Some(sent)
    }
}
