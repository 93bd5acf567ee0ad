//! A triangulated surface made ready for contact: welded, checked (closed, manifold, no
//! degenerate or repeated triangles), oriented towards the grains, and its features numbered:
//! coplanar triangles form a patch (one contact, one history), edges and corners where the
//! surface bends are features of their own.

use std::collections::HashMap;

use crate::triangle::solid_angle;
use crate::Vec3;

/// What side of a surface the grains are on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// A closed surface with the grains inside (a cavity; inner shells are obstacles in it).
    Inside,
    /// A closed surface with the grains outside (an obstacle).
    Outside,
    /// An open sheet the grains meet from either side (a zero-thickness wall).
    Both,
}

/// Why a set of triangles is not a surface grains can be kept by. Locations are in the
/// mesh's own units (before `scale`), as the user's CAD shows them.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceError {
    pub kind: SurfaceErrorKind,
    pub message: String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SurfaceErrorKind {
    Empty,
    NotFinite,
    Degenerate,
    Duplicate,
    NonManifold,
    /// Some edge has one triangle: the surface encloses nothing.
    Open,
    NonOrientable,
}

impl std::fmt::Display for SurfaceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

fn fail(kind: SurfaceErrorKind, message: String) -> SurfaceError {
    SurfaceError { kind, message }
}

/// One triangle as the contact search needs it.
#[derive(Clone, Debug, PartialEq)]
pub struct Facet {
    pub corners: [Vec3; 3],
    /// Unit normal towards the grains (for `Side::Both`, towards one side).
    pub normal: Vec3,
    /// Edge k (corners k, k+1) and corner k, as indices into the surface's edges and vertices.
    pub edges: [u32; 3],
    pub vertices: [u32; 3],
    pub patch: u32,
}

/// A feature shared by several facets: an edge or a corner.
#[derive(Clone, Debug, PartialEq)]
pub struct Shared {
    /// Facets that have it.
    pub valence: u32,
    /// The patch of all its facets when they are coplanar (then it is part of that face), else None.
    pub flat: Option<u32>,
    /// The lowest facet that has it: its wall takes the feature's forces.
    pub first_facet: u32,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    pub side: Side,
    pub facets: Vec<Facet>,
    pub edges: Vec<Shared>,
    pub vertices: Vec<Shared>,
    pub points: Vec<Vec3>,
    pub patches: u32,
    /// Vertices of each patch, sorted (to tell which features touch: history carries over).
    pub patch_vertices: Vec<Vec<u32>>,
    /// Triangles flipped to agree with their neighbours' orientation.
    pub flipped: usize,
    /// Enclosed volume, m^3 (0 for a sheet).
    pub volume: f64,
}

/// Two unit normals this close are one plane's.
const COPLANAR: f64 = 1e-9;

fn at(p: &Vec3, unit: f64) -> String {
    format!("({}, {}, {})", p[0] / unit, p[1] / unit, p[2] / unit)
}

impl Surface {
    /// From triangles in m; `unit` (m per mesh unit) only prints locations in the mesh's units.
    /// `closed` says whether the surface must enclose a volume (a cavity, an obstacle).
    pub fn new(triangles: &[[Vec3; 3]], side: Side, unit: f64) -> Result<Surface, SurfaceError> {
        if triangles.is_empty() {
            return Err(fail(SurfaceErrorKind::Empty, "holds no triangles".into()));
        }
        // weld corners with identical coordinates
        let mut index: HashMap<[u64; 3], u32> = HashMap::new();
        let mut points = Vec::new();
        let mut tris: Vec<[u32; 3]> = Vec::with_capacity(triangles.len());
        for t in triangles {
            let mut ids = [0u32; 3];
            for (k, p) in t.iter().enumerate() {
                if !(p[0].is_finite() && p[1].is_finite() && p[2].is_finite()) {
                    return Err(fail(
                        SurfaceErrorKind::NotFinite,
                        format!(
                            "triangle {} has a corner that is not a finite number",
                            tris.len()
                        ),
                    ));
                }
                let key = [p[0].to_bits(), p[1].to_bits(), p[2].to_bits()];
                ids[k] = *index.entry(key).or_insert_with(|| {
                    points.push(*p);
                    (points.len() - 1) as u32
                });
            }
            tris.push(ids);
        }
        let extent = {
            let (lo, hi) = bounds_of(&points);
            (hi - lo).norm()
        };
        for (i, t) in tris.iter().enumerate() {
            let [a, b, c] = t.map(|v| points[v as usize]);
            let area2 = (b - a).cross(&(c - a)).norm();
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || area2 <= 1e-12 * extent * extent {
                return Err(fail(SurfaceErrorKind::Degenerate, format!(
                    "triangle {i} is degenerate (no area): corners {}, {}, {}; remove it or re-export the mesh",
                    at(&a, unit),
                    at(&b, unit),
                    at(&c, unit)
                )));
            }
        }
        let mut seen: HashMap<[u32; 3], usize> = HashMap::new();
        for (i, t) in tris.iter().enumerate() {
            let mut key = *t;
            key.sort_unstable();
            if let Some(first) = seen.insert(key, i) {
                return Err(fail(SurfaceErrorKind::Duplicate, format!(
                    "triangles {first} and {i} are the same triangle (corners {}, {}, {}): remove the duplicate",
                    at(&points[t[0] as usize], unit),
                    at(&points[t[1] as usize], unit),
                    at(&points[t[2] as usize], unit)
                )));
            }
        }
        // edges and the triangles on each
        let mut edge_of: HashMap<(u32, u32), u32> = HashMap::new();
        let mut edge_tris: Vec<Vec<u32>> = Vec::new();
        let mut tri_edges = vec![[0u32; 3]; tris.len()];
        for (i, t) in tris.iter().enumerate() {
            for k in 0..3 {
                let (u, v) = (t[k], t[(k + 1) % 3]);
                let key = (u.min(v), u.max(v));
                let e = *edge_of.entry(key).or_insert_with(|| {
                    edge_tris.push(Vec::new());
                    (edge_tris.len() - 1) as u32
                });
                edge_tris[e as usize].push(i as u32);
                tri_edges[i][k] = e;
            }
        }
        let edge_ends: Vec<(u32, u32)> = {
            let mut ends = vec![(0, 0); edge_tris.len()];
            for (&key, &e) in &edge_of {
                ends[e as usize] = key;
            }
            ends
        };
        let describe_edge = |e: usize| {
            let (u, v) = edge_ends[e];
            format!(
                "{}-{}",
                at(&points[u as usize], unit),
                at(&points[v as usize], unit)
            )
        };
        if let Some(e) = edge_tris.iter().position(|t| t.len() > 2) {
            return Err(fail(SurfaceErrorKind::NonManifold, format!(
                "the edge {} is shared by {} triangles ({:?}); a surface edge has two: split the mesh into separate bodies",
                describe_edge(e),
                edge_tris[e].len(),
                edge_tris[e]
            )));
        }
        let open: Vec<usize> = (0..edge_tris.len())
            .filter(|&e| edge_tris[e].len() == 1)
            .collect();
        if side != Side::Both && !open.is_empty() {
            return Err(fail(SurfaceErrorKind::Open, format!(
                "is not closed: {} edges belong to one triangle only, e.g. the edge {} of triangle {}: grains would leak \
                 through the hole there; close the mesh (or use it as an open sheet among container.obstacles)",
                open.len(),
                describe_edge(open[0]),
                edge_tris[open[0]][0]
            )));
        }
        // orient each connected shell consistently: neighbours run a shared edge in opposite directions
        let mut flip = vec![None::<bool>; tris.len()];
        let mut shells: Vec<Vec<u32>> = Vec::new();
        for start in 0..tris.len() {
            if flip[start].is_some() {
                continue;
            }
            flip[start] = Some(false);
            let mut shell = vec![start as u32];
            let mut stack = vec![start];
            while let Some(i) = stack.pop() {
                let fi = flip[i].unwrap_or(false);
                for k in 0..3 {
                    let e = tri_edges[i][k] as usize;
                    for &j in &edge_tris[e] {
                        let j = j as usize;
                        if j == i {
                            continue;
                        }
                        let forward = |t: usize, f: bool| {
                            let tr = tris[t];
                            let kk = (0..3).find(|&m| tri_edges[t][m] as usize == e).unwrap_or(0);
                            let dir = (tr[kk], tr[(kk + 1) % 3]);
                            if f {
                                (dir.1, dir.0)
                            } else {
                                dir
                            }
                        };
                        let (di, dj) = (forward(i, fi), forward(j, false));
                        // j must run the edge opposite to i
                        let want = di == dj;
                        match flip[j] {
                            None => {
                                flip[j] = Some(want);
                                shell.push(j as u32);
                                stack.push(j);
                            }
                            Some(f) if f != want => {
                                return Err(fail(SurfaceErrorKind::NonOrientable, format!(
                                    "cannot be oriented (a Moebius-like strip): triangles {i} and {j} disagree across the edge {}",
                                    describe_edge(e)
                                )));
                            }
                            Some(_) => {}
                        }
                    }
                }
            }
            shells.push(shell);
        }
        let mut flipped = 0;
        for (i, t) in tris.iter_mut().enumerate() {
            if flip[i] == Some(true) {
                t.swap(1, 2);
                flipped += 1;
            }
        }
        // each closed shell's sign: a shell inside an odd number of others bounds a hole
        let signed_volume = |shell: &[u32]| -> f64 {
            shell
                .iter()
                .map(|&i| {
                    let [a, b, c] = tris[i as usize].map(|v| points[v as usize]);
                    a.dot(&b.cross(&c)) / 6.0
                })
                .sum()
        };
        let mut volume = 0.0;
        if side != Side::Both {
            let winding = |p: &Vec3, shell: &[u32]| -> f64 {
                shell
                    .iter()
                    .map(|&i| {
                        let [a, b, c] = tris[i as usize].map(|v| points[v as usize]);
                        solid_angle(p, &a, &b, &c)
                    })
                    .sum::<f64>()
                    / (4.0 * std::f64::consts::PI)
            };
            let mut turn = Vec::new();
            for (s, shell) in shells.iter().enumerate() {
                let probe = points[tris[shell[0] as usize][0] as usize];
                let depth = shells
                    .iter()
                    .enumerate()
                    .filter(|&(o, other)| o != s && winding(&probe, other).abs() > 0.5)
                    .count();
                let v = signed_volume(shell);
                // outward normals have positive volume; the grains' side decides which we want
                let grains_outside = (side == Side::Outside) != (depth % 2 == 1);
                turn.push((v > 0.0) != grains_outside);
                volume += if depth % 2 == 0 { v.abs() } else { -v.abs() };
            }
            for (shell, turn) in shells.iter().zip(turn) {
                if turn {
                    for &i in shell {
                        tris[i as usize].swap(1, 2);
                    }
                }
            }
        }
        let normal_of = |t: &[u32; 3]| {
            let [a, b, c] = t.map(|v| points[v as usize]);
            (b - a).cross(&(c - a)).normalize()
        };
        let normals: Vec<Vec3> = tris.iter().map(normal_of).collect();
        // after flips, corner order may have changed: recompute edge slots
        for (i, t) in tris.iter().enumerate() {
            for k in 0..3 {
                let (u, v) = (t[k], t[(k + 1) % 3]);
                tri_edges[i][k] = edge_of[&(u.min(v), u.max(v))];
            }
        }
        // patches: triangles joined across edges where the surface does not bend
        let mut parent: Vec<u32> = (0..tris.len() as u32).collect();
        fn root(parent: &mut [u32], mut i: u32) -> u32 {
            while parent[i as usize] != i {
                parent[i as usize] = parent[parent[i as usize] as usize];
                i = parent[i as usize];
            }
            i
        }
        let flat_edge = |e: usize| {
            let t = &edge_tris[e];
            t.len() == 2 && normals[t[0] as usize].dot(&normals[t[1] as usize]) > 1.0 - COPLANAR
        };
        for (e, t) in edge_tris.iter().enumerate() {
            if flat_edge(e) {
                let (a, b) = (root(&mut parent, t[0]), root(&mut parent, t[1]));
                parent[a.max(b) as usize] = a.min(b);
            }
        }
        let mut patch_of_root: HashMap<u32, u32> = HashMap::new();
        let mut patch = vec![0u32; tris.len()];
        for (i, p) in patch.iter_mut().enumerate() {
            let r = root(&mut parent, i as u32);
            let next = patch_of_root.len() as u32;
            *p = *patch_of_root.entry(r).or_insert(next);
        }
        let patches = patch_of_root.len() as u32;
        let mut patch_vertices = vec![Vec::new(); patches as usize];
        for (i, t) in tris.iter().enumerate() {
            patch_vertices[patch[i] as usize].extend_from_slice(t);
        }
        for v in &mut patch_vertices {
            v.sort_unstable();
            v.dedup();
        }
        let edges: Vec<Shared> = (0..edge_tris.len())
            .map(|e| {
                let t = &edge_tris[e];
                Shared {
                    valence: t.len() as u32,
                    flat: flat_edge(e).then(|| patch[t[0] as usize]),
                    first_facet: *t.iter().min().unwrap_or(&0),
                }
            })
            .collect();
        let mut vertex_tris: Vec<Vec<u32>> = vec![Vec::new(); points.len()];
        for (i, t) in tris.iter().enumerate() {
            for &v in t {
                vertex_tris[v as usize].push(i as u32);
            }
        }
        let vertices: Vec<Shared> = vertex_tris
            .iter()
            .map(|t| {
                let p = patch[t[0] as usize];
                // a corner inside one patch, away from its rim, is part of the face
                let interior = t.iter().all(|&i| patch[i as usize] == p)
                    && t.iter().all(|&i| {
                        tri_edges[i as usize]
                            .iter()
                            .all(|&e| edges[e as usize].valence == 2)
                    });
                Shared {
                    valence: t.len() as u32,
                    flat: interior.then_some(p),
                    first_facet: *t.iter().min().unwrap_or(&0),
                }
            })
            .collect();
        let facets = tris
            .iter()
            .enumerate()
            .map(|(i, t)| Facet {
                corners: t.map(|v| points[v as usize]),
                normal: normals[i],
                edges: tri_edges[i],
                vertices: *t,
                patch: patch[i],
            })
            .collect();
        Ok(Surface {
            side,
            facets,
            edges,
            vertices,
            points,
            patches,
            patch_vertices,
            flipped,
            volume,
        })
    }

    /// Whether `p` is enclosed (a closed surface only): its winding number is odd.
    pub fn encloses(&self, p: &Vec3) -> bool {
        let w: f64 = self
            .facets
            .iter()
            .map(|f| solid_angle(p, &f.corners[0], &f.corners[1], &f.corners[2]))
            .sum::<f64>()
            / (4.0 * std::f64::consts::PI);
        (w.abs().round() as i64) % 2 == 1
    }

    pub fn bounds(&self) -> (Vec3, Vec3) {
        bounds_of(&self.points)
    }
}

/// Corners of the axis-aligned box holding `points`.
pub fn bounds_of<'a>(points: impl IntoIterator<Item = &'a Vec3>) -> (Vec3, Vec3) {
    points.into_iter().fold(
        (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.inf(p), hi.sup(p)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vectors(t: &[crate::shapes::Triangle], scale: f64) -> Vec<[Vec3; 3]> {
        t.iter().map(|t| t.map(|p| Vec3::from(p) * scale)).collect()
    }

    fn cube(n: usize) -> Vec<[Vec3; 3]> {
        vectors(&crate::shapes::cube_subdivided(n).unwrap(), 1.0)
    }

    #[test]
    fn a_cube_has_six_patches_inward_normals_and_its_volume() {
        for n in [1, 4] {
            let s = Surface::new(&cube(n), Side::Inside, 1e-3).unwrap();
            assert_eq!(s.facets.len(), 12 * n * n);
            assert_eq!(s.patches, 6);
            assert!((s.volume - 0.05f64.powi(3)).abs() < 1e-15);
            for f in &s.facets {
                let centroid = (f.corners[0] + f.corners[1] + f.corners[2]) / 3.0;
                assert!(
                    f.normal.dot(&centroid) < 0.0,
                    "normal points out of the cavity"
                );
            }
            let flat_edges = s.edges.iter().filter(|e| e.flat.is_some()).count();
            assert_eq!(s.edges.len() - flat_edges, 12 * n, "the cube's bent edges");
            assert!(s.encloses(&Vec3::new(0.01, 0.02, -0.02)));
            assert!(!s.encloses(&Vec3::new(0.03, 0.0, 0.0)));
            let obstacle = Surface::new(&cube(n), Side::Outside, 1e-3).unwrap();
            let f = &obstacle.facets[0];
            assert!(f.normal.dot(&(f.corners[0] + f.corners[1] + f.corners[2])) > 0.0);
        }
    }

    #[test]
    fn inconsistent_orientation_is_repaired_and_counted() {
        let mut t = cube(1);
        t[3].swap(0, 1);
        t[7].swap(1, 2);
        let s = Surface::new(&t, Side::Inside, 1e-3).unwrap();
        assert_eq!(s.flipped.min(12 - s.flipped), 2);
        assert!((s.volume - 0.05f64.powi(3)).abs() < 1e-15);
    }

    #[test]
    fn broken_meshes_say_what_is_wrong_and_where() {
        let mut holed = cube(1);
        holed.remove(5);
        let err = Surface::new(&holed, Side::Inside, 1e-3)
            .unwrap_err()
            .message;
        assert!(
            err.contains("is not closed") && err.contains("25, "),
            "{err}"
        );
        let mut twice = cube(1);
        twice.push(twice[2]);
        let err = Surface::new(&twice, Side::Inside, 1e-3)
            .unwrap_err()
            .message;
        assert!(err.contains("triangles 2 and 12 are the same"), "{err}");
        let mut flat = cube(1);
        flat[4][2] = flat[4][1];
        let err = Surface::new(&flat, Side::Inside, 1e-3).unwrap_err().message;
        assert!(err.contains("triangle 4 is degenerate"), "{err}");
        // a sheet may be open
        let sheet = &cube(1)[..2];
        let s = Surface::new(sheet, Side::Both, 1e-3).unwrap();
        assert_eq!((s.patches, s.volume), (1, 0.0));
    }

    #[test]
    fn a_cavity_with_an_inner_shell_has_the_volume_between() {
        let mut t = cube(1);
        t.extend(vectors(&crate::shapes::cube(), 0.2));
        let s = Surface::new(&t, Side::Inside, 1e-3).unwrap();
        assert!((s.volume - (0.05f64.powi(3) - 0.01f64.powi(3))).abs() < 1e-15);
        // the inner shell's normals point away from its centre, into the cavity
        let inner = &s.facets[12];
        let centroid = (inner.corners[0] + inner.corners[1] + inner.corners[2]) / 3.0;
        assert!(inner.normal.dot(&centroid) > 0.0);
        assert!(s.encloses(&Vec3::new(0.02, 0.0, 0.0)));
        assert!(!s.encloses(&Vec3::new(0.001, 0.0, 0.0)));
    }
}
