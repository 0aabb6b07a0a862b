//! The integrator: an adaptive, error-controlled, L-stable Rosenbrock method for stiff systems
//! whose right-hand side switches between modes at located events.
//!
//! It knows ODEs and nothing of hydraulics. A system implements [`OdeSystem`]: its forcing at a
//! time (what the right-hand side reads of `t`), a right-hand side for each discrete `Mode`,
//! signed event functions that say when the mode must change, the handler that changes it, and
//! the times at which its forcing has a kink (breakpoints).
//!
//! The forcing is evaluated once per distinct time and handed to every right-hand side and
//! Jacobian at that time: of a step's six right-hand sides and one Jacobian, five are at its end
//! (stages 5 and 6, the end slope, the next step's Jacobian and first stage), so a system whose
//! time laws are transcendental pays for them four times a step, not seven.
//!
//! Why a Rosenbrock method (RODAS, order 4 with an embedded order-3 estimate, Hairer & Wanner,
//! *Solving ODEs II*, §IV.7): the system is small (4 states) and stiff (a spool time constant of
//! tens of microseconds beside a shaft of seconds). A Rosenbrock step solves linear systems
//! only — no Newton iteration to fail or tune — so on a 4 × 4 problem one step is a handful of
//! right-hand-side calls and one LU decomposition on the stack. See ARCHITECTURE.md for the
//! measurement that decided.
//!
//! How switches keep the error control honest: within a mode the right-hand side is smooth
//! (each mode's formula is extended smoothly past its boundary). After every accepted step the
//! event functions are checked at its end and at three interior points of its interpolant (so a
//! function that dips below zero and recovers within one step is caught); the first sign change
//! from `>= 0` to `< 0` is located on the
//! step's cubic Hermite interpolant by the Illinois method, the step is cut at the root, the
//! system's handler switches the mode (and may project the state, e.g. onto a hard stop), and the
//! method restarts from there. Known kinks in time (breakpoints) are stepped onto exactly. No step
//! ever integrates across a switch.

pub mod floor;
mod give_way;
mod lu;
mod rodas;

pub(crate) use give_way::give_way;
pub use give_way::set_give_way;
pub use rodas::{Checkpoint, Integrator};

use nalgebra::{SMatrix, SVector};

/// The most event functions a mode may have (a circuit's elements together: each kind says how
/// many it can have, and a circuit that could need more is refused when it is built).
pub const MAX_EVENTS: usize = 16;

/// An ODE system `y' = f(mode, F(t), y)` with discrete modes switched at events, its time
/// dependence all in the forcing `F(t)`.
pub trait OdeSystem<const N: usize> {
    /// The discrete part of the state (which hard stop a body rests on, for instance).
    type Mode: Copy + PartialEq + std::fmt::Debug;

    /// Everything the right-hand side and the Jacobian read of the time: the values of the
    /// system's time laws (and their rates, for `∂f/∂t`), or the time itself.
    type Forcing: Copy;

    /// The forcing at time `t`.
    fn forcing(&self, t: f64) -> Self::Forcing;

    /// The right-hand side in the given mode under the forcing `at`; smooth in `t` between
    /// breakpoints and in `y`.
    fn rhs(&self, mode: Self::Mode, at: &Self::Forcing, y: &SVector<f64, N>) -> SVector<f64, N>;

    /// The Jacobian `∂f/∂y` into `jac` and the time derivative `∂f/∂t` into `f_t` under the
    /// forcing `at`, where the system can give them (exactly, or by differences of its own that
    /// know its structure; `f` is the right-hand side at `(at, y)`, already evaluated). `jac`
    /// holds the last step's values, zero at first: a system may write only the entries its
    /// structure lets be non-zero. `false` (the default) makes the integrator use forward
    /// differences.
    fn jacobian(
        &self,
        _mode: Self::Mode,
        _at: &Self::Forcing,
        _y: &SVector<f64, N>,
        _f: &SVector<f64, N>,
        _jac: &mut SMatrix<f64, N, N>,
        _f_t: &mut SVector<f64, N>,
    ) -> bool {
        false
    }

    /// Absolute size of each component, so that the absolute tolerance is `rtol * scale`.
    fn scale(&self) -> SVector<f64, N>;

    /// How many of the `N` components are the system's own (the first ones); the rest are
    /// padding, held at 0 with zero rates and Jacobian rows, which the integrator leaves out of
    /// its linear algebra and its error norm. A circuit of any size runs on the next fixed size
    /// up this way.
    fn dimension(&self) -> usize {
        N
    }

    /// The Jacobian's lower and upper bandwidths over the system's own states: `∂f_i/∂y_j` is
    /// zero unless `j − lower ≤ i ≤ j + upper`. A padded system with a narrow band is
    /// factorised as a band (partial pivoting within it); the default is a full matrix.
    fn bandwidth(&self) -> (usize, usize) {
        (N, N)
    }

    /// Writes the mode's event functions into `g` and returns how many there are. An event
    /// fires when its function goes from `>= 0` to `< 0`. They take the time, not a forcing:
    /// they are checked at times of their own inside each step (probes and root finding), so
    /// a system evaluates a time law here only in a mode whose function reads one.
    fn events(
        &self,
        mode: Self::Mode,
        t: f64,
        y: &SVector<f64, N>,
        g: &mut [f64; MAX_EVENTS],
    ) -> usize;

    /// Handles event `index` at time `t`: switches `mode` and may project `y`.
    fn on_event(&self, index: usize, mode: &mut Self::Mode, t: f64, y: &mut SVector<f64, N>);

    /// The first time strictly after `t` at which the right-hand side has a kink in time.
    fn next_breakpoint(&self, t: f64) -> Option<f64>;
}

/// Settings of the integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Relative tolerance; the absolute one is `rtol * scale` per component.
    pub rtol: f64,
    /// Largest step [s].
    pub h_max: f64,
    /// First trial step [s].
    pub h_init: f64,
    /// Most events handled at one instant before the system is declared chattering.
    pub max_events_at_instant: usize,
    /// Most steps (accepted and rejected) in one call to [`Integrator::step`].
    pub max_attempts_per_step: usize,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            h_max: 0.05,
            h_init: 1e-6,
            max_events_at_instant: 8,
            max_attempts_per_step: 60,
        }
    }
}

/// What the integrator did, for the summary line and the benchmarks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected step attempts.
    pub rejected: u64,
    /// Right-hand-side evaluations, including those for Jacobians.
    pub rhs_evals: u64,
    /// Jacobian evaluations (each also an LU decomposition of the iteration matrix).
    pub jacobians: u64,
    /// Located events (mode switches).
    pub events: u64,
}

impl std::ops::AddAssign for Stats {
    fn add_assign(&mut self, o: Self) {
        self.steps += o.steps;
        self.rejected += o.rejected;
        self.rhs_evals += o.rhs_evals;
        self.jacobians += o.jacobians;
        self.events += o.events;
    }
}

/// Why the integrator stopped short. Each carries the simulated time it reached.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SolverError {
    /// The step size fell below the resolution of time, 16·ε·max(|t|, 1 ms), or one
    /// [`Integrator::step`] used up [`Options::max_attempts_per_step`]: the solution changes
    /// faster than the solver can follow.
    #[error(
        "the step size collapsed to {h_s:.3e} s at t = {t_s:.6} s: the solution changes faster than the solver can follow"
    )]
    StepSizeCollapse {
        /// Simulated time reached [s].
        t_s: f64,
        /// The step size it had come down to [s].
        h_s: f64,
    },
    /// The state or its slope became NaN or infinite.
    #[error("the state became non-finite (NaN or infinite) at t = {t_s:.6} s")]
    NonFinite {
        /// Simulated time reached [s].
        t_s: f64,
    },
    /// The iteration matrix W = I/(γh) − J is singular.
    #[error("the iteration matrix is singular at t = {t_s:.6} s")]
    Singular {
        /// Simulated time reached [s].
        t_s: f64,
    },
    /// More mode switches at one instant than [`Options::max_events_at_instant`]: the system
    /// switches back and forth without time advancing.
    #[error(
        "more than {count} mode switches at one instant, t = {t_s:.6} s: the system chatters between modes"
    )]
    Chattering {
        /// Simulated time reached [s].
        t_s: f64,
        /// The most switches one instant may take, [`Options::max_events_at_instant`].
        count: usize,
    },
}

impl SolverError {
    /// The simulated time the run reached.
    pub fn t_s(&self) -> f64 {
        match *self {
            Self::StepSizeCollapse { t_s, .. }
            | Self::NonFinite { t_s }
            | Self::Singular { t_s }
            | Self::Chattering { t_s, .. } => t_s,
        }
    }
}

/// One accepted step: its ends, the slopes there, and the mode it was taken in. It is a cubic
/// Hermite interpolant, third order, valid on `[t0, t1]`.
#[derive(Clone, Copy, Debug)]
pub struct Segment<const N: usize, M> {
    /// Time at the step's start [s].
    pub t0: f64,
    /// Time at its end [s].
    pub t1: f64,
    /// State at `t0`.
    pub y0: SVector<f64, N>,
    /// State at `t1`.
    pub y1: SVector<f64, N>,
    /// Slope `f` at `(t0, y0)`.
    pub f0: SVector<f64, N>,
    /// Slope `f` at `(t1, y1)`.
    pub f1: SVector<f64, N>,
    /// The mode the step was taken in (before any event at `t1` switched it).
    pub mode: M,
}

impl<const N: usize, M: Copy> Segment<N, M> {
    /// The largest value of component `i` on the segment and its time: an interior maximum of
    /// the interpolant (its slope crossing zero from above) or an end.
    pub fn max_of(&self, i: usize) -> (f64, f64) {
        let (mut t_best, mut best) = if self.y1[i] >= self.y0[i] {
            (self.t1, self.y1[i])
        } else {
            (self.t0, self.y0[i])
        };
        let h = self.t1 - self.t0;
        if h > 0.0 && self.f0[i] > 0.0 && self.f1[i] <= 0.0 {
            // Slope of the Hermite cubic in s = (t − t0)/h: a s² + b s + c, c = f0 > 0 ≥ value at 1.
            let dy = (self.y0[i] - self.y1[i]) / h;
            let (a, b, c) = (
                6.0 * dy + 3.0 * self.f0[i] + 3.0 * self.f1[i],
                -6.0 * dy - 4.0 * self.f0[i] - 2.0 * self.f1[i],
                self.f0[i],
            );
            let slope = |s: f64| (a * s + b) * s + c;
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if slope(mid) > 0.0 { lo = mid } else { hi = mid }
            }
            let t = self.t0 + lo * h;
            let v = self.state_at(t)[i];
            if v > best {
                (t_best, best) = (t, v);
            }
        }
        (t_best, best)
    }

    /// The state at `t`, clamped into the segment.
    pub fn state_at(&self, t: f64) -> SVector<f64, N> {
        let h = self.t1 - self.t0;
        if h <= 0.0 {
            return self.y1;
        }
        let s = ((t - self.t0) / h).clamp(0.0, 1.0);
        let s2 = s * s;
        let s3 = s2 * s;
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        self.y0 * h00 + self.f0 * (h10 * h) + self.y1 * h01 + self.f1 * (h11 * h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// A stiff linear test: y1' = -1e6 (y1 - cos t), y2' = y1, whose fast mode would hold an
    /// explicit method (RK4: |h·λ| < 2.8) to 700 000 steps over 2 s.
    struct StiffLinear;

    impl OdeSystem<2> for StiffLinear {
        type Mode = ();
        /// cos t, the one time law.
        type Forcing = f64;
        fn forcing(&self, t: f64) -> f64 {
            t.cos()
        }
        fn rhs(&self, _: (), cos_t: &f64, y: &Vector2<f64>) -> Vector2<f64> {
            Vector2::new(-1e6 * (y[0] - cos_t), y[0])
        }
        fn scale(&self) -> Vector2<f64> {
            Vector2::new(1.0, 1.0)
        }
        fn events(&self, _: (), _: f64, _: &Vector2<f64>, _: &mut [f64; MAX_EVENTS]) -> usize {
            0
        }
        fn on_event(&self, _: usize, _: &mut (), _: f64, _: &mut Vector2<f64>) {}
        fn next_breakpoint(&self, _: f64) -> Option<f64> {
            None
        }
    }

    fn run_to<S: OdeSystem<2>>(
        sys: &S,
        mode: S::Mode,
        y0: Vector2<f64>,
        t_end: f64,
        rtol: f64,
    ) -> (Vector2<f64>, Stats) {
        let opts = Options {
            rtol,
            h_max: 1.0,
            ..Options::default()
        };
        let mut integ = Integrator::new(sys, mode, 0.0, y0, opts).expect("start");
        while integ.t() < t_end {
            integ.step(sys, t_end).expect("step");
        }
        (integ.y(), integ.stats())
    }

    #[test]
    fn stiff_linear_is_accurate_and_cheap() {
        let (y, stats) = run_to(&StiffLinear, (), Vector2::new(1.0, 0.0), 2.0, 1e-8);
        // Exact: y1 = (λ² cos t + λ sin t) / (λ² + 1) + c e^{−λ t} with λ = 1e6, c negligible at t = 2.
        let lam = 1e6f64;
        let y1_exact = (lam * lam * 2.0f64.cos() + lam * 2.0f64.sin()) / (lam * lam + 1.0);
        assert!(
            (y[0] - y1_exact).abs() < 1e-7,
            "y1 = {} vs {}",
            y[0],
            y1_exact
        );
        // y2 = ∫ y1 ≈ sin t to O(1/λ).
        assert!((y[1] - 2.0f64.sin()).abs() < 1e-5, "y2 = {}", y[1]);
        // Stability does not limit the step: the count is set by accuracy on cos t alone.
        assert!(stats.steps < 2_000, "{stats:?}");
    }

    /// A ball under gravity bouncing on a floor with restitution 0.5: the event is located and
    /// the state projected, as the valve's hard stops are.
    struct Ball;

    impl OdeSystem<2> for Ball {
        type Mode = u32; // number of bounces
        type Forcing = ();
        fn forcing(&self, _: f64) {}
        fn rhs(&self, _: u32, _: &(), y: &Vector2<f64>) -> Vector2<f64> {
            Vector2::new(y[1], -9.81)
        }
        fn scale(&self) -> Vector2<f64> {
            Vector2::new(1.0, 1.0)
        }
        fn events(&self, _: u32, _: f64, y: &Vector2<f64>, g: &mut [f64; MAX_EVENTS]) -> usize {
            g[0] = y[0];
            1
        }
        fn on_event(&self, _: usize, mode: &mut u32, _: f64, y: &mut Vector2<f64>) {
            *mode += 1;
            y[0] = 0.0;
            y[1] *= -0.5;
        }
        fn next_breakpoint(&self, _: f64) -> Option<f64> {
            None
        }
    }

    #[test]
    fn bounce_times_are_located() {
        // Dropped from 1 m: first impact at sqrt(2/g); the next flight lasts 2 v/g with v halved.
        let g = 9.81f64;
        let t1 = (2.0 / g).sqrt();
        let v1 = g * t1;
        let t2 = t1 + 2.0 * 0.5 * v1 / g;
        let opts = Options {
            rtol: 1e-9,
            h_max: 0.1,
            ..Options::default()
        };
        let mut integ =
            Integrator::new(&Ball, 0, 0.0, Vector2::new(1.0, 0.0), opts).expect("start");
        let mut impacts = Vec::new();
        while integ.t() < 1.0 {
            let before = integ.mode();
            integ.step(&Ball, 1.0).expect("step");
            if integ.mode() != before {
                impacts.push(integ.t());
            }
        }
        assert_eq!(impacts.len(), 2, "{impacts:?}");
        assert!((impacts[0] - t1).abs() < 1e-9, "{} vs {t1}", impacts[0]);
        assert!((impacts[1] - t2).abs() < 1e-8, "{} vs {t2}", impacts[1]);
    }

    #[test]
    fn hermite_segment_reproduces_a_cubic() {
        // y = t^3 on [1, 2]: Hermite with exact slopes is exact for cubics.
        let seg = Segment::<2, ()> {
            t0: 1.0,
            t1: 2.0,
            y0: Vector2::new(1.0, 0.0),
            y1: Vector2::new(8.0, 0.0),
            f0: Vector2::new(3.0, 0.0),
            f1: Vector2::new(12.0, 0.0),
            mode: (),
        };
        assert!((seg.state_at(1.5)[0] - 3.375).abs() < 1e-12);
    }
}
