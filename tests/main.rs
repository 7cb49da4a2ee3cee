//! The integration tests (one binary): physics against closed forms and published values, the
//! scene format's errors, and the `relexport` command end to end.

mod animation;
mod architecture;
mod blender;
mod cli;
mod colour;
mod common;
mod contract;
mod fuzz;
mod hostile;
mod lamps;
mod observer;
mod physics;
mod pov;
mod preview;
mod pyvista;
mod scene_errors;
mod schema;
mod shards;
mod slurm;
mod spin;
mod subdivision;
mod texture;
mod trace;
mod worldlines;
