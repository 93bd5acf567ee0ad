//! The neighbour stage: the pair list and the list of particles near a wall, and when to
//! rebuild them.

use super::grains::PerGrain;
use super::state::Particles;
use crate::neighbor::PairList;
use crate::walls::Walls;
use crate::Vec3;

pub(crate) struct Lists {
    pub pairs: PairList,
    /// Particles within a radius plus half a skin of a wall when the lists were built: the
    /// wall stage's work list, ascending.
    pub near_wall: Vec<u32>,
    /// What the walls listed for each of them: `listed[starts[k]..starts[k + 1]]` for the k-th.
    pub listed: Vec<u32>,
    pub listed_starts: Vec<u32>,
    /// Per particle of `near_wall`, the reading of `wall_clock` before which it cannot reach
    /// a wall (it was that far from them when last looked at): the wall stage passes it over.
    pub wall_due: Vec<f64>,
    /// Bound on how far any particle has moved relative to the container since the list of
    /// those near a wall was made.
    pub wall_clock: f64,
    /// The reading of `wall_clock` by which a particle near a wall may reach walls that were
    /// not listed for it (infinite where the walls list none: every wall is looked at).
    pub wall_cap: f64,
    /// The container's centre at the last evaluation (the container's own displacement).
    pub last_centre: Vec3,
    /// Container origin when the lists were built.
    pub box_reference: Vec3,
    /// Upper bound of any particle's displacement against the container since the list was
    /// built (or, after a measurement, since then by the measured displacement).
    pub displacement_bound: f64,
    /// The largest coordinate of the walls' bounds in the container frame: with the container's
    /// centre, how large a grain's coordinates are (the drift's rounding, `update`).
    pub extent: f64,
}

impl Lists {
    pub fn new(contact_distance: f64, skin: f64) -> Lists {
        Lists {
            pairs: PairList::new(contact_distance, skin),
            near_wall: Vec::new(),
            listed: Vec::new(),
            listed_starts: vec![0],
            wall_due: Vec::new(),
            wall_clock: 0.0,
            wall_cap: f64::INFINITY,
            last_centre: Vec3::zeros(),
            box_reference: Vec3::zeros(),
            displacement_bound: 0.0,
            extent: 0.0,
        }
    }

    /// Rebuilds the lists once some particle may have moved half the skin relative to the
    /// container since they were built: pairs then changed distance by at most a skin, and
    /// particle-wall gaps by at most half of one. The velocities' range over the step `dt`
    /// just taken (`p.velocity_range`) bounds each particle's displacement against the
    /// container's (from its centres) and says when to measure; the measurement decides.
    /// Returns whether it measured.
    pub fn update<W: Walls>(&mut self, p: &Particles, walls: &W, centre: Vec3, dt: f64) -> bool {
        let velocities = &p.velocity_range;
        // the pairs' clock bounds a grain's own displacement (a pair's distance does not see
        // the container's), the drift's rounding at the grains' coordinates included
        let rounding = 4.0 * f64::EPSILON * (self.extent + centre.amax());
        self.pairs.clock += velocities.farthest(dt, &Vec3::zeros()) + rounding;
        // and the walls' clock, like the lists' bound, the displacement against the container
        let relative = velocities.farthest(dt, &(centre - self.last_centre)) + rounding;
        self.wall_clock += relative;
        self.displacement_bound += relative;
        self.last_centre = centre;
        let half_skin = 0.5 * self.pairs.skin;
        if self.displacement_bound <= half_skin {
            return false;
        }
        let shift = centre - self.box_reference;
        let moved = p
            .positions
            .iter()
            .zip(&self.pairs.reference)
            .map(|(x, r)| (x - r - shift).norm_squared())
            .fold(0.0, f64::max)
            .sqrt();
        if !moved.is_finite() {
            // a grain left the numbers (the health check stops the run and names it): a grid
            // of every grain in one cell would ask for a list of n^2 candidates
            return true;
        }
        if moved > half_skin || self.pairs.reference.len() != p.len() {
            self.rebuild(p, walls, centre);
        } else {
            self.displacement_bound = moved;
        }
        true
    }

    /// Rebuilds both lists with the container's origin at `centre`.
    pub fn rebuild<W: Walls>(&mut self, p: &Particles, walls: &W, centre: Vec3) {
        let (lo, hi) = walls.bounds();
        self.extent = lo.amax().max(hi.amax());
        self.last_centre = centre;
        self.pairs.rebuild(&p.positions, &(centre + lo), &(hi - lo));
        if let Some(g) = p.grains.as_deref() {
            self.keep_pairs_within_their_reach(p, g);
        }
        if walls.regions() > 1 {
            self.keep_pairs_within_regions(p);
        }
        if walls.has_sheets() {
            self.drop_pairs_across_sheets(p, walls, centre);
        }
        self.box_reference = centre;
        self.displacement_bound = 0.0;
        self.find_near_wall(p, walls);
    }

    /// Where grains differ the list's cutoff is that of two of the largest: keep the pairs
    /// within their own radii and the skin, as identical grains' are kept. No other pair can
    /// touch before the next build (`update`), and a pair in contact is within it, so the
    /// dropped ones hold no history and the contacts, in pair order, are the same.
    fn keep_pairs_within_their_reach(&mut self, p: &Particles, g: &PerGrain) {
        let skin = self.pairs.skin;
        self.keep_pairs(|i, j| {
            let reach = g.radius[i] + g.radius[j] + skin;
            (p.positions[i] - p.positions[j]).norm_squared() < reach * reach
        });
    }

    /// Grains of different regions never meet, however thin the wall between them: drop their
    /// pairs (they never touched, so they hold no history).
    fn keep_pairs_within_regions(&mut self, p: &Particles) {
        self.keep_pairs(|i, j| p.region[i] == p.region[j]);
    }

    /// Grains on opposite sides of a sheet never meet through it: drop their pairs (the sheet
    /// keeps them on their sides until the next build).
    fn drop_pairs_across_sheets<W: Walls>(&mut self, p: &Particles, walls: &W, centre: Vec3) {
        self.keep_pairs(|i, j| {
            let (a, b) = (p.positions[i] - centre, p.positions[j] - centre);
            !walls.separates(p.region[i], &a, &b)
        });
    }

    /// Keeps the listed pairs (i, j) for which `keep` holds, with their histories.
    fn keep_pairs(&mut self, keep: impl Fn(usize, usize) -> bool) {
        let list = &mut self.pairs;
        let mut kept = 0;
        for k in 0..list.pairs.len() {
            let [i, j] = list.pairs[k];
            if keep(i as usize, j as usize) {
                list.pairs[kept] = list.pairs[k];
                list.history[kept] = list.history[k];
                list.live[kept] = list.live[k];
                kept += 1;
            }
        }
        list.pairs.truncate(kept);
        list.history.truncate(kept);
        list.live.truncate(kept);
        list.restart_clock();
    }

    /// The particles within a radius plus half a skin of a wall at the last build: no other
    /// can reach a wall before the next (see `update`).
    pub fn find_near_wall<W: Walls>(&mut self, p: &Particles, walls: &W) {
        let reach = p.radius + 0.5 * self.pairs.skin;
        let centre = self.box_reference;
        self.near_wall.clear();
        self.listed.clear();
        self.listed_starts.clear();
        self.listed_starts.push(0);
        // the walls' clock counts from the build, as the listing's margin does
        self.wall_clock = 0.0;
        self.wall_cap = match walls.lists_features() {
            true => 0.5 * self.pairs.skin,
            false => f64::INFINITY,
        };
        for (i, x) in self.pairs.reference.iter().enumerate() {
            let before = self.listed.len();
            if walls.near_listing(p.region[i], &(x - centre), reach, &mut self.listed) {
                self.near_wall.push(i as u32);
                self.listed_starts.push(self.listed.len() as u32);
            } else {
                self.listed.truncate(before);
            }
        }
        self.wall_due.clear();
        self.wall_due.resize(self.near_wall.len(), 0.0);
    }
}
