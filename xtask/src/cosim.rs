//! `cargo xtask cosim [--config FILE]`: the SSP system (RigidSource +
//! IsolatorMount + PlateFoundation, or ModalFoundation) co-simulated by the
//! harness master against the monolithic `MultiDimIsolator`, at the
//! description's 120 Hz case (the paper's by default), for several
//! communication steps, couplings and holds; prints the convergence table
//! with the observed order of convergence.

use fmi_harness::cosim::{Coupling, Hold, Ssp};
use fmi_harness::isolator_system::{GROUPS, T_END, WINDOW, agreement, distance, monolithic};
use fmi_harness::{Fmu, Scratch};
use std::fmt::Write as _;
use std::path::Path;

use isolator_cli::svg;

/// Communication steps, s.
pub const STEPS: [f64; 4] = [1e-3, 1e-4, 1e-5, 1e-6];

fn label(hold: Hold) -> &'static str {
    match hold {
        Hold::Zero => "ZOH",
        Hold::FirstOrder => "FOH",
        Hold::OutputDerivatives => "FOH-d",
    }
}

/// Prints the table; writes it as CSV and a figure to `out`.
pub fn table(dir: &Path, out: &Path) -> Result<(), String> {
    let ssp = Ssp::load_scratch(&dir.join("IsolatorSystem.ssp"), Scratch::new("cosim-ssp"))?;
    let fmus = ssp.load_fmus()?;
    let mono = Fmu::load_scratch(&dir.join("MultiDimIsolator.fmu"), Scratch::new("cosim-mono"))?;
    println!(
        "\nco-simulation of IsolatorSystem.ssp ({}) against MultiDimIsolator, from rest to t = {T_END} s;",
        ssp.components
            .iter()
            .map(|c| c.name.as_str())
            .collect::<Vec<_>>()
            .join(" + ")
    );
    println!("relative error max|x_cosim − x_mono| / max|x_mono| over the last two periods of 120 Hz;");
    println!("ZOH inputs held; FOH input derivatives from the last two points (Gauss–Seidel: the step's slope");
    println!("of values already advanced); FOH-d input derivatives = the giving FMU's output derivatives\n");
    let h0 = STEPS[1];
    let rest = monolithic(&ssp, &mono, h0, T_END, WINDOW, false)?;
    let steady = monolithic(&ssp, &mono, h0, T_END, WINDOW, true)?;
    let d = distance(&rest, &steady);
    println!(
        "monolithic from rest vs its periodic steady state at t = {T_END} s: {:.1e} (forces), {:.1e} (velocities)\n",
        d[0], d[1]
    );
    print!("{:<13} {:<6} {:>8}", "coupling", "hold", "h [s]");
    for g in GROUPS {
        print!(" {:>12}", g.split(' ').next_back().unwrap_or(g));
    }
    println!(" {:>7}", "order");
    let mut csv = String::from("coupling,hold,h_s");
    for g in GROUPS {
        let _ = write!(csv, ",{}", g.replace(' ', "_"));
    }
    csv.push('\n');
    let mut series = Vec::new();
    for hold in [Hold::Zero, Hold::FirstOrder, Hold::OutputDerivatives] {
        for coupling in [Coupling::Jacobi, Coupling::GaussSeidel] {
            let mut last: Option<(f64, f64)> = None;
            let mut points = Vec::new();
            for h in STEPS {
                if h < 1e-5 && hold != Hold::Zero {
                    continue;
                }
                let reference = monolithic(&ssp, &mono, h, T_END, WINDOW, false)?;
                let a = agreement(&ssp, &fmus, &reference, h, coupling, hold, T_END)?;
                print!("{:<13} {:<6} {:>8.0e}", format!("{coupling:?}"), label(hold), h);
                for e in a.errors {
                    print!(" {e:>12.2e}");
                }
                match last {
                    Some((h1, e1)) => println!(" {:>7.2}", (e1 / a.worst).ln() / (h1 / h).ln()),
                    None => println!(" {:>7}", "–"),
                }
                last = Some((h, a.worst));
                let _ = write!(csv, "{coupling:?},{hold:?},{h:e}");
                for e in a.errors {
                    let _ = write!(csv, ",{e:e}");
                }
                csv.push('\n');
                points.push((h, a.worst.log10()));
            }
            series.push(svg::Series {
                name: format!(
                    "{} {}",
                    if coupling == Coupling::Jacobi {
                        "Jacobi"
                    } else {
                        "G–Seidel"
                    },
                    label(hold)
                ),
                points,
                marks: Vec::new(),
            });
        }
    }
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    std::fs::write(out.join("convergence.csv"), csv).map_err(|e| e.to_string())?;
    let chart = svg::Chart {
        title: "Co-simulated IsolatorSystem.ssp against MultiDimIsolator, 120 Hz".into(),
        x_label: "communication step h [s]".into(),
        y_label: "log10 of the largest relative error".into(),
        log_x: true,
        equal_axes: false,
        series,
        note: Some("last 2 periods of 2 s".into()),
    };
    isolator_cli::write_atomic(&out.join("convergence.svg"), chart.render().as_bytes()).map_err(|e| e.to_string())?;
    println!(
        "\norder: observed between successive steps, of the largest error; table and figure in {}",
        out.strip_prefix(dir.parent().and_then(|p| p.parent()).unwrap_or(dir))
            .unwrap_or(out)
            .display()
    );
    Ok(())
}
