//! What every solver's run produces, measured the same way: the trace sampled on hydrodrive's
//! grid from the solver's own interpolant, the peak of p1 located on the solver's steps, the
//! four stages (t_close) by hydrodrive's rule, and the work counts.

use hydrodrive_core::model::{Drive, Mode, P1, State};
use hydrodrive_core::stages::Stages;
use hydrodrive_core::trace::{RowBatch, Trace};

/// Bisection steps for a maximum of p1 inside a step (the bracket shrinks 2^-60).
const PEAK_BISECTIONS: usize = 60;

/// The trace and the peak of a run as it goes.
pub struct Recorder {
    dt: f64,
    tol: f64,
    /// Grid points sampled after t = 0.
    k: u64,
    pub trace: Trace,
    /// Samples not yet in the trace, batched as hydrodrive's `Simulation` batches them, so the
    /// peers pay what it pays ([`Self::finish`] hands over the last of them).
    pending: RowBatch,
    /// (t s, p1 Pa).
    pub peak: (f64, f64),
    /// (t, dp1/dt) at the end of the last step, the start of the next one unless the method
    /// restarted there (a new mode has its own slope).
    last_slope: Option<(f64, f64)>,
}

impl Recorder {
    /// Starts the trace with the sample at t = 0 (hydrodrive's `Simulation::new`).
    pub fn new(
        drive: &Drive,
        sample_interval_s: f64,
        t_end_s: f64,
        mode: Mode,
        y0: &State,
    ) -> Self {
        let mut trace = Trace::default();
        trace.reserve((t_end_s / sample_interval_s).ceil() as usize + 2);
        trace.push(0.0, &drive.outputs(mode, 0.0, y0));
        Self {
            dt: sample_interval_s,
            tol: sample_interval_s * 1e-6,
            k: 0,
            trace,
            pending: RowBatch::default(),
            peak: (0.0, y0[P1]),
            last_slope: None,
        }
    }

    /// Forgets the slope at the end of the last step (the method restarted there).
    pub fn restarted(&mut self) {
        self.last_slope = None;
    }

    /// Samples every grid point up to `t_hi` (hydrodrive's grid: k·dt, a point counting as
    /// reached within dt·1e-6) from `interp`, the state on the step just taken, in `mode`.
    pub fn sample_to(
        &mut self,
        drive: &Drive,
        mode: Mode,
        t_hi: f64,
        mut interp: impl FnMut(f64) -> Result<State, String>,
    ) -> Result<(), String> {
        loop {
            let k = self.k + 1;
            let tk = k as f64 * self.dt;
            if tk > t_hi + self.tol {
                return Ok(());
            }
            let y = interp(tk)?;
            self.pending
                .push(&mut self.trace, tk, drive.outputs(mode, tk, &y));
            self.k = k;
        }
    }

    /// Notes the largest p1 on the step `[ta, tb]`: its end (its start was the last step's
    /// end), and an interior maximum located by bisection on the interpolated dp1/dt where
    /// that changes sign from + to −.
    pub fn peak_on_step(
        &mut self,
        ta: f64,
        tb: f64,
        mut p1_at: impl FnMut(f64) -> Result<f64, String>,
        mut dp1_at: impl FnMut(f64) -> Result<f64, String>,
    ) -> Result<(), String> {
        if tb <= ta {
            return Ok(());
        }
        let mut peak = self.peak;
        let mut consider = |t: f64, p: f64| {
            if p > peak.1 {
                peak = (t, p);
            }
        };
        consider(tb, p1_at(tb)?);
        let da = match self.last_slope {
            Some((t, d)) if t.to_bits() == ta.to_bits() => d,
            _ => dp1_at(ta)?,
        };
        let db = dp1_at(tb)?;
        self.last_slope = Some((tb, db));
        if da > 0.0 && db <= 0.0 {
            let (mut lo, mut hi) = (ta, tb);
            for _ in 0..PEAK_BISECTIONS {
                let mid = 0.5 * (lo + hi);
                if dp1_at(mid)? > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            consider(lo, p1_at(lo)?);
        }
        self.peak = peak;
        Ok(())
    }

    /// Hands the last samples to the trace; whether it then holds every grid point to
    /// `t_end_s`.
    pub fn finish(&mut self, t_end_s: f64) -> bool {
        self.pending.flush(&mut self.trace);
        (self.k as f64 * self.dt) > t_end_s - self.dt * 0.5
    }
}

/// One solver's run of one preset at one tolerance.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub trace: Trace,
    /// (t s, p1 Pa).
    pub peak: (f64, f64),
    pub t_close_s: Option<f64>,
    pub rhs_evals: u64,
    pub jac_evals: u64,
    pub steps: u64,
    /// Rejected step attempts (error-test failures; Newton failures where the library counts
    /// them apart).
    pub rejected: u64,
    pub events: u64,
    /// Restarts of the method (mode switches, and kinks with `--breakpoints restart`).
    pub restarts: u64,
    /// Wall time of the solve: from building the solver at t = 0 to the end of the run,
    /// sampling and peak included (not the preset read, nor t_close from the trace).
    pub wall_s: f64,
}

impl Outcome {
    pub fn from_recorder(rec: Recorder, drive: &Drive, wall_s: f64) -> Self {
        let t_close_s = Stages::from_trace(&rec.trace, drive.valve.overlap_m).t_close_s;
        Self {
            trace: rec.trace,
            peak: rec.peak,
            t_close_s,
            rhs_evals: 0,
            jac_evals: 0,
            steps: 0,
            rejected: 0,
            events: 0,
            restarts: 0,
            wall_s,
        }
    }

    /// The errors against a reference run: (peak p1 [MPa], t_close [s], RMS of the p1 trace
    /// over the common grid [MPa]).
    pub fn errors(&self, reference: &Outcome) -> Errors {
        let n = self.trace.len().min(reference.trace.len());
        let rms = if n == 0 || self.trace.len() != reference.trace.len() {
            f64::NAN
        } else {
            let sum: f64 = (0..n)
                .map(|i| ((self.trace.p1_pa[i] - reference.trace.p1_pa[i]) * 1e-6).powi(2))
                .sum();
            (sum / n as f64).sqrt()
        };
        Errors {
            peak_mpa: (self.peak.1 - reference.peak.1).abs() * 1e-6,
            t_close_s: match (self.t_close_s, reference.t_close_s) {
                (Some(a), Some(b)) => (a - b).abs(),
                _ => f64::NAN,
            },
            rms_mpa: rms,
        }
    }
}

#[derive(Clone, Copy, Debug)]
pub struct Errors {
    pub peak_mpa: f64,
    pub t_close_s: f64,
    pub rms_mpa: f64,
}
