//! The drive: the container moves rigidly as x(t) = A sin(w t) along one axis.

use crate::scene::Scene;
use crate::Vec3;

#[derive(Clone, Copy, Debug)]
pub struct Drive {
    pub axis: usize,
    pub amplitude: f64,
    pub omega: f64,
}

impl Drive {
    pub fn of(scene: &Scene) -> Drive {
        Drive {
            axis: scene.drive.axis.index(),
            amplitude: scene.drive.amplitude,
            omega: scene.omega(),
        }
    }

    /// Displacement of the box centre along the drive axis at time t.
    #[inline]
    pub fn position(&self, t: f64) -> f64 {
        self.amplitude * (self.omega * t).sin()
    }

    #[inline]
    pub fn velocity(&self, t: f64) -> f64 {
        self.amplitude * self.omega * (self.omega * t).cos()
    }

    /// The container's origin (world frame) at time t; at rest it is the world's origin.
    #[inline]
    pub fn centre(&self, t: f64) -> Vec3 {
        let mut c = Vec3::zeros();
        c[self.axis] = self.position(t);
        c
    }

    #[inline]
    pub fn velocity_vector(&self, t: f64) -> Vec3 {
        let mut v = Vec3::zeros();
        v[self.axis] = self.velocity(t);
        v
    }
}

/// The state of a container on a spring at one step, as the leapfrog carries it: enough to
/// resume bit-identically, with its own energy books.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContainerState {
    /// Displacement along the drive axis from the spring's rest position at step n, m.
    pub position: f64,
    /// Velocity over the half step before step n, m/s.
    pub half_velocity: f64,
    /// Acceleration at step n (from all forces on the container), m/s^2.
    pub acceleration: f64,
    /// The velocity the walls move with in the contact law at step n (predicted from the half
    /// step before and the last acceleration, as for the grains), m/s.
    pub predicted_velocity: f64,
    /// Displacement over the step that ended at step n, m.
    pub step: f64,
    /// Viscous and forcing forces at step n, N (the trapezoid's last point).
    pub viscous_force: f64,
    pub forcing_force: f64,
    /// Exact (trapezoid) work of the forcing on the container since t = 0, J.
    pub forcing_work: f64,
    /// Energy taken out by the viscous damper since t = 0, J.
    pub dissipated_viscous: f64,
    /// Container kinetic + spring energy at t = 0, J.
    pub initial_energy: f64,
}

impl ContainerState {
    /// The fields in declaration order, for a log's snapshot table.
    pub fn values(&self) -> [f64; 10] {
        [
            self.position,
            self.half_velocity,
            self.acceleration,
            self.predicted_velocity,
            self.step,
            self.viscous_force,
            self.forcing_force,
            self.forcing_work,
            self.dissipated_viscous,
            self.initial_energy,
        ]
    }

    pub fn from_values(v: &[f64; 10]) -> ContainerState {
        ContainerState {
            position: v[0],
            half_velocity: v[1],
            acceleration: v[2],
            predicted_velocity: v[3],
            step: v[4],
            viscous_force: v[5],
            forcing_force: v[6],
            forcing_work: v[7],
            dissipated_viscous: v[8],
            initial_energy: v[9],
        }
    }
}

/// The books of the ground's motion under base excitation: the grains' wall force over the
/// ground's displacement is work that enters the system from outside.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BaseBooks {
    /// The walls' force on the grains along the drive axis at the last step, N.
    pub wall_force: f64,
    /// Its exact (trapezoid) work over the ground's displacement since t = 0, J.
    pub wall_work: f64,
}

/// The state of a container carried by a structure: one [`ContainerState`] per mode (its
/// modal coordinate as `position`; a spring's one mode is the container itself), and the
/// ground's books under base excitation.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StructureState {
    pub modes: Vec<ContainerState>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<BaseBooks>,
}

/// The ground's displacement under base excitation at time t (0 without).
#[inline]
pub fn ground(s: &crate::structure::StructureDrive, t: f64) -> f64 {
    s.base_amplitude * (s.forcing_omega * t).sin()
}

/// The container's displacement from the modal coordinates: sum_k phi_k q_k, summed from the
/// first term (so a spring's one mode with phi = 1 gives its coordinate's bits).
#[inline]
pub fn mounted(
    modes: &[crate::structure::Mode],
    states: &[ContainerState],
    value: impl Fn(&ContainerState) -> f64,
) -> f64 {
    let mut terms = modes.iter().zip(states).map(|(m, c)| m.mounting * value(c));
    let first = terms.next().unwrap_or(0.0);
    terms.fold(first, |sum, x| sum + x)
}

/// Where the container of `scene` is at a snapshot: the structure's recorded position, or the
/// sine at the snapshot's time.
pub fn centre_at(scene: &Scene, step: u64, dt: f64, container: Option<&StructureState>) -> Vec3 {
    match (container, scene.structure()) {
        (Some(c), Some(s)) => {
            let mut v = Vec3::zeros();
            let mut x = mounted(&s.modes, &c.modes, |m| m.position);
            if s.base_amplitude != 0.0 {
                x += ground(&s, step as f64 * dt);
            }
            v[scene.drive.axis.index()] = x;
            v
        }
        _ => Drive::of(scene).centre(step as f64 * dt),
    }
}
