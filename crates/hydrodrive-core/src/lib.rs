//! hydrodrive-core: the physics of a hydraulic drive — a gear pump feeding a planetary motor,
//! protected by a safety valve, with a working fluid whose stiffness depends on pressure and on
//! the air it carries — without any GUI, recording or I/O beyond reading presets.
//!
//! Data flows one way:
//!
//! ```text
//! presets/*.toml ─► Params ─► model (pure rhs) ─► solver (generic) ─► Trace ─► summary, analysis
//! ```
//!
//! - [`params`]: the one table of parameters ([`params::table::ROWS`]), the preset schema,
//!   defaults, overrides and validation (engineering units).
//! - [`model`]: the physics, one file per element, SI inside, no I/O (`docs/model.md`).
//! - [`circuit`]: elements of the library composed into circuits at named nodes, and their runs.
//! - [`solver`]: a stiff, adaptive Rosenbrock integrator with located events; no hydraulics.
//! - [`sim`]: [`sim::Simulation`], the one object the CLI, the GUI and the tests drive.
//! - [`trace`], [`summary`]: the sampled outputs, the steady window and the key figures.
//! - [`analysis`]: the drive linearised at its operating point, and the steady spectra.
//! - [`sweep`]: many runs with keys varied, in parallel.
//! - [`signals`]: names, units, colours and entity paths of the outputs.
//! - [`paper`]: the paper's reproduction table.

#![warn(missing_docs)]

pub mod analysis;
pub mod circuit;
pub mod fit;
pub mod model;
pub mod paper;
pub mod params;
pub mod sensitivity;
pub mod signals;
pub mod sim;
pub mod solver;
pub mod stages;
pub mod summary;
pub mod sweep;
pub mod trace;
