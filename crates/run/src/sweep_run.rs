//! `gdamp sweep` as its command asks: the cost checked before anything runs, the points without
//! a result run here (watched by bars on a terminal) or handed to Slurm as one job array, the
//! command kept in the directory, and the report; or, `--collect`, a sweep's results gathered.

use std::path::Path;

use crate::estimate::{preflight_sweep, TimeLimit};
use crate::progress::Lines;
use crate::slurm::{submissions, Slurm};
use crate::sweep::unfinished;
use crate::sweep::{run, states, Execution, Executor, Outcome, Quiet, SweepDir};
use crate::sweep_command::{Sweep, SweepCommand};
use crate::sweep_report::{report, Console};
use crate::{Error, Local};

/// Where a sweep's runs go.
pub enum Executing {
    /// This machine's threads, at most `jobs` (None: the available cores).
    Here { jobs: Option<usize> },
    /// A Slurm job array: [`Slurm::for_sweep`] with these.
    Slurm {
        sbatch_args: Vec<String>,
        runs_per_task: Option<usize>,
    },
}

/// Runs the points of `sweep` without a result `on` threads here or on Slurm, once their
/// estimated cost fits `limit`; keeps `command` in the sweep's directory and reports on
/// `console` (the estimate and what runs where among its notes).
pub fn run_sweep(
    sweep: &Sweep,
    command: &SweepCommand,
    on: &Executing,
    limit: TimeLimit,
    console: &Console,
) -> Result<(), Error> {
    let (points, dir) = (&sweep.points, &sweep.dir);
    let found = SweepDir::at(dir).results(points);
    let todo = found.iter().filter(|r| r.is_none()).count();
    let (local, slurm) = match on {
        Executing::Here { jobs } => (Local::new(*jobs), None),
        Executing::Slurm {
            sbatch_args,
            runs_per_task,
        } => {
            let slurm = Slurm::for_sweep(&SweepDir::at(dir), sbatch_args, *runs_per_task)?;
            (Local::new(None), Some(slurm))
        }
    };
    let jobs = if slurm.is_some() {
        1
    } else {
        local.threads(todo)
    };
    let runs = unfinished(points, &found);
    let mut estimate = preflight_sweep(runs, jobs, dir, limit, slurm.is_some(), true)?;
    estimate.fewest_periods = Some(sweep.plan.min_periods());
    let note = console.note;
    note(estimate.render(jobs).trim_end_matches('\n'));
    let (finished, to) = (points.len() - todo, dir.display());
    let (executor, watch): (Box<dyn Executor>, _) = match slurm {
        Some(slurm) => {
            note(&format!(
                "sweep of {} runs ({todo} without a result, {finished} finished) on Slurm -> {to}",
                points.len(),
            ));
            (Box::new(slurm), Lines::plain(false))
        }
        None => {
            note(&format!(
                "sweep of {} runs ({todo} to run, {finished} already finished) with {jobs} jobs -> {to}",
                points.len(),
            ));
            let periods = todo as u64 * sweep.plan.max_periods() as u64;
            (Box::new(local), Lines::for_terminal(periods))
        }
    };
    let started = std::time::Instant::now();
    let outcome = run(dir, points, executor.as_ref(), &watch)?;
    watch.finish();
    command.write(dir)?;
    report(dir, points, &outcome, Some(command), started, console)
}

/// `--collect`: the points as planned in `dir`, where they stand, reported on `console`; on
/// Slurm (the sweep went there, or `slurm` asks) what failed or is missing resubmitted by
/// [`Slurm::for_sweep`] with `sbatch_args` and `runs_per_task`; a local sweep counted, nothing
/// run.
pub fn collect_sweep(
    dir: &Path,
    slurm: bool,
    sbatch_args: &[String],
    runs_per_task: Option<usize>,
    console: &Console,
) -> Result<(), Error> {
    let sweep = SweepDir::at(dir);
    let points = sweep.points()?;
    let command = SweepCommand::read(dir);
    let started = std::time::Instant::now();
    let outcome = if slurm || !submissions(&sweep)?.is_empty() {
        let executor = Slurm::for_sweep(&sweep, sbatch_args, runs_per_task)?;
        run(dir, &points, &executor, &Quiet)?
    } else {
        Outcome {
            results: sweep.results(&points),
            found: states(&sweep, &points, &Local::new(None))?,
            started: 0,
            execution: Execution::Ran,
        }
    };
    report(dir, &points, &outcome, command.as_ref(), started, console)
}
