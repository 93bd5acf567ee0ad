//! `gdamp sweep`: every combination of the `--vary` values as its own recorded run, in
//! parallel, resumable; a results table (CSV, Parquet) and a chart of eta. Keys joined by `&`
//! in one `--vary` move together (one run per value index, not their product).

mod cluster;
mod report;

use std::path::{Path, PathBuf};

use gdamp_run::estimate::{preflight_sweep, unfinished};
use gdamp_run::plan::{self, Plan, VaryGroup};
use gdamp_run::slurm::TaskId;
use gdamp_run::{Executor, Local, SweepDir};
use serde::{Deserialize, Serialize};

use crate::progress::Lines;
use crate::scene_args::{CliResult, CostArgs, SceneArgs};
use cluster::{collect, run_task, slurm_executor};
use report::{dry_run, report};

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

/// `DIR/command.json`: the sweep's scene and varied keys, for the chart of `--collect`.
#[derive(Serialize, Deserialize)]
pub struct SweepCommand {
    pub scene: Option<PathBuf>,
    pub set: Vec<String>,
    pub mesh_base: Option<PathBuf>,
    pub vary: Vec<String>,
}

impl SweepCommand {
    pub fn scene_args(&self) -> SceneArgs {
        SceneArgs {
            scene: self.scene.clone(),
            set: self.set.clone(),
            mesh_base: self.mesh_base.clone(),
        }
    }
}

pub fn main(mut args: Args) -> CliResult {
    if args.collect || args.task.is_some() {
        // the positional argument is the sweep directory here, not a scene
        let dir = args
            .scene
            .scene
            .take()
            .or(args.output.take())
            .ok_or("give the sweep directory: gdamp sweep DIR --collect (or --task K:I)")?;
        if let Some(task) = args.task {
            return run_task(&dir, task);
        }
        return collect(&args, &dir);
    }
    if let Some(path) = args.study.clone() {
        apply_study(&mut args, &path)?;
    }
    let varies: Vec<VaryGroup> = args
        .vary
        .iter()
        .map(|s| plan::parse_group(s))
        .collect::<Result<_, _>>()?;
    plan::check_varies(&varies)?;
    let base = args.scene.load()?;
    let plan = Plan::from_flags(
        args.periods,
        args.until_steady,
        args.min_periods,
        args.max_periods,
        base.time.periods,
    )?;
    let load =
        |o: &[String]| -> Result<gdamp_sim::Scene, gdamp_run::Error> { args.scene.load_with(o) };
    // every scene is resolved before anything runs: a bad value stops the sweep at once
    let points = gdamp_run::sweep::points(&varies, &load, &plan)?;
    let dir = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("sweep-{}", base.name)));
    if args.dry_run {
        return dry_run(&varies, &points, &dir, &plan);
    }
    let command = SweepCommand {
        scene: args.scene.scene.as_ref().map(absolute),
        set: args.scene.set.clone(),
        mesh_base: args.scene.mesh_base.as_ref().map(absolute),
        vary: args.vary.clone(),
    };
    let found = SweepDir::at(&dir).results(&points);
    let todo = found.iter().filter(|r| r.is_none()).count();
    let jobs = if args.slurm {
        1
    } else {
        Local::new(args.jobs).threads(todo)
    };
    let slurm = if args.slurm {
        Some(slurm_executor(&args, &SweepDir::at(&dir))?)
    } else {
        None
    };
    let estimate = preflight_sweep(
        unfinished(&points, &found),
        jobs,
        &dir,
        args.cost.limit(),
        args.slurm,
        true,
    )?;
    eprint!("{}", estimate.render(jobs));
    let executor: Box<dyn Executor> = if let Some(slurm) = slurm {
        eprintln!(
            "sweep of {} runs ({todo} without a result, {} finished) on Slurm -> {}",
            points.len(),
            points.len() - todo,
            dir.display()
        );
        Box::new(slurm)
    } else {
        let local = Local::new(args.jobs);
        eprintln!(
            "sweep of {} runs ({todo} to run, {} already finished) with {} jobs -> {}",
            points.len(),
            points.len() - todo,
            local.threads(todo),
            dir.display()
        );
        Box::new(local)
    };
    let watch = if args.slurm {
        Lines {
            bars: None,
            per_period: false,
        }
    } else {
        Lines::for_terminal(todo as u64 * plan.max_periods() as u64)
    };
    let started = std::time::Instant::now();
    let outcome = gdamp_run::sweep::run(&dir, &points, executor.as_ref(), &watch)?;
    if let Some(b) = &watch.bars {
        b.overall.finish_and_clear();
    }
    let text = serde_json::to_string_pretty(&command)?;
    gdamp_run::sweep::write_atomic(&dir.join("command.json"), text.as_bytes())?;
    report(&dir, &points, &outcome, Some(&command), started)
}

fn absolute(p: &PathBuf) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.clone())
}

/// Fills what the command line leaves open from a study file.
fn apply_study(args: &mut Args, path: &Path) -> CliResult {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read study {}: {e}", path.display()))?;
    let study = plan::Study::from_toml(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    if !study.question.is_empty() {
        eprintln!("{}: {}", path.display(), study.question.trim());
    }
    let here = path.parent().unwrap_or(Path::new("."));
    args.scene.scene = study.scene.as_ref().map(|s| here.join(s));
    args.scene.mesh_base = Some(here.to_path_buf());
    let mut set = study.set.clone();
    set.append(&mut args.scene.set);
    args.scene.set = set;
    let mut vary = study.vary.clone();
    vary.append(&mut args.vary);
    args.vary = vary;
    if args.periods.is_none() && args.until_steady.is_none() {
        args.periods = study.periods;
        args.until_steady = study.until_steady;
        if args.until_steady.is_some() {
            args.min_periods = study.min_periods.unwrap_or(args.min_periods);
            args.max_periods = args.max_periods.or(study.max_periods);
        }
    }
    if args.output.is_none() {
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned());
        args.output = stem.map(|s| PathBuf::from(format!("sweep-{s}")));
    }
    Ok(())
}
