//! A shipped circuit's run, repeated, for timings and instruction counts:
//!
//! ```text
//! cargo build --release -p hydrodrive-core --example circuit
//! valgrind --tool=callgrind target/release/examples/circuit CIRCUIT REPEATS
//! ```
//!
//! runs CIRCUIT (default `circuit-water-hammer`) to its `run.t_end_s` REPEATS times (default 1)
//! and prints the best wall time, the solver's work and a digest of the trace (every column's
//! sum, to 17 digits), which shows whether a change moved the results at all.

use hydrodrive_core::circuit::Circuit;
use hydrodrive_core::circuit::sim::CircuitSimulation;
use hydrodrive_core::params::PresetSource;

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args
        .next()
        .unwrap_or_else(|| "circuit-water-hammer".to_owned());
    let repeats: u32 = args.next().and_then(|a| a.parse().ok()).unwrap_or(1);
    let preset = match PresetSource::find(&name).and_then(|s| s.resolve_circuit(&[])) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("circuit: {e}");
            std::process::exit(1);
        }
    };
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..repeats {
        let started = std::time::Instant::now();
        let run = Circuit::build(std::hint::black_box(&preset), &name)
            .map_err(|e| e.to_string())
            .and_then(|c| CircuitSimulation::run(c).map_err(|e| e.to_string()));
        best = best.min(started.elapsed().as_secs_f64());
        match run {
            Ok(sim) => last = Some(sim),
            Err(e) => {
                eprintln!("circuit: {e}");
                std::process::exit(1);
            }
        }
    }
    let Some(sim) = last else {
        return;
    };
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    // A reader that goes away early (`| head -1`) ends the output quietly.
    let _ = writeln!(
        out,
        "{name}: {} states (Jacobian band {:?}), best of {repeats}: {:.2} ms, {:?}",
        sim.circuit().states,
        sim.circuit().jacobian_band(),
        best * 1e3,
        sim.stats()
    );
    for (c, v) in sim.trace().columns.iter().zip(&sim.trace().values) {
        if writeln!(out, "{:<24} {:.17e}", c.name, v.iter().sum::<f64>()).is_err() {
            return;
        }
    }
}
