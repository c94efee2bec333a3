//! Allocation-free 6×6 complex Gaussian elimination with partial pivoting,
//! for the frequency loop (nalgebra's generic LU is several times slower at
//! this size).

use crate::C64;

/// Row-major 6×6 complex matrix.
pub(crate) type M6 = [[C64; 6]; 6];

/// Solves `a x = b` in place (`b` becomes x; `R` right-hand sides, row-major
/// 6×R). `a` is destroyed. Returns `false` if `a` is singular to working
/// precision. The elimination runs on split real and imaginary parts so
/// that the row updates vectorise.
#[inline]
pub(crate) fn solve6<const R: usize>(a: &mut M6, b: &mut [[C64; R]; 6]) -> bool {
    let mut ar = [[0.0f64; 6]; 6];
    let mut ai = [[0.0f64; 6]; 6];
    let mut br = [[0.0f64; R]; 6];
    let mut bi = [[0.0f64; R]; 6];
    let mut scale = 0.0f64;
    for i in 0..6 {
        for j in 0..6 {
            ar[i][j] = a[i][j].re;
            ai[i][j] = a[i][j].im;
            scale = scale.max(a[i][j].re.abs() + a[i][j].im.abs());
        }
        for j in 0..R {
            br[i][j] = b[i][j].re;
            bi[i][j] = b[i][j].im;
        }
    }
    if scale.is_nan() || scale <= 0.0 || scale.is_infinite() {
        return false;
    }
    for k in 0..6 {
        let mut p = k;
        let mut best = ar[k][k].abs() + ai[k][k].abs();
        for i in k + 1..6 {
            let v = ar[i][k].abs() + ai[i][k].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if best <= 1e-300 * scale {
            return false;
        }
        if p != k {
            ar.swap(p, k);
            ai.swap(p, k);
            br.swap(p, k);
            bi.swap(p, k);
        }
        // 1 / pivot
        let (pr, pi) = (ar[k][k], ai[k][k]);
        let s = 1.0 / (pr * pr + pi * pi);
        let (vr, vi) = (pr * s, -pi * s);
        // store the inverse pivot for the back substitution
        ar[k][k] = vr;
        ai[k][k] = vi;
        let (rowr, rowi) = (ar[k], ai[k]);
        let (rbr, rbi) = (br[k], bi[k]);
        for i in k + 1..6 {
            let (xr, xi) = (ar[i][k], ai[i][k]);
            let lr = xr * vr - xi * vi;
            let li = xr * vi + xi * vr;
            // whole rows (a fixed trip count the compiler unrolls): the
            // columns ≤ k of rows below k are never read again
            for j in 0..6 {
                ar[i][j] -= lr * rowr[j] - li * rowi[j];
                ai[i][j] -= lr * rowi[j] + li * rowr[j];
            }
            for j in 0..R {
                br[i][j] -= lr * rbr[j] - li * rbi[j];
                bi[i][j] -= lr * rbi[j] + li * rbr[j];
            }
        }
    }
    for k in (0..6).rev() {
        let mut sr = br[k];
        let mut si = bi[k];
        for i in k + 1..6 {
            let (xr, xi) = (ar[k][i], ai[k][i]);
            for j in 0..R {
                sr[j] -= xr * br[i][j] - xi * bi[i][j];
                si[j] -= xr * bi[i][j] + xi * br[i][j];
            }
        }
        let (vr, vi) = (ar[k][k], ai[k][k]);
        for j in 0..R {
            br[k][j] = sr[j] * vr - si[j] * vi;
            bi[k][j] = sr[j] * vi + si[j] * vr;
        }
    }
    for i in 0..6 {
        for j in 0..R {
            b[i][j] = C64::new(br[i][j], bi[i][j]);
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_pivoting_system_to_round_off() {
        // zero leading pivot forces a row swap
        let mut a: M6 = [[C64::new(0.0, 0.0); 6]; 6];
        let mut rng = test_support::Lcg::new(12345);
        let mut rnd = || rng.centred();
        for i in 0..6 {
            for j in 0..6 {
                a[i][j] = C64::new(rnd(), rnd());
            }
        }
        a[0][0] = C64::new(0.0, 0.0);
        let x: [C64; 6] = std::array::from_fn(|i| C64::new(i as f64 + 1.0, -(i as f64)));
        let mut b = [[C64::new(0.0, 0.0); 1]; 6];
        for i in 0..6 {
            for j in 0..6 {
                b[i][0] += a[i][j] * x[j];
            }
        }
        let mut lu = a;
        assert!(solve6(&mut lu, &mut b));
        for i in 0..6 {
            assert!((b[i][0] - x[i]).norm() < 1e-12, "x[{i}] = {} vs {}", b[i][0], x[i]);
        }
    }

    #[test]
    fn reports_a_singular_matrix() {
        let mut a: M6 = [[C64::new(1.0, 0.0); 6]; 6];
        let mut b = [[C64::new(1.0, 0.0); 1]; 6];
        assert!(!solve6(&mut a, &mut b));
    }
}
