//! The error type of the file side.

use relexport::scene::SceneError;
use std::path::PathBuf;

/// Why a mesh or texture file could not be imported: the file, the line where the importer knows
/// one (OBJ statements), and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}{}: {message}", path.display(), line.map_or(String::new(), |l| format!(":{l}")))]
pub struct ImportError {
    /// The file.
    pub path: PathBuf,
    /// The 1-based line of the statement at fault, where known.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl ImportError {
    /// An error of file `path` not tied to a line.
    pub fn new(path: &std::path::Path, message: impl Into<String>) -> ImportError {
        ImportError {
            path: path.to_path_buf(),
            line: None,
            message: message.into(),
        }
    }
}

/// Everything that can go wrong reading inputs or writing outputs.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The scene file is invalid (the error carries file, line and column).
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A file could not be read or written.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        error: std::io::Error,
    },
    /// A mesh file is missing, unreadable or invalid.
    #[error("object {}: mesh {}: {message}", relexport::scene::quoted(object), path.display())]
    Mesh {
        /// Object name.
        object: String,
        /// The mesh file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// An object's mesh or texture file could not be imported.
    #[error("object {}: {what} {error}", relexport::scene::quoted(object))]
    Import {
        /// Object name.
        object: String,
        /// Which file of the object: `mesh` or `texture`.
        what: &'static str,
        /// The file, the line where one is known, and what is wrong.
        error: ImportError,
    },
    /// An input file cannot be read as one (not a regular file, too large, not UTF-8).
    #[error("{}: {message}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// An output folder holds something an export must not replace or merge with.
    #[error("{path}: {message}")]
    Folder {
        /// The file at fault.
        path: PathBuf,
        /// What is wrong, and what to do.
        message: String,
    },
    /// A computed value is not finite (never written to a file).
    #[error(
        "frame {frame}, object {}, vertex {vertex}: computed {what} is not finite ({value})",
        relexport::scene::quoted(object)
    )]
    NonFinite {
        /// Frame index.
        frame: u32,
        /// Object name.
        object: String,
        /// Vertex index.
        vertex: usize,
        /// Which quantity.
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// A command-line argument is invalid.
    #[error("{0}")]
    Usage(String),
}

impl ExportError {
    /// An I/O error on `path`, or the [`ExportError`] a writer stopped with.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> ExportError {
        // A writer that found a value it cannot write stops with that error inside the I/O error.
        let source = match source.downcast::<ExportError>() {
            Ok(e) => return e,
            Err(source) => source,
        };
        ExportError::Io {
            path: path.into(),
            error: source,
        }
    }
}
