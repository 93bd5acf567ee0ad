//! Shared by the timing examples (`#[path]`-included; not an example itself).

/// User + system CPU seconds from a /proc stat file.
fn stat_seconds(file: &str) -> f64 {
    let stat = std::fs::read_to_string(file).unwrap();
    let fields: Vec<&str> = stat
        .rsplit(')')
        .next()
        .unwrap()
        .split_whitespace()
        .collect();
    (fields[11].parse::<f64>().unwrap() + fields[12].parse::<f64>().unwrap()) / 100.0
}

/// This thread's CPU seconds (user + system) so far, from /proc: other processes on a loaded
/// machine do not count.
#[allow(dead_code)]
pub fn cpu_seconds() -> f64 {
    stat_seconds("/proc/thread-self/stat")
}

/// The whole process's CPU seconds (user + system, every thread) so far, from /proc.
#[allow(dead_code)]
pub fn process_seconds() -> f64 {
    stat_seconds("/proc/self/stat")
}
