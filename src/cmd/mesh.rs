//! `gdamp mesh`: the thesis's chapter-4.2 cavities (fig. 4.12–4.14) at the seed cube's volume as
//! STL files, in metres, and optionally a front view (x–y) as SVG.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use gdamp_sim::shapes::{self, Hourglass, ObstacleBox, Triangle};

use crate::scene_args::CliResult;

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Shape {
    /// The seed cube, 50 mm: 12 triangles.
    Cube,
    /// The seed cube, each face an N x N grid (--subdivisions, default 8): 12 N^2 triangles.
    CubeSubdivided,
    /// Fig. 4.12's hour-glass prism (--d1-over-d3, --d2-over-d3), 50 mm deep: 20 triangles.
    Hourglass,
    /// An icosphere of --subdivisions levels (default 3: 1280 triangles).
    Sphere,
    /// A regular hexagonal prism, flat sides across the drive x, 50 mm deep: 20 triangles.
    Hexagon,
    /// A square box with a 10 mm square post through its centre: two files, OUT-box.stl and
    /// OUT-post.stl.
    Obstacle,
}

impl Shape {
    fn name(self) -> &'static str {
        match self {
            Shape::Cube => "cube",
            Shape::CubeSubdivided => "cube-subdivided",
            Shape::Hourglass => "hourglass",
            Shape::Sphere => "sphere",
            Shape::Hexagon => "hexagon",
            Shape::Obstacle => "obstacle",
        }
    }
}

#[derive(clap::Args)]
pub struct Args {
    /// The shape; every one has the seed cube's volume, 125 000 mm^3, is centred on the origin
    /// and is driven along x.
    #[arg(value_enum)]
    shape: Shape,
    /// Output STL file [default: SHAPE.stl]. For obstacle, the two files are this path without
    /// its .stl, then -box.stl and -post.stl.
    #[arg(short, long)]
    out: Option<PathBuf>,
    /// Write ASCII STL instead of binary.
    #[arg(long)]
    ascii: bool,
    /// cube-subdivided: squares per cube edge (default 8); sphere: times each triangle of the
    /// icosahedron is split into four (default 3; 0 is the icosahedron).
    #[arg(long)]
    subdivisions: Option<u32>,
    /// hourglass: width at the ends over width at the neck (the thesis: 1 and 2).
    #[arg(long, allow_negative_numbers = true)]
    d1_over_d3: Option<f64>,
    /// hourglass: length along the drive over width at the neck [default: 2, the thesis's].
    #[arg(long, allow_negative_numbers = true)]
    d2_over_d3: Option<f64>,
    /// Also draw the front view (the x–y plane, seen from +z) as SVG.
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Overwrite output files that exist.
    #[arg(long)]
    force: bool,
}

/// One mesh to write: a file name suffix ("" or "-box", "-post"), its triangles, what it is.
struct Part {
    suffix: &'static str,
    mesh: Vec<Triangle>,
    what: String,
}

fn mm(x: f64) -> String {
    format!("{:.2}", x * 1e3)
}

fn parts(args: &Args) -> CliResult<Vec<Part>> {
    let shape = args.shape;
    if args.subdivisions.is_some() && !matches!(shape, Shape::CubeSubdivided | Shape::Sphere) {
        return Err(format!(
            "--subdivisions is for cube-subdivided and sphere, not {}",
            shape.name()
        )
        .into());
    }
    if (args.d1_over_d3.is_some() || args.d2_over_d3.is_some()) && shape != Shape::Hourglass {
        return Err(format!(
            "--d1-over-d3 and --d2-over-d3 are for hourglass, not {}",
            shape.name()
        )
        .into());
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
                shapes::cube_subdivided(n as usize)?,
                format!("the seed cube, 50 mm, each face a grid of {n} x {n} squares"),
            )
        }
        Shape::Hourglass => {
            let r1 = args.d1_over_d3.ok_or(
                "hourglass needs --d1-over-d3 (the thesis's cases: 1 and 2; --d2-over-d3 is 2 \
                 unless given)",
            )?;
            let r2 = args.d2_over_d3.unwrap_or(2.0);
            let h = Hourglass::new(r1, r2)?;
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
            let mesh = shapes::sphere(s)?;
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

/// `base` with `suffix` put before its `.stl` (added if missing).
fn with_suffix(base: &Path, suffix: &str) -> PathBuf {
    let stem = match base.extension() {
        Some(e) if e.eq_ignore_ascii_case("stl") => base.with_extension(""),
        _ => base.to_path_buf(),
    };
    let mut name = stem.into_os_string();
    name.push(format!("{suffix}.stl"));
    PathBuf::from(name)
}

pub fn main(args: Args) -> CliResult {
    let parts = parts(&args)?;
    let base = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}.stl", args.shape.name())));
    let paths: Vec<PathBuf> = parts
        .iter()
        .map(|p| {
            if p.suffix.is_empty() {
                base.clone()
            } else {
                with_suffix(&base, p.suffix)
            }
        })
        .chain(args.svg.clone())
        .collect();
    if !args.force {
        if let Some(p) = paths.iter().find(|p| p.exists()) {
            return Err(format!(
                "{} exists; choose another --out/--svg or pass --force to overwrite it",
                p.display()
            )
            .into());
        }
    }
    let mut report = String::new();
    for (part, path) in parts.iter().zip(&paths) {
        let name = format!("{}{}", args.shape.name(), part.suffix);
        let header = format!("gdamp mesh {name}: metres, {}", part.what);
        let file = std::fs::File::create(path)
            .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
        let mut w = std::io::BufWriter::new(file);
        if args.ascii {
            shapes::write_ascii_stl(&mut w, &name, &part.mesh)?;
        } else {
            shapes::write_binary_stl(&mut w, &header, &part.mesh)?;
        }
        w.flush()
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        let (lo, hi) = shapes::bounding_box(&part.mesh);
        writeln!(
            report,
            "wrote {} ({} STL, metres): {} triangles, volume {:.3} mm^3\n  bounding box x [{}, {}] \
             y [{}, {}] z [{}, {}] mm\n  {}",
            path.display(),
            if args.ascii { "ASCII" } else { "binary" },
            part.mesh.len(),
            shapes::volume(&part.mesh) * 1e9,
            mm(lo[0]),
            mm(hi[0]),
            mm(lo[1]),
            mm(hi[1]),
            mm(lo[2]),
            mm(hi[2]),
            part.what
        )?;
    }
    if let Some(svg) = &args.svg {
        let meshes: Vec<&[Triangle]> = parts.iter().map(|p| p.mesh.as_slice()).collect();
        let title = match args.shape {
            Shape::CubeSubdivided => {
                format!("cube-subdivided {0} x {0}", args.subdivisions.unwrap_or(8))
            }
            Shape::Hourglass => format!(
                "hourglass d1/d3 = {}, d2/d3 = {}",
                args.d1_over_d3.unwrap_or(f64::NAN),
                args.d2_over_d3.unwrap_or(2.0)
            ),
            Shape::Sphere => format!("sphere, {} subdivisions", args.subdivisions.unwrap_or(3)),
            s => s.name().to_string(),
        };
        std::fs::write(svg, front_view_svg(&title, &meshes))
            .map_err(|e| format!("cannot write {}: {e}", svg.display()))?;
        writeln!(report, "wrote {} (front view)", svg.display())?;
    }
    print!("{report}");
    Ok(())
}

/// The meshes seen from +z (the x–y plane, x to the right): the triangles facing the viewer,
/// nearest on top, each mesh in its own colour, with the overall size in mm.
fn front_view_svg(title: &str, meshes: &[&[Triangle]]) -> String {
    const PX_PER_MM: f64 = 4.0;
    const MARGIN: f64 = 40.0;
    let all: Vec<Triangle> = meshes.iter().flat_map(|m| m.iter().copied()).collect();
    let (lo, hi) = shapes::bounding_box(&all);
    let k = PX_PER_MM * 1e3;
    let (w, h) = ((hi[0] - lo[0]) * k, (hi[1] - lo[1]) * k);
    let px = |p: [f64; 3]| (MARGIN + (p[0] - lo[0]) * k, MARGIN + (hi[1] - p[1]) * k);
    let colours = [("#cfe3f5", "#4a78a8"), ("#8c8c8c", "#3c3c3c")];
    let mut facing: Vec<(f64, usize, &Triangle)> = meshes
        .iter()
        .enumerate()
        .flat_map(|(m, tris)| {
            tris.iter()
                .filter(|t| shapes::normal(t)[2] > 1e-9)
                .map(move |t| ((t[0][2] + t[1][2] + t[2][2]) / 3.0, m, t))
        })
        .collect();
    facing.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{:.0}" height="{:.0}" font-family="sans-serif" font-size="12">"#,
        (w + 2.0 * MARGIN).max(380.0),
        h + 2.0 * MARGIN + 24.0
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{MARGIN}" y="20">{title}: front view (x–y), {} x {} mm</text>"#,
        mm(hi[0] - lo[0]),
        mm(hi[1] - lo[1])
    );
    for (_, m, t) in facing {
        let (fill, stroke) = colours[m.min(colours.len() - 1)];
        let points: Vec<String> = t
            .iter()
            .map(|&p| {
                let (x, y) = px(p);
                format!("{x:.2},{y:.2}")
            })
            .collect();
        let _ = writeln!(
            s,
            r#"<polygon points="{}" fill="{fill}" stroke="{stroke}" stroke-width="0.5" stroke-linejoin="round"/>"#,
            points.join(" ")
        );
    }
    // the drive axis
    let y = (MARGIN + h + 20.0).round();
    let _ = writeln!(
        s,
        r#"<line x1="{MARGIN}" y1="{y}" x2="{:.2}" y2="{y}" stroke="black" stroke-width="1"/><polygon points="{:.2},{:.2} {:.2},{y} {:.2},{:.2}" fill="black"/><text x="{:.2}" y="{:.2}">drive x</text>"#,
        MARGIN + w,
        MARGIN + w - 6.0,
        y - 4.0,
        MARGIN + w + 2.0,
        MARGIN + w - 6.0,
        y + 4.0,
        MARGIN + w / 2.0 - 20.0,
        y + 16.0
    );
    s.push_str("</svg>\n");
    s
}
