//! The link's two pacings of a control step: lock-step (wait for the torque answering the
//! state, then for the step's diagnostics) and real time (on the wall clock, never waiting
//! past the deadline: a late torque is replaced by the latest valid one, else by the
//! fallback).

use std::sync::mpsc::RecvTimeoutError;
use std::time::{Duration, Instant};

use nalgebra::DVector;
use pfc_net::wall_clock_us;
use pfc_proto::messages::{encode_into, Diagnostics, Torque, TorqueStatus};
use pfc_proto::ContactWrench;
use zenoh::Wait;

use super::fallback::Applied;
use super::link::ZenohLink;
use super::RealTime;
use crate::runner::{LinkError, RowReport};

impl ZenohLink {
    /// Lock-step: publishes the state, waits for its torque, then for the step's diagnostics.
    pub(super) fn lock_step(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
    ) -> Result<(), LinkError> {
        let seq = self.seq;
        let sent = self.publish_state(t, q, v, wrenches)?;
        self.seq += 1;
        let deadline = sent + self.cfg.step_timeout;
        let torque = self
            .wait_torque(seq, sent, deadline)
            .ok_or(LinkError::Timeout {
                what: crate::runner::Awaited::Torque { seq },
                waited: self.cfg.step_timeout,
            })?;
        if torque.status == TorqueStatus::Hold {
            self.books.summary.holds += 1;
            return Err(LinkError::Hold {
                seq,
                reason: torque.reason.unwrap_or_else(|| "no reason given".into()),
            });
        }
        self.books.summary.torques += 1;
        self.report.tau.copy_from_slice(&torque.tau);
        self.report.clipped = torque.clipped;
        self.take_report(seq, Instant::now() + self.cfg.step_timeout);
        Ok(())
    }

    /// Real time: the step `seq` starts `seq` periods after the `first` one (at once when it
    /// is behind); its torque must come within the deadline of the state's publication.
    pub(super) fn real_time(
        &mut self,
        rt: RealTime,
        first: Instant,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
    ) -> Result<(), LinkError> {
        let seq = self.seq;
        let start = first + Duration::from_secs_f64(seq as f64 * self.period);
        if let Some(wait) = start.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        self.books.wake.push(us(start.elapsed()));
        self.resume(t, q, v);
        let sent = self.publish_state(t, q, v, wrenches)?;
        self.seq += 1;
        // The service's budget runs from the state's publication: a sim that woke late (its
        // thread stalled, and it catches up on the wall clock) still gives each state the
        // time to be answered, rather than a deadline already past.
        let deadline = sent + Duration::from_secs_f64(rt.deadline * self.period);
        // Whether the service serves this step: its own torque came in time, or a valid one
        // at most `max_age` periods older stands in for it.
        let serving = match self.wait_torque(seq, sent, deadline) {
            Some(torque) if torque.status == TorqueStatus::Ok => {
                self.books.summary.torques += 1;
                true
            }
            Some(_) => {
                self.books.summary.holds += 1;
                false
            }
            None => match &self.latest {
                Some(l) if l.seq + rt.max_age >= seq => {
                    let s = &mut self.books.summary;
                    s.stale_torque_steps += 1;
                    s.max_stale_periods = s.max_stale_periods.max(seq - l.seq);
                    true
                }
                _ => false,
            },
        };
        self.apply_torque(v, serving);
        // Metrics from the latest diagnostics that came, without waiting.
        let mut latest = None;
        while let Ok(d) = self.net.diagnostics.try_recv() {
            latest = Some(d);
        }
        // The step's own diagnostics usually come after its torque: a report of the
        // previous step is on time; none at all is missing.
        match latest {
            Some(d) => self.fill_report(&d),
            None => self.books.summary.missing_reports += 1,
        }
        Ok(())
    }

    /// Writes the step's torque into the report: the latest valid torque of the service (the
    /// one answering this state when it came in time), mixed with the fallback as
    /// [`Fallback::mix`](super::fallback::Fallback::mix) says, and counts what was applied.
    fn apply_torque(&mut self, v: &DVector<f64>, serving: bool) {
        let applied = match &self.latest {
            Some(l) => {
                self.report.tau.copy_from_slice(&l.tau);
                self.report.clipped = if serving { l.clipped } else { 0 };
                self.fallback.mix(&mut self.report.tau, v, serving)
            }
            None => {
                self.report.clipped = 0;
                self.fallback.damp(&mut self.report.tau, v)
            }
        };
        let s = &mut self.books.summary;
        match applied {
            Applied::Service => {}
            Applied::BlendingBack => s.blended_steps += 1,
            Applied::BlendingOut => s.blended_out_steps += 1,
            Applied::Damping => s.damping_steps += 1,
        }
        if !serving {
            s.fallback_steps += 1;
            self.last_fallback = true;
        }
    }

    fn publish_state(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
    ) -> Result<Instant, LinkError> {
        let s = &mut self.state;
        s.seq = self.seq;
        s.t = t;
        s.q.clear();
        s.q.extend_from_slice(q.as_slice());
        s.v.clear();
        s.v.extend_from_slice(v.as_slice());
        s.wrenches.resize_with(wrenches.len(), || ContactWrench {
            name: String::new(),
            force: [0.0; 3],
            moment: [0.0; 3],
        });
        for (dst, src) in s.wrenches.iter_mut().zip(wrenches) {
            if dst.name != src.name {
                dst.name.clone_from(&src.name);
            }
            dst.force = src.force;
            dst.moment = src.moment;
        }
        s.stamp_us = Some(wall_clock_us());
        let encoding = Instant::now();
        encode_into(&*s, &mut self.buf);
        let sent = Instant::now();
        self.net
            .state_pub
            .put(self.buf.as_slice())
            .wait()
            .map_err(|e| LinkError::Disconnected {
                source: crate::runner::LinkFault::Publish {
                    seq: self.seq,
                    message: e.to_string(),
                },
            })?;
        let b = &mut self.books;
        b.encode.push(us(sent - encoding));
        b.publish.push(us(sent.elapsed()));
        b.summary.states += 1;
        Ok(sent)
    }

    /// Waits until `deadline` for the torque answering `seq`, keeping the latest valid one.
    fn wait_torque(&mut self, seq: u64, sent: Instant, deadline: Instant) -> Option<Torque> {
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let a = match self.net.torques.recv_timeout(left) {
                Ok(a) => a,
                Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => return None,
            };
            // A torque naming another run's token (or none) answers another session's
            // state: a refusal sent to it, never this run's answer.
            if a.torque.token != self.state.token {
                continue;
            }
            if a.torque.seq != seq {
                if a.torque.status == TorqueStatus::Ok
                    && self.latest.as_ref().is_none_or(|l| l.seq < a.torque.seq)
                {
                    self.latest = Some(a.torque);
                }
                continue;
            }
            let got = Instant::now();
            let rtt = us(a.at.saturating_duration_since(sent));
            let b = &mut self.books;
            b.round_trip.push(rtt);
            b.decode.push(us(a.decoded.saturating_duration_since(a.at)));
            b.handoff.push(us(got.saturating_duration_since(a.decoded)));
            self.last_round_trip = Some(rtt);
            let t = &a.torque;
            if let (Some(sent_us), Some(recv_us)) = (self.state.stamp_us, t.received_us) {
                b.up.push(recv_us as f64 - sent_us as f64);
            }
            if let (Some(recv_us), Some(stamp)) = (t.received_us, t.stamp_us) {
                b.service.push(stamp as f64 - recv_us as f64);
            }
            if let Some(stamp) = t.stamp_us {
                b.down.push(a.wall_us as f64 - stamp as f64);
            }
            if a.torque.status == TorqueStatus::Ok {
                self.latest = Some(a.torque.clone());
            }
            return Some(a.torque);
        }
    }

    /// Fills the report's rows, COM and task error from the diagnostics of `seq`: waits
    /// until `deadline` for them, else keeps the previous ones and counts the step.
    fn take_report(&mut self, seq: u64, deadline: Instant) {
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.net.diagnostics.recv_timeout(left) {
                Ok(d) if d.seq == seq => {
                    self.fill_report(&d);
                    return;
                }
                Ok(d) if d.seq > seq => {
                    self.fill_report(&d);
                    self.books.summary.missing_reports += 1;
                    return;
                }
                Ok(_) => continue,
                Err(_) => {
                    self.books.summary.missing_reports += 1;
                    return;
                }
            }
        }
    }

    fn fill_report(&mut self, d: &Diagnostics) {
        self.books.step.push(d.compute_us);
        let r = &mut self.report;
        r.rows.resize_with(d.rows.len(), RowReport::default);
        for (dst, src) in r.rows.iter_mut().zip(&d.rows) {
            if dst.contact != src.contact {
                dst.contact.clone_from(&src.contact);
            }
            dst.row = src.row;
            dst.supporting = src.supporting;
            dst.direction = src.direction;
            dst.force = src.target.or(src.predicted).unwrap_or(0.0);
            dst.measured = src.measured;
            dst.held = src.held;
        }
        r.com = d.com;
        r.com_error = self
            .com_task
            .as_ref()
            .and_then(|n| d.tasks.iter().find(|t| &t.name == n))
            .map(|t| t.error);
    }
}

/// A duration in µs.
fn us(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}
