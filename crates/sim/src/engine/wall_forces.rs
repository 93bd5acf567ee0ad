//! The wall stage: each particle near a wall against the walls it overlaps, and the tangential
//! histories of particle-wall contacts, kept by (particle, wall id); serially or, for large
//! scenes, in runs of near particles on the thread pool, their sums then replayed in order.

use super::contact::{ContactForce, Dissipative, Kernel, Tally, WallMotion};
use super::sizes::Sizes;
use super::state::{Accumulation, Kinematics};
use crate::contact::{History, NormalLaw, TangentialLaw};
use crate::walls::{Touch, Walls};
use crate::Vec3;

/// Live particle-wall contacts of the last evaluation, sorted by (particle, contact key).
#[derive(Clone, Debug, Default)]
pub(crate) struct WallContacts {
    pub ids: Vec<(u32, u32)>,
    pub history: Vec<History>,
    /// The serial stage's lists of this evaluation.
    next: RunLists,
}

impl WallContacts {
    /// From (particle, key) ids and their histories, in any order.
    pub fn from_entries(mut entries: Vec<((u32, u32), History)>) -> WallContacts {
        entries.sort_by_key(|e| e.0);
        let (ids, history) = entries.into_iter().unzip();
        WallContacts {
            ids,
            history,
            ..WallContacts::default()
        }
    }
}

/// This evaluation's wall forces and contacts, per wall id.
pub(crate) struct WallOutcome<'a> {
    pub per_wall: &'a mut [Vec3],
    /// Contacts per wall id.
    pub per_wall_contacts: &'a mut [u32],
}

/// The particles near walls that one scan looks at, and what it reads and writes of them.
struct Scan<'a> {
    /// Near particles (ascending), their due times and their listed walls' starts (one more
    /// than the particles: `starts[k]..starts[k + 1]` in `listed`).
    near: &'a [u32],
    due: &'a mut [f64],
    starts: &'a [u32],
    /// The last evaluation's contacts of the particles this scan owns, and this one's.
    old_ids: &'a [(u32, u32)],
    old_history: &'a [History],
    next_ids: &'a mut Vec<(u32, u32)>,
    next_history: &'a mut Vec<History>,
    touches: &'a mut Vec<Touch>,
}

/// Where a scan books what it finds.
trait WallSink {
    /// The tally a contact's law books into.
    fn tally(&mut self) -> &mut Tally;
    /// The energy of a spring released (its contact opened): dissipated.
    fn release(&mut self, energy: f64);
    /// A contact of particle `iu` with `touch`'s wall.
    fn contact(&mut self, iu: usize, touch: &Touch, c: &ContactForce, torque: bool);
}

/// The serial stage's sink: straight into the evaluation's accumulators and books.
struct Direct<'a, 'b, 'c> {
    acc: &'a mut Accumulation<'b>,
    out: &'a mut WallOutcome<'c>,
    active: &'a mut Vec<Dissipative>,
    tally: &'a mut Tally,
}

impl WallSink for Direct<'_, '_, '_> {
    #[inline(always)]
    fn tally(&mut self) -> &mut Tally {
        self.tally
    }

    #[inline(always)]
    fn release(&mut self, energy: f64) {
        self.tally.tangential += energy;
    }

    #[inline(always)]
    fn contact(&mut self, iu: usize, t: &Touch, c: &ContactForce, torque: bool) {
        if torque {
            self.acc.torques[iu] += c.torque;
        }
        self.acc.mark(iu);
        self.acc.forces[iu] += c.force;
        self.out.per_wall[t.wall as usize] += c.force;
        self.out.per_wall_contacts[t.wall as usize] += 1;
        self.active.push(c.contact);
    }
}

/// A scan's lists: its near particles' contacts of this evaluation, and a scratch.
#[derive(Clone, Debug, Default)]
struct RunLists {
    next_ids: Vec<(u32, u32)>,
    next_history: Vec<History>,
    touches: Vec<Touch>,
}

impl RunLists {
    /// A scan of `near` (their due times and listed walls' `starts`) whose particles held the
    /// contacts `old_ids` (`old_history` theirs), writing this evaluation's into these lists.
    fn scan<'a>(
        &'a mut self,
        near: &'a [u32],
        due: &'a mut [f64],
        starts: &'a [u32],
        old_ids: &'a [(u32, u32)],
        old_history: &'a [History],
    ) -> Scan<'a> {
        self.next_ids.clear();
        self.next_history.clear();
        Scan {
            near,
            due,
            starts,
            old_ids,
            old_history,
            next_ids: &mut self.next_ids,
            next_history: &mut self.next_history,
            touches: &mut self.touches,
        }
    }
}

/// A run's own record of what the serial stage would have summed into shared books (the tally's
/// energies, the walls' forces), kept in order so that the sums can be replayed exactly as the
/// serial stage forms them (the accumulators of the run's own particles are added to directly).
#[derive(Default)]
struct RunBooks {
    records: Vec<Dissipative>,
    /// Each event's increments of the tally's energies, in order: tangential, sliding, and the
    /// half step before's three classes (`Tally::before`).
    energies: Vec<[f64; 5]>,
    /// Each contact's wall and force, in order.
    walls: Vec<(u32, Vec3)>,
    /// The particles that touched a wall, each once, in order.
    touched: Vec<u32>,
    /// The contacts' counts and largest overlap, and one contact's energies (`energies`).
    scratch: Tally,
}

/// A run's sink: its own particles' accumulators (from particle `lo`), the rest into its `RunBooks`.
struct Logged<'a> {
    lo: usize,
    forces: &'a mut [Vec3],
    torques: &'a mut [Vec3],
    run: &'a mut RunBooks,
}

impl WallSink for Logged<'_> {
    #[inline(always)]
    fn tally(&mut self) -> &mut Tally {
        &mut self.run.scratch
    }

    #[inline(always)]
    fn release(&mut self, energy: f64) {
        self.run.energies.push([energy, 0.0, 0.0, 0.0, 0.0]);
    }

    #[inline(always)]
    fn contact(&mut self, iu: usize, t: &Touch, c: &ContactForce, torque: bool) {
        let run = &mut *self.run;
        if torque {
            self.torques[iu - self.lo] += c.torque;
        }
        self.forces[iu - self.lo] += c.force;
        if run.touched.last() != Some(&(iu as u32)) {
            run.touched.push(iu as u32);
        }
        run.walls.push((t.wall, c.force));
        // the law booked each energy at most once, as 0 - x (or 0 + x), from zero: adding that
        // to the shared sum is what the serial stage's `sum -= x` does, to the bit (the sums
        // start at +0 and never become -0, so adding an untouched +0 changes nothing)
        let s = &mut run.scratch;
        run.energies.push([
            s.tangential,
            s.sliding,
            s.before[0],
            s.before[1],
            s.before[2],
        ]);
        (s.tangential, s.sliding, s.before) = (0.0, 0.0, [0.0; 3]);
        run.records.push(c.contact);
    }
}

#[cfg(test)]
thread_local! {
    /// Set by a test to make large scenes take the serial wall stage (on its own thread).
    pub(crate) static SERIAL_WALLS: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs of near particles the parallel stage's pool shares: enough for two threads to even out
/// runs of unequal cost, few enough that each run's fixed costs stay small.
const RUNS: usize = 32;

/// The parallel wall stage's scratch, kept from step to step.
#[derive(Default)]
pub(crate) struct WallRuns {
    runs: Vec<(RunLists, RunBooks)>,
}

impl WallRuns {
    /// The last parallel evaluation's contact records, run by run: in the serial stage's order.
    pub fn records(&self) -> impl Iterator<Item = &[Dissipative]> {
        self.runs.iter().map(|(_, books)| &books.records[..])
    }
}

/// Adds the force of every wall contact of the particles in `near` (ascending) to `acc`, its
/// record to `active`, and its force to `out.per_wall`; releases the histories of contacts
/// that opened. With `runs` (large scenes), on the pool (`in_runs`), the records kept there.
#[allow(clippy::too_many_arguments)]
pub(crate) fn wall_forces<'g, N: NormalLaw, T: TangentialLaw, W: Walls, G: Sizes<'g>>(
    kernel: &Kernel<N, T>,
    sizes: G,
    walls: &W,
    near: &[u32],
    due: (&mut [f64], f64, f64),
    listed: (&[u32], &[u32]),
    motion: &WallMotion,
    s: &Kinematics,
    acc: &mut Accumulation,
    store: &mut WallContacts,
    runs: Option<&mut WallRuns>,
    active: &mut Vec<Dissipative>,
    tally: &mut Tally,
    out: &mut WallOutcome,
) {
    out.per_wall.fill(Vec3::zeros());
    out.per_wall_contacts.fill(0);
    let (due, clock, cap) = due;
    let (listed, starts) = listed;
    let ctx = Context {
        kernel,
        sizes,
        walls,
        bounds: (clock, cap),
        listed,
        motion,
        s,
    };
    if let Some(runs) = runs {
        return in_runs(&ctx, near, due, starts, acc, store, runs, tally, out);
    }
    let WallContacts { ids, history, next } = store;
    let scan = next.scan(near, due, starts, ids, history);
    let mut sink = Direct {
        acc,
        out,
        active,
        tally,
    };
    ctx.scan(scan, &mut sink);
    std::mem::swap(ids, &mut next.next_ids);
    std::mem::swap(history, &mut next.next_history);
}

/// What every scan of one evaluation shares.
struct Context<'a, N: NormalLaw, T: TangentialLaw, W, G> {
    kernel: &'a Kernel<N, T>,
    sizes: G,
    walls: &'a W,
    /// The evaluation's clock and the lists' cap (`Lists::wall_due`).
    bounds: (f64, f64),
    listed: &'a [u32],
    motion: &'a WallMotion,
    s: &'a Kinematics<'a>,
}

/// `wall_forces` for large scenes: the near particles in runs on the pool, each adding to its
/// own particles' accumulators and keeping its records, histories and its share of the shared
/// sums; then the sums replayed run by run, in order, so that the results are the serial
/// stage's to the bit, whatever the thread count.
#[allow(clippy::too_many_arguments)]
fn in_runs<'g, N: NormalLaw, T: TangentialLaw, W: Walls, G: Sizes<'g>>(
    ctx: &Context<N, T, W, G>,
    near: &[u32],
    due: &mut [f64],
    starts: &[u32],
    acc: &mut Accumulation,
    store: &mut WallContacts,
    scratch: &mut WallRuns,
    tally: &mut Tally,
    out: &mut WallOutcome,
) {
    use rayon::prelude::*;
    let n = acc.forces.len();
    let per_run = near.len().div_ceil(RUNS).max(1);
    // one run at least: it releases every old contact when no particle is near a wall
    let count = near.len().div_ceil(per_run).max(1);
    scratch.runs.resize_with(count, Default::default);
    // run r owns the particles from its first near one to the next run's (the first from 0, the
    // last to the end), and so every old contact of those
    let first = |r: usize| match r {
        0 => 0,
        r if r >= count => n,
        r => near[r * per_run] as usize,
    };
    struct Work<'a> {
        lo: usize,
        scan: Scan<'a>,
        forces: &'a mut [Vec3],
        torques: &'a mut [Vec3],
        books: &'a mut RunBooks,
    }
    let mut work = Vec::with_capacity(count);
    let (mut near_left, mut due_left) = (near, &mut due[..]);
    let (mut ids, mut history) = (&store.ids[..], &store.history[..]);
    let (mut forces, mut torques) = (&mut acc.forces[..], &mut acc.torques[..]);
    for (r, (lists, books)) in scratch.runs.iter_mut().enumerate() {
        let (lo, hi) = (first(r), first(r + 1));
        let (mine, rest) = near_left.split_at(per_run.min(near_left.len()));
        near_left = rest;
        let (d, rest) = std::mem::take(&mut due_left).split_at_mut(mine.len());
        due_left = rest;
        let old = ids.partition_point(|id| (id.0 as usize) < hi);
        let (old_ids, rest) = ids.split_at(old);
        ids = rest;
        let (old_history, rest) = history.split_at(old);
        history = rest;
        let (f, rest) = std::mem::take(&mut forces).split_at_mut(hi - lo);
        forces = rest;
        let (t, rest) = std::mem::take(&mut torques).split_at_mut(hi - lo);
        torques = rest;
        let scan = lists.scan(mine, d, &starts[r * per_run..], old_ids, old_history);
        work.push(Work {
            lo,
            scan,
            forces: f,
            torques: t,
            books,
        });
    }
    work.into_par_iter().for_each(|w| {
        let books = w.books;
        books.records.clear();
        books.energies.clear();
        books.walls.clear();
        books.touched.clear();
        books.scratch = Tally {
            max_overlap: f64::NEG_INFINITY,
            ..Tally::default()
        };
        let mut sink = Logged {
            lo: w.lo,
            forces: w.forces,
            torques: w.torques,
            run: books,
        };
        ctx.scan(w.scan, &mut sink);
    });
    // the shared sums in the serial stage's order
    store.ids.clear();
    store.history.clear();
    for (lists, books) in &scratch.runs {
        for e in &books.energies {
            tally.tangential += e[0];
            tally.sliding += e[1];
            for (sum, x) in tally.before.iter_mut().zip(&e[2..]) {
                *sum += x;
            }
        }
        tally.sliding_contacts += books.scratch.sliding_contacts;
        tally.max_overlap = tally.max_overlap.max(books.scratch.max_overlap);
        for &(wall, force) in &books.walls {
            out.per_wall[wall as usize] += force;
            out.per_wall_contacts[wall as usize] += 1;
        }
        if acc.tracks() {
            for &i in &books.touched {
                acc.mark(i as usize);
            }
        }
        store.ids.extend_from_slice(&lists.next_ids);
        store.history.extend_from_slice(&lists.next_history);
    }
}

impl<'g, N: NormalLaw, T: TangentialLaw, W: Walls, G: Sizes<'g>> Context<'_, N, T, W, G> {
    /// The wall stage over `scan`'s particles, booking into `sink`: each due particle against
    /// the walls listed for it, its contacts' histories carried over from the last
    /// evaluation's, and the springs of the contacts that opened released.
    #[inline(always)]
    fn scan<S: WallSink>(&self, scan: Scan, sink: &mut S) {
        let Context {
            kernel,
            sizes,
            walls,
            bounds: (clock, cap),
            listed,
            motion,
            s,
        } = *self;
        let Scan {
            near,
            due,
            starts,
            old_ids: ids,
            old_history: history,
            next_ids,
            next_history,
            touches,
        } = scan;
        let mut old = 0;
        // the spring's energy is lost when a contact opens
        let release = |old: &mut usize, sink: &mut S| {
            sink.release(history[*old].energy);
            *old += 1;
        };
        let carries = T::ENABLED && walls.carries_history();
        let (mut taken, mut found): (Vec<bool>, Vec<Option<usize>>) = (Vec::new(), Vec::new());
        debug_assert_eq!(due.len(), near.len());
        #[cfg(test)]
        let clock = match super::pair_batch::EVERY_ONE_DUE.get() {
            true => f64::INFINITY,
            false => clock,
        };
        for (k, &i) in near.iter().enumerate() {
            // a particle that cannot have reached a wall since it was last looked at is passed
            // over (`Lists::wall_due`): it holds no wall contact (one that touches is due at once)
            if clock < due[k] {
                continue;
            }
            while old < ids.len() && ids[old].0 < i {
                release(&mut old, sink);
            }
            let iu = i as usize;
            let rel = s.positions[iu] - motion.centre;
            touches.clear();
            let mine = &listed[starts[k] as usize..starts[k + 1] as usize];
            let radius = sizes.grains().map_or(kernel.radius, |g| g.radius[iu]);
            let clear = walls.within_listed(s.region[iu], &rel, radius, mine, |t| touches.push(t));
            // it cannot touch a wall before it moves from where it is to a radius of the nearest
            // one (nor one not listed before the cap; a NaN left as it is), a little less for the
            // rounding; one touching gets a time already passed
            let until = clock + (clear - radius);
            let until = if until > cap { cap } else { until };
            due[k] = until - 1e-9 * radius;
            if carries {
                // a particle's old contacts are ids[lo..hi]; a new contact takes its own history,
                // else that of an old one it has slid over from (a neighbouring feature)
                let lo = old;
                while old < ids.len() && ids[old].0 == i {
                    old += 1;
                }
                let hi = old;
                taken.clear();
                taken.resize(hi - lo, false);
                found.clear();
                found.extend(touches.iter().map(|t| {
                    let k = (lo..hi).find(|&k| ids[k].1 == t.key)?;
                    taken[k - lo] = true;
                    Some(k)
                }));
                for (n, t) in touches.iter().enumerate() {
                    if found[n].is_none() {
                        found[n] =
                            (lo..hi).find(|&k| !taken[k - lo] && walls.adjacent(ids[k].1, t.key));
                        if let Some(k) = found[n] {
                            taken[k - lo] = true;
                        }
                    }
                }
                for k in lo..hi {
                    if !taken[k - lo] {
                        sink.release(history[k].energy);
                    }
                }
                for (n, t) in touches.iter().enumerate() {
                    let mut h = found[n].map(|k| history[k]).unwrap_or_default();
                    let c = kernel.wall(sizes, iu, t, motion, s, Some(&mut h), sink.tally());
                    next_ids.push((i, t.key));
                    next_history.push(h);
                    sink.contact(iu, t, &c, true);
                }
                continue;
            }
            for t in touches.iter() {
                let mut h = History::default();
                if T::ENABLED {
                    while old < ids.len() && ids[old].0 == i && ids[old].1 < t.key {
                        release(&mut old, sink);
                    }
                    if old < ids.len() && ids[old] == (i, t.key) {
                        h = history[old];
                        old += 1;
                    }
                }
                let c = kernel.wall(
                    sizes,
                    iu,
                    t,
                    motion,
                    s,
                    T::ENABLED.then_some(&mut h),
                    sink.tally(),
                );
                if T::ENABLED {
                    next_ids.push((i, t.key));
                    next_history.push(h);
                }
                sink.contact(iu, t, &c, T::ENABLED);
            }
            while old < ids.len() && ids[old].0 == i {
                release(&mut old, sink);
            }
        }
        while old < ids.len() {
            release(&mut old, sink);
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::engine::State;
    use crate::{Scene, Simulation};

    /// The run's end state and books to the bit (Debug prints every f64 in its shortest
    /// round-trip form), `steps` from `state` or from the scene's own start, with the parallel
    /// or the serial wall stage; and its wall contacts.
    fn run(scene: &Scene, state: Option<&State>, steps: u64, serial: bool) -> (String, u32) {
        super::SERIAL_WALLS.set(serial);
        let mut sim = match state {
            Some(s) => Simulation::with_state(scene, s.clone()).unwrap(),
            None => Simulation::new(scene).unwrap(),
        };
        sim.steps(steps).unwrap();
        super::SERIAL_WALLS.set(false);
        let e = sim.energy();
        (format!("{:?} {e:?}", sim.snapshot()), e.wall_contacts)
    }

    fn scene(keys: &[&str]) -> Scene {
        let keys: Vec<String> = keys.iter().map(|s| s.to_string()).collect();
        let mut scene = Scene::seed_with(&keys).unwrap();
        scene
            .load_meshes(&mut |path| std::fs::read(path).map_err(|e| e.to_string()))
            .unwrap();
        scene
    }

    // the parallel stage replays the serial stage's sums in its order: any difference in the
    // energies' or the walls' sums, a contact's history lost at a run's edge or a record out of
    // order moves a bit
    #[test]
    fn the_parallel_wall_stage_gives_the_serial_stages_bits() {
        let (pressed, sim) = crate::engine::pressed::pressed_bed();
        let state = State {
            positions: sim.positions().to_vec(),
            velocities: sim.velocities(),
            angular_velocities: sim.angular_velocities(),
        };
        // the bed on its floor (gravity: every accumulator starts at the weight); the same
        // bed without gravity in a box shaken hard (the touched grains listed: the sparse
        // kick); 9000 grains falling in a sphere of facets (histories carried from facet to
        // facet)
        let shaken = scene(&[
            "particles.count=9000",
            "container.size=[0.1,0.1,0.06]",
            "drive.amplitude=0.03",
            "time.dt=6.3539e-7",
        ]);
        let sphere = format!(
            "container.mesh=\"{}/../../fixtures/meshes/sphere.stl\"",
            env!("CARGO_MANIFEST_DIR")
        );
        let falling = scene(&[
            "particles.count=9000",
            &sphere,
            "container.scale=2.0",
            "time.gravity=[0.0,0.0,-20000.0]",
            "time.dt=6.3539e-7",
            "drive.amplitude=0.0",
            "contact.reference_velocity=0.80425",
        ]);
        let cases = [
            ("a pressed bed", &pressed, Some(&state), 400),
            ("a shaken bed", &shaken, Some(&state), 400),
            ("a sphere", &falling, None, 2500),
        ];
        for (name, scene, state, steps) in cases {
            let (parallel, contacts) = run(scene, state, steps, false);
            let (serial, _) = run(scene, state, steps, true);
            assert!(contacts > 100, "{name}: only {contacts} wall contacts");
            assert!(parallel == serial, "{name}: the two stages differ");
        }
    }
}
