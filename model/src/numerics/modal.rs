//! The real modal form of a state matrix (docs/model.md §5): the blocks of
//! `A = T A_z T⁻¹` from a balanced, bounded real Schur decomposition with
//! repeated poles taken as one eigenspace, and what the exact stepping does
//! with them block by block (static solutions, exponentials, the Lyapunov
//! equation of the energies). Shared by the time-domain model, the coupled
//! system's modes and the components.

#![allow(non_snake_case)]

use crate::C64;
use crate::error::Error;
use crate::portable;
use nalgebra::{DMatrix, DVector};

/// One diagonal block of the real modal form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Block {
    /// A real pole σ at state `offset`.
    Real {
        /// State index.
        offset: usize,
        /// The pole, 1/s.
        sigma: f64,
    },
    /// A pole pair σ ± jω at states `offset`, `offset + 1`.
    Pair {
        /// State index of the first of the two.
        offset: usize,
        /// Real part, 1/s.
        sigma: f64,
        /// Imaginary part (> 0), rad/s.
        omega: f64,
    },
}

/// `A_z⁻¹ B` for block-diagonal A_z (`[[σ, ω], [−ω, σ]]⁻¹ = [[σ, −ω], [ω, σ]]/(σ² + ω²)`);
/// a zero pole (a free rigid-body motion) has no static equilibrium.
pub(crate) fn block_solve(blocks: &[Block], B: &DMatrix<f64>) -> Result<DMatrix<f64>, Error> {
    let mut X = DMatrix::zeros(B.nrows(), B.ncols());
    for b in blocks {
        match *b {
            Block::Real { offset, sigma } => {
                if sigma == 0.0 {
                    return Err(Error::field(
                        "",
                        "the time-domain model has a zero pole (a free rigid-body motion)",
                    ));
                }
                for j in 0..B.ncols() {
                    X[(offset, j)] = B[(offset, j)] / sigma;
                }
            }
            Block::Pair { offset, sigma, omega } => {
                let r = sigma * sigma + omega * omega;
                for j in 0..B.ncols() {
                    let (b1, b2) = (B[(offset, j)], B[(offset + 1, j)]);
                    X[(offset, j)] = (sigma * b1 - omega * b2) / r;
                    X[(offset + 1, j)] = (omega * b1 + sigma * b2) / r;
                }
            }
        }
    }
    Ok(X)
}

/// `e^{A_b h}` per block as `[e11, e12, e21, e22]` (real blocks use e11):
/// `e^{σh} [[cos ωh, sin ωh], [−sin ωh, cos ωh]]` for a pair.
pub(crate) fn block_exponentials(blocks: &[Block], h: f64) -> Vec<[f64; 4]> {
    blocks
        .iter()
        .map(|b| match *b {
            Block::Real { sigma, .. } => [portable::exp(sigma * h), 0.0, 0.0, 0.0],
            Block::Pair { sigma, omega, .. } => {
                let es = portable::exp(sigma * h);
                let (sn, cs) = portable::sin_cos(omega * h);
                [es * cs, es * sn, -es * sn, es * cs]
            }
        })
        .collect()
}

/// Modal coordinates smaller than this are set to zero as they decay
/// ([`advance`]). The state is in SI units, so 1e-150 is far below any
/// physical amplitude (and below the round-off of every output), and far
/// above the subnormal numbers (< 2.2e-308) a decaying transient would
/// otherwise reach after a long run: arithmetic on those takes the
/// processor's slow path, about a hundred times slower, and the products
/// with the output matrices would underflow too.
pub(crate) const DECAYED: f64 = 1e-150;

/// `w ← e^{A_z h} w` with the block exponentials `e`; what has decayed
/// below [`DECAYED`] becomes 0.
pub(crate) fn advance(blocks: &[Block], e: &[[f64; 4]], w: &mut [f64]) {
    for (b, e) in blocks.iter().zip(e) {
        match *b {
            Block::Real { offset, .. } => w[offset] *= e[0],
            Block::Pair { offset, .. } => {
                let (w1, w2) = (w[offset], w[offset + 1]);
                w[offset] = e[0] * w1 + e[1] * w2;
                w[offset + 1] = e[2] * w1 + e[3] * w2;
            }
        }
    }
    for x in w.iter_mut() {
        *x = if x.abs() < DECAYED { 0.0 } else { *x };
    }
}

/// The diagonal balancing of `A` (the classic row/column-norm iteration, in
/// powers of two): `d` with `D⁻¹ A D` of comparable row and column norms.
pub(crate) fn balance(A: &DMatrix<f64>) -> Vec<f64> {
    let n = A.nrows();
    let mut d = vec![1.0f64; n];
    for _ in 0..100 {
        let mut converged = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0f64, 0.0f64);
            for j in 0..n {
                if j != i {
                    c += (A[(j, i)] * d[i] / d[j]).abs();
                    r += (A[(i, j)] * d[j] / d[i]).abs();
                }
            }
            if !(c > 0.0 && r > 0.0 && c.is_finite() && r.is_finite()) {
                continue;
            }
            // the power of two nearest to √(r / c), kept inside the range
            // where d and 1/d stay normal numbers
            let e = (0.5 * (r / c).log2()).round().clamp(-60.0, 60.0);
            let f = 2f64.powi(e as i32);
            if !(d[i] * f).is_normal() || !(1.0 / (d[i] * f)).is_normal() {
                continue;
            }
            // scale only if it reduces the row plus column norm noticeably
            if (c * f + r / f) < 0.95 * (c + r) {
                d[i] *= f;
                converged = false;
            }
        }
        if converged {
            break;
        }
    }
    d
}

/// Eigenvalues closer than this, relative to their size, are one eigenvalue
/// of the modal form: the repeated poles of a symmetric mount, split only by
/// rounding (amplified by the state matrix's non-normality: 1e-10 for
/// mirror-symmetric hexapods on the paper's plate).
const CLUSTER_REL: f64 = 1e-8;

/// The real modal form `A = T A_z T⁻¹`: the blocks of A_z, T and T⁻¹.
pub(crate) type ModalForm = (Vec<Block>, DMatrix<f64>, DMatrix<f64>);

/// Real modal form of A from its real Schur form `A = Q S Qᵀ`: eigenvectors
/// of the quasi-triangular S by back substitution, then `x = Q y`.
///
/// Adjacent diagonal blocks of S with (nearly) the same eigenvalue λ — a
/// repeated pole — form a cluster C. Their individual eigenvectors are
/// ill-determined (nearly parallel: the back substitution divides by the
/// rounding-level gap), but the eigenspace is not: it is the null space of
/// `C − λI`, whose orthonormal basis (the right singular vectors of the
/// `m` smallest singular values, `m` the multiplicity) gives `m`
/// well-conditioned modal vectors, all with the cluster's mean eigenvalue.
/// A defective cluster (a Jordan block: `C − λI` of rank above `s − m`) is
/// refused.
pub(crate) fn real_modal_form(A: &DMatrix<f64>) -> Result<ModalForm, Error> {
    let n = A.nrows();
    // balanced first: B = D⁻¹ A D with D diagonal powers of two (exact), so
    // that rounding is relative to B's rows and columns, not to the
    // largest entry of A (stiff plate modes beside soft mount modes)
    if let Some(x) = A.iter().find(|x| !x.is_finite()) {
        return Err(Error::field(
            "",
            format!(
                "the time-domain model's state matrix holds {x}: a stiffness, damping, mass, modulus or dimension \
                 is beyond double precision"
            ),
        ));
    }
    let d = balance(A);
    let B = DMatrix::from_fn(n, n, |r, c| A[(r, c)] * d[c] / d[r]);
    // a bounded number of QR sweeps (30 per eigenvalue, as LAPACK allows):
    // a matrix the iteration cannot reduce is an error, never a hang
    let (Q, S) = nalgebra::linalg::Schur::try_new(B, f64::EPSILON, 30 * n.max(1))
        .ok_or_else(|| {
            Error::field(
                "",
                "the time-domain model's eigenvalues do not converge: its time scales span more than double \
                 precision (a stiffness, damping, mass or modulus many decades from the others)",
            )
        })?
        .unpack();
    // diagonal blocks of S and their eigenvalues (ω ≥ 0 for a pair)
    let mut starts: Vec<(usize, usize)> = Vec::new();
    let mut i = 0;
    while i < n {
        if i + 1 < n && S[(i + 1, i)] != 0.0 {
            starts.push((i, 2));
            i += 2;
        } else {
            starts.push((i, 1));
            i += 1;
        }
    }
    let eigen: Vec<C64> = starts
        .iter()
        .map(|&(k, size)| {
            if size == 1 {
                C64::new(S[(k, k)], 0.0)
            } else {
                let (a, b, c, d) = (S[(k, k)], S[(k, k + 1)], S[(k + 1, k)], S[(k + 1, k + 1)]);
                let disc = 0.25 * (a - d) * (a - d) + b * c; // < 0 for a complex pair
                C64::new(0.5 * (a + d), (-disc).max(0.0).sqrt())
            }
        })
        .collect();
    // clusters of adjacent blocks of one size and (nearly) one eigenvalue
    let mut clusters: Vec<std::ops::Range<usize>> = Vec::new();
    let mut b = 0;
    while b < starts.len() {
        let mut e = b + 1;
        while e < starts.len()
            && starts[e].1 == starts[b].1
            && portable::norm(eigen[e] - eigen[b]) <= CLUSTER_REL * portable::norm(eigen[b]).max(1e-300)
        {
            e += 1;
        }
        clusters.push(b..e);
        b = e;
    }
    let scale = A.norm().max(1e-300);
    let small = 1e-14 * scale;
    // Sᵀ: the back substitution reads rows of S, contiguous in Sᵀ
    let St = S.transpose();
    // the eigenvectors of S, real and imaginary parts as columns; T = D Q Y
    let mut Y = DMatrix::<f64>::zeros(n, n);
    let mut blocks = Vec::with_capacity(starts.len());
    let mut col = 0;
    for cl in clusters {
        let (first, last) = (starts[cl.start], starts[cl.end - 1]);
        let size = first.1;
        let (c0, c1) = (first.0, last.0 + last.1);
        let m = cl.len();
        let lambda = eigen[cl.clone()].iter().fold(C64::new(0.0, 0.0), |acc, z| acc + z) / m as f64;
        // the cluster's part of each eigenvector
        let seeds: Vec<DVector<C64>> = if m == 1 {
            let mut y = DVector::<C64>::zeros(c1 - c0);
            if size == 1 {
                y[0] = C64::new(1.0, 0.0);
            } else {
                let k = c0;
                let (a, b, c, d) = (S[(k, k)], S[(k, k + 1)], S[(k + 1, k)], S[(k + 1, k + 1)]);
                if b.abs() >= c.abs() {
                    y[0] = C64::new(b, 0.0);
                    y[1] = lambda - a;
                } else {
                    y[0] = lambda - d;
                    y[1] = C64::new(c, 0.0);
                }
            }
            vec![y]
        } else {
            let s = c1 - c0;
            let mut shifted = DMatrix::<C64>::from_fn(s, s, |r, c| C64::new(S[(c0 + r, c0 + c)], 0.0));
            for d in 0..s {
                shifted[(d, d)] -= lambda;
            }
            let norm = shifted.norm().max(1e-300);
            let svd = shifted
                .try_svd(false, true, f64::EPSILON, 1000 * s)
                .ok_or_else(|| Error::field("", "the time-domain model's repeated poles do not converge"))?;
            let v_t = svd.v_t.as_ref().expect("asked for V");
            // singular values in descending order: the last m span the eigenspace
            let sv = &svd.singular_values;
            if sv[s - m] > 1e3 * CLUSTER_REL * (norm + portable::norm(lambda)) {
                return Err(Error::field(
                    "",
                    format!(
                        "the time-domain model has a defective pole {:.6e} ± {:.6e}i (multiplicity {m}, not {m} \
                         independent modes): it cannot be written in modal form; the frequency-domain model \
                         (isolator case, sweep) is not affected",
                        lambda.re, lambda.im
                    ),
                ));
            }
            (s - m..s)
                .map(|r| DVector::from_fn(s, |c, _| v_t[(r, c)].conj()))
                .collect()
        };
        for seed in seeds {
            let mut y = DVector::<C64>::zeros(n);
            y.rows_mut(c0, c1 - c0).copy_from(&seed);
            // back substitution through the blocks above the cluster
            for &(j, sz) in starts[..cl.start].iter().rev() {
                let mut r1 = C64::new(0.0, 0.0);
                let mut r2 = C64::new(0.0, 0.0);
                let row1 = St.column(j);
                for mm in j + sz..c1 {
                    r1 += row1[mm] * y[mm];
                }
                if sz == 2 {
                    let row2 = St.column(j + 1);
                    for mm in j + sz..c1 {
                        r2 += row2[mm] * y[mm];
                    }
                }
                if sz == 1 {
                    let mut piv = C64::new(S[(j, j)], 0.0) - lambda;
                    if portable::norm(piv) < small {
                        piv = C64::new(small, 0.0);
                    }
                    y[j] = -r1 / piv;
                } else {
                    let a = C64::new(S[(j, j)], 0.0) - lambda;
                    let b = C64::new(S[(j, j + 1)], 0.0);
                    let c = C64::new(S[(j + 1, j)], 0.0);
                    let d = C64::new(S[(j + 1, j + 1)], 0.0) - lambda;
                    let mut det = a * d - b * c;
                    if portable::norm(det) < small * small {
                        det = C64::new(small * small, 0.0);
                    }
                    y[j] = (-r1 * d + b * r2) / det;
                    y[j + 1] = (-a * r2 + c * r1) / det;
                }
                // keep the magnitudes bounded
                let mx = y.iter().map(|z| portable::norm(*z)).fold(0.0, f64::max);
                if mx > 1e100 {
                    y /= C64::new(mx, 0.0);
                }
            }
            if size == 1 {
                for r in 0..n {
                    Y[(r, col)] = y[r].re;
                }
                blocks.push(Block::Real {
                    offset: col,
                    sigma: lambda.re,
                });
                col += 1;
            } else {
                for r in 0..n {
                    Y[(r, col)] = y[r].re;
                    Y[(r, col + 1)] = y[r].im;
                }
                blocks.push(Block::Pair {
                    offset: col,
                    sigma: lambda.re,
                    omega: lambda.im,
                });
                col += 2;
            }
        }
    }
    // x = D Q y, each (pair of) column(s) of unit norm
    let mut T = &Q * &Y;
    for (r, dr) in d.iter().enumerate() {
        T.row_mut(r).scale_mut(*dr);
    }
    for b in &blocks {
        let (o, w) = match *b {
            Block::Real { offset, .. } => (offset, 1),
            Block::Pair { offset, .. } => (offset, 2),
        };
        let norm = T.columns(o, w).norm().max(1e-300);
        T.columns_mut(o, w).scale_mut(1.0 / norm);
    }
    // verify A T = T A_z
    let mut r = A * &T;
    subtract_blocks(&mut r, &T, &blocks);
    let resid = r.norm() / (scale * T.norm());
    let Tinv = T.clone().try_inverse();
    // the 1-norm condition number (within a factor n of the 2-norm one)
    let norm1 = |M: &DMatrix<f64>| M.column_iter().map(|c| c.lp_norm(1)).fold(0.0, f64::max);
    let cond = match &Tinv {
        Some(inv) => norm1(&T) * norm1(inv),
        None => f64::INFINITY,
    };
    if !resid.is_finite() || T.iter().any(|x| !x.is_finite()) {
        return Err(Error::field(
            "",
            "the time-domain model's modal form overflows double precision: a stiffness, damping, mass, modulus or \
             dimension is too large for the others",
        ));
    }
    if !(resid < 1e-9 && cond < 1e10) {
        return Err(Error::field(
            "",
            format!(
                "the time-domain model has no well-conditioned modal basis (residual {resid:.1e}, \
                 condition number {cond:.1e}): repeated or defective poles, as a mirror-symmetric mount can \
                 give; the frequency-domain model (isolator case, sweep) is not affected"
            ),
        ));
    }
    let Tinv = Tinv.expect("a finite condition number");
    Ok((blocks, T, Tinv))
}

/// `R ← R − T A_z`, block by block: a real pole scales its column, a pair
/// `[t1 t2] [[σ, ω], [−ω, σ]] = [σ t1 − ω t2, ω t1 + σ t2]` mixes its two
/// (the residual `A T − T A_z` of a modal form from `R = A T`).
pub(crate) fn subtract_blocks(R: &mut DMatrix<f64>, T: &DMatrix<f64>, blocks: &[Block]) {
    for b in blocks {
        match *b {
            Block::Real { offset, sigma } => R.column_mut(offset).axpy(-sigma, &T.column(offset), 1.0),
            Block::Pair { offset, sigma, omega } => {
                let (t1, t2) = (T.column(offset), T.column(offset + 1));
                R.column_mut(offset).axpy(-sigma, &t1, 1.0);
                R.column_mut(offset).axpy(omega, &t2, 1.0);
                R.column_mut(offset + 1).axpy(-omega, &t1, 1.0);
                R.column_mut(offset + 1).axpy(-sigma, &t2, 1.0);
            }
        }
    }
}

/// Solves `A_zᵀ P + P A_z = −Q` for block-diagonal A_z, block by block.
pub(crate) fn lyapunov(blocks: &[Block], Q: &DMatrix<f64>) -> DMatrix<f64> {
    let n = Q.nrows();
    let mut P = DMatrix::zeros(n, n);
    let mat = |b: &Block| -> (usize, usize, [[f64; 2]; 2]) {
        match *b {
            Block::Real { offset, sigma } => (offset, 1, [[sigma, 0.0], [0.0, 0.0]]),
            Block::Pair { offset, sigma, omega } => (offset, 2, [[sigma, omega], [-omega, sigma]]),
        }
    };
    for bi in blocks {
        let (oi, si, ai) = mat(bi);
        for bj in blocks {
            let (oj, sj, aj) = mat(bj);
            // unknown X (si × sj): A_iᵀ X + X A_j = −Q_ij; vec row-major
            let m = si * sj;
            let mut sys = [[0.0f64; 4]; 4];
            let mut rhs = [0.0f64; 4];
            for r in 0..si {
                for c in 0..sj {
                    let row = r * sj + c;
                    rhs[row] = -Q[(oi + r, oj + c)];
                    // (A_iᵀ X)_{rc} = Σ_k A_i[k][r] X_{kc}
                    for k in 0..si {
                        sys[row][k * sj + c] += ai[k][r];
                    }
                    // (X A_j)_{rc} = Σ_k X_{rk} A_j[k][c]
                    for k in 0..sj {
                        sys[row][r * sj + k] += aj[k][c];
                    }
                }
            }
            let x = solve_small(&mut sys, &mut rhs, m);
            for r in 0..si {
                for c in 0..sj {
                    P[(oi + r, oj + c)] = x[r * sj + c];
                }
            }
        }
    }
    // symmetric to round-off; symmetrise
    (&P + P.transpose()) * 0.5
}

fn solve_small(a: &mut [[f64; 4]; 4], b: &mut [f64; 4], m: usize) -> [f64; 4] {
    for k in 0..m {
        let mut p = k;
        for i in k + 1..m {
            if a[i][k].abs() > a[p][k].abs() {
                p = i;
            }
        }
        a.swap(k, p);
        b.swap(k, p);
        for i in k + 1..m {
            let l = a[i][k] / a[k][k];
            for j in k..m {
                a[i][j] -= l * a[k][j];
            }
            b[i] -= l * b[k];
        }
    }
    let mut x = [0.0; 4];
    for k in (0..m).rev() {
        let mut s = b[k];
        for j in k + 1..m {
            s -= a[k][j] * x[j];
        }
        x[k] = s / a[k][k];
    }
    x
}
