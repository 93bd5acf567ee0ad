//! The time-step ladder (`gdamp converge`): a scene at a ladder of time steps with both contact
//! models; cost (CPU time per simulated period) against error (eta against the converged value
//! of the same model, restitution of single collisions, the energy books), and where each
//! method breaks down.

use std::path::{Path, PathBuf};

use gdamp_analyze::fit::fit_line;
use gdamp_analyze::study::{write_chart, write_results, Chart, Curve, Marks, ResultColumn};
use gdamp_sim::collide::{Impact, Target};
use gdamp_sim::material::Contacts;
use gdamp_sim::observer::{NoObserver, Sampling};
use gdamp_sim::scene::ContactModel;
use gdamp_sim::timestep::{
    collision_checks, collision_errors, impact_speed, rebound, CollisionCheck, ENTRY_PHASES,
    FASTEST_IMPACT, RESTITUTION_TOLERANCE, TANGENTIAL_TOLERANCE,
};
use gdamp_sim::{Scene, Simulation};

use crate::record::run_plan;
use crate::threads::{parallel_map, thread_cpu_time};
use crate::{Error, Plan};

/// The default ladder of dt / tau_H: tau_H/3 (past the stability edge) to tau_H/200, the first
/// twelve steps of the ladder the default step is chosen from.
pub const LADDER: &[f64] = gdamp_sim::timestep::LADDER.split_at(12).0;

/// Relative eta error a point must be within, at 95% confidence, to count as accurate.
pub const ACCURACY: f64 = 0.01;

/// How a rung of the ladder ended.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Status {
    #[default]
    Ok,
    /// Finished, but not proven within the accuracy asked.
    Inaccurate,
    BlowsUp,
    LosesEnergy,
    LosesParticles,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Inaccurate => "inaccurate",
            Status::BlowsUp => "blows-up",
            Status::LosesEnergy => "loses-energy",
            Status::LosesParticles => "loses-particles",
        }
    }
}

/// One rung: a model at one time step.
#[derive(Clone, Debug, Default)]
pub struct Point {
    pub model: String,
    pub fraction: f64,
    pub dt: f64,
    pub steps_per_period: f64,
    pub periods: u32,
    pub steps: u64,
    pub wall: f64,
    /// Wall time per simulated period, s (from the steps done, so also for a run that failed).
    pub cost: f64,
    /// The same in the run's thread CPU time, which other load does not inflate: the chart's x.
    pub cpu_cost: f64,
    pub eta_mean: Option<f64>,
    pub eta_stderr: Option<f64>,
    /// |eta - converged| / converged, the converged value from the fit over all steps.
    pub eta_error: Option<f64>,
    /// The error that the period-to-period spread alone gives (this run's and the converged
    /// value's standard errors combined), relative to the converged value.
    pub eta_noise: Option<f64>,
    /// The time-step error the fit eta = eta_0 + b (dt/tau_H)^2 gives here, and its 95% bound.
    pub eta_step_error: Option<f64>,
    pub eta_step_error_bound: Option<f64>,
    /// Energy the books lost (-) or gained (+), relative to the wall work, when the run ended.
    pub energy_error: Option<f64>,
    /// Head-on collisions at the impact speed, the contact beginning at a step.
    pub restitution_particle: Option<f64>,
    pub restitution_wall: Option<f64>,
    /// The single collisions the default step is chosen by (`timestep::collision_checks`):
    /// worst relative restitution error, against the exact solution (viscoelastic, head-on)
    /// or the engine at a thousandth of a contact time; and worst tangential error, of the
    /// tangential velocity and rim speed after oblique impacts, in units of the tangential speed.
    pub restitution_error: Option<f64>,
    pub tangential_error: Option<f64>,
    pub status: Status,
    pub error: Option<String>,
    pub recommended: bool,
}

impl Point {
    pub fn finished(&self) -> bool {
        self.error.is_none()
    }
}

/// The scene at `fraction` of a contact time with `model`.
pub fn scene_at(base: &Scene, model: ContactModel, fraction: f64) -> Scene {
    let mut s = base.clone();
    s.contact.model = model;
    s.time.dt = None;
    s.time.dt_fraction = Some(fraction);
    s
}

/// Runs one rung (`checks`: the converged single collisions of its model).
pub fn run_point(scene: &Scene, checks: &[CollisionCheck], periods: u32) -> Point {
    let c = Simulation::constants_of(scene);
    let mut p = Point {
        model: scene.contact.model.name().into(),
        fraction: scene.time.dt_fraction.unwrap_or(f64::NAN),
        dt: c.dt,
        steps_per_period: c.steps_per_period,
        ..Point::default()
    };
    // the same collisions the default time step is chosen by
    let v = impact_speed(scene, &c.contacts);
    let head_on = |target| rebound(scene, &Impact::head_on(target, v), c.dt).map(|r| r.restitution);
    p.restitution_particle = head_on(Target::Particle);
    p.restitution_wall = head_on(Target::Wall);
    if let Some(e) = collision_errors(scene, checks, c.dt) {
        p.restitution_error = Some(e.restitution);
        p.tangential_error = Some(e.tangential);
    }
    let started = std::time::Instant::now();
    let cpu_started = thread_cpu_time();
    let mut eff = Vec::new();
    let outcome = Simulation::new(scene)
        .map_err(|e| e.to_string())
        .and_then(|mut sim| {
            let r;
            (eff, r) = run_plan(
                &mut sim,
                &Plan::Periods(periods),
                &Sampling::default(),
                &mut NoObserver,
            );
            p.steps = sim.step_index();
            let e = sim.energy();
            p.energy_error = Some(e.balance_error() / e.wall_work.abs().max(f64::MIN_POSITIVE));
            r.map_err(|e| {
                p.status = match e.kind() {
                    "escaped" => Status::LosesParticles,
                    "energy-loss" => Status::LosesEnergy,
                    _ => Status::BlowsUp,
                };
                e.to_string()
            })
        });
    p.wall = started.elapsed().as_secs_f64();
    // a large scene's worker threads are not this thread's CPU time: wall time there
    let serial = scene.particles.count < gdamp_sim::engine::PARALLEL_PARTICLES;
    let cpu = cpu_started
        .zip(thread_cpu_time())
        .filter(|_| serial)
        .map_or(p.wall, |(a, b)| b - a);
    let per_period = c.steps_per_period / p.steps as f64;
    (p.cost, p.cpu_cost) = if p.steps > 0 {
        (p.wall * per_period, cpu * per_period)
    } else {
        (f64::NAN, f64::NAN)
    };
    p.periods = eff.len() as u32;
    if let Err(e) = outcome {
        if p.status == Status::Ok {
            p.status = Status::BlowsUp;
        }
        p.error = Some(e);
    }
    if let Some(s) = gdamp_analyze::steady::detect(&eff) {
        p.eta_mean = Some(s.mean);
        p.eta_stderr = Some(s.stderr);
    }
    p
}

/// Errors against the converged value of each model; the status of points not within 1%.
///
/// Verlet's error in eta is second order, so the finished runs are fitted with
/// eta = eta_0 + b (dt/tau_H)^2 (weights from their standard errors): eta_0 is the converged value,
/// better determined than the finest run alone, and b f^2 is the time-step error at fraction f,
/// free of the period-to-period noise that a difference of two runs carries.
pub fn grade(points: &mut [Point]) {
    let mut models: Vec<String> = points.iter().map(|p| p.model.clone()).collect();
    models.sort();
    models.dedup();
    for m in models {
        let finished: Vec<&Point> = points
            .iter()
            .filter(|p| p.model == m && p.finished() && p.eta_mean.is_some())
            .collect();
        let x: Vec<f64> = finished.iter().map(|p| p.fraction.powi(2)).collect();
        let y: Vec<f64> = finished.iter().filter_map(|p| p.eta_mean).collect();
        // a run too short for a standard error still counts, with a large one
        let sigma: Vec<f64> = finished
            .iter()
            .map(|p| p.eta_stderr.filter(|s| *s > 0.0).unwrap_or(0.05))
            .collect();
        let fit = fit_line(&x, &y, &sigma).filter(|f| f.intercept.abs() > 0.0);
        for p in points.iter_mut().filter(|p| p.model == m) {
            if let Some(f) = fit {
                let eta0 = f.intercept.abs();
                let f2 = p.fraction.powi(2);
                p.eta_step_error = Some(f.slope.abs() * f2 / eta0);
                p.eta_step_error_bound = Some((f.slope.abs() + 2.0 * f.slope_se) * f2 / eta0);
                if let (Some(e), true) = (p.eta_mean, p.finished()) {
                    p.eta_error = Some((e - f.intercept).abs() / eta0);
                    p.eta_noise = Some(p.eta_stderr.unwrap_or(0.0).hypot(f.intercept_se) / eta0);
                }
            }
            let bad = p.eta_step_error_bound.is_none_or(|e| e > ACCURACY)
                || p.restitution_error
                    .is_none_or(|e| e > RESTITUTION_TOLERANCE)
                || p.tangential_error.is_none_or(|e| e > TANGENTIAL_TOLERANCE);
            if p.status == Status::Ok && bad {
                p.status = Status::Inaccurate;
            }
        }
        let coarsest = recommended_fraction(points, &m);
        for p in points.iter_mut().filter(|p| p.model == m) {
            p.recommended = Some(p.fraction) == coarsest;
        }
    }
}

/// The largest time step such that it and every finer one are accurate.
pub fn recommended_fraction(points: &[Point], model: &str) -> Option<f64> {
    let mut ps: Vec<&Point> = points.iter().filter(|p| p.model == model).collect();
    ps.sort_by(|a, b| a.fraction.total_cmp(&b.fraction));
    ps.iter()
        .take_while(|p| p.status == Status::Ok)
        .last()
        .map(|p| p.fraction)
}

/// The ladder's rungs for a scene: both models at every fraction, and the converged single
/// collisions each model's rungs are measured against.
pub struct Ladder {
    pub base: Scene,
    pub rungs: Vec<(Scene, usize)>,
    checks: Vec<Vec<CollisionCheck>>,
}

impl Ladder {
    /// Checks the fractions (each in (0, 0.5] of a contact time) and the scene's impacts.
    pub fn new(base: &Scene, fractions: &[f64]) -> Result<Ladder, Error> {
        let Some(&finest) = fractions.first() else {
            return Err("--fractions: give at least one fraction of a contact time".into());
        };
        for f in fractions {
            if !(f.is_finite() && *f > 0.0 && *f <= 0.5) {
                return Err(format!(
                    "--fractions: {f} is not a fraction of a contact time in (0, 0.5]"
                )
                .into());
            }
        }
        gdamp_sim::material::check_impacts(base)?;
        let mut rungs = Vec::new();
        let mut checks = Vec::new();
        for model in [ContactModel::Viscoelastic, ContactModel::Hertz] {
            let s = scene_at(base, model, finest);
            checks.push(collision_checks(&s, &Contacts::of(&s)));
            for &f in fractions {
                rungs.push((scene_at(base, model, f), checks.len() - 1));
            }
        }
        Ok(Ladder {
            base: base.clone(),
            rungs,
            checks,
        })
    }

    /// A name for each rung, for estimates and progress.
    pub fn names(&self) -> Vec<String> {
        self.rungs
            .iter()
            .map(|(s, _)| {
                format!(
                    "{} at dt = tau_H x {}",
                    s.contact.model.name(),
                    s.time.dt_fraction.unwrap_or(f64::NAN)
                )
            })
            .collect()
    }

    /// Runs every rung for `periods` on `threads`, the finest first (they are the longest),
    /// reporting each as it ends; the rungs graded, in the ladder's order.
    pub fn run(&self, threads: usize, periods: u32, done: &(dyn Fn(&Point) + Sync)) -> Vec<Point> {
        let mut order: Vec<usize> = (0..self.rungs.len()).collect();
        order.sort_by(|&a, &b| {
            let f = |i: usize| self.rungs[i].0.time.dt_fraction.unwrap_or(0.0);
            f(a).total_cmp(&f(b))
        });
        let ran = parallel_map(threads, &order, |i| {
            let (scene, model) = &self.rungs[i];
            let p = run_point(scene, &self.checks[*model], periods);
            done(&p);
            p
        });
        let mut points = vec![Point::default(); self.rungs.len()];
        for (&i, p) in order.iter().zip(ran) {
            points[i] = p;
        }
        grade(&mut points);
        points
    }
}

/// Writes converge.csv/.parquet and the chart into `dir`.
pub fn write(dir: &Path, name: &str, points: &[Point]) -> Result<Vec<PathBuf>, Error> {
    let mut written = write_results(dir, "converge", &columns(points))?;
    written.extend(write_chart(dir, "converge", &chart(name, points))?);
    Ok(written)
}

/// The ladder as a table, with each model's recommended step.
pub fn render(points: &[Point]) -> String {
    let mut out = format!(
        "{:>12} {:>8} {:>11} {:>10} {:>9} {:>9} {:>9} {:>9} {:>10} {:>9} {:>9}  status\n",
        "model",
        "tau_H/dt",
        "dt [s]",
        "cpu s/per",
        "eta",
        "eta err",
        "noise",
        "dt err",
        "books",
        "e err",
        "t err"
    );
    let pct = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{:.2}%", 100.0 * v));
    for p in points {
        out += &format!(
            "{:>12} {:>8.0} {:>11.3e} {:>10.3} {:>9} {:>9} {:>9} {:>9} {:>10} {:>9} {:>9}  {}{}\n",
            p.model,
            1.0 / p.fraction,
            p.dt,
            p.cpu_cost,
            p.eta_mean.map_or("-".to_string(), |v| format!("{v:.4}")),
            pct(p.eta_error),
            pct(p.eta_noise),
            pct(p.eta_step_error_bound),
            pct(p.energy_error),
            pct(p.restitution_error),
            pct(p.tangential_error),
            p.status.name(),
            if p.recommended { " <- recommended" } else { "" }
        );
    }
    out += &format!(
        "(eta err: against the converged value of the fit eta = eta_0 + b (dt/tau_H)^2; dt err: the fit's \
         time-step error, 95% bound; books: energy lost (-) by the integrator, of the wall work; e err: \
         worst single-collision restitution error, particle and wall, head-on at 1x and {FASTEST_IMPACT}x the \
         impact speed and oblique, over {ENTRY_PHASES} entry phases; t err: worst tangential velocity or \
         rim speed error after oblique impacts, sticking and sliding, in units of the tangential speed)\n"
    );
    for m in ["viscoelastic", "hertz"] {
        out += &match points.iter().find(|p| p.model == m && p.recommended) {
            Some(p) => format!(
                "{m}: cheapest time step with eta within {:.0}% (95% confidence), restitution within {:.1}% \
                 and tangential rebound within {:.0}%: dt = tau_H/{:.0} = {:.3e} s, {:.3} CPU s per period\n",
                100.0 * ACCURACY,
                100.0 * RESTITUTION_TOLERANCE,
                100.0 * TANGENTIAL_TOLERANCE,
                1.0 / p.fraction,
                p.dt,
                p.cpu_cost
            ),
            None => format!("{m}: no time step is accurate to {:.0}%\n", 100.0 * ACCURACY),
        };
    }
    out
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
        f("cpu_s_per_period", |p| {
            Some(p.cpu_cost).filter(|c| c.is_finite())
        }),
        f("eta_mean", |p| p.eta_mean),
        f("eta_stderr", |p| p.eta_stderr),
        f("eta_error", |p| p.eta_error),
        f("eta_noise", |p| p.eta_noise),
        f("eta_step_error", |p| p.eta_step_error),
        f("eta_step_error_bound", |p| p.eta_step_error_bound),
        f("energy_error", |p| p.energy_error),
        f("restitution_particle", |p| p.restitution_particle),
        f("restitution_wall", |p| p.restitution_wall),
        f("restitution_error", |p| p.restitution_error),
        f("tangential_error", |p| p.tangential_error),
        s("status", |p| Some(p.status.name().into())),
        s("recommended", |p| {
            Some(if p.recommended { "yes" } else { "no" }.into())
        }),
        // last: a message with commas, quoted
        s("error", |p| p.error.clone()),
    ]
}

fn chart(name: &str, points: &[Point]) -> Chart {
    let mut curves = Vec::new();
    let mut marks = Vec::new();
    for m in ["viscoelastic", "hertz"] {
        let mut ps: Vec<&Point> = points.iter().filter(|p| p.model == m).collect();
        ps.sort_by(|a, b| a.cpu_cost.total_cmp(&b.cpu_cost));
        let pos = |x: Option<f64>| x.filter(|v| *v > 0.0 && v.is_finite());
        curves.push(Curve {
            label: format!("{m}: eta error vs converged"),
            points: ps
                .iter()
                .filter_map(|p| Some((p.cpu_cost, pos(p.eta_error)?, p.eta_noise)))
                .collect(),
            model: false,
            ..Curve::default()
        });
        curves.push(Curve {
            label: format!("{m}: eta time-step error, 95% bound (fit)"),
            points: ps
                .iter()
                .filter(|p| p.finished())
                .filter_map(|p| Some((p.cpu_cost, pos(p.eta_step_error_bound)?, None)))
                .collect(),
            model: true,
            ..Curve::default()
        });
        for (what, error) in [
            (
                "restitution error",
                (|p: &Point| p.restitution_error) as fn(&Point) -> Option<f64>,
            ),
            ("tangential error", |p: &Point| p.tangential_error),
        ] {
            curves.push(Curve {
                label: format!("{m}: {what}"),
                points: ps
                    .iter()
                    .filter_map(|p| Some((p.cpu_cost, pos(error(p))?, None)))
                    .collect(),
                model: true,
                ..Curve::default()
            });
        }
        // where the method breaks down: the coarsest step still fine, beyond it the first failure
        let broken: Vec<(f64, f64)> = ps
            .iter()
            .filter(|p| p.status != Status::Ok && p.cpu_cost.is_finite())
            .map(|p| {
                let shown = if p.finished() {
                    p.eta_step_error_bound
                } else {
                    None
                };
                (p.cpu_cost, pos(shown).unwrap_or(1.0))
            })
            .collect();
        if !broken.is_empty() {
            marks.push(Marks {
                label: format!("{m}: broken (inaccurate, or failed: drawn at 100%)"),
                points: broken,
                ring: false,
            });
        }
        if let Some(p) = ps.iter().find(|p| p.recommended) {
            marks.push(Marks {
                label: format!("{m}: recommended, tau_H/{:.0}", 1.0 / p.fraction),
                points: vec![(p.cpu_cost, p.eta_step_error_bound.unwrap_or(ACCURACY))],
                ring: true,
            });
        }
    }
    let costs = points
        .iter()
        .map(|p| p.cpu_cost)
        .filter(|c| c.is_finite() && *c > 0.0);
    let (lo, hi) = costs.fold((f64::INFINITY, 0.0_f64), |(a, b), c| (a.min(c), b.max(c)));
    if lo < hi {
        curves.push(Curve {
            label: format!("{:.0}%: the accuracy asked of eta", 100.0 * ACCURACY),
            points: vec![(lo, ACCURACY, None), (hi, ACCURACY, None)],
            model: true,
            ..Curve::default()
        });
    }
    Chart {
        title: format!(
            "{name}: cost against error, dt = tau_H/{:.0} .. tau_H/{:.0}",
            1.0 / points.iter().map(|p| p.fraction).fold(0.0, f64::max),
            1.0 / points
                .iter()
                .map(|p| p.fraction)
                .fold(f64::INFINITY, f64::min)
        ),
        x_label: "CPU time per simulated period, one core [s]".into(),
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

    /// eta = 0.9 + 0.5 f^2 exactly, collisions exact.
    fn pt(model: &str, fraction: f64, status: Status) -> Point {
        Point {
            model: model.into(),
            fraction,
            eta_mean: Some(0.9 + 0.5 * fraction * fraction),
            eta_stderr: Some(1e-4),
            restitution_error: Some(0.0),
            tangential_error: Some(0.0),
            status,
            ..Point::default()
        }
    }

    #[test]
    fn errors_come_from_the_dt_squared_fit_and_the_recommendation_is_the_coarsest_accurate() {
        let mut ps: Vec<Point> = [0.3, 0.2, 0.1, 0.05, 0.02]
            .iter()
            .map(|&f| pt("viscoelastic", f, Status::Ok))
            .collect();
        ps[0].status = Status::BlowsUp;
        ps[0].error = Some("energy appeared".into());
        ps[0].eta_mean = Some(3.0);
        grade(&mut ps);
        // the failed run is not fitted: the converged value is 0.9
        let step = |p: &Point| p.eta_step_error.unwrap();
        assert!(
            (step(&ps[1]) - 0.5 * 0.04 / 0.9).abs() < 1e-9,
            "{}",
            step(&ps[1])
        );
        assert!((ps[4].eta_error.unwrap() - 0.5 * 0.0004 / 0.9).abs() < 1e-9);
        assert_eq!(ps[0].status, Status::BlowsUp);
        assert_eq!(ps[1].status, Status::Inaccurate); // 2.2%
        assert_eq!(ps[2].status, Status::Ok); // 0.56%
        assert_eq!(recommended_fraction(&ps, "viscoelastic"), Some(0.1));
        assert!(ps[2].recommended && ps.iter().filter(|p| p.recommended).count() == 1);

        // a restitution off by 1%, or a tangential rebound off by 2%, makes the step
        // inaccurate however good eta is
        for bad in [
            |p: &mut Point| p.restitution_error = Some(0.01),
            |p: &mut Point| p.tangential_error = Some(0.02),
            |p: &mut Point| p.tangential_error = None,
        ] {
            let mut ps: Vec<Point> = [0.1, 0.05, 0.02]
                .iter()
                .map(|&f| pt("viscoelastic", f, Status::Ok))
                .collect();
            bad(&mut ps[0]);
            grade(&mut ps);
            assert_eq!(ps[0].status, Status::Inaccurate);
            assert_eq!(recommended_fraction(&ps, "viscoelastic"), Some(0.05));
        }
    }

    #[test]
    fn noise_leaves_a_step_unproven_not_accurate() {
        let mut ps = vec![pt("hertz", 0.05, Status::Ok), pt("hertz", 0.01, Status::Ok)];
        ps[0].eta_mean = Some(0.92);
        for p in &mut ps {
            p.eta_stderr = Some(0.01);
        }
        grade(&mut ps);
        // 2% apart with 1% errors: the fit's 95% bound at 0.05 is far above 1%
        assert!(ps[0].eta_step_error_bound.unwrap() > ACCURACY);
        assert_eq!(ps[0].status, Status::Inaccurate);
        assert!(ps[0].eta_noise.unwrap() > 0.01);
        assert_eq!(recommended_fraction(&ps, "hertz"), Some(0.01));
        assert!(recommended_fraction(&ps, "viscoelastic").is_none());
    }
}
