//! The isolator split into the three components a system simulator would
//! connect (docs/fmus.md §1): the mount (six limbs), the rigid source, and the
//! plate foundation. Each one is integrated exactly for held inputs, and its
//! causality is chosen so that connecting them makes no algebraic loop:
//!
//! * [`RigidSource`]: forces at the three top joints in, their velocities
//!   out (no feedthrough: velocity is a state);
//! * [`Mount`]: top- and bottom-joint velocities in, the forces the limbs
//!   exert there out (the dampers feed velocity straight through to force);
//! * [`PlateFoundation`]: forces at the six bottom joints in, their
//!   velocities out (no feedthrough with joint masses).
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
use crate::statespace::{PlateMatrices, plate_matrices};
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

/// The plate foundation with its joint masses and residual flexibility, as
/// seen at the six bottom joints: 3-D forces in (the in-plane components go
/// into the rigid in-plane support), 3-D velocities out (in-plane zero).
/// Integrated exactly under held forces in real modal form.
#[derive(Debug, Clone)]
pub struct PlateFoundation {
    blocks: Vec<Block>,
    /// `A_z⁻¹ B_z`.
    ainvb: DMatrix<f64>,
    /// `A_z⁻² B_z`.
    a2b: DMatrix<f64>,
    /// `B_z` (modal input matrix of the transverse joint forces).
    bz: DMatrix<f64>,
    /// Joint velocity rows over the modal state (6 × n).
    cz: DMatrix<f64>,
    /// `C_z A_z⁻² B_z` (6 × 6).
    cz_a2b: [[f64; 6]; 6],
    /// `C_z B_z` (6 × 6): how a force accelerates the joints at once.
    cz_b: [[f64; 6]; 6],
    /// The state shifted by the particular solution of the current input
    /// ramp, `w = z + A⁻¹B u(t) + A⁻²B u̇`, which obeys `ẇ = A w`.
    w: DVector<f64>,
    /// Transverse joint forces at the current time, N.
    held: [f64; 6],
    /// Their rate over the last step, N/s.
    held_rate: [f64; 6],
    cache: Option<(f64, Vec<[f64; 4]>)>,
}

impl PlateFoundation {
    /// The foundation of `model`: a clamped plate whose joints all carry
    /// mass (or with no residual flexibility), or a rigid foundation.
    pub fn new(model: &Model) -> Result<Self, Error> {
        let Foundation::Plate(p) = &model.foundation else {
            return Err(Error::field(
                "foundation.kind",
                "the plate component needs kind = \"clamped-plate\"",
            ));
        };
        let residual = p.config.residual_flexibility;
        let jm = model.joint_mass;
        if residual && let Some(i) = jm.iter().position(|&m| m <= 0.0) {
            return Err(Error::field(
                format!("foundation.joint_masses[{i}]"),
                "the plate component alone needs a mass at every joint when the residual flexibility is on \
                     (a massless joint on the residual spring is algebraic)",
            ));
        }
        let PlateMatrices { M, K, C, Bq, Wq, .. } = plate_matrices(p, &jm)?;
        let nq = M.nrows();
        let minv = crate::statespace::mass_solver(&M).ok_or_else(|| {
            Error::field(
                "foundation.joint_masses",
                "the plate's mass matrix is not positive definite",
            )
        })?;
        let n = 2 * nq;
        let mut A = DMatrix::<f64>::zeros(n, n);
        A.view_mut((0, nq), (nq, nq)).copy_from(&DMatrix::identity(nq, nq));
        A.view_mut((nq, 0), (nq, nq)).copy_from(&(-minv(K.clone())));
        A.view_mut((nq, nq), (nq, nq)).copy_from(&(-minv(C)));
        let mut B = DMatrix::<f64>::zeros(n, 6);
        B.view_mut((nq, 0), (nq, 6)).copy_from(&minv(Bq));
        let mut Cy = DMatrix::<f64>::zeros(6, n);
        Cy.view_mut((0, nq), (6, nq)).copy_from(&Wq);
        // the modes are uncoupled oscillators but for the joints (docs/model.md §5)
        let oscillators: Vec<crate::structured::Oscillator> = p
            .modes
            .iter()
            .enumerate()
            .map(|(m, md)| crate::structured::Oscillator {
                pos: m,
                vel: nq + m,
                k: md.omega * md.omega,
                c: p.config.loss_factor * md.omega,
            })
            .collect();
        let (blocks, Tm, tinv) = crate::structured::modal_form(&A, &oscillators, Some((&M, &K)))?;
        let bz = &tinv * &B;
        let ainvb = block_solve(&blocks, &bz)?;
        let a2b = block_solve(&blocks, &ainvb)?;
        let cz = &Cy * &Tm;
        let prod = &cz * &a2b;
        let czb = &cz * &(&tinv * &B);
        Ok(PlateFoundation {
            blocks,
            ainvb,
            a2b,
            bz,
            cz,
            cz_a2b: std::array::from_fn(|i| std::array::from_fn(|j| prod[(i, j)])),
            cz_b: std::array::from_fn(|i| std::array::from_fn(|j| czb[(i, j)])),
            w: DVector::zeros(n),
            held: [0.0; 6],
            held_rate: [0.0; 6],
            cache: None,
        })
    }

    /// The state `(w, held force, held rate)` for storing an FMU state.
    pub fn state(&self) -> (Vec<f64>, [f64; 6], [f64; 6]) {
        (self.w.as_slice().to_vec(), self.held, self.held_rate)
    }

    /// Restores a state from [`PlateFoundation::state`].
    pub fn set_state(&mut self, w: &[f64], held: [f64; 6], held_rate: [f64; 6]) -> Result<(), Error> {
        if w.len() != self.w.len() {
            return Err(Error::field(
                "",
                format!(
                    "the state has {} plate states, this plate has {}",
                    w.len(),
                    self.w.len()
                ),
            ));
        }
        self.w.as_mut_slice().copy_from_slice(w);
        self.held = held;
        self.held_rate = held_rate;
        Ok(())
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.w.len()
    }

    /// Velocities of the six bottom joints (in-plane components zero).
    pub fn joint_velocities(&self) -> [Vector3<f64>; 6] {
        // z = w − A⁻¹B u − A⁻²B u̇; the static part A⁻¹B u has no velocity
        // C_z w: the columns of C_z (contiguous, six rows each) times w
        let mut v = [0.0f64; 6];
        for (col, w) in self.cz.as_slice().chunks_exact(6).zip(&self.w) {
            for i in 0..6 {
                v[i] += col[i] * w;
            }
        }
        std::array::from_fn(|i| {
            let mut v = v[i];
            for j in 0..6 {
                v -= self.cz_a2b[i][j] * self.held_rate[j];
            }
            Vector3::new(0.0, 0.0, v)
        })
    }

    /// Accelerations of the six bottom joints now, under the forces acting
    /// now: `v̇ = C_z ż = C_z A_z w + C_z B_z (u − u_held)` (the static part
    /// has no velocity, so `C_z A_z⁻¹ B_z = 0` and the ramp term drops out).
    pub fn joint_accelerations(&self, forces: &[Vector3<f64>; 6]) -> [Vector3<f64>; 6] {
        std::array::from_fn(|i| {
            let mut a = 0.0;
            for b in &self.blocks {
                match *b {
                    Block::Real { offset, sigma } => a += self.cz[(i, offset)] * sigma * self.w[offset],
                    Block::Pair { offset, sigma, omega } => {
                        let (w1, w2) = (self.w[offset], self.w[offset + 1]);
                        a += self.cz[(i, offset)] * (sigma * w1 + omega * w2)
                            + self.cz[(i, offset + 1)] * (-omega * w1 + sigma * w2);
                    }
                }
            }
            for j in 0..6 {
                a += self.cz_b[i][j] * (forces[j].z - self.held[j]);
            }
            Vector3::new(0.0, 0.0, a)
        })
    }

    /// Advances by `h` under the held forces `forces` on the joints (only
    /// the transverse components act).
    pub fn step(&mut self, h: f64, forces: &[Vector3<f64>; 6]) {
        self.step_ramp(h, forces, &[Vector3::zeros(); 6]);
    }

    /// Advances by `h` under forces varying linearly over the step,
    /// `F(τ) = F + Ḟ τ` (first-order hold), exactly: the particular
    /// solution of `ż = A z + B u(τ)` is `−A⁻¹B u(τ) − A⁻²B u̇`, so the
    /// shifted state `w` jumps by `A⁻¹B Δu + A⁻²B Δu̇` where the input
    /// changes and otherwise rotates block by block.
    pub fn step_ramp(&mut self, h: f64, forces: &[Vector3<f64>; 6], rates: &[Vector3<f64>; 6]) {
        let u: [f64; 6] = std::array::from_fn(|i| forces[i].z);
        let du: [f64; 6] = std::array::from_fn(|i| rates[i].z);
        if u != self.held || du != self.held_rate {
            // column by column (contiguous): w += A⁻¹B Δu + A⁻²B Δu̇
            let n = self.w.len();
            for j in 0..6 {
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
            self.held = u;
            self.held_rate = du;
        }
        if !matches!(&self.cache, Some((hh, _)) if *hh == h) {
            self.cache = Some((h, block_exponentials(&self.blocks, h)));
        }
        let (_, e) = self.cache.as_ref().expect("filled above");
        advance(&self.blocks, e, self.w.as_mut_slice());
        // the input at the end of the step
        for j in 0..6 {
            self.held[j] += h * self.held_rate[j];
        }
    }
}

/// The plate in total modal coordinates `z` (`ż = A_z z + B_z F`, joint
/// velocities `C_z z`), for Model Exchange and Jacobians.
impl PlateFoundation {
    /// The total modal state `z = w − A_z⁻¹B_z F − A_z⁻²B_z Ḟ` now.
    pub fn total_state(&self, z: &mut [f64]) {
        for (r, zr) in z.iter_mut().enumerate().take(self.w.len()) {
            let mut s = self.w[r];
            for j in 0..6 {
                s -= self.ainvb[(r, j)] * self.held[j] + self.a2b[(r, j)] * self.held_rate[j];
            }
            *zr = s;
        }
    }

    /// Takes the total modal state `z` under transverse forces `f` (held
    /// from now on, no ramp).
    pub fn load_total_state(&mut self, z: &[f64], f: [f64; 6]) {
        for r in 0..self.w.len() {
            let mut s = z[r];
            for j in 0..6 {
                s += self.ainvb[(r, j)] * f[j];
            }
            self.w[r] = s;
        }
        self.held = f;
        self.held_rate = [0.0; 6];
    }

    /// `ż = A_z z + B_z f` for transverse joint forces `f`.
    pub fn modal_rate(&self, z: &[f64], f: &[f64; 6], out: &mut [f64]) {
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
        for j in 0..6 {
            if f[j] != 0.0 {
                for (r, o) in out.iter_mut().enumerate() {
                    *o += self.bz[(r, j)] * f[j];
                }
            }
        }
    }

    /// Transverse joint velocities `C_z z`.
    pub fn velocities_of(&self, z: &[f64]) -> [f64; 6] {
        std::array::from_fn(|i| (0..z.len()).map(|r| self.cz[(i, r)] * z[r]).sum())
    }

    /// A scale of each modal coordinate: its largest static response to a
    /// unit joint force (1 where that vanishes).
    pub fn nominals(&self) -> Vec<f64> {
        (0..self.w.len())
            .map(|r| {
                let s = (0..6).fold(0.0f64, |m, j| m.max(self.ainvb[(r, j)].abs()));
                if s > 0.0 && s.is_finite() { s } else { 1.0 }
            })
            .collect()
    }
}
