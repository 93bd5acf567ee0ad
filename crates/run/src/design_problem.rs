//! What a design is asked (its options, checked against the scene into a `Problem`) and how
//! its candidates are simulated: each candidate's overrides, and the one sweep they all run in.

use std::path::{Path, PathBuf};

use gdamp_analyze::design::{self, Band, CavityCount, CavitySpec, Cell, GridPoint};
use gdamp_sim::Scene;
use serde::Serialize;

use crate::estimate::TimeLimit;
use crate::plan::{self, Combo, Plan};
use crate::{Error, Local, RunResult};

/// What a design is asked for (the command line's flags, checked by [`problem`]).
#[derive(Clone, Debug)]
pub struct DesignOptions {
    pub band: Band,
    /// Drive frequency, Hz (None: the scene's).
    pub frequency: Option<f64>,
    /// Grain mass to share, kg, or grains (None, None: the scene's count).
    pub mass: Option<f64>,
    pub count: Option<usize>,
    /// Most total length along the drive axis, m.
    pub max_length: f64,
    /// Exactly this many cavities, or at most `max_cavities`.
    pub cavities: Option<usize>,
    pub max_cavities: usize,
    /// The cavities' sides across the drive axis, m (None: the scene's container).
    pub cross_section: Option<[f64; 2]>,
    pub length_step: f64,
    pub parts: usize,
    pub points: usize,
    pub simulate_points: usize,
    pub max_periods: u32,
    pub cache: PathBuf,
    /// A table.csv to search on instead of simulating one.
    pub table: Option<PathBuf>,
    pub jobs: Option<usize>,
    pub runners_up: usize,
    pub limit: TimeLimit,
    /// Mesh cavities to score by the effective-gap model beside the table's boxes.
    pub meshes: Vec<PathBuf>,
}

/// How the design reaches its scenes and its user: the base scene with overrides applied (the
/// command line's scene file, `--set`s, and the mesh directory), and a line of progress.
pub struct Context<'a> {
    pub load: &'a dyn Fn(&[String]) -> Result<Scene, Error>,
    pub say: &'a dyn Fn(&str),
}

/// The most of a cavity's volume its grains may fill: random insertion stalls below the
/// engine's 36% in thin boxes, whose walls crowd it (40 grains failed at 27% in a 12 x 20 x 20 mm
/// box).
pub const MAX_FILL: f64 = 0.25;

/// Everything the search is about, checked.
pub struct Problem {
    pub band: Band,
    pub frequency: f64,
    pub count: usize,
    pub cell: Cell,
    pub axis: usize,
    pub max_length: f64,
    pub cavities: CavityCount,
    pub wall_thickness: f64,
    pub max_fill: f64,
    /// The scene's own container with all the grains, when it is a plain box.
    pub scene_box: Option<f64>,
}

/// Checks the options against the scene: what the search is about.
pub fn problem(args: &DesignOptions, base: &Scene) -> Result<Problem, Error> {
    if base.spring().is_some() {
        return Err(
            "design assumes a prescribed drive (cavities independent); the scene's drive \
                    is a spring: give a scene with drive.kind = \"sine\""
                .into(),
        );
    }
    if base.has_meshes() {
        return Err(
            "design builds box cavities; the scene's container is a mesh: give a scene \
                    without container.mesh or obstacles"
                .into(),
        );
    }
    let band = args.band;
    let frequency = args.frequency.unwrap_or(base.drive.frequency);
    if !(frequency.is_finite() && frequency > 0.0) {
        return Err(format!("--frequency {frequency}: give a positive frequency in Hz").into());
    }
    let radius = base.particles.radius;
    let count = match (args.mass, args.count) {
        (Some(m), _) => {
            if !(m.is_finite() && m > 0.0) {
                return Err(format!("--mass {m}: give a positive mass in kg").into());
            }
            let n = (m / base.particle_mass()).round() as usize;
            if n == 0 {
                return Err(format!(
                    "--mass {m} kg is less than one grain ({:.3e} kg)",
                    base.particle_mass()
                )
                .into());
            }
            n
        }
        (None, Some(n)) => n,
        (None, None) => base.particles.count,
    };
    let axis = base.drive.axis.index();
    let across: Vec<usize> = (0..3).filter(|&i| i != axis).collect();
    let cross_section = match args.cross_section {
        Some(pair) => pair,
        None => {
            let size = base
                .container
                .cavities
                .first()
                .map(|c| c.size)
                .unwrap_or(base.container.size);
            [size[across[0]], size[across[1]]]
        }
    };
    if cross_section.iter().any(|s| *s <= 2.0 * radius) {
        return Err(format!(
            "--cross-section {:.1} x {:.1} mm is too small for grains of diameter {:.1} mm: \
             each side must exceed one grain",
            cross_section[0] * 1e3,
            cross_section[1] * 1e3,
            2e3 * radius
        )
        .into());
    }
    let cell = Cell {
        cross_section,
        radius,
    };
    let cavities = match args.cavities {
        Some(k) => CavityCount::Exactly(k),
        None => CavityCount::AtMost(args.max_cavities),
    };
    let most = match cavities {
        CavityCount::Exactly(k) | CavityCount::AtMost(k) => k,
    };
    if most == 0 {
        return Err("a design needs at least one cavity (--cavities / --max-cavities >= 1)".into());
    }
    if matches!(cavities, CavityCount::Exactly(_)) && args.parts < most {
        return Err(format!(
            "--parts {} cannot fill {most} cavities: give --parts >= the number of cavities",
            args.parts
        )
        .into());
    }
    if count < args.parts {
        return Err(format!(
            "{count} grains cannot be shared in {} parts: give more grains or fewer --parts",
            args.parts
        )
        .into());
    }
    if !(args.length_step.is_finite() && args.length_step > 0.0) {
        return Err(format!(
            "--length-step {}: give a positive length in m",
            args.length_step
        )
        .into());
    }
    let max_fill = MAX_FILL.min(gdamp_sim::insert::MAX_INSERTION_FRACTION);
    let wall_thickness = base.container.wall_thickness;
    if !(args.max_length.is_finite() && args.max_length > 0.0) {
        return Err(format!(
            "--max-length {}: give a positive length in m",
            args.max_length
        )
        .into());
    }
    // the fewest cavities hold the grains in the least length: one box of them all
    let shortest = cell.min_length(count as f64, max_fill);
    if shortest > args.max_length {
        return Err(format!(
            "{count} grains of diameter {:.1} mm need a cavity at least {:.1} mm long at {:.1} x \
             {:.1} mm (random insertion fills at most {:.0}% of it): raise --max-length, widen \
             --cross-section or use fewer grains",
            2e3 * radius,
            shortest * 1e3,
            cross_section[0] * 1e3,
            cross_section[1] * 1e3,
            100.0 * max_fill
        )
        .into());
    }
    if let CavityCount::Exactly(k) = cavities {
        let parts = design::share(count, &vec![1; k]);
        let least: f64 = parts
            .iter()
            .map(|&n| cell.min_length(n as f64, max_fill))
            .sum::<f64>()
            + wall_thickness * (k - 1) as f64;
        if least > args.max_length {
            return Err(format!(
                "{k} cavities for {count} grains need at least {:.1} mm: raise --max-length or \
                 give fewer --cavities",
                least * 1e3
            )
            .into());
        }
    }
    let scene_box = base
        .container
        .cavities
        .is_empty()
        .then_some(base.container.size[axis]);
    Ok(Problem {
        band,
        frequency,
        count,
        cell,
        axis,
        max_length: args.max_length,
        cavities,
        wall_thickness,
        max_fill,
        scene_box,
    })
}

/// The run plan of every cavity and design run.
pub(crate) fn design_plan(max_periods: u32) -> Plan {
    Plan::UntilSteady {
        tol: 0.01,
        min: 4.min(max_periods),
        max: max_periods,
    }
}

/// The sizes of a box of `length` along the drive axis with the problem's cross-section.
pub(crate) fn size_text(p: &Problem, length: f64) -> String {
    let mut size = [0.0; 3];
    let mut across = p.cell.cross_section.iter();
    for (i, s) in size.iter_mut().enumerate() {
        *s = if i == p.axis {
            length
        } else {
            *across.next().expect("two sides across")
        };
    }
    format!(
        "[{},{},{}]",
        plan::number_text(size[0]),
        plan::number_text(size[1]),
        plan::number_text(size[2])
    )
}

/// Overrides every run shares: the frequency, a run name that does not depend on the scene
/// file's, and fewer frames (the table needs eta, not pictures; the regime still reads).
pub(crate) fn common(p: &Problem, base: &Scene) -> Combo {
    let mut c: Combo = vec![
        ("name".into(), "\"design\"".into()),
        ("drive.frequency".into(), plan::number_text(p.frequency)),
        ("output.frames_per_period".into(), "25".into()),
    ];
    if !base.container.cavities.is_empty() {
        c.push(("container.cavities".into(), "[]".into()));
    }
    c
}

/// A cavity run: (varied values, all overrides).
pub(crate) fn cavity_combo(p: &Problem, base: &Scene, g: &GridPoint) -> (Combo, Combo) {
    let varied: Combo = vec![
        ("particles.count".into(), g.count.to_string()),
        ("container.size".into(), size_text(p, g.length)),
        ("drive.amplitude".into(), plan::number_text(g.amplitude)),
    ];
    let mut all = common(p, base);
    all.extend(varied.clone());
    (varied, all)
}

/// A whole design as one multicomponent scene at one amplitude.
pub(crate) fn design_combo(
    p: &Problem,
    base: &Scene,
    cavities: &[CavitySpec],
    amplitude: f64,
) -> (Combo, Combo) {
    let list: Vec<String> = cavities
        .iter()
        .map(|c| format!("{{size={},count={}}}", size_text(p, c.length), c.count))
        .collect();
    let mut all = common(p, base);
    all.retain(|(k, _)| k != "container.cavities");
    let varied: Combo = vec![
        ("container.cavities".into(), format!("[{}]", list.join(","))),
        ("drive.amplitude".into(), plan::number_text(amplitude)),
    ];
    all.push(("container.split".into(), "\"count\"".into()));
    all.extend(varied.clone());
    (varied, all)
}

/// The one place this command simulates: the points as one sweep of the run library in `dir`
/// (`dir/runs`), each resumed by its fingerprint (a finished run is not run again), on local
/// threads. `points`: (the values that name the run, every override). Returns the results in
/// order, how many runs were run now and how many were reused. The base scene, the jobs and
/// the time limit are the command's (`args`).
pub(crate) fn simulate(
    args: &DesignOptions,
    cx: &Context,
    points: &[(Combo, Combo)],
    plan: &Plan,
    dir: &Path,
) -> Result<(Vec<RunResult>, usize, usize), Error> {
    let (jobs, limit) = (args.jobs, args.limit);
    if points.is_empty() {
        return Ok((Vec::new(), 0, 0)); // nothing to run: leave the cache untouched
    }
    // a point asked twice (a design listed in two roles) is one run
    let mut unique: Vec<&(Combo, Combo)> = Vec::new();
    let at: Vec<usize> = points
        .iter()
        .map(|p| match unique.iter().position(|u| u.0 == p.0) {
            Some(i) => i,
            None => {
                unique.push(p);
                unique.len() - 1
            }
        })
        .collect();
    let mut all = Vec::with_capacity(unique.len());
    for (named, every) in unique {
        let scene = (cx.load)(&plan::overrides(every))
            .map_err(|e| format!("design point {}: {e}", plan::overrides(named).join(" ")))?;
        all.push(crate::Point::new(
            plan::run_name(named),
            named.clone(),
            scene,
            plan.clone(),
        ));
    }
    let local = Local::new(jobs);
    let found = crate::SweepDir::at(dir).results(&all);
    let to_run = crate::sweep::unfinished(&all, &found);
    let todo = to_run.clone().count();
    if todo > 0 {
        let threads = local.threads(todo);
        let estimate = crate::estimate::preflight_sweep(to_run, threads, dir, limit, false, true)?;
        (cx.say)(estimate.render(threads).trim_end());
    }
    let outcome = crate::sweep::run(dir, &all, &local, &crate::sweep::Quiet)?;
    if outcome.started > 0 {
        (cx.say)(&format!(
            "simulated {} runs ({} already finished) -> {}",
            outcome.started,
            outcome.reused(),
            dir.join("runs").display()
        ));
    }
    let (started, reused) = (outcome.started, outcome.reused());
    let mut results = Vec::with_capacity(all.len());
    for (point, r) in all.iter().zip(outcome.results) {
        results.push(r.ok_or_else(|| format!("run {} left no result", point.name))?);
    }
    Ok((
        at.iter().map(|&i| results[i].clone()).collect(),
        started,
        reused,
    ))
}

/// Runs a stage simulated now, took from the cache, and that gave no eta.
#[derive(Serialize)]
pub struct Runs {
    pub simulated: usize,
    pub reused: usize,
    pub failed: usize,
}
