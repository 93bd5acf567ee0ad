//! A writer process killed with SIGKILL mid-run leaves a log readable up to its last flush.
//!
//! The test runs itself as the writer: the child (selected by an environment variable) writes
//! periods forever, flushing after each and saying so on stdout; the parent kills it after a
//! few flushes and reads what is left.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

use gdamp_record::*;

const CHILD: &str = "GDAMP_RECORD_KILL_CHILD";
const WALL_PER_PERIOD: u64 = 2000;
const PERIOD: f64 = 0.2;

/// The child: an endless run, flushed once per period.
fn write_forever(path: &str) -> ! {
    let mut log = LogWriter::create(path, WriterOptions::new()).unwrap();
    log.write_metadata(&[("scene".to_string(), "name = \"kill\"".to_string())].into())
        .unwrap();
    let dt = PERIOD / WALL_PER_PERIOD as f64;
    let mut k = 0u64;
    for period in 0u32.. {
        for _ in 0..WALL_PER_PERIOD {
            let t = k as f64 * dt;
            log.write_wall(&WallSample {
                time: t,
                step: k,
                work: k as f64,
                force: vec![1.0, 2.0, 3.0],
                ..Default::default()
            })
            .unwrap();
            if k.is_multiple_of(20) {
                let frame = ParticleFrame {
                    time: t,
                    step: k,
                    count: 100,
                    radius: 0.002,
                    positions: vec![t as f32; 300],
                    velocities: vec![1.0; 300],
                    angular_velocities: vec![0.0; 300],
                    ..Default::default()
                };
                log.write_frame(
                    &frame,
                    &[gdamp_record::BoxShape {
                        centre: [0.0; 3],
                        size: [0.05; 3],
                    }],
                    [0.025; 3],
                )
                .unwrap();
            }
            k += 1;
        }
        let t_end = k as f64 * dt;
        log.write_period(&PeriodSummary {
            index: period,
            t_end,
            step_end: k,
            ..Default::default()
        })
        .unwrap();
        log.flush().unwrap();
        println!("flushed {period} {k}");
    }
    unreachable!()
}

#[test]
fn a_killed_writer_leaves_everything_it_flushed() {
    if let Ok(path) = std::env::var(CHILD) {
        write_forever(&path);
    }
    let dir = std::env::temp_dir().join(format!("gdamp-record-kill-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("killed.mcap");
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "a_killed_writer_leaves_everything_it_flushed",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD, &path)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let mut flushed = (0u32, 0u64);
    while let Some(Ok(line)) = lines.next() {
        if let Some(rest) = line.strip_prefix("flushed ") {
            let mut it = rest.split(' ');
            flushed = (
                it.next().unwrap().parse().unwrap(),
                it.next().unwrap().parse().unwrap(),
            );
            if flushed.0 >= 3 {
                break;
            }
        }
    }
    child.kill().unwrap(); // SIGKILL on unix: no destructor runs
    child.wait().unwrap();
    assert!(flushed.0 >= 3, "the child never flushed");

    let log = LogReader::open(&path).unwrap();
    let rec = log.recovery().expect("a killed log is incomplete").clone();
    eprintln!("{rec}");
    let wall: Vec<WallSample> = log.wall(..).collect::<Result<_>>().unwrap();
    // Everything up to the last flush the parent saw, in order and without gaps.
    assert!(
        wall.len() as u64 >= flushed.1,
        "{} wall samples, {} flushed",
        wall.len(),
        flushed.1
    );
    for (k, w) in wall.iter().enumerate() {
        assert_eq!(w.step, k as u64);
    }
    let periods: Vec<PeriodSummary> = log.periods().collect::<Result<_>>().unwrap();
    assert!(periods.len() as u32 > flushed.0);
    assert_eq!(log.metadata().unwrap()["scene"], "name = \"kill\"");
    assert_eq!(
        rec.messages_recovered,
        log.message_count(topic::WALL)
            + 3 * log.message_count(topic::PARTICLES)
            + periods.len() as u64
    );
    let _ = std::fs::remove_dir_all(&dir);
}
