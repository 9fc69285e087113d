//! Running a control loop in real time on Linux, for every pfc program that runs one
//! (`pfc-service`, `pfc-sim`, `pfc demo`):
//!
//! - [`priority::realtime`]: `SCHED_FIFO` for the loop's threads, where the system allows it;
//! - [`KeepAwake`]: the CPUs kept out of their idle state while a real-time loop runs
//!   (idle-class pollers, and a PM QoS request);
//! - [`RealTimeCli`]: the command line's real-time flags (`--priority`, `--no-keep-awake`,
//!   `--no-low-latency`), one set with one set of defaults for every program.
#![warn(missing_docs)]

mod cli;
pub mod keep_awake;
pub mod priority;

pub use cli::{RealTimeCli, DEFAULT_PRIORITY};
pub use keep_awake::KeepAwake;
