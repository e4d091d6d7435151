//! `geonav.train`: the serial TD3 trainer of `geonav train` (a teacher of one region, its
//! validation evaluations on `train.eval_every`'s schedule and the best policy kept), run in
//! this process with the GIL released.
//!
//! The training runs on the calling thread with the GIL released; the thread's
//! floating-point mode (denormals flushed, `train.flush_denormals`) is set for the training
//! and restored after it, so it never leaks into the caller's Python code (the callback runs
//! inside the training, with the training's mode). At every evaluation the loop takes the GIL to call
//! `callback(env_steps, metrics)`; a callback that returns `False` stops the run after a
//! checkpoint of that step, and one that raises stops it the same way, then the exception
//! reaches the caller. At every `progress.csv` row it takes the GIL to let Python handle
//! signals: a Ctrl-C (`KeyboardInterrupt`) stops the run the same way.

use std::path::{Path, PathBuf};

use geonav_common::World;
use geonav_common::config::{Config, override_arg};
use geonav_learner::evaluation::{BEST_POLICY_FILE, Evaluation};
use geonav_learner::teacher::{default_run_dir, train_teacher};
use geonav_learner::train::{TrainOptions, TrainSummary};
use geonav_learner::watch::{Next, TrainWatch};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};
use serde::Serialize;

use crate::settings::{ConfigArg, chain, load_config_then};

/// What `geonav.train` returns (as JSON; `geonav.TrainResult` in Python).
#[derive(Serialize)]
struct TrainOutcome {
    run_dir: PathBuf,
    /// `best.safetensors` when an evaluation kept one.
    best_policy: Option<PathBuf>,
    /// Seconds the training loop spent in Python: taking the GIL, the callback, the signal
    /// checks (all the Python path adds to the loop; the rest is `geonav train`'s code).
    python_s: f64,
    summary: TrainSummary,
}

/// Calls the Python callback at every evaluation and lets Python handle signals at every
/// log row; the first Python error stops the run and is kept for the caller.
struct PythonWatch {
    callback: Option<Py<PyAny>>,
    error: Option<PyErr>,
    /// Time spent in [`Python::attach`] so far, GIL acquisition included.
    in_python: std::time::Duration,
}

/// Runs `f` holding the GIL, and adds the time it took (waiting for the GIL included) to
/// `clock`.
fn timed_attach<T>(clock: &mut std::time::Duration, f: impl for<'py> FnOnce(Python<'py>) -> T) -> T {
    let t = std::time::Instant::now();
    let out = Python::attach(f);
    *clock += t.elapsed();
    out
}

impl PythonWatch {
    fn stop_with(&mut self, e: PyErr) -> Next {
        self.error = Some(e);
        Next::Stop
    }
}

impl TrainWatch for PythonWatch {
    fn evaluated(&mut self, e: &Evaluation) -> Next {
        let Some(callback) = &self.callback else { return Next::Continue };
        let answer = timed_attach(&mut self.in_python, |py| -> PyResult<bool> {
            let metrics = PyDict::new(py);
            metrics.set_item("eval/sr", e.sr_permille)?;
            metrics.set_item("eval/spl", e.spl_permille)?;
            let r = callback.call1(py, (e.env_steps, metrics))?;
            let r = r.bind(py);
            // Only False stops; None (no return) and anything else go on.
            Ok(!r.is_instance_of::<PyBool>() || r.extract::<bool>()?)
        });
        match answer {
            Ok(true) => Next::Continue,
            Ok(false) => Next::Stop,
            Err(err) => self.stop_with(err),
        }
    }

    fn logged(&mut self, _env_steps: u64) -> Next {
        match timed_attach(&mut self.in_python, |py| py.check_signals()) {
            Ok(()) => Next::Continue,
            Err(err) => self.stop_with(err),
        }
    }
}

/// Sets `RAYON_NUM_THREADS` from `train.threads` through Python's `os.environ` (as a user
/// would) unless it is set already; Candle's thread pool reads it when it first starts, so
/// the first training in a process fixes the compute threads.
fn set_compute_threads(py: Python<'_>, threads: usize) -> PyResult<()> {
    if threads == 0 {
        return Ok(());
    }
    let environ = py.import("os")?.getattr("environ")?;
    environ.call_method1("setdefault", ("RAYON_NUM_THREADS", threads.to_string()))?;
    Ok(())
}

/// The world, the teacher's env, the evaluator and the loop, with denormals flushed as
/// `train.flush_denormals` says and the thread's mode restored after.
fn run_training(config: &Config, region: &str, out_dir: &Path, resume: bool, watch: &mut PythonWatch) -> Result<TrainSummary, String> {
    let callers_mode = geonav_common::runtime::denormals_flushed();
    geonav_common::runtime::set_flush_denormals(config.train.flush_denormals);
    let result = train_in_this_thread(config, region, out_dir, resume, watch);
    geonav_common::runtime::set_flush_denormals(callers_mode);
    result
}

fn train_in_this_thread(
    config: &Config,
    region: &str,
    out_dir: &Path,
    resume: bool,
    watch: &mut PythonWatch,
) -> Result<TrainSummary, String> {
    let world = World::new(config.clone()).map_err(|e| chain(&e))?;
    let opts = TrainOptions { out_dir: out_dir.to_path_buf(), resume, progress: false };
    train_teacher(&config.teacher(None), &world, region, &opts, watch).map_err(|e| chain(&e))
}

/// Trains a TD3 teacher of `region` as `geonav train` does (without its final evaluation
/// on the region's suite); returns [`TrainOutcome`] as JSON text.
#[pyfunction]
#[pyo3(signature = (region, steps=None, seed=None, config=None, overrides=None, out=None, callback=None, resume=false))]
#[allow(clippy::too_many_arguments)]
pub fn train(
    py: Python<'_>,
    region: &str,
    steps: Option<u64>,
    seed: Option<u64>,
    config: Option<ConfigArg>,
    overrides: Option<&Bound<'_, PyDict>>,
    out: Option<PathBuf>,
    callback: Option<Py<PyAny>>,
    resume: bool,
) -> PyResult<String> {
    let mut last = Vec::new();
    if let Some(s) = steps {
        last.push(override_arg("train.total_timesteps", &s));
    }
    if let Some(s) = seed {
        last.push(override_arg("train.seed", &s));
    }
    let config = load_config_then(config, overrides, last)?;
    set_compute_threads(py, config.train.threads)?;
    geonav_common::runtime::tune_malloc();
    let out_dir = out.unwrap_or_else(|| default_run_dir(&config.teacher(None), region));
    let mut watch = PythonWatch { callback, error: None, in_python: std::time::Duration::ZERO };
    let result = py.detach(|| run_training(&config, region, &out_dir, resume, &mut watch));
    if let Some(e) = watch.error {
        return Err(e);
    }
    let summary = result.map_err(pyo3::exceptions::PyValueError::new_err)?;
    let best = out_dir.join(BEST_POLICY_FILE);
    let python_s = watch.in_python.as_secs_f64();
    let outcome = TrainOutcome { best_policy: summary.best.is_some().then_some(best), run_dir: out_dir, python_s, summary };
    serde_json::to_string(&outcome).map_err(|e| PyRuntimeError::new_err(format!("the training outcome: {e}")))
}
