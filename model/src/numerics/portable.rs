//! Elementary functions that give the same bits on every platform.
//!
//! `f64::exp`, `sin`, `cos`, `ln`, `atan2`, `hypot` call the C library of
//! the machine the code runs on (glibc, the Universal C Runtime, macOS's
//! libSystem), and those differ in the last bit. The time-domain model is
//! assembled from these functions (Bessel roots, modes, eigenvector
//! scaling, step propagators), and the last bits move its outputs at the
//! level of the realisation's conditioning, so the same FMU gave different
//! numbers on Linux and Windows (2e-8 of the amplitude at worst). These
//! wrappers use the `libm` crate (a Rust port of musl's libm, accurate to
//! < 1 ulp) everywhere, and nalgebra is built with `libm-force` for the same
//! reason: one implementation on every platform, one answer.

use crate::C64;

/// e^x.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// e^x − 1, accurate near 0.
#[inline]
pub fn exp_m1(x: f64) -> f64 {
    libm::expm1(x)
}

/// Natural logarithm.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// sin x.
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// cos x.
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// (sin x, cos x).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// The angle of (x, y), in (−π, π].
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// |z| = √(re² + im²) without overflow.
#[inline]
pub fn norm(z: C64) -> f64 {
    libm::hypot(z.re, z.im)
}

/// e^{jx} = cos x + j sin x (the phase of the internal excitation).
#[inline]
pub fn cis(x: f64) -> C64 {
    let (s, c) = libm::sincos(x);
    C64::new(c, s)
}

/// The phase `2π f t` of a cosine of `f` Hz at time `t`, reduced to
/// [−π, π]: `2π (f t − round(f t))`. As accurate as `2π f t` itself (both
/// carry the rounding of one product), and it keeps [`sin`], [`cos`] and
/// [`cis`] on their fast path however long a run: past about 2,000 s at
/// 120 Hz the unreduced argument takes the slow argument reduction for large
/// arguments.
#[inline]
pub fn phase(f_hz: f64, t: f64) -> f64 {
    let cycles = f_hz * t;
    std::f64::consts::TAU * (cycles - cycles.round())
}
