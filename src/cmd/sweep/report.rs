//! What a sweep tells its user at the end: counts by state, the table and chart of what
//! finished, and what is left to do; or, dry, what it would run.

use std::path::Path;

use gdamp_analyze::study::write_chart;
use gdamp_run::plan::{self, Plan, VaryGroup};
use gdamp_run::sweep::{Execution, Outcome, Point, RunState};
use gdamp_run::{RunResult, SweepDir};
use gdamp_sim::Simulation;

use super::SweepCommand;
use crate::progress::opt;
use crate::scene_args::CliResult;

/// Counts by state, the table and chart of what finished, and what is left to do.
pub fn report(
    dir: &Path,
    points: &[Point],
    outcome: &Outcome,
    command: Option<&SweepCommand>,
    started: std::time::Instant,
) -> CliResult {
    let results = outcome.finished();
    let on_slurm = !matches!(outcome.execution, Execution::Ran)
        || outcome
            .found
            .iter()
            .any(|(s, _)| !matches!(s, RunState::Done | RunState::Missing));
    let mut written = Vec::new();
    if !results.is_empty() {
        written = SweepDir::at(dir).write_table(&results)?;
        let varies: Option<Vec<VaryGroup>> =
            command.and_then(|c| c.vary.iter().map(|s| plan::parse_group(s).ok()).collect());
        match (&varies, command) {
            (Some(v), Some(c)) => match gdamp_run::chart::eta_chart(
                &|o: &[String]| c.scene_args().load_with(o).ok(),
                v,
                &results,
            ) {
                Some(ch) => written.extend(write_chart(dir, "eta", &ch)?),
                None => eprintln!(
                    "no chart: the first varied key ({}) does not take numbers",
                    v[0].first().key
                ),
            },
            _ => eprintln!("no chart: {} has no command.json", dir.display()),
        }
        if let (Some(v), Some(c)) = (&varies, command) {
            use gdamp_run::response_table::{response_chart, Drawn};
            let load = |o: &[String]| c.scene_args().load_with(o).ok();
            for (name, drawn) in [("response", Drawn::Amplitude), ("phase", Drawn::Phase)] {
                if let Some(ch) = response_chart(&load, v, &results, drawn) {
                    written.extend(write_chart(dir, name, &ch)?);
                }
            }
        }
        print_table(&results);
    }
    if on_slurm {
        let counts: Vec<String> = RunState::ALL
            .iter()
            .filter(|&&s| s != RunState::Unknown || outcome.count(s) > 0)
            .map(|&s| format!("{} {}", outcome.count(s), s.name()))
            .collect();
        println!("runs: {}", counts.join(", "));
        for (p, (state, why)) in points.iter().zip(&outcome.found) {
            if let (RunState::Failed, Some(why)) = (state, why) {
                eprintln!("failed {}: {why}", p.name);
            }
        }
    }
    match &outcome.execution {
        Execution::Submitted(Some(s)) => println!(
            "submitted job {} ({} array tasks for {} runs); gdamp sweep {} --collect when it ends",
            s.job_id,
            s.tasks,
            s.runs,
            dir.display()
        ),
        Execution::Submitted(None) => {}
        Execution::Ran => println!(
            "ran {} runs, reused {} finished runs, {:.1} s wall",
            outcome.started,
            outcome.reused(),
            started.elapsed().as_secs_f64()
        ),
    }
    for w in written {
        eprintln!("wrote {}", w.display());
    }
    let without = outcome.results.iter().filter(|r| r.is_none()).count();
    // runs given to this machine's threads that still have no result were lost here
    let lost = outcome
        .results
        .iter()
        .zip(&outcome.found)
        .filter(|(r, (state, _))| r.is_none() && state.to_run())
        .count();
    if matches!(outcome.execution, Execution::Ran) && outcome.started > 0 && lost > 0 {
        return Err(format!(
            "{lost} runs have no result (see the messages above); rerun the command to retry them"
        )
        .into());
    }
    if without == 0 {
        if on_slurm {
            println!("all {} runs done", outcome.results.len());
        }
    } else if on_slurm {
        println!(
            "{without} runs to go: gdamp sweep {} --collect to gather them",
            dir.display()
        );
    } else {
        println!(
            "{without} runs have no result: rerun the sweep command to run them here, or add --slurm"
        );
    }
    Ok(())
}

/// Lists the runs, finished or to run, and runs nothing.
pub fn dry_run(varies: &[VaryGroup], points: &[Point], dir: &Path, plan: &Plan) -> CliResult {
    let finished = SweepDir::at(dir).results(points);
    let product: Vec<String> = varies
        .iter()
        .map(|g| match g.members.len() {
            1 => format!("{} ({})", g.keys(), g.count()),
            _ => format!("{} ({} together)", g.keys(), g.count()),
        })
        .collect();
    println!("varied: {}", product.join(" x "));
    for (p, r) in points.iter().zip(&finished) {
        let c = Simulation::constants_of(&p.scene);
        println!(
            "{}\t{}\tdt = {:.3e} s\t{:.0} steps per period",
            if r.is_some() { "finished" } else { "to run" },
            p.name,
            c.dt,
            c.steps_per_period
        );
    }
    let reused = finished.iter().flatten().count();
    println!(
        "{} runs ({} to run, {reused} finished), {:?}",
        points.len(),
        points.len() - reused,
        plan
    );
    Ok(())
}

fn print_table(results: &[RunResult]) {
    let mut head: Vec<String> = results
        .first()
        .map(|r| r.values.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    head.extend(
        [
            "eta_mean", "eta_std", "regime", "eta_gap", "eta_qp", "periods", "wall_s", "status",
        ]
        .map(String::from),
    );
    println!("{}", head.join("\t"));
    for r in results {
        let mut row: Vec<String> = r.values.iter().map(|(_, v)| v.clone()).collect();
        row.extend([
            opt(r.eta_mean, 4),
            opt(r.eta_std, 4),
            r.regime.clone().unwrap_or_else(|| "-".into()),
            opt(r.eta_effective_gap, 4),
            opt(r.eta_quasi_particle, 4),
            r.periods.to_string(),
            format!("{:.1}", r.wall_time),
            match &r.error_kind {
                Some(k) => format!("failed ({k})"),
                None => r.status.name().into(),
            },
        ]);
        println!("{}", row.join("\t"));
    }
}
