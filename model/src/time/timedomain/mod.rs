//! Exact time stepping of the realisation of docs/model.md §5 under held inputs
//! and an internal cosine excitation.
//!
//! The first-order system `ẋ = A x + B u` (u: the source wrench F_S) is
//! brought to real modal form `x = T z`, `A_z = T⁻¹ A T` block-diagonal with
//! 1×1 blocks σ (real poles) and 2×2 blocks `[[σ, ω], [−ω, σ]]` (a pole pair
//! σ ± jω). Under a held input u the deviation from the static equilibrium,
//! `w = z̃ + A_z⁻¹ B_z u`, evolves as `w(t + h) = e^{A_z h} w(t)`: one 2×2
//! rotation per pole pair, exact for any step size and unconditionally
//! stable. The internal excitation `F_exc = a cos Ω t` is superposed exactly:
//! `x = x̃ + Re(X e^{jΩt})` with `X = (jΩ I − A)⁻¹ B a`, the periodic steady
//! state, so `x̃` obeys the held-input system alone.
//!
//! Energies are exact integrals of the instantaneous powers:
//! * `energy.in = ∫ F_S·v_S dt`: the held part telescopes to `u·Δq_S`, the
//!   cosine part against the transient is a per-step-size linear functional
//!   of w, the cosine part against the steady state is analytic;
//! * `energy.out = ∫ F_C·v_C dt`: the transient part is
//!   `V(w_start) − V(w_end)` with `V(w) = wᵀ P_out w`,
//!   `A_zᵀ P_out + P_out A_z = −sym(R_Fᵀ R_vC)` (Lyapunov), telescoping over
//!   steps with the same input; the static joint load of the held input
//!   times the joint displacement; the cross and steady parts as above;
//! * `energy.diss = ∫ Σ c_i ė_i² dt` from the power balance of source and
//!   massless limbs, `p_in = d/dt S + p_diss + p_out` with
//!   `S = ½ v_Sᵀ M_S v_S + ½ Σ k_i e_i² (+ ½ xᵀ K_g x)`: `E_diss = E_in −
//!   E_out − S + K`, K constant while the model is (set at the start and
//!   wherever the model or its state is replaced). It needs no quadratic
//!   form of its own, and is checked against quadrature of p_diss and the
//!   mobility model's steady dissipation (model/tests/timedomain.rs).

#![allow(non_snake_case)]

use crate::C64;
use crate::error::Error;
use crate::kernels::{Aligned, Kernels, PackedSym};
pub use crate::modal::Block;
use crate::modal::{DECAYED, block_exponentials, block_solve, lyapunov};
use crate::portable;
use crate::statespace::Realisation;
use crate::system::Model;
use nalgebra::{DMatrix, DVector};

// The assembly of the model from a `Model` (modal form, output rows,
// Lyapunov forms, the excitation's steady state).
mod assembly;
// The total modal coordinates for model exchange and Jacobians.
mod exchange;
// The exact stepper of one simulation and its energies.
mod stepper;
#[cfg(test)]
mod tests;

/// Output rows, in this order, over the modal state: v_S (6), v_C (6),
/// e (6), ė (6), q_S (6), q_C (6: transverse joint displacements).
const ROWS: usize = crate::kernels::ROWS;
const R_VS: usize = 0;
const R_VC: usize = 6;
const R_E: usize = 12;
const R_ED: usize = 18;
const R_QS: usize = 24;
const R_QC: usize = 30;
/// Rows of [`TimeDomainModel::power_rows`] (18 and two zero rows: a
/// multiple of four for the kernel).
const POWER_ROWS: usize = 20;
/// The rows of [`TimeDomainModel::base_rows`], in this order.
const BASE: [usize; 4] = [R_VS, R_VC, R_QS, R_QC];

/// Step sizes whose coefficients are kept (least recently used replaced).
const CACHE_SLOTS: usize = 4;

/// The internal excitation `F_exc(t) = a cos(Ω t)` added to the source wrench.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CosineExcitation {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Amplitude `[Fx, Fy, Fz, Mx, My, Mz]`, N and N·m.
    pub amplitude: [f64; 6],
}

/// The assembled time-domain model: immutable, shared by the steppers of one
/// parameter set.
#[derive(Debug, Clone)]
pub struct TimeDomainModel {
    n: usize,
    blocks: Vec<Block>,
    /// `A_z⁻¹ B_z` (equilibrium shift per unit input).
    AinvB: DMatrix<f64>,
    /// Output rows in modal coordinates.
    R: DMatrix<f64>,
    /// `R A_z⁻¹ B_z − Ru`: outputs = `R w − RAB u + …`.
    RAB: DMatrix<f64>,
    /// `A_z⁻² B_z`: the state's offset under an input ramp of unit rate.
    A2B: DMatrix<f64>,
    /// `R A_z⁻² B_z`: outputs = `R w − RAB u − RA2B u̇ + …` under a ramp.
    RA2B: DMatrix<f64>,
    /// Lyapunov matrix of the power into the foundation (transient part).
    /// (The limbs' dissipation needs none: it closes the power balance of
    /// source and limbs, [`StepperState::diss_offset`].)
    P_out: PackedSym,
    k: [f64; 6],
    c: [f64; 6],
    d: [f64; 6],
    ms: [f64; 6],
    /// With the preload stiffness (docs/model.md §3.1): its share of F_C,
    /// `F_C,g = G x` over `x = [q_S; q_C]` (rows R_QS, R_QC), and `K_g`
    /// for the stored energy `½ xᵀ K_g x`.
    preload: Option<Preload>,
    excitation: Option<Steady>,
    t_matrix: DMatrix<f64>,
    /// `T⁻¹`.
    t_inverse: DMatrix<f64>,
    /// `B_z = T⁻¹ B` (modal input matrix of the source wrench).
    Bz: DMatrix<f64>,
    /// A scale of each modal coordinate (docs/fmus.md §5).
    nominal: Vec<f64>,
    /// The rows v_S, v_C, F_C and two zero rows over z (20 × n,
    /// column-major) and their feedthrough (20 × 6, column-major too): what
    /// the three powers need (ė follows from v_S and v_C).
    power_rows: Aligned,
    power_feed: Vec<f64>,
    /// How the source wrench accelerates the source (rows 0..6) and the
    /// joints (6..12) at once, from the physical realisation (`V_x B`:
    /// exact zeros stay zeros, unlike `R B_z` through the modal basis);
    /// per input, 12 rows.
    acc_feed: [[f64; 12]; 6],
    /// The rows the others follow from, v_S, v_C, q_S, q_C over z (24 × n,
    /// column-major, aligned; [`BASE`]): the elongations are
    /// `e = J_S q_S − D q_C` and their rates `ė = J_S v_S − D v_C` exactly
    /// (docs/model.md §5), so a read multiplies 24 rows, not 36, and the
    /// accelerations `R_v A_z w` reuse the first twelve.
    base_rows: Aligned,
    /// The same rows of `RAB`, `RA2B`, `Ru` (per input, 24 each) and of the
    /// steady phasors `Y` (real and imaginary parts).
    base_ab: [[f64; 24]; 6],
    base_a2b: [[f64; 24]; 6],
    base_feed: [[f64; 24]; 6],
    base_y: [[f64; 24]; 2],
    /// `J_S` by columns (column k: the six limbs' elongations per unit of
    /// the source's displacement k), so that products with it run over the
    /// limbs in vector lanes.
    js_cols: [[f64; 6]; 6],
    /// The joint forces per unit held input, `F_u = FU u` (the static load).
    fu: [[f64; 6]; 6],
    /// The velocity rows' feedthrough `Ru_v` (per input, 12 rows).
    ru_v: [[f64; 12]; 6],
    /// `R_v A_z A_z⁻¹B_z`, `R_v A_z A_z⁻²B_z` and `R_v A_z Z`: the same rows
    /// of the held input's, the ramp's and the steady state's parts of z,
    /// so the accelerations need not form z (row-major 12 × 6; 12).
    rva_ab: [[f64; 6]; 12],
    rva_a2b: [[f64; 6]; 12],
    rva_z: [C64; 12],
    /// A_z as a tridiagonal matrix (diagonal, super- and subdiagonal, each
    /// n long, zero outside the pairs): `ż = A_z z` in three loops the
    /// compiler vectorises, instead of a branch per block.
    az_tridiagonal: [Vec<f64>; 3],
    /// The compilation of the dense output kernels this processor runs.
    kernels: Kernels,
}

/// The preload stiffness in the rows' terms.
#[derive(Debug, Clone)]
struct Preload {
    /// `G = −K_g[w, ·]` (6 × 12).
    g: [[f64; 12]; 6],
    /// `K_g` (12 × 12).
    kg: [[f64; 12]; 12],
}

impl Preload {
    fn of(model: &Model) -> Option<Preload> {
        model.preload.as_ref().map(|kg| Preload {
            g: std::array::from_fn(|i| std::array::from_fn(|j| -kg[(6 + i, j)])),
            kg: std::array::from_fn(|i| std::array::from_fn(|j| kg[(i, j)])),
        })
    }

    /// `(G x)_i`, x read from rows by `row(r)` (any linear quantity: values,
    /// amplitudes, matrix columns).
    fn force<T: Copy + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>>(
        &self,
        i: usize,
        zero: T,
        row: impl Fn(usize) -> T,
    ) -> T {
        let mut acc = zero;
        for j in 0..6 {
            acc = acc + row(R_QS + j) * self.g[i][j] + row(R_QC + j) * self.g[i][6 + j];
        }
        acc
    }

    /// `½ xᵀ K_g x` at rows `y`.
    fn energy(&self, y: &[f64; ROWS]) -> f64 {
        let x = |j: usize| if j < 6 { y[R_QS + j] } else { y[R_QC + j - 6] };
        let mut e = 0.0;
        for a in 0..12 {
            for b in 0..12 {
                e += 0.5 * x(a) * self.kg[a][b] * x(b);
            }
        }
        e
    }
}

#[derive(Debug, Clone)]
struct Steady {
    omega: f64,
    /// `Ω / 2π`, Hz.
    hz: f64,
    a: [f64; 6],
    /// Complex amplitudes of the output rows in the steady state (with feedthrough).
    Y: [C64; ROWS],
    /// Modal steady-state amplitudes `Z = (jΩ − A_z)⁻¹ B_z a`.
    Z: DVector<C64>,
    /// `aᵀ R_vS` (the excitation's power against the transient).
    g_in: DVector<f64>,
    /// `V̂_Cᵀ R_F + F̂_Cᵀ R_vC` (cross terms of the power into the foundation).
    g_out: DVector<C64>,
    /// Steady amplitudes of the joint forces and velocities.
    fc: [C64; 6],
    /// `a·V̂_S`, `F̂_C·V̂_C*` and `F̂_C·V̂_C`: the steady state's own powers
    /// (`½ Re` of the first two are the mean powers in and out).
    av: C64,
    fv_h: C64,
    fv_s: C64,
}

impl Steady {
    /// `Ω t` reduced to [−π, π] ([`portable::phase`]).
    fn phase(&self, t: f64) -> f64 {
        portable::phase(self.hz, t)
    }
}

/// Coefficients of one step size.
#[derive(Debug, Clone)]
struct Coefficients {
    h: f64,
    /// `e^{A_z h}` as a tridiagonal matrix (diagonal, super- and
    /// subdiagonal; [`tridiagonal_of`]).
    e: [Vec<f64>; 3],
    /// `c_in = ∫₀ʰ e^{jΩτ} g_in e^{A_z τ} dτ` and `c_out` (the same with
    /// g_out) as a column-major 4 × n matrix: rows Re c_in, Im c_in,
    /// Re c_out, Im c_out.
    c_io: Aligned,
    /// Per block: `∫₀ʰ e^{A_b τ} dτ` (for inputs ramping over the step).
    i1: Vec<[f64; 4]>,
    used: u64,
}

/// The block-diagonal matrix of 1 × 1 and 2 × 2 blocks `b` (per block
/// `[b11, b12, b21, b22]`, a real block's in b11) over `n` states as a
/// tridiagonal one: diagonal, superdiagonal (`b12` at a pair's first
/// row), subdiagonal (`b21` at its second), zeros between the blocks.
fn tridiagonal_of(blocks: &[Block], n: usize, b: &[[f64; 4]]) -> [Vec<f64>; 3] {
    let mut t = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    for (block, b) in blocks.iter().zip(b) {
        match *block {
            Block::Real { offset, .. } => t[0][offset] = b[0],
            Block::Pair { offset, .. } => {
                t[0][offset] = b[0];
                t[0][offset + 1] = b[3];
                t[1][offset] = b[1];
                t[2][offset + 1] = b[2];
            }
        }
    }
    t
}

/// `(e^{s h} − 1)/s`, accurate also for |s h| ≪ 1.
fn phi1(s: C64, h: f64) -> C64 {
    let x = s * h;
    if portable::norm(x) < 1e-5 {
        // series: h (1 + x/2 + x²/6 + x³/24)
        return C64::new(h, 0.0) * (1.0 + x * (0.5 + x * (1.0 / 6.0 + x / 24.0)));
    }
    let (a, b) = (x.re, x.im);
    let em1 = C64::new(
        portable::exp_m1(a) * portable::cos(b) - 2.0 * portable::sin(0.5 * b).powi(2),
        portable::exp(a) * portable::sin(b),
    );
    em1 / s
}

/// The instantaneous outputs of docs/model.md §5 / docs/fmus.md §2.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Outputs {
    /// Source twist at c `[vx, vy, vz, ωx, ωy, ωz]`.
    pub source_velocity: [f64; 6],
    /// Axial forces `f = k e + c ė`, tension positive, N.
    pub axial_force: [f64; 6],
    /// Transverse joint velocities v_C, m/s.
    pub joint_velocity: [f64; 6],
    /// Transverse forces on the plate `F_C = S_z f`, N.
    pub joint_force: [f64; 6],
    /// `p_in = F_S·v_S`, W.
    pub power_in: f64,
    /// `p_out = F_C·v_C`, W.
    pub power_out: f64,
    /// `p_diss = Σ c_i ė_i²`, W.
    pub power_dissipated: f64,
    /// `∫ p_in dt`, J.
    pub energy_in: f64,
    /// `∫ p_out dt`, J.
    pub energy_out: f64,
    /// `∫ p_diss dt`, J.
    pub energy_dissipated: f64,
}

/// What sensors on the rig see at one instant: velocities, accelerations
/// and the forces on the foundation (no energies, so it is cheap).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Sample {
    /// Source twist at c.
    pub source_velocity: [f64; 6],
    /// Its time derivative `[ax, ay, az, αx, αy, αz]`.
    pub source_acceleration: [f64; 6],
    /// Transverse joint velocities, m/s (on a modal foundation along the
    /// limbs, `S_i · v_A,i`: [`crate::statespace::Realisation::d`]).
    pub joint_velocity: [f64; 6],
    /// Their time derivatives, m/s².
    pub joint_acceleration: [f64; 6],
    /// Transverse forces on the foundation `F_C`, N (on a modal
    /// foundation the limbs' forces along their axes).
    pub joint_force: [f64; 6],
}

/// The evolving state of one simulation (what an FMU state holds).
#[derive(Debug, Clone, PartialEq)]
pub struct StepperState {
    /// Time, s.
    pub t: f64,
    /// Start time, s.
    pub t0: f64,
    /// Modal deviation from the equilibrium of the held input.
    pub w: Vec<f64>,
    /// The external source wrench now.
    pub u: [f64; 6],
    /// Its rate over the steps (first-order hold; 0: held).
    pub r: [f64; 6],
    /// Energy in, accumulated (held-input part excluded until a segment closes).
    pub e_in: f64,
    /// `K = E_diss + S − E_in + E_out` (S the energy stored in source and
    /// limbs): constant while the model is, by the power balance of source
    /// and massless limbs `p_in − p_out − p_diss = Ṡ`, so that the
    /// dissipation is `E_diss = E_in − E_out − S + K` without a quadratic
    /// form of its own (docs/model.md §5).
    pub diss_offset: f64,
    /// Energy into the foundation, accumulated (open segment's telescoping terms excluded).
    pub e_out: f64,
    /// `V_out(w)` at the start of the open segment.
    pub vo_mark: f64,
    /// `q_C` at the start of the open segment.
    pub qc_mark: [f64; 6],
    /// `q_S` at the start of the open segment.
    pub qs_mark: [f64; 6],
    /// Stored energy `½ v_Sᵀ M_S v_S + ½ Σ k e²` at the start.
    pub stored0: f64,
}

/// Exact stepper of one simulation.
#[derive(Debug, Clone)]
pub struct Stepper {
    model: std::sync::Arc<TimeDomainModel>,
    state: StepperState,
    cache: Vec<Coefficients>,
    clock: u64,
    /// `∫ w dτ` over a ramp step (no allocation per step).
    scratch: Vec<f64>,
    /// The mean modal deviation over a step ([`Stepper::step_mean`]).
    mean: Vec<f64>,
    /// `(t, e^{jΩt})` of the last step's end: the next step starts there,
    /// and reads at that time use it (the same bits as computing it again,
    /// since it is a function of t alone; not part of the state).
    rot_memo: (f64, C64),
}

/// Row offsets of [`TimeDomainModel::total_rows`]: v_S, v_C, e, ė, q_S, q_C.
pub const ROW_OFFSETS: [usize; 6] = [R_VS, R_VC, R_E, R_ED, R_QS, R_QC];

/// Number of output rows of [`TimeDomainModel::total_rows`].
pub const N_ROWS: usize = ROWS;
