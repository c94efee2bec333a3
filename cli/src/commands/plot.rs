//! `isolator plot`: the SVG figures.

use super::*;

#[derive(Args)]
pub(crate) struct PlotArgs {
    #[command(flatten)]
    pub(crate) band: BandArgs,
    /// Folder for the SVG files (created if missing).
    #[arg(long, default_value = "isolator-plots")]
    pub(crate) out_dir: PathBuf,
    /// Half-width of the loci's band around the excitation frequency, as a
    /// fraction of it.
    #[arg(long, default_value_t = 0.25)]
    pub(crate) band_fraction: f64,
    /// Only the geometry figure (`geometry.svg`: top and side view, joints
    /// and limbs numbered, axes), nothing computed.
    #[arg(long)]
    pub(crate) geometry: bool,
}

/// The excitation in words with units (`120 Hz: Fx 1 N, Fz 1 N, My 1 N m`).
pub(crate) fn excitation_words(model: &Model, force: &Vector6<C64>) -> String {
    const UNIT: [&str; 6] = ["N", "N", "N", "N m", "N m", "N m"];
    let parts: Vec<String> = (0..6)
        .filter(|&k| force[k].norm() > 0.0)
        .map(|k| format!("{} {} {}", WRENCH[k], short(force[k].norm()), UNIT[k]))
        .collect();
    format!("{} Hz: {}", short(model.config.excitation.frequency), parts.join(", "))
}

pub(crate) fn transmissibility_chart(model: &Model, points: &[SweepPoint], log_x: bool, force: &Vector6<C64>) -> Chart {
    let f0 = model.config.excitation.frequency;
    let in_band =
        points.first().is_some_and(|p| p.frequency_hz <= f0) && points.last().is_some_and(|p| p.frequency_hz >= f0);
    let mark = model
        .solve(f0, force)
        .ok()
        .filter(|r| in_band && r.transmissibility > 0.0)
        .map(|r| (f0, r.transmissibility_db()));
    Chart {
        title: format!(
            "Power transmissibility T_P = P_out/P_in — \"{}\" (cf. paper Fig. 8)",
            model.config.name
        ),
        x_label: "frequency [Hz]".into(),
        y_label: "T_P [dB]".into(),
        log_x,
        equal_axes: false,
        series: vec![Series {
            name: "model".into(),
            points: points
                .iter()
                .map(|p| (p.frequency_hz, 10.0 * p.transmissibility.log10()))
                .collect(),
            marks: mark.into_iter().collect(),
        }],
        note: Some(format!(
            "{}excitation {}",
            if mark.is_some() { "● " } else { "" },
            excitation_words(model, force)
        )),
    }
}

pub(crate) fn plot(model: &Model, a: &PlotArgs) -> Result<(), Error> {
    let geometry = geometry_figure::geometry_svg(model);
    if a.geometry {
        write_atomic(&a.out_dir.join("geometry.svg"), geometry.as_bytes())?;
        eprintln!("wrote geometry.svg to {}", a.out_dir.display());
        return Ok(());
    }
    let points = run_sweep(model, &a.band)?;
    let (from, to) = a.band.range(model);
    let log_x = a.band.log || to / from > 20.0;
    let mut files: Vec<(String, String)> = vec![("geometry.svg".into(), geometry)];
    files.push((
        "transmissibility.svg".into(),
        transmissibility_chart(model, &points, log_x, &force_of(model, &a.band.force)?).render(),
    ));
    let power = Chart {
        title: format!("Power flow — \"{}\" (cf. paper Fig. 7)", model.config.name),
        x_label: "frequency [Hz]".into(),
        y_label: "power [dB re 1 W]".into(),
        log_x,
        equal_axes: false,
        series: vec![
            Series {
                name: "P_in".into(),
                points: points
                    .iter()
                    .map(|p| (p.frequency_hz, 10.0 * p.power_in.log10()))
                    .collect(),
                marks: vec![],
            },
            Series {
                name: "P_out".into(),
                points: points
                    .iter()
                    .map(|p| (p.frequency_hz, 10.0 * p.power_out.log10()))
                    .collect(),
                marks: vec![],
            },
            Series {
                name: "P_diss".into(),
                points: points
                    .iter()
                    .map(|p| (p.frequency_hz, 10.0 * p.power_dissipated.log10()))
                    .collect(),
                marks: vec![],
            },
        ],
        note: Some("P_diss (dashed) lies on P_in wherever P_out ≪ P_in".into()),
    };
    files.push(("power.svg".into(), power.render()));

    // loci around the excitation frequency
    let f0 = model.config.excitation.frequency;
    if !(a.band_fraction > 0.0 && a.band_fraction < 1.0) {
        return Err(Error::field(
            "--band-fraction",
            format!("must be in (0, 1), got {}", a.band_fraction),
        ));
    }
    let force = force_of(model, &a.band.force)?;
    let (lo, hi) = (f0 * (1.0 - a.band_fraction), f0 * (1.0 + a.band_fraction));
    if lo >= hi {
        return Err(Error::field(
            "--band-fraction",
            format!(
                "{} is too small a band about {f0} Hz for double precision",
                a.band_fraction
            ),
        ));
    }
    // fine enough that the lightly damped plate resonances stay round
    let lf = frequencies(lo, hi, 4001, false)?;
    let responses: Vec<Response> = lf
        .par_iter()
        .map(|f| model.solve(*f, &force))
        .collect::<Result<_, _>>()?;
    let at_f0 = model.solve(f0, &force)?;
    // one panel per joint (or limb), each on its own scale: the paper
    // discusses the shape of each one's locus
    let locus = |title: &str, unit: &str, prefix: &str, get: &dyn Fn(&Response) -> Vector6<C64>| {
        let charts: Vec<Chart> = (0..6)
            .map(|i| Chart {
                title: format!("{prefix}{}", i + 1),
                x_label: format!("Re [{unit}]"),
                y_label: format!("Im [{unit}]"),
                log_x: false,
                equal_axes: true,
                series: vec![Series {
                    name: format!("{prefix}{}", i + 1),
                    points: responses.iter().map(|r| (get(r)[i].re, get(r)[i].im)).collect(),
                    marks: vec![(get(&at_f0)[i].re, get(&at_f0)[i].im)],
                }],
                note: None,
            })
            .collect();
        svg::panels(
            &format!(
                "{title} — \"{}\", {:.1}–{:.1} Hz, ● = {} Hz (the excitation)",
                model.config.name,
                lf[0],
                lf[lf.len() - 1],
                short(f0)
            ),
            &charts,
            3,
        )
    };
    files.push((
        "joint-velocity-locus.svg".into(),
        locus(
            "Transverse velocity at the bottom joints (cf. Fig. 3)",
            "m/s",
            "A",
            &|r| r.joint_velocity,
        ),
    ));
    files.push((
        "joint-force-locus.svg".into(),
        locus("Transverse force at the bottom joints (cf. Fig. 4)", "N", "A", &|r| {
            r.joint_force
        }),
    ));
    files.push((
        "axial-force-locus.svg".into(),
        locus("Axial force of the six limbs (cf. Fig. 5)", "N", "limb ", &|r| {
            r.axial_force
        }),
    ));
    for (name, body) in &files {
        write_atomic(&a.out_dir.join(name), body.as_bytes())?;
    }
    eprintln!(
        "wrote {} to {}",
        files.iter().map(|f| f.0.as_str()).collect::<Vec<_>>().join(", "),
        a.out_dir.display()
    );
    Ok(())
}
