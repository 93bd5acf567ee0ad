//! Write speed and size of each kind of message at the seed scene's sizes (507 particles).
//!
//!     cargo run --release -p gdamp-record --example bench_write -- [DIR]
//!
//! Times `write_frame` (/particles + /tf + /foxglove/scene) and `write_wall` alone, for a few
//! chunk sizes and compression settings, and reports the bytes each adds to the file.

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use common::{Rng, BOX, RADIUS};
use gdamp_record::{
    messages::pack_f32, Compression, LogWriter, ParticleFrame, WallSample, WriterOptions,
};

const N: usize = 507;
const FRAMES: usize = 1000;
const WALLS: usize = 20_000;

/// Frames whose every value changes: positions drift, velocities and spins are fresh noise each
/// frame (a pessimistic case for compression: real velocities change less between frames).
fn frames(rng: &mut Rng) -> Vec<ParticleFrame> {
    let mut pos: Vec<[f64; 3]> = (0..N)
        .map(|_| [0; 3].map(|_| RADIUS + 0.046 * rng.next()))
        .collect();
    (0..FRAMES)
        .map(|k| {
            let vel: Vec<[f64; 3]> = (0..N).map(|_| [0; 3].map(|_| rng.next() - 0.5)).collect();
            let spin: Vec<[f64; 3]> = (0..N)
                .map(|_| [0; 3].map(|_| 200.0 * (rng.next() - 0.5)))
                .collect();
            for (p, v) in pos.iter_mut().zip(&vel) {
                for i in 0..3 {
                    p[i] = (p[i] + v[i] * 2e-3).clamp(RADIUS, BOX[i] - RADIUS);
                }
            }
            ParticleFrame {
                time: k as f64 * 2e-3,
                step: k as u64 * 20_000,
                count: N as u32,
                radius: RADIUS as f32,
                positions: pack_f32(pos.iter().copied()),
                velocities: pack_f32(vel.iter().copied()),
                angular_velocities: pack_f32(spin.iter().copied()),
                ..Default::default()
            }
        })
        .collect()
}

fn main() {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| std::env::temp_dir().display().to_string());
    let path = std::path::Path::new(&dir).join("gdamp-bench.mcap");
    let mut rng = Rng::new(1);
    let frames = frames(&mut rng);
    let walls: Vec<WallSample> = (0..WALLS)
        .map(|k| WallSample {
            time: k as f64 * 1e-4,
            step: k as u64 * 1000,
            position: rng.next(),
            velocity: rng.next(),
            force: vec![rng.next(), rng.next(), rng.next()],
            wall_force: (0..18).map(|_| rng.next()).collect(),
            work: k as f64 * 1e-6,
            impulse: vec![rng.next(), 0.0, 0.0],
            contacts: 12,
            wall_work: (0..6).map(|_| rng.next()).collect(),
            wall_impulse: (0..18).map(|_| rng.next()).collect(),
            wall_contacts: vec![2; 6],
        })
        .collect();
    println!("{N} particles, {FRAMES} frames, {WALLS} wall samples");
    println!(
        "{:34} {:>10} {:>10} {:>12} {:>10} {:>10}",
        "options", "us/frame", "MB/s", "bytes/frame", "us/wall", "bytes/wall"
    );
    let settings: Vec<(&str, WriterOptions)> = vec![
        ("zstd 1, 2 MiB chunks (default)", WriterOptions::new()),
        (
            "zstd 1, 8 MiB chunks",
            WriterOptions::new().chunk_size(8 << 20),
        ),
        (
            "zstd 3, 2 MiB chunks",
            WriterOptions::new().compression(Compression::Zstd(3)),
        ),
        (
            "zstd 9, 2 MiB chunks",
            WriterOptions::new().compression(Compression::Zstd(9)),
        ),
        (
            "none, 2 MiB chunks",
            WriterOptions::new().compression(Compression::None),
        ),
        (
            "zstd 1, scene every 4th frame",
            WriterOptions::new().scene_every(4),
        ),
    ];
    for (name, opts) in settings {
        let mut log = LogWriter::create(&path, opts.clone()).unwrap();
        let t = Instant::now();
        for f in &frames {
            log.write_frame(
                f,
                &[gdamp_record::BoxShape {
                    centre: [0.0; 3],
                    size: BOX,
                }],
                [0.025; 3],
            )
            .unwrap();
        }
        log.flush().unwrap();
        let frame_secs = t.elapsed().as_secs_f64();
        let frame_bytes = std::fs::metadata(&path).unwrap().len();
        let t = Instant::now();
        for w in &walls {
            log.write_wall(w).unwrap();
        }
        log.flush().unwrap();
        let wall_secs = t.elapsed().as_secs_f64();
        let wall_bytes = std::fs::metadata(&path).unwrap().len() - frame_bytes;
        let stats = log.finish().unwrap();
        let payload_frames = stats.payload_bytes as f64
            - walls
                .iter()
                .map(|w| prost::Message::encoded_len(w) as f64)
                .sum::<f64>();
        println!(
            "{name:34} {:>10.1} {:>10.1} {:>12.0} {:>10.2} {:>10.1}",
            frame_secs * 1e6 / FRAMES as f64,
            payload_frames / 1e6 / frame_secs,
            frame_bytes as f64 / FRAMES as f64,
            wall_secs * 1e6 / WALLS as f64,
            wall_bytes as f64 / WALLS as f64,
        );
    }
    let _ = std::fs::remove_file(&path);
}
