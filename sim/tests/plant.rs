//! A plant that differs from the controller's model (`Scenario::plant`): the inertial errors
//! (deterministic, bounded), another URDF, the measurement noise and bias (their statistics),
//! the delay (exact), the torque errors (exact), and the checks of the plant's fields.

use nalgebra::DVector;
use pfc_proto::config::ConfigChange;
use pfc_proto::ContactWrench;
use pfc_sim::plant::{LinkErrors, PlantConfig, Rng, Sensing};
use pfc_sim::runner::{run_with, ControlLink, InProcess, LinkError, Series, StepReport};
use pfc_sim::scenario::Scenario;
use pfc_sim::{SimError, Simulator};

fn wall_with(plant: PlantConfig) -> Scenario {
    let mut s = Scenario::load("wall").unwrap();
    s.plant = plant;
    s
}

fn errors(seed: u64) -> LinkErrors {
    LinkErrors {
        mass: 0.1,
        inertia: 0.2,
        com_m: 0.005,
        seed,
    }
}

#[test]
fn link_errors_are_deterministic_bounded_and_change_the_mass() {
    let s = wall_with(PlantConfig {
        link_errors: Some(errors(7)),
        ..PlantConfig::default()
    });
    let nominal = s.controller_model().unwrap();
    let a = s.plant_model().unwrap();
    assert_eq!(
        a.inertias,
        s.plant_model().unwrap().inertias,
        "one seed, one plant"
    );
    let other = wall_with(PlantConfig {
        link_errors: Some(errors(8)),
        ..PlantConfig::default()
    });
    assert_ne!(a.inertias, other.plant_model().unwrap().inertias);
    // The simulator runs the plant; the controller's model is the nominal one.
    let (sim, _, _) = s.build().unwrap();
    assert_eq!(sim.model().inertias, a.inertias);
    assert_eq!(sim.model().name, nominal.name);
    let default = Scenario::load("wall").unwrap().plant_model().unwrap();
    assert_eq!(
        default.inertias, nominal.inertias,
        "the default plant is the model"
    );

    let (mut mass_factors, mut inertia_factors) = (Vec::new(), Vec::new());
    assert_eq!(
        a.inertias[0], nominal.inertias[0],
        "the universe is left alone"
    );
    for (p, n) in a.inertias.iter().zip(&nominal.inertias).skip(1) {
        if n.mass <= 0.0 {
            assert_eq!(p, n, "a massless body is left alone");
            continue;
        }
        let f = p.mass / n.mass;
        assert!((0.9..=1.1).contains(&f), "mass factor {f}");
        mass_factors.push(f);
        // One factor for the whole rotational inertia: it stays positive semi-definite.
        let i = n.rotational.iamax_full();
        if n.rotational[i] == 0.0 {
            assert_eq!(p.rotational, n.rotational, "a point mass stays one");
        } else {
            let g = p.rotational[i] / n.rotational[i];
            assert!((0.8..=1.2).contains(&g), "inertia factor {g}");
            assert!((p.rotational - n.rotational * g).norm() <= 1e-12 * n.rotational.norm());
            inertia_factors.push(g);
        }
        let d = p.lever - n.lever;
        assert!(d.amax() <= 0.005 && d.amax() > 0.0, "COM offset {d}");
    }
    assert!(mass_factors.len() > 10);
    let spread = |x: &[f64]| {
        x.iter().cloned().fold(f64::MIN, f64::max) - x.iter().cloned().fold(f64::MAX, f64::min)
    };
    assert!(spread(&mass_factors) > 0.1 && spread(&inertia_factors) > 0.2);
    let (m0, m1) = (nominal.total_mass(), a.total_mass());
    assert!(
        (m1 - m0).abs() > 1e-3 * m0 && (m1 - m0).abs() < 0.1 * m0,
        "{m0} → {m1}"
    );
}

#[test]
fn plant_robot_loads_another_urdf_from_the_scenario_folder() {
    let coman = pfc_tests::outside::coman_urdf();
    let urdf = std::fs::read_to_string(&coman).unwrap();
    // The plant: CoMan with 1 kg more on its first massive link; the scenario beside it
    // names it by a relative path.
    let start = urdf.find("<mass value=\"").unwrap() + "<mass value=\"".len();
    let end = start + urdf[start..].find('"').unwrap();
    let mass: f64 = urdf[start..end].parse().unwrap();
    let heavy = format!("{}{}{}", &urdf[..start], mass + 1.0, &urdf[end..]);
    let dir = std::env::temp_dir().join(format!("pfc-plant-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("heavy.urdf"), heavy).unwrap();
    let base = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/coman/wall.json");
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(base).unwrap()).unwrap();
    doc["robot"] = coman.to_str().unwrap().into();
    doc["plant"] = serde_json::json!({ "robot": "heavy.urdf" });
    let path = dir.join("wall.json");
    std::fs::write(&path, doc.to_string()).unwrap();

    let s = Scenario::load(path.to_str().unwrap()).unwrap();
    assert_eq!(s.plant.robot.as_deref(), dir.join("heavy.urdf").to_str());
    let nominal = s.controller_model().unwrap();
    let (sim, _, _) = s.build().unwrap();
    let added = sim.model().total_mass() - nominal.total_mass();
    assert!((added - 1.0).abs() < 1e-9, "{added}");
    assert_eq!(
        sim.model().name,
        nominal.name,
        "named like the controller's robot"
    );

    // A plant with other joints than the controller's is refused.
    let renamed = urdf.replacen("<joint name=\"RElbj\"", "<joint name=\"RElbow\"", 1);
    std::fs::write(dir.join("renamed.urdf"), renamed).unwrap();
    doc["plant"] = serde_json::json!({ "robot": "renamed.urdf" });
    std::fs::write(&path, doc.to_string()).unwrap();
    let Err(e) = Scenario::load(path.to_str().unwrap()).unwrap().build() else {
        panic!("a plant with a renamed joint was accepted");
    };
    let e = e.to_string();
    assert!(
        e.contains("plant.robot") && e.contains("other joints"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_missing_plant_robot_is_refused_naming_the_field() {
    let s = wall_with(PlantConfig {
        robot: Some("/nonexistent/robot.urdf".into()),
        ..PlantConfig::default()
    });
    let Err(e) = s.build() else {
        panic!("a missing plant robot was accepted")
    };
    let e = e.to_string();
    assert!(e.contains("plant.robot"), "{e}");
    assert!(
        s.controller_model().is_ok(),
        "the controller's robot is the scenario's"
    );
}

/// A sensing of every measurement option for `sim`'s shapes, and its wrenches.
fn noisy(sim: &Simulator, plant: &PlantConfig) -> (Sensing, Vec<ContactWrench>) {
    let wrenches: Vec<ContactWrench> = sim
        .groups()
        .iter()
        .enumerate()
        .map(|(g, s)| ContactWrench {
            name: s.name.clone(),
            force: [10.0 * g as f64, -3.5, 120.25],
            moment: [0.5, -0.25, 2.0 + g as f64],
        })
        .collect();
    let sensing = Sensing::new(plant, sim.q(), sim.v(), &wrenches, sim.model().nv - 6);
    (sensing, wrenches)
}

/// Mean and (sample) standard deviation.
fn mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

#[test]
fn measurement_noise_has_the_bias_as_mean_and_the_noise_as_std() {
    let plant = PlantConfig {
        force_noise_n: 2.0,
        moment_noise_nm: 0.3,
        force_bias_n: 3.0,
        encoder_noise_rad: 0.01,
        noise_seed: 11,
        ..PlantConfig::default()
    };
    let (sim, _, _) = wall_with(plant.clone()).build().unwrap();
    let (mut sensing, truth) = noisy(&sim, &plant);
    let ns = truth.len();
    let n = 4000;
    let (mut force, mut moment) = (vec![vec![]; 3 * ns], vec![vec![]; 3 * ns]);
    let mut joints = Vec::new();
    for k in 0..n {
        let m = sensing.measure(k as f64 * 1e-3, sim.q(), sim.v(), &truth);
        assert_eq!(m.t, k as f64 * 1e-3, "no delay");
        assert_eq!(m.v, sim.v(), "velocities exact");
        assert_eq!(m.q.rows(0, 7), sim.q().rows(0, 7), "base pose exact");
        joints.extend((7..sim.q().len()).map(|i| m.q[i] - sim.q()[i]));
        for (g, (w, t)) in m.wrenches.iter().zip(&truth).enumerate() {
            assert_eq!(w.name, t.name);
            for i in 0..3 {
                force[3 * g + i].push(w.force[i] - t.force[i]);
                moment[3 * g + i].push(w.moment[i] - t.moment[i]);
            }
        }
    }
    // Tolerances from the sample size: 5 standard errors of the mean (σ/√n) and of the
    // standard deviation (σ/√(2n)).
    let (se_mean, se_std) = (5.0 / (n as f64).sqrt(), 5.0 / (2.0 * n as f64).sqrt());
    let bias = sensing.force_bias().to_vec();
    assert_eq!(bias.len(), ns);
    for g in 0..ns {
        for i in 0..3 {
            let b = bias[g][i];
            assert!(b.abs() <= 3.0 && b != 0.0, "bias {b}");
            let (mean, std) = mean_std(&force[3 * g + i]);
            assert!(
                (mean - b).abs() < 2.0 * se_mean,
                "force mean {mean}, bias {b}"
            );
            assert!((std - 2.0).abs() < 2.0 * se_std, "force std {std}");
            let (mean, std) = mean_std(&moment[3 * g + i]);
            assert!(mean.abs() < 0.3 * se_mean, "moment mean {mean}");
            assert!((std - 0.3).abs() < 0.3 * se_std, "moment std {std}");
        }
    }
    let biases: Vec<f64> = bias.iter().flatten().copied().collect();
    assert!(
        mean_std(&biases).1 > 0.5,
        "one bias per sensor and axis: {biases:?}"
    );
    let (mean, std) = mean_std(&joints);
    let nj = joints.len() as f64;
    assert!(mean.abs() < 0.01 * 5.0 / nj.sqrt(), "encoder mean {mean}");
    assert!(
        (std - 0.01).abs() < 0.01 * 5.0 / (2.0 * nj).sqrt(),
        "encoder std {std}"
    );

    // Deterministic from the seed, and another seed another draw.
    let (mut again, _) = noisy(&sim, &plant);
    let first = again.measure(0.0, sim.q(), sim.v(), &truth).wrenches[0].force;
    assert_eq!(first[0] - truth[0].force[0], force[0][0]);
    let (mut other, _) = noisy(
        &sim,
        &PlantConfig {
            noise_seed: 12,
            ..plant
        },
    );
    assert_ne!(
        other.measure(0.0, sim.q(), sim.v(), &truth).wrenches[0].force,
        first
    );
}

#[test]
fn the_gaussian_draws_are_standard_normal() {
    let mut rng = Rng::new(3, 9);
    let x: Vec<f64> = (0..20000).map(|_| rng.gaussian()).collect();
    let (mean, std) = mean_std(&x);
    let n = x.len() as f64;
    assert!(mean.abs() < 5.0 / n.sqrt() && (std - 1.0).abs() < 5.0 / (2.0 * n).sqrt());
    let within = x.iter().filter(|v| v.abs() < 1.0).count() as f64 / n;
    assert!((within - 0.6827).abs() < 0.015, "{within}");
}

/// A state at one step: `(t, q, v, wrenches)`.
type Snapshot = (f64, DVector<f64>, DVector<f64>, Vec<[f64; 6]>);

/// What the controller was given, and the truth, at each step of a run.
#[derive(Default)]
struct Seen {
    given: Vec<Snapshot>,
    truth: Vec<Snapshot>,
    /// (commanded, applied) torques.
    torques: Vec<(Vec<f64>, Vec<f64>)>,
    applied_at: Vec<f64>,
}

struct Recording {
    inner: InProcess,
    seen: Seen,
}

impl ControlLink for Recording {
    fn apply(&mut self, change: &ConfigChange, t: f64) -> Result<(), LinkError> {
        self.seen.applied_at.push(t);
        self.inner.apply(change, t)
    }

    fn step(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
    ) -> Result<&StepReport, LinkError> {
        let w = wrenches.iter().map(ContactWrench::as_array).collect();
        self.seen.given.push((t, q.clone(), v.clone(), w));
        self.inner.step(t, q, v, wrenches)
    }

    fn observe(&mut self, sim: &Simulator, _k: usize, _n: usize, t: f64, tau: &[f64]) {
        let w = (0..sim.groups().len()).map(|g| sim.wrench(g)).collect();
        self.seen
            .truth
            .push((t, sim.q().clone(), sim.v().clone(), w));
        let applied = sim.torque().iter().copied().collect();
        self.seen.torques.push((tau.to_vec(), applied));
    }
}

fn record(mut s: Scenario) -> Seen {
    s.duration = 0.6; // past the first event (0.5 s)
    let (sim, q0, v0) = s.build().unwrap();
    let inner = InProcess::new(&s, &s.controller_model().unwrap(), &q0, &v0).unwrap();
    let mut link = Recording {
        inner,
        seen: Seen::default(),
    };
    run_with(&s, sim, &mut link, Series(None)).unwrap();
    link.seen
}

#[test]
fn the_controller_gets_the_state_of_d_periods_ago_and_the_plant_applies_the_torque_error() {
    let d = 7;
    let seen = record(wall_with(PlantConfig {
        delay_periods: d,
        torque_scale: 0.9,
        torque_offset_nm: 0.25,
        ..PlantConfig::default()
    }));
    assert_eq!(seen.given.len(), 600);
    for (k, given) in seen.given.iter().enumerate() {
        assert_eq!(given, &seen.truth[k.saturating_sub(d)], "step {k}");
    }
    assert_ne!(seen.truth[d].1, seen.truth[0].1, "the state moved");
    for (tau, applied) in &seen.torques {
        for (t, a) in tau.iter().zip(applied) {
            assert_eq!(*a, 0.9 * t + 0.25);
        }
    }
    // The changes are applied at the time of the state the controller is given.
    assert_eq!(seen.applied_at, vec![(500 - d) as f64 * (1.0 / 1000.0)]);

    // The default plant hands everything through untouched.
    let seen = record(Scenario::load("wall").unwrap());
    for (given, truth) in seen.given.iter().zip(&seen.truth) {
        assert_eq!(given, truth);
    }
    assert!(seen.torques.iter().all(|(tau, applied)| tau == applied));
    assert_eq!(seen.applied_at, vec![500.0 * (1.0 / 1000.0)]);
}

fn refusal(plant: PlantConfig) -> String {
    match plant.check() {
        Err(SimError::Scenario(why)) => why,
        other => panic!("{plant:?} was not refused: {other:?}"),
    }
}

#[test]
fn bad_plant_values_are_refused_naming_the_field() {
    let p = PlantConfig::default;
    let cases = [
        (
            PlantConfig {
                force_noise_n: -1.0,
                ..p()
            },
            "plant.force_noise_n",
        ),
        (
            PlantConfig {
                moment_noise_nm: f64::NAN,
                ..p()
            },
            "plant.moment_noise_nm",
        ),
        (
            PlantConfig {
                force_bias_n: f64::INFINITY,
                ..p()
            },
            "plant.force_bias_n",
        ),
        (
            PlantConfig {
                encoder_noise_rad: -1e-3,
                ..p()
            },
            "plant.encoder_noise_rad",
        ),
        (
            PlantConfig {
                torque_scale: 0.0,
                ..p()
            },
            "plant.torque_scale",
        ),
        (
            PlantConfig {
                torque_scale: -1.0,
                ..p()
            },
            "plant.torque_scale",
        ),
        (
            PlantConfig {
                torque_offset_nm: f64::NAN,
                ..p()
            },
            "plant.torque_offset_nm",
        ),
        (
            PlantConfig {
                delay_periods: 1 << 40,
                ..p()
            },
            "plant.delay_periods",
        ),
    ];
    for (plant, field) in cases {
        let why = refusal(plant);
        assert!(why.contains(field), "{why}");
    }
    let bad_errors = [
        (
            LinkErrors {
                mass: 1.0,
                ..LinkErrors::default()
            },
            "plant.link_errors.mass",
        ),
        (
            LinkErrors {
                mass: -0.1,
                ..LinkErrors::default()
            },
            "plant.link_errors.mass",
        ),
        (
            LinkErrors {
                inertia: 1.5,
                ..LinkErrors::default()
            },
            "plant.link_errors.inertia",
        ),
        (
            LinkErrors {
                com_m: -0.01,
                ..LinkErrors::default()
            },
            "plant.link_errors.com_m",
        ),
        (
            LinkErrors {
                com_m: f64::NAN,
                ..LinkErrors::default()
            },
            "plant.link_errors.com_m",
        ),
    ];
    for (e, field) in bad_errors {
        let why = refusal(PlantConfig {
            link_errors: Some(e),
            ..p()
        });
        assert!(why.contains(field), "{why}");
    }
}

/// The wall scenario's document with `plant` set to `plant`.
fn wall_json_with(plant: serde_json::Value) -> String {
    let mut doc = serde_json::to_value(Scenario::load("wall").unwrap()).unwrap();
    doc["plant"] = plant;
    doc.to_string()
}

#[test]
fn scenario_files_check_the_plant_and_refuse_unknown_fields() {
    let e = Scenario::from_json(&wall_json_with(serde_json::json!({ "torque_scale": 0 })))
        .unwrap_err()
        .to_string();
    assert!(e.contains("plant.torque_scale"), "{e}");
    for unknown in [
        serde_json::json!({ "force_noise": 1.0 }),
        serde_json::json!({ "link_errors": { "masses": 0.1 } }),
    ] {
        let e = Scenario::from_json(&wall_json_with(unknown))
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field"), "{e}");
    }
    // Every field, from a file, and back.
    let text = wall_json_with(serde_json::json!({
        "robot": "coman23",
        "link_errors": { "mass": 0.1, "inertia": 0.1, "com_m": 0.002, "seed": 4 },
        "force_noise_n": 0.5, "moment_noise_nm": 0.05, "force_bias_n": 0.2,
        "encoder_noise_rad": 1e-4, "delay_periods": 3, "torque_scale": 0.95,
        "torque_offset_nm": 0.1, "noise_seed": 9
    }));
    let s = Scenario::from_json(&text).unwrap();
    assert_eq!(s.plant.delay_periods, 3);
    assert_eq!(s.plant.link_errors.unwrap().seed, 4);
    let again = Scenario::from_json(&serde_json::to_string(&s).unwrap()).unwrap();
    assert_eq!(again, s);
    // The default plant is not written: existing documents round-trip unchanged.
    let wall = serde_json::to_value(Scenario::load("wall").unwrap()).unwrap();
    assert!(wall.get("plant").is_none());
    let partial =
        Scenario::from_json(&wall_json_with(serde_json::json!({ "delay_periods": 2 }))).unwrap();
    assert_eq!(partial.plant.torque_scale, 1.0, "defaults fill the rest");
}
