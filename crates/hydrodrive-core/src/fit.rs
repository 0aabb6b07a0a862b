//! Fitting the model to a measured drive: weighted least squares over the recording's time grid,
//! within each free parameter's physical range, by Levenberg–Marquardt (the
//! `levenberg-marquardt` crate), started from the preset's values.
//!
//! Each column of the recording is weighted by its noise level σ, given or estimated from the
//! data (the spread of its second differences: for white noise of σ, x[i+1] − 2x[i] + x[i−1]
//! has the spread √6·σ; the median absolute value is used, so the signal's own curvature hardly
//! counts). The residual of a sample is (model − measured)/σ. The model is solved at a tight
//! tolerance ([`FIT_REL_TOL`]) without a trace, and read at the recording's instants from the
//! solver's own steps. The 95 % interval of each value comes from the Jacobian at the optimum:
//! cov = (JᵀJ)⁻¹, scaled by the reduced χ² when the σ were estimated.

use crate::model::Outputs;
use crate::params::table::{Row, row};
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

/// A recording: its time column and the columns the model has, in the model's units.
#[derive(Clone, Debug, PartialEq)]
pub struct Measured {
    /// Sample times [s], strictly increasing from t ≥ 0 s.
    pub t_s: Vec<f64>,
    /// Each recorded signal with its values at `t_s`, in the signal's unit ([`Signal::unit`]).
    pub columns: Vec<(Signal, Vec<f64>)>,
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
    /// The first time lies before the drive's cold start at t = 0 s.
    #[error("{source_name}: t_s starts at {t} s; the drive starts cold at t = 0 s")]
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
    /// Reads a CSV with a header: `t_s` and any of the model's output columns
    /// ([`Signal::column_name`]); a `stage` column, as `hydrodrive run --csv` writes, is read
    /// past.
    pub fn parse(text: &str, source_name: &str) -> Result<Self, DataError> {
        let src = || source_name.to_owned();
        let known = || Signal::ALL.map(Signal::column_name).join(", ");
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
        let mut picked: Vec<(usize, Signal)> = Vec::new();
        for (i, name) in header.iter().enumerate() {
            if i == time || name == "stage" {
                continue;
            } else if let Some(s) = Signal::by_column(name) {
                picked.push((i, s));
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
        let mut columns: Vec<(Signal, Vec<f64>)> =
            picked.iter().map(|(_, s)| (*s, Vec::new())).collect();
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
            for ((i, s), (_, col)) in picked.iter().zip(columns.iter_mut()) {
                col.push(number(*i, s.column_name())?);
            }
        }
        Ok(Self { t_s, columns })
    }

    /// The noise level of a column, estimated from its second differences (see the module).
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
}

/// One fitted value.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Fitted {
    /// The free parameter's dotted key.
    pub key: &'static str,
    /// Its unit symbol (empty for a pure number).
    pub unit: &'static str,
    /// The preset's value the fit started from, in that unit.
    pub start: f64,
    /// The fitted value, in that unit.
    pub value: f64,
    /// The 95 % confidence interval.
    pub ci95: [f64; 2],
}

/// A column's weight and how it came about.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Weight {
    /// The recording's column (`p1_mpa`, …).
    pub column: &'static str,
    /// The noise level σ the column's residuals are divided by, in the column's unit.
    pub sigma: f64,
    /// Whether σ was estimated from the data rather than given.
    pub estimated: bool,
}

/// What a fit found.
#[derive(Clone, Debug, PartialEq)]
pub struct FitResult {
    /// The preset with the fitted values.
    pub params: Params,
    /// Each free parameter's start, fitted value and interval, in the order asked.
    pub fitted: Vec<Fitted>,
    /// The correlation of the free parameters (row and column in `fitted`'s order).
    pub correlation: Vec<Vec<f64>>,
    /// Pairs `(i, j)` that cannot be told apart: |r| > [`CORRELATION_LIMIT`].
    pub confounded: Vec<(usize, usize, f64)>,
    /// The RMS of (model − measured) per column, in the column's unit.
    pub rms: Vec<(&'static str, f64)>,
    /// Each column's weight, in the recording's order.
    pub weights: Vec<Weight>,
    /// Runs of the model the fit made.
    pub solves: usize,
    /// Whether the optimiser reported success and the residuals at its optimum could be computed.
    pub converged: bool,
    /// Why the optimiser stopped, in its words.
    pub termination: String,
}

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
    /// A free parameter is not a numeric key of the table, or is named twice, or none is named.
    #[error("free parameter '{key}': {why}")]
    Free {
        /// The key as named (empty when none is).
        key: String,
        /// What is wrong with it.
        why: String,
    },
    /// A given noise level names no column of the recording, or is not positive.
    #[error("--sigma '{text}': {why}")]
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

/// The least-squares problem: parameters scaled to their start values.
struct Problem<'a> {
    base: Params,
    rows: Vec<&'static Row>,
    /// θ = scale·x, with x = 1 at the start.
    scale: Vec<f64>,
    data: &'a Measured,
    sigma: Vec<f64>,
    x: DVector<f64>,
    solves: &'a Cell<usize>,
    max_solves: usize,
    progress: &'a dyn Fn(usize),
    cancel: &'a AtomicBool,
    model: &'a ModelFn<'a>,
    cache: RefCell<Option<(DVector<f64>, DVector<f64>)>>,
}

impl Problem<'_> {
    /// The parameters at scaled point `x`, each kept inside its range.
    fn params_at(&self, x: &DVector<f64>) -> Params {
        let mut p = self.base.clone();
        for ((row, s), xi) in self.rows.iter().zip(&self.scale).zip(x.iter()) {
            let r = row.range;
            let margin = 1e-9 * (r.max - r.min).abs().max(1e-300);
            let lo = if r.min_open { r.min + margin } else { r.min };
            let hi = if r.max_open { r.max - margin } else { r.max };
            row.set(&mut p, (s * xi).clamp(lo, hi));
        }
        p
    }

    fn residuals_at(&self, x: &DVector<f64>) -> Option<DVector<f64>> {
        if self.cancel.load(Ordering::Relaxed) || self.solves.get() >= self.max_solves {
            return None;
        }
        if let Some((cx, r)) = self.cache.borrow().as_ref()
            && cx == x
        {
            return Some(r.clone());
        }
        let model = (self.model)(&self.params_at(x), self.data);
        self.solves.set(self.solves.get() + 1);
        (self.progress)(self.solves.get());
        let model = model?;
        let n = self.data.t_s.len();
        let mut r = DVector::zeros(n * self.data.columns.len());
        for (c, ((_, measured), computed)) in self.data.columns.iter().zip(&model).enumerate() {
            for i in 0..n {
                r[c * n + i] = (computed[i] - measured[i]) / self.sigma[c];
            }
        }
        *self.cache.borrow_mut() = Some((x.clone(), r.clone()));
        Some(r)
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.x.copy_from(x);
    }

    fn params(&self) -> DVector<f64> {
        self.x.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        self.residuals_at(&self.x)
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

/// How a fit solves the model at a point: [`model_at`], or a stand-in that answers from its
/// memory of earlier runs (what lets a caller spread one fit over several calls, each redoing
/// the cheap steps and solving only the points not yet solved: the web page's fit, sliced
/// across frames). It must give the same answer for the same point every time.
pub type ModelFn<'a> = dyn Fn(&Params, &Measured) -> Option<Vec<Vec<f64>>> + 'a;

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
    let mut rows: Vec<&'static Row> = Vec::new();
    for key in &opts.free {
        let r = row(key).ok_or_else(|| FitError::Free {
            key: key.clone(),
            why: "not a numeric key of the parameter table".to_owned(),
        })?;
        if rows.iter().any(|x| x.key == r.key) {
            return Err(FitError::Free {
                key: key.clone(),
                why: "named twice".to_owned(),
            });
        }
        rows.push(r);
    }
    if rows.is_empty() {
        return Err(FitError::Free {
            key: String::new(),
            why: "name at least one key to fit".to_owned(),
        });
    }
    if data.t_s.len() * data.columns.len() <= rows.len() {
        return Err(DataError::TooFewRows {
            source_name: "the recording".to_owned(),
            rows: data.t_s.len(),
            free: rows.len(),
        }
        .into());
    }
    let mut weights = Vec::new();
    for (s, values) in &data.columns {
        let given = opts.sigma.iter().find(|(c, _)| c == s.column_name());
        weights.push(match given {
            Some((_, v)) => Weight {
                column: s.column_name(),
                sigma: *v,
                estimated: false,
            },
            None => Weight {
                column: s.column_name(),
                sigma: Measured::estimated_sigma(values),
                estimated: true,
            },
        });
    }
    for (c, v) in &opts.sigma {
        if !data.columns.iter().any(|(s, _)| s.column_name() == c) {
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
    let mut tight = base.clone();
    tight.run.rel_tol = base.run.rel_tol.min(FIT_REL_TOL);
    tight.validate("the fit's start")?;
    let scale: Vec<f64> = rows
        .iter()
        .map(|r| {
            let v = r.value(&tight);
            if v != 0.0 {
                v
            } else {
                r.knob().map_or(1.0, |k| (k.max - k.min) * 0.1)
            }
        })
        .collect();
    let start: Vec<f64> = rows.iter().map(|r| r.value(&tight)).collect();
    let x0 = DVector::from_iterator(rows.len(), start.iter().zip(&scale).map(|(v, s)| v / s));
    let solves = Cell::new(0usize);
    let problem = Problem {
        base: tight.clone(),
        rows: rows.clone(),
        scale: scale.clone(),
        data,
        sigma: weights.iter().map(|w| w.sigma).collect(),
        x: x0.clone(),
        solves: &solves,
        max_solves: opts.max_solves.unwrap_or(MAX_SOLVES),
        progress,
        cancel,
        model,
        cache: RefCell::new(None),
    };
    if problem.residuals_at(&x0).is_none() {
        if cancel.load(Ordering::Relaxed) {
            return Err(FitError::Cancelled {
                solves: solves.get(),
            });
        }
        return Err(FitError::Start(format!(
            "preset '{}' does not solve",
            base.name
        )));
    }
    let (problem, report) = LevenbergMarquardt::new()
        .with_patience(40)
        .minimize(problem);
    if cancel.load(Ordering::Relaxed) {
        return Err(FitError::Cancelled {
            solves: solves.get(),
        });
    }
    let x = problem.x.clone();
    let params = problem.params_at(&x);
    let n_rows = data.t_s.len() * data.columns.len();
    let residuals = problem.residuals_at(&x);
    let jacobian = problem.jacobian();
    let (fitted, correlation, confounded) = match (&residuals, &jacobian) {
        (Some(r), Some(j)) => {
            let chi2 = r.norm_squared();
            let dof = (n_rows - rows.len()).max(1) as f64;
            let scaled = weights.iter().any(|w| w.estimated);
            let factor = if scaled { chi2 / dof } else { 1.0 };
            let jtj = j.transpose() * j;
            let cov = jtj
                .try_inverse()
                .unwrap_or_else(|| DMatrix::from_element(rows.len(), rows.len(), f64::NAN))
                * factor;
            let fitted: Vec<Fitted> = rows
                .iter()
                .enumerate()
                .map(|(k, r)| {
                    let value = r.value(&params);
                    let half = 1.96 * cov[(k, k)].abs().sqrt() * scale[k].abs();
                    Fitted {
                        key: r.key,
                        unit: r.unit.symbol,
                        start: start[k],
                        value,
                        ci95: [value - half, value + half],
                    }
                })
                .collect();
            let corr: Vec<Vec<f64>> = (0..rows.len())
                .map(|a| {
                    (0..rows.len())
                        .map(|b| cov[(a, b)] / (cov[(a, a)] * cov[(b, b)]).sqrt())
                        .collect()
                })
                .collect();
            let confounded: Vec<(usize, usize, f64)> = corr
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
            (fitted, corr, confounded)
        }
        _ => (
            rows.iter()
                .enumerate()
                .map(|(k, r)| Fitted {
                    key: r.key,
                    unit: r.unit.symbol,
                    start: start[k],
                    value: r.value(&params),
                    ci95: [f64::NAN, f64::NAN],
                })
                .collect(),
            Vec::new(),
            Vec::new(),
        ),
    };
    // The residuals at the optimum are (model − measured)/σ: the RMS per column is read from
    // them; only a fit stopped by its run limit (no residuals left to compute) solves once more.
    let n = data.t_s.len();
    let rms = match &residuals {
        Some(r) => data
            .columns
            .iter()
            .zip(&weights)
            .enumerate()
            .map(|(c, ((s, _), w))| {
                let sum: f64 = r.rows(c * n, n).iter().map(|x| (x * w.sigma).powi(2)).sum();
                (s.column_name(), (sum / n as f64).sqrt())
            })
            .collect(),
        None => {
            let model = model_at(&params, data);
            data.columns
                .iter()
                .enumerate()
                .map(|(c, (s, measured))| {
                    let value = model.as_ref().map_or(f64::NAN, |m| {
                        let sum: f64 = m[c]
                            .iter()
                            .zip(measured)
                            .map(|(a, b)| (a - b) * (a - b))
                            .sum();
                        (sum / n as f64).sqrt()
                    });
                    (s.column_name(), value)
                })
                .collect()
        }
    };
    let converged = report.termination.was_successful() && residuals.is_some();
    Ok(FitResult {
        params,
        fitted,
        correlation,
        confounded,
        rms,
        weights,
        solves: solves.get(),
        converged,
        termination: format!("{:?}", report.termination),
    })
}
