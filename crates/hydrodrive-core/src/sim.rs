//! `Simulation`: the one object the CLI, the GUI and the tests drive.
//!
//! It owns the parameters, the drive built from them, the integrator with its state and mode,
//! and the trace. It steps to a time, takes new parameters mid-run (the run goes on from the
//! current state with the new values), restarts from t = 0, and samples the trace at a fixed
//! interval from each step's interpolant. There is no wall clock inside: two runs of the same
//! parameters give the same numbers, bit for bit.

use crate::model::balance::Ledger;
use crate::model::load::ShaftMode;
use crate::model::relief_valve::{SpoolMode, project_spool};
use crate::model::{
    Drive, Forcing, Inputs, Mode, NSTATE, OMEGA2, Outputs, P1, PC, State, V, VP, X, XP, pad, shrink,
};
use crate::params::{LoadKind, Params, ParamsError};
use crate::solver::{Integrator, Options, Segment, SolverError, Stats};
use crate::stages::Stages;
use crate::trace::{RowBatch, Trace};

/// `with_integrator!(integ, i => expr)` evaluates `expr` with `i` bound to the integrator of
/// whichever size [`Integ`] holds (the code is the same for both, generic in `N`).
macro_rules! with_integrator {
    ($integ:expr, $i:ident => $e:expr) => {
        match $integ {
            Integ::Direct($i) => $e,
            Integ::Pilot($i) => $e,
        }
    };
}

/// Why a simulation could not go on.
#[derive(Clone, Debug, thiserror::Error)]
pub enum SimError {
    /// The parameters failed validation.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// The integrator stopped (its step collapsed, the state went non-finite, …).
    #[error("the solver stopped: {0} (the trace is kept up to there)")]
    Solver(#[from] SolverError),
    /// A time before the last step, which the simulation no longer holds.
    #[error("t = {t_s} s is no longer held: the simulation is at {now_s} s")]
    NotHeld {
        /// The time asked for [s].
        t_s: f64,
        /// The time the simulation has reached [s].
        now_s: f64,
    },
}

/// One run of the drive: its parameters, the drive built from them, the integrator with its state
/// and mode, the trace and the books.
pub struct Simulation {
    params: Params,
    drive: Drive,
    integ: Integ,
    trace: Trace,
    /// Time of the sample the interval counts from, and how many intervals have been sampled.
    sample_base_s: f64,
    samples_since_base: u64,
    /// Work done before the last parameter change.
    stats_before: Stats,
    /// The highest line pressure since t = 0, located on the solver's steps: (time s, p1 Pa).
    peak_p1: (f64, f64),
    /// Volumes and energies since t = 0, booked on every step.
    ledger: Ledger,
    /// Whether accepted steps are sampled into the trace (a co-simulation or a fit that reads
    /// the state itself keeps none).
    keep_trace: bool,
    /// Samples taken but not yet in the trace: the steps of one call append here and the call
    /// hands them to the trace, column by column, before it returns (empty between calls).
    pending_rows: RowBatch,
    /// The last accepted step, widened to the full state: what [`Self::outputs_at`] reads
    /// between the steps' ends.
    last_step: Option<Segment<NSTATE, Mode>>,
}

fn solver_options(p: &Params) -> Options {
    Options {
        rtol: p.run.rel_tol,
        h_max: (p.run.t_end_s / 10.0).clamp(1e-4, 0.05),
        ..Options::default()
    }
}

impl Simulation {
    /// A simulation at t = 0 of valid parameters.
    pub fn new(params: Params) -> Result<Self, SimError> {
        params.validate(&format!("preset '{}'", params.name))?;
        let drive = Drive::from_params(&params);
        let (mode, y0) = drive.initial();
        let integ = Integ::new(&drive, mode, 0.0, y0, solver_options(&params))?;
        let mut me = Self {
            params,
            drive,
            integ,
            trace: Trace::default(),
            sample_base_s: 0.0,
            samples_since_base: 0,
            stats_before: Stats::default(),
            peak_p1: (0.0, f64::NEG_INFINITY),
            ledger: Ledger::default(),
            keep_trace: true,
            pending_rows: RowBatch::default(),
            last_step: None,
        };
        me.reserve_trace();
        me.push_sample_now();
        Ok(me)
    }

    fn reserve_trace(&mut self) {
        let n = (self.params.run.t_end_s / self.params.run.sample_interval_s).ceil() as usize + 2;
        self.trace.reserve(n.min(1 << 22));
    }

    fn push_sample_now(&mut self) {
        let t = self.integ.t();
        if self.integ.y()[P1] > self.peak_p1.1 {
            self.peak_p1 = (t, self.integ.y()[P1]);
        }
        let o = self.drive.outputs(self.integ.mode(), t, &self.integ.y());
        self.trace.push(t, &o);
    }

    /// Runs a whole preset to its `run.t_end_s` (use [`Self::new`] and [`Self::run_to_end`] to
    /// keep the trace of a run that fails).
    pub fn run(params: Params) -> Result<Self, SimError> {
        let mut sim = Self::new(params)?;
        sim.run_to_end()?;
        Ok(sim)
    }

    /// Steps to the parameters' `run.t_end_s`.
    pub fn run_to_end(&mut self) -> Result<(), SimError> {
        self.step_to(self.params.run.t_end_s)
    }

    /// Simulated time reached [s].
    pub fn t_s(&self) -> f64 {
        self.integ.t()
    }
    /// The parameters in force.
    pub fn params(&self) -> &Params {
        &self.params
    }
    /// The drive built from them, in SI.
    pub fn drive(&self) -> &Drive {
        &self.drive
    }
    /// The samples so far.
    pub fn trace(&self) -> &Trace {
        &self.trace
    }
    /// The state now, `[p1, ω2, x, v, pc, xp, vp]` in SI (the pilot's three are 0 with a direct
    /// valve).
    pub fn state(&self) -> State {
        self.integ.y()
    }
    /// The modes of the spool, the pilot poppet and the shaft now.
    pub fn mode(&self) -> Mode {
        self.integ.mode()
    }
    /// Solver work since the last restart.
    pub fn stats(&self) -> Stats {
        let mut s = self.stats_before;
        s += self.integ.stats();
        s
    }

    /// Forgets the oldest `n` samples of the trace (a live run keeps a window); the sampling
    /// grid and everything else go on unchanged.
    pub fn drop_oldest_samples(&mut self, n: usize) {
        self.trace.drop_front(n);
    }

    /// The highest line pressure since t = 0 and when: `(t s, p1 Pa)`, located between samples
    /// on the solver's own steps, so it does not depend on the sample interval.
    pub fn peak_p1(&self) -> (f64, f64) {
        self.peak_p1
    }

    /// Volumes and energies since t = 0 (kept when old samples are dropped).
    pub fn ledger(&self) -> Ledger {
        self.ledger.with_open_epoch(&self.drive, self.integ.y()[P1])
    }

    /// The four stages of the trace so far.
    pub fn stages(&self) -> Stages {
        Stages::from_trace(&self.trace, self.drive.valve.overlap_m)
    }

    /// Stops (or starts again) sampling the trace: without it the memory a run takes does not
    /// grow with its length, and its steps cost no sampling. The samples kept so far are
    /// dropped; the books, the peak and the state go on.
    pub fn set_keep_trace(&mut self, keep: bool) {
        self.keep_trace = keep;
        if !keep {
            self.trace = Trace::default();
        }
    }

    /// Integrates until the solver's steps have passed `t_s`, each step aimed at `horizon_s`
    /// (≥ `t_s`), so the steps are where the solver wants them, whatever `t_s` is: stepping on
    /// to a string of instants gives the same steps as one call to `horizon_s`. The call's
    /// samples are in the trace when it returns, also on a solver error.
    pub fn advance_past(&mut self, t_s: f64, horizon_s: f64) -> Result<(), SimError> {
        let horizon = horizon_s.max(t_s);
        let tol = self.params.run.sample_interval_s * 1e-6;
        let mut result = Ok(());
        while self.integ.t() < t_s - tol {
            with_integrator!(&mut self.integ, i => match i.step(&self.drive, horizon) {
                Ok(seg) => self.take_step(&seg),
                Err(e) => {
                    result = Err(e.into());
                    break;
                }
            });
        }
        self.pending_rows.flush(&mut self.trace);
        result
    }

    /// The mode and state at `t_s`: the current ones, or from the last step's interpolant when
    /// `t_s` lies inside it. `None` for a time the simulation no longer holds.
    pub fn state_at(&self, t_s: f64) -> Option<(Mode, State)> {
        let now = self.integ.t();
        let tol = self.params.run.sample_interval_s * 1e-6;
        if (t_s - now).abs() <= tol {
            return Some((self.integ.mode(), self.integ.y()));
        }
        self.last_step
            .as_ref()
            .filter(|seg| seg.t0 - tol <= t_s && t_s <= seg.t1 + tol)
            .map(|seg| (seg.mode, seg.state_at(t_s)))
    }

    /// The outputs at `t_s` ([`Self::state_at`]).
    pub fn outputs_at(&self, t_s: f64) -> Option<Outputs> {
        self.state_at(t_s)
            .map(|(mode, y)| self.drive.outputs(mode, t_s, &y))
    }

    /// Sets the inputs from `t_s` on, `t_s` being now or inside the last step (the solver is
    /// taken back there and goes on with the new inputs, as for new parameters).
    pub fn set_inputs_at(&mut self, t_s: f64, inputs: Inputs) -> Result<(), SimError> {
        if inputs == self.drive.inputs {
            return Ok(());
        }
        let (mode, y) = self.state_at(t_s).ok_or(SimError::NotHeld {
            t_s,
            now_s: self.integ.t(),
        })?;
        let mut drive = self.drive.clone();
        drive.inputs = inputs;
        self.ledger.close_epoch(&self.drive, y[P1]);
        self.stats_before += self.integ.stats();
        self.integ = Integ::new(&drive, mode, t_s, y, solver_options(&self.params))?;
        self.drive = drive;
        self.last_step = None;
        Ok(())
    }

    /// Integrates to `t_s`, sampling the trace on the way. On a solver error the trace holds
    /// every sample up to the time reached.
    pub fn step_to(&mut self, t_s: f64) -> Result<(), SimError> {
        self.advance_past(t_s, t_s)
    }

    /// Books an accepted step, notes its peak and samples the trace on it (the segment is in
    /// the integrator's own size; only the sampled points are widened to the full state).
    fn take_step<const N: usize>(&mut self, seg: &Segment<N, Mode>) {
        let dt = self.params.run.sample_interval_s;
        let tol = dt * 1e-6;
        let rtol = self.params.run.rel_tol;
        let atol_p1 = rtol * self.drive.state_scale()[P1];
        self.ledger.add_step(&self.drive, seg, rtol, atol_p1);
        let (tp, pp) = seg.max_of(P1);
        if pp > self.peak_p1.1 {
            self.peak_p1 = (tp, pp);
        }
        self.last_step = Some(Segment {
            t0: seg.t0,
            t1: seg.t1,
            y0: pad(&seg.y0),
            y1: pad(&seg.y1),
            f0: pad(&seg.f0),
            f1: pad(&seg.f1),
            mode: seg.mode,
        });
        if !self.keep_trace {
            return;
        }
        loop {
            let k = self.samples_since_base + 1;
            let tk = self.sample_base_s + k as f64 * dt;
            if tk > seg.t1 + tol {
                break;
            }
            let o = self.drive.outputs(seg.mode, tk, &pad(&seg.state_at(tk)));
            self.pending_rows.push(&mut self.trace, tk, o);
            self.samples_since_base = k;
        }
    }

    /// Takes new parameters from the current instant on: the state is kept (projected into the
    /// new valve's travel if it shrank) and the mode made consistent with it.
    pub fn set_params(&mut self, params: Params) -> Result<(), SimError> {
        params.validate(&format!("preset '{}'", params.name))?;
        let mut drive = Drive::from_params(&params);
        drive.inputs = self.drive.inputs;
        let t = self.integ.t();
        self.ledger.close_epoch(&self.drive, self.integ.y()[P1]);
        let (mode, y) = reconcile(&drive, self.integ.mode(), self.integ.y());
        self.stats_before += self.integ.stats();
        if (params.run.sample_interval_s - self.params.run.sample_interval_s).abs() > 0.0 {
            self.sample_base_s = self.trace.t_s.last().copied().unwrap_or(0.0);
            self.samples_since_base = 0;
        }
        let mut integ = Integ::new(&drive, mode, t, y, solver_options(&params))?;
        std::mem::swap(&mut self.integ, &mut integ);
        self.params = params;
        self.drive = drive;
        self.last_step = None;
        Ok(())
    }

    /// Back to t = 0 with the current parameters; the trace starts again.
    pub fn restart(&mut self) -> Result<(), SimError> {
        let (mode, y0) = self.drive.initial();
        self.integ = Integ::new(&self.drive, mode, 0.0, y0, solver_options(&self.params))?;
        self.stats_before = Stats::default();
        self.peak_p1 = (0.0, f64::NEG_INFINITY);
        self.ledger = Ledger::default();
        self.last_step = None;
        self.trace.clear();
        self.sample_base_s = 0.0;
        self.samples_since_base = 0;
        self.push_sample_now();
        Ok(())
    }
}

/// The integrator, sized to the drive's valve: four states for the direct valve (with its
/// analytic Jacobian), seven for the pilot-operated one. Its segments keep that size. One per
/// simulation, held in place: the pilot's larger variant costs a kilobyte once, where a box
/// would cost an indirection on every step.
#[allow(clippy::large_enum_variant)]
enum Integ {
    Direct(Integrator<4, Mode, Forcing>),
    Pilot(Integrator<NSTATE, Mode, Forcing>),
}

impl Integ {
    fn new(
        drive: &Drive,
        mode: Mode,
        t: f64,
        y: State,
        opts: Options,
    ) -> Result<Self, SolverError> {
        Ok(if drive.pilot.is_some() {
            Self::Pilot(Integrator::new(drive, mode, t, y, opts)?)
        } else {
            Self::Direct(Integrator::new(drive, mode, t, shrink::<4>(&y), opts)?)
        })
    }
    fn t(&self) -> f64 {
        with_integrator!(self, i => i.t())
    }
    fn y(&self) -> State {
        with_integrator!(self, i => pad(&i.y()))
    }
    fn mode(&self) -> Mode {
        with_integrator!(self, i => i.mode())
    }
    fn stats(&self) -> Stats {
        with_integrator!(self, i => i.stats())
    }
}

/// Makes a mode and state from one drive consistent with another drive's geometry.
fn reconcile(drive: &Drive, mode: Mode, mut y: State) -> (Mode, State) {
    let v = &drive.valve;
    let (mut x, mut vel) = (y[X], y[V]);
    let spool = project_spool(mode.spool, &mut x, &mut vel, v.overlap_m, v.stroke_m);
    (y[X], y[V]) = (x, vel);
    let pilot = match &drive.pilot {
        // A direct valve has no pilot: its states are held at zero.
        None => {
            (y[PC], y[XP], y[VP]) = (0.0, 0.0, 0.0);
            SpoolMode::Seated
        }
        Some(ps) => {
            let (mut x, mut vel) = (y[XP], y[VP]);
            let m = project_spool(mode.pilot, &mut x, &mut vel, 0.0, ps.poppet.stroke_m);
            (y[XP], y[VP]) = (x, vel);
            m
        }
    };
    let shaft = match drive.load.kind {
        LoadKind::Active => ShaftMode::Turning,
        LoadKind::Reactive if y[OMEGA2] <= 0.0 => {
            y[OMEGA2] = 0.0;
            ShaftMode::Stuck
        }
        LoadKind::Reactive => ShaftMode::Turning,
    };
    // A held shaft that now has torque enough to turn is released by the integrator's event
    // check at the instant.
    (
        Mode {
            spool,
            pilot,
            shaft,
        },
        y,
    )
}
