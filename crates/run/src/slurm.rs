//! Running a sweep's points as a Slurm job array: one `sbatch --array` per submission, a task
//! per point (or per batch of points), each task `PROGRAM sweep DIR --task K:I`.
//!
//! What was submitted is kept in the sweep directory, `slurm/submit-K.json` (the points of each
//! array task, by name, and the job id) beside the batch script `slurm/submit-K.sh` and the
//! tasks' output `slurm/K_I.out`. What became of a submitted point comes from `squeue` (live and
//! recently ended jobs), then `sacct` where accounting is on, and from its result file.

use std::fmt;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde::{Deserialize, Serialize};

use crate::estimate::{Estimate, Estimating as _};
use crate::sweep::{
    run_point, write_atomic, Execution, Executor, Point, Queued, Submitted, SweepDir, SweepWatch,
};
use crate::Error;

/// Submits a sweep's points to Slurm as one job array.
#[derive(Clone, Debug)]
pub struct Slurm {
    /// The gdamp each task runs (`PROGRAM sweep DIR --task K:I`), on a path the nodes see.
    pub program: PathBuf,
    /// Passed to `sbatch` as they are, after gdamp's own: partition, time limit, account...
    pub sbatch_args: Vec<String>,
    /// Points per array task (None: one, or as many as keep the array within the cluster's
    /// MaxArraySize).
    pub runs_per_task: Option<usize>,
}

impl Slurm {
    /// Checks the sbatch options: the array and the tasks' output are gdamp's to set.
    pub fn new(
        program: PathBuf,
        sbatch_args: Vec<String>,
        runs_per_task: Option<usize>,
    ) -> Result<Slurm, Error> {
        let ours = ["--array", "-a", "--output", "-o", "--parsable"];
        if let Some(a) = sbatch_args.iter().find(|a| {
            ours.iter()
                .any(|o| a.as_str() == *o || a.starts_with(&format!("{o}=")))
        }) {
            return Err(format!(
                "sbatch option {a}: gdamp sets the array (a task per run, or --runs-per-task N) \
                 and the tasks' output (DIR/slurm/K_I.out) itself"
            )
            .into());
        }
        Ok(Slurm {
            program,
            sbatch_args,
            runs_per_task,
        })
    }

    /// The executor of the sweep in `dir` whose tasks run this program: `sbatch_args`, or
    /// without any those of the sweep's last submission.
    pub fn for_sweep(
        dir: &SweepDir,
        sbatch_args: &[String],
        runs_per_task: Option<usize>,
    ) -> Result<Slurm, Error> {
        let sbatch_args = if sbatch_args.is_empty() {
            submissions(dir)?
                .last()
                .map(|s| s.sbatch_args.clone())
                .unwrap_or_default()
        } else {
            sbatch_args.to_vec()
        };
        let program = std::env::current_exe()
            .map_err(|e| format!("cannot tell where this gdamp is, for the tasks: {e}"))?;
        Slurm::new(program, sbatch_args, runs_per_task)
    }
}

/// One array task of one submission: `K:I`, what `--task` takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TaskId {
    pub submission: usize,
    pub index: usize,
}

impl fmt::Display for TaskId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.submission, self.index)
    }
}

impl std::str::FromStr for TaskId {
    type Err = String;
    fn from_str(s: &str) -> Result<TaskId, String> {
        let bad = || format!("task '{s}': expected SUBMISSION:INDEX, e.g. 0:12");
        let (k, i) = s.split_once(':').ok_or_else(bad)?;
        Ok(TaskId {
            submission: k.trim().parse().map_err(|_| bad())?,
            index: i.trim().parse().map_err(|_| bad())?,
        })
    }
}

/// `slurm/submit-K.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Submission {
    /// Slurm's id of the array job (None: sbatch has not answered yet, or refused).
    pub job_id: Option<String>,
    /// The points (by name) each array task runs, by task index.
    pub tasks: Vec<Vec<String>>,
    /// The options given to sbatch, kept for the resubmissions of `--collect`.
    pub sbatch_args: Vec<String>,
    /// The time and memory gdamp asked for each task, from the runs' cost estimates (empty
    /// where the user gave them, and in submissions made before estimates).
    #[serde(default)]
    pub resources: Vec<String>,
    /// Seconds since the Unix epoch.
    pub submitted: u64,
}

fn slurm_dir(dir: &SweepDir) -> PathBuf {
    dir.root().join("slurm")
}

fn submission_path(dir: &SweepDir, k: usize) -> PathBuf {
    slurm_dir(dir).join(format!("submit-{k}.json"))
}

/// Every submission of the sweep in `dir`, by number (empty when it was never submitted).
pub fn submissions(dir: &SweepDir) -> Result<Vec<Submission>, Error> {
    let mut out = Vec::new();
    loop {
        let path = submission_path(dir, out.len());
        match std::fs::read_to_string(&path) {
            Ok(text) => out.push(
                serde_json::from_str(&text)
                    .map_err(|e| format!("{}: not a submission record: {e}", path.display()))?,
            ),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(out),
            Err(e) => return Err(format!("cannot read {}: {e}", path.display()).into()),
        }
    }
}

fn save_submission(dir: &SweepDir, k: usize, s: &Submission) -> Result<(), Error> {
    let path = submission_path(dir, k);
    let text = serde_json::to_string_pretty(s).expect("a submission serialises");
    write_atomic(&path, text.as_bytes())
        .map_err(|e| format!("cannot write {}: {e}", path.display()).into())
}

/// A Slurm job state, as squeue and sacct print it, for a point without a result.
fn queued(state: &str) -> Queued {
    // sacct says "CANCELLED by 0"
    let state = state.split_whitespace().next().unwrap_or("");
    match state {
        "PENDING" | "REQUEUED" | "REQUEUE_FED" | "REQUEUE_HOLD" | "RESIZING" | "SUSPENDED"
        | "CONFIGURING" | "STOPPED" | "RESV_DEL_HOLD" | "SIGNALING" | "STAGE_OUT" => {
            Queued::Pending
        }
        "RUNNING" | "COMPLETING" => Queued::Running,
        other => Queued::Failed { why: other.into() },
    }
}

/// ((job id, array index), Slurm's state) of array tasks.
type TaskStates = Vec<((String, usize), String)>;

/// The states of the tasks of these jobs from `squeue` (None: there is no squeue here).
fn squeue_states(job_ids: &[&str]) -> Result<Option<TaskStates>, Error> {
    let out = match Command::new("squeue")
        .args([
            "--noheader",
            "--array",
            "--states=all",
            "--format=%i|%T",
            "--jobs",
        ])
        .arg(job_ids.join(","))
        .output()
    {
        Ok(out) => out,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("cannot run squeue: {e}").into()),
    };
    let stderr = String::from_utf8_lossy(&out.stderr);
    // ids the controller has forgotten (ended long ago) are an error when all are
    if !out.status.success() && !stderr.contains("Invalid job id") {
        return Err(format!(
            "squeue cannot say what became of the tasks: {}",
            stderr.trim()
        )
        .into());
    }
    Ok(Some(parse_states(&String::from_utf8_lossy(&out.stdout))))
}

/// The same from `sacct`, where accounting is on (empty otherwise).
fn sacct_states(job_ids: &[&str]) -> TaskStates {
    let Ok(out) = Command::new("sacct")
        .args([
            "--noheader",
            "--parsable2",
            "--allocations",
            "--format=JobID,State",
            "--jobs",
        ])
        .arg(job_ids.join(","))
        .output()
    else {
        return Vec::new();
    };
    if !out.status.success() {
        return Vec::new();
    }
    parse_states(&String::from_utf8_lossy(&out.stdout))
}

/// Lines `JOB_INDEX|STATE`; others (a whole pending array `JOB_[0-9]`, steps) are skipped.
fn parse_states(text: &str) -> TaskStates {
    text.lines()
        .filter_map(|line| {
            let (id, state) = line.trim().split_once('|')?;
            let (job, index) = id.split_once('_')?;
            Some((
                (job.to_string(), index.parse().ok()?),
                state.trim().to_string(),
            ))
        })
        .collect()
}

/// What Slurm says of each named point that has no result: None where it was never
/// submitted. The latest submission of a point is the one that counts.
pub fn queue_states(dir: &SweepDir, names: &[&str]) -> Result<Vec<Option<Queued>>, Error> {
    let subs = submissions(dir)?;
    let mut latest: Vec<Option<(usize, usize)>> = vec![None; names.len()];
    for (k, s) in subs.iter().enumerate() {
        for (i, task) in s.tasks.iter().enumerate() {
            for n in task {
                if let Some(p) = names.iter().position(|m| m == n) {
                    latest[p] = Some((k, i));
                }
            }
        }
    }
    let ids: Vec<&str> = subs.iter().filter_map(|s| s.job_id.as_deref()).collect();
    if ids.is_empty() {
        return Ok(latest
            .iter()
            .map(|l| {
                l.map(|_| Queued::Failed {
                    why: "never reached Slurm (sbatch failed)".into(),
                })
            })
            .collect());
    }
    let Some(mut states) = squeue_states(&ids)? else {
        return Ok(latest.iter().map(|l| l.map(|_| Queued::Unknown)).collect());
    };
    // sacct knows what squeue has forgotten
    let known: Vec<(String, usize)> = states.iter().map(|(k, _)| k.clone()).collect();
    states.extend(
        sacct_states(&ids)
            .into_iter()
            .filter(|(k, _)| !known.contains(k)),
    );
    Ok(latest
        .iter()
        .map(|l| {
            let (k, i) = (*l)?;
            let Some(job) = subs[k].job_id.as_deref() else {
                return Some(Queued::Failed {
                    why: "never reached Slurm (sbatch failed)".into(),
                });
            };
            let state = match states.iter().find(|((j, x), _)| j == job && *x == i) {
                Some((_, state)) => queued(state),
                // neither knows it: it ended long ago
                None => Queued::Failed {
                    why: "ended, forgotten by Slurm".into(),
                },
            };
            Some(match state {
                Queued::Failed { why } => Queued::Failed {
                    why: format!(
                        "{why} (job {job}, task {i}; its output: {})",
                        slurm_dir(dir).join(format!("{k}_{i}.out")).display()
                    ),
                },
                other => other,
            })
        })
        .collect())
}

/// A task's time limit: its runs' estimated wall time times this, plus `TIME_SLACK_MINUTES`
/// (the estimate is calibrated on one machine; a cluster's cores differ, and a node is shared).
const TIME_MARGIN: f64 = 3.0;
const TIME_SLACK_MINUTES: u64 = 5;
/// A task's memory: its largest run's estimated memory times this, plus what the program itself
/// holds (code, thread pool, allocator), MB.
const MEMORY_MARGIN: f64 = 1.5;
const PROCESS_MB: u64 = 200;

/// Most tasks an array may have here: the cluster's MaxArraySize less one (1000 by default).
fn max_array_tasks() -> usize {
    Command::new("scontrol")
        .args(["show", "config"])
        .output()
        .ok()
        .and_then(|o| {
            String::from_utf8_lossy(&o.stdout).lines().find_map(|l| {
                let (k, v) = l.split_once('=')?;
                (k.trim() == "MaxArraySize").then(|| v.trim().parse::<usize>().ok())?
            })
        })
        .map_or(1000, |n| n.saturating_sub(1).max(1))
}

/// `'text'` for sh.
fn quoted(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

impl Executor for Slurm {
    fn execute(
        &self,
        dir: &SweepDir,
        points: &[Point],
        todo: &[usize],
        _watch: &dyn SweepWatch,
    ) -> Result<Execution, Error> {
        if todo.is_empty() {
            return Ok(Execution::Submitted(None));
        }
        let per_task = self
            .runs_per_task
            .unwrap_or_else(|| todo.len().div_ceil(max_array_tasks()))
            .max(1);
        let tasks: Vec<Vec<String>> = todo
            .chunks(per_task)
            .map(|c| c.iter().map(|&i| points[i].name.clone()).collect())
            .collect();
        std::fs::create_dir_all(slurm_dir(dir))
            .map_err(|e| format!("cannot create {}: {e}", slurm_dir(dir).display()))?;
        let k = submissions(dir)?.len();
        let resources = self.resources(points, todo, per_task);
        let mut submission = Submission {
            job_id: None,
            tasks,
            sbatch_args: self.sbatch_args.clone(),
            resources: resources.clone(),
            submitted: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
        };
        // the record first: a task may start before sbatch answers
        save_submission(dir, k, &submission)?;
        let root = std::fs::canonicalize(dir.root())
            .map_err(|e| format!("{}: {e}", dir.root().display()))?;
        let script = slurm_dir(dir).join(format!("submit-{k}.sh"));
        let text = format!(
            "#!/bin/sh\n# gdamp sweep {root}, submission {k}: array task I runs the points of \
             tasks[I] in submit-{k}.json\nexec {program} sweep {dir} --task {k}:\"$SLURM_ARRAY_TASK_ID\"\n",
            root = root.display(),
            program = quoted(&self.program.to_string_lossy()),
            dir = quoted(&root.to_string_lossy()),
        );
        write_atomic(&script, text.as_bytes())
            .map_err(|e| format!("cannot write {}: {e}", script.display()))?;
        let submitted = self.sbatch(&root, k, submission.tasks.len(), &script, &resources);
        let id = match submitted {
            Ok(id) => id,
            Err(e) => {
                // nothing was queued: no record of it either
                let _ = std::fs::remove_file(submission_path(dir, k));
                let _ = std::fs::remove_file(&script);
                return Err(e);
            }
        };
        submission.job_id = Some(id.clone());
        save_submission(dir, k, &submission)?;
        Ok(Execution::Submitted(Some(Submitted {
            job_id: id,
            tasks: submission.tasks.len(),
            runs: todo.len(),
        })))
    }

    fn queued(&self, dir: &SweepDir, names: &[&str]) -> Result<Vec<Option<Queued>>, Error> {
        queue_states(dir, names)
    }
}

impl Slurm {
    /// Submits `script` as an array of `tasks` tasks for submission `k` of the sweep in `root`;
    /// Slurm's job id.
    /// `--time` and `--mem` for every task of an array, from the cost estimates of the runs a
    /// task holds (the longest task's time, the largest run's memory, each with a margin),
    /// unless the user gave them; a queue then does not kill a task for overrunning a guess.
    fn resources(&self, points: &[Point], todo: &[usize], per_task: usize) -> Vec<String> {
        let given = |names: &[&str]| {
            self.sbatch_args.iter().any(|a| {
                names
                    .iter()
                    .any(|n| a == n || a.starts_with(&format!("{n}=")))
            })
        };
        let estimates: Vec<Estimate> = todo
            .iter()
            .map(|&i| Estimate::of(&points[i].scene, points[i].plan.max_periods()))
            .collect();
        let mut out = Vec::new();
        if !given(&["--time", "-t"]) {
            let longest = estimates
                .chunks(per_task)
                .map(|task| task.iter().map(|e| e.wall_seconds).sum::<f64>())
                .fold(0.0, f64::max);
            let minutes = (TIME_MARGIN * longest / 60.0).ceil() as u64 + TIME_SLACK_MINUTES;
            out.push(format!("--time={minutes}"));
        }
        if !given(&["--mem", "--mem-per-cpu", "--mem-per-gpu"]) {
            let largest = estimates
                .iter()
                .map(|e| e.memory.total())
                .fold(0.0, f64::max);
            let mb = (MEMORY_MARGIN * largest / 1e6).ceil() as u64 + PROCESS_MB;
            out.push(format!("--mem={mb}M"));
        }
        out
    }

    fn sbatch(
        &self,
        root: &Path,
        k: usize,
        tasks: usize,
        script: &Path,
        resources: &[String],
    ) -> Result<String, Error> {
        let name = root
            .file_name()
            .map_or("sweep".into(), |n| n.to_string_lossy().into_owned());
        let out = Command::new("sbatch")
            .arg("--parsable")
            .arg(format!("--array=0-{}", tasks - 1))
            .arg(format!("--job-name=gdamp-{name}"))
            .arg(format!(
                "--output={}",
                root.join("slurm").join(format!("{k}_%a.out")).display()
            ))
            .arg(format!("--chdir={}", std::env::current_dir()?.display()))
            .args(resources)
            .args(&self.sbatch_args)
            .arg(script)
            .output()
            .map_err(|e| format!("cannot run sbatch: {e}; is Slurm installed here?"))?;
        if !out.status.success() {
            return Err(format!(
                "sbatch refused the job array: {}",
                String::from_utf8_lossy(&out.stderr).trim()
            )
            .into());
        }
        // `ID` or `ID;CLUSTER`
        let answer = String::from_utf8_lossy(&out.stdout);
        let id = answer.trim().split(';').next().unwrap_or("").to_string();
        if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
            return Err(format!("sbatch answered '{}', not a job id", answer.trim()).into());
        }
        Ok(id)
    }
}

/// Runs array task `task` of the sweep in `dir`: each of its points that has no finished
/// result, one after another; the number run. An error is a point whose result could not be
/// saved (or a task that does not exist): the task should then fail, so Slurm says so.
pub fn run_task(dir: &Path, task: TaskId, watch: &dyn SweepWatch) -> Result<usize, Error> {
    let sweep = SweepDir::at(dir);
    let subs = submissions(&sweep)?;
    let names = subs
        .get(task.submission)
        .and_then(|s| s.tasks.get(task.index))
        .ok_or_else(|| format!("{}: there is no task {task}", dir.display()))?;
    let points = sweep.points()?;
    let mut ran = 0;
    let mut lost = Vec::new();
    for name in names {
        let point = points.iter().find(|p| &p.name == name).ok_or_else(|| {
            format!(
                "{}: task {task} names point {name}, which the sweep no longer has",
                dir.display()
            )
        })?;
        if sweep.finished(point).is_some() {
            continue;
        }
        let mut run = watch.started(point);
        let result = run_point(&sweep, point, &mut *run).map_err(|e| e.to_string());
        drop(run);
        watch.finished(point, &result);
        ran += 1;
        if let Err(e) = result {
            lost.push(e);
        }
    }
    if !lost.is_empty() {
        return Err(lost.join("; ").into());
    }
    Ok(ran)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slurm_states_parse() {
        let s = parse_states(
            "57_0|COMPLETED\n57_[3-9]|PENDING\n57_2|RUNNING\n58_1|CANCELLED by 0\n57.batch|x\n",
        );
        assert_eq!(
            s,
            [
                (("57".into(), 0), "COMPLETED".into()),
                (("57".into(), 2), "RUNNING".into()),
                (("58".into(), 1), "CANCELLED by 0".into()),
            ]
        );
        assert_eq!(queued("PENDING"), Queued::Pending);
        assert_eq!(queued("COMPLETING"), Queued::Running);
        assert_eq!(
            queued("CANCELLED by 0"),
            Queued::Failed {
                why: "CANCELLED".into()
            }
        );
        assert_eq!(
            "3:14".parse::<TaskId>(),
            Ok(TaskId {
                submission: 3,
                index: 14
            })
        );
        assert!("14"
            .parse::<TaskId>()
            .unwrap_err()
            .contains("SUBMISSION:INDEX"));
        assert_eq!(quoted("a'b"), r"'a'\''b'");
    }
}
