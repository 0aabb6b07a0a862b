//! hydrodrive itself, as `hydrodrive run` solves a preset: `Simulation::new` + `run_to_end`
//! (validation, the drive, the solve, sampling and books), in process.

use crate::record::Outcome;
use hydrodrive_core::params::Params;
use hydrodrive_core::sim::Simulation;
use std::time::Instant;

pub fn solve(params: &Params) -> Result<Outcome, String> {
    let params = params.clone();
    let started = Instant::now();
    let mut sim = Simulation::new(params).map_err(|e| e.to_string())?;
    sim.run_to_end().map_err(|e| e.to_string())?;
    let wall_s = started.elapsed().as_secs_f64();
    let stats = sim.stats();
    Ok(Outcome {
        trace: sim.trace().clone(),
        peak: sim.peak_p1(),
        t_close_s: sim.stages().t_close_s,
        rhs_evals: stats.rhs_evals,
        jac_evals: stats.jacobians,
        steps: stats.steps,
        rejected: stats.rejected,
        events: stats.events,
        restarts: stats.events,
        wall_s,
    })
}
