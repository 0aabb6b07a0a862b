//! The element library against theory, one test (or a few) per element kind, the shipped
//! circuits' lessons against what they quote, and the circuit presets' parsing and refusals.

mod books;
mod changes;
mod elements;
mod fits;
mod jacobian;
mod lines;
mod paper;
mod presets;
mod properties;
mod sweeps;

use hydrodrive_core::circuit::sim::CircuitSimulation;
use hydrodrive_core::circuit::{Circuit, CircuitPreset};
use hydrodrive_core::params::ParamsError;

/// A circuit from its preset text, built.
pub fn circuit(text: &str) -> Result<Circuit, ParamsError> {
    let preset = CircuitPreset::parse("test.toml", text)?;
    Circuit::build(&preset, "test.toml")
}

/// A shipped circuit with `(key, value)` overrides, built.
pub fn shipped_circuit(name: &str, sets: &[(&str, &str)]) -> Circuit {
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| ((*k).to_owned(), (*v).to_owned()))
        .collect();
    let preset = hydrodrive_core::params::PresetSource::find(name)
        .and_then(|s| s.resolve_circuit(&sets))
        .expect("ships");
    Circuit::build(&preset, name).expect("builds")
}

/// A shipped circuit with `(key, value)` overrides, run to its end.
pub fn run_shipped(name: &str, sets: &[(&str, &str)]) -> CircuitSimulation {
    CircuitSimulation::run(shipped_circuit(name, sets)).expect("runs")
}

/// A circuit from its preset text, run to its end.
pub fn run(text: &str) -> CircuitSimulation {
    let c = circuit(text).unwrap_or_else(|e| panic!("{e}"));
    CircuitSimulation::run(c).unwrap_or_else(|e| panic!("{e}"))
}

/// A column of a run's trace (SI).
pub fn col<'a>(sim: &'a CircuitSimulation, name: &str) -> &'a [f64] {
    sim.trace()
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

/// The sample index nearest `t_s`.
pub fn at(sim: &CircuitSimulation, t_s: f64) -> usize {
    let t = &sim.trace().t_s;
    t.partition_point(|x| *x < t_s).min(t.len() - 1)
}

/// The mean of a column over `[t0, t1]`.
pub fn mean(sim: &CircuitSimulation, name: &str, t0: f64, t1: f64) -> f64 {
    let (i0, i1) = (at(sim, t0), at(sim, t1));
    let c = col(sim, name);
    c[i0..=i1].iter().sum::<f64>() / (i1 - i0 + 1) as f64
}

/// Relative difference.
pub fn rel(got: f64, want: f64) -> f64 {
    (got / want - 1.0).abs()
}
