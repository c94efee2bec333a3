//! `isolator modes`: natural frequencies of the plate and the coupled system.

use super::*;

#[derive(Args)]
pub(crate) struct ModesArgs {
    /// How many of each list to print.
    #[arg(long, default_value_t = 20)]
    pub(crate) count: usize,
    /// One JSON object instead of the tables: `plate_modes`,
    /// `plate_with_joint_masses_hz`, `coupled` (each mode's pole, kinetic
    /// energy shares and name); all modes, not `--count`.
    #[arg(long)]
    pub(crate) json: bool,
}

pub(crate) fn modes(model: &Model, a: &ModesArgs) -> Result<(), Error> {
    if a.count == 0 {
        return Err(Error::field(
            "--count",
            "must be at least 1 (how many modes each table lists)",
        ));
    }
    if a.json {
        return modes_json(model);
    }
    println!("isolator \"{}\": natural frequencies\n", model.config.name);
    match &model.foundation {
        Foundation::Plate(p) => {
            println!(
                "bare clamped plate ({} modes kept, residual flexibility {}):",
                p.modes.len(),
                if p.config.residual_flexibility { "on" } else { "off" }
            );
            println!("   #   m  n  λ²          f [Hz]");
            for (k, md) in p.modes.iter().enumerate().take(a.count) {
                println!(
                    "  {:>2}  {:>2} {:>2}  {:<10.4}  {:.3}{}",
                    k + 1,
                    md.m,
                    md.n,
                    md.lambda * md.lambda,
                    md.omega / (2.0 * std::f64::consts::PI),
                    if md.m > 0 {
                        if md.sin { "  (sin)" } else { "  (cos)" }
                    } else {
                        ""
                    }
                );
            }
            let fj = plate_with_joint_masses_hz(model)?;
            println!("\nplate with joint masses {:?} kg:", round4(&model.joint_mass));
            for (k, f) in fj.iter().enumerate().take(a.count) {
                println!("  {:>2}  {:.3} Hz", k + 1, f);
            }
        }
        Foundation::Rigid => println!("rigid foundation: no foundation modes"),
        Foundation::Tabulated(_) => {
            println!("tabulated foundation: its modes are not known to the model")
        }
    }
    println!();
    match Realisation::new(model) {
        Ok(real) => {
            let shapes = real.mode_shapes()?;
            println!(
                "coupled system ({} first-order states): poles with Im(s) ≥ 0, and where each mode's kinetic \
                 energy is",
                real.n_states()
            );
            println!("   #   f_n [Hz]      ζ         s [1/s]                    source  plate  joints  mode");
            for (k, m) in shapes.iter().enumerate().take(a.count) {
                let p = &m.pole;
                let s = format!("{:.4} {:+.4}j", p.s.re, p.s.im);
                println!(
                    "  {:>2}  {:<12.4}  {:<8.5}  {:<25}  {:>5.1}%  {:>4.1}%  {:>5.1}%  {}{}",
                    k + 1,
                    p.frequency_hz,
                    p.damping_ratio,
                    s,
                    100.0 * m.source.iter().sum::<f64>(),
                    100.0 * m.plate + 0.0, // + 0.0: no "-0.0 %"
                    100.0 * m.joints + 0.0,
                    mode_name(model, m),
                    match (p.s.im.abs() < 1e-9 * p.s.norm().max(1.0), p.s.re > 0.0) {
                        (true, true) => " (real pole, UNSTABLE: grows)",
                        (true, false) => " (real pole)",
                        (false, true) => " (UNSTABLE: grows)",
                        (false, false) => "",
                    }
                );
            }
            match preload_growing(model, &shapes) {
                Some(0) => println!("\nwith the preload's geometric stiffness every mode is stable"),
                Some(n) => println!(
                    "\nwith the preload's geometric stiffness {n} poles grow: the source would tip or buckle under \
                     its weight{}",
                    if model.preload.is_some() {
                        " (included above)"
                    } else {
                        " (the paper's model, above, leaves it out: [limbs] preload_stiffness = true)"
                    }
                ),
                None => {}
            }
        }
        Err(e) => println!("coupled system: no time-domain realisation ({e})"),
    }
    Ok(())
}

/// How many poles grow (Re s > 0) once the preload's geometric stiffness
/// is counted: among `shapes` (the model's own modes) if the model has it,
/// else those of the same model with it; `None` without a time-domain
/// realisation.
pub(crate) fn preload_growing(model: &Model, shapes: &[isolator_model::statespace::ModeShape]) -> Option<usize> {
    if model.preload.is_some() {
        return Some(shapes.iter().filter(|m| m.pole.s.re > 0.0).count());
    }
    let mut cfg = model.config.clone();
    cfg.preload_stiffness = true;
    let poles = Realisation::new(&Model::new(&cfg).ok()?).ok()?.poles().ok()?;
    Some(poles.iter().filter(|p| p.s.re > 0.0).count())
}

/// `isolator modes --json`.
pub(crate) fn modes_json(model: &Model) -> Result<(), Error> {
    let (plate, with_masses) = match &model.foundation {
        Foundation::Plate(p) => (
            p.modes
                .iter()
                .map(|md| {
                    serde_json::json!({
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
    let coupled: Vec<serde_json::Value> = shapes
        .iter()
        .flatten()
        .map(|m| {
            serde_json::json!({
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
    let doc = serde_json::json!({
        "plate_modes": plate,
        "plate_with_joint_masses_hz": with_masses,
        "coupled": coupled,
        "preload": {
            "in_model": model.preload.is_some(),
            "stable": growing.map(|n| n == 0),
            "growing_poles": growing,
        },
    });
    println!(
        "{}",
        serde_json::to_string_pretty(&doc).map_err(|e| Error::field("modes", e.to_string()))?
    );
    Ok(())
}

/// A coupled mode's plain name: the source DOF (and a second one with a
/// fifth of the source's share or more), the plate mode (m, n), or the
/// joint masses and the plate mode they ride on.
pub(crate) fn mode_name(model: &Model, m: &isolator_model::statespace::ModeShape) -> String {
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

pub(crate) fn round4(v: &[f64; 6]) -> Vec<f64> {
    v.iter().map(|x| (x * 1e4).round() / 1e4).collect()
}
