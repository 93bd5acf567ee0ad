//! The walls a scene asks for: boxes side by side (analytic planes), or meshes (in a box or
//! forming the cavity). One type, so the engine is built once per contact law.

use super::{BoxPlanes, Cavities, MeshWalls, Outline, Touch, WallId, WallInfo, Walls};
use crate::error::SceneError;
use crate::scene::Scene;
use crate::Vec3;

#[derive(Clone, Debug, PartialEq)]
pub enum SceneWalls {
    Boxes(Cavities),
    Meshes(Box<MeshWalls>),
}

impl SceneWalls {
    pub fn of(scene: &Scene) -> Result<SceneWalls, SceneError> {
        if !scene.has_meshes() {
            return Ok(SceneWalls::Boxes(Cavities::of(scene)));
        }
        let Some(g) = &scene.container.geometry else {
            return Err(SceneError::Invalid {
                key: if scene.container.mesh.is_some() {
                    "container.mesh"
                } else {
                    "container.obstacles"
                }
                .into(),
                why: "the scene names a mesh that was not loaded (Scene::load_meshes reads it)"
                    .into(),
            });
        };
        let planes = g
            .cavity
            .is_none()
            .then(|| BoxPlanes::new([0.0; 3], scene.container.size, 0));
        let surfaces = g.cavity.iter().chain(&g.obstacles).cloned().collect();
        // the largest reach the engine asks about: a radius plus the skin
        let margin = scene.particles.radius * (1.0 + scene.contact.skin);
        Ok(SceneWalls::Meshes(Box::new(MeshWalls::new(
            planes, surfaces, margin,
        ))))
    }
}

macro_rules! each {
    ($self:ident, $w:ident => $e:expr) => {
        match $self {
            SceneWalls::Boxes($w) => $e,
            SceneWalls::Meshes($w) => $e,
        }
    };
}

impl Walls for SceneWalls {
    fn count(&self) -> usize {
        each!(self, w => w.count())
    }
    fn regions(&self) -> usize {
        each!(self, w => w.regions())
    }
    fn info(&self, wall: WallId) -> WallInfo {
        each!(self, w => w.info(wall))
    }
    #[inline]
    fn near(&self, region: u32, x: &Vec3, reach: f64) -> bool {
        each!(self, w => w.near(region, x, reach))
    }
    #[inline(always)]
    fn within(&self, region: u32, x: &Vec3, reach: f64, visit: impl FnMut(Touch)) {
        each!(self, w => w.within(region, x, reach, visit))
    }
    fn near_listing(&self, region: u32, x: &Vec3, reach: f64, listed: &mut Vec<u32>) -> bool {
        each!(self, w => w.near_listing(region, x, reach, listed))
    }
    #[inline(always)]
    fn within_listed(
        &self,
        region: u32,
        x: &Vec3,
        reach: f64,
        listed: &[u32],
        visit: impl FnMut(Touch),
    ) -> f64 {
        each!(self, w => w.within_listed(region, x, reach, listed, visit))
    }
    fn contains(&self, region: u32, x: &Vec3) -> bool {
        each!(self, w => w.contains(region, x))
    }
    fn bounds(&self) -> (Vec3, Vec3) {
        each!(self, w => w.bounds())
    }
    fn outline(&self) -> Outline {
        each!(self, w => w.outline())
    }
    fn carries_history(&self) -> bool {
        each!(self, w => w.carries_history())
    }
    fn lists_features(&self) -> bool {
        each!(self, w => w.lists_features())
    }
    fn adjacent(&self, a: u32, b: u32) -> bool {
        each!(self, w => w.adjacent(a, b))
    }
    fn has_sheets(&self) -> bool {
        each!(self, w => w.has_sheets())
    }
    fn separates(&self, region: u32, a: &Vec3, b: &Vec3) -> bool {
        each!(self, w => w.separates(region, a, b))
    }
}
