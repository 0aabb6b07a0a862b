//! The physics against analytic cases, reference solutions, the solver's convergence and the
//! failures the property tests once found: one test binary for the model and its solver.

#[path = "../../../../tests/common/mod.rs"]
mod common;

mod analysis;
mod convergence;
mod fitting;
mod pilot_valve;
mod reference_solutions;
mod regressions;
mod sensitivity;
mod simulation;
