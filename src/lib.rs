//! # relexport — what the eye really sees of objects moving near the speed of light
//!
//! The core library: it turns a validated scene (meshes, velocities, an observer that may move)
//! into per-frame *apparent* geometry — Lorentz-contracted, displaced by light travel time — with
//! the Doppler factor, the object's clock reading at emission and the light travel time attached
//! to every vertex. It does no file I/O: the `relexport-exporters` crate reads scene and mesh
//! files and writes glTF.
//!
//! ## Pipeline
//!
//! ```text
//! scene text ─► scene::SceneDescription (validated, with file locations)
//!            ─► frame::Plan (per object, once: rest-frame offsets, contraction, what runs)
//!            ─► per frame: kinematics → lightcone solve → subdivision → colour
//!                          (→ shading::bake: a textured object's observed texture, per texel)
//!                          → frame::Frame (observer-frame vertices)
//! ```
//!
//! ## Method
//!
//! C. Betts, "Fast Rendering of Relativistic Objects", J. Visual. Comput. Animat. 9, 17–31
//! (1998): contract each object once in its rest frame, then per frame find each vertex's visual
//! position by intersecting its world line with the observer's past light cone (a closed-form
//! quadratic for inertial motion, solved here in a cancellation-free form), and attach the
//! relativistic Doppler factor computed from the photon 4-momentum and the *emission* direction.
//! A moving observer is handled by solving on the light cone in the world frame and boosting the
//! relative emission event into the observer's rest frame with a full Lorentz boost.
//!
//! ## Units
//!
//! Internally c = 1: times are measured in scene length units (a scene time `t` becomes `c·t`).
//! Velocities are β vectors, fractions of c, validated by [`kinematics::Beta::new`].
//! Output times (clock readings, light travel times) are converted back to scene time units.
//!
//! ## Quick start
//!
//! Build a scene in code (or read one with [`scene::parse`]), plan it with one mesh per object,
//! compute frame k and read what every vertex carries:
//!
//! ```
//! use glam::DVec3;
//! use relexport::mesh::Builtin;
//! use relexport::scene::{MeshSource, ObjectSpec, SceneDescription, TimeSpec};
//! use relexport::{Beta, Plan};
//!
//! // A cube 10 units in front of the observer, passing from left to right at 0.9c.
//! let beta = Beta::new(DVec3::new(0.9, 0.0, 0.0)).expect("|β| < 1");
//! let cube = ObjectSpec::new("cube", MeshSource::builtin(Builtin::Cube))
//!     .moving(DVec3::new(-5.0, 0.0, -10.0), beta);
//! let mut scene = SceneDescription::new(vec![cube]);
//! scene.time = TimeSpec::new(0.0, 10.0, 11); // 11 frames over 10 time units
//! let scene = scene.checked()?;
//!
//! // One rest-frame mesh per object; the plan validates them and does the per-object work once.
//! let plan = Plan::try_new(scene, vec![Builtin::Cube.mesh(1)?])?;
//!
//! // Frame 5: apparent positions in the observer frame, with D, the object's clock reading at
//! // emission and the light travel time attached to every vertex.
//! let frame = plan.frame(5);
//! let cube = &frame.objects[0];
//! let (d, clock) = (cube.doppler[0], cube.clock[0]);
//! // Light left the cube before it was observed, and its clock ran slow by 1/γ meanwhile.
//! assert!(cube.light_time[0] > 0.0 && clock < frame.observer_time);
//! // D > 0; this vertex is still approaching, blue-shifted, or already receding, red-shifted.
//! assert!(d > 0.0 && d.is_finite());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

pub mod camera;
pub mod frame;
pub mod kinematics;
pub mod lightcone;
pub mod mesh;
pub mod occlusion;
pub mod raster;
pub mod scene;
pub mod shading;
pub mod spectrum;
pub mod subdivision;
pub mod trace;

pub use frame::{F32Vertices, Frame, FrameOutputs, ObjectFrame, Plan, PositionBounds};
pub use kinematics::{Beta, Boost, Event};
