//! The file side of relexport: scene and mesh files in, glTF frame sequences and manifests out,
//! and the `relexport` command-line tool built on them.
//!
//! The core library (`relexport`) does no file I/O; everything here that touches the file system
//! validates first and writes atomically (temporary name, then rename), so bad input never leaves
//! half-written output.

pub mod error;
pub mod export;
pub mod gltf_writer;
pub mod manifest;
pub mod mesh_import;
pub mod pov_writer;
pub mod preview;
pub mod trace;

pub use error::ExportError;
