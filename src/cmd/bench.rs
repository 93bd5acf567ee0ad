//! `gdamp bench`: microseconds per step on a scene from a formed state; with `--record`, also
//! what recording the run costs (`gdamp_run::bench`).

use gdamp_run::bench::{run, BenchOptions, Form};

use crate::scene_args::{CliResult, SceneArgs};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// Steps to time.
    #[arg(long, default_value_t = 200_000)]
    steps: u64,
    /// Drive periods to form the state first (at the scene's own time step).
    #[arg(long, default_value_t = 1.0)]
    form_periods: f64,
    /// Simulated seconds to form the state first, instead of --form-periods (a scene that is
    /// not driven has no natural period).
    #[arg(long, value_name = "SECONDS", conflicts_with = "form_periods")]
    form_time: Option<f64>,
    /// Override a scene value while forming only, e.g. --form-set material.restitution=0.3 to
    /// settle a layer sooner; the timed runs use the scene without these (the formed positions
    /// and velocities carry over, contact histories do not).
    #[arg(long = "form-set", value_name = "KEY=VALUE")]
    form_set: Vec<String>,
    /// Time on each of these thread counts from the one formed state, e.g. --threads 1,2 (the
    /// repetitions alternate between them; one line, or JSON object, per count). Without it,
    /// the timed runs use rayon's global pool: RAYON_NUM_THREADS threads, else one per core.
    #[arg(long, value_delimiter = ',', value_parser = clap::value_parser!(u32).range(1..))]
    threads: Vec<u32>,
    /// Repetitions of the timed run (the best is reported).
    #[arg(long, default_value_t = 3)]
    repeat: u32,
    /// Also time whole drive periods from the formed state twice, plain and recorded to a
    /// temporary log at the scene's output rates, and report the overhead of recording
    /// (t_recorded / t_plain - 1, from the thread's CPU time, so that other processes on the
    /// machine do not count; wall-clock figures too) and the log size per period.
    #[arg(long)]
    record: bool,
    /// Drive periods per timed run with --record.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    record_periods: u32,
    #[arg(long)]
    json: bool,
}

pub fn main(args: Args) -> CliResult {
    let scene = args.scene.load()?;
    let forming = if args.form_set.is_empty() {
        scene.clone()
    } else {
        args.scene
            .load_with(&args.form_set)
            .map_err(|e| format!("the forming scene (--form-set): {e}"))?
    };
    let options = BenchOptions {
        steps: args.steps,
        form: match args.form_time {
            Some(t) => Form::Seconds(t),
            None => Form::Periods(args.form_periods),
        },
        threads: args.threads.clone(),
        repeat: args.repeat,
        record_periods: args.record.then_some(args.record_periods),
    };
    for line in run(&scene, &forming, &options)?.lines(args.json) {
        println!("{line}");
    }
    Ok(())
}
