//! The container's walls, behind one interface: where each wall is relative to a particle, in
//! the container's own frame (the drive moves that frame rigidly). Everything that touches a
//! wall (forces, work, contact histories, the log) keys it by its [`WallId`]. A container may
//! hold several regions (cavities) that grains never leave; a grain meets only its region's
//! walls, and grains of different regions never meet.

mod cavities;
mod container;
mod meshes;
mod planes;
pub use gdamp_scene::geometry::NamedSurface;
pub use gdamp_scene::metadata::WallInfo;
pub use gdamp_scene::{surface, triangle};

pub use cavities::Cavities;
pub use container::SceneWalls;
pub use meshes::MeshWalls;
pub use planes::BoxPlanes;
pub use surface::{Side, Surface, SurfaceError, SurfaceErrorKind};

use crate::Vec3;

/// A wall's index in its container, fixed for a run.
pub type WallId = u32;

/// One wall as a particle centre sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Touch {
    pub wall: WallId,
    /// The contact's identity for its tangential history: the wall for a plane; for a mesh,
    /// the face patch, bent edge or corner touched (unique in the container).
    pub key: u32,
    /// Unit normal of the wall at the nearest point, pointing into the container.
    pub normal: Vec3,
    /// Distance from the centre to the wall's surface, m.
    pub gap: f64,
}

/// An axis-aligned box, for viewers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cuboid {
    /// Centre in the container frame and inner size, m.
    pub centre: Vec3,
    pub size: Vec3,
}

/// What a container's walls look like, for viewers: boxes and triangles, container frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outline {
    pub cuboids: Vec<Cuboid>,
    pub triangles: Vec<[Vec3; 3]>,
}

/// The nearer of a clearance found so far and a wall's distance `d`: `d` where it is not the
/// farther (not `f64::min`, which would pass a NaN distance over).
#[inline(always)]
pub(crate) fn nearer(clear: f64, d: f64) -> f64 {
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if !(d >= clear) {
        d
    } else {
        clear
    }
}

/// A set of walls in the container frame, split among regions.
pub trait Walls: Clone + Send + Sync + 'static {
    /// Walls in the container; their ids are 0..count.
    fn count(&self) -> usize;
    /// Regions; their ids are 0..regions.
    fn regions(&self) -> usize;
    /// The wall's name, normal and region, for logs and reports.
    fn info(&self, wall: WallId) -> WallInfo;
    /// Whether a centre at `x` in `region` is within `reach` of one of its walls (the wall
    /// stage's work list).
    fn near(&self, region: u32, x: &Vec3, reach: f64) -> bool;
    /// Calls `visit` for each wall contact of `region` closer than `reach` to a centre at `x`,
    /// in ascending key.
    fn within(&self, region: u32, x: &Vec3, reach: f64, visit: impl FnMut(Touch));
    /// Whether a centre at `x` lies inside `region`.
    fn contains(&self, region: u32, x: &Vec3) -> bool;
    /// Corners of a box holding every wall: the neighbour grid's extent.
    fn bounds(&self) -> (Vec3, Vec3);
    fn outline(&self) -> Outline;
    /// Whether a contact's history may pass to a neighbouring feature (a grain sliding from
    /// one mesh facet onto the next).
    fn carries_history(&self) -> bool {
        false
    }
    /// As `near`, and appends to `listed` what `within_listed` needs to look at for this
    /// centre until it moves `reach - radius` (mesh facets; nothing for planes).
    fn near_listing(&self, region: u32, x: &Vec3, reach: f64, _listed: &mut Vec<u32>) -> bool {
        self.near(region, x, reach)
    }
    /// As `within`, looking only at what `near_listing` listed for this centre; returns how far
    /// the centre is from the nearest of those walls at least (0 where the walls do not say:
    /// the wall stage then looks at the centre at every evaluation; NaN for a NaN centre).
    #[inline(always)]
    fn within_listed(
        &self,
        region: u32,
        x: &Vec3,
        reach: f64,
        _listed: &[u32],
        visit: impl FnMut(Touch),
    ) -> f64 {
        self.within(region, x, reach, visit);
        0.0
    }
    /// Whether `near_listing` lists what a centre may touch (mesh facets): then a wall not
    /// listed is one the centre cannot reach before it has moved the listing's margin.
    fn lists_features(&self) -> bool {
        false
    }
    /// Whether contact keys `a` and `b` are features that touch (share a corner).
    fn adjacent(&self, _a: u32, _b: u32) -> bool {
        false
    }
    /// Whether some walls are open sheets with grains on both sides.
    fn has_sheets(&self) -> bool {
        false
    }
    /// Whether a sheet lies between centres `a` and `b` (they must not touch through it).
    fn separates(&self, _region: u32, _a: &Vec3, _b: &Vec3) -> bool {
        false
    }
}
