//! `smfel._smfel`, the compiled core of the Python package `smfel` (python/smfel/): the
//! library's runs, studies and batches called from Python through PyO3. The Python layer
//! (`smfel/__init__.py`) gives them their signatures, docstrings and data frames; this crate
//! converts the arguments, runs the library and maps its errors to the package's exceptions.
//!
//! * A run without `out` is [`smfel::experiment::run_in_memory`]: nothing is written; its
//!   trajectory columns become numpy arrays that own the Rust vectors (no copy).
//! * A run with `out` is [`smfel::experiment::run`], what `smfel run` calls.
//! * Built-in controllers run with the GIL released; every [`SIGNAL_EVERY`] steps the loop
//!   takes the GIL for `check_signals`, so Ctrl-C stops the run (the library's stop flag) and
//!   raises `KeyboardInterrupt`.
//! * A controller written in Python ([`PyController`]) is stepped by the Rust loop with the GIL
//!   held; its arguments are four numpy arrays allocated once per run and overwritten in place.
//! * [`batch`] runs many configurations on rayon's threads with the GIL released.
//!
//! No Rust panic crosses into Python: PyO3 turns one into `PanicException`, and the batch
//! catches each run's panic as that run's error.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use numpy::{PyArray1, PyArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use rayon::prelude::*;

use smfel::control::{ControlInput, ControlOutput, Controller};
use smfel::experiment::{self, AnyController, PlantKind, RunError as LibRunError, RunOptions};
use smfel::sim::{Observer, Status, Step, WriteError};

create_exception!(
    _smfel,
    SmfelError,
    PyException,
    "Base class of the errors smfel raises."
);
create_exception!(
    _smfel,
    ConfigError,
    SmfelError,
    "A configuration that cannot be used: the message names the key (or the file)."
);
create_exception!(
    _smfel,
    ModelError,
    SmfelError,
    "An MJCF model that cannot be loaded or driven: the message names the file."
);
create_exception!(
    _smfel,
    RunError,
    SmfelError,
    "A run that could not start or finish."
);
create_exception!(
    _smfel,
    ControllerError,
    RunError,
    "A controller written in Python returned something unusable: the message names the step."
);
create_exception!(
    _smfel,
    OutputError,
    SmfelError,
    "The output folder could not be used or written: the message names the path."
);

/// Control steps between two `check_signals` calls (1 ms steps: 1 s of simulated time,
/// a few ms of wall time).
const SIGNAL_EVERY: u64 = 1000;

/// The Python exception of a library error.
fn run_error(e: LibRunError) -> PyErr {
    let msg = e.to_string();
    match e {
        LibRunError::Config(_) | LibRunError::Incompatible { .. } => ConfigError::new_err(msg),
        LibRunError::Model(_) => ModelError::new_err(msg),
        LibRunError::ControllerDof { .. } => ControllerError::new_err(msg),
        LibRunError::OutputDir(_) | LibRunError::Output { .. } | LibRunError::Plot(_) => {
            OutputError::new_err(msg)
        }
        _ => RunError::new_err(msg),
    }
}

/// A Python value as the TOML value of a `--set` (bool, int, float, str, list, dict).
fn toml_value(v: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if let Ok(b) = v.cast::<pyo3::types::PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if let Ok(i) = v.cast::<pyo3::types::PyInt>() {
        return i.extract::<i64>().map(toml::Value::Integer).map_err(|_| {
            ConfigError::new_err(format!("key `{key}`: the integer does not fit 64 bits"))
        });
    }
    if let Ok(f) = v.cast::<pyo3::types::PyFloat>() {
        return Ok(toml::Value::Float(f.value()));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(toml::Value::String(s.extract::<String>()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, item) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| ConfigError::new_err(format!("key `{key}`: keys must be str")))?;
            let value = toml_value(&item, &format!("{key}.{k}"))?;
            table.insert(k, value);
        }
        return Ok(toml::Value::Table(table));
    }
    if let Ok(list) = v.extract::<Vec<Bound<'_, PyAny>>>() {
        let items: PyResult<Vec<toml::Value>> =
            list.iter().map(|item| toml_value(item, key)).collect();
        return Ok(toml::Value::Array(items?));
    }
    // numpy scalars and other numbers.
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    Err(ConfigError::new_err(format!(
        "key `{key}`: a {} is not a config value (bool, int, float, str, list or dict)",
        v.get_type().name()?
    )))
}

/// `key=value` overrides from a dict: nested dicts become dotted keys (`{"nn": {"alpha": 25}}`
/// and `{"nn.alpha": 25}` are the same override).
fn push_sets(prefix: &str, d: &Bound<'_, PyDict>, sets: &mut Vec<String>) -> PyResult<()> {
    for (k, v) in d.iter() {
        let k: String = k
            .extract()
            .map_err(|_| ConfigError::new_err("config keys must be str"))?;
        let key = if prefix.is_empty() {
            k
        } else {
            format!("{prefix}.{k}")
        };
        match v.cast::<PyDict>() {
            Ok(inner) => push_sets(&key, inner, sets)?,
            Err(_) => sets.push(format!("{key}={}", toml_value(&v, &key)?)),
        }
    }
    Ok(())
}

/// The `--set` overrides of a dict (`None`: none).
#[pyfunction]
#[pyo3(signature = (overrides=None))]
fn sets_of(overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<String>> {
    let mut sets = Vec::new();
    if let Some(d) = overrides {
        push_sets("", d, &mut sets)?;
    }
    Ok(sets)
}

fn plant_kind(plant: &str) -> PyResult<PlantKind> {
    match plant {
        "mujoco" => Ok(PlantKind::Mujoco),
        "analytic" => Ok(PlantKind::Analytic),
        other => Err(ConfigError::new_err(format!(
            "plant `{other}`: expected \"mujoco\" or \"analytic\""
        ))),
    }
}

/// A run's options as `smfel run` layers them.
fn options(
    model: PathBuf,
    config: Option<PathBuf>,
    sets: &[String],
    out: Option<PathBuf>,
    force: bool,
    plots: bool,
    plant: &str,
) -> PyResult<RunOptions> {
    let mut opts = RunOptions::for_model(model, config.as_deref(), sets, out.unwrap_or_default())
        .map_err(|e| ConfigError::new_err(e.to_string()))?;
    opts.force = force;
    opts.plots = plots;
    opts.plant = plant_kind(plant)?;
    Ok(opts)
}

/// Every [`SIGNAL_EVERY`] steps, takes the GIL and runs Python's signal handlers; a handler
/// that raises (Ctrl-C: `KeyboardInterrupt`) raises the run's stop flag and keeps the error.
struct SignalCheck<'s> {
    stop: &'s AtomicBool,
    steps: u64,
    raised: Option<PyErr>,
}

impl Observer for SignalCheck<'_> {
    fn observe(&mut self, _step: &Step<'_>) -> Result<(), WriteError> {
        self.steps += 1;
        if self.steps.is_multiple_of(SIGNAL_EVERY) && self.raised.is_none() {
            if let Err(e) = Python::attach(|py| py.check_signals()) {
                self.raised = Some(e);
                self.stop.store(true, Ordering::SeqCst);
            }
        }
        Ok(())
    }
}

/// A controller written in Python: `obj.control(t, q, dq, q_des, dq_des) -> tau`, called every
/// control step with the GIL held. The four arrays are allocated once and overwritten in
/// place each step (a controller that keeps one must copy it). The first error (an
/// exception, a torque of the wrong shape, a non-finite torque) raises the run's stop flag and
/// is kept for the caller; the step's torque is then zero and the run ends at the next step.
struct PyController {
    obj: Py<PyAny>,
    method: Py<PyString>,
    dof: usize,
    arrays: [Py<PyArray1<f64>>; 4],
    error: Arc<Mutex<Option<PyErr>>>,
    stop: Arc<AtomicBool>,
    steps: u64,
}

impl PyController {
    fn step(&mut self, py: Python<'_>, input: &ControlInput, tau: &mut [f64]) -> PyResult<()> {
        let k = self.steps;
        self.steps += 1;
        if k.is_multiple_of(SIGNAL_EVERY) {
            py.check_signals()?;
        }
        let sources = [&input.q, &input.dq, &input.q_des, &input.dq_des];
        for (array, source) in self.arrays.iter().zip(sources) {
            let array = array.bind(py);
            let mut rw = array.readwrite();
            rw.as_slice_mut()
                .map_err(|e| RunError::new_err(e.to_string()))?
                .copy_from_slice(source.as_slice());
        }
        let [q, dq, q_des, dq_des] = &self.arrays;
        let args = PyTuple::new(
            py,
            [
                input.t_s.into_pyobject(py)?.into_any(),
                q.bind(py).clone().into_any(),
                dq.bind(py).clone().into_any(),
                q_des.bind(py).clone().into_any(),
                dq_des.bind(py).clone().into_any(),
            ],
        )?;
        let returned = self.obj.bind(py).call_method1(self.method.bind(py), args)?;
        let at = || {
            format!(
                "controller.control at control step {k} (t = {} s)",
                input.t_s
            )
        };
        if let Ok(array) = returned.cast::<PyArray1<f64>>() {
            let ro = array.readonly();
            let values = ro.as_slice().map_err(|e| {
                ControllerError::new_err(format!("{}: the torque array: {e}", at()))
            })?;
            if values.len() != self.dof {
                return Err(ControllerError::new_err(format!(
                    "{}: returned {} torques, the arm has {} joints",
                    at(),
                    values.len(),
                    self.dof
                )));
            }
            tau.copy_from_slice(values);
        } else {
            // Any array-like: through numpy, once per step (slower than a float64 array).
            let np = py.import("numpy")?;
            let array = np
                .call_method1("asarray", (returned, "float64"))
                .map_err(|e| {
                    ControllerError::new_err(format!("{}: not a torque vector: {e}", at()))
                })?;
            let shape: Vec<usize> = array.getattr("shape")?.extract()?;
            if shape != [self.dof] {
                return Err(ControllerError::new_err(format!(
                    "{}: returned shape {shape:?}, expected [{}] (one torque per joint)",
                    at(),
                    self.dof
                )));
            }
            let values: Vec<f64> = array.extract()?;
            tau.copy_from_slice(&values);
        }
        if let Some(j) = tau.iter().position(|v| !v.is_finite()) {
            return Err(ControllerError::new_err(format!(
                "{}: torque of joint {} is {}",
                at(),
                j + 1,
                tau[j]
            )));
        }
        Ok(())
    }
}

impl Controller for PyController {
    fn name(&self) -> &'static str {
        "python"
    }
    fn dof(&self) -> usize {
        self.dof
    }
    fn update(&mut self, input: &ControlInput, out: &mut ControlOutput) {
        let tau = out.tau.as_mut_slice();
        let failed = match self.error.lock() {
            Ok(e) => e.is_some(),
            Err(_) => true,
        };
        if failed {
            tau.fill(0.0);
            return;
        }
        let result = Python::attach(|py| self.step(py, input, tau));
        if let Err(e) = result {
            tau.fill(0.0);
            if let Ok(mut slot) = self.error.lock() {
                *slot = Some(e);
            }
            self.stop.store(true, Ordering::SeqCst);
        }
    }
}

/// What a run hands to the Python layer: `(summary_json, trajectory, out_dir)`, the
/// trajectory as `(names, arrays, phase)` or `None`.
type RunResult<'py> = (String, Option<Bound<'py, PyTuple>>, Option<String>);

/// Runs one experiment (see `smfel.run`).
#[pyfunction]
#[pyo3(signature = (model, config=None, sets=Vec::new(), out=None, force=false, plots=true, plant="mujoco", controller=None))]
#[allow(clippy::too_many_arguments)]
fn run<'py>(
    py: Python<'py>,
    model: PathBuf,
    config: Option<PathBuf>,
    sets: Vec<String>,
    out: Option<PathBuf>,
    force: bool,
    plots: bool,
    plant: &str,
    controller: Option<Py<PyAny>>,
) -> PyResult<RunResult<'py>> {
    let in_memory = out.is_none();
    let opts = options(model, config, &sets, out, force, plots, plant)?;
    let stop = Arc::new(AtomicBool::new(false));
    let (summary, network_json, trajectory, raised) = match controller {
        Some(obj) => {
            let dof = smfel::study::budget::model_dof(&opts.model);
            let error = Arc::new(Mutex::new(None));
            let arrays = [0, 1, 2, 3].map(|_| PyArray1::<f64>::zeros(py, dof, false).unbind());
            let c = PyController {
                obj,
                method: PyString::intern(py, "control").unbind(),
                dof,
                arrays,
                error: Arc::clone(&error),
                stop: Arc::clone(&stop),
                steps: 0,
            };
            let any = AnyController::custom(c);
            let (report, trajectory) = if in_memory {
                let m = experiment::run_in_memory(&opts, Some(any), &stop, &mut ())
                    .map_err(run_error)?;
                (m.report, m.trajectory)
            } else {
                let r = experiment::run_controller_with(&opts, any, &stop, &mut ())
                    .map_err(run_error)?;
                (r, None)
            };
            let raised = error.lock().ok().and_then(|mut e| e.take());
            (
                report.summary.status.clone(),
                report.summary_json(),
                trajectory,
                raised,
            )
        }
        None => py
            .detach(|| {
                let mut signals = SignalCheck {
                    stop: &stop,
                    steps: 0,
                    raised: None,
                };
                let result = if in_memory {
                    experiment::run_in_memory(&opts, None, &stop, &mut signals)
                        .map(|m| (m.report, m.trajectory))
                } else {
                    experiment::run(&opts, &stop, &mut signals).map(|r| (r, None))
                };
                result.map(|(report, trajectory)| {
                    (
                        report.summary.status.clone(),
                        report.summary_json(),
                        trajectory,
                        signals.raised,
                    )
                })
            })
            .map_err(run_error)?,
    };
    if let Some(e) = raised {
        return Err(e);
    }
    if matches!(summary, Status::Interrupted { .. }) {
        return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(
            "the run was interrupted",
        ));
    }
    let json = network_json.map_err(|e| RunError::new_err(e.to_string()))?;
    let trajectory = match trajectory {
        Some(t) => {
            let arrays = PyList::empty(py);
            for column in t.values {
                arrays.append(PyArray1::from_vec(py, column))?;
            }
            let phase = t
                .phase
                .map(|p| PyArray1::from_vec(py, p.into_iter().map(|v| v as i64).collect()));
            Some(PyTuple::new(
                py,
                [
                    t.names.into_pyobject(py)?.into_any(),
                    arrays.into_any(),
                    phase.into_pyobject(py)?.into_any(),
                ],
            )?)
        }
        None => None,
    };
    let out_dir = (!in_memory).then(|| opts.out_dir.display().to_string());
    Ok((json, trajectory, out_dir))
}

/// One run of a batch: `(model, config, sets, plant)`.
type BatchRun = (PathBuf, Option<PathBuf>, Vec<String>, String);

/// Runs `work` on a thread of its own with the GIL released while the calling thread watches
/// for Ctrl-C (every 20 ms): a signal handler that raises sets `stop` (the library's stop flag,
/// which the work sees) and its error is returned beside the work's result.
fn detached<T: Send>(
    py: Python<'_>,
    stop: &AtomicBool,
    work: impl FnOnce() -> T + Send,
) -> (T, Option<PyErr>) {
    py.detach(|| {
        std::thread::scope(|scope| {
            let worker = scope.spawn(work);
            let mut raised = None;
            while !worker.is_finished() {
                std::thread::sleep(std::time::Duration::from_millis(20));
                if raised.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        raised = Some(e);
                        stop.store(true, Ordering::SeqCst);
                    }
                }
            }
            let result = worker
                .join()
                .unwrap_or_else(|p| std::panic::resume_unwind(p));
            (result, raised)
        })
    })
}

/// One run of a batch as it ended: its summary's JSON, or its error's kind and message.
type BatchResult = (Option<String>, Option<(String, String)>);

/// Runs many experiments in memory on rayon's threads with the GIL released (see
/// `smfel.batch`); one `(summary_json, None)` or `(None, (kind, message))` per run, in order.
/// Ctrl-C stops the runs that are going and skips the rest; it raises `KeyboardInterrupt`.
#[pyfunction]
#[pyo3(signature = (runs, threads=None))]
fn batch(
    py: Python<'_>,
    runs: Vec<BatchRun>,
    threads: Option<usize>,
) -> PyResult<Vec<BatchResult>> {
    let mut prepared = Vec::with_capacity(runs.len());
    for (i, (model, config, sets, plant)) in runs.into_iter().enumerate() {
        let mut opts = options(model, config, &sets, None, false, false, &plant).map_err(|e| {
            Python::attach(|py| {
                let value = e.value(py);
                PyErr::from_type(value.get_type(), format!("run {i}: {value}"))
            })
        })?;
        // The trajectory of a batch's runs is not returned.
        opts.config.log.trajectory = smfel::log::TrajectoryFormat::None;
        prepared.push(opts);
    }
    let stop = AtomicBool::new(false);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| RunError::new_err(e.to_string()))?;
    let (results, raised) = detached(py, &stop, || {
        pool.install(|| {
            prepared
                .par_iter()
                .map(|opts| {
                    let ran = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        experiment::run_in_memory(opts, None, &stop, &mut ())
                    }));
                    match ran {
                        Ok(Ok(m)) => match m.report.summary_json() {
                            Ok(json) => (Some(json), None),
                            Err(e) => (None, Some(("RunError".into(), e.to_string()))),
                        },
                        Ok(Err(e)) => {
                            let kind = match &e {
                                LibRunError::Config(_) | LibRunError::Incompatible { .. } => {
                                    "ConfigError"
                                }
                                LibRunError::Model(_) => "ModelError",
                                _ => "RunError",
                            };
                            (None, Some((kind.into(), e.to_string())))
                        }
                        Err(p) => (
                            None,
                            Some((
                                "RunError".into(),
                                format!("panicked: {}", smfel::study::engine::panic_message(&*p)),
                            )),
                        ),
                    }
                })
                .collect::<Vec<_>>()
        })
    });
    if let Some(e) = raised {
        return Err(e);
    }
    Ok(results)
}

/// An error of a study as the package's exception: usage and config errors are
/// `ConfigError`, a model `ModelError`, a folder `OutputError`.
fn study_error(kind: &str, message: String) -> PyErr {
    match kind {
        "model" => ModelError::new_err(message),
        "output" => OutputError::new_err(message),
        "run" => RunError::new_err(message),
        _ => ConfigError::new_err(message),
    }
}

fn sweep_error(e: smfel::study::SweepError) -> PyErr {
    use smfel::study::SweepError;
    let kind = match &e {
        SweepError::Output(_) | SweepError::OutputDir(_) => "output",
        SweepError::Interrupted => "run",
        _ => "config",
    };
    study_error(kind, e.to_string())
}

/// Runs a sweep into `out` (see `smfel.sweep`); returns the path of its `sweep.csv`.
#[pyfunction]
#[pyo3(signature = (model, config, sets, axes, out, force=false, plots=false, plant="mujoco"))]
#[allow(clippy::too_many_arguments)]
fn sweep(
    py: Python<'_>,
    model: PathBuf,
    config: Option<PathBuf>,
    sets: Vec<String>,
    axes: Vec<(String, Vec<String>)>,
    out: PathBuf,
    force: bool,
    plots: bool,
    plant: &str,
) -> PyResult<String> {
    let opts = smfel::study::SweepOptions {
        model,
        config,
        sets,
        axes: axes
            .into_iter()
            .map(|(param, values)| smfel::study::SweepAxis { param, values })
            .collect(),
        out_dir: out,
        force,
        plant: plant_kind(plant)?,
        plots,
        random: None,
        shard: None,
    };
    let stop = AtomicBool::new(false);
    let (report, raised) = detached(py, &stop, || smfel::study::sweep(&opts, &stop));
    if let Some(e) = raised {
        return Err(e);
    }
    let report = report.map_err(sweep_error)?;
    Ok(report.csv.display().to_string())
}

/// Runs a compare study into `out` (see `smfel.compare`); returns the paths of its
/// `compare.csv` and `compare_summary.csv`.
#[pyfunction]
#[pyo3(signature = (model, config, sets, out, controllers=None, scenarios=None, seeds=None, force=false, plant="mujoco", threshold_rad=smfel::study::compare::DEFAULT_THRESHOLD_RAD, settle_band_rad=smfel::study::compare::DEFAULT_SETTLE_BAND_RAD))]
#[allow(clippy::too_many_arguments)]
fn compare(
    py: Python<'_>,
    model: PathBuf,
    config: Option<PathBuf>,
    sets: Vec<String>,
    out: PathBuf,
    controllers: Option<Vec<String>>,
    scenarios: Option<Vec<String>>,
    seeds: Option<String>,
    force: bool,
    plant: &str,
    threshold_rad: f64,
    settle_band_rad: f64,
) -> PyResult<(String, String)> {
    use smfel::study::compare as cmp;
    let (loaded, _) = smfel::config::Config::load_for_model(&model, config.as_deref(), &sets)
        .map_err(|e| ConfigError::new_err(e.to_string()))?;
    let cmp_err = |e: cmp::CompareError| {
        let kind = match &e {
            cmp::CompareError::OutputDir(_) | cmp::CompareError::Output(_) => "output",
            cmp::CompareError::Interrupted => "run",
            cmp::CompareError::Run(smfel::experiment::RunError::Model(_)) => "model",
            _ => "config",
        };
        study_error(kind, e.to_string())
    };
    let mut study = cmp::default_study(&model, &loaded).map_err(cmp_err)?;
    if let Some(names) = controllers {
        let mut kinds = Vec::new();
        for name in names {
            let kind = toml::Value::String(name.clone())
                .try_into::<smfel::config::ControllerKind>()
                .map_err(|_| {
                    ConfigError::new_err(format!(
                        "controllers: unknown controller `{name}`; the controllers are {}",
                        cmp::controllers()
                            .iter()
                            .map(|k| k.name())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ))
                })?;
            kinds.push(kind);
        }
        study.controllers = kinds;
    }
    if let Some(names) = scenarios {
        study.scenarios = cmp::scenarios_by_name(&model, &loaded, &names).map_err(cmp_err)?;
    }
    if let Some(spec) = seeds {
        study.seeds = smfel::study::seed_values(&spec)
            .map_err(sweep_error)?
            .iter()
            .filter_map(|s| s.parse().ok())
            .collect();
    }
    let opts = cmp::CompareOptions {
        model,
        config,
        sets,
        study,
        out_dir: out,
        force,
        plant: plant_kind(plant)?,
        cell_plots: false,
        threshold_rad,
        settle_band_rad,
    };
    let stop = AtomicBool::new(false);
    let (report, raised) = detached(py, &stop, || cmp::compare(&opts, &stop, &|| {}));
    if let Some(e) = raised {
        return Err(e);
    }
    let report = report.map_err(cmp_err)?;
    let dir = report.out_dir;
    Ok((
        dir.join(cmp::COMPARE_CSV).display().to_string(),
        dir.join(cmp::SUMMARY_CSV).display().to_string(),
    ))
}

/// The analytic model against the engine at random states (see `smfel.check`): the report
/// as JSON (its rows with their verdicts).
#[pyfunction]
#[pyo3(signature = (model, states=smfel::check::CheckParams::default().states, seed=smfel::check::CheckParams::default().seed))]
fn check(py: Python<'_>, model: PathBuf, states: usize, seed: u64) -> PyResult<String> {
    let params = smfel::check::CheckParams {
        states,
        seed,
        ..smfel::check::CheckParams::default()
    };
    let report = py.detach(|| {
        let m = smfel::mujoco::Model::from_xml(&model)
            .map_err(|e| study_error("model", e.to_string()))?;
        smfel::check::cross_check(std::sync::Arc::new(m), &params)
            .map_err(|e| study_error("model", e.to_string()))
    })?;
    let rows: Vec<serde_json::Value> = report
        .rows
        .iter()
        .map(|r| {
            let mut v = serde_json::to_value(r).unwrap_or_default();
            v["verdict"] = serde_json::to_value(r.verdict()).unwrap_or_default();
            v
        })
        .collect();
    let value = serde_json::json!({
        "rows": rows,
        "notes": report.notes,
        "pass": report.pass(),
        "states": report.states,
        "seed": report.seed,
        "joints": report.joint_names,
    });
    Ok(value.to_string())
}

/// The compiled core of `smfel`.
#[pymodule]
fn _smfel(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("SmfelError", py.get_type::<SmfelError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    m.add("ControllerError", py.get_type::<ControllerError>())?;
    m.add("OutputError", py.get_type::<OutputError>())?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(batch, m)?)?;
    m.add_function(wrap_pyfunction!(sets_of, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add(
        "MUJOCO_VERSION",
        smfel::mujoco::version_text(smfel::mujoco::version()),
    )?;
    Ok(())
}
