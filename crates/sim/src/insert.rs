//! Random insertion at rest without overlap, deterministic from the scene's seed.

use crate::error::SceneError;
use crate::lattice::{lattice, neighbours};
use crate::scene::Scene;
use crate::walls::{SceneWalls, Walls};
use crate::Vec3;

pub use gdamp_scene::random::Rng;

/// Random sequential insertion stalls near this solid fraction (the RSA jamming limit is 0.384):
/// beyond it, or where it stalls, grains go on a jittered lattice.
pub const MAX_INSERTION_FRACTION: f64 = 0.36;
pub use gdamp_scene::scene::MAX_FILL_FRACTION;

/// Places `particles.count` spheres uniformly in the container, none touching: in each
/// cavity its share, cavity by cavity (the order the engine expects), from one random stream.
pub fn random_positions(scene: &Scene) -> Result<Vec<Vec3>, SceneError> {
    let mut rng = Rng::new(scene.seed);
    if let Some(g) = scene.grains() {
        return crate::insert_sizes::place_grains(scene, &g.radii, &mut rng);
    }
    if scene.has_meshes() {
        return in_walls(scene, &mut rng);
    }
    let layout = scene.cavity_layout();
    let mut all = Vec::with_capacity(scene.particles.count);
    for cavity in &layout {
        let placed = in_box(scene, cavity.size, cavity.count, &mut rng, |_| true, 0.0).map_err(
            |e| match e {
                SceneError::Insertion(why) if layout.len() > 1 => {
                    SceneError::Insertion(format!("cavity {}: {why}", cavity.index))
                }
                e => e,
            },
        )?;
        if layout.len() == 1 {
            all = placed;
        } else {
            all.extend(placed.iter().map(|p| p + Vec3::from(cavity.centre)));
        }
    }
    Ok(all)
}

/// The scene's grains in a container with meshes: uniform in its bounding box, kept where a
/// grain is inside and clear of every wall.
fn in_walls(scene: &Scene, rng: &mut Rng) -> Result<Vec<Vec3>, SceneError> {
    let walls = SceneWalls::of(scene)?;
    let r = scene.particles.radius;
    let (lo, hi) = walls.bounds();
    let layout = scene.cavity_layout();
    let volume = layout[0].mesh.as_ref().map_or(0.0, |m| m.volume);
    let n = scene.particles.count;
    let fraction = n as f64 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r / volume;
    if volume <= 0.0 || volume.is_nan() || fraction > MAX_FILL_FRACTION {
        return Err(SceneError::Insertion(format!(
            "{n} particles of radius {r} m fill {:.1}% of the cavity's free volume ({:.1} mm^3); gdamp places \
             fills up to {:.0}%: scale the mesh up (container.scale) or reduce particles.count",
            100.0 * fraction,
            volume * 1e9,
            100.0 * MAX_FILL_FRACTION
        )));
    }
    let span = hi - lo;
    let centre = (lo + hi) * 0.5;
    let mut placed = in_box(
        scene,
        [span[0], span[1], span[2]],
        n,
        rng,
        |p| {
            let x = p + centre;
            walls.contains(0, &x) && !walls.near(0, &x, r)
        },
        fraction,
    )?;
    for p in &mut placed {
        *p += centre;
    }
    Ok(placed)
}

/// `n` spheres in a box of `size` centred on the origin, where `fits` (box-relative) holds.
fn in_box(
    scene: &Scene,
    size: [f64; 3],
    n: usize,
    rng: &mut Rng,
    fits: impl Fn(&Vec3) -> bool,
    meshed_fraction: f64,
) -> Result<Vec<Vec3>, SceneError> {
    let r = scene.particles.radius;
    let box_volume: f64 = size.iter().product();
    let mut fraction = n as f64 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r / box_volume;
    if meshed_fraction > 0.0 {
        fraction = meshed_fraction;
    }
    if fraction > MAX_FILL_FRACTION {
        return Err(SceneError::Insertion(format!(
            "{n} particles of radius {r} m fill {:.1}% of the {}x{}x{} m box; gdamp places fills up to {:.0}% \
             (random close packing is 64%, and walls lower it): enlarge container.size or reduce particles.count",
            100.0 * fraction,
            size[0],
            size[1],
            size[2],
            100.0 * MAX_FILL_FRACTION
        )));
    }
    // a grid of cells at least one diameter wide: overlaps can only be with the 27 cells
    // around; wider cells where small grains in a large box would make too many
    let (cell, dims) = insertion_grid(size, r, n);
    let cell_of = |p: &Vec3| -> [usize; 3] {
        let mut c = [0; 3];
        for k in 0..3 {
            c[k] = (((p[k] + 0.5 * size[k]) / cell) as usize).min(dims[k] - 1);
        }
        c
    };
    let random = if fraction <= MAX_INSERTION_FRACTION {
        random_sequential(size, r, n, rng, &fits, &cell_of, &dims)
    } else {
        Err(0)
    };
    let mut placed = match random {
        Ok(placed) => placed,
        // denser than random placement reaches: a jittered lattice
        Err(_) => lattice(size, r, n, rng, &fits).map_err(|most| {
            SceneError::Insertion(format!(
                "{n} particles of radius {r} m do not fit: the densest lattice gdamp places holds {most} \
                 (solid fraction {:.1}% asked): enlarge the container or reduce particles.count",
                100.0 * fraction
            ))
        })?,
    };
    // cell order: particles near in space are near in memory, which the force loops' caches need
    let [a, b, c] = slab_axes(&dims, n);
    let key = |p: &Vec3| {
        let cell = cell_of(p);
        (cell[a] * dims[b] + cell[b]) * dims[c] + cell[c]
    };
    placed.sort_by_key(key);
    Ok(placed)
}

/// The axes of insertion's cell order, slowest first: z, y, x; in a scene too large for the
/// caches (`PARALLEL_PARTICLES` grains), the axis with the most cells slowest and the one with
/// the fewest fastest, so that a grain's neighbours are never more than a slab across the
/// container away from it in memory (a wide flat layer in z order put them a whole layer of
/// grains away).
fn slab_axes(dims: &[usize], n: usize) -> [usize; 3] {
    let mut axes = [2, 1, 0];
    if n >= crate::engine::PARALLEL_PARTICLES {
        axes.sort_by_key(|&k| std::cmp::Reverse(dims[k]));
    }
    axes
}

/// The insertion grid's cell width and cells per axis: one diameter, or wider where small
/// grains in a large box would make more cells than `neighbor::max_cells`.
fn insertion_grid(size: [f64; 3], r: f64, n: usize) -> (f64, Vec<usize>) {
    let dims_of = |cell: f64| -> Vec<usize> {
        size.iter()
            .map(|s| ((s / cell).ceil() as usize).max(1))
            .collect()
    };
    let cells = |d: &[usize]| d.iter().fold(1usize, |a, &b| a.saturating_mul(b));
    let mut cell = 2.0 * r;
    while cells(&dims_of(cell)) > crate::neighbor::max_cells(n) {
        cell *= 1.25;
    }
    (cell, dims_of(cell))
}

/// Cells of the grid that places `n` grains of radius `r` in a box of `size`.
pub fn grid_cells(size: [f64; 3], r: f64, n: usize) -> f64 {
    insertion_grid(size, r, n)
        .1
        .iter()
        .map(|&d| d as f64)
        .product()
}

/// Random sequential placement: each grain at the first of up to 10 000 uniform tries that
/// overlaps none placed before. Err(how many it placed) when a grain finds no free spot.
fn random_sequential(
    size: [f64; 3],
    r: f64,
    n: usize,
    rng: &mut Rng,
    fits: &impl Fn(&Vec3) -> bool,
    cell_of: &impl Fn(&Vec3) -> [usize; 3],
    dims: &[usize],
) -> Result<Vec<Vec3>, usize> {
    let diameter = 2.0 * r;
    let lo: Vec<f64> = size.iter().map(|s| -0.5 * s + r).collect();
    let span: Vec<f64> = size.iter().map(|s| s - 2.0 * r).collect();
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); dims[0] * dims[1] * dims[2]];
    let mut placed: Vec<Vec3> = Vec::with_capacity(n);
    let attempts_per_particle = 10_000;
    while placed.len() < n {
        let mut ok = false;
        for _ in 0..attempts_per_particle {
            let p = Vec3::new(
                lo[0] + span[0] * rng.uniform(),
                lo[1] + span[1] * rng.uniform(),
                lo[2] + span[2] * rng.uniform(),
            );
            if !fits(&p) {
                continue;
            }
            let c = cell_of(&p);
            let free = neighbours(c, dims).all(|idx| {
                grid[idx]
                    .iter()
                    .all(|&j| (placed[j as usize] - p).norm_squared() >= diameter * diameter)
            });
            if free {
                grid[(c[2] * dims[1] + c[1]) * dims[0] + c[0]].push(placed.len() as u32);
                placed.push(p);
                ok = true;
                break;
            }
        }
        if !ok {
            return Err(placed.len());
        }
    }
    Ok(placed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_scene_inserts_without_overlap_and_deterministically() {
        let s = Scene::default();
        let a = random_positions(&s).unwrap();
        assert_eq!(a, random_positions(&s).unwrap());
        assert_eq!(a.len(), 507);
        let r = s.particles.radius;
        for (i, p) in a.iter().enumerate() {
            for k in 0..3 {
                assert!(p[k].abs() <= 0.5 * s.container.size[k] - r);
            }
            for q in &a[..i] {
                assert!((p - q).norm() >= 2.0 * r);
            }
        }
    }

    fn assert_placed(s: &Scene, a: &[Vec3]) {
        let r = s.particles.radius;
        assert_eq!(a.len(), s.particles.count);
        for (i, p) in a.iter().enumerate() {
            for k in 0..3 {
                assert!(p[k].abs() <= 0.5 * s.container.size[k] - r, "{i}: {p:?}");
            }
            for q in &a[..i] {
                assert!((p - q).norm() >= 2.0 * r, "{i} overlaps");
            }
        }
    }

    #[test]
    fn dense_fills_are_placed_on_a_jittered_lattice() {
        // 2000 seed grains in the seed box (53.6%), and 58% in a box ten diameters wide
        for set in [
            vec!["particles.count=2000".to_string()],
            vec![
                "particles.count=1107".into(),
                "container.size=[0.04,0.04,0.04]".into(),
            ],
        ] {
            let s = Scene::seed_with(&set).unwrap();
            let started = std::time::Instant::now();
            let a = random_positions(&s).unwrap();
            assert!(started.elapsed().as_secs_f64() < 5.0, "{set:?}");
            assert_placed(&s, &a);
            assert_eq!(
                a,
                random_positions(&s).unwrap(),
                "{set:?}: the seed fixes it"
            );
            // jittered: not every grain on a site of one spacing
            let off_grid = a
                .iter()
                .filter(|p| (p[0] / 1e-6).fract().abs() > 1e-9)
                .count();
            assert!(off_grid > a.len() / 2, "{set:?}");
        }
        // one grain filling half a box just wider than itself: any spacing holds it
        let s = Scene::seed_with(&[
            "particles.count=1".into(),
            "container.size=[0.0041,0.0041,0.0041]".into(),
        ])
        .unwrap();
        assert_placed(&s, &random_positions(&s).unwrap());
        // where random placement stalls (31% in the seed box), the lattice takes over
        let s = Scene::seed_with(&["particles.count=1200".into()]).unwrap();
        assert_placed(&s, &random_positions(&s).unwrap());
    }

    #[test]
    fn overfull_box_is_an_error() {
        let s = Scene::seed_with(&["particles.count=5000".into()]).unwrap();
        let err = random_positions(&s).unwrap_err().to_string();
        assert!(
            err.contains("particles.count") && err.contains("58%"),
            "{err}"
        );
        // 58% asked in a box five diameters wide, where walls leave no room for it
        let s = Scene::seed_with(&[
            "particles.count=138".into(),
            "container.size=[0.02,0.02,0.02]".into(),
        ])
        .unwrap();
        let err = random_positions(&s).unwrap_err().to_string();
        assert!(
            err.contains("holds") && err.contains("particles.count"),
            "{err}"
        );
    }
}
