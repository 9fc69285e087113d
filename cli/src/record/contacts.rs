//! Contact events inferred from the stream: a contact made or broken (its rows appear in or
//! leave the diagnostics), a row changing mode (supporting ↔ force-controlled), and the sim's
//! sensors starting or stopping to touch.

use pfc_proto::messages::{ContactTrace, RowDiagnostics};

/// A contact's rows, as (row, supporting), by contact name in `J_c` order.
type Layout = Vec<(String, Vec<(usize, bool)>)>;

/// What the controller's contacts looked like at the last diagnostics.
#[derive(Debug, Default)]
pub struct ContactTracker {
    /// The row layout at the last diagnostics (none before the first).
    rows: Option<Layout>,
    /// Per sim sensor: touching.
    touching: Vec<(String, bool)>,
}

impl ContactTracker {
    /// The changes between the last diagnostics rows and `rows`, in words.
    pub fn rows(&mut self, rows: &[RowDiagnostics]) -> Vec<String> {
        let mut now: Layout = Vec::new();
        for r in rows {
            match now.iter_mut().find(|(c, _)| *c == r.contact) {
                Some((_, list)) => list.push((r.row, r.supporting)),
                None => now.push((r.contact.clone(), vec![(r.row, r.supporting)])),
            }
        }
        let mut out = Vec::new();
        match &self.rows {
            None => {
                for (c, list) in &now {
                    out.push(format!("contact {c} at start: {}", describe(list)));
                }
            }
            Some(before) => {
                for (c, list) in &now {
                    match before.iter().find(|(b, _)| b == c) {
                        None => out.push(format!("contact {c} made: {}", describe(list))),
                        Some((_, old)) => {
                            for &(row, sup) in list {
                                match old.iter().find(|(r, _)| *r == row) {
                                    Some(&(_, was)) if was != sup => out.push(format!(
                                        "contact {c} row {row}: {} → {}",
                                        mode(was),
                                        mode(sup)
                                    )),
                                    Some(_) => {}
                                    None => out.push(format!(
                                        "contact {c} row {row} added ({})",
                                        mode(sup)
                                    )),
                                }
                            }
                            for &(row, _) in old {
                                if !list.iter().any(|(r, _)| *r == row) {
                                    out.push(format!("contact {c} row {row} removed"));
                                }
                            }
                        }
                    }
                }
                for (c, _) in before {
                    if !now.iter().any(|(n, _)| n == c) {
                        out.push(format!("contact {c} broken"));
                    }
                }
            }
        }
        self.rows = Some(now);
        out
    }

    /// The sensors that started or stopped touching since the last trace, in words.
    pub fn touching(&mut self, contacts: &[ContactTrace]) -> Vec<String> {
        let mut out = Vec::new();
        for c in contacts {
            match self.touching.iter_mut().find(|(n, _)| *n == c.name) {
                Some((_, was)) if *was != c.touching => {
                    *was = c.touching;
                    out.push(format!(
                        "sensor {} {}",
                        c.name,
                        if c.touching {
                            "touches"
                        } else {
                            "lost contact"
                        }
                    ));
                }
                Some(_) => {}
                None => self.touching.push((c.name.clone(), c.touching)),
            }
        }
        out
    }
}

fn mode(supporting: bool) -> &'static str {
    if supporting {
        "supporting"
    } else {
        "force-controlled"
    }
}

fn describe(rows: &[(usize, bool)]) -> String {
    let list = |sup: bool| {
        rows.iter()
            .filter(|(_, s)| *s == sup)
            .map(|(r, _)| r.to_string())
            .collect::<Vec<_>>()
            .join(",")
    };
    let (s, f) = (list(true), list(false));
    match (s.is_empty(), f.is_empty()) {
        (false, true) => format!("{} rows, supporting", rows.len()),
        (true, false) => format!("{} rows, force-controlled", rows.len()),
        _ => format!("rows {s} supporting, rows {f} force-controlled"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(contact: &str, row: usize, supporting: bool) -> RowDiagnostics {
        RowDiagnostics {
            contact: contact.into(),
            row,
            supporting,
            direction: [0.0, 0.0, 1.0],
            target: None,
            correction: None,
            predicted: None,
            measured: None,
            held: false,
        }
    }

    #[test]
    fn made_broken_and_mode_changes_are_reported_once() {
        let mut t = ContactTracker::default();
        let start = t.rows(&[row("l_foot", 0, true), row("l_foot", 1, true)]);
        assert_eq!(start, ["contact l_foot at start: 2 rows, supporting"]);
        assert!(t
            .rows(&[row("l_foot", 0, true), row("l_foot", 1, true)])
            .is_empty());
        let made = t.rows(&[
            row("l_foot", 0, true),
            row("l_foot", 1, false),
            row("r_hand", 0, false),
        ]);
        assert_eq!(
            made,
            [
                "contact l_foot row 1: supporting → force-controlled",
                "contact r_hand made: 1 rows, force-controlled"
            ]
        );
        assert_eq!(
            t.rows(&[row("r_hand", 0, false)]),
            ["contact l_foot broken"]
        );
    }
}
