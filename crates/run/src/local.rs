//! Running a sweep's points on this machine's threads.

use crate::estimate::{Estimate, Estimating};
use crate::sweep::{run_point, Execution, Executor, Point, Queued, SweepDir, SweepWatch};
use crate::threads::{job_count, parallel_map};
use crate::Error;

/// The points `todo` longest first, by their estimates (their steps known by now, or found here
/// on `threads`), the others in their order: a sweep then ends on short runs side by side, not
/// on one long run alone.
pub fn longest_first(points: &[Point], todo: &[usize], threads: usize) -> Vec<usize> {
    let cost = parallel_map(threads, todo, |i| {
        let p = &points[i];
        // the ordering needs the estimate alone, not the machine's budget a preflight reads
        gdamp_sim::setup::checked_time_step(&p.scene).map_or(0.0, |dt| {
            Estimate::at_step(&p.scene, dt, p.plan.max_periods()).wall_seconds
        })
    });
    let mut order: Vec<usize> = (0..todo.len()).collect();
    order.sort_by(|&a, &b| cost[b].total_cmp(&cost[a]));
    order.into_iter().map(|k| todo[k]).collect()
}

/// Runs a sweep's points on threads of this machine.
#[derive(Clone, Copy, Debug)]
pub struct Local {
    /// Runs at once (None: the available cores).
    pub jobs: Option<usize>,
}

impl Local {
    pub fn new(jobs: Option<usize>) -> Local {
        Local { jobs }
    }

    /// The threads it runs `work` points on.
    pub fn threads(&self, work: usize) -> usize {
        job_count(self.jobs, work)
    }
}

impl Executor for Local {
    fn execute(
        &self,
        dir: &SweepDir,
        points: &[Point],
        todo: &[usize],
        watch: &dyn SweepWatch,
    ) -> Result<Execution, Error> {
        let threads = self.threads(todo.len());
        let order = longest_first(points, todo, threads);
        parallel_map(threads, &order, |i| {
            let point = &points[i];
            let mut run = watch.started(point);
            let result = run_point(dir, point, &mut *run).map_err(|e| e.to_string());
            drop(run);
            watch.finished(point, &result);
        });
        Ok(Execution::Ran)
    }

    /// A sweep run here may have been handed to Slurm before: what Slurm still holds of it
    /// stays there.
    fn queued(&self, dir: &SweepDir, names: &[&str]) -> Result<Vec<Option<Queued>>, Error> {
        crate::slurm::queue_states(dir, names)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Plan;

    #[test]
    fn a_sweep_starts_its_longest_runs_first() {
        // more grains and more periods cost more; a scene whose step is refused costs nothing
        let point = |name: &str, keys: &[&str], periods| {
            let keys: Vec<String> = keys.iter().map(|k| k.to_string()).collect();
            let scene = gdamp_sim::Scene::seed_with(&keys).unwrap();
            Point::new(name.into(), vec![], scene, Plan::Periods(periods))
        };
        let points = vec![
            point("small", &["particles.count=50"], 2),
            point("refused", &["time.dt=1.0"], 2),
            point("large", &["particles.count=500"], 2),
            point("long", &["particles.count=500"], 20),
        ];
        let order = longest_first(&points, &[0, 1, 2, 3], 2);
        let names: Vec<&str> = order.iter().map(|&i| points[i].name.as_str()).collect();
        assert_eq!(names, ["long", "large", "small", "refused"]);
        assert_eq!(longest_first(&points, &[2, 0], 1), [2, 0]);
    }
}
