//! A contact's limits as inequalities on the supporting forces `f_s` of one row layout.
//!
//! A contact's rows are either supporting (their force is `f_s[i]`, chosen by the law) or fixed
//! in this layout (force-controlled at `f_f*`, or a handed-over row's held force). Each limit
//! row `wf·f + wm·m ≥ e` of `limits.rs` becomes, with `f = Σₖ rₖ dₖ` over the force rows and
//! `m = Σₖ rₖ dₖ` over the moment rows (`dₖ` the row directions),
//! `Σ_{supporting k} (w·dₖ) f_s[iₖ] ≥ e − Σ_{fixed k} (w·dₖ) rₖ`. A row without a supporting
//! term cannot be changed by the choice of `y` and is left out of the QP (its margin is still
//! reported). Used by the row layout of a step; not public API.

use nalgebra::Matrix3;

use crate::contact::Contact;
use crate::law::SupportRow;
use crate::limits::{WrenchRow, MAX_CONTACT_ROWS};

/// The force of one contact row in a layout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SupportForce {
    /// Supporting: `f_s[index]`.
    Support(usize),
    /// Fixed at this force (N or N·m).
    Fixed(f64),
}

/// Appends the QP rows of `contact` (rows `forces[..contact.nrows()]`, frame rotation `frame`,
/// world ← contact frame) to `out`, up to `max` rows in all (not the vector's capacity, which
/// a clone of the controller does not keep). Returns the number appended.
pub fn push_rows(
    contact: &Contact,
    frame: &Matrix3<f64>,
    forces: &[SupportForce],
    out: &mut Vec<SupportRow>,
    max: usize,
) -> usize {
    let nr = contact.nrows();
    if !forces[..nr]
        .iter()
        .any(|f| matches!(f, SupportForce::Support(_)))
    {
        return 0;
    }
    let mut rows = [WrenchRow::default(); MAX_CONTACT_ROWS];
    let k = contact.limits.rows(frame, &mut rows);
    let mut added = 0;
    for w in &rows[..k] {
        if out.len() >= max {
            break;
        }
        let mut r = SupportRow {
            e: w.e,
            ..SupportRow::default()
        };
        let mut len = 0;
        for (row, force) in forces[..nr].iter().enumerate() {
            let d = contact.direction(row);
            let coef = if row < 3 { w.wf.dot(&d) } else { w.wm.dot(&d) };
            match *force {
                SupportForce::Fixed(x) => r.e -= coef * x,
                SupportForce::Support(i) if coef.abs() > 1e-12 => {
                    r.col[len] = i as u16;
                    r.coef[len] = coef;
                    len += 1;
                }
                SupportForce::Support(_) => {}
            }
        }
        if len > 0 {
            r.len = len as u8;
            out.push(r);
            added += 1;
        }
    }
    added
}
