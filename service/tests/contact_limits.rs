//! Contact limits through the node: hostile limits are refused with a reason
//! naming the contact, and the configuration is kept; every torque carries its certificate
//! (the residuals of eq. (2), the base rank, the QP's outcome, each supporting contact's
//! margins), a hold carries none; a limit no choice of the internal forces can meet is flagged
//! with its violation, and the torque stays finite.

use std::time::Instant;

use pfc_proto::config::*;
use pfc_proto::messages::*;
use pfc_service::node::{default_stack, Core, CoreSettings, StateOutcome};
use pfc_tests::fixtures;

const RHOMBUS: &str = r#"{"polygon": [[0.11, 0.0], [0.03, 0.04], [-0.05, 0.0], [0.03, -0.04]]}"#;

fn core_with(stack: StackConfig, now: Instant) -> Core {
    Core::new(
        pfc_dynamics::models::coman23(),
        "coman23".into(),
        "pfc/coman23".into(),
        stack,
        CoreSettings::default(),
        now,
    )
}

/// The torque answering the standing state `k`, decoded from its JSON.
fn torque(core: &mut Core, k: u64, now: Instant) -> Torque {
    let model = pfc_dynamics::models::coman23();
    let (q, v, w) = fixtures::standing(&model);
    match core.on_state(&encode(&fixtures::state(k, &q, &v, &w)), now) {
        StateOutcome::Answer { torque, .. } => decode::<Torque>(&encode(&torque)).unwrap(),
        other => panic!("state {k} not answered: {other:?}"),
    }
}

fn feet_with(limits: &str) -> StackConfig {
    let mut stack = default_stack();
    let limits: ContactLimits = serde_json::from_str(limits).unwrap();
    for c in &mut stack.contacts {
        c.limits = limits.clone();
    }
    stack
}

#[test]
fn hostile_limits_are_refused_naming_the_contact() {
    let now = Instant::now();
    let mut core = core_with(default_stack(), now);
    torque(&mut core, 1, now);
    let before = core.status(now).config;
    let hand = |limits: &str| {
        format!(
            r#"{{"op":"add_contact","contact":{{"name":"r_hand","frame":"r_hand","kind":"point","normal":[0,1,0],"limits":{limits}}},"duration":1.0}}"#
        )
    };
    let foot = |limits: &str| {
        format!(
            r#"{{"op":"set_stack","stack":{{"contacts":[{{"name":"l_foot","frame":"l_sole","kind":"surface","limits":{limits}}},{{"name":"r_foot","frame":"r_sole","kind":"surface"}}]}}}}"#
        )
    };
    let cases = [
        (hand(r#"{"friction": -0.5}"#), "friction -0.5"),
        (hand(r#"{"friction_faces": 2}"#), "friction_faces 2"),
        (hand(r#"{"friction_faces": 17}"#), "friction_faces 17"),
        (hand(r#"{"min_normal_force": -1}"#), "min_normal_force -1"),
        (
            hand(&format!(r#"{{"sole": {RHOMBUS}}}"#)),
            "a sole needs a surface contact",
        ),
        (
            foot(r#"{"sole": {"polygon": [[0, 0], [0.1, 0]]}}"#),
            "the sole has 2 vertices",
        ),
        (
            foot(
                r#"{"sole": {"polygon": [[0, 0], [0.1, 0], [0.05, 0.01], [0.1, 0.05], [0, 0.05]]}}"#,
            ),
            "not convex",
        ),
        (
            foot(r#"{"sole": {"x": [0.1, 0.1], "y": [-0.05, 0.05]}}"#),
            "no area",
        ),
        (foot(r#"{"sole": {"x": [0, 0.1]}}"#), "a sole: "),
        (foot(r#"{"frictoin": 0.5}"#), "unknown field"),
    ];
    for (id, (change, needle)) in cases.iter().enumerate() {
        let reply = core.on_config(
            fixtures::request("c", id as u64 + 1, change).as_bytes(),
            now,
        );
        let error = reply.error.clone().unwrap_or_default();
        assert!(!reply.accepted, "{change} was accepted");
        assert!(error.contains(needle), "'{error}' should say '{needle}'");
        if !needle.starts_with("unknown") && !needle.starts_with("a sole:") {
            assert!(error.contains("limits of contact '"), "{error}");
        }
        assert_eq!(
            core.status(now).config,
            before,
            "{change} changed the stack"
        );
    }
    assert_eq!(torque(&mut core, 2, now).status, TorqueStatus::Ok);
}

#[test]
fn every_torque_carries_its_certificate_and_a_hold_none() {
    let now = Instant::now();
    let stack = feet_with(&format!(
        r#"{{"friction": 0.8, "min_normal_force": 5, "sole": {RHOMBUS}}}"#
    ));
    let mut core = core_with(stack, now);
    let t = torque(&mut core, 1, now);
    assert_eq!(t.status, TorqueStatus::Ok);
    let c = t.certificate.expect("a certificate with the torque");
    assert_eq!(c.base_rank, 6);
    assert!(
        matches!(c.qp, QpOutcomeView::Optimal | QpOutcomeView::Free),
        "{c:?}"
    );
    assert_eq!(c.violation, 0.0);
    assert_eq!(c.force_error, Some(0.0));
    assert!(
        c.dynamics_residual < 1e-9 && c.constraint_residual < 1e-9,
        "{c:?}"
    );
    let names: Vec<_> = c.contacts.iter().map(|m| m.contact.as_str()).collect();
    assert_eq!(names, ["l_foot", "r_foot"]);
    // Standing still on two feet: each carries about half the weight, with no tangential
    // force, its CoP inside the rhombus (at most 4 cm from its nearest edge).
    let half = pfc_dynamics::models::coman23().total_mass() * 9.81 / 2.0;
    for m in &c.contacts {
        assert!((m.normal_force - half).abs() < 0.05 * half, "{m:?}");
        assert!(m.friction_margin > 0.7 * m.normal_force, "{m:?}");
        let cop = m.cop_margin.expect("a sole");
        assert!(cop > 0.0 && cop < 0.04, "{m:?}");
    }

    // A state of the wrong size: a hold, without a certificate.
    let model = pfc_dynamics::models::coman23();
    let (q, v, w) = fixtures::standing(&model);
    let bad = fixtures::state(2, &q[..q.len() - 1], &v, &w);
    match core.on_state(&encode(&bad), now) {
        StateOutcome::Answer { torque, .. } => {
            assert_eq!(torque.status, TorqueStatus::Hold);
            assert!(torque.certificate.is_none());
        }
        other => panic!("not answered: {other:?}"),
    }
}

#[test]
fn an_unreachable_limit_is_flagged_with_its_violation() {
    // Each foot asked for 400 N, the robot weighing about 2 × 152 N: no choice of the
    // internal forces meets both. The least-violating one misses each by the same amount,
    // 400 N − m g / 2.
    let now = Instant::now();
    let mut core = core_with(feet_with(r#"{"min_normal_force": 400}"#), now);
    let t = torque(&mut core, 1, now);
    assert_eq!(t.status, TorqueStatus::Ok);
    assert!(t.tau.iter().all(|x| x.is_finite()));
    let c = t.certificate.unwrap();
    assert_eq!(c.qp, QpOutcomeView::Infeasible);
    let half = pfc_dynamics::models::coman23().total_mass() * 9.81 / 2.0;
    eprintln!(
        "violation {} N, 400 N − m g / 2 = {} N",
        c.violation,
        400.0 - half
    );
    assert!(
        (c.violation - (400.0 - half)).abs() < 1e-6,
        "violation {} N, expected about {} N",
        c.violation,
        400.0 - half
    );
    // Eq. (2) still holds: q̈₁ and the (absent) force rows are untouched by the choice.
    assert!(
        c.dynamics_residual < 1e-9 && c.constraint_residual < 1e-9,
        "{c:?}"
    );
}
