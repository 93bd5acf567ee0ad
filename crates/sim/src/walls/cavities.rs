//! Cavities: boxes side by side, moving as one rigid container (thesis 4.1); one box is the
//! plain damper. Cavity k is region k and owns walls 6k .. 6k + 6.

use super::planes::{normal, BoxPlanes, FACES, NAMES};
use super::{Cuboid, Outline, Touch, WallId, WallInfo, Walls};
use crate::scene::Scene;
use crate::Vec3;

#[derive(Clone, Debug, PartialEq)]
pub struct Cavities {
    pub boxes: Vec<BoxPlanes>,
}

impl Cavities {
    /// The scene's cavities (one box without `container.cavities`).
    pub fn of(scene: &Scene) -> Cavities {
        Cavities {
            boxes: scene
                .cavity_layout()
                .iter()
                .map(|c| BoxPlanes::new(c.centre, c.size, (FACES * c.index) as u32))
                .collect(),
        }
    }
}

impl Walls for Cavities {
    fn count(&self) -> usize {
        FACES * self.boxes.len()
    }

    fn regions(&self) -> usize {
        self.boxes.len()
    }

    fn info(&self, wall: WallId) -> WallInfo {
        let (region, face) = (wall as usize / FACES, wall as usize % FACES);
        let n = normal(face);
        WallInfo {
            id: wall,
            name: if self.boxes.len() == 1 {
                NAMES[face].to_string()
            } else {
                format!("cavity {region} {}", NAMES[face])
            },
            normal: [n[0], n[1], n[2]],
            region: region as u32,
        }
    }

    #[inline]
    fn near(&self, region: u32, x: &Vec3, reach: f64) -> bool {
        self.boxes[region as usize].near(x, reach)
    }

    #[inline(always)]
    fn within(&self, region: u32, x: &Vec3, reach: f64, visit: impl FnMut(Touch)) {
        self.boxes[region as usize].within(x, reach, visit)
    }

    #[inline(always)]
    fn within_listed(
        &self,
        region: u32,
        x: &Vec3,
        reach: f64,
        _listed: &[u32],
        visit: impl FnMut(Touch),
    ) -> f64 {
        self.boxes[region as usize].within_clear(x, reach, visit)
    }

    fn contains(&self, region: u32, x: &Vec3) -> bool {
        self.boxes[region as usize].contains(x)
    }

    fn bounds(&self) -> (Vec3, Vec3) {
        let lo = self
            .boxes
            .iter()
            .map(|b| b.centre - b.half)
            .reduce(|a, b| a.inf(&b))
            .unwrap_or_default();
        let hi = self
            .boxes
            .iter()
            .map(|b| b.centre + b.half)
            .reduce(|a, b| a.sup(&b))
            .unwrap_or_default();
        (lo, hi)
    }

    fn outline(&self) -> Outline {
        Outline {
            cuboids: self
                .boxes
                .iter()
                .map(|b| Cuboid {
                    centre: b.centre,
                    size: b.half * 2.0,
                })
                .collect(),
            triangles: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_centre_sees_the_faces_of_its_own_cavity_in_id_order() {
        let s = Scene::seed_with(&[
            "container.cavities=[{size=[0.1,0.2,0.3]},{size=[0.05,0.2,0.3]}]".into(),
            "container.wall_thickness=0.01".into(),
        ])
        .unwrap();
        let walls = Cavities::of(&s);
        assert_eq!((walls.count(), walls.regions()), (12, 2));
        // cavity 0 spans x in [-0.08, 0.02], cavity 1 [0.03, 0.08]
        let mut seen = Vec::new();
        walls.within(0, &Vec3::new(-0.078, 0.099, 0.0), 0.003, |t| seen.push(t));
        assert_eq!(seen.len(), 2);
        assert_eq!((seen[0].wall, seen[1].wall), (0, 3));
        assert!((seen[0].gap - 0.002).abs() < 1e-12 && (seen[1].gap - 0.001).abs() < 1e-12);
        assert_eq!(seen[0].normal, Vec3::new(1.0, 0.0, 0.0));
        assert_eq!(seen[1].normal, Vec3::new(0.0, -1.0, 0.0));
        seen.clear();
        walls.within(1, &Vec3::new(0.031, 0.0, 0.0), 0.002, |t| seen.push(t));
        assert_eq!(seen.iter().map(|t| t.wall).collect::<Vec<_>>(), vec![6]);
        assert!(walls.near(1, &Vec3::new(0.079, 0.0, 0.0), 0.002));
        assert!(!walls.near(1, &Vec3::new(0.055, 0.0, 0.0), 0.002));
        assert!(walls.contains(0, &Vec3::new(0.019, -0.1, 0.15)));
        assert!(!walls.contains(1, &Vec3::new(0.025, 0.0, 0.0)));
        assert_eq!(walls.info(11).name, "cavity 1 +z");
        assert_eq!(walls.info(11).normal, [0.0, 0.0, -1.0]);
        assert_eq!(walls.info(11).region, 1);
        let (lo, hi) = walls.bounds();
        assert!((lo - Vec3::new(-0.08, -0.1, -0.15)).norm() < 1e-12);
        assert!((hi - Vec3::new(0.08, 0.1, 0.15)).norm() < 1e-12);
    }

    #[test]
    fn one_box_is_one_cavity_with_the_plain_face_names() {
        let walls = Cavities::of(&Scene::default());
        assert_eq!((walls.count(), walls.regions()), (6, 1));
        assert_eq!(walls.info(5).name, "+z");
        assert_eq!(walls.bounds(), (Vec3::repeat(-0.025), Vec3::repeat(0.025)));
    }
}
