//! A contact's limits as inequalities on the supporting forces `f_s` of one row layout, and
//! the certificate's margins of the forces chosen.
//!
//! A contact's rows are either supporting (their force is `f_s[i]`, chosen by the law) or fixed
//! in this layout (force-controlled at `f_f*`, or a handed-over row's held force). Each limit
//! row `wf·f + wm·m ≥ e` of `limits.rs` becomes, with `f = Σₖ rₖ dₖ` over the force rows and
//! `m = Σₖ rₖ dₖ` over the moment rows (`dₖ` the row directions),
//! `Σ_{supporting k} (w·dₖ) f_s[iₖ] ≥ e − Σ_{fixed k} (w·dₖ) rₖ`. A row without a supporting
//! term cannot be changed by the choice of `y` and is left out of the QP (its margin is still
//! reported).

use nalgebra::{Matrix3, Vector3};

use crate::contact::Contact;
use crate::law::SupportRow;
use crate::limits::{Margins, WrenchRow, MAX_CONTACT_ROWS};

/// The force of one contact row in a layout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RowForce {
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
    forces: &[RowForce],
    out: &mut Vec<SupportRow>,
    max: usize,
) -> usize {
    let nr = contact.nrows();
    if !forces[..nr]
        .iter()
        .any(|f| matches!(f, RowForce::Support(_)))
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
                RowForce::Fixed(x) => r.e -= coef * x,
                RowForce::Support(i) if coef.abs() > 1e-12 => {
                    r.col[len] = i as u16;
                    r.coef[len] = coef;
                    len += 1;
                }
                RowForce::Support(_) => {}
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

/// The world wrench `(f, m)` of `contact` given its rows' forces.
pub fn wrench(contact: &Contact, forces: &[RowForce], f_s: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
    let mut f = Vector3::zeros();
    let mut m = Vector3::zeros();
    for (row, force) in forces[..contact.nrows()].iter().enumerate() {
        let x = match *force {
            RowForce::Support(i) => f_s[i],
            RowForce::Fixed(x) => x,
        };
        if row < 3 {
            f += contact.direction(row) * x;
        } else {
            m += contact.direction(row) * x;
        }
    }
    (f, m)
}

/// The margins of `contact`'s wrench in this layout.
pub fn margins(
    contact: &Contact,
    frame: &Matrix3<f64>,
    forces: &[RowForce],
    f_s: &[f64],
) -> Margins {
    let (f, m) = wrench(contact, forces, f_s);
    contact.limits.margins(frame, &f, &m)
}
