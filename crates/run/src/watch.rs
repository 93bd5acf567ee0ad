//! What a run tells whoever watches it (a progress bar, lines on stderr), apart from what it
//! records.

use gdamp_sim::observer::PeriodSummary;

/// What a run tells whoever watches it (progress bars, lines on stderr); by default nothing.
pub trait Watch {
    /// Every check interval: the run's step and the step it is planned to end at.
    fn steps(&mut self, _step: u64, _end: u64) {}
    /// A period ended (and, when recorded, is flushed to the log: a kill no longer loses it).
    fn period(&mut self, _period: &PeriodSummary) {}
    /// Asked before every period: false stops the run there, its log finished as for a failed
    /// run (what it recorded kept, its summary written). The Python package stops on Ctrl-C.
    fn keep_going(&mut self) -> bool {
        true
    }
}

/// Watches nothing.
pub struct Unwatched;
impl Watch for Unwatched {}

impl<W: Watch + ?Sized> Watch for &mut W {
    fn steps(&mut self, step: u64, end: u64) {
        (**self).steps(step, end)
    }
    fn period(&mut self, period: &PeriodSummary) {
        (**self).period(period)
    }
    fn keep_going(&mut self) -> bool {
        (**self).keep_going()
    }
}
