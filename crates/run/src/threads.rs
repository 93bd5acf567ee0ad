//! This machine's threads: how many a batch of runs takes, a map over them, a thread's CPU time.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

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

/// `f` of every item of `order`, on `threads` threads, each taking the next item when it is
/// free (so the items first in `order` start first); the values in the order of `order`.
pub fn parallel_map<T: Send>(
    threads: usize,
    order: &[usize],
    f: impl Fn(usize) -> T + Sync,
) -> Vec<T> {
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<(usize, T)>> = Mutex::new(Vec::with_capacity(order.len()));
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&i) = order.get(k) else { break };
                let value = f(i);
                done.lock().expect("no worker panics").push((k, value));
            });
        }
    });
    let mut done = done.into_inner().expect("no worker panics");
    done.sort_by_key(|(k, _)| *k);
    done.into_iter().map(|(_, v)| v).collect()
}

/// CPU time of the calling thread, s (Linux: /proc/thread-self/schedstat, in ns): a cost that
/// other load on a shared machine does not inflate, unlike wall time.
pub fn thread_cpu_time() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns as f64 * 1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pool_maps_every_item_once_in_order() {
        let order: Vec<usize> = (0..50).rev().collect();
        for threads in [1, 3, 8] {
            let got = parallel_map(threads, &order, |i| i * 2);
            assert_eq!(got, order.iter().map(|i| i * 2).collect::<Vec<_>>());
        }
        assert!(parallel_map(4, &[], |i| i).is_empty());
        assert_eq!(job_count(Some(0), 5), 1);
        assert_eq!(job_count(Some(8), 3), 3);
    }
}
