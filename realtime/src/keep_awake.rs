//! Keeping the CPUs out of their idle state while a real-time loop runs.
//!
//! A 1 kHz loop over Zenoh sleeps most of each period, and so do the CPUs. Each message then
//! wakes a thread on an idle CPU: a halted one, which on a virtual machine means the host
//! has to schedule the vCPU again. On this project's 2-vCPU development machine that wake
//! costs tens of microseconds and, at the 99th percentile, over a millisecond (see the
//! docs/realtime.md): more than the whole round trip's budget.
//!
//! The real-time practice is to forbid deep idle states while the loop runs. [`KeepAwake`]
//! does both halves of it, for as long as it lives:
//! - it holds a PM QoS request of 0 µs on `/dev/cpu_dma_latency` (what `cyclictest` does),
//!   which keeps a bare-metal CPU out of its deep C-states where a cpuidle driver honours it;
//! - it runs one poller thread per CPU, pinned there, at `SCHED_IDLE` (the user-space
//!   `idle=poll`): it spins only when its CPU has nothing else to run, so the CPU never
//!   halts, and every other thread (normal or real-time) preempts it at once. It takes no
//!   time from the loop or from anything else running; it does burn the CPUs' idle time
//!   (power, and a load of 100 % in `top`).
//!
//! Neither half needs the other: without root, the PM QoS request is refused and the
//! pollers still run; a poller whose thread cannot be made `SCHED_IDLE` exits rather than
//! spin at a normal priority. [`KeepAwake::describe`] says what was taken.

use std::fs::File;
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

/// The pollers and the PM QoS request; dropping it stops the pollers and releases the
/// request.
pub struct KeepAwake {
    stop: Arc<AtomicBool>,
    pollers: Vec<JoinHandle<()>>,
    /// The CPUs with a poller.
    cpus: Vec<usize>,
    /// The open `/dev/cpu_dma_latency` (the request lasts while it is open), or why not.
    dma_latency: Result<File, String>,
}

impl KeepAwake {
    /// Starts a poller on every CPU this process may run on, and asks for a 0 µs wake
    /// latency. Call it from any thread: each poller sets its own scheduling and affinity.
    pub fn start() -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let cpus = allowed_cpus();
        let pollers = cpus
            .iter()
            .filter_map(|&cpu| {
                let stop = stop.clone();
                std::thread::Builder::new()
                    .name(format!("pfc-awake-{cpu}"))
                    .spawn(move || poll(cpu, &stop))
                    .ok()
            })
            .collect();
        Self {
            stop,
            pollers,
            cpus,
            dma_latency: request_zero_latency(),
        }
    }

    /// What is held, in a line: e.g. `pollers on CPUs [0, 1]; cpu_dma_latency 0 µs`.
    pub fn describe(&self) -> String {
        let qos = match &self.dma_latency {
            Ok(_) => "cpu_dma_latency 0 µs".to_owned(),
            Err(why) => format!("no cpu_dma_latency request ({why})"),
        };
        format!("SCHED_IDLE pollers on CPUs {:?}; {qos}", self.cpus)
    }
}

impl Drop for KeepAwake {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for p in self.pollers.drain(..) {
            let _ = p.join();
        }
    }
}

/// One poller: pinned to `cpu`, at `SCHED_IDLE`, spinning until `stop`. It spins without a
/// pause hint, which a hypervisor may read as a spinning lock and deschedule the vCPU for.
fn poll(cpu: usize, stop: &AtomicBool) {
    if !lower_to_idle() {
        return;
    }
    pin_to(cpu);
    while !stop.load(Ordering::Relaxed) {}
}

/// Sets the calling thread to `SCHED_IDLE` (always allowed: it lowers the priority).
fn lower_to_idle() -> bool {
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: `param` is a valid sched_param for the call; pid 0 is the calling thread.
    unsafe { libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) == 0 }
}

/// Pins the calling thread to `cpu` (best effort: unpinned, the scheduler spreads the
/// pollers itself).
fn pin_to(cpu: usize) {
    // SAFETY: an all-zero cpu_set_t is the empty set; CPU_SET writes within it for any
    // `cpu` below CPU_SETSIZE, which `allowed_cpus` guarantees; pid 0 is the calling thread.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
    }
}

/// The CPUs the calling process may run on.
fn allowed_cpus() -> Vec<usize> {
    // SAFETY: an all-zero cpu_set_t is the empty set, which sched_getaffinity fills; CPU_ISSET
    // reads within it for indices below CPU_SETSIZE.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return Vec::new();
        }
        (0..libc::CPU_SETSIZE as usize)
            .filter(|&c| libc::CPU_ISSET(c, &set))
            .collect()
    }
}

/// Opens `/dev/cpu_dma_latency` and writes 0: the request stands while the file is open.
fn request_zero_latency() -> Result<File, String> {
    let mut f = File::options()
        .write(true)
        .open("/dev/cpu_dma_latency")
        .map_err(|e| e.to_string())?;
    f.write_all(&0i32.to_ne_bytes())
        .map_err(|e| e.to_string())?;
    Ok(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The scheduling policy of thread `tid`, from /proc.
    fn policy_of(tid: &str) -> i32 {
        let stat = std::fs::read_to_string(format!("/proc/self/task/{tid}/stat")).unwrap();
        // Field 41 (policy), counted after the command name's closing parenthesis.
        let after = &stat[stat.rfind(')').unwrap() + 2..];
        after.split(' ').nth(38).unwrap().parse().unwrap()
    }

    fn pollers() -> Vec<String> {
        std::fs::read_dir("/proc/self/task")
            .unwrap()
            .filter_map(|e| {
                let tid = e.unwrap().file_name().into_string().unwrap();
                let comm = std::fs::read_to_string(format!("/proc/self/task/{tid}/comm")).ok()?;
                comm.starts_with("pfc-awake-").then_some(tid)
            })
            .collect()
    }

    #[test]
    fn one_idle_class_poller_per_cpu_while_it_lives_and_none_after() {
        let awake = KeepAwake::start();
        assert!(!awake.cpus.is_empty());
        assert_eq!(awake.pollers.len(), awake.cpus.len());
        // Each poller lowers itself first thing; wait until all have.
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(5);
        loop {
            let tids = pollers();
            let idle = tids.iter().filter(|t| policy_of(t) == libc::SCHED_IDLE);
            if tids.len() == awake.cpus.len() && idle.count() == tids.len() {
                break;
            }
            assert!(std::time::Instant::now() < deadline, "pollers: {tids:?}");
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        assert!(awake.describe().starts_with("SCHED_IDLE pollers on CPUs"));
        drop(awake);
        // Joined; the kernel drops a finished thread's /proc entry a moment after the join
        // returns (seen once in a full test run).
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(1);
        while !pollers().is_empty() {
            assert!(std::time::Instant::now() < deadline, "{:?}", pollers());
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
    }
}
