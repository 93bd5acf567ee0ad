//! Run and record: a simulation in, a finished log and what the run did out.

use std::path::Path;

use gdamp_record::{LogWriter, WriterOptions, CONTACTS_METADATA_NAME, COST_METADATA_NAME};
use gdamp_sim::observer::{Observer, ObserverError, PeriodSummary, Sampling};
use gdamp_sim::snapshot::Snapshot;
use gdamp_sim::{SimError, Simulation};

use crate::estimate::{Estimate, Estimating, RunCost};
use crate::plan::Plan;
use crate::recorder::{metadata, Recorder};
pub use crate::watch::{Unwatched, Watch};
use crate::Error;

/// What a recorded run did.
#[derive(Debug)]
pub struct Recording {
    /// Every period it finished, in order.
    pub periods: Vec<PeriodSummary>,
    /// The simulation's step when it stopped.
    pub steps: u64,
    /// The log's size, bytes.
    pub log_bytes: u64,
    /// Wall time of the run and of finishing its log, s.
    pub wall_time: f64,
    /// Why the run stopped before its plan was done; the log keeps what was recorded.
    pub failure: Option<SimError>,
}

impl Recording {
    /// The efficiency of every period.
    pub fn efficiencies(&self) -> Vec<f64> {
        self.periods.iter().map(|p| p.efficiency).collect()
    }

    /// Every period's times, dissipated work and efficiency, a line each, and the mean
    /// efficiency over the last half of them; nothing without a period.
    pub fn periods_table(&self) -> String {
        let periods = &self.periods;
        if periods.is_empty() {
            return String::new();
        }
        let mut text = format!(
            "{:>6} {:>10} {:>10} {:>12} {:>10}\n",
            "period", "t_start", "t_end", "E_diss [J]", "eta"
        );
        for p in periods {
            text += &format!(
                "{:>6} {:>10.4} {:>10.4} {:>12.5e} {:>10.4}\n",
                p.index, p.t_start, p.t_end, p.work, p.efficiency
            );
        }
        let tail = &periods[periods.len() / 2..];
        let mean = tail.iter().map(|p| p.efficiency).sum::<f64>() / tail.len() as f64;
        text + &format!("mean eta over the last {} periods: {mean:.4}\n", tail.len())
    }

    /// The log at `log`: its size, the run's wall time and the time per step, one line.
    pub fn summary(&self, log: &Path) -> String {
        format!(
            "log {} ({:.1} MB), {:.1} s wall, {:.2} us/step",
            log.display(),
            self.log_bytes as f64 / 1e6,
            self.wall_time,
            self.wall_time * 1e6 / (self.steps.max(1)) as f64
        )
    }
}

/// Runs `sim` until `plan` is done and records it as a new log at `log` (replacing any file
/// there): metadata first (`resumed_from` names the log a resumed run continues), then what the
/// engine reports on its own sampling grid, flushed each period. A failure of the simulation is
/// part of the recording; an error is returned only when the log cannot be written.
pub fn record(
    sim: &mut Simulation,
    plan: &Plan,
    log: &Path,
    resumed_from: Option<&str>,
    watch: &mut dyn Watch,
) -> Result<Recording, Error> {
    let started = std::time::Instant::now();
    let writer = LogWriter::create(log, WriterOptions::default())?;
    let sampling = sim.sampling();
    let mut recorder = Recorder::new(writer, &sampling);
    recorder.watch = Box::new(watch);
    if let Some(g) = sim.scene().grains() {
        recorder.writer.set_species(&g.species);
    }
    recorder.planned_end =
        sim.step_index() + (plan.max_periods() as f64 * sim.constants().steps_per_period) as u64;
    let first_step = sim.step_index();
    let estimate = Estimate::at_step(sim.scene(), sim.dt(), plan.max_periods());
    let mut meta = metadata(sim, resumed_from);
    meta.estimate = Some(estimate.to_json());
    recorder.writer.write_metadata(&meta.to_map())?;
    let failure = run_plan_while(sim, plan, &sampling, &mut recorder, |r| {
        r.watch.keep_going()
    })
    .1
    .err();
    let Recorder {
        mut writer,
        periods,
        ..
    } = recorder;
    if let Some(parts) = sim.dissipated_by_contact() {
        let e = sim.energy();
        let whole = e.dissipated_normal + e.dissipated_tangential + e.dissipated_sliding;
        let mut record: std::collections::BTreeMap<String, String> = parts
            .into_iter()
            .map(|(name, d)| (name, d.to_string()))
            .collect();
        record.insert("total".into(), whole.to_string());
        writer.write_metadata_named(CONTACTS_METADATA_NAME, &record)?;
    }
    // what the run cost, beside what it was estimated to cost
    let cost = RunCost {
        steps: sim.step_index() - first_step,
        periods: periods.len() as u32,
        wall_seconds: started.elapsed().as_secs_f64(),
    };
    writer.write_metadata_named(COST_METADATA_NAME, &cost.to_metadata())?;
    // keep what was recorded even when the run failed
    let stats = writer.finish()?;
    Ok(Recording {
        periods,
        steps: sim.step_index(),
        log_bytes: stats.bytes,
        wall_time: started.elapsed().as_secs_f64(),
        failure,
    })
}

/// Runs `sim` a period at a time until `plan` is done or the simulation fails, reporting to
/// `observer` on `sampling`'s grid; the efficiency of every period it finished, and how it
/// ended. The engine's calls are those of one long run: going a period at a time changes no
/// sample, it only lets the plan look at every period's efficiency.
pub fn run_plan(
    sim: &mut Simulation,
    plan: &Plan,
    sampling: &Sampling,
    observer: &mut dyn Observer,
) -> (Vec<f64>, Result<(), SimError>) {
    run_plan_while(sim, plan, sampling, observer, |_| true)
}

/// [`run_plan`] that also stops, between periods, once `keep_going` says false (the outcome is
/// then `Ok`: the periods run so far are all there is).
fn run_plan_while<O: Observer + ?Sized>(
    sim: &mut Simulation,
    plan: &Plan,
    sampling: &Sampling,
    observer: &mut O,
    mut keep_going: impl FnMut(&mut O) -> bool,
) -> (Vec<f64>, Result<(), SimError>) {
    let mut tally = Tally {
        inner: observer,
        efficiencies: Vec::new(),
    };
    let mut outcome = Ok(());
    while outcome.is_ok() && !plan.done(&tally.efficiencies) && keep_going(tally.inner) {
        outcome = sim.run_periods(1, sampling, &mut tally);
    }
    (tally.efficiencies, outcome)
}

/// Passes everything on and keeps each period's efficiency.
struct Tally<'a, O: ?Sized> {
    inner: &'a mut O,
    efficiencies: Vec<f64>,
}

impl<O: Observer + ?Sized> Observer for Tally<'_, O> {
    fn wall(&mut self, s: &gdamp_sim::observer::WallSample) -> Result<(), ObserverError> {
        self.inner.wall(s)
    }
    fn frame(&mut self, f: &gdamp_sim::observer::Frame<'_>) -> Result<(), ObserverError> {
        self.inner.frame(f)
    }
    fn energy(&mut self, e: &gdamp_sim::energy::EnergySample) -> Result<(), ObserverError> {
        self.inner.energy(e)
    }
    fn period(&mut self, p: &PeriodSummary) -> Result<(), ObserverError> {
        self.efficiencies.push(p.efficiency);
        self.inner.period(p)
    }
    fn snapshot(&mut self, s: &Snapshot) -> Result<(), ObserverError> {
        self.inner.snapshot(s)
    }
    fn progress(&mut self, step: u64, end: u64) {
        self.inner.progress(step, end)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Stops the run once it has seen `after` periods.
    struct StopAfter {
        after: usize,
        seen: usize,
    }

    impl Watch for StopAfter {
        fn period(&mut self, _period: &PeriodSummary) {
            self.seen += 1;
        }
        fn keep_going(&mut self) -> bool {
            self.seen < self.after
        }
    }

    #[test]
    fn a_watch_that_says_stop_ends_the_run_between_periods_with_its_log_finished() {
        let scene =
            gdamp_sim::Scene::from_toml(include_str!("../../../fixtures/scenes/small-fast.toml"))
                .unwrap();
        let dir = std::env::temp_dir().join(format!("gdamp-run-stop-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let log = dir.join("stopped.mcap");
        let mut sim = Simulation::new(&scene).unwrap();
        let mut watch = StopAfter { after: 1, seen: 0 };
        let rec = record(&mut sim, &Plan::Periods(3), &log, None, &mut watch).unwrap();
        assert_eq!(rec.periods.len(), 1);
        assert!(rec.failure.is_none());
        let reader = gdamp_record::LogReader::open(&log).unwrap();
        assert!(reader.is_complete(), "the stopped run's log is finished");
        assert_eq!(reader.message_count(gdamp_record::topic::PERIOD), 1);
        let (_, analysis) = gdamp_analyze::analyse_log(&log).unwrap();
        assert_eq!(analysis.periods.len(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
