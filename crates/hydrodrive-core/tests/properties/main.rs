//! Properties over drawn inputs: the invariants of the physics (books that close, torque that
//! balances), and arbitrary presets and overrides that must give valid parameters or one clear
//! error.

mod fuzz;
mod invariants;
