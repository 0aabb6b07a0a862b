//! Which parameter matters: the normalised local sensitivity S = (θ/F)·∂F/∂θ of each key
//! figure F of a run to each model parameter θ of the table, by central differences.
//!
//! The derivatives are taken on runs at a tight tolerance ([`SENSITIVITY_REL_TOL`]) with a
//! relative step of [`RELATIVE_STEP`]: the solver's error in a figure is about the tolerance
//! times the figure, so the step's truncation error (≈ step²) and the solver's noise
//! (≈ tolerance / step) are both near 1e-5 of S. A parameter whose value is 0 gets ∂F/∂θ per
//! unit instead (marked `per_unit`), with a step of the same fraction of its knob's (or
//! range's) span. A step that would leave the parameter's range is taken on one side only.
//! t_steady is a sample time of the trace, so its S resolves changes of one sample interval
//! only (`quantised`).

use crate::circuit::figures::CircuitFigure;
use crate::circuit::sim::{CircuitError, CircuitSimulation, CircuitSummary};
use crate::circuit::{Circuit, CircuitPreset};
use crate::params::table::{Origin, ROWS, Range, Row};
use crate::params::{Params, ValveKind};
use crate::sim::SimError;
use crate::summary::Summary;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// The solver's relative tolerance of the runs a derivative is taken from.
pub const SENSITIVITY_REL_TOL: f64 = 1e-8;
/// The step, as a fraction of the parameter's value.
pub const RELATIVE_STEP: f64 = 1e-3;

/// A key figure of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Figure {
    /// Peak line pressure p1 [MPa].
    PeakP1,
    /// Time of the p1 peak [s].
    PeakP1Time,
    /// End of stage 2, t_close: the valve shut for good [s].
    TClose,
    /// End of stage 3, t_steady: n2 within ±2 % of its final level [s].
    TSteady,
    /// Mean p1 over the steady window [MPa].
    SteadyP1,
    /// Mean n2 over the steady window [rpm].
    SteadyN2,
    /// Natural frequency f_n of the drive linearised where the run ends [Hz].
    NaturalFrequency,
    /// Amplitude of p1 (half of max − min) over the steady window [MPa].
    SteadyP1Amplitude,
}

impl Figure {
    /// Every figure, in the order the table lists them.
    pub const ALL: [Self; 8] = [
        Self::PeakP1,
        Self::PeakP1Time,
        Self::TClose,
        Self::TSteady,
        Self::SteadyP1,
        Self::SteadyN2,
        Self::NaturalFrequency,
        Self::SteadyP1Amplitude,
    ];

    /// The figure's name, with its unit, as `--json` writes it.
    pub fn key(self) -> &'static str {
        match self {
            Self::PeakP1 => "peak_p1_mpa",
            Self::PeakP1Time => "peak_p1_time_s",
            Self::TClose => "t_close_s",
            Self::TSteady => "t_steady_s",
            Self::SteadyP1 => "steady_p1_mpa",
            Self::SteadyN2 => "steady_n2_rpm",
            Self::NaturalFrequency => "natural_frequency_hz",
            Self::SteadyP1Amplitude => "steady_p1_amplitude_mpa",
        }
    }

    /// In words, with its unit.
    pub fn label(self) -> &'static str {
        match self {
            Self::PeakP1 => "peak p1 [MPa]",
            Self::PeakP1Time => "time of the peak [s]",
            Self::TClose => "t_close [s]",
            Self::TSteady => "t_steady [s]",
            Self::SteadyP1 => "steady p1 [MPa]",
            Self::SteadyN2 => "steady n2 [rpm]",
            Self::NaturalFrequency => "natural frequency f_n [Hz]",
            Self::SteadyP1Amplitude => "steady p1 amplitude [MPa]",
        }
    }

    /// The figure's unit (`MPa`, `s`, `rpm` or `Hz`).
    pub fn unit(self) -> &'static str {
        match self {
            Self::PeakP1 | Self::SteadyP1 | Self::SteadyP1Amplitude => "MPa",
            Self::PeakP1Time | Self::TClose | Self::TSteady => "s",
            Self::SteadyN2 => "rpm",
            Self::NaturalFrequency => "Hz",
        }
    }

    /// The figure of a run; `None` where the run does not have it (no t_close, no oscillating
    /// pair).
    pub fn of(self, s: &Summary) -> Option<f64> {
        match self {
            Self::PeakP1 => Some(s.peak_p1_mpa),
            Self::PeakP1Time => Some(s.peak_p1_time_s),
            Self::TClose => s.stages.t_close_s,
            Self::TSteady => s.stages.t_steady_s,
            Self::SteadyP1 => Some(s.steady_p1_mpa.mean),
            Self::SteadyN2 => Some(s.steady_n2_rpm.mean),
            Self::NaturalFrequency => s.linearised.natural_frequency_hz,
            Self::SteadyP1Amplitude => Some(s.steady_p1_mpa.amplitude),
        }
    }

    /// Whether the figure is asked of a run with these parameters: the steady amplitude only
    /// under ripple.
    pub fn applies(self, p: &Params) -> bool {
        self != Self::SteadyP1Amplitude || p.feed_ripple.depth > 0.0 || p.load.ripple_nm > 0.0
    }
}

/// The parameters a sensitivity is taken to: every numeric row but the run's settings, and
/// (with a direct valve) but the pilot stage's, which a direct valve does not read.
pub fn parameters(p: &Params) -> Vec<&'static Row> {
    ROWS.iter()
        .filter(|r| r.origin != Origin::Setting)
        .filter(|r| {
            p.valve.kind == ValveKind::Pilot
                || !(r.field().starts_with("pilot_") || r.field().starts_with("orifice_"))
        })
        .filter(|r| p.valve.kind == ValveKind::Direct || r.key != "valve.flow_force_coeff")
        .collect()
}

/// One parameter's effect on one figure; `K` is how the parameter is named: a drive's row's
/// key, or a circuit's key (made from its element's id, so owned).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Entry<K = &'static str> {
    /// The parameter's dotted key.
    pub key: K,
    /// S = (θ/F)·∂F/∂θ, or ∂F/∂θ [figure's unit per parameter's unit] when `per_unit`;
    /// `None` where a perturbed run lacks the figure.
    pub value: Option<f64>,
    /// The parameter is 0: the derivative per unit, not normalised.
    pub per_unit: bool,
    /// Taken on one side only (the parameter sits at its range's bound).
    pub one_sided: bool,
}

/// One figure's sensitivities, ranked by magnitude; `F` is the figure (the drive's [`Figure`]
/// or a [`CircuitFigure`]), `K` the parameters' key.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FigureSensitivity<F = Figure, K = &'static str> {
    /// The figure the entries are of.
    pub figure: F,
    /// The figure of the base run; `None`: the run does not have it, and nothing is ranked.
    pub value: Option<f64>,
    /// Ranked by |value|, largest first: the normalised entries, then the per-unit ones, then
    /// entries without a value.
    pub entries: Vec<Entry<K>>,
    /// The figure moves in steps of the sample interval (t_steady).
    pub quantised: bool,
}

impl serde::Serialize for Figure {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.key())
    }
}

/// The whole table for one set of parameters (the drive's, or with `F` and `K` those of a
/// circuit: [`CircuitSensitivity`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Sensitivity<F = Figure, K = &'static str> {
    /// The preset's name.
    pub preset: String,
    /// The solver's relative tolerance of every run.
    pub rel_tol: f64,
    /// The step, as a fraction of each parameter's value ([`RELATIVE_STEP`]).
    pub relative_step: f64,
    /// One ranking per figure that applies to the preset, in [`Figure::ALL`]'s order (a
    /// circuit's: in the order asked).
    pub figures: Vec<FigureSensitivity<F, K>>,
    /// Runs solved, the base included.
    pub solves: usize,
}

impl<F: PartialEq, K> Sensitivity<F, K> {
    /// The sensitivities of `figure`, if it was asked.
    pub fn of(&self, figure: F) -> Option<&FigureSensitivity<F, K>> {
        self.figures.iter().find(|f| f.figure == figure)
    }
}

/// A circuit's sensitivity table: its figures to its keys.
pub type CircuitSensitivity = Sensitivity<CircuitFigure, String>;

/// Why a sensitivity table was not made.
#[derive(Debug, thiserror::Error)]
pub enum SensitivityError {
    /// The run at the preset's own values failed.
    #[error("the base run failed: {0}")]
    Base(#[from] SimError),
    /// A circuit's run at the preset's own values failed.
    #[error("the base run failed: {0}")]
    CircuitBase(#[from] CircuitError),
    /// A key asked of a circuit that it does not have.
    #[error(transparent)]
    Params(#[from] crate::params::ParamsError),
    /// Stopped by `cancel` before every run was made.
    #[error("cancelled")]
    Cancelled,
}

/// The step for `row` at value `x`, and whether the parameter is 0 (per unit).
fn step_of(row: &Row, x: f64) -> (f64, bool) {
    step_in(x, row.knob().map(|k| (k.min, k.max)), row.range)
}

/// The step at value `x` of a parameter with a knob (or sweep) over `span` and the range
/// `range`, and whether the parameter is 0 (per unit).
fn step_in(x: f64, span: Option<(f64, f64)>, range: Range) -> (f64, bool) {
    if x != 0.0 {
        return (RELATIVE_STEP * x.abs(), false);
    }
    let span = match span {
        Some((min, max)) => max - min,
        None => (range.max.min(1e3) - range.min.max(-1e3)).abs(),
    };
    (RELATIVE_STEP * span.max(1e-9), true)
}

fn with_value(base: &Params, row: &Row, x: f64) -> Option<Params> {
    let mut p = base.clone();
    row.set(&mut p, x);
    p.validate("sensitivity").is_ok().then_some(p)
}

/// How a sensitivity table makes a run's summary: [`Summary::run`], or a stand-in that answers
/// from its memory of earlier runs (so that a caller can spread one table over several calls,
/// solving only the runs not yet made: the web page's table, sliced across frames). It must
/// give the same answer for the same parameters every time; a run it does not make is
/// [`SensitivityError::Cancelled`].
pub type SummaryFn<'a> = dyn Fn(Params) -> Result<Summary, SensitivityError> + Sync + 'a;

/// The sensitivity table of `base` (solved at [`SENSITIVITY_REL_TOL`]) on all cores; `progress`
/// is called with (done, total) after each run; `cancel` stops it between runs.
pub fn compute(
    base: &Params,
    progress: &(dyn Fn(usize, usize) + Sync),
    cancel: &AtomicBool,
) -> Result<Sensitivity, SensitivityError> {
    compute_rows(base, &parameters(base), progress, cancel)
}

/// [`compute`] for the chosen `rows` only.
pub fn compute_rows(
    base: &Params,
    rows: &[&'static Row],
    progress: &(dyn Fn(usize, usize) + Sync),
    cancel: &AtomicBool,
) -> Result<Sensitivity, SensitivityError> {
    compute_rows_with(base, rows, &|p| Ok(Summary::run(p)?), progress, cancel)
}

/// [`compute_rows`] with each run's summary made by `summary` (see [`SummaryFn`]).
pub fn compute_rows_with(
    base: &Params,
    rows: &[&'static Row],
    summary: &SummaryFn<'_>,
    progress: &(dyn Fn(usize, usize) + Sync),
    cancel: &AtomicBool,
) -> Result<Sensitivity, SensitivityError> {
    let mut tight = base.clone();
    tight.run.rel_tol = base.run.rel_tol.min(SENSITIVITY_REL_TOL);
    let figures: Vec<Figure> = Figure::ALL
        .into_iter()
        .filter(|f| f.applies(base))
        .collect();
    let total = 1 + 2 * rows.len();
    let done = AtomicUsize::new(0);
    let tick = || progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
    let centre = summary(tight.clone())?;
    tick();
    let params: Vec<Param<&'static str>> = rows
        .iter()
        .map(|row| {
            let x = row.value(&tight);
            let (h, per_unit) = step_of(row, x);
            Param {
                key: row.key,
                x,
                h,
                per_unit,
            }
        })
        .collect();
    let figures = differences(
        &params,
        figures,
        &centre,
        &|i, xs| with_value(&tight, rows[i], xs).and_then(|p| summary(p).ok()),
        &|f: &Figure, s| f.of(s),
        &|f| *f == Figure::TSteady,
        &tick,
        cancel,
    )?;
    Ok(Sensitivity {
        preset: base.name.clone(),
        rel_tol: tight.run.rel_tol,
        relative_step: RELATIVE_STEP,
        figures,
        solves: done.load(Ordering::Relaxed),
    })
}

/// One parameter of a table: its key, its value, its step and whether it is taken per unit.
struct Param<K> {
    key: K,
    x: f64,
    h: f64,
    per_unit: bool,
}

/// The central differences of every figure to every parameter, shared by the drive's tables
/// and a circuit's: `side(i, x)` is the run with parameter `i` at `x` (`None`: the value is
/// refused, or the run failed), `figure_of` reads a figure from a run's summary, `quantised`
/// says which figures move in steps of the sample interval. A side that cannot be run makes
/// a one-sided difference from the centre; a figure of 0 leaves S undefined.
#[allow(clippy::too_many_arguments)]
fn differences<F, K, S>(
    params: &[Param<K>],
    figures: Vec<F>,
    centre: &S,
    side: &(dyn Fn(usize, f64) -> Option<S> + Sync),
    figure_of: &dyn Fn(&F, &S) -> Option<f64>,
    quantised: &dyn Fn(&F) -> bool,
    tick: &(dyn Fn() + Sync),
    cancel: &AtomicBool,
) -> Result<Vec<FigureSensitivity<F, K>>, SensitivityError>
where
    K: Clone + Sync,
    S: Send,
{
    type Side<S> = Option<(f64, S)>;
    let sides: Vec<(Side<S>, Side<S>)> = params
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let run = |xs: f64| -> Side<S> {
                if cancel.load(Ordering::Relaxed) {
                    return None;
                }
                let s = side(i, xs).map(|s| (xs, s));
                tick();
                s
            };
            (run(p.x + p.h), run(p.x - p.h))
        })
        .collect();
    if cancel.load(Ordering::Relaxed) {
        return Err(SensitivityError::Cancelled);
    }
    Ok(figures
        .into_iter()
        .map(|figure| {
            let f0 = figure_of(&figure, centre);
            let mut entries: Vec<Entry<K>> = params
                .iter()
                .zip(&sides)
                .map(|(param, (up, down))| {
                    let x = param.x;
                    let point = |side: &Side<S>| {
                        side.as_ref()
                            .and_then(|(xs, s)| figure_of(&figure, s).map(|v| (*xs, v)))
                    };
                    let (up, down) = (point(up), point(down));
                    let centre_point = f0.map(|v| (x, v));
                    let (a, b, one_sided) = match (up, down) {
                        (Some(u), Some(d)) => (Some(d), Some(u), false),
                        (Some(u), None) => (centre_point, Some(u), true),
                        (None, Some(d)) => (Some(d), centre_point, true),
                        (None, None) => (None, None, true),
                    };
                    let derivative = match (a, b) {
                        (Some((xa, fa)), Some((xb, fb))) if (xb - xa).abs() > 0.0 => {
                            Some((fb - fa) / (xb - xa))
                        }
                        _ => None,
                    };
                    let value = match (derivative, f0) {
                        (Some(d), _) if param.per_unit => Some(d),
                        (Some(d), Some(f)) if f != 0.0 => Some(x / f * d),
                        _ => None,
                    };
                    Entry {
                        key: param.key.clone(),
                        value: f0.and(value),
                        per_unit: param.per_unit,
                        one_sided,
                    }
                })
                .collect();
            // Normalised entries first, by |S|; then the per-unit ones (in other units, so
            // ranked only among themselves); entries without a value last.
            entries.sort_by(|a, b| {
                let m = |e: &Entry<K>| e.value.map_or(-1.0, f64::abs);
                (a.value.is_none(), a.per_unit)
                    .cmp(&(b.value.is_none(), b.per_unit))
                    .then(m(b).total_cmp(&m(a)))
            });
            let quantised = quantised(&figure);
            FigureSensitivity {
                figure,
                value: f0,
                entries,
                quantised,
            }
        })
        .collect())
}

/// The keys of a circuit a sensitivity is taken to: every numeric key but the run's settings
/// and those that take whole numbers only (a line's segments), in the circuit's key order.
pub fn circuit_parameters(preset: &CircuitPreset) -> Vec<String> {
    preset
        .numeric_fields()
        .into_iter()
        .filter(|(k, _)| !k.key.starts_with("run.") && !k.whole)
        .map(|(k, _)| k.key)
        .collect()
}

/// How a circuit's sensitivity table makes a run's summary: the circuit built and run to its
/// end, or a stand-in as [`SummaryFn`] is for the drive's (the web page's table, sliced across
/// frames). The same answer for the same preset every time; a run it does not make is
/// [`SensitivityError::Cancelled`].
pub type CircuitSummaryFn<'a> =
    dyn Fn(&CircuitPreset) -> Result<CircuitSummary, SensitivityError> + Sync + 'a;

/// The summary of a circuit's whole run, as `hydrodrive run` makes it; `label` names the
/// circuit in errors.
pub fn circuit_summary(
    preset: &CircuitPreset,
    label: &str,
) -> Result<CircuitSummary, CircuitError> {
    let circuit = Circuit::build(preset, label)?;
    Ok(CircuitSummary::of(&CircuitSimulation::run(circuit)?))
}

/// The sensitivity table of a circuit `base` (its runs at [`SENSITIVITY_REL_TOL`]) of the
/// `figures` to the `keys` ([`circuit_parameters`], or some of them), on all cores, as
/// [`compute_rows_with`] makes the drive's: the same steps, one-sided differences at a range's
/// bound, per-unit derivatives at 0. Every figure comes from the same runs: the base run and two
/// per key, however many figures are asked. A perturbed value the circuit refuses (its range,
/// or a rule between values) or a perturbed run that fails leaves that side out. `label` names
/// the circuit in errors; `progress` and `cancel` as for the drive.
pub fn compute_circuit(
    base: &CircuitPreset,
    label: &str,
    keys: &[String],
    figures: Vec<CircuitFigure>,
    progress: &(dyn Fn(usize, usize) + Sync),
    cancel: &AtomicBool,
) -> Result<CircuitSensitivity, SensitivityError> {
    compute_circuit_with(
        base,
        label,
        keys,
        figures,
        &|p| Ok(circuit_summary(p, label)?),
        progress,
        cancel,
    )
}

/// [`compute_circuit`] with each run's summary made by `summary` (see [`CircuitSummaryFn`]).
pub fn compute_circuit_with(
    base: &CircuitPreset,
    label: &str,
    keys: &[String],
    figures: Vec<CircuitFigure>,
    summary: &CircuitSummaryFn<'_>,
    progress: &(dyn Fn(usize, usize) + Sync),
    cancel: &AtomicBool,
) -> Result<CircuitSensitivity, SensitivityError> {
    let mut tight = base.clone();
    let rel_tol = base.run_value("rel_tol").min(SENSITIVITY_REL_TOL);
    tight.set_number("run.rel_tol", rel_tol, label)?;
    let fields = tight.numeric_fields();
    let mut params = Vec::with_capacity(keys.len());
    for key in keys {
        let Some((field, x)) = fields.iter().find(|(f, _)| &f.key == key) else {
            return Err(crate::params::ParamsError::Parse {
                source_name: label.to_owned(),
                key: Some(key.clone()),
                message: format!("'{key}' is not a numeric key of {}", base.name),
            }
            .into());
        };
        let (h, per_unit) = step_in(*x, field.sweep, field.range);
        params.push(Param {
            key: key.clone(),
            x: *x,
            h,
            per_unit,
        });
    }
    let total = 1 + 2 * params.len();
    let done = AtomicUsize::new(0);
    let tick = || progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
    let centre = summary(&tight)?;
    tick();
    let side = |i: usize, xs: f64| -> Option<CircuitSummary> {
        let mut p = tight.clone();
        p.set_number(&params[i].key, xs, label).ok()?;
        summary(&p).ok()
    };
    let figures = differences(
        &params,
        figures,
        &centre,
        &side,
        &|f: &CircuitFigure, s| f.of(s),
        // A node's peak time is located on the solver's steps, not on the samples.
        &|_| false,
        &tick,
        cancel,
    )?;
    Ok(Sensitivity {
        preset: base.name.clone(),
        rel_tol,
        relative_step: RELATIVE_STEP,
        figures,
        solves: done.load(Ordering::Relaxed),
    })
}
