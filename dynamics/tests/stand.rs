//! The feet and the standing pose of coman23, IIT's CoMan, and the humanoids of
//! example-robot-data: soles found, flat to 1e-9 rad on the ground to 1e-9 m, the COM over
//! their middle to 1e-9 m, knees bent, every joint within its limits.

use std::path::{Path, PathBuf};

use pfc_dynamics::feet::{find_feet, Feet, FeetOptions, SoleSource};
use pfc_dynamics::stand::{stand, StandOptions, Standing};
use pfc_dynamics::{collision, models, Data, Model};

/// The feet and the standing pose of `robot`, checked.
fn check(robot: &str, opts: &StandOptions) -> (Model, Feet, Standing) {
    let model = models::load(robot).unwrap_or_else(|e| panic!("{robot}: {e}"));
    let shapes = collision::load_collisions(robot, &model).expect("collisions");
    let feet = find_feet(&model, &shapes, &FeetOptions::default())
        .unwrap_or_else(|e| panic!("{robot}: {e}"));
    let pose = stand(&model, &feet, opts).unwrap_or_else(|e| panic!("{robot}: {e}"));
    let mut data = Data::new(&model);
    let zero = nalgebra::DVector::zeros(model.nv);
    pfc_dynamics::center_of_mass(&model, &mut data, &pose.q, &zero, &zero);
    let mut mid = nalgebra::Vector3::zeros();
    for sole in feet.both() {
        let mut p = sole.point();
        p.offset += sole.centre();
        let m = p.placement(&model, &data);
        // The sole normal's angle from the vertical: |R·e_z × e_z| (exact near zero).
        let tilt = m.rotation[(0, 2)].hypot(m.rotation[(1, 2)]);
        assert!(
            tilt < 1e-9,
            "{robot}: {:?} sole tilted {tilt:e} rad",
            sole.side
        );
        assert!(
            m.translation.z.abs() < 1e-9,
            "{robot}: {:?} sole at z = {:e}",
            sole.side,
            m.translation.z
        );
        mid += m.translation / 2.0;
    }
    let off = (data.com - mid).xy().norm();
    assert!(
        off < 1e-9,
        "{robot}: the COM is {off:e} m off the soles' middle"
    );
    assert!(
        mid.xy().norm() < 1e-9,
        "{robot}: the soles' middle at {mid:?}"
    );
    assert!(
        pose.residual < 1e-9,
        "{robot}: residual {:e}",
        pose.residual
    );
    for j in model.joints.iter().skip(2) {
        let x = pose.joints[&j.name];
        assert!(
            x >= j.limits.lower && x <= j.limits.upper,
            "{robot}: {} at {x}",
            j.name
        );
    }
    eprintln!(
        "{robot}: soles '{}' {:.3} × {:.3} m ({:?}), '{}'; leg {:.3} m; knees {:?} at {:?}; \
         base height {:.4} m; COM height {:.4} m",
        feet.left.frame_name,
        feet.left.length(),
        feet.left.width(),
        feet.left.source,
        feet.right.frame_name,
        pose.leg_length,
        pose.knees,
        pose.knees
            .iter()
            .map(|k| pose.joints[k])
            .collect::<Vec<_>>(),
        pose.q[2],
        data.com.z,
    );
    (model, feet, pose)
}

#[test]
fn coman23_stands_on_its_sole_corners() {
    let (_, feet, pose) = check("coman23", &StandOptions::default());
    assert_eq!(feet.left.frame_name, "l_sole");
    assert_eq!(feet.right.frame_name, "r_sole");
    assert!(matches!(feet.left.source, SoleSource::CornerFrames(_)));
    // Knees bent forward (coman23's knees flex positively), by about 2·acos(0.95).
    for k in &pose.knees {
        assert!(pose.joints[k] > 0.4 && pose.joints[k] < 0.9, "{k}");
    }
}

#[test]
fn a_crouch_lowers_the_base_by_its_fraction_of_the_leg() {
    let (_, _, low) = check(
        "coman23",
        &StandOptions {
            crouch: 0.08,
            ..Default::default()
        },
    );
    let (_, _, high) = check(
        "coman23",
        &StandOptions {
            crouch: 0.02,
            ..Default::default()
        },
    );
    let drop = high.q[2] - low.q[2];
    assert!((drop - 0.06 * low.leg_length).abs() < 1e-9, "{drop}");
}

#[test]
fn iit_coman_stands() {
    let path = pfc_tests::outside::coman_urdf();
    let (_, feet, _) = check(path.to_str().unwrap(), &StandOptions::default());
    assert_eq!(feet.left.frame_name, "l_sole");
    // Its corner links: 0.20 m × 0.10 m.
    assert!((feet.left.length() - 0.20).abs() < 1e-12);
    assert!((feet.left.width() - 0.10).abs() < 1e-12);
}

fn robot(rel: &str) -> PathBuf {
    Path::new(&pfc_tests::outside::example_robot_data()).join(rel)
}

#[test]
fn talos_stands_on_its_mesh_sole_and_in_half_sitting() {
    let path = robot("talos_data/robots/talos_reduced.urdf");
    let (_, feet, _) = check(path.to_str().unwrap(), &StandOptions::default());
    assert_eq!(feet.left.frame_name, "left_sole_link");
    assert_eq!(feet.left.source, SoleSource::Collision);
    let srdf = std::fs::read_to_string(robot("talos_data/srdf/talos.srdf")).unwrap();
    let reference = pfc_dynamics::srdf::group_state(&srdf, "half_sitting").unwrap();
    let opts = StandOptions {
        reference: Some(reference.clone()),
        ..Default::default()
    };
    let (_, _, pose) = check(path.to_str().unwrap(), &opts);
    // Half-sitting already has flat feet and the COM near the middle: little changes.
    let knee = pose.joints["leg_left_4_joint"];
    assert!(
        (knee - reference["leg_left_4_joint"]).abs() < 0.05,
        "{knee}"
    );
}

#[test]
fn g1_stands_on_its_collision_spheres() {
    let path = robot("g1_description/urdf/g1_29dof_rev_1_0.urdf");
    let (_, feet, _) = check(path.to_str().unwrap(), &StandOptions::default());
    assert_eq!(feet.left.frame_name, "left_ankle_roll_link");
    // Spheres of 5 mm at x = −0.05 and 0.12, y = ±0.025 (back) and ±0.03 (front).
    assert!(
        (feet.left.length() - 0.17).abs() < 1e-9,
        "{}",
        feet.left.length()
    );
    assert!(
        (feet.left.width() - 0.06).abs() < 1e-9,
        "{}",
        feet.left.width()
    );
}

/// iCub names its soles (`l_sole`, `r_sole`) but draws its feet in Collada, which is not read:
/// with the size given it stands. Its soles' x axes (its toes) point along the world's −x at
/// the neutral pose (iCub's base frame faces backwards): they keep facing there, flat, the
/// knees bent towards the toes.
#[test]
fn icub_stands_on_soles_of_the_size_given() {
    let path = robot("icub_description/robots/icub_reduced.urdf");
    let path = path.to_str().unwrap();
    let model = models::load(path).unwrap();
    let shapes = collision::load_collisions(path, &model).unwrap();
    let opts = FeetOptions {
        sole_size: Some([0.15, 0.06]),
        ..Default::default()
    };
    let feet = find_feet(&model, &shapes, &opts).unwrap();
    assert_eq!(feet.left.source, SoleSource::Given);
    let pose = stand(&model, &feet, &StandOptions::default()).unwrap();
    let mut data = Data::new(&model);
    let neutral = model.neutral();
    for (q, what) in [(&neutral, "neutral"), (&pose.q, "standing")] {
        pfc_dynamics::forward_kinematics(&model, &mut data, q);
        let m = feet.left.point().placement(&model, &data);
        let x = m.rotation.column(0);
        eprintln!(
            "iCub's left sole x axis, {what}: [{:.3}, {:.3}, {:.3}]",
            x[0], x[1], x[2]
        );
        if what == "standing" {
            assert!(m.rotation[(0, 2)].hypot(m.rotation[(1, 2)]) < 1e-9);
        }
    }
    pfc_dynamics::forward_kinematics(&model, &mut data, &neutral);
    let yaw0 = {
        let r = feet.left.point().placement(&model, &data).rotation;
        r[(1, 0)].atan2(r[(0, 0)])
    };
    pfc_dynamics::forward_kinematics(&model, &mut data, &pose.q);
    let r = feet.left.point().placement(&model, &data).rotation;
    assert!((r[(1, 0)].atan2(r[(0, 0)]) - yaw0).abs() < 1e-9);
    for j in model.joints.iter().skip(2) {
        let x = pose.joints[&j.name];
        assert!(x >= j.limits.lower && x <= j.limits.upper, "{}", j.name);
    }
}

/// Every humanoid of example-robot-data: TALOS (5 URDFs) and G1 (2) stand as found; the
/// others are refused naming what to pass (iCub and Romeo: Collada feet, which are not read;
/// the rest: no sole frame and no foot collision geometry).
#[test]
fn example_robot_data_humanoids_stand_or_say_why() {
    let list = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scripts/example_robot_data_humanoids.txt"
    );
    let list = std::fs::read_to_string(list).unwrap();
    let mut standing = Vec::new();
    for rel in list
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
    {
        let path = robot(rel);
        let path = path.to_str().unwrap();
        let model = models::load(path).unwrap();
        let shapes = collision::load_collisions(path, &model).unwrap();
        match find_feet(&model, &shapes, &FeetOptions::default()) {
            Ok(_) => {
                check(path, &StandOptions::default());
                standing.push(rel.split('/').next().unwrap());
            }
            Err(e) => {
                let why = e.to_string();
                eprintln!("{rel}: {why}");
                assert!(why.contains("pass --"), "{rel}: {why}");
            }
        }
    }
    standing.dedup();
    assert_eq!(standing, ["talos_data", "g1_description"]);
}
