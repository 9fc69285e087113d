//! Honest physics checks of the simulator: resting penetration `m·g/k`, stick and slip on a
//! slope at `tan θ = μ`, energy without actuation or contact, and the step-size convergence
//! that justifies the default step.

use nalgebra::{DVector, Vector3};
use pfc_dynamics::{models, urdf::load_urdf_str, FramePoint, Model};
use pfc_sim::*;

/// A 2 kg box, 0.2 × 0.1 × 0.1 m, with its 8 corners as frames `c0..c7`.
fn box_model() -> Model {
    let (m, a, b, c) = (2.0, 0.2, 0.1, 0.1);
    let mut corners = String::new();
    for k in 0..8 {
        let x = if k & 1 == 0 { -a / 2.0 } else { a / 2.0 };
        let y = if k & 2 == 0 { -b / 2.0 } else { b / 2.0 };
        let z = if k & 4 == 0 { -c / 2.0 } else { c / 2.0 };
        corners += &format!(
            r#"<link name="c{k}"/><joint name="j{k}" type="fixed"><parent link="box"/><child link="c{k}"/><origin xyz="{x} {y} {z}"/></joint>"#
        );
    }
    let (ixx, iyy, izz) = (
        m * (b * b + c * c) / 12.0,
        m * (a * a + c * c) / 12.0,
        m * (a * a + b * b) / 12.0,
    );
    let urdf = format!(
        r#"<robot name="box"><link name="box"><inertial><mass value="{m}"/><inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="0" ixz="0" iyz="0"/></inertial></link>{corners}</robot>"#
    );
    load_urdf_str(&urdf).unwrap()
}

fn box_sim(plane: Plane, dt: f64) -> Simulator {
    let model = box_model();
    let points = (0..8)
        .map(|k| ContactPoint {
            name: format!("c{k}"),
            point: FramePoint::origin(model.frame_id(&format!("c{k}")).unwrap()),
            group: 0,
        })
        .collect();
    let groups = vec![SensorGroup {
        name: "box".into(),
        reference: FramePoint::origin(model.frame_id("box").unwrap()),
    }];
    Simulator::new(
        model,
        vec![plane],
        points,
        groups,
        ContactParams::default(),
        dt,
    )
    .unwrap()
}

#[test]
fn a_dropped_box_rests_at_the_static_penetration() {
    let mut sim = box_sim(Plane::ground(0.8), DEFAULT_DT);
    let mut q = sim.model().neutral();
    q[2] = 0.1; // bottom 5 cm above the ground
    sim.set_state(&q, &DVector::zeros(6), 0.0).unwrap();
    sim.advance((2.0 / DEFAULT_DT) as usize).unwrap();
    let k = ContactParams::default().stiffness;
    let expected = 2.0 * 9.81 / (4.0 * k); // four corners share the weight
    let bottom = sim.q()[2] - 0.05;
    assert!(
        (bottom + expected).abs() < 1e-3 * expected,
        "penetration {} vs m·g/4k = {expected}",
        -bottom
    );
    assert!(sim.v().norm() < 1e-9, "still moving: {}", sim.v().norm());
    let w = sim.wrench(0);
    assert!((w[2] - 2.0 * 9.81).abs() < 1e-6, "sensor {w:?}");
}

/// Slides a box on a plane tilted by `theta` about x (friction μ = 0.5) for 1 s; returns how
/// far it moved along the plane.
fn slide_on_slope(theta: f64) -> f64 {
    let n = [0.0, -theta.sin(), theta.cos()];
    let mut sim = box_sim(Plane::new("slope", [0.0, 0.0, 0.0], n, 0.5), DEFAULT_DT);
    // Rest the box on the slope: rotate it by theta about x, bottom face on the plane.
    let quat = nalgebra::UnitQuaternion::from_euler_angles(theta, 0.0, 0.0);
    let centre = Vector3::from(n) * 0.05;
    let mut q = sim.model().neutral();
    q[0] = centre.x;
    q[1] = centre.y;
    q[2] = centre.z;
    q[3] = quat.i;
    q[4] = quat.j;
    q[5] = quat.k;
    q[6] = quat.w;
    sim.set_state(&q, &DVector::zeros(6), 0.0).unwrap();
    let start = Vector3::new(sim.q()[0], sim.q()[1], sim.q()[2]);
    sim.advance((1.0 / DEFAULT_DT) as usize).unwrap();
    (Vector3::new(sim.q()[0], sim.q()[1], sim.q()[2]) - start).norm()
}

#[test]
fn friction_sticks_below_tan_theta_equal_mu_and_slides_above() {
    // μ = 0.5: tan θ = 0.5 at θ = 26.6°.
    let below = slide_on_slope(20f64.to_radians());
    let above = slide_on_slope(32f64.to_radians());
    assert!(below < 1e-4, "slid {below} m below the friction angle");
    // Sliding: a = g (sin θ − μ cos θ) = 0.99 m/s², 0.5 m in 1 s from rest.
    let expected = 0.5 * 9.81 * (32f64.to_radians().sin() - 0.5 * 32f64.to_radians().cos());
    assert!(
        (above - expected).abs() < 0.05 * expected,
        "slid {above} m, expected {expected}"
    );
}

/// Largest relative energy deviation of coman23 floating freely (no torque, no contact) over
/// the first and the second half of `seconds`.
fn free_flight_energy_deviation(dt: f64, seconds: f64) -> (f64, f64) {
    let model = models::coman23();
    let mut sim = Simulator::new(
        model.clone(),
        vec![],
        vec![],
        vec![],
        ContactParams::default(),
        dt,
    )
    .unwrap();
    let mut q = model.neutral();
    q[2] = 1.0;
    for k in 7..model.nq {
        q[k] = 0.3 * ((k as f64) * 0.7).sin();
    }
    let v = DVector::from_fn(model.nv, |i, _| 0.5 * ((i as f64) * 1.3).cos());
    sim.set_state(&q, &v, 0.0).unwrap();
    let e0 = sim.energy();
    let (mut first, mut second) = (0.0f64, 0.0f64);
    let chunks = (seconds / 0.05) as usize;
    for c in 0..chunks {
        sim.advance((0.05 / dt).round() as usize).unwrap();
        let dev = ((sim.energy() - e0) / e0).abs();
        if c < chunks / 2 {
            first = first.max(dev);
        } else {
            second = second.max(dev);
        }
    }
    (first, second)
}

#[test]
fn energy_does_not_grow_without_actuation_or_contact() {
    // Runge-Kutta 4 in flight: the energy stays put over 10 s, and its error falls with the step.
    let (a1, a2) = free_flight_energy_deviation(DEFAULT_DT, 10.0);
    let (b1, b2) = free_flight_energy_deviation(2.0 * DEFAULT_DT, 10.0);
    eprintln!("energy deviation over 10 s: dt {DEFAULT_DT}: {a1:.2e} (first half) {a2:.2e} (second); 2·dt: {b1:.2e} {b2:.2e}");
    assert!(a1.max(a2) < 1e-4, "energy deviates by {:e}", a1.max(a2));
    assert!(
        b1.max(b2) > 3.0 * a1.max(a2),
        "the error does not fall with the step"
    );
}

/// A box of `mass` and rotational `inertia` (URDF attributes), with one revolute arm of
/// `arm_mass` and `arm_inertia` (so a model can have a singular joint).
fn odd_box(mass: &str, inertia: &str, arm_mass: &str, arm_inertia: &str) -> Model {
    let urdf = format!(
        r#"<robot name="odd"><link name="box"><inertial><mass value="{mass}"/><inertia {inertia}/></inertial></link><link name="arm"><inertial><mass value="{arm_mass}"/><inertia {arm_inertia}/></inertial></link><joint name="shoulder" type="revolute"><parent link="box"/><child link="arm"/><axis xyz="0 0 1"/><limit effort="10" velocity="1" lower="-1" upper="1"/></joint></robot>"#
    );
    load_urdf_str(&urdf).expect("Pinocchio loads it, and so does pfc, with a warning")
}

/// The simulator refuses up front, with [`SimError::NotSimulable`] naming the culprit, a model
/// that computes but cannot be simulated: a body that is not positive semi-definite (as
/// example-robot-data's `romeo_laas_small`), a negative mass, a joint that moves no inertia.
/// A physical model (the same box) is accepted.
#[test]
fn a_model_that_cannot_be_simulated_is_refused_up_front() {
    let good = r#"ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01""#;
    let arm = r#"ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001""#;
    let new = |model: Model| {
        Simulator::new(
            model,
            vec![Plane::ground(0.8)],
            vec![],
            vec![],
            ContactParams::default(),
            DEFAULT_DT,
        )
    };
    assert!(
        new(odd_box("2", good, "0.5", arm)).is_ok(),
        "a physical model"
    );
    let cases = [
        (
            odd_box(
                "2",
                r#"ixx="-0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01""#,
                "0.5",
                arm,
            ),
            "'root_joint'",
            "not positive semi-definite",
        ),
        (odd_box("2", good, "-0.5", arm), "'arm'", "negative mass"),
        (
            // The arm's mass on the shoulder's axis, no moment about it: M is singular.
            odd_box(
                "2",
                good,
                "0.5",
                r#"ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0""#,
            ),
            "'shoulder'",
            "mass matrix is singular",
        ),
    ];
    for (model, name, why) in cases {
        assert!(
            model.warnings.iter().any(|w| w.prevents_simulation()),
            "{:?}",
            model.warnings
        );
        match new(model) {
            Err(e @ SimError::NotSimulable(_)) => {
                let text = e.to_string();
                assert!(text.contains(name) && text.contains(why), "{text}");
            }
            other => panic!("{name}: expected NotSimulable, got {:?}", other.map(|_| ())),
        }
    }
}
