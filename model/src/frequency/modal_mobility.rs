//! The mobility of a modal foundation (docs/foundations.md): the joints
//! move in three directions, `v_A = γ₃ F_A` with the 18×18
//!
//! `γ₃(ω) = jω [Σ_r φ_r φ_rᵀ / d_r(ω) + R]`, `d_r = ω_r² − ω² + 2jζ_r ω_r ω`,
//!
//! (the plate's Eq. 28 with the joints' three translations: φ_r the
//! mass-normalised shape at the joints, R the residual flexibility). A
//! limb pushes its bottom joint with `f_i S_i` and its elongation takes
//! `S_i · v_A,i`, so the limbs see the projection `D γ₃ Dᵀ` (6×6, row i of
//! D is S_iᵀ at joint i's three columns) — the plate's `γ_ax = D γ D` with
//! the in-plane motion in it. Without joint masses that projection is
//! summed directly over the projected shapes `ψ_r,i = S_i · φ_r(A_i)`
//! (21 products per mode, as the plate's); with joint masses the 18×18
//! `γ₃ = (I + jω γ₃,b M)⁻¹ γ₃,b` is formed first, M the masses in all three
//! directions.

use crate::C64;
use crate::error::Error;
use crate::kernels::{Kernels, MODAL_FREQS, ModalForces, ModalRows, Reciprocals};
use crate::modal_foundation::{JOINT_DOFS, M18, ModalData};
use crate::plate::UPPER;
use nalgebra::{Matrix6, SMatrix, Vector3, Vector6};

/// An 18×18 complex matrix over the joints' directions.
pub type C18 = SMatrix<C64, JOINT_DOFS, JOINT_DOFS>;

const J: C64 = C64::new(0.0, 1.0);

/// The modal foundation as the model evaluates it.
#[derive(Debug, Clone)]
pub struct ModalFoundation {
    /// The modal data at the joints.
    pub data: ModalData,
    /// `R = G_st − Σ φ φᵀ/ω_r²` (zero without a static compliance), m/N.
    pub residual: M18,
}

impl ModalFoundation {
    /// The foundation of `data`.
    pub fn new(data: &ModalData) -> ModalFoundation {
        ModalFoundation {
            residual: data.residual(),
            data: data.clone(),
        }
    }

    /// The residual as the foundation component takes it (the joints'
    /// 18 directions as DOFs on it, [`crate::components::FoundationComponent`]):
    /// `None` where it is round-off — its largest entry below 1e-9 of the
    /// joints' largest static compliance — else the stiffness `R⁻¹` of its
    /// symmetric part, which must be positive definite with a condition
    /// number below 1e12; an error names `foundation.static_compliance`
    /// otherwise.
    pub fn residual_stiffness(&self) -> Result<Option<M18>, Error> {
        let r = (self.residual + self.residual.transpose()) * 0.5;
        let modal = (0..JOINT_DOFS)
            .map(|a| {
                let own: f64 = (0..self.data.omega.len())
                    .map(|m| {
                        let p = self.data.shapes[m][a / 3][a % 3];
                        p * p / (self.data.omega[m] * self.data.omega[m])
                    })
                    .sum();
                own + r[(a, a)]
            })
            .fold(0.0, f64::max);
        let seen = (
            "at the joints' 18 directions",
            "the joints as DOFs of their own (the foundation component, the time domain with joint masses)",
            "in every direction",
        );
        Ok(residual_spring(r.as_slice(), JOINT_DOFS, modal, seen)?.map(|k| M18::from_column_slice(&k)))
    }

    /// `d_r(ω)` of mode r.
    fn denominator(&self, r: usize, omega: f64) -> C64 {
        let wn = self.data.omega[r];
        C64::new(wn * wn - omega * omega, 2.0 * self.data.zeta[r] * wn * omega)
    }

    /// The bare foundation's 18×18 mobility `γ₃,b(ω)` (module docs).
    pub fn mobility(&self, omega: f64) -> C18 {
        let mut g = self.residual.map(|x| C64::new(x, 0.0));
        for (r, phi) in self.data.shapes.iter().enumerate() {
            let inv = 1.0 / self.denominator(r, omega);
            for a in 0..JOINT_DOFS {
                let pa = phi[a / 3][a % 3] * inv;
                for b in 0..JOINT_DOFS {
                    g[(a, b)] += pa * phi[b / 3][b % 3];
                }
            }
        }
        g * (J * omega)
    }

    /// The mobility with joint masses `mass` (kg, each in x, y and z):
    /// `γ₃ = (I + jω γ₃,b M)⁻¹ γ₃,b`.
    pub fn mobility_with_masses(&self, omega: f64, mass: &[f64; 6]) -> Result<C18, Error> {
        let gb = self.mobility(omega);
        let mut a = C18::identity();
        for i in 0..JOINT_DOFS {
            for j in 0..JOINT_DOFS {
                a[(i, j)] += J * omega * gb[(i, j)] * mass[j / 3];
            }
        }
        a.lu().solve(&gb).ok_or_else(|| {
            Error::field(
                "foundation",
                format!(
                    "the foundation with its joint masses is singular at {} Hz",
                    omega / (2.0 * std::f64::consts::PI)
                ),
            )
        })
    }
}

/// The modal foundation projected on one isolator's limb directions, laid
/// out for the sums over the modes (each row contiguous over the modes).
#[derive(Debug, Clone)]
pub struct Projected {
    /// Number of modes N.
    n: usize,
    /// ω_r², and 2ζ_r ω_r (so that `Im d_r = (2ζ_r ω_r) ω`).
    wn2: Vec<f64>,
    damp: Vec<f64>,
    /// The 21 products `ψ_r,i ψ_r,j` (i ≤ j, [`UPPER`]'s order), 21 × N.
    outer: Vec<f64>,
    /// ψ (`ψ_r,i = S_i · φ_r(A_i)`), 6 × N.
    psi: Vec<f64>,
    /// φ at the joints' 18 directions, 18 × N.
    phi: Vec<f64>,
    /// `D R Dᵀ`, m/N.
    residual: Matrix6<f64>,
    /// `R Dᵀ` (18×6), m/N.
    residual_columns: SMatrix<f64, JOINT_DOFS, 6>,
    /// The limb directions S_i.
    pub directions: [Vector3<f64>; 6],
    /// D ([`d_matrix`]) as complex numbers, for the 18×18 path.
    pub(crate) d: SMatrix<C64, 6, JOINT_DOFS>,
    kernels: Kernels,
}

impl Projected {
    fn rows(&self) -> ModalRows<'_> {
        ModalRows {
            n: self.n,
            wn2: &self.wn2,
            damp: &self.damp,
            outer: &self.outer,
            psi: &self.psi,
            phi: &self.phi,
        }
    }

    /// The projection of `f` on the limb directions `s`.
    pub fn new(f: &ModalFoundation, s: &[Vector3<f64>; 6]) -> Projected {
        let d = &f.data;
        let n = d.omega.len();
        let psi_r: Vec<[f64; 6]> = d
            .shapes
            .iter()
            .map(|phi| std::array::from_fn(|i| s[i].dot(&phi[i])))
            .collect();
        let mut outer = vec![0.0; 21 * n];
        let mut psi = vec![0.0; 6 * n];
        let mut phi = vec![0.0; JOINT_DOFS * n];
        for r in 0..n {
            for (k, &(i, j)) in UPPER.iter().enumerate() {
                outer[k * n + r] = psi_r[r][i] * psi_r[r][j];
            }
            for i in 0..6 {
                psi[i * n + r] = psi_r[r][i];
            }
            for a in 0..JOINT_DOFS {
                phi[a * n + r] = d.shapes[r][a / 3][a % 3];
            }
        }
        let dm = d_matrix(s);
        let residual_columns = f.residual * dm.transpose();
        Projected {
            n,
            wn2: d.omega.iter().map(|w| w * w).collect(),
            damp: d.omega.iter().zip(&d.zeta).map(|(w, z)| 2.0 * z * w).collect(),
            outer,
            psi,
            phi,
            residual: dm * residual_columns,
            residual_columns,
            directions: *s,
            d: dm.map(|x| C64::new(x, 0.0)),
            kernels: Kernels::detect(),
        }
    }

    /// Number of modes N.
    pub fn n_modes(&self) -> usize {
        self.n
    }

    /// `ψ_r,i = S_i · φ_r(A_i)`: mode r's displacement of joint i along
    /// limb i's axis.
    pub fn psi(&self, i: usize, r: usize) -> f64 {
        self.psi[i * self.n + r]
    }

    /// Each mode's `(ω_r², 2ζ_r ω_r)`.
    pub fn modes(&self) -> Vec<(f64, f64)> {
        self.wn2.iter().copied().zip(self.damp.iter().copied()).collect()
    }

    /// Mode r's shape at joint direction a (x, y, z of A1, then A2, …).
    pub fn phi(&self, a: usize, r: usize) -> f64 {
        self.phi[a * self.n + r]
    }

    /// The residual flexibility along the limbs, `D R Dᵀ` (6×6), m/N.
    pub fn axial_residual(&self) -> &Matrix6<f64> {
        &self.residual
    }

    /// The residual along the limbs as the time domain takes it: `None`
    /// where it is round-off — its largest entry below 1e-9 of the joints'
    /// static compliance along the limbs (a static compliance that is the
    /// kept modes' own sum leaves only that) — else its stiffness
    /// `(D R Dᵀ)⁻¹`, of the symmetric part, which must be positive definite
    /// with a condition number below 1e12 (a spring in series with each
    /// limb); an error names `foundation.static_compliance` otherwise.
    pub fn residual_stiffness(&self) -> Result<Option<Matrix6<f64>>, Error> {
        let r = (self.residual + self.residual.transpose()) * 0.5;
        let modal = (0..6)
            .map(|i| {
                (0..self.n)
                    .map(|m| self.psi(i, m) * self.psi(i, m) / self.wn2[m])
                    .sum::<f64>()
                    + r[(i, i)]
            })
            .fold(0.0, f64::max);
        let seen = ("along the limbs, D R Dᵀ,", "the time domain", "along the limbs");
        Ok(residual_spring(r.as_slice(), 6, modal, seen)?.map(|k| Matrix6::from_column_slice(&k)))
    }

    /// `R Dᵀ` (18×6), m/N: the joints' residual displacements under unit
    /// forces along the limbs.
    pub fn residual_columns(&self) -> &SMatrix<f64, JOINT_DOFS, 6> {
        &self.residual_columns
    }

    /// `D γ₃ Dᵀ` without joint masses (module docs); the same bits as a
    /// lane of [`Projected::axial4`] at ω (allocates the modes'
    /// reciprocals: a sweep takes [`crate::system::Model::solve_each`]).
    pub fn axial(&self, omega: f64) -> Matrix6<C64> {
        let [a, ..] = self.axial4(&[omega; MODAL_FREQS], &mut Reciprocals::default());
        a
    }

    /// [`Projected::axial`] at four frequencies in one pass over the modes
    /// (each lane's bits its own); the modes' `1/d_r` stay in `recip` for
    /// [`Projected::joint_velocities4`] at the same frequencies.
    pub(crate) fn axial4(&self, omega: &[f64; MODAL_FREQS], recip: &mut Reciprocals) -> [Matrix6<C64>; MODAL_FREQS] {
        let (re, im) = self.kernels.modal_axial4(&self.rows(), omega, recip);
        std::array::from_fn(|l| {
            let jw = C64::new(0.0, omega[l]);
            let mut out = Matrix6::zeros();
            for (k, &(i, j)) in UPPER.iter().enumerate() {
                let v = jw * C64::new(re[k][l] + self.residual[(i, j)], im[k][l]);
                out[(i, j)] = v;
                out[(j, i)] = v;
            }
            out
        })
    }

    /// The joints' velocities `v_A = γ₃ Dᵀ f` under the limbs' bottom
    /// forces `f` (along S_i), without joint masses; the same bits as a
    /// lane of [`Projected::joint_velocities4`] (allocates, as
    /// [`Projected::axial`]).
    pub fn joint_velocities(&self, omega: f64, force: &Vector6<C64>) -> [Vector3<C64>; 6] {
        let w = [omega; MODAL_FREQS];
        let mut recip = Reciprocals::default();
        self.axial4(&w, &mut recip);
        let [v, ..] = self.joint_velocities4(&w, &recip, &[*force; MODAL_FREQS], false);
        v
    }

    /// [`Projected::joint_velocities`] at four frequencies in one pass over
    /// the modes, `force[l]` at `omega[l]`, `recip` from
    /// [`Projected::axial4`] at these frequencies; with `transverse` only
    /// the z components (x and y left 0).
    pub(crate) fn joint_velocities4(
        &self,
        omega: &[f64; MODAL_FREQS],
        recip: &Reciprocals,
        force: &[Vector6<C64>; MODAL_FREQS],
        transverse: bool,
    ) -> [[Vector3<C64>; 6]; MODAL_FREQS] {
        let f = ModalForces {
            re: std::array::from_fn(|i| std::array::from_fn(|l| force[l][i].re)),
            im: std::array::from_fn(|i| std::array::from_fn(|l| force[l][i].im)),
        };
        let (re, im) = self.kernels.modal_velocity4(&self.rows(), recip, &f, transverse);
        std::array::from_fn(|l| {
            let rf = self.residual_columns.map(|x| C64::new(x, 0.0)) * force[l];
            let jw = C64::new(0.0, omega[l]);
            std::array::from_fn(|i| {
                Vector3::from_fn(|k, _| {
                    let a = 3 * i + k;
                    if transverse && k != 2 {
                        C64::new(0.0, 0.0)
                    } else {
                        jw * (C64::new(re[a][l], im[a][l]) + rf[a])
                    }
                })
            })
        })
    }
}

/// The spring of a symmetric residual compliance `r` (`n × n`, column
/// major, m/N), as the time domain takes it: `None` where it is round-off —
/// its largest entry below 1e-9 of `scale`, the joints' largest static
/// compliance in the same directions — else `r⁻¹` (column major), which
/// needs `r` positive definite with a condition number below 1e12; an error
/// names `foundation.static_compliance` otherwise, saying where the
/// residual was seen, for what, and where it must be positive (`seen`).
fn residual_spring(r: &[f64], n: usize, scale: f64, seen: (&str, &str, &str)) -> Result<Option<Vec<f64>>, Error> {
    let r = nalgebra::DMatrix::from_column_slice(n, n, r);
    if r.amax() <= 1e-9 * scale {
        return Ok(None);
    }
    let (at, purpose, positive) = seen;
    let eig = r.clone().symmetric_eigenvalues();
    let (lo, hi) = (eig.min(), eig.max());
    if lo.is_nan() || lo <= 1e-12 * hi {
        return Err(Error::field(
            "foundation.static_compliance",
            format!(
                "the residual compliance {at} is not positive definite enough for {purpose} (eigenvalues {lo:.3e} to \
                 {hi:.3e} m/N): give a static compliance whose residual is positive {positive}, or \
                 static_compliance = \"none\""
            ),
        ));
    }
    let k = r.cholesky().map(|c| c.inverse()).ok_or_else(|| {
        Error::field(
            "foundation.static_compliance",
            format!("the residual compliance {at} has no Cholesky factor"),
        )
    })?;
    Ok(Some(k.as_slice().to_vec()))
}

/// D (6×18): row i is S_iᵀ at joint i's three columns.
pub fn d_matrix(s: &[Vector3<f64>; 6]) -> SMatrix<f64, 6, JOINT_DOFS> {
    let mut d = SMatrix::<f64, 6, JOINT_DOFS>::zeros();
    for i in 0..6 {
        for k in 0..3 {
            d[(i, 3 * i + k)] = s[i][k];
        }
    }
    d
}
