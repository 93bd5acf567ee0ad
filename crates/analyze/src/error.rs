//! Errors of gdamp-analyze: each says what is wrong with the input, never a panic.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Log(#[from] gdamp_record::Error),

    /// The log's scene or metadata lacks or garbles a value the analysis needs.
    #[error("{0}")]
    Scene(String),

    /// The log holds too little to analyse (e.g. not one whole period of wall samples).
    #[error("{0}")]
    TooShort(String),

    #[error("cannot write {path}: {reason}")]
    Write { path: PathBuf, reason: String },

    /// A model question without an answer for these inputs (e.g. particles fill the box).
    #[error("{0}")]
    Model(String),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
