//! The metric table: each figure a run is judged on, declared once ([`METRICS`]). An entry
//! names the figure, gives its unit, reads it from the [`Summary`], and lists the limits a
//! threshold set may put on it; from it come the keys of a scenario's threshold sets
//! ([`Thresholds`]), the verdict ([`failures`]) and the rows of `pfc demo`'s table. The
//! figure itself is a [`Summary`] field (what `--json` writes), computed by the runner's
//! metrics: a new metric is that field, its computation and one entry here.
//!
//! A scenario has three threshold sets ([`ThresholdSet`]): what any plant must meet (the
//! paper's figures, physical limits), the regression guards near what pfc's simulator
//! achieves, and the real-time regression guards that replace them for a run paced on the
//! wall clock. Each may set any limit of the table.

use super::rows::ForceRowSummary;
use super::summary::Summary;
use crate::scenario::{MetricsConfig, Thresholds};

/// A figure of the run, and the limits it may be held to.
#[derive(Debug)]
pub struct Metric {
    /// Its name: the [`Summary`]'s field that holds it (a key of `--json`), except for a
    /// figure taken over several fields (the worst row's RMSE), named like its limit.
    pub name: &'static str,
    /// Its row in `pfc demo`'s table.
    pub label: &'static str,
    /// Its unit.
    pub unit: &'static str,
    /// Decimals of its value in `pfc demo`'s table.
    pub decimals: usize,
    /// How it is read from a summary.
    pub read: fn(&Summary) -> Reading,
    /// The limits a threshold set may put on it (none: it is reported, not judged).
    pub limits: &'static [Limit],
}

/// A figure as read from a summary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// The figure; `None` when the run has none (no force-controlled row to take the worst
    /// of).
    pub value: Option<f64>,
    /// Whether it was measured (over samples, over sensed periods): a limit on a figure that
    /// was not fails.
    pub measured: bool,
    /// The samples it was measured over and what they are (`steps`), where the table shows
    /// them.
    pub samples: Option<(usize, &'static str)>,
}

impl Reading {
    /// A figure over `n` samples, each one `what`.
    fn sampled(value: f64, n: usize, what: &'static str) -> Self {
        Self {
            value: Some(value),
            measured: n > 0,
            samples: Some((n, what)),
        }
    }

    /// A figure of the sensors, measured over the simulator periods after settling (at least
    /// two, for a change between periods).
    fn sensed(value: f64, s: &Summary) -> Self {
        Self {
            value: Some(value),
            measured: s.measured_periods > 1,
            samples: None,
        }
    }
}

/// A limit on a figure, which a threshold set sets under its `key`.
#[derive(Debug)]
pub struct Limit {
    /// Its key in a threshold set (`metrics.thresholds`, `metrics.regression`,
    /// `metrics.real_time_regression` of a scenario file).
    pub key: &'static str,
    /// Which side of the threshold the figure must be on.
    pub bound: Bound,
    /// What its failure says.
    pub says: Says,
}

/// Which side of its threshold a figure must be on (the threshold itself passes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bound {
    /// At most the threshold.
    AtMost,
    /// At least the threshold.
    AtLeast,
}

impl Bound {
    /// Whether `value` is on the right side of `limit`.
    pub fn holds(self, value: f64, limit: f64) -> bool {
        match self {
            Bound::AtMost => value <= limit,
            Bound::AtLeast => value >= limit,
        }
    }

    /// The bound in the table: `<=` or `>=`.
    pub fn symbol(self) -> &'static str {
        match self {
            Bound::AtMost => "<=",
            Bound::AtLeast => ">=",
        }
    }

    /// The bound broken, in a failure: `>` or `<`.
    fn broken(self) -> &'static str {
        match self {
            Bound::AtMost => ">",
            Bound::AtLeast => "<",
        }
    }
}

/// What a failure says.
#[derive(Debug)]
pub enum Says {
    /// `{what} {value} {unit} {> or <} {limit} {unit} {unmet}`, the value with `decimals`.
    Words {
        /// The figure as the failure names it.
        what: &'static str,
        /// Decimals of the value.
        decimals: usize,
        /// Why else it may have failed: `(or no samples)`.
        unmet: &'static str,
    },
    /// Its own words, from the summary and the limit.
    Own(fn(&Summary, f64) -> String),
}

/// A limit on at most the threshold, in words.
const fn at_most(
    key: &'static str,
    what: &'static str,
    decimals: usize,
    unmet: &'static str,
) -> Limit {
    Limit {
        key,
        bound: Bound::AtMost,
        says: Says::Words {
            what,
            decimals,
            unmet,
        },
    }
}

/// A limit on at least the threshold, in words.
const fn at_least(
    key: &'static str,
    what: &'static str,
    decimals: usize,
    unmet: &'static str,
) -> Limit {
    Limit {
        key,
        bound: Bound::AtLeast,
        says: Says::Words {
            what,
            decimals,
            unmet,
        },
    }
}

const NO_SAMPLES: &str = "(or no samples)";
const NOT_MEASURED: &str = "(or not measured)";

/// Every metric of a run, in the order of `pfc demo`'s table and of the verdict's failures.
pub const METRICS: &[Metric] = &[
    // The paper's force figure: the normal rows' held phases.
    Metric {
        name: "normal_force_rmse_n",
        label: "normal-row force RMSE, held (N)",
        unit: "N",
        decimals: 6,
        read: |s| Reading::sampled(s.normal_force_rmse_n, s.normal_force_samples, "steps"),
        limits: &[at_most(
            "normal_force_rmse_n",
            "normal-row force RMSE",
            5,
            NO_SAMPLES,
        )],
    },
    // Every force-controlled row pooled, over their held phases.
    Metric {
        name: "force_rmse_n",
        label: "force RMSE, every row held (N)",
        unit: "N",
        decimals: 6,
        read: |s| Reading::sampled(s.force_rmse_n, s.force_samples, "row-steps"),
        limits: &[at_most("force_rmse_n", "force RMSE", 5, NO_SAMPLES)],
    },
    // The worst force-controlled row over the whole time it is force-controlled, its ramps
    // included; a row with no samples fails its limit.
    Metric {
        name: "row_force_rmse_n",
        label: "worst row's force RMSE, ramps incl. (N)",
        unit: "N",
        decimals: 4,
        read: |s| Reading {
            value: worst_row(s).map(|r| r.rmse_n),
            measured: !s.force_rows.is_empty() && s.force_rows.iter().all(|r| r.samples > 0),
            samples: None,
        },
        limits: &[Limit {
            key: "row_force_rmse_n",
            bound: Bound::AtMost,
            says: Says::Own(|s, x| match worst_row(s) {
                Some(r) => format!(
                    "force RMSE of {} row {} with its ramps {:.4} N > {x} N (or a row with no \
                     samples)",
                    r.contact, r.row, r.rmse_n
                ),
                None => format!("no force-controlled row to hold to {x} N"),
            }),
        }],
    },
    // The COM task's error over every control step after settling.
    Metric {
        name: "com_rmse_mm",
        label: "COM RMSE (mm)",
        unit: "mm",
        decimals: 4,
        read: |s| Reading::sampled(s.com_rmse_mm, s.com_samples, "steps"),
        limits: &[at_most("com_rmse_mm", "COM RMSE", 4, NO_SAMPLES)],
    },
    // The largest normal-force change between two control steps, on the jump sensors; the
    // hard-switch baseline must show one (`min_force_jump_n`).
    Metric {
        name: "max_force_jump_n",
        label: "largest force jump per step (N)",
        unit: "N",
        decimals: 3,
        read: |s| Reading::sensed(s.max_force_jump_n, s),
        limits: &[
            at_most("max_force_jump_n", "force jump", 3, NOT_MEASURED),
            at_least(
                "min_force_jump_n",
                "force jump",
                3,
                "(the hard switch should jump)",
            ),
        ],
    },
    // The same away from impacts (the 20 periods from a touch left out).
    Metric {
        name: "max_force_jump_off_impact_n",
        label: "  off impacts (20 ms from a touch left out)",
        unit: "N",
        decimals: 3,
        read: |s| Reading::sensed(s.max_force_jump_off_impact_n, s),
        limits: &[at_most(
            "max_force_jump_off_impact_n",
            "force jump off impacts",
            3,
            NOT_MEASURED,
        )],
    },
    // The smallest force a supporting sole corner carried.
    Metric {
        name: "min_corner_force_n",
        label: "smallest sole-corner force (N)",
        unit: "N",
        decimals: 2,
        read: |s| Reading::sensed(s.min_corner_force_n, s),
        limits: &[at_least(
            "min_corner_force_n",
            "a supporting sole corner carried",
            2,
            NOT_MEASURED,
        )],
    },
    // The largest horizontal drift of a supporting foot.
    Metric {
        name: "max_foot_slip_mm",
        label: "largest foot slip (mm)",
        unit: "mm",
        decimals: 3,
        read: |s| Reading::sensed(s.max_foot_slip_mm, s),
        limits: &[at_most(
            "max_foot_slip_mm",
            "a supporting foot slipped",
            3,
            NOT_MEASURED,
        )],
    },
    // The largest change of a joint torque between two control steps: reported.
    Metric {
        name: "max_torque_jump_nm",
        label: "largest torque jump per step (N m)",
        unit: "N·m",
        decimals: 3,
        read: |s| Reading::sensed(s.max_torque_jump_nm, s),
        limits: &[],
    },
];

/// The force-controlled row with the largest RMSE over its whole time, ramps included.
fn worst_row(s: &Summary) -> Option<&ForceRowSummary> {
    s.force_rows
        .iter()
        .max_by(|a, b| a.rmse_n.total_cmp(&b.rmse_n))
}

/// The limit named `key`, with its metric.
pub fn limit(key: &str) -> Option<(&'static Metric, &'static Limit)> {
    METRICS
        .iter()
        .flat_map(|m| m.limits.iter().map(move |l| (m, l)))
        .find(|(_, l)| l.key == key)
}

/// Every limit's key, in the table's order.
pub fn limit_keys() -> impl Iterator<Item = &'static str> {
    METRICS.iter().flat_map(|m| m.limits.iter().map(|l| l.key))
}

impl Metric {
    /// Its value in `pfc demo`'s table: the figure with [`Metric::decimals`] (`-` when there
    /// is none) and the samples it was measured over.
    pub fn shown(&self, s: &Summary) -> String {
        let r = (self.read)(s);
        let d = self.decimals;
        match (r.value, r.samples) {
            (None, _) => "-".into(),
            (Some(v), None) => format!("{v:.d$}"),
            (Some(v), Some((n, what))) => format!("{v:.d$} ({n} {what})"),
        }
    }

    /// The limits `th` sets on it, as the table shows them (`<= 0.01`), or nothing.
    pub fn limits_shown(&self, th: &Thresholds) -> String {
        let shown: Vec<String> = self
            .limits
            .iter()
            .filter_map(|l| th.get(l.key).map(|x| format!("{} {x}", l.bound.symbol())))
            .collect();
        shown.join(", ")
    }
}

/// The figures of `s` that miss the limits `th` sets, in the table's order, each prefixed
/// with `label`. A limit on a figure that was not measured fails.
pub fn failures(th: &Thresholds, s: &Summary, label: &str) -> Vec<String> {
    let mut failures = Vec::new();
    for metric in METRICS {
        let r = (metric.read)(s);
        for limit in metric.limits {
            let Some(x) = th.get(limit.key) else {
                continue;
            };
            if r.measured && r.value.is_some_and(|v| limit.bound.holds(v, x)) {
                continue;
            }
            let why = match &limit.says {
                Says::Words {
                    what,
                    decimals,
                    unmet,
                } => {
                    let (unit, d) = (metric.unit, *decimals);
                    let value = r.value.map_or("-".into(), |v| format!("{v:.d$}"));
                    let broken = limit.bound.broken();
                    format!("{what} {value} {unit} {broken} {x} {unit} {unmet}")
                }
                Says::Own(says) => says(s, x),
            };
            failures.push(format!("{label}{why}"));
        }
    }
    failures
}

/// A scenario's threshold sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ThresholdSet {
    /// `metrics.thresholds`: what any plant running the scenario must meet (the paper's
    /// figures, physical limits).
    Paper,
    /// `metrics.regression`: near what pfc's simulator achieves, in process and in
    /// lock-step.
    Regression,
    /// `metrics.real_time_regression`: near what real time achieves, used instead of
    /// [`ThresholdSet::Regression`] for a run paced on the wall clock.
    RealTimeRegression,
}

impl ThresholdSet {
    /// The regression guard that judges `s`: the real-time one for a run whose link was paced
    /// on the wall clock, else the other.
    pub fn guard_of(s: &Summary) -> Self {
        if s.link.as_ref().is_some_and(|l| l.mode.is_real_time()) {
            ThresholdSet::RealTimeRegression
        } else {
            ThresholdSet::Regression
        }
    }

    /// The set in `m`, if the scenario has it.
    pub fn of(self, m: &MetricsConfig) -> Option<&Thresholds> {
        match self {
            ThresholdSet::Paper => Some(&m.thresholds),
            ThresholdSet::Regression => m.regression.as_ref(),
            ThresholdSet::RealTimeRegression => m.real_time_regression.as_ref(),
        }
    }

    /// What its failures start with.
    pub fn label(self) -> &'static str {
        match self {
            ThresholdSet::Paper => "",
            ThresholdSet::Regression => "regression guard: ",
            ThresholdSet::RealTimeRegression => "real-time regression guard: ",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pacing::{Pacing, RealTime};
    use crate::runner::LinkSummary;

    /// A summary whose figures are all different, with samples.
    fn summary() -> Summary {
        Summary {
            normal_force_rmse_n: 0.125,
            normal_force_samples: 3,
            force_rmse_n: 0.25,
            force_samples: 4,
            com_rmse_mm: 0.375,
            com_samples: 5,
            max_force_jump_n: 1.5,
            max_force_jump_off_impact_n: 0.75,
            measured_periods: 6,
            max_torque_jump_nm: 2.5,
            min_corner_force_n: 3.5,
            max_foot_slip_mm: 0.0626,
            ..Summary::default()
        }
    }

    #[test]
    fn names_and_keys_are_unique_and_each_name_is_a_summary_field_read_as_written() {
        let json = serde_json::to_value(summary()).unwrap();
        let mut names: Vec<&str> = METRICS.iter().map(|m| m.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), METRICS.len(), "a metric twice");
        let mut keys: Vec<&str> = limit_keys().collect();
        let n = keys.len();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), n, "a limit twice");
        assert!(!keys.contains(&"allow_clipping"));
        for m in METRICS {
            let read = (m.read)(&summary()).value;
            match json.get(m.name) {
                Some(v) => assert_eq!(v.as_f64(), read, "{}", m.name),
                // The one figure over several fields: the worst row.
                None => assert_eq!(m.name, "row_force_rmse_n"),
            }
        }
    }

    #[test]
    fn a_limit_holds_on_its_side_and_fails_unmeasured_figures_in_words() {
        let s = summary();
        let th = Thresholds::default()
            .with("normal_force_rmse_n", 0.125)
            .with("min_corner_force_n", 3.5);
        assert!(failures(&th, &s, "").is_empty(), "a limit itself passes");
        let th = Thresholds::default()
            .with("normal_force_rmse_n", 0.1)
            .with("min_force_jump_n", 2.0)
            .with("row_force_rmse_n", 1.0);
        assert_eq!(
            failures(&th, &s, "guard: "),
            [
                "guard: normal-row force RMSE 0.12500 N > 0.1 N (or no samples)",
                "guard: no force-controlled row to hold to 1 N",
                "guard: force jump 1.500 N < 2 N (the hard switch should jump)",
            ]
        );
        let unmeasured = Summary {
            measured_periods: 1,
            com_samples: 0,
            ..summary()
        };
        let th = Thresholds::default()
            .with("com_rmse_mm", 1.0)
            .with("max_foot_slip_mm", 1.0);
        assert_eq!(
            failures(&th, &unmeasured, ""),
            [
                "COM RMSE 0.3750 mm > 1 mm (or no samples)",
                "a supporting foot slipped 0.063 mm > 1 mm (or not measured)",
            ]
        );
    }

    #[test]
    fn the_table_shows_values_samples_and_limits() {
        let s = summary();
        let by = |name: &str| METRICS.iter().find(|m| m.name == name).unwrap();
        assert_eq!(by("normal_force_rmse_n").shown(&s), "0.125000 (3 steps)");
        assert_eq!(by("row_force_rmse_n").shown(&s), "-");
        assert_eq!(by("min_corner_force_n").shown(&s), "3.50");
        let th = Thresholds::default()
            .with("max_force_jump_n", 1.0)
            .with("min_force_jump_n", 0.5);
        assert_eq!(by("max_force_jump_n").limits_shown(&th), "<= 1, >= 0.5");
        assert_eq!(by("com_rmse_mm").limits_shown(&th), "");
    }

    #[test]
    fn a_real_time_run_is_judged_by_the_real_time_guard() {
        let mut s = summary();
        assert_eq!(ThresholdSet::guard_of(&s), ThresholdSet::Regression);
        s.link = Some(LinkSummary::default());
        assert_eq!(ThresholdSet::guard_of(&s), ThresholdSet::Regression);
        s.link = Some(LinkSummary {
            mode: Pacing::RealTime(RealTime::default()),
            ..LinkSummary::default()
        });
        assert_eq!(ThresholdSet::guard_of(&s), ThresholdSet::RealTimeRegression);
    }
}
