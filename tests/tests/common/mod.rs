//! What several integration tests share: the exact held-input solution of
//! the isolator from M, C, K in second-order coordinates — an independent
//! reference for the FMUs' modal stepping.

#![allow(dead_code)]

use isolator_model::statespace::Realisation;
use isolator_model::{IsolatorConfig, Model};
use nalgebra::{DMatrix, DVector};

/// The exact step over `h` of `M q̈ + C q̇ + K q = B u` under a source
/// wrench held or ramping: `x = (q, q̇)` by the matrix exponential of the
/// augmented system over `[x; u; u̇]` (no modal form, no massless-joint
/// elimination).
pub struct Exact {
    /// Number of DOFs of q.
    pub n: usize,
    phi: DMatrix<f64>,
    gam: DMatrix<f64>,
    /// The response to a unit ramp of the wrench over the step.
    ramp: DMatrix<f64>,
    /// The realisation's matrices (L, Wq, k, c, d for the outputs).
    pub real: Realisation,
}

/// The physical quantities of a state x = (q, q̇).
pub struct Values {
    /// q and q̇.
    pub q: Vec<f64>,
    /// q̇.
    pub qd: Vec<f64>,
    /// Limb elongations.
    pub e: Vec<f64>,
    /// Axial forces `k e + c ė`.
    pub f: Vec<f64>,
    /// Transverse joint velocities.
    pub vc: Vec<f64>,
    /// Transverse joint forces `S_z f`.
    pub fc: Vec<f64>,
}

impl Exact {
    /// The isolator of `cfg`, step `h`.
    pub fn new(cfg: &IsolatorConfig, h: f64) -> Exact {
        let real = Realisation::new(&Model::new(cfg).unwrap()).unwrap();
        let n = real.M.nrows();
        let minv = real.M.clone().try_inverse().unwrap();
        // [x; u; r] with u̇ = r: the wrench u and its rate r
        let mut m = DMatrix::zeros(2 * n + 12, 2 * n + 12);
        m.view_mut((0, n), (n, n)).copy_from(&DMatrix::identity(n, n));
        m.view_mut((n, 0), (n, n)).copy_from(&(-&minv * &real.K));
        m.view_mut((n, n), (n, n)).copy_from(&(-&minv * &real.C));
        m.view_mut((n, 2 * n), (n, 6))
            .copy_from(&(&minv * real.Bq.columns(0, 6)));
        m.view_mut((2 * n, 2 * n + 6), (6, 6))
            .copy_from(&DMatrix::identity(6, 6));
        let e = (m * h).exp();
        Exact {
            n,
            phi: e.view((0, 0), (2 * n, 2 * n)).into_owned(),
            gam: e.view((0, 2 * n), (2 * n, 6)).into_owned(),
            ramp: e.view((0, 2 * n + 6), (2 * n, 6)).into_owned(),
            real,
        }
    }

    /// One step from `x` under the held wrench `u`.
    pub fn step(&self, x: &DVector<f64>, u: &[f64; 6]) -> DVector<f64> {
        &self.phi * x + &self.gam * DVector::from_row_slice(u)
    }

    /// One step from `x` under the wrench `u + r τ` (first-order hold).
    pub fn step_ramp(&self, x: &DVector<f64>, u: &[f64; 6], r: &[f64; 6]) -> DVector<f64> {
        self.step(x, u) + &self.ramp * DVector::from_row_slice(r)
    }

    /// The physical quantities of `x`.
    pub fn values(&self, x: &DVector<f64>) -> Values {
        let n = self.n;
        let r = &self.real;
        let (q, qd) = (x.rows(0, n), x.rows(n, n));
        let e = &r.L * q;
        let ed = &r.L * qd;
        let vc = &r.Wq * qd;
        let f: Vec<f64> = (0..6).map(|i| r.k[i] * e[i] + r.c[i] * ed[i]).collect();
        Values {
            q: q.iter().copied().collect(),
            qd: qd.iter().copied().collect(),
            e: e.iter().copied().collect(),
            fc: (0..6).map(|i| r.d[i] * f[i]).collect(),
            f,
            vc: vc.iter().copied().collect(),
        }
    }
}
