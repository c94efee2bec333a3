//! The isolator's own comparisons on top of the generic master of
//! [`crate::cosim`]: the co-simulated `IsolatorSystem` SSP against the
//! monolithic `MultiDimIsolator` FMU at the paper's 120 Hz case. Everything
//! that knows the isolator's variable names (`joint[i].F`, the SSP's
//! `mount`, `plate` or `foundation` and `source` elements) is here; the loader and the
//! master know none of them.

use crate::Fmu;
use crate::cosim::{Coupling, Hold, Master, ParamValue, Ssp, check, real_parameter};

/// One communication point of the comparison: what [`GROUPS`] names.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Sample {
    /// Forces on the foundation at the bottom joints, transverse (on a modal
    /// foundation: along the limbs, `S_i · F_A,i`), N.
    pub joint_force: [f64; 6],
    /// Velocities of the bottom joints, transverse (on a modal foundation:
    /// along the limbs, `S_i · v_A,i`), m/s.
    pub joint_velocity: [f64; 6],
    /// Axial forces of the limbs, N.
    pub axial_force: [f64; 6],
    /// Power into the source, W.
    pub power_in: f64,
    /// Power into the foundation, W.
    pub power_out: f64,
}

impl Sample {
    /// The values of group `g` of [`GROUPS`].
    pub fn group(&self, g: usize) -> &[f64] {
        match g {
            0 => &self.joint_force,
            1 => &self.joint_velocity,
            2 => &self.axial_force,
            3 => std::slice::from_ref(&self.power_in),
            _ => std::slice::from_ref(&self.power_out),
        }
    }
}

/// Simulated time of the comparison, s: the transient from rest has
/// decayed to about 1e-5 of the steady amplitude by then (both the
/// co-simulation and the monolithic run start from rest, so the comparison
/// does not depend on it).
pub const T_END: f64 = 2.0;

/// Comparison window, s: the last two periods of the paper's 120 Hz.
pub const WINDOW: f64 = 2.0 / 120.0;

/// What the co-simulated system is compared on (each over the six joints
/// or limbs where it has six members).
pub const GROUPS: [&str; 5] = [
    "bottom-joint forces F_C",
    "bottom-joint velocities v_C",
    "axial forces f",
    "power in",
    "power out",
];

/// How closely a co-simulation of the isolator SSP follows the monolithic
/// FMU: per group of [`GROUPS`], `max |x_cosim − x_mono| / max |x_mono|`
/// over the communication points of the last `window` seconds.
#[derive(Debug, Clone, Copy)]
pub struct Agreement {
    /// Communication step, s.
    pub h: f64,
    /// Coupling.
    pub coupling: Coupling,
    /// Hold.
    pub hold: Hold,
    /// Relative errors, in the order of [`GROUPS`].
    pub errors: [f64; 5],
    /// The largest of them.
    pub worst: f64,
}

/// The monolithic FMU's time histories of the [`GROUPS`] from rest (or, with `steady`, on the
/// periodic steady state), under the SSP's internal excitation, at the
/// communication points `k h` with `k h ≥ t_end − window`.
pub fn monolithic(ssp: &Ssp, mono: &Fmu, h: f64, t_end: f64, window: f64, steady: bool) -> Result<Vec<Sample>, String> {
    monolithic_with(ssp, mono, &[], h, t_end, window, steady)
}

/// [`monolithic`] with `overrides` (the monolithic FMU's own variable
/// names) set after the excitation: the same system as an SSP whose
/// parameter set was changed the same way.
pub fn monolithic_with(
    ssp: &Ssp,
    mono: &Fmu,
    overrides: &[(&str, ParamValue)],
    h: f64,
    t_end: f64,
    window: f64,
    steady: bool,
) -> Result<Vec<Sample>, String> {
    let i = mono
        .instantiate("monolithic")
        .map_err(|l| format!("MultiDimIsolator: {l:?}"))?;
    check(i.setup(0.0, None), "MultiDimIsolator: fmi2SetupExperiment", &i)?;
    check(i.enter_init(), "MultiDimIsolator: fmi2EnterInitializationMode", &i)?;
    let mut pairs = vec![(
        mono.vr("excitation.frequency"),
        real_parameter(ssp, "source.excitation.frequency")?,
    )];
    for w in ["Fx", "Fy", "Fz", "Mx", "My", "Mz"] {
        pairs.push((
            mono.vr(&format!("excitation.{w}")),
            real_parameter(ssp, &format!("source.excitation.{w}"))?,
        ));
    }
    let (vrs, vals): (Vec<u32>, Vec<f64>) = pairs.into_iter().unzip();
    check(i.set_real_vr(&vrs, &vals), "MultiDimIsolator: excitation", &i)?;
    check(
        i.set_boolean_vr(&[mono.vr("excitation.startSteady")], &[steady]),
        "MultiDimIsolator: excitation.startSteady",
        &i,
    )?;
    for (name, value) in overrides {
        let vr = mono
            .md
            .variable(name)
            .ok_or_else(|| format!("MultiDimIsolator has no variable {name}"))?
            .vr;
        let s = match *value {
            ParamValue::Real(x) => i.set_real_vr(&[vr], &[x]),
            ParamValue::Integer(x) => i.set_integer_vr(&[vr], &[x]),
            ParamValue::Boolean(x) => i.set_boolean_vr(&[vr], &[x]),
        };
        check(s, &format!("MultiDimIsolator: {name}"), &i)?;
    }
    check(i.exit_init(), "MultiDimIsolator: fmi2ExitInitializationMode", &i)?;
    let six = |g: &str| -> Vec<u32> { (1..=6).map(|k| mono.vr(&g.replace("{}", &k.to_string()))).collect() };
    let (force, velocity, axial) = (six("joint[{}].F"), six("joint[{}].v"), six("limb[{}].f"));
    let powers = [mono.vr("power.in"), mono.vr("power.out")];
    let read = |vrs: &[u32], out: &mut [f64]| check(i.get_real_vr(vrs, out), "MultiDimIsolator: fmi2GetReal", &i);
    let steps = (t_end / h).round() as usize;
    let first = ((t_end - window) / h).ceil().max(0.0) as usize;
    let mut rows = Vec::new();
    for k in 0..=steps {
        if k >= first {
            let mut s = Sample::default();
            read(&force, &mut s.joint_force)?;
            read(&velocity, &mut s.joint_velocity)?;
            read(&axial, &mut s.axial_force)?;
            let mut p = [0.0; 2];
            read(&powers, &mut p)?;
            (s.power_in, s.power_out) = (p[0], p[1]);
            rows.push(s);
        }
        if k < steps {
            check(i.do_step(k as f64 * h, h), "MultiDimIsolator: fmi2DoStep", &i)?;
        }
    }
    Ok(rows)
}

/// Relative distance per group of two histories from [`monolithic`]:
/// `max |a − b| / max |b|` over the samples and the group's members.
pub fn distance(a: &[Sample], b: &[Sample]) -> [f64; 5] {
    let mut diff = [0.0f64; 5];
    let mut scale = [0.0f64; 5];
    for (x, y) in a.iter().zip(b) {
        for g in 0..GROUPS.len() {
            for (p, q) in x.group(g).iter().zip(y.group(g)) {
                diff[g] = diff[g].max((p - q).abs());
                scale[g] = scale[g].max(q.abs());
            }
        }
    }
    std::array::from_fn(|g| diff[g] / scale[g])
}

/// Co-simulates the SSP from rest to `t_end` at step `h` and compares it
/// with `reference` (from [`monolithic`] with the same `h`, `t_end`, `window`).
pub fn agreement(
    ssp: &Ssp,
    fmus: &[Fmu],
    reference: &[Sample],
    h: f64,
    coupling: Coupling,
    hold: Hold,
    t_end: f64,
) -> Result<Agreement, String> {
    let mut m = Master::new(ssp, fmus, coupling, hold, 0.0, &[], Vec::new())?;
    let six = |m: &Master, element: &str, name: &str| -> Result<Vec<(usize, usize)>, String> {
        (1..=6)
            .map(|i| m.locate(element, &name.replace("{}", &i.to_string())))
            .collect()
    };
    // a modal foundation's joints move in three directions: compared along
    // the limbs, as MultiDimIsolator gives them
    let modal = ssp.components.iter().any(|c| c.name == "foundation");
    let (foundation, axes): (&str, &[&str]) = if modal {
        ("foundation", &["x", "y", "z"])
    } else {
        ("plate", &["z"])
    };
    let mut force = Vec::new();
    let mut velocity = Vec::new();
    for a in axes {
        force.push(six(&m, "mount", &format!("bottom[{{}}].F{a}"))?);
        velocity.push(six(&m, foundation, &format!("bottom[{{}}].v{a}"))?);
    }
    let axial = six(&m, "mount", "limb[{}].f")?;
    let twist: Vec<(usize, usize)> = ["vx", "vy", "vz", "wx", "wy", "wz"]
        .iter()
        .map(|w| m.locate("source", &format!("source.{w}")))
        .collect::<Result<_, _>>()?;
    let omega = 2.0 * std::f64::consts::PI * real_parameter(ssp, "source.excitation.frequency")?;
    let amp: Vec<f64> = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
        .iter()
        .map(|w| real_parameter(ssp, &format!("source.excitation.{w}")))
        .collect::<Result<_, _>>()?;
    let steps = (t_end / h).round() as usize;
    let first = steps + 1 - reference.len();
    let mut rows = Vec::with_capacity(reference.len());
    // per sample and joint the mount's force on the foundation and the
    // foundation's velocity, in the directions compared
    let mut raw: Vec<[([f64; 3], [f64; 3]); 6]> = Vec::with_capacity(reference.len());
    for k in 0..=steps {
        if k >= first {
            let t = k as f64 * h;
            let mut s = Sample::default();
            let mut here = [([0.0; 3], [0.0; 3]); 6];
            for (j, (f3, v3)) in here.iter_mut().enumerate() {
                for a in 0..axes.len() {
                    (f3[a], v3[a]) = (m.output(force[a][j]), m.output(velocity[a][j]));
                    s.power_out += f3[a] * v3[a];
                }
                s.axial_force[j] = m.output(axial[j]);
            }
            raw.push(here);
            // the excitation is the source's own: F_S = a cos Ωt
            s.power_in = (0..6).map(|j| amp[j] * (omega * t).cos() * m.output(twist[j])).sum();
            rows.push(s);
        }
        if k < steps {
            m.step(h)?;
        }
    }
    // the limb directions: the mount exerts f_i S_i on the foundation, so
    // S_i is that force over the axial force, taken where it is largest
    // (the plate's rows are z alone)
    let directions: [[f64; 3]; 6] = std::array::from_fn(|j| {
        if !modal {
            return [1.0, 0.0, 0.0];
        }
        let at = (0..rows.len())
            .max_by(|&a, &b| rows[a].axial_force[j].abs().total_cmp(&rows[b].axial_force[j].abs()))
            .unwrap_or(0);
        match (rows.get(at), raw.get(at)) {
            (Some(r), Some(here)) => {
                let f = here[j].0;
                let n = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
                let sign = if r.axial_force[j] < 0.0 { -1.0 } else { 1.0 };
                if n > 0.0 { f.map(|x| sign * x / n) } else { [0.0; 3] }
            }
            _ => [0.0; 3],
        }
    });
    for (s, here) in rows.iter_mut().zip(&raw) {
        for (j, (f, v)) in here.iter().enumerate() {
            s.joint_force[j] = (0..3).map(|a| directions[j][a] * f[a]).sum();
            s.joint_velocity[j] = (0..3).map(|a| directions[j][a] * v[a]).sum();
        }
    }
    let errors = distance(&rows, reference);
    Ok(Agreement {
        h,
        coupling,
        hold,
        errors,
        worst: errors.iter().copied().fold(0.0, f64::max),
    })
}
