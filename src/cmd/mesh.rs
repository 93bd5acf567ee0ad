//! `gdamp mesh`: the thesis's chapter-4.2 cavities (fig. 4.12–4.14) at the seed cube's volume as
//! STL files, in metres, and optionally a front view (x–y) as SVG.

use std::path::PathBuf;

use gdamp_analyze::mesh_view::front_view_svg;
use gdamp_scene::catalogue::{self, Parameters, Shape};
use gdamp_scene::shapes::Triangle;

use crate::scene_args::CliResult;

#[derive(clap::Args)]
pub struct Args {
    /// The shape; every one has the seed cube's volume, 125 000 mm^3, is centred on the origin
    /// and is driven along x: cube (50 mm, 12 triangles), cube-subdivided (each face an N x N
    /// grid, --subdivisions, default 8), hourglass (fig. 4.12's prism, --d1-over-d3,
    /// --d2-over-d3, 50 mm deep), sphere (an icosphere of --subdivisions levels, default 3),
    /// hexagon (a regular hexagonal prism, flat sides across the drive), obstacle (a square box
    /// with a 10 mm post through its centre: OUT-box.stl and OUT-post.stl); not the thesis's, for
    /// trying the model on unseen cavities: triangle (a flat side at -x, a corner at +x), wedge
    /// (25 mm wide at -x to 75 mm at +x), stadium (a 40 mm wide box with rounded ends).
    #[arg(value_parser = parse_shape, value_name = "SHAPE")]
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

pub fn main(args: Args) -> CliResult {
    let parameters = Parameters {
        subdivisions: args.subdivisions,
        d1_over_d3: args.d1_over_d3,
        d2_over_d3: args.d2_over_d3,
    };
    let parts = catalogue::parts(args.shape, &parameters)?;
    let base = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}.stl", args.shape.name())));
    let paths = catalogue::part_paths(&parts, &base);
    if !args.force {
        if let Some(p) = paths.iter().chain(&args.svg).find(|p| p.exists()) {
            return Err(format!(
                "{} exists; choose another --out/--svg or pass --force to overwrite it",
                p.display()
            )
            .into());
        }
    }
    let mut report = String::new();
    for (part, path) in parts.iter().zip(&paths) {
        report += &catalogue::write_part(args.shape, part, path, args.ascii)?;
    }
    if let Some(svg) = &args.svg {
        let meshes: Vec<&[Triangle]> = parts.iter().map(|p| p.mesh.as_slice()).collect();
        let title = parameters.title(args.shape);
        std::fs::write(svg, front_view_svg(&title, &meshes))
            .map_err(|e| format!("cannot write {}: {e}", svg.display()))?;
        report += &format!("wrote {} (front view)\n", svg.display());
    }
    print!("{report}");
    Ok(())
}

fn parse_shape(name: &str) -> Result<Shape, String> {
    Shape::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = Shape::ALL.iter().map(|s| s.name()).collect();
        format!("no shape '{name}'; the shapes: {}", names.join(", "))
    })
}
