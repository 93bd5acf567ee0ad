//! `gdamp collide`: one collision through the real engine, or the same collision with the
//! contact beginning at evenly spaced points within a step, and their reports as text.

use gdamp_sim::collide::{collide, CollisionReport, Impact, Target};
use gdamp_sim::Scene;

use crate::Error;

/// `impact` at step `dt` with the contact beginning at each of `phases` evenly spaced points
/// within a step: a converged step gives the same answer at every one.
pub fn collide_at_phases(
    scene: &Scene,
    impact: &Impact,
    dt: f64,
    phases: u32,
) -> Result<Vec<CollisionReport>, Error> {
    if phases == 0 {
        return Err("--phases 0: give the number of entry phases to try, at least 1".into());
    }
    let reports = (0..phases)
        .map(|k| {
            let phase = k as f64 / phases as f64;
            collide(scene, &Impact { phase, ..*impact }, dt)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(reports)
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

/// What collided with what, the model, and how fast.
fn header(r: &CollisionReport) -> String {
    format!(
        "{} collision, {} model, impact speed {} m/s{}\n",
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
    )
}

/// One collision measured against the theory, a line a quantity.
pub fn render(r: &CollisionReport, scene: &Scene) -> String {
    let restitution = scene.material.restitution;
    let mut text = header(r);
    text += &format!(
        "  restitution        {:.6}  (model {:.6}, v* = {:.4})\n",
        r.restitution, r.restitution_model, r.v_star
    );
    if r.tangential_velocity != 0.0 {
        text += &format!(
            "  tangential         v_t'/v_t {:.6}, spin {:.4} rad/s, contact point e_t {:.6}{}\n",
            r.rebound(scene.particles.radius).tangential,
            r.angular_velocity_after,
            r.tangential_restitution,
            if r.sliding { " (slid throughout)" } else { "" }
        );
    }
    text += &format!(
        "  contact time       {:.4e} s  (Hertz {:.4e} s, ratio {:.4})\n",
        r.contact_time,
        r.hertz_time,
        r.contact_time / r.hertz_time
    );
    text += &format!("  max overlap        {:.4e} m\n", r.max_overlap);
    text += &format!("  steps in contact   {}  (dt = {:.3e} s)\n", r.steps, r.dt);
    text + &format!(
        "  dissipative A      {:.4e} s  (restitution {restitution} holds at {:.4} m/s)\n",
        r.dissipative_constant, r.reference_velocity
    )
}

/// The same collision at several entry phases (`reports`, not empty): each quantity's range
/// and its spread.
pub fn render_phases(reports: &[CollisionReport], scene: &Scene) -> String {
    let range = |f: &dyn Fn(&CollisionReport) -> f64| {
        let values: Vec<f64> = reports.iter().map(f).collect();
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        format!("{lo:.6} .. {hi:.6}  (spread {:.3}%)", spread(lo, hi))
    };
    let first = &reports[0];
    let phases = reports.len();
    let mut text = header(first);
    text += &format!(
        "  over {phases} entry phases within a step (dt = {:.3e} s):\n",
        first.dt
    );
    text += &format!("  restitution        {}\n", range(&|r| r.restitution));
    if first.tangential_velocity != 0.0 {
        let radius = scene.particles.radius;
        let tangential = range(&|r| r.rebound(radius).tangential);
        text += &format!("  v_t'/v_t           {tangential}\n");
        text += &format!(
            "  R w/v_t            {}\n",
            range(&|r| r.rebound(radius).spin)
        );
        let e_t = range(&|r| r.tangential_restitution);
        text += &format!("  tangential e       {e_t}\n");
        let sliding = reports.iter().filter(|r| r.sliding).count();
        text += &format!("  gross sliding      {sliding} of {phases}\n");
    }
    text + &format!("  contact time       {}\n", range(&|r| r.contact_time))
}
