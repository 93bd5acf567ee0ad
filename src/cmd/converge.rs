//! `gdamp converge`: the scene at a ladder of time steps with both contact models; cost (wall
//! time per simulated period) against error (eta against the finest run of the same model;
//! restitution against the model's value from one collision), and where each method breaks down.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use gdamp_analyze::study::{write_chart, write_results, Chart, Curve, Marks, ResultColumn};
use gdamp_sim::collide::{collide, Target};
use gdamp_sim::observer::{Observer, ObserverError, PeriodSummary, Sampling};
use gdamp_sim::scene::ContactModel;
use gdamp_sim::{Scene, Simulation};

use crate::scene_args::{CliResult, SceneArgs};

/// The default ladder of dt / tau_H: tau_H/10 to tau_H/200.
pub const LADDER: [f64; 9] = [
    1.0 / 10.0,
    1.0 / 14.0,
    1.0 / 20.0,
    1.0 / 30.0,
    1.0 / 50.0,
    1.0 / 70.0,
    1.0 / 100.0,
    1.0 / 140.0,
    1.0 / 200.0,
];

/// Relative error beyond which a point counts as no longer accurate.
pub const ACCURACY: f64 = 0.01;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// Directory for converge.csv/.parquet and the chart (default: converge-SCENE).
    #[arg(short = 'o', long = "output")]
    output: Option<PathBuf>,
    /// Drive periods per run (default: the scene's time.periods).
    #[arg(long)]
    periods: Option<u32>,
    /// Time steps as fractions of the Hertz contact time (default: 1/10 .. 1/200, 9 steps).
    #[arg(long, value_delimiter = ',', value_name = "F1,F2,...")]
    fractions: Vec<f64>,
    /// Runs at once (default: the available cores).
    #[arg(long)]
    jobs: Option<usize>,
}

/// Keeps the per-period efficiencies and nothing else.
#[derive(Default)]
struct Periods(Vec<PeriodSummary>);

impl Observer for Periods {
    fn period(&mut self, p: &PeriodSummary) -> Result<(), ObserverError> {
        self.0.push(*p);
        Ok(())
    }
}

#[derive(Clone, Debug, Default)]
struct Point {
    model: String,
    fraction: f64,
    dt: f64,
    steps_per_period: f64,
    periods: u32,
    steps: u64,
    wall: f64,
    /// Wall time per simulated period, s (from the steps done, so also for a run that failed).
    cost: f64,
    eta_mean: Option<f64>,
    eta_stderr: Option<f64>,
    eta_error: Option<f64>,
    /// The error that the period-to-period spread alone gives: the standard errors of this run
    /// and the finest combined, relative to the finest eta.
    eta_noise: Option<f64>,
    restitution_particle: Option<f64>,
    restitution_wall: Option<f64>,
    restitution_error: Option<f64>,
    /// ok, inaccurate, blows-up, loses-particles.
    status: String,
    error: Option<String>,
}

fn scene_at(base: &Scene, model: ContactModel, fraction: f64) -> Scene {
    let mut s = base.clone();
    s.contact.model = model;
    s.time.dt = None;
    s.time.dt_fraction = Some(fraction);
    s
}

fn run_point(scene: &Scene, periods: u32) -> Point {
    let c = Simulation::constants_of(scene);
    let mut p = Point {
        model: scene.contact.model.name().into(),
        fraction: scene.time.dt_fraction.unwrap_or(f64::NAN),
        dt: c.dt,
        steps_per_period: c.steps_per_period,
        status: "ok".into(),
        ..Point::default()
    };
    // restitution through the engine at the scene's reference speed, both contact kinds
    let v = c.contacts.reference_velocity;
    let mut worst: Option<f64> = None;
    for target in [Target::Particle, Target::Wall] {
        if let Ok(r) = collide(scene, target, v) {
            let err = (r.restitution - r.restitution_model).abs() / r.restitution_model;
            worst = Some(worst.map_or(err, |w: f64| w.max(err)));
            match target {
                Target::Particle => p.restitution_particle = Some(r.restitution),
                Target::Wall => p.restitution_wall = Some(r.restitution),
            }
        }
    }
    p.restitution_error = worst;
    let started = std::time::Instant::now();
    let mut obs = Periods::default();
    let outcome = Simulation::new(scene)
        .map_err(|e| e.to_string())
        .and_then(|mut sim| {
            let sampling = Sampling::default();
            let r = sim.run_periods(periods as u64, &sampling, &mut obs);
            p.steps = sim.step_index();
            r.map_err(|e| {
                p.status = if e.kind() == "escaped" {
                    "loses-particles".into()
                } else {
                    "blows-up".into()
                };
                e.to_string()
            })
        });
    p.wall = started.elapsed().as_secs_f64();
    p.cost = if p.steps > 0 {
        p.wall * c.steps_per_period / p.steps as f64
    } else {
        f64::NAN
    };
    p.periods = obs.0.len() as u32;
    if let Err(e) = outcome {
        if p.status == "ok" {
            p.status = "blows-up".into();
        }
        p.error = Some(e);
    }
    let eff: Vec<f64> = obs.0.iter().map(|q| q.efficiency).collect();
    if let Some(s) = gdamp_analyze::steady::detect(&eff) {
        p.eta_mean = Some(s.mean);
        p.eta_stderr = Some(s.stderr);
    }
    p
}

/// Errors against the finest run of each model; the status of points beyond 1%.
fn grade(points: &mut [Point]) {
    let mut models: Vec<String> = points.iter().map(|p| p.model.clone()).collect();
    models.sort();
    models.dedup();
    for m in models {
        let finest = points
            .iter()
            .filter(|p| p.model == m && p.eta_mean.is_some() && p.status == "ok")
            .min_by(|a, b| a.fraction.total_cmp(&b.fraction))
            .map(|p| (p.eta_mean, p.eta_stderr.unwrap_or(0.0)));
        for p in points.iter_mut().filter(|p| p.model == m) {
            (p.eta_error, p.eta_noise) = match (p.eta_mean, finest) {
                (Some(e), Some((Some(f), sf))) if p.error.is_none() => (
                    Some((e - f).abs() / f.abs()),
                    Some(p.eta_stderr.unwrap_or(0.0).hypot(sf) / f.abs()),
                ),
                _ => (None, None),
            };
            // a difference within twice the statistical noise is not a time-step error
            let beyond_noise = p
                .eta_error
                .is_some_and(|e| e > 2.0 * p.eta_noise.unwrap_or(0.0));
            let bad = (beyond_noise && p.eta_error.is_some_and(|e| e > ACCURACY))
                || p.restitution_error.is_some_and(|e| e > ACCURACY);
            if p.status == "ok" && bad {
                p.status = "inaccurate".into();
            }
        }
    }
}

pub fn main(args: Args) -> CliResult {
    let base = args.scene.load()?;
    let periods = args.periods.unwrap_or(base.time.periods).max(1);
    let fractions: Vec<f64> = if args.fractions.is_empty() {
        LADDER.to_vec()
    } else {
        args.fractions.clone()
    };
    for f in &fractions {
        if !(f.is_finite() && *f > 0.0 && *f <= 0.5) {
            return Err(format!(
                "--fractions: {f} is not a fraction of a contact time in (0, 0.5]"
            )
            .into());
        }
    }
    let mut scenes = Vec::new();
    for model in [ContactModel::Viscoelastic, ContactModel::Hertz] {
        for &f in &fractions {
            scenes.push(scene_at(&base, model, f));
        }
    }
    let dir = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("converge-{}", base.name)));
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let threads = super::job_count(args.jobs, scenes.len());
    eprintln!(
        "{}: {} time steps x 2 models, {periods} periods each, {threads} jobs -> {}",
        base.name,
        fractions.len(),
        dir.display()
    );
    // the finest runs are the longest: start them first
    let mut order: Vec<usize> = (0..scenes.len()).collect();
    order.sort_by(|&a, &b| {
        let f = |i: usize| scenes[i].time.dt_fraction.unwrap_or(0.0);
        f(a).total_cmp(&f(b))
    });
    let next = AtomicUsize::new(0);
    let done = Mutex::new(vec![None; scenes.len()]);
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&i) = order.get(k) else { break };
                let p = run_point(&scenes[i], periods);
                eprintln!(
                    "{} dt = tau_H/{:.0}: {} ({:.2} s per period)",
                    p.model,
                    1.0 / p.fraction,
                    p.status,
                    p.cost
                );
                done.lock().expect("no worker panics")[i] = Some(p);
            });
        }
    });
    let mut points: Vec<Point> = done
        .into_inner()
        .expect("no worker panics")
        .into_iter()
        .flatten()
        .collect();
    grade(&mut points);
    let mut written = write_results(&dir, "converge", &columns(&points))?;
    written.extend(write_chart(&dir, "converge", &chart(&base.name, &points))?);
    println!(
        "{:>12} {:>8} {:>11} {:>10} {:>9} {:>10} {:>10} {:>10} {:>10}  status",
        "model", "tau_H/dt", "dt [s]", "s/period", "eta", "eta err", "noise", "e_pp", "e err"
    );
    for p in &points {
        let o = |x: Option<f64>, d: usize| x.map_or("-".to_string(), |v| format!("{v:.d$}"));
        let pct = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{:.3}%", 100.0 * v));
        println!(
            "{:>12} {:>8.0} {:>11.3e} {:>10.3} {:>9} {:>10} {:>10} {:>10} {:>10}  {}",
            p.model,
            1.0 / p.fraction,
            p.dt,
            p.cost,
            o(p.eta_mean, 4),
            pct(p.eta_error),
            pct(p.eta_noise),
            o(p.restitution_particle, 4),
            pct(p.restitution_error),
            p.status
        );
    }
    for m in ["viscoelastic", "hertz"] {
        match recommended(&points, m) {
            Some(p) => println!(
                "{m}: cheapest time step within {:.0}% of the finest (or its noise): dt = tau_H/{:.0} = {:.3e} s, {:.3} s per period",
                100.0 * ACCURACY,
                1.0 / p.fraction,
                p.dt,
                p.cost
            ),
            None => println!("{m}: no time step is within {:.0}%", 100.0 * ACCURACY),
        }
    }
    for w in written {
        eprintln!("wrote {}", w.display());
    }
    Ok(())
}

/// The largest time step such that it and every finer one are accurate.
fn recommended<'a>(points: &'a [Point], model: &str) -> Option<&'a Point> {
    let mut ps: Vec<&Point> = points.iter().filter(|p| p.model == model).collect();
    ps.sort_by(|a, b| a.fraction.total_cmp(&b.fraction));
    ps.iter().take_while(|p| p.status == "ok").last().copied()
}

fn columns(points: &[Point]) -> Vec<ResultColumn> {
    let f = |name: &str, g: fn(&Point) -> Option<f64>| {
        ResultColumn::F64(name.into(), points.iter().map(g).collect())
    };
    let s = |name: &str, g: fn(&Point) -> Option<String>| {
        ResultColumn::Str(name.into(), points.iter().map(g).collect())
    };
    vec![
        s("model", |p| Some(p.model.clone())),
        f("dt_fraction", |p| Some(p.fraction)),
        f("dt", |p| Some(p.dt)),
        f("steps_per_period", |p| Some(p.steps_per_period)),
        ResultColumn::U64(
            "periods".into(),
            points.iter().map(|p| Some(p.periods.into())).collect(),
        ),
        ResultColumn::U64(
            "steps".into(),
            points.iter().map(|p| Some(p.steps)).collect(),
        ),
        f("wall_time_s", |p| Some(p.wall)),
        f("cost_s_per_period", |p| {
            Some(p.cost).filter(|c| c.is_finite())
        }),
        f("eta_mean", |p| p.eta_mean),
        f("eta_stderr", |p| p.eta_stderr),
        f("eta_error", |p| p.eta_error),
        f("eta_noise", |p| p.eta_noise),
        f("restitution_particle", |p| p.restitution_particle),
        f("restitution_wall", |p| p.restitution_wall),
        f("restitution_error", |p| p.restitution_error),
        s("status", |p| Some(p.status.clone())),
        s("error", |p| p.error.clone()),
    ]
}

fn chart(name: &str, points: &[Point]) -> Chart {
    let mut curves = Vec::new();
    let mut marks = Vec::new();
    for m in ["viscoelastic", "hertz"] {
        let mut ps: Vec<&Point> = points.iter().filter(|p| p.model == m).collect();
        ps.sort_by(|a, b| a.cost.total_cmp(&b.cost));
        let pos = |x: Option<f64>| x.filter(|v| *v > 0.0 && v.is_finite());
        curves.push(Curve {
            label: format!("{m}: eta error vs finest"),
            points: ps
                .iter()
                .filter_map(|p| Some((p.cost, pos(p.eta_error)?, None)))
                .collect(),
            model: false,
        });
        curves.push(Curve {
            label: format!("{m}: restitution error"),
            points: ps
                .iter()
                .filter_map(|p| Some((p.cost, pos(p.restitution_error)?, None)))
                .collect(),
            model: true,
        });
        // where the method breaks down: the coarsest step still fine, beyond it the first failure
        let broken: Vec<(f64, f64)> = ps
            .iter()
            .filter(|p| p.status != "ok" && p.cost.is_finite())
            .map(|p| (p.cost, pos(p.eta_error).unwrap_or(1.0)))
            .collect();
        if !broken.is_empty() {
            marks.push(Marks {
                label: format!("{m}: broken (> 1% or failed; failed at 100%)"),
                points: broken,
            });
        }
    }
    Chart {
        title: format!("{name}: cost against error, dt = tau_H/10 .. tau_H/200"),
        x_label: "wall time per simulated period [s]".into(),
        y_label: "relative error".into(),
        log_x: true,
        log_y: true,
        curves,
        marks,
        legend_top: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(model: &str, fraction: f64, eta: f64, status: &str) -> Point {
        Point {
            model: model.into(),
            fraction,
            eta_mean: Some(eta),
            status: status.into(),
            restitution_error: Some(0.001),
            ..Point::default()
        }
    }

    #[test]
    fn errors_are_against_the_finest_and_the_recommendation_is_the_coarsest_accurate() {
        let mut ps = vec![
            pt("hertz", 0.1, 0.5, "blows-up"),
            pt("hertz", 0.05, 0.45, "ok"),
            pt("hertz", 0.02, 0.402, "ok"),
            pt("hertz", 0.01, 0.4, "ok"),
        ];
        ps[0].eta_mean = None;
        grade(&mut ps);
        assert_eq!(ps[1].status, "inaccurate");
        assert!((ps[2].eta_error.unwrap() - 0.005).abs() < 1e-12);
        assert_eq!(ps[3].eta_error, Some(0.0));
        assert_eq!(recommended(&ps, "hertz").unwrap().fraction, 0.02);
        // a difference within the statistical noise is not a time-step error
        let mut noisy = vec![pt("hertz", 0.05, 0.42, "ok"), pt("hertz", 0.01, 0.4, "ok")];
        noisy[0].eta_stderr = Some(0.01);
        noisy[1].eta_stderr = Some(0.01);
        grade(&mut noisy);
        assert_eq!(noisy[0].status, "ok");
        assert!((noisy[0].eta_noise.unwrap() - 0.01f64.hypot(0.01) / 0.4).abs() < 1e-12);
        assert!(recommended(&ps, "viscoelastic").is_none());
    }
}
