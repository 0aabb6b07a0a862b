//! hydrodrive: the transients of a hydraulic drive — a gear pump feeding a planetary motor,
//! protected by a direct-acting safety valve, with a working fluid whose stiffness depends on
//! pressure and on the air it carries (the "universal model" of the paper in `shared/seed`).
//!
//! Data flows one way:
//!
//! ```text
//! presets/*.toml ─► Params ─► model (pure rhs) ─► solver (generic) ─► Trace ─► summary │ CSV │ figures
//! ```
//!
//! - [`params`]: the preset schema, defaults, overrides and validation (engineering units).
//! - [`model`]: the physics, one file per element, SI inside, no I/O.
//! - [`solver`]: a stiff, adaptive Rosenbrock integrator with located events; no hydraulics.
//! - [`sim`]: [`sim::Simulation`], the one object the CLI, the GUI and the tests drive.
//! - [`trace`], [`summary`]: the sampled outputs and the key figures of a run.
//! - [`record`]: writers (CSV) that only read traces.
//! - [`reproduce`]: the paper's table and figures.
//! - [`app`]: the explorer (eframe/egui), which only reads traces.
//! - [`signals`]: names, units, colours and Rerun paths of the outputs.
//! - [`analysis`]: the drive linearised at its operating point, and the steady spectra.

pub mod analysis;
pub mod app;
pub mod cli;
pub mod model;
pub mod params;
pub mod record;
pub mod reproduce;
pub mod signals;
pub mod sim;
pub mod solver;
pub mod summary;
pub mod sweep;
pub mod trace;
