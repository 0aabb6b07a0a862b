//! The explorer's calibration: the Sensitivity view (a tornado chart of one figure's
//! sensitivities, recomputed in the background whenever a knob moves; a click on a bar opens
//! that knob), and fitting to a measured recording (drawn over the trace plots; Fit runs in the
//! background with progress and cancel, then sets the knobs and shows the intervals).

use super::job::{Job, Runs};
use eframe::egui::{self, Color32, RichText};
use egui_plot::{Bar, BarChart, GridMark, Legend, Plot, PlotTransform};
use hydrodrive_core::fit::{self, FitError, FitOptions, FitResult, Measured};
use hydrodrive_core::params::Params;
use hydrodrive_core::params::table::{Group, Origin, ROWS, row};
use hydrodrive_core::sensitivity::{self, Figure, Sensitivity, SensitivityError};
use hydrodrive_core::sim::SimError;
use hydrodrive_core::summary::Summary;
use std::collections::BTreeSet;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Where the knob a click asked for is kept (egui's temporary memory): the knobs panel opens its
/// group and marks it.
pub const FOCUS_ID: &str = "hydrodrive-knob-focus";
/// Whether the focused knob's group still has to be opened (consumed by the group).
pub const FOCUS_OPEN_ID: &str = "hydrodrive-knob-focus-open";

/// Asks the knobs panel to open and mark `key`'s knob.
pub fn focus_knob(ctx: &egui::Context, key: &'static str) {
    ctx.data_mut(|d| {
        d.insert_temp(egui::Id::unique(FOCUS_ID), key);
        d.insert_temp(egui::Id::unique(FOCUS_OPEN_ID), true);
    });
}

/// The Sensitivity view's state.
pub struct SensitivityPanel {
    figure: Figure,
    /// The parameters being computed, and the computation.
    job: Option<(Params, Job<Result<Sensitivity, SensitivityError>>)>,
    /// The last table and the parameters it is of.
    pub result: Option<(Params, Sensitivity)>,
    pub error: Option<String>,
    /// The bars as drawn, top to bottom: key and S.
    pub bars: Vec<(&'static str, f64)>,
    /// Where the chart drew last: plot coordinates to screen points.
    pub transform: Option<PlotTransform>,
}

impl Default for SensitivityPanel {
    fn default() -> Self {
        Self {
            figure: Figure::PeakP1,
            job: None,
            result: None,
            error: None,
            bars: Vec::new(),
            transform: None,
        }
    }
}

/// How many parameters the tornado shows.
const BARS: usize = 12;

impl SensitivityPanel {
    pub fn running(&self) -> bool {
        self.job.is_some()
    }

    /// Starts computing the table of `params` unless it is computed or computing; a
    /// computation of other parameters is cancelled.
    pub fn ensure(&mut self, params: &Params) {
        if self.result.as_ref().is_some_and(|(p, _)| p == params)
            || self.job.as_ref().is_some_and(|(p, _)| p == params)
        {
            return;
        }
        if let Some((_, old)) = self.job.take() {
            old.cancel.store(true, Ordering::Relaxed);
        }
        let p = params.clone();
        let job = Job::spawn(move |runs, done, cancel| sensitivity_work(runs, &p, done, cancel));
        self.job = Some((params.clone(), job));
    }

    fn poll(&mut self) {
        if self.job.as_ref().is_some_and(|(_, j)| j.finished())
            && let Some((p, job)) = self.job.take()
        {
            match job.join() {
                Ok(Ok(table)) => {
                    self.result = Some((p, table));
                    self.error = None;
                }
                Ok(Err(SensitivityError::Cancelled)) => {}
                Ok(Err(e)) => self.error = Some(e.to_string()),
                Err(_) => self.error = Some("the sensitivity computation failed".to_owned()),
            }
        }
    }

    /// The view; returns the key of a bar clicked.
    pub fn ui(&mut self, ui: &mut egui::Ui, params: &Params) -> Option<&'static str> {
        self.ensure(params);
        self.poll();
        ui.horizontal(|ui| self.figure_ui(ui, params));
        if let Some(e) = &self.error {
            ui.label(RichText::new(e).color(Color32::from_rgb(200, 40, 40)));
        }
        let Some((computed_for, table)) = &self.result else {
            ui.label("Computing the first table…");
            return None;
        };
        let stale = computed_for != params;
        let Some(fs) = table.of(self.figure) else {
            ui.label(format!(
                "{} is not asked of this run (no ripple).",
                self.figure.label()
            ));
            return None;
        };
        let Some(value) = fs.value else {
            ui.label(format!(
                "This run has no {}: nothing to rank.",
                self.figure.label()
            ));
            return None;
        };
        ui.label(format!(
            "S = (θ/F)·∂F/∂θ of {} = {value:.4} {} to each parameter, by central differences at ±{} % on runs at rel_tol {:e} ({} runs){}. A 1 % larger θ moves F by S %. Click a bar to open its knob.",
            self.figure.label(),
            self.figure.unit(),
            table.relative_step * 100.0,
            table.rel_tol,
            table.solves,
            if stale { "; shown for the previous knobs while it recomputes" } else { "" }
        ));
        self.bars = fs
            .entries
            .iter()
            .filter(|e| !e.per_unit)
            .filter_map(|e| e.value.filter(|v| *v != 0.0).map(|v| (e.key, v)))
            .take(BARS)
            .collect();
        let (transform, clicked) = tornado_ui(ui, &self.bars);
        self.transform = Some(transform);
        clicked
    }

    /// The figure's choice (those that apply to `params`), and the progress of a table being
    /// recomputed.
    fn figure_ui(&mut self, ui: &mut egui::Ui, params: &Params) {
        ui.label("figure");
        egui::ComboBox::from_id_salt("sensitivity-figure")
            .selected_text(self.figure.label())
            .show_ui(ui, |ui| {
                for f in Figure::ALL.into_iter().filter(|f| f.applies(params)) {
                    ui.selectable_value(&mut self.figure, f, f.label());
                }
            });
        if let Some((_, job)) = &self.job {
            let total = 1 + 2 * sensitivity::parameters(params).len();
            super::job::busy(ui);
            ui.label(format!(
                "recomputing: {} of {total} runs",
                job.done.load(Ordering::Relaxed)
            ));
            super::job::repaint_while_running(ui.ctx(), std::time::Duration::from_millis(100));
        }
    }
}

/// The tornado chart of `bars` (key and S, largest first: at the top), raising and lowering
/// bars in their colours, each labelled with its parameter's symbol and name. Returns where it
/// drew (plot coordinates to screen points) and the key of a bar clicked.
fn tornado_ui(
    ui: &mut egui::Ui,
    bars: &[(&'static str, f64)],
) -> (PlotTransform, Option<&'static str>) {
    let n = bars.len();
    let names: Vec<String> = bars
        .iter()
        .map(|(k, _)| {
            row(k).map_or_else(|| (*k).to_owned(), |r| format!("{} {}", r.symbol, r.name))
        })
        .collect();
    // Largest at the top: bar i sits at y = n − 1 − i.
    let bar = |i: usize, v: f64| Bar::new((n - 1 - i) as f64, v).width(0.7);
    let (pos, neg): (Vec<_>, Vec<_>) = bars.iter().enumerate().partition(|(_, (_, v))| *v > 0.0);
    let up = BarChart::new(
        "raises F",
        pos.iter().map(|(i, (_, v))| bar(*i, *v)).collect(),
    )
    .horizontal()
    .color(Color32::from_rgb(31, 119, 180));
    let down = BarChart::new(
        "lowers F",
        neg.iter().map(|(i, (_, v))| bar(*i, *v)).collect(),
    )
    .horizontal()
    .color(Color32::from_rgb(214, 39, 40));
    let label_of = move |mark: GridMark, _: &std::ops::RangeInclusive<f64>| {
        let k = mark.value.round();
        if (mark.value - k).abs() > 1e-6 || k < 0.0 || k as usize >= n {
            return String::new();
        }
        names[n - 1 - k as usize].clone()
    };
    let spacer = move |_input: egui_plot::GridInput| {
        (0..n)
            .map(|i| GridMark {
                value: i as f64,
                step_size: 1.0,
            })
            .collect::<Vec<_>>()
    };
    let shown = Plot::new("sensitivity-tornado")
        .legend(Legend::default().position(egui_plot::Corner::RightBottom))
        .x_axis_label("S (normalised sensitivity)")
        .y_axis_formatter(label_of)
        .y_grid_spacer(spacer)
        .y_axis_min_width(190.0)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .include_x(0.0)
        .show(ui, |pu| {
            pu.bar_chart(up);
            pu.bar_chart(down);
        });
    let mut clicked = None;
    if shown.response.clicked()
        && let Some(pos) = shown.response.interact_pointer_pos()
    {
        let y = shown.transform.value_from_position(pos).y.round();
        if y >= 0.0 && (y as usize) < n {
            clicked = Some(bars[n - 1 - y as usize].0);
        }
    }
    (shown.transform, clicked)
}

/// The sensitivity table of `p` as a job's work (`job.rs`), each run through `runs`; a run not
/// made in this pass (a browser's slice is spent) stops the pass.
fn sensitivity_work(
    runs: &Runs<Result<Summary, SimError>>,
    p: &Params,
    done: &AtomicUsize,
    cancel: &AtomicBool,
) -> Result<Sensitivity, SensitivityError> {
    // Runs counted as they are answered (from memory or made), not refused ones.
    let summary = |q: Params| -> Result<Summary, SensitivityError> {
        let key = format!("{q:?}");
        match runs.get(|| key, || Summary::run(q)) {
            Some(outcome) => {
                done.fetch_add(1, Ordering::Relaxed);
                Ok(outcome?)
            }
            None => Err(SensitivityError::Cancelled),
        }
    };
    sensitivity::compute_rows_with(p, &sensitivity::parameters(p), &summary, &|_, _| {}, cancel)
}

/// How many of a recording's instants a step of a fit's run solves (of 751 in the shipped
/// recording: a fraction of a millisecond in a browser).
const MODEL_STEP_INSTANTS: usize = 16;

/// The fit of `opts.free` of `base` to `data` as a job's work (`job.rs`), each run through
/// `runs`; a run not made in this pass reads as a failed solve, which ends the pass (its
/// outcome is not used).
fn fit_work(
    runs: &Runs<Option<Vec<Vec<f64>>>>,
    base: &Params,
    data: &Measured,
    opts: &FitOptions,
    done: &AtomicUsize,
    cancel: &AtomicBool,
) -> Result<FitResult, FitError> {
    // A run of the model is made a few instants at a time, so that in a browser one run need
    // not hold a frame; runs counted as they are answered (from memory or made).
    let model = |p: &Params, d: &Measured| {
        let answer = runs.get_in_steps(
            || format!("{p:?}"),
            || fit::ModelRun::new(p, d).ok_or(None),
            |run| run.step(d, MODEL_STEP_INSTANTS),
        )?;
        done.fetch_add(1, Ordering::Relaxed);
        answer
    };
    fit::fit_with(base, data, opts, &model, &|_| {}, cancel)
}

/// Fitting to a measured recording.
#[derive(Default)]
pub struct FitPanel {
    /// The recording and where it came from.
    pub measured: Option<(String, Measured)>,
    /// Whether the Fit window is open.
    pub open: bool,
    free: BTreeSet<&'static str>,
    job: Option<Job<Result<FitResult, FitError>>>,
    pub result: Option<FitResult>,
    pub error: Option<String>,
}

impl FitPanel {
    /// Reads a recording (CSV with `t_s` and output columns).
    pub fn load(&mut self, path: &str) -> Result<(), String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{path}: cannot read the file: {e}"))?;
        self.load_text(path, &text)
    }

    /// What a test of the web page reads of the fit (`probe.rs`).
    pub fn probe(&self) {
        use super::probe;
        probe::text("fit.measured", || {
            self.measured.as_ref().map_or_else(String::new, |(n, m)| {
                format!("{n} ({} samples)", m.t_s.len())
            })
        });
        probe::number("fit.running", f64::from(u8::from(self.running())));
        if let Some(job) = &self.job {
            probe::number("fit.runs", job.done.load(Ordering::Relaxed) as f64);
        }
        if let Some(r) = &self.result {
            probe::number("fit.converged", f64::from(u8::from(r.converged)));
            probe::number("fit.solves", r.solves as f64);
            for f in &r.fitted {
                probe::number(&format!("fit.value:{}", f.key), f.value);
            }
        }
        if let Some(e) = &self.error {
            probe::text("fit.error", || e.clone());
        }
    }

    /// Reads a recording from its text, `name` naming it (a file the browser read).
    pub fn load_text(&mut self, name: &str, text: &str) -> Result<(), String> {
        let m = Measured::parse(text, name).map_err(|e| e.to_string())?;
        self.measured = Some((name.to_owned(), m));
        self.result = None;
        self.error = None;
        Ok(())
    }

    pub fn running(&self) -> bool {
        self.job.is_some()
    }

    /// The keys ticked to fit.
    pub fn free(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.free.iter().copied()
    }

    /// Marks `key` as free (or not).
    pub fn set_free(&mut self, key: &'static str, free: bool) {
        if free {
            self.free.insert(key);
        } else {
            self.free.remove(key);
        }
    }

    /// Starts a fit of the free keys from `base`.
    pub fn start(&mut self, base: &Params) {
        let Some((_, data)) = &self.measured else {
            return;
        };
        let data = data.clone();
        let base = base.clone();
        let opts = FitOptions {
            free: self.free.iter().map(|k| (*k).to_owned()).collect(),
            sigma: Vec::new(),
            ..FitOptions::default()
        };
        self.error = None;
        self.job = Some(Job::spawn(move |runs, done, cancel| {
            fit_work(runs, &base, &data, &opts, done, cancel)
        }));
    }

    pub fn cancel(&mut self) {
        if let Some(job) = &self.job {
            job.cancel.store(true, Ordering::Relaxed);
        }
    }

    /// Collects a finished fit: the fitted parameters, to set the knobs to.
    fn poll(&mut self, base: &Params) -> Option<Params> {
        if !self.job.as_ref().is_some_and(Job::finished) {
            return None;
        }
        let job = self.job.take()?;
        match job.join() {
            Ok(Ok(r)) => {
                let mut p = r.params.clone();
                p.run.rel_tol = base.run.rel_tol;
                if !r.converged {
                    self.error = Some(format!(
                        "the fit did not converge ({}); the knobs are set to its best point",
                        r.termination
                    ));
                }
                self.result = Some(r);
                Some(p)
            }
            Ok(Err(e)) => {
                self.error = Some(e.to_string());
                None
            }
            Err(_) => {
                self.error = Some("the fit failed".to_owned());
                None
            }
        }
    }

    /// The Fit window; returns the fitted parameters when a fit has just finished.
    pub fn window_ui(&mut self, ctx: &egui::Context, params: &Params) -> Option<Params> {
        let fitted = self.poll(params);
        if self.job.is_some() {
            // The fit goes on with its window closed.
            super::job::repaint_while_running(ctx, std::time::Duration::from_millis(100));
        }
        if !self.open {
            return fitted;
        }
        let mut open = self.open;
        let title = match &self.measured {
            Some((path, m)) => {
                let name = std::path::Path::new(path)
                    .file_name()
                    .map_or_else(|| path.clone(), |n| n.to_string_lossy().into_owned());
                format!("Fit to {name} ({} samples)", m.t_s.len())
            }
            None => "Fit".to_owned(),
        };
        egui::Window::new(title)
            .id(egui::Id::unique("fit-window"))
            .default_pos(egui::pos2(860.0, 420.0))
            .open(&mut open)
            .default_width(420.0)
            .show(ctx, |ui| {
                ui.label("Free parameters (the others keep the knobs' values):");
                egui::ScrollArea::vertical()
                    .max_height(220.0)
                    .show(ui, |ui| {
                        // The unknowns a bench drive usually has first: the fluid's, then the valve's.
                        for group in [
                            Group::Fluid,
                            Group::Valve,
                            Group::Circuit,
                            Group::Motor,
                            Group::Load,
                            Group::Feed,
                        ] {
                            let rows: Vec<_> = ROWS
                                .iter()
                                .filter(|r| r.group == group && r.origin != Origin::Setting)
                                .collect();
                            egui::CollapsingHeader::new(group.title())
                                .id_salt(("fit-group", group.title()))
                                .default_open(group == Group::Fluid)
                                .show(ui, |ui| {
                                    for r in rows {
                                        let mut on = self.free.contains(r.key);
                                        let tick = ui
                                            .checkbox(&mut on, format!("{} {}", r.symbol, r.name))
                                            .on_hover_text(r.key);
                                        super::probe::widget(
                                            ui.ctx(),
                                            || format!("free:{}", r.key),
                                            tick.rect,
                                        );
                                        if tick.changed() {
                                            self.set_free(r.key, on);
                                        }
                                    }
                                });
                        }
                    });
                ui.horizontal(|ui| {
                    let can = !self.free.is_empty() && self.measured.is_some() && !self.running();
                    let fit = ui.add_enabled(can, egui::Button::new("Fit"));
                    super::probe::widget(ui.ctx(), || "button:Fit".to_owned(), fit.rect);
                    if fit.clicked() {
                        self.start(params);
                    }
                    if let Some(job) = &self.job {
                        super::job::busy(ui);
                        ui.label(format!("{} runs", job.done.load(Ordering::Relaxed)));
                        if ui.button("Cancel").clicked() {
                            job.cancel.store(true, Ordering::Relaxed);
                        }
                        super::job::repaint_while_running(
                            ctx,
                            std::time::Duration::from_millis(100),
                        );
                    }
                });
                if let Some(e) = &self.error {
                    ui.label(RichText::new(e).color(Color32::from_rgb(200, 40, 40)));
                }
                if let Some(r) = &self.result {
                    result_ui(ui, r);
                }
            });
        self.open = open;
        fitted
    }
}

fn result_ui(ui: &mut egui::Ui, r: &FitResult) {
    ui.separator();
    ui.label(
        RichText::new(format!(
            "{} after {} runs",
            if r.converged {
                "Converged"
            } else {
                "Did not converge"
            },
            r.solves
        ))
        .strong(),
    );
    egui::Grid::new("fit-result").num_columns(3).show(ui, |ui| {
        for f in &r.fitted {
            let label =
                row(f.key).map_or_else(|| f.key.to_owned(), |x| format!("{} {}", x.symbol, x.name));
            let unit = if f.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", f.unit)
            };
            ui.label(label);
            ui.label(RichText::new(format!("{:.4}{unit}", f.value)).strong());
            ui.label(format!(
                "95 % [{:.4}, {:.4}]  (from {:.4})",
                f.ci95[0], f.ci95[1], f.start
            ));
            ui.end_row();
        }
    });
    for (a, b, c) in &r.confounded {
        ui.label(
            RichText::new(format!(
                "{} and {} cannot be told apart by this recording (r = {c:.3})",
                r.fitted[*a].key, r.fitted[*b].key
            ))
            .color(Color32::from_rgb(190, 120, 0)),
        );
    }
    let unit = |c: &str| hydrodrive_core::signals::Signal::by_column(c).map_or("", |s| s.unit());
    let rms: Vec<String> = r
        .rms
        .iter()
        .map(|(c, v)| format!("{c} {v:.3} {}", unit(c)))
        .collect();
    ui.label(format!("residual RMS: {}", rms.join(", ")));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::job::pass;
    use hydrodrive_core::params::PresetSource;
    use hydrodrive_core::signals::Signal;
    use std::time::Duration;

    /// Makes `work` in passes with no time for new runs (a zero slice: one new run, or one
    /// step of a run made in steps, per pass): its result, the passes and the runs made.
    fn in_passes<T, V: Clone>(
        work: impl Fn(&Runs<V>, &AtomicUsize, &AtomicBool) -> T,
    ) -> (T, usize, usize) {
        let (runs, done, cancel) = (Runs::sliced(), AtomicUsize::new(0), AtomicBool::new(false));
        for passes in 1..=100_000 {
            crate::app::job::start_slice(Duration::ZERO);
            let out = pass(&work, &runs, &done, &cancel);
            assert!(runs.remembered() <= passes, "at most one new run per pass");
            if let Some(out) = out {
                return (out, passes, runs.remembered());
            }
        }
        panic!("no result in 100000 passes");
    }

    #[test]
    fn a_fit_in_passes_is_the_fit_in_one_go() {
        let source = PresetSource::find("paper-160-ideal").expect("shipped");
        let base = source.resolve(&[]).expect("valid");
        let truth = source
            .resolve(&[("fluid.air_content_pct".to_owned(), "1.5".to_owned())])
            .expect("valid");
        let mut data = Measured {
            t_s: (0..=300).map(|i| f64::from(i) * 5e-3).collect(),
            columns: vec![(Signal::P1, Vec::new()), (Signal::N2, Vec::new())],
        };
        let values = fit::model_at(&truth, &data).expect("solves");
        for ((_, col), v) in data.columns.iter_mut().zip(values) {
            *col = v;
        }
        let opts = FitOptions {
            free: vec!["fluid.air_content_pct".to_owned()],
            ..FitOptions::default()
        };
        let one_go = fit::fit(&base, &data, &opts, &|_| {}, &AtomicBool::new(false)).expect("fits");
        assert!(
            (one_go.fitted[0].value - 1.5).abs() < 1e-3,
            "the fit recovers the air: {:?}",
            one_go.fitted[0]
        );
        let (sliced, passes, runs) =
            in_passes(|runs, done, cancel| fit_work(runs, &base, &data, &opts, done, cancel));
        let sliced = sliced.expect("fits in passes");
        assert_eq!(
            sliced.fitted, one_go.fitted,
            "the same values and intervals, bit for bit"
        );
        assert_eq!(sliced.solves, one_go.solves);
        // Each run of 301 instants made in steps of MODEL_STEP_INSTANTS, a step a pass.
        let steps = 301_usize.div_ceil(MODEL_STEP_INSTANTS);
        assert!(passes >= runs * steps, "{passes} passes for {runs} runs");
    }

    #[test]
    fn a_sensitivity_table_in_passes_is_the_table_in_one_go() {
        let p = Params::shipped("paper-160-ideal")
            .and_then(Result::ok)
            .expect("shipped");
        let one_go = sensitivity::compute(&p, &|_, _| {}, &AtomicBool::new(false)).expect("table");
        let (sliced, passes, runs) =
            in_passes(|runs, done, cancel| sensitivity_work(runs, &p, done, cancel));
        assert_eq!(sliced.expect("table in passes"), one_go);
        assert_eq!(passes, runs, "a run a pass");
    }
}
