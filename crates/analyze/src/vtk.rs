//! A log's particle frames for ParaView: one VTK XML unstructured grid (`.vtu`) per frame of
//! grains (vertices with radius, velocity, spin and cavity), one of the container's walls where
//! the frame puts them, and a `.pvd` collection that gives ParaView their times.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use gdamp_record::messages::ParticleFrame;

use crate::error::{Error, Result};

/// The container's walls in its own frame: triangles, m.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ContainerShape {
    pub triangles: Vec<[[f64; 3]; 3]>,
}

impl ContainerShape {
    /// Boxes (centre, inner size) as two triangles per face.
    pub fn boxes(boxes: &[([f64; 3], [f64; 3])]) -> ContainerShape {
        let mut triangles = Vec::new();
        for (c, size) in boxes {
            let h = size.map(|s| s / 2.0);
            for axis in 0..3 {
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                for sign in [-1.0, 1.0] {
                    let corner = |a: f64, b: f64| {
                        let mut p = *c;
                        p[axis] += sign * h[axis];
                        p[u] += a * h[u];
                        p[v] += b * h[v];
                        p
                    };
                    let (p0, p1, p2, p3) = (
                        corner(-1.0, -1.0),
                        corner(1.0, -1.0),
                        corner(1.0, 1.0),
                        corner(-1.0, 1.0),
                    );
                    triangles.push([p0, p1, p2]);
                    triangles.push([p0, p2, p3]);
                }
            }
        }
        ContainerShape { triangles }
    }
}

/// Writes `DIR/particles_NNNNNN.vtu`, `DIR/container_NNNNNN.vtu` and `DIR/run.pvd`; `cavity`
/// gives each grain's cavity. Returns the files written.
pub struct VtkWriter {
    dir: PathBuf,
    entries: Vec<(f64, String, String)>,
}

fn io(path: &Path, e: std::io::Error) -> Error {
    Error::Write {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

impl VtkWriter {
    pub fn new(dir: &Path) -> Result<VtkWriter> {
        std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
        Ok(VtkWriter {
            dir: dir.to_path_buf(),
            entries: Vec::new(),
        })
    }

    /// One frame: its grains and the walls moved to where the frame's container is.
    pub fn frame(
        &mut self,
        f: &ParticleFrame,
        cavity: &[u32],
        species: Option<&[u16]>,
        shape: &ContainerShape,
    ) -> Result<()> {
        let k = self.entries.len();
        let (grains, walls) = (
            format!("particles_{k:06}.vtu"),
            format!("container_{k:06}.vtu"),
        );
        let n = f.positions().len();
        let mut s = String::new();
        header(&mut s, n, n);
        points(&mut s, f.positions().iter().map(|p| p.map(f64::from)));
        cells(&mut s, (0..n).map(|i| vec![i]), 1);
        s.push_str("<PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
        array(
            &mut s,
            "radius",
            1,
            "Float64",
            (0..n).map(|i| f.radius_of(i) as f64),
        );
        let rows = |v: &[[f32; 3]]| -> Vec<f64> {
            if v.len() == n {
                v.iter().flat_map(|r| r.map(f64::from)).collect()
            } else {
                vec![0.0; 3 * n]
            }
        };
        array(
            &mut s,
            "velocity",
            3,
            "Float64",
            rows(f.velocities()).into_iter(),
        );
        array(
            &mut s,
            "angular_velocity",
            3,
            "Float64",
            rows(f.angular_velocities()).into_iter(),
        );
        array(
            &mut s,
            "cavity",
            1,
            "Int32",
            (0..n).map(|i| cavity.get(i).copied().unwrap_or(0) as f64),
        );
        // where grains differ: each one's species, an index of the scene's [[species]]
        if let Some(species) = species {
            array(
                &mut s,
                "species",
                1,
                "Int32",
                (0..n).map(|i| species.get(i).copied().unwrap_or(0) as f64),
            );
        }
        s.push_str("</PointData>\n");
        footer(&mut s);
        let path = self.dir.join(&grains);
        std::fs::write(&path, s).map_err(|e| io(&path, e))?;

        let centre = [0, 1, 2].map(|k| f.box_centre.get(k).copied().unwrap_or(0.0));
        let t = &shape.triangles;
        let mut s = String::new();
        header(&mut s, 3 * t.len(), t.len());
        points(
            &mut s,
            t.iter()
                .flatten()
                .map(|p| [p[0] + centre[0], p[1] + centre[1], p[2] + centre[2]]),
        );
        cells(
            &mut s,
            (0..t.len()).map(|i| vec![3 * i, 3 * i + 1, 3 * i + 2]),
            5,
        );
        footer(&mut s);
        let path = self.dir.join(&walls);
        std::fs::write(&path, s).map_err(|e| io(&path, e))?;
        self.entries.push((f.time, grains, walls));
        Ok(())
    }

    /// Writes the collection; returns its path and the frames in it.
    pub fn finish(self) -> Result<(PathBuf, usize)> {
        let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
        for (t, grains, walls) in &self.entries {
            let _ = writeln!(
                s,
                "<DataSet timestep=\"{t:e}\" part=\"0\" file=\"{grains}\"/>"
            );
            let _ = writeln!(
                s,
                "<DataSet timestep=\"{t:e}\" part=\"1\" file=\"{walls}\"/>"
            );
        }
        s.push_str("</Collection>\n</VTKFile>\n");
        let path = self.dir.join("run.pvd");
        std::fs::write(&path, s).map_err(|e| io(&path, e))?;
        Ok((path, self.entries.len()))
    }
}

fn header(s: &mut String, points: usize, cells: usize) {
    let _ = write!(
        s,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n\
         <UnstructuredGrid>\n<Piece NumberOfPoints=\"{points}\" NumberOfCells=\"{cells}\">\n"
    );
}

fn footer(s: &mut String) {
    s.push_str("</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
}

fn points(s: &mut String, p: impl Iterator<Item = [f64; 3]>) {
    s.push_str("<Points>\n");
    array(s, "points", 3, "Float64", p.flat_map(|p| p.into_iter()));
    s.push_str("</Points>\n");
}

/// Cells of one VTK type (1: vertex, 5: triangle) from their point lists.
fn cells(s: &mut String, cells: impl Iterator<Item = Vec<usize>>, kind: u8) {
    let (mut connectivity, mut offsets, mut n) = (Vec::new(), Vec::new(), 0usize);
    for c in cells {
        n += c.len();
        connectivity.extend(c);
        offsets.push(n);
    }
    s.push_str("<Cells>\n");
    array(
        s,
        "connectivity",
        1,
        "Int64",
        connectivity.iter().map(|&v| v as f64),
    );
    array(s, "offsets", 1, "Int64", offsets.iter().map(|&v| v as f64));
    array(s, "types", 1, "UInt8", offsets.iter().map(|_| kind as f64));
    s.push_str("</Cells>\n");
}

fn array(
    s: &mut String,
    name: &str,
    components: usize,
    kind: &str,
    values: impl Iterator<Item = f64>,
) {
    let _ = writeln!(
        s,
        "<DataArray type=\"{kind}\" Name=\"{name}\" NumberOfComponents=\"{components}\" format=\"ascii\">"
    );
    let integer = !kind.starts_with("Float");
    for (i, v) in values.enumerate() {
        if i > 0 {
            s.push(if i % 9 == 0 { '\n' } else { ' ' });
        }
        if integer {
            let _ = write!(s, "{}", v as i64);
        } else {
            // shortest text that reads back as the same f64
            let _ = write!(s, "{v:?}");
        }
    }
    s.push_str("\n</DataArray>\n");
}
