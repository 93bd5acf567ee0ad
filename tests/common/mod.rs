//! What every end-to-end test needs: the real `gdamp` program, its fixtures and scratch files.
#![allow(dead_code)] // each test binary uses its own subset

mod scratch;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the real program, in this test binary's scratch directory: what it writes by default
/// (`seed.mcap`, ...) goes there, and nothing a user left in the checkout (the README's first
/// command writes seed.mcap there) changes what a test sees.
pub fn gdamp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gdamp"))
        .args(args)
        .current_dir(scratch())
        .output()
        .expect("gdamp runs")
}

/// Runs a command that must succeed; returns its output.
pub fn ok_output(args: &[&str]) -> Output {
    let out = gdamp(args);
    assert!(
        out.status.success(),
        "gdamp {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs a command that must succeed; returns its stdout.
pub fn ok(args: &[&str]) -> String {
    String::from_utf8(ok_output(args).stdout).unwrap()
}

/// Runs a command that must fail with an error message, not a panic; returns its stderr.
pub fn fails(args: &[&str]) -> String {
    failure(args).1
}

/// As `fails`, and the program itself (not argument parsing) reported it: exit code 1, "error: ".
pub fn fails_cleanly(args: &[&str]) -> String {
    let (out, stderr) = failure(args);
    assert_eq!(out.status.code(), Some(1), "gdamp {args:?}: {stderr}");
    assert!(stderr.starts_with("error: "), "gdamp {args:?}: {stderr}");
    stderr
}

fn failure(args: &[&str]) -> (Output, String) {
    let out = gdamp(args);
    assert!(!out.status.success(), "gdamp {args:?} should fail");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !stderr.contains("panicked"),
        "gdamp {args:?} panicked: {stderr}"
    );
    (out, stderr)
}

pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Path of a scene under fixtures/scenes/.
pub fn fixture(name: &str) -> String {
    root()
        .join("fixtures/scenes")
        .join(name)
        .display()
        .to_string()
}

/// This test binary's own scratch directory (removed when it exits: `scratch::scratch_dir`).
pub fn scratch() -> PathBuf {
    scratch::scratch_dir(env!("CARGO_CRATE_NAME"))
}

/// A fresh scratch path (nothing there yet) in a directory of this test binary's own.
pub fn temp(name: &str) -> PathBuf {
    let p = scratch().join(name);
    let _ = std::fs::remove_file(&p);
    let _ = std::fs::remove_dir_all(&p);
    p
}

pub fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

/// An MCAP file's records after its 8-byte magic: (offset, opcode, body length). A record is
/// an opcode byte and a u64 length, then the body.
pub fn mcap_records(bytes: &[u8]) -> Vec<(usize, u8, usize)> {
    let mut records = Vec::new();
    let mut at = 8;
    while at + 9 <= bytes.len() {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        records.push((at, bytes[at], len));
        at += 9 + len;
    }
    records
}

/// The opcode of an MCAP chunk record.
pub const MCAP_CHUNK: u8 = 0x06;
