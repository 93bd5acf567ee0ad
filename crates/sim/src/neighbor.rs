//! Neighbour search: a cell grid builds a Verlet list with a skin, rebuilt only when some
//! particle has moved half the skin; contact histories ride along with their pairs.

use crate::contact::History;
use crate::Vec3;

#[derive(Clone, Debug)]
pub struct PairList {
    /// Candidate pairs (i < j), sorted.
    pub pairs: Vec<[u32; 2]>,
    /// Tangential history of each pair (zero while not touching).
    pub history: Vec<History>,
    /// Per pair: false when its history is the default, so a pair that is apart need not
    /// load it (most listed pairs are apart; see `PairList::mark_live`).
    pub live: Vec<bool>,
    /// Per pair, the reading of `clock` before which it cannot touch (it was that far apart
    /// when last looked at): the pair stage passes it over unread until then.
    pub due: Vec<f64>,
    /// Bound on how far any particle has moved since the list was built (`Lists::update`).
    pub clock: f64,
    /// Positions at the last build, in the box frame at that time.
    pub reference: Vec<Vec3>,
    /// Contact distance plus skin.
    pub cutoff: f64,
    pub skin: f64,
    pub builds: u64,
    /// Per-cell scratch for the grid.
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    /// Buffers a rebuild reuses (none of them outlives it in meaning).
    scratch: Scratch,
}

/// Candidates a scan of the pair search tests at once.
const LANES: usize = 4;

/// What `PairList::rebuild` works in, kept so that a rebuild allocates nothing once warm.
#[derive(Clone, Debug, Default)]
struct Scratch {
    /// Cell of each particle.
    owner: Vec<usize>,
    /// Next free slot per cell, then per particle.
    fill: Vec<u32>,
    /// Positions in cell order (`cell_items` order), by component, padded.
    sx: Vec<f64>,
    sy: Vec<f64>,
    sz: Vec<f64>,
    /// Pairs as found (either index first), in cell order; only a prefix is in use.
    found: Vec<[u32; 2]>,
    /// Where each particle's pairs start in the list, then the next free slot.
    per_start: Vec<u32>,
    /// The next list and its histories, swapped with the current ones.
    pairs: Vec<[u32; 2]>,
    history: Vec<History>,
}

impl PairList {
    pub fn new(contact_distance: f64, skin: f64) -> PairList {
        PairList {
            pairs: Vec::new(),
            history: Vec::new(),
            live: Vec::new(),
            due: Vec::new(),
            clock: 0.0,
            reference: Vec::new(),
            cutoff: contact_distance + skin,
            skin,
            builds: 0,
            cell_start: Vec::new(),
            cell_items: Vec::new(),
            scratch: Scratch::default(),
        }
    }

    /// Rebuilds the list from a cell grid over the box (`lo`..`lo + size`), keeping the
    /// history of every pair that stays listed.
    ///
    /// The list is every pair of particles in neighbouring cells closer than the cutoff, (i, j)
    /// with i < j, sorted. Each pair of neighbouring cells is visited once (a half stencil: the
    /// rest of the cell itself, then the 13 cells after it) over the positions copied into
    /// cell order, by blocks of candidates (`Candidates::scan`); the pairs found are put in
    /// order by a counting sort on i; every buffer is kept for the next rebuild.
    pub fn rebuild(&mut self, positions: &[Vec3], lo: &Vec3, size: &Vec3) {
        let n = positions.len();
        let dims = grid_dims(size, self.cutoff, n);
        // the cell is (floor(f).max(0) as usize).min(dims - 1) of the fraction f of the way
        // across; a float-to-int `as` truncates (the floor, for f >= 0) and saturates (0 below
        // zero and for NaN), so the cast alone gives the same cell without a call to floor
        let cell_index = |p: &Vec3| -> usize {
            let c: [usize; 3] = std::array::from_fn(|k| {
                let f = (p[k] - lo[k]) / size[k] * dims[k] as f64;
                (f as usize).min(dims[k] - 1)
            });
            (c[2] * dims[1] + c[1]) * dims[0] + c[0]
        };
        // counting sort of particles into cells (within a cell, in index order)
        let cells = dims[0] * dims[1] * dims[2];
        let s = &mut self.scratch;
        self.cell_start.clear();
        self.cell_start.resize(cells + 1, 0);
        s.owner.clear();
        s.owner.extend(positions.iter().map(cell_index));
        for &c in &s.owner {
            self.cell_start[c + 1] += 1;
        }
        prefix_sum(&mut self.cell_start);
        self.cell_items.clear();
        self.cell_items.resize(n, 0);
        s.fill.clear();
        s.fill.extend_from_slice(&self.cell_start[..cells]);
        for (i, &c) in s.owner.iter().enumerate() {
            self.cell_items[s.fill[c] as usize] = i as u32;
            s.fill[c] += 1;
        }
        // positions in cell order, by component, and spare slots at the end so that the scans
        // below can always read a whole block
        for v in [&mut s.sx, &mut s.sy, &mut s.sz] {
            v.clear();
            v.resize(n + LANES, f64::NAN);
        }
        for (k, &i) in self.cell_items.iter().enumerate() {
            let p = &positions[i as usize];
            (s.sx[k], s.sy[k], s.sz[k]) = (p[0], p[1], p[2]);
        }
        self.cell_items.extend_from_slice(&[0; LANES]);
        // pairs of neighbouring cells, each once; found pairs are in no order
        let cut2 = self.cutoff * self.cutoff;
        let (start, items) = (&self.cell_start, &self.cell_items);
        let (sx, sy, sz) = (&s.sx, &s.sy, &s.sz);
        let block = Candidates {
            x: sx,
            y: sy,
            z: sz,
            items,
            cut2,
        };
        let found = &mut s.found;
        let mut count = 0;
        let mut ranges = [(0usize, 0usize); 4];
        for z in 0..dims[2] {
            for y in 0..dims[1] {
                let row = (z * dims[1] + y) * dims[0];
                for x in 0..dims[0] {
                    let c = row + x;
                    let (c0, c1) = (start[c] as usize, start[c + 1] as usize);
                    if c0 == c1 {
                        continue;
                    }
                    let (x0, x1) = (x.saturating_sub(1), (x + 1).min(dims[0] - 1));
                    // the rest of this cell and the next in the row are one slice
                    let own_end = start[row + x1 + 1] as usize;
                    // rows x-1..x+1 at (y+1, z) and at (y-1..y+1, z+1)
                    let mut nr = 0;
                    let mut others = 0;
                    let mut add = |r: usize| {
                        let (a, b) = (start[r + x0] as usize, start[r + x1 + 1] as usize);
                        if a < b {
                            ranges[nr] = (a, b);
                            nr += 1;
                            others += b - a;
                        }
                    };
                    if y + 1 < dims[1] {
                        add(row + dims[0]);
                    }
                    if z + 1 < dims[2] {
                        for yy in y.saturating_sub(1)..=(y + 1).min(dims[1] - 1) {
                            add(((z + 1) * dims[1] + yy) * dims[0]);
                        }
                    }
                    let room = count + (c1 - c0) * (own_end - c0 + others);
                    if found.len() < room {
                        found.resize(room, [0, 0]);
                    }
                    for ka in c0..c1 {
                        let (p, a) = ([sx[ka], sy[ka], sz[ka]], items[ka]);
                        let mut scan = |from, to| block.scan(&p, a, from, to, found, &mut count);
                        scan(ka + 1, own_end);
                        for &(r0, r1) in &ranges[..nr] {
                            scan(r0, r1);
                        }
                    }
                }
            }
        }

        // counting sort on i; each i's partners are then in the order found, which a pass of
        // insertion sort puts right (they are few)
        s.per_start.clear();
        s.per_start.resize(n + 1, 0);
        for &[a, b] in &found[..count] {
            s.per_start[a.min(b) as usize + 1] += 1;
        }
        prefix_sum(&mut s.per_start);
        let pairs = &mut s.pairs;
        pairs.clear();
        pairs.resize(count, [0, 0]);
        for &[a, b] in &found[..count] {
            let (i, j) = (a.min(b), a.max(b));
            let slot = &mut s.per_start[i as usize];
            pairs[*slot as usize] = [i, j];
            *slot += 1;
        }
        let key = |p: &[u32; 2]| (p[0] as u64) << 32 | p[1] as u64;
        for k in 1..pairs.len() {
            let v = pairs[k];
            if key(&pairs[k - 1]) > key(&v) {
                let mut m = k;
                while m > 0 && key(&pairs[m - 1]) > key(&v) {
                    pairs[m] = pairs[m - 1];
                    m -= 1;
                }
                pairs[m] = v;
            }
        }

        // carry histories over: both lists are sorted; `live` as `mark_live` would set it
        let history = &mut s.history;
        history.clear();
        self.live.clear();
        let mut old = 0;
        let old_pairs = &self.pairs;
        for p in pairs.iter() {
            let k = key(p);
            while old < old_pairs.len() && key(&old_pairs[old]) < k {
                old += 1;
            }
            if old < old_pairs.len() && key(&old_pairs[old]) == k {
                let h = self.history[old];
                history.push(h);
                self.live.push(h != History::default());
            } else {
                history.push(History::default());
                self.live.push(false);
            }
        }
        std::mem::swap(&mut self.pairs, pairs);
        std::mem::swap(&mut self.history, history);
        self.reference.clear();
        self.reference.extend_from_slice(positions);
        self.builds += 1;
        self.restart_clock();
    }
}

impl PairList {
    /// Every pair due at the next evaluation, the clock at zero (after the pairs changed).
    pub fn restart_clock(&mut self) {
        self.clock = 0.0;
        self.due.clear();
        self.due.resize(self.pairs.len(), 0.0);
    }

    /// Sets `live` from the histories (after they were replaced wholesale).
    pub fn mark_live(&mut self) {
        self.live.clear();
        self.live
            .extend(self.history.iter().map(|h| *h != History::default()));
    }
}

/// The particles in cell order, as the pair search reads them.
struct Candidates<'a> {
    /// Positions by component, `LANES` slots longer than the particles.
    x: &'a [f64],
    y: &'a [f64],
    z: &'a [f64],
    /// Particle index, as long.
    items: &'a [u32],
    cut2: f64,
}

impl Candidates<'_> {
    /// Tests candidates `from..to` against particle `a` at `p` and appends the pairs closer
    /// than the cutoff to `found` at `count`. A block of `LANES` candidates at a time, those past
    /// `to` masked: the distances of a block vectorise, and a scan of up to `LANES` candidates
    /// (most are) has no branch that depends on each.
    #[inline(always)]
    fn scan(
        &self,
        p: &[f64; 3],
        a: u32,
        from: usize,
        to: usize,
        found: &mut [[u32; 2]],
        count: &mut usize,
    ) {
        let mut k = from;
        while k < to {
            let block = |v: &[f64]| -> [f64; LANES] { v[k..k + LANES].try_into().unwrap() };
            let (x, y, z) = (block(self.x), block(self.y), block(self.z));
            let mut mask = 0u32;
            for l in 0..LANES {
                // as `(q - p).norm_squared()` sums it
                let (dx, dy, dz) = (x[l] - p[0], y[l] - p[1], z[l] - p[2]);
                mask |= ((dx * dx + dy * dy + dz * dz < self.cut2) as u32) << l;
            }
            mask &= (1u32 << (to - k).min(LANES)) - 1;
            while mask != 0 {
                let l = mask.trailing_zeros() as usize;
                found[*count] = [a, self.items[k + l]];
                *count += 1;
                mask &= mask - 1;
            }
            k += LANES;
        }
    }
}

/// Most cells a grid of `n` particles gets: a sparse gas of small grains in a large box is
/// listed on coarser cells rather than allocating cells for empty space.
pub fn max_cells(n: usize) -> usize {
    (8 * n).max(1 << 15)
}

/// Cells per axis over `size`: at least `cutoff` wide (a pair closer than the cutoff is then
/// in neighbouring cells), and wider where that many cells would exceed `max_cells(n)`. A
/// scene whose grid fits keeps the cutoff-wide grid and its bits.
pub fn grid_dims(size: &Vec3, cutoff: f64, n: usize) -> [usize; 3] {
    let per_axis = |cell: f64| -> [usize; 3] {
        // a float-to-int `as` saturates: NaN and negative sizes give one cell
        std::array::from_fn(|k| ((size[k] / cell).floor() as usize).max(1))
    };
    let cells = |d: &[usize; 3]| d.iter().fold(1usize, |a, &b| a.saturating_mul(b));
    let mut dims = per_axis(cutoff);
    if cells(&dims) <= max_cells(n) {
        return dims;
    }
    let mut cell = cutoff * (cells(&dims) as f64 / max_cells(n) as f64).cbrt();
    while cells(&dims) > max_cells(n) {
        dims = per_axis(cell);
        cell *= 1.05;
    }
    dims
}

/// Running sum in place (counts at `c + 1` become the start of `c`), kept in a register
/// rather than read back from the element just written.
fn prefix_sum(v: &mut [u32]) {
    let mut sum = 0;
    for x in v {
        sum += *x;
        *x = sum;
    }
}

/// All pairs closer than `distance`, by brute force: the reference for the list.
pub fn brute_force_pairs(positions: &[Vec3], distance: f64) -> Vec<[u32; 2]> {
    let mut out = Vec::new();
    for i in 0..positions.len() {
        for j in i + 1..positions.len() {
            if (positions[i] - positions[j]).norm() < distance {
                out.push([i as u32, j as u32]);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use gdamp_scene::random::Rng;

    /// What `rebuild` lists, written the plain way (every pair in neighbouring cells closer than
    /// the cutoff, histories carried by pair, `live` by `mark_live`): what the list must equal.
    fn rebuild_reference(
        old: &PairList,
        positions: &[Vec3],
        lo: &Vec3,
        size: &Vec3,
    ) -> (Vec<[u32; 2]>, Vec<History>, Vec<bool>) {
        let n = positions.len();
        let cell = old.cutoff;
        let dims: [usize; 3] = std::array::from_fn(|k| ((size[k] / cell).floor() as usize).max(1));
        let cell_of = |p: &Vec3| -> [usize; 3] {
            std::array::from_fn(|k| {
                let f = ((p[k] - lo[k]) / size[k] * dims[k] as f64).floor();
                (f.max(0.0) as usize).min(dims[k] - 1)
            })
        };
        let owner: Vec<[usize; 3]> = positions.iter().map(cell_of).collect();
        let cut2 = old.cutoff * old.cutoff;
        let mut pairs = Vec::new();
        for i in 0..n {
            let mut mine = Vec::new();
            for j in i + 1..n {
                if (0..3).all(|k| owner[i][k].abs_diff(owner[j][k]) <= 1)
                    && (positions[j] - positions[i]).norm_squared() < cut2
                {
                    mine.push(j as u32);
                }
            }
            pairs.extend(mine.iter().map(|&j| [i as u32, j]));
        }
        let history: Vec<History> = pairs
            .iter()
            .map(|p| match old.pairs.binary_search(p) {
                Ok(k) => old.history[k],
                Err(_) => History::default(),
            })
            .collect();
        let live = history.iter().map(|h| *h != History::default()).collect();
        (pairs, history, live)
    }

    fn bits(h: &History) -> [u64; 5] {
        [
            h.spring[0].to_bits(),
            h.spring[1].to_bits(),
            h.spring[2].to_bits(),
            h.energy.to_bits(),
            h.excess.to_bits(),
        ]
    }

    /// Gives some listed pairs a history, as contacts would, including one that equals the
    /// default only by value (-0.0) and a default one flagged live.
    fn touch(list: &mut PairList, rng: &mut Rng) {
        for k in 0..list.pairs.len() {
            let u = rng.uniform();
            if u < 0.3 {
                list.history[k] = History {
                    spring: Vec3::new(rng.uniform() - 0.5, 1e-9, 0.0),
                    energy: rng.uniform(),
                    excess: -rng.uniform(),
                };
                list.live[k] = true;
            } else if u < 0.35 {
                list.history[k] = History {
                    spring: Vec3::new(-0.0, 0.0, -0.0),
                    ..History::default()
                };
            } else if u < 0.4 {
                list.live[k] = true;
            }
        }
    }

    /// Rebuilds `list` and checks it against the reference and, where asked, brute force.
    fn check(list: &mut PairList, positions: &[Vec3], lo: &Vec3, size: &Vec3, brute: bool) {
        let (pairs, history, live) = rebuild_reference(list, positions, lo, size);
        let builds = list.builds;
        list.rebuild(positions, lo, size);
        assert_eq!(list.pairs, pairs);
        assert_eq!(
            list.history.iter().map(bits).collect::<Vec<_>>(),
            history.iter().map(bits).collect::<Vec<_>>()
        );
        assert_eq!(list.live, live);
        let vbits = |x: &[Vec3]| -> Vec<[u64; 3]> {
            x.iter()
                .map(|p| [p[0].to_bits(), p[1].to_bits(), p[2].to_bits()])
                .collect()
        };
        assert!(
            vbits(&list.reference) == vbits(positions),
            "reference positions differ"
        );
        assert_eq!(list.builds, builds + 1);
        if brute {
            assert_eq!(list.pairs, brute_force_pairs(positions, list.cutoff));
        }
    }

    /// Random particles (`n` of them) in a box of `size` at `lo`, `outside` of its size beyond
    /// each face, then moved a little at a time over several rebuilds with histories set in
    /// between.
    fn random_runs(n: usize, size: Vec3, outside: f64, seed: u64) {
        let r = 0.002;
        let mut rng = Rng::new(seed);
        let lo = Vec3::new(-0.01, 0.003, -0.5 * size[2]);
        let mut x: Vec<Vec3> = (0..n)
            .map(|_| {
                Vec3::from_fn(|k, _| {
                    lo[k] + size[k] * ((1.0 + 2.0 * outside) * rng.uniform() - outside)
                })
            })
            .collect();
        let mut list = PairList::new(2.0 * r, 0.1 * r);
        for round in 0..6 {
            check(&mut list, &x, &lo, &size, true);
            touch(&mut list, &mut rng);
            for p in &mut x {
                *p += Vec3::from_fn(|_, _| (rng.uniform() - 0.5) * 0.2 * r);
            }
            if round == 3 {
                // a new order of the particles: every pair's indices change
                x.reverse();
            }
        }
    }

    #[test]
    fn list_is_every_close_pair_at_every_density() {
        let cube = |s: f64| Vec3::new(s, s, s);
        // the seed's box: a gas, the seed's count, a dense pile, an overfull box
        for (n, seed) in [(0, 1), (1, 2), (40, 3), (507, 4), (2000, 5), (6000, 6)] {
            random_runs(n, cube(0.05), 0.0, seed);
        }
        // particles beyond the faces (clamped into the outer cells), some far beyond
        random_runs(600, cube(0.05), 0.05, 7);
        random_runs(300, cube(0.05), 1.5, 14);
        // boxes of one, two and three cells along an axis, and a flat wide one
        random_runs(300, Vec3::new(0.004, 0.05, 0.05), 0.0, 8);
        random_runs(300, Vec3::new(0.05, 0.0085, 0.05), 0.0, 9);
        random_runs(300, Vec3::new(0.05, 0.05, 0.0127), 0.0, 10);
        random_runs(2000, Vec3::new(0.2, 0.15, 0.012), 0.0, 11);
        // everything in one small corner of a large box
        let mut rng = Rng::new(12);
        let x: Vec<Vec3> = (0..800)
            .map(|_| Vec3::from_fn(|_, _| 0.02 * rng.uniform()))
            .collect();
        let mut list = PairList::new(0.004, 0.0002);
        check(&mut list, &x, &Vec3::zeros(), &cube(0.3), true);
        // a NaN position (the engine stops on one, but the list must not care) and infinities
        let mut x = x;
        x[5] = Vec3::new(f64::NAN, 0.01, 0.01);
        x[6] = Vec3::new(f64::INFINITY, 0.01, -f64::INFINITY);
        check(&mut list, &x, &Vec3::zeros(), &cube(0.3), true);
    }

    #[test]
    fn particles_on_cell_boundaries_are_listed_as_before() {
        // a lattice on the cell faces (spacing one cell width, which is at least the cutoff)
        // and points a hair either side of them
        let (r, size) = (0.002, Vec3::new(0.05, 0.046, 0.0504));
        let mut list = PairList::new(2.0 * r, 0.1 * r);
        let dims: Vec<usize> = (0..3)
            .map(|k| (size[k] / list.cutoff).floor() as usize)
            .collect();
        let lo = Vec3::new(-0.025, -0.023, 0.0);
        let mut x = Vec::new();
        for iz in 0..=dims[2] {
            for iy in 0..=dims[1] {
                for ix in 0..=dims[0] {
                    let at = Vec3::new(ix as f64, iy as f64, iz as f64);
                    let p = lo
                        + at.component_mul(&size).component_div(&Vec3::new(
                            dims[0] as f64,
                            dims[1] as f64,
                            dims[2] as f64,
                        ));
                    x.push(p);
                    if (ix + iy + iz) % 3 == 0 {
                        x.push(p + Vec3::repeat(1e-12));
                        x.push(p - Vec3::new(1e-12, 0.0, 2e-12));
                    }
                }
            }
        }
        let mut rng = Rng::new(13);
        for _ in 0..3 {
            check(&mut list, &x, &lo, &size, false);
            touch(&mut list, &mut rng);
        }
        // and against brute force once the lattice is shaken off the exact cutoff distance
        for p in &mut x {
            *p += Vec3::from_fn(|_, _| (rng.uniform() - 0.5) * 1e-5);
        }
        check(&mut list, &x, &lo, &size, true);
    }

    #[test]
    fn histories_follow_their_pairs() {
        let r = 0.002;
        let mut list = PairList::new(2.0 * r, 0.1 * r);
        let size = Vec3::repeat(0.05);
        let lo = Vec3::repeat(-0.025);
        // three in a row touching, one far away
        let mut x = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.01, 0.01, 0.01),
            Vec3::new(2.0 * r, 0.0, 0.0),
            Vec3::new(4.0 * r, 0.0, 0.0),
        ];
        list.rebuild(&x, &lo, &size);
        assert_eq!(list.pairs, vec![[0, 2], [2, 3]]);
        let h = History {
            spring: Vec3::new(1e-6, 0.0, 0.0),
            energy: 2e-9,
            excess: -0.5,
        };
        list.history[1] = h;
        // particle 1 moves next to 0: a new pair before the carried one
        x[1] = Vec3::new(0.0, 2.0 * r, 0.0);
        list.rebuild(&x, &lo, &size);
        assert_eq!(list.pairs, vec![[0, 1], [0, 2], [2, 3]]);
        assert_eq!(
            list.history,
            vec![History::default(), History::default(), h]
        );
        assert_eq!(list.live, vec![false, false, true]);
        // 3 leaves: its history goes with its pair
        x[3] = Vec3::new(0.02, -0.02, 0.0);
        list.rebuild(&x, &lo, &size);
        assert_eq!(list.pairs, vec![[0, 1], [0, 2]]);
        assert_eq!(list.history, vec![History::default(); 2]);
        assert_eq!(list.live, vec![false, false]);
        assert_eq!(list.builds, 3);
    }
}
