//! The particles' state: positions, half-step velocities and spins, the forces of the last
//! evaluation, the accumulators of the next, and which particles felt a force.

use super::grains::PerGrain;
use super::integrate::VelocityRange;
use crate::Vec3;

/// Initial particle state for scenes that place particles themselves (tests, `collide`).
#[derive(Clone, Debug, Default)]
pub struct State {
    pub positions: Vec<Vec3>,
    pub velocities: Vec<Vec3>,
    pub angular_velocities: Vec<Vec3>,
}

pub(crate) struct Particles {
    pub radius: f64,
    pub mass: f64,
    pub inertia: f64,
    pub gravity: Vec3,
    /// Gravity's force on one particle.
    pub weight: Vec3,
    pub positions: Vec<Vec3>,
    /// The region (cavity) each particle is in, for good.
    pub region: Vec<u32>,
    /// Velocities at the half step before the current one, v(n-1/2) (leapfrog form: the two
    /// half kicks of Verlet fused into one pass; full-step values are v(n-1/2) + F dt / 2m).
    pub velocities: Vec<Vec3>,
    pub spins: Vec<Vec3>,
    pub forces: Vec<Vec3>,
    pub torques: Vec<Vec3>,
    /// Where the coming force evaluation accumulates; swapped with `forces` after it.
    pub next_forces: Vec<Vec3>,
    pub next_torques: Vec<Vec3>,
    /// Particles with a contact at the last force evaluation, and at the one before (whose
    /// accumulators `next_forces` still holds); `marks` dedups them (step of the last mark).
    pub touched: Vec<u32>,
    pub stale_touched: Vec<u32>,
    pub next_touched: Vec<u32>,
    pub marks: Vec<u64>,
    /// At least the range of the particles' velocities (kept without a pass over all of them
    /// each step: see `integrate::sparse_kick_drift`).
    pub velocity_range: VelocityRange,
    /// Whether the pair stage takes the parallel path: some region holds at least
    /// `PARALLEL_PARTICLES` grains (chosen by size only, never by the machine).
    pub parallel_pairs: bool,
    /// Each grain's radius, inertia and species where grains differ (None: every grain is
    /// `radius`, `mass`, `inertia`: the force stages for `Alike`).
    pub grains: Option<Box<PerGrain>>,
}

/// Borrowed particle state one force evaluation reads.
pub(crate) struct Kinematics<'a> {
    pub positions: &'a [Vec3],
    pub region: &'a [u32],
    /// Half-step velocities v(n-1/2) and spins.
    pub velocities: &'a [Vec3],
    pub spins: &'a [Vec3],
    /// Forces and torques of the previous evaluation (for the predicted velocity).
    pub forces: &'a [Vec3],
    pub torques: &'a [Vec3],
}

/// What one force evaluation writes: the accumulators, and the particles it touched.
pub(crate) struct Accumulation<'a> {
    pub forces: &'a mut [Vec3],
    pub torques: &'a mut [Vec3],
    marks: &'a mut [u64],
    pub touched: &'a mut Vec<u32>,
    /// The evaluation's stamp in `marks`.
    stamp: u64,
    /// Whether touched particles are listed: only the sparse kick reads the list (and the
    /// parallel pair stage's sparse gather, which marks its own).
    track: bool,
}

impl Accumulation<'_> {
    /// Whether `mark` lists touched particles (else it does nothing).
    pub fn tracks(&self) -> bool {
        self.track
    }

    /// Adds particle i to the touched list once per evaluation.
    #[inline(always)]
    pub fn mark(&mut self, i: usize) {
        if self.track && self.marks[i] != self.stamp {
            self.marks[i] = self.stamp;
            self.touched.push(i as u32);
        }
    }
}

/// Half-step values advanced by `share` of each grain's own kick per unit rate (`kicks`).
fn per_grain(half_step: &[Vec3], rates: &[Vec3], kicks: &[f64], share: f64) -> Vec<Vec3> {
    half_step
        .iter()
        .zip(rates)
        .zip(kicks)
        .map(|((v, f), k)| v + f * (share * k))
        .collect()
}

/// Half-step values advanced by half a kick: v(n-1/2) + F(n) dt/2m, the full-step values.
fn half_kicked(half_step: &[Vec3], rates: &[Vec3], factor: f64) -> Vec<Vec3> {
    half_step
        .iter()
        .zip(rates)
        .map(|(v, f)| v + f * factor)
        .collect()
}

impl Particles {
    pub fn new(state: State, region: Vec<u32>, radius: f64, mass: f64, gravity: Vec3) -> Particles {
        let n = state.positions.len();
        let or_rest = |v: Vec<Vec3>| {
            if v.is_empty() {
                vec![Vec3::zeros(); n]
            } else {
                v
            }
        };
        Particles {
            radius,
            mass,
            inertia: 0.4 * mass * radius * radius,
            gravity,
            weight: gravity * mass,
            positions: state.positions,
            region,
            velocities: or_rest(state.velocities),
            spins: or_rest(state.angular_velocities),
            forces: vec![Vec3::zeros(); n],
            torques: vec![Vec3::zeros(); n],
            next_forces: vec![Vec3::zeros(); n],
            next_torques: vec![Vec3::zeros(); n],
            touched: Vec::new(),
            stale_touched: Vec::new(),
            next_touched: Vec::new(),
            marks: vec![u64::MAX; n],
            velocity_range: VelocityRange::UNKNOWN,
            parallel_pairs: false,
            grains: None,
        }
    }

    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Without gravity only the particles that touched something feel a force.
    pub fn sparse(&self) -> bool {
        self.gravity == Vec3::zeros()
    }

    /// The state an evaluation at `stamp` reads, and what it writes.
    pub fn split(&mut self, stamp: u64) -> (Kinematics<'_>, Accumulation<'_>) {
        (
            Kinematics {
                positions: &self.positions,
                region: &self.region,
                velocities: &self.velocities,
                spins: &self.spins,
                forces: &self.forces,
                torques: &self.torques,
            },
            Accumulation {
                forces: &mut self.next_forces,
                torques: &mut self.next_torques,
                marks: &mut self.marks,
                touched: &mut self.next_touched,
                stamp,
                track: self.gravity == Vec3::zeros(),
            },
        )
    }

    /// Makes the accumulated forces the current ones.
    pub fn finish_evaluation(&mut self) {
        std::mem::swap(&mut self.forces, &mut self.next_forces);
        std::mem::swap(&mut self.torques, &mut self.next_torques);
        // the old touched set now names the nonzero entries of next_forces
        std::mem::swap(&mut self.stale_touched, &mut self.touched);
        std::mem::swap(&mut self.touched, &mut self.next_touched);
        self.next_touched.clear();
    }

    /// Velocities at the current step.
    pub fn full_velocities(&self, dt: f64) -> Vec<Vec3> {
        match &self.grains {
            None => half_kicked(&self.velocities, &self.forces, 0.5 * dt / self.mass),
            Some(g) => per_grain(&self.velocities, &self.forces, &g.kick, 0.5),
        }
    }

    pub fn full_spins(&self, dt: f64) -> Vec<Vec3> {
        match &self.grains {
            None => half_kicked(&self.spins, &self.torques, 0.5 * dt / self.inertia),
            Some(g) => per_grain(&self.spins, &self.torques, &g.spin, 0.5),
        }
    }

    /// Grain i's kick per unit force over `share` of a step, dt/m (and per unit torque, dt/I).
    #[inline(always)]
    pub fn kicks(&self, i: usize, dt: f64, share: f64) -> (f64, f64) {
        match &self.grains {
            None => (share * dt / self.mass, share * dt / self.inertia),
            Some(g) => (share * g.kick[i], share * g.spin[i]),
        }
    }
}
