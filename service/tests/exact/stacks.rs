//! The contact configurations of the exact checks: feet and a hand, 0 to 6 force rows, tilted
//! row directions, contact points offset from their frames.

use pfc_proto::config::*;
use pfc_tests::fixtures::{com_and_posture, surface, wall_hand};

/// Settings of the exact checks: no clipping (a clipped τ is not eq. (2)'s).
/// The literal eq. (2) is the least-norm τ: the QP over the internal forces is off here (the
/// `qp` module checks its choice).
pub fn settings() -> ControllerSettings {
    ControllerSettings {
        clip_to_effort_limits: false,
        internal_forces: InternalForces {
            constrained: false,
            torque_limits: false,
        },
        ..ControllerSettings::default()
    }
}

fn force_rows(rows: &[(usize, f64)]) -> Vec<ForceRow> {
    rows.iter()
        .map(|&(row, target)| ForceRow { row, target })
        .collect()
}

/// A surface contact with force-controlled rows.
pub fn surface_f(name: &str, frame: &str, rows: &[(usize, f64)]) -> ContactConfig {
    ContactConfig {
        force_control: force_rows(rows),
        ..surface(name, frame)
    }
}

/// The rows of a rotation (roll, pitch, yaw): orthonormal directions none along a world axis.
pub fn rotated(rpy: [f64; 3]) -> [[f64; 3]; 3] {
    let r = pfc_dynamics::spatial::rpy_to_matrix(rpy);
    [0, 1, 2].map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]])
}

/// The left foot at a point of its sole 4 cm ahead and 1.5 cm inside of its centre, rows
/// along rotated directions.
pub fn offset_tilted_foot(rows: &[(usize, f64)]) -> ContactConfig {
    ContactConfig {
        name: "l_foot".into(),
        frame: FrameRef::Offset {
            link: "l_sole".into(),
            offset: [0.04, 0.015, 0.0],
        },
        kind: ContactKind::Surface,
        directions: Some(rotated([0.2, -0.3, 0.5])),
        normal: None,
        force_control: force_rows(rows),
        force_gains: None,
        limits: Default::default(),
    }
}

/// The right hand on a tilted wall at a point offset from `r_hand` (a point contact, its
/// normal along no world axis).
pub fn offset_tilted_hand(rows: &[(usize, f64)]) -> ContactConfig {
    ContactConfig {
        frame: FrameRef::Offset {
            link: "r_hand".into(),
            offset: [0.03, -0.02, 0.05],
        },
        normal: Some([0.3, 1.0, -0.4]),
        ..wall_hand(rows)
    }
}

/// The stacks of the exact check, by name.
pub fn stacks() -> Vec<(&'static str, StackConfig)> {
    let r_foot_f = surface_f("r_foot", "r_sole", &[(0, 3.0), (1, -2.0), (2, 80.0)]);
    let r_foot_all = surface_f(
        "r_foot",
        "r_sole",
        &[
            (0, 1.0),
            (1, -1.0),
            (2, 60.0),
            (3, 0.5),
            (4, -0.3),
            (5, 0.1),
        ],
    );
    let l_foot_f = surface_f("l_foot", "l_sole", &[(2, 120.0)]);
    let l = || surface("l_foot", "l_sole");
    let r = || surface("r_foot", "r_sole");
    let s = |contacts: Vec<ContactConfig>| StackConfig {
        contacts,
        tasks: com_and_posture(Some([0.05, -0.02, 0.0])),
        settings: settings(),
    };
    let mut tilted_l = l();
    tilted_l.directions = Some(rotated([0.2, -0.3, 0.5]));
    tilted_l.force_control = force_rows(&[(2, 100.0), (4, 1.5)]);
    vec![
        ("one foot", s(vec![l()])),
        ("two feet", s(vec![l(), r()])),
        (
            "two feet, right foot 3 force rows",
            s(vec![l(), r_foot_f.clone()]),
        ),
        (
            "two feet, right foot 6 force rows",
            s(vec![l(), r_foot_all]),
        ),
        ("two feet, left foot normal force", s(vec![l_foot_f, r()])),
        (
            "two feet + hand, 1 force row",
            s(vec![l(), r(), wall_hand(&[(0, 20.0)])]),
        ),
        (
            "two feet + hand, 3 force rows",
            s(vec![l(), r(), wall_hand(&[(0, 20.0), (1, 0.0), (2, 0.0)])]),
        ),
        (
            "two feet + hand, hand supporting",
            s(vec![l(), r_foot_f.clone(), wall_hand(&[])]),
        ),
        // Tilted directions and offset points.
        (
            "left foot rows rotated, 2 force rows",
            s(vec![tilted_l, r()]),
        ),
        (
            "left foot offset and rotated, 4 force rows",
            s(vec![
                offset_tilted_foot(&[(0, 4.0), (1, -3.0), (2, 90.0), (5, 0.4)]),
                r(),
            ]),
        ),
        (
            "left foot offset and rotated, right foot on its front-left corner frame",
            s(vec![
                offset_tilted_foot(&[]),
                surface("r_foot", "r_sole_front_left"),
            ]),
        ),
        (
            "two feet + offset hand on a tilted wall, normal force",
            s(vec![l(), r(), offset_tilted_hand(&[(0, 20.0)])]),
        ),
        (
            "two feet + offset hand on a tilted wall, 3 force rows",
            s(vec![
                l(),
                r(),
                offset_tilted_hand(&[(0, 15.0), (1, 2.0), (2, -1.0)]),
            ]),
        ),
        (
            "offset foot + offset hand supporting, right foot 3 force rows",
            s(vec![
                offset_tilted_foot(&[]),
                r_foot_f,
                offset_tilted_hand(&[]),
            ]),
        ),
    ]
}
