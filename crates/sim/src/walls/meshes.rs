//! Walls from triangle meshes, optionally inside an analytic box: a grid of cells finds the
//! facets near a centre, and each contact feature (a face patch, a bent edge, a corner) is
//! counted once however many triangles share it, and once across meshes.

use std::cell::RefCell;

use super::planes::{BoxPlanes, FACES, NAMES};
use super::surface::{bounds_of as point_bounds, Side};
use super::triangle::{closest_point, crossing, segment_crosses, Feature};
use super::{Cuboid, NamedSurface, Outline, Touch, WallId, WallInfo, Walls};
use crate::Vec3;

/// A facet as the search needs it, with global keys for its features.
#[derive(Clone, Debug, PartialEq)]
struct Facet {
    corners: [Vec3; 3],
    normal: Vec3,
    two_sided: bool,
    wall: WallId,
    patch_key: u32,
    edge_keys: [u32; 3],
    vertex_keys: [u32; 3],
}

/// What the search reads first, packed: a facet's plane, and the planes through its edges
/// (normal to it, facing in) that tell whether a centre projects inside it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Planes {
    normal: Vec3,
    offset: f64,
    edges: [Vec3; 3],
    edge_offsets: [f64; 3],
}

impl Planes {
    fn of(corners: &[Vec3; 3], normal: &Vec3) -> Planes {
        let mut edges = [Vec3::zeros(); 3];
        let mut edge_offsets = [0.0; 3];
        // corners run counter-clockwise about the normal whichever way it points
        let turn = (corners[1] - corners[0])
            .cross(&(corners[2] - corners[0]))
            .dot(normal)
            .signum();
        for k in 0..3 {
            let (a, b) = (corners[k], corners[(k + 1) % 3]);
            let m = normal.cross(&(b - a)) * turn;
            edges[k] = m;
            edge_offsets[k] = m.dot(&a);
        }
        Planes {
            normal: *normal,
            offset: normal.dot(&corners[0]),
            edges,
            edge_offsets,
        }
    }

    #[inline(always)]
    fn projects_inside(&self, x: &Vec3) -> bool {
        (0..3).all(|k| self.edges[k].dot(x) >= self.edge_offsets[k])
    }
}

/// A patch, edge or corner: one contact identity.
#[derive(Clone, Debug, PartialEq)]
struct FeatureInfo {
    /// Facets sharing it (a contact with it counts when all of them see it as their closest).
    valence: u32,
    /// For a flat edge or corner, the key of the patch it belongs to.
    flat: Option<u32>,
    wall: WallId,
    /// Global corner ids it touches, sorted.
    corners: Vec<u32>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct MeshWalls {
    planes: Option<BoxPlanes>,
    facets: Vec<Facet>,
    features: Vec<FeatureInfo>,
    infos: Vec<WallInfo>,
    surfaces: Vec<NamedSurface>,
    /// Each facet's planes, by facet index.
    planes_of: Vec<Planes>,
    /// Sheets' facets (grains on either side never touch across them).
    sheets: Vec<u32>,
    grid: Grid,
    /// Per grid cell: whether its centre lies in the free volume.
    free_cell: Vec<bool>,
}

#[derive(Clone, Debug, PartialEq)]
struct Grid {
    origin: Vec3,
    cell: f64,
    inverse_cell: f64,
    margin: f64,
    dims: [usize; 3],
    /// Facets of cell c: `items[starts[c]..starts[c + 1]]`.
    starts: Vec<u32>,
    items: Vec<u32>,
}

impl Grid {
    /// Cells about `cell` wide over `lo..hi`; a facet is listed in every cell within `margin` of its box.
    fn new(facets: &[Facet], lo: Vec3, hi: Vec3, margin: f64) -> Grid {
        let origin = lo - Vec3::repeat(margin);
        let span = hi - lo + Vec3::repeat(2.0 * margin);
        // a few thousand cells at most, about two margins wide
        let mut cell = (2.0 * margin).max(span.max() / 64.0);
        let cells = |c: f64| span.map(|s| ((s / c).ceil() as usize).max(1));
        while cells(cell).iter().product::<usize>() > 1 << 18 {
            cell *= 1.25;
        }
        let d = cells(cell);
        let dims = [d[0], d[1], d[2]];
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); dims[0] * dims[1] * dims[2]];
        for (f, facet) in facets.iter().enumerate() {
            let (flo, fhi) = point_bounds(&facet.corners);
            let index = |x: f64, k: usize| {
                ((((x - origin[k]) / cell).floor()).max(0.0) as usize).min(dims[k] - 1)
            };
            let a: Vec<usize> = (0..3).map(|k| index(flo[k] - margin, k)).collect();
            let b: Vec<usize> = (0..3).map(|k| index(fhi[k] + margin, k)).collect();
            for z in a[2]..=b[2] {
                for y in a[1]..=b[1] {
                    for x in a[0]..=b[0] {
                        lists[(z * dims[1] + y) * dims[0] + x].push(f as u32);
                    }
                }
            }
        }
        let mut starts = Vec::with_capacity(lists.len() + 1);
        let mut items = Vec::new();
        for l in &lists {
            starts.push(items.len() as u32);
            items.extend_from_slice(l);
        }
        starts.push(items.len() as u32);
        Grid {
            origin,
            cell,
            inverse_cell: 1.0 / cell,
            margin,
            dims,
            starts,
            items,
        }
    }

    /// The cell holding `x`, if in the grid.
    #[inline]
    fn cell_of(&self, x: &Vec3) -> Option<usize> {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let u = (x[k] - self.origin[k]) * self.inverse_cell;
            if !(u >= 0.0 && u < self.dims[k] as f64) {
                return None;
            }
            c[k] = u as usize;
        }
        Some((c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0])
    }

    /// The cells around cell `i` (itself included).
    fn around(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        let d = self.dims;
        let c = [i % d[0], (i / d[0]) % d[1], i / (d[0] * d[1])];
        let range = move |k: usize| c[k].saturating_sub(1)..=(c[k] + 1).min(d[k] - 1);
        range(2).flat_map(move |z| {
            range(1).flat_map(move |y| range(0).map(move |x| (z * d[1] + y) * d[0] + x))
        })
    }

    /// How far `x` is inside cell `i` (to its nearest face).
    fn depth_in_cell(&self, x: &Vec3, i: usize) -> f64 {
        let c = [
            i % self.dims[0],
            (i / self.dims[0]) % self.dims[1],
            i / (self.dims[0] * self.dims[1]),
        ];
        (0..3)
            .map(|k| {
                let lo = self.origin[k] + c[k] as f64 * self.cell;
                (x[k] - lo).min(lo + self.cell - x[k])
            })
            .fold(f64::INFINITY, f64::min)
            .max(0.0)
    }

    #[inline]
    fn listed(&self, i: usize) -> &[u32] {
        &self.items[self.starts[i] as usize..self.starts[i + 1] as usize]
    }

    /// Facets listed for the cell holding `x` (none outside the grid).
    #[inline]
    fn near(&self, x: &Vec3) -> &[u32] {
        self.cell_of(x).map_or(&[], |i| self.listed(i))
    }
}

/// The closed facets nearest a point: how near, and the side the clearest of them puts it on.
struct Nearest {
    distance: f64,
    /// Cosine between (x - nearest point) and that facet's normal, the largest in size among
    /// the facets (nearly) as near: + on the grains' side.
    side: f64,
    /// Two facets as near put it on opposite sides (coincident walls of two meshes).
    torn: bool,
}

impl Default for Nearest {
    fn default() -> Nearest {
        Nearest {
            distance: f64::INFINITY,
            side: 0.0,
            torn: false,
        }
    }
}

impl Nearest {
    fn visit(&mut self, walls: &MeshWalls, x: &Vec3, facets: &[u32]) {
        for &f in facets {
            let facet = &walls.facets[f as usize];
            if facet.two_sided {
                continue;
            }
            let [a, b, c] = &facet.corners;
            let q = closest_point(x, a, b, c).0;
            let d = (x - q).norm();
            // facets as near as the nearest (within rounding): the one seen most squarely decides,
            // since a facet seen edge-on (a neighbour's plane through x) cannot tell the side
            let tie = 1e-9 * self.distance.min(d) + 1e-15;
            let side = if d > 0.0 {
                (x - q).dot(&facet.normal) / d
            } else {
                0.0
            };
            if d < self.distance - tie {
                self.distance = d;
                self.side = side;
                self.torn = false;
            } else if d <= self.distance + tie {
                self.torn |= side * self.side < -1e-12;
                if side.abs() > self.side.abs() {
                    self.side = side;
                }
            }
        }
    }
}

/// A feature within reach of a centre, before counting shared ones once.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    key: u32,
    facet: u32,
    face: bool,
    point: Vec3,
    distance: f64,
}

thread_local! {
    static SCRATCH: RefCell<(Vec<Candidate>, Vec<Touch>)> = const { RefCell::new((Vec::new(), Vec::new())) };
}

/// Direction classes of wall groups: a facet joins the wall its normal points along most.
fn class_of(n: &Vec3) -> usize {
    let k = n.iamax();
    // a normal along +k pushes grains to +k: the wall at the -k end ("-x" is face 0)
    2 * k + usize::from(n[k] < 0.0)
}

impl MeshWalls {
    /// Walls of `surfaces` (and of `planes`, ids 0..6, when given), for contacts within
    /// `margin` of a wall at most.
    pub fn new(planes: Option<BoxPlanes>, surfaces: Vec<NamedSurface>, margin: f64) -> MeshWalls {
        let mut infos: Vec<WallInfo> = Vec::new();
        if let Some(p) = &planes {
            for (face, name) in NAMES.iter().enumerate() {
                let n = super::planes::normal(face);
                infos.push(WallInfo {
                    id: p.first_wall + face as u32,
                    name: name.to_string(),
                    normal: [n[0], n[1], n[2]],
                    region: 0,
                });
            }
        }
        let mut facets = Vec::new();
        let mut features = Vec::new();
        let mut sheets = Vec::new();
        let mut corner_base = 0u32;
        let mut next_key = infos.len() as u32;
        for named in &surfaces {
            let s = &named.surface;
            // one wall per direction class that has facets
            let mut wall_of_class = [None::<WallId>; FACES];
            let mut sums = [Vec3::zeros(); FACES];
            for f in &s.facets {
                let area = (f.corners[1] - f.corners[0])
                    .cross(&(f.corners[2] - f.corners[0]))
                    .norm();
                sums[class_of(&f.normal)] += f.normal * area;
            }
            for class in 0..FACES {
                if sums[class] != Vec3::zeros() {
                    let n = sums[class].normalize();
                    wall_of_class[class] = Some(infos.len() as WallId);
                    infos.push(WallInfo {
                        id: infos.len() as WallId,
                        name: format!("{} {}", named.name, NAMES[class]),
                        normal: [n[0], n[1], n[2]],
                        region: 0,
                    });
                }
            }
            let facet_wall: Vec<WallId> = s
                .facets
                .iter()
                .map(|f| wall_of_class[class_of(&f.normal)].unwrap_or(0))
                .collect();
            let patch_base = next_key;
            let edge_base = patch_base + s.patches;
            let vertex_base = edge_base + s.edges.len() as u32;
            next_key = vertex_base + s.vertices.len() as u32;
            let global = |v: u32| corner_base + v;
            for (p, corners) in s.patch_vertices.iter().enumerate() {
                let first = s
                    .facets
                    .iter()
                    .position(|f| f.patch == p as u32)
                    .unwrap_or(0);
                features.push(FeatureInfo {
                    valence: 1,
                    flat: None,
                    wall: facet_wall[first],
                    corners: corners.iter().map(|&v| global(v)).collect(),
                });
            }
            let mut edge_corners = vec![Vec::new(); s.edges.len()];
            for f in &s.facets {
                for k in 0..3 {
                    edge_corners[f.edges[k] as usize] = vec![
                        global(f.vertices[k]).min(global(f.vertices[(k + 1) % 3])),
                        global(f.vertices[k]).max(global(f.vertices[(k + 1) % 3])),
                    ];
                }
            }
            for (e, shared) in s.edges.iter().enumerate() {
                features.push(FeatureInfo {
                    valence: shared.valence,
                    flat: shared.flat.map(|p| patch_base + p),
                    wall: facet_wall[shared.first_facet as usize],
                    corners: std::mem::take(&mut edge_corners[e]),
                });
            }
            for (v, shared) in s.vertices.iter().enumerate() {
                features.push(FeatureInfo {
                    valence: shared.valence,
                    flat: shared.flat.map(|p| patch_base + p),
                    wall: facet_wall[shared.first_facet as usize],
                    corners: vec![global(v as u32)],
                });
            }
            for (i, f) in s.facets.iter().enumerate() {
                if s.side == Side::Both {
                    sheets.push(facets.len() as u32);
                }
                facets.push(Facet {
                    corners: f.corners,
                    normal: f.normal,
                    two_sided: s.side == Side::Both,
                    wall: facet_wall[i],
                    patch_key: patch_base + f.patch,
                    edge_keys: f.edges.map(|e| edge_base + e),
                    vertex_keys: f.vertices.map(|v| vertex_base + v),
                });
            }
            corner_base += s.points.len() as u32;
        }
        // features are indexed by key minus the planes' keys
        let (lo, hi) = bounds_of(&planes, &surfaces);
        let grid = Grid::new(&facets, lo, hi, margin);
        let mut walls = MeshWalls {
            planes,
            planes_of: facets
                .iter()
                .map(|f| Planes::of(&f.corners, &f.normal))
                .collect(),
            facets,
            features,
            infos,
            surfaces,
            sheets,
            grid,
            free_cell: Vec::new(),
        };
        walls.free_cell = walls.label_cells();
        walls
    }

    /// Whether a segment within one cell (or two neighbouring ones) crosses an odd number of
    /// the closed facets listed there; None when one crossing is within rounding.
    fn odd_crossings(&self, p: &Vec3, q: &Vec3, lists: &[&[u32]]) -> Option<bool> {
        let mut odd = false;
        let mut seen: Vec<u32> = Vec::new();
        for list in lists {
            for &f in *list {
                let facet = &self.facets[f as usize];
                if facet.two_sided || (lists.len() > 1 && seen.contains(&f)) {
                    continue;
                }
                if lists.len() > 1 {
                    seen.push(f);
                }
                let [a, b, c] = &facet.corners;
                odd ^= crossing(p, q, a, b, c)?;
            }
        }
        Some(odd)
    }

    fn cell_centre(&self, c: usize) -> Vec3 {
        let g = &self.grid;
        let (x, y, z) = (
            c % g.dims[0],
            (c / g.dims[0]) % g.dims[1],
            c / (g.dims[0] * g.dims[1]),
        );
        g.origin + Vec3::new(x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5) * g.cell
    }

    /// Whether `x` is on the grains' side of every closed surface (winding numbers: exact, slow).
    fn enclosed(&self, x: &Vec3) -> bool {
        self.surfaces.iter().all(|s| match s.surface.side {
            Side::Inside => s.surface.encloses(x),
            Side::Outside => !s.surface.encloses(x),
            Side::Both => true,
        })
    }

    /// Whether each cell's centre is in the free volume: one winding number, then from cell to
    /// neighbouring cell by the parity of the facets the segment between their centres crosses
    /// (a winding number again where a crossing is too close to call).
    fn label_cells(&self) -> Vec<bool> {
        let g = &self.grid;
        let n = g.dims[0] * g.dims[1] * g.dims[2];
        let mut label = vec![None::<bool>; n];
        for start in 0..n {
            if label[start].is_some() {
                continue;
            }
            label[start] = Some(self.enclosed(&self.cell_centre(start)));
            let mut stack = vec![start];
            while let Some(c) = stack.pop() {
                let here = label[c].unwrap_or(false);
                let from = self.cell_centre(c);
                for k in g.around(c) {
                    if label[k].is_some() {
                        continue;
                    }
                    let to = self.cell_centre(k);
                    label[k] = Some(
                        match self.odd_crossings(&from, &to, &[g.listed(c), g.listed(k)]) {
                            Some(odd) => here != odd,
                            None => self.enclosed(&to),
                        },
                    );
                    stack.push(k);
                }
            }
        }
        label.into_iter().map(|l| l.unwrap_or(false)).collect()
    }

    /// Whether `x` is in the free volume of the meshes: by its cell when no closed facet is
    /// near, else by the side of the nearest facets (their summed normals: a pseudo-normal
    /// that is right at edges and corners too).
    fn in_free_volume(&self, x: &Vec3) -> bool {
        let Some(cell) = self.grid.cell_of(x) else {
            return self.enclosed(x);
        };
        let listed = self.grid.listed(cell);
        if listed.iter().all(|&f| self.facets[f as usize].two_sided) {
            return self.free_cell[cell];
        }
        // from the cell's centre: its side, flipped by each listed facet the way crosses
        if let Some(odd) = self.odd_crossings(&self.cell_centre(cell), x, &[listed]) {
            return self.free_cell[cell] != odd;
        }
        let depth = self.grid.margin + self.grid.depth_in_cell(x, cell);
        // an unlisted facet is at least `depth` away; the 27 cells around list all within a cell more
        for (ring, bound) in [(0usize, depth), (1, depth + self.grid.cell)] {
            let mut nearest = Nearest::default();
            if ring == 0 {
                nearest.visit(self, x, listed);
            } else {
                for c in self.grid.around(cell) {
                    nearest.visit(self, x, self.grid.listed(c));
                }
            }
            if nearest.distance <= bound && nearest.side.abs() > 1e-6 && !nearest.torn {
                return nearest.side > 0.0;
            }
        }
        self.enclosed(x)
    }

    /// Whether facet `f` comes closer than `reach` to `x` (its plane first: cheap, and most fail).
    fn facet_within(&self, f: u32, x: &Vec3, reach: f64) -> bool {
        let facet = &self.facets[f as usize];
        let [a, b, c] = &facet.corners;
        (x - a).dot(&facet.normal).abs() < reach && (x - closest_point(x, a, b, c).0).norm() < reach
    }

    fn feature(&self, key: u32) -> &FeatureInfo {
        &self.features[(key as usize) - self.plane_keys()]
    }

    fn plane_keys(&self) -> usize {
        if self.planes.is_some() {
            FACES
        } else {
            0
        }
    }

    pub fn surfaces(&self) -> &[NamedSurface] {
        &self.surfaces
    }

    /// The features of `facets` within `reach` of `x`.
    fn candidates(&self, x: &Vec3, reach: f64, facets: &[u32], out: &mut Vec<Candidate>) {
        out.clear();
        for &f in facets {
            let planes = &self.planes_of[f as usize];
            let d = planes.normal.dot(x) - planes.offset;
            if d.abs() >= reach {
                continue;
            }
            let facet = &self.facets[f as usize];
            if planes.projects_inside(x) {
                out.push(Candidate {
                    key: facet.patch_key,
                    facet: f,
                    face: true,
                    point: Vec3::zeros(),
                    distance: d.abs(),
                });
                continue;
            }
            let [a, b, c] = &facet.corners;
            let (point, feature) = closest_point(x, a, b, c);
            let (key, face, distance) = match feature {
                Feature::Face => (facet.patch_key, true, d.abs()),
                Feature::Edge(k) => (facet.edge_keys[k as usize], false, (x - point).norm()),
                Feature::Vertex(k) => (facet.vertex_keys[k as usize], false, (x - point).norm()),
            };
            if distance < reach {
                out.push(Candidate {
                    key,
                    facet: f,
                    face,
                    point,
                    distance,
                });
            }
        }
    }

    /// Touches of the meshes from candidates: faces always; an edge or corner only when every
    /// facet sharing it sees it as its closest feature (else a face next to it holds the
    /// contact), and then once.
    fn touches(&self, x: &Vec3, cands: &[Candidate], out: &mut Vec<Touch>) {
        for (i, c) in cands.iter().enumerate() {
            let facet = &self.facets[c.facet as usize];
            let mut key = c.key;
            let mut face = c.face;
            if !face {
                if cands[..i].iter().any(|o| o.key == c.key) {
                    continue;
                }
                let feature = self.feature(c.key);
                let seen = cands[i..].iter().filter(|o| o.key == c.key).count() as u32;
                if seen < feature.valence {
                    continue;
                }
                if let Some(patch) = feature.flat {
                    key = patch;
                    face = true;
                }
            }
            let touch = if face {
                let planes = &self.planes_of[c.facet as usize];
                let d = planes.normal.dot(x) - planes.offset;
                let sign = if facet.two_sided && d < 0.0 {
                    -1.0
                } else {
                    1.0
                };
                Touch {
                    wall: facet.wall,
                    key,
                    normal: facet.normal * sign,
                    gap: d * sign,
                }
            } else {
                Touch {
                    wall: self.feature(c.key).wall,
                    key,
                    normal: (x - c.point) / c.distance,
                    gap: c.distance,
                }
            };
            // the same contact met twice (a patch through its flat edge, or coincident walls
            // of two meshes, as far apart as f32 corners put them) counts once
            let apart = 1e-4 * self.grid.margin;
            if out.iter().any(|t| {
                t.key == touch.key
                    || ((t.normal - touch.normal).norm_squared() < 1e-12
                        && (t.gap - touch.gap).abs() <= apart)
            }) {
                continue;
            }
            out.push(touch);
        }
    }
}

fn bounds_of(planes: &Option<BoxPlanes>, surfaces: &[NamedSurface]) -> (Vec3, Vec3) {
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    if let Some(p) = planes {
        lo = lo.inf(&(p.centre - p.half));
        hi = hi.sup(&(p.centre + p.half));
    }
    for s in surfaces {
        let (a, b) = s.surface.bounds();
        lo = lo.inf(&a);
        hi = hi.sup(&b);
    }
    (lo, hi)
}

impl Walls for MeshWalls {
    fn count(&self) -> usize {
        self.infos.len()
    }

    fn regions(&self) -> usize {
        1
    }

    fn info(&self, wall: WallId) -> WallInfo {
        self.infos[wall as usize].clone()
    }

    fn near(&self, _region: u32, x: &Vec3, reach: f64) -> bool {
        if self.planes.is_some_and(|p| p.near(x, reach)) {
            return true;
        }
        self.grid
            .near(x)
            .iter()
            .any(|&f| self.facet_within(f, x, reach))
    }

    fn within(&self, region: u32, x: &Vec3, reach: f64, visit: impl FnMut(Touch)) {
        self.within_listed(region, x, reach, self.grid.near(x), visit);
    }

    fn near_listing(&self, _region: u32, x: &Vec3, reach: f64, listed: &mut Vec<u32>) -> bool {
        let start = listed.len();
        listed.extend(
            self.grid
                .near(x)
                .iter()
                .copied()
                .filter(|&f| self.facet_within(f, x, reach)),
        );
        listed.len() > start || self.planes.is_some_and(|p| p.near(x, reach))
    }

    /// The clearance: the nearest of the box's planes and of the listed facets' planes (a
    /// facet is no nearer than its plane); the facets not listed are the wall stage's to bound.
    #[inline]
    fn within_listed(
        &self,
        _region: u32,
        x: &Vec3,
        reach: f64,
        listed: &[u32],
        mut visit: impl FnMut(Touch),
    ) -> f64 {
        SCRATCH.with(|scratch| {
            let (cands, touches) = &mut *scratch.borrow_mut();
            touches.clear();
            let mut clear = match &self.planes {
                Some(p) => p.within_clear(x, reach, |t| touches.push(t)),
                None => f64::INFINITY,
            };
            for &f in listed {
                let planes = &self.planes_of[f as usize];
                clear = super::nearer(clear, (planes.normal.dot(x) - planes.offset).abs());
            }
            self.candidates(x, reach, listed, cands);
            if cands.is_empty() && touches.is_empty() {
                return clear;
            }
            self.touches(x, cands, touches);
            if touches.len() > 1 {
                touches.sort_by_key(|t| t.key);
            }
            for t in touches.iter() {
                visit(*t);
            }
            clear
        })
    }

    fn lists_features(&self) -> bool {
        true
    }

    fn contains(&self, _region: u32, x: &Vec3) -> bool {
        self.planes.is_none_or(|p| p.contains(x)) && self.in_free_volume(x)
    }

    fn bounds(&self) -> (Vec3, Vec3) {
        bounds_of(&self.planes, &self.surfaces)
    }

    fn outline(&self) -> Outline {
        Outline {
            cuboids: self
                .planes
                .iter()
                .map(|p| Cuboid {
                    centre: p.centre,
                    size: p.half * 2.0,
                })
                .collect(),
            triangles: self.facets.iter().map(|f| f.corners).collect(),
        }
    }

    fn carries_history(&self) -> bool {
        true
    }

    fn adjacent(&self, a: u32, b: u32) -> bool {
        let planes = self.plane_keys() as u32;
        if a < planes || b < planes {
            return false;
        }
        let (p, q) = (&self.feature(a).corners, &self.feature(b).corners);
        let (mut i, mut j) = (0, 0);
        while i < p.len() && j < q.len() {
            match p[i].cmp(&q[j]) {
                std::cmp::Ordering::Less => i += 1,
                std::cmp::Ordering::Greater => j += 1,
                std::cmp::Ordering::Equal => return true,
            }
        }
        false
    }

    fn has_sheets(&self) -> bool {
        !self.sheets.is_empty()
    }

    fn separates(&self, _region: u32, a: &Vec3, b: &Vec3) -> bool {
        self.sheets.iter().any(|&f| {
            let [p, q, r] = &self.facets[f as usize].corners;
            segment_crosses(a, b, p, q, r)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::walls::Surface;
    use gdamp_scene::random::Rng;

    fn surface(t: &[crate::shapes::Triangle], side: Side) -> NamedSurface {
        let v: Vec<[Vec3; 3]> = t.iter().map(|t| t.map(Vec3::from)).collect();
        NamedSurface {
            name: "test".into(),
            surface: Surface::new(&v, side, 1.0).unwrap(),
        }
    }

    #[test]
    fn the_fast_inside_test_agrees_with_winding_numbers() {
        let ob = crate::shapes::obstacle_box();
        for walls in [
            MeshWalls::new(
                None,
                vec![
                    surface(&ob.cavity, Side::Inside),
                    surface(&ob.post, Side::Outside),
                ],
                0.0022,
            ),
            MeshWalls::new(
                None,
                vec![surface(&crate::shapes::sphere(2).unwrap(), Side::Inside)],
                0.0022,
            ),
            MeshWalls::new(
                None,
                vec![surface(
                    &crate::shapes::hourglass(2.0, 2.0).unwrap(),
                    Side::Inside,
                )],
                0.0022,
            ),
        ] {
            let (lo, hi) = walls.bounds();
            // points level with a post face, where one facet alone would say "on the plane"
            for dx in [-1e-6, -1e-9, 0.0, 1e-9, 1e-6] {
                for y in [-0.00885, -0.0051, 0.0051, 0.00885] {
                    let x = Vec3::new(-0.005 + dx, y, 0.010585);
                    assert_eq!(walls.in_free_volume(&x), walls.enclosed(&x), "at {x:?}");
                }
            }
            let mut rng = Rng::new(7);
            for _ in 0..20_000 {
                let x = lo
                    + (hi - lo).component_mul(&Vec3::new(
                        rng.uniform(),
                        rng.uniform(),
                        rng.uniform(),
                    ));
                assert_eq!(walls.in_free_volume(&x), walls.enclosed(&x), "at {x:?}");
            }
        }
    }
}
