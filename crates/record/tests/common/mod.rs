//! A synthetic run (no physics: plausible numbers with the shapes of the real ones), written
//! through [`LogWriter`] exactly as the engine's recorder would, with everything it wrote kept
//! for comparison. Shared by the tests and the `write_demo` example.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::Path;

use gdamp_record::*;

/// Sizes of the synthetic run.
#[derive(Clone, Copy, Debug)]
pub struct Demo {
    pub particles: usize,
    pub periods: u32,
    pub frequency: f64,
    pub dt: f64,
    pub wall_per_period: u64,
    pub frames_per_period: u64,
    /// One energy sample every this many wall samples (at the same step).
    pub energy_every_wall: u64,
}

impl Demo {
    /// The seed scene's sizes at default rates.
    pub fn seed() -> Demo {
        Demo {
            particles: 507,
            periods: 2,
            frequency: 5.0,
            dt: 1e-7,
            wall_per_period: 2000,
            frames_per_period: 100,
            energy_every_wall: 10,
        }
    }

    /// Small enough for tests that reopen the log hundreds of times.
    pub fn small() -> Demo {
        Demo {
            particles: 40,
            periods: 3,
            frequency: 5.0,
            dt: 1e-7,
            wall_per_period: 200,
            frames_per_period: 10,
            energy_every_wall: 10,
        }
    }
}

/// What was written, in order.
#[derive(Default)]
pub struct Written {
    pub wall: Vec<WallSample>,
    pub frames: Vec<ParticleFrame>,
    pub energy: Vec<EnergySample>,
    pub periods: Vec<PeriodSummary>,
    pub snapshots: Vec<Snapshot>,
    pub metadata: BTreeMap<String, String>,
    /// After each flush: (file length, messages written so far on /wall, /particles, /energy,
    /// /period, /snapshot).
    pub flushes: Vec<(u64, [usize; 5])>,
}

impl Written {
    pub fn counts(&self) -> [usize; 5] {
        [
            self.wall.len(),
            self.frames.len(),
            self.energy.len(),
            self.periods.len(),
            self.snapshots.len(),
        ]
    }
}

/// xorshift64*: deterministic numbers in [0, 1).
pub struct Rng(u64);
impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.max(1))
    }
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

pub const BOX: [f64; 3] = [0.05, 0.05, 0.05];
pub const RADIUS: f64 = 0.002;
pub const AMPLITUDE: f64 = 0.0128;

/// Writes the synthetic run to `path`; returns what it wrote and the writer's stats.
pub fn write_demo(path: &Path, demo: Demo, options: WriterOptions) -> (Written, LogStats) {
    let mut log = LogWriter::create(path, options).expect("create log");
    let mut w = Written::default();
    let w_drive = 2.0 * std::f64::consts::PI * demo.frequency;
    let steps_per_period = (1.0 / demo.frequency / demo.dt).round() as u64;
    let wall_every = steps_per_period / demo.wall_per_period;
    let frame_every = steps_per_period / demo.frames_per_period;
    let mass = 4.0 / 3.0 * std::f64::consts::PI * RADIUS.powi(3) * 7800.0 * demo.particles as f64;
    let e_max = 4.0 * mass * AMPLITUDE.powi(2) * w_drive.powi(2);

    w.metadata = BTreeMap::from([
        ("program".into(), "gdamp-record write_demo (synthetic data)".into()),
        ("version".into(), env!("CARGO_PKG_VERSION").into()),
        (
            "scene".into(),
            format!(
                "name = \"demo\"\n[box]\nsize = [0.05, 0.05, 0.05]\n[drive]\namplitude = {AMPLITUDE}\nfrequency = {}\n[particles]\ncount = {}\nradius = {RADIUS}\n",
                demo.frequency, demo.particles
            ),
        ),
        ("seed".into(), "42".into()),
        ("dt".into(), demo.dt.to_string()),
        ("model".into(), "synthetic".into()),
    ]);
    log.write_metadata(&w.metadata).expect("metadata");

    let mut rng = Rng::new(42);
    let n = demo.particles;
    let lo = RADIUS;
    let hi = BOX[0] - RADIUS;
    let mut pos: Vec<[f64; 3]> = (0..n)
        .map(|_| [0; 3].map(|_| lo + (hi - lo) * rng.next()))
        .collect();
    let mut vel: Vec<[f64; 3]> = (0..n).map(|_| [0; 3].map(|_| rng.next() - 0.5)).collect();
    let spin: Vec<[f64; 3]> = (0..n)
        .map(|_| [0; 3].map(|_| 100.0 * (rng.next() - 0.5)))
        .collect();

    let work_at = |t: f64| 0.01 * t + 1e-4 * (w_drive * t).sin().powi(2);
    let mut last_frame_step = 0u64;
    let total_steps = steps_per_period * demo.periods as u64;
    let mut step = 0u64;
    let mut wall_count = 0u64;
    while step <= total_steps {
        let t = step as f64 * demo.dt;
        let x = AMPLITUDE * (w_drive * t).sin();
        let v = AMPLITUDE * w_drive * (w_drive * t).cos();
        let centre = [BOX[0] / 2.0 + x, BOX[1] / 2.0, BOX[2] / 2.0];
        if step.is_multiple_of(wall_every) {
            let f = [-0.3 * x.signum(), 0.01 * rng.next(), -0.01 * rng.next()];
            let mut wall_force = vec![0.0; 18];
            wall_force[0] = f[0].max(0.0);
            wall_force[3] = f[0].min(0.0);
            wall_force[7] = f[1];
            wall_force[14] = f[2];
            let sample = WallSample {
                time: t,
                step,
                position: x,
                velocity: v,
                force: f.to_vec(),
                wall_force,
                work: work_at(t),
                impulse: vec![1e-3 * t, 1e-5 * t, 0.0],
                contacts: (rng.next() * 30.0) as u32,
                // the work and impulse of the two faces across the drive axis
                wall_work: vec![0.5 * work_at(t), 0.5 * work_at(t), 0.0, 0.0, 0.0, 0.0],
                wall_impulse: [[0.5e-3 * t, 0.0, 0.0], [0.5e-3 * t, 1e-5 * t, 0.0]]
                    .into_iter()
                    .flatten()
                    .chain([0.0; 12])
                    .collect(),
                wall_contacts: vec![1, 1, 0, 0, 0, 0],
            };
            log.write_wall(&sample).expect("wall");
            w.wall.push(sample);
            if wall_count.is_multiple_of(demo.energy_every_wall) {
                let e = EnergySample {
                    time: t,
                    step,
                    kinetic_translational: 1e-3 * rng.next(),
                    kinetic_rotational: 1e-5 * rng.next(),
                    elastic_normal: 1e-7 * rng.next(),
                    elastic_tangential: 1e-9 * rng.next(),
                    potential_gravity: 0.0,
                    dissipated_normal: 0.8 * work_at(t),
                    dissipated_tangential: 0.15 * work_at(t),
                    dissipated_sliding: 0.05 * work_at(t),
                    wall_work: work_at(t),
                    initial_energy: 0.0,
                    contacts: (rng.next() * 400.0) as u32,
                    wall_contacts: (rng.next() * 30.0) as u32,
                    max_overlap: 1e-6 * rng.next(),
                };
                log.write_energy(&e).expect("energy");
                w.energy.push(e);
            }
            wall_count += 1;
        }
        if step.is_multiple_of(frame_every) {
            // Ballistic motion with reflection since the last frame.
            let dt_frame = (step - last_frame_step) as f64 * demo.dt;
            last_frame_step = step;
            for (p, u) in pos.iter_mut().zip(vel.iter_mut()) {
                for k in 0..3 {
                    p[k] += u[k] * dt_frame;
                    if p[k] < lo || p[k] > hi {
                        u[k] = -u[k];
                        p[k] = p[k].clamp(lo, hi);
                    }
                }
            }
            let world: Vec<[f64; 3]> = pos.iter().map(|p| [p[0] + x, p[1], p[2]]).collect();
            let frame = ParticleFrame {
                time: t,
                step,
                count: n as u32,
                radius: RADIUS as f32,
                positions: messages::pack_f32(world.iter().copied()),
                velocities: messages::pack_f32(vel.iter().copied()),
                angular_velocities: messages::pack_f32(spin.iter().copied()),
                radii: vec![],
                box_centre: vec![],
            };
            log.write_frame(
                &frame,
                &[gdamp_record::BoxShape {
                    centre: [0.0; 3],
                    size: BOX,
                }],
                centre,
            )
            .expect("frame");
            let mut stored = frame;
            stored.box_centre = centre.to_vec();
            w.frames.push(stored);
        }
        if step > 0 && step.is_multiple_of(steps_per_period) {
            let index = (step / steps_per_period - 1) as u32;
            let t0 = (step - steps_per_period) as f64 * demo.dt;
            let work = work_at(t) - work_at(t0);
            let p = PeriodSummary {
                index,
                t_start: t0,
                t_end: t,
                step_start: step - steps_per_period,
                step_end: step,
                work,
                e_max,
                efficiency: work / e_max,
            };
            log.write_period(&p).expect("period");
            w.periods.push(p);
            let mut s = Snapshot::new(t, step);
            s.put_rows("positions", &pos);
            s.put_rows("velocities", &vel);
            s.put_rows("angular_velocities", &spin);
            s.put_rows("forces", &vel);
            s.put_rows("torques", &spin);
            s.put_rows("reference", &pos);
            let pairs: Vec<[u64; 2]> = (0..n as u64 * 3)
                .map(|i| [i % n as u64, (i * 7 + 1) % n as u64])
                .collect();
            s.put_uint_rows("pairs", &pairs);
            let hist: Vec<[f64; 4]> = (0..pairs.len())
                .map(|_| [0; 4].map(|_| 1e-7 * rng.next()))
                .collect();
            s.put_rows("pair_history", &hist);
            s.scalars.insert("dt".into(), demo.dt);
            s.scalars.insert("wall_work".into(), work_at(t));
            s.counters.insert("list_builds".into(), step / 1000);
            s.extra = b"demo".to_vec();
            log.write_snapshot(&s).expect("snapshot");
            w.snapshots.push(s);
            log.flush().expect("flush");
            let len = std::fs::metadata(path).expect("stat").len();
            w.flushes.push((len, w.counts()));
        }
        // Jump to the next step on which something is written.
        let next_wall = (step / wall_every + 1) * wall_every;
        let next_frame = (step / frame_every + 1) * frame_every;
        step = next_wall.min(next_frame);
    }
    let stats = log.finish().expect("finish");
    (w, stats)
}
