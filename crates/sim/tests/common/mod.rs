//! What the tests of a carried container (a spring, a structure) share.

use gdamp_sim::engine::State;
use gdamp_sim::{Scene, Simulation, Vec3};

/// One grain resting at the container's centre, out of reach of every wall while the container
/// swings less than the gap (23 mm each side in the seed box): the container alone.
pub fn empty(s: &Scene) -> Simulation {
    let centre = Vec3::from(s.initial_centre());
    Simulation::with_state(
        s,
        State {
            positions: vec![centre],
            ..State::default()
        },
    )
    .unwrap()
}
