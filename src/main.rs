//! gdamp: simulate, record and re-analyse granular dampers. This binary only parses, calls the
//! crates and prints.

mod cmd;
mod scene_args;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "gdamp",
    version,
    about = "Granular damper simulation (soft-sphere DEM), MCAP logs and analysis"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene (the built-in seed scene without SCENE) and record it as an MCAP log.
    Run(cmd::run::Args),
    /// One head-on collision: measured restitution and contact time against the theory.
    Collide(cmd::collide::Args),
    /// Time the engine on a scene from a formed state.
    Bench(cmd::bench::Args),
    /// What a log holds: channels, counts, time span, the scene, whether it is complete.
    Info(cmd::info::Args),
    /// Print the fully resolved scene (defaults filled in) as TOML.
    Scene(cmd::scene::Args),
    /// Analyse a log: eta per period, steady state, regime, quasi-particle model; tables, charts.
    Analyze(cmd::analyze::Args),
    /// The quasi-particle model's eta for a scene, without simulating.
    Predict(cmd::predict::Args),
    /// Run every combination of --vary values as its own recorded run, in parallel, resumable;
    /// a results table and a chart of eta.
    Sweep(cmd::sweep::Args),
    /// Cost against accuracy: the scene at a ladder of time steps with both contact models.
    Converge(cmd::converge::Args),
    /// Write the thesis's chapter-4.2 cavities (cube, hour-glass, sphere, hexagon, obstacle) at
    /// the seed cube's volume as STL meshes.
    Mesh(cmd::mesh::Args),
    /// The damper (cavities and their grains) whose worst eta over a band of amplitudes is
    /// highest, from a cached table of simulated cavities; the winner simulated whole.
    Design(cmd::design::Args),
    /// Write a log's frames for other tools: VTK files and a .pvd time index for ParaView.
    Export(cmd::export::Args),
    /// Translate a LIGGGHTS input script into a gdamp scene, listing by line what does not map.
    Import(cmd::import::Args),
}

/// A reader that stops early (`gdamp scene | head`) closes stdout; `println!` then fails. That
/// is the reader's choice, not an error: end quietly, as `ripgrep` does, instead of a panic
/// message. Other panics keep the default report.
fn end_quietly_on_closed_stdout() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.starts_with("failed printing to stdout") && message.contains("Broken pipe") {
            std::process::exit(0);
        }
        default(info);
    }));
}

fn main() {
    end_quietly_on_closed_stdout();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(a) => cmd::run::main(a),
        Command::Collide(a) => cmd::collide::main(a),
        Command::Bench(a) => cmd::bench::main(a),
        Command::Info(a) => cmd::info::main(a),
        Command::Scene(a) => cmd::scene::main(a),
        Command::Analyze(a) => cmd::analyze::main(a),
        Command::Predict(a) => cmd::predict::main(a),
        Command::Sweep(a) => cmd::sweep::main(a),
        Command::Converge(a) => cmd::converge::main(a),
        Command::Mesh(a) => cmd::mesh::main(a),
        Command::Export(a) => cmd::export::main(a),
        Command::Import(a) => cmd::import::main(a),
        Command::Design(a) => cmd::design::main(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
