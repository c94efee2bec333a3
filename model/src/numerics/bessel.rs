//! Bessel functions of integer order for the clamped-plate modes (docs/model.md §3).
//!
//! Both functions use Miller's backward recurrence, which is stable for the
//! minimal solutions `J_n` and `I_n` and accurate to a few ulps for every order
//! and argument the plate needs (orders up to a few hundred, arguments up to a
//! few hundred):
//!
//! * `J_{k-1}(x) = (2k/x) J_k(x) − J_{k+1}(x)`, normalised by
//!   `J_0 + 2 Σ_{k≥1} J_{2k} = 1`;
//! * `I_{k-1}(x) = (2k/x) I_k(x) + I_{k+1}(x)`, normalised by
//!   `I_0 + 2 Σ_{k≥1} I_k = e^x`.
//!
//! The tests compare them with the integral representations
//! `J_n(x) = (1/π)∫₀^π cos(nθ − x sin θ) dθ` and
//! `I_n(x) = (1/π)∫₀^π e^{x cos θ} cos nθ dθ`, evaluated by the trapezoidal
//! rule, which converges exponentially for these periodic integrands.

use crate::portable;
/// Start index of the backward recurrence: far enough above both `n` and `x`
/// that the truncation error is below round-off.
fn start_index(n: usize, x: f64) -> usize {
    let top = (n as f64).max(x);
    let m = top + 30.0 + 3.0 * top.sqrt();
    // even, as the normalisation sum of J runs over even orders
    2 * ((m as usize) / 2 + 1)
}

/// Bessel function of the first kind `J_n(x)` for integer `n ≥ 0`, real `x`.
///
/// Uses `J_n(−x) = (−1)^n J_n(x)`.
pub fn bessel_j(n: usize, x: f64) -> f64 {
    if x < 0.0 {
        let v = bessel_j(n, -x);
        return if n % 2 == 1 { -v } else { v };
    }
    if x == 0.0 {
        return if n == 0 { 1.0 } else { 0.0 };
    }
    if x < 1e-6 {
        // leading term of the power series, exact to round-off here
        return small_arg_series(n, x, -1.0);
    }
    let start = start_index(n, x);
    let two_over_x = 2.0 / x;
    let mut j_next = 0.0; // J_{k+1}
    let mut j_k = 1e-300_f64.sqrt(); // J_k, arbitrary scale
    let mut result = 0.0;
    let mut sum = 0.0;
    for k in (1..=start).rev() {
        let j_prev = (k as f64) * two_over_x * j_k - j_next;
        j_next = j_k;
        j_k = j_prev;
        // now j_k holds J_{k-1}
        if k - 1 == n {
            result = j_k;
        }
        if (k - 1) % 2 == 0 && k - 1 > 0 {
            sum += 2.0 * j_k;
        }
        if j_k.abs() > 1e150 {
            j_k *= 1e-150;
            j_next *= 1e-150;
            result *= 1e-150;
            sum *= 1e-150;
        }
    }
    sum += j_k; // J_0
    result / sum
}

/// Exponentially scaled modified Bessel function `e^{−x} I_n(x)` for integer
/// `n ≥ 0` and `x ≥ 0` (no overflow for any argument).
pub fn bessel_i_scaled(n: usize, x: f64) -> f64 {
    let x = x.abs();
    if x == 0.0 {
        return if n == 0 { 1.0 } else { 0.0 };
    }
    if x < 1e-6 {
        return small_arg_series(n, x, 1.0) * portable::exp(-x);
    }
    let start = start_index(n, x);
    let two_over_x = 2.0 / x;
    let mut i_next = 0.0; // I_{k+1}
    let mut i_k = 1e-300_f64.sqrt(); // I_k, arbitrary scale
    let mut result = 0.0;
    let mut sum = 0.0;
    for k in (1..=start).rev() {
        let i_prev = (k as f64) * two_over_x * i_k + i_next;
        i_next = i_k;
        i_k = i_prev;
        if k - 1 == n {
            result = i_k;
        }
        if k - 1 > 0 {
            sum += 2.0 * i_k;
        }
        if i_k > 1e150 {
            i_k *= 1e-150;
            i_next *= 1e-150;
            result *= 1e-150;
            sum *= 1e-150;
        }
    }
    sum += i_k; // I_0
    // I_0 + 2ΣI_k = e^x, so e^{-x} I_n = result / sum
    result / sum
}

/// Modified Bessel function of the first kind `I_n(x)` (overflows past x ≈ 700).
pub fn bessel_i(n: usize, x: f64) -> f64 {
    bessel_i_scaled(n, x) * portable::exp(x.abs())
}

/// First two terms of `Σ_k (sign·x²/4)^k / (k!(n+k)!) · (x/2)^n`.
fn small_arg_series(n: usize, x: f64, sign: f64) -> f64 {
    let half = 0.5 * x;
    let mut lead = 1.0;
    for k in 1..=n {
        lead *= half / k as f64;
    }
    lead * (1.0 + sign * half * half / (n as f64 + 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Trapezoidal rule on the periodic integral representation.
    fn j_integral(n: usize, x: f64) -> f64 {
        let m = 4096;
        let mut s = 0.0;
        for k in 0..m {
            let th = 2.0 * PI * (k as f64) / m as f64;
            s += portable::cos((n as f64) * th - x * portable::sin(th));
        }
        s / m as f64
    }

    fn i_scaled_integral(n: usize, x: f64) -> f64 {
        let m = 4096;
        let mut s = 0.0;
        for k in 0..m {
            let th = 2.0 * PI * (k as f64) / m as f64;
            s += portable::exp(x * (portable::cos(th) - 1.0)) * portable::cos((n as f64) * th);
        }
        s / m as f64
    }

    #[test]
    fn j_matches_integral_representation() {
        for &n in &[0usize, 1, 2, 5, 10, 20, 40] {
            for &x in &[0.01, 0.5, 1.0, 3.7, 10.0, 25.3, 60.0, 120.0] {
                let a = bessel_j(n, x);
                let b = j_integral(n, x);
                // |J| ≤ 1 and the trapezoid is exact to round-off: absolute
                assert!((a - b).abs() < 1e-14, "J_{n}({x}): {a} vs {b}");
            }
        }
    }

    /// Power series `Σ (x/2)^{2k+n}/(k!(k+n)!)` scaled by e^{-x}: positive
    /// terms, so relatively exact for moderate x.
    fn i_scaled_series(n: usize, x: f64) -> f64 {
        let mut term = portable::exp(-x);
        for k in 1..=n {
            term *= 0.5 * x / k as f64;
        }
        let mut s = 0.0;
        let mut k = 0;
        while term > 1e-20 * s || k < 5 {
            s += term;
            k += 1;
            term *= 0.25 * x * x / (k as f64 * (k + n) as f64);
        }
        s
    }

    #[test]
    fn i_matches_series_and_integral_relatively() {
        for &n in &[0usize, 1, 2, 5, 10, 30] {
            for &x in &[1e-3, 0.5, 1.0, 3.7, 10.0, 25.3, 60.0] {
                let a = bessel_i_scaled(n, x);
                let b = i_scaled_series(n, x);
                assert!(((a - b) / b).abs() < 1e-13, "e^-x I_{n}({x}): {a} vs {b}");
            }
            // large argument: the trapezoid has no cancellation there
            let (a, b) = (bessel_i_scaled(n, 300.0), i_scaled_integral(n, 300.0));
            assert!(((a - b) / b).abs() < 1e-12, "e^-x I_{n}(300): {a} vs {b}");
        }
    }

    #[test]
    fn known_values() {
        // Abramowitz & Stegun Table 9.1 / 9.8
        assert!((bessel_j(0, 1.0) - 0.765_197_686_557_966_6).abs() < 1e-15);
        assert!((bessel_j(1, 1.0) - 0.440_050_585_744_933_5).abs() < 1e-15);
        assert!((bessel_j(2, 10.0) - 0.254_630_313_685_120_9).abs() < 1e-14);
        assert!((bessel_i(0, 1.0) - 1.266_065_877_752_008_4).abs() < 1e-14);
        assert!((bessel_i(1, 2.0) - 1.590_636_854_637_329).abs() < 1e-14);
        // small-order Wronskian-like identity J_{n-1} + J_{n+1} = (2n/x) J_n
        for n in 1..30 {
            let x = 7.3;
            let lhs = bessel_j(n - 1, x) + bessel_j(n + 1, x);
            let rhs = 2.0 * n as f64 / x * bessel_j(n, x);
            assert!((lhs - rhs).abs() < 1e-14, "recurrence at n={n}");
        }
    }

    #[test]
    fn negative_argument_parity() {
        assert!((bessel_j(3, -2.5) + bessel_j(3, 2.5)).abs() < 1e-16);
        assert!((bessel_j(2, -2.5) - bessel_j(2, 2.5)).abs() < 1e-16);
    }
}
