//! Design studies from Python: [`Study`], a study file as read, whose rows
//! are evaluated in ranges (on this machine's cores, or a range per Dask
//! task) and whose summary and best design come from the rows as the
//! command's do.

use crate::convert::{array, json};
use crate::{on_threads, value_error};
use isolator_model::Error;
use isolator_model::study::{Optimisation, Row, Study as Read};
use numpy::{PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use std::path::PathBuf;

/// Variants per detached call of [`Study::rows`]: between two, Python's
/// signals are checked (Ctrl-C stops a study within about a second).
const CHUNK: usize = 4096;

/// A study (docs/studies.md) as read and checked.
#[pyclass(frozen, module = "isolator._core")]
pub struct Study {
    text: String,
    origin: String,
    base_dir: Option<PathBuf>,
    study: Read,
}

#[pymethods]
impl Study {
    /// Reads a study's TOML: `origin` names it in errors, `base_dir`
    /// resolves its isolator's path.
    #[new]
    #[pyo3(signature = (text, origin, base_dir=None))]
    fn new(py: Python<'_>, text: String, origin: String, base_dir: Option<PathBuf>) -> PyResult<Study> {
        let study = py
            .detach(|| Read::from_toml_str(&text, &origin, base_dir.as_deref()))
            .map_err(value_error)?;
        Ok(Study {
            text,
            origin,
            base_dir,
            study,
        })
    }

    /// Reads the study file `path`.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Study> {
        let (text, origin, base) = crate::read_file(&path)?;
        Study::new(py, text, origin, base)
    }

    /// The study's TOML.
    #[getter]
    fn text(&self) -> &str {
        &self.text
    }

    /// Where it was read from.
    #[getter]
    fn origin(&self) -> &str {
        &self.origin
    }

    /// The folder its isolator's path is relative to.
    #[getter]
    fn base_dir(&self) -> Option<PathBuf> {
        self.base_dir.clone()
    }

    /// How many variants the study evaluates.
    fn __len__(&self) -> usize {
        self.study.len()
    }

    /// The numeric columns of the variants' table.
    fn columns(&self) -> Vec<String> {
        self.study.table_columns()
    }

    /// The isolator's TOML (the base design's).
    fn isolator_text(&self) -> &str {
        &self.study.isolator_text
    }

    /// Variants `start` to `stop` (exclusive) evaluated on `threads`
    /// threads (all cores if `None`), the interpreter released: `numbers`,
    /// a (rows, columns) float64 array, and `reasons` (`None` for a
    /// feasible row).
    #[pyo3(signature = (start, stop, threads=None))]
    fn rows<'py>(
        &self,
        py: Python<'py>,
        start: usize,
        stop: usize,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.study.len();
        if start > stop || stop > n {
            return Err(value_error(Error::field(
                "rows",
                format!("[{start}, {stop}) is not a range of the study's {n} variants"),
            )));
        }
        // in chunks, with Python's signals checked between them: Ctrl-C
        // (KeyboardInterrupt) stops a long study within a chunk's time
        let ev = py.detach(|| self.study.evaluator()).map_err(value_error)?;
        let mut rows = Vec::with_capacity(stop - start);
        let mut at = start;
        while at < stop {
            let end = stop.min(at + CHUNK);
            let part: Vec<Row> = py
                .detach(|| on_threads(threads, || (at..end).into_par_iter().map(|i| ev.row(i)).collect()))
                .map_err(value_error)?;
            rows.extend(part);
            py.check_signals()?;
            at = end;
        }
        self.table(py, rows)
    }

    /// Whether the study optimises (`method = "optimise"`).
    fn optimises(&self) -> bool {
        self.study.optimisation().is_some()
    }

    /// The rows of the variants with `values` ((rows, varied values), in
    /// column order), numbered from `first`, as [`Study::rows`] gives them:
    /// a generation of the optimiser on a worker.
    #[pyo3(signature = (first, values, threads=None))]
    fn rows_of<'py>(
        &self,
        py: Python<'py>,
        first: usize,
        values: PyReadonlyArray2<'py, f64>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let width = self.study.value_columns().len();
        if values.shape()[1] != width {
            return Err(value_error(Error::field(
                "values",
                format!("expected {width} values per row, got {}", values.shape()[1]),
            )));
        }
        let points: Vec<Vec<f64>> = values.as_array().rows().into_iter().map(|r| r.to_vec()).collect();
        if first.checked_add(points.len()).is_none_or(|end| end > self.study.len()) {
            return Err(value_error(Error::field(
                "first",
                format!(
                    "{first} + {} rows is beyond the study's {} evaluations",
                    points.len(),
                    self.study.len()
                ),
            )));
        }
        let rows = py
            .detach(|| -> Result<Vec<Row>, Error> {
                let ev = self.study.evaluator()?;
                on_threads(threads, || {
                    points
                        .into_par_iter()
                        .enumerate()
                        .map(|(k, v)| ev.row_of(first + k, v))
                        .collect()
                })
            })
            .map_err(value_error)?;
        self.table(py, rows)
    }

    /// Runs the optimiser: each generation evaluated on `threads` threads
    /// with the interpreter released, or, given `evaluate(first, values)`
    /// (a callable returning what [`Study::rows_of`] returns, e.g. from a
    /// Dask cluster), by it. Returns the rows (`numbers`, `reasons`), the
    /// search's `history` and whether it `converged`.
    #[pyo3(signature = (threads=None, evaluate=None))]
    fn optimise<'py>(
        &self,
        py: Python<'py>,
        threads: Option<usize>,
        evaluate: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let o: Optimisation = match evaluate {
            None => {
                // each generation detached, Python's signals checked between them
                let ev = py.detach(|| self.study.evaluator()).map_err(value_error)?;
                let mut failure = None;
                let o = self.study.optimise(&mut |first, points| {
                    let batch = || -> Vec<Row> {
                        points
                            .par_iter()
                            .enumerate()
                            .map(|(k, v)| ev.row_of(first + k, v.clone()))
                            .collect()
                    };
                    match py.detach(|| on_threads(threads, batch)) {
                        Ok(rows) => match py.check_signals() {
                            Ok(()) => Some(rows),
                            Err(e) => {
                                failure = Some(e);
                                None
                            }
                        },
                        Err(e) => {
                            failure = Some(value_error(e));
                            None
                        }
                    }
                });
                if let Some(e) = failure {
                    return Err(e);
                }
                o
            }
            Some(f) => {
                let width = self.study.value_columns().len();
                let mut failure = None;
                let o = self.study.optimise(&mut |first, points| {
                    let flat: Vec<f64> = points.iter().flatten().copied().collect();
                    let result = array(py, flat, &[points.len(), width])
                        .and_then(|a| f.call1((first, a)))
                        .and_then(|d| self.rows_from(&d.get_item("numbers")?, &d.get_item("reasons")?));
                    match result {
                        Ok(rows) if rows.len() == points.len() => Some(rows),
                        Ok(rows) => {
                            failure = Some(value_error(Error::field(
                                "evaluate",
                                format!("returned {} rows for {} points", rows.len(), points.len()),
                            )));
                            None
                        }
                        Err(e) => {
                            failure = Some(e);
                            None
                        }
                    }
                });
                if let Some(e) = failure {
                    return Err(e);
                }
                o
            }
        };
        let d = self.table(py, o.rows)?;
        d.set_item("history", o.history)?;
        d.set_item("converged", o.converged)?;
        Ok(d)
    }

    /// From every row (`numbers` and `reasons` as [`Study::rows`] gives
    /// them, in order): the summary (the dict of `summary.json`; with the
    /// optimiser's `history` and `converged` for `optimise`) and the best
    /// design's TOML (`None` without `[run] minimise` or a feasible row).
    #[pyo3(signature = (numbers, reasons, seconds, interrupted=false, history=None, converged=None))]
    #[allow(clippy::too_many_arguments)]
    fn finish<'py>(
        &self,
        py: Python<'py>,
        numbers: Bound<'py, PyAny>,
        reasons: Bound<'py, PyAny>,
        seconds: f64,
        interrupted: bool,
        history: Option<Vec<(usize, f64)>>,
        converged: Option<bool>,
    ) -> PyResult<(Bound<'py, PyAny>, Option<String>)> {
        let rows = self.rows_from(&numbers, &reasons)?;
        let search = history.map(|history| Optimisation {
            rows: rows.clone(),
            history,
            converged: converged.unwrap_or(false),
        });
        let summary = self.study.summary(&rows, interrupted, seconds, search.as_ref());
        let best = match self.study.best(&rows) {
            Some(b) => Some(self.study.design_toml(b).map_err(value_error)?),
            None => None,
        };
        Ok((json(py, &summary)?, best))
    }

    fn __repr__(&self) -> String {
        format!(
            "<Study {}: {} variants of {}, metrics {}>",
            self.origin,
            self.study.len(),
            self.study.isolator_origin,
            self.study
                .metrics
                .iter()
                .map(|m| m.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

impl Study {
    /// `numbers` and `reasons` as the table of rows.
    fn table<'py>(&self, py: Python<'py>, rows: Vec<Row>) -> PyResult<Bound<'py, PyDict>> {
        let width = self.study.table_columns().len();
        let numbers: Vec<f64> = rows.iter().flat_map(Row::numbers).collect();
        let d = PyDict::new(py);
        d.set_item("numbers", array(py, numbers, &[rows.len(), width])?)?;
        d.set_item("reasons", rows.into_iter().map(|r| r.reason).collect::<Vec<_>>())?;
        Ok(d)
    }

    /// The rows of a table: `numbers` ((rows, columns) float64) and
    /// `reasons` (one per row).
    fn rows_from(&self, numbers: &Bound<'_, PyAny>, reasons: &Bound<'_, PyAny>) -> PyResult<Vec<Row>> {
        let numbers: PyReadonlyArray2<'_, f64> = numbers.extract()?;
        let reasons: Vec<Option<String>> = reasons.extract()?;
        let width = self.study.table_columns().len();
        let shape = numbers.shape();
        if shape[1] != width || shape[0] != reasons.len() {
            return Err(value_error(Error::field(
                "numbers",
                format!("expected ({}, {width}) numbers, got {shape:?}", reasons.len()),
            )));
        }
        let values = self.study.value_columns().len();
        let a = numbers.as_array();
        Ok((0..shape[0])
            .map(|r| {
                let x: Vec<f64> = a.row(r).to_vec();
                Row {
                    index: x[0] as usize,
                    values: x[1..1 + values].to_vec(),
                    metrics: x[1 + values..width - 1].to_vec(),
                    feasible: x[width - 1] == 1.0,
                    reason: reasons[r].clone(),
                }
            })
            .collect())
    }
}
