//! `gdamp._gdamp`: the Python door to the gdamp crates. A thin layer: it opens logs through
//! gdamp-record and gdamp-analyze, analyses with the function `gdamp analyze` calls, parses
//! scenes with the engine's own parser and runs through `gdamp_run::record` and
//! `gdamp_run::sweep::run`, as `gdamp run` and `gdamp sweep` do. Columns cross as numpy arrays
//! that own the Rust vectors; the `gdamp` Python package makes polars frames of them.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use numpy::{IntoPyArray, PyArrayMethods};
use pyo3::exceptions::{PyException, PyIndexError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use gdamp_analyze::load::read_all;
use gdamp_analyze::study::ResultColumn;
use gdamp_record::{topic, EnergySample, LogReader, ParticleFrame, PeriodSummary, WallSample};
use gdamp_run::estimate::{explain_failure, preflight, preflight_sweep, TimeLimit};
use gdamp_run::plan::{self as vary, Plan, VaryGroup};
use gdamp_run::recorder::period_message;
use gdamp_run::sweep::unfinished;
use gdamp_run::sweep::{Point, SweepWatch};
use gdamp_run::{record, Local, RunResult, SweepDir, Watch};
use gdamp_sim::Simulation;

pyo3::create_exception!(
    _gdamp,
    LogError,
    PyException,
    "A log that cannot be read or analysed; the message is the one `gdamp analyze` prints."
);
pyo3::create_exception!(
    _gdamp,
    SceneError,
    PyValueError,
    "A scene file or override the engine refuses; the message names the key."
);
pyo3::create_exception!(
    _gdamp,
    RunError,
    PyException,
    "A run or sweep that could not start or whose log could not be written."
);

fn log_error(e: impl std::fmt::Display) -> PyErr {
    LogError::new_err(e.to_string())
}

/// One column for Python: its name (with its unit) and the array that owns the values.
type Columns = Vec<(String, Py<PyAny>)>;

/// Column values gathered with the GIL released, turned into numpy arrays afterwards.
enum Column {
    F64(Vec<f64>),
    F32(Vec<f32>),
    U64(Vec<u64>),
    U32(Vec<u32>),
    /// Row-major rows of a fixed width: an array column (one value per wall, say).
    F64Rows(Vec<f64>, usize),
    U32Rows(Vec<u32>, usize),
}

fn to_python(py: Python<'_>, columns: Vec<(String, Column)>) -> PyResult<Columns> {
    columns
        .into_iter()
        .map(|(name, c)| {
            let array: Py<PyAny> = match c {
                Column::F64(v) => v.into_pyarray(py).into_any().unbind(),
                Column::F32(v) => v.into_pyarray(py).into_any().unbind(),
                Column::U64(v) => v.into_pyarray(py).into_any().unbind(),
                Column::U32(v) => v.into_pyarray(py).into_any().unbind(),
                Column::F64Rows(v, w) => {
                    let rows = v.len() / w.max(1);
                    v.into_pyarray(py).reshape([rows, w])?.into_any().unbind()
                }
                Column::U32Rows(v, w) => {
                    let rows = v.len() / w.max(1);
                    v.into_pyarray(py).reshape([rows, w])?.into_any().unbind()
                }
            };
            Ok((name, array))
        })
        .collect()
}

/// The /period columns: the same names for a log's periods and a run's.
fn period_columns(rows: &[PeriodSummary]) -> Vec<(String, Column)> {
    let f = |g: fn(&PeriodSummary) -> f64| Column::F64(rows.iter().map(g).collect());
    let u = |g: fn(&PeriodSummary) -> u64| Column::U64(rows.iter().map(g).collect());
    vec![
        (
            "index".into(),
            Column::U32(rows.iter().map(|p| p.index).collect()),
        ),
        ("t_start_s".into(), f(|p| p.t_start)),
        ("t_end_s".into(), f(|p| p.t_end)),
        ("step_start".into(), u(|p| p.step_start)),
        ("step_end".into(), u(|p| p.step_end)),
        ("work_J".into(), f(|p| p.work)),
        ("e_max_J".into(), f(|p| p.e_max)),
        ("efficiency".into(), f(|p| p.efficiency)),
    ]
}

/// `values` padded or cut to `width` (NaN where a sample lacks a value), counting misfits.
fn fixed<T: Copy>(out: &mut Vec<T>, values: &[T], width: usize, fill: T, misfits: &mut usize) {
    if values.len() != width {
        *misfits += 1;
    }
    out.extend((0..width).map(|i| values.get(i).copied().unwrap_or(fill)));
}

/// An open log: its reader, what was run (as `gdamp analyze` reads it) and the warnings so far.
#[pyclass(module = "gdamp._gdamp", frozen)]
struct Log {
    reader: LogReader,
    params: gdamp_analyze::RunParams,
    warnings: Vec<String>,
}

#[pymethods]
impl Log {
    #[new]
    fn new(py: Python<'_>, path: PathBuf) -> PyResult<Log> {
        let opened = py
            .detach(|| gdamp_analyze::load::open(&path))
            .map_err(log_error)?;
        Ok(Log {
            reader: opened.log,
            params: opened.params,
            warnings: opened.warnings,
        })
    }

    #[getter]
    fn path(&self) -> PathBuf {
        self.reader.path().to_path_buf()
    }

    /// What was run, as `gdamp analyze` reads it from the metadata (JSON text).
    fn run_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.params).map_err(log_error)
    }

    /// The scene as the run resolved it (TOML text).
    #[getter]
    fn scene_toml(&self) -> String {
        self.params.scene_toml.clone()
    }

    /// Every metadata record of the log as it is stored: name -> {key: text}.
    fn metadata_records<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for (name, entries) in self.reader.metadata_records() {
            list.append((name, entries.clone()))?;
        }
        Ok(list)
    }

    #[getter]
    fn complete(&self) -> bool {
        self.reader.is_complete()
    }

    /// What opening found (a log cut short); the channels' own warnings come with them.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    /// Messages on a topic, as `gdamp info` counts them.
    fn message_count(&self, topic: &str) -> u64 {
        self.reader.message_count(topic)
    }

    /// /wall: (columns, warnings). Vectors as x, y, z columns; per-wall values as array
    /// columns indexed by wall id.
    fn wall(&self, py: Python<'_>) -> PyResult<(Columns, Vec<String>)> {
        let n_walls = self.params.walls.len();
        let (columns, warnings) = py.detach(|| {
            let count = self.reader.message_count(topic::WALL) as usize;
            let mut warnings = Vec::new();
            let (mut time, mut step, mut pos, mut vel, mut work, mut contacts) = (
                Vec::with_capacity(count),
                Vec::with_capacity(count),
                Vec::with_capacity(count),
                Vec::with_capacity(count),
                Vec::with_capacity(count),
                Vec::with_capacity(count),
            );
            let mut force: [Vec<f64>; 3] = Default::default();
            let mut impulse: [Vec<f64>; 3] = Default::default();
            for v in force.iter_mut().chain(impulse.iter_mut()) {
                v.reserve(count);
            }
            let mut wall_force = Vec::with_capacity(count * 3 * n_walls);
            let mut wall_work = Vec::with_capacity(count * n_walls);
            let mut wall_impulse = Vec::with_capacity(count * 3 * n_walls);
            let mut wall_contacts = Vec::with_capacity(count * n_walls);
            let mut misfits = 0usize;
            read_all(
                self.reader.wall(..),
                &mut warnings,
                |w: WallSample| {
                    time.push(w.time);
                    step.push(w.step);
                    pos.push(w.position);
                    vel.push(w.velocity);
                    work.push(w.work);
                    contacts.push(w.contacts);
                    for d in 0..3 {
                        force[d].push(w.force.get(d).copied().unwrap_or(f64::NAN));
                        impulse[d].push(w.impulse.get(d).copied().unwrap_or(f64::NAN));
                    }
                    let mut m = 0;
                    fixed(&mut wall_force, &w.wall_force, 3 * n_walls, f64::NAN, &mut m);
                    fixed(&mut wall_work, &w.wall_work, n_walls, f64::NAN, &mut m);
                    fixed(&mut wall_impulse, &w.wall_impulse, 3 * n_walls, f64::NAN, &mut m);
                    fixed(&mut wall_contacts, &w.wall_contacts, n_walls, 0, &mut m);
                    misfits += (m > 0) as usize;
                },
            );
            if misfits > 0 {
                warnings.push(format!(
                    "/wall: {misfits} samples lack per-wall values for the log's {n_walls} walls (NaN there)"
                ));
            }
            let [fx, fy, fz] = force;
            let [jx, jy, jz] = impulse;
            let columns = vec![
                ("time_s".to_string(), Column::F64(time)),
                ("step".into(), Column::U64(step)),
                ("position_m".into(), Column::F64(pos)),
                ("velocity_m_per_s".into(), Column::F64(vel)),
                ("force_x_N".into(), Column::F64(fx)),
                ("force_y_N".into(), Column::F64(fy)),
                ("force_z_N".into(), Column::F64(fz)),
                ("work_J".into(), Column::F64(work)),
                ("impulse_x_N_s".into(), Column::F64(jx)),
                ("impulse_y_N_s".into(), Column::F64(jy)),
                ("impulse_z_N_s".into(), Column::F64(jz)),
                ("contacts".into(), Column::U32(contacts)),
                ("wall_force_N".into(), Column::F64Rows(wall_force, 3 * n_walls)),
                ("wall_work_J".into(), Column::F64Rows(wall_work, n_walls)),
                ("wall_impulse_N_s".into(), Column::F64Rows(wall_impulse, 3 * n_walls)),
                ("wall_contacts".into(), Column::U32Rows(wall_contacts, n_walls)),
            ];
            (columns, warnings)
        });
        Ok((to_python(py, columns)?, warnings))
    }

    /// /energy: (columns, warnings).
    fn energy(&self, py: Python<'_>) -> PyResult<(Columns, Vec<String>)> {
        let (columns, warnings) = py.detach(|| {
            let mut warnings = Vec::new();
            let mut time = Vec::new();
            let mut step = Vec::new();
            let mut f: [Vec<f64>; 11] = Default::default();
            let mut c: [Vec<u32>; 2] = Default::default();
            read_all(self.reader.energy(..), &mut warnings, |e: EnergySample| {
                time.push(e.time);
                step.push(e.step);
                let values = [
                    e.kinetic_translational,
                    e.kinetic_rotational,
                    e.elastic_normal,
                    e.elastic_tangential,
                    e.potential_gravity,
                    e.dissipated_normal,
                    e.dissipated_tangential,
                    e.dissipated_sliding,
                    e.wall_work,
                    e.initial_energy,
                    e.max_overlap,
                ];
                for (col, v) in f.iter_mut().zip(values) {
                    col.push(v);
                }
                c[0].push(e.contacts);
                c[1].push(e.wall_contacts);
            });
            let names = [
                "kinetic_translational_J",
                "kinetic_rotational_J",
                "elastic_normal_J",
                "elastic_tangential_J",
                "potential_gravity_J",
                "dissipated_normal_J",
                "dissipated_tangential_J",
                "dissipated_sliding_J",
                "wall_work_J",
                "initial_energy_J",
                "max_overlap_m",
            ];
            let mut columns = vec![
                ("time_s".to_string(), Column::F64(time)),
                ("step".into(), Column::U64(step)),
            ];
            columns.extend(
                names
                    .iter()
                    .zip(f)
                    .map(|(n, v)| (n.to_string(), Column::F64(v))),
            );
            let [contacts, wall_contacts] = c;
            columns.push(("contacts".into(), Column::U32(contacts)));
            columns.push(("wall_contacts".into(), Column::U32(wall_contacts)));
            (columns, warnings)
        });
        Ok((to_python(py, columns)?, warnings))
    }

    /// /period, the engine's own summary of every period: (columns, warnings).
    fn periods(&self, py: Python<'_>) -> PyResult<(Columns, Vec<String>)> {
        let (columns, warnings) = py.detach(|| {
            let mut warnings = Vec::new();
            let mut rows = Vec::new();
            read_all(self.reader.periods(), &mut warnings, |p: PeriodSummary| {
                rows.push(p)
            });
            let columns = period_columns(&rows);
            (columns, warnings)
        });
        Ok((to_python(py, columns)?, warnings))
    }

    /// Frame `index` of /particles (negative: from the end): (columns, {time_s, step, ...}).
    fn particles<'py>(
        &self,
        py: Python<'py>,
        index: i64,
    ) -> PyResult<(Columns, Bound<'py, PyDict>)> {
        let count = self.reader.message_count(topic::PARTICLES) as i64;
        let k = if index < 0 { count + index } else { index };
        if k < 0 || k >= count {
            return Err(PyIndexError::new_err(format!(
                "frame {index} is not in {}: it holds {count} /particles frames",
                self.reader.path().display()
            )));
        }
        let frame: Result<ParticleFrame, String> = py.detach(|| {
            let found = if k == count - 1 {
                self.reader
                    .last::<ParticleFrame>()
                    .map_err(|e| e.to_string())?
            } else {
                self.reader
                    .frames(..)
                    .nth(k as usize)
                    .transpose()
                    .map_err(|e| e.to_string())?
            };
            found.ok_or_else(|| format!("frame {index} could not be read"))
        });
        let f = frame.map_err(|e| log_error(format!("{}: {e}", self.reader.path().display())))?;
        let n = f.positions().len();
        let split = |v: &[[f32; 3]], d: usize| Column::F32(v.iter().map(|p| p[d]).collect());
        let radius = Column::F32((0..n).map(|i| f.radius_of(i)).collect());
        let mut columns = Vec::new();
        for (name, rows) in [
            ("", f.positions()),
            ("v", f.velocities()),
            ("w", f.angular_velocities()),
        ] {
            if rows.len() != n {
                continue; // a frame without velocities: only positions
            }
            let unit = match name {
                "" => "m",
                "v" => "m_per_s",
                _ => "rad_per_s",
            };
            for (d, axis) in ["x", "y", "z"].iter().enumerate() {
                columns.push((format!("{name}{axis}_{unit}"), split(rows, d)));
            }
        }
        columns.push(("radius_m".into(), radius));
        let info = PyDict::new(py);
        info.set_item("time_s", f.time)?;
        info.set_item("step", f.step)?;
        info.set_item("frame", k)?;
        info.set_item("box_centre_m", f.box_centre.clone())?;
        Ok((to_python(py, columns)?, info))
    }
}

/// The analysis `gdamp analyze --json` prints, from the same library call (JSON text).
#[pyfunction]
fn analyze_json(py: Python<'_>, path: PathBuf) -> PyResult<String> {
    py.detach(|| {
        let (_, analysis) = gdamp_analyze::analyse_log(&path).map_err(|e| e.to_string())?;
        serde_json::to_string(&analysis).map_err(|e| e.to_string())
    })
    .map_err(LogError::new_err)
}

/// A scene: its text, the overrides given so far and the engine's resolved scene.
#[pyclass(module = "gdamp._gdamp")]
#[derive(Clone)]
struct Scene {
    text: String,
    overrides: Vec<String>,
    /// The scene file's directory: its relative mesh paths start there.
    dir: Option<PathBuf>,
    /// For messages: the file the scene came from.
    origin: Option<PathBuf>,
    resolved: gdamp_sim::Scene,
}

impl Scene {
    /// The engine's scene from the text and overrides (then `extra`), with its meshes read.
    fn resolve(&self, extra: &[String]) -> PyResult<gdamp_sim::Scene> {
        let mut overrides = self.overrides.clone();
        overrides.extend_from_slice(extra);
        let located = |e: gdamp_sim::SceneError| {
            SceneError::new_err(match &self.origin {
                Some(p) => format!("{}: {e}", p.display()),
                None => e.to_string(),
            })
        };
        // mesh paths as `gdamp run` reads them: the text's from its file, --set's from here
        let dirs = gdamp_sim::scene::MeshDirs {
            text: self.dir.clone().unwrap_or_default(),
            overrides: PathBuf::new(),
        };
        let mut scene =
            gdamp_sim::Scene::from_toml_in(&self.text, &overrides, &dirs).map_err(located)?;
        scene.load_mesh_files().map_err(located)?;
        Ok(scene)
    }
}

#[pymethods]
impl Scene {
    /// A scene from TOML text (empty: the seed scene of the thesis).
    #[new]
    #[pyo3(signature = (text = String::new()))]
    fn new(text: String) -> PyResult<Scene> {
        let mut s = Scene {
            text,
            overrides: Vec::new(),
            dir: None,
            origin: None,
            resolved: gdamp_sim::Scene::default(),
        };
        s.resolved = s.resolve(&[])?;
        Ok(s)
    }

    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Scene> {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            SceneError::new_err(format!("cannot read scene file {}: {e}", path.display()))
        })?;
        let mut s = Scene {
            text,
            overrides: Vec::new(),
            dir: path.parent().map(Path::to_path_buf),
            origin: Some(path),
            resolved: gdamp_sim::Scene::default(),
        };
        s.resolved = s.resolve(&[])?;
        Ok(s)
    }

    /// Applies `KEY=VALUE` as `gdamp run --set` does; a refused value leaves the scene as it was.
    fn set_override(&mut self, item: String) -> PyResult<()> {
        let resolved = self.resolve(std::slice::from_ref(&item))?;
        self.overrides.push(item);
        self.resolved = resolved;
        Ok(())
    }

    /// The resolved scene, every default filled in, as TOML (what `gdamp scene` prints).
    fn to_toml(&self) -> String {
        self.resolved.to_toml()
    }

    #[getter]
    fn name(&self) -> String {
        self.resolved.name.clone()
    }

    fn __copy__(&self) -> Scene {
        self.clone()
    }

    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.overrides.clone()
    }

    /// The periods a run of this scene goes by default (time.periods).
    #[getter]
    fn periods(&self) -> u32 {
        self.resolved.time.periods
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene(name={:?}, overrides={:?})",
            self.resolved.name, self.overrides
        )
    }
}

/// A run watched from Python: progress to a callback at most every 0.1 s, and a stop when
/// Ctrl-C arrives (or the callback raises) at the next period's start.
struct PyWatch {
    progress: Option<Py<PyAny>>,
    last: Option<Instant>,
    /// Why the run stops early: re-raised once its log is finished.
    stop: Option<PyErr>,
}

impl PyWatch {
    fn report(&mut self, step: u64, end: u64, force: bool) {
        if self.stop.is_some() {
            return;
        }
        let Some(cb) = &self.progress else { return };
        if !force
            && self
                .last
                .is_some_and(|t| t.elapsed() < Duration::from_millis(100))
        {
            return;
        }
        self.last = Some(Instant::now());
        if let Err(e) = Python::attach(|py| cb.call1(py, (step, end)).map(drop)) {
            self.stop = Some(e);
        }
    }
}

impl Watch for PyWatch {
    fn steps(&mut self, step: u64, end: u64) {
        self.report(step, end, false);
    }

    fn keep_going(&mut self) -> bool {
        if self.stop.is_none() {
            // Ctrl-C while the engine ran: Python's handler raises KeyboardInterrupt here
            if let Err(e) = Python::attach(|py| py.check_signals()) {
                self.stop = Some(e);
            }
        }
        self.stop.is_none()
    }
}

/// What a run did, for Python.
struct RunOutcome {
    periods: Vec<gdamp_sim::observer::PeriodSummary>,
    steps: u64,
    log_bytes: u64,
    wall_time: f64,
    failure: Option<String>,
    stop: Option<PyErr>,
}

/// Runs `scene` for `periods` and records it to `log`, as `gdamp run` does: the same checks
/// before it starts, the same `gdamp_run::record`. The GIL is free while the engine runs.
#[pyfunction]
#[pyo3(signature = (scene, log, periods = None, progress = None, max_time = Some(86400.0)))]
fn run<'py>(
    py: Python<'py>,
    scene: &Scene,
    log: PathBuf,
    periods: Option<u32>,
    progress: Option<Py<PyAny>>,
    max_time: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let scene = scene.resolved.clone();
    let periods = periods.unwrap_or(scene.time.periods);
    if periods == 0 {
        return Err(PyValueError::new_err("a run needs at least one period"));
    }
    let limit = match max_time {
        Some(s) => TimeLimit::Seconds(s),
        None => TimeLimit::None,
    };
    let outcome: Result<RunOutcome, String> = py.detach(move || {
        preflight(&scene, periods, Some(&log), limit).map_err(|e| e.to_string())?;
        let mut sim = Simulation::new(&scene).map_err(|e| e.to_string())?;
        let mut watch = PyWatch {
            progress,
            last: None,
            stop: None,
        };
        let rec = record(&mut sim, &Plan::Periods(periods), &log, None, &mut watch)
            .map_err(|e| format!("{}: {e}", log.display()))?;
        if rec.failure.is_none() {
            let end = rec.steps;
            watch.report(end, end, true);
        }
        Ok(RunOutcome {
            periods: rec.periods,
            steps: rec.steps,
            log_bytes: rec.log_bytes,
            wall_time: rec.wall_time,
            failure: rec.failure.map(|e| explain_failure(&scene, e).to_string()),
            stop: watch.stop,
        })
    });
    let o = outcome.map_err(RunError::new_err)?;
    if let Some(e) = o.stop {
        return Err(e);
    }
    let out = PyDict::new(py);
    let rows: Vec<PeriodSummary> = o.periods.iter().map(period_message).collect();
    let columns = period_columns(&rows);
    out.set_item("periods", to_python(py, columns)?)?;
    out.set_item("steps", o.steps)?;
    out.set_item("log_bytes", o.log_bytes)?;
    out.set_item("wall_time_s", o.wall_time)?;
    out.set_item("failure", o.failure)?;
    Ok(out)
}

/// A sweep watched from Python: `callback(done, to_do)` after each point that ran.
struct PySweepWatch {
    callback: Option<Py<PyAny>>,
    done: std::sync::atomic::AtomicUsize,
    todo: usize,
}

impl SweepWatch for PySweepWatch {
    fn finished(&self, _point: &Point, _result: &Result<RunResult, String>) {
        let done = 1 + self.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        if let Some(cb) = &self.callback {
            // a progress bar that fails does not stop the sweep
            let _ = Python::attach(|py| cb.call1(py, (done, self.todo)).map(drop));
        }
    }
}

/// Runs every combination of `vary` (each `KEY=VALUES` as `gdamp sweep --vary` takes it) into
/// `out` through `gdamp_run::sweep::run`, as `gdamp sweep` does, and writes its results table
/// and chart. Returns the table's columns: [(name, kind, values)].
#[pyfunction]
#[pyo3(signature = (scene, vary, out, periods = None, jobs = None, progress = None, max_time = Some(86400.0)))]
#[allow(clippy::too_many_arguments)]
fn sweep<'py>(
    py: Python<'py>,
    scene: &Scene,
    vary: Vec<String>,
    out: PathBuf,
    periods: Option<u32>,
    jobs: Option<usize>,
    progress: Option<Py<PyAny>>,
    max_time: Option<f64>,
) -> PyResult<Bound<'py, PyList>> {
    let groups: Vec<VaryGroup> = vary
        .iter()
        .map(|s| vary::parse_group(s))
        .collect::<Result<_, _>>()
        .map_err(SceneError::new_err)?;
    vary::check_varies(&groups).map_err(SceneError::new_err)?;
    let plan = Plan::Periods(periods.unwrap_or(scene.resolved.time.periods));
    if plan.max_periods() == 0 {
        return Err(PyValueError::new_err(
            "a sweep run needs at least one period",
        ));
    }
    // every scene is resolved before anything runs: a bad value stops the sweep at once
    let mut points = Vec::new();
    for combo in vary::expand(&groups) {
        let o = vary::overrides(&combo);
        let resolved = scene
            .resolve(&o)
            .map_err(|e| SceneError::new_err(format!("sweep point {}: {e}", o.join(" "))))?;
        points.push(Point::new(
            vary::run_name(&combo),
            combo,
            resolved,
            plan.clone(),
        ));
    }
    let limit = match max_time {
        Some(s) => TimeLimit::Seconds(s),
        None => TimeLimit::None,
    };
    let loader = scene.clone();
    let results: Result<Vec<RunResult>, String> = py.detach(|| {
        let found = SweepDir::at(&out).results(&points);
        let local = Local::new(jobs);
        let todo = found.iter().filter(|r| r.is_none()).count();
        let threads = local.threads(todo);
        preflight_sweep(
            unfinished(&points, &found),
            threads,
            &out,
            limit,
            false,
            true,
        )
        .map_err(|e| e.to_string())?;
        let watch = PySweepWatch {
            callback: progress,
            done: Default::default(),
            todo,
        };
        let outcome =
            gdamp_run::sweep::run(&out, &points, &local, &watch).map_err(|e| e.to_string())?;
        let results = outcome.finished();
        if !results.is_empty() {
            let dir = SweepDir::at(&out);
            dir.write_table(&results).map_err(|e| e.to_string())?;
            let load = |o: &[String]| loader.resolve(o).ok();
            if let Some(chart) = gdamp_run::chart::eta_chart(&load, &groups, &results) {
                gdamp_analyze::study::write_chart(&out, "eta", &chart)
                    .map_err(|e| e.to_string())?;
            }
        }
        Ok(results)
    });
    let results = results.map_err(RunError::new_err)?;
    let table = PyList::empty(py);
    for c in gdamp_run::sweep::columns(&results) {
        match c {
            ResultColumn::F64(name, v) => table.append((name, "f64", v))?,
            ResultColumn::U64(name, v) => table.append((name, "u64", v))?,
            ResultColumn::Str(name, v) => table.append((name, "str", v))?,
        }
    }
    Ok(table)
}

/// Every scene key `--set` and `vary` take.
#[pyfunction]
fn scene_keys() -> Vec<String> {
    gdamp_sim::scene::known_keys()
}

#[pymodule]
fn _gdamp(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("LogError", m.py().get_type::<LogError>())?;
    m.add("SceneError", m.py().get_type::<SceneError>())?;
    m.add("RunError", m.py().get_type::<RunError>())?;
    m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Log>()?;
    m.add_class::<Scene>()?;
    m.add_function(wrap_pyfunction!(analyze_json, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(scene_keys, m)?)?;
    Ok(())
}
