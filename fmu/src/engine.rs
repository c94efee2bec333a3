//! The dynamics behind an instance, one per [`ModelKind`]: assembled once
//! from the parameters at exit-initialization, then stepped. Every engine is
//! exact for its input hold: `MultiDimIsolator` for held inputs (zero-order
//! hold), the three components also for inputs varying linearly over the
//! step (first-order hold, from `fmi2SetRealInputDerivatives`).

use crate::variables::{ModelKind, Out, Params};
use isolator_model::components::{Mount, MountForces, PlateFoundation, RigidSource};
use isolator_model::timedomain::{CosineExcitation, Outputs, Stepper, StepperState, TimeDomainModel};
use isolator_model::{Error, Model};
use nalgebra::Vector3;
use std::sync::Arc;

/// The assembled, stepping model of one instance.
#[derive(Clone)]
pub enum Engine {
    /// The whole system.
    Isolator(Stepper),
    /// The six limbs.
    Mount {
        /// The limbs and their elongations.
        mount: Mount,
        /// Time, s.
        t: f64,
    },
    /// The rigid source (keeps its own time for the internal cosine).
    Source(RigidSource),
    /// The plate with joint masses.
    Plate {
        /// The plate's modal state.
        plate: Box<PlateFoundation>,
        /// Time, s.
        t: f64,
    },
}

/// What an engine stores in an FMU state.
#[derive(Debug, Clone, PartialEq)]
pub enum EngineState {
    /// The whole system's stepper.
    Isolator(StepperState),
    /// A component: time and its state vector.
    Component {
        /// Time, s.
        t: f64,
        /// Mount: the six elongations; source: the twist; plate: the modal
        /// state, then the held forces and their rates.
        x: Vec<f64>,
    },
}

/// Outputs of one instant, computed together and cached until the inputs
/// or the time change.
#[derive(Debug, Clone, Copy)]
pub enum Cached {
    /// The whole system (`bool`: energies included).
    Isolator(Outputs, bool),
    /// The mount's forces.
    Mount(MountForces),
    /// The source's top-joint velocities and twist.
    Source([Vector3<f64>; 3], [f64; 6]),
    /// The plate's joint velocities.
    Plate([Vector3<f64>; 6]),
}

impl Cached {
    /// The value of one output.
    pub fn value(&self, which: Out) -> f64 {
        match (self, which) {
            (Cached::Isolator(o, _), w) => match w {
                Out::SourceVelocity(k) => o.source_velocity[k],
                Out::AxialForce(i) => o.axial_force[i],
                Out::JointVelocity(i) => o.joint_velocity[i],
                Out::JointForce(i) => o.joint_force[i],
                Out::PowerIn => o.power_in,
                Out::PowerOut => o.power_out,
                Out::PowerDiss => o.power_dissipated,
                Out::EnergyIn => o.energy_in,
                Out::EnergyOut => o.energy_out,
                Out::EnergyDiss => o.energy_dissipated,
                _ => f64::NAN,
            },
            (Cached::Mount(f), Out::TopForce(j, a)) => f.top[j][a],
            (Cached::Mount(f), Out::BottomForce(i, a)) => f.bottom[i][a],
            (Cached::Mount(f), Out::AxialForce(i)) => f.axial[i],
            (Cached::Source(v, _), Out::TopVelocity(j, a)) => v[j][a],
            (Cached::Source(_, t), Out::SourceVelocity(k)) => t[k],
            (Cached::Plate(v), Out::BottomVelocity(i, a)) => v[i][a],
            _ => f64::NAN,
        }
    }
}

fn vec3s<const N: usize>(u: &[f64]) -> [Vector3<f64>; N] {
    std::array::from_fn(|j| Vector3::new(u[3 * j], u[3 * j + 1], u[3 * j + 2]))
}

/// The mount's input vector (or its rates) as top- and bottom-joint vectors.
fn mount_ports(u: &[f64]) -> ([Vector3<f64>; 3], [Vector3<f64>; 6]) {
    (vec3s::<3>(&u[..9]), vec3s::<6>(&u[9..27]))
}

/// The source's input vector (or its rates) as top-joint forces and wrench.
fn source_ports(u: &[f64]) -> ([Vector3<f64>; 3], [f64; 6]) {
    (vec3s::<3>(&u[..9]), std::array::from_fn(|k| u[9 + k]))
}

impl Engine {
    /// Assembles the model of `kind` for `params` (its config named
    /// `name`), starting at `t0` with inputs `u`; returns a line for the
    /// log as well.
    pub fn new(kind: ModelKind, params: &Params, name: &str, t0: f64, u: &[f64]) -> Result<(Engine, String), Error> {
        let cfg = params.to_config(name);
        cfg.validate()?;
        let model = Model::new(&cfg)?;
        Ok(match kind {
            ModelKind::MultiDimIsolator => {
                let excitation = Some(CosineExcitation {
                    frequency_hz: params.exc_frequency,
                    amplitude: params.exc_amplitude,
                });
                let td = Arc::new(TimeDomainModel::new(&model, excitation)?);
                let log = format!(
                    "{} states, {} plate modes, G condition number {:.3}",
                    td.n_states(),
                    model.plate_mode_count(),
                    model.geometry.condition_number
                );
                let u6: [f64; 6] = std::array::from_fn(|k| u[k]);
                (Engine::Isolator(Stepper::new(td, t0, u6, params.start_steady)), log)
            }
            ModelKind::IsolatorMount => {
                let mount = Mount::new(&model)?;
                let log = format!(
                    "6 limb elongations, G condition number {:.3}",
                    model.geometry.condition_number
                );
                (Engine::Mount { mount, t: t0 }, log)
            }
            ModelKind::RigidSource => {
                let mut s = RigidSource::new(&model, params.exc_frequency, params.exc_amplitude)?;
                s.time = t0;
                let m = s.mass();
                let log = format!("mass {:.4} kg, J = [{:.5}, {:.5}, {:.5}] kg.m2", m[0], m[3], m[4], m[5]);
                (Engine::Source(s), log)
            }
            ModelKind::PlateFoundation => {
                let plate = PlateFoundation::new(&model)?;
                let log = format!("{} states, {} plate modes", plate.n_states(), model.plate_mode_count());
                (
                    Engine::Plate {
                        plate: Box::new(plate),
                        t: t0,
                    },
                    log,
                )
            }
        })
    }

    /// The same model restarted at rest at `t0` with inputs `u` (or, for
    /// the whole system with `steady`, on its excitation's steady state).
    pub fn restarted(&self, t0: f64, u: &[f64], steady: bool) -> Engine {
        match self {
            Engine::Isolator(s) => Engine::Isolator(Stepper::new(
                s.model().clone(),
                t0,
                std::array::from_fn(|k| u[k]),
                steady,
            )),
            Engine::Mount { mount, .. } => {
                let mut mount = mount.clone();
                mount.elongation = [0.0; 6];
                Engine::Mount { mount, t: t0 }
            }
            Engine::Source(s) => {
                let mut s = s.clone();
                s.twist = [0.0; 6];
                s.time = t0;
                Engine::Source(s)
            }
            Engine::Plate { plate, .. } => {
                let mut plate = plate.clone();
                let zeros = vec![0.0; plate.n_states()];
                plate
                    .set_state(&zeros, [0.0; 6], [0.0; 6])
                    .expect("a state of the plate's own size");
                Engine::Plate { plate, t: t0 }
            }
        }
    }

    /// Time, s.
    pub fn time(&self) -> f64 {
        match self {
            Engine::Isolator(s) => s.time(),
            Engine::Mount { t, .. } | Engine::Plate { t, .. } => *t,
            Engine::Source(s) => s.time,
        }
    }

    /// Sets the time to `t` (the master's communication point) without
    /// changing the state: the internal excitation's phase follows it.
    pub fn set_time(&mut self, t: f64) {
        match self {
            Engine::Isolator(s) => s.set_time(t),
            Engine::Mount { t: own, .. } | Engine::Plate { t: own, .. } => *own = t,
            Engine::Source(s) => s.time = t,
        }
    }

    /// The outputs at the current time for inputs `u` (energies only where
    /// asked for: they cost more than the rest).
    pub fn outputs(&mut self, u: &[f64], energies: bool) -> Cached {
        match self {
            Engine::Isolator(s) => {
                s.set_input(std::array::from_fn(|k| u[k]));
                Cached::Isolator(s.outputs_with(energies), energies)
            }
            Engine::Mount { mount, .. } => {
                let (top, bottom) = mount_ports(u);
                Cached::Mount(mount.forces(&top, &bottom))
            }
            Engine::Source(s) => Cached::Source(s.joint_velocities(), s.twist),
            Engine::Plate { plate, .. } => Cached::Plate(plate.joint_velocities()),
        }
    }

    /// First time derivatives of the outputs now, for inputs `u` changing
    /// at `du` (the components only; `None` for the whole system).
    pub fn output_derivatives(&self, u: &[f64], du: &[f64]) -> Option<Cached> {
        match self {
            Engine::Isolator(_) => None,
            Engine::Mount { mount, .. } => {
                let ((top, bottom), (top_rate, bottom_rate)) = (mount_ports(u), mount_ports(du));
                Some(Cached::Mount(mount.force_rates(&top, &bottom, &top_rate, &bottom_rate)))
            }
            Engine::Source(s) => {
                let (forces, wrench) = source_ports(u);
                let (twist_rate, joints) = s.accelerations(&forces, &wrench);
                Some(Cached::Source(joints, twist_rate))
            }
            Engine::Plate { plate, .. } => Some(Cached::Plate(plate.joint_accelerations(&vec3s::<6>(u)))),
        }
    }

    /// Advances by `h` under inputs `u` with rates `du` over the step.
    pub fn step(&mut self, h: f64, u: &[f64], du: &[f64]) {
        match self {
            Engine::Isolator(s) => {
                s.set_input(std::array::from_fn(|k| u[k]));
                s.step(h);
            }
            Engine::Mount { mount, t } => {
                let ((top, bottom), (top_rate, bottom_rate)) = (mount_ports(u), mount_ports(du));
                mount.step_ramp(h, &top, &bottom, &top_rate, &bottom_rate);
                *t += h;
            }
            Engine::Source(s) => {
                let ((forces, wrench), (force_rates, wrench_rate)) = (source_ports(u), source_ports(du));
                s.step_ramp(h, &forces, &wrench, &force_rates, &wrench_rate);
            }
            Engine::Plate { plate, t } => {
                plate.step_ramp(h, &vec3s::<6>(u), &vec3s::<6>(du));
                *t += h;
            }
        }
    }

    /// The state to store.
    pub fn state(&self) -> EngineState {
        match self {
            Engine::Isolator(s) => EngineState::Isolator(s.state().clone()),
            Engine::Mount { mount, t } => EngineState::Component {
                t: *t,
                x: mount.elongation.to_vec(),
            },
            Engine::Source(s) => EngineState::Component {
                t: s.time,
                x: s.twist.to_vec(),
            },
            Engine::Plate { plate, t } => {
                let (mut x, held, rate) = plate.state();
                x.extend_from_slice(&held);
                x.extend_from_slice(&rate);
                EngineState::Component { t: *t, x }
            }
        }
    }

    /// Restores a stored state.
    pub fn set_state(&mut self, state: &EngineState) -> Result<(), Error> {
        let wrong = |n: usize, want: usize| {
            Error::field("", format!("the stored state has {n} values, this model needs {want}"))
        };
        match (self, state) {
            (Engine::Isolator(s), EngineState::Isolator(st)) => s.set_state(st),
            (Engine::Mount { mount, t }, EngineState::Component { t: t1, x }) => {
                if x.len() != 6 {
                    return Err(wrong(x.len(), 6));
                }
                mount.elongation.copy_from_slice(x);
                *t = *t1;
                Ok(())
            }
            (Engine::Source(s), EngineState::Component { t, x }) => {
                if x.len() != 6 {
                    return Err(wrong(x.len(), 6));
                }
                s.twist.copy_from_slice(x);
                s.time = *t;
                Ok(())
            }
            (Engine::Plate { plate, t }, EngineState::Component { t: t1, x }) => {
                let n = plate.n_states();
                if x.len() != n + 12 {
                    return Err(wrong(x.len(), n + 12));
                }
                plate.set_state(
                    &x[..n],
                    std::array::from_fn(|k| x[n + k]),
                    std::array::from_fn(|k| x[n + 6 + k]),
                )?;
                *t = *t1;
                Ok(())
            }
            _ => Err(Error::field("", "the stored state belongs to another kind of model")),
        }
    }
}
