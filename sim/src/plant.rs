//! The plant where it differs from the controller's model: a scenario's `plant` section.
//!
//! The controller is built on the nominal model of the scenario's `robot`
//! ([`Scenario::controller_model`](crate::scenario::Scenario::controller_model)); the
//! simulator runs the plant: another URDF ([`PlantConfig::robot`]) and/or the same model with
//! each body's mass, centre of mass and rotational inertia perturbed ([`LinkErrors`]). Between
//! the two, [`Sensing`] turns the true state and contact wrenches into what the controller is
//! given (sensor noise and bias, encoder noise, a delay of whole control periods) and the
//! commanded torque into the applied one (`scale·τ + offset`).
//!
//! Everything random is drawn from the seeds by [`Rng`] (SplitMix64, one stream per use), so a
//! run is reproducible and the same over a network link as in process: [`Sensing`] lives in
//! the runner's loop, on the sim's side of any [`ControlLink`](crate::runner::ControlLink).
//! The default plant is the model itself, measured exactly, without delay: [`Sensing`] then
//! hands the true values through untouched.

use nalgebra::DVector;
use pfc_dynamics::Model;
use pfc_proto::ContactWrench;
use serde::{Deserialize, Serialize};

use crate::error::SimError;

/// The largest `delay_periods` (its ring buffer holds that many states).
pub const MAX_DELAY_PERIODS: usize = 10_000;

/// How the simulated plant differs from the controller's model (default: not at all).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantConfig {
    /// The simulator's robot, when it is not the controller's: `coman23` or a URDF path
    /// (relative paths are taken from the scenario file's folder). Its joints must be the
    /// controller's (names, order, sizes) and it must have the scenario's frames.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// Random errors of each body's inertial parameters, applied to the plant's model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link_errors: Option<LinkErrors>,
    /// Standard deviation of the white Gaussian noise on each measured force component, N.
    pub force_noise_n: f64,
    /// Standard deviation of the white Gaussian noise on each measured moment component, N·m.
    pub moment_noise_nm: f64,
    /// Bound of a constant bias on each sensor's force along each axis, drawn uniformly in
    /// `[−b, b]` from `noise_seed`, N.
    pub force_bias_n: f64,
    /// Standard deviation of the white Gaussian noise on each measured joint angle
    /// (`q[7..]`; the base pose and the velocities are exact), rad.
    pub encoder_noise_rad: f64,
    /// The controller is given the state measured this many control periods earlier (with its
    /// own time `t`); in the first periods, the initial state. At most
    /// [`MAX_DELAY_PERIODS`].
    pub delay_periods: usize,
    /// The plant applies `torque_scale·τ + torque_offset_nm` on every joint (default 1).
    pub torque_scale: f64,
    /// See `torque_scale`, N·m (default 0).
    pub torque_offset_nm: f64,
    /// Seed of the measurement noise and of the force biases.
    pub noise_seed: u64,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            robot: None,
            link_errors: None,
            force_noise_n: 0.0,
            moment_noise_nm: 0.0,
            force_bias_n: 0.0,
            encoder_noise_rad: 0.0,
            delay_periods: 0,
            torque_scale: 1.0,
            torque_offset_nm: 0.0,
            noise_seed: 0,
        }
    }
}

/// Random errors of the plant's inertial parameters, drawn per body (the bodies of the loaded
/// model, links welded by fixed joints merged; the universe and massless bodies are left
/// alone) from `seed`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LinkErrors {
    /// Relative bound of the mass errors: each body's mass is scaled by a factor uniform in
    /// `[1 − mass, 1 + mass]` (0.1: ±10 %). In `[0, 1)`.
    pub mass: f64,
    /// Relative bound of the rotational inertia errors: each body's rotational inertia about
    /// its centre of mass is scaled by one factor uniform in `[1 − inertia, 1 + inertia]`
    /// (positive, so it stays positive semi-definite). In `[0, 1)`.
    pub inertia: f64,
    /// Bound of the centre-of-mass errors: each coordinate of each body's centre of mass is
    /// offset by a value uniform in `[−com_m, com_m]`, m.
    pub com_m: f64,
    /// Seed of the draws.
    pub seed: u64,
}

/// The stream constants of [`Rng::new`], one per use of randomness.
mod stream {
    pub const MASS: u64 = 1;
    pub const INERTIA: u64 = 2;
    pub const COM: u64 = 3;
    pub const FORCE_BIAS: u64 = 4;
    pub const FORCE_NOISE: u64 = 5;
    pub const MOMENT_NOISE: u64 = 6;
    pub const ENCODER_NOISE: u64 = 7;
}

impl PlantConfig {
    /// Whether this is the default plant (the controller's model, measured exactly).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Checks every field; the error names the field.
    pub fn check(&self) -> Result<(), SimError> {
        let bad = |why: String| Err(SimError::Scenario(why));
        let non_negative = [
            ("force_noise_n", self.force_noise_n),
            ("moment_noise_nm", self.moment_noise_nm),
            ("force_bias_n", self.force_bias_n),
            ("encoder_noise_rad", self.encoder_noise_rad),
        ];
        for (name, x) in non_negative {
            if !(x.is_finite() && x >= 0.0) {
                return bad(format!("plant.{name} {x} must be finite and not negative"));
            }
        }
        if !(self.torque_scale.is_finite() && self.torque_scale > 0.0) {
            return bad(format!(
                "plant.torque_scale {} must be finite and positive",
                self.torque_scale
            ));
        }
        if !self.torque_offset_nm.is_finite() {
            return bad(format!(
                "plant.torque_offset_nm {} must be finite",
                self.torque_offset_nm
            ));
        }
        if self.delay_periods > MAX_DELAY_PERIODS {
            return bad(format!(
                "plant.delay_periods {} is above {MAX_DELAY_PERIODS}",
                self.delay_periods
            ));
        }
        if let Some(e) = &self.link_errors {
            for (name, x) in [("mass", e.mass), ("inertia", e.inertia)] {
                if !(x.is_finite() && (0.0..1.0).contains(&x)) {
                    return bad(format!(
                        "plant.link_errors.{name} {x} must be a relative bound in [0, 1)"
                    ));
                }
            }
            if !(e.com_m.is_finite() && e.com_m >= 0.0) {
                return bad(format!(
                    "plant.link_errors.com_m {} must be finite and not negative",
                    e.com_m
                ));
            }
        }
        Ok(())
    }

    /// Whether the measurements and torques pass through untouched.
    fn exact(&self) -> bool {
        self.force_noise_n == 0.0
            && self.moment_noise_nm == 0.0
            && self.force_bias_n == 0.0
            && self.encoder_noise_rad == 0.0
            && self.delay_periods == 0
    }
}

impl LinkErrors {
    /// Perturbs `model`'s bodies in place (index 0, the universe, and massless bodies are
    /// skipped): mass `m·(1 + mass·u₁)`, rotational inertia about the centre of mass
    /// `I_c·(1 + inertia·u₂)`, centre of mass `c + com_m·(u₃, u₄, u₅)`, each `u` uniform in
    /// `[−1, 1)` from its own stream of `seed`, body after body.
    pub fn apply(&self, model: &mut Model) {
        let mut mass = Rng::new(self.seed, stream::MASS);
        let mut inertia = Rng::new(self.seed, stream::INERTIA);
        let mut com = Rng::new(self.seed, stream::COM);
        for body in model.inertias.iter_mut().skip(1) {
            if body.mass <= 0.0 {
                continue;
            }
            body.mass *= 1.0 + self.mass * mass.symmetric();
            body.rotational *= 1.0 + self.inertia * inertia.symmetric();
            for c in body.lever.iter_mut() {
                *c += self.com_m * com.symmetric();
            }
        }
    }
}

/// A small deterministic generator: SplitMix64 (Steele, Lea and Flood, 2014), with uniform
/// and Gaussian (Box–Muller) draws. Allocation-free; not for cryptography.
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
    /// The second value of the last Box–Muller pair.
    spare: Option<f64>,
}

impl Rng {
    /// The generator of `seed`'s stream `stream` (the two are mixed, so nearby seeds or
    /// streams give unrelated sequences).
    pub fn new(seed: u64, stream: u64) -> Self {
        Self {
            state: mix(seed ^ mix(stream)),
            spare: None,
        }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix(self.state)
    }

    /// Uniform in `[0, 1)`, on 53 bits.
    pub fn uniform01(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[−1, 1)`.
    pub fn symmetric(&mut self) -> f64 {
        2.0 * self.uniform01() - 1.0
    }

    /// Standard normal (Box–Muller: `√(−2 ln u₁)·(cos 2πu₂, sin 2πu₂)`, the sine kept for
    /// the next call).
    pub fn gaussian(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = 1.0 - self.uniform01(); // (0, 1]: ln is finite
        let u2 = self.uniform01();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

/// SplitMix64's output function.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// What the controller is given at one control step: a state, its time and the wrenches.
#[derive(Clone, Copy, Debug)]
pub struct Measurement<'a> {
    /// The time the state was measured at, s.
    pub t: f64,
    /// Configuration (nq).
    pub q: &'a DVector<f64>,
    /// Velocity (nv).
    pub v: &'a DVector<f64>,
    /// One wrench per sensor, `[force; moment]` (N, N·m), named like the sensor.
    pub wrenches: &'a [ContactWrench],
}

/// One measured state in the delay line.
#[derive(Clone, Debug)]
struct Sample {
    t: f64,
    q: DVector<f64>,
    v: DVector<f64>,
    wrenches: Vec<ContactWrench>,
}

/// The plant's sensors and actuators: the true state and wrenches in, what the controller is
/// given out ([`Sensing::measure`]); the commanded torque in, the applied one out
/// ([`Sensing::applied`]). Every buffer is allocated by [`Sensing::new`]: a step allocates
/// nothing.
///
/// A measurement is `wrench + bias + noise` on each sensor (forces: `force_bias_n` and
/// `force_noise_n`; moments: `moment_noise_nm`), `q[7..] + noise` (`encoder_noise_rad`),
/// taken at each call and given `delay_periods` calls later.
#[derive(Clone, Debug)]
pub struct Sensing {
    force_noise: f64,
    moment_noise: f64,
    encoder_noise: f64,
    torque_scale: f64,
    torque_offset: f64,
    /// Each sensor's constant force bias (world axes), N.
    bias: Vec<[f64; 3]>,
    force_rng: Rng,
    moment_rng: Rng,
    encoder_rng: Rng,
    /// The last `delay_periods + 1` measurements, the one of call `k` at `k % len`.
    ring: Vec<Sample>,
    /// Measurements taken so far.
    taken: usize,
    /// Measurements and torques pass through untouched.
    exact: bool,
    torque_exact: bool,
    applied: Vec<f64>,
}

impl Sensing {
    /// The sensing of `plant` for states shaped like `(q, v)` and the sensors of `wrenches`
    /// (their names and count), with `n` joint torques.
    pub fn new(
        plant: &PlantConfig,
        q: &DVector<f64>,
        v: &DVector<f64>,
        wrenches: &[ContactWrench],
        n: usize,
    ) -> Self {
        let exact = plant.exact();
        let mut bias_rng = Rng::new(plant.noise_seed, stream::FORCE_BIAS);
        let bias = wrenches
            .iter()
            .map(|_| std::array::from_fn(|_| plant.force_bias_n * bias_rng.symmetric()))
            .collect();
        let sample = Sample {
            t: 0.0,
            q: q.clone(),
            v: v.clone(),
            wrenches: wrenches.to_vec(),
        };
        let slots = if exact { 0 } else { plant.delay_periods + 1 };
        Self {
            force_noise: plant.force_noise_n,
            moment_noise: plant.moment_noise_nm,
            encoder_noise: plant.encoder_noise_rad,
            torque_scale: plant.torque_scale,
            torque_offset: plant.torque_offset_nm,
            bias,
            force_rng: Rng::new(plant.noise_seed, stream::FORCE_NOISE),
            moment_rng: Rng::new(plant.noise_seed, stream::MOMENT_NOISE),
            encoder_rng: Rng::new(plant.noise_seed, stream::ENCODER_NOISE),
            ring: vec![sample; slots],
            taken: 0,
            exact,
            torque_exact: plant.torque_scale == 1.0 && plant.torque_offset_nm == 0.0,
            applied: vec![0.0; n],
        }
    }

    /// Each sensor's constant force bias, N (zeros without `force_bias_n`).
    pub fn force_bias(&self) -> &[[f64; 3]] {
        &self.bias
    }

    /// Measures the true state `(q, v)` at `t` and the true `wrenches` (each call is one
    /// control period), and returns what the controller is given now: the measurement of
    /// `delay_periods` calls ago (of the first call, in the first periods). Without noise
    /// or delay, the inputs themselves.
    pub fn measure<'a>(
        &'a mut self,
        t: f64,
        q: &'a DVector<f64>,
        v: &'a DVector<f64>,
        wrenches: &'a [ContactWrench],
    ) -> Measurement<'a> {
        if self.exact {
            return Measurement { t, q, v, wrenches };
        }
        let len = self.ring.len();
        let slot = &mut self.ring[self.taken % len];
        slot.t = t;
        slot.q.copy_from(q);
        slot.v.copy_from(v);
        for ((dst, src), bias) in slot.wrenches.iter_mut().zip(wrenches).zip(&self.bias) {
            dst.force = std::array::from_fn(|i| {
                src.force[i] + bias[i] + noise(&mut self.force_rng, self.force_noise)
            });
            dst.moment = std::array::from_fn(|i| {
                src.moment[i] + noise(&mut self.moment_rng, self.moment_noise)
            });
        }
        if self.encoder_noise > 0.0 {
            for x in slot.q.iter_mut().skip(7) {
                *x += self.encoder_noise * self.encoder_rng.gaussian();
            }
        }
        let given = self.taken.saturating_sub(len - 1) % len;
        self.taken += 1;
        let s = &self.ring[given];
        Measurement {
            t: s.t,
            q: &s.q,
            v: &s.v,
            wrenches: &s.wrenches,
        }
    }

    /// The torque the plant applies for the commanded `tau`: `torque_scale·τ +
    /// torque_offset_nm` on every joint (`tau` itself for the default 1 and 0).
    pub fn applied<'a>(&'a mut self, tau: &'a [f64]) -> &'a [f64] {
        if self.torque_exact {
            return tau;
        }
        for (a, t) in self.applied.iter_mut().zip(tau) {
            *a = self.torque_scale * t + self.torque_offset;
        }
        &self.applied
    }
}

/// `sigma·N(0, 1)`, drawing nothing when `sigma` is 0.
fn noise(rng: &mut Rng, sigma: f64) -> f64 {
    if sigma > 0.0 {
        sigma * rng.gaussian()
    } else {
        0.0
    }
}
