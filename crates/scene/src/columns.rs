//! How a cavity's free space lies along lines parallel to the drive: on a grid of lines across
//! the axis, where each line passes through walls, so the stretches of free space (chambers) it
//! holds. The effective-gap model's column limit reads it (a lump whose grains keep their lines:
//! docs/model.md 3); a mesh run's log carries it, so the analysis needs no mesh file.

use serde::{Deserialize, Serialize};

use crate::geometry::Geometry;
use crate::profile::{bisect, End};
use crate::Vec3;

/// Lines across each of the two directions normal to the axis: 64 puts a line every 0.8 mm
/// across the 51 mm box with a post (a fifth of a seed grain); the column model's eta moves by
/// under 0.02 from 32 to 64 lines there, by under 0.001 for the other cavities.
pub const COLUMN_GRID: usize = 64;

/// The free space of one cavity along lines parallel to an axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Columns {
    /// The cross-section each line stands for, m^2.
    pub cell_area: f64,
    /// The lines that meet free space, runs of neighbours alike (a prism's lines along its
    /// depth) kept once.
    pub lines: Vec<Line>,
}

/// A run of alike lines.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Line {
    /// How many neighbouring lines it stands for.
    pub repeat: u32,
    /// Where along the axis it crosses the walls, in order: free between the first and second,
    /// the third and fourth, ... (f32: a model's input).
    pub walls: Vec<f32>,
}

/// One stretch of free space on a line, as the lump fills it from one end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chamber {
    /// Length the lump takes in it, m.
    pub lump: f64,
    /// Length of free space left in it: how far its grains travel to the other end of it, m.
    pub gap: f64,
    /// Its line's only chamber: the grains in it travel from one end of the cavity to the other.
    pub through: bool,
}

impl Columns {
    /// The lines through a scene's meshes: the cavity mesh (or the box `box_size` when there is
    /// none) and its closed obstacles. Open sheets are not seen, as the profile does not see
    /// them (a baffle across the drive would divide lines: the model does not know it).
    pub fn of_geometry(geometry: &Geometry, axis: usize, box_size: [f64; 3]) -> Columns {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let boxed = geometry.cavity.is_none();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        if boxed {
            lo = [-0.5 * box_size[u], -0.5 * box_size[v]];
            hi = [0.5 * box_size[u], 0.5 * box_size[v]];
        }
        for s in geometry.cavity.iter().map(|c| &c.surface) {
            for p in s.facets.iter().flat_map(|f| f.corners) {
                for (k, d) in [u, v].into_iter().enumerate() {
                    lo[k] = lo[k].min(p[d]);
                    hi[k] = hi[k].max(p[d]);
                }
            }
        }
        let n = COLUMN_GRID;
        let cell = [0, 1].map(|k| (hi[k] - lo[k]) / n as f64);
        // line (i, j) at the cell's centre, nudged off it by an irrational fraction of a cell so
        // that no line runs exactly along a mesh's edge (a cube's face diagonals meet centres)
        let at = |k: usize, i: usize| {
            lo[k] + cell[k] * (i as f64 + 0.5 + 0.001 * std::f64::consts::SQRT_2)
        };
        let mut crossings: Vec<Vec<f64>> = vec![Vec::new(); n * n];
        for s in geometry.closed() {
            for f in &s.facets {
                let [a, b, c] = f.corners;
                let (pu, pv) = ([a[u], b[u], c[u]], [a[v], b[v], c[v]]);
                let range = |k: usize, p: [f64; 3]| {
                    let min = p.iter().fold(f64::INFINITY, |m, &x| m.min(x));
                    let max = p.iter().fold(f64::NEG_INFINITY, |m, &x| m.max(x));
                    let first = ((min - lo[k]) / cell[k] - 0.5).floor().max(0.0) as usize;
                    let last =
                        (((max - lo[k]) / cell[k] - 0.5).ceil().max(0.0) as usize).min(n - 1);
                    first..=last
                };
                for i in range(0, pu) {
                    for j in range(1, pv) {
                        if let Some(x) = crossing(a, b, c, [u, v, axis], at(0, i), at(1, j)) {
                            crossings[i * n + j].push(x);
                        }
                    }
                }
            }
        }
        let walls = crossings.into_iter().enumerate().filter_map(|(k, xs)| {
            if boxed {
                let inside = |q: usize, i: usize| {
                    let x = at(q, i);
                    x > -0.5 * box_size[[u, v][q]] && x < 0.5 * box_size[[u, v][q]]
                };
                if !(inside(0, k / n) && inside(1, k % n)) {
                    return None;
                }
            }
            let xs = in_order(xs, boxed.then_some(box_size[axis]));
            // an odd count is a line through a mesh's rim, in and out at once: left out
            (!xs.is_empty() && xs.len().is_multiple_of(2))
                .then(|| xs.into_iter().map(|x| x as f32).collect::<Vec<f32>>())
        });
        let mut lines: Vec<Line> = Vec::new();
        for w in walls {
            match lines.last_mut() {
                Some(last) if last.walls == w => last.repeat += 1,
                _ => lines.push(Line {
                    repeat: 1,
                    walls: w,
                }),
            }
        }
        Columns {
            cell_area: cell[0] * cell[1],
            lines,
        }
    }

    /// The free volume the lines stand for, m^3.
    pub fn volume(&self) -> f64 {
        self.cell_area * self.chambers().map(|(a, b, _, r)| r * (b - a)).sum::<f64>()
    }

    /// Every chamber of a run of lines as (start, end, its line's only one, lines in the run).
    fn chambers(&self) -> impl Iterator<Item = (f64, f64, bool, f64)> + '_ {
        self.lines.iter().flat_map(|l| {
            let (through, repeat) = (l.walls.len() == 2, l.repeat as f64);
            l.walls
                .chunks_exact(2)
                .map(move |w| (w[0] as f64, w[1] as f64, through, repeat))
        })
    }

    /// The chambers holding a lump of volume `v` at rest against `end`, the free space nearest
    /// that end filled (the cut is a plane across the axis, as the conforming lump's is); with
    /// each, how many lines' worth of it there are.
    pub fn filled(&self, v: f64, end: End) -> Vec<(Chamber, f64)> {
        let taken = |s: f64, (a, b, _, _): (f64, f64, bool, f64)| match end {
            End::Low => (s - a).clamp(0.0, b - a),
            End::High => (b - s).clamp(0.0, b - a),
        };
        let volume =
            |s: f64| self.cell_area * self.chambers().map(|c| c.3 * taken(s, c)).sum::<f64>();
        let (lo, hi) = self.chambers().fold(
            (f64::INFINITY, f64::NEG_INFINITY),
            |(lo, hi), (a, b, _, _)| (lo.min(a), hi.max(b)),
        );
        let s = bisect(lo, hi, |mid| (volume(mid) < v) == (end == End::Low));
        self.chambers()
            .filter_map(|c| {
                let lump = taken(s, c);
                (lump > 0.0).then(|| {
                    let chamber = Chamber {
                        lump,
                        gap: c.1 - c.0 - lump,
                        through: c.2,
                    };
                    (chamber, c.3)
                })
            })
            .collect()
    }
}

/// A line's crossings with the walls in order along it, with the ends of a box `box_length`
/// long (centred on the origin) where the box is the cavity; a crossing the line makes through a
/// facets' shared edge or corner, found once per facet, kept once.
pub(crate) fn in_order(mut xs: Vec<f64>, box_length: Option<f64>) -> Vec<f64> {
    if let Some(l) = box_length {
        xs.push(-0.5 * l);
        xs.push(0.5 * l);
    }
    xs.sort_by(f64::total_cmp);
    xs.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    xs
}

/// Where the line at (`p`, `q`) in the directions `dims[0]`, `dims[1]` crosses triangle (a, b,
/// c), along `dims[2]`; None if it misses it or the triangle is edge-on to the line.
fn crossing(a: Vec3, b: Vec3, c: Vec3, dims: [usize; 3], p: f64, q: f64) -> Option<f64> {
    let [u, v, w] = dims;
    let det = (b[u] - a[u]) * (c[v] - a[v]) - (c[u] - a[u]) * (b[v] - a[v]);
    if det.abs() < 1e-300 {
        return None;
    }
    let s = ((p - a[u]) * (c[v] - a[v]) - (c[u] - a[u]) * (q - a[v])) / det;
    let t = ((b[u] - a[u]) * (q - a[v]) - (p - a[u]) * (b[v] - a[v])) / det;
    (s >= 0.0 && t >= 0.0 && s + t <= 1.0).then(|| a[w] + s * (b[w] - a[w]) + t * (c[w] - a[w]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::NamedSurface;
    use crate::shapes;
    use crate::surface::{Side, Surface};

    fn surface(tris: &[shapes::Triangle], side: Side) -> NamedSurface {
        let points: Vec<[Vec3; 3]> = tris
            .iter()
            .map(|t| t.map(|p| Vec3::new(p[0], p[1], p[2])))
            .collect();
        NamedSurface {
            name: "test".into(),
            surface: Surface::new(&points, side, 1.0).unwrap(),
        }
    }

    fn columns(cavity: Option<&[shapes::Triangle]>, obstacles: &[&[shapes::Triangle]]) -> Columns {
        let g = Geometry {
            cavity: cavity.map(|t| surface(t, Side::Inside)),
            obstacles: obstacles
                .iter()
                .map(|t| surface(t, Side::Outside))
                .collect(),
            sources: vec![],
        };
        Columns::of_geometry(&g, 0, [0.05; 3])
    }

    #[test]
    fn a_box_is_one_chamber_per_line_its_length() {
        for c in [columns(Some(&shapes::cube()), &[]), columns(None, &[])] {
            // every line alike: one run
            assert_eq!(c.lines.len(), 1, "{:?}", c.lines);
            assert_eq!(c.lines[0].repeat as usize, COLUMN_GRID * COLUMN_GRID);
            let w = &c.lines[0].walls;
            assert!(w.len() == 2 && (w[1] - w[0] - 0.05).abs() < 1e-7, "{w:?}");
            assert!((c.volume() - 1.25e-4).abs() < 1e-9, "{}", c.volume());
            // a 10 mm layer: every line holds 10 mm of it and has 40 mm left, from either end
            for end in [End::Low, End::High] {
                let f = c.filled(0.01 * 0.0025, end);
                assert!(f.iter().all(|(ch, _)| ch.through
                    && (ch.lump - 0.01).abs() < 1e-6
                    && (ch.gap - 0.04).abs() < 1e-6));
            }
        }
    }

    #[test]
    fn a_post_splits_the_lines_behind_it() {
        let o = shapes::obstacle_box();
        let c = columns(Some(&o.cavity), &[&o.post]);
        let count = |f: &dyn Fn(&Line) -> bool| -> f64 {
            c.lines
                .iter()
                .filter(|l| f(l))
                .map(|l| l.repeat as f64)
                .sum()
        };
        // the post is 10 mm of the box's ~51 mm across y, and spans the whole depth along z
        let share = count(&|l| l.walls.len() == 4) / count(&|_| true);
        let expected = shapes::POST_SIDE / shapes::ObstacleBox::side();
        assert!(
            (share - expected).abs() < 2.0 / COLUMN_GRID as f64,
            "{share} {expected}"
        );
        // its chambers end at the post's faces
        let p = shapes::POST_SIDE / 2.0;
        let at = |x: f32, want: f64| (x as f64 - want).abs() < 1e-7;
        assert!(c
            .lines
            .iter()
            .filter(|l| l.walls.len() == 4)
            .all(|l| at(l.walls[1], -p) && at(l.walls[2], p)));
        assert!((c.volume() - o.free_volume()).abs() < 0.01 * o.free_volume());
        // the lump at the low end: the lines beside the post go through, those behind it stop
        let f = c.filled(3e-5, End::Low);
        assert!(f.iter().any(|(ch, _)| ch.through) && f.iter().any(|(ch, _)| !ch.through));
        let stopped = f
            .iter()
            .filter(|(ch, _)| !ch.through)
            .map(|(ch, _)| ch.gap)
            .fold(0.0, f64::max);
        let before_post = shapes::ObstacleBox::side() / 2.0 - p;
        assert!(
            stopped > 0.0 && stopped < before_post,
            "{stopped} {before_post}"
        );
    }

    #[test]
    fn every_shape_s_lines_hold_its_volume() {
        // the lines sample the cross-section: their volume is the mesh's to the grid's resolution
        let shapes: Vec<(&str, Vec<shapes::Triangle>)> = vec![
            ("cube", shapes::cube()),
            ("hexagon", shapes::hexagonal_prism()),
            ("hour-glass 1", shapes::hourglass(1.0, 2.0).unwrap()),
            ("hour-glass 2", shapes::hourglass(2.0, 2.0).unwrap()),
            ("sphere", shapes::sphere(3).unwrap()),
            ("wedge", shapes::wedge()),
            ("stadium", shapes::stadium()),
        ];
        for (name, tris) in shapes {
            let c = columns(Some(&tris), &[]);
            let v = c.volume();
            assert!(
                (v - shapes::VOLUME).abs() < 0.01 * shapes::VOLUME,
                "{name}: {v}"
            );
            // a cavity without obstacles or a neck: no line is divided
            let divided = c.lines.iter().any(|l| l.walls.len() > 2);
            assert_eq!(divided, name == "hour-glass 2", "{name}");
        }
    }

    #[test]
    fn a_triangle_s_lines_shorten_towards_its_corner() {
        // flat side at -x, corner at +x: a line's length falls linearly from the middle out
        let c = columns(Some(&shapes::triangular_prism()), &[]);
        let lengths: Vec<(f64, f64)> = c
            .lines
            .iter()
            .map(|l| ((l.walls[1] - l.walls[0]) as f64, l.repeat as f64))
            .collect();
        let longest = lengths.iter().fold(0.0, |m: f64, &(x, _)| m.max(x));
        let a = (4.0 * shapes::VOLUME / shapes::DEPTH / 3f64.sqrt()).sqrt();
        let h = a * 3f64.sqrt() / 2.0;
        assert!((longest - h).abs() < 0.02 * h, "{longest} {h}");
        let lines: f64 = lengths.iter().map(|&(_, r)| r).sum();
        let mean = lengths.iter().map(|&(x, r)| x * r).sum::<f64>() / lines;
        assert!((mean - h / 2.0).abs() < 0.03 * h, "{mean} {h}");
        assert!((c.volume() - shapes::VOLUME).abs() < 0.01 * shapes::VOLUME);
        // a prism along z: each row of lines across z is one run
        assert!(c.lines.len() <= COLUMN_GRID, "{}", c.lines.len());
    }
}
