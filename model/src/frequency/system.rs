//! The assembled isolator: source (α, Eq. 22), limbs (β, Eq. 27),
//! foundation (γ, Eq. 28), their coupling (Eq. 29–37, docs/model.md §4) and the
//! power flows (Eq. 38–39).

#![allow(non_snake_case)]

use crate::C64;
use crate::config::{FoundationKind, IsolatorConfig, JointMasses, STANDARD_GRAVITY};
use crate::dense6::{M6, solve6};
use crate::error::Error;
use crate::geometry::{Geometry, wrench_about_origin};
use crate::kernels::{MODAL_FREQS, Reciprocals};
use crate::modal_mobility::{ModalFoundation, Projected};
use crate::plate::ClampedPlate;
use crate::tabulated::TabulatedMobility;
use nalgebra::{DMatrix, DVector, Matrix6, SMatrix, SVector, Vector3, Vector6};
use std::f64::consts::PI;

const J: C64 = C64::new(0.0, 1.0);

/// Rigid source: a solid cylinder, axis along z (docs/model.md §2).
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    /// Mass m = ρπr²h, kg.
    pub mass: f64,
    /// Principal moments of inertia at c, `[Ixx, Iyy, Izz]` with
    /// `Ixx = Iyy = m(3r² + h²)/12`, `Izz = mr²/2`, kg·m².
    pub inertia: [f64; 3],
    /// Centre of mass c, m.
    pub centre: Vector3<f64>,
    /// Rigid-body mass matrix at c, `M_S = diag(m, m, m, Ixx, Iyy, Izz)`.
    pub M: Matrix6<f64>,
}

impl Source {
    /// Mass properties of a solid cylinder with its centre of mass at `centre`.
    pub fn cylinder(radius: f64, height: f64, density: f64, centre: Vector3<f64>) -> Self {
        let mass = density * PI * radius * radius * height;
        let ixx = mass * (3.0 * radius * radius + height * height) / 12.0;
        let izz = mass * radius * radius / 2.0;
        let inertia = [ixx, ixx, izz];
        let M = Matrix6::from_diagonal(&Vector6::new(mass, mass, mass, ixx, ixx, izz));
        Source {
            mass,
            inertia,
            centre,
            M,
        }
    }

    /// Rigid-body mobility at c, `Y_S = (jω M_S)⁻¹` (Eq. 22).
    pub fn mobility(&self, omega: f64) -> Matrix6<C64> {
        let mut y = Matrix6::zeros();
        for k in 0..6 {
            y[(k, k)] = C64::new(0.0, -1.0 / (omega * self.M[(k, k)]));
        }
        y
    }
}

/// Limb model (docs/model.md §3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LimbModel {
    /// Massless spring ∥ damper: impedance `z = c + k/(jω)`.
    SpringDamper,
    /// Rod with distributed mass (Kelvin–Voigt material).
    Rod {
        /// Distributed mass m_l, kg.
        mass: f64,
    },
}

/// One limb's axial constitutive data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limb {
    /// k_i, N/m.
    pub stiffness: f64,
    /// c_i, N·s/m.
    pub damping: f64,
    /// Model.
    pub model: LimbModel,
}

impl Limb {
    /// Interface flexibility (mobility) of the massless limb,
    /// `y = jω/(k + jωc) = 1/z` (docs/model.md §3).
    pub fn flexibility(&self, omega: f64) -> C64 {
        J * omega / C64::new(self.stiffness, omega * self.damping)
    }

    /// Two-port mobility of a rod limb with both end forces and velocities
    /// along +S_i (Eq. 27): `β = −j/(Z_c sin κl)·[[cos κl, 1], [1, cos κl]]`,
    /// `κl = ω√(m_l/k*)`, `Z_c = √(k* m_l)`, `k* = k + jωc`. Returns
    /// `(β11 = β22, β12 = β21)`; `None` for a massless limb.
    pub fn rod_mobility(&self, omega: f64) -> Option<(C64, C64)> {
        let LimbModel::Rod { mass } = self.model else {
            return None;
        };
        let kstar = C64::new(self.stiffness, omega * self.damping);
        let kl = omega * (C64::new(mass, 0.0) / kstar).sqrt();
        let zc = (kstar * mass).sqrt();
        let f = -J / (zc * kl.sin());
        Some((f * kl.cos(), f))
    }
}

/// The foundation substructure at the six bottom joints.
#[derive(Debug, Clone)]
pub enum Foundation {
    /// γ = 0.
    Rigid,
    /// Clamped circular plate.
    Plate(Box<ClampedPlate>),
    /// Tabulated mobility.
    Tabulated(TabulatedMobility),
    /// Normal modes at the joints, which move in three directions.
    Modal(Box<ModalFoundation>),
}

/// Complex amplitudes and powers of one harmonic case (docs/model.md §1 signs,
/// e^{jωt}, SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Response {
    /// Excitation frequency, Hz.
    pub frequency_hz: f64,
    /// Source wrench F_S at c (Eq. 12).
    pub force: Vector6<C64>,
    /// Source twist v_S at c (Eq. 13, 32).
    pub source_velocity: Vector6<C64>,
    /// Axial force f at the top of each limb, tension positive (= −F_A).
    pub axial_force: Vector6<C64>,
    /// Axial force at the bottom of each limb (= F_C,ax, Eq. 34); equal to
    /// `axial_force` for massless limbs.
    pub axial_force_bottom: Vector6<C64>,
    /// Limb elongation rates `ė = J_S v_S − D v_C`.
    pub elongation_rate: Vector6<C64>,
    /// Transverse velocity of bottom joint i, v_C,i (+z, Eq. 33).
    pub joint_velocity: Vector6<C64>,
    /// Transverse force on the plate at joint i, `F_C,i = S_iz f_bot,i` (Eq. 34;
    /// with the preload stiffness plus its share, `−(K_g x)_{w_i}`).
    pub joint_force: Vector6<C64>,
    /// The resultant wrench the limbs exert on the foundation, about the
    /// source's centre of mass c (the reference point of F_S), in-plane
    /// components included: `W_C = J_Sᵀ f_bot = Σ_i [S_i; (r_i − c) × S_i] f_bot,i`
    /// (the wrench of Eq. 34's full bottom forces, docs/model.md §4); with
    /// the preload stiffness plus the turned static forces and their
    /// moments as the joints move (docs/model.md §3.1).
    pub transmitted_wrench: Vector6<C64>,
    /// `P_in = ½ Re(F_Sᴴ v_S)` (Eq. 38), W.
    pub power_in: f64,
    /// `P_out = ½ Re(F_Cᴴ v_C)` (Eq. 39), W.
    pub power_out: f64,
    /// Power dissipated in the limbs: `½ Σ c_i |ė_i|²` for spring-dampers,
    /// the net power into the limb for rods, W.
    pub power_dissipated: f64,
    /// Power transmissibility `T_P = P_out / P_in` (Fig. 8).
    pub transmissibility: f64,
    /// The velocity of bottom joint i in x, y, z (m/s): a modal
    /// foundation's joints move in three directions; the plate's and a
    /// tabulated foundation's only along z, `(0, 0, v_C,i)`.
    pub joint_velocity_xyz: [Vector3<C64>; 6],
    /// The force the isolator exerts on the foundation at joint i (N), in
    /// x, y, z: limb i's `f_bot,i S_i`, with the preload stiffness plus the
    /// turned static force `(f⁰_i/L_i)(I − S_i S_iᵀ) δd_i`; in-plane
    /// components included (the plate takes those without moving: it is
    /// rigid in its plane).
    pub joint_force_xyz: [Vector3<C64>; 6],
}

/// The source's twist and the limbs' top and bottom axial forces,
/// `(v_S, f_top, f_bot)`.
type Ends = (Vector6<C64>, Vector6<C64>, Vector6<C64>);

/// What the foundation's joints do, as [`Model::finish`] takes it.
struct Joints {
    /// z components of the velocities (`Response::joint_velocity`).
    velocity: Vector6<C64>,
    /// z components of the forces (`Response::joint_force`).
    force: Vector6<C64>,
    /// The bottom ends' velocities along the limbs, `S_i · v_A,i`.
    along: Vector6<C64>,
    /// `P_out = ½ Re Σ F_A,iᴴ v_A,i` (Eq. 39), W.
    power_out: f64,
    velocity_xyz: [Vector3<C64>; 6],
    force_xyz: [Vector3<C64>; 6],
}

impl Response {
    /// T_P in dB, `10 log10 T_P`.
    pub fn transmissibility_db(&self) -> f64 {
        10.0 * self.transmissibility.log10()
    }

    /// Force transmissibility per direction k (Fx … Mz at c):
    /// `T_F,k = |W_C,k| / |F_S,k|`, the transmitted resultant over the
    /// applied wrench; `None` where F_S,k = 0. Tends to 1 in every excited
    /// direction as ω → 0 (the source's inertia vanishes and the mount
    /// passes the whole wrench on).
    pub fn force_transmissibility(&self) -> [Option<f64>; 6] {
        force_transmissibility(&self.force, &self.transmitted_wrench.map(|z| z.norm()))
    }
}

/// `T_F,k = |W_C,k| / |F_S,k|` from the applied wrench and the moduli of the
/// transmitted one; `None` where F_S,k = 0 ([`Response::force_transmissibility`]).
pub fn force_transmissibility(force: &Vector6<C64>, transmitted: &Vector6<f64>) -> [Option<f64>; 6] {
    std::array::from_fn(|k| {
        let f = force[k].norm();
        (f > 0.0).then(|| transmitted[k] / f)
    })
}

/// The rigid-body part of an isolator's assembly, without its foundation:
/// the geometry (Eq. 1–11), the source and its centre of mass c, the axial
/// forces under the source's weight (Eq. 11) and the joint masses the
/// paper puts on the plate (§2.3, `m_i = f_i⁰ S_iz / g`). What
/// [`Model::new`] starts from, and all a caller needs who wants these
/// values without the plate's modes (the FMU's parameter defaults).
#[derive(Debug, Clone)]
pub struct Statics {
    /// The limb lines, G and the axial force solution.
    pub geometry: Geometry,
    /// The rigid source.
    pub source: Source,
    /// Its centre of mass c (given, or on the axis h/2 above the top joints).
    pub centre: Vector3<f64>,
    /// Axial forces under the source's weight, N (tension positive).
    pub static_axial_force: Vector6<f64>,
    /// The joint masses on the foundation, kg.
    pub joint_mass: [f64; 6],
}

impl Statics {
    /// The statics of `config`, validated first (the errors of
    /// [`IsolatorConfig::validate`] and of the joint masses).
    pub fn of(config: &IsolatorConfig) -> Result<Statics, Error> {
        config.validate()?;
        let top_joint = std::array::from_fn(|i| config.limbs[i].top_joint);
        let geometry = Geometry::new(config.top, config.bottom, top_joint)?;
        let s = &config.source;
        let centre = s
            .centre
            .unwrap_or_else(|| Vector3::new(0.0, 0.0, config.top[0].z - 0.5 * s.height));
        let source = Source::cylinder(s.radius, s.height, s.density, centre);
        let d = geometry.d_vector();
        let weight = Vector6::new(0.0, 0.0, source.mass * STANDARD_GRAVITY, 0.0, 0.0, 0.0);
        let static_axial_force = geometry.axial_forces(&wrench_about_origin(&centre, &weight));
        let joint_mass = match config.foundation.joint_masses {
            JointMasses::None => [0.0; 6],
            JointMasses::Given(m) => m,
            JointMasses::Static => {
                let m: [f64; 6] = std::array::from_fn(|i| static_axial_force[i] * d[i] / STANDARD_GRAVITY);
                if let Some(i) = m.iter().position(|&x| x < 0.0) {
                    return Err(Error::field(
                        "foundation.joint_masses",
                        format!(
                            "\"static\" gives a negative mass at joint A{} ({:.4} kg): limb {} is in tension \
                             ({:.3} N) under the source's weight; give six masses explicitly or \"none\"",
                            i + 1,
                            m[i],
                            i + 1,
                            static_axial_force[i]
                        ),
                    ));
                }
                m
            }
        };
        Ok(Statics {
            geometry,
            source,
            centre,
            static_axial_force,
            joint_mass,
        })
    }
}

/// The isolator, assembled from its description.
#[derive(Debug, Clone)]
pub struct Model {
    /// The description it was built from.
    pub config: IsolatorConfig,
    /// Lines, G and its condition number.
    pub geometry: Geometry,
    /// The source.
    pub source: Source,
    /// The limbs.
    pub limbs: [Limb; 6],
    /// The foundation.
    pub foundation: Foundation,
    /// `J_S` (docs/model.md §3).
    pub J_S: Matrix6<f64>,
    /// `diag(D) = S_iz`.
    pub d: [f64; 6],
    /// Static axial forces under the source's weight, `f⁰ = G⁻¹ W_g`, N.
    pub static_axial_force: Vector6<f64>,
    /// Masses at the bottom joints, kg.
    pub joint_mass: [f64; 6],
    /// The geometric stiffness of the static preload over `[u; θ; w]`
    /// (docs/model.md §3.1), when `[limbs] preload_stiffness` is on.
    pub preload: Option<crate::preload::GeometricStiffness>,
    /// On a modal foundation with the preload stiffness: the same over
    /// `[u; θ; u_A]` with the joints' x, y and z (24 × 24), which its
    /// frequency domain takes (`preload` is then its rows and columns of z).
    pub preload_xyz: Option<Box<crate::preload::GeometricStiffnessXyz>>,
    /// A modal foundation projected on the limbs' directions.
    projected: Option<Projected>,
    /// `J_S M_S⁻¹ J_Sᵀ` (α22 = this / jω).
    Q: Matrix6<f64>,
    /// `J_S M_S⁻¹` (α21 = this / jω).
    JMinv: Matrix6<f64>,
    all_massless: bool,
}

impl Model {
    /// Assembles the model: G and the axial force solution, the source's
    /// mass properties, the joint masses, the plate modes and R.
    ///
    /// The paper's 120 Hz case (Fx = Fz = 1 N, My = 1 N·m at the centre of
    /// mass), its power balance and transmissibility (Eq. 38–39, Fig. 8):
    ///
    /// ```
    /// use isolator_model::{IsolatorConfig, Model, C64};
    /// use nalgebra::Vector6;
    ///
    /// let model = Model::new(&IsolatorConfig::paper())?;
    /// let force = Vector6::from_fn(|k, _| C64::new([1.0, 0.0, 1.0, 0.0, 1.0, 0.0][k], 0.0));
    /// let r = model.solve(120.0, &force)?;
    /// // what goes in is dissipated in the limbs or goes into the plate
    /// assert!((r.power_in - r.power_out - r.power_dissipated).abs() < 1e-9 * r.power_in);
    /// assert!((r.transmissibility_db() + 35.7).abs() < 0.05);
    /// # Ok::<(), isolator_model::Error>(())
    /// ```
    pub fn new(config: &IsolatorConfig) -> Result<Self, Error> {
        Self::assemble(config, None)
    }

    /// [`Model::new`] for a variant of `base`: where `config`'s foundation
    /// and bottom joints are `base`'s, the foundation substructure (the
    /// plate's modes, their shapes at the joints, R) is `base`'s, cloned,
    /// not computed again; the result is the same model to the bit.
    pub fn sharing(config: &IsolatorConfig, base: &Model) -> Result<Self, Error> {
        let same = config.foundation.kind == base.config.foundation.kind && config.bottom == base.config.bottom;
        Self::assemble(config, same.then_some(&base.foundation))
    }

    /// Whether `self` and `other` have the same foundation mobility γ (Eq.
    /// 28 with the joint masses) at every frequency: the same foundation on
    /// the same bottom joints with the same joint masses.
    pub fn same_foundation_as(&self, other: &Model) -> bool {
        self.config.foundation.kind == other.config.foundation.kind
            && self.config.bottom == other.config.bottom
            && self.joint_mass == other.joint_mass
    }

    fn assemble(config: &IsolatorConfig, foundation: Option<&Foundation>) -> Result<Self, Error> {
        let Statics {
            geometry,
            source,
            centre,
            static_axial_force,
            joint_mass,
        } = Statics::of(config)?;
        let J_S = geometry.plucker_about(&centre);
        let d = geometry.d_vector();
        let limbs = std::array::from_fn(|i| {
            let l = &config.limbs[i];
            Limb {
                stiffness: l.stiffness,
                damping: l.damping,
                model: if l.mass > 0.0 {
                    LimbModel::Rod { mass: l.mass }
                } else {
                    LimbModel::SpringDamper
                },
            }
        });
        let foundation = match (foundation, &config.foundation.kind) {
            (Some(shared), _) => shared.clone(),
            (None, FoundationKind::Rigid) => Foundation::Rigid,
            (None, FoundationKind::ClampedPlate(p)) => {
                Foundation::Plate(Box::new(ClampedPlate::new(p, &config.bottom)?))
            }
            (None, FoundationKind::Tabulated { data, .. }) => Foundation::Tabulated(data.clone()),
            (None, FoundationKind::Modal(m)) => Foundation::Modal(Box::new(ModalFoundation::new(&m.data))),
        };
        let projected = match &foundation {
            Foundation::Modal(m) => Some(Projected::new(m, &geometry.S)),
            _ => None,
        };
        let Minv = Matrix6::from_diagonal(&source.M.diagonal().map(|m| 1.0 / m));
        let JMinv = J_S * Minv;
        let Q = JMinv * J_S.transpose();
        let all_massless = limbs.iter().all(|l: &Limb| l.model == LimbModel::SpringDamper);
        let preload = config
            .preload_stiffness
            .then(|| crate::preload::geometric_stiffness(&geometry, &centre, &static_axial_force));
        let preload_xyz = (config.preload_stiffness && projected.is_some()).then(|| {
            Box::new(crate::preload::geometric_stiffness_xyz(
                &geometry,
                &centre,
                &static_axial_force,
            ))
        });
        Ok(Model {
            config: config.clone(),
            geometry,
            source,
            limbs,
            foundation,
            J_S,
            d,
            static_axial_force,
            joint_mass,
            preload,
            preload_xyz,
            projected,
            Q,
            JMinv,
            all_massless,
        })
    }

    /// Angular frequency of `f_hz`, rejecting f ≤ 0 and non-finite values.
    pub fn omega(f_hz: f64) -> Result<f64, Error> {
        if !f_hz.is_finite() || f_hz <= 0.0 {
            return Err(Error::field(
                "frequency",
                format!("must be finite and > 0 Hz, got {f_hz}"),
            ));
        }
        Ok(2.0 * PI * f_hz)
    }

    /// Foundation mobility at the joints, transverse (Eq. 28, docs/model.md §3):
    /// the bare foundation's γ_b with the joint masses added as impedances,
    /// `γ = (γ_b⁻¹ + jω diag m)⁻¹`, evaluated as `(I + jω γ_b diag m)⁻¹ γ_b`
    /// (no inverse of γ_b, so a rigid foundation gives γ = 0). Allocation-free.
    pub fn foundation_mobility(&self, omega: f64) -> Result<Matrix6<C64>, Error> {
        let mut gb = Matrix6::zeros();
        match &self.foundation {
            Foundation::Rigid => return Ok(gb),
            Foundation::Plate(p) => p.mobility_into(omega, &mut gb),
            Foundation::Tabulated(t) => gb = t.at(omega / (2.0 * PI))?,
            Foundation::Modal(_) => {
                return Err(Error::field(
                    "foundation.kind",
                    "a modal foundation's joints move in three directions, so it has no 6×6 transverse \
                     mobility: take its 18×18 joint mobility or the 24×24 coupled mobility instead",
                ));
            }
        }
        if self.joint_mass.iter().all(|&m| m == 0.0) {
            return Ok(gb);
        }
        let mut a: M6 = [[C64::new(0.0, 0.0); 6]; 6];
        let mut x: M6 = [[C64::new(0.0, 0.0); 6]; 6];
        for i in 0..6 {
            for j in 0..6 {
                a[i][j] = J * omega * gb[(i, j)] * self.joint_mass[j];
                x[i][j] = gb[(i, j)];
            }
            a[i][i] += 1.0;
        }
        if !solve6(&mut a, &mut x) {
            return Err(singular(omega, "the foundation with its joint masses"));
        }
        Ok(Matrix6::from_fn(|i, j| x[i][j]))
    }

    /// Source mobility in axial coordinates (Eq. 22, docs/model.md §3):
    /// `α = [[Y_S, Y_S J_Sᵀ], [J_S Y_S, J_S Y_S J_Sᵀ]]`.
    pub fn alpha(&self, omega: f64) -> SMatrix<C64, 12, 12> {
        let ys = self.source.mobility(omega);
        let jc = self.J_S.map(|x| C64::new(x, 0.0));
        let mut a = SMatrix::<C64, 12, 12>::zeros();
        a.fixed_view_mut::<6, 6>(0, 0).copy_from(&ys);
        a.fixed_view_mut::<6, 6>(0, 6).copy_from(&(ys * jc.transpose()));
        a.fixed_view_mut::<6, 6>(6, 0).copy_from(&(jc * ys));
        a.fixed_view_mut::<6, 6>(6, 6).copy_from(&(jc * ys * jc.transpose()));
        a
    }

    /// The harmonic response to a source wrench `force` at `f_hz`
    /// (docs/model.md §4, the sequential formulation of Eq. 29–36, generalised to
    /// massless limbs). Allocation-free: this is the sweep's hot path.
    /// With the preload stiffness, which couples source and foundation
    /// directly, it is [`Model::solve_dual`] (allocating).
    pub fn solve(&self, f_hz: f64, force: &Vector6<C64>) -> Result<Response, Error> {
        if self.preload.is_some() {
            return self.solve_dual(f_hz, force, &Vector6::zeros());
        }
        let omega = Self::omega(f_hz)?;
        check_force(force)?;
        if let (Foundation::Modal(m), Some(p)) = (&self.foundation, &self.projected) {
            return self.solve_modal(f_hz, omega, force, m, p);
        }
        let gamma = self.foundation_mobility(omega)?;
        self.solve_with_gamma(f_hz, omega, force, &gamma)
    }

    /// The 18×18 mobility of a modal foundation at the joints, with the
    /// joint masses (x, y, z of A1, then A2, …; docs/foundations.md);
    /// `None` for the other foundations.
    pub fn modal_mobility(&self, f_hz: f64) -> Result<Option<crate::modal_mobility::C18>, Error> {
        let omega = Self::omega(f_hz)?;
        match &self.foundation {
            Foundation::Modal(m) => Ok(Some(if self.joint_mass.iter().all(|&x| x == 0.0) {
                m.mobility(omega)
            } else {
                m.mobility_with_masses(omega, &self.joint_mass)?
            })),
            _ => Ok(None),
        }
    }

    /// [`Model::solve`] on a modal foundation: the limbs see `D γ₃ Dᵀ`
    /// (summed over the projected shapes without joint masses, from the
    /// 18×18 γ₃ with them), the joints move in three directions.
    fn solve_modal(
        &self,
        f_hz: f64,
        omega: f64,
        force: &Vector6<C64>,
        m: &ModalFoundation,
        p: &Projected,
    ) -> Result<Response, Error> {
        if self.joint_mass.iter().all(|&x| x == 0.0) {
            // the same bits as any lane of a pass over four frequencies
            let [r, ..] = self.solve_modal4(&[f_hz; MODAL_FREQS], force, p, false, &mut Reciprocals::default());
            return r;
        }
        let g = m.mobility_with_masses(omega, &self.joint_mass)?;
        let gax = p.d * g * p.d.transpose();
        let (v_s, f_top, f_bot) = self.coupled(omega, force, &gax)?;
        let v = g * (p.d.transpose() * f_bot);
        let velocity_xyz = std::array::from_fn(|i| Vector3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2]));
        Ok(self.modal_finish(f_hz, force, (v_s, f_top, f_bot), velocity_xyz, &gax, p))
    }

    /// A modal foundation without joint masses at four frequencies `f_hz`
    /// (each already a valid frequency), one pass over the modes for the
    /// limbs' mobility and one for the joints' velocities (with
    /// `transverse` their z components alone, x and y left 0: what a sweep
    /// point keeps).
    fn solve_modal4(
        &self,
        f_hz: &[f64; MODAL_FREQS],
        force: &Vector6<C64>,
        p: &Projected,
        transverse: bool,
        recip: &mut Reciprocals,
    ) -> [Result<Response, Error>; MODAL_FREQS] {
        let omega: [f64; MODAL_FREQS] = std::array::from_fn(|l| 2.0 * std::f64::consts::PI * f_hz[l]);
        let gax = p.axial4(&omega, recip);
        let ends: [Result<Ends, Error>; MODAL_FREQS] = std::array::from_fn(|l| self.coupled(omega[l], force, &gax[l]));
        let f_bot: [Vector6<C64>; MODAL_FREQS] =
            std::array::from_fn(|l| ends[l].as_ref().map_or_else(|_| Vector6::zeros(), |e| e.2));
        let velocity = p.joint_velocities4(&omega, recip, &f_bot, transverse);
        let mut ends = ends.into_iter();
        std::array::from_fn(|l| {
            let e = ends.next().expect("one per lane")?;
            Ok(self.modal_finish(f_hz[l], force, e, velocity[l], &gax[l], p))
        })
    }

    /// The response on a modal foundation from the coupled solution, the
    /// joints' 3-D velocities and the limbs' mobility `gax = D γ₃ Dᵀ`: the
    /// limbs' forces `f_i S_i` on the foundation, the joints' velocities
    /// along the limbs `S_i · v_A,i = (gax f)_i` and the power into the
    /// foundation `½ Re Σ (f_i S_i)ᴴ v_A,i = ½ Re Σ f̄_i (gax f)_i` (Eq. 39
    /// with 3-D forces; the sums of the 3-D products, by S_i · v_A,i).
    fn modal_finish(
        &self,
        f_hz: f64,
        force: &Vector6<C64>,
        (v_s, f_top, f_bot): Ends,
        velocity_xyz: [Vector3<C64>; 6],
        gax: &Matrix6<C64>,
        p: &Projected,
    ) -> Response {
        let s = &p.directions;
        let force_xyz: [Vector3<C64>; 6] = std::array::from_fn(|i| s[i].map(|x| C64::new(x, 0.0)) * f_bot[i]);
        let along = mat_vec(gax, &f_bot);
        let power_out = 0.5 * (0..6).map(|i| (f_bot[i].conj() * along[i]).re).sum::<f64>();
        let joints = Joints {
            velocity: Vector6::from_fn(|i, _| velocity_xyz[i][2]),
            force: Vector6::from_fn(|i, _| force_xyz[i][2]),
            along,
            power_out,
            velocity_xyz,
            force_xyz,
        };
        self.finish(f_hz, force, v_s, f_top, f_bot, joints)
    }

    /// [`Model::solve`] at each of `freqs`, in order, `visit(k, result)`
    /// after each, stopping at the first error `visit` returns (which is
    /// returned): the same bits as one `solve` per frequency, on a modal
    /// foundation without joint masses four frequencies per pass over the
    /// modes.
    pub fn solve_each<E>(
        &self,
        freqs: &[f64],
        force: &Vector6<C64>,
        visit: impl FnMut(usize, Result<Response, Error>) -> Result<(), E>,
    ) -> Result<(), E> {
        self.solve_each_with(freqs, force, false, visit)
    }

    /// [`Model::solve_each`]; with `transverse`, on a modal foundation
    /// without joint masses, the responses' 3-D joint velocities are their
    /// z components alone (x and y 0; everything else, the velocities
    /// along the limbs and P_out included, as always): for a sweep point
    /// only, which keeps z. Allocates the modes' reciprocals once.
    pub(crate) fn solve_each_with<E>(
        &self,
        freqs: &[f64],
        force: &Vector6<C64>,
        transverse: bool,
        mut visit: impl FnMut(usize, Result<Response, Error>) -> Result<(), E>,
    ) -> Result<(), E> {
        let batched = match (&self.foundation, &self.projected) {
            (Foundation::Modal(_), Some(p))
                if self.preload.is_none()
                    && self.joint_mass.iter().all(|&x| x == 0.0)
                    && check_force(force).is_ok() =>
            {
                Some(p)
            }
            _ => None,
        };
        let Some(p) = batched else {
            for (k, &f) in freqs.iter().enumerate() {
                visit(k, self.solve(f, force))?;
            }
            return Ok(());
        };
        let mut recip = Reciprocals::default();
        for (c, chunk) in freqs.chunks(MODAL_FREQS).enumerate() {
            let k0 = c * MODAL_FREQS;
            if chunk.len() < MODAL_FREQS || chunk.iter().any(|&f| Self::omega(f).is_err()) {
                // the last few, or a bad frequency among them: one by one
                // (the same bits)
                for (j, &f) in chunk.iter().enumerate() {
                    visit(k0 + j, self.solve(f, force))?;
                }
                continue;
            }
            let f4: [f64; MODAL_FREQS] = std::array::from_fn(|l| chunk[l]);
            for (j, r) in self
                .solve_modal4(&f4, force, p, transverse, &mut recip)
                .into_iter()
                .enumerate()
            {
                visit(k0 + j, r)?;
            }
        }
        Ok(())
    }

    /// [`Model::solve`] with the foundation's γ already evaluated.
    pub(crate) fn solve_with_gamma(
        &self,
        f_hz: f64,
        omega: f64,
        force: &Vector6<C64>,
        gamma: &Matrix6<C64>,
    ) -> Result<Response, Error> {
        let d = &self.d;
        // γ_ax = D γ D
        let mut gax = *gamma;
        for i in 0..6 {
            for j in 0..6 {
                gax[(i, j)] *= d[i] * d[j];
            }
        }
        let (v_s, f_top, f_bot) = self.coupled(omega, force, &gax)?;
        let joint_force = Vector6::from_fn(|i, _| f_bot[i] * d[i]);
        let joint_velocity = mat_vec(gamma, &joint_force); // Eq. 33
        Ok(self.finish(
            f_hz,
            force,
            v_s,
            f_top,
            f_bot,
            self.transverse(joint_velocity, joint_force, &f_bot),
        ))
    }

    /// The joints of a foundation that moves along z only (the plate, a
    /// tabulated one, a rigid one): `F_C,i = S_iz f_bot,i`, `v_C = γ F_C`.
    fn transverse(&self, velocity: Vector6<C64>, force: Vector6<C64>, f_bot: &Vector6<C64>) -> Joints {
        let s = &self.geometry.S;
        let zero = C64::new(0.0, 0.0);
        Joints {
            along: Vector6::from_fn(|i, _| self.d[i] * velocity[i]),
            power_out: 0.5
                * force
                    .iter()
                    .zip(velocity.iter())
                    .map(|(f, v)| (f.conj() * v).re)
                    .sum::<f64>(),
            velocity_xyz: std::array::from_fn(|i| Vector3::new(zero, zero, velocity[i])),
            force_xyz: std::array::from_fn(|i| s[i].map(|x| C64::new(x, 0.0)) * f_bot[i]),
            velocity,
            force,
        }
    }

    /// The coupled solve in axial coordinates (docs/model.md §4) with the
    /// foundation as the limbs see it, `γ_ax`: `(v_S, f_top, f_bot)`.
    fn coupled(&self, omega: f64, force: &Vector6<C64>, gax: &Matrix6<C64>) -> Result<Ends, Error> {
        let inv_jw = C64::new(0.0, -1.0 / omega);
        // Ξ (F_C,ax = Ξ F_B1) and P (v_B1 = P F_B1), row by limb kind
        let (xi, p) = if self.all_massless {
            let mut p = *gax;
            for i in 0..6 {
                p[(i, i)] += self.limbs[i].flexibility(omega);
            }
            (None, p)
        } else {
            let (xi, p) = self.xi_and_p(omega, gax)?;
            (Some(xi), p)
        };
        // Θ = −(P + α22)⁻¹ α21, F_A = Θ F_S
        let mut a: M6 = [[C64::new(0.0, 0.0); 6]; 6];
        let mut rhs = [[C64::new(0.0, 0.0); 1]; 6];
        for i in 0..6 {
            let mut s = C64::new(0.0, 0.0);
            for j in 0..6 {
                a[i][j] = p[(i, j)] + self.Q[(i, j)] * inv_jw;
                s += self.JMinv[(i, j)] * force[j];
            }
            rhs[i][0] = -s * inv_jw;
        }
        if !solve6(&mut a, &mut rhs) {
            return Err(singular(omega, "the coupled system"));
        }
        let f_a = Vector6::from_fn(|i, _| rhs[i][0]);
        let f_top = -f_a;
        // F_C,ax = −Ξ Θ F_S (Eq. 34); Ξ = I for massless limbs
        let f_bot = match &xi {
            None => f_top,
            Some(xi) => mat_vec(xi, &f_top),
        };
        // v_S = α11 F_S + α12 F_A (Eq. 32)
        let mut r#gen = *force;
        for k in 0..6 {
            for i in 0..6 {
                r#gen[k] += self.J_S[(i, k)] * f_a[i];
            }
        }
        let v_s = Vector6::from_fn(|k, _| r#gen[k] * inv_jw / self.source.M[(k, k)]);
        Ok((v_s, f_top, f_bot))
    }

    /// Rows of Ξ and P for a mix of rod and massless limbs:
    /// rod i: `(γ_ax + β22)_i F_C = β21 F_B1,i`, `P_i = β11 e_i − β12 Ξ_i`
    /// (Eq. 35–36); massless i: `F_C,i = F_B1,i`, `P_i = (γ_ax Ξ)_i + y_i e_i`.
    fn xi_and_p(&self, omega: f64, gax: &Matrix6<C64>) -> Result<(Matrix6<C64>, Matrix6<C64>), Error> {
        let mut a = Matrix6::<C64>::zeros();
        let mut b = Matrix6::<C64>::zeros();
        let mut betas = [None; 6];
        for i in 0..6 {
            betas[i] = self.limbs[i].rod_mobility(omega);
            match betas[i] {
                Some((b11, b12)) => {
                    for j in 0..6 {
                        a[(i, j)] = gax[(i, j)];
                    }
                    a[(i, i)] += b11; // β22 = β11 for a uniform rod
                    b[(i, i)] = b12; // β21 = β12
                }
                None => {
                    a[(i, i)] = C64::new(1.0, 0.0);
                    b[(i, i)] = C64::new(1.0, 0.0);
                }
            }
        }
        let xi = a.lu().solve(&b).ok_or_else(|| singular(omega, "Ξ (Eq. 35)"))?;
        let gx = gax * xi;
        let mut p = Matrix6::zeros();
        for i in 0..6 {
            match betas[i] {
                Some((b11, b12)) => {
                    for j in 0..6 {
                        p[(i, j)] = -b12 * xi[(i, j)];
                    }
                    p[(i, i)] += b11;
                }
                None => {
                    for j in 0..6 {
                        p[(i, j)] = gx[(i, j)];
                    }
                    p[(i, i)] += self.limbs[i].flexibility(omega);
                }
            }
        }
        Ok((xi, p))
    }

    /// The response from the source's twist, the limbs' end forces and
    /// what the joints do: the elongation rates, P_in (Eq. 38), P_out (Eq.
    /// 39), the power dissipated in the limbs and the transmitted wrench.
    fn finish(
        &self,
        f_hz: f64,
        force: &Vector6<C64>,
        v_s: Vector6<C64>,
        f_top: Vector6<C64>,
        f_bot: Vector6<C64>,
        joints: Joints,
    ) -> Response {
        let mut v_top = Vector6::zeros();
        for i in 0..6 {
            let mut s = C64::new(0.0, 0.0);
            for k in 0..6 {
                s += self.J_S[(i, k)] * v_s[k];
            }
            v_top[i] = s;
        }
        let v_bot = joints.along;
        let elongation_rate = v_top - v_bot;
        let power_in = 0.5
            * force
                .iter()
                .zip(v_s.iter())
                .map(|(f, v)| (f.conj() * v).re)
                .sum::<f64>();
        let mut power_dissipated = 0.0;
        for i in 0..6 {
            power_dissipated += match self.limbs[i].model {
                LimbModel::SpringDamper => 0.5 * self.limbs[i].damping * elongation_rate[i].norm_sqr(),
                // net power into the rod: F_B1 = f_top at the top, F_B2 = −f_bot at the bottom
                LimbModel::Rod { .. } => 0.5 * ((f_top[i].conj() * v_top[i]).re - (f_bot[i].conj() * v_bot[i]).re),
            };
        }
        Response {
            frequency_hz: f_hz,
            force: *force,
            source_velocity: v_s,
            axial_force: f_top,
            axial_force_bottom: f_bot,
            elongation_rate,
            joint_velocity: joints.velocity,
            joint_force: joints.force,
            transmitted_wrench: self.J_S.map(|x| C64::new(x, 0.0)).transpose() * f_bot,
            power_in,
            power_out: joints.power_out,
            power_dissipated,
            transmissibility: joints.power_out / power_in,
            joint_velocity_xyz: joints.velocity_xyz,
            joint_force_xyz: joints.force_xyz,
        }
    }

    /// The paper's sequential formulation, literally (Eq. 29–36 in axial
    /// coordinates, docs/model.md §4.1), returning (Ξ, Θ) with
    /// `F_C,ax = −Ξ Θ F_S` and `F_A = Θ F_S`. For massless limbs the limit
    /// β → spring-damper is used (Ξ = I, `β11 − β12 Ξ → −(γ_ax + diag y)`).
    pub fn xi_theta(&self, f_hz: f64) -> Result<(Matrix6<C64>, Matrix6<C64>), Error> {
        if self.preload.is_some() {
            return Err(Error::field(
                "limbs.preload_stiffness",
                "the preload's geometric stiffness couples source and foundation directly: \
                 the sequential formula (Eq. 29–36) does not apply; use the dual assembly",
            ));
        }
        let omega = Self::omega(f_hz)?;
        let gamma = self.foundation_mobility(omega)?;
        let gax = Matrix6::from_fn(|i, j| gamma[(i, j)] * self.d[i] * self.d[j]);
        let (xi, p) = self.xi_and_p(omega, &gax)?;
        let alpha = self.alpha(omega);
        let a22: Matrix6<C64> = alpha.fixed_view::<6, 6>(6, 6).into();
        let a21: Matrix6<C64> = alpha.fixed_view::<6, 6>(6, 0).into();
        // Θ = (β12 Ξ − α22 − β11)⁻¹ α21 with β12Ξ − β11 = −P
        let m = -p - a22;
        let theta = m.lu().solve(&a21).ok_or_else(|| singular(omega, "Θ (Eq. 36)"))?;
        Ok((xi, theta))
    }

    /// Dual assembly with the limbs as interface (LM-FBS, docs/model.md §4.2):
    /// `Y = blkdiag(Y_S, γ, β_rods)`, signed Boolean/geometric `Bm`,
    /// `λ = (Bm Y Bmᵀ + diag y)⁻¹ Bm Y F_ext`, `u = Y (F_ext − Bmᵀ λ)`.
    /// Rod limbs are substructures of their own with rigid interfaces at both
    /// ends; massless limbs are interface flexibilities. `plate_force` is an
    /// external transverse force at the joints (+z), N (on a modal
    /// foundation too: along z, not along the limbs as the time domain's
    /// foundation inputs are).
    pub fn solve_dual(&self, f_hz: f64, force: &Vector6<C64>, plate_force: &Vector6<C64>) -> Result<Response, Error> {
        let omega = Self::omega(f_hz)?;
        check_force(force)?;
        check_force(plate_force)?;
        if self.projected.is_some() {
            return self.solve_modal_dual(f_hz, omega, force, plate_force);
        }
        let gamma = self.foundation_mobility(omega)?;
        let dual = self.dual_matrices(omega, &gamma)?;
        let n = dual.y.nrows();
        let mut fext = DVector::<C64>::zeros(n);
        for k in 0..6 {
            fext[k] = force[k];
            fext[6 + k] = plate_force[k];
        }
        let (lambda, u) = dual.respond(omega, fext)?;
        let v_s = Vector6::from_fn(|k, _| u[k]);
        let joint_velocity = Vector6::from_fn(|i, _| u[6 + i]);
        let f_top = Vector6::from_fn(|i, _| lambda[dual.top_row[i]]);
        let f_bot = Vector6::from_fn(|i, _| lambda[dual.bottom_row[i]]);
        // the force the isolator exerts on the plate (external force excluded)
        let mut joint_force = Vector6::from_fn(|i, _| self.d[i] * f_bot[i]);
        let geometric = self.preload.as_ref().map(|kg| {
            let x = SVector::<C64, 12>::from_fn(|k, _| u[k] / C64::new(0.0, omega));
            self.preload_forces(kg, &x)
        });
        if let Some((fc, _, _)) = &geometric {
            joint_force += fc;
        }
        let mut joints = self.transverse(joint_velocity, joint_force, &f_bot);
        if let Some((_, turned, _)) = &geometric {
            // the turned static forces in x, y and z (the in-plane parts go
            // into the plate's rigid in-plane support; z is `fc` above)
            for i in 0..6 {
                joints.force_xyz[i] += turned[i];
            }
        }
        let mut r = self.finish(f_hz, force, v_s, f_top, f_bot, joints);
        if let Some((_, _, w)) = geometric {
            r.transmitted_wrench += w;
        }
        Ok(r)
    }

    /// The preload's share of what the isolator exerts on the foundation at
    /// the displacements `x = [u; θ; w]` (docs/model.md §3.1): the transverse
    /// joint forces `−K_g[w, ·] x` (the turned forces' z, as K_g gives
    /// them), and [`Model::turned_forces`] with `δA_i = e_z w_i`.
    fn preload_forces(
        &self,
        kg: &crate::preload::GeometricStiffness,
        x: &SVector<C64, 12>,
    ) -> (Vector6<C64>, [Vector3<C64>; 6], Vector6<C64>) {
        let gx = kg.map(|v| C64::new(v, 0.0)) * x;
        let fc = Vector6::from_fn(|i, _| -gx[6 + i]);
        let zero = C64::new(0.0, 0.0);
        let (turned, w) = self.turned_forces(x.fixed_rows::<6>(0).into_owned(), |i| {
            Vector3::new(zero, zero, x[6 + i])
        });
        (fc, turned, w)
    }

    /// The turned static forces on the foundation at the source's
    /// displacement `q = [u; θ]` and joint i's `δA_i = moved(i)`,
    /// `δF_i = (f⁰_i/L_i)(I − S_i S_iᵀ) δd_i` in x, y, z (= `−K_g[A_i, ·] x`),
    /// and the variation of the resultant about c,
    /// `Σ_i [δF_i; (A_i − c) × δF_i + δA_i × f⁰_i S_i]` (docs/model.md §3.1).
    fn turned_forces(
        &self,
        q: Vector6<C64>,
        moved: impl Fn(usize) -> Vector3<C64>,
    ) -> ([Vector3<C64>; 6], Vector6<C64>) {
        let g = &self.geometry;
        let c = self.source.centre;
        let (du, dth) = (Vector3::new(q[0], q[1], q[2]), Vector3::new(q[3], q[4], q[5]));
        let mut w = Vector6::<C64>::zeros();
        let mut turned = [Vector3::<C64>::zeros(); 6];
        for i in 0..6 {
            let r = g.top[g.top_joint[i]] - c;
            let f0 = self.static_axial_force[i];
            let (df, shift) = crate::preload::turned_force_xyz(&g.S[i], &r, f0, g.length[i], &du, &dth, &moved(i));
            let m = (g.bottom[i] - c).map(|a| C64::new(a, 0.0)).cross(&df) + shift;
            for k in 0..3 {
                w[k] += df[k];
                w[3 + k] += m[k];
            }
            turned[i] = df;
        }
        (turned, w)
    }

    /// The coupled mobility of Eq. 37, `[v_S; v_C] = Γ [F_S; F_C]` with F_C
    /// here an external transverse force on the plate at the joints:
    /// `Γ = Y − Y Bmᵀ (Bm Y Bmᵀ + diag y)⁻¹ Bm Y` restricted to the source
    /// and joint DOFs (docs/model.md §4.2).
    pub fn coupled_mobility(&self, f_hz: f64) -> Result<SMatrix<C64, 12, 12>, Error> {
        let omega = Self::omega(f_hz)?;
        let gamma = self.foundation_mobility(omega)?;
        let full = self.dual_matrices(omega, &gamma)?.mobility(omega)?;
        Ok(SMatrix::<C64, 12, 12>::from_fn(|i, j| full[(i, j)]))
    }

    /// A modal foundation projected on the limbs' directions (`None` for
    /// the other foundations).
    pub(crate) fn projected(&self) -> Option<&Projected> {
        self.projected.as_ref()
    }

    /// How many joint DOFs the coupled mobility has: 18 (x, y, z of each
    /// joint) on a modal foundation, 6 (z) on the others.
    pub fn joint_dofs(&self) -> usize {
        if matches!(self.foundation, Foundation::Modal(_)) {
            18
        } else {
            6
        }
    }

    /// The foundation's mobility at the joints with the joint masses, over
    /// [`Model::joint_dofs`]: γ (Eq. 28) or, on a modal foundation, γ₃
    /// (docs/foundations.md).
    pub fn joint_mobility(&self, f_hz: f64) -> Result<DMatrix<C64>, Error> {
        match self.modal_mobility(f_hz)? {
            Some(g) => Ok(DMatrix::from_fn(18, 18, |i, j| g[(i, j)])),
            None => {
                let g = self.foundation_mobility(Self::omega(f_hz)?)?;
                Ok(DMatrix::from_fn(6, 6, |i, j| g[(i, j)]))
            }
        }
    }

    /// The coupled mobility Γ (Eq. 37) over the source's six DOFs and
    /// [`Model::joint_dofs`] joint DOFs: [`Model::coupled_mobility`], or on
    /// a modal foundation the same dual assembly with the joints' three
    /// directions, `Y = blkdiag(Y_S, γ₃, rods)`: a massless limb's interface
    /// row is `[J_S,i, −S_iᵀ at joint i]` with its flexibility, a rod's two
    /// rows join its ends' axial velocities to the source's joint
    /// (`J_S,i v_S − v_top`) and to the foundation's (`v_bottom − S_i · v_A,i`)
    /// through its two-port mobility (Eq. 24–26), its end DOFs internal.
    pub fn coupled_mobility_matrix(&self, f_hz: f64) -> Result<DMatrix<C64>, Error> {
        if self.projected.is_none() {
            let g = self.coupled_mobility(f_hz)?;
            return Ok(DMatrix::from_fn(12, 12, |i, j| g[(i, j)]));
        }
        let omega = Self::omega(f_hz)?;
        let full = self.modal_dual(f_hz, omega)?.mobility(omega)?;
        Ok(full.view((0, 0), (MODAL_OUTER, MODAL_OUTER)).into_owned())
    }

    /// The dual assembly on a modal foundation ([`Model::coupled_mobility_matrix`]):
    /// `Y = blkdiag(Y_S, γ₃, rods)` over the source, the joints' x, y, z and
    /// each rod's two ends; with the preload stiffness `K_g` (24 × 24 over
    /// `[u; θ; u_A]`, docs/model.md §3.1) joining source and joints,
    /// `Y' = Y (I + K_g Y/(jω))⁻¹` on the outer 24 DOFs.
    fn modal_dual(&self, f_hz: f64, omega: f64) -> Result<Dual, Error> {
        let p = self
            .projected
            .as_ref()
            .ok_or_else(|| Error::field("foundation.kind", "not modal"))?;
        let g3 = self
            .modal_mobility(f_hz)?
            .ok_or_else(|| Error::field("foundation.kind", "not modal"))?;
        let rods: Vec<(usize, (C64, C64))> = (0..6)
            .filter_map(|i| self.limbs[i].rod_mobility(omega).map(|m| (i, m)))
            .collect();
        let outer = MODAL_OUTER;
        let n = outer + 2 * rods.len();
        let rows = 6 + rods.len();
        let mut y = DMatrix::<C64>::zeros(n, n);
        let ys = self.source.mobility(omega);
        for i in 0..6 {
            for j in 0..6 {
                y[(i, j)] = ys[(i, j)];
            }
        }
        for i in 0..18 {
            for j in 0..18 {
                y[(6 + i, 6 + j)] = g3[(i, j)];
            }
        }
        if let Some(kg) = &self.preload_xyz {
            with_preload(&mut y, kg, omega)?;
        }
        let mut b = DMatrix::<C64>::zeros(rows, n);
        let mut flex = DMatrix::<C64>::zeros(rows, rows);
        let mut top_row = [0; 6];
        let mut bottom_row = [0; 6];
        for i in 0..6 {
            for k in 0..6 {
                b[(i, k)] = C64::new(self.J_S[(i, k)], 0.0);
            }
            top_row[i] = i;
            bottom_row[i] = match rods.iter().position(|&(r, _)| r == i) {
                None => {
                    flex[(i, i)] = self.limbs[i].flexibility(omega);
                    i
                }
                Some(r) => {
                    let (b11, b12) = rods[r].1;
                    let (t, bo) = (outer + 2 * r, outer + 2 * r + 1);
                    y[(t, t)] = b11;
                    y[(t, bo)] = b12;
                    y[(bo, t)] = b12;
                    y[(bo, bo)] = b11;
                    b[(i, t)] = C64::new(-1.0, 0.0);
                    b[(6 + r, bo)] = C64::new(1.0, 0.0);
                    6 + r
                }
            };
            for k in 0..3 {
                b[(bottom_row[i], 6 + 3 * i + k)] = C64::new(-p.directions[i][k], 0.0);
            }
        }
        let interface = &b * &y * b.transpose() + flex;
        Ok(Dual {
            y,
            b,
            interface,
            top_row,
            bottom_row,
        })
    }

    /// [`Model::solve_dual`] on a modal foundation (the preload stiffness's
    /// path there): `λ = (Bm Y' Bmᵀ + diag y)⁻¹ Bm Y' F_ext`,
    /// `u = Y' (F_ext − Bmᵀ λ)` over [`Model::modal_dual`], `plate_force`
    /// acting along z at the joints. The force on the foundation at joint i
    /// is the limb's `f_bot,i S_i` and the preload's turned static force `−K_g[u_A,i, ·] x`
    /// (`x = u/(jω)`), in three directions; P_out their power into the
    /// joints' 3-D velocities (Eq. 39).
    fn solve_modal_dual(
        &self,
        f_hz: f64,
        omega: f64,
        force: &Vector6<C64>,
        plate_force: &Vector6<C64>,
    ) -> Result<Response, Error> {
        let dual = self.modal_dual(f_hz, omega)?;
        let n = dual.y.nrows();
        let mut fext = DVector::<C64>::zeros(n);
        for k in 0..6 {
            fext[k] = force[k];
            fext[6 + 3 * k + 2] = plate_force[k];
        }
        let (lambda, u) = dual.respond(omega, fext)?;
        let v_s = Vector6::from_fn(|k, _| u[k]);
        let f_top = Vector6::from_fn(|i, _| lambda[dual.top_row[i]]);
        let f_bot = Vector6::from_fn(|i, _| lambda[dual.bottom_row[i]]);
        let s = &self.geometry.S;
        let velocity_xyz: [Vector3<C64>; 6] =
            std::array::from_fn(|i| Vector3::new(u[6 + 3 * i], u[7 + 3 * i], u[8 + 3 * i]));
        let mut force_xyz: [Vector3<C64>; 6] = std::array::from_fn(|i| s[i].map(|x| C64::new(x, 0.0)) * f_bot[i]);
        let mut wrench = Vector6::<C64>::zeros();
        if self.preload_xyz.is_some() {
            // the turned static forces, across the limbs, at x = u/(jω)
            let x = |k: usize| u[k] / C64::new(0.0, omega);
            let (turned, w) = self.turned_forces(Vector6::from_fn(|k, _| x(k)), |i| {
                Vector3::new(x(6 + 3 * i), x(7 + 3 * i), x(8 + 3 * i))
            });
            for i in 0..6 {
                force_xyz[i] += turned[i];
            }
            wrench = w;
        }
        let along = Vector6::from_fn(|i, _| (0..3).map(|k| velocity_xyz[i][k] * s[i][k]).sum::<C64>());
        let power_out = 0.5
            * (0..6)
                .map(|i| {
                    (0..3)
                        .map(|k| (force_xyz[i][k].conj() * velocity_xyz[i][k]).re)
                        .sum::<f64>()
                })
                .sum::<f64>();
        let joints = Joints {
            velocity: Vector6::from_fn(|i, _| velocity_xyz[i][2]),
            force: Vector6::from_fn(|i, _| force_xyz[i][2]),
            along,
            power_out,
            velocity_xyz,
            force_xyz,
        };
        let mut r = self.finish(f_hz, force, v_s, f_top, f_bot, joints);
        r.transmitted_wrench += wrench;
        Ok(r)
    }

    fn dual_matrices(&self, omega: f64, gamma: &Matrix6<C64>) -> Result<Dual, Error> {
        let rods: Vec<usize> = (0..6)
            .filter(|&i| self.limbs[i].rod_mobility(omega).is_some())
            .collect();
        let n = 12 + 2 * rods.len();
        let rows = 6 + rods.len();
        let mut y = DMatrix::<C64>::zeros(n, n);
        let ys = self.source.mobility(omega);
        for i in 0..6 {
            for j in 0..6 {
                y[(i, j)] = ys[(i, j)];
                y[(6 + i, 6 + j)] = gamma[(i, j)];
            }
        }
        if let Some(kg) = &self.preload {
            with_preload(&mut y, kg, omega)?;
        }
        let mut b = DMatrix::<C64>::zeros(rows, n);
        let mut flex = DMatrix::<C64>::zeros(rows, rows);
        let mut top_row = [0; 6];
        let mut bottom_row = [0; 6];
        let mut next_row = 6;
        for i in 0..6 {
            match self.limbs[i].rod_mobility(omega) {
                None => {
                    for k in 0..6 {
                        b[(i, k)] = C64::new(self.J_S[(i, k)], 0.0);
                    }
                    b[(i, 6 + i)] = C64::new(-self.d[i], 0.0);
                    flex[(i, i)] = self.limbs[i].flexibility(omega);
                    top_row[i] = i;
                    bottom_row[i] = i;
                }
                Some((b11, b12)) => {
                    let r = rods.iter().position(|&x| x == i).expect("listed");
                    let (t, bo) = (12 + 2 * r, 13 + 2 * r);
                    y[(t, t)] = b11;
                    y[(t, bo)] = b12;
                    y[(bo, t)] = b12;
                    y[(bo, bo)] = b11;
                    // top: axial velocity of the source's joint − rod top velocity
                    for k in 0..6 {
                        b[(i, k)] = C64::new(self.J_S[(i, k)], 0.0);
                    }
                    b[(i, t)] = C64::new(-1.0, 0.0);
                    // bottom: rod bottom velocity − axial velocity of the plate's joint
                    b[(next_row, bo)] = C64::new(1.0, 0.0);
                    b[(next_row, 6 + i)] = C64::new(-self.d[i], 0.0);
                    top_row[i] = i;
                    bottom_row[i] = next_row;
                    next_row += 1;
                }
            }
        }
        let interface = &b * &y * b.transpose() + flex;
        Ok(Dual {
            y,
            b,
            interface,
            top_row,
            bottom_row,
        })
    }

    /// Number of plate modes kept (after completing a degenerate pair).
    pub fn plate_mode_count(&self) -> usize {
        match &self.foundation {
            Foundation::Plate(p) => p.modes.len(),
            _ => 0,
        }
    }

    /// The harmonic case of the description (its excitation).
    pub fn excitation_case(&self) -> Result<Response, Error> {
        let e = &self.config.excitation;
        let f = Vector6::from_fn(|k, _| C64::new(e.amplitude[k], 0.0));
        self.solve(e.frequency, &f)
    }
}

/// The outer DOFs of the dual assembly on a modal foundation: the source's
/// six and the joints' x, y, z.
const MODAL_OUTER: usize = 24;

struct Dual {
    y: DMatrix<C64>,
    b: DMatrix<C64>,
    interface: DMatrix<C64>,
    top_row: [usize; 6],
    bottom_row: [usize; 6],
}

impl Dual {
    /// `λ = (Bm Y Bmᵀ + diag y)⁻¹ Bm Y F_ext` and `u = Y (F_ext − Bmᵀ λ)`.
    fn respond(&self, omega: f64, fext: DVector<C64>) -> Result<(DVector<C64>, DVector<C64>), Error> {
        let yf = &self.y * &fext;
        let lambda = self
            .interface
            .clone()
            .lu()
            .solve(&(&self.b * &yf))
            .ok_or_else(|| singular(omega, "the interface problem"))?;
        let u = &self.y * (fext - self.b.transpose() * &lambda);
        Ok((lambda, u))
    }

    /// The coupled mobility over every DOF of Y,
    /// `Y − Y Bmᵀ (Bm Y Bmᵀ + diag y)⁻¹ Bm Y` (Eq. 37).
    fn mobility(&self, omega: f64) -> Result<DMatrix<C64>, Error> {
        let by = &self.b * &self.y;
        let x = self
            .interface
            .clone()
            .lu()
            .solve(&by)
            .ok_or_else(|| singular(omega, "the interface problem"))?;
        Ok(&self.y - by.transpose() * x)
    }
}

/// The preload's geometric stiffness `kg` (over Y's first N DOFs: the
/// source's and the joints') joining source and foundation (docs/model.md
/// §3.1): `Y' = (Y⁻¹ + K_g/(jω))⁻¹ = Y (I + K_g Y/(jω))⁻¹`, valid for γ = 0.
fn with_preload<const N: usize>(y: &mut DMatrix<C64>, kg: &SMatrix<f64, N, N>, omega: f64) -> Result<(), Error> {
    let yn = SMatrix::<C64, N, N>::from_fn(|i, j| y[(i, j)]);
    let kc = kg.map(|v| C64::new(v, 0.0)) / C64::new(0.0, omega);
    let m = SMatrix::<C64, N, N>::identity() + kc * yn;
    let inv = m
        .try_inverse()
        .ok_or_else(|| singular(omega, "the source and foundation with the preload stiffness"))?;
    let yp = yn * inv;
    for i in 0..N {
        for j in 0..N {
            y[(i, j)] = yp[(i, j)];
        }
    }
    Ok(())
}

/// `a x` by plain loops (nalgebra's generic complex product is slower here).
#[inline]
fn mat_vec(a: &Matrix6<C64>, x: &Vector6<C64>) -> Vector6<C64> {
    let mut y = Vector6::zeros();
    for j in 0..6 {
        let xj = x[j];
        for i in 0..6 {
            y[i] += a[(i, j)] * xj;
        }
    }
    y
}

/// A system that cannot be solved at one frequency, named by what it
/// belongs to (the foundation's values, or the isolator's as a whole), not
/// by the frequency: a frequency is only where the values show it.
fn singular(omega: f64, what: &str) -> Error {
    let field = if what.starts_with("the foundation") {
        "foundation"
    } else {
        "isolator"
    };
    Error::field(
        field,
        format!(
            "{what} is singular at {:.6} Hz: an undamped resonance there, or values too extreme for double \
             precision (check the values of the {}: dimensions, density, modulus, loss factor, stiffness, damping)",
            omega / (2.0 * PI),
            if field == "foundation" {
                "foundation and, with static joint masses, the source's weight"
            } else {
                "source, limbs and foundation"
            }
        ),
    )
}

pub(crate) fn check_force(force: &Vector6<C64>) -> Result<(), Error> {
    for k in 0..6 {
        if !(force[k].re.is_finite() && force[k].im.is_finite()) {
            return Err(Error::field(
                format!("force.{}", crate::WRENCH[k]),
                format!("must be finite, got {}", force[k]),
            ));
        }
    }
    Ok(())
}
