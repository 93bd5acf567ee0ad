//! `gdamp converge`: the scene at a ladder of time steps with both contact models, cost against
//! error (`gdamp_run::converge`).

use std::path::PathBuf;

use gdamp_run::converge::{render, write, Ladder, LADDER};
use gdamp_run::threads::job_count;

use crate::scene_args::{CliResult, CostArgs, SceneArgs};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    cost: CostArgs,
    /// Directory for converge.csv/.parquet and the chart (default: converge-SCENE).
    #[arg(short = 'o', long = "output")]
    output: Option<PathBuf>,
    /// Drive periods per run (default: the scene's time.periods).
    #[arg(long)]
    periods: Option<u32>,
    /// Time steps as fractions of the Hertz contact time (default: 1/3 .. 1/200, 12 steps).
    #[arg(long, value_delimiter = ',', value_name = "F1,F2,...")]
    fractions: Vec<f64>,
    /// Runs at once (default: the available cores).
    #[arg(long)]
    jobs: Option<usize>,
}

pub fn main(args: Args) -> CliResult {
    let base = args.scene.load()?;
    let periods = args.periods.unwrap_or(base.time.periods).max(1);
    let fractions = if args.fractions.is_empty() {
        LADDER.to_vec()
    } else {
        args.fractions.clone()
    };
    let ladder = Ladder::new(&base, &fractions)?;
    let dir = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("converge-{}", base.name)));
    let threads = job_count(args.jobs, ladder.rungs.len());
    let names = ladder.names();
    let runs = names
        .iter()
        .zip(&ladder.rungs)
        .map(|(n, (s, _))| (n.as_str(), s, periods));
    let estimate =
        gdamp_run::estimate::preflight_sweep(runs, threads, &dir, args.cost.limit(), false, false)?;
    eprint!("{}", estimate.render(threads));
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    eprintln!(
        "{}: {} time steps x 2 models, {periods} periods each, {threads} jobs -> {}",
        base.name,
        fractions.len(),
        dir.display()
    );
    let points = ladder.run(threads, periods, &|p| {
        eprintln!(
            "{} dt = tau_H/{:.0}: {} ({:.2} s per period, {:.2} of CPU)",
            p.model,
            1.0 / p.fraction,
            if p.finished() {
                "finished"
            } else {
                p.status.name()
            },
            p.cost,
            p.cpu_cost
        )
    });
    let written = write(&dir, &base.name, &points)?;
    print!("{}", render(&points));
    for w in written {
        eprintln!("wrote {}", w.display());
    }
    Ok(())
}
