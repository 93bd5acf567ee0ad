//! How the quasi-particle model sees a mesh cavity: the free volume, its centroid, and the
//! drive-axis line through it (its free length, where it crosses the walls, the profile).

use serde::{Deserialize, Serialize};

use crate::columns::Columns;
use crate::geometry::Geometry;
use crate::profile::AxialProfile;
use crate::triangle;
use crate::Vec3;

/// How the quasi-particle model sees a mesh cavity: the free length along the drive axis
/// through the centroid of the free volume (the centre of mass of grains spread through it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeshCavity {
    /// Free volume (cavity minus obstacles), m^3.
    pub volume: f64,
    /// (Logs written before centroids and crossings lack both.)
    #[serde(default)]
    pub centroid: [f64; 3],
    /// Total length of the drive-axis line through the centroid that lies in the free volume, m.
    pub free_length: f64,
    /// Where that line enters and leaves the free volume, along the axis, m.
    #[serde(default)]
    pub crossings: Vec<f64>,
    pub method: String,
    /// How the free volume lies along the axis (the effective-gap model's input; logs written
    /// before it lack it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<AxialProfile>,
    /// How the free space lies along lines parallel to the drive (the model's column limit;
    /// logs written before it lack it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub columns: Option<Columns>,
}

impl Geometry {
    /// The drive-axis view of the cavity, with `box_size` the box when there is no cavity mesh.
    pub fn mesh_cavity(&self, axis: usize, box_size: [f64; 3]) -> MeshCavity {
        // normals point at the grains, so a facet's tetrahedron counts minus its volume
        let (mut volume, mut moment) = (0.0, Vec3::zeros());
        for s in self.closed() {
            for f in &s.facets {
                let [a, b, c] = f.corners;
                let v = -a.dot(&b.cross(&c)) / 6.0;
                volume += v;
                moment += (a + b + c) * (v / 4.0);
            }
        }
        if self.cavity.is_none() {
            let b: f64 = box_size.iter().product();
            volume += b;
        }
        let centroid = if volume > 0.0 {
            moment / volume
        } else {
            Vec3::zeros()
        };
        // crossings of the line with every wall, the box's faces included
        let mut dir = Vec3::zeros();
        dir[axis] = 1.0;
        let reach = 1e3 * (box_size.iter().fold(0.0_f64, |a, &b| a.max(b)) + 1.0);
        let (p, q) = (centroid - dir * reach, centroid + dir * reach);
        let mut ts: Vec<f64> = Vec::new();
        for s in self.closed() {
            for f in &s.facets {
                let [a, b, c] = &f.corners;
                if triangle::segment_crosses(&p, &q, a, b, c) {
                    let t = (a - centroid).dot(&f.normal) / f.normal[axis];
                    ts.push(centroid[axis] + t);
                }
            }
        }
        let ts = crate::columns::in_order(ts, self.cavity.is_none().then_some(box_size[axis]));
        // inside and outside alternate along the line, starting outside
        let free_length = ts
            .chunks(2)
            .map(|w| if w.len() == 2 { w[1] - w[0] } else { 0.0 })
            .sum();
        let axis_name = ["x", "y", "z"][axis];
        MeshCavity {
            volume,
            centroid: [centroid[0], centroid[1], centroid[2]],
            free_length,
            method: format!(
                "the length of the {axis_name} line through the free volume's centroid ({:.2}, {:.2}, {:.2}) mm that lies in it",
                centroid[0] * 1e3,
                centroid[1] * 1e3,
                centroid[2] * 1e3
            ),
            crossings: ts,
            profile: Some(AxialProfile::of_geometry(self, axis, box_size)),
            columns: Some(Columns::of_geometry(self, axis, box_size)),
        }
    }
}
