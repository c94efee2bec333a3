//! The variable tables of the four FMUs (docs/fmus.md §1–§2), each listed once:
//! the binary resolves value references through them, and the xtask
//! renders `modelDescription.xml` from them. All four share one parameter
//! set ([`Params`]); each table exposes the part its model uses.

use isolator_model::config::{
    DampingModel, Excitation, FoundationConfig, FoundationKind, IsolatorConfig, JointMasses, LimbConfig, PlateConfig,
    SourceConfig,
};
use isolator_model::Error;
use nalgebra::Vector3;

/// The model identifier of the whole system (the default build).
pub const MODEL_IDENTIFIER: &str = "MultiDimIsolator";

/// Which of the four FMUs (docs/fmus.md §1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ModelKind {
    /// The whole system: source on the six limbs on the plate (docs/model.md §5).
    MultiDimIsolator,
    /// The six limbs alone: joint velocities in, joint forces out.
    IsolatorMount,
    /// The rigid source: top-joint forces and a wrench in, velocities out.
    RigidSource,
    /// The clamped plate with joint masses: joint forces in, velocities out.
    PlateFoundation,
}

impl ModelKind {
    /// All four, in the order the xtask builds them.
    pub const ALL: [ModelKind; 4] = [
        ModelKind::MultiDimIsolator,
        ModelKind::IsolatorMount,
        ModelKind::RigidSource,
        ModelKind::PlateFoundation,
    ];

    /// The modelIdentifier (and the shared library's file stem).
    pub fn identifier(self) -> &'static str {
        match self {
            ModelKind::MultiDimIsolator => "MultiDimIsolator",
            ModelKind::IsolatorMount => "IsolatorMount",
            ModelKind::RigidSource => "RigidSource",
            ModelKind::PlateFoundation => "PlateFoundation",
        }
    }

    /// The kind with this modelIdentifier.
    pub fn from_identifier(id: &str) -> Option<ModelKind> {
        ModelKind::ALL.into_iter().find(|k| k.identifier() == id)
    }

    /// Number of Real inputs.
    pub fn n_inputs(self) -> usize {
        match self {
            ModelKind::MultiDimIsolator => 6,
            ModelKind::IsolatorMount => 27,
            ModelKind::RigidSource => 15,
            ModelKind::PlateFoundation => 18,
        }
    }

    /// Whether the FMU uses first input derivatives (first-order hold).
    pub fn can_interpolate_inputs(self) -> bool {
        self != ModelKind::MultiDimIsolator
    }

    /// Highest order of output derivatives the FMU gives
    /// (fmi2GetRealOutputDerivatives).
    pub fn max_output_derivative_order(self) -> u32 {
        match self {
            ModelKind::MultiDimIsolator => 0,
            _ => 1,
        }
    }
}

/// FMI causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Set before initialization.
    Parameter,
    /// Set during the simulation.
    Input,
    /// Computed.
    Output,
}

/// FMI variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// Fixed after initialization.
    Fixed,
    /// Continuous-time real.
    Continuous,
}

/// Variable type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// fmi2Real.
    Real,
    /// fmi2Integer.
    Integer,
    /// fmi2Boolean.
    Boolean,
}

/// A start value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    /// Real start.
    Real(f64),
    /// Integer start.
    Integer(i32),
    /// Boolean start.
    Boolean(bool),
    /// No start (calculated outputs).
    None,
}

/// The outputs, in the order of [`Outputs`](isolator_model::timedomain::Outputs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Out {
    /// `source.vx` … `source.wz`.
    SourceVelocity(usize),
    /// `limb[i].f`.
    AxialForce(usize),
    /// `joint[i].v`.
    JointVelocity(usize),
    /// `joint[i].F`.
    JointForce(usize),
    /// `power.in`.
    PowerIn,
    /// `power.out`.
    PowerOut,
    /// `power.diss`.
    PowerDiss,
    /// `energy.in`.
    EnergyIn,
    /// `energy.out`.
    EnergyOut,
    /// `energy.diss`.
    EnergyDiss,
    /// Mount: `top[j].Fx|Fy|Fz`, force the mount exerts on top joint j.
    TopForce(usize, usize),
    /// Mount: `bottom[i].Fx|Fy|Fz`, force the mount exerts on bottom joint i.
    BottomForce(usize, usize),
    /// Source: `top[j].vx|vy|vz`, velocity of top joint j.
    TopVelocity(usize, usize),
    /// Plate: `bottom[i].vx|vy|vz`, velocity of bottom joint i.
    BottomVelocity(usize, usize),
}

/// Parameter fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Par {
    /// `limb[i].k`.
    K(usize),
    /// `limb[i].c`.
    C(usize),
    /// `limb[i].topJoint` (1–3).
    TopJoint(usize),
    /// `B[j].x|y|z`.
    Top(usize, usize),
    /// `A[i].x|y|z`.
    Bottom(usize, usize),
    /// `source.radius`.
    SourceRadius,
    /// `source.height`.
    SourceHeight,
    /// `source.density`.
    SourceDensity,
    /// `source.c.x|y|z`.
    Centre(usize),
    /// `foundation.rigid`.
    Rigid,
    /// `plate.radius`.
    PlateRadius,
    /// `plate.thickness`.
    PlateThickness,
    /// `plate.density`.
    PlateDensity,
    /// `plate.E`.
    PlateE,
    /// `plate.nu`.
    PlateNu,
    /// `plate.eta`.
    PlateEta,
    /// `plate.nModes`.
    NModes,
    /// `plate.residualFlexibility`.
    Residual,
    /// `plate.staticJointMasses`.
    StaticJointMasses,
    /// `joint[i].mass`.
    JointMass(usize),
    /// `excitation.frequency`.
    ExcFrequency,
    /// `excitation.Fx` … `excitation.Mz`.
    ExcAmplitude(usize),
    /// `excitation.startSteady`.
    StartSteady,
}

/// Where a variable's value lives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Slot {
    /// Input k of the model's input vector (its order:
    /// `MultiDimIsolator` the source wrench; `IsolatorMount` top-joint then
    /// bottom-joint velocities; `RigidSource` top-joint forces then the
    /// wrench; `PlateFoundation` bottom-joint forces — x, y, z per joint).
    Input(usize),
    /// An output.
    Output(Out),
    /// A parameter.
    Param(Par),
}

/// What range a parameter's value must lie in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// Any finite number.
    Finite,
    /// `> 0`.
    Positive,
    /// `≥ 0`.
    NonNegative,
    /// Open interval.
    Open(f64, f64),
    /// Integer interval (inclusive).
    Int(i32, i32),
    /// Any Boolean.
    Any,
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Structured name.
    pub name: String,
    /// Value reference.
    pub vr: u32,
    /// Type.
    pub kind: Kind,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Unit name (declared in UnitDefinitions), if any.
    pub unit: Option<&'static str>,
    /// Description.
    pub description: String,
    /// Start value.
    pub start: Start,
    /// Where the value lives.
    pub slot: Slot,
    /// Physical range (parameters and inputs).
    pub range: Range,
}

/// Unit names and their SI base-unit exponents (kg, m, s, A, K, mol, cd, rad).
pub const UNITS: [(&str, [i32; 8]); 15] = [
    ("N", [1, 1, -2, 0, 0, 0, 0, 0]),
    ("N.m", [1, 2, -2, 0, 0, 0, 0, 0]),
    ("m", [0, 1, 0, 0, 0, 0, 0, 0]),
    ("m/s", [0, 1, -1, 0, 0, 0, 0, 0]),
    ("rad/s", [0, 0, -1, 0, 0, 0, 0, 1]),
    ("W", [1, 2, -3, 0, 0, 0, 0, 0]),
    ("J", [1, 2, -2, 0, 0, 0, 0, 0]),
    ("N/m", [1, 0, -2, 0, 0, 0, 0, 0]),
    ("N.s/m", [1, 0, -1, 0, 0, 0, 0, 0]),
    ("Hz", [0, 0, -1, 0, 0, 0, 0, 0]),
    ("kg", [1, 0, 0, 0, 0, 0, 0, 0]),
    ("kg/m3", [1, -3, 0, 0, 0, 0, 0, 0]),
    ("Pa", [1, -1, -2, 0, 0, 0, 0, 0]),
    ("1", [0, 0, 0, 0, 0, 0, 0, 0]),
    ("s", [0, 0, 1, 0, 0, 0, 0, 0]),
];

const XYZ: [&str; 3] = ["x", "y", "z"];
const WRENCH: [&str; 6] = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];
const TWIST: [&str; 6] = ["vx", "vy", "vz", "wx", "wy", "wz"];

/// Every parameter value of one instance (the config, as FMU parameters).
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// Limb stiffnesses, N/m.
    pub k: [f64; 6],
    /// Limb dampings, N·s/m.
    pub c: [f64; 6],
    /// Top joint of each limb, 1–3.
    pub top_joint: [i32; 6],
    /// B1–B3.
    pub top: [[f64; 3]; 3],
    /// A1–A6.
    pub bottom: [[f64; 3]; 6],
    /// Source cylinder radius, height, density.
    pub source: [f64; 3],
    /// Source centre of mass.
    pub centre: [f64; 3],
    /// Rigid foundation instead of the plate.
    pub rigid: bool,
    /// Plate radius, thickness, density, E, ν, η.
    pub plate: [f64; 6],
    /// Plate modes kept.
    pub n_modes: i32,
    /// Residual flexibility on.
    pub residual: bool,
    /// Joint masses from the static preload (else `joint_mass`).
    pub static_joint_masses: bool,
    /// Joint masses used when `static_joint_masses` is false, kg.
    pub joint_mass: [f64; 6],
    /// Internal excitation frequency, Hz.
    pub exc_frequency: f64,
    /// Internal excitation amplitude.
    pub exc_amplitude: [f64; 6],
    /// Start on the excitation's periodic steady state.
    pub start_steady: bool,
}

impl Params {
    /// The parameters of a config. The internal excitation's amplitudes
    /// default to 0 (docs/fmus.md §2) and its frequency to the config's; the centre
    /// of mass and the joint masses are made explicit.
    pub fn from_config(cfg: &IsolatorConfig) -> Result<Self, Error> {
        let plate = match &cfg.foundation.kind {
            FoundationKind::ClampedPlate(p) => {
                if p.damping_model == DampingModel::Hysteretic {
                    return Err(Error::field(
                        "foundation.damping_model",
                        "the FMU is a time-domain model: hysteretic damping cannot be realised; use \"viscous\"",
                    ));
                }
                Some(p.clone())
            }
            FoundationKind::Rigid => None,
            FoundationKind::Tabulated { .. } => return Err(Error::field(
                "foundation.kind",
                "a tabulated foundation has no time-domain realisation; the FMU needs \"clamped-plate\" or \"rigid\"",
            )),
        };
        for (i, l) in cfg.limbs.iter().enumerate() {
            if l.mass > 0.0 {
                return Err(Error::field(
                    format!("limbs.mass[{i}]"),
                    "rod limbs have no time-domain realisation; the FMU needs massless limbs",
                ));
            }
        }
        let model = isolator_model::Model::new(cfg)?;
        let p = plate.unwrap_or(PlateConfig {
            radius: 0.32,
            thickness: 0.003,
            density: 7850.0,
            youngs_modulus: 6.5e10,
            poisson_ratio: 0.33,
            loss_factor: 0.02,
            damping_model: DampingModel::Viscous,
            modes: 30,
            residual_flexibility: true,
        });
        let v = |x: &Vector3<f64>| [x.x, x.y, x.z];
        Ok(Params {
            k: std::array::from_fn(|i| cfg.limbs[i].stiffness),
            c: std::array::from_fn(|i| cfg.limbs[i].damping),
            top_joint: std::array::from_fn(|i| cfg.limbs[i].top_joint as i32 + 1),
            top: std::array::from_fn(|j| v(&cfg.top[j])),
            bottom: std::array::from_fn(|i| v(&cfg.bottom[i])),
            source: [cfg.source.radius, cfg.source.height, cfg.source.density],
            centre: v(&model.source.centre),
            rigid: matches!(cfg.foundation.kind, FoundationKind::Rigid),
            plate: [
                p.radius,
                p.thickness,
                p.density,
                p.youngs_modulus,
                p.poisson_ratio,
                p.loss_factor,
            ],
            n_modes: p.modes as i32,
            residual: p.residual_flexibility,
            static_joint_masses: cfg.foundation.joint_masses == JointMasses::Static,
            joint_mass: model.joint_mass,
            exc_frequency: cfg.excitation.frequency,
            exc_amplitude: [0.0; 6],
            start_steady: false,
        })
    }

    /// The isolator these parameters describe.
    pub fn to_config(&self, name: &str) -> IsolatorConfig {
        let v = |a: &[f64; 3]| Vector3::new(a[0], a[1], a[2]);
        let kind = if self.rigid {
            FoundationKind::Rigid
        } else {
            FoundationKind::ClampedPlate(PlateConfig {
                radius: self.plate[0],
                thickness: self.plate[1],
                density: self.plate[2],
                youngs_modulus: self.plate[3],
                poisson_ratio: self.plate[4],
                loss_factor: self.plate[5],
                damping_model: DampingModel::Viscous,
                modes: self.n_modes.max(1) as usize,
                residual_flexibility: self.residual,
            })
        };
        IsolatorConfig {
            name: name.to_string(),
            source: SourceConfig {
                radius: self.source[0],
                height: self.source[1],
                density: self.source[2],
                centre: Some(v(&self.centre)),
            },
            top: std::array::from_fn(|j| v(&self.top[j])),
            bottom: std::array::from_fn(|i| v(&self.bottom[i])),
            limbs: std::array::from_fn(|i| LimbConfig {
                top_joint: (self.top_joint[i].clamp(1, 3) - 1) as usize,
                stiffness: self.k[i],
                damping: self.c[i],
                mass: 0.0,
            }),
            foundation: FoundationConfig {
                kind,
                joint_masses: if self.rigid {
                    JointMasses::None
                } else if self.static_joint_masses {
                    JointMasses::Static
                } else {
                    JointMasses::Given(self.joint_mass)
                },
            },
            excitation: Excitation {
                frequency: self.exc_frequency,
                amplitude: self.exc_amplitude,
            },
        }
    }

    /// Real parameter value.
    pub fn real(&self, p: Par) -> f64 {
        match p {
            Par::K(i) => self.k[i],
            Par::C(i) => self.c[i],
            Par::Top(j, a) => self.top[j][a],
            Par::Bottom(i, a) => self.bottom[i][a],
            Par::SourceRadius => self.source[0],
            Par::SourceHeight => self.source[1],
            Par::SourceDensity => self.source[2],
            Par::Centre(a) => self.centre[a],
            Par::PlateRadius => self.plate[0],
            Par::PlateThickness => self.plate[1],
            Par::PlateDensity => self.plate[2],
            Par::PlateE => self.plate[3],
            Par::PlateNu => self.plate[4],
            Par::PlateEta => self.plate[5],
            Par::JointMass(i) => self.joint_mass[i],
            Par::ExcFrequency => self.exc_frequency,
            Par::ExcAmplitude(i) => self.exc_amplitude[i],
            _ => f64::NAN,
        }
    }

    /// Sets a Real parameter (the range was checked by the caller).
    pub fn set_real(&mut self, p: Par, x: f64) {
        match p {
            Par::K(i) => self.k[i] = x,
            Par::C(i) => self.c[i] = x,
            Par::Top(j, a) => self.top[j][a] = x,
            Par::Bottom(i, a) => self.bottom[i][a] = x,
            Par::SourceRadius => self.source[0] = x,
            Par::SourceHeight => self.source[1] = x,
            Par::SourceDensity => self.source[2] = x,
            Par::Centre(a) => self.centre[a] = x,
            Par::PlateRadius => self.plate[0] = x,
            Par::PlateThickness => self.plate[1] = x,
            Par::PlateDensity => self.plate[2] = x,
            Par::PlateE => self.plate[3] = x,
            Par::PlateNu => self.plate[4] = x,
            Par::PlateEta => self.plate[5] = x,
            Par::JointMass(i) => self.joint_mass[i] = x,
            Par::ExcFrequency => self.exc_frequency = x,
            Par::ExcAmplitude(i) => self.exc_amplitude[i] = x,
            _ => {}
        }
    }

    /// Integer parameter value.
    pub fn integer(&self, p: Par) -> i32 {
        match p {
            Par::TopJoint(i) => self.top_joint[i],
            Par::NModes => self.n_modes,
            _ => 0,
        }
    }

    /// Sets an Integer parameter.
    pub fn set_integer(&mut self, p: Par, x: i32) {
        match p {
            Par::TopJoint(i) => self.top_joint[i] = x,
            Par::NModes => self.n_modes = x,
            _ => {}
        }
    }

    /// Boolean parameter value.
    pub fn boolean(&self, p: Par) -> bool {
        match p {
            Par::Rigid => self.rigid,
            Par::Residual => self.residual,
            Par::StaticJointMasses => self.static_joint_masses,
            Par::StartSteady => self.start_steady,
            _ => false,
        }
    }

    /// Sets a Boolean parameter.
    pub fn set_boolean(&mut self, p: Par, x: bool) {
        match p {
            Par::Rigid => self.rigid = x,
            Par::Residual => self.residual = x,
            Par::StaticJointMasses => self.static_joint_masses = x,
            Par::StartSteady => self.start_steady = x,
            _ => {}
        }
    }
}

struct Builder {
    vars: Vec<Variable>,
}

impl Builder {
    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        name: String,
        kind: Kind,
        causality: Causality,
        unit: Option<&'static str>,
        description: String,
        start: Start,
        slot: Slot,
        range: Range,
    ) {
        let variability = match causality {
            Causality::Parameter => Variability::Fixed,
            _ => Variability::Continuous,
        };
        let vr = self.vars.len() as u32;
        self.vars.push(Variable {
            name,
            vr,
            kind,
            causality,
            variability,
            unit,
            description,
            start,
            slot,
            range,
        });
    }
    fn real_par(&mut self, name: String, unit: &'static str, description: String, p: &Params, par: Par, range: Range) {
        self.push(
            name,
            Kind::Real,
            Causality::Parameter,
            Some(unit),
            description,
            Start::Real(p.real(par)),
            Slot::Param(par),
            range,
        );
    }
    fn out(&mut self, name: String, unit: &'static str, description: String, o: Out) {
        self.push(
            name,
            Kind::Real,
            Causality::Output,
            Some(unit),
            description,
            Start::None,
            Slot::Output(o),
            Range::Finite,
        );
    }
}

/// The table of `MultiDimIsolator` with the defaults of `p`.
pub fn table(p: &Params) -> Vec<Variable> {
    table_of(ModelKind::MultiDimIsolator, p)
}

/// The table of `kind` with the defaults of `p`.
pub fn table_of(kind: ModelKind, p: &Params) -> Vec<Variable> {
    let mut b = Builder { vars: Vec::new() };
    match kind {
        ModelKind::MultiDimIsolator => {
            b.wrench_inputs(0);
            b.twist_outputs();
            b.axial_outputs();
            b.joint_outputs();
            b.power_outputs();
            b.limb_params(p, true);
            b.top_coordinates(p);
            b.bottom_coordinates(p);
            b.source_params(p);
            b.plate_params(p, true);
            b.excitation_params(p, true);
        }
        ModelKind::IsolatorMount => {
            for j in 0..3 {
                for a in 0..3 {
                    b.input(
                        format!("top[{}].v{}", j + 1, XYZ[a]),
                        "m/s",
                        format!("velocity {} of top joint B{} (on the source)", XYZ[a], j + 1),
                        3 * j + a,
                    );
                }
            }
            for i in 0..6 {
                for a in 0..3 {
                    b.input(
                        format!("bottom[{}].v{}", i + 1, XYZ[a]),
                        "m/s",
                        format!("velocity {} of bottom joint A{} (on the foundation)", XYZ[a], i + 1),
                        9 + 3 * i + a,
                    );
                }
            }
            for j in 0..3 {
                for a in 0..3 {
                    b.out(
                        format!("top[{}].F{}", j + 1, XYZ[a]),
                        "N",
                        format!(
                            "force {} the mount exerts on the source at top joint B{}",
                            XYZ[a],
                            j + 1
                        ),
                        Out::TopForce(j, a),
                    );
                }
            }
            for i in 0..6 {
                for a in 0..3 {
                    b.out(
                        format!("bottom[{}].F{}", i + 1, XYZ[a]),
                        "N",
                        format!(
                            "force {} the mount exerts on the foundation at bottom joint A{}",
                            XYZ[a],
                            i + 1
                        ),
                        Out::BottomForce(i, a),
                    );
                }
            }
            b.axial_outputs();
            b.limb_params(p, false);
            b.top_coordinates(p);
            b.bottom_coordinates(p);
        }
        ModelKind::RigidSource => {
            for j in 0..3 {
                for a in 0..3 {
                    b.input(
                        format!("top[{}].F{}", j + 1, XYZ[a]),
                        "N",
                        format!(
                            "force {} on the source at top joint B{} (from the mount)",
                            XYZ[a],
                            j + 1
                        ),
                        3 * j + a,
                    );
                }
            }
            b.wrench_inputs(9);
            for j in 0..3 {
                for a in 0..3 {
                    b.out(
                        format!("top[{}].v{}", j + 1, XYZ[a]),
                        "m/s",
                        format!("velocity {} of top joint B{}", XYZ[a], j + 1),
                        Out::TopVelocity(j, a),
                    );
                }
            }
            b.twist_outputs();
            b.top_coordinates(p);
            b.source_params(p);
            b.excitation_params(p, false);
        }
        ModelKind::PlateFoundation => {
            for i in 0..6 {
                for a in 0..3 {
                    b.input(
                        format!("bottom[{}].F{}", i + 1, XYZ[a]),
                        "N",
                        format!(
                            "force {} on the plate at bottom joint A{}{}",
                            XYZ[a],
                            i + 1,
                            if a < 2 {
                                " (in-plane: taken by the rigid in-plane support)"
                            } else {
                                " (transverse, +z down)"
                            }
                        ),
                        3 * i + a,
                    );
                }
            }
            for i in 0..6 {
                for a in 0..3 {
                    b.out(
                        format!("bottom[{}].v{}", i + 1, XYZ[a]),
                        "m/s",
                        format!(
                            "velocity {} of bottom joint A{}{}",
                            XYZ[a],
                            i + 1,
                            if a < 2 {
                                " (in-plane: always 0)"
                            } else {
                                " (transverse, +z down)"
                            }
                        ),
                        Out::BottomVelocity(i, a),
                    );
                }
            }
            b.bottom_coordinates(p);
            b.plate_params(p, false);
        }
    }
    b.vars
}

impl Builder {
    fn input(&mut self, name: String, unit: &'static str, description: String, k: usize) {
        self.push(
            name,
            Kind::Real,
            Causality::Input,
            Some(unit),
            description,
            Start::Real(0.0),
            Slot::Input(k),
            Range::Finite,
        );
    }

    fn wrench_inputs(&mut self, first: usize) {
        for k in 0..6 {
            self.input(
                format!("source.{}", WRENCH[k]),
                if k < 3 { "N" } else { "N.m" },
                format!(
                    "{} of the external wrench on the source at its centre of mass (global axes, z down)",
                    if k < 3 {
                        format!("force {}", XYZ[k])
                    } else {
                        format!("moment about {}", XYZ[k - 3])
                    }
                ),
                first + k,
            );
        }
    }

    fn twist_outputs(&mut self) {
        for k in 0..6 {
            self.out(
                format!("source.{}", TWIST[k]),
                if k < 3 { "m/s" } else { "rad/s" },
                format!(
                    "{} of the source at its centre of mass",
                    if k < 3 {
                        format!("velocity along {}", XYZ[k])
                    } else {
                        format!("angular velocity about {}", XYZ[k - 3])
                    }
                ),
                Out::SourceVelocity(k),
            );
        }
    }

    fn axial_outputs(&mut self) {
        for i in 0..6 {
            self.out(
                format!("limb[{}].f", i + 1),
                "N",
                format!("axial force of limb {}, tension positive", i + 1),
                Out::AxialForce(i),
            );
        }
    }
    fn joint_outputs(&mut self) {
        for i in 0..6 {
            self.out(
                format!("joint[{}].v", i + 1),
                "m/s",
                format!("transverse velocity (+z, down) of bottom joint A{}", i + 1),
                Out::JointVelocity(i),
            );
        }
        for i in 0..6 {
            self.out(
                format!("joint[{}].F", i + 1),
                "N",
                format!(
                    "transverse force (+z) the isolator exerts on the foundation at A{}",
                    i + 1
                ),
                Out::JointForce(i),
            );
        }
    }

    fn power_outputs(&mut self) {
        let rows: [(&str, &'static str, &str, Out); 6] = [
            (
                "power.in",
                "W",
                "instantaneous power into the source, F_S·v_S",
                Out::PowerIn,
            ),
            (
                "power.out",
                "W",
                "instantaneous power into the foundation, F_C·v_C",
                Out::PowerOut,
            ),
            (
                "power.diss",
                "W",
                "instantaneous power dissipated in the limbs, Σ c_i ė_i²",
                Out::PowerDiss,
            ),
            (
                "energy.in",
                "J",
                "energy into the source since the start",
                Out::EnergyIn,
            ),
            (
                "energy.out",
                "J",
                "energy into the foundation since the start",
                Out::EnergyOut,
            ),
            (
                "energy.diss",
                "J",
                "energy dissipated in the limbs since the start",
                Out::EnergyDiss,
            ),
        ];
        for (name, unit, description, o) in rows {
            self.out(name.into(), unit, description.into(), o);
        }
    }

    /// `limb[i].k`, `limb[i].c`, and (when the topology is a parameter)
    /// `limb[i].topJoint`.
    fn limb_params(&mut self, p: &Params, top_joint: bool) {
        for i in 0..6 {
            self.real_par(
                format!("limb[{}].k", i + 1),
                "N/m",
                format!("axial stiffness of limb {}", i + 1),
                p,
                Par::K(i),
                Range::Positive,
            );
            self.real_par(
                format!("limb[{}].c", i + 1),
                "N.s/m",
                format!("axial damping of limb {}", i + 1),
                p,
                Par::C(i),
                Range::NonNegative,
            );
        }
        if !top_joint {
            return;
        }
        for i in 0..6 {
            self.push(
                format!("limb[{}].topJoint", i + 1),
                Kind::Integer,
                Causality::Parameter,
                None,
                format!("top joint (1–3) limb {} runs to", i + 1),
                Start::Integer(p.top_joint[i]),
                Slot::Param(Par::TopJoint(i)),
                Range::Int(1, 3),
            );
        }
    }

    fn top_coordinates(&mut self, p: &Params) {
        for j in 0..3 {
            for a in 0..3 {
                self.real_par(
                    format!("B[{}].{}", j + 1, XYZ[a]),
                    "m",
                    format!("{} of top joint B{}", XYZ[a], j + 1),
                    p,
                    Par::Top(j, a),
                    Range::Finite,
                );
            }
        }
    }

    fn bottom_coordinates(&mut self, p: &Params) {
        for i in 0..6 {
            for a in 0..3 {
                self.real_par(
                    format!("A[{}].{}", i + 1, XYZ[a]),
                    "m",
                    format!("{} of bottom joint A{} (z must be 0)", XYZ[a], i + 1),
                    p,
                    Par::Bottom(i, a),
                    Range::Finite,
                );
            }
        }
    }

    fn source_params(&mut self, p: &Params) {
        let rows = [
            (
                "source.radius",
                "m",
                "radius of the cylindrical source",
                Par::SourceRadius,
            ),
            (
                "source.height",
                "m",
                "height of the cylindrical source",
                Par::SourceHeight,
            ),
            ("source.density", "kg/m3", "density of the source", Par::SourceDensity),
        ];
        for (name, unit, description, par) in rows {
            self.real_par(name.into(), unit, description.into(), p, par, Range::Positive);
        }
        for a in 0..3 {
            self.real_par(
                format!("source.c.{}", XYZ[a]),
                "m",
                format!("{} of the source's centre of mass", XYZ[a]),
                p,
                Par::Centre(a),
                Range::Finite,
            );
        }
    }

    /// The plate; `system` adds the choices only the whole system has
    /// (a rigid foundation, joint masses from the static preload).
    fn plate_params(&mut self, p: &Params, system: bool) {
        if system {
            self.push(
                "foundation.rigid".into(),
                Kind::Boolean,
                Causality::Parameter,
                None,
                "rigid foundation instead of the clamped plate".into(),
                Start::Boolean(p.rigid),
                Slot::Param(Par::Rigid),
                Range::Any,
            );
        }
        let rows = [
            (
                "plate.radius",
                "m",
                "radius of the clamped circular plate",
                Par::PlateRadius,
                Range::Positive,
            ),
            (
                "plate.thickness",
                "m",
                "plate thickness",
                Par::PlateThickness,
                Range::Positive,
            ),
            (
                "plate.density",
                "kg/m3",
                "plate density",
                Par::PlateDensity,
                Range::Positive,
            ),
            (
                "plate.E",
                "Pa",
                "Young's modulus of the plate",
                Par::PlateE,
                Range::Positive,
            ),
            (
                "plate.nu",
                "1",
                "Poisson's ratio of the plate",
                Par::PlateNu,
                Range::Open(-1.0, 0.5),
            ),
            (
                "plate.eta",
                "1",
                "loss factor of the plate (viscous modal damping ζ = η/2)",
                Par::PlateEta,
                Range::NonNegative,
            ),
        ];
        for (name, unit, description, par, range) in rows {
            self.real_par(name.into(), unit, description.into(), p, par, range);
        }
        self.push(
            "plate.nModes".into(),
            Kind::Integer,
            Causality::Parameter,
            None,
            "plate modes kept (a degenerate pair is never split)".into(),
            Start::Integer(p.n_modes),
            Slot::Param(Par::NModes),
            Range::Int(1, 400),
        );
        self.push(
            "plate.residualFlexibility".into(),
            Kind::Boolean,
            Causality::Parameter,
            None,
            "add the static residual flexibility of the modes left out".into(),
            Start::Boolean(p.residual),
            Slot::Param(Par::Residual),
            Range::Any,
        );
        if system {
            self.push(
                "plate.staticJointMasses".into(),
                Kind::Boolean,
                Causality::Parameter,
                None,
                "joint masses from the static preload m_i = f_i S_iz / g (else joint[i].mass)".into(),
                Start::Boolean(p.static_joint_masses),
                Slot::Param(Par::StaticJointMasses),
                Range::Any,
            );
        }
        for i in 0..6 {
            self.real_par(
                format!("joint[{}].mass", i + 1),
                "kg",
                if system {
                    format!("mass at bottom joint A{} when plate.staticJointMasses is false", i + 1)
                } else {
                    format!(
                        "mass at bottom joint A{} (default: its share of the source's static load, f_i S_iz / g)",
                        i + 1
                    )
                },
                p,
                Par::JointMass(i),
                Range::NonNegative,
            );
        }
    }

    /// The internal cosine excitation; `steady` adds `excitation.startSteady`
    /// (only the whole system knows its own steady state).
    fn excitation_params(&mut self, p: &Params, steady: bool) {
        self.real_par(
            "excitation.frequency".into(),
            "Hz",
            "frequency of the internal cosine excitation".into(),
            p,
            Par::ExcFrequency,
            Range::Positive,
        );
        for k in 0..6 {
            self.real_par(
                format!("excitation.{}", WRENCH[k]),
                if k < 3 { "N" } else { "N.m" },
                format!("cosine amplitude of {} added to the source inputs", WRENCH[k]),
                p,
                Par::ExcAmplitude(k),
                Range::Finite,
            );
        }
        if steady {
            self.push(
                "excitation.startSteady".into(),
                Kind::Boolean,
                Causality::Parameter,
                None,
                "start at the periodic steady state of the internal excitation".into(),
                Start::Boolean(p.start_steady),
                Slot::Param(Par::StartSteady),
                Range::Any,
            );
        }
    }
}
/// `reason` with the config paths it quotes (`joints.bottom[1]`,
/// `limbs.stiffness[0]`, …) written as the FMU's variable names, so that a
/// message names only what the importer can see.
pub fn reason_in_fmu_names(reason: &str) -> String {
    let mut out = String::with_capacity(reason.len());
    let mut rest = reason;
    while let Some(p) = ["joints.", "limbs.", "foundation.", "source."]
        .iter()
        .filter_map(|h| rest.find(h))
        .min()
    {
        out.push_str(&rest[..p]);
        let tail = &rest[p..];
        let end = tail
            .find(|c: char| !(c.is_ascii_alphanumeric() || "._[]".contains(c)))
            .unwrap_or(tail.len());
        let path = tail[..end].trim_end_matches('.');
        out.push_str(&variable_for_path(path));
        rest = &tail[path.len()..];
    }
    out.push_str(rest);
    out
}

/// The variable a config path refers to (for error messages).
pub fn variable_for_path(path: &str) -> String {
    let idx = |p: &str| -> Option<usize> { p.split('[').nth(1)?.trim_end_matches(']').parse().ok() };
    let plate = |k: &str| match k {
        "radius" => "plate.radius",
        "thickness" => "plate.thickness",
        "density" => "plate.density",
        "youngs_modulus" => "plate.E",
        "poisson_ratio" => "plate.nu",
        "loss_factor" => "plate.eta",
        "modes" => "plate.nModes",
        "residual_flexibility" => "plate.residualFlexibility",
        _ => "foundation",
    };
    let head = path.split('[').next().unwrap_or(path);
    match (head, idx(path)) {
        ("limbs.stiffness", Some(i)) => format!("limb[{}].k", i + 1),
        ("limbs.damping", Some(i)) => format!("limb[{}].c", i + 1),
        ("limbs.top_joint", Some(i)) => format!("limb[{}].topJoint", i + 1),
        ("joints.top", Some(j)) => format!("B[{}]", j + 1),
        ("joints.bottom", Some(i)) => format!("A[{}]", i + 1),
        ("joints" | "joints.top" | "joints.bottom", None) => "B[1..3], A[1..6] (joint coordinates)".into(),
        ("foundation.joint_masses", Some(i)) => format!("joint[{}].mass", i + 1),
        ("foundation.joint_masses", None) => "plate.staticJointMasses".into(),
        ("excitation.frequency", _) => "excitation.frequency".into(),
        ("source.centre", _) => "source.c".into(),
        (h, _) if h.starts_with("source.") => h.to_string(),
        (h, _) if h.starts_with("foundation.") => plate(h.trim_start_matches("foundation.")).to_string(),
        _ => path.to_string(),
    }
}
