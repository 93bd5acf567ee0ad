//! What a sweep tells its user at the end: counts by state, the table and charts of what
//! finished, and what is left to do; or, dry, what it would run.

use std::path::Path;

use gdamp_analyze::study::write_chart;
use gdamp_sim::Simulation;

use crate::response_table::{response_chart, Drawn};
use crate::sweep::{Execution, Outcome, Point, RunResult, RunState, SweepDir};
use crate::sweep_command::{Sweep, SweepCommand};
use crate::Error;

/// Where a report's lines go, as they come: the command's answer, and notes beside it.
pub struct Console<'a> {
    pub out: &'a dyn Fn(&str),
    pub note: &'a dyn Fn(&str),
}

/// A number to `digits` places, or "-".
pub fn opt(x: Option<f64>, digits: usize) -> String {
    x.map(|v| format!("{v:.digits$}"))
        .unwrap_or_else(|| "-".into())
}

/// Counts by state, the table and charts of what finished (written into `dir`; the charts
/// need the sweep's `command`), and what is left to do; an error when runs given to this
/// machine's threads have no result.
pub fn report(
    dir: &Path,
    points: &[Point],
    outcome: &Outcome,
    command: Option<&SweepCommand>,
    started: std::time::Instant,
    console: &Console,
) -> Result<(), Error> {
    let Console { out, note } = console;
    let results = outcome.finished();
    let on_slurm = !matches!(outcome.execution, Execution::Ran)
        || outcome
            .found
            .iter()
            .any(|(s, _)| !matches!(s, RunState::Done | RunState::Missing));
    let mut written = Vec::new();
    if !results.is_empty() {
        written = SweepDir::at(dir).write_table(&results)?;
        let varies: Option<Vec<_>> = command.and_then(|c| {
            c.vary
                .iter()
                .map(|s| crate::plan::parse_group(s).ok())
                .collect()
        });
        match (&varies, command) {
            (Some(v), Some(c)) => {
                let load = |o: &[String]| c.source.load_with(o).ok();
                match crate::chart::eta_chart(&load, v, &results) {
                    Some(ch) => written.extend(write_chart(dir, "eta", &ch)?),
                    None => note(&format!(
                        "no chart: the first varied key ({}) does not take numbers",
                        v[0].first().key
                    )),
                }
                for (name, drawn) in [("response", Drawn::Amplitude), ("phase", Drawn::Phase)] {
                    if let Some(ch) = response_chart(&load, v, &results, drawn) {
                        written.extend(write_chart(dir, name, &ch)?);
                    }
                }
            }
            _ => note(&format!("no chart: {} has no command.json", dir.display())),
        }
        let table = results_table(&results);
        out(table.strip_suffix('\n').unwrap_or(&table));
    }
    if on_slurm {
        let counts: Vec<String> = RunState::ALL
            .iter()
            .filter(|&&s| s != RunState::Unknown || outcome.count(s) > 0)
            .map(|&s| format!("{} {}", outcome.count(s), s.name()))
            .collect();
        out(&format!("runs: {}", counts.join(", ")));
        for (p, (state, why)) in points.iter().zip(&outcome.found) {
            if let (RunState::Failed, Some(why)) = (state, why) {
                note(&format!("failed {}: {why}", p.name));
            }
        }
    }
    match &outcome.execution {
        Execution::Submitted(Some(s)) => out(&format!(
            "submitted job {} ({} array tasks for {} runs); gdamp sweep {} --collect when it ends",
            s.job_id,
            s.tasks,
            s.runs,
            dir.display()
        )),
        Execution::Submitted(None) => {}
        Execution::Ran => out(&format!(
            "ran {} runs, reused {} finished runs, {:.1} s wall",
            outcome.started,
            outcome.reused(),
            started.elapsed().as_secs_f64()
        )),
    }
    for w in written {
        note(&format!("wrote {}", w.display()));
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
            out(&format!("all {} runs done", outcome.results.len()));
        }
    } else if on_slurm {
        out(&format!(
            "{without} runs to go: gdamp sweep {} --collect to gather them",
            dir.display()
        ));
    } else {
        out(&format!(
            "{without} runs have no result: rerun the sweep command to run them here, or add --slurm"
        ));
    }
    Ok(())
}

/// The runs, finished or to run, each with its time step; nothing is run.
pub fn dry_run(sweep: &Sweep) -> String {
    let Sweep {
        varies,
        plan,
        points,
        dir,
    } = sweep;
    let finished = SweepDir::at(dir).results(points);
    let product: Vec<String> = varies
        .iter()
        .map(|g| match g.members.len() {
            1 => format!("{} ({})", g.keys(), g.count()),
            _ => format!("{} ({} together)", g.keys(), g.count()),
        })
        .collect();
    let mut text = format!("varied: {}\n", product.join(" x "));
    for (p, r) in points.iter().zip(&finished) {
        let c = Simulation::constants_of(&p.scene);
        text += &format!(
            "{}\t{}\tdt = {:.3e} s\t{:.0} steps per period\n",
            if r.is_some() { "finished" } else { "to run" },
            p.name,
            c.dt,
            c.steps_per_period
        );
    }
    let reused = finished.iter().flatten().count();
    text + &format!(
        "{} runs ({} to run, {reused} finished), {:?}\n",
        points.len(),
        points.len() - reused,
        plan
    )
}

/// The finished runs' values and results, a tab-separated line each under a header.
pub fn results_table(results: &[RunResult]) -> String {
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
    let mut text = head.join("\t") + "\n";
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
        text += &(row.join("\t") + "\n");
    }
    text
}
