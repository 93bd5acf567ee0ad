//! The step pipeline: kick, drift, neighbour list, forces (pairs then walls), kick, bookkeeping.
//! `Engine<N, T>` is monomorphised per contact-law pair; `Simulation` picks one from the scene.

use crate::contact::{
    Frictionless, Hertz, History, NormalForce, NormalLaw, Slip, TangentialHistory, TangentialLaw,
    Viscoelastic,
};
use crate::drive::{face_normal, Drive, FACES};
use crate::energy::{Accumulators, EnergySample};
use crate::error::{SceneError, SimError};
use crate::insert::random_positions;
use crate::material::{time_step, Contacts};
use crate::neighbor::PairList;
use crate::observer::{Frame, Observer, PeriodSummary, Sampling, WallSample};
use crate::scene::{ContactModel, Scene};
use crate::snapshot::{pack, pack_history, unpack, unpack_history, Snapshot};
use crate::Vec3;

/// Initial particle state for scenes that place particles themselves (tests, `collide`).
#[derive(Clone, Debug, Default)]
pub struct State {
    pub positions: Vec<Vec3>,
    pub velocities: Vec<Vec3>,
    pub angular_velocities: Vec<Vec3>,
}

/// Derived constants of a run, for logs and reports.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Constants {
    pub contacts: Contacts,
    pub dt: f64,
    /// Hertz contact time of a particle pair at the reference speed.
    pub hertz_time: f64,
    pub dt_over_hertz_time: f64,
    /// Steps in one drive period (the period grid is round(k T / dt)).
    pub steps_per_period: f64,
    pub particle_mass: f64,
    pub e_max: f64,
}

// Vec3 is nalgebra's #[repr(C)] [f64; 3]: a slice of them is a slice of 3n f64.
const _: () = assert!(std::mem::size_of::<Vec3>() == 3 * std::mem::size_of::<f64>());

fn flat(v: &[Vec3]) -> &[f64] {
    // SAFETY: Vec3 is a repr(C) array of three f64 with no padding (asserted above).
    unsafe { std::slice::from_raw_parts(v.as_ptr() as *const f64, 3 * v.len()) }
}

fn flat_mut(v: &mut [Vec3]) -> &mut [f64] {
    // SAFETY: as in `flat`; the borrow is exclusive.
    unsafe { std::slice::from_raw_parts_mut(v.as_mut_ptr() as *mut f64, 3 * v.len()) }
}

/// Half-step values advanced by half a kick: v(n-1/2) + F(n) dt/2m, the full-step values.
fn half_kicked(half_step: &[Vec3], rates: &[Vec3], factor: f64) -> Vec<Vec3> {
    half_step
        .iter()
        .zip(rates)
        .map(|(v, f)| v + f * factor)
        .collect()
}

/// Adds particle i to `list` once per evaluation (at `stamp`).
#[inline(always)]
fn mark(marks: &mut [u64], list: &mut Vec<u32>, stamp: u64, i: usize) {
    if marks[i] != stamp {
        marks[i] = stamp;
        list.push(i as u32);
    }
}

/// Marks a wall as the second body of a contact.
const WALL: u32 = u32::MAX;

/// One contact of the current step and the dissipative forces it puts on body i.
#[derive(Clone, Copy, Debug, Default)]
struct Dissipative {
    i: u32,
    j: u32,
    n: Vec3,
    /// Lever arm from a centre to the contact point (half the centre distance for pairs, so
    /// friction conserves angular momentum exactly).
    arm: f64,
    /// Normal force beyond the elastic one (damping, or minus the elastic force when clipped), N.
    normal: f64,
    tangential: Vec3,
    sliding: bool,
}

/// Scenes with at least this many particles take the parallel pair path (chosen by size only,
/// so a scene's results never depend on the machine's thread count).
pub const PARALLEL_PARTICLES: usize = 8192;
/// Pairs per parallel work item: fixed, so partial sums are always formed the same way.
const PAIR_CHUNK: usize = 4096;
/// f64 values per parallel work item of the streaming passes.
const PARTICLE_CHUNK: usize = 3 * 8192;

/// The state the force laws read, borrowed field by field (not through a method on the
/// engine) so that the pair histories stay mutable beside it.
macro_rules! kinematics {
    ($engine:expr) => {
        Kinematics {
            positions: &$engine.positions,
            velocities: &$engine.velocities,
            spins: &$engine.angular_velocities,
            forces: &$engine.forces,
            torques: &$engine.torques,
        }
    };
}

/// Borrowed particle state one force evaluation reads.
struct Kinematics<'a> {
    positions: &'a [Vec3],
    /// Half-step velocities v(n-1/2) and spins.
    velocities: &'a [Vec3],
    spins: &'a [Vec3],
    /// Forces and torques of the previous evaluation (for the predicted velocity).
    forces: &'a [Vec3],
    torques: &'a [Vec3],
}

/// Counts and energy a force evaluation books besides the forces.
#[derive(Clone, Copy, Debug, Default)]
struct Tally {
    contacts: u32,
    /// Contacts whose Coulomb cap held this step.
    sliding_contacts: u32,
    max_overlap: f64,
    /// Energy booked as dissipated by tangential damping and by sliding (spring energy lost on
    /// release, minus energy the springs took in).
    tangential: f64,
    sliding: f64,
}

impl Tally {
    fn absorb(&mut self, o: &Tally) {
        self.contacts += o.contacts;
        self.sliding_contacts += o.sliding_contacts;
        self.max_overlap = self.max_overlap.max(o.max_overlap);
        self.tangential += o.tangential;
        self.sliding += o.sliding;
    }

    /// Energy a tangential spring takes in is not dissipated: book it out of the class it would land in.
    #[inline(always)]
    fn stored(&mut self, out: &crate::contact::TangentialOutcome) {
        if out.sliding {
            self.sliding -= out.stored_change;
        } else {
            self.tangential -= out.stored_change;
        }
    }
}

/// One contact's force on body i (minus on j), the torque on each, and its dissipative record.
struct ContactForce {
    force: Vec3,
    torque: Vec3,
    contact: Dissipative,
}

/// The contact laws and constants of a step: what the per-contact functions need, by value.
#[derive(Clone, Copy)]
struct Kernel<N: NormalLaw, T: TangentialLaw> {
    normal_pair: N,
    normal_wall: N,
    tangential_pair: T,
    tangential_wall: T,
    radius: f64,
    half: Vec3,
    /// Length of the step just taken, s (0 at the first evaluation: no step before it).
    dt: f64,
    kick: f64,
    spin: f64,
}

impl<N: NormalLaw, T: TangentialLaw> Kernel<N, T> {
    // velocity predicted at this force evaluation, v(n-1/2) + F(n-1) dt/2m: damping then sees
    // v(t), not v(t - dt/2), which cuts the restitution error four- to fivefold
    #[inline(always)]
    fn predict(&self, s: &Kinematics, i: usize) -> Vec3 {
        s.velocities[i] + s.forces[i] * self.kick
    }

    #[inline(always)]
    fn predict_spin(&self, s: &Kinematics, i: usize) -> Vec3 {
        s.spins[i] + s.torques[i] * self.spin
    }

    /// The contact of listed pair (i, j), or None (its history released) when apart.
    #[inline(always)]
    fn pair(
        &self,
        i: u32,
        j: u32,
        s: &Kinematics,
        history: &mut History,
        live: &mut bool,
        tally: &mut Tally,
    ) -> Option<ContactForce> {
        let (iu, ju) = (i as usize, j as usize);
        let r = self.radius;
        let d = s.positions[iu] - s.positions[ju];
        let dist2 = d.norm_squared();
        if dist2 >= 4.0 * r * r {
            if T::ENABLED && *live {
                if *history != History::default() {
                    // the spring's energy is lost when the contact opens
                    tally.tangential += history.energy;
                    *history = History::default();
                }
                *live = false;
            }
            return None;
        }
        let dist = dist2.sqrt();
        let n = d / dist;
        let xi = 2.0 * r - dist;
        tally.max_overlap = tally.max_overlap.max(xi);
        tally.contacts += 1;
        let v_rel = self.predict(s, iu) - self.predict(s, ju);
        let xi_dot = -v_rel.dot(&n);
        let normal = self.normal_pair.force(xi, xi_dot);
        let contact = Dissipative {
            i,
            j,
            n,
            normal: normal.total - normal.elastic,
            arm: 0.5 * dist,
            ..Dissipative::default()
        };
        let mut c = ContactForce {
            force: n * normal.total,
            torque: Vec3::zeros(),
            contact,
        };
        if T::ENABLED {
            *live = true;
            // contact-point velocity: v_i - v_j - (a_i w_i + a_j w_j) x n, now (predicted) and
            // over the step just taken (the half-step values moved the bodies)
            let arm = c.contact.arm;
            let v_c = v_rel - (self.predict_spin(s, iu) + self.predict_spin(s, ju)).cross(&n) * arm;
            let moved =
                (s.velocities[iu] - s.velocities[ju] - (s.spins[iu] + s.spins[ju]).cross(&n) * arm)
                    * self.dt;
            Self::add_tangential(
                &self.tangential_pair,
                xi,
                &normal,
                &v_c,
                &moved,
                history,
                &mut c,
                tally,
            );
        }
        Some(c)
    }

    /// Adds the tangential force of a contact whose contact point moves at `v_c` now and moved
    /// by `moved` over the step just taken, and its torque.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn add_tangential(
        law: &T,
        xi: f64,
        normal: &NormalForce,
        v_c: &Vec3,
        moved: &Vec3,
        history: &mut History,
        c: &mut ContactForce,
        tally: &mut Tally,
    ) {
        let n = c.contact.n;
        let approach = -moved.dot(&n);
        // a contact that began within this step slipped only since its surfaces met, a fraction
        // xi / (its approach over the step) of the step: without this the spring starts with an
        // error of order v_t dt that depends on where in a step the contact began
        let first = *history == History::default();
        let began = if first && approach > xi {
            xi / approach
        } else {
            1.0
        };
        let slip = Slip {
            step: (moved + n * approach) * began,
            velocity: v_c - n * v_c.dot(&n),
            first,
        };
        let out = law.force(xi, normal, &n, &slip, history);
        tally.stored(&out);
        tally.sliding_contacts += out.sliding as u32;
        c.contact.tangential = out.force;
        c.contact.sliding = out.sliding;
        c.force += out.force;
        c.torque = n.cross(&out.force) * (-c.contact.arm);
    }

    /// The contact of particle i with `face` (rel: its position relative to the box centre; the
    /// wall moves at `wall_velocity` now and moved by `wall_step` over the last step), or None (a
    /// live history released) when apart.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn wall(
        &self,
        i: usize,
        face: usize,
        rel: &Vec3,
        wall_velocity: &Vec3,
        wall_step: &Vec3,
        s: &Kinematics,
        history: Option<&mut History>,
        live: bool,
        tally: &mut Tally,
    ) -> Option<ContactForce> {
        let axis = face / 2;
        let gap = if face.is_multiple_of(2) {
            rel[axis] + self.half[axis]
        } else {
            self.half[axis] - rel[axis]
        };
        let xi = self.radius - gap;
        if xi <= 0.0 {
            if let (true, Some(h)) = (live, history) {
                // the spring's energy is lost when the contact opens
                tally.tangential += h.energy;
                *h = History::default();
            }
            return None;
        }
        tally.max_overlap = tally.max_overlap.max(xi);
        let n = face_normal(face);
        let v_rel = self.predict(s, i) - wall_velocity;
        let xi_dot = -v_rel.dot(&n);
        let normal = self.normal_wall.force(xi, xi_dot);
        let contact = Dissipative {
            i: i as u32,
            j: WALL,
            n,
            normal: normal.total - normal.elastic,
            arm: gap,
            ..Dissipative::default()
        };
        let mut c = ContactForce {
            force: n * normal.total,
            torque: Vec3::zeros(),
            contact,
        };
        if let (true, Some(h)) = (T::ENABLED, history) {
            let v_c = v_rel - self.predict_spin(s, i).cross(&n) * gap;
            let moved =
                s.velocities[i] * self.dt - wall_step - s.spins[i].cross(&n) * (gap * self.dt);
            Self::add_tangential(
                &self.tangential_wall,
                xi,
                &normal,
                &v_c,
                &moved,
                h,
                &mut c,
                tally,
            );
        }
        Some(c)
    }
}

struct Engine<N: NormalLaw, T: TangentialLaw> {
    scene: Scene,
    constants: Constants,
    drive: Drive,
    normal_pair: N,
    normal_wall: N,
    tangential_pair: T,
    tangential_wall: T,
    radius: f64,
    mass: f64,
    inertia: f64,
    gravity: Vec3,
    step: u64,
    positions: Vec<Vec3>,
    /// Velocities at the half step before the current one, v(n-1/2) (leapfrog form: the two
    /// half kicks of Verlet fused into one pass; full-step values are v(n-1/2) + F dt / 2m).
    velocities: Vec<Vec3>,
    angular_velocities: Vec<Vec3>,
    forces: Vec<Vec3>,
    torques: Vec<Vec3>,
    /// Where the coming force evaluation accumulates; swapped with `forces` after it.
    next_forces: Vec<Vec3>,
    next_torques: Vec<Vec3>,
    /// Particles within a radius plus a skin of a wall when the lists were built: the wall loop's work list.
    near_wall: Vec<u32>,
    /// Particles with a contact at the last force evaluation, and at the one before (whose
    /// accumulators `next_forces` still holds); `marks` dedups them (step of the last mark).
    touched: Vec<u32>,
    stale_touched: Vec<u32>,
    next_touched: Vec<u32>,
    marks: Vec<u64>,
    /// Per-pair force and torque of the parallel path.
    pair_slots: Vec<(Vec3, Vec3)>,
    /// Box centre when the lists were built.
    box_reference: Vec3,
    /// Upper bound of any particle's displacement since the list was built (sum of top speeds x dt).
    displacement_bound: f64,
    list: PairList,
    active: Vec<Dissipative>,
    wall_history: Vec<History>,
    /// Per particle, a bit per face whose contact history is live.
    wall_touch: Vec<u8>,
    acc: Accumulators,
    // this step's wall-side results
    face_force: [Vec3; FACES],
    contacts: u32,
    wall_contacts: u32,
    /// Contacts whose Coulomb cap held at the last evaluation.
    sliding_contacts: u32,
    max_overlap: f64,
    overlap_limit: f64,
}

impl<N: NormalLaw, T: TangentialLaw> Engine<N, T> {
    fn new(scene: Scene, constants: Constants, state: State) -> Engine<N, T> {
        let c = &constants.contacts;
        let n = state.positions.len();
        let radius = scene.particles.radius;
        let mass = scene.particle_mass();
        let g = scene.time.gravity;
        let skin = scene.contact.skin * radius;
        let mut engine = Engine {
            drive: Drive::of(&scene),
            normal_pair: N::new(&c.particle),
            normal_wall: N::new(&c.wall),
            tangential_pair: T::new(&c.particle),
            tangential_wall: T::new(&c.wall),
            radius,
            mass,
            inertia: 0.4 * mass * radius * radius,
            gravity: Vec3::new(g[0], g[1], g[2]),
            step: 0,
            forces: vec![Vec3::zeros(); n],
            torques: vec![Vec3::zeros(); n],
            next_forces: vec![Vec3::zeros(); n],
            next_torques: vec![Vec3::zeros(); n],
            near_wall: Vec::new(),
            pair_slots: Vec::new(),
            touched: Vec::new(),
            stale_touched: Vec::new(),
            next_touched: Vec::new(),
            marks: vec![u64::MAX; n],
            box_reference: Vec3::zeros(),
            displacement_bound: 0.0,
            positions: state.positions,
            velocities: if state.velocities.is_empty() {
                vec![Vec3::zeros(); n]
            } else {
                state.velocities
            },
            angular_velocities: if state.angular_velocities.is_empty() {
                vec![Vec3::zeros(); n]
            } else {
                state.angular_velocities
            },
            list: PairList::new(2.0 * radius, skin),
            active: Vec::new(),
            wall_history: if T::ENABLED {
                vec![History::default(); FACES * n]
            } else {
                Vec::new()
            },
            wall_touch: vec![0; n],
            acc: Accumulators::default(),
            face_force: [Vec3::zeros(); FACES],
            contacts: 0,
            wall_contacts: 0,
            sliding_contacts: 0,
            max_overlap: 0.0,
            overlap_limit: scene.limits.max_overlap * radius,
            scene,
            constants,
        };
        engine.rebuild_list();
        let weight = engine.gravity * engine.mass;
        engine.next_forces.iter_mut().for_each(|f| *f = weight);
        let wall_force = engine.compute_forces(0.0);
        // from full-step to half-step velocities
        let (kick, spin) = (
            0.5 * engine.constants.dt / engine.mass,
            0.5 * engine.constants.dt / engine.inertia,
        );
        for i in 0..n {
            engine.velocities[i] -= engine.forces[i] * kick;
            engine.angular_velocities[i] -= engine.torques[i] * spin;
        }
        engine.acc = Accumulators::default();
        engine.acc.wall_force = [wall_force[0], wall_force[1], wall_force[2]];
        engine.book_dissipation(true);
        engine.acc.initial_energy = engine.energy().stored();
        engine
    }

    fn time(&self) -> f64 {
        self.step as f64 * self.constants.dt
    }

    /// Rebuilds the pair list and the list of particles within a radius plus a skin of a wall.
    fn rebuild_list(&mut self) {
        let centre = self.drive.centre(self.time());
        let lo = centre - self.drive.half;
        self.list
            .rebuild(&self.positions, &lo, &(self.drive.half * 2.0));
        if self.positions.len() >= PARALLEL_PARTICLES {
            self.list.build_incidence(self.positions.len());
        }
        self.box_reference = centre;
        self.displacement_bound = 0.0;
        self.find_near_wall();
    }

    fn find_near_wall(&mut self) {
        let inner = self.drive.half - Vec3::repeat(self.radius + self.list.skin);
        let centre = self.box_reference;
        self.near_wall.clear();
        for (i, x) in self.list.reference.iter().enumerate() {
            let rel = x - centre;
            if rel[0].abs() > inner[0] || rel[1].abs() > inner[1] || rel[2].abs() > inner[2] {
                self.near_wall.push(i as u32);
            }
        }
    }

    /// The dense update: every particle kicked, drifted, its accumulators reset (with gravity, or
    /// on the parallel path, whose gather writes every force).
    /// Returns the largest velocity component.
    fn dense_kick_drift(&mut self, kick: f64, spin: f64) -> f64 {
        let dt = self.constants.dt;
        let n = self.positions.len();
        let parallel = n >= PARALLEL_PARTICLES;
        let (x, v, f) = (
            flat_mut(&mut self.positions),
            flat_mut(&mut self.velocities),
            flat(&self.forces),
        );
        let top = if parallel {
            use rayon::prelude::*;
            x.par_chunks_mut(PARTICLE_CHUNK)
                .zip(v.par_chunks_mut(PARTICLE_CHUNK))
                .zip(f.par_chunks(PARTICLE_CHUNK))
                .map(|((x, v), f)| kernels::kick_drift(x, v, f, 2.0 * kick, dt))
                .reduce(|| 0.0, f64::max)
        } else {
            kernels::kick_drift(x, v, f, 2.0 * kick, dt)
        };
        let weight = self.gravity * self.mass;
        if !parallel {
            self.next_forces.fill(weight);
        }
        if T::ENABLED {
            kernels::kick(
                flat_mut(&mut self.angular_velocities),
                flat(&self.torques),
                2.0 * spin,
            );
            if !parallel {
                flat_mut(&mut self.next_torques).fill(0.0);
            }
        }
        top
    }

    /// Without gravity, track which particles felt a force and update only those.
    fn sparse(&self) -> bool {
        self.gravity == Vec3::zeros()
    }

    /// One velocity-Verlet step, in leapfrog form: kick by the whole step, drift, new forces.
    fn step(&mut self) -> Result<(), SimError> {
        let dt = self.constants.dt;
        let kick = 0.5 * dt / self.mass;
        let spin = 0.5 * dt / self.inertia;
        let n = self.positions.len();
        let top_component;
        if self.sparse() {
            // Without gravity only the particles that touched something felt a force: kick just
            // those (v + 0 is v, so this is the dense update to the bit), clear just the
            // accumulators the last evaluation but one used, then drift everyone.
            for &i in &self.touched {
                let i = i as usize;
                self.velocities[i] += self.forces[i] * (2.0 * kick);
                if T::ENABLED {
                    self.angular_velocities[i] += self.torques[i] * (2.0 * spin);
                }
            }
            for &i in &self.stale_touched {
                self.next_forces[i as usize] = Vec3::zeros();
                self.next_torques[i as usize] = Vec3::zeros();
            }
            let (x, v) = (flat_mut(&mut self.positions), flat(&self.velocities));
            top_component = if n >= PARALLEL_PARTICLES {
                use rayon::prelude::*;
                x.par_chunks_mut(PARTICLE_CHUNK)
                    .zip(v.par_chunks(PARTICLE_CHUNK))
                    .map(|(x, v)| kernels::drift(x, v, dt))
                    .reduce(|| 0.0, f64::max)
            } else {
                kernels::drift(x, v, dt)
            };
        } else {
            top_component = self.dense_kick_drift(kick, spin);
        }
        self.step += 1;
        // Rebuild the lists once some particle, or the box, may have moved half the skin since
        // they were built: a speed bound (|v| <= sqrt(3) max |v_k|) says when to measure, the
        // measurement decides. Particles then never move more than a skin relative to the box.
        self.displacement_bound += 3f64.sqrt() * top_component * dt;
        let half_skin = 0.5 * self.list.skin;
        if (self.drive.centre(self.time()) - self.box_reference).norm() > half_skin {
            self.rebuild_list();
        } else if self.displacement_bound > half_skin {
            let moved = self
                .positions
                .iter()
                .zip(&self.list.reference)
                .map(|(p, r)| (p - r).norm_squared())
                .fold(0.0, f64::max)
                .sqrt();
            if moved > half_skin || self.list.reference.len() != n {
                self.rebuild_list();
            } else {
                self.displacement_bound = moved;
            }
        }
        let t = self.time();
        let wall_force = self.compute_forces(t);
        let wall_step = self.drive.centre(t) - self.drive.centre(t - dt);
        self.acc.advance_wall(dt, &wall_force, &wall_step);
        self.book_dissipation(false);
        if self.max_overlap > self.overlap_limit {
            return Err(SimError::Overlap {
                time: self.time(),
                step: self.step,
                overlap: self.max_overlap,
                radius: self.radius,
                // a step that already resolves the fastest contact did not cause the overlap
                resolved: self.resolves_contacts(),
                suggested_dt: self.suggest_dt(),
            });
        }
        Ok(())
    }

    /// Books the work of this step's dissipative forces over the half steps either side of it.
    /// At `first` there is no half step before.
    fn book_dissipation(&mut self, first: bool) {
        let dt = self.constants.dt;
        let (kick, spin) = (0.5 * dt / self.mass, 0.5 * dt / self.inertia);
        let t = self.time();
        let centre = self.drive.centre(t);
        let wall_before = centre - self.drive.centre(t - dt);
        let wall_after = self.drive.centre(t + dt) - centre;
        let (v, f, w, tq) = (
            &self.velocities,
            &self.forces,
            &self.angular_velocities,
            &self.torques,
        );
        // relative contact-point velocity of i against j (or the wall) at the half step `sign` dt/2
        // away; the stored velocities are the half step before (v_n = v + F dt/2m)
        let contact_velocity = |c: &Dissipative, sign: f64| -> Vec3 {
            let i = c.i as usize;
            let vi = v[i] + f[i] * ((sign + 1.0) * kick);
            if c.j == WALL {
                if T::ENABLED {
                    vi - (w[i] + tq[i] * ((sign + 1.0) * spin)).cross(&c.n) * c.arm
                } else {
                    vi
                }
            } else {
                let j = c.j as usize;
                let vj = v[j] + f[j] * ((sign + 1.0) * kick);
                if T::ENABLED {
                    let spins = w[i] + w[j] + (tq[i] + tq[j]) * ((sign + 1.0) * spin);
                    vi - vj - spins.cross(&c.n) * c.arm
                } else {
                    vi - vj
                }
            }
        };
        let (mut before, mut after) = ([0.0; 3], [0.0; 3]);
        for c in &self.active {
            let mut dr_before = contact_velocity(c, -1.0) * dt;
            let mut dr_after = contact_velocity(c, 1.0) * dt;
            if c.j == WALL {
                dr_before -= wall_before;
                dr_after -= wall_after;
            }
            let class = if c.sliding { 2 } else { 1 };
            before[0] -= 0.5 * c.normal * c.n.dot(&dr_before);
            after[0] -= 0.5 * c.normal * c.n.dot(&dr_after);
            if T::ENABLED {
                before[class] -= 0.5 * c.tangential.dot(&dr_before);
                after[class] -= 0.5 * c.tangential.dot(&dr_after);
            }
        }
        let acc = &mut self.acc;
        if !first {
            acc.dissipated_normal += acc.pending_normal + before[0];
            acc.dissipated_tangential += acc.pending_tangential + before[1];
            acc.dissipated_sliding += acc.pending_sliding + before[2];
        }
        acc.pending_normal = after[0];
        acc.pending_tangential = after[1];
        acc.pending_sliding = after[2];
    }

    /// Forces and torques at time t from positions and predicted velocities, accumulated onto
    /// `next_forces` (which hold the weight) and then swapped in; fills `active` with this step's
    /// contacts. Only particles in `near_wall` are tested against the walls. Returns the total
    /// force of the walls on the granulate.
    fn compute_forces(&mut self, t: f64) -> Vec3 {
        self.active.clear();
        let kernel = self.kernel();
        let mut tally = Tally {
            max_overlap: self.max_overlap,
            ..Tally::default()
        };
        let state = kinematics!(self);
        if self.positions.len() >= PARALLEL_PARTICLES {
            self.pair_forces_parallel(&kernel, &mut tally);
        } else {
            for (k, &[i, j]) in self.list.pairs.iter().enumerate() {
                let (history, live) = (&mut self.list.history[k], &mut self.list.live[k]);
                if let Some(c) = kernel.pair(i, j, &state, history, live, &mut tally) {
                    let (iu, ju) = (i as usize, j as usize);
                    self.next_forces[iu] += c.force;
                    self.next_forces[ju] -= c.force;
                    if T::ENABLED {
                        self.next_torques[iu] += c.torque;
                        self.next_torques[ju] += c.torque;
                    }
                    mark(&mut self.marks, &mut self.next_touched, self.step, iu);
                    mark(&mut self.marks, &mut self.next_touched, self.step, ju);
                    self.active.push(c.contact);
                }
            }
        }
        // walls: each particle near one against the faces it can reach
        let centre = self.drive.centre(t);
        let wall_velocity = self.drive.velocity_vector(t);
        let wall_step = centre - self.drive.centre(t - kernel.dt);
        self.face_force = [Vec3::zeros(); FACES];
        let mut wall_contacts = 0u32;
        let state = kinematics!(self);
        for &i in &self.near_wall {
            let i = i as usize;
            let rel = state.positions[i] - centre;
            let touch = self.wall_touch[i];
            for face in 0..FACES {
                let bit = 1u8 << face;
                // most near particles are near one face only: skip the others cheaply
                let axis = face / 2;
                let gap = if face % 2 == 0 {
                    rel[axis] + kernel.half[axis]
                } else {
                    kernel.half[axis] - rel[axis]
                };
                if gap >= kernel.radius && touch & bit == 0 {
                    continue;
                }
                let history = if T::ENABLED {
                    Some(&mut self.wall_history[FACES * i + face])
                } else {
                    None
                };
                let live = self.wall_touch[i] & bit != 0;
                match kernel.wall(
                    i,
                    face,
                    &rel,
                    &wall_velocity,
                    &wall_step,
                    &state,
                    history,
                    live,
                    &mut tally,
                ) {
                    None => self.wall_touch[i] &= !bit,
                    Some(c) => {
                        if T::ENABLED {
                            self.wall_touch[i] |= bit;
                            self.next_torques[i] += c.torque;
                        }
                        wall_contacts += 1;
                        mark(&mut self.marks, &mut self.next_touched, self.step, i);
                        self.next_forces[i] += c.force;
                        self.face_force[face] += c.force;
                        self.active.push(c.contact);
                    }
                }
            }
        }
        self.acc.dissipated_tangential += tally.tangential;
        self.acc.dissipated_sliding += tally.sliding;
        self.contacts = tally.contacts;
        self.sliding_contacts = tally.sliding_contacts;
        self.wall_contacts = wall_contacts;
        self.max_overlap = tally.max_overlap;
        std::mem::swap(&mut self.forces, &mut self.next_forces);
        std::mem::swap(&mut self.torques, &mut self.next_torques);
        // the old touched set now names the nonzero entries of next_forces
        std::mem::swap(&mut self.stale_touched, &mut self.touched);
        std::mem::swap(&mut self.touched, &mut self.next_touched);
        self.next_touched.clear();
        self.face_force.iter().sum()
    }

    /// The pair loop for large scenes: fixed-size chunks of pairs in parallel, each writing its
    /// own force slots and tally, then every particle gathers its pairs in pair order. The
    /// chunking does not depend on the thread count, so neither do the results.
    fn pair_forces_parallel(&mut self, kernel: &Kernel<N, T>, tally: &mut Tally) {
        use rayon::prelude::*;
        let pairs = &self.list.pairs;
        self.pair_slots
            .resize(pairs.len(), (Vec3::zeros(), Vec3::zeros()));
        let state = kinematics!(self);
        let chunks: Vec<(Tally, Vec<Dissipative>)> = pairs
            .par_chunks(PAIR_CHUNK)
            .zip(self.list.history.par_chunks_mut(PAIR_CHUNK))
            .zip(self.list.live.par_chunks_mut(PAIR_CHUNK))
            .zip(self.pair_slots.par_chunks_mut(PAIR_CHUNK))
            .map(|(((pairs, history), live), slots)| {
                let mut part = Tally::default();
                let mut active = Vec::new();
                for (m, &[i, j]) in pairs.iter().enumerate() {
                    slots[m] =
                        match kernel.pair(i, j, &state, &mut history[m], &mut live[m], &mut part) {
                            Some(c) => {
                                active.push(c.contact);
                                (c.force, c.torque)
                            }
                            None => (Vec3::zeros(), Vec3::zeros()),
                        };
                }
                (part, active)
            })
            .collect();
        for (part, active) in chunks {
            tally.absorb(&part);
            self.active.extend(active);
        }
        let (start, incident, slots) = (
            &self.list.incident_start,
            &self.list.incident,
            &self.pair_slots,
        );
        // the sum of particle i's pair forces and torques, in pair order
        let gather = |i: usize| {
            let (mut f, mut t) = (Vec3::zeros(), Vec3::zeros());
            for &e in &incident[start[i] as usize..start[i + 1] as usize] {
                let (force, torque) = slots[(e >> 1) as usize];
                if e & 1 == 0 {
                    f += force;
                } else {
                    f -= force;
                }
                if T::ENABLED {
                    t += torque;
                }
            }
            (f, t)
        };
        if self.sparse() {
            // only the touched particles have pair forces; their accumulators start at zero
            for c in &self.active {
                mark(
                    &mut self.marks,
                    &mut self.next_touched,
                    self.step,
                    c.i as usize,
                );
                mark(
                    &mut self.marks,
                    &mut self.next_touched,
                    self.step,
                    c.j as usize,
                );
            }
            let sums: Vec<(Vec3, Vec3)> = self
                .next_touched
                .par_iter()
                .map(|&i| gather(i as usize))
                .collect();
            for (&i, (f, t)) in self.next_touched.iter().zip(sums) {
                self.next_forces[i as usize] += f;
                self.next_torques[i as usize] += t;
            }
        } else {
            let weight = self.gravity * self.mass;
            self.next_forces
                .par_iter_mut()
                .zip(self.next_torques.par_iter_mut())
                .enumerate()
                .for_each(|(i, (f, t))| {
                    let (pf, pt) = gather(i);
                    *f = weight + pf;
                    *t = pt;
                });
        }
    }

    fn kernel(&self) -> Kernel<N, T> {
        let dt = self.constants.dt;
        Kernel {
            normal_pair: self.normal_pair,
            normal_wall: self.normal_wall,
            tangential_pair: self.tangential_pair,
            tangential_wall: self.tangential_wall,
            radius: self.radius,
            half: self.drive.half,
            dt: if self.step == 0 { 0.0 } else { dt },
            kick: 0.5 * dt / self.mass,
            spin: 0.5 * dt / self.inertia,
        }
    }

    /// Velocities at the current step.
    fn full_velocities(&self) -> Vec<Vec3> {
        half_kicked(
            &self.velocities,
            &self.forces,
            0.5 * self.constants.dt / self.mass,
        )
    }

    fn full_spins(&self) -> Vec<Vec3> {
        half_kicked(
            &self.angular_velocities,
            &self.torques,
            0.5 * self.constants.dt / self.inertia,
        )
    }

    fn energy(&self) -> EnergySample {
        let r = self.radius;
        let kt: f64 = self
            .full_velocities()
            .iter()
            .map(|v| v.norm_squared())
            .sum::<f64>()
            * 0.5
            * self.mass;
        let kr: f64 = self
            .full_spins()
            .iter()
            .map(|w| w.norm_squared())
            .sum::<f64>()
            * 0.5
            * self.inertia;
        let dt = self.constants.dt;
        let correction = -dt * dt / 8.0
            * (self.forces.iter().map(|f| f.norm_squared()).sum::<f64>() / self.mass
                + self.torques.iter().map(|t| t.norm_squared()).sum::<f64>() / self.inertia);
        let mut elastic_normal = 0.0;
        for &[i, j] in &self.list.pairs {
            let xi = 2.0 * r - (self.positions[i as usize] - self.positions[j as usize]).norm();
            if xi > 0.0 {
                elastic_normal += self.normal_pair.energy(xi);
            }
        }
        let t = self.time();
        let centre = self.drive.centre(t);
        for p in &self.positions {
            let rel = p - centre;
            for axis in 0..3 {
                for gap in [
                    rel[axis] + self.drive.half[axis],
                    self.drive.half[axis] - rel[axis],
                ] {
                    if r - gap > 0.0 {
                        elastic_normal += self.normal_wall.energy(r - gap);
                    }
                }
            }
        }
        let elastic_tangential: f64 = self
            .list
            .history
            .iter()
            .chain(self.wall_history.iter())
            .map(|h| h.energy)
            .sum();
        let potential_gravity = -self.mass
            * self
                .positions
                .iter()
                .map(|p| self.gravity.dot(p))
                .sum::<f64>();
        EnergySample {
            time: t,
            step: self.step,
            kinetic_translational: kt,
            kinetic_rotational: kr,
            kinetic_verlet_correction: correction,
            elastic_normal,
            elastic_tangential,
            potential_gravity,
            dissipated_normal: self.acc.dissipated_normal,
            dissipated_tangential: self.acc.dissipated_tangential,
            dissipated_sliding: self.acc.dissipated_sliding,
            wall_work: self.acc.wall_work,
            initial_energy: self.acc.initial_energy,
            contacts: self.contacts,
            wall_contacts: self.wall_contacts,
            max_overlap: self.max_overlap,
        }
    }

    /// The fastest speed relative to the box now, at least the reference speed.
    fn fastest_speed(&self) -> f64 {
        let box_v = self.drive.velocity_vector(self.time());
        self.velocities
            .iter()
            .map(|v| (v - box_v).norm())
            .filter(|v| v.is_finite())
            .fold(self.constants.contacts.reference_velocity, f64::max)
    }

    /// Whether the step resolves a contact at the fastest speed now as finely as the default.
    fn resolves_contacts(&self) -> bool {
        let tau = self
            .constants
            .contacts
            .shortest_hertz_time(self.fastest_speed());
        self.constants.dt <= crate::scene::DEFAULT_DT_FRACTION * tau * (1.0 + 1e-9)
    }

    /// A time step to try after a failure: the default fraction of the Hertz time at twice the
    /// fastest speed now, at most half the step.
    fn suggest_dt(&self) -> f64 {
        let tau = self
            .constants
            .contacts
            .shortest_hertz_time(2.0 * self.fastest_speed());
        (crate::scene::DEFAULT_DT_FRACTION * tau).min(0.5 * self.constants.dt)
    }

    /// NaN, escapes and the energy balance, every `limits.check_every` steps.
    fn check_health(&self) -> Result<(), SimError> {
        let t = self.time();
        let centre = self.drive.centre(t);
        for (i, (p, v)) in self.positions.iter().zip(&self.velocities).enumerate() {
            if !(p.iter().all(|x| x.is_finite()) && v.iter().all(|x| x.is_finite())) {
                return Err(SimError::NotFinite {
                    time: t,
                    step: self.step,
                    particle: i,
                    suggested_dt: self.suggest_dt(),
                });
            }
            let rel = p - centre;
            if (0..3).any(|k| rel[k].abs() > self.drive.half[k]) {
                return Err(SimError::Escaped {
                    time: t,
                    step: self.step,
                    particle: i,
                    suggested_dt: self.suggest_dt(),
                });
            }
        }
        let e = self.energy();
        let error = e.balance_error();
        let scale = e.scale();
        // a NaN error fails too
        let within = error.abs() <= self.scene.limits.energy_tolerance * scale;
        if !within {
            return Err(SimError::EnergyBalance {
                time: t,
                step: self.step,
                error,
                scale,
                suggested_dt: self.suggest_dt(),
            });
        }
        Ok(())
    }

    fn wall_sample(&self) -> WallSample {
        let t = self.time();
        let imp = self.acc.impulse;
        WallSample {
            time: t,
            step: self.step,
            position: self.drive.position(t),
            velocity: self.drive.velocity(t),
            force: self.face_force.iter().sum(),
            face_force: self.face_force,
            work: self.acc.wall_work,
            impulse: Vec3::new(imp[0], imp[1], imp[2]),
            contacts: self.wall_contacts,
        }
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot {
            step: self.step,
            time: self.time(),
            dt: self.constants.dt,
            positions: pack(&self.positions),
            velocities: pack(&self.full_velocities()),
            angular_velocities: pack(&self.full_spins()),
            half_step_velocities: pack(&self.velocities),
            half_step_angular_velocities: pack(&self.angular_velocities),
            forces: pack(&self.forces),
            torques: pack(&self.torques),
            reference: pack(&self.list.reference),
            pairs: self.list.pairs.clone(),
            pair_history: pack_history(&self.list.history),
            wall_history: pack_history(&self.wall_history),
            accumulators: self.acc,
            list_builds: self.list.builds,
            displacement_bound: self.displacement_bound,
            box_reference: [
                self.box_reference[0],
                self.box_reference[1],
                self.box_reference[2],
            ],
            face_force: self.face_force.iter().map(|f| [f[0], f[1], f[2]]).collect(),
            contacts: self.contacts,
            wall_contacts: self.wall_contacts,
            max_overlap: self.max_overlap,
        }
    }

    fn restore(&mut self, s: &Snapshot) {
        self.step = s.step;
        self.positions = unpack(&s.positions);
        self.velocities = unpack(&s.half_step_velocities);
        self.angular_velocities = unpack(&s.half_step_angular_velocities);
        self.forces = unpack(&s.forces);
        self.torques = unpack(&s.torques);
        self.list.reference = unpack(&s.reference);
        self.list.pairs = s.pairs.clone();
        self.list.history = unpack_history(&s.pair_history);
        self.list.mark_live();
        self.list.builds = s.list_builds;
        self.displacement_bound = s.displacement_bound;
        self.box_reference = Vec3::from(s.box_reference);
        self.find_near_wall();
        // the particles that felt a force at the snapshot's step; fresh accumulators
        self.touched = (0..self.positions.len() as u32)
            .filter(|&i| {
                self.forces[i as usize] != Vec3::zeros()
                    || self.torques[i as usize] != Vec3::zeros()
            })
            .collect();
        self.stale_touched.clear();
        self.next_forces.fill(Vec3::zeros());
        self.next_torques.fill(Vec3::zeros());
        if self.positions.len() >= PARALLEL_PARTICLES {
            self.list.build_incidence(self.positions.len());
        }
        self.wall_history = unpack_history(&s.wall_history);
        self.wall_touch = vec![0; self.positions.len()];
        for (k, h) in self.wall_history.iter().enumerate() {
            if *h != History::default() {
                self.wall_touch[k / FACES] |= 1 << (k % FACES);
            }
        }
        self.acc = s.accumulators;
        self.face_force = std::array::from_fn(|f| {
            Vec3::new(s.face_force[f][0], s.face_force[f][1], s.face_force[f][2])
        });
        self.contacts = s.contacts;
        self.wall_contacts = s.wall_contacts;
        self.max_overlap = s.max_overlap;
    }

    fn period_boundary(&self, k: u64) -> u64 {
        (k as f64 * self.constants.steps_per_period).round() as u64
    }

    /// Index of the period the current step lies in (boundary steps belong to the period they end).
    fn periods_done(&self) -> u64 {
        let mut k = (self.step as f64 / self.constants.steps_per_period).floor() as u64;
        while self.period_boundary(k + 1) <= self.step {
            k += 1;
        }
        while k > 0 && self.period_boundary(k) > self.step {
            k -= 1;
        }
        k
    }

    fn run_periods(
        &mut self,
        periods: u64,
        sampling: &Sampling,
        observer: &mut dyn Observer,
    ) -> Result<(), SimError> {
        let obs = |e: crate::observer::ObserverError| SimError::Observer(e.to_string());
        let first = self.periods_done();
        let last = first + periods;
        let end_step = self.period_boundary(last);
        let mut period = first;
        let mut period_start_work = self.acc.wall_work;
        let mut period_start_step = self.period_boundary(first);
        if period_start_step != self.step {
            // resumed mid-period: the summary of this period would be partial
            period_start_step = self.step;
        }
        let check_every = self.scene.limits.check_every;
        let due = |every: u64, step: u64| every > 0 && step.is_multiple_of(every);
        if self.step == 0 {
            self.emit(sampling, observer, true).map_err(obs)?;
        }
        while self.step < end_step {
            self.step()?;
            let s = self.step;
            if s.is_multiple_of(check_every) {
                self.check_health()?;
                observer.progress(s, end_step);
            }
            if due(sampling.wall_every, s)
                || due(sampling.frame_every, s)
                || due(sampling.energy_every, s)
            {
                self.emit(sampling, observer, false).map_err(obs)?;
            }
            if s == self.period_boundary(period + 1) {
                let work = self.acc.wall_work - period_start_work;
                let e_max = self.constants.e_max;
                let summary = PeriodSummary {
                    index: period as u32,
                    t_start: period_start_step as f64 * self.constants.dt,
                    t_end: self.time(),
                    step_start: period_start_step,
                    step_end: s,
                    work,
                    e_max,
                    efficiency: if e_max > 0.0 { work / e_max } else { 0.0 },
                };
                period += 1;
                period_start_work = self.acc.wall_work;
                period_start_step = s;
                self.check_health()?;
                observer.period(&summary).map_err(obs)?;
                let every = sampling.snapshot_every_periods as u64;
                if every > 0 && period.is_multiple_of(every) {
                    observer.snapshot(&self.snapshot()).map_err(obs)?;
                }
            }
        }
        observer.progress(self.step, end_step);
        Ok(())
    }

    /// Calls the observer for whatever is due at this step (everything at `all`).
    fn emit(
        &mut self,
        sampling: &Sampling,
        observer: &mut dyn Observer,
        all: bool,
    ) -> Result<(), crate::observer::ObserverError> {
        let s = self.step;
        let due = |every: u64| every > 0 && (all || s.is_multiple_of(every));
        if due(sampling.wall_every) {
            observer.wall(&self.wall_sample())?;
        }
        if due(sampling.energy_every) {
            observer.energy(&self.energy())?;
            self.max_overlap = 0.0;
        }
        if due(sampling.frame_every) {
            let t = self.time();
            let (velocities, spins) = (self.full_velocities(), self.full_spins());
            observer.frame(&Frame {
                time: t,
                step: s,
                radius: self.radius,
                positions: &self.positions,
                velocities: &velocities,
                angular_velocities: &spins,
                box_centre: self.drive.centre(t),
                box_size: self.drive.half * 2.0,
            })?;
        }
        Ok(())
    }
}

/// What `Simulation` needs of an engine, whatever its contact laws.
trait Stepper: Send {
    fn step(&mut self) -> Result<(), SimError>;
    fn run_periods(
        &mut self,
        periods: u64,
        sampling: &Sampling,
        observer: &mut dyn Observer,
    ) -> Result<(), SimError>;
    fn check_health(&self) -> Result<(), SimError>;
    fn energy(&self) -> EnergySample;
    fn wall_sample(&self) -> WallSample;
    fn snapshot(&self) -> Snapshot;
    fn restore(&mut self, s: &Snapshot);
    fn step_index(&self) -> u64;
    fn positions(&self) -> &[Vec3];
    fn velocities(&self) -> Vec<Vec3>;
    fn angular_velocities(&self) -> Vec<Vec3>;
    fn forces(&self) -> &[Vec3];
    fn pairs(&self) -> &[[u32; 2]];
    fn list_builds(&self) -> u64;
    fn periods_done(&self) -> u64;
    fn sliding_contacts(&self) -> u32;
}

impl<N: NormalLaw, T: TangentialLaw> Stepper for Engine<N, T> {
    fn step(&mut self) -> Result<(), SimError> {
        Engine::step(self)
    }
    fn run_periods(
        &mut self,
        periods: u64,
        sampling: &Sampling,
        observer: &mut dyn Observer,
    ) -> Result<(), SimError> {
        Engine::run_periods(self, periods, sampling, observer)
    }
    fn check_health(&self) -> Result<(), SimError> {
        Engine::check_health(self)
    }
    fn energy(&self) -> EnergySample {
        Engine::energy(self)
    }
    fn wall_sample(&self) -> WallSample {
        Engine::wall_sample(self)
    }
    fn snapshot(&self) -> Snapshot {
        Engine::snapshot(self)
    }
    fn restore(&mut self, s: &Snapshot) {
        Engine::restore(self, s)
    }
    fn step_index(&self) -> u64 {
        self.step
    }
    fn positions(&self) -> &[Vec3] {
        &self.positions
    }
    fn velocities(&self) -> Vec<Vec3> {
        self.full_velocities()
    }
    fn angular_velocities(&self) -> Vec<Vec3> {
        self.full_spins()
    }
    fn forces(&self) -> &[Vec3] {
        &self.forces
    }
    fn pairs(&self) -> &[[u32; 2]] {
        &self.list.pairs
    }
    fn list_builds(&self) -> u64 {
        self.list.builds
    }
    fn periods_done(&self) -> u64 {
        Engine::periods_done(self)
    }
    fn sliding_contacts(&self) -> u32 {
        self.sliding_contacts
    }
}

/// A running damper simulation with the contact laws its scene asks for.
pub struct Simulation {
    scene: Scene,
    constants: Constants,
    engine: Box<dyn Stepper>,
}

impl Simulation {
    /// The scene's particles inserted at random, at rest.
    pub fn new(scene: &Scene) -> Result<Simulation, SceneError> {
        let positions = random_positions(scene)?;
        Simulation::with_state(
            scene,
            State {
                positions,
                ..State::default()
            },
        )
    }

    /// The scene with particles placed by the caller.
    pub fn with_state(scene: &Scene, state: State) -> Result<Simulation, SceneError> {
        let n = state.positions.len();
        for (name, len) in [
            ("velocities", state.velocities.len()),
            ("angular velocities", state.angular_velocities.len()),
        ] {
            if len != 0 && len != n {
                return Err(SceneError::Invalid {
                    key: "state".into(),
                    why: format!("{len} {name} for {n} particles"),
                });
            }
        }
        // the state's particles are the run's: E_max (so eta) counts them, not the scene's count
        let mut scene = scene.clone();
        scene.particles.count = n;
        let constants = Simulation::constants_of(&scene);
        let frictional = scene.material.friction > 0.0;
        let s = scene.clone();
        let engine: Box<dyn Stepper> = match (scene.contact.model, frictional) {
            (ContactModel::Viscoelastic, true) => Box::new(
                Engine::<Viscoelastic, TangentialHistory>::new(s, constants, state),
            ),
            (ContactModel::Viscoelastic, false) => Box::new(
                Engine::<Viscoelastic, Frictionless>::new(s, constants, state),
            ),
            (ContactModel::Hertz, true) => {
                Box::new(Engine::<Hertz, TangentialHistory>::new(s, constants, state))
            }
            (ContactModel::Hertz, false) => {
                Box::new(Engine::<Hertz, Frictionless>::new(s, constants, state))
            }
        };
        Ok(Simulation {
            scene,
            constants,
            engine,
        })
    }

    /// Continues from a snapshot of a run of the same scene.
    pub fn resume(scene: &Scene, snapshot: &Snapshot) -> Result<Simulation, SceneError> {
        let constants = Simulation::constants_of(scene);
        let mismatch = |why: String| SceneError::Invalid {
            key: "snapshot".into(),
            why,
        };
        if snapshot.dt != constants.dt {
            return Err(mismatch(format!(
                "taken at dt = {} but the scene gives dt = {}",
                snapshot.dt, constants.dt
            )));
        }
        if snapshot.positions.len() != scene.particles.count {
            return Err(mismatch(format!(
                "holds {} particles but the scene has {}",
                snapshot.positions.len(),
                scene.particles.count
            )));
        }
        let positions = unpack(&snapshot.positions);
        let mut sim = Simulation::with_state(
            scene,
            State {
                positions,
                ..State::default()
            },
        )?;
        let wall_len = if scene.material.friction > 0.0 {
            6 * scene.particles.count
        } else {
            0
        };
        if snapshot.wall_history.len() != wall_len
            || snapshot.pair_history.len() != snapshot.pairs.len()
            || snapshot.face_force.len() != FACES
        {
            return Err(mismatch(
                "its contact histories do not fit the scene's friction setting".into(),
            ));
        }
        sim.engine.restore(snapshot);
        Ok(sim)
    }

    pub fn constants_of(scene: &Scene) -> Constants {
        let contacts = Contacts::of(scene);
        let dt = time_step(scene, &contacts)
            .unwrap_or_else(|| crate::timestep::default_time_step(scene, &contacts));
        let hertz_time = contacts.particle.hertz_time(contacts.reference_velocity);
        Constants {
            contacts,
            dt,
            hertz_time,
            dt_over_hertz_time: dt / hertz_time,
            steps_per_period: scene.period() / dt,
            particle_mass: scene.particle_mass(),
            e_max: scene.e_max(),
        }
    }

    /// The recording schedule the scene's `[output]` asks for.
    pub fn sampling(&self) -> Sampling {
        let spp = self.constants.steps_per_period;
        let every = |per_period: u32| {
            if per_period == 0 {
                0
            } else {
                ((spp / per_period as f64).round() as u64).max(1)
            }
        };
        let o = &self.scene.output;
        Sampling {
            wall_every: every(o.wall_per_period),
            frame_every: every(o.frames_per_period),
            energy_every: every(o.energy_per_period),
            snapshot_every_periods: if o.snapshots_per_period == 0 { 0 } else { 1 },
        }
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    pub fn constants(&self) -> &Constants {
        &self.constants
    }
    pub fn dt(&self) -> f64 {
        self.constants.dt
    }
    pub fn step_index(&self) -> u64 {
        self.engine.step_index()
    }
    pub fn time(&self) -> f64 {
        self.engine.step_index() as f64 * self.constants.dt
    }
    pub fn periods_done(&self) -> u64 {
        self.engine.periods_done()
    }

    /// Advances one step.
    pub fn step(&mut self) -> Result<(), SimError> {
        self.engine.step()
    }

    /// Advances `n` steps with health checks at the scene's interval.
    pub fn steps(&mut self, n: u64) -> Result<(), SimError> {
        let every = self.scene.limits.check_every;
        for _ in 0..n {
            self.engine.step()?;
            if self.engine.step_index().is_multiple_of(every) {
                self.engine.check_health()?;
            }
        }
        Ok(())
    }

    /// Runs `periods` more drive periods, reporting to `observer` on `sampling`'s grid.
    pub fn run_periods(
        &mut self,
        periods: u64,
        sampling: &Sampling,
        observer: &mut dyn Observer,
    ) -> Result<(), SimError> {
        self.engine.run_periods(periods, sampling, observer)
    }

    pub fn check_health(&self) -> Result<(), SimError> {
        self.engine.check_health()
    }
    pub fn energy(&self) -> EnergySample {
        self.engine.energy()
    }
    pub fn wall_sample(&self) -> WallSample {
        self.engine.wall_sample()
    }
    pub fn snapshot(&self) -> Snapshot {
        self.engine.snapshot()
    }
    pub fn positions(&self) -> &[Vec3] {
        self.engine.positions()
    }
    /// Velocities at the current step.
    pub fn velocities(&self) -> Vec<Vec3> {
        self.engine.velocities()
    }
    pub fn angular_velocities(&self) -> Vec<Vec3> {
        self.engine.angular_velocities()
    }
    pub fn forces(&self) -> &[Vec3] {
        self.engine.forces()
    }
    /// Candidate pairs of the current neighbour list.
    pub fn neighbour_pairs(&self) -> &[[u32; 2]] {
        self.engine.pairs()
    }
    pub fn list_builds(&self) -> u64 {
        self.engine.list_builds()
    }
    /// Contacts (pair and wall) whose Coulomb cap held at the last step.
    pub fn sliding_contacts(&self) -> u32 {
        self.engine.sliding_contacts()
    }
}

/// The per-particle streaming loops, compiled twice: for the baseline target and for AVX2 (no
/// FMA, so both give the same bits), picked at run time.
mod kernels {
    #[inline(always)]
    fn kick_drift_body(x: &mut [f64], v: &mut [f64], f: &[f64], kick: f64, dt: f64) -> f64 {
        let n = v.len();
        let (x, f) = (&mut x[..n], &f[..n]);
        for k in 0..n {
            v[k] += f[k] * kick;
            x[k] += v[k] * dt;
        }
        max_abs(v)
    }

    #[inline(always)]
    fn drift_body(x: &mut [f64], v: &[f64], dt: f64) -> f64 {
        let x = &mut x[..v.len()];
        for k in 0..v.len() {
            x[k] += v[k] * dt;
        }
        max_abs(v)
    }

    // four independent maxima so the reduction vectorises
    #[inline(always)]
    fn max_abs(v: &[f64]) -> f64 {
        let mut top = [0.0_f64; 4];
        for chunk in v.chunks_exact(4) {
            for j in 0..4 {
                let a = chunk[j].abs();
                top[j] = if a > top[j] { a } else { top[j] };
            }
        }
        for a in v.chunks_exact(4).remainder() {
            top[0] = top[0].max(a.abs());
        }
        top[0].max(top[1]).max(top[2]).max(top[3])
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn drift_avx2(x: &mut [f64], v: &[f64], dt: f64) -> f64 {
        drift_body(x, v, dt)
    }

    /// x += v dt; returns max |v_k|.
    pub fn drift(x: &mut [f64], v: &[f64], dt: f64) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { drift_avx2(x, v, dt) };
        }
        drift_body(x, v, dt)
    }

    #[inline(always)]
    fn kick_body(v: &mut [f64], f: &[f64], kick: f64) {
        let f = &f[..v.len()];
        for k in 0..v.len() {
            v[k] += f[k] * kick;
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn kick_drift_avx2(x: &mut [f64], v: &mut [f64], f: &[f64], kick: f64, dt: f64) -> f64 {
        kick_drift_body(x, v, f, kick, dt)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn kick_avx2(v: &mut [f64], f: &[f64], kick: f64) {
        kick_body(v, f, kick)
    }

    /// v += f kick; x += v dt; returns max |v_k|.
    pub fn kick_drift(x: &mut [f64], v: &mut [f64], f: &[f64], kick: f64, dt: f64) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { kick_drift_avx2(x, v, f, kick, dt) };
        }
        kick_drift_body(x, v, f, kick, dt)
    }

    /// v += f kick.
    pub fn kick(v: &mut [f64], f: &[f64], kick: f64) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { kick_avx2(v, f, kick) };
        }
        kick_body(v, f, kick)
    }
}
