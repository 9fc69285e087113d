//! The plant the simulator runs when it is not the controller's model: another URDF or a
//! perturbed copy of the model, noisy and biased sensors, a measurement delay, and a torque
//! that does not track the command exactly (the `plant` section of a scenario file).
//!
//! All of it lives on the sim's side of the loop: the runner hands the controller the
//! [`Measurement`] and applies [`PlantConfig::actuate`] to its torque, so a controller over
//! any [`ControlLink`](crate::runner::ControlLink) (in process or over Zenoh) sees exactly
//! the same inputs and never the plant.

use nalgebra::{DVector, Vector3};
use pfc_dynamics::Model;
use pfc_proto::ContactWrench;
use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::simulator::Simulator;

/// How the plant differs from the controller's model (default: not at all).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantConfig {
    /// Another robot for the sim (`coman23` or a URDF path, with the joints of the
    /// scenario's `robot`); default: the scenario's `robot`.
    pub robot: Option<String>,
    /// Per-link inertial errors drawn with a seed within bounds (applied to `robot`).
    pub link_errors: Option<LinkErrors>,
    /// Standard deviation of the white noise on each force component of every sensor, N.
    pub force_noise_n: f64,
    /// Standard deviation of the white noise on each moment component of every sensor, N·m.
    pub moment_noise_nm: f64,
    /// A constant added to each force component of every sensor (world axes), N.
    pub force_bias_n: [f64; 3],
    /// Standard deviation of the white noise on each joint angle the controller reads, rad.
    pub encoder_noise_rad: f64,
    /// Standard deviation of the white noise on each joint velocity the controller reads,
    /// rad/s.
    pub joint_velocity_noise_rad_s: f64,
    /// The controller reads the state of this many control periods ago.
    pub delay_periods: usize,
    /// The applied torque is `torque_scale · τ + torque_offset_nm` (per joint).
    pub torque_scale: f64,
    /// See `torque_scale`, N·m.
    pub torque_offset_nm: f64,
    /// Seed of the measurement noise.
    pub noise_seed: u64,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            robot: None,
            link_errors: None,
            force_noise_n: 0.0,
            moment_noise_nm: 0.0,
            force_bias_n: [0.0; 3],
            encoder_noise_rad: 0.0,
            joint_velocity_noise_rad_s: 0.0,
            delay_periods: 0,
            torque_scale: 1.0,
            torque_offset_nm: 0.0,
            noise_seed: 1,
        }
    }
}

/// Per-link errors of the plant's inertias, each drawn uniformly within its bound.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkErrors {
    /// Seed of the draw.
    pub seed: u64,
    /// Each link's mass is `m·(1 + e)`, `|e| ≤ mass` (a fraction, e.g. 0.1 for ±10 %).
    #[serde(default)]
    pub mass: f64,
    /// Each link's rotational inertia is `I·(1 + e)`, `|e| ≤ inertia` (a fraction).
    #[serde(default)]
    pub inertia: f64,
    /// Each component of each link's centre of mass moves by at most this, m.
    #[serde(default)]
    pub com_m: f64,
}

impl PlantConfig {
    /// Whether it is the default (the plant is the model).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Whether the measurement and the torque are passed through untouched.
    fn exact_io(&self) -> bool {
        self.force_noise_n == 0.0
            && self.moment_noise_nm == 0.0
            && self.force_bias_n == [0.0; 3]
            && self.encoder_noise_rad == 0.0
            && self.joint_velocity_noise_rad_s == 0.0
            && self.delay_periods == 0
            && self.torque_scale == 1.0
            && self.torque_offset_nm == 0.0
    }

    /// Checks the values (finite, noise not negative, fractions below 1).
    pub fn check(&self) -> Result<(), SimError> {
        let bad = |what: &str, x: f64, why: &str| {
            Err(SimError::Scenario(format!("plant.{what} = {x}: {why}")))
        };
        for (what, x) in [
            ("force_noise_n", self.force_noise_n),
            ("moment_noise_nm", self.moment_noise_nm),
            ("encoder_noise_rad", self.encoder_noise_rad),
            (
                "joint_velocity_noise_rad_s",
                self.joint_velocity_noise_rad_s,
            ),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return bad(
                    what,
                    x,
                    "a standard deviation must be finite and not negative",
                );
            }
        }
        for (k, x) in self.force_bias_n.iter().enumerate() {
            if !x.is_finite() {
                return bad(&format!("force_bias_n[{k}]"), *x, "must be finite");
            }
        }
        if !(self.torque_scale.is_finite() && self.torque_scale > 0.0) {
            return bad("torque_scale", self.torque_scale, "must be positive");
        }
        if !self.torque_offset_nm.is_finite() {
            return bad("torque_offset_nm", self.torque_offset_nm, "must be finite");
        }
        if self.delay_periods > 100 {
            return bad(
                "delay_periods",
                self.delay_periods as f64,
                "at most 100 periods",
            );
        }
        if let Some(e) = &self.link_errors {
            for (what, x) in [
                ("link_errors.mass", e.mass),
                ("link_errors.inertia", e.inertia),
            ] {
                if !(x.is_finite() && (0.0..1.0).contains(&x)) {
                    return bad(what, x, "a fraction in [0, 1)");
                }
            }
            if !(e.com_m.is_finite() && (0.0..=0.1).contains(&e.com_m)) {
                return bad("link_errors.com_m", e.com_m, "in [0, 0.1] m");
            }
        }
        Ok(())
    }

    /// The plant's model: `nominal` (the controller's), or the plant's own robot, with the
    /// link errors applied. Its name is the controller's (it identifies the robot on the
    /// wire); its joints must be the controller's.
    pub fn model(&self, nominal: &Model) -> Result<Model, SimError> {
        let mut m = match &self.robot {
            None => nominal.clone(),
            Some(r) => {
                let m = pfc_dynamics::models::load(r)
                    .map_err(|e| SimError::Scenario(format!("plant.robot '{r}': {e}")))?;
                let same = m.nq == nominal.nq
                    && m.nv == nominal.nv
                    && m.joints
                        .iter()
                        .zip(&nominal.joints)
                        .all(|(a, b)| a.name == b.name && a.idx_q == b.idx_q && a.idx_v == b.idx_v);
                if !same {
                    return Err(SimError::Scenario(format!(
                        "plant.robot '{r}' has other joints than the controller's robot"
                    )));
                }
                let mut m = m;
                m.name.clone_from(&nominal.name);
                m
            }
        };
        if let Some(e) = &self.link_errors {
            perturb(&mut m, e);
        }
        Ok(m)
    }

    /// The torque the plant applies for the command `tau`, into `out`.
    pub fn actuate(&self, tau: &[f64], out: &mut [f64]) {
        if self.torque_scale == 1.0 && self.torque_offset_nm == 0.0 {
            out.copy_from_slice(tau);
            return;
        }
        for (o, t) in out.iter_mut().zip(tau) {
            *o = self.torque_scale * t + self.torque_offset_nm;
        }
    }
}

/// Draws each body's errors (universe excluded) in joint order with `e.seed`.
fn perturb(model: &mut Model, e: &LinkErrors) {
    let mut rng = Rng::new(e.seed);
    for inertia in model.inertias.iter_mut().skip(1) {
        if inertia.mass == 0.0 {
            continue;
        }
        inertia.mass *= 1.0 + e.mass * rng.symmetric();
        inertia.rotational *= 1.0 + e.inertia * rng.symmetric();
        let d = Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric());
        inertia.lever += d * e.com_m;
    }
}

/// SplitMix64: a small seeded generator, the same numbers on every platform.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[−1, 1)`.
    pub fn symmetric(&mut self) -> f64 {
        2.0 * self.uniform() - 1.0
    }

    /// Standard normal (Box–Muller).
    pub fn gaussian(&mut self) -> f64 {
        let u = 1.0 - self.uniform(); // (0, 1]
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// One sample of what the sensors read.
#[derive(Clone)]
struct Sample {
    q: DVector<f64>,
    v: DVector<f64>,
    wrenches: Vec<ContactWrench>,
}

/// What the controller reads of the plant: the sensors' samples with their noise and bias,
/// `delay_periods` old (the first sample until there are that many).
pub struct Measurement {
    cfg: PlantConfig,
    exact: bool,
    rng: Rng,
    /// A ring of `delay_periods + 1` samples; `head` is the newest.
    ring: Vec<Sample>,
    head: usize,
    taken: usize,
}

impl Measurement {
    /// The measurement of `sim`'s sensors under `cfg`.
    pub fn new(cfg: &PlantConfig, sim: &Simulator) -> Self {
        let sample = Sample {
            q: sim.q().clone(),
            v: sim.v().clone(),
            wrenches: sim
                .groups()
                .iter()
                .map(|g| ContactWrench {
                    name: g.name.clone(),
                    force: [0.0; 3],
                    moment: [0.0; 3],
                })
                .collect(),
        };
        Self {
            exact: cfg.exact_io(),
            rng: Rng::new(cfg.noise_seed),
            ring: vec![sample; cfg.delay_periods + 1],
            cfg: cfg.clone(),
            head: 0,
            taken: 0,
        }
    }

    /// Samples the sensors now (call once per control period).
    pub fn sample(&mut self, sim: &Simulator) {
        if self.taken > 0 {
            self.head = (self.head + 1) % self.ring.len();
        }
        self.taken += 1;
        let (cfg, rng) = (&self.cfg, &mut self.rng);
        let s = &mut self.ring[self.head];
        s.q.copy_from(sim.q());
        s.v.copy_from(sim.v());
        for (g, w) in s.wrenches.iter_mut().enumerate() {
            let x = sim.wrench(g);
            w.force = [x[0], x[1], x[2]];
            w.moment = [x[3], x[4], x[5]];
        }
        if self.exact {
            return;
        }
        let noise = |rng: &mut Rng, sd: f64| if sd > 0.0 { sd * rng.gaussian() } else { 0.0 };
        // Joints only: the floating base (7 and 6 first values) is not an encoder.
        for x in s.q.iter_mut().skip(7) {
            *x += noise(rng, cfg.encoder_noise_rad);
        }
        for x in s.v.iter_mut().skip(6) {
            *x += noise(rng, cfg.joint_velocity_noise_rad_s);
        }
        for w in &mut s.wrenches {
            for (f, b) in w.force.iter_mut().zip(cfg.force_bias_n) {
                *f += b + noise(rng, cfg.force_noise_n);
            }
            for m in &mut w.moment {
                *m += noise(rng, cfg.moment_noise_nm);
            }
        }
    }

    /// The sample the controller reads now: `delay_periods` samples ago, or the first one.
    fn read(&self) -> &Sample {
        let n = self.ring.len();
        let back = self.cfg.delay_periods.min(self.taken.saturating_sub(1));
        &self.ring[(self.head + n - back) % n]
    }

    /// The joint configuration the controller reads.
    pub fn q(&self) -> &DVector<f64> {
        &self.read().q
    }

    /// The velocity the controller reads.
    pub fn v(&self) -> &DVector<f64> {
        &self.read().v
    }

    /// The wrenches the controller reads.
    pub fn wrenches(&self) -> &[ContactWrench] {
        &self.read().wrenches
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_generator_is_uniform_and_the_gaussian_has_unit_variance() {
        let mut r = Rng::new(7);
        let n = 200_000;
        let (mut s, mut s2, mut g, mut g2) = (0.0, 0.0, 0.0, 0.0);
        for _ in 0..n {
            let u = r.symmetric();
            s += u;
            s2 += u * u;
            let x = r.gaussian();
            g += x;
            g2 += x * x;
        }
        let n = n as f64;
        // Uniform on [−1, 1): mean 0, variance 1/3; normal: mean 0, variance 1 (5 σ bounds).
        assert!((s / n).abs() < 5.0 * (1.0f64 / 3.0 / n).sqrt(), "{}", s / n);
        assert!((s2 / n - 1.0 / 3.0).abs() < 0.005, "{}", s2 / n);
        assert!((g / n).abs() < 5.0 / n.sqrt(), "{}", g / n);
        assert!((g2 / n - 1.0).abs() < 5.0 * (2.0 / n).sqrt(), "{}", g2 / n);
    }

    #[test]
    fn link_errors_stay_within_their_bounds_and_depend_on_the_seed() {
        let nominal = pfc_dynamics::models::coman23();
        let cfg = |seed| PlantConfig {
            link_errors: Some(LinkErrors {
                seed,
                mass: 0.1,
                inertia: 0.1,
                com_m: 0.005,
            }),
            ..PlantConfig::default()
        };
        let a = cfg(1).model(&nominal).unwrap();
        let b = cfg(2).model(&nominal).unwrap();
        let mut largest: f64 = 0.0;
        for ((x, y), z) in nominal.inertias.iter().zip(&a.inertias).zip(&b.inertias) {
            if x.mass == 0.0 {
                continue;
            }
            let e = y.mass / x.mass - 1.0;
            assert!(e.abs() <= 0.1, "mass error {e}");
            largest = largest.max(e.abs());
            assert!((y.lever - x.lever).amax() <= 0.005 + 1e-15);
            let r = y.rotational.norm() / x.rotational.norm() - 1.0;
            assert!(r.abs() <= 0.1 + 1e-12, "inertia error {r}");
            assert_ne!(y.mass, z.mass, "another seed, other errors");
        }
        assert!(largest > 0.05, "the errors use their bound: {largest}");
        assert_eq!(a.name, nominal.name);
    }

    fn wall() -> (crate::scenario::Scenario, Simulator) {
        let s = crate::scenario::Scenario::load("wall").unwrap();
        let (sim, _, _) = s.build().unwrap();
        (s, sim)
    }

    #[test]
    fn an_exact_plant_passes_the_sensors_through_bit_for_bit() {
        let (_, mut sim) = wall();
        let mut m = Measurement::new(&PlantConfig::default(), &sim);
        for _ in 0..3 {
            sim.advance(2).unwrap();
            m.sample(&sim);
            assert_eq!(m.q(), sim.q());
            assert_eq!(m.v(), sim.v());
            for (g, w) in m.wrenches().iter().enumerate() {
                let x = sim.wrench(g);
                assert_eq!(w.force, [x[0], x[1], x[2]]);
                assert_eq!(w.moment, [x[3], x[4], x[5]]);
            }
        }
        let mut out = [0.0; 3];
        PlantConfig::default().actuate(&[1.0, -0.0, 3.0], &mut out);
        assert_eq!(out.map(f64::to_bits), [1.0, -0.0, 3.0].map(f64::to_bits));
    }

    #[test]
    fn noise_and_bias_have_their_standard_deviation_and_mean() {
        let (_, sim) = wall();
        let cfg = PlantConfig {
            force_noise_n: 0.5,
            force_bias_n: [0.0, 0.0, 2.0],
            encoder_noise_rad: 1e-3,
            ..PlantConfig::default()
        };
        let mut m = Measurement::new(&cfg, &sim);
        let n = 4000;
        let (mut fx, mut fx2, mut fz, mut q2, mut moment) = (0.0, 0.0, 0.0, 0.0, 0.0f64);
        let true_w = sim.wrench(0);
        for _ in 0..n {
            m.sample(&sim);
            let w = &m.wrenches()[0];
            let e = w.force[0] - true_w[0];
            fx += e;
            fx2 += e * e;
            fz += w.force[2] - true_w[2];
            let dq = m.q()[10] - sim.q()[10];
            q2 += dq * dq;
            moment = moment.max((w.moment[0] - true_w[3]).abs());
            assert_eq!(
                m.q().rows(0, 7),
                sim.q().rows(0, 7),
                "the base is no encoder"
            );
        }
        let n = n as f64;
        assert!((fx / n).abs() < 5.0 * 0.5 / n.sqrt(), "mean {}", fx / n);
        assert!(
            ((fx2 / n).sqrt() - 0.5).abs() < 0.03,
            "sd {}",
            (fx2 / n).sqrt()
        );
        assert!(
            (fz / n - 2.0).abs() < 5.0 * 0.5 / n.sqrt(),
            "bias {}",
            fz / n
        );
        assert!(((q2 / n).sqrt() - 1e-3).abs() < 6e-5, "{}", (q2 / n).sqrt());
        assert_eq!(moment, 0.0, "no moment noise was asked for");
    }

    #[test]
    fn a_delay_hands_the_controller_the_state_of_that_many_periods_ago() {
        let (s, mut sim) = wall();
        let cfg = PlantConfig {
            delay_periods: 2,
            ..PlantConfig::default()
        };
        let mut m = Measurement::new(&cfg, &sim);
        let mut past = Vec::new();
        let mut tau = vec![0.0; sim.model().nv - 6];
        tau[3] = 1.0;
        sim.set_torque(&tau).unwrap();
        for k in 0..6 {
            m.sample(&sim);
            past.push((sim.q().clone(), sim.wrench(0)));
            let (q, w) = &past[k.max(2) - 2];
            assert_eq!(m.q(), q, "period {k}");
            assert_eq!(m.wrenches()[0].force[2], w[2], "period {k}");
            sim.advance(s.steps_per_control()).unwrap();
        }
        assert_ne!(past[0].0, past[5].0, "the state moved");
    }

    #[test]
    fn the_torque_is_scaled_and_offset() {
        let cfg = PlantConfig {
            torque_scale: 0.9,
            torque_offset_nm: 0.2,
            ..PlantConfig::default()
        };
        let mut out = [0.0; 2];
        cfg.actuate(&[10.0, -1.0], &mut out);
        assert_eq!(out, [0.9 * 10.0 + 0.2, 0.9 * -1.0 + 0.2]);
    }

    #[test]
    fn bad_plants_are_refused_naming_the_field() {
        for (cfg, field) in [
            (
                PlantConfig {
                    force_noise_n: -1.0,
                    ..PlantConfig::default()
                },
                "force_noise_n",
            ),
            (
                PlantConfig {
                    torque_scale: f64::NAN,
                    ..PlantConfig::default()
                },
                "torque_scale",
            ),
            (
                PlantConfig {
                    link_errors: Some(LinkErrors {
                        seed: 0,
                        mass: 1.5,
                        inertia: 0.0,
                        com_m: 0.0,
                    }),
                    ..PlantConfig::default()
                },
                "link_errors.mass",
            ),
        ] {
            let e = cfg.check().unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
        let other = PlantConfig {
            robot: Some("/no/such.urdf".into()),
            ..PlantConfig::default()
        };
        let e = other.model(&pfc_dynamics::models::coman23()).unwrap_err();
        assert!(e.to_string().contains("plant.robot"), "{e}");
    }
}
