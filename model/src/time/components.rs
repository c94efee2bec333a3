//! The isolator split into the three components a system simulator would
//! connect (docs/fmus.md §1): the mount (six limbs), the rigid source, and the
//! plate foundation. Each one is integrated exactly for held inputs, and its
//! causality is chosen so that connecting them makes no algebraic loop:
//!
//! * [`RigidSource`]: forces at the three top joints in, their velocities
//!   out (no feedthrough: velocity is a state);
//! * [`Mount`]: top- and bottom-joint velocities in, the forces the limbs
//!   exert there out (the dampers feed velocity straight through to force);
//! * [`FoundationComponent`]: forces at the six bottom joints in, their
//!   velocities out (no feedthrough with joint masses): the plate or a
//!   modal foundation.
//!
//! Linear about the static equilibrium, small motion, like docs/model.md §5:
//! the limbs' lines S_i stay fixed. With the preload's geometric stiffness
//! (docs/model.md §3.1) the mount carries all of it — the static forces
//! turning with the limbs and the second-order rotation of the source's
//! lever arms — so source and plate are the same with it or without.

#![allow(non_snake_case)]

use crate::error::Error;
use crate::modal::{Block, advance, block_exponentials, block_solve};
use crate::portable;
use crate::statespace::{PlateMatrices, modal_joint_matrices, plate_matrices};
use crate::system::{Foundation, LimbModel, Model};
use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, SVector, Vector3};

/// The six limbs as a two-port between the top joints B1–B3 and the bottom
/// joints A1–A6 (spherical joints: 3-D velocities in, 3-D forces out).
///
/// States: the six elongations `e_i` (m); with the preload's geometric
/// stiffness (docs/model.md §3.1) also each limb's two sideways relative
/// displacements `a_i = P_i·δd_i`, `b_i = Q_i·δd_i` (m; P_i, Q_i unit
/// vectors across S_i, `δd_i` the displacement of its top end relative to
/// its bottom end) and the source's rotation θ recovered from the top
/// joints' displacements (rad): 6 or [`MOUNT_MAX_STATES`] in all, each the
/// integral of a linear function of the joint velocities.
#[derive(Debug, Clone)]
pub struct Mount {
    s: [Vector3<f64>; 6],
    top_joint: [usize; 6],
    k: [f64; 6],
    c: [f64; 6],
    /// The state: `[e; a₁, b₁, …, a₆, b₆; θ]`, the first `n` in use.
    x: [f64; MOUNT_MAX_STATES],
    n: usize,
    preload: Option<MountPreload>,
}

/// The states of a mount with the preload stiffness: 6 elongations, 12
/// sideways displacements, the source's rotation (3).
pub const MOUNT_MAX_STATES: usize = 21;

/// What the preload adds to the mount (docs/model.md §3.1, "In the
/// components").
#[derive(Debug, Clone)]
struct MountPreload {
    /// `[P_i, Q_i]`: an orthonormal pair across S_i.
    across: [[Vector3<f64>; 2]; 6],
    /// `f⁰_i / L_i`, the sideways stiffness of the loaded limb, N/m.
    sideways: [f64; 6],
    /// `R` (3 × 9): the source's rotation from the top joints'
    /// displacements `[x_B1; x_B2; x_B3]`, the rotation rows of the
    /// left inverse `(GᵀG)⁻¹Gᵀ` of the rigid-body map `G: (u, θ) ↦ u + θ × r_j`.
    recover: SMatrix<f64, 3, 9>,
    /// `−Rᵀ K_θθ` (9 × 3): top-joint forces with no resultant and the
    /// moment `−K_θθ θ` about c.
    top_force: SMatrix<f64, 9, 3>,
}

/// What the mount puts out for given joint velocities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MountForces {
    /// Forces the mount exerts on the top joints, N.
    pub top: [Vector3<f64>; 3],
    /// Forces the mount exerts on the bottom joints, N.
    pub bottom: [Vector3<f64>; 6],
    /// Axial forces, tension positive, N.
    pub axial: [f64; 6],
}

/// An orthonormal pair across the unit vector `s`.
fn across(s: &Vector3<f64>) -> [Vector3<f64>; 2] {
    let a = s.abs();
    let e = if a.x <= a.y && a.x <= a.z {
        Vector3::x()
    } else if a.y <= a.z {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let p = s.cross(&e).normalize();
    [p, s.cross(&p)]
}

impl MountPreload {
    fn new(model: &Model) -> Result<Self, Error> {
        let g = &model.geometry;
        let c = model.source.centre;
        let mut rigid = SMatrix::<f64, 9, 6>::zeros();
        for j in 0..3 {
            let r = g.top[j] - c;
            rigid.fixed_view_mut::<3, 3>(3 * j, 0).copy_from(&Matrix3::identity());
            // θ × r = −[r]× θ
            rigid
                .fixed_view_mut::<3, 3>(3 * j, 3)
                .copy_from(&(-crate::preload::cross_matrix(&r)));
        }
        let normal = (rigid.transpose() * rigid).try_inverse().ok_or_else(|| {
            Error::field(
                "joints.top",
                "the three top joints lie on a line: the source's rotation about it is not defined by them",
            )
        })?;
        let left = normal * rigid.transpose();
        let recover: SMatrix<f64, 3, 9> = left.fixed_view::<3, 9>(3, 0).into_owned();
        let k_rot = crate::preload::rotation_stiffness(g, &c, &model.static_axial_force);
        Ok(MountPreload {
            across: std::array::from_fn(|i| across(&g.S[i])),
            sideways: std::array::from_fn(|i| model.static_axial_force[i] / g.length[i]),
            recover,
            top_force: -(recover.transpose() * k_rot),
        })
    }
}

impl Mount {
    /// The limbs of `model` (massless spring-dampers only), with the
    /// preload's geometric stiffness if the model has it.
    pub fn new(model: &Model) -> Result<Self, Error> {
        for (i, l) in model.limbs.iter().enumerate() {
            if let LimbModel::Rod { .. } = l.model {
                return Err(Error::field(
                    format!("limbs.mass[{i}]"),
                    "the mount component needs massless limbs",
                ));
            }
        }
        let preload = match model.preload {
            Some(_) => Some(MountPreload::new(model)?),
            None => None,
        };
        Ok(Mount {
            s: model.geometry.S,
            top_joint: model.geometry.top_joint,
            k: std::array::from_fn(|i| model.limbs[i].stiffness),
            c: std::array::from_fn(|i| model.limbs[i].damping),
            x: [0.0; MOUNT_MAX_STATES],
            n: if preload.is_some() { MOUNT_MAX_STATES } else { 6 },
            preload,
        })
    }

    /// Number of states: 6, or [`MOUNT_MAX_STATES`] with the preload.
    pub fn n_states(&self) -> usize {
        self.n
    }

    /// The state (`n_states` values, see [`Mount`]).
    pub fn state(&self) -> &[f64] {
        &self.x[..self.n]
    }

    /// Sets the state; `x` has `n_states` values.
    pub fn set_state(&mut self, x: &[f64]) {
        self.x[..self.n].copy_from_slice(&x[..self.n]);
    }

    /// Limb elongations from the static equilibrium, m.
    pub fn elongation(&self) -> [f64; 6] {
        std::array::from_fn(|i| self.x[i])
    }

    /// Elongation rates `ė_i = S_i·(v_B,j(i) − v_A,i)`.
    pub fn elongation_rates(&self, top: &[Vector3<f64>; 3], bottom: &[Vector3<f64>; 6]) -> [f64; 6] {
        std::array::from_fn(|i| self.s[i].dot(&(top[self.top_joint[i]] - bottom[i])))
    }

    /// The state's rates for the given joint velocities (`n_states`
    /// values): `ė_i = S_i·Δv_i`, `ȧ_i = P_i·Δv_i`, `ḃ_i = Q_i·Δv_i`
    /// (`Δv_i = v_B,j(i) − v_A,i`), `θ̇ = R [v_B1; v_B2; v_B3]`.
    pub fn rates(&self, top: &[Vector3<f64>; 3], bottom: &[Vector3<f64>; 6], out: &mut [f64]) {
        for i in 0..6 {
            let dv = top[self.top_joint[i]] - bottom[i];
            out[i] = self.s[i].dot(&dv);
            if let Some(p) = &self.preload {
                out[6 + 2 * i] = p.across[i][0].dot(&dv);
                out[7 + 2 * i] = p.across[i][1].dot(&dv);
            }
        }
        if let Some(p) = &self.preload {
            let vb = SVector::<f64, 9>::from_fn(|r, _| top[r / 3][r % 3]);
            let w = p.recover * vb;
            out[18..21].copy_from_slice(w.as_slice());
        }
    }

    /// The mount's law for a state `x` (`n_states` values) and joint
    /// velocities: axial forces `f_i = k_i e_i + c_i ė_i`, pulling the top
    /// joint with −f S and the bottom joint with +f S (docs/model.md §1);
    /// with the preload, the turned static force `(f⁰_i/L_i)(a_i P_i + b_i
    /// Q_i)` on the bottom joint and its opposite on the top joint, and the
    /// top-joint forces `−Rᵀ K_θθ θ` (docs/model.md §3.1). Linear in
    /// `(x, v)`.
    pub fn forces_of(&self, x: &[f64], top: &[Vector3<f64>; 3], bottom: &[Vector3<f64>; 6]) -> MountForces {
        let edot = self.elongation_rates(top, bottom);
        let mut out = MountForces {
            top: [Vector3::zeros(); 3],
            bottom: [Vector3::zeros(); 6],
            axial: [0.0; 6],
        };
        for i in 0..6 {
            let f = self.k[i] * x[i] + self.c[i] * edot[i];
            out.axial[i] = f;
            let mut on_bottom = self.s[i] * f;
            if let Some(p) = &self.preload {
                on_bottom += (p.across[i][0] * x[6 + 2 * i] + p.across[i][1] * x[7 + 2 * i]) * p.sideways[i];
            }
            out.top[self.top_joint[i]] -= on_bottom;
            out.bottom[i] += on_bottom;
        }
        if let Some(p) = &self.preload {
            let f = p.top_force * Vector3::new(x[18], x[19], x[20]);
            for j in 0..3 {
                out.top[j] += Vector3::new(f[3 * j], f[3 * j + 1], f[3 * j + 2]);
            }
        }
        out
    }

    /// Forces for the current state and the given velocities
    /// ([`Mount::forces_of`]).
    pub fn forces(&self, top: &[Vector3<f64>; 3], bottom: &[Vector3<f64>; 6]) -> MountForces {
        self.forces_of(&self.x, top, bottom)
    }

    /// Advances by `h` under held velocities: `x ← x + h ẋ`, exact.
    pub fn step(&mut self, h: f64, top: &[Vector3<f64>; 3], bottom: &[Vector3<f64>; 6]) {
        let zero3 = [Vector3::zeros(); 3];
        let zero6 = [Vector3::zeros(); 6];
        self.step_ramp(h, top, bottom, &zero3, &zero6);
    }

    /// Advances by `h` under velocities that vary linearly over the step,
    /// `v(τ) = v + v̇ τ` (first-order hold, from the master's input
    /// derivatives): `x ← x + h ẋ + ½ h² ẍ`, exact (the rates are linear in
    /// the velocities).
    pub fn step_ramp(
        &mut self,
        h: f64,
        top: &[Vector3<f64>; 3],
        bottom: &[Vector3<f64>; 6],
        top_rate: &[Vector3<f64>; 3],
        bottom_rate: &[Vector3<f64>; 6],
    ) {
        let (mut xdot, mut xddot) = ([0.0; MOUNT_MAX_STATES], [0.0; MOUNT_MAX_STATES]);
        self.rates(top, bottom, &mut xdot);
        self.rates(top_rate, bottom_rate, &mut xddot);
        for r in 0..self.n {
            self.x[r] += h * xdot[r] + 0.5 * h * h * xddot[r];
        }
    }

    /// Time derivatives of [`Mount::forces`] for velocities changing at
    /// `top_rate`, `bottom_rate`: the law at `(ẋ, v̇)`, being linear.
    pub fn force_rates(
        &self,
        top: &[Vector3<f64>; 3],
        bottom: &[Vector3<f64>; 6],
        top_rate: &[Vector3<f64>; 3],
        bottom_rate: &[Vector3<f64>; 6],
    ) -> MountForces {
        let mut xdot = [0.0; MOUNT_MAX_STATES];
        self.rates(top, bottom, &mut xdot);
        self.forces_of(&xdot, top_rate, bottom_rate)
    }

    /// A scale of each state: the static elongation under 1 N, `1/k_i`,
    /// for the elongations and sideways displacements; that over the
    /// largest top-joint arm for the rotation.
    pub fn nominals(&self, out: &mut [f64]) {
        for i in 0..6 {
            out[i] = 1.0 / self.k[i];
        }
        if let Some(p) = &self.preload {
            for i in 0..6 {
                out[6 + 2 * i] = 1.0 / self.k[i];
                out[7 + 2 * i] = 1.0 / self.k[i];
            }
            // ‖R‖ is about one over the arm
            let scale = p.recover.amax() / self.k.iter().fold(f64::INFINITY, |m, &k| m.min(k));
            out[18..21].fill(if scale > 0.0 && scale.is_finite() { scale } else { 1.0 });
        }
    }

    /// Limb stiffness k_i, N/m.
    pub fn stiffness(&self, i: usize) -> f64 {
        self.k[i]
    }

    /// Limb damping c_i, N·s/m.
    pub fn damping(&self, i: usize) -> f64 {
        self.c[i]
    }

    /// Unit vector S_i of limb i (from A_i towards B_j).
    pub fn direction(&self, i: usize) -> Vector3<f64> {
        self.s[i]
    }

    /// Top joint (0-based) of limb i.
    pub fn top_joint(&self, i: usize) -> usize {
        self.top_joint[i]
    }
}

/// The rigid source: a free rigid body at its centre of mass c, driven by
/// forces at the three top joints and a wrench at c (held over a step) plus
/// an internal cosine wrench (exact).
#[derive(Debug, Clone)]
pub struct RigidSource {
    mass: [f64; 6],
    arm: [Vector3<f64>; 3],
    omega: f64,
    /// `Ω / 2π`, Hz.
    hz: f64,
    amplitude: [f64; 6],
    /// Twist at c `[vx, vy, vz, ωx, ωy, ωz]` (the state).
    pub twist: [f64; 6],
    /// Time, s.
    pub time: f64,
}

impl RigidSource {
    /// The source of `model`, with an internal excitation `amplitude·cos(2π f t)`.
    pub fn new(model: &Model, frequency_hz: f64, amplitude: [f64; 6]) -> Result<Self, Error> {
        let omega = Model::omega(frequency_hz)?;
        let c = model.source.centre;
        Ok(RigidSource {
            mass: std::array::from_fn(|k| model.source.M[(k, k)]),
            arm: std::array::from_fn(|j| model.config.top[j] - c),
            omega,
            hz: frequency_hz,
            amplitude,
            twist: [0.0; 6],
            time: 0.0,
        })
    }

    /// Velocities of the three top joints, `v + ω × (B_j − c)`.
    pub fn joint_velocities(&self) -> [Vector3<f64>; 3] {
        let v = Vector3::new(self.twist[0], self.twist[1], self.twist[2]);
        let w = Vector3::new(self.twist[3], self.twist[4], self.twist[5]);
        std::array::from_fn(|j| v + w.cross(&self.arm[j]))
    }

    /// Advances by `h`: forces `joint_forces` on the top joints and `wrench`
    /// at c held, the internal cosine integrated exactly.
    pub fn step(&mut self, h: f64, joint_forces: &[Vector3<f64>; 3], wrench: &[f64; 6]) {
        self.step_ramp(h, joint_forces, wrench, &[Vector3::zeros(); 3], &[0.0; 6]);
    }

    /// The wrench at c of forces at the top joints plus a wrench at c.
    fn resultant(&self, joint_forces: &[Vector3<f64>; 3], wrench: &[f64; 6]) -> [f64; 6] {
        let mut g = *wrench;
        for j in 0..3 {
            let m = self.arm[j].cross(&joint_forces[j]);
            for a in 0..3 {
                g[a] += joint_forces[j][a];
                g[3 + a] += m[a];
            }
        }
        g
    }

    /// Advances by `h` under forces and wrench varying linearly over the
    /// step, `F(τ) = F + Ḟ τ` (first-order hold), exactly:
    /// `M Δt = h g + ½ h² ġ + a (sin ω t₁ − sin ω t₀)/ω` (Newton–Euler
    /// about c, linearised: no gyroscopic term at rest).
    pub fn step_ramp(
        &mut self,
        h: f64,
        joint_forces: &[Vector3<f64>; 3],
        wrench: &[f64; 6],
        joint_force_rates: &[Vector3<f64>; 3],
        wrench_rate: &[f64; 6],
    ) {
        let g = self.resultant(joint_forces, wrench);
        let gdot = self.resultant(joint_force_rates, wrench_rate);
        let (t0, t1) = (self.time, self.time + h);
        let cos_integral =
            (portable::sin(portable::phase(self.hz, t1)) - portable::sin(portable::phase(self.hz, t0))) / self.omega;
        for k in 0..6 {
            self.twist[k] += (h * g[k] + 0.5 * h * h * gdot[k] + self.amplitude[k] * cos_integral) / self.mass[k];
        }
        self.time = t1;
    }

    /// Accelerations at the current time under the forces and wrench
    /// acting now (plus the internal cosine): the twist rate
    /// `M⁻¹ (g + a cos ωt)` and the top joints' `a + α × (B_j − c)`.
    pub fn accelerations(&self, joint_forces: &[Vector3<f64>; 3], wrench: &[f64; 6]) -> ([f64; 6], [Vector3<f64>; 3]) {
        let g = self.resultant(joint_forces, wrench);
        let c = portable::cos(portable::phase(self.hz, self.time));
        let rate: [f64; 6] = std::array::from_fn(|k| (g[k] + self.amplitude[k] * c) / self.mass[k]);
        let a = Vector3::new(rate[0], rate[1], rate[2]);
        let alpha = Vector3::new(rate[3], rate[4], rate[5]);
        (rate, std::array::from_fn(|j| a + alpha.cross(&self.arm[j])))
    }

    /// The twist rate the forces and wrench alone cause, `M⁻¹ g` (no
    /// internal excitation): the source's input Jacobian applied to them.
    pub fn forced_acceleration(&self, joint_forces: &[Vector3<f64>; 3], wrench: &[f64; 6]) -> [f64; 6] {
        let g = self.resultant(joint_forces, wrench);
        std::array::from_fn(|k| g[k] / self.mass[k])
    }

    /// Velocities of the three top joints for a given twist at c.
    pub fn joint_velocities_of(&self, twist: &[f64; 6]) -> [Vector3<f64>; 3] {
        let v = Vector3::new(twist[0], twist[1], twist[2]);
        let w = Vector3::new(twist[3], twist[4], twist[5]);
        std::array::from_fn(|j| v + w.cross(&self.arm[j]))
    }

    /// The internal excitation's angular frequency Ω, rad/s.
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// The diagonal of the source's mass matrix at c `[m, m, m, Jx, Jy, Jz]`.
    pub fn mass(&self) -> [f64; 6] {
        self.mass
    }
}

/// A foundation as a component, seen at the six bottom joints: 3-D forces
/// in, 3-D velocities out, integrated exactly under held (or ramped)
/// forces in real modal form. Two kinds:
///
/// * the clamped plate with its joint masses and residual flexibility: only
///   the transverse components act (the in-plane ones go into the rigid
///   in-plane support) and the in-plane velocities are zero;
/// * a modal foundation (docs/foundations.md): all three directions, the
///   18 × N shapes Φ at the joints, `M q̈ + C q̇ + K q = Bq F`, `v = Wq q̇`.
///   Without a residual compliance `q = η`, the joint masses collapsing onto
///   the modes, `M = I + Φᵀ M₁₈ Φ`, `Bq = Φᵀ`, `Wq = Φ`; with one (and a mass
///   at every joint: a massless joint on the residual spring would make the
///   velocity follow the force's rate) `q = [η; x_A]`, the joints' 18
///   displacements DOFs of their own on the residual stiffness `R⁻¹`.
#[derive(Debug, Clone)]
pub struct FoundationComponent {
    /// Directions per joint that act: 1 (the plate: z) or 3 (x, y, z).
    dirs: usize,
    blocks: Vec<Block>,
    /// `A_z⁻¹ B_z`.
    ainvb: DMatrix<f64>,
    /// `A_z⁻² B_z`.
    a2b: DMatrix<f64>,
    /// `B_z` (modal input matrix of the acting joint forces).
    bz: DMatrix<f64>,
    /// Joint velocity rows over the modal state (6·dirs × n).
    cz: DMatrix<f64>,
    /// `C_z A_z⁻² B_z` (6·dirs square).
    cz_a2b: DMatrix<f64>,
    /// `C_z B_z` (6·dirs square): how a force accelerates the joints at once.
    cz_b: DMatrix<f64>,
    /// The state shifted by the particular solution of the current input
    /// ramp, `w = z + A⁻¹B u(t) + A⁻²B u̇`, which obeys `ẇ = A w`.
    w: DVector<f64>,
    /// The acting joint forces at the current time (first `6·dirs`), N.
    held: [f64; 18],
    /// Their rate over the last step, N/s.
    held_rate: [f64; 18],
    cache: Option<(f64, Vec<[f64; 4]>)>,
}

impl FoundationComponent {
    /// The foundation of `model`: a clamped plate whose joints all carry
    /// mass (or with no residual flexibility), or a modal foundation
    /// without a residual compliance or with a mass at every joint. A
    /// rigid or tabulated foundation has no component.
    pub fn new(model: &Model) -> Result<Self, Error> {
        Self::available(model)?;
        let jm = model.joint_mass;
        let (dirs, PlateMatrices { modes, M, K, C, Bq, Wq }) = match &model.foundation {
            Foundation::Plate(p) => (1, plate_matrices(p, &jm)?),
            Foundation::Modal(m) => (3, modal_joint_matrices(m, &jm)?),
            _ => return Err(Error::field("foundation.kind", "no foundation component of this kind")),
        };
        let nq = M.nrows();
        let ni = 6 * dirs;
        let minv = crate::statespace::mass_solver(&M).ok_or_else(|| {
            Error::field(
                "foundation.joint_masses",
                "the foundation's mass matrix is not positive definite",
            )
        })?;
        let n = 2 * nq;
        let mut A = DMatrix::<f64>::zeros(n, n);
        A.view_mut((0, nq), (nq, nq)).copy_from(&DMatrix::identity(nq, nq));
        A.view_mut((nq, 0), (nq, nq)).copy_from(&(-minv(K.clone())));
        A.view_mut((nq, nq), (nq, nq)).copy_from(&(-minv(C)));
        let mut B = DMatrix::<f64>::zeros(n, ni);
        B.view_mut((nq, 0), (nq, ni)).copy_from(&minv(Bq));
        let mut Cy = DMatrix::<f64>::zeros(ni, n);
        Cy.view_mut((0, nq), (ni, nq)).copy_from(&Wq);
        // the modes are uncoupled oscillators but for the joints (docs/model.md §5)
        let oscillators: Vec<crate::structured::Oscillator> = modes
            .iter()
            .enumerate()
            .map(|(m, &(k, c))| crate::structured::Oscillator {
                pos: m,
                vel: nq + m,
                k,
                c,
            })
            .collect();
        let (blocks, Tm, tinv) = crate::structured::modal_form(&A, &oscillators, Some((&M, &K)))?;
        let bz = &tinv * &B;
        let ainvb = block_solve(&blocks, &bz)?;
        let a2b = block_solve(&blocks, &ainvb)?;
        let cz = &Cy * &Tm;
        let cz_a2b = &cz * &a2b;
        let cz_b = &cz * &bz;
        Ok(FoundationComponent {
            dirs,
            blocks,
            ainvb,
            a2b,
            bz,
            cz,
            cz_a2b,
            cz_b,
            w: DVector::zeros(n),
            held: [0.0; 18],
            held_rate: [0.0; 18],
            cache: None,
        })
    }

    /// Whether `model`'s foundation has a component, without assembling
    /// it: an error naming the field otherwise — a rigid or tabulated
    /// foundation, a residual (the plate's residual flexibility, a modal
    /// foundation's residual compliance that is not round-off) with a
    /// massless joint (its velocity would follow the force's rate: not a
    /// state), a modal residual that is not positive definite.
    pub fn available(model: &Model) -> Result<(), Error> {
        let residual = match &model.foundation {
            Foundation::Plate(p) => p.config.residual_flexibility,
            Foundation::Modal(m) => m.residual_stiffness()?.is_some(),
            _ => {
                return Err(Error::field(
                    "foundation.kind",
                    "a foundation component needs kind = \"clamped-plate\" or \"modal\"",
                ));
            }
        };
        if residual && let Some(i) = model.joint_mass.iter().position(|&m| m <= 0.0) {
            return Err(Error::field(
                format!("foundation.joint_masses[{i}]"),
                "the foundation component alone needs a mass at every joint with a residual flexibility (a \
                 massless joint on the residual spring moves with the force's rate: its velocity is not a state); \
                 give joint masses, or no residual",
            ));
        }
        Ok(())
    }

    /// Number of joint force components that act: 6 (the plate's
    /// transverse ones) or 18.
    pub fn n_acting(&self) -> usize {
        6 * self.dirs
    }

    /// The acting components of the 18 joint forces `u` (x, y, z per
    /// joint): the transverse ones for the plate, all for a modal
    /// foundation.
    pub fn acting(&self, u: &[f64]) -> [f64; 18] {
        let mut a = [0.0; 18];
        if self.dirs == 1 {
            for i in 0..6 {
                a[i] = u[3 * i + 2];
            }
        } else {
            a.copy_from_slice(&u[..18]);
        }
        a
    }

    fn acting3(&self, forces: &[Vector3<f64>; 6]) -> [f64; 18] {
        let flat: [f64; 18] = std::array::from_fn(|k| forces[k / 3][k % 3]);
        self.acting(&flat)
    }

    /// The 18 joint velocities (x, y, z per joint) of the acting rows `v`.
    fn spread(&self, v: &[f64]) -> [Vector3<f64>; 6] {
        std::array::from_fn(|i| {
            if self.dirs == 1 {
                Vector3::new(0.0, 0.0, v[i])
            } else {
                Vector3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2])
            }
        })
    }

    /// The state `(w, held forces, held rates)` (the acting components)
    /// for storing an FMU state.
    pub fn state(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let k = self.n_acting();
        (
            self.w.as_slice().to_vec(),
            self.held[..k].to_vec(),
            self.held_rate[..k].to_vec(),
        )
    }

    /// Restores a state from [`FoundationComponent::state`].
    pub fn set_state(&mut self, w: &[f64], held: &[f64], held_rate: &[f64]) -> Result<(), Error> {
        let k = self.n_acting();
        if w.len() != self.w.len() || held.len() != k || held_rate.len() != k {
            return Err(Error::field(
                "",
                format!(
                    "the state has {} + {} + {} foundation values, this foundation has {} + {k} + {k}",
                    w.len(),
                    held.len(),
                    held_rate.len(),
                    self.w.len()
                ),
            ));
        }
        self.w.as_mut_slice().copy_from_slice(w);
        self.held[..k].copy_from_slice(held);
        self.held_rate[..k].copy_from_slice(held_rate);
        Ok(())
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.w.len()
    }

    /// Velocities of the six bottom joints (the plate's in-plane ones zero).
    pub fn joint_velocities(&self) -> [Vector3<f64>; 6] {
        // z = w − A⁻¹B u − A⁻²B u̇; the static part A⁻¹B u has no velocity
        // C_z w: the columns of C_z (contiguous) times w
        let k = self.n_acting();
        let mut v = [0.0f64; 18];
        for (col, w) in self.cz.as_slice().chunks_exact(k).zip(&self.w) {
            for (vi, c) in v.iter_mut().zip(col) {
                *vi += c * w;
            }
        }
        for (i, vi) in v.iter_mut().enumerate().take(k) {
            for j in 0..k {
                *vi -= self.cz_a2b[(i, j)] * self.held_rate[j];
            }
        }
        self.spread(&v)
    }

    /// Accelerations of the six bottom joints now, under the forces acting
    /// now: `v̇ = C_z ż = C_z A_z w + C_z B_z (u − u_held)` (the static part
    /// has no velocity, so `C_z A_z⁻¹ B_z = 0` and the ramp term drops out).
    pub fn joint_accelerations(&self, forces: &[Vector3<f64>; 6]) -> [Vector3<f64>; 6] {
        let k = self.n_acting();
        let u = self.acting3(forces);
        let mut a = [0.0f64; 18];
        for (i, ai) in a.iter_mut().enumerate().take(k) {
            for b in &self.blocks {
                match *b {
                    Block::Real { offset, sigma } => *ai += self.cz[(i, offset)] * sigma * self.w[offset],
                    Block::Pair { offset, sigma, omega } => {
                        let (w1, w2) = (self.w[offset], self.w[offset + 1]);
                        *ai += self.cz[(i, offset)] * (sigma * w1 + omega * w2)
                            + self.cz[(i, offset + 1)] * (-omega * w1 + sigma * w2);
                    }
                }
            }
            for j in 0..k {
                *ai += self.cz_b[(i, j)] * (u[j] - self.held[j]);
            }
        }
        self.spread(&a)
    }

    /// Advances by `h` under the held forces `forces` on the joints (for
    /// the plate only the transverse components act).
    pub fn step(&mut self, h: f64, forces: &[Vector3<f64>; 6]) {
        self.step_ramp(h, forces, &[Vector3::zeros(); 6]);
    }

    /// Advances by `h` under forces varying linearly over the step,
    /// `F(τ) = F + Ḟ τ` (first-order hold), exactly: the particular
    /// solution of `ż = A z + B u(τ)` is `−A⁻¹B u(τ) − A⁻²B u̇`, so the
    /// shifted state `w` jumps by `A⁻¹B Δu + A⁻²B Δu̇` where the input
    /// changes and otherwise rotates block by block.
    pub fn step_ramp(&mut self, h: f64, forces: &[Vector3<f64>; 6], rates: &[Vector3<f64>; 6]) {
        let (u, du) = (self.acting3(forces), self.acting3(rates));
        self.step_acting(h, &u, &du);
    }

    /// [`FoundationComponent::step_ramp`] with the acting components given
    /// ([`FoundationComponent::acting`]).
    pub fn step_acting(&mut self, h: f64, u: &[f64; 18], du: &[f64; 18]) {
        let k = self.n_acting();
        if u[..k] != self.held[..k] || du[..k] != self.held_rate[..k] {
            // column by column (contiguous): w += A⁻¹B Δu + A⁻²B Δu̇
            let n = self.w.len();
            for j in 0..k {
                let (d, dr) = (u[j] - self.held[j], du[j] - self.held_rate[j]);
                if d != 0.0 {
                    for (w, a) in self.w.iter_mut().zip(&self.ainvb.as_slice()[j * n..(j + 1) * n]) {
                        *w += a * d;
                    }
                }
                if dr != 0.0 {
                    for (w, a) in self.w.iter_mut().zip(&self.a2b.as_slice()[j * n..(j + 1) * n]) {
                        *w += a * dr;
                    }
                }
            }
            self.held[..k].copy_from_slice(&u[..k]);
            self.held_rate[..k].copy_from_slice(&du[..k]);
        }
        if !matches!(&self.cache, Some((hh, _)) if *hh == h) {
            self.cache = Some((h, block_exponentials(&self.blocks, h)));
        }
        let (_, e) = self.cache.as_ref().expect("filled above");
        advance(&self.blocks, e, self.w.as_mut_slice());
        // the input at the end of the step
        for j in 0..k {
            self.held[j] += h * self.held_rate[j];
        }
    }
}

/// The foundation in total modal coordinates `z` (`ż = A_z z + B_z F`,
/// joint velocities `C_z z`, F the acting components), for Model Exchange
/// and Jacobians.
impl FoundationComponent {
    /// The total modal state `z = w − A_z⁻¹B_z F − A_z⁻²B_z Ḟ` now.
    pub fn total_state(&self, z: &mut [f64]) {
        let k = self.n_acting();
        for (r, zr) in z.iter_mut().enumerate().take(self.w.len()) {
            let mut s = self.w[r];
            for j in 0..k {
                s -= self.ainvb[(r, j)] * self.held[j] + self.a2b[(r, j)] * self.held_rate[j];
            }
            *zr = s;
        }
    }

    /// The forces now (their acting components), as held.
    pub fn held(&self) -> [f64; 18] {
        self.held
    }

    /// Takes the total modal state `z` under the acting forces `f` (held
    /// from now on, no ramp).
    pub fn load_total_state(&mut self, z: &[f64], f: &[f64; 18]) {
        let k = self.n_acting();
        for r in 0..self.w.len() {
            let mut s = z[r];
            for j in 0..k {
                s += self.ainvb[(r, j)] * f[j];
            }
            self.w[r] = s;
        }
        self.held = *f;
        self.held_rate = [0.0; 18];
    }

    /// `ż = A_z z + B_z f` for the acting joint forces `f`.
    pub fn modal_rate(&self, z: &[f64], f: &[f64; 18], out: &mut [f64]) {
        for b in &self.blocks {
            match *b {
                Block::Real { offset, sigma } => out[offset] = sigma * z[offset],
                Block::Pair { offset, sigma, omega } => {
                    let (a, c) = (z[offset], z[offset + 1]);
                    out[offset] = sigma * a + omega * c;
                    out[offset + 1] = -omega * a + sigma * c;
                }
            }
        }
        for (j, &fj) in f.iter().enumerate().take(self.n_acting()) {
            if fj != 0.0 {
                for (r, o) in out.iter_mut().enumerate() {
                    *o += self.bz[(r, j)] * fj;
                }
            }
        }
    }

    /// Joint velocities `C_z z` (the plate's in-plane ones zero).
    pub fn velocities_of(&self, z: &[f64]) -> [Vector3<f64>; 6] {
        let mut v = [0.0f64; 18];
        for (i, vi) in v.iter_mut().enumerate().take(self.n_acting()) {
            *vi = (0..z.len()).map(|r| self.cz[(i, r)] * z[r]).sum();
        }
        self.spread(&v)
    }

    /// A scale of each modal coordinate: its largest static response to a
    /// unit joint force (1 where that vanishes).
    pub fn nominals(&self) -> Vec<f64> {
        let k = self.n_acting();
        (0..self.w.len())
            .map(|r| {
                let s = (0..k).fold(0.0f64, |m, j| m.max(self.ainvb[(r, j)].abs()));
                if s > 0.0 && s.is_finite() { s } else { 1.0 }
            })
            .collect()
    }
}
