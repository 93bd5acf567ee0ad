//! Shared by the timing examples (`#[path]`-included; not an example itself): a settled state
//! cached in a file (positions, velocities, spins, little-endian f64).

use gdamp_sim::engine::State;
use gdamp_sim::Vec3;

#[allow(dead_code)]
pub fn write(file: &str, s: &State) {
    let mut out = Vec::new();
    for v in s
        .positions
        .iter()
        .chain(&s.velocities)
        .chain(&s.angular_velocities)
    {
        for k in 0..3 {
            out.extend_from_slice(&v[k].to_le_bytes());
        }
    }
    std::fs::write(file, out).unwrap();
}

#[allow(dead_code)]
pub fn read(file: &str, n: usize) -> Option<State> {
    let b = std::fs::read(file).ok()?;
    if b.len() != 3 * 3 * 8 * n {
        return None;
    }
    let f: Vec<f64> = b
        .chunks(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    let v = |k: usize| -> Vec<Vec3> {
        (0..n)
            .map(|i| {
                Vec3::new(
                    f[3 * (k * n + i)],
                    f[3 * (k * n + i) + 1],
                    f[3 * (k * n + i) + 2],
                )
            })
            .collect()
    };
    Some(State {
        positions: v(0),
        velocities: v(1),
        angular_velocities: v(2),
    })
}

/// A formed run's state for timed runs that start with the container at its origin: the
/// grains carried with it.
#[allow(dead_code)]
pub fn formed(sim: &gdamp_sim::Simulation, scene: &gdamp_sim::Scene) -> State {
    let mut origin = Vec3::zeros();
    origin[scene.drive.axis.index()] = sim.wall_sample().position;
    State {
        positions: sim.positions().iter().map(|x| x - origin).collect(),
        velocities: sim.velocities(),
        angular_velocities: sim.angular_velocities(),
    }
}
