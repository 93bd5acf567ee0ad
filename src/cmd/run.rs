//! `gdamp run`: simulate a scene, record it, print the efficiency of every period.

use std::io::IsTerminal;
use std::path::PathBuf;

use gdamp_record::LogReader;
use gdamp_run::recorder::snapshot_from_message;
use gdamp_run::{record, Plan, Watch};
use gdamp_scene::RunMetadata;
use gdamp_sim::observer::PeriodSummary;
use gdamp_sim::{Scene, Simulation};

use gdamp_run::estimate::{explain_failure, preflight, render, Estimating as _};

use crate::scene_args::{CliResult, CostArgs, SceneArgs};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// Drive periods to run (default: the scene's time.periods).
    #[arg(long)]
    periods: Option<u32>,
    /// Log file to write (default: the scene's name with .mcap).
    #[arg(short = 'o', long = "output")]
    output: Option<PathBuf>,
    /// Continue the run recorded in this log from its last snapshot, into a new log.
    #[arg(long, value_name = "LOG")]
    resume: Option<PathBuf>,
    /// Overwrite the output log if it exists.
    #[arg(long)]
    force: bool,
    #[command(flatten)]
    cost: CostArgs,
}

pub fn main(args: Args) -> CliResult {
    let (scene, resumed) = match &args.resume {
        Some(log) => {
            let (scene, snapshot) = resume_point(&args, log)?;
            (scene, Some((log, snapshot)))
        }
        None => (args.scene.load()?, None),
    };
    let periods = args.periods.unwrap_or(scene.time.periods);
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(&scene, args.resume.as_ref()));
    if output.exists() && !args.force {
        return Err(format!(
            "{} exists; choose another -o FILE or pass --force to overwrite it",
            output.display()
        )
        .into());
    }
    // known before anything is allocated: a run the machine cannot hold is refused here
    let estimate = preflight(&scene, periods, Some(&output), args.cost.limit())?;
    eprint!("{}", render(&estimate, &estimate.drivers(&scene)));
    let (mut sim, resumed_from) = match resumed {
        Some((log, snapshot)) => (
            Simulation::resume(&scene, &snapshot)?,
            Some(log.display().to_string()),
        ),
        None => (Simulation::new(&scene)?, None),
    };
    let c = sim.constants();
    eprintln!(
        "{}: {} particles, {} model, dt = {:.3e} s (dt/tau_H = {:.4}), {periods} periods -> {}",
        scene.name,
        scene.particles.count,
        scene.contact.model.name(),
        c.dt,
        c.dt_over_hertz_time,
        output.display()
    );
    let mut watch = Progress {
        bar: progress_bar(&sim, periods),
    };
    let recording = record(
        &mut sim,
        &Plan::Periods(periods),
        &output,
        resumed_from.as_deref(),
        &mut watch,
    )?;
    if let Some(bar) = watch.bar.take() {
        bar.finish_and_clear();
    }
    print_periods(&recording.periods);
    println!(
        "log {} ({:.1} MB), {:.1} s wall, {:.2} us/step",
        output.display(),
        recording.log_bytes as f64 / 1e6,
        recording.wall_time,
        recording.wall_time * 1e6 / (recording.steps.max(1)) as f64
    );
    if let Some(e) = recording.failure {
        return Err(explain_failure(&scene, e));
    }
    Ok(())
}

/// A progress bar on a terminal; else a line per period flushed to the log.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
}

impl Watch for Progress {
    fn steps(&mut self, step: u64, end: u64) {
        if let Some(bar) = &self.bar {
            bar.set_length(end);
            bar.set_position(step);
        }
    }

    fn period(&mut self, p: &PeriodSummary) {
        if self.bar.is_none() {
            // stderr may be gone (a closed pipe): the run goes on regardless
            use std::io::Write as _;
            let _ = writeln!(
                std::io::stderr(),
                "period {} ends at t = {} s: eta {:.4} (flushed to the log)",
                p.index,
                p.t_end,
                p.efficiency
            );
        }
    }
}

/// The scene a log recorded and its last snapshot, checked against the mesh files as they are now.
fn resume_point(args: &Args, log: &PathBuf) -> CliResult<(Scene, gdamp_sim::snapshot::Snapshot)> {
    if args.scene.scene.is_some() || !args.scene.set.is_empty() {
        return Err("--resume takes the scene from the log; leave out SCENE and --set".into());
    }
    let reader = LogReader::open(log)?;
    if let Some(r) = reader.recovery() {
        eprintln!(
            "warning: {} is incomplete; resuming from the last snapshot it holds; {r}",
            log.display()
        );
    }
    let meta = reader
        .metadata()
        .ok_or_else(|| {
            format!(
                "{} has no gdamp scene metadata; it was not written by gdamp run",
                log.display()
            )
        })
        .and_then(|m| RunMetadata::from_map(m).map_err(|e| format!("{}: {e}", log.display())))?;
    // re-read as a scene to run now: checked against today's ranges
    let mut scene = Scene::from_toml(&meta.scene_toml)?;
    scene.load_mesh_files()?;
    if let Some(g) = &scene.container.geometry {
        // the log names its meshes by path: resuming with a changed file would be another run
        if !meta.same_meshes(&g.sources) {
            let json = |s: &[gdamp_scene::geometry::MeshSource]| {
                serde_json::to_string(s).unwrap_or_default()
            };
            return Err(format!(
                "{}: the mesh files differ from the ones the run used (logged: {}; now: {}); restore them to resume",
                log.display(),
                meta.meshes.as_deref().map_or("none".into(), json),
                json(&g.sources)
            )
            .into());
        }
    }
    let snapshot = reader.last_snapshot()?.ok_or_else(|| {
        format!(
            "{} holds no snapshot to resume from (output.snapshots_per_period = 0?)",
            log.display()
        )
    })?;
    let snapshot =
        snapshot_from_message(&snapshot).map_err(|e| format!("{}: {e}", log.display()))?;
    Ok((scene, snapshot))
}

fn default_output(scene: &Scene, resumed: Option<&PathBuf>) -> PathBuf {
    match resumed {
        Some(log) => {
            let stem = log
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| scene.name.clone());
            log.with_file_name(format!("{stem}-continued.mcap"))
        }
        None => PathBuf::from(format!("{}.mcap", scene.name)),
    }
}

fn progress_bar(sim: &Simulation, periods: u32) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let spp = sim.constants().steps_per_period;
    let dt = sim.dt();
    let bar = indicatif::ProgressBar::new((periods as f64 * spp) as u64);
    let style = indicatif::ProgressStyle::with_template(
        "{bar:30} period {msg} | {human_pos}/{human_len} steps | {per_sec} | ETA {eta}",
    )
    .expect("static template");
    bar.set_style(style.with_key(
        "msg",
        move |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
            let step = s.pos() as f64;
            let _ = write!(w, "{:.2} (t = {:.4} s)", step / spp, step * dt);
        },
    ));
    Some(bar)
}

fn print_periods(periods: &[PeriodSummary]) {
    if periods.is_empty() {
        return;
    }
    println!(
        "{:>6} {:>10} {:>10} {:>12} {:>10}",
        "period", "t_start", "t_end", "E_diss [J]", "eta"
    );
    for p in periods {
        println!(
            "{:>6} {:>10.4} {:>10.4} {:>12.5e} {:>10.4}",
            p.index, p.t_start, p.t_end, p.work, p.efficiency
        );
    }
    let tail = &periods[periods.len() / 2..];
    let mean = tail.iter().map(|p| p.efficiency).sum::<f64>() / tail.len() as f64;
    println!("mean eta over the last {} periods: {mean:.4}", tail.len());
}
