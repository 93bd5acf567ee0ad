//! `gdamp collide`: one collision through the real engine, measured against the theory.

use gdamp_sim::collide::{collide, CollisionReport, Impact, Target};
use gdamp_sim::scene::ContactModel;
use gdamp_sim::Scene;

use crate::scene_args::{CliResult, SceneArgs};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// Contact model (default: the scene's).
    #[arg(long, value_enum)]
    model: Option<Model>,
    /// Collide two particles, or a particle with a wall.
    #[arg(long, value_enum, default_value = "particle")]
    target: TargetArg,
    /// Impact speed (relative normal velocity), m/s.
    #[arg(long)]
    velocity: f64,
    /// Relative tangential velocity at impact, m/s: the wall's particle comes in at (-V, VT, 0);
    /// a pair at (V, VT, 0)/2 and minus that.
    #[arg(long, default_value_t = 0.0, value_name = "VT")]
    tangential_velocity: f64,
    /// Repeat the collision with the contact beginning at N evenly spaced points within a step,
    /// and report the spread: a converged step gives the same answer at every one.
    #[arg(long, value_name = "N")]
    phases: Option<u32>,
    /// Print JSON instead of a table (with --phases: an array, one report per phase).
    #[arg(long)]
    json: bool,
}

#[derive(clap::ValueEnum, Clone, Copy)]
enum Model {
    Viscoelastic,
    Hertz,
}

#[derive(clap::ValueEnum, Clone, Copy)]
enum TargetArg {
    Particle,
    Wall,
}

pub fn main(args: Args) -> CliResult {
    let mut scene = args.scene.load()?;
    if let Some(m) = args.model {
        scene.contact.model = match m {
            Model::Viscoelastic => ContactModel::Viscoelastic,
            Model::Hertz => ContactModel::Hertz,
        };
    }
    let target = match args.target {
        TargetArg::Particle => Target::Particle,
        TargetArg::Wall => Target::Wall,
    };
    let impact = Impact::oblique(target, args.velocity, args.tangential_velocity);
    let dt = gdamp_sim::setup::time_step_of(&scene);
    let Some(phases) = args.phases else {
        let r = collide(&scene, &impact, dt)?;
        if args.json {
            println!("{}", serde_json::to_string_pretty(&r)?);
        } else {
            print_report(&r, &scene);
        }
        return Ok(());
    };
    if phases == 0 {
        return Err("--phases 0: give the number of entry phases to try, at least 1".into());
    }
    let reports = (0..phases)
        .map(|k| {
            collide(
                &scene,
                &Impact {
                    phase: k as f64 / phases as f64,
                    ..impact
                },
                dt,
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&reports)?);
        return Ok(());
    }
    print_header(&reports[0]);
    let range = |f: &dyn Fn(&CollisionReport) -> f64| {
        let values: Vec<f64> = reports.iter().map(f).collect();
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        format!("{lo:.6} .. {hi:.6}  (spread {:.3}%)", spread(lo, hi))
    };
    println!(
        "  over {phases} entry phases within a step (dt = {:.3e} s):",
        reports[0].dt
    );
    println!("  restitution        {}", range(&|r| r.restitution));
    if impact.tangential_velocity != 0.0 {
        let radius = scene.particles.radius;
        println!(
            "  v_t'/v_t           {}",
            range(&|r| r.rebound(radius).tangential)
        );
        println!(
            "  R w/v_t            {}",
            range(&|r| r.rebound(radius).spin)
        );
        println!(
            "  tangential e       {}",
            range(&|r| r.tangential_restitution)
        );
        let sliding = reports.iter().filter(|r| r.sliding).count();
        println!("  gross sliding      {sliding} of {phases}");
    }
    println!("  contact time       {}", range(&|r| r.contact_time));
    Ok(())
}

/// Relative spread of a range, in percent of its middle.
fn spread(lo: f64, hi: f64) -> f64 {
    let mid = 0.5 * (lo + hi).abs();
    if mid > 0.0 {
        100.0 * (hi - lo) / mid
    } else {
        0.0
    }
}

fn print_header(r: &CollisionReport) {
    println!(
        "{} collision, {} model, impact speed {} m/s{}",
        match r.target {
            Target::Particle => "particle-particle",
            Target::Wall => "particle-wall",
        },
        r.model,
        r.velocity,
        if r.tangential_velocity != 0.0 {
            format!(", tangential {} m/s", r.tangential_velocity)
        } else {
            String::new()
        }
    );
}

fn print_report(r: &CollisionReport, scene: &Scene) {
    let restitution = scene.material.restitution;
    print_header(r);
    println!(
        "  restitution        {:.6}  (model {:.6}, v* = {:.4})",
        r.restitution, r.restitution_model, r.v_star
    );
    if r.tangential_velocity != 0.0 {
        println!(
            "  tangential         v_t'/v_t {:.6}, spin {:.4} rad/s, contact point e_t {:.6}{}",
            r.rebound(scene.particles.radius).tangential,
            r.angular_velocity_after,
            r.tangential_restitution,
            if r.sliding { " (slid throughout)" } else { "" }
        );
    }
    println!(
        "  contact time       {:.4e} s  (Hertz {:.4e} s, ratio {:.4})",
        r.contact_time,
        r.hertz_time,
        r.contact_time / r.hertz_time
    );
    println!("  max overlap        {:.4e} m", r.max_overlap);
    println!("  steps in contact   {}  (dt = {:.3e} s)", r.steps, r.dt);
    println!(
        "  dissipative A      {:.4e} s  (restitution {restitution} holds at {:.4} m/s)",
        r.dissipative_constant, r.reference_velocity
    );
}
