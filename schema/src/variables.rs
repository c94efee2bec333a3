//! The variable tables of the four FMUs (docs/fmus.md §1–§2), declared
//! once: each row says a variable's name, type, causality, variability,
//! unit, range, description, the config path it mirrors and where its value
//! lives (an input or output slot of the model's [`Dynamics`] layout, a
//! continuous state or its derivative, or a parameter field reached through
//! its accessor). The binary resolves value references through the table,
//! the xtask renders `modelDescription.xml` and the documentation from it,
//! and error messages name variables through it.
//!
//! [`Dynamics`]: isolator_model::dynamics::Dynamics

use isolator_model::Error;
use isolator_model::config::{
    DampingModel, Excitation, FoundationConfig, FoundationKind, IsolatorConfig, JointMasses, LimbConfig, PlateConfig,
    SourceConfig,
};
use isolator_model::dynamics::layout;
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
    /// A modal foundation (docs/foundations.md): joint forces in, velocities
    /// out, all three directions.
    ModalFoundation,
}

impl ModelKind {
    /// All five (one binary serves them all).
    pub const ALL: [ModelKind; 5] = [
        ModelKind::MultiDimIsolator,
        ModelKind::IsolatorMount,
        ModelKind::RigidSource,
        ModelKind::PlateFoundation,
        ModelKind::ModalFoundation,
    ];

    /// The four FMUs of a configuration, in the order the xtask builds
    /// them: the whole system, the mount, the source and the foundation of
    /// its kind (`modal`: a modal foundation, else the plate).
    pub fn set(modal: bool) -> [ModelKind; 4] {
        [
            ModelKind::MultiDimIsolator,
            ModelKind::IsolatorMount,
            ModelKind::RigidSource,
            if modal {
                ModelKind::ModalFoundation
            } else {
                ModelKind::PlateFoundation
            },
        ]
    }

    /// Whether this is a foundation alone (the plate or a modal one).
    pub fn is_foundation(self) -> bool {
        matches!(self, ModelKind::PlateFoundation | ModelKind::ModalFoundation)
    }

    /// The modelIdentifier (and the shared library's file stem).
    pub fn identifier(self) -> &'static str {
        match self {
            ModelKind::MultiDimIsolator => "MultiDimIsolator",
            ModelKind::IsolatorMount => "IsolatorMount",
            ModelKind::RigidSource => "RigidSource",
            ModelKind::PlateFoundation => "PlateFoundation",
            ModelKind::ModalFoundation => "ModalFoundation",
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
            ModelKind::PlateFoundation | ModelKind::ModalFoundation => 18,
        }
    }

    /// Number of Real outputs (the length of the model's output slice).
    pub fn n_outputs(self) -> usize {
        match self {
            ModelKind::MultiDimIsolator => layout::SYS_OUTPUTS,
            ModelKind::IsolatorMount => layout::MOUNT_OUTPUTS,
            ModelKind::RigidSource => layout::SOURCE_OUTPUTS,
            ModelKind::PlateFoundation | ModelKind::ModalFoundation => layout::FOUNDATION_OUTPUTS,
        }
    }

    /// Whether the FMU uses first input derivatives (first-order hold):
    /// all four are exact for inputs varying linearly over a step.
    pub fn can_interpolate_inputs(self) -> bool {
        true
    }

    /// Highest order of output derivatives the FMU gives
    /// (fmi2GetRealOutputDerivatives).
    pub fn max_output_derivative_order(self) -> u32 {
        1
    }
}

/// FMI causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Set before initialization (or, if tunable, at events and between steps).
    Parameter,
    /// Set during the simulation.
    Input,
    /// Computed.
    Output,
    /// Computed, not an output: the continuous states and their derivatives.
    Local,
}

/// FMI variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// Fixed after initialization.
    Fixed,
    /// A parameter that may change between steps (co-simulation) or at an
    /// event (model exchange): the model is re-assembled and the state
    /// carried over.
    Tunable,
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

/// A parameter field of [`Params`], reached through accessors (`i` is the
/// row's index into the field's array, 0 for a scalar).
#[derive(Clone, Copy)]
pub enum Field {
    /// A Real parameter.
    Real(
        for<'a> fn(&'a Params, usize) -> &'a f64,
        for<'a> fn(&'a mut Params, usize) -> &'a mut f64,
        usize,
    ),
    /// An Integer parameter.
    Integer(
        for<'a> fn(&'a Params, usize) -> &'a i32,
        for<'a> fn(&'a mut Params, usize) -> &'a mut i32,
        usize,
    ),
    /// A Boolean parameter.
    Boolean(
        for<'a> fn(&'a Params, usize) -> &'a bool,
        for<'a> fn(&'a mut Params, usize) -> &'a mut bool,
        usize,
    ),
}

impl std::fmt::Debug for Field {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Field::Real(.., i) => write!(f, "Real[{i}]"),
            Field::Integer(.., i) => write!(f, "Integer[{i}]"),
            Field::Boolean(.., i) => write!(f, "Boolean[{i}]"),
        }
    }
}

impl Field {
    /// The Real value in `p` (NaN for another type).
    pub fn real(&self, p: &Params) -> f64 {
        match *self {
            Field::Real(get, _, i) => *get(p, i),
            _ => f64::NAN,
        }
    }
    /// Sets the Real value (the range was checked by the caller).
    pub fn set_real(&self, p: &mut Params, x: f64) {
        if let Field::Real(_, set, i) = *self {
            *set(p, i) = x;
        }
    }
    /// The Integer value in `p` (0 for another type).
    pub fn integer(&self, p: &Params) -> i32 {
        match *self {
            Field::Integer(get, _, i) => *get(p, i),
            _ => 0,
        }
    }
    /// Sets the Integer value.
    pub fn set_integer(&self, p: &mut Params, x: i32) {
        if let Field::Integer(_, set, i) = *self {
            *set(p, i) = x;
        }
    }
    /// The Boolean value in `p` (false for another type).
    pub fn boolean(&self, p: &Params) -> bool {
        match *self {
            Field::Boolean(get, _, i) => *get(p, i),
            _ => false,
        }
    }
    /// Sets the Boolean value.
    pub fn set_boolean(&self, p: &mut Params, x: bool) {
        if let Field::Boolean(_, set, i) = *self {
            *set(p, i) = x;
        }
    }
    /// The value in `p` as a start value.
    pub fn start(&self, p: &Params) -> Start {
        match self {
            Field::Real(..) => Start::Real(self.real(p)),
            Field::Integer(..) => Start::Integer(self.integer(p)),
            Field::Boolean(..) => Start::Boolean(self.boolean(p)),
        }
    }
}

/// A [`Field`] from a place in [`Params`]: `field!(Real, |i| k[i])`; with
/// `gives flag` (`field!(Real, gives centre_given, |i| centre[i])`) setting
/// the value also sets the Boolean `flag` of [`Params`]: the parameters own
/// what a value given implies, so no caller compares variable names.
macro_rules! field {
    ($kind:ident, gives $flag:ident, |$i:ident| $($place:tt)+) => {
        |index: usize| {
            Field::$kind(
                |p: &Params, $i: usize| { let _ = $i; &p.$($place)+ },
                |p: &mut Params, $i: usize| { let _ = $i; p.$flag = true; &mut p.$($place)+ },
                index,
            )
        }
    };
    ($kind:ident, |$i:ident| $($place:tt)+) => {
        |index: usize| {
            Field::$kind(
                |p: &Params, $i: usize| { let _ = $i; &p.$($place)+ },
                |p: &mut Params, $i: usize| { let _ = $i; &mut p.$($place)+ },
                index,
            )
        }
    };
}

/// Where a variable's value lives.
#[derive(Debug, Clone, Copy)]
pub enum Slot {
    /// Input k of the model's input slice (its order:
    /// `MultiDimIsolator` the source wrench; `IsolatorMount` top-joint then
    /// bottom-joint velocities; `RigidSource` top-joint forces then the
    /// wrench; `PlateFoundation` bottom-joint forces — x, y, z per joint).
    Input(usize),
    /// Output k of the model's output slice
    /// ([`isolator_model::dynamics::layout`]).
    Output(usize),
    /// A parameter.
    Param(Field),
    /// Continuous state k (model exchange; also readable in co-simulation).
    State(usize),
    /// The derivative of continuous state k.
    Derivative(usize),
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
#[derive(Debug, Clone)]
pub struct Variable {
    /// Structured name.
    pub name: String,
    /// Value reference (= the row's position in the table).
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
    /// The config path it mirrors (`limbs.stiffness` and the index), for
    /// error messages.
    pub config: Option<(&'static str, Option<usize>)>,
    /// The continuous state this variable is, if any.
    pub state: Option<usize>,
    /// The continuous state this variable is the derivative of, if any.
    pub derivative: Option<usize>,
}

/// The parameters a user may change during a run (`variability="tunable"`):
/// the excitation and the limbs' stiffness and damping; geometry and plate
/// stay fixed.
pub fn is_tunable(config: Option<(&'static str, Option<usize>)>) -> bool {
    matches!(
        config,
        Some((
            "excitation.frequency" | "excitation.amplitude" | "limbs.stiffness" | "limbs.damping",
            _
        ))
    )
}

/// Unit names and their SI base-unit exponents (kg, m, s, A, K, mol, cd, rad).
pub const UNITS: [(&str, [i32; 8]); 20] = [
    ("rad", [0, 0, 0, 0, 0, 0, 0, 1]),
    ("m/s2", [0, 1, -2, 0, 0, 0, 0, 0]),
    ("rad/s2", [0, 0, -2, 0, 0, 0, 0, 1]),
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
    ("N/s", [1, 1, -3, 0, 0, 0, 0, 0]),
    ("N.m/s", [1, 2, -3, 0, 0, 0, 0, 0]),
];

/// The unit engineers read a quantity in: (unit, display unit, factor),
/// `display = factor · value` (FMI 2.0 DisplayUnit).
pub const DISPLAY_UNITS: [(&str, &str, f64); 9] = [
    ("m", "mm", 1e3),
    ("m/s", "mm/s", 1e3),
    ("m/s2", "mm/s2", 1e3),
    ("rad", "deg", 180.0 / std::f64::consts::PI),
    ("rad/s", "deg/s", 180.0 / std::f64::consts::PI),
    ("rad/s2", "deg/s2", 180.0 / std::f64::consts::PI),
    ("N/m", "N/mm", 1e-3),
    ("Pa", "GPa", 1e-9),
    ("kg/m3", "g/cm3", 1e-3),
];

const XYZ: [&str; 3] = ["x", "y", "z"];
pub use isolator_model::{TWIST, WRENCH};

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
    /// Whether the centre of mass is given; if not it is derived from the
    /// geometry, `(0, 0, B1.z − height/2)`, and follows it.
    pub centre_given: bool,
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
    /// The preload's geometric stiffness (docs/model.md §3.1).
    pub preload_stiffness: bool,
    /// A modal foundation (docs/foundations.md) instead of the plate: its
    /// data, read from the FMU's resources; the plate's values are then
    /// unused.
    pub modal: Option<SharedModal>,
}

/// A modal foundation's data as the parameters hold it: shared, not copied,
/// by every copy of the parameters (an FMU copies them on each set and
/// state), equal at once when it is the same data.
#[derive(Debug, Clone)]
pub struct SharedModal(pub std::sync::Arc<isolator_model::modal_foundation::ModalConfig>);

impl PartialEq for SharedModal {
    fn eq(&self, other: &Self) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0) || *self.0 == *other.0
    }
}

impl std::ops::Deref for SharedModal {
    type Target = isolator_model::modal_foundation::ModalConfig;
    fn deref(&self) -> &Self::Target {
        &self.0
    }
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
            FoundationKind::Tabulated { .. } => {
                return Err(Error::field(
                    "foundation.kind",
                    "a tabulated foundation has no time-domain realisation; the FMU needs \"clamped-plate\" or \"rigid\"",
                ));
            }
            FoundationKind::Modal(_) => None,
        };
        for (i, l) in cfg.limbs.iter().enumerate() {
            if l.mass > 0.0 {
                return Err(Error::field(
                    format!("limbs.mass[{i}]"),
                    "rod limbs have no time-domain realisation; the FMU needs massless limbs",
                ));
            }
        }
        // the centre of mass and the joint masses, without the plate's modes
        // (the model of the parameters is built once, from them: `describe`)
        let statics = isolator_model::system::Statics::of(cfg)?;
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
            centre: v(&statics.centre),
            centre_given: cfg.source.centre.is_some(),
            rigid: matches!(cfg.foundation.kind, FoundationKind::Rigid),
            plate: [
                p.radius,
                p.thickness,
                p.density,
                p.youngs_modulus,
                p.poisson_ratio,
                p.loss_factor,
            ],
            n_modes: match &cfg.foundation.kind {
                FoundationKind::Modal(m) => m.data.omega.len() as i32,
                _ => p.modes as i32,
            },
            residual: p.residual_flexibility,
            static_joint_masses: cfg.foundation.joint_masses == JointMasses::Static,
            joint_mass: statics.joint_mass,
            exc_frequency: cfg.excitation.frequency,
            exc_amplitude: [0.0; 6],
            start_steady: false,
            preload_stiffness: cfg.preload_stiffness,
            modal: match &cfg.foundation.kind {
                FoundationKind::Modal(m) => Some(SharedModal(std::sync::Arc::new((**m).clone()))),
                _ => None,
            },
        })
    }

    /// Brings the derived values up to date: the centre of mass, unless
    /// given, is `(0, 0, B1.z − height/2)` (the cylinder stands on the
    /// plane of its top joints, docs/model.md §2).
    pub fn derive(&mut self) {
        if !self.centre_given {
            self.centre = [0.0, 0.0, self.top[0][2] - 0.5 * self.source[1]];
        }
    }

    /// The isolator these parameters describe.
    pub fn to_config(&self, name: &str) -> IsolatorConfig {
        let v = |a: &[f64; 3]| Vector3::new(a[0], a[1], a[2]);
        let kind = if let Some(m) = &self.modal {
            FoundationKind::Modal(Box::new((*m.0).clone()))
        } else if self.rigid {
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
                centre: self.centre_given.then(|| v(&self.centre)),
            },
            top: std::array::from_fn(|j| v(&self.top[j])),
            bottom: std::array::from_fn(|i| v(&self.bottom[i])),
            limbs: std::array::from_fn(|i| LimbConfig {
                top_joint: (self.top_joint[i].clamp(1, 3) - 1) as usize,
                stiffness: self.k[i],
                damping: self.c[i],
                mass: 0.0,
            }),
            preload_stiffness: self.preload_stiffness,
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
}

/// One row to add (the builder fills in the value reference).
struct Row {
    name: String,
    kind: Kind,
    causality: Causality,
    unit: Option<&'static str>,
    description: String,
    slot: Slot,
    range: Range,
    config: Option<(&'static str, Option<usize>)>,
}

struct Builder<'p> {
    p: &'p Params,
    vars: Vec<Variable>,
}

impl Builder<'_> {
    fn push(&mut self, r: Row) -> usize {
        let variability = match r.causality {
            Causality::Parameter if is_tunable(r.config) => Variability::Tunable,
            Causality::Parameter => Variability::Fixed,
            _ if r.kind == Kind::Real => Variability::Continuous,
            _ => Variability::Fixed,
        };
        let start = match (r.slot, r.causality) {
            (Slot::Param(f), _) => f.start(self.p),
            (Slot::Input(_), _) => Start::Real(0.0),
            _ => Start::None,
        };
        let vr = self.vars.len();
        self.vars.push(Variable {
            name: r.name,
            vr: vr as u32,
            kind: r.kind,
            causality: r.causality,
            variability,
            unit: r.unit,
            description: r.description,
            start,
            slot: r.slot,
            range: r.range,
            config: r.config,
            state: None,
            derivative: None,
        });
        vr
    }

    fn param(
        &mut self,
        name: String,
        unit: Option<&'static str>,
        description: String,
        field: Field,
        range: Range,
        config: Option<(&'static str, Option<usize>)>,
    ) {
        let kind = match field {
            Field::Real(..) => Kind::Real,
            Field::Integer(..) => Kind::Integer,
            Field::Boolean(..) => Kind::Boolean,
        };
        self.push(Row {
            name,
            kind,
            causality: Causality::Parameter,
            unit,
            description,
            slot: Slot::Param(field),
            range,
            config,
        });
    }

    fn input(&mut self, name: String, unit: &'static str, description: String, k: usize) {
        self.push(Row {
            name,
            kind: Kind::Real,
            causality: Causality::Input,
            unit: Some(unit),
            description,
            slot: Slot::Input(k),
            range: Range::Finite,
            config: None,
        });
    }

    fn out(&mut self, name: String, unit: &'static str, description: String, k: usize) -> usize {
        self.push(Row {
            name,
            kind: Kind::Real,
            causality: Causality::Output,
            unit: Some(unit),
            description,
            slot: Slot::Output(k),
            range: Range::Finite,
            config: None,
        })
    }

    /// Continuous states `x[1..n]` and their derivatives `der(x[k])`
    /// (the model's modal or physical coordinates, `what` says which),
    /// then the given (state variable, derivative variable) pairs.
    fn states(&mut self, n: usize, what: &dyn Fn(usize) -> (String, &'static str), extra: &[(usize, usize)]) {
        let first = self.vars.len();
        for k in 0..n {
            let (description, unit) = what(k);
            let vr = self.push(Row {
                name: format!("x[{}]", k + 1),
                kind: Kind::Real,
                causality: Causality::Local,
                unit: Some(unit).filter(|u| !u.is_empty()),
                description,
                slot: Slot::State(k),
                range: Range::Finite,
                config: None,
            });
            self.vars[vr].state = Some(k);
        }
        for k in 0..n {
            let unit = self.vars[first + k].unit.map(rate_unit);
            let vr = self.push(Row {
                name: format!("der(x[{}])", k + 1),
                kind: Kind::Real,
                causality: Causality::Local,
                unit,
                description: format!("time derivative of x[{}]", k + 1),
                slot: Slot::Derivative(k),
                range: Range::Finite,
                config: None,
            });
            self.vars[vr].derivative = Some(k);
        }
        for (j, &(state, derivative)) in extra.iter().enumerate() {
            self.vars[state].state = Some(n + j);
            self.vars[derivative].derivative = Some(n + j);
        }
    }
}

/// The description and unit of the mount's state k (`isolator_model::
/// components::Mount`): the elongations, then with the preload stiffness
/// the limbs' sideways displacements and the source's rotation.
fn mount_state(k: usize) -> (String, &'static str) {
    match k {
        0..6 => (format!("elongation of limb {} from the static equilibrium", k + 1), "m"),
        6..18 => (
            format!(
                "sideways displacement {} of limb {}'s top end relative to its bottom end (across the limb; with \
                 limbs.preloadStiffness)",
                ["a", "b"][(k - 6) % 2],
                (k - 6) / 2 + 1
            ),
            "m",
        ),
        _ => (
            format!(
                "rotation {} of the source, recovered from the top joints' displacements (with \
                 limbs.preloadStiffness)",
                XYZ[(k - 18) % 3]
            ),
            "rad",
        ),
    }
}

/// The unit of the time derivative of a quantity in `unit`.
fn rate_unit(unit: &'static str) -> &'static str {
    match unit {
        "m" => "m/s",
        "rad" => "rad/s",
        "J" => "W",
        _ => "",
    }
}

/// The table of `kind` with the defaults of `p`; `n_states` is the number
/// of continuous states the model has with these defaults
/// (`Dynamics::n_states`).
pub fn table_of(kind: ModelKind, p: &Params, n_states: usize) -> Vec<Variable> {
    let mut b = Builder { p, vars: Vec::new() };
    match kind {
        ModelKind::MultiDimIsolator => {
            b.wrench_inputs(0);
            b.twist_outputs(layout::SYS_TWIST);
            b.axial_outputs(layout::SYS_AXIAL);
            b.joint_outputs();
            let (powers, energies) = b.power_outputs();
            b.motion_outputs();
            b.limb_params(true);
            // on a modal foundation the bottom joints are the data's nodes,
            // and the preload stiffness is frequency domain only: no parameters
            if p.modal.is_none() {
                b.preload_param();
            }
            b.top_coordinates();
            if p.modal.is_none() {
                b.bottom_coordinates();
            }
            b.source_params();
            if p.modal.is_some() {
                b.modal_params(true);
            } else {
                b.plate_params(true);
            }
            b.excitation_params(true);
            let modal = n_states.saturating_sub(3);
            let pairs: Vec<(usize, usize)> = energies.iter().zip(&powers).map(|(e, p)| (*e, *p)).collect();
            b.states(
                modal,
                &|k| {
                    (
                        format!(
                            "modal coordinate {} of the isolator's realisation (real modal form; the state is \
                             these and the three energies)",
                            k + 1
                        ),
                        "",
                    )
                },
                &pairs,
            );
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
                        layout::MOUNT_TOP_F + 3 * j + a,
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
                        layout::MOUNT_BOTTOM_F + 3 * i + a,
                    );
                }
            }
            b.axial_outputs(layout::MOUNT_AXIAL);
            b.limb_params(false);
            b.preload_param();
            b.top_coordinates();
            b.bottom_coordinates();
            // the weight the limbs carry and where it acts: the preload's
            // forces and lever arms
            b.source_params();
            b.states(n_states, &mount_state, &[]);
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
                        layout::SOURCE_TOP_V + 3 * j + a,
                    );
                }
            }
            let twist = b.twist_outputs(layout::SOURCE_TWIST);
            b.top_coordinates();
            b.source_params();
            b.excitation_params(false);
            // the twist outputs are the states; their derivatives are locals
            b.source_states(&twist);
        }
        ModelKind::PlateFoundation | ModelKind::ModalFoundation => {
            let plate = kind == ModelKind::PlateFoundation;
            for i in 0..6 {
                for a in 0..3 {
                    b.input(
                        format!("bottom[{}].F{}", i + 1, XYZ[a]),
                        "N",
                        format!(
                            "force {} on the {} at bottom joint A{}{}",
                            XYZ[a],
                            if plate { "plate" } else { "foundation" },
                            i + 1,
                            match (plate, a < 2) {
                                (true, true) => " (in-plane: taken by the rigid in-plane support)",
                                (true, false) => " (transverse, +z down)",
                                (false, _) => " (global axes, z down)",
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
                            match (plate, a < 2) {
                                (true, true) => " (in-plane: always 0)",
                                (true, false) => " (transverse, +z down)",
                                (false, _) => " (global axes, z down)",
                            }
                        ),
                        3 * i + a,
                    );
                }
            }
            if plate {
                b.bottom_coordinates();
                b.plate_params(false);
            } else {
                // the joints are the data's nodes
                b.modal_params(false);
            }
            b.states(
                n_states,
                &|k| {
                    (
                        format!(
                            "modal coordinate {} of the {} with its joint masses (real modal form)",
                            k + 1,
                            if plate { "plate" } else { "foundation" }
                        ),
                        "",
                    )
                },
                &[],
            );
        }
    }
    b.vars
}

impl Builder<'_> {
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

    /// The twist outputs at `first`; returns their table positions.
    fn twist_outputs(&mut self, first: usize) -> Vec<usize> {
        (0..6)
            .map(|k| {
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
                    first + k,
                )
            })
            .collect()
    }

    /// The source's states are its twist outputs; `der(source.vx)` …
    /// are locals.
    fn source_states(&mut self, twist: &[usize]) {
        for (k, &t) in twist.iter().enumerate() {
            self.vars[t].state = Some(k);
            let vr = self.push(Row {
                name: format!("der(source.{})", TWIST[k]),
                kind: Kind::Real,
                causality: Causality::Local,
                unit: None,
                description: format!(
                    "{} acceleration of the source at its centre of mass (time derivative of source.{})",
                    if k < 3 { "linear" } else { "angular" },
                    TWIST[k]
                ),
                slot: Slot::Derivative(k),
                range: Range::Finite,
                config: None,
            });
            self.vars[vr].derivative = Some(k);
        }
    }

    fn axial_outputs(&mut self, first: usize) {
        for i in 0..6 {
            self.out(
                format!("limb[{}].f", i + 1),
                "N",
                format!("axial force of limb {}, tension positive", i + 1),
                first + i,
            );
        }
    }

    fn joint_outputs(&mut self) {
        // a modal foundation's joints move in three directions: what the
        // limbs see of them is along their axes (docs/foundations.md)
        let modal = self.p.modal.is_some();
        for i in 0..6 {
            self.out(
                format!("joint[{}].v", i + 1),
                "m/s",
                if modal {
                    format!(
                        "velocity of bottom joint A{0} along limb {0}'s axis, S_{0} · v_A{0}",
                        i + 1
                    )
                } else {
                    format!("transverse velocity (+z, down) of bottom joint A{}", i + 1)
                },
                layout::SYS_JOINT_V + i,
            );
        }
        for i in 0..6 {
            self.out(
                format!("joint[{}].F", i + 1),
                "N",
                if modal {
                    format!(
                        "force limb {0} exerts on the foundation at A{0} along its axis (the 3-D force is this \
                         times S_{0})",
                        i + 1
                    )
                } else {
                    format!(
                        "transverse force (+z) the isolator exerts on the foundation at A{}",
                        i + 1
                    )
                },
                layout::SYS_JOINT_F + i,
            );
        }
    }

    /// A modal foundation's parameters: its joint masses (the modal data
    /// itself is the FMU's resource, fixed when it is built).
    fn modal_params(&mut self, system: bool) {
        if let Some(m) = &self.p.modal {
            let d = &m.data;
            let n = d.omega.len() as i32;
            let numbers = d
                .numbers
                .iter()
                .map(|&k| k as f64)
                .chain(d.omega.iter().copied())
                .chain(d.zeta.iter().copied())
                .chain(d.shapes.iter().flat_map(|s| s.iter().flat_map(|v| [v.x, v.y, v.z])))
                .chain(d.nodes.iter().flat_map(|v| [v.x, v.y, v.z]))
                .chain(
                    d.static_compliance
                        .iter()
                        .flat_map(|g| g.iter().copied().collect::<Vec<_>>()),
                );
            self.param(
                "foundation.nModes".into(),
                None,
                format!(
                    "modes of the modal foundation, from resources/{} (its data's fingerprint {:016x}; fixed \
                     when the FMU is built)",
                    isolator_model::modal_foundation::PORTABLE_FILE,
                    crate::guid::fingerprint(numbers)
                ),
                field!(Integer, |i| n_modes)(0),
                Range::Int(n, n),
                None,
            );
        }
        if system {
            self.param(
                "foundation.staticJointMasses".into(),
                None,
                "joint masses from the static preload m_i = f_i S_iz / g (else joint[i].mass)".into(),
                field!(Boolean, |i| static_joint_masses)(0),
                Range::Any,
                Some(("foundation.joint_masses", None)),
            );
        }
        for i in 0..6 {
            self.param(
                format!("joint[{}].mass", i + 1),
                Some("kg"),
                if system {
                    format!(
                        "mass at bottom joint A{} in x, y and z when foundation.staticJointMasses is false (with a \
                         residual compliance all six 0, or all positive)",
                        i + 1
                    )
                } else {
                    format!(
                        "mass at bottom joint A{} in x, y and z (with a residual compliance the foundation alone \
                         needs one at every joint)",
                        i + 1
                    )
                },
                field!(Real, |i| joint_mass[i])(i),
                Range::NonNegative,
                Some(("foundation.joint_masses", Some(i))),
            );
        }
    }

    /// The powers and energies; returns the table positions of the three
    /// powers and of the three energies (in, out, dissipated).
    fn power_outputs(&mut self) -> ([usize; 3], [usize; 3]) {
        let rows: [(&str, &'static str, &str); 6] = [
            ("power.in", "W", "instantaneous power into the source, F_S·v_S"),
            ("power.out", "W", "instantaneous power into the foundation, F_C·v_C"),
            (
                "power.diss",
                "W",
                "instantaneous power dissipated in the limbs, Σ c_i ė_i²",
            ),
            ("energy.in", "J", "energy into the source since the start"),
            ("energy.out", "J", "energy into the foundation since the start"),
            ("energy.diss", "J", "energy dissipated in the limbs since the start"),
        ];
        let at = [
            layout::SYS_POWER,
            layout::SYS_POWER + 1,
            layout::SYS_POWER + 2,
            layout::SYS_ENERGY,
            layout::SYS_ENERGY + 1,
            layout::SYS_ENERGY + 2,
        ];
        let mut vr = [0; 6];
        for (k, (name, unit, description)) in rows.into_iter().enumerate() {
            vr[k] = self.out(name.into(), unit, description.into(), at[k]);
        }
        ([vr[0], vr[1], vr[2]], [vr[3], vr[4], vr[5]])
    }

    /// What an NVH engineer reads besides velocities and forces: the
    /// source's displacement and acceleration, the limbs' dynamic
    /// elongations, the joints' displacement, acceleration and in-plane
    /// forces, the resultant on the foundation, the stored energy.
    fn motion_outputs(&mut self) {
        let comp = |k: usize| {
            if k < 3 {
                format!("along {}", XYZ[k])
            } else {
                format!("about {}", XYZ[k - 3])
            }
        };
        const DISP: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];
        const ACC: [&str; 6] = ["ax", "ay", "az", "alphax", "alphay", "alphaz"];
        for k in 0..6 {
            self.out(
                format!("source.{}", DISP[k]),
                if k < 3 { "m" } else { "rad" },
                format!(
                    "{} of the source's centre of mass {} from the static equilibrium",
                    if k < 3 { "displacement" } else { "rotation" },
                    comp(k)
                ),
                layout::SYS_DISPLACEMENT + k,
            );
        }
        for k in 0..6 {
            self.out(
                format!("source.{}", ACC[k]),
                if k < 3 { "m/s2" } else { "rad/s2" },
                format!(
                    "{} of the source's centre of mass {}",
                    if k < 3 { "acceleration" } else { "angular acceleration" },
                    comp(k)
                ),
                layout::SYS_ACCEL + k,
            );
        }
        for i in 0..6 {
            self.out(
                format!("limb[{}].e", i + 1),
                "m",
                format!(
                    "dynamic elongation of limb {} from the static equilibrium (its deflection; rattle space)",
                    i + 1
                ),
                layout::SYS_ELONGATION + i,
            );
            self.out(
                format!("limb[{}].de", i + 1),
                "m/s",
                format!("elongation rate of limb {}", i + 1),
                layout::SYS_ELONGATION_RATE + i,
            );
        }
        for i in 0..6 {
            self.out(
                format!("joint[{}].w", i + 1),
                "m",
                format!("transverse displacement (+z, down) of bottom joint A{}", i + 1),
                layout::SYS_JOINT_W + i,
            );
            self.out(
                format!("joint[{}].a", i + 1),
                "m/s2",
                format!("transverse acceleration (+z, down) of bottom joint A{}", i + 1),
                layout::SYS_JOINT_A + i,
            );
            for a in 0..2 {
                self.out(
                    format!("joint[{}].F{}", i + 1, XYZ[a]),
                    "N",
                    format!(
                        "in-plane force {} the isolator exerts on the foundation at A{} (into the plate's in-plane \
                         support)",
                        XYZ[a],
                        i + 1
                    ),
                    layout::SYS_JOINT_F_INPLANE + 2 * i + a,
                );
            }
        }
        for k in 0..6 {
            self.out(
                format!("foundation.{}", WRENCH[k]),
                if k < 3 { "N" } else { "N.m" },
                format!(
                    "{} {} of the resultant the isolator transmits into the foundation, about the plate centre",
                    if k < 3 { "force" } else { "moment" },
                    comp(k)
                ),
                layout::SYS_RESULTANT + k,
            );
        }
        self.out(
            "energy.stored".into(),
            "J",
            "energy stored in the source and the limbs, ½ v_Sᵀ M_S v_S + ½ Σ k_i e_i² (= energy.in − energy.out − \
             energy.diss from rest)"
                .into(),
            layout::SYS_STORED,
        );
    }

    /// `limb[i].k`, `limb[i].c`, and (when the topology is a parameter)
    /// `limb[i].topJoint`.
    fn limb_params(&mut self, top_joint: bool) {
        for i in 0..6 {
            self.param(
                format!("limb[{}].k", i + 1),
                Some("N/m"),
                format!("axial stiffness of limb {}", i + 1),
                field!(Real, |i| k[i])(i),
                Range::Positive,
                Some(("limbs.stiffness", Some(i))),
            );
            self.param(
                format!("limb[{}].c", i + 1),
                Some("N.s/m"),
                format!("axial damping of limb {}", i + 1),
                field!(Real, |i| c[i])(i),
                Range::NonNegative,
                Some(("limbs.damping", Some(i))),
            );
        }
        if !top_joint {
            return;
        }
        for i in 0..6 {
            self.param(
                format!("limb[{}].topJoint", i + 1),
                None,
                format!("top joint (1–3) limb {} runs to", i + 1),
                field!(Integer, |i| top_joint[i])(i),
                Range::Int(1, 3),
                Some(("limbs.top_joint", Some(i))),
            );
        }
    }

    /// `limbs.preloadStiffness`: the whole system only (a component alone
    /// cannot hold the coupling of source and foundation it adds).
    fn preload_param(&mut self) {
        self.param(
            "limbs.preloadStiffness".into(),
            None,
            "add the geometric stiffness of the limbs' static preload under the source's weight (default false: \
             the paper's model; the preset is unstable with it)"
                .into(),
            field!(Boolean, |i| preload_stiffness)(0),
            Range::Any,
            Some(("limbs.preload_stiffness", None)),
        );
    }

    fn top_coordinates(&mut self) {
        for j in 0..3 {
            for a in 0..3 {
                self.param(
                    format!("B[{}].{}", j + 1, XYZ[a]),
                    Some("m"),
                    format!("{} of top joint B{}", XYZ[a], j + 1),
                    field!(Real, |i| top[i / 3][i % 3])(3 * j + a),
                    Range::Finite,
                    Some(("joints.top", Some(j))),
                );
            }
        }
    }

    fn bottom_coordinates(&mut self) {
        for i in 0..6 {
            for a in 0..3 {
                self.param(
                    format!("A[{}].{}", i + 1, XYZ[a]),
                    Some("m"),
                    format!("{} of bottom joint A{} (z must be 0)", XYZ[a], i + 1),
                    field!(Real, |i| bottom[i / 3][i % 3])(3 * i + a),
                    Range::Finite,
                    Some(("joints.bottom", Some(i))),
                );
            }
        }
    }

    fn source_params(&mut self) {
        let rows = [
            (
                "source.radius",
                "m",
                "radius of the cylindrical source",
                0,
                "source.radius",
            ),
            (
                "source.height",
                "m",
                "height of the cylindrical source",
                1,
                "source.height",
            ),
            ("source.density", "kg/m3", "density of the source", 2, "source.density"),
        ];
        for (name, unit, description, k, path) in rows {
            self.param(
                name.into(),
                Some(unit),
                description.into(),
                field!(Real, |i| source[i])(k),
                Range::Positive,
                Some((path, None)),
            );
        }
        for a in 0..3 {
            self.param(
                format!("source.c.{}", XYZ[a]),
                Some("m"),
                format!(
                    "{} of the source's centre of mass; unless given, derived from the geometry, c = (0, 0, B[1].z − \
                     height/2), and following it (setting any of source.c.* gives it)",
                    XYZ[a]
                ),
                field!(Real, gives centre_given, |i| centre[i])(a),
                Range::Finite,
                Some(("source.centre", None)),
            );
        }
        self.param(
            "source.centreGiven".into(),
            None,
            "the centre of mass source.c.* is given (true) or derived from the geometry (false); setting \
             source.c.* makes it true"
                .into(),
            field!(Boolean, |i| centre_given)(0),
            Range::Any,
            Some(("source.centre", None)),
        );
    }

    /// The plate; `system` adds the choices only the whole system has
    /// (a rigid foundation, joint masses from the static preload).
    fn plate_params(&mut self, system: bool) {
        if system {
            self.param(
                "foundation.rigid".into(),
                None,
                "rigid foundation instead of the clamped plate".into(),
                field!(Boolean, |i| rigid)(0),
                Range::Any,
                Some(("foundation.kind", None)),
            );
        }
        let rows = [
            (
                "plate.radius",
                "m",
                "radius of the clamped circular plate",
                Range::Positive,
                "foundation.radius",
            ),
            (
                "plate.thickness",
                "m",
                "plate thickness",
                Range::Positive,
                "foundation.thickness",
            ),
            (
                "plate.density",
                "kg/m3",
                "plate density",
                Range::Positive,
                "foundation.density",
            ),
            (
                "plate.E",
                "Pa",
                "Young's modulus of the plate",
                Range::Positive,
                "foundation.youngs_modulus",
            ),
            (
                "plate.nu",
                "1",
                "Poisson's ratio of the plate",
                Range::Open(-1.0, 0.5),
                "foundation.poisson_ratio",
            ),
            (
                "plate.eta",
                "1",
                "loss factor of the plate (viscous modal damping ζ = η/2)",
                Range::NonNegative,
                "foundation.loss_factor",
            ),
        ];
        for (k, (name, unit, description, range, path)) in rows.into_iter().enumerate() {
            self.param(
                name.into(),
                Some(unit),
                description.into(),
                field!(Real, |i| plate[i])(k),
                range,
                Some((path, None)),
            );
        }
        self.param(
            "plate.nModes".into(),
            None,
            "plate modes kept (a degenerate pair is never split)".into(),
            field!(Integer, |i| n_modes)(0),
            Range::Int(1, 400),
            Some(("foundation.modes", None)),
        );
        self.param(
            "plate.residualFlexibility".into(),
            None,
            "add the static residual flexibility of the modes left out".into(),
            field!(Boolean, |i| residual)(0),
            Range::Any,
            Some(("foundation.residual_flexibility", None)),
        );
        if system {
            self.param(
                "plate.staticJointMasses".into(),
                None,
                "joint masses from the static preload m_i = f_i S_iz / g (else joint[i].mass)".into(),
                field!(Boolean, |i| static_joint_masses)(0),
                Range::Any,
                Some(("foundation.joint_masses", None)),
            );
        }
        for i in 0..6 {
            self.param(
                format!("joint[{}].mass", i + 1),
                Some("kg"),
                if system {
                    format!("mass at bottom joint A{} when plate.staticJointMasses is false", i + 1)
                } else {
                    format!(
                        "mass at bottom joint A{} (default: its share of the source's static load, f_i S_iz / g)",
                        i + 1
                    )
                },
                field!(Real, |i| joint_mass[i])(i),
                Range::NonNegative,
                Some(("foundation.joint_masses", Some(i))),
            );
        }
    }

    /// The internal cosine excitation; `steady` adds `excitation.startSteady`
    /// (only the whole system knows its own steady state).
    fn excitation_params(&mut self, steady: bool) {
        self.param(
            "excitation.frequency".into(),
            Some("Hz"),
            "frequency of the internal cosine excitation".into(),
            field!(Real, |i| exc_frequency)(0),
            Range::Positive,
            Some(("excitation.frequency", None)),
        );
        for k in 0..6 {
            self.param(
                format!("excitation.{}", WRENCH[k]),
                Some(if k < 3 { "N" } else { "N.m" }),
                format!("cosine amplitude of {} added to the source inputs", WRENCH[k]),
                field!(Real, |i| exc_amplitude[i])(k),
                Range::Finite,
                Some(("excitation.amplitude", Some(k))),
            );
        }
        if steady {
            self.param(
                "excitation.startSteady".into(),
                None,
                "start at the periodic steady state of the internal excitation".into(),
                field!(Boolean, |i| start_steady)(0),
                Range::Any,
                None,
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

/// The variable a config path refers to (for error messages): the row of
/// the whole system's table that mirrors it, or the common stem of the
/// rows that do (`joints.top[1]` is `B[2]`, the stem of `B[2].x|y|z`).
pub fn variable_for_path(path: &str) -> String {
    let (head, index) = match path.split_once('[') {
        Some((h, rest)) => (h, rest.trim_end_matches(']').parse::<usize>().ok()),
        None => (path, None),
    };
    if matches!(head, "joints" | "joints.top" | "joints.bottom") && index.is_none() {
        return "B[1..3], A[1..6] (joint coordinates)".into();
    }
    let defaults = Params::from_config(&IsolatorConfig::paper()).expect("the paper preset is an FMU configuration");
    let table = table_of(ModelKind::MultiDimIsolator, &defaults, 0);
    let names: Vec<&str> = table
        .iter()
        .filter(|v| v.config == Some((head, index)))
        .map(|v| v.name.as_str())
        .collect();
    match names.as_slice() {
        [] => path.to_string(),
        [one] => one.to_string(),
        [first, rest @ ..] => {
            let mut stem = first.to_string();
            for n in rest {
                while !n.starts_with(stem.as_str()) {
                    stem.pop();
                }
            }
            stem.trim_end_matches('.').to_string()
        }
    }
}

/// The model of `kind` in the terms of `isolator_model::dynamics`.
pub fn which(kind: ModelKind) -> isolator_model::dynamics::Which {
    use isolator_model::dynamics::Which;
    match kind {
        ModelKind::MultiDimIsolator => Which::Isolator,
        ModelKind::IsolatorMount => Which::Mount,
        ModelKind::RigidSource => Which::Source,
        ModelKind::PlateFoundation | ModelKind::ModalFoundation => Which::Foundation,
    }
}

/// The resource that makes an FMU's internal excitation default to its
/// config's amplitudes (instead of 0): for SSP tools that ignore parameter
/// sets (docs/fmus.md §4).
pub const EXCITED_RESOURCE: &str = "defaults.toml";

/// What [`EXCITED_RESOURCE`] holds.
pub const EXCITED_CONTENT: &str = "excitation = \"config\"";

/// Whether the text of a `resources/defaults.toml` asks for the config's
/// excitation; an error naming the line for anything else.
pub fn parse_defaults(text: &str) -> Result<bool, String> {
    let mut excited = false;
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        if line.split_whitespace().collect::<String>() == EXCITED_CONTENT.split_whitespace().collect::<String>() {
            excited = true;
        } else {
            return Err(format!(
                "resources/{EXCITED_RESOURCE} line {}: \"{line}\" is not understood; the one setting is {EXCITED_CONTENT}",
                n + 1
            ));
        }
    }
    Ok(excited)
}

/// What FMU `kind` built from `config` is: its default parameters, the
/// model of those parameters, its number of continuous states, its variable
/// table (FMI 2.0 rows) and the warnings its static state gives. With
/// `excited` the internal excitation's amplitudes default to the config's
/// (else 0, docs/fmus.md §2); the components take the config's values too,
/// with the joint masses made explicit for the plate (its own parameters,
/// not the source's preload). The one question the packager and the FMU
/// ask of a configuration; the model is built once, and an instance whose
/// parameters stay the defaults steps this very model.
pub fn describe(kind: ModelKind, config: &IsolatorConfig, excited: bool) -> Result<Description, Error> {
    Describer::new(config, excited).describe(kind)
}

/// [`describe`] for several FMUs of one configuration: the parameters of
/// the configuration are taken once, and a model is built once per
/// distinct set of defaults (the whole system, the mount and the source
/// share theirs; the plate's joint masses are its own parameters).
pub struct Describer<'c> {
    config: &'c IsolatorConfig,
    excited: bool,
    base: Option<Params>,
    models: Vec<(Params, std::sync::Arc<isolator_model::Model>)>,
}

impl<'c> Describer<'c> {
    /// For `config`; with `excited` the excitation's amplitudes default to
    /// the config's.
    pub fn new(config: &'c IsolatorConfig, excited: bool) -> Self {
        Describer {
            config,
            excited,
            base: None,
            models: Vec::new(),
        }
    }

    /// What FMU `kind` of the configuration is (see [`describe`]).
    pub fn describe(&mut self, kind: ModelKind) -> Result<Description, Error> {
        let mut defaults = match &self.base {
            Some(p) => p.clone(),
            None => {
                let mut p = Params::from_config(self.config)?;
                if self.excited {
                    p.exc_amplitude = self.config.excitation.amplitude;
                }
                self.base = Some(p.clone());
                p
            }
        };
        if kind == ModelKind::ModalFoundation && defaults.modal.is_none() {
            return Err(Error::field(
                "foundation.kind",
                "the ModalFoundation FMU needs kind = \"modal\"",
            ));
        }
        if kind == ModelKind::ModalFoundation {
            defaults.static_joint_masses = false;
        }
        if kind == ModelKind::PlateFoundation {
            if defaults.modal.is_some() {
                return Err(Error::field(
                    "foundation.kind",
                    "the PlateFoundation FMU needs kind = \"clamped-plate\" (a modal foundation's component is \
                     ModalFoundation)",
                ));
            }
            if defaults.rigid {
                return Err(Error::field(
                    "foundation.kind",
                    "the PlateFoundation FMU needs kind = \"clamped-plate\"",
                ));
            }
            defaults.static_joint_masses = false;
        }
        let model = match self.models.iter().find(|(p, _)| *p == defaults) {
            Some((_, m)) => std::sync::Arc::clone(m),
            None => {
                let m = std::sync::Arc::new(isolator_model::Model::new(&defaults.to_config(kind.identifier()))?);
                self.models.push((defaults.clone(), std::sync::Arc::clone(&m)));
                m
            }
        };
        if kind.is_foundation() {
            isolator_model::components::FoundationComponent::available(&model)?;
        }
        let n_states = isolator_model::dynamics::state_count(which(kind), &model);
        let warnings = isolator_model::statics::static_warnings(&model);
        let rows = table_of(kind, &defaults, n_states);
        Ok(Description {
            kind,
            defaults,
            model,
            n_states,
            rows,
            warnings,
        })
    }
}

/// What [`describe`] tells of one FMU.
#[derive(Debug, Clone)]
pub struct Description {
    /// Which FMU.
    pub kind: ModelKind,
    /// Its default parameters.
    pub defaults: Params,
    /// The model of the defaults (`defaults.to_config(kind.identifier())`).
    pub model: std::sync::Arc<isolator_model::Model>,
    /// Its number of continuous states with the defaults.
    pub n_states: usize,
    /// Its variable table, FMI 2.0 rows.
    pub rows: Vec<Variable>,
    /// What the static state of the defaults warns of.
    pub warnings: Option<String>,
}

/// Assembles the model of FMU `kind` for `params` (its config named
/// `name`) at rest at `t0`; returns a line for the log as well. `built` is
/// the model of these very parameters where the caller has it (the
/// defaults' of [`describe`]): it is not built again.
pub fn assemble(
    kind: ModelKind,
    params: &Params,
    name: &str,
    t0: f64,
    built: Option<&isolator_model::Model>,
) -> Result<(Box<dyn isolator_model::dynamics::Dynamics>, String), Error> {
    use isolator_model::components::{Mount, RigidSource};
    use isolator_model::dynamics::{Dynamics, FoundationDynamics, IsolatorDynamics, MountDynamics, SourceDynamics};
    use isolator_model::timedomain::CosineExcitation;
    let fresh;
    let model = match built {
        Some(m) => m,
        None => {
            let cfg = params.to_config(name);
            cfg.validate()?;
            fresh = isolator_model::Model::new(&cfg)?;
            &fresh
        }
    };
    let excitation = CosineExcitation {
        frequency_hz: params.exc_frequency,
        amplitude: params.exc_amplitude,
    };
    Ok(match kind {
        ModelKind::MultiDimIsolator => {
            let d = IsolatorDynamics::new(model, excitation, t0)?;
            let log = match &model.foundation {
                isolator_model::system::Foundation::Modal(m) => format!(
                    "{} states, {} foundation modes, G condition number {:.3}",
                    d.model().n_states(),
                    m.data.omega.len(),
                    model.geometry.condition_number
                ),
                _ => format!(
                    "{} states, {} plate modes, G condition number {:.3}",
                    d.model().n_states(),
                    model.plate_mode_count(),
                    model.geometry.condition_number
                ),
            };
            (Box::new(d), log)
        }
        ModelKind::IsolatorMount => {
            let log = format!(
                "6 limb elongations, G condition number {:.3}",
                model.geometry.condition_number
            );
            (
                Box::new(MountDynamics {
                    mount: Mount::new(model)?,
                    t: t0,
                }),
                log,
            )
        }
        ModelKind::RigidSource => {
            let mut s = RigidSource::new(model, params.exc_frequency, params.exc_amplitude)?;
            s.time = t0;
            let m = s.mass();
            let log = format!("mass {:.4} kg, J = [{:.5}, {:.5}, {:.5}] kg.m2", m[0], m[3], m[4], m[5]);
            (Box::new(SourceDynamics(s)), log)
        }
        ModelKind::PlateFoundation => {
            let d = FoundationDynamics::new(model, t0)?;
            let log = format!("{} states, {} plate modes", d.n_states(), model.plate_mode_count());
            (Box::new(d), log)
        }
        ModelKind::ModalFoundation => {
            let d = FoundationDynamics::new(model, t0)?;
            let log = format!(
                "{} states, {} foundation modes{}",
                d.n_states(),
                params.modal.as_ref().map_or(0, |m| m.data.omega.len()),
                if d.n_states() > 2 * params.modal.as_ref().map_or(0, |m| m.data.omega.len()) {
                    ", the joints' 18 directions on the residual compliance"
                } else {
                    ""
                }
            );
            (Box::new(d), log)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's isolator on a made-up modal foundation of three modes
    /// at its bottom joints.
    fn on_modal(nudge: f64) -> IsolatorConfig {
        use isolator_model::modal_foundation::{ModalConfig, ModalData};
        let mut cfg = IsolatorConfig::paper();
        cfg.foundation.joint_masses = JointMasses::None;
        let shape = |r: usize| -> [Vector3<f64>; 6] {
            std::array::from_fn(|i| Vector3::new(0.1 * (r + i) as f64, -0.05 * i as f64, 0.3 + 0.01 * r as f64))
        };
        let mut shapes: Vec<_> = (0..3).map(shape).collect();
        shapes[1][2].x += nudge;
        cfg.foundation.kind = FoundationKind::Modal(Box::new(ModalConfig {
            file: "deck.unv".into(),
            joint_nodes: [1, 2, 3, 4, 5, 6],
            modes: None,
            damping_ratio: None,
            static_compliance_file: None,
            data: ModalData {
                numbers: vec![7, 8, 9],
                omega: vec![150.0, 400.0, 900.0],
                zeta: vec![0.02; 3],
                shapes,
                nodes: cfg.bottom,
                static_compliance: None,
            },
        }));
        cfg
    }

    #[test]
    fn a_modal_foundations_data_is_in_the_table_and_its_guid() {
        let cfg = on_modal(0.0);
        let p = Params::from_config(&cfg).expect("an FMU's parameters");
        assert_eq!(
            p.to_config("x").foundation.kind,
            cfg.foundation.kind,
            "the round trip keeps the data"
        );
        let d = describe(ModelKind::MultiDimIsolator, &cfg, false).expect("described");
        let names: Vec<&str> = d.rows.iter().map(|v| v.name.as_str()).collect();
        assert!(names.contains(&"foundation.nModes") && !names.iter().any(|n| n.starts_with("plate.")));
        // nothing an instance could set and never start with: the bottom
        // joints are the nodes, the preload stiffness is frequency domain only there
        assert!(
            !names
                .iter()
                .any(|n| n.starts_with("A[") || *n == "limbs.preloadStiffness")
        );
        // 2 (6 + 3 modes) + 3 energies: no joint DOFs without a residual
        assert_eq!(d.n_states, 21);
        let guid = |c: &IsolatorConfig| {
            let d = describe(ModelKind::MultiDimIsolator, c, false).expect("described");
            crate::guid::guid_of(ModelKind::MultiDimIsolator, &d.rows)
        };
        // one shape value one part in 1e12 apart: another FMU, another GUID
        assert_ne!(guid(&cfg), guid(&on_modal(1e-12)));
        assert_eq!(guid(&cfg), guid(&on_modal(0.0)));
        // the plate's component FMU refuses it, naming the kind
        let e = describe(ModelKind::PlateFoundation, &cfg, false).expect_err("no plate");
        assert_eq!(e.path, "foundation.kind");
    }

    /// The modal foundation alone: 18 forces in, 18 velocities out, its
    /// joint masses as parameters (no preload flag: the source is not
    /// there), its states the modes'; a force along x at one joint moves it
    /// at once as `Φ Φᵀ F` accelerates it (massless joints: M = I).
    #[test]
    fn the_modal_foundation_fmu_takes_forces_in_three_directions() {
        let cfg = on_modal(0.0);
        let d = describe(ModelKind::ModalFoundation, &cfg, false).expect("described");
        let of = |c: Causality| d.rows.iter().filter(|v| v.causality == c).count();
        assert_eq!((of(Causality::Input), of(Causality::Output)), (18, 18));
        let names: Vec<&str> = d.rows.iter().map(|v| v.name.as_str()).collect();
        assert!(names.contains(&"foundation.nModes") && names.contains(&"joint[6].mass"));
        assert!(
            !names
                .iter()
                .any(|n| n.starts_with("plate.") || n.ends_with("staticJointMasses"))
        );
        assert_eq!(d.n_states, 6, "2 × 3 modes");
        let e = describe(ModelKind::ModalFoundation, &IsolatorConfig::paper(), false).expect_err("a plate");
        assert_eq!(e.path, "foundation.kind");
        let (mut dy, _) =
            assemble(ModelKind::ModalFoundation, &d.defaults, "x", 0.0, Some(&d.model)).expect("assembled");
        let mut u = [0.0; 18];
        u[3] = 2.0; // joint 2, x
        let mut y = [0.0; 18];
        dy.output_rates(&u, &[0.0; 18], &mut y);
        let isolator_model::config::FoundationKind::Modal(m) = &cfg.foundation.kind else {
            panic!("modal")
        };
        for a in 0..18 {
            let want: f64 = m.data.shapes.iter().map(|s| s[a / 3][a % 3] * s[1].x * 2.0).sum();
            assert!(
                (y[a] - want).abs() < 1e-12 * want.abs().max(1.0),
                "row {a}: {} vs {want}",
                y[a]
            );
        }
    }

    #[test]
    fn one_model_per_distinct_set_of_defaults() {
        let cfg = IsolatorConfig::paper();
        let mut d = Describer::new(&cfg, false);
        let sys = d.describe(ModelKind::MultiDimIsolator).unwrap();
        let mount = d.describe(ModelKind::IsolatorMount).unwrap();
        let source = d.describe(ModelKind::RigidSource).unwrap();
        let plate = d.describe(ModelKind::PlateFoundation).unwrap();
        // the system, the mount and the source have the same defaults: one model
        assert!(std::sync::Arc::ptr_eq(&sys.model, &mount.model));
        assert!(std::sync::Arc::ptr_eq(&sys.model, &source.model));
        // the plate's joint masses are its own parameters: its own model, the
        // same masses
        assert!(!std::sync::Arc::ptr_eq(&sys.model, &plate.model));
        assert!(!plate.defaults.static_joint_masses && sys.defaults.static_joint_masses);
        assert_eq!(plate.defaults.joint_mass, sys.defaults.joint_mass);
        assert_eq!(plate.model.joint_mass, sys.model.joint_mass);
        // and each is what a describer of its own gives
        for (k, shared) in [(ModelKind::IsolatorMount, &mount), (ModelKind::PlateFoundation, &plate)] {
            let alone = describe(k, &cfg, false).unwrap();
            assert_eq!(alone.defaults, shared.defaults);
            assert_eq!(alone.n_states, shared.n_states);
            assert_eq!(alone.rows.len(), shared.rows.len());
            assert_eq!(
                crate::guid::guid_of(k, &alone.rows),
                crate::guid::guid_of(k, &shared.rows)
            );
        }
    }

    #[test]
    fn setting_the_centre_of_mass_gives_it() {
        let cfg = IsolatorConfig::paper();
        let d = describe(ModelKind::MultiDimIsolator, &cfg, false).unwrap();
        let mut p = d.defaults.clone();
        assert!(!p.centre_given);
        let row = |name: &str| d.rows.iter().find(|v| v.name == name).unwrap().clone();
        let Slot::Param(k) = row("limb[1].k").slot else {
            panic!("limb[1].k is a parameter")
        };
        k.set_real(&mut p, 1e6);
        assert!(!p.centre_given, "another parameter gives nothing");
        let Slot::Param(cz) = row("source.c.z").slot else {
            panic!("source.c.z is a parameter")
        };
        cz.set_real(&mut p, -0.5);
        assert!(p.centre_given && p.centre[2] == -0.5);
    }
}
