//! Any bytes as a log: the reader, `gdamp info`'s summary and every typed channel give an error
//! or messages, never a panic (libFuzzer also reports hangs and runaway memory).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // LogReader opens files: one per fuzzing process, rewritten for each input.
    let path = std::env::temp_dir().join(format!("gdamp-fuzz-{}.mcap", std::process::id()));
    if std::fs::write(&path, data).is_err() {
        return;
    }
    let Ok(log) = gdamp_record::LogReader::open(&path) else {
        return;
    };
    let _ = log.info();
    let _ = log.metadata();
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
    for m in log.energy(..) {
        if m.is_err() {
            break;
        }
    }
    for m in log.periods() {
        if m.is_err() {
            break;
        }
    }
    let _ = log.last_snapshot();
});
