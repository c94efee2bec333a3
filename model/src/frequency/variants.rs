//! Many designs on one frequency grid: the powers and the power
//! transmissibility of variants of a base isolator, with what a variant
//! does not change assembled once.
//!
//! A variant that keeps the base's foundation and bottom joints takes the
//! base's foundation substructure (the plate's modes and their shapes at
//! the joints, [`Model::sharing`]); one that also keeps its joint masses
//! takes the base's foundation mobility γ (Eq. 28 with the joint masses),
//! evaluated once per frequency for all of them. Either way each variant's
//! results are those of its own [`Model::new`] and [`Model::solve`], to the
//! bit: sharing saves work, it changes no number. A variant of the massless
//! limbs' springs alone goes further (the springs' kernel below, docs/model.md
//! §4.3): its results agree with its own solve to round-off, not to the bit.

use crate::C64;
use crate::config::IsolatorConfig;
use crate::error::Error;
use crate::system::{LimbModel, Model, Response};
use nalgebra::{Matrix6, Vector6};

/// The four numbers a variant study keeps per frequency: `P_in` (Eq. 38),
/// `P_out` (Eq. 39), `P_diss` and `T_P = P_out / P_in`, W and 1.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Powers {
    /// Power into the source, W.
    pub power_in: f64,
    /// Power into the foundation, W.
    pub power_out: f64,
    /// Power dissipated in the limbs, W.
    pub power_dissipated: f64,
    /// Power transmissibility.
    pub transmissibility: f64,
}

impl From<&Response> for Powers {
    fn from(r: &Response) -> Self {
        Powers {
            power_in: r.power_in,
            power_out: r.power_out,
            power_dissipated: r.power_dissipated,
            transmissibility: r.transmissibility,
        }
    }
}

/// A base model, a frequency grid and a source wrench, with what the
/// variants share evaluated once: the base's foundation mobility γ at every
/// frequency and, for variants of the massless limbs' springs alone, the
/// rest of the coupled system (the springs' kernel below).
#[derive(Debug, Clone)]
pub struct Shared {
    base: Model,
    freqs: Vec<f64>,
    omegas: Vec<f64>,
    force: Vector6<C64>,
    /// γ at each frequency (none with the preload's stiffness, whose dual
    /// assembly evaluates its own).
    gamma: Option<Vec<Matrix6<C64>>>,
    /// The springs' kernel's blocks of [`LANES`] frequencies (none unless
    /// every limb of the base is massless and there is no preload stiffness).
    blocks: Option<Vec<Block>>,
}

impl Shared {
    /// The base, the grid and the wrench; errors: a frequency that is not
    /// finite and positive (named `frequencies[k]`), a wrench that is not
    /// finite, a foundation singular at a frequency.
    pub fn new(base: Model, freqs: &[f64], force: &Vector6<C64>) -> Result<Shared, Error> {
        let omegas = freqs
            .iter()
            .enumerate()
            .map(|(k, &f)| Model::omega(f).map_err(|e| Error::field(format!("frequencies[{k}]"), e.reason)))
            .collect::<Result<Vec<_>, _>>()?;
        crate::system::check_force(force)?;
        // a modal foundation is solved through its projection per model
        let modal = matches!(base.foundation, crate::system::Foundation::Modal(_));
        let gamma = match base.preload {
            Some(_) => None,
            None if modal => None,
            None => Some(
                omegas
                    .iter()
                    .map(|&w| base.foundation_mobility(w))
                    .collect::<Result<Vec<_>, _>>()?,
            ),
        };
        let springs = base.preload.is_none() && base.limbs.iter().all(|l| l.model == LimbModel::SpringDamper);
        let blocks = match &gamma {
            Some(gamma) if springs => Some(blocks(&base, &omegas, gamma, force)),
            _ => None,
        };
        Ok(Shared {
            base,
            freqs: freqs.to_vec(),
            omegas,
            force: *force,
            gamma,
            blocks,
        })
    }

    /// The base model.
    pub fn base(&self) -> &Model {
        &self.base
    }

    /// The grid, Hz.
    pub fn frequencies(&self) -> &[f64] {
        &self.freqs
    }

    /// The model of a variant's description, sharing the base's foundation
    /// where it can ([`Model::sharing`]).
    pub fn model(&self, config: &IsolatorConfig) -> Result<Model, Error> {
        Model::sharing(config, &self.base)
    }

    /// The response of `model` to the wrench at each frequency of the grid,
    /// passed to `visit` with the frequency's index; with γ shared when
    /// `model` has the base's foundation and joint masses and neither has
    /// the preload's stiffness. Stops at the first error. Each response is
    /// `model`'s own [`Model::solve`] to the bit.
    pub fn each(&self, model: &Model, mut visit: impl FnMut(usize, &Response)) -> Result<(), Error> {
        match &self.gamma {
            Some(gamma) if model.preload.is_none() && model.same_foundation_as(&self.base) => {
                for (k, (&f, &w)) in self.freqs.iter().zip(&self.omegas).enumerate() {
                    visit(k, &model.solve_with_gamma(f, w, &self.force, &gamma[k])?);
                }
            }
            _ => {
                model.solve_each(&self.freqs, &self.force, |k, r| {
                    visit(k, &r?);
                    Ok(())
                })?;
            }
        }
        Ok(())
    }

    /// Whether `config` differs from the base's description in its limbs'
    /// stiffness and damping alone, every limb massless and no preload
    /// stiffness: the variants of the springs' kernel.
    pub fn springs_only(&self, config: &IsolatorConfig) -> bool {
        if self.blocks.is_none() || config.limbs.iter().any(|l| l.mass != 0.0) {
            return false;
        }
        let mut probe = config.clone();
        for (p, b) in probe.limbs.iter_mut().zip(&self.base.config.limbs) {
            p.stiffness = b.stiffness;
            p.damping = b.damping;
        }
        probe == self.base.config
    }

    /// The powers of `config`'s variant over the grid into `out` (one slot
    /// per frequency). A variant of the springs alone ([`Shared::springs_only`])
    /// takes the springs' kernel: its powers agree with its own model's
    /// [`Model::solve`] to round-off (not to the bit: the sums run in
    /// another order); any other variant is its own model's solve to the bit.
    pub fn powers_into(&self, config: &IsolatorConfig, out: &mut [Powers]) -> Result<(), Error> {
        assert_eq!(out.len(), self.freqs.len(), "one output slot per frequency");
        match &self.blocks {
            Some(blocks) if self.springs_only(config) => self.springs_into(blocks, config, out),
            _ => {
                let model = self.model(config)?;
                self.each(&model, |k, r| out[k] = Powers::from(r))
            }
        }
    }

    /// The springs' kernel over every block; a frequency whose result fails
    /// the power balance (the elimination without pivoting was not good
    /// enough there, see [`springs_block`]) is solved again by the variant's
    /// own model.
    fn springs_into(&self, blocks: &[Block], config: &IsolatorConfig, out: &mut [Powers]) -> Result<(), Error> {
        let k: [f64; 6] = std::array::from_fn(|i| config.limbs[i].stiffness);
        let c: [f64; 6] = std::array::from_fn(|i| config.limbs[i].damping);
        let mut model = None;
        for (b, block) in blocks.iter().enumerate() {
            let powers = springs_block(block, &k, &c);
            for (l, p) in powers.iter().enumerate() {
                let Some(slot) = out.get_mut(b * LANES + l) else { break };
                let lost = p.power_in - p.power_out - p.power_dissipated;
                let balanced = [p.power_in, p.power_out, p.power_dissipated, p.transmissibility]
                    .iter()
                    .all(|x| x.is_finite())
                    && lost.abs() <= BALANCE * p.power_in;
                *slot = if balanced {
                    *p
                } else {
                    let m = match &model {
                        Some(m) => m,
                        None => model.insert(self.model(config)?),
                    };
                    let i = b * LANES + l;
                    let gamma = &self.gamma.as_ref().expect("the kernel has γ")[i];
                    Powers::from(&m.solve_with_gamma(self.freqs[i], self.omegas[i], &self.force, gamma)?)
                };
            }
        }
        Ok(())
    }
}

/// Frequencies per block of the springs' kernel: each complex number of a
/// block is held as [`LANES`] real and imaginary parts, one per frequency,
/// so that the kernel's loops run over the lanes in vector registers. The
/// lanes never mix and no operation is fused: every lane's bits are those
/// of the same scalar sequence, on any machine.
pub const LANES: usize = 4;

/// The largest `|P_in − P_out − P_diss| / P_in` the springs' kernel keeps;
/// its elimination without pivoting is stable for these matrices (their
/// Hermitian part is positive semi-definite), and a result this far off
/// balance is solved again with pivoting.
const BALANCE: f64 = 1e-9;

/// Complex numbers of one block, a lane per frequency.
#[derive(Debug, Clone, Copy, Default)]
struct Lanes {
    re: [f64; LANES],
    im: [f64; LANES],
}

impl Lanes {
    #[inline(always)]
    fn mul(self, o: Lanes) -> Lanes {
        let mut r = Lanes::default();
        for l in 0..LANES {
            r.re[l] = self.re[l] * o.re[l] - self.im[l] * o.im[l];
            r.im[l] = self.re[l] * o.im[l] + self.im[l] * o.re[l];
        }
        r
    }

    #[inline(always)]
    fn sub(self, o: Lanes) -> Lanes {
        let mut r = self;
        for l in 0..LANES {
            r.re[l] -= o.re[l];
            r.im[l] -= o.im[l];
        }
        r
    }

    #[inline(always)]
    fn add(self, o: Lanes) -> Lanes {
        let mut r = self;
        for l in 0..LANES {
            r.re[l] += o.re[l];
            r.im[l] += o.im[l];
        }
        r
    }

    #[inline(always)]
    fn recip(self) -> Lanes {
        let mut r = Lanes::default();
        for l in 0..LANES {
            let n = self.re[l] * self.re[l] + self.im[l] * self.im[l];
            r.re[l] = self.re[l] / n;
            r.im[l] = -self.im[l] / n;
        }
        r
    }

    /// The lanes of one complex number per frequency of `values`.
    fn gather(values: impl Fn(usize) -> C64) -> Lanes {
        let mut r = Lanes::default();
        for l in 0..LANES {
            let v = values(l);
            r.re[l] = v.re;
            r.im[l] = v.im;
        }
        r
    }
}

/// What the variants of the springs share at [`LANES`] frequencies: the
/// axial-force equations of the massless limbs (docs/model.md §4, Eq. 29–36
/// with Ξ = I), `(γ_ax + diag y + α22) F_A = −α21 F_S`, without the limbs'
/// flexibilities `y_i = jω/(k_i + jωc_i)`.
#[derive(Debug, Clone)]
struct Block {
    omega: [f64; LANES],
    /// `G = γ_ax + α22 = D γ D + J_S M_S⁻¹ J_Sᵀ / jω`, row-major.
    g: [Lanes; 36],
    /// `γ_ax = D γ D` (the power into the foundation, Eq. 39).
    gax: [Lanes; 36],
    /// `r = −α21 F_S = −J_S M_S⁻¹ F_S / jω`.
    r: [Lanes; 6],
    /// `u = J_S M_S⁻¹ F̄_S / jω`: the power into the source (Eq. 38) is
    /// `½ Re Σ u_i F_A,i`, since `v_S = M_S⁻¹ (F_S + J_Sᵀ F_A) / jω` and the
    /// source's own term `F̄_S M_S⁻¹ F_S / jω` is reactive.
    u: [Lanes; 6],
}

/// The blocks of the grid `omegas` (the last padded with its last frequency).
fn blocks(base: &Model, omegas: &[f64], gamma: &[Matrix6<C64>], force: &Vector6<C64>) -> Vec<Block> {
    let n = omegas.len();
    let minv: [f64; 6] = std::array::from_fn(|k| 1.0 / base.source.M[(k, k)]);
    let jminv = |i: usize, k: usize| base.J_S[(i, k)] * minv[k];
    let d = &base.d;
    (0..n.div_ceil(LANES))
        .map(|b| {
            let at = |l: usize| (b * LANES + l).min(n - 1);
            let inv_jw = |l: usize| C64::new(0.0, -1.0 / omegas[at(l)]);
            let gax: [Lanes; 36] =
                std::array::from_fn(|ij| Lanes::gather(|l| gamma[at(l)][(ij / 6, ij % 6)] * (d[ij / 6] * d[ij % 6])));
            let g = std::array::from_fn(|ij| {
                let q: f64 = (0..6).map(|k| jminv(ij / 6, k) * base.J_S[(ij % 6, k)]).sum();
                gax[ij].add(Lanes::gather(|l| q * inv_jw(l)))
            });
            let r = std::array::from_fn(|i| {
                Lanes::gather(|l| -(0..6).map(|k| force[k] * jminv(i, k)).sum::<C64>() * inv_jw(l))
            });
            let u = std::array::from_fn(|i| {
                Lanes::gather(|l| (0..6).map(|k| force[k].conj() * jminv(i, k)).sum::<C64>() * inv_jw(l))
            });
            Block {
                omega: std::array::from_fn(|l| omegas[at(l)]),
                g,
                gax,
                r,
                u,
            }
        })
        .collect()
}

/// The powers at one block's frequencies for springs `k`, `c`: the limbs'
/// flexibilities on G's diagonal, the 6×6 complex system eliminated without
/// pivoting (the matrix's Hermitian part, `Re γ_ax + diag Re y`, is positive
/// semi-definite: the foundation and the dampers are passive, α22 is
/// reactive), then `P_in = ½ Re Σ u_i F_A,i` (Eq. 38), `P_out = ½ Re F_Aᴴ
/// γ_ax F_A` (Eq. 39 with `F_C = −D F_A` and `v_C = γ F_C`) and
/// `P_diss = ½ Σ c_i |y_i F_A,i|²` (the elongation rate of a massless limb
/// is its force times its flexibility).
fn springs_block(b: &Block, k: &[f64; 6], c: &[f64; 6]) -> [Powers; LANES] {
    let mut a = b.g;
    let mut y = [Lanes::default(); 6];
    for i in 0..6 {
        for l in 0..LANES {
            let w = b.omega[l];
            let wc = w * c[i];
            let den = k[i] * k[i] + wc * wc;
            y[i].re[l] = w * wc / den;
            y[i].im[l] = w * k[i] / den;
        }
        a[7 * i] = a[7 * i].add(y[i]);
    }
    let mut x = b.r;
    let mut inv = [Lanes::default(); 6];
    for p in 0..6 {
        inv[p] = a[7 * p].recip();
        for i in p + 1..6 {
            let m = a[6 * i + p].mul(inv[p]);
            for j in p + 1..6 {
                a[6 * i + j] = a[6 * i + j].sub(m.mul(a[6 * p + j]));
            }
            x[i] = x[i].sub(m.mul(x[p]));
        }
    }
    for i in (0..6).rev() {
        let mut s = x[i];
        for j in i + 1..6 {
            s = s.sub(a[6 * i + j].mul(x[j]));
        }
        x[i] = s.mul(inv[i]);
    }
    let mut out = [Powers::default(); LANES];
    let mut pin = [0.0; LANES];
    let mut pout = [0.0; LANES];
    let mut pdiss = [0.0; LANES];
    for i in 0..6 {
        let mut z = Lanes::default();
        for j in 0..6 {
            z = z.add(b.gax[6 * i + j].mul(x[j]));
        }
        for l in 0..LANES {
            pin[l] += x[i].re[l] * b.u[i].re[l] - x[i].im[l] * b.u[i].im[l];
            pout[l] += x[i].re[l] * z.re[l] + x[i].im[l] * z.im[l];
            let y2 = y[i].re[l] * y[i].re[l] + y[i].im[l] * y[i].im[l];
            let x2 = x[i].re[l] * x[i].re[l] + x[i].im[l] * x[i].im[l];
            pdiss[l] += c[i] * y2 * x2;
        }
    }
    for l in 0..LANES {
        out[l] = Powers {
            power_in: 0.5 * pin[l],
            power_out: 0.5 * pout[l],
            power_dissipated: 0.5 * pdiss[l],
            transmissibility: pout[l] / pin[l],
        };
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{FoundationKind, JointMasses};
    use crate::edit::{Change, edit, limb_springs};
    use test_support::Lcg;

    fn force() -> Vector6<C64> {
        Vector6::from_fn(|k, _| C64::new([1.0, 0.0, 1.0, 0.0, 1.0, 0.0][k], 0.0))
    }

    fn grid() -> Vec<f64> {
        (1..=41).map(|k| 5.0 * k as f64).collect()
    }

    /// Each variant's powers, shared or not, are those of its own model's
    /// solve to the bit, outside the springs' kernel: a joint-mass variant
    /// (plate shared, γ not), a plate variant (nothing shared), one with
    /// the preload's stiffness (the dual assembly) and one with a rod limb.
    #[test]
    fn shared_parts_change_no_bit() {
        let base = IsolatorConfig::paper();
        let freqs = grid();
        let shared = Shared::new(Model::new(&base).unwrap(), &freqs, &force()).unwrap();
        let mut masses = base.clone();
        masses.foundation.joint_masses = JointMasses::None;
        let mut plate = base.clone();
        if let FoundationKind::ClampedPlate(p) = &mut plate.foundation.kind {
            p.thickness *= 1.1;
        }
        let mut preload = base.clone();
        preload.preload_stiffness = true;
        let mut rod = base.clone();
        rod.limbs[3].mass = 0.2;
        rod.limbs[3].stiffness *= 1.3;
        for v in [&masses, &plate, &preload, &rod] {
            assert!(!shared.springs_only(v), "{}", v.name);
            let mut out = vec![Powers::default(); freqs.len()];
            shared.powers_into(v, &mut out).unwrap();
            let alone = Model::new(v).unwrap();
            for (k, &f) in freqs.iter().enumerate() {
                let r = alone.solve(f, &force()).unwrap();
                assert_eq!(out[k], Powers::from(&r), "{} at {f} Hz", v.name);
            }
        }
        assert!(!shared.model(&masses).unwrap().same_foundation_as(shared.base()));
        assert!(!shared.model(&plate).unwrap().same_foundation_as(shared.base()));
    }

    /// The springs' kernel against each variant's own model (the pivoted
    /// sequential solve, its powers from the velocities): 200 random
    /// stiffness and damping variants (×0.2 to ×5, undamped limbs among
    /// them) of the paper's plate, a rigid base and a tabulated foundation
    /// that is not symmetric (nor passive), on a grid whose last block is
    /// partial. Each power and T_P within 1e-10 of its own value (plus
    /// 1e-15 of P_in, or 1e-15 for T_P, where one is nearly zero).
    #[test]
    fn the_springs_kernel_is_the_solve_to_round_off() {
        let freqs = grid();
        let mut rigid = IsolatorConfig::paper();
        rigid.foundation.kind = FoundationKind::Rigid;
        let mut bases = vec![IsolatorConfig::paper(), rigid];
        bases.push(tabulated_unsymmetric());
        let mut rng = Lcg::new(23);
        for base in bases {
            let shared = Shared::new(Model::new(&base).unwrap(), &freqs, &force()).unwrap();
            assert!(shared.blocks.is_some());
            for v in 0..200 {
                let mut cfg = base.clone();
                for l in cfg.limbs.iter_mut() {
                    l.stiffness *= 0.2 * 25f64.powf(rng.uniform());
                    l.damping *= if rng.below(5) == 0 {
                        0.0
                    } else {
                        0.2 * 25f64.powf(rng.uniform())
                    };
                }
                assert!(shared.springs_only(&cfg));
                // the kernel's own results (no frequency sent to the pivoted solve)
                let k = std::array::from_fn(|i| cfg.limbs[i].stiffness);
                let c = std::array::from_fn(|i| cfg.limbs[i].damping);
                for block in shared.blocks.as_ref().unwrap() {
                    for p in springs_block(block, &k, &c) {
                        let off = (p.power_in - p.power_out - p.power_dissipated).abs();
                        assert!(off <= BALANCE * p.power_in, "{} variant {v}: {p:?}", base.name);
                    }
                }
                let mut out = vec![Powers::default(); freqs.len()];
                shared.powers_into(&cfg, &mut out).unwrap();
                let alone = Model::new(&cfg).unwrap();
                for (k, &f) in freqs.iter().enumerate() {
                    let r = Powers::from(&alone.solve(f, &force()).unwrap());
                    let p = out[k];
                    let close = |a: f64, b: f64, floor: f64| (a - b).abs() <= 1e-10 * b.abs() + 1e-15 * floor;
                    assert!(
                        close(p.power_in, r.power_in, r.power_in)
                            && close(p.power_out, r.power_out, r.power_in)
                            && close(p.power_dissipated, r.power_dissipated, r.power_in)
                            && close(p.transmissibility, r.transmissibility, 1.0),
                        "{} variant {v} at {f} Hz: {p:?} vs {r:?}",
                        base.name
                    );
                }
            }
        }
    }

    /// Where elimination without pivoting breaks down — an undamped mount
    /// on a rigid base at the frequency where G's first diagonal entry
    /// vanishes (`ω² = k_1 (J_S M_S⁻¹ J_Sᵀ)_11`) — the power balance sends
    /// the frequency to the pivoted solve, and the result is the solve's.
    #[test]
    fn a_vanishing_pivot_falls_back_to_the_pivoted_solve() {
        let mut cfg = IsolatorConfig::paper();
        cfg.foundation.kind = FoundationKind::Rigid;
        for l in cfg.limbs.iter_mut() {
            l.damping = 0.0;
        }
        cfg.limbs[5].damping = 10.0; // a little dissipation: P_in > 0
        let model = Model::new(&cfg).unwrap();
        let q11: f64 = (0..6).map(|k| model.J_S[(0, k)].powi(2) / model.source.M[(k, k)]).sum();
        let f0 = (cfg.limbs[0].stiffness * q11).sqrt() / (2.0 * std::f64::consts::PI);
        let freqs = [f0 * 0.5, f0, f0 * 1.5];
        let shared = Shared::new(model.clone(), &freqs, &force()).unwrap();
        let block = springs_block(
            &shared.blocks.as_ref().unwrap()[0],
            &std::array::from_fn(|i| cfg.limbs[i].stiffness),
            &std::array::from_fn(|i| cfg.limbs[i].damping),
        );
        let p = block[1];
        let off = (p.power_in - p.power_out - p.power_dissipated).abs() / p.power_in.abs();
        assert!(
            off.is_nan() || off > BALANCE,
            "the kernel alone at the vanishing pivot: {p:?}"
        );
        let mut out = vec![Powers::default(); 3];
        shared.powers_into(&cfg, &mut out).unwrap();
        let r = Powers::from(&model.solve(f0, &force()).unwrap());
        assert_eq!(out[1], r);
        assert!(r.power_in.is_finite() && r.power_in > 0.0, "{r:?}");
    }

    /// The paper plate's γ with its joint masses, tabulated at four
    /// frequencies with a little asymmetry: a foundation mobility the
    /// kernel must not assume symmetric.
    fn tabulated_unsymmetric() -> IsolatorConfig {
        let paper = IsolatorConfig::paper();
        let model = Model::new(&paper).unwrap();
        let frequency = vec![1.0, 50.0, 120.0, 250.0];
        let mobility = frequency
            .iter()
            .map(|f| {
                let g = model.foundation_mobility(2.0 * std::f64::consts::PI * f).unwrap();
                Matrix6::from_fn(|i, j| g[(i, j)] * (1.0 + 0.05 * (i as f64 - j as f64)))
            })
            .collect();
        let mut cfg = paper.clone();
        cfg.name = "tabulated".into();
        cfg.foundation.kind = FoundationKind::Tabulated {
            file: "in memory".into(),
            data: crate::tabulated::TabulatedMobility {
                frequency,
                mobility,
                source: None,
            },
        };
        cfg.foundation.joint_masses = JointMasses::None;
        cfg
    }

    /// The changes of a springs variant read directly are the description
    /// its edited text reads as, field for field: whole arrays (floats and
    /// integers), single elements, several changes in order; other changes
    /// and refused values are left to the text.
    #[test]
    fn limb_springs_read_as_the_edited_text() {
        let text = include_str!("../../../presets/paper.toml");
        let base = IsolatorConfig::from_toml_str(text, "paper", None).unwrap();
        let v = |s: &str| -> Option<toml_edit::Value> { Some(s.parse().unwrap()) };
        let cases: Vec<Vec<Change>> = vec![
            vec![("limbs.stiffness".into(), v("[3100.5, 1500, 1e3, 2000.25, 999, 1000]"))],
            vec![
                ("limbs.damping[2]".into(), v("0")),
                ("limbs.stiffness[ 5 ]".into(), v("4321")),
            ],
            vec![
                ("limbs.damping".into(), v("[1, 2, 3, 4, 5, 6]")),
                ("limbs.damping[0]".into(), v("7.5")),
            ],
        ];
        for c in &cases {
            let direct = limb_springs(&base, c).expect("a springs variant");
            let read = IsolatorConfig::from_toml_str(&edit(text, c).unwrap(), "replace", None).unwrap();
            assert_eq!(direct, read, "{c:?}");
            assert_ne!(direct, base);
        }
        let refused: Vec<Vec<Change>> = vec![
            vec![("limbs.mass".into(), v("[0, 0, 0, 0, 0, 1]"))],
            vec![("limbs.stiffness".into(), v("[1, 2, 3, 4, 5]"))],
            vec![("limbs.stiffness[6]".into(), v("1"))],
            vec![("limbs.stiffness[1]".into(), v("-1"))],
            vec![("limbs.stiffness[1]".into(), v("nan"))],
            vec![("limbs.damping[1]".into(), v("true"))],
            vec![("limbs.damping".into(), None)],
            vec![("foundation.loss_factor".into(), v("0.03"))],
        ];
        for c in &refused {
            assert_eq!(limb_springs(&base, c), None, "{c:?}");
        }
    }

    /// A frequency of the grid that is not positive is named by its index.
    #[test]
    fn a_bad_frequency_is_named_by_its_index() {
        let e = Shared::new(Model::new(&IsolatorConfig::paper()).unwrap(), &[10.0, 0.0], &force()).unwrap_err();
        assert_eq!(e.path, "frequencies[1]");
        assert!(e.reason.contains("> 0"), "{e}");
    }
}
