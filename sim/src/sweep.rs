//! The model-error sweep: a scenario run on plants whose bodies' masses and rotational
//! inertias are off by up to ±e (`plant.link_errors`), for four controllers, each figure from
//! a whole closed-loop run.
//!
//! The controllers, all on the same scenario and plant:
//! - [`Law::Feedback`]: partial force control with the scenario's force feedback gains;
//! - [`Law::FeedForward`]: the paper's law, eq. (2) alone (every force gain zero);
//! - [`Law::Righetti`]: the baseline with every row supporting;
//! - [`Law::HardSwitch`]: eq. (2) alone, contacts switched in one step.
//!
//! Without `sensing`, the plant's measurement noise, biases, delay and torque errors are
//! removed, so that the table shows the model error alone.

use std::fmt::Write as _;
use std::sync::atomic::AtomicUsize;
use std::sync::atomic::Ordering::Relaxed;

use pfc_proto::config::{ConfigChange, ControlMode, TransitionMode};
use serde::Serialize;

use crate::plant::{LinkErrors, PlantConfig};
use crate::runner::{run, Series, Summary};
use crate::scenario::Scenario;

/// A controller of the sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Law {
    /// Partial force control with the scenario's force feedback.
    Feedback,
    /// The paper's feed-forward law (force gains zero).
    FeedForward,
    /// The Righetti baseline (every row supporting).
    Righetti,
    /// The hard switch (feed-forward, contacts switched in one step).
    HardSwitch,
}

impl Law {
    /// Every controller, in the table's order.
    pub const ALL: [Law; 4] = [
        Law::Feedback,
        Law::FeedForward,
        Law::Righetti,
        Law::HardSwitch,
    ];

    /// Its name in the table.
    pub fn label(self) -> &'static str {
        match self {
            Law::Feedback => "partial force + feedback",
            Law::FeedForward => "partial force (paper)",
            Law::Righetti => "Righetti",
            Law::HardSwitch => "hard switch",
        }
    }
}

/// One run of the sweep, and its figures.
#[derive(Clone, Debug, Serialize)]
pub struct Cell {
    /// The scenario.
    pub scenario: String,
    /// The relative bound of the mass and inertia errors (0.1: ±10 %).
    pub error: f64,
    /// The controller.
    pub law: Law,
    /// Whether the run met the scenario's thresholds (not its regression guards).
    pub passed: bool,
    /// Force RMSE of the normal rows over their held phases, N (`None`: no force row).
    pub normal_force_rmse_n: Option<f64>,
    /// COM RMSE, mm.
    pub com_rmse_mm: f64,
    /// Largest normal-force change between two control steps, N.
    pub max_force_jump_n: f64,
    /// Smallest force on a supporting sole corner, N.
    pub min_corner_force_n: f64,
    /// Why the run failed (the thresholds missed, or the error that stopped it).
    pub failures: Vec<String>,
}

/// `base` on a plant with link errors of bound `error` (the base's seed and COM bound, seed 1
/// if it has none), run by `law`; without `sensing`, the plant measures and actuates exactly.
pub fn variant(base: &Scenario, error: f64, law: Law, sensing: bool) -> Scenario {
    let mut s = base.clone();
    let old = base.plant.link_errors.unwrap_or(LinkErrors {
        seed: 1,
        ..LinkErrors::default()
    });
    s.plant.link_errors = (error > 0.0).then_some(LinkErrors {
        mass: error,
        inertia: error,
        ..old
    });
    if !sensing {
        s.plant = PlantConfig {
            robot: s.plant.robot.take(),
            link_errors: s.plant.link_errors,
            ..PlantConfig::default()
        };
    }
    s.metrics.regression = None;
    s.metrics.real_time_regression = None;
    let settings = &mut s.stack.settings;
    if law != Law::Feedback {
        settings.force_kp = 0.0;
        settings.force_ki = 0.0;
        for c in &mut s.stack.contacts {
            c.force_gains = None;
        }
        for e in &mut s.events {
            if let ConfigChange::AddContact { contact, .. } = &mut e.change {
                contact.force_gains = None;
            }
        }
    }
    match law {
        Law::Righetti => settings.mode = ControlMode::Righetti,
        Law::HardSwitch => settings.transitions = TransitionMode::Hard,
        Law::Feedback | Law::FeedForward => {}
    }
    s
}

/// Runs every cell of `scenarios × errors × Law::ALL`, on `threads` threads; cells in order.
pub fn sweep(scenarios: &[Scenario], errors: &[f64], sensing: bool, threads: usize) -> Vec<Cell> {
    let jobs: Vec<(usize, f64, Law)> = (0..scenarios.len())
        .flat_map(|i| {
            errors
                .iter()
                .flat_map(move |&e| Law::ALL.into_iter().map(move |l| (i, e, l)))
        })
        .collect();
    let next = AtomicUsize::new(0);
    // Each thread takes the next job until none is left, and returns its cells.
    let mut done: Vec<(usize, Cell)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads.max(1))
            .map(|_| {
                scope.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let k = next.fetch_add(1, Relaxed);
                        let Some(&(i, error, law)) = jobs.get(k) else {
                            return mine;
                        };
                        mine.push((k, run_cell(&scenarios[i], error, law, sensing)));
                    }
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().expect("a sweep run panicked"))
            .collect()
    });
    done.sort_by_key(|(k, _)| *k);
    done.into_iter().map(|(_, c)| c).collect()
}

fn run_cell(base: &Scenario, error: f64, law: Law, sensing: bool) -> Cell {
    let s = variant(base, error, law, sensing);
    let cell = |summary: Option<&Summary>, failures: Vec<String>| Cell {
        scenario: base.name.clone(),
        error,
        law,
        passed: summary.is_some_and(|x| x.passed),
        normal_force_rmse_n: summary
            .filter(|x| x.normal_force_samples > 0)
            .map(|x| x.normal_force_rmse_n),
        com_rmse_mm: summary.map_or(f64::NAN, |x| x.com_rmse_mm),
        max_force_jump_n: summary.map_or(f64::NAN, |x| x.max_force_jump_n),
        min_corner_force_n: summary.map_or(f64::NAN, |x| x.min_corner_force_n),
        failures,
    };
    match run(&s, Series(None)) {
        Ok(summary) => cell(Some(&summary), summary.failures.clone()),
        Err(e) => cell(None, vec![format!("the run stopped: {e}")]),
    }
}

/// The sweep as a Markdown table, one row per cell.
pub fn table(cells: &[Cell]) -> String {
    let mut out = String::from(
        "| scenario | link errors | controller | normal-row force RMSE (N) | COM RMSE (mm) \
         | largest force jump (N/step) | smallest sole-corner force (N) | verdict |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    let num = |x: f64, digits: usize| {
        if x.is_finite() {
            format!("{x:.digits$}")
        } else {
            "—".to_string()
        }
    };
    for c in cells {
        let force = c
            .normal_force_rmse_n
            .map_or("— (no force row)".to_string(), |x| num(x, 4));
        let verdict = if c.passed {
            "passed".to_string()
        } else if c.failures.iter().any(|f| f.starts_with("the run stopped")) {
            "diverged".to_string()
        } else {
            "failed".to_string()
        };
        let _ = writeln!(
            out,
            "| {} | ±{:.0} % | {} | {force} | {} | {} | {} | {verdict} |",
            c.scenario,
            100.0 * c.error,
            c.law.label(),
            num(c.com_rmse_mm, 3),
            num(c.max_force_jump_n, 2),
            num(c.min_corner_force_n, 2),
        );
    }
    out
}
