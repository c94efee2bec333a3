//! `isolator study`: a design study (docs/studies.md) on every core —
//! its variants' table, the metrics' statistics, the best design and the
//! figures.

use super::*;
use isolator_model::study::{Optimisation, Row, Study, rank_correlation};
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Args)]
pub(crate) struct StudyArgs {
    /// The study (TOML, docs/studies.md).
    #[arg(value_name = "STUDY.toml")]
    pub(crate) study: PathBuf,
    /// The folder for variants.csv, variants.npy, summary.json, best.toml
    /// and the figures (created if missing).
    #[arg(long, value_name = "DIR")]
    pub(crate) out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub(crate) threads: Option<usize>,
}

/// Set by Ctrl-C: the variants not yet started are skipped and what is
/// done is written.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

#[cfg(unix)]
extern "C" fn on_interrupt(_: libc::c_int) {
    INTERRUPTED.store(true, Ordering::Relaxed);
}

pub(crate) fn study(a: &StudyArgs) -> Result<(), Error> {
    let study = Study::from_file(&a.study)?;
    let threads = threads(a.threads)?;
    let ev = study.evaluator()?;
    let n = study.len();
    let started = std::time::Instant::now();
    #[cfg(unix)]
    // SAFETY: the handler only stores to an atomic, which is
    // async-signal-safe; installed before the worker threads start.
    unsafe {
        libc::signal(libc::SIGINT, on_interrupt as *const () as libc::sighandler_t);
    }
    let pb = ProgressBar::new(n as u64);
    pb.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} variants ({eta} left; Ctrl-C keeps what is done)")
            .expect("valid template"),
    );
    // Monte-Carlo and grids: every variant on its own; the optimiser: a
    // generation (or polish step) at a time, each evaluated in parallel
    // one variant, unless Ctrl-C came first
    let one = |i: usize, values: Vec<f64>| -> Option<Row> {
        if INTERRUPTED.load(Ordering::Relaxed) {
            return None;
        }
        let row = ev.row_of(i, values);
        pb.inc(1);
        Some(row)
    };
    let batch = |first: usize, points: &[Vec<f64>]| -> Vec<Option<Row>> {
        points
            .par_iter()
            .enumerate()
            .map(|(k, v)| one(first + k, v.clone()))
            .collect()
    };
    let search = || -> (Vec<Row>, Option<Optimisation>) {
        if study.optimisation().is_some() {
            let o = study.optimise(&mut |first, points| batch(first, points).into_iter().collect());
            (o.rows.clone(), Some(o))
        } else {
            // each variant's values made where it is evaluated; after Ctrl-C
            // the rest are skipped and only the rows done are kept
            let rows = (0..n).into_par_iter().filter_map(|i| one(i, study.values(i))).collect();
            (rows, None)
        }
    };
    let (rows, optimisation) = match threads {
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .map_err(|e| Error::field("--threads", e.to_string()))?
            .install(search),
        None => search(),
    };
    pb.finish_and_clear();
    let interrupted = INTERRUPTED.load(Ordering::Relaxed);
    let seconds = started.elapsed().as_secs_f64();

    // everything formatted before anything is written
    let best = study.best(&rows);
    let mut files: Vec<(PathBuf, Vec<u8>)> = vec![
        (a.out.join("variants.csv"), variants_csv(&study, &rows).into_bytes()),
        (
            a.out.join("variants.npy"),
            structured_npy(
                &study.table_columns(),
                rows.len(),
                &rows.iter().flat_map(Row::numbers).collect::<Vec<_>>(),
            ),
        ),
        (
            a.out.join("summary.json"),
            serde_json::to_string_pretty(&study.summary(&rows, interrupted, seconds, optimisation.as_ref()))
                .expect("JSON of numbers and text")
                .into_bytes(),
        ),
        (a.out.join("histograms.svg"), histograms(&study, &rows).into_bytes()),
        (
            a.out.join("sensitivity.svg"),
            sensitivity_chart(&study, &rows).into_bytes(),
        ),
    ];
    if let Some(b) = best {
        files.push((a.out.join("best.toml"), study.design_toml(b)?.into_bytes()));
    }
    if let Some(o) = &optimisation {
        files.push((a.out.join("convergence.svg"), convergence_chart(&study, o).into_bytes()));
        // a figure that cannot be drawn costs only the figure, not the results
        match best.map(|b| best_chart(&study, b)) {
            Some(Ok(svg)) => files.push((a.out.join("best.svg"), svg.into_bytes())),
            Some(Err(e)) => eprintln!("warning: best.svg not drawn: {e}"),
            None => {}
        }
    }
    std::fs::create_dir_all(&a.out)
        .map_err(|e| Error::field("--out", format!("cannot create {}: {e}", a.out.display())))?;
    for (path, bytes) in &files {
        write_atomic(path, bytes)?;
    }
    let feasible = rows.iter().filter(|r| r.feasible).count();
    eprintln!(
        "{} {} {} {n} variants ({feasible} feasible) in {seconds:.2} s{}; wrote {}",
        if interrupted { "interrupted after" } else { "evaluated" },
        rows.len(),
        if optimisation.is_some() { "of at most" } else { "of" },
        match &optimisation {
            Some(o) if o.converged => ", converged".to_string(),
            Some(_) => ", not converged (the budget ran out first)".to_string(),
            None => String::new(),
        },
        files
            .iter()
            .map(|(p, _)| p.file_name().unwrap_or_default().to_string_lossy().into_owned())
            .collect::<Vec<_>>()
            .join(", ")
    );
    if let (Some(b), Some(m)) = (best, study.run.minimise) {
        eprintln!(
            "best: variant {} with {} = {} (best.toml)",
            b.index, study.metrics[m].name, b.metrics[m]
        );
    }
    if interrupted {
        return Err(Error::field(
            "study",
            "interrupted (Ctrl-C): the variants done are written",
        ));
    }
    Ok(())
}

/// `variants.csv`: one row per variant (numbers in their shortest exact
/// form, empty where not a number), and the reason of an infeasible one.
fn variants_csv(study: &Study, rows: &[Row]) -> String {
    let mut s = study.table_columns().join(",");
    s.push_str(",reason\n");
    for r in rows {
        let numbers = r.numbers();
        let last = numbers.len() - 1;
        // index and feasible as integers, the rest in their shortest exact form
        let cells: Vec<String> = numbers
            .iter()
            .enumerate()
            .map(|(k, x)| match (k, x.is_finite()) {
                (0, _) => r.index.to_string(),
                (k, _) if k == last => u8::from(r.feasible).to_string(),
                (_, true) => format!("{x:?}"),
                (_, false) => String::new(),
            })
            .collect();
        s.push_str(&cells.join(","));
        s.push(',');
        if let Some(why) = &r.reason {
            s.push('"');
            s.push_str(&why.replace('"', "\"\""));
            s.push('"');
        }
        s.push('\n');
    }
    s
}

/// A histogram per metric (the finite values, 20 bins), as step lines.
fn histograms(study: &Study, rows: &[Row]) -> String {
    let charts: Vec<Chart> = study
        .metrics
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let xs: Vec<f64> = rows.iter().map(|r| r.metrics[k]).filter(|x| x.is_finite()).collect();
            let (lo, hi) = xs
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
            let bins = 20;
            let width = if hi > lo { (hi - lo) / bins as f64 } else { 1.0 };
            let mut counts = vec![0usize; bins];
            for x in &xs {
                counts[(((x - lo) / width) as usize).min(bins - 1)] += 1;
            }
            let mut points = Vec::new();
            for (b, &c) in counts.iter().enumerate() {
                let x0 = lo + b as f64 * width;
                points.push((x0, c as f64));
                points.push((x0 + width, c as f64));
            }
            Chart {
                title: format!("{} ({})", m.name, m.kind.name()),
                x_label: m.name.clone(),
                y_label: "variants".into(),
                log_x: false,
                equal_axes: false,
                series: vec![Series {
                    name: format!("{} variants", xs.len()),
                    points: if xs.is_empty() { Vec::new() } else { points },
                    marks: Vec::new(),
                }],
                note: None,
            }
        })
        .collect();
    svg::panels("The metrics over the variants", &charts, 2)
}

/// Rank correlation of every varied value (by column number) with every
/// metric: which value (which tolerance) drives which metric.
fn sensitivity_chart(study: &Study, rows: &[Row]) -> String {
    let columns = study.value_columns();
    let series = study
        .metrics
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let y: Vec<f64> = rows.iter().map(|r| r.metrics[k]).collect();
            let points: Vec<(f64, f64)> = (0..columns.len())
                .map(|c| {
                    let x: Vec<f64> = rows.iter().map(|r| r.values[c]).collect();
                    ((c + 1) as f64, rank_correlation(&x, &y))
                })
                .filter(|(_, r)| r.is_finite())
                .collect();
            Series {
                name: m.name.clone(),
                marks: points.clone(),
                points,
            }
        })
        .collect();
    let note = columns
        .iter()
        .enumerate()
        .map(|(c, name)| format!("{}: {name}", c + 1))
        .collect::<Vec<_>>()
        .join("; ");
    Chart {
        title: "Sensitivity: Spearman rank correlation of each varied value with each metric".into(),
        x_label: "varied value (column)".into(),
        y_label: "rank correlation".into(),
        log_x: false,
        equal_axes: false,
        series,
        note: Some(note),
    }
    .render()
}

/// The optimiser's progress: the best feasible objective against the
/// evaluations used.
fn convergence_chart(study: &Study, o: &Optimisation) -> String {
    let name = study
        .run
        .minimise
        .map(|m| study.metrics[m].name.clone())
        .unwrap_or_default();
    Chart {
        title: format!("The search: the best feasible {name} so far"),
        x_label: "evaluations".into(),
        y_label: name.clone(),
        log_x: false,
        equal_axes: false,
        series: vec![Series {
            name: format!("best feasible {name}"),
            points: o
                .history
                .iter()
                .filter(|(_, f)| f.is_finite())
                .map(|&(n, f)| (n as f64, f))
                .collect(),
            marks: Vec::new(),
        }],
        note: Some(if o.converged {
            "converged: the compass search reached its finest step".into()
        } else {
            "not converged: the budget ran out first".into()
        }),
    }
    .render()
}

/// T_P of the best design over the base design's, on the study's grid.
fn best_chart(study: &Study, best: &Row) -> Result<String, Error> {
    let design = |text: &str| -> Result<Model, Error> {
        Model::new(&isolator_model::IsolatorConfig::from_toml_str(
            text,
            "best",
            study.isolator_dir.as_deref(),
        )?)
    };
    let base = design(&study.isolator_text)?;
    let better = design(&study.design_toml(best)?)?;
    let curve = |m: &Model| -> Result<Vec<(f64, f64)>, Error> {
        study
            .frequencies
            .iter()
            .map(|&f| Ok((f, 10.0 * m.solve(f, &study.force)?.transmissibility.log10())))
            .collect()
    };
    let f = &study.frequencies;
    Ok(Chart {
        title: "Power transmissibility: the best design and the base".into(),
        x_label: "frequency [Hz]".into(),
        y_label: "T_P [dB]".into(),
        log_x: f[f.len() - 1] / f[0] > 20.0,
        equal_axes: false,
        series: vec![
            Series {
                name: "base design".into(),
                points: curve(&base)?,
                marks: Vec::new(),
            },
            Series {
                name: format!("best design (variant {})", best.index),
                points: curve(&better)?,
                marks: Vec::new(),
            },
        ],
        note: None,
    }
    .render())
}
