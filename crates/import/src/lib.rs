//! gdamp-import: LIGGGHTS input scripts -> gdamp scenes.
//!
//! [`import`] reads a script as LIGGGHTS 3.8 would (variables, `-var` values, `if`, runs), maps
//! each command that has a counterpart in a gdamp scene, and lists, by line, every command it
//! cannot map (with what gdamp does instead), every value it doubts, and every repair it made to
//! read the script. The scene is gdamp-sim's own [`Scene`], checked by gdamp-sim's own parser.

pub mod expr;
pub mod script;
mod translate;

use std::fmt;
use std::path::{Path, PathBuf};

use gdamp_sim::Scene;

pub use translate::stiffness_material;

/// What the import needs besides the script.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// `-var NAME VALUE` of LIGGGHTS's command line: index variables defined before the script.
    pub vars: Vec<(String, String)>,
    /// Keep a mesh container a mesh even when it is an axis-aligned box.
    pub keep_mesh: bool,
    /// Directory the scene will be written to: mesh paths are written relative to it
    /// (None: the current directory).
    pub scene_dir: Option<PathBuf>,
}

/// How a note qualifies the scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum NoteKind {
    /// The script as written does not run in LIGGGHTS 3.8.0; the import read it as it says.
    Repaired,
    /// A value that looks wrong (a typo, a unit, a value no law reads).
    Doubt,
    /// Mapped, but gdamp does it differently: what the scene does instead.
    Changed,
    /// No counterpart in the scene: what gdamp does instead.
    Unmapped,
}

impl NoteKind {
    pub fn label(self) -> &'static str {
        match self {
            NoteKind::Repaired => "repaired",
            NoteKind::Doubt => "doubt",
            NoteKind::Changed => "changed",
            NoteKind::Unmapped => "unmapped",
        }
    }
}

/// One line of the script the user should know about.
#[derive(Clone, Debug, PartialEq)]
pub struct Note {
    /// Line of the script (1-based).
    pub line: usize,
    pub kind: NoteKind,
    /// The command, as substituted (shortened).
    pub command: String,
    pub text: String,
}

impl fmt::Display for Note {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "line {} [{}] {}: {}",
            self.line,
            self.kind.label(),
            self.command,
            self.text
        )
    }
}

/// A script the import cannot translate.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportError {
    pub file: String,
    pub line: Option<usize>,
    pub message: String,
}

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{line}: {}", self.file, self.message),
            None => write!(f, "{}: {}", self.file, self.message),
        }
    }
}

impl std::error::Error for ImportError {}

/// The translated scene.
#[derive(Clone, Debug)]
pub struct Import {
    /// The scene as gdamp reads it (meshes loaded).
    pub scene: Scene,
    /// The scene file: the notes as comments, then every value spelled out.
    pub text: String,
    pub notes: Vec<Note>,
}

/// Reads the script at `path` and translates it.
pub fn import(path: &Path, options: &Options) -> Result<Import, ImportError> {
    let file = path.display().to_string();
    let source = std::fs::read_to_string(path).map_err(|e| ImportError {
        file: file.clone(),
        line: None,
        message: format!("cannot read the script: {e}"),
    })?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "imported".into());
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    translate::translate(&source, &name, &dir, options).map_err(|(line, message)| ImportError {
        file,
        line,
        message,
    })
}
