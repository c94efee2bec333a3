//! The clamped thin circular plate (docs/model.md §3, paper Eq. 28): Bessel-function
//! modes, the exact static Green's function, and the residual flexibility of
//! the modes left out.

#![allow(non_snake_case)]

use crate::C64;
use crate::bessel::{bessel_i_scaled, bessel_j};
use crate::config::{DampingModel, PlateConfig};
use crate::error::Error;
use crate::portable;
use nalgebra::{Matrix6, Vector3};
use std::f64::consts::PI;

/// One mode `W(r,θ) = s·[J_m(λr/a) − (J_m(λ)/I_m(λ)) I_m(λr/a)]·{cos mθ | sin mθ}`,
/// mass-normalised: `∫ ρh W² dA = 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateMode {
    /// Nodal diameters m.
    pub m: usize,
    /// Radial index n (1-based; n − 1 nodal circles besides the edge).
    pub n: usize,
    /// Root λ of `J_m(λ) I_{m+1}(λ) + I_m(λ) J_{m+1}(λ) = 0`.
    pub lambda: f64,
    /// Natural frequency `ω_mn = (λ²/a²) √(D/ρh)`, rad/s.
    pub omega: f64,
    /// `true` for the sin mθ member of a degenerate pair.
    pub sin: bool,
    /// Scale s making the mode mass-normalised.
    pub scale: f64,
}

/// Roots λ < `lambda_max` of the clamped-plate frequency equation for
/// nodal-diameter count `m`, in increasing order.
pub fn clamped_roots(m: usize, lambda_max: f64) -> Vec<f64> {
    // h(λ) = J_m(λ) + J_{m+1}(λ) I_m(λ)/I_{m+1}(λ) has the roots of
    // J_m I_{m+1} + I_m J_{m+1} (I_{m+1} > 0) and no overflow.
    let h = |x: f64| bessel_j(m, x) + bessel_j(m + 1, x) * bessel_i_scaled(m, x) / bessel_i_scaled(m + 1, x);
    let mut roots = Vec::new();
    let step = 0.05;
    let mut x0 = 0.5_f64.max(m as f64 * 0.5);
    let mut h0 = h(x0);
    while x0 < lambda_max {
        let x1 = x0 + step;
        let h1 = h(x1);
        if h0 == 0.0 {
            roots.push(x0);
        } else if h0 * h1 < 0.0 {
            // bisection to full precision
            let (mut lo, mut hi, mut hlo) = (x0, x1, h0);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                let hm = h(mid);
                if hm == 0.0 {
                    lo = mid;
                    hi = mid;
                    break;
                }
                if (hm < 0.0) == (hlo < 0.0) {
                    lo = mid;
                    hlo = hm;
                } else {
                    hi = mid;
                }
            }
            let r = 0.5 * (lo + hi);
            if r < lambda_max {
                roots.push(r);
            }
        }
        x0 = x1;
        h0 = h1;
    }
    roots
}

/// Radial shape `J_m(λρ) − (J_m(λ)/I_m(λ)) I_m(λρ)` at `ρ = r/a ∈ [0, 1]`.
pub fn radial_shape(m: usize, lambda: f64, rho: f64) -> f64 {
    let x = lambda * rho;
    let ratio = bessel_i_scaled(m, x) / bessel_i_scaled(m, lambda) * portable::exp(x - lambda);
    bessel_j(m, x) - bessel_j(m, lambda) * ratio
}

/// Gauss–Legendre nodes and weights on [0, 1].
fn gauss_legendre_01(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        // Newton on P_n from the Chebyshev-like initial guess
        let mut x = portable::cos(PI * (i as f64 + 0.75) / (n as f64 + 0.5));
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out.push((0.5 * (1.0 + x), 0.5 * w));
    }
    out
}

/// `∫₀¹ R(ρ)² ρ dρ` by composite Gauss–Legendre quadrature (exact to
/// round-off for the oscillation counts of any mode kept). At a root of the
/// frequency equation it equals `J_m(λ)²` ([`clamped_norm`]); this
/// quadrature is its independent check.
pub fn radial_norm(m: usize, lambda: f64) -> f64 {
    let gl = gauss_legendre_01(20);
    let panels = (lambda / 2.0).ceil().max(4.0) as usize;
    let mut s = 0.0;
    for p in 0..panels {
        let (a, b) = (p as f64 / panels as f64, (p + 1) as f64 / panels as f64);
        for &(x, w) in &gl {
            let rho = a + (b - a) * x;
            let r = radial_shape(m, lambda, rho);
            s += w * (b - a) * r * r * rho;
        }
    }
    s
}

/// `∫₀¹ R(ρ)² ρ dρ = J_m(λ)²` at a root λ of the clamped frequency
/// equation (docs/model.md §3): the Lommel integrals of `J_m(λρ)²` and
/// `I_m(λρ)²` and the cross integral
/// `∫₀¹ J_m(λρ) I_m(λρ) ρ dρ = (J_m I_m' − J_m' I_m)/2λ`, with the clamped
/// edge's `J_m'(λ) = c I_m'(λ)`, `c = J_m(λ)/I_m(λ)`, leave
/// `½[(1 − m²/λ²) + (1 + m²/λ²)] J_m(λ)²`: the cross term and the
/// derivatives cancel.
pub fn clamped_norm(m: usize, lambda: f64) -> f64 {
    let j = bessel_j(m, lambda);
    j * j
}

/// Flexural rigidity `D = E h³ / 12(1 − ν²)`, N·m.
pub fn flexural_rigidity(p: &PlateConfig) -> f64 {
    p.youngs_modulus * p.thickness.powi(3) / (12.0 * (1.0 - p.poisson_ratio * p.poisson_ratio))
}

/// The `count` lowest modes (a degenerate cos/sin pair is never split, so
/// the result may hold one more), mass-normalised, sorted by frequency.
pub fn lowest_modes(p: &PlateConfig, count: usize) -> Vec<PlateMode> {
    let D = flexural_rigidity(p);
    let rho_h = p.density * p.thickness;
    let a = p.radius;
    // grow the search range until it holds enough modes: a disc has about
    // Λ²/4 modes with λ < Λ (Weyl's law), so 2√count + 6 is just enough
    // and the 1.3× growth rarely runs
    let mut lambda_max = 2.0 * (count as f64).sqrt() + 6.0;
    let mut found: Vec<(usize, usize, f64)>;
    loop {
        found = Vec::new();
        let mut m = 0;
        loop {
            let roots = clamped_roots(m, lambda_max);
            if roots.is_empty() {
                break;
            }
            for (k, r) in roots.into_iter().enumerate() {
                found.push((m, k + 1, r));
            }
            m += 1;
        }
        let total: usize = found.iter().map(|&(m, _, _)| if m == 0 { 1 } else { 2 }).sum();
        if total >= count + 2 {
            break;
        }
        lambda_max *= 1.3;
    }
    found.sort_by(|x, y| x.2.total_cmp(&y.2));
    let mut modes = Vec::with_capacity(count + 1);
    for (m, n, lambda) in found {
        if modes.len() >= count {
            break;
        }
        let omega = lambda * lambda / (a * a) * (D / rho_h).sqrt();
        let eps = if m == 0 { 2.0 } else { 1.0 };
        let scale = 1.0 / (rho_h * a * a * clamped_norm(m, lambda) * PI * eps).sqrt();
        modes.push(PlateMode {
            m,
            n,
            lambda,
            omega,
            sin: false,
            scale,
        });
        if m > 0 {
            modes.push(PlateMode {
                m,
                n,
                lambda,
                omega,
                sin: true,
                scale,
            });
        }
    }
    modes
}

impl PlateMode {
    /// `W(x, y)` at a point of the plate (zero outside).
    pub fn shape(&self, radius: f64, x: f64, y: f64) -> f64 {
        let r = (x * x + y * y).sqrt();
        if r >= radius {
            return 0.0;
        }
        let th = portable::atan2(y, x);
        let ang = if self.sin {
            portable::sin(self.m as f64 * th)
        } else {
            portable::cos(self.m as f64 * th)
        };
        self.scale * radial_shape(self.m, self.lambda, r / radius) * ang
    }
}

/// Static transverse compliance between points p and q of the clamped
/// circular plate of radius a (its Green's function, docs/model.md §3):
/// `[|z−ζ|² ln(a²|z−ζ|²/|a² − zζ̄|²) + (a² − |z|²)(a² − |ζ|²)/a²] / 16πD`.
pub fn static_green(a: f64, D: f64, p: &Vector3<f64>, q: &Vector3<f64>) -> f64 {
    let z = C64::new(p.x, p.y);
    let zeta = C64::new(q.x, q.y);
    let d2 = (z - zeta).norm_sqr();
    let a2 = a * a;
    let log_term = if d2 == 0.0 {
        0.0
    } else {
        let den = (C64::new(a2, 0.0) - z * zeta.conj()).norm_sqr();
        d2 * portable::ln(a2 * d2 / den)
    };
    (log_term + (a2 - z.norm_sqr()) * (a2 - zeta.norm_sqr()) / a2) / (16.0 * PI * D)
}

/// The plate seen at the six bottom joints.
#[derive(Debug, Clone)]
pub struct ClampedPlate {
    /// Its description.
    pub config: PlateConfig,
    /// Flexural rigidity D, N·m.
    pub D: f64,
    /// Mass per area ρh, kg/m².
    pub rho_h: f64,
    /// The modes kept.
    pub modes: Vec<PlateMode>,
    /// Mode shapes at the joints: `phi[n][i] = W_n(A_i)`.
    pub phi: Vec<[f64; 6]>,
    /// Exact static compliance between the joints, `G_st`, m/N.
    pub static_compliance: Matrix6<f64>,
    /// Residual flexibility `R = G_st − Σ φ_n φ_nᵀ/ω_n²` (zero when switched off), m/N.
    pub residual: Matrix6<f64>,
    /// Hot-path layout of the modal sum: one term per distinct natural
    /// frequency (a cos/sin pair shares d_n, so its two outer products are
    /// added once), `(ω_n, packed upper triangle of Σ φ φᵀ padded to 24)`.
    pub(crate) terms: Vec<(f64, [f64; 24])>,
}

/// Index pairs (i ≤ j) of the packed upper triangle of a 6×6 matrix.
pub(crate) const UPPER: [(usize, usize); 21] = {
    let mut out = [(0, 0); 21];
    let mut k = 0;
    let mut i = 0;
    while i < 6 {
        let mut j = i;
        while j < 6 {
            out[k] = (i, j);
            k += 1;
            j += 1;
        }
        i += 1;
    }
    out
};

impl ClampedPlate {
    /// Computes the modal basis, G_st and R for joints `bottom`.
    pub fn new(config: &PlateConfig, bottom: &[Vector3<f64>; 6]) -> Result<Self, Error> {
        let D = flexural_rigidity(config);
        let rho_h = config.density * config.thickness;
        let modes = lowest_modes(config, config.modes);
        let phi: Vec<[f64; 6]> = modes
            .iter()
            .map(|md| std::array::from_fn(|i| md.shape(config.radius, bottom[i].x, bottom[i].y)))
            .collect();
        let mut g = Matrix6::zeros();
        for i in 0..6 {
            for j in 0..6 {
                g[(i, j)] = static_green(config.radius, D, &bottom[i], &bottom[j]);
            }
        }
        let mut residual = Matrix6::zeros();
        if config.residual_flexibility {
            residual = g;
            for (md, ph) in modes.iter().zip(&phi) {
                let w2 = md.omega * md.omega;
                for i in 0..6 {
                    for j in 0..6 {
                        residual[(i, j)] -= ph[i] * ph[j] / w2;
                    }
                }
            }
        }
        let mut terms: Vec<(f64, [f64; 24])> = Vec::new();
        for (md, ph) in modes.iter().zip(&phi) {
            let outer: [f64; 24] = std::array::from_fn(|k| if k < 21 { ph[UPPER[k].0] * ph[UPPER[k].1] } else { 0.0 });
            match terms.last_mut() {
                // the sin partner of the cos mode just added
                Some((w, acc)) if md.sin && *w == md.omega => {
                    for k in 0..24 {
                        acc[k] += outer[k];
                    }
                }
                _ => terms.push((md.omega, outer)),
            }
        }
        Ok(ClampedPlate {
            config: config.clone(),
            D,
            rho_h,
            modes,
            phi,
            static_compliance: g,
            residual,
            terms,
        })
    }

    /// Modal static compliance `Σ φ_n φ_nᵀ / ω_n²` at the joints, m/N.
    pub fn modal_static_compliance(&self) -> Matrix6<f64> {
        let mut s = Matrix6::zeros();
        for (md, ph) in self.modes.iter().zip(&self.phi) {
            for i in 0..6 {
                for j in 0..6 {
                    s[(i, j)] += ph[i] * ph[j] / (md.omega * md.omega);
                }
            }
        }
        s
    }

    /// Bare-plate transverse mobility at the joints (docs/model.md §3):
    /// `γ_b(ω) = jω [Σ_n φ_n φ_nᵀ / d_n(ω) + R]`, written into `out`.
    /// Allocation-free.
    pub fn mobility_into(&self, omega: f64, out: &mut Matrix6<C64>) {
        let eta = self.config.loss_factor;
        let mut re = [0.0; 24];
        let mut im = [0.0; 24];
        let w2 = omega * omega;
        for (wn, o) in &self.terms {
            let wn2 = wn * wn;
            let (dr, di) = match self.config.damping_model {
                DampingModel::Viscous => (wn2 - w2, eta * wn * omega),
                DampingModel::Hysteretic => (wn2 - w2, eta * wn2),
            };
            // 1/d_n
            let s = 1.0 / (dr * dr + di * di);
            let (ir, ii) = (dr * s, -di * s);
            for k in 0..24 {
                re[k] += ir * o[k];
                im[k] += ii * o[k];
            }
        }
        let jw = C64::new(0.0, omega);
        for (k, &(i, j)) in UPPER.iter().enumerate() {
            let v = jw * C64::new(re[k] + self.residual[(i, j)], im[k]);
            out[(i, j)] = v;
            out[(j, i)] = v;
        }
    }
}
