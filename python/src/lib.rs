//! # isolator._core
//!
//! The extension module under the `isolator` Python package
//! (python/isolator): one class, [`Model`], an assembled isolator and the
//! TOML it was read from, whose methods return plain dicts of numpy arrays
//! and floats; the package's `Isolator`, `Case`, `Sweep` and `Variants`
//! are written in Python on top of it. Every computation runs with the
//! interpreter released (other Python threads go on), sweeps and variant
//! studies on all cores (rayon); every input error is a `ValueError` with
//! the command's message (the field as a TOML path, the reason, the line
//! where a file has one). Nothing here panics on input: the model returns
//! errors, and the checks below turn non-finite results into errors.

mod convert;
mod study;
mod sweep;

use convert::{array, array1, complex6, json};
use isolator_model::config::{IsolatorConfig, MAX_CONFIG_BYTES, PRESETS, read_text};
use isolator_model::documents::{self, StateSpace, sweep_columns};
use isolator_model::edit::{Change, edit, limb_springs};
use isolator_model::system::{Foundation, LimbModel};
use isolator_model::variants::{Powers, Shared};
use isolator_model::{C64, Error, Model as Assembled};
use nalgebra::Vector6;
use numpy::{PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// The most frequencies of one call (as `isolator sweep`).
const MAX_FREQUENCIES: usize = isolator_model::sweep::MAX_POINTS;

fn value_error(e: Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// An assembled isolator and its description.
#[pyclass(frozen, module = "isolator._core")]
pub struct Model {
    text: String,
    origin: String,
    base_dir: Option<PathBuf>,
    model: Assembled,
}

/// `f` checked (finite, > 0 Hz) with its name in errors.
fn frequency(name: &str, f: f64) -> Result<f64, Error> {
    Assembled::omega(f).map_err(|e| Error::field(name, e.reason))?;
    Ok(f)
}

/// The frequencies of a 1-D array, each checked, at most [`MAX_FREQUENCIES`].
fn frequencies(freqs: &PyReadonlyArray1<'_, f64>) -> Result<Vec<f64>, Error> {
    if freqs.len() > MAX_FREQUENCIES {
        return Err(Error::field(
            "frequencies_hz",
            format!(
                "at most {MAX_FREQUENCIES} frequencies in one call, got {} (split the band)",
                freqs.len()
            ),
        ));
    }
    let v = freqs.as_array().to_vec();
    for (k, &f) in v.iter().enumerate() {
        frequency(&format!("frequencies_hz[{k}]"), f)?;
    }
    Ok(v)
}

/// The error of a result that left double precision, naming what is too large.
fn overflow(force_given: bool, at: f64) -> Error {
    let (path, what) = if force_given {
        ("force", "the force is too large")
    } else {
        (
            "excitation.amplitude",
            "the excitation (or a stiffness, damping or mass) is too large",
        )
    };
    Error::field(
        path,
        format!("at {at} Hz the results overflow double precision: {what}"),
    )
}

/// Runs `work` on `threads` threads (all cores if `None`).
fn on_threads<T: Send>(threads: Option<usize>, work: impl FnOnce() -> T + Send) -> Result<T, Error> {
    // the command's bound (four per core, 16 at least)
    match isolator_model::sweep::check_threads("threads", threads, " (or None: all cores)")? {
        None => Ok(work()),
        Some(n) => Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| Error::field("threads", e.to_string()))?
            .install(work)),
    }
}

impl Model {
    fn read(text: String, origin: String, base_dir: Option<PathBuf>) -> Result<Model, Error> {
        let config = IsolatorConfig::from_toml_str(&text, &origin, base_dir.as_deref())?;
        let model = Assembled::new(&config).map_err(|e| relocate(e, &text, &origin))?;
        Ok(Model {
            text,
            origin,
            base_dir,
            model,
        })
    }

    /// The wrench: `force` as given (six complex numbers, finite), or the
    /// config's excitation.
    fn force(&self, force: Option<Vec<C64>>) -> Result<Vector6<C64>, Error> {
        let f = self.given_force(force)?;
        if f.iter().all(|z| *z == C64::new(0.0, 0.0)) {
            return Err(Error::field(
                "force",
                "all six components are 0: nothing excites the source, and T_P = P_out/P_in would be 0/0",
            ));
        }
        Ok(f)
    }

    /// The wrench as given, or the description's excitation.
    fn given_force(&self, force: Option<Vec<C64>>) -> Result<Vector6<C64>, Error> {
        match force {
            None => Ok(Vector6::from_fn(|k, _| {
                C64::new(self.model.config.excitation.amplitude[k], 0.0)
            })),
            Some(v) => {
                if v.len() != 6 {
                    return Err(Error::field(
                        "force",
                        format!("expected six components [Fx, Fy, Fz, Mx, My, Mz], got {}", v.len()),
                    ));
                }
                if let Some(k) = v.iter().position(|z| !z.re.is_finite() || !z.im.is_finite()) {
                    return Err(Error::field(
                        format!("force[{k}]"),
                        format!("must be finite, got {}", v[k]),
                    ));
                }
                Ok(Vector6::from_column_slice(&v))
            }
        }
    }
}

/// A description or study file: its text (at most [`MAX_CONFIG_BYTES`]),
/// its name in errors and its folder (what its relative paths are
/// relative to).
fn read_file(path: &Path) -> PyResult<(String, String, Option<PathBuf>)> {
    let origin = path.display().to_string();
    let text = read_text(path, MAX_CONFIG_BYTES).map_err(|e| value_error(Error::field("", e).with_origin(&origin)))?;
    Ok((text, origin, path.parent().map(Path::to_path_buf)))
}

/// An assembly error of a file gets the file's line of the field.
fn relocate(e: Error, text: &str, origin: &str) -> Error {
    match e.line {
        Some(_) => e.with_origin(origin),
        None => Error {
            line: isolator_model::config::locate(text, &e.path),
            ..e
        }
        .with_origin(origin),
    }
}

#[pymethods]
impl Model {
    /// Reads and assembles a description: `text` (TOML), `origin` (its
    /// name in errors), `base_dir` (where a tabulated foundation's file is).
    #[new]
    #[pyo3(signature = (text, origin, base_dir=None))]
    fn new(py: Python<'_>, text: String, origin: String, base_dir: Option<PathBuf>) -> PyResult<Model> {
        py.detach(|| Model::read(text, origin, base_dir)).map_err(value_error)
    }

    /// Reads and assembles the description in the file `path`.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Model> {
        let (text, origin, base) = read_file(&path)?;
        py.detach(|| Model::read(text, origin, base)).map_err(value_error)
    }

    /// The description's TOML.
    #[getter]
    fn text(&self) -> &str {
        &self.text
    }

    /// Its name in errors: the file, the preset, or what made it.
    #[getter]
    fn origin(&self) -> &str {
        &self.origin
    }

    /// The folder relative file names are resolved in, if any.
    #[getter]
    fn base_dir(&self) -> Option<PathBuf> {
        self.base_dir.clone()
    }

    /// The description's `name`.
    #[getter]
    fn name(&self) -> &str {
        &self.model.config.name
    }

    /// The description as a dict (the TOML's tables and values).
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t: toml::Table = toml::from_str(&self.text).map_err(|e| PyValueError::new_err(e.to_string()))?;
        convert::table(py, &t)
    }

    /// What the assembly is, in a line: foundation, modes, limbs.
    fn summary(&self) -> String {
        let m = &self.model;
        let foundation = match &m.foundation {
            Foundation::Rigid => "rigid foundation".to_string(),
            Foundation::Plate(p) => format!("clamped plate, {} modes", p.modes.len()),
            Foundation::Tabulated(t) => format!("tabulated foundation, {} frequencies", t.frequency.len()),
            Foundation::Modal(f) => format!("modal foundation, {} modes", f.data.omega.len()),
        };
        let k: Vec<String> = m.config.limbs.iter().map(|l| l.stiffness.to_string()).collect();
        format!(
            "{foundation}; source {:.3} kg; k = [{}] N/m{}",
            m.source.mass,
            k.join(", "),
            if m.preload.is_some() {
                "; preload stiffness on"
            } else {
                ""
            }
        )
    }

    /// A new model: this description with `changes` (dotted TOML paths and
    /// values) applied and validated; this one is unchanged.
    fn replace<'py>(&self, py: Python<'py>, changes: Vec<(String, Bound<'py, PyAny>)>) -> PyResult<Model> {
        let changes = changes
            .iter()
            .map(|(p, v)| Ok((p.clone(), convert::change(p, v)?)))
            .collect::<PyResult<Vec<Change>>>()?;
        py.detach(|| self.replaced(&changes)).map_err(value_error)
    }

    /// The harmonic case at `frequency_hz` (Eq. 29–39): a dict of the
    /// response's amplitudes (complex (6,) arrays) and powers (floats).
    #[pyo3(signature = (frequency_hz, force=None))]
    fn case<'py>(&self, py: Python<'py>, frequency_hz: f64, force: Option<Vec<C64>>) -> PyResult<Bound<'py, PyDict>> {
        let given = force.is_some();
        let r = py
            .detach(|| {
                let f = frequency("frequency_hz", frequency_hz)?;
                let force = self.force(force)?;
                let r = self.model.solve(f, &force)?;
                if !sweep::finite(&r) {
                    return Err(overflow(given, f));
                }
                Ok(r)
            })
            .map_err(value_error)?;
        let d = PyDict::new(py);
        d.set_item("frequency", r.frequency_hz)?;
        d.set_item("force", complex6(py, &r.force))?;
        d.set_item("axial_force", complex6(py, &r.axial_force))?;
        d.set_item("source_velocity", complex6(py, &r.source_velocity))?;
        if sweep::per_joint(&self.model) == 3 {
            let xyz = |v: &[nalgebra::Vector3<C64>; 6]| v.iter().flat_map(|p| p.iter().copied()).collect::<Vec<C64>>();
            d.set_item("joint_velocity", array(py, xyz(&r.joint_velocity_xyz), &[6, 3])?)?;
            d.set_item("joint_force", array(py, xyz(&r.joint_force_xyz), &[6, 3])?)?;
        } else {
            d.set_item("joint_velocity", complex6(py, &r.joint_velocity))?;
            d.set_item("joint_force", complex6(py, &r.joint_force))?;
        }
        d.set_item("transmitted", complex6(py, &r.transmitted_wrench))?;
        d.set_item("power_in", r.power_in)?;
        d.set_item("power_out", r.power_out)?;
        d.set_item("power_dissipated", r.power_dissipated)?;
        d.set_item("transmissibility", r.transmissibility)?;
        Ok(d)
    }

    /// A sweep over `frequencies_hz`: every quantity of a case as arrays
    /// over frequency, and the rows of `isolator sweep`'s table.
    #[pyo3(signature = (frequencies_hz, force=None, threads=None))]
    fn sweep<'py>(
        &self,
        py: Python<'py>,
        frequencies_hz: PyReadonlyArray1<'py, f64>,
        force: Option<Vec<C64>>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let freqs = frequencies(&frequencies_hz).map_err(value_error)?;
        let given = force.is_some();
        let (a, force, columns) = py
            .detach(|| -> Result<_, Error> {
                let force = self.force(force)?;
                let columns = sweep_columns(&force);
                let a = on_threads(threads, || sweep::sweep(&self.model, &freqs, &force, columns.len()))?.map_err(
                    |stop| match stop {
                        sweep::Stop::Failed(e) => e,
                        sweep::Stop::Overflow(at) => overflow(given, at),
                    },
                )?;
                Ok((a, force, columns))
            })
            .map_err(value_error)?;
        let n = a.frequency.len();
        let width = columns.len();
        let d = PyDict::new(py);
        d.set_item("frequency", array1(py, a.frequency))?;
        d.set_item("power_in", array1(py, a.power_in))?;
        d.set_item("power_out", array1(py, a.power_out))?;
        d.set_item("power_dissipated", array1(py, a.power_dissipated))?;
        d.set_item("transmissibility", array1(py, a.transmissibility))?;
        d.set_item("force", complex6(py, &force))?;
        d.set_item("axial_force", array(py, a.axial_force, &[n, 6])?)?;
        d.set_item("source_velocity", array(py, a.source_velocity, &[n, 6])?)?;
        let joints: &[usize] = if a.per_joint == 3 { &[n, 6, 3] } else { &[n, 6] };
        d.set_item("joint_velocity", array(py, a.joint_velocity, joints)?)?;
        d.set_item("joint_force", array(py, a.joint_force, joints)?)?;
        d.set_item("transmitted", array(py, a.transmitted, &[n, 6])?)?;
        d.set_item("force_transmissibility", array(py, a.force_transmissibility, &[n, 6])?)?;
        d.set_item("columns", columns)?;
        d.set_item("table", array(py, a.table, &[n, width])?)?;
        Ok(d)
    }

    /// The coupled mobility Γ (Eq. 37) at each frequency, (n, 12, 12).
    fn mobility<'py>(
        &self,
        py: Python<'py>,
        frequencies_hz: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let freqs = frequencies(&frequencies_hz).map_err(value_error)?;
        let w = 6 + self.model.joint_dofs();
        let v = py
            .detach(|| -> Result<Vec<C64>, Error> {
                let per: Vec<Vec<C64>> = freqs
                    .par_iter()
                    .map(|&f| {
                        let g = self.model.coupled_mobility_matrix(f)?;
                        Ok((0..w * w).map(|k| g[(k / w, k % w)]).collect())
                    })
                    .collect::<Result<_, Error>>()?;
                let v: Vec<C64> = per.concat();
                match v.iter().position(|z| !z.re.is_finite() || !z.im.is_finite()) {
                    Some(k) => Err(Error::field(
                        "mobility",
                        format!(
                            "Γ at {} Hz leaves double precision (a stiffness, damping or mass is too large or too small)",
                            freqs[k / (w * w)]
                        ),
                    )),
                    None => Ok(v),
                }
            })
            .map_err(value_error)?;
        array(py, v, &[freqs.len(), w, w])
    }

    /// The mobilities of `isolator frf` (docs/frf.md) at each frequency:
    /// coupled Γ (Eq. 37), source α (Eq. 22), limbs β (Eq. 27) and
    /// foundation γ with its joint masses (Eq. 28).
    fn frf<'py>(&self, py: Python<'py>, frequencies_hz: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyDict>> {
        let freqs = frequencies(&frequencies_hz).map_err(value_error)?;
        let m = &self.model;
        let nj = m.joint_dofs();
        let nan = C64::new(f64::NAN, f64::NAN);
        let per = py
            .detach(|| -> Result<Vec<[Vec<C64>; 5]>, Error> {
                freqs
                    .par_iter()
                    .map(|&f| {
                        let omega = Assembled::omega(f)?;
                        let g = m.coupled_mobility_matrix(f)?;
                        let a = m.source.mobility(omega);
                        let found = m.joint_mobility(f)?;
                        let mut point = Vec::with_capacity(6);
                        let mut transfer = Vec::with_capacity(6);
                        for l in &m.limbs {
                            match l.rod_mobility(omega) {
                                None => {
                                    point.push(l.flexibility(omega));
                                    transfer.push(nan);
                                }
                                Some((b11, b12)) => {
                                    point.push(b11);
                                    transfer.push(b12);
                                }
                            }
                        }
                        let all = |n: usize, at: &dyn Fn(usize, usize) -> C64| -> Vec<C64> {
                            (0..n * n).map(|k| at(k / n, k % n)).collect()
                        };
                        let values = [
                            all(6 + nj, &|r, c| g[(r, c)]),
                            all(6, &|r, c| a[(r, c)]),
                            point,
                            transfer,
                            all(nj, &|r, c| found[(r, c)]),
                        ];
                        let bad = |z: &C64| !z.re.is_finite() || !z.im.is_finite();
                        if values[..3].iter().chain(&values[4..]).flatten().any(bad) {
                            return Err(Error::field(
                                "frf",
                                format!(
                                    "the mobilities at {f} Hz leave double precision (a stiffness, damping or mass \
                                     is too large or too small)"
                                ),
                            ));
                        }
                        Ok(values)
                    })
                    .collect()
            })
            .map_err(value_error)?;
        let n = freqs.len();
        let column = |i: usize| -> Vec<C64> { per.iter().flat_map(|p| p[i].iter().copied()).collect() };
        let d = PyDict::new(py);
        d.set_item("frequency", array1(py, freqs.clone()))?;
        d.set_item("coupled", array(py, column(0), &[n, 6 + nj, 6 + nj])?)?;
        d.set_item("source", array(py, column(1), &[n, 6, 6])?)?;
        d.set_item("limbs", array(py, column(2), &[n, 6])?)?;
        d.set_item("limbs_transfer", array(py, column(3), &[n, 6])?)?;
        d.set_item("foundation", array(py, column(4), &[n, nj, nj])?)?;
        let rods: Vec<bool> = m
            .limbs
            .iter()
            .map(|l| matches!(l.model, LimbModel::Rod { .. }))
            .collect();
        d.set_item("rod", rods)?;
        Ok(d)
    }

    /// `isolator static --json` as a dict.
    fn statics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let doc = py.detach(|| documents::statics(&self.model));
        json(py, &doc)
    }

    /// `isolator modes --json` as a dict.
    fn modes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let doc = py.detach(|| documents::modes(&self.model)).map_err(value_error)?;
        json(py, &doc)
    }

    /// A, B, C, D (numpy arrays) and the names of the states, inputs and
    /// outputs of the time-domain realisation (docs/model.md §5).
    fn statespace<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let ss = py.detach(|| StateSpace::of(&self.model)).map_err(value_error)?;
        let d = PyDict::new(py);
        for (name, m) in [("A", &ss.a), ("B", &ss.b), ("C", &ss.c), ("D", &ss.d)] {
            // nalgebra is column-major; numpy's default is row-major
            let v: Vec<f64> = (0..m.nrows())
                .flat_map(|r| (0..m.ncols()).map(move |c| m[(r, c)]))
                .collect();
            d.set_item(name, array(py, v, &[m.nrows(), m.ncols()])?)?;
        }
        d.set_item("states", ss.states)?;
        d.set_item("inputs", ss.inputs)?;
        d.set_item("outputs", ss.outputs)?;
        Ok(d)
    }

    /// The powers and T_P of each variant (a list of changes as for
    /// `replace`) over `frequencies_hz`, as (variants, frequencies) arrays;
    /// what a variant does not change is assembled once
    /// (isolator_model::variants), the variants run in parallel.
    #[pyo3(signature = (changes, frequencies_hz, force=None, threads=None))]
    fn sweep_variants<'py>(
        &self,
        py: Python<'py>,
        changes: Vec<Vec<(String, Bound<'py, PyAny>)>>,
        frequencies_hz: PyReadonlyArray1<'py, f64>,
        force: Option<Vec<C64>>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let freqs = frequencies(&frequencies_hz).map_err(value_error)?;
        let variants = changes
            .iter()
            .enumerate()
            .map(|(i, c)| {
                c.iter()
                    .map(|(p, v)| Ok((p.clone(), convert::change(p, v)?)))
                    .collect::<PyResult<Vec<Change>>>()
                    .map_err(|e| PyValueError::new_err(format!("changes[{i}]: {}", e.value(py))))
            })
            .collect::<PyResult<Vec<_>>>()?;
        let given = force.is_some();
        let n = freqs.len();
        let out = py
            .detach(|| -> Result<Vec<Powers>, Error> {
                let force = self.force(force)?;
                let shared = Shared::new(self.model.clone(), &freqs, &force)?;
                let mut out = vec![Powers::default(); variants.len() * n];
                on_threads(threads, || {
                    out.par_chunks_mut(n.max(1))
                        .zip(variants.par_iter())
                        .enumerate()
                        .try_for_each(|(i, (slot, changes))| -> Result<(), Error> {
                            let name = |e: Error| Error {
                                path: format!("changes[{i}]: {}", e.path),
                                ..e
                            };
                            // the springs alone read directly, anything else through the text
                            let config = match limb_springs(&self.model.config, changes) {
                                Some(config) => config,
                                None => self.variant(changes).map_err(name)?.1,
                            };
                            shared.powers_into(&config, slot).map_err(name)?;
                            if let Some(k) = slot.iter().position(|p| {
                                ![p.power_in, p.power_out, p.power_dissipated, p.transmissibility]
                                    .iter()
                                    .all(|x| x.is_finite())
                            }) {
                                return Err(name(overflow(given, freqs[k])));
                            }
                            Ok(())
                        })
                })??;
                Ok(out)
            })
            .map_err(value_error)?;
        let v = variants.len();
        let d = PyDict::new(py);
        let field = |f: fn(&Powers) -> f64| out.iter().map(f).collect::<Vec<f64>>();
        d.set_item("frequency", array1(py, freqs.clone()))?;
        d.set_item("power_in", array(py, field(|p| p.power_in), &[v, n])?)?;
        d.set_item("power_out", array(py, field(|p| p.power_out), &[v, n])?)?;
        d.set_item("power_dissipated", array(py, field(|p| p.power_dissipated), &[v, n])?)?;
        d.set_item("transmissibility", array(py, field(|p| p.transmissibility), &[v, n])?)?;
        Ok(d)
    }
}

impl Model {
    /// The description with `changes`, read and validated (origin
    /// `replace`: the edited text is no file, so an error names the key,
    /// not a line).
    fn variant(&self, changes: &[Change]) -> Result<(String, IsolatorConfig), Error> {
        let text = edit(&self.text, changes)?;
        let config = IsolatorConfig::from_toml_str(&text, "replace", self.base_dir.as_deref())
            .map_err(|e| Error { line: None, ..e })?;
        Ok((text, config))
    }

    fn replaced(&self, changes: &[Change]) -> Result<Model, Error> {
        let (text, config) = self.variant(changes)?;
        let model = Assembled::sharing(&config, &self.model).map_err(|e| e.with_origin("replace"))?;
        Ok(Model {
            text,
            origin: self.origin.clone(),
            base_dir: self.base_dir.clone(),
            model,
        })
    }
}

/// The names of the shipped presets.
#[pyfunction]
fn presets() -> Vec<&'static str> {
    PRESETS.iter().map(|(n, _)| *n).collect()
}

/// The TOML of the preset `name`.
#[pyfunction]
fn preset_text(name: &str) -> PyResult<&'static str> {
    PRESETS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| *t)
        .ok_or_else(|| {
            PyValueError::new_err(format!(
                "preset: no preset \"{name}\" (there are: {})",
                presets().join(", ")
            ))
        })
}

/// The version of the model (the workspace's).
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Model>()?;
    m.add_class::<study::Study>()?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_function(wrap_pyfunction!(preset_text, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    Ok(())
}
