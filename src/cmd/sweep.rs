//! `gdamp sweep`: every combination of the `--vary` values as its own recorded run, in
//! parallel, resumable; a results table (CSV, Parquet) and a chart of eta. Keys joined by `&`
//! in one `--vary` move together (one run per value index, not their product).

use std::path::PathBuf;

use gdamp_run::progress::Lines;
use gdamp_run::slurm::{self, TaskId};
use gdamp_run::sweep_command::{SweepCommand, SweepRequest};
use gdamp_run::sweep_report::{dry_run, Console};
use gdamp_run::sweep_run::{collect_sweep, run_sweep, Executing};

use crate::scene_args::{CliResult, CostArgs, SceneArgs};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// A key and its values: KEY=V1,V2,... or KEY=START..STOP:N (N values) or
    /// KEY=START..STOP:Nlog (log-spaced). Repeat for more keys; every combination runs.
    /// Keys joined by '&' vary together: "KEY=VALUES & KEY=VALUES".
    ///
    /// In such a group the i-th run takes the i-th value of every key, so each key needs the
    /// same number of values (quote the group for the shell: '&' is special there). The
    /// group combines with the other --vary options like a single key; the first key of the
    /// first --vary is the chart's x axis. E.g. particle number at constant mass:
    /// --vary "particles.count=250,507,1000 & particles.radius=0.0025315,0.002,0.0015948"
    #[arg(
        long = "vary",
        value_name = "KEY=VALUES[ & KEY=VALUES...]",
        required_unless_present_any = ["study", "collect", "task"]
    )]
    vary: Vec<String>,
    /// A sweep file (fixtures/studies/): base scene, overrides, vary lists and run lengths;
    /// options given here come on top.
    #[arg(long, value_name = "FILE", conflicts_with = "scene")]
    study: Option<PathBuf>,
    /// Runs at once (default: the available cores).
    #[arg(long, conflicts_with = "slurm")]
    jobs: Option<usize>,
    /// Directory for the logs, the results table and the chart (default: sweep-SCENE).
    #[arg(short = 'o', long = "output")]
    output: Option<PathBuf>,
    /// Drive periods per run (default: the scene's time.periods).
    #[arg(long, conflicts_with = "until_steady")]
    periods: Option<u32>,
    /// Stop each run once the standard error of its steady eta is <= TOL.
    #[arg(long, value_name = "TOL")]
    until_steady: Option<f64>,
    /// With --until-steady: fewest periods per run.
    #[arg(long, default_value_t = 4, requires = "until_steady")]
    min_periods: u32,
    /// With --until-steady: most periods per run (default: the scene's time.periods).
    #[arg(long, requires = "until_steady")]
    max_periods: Option<u32>,
    /// Resolve every scene and list the runs (finished or to run), run nothing.
    #[arg(long)]
    dry_run: bool,
    /// Submit the runs to Slurm as one job array (sbatch --array) and return; run the same
    /// command again, or `gdamp sweep DIR --collect`, to gather the results and resubmit
    /// what failed.
    #[arg(long)]
    slurm: bool,
    /// An option for sbatch, as it is (repeat for more): --slurm-arg=--partition=short
    /// --slurm-arg=--time=02:00:00 --slurm-arg=--account=proj.
    #[arg(long, value_name = "ARG", allow_hyphen_values = true)]
    slurm_arg: Vec<String>,
    /// Runs per Slurm array task (default: one, or as many as keep the array within the
    /// cluster's MaxArraySize); a task runs its runs one after another.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    runs_per_task: Option<u32>,
    /// `gdamp sweep DIR --collect`: gather the results of the sweep in DIR, count its runs by
    /// state (done, running, pending, failed) and resubmit to Slurm what failed or is missing.
    #[arg(long, conflicts_with_all = ["vary", "study", "set", "dry_run"])]
    collect: bool,
    /// `gdamp sweep DIR --task K:I`: run array task I of Slurm submission K of the sweep in
    /// DIR (what the job array's tasks call).
    #[arg(long, value_name = "K:I", conflicts_with_all = ["vary", "study", "set", "dry_run", "collect", "slurm"])]
    task: Option<TaskId>,
    #[command(flatten)]
    cost: CostArgs,
}

/// The report's answer on stdout, its notes on stderr.
const CONSOLE: Console = Console {
    out: &|line| println!("{line}"),
    note: &|line| eprintln!("{line}"),
};

pub fn main(mut args: Args) -> CliResult {
    let runs_per_task = args.runs_per_task.map(|n| n as usize);
    if args.collect || args.task.is_some() {
        // the positional argument is the sweep directory here, not a scene
        let dir = args
            .scene
            .scene
            .take()
            .or(args.output.take())
            .ok_or("give the sweep directory: gdamp sweep DIR --collect (or --task K:I)")?;
        if let Some(task) = args.task {
            let ran = slurm::run_task(&dir, task, &Lines::plain(true))?;
            eprintln!("task {task} of {}: ran {ran} runs", dir.display());
            return Ok(());
        }
        let (slurm, sbatch_args) = (args.slurm, &args.slurm_arg);
        return collect_sweep(&dir, slurm, sbatch_args, runs_per_task, &CONSOLE);
    }
    let mut request = SweepRequest {
        command: SweepCommand {
            source: args.scene.source(),
            vary: args.vary.clone(),
        },
        periods: args.periods,
        until_steady: args.until_steady,
        min_periods: args.min_periods,
        max_periods: args.max_periods,
        output: args.output.clone(),
    };
    if let Some(path) = &args.study {
        request.apply_study(path, &|line| eprintln!("{line}"))?;
    }
    let sweep = request.resolve()?;
    if args.dry_run {
        print!("{}", dry_run(&sweep));
        return Ok(());
    }
    let on = if args.slurm {
        Executing::Slurm {
            sbatch_args: args.slurm_arg.clone(),
            runs_per_task,
        }
    } else {
        Executing::Here { jobs: args.jobs }
    };
    let command = request.command.absolute();
    run_sweep(&sweep, &command, &on, args.cost.limit(), &CONSOLE)
}
