//! The result documents: one harmonic case, the statics, the modes and the
//! state-space model as JSON values. What `isolator case|static|modes
//! --json` and `isolator statespace` print and what the Python package
//! returns as dicts come from these functions, so the keys are spelt once.
//!
//! Complex numbers are `[re, im]` pairs; SI units, the global frame (z
//! down), axial forces positive in tension (docs/model.md §1).

use crate::error::Error;
use crate::statespace::{ModeShape, Realisation, plate_with_joint_masses_hz};
use crate::statics::static_state;
use crate::sweep::{SweepPoint, degrees, modulus};
use crate::system::force_transmissibility;
use crate::system::{Foundation, Model, Response};
use crate::{C64, TWIST, WRENCH};
use nalgebra::{DMatrix, Matrix6, Vector6};
use serde_json::{Value, json};

/// `[re, im]`.
pub fn complex(z: &C64) -> Value {
    json!([z.re, z.im])
}

/// Six complex amplitudes as six `[re, im]` pairs.
pub fn complex6(v: &Vector6<C64>) -> Value {
    Value::Array(v.iter().map(complex).collect())
}

fn rows6(m: &Matrix6<f64>) -> Vec<Vec<f64>> {
    (0..6).map(|r| (0..6).map(|c| m[(r, c)]).collect()).collect()
}

fn rows(m: &DMatrix<f64>) -> Value {
    (0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect::<Vec<f64>>())
        .collect::<Vec<_>>()
        .into()
}

/// The three components of each joint's vector, `[[x, y, z]; 6]`, each a
/// `[re, im]` pair.
fn xyz6(v: &[nalgebra::Vector3<C64>; 6]) -> Value {
    Value::Array(
        v.iter()
            .map(|p| Value::Array(p.iter().map(complex).collect()))
            .collect(),
    )
}

/// One harmonic case (`isolator case --json`): the frequency, the axial
/// forces f (Eq. 31), the source's twist v_S (Eq. 32), the joints'
/// transverse velocities v_C (Eq. 33) and forces F_C (Eq. 34) — on a
/// modal foundation, whose joints move in three directions, each joint's
/// x, y, z (six lists of three) — the powers (Eq. 38–39) and T_P.
pub fn case(model: &Model, r: &Response) -> Value {
    let (velocity, force) = if model.joint_dofs() == 18 {
        (xyz6(&r.joint_velocity_xyz), xyz6(&r.joint_force_xyz))
    } else {
        (complex6(&r.joint_velocity), complex6(&r.joint_force))
    };
    json!({
        "frequency_hz": r.frequency_hz,
        "axial_force": complex6(&r.axial_force),
        "source_velocity": complex6(&r.source_velocity),
        "joint_velocity": velocity,
        "joint_force": force,
        "power_in": r.power_in,
        "power_out": r.power_out,
        "power_dissipated": r.power_dissipated,
        "transmissibility": r.transmissibility,
    })
}

/// The static state under the source's weight on a rigid base (`isolator
/// static --json`): the axial force solution f = G⁻¹ W (Eq. 11), the limbs'
/// lengths and strains, the deflection K⁻¹ W, the mount's stiffness K =
/// J_Sᵀ diag(k) J_S at the centre of mass, the preload's geometric
/// stiffness and the stability of K + K_g (docs/model.md §3.1).
pub fn statics(model: &Model) -> Value {
    let (g, s) = (&model.geometry, &model.source);
    let st = static_state(model);
    json!({
        "mass": s.mass,
        "centre": [s.centre.x, s.centre.y, s.centre.z],
        "condition_number": g.condition_number,
        "weight": st.weight.as_slice(),
        "axial_force": st.axial.as_slice(),
        "limb_length": g.length,
        "limb_strain": st.strain,
        "source_deflection": st.deflection.map(|d| d.as_slice().to_vec()),
        "stiffness": rows6(&st.stiffness),
        "preload_stiffness": rows6(&st.preload_stiffness),
        "preload_eigenvalues": st.preload_eigenvalues,
        "stable": st.stable,
        "preload_stiffness_in_model": model.preload.is_some(),
    })
}

/// The sweep's columns: magnitudes, then (appended, so that the first 24
/// columns keep their places) the phases of the complex quantities, the
/// moduli of the transmitted resultant `W_C` and the force transmissibility
/// `T_F,k = |W_C,k| / |F_S,k|` of each excited direction.
pub fn sweep_columns(force: &Vector6<C64>) -> Vec<String> {
    const UNIT: [&str; 6] = ["N", "N", "N", "N m", "N m", "N m"];
    let mut c: Vec<String> = [
        "frequency [Hz]",
        "P_in [W]",
        "P_out [W]",
        "P_diss [W]",
        "T_P [1]",
        "T_P [dB]",
    ]
    .map(String::from)
    .into();
    for (name, unit) in [
        ("|f", "| [N]"),
        ("|v_C", "| [m/s]"),
        ("|F_C", "| [N]"),
        ("arg f", " [deg]"),
        ("arg v_C", " [deg]"),
        ("arg F_C", " [deg]"),
    ] {
        c.extend((1..=6).map(|i| format!("{name}{i}{unit}")));
    }
    for (k, name) in WRENCH.iter().enumerate() {
        c.push(format!("|W_C {name}| [{}]", UNIT[k]));
    }
    // the directions with a T_F are those force_transmissibility gives one
    let excited = force_transmissibility(force, &Vector6::from_element(1.0));
    c.extend(
        (0..6)
            .filter(|&k| excited[k].is_some())
            .map(|k| format!("T_F {} [1]", WRENCH[k])),
    );
    c
}

/// One sweep point's values in the order of [`sweep_columns`]; `T_P [dB]`
/// is NaN where T_P ≤ 0 (a lossless foundation's rounding around 0).
pub fn sweep_row(p: &SweepPoint, force: &Vector6<C64>, out: &mut Vec<f64>) {
    out.clear();
    out.extend([
        p.frequency_hz,
        p.power_in,
        p.power_out,
        p.power_dissipated,
        p.transmissibility,
        if p.transmissibility > 0.0 {
            10.0 * p.transmissibility.log10()
        } else {
            f64::NAN
        },
    ]);
    let amplitudes = [&p.axial_force, &p.joint_velocity, &p.joint_force];
    for v in amplitudes {
        out.extend(v.iter().map(modulus));
    }
    for v in amplitudes {
        out.extend(v.iter().map(degrees));
    }
    let transmitted = Vector6::from(p.transmitted.map(|z| modulus(&z)));
    out.extend_from_slice(transmitted.as_slice());
    out.extend(force_transmissibility(force, &transmitted).iter().flatten());
}

/// How many poles grow (Re s > 0) once the preload's geometric stiffness
/// is counted: among `shapes` (the model's own modes) if the model has it,
/// else those of the same model with it; `None` without a time-domain
/// realisation.
pub fn preload_growing(model: &Model, shapes: &[ModeShape]) -> Option<usize> {
    if model.preload.is_some() {
        return Some(shapes.iter().filter(|m| m.pole.s.re > 0.0).count());
    }
    let mut cfg = model.config.clone();
    cfg.preload_stiffness = true;
    let poles = Realisation::new(&Model::new(&cfg).ok()?).ok()?.poles().ok()?;
    Some(poles.iter().filter(|p| p.s.re > 0.0).count())
}

/// The natural frequencies (`isolator modes --json`): the bare plate's
/// modes (m, n, λ², f), the plate's with the joint masses, a modal
/// foundation's kept modes (`foundation_modes`: its file's mode number,
/// frequency and damping ratio; empty for the other foundations), and the coupled
/// system's poles (docs/model.md §5) with each mode's kinetic-energy shares
/// and plain name; whether the preload's geometric stiffness makes a pole
/// grow.
pub fn modes(model: &Model) -> Result<Value, Error> {
    let (plate, with_masses) = match &model.foundation {
        Foundation::Plate(p) => (
            p.modes
                .iter()
                .map(|md| {
                    json!({
                        "m": md.m, "n": md.n, "sin": md.sin, "lambda2": md.lambda * md.lambda,
                        "frequency_hz": md.omega / (2.0 * std::f64::consts::PI),
                    })
                })
                .collect::<Vec<_>>(),
            plate_with_joint_masses_hz(model)?,
        ),
        _ => (Vec::new(), Vec::new()),
    };
    let shapes = match Realisation::new(model) {
        Ok(real) => Some(real.mode_shapes()?),
        Err(_) => None,
    };
    let coupled: Vec<Value> = shapes
        .iter()
        .flatten()
        .map(|m| {
            json!({
                "frequency_hz": m.pole.frequency_hz,
                "damping_ratio": m.pole.damping_ratio,
                "s": [m.pole.s.re, m.pole.s.im],
                "source_share": m.source,
                "plate_share": m.plate,
                "joint_share": m.joints,
                "name": mode_name(model, m),
                "stable": m.pole.s.re < 0.0,
            })
        })
        .collect();
    let growing = shapes.as_deref().and_then(|sh| preload_growing(model, sh));
    // a modal foundation's kept modes, as its file gives them
    let foundation_modes: Vec<Value> = match &model.foundation {
        Foundation::Modal(m) => (0..m.data.omega.len())
            .map(|r| {
                json!({
                    "mode": m.data.numbers[r],
                    "frequency_hz": m.data.omega[r] / (2.0 * std::f64::consts::PI),
                    "damping_ratio": m.data.zeta[r],
                })
            })
            .collect(),
        _ => Vec::new(),
    };
    Ok(json!({
        "plate_modes": plate,
        "plate_with_joint_masses_hz": with_masses,
        "foundation_modes": foundation_modes,
        "coupled": coupled,
        "preload": {
            "in_model": model.preload.is_some(),
            "stable": growing.map(|n| n == 0),
            "growing_poles": growing,
        },
    }))
}

/// A coupled mode's plain name: the source DOF (and a second one with a
/// fifth of the source's share or more), the plate mode (m, n), or the
/// joint masses and the plate mode they ride on.
pub fn mode_name(model: &Model, m: &ModeShape) -> String {
    const DOF: [&str; 6] = [
        "sway along x",
        "sway along y",
        "bounce (z)",
        "rocking about x",
        "rocking about y",
        "yaw (about z)",
    ];
    let plate_mode = || match (&model.foundation, m.dominant_plate_mode) {
        (Foundation::Plate(p), Some(k)) if k < p.modes.len() => {
            let md = &p.modes[k];
            let kind = match (md.m, md.sin) {
                (0, _) => "",
                (_, true) => " sin",
                (_, false) => " cos",
            };
            format!("plate ({},{}){kind}", md.m, md.n)
        }
        (Foundation::Modal(f), Some(k)) if k < f.data.numbers.len() => {
            format!("foundation mode {}", f.data.numbers[k])
        }
        (Foundation::Modal(_), _) => "foundation".to_string(),
        _ => "plate".to_string(),
    };
    match m.kind() {
        "plate" => plate_mode(),
        "joints" => format!("joint masses on {}", plate_mode()),
        _ => {
            let mut order: Vec<usize> = (0..6).collect();
            order.sort_by(|a, b| m.source[*b].total_cmp(&m.source[*a]));
            let total: f64 = m.source.iter().sum();
            if m.source[order[1]] >= 0.2 * total {
                format!("source {} + {}", DOF[order[0]], DOF[order[1]])
            } else {
                format!("source {}", DOF[order[0]])
            }
        }
    }
}

/// The state-space model of the time-domain realisation (docs/model.md §5),
/// `dx/dt = A x + B u, y = C x + D u`, with its names.
#[derive(Debug, Clone)]
pub struct StateSpace {
    /// A (n × n).
    pub a: DMatrix<f64>,
    /// B (n × 12): the wrench on the source, the transverse forces on the
    /// plate (on a modal foundation: forces on it along the limbs).
    pub b: DMatrix<f64>,
    /// C (24 × n): the source's twist, the axial forces, the joints' velocities and forces.
    pub c: DMatrix<f64>,
    /// D (24 × 12).
    pub d: DMatrix<f64>,
    /// One name per state (a coordinate of q, or `der(…)` of one).
    pub states: Vec<String>,
    /// One name per input.
    pub inputs: Vec<String>,
    /// One name per output.
    pub outputs: Vec<String>,
}

impl StateSpace {
    /// The realisation of `model` and its names (errors: a model without a
    /// time-domain realisation, e.g. hysteretic damping or a tabulated
    /// foundation).
    pub fn of(model: &Model) -> Result<StateSpace, Error> {
        let real = Realisation::new(model)?;
        let (c, d) = real.output_matrices();
        let nq = real.Pq.nrows();
        let axes = ["x", "y", "z", "rx", "ry", "rz"];
        // a modal foundation's joint rows are along the limbs (Realisation::d)
        let modal = matches!(model.foundation, crate::system::Foundation::Modal(_));
        let foundation = if modal { "foundation" } else { "plate" };
        let q_name = |i: usize| -> String {
            if i < 6 {
                format!("source.{}", axes[i])
            } else if i < 6 + real.n_modes {
                format!("{foundation}.eta[{}]", i - 5)
            } else {
                format!("joint[{}].w", i - 5 - real.n_modes)
            }
        };
        // each state is one coordinate of q (q = Pq x) or one velocity (q̇ = Vx x)
        let mut states = Vec::with_capacity(real.n_states());
        for j in 0..real.n_states() {
            let find = |m: &DMatrix<f64>| (0..nq).find(|&i| m[(i, j)] == 1.0);
            let name = match (find(&real.Pq), find(&real.Vx)) {
                (Some(i), _) => q_name(i),
                (None, Some(i)) => format!("der({})", q_name(i)),
                (None, None) => format!("x[{}]", j + 1),
            };
            states.push(name);
        }
        let mut inputs: Vec<String> = WRENCH.iter().map(|w| format!("source.{w}")).collect();
        inputs.extend((1..=6).map(|i| format!("{foundation}.F[{i}]")));
        let mut outputs: Vec<String> = TWIST.iter().map(|w| format!("source.{w}")).collect();
        outputs.extend((1..=6).map(|i| format!("limb[{i}].f")));
        outputs.extend((1..=6).map(|i| format!("joint[{i}].v")));
        outputs.extend((1..=6).map(|i| format!("joint[{i}].F")));
        Ok(StateSpace {
            a: real.A.clone(),
            b: real.B.clone(),
            c,
            d,
            states,
            inputs,
            outputs,
        })
    }

    /// The document `isolator statespace --out FILE.json` writes.
    pub fn document(&self, model: &Model) -> Value {
        let joints = if matches!(model.foundation, crate::system::Foundation::Modal(_)) {
            "forces on the modal foundation at the joints along the limbs' axes S_i; outputs: the source's twist, \
             the axial forces, the joints' velocities along the limbs (S_i · v_A,i) and the limbs' forces on the \
             foundation along their axes (its 3-D force is that times S_i)"
        } else {
            "transverse forces on the plate at the joints; outputs: the source's twist, the axial forces, the \
             joints' transverse velocities and the forces on the plate"
        };
        json!({
            "description": format!("linear state-space model of the isolator's time-domain realisation about the \
                static equilibrium: dx/dt = A x + B u, y = C x + D u (SI units, global axes z down, axial forces + \
                in tension; inputs: the wrench on the source at its centre of mass and {joints})"),
            "config": model.config.name,
            "states": self.states,
            "inputs": self.inputs,
            "outputs": self.outputs,
            "A": rows(&self.a),
            "B": rows(&self.b),
            "C": rows(&self.c),
            "D": rows(&self.d),
        })
    }
}
