//! Engine speed (`gdamp bench`): microseconds per step on a scene from a formed state, on one
//! or several thread counts; and what recording a run costs.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use gdamp_record::{LogWriter, WriterOptions};
use gdamp_sim::energy::EnergySample;
use gdamp_sim::engine::State;
use gdamp_sim::observer::{Frame, NoObserver, ObserverError, PeriodSummary, WallSample};
use gdamp_sim::snapshot::Snapshot;
use gdamp_sim::{Observer, Sampling, Scene, Simulation};

use crate::recorder::{metadata, Recorder};
use crate::Error;

/// How long the state is formed before timing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Form {
    Periods(f64),
    /// Simulated seconds (a scene that is not driven has no natural period).
    Seconds(f64),
}

/// What to time.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchOptions {
    pub steps: u64,
    pub form: Form,
    /// Thread counts to time on (empty: rayon's global pool).
    pub threads: Vec<u32>,
    pub repeat: u32,
    /// Also time whole periods plain and recorded, this many each (None: not).
    pub record_periods: Option<u32>,
}

/// What a bench measured.
pub struct Bench {
    pub particles: usize,
    pub steps: u64,
    pub dt: f64,
    pub form_steps: u64,
    pub form_dt: f64,
    pub form_wall: f64,
    pub contacts: u32,
    pub wall_contacts: u32,
    pub timings: Vec<Timing>,
    pub record: Option<RecordCost>,
}

/// Forms the state with `forming` (the scene, or it with the forming overrides), then times
/// `scene` from it.
pub fn run(scene: &Scene, forming: &Scene, args: &BenchOptions) -> Result<Bench, Error> {
    let dt = Simulation::constants_of(scene).dt;
    // form the state (collected granulate, contacts) at the forming scene's own step: a
    // coarser one can be unstable for the scene (then the forming run stops with the engine's
    // error)
    let mut sim = Simulation::new(forming)?;
    let form_steps = match args.form {
        Form::Seconds(t) if !(t.is_finite() && t >= 0.0) => {
            return Err(format!("--form-time {t} is not a time >= 0 in s").into())
        }
        Form::Seconds(t) => (t / sim.dt()).round() as u64,
        Form::Periods(p) if !(p.is_finite() && p >= 0.0) => {
            return Err(format!("--form-periods {p} is not a number >= 0").into())
        }
        Form::Periods(p) => (p * sim.constants().steps_per_period) as u64,
    };
    let form_dt = sim.dt();
    let t0 = Instant::now();
    sim.steps(form_steps)?;
    let form_wall = t0.elapsed().as_secs_f64();
    // the timed runs start at t = 0 with the container where it starts (the sine's at the
    // origin, a spring's at its release amplitude): carry the grains over where they are
    // relative to the container, so each stays in its cavity
    let mut origin = gdamp_sim::Vec3::zeros();
    origin[forming.drive.axis.index()] = sim.wall_sample().position;
    let start = gdamp_sim::Vec3::from(scene.initial_centre());
    let spring = scene.spring().is_some();
    let state = State {
        positions: sim
            .positions()
            .iter()
            .map(|x| {
                if spring {
                    x - origin + start
                } else {
                    x - origin
                }
            })
            .collect(),
        velocities: sim.velocities().to_vec(),
        angular_velocities: sim.angular_velocities().to_vec(),
    };
    // a pool per thread count asked for (None: the global pool)
    let pools: Vec<Option<rayon::ThreadPool>> = if args.threads.is_empty() {
        vec![None]
    } else {
        args.threads
            .iter()
            .map(|&t| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t as usize)
                    .build()
                    .map(Some)
                    .map_err(|e| format!("cannot start {t} threads: {e}"))
            })
            .collect::<Result<_, _>>()?
    };
    let mut timings: Vec<Timing> = pools
        .iter()
        .map(|pool| Timing {
            threads: pool
                .as_ref()
                .map_or_else(rayon::current_num_threads, |p| p.current_num_threads()),
            best: f64::INFINITY,
            contacts_at_end: 0,
            pairs: 0,
        })
        .collect();
    let mut formed = None;
    for _ in 0..args.repeat.max(1) {
        for (pool, timing) in pools.iter().zip(&mut timings) {
            // on a pool's thread: its errors travel as text
            let mut run = || -> Result<(), String> {
                let mut sim =
                    Simulation::with_state(scene, state.clone()).map_err(|e| e.to_string())?;
                // the formed state's contacts, as the timed scene sees them
                let e = sim.energy();
                formed.get_or_insert((e.contacts, e.wall_contacts));
                let t0 = std::time::Instant::now();
                sim.steps(args.steps).map_err(|e| e.to_string())?;
                timing.best = timing.best.min(t0.elapsed().as_secs_f64());
                timing.contacts_at_end = sim.energy().contacts + sim.energy().wall_contacts;
                timing.pairs = sim.neighbour_pairs().len();
                Ok(())
            };
            match pool {
                Some(pool) => pool.install(run)?,
                None => run()?,
            }
        }
    }
    let (formed_contacts, formed_wall_contacts) = formed.unwrap_or_default();
    let record = match args.record_periods {
        Some(periods) => Some(record_cost(scene, &state, periods, args.repeat.max(1))?),
        None => None,
    };
    Ok(Bench {
        particles: scene.particles.count,
        steps: args.steps,
        dt,
        form_steps,
        form_dt,
        form_wall,
        contacts: formed_contacts,
        wall_contacts: formed_wall_contacts,
        timings,
        record,
    })
}

impl Bench {
    /// One line (or JSON object) per thread count, and the recording's cost.
    pub fn lines(&self, json: bool) -> Vec<String> {
        let (n, steps, dt) = (self.particles as f64, self.steps, self.dt);
        let (form_steps, form_dt, form_wall) = (self.form_steps, self.form_dt, self.form_wall);
        let (formed_contacts, formed_wall_contacts) = (self.contacts, self.wall_contacts);
        // each contact between two grains is one for each
        let contacts_per_grain = 2.0 * formed_contacts as f64 / n;
        let wall_contacts_per_grain = formed_wall_contacts as f64 / n;
        let mut lines = Vec::new();
        for t in &self.timings {
            let us_per_step = t.best * 1e6 / steps as f64;
            let particle_steps = n * steps as f64 / t.best;
            let (contacts, pairs, threads) = (t.contacts_at_end, t.pairs, t.threads);
            if json {
                let mut out = serde_json::json!({"particles": self.particles, "steps": steps, "dt": dt,
                "us_per_step": us_per_step, "particle_steps_per_s": particle_steps, "contacts_at_end": contacts, "listed_pairs": pairs,
                "threads": threads, "form_steps": form_steps, "form_dt": form_dt, "form_wall_s": form_wall,
                "contacts": formed_contacts, "wall_contacts": formed_wall_contacts,
                "contacts_per_grain": contacts_per_grain, "wall_contacts_per_grain": wall_contacts_per_grain});
                if let Some(r) = &self.record {
                    out["record"] = r.json();
                }
                lines.push(out.to_string());
            } else {
                lines.push(format!(
                "gdamp_us_per_step={us_per_step:.3} particle_steps_per_s={particle_steps:.3e} particles={} steps={} dt={dt:e} contacts_at_end={contacts} listed_pairs={pairs} \
                 threads={threads} contacts_per_grain={contacts_per_grain:.3} wall_contacts_per_grain={wall_contacts_per_grain:.3} form_steps={form_steps} form_dt={form_dt:e} form_wall_s={form_wall:.1}",
                self.particles, steps
            ));
            }
        }
        if let (Some(r), false) = (&self.record, json) {
            lines.push(r.text());
        }
        lines
    }
}

/// The timed runs on one pool of threads.
pub struct Timing {
    pub threads: usize,
    /// Fastest run, s.
    pub best: f64,
    pub contacts_at_end: u32,
    pub pairs: usize,
}

/// Plain and recorded runs of the same periods from the same state.
pub struct RecordCost {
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

    pub fn json(&self) -> serde_json::Value {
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

    pub fn text(&self) -> String {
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
    use crate::threads::thread_cpu_time;
    let (c0, t0) = (thread_cpu_time(), Instant::now());
    let r = f();
    let wall = t0.elapsed().as_secs_f64();
    let cpu = c0.zip(thread_cpu_time()).map(|(a, b)| b - a);
    (r, wall, cpu)
}

/// Times `periods` drive periods from `state`, plain (no samples) and recorded at the scene's
/// output rates, `repeat` times each, alternating which goes first.
fn record_cost(
    scene: &Scene,
    state: &State,
    periods: u32,
    repeat: u32,
) -> Result<RecordCost, Error> {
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
        cpu_time: crate::threads::thread_cpu_time().is_some(),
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
                .write_metadata(&metadata(&sim, None).to_map())?;
            let (outcome, wall, cpu) = timed(|| -> Result<_, Error> {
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
