//! `gdamp bench`: microseconds per step on a scene from a formed state; with `--record`, also
//! what recording the run costs.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use gdamp_record::{LogWriter, WriterOptions};
use gdamp_sim::energy::EnergySample;
use gdamp_sim::engine::State;
use gdamp_sim::observer::{Frame, NoObserver, ObserverError, PeriodSummary, WallSample};
use gdamp_sim::snapshot::Snapshot;
use gdamp_sim::{Observer, Sampling, Scene, Simulation};

use crate::recorder::{metadata, Recorder};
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
    let dt = Simulation::constants_of(&scene).dt;
    // form the state (collected granulate, contacts) at the scene's own step: a coarser one
    // can be unstable for the scene (then the forming run stops with the engine's error)
    let mut sim = Simulation::new(&scene)?;
    let form_steps = (args.form_periods * sim.constants().steps_per_period) as u64;
    sim.steps(form_steps)?;
    let state = State {
        positions: sim.positions().to_vec(),
        velocities: sim.velocities().to_vec(),
        angular_velocities: sim.angular_velocities().to_vec(),
    };
    let mut best = f64::INFINITY;
    let mut contacts = 0;
    let mut pairs = 0;
    for _ in 0..args.repeat.max(1) {
        let mut sim = Simulation::with_state(&scene, state.clone())?;
        let t0 = std::time::Instant::now();
        sim.steps(args.steps)?;
        best = best.min(t0.elapsed().as_secs_f64());
        contacts = sim.energy().contacts + sim.energy().wall_contacts;
        pairs = sim.neighbour_pairs().len();
    }
    let n = scene.particles.count as f64;
    let us_per_step = best * 1e6 / args.steps as f64;
    let particle_steps = n * args.steps as f64 / best;
    let record = if args.record {
        Some(record_cost(
            &scene,
            &state,
            args.record_periods,
            args.repeat.max(1),
        )?)
    } else {
        None
    };
    if args.json {
        let mut out = serde_json::json!({"particles": scene.particles.count, "steps": args.steps, "dt": dt,
            "us_per_step": us_per_step, "particle_steps_per_s": particle_steps, "contacts_at_end": contacts, "listed_pairs": pairs});
        if let Some(r) = &record {
            out["record"] = r.json();
        }
        println!("{out}");
    } else {
        println!(
            "gdamp_us_per_step={us_per_step:.3} particle_steps_per_s={particle_steps:.3e} particles={} steps={} dt={dt:e} contacts_at_end={contacts} listed_pairs={pairs}",
            scene.particles.count, args.steps
        );
        if let Some(r) = &record {
            println!("{}", r.text());
        }
    }
    Ok(())
}

/// Plain and recorded runs of the same periods from the same state.
struct RecordCost {
    periods: u32,
    steps: u64,
    sampling: Sampling,
    /// CPU seconds of the simulating thread per repetition, in the order run (wall seconds
    /// where the CPU time cannot be read).
    plain: Vec<f64>,
    recorded: Vec<f64>,
    /// Wall-clock seconds per repetition.
    plain_wall: Vec<f64>,
    recorded_wall: Vec<f64>,
    cpu_time: bool,
    /// Seconds inside the recorder's calls, per repetition (the rest of the overhead is the
    /// engine preparing samples: energies, full-step velocities, snapshots).
    in_recorder: Vec<f64>,
    log_bytes: u64,
    payload_bytes: u64,
    messages: u64,
}

impl RecordCost {
    fn best(v: &[f64]) -> f64 {
        v.iter().copied().fold(f64::INFINITY, f64::min)
    }
    /// Overhead from the best plain and best recorded times.
    fn overhead(&self) -> f64 {
        Self::best(&self.recorded) / Self::best(&self.plain) - 1.0
    }
    fn overhead_wall(&self) -> f64 {
        Self::best(&self.recorded_wall) / Self::best(&self.plain_wall) - 1.0
    }
    /// Overhead of each repetition's pair (run back to back), sorted.
    fn paired(&self) -> Vec<f64> {
        let mut r: Vec<f64> = self
            .recorded
            .iter()
            .zip(&self.plain)
            .map(|(r, p)| r / p - 1.0)
            .collect();
        r.sort_by(f64::total_cmp);
        r
    }
    /// Share of the recorded runs' wall time spent inside the recorder (best repetition): the
    /// writer's cost measured within one run, so load from other processes cancels.
    fn in_recorder_fraction(&self) -> f64 {
        self.in_recorder
            .iter()
            .zip(&self.recorded_wall)
            .map(|(r, w)| r / w)
            .fold(f64::INFINITY, f64::min)
    }
    fn bytes_per_period(&self) -> f64 {
        self.log_bytes as f64 / self.periods as f64
    }

    fn json(&self) -> serde_json::Value {
        let paired = self.paired();
        serde_json::json!({
            "periods": self.periods,
            "steps": self.steps,
            "wall_every": self.sampling.wall_every,
            "frame_every": self.sampling.frame_every,
            "energy_every": self.sampling.energy_every,
            "snapshot_every_periods": self.sampling.snapshot_every_periods,
            "clock": if self.cpu_time { "thread_cpu" } else { "wall" },
            "t_plain": Self::best(&self.plain),
            "t_recorded": Self::best(&self.recorded),
            "record_overhead": self.overhead(),
            "record_overhead_paired_min": paired[0],
            "record_overhead_paired_median": paired[paired.len() / 2],
            "record_overhead_paired_max": paired[paired.len() - 1],
            "t_plain_all": self.plain,
            "t_recorded_all": self.recorded,
            "t_plain_wall": Self::best(&self.plain_wall),
            "t_recorded_wall": Self::best(&self.recorded_wall),
            "record_overhead_wall": self.overhead_wall(),
            "t_plain_wall_all": self.plain_wall,
            "t_recorded_wall_all": self.recorded_wall,
            "t_in_recorder": Self::best(&self.in_recorder),
            "in_recorder_fraction": self.in_recorder_fraction(),
            "log_bytes": self.log_bytes,
            "bytes_per_period": self.bytes_per_period(),
            "payload_bytes": self.payload_bytes,
            "messages": self.messages,
        })
    }

    fn text(&self) -> String {
        let paired = self.paired();
        format!(
            "record_overhead={:.4} (paired {:.4} .. {:.4}, median {:.4}, {} clock) t_plain={:.3}s t_recorded={:.3}s \
             record_overhead_wall={:.4} t_in_recorder={:.3}s ({:.4} of the recorded time) periods={} bytes_per_period={:.0} messages={}",
            self.overhead(),
            paired[0],
            paired[paired.len() - 1],
            paired[paired.len() / 2],
            if self.cpu_time { "thread CPU" } else { "wall" },
            Self::best(&self.plain),
            Self::best(&self.recorded),
            self.overhead_wall(),
            Self::best(&self.in_recorder),
            self.in_recorder_fraction(),
            self.periods,
            self.bytes_per_period(),
            self.messages
        )
    }
}

/// Wall and (if readable) thread CPU seconds of `f`.
fn timed<R>(f: impl FnOnce() -> R) -> (R, f64, Option<f64>) {
    use super::thread_cpu_time;
    let (c0, t0) = (thread_cpu_time(), Instant::now());
    let r = f();
    let wall = t0.elapsed().as_secs_f64();
    let cpu = c0.zip(thread_cpu_time()).map(|(a, b)| b - a);
    (r, wall, cpu)
}

/// Times `periods` drive periods from `state`, plain (no samples) and recorded at the scene's
/// output rates, `repeat` times each, alternating which goes first.
fn record_cost(scene: &Scene, state: &State, periods: u32, repeat: u32) -> CliResult<RecordCost> {
    let log = TempLog(
        std::env::temp_dir().join(format!("gdamp-bench-record-{}.mcap", std::process::id())),
    );
    let mut cost = RecordCost {
        periods,
        steps: 0,
        sampling: Sampling::default(),
        plain: Vec::new(),
        recorded: Vec::new(),
        plain_wall: Vec::new(),
        recorded_wall: Vec::new(),
        cpu_time: super::thread_cpu_time().is_some(),
        in_recorder: Vec::new(),
        log_bytes: 0,
        payload_bytes: 0,
        messages: 0,
    };
    let cpu_or_wall = |cpu: Option<f64>, wall: f64| cpu.unwrap_or(wall);
    for rep in 0..repeat {
        for recorded in [rep % 2 == 1, rep % 2 == 0] {
            let mut sim = Simulation::with_state(scene, state.clone())?;
            if !recorded {
                let (r, wall, cpu) = timed(|| {
                    sim.run_periods(periods as u64, &Sampling::default(), &mut NoObserver)
                });
                r?;
                cost.plain.push(cpu_or_wall(cpu, wall));
                cost.plain_wall.push(wall);
                continue;
            }
            let sampling = sim.sampling();
            let writer = LogWriter::create(&log.0, WriterOptions::default())?;
            let mut recorder = Timed {
                inner: Recorder::new(writer, &sampling),
                spent: Duration::ZERO,
            };
            recorder
                .inner
                .writer
                .write_metadata(&metadata(&sim, None))?;
            let (outcome, wall, cpu) = timed(|| -> CliResult<_> {
                sim.run_periods(periods as u64, &sampling, &mut recorder)?;
                // the summary at the end is part of the cost
                let t0 = Instant::now();
                let stats = recorder.inner.writer.finish()?;
                Ok((stats, recorder.spent + t0.elapsed()))
            });
            let (stats, spent) = outcome?;
            cost.recorded.push(cpu_or_wall(cpu, wall));
            cost.recorded_wall.push(wall);
            cost.in_recorder.push(spent.as_secs_f64());
            cost.sampling = sampling;
            cost.steps = sim.step_index();
            cost.log_bytes = stats.bytes;
            cost.payload_bytes = stats.payload_bytes;
            cost.messages = stats.messages.values().sum();
        }
    }
    Ok(cost)
}

/// A temporary log, removed when dropped.
struct TempLog(PathBuf);

impl Drop for TempLog {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(Path::new(&self.0));
    }
}

/// An observer that measures the time spent inside another.
struct Timed<O> {
    inner: O,
    spent: Duration,
}

impl<O: Observer> Timed<O> {
    fn time<R>(&mut self, f: impl FnOnce(&mut O) -> R) -> R {
        let t0 = Instant::now();
        let r = f(&mut self.inner);
        self.spent += t0.elapsed();
        r
    }
}

impl<O: Observer> Observer for Timed<O> {
    fn wall(&mut self, s: &WallSample) -> Result<(), ObserverError> {
        self.time(|o| o.wall(s))
    }
    fn frame(&mut self, f: &Frame<'_>) -> Result<(), ObserverError> {
        self.time(|o| o.frame(f))
    }
    fn energy(&mut self, e: &EnergySample) -> Result<(), ObserverError> {
        self.time(|o| o.energy(e))
    }
    fn period(&mut self, p: &PeriodSummary) -> Result<(), ObserverError> {
        self.time(|o| o.period(p))
    }
    fn snapshot(&mut self, s: &Snapshot) -> Result<(), ObserverError> {
        self.time(|o| o.snapshot(s))
    }
    fn progress(&mut self, step: u64, end: u64) {
        self.inner.progress(step, end)
    }
}
