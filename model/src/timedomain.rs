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

impl TimeDomainModel {
    /// Builds the modal form of the model's realisation, the Lyapunov matrix
    /// and the steady state of `excitation`.
    pub fn new(model: &Model, excitation: Option<CosineExcitation>) -> Result<Self, Error> {
        let real = Realisation::new(model)?;
        let n = real.n_states();
        let (blocks, T, Tinv) = crate::structured::modal_form(&real.A, &real.oscillators, real.undamped())?;
        let B6 = real.B.columns(0, 6).into_owned();
        let Bz = &Tinv * &B6;
        // output rows in physical state coordinates
        let mut Rx = DMatrix::zeros(ROWS, n);
        let mut Rux = DMatrix::zeros(ROWS, 6);
        let Vu6 = real.Vu.columns(0, 6).into_owned();
        Rx.rows_mut(R_VS, 6).copy_from(&real.Vx.rows(0, 6));
        Rux.rows_mut(R_VS, 6).copy_from(&Vu6.rows(0, 6));
        Rx.rows_mut(R_VC, 6).copy_from(&(&real.Wq * &real.Vx));
        Rux.rows_mut(R_VC, 6).copy_from(&(&real.Wq * &Vu6));
        Rx.rows_mut(R_E, 6).copy_from(&(&real.L * &real.Pq));
        Rx.rows_mut(R_ED, 6).copy_from(&(&real.L * &real.Vx));
        Rux.rows_mut(R_ED, 6).copy_from(&(&real.L * &Vu6));
        Rx.rows_mut(R_QS, 6).copy_from(&real.Pq.rows(0, 6));
        Rx.rows_mut(R_QC, 6).copy_from(&(&real.Wq * &real.Pq));
        let R = &Rx * &T;
        let preload = Preload::of(model);
        let geo = |i: usize, M: &DMatrix<f64>, j: usize| -> f64 {
            preload.as_ref().map_or(0.0, |p| p.force(i, 0.0, |r| M[(r, j)]))
        };
        // A_z⁻¹ B_z blockwise
        let AinvB = block_solve(&blocks, &Bz)?;
        let RAB = &R * &AinvB - &Rux;
        let A2B = block_solve(&blocks, &AinvB)?;
        let RA2B = &R * &A2B;
        let c: [f64; 6] = real.c;
        // F_C = D (k e + c ė) over the modal state, and p_out = F_C·v_C
        let RF = DMatrix::from_fn(6, n, |i, j| {
            real.d[i] * (real.k[i] * R[(R_E + i, j)] + c[i] * R[(R_ED + i, j)]) + geo(i, &R, j)
        });
        let Rvc = R.rows(R_VC, 6).into_owned();
        let Qo = RF.transpose() * &Rvc;
        let P_out = lyapunov(&blocks, &((&Qo + Qo.transpose()) * 0.5));
        let P_out = PackedSym::new(P_out.as_slice(), n);
        let ms: [f64; 6] = std::array::from_fn(|k| model.source.M[(k, k)]);
        let excitation = match excitation {
            Some(e) if e.amplitude.iter().any(|&x| x != 0.0) => {
                let omega = Model::omega(e.frequency_hz)?;
                let ba = &Bz * DVector::from_row_slice(&e.amplitude);
                let mut Z = DVector::<C64>::zeros(n);
                for b in &blocks {
                    match *b {
                        Block::Real { offset, sigma } => {
                            Z[offset] = C64::new(ba[offset], 0.0) / C64::new(-sigma, omega);
                        }
                        Block::Pair {
                            offset,
                            sigma,
                            omega: w,
                        } => {
                            // (jΩ I − A_b) Z_b = b: [[jΩ−σ, −w], [w, jΩ−σ]]
                            let p = C64::new(-sigma, omega);
                            let det = p * p + w * w;
                            let (b1, b2) = (ba[offset], ba[offset + 1]);
                            Z[offset] = (p * b1 + w * b2) / det;
                            Z[offset + 1] = (p * b2 - w * b1) / det;
                        }
                    }
                }
                if Z.iter().any(|z| !z.re.is_finite() || !z.im.is_finite()) {
                    return Err(Error::field(
                        "excitation.frequency",
                        "the excitation frequency hits an undamped pole",
                    ));
                }
                let Rc = R.map(|x| C64::new(x, 0.0));
                let yz = &Rc * &Z;
                let au = DVector::from_row_slice(&e.amplitude);
                let yu = &Rux * &au;
                let Y: [C64; ROWS] = std::array::from_fn(|r| yz[r] + yu[r]);
                let g_in = R.rows(R_VS, 6).transpose() * &au;
                let fc: [C64; 6] = std::array::from_fn(|i| {
                    real.d[i] * (real.k[i] * Y[R_E + i] + c[i] * Y[R_ED + i])
                        + preload
                            .as_ref()
                            .map_or(C64::new(0.0, 0.0), |p| p.force(i, C64::new(0.0, 0.0), |r| Y[r]))
                });
                let vc = DVector::from_fn(6, |i, _| Y[R_VC + i]);
                let g_out = RF.map(|x| C64::new(x, 0.0)).transpose() * vc
                    + Rvc.map(|x| C64::new(x, 0.0)).transpose() * DVector::from_row_slice(&fc);
                let av = (0..6).map(|i| Y[R_VS + i] * e.amplitude[i]).sum();
                let fv_h = (0..6).map(|i| fc[i] * Y[R_VC + i].conj()).sum();
                let fv_s = (0..6).map(|i| fc[i] * Y[R_VC + i]).sum();
                Some(Steady {
                    omega,
                    hz: e.frequency_hz,
                    a: e.amplitude,
                    Y,
                    Z,
                    g_in: DVector::from_iterator(n, g_in.iter().copied()),
                    g_out,
                    fc,
                    av,
                    fv_h,
                    fv_s,
                })
            }
            Some(e) => {
                Model::omega(e.frequency_hz)?;
                None
            }
            None => None,
        };
        let nominal = modal_nominals(&AinvB, excitation.as_ref().map(|e| &e.Z));
        // v_S, v_C, F_C = d (k e + c ė) and two zero rows over z, row-major
        // (ė = J_S v_S − D v_C follows from the first twelve)
        let prow = |r: usize, j: usize, M: &DMatrix<f64>| -> f64 {
            match r {
                0..=5 => M[(R_VS + r, j)],
                6..=11 => M[(R_VC + r - 6, j)],
                12..=17 => {
                    let i = r - 12;
                    real.d[i] * (real.k[i] * M[(R_E + i, j)] + c[i] * M[(R_ED + i, j)]) + geo(i, M, j)
                }
                _ => 0.0,
            }
        };
        let power_rows: Vec<f64> = (0..n)
            .flat_map(|j| (0..POWER_ROWS).map(move |r| (r, j)))
            .map(|(r, j)| prow(r, j, &R))
            .collect();
        let power_feed: Vec<f64> = (0..6)
            .flat_map(|j| (0..POWER_ROWS).map(move |r| (r, j)))
            .map(|(r, j)| prow(r, j, &Rux))
            .collect();
        let vxb = &real.Vx * &B6;
        let wvxb = &real.Wq * &vxb;
        let acc_feed: [[f64; 12]; 6] =
            std::array::from_fn(|j| std::array::from_fn(|r| if r < 6 { vxb[(r, j)] } else { wvxb[(r - 6, j)] }));
        // R_v A_z, block by block: a real pole scales its column, a pair
        // [[σ, ω], [−ω, σ]] mixes its two
        let mut RvA = vec![0.0; 12 * n];
        let rv = |j: usize, i: usize| if i < 6 { R[(R_VS + i, j)] } else { R[(R_VC + i - 6, j)] };
        for b in &blocks {
            match *b {
                Block::Real { offset, sigma } => {
                    for i in 0..12 {
                        RvA[offset * 12 + i] = sigma * rv(offset, i);
                    }
                }
                Block::Pair { offset, sigma, omega } => {
                    for i in 0..12 {
                        let (c1, c2) = (rv(offset, i), rv(offset + 1, i));
                        RvA[offset * 12 + i] = sigma * c1 - omega * c2;
                        RvA[(offset + 1) * 12 + i] = omega * c1 + sigma * c2;
                    }
                }
            }
        }
        let rva = |r: usize, x: &dyn Fn(usize) -> C64| -> C64 { (0..n).map(|j| x(j) * RvA[j * 12 + r]).sum() };
        let rva_ab = std::array::from_fn(|r| std::array::from_fn(|k| rva(r, &|j| AinvB[(j, k)].into()).re));
        let rva_a2b = std::array::from_fn(|r| std::array::from_fn(|k| rva(r, &|j| A2B[(j, k)].into()).re));
        let rva_z = std::array::from_fn(|r| {
            excitation
                .as_ref()
                .map_or(C64::new(0.0, 0.0), |ex: &Steady| rva(r, &|j| ex.Z[j]))
        });
        let az_blocks: Vec<[f64; 4]> = blocks
            .iter()
            .map(|b| match *b {
                Block::Real { sigma, .. } => [sigma, 0.0, 0.0, 0.0],
                Block::Pair { sigma, omega, .. } => [sigma, omega, -omega, sigma],
            })
            .collect();
        let az_tridiagonal = tridiagonal_of(&blocks, n, &az_blocks);
        let base = |r: usize| BASE[r / 6] + r % 6;
        let base_rows: Vec<f64> = (0..n)
            .flat_map(|j| (0..24).map(move |r| (r, j)))
            .map(|(r, j)| R[(base(r), j)])
            .collect();
        let base_ab = std::array::from_fn(|j| std::array::from_fn(|r| RAB[(base(r), j)]));
        let base_a2b = std::array::from_fn(|j| std::array::from_fn(|r| RA2B[(base(r), j)]));
        let base_feed = std::array::from_fn(|j| std::array::from_fn(|r| Rux[(base(r), j)]));
        let y_of = |r: usize| excitation.as_ref().map_or(C64::new(0.0, 0.0), |ex| ex.Y[base(r)]);
        let base_y = [std::array::from_fn(|r| y_of(r).re), std::array::from_fn(|r| y_of(r).im)];
        let js_cols = std::array::from_fn(|k| std::array::from_fn(|i| model.J_S[(i, k)]));
        let ru_v =
            std::array::from_fn(|j| std::array::from_fn(|r| Rux[(if r < 6 { R_VS + r } else { R_VC + r - 6 }, j)]));
        let fu = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                real.d[i] * (real.k[i] * -RAB[(R_E + i, j)] + c[i] * -RAB[(R_ED + i, j)])
                    + preload.as_ref().map_or(0.0, |p| p.force(i, 0.0, |r| -RAB[(r, j)]))
            })
        });
        Ok(TimeDomainModel {
            az_tridiagonal,
            base_rows: Aligned::from_slice(&base_rows),
            base_ab,
            base_a2b,
            base_feed,
            base_y,
            js_cols,
            fu,
            ru_v,
            rva_ab,
            rva_a2b,
            rva_z,
            n,
            blocks,
            AinvB,
            R,
            RAB,
            A2B,
            RA2B,
            P_out,
            k: real.k,
            c,
            d: real.d,
            ms,
            preload,
            nominal,
            excitation,
            t_matrix: T,
            t_inverse: Tinv,
            Bz,
            power_rows: Aligned::from_slice(&power_rows),
            power_feed,
            acc_feed,
            kernels: Kernels::detect(),
        })
    }

    /// Number of first-order states.
    pub fn n_states(&self) -> usize {
        self.n
    }

    /// The modal blocks.
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    /// `T` of `x = T z` (physical first-order state from modal state).
    pub fn modal_basis(&self) -> &DMatrix<f64> {
        &self.t_matrix
    }

    fn coefficients(&self, h: f64) -> Coefficients {
        let e = tridiagonal_of(&self.blocks, self.n, &block_exponentials(&self.blocks, h));
        let mut c_in = DVector::<C64>::zeros(self.n);
        let mut c_out = DVector::<C64>::zeros(self.n);
        let om = self.excitation.as_ref().map(|s| s.omega).unwrap_or(0.0);
        for b in &self.blocks {
            match *b {
                Block::Real { offset, sigma } => {
                    if let Some(s) = &self.excitation {
                        let k = phi1(C64::new(sigma, om), h);
                        c_in[offset] = k * s.g_in[offset];
                        c_out[offset] = k * s.g_out[offset];
                    }
                }
                Block::Pair { offset, sigma, omega } => {
                    if let Some(s) = &self.excitation {
                        // K = cI·I + cJ·J, J = [[0, 1], [−1, 0]]
                        let ip = phi1(C64::new(sigma, om + omega), h);
                        let im = phi1(C64::new(sigma, om - omega), h);
                        let ci = 0.5 * (ip + im);
                        let cj = (ip - im) / C64::new(0.0, 2.0);
                        // row vector g times K: [g1, g2] [[ci, cj], [−cj, ci]]
                        let (g1, g2) = (s.g_in[offset], s.g_in[offset + 1]);
                        c_in[offset] = g1 * ci - g2 * cj;
                        c_in[offset + 1] = g1 * cj + g2 * ci;
                        let (o1, o2) = (s.g_out[offset], s.g_out[offset + 1]);
                        c_out[offset] = o1 * ci - o2 * cj;
                        c_out[offset + 1] = o1 * cj + o2 * ci;
                    }
                }
            }
        }
        let i1 = self
            .blocks
            .iter()
            .map(|b| match *b {
                Block::Real { sigma, .. } => [phi1(C64::new(sigma, 0.0), h).re, 0.0, 0.0, 0.0],
                Block::Pair { sigma, omega, .. } => {
                    // e^{A_b τ} = e^{στ} [[cos ωτ, sin ωτ], [−sin ωτ, cos ωτ]]
                    let p = phi1(C64::new(sigma, omega), h);
                    [p.re, p.im, -p.im, p.re]
                }
            })
            .collect();
        let c_io: Vec<f64> = (0..self.n)
            .flat_map(|i| [c_in[i].re, c_in[i].im, c_out[i].re, c_out[i].im])
            .collect();
        Coefficients {
            h,
            e,
            c_io: Aligned::from_slice(&c_io),
            i1,
            used: 0,
        }
    }

    /// `wᵀ P_out w`, the Lyapunov form of the power into the foundation, in
    /// one pass over the upper triangle (allocation-free).
    fn quad_out(&self, w: &[f64]) -> f64 {
        self.kernels.quad(&self.P_out, w)
    }

    /// Joint forces of the held input alone (the static load), `F_u`.
    fn static_joint_force(&self, u: &[f64; 6]) -> [f64; 6] {
        if *u == [0.0; 6] {
            return [0.0; 6];
        }
        std::array::from_fn(|i| (0..6).map(|j| self.fu[i][j] * u[j]).sum())
    }

    /// `F_C,i = S_iz (k_i e_i + c_i ė_i)` (+ the preload's share) of rows
    /// read by `row`.
    fn joint_force_of(&self, i: usize, row: impl Fn(usize) -> f64) -> f64 {
        self.d[i] * (self.k[i] * row(R_E + i) + self.c[i] * row(R_ED + i))
            + self.preload.as_ref().map_or(0.0, |p| p.force(i, 0.0, &row))
    }

    /// `F_C,i` at rows `y`.
    pub(crate) fn joint_force_at(&self, i: usize, y: &[f64]) -> f64 {
        self.joint_force_of(i, |r| y[r])
    }

    /// `½ xᵀ K_g x`, the preload stiffness's energy at rows `y` (0 without).
    pub(crate) fn preload_energy(&self, y: &[f64; ROWS]) -> f64 {
        self.preload.as_ref().map_or(0.0, |p| p.energy(y))
    }

    /// `xᵀ K_g dx`, the change of [`Self::preload_energy`] for a change `dy`
    /// of the rows at `y`.
    pub(crate) fn preload_energy_change(&self, y: &[f64; ROWS], dy: &[f64; ROWS]) -> f64 {
        self.preload.as_ref().map_or(0.0, |p| {
            let x = |v: &[f64; ROWS], j: usize| if j < 6 { v[R_QS + j] } else { v[R_QC + j - 6] };
            let mut e = 0.0;
            for a in 0..12 {
                for b in 0..12 {
                    e += x(y, a) * p.kg[a][b] * x(dy, b);
                }
            }
            e
        })
    }

    /// Whether the model has the preload stiffness.
    pub fn has_preload(&self) -> bool {
        self.preload.is_some()
    }

    /// All output rows at modal deviation `w`, held input `u` and steady
    /// phasor `rot = e^{jΩt}`.
    fn rows(&self, w: &[f64], u: &[f64; 6], rate: &[f64; 6], rot: C64, out: &mut [f64; ROWS]) {
        let mut b = [0.0; 24];
        self.kernels.rows(self.base_rows.as_slice(), w, &mut b);
        self.held_parts(&mut b, u, rate, rot);
        self.derive_rows(&b, out);
    }

    /// The rows and the accelerations' modal part `R_v A_z z` at modal
    /// deviation `w` (as [`Self::rows`]), in one pass over the rows.
    fn rows_and_rates(&self, w: &[f64], u: &[f64; 6], rate: &[f64; 6], rot: C64, out: &mut [f64; ROWS]) -> [f64; 12] {
        let (mut b, mut a) = ([0.0; 24], [0.0; 12]);
        self.kernels
            .rows_and_rates(self.base_rows.as_slice(), &self.az_tridiagonal, w, &mut b, &mut a);
        self.held_parts(&mut b, u, rate, rot);
        self.derive_rows(&b, out);
        // z = w − A_z⁻¹B_z u − A_z⁻²B_z r + Re(Z e^{jΩt})
        if u.iter().chain(rate).any(|&x| x != 0.0) {
            for (i, ai) in a.iter_mut().enumerate() {
                for j in 0..6 {
                    *ai -= self.rva_ab[i][j] * u[j] + self.rva_a2b[i][j] * rate[j];
                }
            }
        }
        if self.excitation.is_some() {
            for (ai, x) in a.iter_mut().zip(&self.rva_z) {
                *ai += x.re * rot.re - x.im * rot.im;
            }
        }
        a
    }

    /// The base rows' parts of the held input `u`, its rate and the steady
    /// state (`− RAB u − RA2B r + Re(Y e^{jΩt})`) added to `b`.
    fn held_parts(&self, b: &mut [f64; 24], u: &[f64; 6], rate: &[f64; 6], rot: C64) {
        for j in 0..6 {
            if u[j] != 0.0 {
                for r in 0..24 {
                    b[r] -= self.base_ab[j][r] * u[j];
                }
            }
            if rate[j] != 0.0 {
                for r in 0..24 {
                    b[r] -= self.base_a2b[j][r] * rate[j];
                }
            }
        }
        if self.excitation.is_some() {
            let [re, im] = &self.base_y;
            for r in 0..24 {
                b[r] += re[r] * rot.re - im[r] * rot.im;
            }
        }
    }

    /// All rows from the base rows `b` (v_S, v_C, q_S, q_C): the
    /// elongations `e = J_S q_S − D q_C` and their rates
    /// `ė = J_S v_S − D v_C` (docs/model.md §5; `J_S`, the limbs' lines about
    /// c, of Eq. 22).
    fn derive_rows(&self, b: &[f64; 24], out: &mut [f64; ROWS]) {
        for (k, &r0) in BASE.iter().enumerate() {
            out[r0..r0 + 6].copy_from_slice(&b[6 * k..6 * k + 6]);
        }
        // each limb's sum over k in order, the limbs side by side
        let (mut e, mut ed) = ([0.0f64; 6], [0.0f64; 6]);
        for (k, col) in self.js_cols.iter().enumerate() {
            for i in 0..6 {
                e[i] += col[i] * b[12 + k];
                ed[i] += col[i] * b[k];
            }
        }
        for i in 0..6 {
            out[R_E + i] = e[i] - self.d[i] * b[18 + i];
            out[R_ED + i] = ed[i] - self.d[i] * b[6 + i];
        }
    }

    fn stored_energy(&self, y: &[f64; ROWS]) -> f64 {
        (0..6)
            .map(|i| 0.5 * self.ms[i] * y[R_VS + i] * y[R_VS + i] + 0.5 * self.k[i] * y[R_E + i] * y[R_E + i])
            .sum::<f64>()
            + self.preload_energy(y)
    }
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
    /// Transverse joint velocities, m/s.
    pub joint_velocity: [f64; 6],
    /// Transverse joint accelerations, m/s².
    pub joint_acceleration: [f64; 6],
    /// Transverse forces on the foundation `F_C`, N.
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
    /// `(t, e^{jΩt})` of the last step's end: the next step starts there,
    /// and reads at that time use it (the same bits as computing it again,
    /// since it is a function of t alone; not part of the state).
    rot_memo: (f64, C64),
}

impl Stepper {
    /// Starts at time `t0` with held input `u`: at rest at the unloaded
    /// equilibrium, or (`steady`) on the excitation's periodic steady state.
    ///
    /// The paper's 120 Hz case in the time domain, started on its steady
    /// state: the exact steps stay on the mobility model's amplitudes.
    ///
    /// ```
    /// use isolator_model::timedomain::{CosineExcitation, Stepper, TimeDomainModel};
    /// use isolator_model::{IsolatorConfig, Model};
    /// use std::sync::Arc;
    ///
    /// let model = Model::new(&IsolatorConfig::paper())?;
    /// let a = [1.0, 0.0, 1.0, 0.0, 1.0, 0.0];
    /// let exc = CosineExcitation { frequency_hz: 120.0, amplitude: a };
    /// let td = Arc::new(TimeDomainModel::new(&model, Some(exc))?);
    /// let mut s = Stepper::new(td, 0.0, [0.0; 6], true);
    /// for _ in 0..250 {
    ///     s.step(1.0 / (120.0 * 25.0)); // ten whole periods
    /// }
    /// // over whole periods the mean input power is the harmonic P_in (Eq. 38)
    /// let r = model.solve(120.0, &nalgebra::Vector6::from_fn(|k, _| isolator_model::C64::new(a[k], 0.0)))?;
    /// let t = s.time();
    /// assert!((s.outputs().energy_in / t - r.power_in).abs() < 1e-6 * r.power_in);
    /// # Ok::<(), isolator_model::Error>(())
    /// ```
    pub fn new(model: std::sync::Arc<TimeDomainModel>, t0: f64, u: [f64; 6], steady: bool) -> Self {
        let n = model.n;
        let mut w = DVector::<f64>::zeros(n);
        if let (Some(s), false) = (&model.excitation, steady) {
            let rot = portable::cis(s.phase(t0));
            for i in 0..n {
                w[i] = -(s.Z[i] * rot).re;
            }
        }
        let uv = DVector::from_row_slice(&u);
        w += &model.AinvB * &uv;
        let cache = (0..CACHE_SLOTS)
            .map(|_| Coefficients {
                h: f64::NAN,
                e: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
                c_io: Aligned::from_slice(&vec![0.0; 4 * n]),
                i1: vec![[0.0; 4]; model.blocks.len()],
                used: 0,
            })
            .collect();
        let mut s = Stepper {
            state: StepperState {
                t: t0,
                t0,
                w: w.as_slice().to_vec(),
                u,
                r: [0.0; 6],
                e_in: 0.0,
                diss_offset: 0.0,
                e_out: 0.0,
                vo_mark: 0.0,
                qc_mark: [0.0; 6],
                qs_mark: [0.0; 6],
                stored0: 0.0,
            },
            scratch: vec![0.0; model.n],
            model,
            cache,
            clock: 0,
            rot_memo: (f64::NAN, C64::new(1.0, 0.0)),
        };
        s.open_segment();
        s.state.stored0 = s.stored_energy();
        // E_diss = 0 at the start
        s.state.diss_offset = s.state.stored0;
        s
    }

    /// The model it steps.
    pub fn model(&self) -> &std::sync::Arc<TimeDomainModel> {
        &self.model
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.state.t
    }

    /// Sets the current time to `t` without changing the state (an
    /// importer's communication point; the excitation's phase is computed
    /// from the time, never accumulated).
    pub fn set_time(&mut self, t: f64) {
        self.state.t = t;
    }

    /// The external wrench now.
    pub fn input(&self) -> [f64; 6] {
        self.state.u
    }

    /// Its rate (first-order hold; 0 when held).
    pub fn rate(&self) -> [f64; 6] {
        self.state.r
    }

    /// A copy of the state (FMU get state).
    pub fn state(&self) -> &StepperState {
        &self.state
    }

    /// Restores a state taken from a stepper of the same model.
    pub fn set_state(&mut self, s: &StepperState) -> Result<(), Error> {
        if s.w.len() != self.model.n {
            return Err(Error::field(
                "state",
                format!("has {} modal states, this model {}", s.w.len(), self.model.n),
            ));
        }
        self.state.clone_from(s);
        Ok(())
    }

    fn rot(&self) -> C64 {
        match &self.model.excitation {
            Some(_) if self.rot_memo.0 == self.state.t => self.rot_memo.1,
            Some(s) => portable::cis(s.phase(self.state.t)),
            None => C64::new(1.0, 0.0),
        }
    }

    /// The energies `[in, out, diss]` now, given the output rows now
    /// ([`Stepper::rows`]): what [`Stepper::outputs`] gives, without
    /// computing the rows twice.
    pub fn energies_at(&self, rows: &[f64; ROWS]) -> [f64; 3] {
        let (e_in, e_out) = self.open_segment_terms(rows);
        let (e_in, e_out) = (self.state.e_in + e_in, self.state.e_out + e_out);
        [e_in, e_out, self.dissipation(e_in, e_out, rows)]
    }

    /// `E_diss = E_in − E_out − S + K` ([`StepperState::diss_offset`]) for
    /// the energies in and out and the rows now.
    fn dissipation(&self, e_in: f64, e_out: f64, rows: &[f64; ROWS]) -> f64 {
        e_in - e_out - self.model.stored_energy(rows) + self.state.diss_offset
    }

    /// The output rows now (v_S, v_C, e, ė, q_S, q_C; see
    /// [`ROW_OFFSETS`]) for the held input.
    pub fn rows(&self) -> [f64; ROWS] {
        self.current_rows()
    }

    /// [`Stepper::rows`] into `out`.
    pub fn rows_into(&self, out: &mut [f64; ROWS]) {
        self.model
            .rows(&self.state.w, &self.state.u, &self.state.r, self.rot(), out);
    }

    fn current_rows(&self) -> [f64; ROWS] {
        let mut y = [0.0; ROWS];
        self.model
            .rows(&self.state.w, &self.state.u, &self.state.r, self.rot(), &mut y);
        y
    }

    fn stored_energy(&self) -> f64 {
        self.model.stored_energy(&self.current_rows())
    }

    fn open_segment(&mut self) {
        self.state.vo_mark = self.model.quad_out(&self.state.w);
        let y = self.current_rows();
        self.state.qs_mark = std::array::from_fn(|i| y[R_QS + i]);
        self.state.qc_mark = std::array::from_fn(|i| y[R_QC + i]);
    }

    fn close_segment(&mut self) {
        let (e_in, e_out) = self.open_segment_terms(&self.current_rows());
        self.state.e_in += e_in;
        self.state.e_out += e_out;
    }

    /// The telescoping energy terms of the open segment (constant input):
    /// `u·Δq_S` into the source, `V_out(w_start) − V_out(w) + F_u·Δq_C`
    /// into the foundation.
    fn open_segment_terms(&self, y: &[f64; ROWS]) -> (f64, f64) {
        let m = &self.model;
        let st = &self.state;
        let fu = m.static_joint_force(&st.u);
        let mut e_in = 0.0;
        let mut e_out = st.vo_mark - m.quad_out(&st.w);
        for i in 0..6 {
            e_in += st.u[i] * (y[R_QS + i] - st.qs_mark[i]);
            e_out += fu[i] * (y[R_QC + i] - st.qc_mark[i]);
        }
        (e_in, e_out)
    }

    /// Changes the held external wrench from now on (its rate to 0).
    pub fn set_input(&mut self, u: [f64; 6]) {
        self.set_input_rate(u, [0.0; 6]);
    }

    /// Changes the external wrench from now on to `u + r τ` (first-order
    /// hold: `r` stays until set again): the modal deviation shifts by
    /// `A_z⁻¹B_z Δu + A_z⁻²B_z Δr`, the particular solution of the ramp
    /// being `−A_z⁻¹B_z u(τ) − A_z⁻²B_z r`.
    pub fn set_input_rate(&mut self, u: [f64; 6], r: [f64; 6]) {
        if u == self.state.u && r == self.state.r {
            return;
        }
        self.close_segment();
        for i in 0..self.model.n {
            let mut s = 0.0;
            for j in 0..6 {
                s += self.model.AinvB[(i, j)] * (u[j] - self.state.u[j])
                    + self.model.A2B[(i, j)] * (r[j] - self.state.r[j]);
            }
            self.state.w[i] += s;
        }
        self.state.u = u;
        self.state.r = r;
        self.open_segment();
    }

    fn slot(&mut self, h: f64) -> usize {
        self.clock += 1;
        if let Some(k) = self.cache.iter().position(|c| c.h == h) {
            self.cache[k].used = self.clock;
            return k;
        }
        let k = (0..CACHE_SLOTS).min_by_key(|&k| self.cache[k].used).expect("slots");
        let fresh = self.model.coefficients(h);
        let slot = &mut self.cache[k];
        slot.h = fresh.h;
        for (to, from) in slot.e.iter_mut().zip(&fresh.e) {
            to.copy_from_slice(from);
        }
        slot.c_io.as_mut_slice().copy_from_slice(fresh.c_io.as_slice());
        slot.i1.copy_from_slice(&fresh.i1);
        slot.used = self.clock;
        k
    }

    /// Advances by `h > 0` seconds under the held input, exactly.
    /// Allocation-free for a step size among the last four used.
    pub fn step(&mut self, h: f64) {
        debug_assert!(h > 0.0);
        let k = self.slot(h);
        let ramp = self.state.r != [0.0; 6];
        if ramp {
            // the step is a segment of its own: the telescoping terms hold
            // for a constant input, and the input changes over the step
            self.close_segment();
            self.open_segment();
            self.ramp_terms(k, h);
        }
        let memo = self.rot_memo;
        let c = &self.cache[k];
        let st = &mut self.state;
        if let Some(ex) = &self.model.excitation {
            // cross terms against the transient, with the phase of the step start
            let rot = if memo.0 == st.t {
                memo.1
            } else {
                portable::cis(ex.phase(st.t))
            };
            let [ci_re, ci_im, co_re, co_im] = self.model.kernels.dot4(c.c_io.as_slice(), &st.w);
            let (ci, co) = (C64::new(ci_re, ci_im), C64::new(co_re, co_im));
            st.e_in += (rot * ci).re;
            st.e_out += (rot * co).re;
            // steady × steady, analytic: ∫ Re(A e^{jΩt}) Re(B e^{jΩt}) dt
            let t1 = st.t + h;
            let two = 2.0 * ex.omega;
            // e^{2jΩt} at both ends as the squares of e^{jΩt}: one sine and
            // cosine fewer per step
            let rot1 = portable::cis(ex.phase(t1));
            self.rot_memo = (t1, rot1);
            let osc = (rot1 * rot1 - rot * rot) / C64::new(0.0, two);
            // a cos Ωt · Re(V e^{jΩt}) = ½Re(aV) + ½Re(aV e^{2jΩt})
            st.e_in += 0.5 * ex.av.re * h + 0.5 * (ex.av * osc).re;
            st.e_out += 0.5 * ex.fv_h.re * h + 0.5 * (ex.fv_s * osc).re;
        }
        // w ← e^{A_z h} w (a tridiagonal product into the spare vector, which
        // then becomes w); what has decayed below DECAYED becomes 0
        self.model.kernels.tridiagonal(&c.e, &st.w, &mut self.scratch);
        for x in self.scratch.iter_mut() {
            *x = if x.abs() < DECAYED { 0.0 } else { *x };
        }
        std::mem::swap(&mut st.w, &mut self.scratch);
        st.t += h;
        if ramp {
            for j in 0..6 {
                st.u[j] += st.r[j] * h;
            }
        }
    }

    /// The energy terms a ramping input adds over a step of `h` from now
    /// (the segment just opened): with `u(τ) = u + r τ` the state is
    /// `z = w − A⁻¹B u(τ) − A⁻²B r + Re(Z e^{jΩt})`, so every row gains the
    /// constant `−RA2B r` (a velocity, an elongation rate, a force offset:
    /// `v_r`, `ė_r`, `F_r`), and `∫ u(τ)·q̇_S = u(h)·Δq_S + h r·q_S(0) −
    /// r·∫q_S` (the same with the static joint force for `q_C`). What is
    /// not the held-input terms of [`Stepper::step`] is added here, exactly:
    /// terms linear in `w` through `∫₀ʰ e^{A_z τ} dτ`, the rest analytic.
    fn ramp_terms(&mut self, k: usize, h: f64) {
        let m = self.model.clone();
        let c = &self.cache[k];
        let st = &mut self.state;
        let r = st.r;
        // pw = ∫₀ʰ w(τ) dτ = (∫ e^{A_z τ}) w(0), block by block
        for (b, i1) in m.blocks.iter().zip(&c.i1) {
            match *b {
                Block::Real { offset, .. } => self.scratch[offset] = i1[0] * st.w[offset],
                Block::Pair { offset, .. } => {
                    let (w1, w2) = (st.w[offset], st.w[offset + 1]);
                    self.scratch[offset] = i1[0] * w1 + i1[1] * w2;
                    self.scratch[offset + 1] = i1[2] * w1 + i1[3] * w2;
                }
            }
        }
        let pw = &self.scratch;
        let row = |r0: usize, i: usize| -> f64 {
            let rs = m.R.as_slice();
            (0..m.n).map(|j| rs[j * ROWS + r0 + i] * pw[j]).sum()
        };
        // the constant offsets of the ramp, −RA2B r
        let off = |r0: usize, i: usize| -> f64 { -(0..6).map(|j| m.RA2B[(r0 + i, j)] * r[j]).sum::<f64>() };
        let v_r: [f64; 6] = std::array::from_fn(|i| off(R_VS, i));
        let vc_r: [f64; 6] = std::array::from_fn(|i| off(R_VC, i));
        let f_r: [f64; 6] = std::array::from_fn(|i| m.joint_force_of(i, |r0| off(r0, 0)));
        let fu_rate = m.static_joint_force(&r);
        // ∫ of the steady phasors over the step: Re(X e^{jΩt} φ₁(jΩ, h))
        let steady = m
            .excitation
            .as_ref()
            .map(|ex| (ex, portable::cis(ex.phase(st.t)) * phi1(C64::new(0.0, ex.omega), h)));
        let int_steady = |x: C64| steady.map(|(_, p)| (x * p).re).unwrap_or(0.0);
        let mut e_in = 0.0;
        let mut e_out = 0.0;
        // ∫ u(τ) dτ over the step
        let iu: [f64; 6] = std::array::from_fn(|j| st.u[j] * h + 0.5 * r[j] * h * h);
        for i in 0..6 {
            // ∫ q_S and ∫ q_C over the step
            let mut int_qs = row(R_QS, i);
            let mut int_qc = row(R_QC, i);
            for j in 0..6 {
                int_qs -= m.RAB[(R_QS + i, j)] * iu[j] + m.RA2B[(R_QS + i, j)] * r[j] * h;
                int_qc -= m.RAB[(R_QC + i, j)] * iu[j] + m.RA2B[(R_QC + i, j)] * r[j] * h;
            }
            if let Some((ex, _)) = steady {
                int_qs += int_steady(ex.Y[R_QS + i]);
                int_qc += int_steady(ex.Y[R_QC + i]);
            }
            e_in += h * r[i] * st.qs_mark[i] - r[i] * int_qs;
            e_out += h * fu_rate[i] * st.qc_mark[i] - fu_rate[i] * int_qc;
            // F_r·v_w + F_w·v_r + F_r·v_r
            let fw: f64 = {
                let rf = |j: usize| m.joint_force_of(i, |r0| m.R[(r0, j)]);
                (0..m.n).map(|j| rf(j) * pw[j]).sum()
            };
            e_out += f_r[i] * row(R_VC, i) + vc_r[i] * fw + f_r[i] * vc_r[i] * h;
            if let Some((ex, _)) = steady {
                e_in += ex.a[i] * v_r[i] * int_steady(C64::new(1.0, 0.0));
                e_out += f_r[i] * int_steady(ex.Y[R_VC + i]) + vc_r[i] * int_steady(ex.fc[i]);
            }
        }
        st.e_in += e_in;
        st.e_out += e_out;
    }

    /// Energy stored in the source and the limbs since the start,
    /// `Δ(½ v_Sᵀ M_S v_S + ½ Σ k_i e_i²)` (`+ ½ xᵀ K_g x` with the preload
    /// stiffness): by the power balance of source and
    /// limbs it equals energy.in − energy.out − energy.diss.
    pub fn stored_energy_gain(&self) -> f64 {
        self.stored_energy() - self.state.stored0
    }

    /// Sensor values at the current time (allocation-free): the
    /// accelerations of [`Stepper::accelerations_now`] under the held input
    /// and the internal excitation.
    pub fn sample(&self) -> Sample {
        let m = &self.model;
        let (f, rate) = self.excitation_now(&self.state.u);
        let mut y = [0.0; ROWS];
        let mut s = Sample::default();
        (s.source_acceleration, s.joint_acceleration) = self.rows_and_accelerations(&f, &rate, &mut y);
        for i in 0..6 {
            s.source_velocity[i] = y[R_VS + i];
            s.joint_velocity[i] = y[R_VC + i];
            s.joint_force[i] = m.joint_force_at(i, &y);
        }
        s
    }

    /// [`TimeDomainModel::accelerations`] of the total state now, for the
    /// total wrench `f` acting now and its rate `fd`, from the modal
    /// deviation directly: `R_v A_z z = R_v A_z w − R_v A_z (A_z⁻¹B_z u +
    /// A_z⁻²B_z r) + Re(R_v A_z Z e^{jΩt})` (allocation-free; no z formed).
    pub fn accelerations_now(&self, f: &[f64; 6], fd: &[f64; 6]) -> ([f64; 6], [f64; 6]) {
        self.rows_and_accelerations(f, fd, &mut [0.0; ROWS])
    }

    /// The total wrench `u + a cos Ωt` for the held input `u` and the
    /// excitation's rate `−a Ω sin Ωt`, now: [`TimeDomainModel::total_wrench`]
    /// and [`TimeDomainModel::excitation_rate`] at the stepper's time, from
    /// the `e^{jΩt}` the last step ended on (one sine and cosine fewer).
    pub fn excitation_now(&self, u: &[f64; 6]) -> ([f64; 6], [f64; 6]) {
        match &self.model.excitation {
            Some(ex) => {
                let rot = self.rot();
                (
                    std::array::from_fn(|i| u[i] + ex.a[i] * rot.re),
                    std::array::from_fn(|i| -ex.a[i] * ex.omega * rot.im),
                )
            }
            None => (*u, [0.0; 6]),
        }
    }

    /// The output rows now into `rows` ([`Stepper::rows`]) and the
    /// accelerations ([`Stepper::accelerations_now`]), in one pass over the
    /// rows.
    pub fn rows_and_accelerations(&self, f: &[f64; 6], fd: &[f64; 6], rows: &mut [f64; ROWS]) -> ([f64; 6], [f64; 6]) {
        let m = &self.model;
        let a = m.rows_and_rates(&self.state.w, &self.state.u, &self.state.r, self.rot(), rows);
        m.with_feedthrough(a, f, fd)
    }

    /// The outputs at the current time (computed on demand, allocation-free).
    pub fn outputs(&self) -> Outputs {
        self.outputs_with(true)
    }

    /// The outputs, with the energies only if `energies` (they are most of
    /// the cost: a quadratic form of the modal state); without, the
    /// energy fields are NaN.
    pub fn outputs_with(&self, energies: bool) -> Outputs {
        let rot = self.rot();
        let m = &self.model;
        let y = self.current_rows();
        let mut o = Outputs::default();
        for i in 0..6 {
            o.source_velocity[i] = y[R_VS + i];
            o.joint_velocity[i] = y[R_VC + i];
            o.axial_force[i] = m.k[i] * y[R_E + i] + m.c[i] * y[R_ED + i];
            o.joint_force[i] = m.joint_force_at(i, &y);
        }
        let fs: [f64; 6] = match &m.excitation {
            Some(ex) => std::array::from_fn(|i| self.state.u[i] + ex.a[i] * rot.re),
            None => self.state.u,
        };
        o.power_in = (0..6).map(|i| fs[i] * o.source_velocity[i]).sum();
        o.power_out = (0..6).map(|i| o.joint_force[i] * o.joint_velocity[i]).sum();
        o.power_dissipated = (0..6).map(|i| m.c[i] * y[R_ED + i] * y[R_ED + i]).sum();
        if !energies {
            o.energy_in = f64::NAN;
            o.energy_dissipated = f64::NAN;
            o.energy_out = f64::NAN;
            return o;
        }
        // the open segment's telescoping terms, closed virtually
        let (e_in, e_out) = self.open_segment_terms(&y);
        o.energy_in = self.state.e_in + e_in;
        o.energy_out = self.state.e_out + e_out;
        o.energy_dissipated = self.dissipation(o.energy_in, o.energy_out, &y);
        o
    }
}

/// The scale of each modal coordinate: the largest of its static response
/// to a unit input and its steady amplitude under the internal excitation
/// (1 where both vanish), for an integrator's absolute tolerances.
fn modal_nominals(AinvB: &DMatrix<f64>, steady: Option<&DVector<C64>>) -> Vec<f64> {
    (0..AinvB.nrows())
        .map(|i| {
            let mut s = AinvB.row(i).iter().fold(0.0f64, |m, x| m.max(x.abs()));
            if let Some(Z) = steady {
                s = s.max(portable::norm(Z[i]));
            }
            if s > 0.0 && s.is_finite() { s } else { 1.0 }
        })
        .collect()
}

/// The realisation in total modal coordinates `z` (`x = T z`), for Model
/// Exchange and Jacobians: `ż = A_z z + B_z F_S(t)`, output rows
/// `y = R z + Ru F_S(t)`, `F_S(t) = u + a cos Ωt` (docs/model.md §5).
impl TimeDomainModel {
    /// The total source wrench `u + a cos Ωt` at time `t`.
    pub fn total_wrench(&self, u: &[f64; 6], t: f64) -> [f64; 6] {
        match &self.excitation {
            Some(ex) => {
                let c = portable::cos(ex.phase(t));
                std::array::from_fn(|i| u[i] + ex.a[i] * c)
            }
            None => *u,
        }
    }

    /// `d/dt` of the internal excitation at `t`, `−a Ω sin Ωt`.
    pub fn excitation_rate(&self, t: f64) -> [f64; 6] {
        match &self.excitation {
            Some(ex) => {
                let s = portable::sin(ex.phase(t));
                std::array::from_fn(|i| -ex.a[i] * ex.omega * s)
            }
            None => [0.0; 6],
        }
    }

    /// `ż = A_z z + B_z f` for the total wrench `f`.
    pub fn modal_rate(&self, z: &[f64], f: &[f64; 6], out: &mut [f64]) {
        self.kernels
            .modal_rate(&self.az_tridiagonal, self.Bz.as_slice(), &z[..self.n], f, out);
    }

    /// The output rows `R z + Ru f` for the total wrench `f`, in the
    /// order v_S, v_C, e, ė, q_S, q_C (6 each).
    pub fn total_rows(&self, z: &[f64], f: &[f64; 6], out: &mut [f64; ROWS]) {
        let mut b = [0.0; 24];
        self.kernels.rows(self.base_rows.as_slice(), &z[..self.n], &mut b);
        self.add_feedthrough(&mut b, f);
        self.derive_rows(&b, out);
    }

    fn add_feedthrough(&self, b: &mut [f64; 24], f: &[f64; 6]) {
        for j in 0..6 {
            if f[j] != 0.0 {
                for r in 0..24 {
                    b[r] += self.base_feed[j][r] * f[j];
                }
            }
        }
    }

    /// The three powers `[p_in, p_out, p_diss]` at total modal state `z`
    /// under the total wrench `f` (docs/model.md §5): `F_S·v_S`, `F_C·v_C`,
    /// `Σ c_i ė_i²`. Allocation-free; one 20-row matrix-vector product (ė from
    /// the velocity rows, `J_S v_S − D v_C`).
    pub fn powers(&self, z: &[f64], f: &[f64; 6]) -> [f64; 3] {
        let mut r = [0.0f64; POWER_ROWS];
        self.kernels.gemv_add(self.power_rows.as_slice(), &z[..self.n], &mut r);
        self.kernels.gemv_add(&self.power_feed, f, &mut r);
        let mut ed: [f64; 6] = std::array::from_fn(|i| -self.d[i] * r[6 + i]);
        for (k, col) in self.js_cols.iter().enumerate() {
            for i in 0..6 {
                ed[i] += col[i] * r[k];
            }
        }
        let mut p = [0.0; 3];
        for i in 0..6 {
            let ed = ed[i];
            p[0] += f[i] * r[i];
            p[1] += r[12 + i] * r[6 + i];
            p[2] += self.c[i] * ed * ed;
        }
        p
    }

    /// The accelerations of the source at c and of the joints
    /// (transverse), `R_v ż + Ru_v ḟ` with `ż = A_z z + B_z f`, the
    /// direct part `R_v B_z f` taken from the physical realisation
    /// (`V_x B f`, docs/model.md §5). For the rates of the accelerations pass
    /// `(ż, ḟ, f̈)` for `(z, f, ḟ)`.
    pub fn accelerations(&self, z: &[f64], f: &[f64; 6], fd: &[f64; 6]) -> ([f64; 6], [f64; 6]) {
        // R_v A_z z on the twelve velocity rows (allocation-free; the 24
        // rows the same pass gives are not needed here)
        let (mut b, mut a) = ([0.0f64; 24], [0.0f64; 12]);
        self.kernels.rows_and_rates(
            self.base_rows.as_slice(),
            &self.az_tridiagonal,
            &z[..self.n],
            &mut b,
            &mut a,
        );
        self.with_feedthrough(a, f, fd)
    }

    /// The accelerations of `R_v A_z z` (12 rows): with the wrench's and
    /// its rate's feedthrough, split into source and joints.
    fn with_feedthrough(&self, mut a: [f64; 12], f: &[f64; 6], fd: &[f64; 6]) -> ([f64; 6], [f64; 6]) {
        for j in 0..6 {
            if f[j] != 0.0 {
                for r in 0..12 {
                    a[r] += self.acc_feed[j][r] * f[j];
                }
            }
            if fd[j] != 0.0 {
                for r in 0..12 {
                    a[r] += self.ru_v[j][r] * fd[j];
                }
            }
        }
        (std::array::from_fn(|i| a[i]), std::array::from_fn(|i| a[6 + i]))
    }

    /// The physical first-order state `x = T z` (docs/model.md §5:
    /// `[q_a; v_a; q_b]`) of the total modal state `z`.
    pub fn to_physical(&self, z: &[f64]) -> Vec<f64> {
        (&self.t_matrix * DVector::from_column_slice(z)).as_slice().to_vec()
    }

    /// The total modal state `z = T⁻¹ x` of the physical state `x`.
    pub fn from_physical(&self, x: &[f64]) -> Vec<f64> {
        (&self.t_inverse * DVector::from_column_slice(x)).as_slice().to_vec()
    }

    /// Scales of the modal coordinates (see `modal_nominals`).
    pub fn nominals(&self) -> &[f64] {
        &self.nominal
    }

    /// The diagonal of the source's mass matrix `[m, m, m, Jx, Jy, Jz]`.
    pub fn source_mass(&self) -> [f64; 6] {
        self.ms
    }

    /// `d²/dt²` of the internal excitation at `t`, `−a Ω² cos Ωt`.
    pub fn excitation_acceleration(&self, t: f64) -> [f64; 6] {
        match &self.excitation {
            Some(ex) => {
                let c = portable::cos(ex.phase(t));
                std::array::from_fn(|i| -ex.a[i] * ex.omega * ex.omega * c)
            }
            None => [0.0; 6],
        }
    }

    /// Limb stiffnesses, dampings and `S_iz` the rows combine with.
    pub fn limb_constants(&self) -> ([f64; 6], [f64; 6], [f64; 6]) {
        (self.k, self.c, self.d)
    }

    /// The mean power of the internal excitation's steady state, W (0
    /// without excitation).
    pub fn steady_power(&self) -> f64 {
        match &self.excitation {
            Some(ex) => 0.5 * (0..6).map(|i| (ex.Y[R_VS + i] * ex.a[i]).re).sum::<f64>(),
            None => 0.0,
        }
    }
}

/// Row offsets of [`TimeDomainModel::total_rows`]: v_S, v_C, e, ė, q_S, q_C.
pub const ROW_OFFSETS: [usize; 6] = [R_VS, R_VC, R_E, R_ED, R_QS, R_QC];

/// Number of output rows of [`TimeDomainModel::total_rows`].
pub const N_ROWS: usize = ROWS;

impl Stepper {
    /// The total modal state `z = w − A_z⁻¹B_z u + Re(Z e^{jΩt})` now.
    pub fn total_state(&self, z: &mut [f64]) {
        let m = &self.model;
        let n = m.n;
        z[..n].copy_from_slice(&self.state.w);
        // column by column, skipping the inputs that are zero
        let (a, a2) = (m.AinvB.as_slice(), m.A2B.as_slice());
        for j in 0..6 {
            let (u, r) = (self.state.u[j], self.state.r[j]);
            if u != 0.0 || r != 0.0 {
                for ((zi, a), a2) in z[..n]
                    .iter_mut()
                    .zip(&a[j * n..(j + 1) * n])
                    .zip(&a2[j * n..(j + 1) * n])
                {
                    *zi -= a * u + a2 * r;
                }
            }
        }
        if let Some(ex) = &m.excitation {
            let rot = self.rot();
            for (zi, x) in z[..n].iter_mut().zip(ex.Z.iter()) {
                *zi += x.re * rot.re - x.im * rot.im;
            }
        }
    }

    /// Takes the total modal state `z`, held wrench `u` and the energies
    /// `[in, out, diss]` accumulated so far (the inverse of
    /// [`Stepper::total_state`] and [`Stepper::outputs`]'s energies).
    pub fn load_total_state(&mut self, z: &[f64], u: [f64; 6], energies: [f64; 3]) -> Result<(), Error> {
        let m = self.model.clone();
        if z.len() != m.n {
            return Err(Error::field(
                "state",
                format!("has {} modal states, this model {}", z.len(), m.n),
            ));
        }
        let rot = self.rot();
        for i in 0..m.n {
            let mut s = z[i];
            for j in 0..6 {
                s += m.AinvB[(i, j)] * u[j];
            }
            if let Some(ex) = &m.excitation {
                s -= (ex.Z[i] * rot).re;
            }
            self.state.w[i] = s;
        }
        self.state.u = u;
        self.state.r = [0.0; 6];
        self.open_segment();
        // right after a segment opens its telescoping terms vanish
        self.state.e_in = energies[0];
        self.state.e_out = energies[1];
        // E_diss carried over: the balance's constant for this model now
        self.state.diss_offset = energies[2] - energies[0] + energies[1] + self.stored_energy();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phi1_is_accurate_near_zero_and_far() {
        let h = 0.01;
        // tiny |s h|: (e^{sh} − 1)/s → h (1 + sh/2)
        let s = C64::new(1e-9, 2e-9);
        let approx = h * (1.0 + s * h * 0.5);
        assert!((phi1(s, h) - approx).norm() < 1e-15 * h);
        for s in [C64::new(-3.0, 40.0), C64::new(0.5, -7.0), C64::new(-200.0, 0.0)] {
            let exact = ((s * h).exp() - 1.0) / s;
            assert!((phi1(s, h) - exact).norm() < 1e-13 * exact.norm());
        }
    }

    fn paper_excited(frequency_hz: f64) -> std::sync::Arc<TimeDomainModel> {
        let model = Model::new(&crate::IsolatorConfig::paper()).expect("paper preset");
        let ex = CosineExcitation {
            frequency_hz,
            amplitude: [1.0, 0.0, 1.0, 0.0, 1.0, 0.0],
        };
        std::sync::Arc::new(TimeDomainModel::new(&model, Some(ex)).expect("realisation"))
    }

    #[test]
    fn the_rows_derived_from_the_base_rows_are_the_realisations_rows() {
        // e = J_S q_S − D q_C and ė = J_S v_S − D v_C against the rows of
        // the realisation itself (L P_q, L V_x through T), with the plate's
        // joint DOFs and without (the joints on the modes), at a random
        // modal state
        use crate::config::FoundationKind;
        let mut no_residual = crate::IsolatorConfig::paper();
        if let FoundationKind::ClampedPlate(p) = &mut no_residual.foundation.kind {
            p.residual_flexibility = false;
        }
        for cfg in [crate::IsolatorConfig::paper(), no_residual] {
            let td = TimeDomainModel::new(&Model::new(&cfg).expect("model"), None).expect("realisation");
            let n = td.n;
            let z: Vec<f64> = (0..n).map(|j| ((7 * j + 3) as f64).sin() * td.nominal[j]).collect();
            let mut rows = [0.0; ROWS];
            td.total_rows(&z, &[0.0; 6], &mut rows);
            for r in 0..ROWS {
                let terms = (0..n).map(|j| td.R[(r, j)] * z[j]);
                let (direct, scale) = terms.fold((0.0, 0.0), |(s, a), x: f64| (s + x, a + x.abs()));
                assert!(
                    (rows[r] - direct).abs() <= 1e-12 * scale,
                    "row {r}: {} against {direct} (scale {scale:.3e})",
                    rows[r]
                );
            }
        }
    }

    #[test]
    fn the_excitation_phase_is_periodic_and_reduced_however_long_the_run() {
        let td = paper_excited(128.0);
        let ex = td.excitation.as_ref().expect("excited");
        for t in [0.001, 0.37, 1e3 + 0.001, 1e6 + 0.001] {
            let p = ex.phase(t);
            assert!(p.abs() <= std::f64::consts::PI, "t = {t}: phase {p}");
            // 128 Hz: a whole number of cycles in 1e3 s and 1e6 s, so the phase
            // at 1e6 + 0.001 s is that at 0.001 s, to the resolution of t
            // there (1.2e-10 s: 1e-7 rad at 128 Hz)
            // against Ω t wrapped into [−π, π) directly, exact enough where Ω t
            // is small; at the long times against the phase of t's fraction
            let pi = std::f64::consts::PI;
            let small = if t < 1.0 {
                (ex.omega * t + pi).rem_euclid(std::f64::consts::TAU) - pi
            } else {
                ex.phase(t.fract())
            };
            let tol = 1e-15 * 128.0 * t * std::f64::consts::TAU + 1e-15;
            assert!((p - small).abs() <= tol.max(4e-15), "t = {t}: {p} against {small}");
            assert!(
                (portable::cos(p) - portable::cos(ex.omega * t)).abs() <= 1e-7,
                "t = {t}"
            );
        }
    }

    #[test]
    fn a_decayed_transient_leaves_zeros_not_subnormal_numbers() {
        // from rest, without the steady start: the transient decays with
        // every pole, the fast ones by e^{-σh} ~ 1e-20 per step
        let td = paper_excited(120.0);
        let mut s = Stepper::new(td, 0.0, [0.0; 6], false);
        let mut zeros = 0;
        for k in 0..4000 {
            s.step(0.25);
            for (i, x) in s.state().w.iter().enumerate() {
                assert!(
                    *x == 0.0 || x.abs() >= crate::modal::DECAYED,
                    "step {k}: w[{i}] = {x:e} kept instead of set to 0"
                );
            }
            zeros = s.state().w.iter().filter(|x| **x == 0.0).count();
        }
        assert!(zeros > 0, "no coordinate decayed in 1000 s");
        let o = s.outputs();
        assert!(o.energy_dissipated.is_finite() && o.energy_dissipated > 0.0);
    }
}
