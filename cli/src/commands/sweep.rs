//! `isolator sweep`: a frequency sweep to CSV or NumPy.

use super::plot::transmissibility_chart;
use super::*;

#[derive(Args)]
pub(crate) struct SweepArgs {
    #[command(flatten)]
    pub(crate) band: BandArgs,
    /// Output CSV file.
    #[arg(long, value_name = "FILE", required_unless_present = "npy")]
    pub(crate) csv: Option<PathBuf>,
    /// Output NumPy file: the same columns as a structured float64 array
    /// (`np.load`, `pandas.DataFrame`), NaN where the CSV is empty.
    #[arg(long, value_name = "FILE.npy")]
    pub(crate) npy: Option<PathBuf>,
    /// Also write the power transmissibility against frequency as SVG.
    #[arg(long, value_name = "FILE.svg")]
    pub(crate) plot: Option<PathBuf>,
}

pub(crate) fn sweep(model: &Model, a: &SweepArgs) -> Result<(), Error> {
    let points = run_sweep(model, &a.band)?;
    let (from, to) = a.band.range(model);
    let force = force_of(model, &a.band.force)?;
    // everything formatted before anything is written: an error leaves no file
    let mut files: Vec<(&PathBuf, Vec<u8>)> = Vec::new();
    if let Some(p) = &a.csv {
        files.push((p, sweep_csv(&points, &force).into_bytes()));
    }
    if let Some(p) = &a.npy {
        files.push((p, sweep_npy(&points, &force)));
    }
    if let Some(p) = &a.plot {
        let chart = transmissibility_chart(model, &points, a.band.log || to / from > 20.0, &force);
        files.push((p, chart.render().into_bytes()));
    }
    for (path, bytes) in &files {
        write_atomic(path, bytes)?;
    }
    eprintln!(
        "wrote {} frequencies {}–{} Hz to {}",
        points.len(),
        from,
        to,
        files
            .iter()
            .map(|(p, _)| p.display().to_string())
            .collect::<Vec<_>>()
            .join(" and ")
    );
    Ok(())
}
