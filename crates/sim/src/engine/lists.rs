//! The neighbour stage: the pair list and the list of particles near a wall, and when to
//! rebuild them.

use super::state::Particles;
use super::PARALLEL_PARTICLES;
use crate::neighbor::PairList;
use crate::walls::Walls;
use crate::Vec3;

pub(crate) struct Lists {
    pub pairs: PairList,
    /// Particles within a radius plus a skin of a wall when the lists were built: the wall
    /// stage's work list, ascending.
    pub near_wall: Vec<u32>,
    /// Container origin when the lists were built.
    pub box_reference: Vec3,
    /// Upper bound of any particle's displacement since the list was built (sum of top speeds x dt).
    pub displacement_bound: f64,
}

impl Lists {
    pub fn new(contact_distance: f64, skin: f64) -> Lists {
        Lists {
            pairs: PairList::new(contact_distance, skin),
            near_wall: Vec::new(),
            box_reference: Vec3::zeros(),
            displacement_bound: 0.0,
        }
    }

    /// Rebuilds the lists once some particle, or the container, may have moved half the skin
    /// since they were built: a speed bound (|v| <= sqrt(3) max |v_k|, `top_component` over the
    /// step `dt` just taken) says when to measure, the measurement decides. Particles then never
    /// move more than a skin relative to the container. Returns whether it measured.
    pub fn update<W: Walls>(
        &mut self,
        p: &Particles,
        walls: &W,
        centre: Vec3,
        top_component: f64,
        dt: f64,
    ) -> bool {
        self.displacement_bound += 3f64.sqrt() * top_component * dt;
        let half_skin = 0.5 * self.pairs.skin;
        if (centre - self.box_reference).norm() > half_skin {
            self.rebuild(p, walls, centre);
            true
        } else if self.displacement_bound > half_skin {
            let moved = p
                .positions
                .iter()
                .zip(&self.pairs.reference)
                .map(|(x, r)| (x - r).norm_squared())
                .fold(0.0, f64::max)
                .sqrt();
            if moved > half_skin || self.pairs.reference.len() != p.len() {
                self.rebuild(p, walls, centre);
            } else {
                self.displacement_bound = moved;
            }
            true
        } else {
            false
        }
    }

    /// Rebuilds both lists with the container's origin at `centre`.
    pub fn rebuild<W: Walls>(&mut self, p: &Particles, walls: &W, centre: Vec3) {
        let (lo, hi) = walls.bounds();
        self.pairs.rebuild(&p.positions, &(centre + lo), &(hi - lo));
        if p.len() >= PARALLEL_PARTICLES {
            self.pairs.build_incidence(p.len());
        }
        self.box_reference = centre;
        self.displacement_bound = 0.0;
        self.find_near_wall(p.radius, walls);
    }

    /// The particles within a radius plus a skin of a wall at the last build.
    pub fn find_near_wall<W: Walls>(&mut self, radius: f64, walls: &W) {
        let reach = radius + self.pairs.skin;
        let centre = self.box_reference;
        self.near_wall.clear();
        for (i, x) in self.pairs.reference.iter().enumerate() {
            if walls.near(&(x - centre), reach) {
                self.near_wall.push(i as u32);
            }
        }
    }
}
