//! The dense kernels of the time-domain outputs — the base output rows
//! `R w` (24 × n) with the accelerations `R_v A_z w` from the same pass, the
//! power rows of the model-exchange energy states (20 × n) and the Lyapunov
//! form of the energy into the foundation `wᵀ P_out w` (n × n, packed,
//! docs/model.md §5) — and of the step `e^{A_z h} w` and the model-exchange
//! right-hand side `A_z z + B_z f` (tridiagonal), each in a portable
//! version (baseline x86-64, SSE2, and every other architecture) and, chosen
//! at run time where the processor has them, an AVX2 and FMA version.
//!
//! The portable versions multiply and add separately; the AVX2 ones use
//! fused multiply-adds (AVX2 and FMA came together, in 2013, and every
//! x86-64 processor an importer runs today has both), four lanes at a time,
//! over the same partial sums. The results therefore
//! agree to round-off between the two versions, not bit for bit. The
//! exceptions are element-wise and without fused operations and agree bit
//! for bit: the right-hand side, the step's tridiagonal product and its
//! four-row sums (the excitation's energy terms), which advance the state;
//! so the fused kernels give outputs only, and the same processor always
//! takes the same path, so the Linux and Windows binaries still give the
//! same bits on one machine. Other architectures run the
//! baseline code. A modal foundation's sums over its modes are the
//! exception the other way: both versions fuse every multiply-add (the
//! baseline x86-64 one by `libm`'s correctly rounded `fma`, aarch64 by its
//! own instruction), so they give the same bits on every machine. The choice is made when a model is assembled and kept in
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

    /// A modal foundation's projected mobility sums `Σ_r ψψᵀ / d_r(ω)` at
    /// four frequencies at once (re, im of the 21 entries, a lane per
    /// frequency, [`ModalRows`]); both compilations give the same bits,
    /// and a lane's bits do not depend on the other lanes.
    /// The modes' `1/d_r` at the four frequencies are left in `recip`
    /// for [`Kernels::modal_velocity4`].
    pub(crate) fn modal_axial4(
        self,
        rows: &ModalRows<'_>,
        omega: &Lanes4,
        recip: &mut Reciprocals,
    ) -> ([Lanes4; 21], [Lanes4; 21]) {
        recip.fit(rows.n);
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only where the processor has AVX2 and FMA.
            return unsafe { modal_axial4_avx2(rows, omega, recip) };
        }
        modal_axial4_body::<false>(rows, omega, recip)
    }

    /// A modal foundation's joint velocities' sums `Σ_r φ_r (ψ_r · f)/d_r`
    /// at four frequencies at once (re, im of the 18 directions, a lane per
    /// frequency) for the limbs' forces `f = fr + j fi` of each; with
    /// `transverse` only the z rows (2, 5, …, 17; the others 0). Both
    /// compilations give the same bits, a lane's independent of the others.
    /// `recip` holds the modes' `1/d_r` at these frequencies, from
    /// [`Kernels::modal_axial4`].
    pub(crate) fn modal_velocity4(
        self,
        rows: &ModalRows<'_>,
        recip: &Reciprocals,
        force: &ModalForces,
        transverse: bool,
    ) -> ([Lanes4; 18], [Lanes4; 18]) {
        assert!(
            recip.re.len() == rows.n && recip.im.len() == rows.n,
            "the reciprocals of these modes"
        );
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only where the processor has AVX2 and FMA.
            return unsafe { modal_velocity4_avx2(rows, recip, force, transverse) };
        }
        modal_velocity4_body::<false>(rows, recip, force, transverse)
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

    /// `out += R w` and `rates += R_v (T w)` in one pass over the
    /// column-major `24 × w.len()` matrix `r`, `R_v` its first twelve rows
    /// and `T` tridiagonal ([`tridiagonal_body`]; `(T w)_j` formed a block
    /// of columns at a time): the output rows and the velocity rows' rates
    /// (`T = A_z`: the accelerations) for one read of the rows.
    #[inline]
    pub(crate) fn rows_and_rates(
        self,
        r: &[f64],
        t: &[Vec<f64>; 3],
        w: &[f64],
        out: &mut [f64; 24],
        rates: &mut [f64; 12],
    ) {
        assert!(r.len() >= 24 * w.len() && t.iter().all(|d| d.len() >= w.len()));
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only where the processor has AVX2 and FMA.
            return unsafe { rows_and_rates_avx2::<true>(r, t, w, out, rates) };
        }
        rows_and_rates_body::<true>(r, t, w, out, rates)
    }

    /// `out += R w` for the column-major `24 × w.len()` matrix `r`: the
    /// rows of [`Kernels::rows_and_rates`] without the rates, summed in the
    /// same order (the same bits: a read with the accelerations and one
    /// without agree).
    #[inline]
    pub(crate) fn rows(self, r: &[f64], w: &[f64], out: &mut [f64; 24]) {
        assert!(r.len() >= 24 * w.len());
        let (t, mut rates) = (&[Vec::new(), Vec::new(), Vec::new()], [0.0; 12]);
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only where the processor has AVX2 and FMA.
            return unsafe { rows_and_rates_avx2::<false>(r, t, w, out, &mut rates) };
        }
        rows_and_rates_body::<false>(r, t, w, out, &mut rates)
    }

    /// `out = T z` for a tridiagonal T ([`tridiagonal_body`]); both
    /// compilations give the same bits.
    #[inline]
    pub(crate) fn tridiagonal(self, t: &[Vec<f64>; 3], z: &[f64], out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only where the processor has AVX2 and FMA.
            return unsafe { tridiagonal_avx2(t, z, out) };
        }
        tridiagonal_body(t, z, out)
    }

    /// `A w` for the column-major `4 × w.len()` matrix `a` ([`dot4_body`]);
    /// both compilations give the same bits.
    #[inline]
    pub(crate) fn dot4(self, a: &[f64], w: &[f64]) -> [f64; 4] {
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only where the processor has AVX2 and FMA.
            return unsafe { dot4_avx2(a, w) };
        }
        dot4_body(a, w)
    }

    /// `wᵀ P w` for the symmetric matrix packed in `p` ([`PackedSym`],
    /// `w.len()` its order): `Σ_j w_j Σ_{i ≤ j} P'_ij w_i` with the packed
    /// weights `P'_ij = 2 P_ij` (i < j), `P_jj` (i = j).
    #[inline]
    pub(crate) fn quad(self, p: &PackedSym, w: &[f64]) -> f64 {
        assert_eq!(w.len(), p.n, "the packed form's order");
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only where the processor has AVX2 and FMA.
            return unsafe { quad_avx2(p, w) };
        }
        quad_body(p, w)
    }
}

/// `f64` values starting on a 64-byte boundary (a cache line), so that the
/// kernels' 32-byte loads of a column never straddle two lines (a quarter
/// slower where they do, for the 84-state paper preset).
#[derive(Debug, Clone, Default)]
pub(crate) struct Aligned {
    lines: Vec<Line>,
    len: usize,
}

#[repr(C, align(64))]
#[derive(Debug, Clone, Copy, Default)]
struct Line([f64; 8]);

impl Aligned {
    /// A copy of `v`.
    pub(crate) fn from_slice(v: &[f64]) -> Aligned {
        let mut lines = vec![Line::default(); v.len().div_ceil(8)];
        for (line, chunk) in lines.iter_mut().zip(v.chunks(8)) {
            line.0[..chunk.len()].copy_from_slice(chunk);
        }
        Aligned { lines, len: v.len() }
    }

    pub(crate) fn as_mut_slice(&mut self) -> &mut [f64] {
        // SAFETY: as in `as_slice`, and `&mut self` is the only reference.
        unsafe { std::slice::from_raw_parts_mut(self.lines.as_mut_ptr() as *mut f64, self.len) }
    }

    pub(crate) fn as_slice(&self) -> &[f64] {
        // SAFETY: `lines` holds `8 lines.len() >= len` contiguous f64
        // (`Line` is `repr(C)` of `[f64; 8]`, its size a multiple of its
        // alignment), initialised; an empty Vec's pointer is aligned and
        // non-null, valid for a slice of length 0.
        unsafe { std::slice::from_raw_parts(self.lines.as_ptr() as *const f64, self.len) }
    }
}

/// Columns per group of the packed symmetric form: eight, then (if four
/// remain) one group of four, then the last `n mod 4` columns one by one.
const GROUP: usize = 8;

/// The upper triangle of a symmetric `n × n` matrix laid out for
/// [`Kernels::quad`]: columns in groups (eight, one of four, then single
/// columns: [`GROUP`]), each group's rows `0..j0 + g` in chunks of four
/// rows, a chunk holding the four rows of each of the group's columns in
/// turn; the entries weighted `2 P_ij` above the diagonal, `P_jj` on it, 0
/// below it (within a group's last chunk), so that the kernel is one run of
/// fused multiply-adds over contiguous, aligned memory: 3,856 values for
/// n = 84 (3,570 distinct), against the 7,056 of the full matrix.
#[derive(Debug, Clone)]
pub(crate) struct PackedSym {
    data: Aligned,
    n: usize,
}

impl PackedSym {
    /// Packs the symmetric column-major `n × n` matrix `p` (its upper
    /// triangle is read).
    pub(crate) fn new(p: &[f64], n: usize) -> PackedSym {
        assert_eq!(p.len(), n * n, "an n × n matrix");
        let weight = |i: usize, j: usize| -> f64 {
            match i.cmp(&j) {
                std::cmp::Ordering::Less => 2.0 * p[j * n + i],
                std::cmp::Ordering::Equal => p[j * n + j],
                std::cmp::Ordering::Greater => 0.0,
            }
        };
        let mut v = Vec::new();
        let mut j0 = 0;
        while let Some(g) = group_at(j0, n) {
            for r in (0..j0 + g).step_by(4) {
                for c in 0..g {
                    for l in 0..4 {
                        v.push(weight(r + l, j0 + c));
                    }
                }
            }
            j0 += g;
        }
        for j in j0..n {
            for i in 0..=j {
                v.push(weight(i, j));
            }
        }
        PackedSym {
            data: Aligned::from_slice(&v),
            n,
        }
    }
}

/// The width of the column group starting at `j0` of an order-`n` packed
/// form (None where single columns follow).
#[inline(always)]
fn group_at(j0: usize, n: usize) -> Option<usize> {
    if j0 + GROUP <= n {
        Some(GROUP)
    } else if j0 + 4 <= n {
        Some(4)
    } else {
        None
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
/// ([`with_columns`]), B_z column-major n × 6, the columns of zero inputs
/// skipped; each row's terms added in this order, all in one pass.
#[inline(always)]
fn modal_rate_body(az: &[Vec<f64>; 3], bz: &[f64], z: &[f64], f: &[f64; 6], out: &mut [f64]) {
    let n = z.len();
    let (mut cols, mut fs, mut k) = ([&bz[..0]; 6], [0.0; 6], 0);
    for j in 0..6 {
        if f[j] != 0.0 {
            (cols[k], fs[k], k) = (&bz[j * n..(j + 1) * n], f[j], k + 1);
        }
    }
    let out = &mut out[..n];
    match k {
        0 => with_columns::<0>(az, z, &[], &[], 0, out),
        1 => with_columns::<1>(az, z, &cols[..1], &fs[..1], 0, out),
        2 => with_columns::<2>(az, z, &cols[..2], &fs[..2], 0, out),
        3 => with_columns::<3>(az, z, &cols[..3], &fs[..3], 0, out),
        4 => with_columns::<4>(az, z, &cols[..4], &fs[..4], 0, out),
        5 => with_columns::<5>(az, z, &cols[..5], &fs[..5], 0, out),
        _ => with_columns::<6>(az, z, &cols[..6], &fs[..6], 0, out),
    }
}

/// Rows `j0..j0 + out.len()` of `T z + Σ_k cols_k f_k` for the
/// tridiagonal `T` of `n = z.len()` rows (`t` = diagonal, superdiagonal,
/// subdiagonal, each n long: entry i of the superdiagonal multiplies
/// `z[i + 1]`, of the subdiagonal `z[i − 1]`), each row as
/// `(d_i z_i + u_i z_{i+1}) + l_i z_{i−1}` ([`tridiagonal_row`] at the
/// first and last rows of T) and then the `K` columns' terms in turn, the
/// interior rows in one pass that reads z shifted (no row depends on
/// another, so it vectorises; `K` fixed so that the row's sum unrolls).
#[inline(always)]
fn with_columns<const K: usize>(t: &[Vec<f64>; 3], z: &[f64], cols: &[&[f64]], f: &[f64], j0: usize, out: &mut [f64]) {
    let (n, m) = (z.len(), out.len());
    if m == 0 {
        return;
    }
    let f: [f64; K] = std::array::from_fn(|k| f[k]);
    // (a function, not a closure: a closure would be compiled without the
    // caller's AVX2 and not inlined)
    #[inline(always)]
    fn edge<const K: usize>(t: &[Vec<f64>; 3], z: &[f64], cols: &[&[f64]], f: &[f64; K], i: usize) -> f64 {
        let mut x = tridiagonal_row(t, z, i);
        for k in 0..K {
            x += cols[k][i] * f[k];
        }
        x
    }
    // out[lo..hi] are interior rows of T (row 0 and row n − 1 are not)
    let lo = usize::from(j0 == 0);
    let hi = if j0 + m == n { (m - 1).max(lo) } else { m };
    if lo > 0 {
        out[0] = edge(t, z, cols, &f, j0);
    }
    if hi < m {
        out[m - 1] = edge(t, z, cols, &f, j0 + m - 1);
    }
    if lo < hi {
        let (a, b) = (j0 + lo, j0 + hi);
        let (d, up, low) = (&t[0][a..b], &t[1][a..b], &t[2][a..b]);
        let (zc, zu, zl) = (&z[a..b], &z[a + 1..b + 1], &z[a - 1..b - 1]);
        let cols: [&[f64]; K] = std::array::from_fn(|k| &cols[k][a..b]);
        for (r, o) in out[lo..hi].iter_mut().enumerate() {
            let mut x = (d[r] * zc[r] + up[r] * zu[r]) + low[r] * zl[r];
            for k in 0..K {
                x += cols[k][r] * f[k];
            }
            *o = x;
        }
    }
}

/// [`tridiagonal_body`] compiled for AVX2 (the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn tridiagonal_avx2(t: &[Vec<f64>; 3], z: &[f64], out: &mut [f64]) {
    tridiagonal_body(t, z, out)
}

/// `out = T z` for a tridiagonal `T` ([`with_columns`] without columns).
#[inline(always)]
fn tridiagonal_body(t: &[Vec<f64>; 3], z: &[f64], out: &mut [f64]) {
    with_columns::<0>(t, z, &[], &[], 0, &mut out[..z.len()])
}

/// Row `j` of `T w` for the tridiagonal `T` ([`with_columns`]' order).
#[inline(always)]
fn tridiagonal_row(t: &[Vec<f64>; 3], w: &[f64], j: usize) -> f64 {
    let mut x = t[0][j] * w[j];
    if j + 1 < w.len() {
        x += t[1][j] * w[j + 1];
    }
    if j > 0 {
        x += t[2][j] * w[j - 1];
    }
    x
}

/// Columns of [`Kernels::rows_and_rates`] taken at a time: `(T w)_j` for
/// a block of them first (one vectorised pass, [`with_columns`] without
/// columns), then the block's columns of the rows.
const BLOCK: usize = 128;

/// [`Kernels::rows_and_rates`]: column by column, the 24 rows times `w_j`,
/// the first 12 times `(T w)_j` if `RATES` (`t` is not read otherwise;
/// `(T w)_j` formed [`BLOCK`] columns at a time).
#[inline(always)]
fn rows_and_rates_body<const RATES: bool>(
    r: &[f64],
    t: &[Vec<f64>; 3],
    w: &[f64],
    out: &mut [f64; 24],
    rates: &mut [f64; 12],
) {
    let (mut acc, mut acc_r) = (*out, *rates);
    let mut tw = [0.0f64; BLOCK];
    for (b, (cols, ws)) in r.chunks(24 * BLOCK).zip(w.chunks(BLOCK)).enumerate() {
        if RATES {
            with_columns::<0>(t, w, &[], &[], b * BLOCK, &mut tw[..ws.len()]);
        }
        for (j, col) in cols.chunks_exact(24).take(ws.len()).enumerate() {
            let wj = ws[j];
            for k in 0..24 {
                acc[k] += col[k] * wj;
            }
            if RATES {
                for k in 0..12 {
                    acc_r[k] += col[k] * tw[j];
                }
            }
        }
    }
    (*out, *rates) = (acc, acc_r);
}

/// [`rows_and_rates_body`] in nine AVX2 registers of sums (six for the
/// rows, three for the rates), fused multiply-adds; the rows' sums are the
/// same with `RATES` or without.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn rows_and_rates_avx2<const RATES: bool>(
    r: &[f64],
    t: &[Vec<f64>; 3],
    w: &[f64],
    out: &mut [f64; 24],
    rates: &mut [f64; 12],
) {
    use std::arch::x86_64::*;
    // SAFETY (all loads and stores): out has 24 entries, rates 12, every
    // column of r 24 from `col` (chunks_exact).
    unsafe {
        let mut a = [_mm256_setzero_pd(); 6];
        let mut b = [_mm256_setzero_pd(); 3];
        for k in 0..6 {
            a[k] = _mm256_loadu_pd(out.as_ptr().add(4 * k));
        }
        for k in 0..3 {
            b[k] = _mm256_loadu_pd(rates.as_ptr().add(4 * k));
        }
        let mut tw = [0.0f64; BLOCK];
        for (blk, (cols, ws)) in r.chunks(24 * BLOCK).zip(w.chunks(BLOCK)).enumerate() {
            if RATES {
                with_columns::<0>(t, w, &[], &[], blk * BLOCK, &mut tw[..ws.len()]);
            }
            for (j, col) in cols.chunks_exact(24).take(ws.len()).enumerate() {
                let wv = _mm256_set1_pd(ws[j]);
                let c = col.as_ptr();
                let (c0, c1, c2) = (_mm256_loadu_pd(c), _mm256_loadu_pd(c.add(4)), _mm256_loadu_pd(c.add(8)));
                a[0] = _mm256_fmadd_pd(c0, wv, a[0]);
                a[1] = _mm256_fmadd_pd(c1, wv, a[1]);
                a[2] = _mm256_fmadd_pd(c2, wv, a[2]);
                if RATES {
                    let tv = _mm256_set1_pd(tw[j]);
                    b[0] = _mm256_fmadd_pd(c0, tv, b[0]);
                    b[1] = _mm256_fmadd_pd(c1, tv, b[1]);
                    b[2] = _mm256_fmadd_pd(c2, tv, b[2]);
                }
                a[3] = _mm256_fmadd_pd(_mm256_loadu_pd(c.add(12)), wv, a[3]);
                a[4] = _mm256_fmadd_pd(_mm256_loadu_pd(c.add(16)), wv, a[4]);
                a[5] = _mm256_fmadd_pd(_mm256_loadu_pd(c.add(20)), wv, a[5]);
            }
        }
        for k in 0..6 {
            _mm256_storeu_pd(out.as_mut_ptr().add(4 * k), a[k]);
        }
        for k in 0..3 {
            _mm256_storeu_pd(rates.as_mut_ptr().add(4 * k), b[k]);
        }
    }
}

/// [`dot4_body`] compiled for AVX2 (the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn dot4_avx2(a: &[f64], w: &[f64]) -> [f64; 4] {
    dot4_body(a, w)
}

/// `A w` for the column-major `4 × n` matrix `a` (`n = w.len()`): the
/// columns in four interleaved sets of partial sums (four independent
/// chains of additions instead of one), multiplied and added separately.
#[inline(always)]
fn dot4_body(a: &[f64], w: &[f64]) -> [f64; 4] {
    let n = w.len();
    let a = &a[..4 * n];
    let mut acc = [[0.0f64; 4]; 4];
    let mut cols = a.chunks_exact(16).zip(w.chunks_exact(4));
    for (c, x) in &mut cols {
        for k in 0..4 {
            for r in 0..4 {
                acc[k][r] += c[4 * k + r] * x[k];
            }
        }
    }
    let done = n / 4 * 4;
    for j in done..n {
        for r in 0..4 {
            acc[j - done][r] += a[4 * j + r] * w[j];
        }
    }
    std::array::from_fn(|r| (acc[0][r] + acc[1][r]) + (acc[2][r] + acc[3][r]))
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
        // four columns at a time into two sets of sums (at most twelve
        // registers): twice the independent chains of fused multiply-adds,
        // half the loop's overhead of two columns at a time
        let mut odd = [_mm256_setzero_pd(); 6];
        let mut quads = a.chunks_exact(4 * M).zip(w.chunks_exact(4));
        for (cols, ws) in &mut quads {
            let (w0, w1) = (_mm256_set1_pd(ws[0]), _mm256_set1_pd(ws[1]));
            let (w2, w3) = (_mm256_set1_pd(ws[2]), _mm256_set1_pd(ws[3]));
            for k in 0..M / 4 {
                // SAFETY: cols has 4 M entries.
                unsafe {
                    let c = cols.as_ptr().add(4 * k);
                    acc[k] = _mm256_fmadd_pd(_mm256_loadu_pd(c), w0, acc[k]);
                    odd[k] = _mm256_fmadd_pd(_mm256_loadu_pd(c.add(M)), w1, odd[k]);
                    acc[k] = _mm256_fmadd_pd(_mm256_loadu_pd(c.add(2 * M)), w2, acc[k]);
                    odd[k] = _mm256_fmadd_pd(_mm256_loadu_pd(c.add(3 * M)), w3, odd[k]);
                }
            }
        }
        let done = w.len() / 4 * 4;
        for j in done..w.len().min(a.len() / M) {
            let wv = _mm256_set1_pd(w[j]);
            for k in 0..M / 4 {
                // SAFETY: column `j` has M entries (j < a.len() / M).
                acc[k] = _mm256_fmadd_pd(unsafe { _mm256_loadu_pd(a.as_ptr().add(j * M + 4 * k)) }, wv, acc[k]);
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

/// [`quad_body`] with four lanes in each AVX2 register and fused
/// multiply-adds: eight (or four) columns' sums in as many registers, one
/// load of `w` per chunk serving them all.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn quad_avx2(p: &PackedSym, w: &[f64]) -> f64 {
    use std::arch::x86_64::*;
    // (no closures or array::from_fn here: they would be compiled without
    // AVX2 and not inlined)
    let n = w.len();
    let data = p.data.as_slice();
    let mut g = [_mm256_setzero_pd(); 4];
    let (mut j0, mut off) = (0, 0);
    while let Some(width) = group_at(j0, n) {
        let rows = j0 + width;
        assert!(off + width * rows <= data.len() && rows <= n, "the packed layout");
        let base = data[off..].as_ptr();
        let mut a = [_mm256_setzero_pd(); GROUP];
        let mut r = 0;
        // SAFETY (loads below): the group's chunks are the `width · rows`
        // values from `base` (asserted above), r + 4 <= rows <= n for `w`;
        // every chunk starts on a multiple of 4 values from the aligned
        // start of `data` (groups hold multiples of 16 values), so the
        // aligned loads are aligned.
        if width == GROUP {
            while r < rows {
                unsafe {
                    let wv = _mm256_loadu_pd(w.as_ptr().add(r));
                    let q = base.add(GROUP * r);
                    a[0] = _mm256_fmadd_pd(_mm256_load_pd(q), wv, a[0]);
                    a[1] = _mm256_fmadd_pd(_mm256_load_pd(q.add(4)), wv, a[1]);
                    a[2] = _mm256_fmadd_pd(_mm256_load_pd(q.add(8)), wv, a[2]);
                    a[3] = _mm256_fmadd_pd(_mm256_load_pd(q.add(12)), wv, a[3]);
                    a[4] = _mm256_fmadd_pd(_mm256_load_pd(q.add(16)), wv, a[4]);
                    a[5] = _mm256_fmadd_pd(_mm256_load_pd(q.add(20)), wv, a[5]);
                    a[6] = _mm256_fmadd_pd(_mm256_load_pd(q.add(24)), wv, a[6]);
                    a[7] = _mm256_fmadd_pd(_mm256_load_pd(q.add(28)), wv, a[7]);
                }
                r += 4;
            }
        } else {
            while r < rows {
                unsafe {
                    let wv = _mm256_loadu_pd(w.as_ptr().add(r));
                    let q = base.add(4 * r);
                    a[0] = _mm256_fmadd_pd(_mm256_load_pd(q), wv, a[0]);
                    a[1] = _mm256_fmadd_pd(_mm256_load_pd(q.add(4)), wv, a[1]);
                    a[2] = _mm256_fmadd_pd(_mm256_load_pd(q.add(8)), wv, a[2]);
                    a[3] = _mm256_fmadd_pd(_mm256_load_pd(q.add(12)), wv, a[3]);
                }
                r += 4;
            }
        }
        for c in 0..width {
            let wj = _mm256_set1_pd(w[j0 + c]);
            g[c % 4] = _mm256_fmadd_pd(a[c], wj, g[c % 4]);
        }
        off += width * rows;
        j0 += width;
    }
    let g = _mm256_add_pd(_mm256_add_pd(g[0], g[1]), _mm256_add_pd(g[2], g[3]));
    let h = _mm_add_pd(_mm256_castpd256_pd128(g), _mm256_extractf128_pd::<1>(g));
    let s = _mm_cvtsd_f64(h) + _mm_cvtsd_f64(_mm_unpackhi_pd(h, h));
    quad_tail(&data[off..], w, j0, s)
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

/// The single columns `j0..n` (fewer than four) of the packed form, whose
/// weighted rows `0..=j` follow one another in `rest`, added to `s`.
#[inline(always)]
fn quad_tail(rest: &[f64], w: &[f64], j0: usize, mut s: f64) -> f64 {
    let mut off = 0;
    for j in j0..w.len() {
        let col = &rest[off..off + j + 1];
        let d: f64 = col.iter().zip(w).map(|(p, x)| p * x).sum();
        s += w[j] * d;
        off += j + 1;
    }
    s
}

/// `Σ_j w_j Σ_i P'_ij w_i` over the packed form ([`PackedSym`]): each
/// group's columns as four-lane partial sums over its chunks, times their
/// `w_j` into four sets of lanes summed once at the end, as the AVX2
/// compilation does (without fused operations).
#[inline(always)]
fn quad_body(p: &PackedSym, w: &[f64]) -> f64 {
    let n = w.len();
    let data = p.data.as_slice();
    let mut g = [[0.0f64; 4]; 4];
    let (mut j0, mut off) = (0, 0);
    while let Some(width) = group_at(j0, n) {
        let rows = j0 + width;
        let block = &data[off..off + width * rows];
        let mut a = [[0.0f64; 4]; GROUP];
        for (r, chunk) in block.chunks_exact(4 * width).enumerate() {
            let wr = &w[4 * r..4 * r + 4];
            for c in 0..width {
                for l in 0..4 {
                    a[c][l] += chunk[4 * c + l] * wr[l];
                }
            }
        }
        for c in 0..width {
            for l in 0..4 {
                g[c % 4][l] += a[c][l] * w[j0 + c];
            }
        }
        off += width * rows;
        j0 += width;
    }
    let lane = |l: usize| (g[0][l] + g[1][l]) + (g[2][l] + g[3][l]);
    let s = (lane(0) + lane(2)) + (lane(1) + lane(3));
    quad_tail(&data[off..], w, j0, s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two compilations the "both compilations" tests compare: the
    /// baseline and the processor's choice. Where that is the baseline too
    /// (no AVX2 and FMA), the tests compare one compilation with itself, and
    /// this says so on stderr, past the test harness's capture.
    fn compilations() -> [Kernels; 2] {
        let chosen = Kernels::detect();
        if !chosen.wide {
            use std::io::Write as _;
            let _ = writeln!(
                std::io::stderr(),
                "NOTE: this processor has no AVX2 and FMA: the kernels' wide compilation is not tested here"
            );
        }
        [Kernels::baseline(), chosen]
    }

    /// A deterministic pseudo-random sequence in (−1, 1).
    fn values(n: usize, seed: u64) -> Vec<f64> {
        let mut rng = test_support::Lcg::new(seed);
        (0..n).map(|_| rng.signed()).collect()
    }

    #[test]
    fn the_modal_rate_is_the_block_rate_bit_for_bit_in_both_compilations() {
        // A_z from blocks (pairs, with real poles between them so that the
        // pairs sit at odd offsets too), against the block-by-block product
        for n in [1usize, 2, 3, 5, 84, 87] {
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
            // the block rate alone (the step's tridiagonal product)
            let mut alone = vec![0.0; n];
            for &(o, sigma, omega) in &blocks {
                match omega {
                    None => alone[o] = sigma * z[o],
                    Some(w) => {
                        alone[o] = sigma * z[o] + w * z[o + 1];
                        alone[o + 1] = -w * z[o] + sigma * z[o + 1];
                    }
                }
            }
            for k in compilations() {
                let mut out = vec![f64::NAN; n];
                k.tridiagonal(&az, z, &mut out);
                for i in 0..n {
                    assert_eq!(
                        out[i].to_bits(),
                        alone[i].to_bits(),
                        "n = {n}, state {i}, {k:?} (no inputs)"
                    );
                }
            }
            for k in compilations() {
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
        // every layout: single columns only, one group of four, groups of
        // eight with and without a group of four, with and without single
        // columns after them
        for n in [1usize, 3, 4, 7, 8, 9, 12, 13, 15, 84, 87, 101] {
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
                let packed = PackedSym::new(m, n);
                let fast = compilations()[1].quad(&packed, &w);
                assert!((fast - s).abs() <= 1e-14 * scale, "n = {n}: {fast} against {s}");
                let base = Kernels::baseline().quad(&packed, &w);
                assert!(
                    (base - s).abs() <= 1e-14 * scale,
                    "n = {n}: baseline {base} against {s}"
                );
            }
        }
    }

    #[test]
    fn modal_sums_are_the_plain_sums_and_the_same_bits_in_both_compilations() {
        // block edges: one mode, less than a block, a block, a block and one, several blocks
        for n in [1usize, 7, 64, 65, 511, 700] {
            let wn2: Vec<f64> = values(n, 21 + n as u64).iter().map(|x| 1e4 * (1.5 + x)).collect();
            let damp: Vec<f64> = values(n, 22 + n as u64).iter().map(|x| 2.0 + x).collect();
            let psi = values(6 * n, 23 + n as u64);
            let phi = values(18 * n, 24 + n as u64);
            let outer: Vec<f64> = (0..21 * n)
                .map(|kr| {
                    let (k, r) = (kr / n, kr % n);
                    let (i, j) = crate::plate::UPPER[k];
                    psi[i * n + r] * psi[j * n + r]
                })
                .collect();
            let rows = ModalRows {
                n,
                wn2: &wn2,
                damp: &damp,
                outer: &outer,
                psi: &psi,
                phi: &phi,
            };
            // four frequencies, one of them twice: a lane's bits are its own
            let omega = [97.0, 12.5, 97.0, 3000.0];
            let f = ModalForces {
                re: std::array::from_fn(|i| {
                    std::array::from_fn(|l| [0.3, -0.2, 1.0, 0.5, 0.0, -0.7][i] * (1.0 + l as f64))
                }),
                im: std::array::from_fn(|i| {
                    std::array::from_fn(|l| [0.1, 0.0, -0.4, 0.2, 0.9, 0.3][i] - 0.1 * l as f64)
                }),
            };
            let inv = |r: usize, l: usize| {
                let d = crate::C64::new(wn2[r] - omega[l] * omega[l], damp[r] * omega[l]);
                1.0 / d
            };
            let [a, b] = compilations();
            let (mut ra, mut rb) = (Reciprocals::default(), Reciprocals::default());
            let (ar, ai) = a.modal_axial4(&rows, &omega, &mut ra);
            let (br, bi) = b.modal_axial4(&rows, &omega, &mut rb);
            let (vr, vi) = a.modal_velocity4(&rows, &ra, &f, false);
            let (wr, wi) = b.modal_velocity4(&rows, &rb, &f, false);
            let (zr, zi) = a.modal_velocity4(&rows, &ra, &f, true);
            for l in 0..MODAL_FREQS {
                for k in 0..21 {
                    assert_eq!(
                        (ar[k][l].to_bits(), ai[k][l].to_bits()),
                        (br[k][l].to_bits(), bi[k][l].to_bits()),
                        "n = {n}, k = {k}, lane {l}"
                    );
                    assert_eq!(
                        (ar[k][0].to_bits(), ai[k][0].to_bits()),
                        (ar[k][2].to_bits(), ai[k][2].to_bits())
                    );
                    let plain: crate::C64 = (0..n).map(|r| inv(r, l) * outer[k * n + r]).sum();
                    let scale: f64 = (0..n)
                        .map(|r| inv(r, l).norm() * outer[k * n + r].abs())
                        .sum::<f64>()
                        .max(1e-300);
                    assert!(
                        (crate::C64::new(ar[k][l], ai[k][l]) - plain).norm() <= 1e-13 * scale,
                        "n = {n}, k = {k}, lane {l}"
                    );
                }
                for q in 0..18 {
                    assert_eq!(
                        (vr[q][l].to_bits(), vi[q][l].to_bits()),
                        (wr[q][l].to_bits(), wi[q][l].to_bits()),
                        "n = {n}, q = {q}, lane {l}"
                    );
                    // the transverse rows alone: the same bits there, zero elsewhere
                    let z = if q % 3 == 2 { (vr[q][l], vi[q][l]) } else { (0.0, 0.0) };
                    assert_eq!((zr[q][l].to_bits(), zi[q][l].to_bits()), (z.0.to_bits(), z.1.to_bits()));
                    let term = |r: usize| {
                        let s: crate::C64 = (0..6)
                            .map(|i| crate::C64::new(f.re[i][l], f.im[i][l]) * psi[i * n + r])
                            .sum();
                        s * inv(r, l) * phi[q * n + r]
                    };
                    let plain: crate::C64 = (0..n).map(term).sum();
                    let scale: f64 = (0..n).map(|r| term(r).norm()).sum::<f64>().max(1e-300);
                    assert!(
                        (crate::C64::new(vr[q][l], vi[q][l]) - plain).norm() <= 1e-13 * scale,
                        "n = {n}, q = {q}, lane {l}"
                    );
                }
            }
        }
    }

    #[test]
    fn four_row_products_are_the_plain_sums_bit_for_bit_in_both_compilations() {
        for n in [0usize, 1, 3, 4, 5, 84, 87] {
            let a = values(4 * n, 11 + n as u64);
            let w = values(n, 12 + n as u64);
            // the same four interleaved chains, summed in the same order
            let mut acc = [[0.0f64; 4]; 4];
            for j in 0..n {
                for r in 0..4 {
                    acc[j % 4][r] += a[4 * j + r] * w[j];
                }
            }
            let expected: [f64; 4] = std::array::from_fn(|r| (acc[0][r] + acc[1][r]) + (acc[2][r] + acc[3][r]));
            for k in compilations() {
                let got = k.dot4(&a, &w);
                for r in 0..4 {
                    assert_eq!(got[r].to_bits(), expected[r].to_bits(), "n = {n}, row {r}, {k:?}");
                    let plain: f64 = (0..n).map(|j| a[4 * j + r] * w[j]).sum();
                    assert!(
                        (got[r] - plain).abs() <= 1e-13,
                        "n = {n}, row {r}: {} against {plain}",
                        got[r]
                    );
                }
            }
        }
    }

    #[test]
    fn rows_and_their_rates_equal_the_plain_products_in_both_compilations() {
        for n in [1usize, 2, 3, 84, 87, 127, 128, 129, 256, 257] {
            let r = values(24 * n, 21 + n as u64);
            let w = values(n, 22 + n as u64);
            let t = [values(n, 23), values(n, 24), values(n, 25)];
            // T w row by row, then R w and R_v (T w) as plain sums
            let tw: Vec<f64> = (0..n)
                .map(|i| {
                    t[0][i] * w[i]
                        + if i + 1 < n { t[1][i] * w[i + 1] } else { 0.0 }
                        + if i > 0 { t[2][i] * w[i - 1] } else { 0.0 }
                })
                .collect();
            let start: [f64; 24] = std::array::from_fn(|k| k as f64);
            let start_r: [f64; 12] = std::array::from_fn(|k| -(k as f64));
            for k in compilations() {
                let (mut out, mut rates) = (start, start_r);
                k.rows_and_rates(&r, &t, &w, &mut out, &mut rates);
                // the rows without the rates are the same, bit for bit (a read
                // with the accelerations and one without agree)
                let mut rows = start;
                k.rows(&r, &w, &mut rows);
                for row in 0..24 {
                    assert_eq!(out[row].to_bits(), rows[row].to_bits(), "n = {n}, row {row}, {k:?}");
                }
                for row in 0..24 {
                    let plain = start[row] + (0..n).map(|j| r[24 * j + row] * w[j]).sum::<f64>();
                    assert!((out[row] - plain).abs() <= 1e-13, "n = {n}, row {row}, {k:?}");
                }
                for row in 0..12 {
                    let plain = start_r[row] + (0..n).map(|j| r[24 * j + row] * tw[j]).sum::<f64>();
                    assert!((rates[row] - plain).abs() <= 1e-13, "n = {n}, rate {row}, {k:?}");
                }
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
            compilations()[1].gemv_add(&a, &w, &mut fast);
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
        // every remainder of the four-column path's last columns
        for n in [1, 2, 3, 4, 5, 6, 83, 84, 85, 86, 87] {
            check::<36>(n);
            check::<24>(n);
            check::<20>(n);
            check::<12>(n);
        }
    }
}

// ---------------------------------------------------------------------------
// A modal foundation's sums over its modes (frequency/modal_mobility.rs)

/// A modal foundation's rows over its N modes, each contiguous over the
/// modes: ω_r², 2ζ_r ω_r, the 21 products ψ_i ψ_j (21 × N), ψ (6 × N) and
/// φ at the joints' 18 directions (18 × N).
pub(crate) struct ModalRows<'a> {
    pub n: usize,
    pub wn2: &'a [f64],
    pub damp: &'a [f64],
    pub outer: &'a [f64],
    pub psi: &'a [f64],
    pub phi: &'a [f64],
}

/// Frequencies per pass over a modal foundation's modes: each mode's row
/// values are loaded once for all four.
pub(crate) const MODAL_FREQS: usize = 4;

/// One real number per frequency of a pass.
pub(crate) type Lanes4 = [f64; MODAL_FREQS];

/// The limbs' bottom forces at the four frequencies of a pass: re and im
/// of each limb, a lane per frequency.
pub(crate) struct ModalForces {
    pub re: [Lanes4; 6],
    pub im: [Lanes4; 6],
}

/// Modes per block of the sums.
const MODAL_BLOCK: usize = 64;

/// The modes' `1/d_r(ω)` at the four frequencies of a pass (re, im, a
/// lane per frequency): the sums of the limbs' mobility leave them for the
/// joints' velocities at the same frequencies.
#[derive(Debug, Clone, Default)]
pub(crate) struct Reciprocals {
    pub re: Vec<Lanes4>,
    pub im: Vec<Lanes4>,
}

impl Reciprocals {
    /// `n` modes long (allocating only when it grows).
    fn fit(&mut self, n: usize) {
        self.re.resize(n, [0.0; MODAL_FREQS]);
        self.im.resize(n, [0.0; MODAL_FREQS]);
    }
}

/// `a b + c` with one rounding: the FMA instruction where the compilation
/// has it (the AVX2 one, aarch64's), else `libm`'s correctly rounded
/// `fma` (not the C library's, which some toolchains round wrongly): the
/// same bits either way.
#[inline(always)]
fn fused<const WIDE: bool>(a: f64, b: f64, c: f64) -> f64 {
    if WIDE || cfg!(target_arch = "aarch64") {
        a.mul_add(b, c)
    } else {
        libm::fma(a, b, c)
    }
}

/// The modes' reciprocal denominators `1/d_r(ω)` of block `r0..r0 + m` at
/// the four frequencies.
#[inline(always)]
fn reciprocals4<const WIDE: bool>(
    p: &ModalRows<'_>,
    omega: &Lanes4,
    r0: usize,
    m: usize,
    ir: &mut [Lanes4],
    ii: &mut [Lanes4],
) {
    let mut w2 = [0.0; MODAL_FREQS];
    for l in 0..MODAL_FREQS {
        w2[l] = omega[l] * omega[l];
    }
    let (wn2, damp) = (&p.wn2[r0..r0 + m], &p.damp[r0..r0 + m]);
    for r in 0..m {
        for l in 0..MODAL_FREQS {
            let (dr, di) = (wn2[r] - w2[l], damp[r] * omega[l]);
            let s = 1.0 / fused::<WIDE>(dr, dr, di * di);
            ir[r][l] = dr * s;
            ii[r][l] = -di * s;
        }
    }
}

/// Rows `first..first + K` (each `n` long) of `all`, over the block
/// `r0..r0 + m`.
#[inline(always)]
fn block_rows<'a, const K: usize>(all: &'a [f64], n: usize, index: &[usize; K], r0: usize, m: usize) -> [&'a [f64]; K] {
    let mut out: [&[f64]; K] = [&[]; K];
    for k in 0..K {
        out[k] = &all[index[k] * n + r0..index[k] * n + r0 + m];
    }
    out
}

/// `re[k] += Σ_r rows[k][r] x[r]`, `im[k] += Σ_r rows[k][r] y[r]` over a
/// block, lane by lane, by fused multiply-adds mode after mode: `K ≤ 6`
/// rows keep their `2K` sums in registers while each mode's `x`, `y` are
/// loaded once.
#[inline(always)]
fn group_sums<const K: usize, const WIDE: bool>(
    rows: &[&[f64]; K],
    x: &[Lanes4],
    y: &[Lanes4],
    re: &mut [Lanes4; K],
    im: &mut [Lanes4; K],
) {
    let m = x.len();
    for row in rows {
        assert!(row.len() == m && y.len() == m, "a block's rows and reciprocals");
    }
    #[cfg(target_arch = "x86_64")]
    if WIDE {
        // SAFETY: WIDE is true only inside the AVX2 and FMA compilation;
        // every row and both reciprocal slices are m long (asserted above).
        unsafe { group_sums_avx2(rows, x, y, re, im) };
        return;
    }
    let (mut ar, mut ai) = (*re, *im);
    for r in 0..m {
        let (xr, yr) = (x[r], y[r]);
        for k in 0..K {
            let o = rows[k][r];
            for l in 0..MODAL_FREQS {
                ar[k][l] = fused::<WIDE>(o, xr[l], ar[k][l]);
                ai[k][l] = fused::<WIDE>(o, yr[l], ai[k][l]);
            }
        }
    }
    (*re, *im) = (ar, ai);
}

/// [`group_sums`] in `2K` AVX2 registers of sums (the compiler left to
/// itself spills half of them): the same fused multiply-adds in the same
/// order, so the same bits.
///
/// # Safety
/// The processor must have AVX2 and FMA; every row and `y` must be as long
/// as `x`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn group_sums_avx2<const K: usize>(
    rows: &[&[f64]; K],
    x: &[Lanes4],
    y: &[Lanes4],
    re: &mut [Lanes4; K],
    im: &mut [Lanes4; K],
) {
    use std::arch::x86_64::*;
    // SAFETY (all loads and stores): re, im have K lanes of four; x, y and
    // each row have x.len() entries (the caller's contract).
    unsafe {
        let mut ar = [_mm256_setzero_pd(); K];
        let mut ai = [_mm256_setzero_pd(); K];
        let mut at = [std::ptr::null::<f64>(); K];
        for k in 0..K {
            ar[k] = _mm256_loadu_pd(re[k].as_ptr());
            ai[k] = _mm256_loadu_pd(im[k].as_ptr());
            at[k] = rows[k].as_ptr();
        }
        let (xp, yp) = (x.as_ptr() as *const f64, y.as_ptr() as *const f64);
        for r in 0..x.len() {
            let xr = _mm256_loadu_pd(xp.add(MODAL_FREQS * r));
            let yr = _mm256_loadu_pd(yp.add(MODAL_FREQS * r));
            for k in 0..K {
                let o = _mm256_broadcast_sd(&*at[k].add(r));
                ar[k] = _mm256_fmadd_pd(o, xr, ar[k]);
                ai[k] = _mm256_fmadd_pd(o, yr, ai[k]);
            }
        }
        for k in 0..K {
            _mm256_storeu_pd(re[k].as_mut_ptr(), ar[k]);
            _mm256_storeu_pd(im[k].as_mut_ptr(), ai[k]);
        }
    }
}

/// Sums of the rows `index` into entries `index` of `re`, `im`.
#[inline(always)]
fn sums_into<const K: usize, const WIDE: bool>(
    all: &[f64],
    n: usize,
    index: [usize; K],
    (r0, x, y): (usize, &[Lanes4], &[Lanes4]),
    out: (&mut [Lanes4], &mut [Lanes4]),
    first: usize,
) {
    let rows = block_rows(all, n, &index, r0, x.len());
    let (mut re, mut im) = ([[0.0; MODAL_FREQS]; K], [[0.0; MODAL_FREQS]; K]);
    re.copy_from_slice(&out.0[first..first + K]);
    im.copy_from_slice(&out.1[first..first + K]);
    group_sums::<K, WIDE>(&rows, x, y, &mut re, &mut im);
    out.0[first..first + K].copy_from_slice(&re);
    out.1[first..first + K].copy_from_slice(&im);
}

/// `(Σ_r ψψᵀ Re 1/d_r, Σ_r ψψᵀ Im 1/d_r)` over the 21 entries, four
/// frequencies at a time.
#[inline(always)]
fn modal_axial4_body<const WIDE: bool>(
    p: &ModalRows<'_>,
    omega: &Lanes4,
    recip: &mut Reciprocals,
) -> ([Lanes4; 21], [Lanes4; 21]) {
    let (mut re, mut im) = ([[0.0; MODAL_FREQS]; 21], [[0.0; MODAL_FREQS]; 21]);
    let mut r0 = 0;
    while r0 < p.n {
        let m = MODAL_BLOCK.min(p.n - r0);
        let (ir, ii) = (&mut recip.re[r0..r0 + m], &mut recip.im[r0..r0 + m]);
        reciprocals4::<WIDE>(p, omega, r0, m, ir, ii);
        let block = (r0, &*ir, &*ii);
        sums_into::<6, WIDE>(p.outer, p.n, [0, 1, 2, 3, 4, 5], block, (&mut re, &mut im), 0);
        sums_into::<6, WIDE>(p.outer, p.n, [6, 7, 8, 9, 10, 11], block, (&mut re, &mut im), 6);
        sums_into::<6, WIDE>(p.outer, p.n, [12, 13, 14, 15, 16, 17], block, (&mut re, &mut im), 12);
        sums_into::<3, WIDE>(p.outer, p.n, [18, 19, 20], block, (&mut re, &mut im), 18);
        r0 += m;
    }
    (re, im)
}

/// `Σ_r φ_r (ψ_r · f)/d_r` over the 18 joint directions (re, im; with
/// `transverse` the z rows alone), four frequencies at a time.
#[inline(always)]
fn modal_velocity4_body<const WIDE: bool>(
    p: &ModalRows<'_>,
    recip: &Reciprocals,
    f: &ModalForces,
    transverse: bool,
) -> ([Lanes4; 18], [Lanes4; 18]) {
    let (mut re, mut im) = ([[0.0; MODAL_FREQS]; 18], [[0.0; MODAL_FREQS]; 18]);
    let (mut qr, mut qi) = ([[0.0; MODAL_FREQS]; MODAL_BLOCK], [[0.0; MODAL_FREQS]; MODAL_BLOCK]);
    let mut r0 = 0;
    while r0 < p.n {
        let m = MODAL_BLOCK.min(p.n - r0);
        // q_r = (ψ_r · f) / d_r, mode by mode
        let (ir, ii) = (&recip.re[r0..r0 + m], &recip.im[r0..r0 + m]);
        let psi = block_rows(p.psi, p.n, &[0, 1, 2, 3, 4, 5], r0, m);
        for r in 0..m {
            let (mut sr, mut si) = ([0.0; MODAL_FREQS], [0.0; MODAL_FREQS]);
            for i in 0..6 {
                let ps = psi[i][r];
                for l in 0..MODAL_FREQS {
                    sr[l] = fused::<WIDE>(ps, f.re[i][l], sr[l]);
                    si[l] = fused::<WIDE>(ps, f.im[i][l], si[l]);
                }
            }
            for l in 0..MODAL_FREQS {
                let (xr, xi) = (ir[r][l], ii[r][l]);
                qr[r][l] = fused::<WIDE>(sr[l], xr, -(si[l] * xi));
                qi[r][l] = fused::<WIDE>(sr[l], xi, si[l] * xr);
            }
        }
        let block = (r0, &qr[..m], &qi[..m]);
        if transverse {
            let z = [2, 5, 8, 11, 14, 17];
            let rows = block_rows(p.phi, p.n, &z, r0, m);
            let (mut zr, mut zi) = ([[0.0; MODAL_FREQS]; 6], [[0.0; MODAL_FREQS]; 6]);
            for k in 0..6 {
                zr[k] = re[z[k]];
                zi[k] = im[z[k]];
            }
            group_sums::<6, WIDE>(&rows, block.1, block.2, &mut zr, &mut zi);
            for k in 0..6 {
                re[z[k]] = zr[k];
                im[z[k]] = zi[k];
            }
        } else {
            sums_into::<6, WIDE>(p.phi, p.n, [0, 1, 2, 3, 4, 5], block, (&mut re, &mut im), 0);
            sums_into::<6, WIDE>(p.phi, p.n, [6, 7, 8, 9, 10, 11], block, (&mut re, &mut im), 6);
            sums_into::<6, WIDE>(p.phi, p.n, [12, 13, 14, 15, 16, 17], block, (&mut re, &mut im), 12);
        }
        r0 += m;
    }
    (re, im)
}

/// [`modal_axial4_body`] compiled for AVX2 and FMA: the same operations in
/// the same order (every multiply-add fused in both), so the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn modal_axial4_avx2(p: &ModalRows<'_>, omega: &Lanes4, recip: &mut Reciprocals) -> ([Lanes4; 21], [Lanes4; 21]) {
    modal_axial4_body::<true>(p, omega, recip)
}

/// [`modal_velocity4_body`] compiled for AVX2 and FMA (the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn modal_velocity4_avx2(
    p: &ModalRows<'_>,
    recip: &Reciprocals,
    f: &ModalForces,
    transverse: bool,
) -> ([Lanes4; 18], [Lanes4; 18]) {
    modal_velocity4_body::<true>(p, recip, f, transverse)
}
