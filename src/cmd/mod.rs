//! One module per command.

pub mod analyze;
pub mod bench;
pub mod collide;
pub mod converge;
pub mod design;
pub mod export;
pub mod import;
pub mod info;
pub mod mesh;
pub mod predict;
pub mod run;
pub mod scene;
pub mod sweep;

/// CPU time of the calling thread, s (Linux: /proc/thread-self/schedstat, in ns): a cost that
/// other load on a shared machine does not inflate, unlike wall time.
pub fn thread_cpu_time() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns as f64 * 1e-9)
}
