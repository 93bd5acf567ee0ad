//! Progress a user watches: one run's bar on a terminal (else a line per period), a sweep's
//! bars (a bar per running run above one over every period), or a line per run and, in a
//! Slurm task, per period.

use std::io::IsTerminal;

use gdamp_sim::observer::PeriodSummary;
use gdamp_sim::Simulation;

use crate::record::{Unwatched, Watch};
use crate::sweep::{Point, RunResult, SweepWatch};

/// The sweep's progress on a terminal: a bar per running run above one over every period to
/// run; a line per finished run either way (and, in a Slurm task, per period).
pub struct Lines {
    pub bars: Option<Bars>,
    /// A line per period too: a Slurm task's output, where no one watches a bar.
    pub per_period: bool,
}

pub struct Bars {
    multi: indicatif::MultiProgress,
    pub overall: indicatif::ProgressBar,
}

impl Lines {
    /// Bars when stderr is a terminal and there are `periods` to run.
    pub fn for_terminal(periods: u64) -> Lines {
        let bars = (std::io::stderr().is_terminal() && periods > 0).then(|| {
            let multi = indicatif::MultiProgress::new();
            let overall = multi.add(indicatif::ProgressBar::new(periods));
            overall.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix:>24.bold} {bar:20} {pos}/{len} periods, {elapsed}, ETA {eta}",
                )
                .expect("static template"),
            );
            overall.set_prefix("sweep");
            Bars { multi, overall }
        });
        Lines {
            bars,
            per_period: false,
        }
    }

    /// No bars: a line per finished run, and with `per_period` per period (a Slurm task).
    pub fn plain(per_period: bool) -> Lines {
        Lines {
            bars: None,
            per_period,
        }
    }

    /// Takes the bars off the terminal once the sweep is over.
    pub fn finish(&self) {
        if let Some(b) = &self.bars {
            b.overall.finish_and_clear();
        }
    }

    fn line(&self, text: String) {
        match &self.bars {
            Some(b) => {
                let _ = b.multi.println(text);
            }
            None => eprintln!("{text}"),
        }
    }
}

/// A run's values (its name where it has none) in at most 24 characters: the end, which
/// tells runs apart.
fn short_name(point: &Point) -> String {
    let text = if point.values.is_empty() {
        point.name.clone()
    } else {
        let v: Vec<&str> = point.values.iter().map(|(_, v)| v.as_str()).collect();
        v.join(" ")
    };
    let n = text.chars().count();
    if n <= 24 {
        return text;
    }
    let tail: String = text.chars().skip(n - 23).collect();
    format!("…{tail}")
}

/// One run's bar (steps), and the overall bar moved a period at a time; the run's bar goes
/// when the run ends.
struct RunBar<'a> {
    bars: &'a Bars,
    bar: indicatif::ProgressBar,
}

impl Watch for RunBar<'_> {
    fn steps(&mut self, step: u64, end: u64) {
        self.bar.set_length(end);
        self.bar.set_position(step);
    }

    fn period(&mut self, p: &PeriodSummary) {
        self.bars.overall.inc(1);
        self.bar
            .set_message(format!("period {} eta {:.4}", p.index + 1, p.efficiency));
    }
}

impl Drop for RunBar<'_> {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
        self.bars.multi.remove(&self.bar);
    }
}

/// A line per period flushed to the log.
struct PeriodLines<'a> {
    name: &'a str,
}

impl Watch for PeriodLines<'_> {
    fn period(&mut self, p: &PeriodSummary) {
        eprintln!(
            "{}: period {} ends at t = {} s: eta {:.4} (flushed to the log)",
            self.name, p.index, p.t_end, p.efficiency
        );
    }
}

impl SweepWatch for Lines {
    fn started<'a>(&'a self, point: &'a Point) -> Box<dyn Watch + 'a> {
        if let Some(bars) = &self.bars {
            let bar = bars
                .multi
                .insert_before(&bars.overall, indicatif::ProgressBar::new(1));
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix:>24} {bar:20} {percent:>3}% {msg} ETA {eta}",
                )
                .expect("static template"),
            );
            bar.set_prefix(short_name(point));
            return Box::new(RunBar { bars, bar });
        }
        if self.per_period {
            eprintln!("start {}", point.name);
            return Box::new(PeriodLines { name: &point.name });
        }
        Box::new(Unwatched)
    }

    fn finished(&self, point: &Point, result: &Result<RunResult, String>) {
        let line = match result {
            Ok(r) => {
                if let Some(b) = &self.bars {
                    // a run that stopped early gives back the periods it did not need
                    b.overall
                        .inc(point.plan.max_periods().saturating_sub(r.periods) as u64);
                }
                match &r.error {
                    None => format!(
                        "done {}: eta {} in {} periods, {:.1} s",
                        r.name,
                        r.eta_mean.map_or("-".into(), |e| format!("{e:.4}")),
                        r.periods,
                        r.wall_time
                    ),
                    Some(e) => format!("failed {}: {e}", r.name),
                }
            }
            Err(e) => format!("lost {}: {e}", point.name),
        };
        self.line(line);
    }
}

/// One run's progress: a bar of its steps on a terminal; else a line per period flushed to the
/// log.
pub struct RunProgress {
    bar: Option<indicatif::ProgressBar>,
}

impl RunProgress {
    /// A bar over the `periods` to run when stderr is a terminal.
    pub fn for_terminal(sim: &Simulation, periods: u32) -> RunProgress {
        let bar = std::io::stderr().is_terminal().then(|| {
            let spp = sim.constants().steps_per_period;
            let dt = sim.dt();
            let bar = indicatif::ProgressBar::new((periods as f64 * spp) as u64);
            let style = indicatif::ProgressStyle::with_template(
                "{bar:30} period {msg} | {human_pos}/{human_len} steps | {per_sec} | ETA {eta}",
            )
            .expect("static template");
            bar.set_style(style.with_key(
                "msg",
                move |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    let step = s.pos() as f64;
                    let _ = write!(w, "{:.2} (t = {:.4} s)", step / spp, step * dt);
                },
            ));
            bar
        });
        RunProgress { bar }
    }

    /// Takes the bar off the terminal once the run is over.
    pub fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

impl Watch for RunProgress {
    fn steps(&mut self, step: u64, end: u64) {
        if let Some(bar) = &self.bar {
            bar.set_length(end);
            bar.set_position(step);
        }
    }

    fn period(&mut self, p: &PeriodSummary) {
        if self.bar.is_none() {
            // stderr may be gone (a closed pipe): the run goes on regardless
            use std::io::Write as _;
            let _ = writeln!(
                std::io::stderr(),
                "period {} ends at t = {} s: eta {:.4} (flushed to the log)",
                p.index,
                p.t_end,
                p.efficiency
            );
        }
    }
}
