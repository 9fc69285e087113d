//! The force feedback against the exact rigid-contact dynamics: with gains on, eq. (2) is
//! given `f_f* = f_ref + K_p e + K_i ∫e dt` (`e = f_ref − f_meas`, the measured wrench mapped
//! onto the row's direction), and the rows exert exactly that under rigid contacts. The
//! corrections are computed here from the documented formula; a missing or non-finite
//! measurement holds the integral and drops `K_p e`; a handover starts from the last `f_f*`.

use pfc_proto::config::*;
use pfc_proto::ContactWrench;
use pfc_tests::fixtures::surface;

use crate::ramps::{dot, report, Run};
use crate::stacks::offset_tilted_hand;

const GAINS: ForceGains = ForceGains { kp: 0.3, ki: 150.0 };

fn hand_wrench(force: [f64; 3]) -> ContactWrench {
    ContactWrench {
        name: "r_hand".into(),
        force,
        moment: [0.0; 3],
    }
}

#[test]
fn force_feedback_corrections_are_exact_and_hand_over_from_the_last_command() {
    let mut runs = Vec::new();
    for (damping, seed) in [(0.0, 31), (50.0, 32)] {
        let mut hand = offset_tilted_hand(&[(0, 20.0)]);
        hand.force_gains = Some(GAINS);
        let contacts = vec![
            surface("l_foot", "l_sole"),
            surface("r_foot", "r_sole"),
            hand,
        ];
        let mut run = Run::new(contacts, damping, seed, "force feedback on the hand");
        let out = run.step(0.0, &[], Some(&[20.0]), None);
        let row = run.rows_of(&out, "r_hand")[0];
        let n = out.rows[row].direction;
        // Measured forces off the 20 N reference, along directions that are not the row's.
        let (mut integral, mut t_last, mut command) = (0.0, 0.0, 20.0);
        for (k, f) in [[3.0, 17.5, -2.0], [1.0, 18.2, 0.5], [-2.0, 19.1, 1.0]]
            .into_iter()
            .enumerate()
        {
            let t = 0.001 * (k + 1) as f64;
            let e = 20.0 - dot(n, &f);
            integral += GAINS.ki * e * (t - t_last);
            t_last = t;
            command = 20.0 + GAINS.kp * e + integral;
            let out = run.step(t, &[hand_wrench(f)], Some(&[command]), None);
            assert_eq!(out.feedback_missing, 0);
            assert!((out.rows[row].force - 20.0).abs() < 1e-12, "the reference");
            assert!((out.rows[row].correction - (command - 20.0)).abs() < 1e-12);
        }
        // No measurement, then a non-finite one: feed-forward plus the integral held.
        for (k, w) in [vec![], vec![hand_wrench([f64::NAN, 18.0, 0.0])]]
            .into_iter()
            .enumerate()
        {
            let t = 0.004 + 0.001 * k as f64;
            let out = run.step(t, &w, Some(&[20.0 + integral]), None);
            assert_eq!(out.feedback_missing, 1, "at t = {t}");
            command = 20.0 + integral;
        }
        // Handed over from the last f_f* (reference plus correction), not from the reference.
        run.hand_over(("r_hand", 0), 0.005, (row, command), &[0.05, 0.15, 0.25]);
        runs.push(run);
    }
    report(&runs, "force feedback");
}
