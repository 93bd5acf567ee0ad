//! A fixed corpus of damaged logs and scenes (truncated at every chunk boundary and on a grid of
//! offsets, bytes flipped in headers, lengths, CRCs and compressed data) through the reader, the
//! analysis and the scene parser: each gives an error or a recovered prefix, never a panic, a
//! hang, or an allocation larger than reading the intact log needs.

mod common;
use common::*;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

/// The system allocator, noting the largest single allocation since [`reset_largest`].
struct Largest;

static LARGEST: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Largest {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST.fetch_max(new_size, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Largest = Largest;

/// Reads `path` as [`read_all`] does on a thread of its own; fails the test if it takes longer
/// than a minute (a hang). Returns the largest single allocation it made.
fn read_guarded(path: &std::path::Path, case: &str) -> usize {
    LARGEST.store(0, Ordering::Relaxed);
    let (done, wait) = std::sync::mpsc::channel();
    let owned = path.to_path_buf();
    std::thread::spawn(move || {
        read_all(&owned);
        let _ = done.send(());
    });
    match wait.recv_timeout(Duration::from_secs(60)) {
        Ok(()) => LARGEST.load(Ordering::Relaxed),
        Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
            panic!("{case}: reading did not finish in 60 s")
        }
        Err(_) => panic!("{case}: the reader panicked"),
    }
}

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
    // Damage may make the reader read less, never reserve much more than the file holds: a
    // single allocation may be up to twice what reading the intact log needs plus one zstd block
    // (when a damaged header claims more, zstd bounds the chunk by its blocks at 128 KiB each,
    // and the writer's blocks are not all full), never what the damaged header claims.
    let intact = read_guarded(&log, "the intact log");
    let damaged = temp("damaged.mcap");
    let check = |case: String| {
        let largest = read_guarded(&damaged, &case);
        assert!(
            largest <= 2 * intact + (128 << 10),
            "{case}: one allocation of {largest} bytes, reading the intact log needs at most {intact} (file {} bytes; bound twice that and a block)",
            bytes.len()
        );
    };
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
    let mut cases = 0;
    for &cut in &cuts {
        std::fs::write(&damaged, &bytes[..cut.min(bytes.len())]).unwrap();
        check(format!("cut at byte {cut}"));
        cases += 1;
    }
    // flipped bytes: in the header and the first records, then anywhere (lengths, CRCs, zstd)
    let mut flips: Vec<usize> = (0..64).collect();
    flips.extend(offsets(150, bytes.len(), 1));
    for (k, &at) in flips.iter().enumerate() {
        let mut b = bytes.clone();
        b[at] ^= [0xff, 0x01, 0x80, 0x7f][k % 4];
        std::fs::write(&damaged, &b).unwrap();
        check(format!("byte {at} flipped"));
        cases += 1;
    }
    // every byte of each chunk's header: the record length, start and end times, the
    // uncompressed size and CRC, the compression name and the compressed size
    // (of the first two chunks: the rest have the same layout)
    for &(at, _, _) in records.iter().filter(|r| r.1 == MCAP_CHUNK).take(2) {
        let name_len = u32::from_le_bytes(bytes[at + 37..at + 41].try_into().unwrap()) as usize;
        for i in at + 1..at + 41 + name_len + 8 {
            for bit in [0x01, 0x08, 0x80] {
                let mut b = bytes.clone();
                b[i] ^= bit;
                std::fs::write(&damaged, &b).unwrap();
                check(format!(
                    "chunk header byte {i} (chunk at {at}) xor {bit:#04x}"
                ));
                cases += 1;
            }
        }
    }
    // a run of garbage over compressed data
    for &at in &offsets(20, bytes.len() - 64, 2) {
        let mut b = bytes.clone();
        for (i, x) in b[at..at + 64].iter_mut().enumerate() {
            *x = (i * 37 + at) as u8;
        }
        std::fs::write(&damaged, &b).unwrap();
        check(format!("64 bytes of garbage from {at}"));
        cases += 1;
    }
    assert!(cases > 350, "{cases} cases");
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
