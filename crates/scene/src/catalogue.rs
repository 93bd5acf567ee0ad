//! The thesis's chapter-4.2 cavities (fig. 4.12-4.14) by name, at the seed cube's volume, each
//! with a sentence that says what it is: what `gdamp mesh` writes.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::shapes::{self, Hourglass, ObstacleBox, Triangle};

/// The cavities `gdamp mesh` makes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    Cube,
    CubeSubdivided,
    Hourglass,
    Sphere,
    Hexagon,
    Obstacle,
    Triangle,
    Wedge,
    Stadium,
}

impl Shape {
    pub const ALL: [Shape; 9] = [
        Shape::Cube,
        Shape::CubeSubdivided,
        Shape::Hourglass,
        Shape::Sphere,
        Shape::Hexagon,
        Shape::Obstacle,
        Shape::Triangle,
        Shape::Wedge,
        Shape::Stadium,
    ];

    pub fn from_name(name: &str) -> Option<Shape> {
        Shape::ALL.into_iter().find(|s| s.name() == name)
    }

    pub fn name(self) -> &'static str {
        match self {
            Shape::Cube => "cube",
            Shape::CubeSubdivided => "cube-subdivided",
            Shape::Hourglass => "hourglass",
            Shape::Sphere => "sphere",
            Shape::Hexagon => "hexagon",
            Shape::Obstacle => "obstacle",
            Shape::Triangle => "triangle",
            Shape::Wedge => "wedge",
            Shape::Stadium => "stadium",
        }
    }
}

/// A shape's parameters, each for the shapes it names.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Parameters {
    /// cube-subdivided: squares per cube edge (default 8); sphere: subdivisions (default 3).
    pub subdivisions: Option<u32>,
    /// hourglass: width at the ends over width at the neck; length along the drive over it.
    pub d1_over_d3: Option<f64>,
    pub d2_over_d3: Option<f64>,
}

impl Parameters {
    /// A title for a picture of the shape.
    pub fn title(&self, shape: Shape) -> String {
        match shape {
            Shape::CubeSubdivided => {
                format!("cube-subdivided {0} x {0}", self.subdivisions.unwrap_or(8))
            }
            Shape::Hourglass => format!(
                "hourglass d1/d3 = {}, d2/d3 = {}",
                self.d1_over_d3.unwrap_or(f64::NAN),
                self.d2_over_d3.unwrap_or(2.0)
            ),
            Shape::Sphere => format!("sphere, {} subdivisions", self.subdivisions.unwrap_or(3)),
            s => s.name().to_string(),
        }
    }
}

/// One mesh to write: a file name suffix ("" or "-box", "-post"), its triangles, what it is.
pub struct Part {
    pub suffix: &'static str,
    pub mesh: Vec<Triangle>,
    pub what: String,
}

/// Where each of `parts` goes: `base` for a part without a suffix, else `base` with the
/// suffix put before its `.stl` (added if missing).
pub fn part_paths(parts: &[Part], base: &Path) -> Vec<PathBuf> {
    let with_suffix = |suffix: &str| {
        let stem = match base.extension() {
            Some(e) if e.eq_ignore_ascii_case("stl") => base.with_extension(""),
            _ => base.to_path_buf(),
        };
        let mut name = stem.into_os_string();
        name.push(format!("{suffix}.stl"));
        PathBuf::from(name)
    };
    parts
        .iter()
        .map(|p| match p.suffix {
            "" => base.to_path_buf(),
            suffix => with_suffix(suffix),
        })
        .collect()
}

/// Writes `part` of `shape` as an STL file at `path`, in metres (ASCII or binary); what it
/// wrote, for the user: its triangles, volume and bounding box.
pub fn write_part(shape: Shape, part: &Part, path: &Path, ascii: bool) -> Result<String, String> {
    let name = format!("{}{}", shape.name(), part.suffix);
    let header = format!("gdamp mesh {name}: metres, {}", part.what);
    let file = std::fs::File::create(path)
        .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    let mut w = std::io::BufWriter::new(file);
    let written = if ascii {
        shapes::write_ascii_stl(&mut w, &name, &part.mesh)
    } else {
        shapes::write_binary_stl(&mut w, &header, &part.mesh)
    };
    written.map_err(|e| e.to_string())?;
    w.flush()
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    let (lo, hi) = shapes::bounding_box(&part.mesh);
    Ok(format!(
        "wrote {} ({} STL, metres): {} triangles, volume {:.3} mm^3\n  bounding box x [{}, {}] \
         y [{}, {}] z [{}, {}] mm\n  {}\n",
        path.display(),
        if ascii { "ASCII" } else { "binary" },
        part.mesh.len(),
        shapes::volume(&part.mesh) * 1e9,
        mm(lo[0]),
        mm(hi[0]),
        mm(lo[1]),
        mm(hi[1]),
        mm(lo[2]),
        mm(hi[2]),
        part.what
    ))
}

pub fn mm(x: f64) -> String {
    format!("{:.2}", x * 1e3)
}

/// The meshes of `shape` (one, or the obstacle's box and post); a parameter given to a shape
/// that has none is an error, with the flag to drop.
pub fn parts(shape: Shape, args: &Parameters) -> Result<Vec<Part>, String> {
    if args.subdivisions.is_some() && !matches!(shape, Shape::CubeSubdivided | Shape::Sphere) {
        return Err(format!(
            "--subdivisions is for cube-subdivided and sphere, not {}",
            shape.name()
        ));
    }
    if (args.d1_over_d3.is_some() || args.d2_over_d3.is_some()) && shape != Shape::Hourglass {
        return Err(format!(
            "--d1-over-d3 and --d2-over-d3 are for hourglass, not {}",
            shape.name()
        ));
    }
    let one = |mesh, what| {
        Ok(vec![Part {
            suffix: "",
            mesh,
            what,
        }])
    };
    match shape {
        Shape::Cube => one(shapes::cube(), "the seed cube, 50 mm".into()),
        Shape::CubeSubdivided => {
            let n = args.subdivisions.unwrap_or(8);
            if n == 0 {
                return Err("--subdivisions must be at least 1 square per cube edge".into());
            }
            one(
                shapes::cube_subdivided(n as usize).map_err(|e| e.to_string())?,
                format!("the seed cube, 50 mm, each face a grid of {n} x {n} squares"),
            )
        }
        Shape::Hourglass => {
            let r1 = args.d1_over_d3.ok_or(
                "hourglass needs --d1-over-d3 (the thesis's cases: 1 and 2; --d2-over-d3 is 2 \
                 unless given)"
                    .to_string(),
            )?;
            let r2 = args.d2_over_d3.unwrap_or(2.0);
            let h = Hourglass::new(r1, r2).map_err(|e| e.to_string())?;
            one(
                h.mesh(),
                format!(
                    "hour-glass d1/d3 = {r1}, d2/d3 = {}: d1 = {} mm at x = ±d2/2, d3 = {} mm \
                     at x = 0, d2 = {} mm along x, depth {} mm",
                    r2,
                    mm(h.d1),
                    mm(h.d3),
                    mm(h.d2),
                    mm(shapes::DEPTH)
                ),
            )
        }
        Shape::Sphere => {
            let s = args.subdivisions.unwrap_or(3);
            let mesh = shapes::sphere(s).map_err(|e| e.to_string())?;
            let r = mesh
                .iter()
                .flatten()
                .map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt())
                .fold(0.0, f64::max);
            one(
                mesh,
                format!(
                    "icosphere of {s} subdivisions, circumradius {} mm (a sphere of this volume: \
                     {} mm)",
                    mm(r),
                    mm((3.0 * shapes::VOLUME / (4.0 * std::f64::consts::PI)).cbrt())
                ),
            )
        }
        Shape::Hexagon => {
            let r = shapes::hexagon_radius();
            one(
                shapes::hexagonal_prism(),
                format!(
                    "regular hexagon, side {} mm, {} mm across the flats (along x), {} mm \
                     across the corners (along y), depth {} mm",
                    mm(r),
                    mm(r * 3f64.sqrt()),
                    mm(2.0 * r),
                    mm(shapes::DEPTH)
                ),
            )
        }
        Shape::Triangle => one(
            shapes::triangular_prism(),
            format!(
                "equilateral triangular prism, a flat side across the drive at -x and a corner at \
                 +x, depth {} mm (not a thesis shape: for trying the model)",
                mm(shapes::DEPTH)
            ),
        ),
        Shape::Wedge => one(
            shapes::wedge(),
            format!(
                "wedge 50 mm along x, 25 mm wide at -x widening to 75 mm at +x, depth {} mm (not a \
                 thesis shape: for trying the model)",
                mm(shapes::DEPTH)
            ),
        ),
        Shape::Stadium => one(
            shapes::stadium(),
            format!(
                "box with rounded ends, {} mm wide, ends of {} segments, depth {} mm (not a \
                 thesis shape: for trying the model)",
                mm(shapes::STADIUM_WIDTH),
                shapes::STADIUM_SEGMENTS,
                mm(shapes::DEPTH)
            ),
        ),
        Shape::Obstacle => {
            let o = shapes::obstacle_box();
            let side = ObstacleBox::side();
            Ok(vec![
                Part {
                    suffix: "-box",
                    what: format!(
                        "box {} x {} x {} mm; with the post out, {:.1} mm^3 free",
                        mm(side),
                        mm(side),
                        mm(shapes::DEPTH),
                        o.free_volume() * 1e9
                    ),
                    mesh: o.cavity,
                },
                Part {
                    suffix: "-post",
                    what: format!(
                        "post {} x {} mm at the centre through the full depth (normals point \
                         out of the post, into the grains' space)",
                        mm(shapes::POST_SIDE),
                        mm(shapes::POST_SIDE)
                    ),
                    mesh: o.post,
                },
            ])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lone_part_takes_the_path_and_the_obstacles_parts_their_suffixes() {
        let cube = parts(Shape::Cube, &Parameters::default()).unwrap();
        assert_eq!(
            part_paths(&cube, Path::new("c.stl")),
            [PathBuf::from("c.stl")]
        );
        let obstacle = parts(Shape::Obstacle, &Parameters::default()).unwrap();
        for base in ["out/o.stl", "out/o.STL", "out/o"] {
            assert_eq!(
                part_paths(&obstacle, Path::new(base)),
                [
                    PathBuf::from("out/o-box.stl"),
                    PathBuf::from("out/o-post.stl")
                ],
                "{base}"
            );
        }
    }
}
