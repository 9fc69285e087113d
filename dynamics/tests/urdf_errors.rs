//! Every `ModelError` the URDF loader can return, each from a small URDF that has exactly that
//! fault, with a message that names the culprit; and the corner cases that must load (a
//! massless link without `<inertial>`, a round-off of 1e-20 in an inertia, and, with a
//! warning, principal moments that violate the triangle inequality, a rotational inertia
//! without mass, a link that is not positive semi-definite in a body that is; IIT's CoMan with
//! its massless root link).

use nalgebra::{Matrix3, Vector3};
use pfc_dynamics::urdf::{load_urdf_file, load_urdf_str, load_urdf_str_with, RootJoint};
use pfc_dynamics::{
    check_inertia, Inertia, JointKind, JointLimits, JointModel, Model, ModelError, ModelWarning,
    Se3,
};

/// A link with a valid inertia (a 1 kg box of 0.1 × 0.2 × 0.3 m).
fn link(name: &str) -> String {
    format!(
        r#"<link name="{name}"><inertial><mass value="1"/>
           <inertia ixx="0.010833" ixy="0" ixz="0" iyy="0.008333" iyz="0" izz="0.004167"/>
           </inertial></link>"#
    )
}

/// A link whose inertial block is `<mass value="{mass}"/><inertia {inertia}/>`.
fn link_with(name: &str, mass: &str, inertia: &str) -> String {
    format!(
        r#"<link name="{name}"><inertial><mass value="{mass}"/><inertia {inertia}/></inertial></link>"#
    )
}

/// A joint of type `kind` about `axis` with the given origin.
fn joint_full(name: &str, kind: &str, parent: &str, child: &str, axis: &str, xyz: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
           <origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>
           <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>"#
    )
}

/// A revolute joint about z at the parent's origin.
fn joint(name: &str, parent: &str, child: &str) -> String {
    joint_full(name, "revolute", parent, child, "0 0 1", "0 0 0.1")
}

fn robot(parts: &[String]) -> String {
    format!(
        r#"<?xml version="1.0"?><robot name="test">{}</robot>"#,
        parts.concat()
    )
}

/// Loads `urdf`, expecting an error; returns it with its message.
fn error_of(urdf: &str) -> (ModelError, String) {
    match load_urdf_str(urdf) {
        Ok(model) => panic!(
            "expected an error, the URDF loaded ({} joints)",
            model.njoints()
        ),
        Err(e) => {
            let message = e.to_string();
            (e, message)
        }
    }
}

/// Asserts that the message names every one of `words`.
fn assert_mentions(message: &str, words: &[&str]) {
    for w in words {
        assert!(
            message.contains(w),
            "message {message:?} does not mention {w:?}"
        );
    }
}

#[test]
fn a_valid_two_link_robot_loads() {
    let model = load_urdf_str(&robot(&[
        link("base"),
        link("arm"),
        joint("shoulder", "base", "arm"),
    ]))
    .expect("valid URDF");
    assert_eq!((model.nq, model.nv), (8, 7));
}

#[test]
fn malformed_xml_is_a_parse_error() {
    let (e, message) = error_of("<robot name='r'><link name='a'></robot>");
    assert!(matches!(e, ModelError::Parse(_)), "{e:?}");
    assert_mentions(&message, &["URDF parse error"]);
}

#[test]
fn a_robot_without_links_is_refused() {
    let (e, message) = error_of(r#"<?xml version="1.0"?><robot name="empty"></robot>"#);
    assert_eq!(e, ModelError::NoLinks);
    assert_mentions(&message, &["no links"]);
}

#[test]
fn a_fixed_base_robot_without_movable_joints_is_refused() {
    let urdf = robot(&[link("base")]);
    let e = load_urdf_str_with(&urdf, RootJoint::Fixed).expect_err("nothing moves");
    assert_eq!(e, ModelError::NoJoints);
    assert_mentions(&e.to_string(), &["no joints"]);
}

#[test]
fn a_joint_naming_a_missing_link_is_refused() {
    for (parent, child) in [("base", "ghost"), ("ghost", "arm")] {
        let urdf = robot(&[link("base"), link("arm"), joint("shoulder", parent, child)]);
        let (e, message) = error_of(&urdf);
        assert_eq!(
            e,
            ModelError::MissingLink {
                joint: "shoulder".into(),
                link: "ghost".into()
            }
        );
        assert_mentions(&message, &["'shoulder'", "'ghost'", "does not exist"]);
    }
}

#[test]
fn a_link_with_two_parents_is_refused() {
    let urdf = robot(&[
        link("base"),
        link("a"),
        link("b"),
        joint("j1", "base", "a"),
        joint("j2", "base", "b"),
        joint("j3", "a", "b"),
    ]);
    let (e, message) = error_of(&urdf);
    assert_eq!(e, ModelError::TwoParents("b".into()));
    assert_mentions(&message, &["'b'", "more than one joint"]);
}

#[test]
fn a_cycle_through_every_link_is_refused() {
    let urdf = robot(&[
        link("a"),
        link("b"),
        link("c"),
        joint("ab", "a", "b"),
        joint("bc", "b", "c"),
        joint("ca", "c", "a"),
    ]);
    let (e, message) = error_of(&urdf);
    assert!(matches!(e, ModelError::NotATree(_)), "{e:?}");
    assert_mentions(&message, &["not form a tree", "cycle"]);
}

#[test]
fn a_cycle_beside_the_tree_is_refused() {
    // `base` is the only root; `b` and `c` are each other's parent, unreachable from it.
    let urdf = robot(&[
        link("base"),
        link("a"),
        link("b"),
        link("c"),
        joint("base_a", "base", "a"),
        joint("bc", "b", "c"),
        joint("cb", "c", "b"),
    ]);
    let (e, message) = error_of(&urdf);
    assert!(matches!(e, ModelError::NotATree(_)), "{e:?}");
    assert_mentions(&message, &["not connected to the root", "cycle"]);
}

#[test]
fn several_roots_are_refused_with_their_names() {
    let urdf = robot(&[link("base"), link("arm"), link("stray")]);
    let urdf = urdf.replace(
        "</robot>",
        &format!("{}</robot>", joint("j", "base", "arm")),
    );
    let (e, message) = error_of(&urdf);
    assert!(matches!(e, ModelError::NotATree(_)), "{e:?}");
    assert_mentions(&message, &["base", "stray", "one root"]);
}

#[test]
fn unsupported_joint_types_are_refused_with_their_type() {
    for kind in ["floating", "planar", "spherical"] {
        let urdf = robot(&[
            link("base"),
            link("arm"),
            joint_full("free", kind, "base", "arm", "0 0 1", "0 0 0"),
        ]);
        let (e, message) = error_of(&urdf);
        assert_eq!(
            e,
            ModelError::UnsupportedJoint {
                joint: "free".into(),
                kind: kind.into()
            }
        );
        assert_mentions(&message, &["'free'", kind, "not supported"]);
    }
}

#[test]
fn a_zero_axis_is_refused() {
    for kind in ["revolute", "continuous", "prismatic"] {
        let urdf = robot(&[
            link("base"),
            link("arm"),
            joint_full("shoulder", kind, "base", "arm", "0 0 0", "0 0 0"),
        ]);
        let (e, message) = error_of(&urdf);
        assert_eq!(e, ModelError::BadAxis("shoulder".into()), "{kind}");
        assert_mentions(&message, &["'shoulder'", "zero or non-finite axis"]);
    }
}

#[test]
fn a_non_finite_axis_is_refused() {
    let urdf = robot(&[
        link("base"),
        link("arm"),
        joint_full("shoulder", "revolute", "base", "arm", "0 NaN 1", "0 0 0"),
    ]);
    let (e, _) = error_of(&urdf);
    assert_eq!(e, ModelError::BadAxis("shoulder".into()));
}

#[test]
fn nan_in_a_joint_origin_is_refused() {
    let urdf = robot(&[
        link("base"),
        link("arm"),
        joint_full("shoulder", "revolute", "base", "arm", "0 0 1", "0 NaN 0.1"),
    ]);
    let (e, message) = error_of(&urdf);
    assert_eq!(e, ModelError::NonFinite("the origin of 'shoulder'".into()));
    assert_mentions(&message, &["non-finite", "'shoulder'"]);
}

#[test]
fn infinity_in_an_inertial_origin_is_refused() {
    let arm = r#"<link name="arm"><inertial><origin xyz="0 inf 0"/><mass value="1"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>"#;
    let urdf = robot(&[
        link("base"),
        arm.to_string(),
        joint("shoulder", "base", "arm"),
    ]);
    let (e, message) = error_of(&urdf);
    assert_eq!(e, ModelError::NonFinite("the origin of 'arm'".into()));
    assert_mentions(&message, &["non-finite", "'arm'"]);
}

/// Loads base + `arm` (with the given inertial values) and expects `BadInertia` on `arm`.
fn assert_bad_inertia(mass: &str, inertia: &str, why: &str) {
    let urdf = robot(&[
        link("base"),
        link_with("arm", mass, inertia),
        joint("shoulder", "base", "arm"),
    ]);
    let (e, message) = error_of(&urdf);
    match &e {
        ModelError::BadInertia { body, why: w } if body == "arm" && w.starts_with(why) => {}
        other => {
            panic!("mass {mass}, inertia {inertia}: expected a bad inertia ({why}), got {other:?}")
        }
    }
    assert_mentions(&message, &["'arm'", "invalid inertia", why]);
}

/// The one warning of `model`, which must prevent simulation.
fn the_unphysical_warning(model: &Model) -> &ModelWarning {
    let unphysical: Vec<_> = model
        .warnings
        .iter()
        .filter(|w| w.prevents_simulation())
        .collect();
    assert_eq!(unphysical.len(), 1, "{:?}", model.warnings);
    unphysical[0]
}

/// `arm`'s body is not positive semi-definite with smallest moment `smallest` (to 1e-15): the
/// model loads (as in Pinocchio) with that warning, which prevents simulation.
fn assert_not_psd(mass: &str, inertia: &str, smallest: f64) {
    let model = load_arm(mass, inertia).expect("Pinocchio loads it: a warning, not a refusal");
    match the_unphysical_warning(&model) {
        ModelWarning::NotPositiveSemiDefinite {
            body,
            links,
            smallest_moment,
            ..
        } => {
            assert_eq!(
                (body.as_str(), &links[..]),
                ("shoulder", &["arm".to_string()][..])
            );
            assert!(
                (smallest_moment - smallest).abs() < 1e-15,
                "{smallest_moment}"
            );
        }
        other => panic!("mass {mass}, inertia {inertia}: {other:?}"),
    }
}

#[test]
fn a_negative_mass_loads_with_a_warning_that_prevents_simulation() {
    // Pinocchio loads it; the algorithms compute with it; no body has it.
    let model = load_arm(
        "-1",
        r#"ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01""#,
    )
    .expect("a warning, not a refusal");
    assert_eq!(
        the_unphysical_warning(&model),
        &ModelWarning::NegativeMass {
            link: "arm".into(),
            mass: -1.0
        }
    );
    assert_mentions(&model.warnings[0].to_string(), &["'arm'", "negative mass"]);
}

#[test]
fn a_non_finite_mass_or_inertia_is_refused() {
    assert_bad_inertia(
        "NaN",
        r#"ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01""#,
        "non-finite mass or centre of mass",
    );
    assert_bad_inertia(
        "1",
        r#"ixx="0.01" ixy="0" ixz="0" iyy="inf" iyz="0" izz="0.01""#,
        "non-finite rotational inertia",
    );
}

#[test]
fn a_rotational_inertia_that_is_not_positive_semi_definite_loads_with_a_warning() {
    // A negative principal moment.
    assert_not_psd(
        "1",
        r#"ixx="-0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01""#,
        -0.01,
    );
    // Positive diagonal, but the products of inertia make an eigenvalue negative (0.01 − 0.02).
    assert_not_psd(
        "1",
        r#"ixx="0.01" ixy="0.02" ixz="0" iyy="0.01" iyz="0" izz="0.01""#,
        -0.01,
    );
    let model = load_arm(
        "1",
        r#"ixx="-0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01""#,
    )
    .unwrap();
    assert_mentions(
        &model.warnings[0].to_string(),
        &[
            "'shoulder'",
            "\"arm\"",
            "not positive semi-definite",
            "cannot be simulated",
        ],
    );
}

/// A two-link robot whose arm has `mass` and `inertia`, loaded.
fn load_arm(mass: &str, inertia: &str) -> Result<Model, ModelError> {
    load_urdf_str(&robot(&[
        link("base"),
        link_with("arm", mass, inertia),
        joint("shoulder", "base", "arm"),
    ]))
}

#[test]
fn a_round_off_of_1e_20_on_a_point_mass_is_zero() {
    // iCub's l_ankle_2 (icub_reduced.urdf, example-robot-data): a 0.2675 kg point mass written
    // with ixz = 1.35525e-20, hence principal moments ±1.4e-20. The tolerance is
    // 1e-9·max(m·1 m², |λ|) = 2.7e-10 kg·m²: it loads, as in Pinocchio, without an inertia
    // warning. (Here the point mass sits on the shoulder's axis, so the shoulder moves no
    // inertia about it: that, not the round-off, is the one warning. In iCub it is not alone.)
    let model = load_arm(
        "0.2675",
        r#"ixx="0" ixy="0" ixz="1.35525e-20" iyy="0" iyz="0" izz="0""#,
    )
    .expect("a round-off is zero");
    assert_eq!(
        model.warnings,
        vec![ModelWarning::SingularJoint("shoulder".into())]
    );
    // The same off-diagonal round-off on a body with moments: nothing either.
    let model = load_arm(
        "1",
        r#"ixx="0.01" ixy="1e-20" ixz="0" iyy="0.01" iyz="-1e-20" izz="0.01""#,
    )
    .unwrap();
    assert!(model.warnings.is_empty());
}

#[test]
fn the_psd_tolerance_is_1e_9_of_the_inertias_scale() {
    // m = 1 kg, moments ≤ 0.02: the scale is max(m·1 m², |λ|) = 1, the tolerance 1e-9 kg·m².
    let within = r#"ixx="-0.9e-9" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01""#;
    let beyond = r#"ixx="-1.1e-9" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01""#;
    let model = load_arm("1", within).unwrap();
    assert!(
        model.warnings.is_empty(),
        "−0.9e-9 is round-off on a 1 kg body"
    );
    assert_not_psd("1", beyond, -1.1e-9);
    // On a 1 g body the same −0.9e-9 kg·m² is real (tolerance 1e-12): a warning.
    assert_not_psd(
        "0.001",
        r#"ixx="-0.9e-9" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7""#,
        -0.9e-9,
    );
    // A heavy body's scale is its largest moment when that exceeds m·1 m².
    let heavy = r#"ixx="-1.9e-9" ixy="0" ixz="0" iyy="2" iyz="0" izz="2""#;
    let model = load_arm("1", heavy).unwrap();
    assert!(
        model.warnings.is_empty(),
        "tolerance 2e-9 against moments of 2 kg·m²"
    );
    // The message gives the moment and the tolerance.
    let model = load_arm("1", beyond).unwrap();
    assert_mentions(
        &model.warnings[0].to_string(),
        &["-1.1000e-9 kg·m²", "1.0e-9"],
    );
}

#[test]
fn a_link_that_is_not_psd_welded_into_a_body_that_is_is_a_warning() {
    // The link "cover" (−1e-4 about x) is welded to "arm" (0.01 about every axis): the body
    // is physical, so the model loads, with a warning naming the link and its body.
    let urdf = robot(&[
        link("base"),
        link_with(
            "arm",
            "1",
            r#"ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01""#,
        ),
        link_with(
            "cover",
            "0.1",
            r#"ixx="-1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4""#,
        ),
        joint("shoulder", "base", "arm"),
        joint_full("weld", "fixed", "arm", "cover", "0 0 1", "0 0 0"),
    ]);
    let model = load_urdf_str(&urdf).expect("the body is positive semi-definite");
    assert_eq!(model.warnings.len(), 1, "{:?}", model.warnings);
    match &model.warnings[0] {
        ModelWarning::LinkNotPositiveSemiDefinite {
            link,
            body,
            smallest_moment,
            ..
        } => {
            assert_eq!((link.as_str(), body.as_str()), ("cover", "shoulder"));
            assert!((smallest_moment + 1e-4).abs() < 1e-15, "{smallest_moment}");
        }
        other => panic!("{other:?}"),
    }
    assert_mentions(&model.warnings[0].to_string(), &["'cover'", "'shoulder'"]);
    assert!(!model.warnings[0].prevents_simulation());
    // Welded into a body it makes non-PSD (−0.02 + 0.01 < 0): the body's warning, naming the
    // link, and it prevents simulation.
    let urdf = urdf.replace(r#"ixx="-1e-4""#, r#"ixx="-0.02""#);
    let model = load_urdf_str(&urdf).expect("a warning, not a refusal");
    match the_unphysical_warning(&model) {
        ModelWarning::NotPositiveSemiDefinite { body, links, .. } => {
            assert_eq!(
                (body.as_str(), &links[..]),
                ("shoulder", &["cover".to_string()][..])
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn principal_moments_violating_the_triangle_inequality_load_with_a_warning() {
    // 0.01 + 0.01 < 0.03: no mass distribution has these moments, but public models do
    // (Romeo's shoulders), Pinocchio accepts them and the algorithms only need a positive
    // semi-definite inertia: the model loads, with a warning.
    let model = load_arm(
        "1",
        r#"ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.03""#,
    )
    .expect("accepted, as in Pinocchio");
    let arm = model.joint_id("shoulder").unwrap();
    assert!((model.inertias[arm].rotational.m33 - 0.03).abs() < 1e-15);
    assert_eq!(model.warnings.len(), 1);
    match &model.warnings[0] {
        ModelWarning::TriangleInequality { body, excess, .. } => {
            assert_eq!(body, "arm");
            assert!((excess - 0.01).abs() < 1e-15);
        }
        other => panic!("{other:?}"),
    }
    assert_mentions(&model.warnings[0].to_string(), &["'arm'", "triangle"]);
    // Equality (a flat plate, 0.01 + 0.02 = 0.03) and a violation within round-off: no warning.
    for izz in ["0.03", "0.0300000005"] {
        let inertia = format!(r#"ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="{izz}""#);
        assert!(
            load_arm("1", &inertia).unwrap().warnings.is_empty(),
            "{izz}"
        );
    }
}

#[test]
fn a_rotational_inertia_without_mass_loads_with_a_warning() {
    // Pinocchio keeps such an inertia; so does the loader, and says it is not physical.
    let model = load_arm(
        "0",
        r#"ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01""#,
    )
    .expect("accepted, as in Pinocchio");
    let arm = model.joint_id("shoulder").unwrap();
    assert_eq!(model.inertias[arm].mass, 0.0);
    assert!((model.inertias[arm].rotational.m33 - 0.01).abs() < 1e-15);
    assert!(matches!(
        &model.warnings[..],
        [ModelWarning::InertiaWithoutMass { body, .. }] if body == "arm"
    ));
}

#[test]
fn a_non_symmetric_rotational_inertia_is_refused() {
    // A URDF gives six values, so its inertia is symmetric by construction; the check guards
    // inertias built in code, through the same function the loader uses.
    let inertia = Inertia::new(
        1.0,
        Vector3::zeros(),
        Matrix3::new(0.01, 0.001, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.01),
    );
    let e = check_inertia("tool", &inertia).expect_err("not symmetric");
    assert_eq!(
        e,
        ModelError::BadInertia {
            body: "tool".into(),
            why: "rotational inertia is not symmetric".into()
        }
    );
    assert_mentions(&e.to_string(), &["'tool'", "not symmetric"]);
}

#[test]
fn a_robot_without_mass_is_refused() {
    let urdf = robot(&["<link name=\"base\"/>".to_string()]);
    let (e, message) = error_of(&urdf);
    assert_eq!(e, ModelError::Massless);
    assert_mentions(&message, &["no mass"]);
}

#[test]
fn a_joint_moving_a_massless_subtree_loads_with_a_warning() {
    // `arm` and its fixed child `tip` carry nothing: M would have a zero row for `shoulder`.
    let urdf = robot(&[
        link("base"),
        "<link name=\"arm\"/>".to_string(),
        "<link name=\"tip\"/>".to_string(),
        joint("shoulder", "base", "arm"),
        joint_full("tip_joint", "fixed", "arm", "tip", "1 0 0", "0.1 0 0"),
    ]);
    // Pinocchio loads it; pfc warns (the model computes but cannot be simulated).
    let model = load_urdf_str(&urdf).unwrap();
    assert_eq!(
        model.warnings,
        vec![ModelWarning::SingularJoint("shoulder".into())]
    );
    assert_mentions(&model.warnings[0].to_string(), &["'shoulder'", "singular"]);
}

#[test]
fn a_point_mass_spinning_on_its_own_axis_loads_with_a_warning() {
    // A mass with no rotational inertia, on the axis of the joint that spins it: the joint
    // moves mass, but no inertia about its axis.
    let urdf = robot(&[
        link("base"),
        link_with(
            "rotor",
            "0.5",
            r#"ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0""#,
        ),
        joint("spin", "base", "rotor"),
    ]);
    let model = load_urdf_str(&urdf).unwrap();
    assert_eq!(
        model.warnings,
        vec![ModelWarning::SingularJoint("spin".into())]
    );
}

#[test]
fn duplicate_link_or_joint_names_are_refused() {
    let urdf = robot(&[
        link("base"),
        link("arm"),
        link("arm"),
        joint("shoulder", "base", "arm"),
    ]);
    let (e, message) = error_of(&urdf);
    assert_eq!(e, ModelError::DuplicateName("arm".into()));
    assert_mentions(&message, &["'arm'", "used twice"]);

    let urdf = robot(&[
        link("base"),
        link("a"),
        link("b"),
        joint("shoulder", "base", "a"),
        joint("shoulder", "base", "b"),
    ]);
    let (e, _) = error_of(&urdf);
    assert_eq!(e, ModelError::DuplicateName("shoulder".into()));
}

#[test]
fn a_link_and_a_joint_may_share_a_name() {
    // Different kinds of frame (as in Pinocchio): not a duplicate.
    let urdf = robot(&[link("base"), link("arm"), joint("arm", "base", "arm")]);
    let model = load_urdf_str(&urdf).expect("a link and a joint named alike");
    assert_eq!(model.joint_id("arm"), Some(2));
}

#[test]
fn a_missing_file_is_an_io_error_naming_the_path() {
    let e = load_urdf_file("/nonexistent/robot.urdf").expect_err("no such file");
    assert!(matches!(e, ModelError::Io { .. }), "{e:?}");
    assert_mentions(&e.to_string(), &["/nonexistent/robot.urdf"]);
}

#[test]
fn model_building_errors_name_the_joint() {
    // Not reachable from a URDF (the loader builds the tree itself), but part of the API.
    let mut model = Model::new("built");
    let revolute = JointModel::Revolute { axis: Vector3::z() };
    let limits = JointLimits::default();
    let e = model
        .add_joint(
            3,
            "j",
            JointKind::Revolute,
            revolute,
            Se3::identity(),
            limits,
        )
        .expect_err("no joint 3");
    assert_eq!(
        e,
        ModelError::UnknownParent {
            joint: "j".into(),
            parent: 3
        }
    );
    let j = model
        .add_joint(
            0,
            "j",
            JointKind::Revolute,
            revolute,
            Se3::identity(),
            limits,
        )
        .unwrap();
    let e = model
        .add_joint(
            j,
            "base",
            JointKind::FreeFlyer,
            JointModel::FreeFlyer,
            Se3::identity(),
            limits,
        )
        .expect_err("a free-flyer under a joint");
    assert_eq!(e, ModelError::FreeFlyerNotRoot("base".into()));
    let e = model
        .add_joint(
            0,
            "j",
            JointKind::Revolute,
            revolute,
            Se3::identity(),
            limits,
        )
        .expect_err("two joints named j");
    assert_eq!(e, ModelError::DuplicateName("j".into()));
    let zero = JointModel::Prismatic {
        axis: Vector3::zeros(),
    };
    let e = model
        .add_joint(
            0,
            "slide",
            JointKind::Prismatic,
            zero,
            Se3::identity(),
            limits,
        )
        .expect_err("zero axis");
    assert_eq!(e, ModelError::BadAxis("slide".into()));
}

#[test]
fn a_massless_link_without_inertial_loads() {
    // `hip_cross` carries nothing but has massive children: the joints above it still move
    // inertia, so the model is valid (as in all_joints.urdf and IIT's CoMan).
    let urdf = robot(&[
        link("base"),
        "<link name=\"hip_cross\"/>".to_string(),
        link("thigh"),
        joint("hip_yaw", "base", "hip_cross"),
        joint_full(
            "hip_roll",
            "revolute",
            "hip_cross",
            "thigh",
            "1 0 0",
            "0 0 -0.05",
        ),
    ]);
    let model = load_urdf_str(&urdf).expect("massless intermediate link");
    assert_eq!(model.nv, 8);
    let hip = model.joint_id("hip_yaw").unwrap();
    assert_eq!(model.inertias[hip].mass, 0.0);
    // A massless root link, as in IIT's CoMan.
    let urdf = robot(&[
        "<link name=\"world_ref\"/>".to_string(),
        link("pelvis"),
        link("thigh"),
        joint_full("root_fix", "fixed", "world_ref", "pelvis", "1 0 0", "0 0 0"),
        joint("hip", "pelvis", "thigh"),
    ]);
    let model = load_urdf_str(&urdf).expect("massless root link");
    assert_eq!((model.nq, model.nv), (8, 7));
    assert!((model.total_mass() - 2.0).abs() < 1e-12);
}

#[test]
fn iit_coman_loads() {
    let path = pfc_tests::outside::coman_urdf();
    let model = load_urdf_file(path).expect("IIT's CoMan loads");
    assert_eq!((model.nq, model.nv), (30, 29));
    assert!(model.total_mass() > 20.0 && model.total_mass() < 40.0);
}

/// The humanoids of example-robot-data (pip `example-robot-data`, 6.0.0), whose `robots`
/// folder the environment variable `EXAMPLE_ROBOT_DATA` names (`scripts/test` makes the venv
/// and sets it; e.g.
/// `$VENV/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots`): every one
/// loads, warnings aside, as in Pinocchio. `romeo_laas_small.urdf`'s base body has a principal
/// moment of −0.021 kg·m² (5.1 kg, moments up to 0.099 kg·m²: not a round-off): it loads with a
/// warning that prevents simulation.
/// The list is `scripts/example_robot_data_humanoids.txt`, which `scripts/check_humanoids.py`
/// compares with Pinocchio.
#[test]
fn example_robot_data_humanoids_load() {
    let list = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scripts/example_robot_data_humanoids.txt"
    );
    let list = std::fs::read_to_string(list).unwrap_or_else(|e| panic!("{list}: {e}"));
    let robots: Vec<&str> = list
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .collect();
    assert_eq!(robots.len(), 19, "the list of humanoids");
    let root = pfc_tests::outside::example_robot_data();
    for r in robots {
        let path = std::path::Path::new(&root).join(r);
        let model = load_urdf_file(&path).unwrap_or_else(|e| panic!("{r}: {e}"));
        eprintln!(
            "{r}: nq {}, nv {}, {:.2} kg",
            model.nq,
            model.nv,
            model.total_mass()
        );
        for w in &model.warnings {
            eprintln!("  warning: {w}");
        }
    }
    let laas = std::path::Path::new(&root).join("romeo_description/urdf/romeo_laas_small.urdf");
    let model = load_urdf_file(laas).expect("Pinocchio loads it: a warning, not a refusal");
    for w in &model.warnings {
        eprintln!("romeo_laas_small.urdf: warning: {w}");
    }
    assert!(
        model.warnings.iter().any(|w| matches!(
            w,
            ModelWarning::NotPositiveSemiDefinite { smallest_moment, .. }
                if (*smallest_moment + 0.021_35).abs() < 1e-5
        )),
        "{:?}",
        model.warnings
    );
}
