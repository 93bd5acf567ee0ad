//! The container's walls, behind one interface: where each wall is relative to a particle, in
//! the container's own frame (the drive moves that frame rigidly). Everything that touches a
//! wall (forces, work, contact histories, the log) keys it by its [`WallId`].

mod planes;

pub use planes::BoxPlanes;

use crate::Vec3;

/// A wall's index in its container, fixed for a run.
pub type WallId = u32;

/// One wall as a particle centre sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Touch {
    pub wall: WallId,
    /// Unit normal of the wall at the nearest point, pointing into the container.
    pub normal: Vec3,
    /// Distance from the centre to the wall's surface, m.
    pub gap: f64,
}

/// A wall as logs and reports name it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WallInfo {
    pub id: WallId,
    pub name: String,
    /// Unit normal into the container (of the wall's plane, or its mean over a curved wall).
    pub normal: [f64; 3],
}

/// What a container's walls look like, for viewers.
#[derive(Clone, Debug, PartialEq)]
pub enum Outline {
    /// An axis-aligned box of this inner size, centred on the container's origin.
    Cuboid { size: Vec3 },
}

/// A set of walls in the container frame.
pub trait Walls: Clone + Send + Sync + 'static {
    /// Walls in the container; their ids are 0..count.
    fn count(&self) -> usize;
    /// The wall's name and normal, for logs and reports.
    fn info(&self, wall: WallId) -> WallInfo;
    /// Whether a centre at `x` is within `reach` of some wall (the wall stage's work list).
    fn near(&self, x: &Vec3, reach: f64) -> bool;
    /// Calls `visit` for each wall closer than `reach` to a centre at `x`, in ascending id.
    fn within(&self, x: &Vec3, reach: f64, visit: impl FnMut(Touch));
    /// Whether a centre at `x` lies inside the container.
    fn contains(&self, x: &Vec3) -> bool;
    /// Corners of a box holding every wall: the neighbour grid's extent.
    fn bounds(&self) -> (Vec3, Vec3);
    fn outline(&self) -> Outline;
}
