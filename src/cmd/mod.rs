//! One module per command.

pub mod analyze;
pub mod bench;
pub mod collide;
pub mod converge;
pub mod info;
pub mod predict;
pub mod run;
pub mod scene;
pub mod sweep;

/// Worker threads for `work` independent runs: `requested` or the machine's cores, at least
/// one and never more than there is work.
pub fn job_count(requested: Option<usize>, work: usize) -> usize {
    requested
        .unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        })
        .max(1)
        .min(work.max(1))
}
