//! hydrodrive: the explorer, the command line and the writers for the transients of a hydraulic
//! drive. The physics — parameters, model, solver, traces and their analyses — is the
//! `hydrodrive-core` crate, re-exported here as [`core`]; this crate only reads what it computes.
//!
//! ```text
//! hydrodrive_core: presets ─► Params ─► model ─► solver ─► Trace ─► summary, analysis
//!                                                             │
//! hydrodrive:                                   explorer (app) │ CSV, Rerun, figures (record) │ cli
//! ```
//!
//! - [`app`]: the explorer (eframe/egui).
//! - [`record`]: writers (CSV, Rerun recordings and streams, PNG figures) that only read traces.
//! - [`cli`]: the `hydrodrive` command.
//!
//! Built for `wasm32` (`cargo xtask web`) the crate is the explorer as a web page: the app and
//! the CSV writer, without the command line, the Rerun SDK and the figures.

pub use hydrodrive_core as core;

pub mod app;
#[cfg(not(target_arch = "wasm32"))]
pub mod cli;
pub mod record;
