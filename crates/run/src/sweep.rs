//! A sweep: points (a named scene with its plan each) run and recorded in one directory, each
//! into its own log and result file, resumable, on an [`Executor`].
//!
//! The directory is the only state: `sweep.json` lists the points (their resolved scenes, so a
//! task on another machine runs exactly them), `runs/NAME.mcap` is a point's log and
//! `runs/NAME.json` its [`RunResult`], written atomically once the log is finished. A result is
//! reused only for the same scene and plan (its fingerprint); a log without a result is a
//! killed run's, redone from the start.

use std::path::{Path, PathBuf};

use gdamp_analyze::study::ResultColumn;
use gdamp_sim::{Scene, SimError, Simulation};
use serde::{Deserialize, Serialize};

use crate::plan::Plan;
use crate::record::{record, Unwatched, Watch};
pub use crate::run_result::{RunResult, RunStatus};
use crate::Error;

/// One run of a sweep: a scene, how long it goes, and the name of its files.
#[derive(Clone, Debug)]
pub struct Point {
    /// Its files are `runs/NAME.mcap` and `runs/NAME.json`: unique in a sweep, a file name.
    pub name: String,
    /// What distinguishes it, (key, value) pairs: the leading columns of the results table.
    pub values: Vec<(String, String)>,
    pub scene: Scene,
    pub plan: Plan,
    fingerprint: String,
}

/// Every combination of `varies` as a point on `plan`, its scene loaded with the combination's
/// overrides (`load`): a bad value stops here, before anything runs.
pub fn points(
    varies: &[crate::plan::VaryGroup],
    load: &dyn Fn(&[String]) -> Result<Scene, Error>,
    plan: &Plan,
) -> Result<Vec<Point>, Error> {
    crate::plan::expand(varies)
        .into_iter()
        .map(|combo| {
            let overrides = crate::plan::overrides(&combo);
            let scene = load(&overrides)
                .map_err(|e| format!("sweep point {}: {e}", overrides.join(" ")))?;
            Ok(Point::new(
                crate::plan::run_name(&combo),
                combo,
                scene,
                plan.clone(),
            ))
        })
        .collect()
}

impl Point {
    pub fn new(name: String, values: Vec<(String, String)>, scene: Scene, plan: Plan) -> Point {
        let fingerprint = fingerprint(&scene, &plan);
        Point {
            name,
            values,
            scene,
            plan,
            fingerprint,
        }
    }

    /// The resolved scene (with its meshes' digests) and the plan: a result for anything else
    /// is stale.
    pub fn fingerprint(&self) -> &str {
        &self.fingerprint
    }
}

/// The fingerprint of a run: its resolved scene, the digest of every mesh it reads, its plan.
fn fingerprint(scene: &Scene, plan: &Plan) -> String {
    let mut resolved = scene.to_toml();
    if let Some(g) = &scene.container.geometry {
        // a mesh is part of the run: an edited file makes its results stale
        for m in &g.sources {
            resolved += &format!("# mesh {} {}\n", m.path, m.digest);
        }
    }
    format!(
        "{}\n# plan: {}",
        resolved,
        serde_json::to_string(plan).expect("a plan serialises")
    )
}

/// A sweep directory: where its points' logs and results are.
#[derive(Clone, Debug)]
pub struct SweepDir {
    root: PathBuf,
}

/// `sweep.json`: the points of the sweep, as a task elsewhere reads them.
#[derive(Serialize, Deserialize)]
struct SweepFile {
    /// Relative mesh paths in the scenes are relative to this directory.
    paths_from: PathBuf,
    points: Vec<StoredPoint>,
}

#[derive(Serialize, Deserialize)]
struct StoredPoint {
    name: String,
    values: Vec<(String, String)>,
    /// The resolved scene, TOML.
    scene: String,
    plan: Plan,
    fingerprint: String,
}

impl SweepDir {
    /// The sweep in `root` (nothing is read or written).
    pub fn at(root: impl Into<PathBuf>) -> SweepDir {
        SweepDir { root: root.into() }
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    pub fn runs(&self) -> PathBuf {
        self.root.join("runs")
    }

    pub fn log_path(&self, name: &str) -> PathBuf {
        self.runs().join(format!("{name}.mcap"))
    }

    pub fn result_path(&self, name: &str) -> PathBuf {
        self.runs().join(format!("{name}.json"))
    }

    fn points_path(&self) -> PathBuf {
        self.root.join("sweep.json")
    }

    /// The names and fingerprints of the points written there (None: none were).
    fn planned(&self) -> Result<Option<Vec<(String, String)>>, Error> {
        let path = self.points_path();
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(format!("cannot read {}: {e}", path.display()).into()),
        };
        let file: SweepFile = serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a sweep's point list: {e}", path.display()))?;
        Ok(Some(
            file.points
                .into_iter()
                .map(|p| (p.name, p.fingerprint))
                .collect(),
        ))
    }

    /// Creates the directory and writes the points into it, replacing a list of other points
    /// (the same points keep their list, and the directory their mesh paths are relative to).
    pub fn create(root: impl Into<PathBuf>, points: &[Point]) -> Result<SweepDir, Error> {
        let dir = SweepDir::at(root);
        check_names(points)?;
        std::fs::create_dir_all(dir.runs())
            .map_err(|e| format!("cannot create {}: {e}", dir.runs().display()))?;
        let same = dir.planned()?.is_some_and(|old| {
            old.len() == points.len()
                && old
                    .iter()
                    .zip(points)
                    .all(|(o, p)| o.0 == p.name && o.1 == p.fingerprint)
        });
        if same {
            return Ok(dir);
        }
        let file = SweepFile {
            paths_from: std::env::current_dir()?,
            points: points
                .iter()
                .map(|p| StoredPoint {
                    name: p.name.clone(),
                    values: p.values.clone(),
                    scene: p.scene.to_toml(),
                    plan: p.plan.clone(),
                    fingerprint: p.fingerprint.clone(),
                })
                .collect(),
        };
        let text = serde_json::to_string_pretty(&file).expect("points serialise");
        write_atomic(&dir.points_path(), text.as_bytes())
            .map_err(|e| format!("cannot write {}: {e}", dir.points_path().display()))?;
        Ok(dir)
    }

    /// The points written by [`SweepDir::create`], their scenes resolved again (meshes read and
    /// checked against the digests they were planned with).
    pub fn points(&self) -> Result<Vec<Point>, Error> {
        let path = self.points_path();
        let text = std::fs::read_to_string(&path).map_err(|e| {
            format!(
                "cannot read {}: {e}; is {} a sweep directory?",
                path.display(),
                self.root.display()
            )
        })?;
        let file: SweepFile = serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a sweep's point list: {e}", path.display()))?;
        file.points
            .into_iter()
            .map(|s| {
                let mut scene = Scene::from_toml(&s.scene)
                    .map_err(|e| format!("{}: point {}: {e}", path.display(), s.name))?;
                scene
                    .load_meshes(&mut |p| {
                        std::fs::read(file.paths_from.join(p)).map_err(|e| e.to_string())
                    })
                    .map_err(|e| format!("{}: point {}: {e}", path.display(), s.name))?;
                let point = Point::new(s.name, s.values, scene, s.plan);
                if point.fingerprint != s.fingerprint {
                    return Err(format!(
                        "{}: point {} is no longer the run that was planned (a mesh file changed?); \
                         run the sweep command again to plan it afresh",
                        path.display(),
                        point.name
                    )
                    .into());
                }
                Ok(point)
            })
            .collect()
    }

    /// The finished result of `point`, if one was written for the same scene and plan. The
    /// model's eta is the scene's, not the run's: it is taken afresh, so a table reflects the
    /// model as it is now.
    pub fn finished(&self, point: &Point) -> Option<RunResult> {
        let text = std::fs::read_to_string(self.result_path(&point.name)).ok()?;
        let mut r: RunResult = serde_json::from_str(&text).ok()?;
        (r.fingerprint == point.fingerprint).then(|| {
            r.take_models(&point.scene);
            r
        })
    }

    /// The finished result of every point, in order (None: not run, or stale).
    pub fn results(&self, points: &[Point]) -> Vec<Option<RunResult>> {
        points.iter().map(|p| self.finished(p)).collect()
    }

    fn save(&self, r: &RunResult) -> std::io::Result<()> {
        let text = serde_json::to_string_pretty(r).expect("a result serialises");
        write_atomic(&self.result_path(&r.name), text.as_bytes())
    }

    /// Writes `results.csv` and `results.parquet`: the points' values, then every result column.
    pub fn write_table(&self, results: &[RunResult]) -> Result<Vec<PathBuf>, Error> {
        Ok(gdamp_analyze::study::write_results(
            &self.root,
            "results",
            &columns(results),
        )?)
    }
}

/// The points of a sweep without a result (`found`, as `SweepDir::results` gives it), as
/// `preflight_sweep` takes its runs.
pub fn unfinished<'a>(
    points: &'a [Point],
    found: &'a [Option<RunResult>],
) -> impl Iterator<Item = (&'a str, &'a Scene, u32)> + Clone {
    points
        .iter()
        .zip(found)
        .filter(|(_, r)| r.is_none())
        .map(|(p, _)| (p.name.as_str(), &p.scene, p.plan.max_periods()))
}

/// Names must be distinct file names: two points with one name would share their files.
fn check_names(points: &[Point]) -> Result<(), Error> {
    let mut seen = std::collections::BTreeSet::new();
    for p in points {
        if p.name.is_empty() || p.name.contains(['/', '\\']) || p.name.starts_with('.') {
            return Err(format!("sweep point name '{}' is not a file name", p.name).into());
        }
        if !seen.insert(p.name.as_str()) {
            return Err(format!("two sweep points are both named '{}'", p.name).into());
        }
    }
    Ok(())
}

/// Writes `bytes` to `path` through a temporary file of this process and a rename: the file is
/// whole or absent, whoever else writes beside it.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write as _;
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".{}.tmp", std::process::id()));
    let tmp = PathBuf::from(tmp);
    let mut f = std::fs::File::create(&tmp)?;
    f.write_all(bytes)?;
    f.sync_all()?;
    drop(f);
    std::fs::rename(&tmp, path)
}

/// Runs and records one point into `dir` and saves its result (atomically); a failure of the
/// simulation is a result, not an error. The error is that the result could not be saved.
pub fn run_point(dir: &SweepDir, point: &Point, watch: &mut dyn Watch) -> Result<RunResult, Error> {
    let log = dir.log_path(&point.name);
    let mut r = RunResult {
        name: point.name.clone(),
        values: point.values.clone(),
        fingerprint: point.fingerprint.clone(),
        log: log
            .strip_prefix(dir.root())
            .unwrap_or(&log)
            .display()
            .to_string(),
        ..RunResult::default()
    };
    let started = std::time::Instant::now();
    let mut efficiencies = Vec::new();
    let outcome: Result<(), Error> = (|| {
        let mut sim = Simulation::new(&point.scene)?;
        r.dt = sim.dt();
        let rec = record(&mut sim, &point.plan, &log, None, watch)?;
        efficiencies = rec.efficiencies();
        r.periods = rec.periods.len() as u32;
        r.steps = rec.steps;
        match rec.failure {
            Some(e) => Err(e.into()),
            None => Ok(()),
        }
    })();
    r.wall_time = started.elapsed().as_secs_f64();
    if let Err(e) = outcome {
        r.status = RunStatus::Failed;
        r.error = Some(e.to_string());
        if let Some(se) = e.downcast_ref::<SimError>() {
            r.error_kind = Some(se.kind().into());
            r.suggested_dt = se.suggested_dt();
        }
    }
    // eta from the engine's exact per-period values (the log's analysis can miss the last
    // period when its end falls between /wall samples), steady part as `gdamp analyze` finds it
    if let Some(s) = gdamp_analyze::steady::detect(&efficiencies) {
        r.eta_mean = Some(s.mean);
        r.eta_std = Some(s.std);
        r.eta_stderr = Some(s.stderr);
        r.steady_from = Some(s.start as u32);
    }
    if r.periods > 0 {
        match gdamp_analyze::analyse_log(&log) {
            Ok((_, a)) => {
                r.regime = Some(a.regime.clone());
                r.regime_confidence = Some(a.regime_confidence);
                r.eta_model_measured_gap = a.quasi_particle.eta_model;
                r.response = a.response;
            }
            Err(e) => {
                r.error.get_or_insert_with(|| format!("analysis: {e}"));
            }
        }
    }
    r.take_models(&point.scene);
    dir.save(&r)
        .map_err(|e| format!("cannot write the result of {}: {e}", r.name))?;
    Ok(r)
}

/// What a sweep tells whoever watches it; called from the threads that run the points.
pub trait SweepWatch: Sync {
    /// A point starts running here; what its run reports goes to the watcher returned.
    fn started<'a>(&'a self, _point: &'a Point) -> Box<dyn Watch + 'a> {
        Box::new(Unwatched)
    }
    /// A point ended: its saved result, or why there is none.
    fn finished(&self, _point: &Point, _result: &Result<RunResult, String>) {}
}

/// Watches nothing.
pub struct Quiet;
impl SweepWatch for Quiet {}

/// Where the points of a sweep run.
pub trait Executor {
    /// Runs the points `todo` (indices into `points`) of the sweep in `dir`, each with
    /// [`run_point`], or hands them to a scheduler that will.
    fn execute(
        &self,
        dir: &SweepDir,
        points: &[Point],
        todo: &[usize],
        watch: &dyn SweepWatch,
    ) -> Result<Execution, Error>;

    /// What a scheduler still holds of each named point of the sweep in `dir` (None where it
    /// holds nothing): a point that is queued or running there is left alone, whichever
    /// executor runs the sweep now.
    fn queued(&self, dir: &SweepDir, names: &[&str]) -> Result<Vec<Option<Queued>>, Error>;
}

/// What a scheduler says of a point handed to it that has no result yet.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Queued {
    /// Waiting to start (or requeued).
    Pending,
    /// Its task runs.
    Running,
    /// Its task ended and the point has no result: `why` is the scheduler's word
    /// (Slurm's FAILED, TIMEOUT, CANCELLED, NODE_FAIL, ...; COMPLETED when the task ended without
    /// writing it).
    Failed { why: String },
    /// The scheduler cannot be asked here (e.g. no squeue on this machine).
    Unknown,
}

/// What one submission handed to a scheduler: its job and how many tasks and runs it holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Submitted {
    pub job_id: String,
    /// Array tasks, and the runs they hold.
    pub tasks: usize,
    pub runs: usize,
}

/// What an executor did with the points it was given.
#[derive(Clone, Debug, PartialEq)]
pub enum Execution {
    /// They ran here; their results are in the directory.
    Ran,
    /// They were handed to Slurm as a job array (None: there was nothing to submit).
    Submitted(Option<Submitted>),
}

/// Where a point of a sweep stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum RunState {
    /// Its result is in the directory (the run may have failed: see its status).
    Done,
    /// Submitted to Slurm, its task runs.
    Running,
    /// Submitted to Slurm, waiting to start.
    Pending,
    /// Submitted, its task ended without a result (killed, timed out, node lost, ...).
    Failed,
    /// No result and nothing on its way to one: never run, or its local run was lost.
    Missing,
    /// Submitted, and Slurm cannot be asked here.
    Unknown,
}

impl RunState {
    pub const ALL: [RunState; 6] = [
        RunState::Done,
        RunState::Running,
        RunState::Pending,
        RunState::Failed,
        RunState::Missing,
        RunState::Unknown,
    ];

    pub fn name(self) -> &'static str {
        match self {
            RunState::Done => "done",
            RunState::Running => "running",
            RunState::Pending => "pending",
            RunState::Failed => "failed",
            RunState::Missing => "missing",
            RunState::Unknown => "unknown",
        }
    }

    /// Whether the point is to be (re)run: nothing is on its way to a result.
    pub fn to_run(self) -> bool {
        matches!(self, RunState::Failed | RunState::Missing)
    }
}

/// Where each point stands (an entry per point, in order), from its result file and what Slurm
/// says of the task it was last submitted in; for a failed task, Slurm's word for why.
pub fn states(
    dir: &SweepDir,
    points: &[Point],
    executor: &dyn Executor,
) -> Result<Vec<(RunState, Option<String>)>, Error> {
    standing(dir, points, &dir.results(points), executor)
}

/// [`states`] with the results already read.
fn standing(
    dir: &SweepDir,
    points: &[Point],
    results: &[Option<RunResult>],
    executor: &dyn Executor,
) -> Result<Vec<(RunState, Option<String>)>, Error> {
    let names: Vec<&str> = points.iter().map(|p| p.name.as_str()).collect();
    let queued = executor.queued(dir, &names)?;
    Ok(results
        .iter()
        .zip(queued)
        .map(|(r, q)| match (r, q) {
            (Some(_), _) => (RunState::Done, None),
            (None, None) => (RunState::Missing, None),
            (None, Some(Queued::Pending)) => (RunState::Pending, None),
            (None, Some(Queued::Running)) => (RunState::Running, None),
            (None, Some(Queued::Failed { why })) => (RunState::Failed, Some(why)),
            (None, Some(Queued::Unknown)) => (RunState::Unknown, None),
        })
        .collect())
}

/// A sweep after [`run`]: the result of every point that has one, and what happened.
#[derive(Debug)]
pub struct Outcome {
    /// By point, in order: None where the point has no finished result (yet).
    pub results: Vec<Option<RunResult>>,
    /// By point: where it stood before the executor was given the points to run, and (for a
    /// failed Slurm task) Slurm's word for why.
    pub found: Vec<(RunState, Option<String>)>,
    /// Points given to the executor: those failed or missing.
    pub started: usize,
    pub execution: Execution,
}

impl Outcome {
    /// Whether every point has its result.
    pub fn complete(&self) -> bool {
        self.results.iter().all(Option::is_some)
    }

    /// The results there are, in the order of the points.
    pub fn finished(&self) -> Vec<RunResult> {
        self.results.iter().flatten().cloned().collect()
    }

    /// Points whose result was there before and was reused.
    pub fn reused(&self) -> usize {
        self.count(RunState::Done)
    }

    /// How many points were found in `state`.
    pub fn count(&self, state: RunState) -> usize {
        self.found.iter().filter(|(s, _)| *s == state).count()
    }
}

/// Runs `points` in the sweep directory `dir` on `executor`: writes the point list, reuses
/// every finished result of the same scene and plan, leaves alone what Slurm still has queued
/// or running, gives the rest (missing, or failed on Slurm) to the executor, and returns every
/// point's result there is (all of them, after a local executor).
///
/// A directory whose previous point list differs and still has runs queued or running on
/// Slurm is an error: its tasks would run points that are no longer theirs.
pub fn run(
    dir: &Path,
    points: &[Point],
    executor: &dyn Executor,
    watch: &dyn SweepWatch,
) -> Result<Outcome, Error> {
    let sweep = SweepDir::at(dir);
    if let Some(old) = sweep.planned()? {
        let same = old.len() == points.len()
            && old
                .iter()
                .zip(points)
                .all(|(o, p)| o.0 == p.name && o.1 == p.fingerprint);
        if !same {
            let names: Vec<&str> = old.iter().map(|(n, _)| n.as_str()).collect();
            let busy = executor
                .queued(&sweep, &names)?
                .iter()
                .filter(|q| matches!(q, Some(Queued::Pending | Queued::Running)))
                .count();
            if busy > 0 {
                return Err(format!(
                    "{} holds another sweep with {busy} runs still queued or running on Slurm; \
                     wait for them (gdamp sweep {} --collect), scancel them, or choose another -o",
                    dir.display(),
                    dir.display()
                )
                .into());
            }
        }
    }
    let sweep = SweepDir::create(dir, points)?;
    let before = sweep.results(points);
    let found = standing(&sweep, points, &before, executor)?;
    let todo: Vec<usize> = (0..points.len()).filter(|&i| found[i].0.to_run()).collect();
    let execution = executor.execute(&sweep, points, &todo, watch)?;
    // what ran here is read back; what went to Slurm is as found, so counts and results agree
    let results = match execution {
        Execution::Ran => sweep.results(points),
        Execution::Submitted(_) => before,
    };
    Ok(Outcome {
        results,
        found,
        started: todo.len(),
        execution,
    })
}

/// The results table: a column per point key (numbers where every value is one), in order of
/// first appearance, then every result column.
pub fn columns(results: &[RunResult]) -> Vec<ResultColumn> {
    let mut keys: Vec<&str> = Vec::new();
    for (k, _) in results.iter().flat_map(|r| &r.values) {
        if !keys.contains(&k.as_str()) {
            keys.push(k);
        }
    }
    let mut cols = Vec::new();
    for key in keys {
        let vals: Vec<Option<&str>> = results
            .iter()
            .map(|r| {
                r.values
                    .iter()
                    .find(|(k, _)| k == key)
                    .map(|(_, v)| v.as_str())
            })
            .collect();
        let nums: Option<Vec<Option<f64>>> = vals
            .iter()
            .map(|v| match v {
                Some(s) => s.parse().ok().map(Some),
                None => Some(None),
            })
            .collect();
        cols.push(match nums {
            Some(n) => ResultColumn::F64(key.into(), n),
            None => ResultColumn::Str(
                key.into(),
                vals.iter().map(|s| s.map(String::from)).collect(),
            ),
        });
    }
    let f = |name: &str, g: fn(&RunResult) -> Option<f64>| {
        ResultColumn::F64(name.into(), results.iter().map(g).collect())
    };
    let s = |name: &str, g: fn(&RunResult) -> Option<String>| {
        ResultColumn::Str(name.into(), results.iter().map(g).collect())
    };
    let u = |name: &str, g: fn(&RunResult) -> Option<u64>| {
        ResultColumn::U64(name.into(), results.iter().map(g).collect())
    };
    cols.extend([
        s("status", |r| Some(r.status.name().into())),
        f("eta_mean", |r| r.eta_mean),
        f("eta_std", |r| r.eta_std),
        f("eta_stderr", |r| r.eta_stderr),
        u("steady_from", |r| r.steady_from.map(u64::from)),
        s("regime", |r| r.regime.clone()),
        f("regime_confidence", |r| r.regime_confidence),
        f("eta_quasi_particle", |r| r.eta_quasi_particle),
        f("eta_model_measured_gap", |r| r.eta_model_measured_gap),
        f("eta_effective_gap", |r| r.eta_effective_gap),
        f("eta_effective_gap_uncertainty", |r| {
            r.eta_effective_gap_uncertainty
        }),
    ]);
    // the model's caveat beside its number, in tables where some run has one (a damper on the
    // ground below Gamma = 10, a cavity with obstacles): other tables are as they were
    if results.iter().any(|r| r.eta_effective_gap_caveat.is_some()) {
        cols.push(s("eta_effective_gap_caveat", |r| {
            r.eta_effective_gap_caveat.clone()
        }));
    }
    cols.extend([
        u("periods", |r| Some(r.periods.into())),
        u("steps", |r| Some(r.steps)),
        f("wall_time_s", |r| Some(r.wall_time)),
        f("dt", |r| Some(r.dt)),
        s("error_kind", |r| r.error_kind.clone()),
        f("suggested_dt", |r| r.suggested_dt),
        s("error", |r| r.error.clone()),
        s("log", |r| Some(r.log.clone())),
    ]);
    if results.iter().any(|r| r.response.is_some()) {
        cols.extend(crate::response_table::columns(results));
    }
    cols
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_resume_only_for_the_same_run() {
        let dir = std::env::temp_dir().join(format!("gdamp-sweep-unit-{}", std::process::id()));
        let scene = Scene::from_toml("name = 'x'").unwrap();
        let a = Point::new("a=1".into(), vec![], scene.clone(), Plan::Periods(2));
        let sweep = SweepDir::create(&dir, std::slice::from_ref(&a)).unwrap();
        let r = RunResult {
            name: "a=1".into(),
            fingerprint: a.fingerprint().into(),
            eta_mean: Some(0.1 + 0.2),
            ..RunResult::default()
        };
        sweep.save(&r).unwrap();
        let back = sweep.finished(&a).unwrap();
        assert_eq!(back.eta_mean, r.eta_mean);
        assert_eq!(back.eta_quasi_particle, crate::predict::eta(&scene));
        let longer = Point::new("a=1".into(), vec![], scene.clone(), Plan::Periods(3));
        assert_eq!(sweep.finished(&longer), None);
        let other = Point::new("a=2".into(), vec![], scene.clone(), Plan::Periods(2));
        assert_eq!(sweep.finished(&other), None);
        // the point list reads back as the same runs
        let points = sweep.points().unwrap();
        assert_eq!(points.len(), 1);
        assert_eq!(points[0].fingerprint(), a.fingerprint());
        assert!(SweepDir::create(&dir, &[a.clone(), a]).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_table_has_a_column_per_key_in_order() {
        let r = |values: &[(&str, &str)]| RunResult {
            values: values
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
            ..RunResult::default()
        };
        let cols = columns(&[r(&[("a", "1"), ("b", "x")]), r(&[("a", "2"), ("c", "3")])]);
        let name = |c: &ResultColumn| match c {
            ResultColumn::F64(n, _) | ResultColumn::U64(n, _) | ResultColumn::Str(n, _) => {
                n.clone()
            }
        };
        let names: Vec<String> = cols.iter().take(4).map(name).collect();
        assert_eq!(names, ["a", "b", "c", "status"]);
        assert!(matches!(&cols[0], ResultColumn::F64(_, v) if v == &[Some(1.0), Some(2.0)]));
        assert!(matches!(&cols[1], ResultColumn::Str(_, v) if v[1].is_none()));
        assert!(matches!(&cols[2], ResultColumn::F64(_, v) if v == &[None, Some(3.0)]));
    }

    #[test]
    fn the_model_s_caveat_stands_beside_its_number_where_a_run_has_one() {
        let name = |c: &ResultColumn| match c {
            ResultColumn::F64(n, _) | ResultColumn::U64(n, _) | ResultColumn::Str(n, _) => {
                n.clone()
            }
        };
        let on_ground = |gravity: &str, amplitude: &str| {
            let keys = [
                format!("time.gravity={gravity}"),
                format!("drive.amplitude={amplitude}"),
            ];
            let mut r = RunResult::default();
            r.take_models(&Scene::seed_with(&keys).unwrap());
            r
        };
        let zero_g = [on_ground("[0.0,0.0,0.0]", "0.0128")];
        assert!(!columns(&zero_g)
            .iter()
            .any(|c| name(c) == "eta_effective_gap_caveat"));
        // Gamma = 1.29 at the seed's 12.8 mm and 5 Hz, 10.1 at 100 mm
        let rows = [
            on_ground("[0.0,0.0,-9.81]", "0.0128"),
            on_ground("[0.0,0.0,-9.81]", "0.1"),
        ];
        let cols = columns(&rows);
        let names: Vec<String> = cols.iter().map(name).collect();
        let at = names
            .iter()
            .position(|n| n == "eta_effective_gap_caveat")
            .unwrap();
        assert_eq!(names[at - 1], "eta_effective_gap_uncertainty");
        let ResultColumn::Str(_, text) = &cols[at] else {
            panic!("the caveat is text")
        };
        assert!(text[0]
            .as_deref()
            .unwrap()
            .contains("Gamma = A w^2 / g = 1.29"));
        assert_eq!(text[1], None);
    }
}
