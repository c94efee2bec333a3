//! The real modal form of a state matrix that is block-diagonal plus low
//! rank (docs/model.md §5, "The structured modal form"): the plate's modes
//! are oscillators that the rest of the system touches only through the
//! joints, so
//!
//! ```text
//! A = [A_cc  X Qᵀ         ]      core c: source, joints, modes that must be there
//!     [P Y   Λ_t + P Z Qᵀ ]      tail t: the plate modes, Λ_t their 2×2 blocks
//! ```
//!
//! with P, Q of a few orthonormal columns (six each for the paper). The
//! eigenvalues are the roots of
//! `det(λ − A) = det(λ − A_cc) det(λ − Λ_t) det(I − G(λ) H(λ))`,
//! `G = Z + Y (λ − A_cc)⁻¹ X` and `H = Qᵀ (λ − Λ_t)⁻¹ P` both sums of one
//! rank-one term per pole of the core or the tail. Aberth's simultaneous
//! iteration on that determinant finds them all, each kept as its offset
//! from one pole (so a mode the joints hardly move keeps all its digits),
//! started from the undamped natural frequencies where there is a
//! second-order form (else from the poles shifted to first order); the right
//! and left eigenvectors follow in closed form from the null vectors of
//! `I − G H`. That is O(n²) work where the dense Schur form is O(n³): 400
//! plate modes in 0.2 s instead of 2.5 s.
//!
//! The result is verified more strictly than the dense one (the residual
//! `A T − T A_z`, the inverse, the condition number, distinct eigenvalues),
//! and anything this path cannot vouch for — repeated poles, a root that
//! does not converge — returns `None`, and the caller takes the dense path.

#![allow(non_snake_case)]

use crate::C64;
use crate::modal::{Block, ModalForm, balance, real_modal_form, subtract_blocks};
use crate::portable;
use nalgebra::{DMatrix, DVector};

/// An uncoupled oscillator in a state matrix: `ẋ_pos = x_vel`,
/// `ẋ_vel = −k x_pos − c x_vel` plus what couples it to the rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Oscillator {
    /// The state of its displacement.
    pub pos: usize,
    /// The state of its velocity.
    pub vel: usize,
    /// Its stiffness over mass, ω², 1/s².
    pub k: f64,
    /// Its damping over mass, 1/s.
    pub c: f64,
}

/// Below this many oscillators the dense path is as fast.
const MIN_OSCILLATORS: usize = 24;

/// A root's start from its pole's first-order shift is kept within this
/// fraction of the distance to the next pole: a larger shift is no good
/// start, and Aberth's iteration goes the rest of the way.
const RHO: f64 = 0.25;

/// At most this many columns in P and Q: beyond, the coupling is not low
/// rank and the dense path is the better one.
const MAX_RANK: usize = 36;

/// The real modal form of A ([`real_modal_form`]), through the structured
/// path where `oscillators` make A block-diagonal plus low rank and the
/// result verifies, else the dense one.
pub(crate) fn modal_form(
    A: &DMatrix<f64>,
    oscillators: &[Oscillator],
    undamped: Option<(&DMatrix<f64>, &DMatrix<f64>)>,
) -> Result<ModalForm, crate::Error> {
    if oscillators.len() >= MIN_OSCILLATORS
        && A.iter().all(|x| x.is_finite())
        && let Some(form) = structured(A, oscillators, undamped)
    {
        return Ok(form);
    }
    real_modal_form(A)
}

/// One pole of A_cc or Λ_t with Im ≥ 0, its eigenvectors and its rank-one
/// factors in G (core: `y = Y r`, `x = Xᵀ l`) or H (tail: `x = Qᵀ r`,
/// `y = Pᵀ l`).
#[derive(Debug, Clone)]
struct Pole {
    mu: C64,
    real: bool,
    /// The tail's oscillator (local index), or None for the core.
    osc: Option<usize>,
    /// Core: right and left eigenvectors over the core states; tail: over
    /// the oscillator's two states.
    r: Vec<C64>,
    l: Vec<C64>,
    /// p entries.
    y: Vec<C64>,
    /// q entries.
    x: Vec<C64>,
    /// A tail oscillator's complex pair: its index in `pair_r0`/`pair_r1`.
    pair: Option<usize>,
}

/// The partition and everything the secular equation needs.
struct Partition {
    n: usize,
    p: usize,
    q: usize,
    core: Vec<usize>,
    /// tail states, two per tail oscillator: [pos, vel]
    tail: Vec<usize>,
    tail_osc: Vec<usize>,
    /// uncoupled blocks of the tail in balanced coordinates, [[a, b], [c, d]]
    lam: Vec<[f64; 4]>,
    Acc: DMatrix<f64>,
    P: DMatrix<f64>,
    Qm: DMatrix<f64>,
    Xc: DMatrix<f64>,
    Yc: DMatrix<f64>,
    Z: DMatrix<f64>,
    poles: Vec<Pole>,
    /// Per complex tail pair, `R0 = Q_mᵀ adj₀ P_m` and `R1 = Q_mᵀ P_m`
    /// (q × p, row-major, concatenated).
    pair_r0: Vec<f64>,
    pair_r1: Vec<f64>,
    /// Each tail oscillator's first pole in `poles` (an overdamped one's
    /// second follows it).
    osc_pole: Vec<usize>,
}

/// An orthonormal basis of the columns of `X` (pivoted, twice-orthogonalised
/// Gram–Schmidt), taken until every column is represented to 1e-13 of its
/// reference norm: the rounding level of the state matrix it came from.
fn range_basis(X: &DMatrix<f64>, refn: &[f64]) -> Option<Vec<DVector<f64>>> {
    let (m, nc) = X.shape();
    let mut W = X.clone();
    let mut basis: Vec<DVector<f64>> = Vec::new();
    loop {
        let mut best = None;
        let mut best_norm = 0.0;
        let mut done = true;
        for j in 0..nc {
            let nj = W.column(j).norm();
            if nj > 1e-13 * refn[j] {
                done = false;
                if nj > best_norm {
                    best_norm = nj;
                    best = Some(j);
                }
            }
        }
        if done {
            return Some(basis);
        }
        if basis.len() >= MAX_RANK.min(m) {
            return None;
        }
        let mut v = W.column(best?).into_owned();
        for b in &basis {
            let s = b.dot(&v);
            v.axpy(-s, b, 1.0);
        }
        let nv = v.norm();
        if !(nv > 0.0 && nv.is_finite()) {
            return None;
        }
        v /= nv;
        for j in 0..nc {
            let s = v.dot(&W.column(j));
            W.column_mut(j).axpy(-s, &v, 1.0);
        }
        basis.push(v);
    }
}

/// Coefficients of an eigenvector over the core's eigenvectors or the
/// tail's resolvent; None where the root's own eigenvector stands alone.
type Weights = Option<Vec<C64>>;

/// `a · b` without conjugation.
fn dot(a: &[C64], b: &[C64]) -> C64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn cabs(z: C64) -> f64 {
    portable::norm(z)
}

/// Solves `M X = N` (p × p, partial pivoting) in place and returns tr X.
fn trace_solve(M: &mut [C64], N: &mut [C64], p: usize) -> Option<C64> {
    for k in 0..p {
        let piv = (k..p).max_by(|&a, &b| cabs(M[a * p + k]).total_cmp(&cabs(M[b * p + k])))?;
        // an exactly singular M is a root hit exactly: the smallest pivot
        // makes the Newton step vanish instead of failing
        if M[piv * p + k] == C64::new(0.0, 0.0) {
            M[piv * p + k] = C64::new(f64::MIN_POSITIVE, 0.0);
        }
        if piv != k {
            for j in 0..p {
                M.swap(k * p + j, piv * p + j);
                N.swap(k * p + j, piv * p + j);
            }
        }
        let inv = C64::new(1.0, 0.0) / M[k * p + k];
        for i in k + 1..p {
            let f = M[i * p + k] * inv;
            if f == C64::new(0.0, 0.0) {
                continue;
            }
            for j in k..p {
                let v = M[k * p + j];
                M[i * p + j] -= f * v;
            }
            for j in 0..p {
                let v = N[k * p + j];
                N[i * p + j] -= f * v;
            }
        }
    }
    // back substitution, column by column, keeping only the diagonal of X
    let mut tr = C64::new(0.0, 0.0);
    let mut x = vec![C64::new(0.0, 0.0); p];
    for col in 0..p {
        for i in (0..p).rev() {
            let mut s = N[i * p + col];
            for j in i + 1..p {
                s -= M[i * p + j] * x[j];
            }
            x[i] = s / M[i * p + i];
        }
        tr += x[col];
    }
    Some(tr)
}

/// The right and left null vectors of the (numerically) singular p × p
/// matrix M (row-major): one step of inverse iteration each, through one LU
/// factorization with partial pivoting (the null direction is
/// 1e-14-separated, so one step is converged).
fn null_vectors(M: &[C64], p: usize) -> Option<(Vec<C64>, Vec<C64>)> {
    let zero = C64::new(0.0, 0.0);
    let mut lu = M.to_vec();
    let mut perm: Vec<usize> = (0..p).collect();
    let scale = M.iter().map(|z| cabs(*z)).fold(0.0, f64::max);
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    let tiny = f64::EPSILON * scale;
    for k in 0..p {
        let piv = (k..p).max_by(|&a, &b| cabs(lu[a * p + k]).total_cmp(&cabs(lu[b * p + k])))?;
        if piv != k {
            for j in 0..p {
                lu.swap(k * p + j, piv * p + j);
            }
            perm.swap(k, piv);
        }
        if cabs(lu[k * p + k]) < tiny {
            lu[k * p + k] = C64::new(tiny, 0.0);
        }
        let inv = C64::new(1.0, 0.0) / lu[k * p + k];
        for r in k + 1..p {
            let f = lu[r * p + k] * inv;
            lu[r * p + k] = f;
            for j in k + 1..p {
                let v = lu[k * p + j];
                lu[r * p + j] -= f * v;
            }
        }
    }
    let start = |r: usize| C64::new(1.0 + 0.37 * r as f64, 0.11 * (r % 3) as f64);
    // right: P M = L U, M x = e  ⇒  L U x = P e
    let mut y: Vec<C64> = (0..p).map(|r| start(perm[r])).collect();
    for r in 0..p {
        for j in 0..r {
            let v = lu[r * p + j] * y[j];
            y[r] -= v;
        }
    }
    for r in (0..p).rev() {
        for j in r + 1..p {
            let v = lu[r * p + j] * y[j];
            y[r] -= v;
        }
        y[r] /= lu[r * p + r];
    }
    // left: Mᵀ w = e  ⇒  Uᵀ Lᵀ (P w) = e
    let mut t: Vec<C64> = (0..p).map(start).collect();
    for r in 0..p {
        for j in 0..r {
            let v = lu[j * p + r] * t[j];
            t[r] -= v;
        }
        t[r] /= lu[r * p + r];
    }
    for r in (0..p).rev() {
        for j in r + 1..p {
            let v = lu[j * p + r] * t[j];
            t[r] -= v;
        }
    }
    let mut w = vec![zero; p];
    for r in 0..p {
        w[perm[r]] = t[r];
    }
    let unit = |v: Vec<C64>| -> Option<Vec<C64>> {
        let nv = v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        (nv > 0.0 && nv.is_finite()).then(|| v.into_iter().map(|z| z / nv).collect())
    };
    Some((unit(y)?, unit(w)?))
}

impl Partition {
    /// Factorizes the coupling of the tail oscillators `in_tail` and
    /// decomposes the core.
    fn new(B: &DMatrix<f64>, osc: &[Oscillator], lam_all: &[[f64; 4]], in_tail: &[bool]) -> Option<Self> {
        let n = B.nrows();
        let tail_osc: Vec<usize> = (0..osc.len()).filter(|&m| in_tail[m]).collect();
        let mut tail = Vec::with_capacity(2 * tail_osc.len());
        // owner[i]: the local tail oscillator of state i and which of its two states
        let mut owner: Vec<Option<(usize, usize)>> = vec![None; n];
        for (j, &m) in tail_osc.iter().enumerate() {
            tail.push(osc[m].pos);
            tail.push(osc[m].vel);
            owner[osc[m].pos] = Some((j, 0));
            owner[osc[m].vel] = Some((j, 1));
        }
        let core: Vec<usize> = (0..n).filter(|&i| owner[i].is_none()).collect();
        let lam: Vec<[f64; 4]> = tail_osc.iter().map(|&m| lam_all[m]).collect();
        let nt = tail.len();
        let a0 = |r: usize, c: usize| -> f64 {
            match (owner[r], owner[c]) {
                (Some((jr, ir)), Some((jc, ic))) if jr == jc => lam[jr][2 * ir + ic],
                _ => 0.0,
            }
        };
        // the tail's rows and columns of B − A₀
        let Rt = DMatrix::from_fn(nt, n, |r, c| B[(tail[r], c)] - a0(tail[r], c));
        let Ct = DMatrix::from_fn(n, nt, |r, c| B[(r, tail[c])] - a0(r, tail[c]));
        let ref_r: Vec<f64> = (0..n)
            .map(|c| (0..nt).map(|r| B[(tail[r], c)].abs()).fold(0.0, f64::max) * (nt as f64).sqrt())
            .collect();
        let ref_c: Vec<f64> = (0..n)
            .map(|r| (0..nt).map(|c| B[(r, tail[c])].abs()).fold(0.0, f64::max) * (nt as f64).sqrt())
            .collect();
        let pb = range_basis(&Rt, &ref_r)?;
        let qb = range_basis(&Ct.transpose(), &ref_c)?;
        let (p, q) = (pb.len(), qb.len());
        let P = if p > 0 {
            DMatrix::from_columns(&pb)
        } else {
            DMatrix::zeros(nt, 0)
        };
        let Qm = if q > 0 {
            DMatrix::from_columns(&qb)
        } else {
            DMatrix::zeros(nt, 0)
        };
        let Yall = P.transpose() * &Rt; // p × n
        let Xall = &Ct * &Qm; // n × q
        let Yc = DMatrix::from_fn(p, core.len(), |a, j| Yall[(a, core[j])]);
        let Xc = DMatrix::from_fn(core.len(), q, |j, b| Xall[(core[j], b)]);
        let Yt = DMatrix::from_fn(p, nt, |a, j| Yall[(a, tail[j])]);
        let Z = &Yt * &Qm;
        // the factorization represents B to its rounding
        let e1 = (&Rt - &P * &Yall).norm();
        let e2 = (&Ct - &Xall * Qm.transpose()).norm();
        let bn = B.norm();
        if !(e1 <= 1e-13 * bn && e2 <= 1e-13 * bn) {
            return None;
        }
        let Acc = DMatrix::from_fn(core.len(), core.len(), |i, j| B[(core[i], core[j])]);
        let mut poles = Vec::with_capacity(n / 2 + 1);
        if !core.is_empty() {
            let (blocks, Tc, Tci) = real_modal_form(&Acc).ok()?;
            let nc = core.len();
            for b in &blocks {
                let (mu, real, r, l): (C64, bool, Vec<C64>, Vec<C64>) = match *b {
                    Block::Real { offset, sigma } => (
                        C64::new(sigma, 0.0),
                        true,
                        (0..nc).map(|i| C64::new(Tc[(i, offset)], 0.0)).collect(),
                        (0..nc).map(|i| C64::new(Tci[(offset, i)], 0.0)).collect(),
                    ),
                    Block::Pair { offset, sigma, omega } => (
                        C64::new(sigma, omega),
                        false,
                        (0..nc)
                            .map(|i| C64::new(Tc[(i, offset)], Tc[(i, offset + 1)]))
                            .collect(),
                        (0..nc)
                            .map(|i| C64::new(0.5 * Tci[(offset, i)], -0.5 * Tci[(offset + 1, i)]))
                            .collect(),
                    ),
                };
                let y: Vec<C64> = (0..p).map(|a| (0..nc).map(|j| r[j] * Yc[(a, j)]).sum()).collect();
                let x: Vec<C64> = (0..q).map(|b| (0..nc).map(|j| l[j] * Xc[(j, b)]).sum()).collect();
                poles.push(Pole {
                    mu,
                    real,
                    osc: None,
                    r,
                    l,
                    y,
                    x,
                    pair: None,
                });
            }
        }
        let (mut pair_r0, mut pair_r1) = (Vec::new(), Vec::new());
        let mut osc_pole = Vec::with_capacity(lam.len());
        for (j, lm) in lam.iter().enumerate() {
            // [[0, s], [−k/s, −c]]: μ² + c μ + k = 0, r = [s; μ], l = [(μ + c)/s, 1]/(2μ + c)
            let (s, k, c) = (lm[1], -lm[2] * lm[1], -lm[3]);
            let disc = c * c - 4.0 * k;
            let mus: Vec<(C64, bool)> = if disc < 0.0 {
                vec![(C64::new(-0.5 * c, 0.5 * (-disc).sqrt()), false)]
            } else if disc > 0.0 {
                let sq = disc.sqrt();
                vec![
                    (C64::new(0.5 * (-c + sq), 0.0), true),
                    (C64::new(0.5 * (-c - sq), 0.0), true),
                ]
            } else {
                return None;
            };
            let pair = (!mus[0].1 && p * q > 0).then(|| {
                let index = pair_r0.len() / (p * q);
                // adj(z − Λ) = adj₀ + z I, adj₀ = [[−λ₄, λ₂], [λ₃, −λ₁]]
                let adj0 = [[-lm[3], lm[1]], [lm[2], -lm[0]]];
                let rows = [2 * j, 2 * j + 1];
                for b in 0..q {
                    for a in 0..p {
                        let mut r0 = 0.0;
                        let mut r1 = 0.0;
                        for e in 0..2 {
                            r1 += Qm[(rows[e], b)] * P[(rows[e], a)];
                            for f in 0..2 {
                                r0 += Qm[(rows[e], b)] * adj0[e][f] * P[(rows[f], a)];
                            }
                        }
                        pair_r0.push(r0);
                        pair_r1.push(r1);
                    }
                }
                index
            });
            osc_pole.push(poles.len());
            for (mu, real) in mus {
                let r = vec![C64::new(s, 0.0), mu];
                let den = mu * 2.0 + c;
                let l = vec![(mu + c) / (den * s), C64::new(1.0, 0.0) / den];
                let (p0, p1) = (2 * j, 2 * j + 1);
                let x: Vec<C64> = (0..q).map(|b| r[0] * Qm[(p0, b)] + r[1] * Qm[(p1, b)]).collect();
                let y: Vec<C64> = (0..p).map(|a| l[0] * P[(p0, a)] + l[1] * P[(p1, a)]).collect();
                poles.push(Pole {
                    mu,
                    real,
                    osc: Some(j),
                    r,
                    l,
                    y,
                    x,
                    pair,
                });
            }
        }
        Some(Partition {
            n,
            p,
            q,
            core,
            tail,
            tail_osc,
            lam,
            Acc,
            P,
            Qm,
            Xc,
            Yc,
            Z,
            poles,
            pair_r0,
            pair_r1,
            osc_pole,
        })
    }

    /// `z − pole_k` and `z − conj(pole_k)` for `z = μ_i + δ`.
    fn offsets(&self, i: usize, delta: C64, k: usize) -> (C64, C64) {
        let (mi, mk) = (self.poles[i].mu, self.poles[k].mu);
        let a = if k == i { delta } else { (mi - mk) + delta };
        (a, (mi - mk.conj()) + delta)
    }

    /// G (p × q), H (q × p) and their derivatives at `z = μ_i + δ`, row-major.
    /// A tail oscillator's pole pair enters H as one real-matrix term,
    /// `Q_mᵀ (z − Λ_m)⁻¹ P_m = (R0_m + z R1_m) / ((z − μ)(z − μ̄))`, the
    /// denominator from the explicit offsets.
    fn secular(&self, i: usize, delta: C64, with_derivatives: bool) -> [Vec<C64>; 4] {
        let (p, q) = (self.p, self.q);
        let zero = C64::new(0.0, 0.0);
        let mut G: Vec<C64> = (0..p * q).map(|e| C64::new(self.Z[(e / q, e % q)], 0.0)).collect();
        let mut Gd = vec![zero; p * q];
        let z = self.poles[i].mu + delta;
        let pq = p * q;
        let (mut hr, mut hi, mut dr, mut di) = (vec![0.0; pq], vec![0.0; pq], vec![0.0; pq], vec![0.0; pq]);
        for (k, pk) in self.poles.iter().enumerate() {
            let (a, ac) = self.offsets(i, delta, k);
            if let Some(t) = pk.pair {
                let w0 = C64::new(1.0, 0.0) / (a * ac);
                let w1 = z * w0;
                let (r0, r1) = (&self.pair_r0[t * pq..(t + 1) * pq], &self.pair_r1[t * pq..(t + 1) * pq]);
                for e in 0..pq {
                    hr[e] += w0.re * r0[e] + w1.re * r1[e];
                    hi[e] += w0.im * r0[e] + w1.im * r1[e];
                }
                if with_derivatives {
                    let w0d = -(a + ac) * w0 * w0;
                    let w1d = w0 + z * w0d;
                    for e in 0..pq {
                        dr[e] += w0d.re * r0[e] + w1d.re * r1[e];
                        di[e] += w0d.im * r0[e] + w1d.im * r1[e];
                    }
                }
                continue;
            }
            let terms: &[(C64, bool)] = if pk.real {
                &[(a, false)]
            } else {
                &[(a, false), (ac, true)]
            };
            for &(off, conj) in terms {
                let w = C64::new(1.0, 0.0) / off;
                let w2 = -w * w;
                let cj = |z: C64| if conj { z.conj() } else { z };
                match pk.osc {
                    None => {
                        for a_ in 0..p {
                            let ya = cj(pk.y[a_]);
                            let (t, td) = (ya * w, ya * w2);
                            for b in 0..q {
                                let xb = cj(pk.x[b]);
                                G[a_ * q + b] += t * xb;
                                Gd[a_ * q + b] += td * xb;
                            }
                        }
                    }
                    Some(_) => {
                        for b in 0..q {
                            let xb = cj(pk.x[b]);
                            let (t, td) = (xb * w, xb * w2);
                            for a_ in 0..p {
                                let ya = cj(pk.y[a_]);
                                let (h, hd) = (t * ya, td * ya);
                                hr[b * p + a_] += h.re;
                                hi[b * p + a_] += h.im;
                                dr[b * p + a_] += hd.re;
                                di[b * p + a_] += hd.im;
                            }
                        }
                    }
                }
            }
        }
        let H = (0..pq).map(|e| C64::new(hr[e], hi[e])).collect();
        let Hd = (0..pq).map(|e| C64::new(dr[e], di[e])).collect();
        [G, Gd, H, Hd]
    }

    /// `I − G H` (p × p, row-major).
    fn secular_matrix(&self, G: &[C64], H: &[C64]) -> Vec<C64> {
        let (p, q) = (self.p, self.q);
        let mut M = vec![C64::new(0.0, 0.0); p * p];
        for a in 0..p {
            for c in 0..p {
                let mut s = C64::new(if a == c { 1.0 } else { 0.0 }, 0.0);
                for b in 0..q {
                    s -= G[a * q + b] * H[b * p + c];
                }
                M[a * p + c] = s;
            }
        }
        M
    }

    /// `d/dz log det(z − A) − Σ_{j≠i} 1/(z − z_j)` at `z_i = μ_i + δ`: the
    /// pole sum paired with the other roots (each near its own pole, so the
    /// pairs nearly cancel and are summed as such), minus the trace term.
    fn aberth_value(&self, i: usize, delta: C64, deltas: &[C64]) -> Option<C64> {
        let mut sum = C64::new(1.0, 0.0) / delta;
        for (k, pk) in self.poles.iter().enumerate() {
            let (a, ac) = self.offsets(i, delta, k);
            if k != i && deltas[k] != C64::new(0.0, 0.0) {
                let dk = deltas[k];
                sum -= dk / (a * (a - dk));
            }
            if !pk.real {
                let dk = if k == i { delta.conj() } else { deltas[k].conj() };
                sum -= dk / (ac * (ac - dk));
            }
        }
        if self.p == 0 || self.q == 0 {
            return Some(sum);
        }
        let [G, Gd, H, Hd] = self.secular(i, delta, true);
        let (p, q) = (self.p, self.q);
        let mut M = self.secular_matrix(&G, &H);
        // N = G' H + G H'
        let mut N = vec![C64::new(0.0, 0.0); p * p];
        for a in 0..p {
            for c in 0..p {
                let mut s = C64::new(0.0, 0.0);
                for b in 0..q {
                    s += Gd[a * q + b] * H[b * p + c] + G[a * q + b] * Hd[b * p + c];
                }
                N[a * p + c] = s;
            }
        }
        let tr = trace_solve(&mut M, &mut N, p)?;
        // d/dz log det M = tr(M⁻¹ dM/dz), dM/dz = −N
        let v = sum - tr;
        (v.re.is_finite() && v.im.is_finite()).then_some(v)
    }
}

impl Partition {
    /// G (p × q, from Z) over the core's poles, or H (q × p, from 0) over
    /// the tail's, at `z = μ_i + δ`, without pole i's own term when `skip`
    /// (a start at that pole itself). A core pole adds `y xᵀ / (z − λ)`, a
    /// tail pole `x yᵀ / (z − μ)`, each with its conjugate.
    fn pole_sum(&self, i: usize, delta: C64, skip: bool, tail: bool) -> Vec<C64> {
        let (p, q) = (self.p, self.q);
        let (rows, cols) = if tail { (q, p) } else { (p, q) };
        let mut S: Vec<C64> = if tail {
            vec![C64::new(0.0, 0.0); q * p]
        } else {
            (0..p * q).map(|e| C64::new(self.Z[(e / q, e % q)], 0.0)).collect()
        };
        for (k, pk) in self.poles.iter().enumerate().filter(|(_, pk)| pk.osc.is_some() == tail) {
            let (u, v) = if tail { (&pk.x, &pk.y) } else { (&pk.y, &pk.x) };
            let (a, ac) = self.offsets(i, delta, k);
            let terms: &[(C64, bool)] = if pk.real {
                &[(a, false)]
            } else {
                &[(a, false), (ac, true)]
            };
            for &(off, conj) in terms {
                if skip && k == i && !conj {
                    continue;
                }
                let cj = |z: C64| if conj { z.conj() } else { z };
                let w = C64::new(1.0, 0.0) / off;
                for r in 0..rows {
                    let t = cj(u[r]) * w;
                    for c in 0..cols {
                        S[r * cols + c] += t * cj(v[c]);
                    }
                }
            }
        }
        S
    }

    /// Distance from pole k to the nearest other pole (and conjugate) not in
    /// `partners`.
    fn gap(&self, k: usize, partners: &[usize]) -> f64 {
        let mk = self.poles[k].mu;
        let mut g = f64::INFINITY;
        for (j, pj) in self.poles.iter().enumerate() {
            if j != k && !partners.contains(&j) {
                g = g.min(cabs(mk - pj.mu));
            }
            if !pj.real {
                g = g.min(cabs(mk - pj.mu.conj()));
            }
        }
        g
    }

    /// Each root's starting offset from its pole — the tail's modes shifted
    /// to first order by `yᵀ G(μ) x` (a degenerate pair by the eigenvalues of
    /// that 2 × 2 matrix), the core's poles to second order by `xᵀ H(λ) y`,
    /// each kept within [`RHO`] of the distance to the next pole — or the
    /// tail oscillators that belong in the core: not coupled at all (their
    /// pole is a root the secular equation does not see), three or more of
    /// one frequency, or a pair the coupling does not split (a repeated
    /// root, the dense path's clustering).
    fn starts(&self) -> Result<Vec<C64>, Vec<usize>> {
        let np = self.poles.len();
        let zero = C64::new(0.0, 0.0);
        let mut deltas = vec![zero; np];
        if self.p == 0 || self.q == 0 {
            return Ok(deltas);
        }
        let mut bad: Vec<usize> = Vec::new();
        let tail_poles: Vec<usize> = (0..np).filter(|&k| self.poles[k].osc.is_some()).collect();
        let mut seen = vec![false; np];
        for &k in &tail_poles {
            if seen[k] {
                continue;
            }
            let mk = self.poles[k].mu;
            let cluster: Vec<usize> = tail_poles
                .iter()
                .copied()
                .filter(|&j| !seen[j] && (j == k || cabs(self.poles[j].mu - mk) <= 1e-9 * cabs(mk)))
                .collect();
            for &j in &cluster {
                seen[j] = true;
            }
            let osc_of = |j: usize| self.tail_osc[self.poles[j].osc.expect("a tail pole")];
            let gap = self.gap(k, &cluster);
            let G = self.pole_sum(k, zero, false, false);
            let s = |a: usize, b: usize| -> C64 {
                let (pa, pb) = (&self.poles[a], &self.poles[b]);
                (0..self.p)
                    .map(|r| pa.y[r] * (0..self.q).map(|c| G[r * self.q + c] * pb.x[c]).sum::<C64>())
                    .sum()
            };
            let shifts: Vec<C64> = match cluster.len() {
                1 => vec![s(k, k)],
                2 => {
                    let (a, b) = (cluster[0], cluster[1]);
                    let (s11, s12, s21, s22) = (s(a, a), s(a, b), s(b, a), s(b, b));
                    let tr = s11 + s22;
                    let det = s11 * s22 - s12 * s21;
                    let disc = (tr * tr * 0.25 - det).sqrt();
                    let (d1, d2) = (tr * 0.5 + disc, tr * 0.5 - disc);
                    if cabs(d1 - d2) < 1e-6 * cabs(d1).max(cabs(d2)) {
                        bad.extend(cluster.iter().map(|&j| osc_of(j)));
                        continue;
                    }
                    vec![d1, d2]
                }
                _ => {
                    bad.extend(cluster.iter().map(|&j| osc_of(j)));
                    continue;
                }
            };
            for (&j, &dj) in cluster.iter().zip(&shifts) {
                let dj = if self.poles[j].real { C64::new(dj.re, 0.0) } else { dj };
                let ok = dj.re.is_finite() && dj.im.is_finite() && cabs(dj) > 1e-15 * cabs(self.poles[j].mu);
                let dj = if cabs(dj) > RHO * gap {
                    dj * (RHO * gap / cabs(dj))
                } else {
                    dj
                };
                if !ok {
                    bad.extend(cluster.iter().map(|&j| osc_of(j)));
                    break;
                }
                deltas[j] = dj;
            }
        }
        for k in (0..np).filter(|&k| self.poles[k].osc.is_none()) {
            let H = self.pole_sum(k, zero, true, true);
            let pk = &self.poles[k];
            let mut dk: C64 = (0..self.q)
                .map(|b| pk.x[b] * (0..self.p).map(|a| H[b * self.p + a] * pk.y[a]).sum::<C64>())
                .sum();
            if pk.real {
                dk = C64::new(dk.re, 0.0);
            }
            let gk = RHO * self.gap(k, &[]);
            if dk.re.is_finite() && dk.im.is_finite() && cabs(dk) > gk {
                dk *= gk / cabs(dk);
            }
            if !(dk.re.is_finite() && dk.im.is_finite()) {
                // the tail mode nearest to it goes into the core
                if let Some(j) = tail_poles
                    .iter()
                    .copied()
                    .min_by(|&a, &b| cabs(self.poles[a].mu - pk.mu).total_cmp(&cabs(self.poles[b].mu - pk.mu)))
                {
                    bad.push(self.tail_osc[self.poles[j].osc.expect("a tail pole")]);
                }
                continue;
            }
            deltas[k] = dk;
        }
        if bad.is_empty() {
            Ok(deltas)
        } else {
            bad.sort_unstable();
            bad.dedup();
            Err(bad)
        }
    }

    /// Aberth's iteration (Gauss–Seidel order) on every root with a nonzero
    /// offset, to round-off of the offset, then one sweep more.
    fn iterate(&self, deltas: &mut [C64]) -> Option<()> {
        let zero = C64::new(0.0, 0.0);
        let active: Vec<usize> = (0..deltas.len()).filter(|&k| deltas[k] != zero).collect();
        let mut done = vec![false; deltas.len()];
        let mut last = vec![f64::INFINITY; deltas.len()];
        let mut polish = false;
        // a budget of evaluations, not of sweeps: a few close roots may
        // converge only linearly after all others are done, and each later
        // sweep costs only them; past it, the dense path is cheaper
        let mut budget = 40 * active.len() + 100;
        loop {
            let mut all = true;
            for &i in &active {
                if done[i] && !polish {
                    continue;
                }
                if budget == 0 {
                    return None;
                }
                budget -= 1;
                // at a root hit to the last bit the value may overflow: a
                // converged root stays where it is
                let Some(v) = self.aberth_value(i, deltas[i], deltas) else {
                    if done[i] {
                        continue;
                    }
                    return None;
                };
                let mut step = C64::new(1.0, 0.0) / v;
                if self.poles[i].real {
                    step.im = 0.0;
                }
                let new = deltas[i] - step;
                if !(new.re.is_finite() && new.im.is_finite()) || new == zero {
                    return None;
                }
                deltas[i] = new;
                let z = self.poles[i].mu + new;
                // converged: the offset to its own last digits, the root to
                // eight units in the last place, or steps that stopped
                // shrinking near there (the evaluation's noise at that root)
                let (size, previous) = (cabs(step), last[i]);
                last[i] = size;
                if size <= 1e-14 * cabs(new)
                    || size <= 8.0 * f64::EPSILON * cabs(z)
                    || (size <= 1e-11 * cabs(z) && size >= 0.5 * previous)
                {
                    done[i] = true;
                } else {
                    all = false;
                }
            }
            if polish {
                return Some(());
            }
            if all {
                polish = true;
            }
        }
    }

    /// The right and left eigenvectors (over all n states, `lᵀ x = 1`) of
    /// the root `z = μ_i + δ`.
    fn vectors(&self, i: usize, delta: C64) -> Option<(Vec<C64>, Vec<C64>)> {
        let (p, q, n) = (self.p, self.q, self.n);
        let zero = C64::new(0.0, 0.0);
        let pi = &self.poles[i];
        let z = pi.mu + delta;
        let mut x = vec![zero; n];
        let mut l = vec![zero; n];
        // the coefficient vectors: a (q) and alpha (p) weight the core's
        // eigenvectors, b (p) and beta (q) enter the tail's resolvent; None:
        // the root's own eigenvector alone on that side (a root its pole
        // carries exactly, the coupling being nil)
        let (a, b, alpha, beta): (Weights, Weights, Weights, Weights) = if delta == zero {
            match pi.osc {
                None => (None, Some(pi.y.clone()), None, Some(pi.x.clone())),
                Some(_) => (Some(pi.x.clone()), None, Some(pi.y.clone()), None),
            }
        } else {
            let [G, _, H, _] = self.secular(i, delta, false);
            let M = self.secular_matrix(&G, &H);
            let (bv, al) = null_vectors(&M, p)?;
            let av: Vec<C64> = (0..q).map(|r| (0..p).map(|c| H[r * p + c] * bv[c]).sum()).collect();
            let be: Vec<C64> = (0..q).map(|c| (0..p).map(|r| G[r * q + c] * al[r]).sum()).collect();
            (Some(av), Some(bv), Some(al), Some(be))
        };
        // the core: Σ_k r_k (x_k·a) / (z − λ_k) over its poles and their conjugates
        for (k, pk) in self.poles.iter().enumerate().filter(|(_, pk)| pk.osc.is_none()) {
            let (o, oc) = self.offsets(i, delta, k);
            let terms: &[(C64, bool)] = if pk.real {
                &[(o, false)]
            } else {
                &[(o, false), (oc, true)]
            };
            for &(off, conj) in terms {
                let cj = |z: C64| if conj { z.conj() } else { z };
                let own = if k == i && !conj { C64::new(1.0, 0.0) } else { zero };
                let cr = match &a {
                    Some(w) => pk.x.iter().zip(w).map(|(f, w)| cj(*f) * w).sum::<C64>() / off,
                    None => own,
                };
                let cl = match &alpha {
                    Some(w) => pk.y.iter().zip(w).map(|(f, w)| cj(*f) * w).sum::<C64>() / off,
                    None => own,
                };
                for (jj, &st) in self.core.iter().enumerate() {
                    x[st] += cr * cj(pk.r[jj]);
                    l[st] += cl * cj(pk.l[jj]);
                }
            }
        }
        // the tail: x_t = (z − Λ_t)⁻¹ P b and l_tᵀ = (Qm β)ᵀ (z − Λ_t)⁻¹, each
        // oscillator's resolvent (adj₀ + z I) / ((z − μ)(z − μ̄)); its own
        // eigenvector where the root is its pole's exactly
        match (&b, &beta) {
            (Some(b), Some(beta)) => {
                for (j, lm) in self.lam.iter().enumerate() {
                    let (r0, r1) = (2 * j, 2 * j + 1);
                    let pb = |r: usize| (0..p).map(|c| b[c] * self.P[(r, c)]).sum::<C64>();
                    let qb = |r: usize| (0..q).map(|c| beta[c] * self.Qm[(r, c)]).sum::<C64>();
                    let (u0, u1, v0, v1) = (pb(r0), pb(r1), qb(r0), qb(r1));
                    let w = C64::new(1.0, 0.0) / self.resolvent_det(i, delta, j);
                    // (adj₀ + z I) u and vᵀ (adj₀ + z I), adj₀ = [[−λ₄, λ₂], [λ₃, −λ₁]]
                    x[self.tail[r0]] += w * ((z - lm[3]) * u0 + lm[1] * u1);
                    x[self.tail[r1]] += w * (lm[2] * u0 + (z - lm[0]) * u1);
                    l[self.tail[r0]] += w * (v0 * (z - lm[3]) + v1 * lm[2]);
                    l[self.tail[r1]] += w * (v0 * lm[1] + v1 * (z - lm[0]));
                }
            }
            _ => {
                let j = pi.osc?;
                for e in 0..2 {
                    x[self.tail[2 * j + e]] = pi.r[e];
                    l[self.tail[2 * j + e]] = pi.l[e];
                }
            }
        }
        if pi.real {
            // a real root's vectors are real up to the (arbitrary) phase
            // of the null vectors: turn each real by its largest entry's
            for v in [&mut x, &mut l] {
                let big = v.iter().copied().max_by(|a, b| cabs(*a).total_cmp(&cabs(*b)))?;
                if big == zero {
                    return None;
                }
                let ph = big / cabs(big);
                v.iter_mut().for_each(|z| *z = C64::new((*z / ph).re, 0.0));
            }
        }
        let nx = x.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        if !(nx > 0.0 && nx.is_finite()) {
            return None;
        }
        x.iter_mut().for_each(|z| *z /= nx);
        let s = dot(&l, &x);
        if !(cabs(s) > 0.0 && s.re.is_finite() && s.im.is_finite()) {
            return None;
        }
        l.iter_mut().for_each(|z| *z /= s);
        Some((x, l))
    }

    /// `det(z − Λ_j) = (z − μ)(z − μ̄)` (or `(z − μ₁)(z − μ₂)`) for tail
    /// oscillator j, from the root's offsets to its poles: as accurate near
    /// a pole as the offsets are.
    fn resolvent_det(&self, i: usize, delta: C64, j: usize) -> C64 {
        let k = self.osc_pole[j];
        let (a, ac) = self.offsets(i, delta, k);
        if self.poles[k].real {
            a * self.offsets(i, delta, k + 1).0
        } else {
            a * ac
        }
    }

    /// The real modal form from the converged roots, verified, in the
    /// original coordinates (`A = D B D⁻¹`).
    fn finish(&self, B: &DMatrix<f64>, d: &[f64], deltas: &[C64]) -> Option<ModalForm> {
        let n = self.n;
        let mut Tb = DMatrix::<f64>::zeros(n, n);
        let mut Tib = DMatrix::<f64>::zeros(n, n);
        let mut blocks = Vec::with_capacity(self.poles.len());
        let mut col = 0;
        for (i, pi) in self.poles.iter().enumerate() {
            let z = pi.mu + deltas[i];
            let (x, l) = self.vectors(i, deltas[i])?;
            if pi.real {
                if col >= n {
                    return None;
                }
                for r in 0..n {
                    Tb[(r, col)] = x[r].re;
                    Tib[(col, r)] = l[r].re;
                }
                blocks.push(Block::Real {
                    offset: col,
                    sigma: z.re,
                });
                col += 1;
            } else {
                if z.im <= 0.0 || z.im.is_nan() || col + 1 >= n {
                    return None;
                }
                for r in 0..n {
                    Tb[(r, col)] = x[r].re;
                    Tb[(r, col + 1)] = x[r].im;
                    Tib[(col, r)] = 2.0 * l[r].re;
                    Tib[(col + 1, r)] = -2.0 * l[r].im;
                }
                blocks.push(Block::Pair {
                    offset: col,
                    sigma: z.re,
                    omega: z.im,
                });
                col += 2;
            }
        }
        if col != n {
            return None;
        }
        // B T through the structure: the core rows A_cc T_c + X (Qᵀ T_t),
        // the tail rows Λ_t T_t + P (Y T_c + Z Qᵀ T_t)
        let Tc = DMatrix::from_fn(self.core.len(), n, |r, c| Tb[(self.core[r], c)]);
        let Tt = DMatrix::from_fn(self.tail.len(), n, |r, c| Tb[(self.tail[r], c)]);
        let QT = self.Qm.transpose() * &Tt;
        let top = &self.Acc * &Tc + &self.Xc * &QT;
        let mut bottom = &self.P * (&self.Yc * &Tc + &self.Z * &QT);
        for (j, lm) in self.lam.iter().enumerate() {
            for c in 0..n {
                let (t0, t1) = (Tt[(2 * j, c)], Tt[(2 * j + 1, c)]);
                bottom[(2 * j, c)] += lm[0] * t0 + lm[1] * t1;
                bottom[(2 * j + 1, c)] += lm[2] * t0 + lm[3] * t1;
            }
        }
        let mut BT = DMatrix::<f64>::zeros(n, n);
        for (r, &s) in self.core.iter().enumerate() {
            BT.row_mut(s).copy_from(&top.row(r));
        }
        for (r, &s) in self.tail.iter().enumerate() {
            BT.row_mut(s).copy_from(&bottom.row(r));
        }
        subtract_blocks(&mut BT, &Tb, &blocks);
        // every column an eigenvector to 1e-12 of ‖B‖ (repeated poles are
        // welcome where their vectors are: the oscillators' own, exactly)
        let bn = B.norm();
        let exact = (0..n).all(|c| BT.column(c).norm() <= 1e-12 * bn * Tb.column(c).norm());
        if !exact {
            return None;
        }
        // back to A's coordinates, each (pair of) column(s) of unit norm
        let mut T = Tb;
        let mut Tinv = Tib;
        for (r, dr) in d.iter().enumerate() {
            T.row_mut(r).scale_mut(*dr);
            Tinv.column_mut(r).scale_mut(1.0 / dr);
        }
        for b in &blocks {
            let (o, w) = match *b {
                Block::Real { offset, .. } => (offset, 1),
                Block::Pair { offset, .. } => (offset, 2),
            };
            let norm = T.columns(o, w).norm();
            if !(norm > 0.0 && norm.is_finite()) {
                return None;
            }
            T.columns_mut(o, w).scale_mut(1.0 / norm);
            Tinv.rows_mut(o, w).scale_mut(norm);
        }
        // T⁻¹ is the inverse: T⁻¹ (T v) = v for two fixed vectors. Nearly
        // repeated roots (a nearly symmetric mount) can leave a left vector
        // inexact where the right ones verify: then T is inverted outright,
        // O(n³) but far cheaper than the dense Schur form
        let inverts = |Tinv: &DMatrix<f64>| {
            [1usize, 2].iter().all(|seed| {
                let v = DVector::from_fn(n, |r, _| 1.0 + (((r * 7919 + seed * 104_729) % 2003) as f64) / 2003.0);
                let back = Tinv * (&T * &v);
                (&back - &v).amax() / v.amax() < 1e-10
            })
        };
        if !inverts(&Tinv) {
            Tinv = T.clone().try_inverse()?;
            if !inverts(&Tinv) {
                return None;
            }
        }
        let norm1 = |M: &DMatrix<f64>| M.column_iter().map(|c| c.lp_norm(1)).fold(0.0, f64::max);
        let cond = norm1(&T) * norm1(&Tinv);
        let conditioned = cond < 1e10;
        if !conditioned {
            return None;
        }
        Some((blocks, T, Tinv))
    }
}

/// The undamped natural frequencies `ω` (K φ = ω² M φ), ascending, from the
/// symmetric part of K (the preload's geometric stiffness is not symmetric)
/// and as `√|ω²|` (a mount the preload makes unstable has negative ones):
/// starts, not results. None if M is not positive definite.
fn undamped_frequencies(M: &DMatrix<f64>, K: &DMatrix<f64>) -> Option<Vec<f64>> {
    let n = M.nrows();
    if K.shape() != (n, n) || n == 0 {
        return None;
    }
    let diagonal = (0..n).all(|i| (0..n).all(|j| i == j || M[(i, j)] == 0.0));
    let S = if diagonal {
        if !(0..n).all(|i| M[(i, i)] > 0.0) {
            return None;
        }
        DMatrix::from_fn(n, n, |i, j| K[(i, j)] / (M[(i, i)] * M[(j, j)]).sqrt())
    } else {
        let L = M.clone().cholesky()?.l();
        let X = L.solve_lower_triangular(K)?;
        L.solve_lower_triangular(&X.transpose())?
    };
    let S = (&S + S.transpose()) * 0.5;
    let w2 = S.symmetric_eigenvalues();
    if !w2.iter().all(|x| x.is_finite()) {
        return None;
    }
    let mut w: Vec<f64> = w2.iter().map(|x| x.abs().sqrt()).collect();
    w.sort_by(f64::total_cmp);
    Some(w)
}

impl Partition {
    /// Starts from the undamped natural frequencies where every pole is a
    /// complex pair: the k-th frequency for the k-th pole by size, with that pole's
    /// damping ratio. Strong coupling (heavy joint masses on a stiff
    /// residual spring) moves the plate's poles by more than their spacing;
    /// from its own pole, a root would crawl there over many sweeps, from
    /// the undamped frequency it converges in a few.
    fn undamped_starts(&self, omegas: &[f64], deltas: &mut [C64]) {
        if omegas.len() != self.poles.len() || self.poles.iter().any(|p| p.real) {
            return;
        }
        let mut order: Vec<usize> = (0..self.poles.len()).collect();
        order.sort_by(|&a, &b| cabs(self.poles[a].mu).total_cmp(&cabs(self.poles[b].mu)));
        let mut starts = vec![C64::new(0.0, 0.0); deltas.len()];
        for (&k, &w) in order.iter().zip(omegas) {
            let mu = self.poles[k].mu;
            let zeta = (-mu.re / cabs(mu)).clamp(0.0, 0.99);
            starts[k] = C64::new(-zeta * w, w * (1.0 - zeta * zeta).sqrt()) - mu;
            if starts[k] == C64::new(0.0, 0.0) {
                return;
            }
        }
        deltas.copy_from_slice(&starts);
    }
}

/// The structured path ([`modal_form`]), or None where it cannot vouch for
/// its result.
fn structured(
    A: &DMatrix<f64>,
    osc: &[Oscillator],
    undamped: Option<(&DMatrix<f64>, &DMatrix<f64>)>,
) -> Option<ModalForm> {
    let n = A.nrows();
    let mut used = vec![false; n];
    for o in osc {
        if o.pos >= n || o.vel >= n || o.pos == o.vel || used[o.pos] || used[o.vel] {
            return None;
        }
        if !(o.k > 0.0 && o.k.is_finite() && o.c >= 0.0 && o.c.is_finite()) {
            return None;
        }
        used[o.pos] = true;
        used[o.vel] = true;
    }
    let d = balance(A);
    let B = DMatrix::from_fn(n, n, |r, c| A[(r, c)] * d[c] / d[r]);
    let lam: Vec<[f64; 4]> = osc
        .iter()
        .map(|o| {
            let s = d[o.vel] / d[o.pos];
            [0.0, s, -o.k / s, -o.c]
        })
        .collect();
    let mut in_tail = vec![true; osc.len()];
    let omegas = undamped.and_then(|(M, K)| undamped_frequencies(M, K));
    for _ in 0..8 {
        let part = Partition::new(&B, osc, &lam, &in_tail)?;
        match part.starts() {
            Ok(mut deltas) => {
                // (no coupling at all: every root is its pole, exactly)
                if let Some(w) = omegas.as_ref().filter(|_| part.p * part.q > 0) {
                    part.undamped_starts(w, &mut deltas);
                }
                part.iterate(&mut deltas)?;
                return part.finish(&B, &d, &deltas);
            }
            Err(bad) => {
                for m in bad {
                    in_tail[m] = false;
                }
                if in_tail.iter().filter(|&&t| t).count() < MIN_OSCILLATORS / 2 {
                    return None;
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{FoundationKind, IsolatorConfig, JointMasses};
    use crate::statespace::Realisation;
    use crate::system::Model;

    fn realisation(cfg: &IsolatorConfig) -> Realisation {
        Realisation::new(&Model::new(cfg).expect("model")).expect("realisation")
    }

    fn with_modes(mut cfg: IsolatorConfig, n: usize) -> IsolatorConfig {
        if let FoundationKind::ClampedPlate(p) = &mut cfg.foundation.kind {
            p.modes = n;
        }
        cfg
    }

    /// What a modal form must be, checked densely against A itself: every
    /// block an eigenpair (`A T = T A_z` to 1e-12 of ‖A‖ ‖T‖), T⁻¹ the
    /// inverse (1e-9), and the frequency response `T (jω − A_z)⁻¹ T⁻¹ B`
    /// the direct solve's `(jω − A)⁻¹ B` to 1e-9 of its largest entry, at
    /// 7 and 120 Hz.
    fn assert_exact(r: &Realisation, (blocks, T, Tinv): &ModalForm, what: &str) {
        let (A, n) = (&r.A, r.A.nrows());
        let mut Az = DMatrix::<f64>::zeros(n, n);
        for b in blocks {
            match *b {
                Block::Real { offset, sigma } => Az[(offset, offset)] = sigma,
                Block::Pair { offset, sigma, omega } => {
                    Az[(offset, offset)] = sigma;
                    Az[(offset + 1, offset + 1)] = sigma;
                    Az[(offset, offset + 1)] = omega;
                    Az[(offset + 1, offset)] = -omega;
                }
            }
        }
        let resid = (A * T - T * &Az).norm() / (A.norm() * T.norm());
        assert!(resid < 1e-12, "{what}: residual {resid:e}");
        let inv = (Tinv * T - DMatrix::<f64>::identity(n, n)).amax();
        assert!(inv < 1e-9, "{what}: T⁻¹ T − I = {inv:e}");
        for f in [7.0, 120.0] {
            let jw = C64::new(0.0, 2.0 * std::f64::consts::PI * f);
            let B = r.B.map(|x| C64::new(x, 0.0));
            let mut sys = A.map(|a| C64::new(-a, 0.0));
            for i in 0..n {
                sys[(i, i)] += jw;
            }
            let direct = sys.lu().solve(&B).expect("not a pole");
            let bz = Tinv.map(|x| C64::new(x, 0.0)) * &B;
            let mut zs = DMatrix::<C64>::zeros(n, B.ncols());
            for b in blocks {
                let (o, w, s, om) = match *b {
                    Block::Real { offset, sigma } => (offset, 1, sigma, 0.0),
                    Block::Pair { offset, sigma, omega } => (offset, 2, sigma, omega),
                };
                for c in 0..B.ncols() {
                    if w == 1 {
                        zs[(o, c)] = bz[(o, c)] / (jw - s);
                    } else {
                        // (jω − [[σ, ω], [−ω, σ]])⁻¹ = [[jω−σ, ω], [−ω, jω−σ]] / ((jω−σ)² + ω²)
                        let d = jw - s;
                        let det = d * d + om * om;
                        let (b1, b2) = (bz[(o, c)], bz[(o + 1, c)]);
                        zs[(o, c)] = (d * b1 + om * b2) / det;
                        zs[(o + 1, c)] = (-om * b1 + d * b2) / det;
                    }
                }
            }
            let modal = T.map(|x| C64::new(x, 0.0)) * zs;
            let scale = direct.iter().map(|z| z.norm()).fold(0.0, f64::max);
            let err = (&modal - &direct).iter().map(|z| z.norm()).fold(0.0, f64::max) / scale;
            assert!(err < 1e-9, "{what}: frequency response at {f} Hz off by {err:e}");
        }
    }

    #[test]
    fn the_structured_form_is_exact_where_it_is_taken() {
        // the paper preset (heavy joint masses on the stiff residual spring:
        // the modes move by more than their spacing), 30 to 400 modes (at
        // 100, one root's last steps are rounding: the convergence test
        // allows for it); without
        // the residual flexibility (the joint masses on the modes: M not
        // diagonal); without joint masses; with the preload stiffness
        let mut cases: Vec<(String, IsolatorConfig)> = [30, 60, 100, 200, 400]
            .iter()
            .map(|&n| (format!("paper, {n} modes"), with_modes(IsolatorConfig::paper(), n)))
            .collect();
        let mut no_residual = with_modes(IsolatorConfig::paper(), 120);
        if let FoundationKind::ClampedPlate(p) = &mut no_residual.foundation.kind {
            p.residual_flexibility = false;
        }
        cases.push(("no residual flexibility".into(), no_residual.clone()));
        let mut light = no_residual;
        light.foundation.joint_masses = JointMasses::None;
        cases.push(("no residual flexibility, no joint masses".into(), light));
        let mut preload = with_modes(IsolatorConfig::paper(), 120);
        preload.preload_stiffness = true;
        cases.push(("preload stiffness".into(), preload));
        for (what, cfg) in &cases {
            let r = realisation(cfg);
            let form = structured(&r.A, &r.oscillators, r.undamped())
                .unwrap_or_else(|| panic!("{what}: the structured path was not taken"));
            assert_exact(&r, &form, what);
        }
    }

    #[test]
    fn without_the_undamped_starts_the_iteration_still_converges() {
        // massless joints leave first-order states (no second-order
        // undamped problem): the roots start from their poles shifted to
        // first order, and either converge to an exact form or the dense
        // path takes over; here they converge
        let mut cfg = with_modes(IsolatorConfig::paper(), 60);
        cfg.foundation.joint_masses = JointMasses::None;
        let r = realisation(&cfg);
        assert!(r.undamped().is_none(), "massless joints are first-order states");
        let form = structured(&r.A, &r.oscillators, None).expect("structured path");
        assert_exact(&r, &form, "massless joints");
        // and the paper preset from its poles alone
        let r = realisation(&with_modes(IsolatorConfig::paper(), 60));
        let form = structured(&r.A, &r.oscillators, None).expect("structured path");
        assert_exact(&r, &form, "paper without the undamped starts");
    }

    /// A mirror-symmetric 6-3 hexapod on the paper's plate (tops on
    /// r = 0.13 m, bottom pairs on r = 0.22 m at ±0.45 rad, 3e6 N/m and
    /// 300 N·s/m), its symmetry broken by moving B1 by `delta` in x.
    fn hexapod(modes: usize, delta: f64) -> IsolatorConfig {
        let mut cfg = with_modes(IsolatorConfig::paper(), modes);
        for (j, phi) in [90.0f64, 210.0, 330.0].iter().enumerate() {
            let p = phi.to_radians();
            cfg.top[j] = nalgebra::Vector3::new(0.13 * p.cos(), 0.13 * p.sin(), -0.37);
            for (s, side) in [-1.0, 1.0].iter().enumerate() {
                let q = p + side * 0.45;
                cfg.bottom[2 * j + s] = nalgebra::Vector3::new(0.22 * q.cos(), 0.22 * q.sin(), 0.0);
                cfg.limbs[2 * j + s].top_joint = j;
                cfg.limbs[2 * j + s].stiffness = 3e6;
                cfg.limbs[2 * j + s].damping = 300.0;
            }
        }
        cfg.bottom[0].x += delta;
        cfg.source.centre = None;
        cfg
    }

    #[test]
    fn a_nearly_symmetric_mount_takes_the_structured_path_too() {
        // nearly repeated roots leave some left vectors inexact at 400
        // modes: T is then inverted outright, and the form stays exact
        let r = realisation(&hexapod(400, 1e-3));
        let form = structured(&r.A, &r.oscillators, r.undamped()).expect("the structured path");
        assert_exact(&r, &form, "hexapod broken by 1e-3, 400 modes");
    }

    #[test]
    fn whatever_path_is_taken_the_form_is_exact() {
        // a mirror-symmetric hexapod's repeated poles are the dense path's
        // (the structured one declines them); the form is exact either way
        let r = realisation(&hexapod(60, 0.0));
        let form = modal_form(&r.A, &r.oscillators, r.undamped()).expect("a modal form");
        assert_exact(&r, &form, "symmetric hexapod");
    }

    #[test]
    fn uncoupled_oscillators_are_their_own_modes() {
        // A block diagonal (no core, P and Q empty): every root is its pole
        // and every eigenvector the oscillator's own, exactly
        let m = 30;
        let mut A = DMatrix::<f64>::zeros(2 * m, 2 * m);
        let osc: Vec<Oscillator> = (0..m)
            .map(|j| {
                let (k, c) = ((1.0 + j as f64).powi(2) * 1e4, 0.02 * (1.0 + j as f64) * 1e2);
                A[(j, m + j)] = 1.0;
                A[(m + j, j)] = -k;
                A[(m + j, m + j)] = -c;
                Oscillator {
                    pos: j,
                    vel: m + j,
                    k,
                    c,
                }
            })
            .collect();
        let M = DMatrix::<f64>::identity(m, m);
        let K = DMatrix::from_fn(m, m, |i, j| if i == j { osc[i].k } else { 0.0 });
        let (blocks, T, Tinv) = structured(&A, &osc, Some((&M, &K))).expect("structured path");
        let mut R = &A * &T;
        subtract_blocks(&mut R, &T, &blocks);
        assert!(R.amax() < 1e-12 * A.amax(), "residual {:e}", R.amax());
        assert!((&Tinv * &T - DMatrix::<f64>::identity(2 * m, 2 * m)).amax() < 1e-12);
        for b in &blocks {
            let Block::Pair { sigma, omega, .. } = *b else {
                panic!("a real pole")
            };
            let (k, c) = (sigma * sigma + omega * omega, -2.0 * sigma);
            assert!(
                osc.iter()
                    .any(|o| (o.k - k).abs() < 1e-12 * k && (o.c - c).abs() < 1e-12 * o.c)
            );
        }
    }

    #[test]
    fn null_vectors_of_a_singular_matrix() {
        // M = u vᵀ-deficient: rank p − 1 by construction
        let p = 5;
        let c = |a: f64, b: f64| C64::new(a, b);
        let mut M = vec![c(0.0, 0.0); p * p];
        for r in 0..p {
            for k in 0..p - 1 {
                let (a, b) = (((r * 7 + k * 3) % 11) as f64 - 5.0, ((r + 2 * k) % 5) as f64);
                let (x, y) = ((k + 1) as f64, (k % 3) as f64 - 1.0);
                M[r * p + k] = c(a, b);
                M[r * p + p - 1] += c(a, b) * c(x, y);
            }
        }
        // last column = Σ columns · coefficients: a right null vector exists
        let (x, y) = null_vectors(&M, p).expect("null vectors");
        let mx: f64 = (0..p)
            .map(|r| cabs((0..p).map(|k| M[r * p + k] * x[k]).sum()))
            .fold(0.0, f64::max);
        let ym: f64 = (0..p)
            .map(|k| cabs((0..p).map(|r| y[r] * M[r * p + k]).sum()))
            .fold(0.0, f64::max);
        assert!(mx < 1e-13 && ym < 1e-13, "|M x| = {mx:e}, |yᵀ M| = {ym:e}");
    }
}
