//! What every solver's run produces, measured the same way: the trace sampled on hydrodrive's
//! grid from the solver's own interpolant, the maximum of the measured pressure (the drive's p1,
//! the circuit's measured node) located on the solver's steps, for the drive the four stages
//! (t_close) by hydrodrive's rule, and the work counts.

use crate::model::{PeakSearch, System, measured_node};
use hydrodrive_core::circuit::{Circuit, CircuitMode, MAX_ELEMENTS};
use hydrodrive_core::model::element::MAX_PORTS;
use hydrodrive_core::model::{Drive, Mode, pad};
use hydrodrive_core::solver::OdeSystem;
use hydrodrive_core::stages::Stages;
use hydrodrive_core::trace::{RowBatch, Trace};
use nalgebra::SVector;

/// Bisection steps for a maximum inside a step (the bracket shrinks 2^-60).
const PEAK_BISECTIONS: usize = 60;

/// Samples held back, handed over at the end.
pub trait Flush {
    fn flush(&mut self);
}

/// What a run keeps of each sample on the grid.
pub trait Samples<S: System<N>, const N: usize>: Flush {
    /// The sample at grid time `t`, the state `y` (padded) in `mode`.
    fn push(&mut self, sys: &S, mode: S::Mode, t: f64, y: &SVector<f64, N>);
    /// What the errors are computed from.
    fn measured(self, sys: &S) -> Measured;
}

/// A run's measured signals on hydrodrive's grid.
#[derive(Clone, Debug, Default)]
pub struct Measured {
    /// The accuracy measure's pressure [Pa]: the drive's p1, the circuit's measured node.
    pub signal_pa: Vec<f64>,
    /// Every node's pressure [Pa] (a circuit's; empty for the drive).
    pub nodes_pa: Vec<Vec<f64>>,
    /// The drive's t_close by `Stages::from_trace` (none for a circuit).
    pub t_close_s: Option<f64>,
}

/// The drive's samples: `Drive::outputs` into a `Trace`, batched as hydrodrive's `Simulation`
/// batches them, so the peers pay what it pays.
pub struct DriveSamples {
    trace: Trace,
    pending: RowBatch,
}

impl DriveSamples {
    /// Starts the trace with the sample at t = 0 (hydrodrive's `Simulation::new`).
    pub fn new<const N: usize>(
        drive: &Drive,
        sample_interval_s: f64,
        t_end_s: f64,
        mode: Mode,
        y0: &SVector<f64, N>,
    ) -> Self {
        let mut trace = Trace::default();
        trace.reserve((t_end_s / sample_interval_s).ceil() as usize + 2);
        trace.push(0.0, &drive.outputs(mode, 0.0, &pad(y0)));
        Self {
            trace,
            pending: RowBatch::default(),
        }
    }
}

impl Flush for DriveSamples {
    fn flush(&mut self) {
        self.pending.flush(&mut self.trace);
    }
}

impl<const N: usize> Samples<Drive, N> for DriveSamples
where
    Drive: System<N> + OdeSystem<N, Mode = Mode>,
{
    fn push(&mut self, drive: &Drive, mode: Mode, t: f64, y: &SVector<f64, N>) {
        self.pending
            .push(&mut self.trace, t, drive.outputs(mode, t, &pad(y)));
    }

    fn measured(self, drive: &Drive) -> Measured {
        let t_close_s = Stages::from_trace(&self.trace, drive.valve.overlap_m).t_close_s;
        Measured {
            signal_pa: self.trace.p1_pa,
            nodes_pa: Vec::new(),
            t_close_s,
        }
    }
}

/// A circuit's samples: every column of its trace (`Circuit::outputs_and_flows_into`: each
/// node's pressure, each element's signals, its flows and power), as `CircuitSimulation`
/// samples them.
pub struct CircuitSamples {
    /// One vector per column ([`Circuit::columns`]); the nodes' pressures first, in node order.
    values: Vec<Vec<f64>>,
    row: Vec<f64>,
    power: Vec<f64>,
    flows: Vec<[f64; MAX_PORTS]>,
}

impl CircuitSamples {
    /// Starts the trace with the sample at t = 0; `y0` is the circuit's own states.
    pub fn new(
        circuit: &Circuit,
        sample_interval_s: f64,
        t_end_s: f64,
        mode: CircuitMode,
        y0: &[f64],
    ) -> Self {
        let n = (t_end_s / sample_interval_s).ceil() as usize + 2;
        let columns = circuit.columns().len();
        let mut me = Self {
            values: (0..columns).map(|_| Vec::with_capacity(n)).collect(),
            row: Vec::with_capacity(columns),
            power: vec![0.0; circuit.elements.len()],
            flows: vec![[0.0; MAX_PORTS]; circuit.elements.len().min(MAX_ELEMENTS)],
        };
        me.sample(circuit, mode, 0.0, y0);
        me
    }

    fn sample(&mut self, circuit: &Circuit, mode: CircuitMode, t: f64, y: &[f64]) {
        circuit.outputs_and_flows_into(
            &mode,
            t,
            y,
            &mut self.row,
            &mut self.power,
            &mut self.flows,
        );
        for (col, v) in self.values.iter_mut().zip(&self.row) {
            col.push(*v);
        }
    }
}

impl Flush for CircuitSamples {
    fn flush(&mut self) {}
}

impl<const N: usize> Samples<Circuit, N> for CircuitSamples {
    fn push(&mut self, circuit: &Circuit, mode: CircuitMode, t: f64, y: &SVector<f64, N>) {
        self.sample(circuit, mode, t, &y.as_slice()[..circuit.states]);
    }

    fn measured(mut self, circuit: &Circuit) -> Measured {
        self.values.truncate(circuit.nodes.len());
        Measured {
            signal_pa: self.values[measured_node(circuit)].clone(),
            nodes_pa: self.values,
            t_close_s: None,
        }
    }
}

/// The grid's samples and the located maximum of a run as it goes.
pub struct Recorder<W> {
    dt: f64,
    tol: f64,
    /// Grid points sampled after t = 0.
    k: u64,
    pub samples: W,
    /// The state whose maximum is located, how, and (t s, value) of it.
    peak_state: usize,
    peak_search: PeakSearch,
    pub peak: (f64, f64),
    /// (t, slope) at the end of the last step, the start of the next one unless the method
    /// restarted there (a new mode has its own slope).
    last_slope: Option<(f64, f64)>,
}

impl<W> Recorder<W> {
    /// A run of `sys` from `y0` in `mode`: the sample at t = 0 taken.
    pub fn new<S: System<N, Samples = W>, const N: usize>(
        sys: &S,
        sample_interval_s: f64,
        t_end_s: f64,
        mode: S::Mode,
        y0: &SVector<f64, N>,
    ) -> Self
    where
        W: Samples<S, N>,
    {
        let peak_state = sys.peak_state();
        Self {
            dt: sample_interval_s,
            tol: sample_interval_s * 1e-6,
            k: 0,
            samples: sys.samples(sample_interval_s, t_end_s, mode, y0),
            peak_state,
            peak_search: sys.peak_search(),
            peak: (0.0, y0[peak_state]),
            last_slope: None,
        }
    }

    /// The state whose maximum is located on the steps.
    pub fn peak_state(&self) -> usize {
        self.peak_state
    }

    /// Forgets the slope at the end of the last step (the method restarted there).
    pub fn restarted(&mut self) {
        self.last_slope = None;
    }

    /// Samples every grid point up to `t_hi` (hydrodrive's grid: k·dt, a point counting as
    /// reached within dt·1e-6) from `interp`, the (padded) state on the step just taken, in
    /// `mode`.
    pub fn sample_to<S: System<N>, const N: usize>(
        &mut self,
        sys: &S,
        mode: S::Mode,
        t_hi: f64,
        mut interp: impl FnMut(f64) -> Result<SVector<f64, N>, String>,
    ) -> Result<(), String>
    where
        W: Samples<S, N>,
    {
        loop {
            let k = self.k + 1;
            let tk = k as f64 * self.dt;
            if tk > t_hi + self.tol {
                return Ok(());
            }
            let y = interp(tk)?;
            self.samples.push(sys, mode, tk, &y);
            self.k = k;
        }
    }

    /// Notes the largest value of the peak state on the step `[ta, tb]`: its end (its start
    /// was the last step's end), and an interior maximum located by bisection on the
    /// interpolated slope where that changes sign from + to −.
    pub fn peak_on_step(
        &mut self,
        ta: f64,
        tb: f64,
        mut value_at: impl FnMut(f64) -> Result<f64, String>,
        mut slope_at: impl FnMut(f64) -> Result<f64, String>,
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
        consider(tb, value_at(tb)?);
        let da = match self.last_slope {
            Some((t, d)) if t.to_bits() == ta.to_bits() => d,
            _ => slope_at(ta)?,
        };
        let db = slope_at(tb)?;
        self.last_slope = Some((tb, db));
        if da > 0.0 && db <= 0.0 {
            let lo = match self.peak_search {
                PeakSearch::Bisection => {
                    let (mut lo, mut hi) = (ta, tb);
                    for _ in 0..PEAK_BISECTIONS {
                        let mid = 0.5 * (lo + hi);
                        if slope_at(mid)? > 0.0 {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    lo
                }
                PeakSearch::Illinois => illinois((ta, da), (tb, db), &mut slope_at)?,
            };
            consider(lo, value_at(lo)?);
        }
        self.peak = peak;
        Ok(())
    }

    /// Hands the last samples over; whether the grid is sampled to `t_end_s`.
    pub fn finish(&mut self, t_end_s: f64) -> bool
    where
        W: Flush,
    {
        self.samples.flush();
        (self.k as f64 * self.dt) > t_end_s - self.dt * 0.5
    }

    /// The run's outcome, the counts left at 0 for the caller.
    pub fn outcome<S: System<N, Samples = W>, const N: usize>(self, sys: &S, wall_s: f64) -> Outcome
    where
        W: Samples<S, N>,
    {
        Outcome {
            measured: self.samples.measured(sys),
            peak: self.peak,
            wall_s,
            ..Outcome::default()
        }
    }
}

/// The last time at which `slope` is > 0 in the bracket `(a, da > 0)`, `(b, db <= 0)`, by the
/// Illinois method (modified regula falsi), to a bracket of 4 ulp of the time, at most
/// `PEAK_BISECTIONS` evaluations.
fn illinois(
    (mut a, mut ga): (f64, f64),
    (mut b, mut gb): (f64, f64),
    slope: &mut impl FnMut(f64) -> Result<f64, String>,
) -> Result<f64, String> {
    let tol = 4.0 * f64::EPSILON * b.abs().max(1e-3);
    let mut side = 0i8;
    for _ in 0..PEAK_BISECTIONS {
        if b - a <= tol {
            break;
        }
        let mut t = if (ga - gb).abs() <= f64::MIN_POSITIVE {
            0.5 * (a + b)
        } else {
            b - gb * (b - a) / (gb - ga)
        };
        if !(t > a && t < b) {
            t = 0.5 * (a + b);
        }
        let gt = slope(t)?;
        if gt > 0.0 {
            a = t;
            ga = gt;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        } else {
            b = t;
            gb = gt;
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        }
    }
    Ok(a)
}

/// One solver's run of one preset at one tolerance.
#[derive(Clone, Debug, Default)]
pub struct Outcome {
    pub measured: Measured,
    /// The measured pressure's maximum: (t s, p Pa).
    pub peak: (f64, f64),
    /// Right-hand-side evaluations, those inside Jacobians included (a circuit's grouped
    /// differences, the pilot valve's forward ones).
    pub rhs_evals: u64,
    pub jac_evals: u64,
    /// LU factorisations of the iteration (Newton) matrix.
    pub lu: u64,
    /// Newton iterations (none for a Rosenbrock method).
    pub newton_iters: u64,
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
    /// The errors against a reference run.
    pub fn errors(&self, reference: &Outcome) -> Errors {
        let (a, b) = (&self.measured, &reference.measured);
        let rms = |x: &[f64], r: &[f64]| -> f64 {
            if x.is_empty() || x.len() != r.len() {
                return f64::NAN;
            }
            let sum: f64 = x.iter().zip(r).map(|(x, r)| (x - r).powi(2)).sum();
            (sum / x.len() as f64).sqrt()
        };
        let nodes_rel = if a.nodes_pa.is_empty() || a.nodes_pa.len() != b.nodes_pa.len() {
            f64::NAN
        } else {
            a.nodes_pa
                .iter()
                .zip(&b.nodes_pa)
                .map(|(x, r)| {
                    let (lo, hi) = r
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                            (lo.min(*v), hi.max(*v))
                        });
                    rms(x, r) / (hi - lo)
                })
                .fold(0.0, f64::max)
        };
        Errors {
            peak_mpa: (self.peak.1 - reference.peak.1).abs() * 1e-6,
            t_close_s: match (a.t_close_s, b.t_close_s) {
                (Some(x), Some(y)) => (x - y).abs(),
                _ => f64::NAN,
            },
            rms_mpa: rms(&a.signal_pa, &b.signal_pa) * 1e-6,
            nodes_rel,
        }
    }
}

#[derive(Clone, Copy, Debug)]
pub struct Errors {
    /// The measured pressure's located maximum [MPa].
    pub peak_mpa: f64,
    /// The drive's t_close [s] (NaN for a circuit).
    pub t_close_s: f64,
    /// RMS over the grid of the measured pressure [MPa].
    pub rms_mpa: f64,
    /// A circuit's every node: the largest over nodes of the RMS error over the grid divided
    /// by the node's range in the reference (NaN for the drive).
    pub nodes_rel: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The slope cos t falls through 0 at π/2: both searches find it, the Illinois method in a
    /// few evaluations.
    #[test]
    fn a_maximum_is_located_on_the_slope() {
        let mut calls = 0;
        let mut slope = |t: f64| {
            calls += 1;
            Ok(t.cos())
        };
        let t = illinois((1.0, 1f64.cos()), (2.0, 2f64.cos()), &mut slope).expect("finds it");
        assert!((t - std::f64::consts::FRAC_PI_2).abs() < 1e-14, "{t}");
        assert!(calls < 12, "{calls} evaluations");
    }
}
