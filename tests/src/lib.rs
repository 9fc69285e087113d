//! The one home of pfc's test helpers, which every crate's integration tests use as a
//! dev-dependency, and the cross-crate integration tests in `tests/tests/`.
//!
//! Always there (no Zenoh, `pfc-proto` only):
//! - [`alloc`]: the counting allocator the no-allocation tests of every crate install;
//! - [`rng`]: the one deterministic generator of the tests and benches;
//! - [`procs`]: the workspace's binaries as child processes, free ports, endpoints;
//! - [`cpu`]: what a process costs (CPU time, its threads' time on and waiting for a core, tcp
//!   bytes sent), from `/proc` and `ss`;
//! - [`relay`]: a fault-injecting tcp relay;
//! - [`fixtures`]: messages and configurations several tests build;
//! - [`credentials`]: the files of `deploy/zenoh/` and random passwords for its users;
//! - [`tls`]: certificates for the TLS deployment, made by `scripts/tls/gen_certs.sh`;
//! - [`wait_until`]; [`one_at_a_time`], for the tests of a binary that must not overlap.
//!
//! Behind features (see `Cargo.toml`): `props`, the seeded proptest runner ([`props`]);
//! `robot`, fixtures on a model and random states of one ([`random_states`]); `zenoh`, loopback session configurations and raw queries
//! ([`loopback`], with waits for remote subscribers) and a sim played by the test ([`fake_sim`],
//! [`fake_sim::Standing`]); `sim`, a scenario run over a
//! link with a tap on every step ([`link`]) and the bit-for-bit comparison of a networked
//! run with the in-process one ([`identity`]); `rerun`, an `.rrd` read back (`rrd`).

use std::time::{Duration, Instant};

pub mod cpu;
pub mod credentials;
#[cfg(feature = "zenoh")]
pub mod fake_sim;
pub mod fixtures;
#[cfg(feature = "sim")]
pub mod identity;
#[cfg(feature = "sim")]
pub mod link;
#[cfg(feature = "zenoh")]
pub mod loopback;
pub mod outside;
#[cfg(feature = "props")]
pub mod props;
#[cfg(feature = "robot")]
pub mod random_states;
pub mod relay;
#[cfg(feature = "rerun")]
pub mod rrd;
pub mod tls;

/// Holds the calling test's binary to one such test at a time while the guard lives: a
/// real-time test's timing does not survive the other tests of its binary running beside it
/// (cargo runs them in parallel threads). A test that panicked does not poison it.
pub fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// Polls `f` every 5 ms until it is true, at most `timeout`.
///
/// # Panics
/// If `f` is still false after `timeout`, naming `what` it waited for.
pub fn wait_until(what: &str, timeout: Duration, mut f: impl FnMut() -> bool) {
    let start = Instant::now();
    while !f() {
        assert!(start.elapsed() < timeout, "waited {timeout:?} for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

pub mod alloc {
    //! A counting global allocator: a test binary installs it with
    //!
    //! ```ignore
    //! #[global_allocator]
    //! static GLOBAL: pfc_tests::alloc::CountingAllocator = pfc_tests::alloc::CountingAllocator;
    //! ```
    //!
    //! and [`allocations_during`] counts what a closure allocates on the calling thread (per
    //! thread, so the test harness's other threads do not count).

    use std::alloc::{GlobalAlloc, Layout, System};
    use std::cell::Cell;

    /// Forwards to [`System`], counting allocations and reallocations per thread.
    pub struct CountingAllocator;

    thread_local! {
        static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
    }

    fn bump() {
        // `try_with`: the thread-local may already be gone while a thread shuts down.
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
    }

    // SAFETY: every call is forwarded unchanged to `System`; the counter is a const-initialised
    // thread-local `Cell`, which itself never allocates.
    unsafe impl GlobalAlloc for CountingAllocator {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            bump();
            unsafe { System.alloc(layout) }
        }

        unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
            bump();
            unsafe { System.alloc_zeroed(layout) }
        }

        unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
            bump();
            unsafe { System.realloc(ptr, layout, new_size) }
        }

        unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
            unsafe { System.dealloc(ptr, layout) }
        }
    }

    /// Allocations made so far on this thread.
    pub fn count() -> usize {
        ALLOCATIONS.with(Cell::get)
    }

    /// Allocations made on this thread while `f` runs, and its result.
    pub fn allocations_in<R>(f: impl FnOnce() -> R) -> (usize, R) {
        let before = count();
        let result = f();
        (count() - before, result)
    }

    /// Allocations made on this thread while `f` runs.
    pub fn allocations_during(f: impl FnOnce()) -> usize {
        allocations_in(f).0
    }

    /// Guards against a counter that cannot fail: one allocation counts as one. A
    /// no-allocation test binary calls it from a test of its own (the allocator is the
    /// binary's).
    ///
    /// # Panics
    /// If the counter does not see the allocation.
    pub fn assert_the_counter_counts() {
        let n = allocations_during(|| {
            let v: Vec<u8> = Vec::with_capacity(16);
            std::hint::black_box(v);
        });
        assert_eq!(n, 1);
    }
}

pub mod rng {
    //! SplitMix64: the one deterministic generator of the tests and benches, enough for test
    //! states and matrices (no `rand` dependency, the same sequence on every machine). Its
    //! draws say their range: [`uniform01`](SplitMix64::uniform01) in `[0, 1)`,
    //! [`symmetric`](SplitMix64::symmetric) in `[−1, 1)`, [`normal`](SplitMix64::normal)
    //! standard normal.

    /// The SplitMix64 generator (Steele, Lea and Flood, 2014); `.0` is its state.
    #[derive(Clone, Debug)]
    pub struct SplitMix64(pub u64);

    impl SplitMix64 {
        /// The generator whose state starts at `seed`.
        pub const fn new(seed: u64) -> Self {
            Self(seed)
        }

        /// The next 64 random bits.
        pub fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }

        /// Uniform in `[0, 1)`: the top 53 bits of one draw, `m·2⁻⁵³`.
        pub fn uniform01(&mut self) -> f64 {
            (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
        }

        /// Uniform in `[−1, 1)`: `m·2⁻⁵² − 1` from the top 53 bits `m` of one draw (exactly
        /// `2·uniform01() − 1` of the same draw).
        pub fn symmetric(&mut self) -> f64 {
            (self.next_u64() >> 11) as f64 * (2.0 / (1u64 << 53) as f64) - 1.0
        }

        /// Standard normal, by Box–Muller from two draws `u₁, u₂` of
        /// [`uniform01`](Self::uniform01): `√(−2 ln(1 − u₁))·cos(2π u₂)` (the sine of the
        /// pair is not kept).
        pub fn normal(&mut self) -> f64 {
            let (u1, u2) = (1.0 - self.uniform01(), self.uniform01());
            (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        }
    }

    #[cfg(test)]
    mod tests {
        use super::SplitMix64;

        #[test]
        fn the_stream_is_splitmix64s() {
            let mut g = SplitMix64::new(0);
            let first = [g.next_u64(), g.next_u64(), g.next_u64()];
            assert_eq!(
                first,
                [
                    0xE220_A839_7B1D_CDAF,
                    0x6E78_9E6A_A1B9_65F4,
                    0x06C4_5D18_8009_454F
                ]
            );
        }

        #[test]
        fn the_draws_keep_their_ranges_and_formulas() {
            let (mut a, mut b) = (SplitMix64::new(7), SplitMix64::new(7));
            for _ in 0..10_000 {
                let m = (a.clone().next_u64() >> 11) as f64;
                let u = a.uniform01();
                let s = b.symmetric();
                assert!((0.0..1.0).contains(&u) && (-1.0..1.0).contains(&s));
                // The forms the tests used before they shared this generator, bit for bit.
                assert_eq!(u.to_bits(), (m * (1.0 / (1u64 << 53) as f64)).to_bits());
                assert_eq!(s.to_bits(), (2.0 * u - 1.0).to_bits());
                assert_eq!(s.to_bits(), (m / (1u64 << 53) as f64 * 2.0 - 1.0).to_bits());
            }
        }
    }
}

pub mod procs {
    //! The workspace's binaries as child processes, for tests that run the service, the sim,
    //! the router and clients as separate programs.

    use std::net::TcpListener;
    use std::path::PathBuf;
    use std::process::{Child, Command, Output, Stdio};
    use std::time::{Duration, Instant};

    /// A workspace binary beside the running test (`target/<profile>/<name>`), which
    /// `cargo test --workspace` builds.
    ///
    /// # Panics
    /// If it is not there, saying how to build it.
    pub fn bin(name: &str) -> PathBuf {
        let exe = std::env::current_exe().expect("the test's path");
        let dir = exe
            .parent()
            .and_then(|d| d.parent())
            .expect("target/<profile>/deps/<test>");
        let path = dir.join(name);
        assert!(
            path.exists(),
            "{} is missing: build the workspace (cargo test --release --workspace)",
            path.display()
        );
        path
    }

    /// A tcp port free on 127.0.0.1 now.
    pub fn free_port() -> u16 {
        TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .expect("a free port")
            .port()
    }

    /// Waits (up to 10 s) until something accepts tcp connections on 127.0.0.1:`port`.
    ///
    /// # Panics
    /// If nothing does.
    pub fn wait_listening(port: u16) {
        let start = Instant::now();
        while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(
                start.elapsed() < Duration::from_secs(10),
                "nothing listens on 127.0.0.1:{port}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// `tcp/127.0.0.1:<port>`.
    pub fn endpoint(port: u16) -> String {
        format!("tcp/127.0.0.1:{port}")
    }

    /// A child process killed when dropped; its stderr goes to a file read on failure.
    pub struct Proc {
        /// The process.
        pub child: Child,
        /// What it is, for messages.
        pub name: String,
        log: PathBuf,
    }

    impl Proc {
        /// Starts `bin(name)` with `args`, stdout and stderr to a log file.
        pub fn spawn(name: &str, args: &[&str]) -> Proc {
            let log = std::env::temp_dir().join(format!(
                "pfc-test-{name}-{}-{}.log",
                std::process::id(),
                free_port()
            ));
            let file = std::fs::File::create(&log).expect("a log file");
            let child = Command::new(bin(name))
                .args(args)
                .stdout(Stdio::from(file.try_clone().expect("log")))
                .stderr(Stdio::from(file))
                .spawn()
                .unwrap_or_else(|e| panic!("starting {name}: {e}"));
            Proc {
                child,
                name: name.to_string(),
                log,
            }
        }

        /// What it printed so far.
        pub fn log(&self) -> String {
            std::fs::read_to_string(&self.log).unwrap_or_default()
        }

        /// Waits until it exits, at most `timeout`; panics with its log if it does not.
        pub fn wait(&mut self, timeout: Duration) -> std::process::ExitStatus {
            self.exit_within(timeout).unwrap_or_else(|| {
                panic!(
                    "{} did not exit within {timeout:?}:\n{}",
                    self.name,
                    self.log()
                )
            })
        }

        /// Its exit status once it exits, polled every 20 ms; `None`, and it is killed, if it
        /// has not within `timeout`.
        fn exit_within(&mut self, timeout: Duration) -> Option<std::process::ExitStatus> {
            let start = Instant::now();
            loop {
                if let Some(status) = self.child.try_wait().expect("try_wait") {
                    return Some(status);
                }
                if start.elapsed() > timeout {
                    let _ = self.child.kill();
                    return None;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
        }

        /// Stops it with SIGKILL (a crash, as far as the others can tell).
        pub fn kill(&mut self) {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }

    impl Proc {
        /// How it stands now: `running`, or how it exited.
        pub fn state(&mut self) -> String {
            match self.child.try_wait() {
                Ok(None) => "running".into(),
                Ok(Some(status)) => format!("exited: {status}"),
                Err(e) => format!("unknown: {e}"),
            }
        }
    }

    /// The processes of one test (a router, the service, the sim, …): a failure reports every
    /// one's state and log, not only the one that failed.
    #[derive(Default)]
    pub struct Procs(Vec<Proc>);

    impl Procs {
        /// No process yet.
        pub fn new() -> Self {
            Self::default()
        }

        /// Starts `bin(name)` with `args` ([`Proc::spawn`]); its index in the group.
        pub fn spawn(&mut self, name: &str, args: &[&str]) -> usize {
            self.0.push(Proc::spawn(name, args));
            self.0.len() - 1
        }

        /// Every process's name, state and log so far.
        pub fn logs(&mut self) -> String {
            let mut out = String::new();
            for p in &mut self.0 {
                let state = p.state();
                out.push_str(&format!("--- {} ({state}) ---\n{}\n", p.name, p.log()));
            }
            out
        }

        /// Waits until process `i` exits, at most `timeout`, and returns its status; panics
        /// with every process's log if it does not exit in time.
        pub fn wait(&mut self, i: usize, timeout: Duration) -> std::process::ExitStatus {
            match self.0[i].exit_within(timeout) {
                Some(status) => status,
                None => {
                    let logs = self.logs();
                    panic!(
                        "{} did not exit within {timeout:?}:\n{logs}",
                        self.0[i].name
                    )
                }
            }
        }

        /// [`Procs::wait`], and a panic with every process's log if it failed.
        pub fn wait_success(&mut self, i: usize, timeout: Duration) -> std::process::ExitStatus {
            let status = self.wait(i, timeout);
            if !status.success() {
                let logs = self.logs();
                panic!("{} failed ({status}):\n{logs}", self.0[i].name);
            }
            status
        }
    }

    impl Drop for Proc {
        fn drop(&mut self) {
            self.kill();
            let _ = std::fs::remove_file(&self.log);
        }
    }

    /// Runs `bin(name)` with `args` to completion and returns its output.
    pub fn run(name: &str, args: &[&str]) -> Output {
        Command::new(bin(name))
            .args(args)
            .output()
            .unwrap_or_else(|e| panic!("running {name}: {e}"))
    }
}
