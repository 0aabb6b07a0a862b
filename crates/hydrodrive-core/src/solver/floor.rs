//! The integrator's floor: what a solve of a given number of steps costs when the model costs
//! nothing, so that a real solve's cost can be held against the limit of this method.
//!
//! [`run`] drives the real [`Integrator`] over a system of four states whose right-hand side is
//! a constant slope (its argument is still formed: `black_box` takes it), whose Jacobian is the
//! exact one (zero), with no forcing, no event functions and no breakpoints. The solution is a
//! straight line, which the method reproduces to rounding, so every step is accepted at the
//! largest step `h_max = t_end / steps`, starting there: exactly `steps` steps. What is counted
//! is the method's own arithmetic per step: `W = I/(γh) − J`, its LU decomposition, six
//! triangular solves, the stage arguments and right-hand vectors, the error norm, the step
//! controller, the segment and its three interior event probes (interpolations) and the loop.
//! What is left out is what a model adds: right-hand sides, the Jacobian, the forcing, event
//! functions, breakpoints, and everything `Simulation` does with an accepted step (books, peak,
//! trace).

use super::{Integrator, MAX_EVENTS, OdeSystem, Options, SolverError, Stats};
use nalgebra::{Matrix4, Vector4};

/// A system of four states that costs nothing: `y' = c`.
struct Free {
    slope: Vector4<f64>,
}

impl OdeSystem<4> for Free {
    type Mode = ();
    type Forcing = ();

    fn forcing(&self, _: f64) {}

    fn rhs(&self, _: (), _: &(), y: &Vector4<f64>) -> Vector4<f64> {
        std::hint::black_box(y);
        self.slope
    }

    fn jacobian(
        &self,
        _: (),
        _: &(),
        _: &Vector4<f64>,
        _: &Vector4<f64>,
        jac: &mut Matrix4<f64>,
        f_t: &mut Vector4<f64>,
    ) -> bool {
        *jac = Matrix4::zeros();
        *f_t = Vector4::zeros();
        true
    }

    fn scale(&self) -> Vector4<f64> {
        Vector4::new(1e5, 1.0, 1e-4, 1e-2)
    }

    fn events(&self, _: (), _: f64, _: &Vector4<f64>, _: &mut [f64; MAX_EVENTS]) -> usize {
        0
    }

    fn on_event(&self, _: usize, _: &mut (), _: f64, _: &mut Vector4<f64>) {}

    fn next_breakpoint(&self, _: f64) -> Option<f64> {
        None
    }
}

/// Integrates the free system over `t_end_s` in `steps` equal steps at tolerance `rtol`; returns
/// the integrator's statistics (`steps` accepted, none rejected).
pub fn run(steps: u64, t_end_s: f64, rtol: f64) -> Result<Stats, SolverError> {
    let h = t_end_s / steps as f64;
    let sys = Free {
        slope: Vector4::new(2e7, 10.0, 1e-3, 0.1),
    };
    let opts = Options {
        rtol,
        h_max: h,
        h_init: h,
        ..Options::default()
    };
    let mut integ = Integrator::new(&sys, (), 0.0, Vector4::zeros(), opts)?;
    while integ.t() < t_end_s {
        integ.step(&sys, t_end_s)?;
    }
    Ok(integ.stats())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_floor_takes_exactly_the_steps_asked_for() {
        for steps in [291, 3336] {
            let stats = run(steps, 1.5, 1e-5).expect("runs");
            assert_eq!(stats.steps, steps, "{stats:?}");
            assert_eq!(stats.rejected, 0, "{stats:?}");
        }
    }
}
