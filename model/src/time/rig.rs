//! A virtual test rig: the time-domain model struck by a hammer (half-sine
//! pulses at random times) in one test direction, sampled by ideal sensors
//! plus Gaussian noise, written as a [`Recording`] in the format
//! [`crate::experiment`] reads. Plans a test (impacts, noise) before a rig
//! exists, and checks the processing chain end to end.
//!
//! The force is applied as a staircase held over sub-steps at the value of
//! the pulse at each sub-step's midpoint. Every channel, force included, is
//! recorded as its exact mean over the sample interval: the same anti-aliasing
//! filter on all channels, as a real acquisition front end has, so that the
//! phase between force and acceleration — on which the small real part of a
//! driving-point mobility, and so the power, depends — is preserved.
//! Samples are stamped at the middle of their interval.

use crate::error::Error;
use crate::experiment::{Channels, Direction, Recording, radii};
use crate::system::Model;
use crate::timedomain::{CosineExcitation, Stepper, TimeDomainModel};
use std::f64::consts::PI;
use std::sync::Arc;

/// What the rig does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigOptions {
    /// Record length, s.
    pub duration: f64,
    /// Sampling rate, Hz.
    pub rate: f64,
    /// Integration sub-steps per sample.
    pub sub_steps: usize,
    /// Mean number of impacts per second (Poisson arrivals, at least five
    /// pulse lengths apart).
    pub impacts_per_second: f64,
    /// −3 dB bandwidth of a pulse, Hz (half-sine of length 0.59/bandwidth).
    pub bandwidth: f64,
    /// Peak hammer force, N (each impact ±30 % at random).
    pub peak_force: f64,
    /// Sensor noise: standard deviation as a fraction of each channel's RMS.
    pub noise: f64,
    /// Random seed.
    pub seed: u64,
    /// Instead of impacts, a steady pure tone of this frequency (Hz) and
    /// amplitude `peak_force`.
    pub tone: Option<f64>,
}

impl Default for RigOptions {
    fn default() -> Self {
        RigOptions {
            duration: 120.0,
            rate: 2000.0,
            sub_steps: 4,
            impacts_per_second: 1.0,
            bandwidth: 300.0,
            peak_force: 50.0,
            noise: 0.0,
            seed: 1,
            tone: None,
        }
    }
}

/// A small seeded generator (PCG32-like LCG with xorshift output).
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let x = self.0 ^ (self.0 >> 29);
        ((x >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// Standard normal (Box–Muller).
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }
}

fn check(name: &str, ok: bool, reason: String) -> Result<(), Error> {
    if ok { Ok(()) } else { Err(Error::field(name, reason)) }
}

/// Runs one test and returns its recording (channels named as
/// [`Channels::default`]: `F` in N, `a` in m/s², `F_C1…6`, `a_C1…6`).
pub fn virtual_test(model: &Model, direction: Direction, o: &RigOptions) -> Result<Recording, Error> {
    check(
        "--duration",
        o.duration.is_finite() && o.duration > 0.0,
        format!("must be > 0 s, got {}", o.duration),
    )?;
    check(
        "--rate",
        o.rate.is_finite() && o.rate > 0.0,
        format!("must be > 0 Hz, got {}", o.rate),
    )?;
    check(
        "--sub-steps",
        (1..=1000).contains(&o.sub_steps),
        format!("must be 1–1000, got {}", o.sub_steps),
    )?;
    check(
        "--bandwidth",
        o.bandwidth.is_finite() && o.bandwidth > 0.0 && o.bandwidth < o.rate / 2.0,
        format!("must be in (0, rate/2 = {} Hz), got {}", o.rate / 2.0, o.bandwidth),
    )?;
    check(
        "--impacts-per-second",
        o.impacts_per_second.is_finite() && o.impacts_per_second > 0.0,
        format!("must be > 0, got {}", o.impacts_per_second),
    )?;
    check(
        "--peak-force",
        o.peak_force.is_finite() && o.peak_force > 0.0,
        format!("must be > 0 N, got {}", o.peak_force),
    )?;
    check(
        "--noise",
        o.noise.is_finite() && (0.0..=1e3).contains(&o.noise),
        format!(
            "must be 0 to 1000 (a fraction of each channel's RMS; more leaves nothing to measure), got {:e}",
            o.noise
        ),
    )?;
    if let Some(f) = o.tone {
        check(
            "--tone",
            f.is_finite() && f > 0.0 && f < o.rate / 2.0,
            format!(
                "must be in (0, rate/2 = {} Hz), the band the sampling holds, got {f}",
                o.rate / 2.0
            ),
        )?;
    }
    let samples = (o.duration * o.rate).round() as usize;
    check(
        "--duration",
        (16..=50_000_000).contains(&samples),
        format!("gives {samples} samples; 16 to 5e7 allowed"),
    )?;
    let dof = direction.dof();
    let (ra, ru) = radii(model);
    // generalized force per unit hammer force (Eq. 40)
    let lever = if direction == Direction::RotY { ra } else { 1.0 };
    let excitation = o.tone.map(|f| {
        let mut a = [0.0; 6];
        a[dof] = o.peak_force * lever;
        CosineExcitation {
            frequency_hz: f,
            amplitude: a,
        }
    });
    let td = Arc::new(TimeDomainModel::new(model, excitation)?);
    let mut stepper = Stepper::new(td.clone(), 0.0, [0.0; 6], o.tone.is_some());
    let mut rng = Rng(o.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x2545_F491_4F6C_DD1D);
    // impact schedule
    let tau = 0.59 / o.bandwidth;
    let mut impacts: Vec<(f64, f64)> = Vec::new();
    if o.tone.is_none() {
        let mut t = 0.2 * rng.uniform() / o.impacts_per_second;
        while t < o.duration {
            impacts.push((t, o.peak_force * (0.7 + 0.6 * rng.uniform())));
            t += (5.0 * tau).max(-rng.uniform().ln() / o.impacts_per_second);
        }
    }
    let pulse = |t: f64, from: usize| -> f64 {
        let mut f = 0.0;
        for &(t0, a) in &impacts[from..] {
            if t0 > t {
                break;
            }
            if t < t0 + tau {
                f += a * (PI * (t - t0) / tau).sin();
            }
        }
        f
    };
    let dt = 1.0 / o.rate;
    let h = dt / o.sub_steps as f64;
    let names = Channels::default();
    let mut data: Vec<Vec<f64>> = (0..14).map(|_| Vec::with_capacity(samples)).collect();
    let mut time = Vec::with_capacity(samples);
    let mut first = 0;
    let weight = 1.0 / o.sub_steps as f64;
    // every channel is recorded as its mean over the sample interval (the
    // same anti-aliasing filter on force and responses): the mean of the
    // sub-steps' exact means (Stepper::step_mean; a quadrature over the
    // sub-steps misses the fast first-order poles of massless joints)
    let add = |acc: &mut [f64; 14], s: &crate::timedomain::Sample, w: f64| {
        acc[1] += w * if direction == Direction::RotY {
            s.source_acceleration[dof] * ru
        } else {
            s.source_acceleration[dof]
        };
        for i in 0..6 {
            acc[2 + 2 * i] += w * s.joint_force[i];
            acc[3 + 2 * i] += w * s.joint_acceleration[i];
        }
    };
    for k in 0..samples {
        let t = k as f64 * dt;
        while first < impacts.len() && impacts[first].0 + tau < t - dt {
            first += 1;
        }
        let mut acc = [0.0; 14];
        if let Some(ft) = o.tone {
            // a pure tone has nothing to alias: instantaneous, exact samples
            acc[0] = o.peak_force * (2.0 * PI * ft * t).cos();
            add(&mut acc, &stepper.sample(), 1.0);
            stepper.step(dt);
            time.push(t);
            for (d, v) in data.iter_mut().zip(acc) {
                d.push(v);
            }
            continue;
        }
        for j in 0..o.sub_steps {
            let tj = t + j as f64 * h;
            let mut u = [0.0; 6];
            let f = pulse(tj + 0.5 * h, first);
            acc[0] += weight * f;
            u[dof] = lever * f;
            stepper.set_input(u);
            add(&mut acc, &stepper.step_mean(h), weight);
        }
        time.push(t + 0.5 * dt);
        for (d, v) in data.iter_mut().zip(acc) {
            d.push(v);
        }
    }
    if o.noise > 0.0 {
        for d in data.iter_mut() {
            let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
            for x in d.iter_mut() {
                *x += o.noise * rms * rng.normal();
            }
        }
    }
    let mut channels = vec![
        (names.force.clone(), "N".to_string(), std::mem::take(&mut data[0])),
        (
            names.acceleration.clone(),
            "m/s2".to_string(),
            std::mem::take(&mut data[1]),
        ),
    ];
    for i in 0..6 {
        channels.push((
            names.joint_forces[i].clone(),
            "N".into(),
            std::mem::take(&mut data[2 + 2 * i]),
        ));
        channels.push((
            names.joint_accelerations[i].clone(),
            "m/s2".into(),
            std::mem::take(&mut data[3 + 2 * i]),
        ));
    }
    Ok(Recording { time, channels })
}
