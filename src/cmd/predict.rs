//! `gdamp predict`: eta for a scene without simulating: the effective-gap model
//! (docs/model.md), with its uncertainty, and the plain quasi-particle model, whose layer is the
//! grains' volume at a random-packing solid fraction. A multicomponent damper gets both per
//! cavity and combined.

use gdamp_analyze::quasi::DEFAULT_PACKING;
pub use gdamp_run::predict::{effective_gap, model, Model};

use crate::scene_args::{CliResult, SceneArgs};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// Solid fraction of the packed layer (random packing of spheres: 0.55 loose to 0.64 close).
    #[arg(long, default_value_t = DEFAULT_PACKING)]
    packing: f64,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// A structure's response curve by harmonic balance, the damper as the viscous damper of
    /// this prescribed-drive sweep's eta(A) (its results.csv over drive.amplitude).
    #[arg(long, value_name = "RESULTS_CSV")]
    response: Option<std::path::PathBuf>,
    /// Forcing frequencies for --response, Hz: a list or START..STOP:N.
    #[arg(long, default_value = "4.0..6.0:41")]
    frequencies: String,
    /// A simulated structure sweep's results.csv to draw beside the prediction (--plot).
    #[arg(long, value_name = "RESULTS_CSV")]
    simulated: Option<std::path::PathBuf>,
    /// Where to draw the predicted response (FILE.svg and FILE.png).
    #[arg(long, value_name = "FILE")]
    plot: Option<std::path::PathBuf>,
}

fn response(args: &Args, table: &std::path::Path) -> CliResult {
    use gdamp_run::predict_response::{predict_response, response_chart, simulated_curve};
    let scene = args.scene.load()?;
    let spec = format!("drive.forcing_frequency={}", args.frequencies);
    let vary = gdamp_run::plan::parse_vary(&spec).map_err(|e| format!("--frequencies: {e}"))?;
    let frequencies: Vec<f64> = vary
        .values
        .iter()
        .map(|v| {
            v.parse::<f64>()
                .map_err(|_| format!("--frequencies: {v} is not a number of Hz"))
        })
        .collect::<Result<_, _>>()?;
    let balances = predict_response(&scene, table, &frequencies)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&balances)?);
    } else {
        println!("forcing Hz  empty mm  predicted mm (every root)  eta   c_eq N s/m");
        for b in &balances {
            let roots: Vec<String> = b
                .roots
                .iter()
                .map(|r| {
                    format!(
                        "{:.3}{}",
                        r.amplitude * 1e3,
                        if r.extrapolated { "*" } else { "" }
                    )
                })
                .collect();
            let last = b.roots.last();
            println!(
                "{:>10.4}  {:>8.3}  {:<26}  {:.3}  {:.3}",
                b.forcing_frequency,
                b.amplitude_empty * 1e3,
                roots.join(", "),
                last.map_or(f64::NAN, |r| r.eta),
                last.map_or(f64::NAN, |r| r.equivalent_damping),
            );
        }
        println!("(* eta extrapolated beyond the table's amplitudes)");
    }
    if let Some(plot) = &args.plot {
        let simulated = match &args.simulated {
            Some(p) => simulated_curve(p, &scene)?,
            None => Vec::new(),
        };
        let label = match (
            scene.drive.force,
            scene.structure.as_ref().and_then(|s| s.base_amplitude),
        ) {
            (Some(f), _) if f != 0.0 => format!("F = {f} N"),
            (_, Some(a)) => format!("A_b = {} mm", a * 1e3),
            _ => String::new(),
        };
        let chart = response_chart(&balances, &simulated, &label);
        let dir = plot
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(std::path::Path::new("."));
        let name = plot
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("response");
        for w in gdamp_analyze::study::write_chart(dir, name, &chart)? {
            eprintln!("wrote {}", w.display());
        }
    }
    Ok(())
}

pub fn main(args: Args) -> CliResult {
    if let Some(table) = &args.response {
        return response(&args, table);
    }
    let scene = args.scene.load()?;
    let m = model(&scene, args.packing)?;
    // a prescribed drive's failure is the command's error; a carried container (spring,
    // structure) has no prescribed amplitude, and the model says so beside the rest
    let gap = effective_gap(&scene, scene.drive.amplitude).map_err(|e| e.to_string());
    if let (true, Err(e)) = (scene.drive.kind.is_sine(), &gap) {
        return Err(e.clone().into());
    }
    let text = if args.json {
        // the quasi-particle model's fields as before, the effective-gap model beside them
        let mut v = match &m {
            Model::Box(p) => serde_json::to_value(p)?,
            Model::Cavities(p) => serde_json::to_value(p)?,
        };
        v["effective_gap"] = match &gap {
            Ok(g) => serde_json::to_value(g)?,
            Err(reason) => serde_json::json!({ "reason": reason }),
        };
        serde_json::to_string_pretty(&v)? + "\n"
    } else {
        let quasi = match &m {
            Model::Box(p) => gdamp_analyze::report::render_prediction(&scene.name, p),
            Model::Cavities(p) => gdamp_analyze::report::render_cavities_prediction(&scene.name, p),
        };
        let gap = match &gap {
            Ok(g) => gdamp_analyze::report::render_effective_gap(g),
            Err(reason) => format!("effective-gap model: none: {reason}\n"),
        };
        gap + "\nquasi-particle model, gap from the packing:\n" + &quasi
    };
    print!("{text}");
    Ok(())
}
