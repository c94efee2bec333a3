//! One contract for the four time-domain models the FMUs export
//! (docs/fmus.md §1, §5): the whole isolator and its three components.
//!
//! Every one is a linear time-invariant system with an optional internal
//! cosine excitation,
//!
//! ```text
//! ẋ = A x + B u + b(t),      y = C x + D u + d(t)      (docs/model.md §5)
//! ```
//!
//! (the whole isolator adds three powers, quadratic in x and u, and their
//! integrals, the energies). [`Dynamics`] gives both ways of running it:
//! co-simulation (`step`, exact for inputs held or varying linearly over
//! the step) and model exchange (`states`, `set_states`, `derivatives`:
//! the importer integrates). Both work on one object and may be mixed: the
//! representation follows the last call. Jacobians are exact
//! ([`Dynamics::directional`]: `A δx + B δu`, `C δx + D δu`).
//!
//! Inputs, outputs and states are slices; their layouts are the constants
//! of [`layout`].

use crate::components::{FoundationComponent, Mount, RigidSource};
use crate::error::Error;
use crate::system::Model;
use crate::timedomain::{CosineExcitation, N_ROWS, ROW_OFFSETS, Stepper, StepperState, TimeDomainModel};
use nalgebra::Vector3;
use std::sync::Arc;

/// Where each input, output and state lives in the slices.
pub mod layout {
    /// Whole isolator, outputs: source twist `v_S` (6).
    pub const SYS_TWIST: usize = 0;
    /// Axial forces `f` (6).
    pub const SYS_AXIAL: usize = 6;
    /// Transverse joint velocities `v_C` (6).
    pub const SYS_JOINT_V: usize = 12;
    /// Transverse joint forces `F_C` (6).
    pub const SYS_JOINT_F: usize = 18;
    /// Powers in, out, dissipated (3).
    pub const SYS_POWER: usize = 24;
    /// Source displacement at c `[x, y, z, rx, ry, rz]` (6).
    pub const SYS_DISPLACEMENT: usize = 27;
    /// Limb elongations from the static equilibrium (6).
    pub const SYS_ELONGATION: usize = 33;
    /// Their rates (6).
    pub const SYS_ELONGATION_RATE: usize = 39;
    /// Transverse joint displacements (6).
    pub const SYS_JOINT_W: usize = 45;
    /// In-plane joint forces on the foundation `Fx, Fy` per joint (12).
    pub const SYS_JOINT_F_INPLANE: usize = 51;
    /// The resultant wrench on the foundation about the plate centre (6).
    pub const SYS_RESULTANT: usize = 63;
    /// Energy stored in the source and the limbs (1).
    pub const SYS_STORED: usize = 69;
    /// Energies in, out, dissipated (3): the costly outputs from here on.
    pub const SYS_ENERGY: usize = 70;
    /// Source acceleration at c (6).
    pub const SYS_ACCEL: usize = 73;
    /// Transverse joint accelerations (6).
    pub const SYS_JOINT_A: usize = 79;
    /// Number of outputs of the whole isolator.
    pub const SYS_OUTPUTS: usize = 85;
    /// Mount outputs: forces on the top joints (3 × xyz).
    pub const MOUNT_TOP_F: usize = 0;
    /// Forces on the bottom joints (6 × xyz).
    pub const MOUNT_BOTTOM_F: usize = 9;
    /// Axial forces (6).
    pub const MOUNT_AXIAL: usize = 27;
    /// Number of mount outputs.
    pub const MOUNT_OUTPUTS: usize = 33;
    /// Source outputs: top-joint velocities (3 × xyz).
    pub const SOURCE_TOP_V: usize = 0;
    /// The twist at c (6).
    pub const SOURCE_TWIST: usize = 9;
    /// Number of source outputs.
    pub const SOURCE_OUTPUTS: usize = 15;
    /// Foundation outputs (plate or modal): bottom-joint velocities (6 × xyz).
    pub const FOUNDATION_OUTPUTS: usize = 18;
}

/// What a model stores in an FMU state.
#[derive(Debug, Clone, PartialEq)]
pub enum Saved {
    /// The whole system's stepper.
    Isolator(Box<StepperState>),
    /// A component: time and its state vector.
    Component {
        /// Time, s.
        t: f64,
        /// Mount: its state ([`Mount`]); source: the twist; foundation: the modal
        /// state, then the held forces and their rates.
        x: Vec<f64>,
    },
}

/// A linear time-domain model run by an FMU, in co-simulation or model
/// exchange (see the module documentation).
pub trait Dynamics: Send {
    /// Number of inputs.
    fn n_inputs(&self) -> usize;
    /// Number of outputs.
    fn n_outputs(&self) -> usize;
    /// Outputs `0..n_cheap_outputs()` cost O(n) together; the rest (the
    /// energies) more, and are computed only when asked for.
    fn n_cheap_outputs(&self) -> usize {
        self.n_outputs()
    }
    /// Number of continuous states (model exchange).
    fn n_states(&self) -> usize;
    /// Time, s.
    fn time(&self) -> f64;
    /// Sets the time without changing the state.
    fn set_time(&mut self, t: f64);
    /// Outputs now for inputs `u` (all of them if `all`, else the costly
    /// ones are NaN).
    fn outputs(&mut self, u: &[f64], y: &mut [f64], all: bool);
    /// First time derivatives of the outputs now, for inputs `u` changing
    /// at `du`.
    fn output_rates(&mut self, u: &[f64], du: &[f64], dy: &mut [f64]);
    /// Advances by `h` under inputs `u + du τ`, exactly.
    fn step(&mut self, h: f64, u: &[f64], du: &[f64]);
    /// The continuous state now (inputs `u` held).
    fn states(&mut self, u: &[f64], x: &mut [f64]);
    /// Takes the continuous state `x` (inputs `u`).
    fn set_states(&mut self, u: &[f64], x: &[f64]);
    /// `ẋ` now for inputs `u`.
    fn derivatives(&mut self, u: &[f64], dx: &mut [f64]);
    /// A positive scale of each state (for absolute tolerances).
    fn nominals(&self, x: &mut [f64]);
    /// The state in coordinates that mean the same for every parameter
    /// value (physical: displacements, velocities, energies), so that a
    /// model assembled with other parameters can take it over
    /// ([`Dynamics::set_physical_state`]).
    fn physical_state(&mut self, u: &[f64]) -> Vec<f64> {
        let mut x = vec![0.0; self.n_states()];
        self.states(u, &mut x);
        x
    }
    /// Takes a state from [`Dynamics::physical_state`] (of this model with
    /// other parameter values).
    fn set_physical_state(&mut self, u: &[f64], x: &[f64]) {
        self.set_states(u, x);
    }
    /// The exact directional derivatives at the current point: for a
    /// change `dx` of the state and `du` of the inputs, the change of the
    /// state derivative `d_rate` and of the outputs `d_y`.
    fn directional(&mut self, u: &[f64], dx: &[f64], du: &[f64], d_rate: &mut [f64], d_y: &mut [f64]);
    /// The state to store.
    fn save(&mut self) -> Saved;
    /// Restores a stored state.
    fn restore(&mut self, s: &Saved) -> Result<(), Error>;
    /// Back to rest at `t0` with inputs `u` (or, where the model knows it,
    /// on the internal excitation's steady state if `steady`).
    fn restart(&mut self, t0: f64, u: &[f64], steady: bool);
    /// A copy.
    fn boxed(&self) -> Box<dyn Dynamics>;
}

/// Which of the four models (and FMUs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Which {
    /// The whole isolator.
    Isolator,
    /// The six limbs.
    Mount,
    /// The rigid source.
    Source,
    /// The foundation alone: the plate with joint masses, or a modal
    /// foundation.
    Foundation,
}

/// The number of continuous states the model `which` of `model` has, without
/// assembling it: the isolator `2 (6 + modes + joints) − massless joints`
/// (docs/model.md §5: the massless joint DOFs are first order) plus the
/// three energies; the foundation `2 (modes + joint DOFs)`; mount and
/// source 6 (joints: 6 with the residual flexibility, else 0; on a modal
/// foundation with a residual compliance 6 along the limbs, or 18 with
/// joint masses, and 18 for the modal foundation alone).
pub fn state_count(which: Which, model: &Model) -> usize {
    let masses = model.joint_mass.iter().any(|&m| m != 0.0);
    let (modes, joints) = match (&model.foundation, model.projected()) {
        (crate::system::Foundation::Plate(p), _) => (p.modes.len(), if p.config.residual_flexibility { 6 } else { 0 }),
        // with a residual the joints are DOFs of their own: along the limbs
        // for massless joints, in their 18 directions with joint masses
        // (crate::statespace::modal_matrices)
        (crate::system::Foundation::Modal(m), Some(p)) => (
            p.n_modes(),
            if masses {
                if matches!(m.residual_stiffness(), Ok(Some(_))) {
                    crate::modal_foundation::JOINT_DOFS
                } else {
                    0
                }
            } else if matches!(p.residual_stiffness(), Ok(Some(_))) {
                6
            } else {
                0
            },
        ),
        _ => (0, 0),
    };
    let massless = if joints == 6 {
        model.joint_mass.iter().filter(|&&m| m == 0.0).count()
    } else {
        0
    };
    match which {
        Which::Isolator => 2 * (6 + modes + joints) - massless + 3,
        Which::Foundation => match &model.foundation {
            crate::system::Foundation::Modal(m) => {
                let joints = if matches!(m.residual_stiffness(), Ok(Some(_))) {
                    crate::modal_foundation::JOINT_DOFS
                } else {
                    0
                };
                2 * (m.data.omega.len() + joints)
            }
            _ => 2 * (modes + joints),
        },
        Which::Mount if model.preload.is_some() => crate::components::MOUNT_MAX_STATES,
        Which::Mount | Which::Source => 6,
    }
}

fn vec3s<const N: usize>(u: &[f64]) -> [Vector3<f64>; N] {
    std::array::from_fn(|j| Vector3::new(u[3 * j], u[3 * j + 1], u[3 * j + 2]))
}

fn put3(y: &mut [f64], at: usize, v: &[Vector3<f64>]) {
    for (j, x) in v.iter().enumerate() {
        y[at + 3 * j..at + 3 * j + 3].copy_from_slice(x.as_slice());
    }
}

fn wrong_state(n: usize, want: usize) -> Error {
    Error::field("", format!("the stored state has {n} values, this model needs {want}"))
}

// ---------------------------------------------------------------- isolator

/// The whole isolator (docs/model.md §5): the source wrench in; twist,
/// axial forces, joint velocities and forces, powers and energies out.
/// Continuous states: the total modal coordinates `z` (`x = T z`), then
/// the three energies (whose derivatives are the powers).
#[derive(Clone)]
pub struct IsolatorDynamics {
    stepper: Stepper,
    /// Limb directions S_i and bottom joints A_i (for the joint forces'
    /// in-plane parts and the resultant on the foundation).
    s: [Vector3<f64>; 6],
    a: [Vector3<f64>; 6],
    /// `A_i × S_i`: the moment about the plate centre per unit axial force.
    a_x_s: [Vector3<f64>; 6],
    /// With the preload stiffness, per limb: the arm `B_j − c`, `f⁰_i` and
    /// `L_i` (the static force turns with the limb, docs/model.md §3.1).
    preload: Option<[(Vector3<f64>, f64, f64); 6]>,
    /// Model-exchange representation `(z, energies)`, authoritative while set.
    cont: Option<(Vec<f64>, [f64; 3])>,
    /// The buffer of `cont` while it is not set (no allocation per switch).
    spare: Vec<f64>,
    scratch: Vec<f64>,
}

impl IsolatorDynamics {
    /// The isolator of `model` with the internal excitation, at rest at `t0`.
    pub fn new(model: &Model, excitation: CosineExcitation, t0: f64) -> Result<Self, Error> {
        let td = Arc::new(TimeDomainModel::new(model, Some(excitation))?);
        let n = td.n_states();
        Ok(IsolatorDynamics {
            stepper: Stepper::new(td, t0, [0.0; 6], false),
            s: model.geometry.S,
            a: model.config.bottom,
            a_x_s: std::array::from_fn(|i| model.config.bottom[i].cross(&model.geometry.S[i])),
            preload: model.preload.as_ref().map(|_| {
                let g = &model.geometry;
                std::array::from_fn(|i| {
                    (
                        g.top[g.top_joint[i]] - model.source.centre,
                        model.static_axial_force[i],
                        g.length[i],
                    )
                })
            }),
            cont: None,
            spare: Vec::with_capacity(n),
            scratch: vec![0.0; 2 * n],
        })
    }

    /// The time-domain model it runs.
    pub fn model(&self) -> &Arc<TimeDomainModel> {
        self.stepper.model()
    }

    fn m(&self) -> usize {
        self.stepper.model().n_states()
    }

    /// The total modal state into `self.scratch[..n]`.
    fn load_z(&mut self) {
        let n = self.m();
        match &self.cont {
            Some((z, _)) => self.scratch[..n].copy_from_slice(z),
            None => {
                let (z, _) = self.scratch.split_at_mut(n);
                self.stepper.total_state(z);
            }
        }
    }

    fn flush(&mut self, u: [f64; 6]) {
        if let Some((z, e)) = self.cont.take() {
            self.stepper
                .load_total_state(&z, u, e)
                .expect("a state of the model's own size");
            self.spare = z;
        }
    }

    /// The outputs linear in the rows `r` (all but the powers, the stored
    /// energy, the energies and the accelerations): docs/model.md §5,
    /// `f = k e + c ė`, `F_C = S_z f`, the force on the foundation at A_i
    /// `f_i S_i`, its resultant `Σ f_i S_i` and moment `Σ A_i × f_i S_i`
    /// about the plate centre. With the preload stiffness the static force
    /// turns with the limb: `+ (f⁰_i/L_i)(I − S_i S_iᵀ) δd_i` at A_i, and
    /// the moment `+ δA_i × f⁰_i S_i` as A_i moves.
    fn fill_linear(&self, r: &[f64; N_ROWS], y: &mut [f64]) {
        let fc = self.joint_forces(r);
        self.fill_linear_with(r, &fc, y);
    }

    /// The joint forces `F_C` at rows `r`.
    fn joint_forces(&self, r: &[f64; N_ROWS]) -> [f64; 6] {
        let m = self.model();
        std::array::from_fn(|i| m.joint_force_at(i, r))
    }

    /// [`Self::fill_linear`] with the joint forces `fc` at `r` given.
    fn fill_linear_with(&self, r: &[f64; N_ROWS], fc: &[f64; 6], y: &mut [f64]) {
        use layout::*;
        let [vs, vc, e, ed, qs, qc] = ROW_OFFSETS;
        let (k, c, _) = self.model().limb_constants();
        let mut force = Vector3::zeros();
        let mut moment = Vector3::zeros();
        let (du, dth) = (
            Vector3::new(r[qs], r[qs + 1], r[qs + 2]),
            Vector3::new(r[qs + 3], r[qs + 4], r[qs + 5]),
        );
        let y = &mut y[..SYS_RESULTANT + 6];
        let mut axial = [0.0; 6];
        for i in 0..6 {
            axial[i] = k[i] * r[e + i] + c[i] * r[ed + i];
        }
        y[SYS_TWIST..SYS_TWIST + 6].copy_from_slice(&r[vs..vs + 6]);
        y[SYS_JOINT_V..SYS_JOINT_V + 6].copy_from_slice(&r[vc..vc + 6]);
        y[SYS_AXIAL..SYS_AXIAL + 6].copy_from_slice(&axial);
        y[SYS_JOINT_F..SYS_JOINT_F + 6].copy_from_slice(fc);
        y[SYS_DISPLACEMENT..SYS_DISPLACEMENT + 6].copy_from_slice(&r[qs..qs + 6]);
        y[SYS_ELONGATION..SYS_ELONGATION + 6].copy_from_slice(&r[e..e + 6]);
        y[SYS_ELONGATION_RATE..SYS_ELONGATION_RATE + 6].copy_from_slice(&r[ed..ed + 6]);
        y[SYS_JOINT_W..SYS_JOINT_W + 6].copy_from_slice(&r[qc..qc + 6]);
        for (i, &fi) in axial.iter().enumerate() {
            let mut fv = self.s[i] * fi;
            match &self.preload {
                Some(p) => {
                    let (arm, f0, length) = p[i];
                    let (df, shift) = crate::preload::turned_force(&self.s[i], &arm, f0, length, &du, &dth, r[qc + i]);
                    fv += df;
                    moment += shift + self.a[i].cross(&fv);
                }
                // the force along the limb: A_i × S_i f_i
                None => moment += self.a_x_s[i] * fi,
            }
            y[SYS_JOINT_F_INPLANE + 2 * i] = fv.x;
            y[SYS_JOINT_F_INPLANE + 2 * i + 1] = fv.y;
            force += fv;
        }
        y[SYS_RESULTANT..SYS_RESULTANT + 3].copy_from_slice(force.as_slice());
        y[SYS_RESULTANT + 3..SYS_RESULTANT + 6].copy_from_slice(moment.as_slice());
    }

    /// The quadratic outputs at rows `r` and total wrench `f`: the powers
    /// `F_S·v_S`, `F_C·v_C`, `Σ c ė²` and the stored energy
    /// `½ v_Sᵀ M_S v_S + ½ Σ k e²`.
    fn quadratic(&self, r: &[f64; N_ROWS], fc: &[f64; 6], f: &[f64; 6]) -> ([f64; 3], f64) {
        let [vs, vc, e, ed, _, _] = ROW_OFFSETS;
        let (k, c, _) = self.model().limb_constants();
        let ms = self.model().source_mass();
        let (mut p, mut stored) = ([0.0; 3], 0.0);
        for i in 0..6 {
            p[0] += f[i] * r[vs + i];
            p[1] += fc[i] * r[vc + i];
            p[2] += c[i] * r[ed + i] * r[ed + i];
            stored += 0.5 * ms[i] * r[vs + i] * r[vs + i] + 0.5 * k[i] * r[e + i] * r[e + i];
        }
        (p, stored + self.model().preload_energy(r))
    }

    /// The changes of the quadratic outputs for a change `dr` of the rows
    /// and `df` of the wrench at `(r, f)`: the product rule.
    fn quadratic_change(&self, r: &[f64; N_ROWS], f: &[f64; 6], dr: &[f64; N_ROWS], df: &[f64; 6]) -> ([f64; 3], f64) {
        let [vs, vc, e, ed, _, _] = ROW_OFFSETS;
        let (k, c, _) = self.model().limb_constants();
        let ms = self.model().source_mass();
        let (mut p, mut stored) = ([0.0; 3], 0.0);
        for i in 0..6 {
            let fc = self.model().joint_force_at(i, r);
            let dfc = self.model().joint_force_at(i, dr);
            p[0] += df[i] * r[vs + i] + f[i] * dr[vs + i];
            p[1] += dfc * r[vc + i] + fc * dr[vc + i];
            p[2] += 2.0 * c[i] * r[ed + i] * dr[ed + i];
            stored += ms[i] * r[vs + i] * dr[vs + i] + k[i] * r[e + i] * dr[e + i];
        }
        (p, stored + self.model().preload_energy_change(r, dr))
    }

    /// The accelerations at `z` under `f` changing at `fd`
    /// ([`TimeDomainModel::accelerations`]) into `y`.
    fn accelerations(&self, z: &[f64], f: &[f64; 6], fd: &[f64; 6], y: &mut [f64]) {
        use layout::*;
        let (a_s, a_c) = self.model().accelerations(z, f, fd);
        y[SYS_ACCEL..SYS_ACCEL + 6].copy_from_slice(&a_s);
        y[SYS_JOINT_A..SYS_JOINT_A + 6].copy_from_slice(&a_c);
    }
}

fn six(u: &[f64]) -> [f64; 6] {
    std::array::from_fn(|k| u[k])
}

impl Dynamics for IsolatorDynamics {
    fn n_inputs(&self) -> usize {
        6
    }
    fn n_outputs(&self) -> usize {
        layout::SYS_OUTPUTS
    }
    fn n_cheap_outputs(&self) -> usize {
        layout::SYS_ENERGY
    }
    fn n_states(&self) -> usize {
        self.m() + 3
    }
    fn time(&self) -> f64 {
        self.stepper.time()
    }
    fn set_time(&mut self, t: f64) {
        self.stepper.set_time(t);
    }

    fn outputs(&mut self, u: &[f64], y: &mut [f64], all: bool) {
        use layout::*;
        let u = six(u);
        let n = self.m();
        let t = self.time();
        let (f, rate) = match &self.cont {
            Some(_) => (self.model().total_wrench(&u, t), self.model().excitation_rate(t)),
            None => self.stepper.excitation_now(&u),
        };
        let mut r = [0.0; N_ROWS];
        let acc = match &self.cont {
            Some((z, _)) => {
                self.stepper.model().total_rows(z, &f, &mut r);
                None
            }
            None => {
                // the inputs now; their rate stays what the last step used
                let rate_now = self.stepper.rate();
                self.stepper.set_input_rate(u, rate_now);
                if all {
                    Some(self.stepper.rows_and_accelerations(&f, &rate, &mut r))
                } else {
                    self.stepper.rows_into(&mut r);
                    None
                }
            }
        };
        let fc = self.joint_forces(&r);
        self.fill_linear_with(&r, &fc, y);
        let (p, stored) = self.quadratic(&r, &fc, &f);
        y[SYS_POWER..SYS_POWER + 3].copy_from_slice(&p);
        y[SYS_STORED] = stored;
        if !all {
            y[SYS_ENERGY..SYS_OUTPUTS].fill(f64::NAN);
            return;
        }
        let e = match &self.cont {
            Some((_, e)) => *e,
            None => self.stepper.energies_at(&r),
        };
        y[SYS_ENERGY..SYS_ENERGY + 3].copy_from_slice(&e);
        match acc {
            Some((a_s, a_c)) => {
                y[SYS_ACCEL..SYS_ACCEL + 6].copy_from_slice(&a_s);
                y[SYS_JOINT_A..SYS_JOINT_A + 6].copy_from_slice(&a_c);
            }
            None => {
                self.load_z();
                self.accelerations(&self.scratch[..n], &f, &rate, y);
            }
        }
    }

    /// `ẏ` from `ż = A_z z + B_z f` and `ḟ = u̇ − a Ω sin Ωt`: the linear
    /// outputs' rows `R ż + Ru ḟ`, the quadratic ones by the product rule,
    /// the energies' rates are the powers, the accelerations' rates from
    /// `z̈ = A_z ż + B_z ḟ`, `f̈ = −a Ω² cos Ωt`.
    fn output_rates(&mut self, u: &[f64], du: &[f64], dy: &mut [f64]) {
        use layout::*;
        let n = self.m();
        self.load_z();
        let t = self.time();
        let m = self.model().clone();
        let u = six(u);
        let f = m.total_wrench(&u, t);
        let rate = m.excitation_rate(t);
        let fd: [f64; 6] = std::array::from_fn(|k| du[k] + rate[k]);
        let (z, zd) = self.scratch.split_at_mut(n);
        m.modal_rate(z, &f, zd);
        let (mut r, mut rd) = ([0.0; N_ROWS], [0.0; N_ROWS]);
        m.total_rows(z, &f, &mut r);
        m.total_rows(zd, &fd, &mut rd);
        self.fill_linear(&rd, dy);
        let (p, _) = self.quadratic(&r, &self.joint_forces(&r), &f);
        let (dp, dstored) = self.quadratic_change(&r, &f, &rd, &fd);
        dy[SYS_POWER..SYS_POWER + 3].copy_from_slice(&dp);
        dy[SYS_STORED] = dstored;
        dy[SYS_ENERGY..SYS_ENERGY + 3].copy_from_slice(&p);
        let fdd = m.excitation_acceleration(t);
        self.accelerations(&self.scratch[n..2 * n], &fd, &fdd, dy);
    }

    /// Exact for inputs varying linearly over the step, `u + u̇ τ`
    /// (first-order hold), energies included.
    fn step(&mut self, h: f64, u: &[f64], du: &[f64]) {
        let u = six(u);
        self.flush(u);
        self.stepper.set_input_rate(u, six(du));
        self.stepper.step(h);
    }

    fn states(&mut self, u: &[f64], x: &mut [f64]) {
        let n = self.m();
        match &self.cont {
            Some((z, e)) => {
                x[..n].copy_from_slice(z);
                x[n..n + 3].copy_from_slice(e);
            }
            None => {
                let r = self.stepper.rate();
                self.stepper.set_input_rate(six(u), r);
                self.stepper.total_state(&mut x[..n]);
                let o = self.stepper.outputs();
                x[n..n + 3].copy_from_slice(&[o.energy_in, o.energy_out, o.energy_dissipated]);
            }
        }
    }

    fn set_states(&mut self, _u: &[f64], x: &[f64]) {
        let n = self.m();
        match &mut self.cont {
            Some((z, e)) => {
                z.copy_from_slice(&x[..n]);
                e.copy_from_slice(&x[n..n + 3]);
            }
            None => {
                let mut z = std::mem::take(&mut self.spare);
                z.clear();
                z.extend_from_slice(&x[..n]);
                self.cont = Some((z, [x[n], x[n + 1], x[n + 2]]));
            }
        }
    }

    /// `ż = A_z z + B_z (u + a cos Ωt)`, then the powers as the energies'
    /// rates.
    fn derivatives(&mut self, u: &[f64], dx: &mut [f64]) {
        let n = self.m();
        if self.cont.is_none() {
            self.load_z();
        }
        let m = self.stepper.model();
        let f = m.total_wrench(&six(u), self.stepper.time());
        let z = match &self.cont {
            Some((z, _)) => &z[..],
            None => &self.scratch[..n],
        };
        m.modal_rate(z, &f, &mut dx[..n]);
        let p = m.powers(z, &f);
        dx[n..n + 3].copy_from_slice(&p);
    }

    /// `[T z; energies]`: the modal coordinates depend on the parameters,
    /// the physical state `[q_a; v_a; q_b]` does not.
    fn physical_state(&mut self, u: &[f64]) -> Vec<f64> {
        let n = self.m();
        let mut x = vec![0.0; n + 3];
        self.states(u, &mut x);
        let mut p = self.model().to_physical(&x[..n]);
        p.extend_from_slice(&x[n..]);
        p
    }

    fn set_physical_state(&mut self, u: &[f64], x: &[f64]) {
        let n = self.m();
        let mut z = self.model().from_physical(&x[..n]);
        z.extend_from_slice(&x[n..n + 3]);
        self.set_states(u, &z);
    }

    fn nominals(&self, x: &mut [f64]) {
        let n = self.m();
        x[..n].copy_from_slice(self.model().nominals());
        let e = self.model().steady_power().abs();
        let e = if e > 0.0 && e.is_finite() { e } else { 1e-6 };
        x[n..n + 3].fill(e);
    }

    fn directional(&mut self, u: &[f64], dx: &[f64], du: &[f64], d_rate: &mut [f64], d_y: &mut [f64]) {
        use layout::*;
        let n = self.m();
        self.load_z();
        let m = self.model().clone();
        let f = m.total_wrench(&six(u), self.time());
        let df = six(du);
        let (mut r, mut dr) = ([0.0; N_ROWS], [0.0; N_ROWS]);
        m.total_rows(&self.scratch[..n], &f, &mut r);
        m.total_rows(&dx[..n], &df, &mut dr);
        m.modal_rate(&dx[..n], &df, &mut d_rate[..n]);
        self.fill_linear(&dr, d_y);
        let (dp, dstored) = self.quadratic_change(&r, &f, &dr, &df);
        d_y[SYS_POWER..SYS_POWER + 3].copy_from_slice(&dp);
        d_y[SYS_STORED] = dstored;
        d_y[SYS_ENERGY..SYS_ENERGY + 3].copy_from_slice(&dx[n..n + 3]);
        // the accelerations' change: R_v A_z δz + V_x B δf (ḟ is not a known)
        self.accelerations(&dx[..n], &df, &[0.0; 6], d_y);
        d_rate[n..n + 3].copy_from_slice(&dp);
    }

    fn save(&mut self) -> Saved {
        let u = self.stepper.input();
        self.flush(u);
        Saved::Isolator(Box::new(self.stepper.state().clone()))
    }

    fn restore(&mut self, s: &Saved) -> Result<(), Error> {
        match s {
            Saved::Isolator(st) => {
                self.cont = None;
                self.stepper.set_state(st)
            }
            _ => Err(Error::field("", "the stored state belongs to another kind of model")),
        }
    }

    fn restart(&mut self, t0: f64, u: &[f64], steady: bool) {
        self.cont = None;
        self.stepper = Stepper::new(self.stepper.model().clone(), t0, six(u), steady);
    }

    fn boxed(&self) -> Box<dyn Dynamics> {
        Box::new(self.clone())
    }
}

// ------------------------------------------------------------------- mount

/// The six limbs (docs/fmus.md §1): top- then bottom-joint velocities in
/// (27), forces on the top and bottom joints and the axial forces out
/// (33). States: the six elongations, `ė_i = S_i·(v_B − v_A)`, and with
/// the preload stiffness the limbs' sideways displacements and the
/// source's rotation ([`Mount`]: 21 in all).
#[derive(Clone)]
pub struct MountDynamics {
    /// The limbs and their elongations.
    pub mount: Mount,
    /// Time, s.
    pub t: f64,
}

fn mount_ports(u: &[f64]) -> ([Vector3<f64>; 3], [Vector3<f64>; 6]) {
    (vec3s::<3>(&u[..9]), vec3s::<6>(&u[9..27]))
}

fn put_mount(f: &crate::components::MountForces, y: &mut [f64]) {
    put3(y, layout::MOUNT_TOP_F, &f.top);
    put3(y, layout::MOUNT_BOTTOM_F, &f.bottom);
    y[layout::MOUNT_AXIAL..layout::MOUNT_AXIAL + 6].copy_from_slice(&f.axial);
}

impl Dynamics for MountDynamics {
    fn n_inputs(&self) -> usize {
        27
    }
    fn n_outputs(&self) -> usize {
        layout::MOUNT_OUTPUTS
    }
    fn n_states(&self) -> usize {
        self.mount.n_states()
    }
    fn time(&self) -> f64 {
        self.t
    }
    fn set_time(&mut self, t: f64) {
        self.t = t;
    }
    fn outputs(&mut self, u: &[f64], y: &mut [f64], _all: bool) {
        let (top, bottom) = mount_ports(u);
        put_mount(&self.mount.forces(&top, &bottom), y);
    }
    fn output_rates(&mut self, u: &[f64], du: &[f64], dy: &mut [f64]) {
        let ((top, bottom), (tr, br)) = (mount_ports(u), mount_ports(du));
        put_mount(&self.mount.force_rates(&top, &bottom, &tr, &br), dy);
    }
    fn step(&mut self, h: f64, u: &[f64], du: &[f64]) {
        let ((top, bottom), (tr, br)) = (mount_ports(u), mount_ports(du));
        self.mount.step_ramp(h, &top, &bottom, &tr, &br);
        self.t += h;
    }
    fn states(&mut self, _u: &[f64], x: &mut [f64]) {
        let n = self.mount.n_states();
        x[..n].copy_from_slice(self.mount.state());
    }
    fn set_states(&mut self, _u: &[f64], x: &[f64]) {
        self.mount.set_state(x);
    }
    fn derivatives(&mut self, u: &[f64], dx: &mut [f64]) {
        let (top, bottom) = mount_ports(u);
        self.mount.rates(&top, &bottom, dx);
    }
    fn nominals(&self, x: &mut [f64]) {
        self.mount.nominals(x);
    }
    fn directional(&mut self, _u: &[f64], dx: &[f64], du: &[f64], d_rate: &mut [f64], d_y: &mut [f64]) {
        let (top, bottom) = mount_ports(du);
        self.mount.rates(&top, &bottom, d_rate);
        put_mount(&self.mount.forces_of(dx, &top, &bottom), d_y);
    }
    fn save(&mut self) -> Saved {
        Saved::Component {
            t: self.t,
            x: self.mount.state().to_vec(),
        }
    }
    fn restore(&mut self, s: &Saved) -> Result<(), Error> {
        let n = self.mount.n_states();
        match s {
            Saved::Component { t, x } if x.len() == n => {
                self.mount.set_state(x);
                self.t = *t;
                Ok(())
            }
            Saved::Component { x, .. } => Err(wrong_state(x.len(), n)),
            _ => Err(Error::field("", "the stored state belongs to another kind of model")),
        }
    }
    fn restart(&mut self, t0: f64, _u: &[f64], _steady: bool) {
        self.mount.set_state(&[0.0; crate::components::MOUNT_MAX_STATES]);
        self.t = t0;
    }
    fn boxed(&self) -> Box<dyn Dynamics> {
        Box::new(self.clone())
    }
}

// ------------------------------------------------------------------ source

/// The rigid source (docs/fmus.md §1): top-joint forces (9) and a wrench at
/// c (6) in; top-joint velocities (9) and the twist (6) out. States: the
/// twist, `M ṫ = g(u) + a cos Ωt`.
#[derive(Clone)]
pub struct SourceDynamics(pub RigidSource);

fn source_ports(u: &[f64]) -> ([Vector3<f64>; 3], [f64; 6]) {
    (vec3s::<3>(&u[..9]), std::array::from_fn(|k| u[9 + k]))
}

fn put_source(joints: &[Vector3<f64>; 3], twist: &[f64; 6], y: &mut [f64]) {
    put3(y, layout::SOURCE_TOP_V, joints);
    y[layout::SOURCE_TWIST..layout::SOURCE_TWIST + 6].copy_from_slice(twist);
}

impl Dynamics for SourceDynamics {
    fn n_inputs(&self) -> usize {
        15
    }
    fn n_outputs(&self) -> usize {
        layout::SOURCE_OUTPUTS
    }
    fn n_states(&self) -> usize {
        6
    }
    fn time(&self) -> f64 {
        self.0.time
    }
    fn set_time(&mut self, t: f64) {
        self.0.time = t;
    }
    fn outputs(&mut self, _u: &[f64], y: &mut [f64], _all: bool) {
        put_source(&self.0.joint_velocities(), &self.0.twist, y);
    }
    fn output_rates(&mut self, u: &[f64], _du: &[f64], dy: &mut [f64]) {
        let (forces, wrench) = source_ports(u);
        let (rate, joints) = self.0.accelerations(&forces, &wrench);
        put_source(&joints, &rate, dy);
    }
    fn step(&mut self, h: f64, u: &[f64], du: &[f64]) {
        let ((f, w), (fr, wr)) = (source_ports(u), source_ports(du));
        self.0.step_ramp(h, &f, &w, &fr, &wr);
    }
    fn states(&mut self, _u: &[f64], x: &mut [f64]) {
        x[..6].copy_from_slice(&self.0.twist);
    }
    fn set_states(&mut self, _u: &[f64], x: &[f64]) {
        self.0.twist.copy_from_slice(&x[..6]);
    }
    fn derivatives(&mut self, u: &[f64], dx: &mut [f64]) {
        let (forces, wrench) = source_ports(u);
        dx[..6].copy_from_slice(&self.0.accelerations(&forces, &wrench).0);
    }
    /// The velocity amplitude 1 N (1 N·m) gives at the excitation
    /// frequency, `1/(m_k Ω)`.
    fn nominals(&self, x: &mut [f64]) {
        let m = self.0.mass();
        for k in 0..6 {
            x[k] = 1.0 / (m[k] * self.0.omega());
        }
    }
    fn directional(&mut self, _u: &[f64], dx: &[f64], du: &[f64], d_rate: &mut [f64], d_y: &mut [f64]) {
        let (forces, wrench) = source_ports(du);
        d_rate[..6].copy_from_slice(&self.0.forced_acceleration(&forces, &wrench));
        let twist = six(dx);
        put_source(&self.0.joint_velocities_of(&twist), &twist, d_y);
    }
    fn save(&mut self) -> Saved {
        Saved::Component {
            t: self.0.time,
            x: self.0.twist.to_vec(),
        }
    }
    fn restore(&mut self, s: &Saved) -> Result<(), Error> {
        match s {
            Saved::Component { t, x } if x.len() == 6 => {
                self.0.twist.copy_from_slice(x);
                self.0.time = *t;
                Ok(())
            }
            Saved::Component { x, .. } => Err(wrong_state(x.len(), 6)),
            _ => Err(Error::field("", "the stored state belongs to another kind of model")),
        }
    }
    fn restart(&mut self, t0: f64, _u: &[f64], _steady: bool) {
        self.0.twist = [0.0; 6];
        self.0.time = t0;
    }
    fn boxed(&self) -> Box<dyn Dynamics> {
        Box::new(self.clone())
    }
}

// -------------------------------------------------------------- foundation

/// The foundation alone (docs/fmus.md §1): bottom-joint forces in (18; the
/// plate takes only the transverse ones), bottom-joint velocities out (18;
/// the plate's in-plane ones zero). States: the total modal coordinates.
#[derive(Clone)]
pub struct FoundationDynamics {
    foundation: Box<FoundationComponent>,
    t: f64,
    /// Model-exchange representation `z`, authoritative while set.
    cont: Option<Vec<f64>>,
    scratch: Vec<f64>,
}

fn put_joints(v: &[Vector3<f64>; 6], y: &mut [f64]) {
    put3(y, 0, v);
}

impl FoundationDynamics {
    /// The foundation of `model`, at rest at `t0`.
    pub fn new(model: &Model, t0: f64) -> Result<Self, Error> {
        let foundation = FoundationComponent::new(model)?;
        let n = foundation.n_states();
        Ok(FoundationDynamics {
            foundation: Box::new(foundation),
            t: t0,
            cont: None,
            scratch: vec![0.0; 2 * n],
        })
    }

    /// The component it runs.
    pub fn component(&self) -> &FoundationComponent {
        &self.foundation
    }

    fn flush(&mut self, u: &[f64]) {
        if let Some(z) = self.cont.take() {
            let f = self.foundation.acting(u);
            self.foundation.load_total_state(&z, &f);
        }
    }

    fn load_z(&mut self) {
        let n = self.foundation.n_states();
        match &self.cont {
            Some(z) => self.scratch[..n].copy_from_slice(z),
            None => self.foundation.total_state(&mut self.scratch[..n]),
        }
    }
}

impl Dynamics for FoundationDynamics {
    fn n_inputs(&self) -> usize {
        18
    }
    fn n_outputs(&self) -> usize {
        layout::FOUNDATION_OUTPUTS
    }
    fn n_states(&self) -> usize {
        self.foundation.n_states()
    }
    fn time(&self) -> f64 {
        self.t
    }
    fn set_time(&mut self, t: f64) {
        self.t = t;
    }
    fn outputs(&mut self, _u: &[f64], y: &mut [f64], _all: bool) {
        let v = match &self.cont {
            Some(z) => self.foundation.velocities_of(z),
            None => self.foundation.joint_velocities(),
        };
        put_joints(&v, y);
    }
    fn output_rates(&mut self, u: &[f64], _du: &[f64], dy: &mut [f64]) {
        let a = match &self.cont {
            Some(z) => {
                let n = z.len();
                let (_, zd) = self.scratch.split_at_mut(n);
                self.foundation.modal_rate(z, &self.foundation.acting(u), zd);
                self.foundation.velocities_of(zd)
            }
            None => self.foundation.joint_accelerations(&vec3s::<6>(u)),
        };
        put_joints(&a, dy);
    }
    fn step(&mut self, h: f64, u: &[f64], du: &[f64]) {
        self.flush(u);
        self.foundation.step_ramp(h, &vec3s::<6>(u), &vec3s::<6>(du));
        self.t += h;
    }
    fn states(&mut self, _u: &[f64], x: &mut [f64]) {
        let n = self.foundation.n_states();
        self.load_z();
        x[..n].copy_from_slice(&self.scratch[..n]);
    }
    fn set_states(&mut self, _u: &[f64], x: &[f64]) {
        let n = self.foundation.n_states();
        match &mut self.cont {
            Some(z) => z.copy_from_slice(&x[..n]),
            None => self.cont = Some(x[..n].to_vec()),
        }
    }
    fn derivatives(&mut self, u: &[f64], dx: &mut [f64]) {
        let n = self.foundation.n_states();
        self.load_z();
        let f = self.foundation.acting(u);
        self.foundation.modal_rate(&self.scratch[..n], &f, &mut dx[..n]);
    }
    fn nominals(&self, x: &mut [f64]) {
        let n = self.foundation.n_states();
        x[..n].copy_from_slice(&self.foundation.nominals());
    }
    fn directional(&mut self, _u: &[f64], dx: &[f64], du: &[f64], d_rate: &mut [f64], d_y: &mut [f64]) {
        let n = self.foundation.n_states();
        let f = self.foundation.acting(du);
        self.foundation.modal_rate(&dx[..n], &f, &mut d_rate[..n]);
        put_joints(&self.foundation.velocities_of(&dx[..n]), d_y);
    }
    fn save(&mut self) -> Saved {
        if let Some(z) = self.cont.take() {
            let held = self.foundation.held();
            self.foundation.load_total_state(&z, &held);
        }
        let (mut x, held, rate) = self.foundation.state();
        x.extend_from_slice(&held);
        x.extend_from_slice(&rate);
        Saved::Component { t: self.t, x }
    }
    fn restore(&mut self, s: &Saved) -> Result<(), Error> {
        let n = self.foundation.n_states();
        let k = self.foundation.n_acting();
        match s {
            Saved::Component { t, x } if x.len() == n + 2 * k => {
                self.foundation.set_state(&x[..n], &x[n..n + k], &x[n + k..])?;
                self.cont = None;
                self.t = *t;
                Ok(())
            }
            Saved::Component { x, .. } => Err(wrong_state(x.len(), n + 2 * k)),
            _ => Err(Error::field("", "the stored state belongs to another kind of model")),
        }
    }
    fn restart(&mut self, t0: f64, _u: &[f64], _steady: bool) {
        let n = self.foundation.n_states();
        let k = self.foundation.n_acting();
        self.foundation
            .set_state(&vec![0.0; n], &vec![0.0; k], &vec![0.0; k])
            .expect("a state of the foundation's own size");
        self.cont = None;
        self.t = t0;
    }
    fn boxed(&self) -> Box<dyn Dynamics> {
        Box::new(self.clone())
    }
}
