//! The file side of relexport: scene and mesh files in, glTF frame sequences and manifests out,
//! and the `relexport` command-line tool built on them.
//!
//! The core library (`relexport`) does no file I/O; everything here that touches the file system
//! validates first and writes atomically (temporary name, then rename), so bad input never leaves
//! half-written output.
//!
//! ## Example: a scene file to frames, a manifest and a preview
//!
//! ```
//! use relexport_exporters::export::{export, load_scene, ExportOptions};
//! use relexport_exporters::preview::{write_previews, PreviewJob, PreviewOptions};
//! use std::path::Path;
//!
//! let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/terrell_cube.toml");
//! let out = std::env::temp_dir().join(format!("relexport-doc-{}", std::process::id()));
//!
//! // Read and validate the scene and its meshes, then write frames 40..=41 (the cube straight
//! // ahead) and sequence.json.
//! let loaded = load_scene(&scene)?;
//! let summary = export(&loaded, &out, (40, 41), ExportOptions::DEFAULT, &|| {})?;
//! assert_eq!(summary.written, 2);
//! assert!(out.join("frame_00041.glb").is_file() && out.join("sequence.json").is_file());
//! assert_eq!(summary.manifest.frames[1].file, "frame_00041.glb");
//!
//! // The built-in rasterizer's image of frame 40, as `relexport preview` writes it.
//! let job = PreviewJob {
//!     image: Some((40, out.join("frame_00040.png"), None)),
//!     folder: None,
//!     gif: None,
//!     options: PreviewOptions { size: Some([160, 90]), ..PreviewOptions::DEFAULT },
//! };
//! let written = write_previews(&loaded.plan, &job, &|| {})?;
//! let (_, size, covered) = written.image.expect("one image");
//! assert_eq!(size, [160, 90]);
//! assert!(covered > 0, "the cube is in view");
//! # std::fs::remove_dir_all(&out)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

pub mod error;
pub mod export;
pub mod files;
pub mod gltf_writer;
pub mod manifest;
pub mod mesh_import;
pub mod pov_writer;
pub mod preview;
pub mod texture_import;
pub mod trace;

pub use error::{ExportError, ImportError};
