//! One collision of two scene particles, or of a particle and a wall, head-on or oblique,
//! through the real engine: users check their material and time step against the theory with it.

use serde::Serialize;

use crate::engine::{Constants, Simulation, State};
use crate::error::{SceneError, SimError};
use crate::restitution::pade_3_6;
use crate::scene::{ContactModel, Scene};
use crate::Vec3;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Target {
    Particle,
    Wall,
}

/// One collision to run: what hits what, how fast, and where within a step the contact begins.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Impact {
    pub target: Target,
    /// Relative normal velocity at impact, m/s.
    pub velocity: f64,
    /// Relative tangential velocity at impact, m/s (along +y; 0: head-on).
    pub tangential_velocity: f64,
    /// Where within a step the surfaces meet, as a fraction of a step in [0, 1): a discrete
    /// method's answer depends on it, a converged one does not.
    pub phase: f64,
}

impl Impact {
    pub fn head_on(target: Target, velocity: f64) -> Impact {
        Impact {
            target,
            velocity,
            tangential_velocity: 0.0,
            phase: 0.0,
        }
    }

    pub fn oblique(target: Target, velocity: f64, tangential_velocity: f64) -> Impact {
        Impact {
            tangential_velocity,
            ..Impact::head_on(target, velocity)
        }
    }
}

/// Measured against predicted.
#[derive(Clone, Debug, Serialize)]
pub struct CollisionReport {
    pub model: &'static str,
    pub target: Target,
    /// Impact speed (relative normal velocity), m/s.
    pub velocity: f64,
    /// Measured: separation speed over impact speed.
    pub restitution: f64,
    /// The model's value: Pade [3/6] at this v* (viscoelastic) or the scene's e (hertz).
    pub restitution_model: f64,
    pub v_star: f64,
    /// Measured contact duration (interpolated between steps), s.
    pub contact_time: f64,
    /// Hertz contact time at this speed, s.
    pub hertz_time: f64,
    pub max_overlap: f64,
    /// Steps the contact lasted.
    pub steps: u64,
    pub dissipative_constant: f64,
    pub reference_velocity: f64,
    pub dt: f64,
    /// Relative tangential velocity at impact, m/s (along t = +y).
    pub tangential_velocity: f64,
    /// After the contact, along t: the particle's centre (wall), or the centres' relative
    /// velocity, first particle against the second (pair), m/s.
    pub tangential_velocity_after: f64,
    /// The first particle's spin after the contact about n x t (n from the other body into it),
    /// rad/s: positive is rolling forward.
    pub angular_velocity_after: f64,
    /// Minus the contact point's relative tangential velocity after over before (0 without a
    /// tangential velocity): 1 is a perfectly elastic reversal, -1 no friction.
    pub tangential_restitution: f64,
    /// The Coulomb cap held at every step of the contact after its first (gross sliding).
    pub sliding: bool,
    pub phase: f64,
}

/// What a collision leaves behind, per unit of impact speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rebound {
    pub restitution: f64,
    /// Centre's (wall) or centres' relative (pair) tangential velocity after, over before
    /// (1 head-on).
    pub tangential: f64,
    /// R w after over the tangential velocity before (the first particle's spin about n x t;
    /// 0 head-on).
    pub spin: f64,
}

impl CollisionReport {
    /// The rebound per unit of impact speed; `radius` turns the spin into a rim speed.
    pub fn rebound(&self, radius: f64) -> Rebound {
        let vt = self.tangential_velocity;
        let (tangential, spin) = if vt != 0.0 {
            (
                self.tangential_velocity_after / vt,
                radius * self.angular_velocity_after / vt,
            )
        } else {
            (1.0, 0.0)
        };
        Rebound {
            restitution: self.restitution,
            tangential,
            spin,
        }
    }
}

#[derive(Debug)]
pub enum CollideError {
    Scene(SceneError),
    Sim(SimError),
    NoEnd(String),
}

impl std::fmt::Display for CollideError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CollideError::Scene(e) => e.fmt(f),
            CollideError::Sim(e) => e.fmt(f),
            CollideError::NoEnd(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for CollideError {}

/// Collides with the scene's material and contact model at step `dt` (the scene's own is
/// `gdamp_sim::setup::time_step_of`). Geometry: normal n along x, tangent t along +y. A wall
/// impact sends the particle at (-V, VT, 0) onto a wall at rest; a pair impact sends the first
/// particle at (V, VT, 0)/2 and the second at minus that.
pub fn collide(scene: &Scene, impact: &Impact, dt: f64) -> Result<CollisionReport, CollideError> {
    let Impact {
        target,
        velocity,
        tangential_velocity: vt,
        phase,
    } = *impact;
    if !(velocity.is_finite() && velocity > 0.0) {
        return Err(CollideError::NoEnd(format!(
            "--velocity {velocity}: the impact speed must be a positive number in m/s"
        )));
    }
    if !vt.is_finite() {
        return Err(CollideError::NoEnd(format!(
            "--tangential-velocity {vt}: the tangential speed must be a number in m/s"
        )));
    }
    if !(0.0..1.0).contains(&phase) {
        return Err(CollideError::NoEnd(format!(
            "entry phase {phase}: give a fraction of a step in [0, 1)"
        )));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(CollideError::NoEnd(format!(
            "time step {dt}: give a positive number of seconds"
        )));
    }
    let constants = Constants::of(scene, dt);
    let r = scene.particles.radius;
    // a box at rest, large enough that only the intended contact happens; same A and dt as the scene
    let mut s = scene.clone();
    s.drive.amplitude = 0.0;
    // a structure's ground stands still in the rig, as a spring's does
    if let Some(structure) = &mut s.structure {
        structure.base_amplitude = None;
        structure.participation.clear();
    }
    s.contact.reference_velocity = Some(constants.contacts.reference_velocity);
    s.time.dt = Some(dt);
    s.time.dt_fraction = None;
    s.time.gravity = [0.0; 3];
    s.limits.check_every = u64::MAX;
    let pair = match target {
        Target::Particle => constants.contacts.particle,
        Target::Wall => constants.contacts.wall,
    };
    let max_steps = (100.0 * pair.hertz_time(velocity) / dt).ceil() as u64 + 1000;
    // room for the sideways travel over the approach and the contact
    let travel = vt.abs() * (4.0 * dt + 2.0 * pair.hertz_time(velocity));
    let size = 40.0 * r + 4.0 * travel;
    s.container.size = [size; 3];
    s.container.cavities.clear();
    // the rig's own box: the laws are the same on any wall
    s.container.mesh = None;
    s.container.obstacles.clear();
    s.container.geometry = None;
    // the surfaces meet `phase` of a step before the third step ends (phase 0: at its end)
    let gap = (3.0 - phase) * velocity * dt;
    let wall_x = -size / 2.0;
    let state = match target {
        Target::Particle => State {
            positions: vec![
                Vec3::new(-r - gap / 2.0, 0.0, 0.0),
                Vec3::new(r + gap / 2.0, 0.0, 0.0),
            ],
            velocities: vec![
                Vec3::new(velocity / 2.0, vt / 2.0, 0.0),
                Vec3::new(-velocity / 2.0, -vt / 2.0, 0.0),
            ],
            angular_velocities: vec![],
        },
        Target::Wall => State {
            positions: vec![Vec3::new(wall_x + r + gap, 0.0, 0.0)],
            velocities: vec![Vec3::new(-velocity, vt, 0.0)],
            angular_velocities: vec![],
        },
    };
    let mut sim = Simulation::start(&s, dt, state).map_err(CollideError::Scene)?;
    let overlap = |sim: &Simulation| match target {
        Target::Particle => 2.0 * r - (sim.positions()[1] - sim.positions()[0]).norm(),
        Target::Wall => r - (sim.positions()[0][0] - wall_x),
    };
    let (mut start, mut end) = (None::<f64>, None::<f64>);
    let mut prev_xi = overlap(&sim);
    // the last two in-contact steps as (overlap, force)
    let mut last = [(0.0_f64, 0.0_f64); 2];
    let mut max_overlap: f64 = 0.0;
    let mut steps = 0;
    let mut sliding = true;
    for _ in 0..max_steps {
        sim.step().map_err(CollideError::Sim)?;
        let xi = overlap(&sim);
        let force = sim.forces()[0].norm();
        let t = sim.time();
        max_overlap = max_overlap.max(xi);
        if start.is_none() && xi > 0.0 {
            start = Some(t - dt + dt * (-prev_xi) / (xi - prev_xi));
        }
        if start.is_some() {
            if force > 0.0 {
                steps += 1;
                // the first step began within the step, on an overlap too small to slide on
                sliding &= steps == 1 || sim.sliding_contacts() > 0;
            } else {
                end = Some(t - dt + dt * end_fraction(last, xi));
                break;
            }
        }
        last = [last[1], (xi, force)];
        prev_xi = xi;
    }
    let (Some(start), Some(end)) = (start, end) else {
        return Err(CollideError::NoEnd(format!(
            "the collision did not end within {max_steps} steps of dt = {dt:.3e} s; the time step is far too small or \
             the damping too strong (restitution {})",
            scene.material.restitution
        )));
    };
    // a particle that slid into a side wall would report that contact too
    if sim
        .positions()
        .iter()
        .any(|p| p[1].abs().max(p[2].abs()) > size / 2.0 - r)
    {
        return Err(CollideError::NoEnd(format!(
            "the particle travelled {:.3e} m sideways and reached the side of the test box: \
             the tangential speed {vt} m/s is too large for this contact",
            sim.positions()[0][1].abs()
        )));
    }
    let (v, w) = (sim.velocities(), sim.angular_velocities());
    let spin_z = |k: usize| w.get(k).map_or(0.0, |w| w[2]);
    // along t = +y; the spin about n x t: +z for the wall (n = +x), -z for the first particle
    let (separation, tangential_after, spin, contact_point) = match target {
        Target::Particle => {
            let vt_after = v[0][1] - v[1][1];
            (
                v[1][0] - v[0][0],
                vt_after,
                -spin_z(0),
                vt_after + r * (spin_z(0) + spin_z(1)),
            )
        }
        Target::Wall => (v[0][0], v[0][1], spin_z(0), v[0][1] - r * spin_z(0)),
    };
    let v_star = pair.v_star(velocity);
    let restitution_model = match scene.contact.model {
        ContactModel::Viscoelastic => pade_3_6(v_star),
        ContactModel::Hertz => match target {
            Target::Particle => scene.material.restitution,
            Target::Wall => scene.material.wall_restitution(),
        },
    };
    Ok(CollisionReport {
        model: scene.contact.model.name(),
        target,
        velocity,
        restitution: separation / velocity,
        restitution_model,
        v_star,
        contact_time: end - start,
        hertz_time: pair.hertz_time(velocity),
        max_overlap,
        steps,
        dissipative_constant: pair.dissipative_constant,
        reference_velocity: constants.contacts.reference_velocity,
        dt,
        tangential_velocity: vt,
        tangential_velocity_after: tangential_after,
        angular_velocity_after: spin,
        tangential_restitution: if vt != 0.0 { -contact_point / vt } else { 0.0 },
        sliding: vt != 0.0 && scene.material.friction > 0.0 && sliding,
        phase,
    })
}

/// Where, as a fraction of the last step, the contact force crossed zero. F / sqrt(overlap) is
/// smooth through the end for Hertz laws (elastic: proportional to the overlap; viscoelastic:
/// k xi + c xi'), so its linear extrapolation finds the end to second order, unlike F itself.
fn end_fraction(last: [(f64, f64); 2], xi_now: f64) -> f64 {
    let g = |(xi, f): (f64, f64)| if xi > 0.0 { f / xi.sqrt() } else { 0.0 };
    let (g0, g1) = (g(last[0]), g(last[1]));
    let by_force = if g0 > g1 && g1 > 0.0 {
        g1 / (g0 - g1)
    } else {
        1.0
    };
    let xi1 = last[1].0;
    let by_overlap = if xi_now < 0.0 && xi1 > 0.0 {
        xi1 / (xi1 - xi_now)
    } else {
        1.0
    };
    by_force.min(by_overlap).clamp(0.0, 1.0)
}
