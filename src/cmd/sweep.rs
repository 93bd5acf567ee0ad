//! `gdamp sweep`: every combination of the `--vary` values as its own recorded run, in
//! parallel, resumable; a results table (CSV, Parquet) and a chart of eta. Keys joined by `&`
//! in one `--vary` move together (one run per value index, not their product).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use gdamp_analyze::study::write_chart;
use gdamp_run::plan::{self as sweep, Plan, VaryGroup};
use gdamp_run::record::{Unwatched, Watch};
use gdamp_run::slurm::{self, TaskId};
use gdamp_run::sweep::{Execution, Outcome, Point, Quiet, RunState, SweepWatch};
use gdamp_run::{Executor, Local, RunResult, Slurm, SweepDir};
use gdamp_sim::observer::PeriodSummary;
use gdamp_sim::Simulation;
use serde::{Deserialize, Serialize};

use crate::scene_args::{CliResult, CostArgs, SceneArgs};
use gdamp_run::estimate::{preflight_sweep, unfinished};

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
struct SweepCommand {
    scene: Option<PathBuf>,
    set: Vec<String>,
    mesh_base: Option<PathBuf>,
    vary: Vec<String>,
}

impl SweepCommand {
    fn scene_args(&self) -> SceneArgs {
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
        .map(|s| sweep::parse_group(s))
        .collect::<Result<_, _>>()?;
    sweep::check_varies(&varies)?;
    let base = args.scene.load()?;
    let plan = match args.until_steady {
        Some(tol) => {
            if !(tol.is_finite() && tol > 0.0) {
                return Err(format!("--until-steady {tol}: give a positive standard error").into());
            }
            let max = args.max_periods.unwrap_or(base.time.periods);
            if max < args.min_periods {
                return Err(format!(
                    "--max-periods {max} is below --min-periods {}",
                    args.min_periods
                )
                .into());
            }
            Plan::UntilSteady {
                tol,
                min: args.min_periods,
                max,
            }
        }
        None => Plan::Periods(args.periods.unwrap_or(base.time.periods)),
    };
    if plan.max_periods() == 0 {
        return Err("a sweep run needs at least one period".into());
    }
    // every scene is resolved before anything runs: a bad value stops the sweep at once
    let mut points = Vec::new();
    for combo in sweep::expand(&varies) {
        let scene = args
            .scene
            .load_with(&sweep::overrides(&combo))
            .map_err(|e| format!("sweep point {}: {e}", sweep::overrides(&combo).join(" ")))?;
        points.push(Point::new(
            sweep::run_name(&combo),
            combo,
            scene,
            plan.clone(),
        ));
    }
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

/// The Slurm executor: this gdamp runs the tasks; sbatch options from the command line, else
/// those of the sweep's last submission.
fn slurm_executor(args: &Args, dir: &SweepDir) -> CliResult<Slurm> {
    let sbatch_args = if args.slurm_arg.is_empty() {
        slurm::submissions(dir)?
            .last()
            .map(|s| s.sbatch_args.clone())
            .unwrap_or_default()
    } else {
        args.slurm_arg.clone()
    };
    let program = std::env::current_exe()
        .map_err(|e| format!("cannot tell where this gdamp is, for the tasks: {e}"))?;
    Slurm::new(program, sbatch_args, args.runs_per_task.map(|n| n as usize))
}

/// `--collect`: the points as planned in DIR; resubmitted to Slurm where they failed, if the
/// sweep went there.
fn collect(args: &Args, dir: &Path) -> CliResult {
    let sweep = SweepDir::at(dir);
    let points = sweep.points()?;
    let command: Option<SweepCommand> = std::fs::read_to_string(dir.join("command.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    let started = std::time::Instant::now();
    let outcome = if args.slurm || !slurm::submissions(&sweep)?.is_empty() {
        gdamp_run::sweep::run(dir, &points, &slurm_executor(args, &sweep)?, &Quiet)?
    } else {
        // a local sweep: count, run nothing
        Outcome {
            results: sweep.results(&points),
            found: gdamp_run::sweep::states(&sweep, &points)?,
            started: 0,
            execution: Execution::Ran,
        }
    };
    report(dir, &points, &outcome, command.as_ref(), started)
}

/// `--task K:I`, in a Slurm job: the task's runs, a line each on stderr (the task's output).
fn run_task(dir: &Path, task: TaskId) -> CliResult {
    let watch = Lines {
        bars: None,
        per_period: true,
    };
    let ran = slurm::run_task(dir, task, &watch)?;
    eprintln!("task {task} of {}: ran {ran} runs", dir.display());
    Ok(())
}

/// Counts by state, the table and chart of what finished, and what is left to do.
fn report(
    dir: &Path,
    points: &[Point],
    outcome: &Outcome,
    command: Option<&SweepCommand>,
    started: std::time::Instant,
) -> CliResult {
    let results = outcome.finished();
    let on_slurm = !matches!(outcome.execution, Execution::Ran)
        || outcome
            .found
            .iter()
            .any(|(s, _)| !matches!(s, RunState::Done | RunState::Missing));
    let mut written = Vec::new();
    if !results.is_empty() {
        written = SweepDir::at(dir).write_table(&results)?;
        let varies: Option<Vec<VaryGroup>> =
            command.and_then(|c| c.vary.iter().map(|s| sweep::parse_group(s).ok()).collect());
        match (&varies, command) {
            (Some(v), Some(c)) => match gdamp_run::chart::eta_chart(
                &|o: &[String]| c.scene_args().load_with(o).ok(),
                v,
                &results,
            ) {
                Some(ch) => written.extend(write_chart(dir, "eta", &ch)?),
                None => eprintln!(
                    "no chart: the first varied key ({}) does not take numbers",
                    v[0].first().key
                ),
            },
            _ => eprintln!("no chart: {} has no command.json", dir.display()),
        }
        print_table(&results);
    }
    if on_slurm {
        let counts: Vec<String> = RunState::ALL
            .iter()
            .filter(|&&s| s != RunState::Unknown || outcome.count(s) > 0)
            .map(|&s| format!("{} {}", outcome.count(s), s.name()))
            .collect();
        println!("runs: {}", counts.join(", "));
        for (p, (state, why)) in points.iter().zip(&outcome.found) {
            if let (RunState::Failed, Some(why)) = (state, why) {
                eprintln!("failed {}: {why}", p.name);
            }
        }
    }
    match &outcome.execution {
        Execution::Submitted(Some(s)) => println!(
            "submitted job {} ({} array tasks for {} runs); gdamp sweep {} --collect when it ends",
            s.job_id,
            s.tasks,
            s.runs,
            dir.display()
        ),
        Execution::Submitted(None) => {}
        Execution::Ran => println!(
            "ran {} runs, reused {} finished runs, {:.1} s wall",
            outcome.started,
            outcome.reused(),
            started.elapsed().as_secs_f64()
        ),
    }
    for w in written {
        eprintln!("wrote {}", w.display());
    }
    let without = outcome.results.iter().filter(|r| r.is_none()).count();
    // runs given to this machine's threads that still have no result were lost here
    let lost = outcome
        .results
        .iter()
        .zip(&outcome.found)
        .filter(|(r, (state, _))| r.is_none() && state.to_run())
        .count();
    if matches!(outcome.execution, Execution::Ran) && outcome.started > 0 && lost > 0 {
        return Err(format!(
            "{lost} runs have no result (see the messages above); rerun the command to retry them"
        )
        .into());
    }
    if without == 0 {
        if on_slurm {
            println!("all {} runs done", outcome.results.len());
        }
    } else if on_slurm {
        println!(
            "{without} runs to go: gdamp sweep {} --collect to gather them",
            dir.display()
        );
    } else {
        println!(
            "{without} runs have no result: rerun the sweep command to run them here, or add --slurm"
        );
    }
    Ok(())
}

/// Lists the runs, finished or to run, and runs nothing.
fn dry_run(varies: &[VaryGroup], points: &[Point], dir: &Path, plan: &Plan) -> CliResult {
    let finished = SweepDir::at(dir).results(points);
    let product: Vec<String> = varies
        .iter()
        .map(|g| match g.members.len() {
            1 => format!("{} ({})", g.keys(), g.count()),
            _ => format!("{} ({} together)", g.keys(), g.count()),
        })
        .collect();
    println!("varied: {}", product.join(" x "));
    for (p, r) in points.iter().zip(&finished) {
        let c = Simulation::constants_of(&p.scene);
        println!(
            "{}\t{}\tdt = {:.3e} s\t{:.0} steps per period",
            if r.is_some() { "finished" } else { "to run" },
            p.name,
            c.dt,
            c.steps_per_period
        );
    }
    let reused = finished.iter().flatten().count();
    println!(
        "{} runs ({} to run, {reused} finished), {:?}",
        points.len(),
        points.len() - reused,
        plan
    );
    Ok(())
}

/// Fills what the command line leaves open from a study file.
fn apply_study(args: &mut Args, path: &Path) -> CliResult {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read study {}: {e}", path.display()))?;
    let study = sweep::Study::from_toml(&text).map_err(|e| format!("{}: {e}", path.display()))?;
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

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map(|v| format!("{v:.digits$}"))
        .unwrap_or_else(|| "-".into())
}

/// The sweep's progress on a terminal: a bar per running run above one over every period to
/// run; a line per finished run either way (and, in a Slurm task, per period).
struct Lines {
    bars: Option<Bars>,
    /// A line per period too: a Slurm task's output, where no one watches a bar.
    per_period: bool,
}

struct Bars {
    multi: indicatif::MultiProgress,
    overall: indicatif::ProgressBar,
}

impl Lines {
    /// Bars when stderr is a terminal and there are `periods` to run.
    fn for_terminal(periods: u64) -> Lines {
        let bars = (std::io::stderr().is_terminal() && periods > 0).then(|| {
            let multi = indicatif::MultiProgress::new();
            let overall = multi.add(indicatif::ProgressBar::new(periods));
            overall.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix:>24.bold} {bar:20} {pos}/{len} periods, {elapsed}, ETA {eta}",
                )
                .expect("static template"),
            );
            overall.set_prefix("sweep");
            Bars { multi, overall }
        });
        Lines {
            bars,
            per_period: false,
        }
    }

    fn line(&self, text: String) {
        match &self.bars {
            Some(b) => {
                let _ = b.multi.println(text);
            }
            None => eprintln!("{text}"),
        }
    }
}

/// A run's values (its name where it has none) in at most 24 characters: the end, which
/// tells runs apart.
fn short_name(point: &Point) -> String {
    let text = if point.values.is_empty() {
        point.name.clone()
    } else {
        let v: Vec<&str> = point.values.iter().map(|(_, v)| v.as_str()).collect();
        v.join(" ")
    };
    let n = text.chars().count();
    if n <= 24 {
        return text;
    }
    let tail: String = text.chars().skip(n - 23).collect();
    format!("…{tail}")
}

/// One run's bar (steps), and the overall bar moved a period at a time; the run's bar goes
/// when the run ends.
struct RunBar<'a> {
    bars: &'a Bars,
    bar: indicatif::ProgressBar,
}

impl Watch for RunBar<'_> {
    fn steps(&mut self, step: u64, end: u64) {
        self.bar.set_length(end);
        self.bar.set_position(step);
    }

    fn period(&mut self, p: &PeriodSummary) {
        self.bars.overall.inc(1);
        self.bar
            .set_message(format!("period {} eta {:.4}", p.index + 1, p.efficiency));
    }
}

impl Drop for RunBar<'_> {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
        self.bars.multi.remove(&self.bar);
    }
}

/// A line per period flushed to the log.
struct PeriodLines<'a> {
    name: &'a str,
}

impl Watch for PeriodLines<'_> {
    fn period(&mut self, p: &PeriodSummary) {
        eprintln!(
            "{}: period {} ends at t = {} s: eta {:.4} (flushed to the log)",
            self.name, p.index, p.t_end, p.efficiency
        );
    }
}

impl SweepWatch for Lines {
    fn started<'a>(&'a self, point: &'a Point) -> Box<dyn Watch + 'a> {
        if let Some(bars) = &self.bars {
            let bar = bars
                .multi
                .insert_before(&bars.overall, indicatif::ProgressBar::new(1));
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix:>24} {bar:20} {percent:>3}% {msg} ETA {eta}",
                )
                .expect("static template"),
            );
            bar.set_prefix(short_name(point));
            return Box::new(RunBar { bars, bar });
        }
        if self.per_period {
            eprintln!("start {}", point.name);
            return Box::new(PeriodLines { name: &point.name });
        }
        Box::new(Unwatched)
    }

    fn finished(&self, point: &Point, result: &Result<RunResult, String>) {
        let line = match result {
            Ok(r) => {
                if let Some(b) = &self.bars {
                    // a run that stopped early gives back the periods it did not need
                    b.overall
                        .inc(point.plan.max_periods().saturating_sub(r.periods) as u64);
                }
                match &r.error {
                    None => format!(
                        "done {}: eta {} in {} periods, {:.1} s",
                        r.name,
                        opt(r.eta_mean, 4),
                        r.periods,
                        r.wall_time
                    ),
                    Some(e) => format!("failed {}: {e}", r.name),
                }
            }
            Err(e) => format!("lost {}: {e}", point.name),
        };
        self.line(line);
    }
}

fn print_table(results: &[RunResult]) {
    let mut head: Vec<String> = results
        .first()
        .map(|r| r.values.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    head.extend(
        [
            "eta_mean", "eta_std", "regime", "eta_qp", "periods", "wall_s", "status",
        ]
        .map(String::from),
    );
    println!("{}", head.join("\t"));
    for r in results {
        let mut row: Vec<String> = r.values.iter().map(|(_, v)| v.clone()).collect();
        row.extend([
            opt(r.eta_mean, 4),
            opt(r.eta_std, 4),
            r.regime.clone().unwrap_or_else(|| "-".into()),
            opt(r.eta_quasi_particle, 4),
            r.periods.to_string(),
            format!("{:.1}", r.wall_time),
            match &r.error_kind {
                Some(k) => format!("failed ({k})"),
                None => r.status.name().into(),
            },
        ]);
        println!("{}", row.join("\t"));
    }
}
