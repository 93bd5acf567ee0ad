//! `gdamp run`: simulate a scene, record it, print the efficiency of every period.

use std::path::PathBuf;

use gdamp_run::estimate::{explain_failure, preflight, render, Estimating as _};
use gdamp_run::progress::RunProgress;
use gdamp_run::resume::{default_log, resume_point};
use gdamp_run::{record, Plan};
use gdamp_sim::Simulation;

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
    if args.resume.is_some() && (args.scene.scene.is_some() || !args.scene.set.is_empty()) {
        return Err("--resume takes the scene from the log; leave out SCENE and --set".into());
    }
    let (scene, snapshot) = match &args.resume {
        Some(log) => {
            let (scene, snapshot) = resume_point(log, &|w| eprintln!("warning: {w}"))?;
            (scene, Some(snapshot))
        }
        None => (args.scene.load()?, None),
    };
    let periods = args.periods.unwrap_or(scene.time.periods);
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| default_log(&scene, args.resume.as_deref()));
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
    let mut sim = match &snapshot {
        Some(snapshot) => Simulation::resume(&scene, snapshot)?,
        None => Simulation::new(&scene)?,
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
    let mut watch = RunProgress::for_terminal(&sim, periods);
    let resumed_from = args.resume.as_ref().map(|log| log.display().to_string());
    let recording = record(
        &mut sim,
        &Plan::Periods(periods),
        &output,
        resumed_from.as_deref(),
        &mut watch,
    )?;
    watch.finish();
    print!("{}", recording.periods_table());
    println!("{}", recording.summary(&output));
    if let Some(e) = recording.failure {
        return Err(explain_failure(&scene, e));
    }
    Ok(())
}
