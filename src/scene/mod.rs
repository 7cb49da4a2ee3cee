//! The scene: what a validated scene holds ([`SceneDescription`] and its parts), read from TOML
//! text or built in code, and validated at the boundary either way.
//!
//! Three parts, one job each:
//!
//! * `spec` — the model: the public spec types, each default once (`DEFAULT` constants,
//!   [`SceneDescription::new`], [`ObjectSpec::new`]) and the `checked` methods that validate a
//!   scene built in code ([`SceneDescription::checked`]);
//! * `rules` — every range rule once, with its message (|β| < 1, finite numbers, field of view
//!   in (0, 180)°, frame counts, temperatures, …), used by both of the others;
//! * `reader` — the TOML format ([`parse`]): serde mirrors that keep each value's span, so that
//!   every error carries the location it comes from ([`FileLoc`]: file, line, column, in the
//!   manner of pbrt-v4's `FileLoc`).
//!
//! This module reads no files: the caller hands [`parse`] the text and the name to report.
//! The format (keys and meanings) is documented in the README; units: lengths in any unit, `c`
//! in scene length per scene time, velocities as fractions of c.
//!
//! ```
//! use glam::DVec3;
//! use relexport::mesh::Builtin;
//! use relexport::scene::{MeshSource, ObjectSpec, SceneDescription, TimeSpec};
//! use relexport::Beta;
//!
//! let ball = ObjectSpec::new("ball", MeshSource::builtin(Builtin::Sphere))
//!     .moving(DVec3::new(-4.0, 0.0, -10.0), Beta::new(DVec3::new(0.9, 0.0, 0.0)).unwrap());
//! let mut scene = SceneDescription::new(vec![ball]);
//! scene.time = TimeSpec::new(0.0, 8.0, 9);
//! let scene = scene.checked().unwrap();
//! assert_eq!(scene.objects[0].name, "ball");
//!
//! // The same rules as the TOML reader, with the same message (and no file location).
//! let mut bad = scene.clone();
//! bad.observer.fov_deg = 180.0;
//! let e = bad.checked().unwrap_err();
//! assert_eq!(e.message, "observer.fov_deg must be in (0, 180) degrees, got 180");
//! ```

mod lights;
mod reader;
mod rules;
mod schema;
mod spec;
mod turns;

pub use lights::{Lamp, LightKind, LightSpec, LightSpectrum, Lighting};
pub use reader::parse;
pub use rules::{quoted, MAX_LENGTH, MIN_FOV_DEG, MIN_TOLERANCE_ARCMIN, MIN_TOLERANCE_PX};
pub use schema::{normalized, schema, SCHEMA_ID};
pub use spec::*;

use std::fmt;

/// A position in a scene file (1-based line and column).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileLoc {
    /// The file name as given by the caller.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (in characters).
    pub column: usize,
}

impl fmt::Display for FileLoc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.column)
    }
}

/// What kind of problem a [`SceneError`] reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SceneErrorKind {
    /// Malformed TOML, an unknown key, or a value of the wrong type.
    Syntax,
    /// NaN or infinity where a finite number is needed.
    NonFinite,
    /// A velocity at or above the speed of light.
    NotSubluminal,
    /// A value outside its allowed range (frames = 0, end < start, fov, resolution, …).
    OutOfRange,
    /// Two objects with the same name.
    DuplicateName,
    /// A `mesh` value that is not a builtin or a supported file type.
    BadMesh,
}

/// A scene-file error with its location.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// What went wrong, in general.
    pub kind: SceneErrorKind,
    /// Where, when known.
    pub location: Option<FileLoc>,
    /// The message, naming the key, object and value at fault.
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.location {
            Some(loc) => write!(f, "{loc}: {}", self.message),
            None => write!(f, "{}", self.message),
        }
    }
}

impl std::error::Error for SceneError {}

impl From<rules::Rule> for SceneError {
    fn from(r: rules::Rule) -> SceneError {
        SceneError {
            kind: r.kind,
            location: None,
            message: r.message,
        }
    }
}

impl SceneError {
    fn no_objects(scene: &str) -> SceneError {
        SceneError {
            kind: SceneErrorKind::OutOfRange,
            location: None,
            message: format!("{scene}: the scene has no [[object]]"),
        }
    }
}
