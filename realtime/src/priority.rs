//! Real-time scheduling for a control loop's threads, where the system allows it.
//!
//! On a loaded machine the loop's latency is mostly threads waiting to be scheduled: the
//! sim's, and zenoh's runtime threads that carry each message. `SCHED_FIFO` lets them run as
//! soon as they are woken. [`realtime`] sets it on the calling thread; threads it creates
//! afterwards inherit it, so a program calls it first, before it opens a Zenoh session (whose
//! runtime threads are created then). Linux's real-time throttling (95% of each second by
//! default) keeps a runaway loop from taking the machine.
//!
//! It needs `CAP_SYS_NICE` (root, or `ulimit -r` above the priority); without it the call
//! says why, and the program goes on at its normal priority.

/// Why the priority could not be set.
#[derive(Debug, thiserror::Error)]
#[error("SCHED_FIFO priority {priority} was refused ({source}); running at the normal priority")]
pub struct PriorityError {
    /// The priority asked for.
    pub priority: i32,
    /// What the system said.
    pub source: std::io::Error,
}

/// Sets the calling thread's scheduling to `SCHED_FIFO` at `priority` (1 to 99; 10 is above
/// every normal thread and below the kernel's own real-time threads).
pub fn realtime(priority: i32) -> Result<(), PriorityError> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is a valid sched_param for the duration of the call; pid 0 is the
    // calling thread.
    let r = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if r == 0 {
        Ok(())
    } else {
        Err(PriorityError {
            priority,
            source: std::io::Error::last_os_error(),
        })
    }
}

/// The calling thread's `SCHED_FIFO` priority, if it runs under `SCHED_FIFO`.
pub fn fifo() -> Option<i32> {
    // SAFETY: pid 0 is the calling thread; `param` outlives the call.
    unsafe {
        if libc::sched_getscheduler(0) != libc::SCHED_FIFO {
            return None;
        }
        let mut param = libc::sched_param { sched_priority: 0 };
        (libc::sched_getparam(0, &mut param) == 0).then_some(param.sched_priority)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_invalid_priority_is_refused_with_the_reason() {
        let e = std::thread::spawn(|| realtime(1000))
            .join()
            .unwrap()
            .unwrap_err();
        assert_eq!(e.priority, 1000);
        assert_eq!(e.source.raw_os_error(), Some(libc::EINVAL), "{e}");
        assert!(
            e.to_string().contains("running at the normal priority"),
            "{e}"
        );
    }

    #[test]
    fn fifo_reads_back_the_priority_set() {
        let (before, after) = std::thread::spawn(|| {
            let before = fifo();
            (before, realtime(7).map(|()| fifo()))
        })
        .join()
        .unwrap();
        assert_eq!(before, None, "a new thread starts at the normal priority");
        match after {
            Ok(p) => assert_eq!(p, Some(7)),
            // Not allowed here: the priority is refused with its reason, as above.
            Err(e) => assert!(e.to_string().contains("refused"), "{e}"),
        }
    }
}
