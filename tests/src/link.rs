//! Running a scenario over a link (feature `sim`): a [`Tap`] that lets a test see every step
//! and change passing through a [`ControlLink`], [`run_over_link`] that runs a scenario over a
//! Zenoh link on its own thread while the test acts on this one, and the scenarios the tests
//! start from.

use nalgebra::DVector;
use pfc_proto::config::ConfigChange;
use pfc_proto::ContactWrench;
use pfc_sim::node::{LinkConfig, Pacing, RealTime, ZenohLink};
use pfc_sim::runner::{run_with, ControlLink, LinkError, LinkSummary, Series, StepReport, Summary};
use pfc_sim::scenario::Scenario;
use pfc_sim::Simulator;

/// The built-in `wall` scenario, `duration` s long.
pub fn wall(duration: f64) -> Scenario {
    let mut s = Scenario::load("wall").unwrap();
    s.duration = duration;
    s
}

/// `cfg` with real-time pacing at its defaults.
pub fn real_time(mut cfg: LinkConfig) -> LinkConfig {
    cfg.pacing = Pacing::RealTime(RealTime::default());
    cfg
}

/// Runs the calling thread, and the threads it starts afterwards (zenoh's runtime, when it
/// opens the process's first session), at `SCHED_FIFO` priority 10 where the system allows
/// it, as `pfc demo --real-time` does; says why not otherwise.
pub fn real_time_priority() {
    if let Err(e) = pfc_realtime::priority::realtime(10) {
        eprintln!("{e}");
    }
}

/// What the runner asked the controller at one step.
#[derive(Clone, Copy)]
pub struct StepCall<'a> {
    /// Time, s.
    pub t: f64,
    /// Configuration.
    pub q: &'a DVector<f64>,
    /// Velocity.
    pub v: &'a DVector<f64>,
    /// Measured contact wrenches.
    pub wrenches: &'a [ContactWrench],
}

/// What a test sees of the changes and steps through a [`Tap`] on a link `L`.
pub trait Watch<L: ?Sized> {
    /// A change applied at `t`, and its outcome.
    fn applied(&mut self, _t: f64, _result: &Result<(), LinkError>) {}
    /// A step, its outcome, and the link after it.
    fn stepped(&mut self, link: &L, step: StepCall<'_>, result: Result<&StepReport, &LinkError>);
}

/// A link that forwards everything to `link`, unchanged, and shows each change and step to
/// `watch`.
pub struct Tap<'a, L: ?Sized, W> {
    /// The link tapped.
    pub link: &'a mut L,
    /// What the test records.
    pub watch: W,
    report: StepReport,
}

impl<'a, L: ControlLink + ?Sized, W: Watch<L>> Tap<'a, L, W> {
    /// Taps `link`.
    pub fn new(link: &'a mut L, watch: W) -> Self {
        Self {
            link,
            watch,
            report: StepReport::default(),
        }
    }
}

impl<L: ControlLink + ?Sized, W: Watch<L>> ControlLink for Tap<'_, L, W> {
    fn apply(&mut self, change: &ConfigChange, t: f64) -> Result<(), LinkError> {
        let result = self.link.apply(change, t);
        self.watch.applied(t, &result);
        result
    }

    fn step(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
    ) -> Result<&StepReport, LinkError> {
        // The link's report is copied so that the watch may look at the link after the step.
        let result = match self.link.step(t, q, v, wrenches) {
            Ok(r) => {
                self.report.clone_from(r);
                Ok(())
            }
            Err(e) => Err(e),
        };
        let call = StepCall { t, q, v, wrenches };
        let shown = result.as_ref().map(|()| &self.report);
        self.watch.stepped(&*self.link, call, shown);
        result.map(|()| &self.report)
    }

    fn observe(&mut self, sim: &Simulator, k: usize, n: usize, t: f64, tau: &[f64]) {
        self.link.observe(sim, k, n, t, tau);
    }

    fn summary(&self) -> Option<LinkSummary> {
        self.link.summary()
    }
}

/// Runs `scenario` over a Zenoh link configured by `cfg` (its pacing as given), tapped by
/// `watch`, on a thread, calling `during` on this one meanwhile; the summary and the watch.
///
/// # Panics
/// If the link cannot connect or the run fails (saying the link's summary so far).
pub fn run_over_link<W: Watch<ZenohLink> + Send + 'static>(
    scenario: &Scenario,
    cfg: LinkConfig,
    watch: W,
    during: impl FnOnce(),
) -> (Summary, W) {
    let (sim, q0, v0) = scenario.build().unwrap();
    let scenario = scenario.clone();
    let handle = std::thread::spawn(move || {
        let mut link = ZenohLink::connect(cfg, &scenario, &sim, &q0, &v0).unwrap();
        let mut tap = Tap::new(&mut link, watch);
        let summary = run_with(&scenario, sim, &mut tap, Series(None));
        let watch = tap.watch;
        let summary = summary
            .unwrap_or_else(|e| panic!("the run failed: {e}; link so far: {:?}", link.summary()));
        link.close();
        (summary, watch)
    });
    during();
    handle.join().expect("the sim thread")
}
