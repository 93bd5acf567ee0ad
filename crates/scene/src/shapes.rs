//! The thesis's chapter-4.2 cavities (fig. 4.12–4.14) as closed triangle meshes of equal volume,
//! and STL writers for them. Pure geometry: the writers take any [`std::io::Write`].
//!
//! Every shape has the seed cube's cavity volume [`VOLUME`] = 125 000 mm^3 (the 0.05 m cube),
//! is centred on the origin, and has the drive along x. The prisms (hour-glass, hexagon, the
//! obstacle's box and post) keep the cube's depth [`DEPTH`] = 0.05 m along z: the thesis says its
//! shapes "all have the same volume, depth and mass", so the front view (the x–y plane) is what
//! changes between them.
//!
//! A mesh is a list of triangles `[[f64; 3]; 3]` in metres: closed (every edge shared by exactly
//! two triangles), consistently oriented counter-clockwise seen from outside (normals point
//! out of the solid), no degenerate or duplicate triangles. [`check_closed`] tests that, and
//! [`volume`] gives the enclosed volume (positive for outward normals).
//!
//! The hour-glass (fig. 4.12 is not in the thesis's text) is read as: two trapezoids joined at a
//! neck, total length d2 along the drive x, width (along y) d1 at both ends x = ±d2/2 narrowing
//! linearly to d3 at the neck x = 0. Its front-view area is d2 (d1 + d3)/2 = VOLUME / DEPTH.

use std::collections::HashMap;
use std::fmt;
use std::io::{self, Write};

/// A triangle's three corners, m, counter-clockwise seen from outside.
pub type Triangle = [[f64; 3]; 3];

/// The seed cube's side, m.
pub const CUBE_SIDE: f64 = 0.05;
/// Every shape's depth along z (the prisms), m: the cube's.
pub const DEPTH: f64 = CUBE_SIDE;
/// Every cavity's volume, m^3: the seed cube's 125 000 mm^3.
pub const VOLUME: f64 = CUBE_SIDE * CUBE_SIDE * CUBE_SIDE;
/// Side of the obstacle's square post, m.
pub const POST_SIDE: f64 = 0.01;

/// A shape that cannot be built from the values asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeError(pub String);

impl fmt::Display for ShapeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ShapeError {}

/// Largest grid for [`cube_subdivided`]: 12 n^2 triangles, 480 000 at the limit.
pub const MAX_GRID: usize = 200;
/// Most subdivision levels for [`sphere`]: 20 * 4^s triangles, 327 680 at the limit.
pub const MAX_SPHERE_LEVELS: u32 = 7;

/// The seed cube: the 0.05 m box centred on the origin, 12 triangles.
pub fn cube() -> Vec<Triangle> {
    let h = CUBE_SIDE / 2.0;
    box_grid([h, h, h], 1)
}

/// The seed cube with each face split into an `n` x `n` grid of squares, two triangles each
/// (12 n^2 triangles, all coplanar on each face). `n` = 1 is [`cube`].
pub fn cube_subdivided(n: usize) -> Result<Vec<Triangle>, ShapeError> {
    if n == 0 || n > MAX_GRID {
        return Err(ShapeError(format!(
            "the cube's grid must be 1 to {MAX_GRID} squares per edge, not {n}"
        )));
    }
    let h = CUBE_SIDE / 2.0;
    Ok(box_grid([h, h, h], n))
}

/// An axis-aligned box of half-extents `half` centred on the origin, each face an `n` x `n` grid.
/// Grid coordinates come from one function of the integer index, so the faces meeting at an
/// edge share their vertices bit for bit and the corners are exactly ±half.
fn box_grid(half: [f64; 3], n: usize) -> Vec<Triangle> {
    let g = |axis: usize, i: usize| half[axis] * (((2 * i) as f64 - n as f64) / n as f64);
    let mut tris = Vec::with_capacity(12 * n * n);
    for a in 0..3 {
        for sign in [-1.0, 1.0] {
            // (u, v, a) right-handed: u x v points along +a; swapped for the face at -a
            let (mut u, mut v) = ((a + 1) % 3, (a + 2) % 3);
            if sign < 0.0 {
                std::mem::swap(&mut u, &mut v);
            }
            let point = |i: usize, j: usize| {
                let mut p = [0.0; 3];
                p[a] = sign * half[a];
                p[u] = g(u, i);
                p[v] = g(v, j);
                p
            };
            for i in 0..n {
                for j in 0..n {
                    let (p00, p10, p11, p01) = (
                        point(i, j),
                        point(i + 1, j),
                        point(i + 1, j + 1),
                        point(i, j + 1),
                    );
                    tris.push([p00, p10, p11]);
                    tris.push([p00, p11, p01]);
                }
            }
        }
    }
    tris
}

/// The hour-glass's front-view dimensions, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hourglass {
    /// Width (along y) at both ends x = ±d2/2.
    pub d1: f64,
    /// Length along the drive x.
    pub d2: f64,
    /// Width (along y) at the neck x = 0.
    pub d3: f64,
}

impl Hourglass {
    /// The dimensions for the ratios d1/d3 and d2/d3, scaled so that the prism of depth
    /// [`DEPTH`] has volume [`VOLUME`]: d2 (d1 + d3)/2 = VOLUME/DEPTH, so
    /// d3 = sqrt(2 VOLUME / (DEPTH (d2/d3) (d1/d3 + 1))). d1/d3 = 1 is a plain box, d1/d3 < 1 a
    /// barrel (widest at the neck); any positive pair gives a simple polygon.
    pub fn new(d1_over_d3: f64, d2_over_d3: f64) -> Result<Self, ShapeError> {
        for (name, r) in [("d1/d3", d1_over_d3), ("d2/d3", d2_over_d3)] {
            if !(r.is_finite() && r > 0.0) {
                return Err(ShapeError(format!(
                    "the hour-glass's {name} must be a positive number, not {r}"
                )));
            }
        }
        let area = VOLUME / DEPTH;
        let d3 = (2.0 * area / (d2_over_d3 * (d1_over_d3 + 1.0))).sqrt();
        let dims = Hourglass {
            d1: d1_over_d3 * d3,
            d2: d2_over_d3 * d3,
            d3,
        };
        // ratios so far apart that a dimension vanishes or overflows in f64
        if ![dims.d1, dims.d2, dims.d3]
            .iter()
            .all(|d| d.is_normal() && *d > 1e-9 && *d < 1e9)
        {
            return Err(ShapeError(format!(
                "d1/d3 = {d1_over_d3} and d2/d3 = {d2_over_d3} give no usable hour-glass \
                 (d1 = {:e} m, d2 = {:e} m, d3 = {:e} m)",
                dims.d1, dims.d2, dims.d3
            )));
        }
        Ok(dims)
    }

    /// The closed mesh: 20 triangles (each face of the front view split at the neck into two
    /// trapezoids of two triangles; 6 side walls of two).
    pub fn mesh(&self) -> Vec<Triangle> {
        let (x, y1, y3) = (self.d2 / 2.0, self.d1 / 2.0, self.d3 / 2.0);
        // counter-clockwise seen from +z, starting at the bottom-left corner
        let outline = [
            [-x, -y1],
            [0.0, -y3],
            [x, -y1],
            [x, y1],
            [0.0, y3],
            [-x, y1],
        ];
        // left trapezoid 0-1-4-5, right trapezoid 1-2-3-4, split along their diagonals
        let caps = [[0, 1, 4], [0, 4, 5], [1, 2, 3], [1, 3, 4]];
        prism(&outline, &caps, DEPTH)
    }
}

/// The hour-glass prism of fig. 4.12 (see [`Hourglass`]): 20 triangles, volume [`VOLUME`].
pub fn hourglass(d1_over_d3: f64, d2_over_d3: f64) -> Result<Vec<Triangle>, ShapeError> {
    Ok(Hourglass::new(d1_over_d3, d2_over_d3)?.mesh())
}

/// Circumradius of the regular hexagon whose prism of depth [`DEPTH`] has volume [`VOLUME`], m:
/// area (3 sqrt 3 / 2) R^2 = VOLUME / DEPTH.
pub fn hexagon_radius() -> f64 {
    (2.0 * VOLUME / DEPTH / (3.0 * 3f64.sqrt())).sqrt()
}

/// The hexagonal prism of fig. 4.14(C): a regular hexagon in the front view (x–y) extruded
/// [`DEPTH`] along z, with two flat sides across the drive axis (at x = ±R sqrt 3 / 2, so grains
/// driven along x hit flat walls) and corners at y = ±R. 20 triangles, volume [`VOLUME`].
pub fn hexagonal_prism() -> Vec<Triangle> {
    let r = hexagon_radius();
    let a = r * 3f64.sqrt() / 2.0; // the apothem
                                   // corners at 30°, 90°, ..., 330°: counter-clockwise seen from +z
    let outline = [
        [a, r / 2.0],
        [0.0, r],
        [-a, r / 2.0],
        [-a, -r / 2.0],
        [0.0, -r],
        [a, -r / 2.0],
    ];
    // the hexagon as two trapezoids either side of the diagonal 1-4 (x = 0): corners 0-1-4-5
    // and 1-2-3-4, two triangles each
    let caps = [[0, 1, 4], [0, 4, 5], [1, 2, 3], [1, 3, 4]];
    prism(&outline, &caps, DEPTH)
}

/// Cavities the thesis does not have, for trying a model on shapes it was never fitted to
/// (docs/model.md): each a prism of depth [`DEPTH`] and volume [`VOLUME`], driven along x.
///
/// An equilateral triangle in the front view with a flat side across the drive at the -x end
/// and a corner at the +x end (an asymmetric cavity: the grains meet a wall at one end and a
/// corner at the other). Side a from (sqrt 3 / 4) a^2 = VOLUME / DEPTH; 8 triangles.
pub fn triangular_prism() -> Vec<Triangle> {
    let a = (4.0 * VOLUME / DEPTH / 3f64.sqrt()).sqrt();
    let h = a * 3f64.sqrt() / 2.0;
    // centroid at the origin: the flat side at x = -h/3, the corner at x = 2h/3
    let outline = [
        [-h / 3.0, -a / 2.0],
        [2.0 * h / 3.0, 0.0],
        [-h / 3.0, a / 2.0],
    ];
    prism(&outline, &[[0, 1, 2]], DEPTH)
}

/// A wedge: 50 mm along the drive, the front view a trapezoid 25 mm wide (along y) at the -x
/// end widening linearly to 75 mm at the +x end (area 50 x 50 mm^2, the cube's); 12 triangles.
pub fn wedge() -> Vec<Triangle> {
    let x = CUBE_SIDE / 2.0;
    let (narrow, wide) = (CUBE_SIDE / 4.0, 3.0 * CUBE_SIDE / 4.0);
    let outline = [[-x, -narrow], [x, -wide], [x, wide], [-x, narrow]];
    prism(&outline, &[[0, 1, 2], [0, 2, 3]], DEPTH)
}

/// Segments of each rounded end of [`stadium`].
pub const STADIUM_SEGMENTS: usize = 12;
/// Width of [`stadium`] across the drive (twice its ends' radius), m.
pub const STADIUM_WIDTH: f64 = 0.04;

/// A box with rounded ends (a stadium in the front view): 40 mm wide, its ends half-circles of
/// radius 20 mm (each a polygon of [`STADIUM_SEGMENTS`] segments) joined by straight sides,
/// their length chosen so that the polygon's area is VOLUME / DEPTH exactly.
pub fn stadium() -> Vec<Triangle> {
    let r = STADIUM_WIDTH / 2.0;
    let n = STADIUM_SEGMENTS;
    let ends = n as f64 * r * r * (std::f64::consts::PI / n as f64).sin();
    let half = (VOLUME / DEPTH - ends) / (2.0 * r) / 2.0;
    // counter-clockwise from +z: the +x end from -90° to +90°, then the -x end
    let mut outline = Vec::with_capacity(2 * n + 2);
    for (centre, start) in [(half, -0.5), (-half, 0.5)] {
        for k in 0..=n {
            let a = std::f64::consts::PI * (start + k as f64 / n as f64);
            outline.push([centre + r * a.cos(), r * a.sin()]);
        }
    }
    // convex: a fan from the first corner
    let caps: Vec<[usize; 3]> = (1..outline.len() - 1).map(|k| [0, k, k + 1]).collect();
    prism(&outline, &caps, DEPTH)
}

/// A prism: the polygon `outline` (counter-clockwise seen from +z) triangulated by `caps`
/// (index triples, counter-clockwise from +z), extruded from z = -depth/2 to +depth/2.
fn prism(outline: &[[f64; 2]], caps: &[[usize; 3]], depth: f64) -> Vec<Triangle> {
    let h = depth / 2.0;
    let at = |i: usize, z: f64| [outline[i][0], outline[i][1], z];
    let mut tris = Vec::with_capacity(2 * caps.len() + 2 * outline.len());
    for &[a, b, c] in caps {
        tris.push([at(a, h), at(b, h), at(c, h)]);
        tris.push([at(a, -h), at(c, -h), at(b, -h)]);
    }
    for a in 0..outline.len() {
        let b = (a + 1) % outline.len();
        tris.push([at(a, -h), at(b, -h), at(b, h)]);
        tris.push([at(a, -h), at(b, h), at(a, h)]);
    }
    tris
}

/// The sphere of fig. 4.14(B): an icosphere, the icosahedron with each triangle split
/// `subdivisions` times into four (20 * 4^subdivisions triangles; 0 is the icosahedron), the
/// new vertices projected onto the sphere, then scaled so that the *polyhedron's* volume is
/// [`VOLUME`] (its circumradius is a little more than the ideal sphere's 31.02 mm).
pub fn sphere(subdivisions: u32) -> Result<Vec<Triangle>, ShapeError> {
    if subdivisions > MAX_SPHERE_LEVELS {
        return Err(ShapeError(format!(
            "the sphere takes 0 to {MAX_SPHERE_LEVELS} subdivisions, not {subdivisions}"
        )));
    }
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut vertices: Vec<[f64; 3]> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|&p| unit(p))
    .collect();
    let mut faces: Vec<[usize; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        // one vertex per edge, shared by the two triangles on it
        let mut midpoints: HashMap<(usize, usize), usize> = HashMap::new();
        let mut midpoint = |a: usize, b: usize, vertices: &mut Vec<[f64; 3]>| {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let (p, q) = (vertices[a], vertices[b]);
                vertices.push(unit([p[0] + q[0], p[1] + q[1], p[2] + q[2]]));
                vertices.len() - 1
            })
        };
        let mut finer = Vec::with_capacity(4 * faces.len());
        for &[a, b, c] in &faces {
            let ab = midpoint(a, b, &mut vertices);
            let bc = midpoint(b, c, &mut vertices);
            let ca = midpoint(c, a, &mut vertices);
            finer.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = finer;
    }
    let unit_mesh: Vec<Triangle> = faces
        .iter()
        .map(|&[a, b, c]| [vertices[a], vertices[b], vertices[c]])
        .collect();
    let s = (VOLUME / volume(&unit_mesh)).cbrt();
    Ok(unit_mesh
        .iter()
        .map(|t| t.map(|p| p.map(|c| c * s)))
        .collect())
}

fn unit(p: [f64; 3]) -> [f64; 3] {
    let n = dot(p, p).sqrt();
    p.map(|c| c / n)
}

/// The obstacle case of fig. 4.14(D): two closed meshes, each with outward normals.
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleBox {
    /// The box cavity: square front view of side [`ObstacleBox::side`], depth [`DEPTH`], 12
    /// triangles.
    pub cavity: Vec<Triangle>,
    /// The square post at the centre, side [`POST_SIDE`], spanning the full depth along z (its
    /// end faces lie in the cavity's front and back walls), 12 triangles. Grains live outside
    /// it: its normals point away from the post, into the grains' space.
    pub post: Vec<Triangle>,
}

impl ObstacleBox {
    /// The box's side in x and y, m, enlarged equally from the cube's so that the box's volume
    /// less the post's is [`VOLUME`]: (side^2 - POST_SIDE^2) DEPTH = VOLUME.
    pub fn side() -> f64 {
        (VOLUME / DEPTH + POST_SIDE * POST_SIDE).sqrt()
    }

    /// The grains' space: the box's volume less the post's, m^3.
    pub fn free_volume(&self) -> f64 {
        volume(&self.cavity) - volume(&self.post)
    }
}

/// The box with an obstacle of fig. 4.14(D): see [`ObstacleBox`].
pub fn obstacle_box() -> ObstacleBox {
    let (s, h) = (ObstacleBox::side() / 2.0, DEPTH / 2.0);
    let p = POST_SIDE / 2.0;
    ObstacleBox {
        cavity: box_grid([s, s, h], 1),
        post: box_grid([p, p, h], 1),
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// A triangle's unit normal (right-hand rule on its corners: outward for counter-clockwise seen
/// from outside); zero for a degenerate triangle.
pub fn normal(t: &Triangle) -> [f64; 3] {
    let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
    let len = dot(n, n).sqrt();
    if len > 0.0 {
        n.map(|c| c / len)
    } else {
        [0.0; 3]
    }
}

/// The signed volume a closed mesh encloses, m^3 (divergence theorem: the sum of the
/// tetrahedra from the origin to each triangle). Positive when the normals point outward.
pub fn volume(tris: &[Triangle]) -> f64 {
    tris.iter()
        .map(|t| dot(t[0], cross(t[1], t[2])))
        .sum::<f64>()
        / 6.0
}

/// The smallest box holding every vertex: (min, max), m.
pub fn bounding_box(tris: &[Triangle]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in tris.iter().flatten() {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

/// What makes a triangle list not a closed, consistently oriented mesh. Triangles are counted
/// from 0 in the order given.
#[derive(Debug, Clone, PartialEq)]
pub enum MeshDefect {
    /// No triangles at all.
    Empty,
    /// A triangle with a repeated corner or corners on one line (area about zero for its size).
    Degenerate { triangle: usize, corners: Triangle },
    /// Two triangles with the same three corners (in either orientation).
    Duplicate { first: usize, second: usize },
    /// An edge not shared by exactly two triangles: on the rim of a hole (1) or where more than
    /// two faces meet (3 or more).
    Edge {
        from: [f64; 3],
        to: [f64; 3],
        triangles: Vec<usize>,
    },
    /// Two triangles on an edge that run it the same way: one of them faces the wrong side.
    Orientation {
        from: [f64; 3],
        to: [f64; 3],
        triangles: [usize; 2],
    },
}

impl fmt::Display for MeshDefect {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshDefect::Empty => write!(f, "the mesh has no triangles"),
            MeshDefect::Degenerate { triangle, corners } => {
                write!(
                    f,
                    "triangle {triangle} is degenerate (no area): {corners:?}"
                )
            }
            MeshDefect::Duplicate { first, second } => {
                write!(f, "triangles {first} and {second} have the same corners")
            }
            MeshDefect::Edge {
                from,
                to,
                triangles,
            } => write!(
                f,
                "the edge {from:?} to {to:?} belongs to {} triangle(s) {triangles:?}, not 2: \
                 the mesh is not closed there",
                triangles.len()
            ),
            MeshDefect::Orientation {
                from,
                to,
                triangles,
            } => write!(
                f,
                "triangles {} and {} both run the edge {from:?} to {to:?} the same way: one \
                 faces the wrong side",
                triangles[0], triangles[1]
            ),
        }
    }
}

impl std::error::Error for MeshDefect {}

/// Checks that `tris` is a closed, consistently oriented mesh: no degenerate or duplicate
/// triangles, every edge shared by exactly two triangles, which run it in opposite directions.
/// Vertices are matched bit for bit. Outward (rather than inward) orientation is
/// [`volume`] > 0.
pub fn check_closed(tris: &[Triangle]) -> Result<(), MeshDefect> {
    if tris.is_empty() {
        return Err(MeshDefect::Empty);
    }
    type Key = [u64; 3];
    let key = |p: [f64; 3]| p.map(|c| (c + 0.0).to_bits()); // + 0.0: -0 and 0 are one point
    let mut seen: HashMap<[Key; 3], usize> = HashMap::new();
    let mut edges: HashMap<(Key, Key), Vec<(usize, bool)>> = HashMap::new();
    for (i, t) in tris.iter().enumerate() {
        let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
        let longest = (0..3)
            .map(|k| {
                let e = sub(t[(k + 1) % 3], t[k]);
                dot(e, e)
            })
            .fold(0.0, f64::max);
        let twice_area = dot(n, n).sqrt();
        if twice_area.is_nan() || twice_area <= 1e-12 * longest {
            return Err(MeshDefect::Degenerate {
                triangle: i,
                corners: *t,
            });
        }
        let mut corners = t.map(key);
        corners.sort();
        if let Some(&first) = seen.get(&corners) {
            return Err(MeshDefect::Duplicate { first, second: i });
        }
        seen.insert(corners, i);
        for k in 0..3 {
            let (a, b) = (key(t[k]), key(t[(k + 1) % 3]));
            let (lo, hi, forward) = if a < b { (a, b, true) } else { (b, a, false) };
            edges.entry((lo, hi)).or_default().push((i, forward));
        }
    }
    let point = |k: Key| k.map(f64::from_bits);
    // in a fixed order, so the defect reported does not depend on the hash
    let mut edges: Vec<_> = edges.into_iter().collect();
    edges.sort_by_key(|(_, uses)| uses.iter().map(|u| u.0).min());
    for ((lo, hi), uses) in edges {
        if uses.len() != 2 {
            return Err(MeshDefect::Edge {
                from: point(lo),
                to: point(hi),
                triangles: uses.iter().map(|u| u.0).collect(),
            });
        }
        if uses[0].1 == uses[1].1 {
            let (from, to) = if uses[0].1 { (lo, hi) } else { (hi, lo) };
            return Err(MeshDefect::Orientation {
                from: point(from),
                to: point(to),
                triangles: [uses[0].0, uses[1].0],
            });
        }
    }
    Ok(())
}

/// Writes `tris` as binary STL: an 80-byte header (`header`, cut or padded with zeros; it must
/// not begin with "solid", which readers take for ASCII, so such a header is prefixed with
/// "binary "), the triangle count, then per triangle the unit normal and the three corners as
/// little-endian f32 and a zero attribute word. Coordinates are written as given (m here): STL
/// has no units.
pub fn write_binary_stl(w: &mut impl Write, header: &str, tris: &[Triangle]) -> io::Result<()> {
    let count = u32::try_from(tris.len())
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "more than 2^32 triangles"))?;
    let mut head = [0u8; 80];
    let text = if header
        .trim_start()
        .to_ascii_lowercase()
        .starts_with("solid")
    {
        format!("binary {header}")
    } else {
        header.to_string()
    };
    let bytes = text.as_bytes();
    let n = bytes.len().min(80);
    head[..n].copy_from_slice(&bytes[..n]);
    w.write_all(&head)?;
    w.write_all(&count.to_le_bytes())?;
    let mut record = [0u8; 50];
    for t in tris {
        let values = std::iter::once(normal(t))
            .chain(t.iter().copied())
            .flatten();
        for (k, v) in values.enumerate() {
            record[4 * k..4 * k + 4].copy_from_slice(&(v as f32).to_le_bytes());
        }
        w.write_all(&record)?;
    }
    Ok(())
}

/// Writes `tris` as ASCII STL (`solid NAME` ... `endsolid NAME`), each number in the shortest
/// form that reads back as the same f64.
pub fn write_ascii_stl(w: &mut impl Write, name: &str, tris: &[Triangle]) -> io::Result<()> {
    let name: String = name
        .chars()
        .map(|c| if c.is_whitespace() { '_' } else { c })
        .collect();
    writeln!(w, "solid {name}")?;
    for t in tris {
        let [nx, ny, nz] = normal(t);
        writeln!(w, "  facet normal {nx:e} {ny:e} {nz:e}")?;
        writeln!(w, "    outer loop")?;
        for [x, y, z] in t {
            writeln!(w, "      vertex {x:e} {y:e} {z:e}")?;
        }
        writeln!(w, "    endloop")?;
        writeln!(w, "  endfacet")?;
    }
    writeln!(w, "endsolid {name}")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every shape under test, by name.
    fn all() -> Vec<(String, Vec<Triangle>)> {
        let mut v = vec![
            ("cube".to_string(), cube()),
            ("cube-subdivided-8".into(), cube_subdivided(8).unwrap()),
            ("cube-subdivided-5".into(), cube_subdivided(5).unwrap()),
            ("hourglass-1".into(), hourglass(1.0, 2.0).unwrap()),
            ("hourglass-2".into(), hourglass(2.0, 2.0).unwrap()),
            ("hourglass-barrel".into(), hourglass(0.5, 1.3).unwrap()),
            ("hexagon".into(), hexagonal_prism()),
            ("triangle".into(), triangular_prism()),
            ("wedge".into(), wedge()),
            ("stadium".into(), stadium()),
        ];
        for s in 0..=4 {
            v.push((format!("sphere-{s}"), sphere(s).unwrap()));
        }
        let o = obstacle_box();
        v.push(("obstacle-box".into(), o.cavity));
        v.push(("obstacle-post".into(), o.post));
        v
    }

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs()
    }

    #[test]
    fn shapes_are_closed_and_consistently_oriented() {
        for (name, m) in all() {
            check_closed(&m).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }

    #[test]
    fn shapes_have_the_cube_volume() {
        for (name, m) in all() {
            if name.starts_with("obstacle") {
                continue;
            }
            let v = volume(&m);
            assert!(close(v, VOLUME, 1e-9), "{name}: {v} m^3");
        }
        assert!(close(VOLUME, 125_000e-9, 1e-12));
    }

    #[test]
    fn shapes_obstacle_leaves_the_cube_volume_free() {
        let o = obstacle_box();
        assert!(close(o.free_volume(), VOLUME, 1e-9), "{}", o.free_volume());
        assert!(close(volume(&o.post), POST_SIDE * POST_SIDE * DEPTH, 1e-9));
        // enlarged equally in x and y, same depth; the post spans it and sits at the centre
        let (lo, hi) = bounding_box(&o.cavity);
        let side = ObstacleBox::side();
        assert!(close(hi[0] - lo[0], side, 1e-12) && close(hi[1] - lo[1], side, 1e-12));
        assert!(close(hi[2] - lo[2], DEPTH, 1e-12));
        assert!((side - 0.050990195).abs() < 1e-9, "{side}");
        let (plo, phi) = bounding_box(&o.post);
        assert_eq!((plo[2], phi[2]), (lo[2], hi[2]));
        for k in 0..2 {
            assert!(close(phi[k] - plo[k], POST_SIDE, 1e-12));
            assert!((phi[k] + plo[k]).abs() < 1e-15);
        }
    }

    /// Outward normals: the volume is positive, and for the convex shapes every triangle faces
    /// away from the centre (the hour-glass with d1 > d3 is not convex; its positive volume and
    /// consistent orientation say the same).
    #[test]
    fn shapes_normals_point_outward() {
        for (name, m) in all() {
            assert!(volume(&m) > 0.0, "{name}");
            if name == "hourglass-2" {
                continue;
            }
            for (i, t) in m.iter().enumerate() {
                let c = [0, 1, 2].map(|k| (t[0][k] + t[1][k] + t[2][k]) / 3.0);
                assert!(dot(normal(t), c) > 0.0, "{name}: triangle {i} faces inward");
            }
        }
        // the hour-glass's four slanted walls (two triangles each) face away from the axis
        let m = hourglass(2.0, 2.0).unwrap();
        let neck: Vec<_> = m
            .iter()
            .filter(|t| t.iter().any(|p| p[0] == 0.0) && normal(t)[2] == 0.0)
            .collect();
        assert_eq!(neck.len(), 8);
        for t in neck {
            let c = (t[0][1] + t[1][1] + t[2][1]) / 3.0;
            assert!(normal(t)[1] * c > 0.0, "{t:?}");
            assert!(normal(t)[0].abs() > 0.1, "{t:?}");
        }
    }

    #[test]
    fn shapes_triangle_counts_and_dimensions() {
        assert_eq!(cube().len(), 12);
        assert_eq!(cube_subdivided(1).unwrap(), cube());
        assert_eq!(cube_subdivided(8).unwrap().len(), 768);
        assert_eq!(hourglass(1.0, 2.0).unwrap().len(), 20);
        assert_eq!(hexagonal_prism().len(), 20);
        assert_eq!(sphere(3).unwrap().len(), 1280);
        let (lo, hi) = bounding_box(&cube_subdivided(7).unwrap());
        assert_eq!((lo, hi), ([-0.025; 3], [0.025; 3]));

        let h1 = Hourglass::new(1.0, 2.0).unwrap();
        assert!((h1.d3 - 0.0353553).abs() < 1e-7 && (h1.d2 - 0.0707107).abs() < 1e-7);
        assert_eq!(h1.d1, h1.d3);
        let h2 = Hourglass::new(2.0, 2.0).unwrap();
        assert!((h2.d3 - 0.0288675).abs() < 1e-7, "{h2:?}");
        assert!(close(h2.d1, 2.0 * h2.d3, 1e-15) && close(h2.d2, 2.0 * h2.d3, 1e-15));
        let (lo, hi) = bounding_box(&hourglass(2.0, 2.0).unwrap());
        assert!(close(hi[0] - lo[0], h2.d2, 1e-15) && close(hi[1] - lo[1], h2.d1, 1e-15));
        assert!(close(hi[2] - lo[2], DEPTH, 1e-15));

        // hexagon: flat sides across x at the apothem, corners on y
        let r = hexagon_radius();
        let (lo, hi) = bounding_box(&hexagonal_prism());
        assert!(close(hi[0], r * 3f64.sqrt() / 2.0, 1e-12) && close(-lo[0], hi[0], 1e-12));
        assert!(close(hi[1], r, 1e-12) && close(hi[2] - lo[2], DEPTH, 1e-15));
        let flat: Vec<_> = hexagonal_prism()
            .into_iter()
            .filter(|t| normal(t)[0] > 1.0 - 1e-12)
            .collect();
        assert_eq!(flat.len(), 2);

        // sphere: between the ideal sphere's radius and a little more
        let ideal = (3.0 * VOLUME / (4.0 * std::f64::consts::PI)).cbrt();
        let s = sphere(3).unwrap();
        let far = s
            .iter()
            .flatten()
            .map(|p| dot(*p, *p).sqrt())
            .fold(0.0, f64::max);
        assert!(far > ideal && far < 1.01 * ideal, "{far} vs {ideal}");
    }

    #[test]
    fn shapes_reject_bad_values() {
        assert!(cube_subdivided(0).is_err());
        assert!(cube_subdivided(MAX_GRID + 1).is_err());
        assert!(sphere(MAX_SPHERE_LEVELS + 1).is_err());
        for (a, b) in [
            (0.0, 2.0),
            (-1.0, 2.0),
            (2.0, 0.0),
            (f64::NAN, 2.0),
            (2.0, f64::INFINITY),
            (1e300, 1e300),
        ] {
            let e = hourglass(a, b).unwrap_err();
            assert!(!e.0.is_empty());
        }
    }

    #[test]
    fn shapes_check_finds_defects() {
        let c = cube();
        assert!(matches!(check_closed(&[]), Err(MeshDefect::Empty)));
        assert!(matches!(
            check_closed(&c[1..]),
            Err(MeshDefect::Edge { .. })
        ));
        let mut flipped = c.clone();
        flipped[3].swap(1, 2);
        assert!(matches!(
            check_closed(&flipped),
            Err(MeshDefect::Orientation { .. })
        ));
        let mut dup = c.clone();
        dup.push(c[0]);
        assert!(matches!(
            check_closed(&dup),
            Err(MeshDefect::Duplicate {
                first: 0,
                second: 12
            })
        ));
        let mut flat = c.clone();
        flat[5][2] = flat[5][1];
        assert!(matches!(
            check_closed(&flat),
            Err(MeshDefect::Degenerate { triangle: 5, .. })
        ));
        // inward normals are consistent but have negative volume
        let inward: Vec<Triangle> = c.iter().map(|t| [t[0], t[2], t[1]]).collect();
        assert!(check_closed(&inward).is_ok() && volume(&inward) < 0.0);
    }

    #[test]
    fn shapes_stl_writers() {
        let m = hourglass(2.0, 2.0).unwrap();
        let mut bin = Vec::new();
        write_binary_stl(&mut bin, "solid-looking header", &m).unwrap();
        assert_eq!(bin.len(), 84 + 50 * m.len());
        assert!(bin.starts_with(b"binary solid"));
        assert_eq!(u32::from_le_bytes(bin[80..84].try_into().unwrap()), 20);
        let f = |o: usize| f32::from_le_bytes(bin[o..o + 4].try_into().unwrap()) as f64;
        let n = normal(&m[0]);
        for k in 0..3 {
            assert_eq!(f(84 + 4 * k), n[k] as f32 as f64);
            assert_eq!(f(84 + 12 + 4 * k), m[0][0][k] as f32 as f64);
        }
        let mut ascii = Vec::new();
        write_ascii_stl(&mut ascii, "hour glass", &m).unwrap();
        let text = String::from_utf8(ascii).unwrap();
        assert!(text.starts_with("solid hour_glass\n") && text.ends_with("endsolid hour_glass\n"));
        assert_eq!(text.matches("facet normal").count(), 20);
        // the numbers read back exactly
        let vertices: Vec<f64> = text
            .lines()
            .filter_map(|l| l.trim().strip_prefix("vertex "))
            .flat_map(|l| l.split(' ').map(|x| x.parse::<f64>().unwrap()))
            .collect();
        let flat: Vec<f64> = m.iter().flatten().flatten().copied().collect();
        assert_eq!(vertices, flat);
    }
}
