//! A test scene for the parallel path: a large bed whose grains press on each other.

use crate::{Scene, Simulation};

/// 9000 grains in half a 0.1 x 0.1 x 0.06 m box's volume, placed on a lattice and pressed under
/// 2000 g for 1500 steps in a box that does not move (so its state restarts where it is):
/// more contacts than grains, every accumulator starting at the grain's weight (the dense
/// path), and large enough for the parallel path.
pub(crate) fn pressed_bed() -> (Scene, Simulation) {
    let keys = [
        "particles.count=9000",
        "container.size=[0.1,0.1,0.06]",
        "time.gravity=[0.0,0.0,-20000.0]",
        "time.dt=6.3539e-7",
        "drive.amplitude=0.0",
        "contact.reference_velocity=0.80425",
    ];
    let scene = Scene::seed_with(&keys.map(String::from)).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    sim.steps(1500).unwrap();
    (scene, sim)
}
