//! The run's schedule: drive periods on the step grid, and what the observer is given when.

use super::Engine;
use crate::contact::{NormalLaw, TangentialLaw};
use crate::error::SimError;
use crate::observer::{Frame, Observer, ObserverError, PeriodSummary, Sampling, WallSample};
use crate::walls::Walls;

impl<N: NormalLaw, T: TangentialLaw, W: Walls> Engine<N, T, W> {
    pub(super) fn period_boundary(&self, k: u64) -> u64 {
        (k as f64 * self.constants.steps_per_period).round() as u64
    }

    /// Index of the period the current step lies in (boundary steps belong to the period they end).
    pub(super) fn periods_done(&self) -> u64 {
        let mut k = (self.step as f64 / self.constants.steps_per_period).floor() as u64;
        while self.period_boundary(k + 1) <= self.step {
            k += 1;
        }
        while k > 0 && self.period_boundary(k) > self.step {
            k -= 1;
        }
        k
    }

    pub(super) fn run_periods(
        &mut self,
        periods: u64,
        sampling: &Sampling,
        observer: &mut dyn Observer,
    ) -> Result<(), SimError> {
        let obs = |e: ObserverError| SimError::Observer(e.to_string());
        let first = self.periods_done();
        let last = first + periods;
        let end_step = self.period_boundary(last);
        let mut period = first;
        let mut period_start_work = self.books.acc.wall_work;
        let mut period_start_step = self.period_boundary(first);
        if period_start_step != self.step {
            // resumed mid-period: the summary of this period would be partial
            period_start_step = self.step;
        }
        let check_every = self.scene.limits.check_every;
        let due = |every: u64, step: u64| every > 0 && step.is_multiple_of(every);
        if self.step == 0 {
            self.emit(sampling, observer, true).map_err(obs)?;
        }
        while self.step < end_step {
            self.step()?;
            let s = self.step;
            if s.is_multiple_of(check_every) {
                self.check_health()?;
                observer.progress(s, end_step);
            }
            if due(sampling.wall_every, s)
                || due(sampling.frame_every, s)
                || due(sampling.energy_every, s)
            {
                self.emit(sampling, observer, false).map_err(obs)?;
            }
            if s == self.period_boundary(period + 1) {
                // a /wall sample on every period boundary, so that a log's periods (and its
                // cavities') are measured exactly whatever the step
                if sampling.wall_every > 0 && !s.is_multiple_of(sampling.wall_every) {
                    observer.wall(&self.wall_sample()).map_err(obs)?;
                }
                let work = self.books.acc.wall_work - period_start_work;
                let e_max = self.constants.e_max;
                let summary = PeriodSummary {
                    index: period as u32,
                    t_start: period_start_step as f64 * self.constants.dt,
                    t_end: self.time(),
                    step_start: period_start_step,
                    step_end: s,
                    work,
                    e_max,
                    efficiency: if e_max > 0.0 { work / e_max } else { 0.0 },
                };
                period += 1;
                period_start_work = self.books.acc.wall_work;
                period_start_step = s;
                self.check_health()?;
                observer.period(&summary).map_err(obs)?;
                let every = sampling.snapshot_every_periods as u64;
                if every > 0 && period.is_multiple_of(every) {
                    observer.snapshot(&self.snapshot()).map_err(obs)?;
                }
            }
        }
        observer.progress(self.step, end_step);
        Ok(())
    }

    /// Calls the observer for whatever is due at this step (everything at `all`).
    fn emit(
        &mut self,
        sampling: &Sampling,
        observer: &mut dyn Observer,
        all: bool,
    ) -> Result<(), ObserverError> {
        let s = self.step;
        let due = |every: u64| every > 0 && (all || s.is_multiple_of(every));
        if due(sampling.wall_every) {
            observer.wall(&self.wall_sample())?;
        }
        if due(sampling.energy_every) {
            observer.energy(&self.energy())?;
            self.books.max_overlap = 0.0;
        }
        if due(sampling.frame_every) {
            let t = self.time();
            let dt = self.constants.dt;
            let p = &self.particles;
            let (velocities, spins) = (p.full_velocities(dt), p.full_spins(dt));
            observer.frame(&Frame {
                time: t,
                step: s,
                radius: p.radius,
                radii: p.grains.as_ref().map_or(&[], |g| &g.radius),
                positions: &p.positions,
                velocities: &velocities,
                angular_velocities: &spins,
                container_centre: self.motion.centre,
                outline: &self.outline,
            })?;
        }
        Ok(())
    }

    pub(super) fn wall_sample(&self) -> WallSample {
        let t = self.time();
        let imp = self.books.acc.impulse;
        let (position, velocity) = self.container.position_velocity(t, self.constants.dt);
        WallSample {
            time: t,
            step: self.step,
            position,
            velocity,
            force: self.books.wall_force.iter().sum(),
            wall_force: self.books.wall_force.clone(),
            wall_work: self.books.wall_work.clone(),
            wall_impulse: self.books.wall_impulse.clone(),
            wall_contacts: self.books.per_wall_contacts.clone(),
            work: self.books.acc.wall_work,
            impulse: crate::Vec3::new(imp[0], imp[1], imp[2]),
            contacts: self.books.wall_contacts,
        }
    }
}
