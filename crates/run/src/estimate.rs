//! What a run will cost, known before it starts: steps, particle-steps, memory, log size and
//! wall time, each with the scene key that drives it; and the refusal of a run this machine
//! cannot hold or that would take longer than its user allowed.

use std::path::Path;

use gdamp_sim::footprint::Footprint;
use gdamp_sim::setup::time_step_of;
use gdamp_sim::Scene;
use serde::{Deserialize, Serialize};

/// Calibration of the log size: compressed bytes per message part, measured on the seed scene
/// by switching each output off in turn (BENCHMARKS.md, "The cost estimate").
pub mod log_bytes {
    /// A particle frame, per grain (the gdamp frame, Foxglove's picture of it and its transform).
    pub const PER_GRAIN_FRAME: f64 = 33.2;
    /// A snapshot, per grain (positions, velocities, spins, forces, torques, histories).
    pub const PER_GRAIN_SNAPSHOT: f64 = 98.0;
    /// A wall sample: its fixed part and each wall's force, work, impulse and contacts.
    pub const PER_WALL_SAMPLE: f64 = 22.0;
    pub const PER_WALL_IN_SAMPLE: f64 = 18.0;
    /// An energy sample.
    pub const PER_ENERGY_SAMPLE: f64 = 107.0;
    /// Schemas, metadata, summary and index.
    pub const FIXED: f64 = 20e3;
}

/// Calibration of the wall time on one thread of this project's machines (2-core AMD EPYC):
/// a step's fixed cost, each grain's share, its lists' and each contact's force, fitted on the
/// rows marked "fit" of BENCHMARKS.md's "The cost estimate" (`bench/estimate.sh fit`).
pub mod step_cost {
    /// Seconds per step, whatever the scene (the drive, the walls' set-up, checks, schedule).
    pub const PER_STEP: f64 = 0.50e-6;
    /// Seconds per grain-step (grains in flight are cheap: only touched ones are kicked).
    pub const PER_GRAIN: f64 = 0.27e-9;
    /// Seconds per grain-step per unit of the lists' rebuild rate, the drive's speed times the
    /// step over half the skin (a gas thrown at the drive's speed is rebuilt that often): the
    /// rebuild and the displacement measurements before it, 27% of the 100-grain 50 Hz
    /// damper's 0.67 us a step at a rate of 0.008 (`perf`), 225 ns.
    pub const PER_LIST: f64 = 225e-9;
    /// Seconds per contact-step of a grain (normal and tangential law, books; a pair counts
    /// for both of its grains): the settled bed's 144.5 us a step over its 3.9 x 900.
    pub const PER_CONTACT: f64 = 40e-9;
    /// Seconds per grain per recorded frame (encoding, Foxglove's picture, compression, and
    /// the wall and energy samples between frames): `gdamp bench --record` on the seed.
    pub const PER_GRAIN_FRAME: f64 = 1.5e-6;
    /// Grains that differ (species, distributions) cost more per grain and per contact: each
    /// contact's own constants, the books by contact type, and cells and skins sized for the
    /// largest grain, so the more the largest outgrows the mean, the more pairs a list holds
    /// and the more often it is rebuilt. The per-grain part of a step costs `GRAINS_DIFFER`
    /// (r_max / r_mean)^`GRAINS_DIFFER_POWER` times the same grains' (a list's pairs grow as
    /// the cube of its cutoff, its rebuilds more slowly), fitted on two-species.toml (r_max /
    /// r_mean 1.16: 2.03x needed), polydisperse.toml (1.36: 2.64x) and the mixture at size
    /// ratios 2 and 3 (1.80: 3.58x, 2.50: 6.2x), within 7% of each (`cputime`, BENCHMARKS.md).
    pub const GRAINS_DIFFER: f64 = 1.64;
    pub const GRAINS_DIFFER_POWER: f64 = 1.45;
}

/// The per-grain part of a step's cost against that of as many identical grains
/// (`step_cost::GRAINS_DIFFER`); 1 where the grains are the same.
fn grains_cost_factor(scene: &Scene) -> f64 {
    let Some(g) = scene.grains() else {
        return 1.0;
    };
    let largest = g.radii.iter().copied().fold(0.0, f64::max);
    let mean = g.radii.iter().sum::<f64>() / g.radii.len().max(1) as f64;
    if mean <= 0.0 {
        return step_cost::GRAINS_DIFFER;
    }
    step_cost::GRAINS_DIFFER * (largest / mean).powf(step_cost::GRAINS_DIFFER_POWER)
}

/// How often a step rebuilds the lists, as the fraction of half a skin the drive moves in a
/// step (`step_cost::PER_LIST`).
fn rebuild_rate(scene: &Scene, dt: f64) -> f64 {
    let half_skin = 0.5 * scene.contact.skin * scene.particles.radius;
    let speed = scene.drive.amplitude * scene.omega();
    if half_skin > 0.0 && speed.is_finite() {
        speed * dt / half_skin
    } else {
        0.0
    }
}

/// Falls across the box a settled start takes to come to rest: 600 seed grains took about 1.4
/// (0.14 s simulated); costed as a bed, which made that settling's estimate 5x what it took
/// (BENCHMARKS.md): a bound rather than a forecast.
const SETTLING_FALLS: f64 = 2.0;
/// Contacts per grain in a settled bed (900 seed grains at rest under gravity: 3.9).
const BED_CONTACTS_PER_GRAIN: f64 = 3.9;
/// A driven fill's mean contacts per grain (as the contact stage costs them: a pair passed over
/// until it can touch costs next to nothing, so a loose lump's contacts cost far less than a
/// bed's) against its solid fraction at the seed's restitution and relative amplitude,
/// interpolated linearly: fitted on the two-cavity damper (4.5%), the seed (13.6%), the seed box
/// with 1000 grains (27%) and the fill study's runs at A = 12.8 mm (35-55%,
/// `fixtures/studies/fill.toml`).
const DRIVEN_CONTACTS: [(f64, f64); 8] = [
    (0.0, 0.0),
    (0.045, 0.0),
    (0.136, 0.0067),
    (0.27, 0.074),
    (0.35, 0.15),
    (0.45, 0.61),
    (0.5, 1.06),
    (0.55, DENSEST_CONTACTS),
];
/// The fill study's 55% at A = 12.8 mm.
const DENSEST_CONTACTS: f64 = 1.66;
/// A fill shaken harder has more contacts, the more so the denser it is: contacts scale with
/// (A / L / the seed's A / L)^p, p rising from 0 at the seed's 13.6% to 1.5 from 25% (the fill
/// study at A = 30 mm had 2.9-5.1x the contacts at 30-45% that A = 12.8 mm had; the seed box at
/// 30 mm about the seed's).
const AMPLITUDE_EXPONENT: f64 = 1.5;
const SEED_RELATIVE_AMPLITUDE: f64 = 0.0128 / 0.05;
const AMPLITUDE_FILLS: (f64, f64) = (0.136, 0.25);
/// Inelastic grains stay in their lump longer: the factor on the seed's contacts against the
/// restitution, interpolated linearly: fitted at e = 0.3, 0.6 and the seed's 0.9; below 0.3 and
/// above 0.9 taken flat toward the ends.
const INELASTIC_CONTACTS: [(f64, f64); 5] =
    [(0.0, 8.3), (0.3, 7.2), (0.6, 4.7), (0.9, 1.0), (1.0, 0.8)];
/// Under gravity, contacts per grain against Gamma = A w^2 / g: a bed the drive cannot lift
/// (Gamma <= 1) is settled; fitted on the seed box with 900 grains at Gamma = 1.29 (0.41) and the
/// seed at Gamma = 5 (0.14); by Gamma = 20 the fill is taken to be driven as without gravity.
const LIFTED_CONTACTS: [(f64, f64); 3] = [(1.0, BED_CONTACTS_PER_GRAIN), (1.29, 0.41), (5.0, 0.14)];
const FLUIDISED_GAMMA: f64 = 20.0;

/// Linear interpolation in a table of (x, y) sorted by x, flat beyond its ends.
fn interpolate(table: &[(f64, f64)], x: f64) -> f64 {
    let (first, last) = (table[0], table[table.len() - 1]);
    if x.is_nan() || x <= first.0 {
        return first.1;
    }
    table.windows(2).find(|w| x <= w[1].0).map_or(last.1, |w| {
        w[0].1 + (w[1].1 - w[0].1) * (x - w[0].0) / (w[1].0 - w[0].0)
    })
}

pub use gdamp_record::cost::{Estimate, Memory, RunCost};

/// Which figure of an estimate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Figure {
    Steps,
    Memory,
    LogBytes,
    WallTime,
}

impl Figure {
    pub const ALL: [Figure; 4] = [
        Figure::Steps,
        Figure::Memory,
        Figure::LogBytes,
        Figure::WallTime,
    ];

    fn of(self, e: &Estimate) -> f64 {
        match self {
            Figure::Steps => e.steps,
            Figure::Memory => e.memory.total(),
            Figure::LogBytes => e.log_bytes,
            Figure::WallTime => e.wall_seconds,
        }
    }

    /// The key that sets this figure in a scene at its defaults.
    fn default_driver(self) -> &'static str {
        match self {
            Figure::Steps => "time.periods",
            Figure::Memory => "particles.count",
            Figure::LogBytes => "output.frames_per_period",
            Figure::WallTime => "particles.count",
        }
    }
}

/// The scene key that drives a figure: the figure is `factor` times what it is with that key
/// at its default (1 where no key departs from the default: the key that scales it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Driver {
    pub figure: Figure,
    pub key: String,
    pub value: String,
    pub factor: f64,
}

/// An estimate's figures and the keys that drive them.
pub trait Estimating: Sized {
    fn of(scene: &Scene, periods: u32) -> Self;
    fn at_step(scene: &Scene, dt: f64, periods: u32) -> Self;
    fn drivers(&self, scene: &Scene) -> Vec<Driver>;
}

impl Estimating for Estimate {
    /// The cost of `periods` periods of `scene`, at the step it runs at.
    fn of(scene: &Scene, periods: u32) -> Estimate {
        Estimate::at_step(scene, time_step_of(scene), periods)
    }

    /// The cost of `periods` periods of `scene` at step `dt`.
    fn at_step(scene: &Scene, dt: f64, periods: u32) -> Estimate {
        let n = scene.particles.count as f64;
        let steps_per_period = scene.period() / dt;
        let steps = periods as f64 * steps_per_period;
        let o = &scene.output;
        // a rate above one a step records every step
        let per_period = |rate: u32| (rate as f64).min(steps_per_period.max(1.0));
        let walls = (6 * scene.cavity_layout().len()) as f64
            + scene
                .container
                .geometry
                .as_ref()
                .map_or(0.0, |g| g.sources.len() as f64);
        let frames = per_period(o.frames_per_period);
        let log_per_period = frames * n * log_bytes::PER_GRAIN_FRAME
            + per_period(o.wall_per_period)
                * (log_bytes::PER_WALL_SAMPLE + walls * log_bytes::PER_WALL_IN_SAMPLE)
            + per_period(o.energy_per_period) * log_bytes::PER_ENERGY_SAMPLE
            + (o.snapshots_per_period.min(1) as f64) * n * log_bytes::PER_GRAIN_SNAPSHOT;
        let contacts = contacts_per_grain(scene);
        let per_grain = grains_cost_factor(scene);
        let lists = step_cost::PER_LIST * rebuild_rate(scene, dt);
        let step_seconds = step_cost::PER_STEP
            + per_grain * n * (step_cost::PER_GRAIN + lists + contacts * step_cost::PER_CONTACT);
        // a settled start: grains falling and coming to rest, as a bed, before the drive
        let settling_seconds = if scene.particles.start == gdamp_sim::scene::Start::Settled {
            SETTLING_FALLS * gdamp_sim::setup::fall_time(scene) / dt
                * (step_cost::PER_STEP
                    + per_grain
                        * n
                        * (step_cost::PER_GRAIN + BED_CONTACTS_PER_GRAIN * step_cost::PER_CONTACT))
        } else {
            0.0
        };
        let wall_seconds = steps * step_seconds
            + periods as f64 * frames * n * step_cost::PER_GRAIN_FRAME
            + settling_seconds;
        let chunk = gdamp_record::WriterOptions::DEFAULT_CHUNK_SIZE as f64;
        let engine = Footprint::of(scene);
        Estimate {
            periods,
            dt,
            steps,
            particle_steps: steps * n,
            memory: Memory {
                grains: engine.grains,
                grid: engine.grid,
                pairs: engine.pairs,
                walls: engine.walls,
                log_buffers: 3.0 * chunk + n * 2.0 * log_bytes::PER_GRAIN_SNAPSHOT,
            },
            log_bytes: periods as f64 * log_per_period + log_bytes::FIXED,
            wall_seconds,
            contacts_per_grain: contacts,
            settling_seconds,
        }
    }

    /// For each figure, the scene key that drives it: of the keys that depart from the seed's
    /// defaults, the one whose return to its default (or removal, for a key the seed leaves
    /// out) lowers the figure most, each such scene estimated whole with its own step; else
    /// the key that scales it.
    fn drivers(&self, scene: &Scene) -> Vec<Driver> {
        let defaults = flat(&Scene::default());
        let table = table_of(scene);
        let mine = leaves(&table);
        let value_of = |key: &str| {
            mine.iter()
                .find(|(k, _)| k == key)
                .map_or(String::new(), |(_, v)| v.clone())
        };
        let mut best: Vec<Driver> = Figure::ALL
            .iter()
            .map(|&f| Driver {
                figure: f,
                key: f.default_driver().into(),
                value: value_of(f.default_driver()),
                factor: 1.0,
            })
            .collect();
        for (key, value) in &mine {
            let default = defaults.iter().find(|(k, _)| k == key).map(|(_, v)| v);
            if default == Some(value) || key == "name" {
                continue;
            }
            let mut other = table.clone();
            set_leaf(&mut other, key, default);
            let Ok(mut other) = Scene::from_toml(&other.to_string()) else {
                continue;
            };
            other.container.geometry = scene.container.geometry.clone();
            if gdamp_sim::material::check_impacts(&other).is_err() {
                continue;
            }
            let e = Estimate::of(&other, self.periods);
            for d in &mut best {
                let factor = d.figure.of(self) / d.figure.of(&e).max(f64::MIN_POSITIVE);
                if factor > d.factor * 1.01 {
                    *d = Driver {
                        figure: d.figure,
                        key: key.clone(),
                        value: value_text(value),
                        factor,
                    };
                }
            }
        }
        best
    }
}

/// A TOML value as a reader wants it: numbers far from 1 with an exponent.
fn value_text(v: &str) -> String {
    match v.parse::<f64>() {
        Ok(x) if x != 0.0 && (x.abs() >= 1e6 || x.abs() < 1e-3) => format!("{x:e}"),
        _ => v.to_string(),
    }
}

/// Sets the dotted `key` of `table` to the TOML `value`, or removes it.
fn set_leaf(table: &mut toml::Table, key: &str, value: Option<&String>) {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().unwrap_or_default();
    let mut node = table;
    for part in parts {
        match node.get_mut(part).and_then(|v| v.as_table_mut()) {
            Some(t) => node = t,
            None => return,
        }
    }
    match value.and_then(|v| toml::from_str::<toml::Table>(&format!("v = {v}")).ok()) {
        Some(mut t) => {
            if let Some(v) = t.remove("v") {
                node.insert(last.to_string(), v);
            }
        }
        None => {
            node.remove(last);
        }
    }
}

/// Contacts per grain over a run: rising with the solid fraction from the seed's gas-and-lump
/// to a jammed fill, with the grains' inelasticity, and under gravity with how little the drive
/// lifts them (a settled bed where it cannot).
fn contacts_per_grain(scene: &Scene) -> f64 {
    let solid = scene.particles.count as f64 * scene.grain_volume()
        / scene.cavities_volume().max(f64::MIN_POSITIVE);
    let length = scene.container.size[scene.drive.axis.index()];
    let relative = scene.drive.amplitude / length / SEED_RELATIVE_AMPLITUDE;
    let p = AMPLITUDE_EXPONENT
        * ((solid - AMPLITUDE_FILLS.0) / (AMPLITUDE_FILLS.1 - AMPLITUDE_FILLS.0)).clamp(0.0, 1.0);
    let driven = interpolate(&DRIVEN_CONTACTS, solid)
        * interpolate(&INELASTIC_CONTACTS, scene.material.restitution)
        * relative.max(f64::MIN_POSITIVE).powf(p);
    let driven = driven.min(BED_CONTACTS_PER_GRAIN);
    if scene.gravity() <= 0.0 {
        return driven;
    }
    let gamma = scene.gamma(scene.drive.amplitude);
    if gamma <= 1.0 {
        return BED_CONTACTS_PER_GRAIN;
    }
    let last = LIFTED_CONTACTS[LIFTED_CONTACTS.len() - 1];
    let lifted = if gamma <= last.0 {
        interpolate(&LIFTED_CONTACTS, gamma)
    } else {
        interpolate(&[last, (FLUIDISED_GAMMA, driven)], gamma)
    };
    lifted.max(driven)
}

/// A scene as its resolved TOML table.
fn table_of(scene: &Scene) -> toml::Table {
    toml::from_str(&scene.to_toml()).expect("a resolved scene's text parses")
}

/// Every leaf key of a table with its value as TOML.
fn leaves(table: &toml::Table) -> Vec<(String, String)> {
    gdamp_sim::scene::leaves(table)
        .into_iter()
        .map(|(k, v)| (k, v.to_string()))
        .collect()
}

/// Every leaf key of a scene with its value as TOML.
fn flat(scene: &Scene) -> Vec<(String, String)> {
    leaves(&table_of(scene))
}

/// What a run may use: memory and disk as this machine has them now, and the wall time its
/// user allows (None: any).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Budget {
    pub memory: Option<f64>,
    pub disk: Option<f64>,
    pub max_seconds: Option<f64>,
}

impl Budget {
    /// This machine's free memory (the least of what the kernel has available, this process's
    /// address-space limit and its control group's) and the free disk where `log` goes.
    pub fn of_machine(log: Option<&Path>, max_seconds: Option<f64>) -> Budget {
        Budget {
            memory: available_memory(),
            disk: log.and_then(free_disk),
            max_seconds,
        }
    }
}

/// Why a run is refused before it starts.
#[derive(Clone, Debug, PartialEq)]
pub struct Refusal {
    pub figure: Figure,
    pub needed: f64,
    pub available: f64,
    /// The run's steps, for a refusal of its time.
    pub steps: f64,
    pub driver: Driver,
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let d = &self.driver;
        let because = if d.factor > 1.0 {
            format!(
                "mostly {} = {} ({} at its default)",
                d.key,
                d.value,
                factor_text(d.factor)
            )
        } else {
            format!("set by {} = {}", d.key, d.value)
        };
        match self.figure {
            Figure::Memory => write!(
                f,
                "the run needs about {} of memory and this machine has {} free; {because}: \
                 lower it, or run where there is more memory",
                bytes_text(self.needed),
                bytes_text(self.available)
            ),
            Figure::LogBytes => write!(
                f,
                "the log needs about {} and its disk has {} free; {because}: lower it (or \
                 output.frames_per_period), or write the log (-o) to a disk with room",
                bytes_text(self.needed),
                bytes_text(self.available)
            ),
            Figure::WallTime | Figure::Steps => write!(
                f,
                "the run would take about {} ({} steps), over the {} allowed; {because}: fix \
                 it, or pass --allow-long to run it anyway (--max-time raises the limit)",
                duration_text(self.needed),
                count_text(self.steps),
                duration_text(self.available)
            ),
        }
    }
}

impl std::error::Error for Refusal {}

/// The key that drives one figure of `estimate` (of `scene`).
fn driver_of(estimate: &Estimate, scene: &Scene, figure: Figure) -> Driver {
    estimate
        .drivers(scene)
        .into_iter()
        .find(|d| d.figure == figure)
        .expect("every figure has a driver")
}

/// Refuses a run whose memory, log or time exceeds `budget`, naming the key that drives it.
pub fn check(scene: &Scene, estimate: &Estimate, budget: &Budget) -> Result<(), Refusal> {
    let over = [
        (Figure::Memory, estimate.memory.total(), budget.memory),
        (Figure::LogBytes, estimate.log_bytes, budget.disk),
        (Figure::WallTime, estimate.wall_seconds, budget.max_seconds),
    ]
    .into_iter()
    .find_map(|(f, needed, available)| match available {
        Some(a) if needed > a => Some((f, needed, a)),
        _ => None,
    });
    let Some((figure, needed, available)) = over else {
        return Ok(());
    };
    let driver = driver_of(estimate, scene, figure);
    Err(Refusal {
        figure,
        needed,
        available,
        steps: estimate.steps,
        driver,
    })
}

/// A `Name:  N kB` field of a /proc file, in bytes.
fn proc_bytes(file: &str, name: &str) -> Option<f64> {
    std::fs::read_to_string(file)
        .ok()?
        .lines()
        .find(|l| l.starts_with(name))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse::<f64>().ok())
        .map(|v| v * 1024.0)
}

fn available_memory() -> Option<f64> {
    let mut free = proc_bytes("/proc/meminfo", "MemAvailable:")?;
    // an address-space limit (ulimit -v) counts what this process has mapped already
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes the struct it is given and reads nothing else
    if unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut limit) } == 0
        && limit.rlim_cur != libc::RLIM_INFINITY
    {
        let mapped = proc_bytes("/proc/self/status", "VmSize:").unwrap_or(0.0);
        free = free.min((limit.rlim_cur as f64 - mapped).max(0.0));
    }
    let cgroup = |name: &str| {
        std::fs::read_to_string(format!("/sys/fs/cgroup/{name}"))
            .ok()
            .and_then(|v| v.trim().parse::<f64>().ok())
    };
    if let (Some(max), Some(current)) = (cgroup("memory.max"), cgroup("memory.current")) {
        free = free.min((max - current).max(0.0));
    }
    Some(free)
}

/// Free bytes on the file system that will hold `log` (its nearest folder that exists).
fn free_disk(log: &Path) -> Option<f64> {
    use std::os::unix::ffi::OsStrExt as _;
    let dir = log
        .ancestors()
        .skip(1)
        .find(|p| p.as_os_str().is_empty() || p.is_dir())
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let c = std::ffi::CString::new(dir.as_os_str().as_bytes()).ok()?;
    // SAFETY: statvfs fills the zeroed struct it is given from a NUL-terminated path
    let mut s: libc::statvfs = unsafe { std::mem::zeroed() };
    if unsafe { libc::statvfs(c.as_ptr(), &mut s) } != 0 {
        return None;
    }
    Some(s.f_bavail as f64 * s.f_frsize as f64)
}

pub fn bytes_text(b: f64) -> String {
    let units = [("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)];
    for (u, s) in units {
        if b >= s {
            return format!("{} {u}", sig(b / s));
        }
    }
    format!("{b:.0} B")
}

pub fn duration_text(s: f64) -> String {
    let units = [
        ("years", 3.156e7),
        ("days", 86_400.0),
        ("h", 3600.0),
        ("min", 60.0),
    ];
    for (u, d) in units {
        if s >= d {
            return format!("{} {u}", sig(s / d));
        }
    }
    format!("{} s", sig(s))
}

pub fn count_text(n: f64) -> String {
    if n < 1e6 {
        format!("{n:.0}")
    } else {
        format!("{n:.2e}")
    }
}

fn factor_text(f: f64) -> String {
    if f < 1e4 {
        format!("{}x what it is", sig(f))
    } else {
        format!("{f:.1e}x what it is")
    }
}

/// Three significant figures, without an exponent below 1e6.
fn sig(x: f64) -> String {
    if x >= 1e6 {
        format!("{x:.2e}")
    } else if x >= 100.0 {
        format!("{x:.0}")
    } else if x >= 10.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.2}")
    }
}

/// How long a run may take before it is refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeLimit {
    /// Refuse a run estimated to take longer than this many seconds.
    Seconds(f64),
    /// Run whatever it takes (`--allow-long`).
    None,
}

impl TimeLimit {
    fn seconds(self) -> Option<f64> {
        match self {
            TimeLimit::Seconds(s) => Some(s),
            TimeLimit::None => None,
        }
    }
}

/// Parses a duration as a user types it: a number of seconds, or one with a unit
/// (`90s`, `30min`, `12h`, `2d`).
pub fn parse_duration(text: &str) -> Result<f64, String> {
    let t = text.trim();
    let split = t.find(|c: char| c.is_ascii_alphabetic()).unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let scale = match unit.trim() {
        "" | "s" => 1.0,
        "min" | "m" => 60.0,
        "h" => 3600.0,
        "d" => 86_400.0,
        other => {
            return Err(format!(
                "'{text}': unit '{other}' is not one of s, min, h, d (e.g. 12h)"
            ))
        }
    };
    match number.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v * scale),
        _ => Err(format!(
            "'{text}' is not a positive duration (e.g. 90s, 30min, 12h, 2d)"
        )),
    }
}

/// Everything a run is checked for before anything is allocated: the scene's impacts, then its
/// estimate against this machine's memory, the free disk where its log goes and `limit`.
pub fn preflight(
    scene: &Scene,
    periods: u32,
    log: Option<&Path>,
    limit: TimeLimit,
) -> Result<Estimate, crate::Error> {
    let dt = gdamp_sim::setup::checked_time_step(scene)?;
    let estimate = Estimate::at_step(scene, dt, periods);
    check(scene, &estimate, &Budget::of_machine(log, limit.seconds()))?;
    Ok(estimate)
}

/// The estimate as lines of text, each figure with the key that drives it.
pub fn render(e: &Estimate, drivers: &[Driver]) -> String {
    let by = |f: Figure| {
        drivers
            .iter()
            .find(|d| d.figure == f)
            .map(|d| {
                if d.factor > 1.0 {
                    format!("  ({} = {}: {})", d.key, d.value, factor_text(d.factor))
                } else {
                    format!("  (scales with {})", d.key)
                }
            })
            .unwrap_or_default()
    };
    let m = &e.memory;
    format!(
            "estimate for {} periods at dt = {:.4e} s:\n\
             \x20 steps          {}{}\n\
             \x20 particle-steps {}\n\
             \x20 memory         {} (grains {}, grid {}, pair list at its densest {}, walls {}, log buffers {}){}\n\
             \x20 log on disk    {}{}\n\
             \x20 wall time      {} on one thread ({:.3} contacts per grain assumed{}){}\n",
            e.periods,
            e.dt,
            count_text(e.steps),
            by(Figure::Steps),
            count_text(e.particle_steps),
            bytes_text(m.total()),
            bytes_text(m.grains),
            bytes_text(m.grid),
            bytes_text(m.pairs),
            bytes_text(m.walls),
            bytes_text(m.log_buffers),
            by(Figure::Memory),
            bytes_text(e.log_bytes),
            by(Figure::LogBytes),
            duration_text(e.wall_seconds),
            e.contacts_per_grain,
            if e.settling_seconds > 0.0 {
                format!("; settling the grains first {}", duration_text(e.settling_seconds))
            } else {
                String::new()
            },
            by(Figure::WallTime),
        )
}

/// A sweep's cost: the runs it has left to do, `jobs` at a time.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepEstimate {
    pub runs: usize,
    /// The most periods a run may take (its plan's last): the figures are for every run taking
    /// all of its periods, an upper bound where runs stop once steady.
    pub periods: u32,
    /// Where runs stop once steady, the fewest periods they take (`Plan::min_periods`; the
    /// caller sets it): the render then gives the figures' range.
    pub fewest_periods: Option<u32>,
    /// Of `cpu_seconds`, settling the grains before the runs (the same for any period count).
    pub settling_seconds: f64,
    /// Wall time with `jobs` runs at once (the runs' times shared evenly), s.
    pub wall_seconds: f64,
    pub cpu_seconds: f64,
    /// Memory of the `jobs` largest runs at once, bytes.
    pub memory: f64,
    pub log_bytes: f64,
    pub longest_run_seconds: f64,
}

/// Checks every run of a sweep as `preflight` checks one, then the sweep as a whole: `jobs` of
/// its largest runs in memory at once, all of its logs (when it `records`) on the disk of `dir`,
/// and its wall time (`queued`: its longest run's, a queue's tasks get their own limits)
/// against `limit`. A refusal names the run.
pub fn preflight_sweep<'a>(
    runs: impl IntoIterator<Item = (&'a str, &'a Scene, u32)>,
    jobs: usize,
    dir: &Path,
    limit: TimeLimit,
    queued: bool,
    records: bool,
) -> Result<SweepEstimate, crate::Error> {
    let log = dir.join("runs").join("x.mcap");
    let budget = Budget::of_machine(records.then_some(log.as_path()), None);
    let runs: Vec<(&str, &Scene, u32)> = runs.into_iter().collect();
    let jobs = jobs.max(1);
    // each run's step is searched for on `jobs` threads (dozens of single collisions each)
    let order: Vec<usize> = (0..runs.len()).collect();
    let found = crate::threads::parallel_map(jobs, &order, |k| {
        let (name, scene, periods) = runs[k];
        preflight(scene, periods, None, TimeLimit::None)
            .map_err(|e| format!("sweep run {name}: {e}"))
    });
    let mut all = Vec::with_capacity(runs.len());
    for ((name, scene, _), one) in runs.iter().zip(found) {
        all.push((*name, *scene, one?));
    }
    let mut memories: Vec<f64> = all.iter().map(|(_, _, e)| e.memory.total()).collect();
    memories.sort_by(|a, b| b.total_cmp(a));
    let cpu: f64 = all.iter().map(|(_, _, e)| e.wall_seconds).sum();
    let longest = all
        .iter()
        .max_by(|a, b| a.2.wall_seconds.total_cmp(&b.2.wall_seconds));
    let sweep = SweepEstimate {
        runs: all.len(),
        periods: runs.iter().map(|r| r.2).max().unwrap_or(0),
        fewest_periods: None,
        settling_seconds: all.iter().map(|(_, _, e)| e.settling_seconds).sum(),
        wall_seconds: (cpu / jobs.min(all.len().max(1)) as f64)
            .max(longest.map_or(0.0, |l| l.2.wall_seconds)),
        cpu_seconds: cpu,
        memory: memories.iter().take(jobs).sum(),
        log_bytes: if records {
            all.iter().map(|(_, _, e)| e.log_bytes).sum()
        } else {
            0.0
        },
        longest_run_seconds: longest.map_or(0.0, |l| l.2.wall_seconds),
    };
    if let Some(free) = budget.memory.filter(|m| sweep.memory > *m) {
        return Err(format!(
            "the sweep's {jobs} runs at once need about {} of memory and this machine has {} free: \
             run fewer at once (--jobs) or make the largest runs smaller",
            bytes_text(sweep.memory),
            bytes_text(free)
        )
        .into());
    }
    if let Some(free) = budget.disk.filter(|d| sweep.log_bytes > *d) {
        return Err(format!(
            "the sweep's logs need about {} and the disk of {} has {} free: lower \
             output.frames_per_period, sweep fewer runs, or write it (-o) to a disk with room",
            bytes_text(sweep.log_bytes),
            dir.display(),
            bytes_text(free)
        )
        .into());
    }
    let (taking, what) = if queued {
        (sweep.longest_run_seconds, "its longest run")
    } else {
        (sweep.wall_seconds, "the sweep")
    };
    if let (Some(max), Some((name, scene, e))) = (limit.seconds(), longest) {
        if taking > max {
            let driver = driver_of(e, scene, Figure::WallTime);
            return Err(format!(
                "{what} would take about {} (longest run {name}: {}, driven by {} = {}), over the {} \
                 allowed: pass --allow-long to run it anyway (--max-time raises the limit)",
                duration_text(taking),
                duration_text(e.wall_seconds),
                driver.key,
                driver.value,
                duration_text(max)
            )
            .into());
        }
    }
    Ok(sweep)
}

impl SweepEstimate {
    /// The estimate as one line: the figures for every run taking all of its periods, and
    /// where runs may stop once steady, also for every run stopping at its fewest (the periods
    /// scaled; settling as it is).
    pub fn render(&self, jobs: usize) -> String {
        let (cpu, wall, longest) = (
            duration_text(self.cpu_seconds),
            duration_text(self.wall_seconds),
            duration_text(self.longest_run_seconds),
        );
        let (periods, cpu, wall, longest) = match self.fewest_periods {
            Some(fewest) if fewest < self.periods && self.periods > 0 => {
                let share = fewest as f64 / self.periods as f64;
                // settling takes as long whatever the periods
                let settling = self.settling_seconds.min(self.cpu_seconds);
                let least_cpu = settling + (self.cpu_seconds - settling) * share;
                let least_wall = (least_cpu / jobs.clamp(1, self.runs.max(1)) as f64)
                    .max(self.longest_run_seconds * share);
                (
                    format!("{fewest} to {} periods", self.periods),
                    format!("{} to {cpu}", duration_text(least_cpu)),
                    format!("{} to {wall}", duration_text(least_wall)),
                    format!(
                        "{} to {longest}",
                        duration_text(self.longest_run_seconds * share)
                    ),
                )
            }
            _ => (
                format!("up to {} periods", self.periods),
                cpu,
                wall,
                longest,
            ),
        };
        format!(
            "estimate for runs of {periods}: {} runs, {cpu} of CPU, about {wall} with {jobs} at once (longest run {longest}), memory {} at once, logs {}\n",
            self.runs,
            bytes_text(self.memory),
            bytes_text(self.log_bytes)
        )
    }
}

/// The scene's numeric values that depart most from the seed's, by how many decades: where a
/// run whose numbers turned non-finite most likely went wrong (`why_not_finite`).
pub fn departures(scene: &Scene) -> Vec<(String, String, f64)> {
    let defaults = flat(&Scene::default());
    let mut out: Vec<(String, String, f64)> = flat(scene)
        .into_iter()
        .filter_map(|(key, value)| {
            let (_, default) = defaults.iter().find(|(k, _)| *k == key)?;
            let (v, d) = (value.parse::<f64>().ok()?, default.parse::<f64>().ok()?);
            let decades = (v.abs() / d.abs()).log10().abs();
            (decades.is_finite() && decades >= 0.5).then(|| (key, value_text(&value), decades))
        })
        .collect();
    out.sort_by(|a, b| b.2.total_cmp(&a.2));
    out
}

/// A run's failure as the user reads it: a run whose positions or velocities turned
/// non-finite also names the scene's values furthest from the seed's (the likeliest cause).
pub fn explain_failure(scene: &Scene, e: gdamp_sim::SimError) -> crate::Error {
    if let gdamp_sim::SimError::NotFinite { .. } = e {
        let far: Vec<String> = departures(scene)
            .into_iter()
            .take(3)
            .map(|(k, v, d)| format!("{k} = {v} ({d:.1} decades from the seed's)"))
            .collect();
        if !far.is_empty() {
            return format!(
                "{e}; the scene's values furthest from the seed's, the likeliest cause: {}",
                far.join(", ")
            )
            .into();
        }
    }
    e.into()
}

#[cfg(test)]
mod tests {
    use super::*;

    // where runs stop once steady the line gives the range, from every run stopping at its
    // fewest periods (settling kept whole) to every run taking all of them
    #[test]
    fn a_sweeps_estimate_spans_its_runs_fewest_to_most_periods() {
        let mut e = SweepEstimate {
            runs: 4,
            periods: 20,
            fewest_periods: Some(5),
            settling_seconds: 40.0,
            wall_seconds: 240.0,
            cpu_seconds: 440.0,
            memory: 1e6,
            log_bytes: 1e9,
            longest_run_seconds: 200.0,
        };
        // 40 + 400 x 5/20 = 140 s of CPU; on 2 at once 70 s, but the longest alone 50 s
        let line = e.render(2);
        assert!(line.starts_with("estimate for runs of 5 to 20 periods: 4 runs, 2.33 min to 7.33 min of CPU, about 1.17 min to 4.00 min with 2 at once (longest run 50.0 s to 3.33 min)"), "{line}");
        e.fewest_periods = Some(20);
        assert!(
            e.render(2)
                .starts_with("estimate for runs of up to 20 periods: 4 runs, 7.33 min of CPU"),
            "{}",
            e.render(2)
        );
    }

    fn seed(set: &[&str]) -> Scene {
        Scene::seed_with(&set.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap()
    }

    #[test]
    fn durations_read_as_typed() {
        assert_eq!(parse_duration("90s"), Ok(90.0));
        assert_eq!(parse_duration("30min"), Ok(1800.0));
        assert_eq!(parse_duration(" 12h "), Ok(43_200.0));
        assert_eq!(parse_duration("2d"), Ok(172_800.0));
        assert_eq!(parse_duration("45"), Ok(45.0));
        for bad in ["", "soon", "-1h", "0", "3 weeks", "nanh"] {
            assert!(parse_duration(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn contacts_rise_with_fill_and_inelasticity_and_settle_under_gravity() {
        let at = |set: &[&str]| contacts_per_grain(&seed(set));
        assert!(at(&["particles.count=250"]) < at(&[]));
        assert!(at(&[]) < at(&["particles.count=1000"]));
        assert!(at(&[]) < at(&["material.restitution=0.5"]));
        let bed = ["time.gravity=[0.0,0.0,-9.81]", "drive.amplitude=0.005"];
        assert_eq!(at(&bed), BED_CONTACTS_PER_GRAIN);
        // shaken harder, the bed lifts off
        assert!(at(&["time.gravity=[0.0,0.0,-9.81]", "drive.amplitude=0.05"]) < 1.0);
    }

    #[test]
    fn grains_that_differ_cost_per_step_what_they_were_measured_to() {
        // thread CPU us per step (`cputime`, the lowest of three 500 000-step runs, all in one
        // sitting; BENCHMARKS.md "The cost estimate"): the seed, then grains that differ
        let scene = |file: &str, set: &[&str]| {
            let text = std::fs::read_to_string(format!("../../fixtures/scenes/{file}")).unwrap();
            let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
            Scene::from_toml_with(&text, &set).unwrap()
        };
        let step = |s: &Scene| {
            let e = Estimate::of(s, 1);
            let frames = s.output.frames_per_period as f64 * s.particles.count as f64;
            (e.wall_seconds - frames * step_cost::PER_GRAIN_FRAME) / e.steps
        };
        let seed = step(&scene("seed.toml", &[]));
        let ratio3 = [
            "species[1].radius=0.0013333",
            "species[0].mass_fraction=0.75",
            "species[1].mass_fraction=0.25",
        ];
        let mut off = Vec::new();
        for (what, s, measured) in [
            ("two species", scene("two-species.toml", &[]), 1.80 / 0.94),
            ("lognormal", scene("polydisperse.toml", &[]), 1.84 / 0.94),
            ("1:2 mixture", scene("mixture.toml", &[]), 3.32 / 0.94),
            ("1:3 mixture", scene("mixture.toml", &ratio3), 7.08 / 0.94),
        ] {
            let estimated = step(&s) / seed;
            eprintln!("{what}: estimated {estimated:.2}x the seed's step, measured {measured:.2}x");
            if (estimated / measured - 1.0).abs() >= 0.15 {
                off.push(what);
            }
        }
        assert!(off.is_empty(), "{off:?}");
    }

    #[test]
    fn each_figure_names_the_key_that_drives_it() {
        let scene = seed(&["time.dt=1e-9", "particles.count=200"]);
        let e = Estimate::of(&scene, 2);
        let d = e.drivers(&scene);
        let by = |f: Figure| d.iter().find(|d| d.figure == f).unwrap();
        assert_eq!(by(Figure::Steps).key, "time.dt");
        // the default step over 1e-9 s
        let default = time_step_of(&Scene::default());
        let factor = by(Figure::Steps).factor;
        assert!((factor / (default / 1e-9) - 1.0).abs() < 1e-9, "{d:?}");
        assert_eq!(by(Figure::WallTime).key, "time.dt");
        // fewer grains lower the memory: nothing departs upward, so the key that scales it
        assert_eq!(by(Figure::Memory).key, "particles.count");
        assert_eq!(by(Figure::Memory).factor, 1.0);
    }

    #[test]
    fn a_non_finite_run_names_the_values_furthest_from_the_seed() {
        let scene = seed(&["material.youngs_modulus=2e5", "drive.amplitude=0.02"]);
        let far = departures(&scene);
        assert_eq!(far[0].0, "material.youngs_modulus");
        assert!((far[0].2 - 6.0).abs() < 0.01, "{far:?}");
        // 0.02 against 0.0128 is under half a decade: not named
        assert!(
            far.iter().all(|(k, _, _)| k != "drive.amplitude"),
            "{far:?}"
        );
    }
}
