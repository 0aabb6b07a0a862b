//! hydrodrive's compiled model as the peers see it: the drive's `OdeSystem<N>` (right-hand side,
//! Jacobian, event functions, event handler, breakpoints) with the current mode held in a cell,
//! so that a library's callbacks (which see only `(t, y)`) evaluate the mode the integration is
//! in, and with every evaluation counted. The forcing (the time laws) of the last time asked
//! for is kept, so that evaluations at one time (a BDF step's Newton iterations, a difference
//! column) share it as hydrodrive's integrator shares it between the stages at a step's end.

use hydrodrive_core::model::{Drive, Forcing, Mode};
use hydrodrive_core::solver::{MAX_EVENTS, OdeSystem};
use nalgebra::{SMatrix, SVector};
use std::cell::Cell;

/// Most mode switches at one instant before the run is declared chattering (hydrodrive's
/// `Options::max_events_at_instant`).
const MAX_EVENTS_AT_INSTANT: usize = 8;

/// The drive sized to its valve (`N` = 4 for the direct valve, 7 for the pilot-operated one),
/// its current mode, and counters.
pub struct Model<const N: usize> {
    pub drive: Drive,
    mode: Cell<Mode>,
    rhs_evals: Cell<u64>,
    jac_evals: Cell<u64>,
    events: Cell<u64>,
    scale: SVector<f64, N>,
    /// The last time the forcing was evaluated at, and the forcing there.
    forcing: Cell<Option<(f64, Forcing)>>,
}

impl<const N: usize> Model<N>
where
    Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
{
    pub fn new(drive: &Drive, mode: Mode) -> Self {
        let scale = OdeSystem::<N>::scale(drive);
        Self {
            drive: drive.clone(),
            mode: Cell::new(mode),
            rhs_evals: Cell::new(0),
            jac_evals: Cell::new(0),
            events: Cell::new(0),
            scale,
            forcing: Cell::new(None),
        }
    }

    /// The forcing at `t`: the kept one if `t` is the time it was evaluated at.
    fn forcing(&self, t: f64) -> Forcing {
        match self.forcing.get() {
            Some((tf, at)) if tf.to_bits() == t.to_bits() => at,
            _ => {
                let at = OdeSystem::<N>::forcing(&self.drive, t);
                self.forcing.set(Some((t, at)));
                at
            }
        }
    }

    pub fn mode(&self) -> Mode {
        self.mode.get()
    }

    /// `rtol × scale`: hydrodrive's absolute tolerance per state.
    pub fn atol(&self, rtol: f64) -> SVector<f64, N> {
        self.scale * rtol
    }

    pub fn rhs_evals(&self) -> u64 {
        self.rhs_evals.get()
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
        OdeSystem::<N>::rhs(&self.drive, self.mode.get(), &self.forcing(t), y)
    }

    /// ∂f/∂y in the current mode: the model's analytic Jacobian where it has one (the direct
    /// valve), else forward differences exactly as hydrodrive's integrator takes them.
    pub fn jacobian(&self, t: f64, y: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        self.jac_evals.set(self.jac_evals.get() + 1);
        let mode = self.mode.get();
        // The drive's analytic Jacobian does not read the right-hand side it is given.
        let (mut jac, mut f_t) = (SMatrix::<f64, N, N>::zeros(), SVector::<f64, N>::zeros());
        let (at, unread) = (self.forcing(t), SVector::<f64, N>::zeros());
        if OdeSystem::<N>::jacobian(&self.drive, mode, &at, y, &unread, &mut jac, &mut f_t) {
            return jac;
        }
        let f0 = self.rhs(t, y);
        let sqrt_eps = f64::EPSILON.sqrt();
        let mut jac = SMatrix::<f64, N, N>::zeros();
        for j in 0..N {
            let delta = sqrt_eps * y[j].abs().max(self.scale[j]);
            let mut yp = *y;
            yp[j] += delta;
            let fp = self.rhs(t, &yp);
            jac.set_column(j, &((fp - f0) / (yp[j] - y[j])));
        }
        jac
    }

    /// The current mode's event functions (an event fires when one goes from >= 0 to < 0).
    pub fn event_functions(&self, t: f64, y: &SVector<f64, N>, g: &mut [f64; MAX_EVENTS]) -> usize {
        OdeSystem::<N>::events(&self.drive, self.mode.get(), t, y, g)
    }

    /// Handles event `index` at `t` (hydrodrive's `on_event`: switches the mode and may project
    /// `y`), counts it, then applies every event that holds at once at the same instant, as
    /// hydrodrive's integrator does before it restarts.
    pub fn switch(&self, index: usize, t: f64, y: &mut SVector<f64, N>) -> Result<(), String> {
        let mut mode = self.mode.get();
        OdeSystem::<N>::on_event(&self.drive, index, &mut mode, t, y);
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
            OdeSystem::<N>::on_event(&self.drive, i, &mut mode, t, y);
            self.mode.set(mode);
            self.events.set(self.events.get() + 1);
        }
        Err(format!(
            "more than {MAX_EVENTS_AT_INSTANT} mode switches at t = {t} s: chattering"
        ))
    }

    /// The event functions as a library's root functions: the mode's `n` functions, each as
    /// [`root_value`], then the constant 1 up to [`root_count`] (slots the mode does not use).
    pub fn root_functions(&self, t: f64, y: &SVector<f64, N>, out: &mut [f64]) {
        let mut g = [0.0; MAX_EVENTS];
        let n = self.event_functions(t, y, &mut g);
        for (i, o) in out.iter_mut().enumerate() {
            *o = if i < n { root_value(g[i]) } else { 1.0 };
        }
    }

    /// The first kink of the forcing strictly after `t`.
    pub fn next_breakpoint(&self, t: f64) -> Option<f64> {
        OdeSystem::<N>::next_breakpoint(&self.drive, t)
    }
}

/// The number of root functions a library is given: the most event functions any mode of the
/// drive has (spool 2, pilot poppet 2 with a pilot valve, shaft 1 with a reactive load).
pub fn root_count(drive: &Drive) -> usize {
    (2 + if drive.pilot.is_some() { 2 } else { 0 } + 1).min(MAX_EVENTS)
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
    pub fn next_stop<const N: usize>(self, model: &Model<N>, t: f64, t_end: f64) -> f64
    where
        Drive: OdeSystem<N, Mode = Mode, Forcing = Forcing>,
    {
        match self {
            Self::Ignore => t_end,
            Self::Stop | Self::Restart => model
                .next_breakpoint(t)
                .filter(|&tb| tb < t_end)
                .unwrap_or(t_end),
        }
    }
}
