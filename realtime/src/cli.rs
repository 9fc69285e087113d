//! The command line's real-time flags ([`RealTimeCli`]): one set, with one set of defaults,
//! for every program that runs the control loop (`pfc-service`, `pfc-sim`, `pfc demo`).

use crate::keep_awake::KeepAwake;
use crate::priority;

/// The `SCHED_FIFO` priority of a real-time loop's threads by default: above every normal
/// thread, below the kernel's own real-time threads (see [`priority::realtime`]).
pub const DEFAULT_PRIORITY: i32 = 10;

/// The real-time flags of `pfc-service`, `pfc-sim` and `pfc demo` (`#[command(flatten)]`
/// it), with the same defaults on each: what the real-time loop needs, each measured to
/// help it (the README's "Real time over Zenoh"), so a real-time run is at its best
/// without a flag and each flag turns one part off.
///
/// - `--priority 10` ([`DEFAULT_PRIORITY`]): the loop's threads under `SCHED_FIFO`, where the
///   system allows it ([`priority::realtime`]; `--priority 0`: the normal priority);
/// - the CPUs kept awake ([`KeepAwake`]: a `SCHED_IDLE` poller per CPU and a 0 µs PM QoS
///   request; `--no-keep-awake` lets them idle);
/// - zenoh's low-latency transport between the service and the sim
///   (`pfc_net::ZenohArgs::low_latency`; `--no-low-latency`: the
///   ordinary one).
///
/// The transport applies to every run. The priority and the CPUs kept awake apply to a
/// real-time run: `pfc-sim` and `pfc demo` take them for a `--real-time` run only (a
/// lock-step run gives the same figures whatever its timing). `pfc-service` cannot tell one
/// run from the other (a run request does not say how the sim paces it), so it takes them
/// from its start for as long as it serves, ready for a real-time run; `--priority 0
/// --no-keep-awake` makes it an ordinary process (its defaults before these flags were
/// shared).
#[derive(clap::Args, Clone, Debug, PartialEq, Eq)]
pub struct RealTimeCli {
    /// Real time: run the loop's threads at this `SCHED_FIFO` priority, where the system
    /// allows it (0: the normal priority).
    #[arg(long, default_value_t = DEFAULT_PRIORITY)]
    pub priority: i32,
    /// Real time: let the CPUs idle (by default pollers at `SCHED_IDLE` keep them awake, so
    /// that no message waits for a CPU to wake: see the README).
    #[arg(long)]
    pub no_keep_awake: bool,
    /// Zenoh's ordinary transport between the service and the sim (by default its
    /// low-latency one, on links to peers that ask for it too: each message is written by the
    /// thread that puts it; QoS off; see the README's "Real time over Zenoh").
    #[arg(long)]
    pub no_low_latency: bool,
}

impl Default for RealTimeCli {
    /// The command line's defaults.
    fn default() -> Self {
        Self {
            priority: DEFAULT_PRIORITY,
            no_keep_awake: false,
            no_low_latency: false,
        }
    }
}

impl RealTimeCli {
    /// Whether to keep the CPUs awake (not `--no-keep-awake`).
    pub fn keep_awake(&self) -> bool {
        !self.no_keep_awake
    }

    /// Whether to ask for zenoh's low-latency transport (not `--no-low-latency`).
    pub fn low_latency(&self) -> bool {
        !self.no_low_latency
    }

    /// Sets the calling thread's `SCHED_FIFO` priority to `--priority` unless it is 0, and
    /// says on stderr, after `program`, what was taken or why not (the program goes on at
    /// its normal priority). Call it before any session or runtime thread exists, so that
    /// they all inherit it.
    pub fn raise_priority(&self, program: &str) {
        if self.priority > 0 {
            match priority::realtime(self.priority) {
                Ok(()) => eprintln!("{program}: SCHED_FIFO priority {}", self.priority),
                Err(e) => eprintln!("{program}: {e}"),
            }
        }
    }

    /// Keeps the CPUs awake for as long as the result lives, unless `--no-keep-awake`, and
    /// says on stderr, after `program`, what was held.
    pub fn start_keep_awake(&self, program: &str) -> Option<KeepAwake> {
        let awake = self.keep_awake().then(KeepAwake::start)?;
        eprintln!("{program}: keeping the CPUs awake: {}", awake.describe());
        Some(awake)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        rt: RealTimeCli,
    }

    #[test]
    fn the_command_line_defaults_are_the_real_time_loops() {
        let rt = Cli::parse_from(["p"]).rt;
        assert_eq!(rt, RealTimeCli::default());
        assert_eq!(rt.priority, 10);
        assert!(rt.keep_awake() && rt.low_latency());
        let rt = Cli::parse_from([
            "p",
            "--priority",
            "0",
            "--no-keep-awake",
            "--no-low-latency",
        ])
        .rt;
        assert_eq!(rt.priority, 0);
        assert!(!rt.keep_awake() && !rt.low_latency());
    }
}
