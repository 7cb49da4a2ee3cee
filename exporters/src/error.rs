//! The error type of the file side.

use relexport::scene::SceneError;
use std::path::PathBuf;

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
