//! A scene that cannot be run as written, with the key that says why.

use std::fmt;

/// A scene that cannot be run as written.
#[derive(Debug, Clone, PartialEq)]
pub enum SceneError {
    Syntax(String),
    Value(String),
    UnknownKey {
        key: String,
        known: String,
    },
    Override(String),
    Invalid {
        key: String,
        why: String,
    },
    /// The particles do not fit the container.
    Insertion(String),
    /// The scene file cannot be read.
    Read {
        path: String,
        why: String,
    },
    /// An error in the scene file at `path`.
    InFile {
        path: String,
        error: Box<SceneError>,
    },
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SceneError::Syntax(m) => write!(f, "scene is not valid TOML: {m}"),
            SceneError::Value(m) => write!(f, "scene value has the wrong type: {m}"),
            SceneError::UnknownKey { key, known } => {
                write!(f, "unknown scene key '{key}'; known keys: {known}")
            }
            SceneError::Override(m) => write!(f, "bad --set: {m}"),
            SceneError::Invalid { key, why } => write!(f, "scene value {key}: {why}"),
            SceneError::Insertion(m) => write!(f, "cannot insert the particles: {m}"),
            SceneError::Read { path, why } => write!(f, "cannot read scene file {path}: {why}"),
            SceneError::InFile { path, error } => write!(f, "{path}: {error}"),
        }
    }
}

impl std::error::Error for SceneError {}

/// A scene value that is wrong: its key and why, with what to give instead.
pub(crate) fn invalid(key: impl Into<String>, why: String) -> SceneError {
    SceneError::Invalid {
        key: key.into(),
        why,
    }
}
