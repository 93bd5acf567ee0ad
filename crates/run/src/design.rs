//! The design search (`gdamp design`): the damper whose worst efficiency over a band of
//! amplitudes is highest, for a given grain mass and total length. One cavity's eta is simulated
//! on a grid of grain count, amplitude and gap (cached as sweep runs, resumed by fingerprint);
//! designs of up to K cavities are scored on the interpolated table (`gdamp_analyze::design`);
//! the winner and the reference designs are then simulated whole and their predicted curves
//! set against the simulated ones.

use std::path::{Path, PathBuf};

use gdamp_analyze::design::{
    self, Band, CavityCount, CavitySpec, Cell, Coverage, CurvePoint, DesignReport, DesignRole,
    GridPoint, Role, Scored, Search, Table, TableCheck, TablePoint,
};
use gdamp_analyze::design_charts::{design_charts, table_charts};
use gdamp_analyze::study::write_chart;
use gdamp_scene::geometry::digest;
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
fn design_plan(max_periods: u32) -> Plan {
    Plan::UntilSteady {
        tol: 0.01,
        min: 4.min(max_periods),
        max: max_periods,
    }
}

/// The sizes of a box of `length` along the drive axis with the problem's cross-section.
fn size_text(p: &Problem, length: f64) -> String {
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
fn cavity_combo(p: &Problem, base: &Scene, g: &GridPoint) -> (Combo, Combo) {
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
fn design_combo(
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
    let to_run = crate::estimate::unfinished(&all, &found);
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

/// The directory of the table for this material, grain, drive and cross-section: what every
/// cavity run shares (the runs' own fingerprints hold the rest).
fn table_dir(args: &DesignOptions, p: &Problem, base: &Scene) -> PathBuf {
    let mut id = base.clone();
    id.name = String::new();
    id.drive.amplitude = 1.0;
    id.drive.frequency = p.frequency;
    id.particles.count = 1;
    id.container = Default::default();
    id.time.periods = 1;
    let key = format!(
        "{}\n# cross-section {:?}\n# plan {:?}",
        id.to_toml(),
        p.cell.cross_section,
        design_plan(args.max_periods)
    );
    args.cache.join(format!(
        "r{:.2}mm-{:.0}x{:.0}mm-{}Hz-{}",
        p.cell.radius * 1e3,
        p.cell.cross_section[0] * 1e3,
        p.cell.cross_section[1] * 1e3,
        plan::number_text(p.frequency),
        &digest(key.as_bytes())[..12]
    ))
}

fn point_of(role: Role, g: &GridPoint, r: &RunResult) -> Option<TablePoint> {
    Some(TablePoint {
        role,
        count: g.count,
        length: g.length,
        amplitude: g.amplitude,
        eta: r.eta_mean?,
        eta_std: r.eta_std,
        eta_stderr: r.eta_stderr,
        periods: r.periods,
        regime: r.regime.clone(),
    })
}

/// Runs a stage simulated now, took from the cache, and that gave no eta.
#[derive(Serialize)]
pub struct Runs {
    pub simulated: usize,
    pub reused: usize,
    pub failed: usize,
}

#[derive(Serialize)]
/// The search and its verification, as `gdamp design --json` prints it.
pub struct Output {
    pub band: Band,
    pub frequency: f64,
    pub count: usize,
    pub mass: f64,
    pub max_length: f64,
    pub cross_section: [f64; 2],
    pub max_cavities: usize,
    pub exactly: bool,
    pub table_dir: Option<String>,
    pub table: TableCheck,
    pub table_runs: Runs,
    pub design_runs: Runs,
    pub designs_searched: u64,
    pub amplitudes: Vec<f64>,
    pub designs: Vec<DesignReport>,
    /// `--mesh` cavities scored by the effective-gap model, best first (the best simulated).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub meshes: Vec<crate::design_mesh::MeshCandidate>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mesh_runs: Option<Runs>,
    pub wall_time_s: f64,
}

/// The whole design: the table (read, or simulated and cached), the search, the winner and the
/// reference designs simulated whole; with the table, for the charts.
pub fn run(args: &DesignOptions, base: &Scene, cx: &Context) -> Result<(Output, Table), Error> {
    let started = std::time::Instant::now();
    let p = problem(args, base)?;
    let mesh_scenes = crate::design_mesh::load(args, &p, &common(&p, base), cx)?;
    let cover = Coverage {
        band: p.band,
        total_count: p.count,
        parts: args.parts,
        max_length: p.max_length,
        max_fill: p.max_fill,
    };
    let plan = design_plan(args.max_periods);
    let dir = table_dir(args, &p, base);

    // the table: from a file, or simulated (and cached) on the grid this search needs
    let (table, table_runs) = match &args.table {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| format!("cannot read the design table {}: {e}", path.display()))?;
            let t =
                Table::from_csv(p.cell, &text).map_err(|e| format!("{}: {e}", path.display()))?;
            let (lo, hi) = t.amplitude_range();
            if p.band.min < lo * (1.0 - 1e-9) || p.band.max > hi * (1.0 + 1e-9) {
                return Err(format!(
                    "{} covers amplitudes {:.1}-{:.1} mm; the band {:.1}-{:.1} mm lies outside \
                     it: give a band inside it, or build a table for this band (without --table)",
                    path.display(),
                    lo * 1e3,
                    hi * 1e3,
                    p.band.min * 1e3,
                    p.band.max * 1e3
                )
                .into());
            }
            (
                t,
                Runs {
                    simulated: 0,
                    reused: 0,
                    failed: 0,
                },
            )
        }
        None => {
            let mut want = design::grid(&p.cell, &cover);
            want.extend(design::check_points(&p.cell, &cover));
            let combos: Vec<(Combo, Combo)> =
                want.iter().map(|g| cavity_combo(&p, base, g)).collect();
            let (results, ran, reused) = simulate(args, cx, &combos, &plan, &dir)?;
            let points: Vec<TablePoint> = want
                .iter()
                .zip(&results)
                .filter_map(|(g, r)| point_of(g.role, g, r))
                .collect();
            let failed = results.len() - points.len();
            for r in results.iter().filter(|r| r.eta_mean.is_none()) {
                (cx.say)(&format!(
                    "warning: cavity run {} gave no eta ({}); the table goes without it",
                    r.name,
                    r.error.as_deref().unwrap_or("no steady periods")
                ));
            }
            let t = Table::new(p.cell, points);
            std::fs::write(dir.join("table.csv"), t.to_csv())
                .map_err(|e| format!("cannot write {}: {e}", dir.join("table.csv").display()))?;
            (
                t,
                Runs {
                    simulated: ran,
                    reused,
                    failed,
                },
            )
        }
    };
    let check = table.check();

    // the search, and the reference designs ranked among its designs
    let mut amplitudes = p.band.samples(args.points);
    let simulated_at = if args.simulate_points == 0 {
        Vec::new()
    } else {
        p.band.samples(args.simulate_points)
    };
    amplitudes.extend(&simulated_at);
    amplitudes.sort_by(f64::total_cmp);
    amplitudes.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    let spec = Search {
        total_count: p.count,
        max_length: p.max_length,
        cavities: p.cavities,
        wall_thickness: p.wall_thickness,
        length_step: args.length_step,
        count_parts: args.parts,
        max_fill: p.max_fill,
        amplitudes: amplitudes.clone(),
        keep: 400,
    };
    let three = design::evaluate(
        &table,
        &design::three_part(p.count, p.max_length, p.wall_thickness),
        &amplitudes,
    );
    let scene_box = p.scene_box.map(|l| {
        design::evaluate(
            &table,
            &[CavitySpec {
                length: l,
                count: p.count,
            }],
            &amplitudes,
        )
    });
    let references: Vec<(DesignRole, Scored)> = [
        (DesignRole::ThreePart, Some(three)),
        (DesignRole::Scene, scene_box),
    ]
    .into_iter()
    .filter_map(|(role, s)| match s? {
        Ok(s) => Some((role, s)),
        Err(e) => {
            (cx.say)(&format!("warning: the {} is left out: {e}", role.label()));
            None
        }
    })
    .collect();
    let thresholds: Vec<f64> = references.iter().map(|r| r.1.eta_min).collect();
    let found = design::search(&table, &spec, &thresholds)?;
    let single = design::search(
        &table,
        &Search {
            cavities: CavityCount::Exactly(1),
            keep: 1,
            ..spec.clone()
        },
        &[],
    )?;
    let listed = design::distinct(&found.best, 1 + args.runners_up);
    let mut chosen: Vec<(DesignRole, Scored, Option<u64>)> = Vec::new();
    for (k, d) in listed.into_iter().enumerate() {
        let role = if k == 0 {
            DesignRole::Winner
        } else {
            DesignRole::RunnerUp
        };
        let rank = found
            .best
            .iter()
            .position(|b| *b == d)
            .map(|i| i as u64 + 1);
        chosen.push((role, d, rank));
    }
    if let Some(s) = single.best.first() {
        chosen.push((DesignRole::BestSingleBox, s.clone(), None));
    }
    for ((role, s), better) in references.into_iter().zip(&found.better_than) {
        chosen.push((role, s, Some(better + 1)));
    }

    // the winner and the references simulated whole
    let verify: Vec<usize> = chosen
        .iter()
        .enumerate()
        .filter(|(_, c)| c.0 != DesignRole::RunnerUp)
        .map(|(i, _)| i)
        .collect();
    let mut combos = Vec::new();
    for &i in &verify {
        for &a in &simulated_at {
            combos.push(design_combo(&p, base, &chosen[i].1.cavities, a));
        }
    }
    let (sims, ran, reused) = simulate(args, cx, &combos, &plan, &dir)?;
    let design_runs = Runs {
        simulated: ran,
        reused,
        failed: sims.iter().filter(|r| r.eta_mean.is_none()).count(),
    };
    for r in sims.iter().filter(|r| r.eta_mean.is_none()) {
        (cx.say)(&format!(
            "warning: design run {} gave no eta ({})",
            r.name,
            r.error.as_deref().unwrap_or("no steady periods")
        ));
    }
    let mut reports = Vec::new();
    for (i, (role, s, rank)) in chosen.iter().enumerate() {
        let own: Vec<&RunResult> = match verify.iter().position(|&v| v == i) {
            Some(k) => sims[k * simulated_at.len()..(k + 1) * simulated_at.len()]
                .iter()
                .collect(),
            None => Vec::new(),
        };
        let curve: Vec<CurvePoint> = amplitudes
            .iter()
            .zip(&s.eta)
            .map(|(&a, &e)| {
                let sim = simulated_at
                    .iter()
                    .position(|&b| (a - b).abs() < 1e-12)
                    .and_then(|j| own.get(j));
                CurvePoint {
                    amplitude: a,
                    eta_predicted: e,
                    eta_simulated: sim.and_then(|r| r.eta_mean),
                    eta_simulated_std: sim.and_then(|r| r.eta_std),
                }
            })
            .collect();
        let sim: Vec<f64> = curve.iter().filter_map(|c| c.eta_simulated).collect();
        let pred_there: Vec<f64> = curve
            .iter()
            .filter(|c| c.eta_simulated.is_some())
            .map(|c| c.eta_predicted)
            .collect();
        let complete = !own.is_empty() && sim.len() == simulated_at.len();
        reports.push(DesignReport {
            role: *role,
            total_length: s.cavities.iter().map(|c| c.length).sum::<f64>()
                + p.wall_thickness * (s.cavities.len().max(1) - 1) as f64,
            cavities: s.cavities.clone(),
            eta_min: s.eta_min,
            eta_mean: s.eta_mean,
            rank: *rank,
            eta_simulated_min: complete.then(|| sim.iter().copied().fold(f64::INFINITY, f64::min)),
            eta_simulated_mean: complete.then(|| sim.iter().sum::<f64>() / sim.len() as f64),
            eta_predicted_min_at_simulated: complete
                .then(|| pred_there.iter().copied().fold(f64::INFINITY, f64::min)),
            eta_curve: curve,
        });
    }
    let (meshes, mesh_runs) = if args.meshes.is_empty() {
        (Vec::new(), None)
    } else {
        let (m, r) = crate::design_mesh::candidates(
            args,
            &mesh_scenes,
            &p,
            &common(&p, base),
            cx,
            &amplitudes,
            &simulated_at,
            &plan,
            &dir,
        )?;
        (m, Some(r))
    };
    let out = Output {
        band: p.band,
        frequency: p.frequency,
        count: p.count,
        mass: p.count as f64 * base.particle_mass(),
        max_length: p.max_length,
        cross_section: p.cell.cross_section,
        max_cavities: match p.cavities {
            CavityCount::Exactly(k) | CavityCount::AtMost(k) => k,
        },
        exactly: matches!(p.cavities, CavityCount::Exactly(_)),
        table_dir: args.table.is_none().then(|| dir.display().to_string()),
        table: check,
        table_runs,
        design_runs,
        designs_searched: found.evaluated,
        amplitudes,
        designs: reports,
        meshes,
        mesh_runs,
        wall_time_s: started.elapsed().as_secs_f64(),
    };
    Ok((out, table))
}

/// Writes the charts: FILE.png/.svg (the simulated designs against their predictions),
/// FILE-candidates, FILE-table-amplitudes and FILE-table-counts.
pub fn write_charts(path: &Path, out: &Output, table: &Table) -> Result<Vec<PathBuf>, Error> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "design".into());
    let (simulated, candidates) = design_charts(out.band, out.max_length, &out.designs);
    let mut files = write_chart(dir, &stem, &simulated)?;
    files.extend(write_chart(
        dir,
        &format!("{stem}-candidates"),
        &candidates,
    )?);
    let (by_amplitude, by_count) = table_charts(table);
    files.extend(write_chart(
        dir,
        &format!("{stem}-table-amplitudes"),
        &by_amplitude,
    )?);
    files.extend(write_chart(
        dir,
        &format!("{stem}-table-counts"),
        &by_count,
    )?);
    Ok(files)
}

fn cavities_text(c: &[CavitySpec]) -> String {
    c.iter()
        .map(|c| format!("{:.0} mm x {}", c.length * 1e3, c.count))
        .collect::<Vec<_>>()
        .join(" + ")
}

fn opt(v: Option<f64>) -> String {
    v.map(|v| format!("{v:.3}")).unwrap_or_else(|| "-".into())
}

/// The design as text.
pub fn render(o: &Output) -> String {
    let mut s = format!(
        "design for A = {:.1}-{:.1} mm at {} Hz: {} grains ({:.4} kg), at most {:.0} mm long, \
         cavities {:.1} x {:.1} mm across, {} {} cavities\n",
        o.band.min * 1e3,
        o.band.max * 1e3,
        plan::number_text(o.frequency),
        o.count,
        o.mass,
        o.max_length * 1e3,
        o.cross_section[0] * 1e3,
        o.cross_section[1] * 1e3,
        if o.exactly { "exactly" } else { "up to" },
        o.max_cavities
    );
    let t = &o.table;
    s += &format!(
        "table: {} grid runs + {} held-out ({} simulated now, {} from the cache, {} failed){}\n",
        t.grid_points,
        t.held_out.len(),
        o.table_runs.simulated,
        o.table_runs.reused,
        o.table_runs.failed,
        o.table_dir
            .as_ref()
            .map(|d| format!(" in {d}"))
            .unwrap_or_default()
    );
    s += &format!(
        "  interpolation against the held-out runs: rms {}, max {} (median period noise, standard \
         error: {})\n",
        opt(t.interpolation_rms),
        opt(t.interpolation_max),
        opt(t.stderr_median)
    );
    s += &format!(
        "  quasi-particle model against the {} grid runs where it applies (A >= A_0): mean {}, \
         rms {}, max {} (model minus simulation)\n",
        t.model_points,
        t.model_mean
            .map(|v| format!("{v:+.3}"))
            .unwrap_or_else(|| "-".into()),
        opt(t.model_rms),
        opt(t.model_max)
    );
    s += &format!(
        "searched {} designs; eta over {} amplitudes of the band, predicted (simulated whole at {}):\n\n",
        o.designs_searched,
        o.amplitudes.len(),
        o.designs
            .iter()
            .find(|d| d.eta_simulated_min.is_some())
            .map(|d| d.eta_curve.iter().filter(|c| c.eta_simulated.is_some()).count())
            .unwrap_or(0)
    );
    s += "rank\tdesign\t\teta_min\teta_mean\tsim_min\tsim_mean\tlength\tcavities (length x grains)\n";
    for d in &o.designs {
        s += &format!(
            "{}\t{:<16}\t{:.3}\t{:.3}\t\t{}\t{}\t{:.0} mm\t{}\n",
            d.rank.map(|r| r.to_string()).unwrap_or_else(|| "-".into()),
            d.role.label(),
            d.eta_min,
            d.eta_mean,
            opt(d.eta_simulated_min),
            opt(d.eta_simulated_mean),
            d.total_length * 1e3,
            cavities_text(&d.cavities)
        );
    }
    let shown: Vec<&DesignReport> = o
        .designs
        .iter()
        .filter(|d| d.eta_simulated_min.is_some())
        .collect();
    if !shown.is_empty() {
        s += "\neta(A), predicted / simulated (std)\nA mm";
        for d in &shown {
            s += &format!("\t{}", d.role.label());
        }
        s += "\n";
        for (k, a) in o.amplitudes.iter().enumerate() {
            if shown[0].eta_curve[k].eta_simulated.is_none() {
                continue;
            }
            s += &format!("{:.1}", a * 1e3);
            for d in &shown {
                let c = &d.eta_curve[k];
                s += &format!(
                    "\t{:.3} / {} ({})",
                    c.eta_predicted,
                    opt(c.eta_simulated),
                    opt(c.eta_simulated_std)
                );
            }
            s += "\n";
        }
    }
    if !o.meshes.is_empty() {
        s += &crate::design_mesh::render(&o.meshes);
    }
    s += &format!("{:.1} s wall\n", o.wall_time_s);
    s
}
