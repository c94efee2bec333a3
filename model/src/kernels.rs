//! The dense kernels of the time-domain outputs — the output rows `R w`
//! (36 × n), the acceleration rows `R_v A_z z` (12 × n), the power rows of
//! the model-exchange energy states (24 × n) and the Lyapunov form of the
//! energy into the foundation `wᵀ P_out w` (n × n, docs/model.md §5) — and of the
//! model-exchange right-hand side `A_z z + B_z f`, each in a portable
//! version (baseline x86-64, SSE2, and every other architecture) and, chosen
//! at run time where the processor has them, an AVX2 and FMA version.
//!
//! The portable versions multiply and add separately; the AVX2 ones use
//! fused multiply-adds (AVX2 and FMA came together, in 2013, and every
//! x86-64 processor an importer runs today has both), four lanes at a time,
//! over the same partial sums. The results therefore
//! agree to round-off between the two versions, not bit for bit (except the
//! right-hand side's, element-wise and without fused operations, which
//! agree bit for bit); they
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

    /// `out = A_z z + B_z f`, the modal rate ([`modal_rate_body`]); both
    /// compilations give the same bits.
    #[inline]
    pub(crate) fn modal_rate(self, az: &[Vec<f64>; 3], bz: &[f64], z: &[f64], f: &[f64; 6], out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only where the processor has AVX2 and FMA.
            return unsafe { modal_rate_avx2(az, bz, z, f, out) };
        }
        modal_rate_body(az, bz, z, f, out)
    }

    /// `wᵀ P w` for the symmetric column-major `n × n` matrix `p`
    /// (`n = w.len()`), read over its upper triangle only:
    /// `Σ_j w_j (P_jj w_j + 2 Σ_{i<j} P_ij w_i)`.
    #[inline]
    pub(crate) fn quad(self, p: &[f64], w: &[f64]) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only where the processor has AVX2 and FMA.
            return unsafe { quad_avx2(p, w) };
        }
        quad_body(p, w)
    }
}

/// [`modal_rate_body`] compiled for AVX2: the same element-wise arithmetic
/// (Rust never contracts a multiply and an add into a fused one), four
/// lanes at a time, so the bits are those of the baseline compilation.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn modal_rate_avx2(az: &[Vec<f64>; 3], bz: &[f64], z: &[f64], f: &[f64; 6], out: &mut [f64]) {
    modal_rate_body(az, bz, z, f, out)
}

/// `out = A_z z + B_z f` over `n = z.len()` states: A_z tridiagonal
/// (`az` = diagonal, superdiagonal, subdiagonal), B_z column-major n × 6,
/// the columns of zero inputs skipped.
#[inline(always)]
fn modal_rate_body(az: &[Vec<f64>; 3], bz: &[f64], z: &[f64], f: &[f64; 6], out: &mut [f64]) {
    let n = z.len();
    let [d, up, low] = az;
    let (d, up, low, out) = (&d[..n], &up[..n], &low[..n], &mut out[..n]);
    for i in 0..n {
        out[i] = d[i] * z[i];
    }
    // two passes, not one: a pass writing out[i − 1] and out[i] would
    // carry a dependence from one element to the next and not vectorise
    for i in 1..n {
        out[i - 1] += up[i - 1] * z[i];
    }
    for i in 1..n {
        out[i] += low[i] * z[i - 1];
    }
    for j in 0..6 {
        if f[j] != 0.0 {
            let col = &bz[j * n..(j + 1) * n];
            for i in 0..n {
                out[i] += col[i] * f[j];
            }
        }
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
    if M <= 24 {
        // two columns at a time into two sets of sums (at most twelve
        // registers): twice the independent chains of fused multiply-adds
        let mut odd = [_mm256_setzero_pd(); 6];
        let mut pairs = a.chunks_exact(2 * M).zip(w.chunks_exact(2));
        for (cols, ws) in &mut pairs {
            let (wv, wu) = (_mm256_set1_pd(ws[0]), _mm256_set1_pd(ws[1]));
            for k in 0..M / 4 {
                // SAFETY: cols has 2 M entries.
                unsafe {
                    acc[k] = _mm256_fmadd_pd(_mm256_loadu_pd(cols.as_ptr().add(4 * k)), wv, acc[k]);
                    odd[k] = _mm256_fmadd_pd(_mm256_loadu_pd(cols.as_ptr().add(M + 4 * k)), wu, odd[k]);
                }
            }
        }
        let done = w.len() / 2 * 2;
        if done < w.len() && a.len() >= (done + 1) * M {
            let wv = _mm256_set1_pd(w[done]);
            for k in 0..M / 4 {
                // SAFETY: column `done` has M entries (checked above).
                acc[k] = _mm256_fmadd_pd(unsafe { _mm256_loadu_pd(a.as_ptr().add(done * M + 4 * k)) }, wv, acc[k]);
            }
        }
        for k in 0..M / 4 {
            acc[k] = _mm256_add_pd(acc[k], odd[k]);
        }
    } else {
        for (col, &wj) in a.chunks_exact(M).zip(w) {
            let wv = _mm256_set1_pd(wj);
            for k in 0..M / 4 {
                // SAFETY: col has M entries.
                acc[k] = _mm256_fmadd_pd(unsafe { _mm256_loadu_pd(col.as_ptr().add(4 * k)) }, wv, acc[k]);
            }
        }
    }
    for k in 0..M / 4 {
        // SAFETY: as above.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr().add(4 * k), acc[k]) };
    }
}

/// The weights of the rows `j0..j0 + 4` of column `j0 + c` in a block of
/// four columns: 2 above the diagonal (the strict upper triangle counts for
/// the lower one too), 1 on it, 0 below it.
const IN_BLOCK: [[f64; 4]; 4] = [
    [1.0, 0.0, 0.0, 0.0],
    [2.0, 1.0, 0.0, 0.0],
    [2.0, 2.0, 1.0, 0.0],
    [2.0, 2.0, 2.0, 1.0],
];

/// [`quad_body`] with four lanes in each AVX2 register and fused
/// multiply-adds.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn quad_avx2(p: &[f64], w: &[f64]) -> f64 {
    use std::arch::x86_64::*;
    // (no closures or array::from_fn here: they would be compiled without
    // AVX2 and not inlined)
    let n = w.len();
    let full = n / 4 * 4;
    let mut g = _mm256_setzero_pd();
    let mut j0 = 0;
    while j0 < full {
        let col = |c: usize| -> *const f64 { p[(j0 + c) * n..(j0 + c) * n + j0 + 4].as_ptr() };
        let cols = [col(0), col(1), col(2), col(3)];
        // two sets of partial sums (rows 8k.. and 8k + 4..): eight
        // independent chains of fused multiply-adds
        let mut a = [_mm256_setzero_pd(); 4];
        let mut b = [_mm256_setzero_pd(); 4];
        let mut r = 0;
        while r + 8 <= j0 {
            // SAFETY: every column pointer above has j0 + 4 entries from it,
            // w has n >= j0 + 4, and r + 8 <= j0.
            unsafe {
                let wv = _mm256_loadu_pd(w.as_ptr().add(r));
                let wu = _mm256_loadu_pd(w.as_ptr().add(r + 4));
                a[0] = _mm256_fmadd_pd(_mm256_loadu_pd(cols[0].add(r)), wv, a[0]);
                a[1] = _mm256_fmadd_pd(_mm256_loadu_pd(cols[1].add(r)), wv, a[1]);
                a[2] = _mm256_fmadd_pd(_mm256_loadu_pd(cols[2].add(r)), wv, a[2]);
                a[3] = _mm256_fmadd_pd(_mm256_loadu_pd(cols[3].add(r)), wv, a[3]);
                b[0] = _mm256_fmadd_pd(_mm256_loadu_pd(cols[0].add(r + 4)), wu, b[0]);
                b[1] = _mm256_fmadd_pd(_mm256_loadu_pd(cols[1].add(r + 4)), wu, b[1]);
                b[2] = _mm256_fmadd_pd(_mm256_loadu_pd(cols[2].add(r + 4)), wu, b[2]);
                b[3] = _mm256_fmadd_pd(_mm256_loadu_pd(cols[3].add(r + 4)), wu, b[3]);
            }
            r += 8;
        }
        if r < j0 {
            // SAFETY: as above, r + 4 <= j0.
            unsafe {
                let wv = _mm256_loadu_pd(w.as_ptr().add(r));
                a[0] = _mm256_fmadd_pd(_mm256_loadu_pd(cols[0].add(r)), wv, a[0]);
                a[1] = _mm256_fmadd_pd(_mm256_loadu_pd(cols[1].add(r)), wv, a[1]);
                a[2] = _mm256_fmadd_pd(_mm256_loadu_pd(cols[2].add(r)), wv, a[2]);
                a[3] = _mm256_fmadd_pd(_mm256_loadu_pd(cols[3].add(r)), wv, a[3]);
            }
        }
        let a = [
            _mm256_add_pd(a[0], b[0]),
            _mm256_add_pd(a[1], b[1]),
            _mm256_add_pd(a[2], b[2]),
            _mm256_add_pd(a[3], b[3]),
        ];
        // the block's own rows, weighted, and each column's sum times its w_j
        // SAFETY: as above (rows j0..j0 + 4 of each column, of w).
        unsafe {
            let wb = _mm256_loadu_pd(w.as_ptr().add(j0));
            for c in 0..4 {
                let m = _mm256_mul_pd(_mm256_loadu_pd(IN_BLOCK[c].as_ptr()), wb);
                let wj = _mm256_set1_pd(w[j0 + c]);
                let t = _mm256_fmadd_pd(_mm256_loadu_pd(cols[c].add(j0)), m, _mm256_add_pd(a[c], a[c]));
                g = _mm256_fmadd_pd(t, wj, g);
            }
        }
        j0 += 4;
    }
    let h = _mm_add_pd(_mm256_castpd256_pd128(g), _mm256_extractf128_pd::<1>(g));
    let s = _mm_cvtsd_f64(h) + _mm_cvtsd_f64(_mm_unpackhi_pd(h, h));
    quad_tail(p, w, full, s)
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

/// The columns `full..n` (fewer than four) added to the sum, one by one.
#[inline(always)]
fn quad_tail(p: &[f64], w: &[f64], full: usize, mut s: f64) -> f64 {
    let n = w.len();
    for j in full..n {
        let mut d = 0.0;
        for i in 0..j {
            d += p[j * n + i] * w[i];
        }
        s += w[j] * (2.0 * d + p[j * n + j] * w[j]);
    }
    s
}

/// `Σ_j w_j (2 Σ_{i<j} P_ij w_i + P_jj w_j)`, four columns at a time: the
/// rows above the block of columns `j0..j0 + 4` as two sets of four partial
/// sums per column (alternate groups of four rows; one load of `w` serves
/// four columns), the block's own rows
/// weighted by [`IN_BLOCK`], every column's partial sums times its `w_j`
/// into four lanes summed once at the end.
#[inline(always)]
fn quad_body(p: &[f64], w: &[f64]) -> f64 {
    let n = w.len();
    let full = n / 4 * 4;
    let mut g = [0.0f64; 4];
    for j0 in (0..full).step_by(4) {
        // the rows in two sets of partial sums, as the AVX2 compilation
        let (mut a, mut b) = ([[0.0f64; 4]; 4], [[0.0f64; 4]; 4]);
        for r in (0..j0).step_by(4) {
            let acc = if r % 8 == 4 { &mut b } else { &mut a };
            for c in 0..4 {
                let pc = &p[(j0 + c) * n + r..][..4];
                for l in 0..4 {
                    acc[c][l] += pc[l] * w[r + l];
                }
            }
        }
        for c in 0..4 {
            for l in 0..4 {
                a[c][l] += b[c][l];
            }
        }
        for c in 0..4 {
            let wj = w[j0 + c];
            let pc = &p[(j0 + c) * n + j0..][..4];
            for l in 0..4 {
                let m = IN_BLOCK[c][l] * w[j0 + l];
                g[l] += (pc[l] * m + 2.0 * a[c][l]) * wj;
            }
        }
    }
    quad_tail(p, w, full, (g[0] + g[2]) + (g[1] + g[3]))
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
    fn the_modal_rate_is_the_block_rate_bit_for_bit_in_both_compilations() {
        // A_z from blocks (pairs, with real poles between them so that the
        // pairs sit at odd offsets too), against the block-by-block product
        for n in [1usize, 2, 5, 84, 87] {
            let v = values(4 * n + 6 * n + 6, n as u64);
            let mut az = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
            let mut blocks = Vec::new();
            let mut o = 0;
            while o < n {
                if o + 1 < n && o % 3 != 2 {
                    let (sigma, omega) = (v[o], 10.0 * v[n + o]);
                    az[0][o] = sigma;
                    az[0][o + 1] = sigma;
                    az[1][o] = omega;
                    az[2][o + 1] = -omega;
                    blocks.push((o, sigma, Some(omega)));
                    o += 2;
                } else {
                    az[0][o] = v[o];
                    blocks.push((o, v[o], None));
                    o += 1;
                }
            }
            let z = &v[2 * n..3 * n];
            let bz = &v[4 * n..10 * n];
            let mut f: [f64; 6] = std::array::from_fn(|j| v[10 * n + j]);
            f[3] = 0.0;
            let mut reference = vec![0.0; n];
            for &(o, sigma, omega) in &blocks {
                match omega {
                    None => reference[o] = sigma * z[o],
                    Some(w) => {
                        reference[o] = sigma * z[o] + w * z[o + 1];
                        reference[o + 1] = -w * z[o] + sigma * z[o + 1];
                    }
                }
            }
            for j in 0..6 {
                if f[j] != 0.0 {
                    for i in 0..n {
                        reference[i] += bz[j * n + i] * f[j];
                    }
                }
            }
            for k in [Kernels::baseline(), Kernels::detect()] {
                let mut out = vec![f64::NAN; n + 3];
                k.modal_rate(&az, bz, z, &f, &mut out);
                for i in 0..n {
                    assert_eq!(out[i].to_bits(), reference[i].to_bits(), "n = {n}, state {i}, {k:?}");
                }
                assert!(out[n..].iter().all(|x| x.is_nan()), "wrote past n");
            }
        }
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
            for m in [&p, &q] {
                let (s, scale) = plain(m);
                let fast = Kernels::detect().quad(m, &w);
                assert!((fast - s).abs() <= 1e-14 * scale, "n = {n}: {fast} against {s}");
                let base = Kernels::baseline().quad(m, &w);
                assert!(
                    (base - s).abs() <= 1e-14 * scale,
                    "n = {n}: baseline {base} against {s}"
                );
            }
        }
    }

    #[test]
    fn matrix_vector_product_equals_the_plain_sum_in_both_compilations() {
        fn check<const M: usize>(n: usize) {
            let a = values(M * n, 5 + n as u64);
            let w = values(n, 6 + M as u64);
            let start: [f64; M] = std::array::from_fn(|r| r as f64);
            let mut fast = start;
            Kernels::detect().gemv_add(&a, &w, &mut fast);
            let mut base = start;
            Kernels::baseline().gemv_add(&a, &w, &mut base);
            for r in 0..M {
                let s: f64 = start[r] + (0..n).map(|j| a[j * M + r] * w[j]).sum::<f64>();
                assert!(
                    (fast[r] - s).abs() <= 1e-13,
                    "M = {M}, n = {n}, row {r}: {} against {s}",
                    fast[r]
                );
                assert!(
                    (base[r] - s).abs() <= 1e-13,
                    "M = {M}, n = {n}, row {r}: baseline {} against {s}",
                    base[r]
                );
            }
        }
        // the output rows, the power rows and the acceleration rows, with
        // even and odd column counts (the two-column path's last column)
        for n in [1, 83, 84] {
            check::<36>(n);
            check::<24>(n);
            check::<12>(n);
        }
    }
}
