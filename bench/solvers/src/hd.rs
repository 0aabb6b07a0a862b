//! hydrodrive itself: a drive as `hydrodrive run` solves a preset (`Simulation::new` +
//! `run_to_end`: validation, the drive, the solve, sampling and books), a circuit as
//! `CircuitSimulation` runs it (the solve, every column sampled, each node's peak, the energy
//! and volume books), in process; and hydrodrive's integrator stepped by the peers' loop and
//! recorder (`--solver hydrodrive-loop`), which samples and books exactly what the peers do.

use crate::RunSpec;
use crate::model::{System, measured_node};
use crate::record::{Measured, Outcome, Recorder};
use hydrodrive_core::circuit::Circuit;
use hydrodrive_core::circuit::sim::CircuitSimulation;
use hydrodrive_core::params::Params;
use hydrodrive_core::sim::Simulation;
use hydrodrive_core::solver::{Integrator, Options, Stats};
use std::time::Instant;

/// The counts of hydrodrive's `Stats`, with the right-hand sides inside the system's own
/// Jacobians (`jac_rhs` each: a circuit's column groups) added, as the peers count them. One LU
/// factorisation per step attempt, accepted or rejected.
fn counted(out: &mut Outcome, stats: Stats, jac_rhs: u64) {
    out.rhs_evals = stats.rhs_evals + stats.jacobians * jac_rhs;
    out.jac_evals = stats.jacobians;
    out.lu = stats.steps + stats.rejected;
    out.steps = stats.steps;
    out.rejected = stats.rejected;
    out.events = stats.events;
    out.restarts = stats.events;
}

/// A drive preset, as `hydrodrive run` times it.
pub fn solve(params: &Params) -> Result<Outcome, String> {
    let params = params.clone();
    let started = Instant::now();
    let mut sim = Simulation::new(params).map_err(|e| e.to_string())?;
    sim.run_to_end().map_err(|e| e.to_string())?;
    let wall_s = started.elapsed().as_secs_f64();
    let trace = sim.trace();
    let mut out = Outcome {
        measured: Measured {
            signal_pa: trace.p1_pa.clone(),
            nodes_pa: Vec::new(),
            t_close_s: sim.stages().t_close_s,
        },
        peak: sim.peak_p1(),
        wall_s,
        ..Outcome::default()
    };
    counted(&mut out, sim.stats(), 0);
    Ok(out)
}

/// A built circuit (its `run.rel_tol` the tolerance), as `CircuitSimulation` runs it.
pub fn solve_circuit(circuit: &Circuit) -> Result<Outcome, String> {
    let circuit = circuit.clone();
    let started = Instant::now();
    let mut sim = CircuitSimulation::new(circuit).map_err(|e| e.to_string())?;
    sim.run_to_end().map_err(|e| e.to_string())?;
    let wall_s = started.elapsed().as_secs_f64();
    let c = sim.circuit();
    let k = measured_node(c);
    let values = &sim.trace().values;
    let mut out = Outcome {
        measured: Measured {
            signal_pa: values[k].clone(),
            nodes_pa: values[..c.nodes.len()].to_vec(),
            t_close_s: None,
        },
        peak: sim.peaks()[k],
        wall_s,
        ..Outcome::default()
    };
    counted(&mut out, sim.stats(), 0);
    Ok(out)
}

/// hydrodrive's integrator at `rtol` (its options as `Simulation` and `CircuitSimulation` set
/// them) stepped to the end by the peers' loop: the same recorder, the measured state's maximum
/// on each step (on the step's interpolant, as hydrodrive locates peaks).
pub fn solve_loop<S: System<N>, const N: usize>(
    sys: &S,
    run: RunSpec,
    rtol: f64,
) -> Result<Outcome, String> {
    let started = Instant::now();
    let opts = Options {
        rtol,
        h_max: (run.t_end_s / 10.0).clamp(1e-4, 0.05),
        ..Options::default()
    };
    let (mode, y0) = sys.start();
    let mut integ = Integrator::new(sys, mode, 0.0, y0, opts).map_err(|e| e.to_string())?;
    let mut rec = Recorder::new(
        sys,
        run.sample_interval_s,
        run.t_end_s,
        integ.mode(),
        &integ.y(),
    );
    let ps = rec.peak_state();
    let tol = run.sample_interval_s * 1e-6;
    while integ.t() < run.t_end_s - tol {
        let seg = integ.step(sys, run.t_end_s).map_err(|e| e.to_string())?;
        let (t, p) = seg.max_of(ps);
        if p > rec.peak.1 {
            rec.peak = (t, p);
        }
        rec.sample_to(sys, seg.mode, seg.t1, |t| Ok(seg.state_at(t)))?;
    }
    if !rec.finish(run.t_end_s) {
        return Err(format!(
            "hydrodrive: the trace ends short of {} s",
            run.t_end_s
        ));
    }
    let wall_s = started.elapsed().as_secs_f64();
    let mut out = rec.outcome(sys, wall_s);
    counted(&mut out, integ.stats(), sys.jacobian_rhs());
    Ok(out)
}
