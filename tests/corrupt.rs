//! A fixed corpus of damaged logs and scenes (truncated at every chunk boundary and on a grid of
//! offsets, bytes flipped in headers, lengths, CRCs and compressed data) through the reader, the
//! analysis and the scene parser: each gives an error or a recovered prefix, never a panic.

mod common;
use common::*;

/// A deterministic stream of offsets (SplitMix64), so the corpus is the same on every run.
fn offsets(n: usize, len: usize, seed: u64) -> Vec<usize> {
    let mut x = seed;
    (0..n)
        .map(|_| {
            x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) % len as u64) as usize
        })
        .collect()
}

/// Reads everything the way `gdamp info` and `gdamp analyze` do; Err is fine, a panic is not.
fn read_all(path: &std::path::Path) {
    if let Ok(log) = gdamp_record::LogReader::open(path) {
        for m in log.wall(..) {
            if m.is_err() {
                break;
            }
        }
        for m in log.frames(..) {
            if m.is_err() {
                break;
            }
        }
        let _ = log.last_snapshot();
    }
    let _ = gdamp_record::info(path);
    let _ = gdamp_analyze::load::read(path);
}

#[test]
fn damaged_logs_give_errors_or_prefixes_never_panics() {
    let log = temp("whole.mcap");
    ok(&[
        "run",
        &fixture("small-fast.toml"),
        "--set",
        "time.periods=1",
        "--set",
        "output.snapshots_per_period=1",
        "-o",
        log.to_str().unwrap(),
    ]);
    let bytes = std::fs::read(&log).unwrap();
    // cut at every record boundary (chunks and the summary's records), a byte either side of
    // its start, after its header, and on a grid
    let records = mcap_records(&bytes);
    let chunks = records.iter().filter(|r| r.1 == MCAP_CHUNK).count();
    let mut cuts: Vec<usize> = records
        .iter()
        .flat_map(|&(at, _, _)| [at, at + 1, at + 9, at - 1])
        .collect();
    assert!(chunks >= 2, "{chunks} chunks");
    cuts.extend((0..bytes.len()).step_by(bytes.len() / 120 + 1));
    cuts.extend([
        1,
        7,
        8,
        9,
        16,
        17,
        bytes.len() - 1,
        bytes.len() - 8,
        bytes.len() - 9,
    ]);
    let damaged = temp("damaged.mcap");
    let mut cases = 0;
    for &cut in &cuts {
        std::fs::write(&damaged, &bytes[..cut.min(bytes.len())]).unwrap();
        read_all(&damaged);
        cases += 1;
    }
    // flipped bytes: in the header and the first records, then anywhere (lengths, CRCs, zstd)
    let mut flips: Vec<usize> = (0..64).collect();
    flips.extend(offsets(150, bytes.len(), 1));
    for (k, &at) in flips.iter().enumerate() {
        let mut b = bytes.clone();
        b[at] ^= [0xff, 0x01, 0x80, 0x7f][k % 4];
        std::fs::write(&damaged, &b).unwrap();
        read_all(&damaged);
        cases += 1;
    }
    // a run of garbage over compressed data
    for &at in &offsets(20, bytes.len() - 64, 2) {
        let mut b = bytes.clone();
        for (i, x) in b[at..at + 64].iter_mut().enumerate() {
            *x = (i * 37 + at) as u8;
        }
        std::fs::write(&damaged, &b).unwrap();
        read_all(&damaged);
        cases += 1;
    }
    assert!(cases > 250, "{cases} cases");
}

#[test]
fn damaged_scenes_give_errors_never_panics() {
    let text = std::fs::read_to_string(fixture("two-cavities.toml")).unwrap();
    let bytes = text.as_bytes();
    for cut in 0..bytes.len() {
        if let Ok(t) = std::str::from_utf8(&bytes[..cut]) {
            let _ = gdamp_sim::Scene::from_toml(t);
        }
    }
    for (k, &at) in offsets(2000, bytes.len(), 3).iter().enumerate() {
        let mut b = bytes.to_vec();
        let alphabet = b"=[]{}\"'.,-0123456789e\n#x";
        b[at] = alphabet[k % alphabet.len()];
        if let Ok(t) = std::str::from_utf8(&b) {
            let _ = gdamp_sim::Scene::from_toml(t);
        }
    }
}
