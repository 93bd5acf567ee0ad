//! Writes a synthetic gdamp log (no physics, the seed scene's sizes and default rates) and
//! reports its size and write speed.
//!
//!     cargo run -p gdamp-record --example write_demo -- /tmp/demo.mcap [--periods N] [--small]
//!
//! `--small` writes a few particles and periods (the conformance fixture); otherwise 507
//! particles, 2000 wall samples, 100 frames and 200 energy samples per period.

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use gdamp_record::WriterOptions;

fn main() {
    let mut args = std::env::args().skip(1);
    let mut path = None;
    let mut demo = common::Demo::seed();
    let mut periods = None;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--periods" => periods = args.next().and_then(|s| s.parse().ok()),
            "--small" => demo = common::Demo::small(),
            _ => path = Some(a),
        }
    }
    let Some(path) = path else {
        eprintln!("usage: write_demo PATH [--periods N] [--small]");
        std::process::exit(2);
    };
    if let Some(p) = periods {
        demo.periods = p;
    }
    let start = Instant::now();
    let (written, stats) = common::write_demo(path.as_ref(), demo, WriterOptions::new());
    let secs = start.elapsed().as_secs_f64();
    let mb = stats.payload_bytes as f64 / 1e6;
    println!("wrote {path}: {demo:?}");
    println!(
        "  {} messages in {} chunks, {:.2} MB of messages -> {:.2} MB file ({:.2} MB per period)",
        stats.messages.values().sum::<u64>(),
        stats.chunks,
        mb,
        stats.bytes as f64 / 1e6,
        stats.bytes as f64 / 1e6 / demo.periods as f64,
    );
    println!(
        "  {:.3} s: {:.1} MB/s of messages, {:.1} us per frame including everything else",
        secs,
        mb / secs,
        secs * 1e6 / written.frames.len() as f64
    );
    for (topic, n) in &stats.messages {
        println!("  {topic:18} {n}");
    }
}
