//! Write a log, read it back: round trips, time ranges, logs cut short, damaged and foreign files.

mod common;

use std::path::{Path, PathBuf};

use common::*;
use gdamp_record::*;

#[path = "../../../tests/common/scratch.rs"]
mod scratch;

fn tmp(name: &str) -> PathBuf {
    scratch::scratch_dir("record-tests").join(name)
}

fn all<T: GdampMessage>(it: Messages<'_, T>) -> Vec<T> {
    it.collect::<Result<Vec<_>>>().expect("messages decode")
}

/// The messages that read, skipping the damaged chunks' errors.
fn all_ok<T: GdampMessage>(it: Messages<'_, T>) -> Vec<T> {
    it.filter_map(|r| r.ok()).collect()
}

/// A small log with many chunks, flushed once per period.
fn small_log(name: &str) -> (PathBuf, Written, LogStats) {
    let path = tmp(name);
    let (w, stats) = write_demo(
        &path,
        Demo::small(),
        WriterOptions::new().chunk_size(16 << 10),
    );
    (path, w, stats)
}

#[test]
fn every_message_type_round_trips_exactly() {
    let (path, w, stats) = small_log("roundtrip.mcap");
    let log = LogReader::open(&path).unwrap();
    assert!(log.is_complete(), "{:?}", log.recovery());
    assert_eq!(all(log.wall(..)), w.wall);
    assert_eq!(all(log.frames(..)), w.frames);
    assert_eq!(all(log.energy(..)), w.energy);
    assert_eq!(all(log.periods()), w.periods);
    assert_eq!(all(log.snapshots()), w.snapshots);
    assert_eq!(log.last_snapshot().unwrap().as_ref(), w.snapshots.last());
    assert_eq!(log.metadata(), Some(&w.metadata));
    assert_eq!(log.message_count(topic::WALL), w.wall.len() as u64);
    assert_eq!(log.message_count(topic::PARTICLES), w.frames.len() as u64);
    assert_eq!(log.message_count(topic::SCENE), w.frames.len() as u64);
    assert_eq!(log.message_count(topic::TF), w.frames.len() as u64);
    assert_eq!(stats.messages[topic::WALL], w.wall.len() as u64);
    assert!(
        stats.chunks > 10,
        "expected many chunks, got {}",
        stats.chunks
    );
    assert_eq!(stats.bytes, std::fs::metadata(&path).unwrap().len());
    let (t0, t1) = log.time_span().unwrap();
    assert_eq!(t0, 0.0);
    assert!((t1 - w.wall.last().unwrap().time).abs() < 1e-12);

    // Snapshots keep f64 bit for bit, and the row views read them back.
    let s = log.last_snapshot().unwrap().unwrap();
    let want = w.snapshots.last().unwrap();
    assert_eq!(s.rows::<3>("positions"), want.rows::<3>("positions"));
    assert_eq!(
        s.uint_rows::<2>("pairs").unwrap().len(),
        3 * Demo::small().particles
    );
    assert_eq!(s.rows::<4>("positions"), None, "width is checked");
    assert_eq!(s.scalars["dt"].to_bits(), 1e-7f64.to_bits());
}

#[test]
fn frames_carry_box_centre_and_scene_has_spheres_of_true_diameter() {
    use foxglove::schemas::{FrameTransform, SceneUpdate};
    use prost::Message as _;
    let (path, w, _) = small_log("scene.mcap");
    let frames = all(LogReader::open(&path).unwrap().frames(..));
    assert_eq!(frames[3].box_centre, w.frames[3].box_centre);
    assert_eq!(frames[3].box_centre.len(), 3);

    // Foxglove's channels, read with the plain mcap crate.
    let bytes = std::fs::read(&path).unwrap();
    let mut scenes = 0;
    let mut tfs = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        match m.channel.topic.as_str() {
            "/foxglove/scene" => {
                assert_eq!(
                    m.channel.schema.as_ref().unwrap().name,
                    "foxglove.SceneUpdate"
                );
                let s = SceneUpdate::decode(&m.data[..]).unwrap();
                let frame = &w.frames[scenes];
                let granulate = s.entities.iter().find(|e| e.id == "granulate").unwrap();
                assert_eq!(granulate.frame_id, "world");
                assert_eq!(granulate.spheres.len(), frame.count as usize);
                let s0 = &granulate.spheres[0];
                assert_eq!(s0.size.as_ref().unwrap().x, 2.0 * frame.radius as f64);
                let p = s0.pose.as_ref().unwrap().position.as_ref().unwrap();
                assert_eq!(p.x, frame.positions[0] as f64);
                let cube = s.entities.iter().find(|e| e.id == "box").unwrap();
                assert_eq!(cube.frame_id, "box");
                assert_eq!(cube.cubes[0].size.as_ref().unwrap().x, BOX[0]);
                assert_eq!(cube.lines[0].points.len(), 24);
                scenes += 1;
            }
            "/tf" => {
                let t = FrameTransform::decode(&m.data[..]).unwrap();
                assert_eq!(
                    (t.parent_frame_id.as_str(), t.child_frame_id.as_str()),
                    ("world", "box")
                );
                assert_eq!(t.translation.unwrap().x, w.frames[tfs].box_centre[0]);
                tfs += 1;
            }
            _ => {}
        }
    }
    assert_eq!((scenes, tfs), (w.frames.len(), w.frames.len()));
}

#[test]
fn scene_every_thins_only_the_scene() {
    let path = tmp("thin.mcap");
    let (w, stats) = write_demo(&path, Demo::small(), WriterOptions::new().scene_every(4));
    assert_eq!(stats.messages[topic::PARTICLES], w.frames.len() as u64);
    assert_eq!(stats.messages[topic::TF], w.frames.len() as u64);
    assert_eq!(
        stats.messages[topic::SCENE],
        w.frames.len().div_ceil(4) as u64
    );
}

#[test]
fn a_time_range_yields_exactly_the_messages_in_it() {
    let (path, w, _) = small_log("ranges.mcap");
    let log = LogReader::open(&path).unwrap();
    let t_end = w.wall.last().unwrap().time;
    let mut rng = Rng::new(7);
    let ns = |t: f64| (t * 1e9).round() as i128;
    for _ in 0..60 {
        let a = rng.next() * t_end * 1.1 - 0.05 * t_end;
        let b = a + rng.next() * t_end * 0.4;
        let got = all(log.wall(a..b));
        let want: Vec<_> = w
            .wall
            .iter()
            .filter(|s| ns(s.time) >= ns(a) && ns(s.time) < ns(b))
            .cloned()
            .collect();
        assert_eq!(got, want, "wall in [{a}, {b})");
        let got = all(log.frames(a..=b));
        let want: Vec<_> = w
            .frames
            .iter()
            .filter(|s| ns(s.time) >= ns(a) && ns(s.time) <= ns(b))
            .cloned()
            .collect();
        assert_eq!(got, want, "frames in [{a}, {b}]");
        let got = all(log.energy(a..));
        let want: Vec<_> = w
            .energy
            .iter()
            .filter(|s| ns(s.time) >= ns(a))
            .cloned()
            .collect();
        assert_eq!(got, want, "energy from {a}");
    }
    // Bounds on sample times: included and excluded ends.
    let (t1, t2) = (w.wall[10].time, w.wall[50].time);
    assert_eq!(all(log.wall(t1..t2)), w.wall[10..50].to_vec());
    assert_eq!(all(log.wall(t1..=t2)), w.wall[10..=50].to_vec());
    assert_eq!(
        all(log.wall((std::ops::Bound::Excluded(t1), std::ops::Bound::Included(t2)))),
        w.wall[11..=50].to_vec()
    );
    assert_eq!(all(log.wall(..=t1)), w.wall[..=10].to_vec());
    assert!(all(log.wall(t2..t1)).is_empty());
    assert!(all(log.wall(-1.0..-0.5)).is_empty());
    assert!(all(log.wall(t_end + 1.0..)).is_empty());
}

#[test]
fn a_range_reads_only_the_chunks_it_overlaps() {
    // Indexed reads: a short range at the end must not cost a pass over the whole log. Checked
    // by damaging the first chunk: a range after it still reads, a range over it fails.
    let (path, w, _) = small_log("indexed.mcap");
    let mut bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let first = summary
        .chunk_indexes
        .iter()
        .min_by_key(|c| c.chunk_start_offset)
        .unwrap();
    let at = (first.compressed_data_offset().unwrap() + first.compressed_size / 2) as usize;
    bytes[at] ^= 0xff;
    let damaged = tmp("indexed-damaged.mcap");
    std::fs::write(&damaged, &bytes).unwrap();
    let log = LogReader::open(&damaged).unwrap();
    let late = w.wall[w.wall.len() - 20].time;
    assert_eq!(all(log.wall(late..)), w.wall[w.wall.len() - 20..].to_vec());
    let err = log
        .wall(..)
        .find_map(|r| r.err())
        .expect("damaged chunk is reported");
    let (lost_from, lost_to) = match &err {
        Error::SkippedChunk { start, end, .. } => (*start, *end),
        _ => (0.0, 0.0),
    };
    match err {
        Error::SkippedChunk { source, .. } => match *source {
            Error::CorruptChunk { offset, .. } => assert_eq!(offset, first.chunk_start_offset),
            other => panic!("expected CorruptChunk, got {other}"),
        },
        other => panic!("expected SkippedChunk, got {other}"),
    }
    // the other chunks are still read: every sample outside the damaged chunk's time span
    let kept = all_ok(log.wall(..));
    let outside: Vec<_> = w
        .wall
        .iter()
        .filter(|s| s.time < lost_from || s.time > lost_to)
        .cloned()
        .collect();
    assert!(!kept.is_empty());
    assert!(
        kept.len() >= outside.len(),
        "{} read, {} outside the lost span",
        kept.len(),
        outside.len()
    );
    for s in &outside {
        assert!(
            kept.contains(s),
            "a sample at t = {} outside the lost span is missing",
            s.time
        );
    }
    assert!(
        err_text(&damaged, |l| l.wall(..).find_map(|r| r.err())).contains(&format!(
            "corrupt chunk at offset {}",
            first.chunk_start_offset
        ))
    );
}

fn err_text(path: &Path, f: impl Fn(&LogReader) -> Option<Error>) -> String {
    f(&LogReader::open(path).unwrap()).unwrap().to_string()
}

/// Everything a reader can be asked, none of which may panic. Returns the messages read.
fn read_everything(log: &LogReader) -> usize {
    let mut n = 0;
    n += log.wall(..).take_while(|r| r.is_ok()).count();
    n += log.frames(..).take_while(|r| r.is_ok()).count();
    n += log.energy(0.0..1.0).take_while(|r| r.is_ok()).count();
    n += log.periods().take_while(|r| r.is_ok()).count();
    n += log.snapshots().take_while(|r| r.is_ok()).count();
    let _ = log.last_snapshot();
    let _ = log.metadata();
    if let Ok(info) = log.info() {
        let _ = render_text(&info);
    }
    n
}

#[test]
fn a_log_cut_at_any_byte_is_read_up_to_its_last_flushed_chunk() {
    let (path, w, _) = small_log("cut.mcap");
    let bytes = std::fs::read(&path).unwrap();
    let cut = tmp("cut-prefix.mcap");
    let header_end = 8 + 9 + u64::from_le_bytes(bytes[9..17].try_into().unwrap()) as usize;
    // Every flush point and its neighbours, and a sweep over the whole file.
    let mut offsets: Vec<usize> = (0..bytes.len()).step_by(bytes.len() / 150 + 1).collect();
    for &(len, _) in &w.flushes {
        let len = len as usize;
        offsets.extend([len - 1, len, len + 1]);
    }
    offsets.extend([
        0,
        1,
        7,
        8,
        9,
        header_end - 1,
        header_end,
        header_end + 1,
        bytes.len() - 1,
    ]);
    offsets.retain(|&o| o < bytes.len());
    for n in offsets {
        std::fs::write(&cut, &bytes[..n]).unwrap();
        let log = match LogReader::open(&cut) {
            Ok(log) => log,
            Err(Error::Empty { bytes, .. }) => {
                assert!(
                    n < header_end,
                    "cut at {n}: a log with its header must open"
                );
                assert_eq!(bytes, n as u64);
                continue;
            }
            Err(e) => panic!("cut at {n}: {e}"),
        };
        assert!(n >= header_end);
        let rec = log
            .recovery()
            .unwrap_or_else(|| panic!("cut at {n}: must report recovery"));
        assert!(!rec.complete);
        assert_eq!(rec.bytes_total, n as u64);
        assert!(rec.bytes_read <= n as u64);
        assert!(rec.to_string().contains("incomplete log"), "{rec}");
        // All that was flushed before the cut is there...
        let flushed = w
            .flushes
            .iter()
            .rev()
            .find(|(len, _)| *len as usize <= n)
            .map_or([0; 5], |f| f.1);
        let wall = all(log.wall(..));
        let frames = all(log.frames(..));
        let energy = all(log.energy(..));
        let periods = all(log.periods());
        let snaps = all(log.snapshots());
        let got = [
            wall.len(),
            frames.len(),
            energy.len(),
            periods.len(),
            snaps.len(),
        ];
        for k in 0..5 {
            assert!(
                got[k] >= flushed[k],
                "cut at {n}: channel {k} has {} < {} flushed",
                got[k],
                flushed[k]
            );
        }
        // ...and what is there is exactly what was written (a prefix of it).
        assert_eq!(wall[..], w.wall[..wall.len()], "cut at {n}");
        assert_eq!(frames[..], w.frames[..frames.len()], "cut at {n}");
        assert_eq!(energy[..], w.energy[..energy.len()], "cut at {n}");
        assert_eq!(periods[..], w.periods[..periods.len()], "cut at {n}");
        assert_eq!(snaps[..], w.snapshots[..snaps.len()], "cut at {n}");
        assert_eq!(log.last_snapshot().unwrap().as_ref(), snaps.last());
        let total: usize = got.iter().sum::<usize>() + 2 * frames.len();
        assert!(rec.messages_recovered as usize >= total, "cut at {n}");
        if rec.messages_recovered > 0 {
            assert_eq!(log.metadata(), Some(&w.metadata));
        }
        let info = log.info().unwrap();
        assert!(!info.complete);
        assert!(render_text(&info).contains("INCOMPLETE"));
    }
}

#[test]
fn a_writer_dropped_without_finish_leaves_a_readable_truncated_log() {
    let path = tmp("dropped.mcap");
    {
        let mut log = LogWriter::create(&path, WriterOptions::new()).unwrap();
        for k in 0..100u64 {
            log.write_wall(&WallSample {
                time: k as f64 * 1e-4,
                step: k * 1000,
                work: k as f64,
                ..Default::default()
            })
            .unwrap();
        }
        // dropped here, unfinished
    }
    let log = LogReader::open(&path).unwrap();
    let rec = log.recovery().expect("an unfinished log is incomplete");
    assert_eq!(rec.messages_recovered, 100);
    assert_eq!(rec.last_time, Some(99e-4));
    assert_eq!(all(log.wall(..)).len(), 100);
}

#[test]
fn a_full_disk_is_a_clear_error() {
    // the writer puts the header on disk at once: /dev/full refuses it
    let e = LogWriter::create("/dev/full", WriterOptions::new()).err();
    let e = e.expect("a full disk is refused").to_string();
    assert!(
        e.contains("/dev/full") && e.contains("No space left"),
        "{e}"
    );
}

#[test]
fn flush_every_bounds_what_a_kill_loses() {
    // With a time-based flush every 0.05 s and no explicit flush, a cut after the writer has
    // passed t loses at most the last 0.05 s before it.
    let path = tmp("flush-every.mcap");
    let mut log = LogWriter::create(&path, WriterOptions::new().flush_every(Some(0.05))).unwrap();
    let mut lens = Vec::new();
    for k in 0..=400u64 {
        let t = k as f64 * 1e-3;
        log.write_wall(&WallSample {
            time: t,
            step: k,
            ..Default::default()
        })
        .unwrap();
        lens.push((t, std::fs::metadata(&path).unwrap().len()));
    }
    let (t_cut, len) = lens[300];
    let bytes = std::fs::read(&path).unwrap();
    drop(log);
    let cut = tmp("flush-every-cut.mcap");
    std::fs::write(&cut, &bytes[..len as usize]).unwrap();
    let got = all(LogReader::open(&cut).unwrap().wall(..));
    let last = got.last().unwrap().time;
    assert!(t_cut - last <= 0.05 + 1e-9, "lost {} s", t_cut - last);
}

#[test]
fn foreign_and_damaged_files_get_clear_errors() {
    // Not MCAP at all.
    let p = tmp("text.mcap");
    std::fs::write(&p, "name = \"a scene, not a log\"\n").unwrap();
    let e = LogReader::open(&p).unwrap_err();
    assert!(matches!(e, Error::NotMcap { .. }), "{e}");
    assert_eq!(
        e.to_string(),
        format!("file {} is not an MCAP log (bad magic)", p.display())
    );

    // Missing file.
    let e = LogReader::open(tmp("missing.mcap")).unwrap_err();
    assert!(
        matches!(e, Error::Io { .. }) && e.to_string().contains("cannot open"),
        "{e}"
    );

    // An MCAP file from another program.
    let p = tmp("foreign.mcap");
    {
        let mut w =
            mcap::Writer::new(std::io::BufWriter::new(std::fs::File::create(&p).unwrap())).unwrap();
        let ch = w
            .add_channel(0, "/chatter", "json", &Default::default())
            .unwrap();
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: ch,
                sequence: 0,
                log_time: 1,
                publish_time: 1,
            },
            b"{}",
        )
        .unwrap();
        w.finish().unwrap();
    }
    let e = LogReader::open(&p).unwrap_err();
    assert!(matches!(e, Error::NotGdamp { .. }), "{e}");
    assert!(e.to_string().contains("not a gdamp log"), "{e}");

    // A gdamp log whose topic carries another schema.
    let p = tmp("wrong-schema.mcap");
    {
        let mut w = mcap::WriteOptions::new()
            .profile(PROFILE)
            .create(std::io::BufWriter::new(std::fs::File::create(&p).unwrap()))
            .unwrap();
        let s = w.add_schema("other.Thing", "protobuf", b"").unwrap();
        let ch = w
            .add_channel(s, topic::WALL, "protobuf", &Default::default())
            .unwrap();
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: ch,
                sequence: 0,
                log_time: 1,
                publish_time: 1,
            },
            b"",
        )
        .unwrap();
        w.finish().unwrap();
    }
    let log = LogReader::open(&p).unwrap();
    let e = log.wall(..).next().unwrap().unwrap_err();
    assert!(matches!(e, Error::WrongSchema { .. }), "{e}");
    assert!(log.last::<WallSample>().is_err());

    // Empty file: a log killed before its first flush.
    let p = tmp("empty.mcap");
    std::fs::write(&p, b"").unwrap();
    assert!(matches!(
        LogReader::open(&p).unwrap_err(),
        Error::Empty { bytes: 0, .. }
    ));
}

#[test]
fn random_bytes_and_bit_flips_never_panic() {
    let mut rng = Rng::new(99);
    let p = tmp("random.mcap");
    // Pure noise, with and without a valid magic in front.
    for len in [0usize, 3, 8, 9, 17, 40, 100, 1000, 20_000] {
        for with_magic in [false, true] {
            let mut b: Vec<u8> = (0..len).map(|_| (rng.next() * 256.0) as u8).collect();
            if with_magic && len >= 8 {
                b[..8].copy_from_slice(mcap::MAGIC);
            }
            std::fs::write(&p, &b).unwrap();
            if let Ok(log) = LogReader::open(&p) {
                read_everything(&log);
            }
        }
    }
    // A real log with a valid header and noise after it.
    let (path, _, _) = small_log("flip-source.mcap");
    let good = std::fs::read(&path).unwrap();
    let header_end = 8 + 9 + u64::from_le_bytes(good[9..17].try_into().unwrap()) as usize;
    let mut b = good[..header_end].to_vec();
    b.extend((0..5000).map(|_| (rng.next() * 256.0) as u8));
    std::fs::write(&p, &b).unwrap();
    read_everything(&LogReader::open(&p).expect("a valid header opens"));
    // Single-byte damage anywhere: in chunks, indexes, the summary, the footer.
    for _ in 0..250 {
        let mut b = good.clone();
        let at = (rng.next() * b.len() as f64) as usize;
        b[at] = b[at].wrapping_add(1 + (rng.next() * 255.0) as u8);
        std::fs::write(&p, &b).unwrap();
        if let Ok(log) = LogReader::open(&p) {
            read_everything(&log);
        }
    }
    // Damaged length fields: huge values must not allocate or panic.
    for at in [
        9usize,
        17,
        header_end + 1,
        header_end + 5,
        good.len() - 20,
        good.len() - 12,
    ] {
        let mut b = good.clone();
        b[at..at + 8].copy_from_slice(&u64::MAX.to_le_bytes());
        std::fs::write(&p, &b).unwrap();
        if let Ok(log) = LogReader::open(&p) {
            read_everything(&log);
        }
    }
}

#[test]
fn info_reports_channels_counts_times_and_scene() {
    let (path, w, _) = small_log("info.mcap");
    let info = info(&path).unwrap();
    assert!(info.complete);
    assert!(info.recovery.is_none());
    let ch = |t: &str| {
        info.channels
            .iter()
            .find(|c| c.topic == t)
            .unwrap_or_else(|| panic!("{t}"))
    };
    assert_eq!(ch(topic::WALL).message_count, w.wall.len() as u64);
    assert_eq!(ch(topic::WALL).schema, "gdamp.WallSample");
    assert_eq!(ch(topic::SCENE).schema, "foxglove.SceneUpdate");
    assert_eq!(ch(topic::TF).schema, "foxglove.FrameTransform");
    assert_eq!(
        ch(topic::PERIOD).first_ns,
        Some((w.periods[0].t_end * 1e9).round() as u64)
    );
    assert_eq!(
        ch(topic::WALL).last_ns,
        Some((w.wall.last().unwrap().time * 1e9).round() as u64)
    );
    assert_eq!(info.metadata["gdamp"]["scene"], w.metadata["scene"]);
    assert_eq!(
        info.last.frame.as_ref().unwrap().count,
        Demo::small().particles as u32
    );
    assert_eq!(
        info.last.wall.as_ref().unwrap().work,
        w.wall.last().unwrap().work
    );
    assert_eq!(
        info.last.period.as_ref().unwrap().index,
        w.periods.len() as u32 - 1
    );
    let json = serde_json::to_value(&info).unwrap();
    assert_eq!(json["complete"], true);
    assert_eq!(json["channels"].as_array().unwrap().len(), 7);
    let text = render_text(&info);
    for needle in [
        "status:   complete",
        "/wall",
        "gdamp.ParticleFrame",
        "[drive]",
        "efficiency",
    ] {
        assert!(text.contains(needle), "text lacks {needle}:\n{text}");
    }
}

#[test]
fn invalid_times_and_options_are_refused() {
    let path = tmp("invalid.mcap");
    assert!(matches!(
        LogWriter::create(&path, WriterOptions::new().chunk_size(0)),
        Err(Error::InvalidOption(_))
    ));
    let mut log = LogWriter::create(&path, WriterOptions::new()).unwrap();
    for t in [-1.0, f64::NAN, f64::INFINITY, 1e12] {
        let e = log
            .write_wall(&WallSample {
                time: t,
                ..Default::default()
            })
            .unwrap_err();
        assert!(matches!(e, Error::InvalidTime { .. }), "{e}");
    }
    log.finish().unwrap();
    assert_eq!(
        LogReader::open(&path).unwrap().message_count(topic::WALL),
        0
    );
}

/// Every input the log-reader fuzz target found a panic with (fuzz/findings/, fixed since) now
/// gives a clear error or a readable log.
#[test]
fn fuzz_findings_read_without_panics() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/findings");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).expect("fuzz/findings") {
        let path = entry.unwrap().path();
        if !path
            .file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with("log_reader-")
        {
            continue;
        }
        match LogReader::open(&path) {
            Ok(log) => {
                let _ = log.info();
                let _ = log.wall(..).count();
                let _ = log.last_snapshot();
            }
            Err(e) => assert!(!e.to_string().is_empty()),
        }
        seen += 1;
    }
    assert!(seen >= 1, "no findings in {}", dir.display());
}
