//! `isolator modes`: natural frequencies of the plate and the coupled system.

use super::*;
use isolator_model::documents::{mode_name, preload_growing};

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
    outln!("isolator \"{}\": natural frequencies\n", model.config.name);
    match &model.foundation {
        Foundation::Plate(p) => {
            outln!(
                "bare clamped plate ({} modes kept, residual flexibility {}):",
                p.modes.len(),
                if p.config.residual_flexibility { "on" } else { "off" }
            );
            outln!("   #   m  n  λ²          f [Hz]");
            for (k, md) in p.modes.iter().enumerate().take(a.count) {
                outln!(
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
            outln!("\nplate with joint masses {:?} kg:", round4(&model.joint_mass));
            for (k, f) in fj.iter().enumerate().take(a.count) {
                outln!("  {:>2}  {:.3} Hz", k + 1, f);
            }
        }
        Foundation::Rigid => outln!("rigid foundation: no foundation modes"),
        Foundation::Tabulated(_) => {
            outln!("tabulated foundation: its modes are not known to the model")
        }
        Foundation::Modal(m) => {
            outln!("modal foundation ({} modes kept from its file):", m.data.omega.len());
            outln!("   #   mode  f [Hz]      ζ");
            for (k, (w, z)) in m.data.omega.iter().zip(&m.data.zeta).enumerate().take(a.count) {
                outln!(
                    "  {:>2}  {:>4}  {:<10.3}  {:.4}",
                    k + 1,
                    m.data.numbers[k],
                    w / (2.0 * std::f64::consts::PI),
                    z
                );
            }
        }
    }
    outln!();
    match Realisation::new(model) {
        Ok(real) => {
            let shapes = real.mode_shapes()?;
            outln!(
                "coupled system ({} first-order states): poles with Im(s) ≥ 0, and where each mode's kinetic \
                 energy is",
                real.n_states()
            );
            // a modal foundation's share under "found" (its modes' coordinates)
            let column = if matches!(model.foundation, Foundation::Modal(_)) {
                "found"
            } else {
                "plate"
            };
            outln!("   #   f_n [Hz]      ζ         s [1/s]                    source  {column}  joints  mode");
            for (k, m) in shapes.iter().enumerate().take(a.count) {
                let p = &m.pole;
                let s = format!("{:.4} {:+.4}j", p.s.re, p.s.im);
                outln!(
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
                Some(0) => outln!("\nwith the preload's geometric stiffness every mode is stable"),
                Some(n) => outln!(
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
        Err(e) => outln!("coupled system: no time-domain realisation ({e})"),
    }
    Ok(())
}

/// `isolator modes --json`.
pub(crate) fn modes_json(model: &Model) -> Result<(), Error> {
    let doc = isolator_model::documents::modes(model)?;
    outln!(
        "{}",
        serde_json::to_string_pretty(&doc).map_err(|e| Error::field("modes", e.to_string()))?
    );
    Ok(())
}

pub(crate) fn round4(v: &[f64; 6]) -> Vec<f64> {
    v.iter().map(|x| (x * 1e4).round() / 1e4).collect()
}
