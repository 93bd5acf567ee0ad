//! Errors of gdamp-record. Each names the file and, for damage, where in it.

use std::path::PathBuf;

/// Everything that can go wrong writing or reading a gdamp log.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("cannot {action} {path}: {source}")]
    Io {
        action: &'static str,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    #[error("file {path} is not an MCAP log (bad magic)")]
    NotMcap { path: PathBuf },

    #[error("file {path} is an MCAP log but not a gdamp log ({reason})")]
    NotGdamp { path: PathBuf, reason: String },

    #[error("file {path} is a gdamp log cut short before its first record ({bytes} bytes): nothing to recover")]
    Empty { path: PathBuf, bytes: u64 },

    #[error("corrupt chunk at offset {offset} of {path}: {reason}")]
    CorruptChunk {
        path: PathBuf,
        offset: u64,
        reason: String,
    },

    /// A chunk that could not be read, skipped: reading goes on with the next one.
    #[error("{source}; skipped it: the messages from t = {start} s to {end} s are lost")]
    SkippedChunk {
        source: Box<Error>,
        start: f64,
        end: f64,
    },

    #[error("corrupt record at offset {offset} of {path}: {reason}")]
    CorruptRecord {
        path: PathBuf,
        offset: u64,
        reason: String,
    },

    #[error("corrupt summary section of {path}: {reason}")]
    CorruptSummary { path: PathBuf, reason: String },

    #[error(
        "cannot decode a {schema} message on {topic} at log time {log_time} ns in {path}: {reason}"
    )]
    Decode {
        path: PathBuf,
        topic: String,
        schema: String,
        log_time: u64,
        reason: String,
    },

    #[error("channel {topic} of {path} has schema '{found}', expected '{expected}'")]
    WrongSchema {
        path: PathBuf,
        topic: String,
        expected: String,
        found: String,
    },

    #[error("cannot write to {path}: {}", with_causes(source))]
    Write {
        path: PathBuf,
        #[source]
        source: mcap::McapError,
    },

    /// A write failed earlier (that failure was its own error): nothing more goes to the file.
    #[error("cannot write to {path}: an earlier write to it failed ({reason}); the log ends at its last complete chunk")]
    EarlierWrite { path: PathBuf, reason: String },

    #[error(
        "invalid time {time} s for a {topic} message (times must be finite, >= 0 and < 584 years)"
    )]
    InvalidTime { topic: &'static str, time: f64 },

    #[error("invalid writer option: {0}")]
    InvalidOption(String),
}

/// An error and what caused it, as one line: the MCAP writer's own words ("I/O error from
/// writing...") do not say what the system refused (a full disk, a closed pipe).
pub(crate) fn with_causes(e: &dyn std::error::Error) -> String {
    let mut line = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        line = format!("{line}: {c}");
        cause = c.source();
    }
    line
}

impl Error {
    /// What went wrong writing, without the path (an `EarlierWrite` names it once).
    pub(crate) fn write_reason(&self) -> String {
        match self {
            Error::Write { source, .. } => with_causes(source),
            Error::Io { action, source, .. } => format!("cannot {action} it: {source}"),
            Error::EarlierWrite { reason, .. } => reason.clone(),
            other => other.to_string(),
        }
    }
}

/// Result of gdamp-record.
pub type Result<T, E = Error> = std::result::Result<T, E>;
