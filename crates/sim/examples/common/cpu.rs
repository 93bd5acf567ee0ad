//! Shared by the timing examples (`#[path]`-included; not an example itself).

/// This thread's CPU seconds (user + system) so far, from /proc: other processes on a loaded
/// machine do not count.
pub fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").unwrap();
    let fields: Vec<&str> = stat
        .rsplit(')')
        .next()
        .unwrap()
        .split_whitespace()
        .collect();
    (fields[11].parse::<f64>().unwrap() + fields[12].parse::<f64>().unwrap()) / 100.0
}
