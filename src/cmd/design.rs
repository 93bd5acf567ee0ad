//! `gdamp design`: the damper whose worst efficiency over a band of amplitudes is highest
//! (`gdamp_run::design`).

use std::path::PathBuf;

use gdamp_analyze::design::Band;
use gdamp_run::design::{render, run, write_charts, Context, DesignOptions};

use crate::scene_args::{CliResult, CostArgs, SceneArgs};

#[derive(clap::Args)]
pub struct Args {
    /// The material, grains and drive come from this scene (default: the seed's); its container
    /// gives the cross-section unless --cross-section does.
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    cost: CostArgs,
    /// The band of amplitudes to cover, m: A_MIN..A_MAX (e.g. 0.01..0.07).
    #[arg(
        long,
        value_name = "A_MIN..A_MAX",
        required_unless_present = "structure"
    )]
    band: Option<String>,
    /// Instead of a band: the one-box damper (length, fill) that minimises the scene's
    /// structure's resonant amplitude at its force level, on --table's eta, the winner and the
    /// scene's box simulated on the structure (`--max-periods` periods each, in --cache).
    #[arg(long, requires = "table", conflicts_with = "band")]
    structure: bool,
    /// Drive frequency, Hz (default: the scene's).
    #[arg(long)]
    frequency: Option<f64>,
    /// Grain mass to share among the cavities, kg (rounded to whole grains of the scene's).
    #[arg(long, conflicts_with = "count")]
    mass: Option<f64>,
    /// Grains to share among the cavities (default: the scene's particles.count).
    #[arg(long)]
    count: Option<usize>,
    /// Most total length along the drive axis, cavities and walls between them, m.
    #[arg(long, default_value_t = 0.25)]
    max_length: f64,
    /// Exactly this many cavities.
    #[arg(long, conflicts_with = "max_cavities")]
    cavities: Option<usize>,
    /// At most this many cavities.
    #[arg(long, default_value_t = 3)]
    max_cavities: usize,
    /// The cavities' sides across the drive axis, m: W,H (default: the scene's container).
    #[arg(long, value_name = "W,H")]
    cross_section: Option<String>,
    /// Cavity lengths searched are multiples of this, m.
    #[arg(long, default_value_t = 0.005)]
    length_step: f64,
    /// The grains are shared among the cavities in this many equal parts.
    #[arg(long, default_value_t = 12)]
    parts: usize,
    /// Amplitudes across the band a design is scored at (evenly spaced, ends included).
    #[arg(long, default_value_t = 13)]
    points: usize,
    /// Amplitudes at which the winner and the reference designs are simulated whole (0: none).
    #[arg(long, default_value_t = 7)]
    simulate_points: usize,
    /// Most periods of each run (a run stops earlier once its steady eta's standard error is
    /// below 0.01, after at least 4 periods, or fewer if this is less).
    #[arg(long, default_value_t = 12)]
    max_periods: u32,
    /// The directory of cached runs (the table of each material and cross-section in a
    /// directory of its own); a rerun simulates only what is missing.
    #[arg(long, default_value = "gdamp-design-cache")]
    cache: PathBuf,
    /// Search on this table (a table.csv from a cache) instead of simulating one.
    #[arg(long, value_name = "CSV")]
    table: Option<PathBuf>,
    /// Runs at once (default: the available cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Runners-up to list (distinct designs).
    #[arg(long, default_value_t = 3)]
    runners_up: usize,
    /// A mesh cavity (STL) to weigh against the boxes, all the grains in it, scored over the
    /// band by the effective-gap model (docs/model.md); the best is simulated whole. Repeat for
    /// more (e.g. the thesis's shapes in fixtures/meshes/).
    #[arg(long, value_name = "STL")]
    mesh: Vec<PathBuf>,
    /// Charts: FILE.png/.svg (the simulated designs against their predictions),
    /// FILE-candidates (the predicted winner, runners-up and best single box), FILE-table-amplitudes
    /// and FILE-table-counts (the table against A / L_g).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

pub fn main(args: Args) -> CliResult {
    let base = args.scene.load()?;
    let load = |extra: &[String]| -> Result<gdamp_sim::Scene, gdamp_run::Error> {
        args.scene.load_with(extra)
    };
    let cx = Context {
        load: &load,
        say: &|line| eprintln!("{line}"),
    };
    if args.structure {
        let table = args.table.as_deref().expect("clap requires --table");
        let d = gdamp_run::design_structure::design(
            &base,
            table,
            args.max_length,
            args.length_step,
            args.max_periods,
            &args.cache.join("structure"),
            &cx,
        )?;
        if args.json {
            println!("{}", serde_json::to_string_pretty(&d)?);
        } else {
            print!("{}", gdamp_run::design_structure::render(&d));
        }
        return Ok(());
    }
    let options = DesignOptions {
        band: parse_band(args.band.as_deref().unwrap_or_default())?,
        frequency: args.frequency,
        mass: args.mass,
        count: args.count,
        max_length: args.max_length,
        cavities: args.cavities,
        max_cavities: args.max_cavities,
        cross_section: args.cross_section.as_deref().map(parse_pair).transpose()?,
        length_step: args.length_step,
        parts: args.parts,
        points: args.points,
        simulate_points: args.simulate_points,
        max_periods: args.max_periods,
        cache: args.cache.clone(),
        table: args.table.clone(),
        jobs: args.jobs,
        runners_up: args.runners_up,
        limit: args.cost.limit(),
        meshes: args.mesh.clone(),
    };
    let (out, table) = run(&options, &base, &cx)?;
    if let Some(path) = &args.plot {
        for f in write_charts(path, &out, &table)? {
            eprintln!("wrote {}", f.display());
        }
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print!("{}", render(&out));
    }
    Ok(())
}

fn parse_band(text: &str) -> CliResult<Band> {
    let (a, b) = text
        .split_once("..")
        .ok_or_else(|| format!("--band '{text}': give A_MIN..A_MAX in m (e.g. 0.01..0.07)"))?;
    let num = |s: &str| {
        s.trim()
            .parse::<f64>()
            .map_err(|_| format!("--band '{text}': '{}' is not a number (m)", s.trim()))
    };
    Ok(Band::new(num(a)?, num(b)?).map_err(|e| format!("--band: {e}"))?)
}

fn parse_pair(text: &str) -> CliResult<[f64; 2]> {
    let v: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("--cross-section '{text}': give W,H in m (e.g. 0.05,0.05)"))?;
    match v[..] {
        [w, h] if w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0 => Ok([w, h]),
        _ => Err(format!("--cross-section '{text}': give two positive lengths W,H in m").into()),
    }
}
