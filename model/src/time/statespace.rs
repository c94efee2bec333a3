//! The time-domain realisation of the same system (docs/model.md §5): M, C, K
//! over `q = [q_S; η; w]`, the first-order form with massless joint DOFs
//! eliminated exactly, its frequency response (which equals §4's), and the
//! natural frequencies and damping ratios of the plate and the coupled
//! system.

#![allow(non_snake_case)]

use crate::C64;
use crate::config::DampingModel;
use crate::error::Error;
use crate::system::{Foundation, LimbModel, Model};
use nalgebra::{DMatrix, DVector, Vector6};
use std::f64::consts::PI;

/// Number of inputs `u = [F_S (6); F_plate (6)]`: the source wrench at c and
/// external transverse forces on the plate at the joints.
pub const N_INPUTS: usize = 12;

/// Number of outputs `y = [v_S (6); f (6); v_C (6); F_C (6)]`.
pub const N_OUTPUTS: usize = 24;

/// The linear system `M q̈ + C q̇ + K q = Bq u` and its first-order form
/// `ẋ = A x + B u`, `q = Pq x`, `q̇ = Vx x + Vu u`.
#[derive(Debug, Clone)]
pub struct Realisation {
    /// Mass matrix over q (docs/model.md §5).
    pub M: DMatrix<f64>,
    /// Damping matrix over q.
    pub C: DMatrix<f64>,
    /// Stiffness matrix over q.
    pub K: DMatrix<f64>,
    /// Input matrix over q (u → generalised forces).
    pub Bq: DMatrix<f64>,
    /// Limb elongations `e = L q`.
    pub L: DMatrix<f64>,
    /// Transverse joint displacements `w = Wq q`.
    pub Wq: DMatrix<f64>,
    /// First-order state matrix.
    pub A: DMatrix<f64>,
    /// First-order input matrix.
    pub B: DMatrix<f64>,
    /// `q = Pq x`.
    pub Pq: DMatrix<f64>,
    /// `q̇ = Vx x + Vu u`.
    pub Vx: DMatrix<f64>,
    /// `q̇ = Vx x + Vu u`.
    pub Vu: DMatrix<f64>,
    /// Limb stiffnesses.
    pub k: [f64; 6],
    /// Limb dampings.
    pub c: [f64; 6],
    /// The limb's force on the foundation per unit axial force in the
    /// joint rows (`F_C = D f`, `e = J_S q_S − D w`): `S_iz` on the plate
    /// (the joint rows are transverse), 1 on a modal foundation (the joint
    /// rows are along the limb: `w_i = S_i · u_A,i`, `F_C,i = f_i`).
    pub d: [f64; 6],
    /// Foundation modes in q.
    pub n_modes: usize,
    /// Joint DOFs in q: 6 with the plate's residual flexibility or a modal
    /// residual with massless joints (along the limbs), 18 with a modal
    /// residual and joint masses, else 0.
    pub n_joint: usize,
    /// With the preload stiffness: the transverse forces it adds on the
    /// plate at the joints, `F_C,g = −K_g[w, ·] [q_S; w]` over q (6 × n).
    pub preload_force: Option<DMatrix<f64>>,
    /// The plate's modes as oscillators in A (the tail of the structured
    /// modal form, docs/model.md §5).
    pub(crate) oscillators: Vec<crate::structured::Oscillator>,
}

/// `[q_S; w] = E q`: the source's coordinates and the transverse joint
/// displacements `w = Wq q` (12 × n).
fn preload_map(Wq: &DMatrix<f64>) -> DMatrix<f64> {
    let n = Wq.ncols();
    let mut E = DMatrix::zeros(12, n);
    for a in 0..6 {
        E[(a, a)] = 1.0;
    }
    E.rows_mut(6, 6).copy_from(Wq);
    E
}

/// One natural mode of a damped system.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pole {
    /// The eigenvalue s, 1/s.
    pub s: C64,
    /// Undamped natural frequency |s|/2π, Hz.
    pub frequency_hz: f64,
    /// Damping ratio −Re(s)/|s|.
    pub damping_ratio: f64,
}

impl Realisation {
    /// Builds M, C, K of docs/model.md §5 and the first-order form. Rejects what
    /// has no finite-dimensional LTI realisation: rod limbs, a tabulated
    /// foundation, hysteretic plate damping, a massless joint whose limb
    /// has no damper (its DOF would be algebraic), and on a modal foundation
    /// the preload stiffness (frequency domain only there) and a massless
    /// joint among massive ones with a residual.
    pub fn new(model: &Model) -> Result<Self, Error> {
        for (i, l) in model.limbs.iter().enumerate() {
            if let LimbModel::Rod { .. } = l.model {
                return Err(Error::field(
                    format!("limbs.mass[{i}]"),
                    "rod limbs (distributed mass) have no time-domain realisation here; use mass = 0",
                ));
            }
        }
        let k: [f64; 6] = std::array::from_fn(|i| model.limbs[i].stiffness);
        let c: [f64; 6] = std::array::from_fn(|i| model.limbs[i].damping);
        let (n_modes, n_joint, foundation, d) = match &model.foundation {
            Foundation::Rigid => (0, 0, None, model.d),
            Foundation::Plate(p) => {
                if p.config.damping_model == DampingModel::Hysteretic {
                    return Err(Error::field(
                        "foundation.damping_model",
                        "hysteretic damping has no time-domain realisation; use \"viscous\"",
                    ));
                }
                let nj = if p.config.residual_flexibility { 6 } else { 0 };
                (p.modes.len(), nj, Some(plate_matrices(p, &model.joint_mass)?), model.d)
            }
            Foundation::Tabulated(_) => {
                return Err(Error::field(
                    "foundation.kind",
                    "a tabulated foundation has no time-domain realisation; use \"clamped-plate\", \"modal\" or \"rigid\"",
                ));
            }
            Foundation::Modal(m) => {
                if model.preload.is_some() {
                    return Err(Error::field(
                        "limbs.preload_stiffness",
                        "the preload's geometric stiffness on a modal foundation is in the frequency domain only \
                         (its forces act across the limbs, on the joints' motion in all three directions, which \
                         the whole system's joint outputs, along the limbs, do not carry); remove it for the time \
                         domain and the whole-system FMU",
                    ));
                }
                let p = model
                    .projected()
                    .ok_or_else(|| Error::field("foundation.kind", "not projected"))?;
                let fm = modal_matrices(m, p, &model.joint_mass)?;
                let nj = fm.M.nrows() - p.n_modes();
                // the limbs see the joints' displacements along their axes
                (p.n_modes(), nj, Some(fm), [1.0; 6])
            }
        };
        let n = 6 + n_modes + n_joint;
        let (e0, w0) = (6, 6 + n_modes);
        let mut M = DMatrix::zeros(n, n);
        let mut Kp = DMatrix::zeros(n, n); // plate part
        let mut Cp = DMatrix::zeros(n, n);
        let mut L = DMatrix::zeros(6, n);
        let mut Wq = DMatrix::zeros(6, n);
        let mut Bq = DMatrix::zeros(n, N_INPUTS);
        for a in 0..6 {
            M[(a, a)] = model.source.M[(a, a)];
            Bq[(a, a)] = 1.0;
            for b in 0..6 {
                L[(a, b)] = model.J_S[(a, b)];
            }
        }
        if let Some(pm) = &foundation {
            // the foundation with its joint masses over [η; w], placed after
            // q_S; the limbs pull on the joints: e = J_S q_S − D w (or
            // − D Φ_J η; on a modal foundation D = I and w, Φ_J along the limbs)
            let np = pm.M.nrows();
            M.view_mut((e0, e0), (np, np)).copy_from(&pm.M);
            Kp.view_mut((e0, e0), (np, np)).copy_from(&pm.K);
            Cp.view_mut((e0, e0), (np, np)).copy_from(&pm.C);
            Wq.view_mut((0, e0), (6, np)).copy_from(&pm.Wq);
            Bq.view_mut((e0, 6), (np, 6)).copy_from(&pm.Bq);
            for i in 0..6 {
                for j in 0..np {
                    L[(i, e0 + j)] = -d[i] * pm.Wq[(i, j)];
                }
            }
        }
        let kd = DMatrix::from_diagonal(&DVector::from_row_slice(&k));
        let cd = DMatrix::from_diagonal(&DVector::from_row_slice(&c));
        let mut K = L.transpose() * kd * &L + Kp;
        let C = L.transpose() * cd * &L + Cp;
        // the preload's geometric stiffness over [q_S; w] (docs/model.md §3.1)
        let E = preload_map(&Wq);
        let preload = model
            .preload
            .as_ref()
            .map(|kg| DMatrix::from_fn(12, 12, |i, j| kg[(i, j)]));
        if let Some(kg) = &preload {
            K += E.transpose() * kg * &E;
        }

        // split q into DOFs with inertia (a) and massless joint DOFs (b)
        let b_idx: Vec<usize> = (0..n).filter(|&i| M[(i, i)] == 0.0).collect();
        let a_idx: Vec<usize> = (0..n).filter(|&i| M[(i, i)] != 0.0).collect();
        for &i in &b_idx {
            let j = i - w0;
            if C[(i, i)] <= 0.0 {
                return Err(Error::field(
                    format!("limbs.damping[{j}]"),
                    format!(
                        "joint A{} has no mass and limb {} no damper: its DOF would be algebraic; \
                         give the limb damping or the joint a mass",
                        j + 1,
                        j + 1
                    ),
                ));
            }
        }
        let (na, nb) = (a_idx.len(), b_idx.len());
        let sub = |X: &DMatrix<f64>, r: &[usize], cidx: &[usize]| {
            DMatrix::from_fn(r.len(), cidx.len(), |i, j| X[(r[i], cidx[j])])
        };
        let Maa = sub(&M, &a_idx, &a_idx);
        let Caa = sub(&C, &a_idx, &a_idx);
        let Cab = sub(&C, &a_idx, &b_idx);
        let Cba = sub(&C, &b_idx, &a_idx);
        let Cbb = sub(&C, &b_idx, &b_idx);
        let Kaa = sub(&K, &a_idx, &a_idx);
        let Kab = sub(&K, &a_idx, &b_idx);
        let Kba = sub(&K, &b_idx, &a_idx);
        let Kbb = sub(&K, &b_idx, &b_idx);
        let all: Vec<usize> = (0..N_INPUTS).collect();
        let Ba = sub(&Bq, &a_idx, &all);
        let Bb = sub(&Bq, &b_idx, &all);
        // Cbb is diagonal and positive (checked above)
        let Cbb_inv = DMatrix::from_fn(nb, nb, |i, j| if i == j { 1.0 / Cbb[(i, i)] } else { 0.0 });
        // q̇_b = Cbb⁻¹ (Bb u − Cba v_a − Kba q_a − Kbb q_b)
        let qb_qa = -(&Cbb_inv * &Kba);
        let qb_va = -(&Cbb_inv * &Cba);
        let qb_qb = -(&Cbb_inv * &Kbb);
        let qb_u = &Cbb_inv * &Bb;
        let minv = mass_solver(&Maa)
            .ok_or_else(|| Error::field("foundation.joint_masses", "the mass matrix is not positive definite"))?;
        // state x = [q_a; v_a; q_b]
        let nx = 2 * na + nb;
        let mut A = DMatrix::zeros(nx, nx);
        let mut B = DMatrix::zeros(nx, N_INPUTS);
        for i in 0..na {
            A[(i, na + i)] = 1.0;
        }
        // v̇_a = M⁻¹(Ba u − Caa v_a − Cab q̇_b − Kaa q_a − Kab q_b)
        let acc_qa = -(&Kaa + &Cab * &qb_qa);
        let acc_va = -(&Caa + &Cab * &qb_va);
        let acc_qb = -(&Kab + &Cab * &qb_qb);
        let acc_u = &Ba - &Cab * &qb_u;
        A.view_mut((na, 0), (na, na)).copy_from(&minv(acc_qa));
        A.view_mut((na, na), (na, na)).copy_from(&minv(acc_va));
        A.view_mut((na, 2 * na), (na, nb)).copy_from(&minv(acc_qb));
        B.view_mut((na, 0), (na, N_INPUTS)).copy_from(&minv(acc_u));
        A.view_mut((2 * na, 0), (nb, na)).copy_from(&qb_qa);
        A.view_mut((2 * na, na), (nb, na)).copy_from(&qb_va);
        A.view_mut((2 * na, 2 * na), (nb, nb)).copy_from(&qb_qb);
        B.view_mut((2 * na, 0), (nb, N_INPUTS)).copy_from(&qb_u);
        let oscillators = match &foundation {
            Some(fm) => fm
                .modes
                .iter()
                .enumerate()
                .filter_map(|(m, &(k, c))| {
                    let r = a_idx.iter().position(|&i| i == e0 + m)?;
                    Some(crate::structured::Oscillator {
                        pos: r,
                        vel: na + r,
                        k,
                        c,
                    })
                })
                .collect(),
            None => Vec::new(),
        };
        let mut Pq = DMatrix::zeros(n, nx);
        let mut Vx = DMatrix::zeros(n, nx);
        let mut Vu = DMatrix::zeros(n, N_INPUTS);
        for (r, &i) in a_idx.iter().enumerate() {
            Pq[(i, r)] = 1.0;
            Vx[(i, na + r)] = 1.0;
        }
        for (r, &i) in b_idx.iter().enumerate() {
            Pq[(i, 2 * na + r)] = 1.0;
            for j in 0..na {
                Vx[(i, j)] = qb_qa[(r, j)];
                Vx[(i, na + j)] = qb_va[(r, j)];
            }
            for j in 0..nb {
                Vx[(i, 2 * na + j)] = qb_qb[(r, j)];
            }
            for j in 0..N_INPUTS {
                Vu[(i, j)] = qb_u[(r, j)];
            }
        }
        Ok(Realisation {
            M,
            C,
            K,
            Bq,
            L,
            Wq,
            A,
            B,
            Pq,
            Vx,
            Vu,
            k,
            c,
            d,
            n_modes,
            n_joint,
            preload_force: preload.map(|kg| -(kg.rows(6, 6) * &E)),
            oscillators,
        })
    }

    /// Number of first-order states.
    pub fn n_states(&self) -> usize {
        self.A.nrows()
    }

    /// M and K where every DOF has inertia (the state is `[q; q̇]`): the
    /// undamped problem whose natural frequencies start the structured
    /// modal form's iteration.
    pub(crate) fn undamped(&self) -> Option<(&DMatrix<f64>, &DMatrix<f64>)> {
        (self.A.nrows() == 2 * self.M.nrows()).then_some((&self.M, &self.K))
    }

    /// Output matrices of `y = Cy x + Dy u`, y = [v_S; f; v_C; F_C]
    /// (docs/model.md §5: `f = diag(k) e + diag(c) ė`, `v_C = ẇ`, `F_C = D f`,
    /// with the preload stiffness `+ F_C,g`).
    pub fn output_matrices(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let nx = self.n_states();
        let kd = DMatrix::from_diagonal(&DVector::from_row_slice(&self.k));
        let cd = DMatrix::from_diagonal(&DVector::from_row_slice(&self.c));
        let Ex = &self.L * &self.Pq;
        let Edx = &self.L * &self.Vx;
        let Edu = &self.L * &self.Vu;
        let fx = &kd * Ex + &cd * Edx;
        let fu = &cd * Edu;
        let mut Cy = DMatrix::zeros(N_OUTPUTS, nx);
        let mut Dy = DMatrix::zeros(N_OUTPUTS, N_INPUTS);
        Cy.view_mut((0, 0), (6, nx)).copy_from(&self.Vx.rows(0, 6));
        Dy.view_mut((0, 0), (6, N_INPUTS)).copy_from(&self.Vu.rows(0, 6));
        Cy.view_mut((6, 0), (6, nx)).copy_from(&fx);
        Dy.view_mut((6, 0), (6, N_INPUTS)).copy_from(&fu);
        Cy.view_mut((12, 0), (6, nx)).copy_from(&(&self.Wq * &self.Vx));
        Dy.view_mut((12, 0), (6, N_INPUTS)).copy_from(&(&self.Wq * &self.Vu));
        let dd = DMatrix::from_diagonal(&DVector::from_row_slice(&self.d));
        let mut fc = &dd * &fx;
        if let Some(g) = &self.preload_force {
            fc += g * &self.Pq;
        }
        Cy.view_mut((18, 0), (6, nx)).copy_from(&fc);
        Dy.view_mut((18, 0), (6, N_INPUTS)).copy_from(&(&dd * &fu));
        (Cy, Dy)
    }

    /// Frequency response `Y(jω) = Cy (jωI − A)⁻¹ B + Dy` (24 × 12) at `f_hz`.
    pub fn frequency_response(&self, f_hz: f64) -> Result<DMatrix<C64>, Error> {
        let omega = Model::omega(f_hz)?;
        let nx = self.n_states();
        let mut sys = self.A.map(|a| C64::new(-a, 0.0));
        for i in 0..nx {
            sys[(i, i)] += C64::new(0.0, omega);
        }
        let x = sys
            .lu()
            .solve(&self.B.map(|b| C64::new(b, 0.0)))
            .ok_or_else(|| Error::field("frequency", format!("jω is a pole at {f_hz} Hz")))?;
        let (Cy, Dy) = self.output_matrices();
        Ok(Cy.map(|v| C64::new(v, 0.0)) * x + Dy.map(|v| C64::new(v, 0.0)))
    }

    /// Poles of the coupled system: eigenvalues of A with Im ≥ 0, sorted by
    /// frequency (complex pairs appear once; real poles have frequency |s|/2π
    /// and damping ratio 1).
    pub fn poles(&self) -> Result<Vec<Pole>, Error> {
        let n = self.A.nrows();
        let ev = nalgebra::linalg::Schur::try_new(self.A.clone(), f64::EPSILON, 30 * n.max(1))
            .ok_or_else(|| {
                Error::field(
                    "",
                    "the poles do not converge: the model's time scales span more than double precision (a \
                     stiffness, damping, mass or modulus many decades from the others)",
                )
            })?
            .complex_eigenvalues();
        let mut out: Vec<Pole> = ev
            .iter()
            .filter(|s| s.im >= -1e-9 * crate::portable::norm(**s).max(1.0))
            .map(|&s| {
                let w = crate::portable::norm(s);
                Pole {
                    s,
                    frequency_hz: w / (2.0 * PI),
                    damping_ratio: if w > 0.0 { -s.re / w } else { 1.0 },
                }
            })
            .collect();
        out.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
        Ok(out)
    }

    /// The coupled modes with where their kinetic energy is: for the mode
    /// shape x (A x = s x) with velocities `q̇ = Vx x`, the share of
    /// coordinate i is `Re(q̇_i* (M q̇)_i) / (q̇ᴴ M q̇)` — the shares sum to 1;
    /// grouped as the source's six DOFs at c, the plate's modal coordinates
    /// and the joints. Sorted by frequency; pairs once, as [`Self::poles`].
    pub fn mode_shapes(&self) -> Result<Vec<ModeShape>, Error> {
        let (blocks, T, _) = crate::structured::modal_form(&self.A, &self.oscillators, self.undamped())?;
        let n = self.n_states();
        let nq = self.M.nrows();
        let mut out = Vec::with_capacity(blocks.len());
        for b in &blocks {
            let (s, x): (C64, DVector<C64>) = match *b {
                crate::modal::Block::Real { offset, sigma } => (
                    C64::new(sigma, 0.0),
                    DVector::from_fn(n, |r, _| C64::new(T[(r, offset)], 0.0)),
                ),
                crate::modal::Block::Pair { offset, sigma, omega } => (
                    C64::new(sigma, omega),
                    DVector::from_fn(n, |r, _| C64::new(T[(r, offset)], T[(r, offset + 1)])),
                ),
            };
            let v = self.Vx.map(|a| C64::new(a, 0.0)) * &x;
            let mv = self.M.map(|a| C64::new(a, 0.0)) * &v;
            let total: f64 = (0..nq).map(|i| (v[i].conj() * mv[i]).re).sum();
            let share = |i: usize| {
                if total > 0.0 {
                    (v[i].conj() * mv[i]).re / total
                } else {
                    0.0
                }
            };
            let source: [f64; 6] = std::array::from_fn(share);
            let plate_range = 6..6 + self.n_modes;
            let plate: f64 = plate_range.clone().map(share).sum();
            let joints: f64 = (6 + self.n_modes..nq).map(share).sum();
            let dominant_plate_mode = plate_range
                .map(|i| (i - 6, share(i)))
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(k, _)| k);
            let w = crate::portable::norm(s);
            out.push(ModeShape {
                pole: Pole {
                    s,
                    frequency_hz: w / (2.0 * PI),
                    damping_ratio: if w > 0.0 { -s.re / w } else { 1.0 },
                },
                source,
                plate,
                joints,
                dominant_plate_mode,
            });
        }
        out.sort_by(|a, b| a.pole.frequency_hz.total_cmp(&b.pole.frequency_hz));
        Ok(out)
    }
}

/// A coupled mode and where its kinetic energy is ([`Realisation::mode_shapes`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ModeShape {
    /// The pole.
    pub pole: Pole,
    /// Shares of the source's DOFs at c: x, y, z, rx, ry, rz.
    pub source: [f64; 6],
    /// Share of the plate's modal coordinates.
    pub plate: f64,
    /// Share of the joints (their masses).
    pub joints: f64,
    /// The plate mode (index into the plate's kept modes) with the largest
    /// share, if the model has a plate.
    pub dominant_plate_mode: Option<usize>,
}

impl ModeShape {
    /// Which part carries most of the kinetic energy: `"source"`, `"plate"`
    /// or `"joints"`.
    pub fn kind(&self) -> &'static str {
        let src: f64 = self.source.iter().sum();
        if src >= self.plate && src >= self.joints {
            "source"
        } else if self.plate >= self.joints {
            "plate"
        } else {
            "joints"
        }
    }
}

/// A foundation with its joint masses over `[η; w]` ([`joint_matrices`];
/// `w`, the joint DOFs, only with a residual): M, K, C, the joint forces'
/// `Bq`, the joint displacements `Wq`.
pub(crate) struct PlateMatrices {
    /// Each mode's `(ω_r², 2ζ_r ω_r)`, in the order of its coordinates.
    pub modes: Vec<(f64, f64)>,
    pub M: DMatrix<f64>,
    pub K: DMatrix<f64>,
    pub C: DMatrix<f64>,
    pub Bq: DMatrix<f64>,
    pub Wq: DMatrix<f64>,
}

/// The plate alone with its joint masses over `[η; w]` (docs/model.md §5; `w`,
/// the joint DOFs, only with residual flexibility, else they collapse onto
/// `Φ_J η`): [`joint_matrices`] of its transverse shapes at the joints, the
/// residual flexibility's inverse and the joint masses; `C = diag(η ω_n)`.
pub(crate) fn plate_matrices(p: &crate::plate::ClampedPlate, jm: &[f64; 6]) -> Result<PlateMatrices, Error> {
    let shapes = DMatrix::from_fn(6, p.modes.len(), |i, m| p.phi[m][i]);
    let residual = if p.config.residual_flexibility {
        let kr = p.residual.try_inverse().ok_or_else(|| {
            Error::field(
                "foundation.residual_flexibility",
                "the residual flexibility R is singular at these joints",
            )
        })?;
        Some(DMatrix::from_fn(6, 6, |i, j| kr[(i, j)]))
    } else {
        None
    };
    let masses = DVector::from_row_slice(jm);
    Ok(joint_matrices(JointForm {
        modes: p
            .modes
            .iter()
            .map(|md| (md.omega * md.omega, p.config.loss_factor * md.omega))
            .collect(),
        inertia: Some((shapes.clone(), masses.clone())),
        shapes,
        residual,
        masses,
    }))
}

/// A foundation at the J joint directions that act, as
/// [`joint_matrices`] takes it.
pub(crate) struct JointForm {
    /// Each mode's `(ω_r², 2ζ_r ω_r)`.
    pub modes: Vec<(f64, f64)>,
    /// The modes' shapes at the joint directions, `Φ_J` (J × N).
    pub shapes: DMatrix<f64>,
    /// The residual stiffness `R⁻¹` (J × J), if any.
    pub residual: Option<DMatrix<f64>>,
    /// The masses on the joint directions (J), with a residual.
    pub masses: DVector<f64>,
    /// Without a residual, the joint masses' part of the modal mass: the
    /// shapes in every direction the masses move and those masses,
    /// `Φᵀ diag(m) Φ` (none: the modes' unit masses alone).
    pub inertia: Option<(DMatrix<f64>, DVector<f64>)>,
}

/// `M q̈ + C q̇ + K q = Bq F`, `w = Wq q` of a foundation at its joints
/// (docs/model.md §5): without a residual `q = η`, `M = I (+ Φᵀ diag(m) Φ)`,
/// `Bq = Φ_Jᵀ`, `Wq = Φ_J`; with one `q = [η; x_J]`, the joints'
/// displacements DOFs of their own on the residual spring,
/// `K = diag(ω_r²) + Tᵀ R⁻¹ T` with `T = [−Φ_J, I]` (x_J − Φ_J η stretches
/// it), `M = blkdiag(I, diag m)`, `Bq`, `Wq` at x_J; `C = diag(2ζ_r ω_r)`.
/// The plate, a modal foundation along the limbs and in its 18 directions
/// are this with their shapes, residual and masses.
pub(crate) fn joint_matrices(f: JointForm) -> PlateMatrices {
    let (nj, nm) = f.shapes.shape();
    let nd = if f.residual.is_some() { nj } else { 0 };
    let n = nm + nd;
    let mut M = DMatrix::<f64>::zeros(n, n);
    let mut K = DMatrix::<f64>::zeros(n, n);
    let mut C = DMatrix::<f64>::zeros(n, n);
    let mut Bq = DMatrix::<f64>::zeros(n, nj);
    let mut Wq = DMatrix::<f64>::zeros(nj, n);
    for (r, &(k, c)) in f.modes.iter().enumerate() {
        M[(r, r)] = 1.0;
        K[(r, r)] = k;
        C[(r, r)] = c;
    }
    match &f.residual {
        Some(kr) => {
            let mut T = DMatrix::<f64>::zeros(nj, n);
            T.view_mut((0, 0), (nj, nm)).copy_from(&(-&f.shapes));
            for a in 0..nj {
                T[(a, nm + a)] = 1.0;
                M[(nm + a, nm + a)] = f.masses[a];
                Bq[(nm + a, a)] = 1.0;
                Wq[(a, nm + a)] = 1.0;
            }
            K += T.transpose() * kr * &T;
        }
        None => {
            Bq.view_mut((0, 0), (nm, nj)).copy_from(&f.shapes.transpose());
            Wq.view_mut((0, 0), (nj, nm)).copy_from(&f.shapes);
            if let Some((phi, m)) = &f.inertia {
                M += phi.transpose() * DMatrix::from_diagonal(m) * phi;
            }
        }
    }
    PlateMatrices {
        modes: f.modes,
        M,
        K,
        C,
        Bq,
        Wq,
    }
}

/// A modal foundation with its joint masses over `[η; w]`, seen along the
/// limbs (docs/foundations.md §time domain): the limbs feel only
/// `w_i = S_i · u_A,i`. With massless joints that is
/// `Σ_r ψ_r,i η_r + (D R Dᵀ f)_i`, so the plate's matrices hold with `ψ`
/// for `Φ_J`, `D R Dᵀ` for R and `D = I`; external forces act at the joints
/// along the limbs. Joint masses move the joints in three directions
/// ([`modal_joint_matrices`], seen along the limbs: `Wq = D W₁₈`,
/// `Bq = B₁₈ Dᵀ`): without a residual they collapse onto the modes,
/// `M = I + Φᵀ M₁₈ Φ`; with one (along the limbs or across them) the
/// joints' 18 directions are DOFs of their own and every joint needs a
/// mass.
pub(crate) fn modal_matrices(
    m: &crate::modal_mobility::ModalFoundation,
    p: &crate::modal_mobility::Projected,
    jm: &[f64; 6],
) -> Result<PlateMatrices, Error> {
    let nm = p.n_modes();
    let masses = jm.iter().any(|&m| m != 0.0);
    if masses {
        // the joints move in their 18 directions: a residual there (along
        // the limbs or across them) makes them DOFs of their own, each
        // needing a mass; without one the masses collapse onto the modes
        let residual = p.residual_stiffness()?.is_some() || m.residual_stiffness()?.is_some();
        if residual && let Some(i) = jm.iter().position(|&m| m <= 0.0) {
            return Err(Error::field(
                format!("foundation.joint_masses[{i}]"),
                format!(
                    "with a residual compliance and joint masses every joint needs a mass (joint A{} has none: \
                     on the residual spring it would move with the force's rate in the directions its limb does \
                     not damp); give every joint a mass, joint_masses = \"none\", or static_compliance = \"none\"",
                    i + 1
                ),
            ));
        }
        let f = modal_joint_matrices(m, jm)?;
        let dm = DMatrix::from_fn(6, crate::modal_foundation::JOINT_DOFS, |i, a| {
            if a / 3 == i { p.directions[i][a % 3] } else { 0.0 }
        });
        return Ok(PlateMatrices {
            Bq: &f.Bq * dm.transpose(),
            Wq: &dm * &f.Wq,
            ..f
        });
    }
    // massless joints, along the limbs: the projected shapes ψ and the
    // residual D R Dᵀ, the joints first-order DOFs on their limbs' dampers
    Ok(joint_matrices(JointForm {
        modes: p.modes(),
        shapes: DMatrix::from_fn(6, nm, |i, r| p.psi(i, r)),
        residual: p
            .residual_stiffness()?
            .map(|k| DMatrix::from_fn(6, 6, |i, j| k[(i, j)])),
        masses: DVector::zeros(6),
        inertia: None,
    }))
}

/// A modal foundation with its joint masses over `[η; x_A]` in the joints'
/// 18 directions (the foundation component, [`crate::components::FoundationComponent`],
/// and the whole system with a residual and joint masses): without a
/// residual compliance `q = η`, the joint masses collapsing onto the
/// modes, `M = I + Φᵀ M₁₈ Φ`, `Bq = Φᵀ`, `Wq = Φ`; with one the joints'
/// 18 displacements x_A are DOFs of their own, `K = diag ω_r² + Tᵀ R⁻¹ T`
/// with `T = [−Φ, I]` (x_A − Φη stretches the residual spring),
/// `M = blkdiag(I, M₁₈)`, `Bq`, `Wq` at x_A.
pub(crate) fn modal_joint_matrices(
    m: &crate::modal_mobility::ModalFoundation,
    jm: &[f64; 6],
) -> Result<PlateMatrices, Error> {
    use crate::modal_foundation::JOINT_DOFS as N3;
    let d = &m.data;
    let nm = d.omega.len();
    let shapes = DMatrix::from_fn(N3, nm, |a, r| d.shapes[r][a / 3][a % 3]);
    let masses = DVector::from_fn(N3, |a, _| jm[a / 3]);
    Ok(joint_matrices(JointForm {
        modes: (0..nm)
            .map(|r| (d.omega[r] * d.omega[r], 2.0 * d.zeta[r] * d.omega[r]))
            .collect(),
        residual: m
            .residual_stiffness()?
            .map(|kr| DMatrix::from_fn(N3, N3, |i, j| kr[(i, j)])),
        inertia: Some((shapes.clone(), masses.clone())),
        shapes,
        masses,
    }))
}

/// `X ↦ M⁻¹ X` for a symmetric positive definite M: a diagonal M (no joint
/// masses on the plate's modes) scales the rows, any other is solved by its
/// Cholesky factor — never an explicit inverse. None if M is not positive
/// definite.
pub(crate) fn mass_solver(M: &DMatrix<f64>) -> Option<impl Fn(DMatrix<f64>) -> DMatrix<f64> + '_> {
    let n = M.nrows();
    let diagonal = (0..n).all(|i| (0..n).all(|j| i == j || M[(i, j)] == 0.0));
    let chol = if diagonal {
        (0..n).all(|i| M[(i, i)] > 0.0).then_some(None)?
    } else {
        Some(M.clone().cholesky()?)
    };
    Some(move |X: DMatrix<f64>| match &chol {
        None => {
            let mut X = X;
            for i in 0..n {
                X.row_mut(i).scale_mut(1.0 / M[(i, i)]);
            }
            X
        }
        Some(c) => c.solve(&X),
    })
}

/// Undamped natural frequencies (Hz) of the plate with its joint masses and
/// residual stiffness, limbs removed (massless joint DOFs condensed exactly).
pub fn plate_with_joint_masses_hz(model: &Model) -> Result<Vec<f64>, Error> {
    let Foundation::Plate(p) = &model.foundation else {
        return Ok(Vec::new());
    };
    let PlateMatrices { M, K, .. } = plate_matrices(p, &model.joint_mass)?;
    let n = M.nrows();
    // exact static condensation of DOFs without inertia
    let b: Vec<usize> = (0..n).filter(|&i| M[(i, i)] == 0.0).collect();
    let a: Vec<usize> = (0..n).filter(|&i| M[(i, i)] != 0.0).collect();
    let sub = |X: &DMatrix<f64>, r: &[usize], c: &[usize]| DMatrix::from_fn(r.len(), c.len(), |i, j| X[(r[i], c[j])]);
    let mut Kc = sub(&K, &a, &a);
    if !b.is_empty() {
        let kbb_inv = sub(&K, &b, &b)
            .try_inverse()
            .ok_or_else(|| Error::field("foundation", "singular stiffness at the massless joints"))?;
        Kc -= sub(&K, &a, &b) * kbb_inv * sub(&K, &b, &a);
    }
    let Mc = sub(&M, &a, &a);
    let chol = Mc
        .cholesky()
        .ok_or_else(|| Error::field("foundation.joint_masses", "the mass matrix is not positive definite"))?;
    let linv = chol.l().try_inverse().expect("Cholesky factor is invertible");
    let S = &linv * Kc * linv.transpose();
    let S = (&S + S.transpose()) * 0.5;
    let eig = nalgebra::linalg::SymmetricEigen::try_new(S, f64::EPSILON, 30 * n.max(1)).ok_or_else(|| {
        Error::field(
            "",
            "the plate's natural frequencies do not converge: its masses and stiffnesses span more than double \
             precision",
        )
    })?;
    let mut w2: Vec<f64> = eig.eigenvalues.iter().copied().collect();
    w2.sort_by(f64::total_cmp);
    Ok(w2.into_iter().map(|x| x.max(0.0).sqrt() / (2.0 * PI)).collect())
}

/// Complex amplitudes of `[v_S; f; v_C; F_C]` for a source wrench at `f_hz`
/// from the realisation (for comparison with §4).
pub fn response_vector(real: &Realisation, f_hz: f64, force: &Vector6<C64>) -> Result<DVector<C64>, Error> {
    let h = real.frequency_response(f_hz)?;
    let mut u = DVector::<C64>::zeros(N_INPUTS);
    for k in 0..6 {
        u[k] = force[k];
    }
    Ok(h * u)
}
