//! The dense kernels of the time-domain outputs — the output rows `R w`
//! (36 × n) and the two Lyapunov energies `wᵀ P w`, `wᵀ P_out w` (n × n,
//! docs/model.md §5) — written once, compiled twice: for baseline x86-64
//! (SSE2) and, chosen at run time when the processor has it, for AVX2.
//!
//! The baseline compilation multiplies and adds separately; the AVX2 one
//! uses fused multiply-adds (AVX2 and FMA came together, in 2013, and every
//! x86-64 processor an importer runs today has both), four lanes at a time,
//! over the same partial sums summed in the same tree. The results therefore
//! agree to round-off between the two compilations, not bit for bit; they
//! are outputs only (the state is advanced by other code), and the same
//! processor always takes the same path, so the Linux and Windows binaries
//! still give the same bits on one machine. Other architectures run the
//! baseline code. The choice is made when a model is assembled and kept in
//! it ([`Kernels::detect`]); there is no global state of ours.

/// Output rows of the time-domain model (the most the matrix-vector kernel
/// takes; a multiple of 4).
pub(crate) const ROWS: usize = 36;

/// Which compilation of the kernels this processor runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Kernels {
    wide: bool,
}

impl Kernels {
    /// AVX2 and FMA where the processor has them (the CPUID query std makes once),
    /// baseline otherwise.
    pub(crate) fn detect() -> Kernels {
        #[cfg(target_arch = "x86_64")]
        {
            Kernels {
                wide: std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma"),
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            Kernels { wide: false }
        }
    }

    /// The baseline compilation, whatever the processor has (for tests).
    #[cfg(test)]
    pub(crate) fn baseline() -> Kernels {
        Kernels { wide: false }
    }

    /// `out += A w` for the column-major `M × w.len()` matrix `a`
    /// (`M` a multiple of 4, at most [`ROWS`]).
    #[inline]
    pub(crate) fn gemv_add<const M: usize>(self, a: &[f64], w: &[f64], out: &mut [f64; M]) {
        const { assert!(M.is_multiple_of(4) && M <= ROWS) };
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only where the processor has AVX2 and FMA.
            return unsafe { gemv_add_avx2(a, w, out) };
        }
        gemv_add_body(a, w, out)
    }

    /// `(wᵀ P w, wᵀ Q w)` for the symmetric column-major `n × n` matrices
    /// `p`, `q` (`n = w.len()`), each read over its upper triangle only:
    /// `Σ_j w_j (P_jj w_j + 2 Σ_{i<j} P_ij w_i)`.
    #[inline]
    pub(crate) fn quad_pair(self, p: &[f64], q: &[f64], w: &[f64]) -> (f64, f64) {
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only where the processor has AVX2 and FMA.
            return unsafe { quad_pair_avx2(p, q, w) };
        }
        quad_pair_body(p, q, w)
    }
}

/// [`gemv_add_body`] with the `M` rows in `M / 4` AVX2 registers.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn gemv_add_avx2<const M: usize>(a: &[f64], w: &[f64], out: &mut [f64; M]) {
    use std::arch::x86_64::*;
    let mut acc = [_mm256_setzero_pd(); ROWS / 4];
    for k in 0..M / 4 {
        // SAFETY: out has M entries, 4 k + 4 <= M.
        acc[k] = unsafe { _mm256_loadu_pd(out.as_ptr().add(4 * k)) };
    }
    for (col, &wj) in a.chunks_exact(M).zip(w) {
        let wv = _mm256_set1_pd(wj);
        for k in 0..M / 4 {
            // SAFETY: col has M entries.
            acc[k] = _mm256_fmadd_pd(unsafe { _mm256_loadu_pd(col.as_ptr().add(4 * k)) }, wv, acc[k]);
        }
    }
    for k in 0..M / 4 {
        // SAFETY: as above.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr().add(4 * k), acc[k]) };
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn quad_pair_avx2(p: &[f64], q: &[f64], w: &[f64]) -> (f64, f64) {
    quad_pair_with(p, q, w, block_dots_avx2)
}

/// [`block_dots`] with the four partial sums of each column in one AVX2
/// register, fused multiply-adds, the same final tree.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn block_dots_avx2(p: &[f64], q: &[f64], n: usize, j0: usize, w: &[f64]) -> ([f64; 4], [f64; 4]) {
    use std::arch::x86_64::*;
    // (no closures or array::from_fn here: they would be compiled without
    // AVX2 and not inlined)
    let (p0, p1, p2, p3) = (
        &p[j0 * n..][..j0],
        &p[(j0 + 1) * n..][..j0],
        &p[(j0 + 2) * n..][..j0],
        &p[(j0 + 3) * n..][..j0],
    );
    let (q0, q1, q2, q3) = (
        &q[j0 * n..][..j0],
        &q[(j0 + 1) * n..][..j0],
        &q[(j0 + 2) * n..][..j0],
        &q[(j0 + 3) * n..][..j0],
    );
    let w = &w[..j0];
    let mut a = [_mm256_setzero_pd(); 8];
    let mut r = 0;
    while r < j0 {
        // SAFETY: every slice above has j0 entries and r + 4 <= j0 (j0 is a
        // multiple of 4).
        unsafe {
            let wv = _mm256_loadu_pd(w.as_ptr().add(r));
            a[0] = _mm256_fmadd_pd(_mm256_loadu_pd(p0.as_ptr().add(r)), wv, a[0]);
            a[1] = _mm256_fmadd_pd(_mm256_loadu_pd(p1.as_ptr().add(r)), wv, a[1]);
            a[2] = _mm256_fmadd_pd(_mm256_loadu_pd(p2.as_ptr().add(r)), wv, a[2]);
            a[3] = _mm256_fmadd_pd(_mm256_loadu_pd(p3.as_ptr().add(r)), wv, a[3]);
            a[4] = _mm256_fmadd_pd(_mm256_loadu_pd(q0.as_ptr().add(r)), wv, a[4]);
            a[5] = _mm256_fmadd_pd(_mm256_loadu_pd(q1.as_ptr().add(r)), wv, a[5]);
            a[6] = _mm256_fmadd_pd(_mm256_loadu_pd(q2.as_ptr().add(r)), wv, a[6]);
            a[7] = _mm256_fmadd_pd(_mm256_loadu_pd(q3.as_ptr().add(r)), wv, a[7]);
        }
        r += 4;
    }
    // (s0 + s1) + (s2 + s3) of each
    let mut s = [0.0f64; 8];
    for k in 0..8 {
        let h = _mm_hadd_pd(_mm256_castpd256_pd128(a[k]), _mm256_extractf128_pd::<1>(a[k]));
        s[k] = _mm_cvtsd_f64(h) + _mm_cvtsd_f64(_mm_unpackhi_pd(h, h));
    }
    ([s[0], s[1], s[2], s[3]], [s[4], s[5], s[6], s[7]])
}

#[inline(always)]
fn gemv_add_body<const M: usize>(a: &[f64], w: &[f64], out: &mut [f64; M]) {
    let mut acc = *out;
    for (col, &wj) in a.chunks_exact(M).zip(w) {
        for r in 0..M {
            acc[r] += col[r] * wj;
        }
    }
    *out = acc;
}

/// The dot products of the four columns `j0..j0 + 4` of `p` and of `q`
/// with `w` over the rows `0..j0` (`j0` a multiple of 4): one load of `w`
/// serves eight columns, four partial sums each, summed as
/// `(s0 + s1) + (s2 + s3)`.
#[inline(always)]
fn block_dots(p: &[f64], q: &[f64], n: usize, j0: usize, w: &[f64]) -> ([f64; 4], [f64; 4]) {
    let cp: [&[f64]; 4] = std::array::from_fn(|c| &p[(j0 + c) * n..(j0 + c) * n + j0]);
    let cq: [&[f64]; 4] = std::array::from_fn(|c| &q[(j0 + c) * n..(j0 + c) * n + j0]);
    let (mut ap, mut aq) = ([[0.0f64; 4]; 4], [[0.0f64; 4]; 4]);
    for r in (0..j0).step_by(4) {
        let wv: &[f64; 4] = w[r..r + 4].try_into().expect("four rows");
        for c in 0..4 {
            let pv: &[f64; 4] = cp[c][r..r + 4].try_into().expect("four rows");
            let qv: &[f64; 4] = cq[c][r..r + 4].try_into().expect("four rows");
            for l in 0..4 {
                ap[c][l] += pv[l] * wv[l];
                aq[c][l] += qv[l] * wv[l];
            }
        }
    }
    let tree = |s: [f64; 4]| (s[0] + s[1]) + (s[2] + s[3]);
    (ap.map(tree), aq.map(tree))
}

#[inline(always)]
fn quad_pair_body(p: &[f64], q: &[f64], w: &[f64]) -> (f64, f64) {
    quad_pair_with(p, q, w, block_dots)
}

type BlockDots = fn(&[f64], &[f64], usize, usize, &[f64]) -> ([f64; 4], [f64; 4]);

#[inline(always)]
fn quad_pair_with(p: &[f64], q: &[f64], w: &[f64], block: BlockDots) -> (f64, f64) {
    let n = w.len();
    let (mut sp, mut sq) = (0.0, 0.0);
    for j0 in (0..n).step_by(4) {
        let width = (n - j0).min(4);
        // the rows above the block of columns j0..j0 + width
        let (dp, dq) = if width == 4 {
            block(p, q, n, j0, w)
        } else {
            let dot = |m: &[f64], c: usize| -> f64 {
                let col = &m[(j0 + c) * n..(j0 + c) * n + j0];
                col.iter().zip(w).map(|(a, b)| a * b).sum()
            };
            (
                std::array::from_fn(|c| if c < width { dot(p, c) } else { 0.0 }),
                std::array::from_fn(|c| if c < width { dot(q, c) } else { 0.0 }),
            )
        };
        // the rows inside the block, then the diagonal
        for c in 0..width {
            let j = j0 + c;
            let (mut tp, mut tq) = (dp[c], dq[c]);
            for i in j0..j {
                tp += p[j * n + i] * w[i];
                tq += q[j * n + i] * w[i];
            }
            sp += w[j] * (2.0 * tp + p[j * n + j] * w[j]);
            sq += w[j] * (2.0 * tq + q[j * n + j] * w[j]);
        }
    }
    (sp, sq)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic pseudo-random sequence in (−1, 1).
    fn values(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
            })
            .collect()
    }

    #[test]
    fn quadratic_forms_equal_the_plain_sums_in_both_compilations() {
        for n in [1usize, 7, 8, 9, 84, 101] {
            let a = values(n * n, 1 + n as u64);
            let b = values(n * n, 2 + n as u64);
            // symmetric P = A + Aᵀ, Q = B + Bᵀ
            let sym = |m: &[f64]| -> Vec<f64> {
                let mut s = vec![0.0; n * n];
                for i in 0..n {
                    for j in 0..n {
                        s[j * n + i] = m[j * n + i] + m[i * n + j];
                    }
                }
                s
            };
            let (p, q) = (sym(&a), sym(&b));
            let w = values(n, 3 + n as u64);
            let plain = |m: &[f64]| -> (f64, f64) {
                let mut s = 0.0;
                let mut scale = 0.0;
                for i in 0..n {
                    for j in 0..n {
                        s += w[i] * m[j * n + i] * w[j];
                        scale += (w[i] * m[j * n + i] * w[j]).abs();
                    }
                }
                (s, scale)
            };
            let (fast_p, fast_q) = Kernels::detect().quad_pair(&p, &q, &w);
            for (fast, m) in [(fast_p, &p), (fast_q, &q)] {
                let (s, scale) = plain(m);
                assert!((fast - s).abs() <= 1e-14 * scale, "n = {n}: {fast} against {s}");
            }
            let base = Kernels::baseline().quad_pair(&p, &q, &w);
            for (b, (s, scale)) in [(base.0, plain(&p)), (base.1, plain(&q))] {
                assert!((b - s).abs() <= 1e-14 * scale, "n = {n}: baseline {b} against {s}");
            }
        }
    }

    #[test]
    fn matrix_vector_product_equals_the_plain_sum_in_both_compilations() {
        let n = 84;
        let a = values(36 * n, 5);
        let w = values(n, 6);
        let start: [f64; 36] = std::array::from_fn(|r| r as f64);
        let mut fast = start;
        Kernels::detect().gemv_add(&a, &w, &mut fast);
        let mut base = start;
        Kernels::baseline().gemv_add(&a, &w, &mut base);
        for r in 0..36 {
            let s: f64 = start[r] + (0..n).map(|j| a[j * 36 + r] * w[j]).sum::<f64>();
            assert!((fast[r] - s).abs() <= 1e-13, "row {r}: {} against {s}", fast[r]);
            assert!(
                (base[r] - s).abs() <= 1e-13,
                "row {r}: baseline {} against {s}",
                base[r]
            );
        }
    }
}
