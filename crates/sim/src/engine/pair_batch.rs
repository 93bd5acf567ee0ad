//! The pair stage's contacts in batches, stage by stage, each stage's values laid out by
//! component (`Lanes`), so the compiler puts the contacts of a stage side by side in the
//! vector units: which pairs touch, their normals, their velocities, the normal law, the
//! tangential law, then the books and the forces in pair order.
//!
//! Every contact's arithmetic is what a pass over it alone does, operation for operation (no
//! fused multiply-adds, no reordered sums), so the results keep their bits; only the order in
//! which different contacts' operations run changes. The stages that need another array
//! (gathering a pair's velocities, its history) or a branch (a contact beginning or ending
//! within the step) are their own scalar loops over the batch.

use super::contact::{ContactForce, Dissipative, Kernel, Tally};
use super::sizes::Sizes;
use super::state::Kinematics;
use crate::contact::{
    begins_or_ends, step_normal_edge, step_normal_law, History, NormalForce, NormalLaw,
    TangentialLaw,
};
use crate::material::PairConstants;
use crate::Vec3;

/// Contacts a batch holds: enough to fill the vector units and overlap the contacts' square
/// roots and divisions, few enough that a batch's lanes (about 26 kB) stay in the first-level
/// cache.
const BATCH: usize = 64;

/// Listed pairs whose due times the search for touching ones tests at once (a mask's bits).
const MASK_BLOCK: usize = 64;

/// Bit m set where pair `base + m` is due (`PairList::due`; not `>=`: a NaN due time is due).
/// A pair in contact, and so one holding a history, is due at the next evaluation.
#[inline(always)]
fn due_mask(due: &[f64], base: usize, clock: f64) -> u64 {
    let block = &due[base..due.len().min(base + MASK_BLOCK)];
    #[cfg(test)]
    if EVERY_ONE_DUE.get() {
        return u64::MAX
            .checked_shr((MASK_BLOCK - block.len()) as u32)
            .unwrap_or(0);
    }
    let mut mask = 0u64;
    for (m, &t) in block.iter().enumerate() {
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        let is_due = !(clock < t);
        mask |= (is_due as u64) << m;
    }
    mask
}

/// Half the gap of a pair at squared distance `dist2` whose radii sum to `sum` (`reach` its
/// square), from below and without a square root: d - s = (d^2 - s^2) / (d + s), and
/// d <= (d^2 + s^2) / 2s, so half of it is at least (d^2 - s^2) s / (d^2 + 3 s^2): exact at
/// touching, 0.03% short at d = 1.1 s. Negative in contact; a NaN stays one.
#[inline(always)]
fn half_gap(dist2: f64, sum: f64, reach: f64) -> f64 {
    (dist2 - reach) * sum / (dist2 + 3.0 * reach)
}

/// `half_gap` for alike grains, without its division: the fraction taken from below by its
/// tangent at d = s, (5 s^2 - d^2) / 16 s^4 (`alike` = 1 / 16 s^3): 1.3% short at d = 1.1 s,
/// d^2 capped at 2.5 s^2, where the bound still holds (a NaN left as it is).
#[inline(always)]
fn half_gap_of_alike(dist2: f64, reach: f64, alike: f64) -> f64 {
    let capped = if dist2 > 2.5 * reach {
        2.5 * reach
    } else {
        dist2
    };
    (capped - reach) * (5.0 * reach - capped) * alike
}

/// One value per contact of a batch, by component.
type Lane3 = [[f64; BATCH]; 3];

#[inline(always)]
fn get(a: &Lane3, l: usize) -> Vec3 {
    Vec3::new(a[0][l], a[1][l], a[2][l])
}

#[inline(always)]
fn put(a: &mut Lane3, l: usize, v: Vec3) {
    a[0][l] = v.x;
    a[1][l] = v.y;
    a[2][l] = v.z;
}

/// Set by a test to make the pair stage take its baseline build on a machine with AVX2.
#[cfg(test)]
static BASELINE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

thread_local! {
    /// Set by a test to make the pair and wall stages look at every listed pair and every
    /// particle near a wall, due or not.
    #[cfg(test)]
    pub(crate) static EVERY_ONE_DUE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Whether to take the AVX2 builds (the pair stage's, the per-grain books'): the CPU has it,
/// and a test has not asked for the baseline.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) fn avx2() -> bool {
    #[cfg(test)]
    if BASELINE.load(std::sync::atomic::Ordering::Relaxed) {
        return false;
    }
    std::is_x86_feature_detected!("avx2")
}

thread_local! {
    /// Each thread's batch, kept: zeroing its 26 kB at every pair stage would cost a sparse
    /// scene (the seed has one contact in a hundred listed pairs) more than its contacts do.
    static LANES: std::cell::RefCell<Box<Lanes>> = std::cell::RefCell::new(Box::default());
}

/// A batch's contacts as the stages fill them in.
struct Lanes {
    /// The pair's index in the stage's slice.
    k: [u32; BATCH],
    /// The centre difference x_i - x_j, then the unit normal n.
    n: Lane3,
    /// The squared centre distance, then the distance.
    dist: [f64; BATCH],
    xi: [f64; BATCH],
    /// Predicted relative velocity, and the half-step one.
    v_rel: Lane3,
    dv: Lane3,
    /// The two bodies' predicted spins summed, and their half-step spins summed.
    spins: Lane3,
    half_spins: Lane3,
    /// The overlap rate (the law's prediction after the normal stage) and the overlap gained
    /// over the step just taken.
    xi_dot: [f64; BATCH],
    approach: [f64; BATCH],
    /// Contact-point velocity now, and its displacement over the step just taken.
    v_c: Lane3,
    moved: Lane3,
    total: [f64; BATCH],
    elastic: [f64; BATCH],
    damping: [f64; BATCH],
    /// The contact begins or ends within the step (`begins_or_ends`).
    edge: [bool; BATCH],
    /// The tangential history, gathered and then updated.
    spring: Lane3,
    energy: [f64; BATCH],
    excess: [f64; BATCH],
    tangential: Lane3,
    stored_change: [f64; BATCH],
    sliding: [bool; BATCH],
    /// The contact's force on i and its torque on each.
    force: Lane3,
    torque: Lane3,
    /// Its dissipative work over the half step before, normal and tangential (`book_before`).
    before_normal: [f64; BATCH],
    before_tangential: [f64; BATCH],
    /// Where grains differ: the pair's radii summed, its constants (R*, m*, its species'),
    /// each body's lever arm to the contact point, and the torque on j.
    reach: [f64; BATCH],
    pair: [PairConstants; BATCH],
    arm_i: [f64; BATCH],
    arm_j: [f64; BATCH],
    torque_j: Lane3,
}

impl Default for Lanes {
    fn default() -> Lanes {
        let (z, z3) = ([0.0; BATCH], [[0.0; BATCH]; 3]);
        Lanes {
            k: [0; BATCH],
            n: z3,
            dist: z,
            xi: z,
            v_rel: z3,
            dv: z3,
            spins: z3,
            half_spins: z3,
            xi_dot: z,
            approach: z,
            v_c: z3,
            moved: z3,
            total: z,
            elastic: z,
            damping: z,
            edge: [false; BATCH],
            spring: z3,
            energy: z,
            excess: z,
            tangential: z3,
            stored_change: z,
            sliding: [false; BATCH],
            force: z3,
            torque: z3,
            before_normal: z,
            before_tangential: z,
            reach: z,
            pair: [PairConstants {
                mass: 0.0,
                radius: 0.0,
                youngs: 0.0,
                shear: 0.0,
                rho_h: 0.0,
                dissipative_constant: 0.0,
                damping_ratio: 0.0,
                friction: 0.0,
            }; BATCH],
            arm_i: z,
            arm_j: z,
            torque_j: z3,
        }
    }
}

/// Where the pair stage's contacts go, in pair order (a trait rather than a closure, so the
/// compiler inlines it into the AVX2 build too).
pub(crate) trait Sink {
    /// Contact of the stage's pair k.
    fn contact(&mut self, k: usize, c: ContactForce);
}

impl<N: NormalLaw, T: TangentialLaw> Kernel<N, T> {
    /// The contacts of listed pairs `pairs` (`history` and `live` theirs): `emit.contact(k,
    /// force)` for each pair k in contact, in order; the histories of pairs that came apart
    /// released. The tally is booked in pair order, as a pair-by-pair pass would book it.
    #[allow(clippy::too_many_arguments)]
    pub fn pairs<'g, G: Sizes<'g>>(
        &self,
        sizes: G,
        pairs: &[[u32; 2]],
        history: &mut [History],
        live: &mut [bool],
        due: (&mut [f64], f64),
        s: &Kinematics,
        tally: &mut Tally,
        emit: &mut impl Sink,
    ) {
        LANES.with_borrow_mut(|b| {
            #[cfg(target_arch = "x86_64")]
            if avx2() {
                // SAFETY: the CPU supports AVX2 (checked by `avx2`).
                return unsafe {
                    self.batches_avx2(sizes, b, pairs, history, live, due, s, tally, emit)
                };
            }
            self.batches(sizes, b, pairs, history, live, due, s, tally, emit)
        })
    }

    /// `batches` compiled for AVX2 (without FMA, so the same bits as the baseline build).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[allow(clippy::too_many_arguments)]
    unsafe fn batches_avx2<'g, G: Sizes<'g>>(
        &self,
        sizes: G,
        b: &mut Lanes,
        pairs: &[[u32; 2]],
        history: &mut [History],
        live: &mut [bool],
        due: (&mut [f64], f64),
        s: &Kinematics,
        tally: &mut Tally,
        emit: &mut impl Sink,
    ) {
        self.batches(sizes, b, pairs, history, live, due, s, tally, emit)
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn batches<'g, G: Sizes<'g>>(
        &self,
        sizes: G,
        b: &mut Lanes,
        pairs: &[[u32; 2]],
        history: &mut [History],
        live: &mut [bool],
        due: (&mut [f64], f64),
        s: &Kinematics,
        tally: &mut Tally,
        emit: &mut impl Sink,
    ) {
        let (due, clock) = due;
        debug_assert_eq!(due.len(), pairs.len());
        let reach = 4.0 * self.radius * self.radius;
        // where grains differ, each pair's own radii summed, and squared
        let radii = |[i, j]: [u32; 2]| match sizes.grains() {
            None => (2.0 * self.radius, reach),
            Some(g) => {
                let sum = g.radius[i as usize] + g.radius[j as usize];
                (sum, sum * sum)
            }
        };
        // a pair apart by a gap cannot touch before each of its grains may have moved half of
        // it (`PairList::clock`); a little less, for the rounding
        let alike = 1.0 / (16.0 * (2.0 * self.radius).powi(3));
        let until = |dist2: f64, sum: f64, reach: f64| {
            let half_gap = match sizes.grains() {
                None => half_gap_of_alike(dist2, reach, alike),
                Some(_) => half_gap(dist2, sum, reach),
            };
            clock + half_gap - 1e-9 * sum
        };
        // pairs that came apart, each with the number of contacts found before it
        let mut released = [(0u32, 0u32); BATCH];
        // the due pairs of the block of pairs from `base` not yet looked at, one bit each
        let (mut base, mut mask) = (0, due_mask(due, 0, clock));
        while base < pairs.len() {
            let (mut n, mut nr) = (0, 0);
            // which due pairs touch, in pair order, without a branch per pair (in a dense bed
            // most do, at random); the others are not read (most listed pairs of a sparse
            // scene)
            while n < BATCH && nr < BATCH {
                if mask == 0 {
                    base += MASK_BLOCK;
                    if base >= pairs.len() {
                        break;
                    }
                    mask = due_mask(due, base, clock);
                    continue;
                }
                let k = base + mask.trailing_zeros() as usize;
                mask &= mask - 1;
                let [i, j] = pairs[k];
                let d = s.positions[i as usize] - s.positions[j as usize];
                let dist2 = d.norm_squared();
                let (sum, reach) = radii([i, j]);
                b.k[n] = k as u32;
                put(&mut b.n, n, d);
                b.dist[n] = dist2;
                if sizes.grains().is_some() {
                    b.reach[n] = sum;
                }
                // not `<`: a NaN distance is kept, so the overlap check sees it
                let apart = dist2 >= reach;
                // one in contact gets a time already passed (a branch on `apart` would be
                // mispredicted where contacts are dense)
                due[k] = until(dist2, sum, reach);
                released[nr] = (n as u32, k as u32);
                nr += (T::ENABLED & apart & live[k]) as usize;
                n += !apart as usize;
            }
            self.geometry(sizes, b, n);
            self.gather(sizes, b, n, pairs, s);
            self.kinematics(sizes, b, n);
            self.normal(sizes, b, n);
            if T::ENABLED {
                for l in 0..n {
                    let k = b.k[l] as usize;
                    live[k] = true;
                    let h = &history[k];
                    put(&mut b.spring, l, h.spring);
                    b.energy[l] = h.energy;
                    b.excess[l] = h.excess;
                }
                self.tangential(sizes, b, n);
                for l in 0..n {
                    history[b.k[l] as usize] = History {
                        spring: get(&b.spring, l),
                        energy: b.energy[l],
                        excess: b.excess[l],
                    };
                }
            }
            self.compose(sizes, b, n);
            let mut gone = released[..nr].iter().peekable();
            for l in 0..n {
                while let Some(&(_, k)) = gone.next_if(|g| g.0 as usize == l) {
                    Self::release(&mut history[k as usize], &mut live[k as usize], tally);
                }
                let k = b.k[l] as usize;
                emit.contact(k, self.book(sizes, b, l, pairs[k], tally));
            }
            for &(_, k) in gone {
                Self::release(&mut history[k as usize], &mut live[k as usize], tally);
            }
        }
    }

    /// A listed pair that is apart: the spring's energy is lost when the contact opens.
    #[inline(always)]
    fn release(history: &mut History, live: &mut bool, tally: &mut Tally) {
        if *history != History::default() {
            tally.tangential += history.energy;
            *history = History::default();
        }
        *live = false;
    }

    /// Distance, normal and overlap.
    #[inline(always)]
    fn geometry<'g, G: Sizes<'g>>(&self, sizes: G, b: &mut Lanes, n: usize) {
        let r = self.radius;
        for l in 0..n {
            let dist = b.dist[l].sqrt();
            let normal = get(&b.n, l) / dist;
            put(&mut b.n, l, normal);
            b.dist[l] = dist;
            b.xi[l] = match sizes.grains() {
                None => 2.0 * r - dist,
                Some(_) => b.reach[l] - dist,
            };
        }
    }

    /// The two bodies' velocities and spins, predicted at this evaluation (v(n-1/2) +
    /// F(n-1) dt/2m: damping then sees v(t), not v(t - dt/2)) and at the half step before.
    #[inline(always)]
    fn gather<'g, G: Sizes<'g>>(
        &self,
        sizes: G,
        b: &mut Lanes,
        n: usize,
        pairs: &[[u32; 2]],
        s: &Kinematics,
    ) {
        if let Some(g) = sizes.grains() {
            return gather_of_grains::<T>(g, b, n, pairs, s);
        }
        for l in 0..n {
            let [i, j] = pairs[b.k[l] as usize];
            let (i, j) = (i as usize, j as usize);
            let predict = |i: usize| s.velocities[i] + s.forces[i] * self.kick;
            put(&mut b.v_rel, l, predict(i) - predict(j));
            put(&mut b.dv, l, s.velocities[i] - s.velocities[j]);
            if T::ENABLED {
                let predict_spin = |i: usize| s.spins[i] + s.torques[i] * self.spin;
                put(&mut b.spins, l, predict_spin(i) + predict_spin(j));
                put(&mut b.half_spins, l, s.spins[i] + s.spins[j]);
            }
        }
    }

    /// Overlap rate, the overlap gained over the step just taken (the half-step velocities
    /// moved the bodies), and the contact point's velocity, v_i - v_j - (a_i w_i + a_j w_j) x
    /// n, now (predicted) and over the step just taken.
    #[inline(always)]
    fn kinematics<'g, G: Sizes<'g>>(&self, sizes: G, b: &mut Lanes, n: usize) {
        for l in 0..n {
            let normal = get(&b.n, l);
            let (v_rel, dv) = (get(&b.v_rel, l), get(&b.dv, l));
            b.xi_dot[l] = -v_rel.dot(&normal);
            b.approach[l] = -dv.dot(&normal) * self.dt;
            if T::ENABLED {
                let (v_c, moved) = match sizes.grains() {
                    None => {
                        let arm = 0.5 * b.dist[l];
                        let v_c = v_rel - get(&b.spins, l).cross(&normal) * arm;
                        (
                            v_c,
                            (dv - get(&b.half_spins, l).cross(&normal) * arm) * self.dt,
                        )
                    }
                    // the spins come weighted by each body's arm (`gather_of_grains`)
                    Some(_) => {
                        let v_c = v_rel - get(&b.spins, l).cross(&normal);
                        (v_c, (dv - get(&b.half_spins, l).cross(&normal)) * self.dt)
                    }
                };
                put(&mut b.v_c, l, v_c);
                put(&mut b.moved, l, moved);
            }
        }
    }

    /// Lane l's normal law and dt / m*: the kernel's, or its pair's own where grains differ.
    #[inline(always)]
    fn normal_law<'g, G: Sizes<'g>>(&self, sizes: G, b: &Lanes, l: usize) -> (N, f64) {
        match sizes.grains() {
            // dt / m* = 2 dt / m
            None => (self.normal_pair, 4.0 * self.kick),
            Some(_) => (N::new(&b.pair[l]), self.dt / b.pair[l].mass),
        }
    }

    /// The normal law (`step_normal_force`): its common part for the whole batch, then the
    /// contacts that begin or end within the step one by one.
    #[inline(always)]
    fn normal<'g, G: Sizes<'g>>(&self, sizes: G, b: &mut Lanes, n: usize) {
        let set = |b: &mut Lanes, l: usize, f: NormalForce| {
            b.total[l] = f.total;
            b.elastic[l] = f.elastic;
            b.damping[l] = f.tangential_damping;
        };
        if self.dt <= 0.0 {
            for l in 0..n {
                let (law, _) = self.normal_law(sizes, b, l);
                set(b, l, law.force(b.xi[l], b.xi_dot[l]));
            }
            return;
        }
        for l in 0..n {
            let (law, dt_over_mass) = self.normal_law(sizes, b, l);
            let law = &law;
            let (f, xi_dot) =
                step_normal_law(law, b.xi[l], b.xi_dot[l], b.approach[l], dt_over_mass);
            set(b, l, f);
            b.xi_dot[l] = xi_dot;
            b.edge[l] = begins_or_ends(
                law,
                b.xi[l],
                xi_dot,
                b.approach[l],
                self.dt,
                dt_over_mass,
                &f,
            );
        }
        let mut edges = [0u8; BATCH];
        let mut m = 0;
        for l in 0..n {
            edges[m] = l as u8;
            m += b.edge[l] as usize;
        }
        for &l in &edges[..m] {
            let l = l as usize;
            let (law, dt_over_mass) = self.normal_law(sizes, b, l);
            let law = &law;
            let f = NormalForce {
                total: b.total[l],
                elastic: b.elastic[l],
                tangential_damping: b.damping[l],
            };
            let f = step_normal_edge(
                law,
                b.xi[l],
                b.xi_dot[l],
                b.approach[l],
                self.dt,
                dt_over_mass,
                f,
            );
            set(b, l, f);
        }
    }

    /// The tangential law on the gathered histories.
    #[inline(always)]
    fn tangential<'g, G: Sizes<'g>>(&self, sizes: G, b: &mut Lanes, n: usize) {
        for l in 0..n {
            let law = match sizes.grains() {
                None => self.tangential_pair,
                Some(_) => T::new(&b.pair[l]),
            };
            let mut h = History {
                spring: get(&b.spring, l),
                energy: b.energy[l],
                excess: b.excess[l],
            };
            let normal = NormalForce {
                total: b.total[l],
                elastic: b.elastic[l],
                tangential_damping: b.damping[l],
            };
            let out = super::contact::tangential(
                &law,
                b.xi[l],
                b.approach[l],
                &normal,
                &get(&b.n, l),
                &get(&b.v_c, l),
                &get(&b.moved, l),
                &mut h,
            );
            put(&mut b.spring, l, h.spring);
            b.energy[l] = h.energy;
            b.excess[l] = h.excess;
            put(&mut b.tangential, l, out.force);
            b.stored_change[l] = out.stored_change;
            b.sliding[l] = out.sliding;
        }
    }

    /// Each contact's force on i, its torque, and its work over the half step before.
    #[inline(always)]
    fn compose<'g, G: Sizes<'g>>(&self, sizes: G, b: &mut Lanes, n: usize) {
        for l in 0..n {
            let normal = get(&b.n, l);
            let mut force = normal * b.total[l];
            let dissipative = b.total[l] - b.elastic[l];
            if T::ENABLED {
                let t = get(&b.tangential, l);
                force += t;
                match sizes.grains() {
                    None => put(&mut b.torque, l, normal.cross(&t) * (-(0.5 * b.dist[l]))),
                    Some(_) => {
                        let lever = normal.cross(&t);
                        put(&mut b.torque, l, lever * (-b.arm_i[l]));
                        put(&mut b.torque_j, l, lever * (-b.arm_j[l]));
                    }
                }
                let dr = get(&b.moved, l);
                b.before_normal[l] = 0.5 * dissipative * normal.dot(&dr);
                b.before_tangential[l] = 0.5 * t.dot(&dr);
            } else {
                let dr = get(&b.dv, l) * self.dt;
                b.before_normal[l] = 0.5 * dissipative * normal.dot(&dr);
            }
            put(&mut b.force, l, force);
        }
    }

    /// Contact l's books, in pair order, and its force.
    #[inline(always)]
    fn book<'g, G: Sizes<'g>>(
        &self,
        sizes: G,
        b: &Lanes,
        l: usize,
        [i, j]: [u32; 2],
        tally: &mut Tally,
    ) -> ContactForce {
        tally.max_overlap = tally.max_overlap.max(b.xi[l]);
        tally.contacts += 1;
        let sliding = T::ENABLED && b.sliding[l];
        if T::ENABLED {
            // energy a tangential spring takes in is not dissipated: booked out of the class
            // it would land in
            if sliding {
                tally.sliding -= b.stored_change[l];
            } else {
                tally.tangential -= b.stored_change[l];
            }
            tally.sliding_contacts += sliding as u32;
        }
        if self.book_before {
            tally.before[0] -= b.before_normal[l];
            if T::ENABLED {
                tally.before[if sliding { 2 } else { 1 }] -= b.before_tangential[l];
            }
        }
        ContactForce {
            force: get(&b.force, l),
            torque: if T::ENABLED {
                get(&b.torque, l)
            } else {
                Vec3::zeros()
            },
            torque_j: match (T::ENABLED, sizes.grains()) {
                (true, Some(_)) => get(&b.torque_j, l),
                _ => Vec3::zeros(),
            },
            contact: Dissipative {
                i,
                j,
                n: get(&b.n, l),
                arm: match sizes.grains() {
                    None => 0.5 * b.dist[l],
                    Some(_) => b.arm_i[l],
                },
                normal: b.total[l] - b.elastic[l],
                tangential: if T::ENABLED {
                    get(&b.tangential, l)
                } else {
                    Vec3::zeros()
                },
                sliding,
            },
        }
    }
}

/// `Kernel::gather` where grains differ: each body's own kicks, the pair's constants, and the
/// spins weighted by each body's lever arm (`PerGrain::arms`), as the per-grain law takes them.
#[inline(always)]
fn gather_of_grains<T: TangentialLaw>(
    g: &super::grains::PerGrain,
    b: &mut Lanes,
    n: usize,
    pairs: &[[u32; 2]],
    s: &Kinematics,
) {
    for l in 0..n {
        let [i, j] = pairs[b.k[l] as usize];
        let (i, j) = (i as usize, j as usize);
        let predict = |i: usize| s.velocities[i] + s.forces[i] * (0.5 * g.kick[i]);
        put(&mut b.v_rel, l, predict(i) - predict(j));
        put(&mut b.dv, l, s.velocities[i] - s.velocities[j]);
        b.pair[l] = g.pair(i, j);
        let (ai, aj) = g.arms(i, j, b.dist[l]);
        b.arm_i[l] = ai;
        b.arm_j[l] = aj;
        if T::ENABLED {
            let predict_spin = |i: usize| s.spins[i] + s.torques[i] * (0.5 * g.spin[i]);
            put(&mut b.spins, l, predict_spin(i) * ai + predict_spin(j) * aj);
            put(&mut b.half_spins, l, s.spins[i] * ai + s.spins[j] * aj);
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{Scene, Simulation};

    fn run(keys: &[&str], baseline: bool) -> (String, u32) {
        let (text, energy) = run_for(keys, baseline, 12_000);
        (text, energy.contacts)
    }

    fn run_for(keys: &[&str], baseline: bool, steps: u64) -> (String, crate::energy::EnergySample) {
        super::BASELINE.store(baseline, std::sync::atomic::Ordering::Relaxed);
        let keys: Vec<String> = keys.iter().map(|s| s.to_string()).collect();
        let mut scene = Scene::seed_with(&keys).unwrap();
        scene
            .load_meshes(&mut |path| std::fs::read(path).map_err(|e| e.to_string()))
            .unwrap();
        let mut sim = Simulation::new(&scene).unwrap();
        sim.steps(steps).unwrap_or_else(|e| {
            panic!(
                "{keys:?} (every one due: {}): the run stopped: {e}",
                super::EVERY_ONE_DUE.get()
            )
        });
        super::BASELINE.store(false, std::sync::atomic::Ordering::Relaxed);
        // Debug prints every f64 in its shortest round-trip form: equal text, equal bits
        let text = format!("{:?} {:?}", sim.snapshot(), sim.energy());
        (text, sim.energy())
    }

    // a due time later than the pair could touch misses a contact; one much earlier looks at
    // the pair for nothing (most of a sparse scene's pair stage)
    #[test]
    fn a_pairs_half_gap_is_taken_from_below_and_close() {
        let s: f64 = 0.003;
        let (reach, alike) = (s * s, 1.0 / (16.0 * s.powi(3)));
        for k in 0..=40_000 {
            let d = s * (0.5 + k as f64 * 1e-4);
            let exact = 0.5 * (d - s);
            for (name, got) in [
                ("any", super::half_gap(d * d, s, reach)),
                ("alike", super::half_gap_of_alike(d * d, reach, alike)),
            ] {
                // a pair in contact is due at once; one apart no later than it could touch (the
                // due time's margin, 1e-9 s, covers the rounding)
                if d < s {
                    assert!(got < 0.0, "{name}: d = {d}: in contact, {got}");
                } else {
                    assert!(got <= exact + 1e-12 * s, "{name}: d = {d}: {got} > {exact}");
                }
                if d > s && d <= 1.1 * s {
                    assert!(
                        got >= 0.98 * exact,
                        "{name}: d = {d}: {got} far below {exact}"
                    );
                }
            }
        }
        assert!(super::half_gap_of_alike(f64::NAN, reach, alike).is_nan());
        assert!(super::half_gap(f64::NAN, s, reach).is_nan());
    }

    // the machines CI runs on have AVX2, so the baseline build is otherwise never run
    #[test]
    fn the_baseline_build_of_the_pair_stage_gives_the_avx2_builds_bits() {
        let two_sizes =
            "particles.radius={distribution=\"discrete\",values=[0.0015,0.003],weights=[0.5,0.5]}";
        for (model, sizes) in [
            ("viscoelastic", None),
            ("hertz", None),
            // grains that differ: their batches and their books (`grain_books`) both ways
            ("viscoelastic", Some(two_sizes)),
        ] {
            // the bed's 900 grains dropped at 100 g (at the bed's step): a pile with lasting
            // contacts within the run
            let model_key = format!("contact.model=\"{model}\"");
            let mut keys = vec![
                "particles.count=900",
                "time.gravity=[0.0,0.0,-981.0]",
                "time.dt=6.3539e-7",
                "drive.amplitude=0.00001",
                &model_key,
            ];
            keys.extend(sizes);
            let ((avx2, contacts), (baseline, _)) = (run(&keys, false), run(&keys, true));
            assert!(
                contacts > 100,
                "{model} {sizes:?}: only {contacts} contacts"
            );
            assert!(avx2 == baseline, "{model} {sizes:?}: the two builds differ");
        }
    }

    /// The same run looking at every listed pair and particle near a wall, due or not
    /// (`PairList::due`, `Lists::wall_due`), and looking at the due ones alone.
    fn every_pair_and_due_only(
        keys: &[&str],
        steps: u64,
    ) -> [(String, crate::energy::EnergySample); 2] {
        super::EVERY_ONE_DUE.set(true);
        let every = run_for(keys, false, steps);
        super::EVERY_ONE_DUE.set(false);
        [every, run_for(keys, false, steps)]
    }

    // a pair or a particle near a wall passed over as not due must be one that could not have
    // touched: else a contact is missed (or, looked at twice, counted twice) and the bits move
    #[test]
    fn passing_over_pairs_and_particles_not_due_changes_no_bit() {
        let pile = [
            "particles.count=900",
            "time.gravity=[0.0,0.0,-981.0]",
            "time.dt=6.3539e-7",
            "drive.amplitude=0.00001",
        ];
        let sizes =
            "particles.radius={distribution=\"discrete\",values=[0.0015,0.003],weights=[0.5,0.5]}";
        let two_cavities = [
            "container.cavities=[{ size = [0.06, 0.05, 0.05] }, { size = [0.12, 0.05, 0.05] }]",
            "container.wall_thickness=0.0",
            "particles.count=600",
            "drive.amplitude=0.0271",
        ];
        let mesh = |name: &str| {
            format!(
                "{}/../../fixtures/meshes/{name}",
                env!("CARGO_MANIFEST_DIR")
            )
        };
        let (sphere, post) = (
            format!("container.mesh=\"{}\"", mesh("sphere.stl")),
            format!(
                "container.obstacles=[{{mesh=\"{}\"}}]",
                mesh("obstacle-post.stl")
            ),
        );
        let thrown = "drive.amplitude=0.02";
        let cases: [(&str, Vec<&str>, u64); 7] = [
            // two boxes side by side: each grain meets its own box's walls
            ("two cavities", two_cavities.to_vec(), 60_000),
            // a mesh cavity (its facets listed per grain), and the box's planes with a mesh post
            ("a sphere", vec![&sphere, thrown], 60_000),
            ("a box with a post", vec![&post, thrown], 60_000),
            ("a pile", pile.to_vec(), 12_000),
            (
                "a pile, hertz",
                [&pile[..], &["contact.model=\"hertz\""]].concat(),
                12_000,
            ),
            (
                "a pile of two sizes",
                [&pile[..], &[sizes, "particles.count=1200"]].concat(),
                12_000,
            ),
            // the seed's grains thrown hard at a wall (mostly in flight, apart)
            (
                "the seed",
                vec!["material.friction=0.4", "drive.amplitude=0.0271"],
                60_000,
            ),
        ];
        for (name, keys, steps) in cases {
            let [(every, energy), (due_only, _)] = every_pair_and_due_only(&keys, steps);
            // grains met grains and walls within the run (the dissipation is theirs)
            let met = energy.dissipated_normal > 0.0 && energy.wall_work != 0.0;
            assert!(met, "{name}: no contacts: {energy:?}");
            assert!(
                every == due_only,
                "{name}: passing over pairs moved the bits"
            );
        }
    }
}
