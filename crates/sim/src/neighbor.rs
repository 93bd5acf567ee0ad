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
    /// Positions at the last build, in the box frame at that time.
    pub reference: Vec<Vec3>,
    /// Contact distance plus skin.
    pub cutoff: f64,
    pub skin: f64,
    pub builds: u64,
    /// For each particle, its pairs in pair order (index << 1, | 1 where it is the second of
    /// the pair): lets the parallel path gather forces per particle (see `build_incidence`).
    pub incident_start: Vec<u32>,
    pub incident: Vec<u32>,
    /// Per-cell scratch for the grid.
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
}

impl PairList {
    pub fn new(contact_distance: f64, skin: f64) -> PairList {
        PairList {
            pairs: Vec::new(),
            history: Vec::new(),
            live: Vec::new(),
            reference: Vec::new(),
            cutoff: contact_distance + skin,
            skin,
            builds: 0,
            incident_start: Vec::new(),
            incident: Vec::new(),
            cell_start: Vec::new(),
            cell_items: Vec::new(),
        }
    }

    /// Rebuilds the list from a cell grid over the box (`lo`..`lo + size`), keeping the
    /// history of every pair that stays listed.
    pub fn rebuild(&mut self, positions: &[Vec3], lo: &Vec3, size: &Vec3) {
        let n = positions.len();
        let cell = self.cutoff;
        let dims: [usize; 3] = std::array::from_fn(|k| ((size[k] / cell).floor() as usize).max(1));
        let cell_index = |p: &Vec3| -> usize {
            let c: [usize; 3] = std::array::from_fn(|k| {
                let f = ((p[k] - lo[k]) / size[k] * dims[k] as f64).floor();
                (f.max(0.0) as usize).min(dims[k] - 1)
            });
            (c[2] * dims[1] + c[1]) * dims[0] + c[0]
        };
        // counting sort of particles into cells
        let cells = dims[0] * dims[1] * dims[2];
        self.cell_start.clear();
        self.cell_start.resize(cells + 1, 0);
        let owner: Vec<usize> = positions.iter().map(cell_index).collect();
        for &c in &owner {
            self.cell_start[c + 1] += 1;
        }
        for c in 0..cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_items.clear();
        self.cell_items.resize(n, 0);
        let mut fill = self.cell_start.clone();
        for (i, &c) in owner.iter().enumerate() {
            self.cell_items[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        let cut2 = self.cutoff * self.cutoff;
        let mut pairs: Vec<[u32; 2]> = Vec::with_capacity(self.pairs.len().max(n * 4));
        let mut mine: Vec<u32> = Vec::new();
        for i in 0..n {
            let c = owner[i];
            let cz = c / (dims[0] * dims[1]);
            let cy = (c / dims[0]) % dims[1];
            let cx = c % dims[0];
            mine.clear();
            // the three cells x-1..x+1 of a row are adjacent in the counting sort: one slice
            let (x0, x1) = (cx.saturating_sub(1), (cx + 1).min(dims[0] - 1));
            for z in cz.saturating_sub(1)..=(cz + 1).min(dims[2] - 1) {
                for y in cy.saturating_sub(1)..=(cy + 1).min(dims[1] - 1) {
                    let row = (z * dims[1] + y) * dims[0];
                    let items = &self.cell_items[self.cell_start[row + x0] as usize
                        ..self.cell_start[row + x1 + 1] as usize];
                    for &j in items {
                        if j as usize > i
                            && (positions[j as usize] - positions[i]).norm_squared() < cut2
                        {
                            mine.push(j);
                        }
                    }
                }
            }
            mine.sort_unstable();
            pairs.extend(mine.iter().map(|&j| [i as u32, j]));
        }
        // carry histories over: both lists are sorted
        let mut history = vec![History::default(); pairs.len()];
        let mut old = 0;
        for (k, p) in pairs.iter().enumerate() {
            while old < self.pairs.len() && self.pairs[old] < *p {
                old += 1;
            }
            if old < self.pairs.len() && self.pairs[old] == *p {
                history[k] = self.history[old];
            }
        }
        self.pairs = pairs;
        self.history = history;
        self.mark_live();
        self.reference.clear();
        self.reference.extend_from_slice(positions);
        self.builds += 1;
    }
}

impl PairList {
    /// Sets `live` from the histories (after they were replaced wholesale).
    pub fn mark_live(&mut self) {
        self.live.clear();
        self.live
            .extend(self.history.iter().map(|h| *h != History::default()));
    }

    /// Fills `incident_start` / `incident` from the current pairs for `n` particles.
    pub fn build_incidence(&mut self, n: usize) {
        self.incident_start.clear();
        self.incident_start.resize(n + 1, 0);
        for &[i, j] in &self.pairs {
            self.incident_start[i as usize + 1] += 1;
            self.incident_start[j as usize + 1] += 1;
        }
        for i in 0..n {
            self.incident_start[i + 1] += self.incident_start[i];
        }
        self.incident.clear();
        self.incident.resize(2 * self.pairs.len(), 0);
        let mut fill = self.incident_start.clone();
        for (k, &[i, j]) in self.pairs.iter().enumerate() {
            self.incident[fill[i as usize] as usize] = (k as u32) << 1;
            fill[i as usize] += 1;
            self.incident[fill[j as usize] as usize] = (k as u32) << 1 | 1;
            fill[j as usize] += 1;
        }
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
