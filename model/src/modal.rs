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
fn balance(A: &DMatrix<f64>) -> Vec<f64> {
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

/// The real modal form `A = T A_z T⁻¹` of a state matrix (docs/model.md
/// §5), from the balanced `B = D⁻¹ A D` (D diagonal powers of two, exact, so
/// that rounding is relative to B's rows and columns, not to the largest
/// entry of A: stiff plate modes beside soft mount modes): faer's dense
/// eigensolver when the spectrum has no near-repeated eigenvalue
/// ([`separated_modal_form`], the usual case and the fast one), else
/// [`schur_modal_form`] with its treatment of repeated poles.
pub(crate) fn real_modal_form(A: &DMatrix<f64>) -> Result<ModalForm, Error> {
    let (form, _) = real_modal_form_by(A)?;
    Ok(form)
}

/// Which path gave a modal form.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ModalPath {
    /// [`separated_modal_form`].
    Separated,
    /// [`schur_modal_form`].
    Schur,
}

/// [`real_modal_form`], and which path it took.
pub(crate) fn real_modal_form_by(A: &DMatrix<f64>) -> Result<(ModalForm, ModalPath), Error> {
    let n = A.nrows();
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
    if let Some(form) = separated_modal_form(A, &B, &d) {
        return Ok((form, ModalPath::Separated));
    }
    Ok((schur_modal_form(A, B, &d)?, ModalPath::Schur))
}

/// Real modal form of A from the real Schur form `B = Q S Qᵀ` of its
/// balanced `B = D⁻¹ A D`: eigenvectors of the quasi-triangular S by back
/// substitution, then `x = D Q y`.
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
fn schur_modal_form(A: &DMatrix<f64>, B: DMatrix<f64>, d: &[f64]) -> Result<ModalForm, Error> {
    let n = A.nrows();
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
    verified(A, blocks, T)
}

/// Eigenvalues closer than this, relative to their size, send the modal
/// form to the Schur path ([`real_modal_form`]), whose cluster treatment
/// gives repeated poles a well-conditioned eigenspace: the fast path takes
/// only the spectra in which the Schur path would find no repeated pole
/// (it compares every pair, not only neighbours in the Schur order). The
/// circular plate's cos/sin pairs that the joints barely split (4e-8
/// apart at 400 modes of the paper's plate) are distinct poles with well
/// determined, nearly orthogonal eigenvectors, and pass.
const SEPARATED_REL: f64 = CLUSTER_REL;

/// The fast path of [`real_modal_form`]: the eigenvalues and right
/// eigenvectors of the balanced `B = D⁻¹ A D` by faer's dense solver
/// (blocked Hessenberg reduction, multishift QR with aggressive early
/// deflation, back substitution: LAPACK's algorithm, about three times
/// nalgebra's Francis QR at several hundred states), `T = D X`. `None`
/// when the solver fails, when two eigenvalues are within
/// [`SEPARATED_REL`] of each other, or when the result misses the checks
/// of [`verified`]: then the Schur path decides.
fn separated_modal_form(A: &DMatrix<f64>, B: &DMatrix<f64>, d: &[f64]) -> Option<ModalForm> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::{self, ComputeEigenvectors, EvdParams};
    let n = B.nrows();
    if n == 0 {
        return None;
    }
    let b = faer::Mat::<f64>::from_fn(n, n, |r, c| B[(r, c)]);
    let mut s_re = faer::diag::Diag::<f64>::zeros(n);
    let mut s_im = faer::diag::Diag::<f64>::zeros(n);
    let mut x = faer::Mat::<f64>::zeros(n, n);
    let params: faer::Spec<EvdParams, f64> = Default::default();
    let par = faer::Par::Seq;
    let need = evd::evd_scratch::<f64>(n, ComputeEigenvectors::No, ComputeEigenvectors::Yes, par, params);
    let mut buffer = MemBuffer::try_new(need).ok()?;
    evd::evd_real(
        b.as_ref(),
        s_re.as_mut(),
        s_im.as_mut(),
        None,
        Some(x.as_mut()),
        par,
        MemStack::new(&mut buffer),
        params,
    )
    .ok()?;
    // the blocks: a real eigenvalue, or a pair σ ± jω (ω > 0 first) whose
    // two columns are the real and imaginary parts of the eigenvector of σ + jω
    let mut blocks = Vec::with_capacity(n);
    let mut eigen = Vec::with_capacity(n);
    let mut i = 0;
    while i < n {
        let (sigma, omega) = (s_re[i], s_im[i]);
        if !(sigma.is_finite() && omega.is_finite()) {
            return None;
        }
        if omega == 0.0 {
            blocks.push(Block::Real { offset: i, sigma });
            i += 1;
        } else if omega > 0.0 && i + 1 < n && s_re[i + 1] == sigma && s_im[i + 1] == -omega {
            blocks.push(Block::Pair {
                offset: i,
                sigma,
                omega,
            });
            i += 2;
        } else {
            return None;
        }
        eigen.push(C64::new(sigma, omega));
    }
    for (k, a) in eigen.iter().enumerate() {
        for b in &eigen[k + 1..] {
            if portable::norm(a - b) <= SEPARATED_REL * portable::norm(*a).max(portable::norm(*b)) {
                return None;
            }
        }
    }
    let mut T = DMatrix::from_fn(n, n, |r, c| d[r] * x[(r, c)]);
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
    }
    verified(A, blocks, T).ok()
}

/// The eigenvalues of A (a pair as σ ± jω): faer's dense solver on the
/// balanced matrix, nalgebra's Francis QR where faer does not converge.
pub(crate) fn eigenvalues(A: &DMatrix<f64>) -> Result<Vec<C64>, Error> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::{self, ComputeEigenvectors, EvdParams};
    let n = A.nrows();
    if A.iter().any(|x| !x.is_finite()) {
        return Err(Error::field(
            "",
            "the state matrix is not finite: a stiffness, damping, mass, modulus or dimension is beyond double precision",
        ));
    }
    let d = balance(A);
    let b = faer::Mat::<f64>::from_fn(n, n, |r, c| A[(r, c)] * d[c] / d[r]);
    let mut s_re = faer::diag::Diag::<f64>::zeros(n);
    let mut s_im = faer::diag::Diag::<f64>::zeros(n);
    let params: faer::Spec<EvdParams, f64> = Default::default();
    let par = faer::Par::Seq;
    let need = evd::evd_scratch::<f64>(n, ComputeEigenvectors::No, ComputeEigenvectors::No, par, params);
    let solved = MemBuffer::try_new(need).ok().and_then(|mut buffer| {
        evd::evd_real(
            b.as_ref(),
            s_re.as_mut(),
            s_im.as_mut(),
            None,
            None,
            par,
            MemStack::new(&mut buffer),
            params,
        )
        .ok()
    });
    if solved.is_some() {
        let out: Vec<C64> = (0..n).map(|i| C64::new(s_re[i], s_im[i])).collect();
        if out.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
            return Ok(out);
        }
    }
    let B = DMatrix::from_fn(n, n, |r, c| A[(r, c)] * d[c] / d[r]);
    Ok(nalgebra::linalg::Schur::try_new(B, f64::EPSILON, 30 * n.max(1))
        .ok_or_else(|| {
            Error::field(
                "",
                "the poles do not converge: the model's time scales span more than double precision (a \
                 stiffness, damping, mass or modulus many decades from the others)",
            )
        })?
        .complex_eigenvalues()
        .iter()
        .copied()
        .collect())
}

/// `M⁻¹` by faer's LU factorisation with partial pivoting (`None` when a
/// pivot is zero or the result is not finite).
fn inverse(M: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    use faer::linalg::solvers::DenseSolveCore;
    let n = M.nrows();
    let m = faer::Mat::<f64>::from_fn(n, n, |r, c| M[(r, c)]);
    let inv = m.partial_piv_lu().inverse();
    let out = DMatrix::from_fn(n, n, |r, c| inv[(r, c)]);
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// `A T − T A_z` relative to `‖A‖ ‖T‖`, T⁻¹ and the 1-norm condition number
/// of T: the checks every modal form passes before it is used (residual
/// below 1e-9, condition number below 1e10).
fn verified(A: &DMatrix<f64>, blocks: Vec<Block>, T: DMatrix<f64>) -> Result<ModalForm, Error> {
    let scale = A.norm().max(1e-300);
    // verify A T = T A_z (T A_z block by block)
    let mut r = A * &T;
    for b in &blocks {
        match *b {
            Block::Real { offset, sigma } => r.column_mut(offset).axpy(-sigma, &T.column(offset), 1.0),
            Block::Pair { offset, sigma, omega } => {
                // [t1 t2] [[σ, ω], [−ω, σ]] = [σ t1 − ω t2, ω t1 + σ t2]
                let (t1, t2) = (T.column(offset).into_owned(), T.column(offset + 1).into_owned());
                r.column_mut(offset).axpy(-sigma, &t1, 1.0);
                r.column_mut(offset).axpy(omega, &t2, 1.0);
                r.column_mut(offset + 1).axpy(-omega, &t1, 1.0);
                r.column_mut(offset + 1).axpy(-sigma, &t2, 1.0);
            }
        }
    }
    let resid = r.norm() / (scale * T.norm());
    let Tinv = inverse(&T);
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
#[cfg(test)]
mod tests {
    use super::*;

    /// `e^{A h} = T e^{A_z h} T⁻¹` from a modal form.
    fn propagator(form: &ModalForm, h: f64) -> DMatrix<f64> {
        let (blocks, T, Tinv) = form;
        let e = block_exponentials(blocks, h);
        let mut Z = Tinv.clone();
        for (b, e) in blocks.iter().zip(&e) {
            match *b {
                Block::Real { offset, .. } => Z.row_mut(offset).scale_mut(e[0]),
                Block::Pair { offset, .. } => {
                    let (r1, r2) = (Z.row(offset).into_owned(), Z.row(offset + 1).into_owned());
                    Z.set_row(offset, &(&r1 * e[0] + &r2 * e[1]));
                    Z.set_row(offset + 1, &(&r1 * e[2] + &r2 * e[3]));
                }
            }
        }
        T * Z
    }

    fn paper_with_modes(n: usize) -> DMatrix<f64> {
        let mut cfg = crate::IsolatorConfig::paper();
        if let crate::config::FoundationKind::ClampedPlate(p) = &mut cfg.foundation.kind {
            p.modes = n;
        }
        let m = crate::Model::new(&cfg).expect("paper preset");
        crate::statespace::Realisation::new(&m).expect("realisation").A
    }

    #[test]
    fn the_two_paths_give_the_same_propagator() {
        // the paper's isolator with 20 and 120 plate modes: faer's path is
        // taken, and its e^{Ah} equals the Schur path's
        for modes in [20, 120] {
            let A = paper_with_modes(modes);
            let (fast, path) = real_modal_form_by(&A).expect("modal form");
            assert_eq!(path, ModalPath::Separated, "{modes} modes");
            let d = balance(&A);
            let n = A.nrows();
            let B = DMatrix::from_fn(n, n, |r, c| A[(r, c)] * d[c] / d[r]);
            let schur = schur_modal_form(&A, B, &d).expect("Schur path");
            for h in [1e-4, 1e-3, 1e-2] {
                let (p1, p2) = (propagator(&fast, h), propagator(&schur, h));
                let rel = (&p1 - &p2).norm() / p2.norm();
                assert!(rel < 1e-10, "{modes} modes, h = {h}: the paths differ by {rel:e}");
            }
        }
    }

    #[test]
    fn the_permitted_400_plate_modes_take_the_fast_path() {
        let (_, path) = real_modal_form_by(&paper_with_modes(400)).expect("modal form");
        assert_eq!(path, ModalPath::Separated);
    }

    #[test]
    fn a_repeated_pole_takes_the_schur_path_and_stays_exact() {
        // two identical damped oscillators and a real pole, hidden by an
        // orthogonal similarity: faer's eigenvectors of the double pair are
        // ill-determined, so the fast path must decline and the Schur path's
        // eigenspace give e^{Ah} exactly
        let n = 5;
        let mut Az = DMatrix::<f64>::zeros(n, n);
        for o in [0, 2] {
            Az[(o, o)] = -0.3;
            Az[(o + 1, o + 1)] = -0.3;
            Az[(o, o + 1)] = 40.0;
            Az[(o + 1, o)] = -40.0;
        }
        Az[(4, 4)] = -7.0;
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let G = DMatrix::from_fn(n, n, |_, _| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        });
        let Q = G.qr().q();
        let A = &Q * &Az * Q.transpose();
        let (form, path) = real_modal_form_by(&A).expect("modal form");
        assert_eq!(path, ModalPath::Schur);
        let h = 0.01;
        let exact = {
            let e = block_exponentials(
                &[
                    Block::Pair {
                        offset: 0,
                        sigma: -0.3,
                        omega: 40.0,
                    },
                    Block::Pair {
                        offset: 2,
                        sigma: -0.3,
                        omega: 40.0,
                    },
                    Block::Real { offset: 4, sigma: -7.0 },
                ],
                h,
            );
            let mut E = DMatrix::<f64>::zeros(n, n);
            for (o, e) in [(0, e[0]), (2, e[1])] {
                E[(o, o)] = e[0];
                E[(o, o + 1)] = e[1];
                E[(o + 1, o)] = e[2];
                E[(o + 1, o + 1)] = e[3];
            }
            E[(4, 4)] = e[2][0];
            &Q * E * Q.transpose()
        };
        let rel = (propagator(&form, h) - &exact).norm() / exact.norm();
        assert!(rel < 1e-12, "e^(Ah) off by {rel:e}");
    }
}
