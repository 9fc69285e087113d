//! The force figures of each force-controlled row ([`ForceRowSummary`]), per phase: over the whole
//! time the row is force-controlled (make and break ramps, retargets and handovers included,
//! against the ramp's reference `f_f*(t)`), and over its held phase (after its ramp, once
//! `force_settle` has passed).

use nalgebra::Vector3;
use serde::Serialize;

use super::link::RowReport;

/// The force figures of one force-controlled row of a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ForceRowSummary {
    /// The contact's name.
    pub contact: String,
    /// Row within the contact.
    pub row: usize,
    /// A force row along the normal of the sensor named like its contact (the wall's 20 N
    /// row, a foot's vertical row): the row the paper's force figure is for.
    pub normal: bool,
    /// RMS error of the measured force against the reference `f_f*(t)` over every measured
    /// step the row was force-controlled, ramps included, N.
    pub rmse_n: f64,
    /// The steps in `rmse_n`.
    pub samples: usize,
    /// Largest |measured − `f_f*(t)`| over the same steps, N.
    pub max_error_n: f64,
    /// RMS error over the held phase only (the target reached, `force_settle` passed), N.
    pub held_rmse_n: f64,
    /// The steps in `held_rmse_n`.
    pub held_samples: usize,
}

/// One row's sums as the run goes.
struct Acc {
    figures: ForceRowSummary,
    se: f64,
    held_se: f64,
    /// Since when the row holds its target (None: not holding now).
    held_since: Option<f64>,
}

/// The per-row sums of a run.
pub(super) struct RowForces {
    rows: Vec<Acc>,
    /// How long after its ramp a held row enters the held figures, s.
    force_settle: f64,
}

impl RowForces {
    pub fn new(force_settle: f64) -> Self {
        Self {
            rows: Vec::new(),
            force_settle,
        }
    }

    /// Adds the step at `t` (past settling): each force-controlled row's error.
    /// `normal_of(contact)` is the unit normal of the sensor named like the contact, if any;
    /// `true_force(row)` the true force along the row (None: not measured).
    pub fn add(
        &mut self,
        t: f64,
        rows: &[RowReport],
        normal_of: impl Fn(&str) -> Option<Vector3<f64>>,
        true_force: impl Fn(&RowReport) -> Option<f64>,
    ) {
        for acc in &mut self.rows {
            let still = rows.iter().any(|r| {
                !r.supporting
                    && r.held
                    && r.contact == acc.figures.contact
                    && r.row == acc.figures.row
            });
            if !still {
                acc.held_since = None;
            }
        }
        for info in rows.iter().filter(|r| !r.supporting) {
            let k = match self
                .rows
                .iter()
                .position(|a| a.figures.contact == info.contact && a.figures.row == info.row)
            {
                Some(k) => k,
                None => {
                    let normal = info.row < 3
                        && normal_of(&info.contact)
                            .is_some_and(|n| n.dot(&Vector3::from(info.direction)).abs() > 0.999);
                    self.rows.push(Acc {
                        figures: ForceRowSummary {
                            contact: info.contact.clone(),
                            row: info.row,
                            normal,
                            ..ForceRowSummary::default()
                        },
                        se: 0.0,
                        held_se: 0.0,
                        held_since: None,
                    });
                    self.rows.len() - 1
                }
            };
            let acc = &mut self.rows[k];
            if info.held && acc.held_since.is_none() {
                acc.held_since = Some(t);
            }
            let Some(m) = true_force(info) else { continue };
            let e = m - info.force;
            let f = &mut acc.figures;
            acc.se += e * e;
            f.samples += 1;
            f.max_error_n = f.max_error_n.max(e.abs());
            if acc
                .held_since
                .is_some_and(|since| t >= since + self.force_settle)
            {
                acc.held_se += e * e;
                f.held_samples += 1;
            }
        }
    }

    /// The figures of every row seen, in order of first appearance.
    pub fn finish(self) -> Vec<ForceRowSummary> {
        self.rows
            .into_iter()
            .map(|a| {
                let mut f = a.figures;
                f.rmse_n = rms(a.se, f.samples);
                f.held_rmse_n = rms(a.held_se, f.held_samples);
                f
            })
            .collect()
    }
}

/// The RMS of `n` samples whose squares sum to `se` (0 for none: a threshold on it checks
/// the count too).
pub(super) fn rms(se: f64, n: usize) -> f64 {
    if n > 0 {
        (se / n as f64).sqrt()
    } else {
        0.0
    }
}

/// The pooled held-phase RMSE of the rows `which` picks, with its sample count.
pub(super) fn pooled_held(
    rows: &[ForceRowSummary],
    which: impl Fn(&ForceRowSummary) -> bool,
) -> (f64, usize) {
    let (se, n) = rows
        .iter()
        .filter(|r| which(r))
        .fold((0.0, 0), |(se, n), r| {
            (
                se + r.held_rmse_n.powi(2) * r.held_samples as f64,
                n + r.held_samples,
            )
        });
    (rms(se, n), n)
}
