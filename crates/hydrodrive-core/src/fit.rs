//! Fitting a model to a recording: weighted least squares over the recording's time grid,
//! within each free parameter's physical range, by Levenberg–Marquardt (the
//! `levenberg-marquardt` crate), started from the preset's values.
//!
//! One core ([`fit_model`]) fits any model that gives the recording's columns at its instants
//! for a parameter set ([`FitModel`]): the paper's drive ([`fit`], its keys the table's, its
//! columns [`Signal`]s) and a circuit of elements ([`fit_circuit`], its keys `<id>.<field>`,
//! `node.<name>.<field>` and `fluid.<field>`, its columns the circuit's CSV columns).
//!
//! Each column of the recording is weighted by its noise level σ, given or estimated from the
//! data (the spread of its second differences: for white noise of σ, x[i+1] − 2x[i] + x[i−1]
//! has the spread √6·σ; the median absolute value is used, so the signal's own curvature hardly
//! counts). The residual of a sample is (model − measured)/σ. The model is solved at a tight
//! tolerance ([`FIT_REL_TOL`]) without a trace, and read at the recording's instants from the
//! solver's own steps. The 95 % interval of each value comes from the Jacobian at the optimum:
//! cov = (JᵀJ)⁻¹, scaled by the reduced χ² when the σ were estimated. A fit that stops short
//! (its run limit, a run that fails) reports the best point its optimiser tried.

use crate::circuit::sim::CircuitSimulation;
use crate::circuit::{Circuit, CircuitPreset, Column};
use crate::model::Outputs;
use crate::params::table::{Range, Row, row};
use crate::params::{Params, ParamsError};
use crate::signals::Signal;
use crate::sim::Simulation;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use std::cell::{Cell, RefCell};
use std::sync::atomic::{AtomicBool, Ordering};

/// The solver's relative tolerance of the runs a fit makes.
pub const FIT_REL_TOL: f64 = 1e-8;
/// The relative step of the Jacobian's forward differences.
const JACOBIAN_STEP: f64 = 1e-4;
/// The most runs a fit may take before it gives up.
pub const MAX_SOLVES: usize = 400;
/// Two free parameters correlated more than this cannot be told apart by the data.
pub const CORRELATION_LIMIT: f64 = 0.95;

/// A column of a recording, as a fit names it: a drive's [`Signal`] or a circuit's [`Column`].
pub trait Recorded {
    /// How a fit's results name the column (and the free parameters): `&'static str` for the
    /// drive's, `String` for a circuit's (made from its ids).
    type Name: Clone + AsRef<str>;
    /// The column's name, as a recording's header has it (`p1_mpa`, `x_lift_mm`).
    fn name(&self) -> Self::Name;
}

impl Recorded for Signal {
    type Name = &'static str;
    fn name(&self) -> &'static str {
        self.column_name()
    }
}

impl Recorded for Column {
    type Name = String;
    fn name(&self) -> String {
        self.name.clone()
    }
}

/// A recording: its time column and the columns the model has, in the model's units; `C` is
/// what a column is (the drive's [`Signal`] by default, or a circuit's [`Column`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Measured<C = Signal> {
    /// Sample times [s], strictly increasing from t ≥ 0 s.
    pub t_s: Vec<f64>,
    /// Each recorded column with its values at `t_s`, in its engineering unit (a signal's
    /// [`Signal::unit`], a circuit's column's quantity's).
    pub columns: Vec<(C, Vec<f64>)>,
}

/// Why a recording was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DataError {
    /// The text cannot be read as CSV.
    #[error("{source_name}: cannot read it as CSV: {reason}")]
    Csv {
        /// The recording's name, as the message names it.
        source_name: String,
        /// What the CSV reader reported.
        reason: String,
    },
    /// The header has no `t_s` column.
    #[error("{source_name}: no t_s column (the time [s]); its columns are {found}")]
    NoTime {
        /// The recording's name, as the message names it.
        source_name: String,
        /// The header's columns, comma-separated.
        found: String,
    },
    /// A column is neither `t_s`, `stage` nor one of the model's outputs.
    #[error("{source_name}: unknown column '{name}'; the model's columns are t_s, {known}")]
    UnknownColumn {
        /// The recording's name, as the message names it.
        source_name: String,
        /// The column's header.
        name: String,
        /// The model's column names, comma-separated.
        known: String,
    },
    /// The header has no column but `t_s` (and `stage`): nothing to compare with the model.
    #[error("{source_name}: no column the model has besides t_s (one of {known})")]
    NoUsableColumn {
        /// The recording's name, as the message names it.
        source_name: String,
        /// The model's column names, comma-separated.
        known: String,
    },
    /// A cell is not a finite number.
    #[error("{source_name}: row {row}, column {column}: '{text}' is not a finite number")]
    NotANumber {
        /// The recording's name, as the message names it.
        source_name: String,
        /// The row's number in the file, the header being row 1.
        row: usize,
        /// The column's header.
        column: String,
        /// The cell's text.
        text: String,
    },
    /// A time is not later than the one before it.
    #[error(
        "{source_name}: row {row}: t_s = {t} s does not come after {previous} s (time must increase)"
    )]
    TimeNotIncreasing {
        /// The recording's name, as the message names it.
        source_name: String,
        /// The row's number in the file, the header being row 1.
        row: usize,
        /// The row's time [s].
        t: f64,
        /// The time of the row before [s].
        previous: f64,
    },
    /// The first time lies before the run's start at t = 0 s.
    #[error("{source_name}: t_s starts at {t} s; a run starts at t = 0 s")]
    NegativeTime {
        /// The recording's name, as the message names it.
        source_name: String,
        /// The first time [s].
        t: f64,
    },
    /// The recording holds no more values (rows × columns) than there are free parameters.
    #[error(
        "{source_name}: {rows} rows for {free} free parameters; a fit needs more rows than unknowns"
    )]
    TooFewRows {
        /// The recording's name, as the message names it.
        source_name: String,
        /// The recording's rows.
        rows: usize,
        /// The number of free parameters.
        free: usize,
    },
}

impl Measured {
    /// Reads a CSV with a header: `t_s` and any of the drive's output columns
    /// ([`Signal::column_name`]); a `stage` column, as `hydrodrive run --csv` writes, is read
    /// past.
    pub fn parse(text: &str, source_name: &str) -> Result<Self, DataError> {
        let columns = Signal::ALL.map(|s| (s.column_name().to_owned(), s));
        Self::parse_columns(text, source_name, &columns, &["stage"])
    }
}

impl Measured<Column> {
    /// Reads a CSV with a header: `t_s` and any of `circuit`'s columns ([`Circuit::columns`]:
    /// `p_<node>_mpa`, `q_<id>_lpm`, …), as `hydrodrive run --preset circuit-… --csv` writes
    /// them.
    pub fn parse_circuit(
        text: &str,
        source_name: &str,
        circuit: &Circuit,
    ) -> Result<Self, DataError> {
        let columns: Vec<(String, Column)> = circuit
            .columns()
            .into_iter()
            .map(|c| (c.name.clone(), c))
            .collect();
        Self::parse_columns(text, source_name, &columns, &[])
    }
}

impl<C: Clone> Measured<C> {
    /// Reads a CSV with a header: `t_s` and any of the model's `columns` (by name); a column
    /// named in `skipped` is read past, any other is refused.
    pub fn parse_columns(
        text: &str,
        source_name: &str,
        columns: &[(String, C)],
        skipped: &[&str],
    ) -> Result<Self, DataError> {
        let src = || source_name.to_owned();
        let known = || {
            columns
                .iter()
                .map(|(name, _)| name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let header = reader
            .headers()
            .map_err(|e| DataError::Csv {
                source_name: src(),
                reason: e.to_string(),
            })?
            .clone();
        let time = header
            .iter()
            .position(|name| name == "t_s")
            .ok_or_else(|| DataError::NoTime {
                source_name: src(),
                found: header.iter().collect::<Vec<_>>().join(", "),
            })?;
        let mut picked: Vec<(usize, &str, C)> = Vec::new();
        for (i, name) in header.iter().enumerate() {
            if i == time || skipped.contains(&name) {
                continue;
            } else if let Some((known_name, c)) = columns.iter().find(|(n, _)| n == name) {
                picked.push((i, known_name, c.clone()));
            } else {
                return Err(DataError::UnknownColumn {
                    source_name: src(),
                    name: name.to_owned(),
                    known: known(),
                });
            }
        }
        if picked.is_empty() {
            return Err(DataError::NoUsableColumn {
                source_name: src(),
                known: known(),
            });
        }
        let mut t_s = Vec::new();
        let mut values: Vec<Vec<f64>> = vec![Vec::new(); picked.len()];
        for (r, record) in reader.records().enumerate() {
            let row_no = r + 2;
            let record = record.map_err(|e| DataError::Csv {
                source_name: src(),
                reason: e.to_string(),
            })?;
            let number = |i: usize, column: &str| -> Result<f64, DataError> {
                let text = record.get(i).unwrap_or("");
                text.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| DataError::NotANumber {
                        source_name: src(),
                        row: row_no,
                        column: column.to_owned(),
                        text: text.to_owned(),
                    })
            };
            let t = number(time, "t_s")?;
            if let Some(&previous) = t_s.last() {
                if t <= previous {
                    return Err(DataError::TimeNotIncreasing {
                        source_name: src(),
                        row: row_no,
                        t,
                        previous,
                    });
                }
            } else if t < 0.0 {
                return Err(DataError::NegativeTime {
                    source_name: src(),
                    t,
                });
            }
            t_s.push(t);
            for ((i, name, _), col) in picked.iter().zip(values.iter_mut()) {
                col.push(number(*i, name)?);
            }
        }
        Ok(Self {
            t_s,
            columns: picked
                .into_iter()
                .zip(values)
                .map(|((_, _, c), v)| (c, v))
                .collect(),
        })
    }
}

/// The noise level of a recorded column, estimated from its second differences (see the
/// module).
pub fn estimated_sigma(values: &[f64]) -> f64 {
    let mut d: Vec<f64> = values
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs())
        .collect();
    let span = values.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if d.is_empty() {
        return span.max(1.0) * 1e-6;
    }
    d.sort_by(f64::total_cmp);
    let median = d[d.len() / 2];
    // Median of |N(0, 6σ²)| = 0.6745·√6·σ; a noise-free column gets a floor.
    (median / (0.6745 * 6f64.sqrt())).max(span.max(1e-12) * 1e-6)
}

/// One fitted value; `K` is how its key is named (the drive's table's, or a circuit's own).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Fitted<K = &'static str> {
    /// The free parameter's dotted key.
    pub key: K,
    /// Its unit symbol (empty for a pure number).
    pub unit: &'static str,
    /// The preset's value the fit started from, in that unit.
    pub start: f64,
    /// The fitted value, in that unit.
    pub value: f64,
    /// The 95 % confidence interval.
    pub ci95: [f64; 2],
}

/// A column's weight and how it came about; `K` names the column.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Weight<K = &'static str> {
    /// The recording's column (`p1_mpa`, `x_lift_mm`, …).
    pub column: K,
    /// The noise level σ the column's residuals are divided by, in the column's unit.
    pub sigma: f64,
    /// Whether σ was estimated from the data rather than given.
    pub estimated: bool,
}

/// What a fit found; `P` is the parameter set (the drive's [`Params`], or a
/// [`CircuitPreset`]), `K` how its keys and the recording's columns are named.
#[derive(Clone, Debug, PartialEq)]
pub struct FitResult<P = Params, K = &'static str> {
    /// The preset with the fitted values.
    pub params: P,
    /// Each free parameter's start, fitted value and interval, in the order asked.
    pub fitted: Vec<Fitted<K>>,
    /// The correlation of the free parameters (row and column in `fitted`'s order).
    pub correlation: Vec<Vec<f64>>,
    /// Pairs `(i, j)` that cannot be told apart: |r| > [`CORRELATION_LIMIT`].
    pub confounded: Vec<(usize, usize, f64)>,
    /// The RMS of (model − measured) per column, in the column's unit.
    pub rms: Vec<(K, f64)>,
    /// Each column's weight, in the recording's order.
    pub weights: Vec<Weight<K>>,
    /// Runs of the model the fit made.
    pub solves: usize,
    /// Whether the optimiser reported success and the residuals at its optimum could be computed.
    pub converged: bool,
    /// Why the optimiser stopped, in its words.
    pub termination: String,
}

/// A circuit's fit: its fitted preset, its keys and columns named from its ids and nodes.
pub type CircuitFitResult = FitResult<CircuitPreset, String>;

/// What a fit is asked.
#[derive(Clone, Debug, Default)]
pub struct FitOptions {
    /// The keys to fit.
    pub free: Vec<String>,
    /// Noise levels given for columns (the rest are estimated).
    pub sigma: Vec<(String, f64)>,
    /// The most runs the fit may take ([`MAX_SOLVES`] when `None`); a fit that needs more
    /// stops there, unconverged, at its best point.
    pub max_solves: Option<usize>,
}

/// Why a fit could not start or run.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// The recording was refused.
    #[error(transparent)]
    Data(#[from] DataError),
    /// A free parameter is not a numeric key the model has (or not one a fit can vary), or is
    /// named twice, or none is named.
    #[error("free parameter '{key}': {why}")]
    Free {
        /// The key as named (empty when none is).
        key: String,
        /// What is wrong with it.
        why: String,
    },
    /// A given noise level names no column of the recording, or is not positive.
    #[error("noise level '{text}': {why}")]
    Sigma {
        /// The `column=value` pair as read.
        text: String,
        /// What is wrong with it.
        why: String,
    },
    /// The preset, at the fit's tolerance, fails validation.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// The model does not solve at the preset's own values.
    #[error("the model cannot be solved at the preset's own values: {0}")]
    Start(String),
    /// The fit was cancelled.
    #[error("cancelled after {solves} runs")]
    Cancelled {
        /// Runs made before it stopped.
        solves: usize,
    },
}

/// The model's columns at the recording's instants, solved for `p`; `None` if it fails.
pub fn model_at(p: &Params, data: &Measured) -> Option<Vec<Vec<f64>>> {
    let mut run = ModelRun::new(p, data)?;
    loop {
        if let Some(columns) = run.step(data, usize::MAX) {
            return columns;
        }
    }
}

/// [`model_at`] in steps, a few of the recording's instants at a time, for a caller that
/// spreads one run over several calls (the web page's fit, across frames): the same solves, so
/// the same columns to the bit.
pub struct ModelRun {
    sim: Simulation,
    /// The recording's last instant [s].
    t_last: f64,
    out: Vec<Vec<f64>>,
    /// The next instant to solve to (an index into the recording's times).
    next: usize,
}

impl ModelRun {
    /// A run of the model for `data` from `p` (run for at least the recording's length);
    /// `None` if `p` does not make a simulation.
    pub fn new(p: &Params, data: &Measured) -> Option<Self> {
        let t_last = data.t_s.last().copied().unwrap_or(0.0);
        let mut p = p.clone();
        if p.run.t_end_s < t_last {
            p.run.t_end_s = t_last;
        }
        let mut sim = Simulation::new(p).ok()?;
        sim.set_keep_trace(false);
        Some(Self {
            sim,
            t_last,
            out: data
                .columns
                .iter()
                .map(|_| Vec::with_capacity(data.t_s.len()))
                .collect(),
            next: 0,
        })
    }

    /// Solves on through up to `instants` more of `data`'s instants: `None` while some remain,
    /// then the columns, `Some(None)` if the solve failed.
    pub fn step(&mut self, data: &Measured, instants: usize) -> Option<Option<Vec<Vec<f64>>>> {
        let end = self.next.saturating_add(instants).min(data.t_s.len());
        for &t in &data.t_s[self.next..end] {
            if self.sim.advance_past(t, self.t_last).is_err() {
                return Some(None);
            }
            let Some(o): Option<Outputs> = self.sim.outputs_at(t) else {
                return Some(None);
            };
            for ((s, _), col) in data.columns.iter().zip(self.out.iter_mut()) {
                col.push(s.of(&o));
            }
        }
        self.next = end;
        (end == data.t_s.len()).then(|| Some(std::mem::take(&mut self.out)))
    }
}

/// How a fit solves the model at a point: the columns of the recording at its instants, in
/// their units, for a parameter set `P` (`None` if the model fails there). For the drive it is
/// [`model_at`], or a stand-in that answers from its memory of earlier runs (what lets a caller
/// spread one fit over several calls, each redoing the cheap steps and solving only the points
/// not yet solved: the web page's fit, sliced across frames); for a circuit
/// [`circuit_model_at`]. It must give the same answer for the same point every time.
pub type ModelFn<'a, P = Params, C = Signal> =
    dyn Fn(&P, &Measured<C>) -> Option<Vec<Vec<f64>>> + 'a;

/// One free parameter as the fit's core takes it; `K` names it.
#[derive(Clone, Debug, PartialEq)]
pub struct Free<K> {
    /// Its key (`fluid.air_content_pct`, `hose.length_m`).
    pub key: K,
    /// Its unit symbol (empty for a pure number).
    pub unit: &'static str,
    /// The values it may take: the fit stays inside them.
    pub range: Range,
    /// Its value at the start, in its unit.
    pub start: f64,
    /// The span of its knob (or sweep), if it has one: what scales a parameter that starts at 0.
    pub span: Option<(f64, f64)>,
}

impl<K> Free<K> {
    /// `x` brought inside the range (a margin inside an open bound).
    fn clamp(&self, x: f64) -> f64 {
        let r = self.range;
        let margin = 1e-9 * (r.max - r.min).abs().max(1e-300);
        let lo = if r.min_open { r.min + margin } else { r.min };
        let hi = if r.max_open { r.max - margin } else { r.max };
        x.clamp(lo, hi)
    }

    /// What the optimiser's variable is scaled by: the start, or a tenth of the knob's span
    /// for a parameter that starts at 0.
    fn scale(&self) -> f64 {
        if self.start != 0.0 {
            self.start
        } else {
            self.span.map_or(1.0, |(min, max)| (max - min) * 0.1)
        }
    }
}

/// What a fit varies and solves, whatever the model: the parameter set it starts from, its
/// free parameters, how a free value is put into a parameter set, and the model that gives the
/// recording's columns at its instants for a parameter set. `C` is what the recording's
/// columns are; the free parameters are named as its columns are ([`Recorded::Name`]).
pub struct FitModel<'a, P, C: Recorded> {
    /// The parameter set the fit starts from, at the fit's tolerance.
    pub start: P,
    /// The free parameters, in the order asked.
    pub free: Vec<Free<C::Name>>,
    /// Puts free parameter `i`'s value (in its unit, inside its range) into a parameter set.
    pub set: &'a dyn Fn(&mut P, usize, f64),
    /// The model's columns at the recording's instants for a parameter set.
    pub solve: &'a ModelFn<'a, P, C>,
    /// Refuses a start the model cannot take (the preset's validation), after the recording
    /// and the noise levels are checked.
    pub check: &'a dyn Fn(&P) -> Result<(), ParamsError>,
    /// The preset's name, as an error names it.
    pub name: String,
}

impl<P: Clone, C: Recorded> FitModel<'_, P, C> {
    /// The parameter set with the free parameters at `values` (each brought inside its range).
    fn at(&self, values: &[f64]) -> P {
        let mut p = self.start.clone();
        for (i, (f, x)) in self.free.iter().zip(values).enumerate() {
            (self.set)(&mut p, i, f.clamp(*x));
        }
        p
    }
}

/// A point of the optimiser's variables solved: the point, its residuals and their χ².
struct Solved {
    x: DVector<f64>,
    r: DVector<f64>,
    chi2: f64,
}

/// The least-squares problem: parameters scaled to their start values.
struct Problem<'a, P, C: Recorded> {
    model: &'a FitModel<'a, P, C>,
    /// θ = scale·x, with x = 1 at the start.
    scale: Vec<f64>,
    data: &'a Measured<C>,
    sigma: Vec<f64>,
    x: DVector<f64>,
    solves: &'a Cell<usize>,
    max_solves: usize,
    progress: &'a dyn Fn(usize),
    cancel: &'a AtomicBool,
    /// The last point solved.
    last: RefCell<Option<Solved>>,
    /// The best of the optimiser's own points so far.
    best: RefCell<Option<Solved>>,
}

impl<P: Clone, C: Recorded> Problem<'_, P, C> {
    /// The free parameters' values at scaled point `x`, each inside its range.
    fn values_at(&self, x: &DVector<f64>) -> Vec<f64> {
        self.model
            .free
            .iter()
            .zip(&self.scale)
            .zip(x.iter())
            .map(|((f, s), xi)| f.clamp(s * xi))
            .collect()
    }

    fn residuals_at(&self, x: &DVector<f64>) -> Option<DVector<f64>> {
        if self.cancel.load(Ordering::Relaxed) || self.solves.get() >= self.max_solves {
            return None;
        }
        if let Some(s) = self.last.borrow().as_ref()
            && &s.x == x
        {
            return Some(s.r.clone());
        }
        let model = (self.model.solve)(&self.model.at(&self.values_at(x)), self.data);
        self.solves.set(self.solves.get() + 1);
        (self.progress)(self.solves.get());
        let r = self.weighted(&model?);
        *self.last.borrow_mut() = Some(Solved {
            x: x.clone(),
            r: r.clone(),
            chi2: r.norm_squared(),
        });
        Some(r)
    }

    /// (model − measured)/σ, column after column.
    fn weighted(&self, model: &[Vec<f64>]) -> DVector<f64> {
        let n = self.data.t_s.len();
        let mut r = DVector::zeros(n * self.data.columns.len());
        for (c, ((_, measured), computed)) in self.data.columns.iter().zip(model).enumerate() {
            for i in 0..n {
                r[c * n + i] = (computed[i] - measured[i]) / self.sigma[c];
            }
        }
        r
    }
}

impl<P: Clone, C: Recorded> LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_, P, C> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.x.copy_from(x);
    }

    fn params(&self) -> DVector<f64> {
        self.x.clone()
    }

    /// The optimiser's own points (its start and its trials), the best of them kept.
    fn residuals(&self) -> Option<DVector<f64>> {
        let r = self.residuals_at(&self.x)?;
        let chi2 = r.norm_squared();
        let mut best = self.best.borrow_mut();
        if best.as_ref().is_none_or(|b| chi2 < b.chi2) {
            *best = Some(Solved {
                x: self.x.clone(),
                r: r.clone(),
                chi2,
            });
        }
        Some(r)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let r0 = self.residuals_at(&self.x)?;
        let mut j = DMatrix::zeros(r0.len(), self.x.len());
        for k in 0..self.x.len() {
            let mut x = self.x.clone();
            let h = JACOBIAN_STEP * x[k].abs().max(1e-3);
            x[k] += h;
            let r = self.residuals_at(&x)?;
            j.set_column(k, &((r - &r0) / h));
        }
        Some(j)
    }
}

/// Fits `opts.free` of `base` to `data`; `progress` is called with the runs made so far.
pub fn fit(
    base: &Params,
    data: &Measured,
    opts: &FitOptions,
    progress: &dyn Fn(usize),
    cancel: &AtomicBool,
) -> Result<FitResult, FitError> {
    fit_with(base, data, opts, &model_at, progress, cancel)
}

/// [`fit`] with the model solved by `model` (see [`ModelFn`]).
pub fn fit_with(
    base: &Params,
    data: &Measured,
    opts: &FitOptions,
    model: &ModelFn<'_>,
    progress: &dyn Fn(usize),
    cancel: &AtomicBool,
) -> Result<FitResult, FitError> {
    let rows: Vec<&'static Row> = free_keys(&opts.free, &|key| {
        row(key).ok_or_else(|| "not a numeric key of the parameter table".to_owned())
    })?;
    let mut tight = base.clone();
    tight.run.rel_tol = base.run.rel_tol.min(FIT_REL_TOL);
    let free = rows
        .iter()
        .map(|r| Free {
            key: r.key,
            unit: r.unit.symbol,
            range: r.range,
            start: r.value(&tight),
            span: r.knob().map(|k| (k.min, k.max)),
        })
        .collect();
    let set = |p: &mut Params, i: usize, x: f64| rows[i].set(p, x);
    let fitting = FitModel {
        start: tight,
        free,
        set: &set,
        solve: model,
        check: &|p| p.validate("the fit's start"),
        name: base.name.clone(),
    };
    fit_model(&fitting, data, opts, progress, cancel)
}

/// The keys named, each looked up by `lookup` (which says why a key is refused); a key named
/// twice, or none, is refused.
fn free_keys<T>(
    keys: &[String],
    lookup: &dyn Fn(&str) -> Result<T, String>,
) -> Result<Vec<T>, FitError> {
    let mut out = Vec::new();
    for (i, key) in keys.iter().enumerate() {
        let found = lookup(key).map_err(|why| FitError::Free {
            key: key.clone(),
            why,
        })?;
        if keys[..i].contains(key) {
            return Err(FitError::Free {
                key: key.clone(),
                why: "named twice".to_owned(),
            });
        }
        out.push(found);
    }
    if out.is_empty() {
        return Err(FitError::Free {
            key: String::new(),
            why: "name at least one key to fit".to_owned(),
        });
    }
    Ok(out)
}

/// Each column's weight: its σ given in `sigma`, or estimated from its values; a σ given for
/// a column the recording does not have, or not positive, is refused.
fn weights<C: Recorded>(
    data: &Measured<C>,
    sigma: &[(String, f64)],
) -> Result<Vec<Weight<C::Name>>, FitError> {
    let weights = data
        .columns
        .iter()
        .map(|(c, values)| {
            let column = c.name();
            match sigma.iter().find(|(s, _)| s == column.as_ref()) {
                Some((_, v)) => Weight {
                    column,
                    sigma: *v,
                    estimated: false,
                },
                None => Weight {
                    column,
                    sigma: estimated_sigma(values),
                    estimated: true,
                },
            }
        })
        .collect();
    for (c, v) in sigma {
        if !data.columns.iter().any(|(s, _)| s.name().as_ref() == c) {
            return Err(FitError::Sigma {
                text: format!("{c}={v}"),
                why: "the recording has no such column".to_owned(),
            });
        }
        if !(v.is_finite() && *v > 0.0) {
            return Err(FitError::Sigma {
                text: format!("{c}={v}"),
                why: "a noise level must be a positive number".to_owned(),
            });
        }
    }
    Ok(weights)
}

/// Fits the free parameters of `model` to `data`, the core of [`fit`] and [`fit_circuit`]:
/// `opts.sigma` and `opts.max_solves` as [`FitOptions`] says (its keys were read into
/// `model.free` by the caller); `progress` is called with the runs made so far, `cancel` stops
/// the fit between runs.
pub fn fit_model<P: Clone, C: Recorded>(
    model: &FitModel<'_, P, C>,
    data: &Measured<C>,
    opts: &FitOptions,
    progress: &dyn Fn(usize),
    cancel: &AtomicBool,
) -> Result<FitResult<P, C::Name>, FitError> {
    let free = &model.free;
    if data.t_s.len() * data.columns.len() <= free.len() {
        return Err(DataError::TooFewRows {
            source_name: "the recording".to_owned(),
            rows: data.t_s.len(),
            free: free.len(),
        }
        .into());
    }
    let weights = weights(data, &opts.sigma)?;
    (model.check)(&model.start)?;
    let scale: Vec<f64> = free.iter().map(Free::scale).collect();
    let x0 = DVector::from_iterator(
        free.len(),
        free.iter().zip(&scale).map(|(f, s)| f.start / s),
    );
    let solves = Cell::new(0usize);
    let problem = Problem {
        model,
        scale: scale.clone(),
        data,
        sigma: weights.iter().map(|w| w.sigma).collect(),
        x: x0.clone(),
        solves: &solves,
        max_solves: opts.max_solves.unwrap_or(MAX_SOLVES),
        progress,
        cancel,
        last: RefCell::new(None),
        best: RefCell::new(None),
    };
    if problem.residuals_at(&x0).is_none() {
        if cancel.load(Ordering::Relaxed) {
            return Err(FitError::Cancelled {
                solves: solves.get(),
            });
        }
        return Err(FitError::Start(format!(
            "preset '{}' does not solve",
            model.name
        )));
    }
    let (mut problem, report) = LevenbergMarquardt::new()
        .with_patience(40)
        .minimize(problem);
    if cancel.load(Ordering::Relaxed) {
        return Err(FitError::Cancelled {
            solves: solves.get(),
        });
    }
    // Stopped short (its run limit, a run that failed), the optimiser stands at a point it may
    // not have solved: its best point, solved, is what it found.
    let successful = report.termination.was_successful();
    let best = problem.best.take().filter(|_| !successful);
    let residuals = match best {
        Some(best) => {
            problem.x.copy_from(&best.x);
            Some(best.r)
        }
        None => problem.residuals_at(&problem.x),
    };
    let x = problem.x.clone();
    let values = problem.values_at(&x);
    let params = model.at(&values);
    let jacobian = problem.jacobian();
    let start: Vec<f64> = free.iter().map(|f| f.start).collect();
    let spread = match (&residuals, &jacobian) {
        (Some(r), Some(j)) => {
            let dof = (r.len() - free.len()).max(1) as f64;
            let factor = if weights.iter().any(|w| w.estimated) {
                r.norm_squared() / dof
            } else {
                1.0
            };
            Spread::of(j, factor, &values, &scale)
        }
        _ => Spread::unknown(free.len()),
    };
    let fitted = free
        .iter()
        .zip(values.iter().zip(&start))
        .zip(spread.ci95)
        .map(|((f, (value, start)), ci95)| Fitted {
            key: f.key.clone(),
            unit: f.unit,
            start: *start,
            value: *value,
            ci95,
        })
        .collect();
    // The residuals at the optimum are (model − measured)/σ: the RMS per column is read from
    // them; only a fit whose last point is not remembered and that has no run left solves once
    // more.
    let residuals_or_solved = residuals
        .clone()
        .or_else(|| (model.solve)(&params, data).map(|m| problem.weighted(&m)));
    let n = data.t_s.len();
    let rms = weights
        .iter()
        .enumerate()
        .map(|(c, w)| {
            let value = residuals_or_solved.as_ref().map_or(f64::NAN, |r| {
                let sum: f64 = r.rows(c * n, n).iter().map(|x| (x * w.sigma).powi(2)).sum();
                (sum / n as f64).sqrt()
            });
            (w.column.clone(), value)
        })
        .collect();
    Ok(FitResult {
        params,
        fitted,
        correlation: spread.correlation,
        confounded: spread.confounded,
        rms,
        weights,
        solves: solves.get(),
        converged: successful && residuals.is_some(),
        termination: format!("{:?}", report.termination),
    })
}

/// How far the fitted values may be off: their 95 % intervals, their correlation and the pairs
/// correlated beyond [`CORRELATION_LIMIT`].
struct Spread {
    ci95: Vec<[f64; 2]>,
    correlation: Vec<Vec<f64>>,
    confounded: Vec<(usize, usize, f64)>,
}

impl Spread {
    /// Of `n` values without a Jacobian at the optimum: unknown.
    fn unknown(n: usize) -> Self {
        Self {
            ci95: vec![[f64::NAN, f64::NAN]; n],
            correlation: Vec::new(),
            confounded: Vec::new(),
        }
    }

    /// Of the `values` (the optimiser's variables scaled by `scale`), from the Jacobian `j` at
    /// the optimum: cov = (JᵀJ)⁻¹·`factor`.
    fn of(j: &DMatrix<f64>, factor: f64, values: &[f64], scale: &[f64]) -> Self {
        let n = values.len();
        let cov = (j.transpose() * j)
            .try_inverse()
            .unwrap_or_else(|| DMatrix::from_element(n, n, f64::NAN))
            * factor;
        let ci95 = (0..n)
            .map(|k| {
                let half = 1.96 * cov[(k, k)].abs().sqrt() * scale[k].abs();
                [values[k] - half, values[k] + half]
            })
            .collect();
        let corr: Vec<Vec<f64>> = (0..n)
            .map(|a| {
                (0..n)
                    .map(|b| cov[(a, b)] / (cov[(a, a)] * cov[(b, b)]).sqrt())
                    .collect()
            })
            .collect();
        let confounded = corr
            .iter()
            .enumerate()
            .flat_map(|(a, row)| {
                row.iter()
                    .enumerate()
                    .skip(a + 1)
                    .filter(|(_, r)| r.abs() > CORRELATION_LIMIT || !r.is_finite())
                    .map(move |(b, r)| (a, b, *r))
            })
            .collect();
        Self {
            ci95,
            correlation: corr,
            confounded,
        }
    }
}

/// The columns of `data` of a circuit's run at `data`'s instants, in the columns' engineering
/// units, for `preset` (run for at least the recording's length, without a trace, read from
/// the solver's own steps as [`model_at`] reads the drive's); `None` if the circuit does not
/// build, does not solve or lacks a column.
pub fn circuit_model_at(preset: &CircuitPreset, data: &Measured<Column>) -> Option<Vec<Vec<f64>>> {
    let t_last = data.t_s.last().copied().unwrap_or(0.0);
    let mut preset = preset.clone();
    if preset.run_value("t_end_s") < t_last {
        preset
            .set_number("run.t_end_s", t_last, &preset.name.clone())
            .ok()?;
    }
    let circuit = Circuit::build(&preset, &preset.name).ok()?;
    let columns = circuit.columns();
    let at: Vec<usize> = data
        .columns
        .iter()
        .map(|(c, _)| columns.iter().position(|x| x.name == c.name))
        .collect::<Option<_>>()?;
    let mut sim = CircuitSimulation::new(circuit).ok()?;
    sim.stop_trace();
    let mut out: Vec<Vec<f64>> = at
        .iter()
        .map(|_| Vec::with_capacity(data.t_s.len()))
        .collect();
    for &t in &data.t_s {
        sim.advance_past(t, t_last).ok()?;
        let row = sim.outputs_at(t)?;
        for ((i, (c, _)), col) in at.iter().zip(&data.columns).zip(out.iter_mut()) {
            col.push(c.quantity.from_si(row[*i]));
        }
    }
    Some(out)
}

/// The keys of a circuit a fit can vary: those of its elements, nodes and fluid that take any
/// number (not the run's settings, nor a line's whole-number `segments`), in the circuit's key
/// order.
pub fn circuit_free_keys(preset: &CircuitPreset) -> Vec<String> {
    crate::sensitivity::circuit_parameters(preset)
}

/// Fits `opts.free`, keys of the circuit `base` ([`circuit_free_keys`]: `hose.length_m`,
/// `node.p1.volume_l`, `fluid.air_content_pct`), to `data`, a recording of its columns, as
/// [`fit`] fits the drive's: the same optimiser, weights, tolerance, intervals and flags.
/// `label` names the circuit in errors; `progress` and `cancel` as for the drive.
pub fn fit_circuit(
    base: &CircuitPreset,
    label: &str,
    data: &Measured<Column>,
    opts: &FitOptions,
    progress: &dyn Fn(usize),
    cancel: &AtomicBool,
) -> Result<CircuitFitResult, FitError> {
    let mut tight = base.clone();
    tight.set_number(
        "run.rel_tol",
        base.run_value("rel_tol").min(FIT_REL_TOL),
        label,
    )?;
    let fittable = circuit_free_keys(&tight);
    let fields = tight.numeric_fields();
    let free = free_keys(&opts.free, &|key| {
        let Some((field, x)) = fields.iter().find(|(f, _)| f.key == key) else {
            return Err(format!(
                "not a numeric key of {}; {}",
                base.name,
                crate::circuit::preset::keys_near(&fittable, key)
            ));
        };
        if !fittable.iter().any(|k| k == key) {
            return Err(if field.whole {
                "it takes whole numbers only; a fit varies values that take any number".to_owned()
            } else {
                "a run's setting, not a parameter of the circuit; a fit varies its elements', nodes' and fluid's".to_owned()
            });
        }
        Ok(Free {
            key: key.to_owned(),
            unit: field.unit.symbol,
            range: field.range,
            start: *x,
            span: field.sweep,
        })
    })?;
    let keys: Vec<String> = free.iter().map(|f| f.key.clone()).collect();
    let set = |p: &mut CircuitPreset, i: usize, x: f64| {
        // A key of the circuit's own: setting a number cannot be refused.
        let _ = p.set_number(&keys[i], x, label);
    };
    let fitting = FitModel {
        start: tight,
        free,
        set: &set,
        solve: &circuit_model_at,
        check: &|p| Circuit::build(p, label).map(|_| ()),
        name: base.name.clone(),
    };
    fit_model(&fitting, data, opts, progress, cancel)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y = a·exp(−t/τ), the parameter set `[a, τ]`: a model of a few lines, to see the core
    /// alone.
    fn decay(p: &[f64; 2], data: &Measured) -> Option<Vec<Vec<f64>>> {
        Some(vec![
            data.t_s.iter().map(|t| p[0] * (-t / p[1]).exp()).collect(),
        ])
    }

    fn recording() -> Measured {
        let t_s: Vec<f64> = (0..=100).map(|i| f64::from(i) * 0.01).collect();
        let truth = decay(
            &[3.0, 0.2],
            &Measured {
                t_s: t_s.clone(),
                columns: Vec::new(),
            },
        )
        .expect("solves");
        Measured {
            t_s,
            columns: vec![(Signal::P1, truth.into_iter().next().expect("a column"))],
        }
    }

    fn free(key: &'static str, start: f64) -> Free<&'static str> {
        Free {
            key,
            unit: "",
            range: Range::positive(100.0),
            start,
            span: None,
        }
    }

    fn fit_decay(
        solve: &ModelFn<'_, [f64; 2], Signal>,
        max_solves: Option<usize>,
    ) -> FitResult<[f64; 2]> {
        let set = |p: &mut [f64; 2], i: usize, x: f64| p[i] = x;
        let model = FitModel {
            start: [1.0, 0.5],
            free: vec![free("a", 1.0), free("tau", 0.5)],
            set: &set,
            solve,
            check: &|_| Ok(()),
            name: "decay".to_owned(),
        };
        let opts = FitOptions {
            sigma: vec![("p1_mpa".to_owned(), 0.01)],
            max_solves,
            ..FitOptions::default()
        };
        fit_model(
            &model,
            &recording(),
            &opts,
            &|_| {},
            &AtomicBool::new(false),
        )
        .expect("fits")
    }

    #[test]
    fn the_core_fits_any_model_of_a_parameter_set() {
        let r = fit_decay(&decay, None);
        assert!(r.converged, "{}", r.termination);
        assert!((r.params[0] - 3.0).abs() < 1e-9 && (r.params[1] - 0.2).abs() < 1e-9);
        assert_eq!(r.fitted[1].key, "tau");
        assert!(r.fitted[1].ci95[0] <= 0.2 && 0.2 <= r.fitted[1].ci95[1]);
    }

    /// Σ (model − measured)² of `decay` at `p` against `data`.
    fn squares(p: &[f64; 2], data: &Measured) -> f64 {
        let model = decay(p, data).expect("solves");
        model[0]
            .iter()
            .zip(&data.columns[0].1)
            .map(|(a, b)| (a - b).powi(2))
            .sum()
    }

    /// Stopped by its run limit at a trial, the fit reports the best point it solved, not the
    /// trial it did not solve, with that point's residuals.
    #[test]
    fn a_fit_stopped_short_reports_the_best_point_it_solved() {
        let solved = RefCell::new(Vec::new());
        let remembering = |p: &[f64; 2], data: &Measured| {
            solved.borrow_mut().push(*p);
            decay(p, data)
        };
        // The start, its Jacobian's two runs, a first step: the next step is not run.
        let r = fit_decay(&remembering, Some(4));
        assert!(
            !r.converged && r.solves == 4,
            "{} after {}",
            r.termination,
            r.solves
        );
        let data = recording();
        let solved = solved.borrow();
        let own = [solved[0], solved[3]];
        let best = own
            .iter()
            .min_by(|a, b| squares(a, &data).total_cmp(&squares(b, &data)))
            .expect("two");
        assert_eq!(
            r.params.map(f64::to_bits),
            best.map(f64::to_bits),
            "the better of the start and the step, of {solved:?}"
        );
        let rms = (squares(best, &data) / data.t_s.len() as f64).sqrt();
        assert!(
            (r.rms[0].1 - rms).abs() <= 1e-12 * rms,
            "{} against {rms}",
            r.rms[0].1
        );
        assert!(
            r.fitted.iter().all(|f| f.ci95[0].is_nan()),
            "no Jacobian left to run"
        );
    }
}
