//! hydrodrive's compiled systems as the peers see them: an `OdeSystem<N>` (right-hand side,
//! Jacobian, event functions, event handler, breakpoints) with the current mode held in a cell,
//! so that a library's callbacks (which see only `(t, y)`) evaluate the mode the integration is
//! in, and with every evaluation counted. Two systems: the drive (`Drive`, `N` = 4 or 7) and a
//! circuit of elements (`Circuit`, padded to the next size `N` it is built for, of which the
//! libraries see only its own `dimension()` states: the padding, held at 0, is neither in their
//! vectors nor in their error norms).
//!
//! The forcing (the time laws) of the last time asked for is kept, so that evaluations at one
//! time (a BDF step's Newton iterations, a difference column) share it as hydrodrive's
//! integrator shares it between the stages at a step's end.

use crate::record::{CircuitSamples, DriveSamples, Samples};
use hydrodrive_core::circuit::{Circuit, CircuitMode};
use hydrodrive_core::model::{Drive, Forcing, Mode, P1, shrink};
use hydrodrive_core::solver::{MAX_EVENTS, OdeSystem};
use nalgebra::{SMatrix, SVector};
use std::cell::{Cell, RefCell};

/// Most mode switches at one instant before the run is declared chattering (hydrodrive's
/// `Options::max_events_at_instant`).
const MAX_EVENTS_AT_INSTANT: usize = 8;

/// What the peers need of a system beyond its `OdeSystem<N>`: the run's start, how many root
/// functions to register, what its own Jacobian costs, and what a run of it records.
pub trait System<const N: usize>: OdeSystem<N> + Clone {
    /// The trace a run of it records on hydrodrive's grid.
    type Samples: Samples<Self, N>;

    /// The mode and (padded) state at t = 0, before the events that hold there at once.
    fn start(&self) -> (Self::Mode, SVector<f64, N>);

    /// The most event functions any mode has: the root functions a library is given.
    fn root_count(&self) -> usize;

    /// Right-hand sides inside one call of its own `jacobian` (the differences it takes): 0
    /// for an analytic one.
    fn jacobian_rhs(&self) -> u64;

    /// Whether its `jacobian` reads the right-hand side `f` it is handed (a difference
    /// Jacobian does; the drive's analytic one does not).
    fn jacobian_reads_rhs(&self) -> bool;

    /// Whether its `jacobian` writes the same entries in every mode, so that one matrix, zero
    /// at first, can be kept for a run (a circuit: its structural non-zeros); else the matrix
    /// is zeroed at every call.
    fn jacobian_pattern_fixed(&self) -> bool;

    /// The state whose maximum is located on every step (the drive's p1, the circuit's
    /// measured node).
    fn peak_state(&self) -> usize;

    /// How a maximum inside a step is located on the library's interpolated slope.
    fn peak_search(&self) -> PeakSearch;

    /// A run's recording, with the sample at t = 0.
    fn samples(
        &self,
        sample_interval_s: f64,
        t_end_s: f64,
        mode: Self::Mode,
        y0: &SVector<f64, N>,
    ) -> Self::Samples;
}

impl<const N: usize> System<N> for Drive
where
    Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
{
    type Samples = DriveSamples;

    fn start(&self) -> (Mode, SVector<f64, N>) {
        let (mode, y) = self.initial();
        (mode, shrink(&y))
    }

    /// Spool 2, pilot poppet 2 with a pilot valve, shaft 1 with a reactive load.
    fn root_count(&self) -> usize {
        (2 + if self.pilot.is_some() { 2 } else { 0 } + 1).min(MAX_EVENTS)
    }

    fn jacobian_rhs(&self) -> u64 {
        0
    }

    fn jacobian_reads_rhs(&self) -> bool {
        false
    }

    fn jacobian_pattern_fixed(&self) -> bool {
        false
    }

    fn peak_state(&self) -> usize {
        P1
    }

    fn peak_search(&self) -> PeakSearch {
        PeakSearch::Bisection
    }

    fn samples(&self, dt: f64, t_end: f64, mode: Mode, y0: &SVector<f64, N>) -> DriveSamples {
        DriveSamples::new(self, dt, t_end, mode, y0)
    }
}

/// How a maximum inside a step is located: the zero of the interpolated slope between a
/// positive and a non-positive end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PeakSearch {
    /// 60 halvings of the bracket (the drive: its p1 has a handful of maxima a run).
    Bisection,
    /// The Illinois method (as hydrodrive locates events) to a bracket of 4 ulp of the time:
    /// a few evaluations of the library's interpolant instead of 60. The water hammer's p2
    /// rings: it has a maximum in hundreds of steps, and each evaluation interpolates the whole
    /// state (CVODE's `CVodeGetDky`), which would charge the peers far more than hydrodrive's
    /// closed-form maximum of its step's cubic costs it.
    Illinois,
}

/// The node of a circuit whose pressure is the accuracy measure: `p2` (the water hammer's
/// distributor) where there is one, else the circuit's first node.
pub fn measured_node(circuit: &Circuit) -> usize {
    circuit.node("p2").unwrap_or(0)
}

impl<const N: usize> System<N> for Circuit {
    type Samples = CircuitSamples;

    fn start(&self) -> (CircuitMode, SVector<f64, N>) {
        let (mode, y) = self.initial();
        let mut v = SVector::<f64, N>::zeros();
        v.as_mut_slice()[..y.len()].copy_from_slice(&y);
        (mode, v)
    }

    /// Every element's most event functions, together (what `Circuit::build` bounds by
    /// `MAX_EVENTS`).
    fn root_count(&self) -> usize {
        self.elements
            .iter()
            .map(|e| e.model.max_events())
            .sum::<usize>()
            .min(MAX_EVENTS)
    }

    /// None: the circuit's Jacobian is assembled from its elements' analytic partials.
    fn jacobian_rhs(&self) -> u64 {
        0
    }

    fn jacobian_reads_rhs(&self) -> bool {
        true
    }

    /// `Circuit::jacobian` writes the entries of its pattern, which the modes do not change.
    fn jacobian_pattern_fixed(&self) -> bool {
        true
    }

    fn peak_state(&self) -> usize {
        self.nodes[measured_node(self)].state
    }

    fn peak_search(&self) -> PeakSearch {
        PeakSearch::Illinois
    }

    fn samples(
        &self,
        dt: f64,
        t_end: f64,
        mode: CircuitMode,
        y0: &SVector<f64, N>,
    ) -> CircuitSamples {
        CircuitSamples::new(self, dt, t_end, mode, &y0.as_slice()[..self.states])
    }
}

/// A system, its current mode, and counters.
pub struct Model<S: System<N>, const N: usize> {
    pub sys: S,
    /// The system's own states (`dimension()`): what the libraries integrate.
    n: usize,
    mode: Cell<S::Mode>,
    rhs_evals: Cell<u64>,
    jac_evals: Cell<u64>,
    events: Cell<u64>,
    scale: SVector<f64, N>,
    /// `System::root_count`.
    n_roots: usize,
    /// The last time the forcing was evaluated at, and the forcing there.
    forcing: Cell<Option<(f64, S::Forcing)>>,
    /// The Jacobian's matrix, kept for the run (`System::jacobian_pattern_fixed`).
    jac: RefCell<Box<SMatrix<f64, N, N>>>,
}

impl<S: System<N>, const N: usize> Model<S, N> {
    pub fn new(sys: &S, mode: S::Mode) -> Self {
        let scale = sys.scale();
        Self {
            n: sys.dimension(),
            sys: sys.clone(),
            mode: Cell::new(mode),
            rhs_evals: Cell::new(0),
            jac_evals: Cell::new(0),
            events: Cell::new(0),
            scale,
            n_roots: sys.root_count(),
            forcing: Cell::new(None),
            jac: RefCell::new(Box::new(SMatrix::zeros())),
        }
    }

    /// The states the libraries integrate (the system's own, without padding).
    pub fn dim(&self) -> usize {
        self.n
    }

    /// The forcing at `t`: the kept one if `t` is the time it was evaluated at.
    fn forcing(&self, t: f64) -> S::Forcing {
        match self.forcing.get() {
            Some((tf, at)) if tf.to_bits() == t.to_bits() => at,
            _ => {
                let at = self.sys.forcing(t);
                self.forcing.set(Some((t, at)));
                at
            }
        }
    }

    pub fn mode(&self) -> S::Mode {
        self.mode.get()
    }

    /// `rtol × scale` over the system's own states: hydrodrive's absolute tolerance.
    pub fn atol(&self, rtol: f64) -> Vec<f64> {
        self.scale.as_slice()[..self.n]
            .iter()
            .map(|s| s * rtol)
            .collect()
    }

    /// The root functions a library is given (`System::root_count`).
    pub fn root_count(&self) -> usize {
        self.n_roots
    }

    /// The system's padded state from a library's vector of its `dim()` states.
    pub fn pad(&self, y: &[f64]) -> SVector<f64, N> {
        let mut v = SVector::<f64, N>::zeros();
        v.as_mut_slice()[..self.n].copy_from_slice(&y[..self.n]);
        v
    }

    /// Right-hand-side evaluations, those inside the system's own Jacobians included.
    pub fn rhs_evals(&self) -> u64 {
        self.rhs_evals.get() + self.jac_evals.get() * self.sys.jacobian_rhs()
    }
    pub fn jac_evals(&self) -> u64 {
        self.jac_evals.get()
    }
    pub fn events(&self) -> u64 {
        self.events.get()
    }

    /// dy/dt in the current mode.
    pub fn rhs(&self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N> {
        self.rhs_evals.set(self.rhs_evals.get() + 1);
        self.sys.rhs(self.mode.get(), &self.forcing(t), y)
    }

    /// ∂f/∂y in the current mode, handed to `use_it`: the system's own Jacobian where it has
    /// one (the direct valve's analytic one; a circuit's by grouped differences, which writes
    /// only its structural non-zeros into a matrix kept for the run, zero at first), else
    /// forward differences exactly as hydrodrive's integrator takes them. `f` is the
    /// right-hand side at `(t, y)` where the library has it (CVODE hands it over); else it is
    /// evaluated if the system reads it.
    pub fn jacobian_with<R>(
        &self,
        t: f64,
        y: &SVector<f64, N>,
        f: Option<&SVector<f64, N>>,
        use_it: impl FnOnce(&SMatrix<f64, N, N>) -> R,
    ) -> R {
        self.jac_evals.set(self.jac_evals.get() + 1);
        let mode = self.mode.get();
        let mut jac = self.jac.borrow_mut();
        if !self.sys.jacobian_pattern_fixed() {
            jac.fill(0.0);
        }
        let mut f_t = SVector::<f64, N>::zeros();
        let at = self.forcing(t);
        let f0 = match f {
            Some(f) => *f,
            None if self.sys.jacobian_reads_rhs() => self.rhs(t, y),
            None => SVector::zeros(),
        };
        if !self.sys.jacobian(mode, &at, y, &f0, &mut jac, &mut f_t) {
            let f0 = match f {
                Some(f) => *f,
                None => self.rhs(t, y),
            };
            let sqrt_eps = f64::EPSILON.sqrt();
            for j in 0..self.n {
                let delta = sqrt_eps * y[j].abs().max(self.scale[j]);
                let mut yp = *y;
                yp[j] += delta;
                let fp = self.rhs(t, &yp);
                jac.set_column(j, &((fp - f0) / (yp[j] - y[j])));
            }
        }
        use_it(&jac)
    }

    /// The current mode's event functions (an event fires when one goes from >= 0 to < 0).
    pub fn event_functions(&self, t: f64, y: &SVector<f64, N>, g: &mut [f64; MAX_EVENTS]) -> usize {
        self.sys.events(self.mode.get(), t, y, g)
    }

    /// Handles event `index` at `t` (hydrodrive's `on_event`: switches the mode and may project
    /// `y`), counts it, then applies every event that holds at once at the same instant, as
    /// hydrodrive's integrator does before it restarts.
    pub fn switch(&self, index: usize, t: f64, y: &mut SVector<f64, N>) -> Result<(), String> {
        let mut mode = self.mode.get();
        self.sys.on_event(index, &mut mode, t, y);
        self.mode.set(mode);
        self.events.set(self.events.get() + 1);
        self.resolve_at_instant(t, y)
    }

    /// Applies every event whose function is already < 0 at `(t, y)`.
    pub fn resolve_at_instant(&self, t: f64, y: &mut SVector<f64, N>) -> Result<(), String> {
        let mut g = [0.0; MAX_EVENTS];
        for _ in 0..=MAX_EVENTS_AT_INSTANT {
            let n = self.event_functions(t, y, &mut g);
            let Some(i) = (0..n).find(|&i| g[i] < 0.0) else {
                return Ok(());
            };
            let mut mode = self.mode.get();
            self.sys.on_event(i, &mut mode, t, y);
            self.mode.set(mode);
            self.events.set(self.events.get() + 1);
        }
        Err(format!(
            "more than {MAX_EVENTS_AT_INSTANT} mode switches at t = {t} s: chattering"
        ))
    }

    /// The event functions as a library's root functions: the mode's `n` functions, each as
    /// [`root_value`], then the constant 1 up to `System::root_count` (slots the mode does not
    /// use).
    pub fn root_functions(&self, t: f64, y: &SVector<f64, N>, out: &mut [f64]) {
        let mut g = [0.0; MAX_EVENTS];
        let n = self.event_functions(t, y, &mut g);
        for (i, o) in out.iter_mut().enumerate() {
            *o = if i < n { root_value(g[i]) } else { 1.0 };
        }
    }

    /// The first kink of the forcing strictly after `t`.
    pub fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.sys.next_breakpoint(t)
    }
}

/// An event function's value as a root function. hydrodrive's rule is that an event fires when
/// its function goes from `>= 0` to `< 0`: a function that starts a mode at exactly 0 (a
/// poppet with no overlap just off its seat: `overlap − x` at x = 0) and goes negative has
/// fired. Libraries look for sign changes as `g0·g1 < 0` and take a start at 0 as no sign at
/// all (diffsol: the product is 0; CVODE: the sign just after the start becomes the
/// reference), so such an event would be missed: a 0 is handed over as `ZERO_AS`, a positive
/// number far below any meaningful value of the model's functions (forces in N, travels in m,
/// speeds in rad/s), large enough that its product with any |g| ≥ `ZERO_AS` does not underflow.
pub fn root_value(g: f64) -> f64 {
    if g >= 0.0 { g.max(ZERO_AS) } else { g }
}

/// sqrt(f64::MIN_POSITIVE), about 1.5e-154.
const ZERO_AS: f64 = 1.491_668_146_240_041_3e-154;

/// What a peer does at the forcing's kinks in time (`OdeSystem::next_breakpoint`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Breakpoints {
    /// Integrate across them (the error control copes), as the Python peers do.
    Ignore,
    /// Stop on each exactly (a stop time), keeping the method's history, as hydrodrive lands
    /// its steps on them.
    Stop,
    /// Stop on each and restart the method there (order 1 again for a multistep method).
    Restart,
}

impl Breakpoints {
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "ignore" => Ok(Self::Ignore),
            "stop" => Ok(Self::Stop),
            "restart" => Ok(Self::Restart),
            _ => Err(format!(
                "--breakpoints {s}: expected ignore, stop or restart"
            )),
        }
    }

    /// The next time to stop at after `t`: the next kink (unless ignored) or the end.
    pub fn next_stop<S: System<N>, const N: usize>(
        self,
        model: &Model<S, N>,
        t: f64,
        t_end: f64,
    ) -> f64 {
        match self {
            Self::Ignore => t_end,
            Self::Stop | Self::Restart => model
                .next_breakpoint(t)
                .filter(|&tb| tb < t_end)
                .unwrap_or(t_end),
        }
    }
}
