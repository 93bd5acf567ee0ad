//! The design search (`gdamp design`): the damper whose worst efficiency over a band of
//! amplitudes is highest, for a given grain mass and total length. One cavity's eta is simulated
//! on a grid of grain count, amplitude and gap (cached as sweep runs, resumed by fingerprint);
//! designs of up to K cavities are scored on the interpolated table (`gdamp_analyze::design`);
//! the winner and the reference designs are then simulated whole and their predicted curves
//! set against the simulated ones.

use std::path::{Path, PathBuf};

use gdamp_analyze::design::{
    self, Band, CavityCount, CavitySpec, Coverage, CurvePoint, DesignReport, DesignRole, GridPoint,
    Role, Scored, Search, Table, TableCheck, TablePoint,
};
use gdamp_analyze::design_charts::{design_charts, table_charts};
use gdamp_analyze::study::{chart_place, write_chart};
use gdamp_scene::geometry::digest;
use gdamp_sim::Scene;
use serde::Serialize;

use crate::design_problem::{cavity_combo, common, design_combo, design_plan, simulate};
pub use crate::design_problem::{problem, Context, DesignOptions, Problem, Runs, MAX_FILL};
use crate::plan::{self, Combo};
use crate::{Error, RunResult};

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
    let (dir, stem) = chart_place(path, "design");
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
