//! What a scene's engine will hold in memory, known from the scene alone before anything is
//! allocated: the grains' arrays, the neighbour grid, the pair list at its densest.

use serde::{Deserialize, Serialize};

use crate::neighbor::grid_dims;
use crate::scene::Scene;
use crate::Vec3;

/// Bytes per grain of the engine's own arrays: seven vectors of state and force (positions,
/// velocities, spins, forces, torques and the next step's two), the list's reference
/// positions, the grid's sorted copies and indices, region and touch marks.
pub const BYTES_PER_GRAIN: f64 = 7.0 * 24.0 + 24.0 + 3.0 * 8.0 + 8.0 + 4.0 * 4.0 + 4.0 * 3.0;
/// Bytes per listed pair: the pair, its history and live flag, the rebuild's copies of both, the
/// pair as found and the time it is next due.
pub const BYTES_PER_PAIR: f64 = 8.0 + 40.0 + 1.0 + 8.0 + 40.0 + 8.0 + 8.0;
/// Pairs per grain when every grain is in a dense lump: equal spheres that do not overlap have
/// at most 12-13 others within 2.1 radii (the contact distance plus the default skin), each
/// pair listed once.
pub const PAIRS_PER_GRAIN_DENSE: f64 = 6.5;
/// Bytes per cell of the pair grid (its start index) and of the insertion grid (a list).
const BYTES_PER_CELL: f64 = 4.0;
const BYTES_PER_INSERTION_CELL: f64 = 24.0;

/// The engine's memory by part, bytes (f64: a scene may ask for more than a u64 holds).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Footprint {
    /// The grains' state and force arrays.
    pub grains: f64,
    /// The neighbour grid's cells (and, while the grains are placed, the insertion grid's).
    pub grid: f64,
    /// The pair list at its densest (every grain in a lump): a bound, not a mean.
    pub pairs: f64,
    /// Wall meshes' triangles and their grid.
    pub walls: f64,
}

impl Footprint {
    /// The memory a run of `scene` holds at most, from its counts and sizes alone.
    pub fn of(scene: &Scene) -> Footprint {
        let n = scene.particles.count as f64;
        let r = scene.particles.radius;
        let size = Vec3::from(scene.container.size);
        let cutoff = 2.0 * r + scene.contact.skin * r;
        let cells = |d: [usize; 3]| d.iter().map(|&x| x as f64).product::<f64>();
        let pair_cells = cells(grid_dims(&size, cutoff, scene.particles.count));
        let insertion_cells =
            crate::insert::grid_cells(scene.container.size, r, scene.particles.count);
        let triangles = scene
            .container
            .geometry
            .as_ref()
            .map_or(0, |g| g.sources.iter().map(|s| s.triangles).sum::<usize>())
            as f64;
        Footprint {
            grains: n * BYTES_PER_GRAIN,
            grid: pair_cells * BYTES_PER_CELL
                + insertion_cells * BYTES_PER_INSERTION_CELL
                + n * 8.0,
            pairs: n * PAIRS_PER_GRAIN_DENSE * BYTES_PER_PAIR,
            walls: triangles * 400.0
                + if triangles > 0.0 {
                    8.0 * (1 << 18) as f64
                } else {
                    0.0
                },
        }
    }

    pub fn total(&self) -> f64 {
        self.grains + self.grid + self.pairs + self.walls
    }
}
