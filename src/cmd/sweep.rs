//! `gdamp sweep`: every combination of the `--vary` values as its own recorded run, in
//! parallel, resumable; a results table (CSV, Parquet) and a chart of eta. Keys joined by `&`
//! in one `--vary` move together (one run per value index, not their product).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use gdamp_analyze::study::{write_chart, write_results, Chart, Curve, ResultColumn};
use gdamp_record::{LogWriter, WriterOptions};
use gdamp_sim::{Scene, Simulation};

use crate::recorder::{metadata, Recorder};
use crate::scene_args::{CliResult, SceneArgs};
use crate::sweep::{self, Combo, Plan, RunResult, VaryGroup};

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
        required_unless_present = "study"
    )]
    vary: Vec<String>,
    /// A sweep file (fixtures/studies/): base scene, overrides, vary lists and run lengths;
    /// options given here come on top.
    #[arg(long, value_name = "FILE", conflicts_with = "scene")]
    study: Option<PathBuf>,
    /// Runs at once (default: the available cores).
    #[arg(long)]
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
}

pub(crate) struct Job {
    combo: Combo,
    name: String,
    scene: Scene,
    fingerprint: String,
}

impl Job {
    /// A run of `scene` (the base with `combo`'s overrides) under `plan`, named by `combo`.
    pub(crate) fn new(combo: Combo, scene: Scene, plan: &Plan) -> Job {
        let name = sweep::run_name(&combo);
        let mut resolved = scene.to_toml();
        if let Some(g) = &scene.container.geometry {
            // a mesh is part of the run: an edited file makes its results stale
            for m in &g.sources {
                resolved += &format!("# mesh {} {}\n", m.path, m.digest);
            }
        }
        let fingerprint = sweep::fingerprint(&resolved, plan);
        Job {
            combo,
            name,
            scene,
            fingerprint,
        }
    }

    /// Its result in `runs`, if finished for the same scene and plan.
    pub(crate) fn finished(&self, runs: &Path) -> Option<RunResult> {
        sweep::finished(runs, &self.name, &self.fingerprint)
    }
}

pub fn main(mut args: Args) -> CliResult {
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
    let mut jobs = Vec::new();
    for combo in sweep::expand(&varies) {
        let scene = args
            .scene
            .load_with(&sweep::overrides(&combo))
            .map_err(|e| format!("sweep point {}: {e}", sweep::overrides(&combo).join(" ")))?;
        jobs.push(Job::new(combo, scene, &plan));
    }
    let dir = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("sweep-{}", base.name)));
    let runs = dir.join("runs");

    // the model is the scene's, not the run's: a finished run's is taken afresh, so a table
    // reflects the model as it is now
    let mut results: Vec<Option<RunResult>> = jobs
        .iter()
        .map(|j| {
            j.finished(&runs).map(|mut r| {
                r.eta_quasi_particle = prediction(&j.scene);
                r
            })
        })
        .collect();
    let todo: Vec<usize> = (0..jobs.len()).filter(|&i| results[i].is_none()).collect();
    let reused = jobs.len() - todo.len();
    if args.dry_run {
        let product: Vec<String> = varies
            .iter()
            .map(|g| match g.members.len() {
                1 => format!("{} ({})", g.keys(), g.count()),
                _ => format!("{} ({} together)", g.keys(), g.count()),
            })
            .collect();
        println!("varied: {}", product.join(" x "));
        for (j, r) in jobs.iter().zip(&results) {
            let c = Simulation::constants_of(&j.scene);
            println!(
                "{}\t{}\tdt = {:.3e} s\t{:.0} steps per period",
                if r.is_some() { "finished" } else { "to run" },
                j.name,
                c.dt,
                c.steps_per_period
            );
        }
        println!(
            "{} runs ({} to run, {reused} finished), {:?}",
            jobs.len(),
            todo.len(),
            plan
        );
        return Ok(());
    }
    std::fs::create_dir_all(&runs).map_err(|e| format!("cannot create {}: {e}", runs.display()))?;
    let threads = super::job_count(args.jobs, todo.len());
    eprintln!(
        "sweep of {} runs ({} to run, {reused} already finished) with {threads} jobs -> {}",
        jobs.len(),
        todo.len(),
        dir.display()
    );
    let started = std::time::Instant::now();
    for (i, r) in run_pool(&jobs, &todo, &plan, &runs, threads) {
        results[i] = Some(r);
    }
    let results: Vec<RunResult> = results.into_iter().flatten().collect();
    let mut written = write_results(&dir, "results", &columns(&varies, &results))?;
    match chart(&args.scene, &varies, &results) {
        Some(c) => written.extend(write_chart(&dir, "eta", &c)?),
        None => eprintln!(
            "no chart: the first varied key ({}) does not take numbers",
            varies[0].first().key
        ),
    }
    print_table(&varies, &results);
    println!(
        "ran {} runs, reused {reused} finished runs, {:.1} s wall",
        todo.len(),
        started.elapsed().as_secs_f64()
    );
    for w in written {
        eprintln!("wrote {}", w.display());
    }
    Ok(())
}

/// Runs `jobs[todo]` on `threads` workers, each result saved in `runs` as it finishes (so a
/// killed pool resumes); returns (index into `jobs`, result).
pub(crate) fn run_pool(
    jobs: &[Job],
    todo: &[usize],
    plan: &Plan,
    runs: &Path,
    threads: usize,
) -> Vec<(usize, RunResult)> {
    let bar = progress_bar(todo.len() as u64 * plan.max_periods() as u64);
    let next = AtomicUsize::new(0);
    let done = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&i) = todo.get(k) else { break };
                let r = run_one(&jobs[i], plan, runs, bar.as_ref());
                if let Err(e) = sweep::save(runs, &r) {
                    eprintln!("warning: cannot write the result of {}: {e}", r.name);
                }
                let line = match &r.error {
                    None => format!(
                        "done {}: eta {} in {} periods, {:.1} s",
                        r.name,
                        opt(r.eta_mean, 4),
                        r.periods,
                        r.wall_time
                    ),
                    Some(e) => format!("failed {}: {e}", r.name),
                };
                match &bar {
                    Some(b) => b.println(line),
                    None => eprintln!("{line}"),
                }
                done.lock().expect("no worker panics").push((i, r));
            });
        }
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    done.into_inner().expect("no worker panics")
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

fn progress_bar(len: u64) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() || len == 0 {
        return None;
    }
    let bar = indicatif::ProgressBar::new(len);
    let style = indicatif::ProgressStyle::with_template(
        "{bar:30} {pos}/{len} periods | {elapsed} | ETA {eta}",
    )
    .expect("static template");
    bar.set_style(style);
    Some(bar)
}

/// Runs and records one combination; a failure is a result, not an error.
fn run_one(job: &Job, plan: &Plan, runs: &Path, bar: Option<&indicatif::ProgressBar>) -> RunResult {
    let log = sweep::log_path(runs, &job.name);
    let mut r = RunResult {
        name: job.name.clone(),
        values: job.combo.clone(),
        fingerprint: job.fingerprint.clone(),
        status: "ok".into(),
        log: log
            .strip_prefix(runs.parent().unwrap_or(runs))
            .unwrap_or(&log)
            .display()
            .to_string(),
        ..RunResult::default()
    };
    let started = std::time::Instant::now();
    let mut eff = Vec::new();
    let outcome = record(job, plan, &log, bar, &mut r, &mut eff);
    r.wall_time = started.elapsed().as_secs_f64();
    if let Some(b) = bar {
        // a run that stopped early gives back the periods it did not need
        b.inc(plan.max_periods().saturating_sub(r.periods) as u64);
    }
    if let Err(e) = outcome {
        r.status = "failed".into();
        r.error = Some(e.to_string());
        if let Some(se) = e.downcast_ref::<gdamp_sim::SimError>() {
            r.error_kind = Some(se.kind().into());
            r.suggested_dt = se.suggested_dt();
        }
    }
    // eta from the engine's exact per-period values (the log's analysis can miss the last
    // period when its end falls between /wall samples), steady part as `gdamp analyze` finds it
    if let Some(s) = gdamp_analyze::steady::detect(&eff) {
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
            }
            Err(e) => {
                r.error.get_or_insert_with(|| format!("analysis: {e}"));
            }
        }
    }
    r.eta_quasi_particle = prediction(&job.scene);
    r
}

fn record(
    job: &Job,
    plan: &Plan,
    log: &Path,
    bar: Option<&indicatif::ProgressBar>,
    r: &mut RunResult,
    eff: &mut Vec<f64>,
) -> Result<(), Box<dyn std::error::Error>> {
    let mut sim = Simulation::new(&job.scene)?;
    r.dt = sim.dt();
    // a log without a result is a killed run's: it is redone from the start
    let writer = LogWriter::create(log, WriterOptions::default())?;
    let sampling = sim.sampling();
    let mut recorder = Recorder::new(writer, &sampling);
    recorder.writer.write_metadata(&metadata(&sim, None))?;
    let mut outcome = Ok(());
    while !plan.done(eff) {
        if let Err(e) = sim.run_periods(1, &sampling, &mut recorder) {
            outcome = Err(e);
            break;
        }
        eff.extend(recorder.periods.last().map(|p| p.efficiency));
        if let Some(b) = bar {
            b.inc(1);
        }
    }
    r.periods = eff.len() as u32;
    r.steps = sim.step_index();
    let Recorder { writer, .. } = recorder;
    writer.finish()?;
    Ok(outcome?)
}

/// The quasi-particle model's eta for the scene alone (as `gdamp predict`; a multicomponent
/// damper's combines its cavities'), if it applies.
fn prediction(scene: &Scene) -> Option<f64> {
    super::predict::model(scene, gdamp_analyze::quasi::DEFAULT_PACKING)
        .ok()?
        .eta()
}

fn columns(varies: &[VaryGroup], results: &[RunResult]) -> Vec<ResultColumn> {
    let mut cols = Vec::new();
    for (k, v) in sweep::all_keys(varies).into_iter().enumerate() {
        let vals: Vec<&str> = results.iter().map(|r| r.values[k].1.as_str()).collect();
        let nums: Option<Vec<f64>> = vals.iter().map(|s| s.parse().ok()).collect();
        cols.push(match nums {
            Some(n) => ResultColumn::F64(v.key.clone(), n.into_iter().map(Some).collect()),
            None => ResultColumn::Str(
                v.key.clone(),
                vals.iter().map(|s| Some(s.to_string())).collect(),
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
        s("status", |r| Some(r.status.clone())),
        f("eta_mean", |r| r.eta_mean),
        f("eta_std", |r| r.eta_std),
        f("eta_stderr", |r| r.eta_stderr),
        u("steady_from", |r| r.steady_from.map(u64::from)),
        s("regime", |r| r.regime.clone()),
        f("regime_confidence", |r| r.regime_confidence),
        f("eta_quasi_particle", |r| r.eta_quasi_particle),
        f("eta_model_measured_gap", |r| r.eta_model_measured_gap),
        u("periods", |r| Some(r.periods.into())),
        u("steps", |r| Some(r.steps)),
        f("wall_time_s", |r| Some(r.wall_time)),
        f("dt", |r| Some(r.dt)),
        s("error_kind", |r| r.error_kind.clone()),
        f("suggested_dt", |r| r.suggested_dt),
        s("error", |r| r.error.clone()),
        s("log", |r| Some(r.log.clone())),
    ]);
    cols
}

/// Eta against the first key, one curve per value of the other groups, with the
/// quasi-particle model (from the scene) dashed beside each. When the first group co-varies
/// several keys, its first key is the x axis and the others move with it along each curve.
fn chart(scene: &SceneArgs, varies: &[VaryGroup], results: &[RunResult]) -> Option<Chart> {
    let xv = varies[0].first();
    // the pairs of the first group come first in every result's values
    let along = varies[0].members.len();
    let xs: Vec<f64> = xv
        .values
        .iter()
        .map(|v| v.parse().ok())
        .collect::<Option<_>>()?;
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let mut groups: Vec<(Combo, Vec<&RunResult>)> = Vec::new();
    for r in results {
        let rest: Combo = r.values[along..].to_vec();
        match groups.iter_mut().find(|g| g.0 == rest) {
            Some(g) => g.1.push(r),
            None => groups.push((rest, vec![r])),
        }
    }
    let mut curves = Vec::new();
    for (rest, rs) in &groups {
        let label = if rest.is_empty() {
            "simulated (bars: std)".to_string()
        } else {
            sweep::overrides(rest).join(", ")
        };
        curves.push(Curve {
            label,
            points: rs
                .iter()
                .filter_map(|r| {
                    let x: f64 = r.values[0].1.parse().ok()?;
                    Some((x, r.eta_mean?, r.eta_std))
                })
                .collect(),
            model: false,
        });
    }
    // the model curve, densely between the swept ends, for each group; keys that move with x
    // are known only at the swept points, so there the model is drawn through those
    let key = &xv.key;
    for (rest, rs) in &groups {
        let points: Vec<(f64, f64, Option<f64>)> = if along > 1 {
            let mut p: Vec<(f64, f64, Option<f64>)> = rs
                .iter()
                .filter_map(|r| Some((r.values[0].1.parse().ok()?, r.eta_quasi_particle?, None)))
                .collect();
            p.sort_by(|a, b| a.0.total_cmp(&b.0));
            p
        } else {
            (0..=80)
                .filter_map(|i| {
                    let f = i as f64 / 80.0;
                    let x = if xv.log && lo > 0.0 {
                        (lo.ln() + f * (hi.ln() - lo.ln())).exp()
                    } else {
                        lo + f * (hi - lo)
                    };
                    let mut o = sweep::overrides(rest);
                    o.push(format!("{key}={}", sweep::number_text(x)));
                    let s = scene.load_with(&o).ok()?;
                    Some((x, prediction(&s)?, None))
                })
                .collect()
        };
        if points.is_empty() {
            continue;
        }
        // the model ignores most keys (friction, restitution): one curve where they agree
        if let Some(same) = curves
            .iter_mut()
            .find(|c: &&mut Curve| c.model && c.points == points)
        {
            same.label = "quasi-particle model (packing 0.60)".into();
            continue;
        }
        let label = if rest.is_empty() {
            "quasi-particle model (packing 0.60)".to_string()
        } else {
            format!("model, {}", sweep::overrides(rest).join(", "))
        };
        curves.push(Curve {
            label,
            points,
            model: true,
        });
    }
    let with: Vec<&str> = varies[0].members[1..]
        .iter()
        .map(|v| v.key.as_str())
        .collect();
    Some(Chart {
        title: if with.is_empty() {
            format!("eta against {key}")
        } else {
            format!("eta against {key} (with {})", with.join(", "))
        },
        x_label: key.clone(),
        y_label: "eta (steady mean)".into(),
        log_x: xv.log,
        log_y: false,
        curves,
        marks: Vec::new(),
        legend_top: false,
    })
}

fn print_table(varies: &[VaryGroup], results: &[RunResult]) {
    let mut head: Vec<String> = sweep::all_keys(varies)
        .iter()
        .map(|v| v.key.clone())
        .collect();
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
                None => r.status.clone(),
            },
        ]);
        println!("{}", row.join("\t"));
    }
}
