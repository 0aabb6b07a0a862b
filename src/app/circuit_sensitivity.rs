//! A circuit's Sensitivity view: S = (θ/F)·∂F/∂θ of every key figure of the circuit
//! (`circuit::figures`: each node's peak and its time, every column's end value, every
//! element's energy) to every parameter of its elements, nodes and fluid
//! (`sensitivity::compute_circuit_with`, the drive's central differences on tight runs), made
//! as a job when asked (`job.rs`: on the desktop a thread whose runs go on the jobs' pool, in a
//! browser passes between frames, each run made a few of the solver's steps at a time).
//!
//! The table holds every figure from the same runs (the base run and two per parameter), so
//! picking the figure to rank by, or the figures shown beside it, makes no new run: a row per
//! parameter with its value and unit, a column of S per figure shown, ranked by |S| of the
//! figure picked.

use super::job::{Job, JobFailed, Runs};
use eframe::egui::{self, Color32, RichText};
use hydrodrive_core::circuit::figures::CircuitFigure;
use hydrodrive_core::circuit::sim::{CircuitError, CircuitSimulation, CircuitSummary};
use hydrodrive_core::circuit::{Circuit, CircuitPreset};
use hydrodrive_core::sensitivity::{
    CircuitSensitivity, Entry, SensitivityError, circuit_parameters, compute_circuit_with,
};
use std::fmt::Write as _;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// How many of the solver's steps a table's run takes at a time: in a browser the pass may stop
/// between two such steps (a fraction of a millisecond each), so that one run does not hold the
/// page; on the desktop the steps follow one another, the run the same to the bit.
const RUN_STEPS: usize = 16;

/// A run's outcome, as a job remembers it (the summary boxed: an outcome is moved about).
type Outcome = Result<Box<CircuitSummary>, CircuitError>;

/// The view's table, the one being made and what of it is shown.
#[derive(Default)]
pub struct CircuitSensitivityPanel {
    making: super::job::Tracked<Result<CircuitSensitivity, SensitivityError>>,
    /// The last table made, and the knobs' values it was made at.
    pub table: Option<(CircuitSensitivity, CircuitPreset)>,
    /// The figure the parameters are ranked by, by its key (`peak_pa_mpa`); empty: the first
    /// node's peak.
    pub rank_by: String,
    /// The figures shown beside it, by key; `None`: each node's peak.
    pub columns: Option<Vec<String>>,
    /// The figures shown unless others are picked: each node's peak (`CircuitFigure::defaults`).
    defaults: Vec<String>,
    pub error: Option<String>,
}

impl Drop for CircuitSensitivityPanel {
    fn drop(&mut self) {
        // A table of a circuit no longer open is not waited for.
        if let Some((job, _)) = &self.making {
            job.cancel.store(true, Ordering::Relaxed);
        }
    }
}

impl CircuitSensitivityPanel {
    /// Whether a table is being made.
    pub fn running(&self) -> bool {
        self.making.is_some()
    }

    /// Starts the table of every figure of `base` (the knobs' values) as a job.
    pub fn start(&mut self, base: &CircuitPreset) {
        self.error = None;
        let figures = match Circuit::build(base, "the knobs' values") {
            Ok(c) => {
                self.defaults = CircuitFigure::defaults(&c)
                    .iter()
                    .map(|f| f.key().to_owned())
                    .collect();
                CircuitFigure::all(&c)
            }
            Err(e) => {
                self.error = Some(e.to_string());
                return;
            }
        };
        let keys = circuit_parameters(base);
        let total = 1 + 2 * keys.len();
        let preset = base.clone();
        let job = Job::spawn(move |runs, done, cancel| {
            sensitivity_work(runs, &preset, &keys, figures.clone(), done, cancel)
        });
        self.making = Some((job, total));
        self.table = None;
    }

    /// Collects a finished table; the progress `(done, total)` of one being made.
    fn poll(&mut self, base: &CircuitPreset) -> Option<(usize, usize)> {
        match super::job::poll(&mut self.making)? {
            Err(progress) => return Some(progress),
            Ok(Ok(Ok(t))) => self.table = Some((t, base.clone())),
            Ok(Ok(Err(SensitivityError::Cancelled))) => {
                self.error = Some("cancelled: no table".to_owned());
            }
            Ok(Ok(Err(e))) => self.error = Some(e.to_string()),
            Ok(Err(JobFailed)) => self.error = Some("the table's work stopped".to_owned()),
        }
        None
    }

    /// The ranked figure and the figures shown as columns, the ranked one first (indices into
    /// `table`'s figures).
    fn shown(&self, table: &CircuitSensitivity) -> (usize, Vec<usize>) {
        let index = |key: &str| table.figures.iter().position(|f| f.figure.key() == key);
        let peaks: Vec<usize> = self.defaults.iter().filter_map(|k| index(k)).collect();
        let ranked = index(&self.rank_by)
            .or_else(|| peaks.first().copied())
            .unwrap_or(0);
        let mut cols = vec![ranked];
        match &self.columns {
            Some(keys) => cols.extend(keys.iter().filter_map(|k| index(k))),
            None => cols.extend(peaks),
        }
        let mut seen = std::collections::BTreeSet::new();
        cols.retain(|i| seen.insert(*i));
        (ranked, cols)
    }

    /// What a test of the web page reads of the table (`probe.rs`): its state, the parameter
    /// ranked first and its S on each figure shown.
    pub fn probe(&self) {
        use super::probe;
        probe::number(
            "circuit.sensitivity.running",
            f64::from(u8::from(self.running())),
        );
        if let Some((job, _)) = &self.making {
            probe::number(
                "circuit.sensitivity.runs",
                job.done.load(Ordering::Relaxed) as f64,
            );
        }
        if let Some(e) = &self.error {
            probe::text("circuit.sensitivity.error", || e.clone());
        }
        let Some((table, _)) = &self.table else {
            return;
        };
        probe::number("circuit.sensitivity.figures", table.figures.len() as f64);
        probe::number("circuit.sensitivity.solves", table.solves as f64);
        let (ranked, cols) = self.shown(table);
        let Some(r) = table.figures.get(ranked) else {
            return;
        };
        probe::text("circuit.sensitivity.ranked_by", || {
            r.figure.key().to_owned()
        });
        probe::number("circuit.sensitivity.rows", r.entries.len() as f64);
        let Some(top) = r.entries.first() else {
            return;
        };
        probe::text("circuit.sensitivity.top_key", || top.key.clone());
        for c in cols {
            let f = &table.figures[c];
            if let Some(v) = entry(&f.entries, &top.key).and_then(|e| e.value) {
                probe::number(&format!("circuit.sensitivity.s:{}", f.figure.key()), v);
            }
        }
    }

    /// The view: the button, the progress, the figures to rank by and show, the ranked table.
    pub fn ui(&mut self, ui: &mut egui::Ui, base: &CircuitPreset) {
        let progress = self.poll(base);
        ui.horizontal_wrapped(|ui| {
            let make = ui
                .add_enabled(progress.is_none(), egui::Button::new("Make the table"))
                .on_hover_text("S = (θ/F)·∂F/∂θ of every key figure of the circuit to every parameter of its elements, nodes and fluid: central differences on runs at rtol 1e-8, two per parameter, in the background");
            super::probe::widget(ui.ctx(), || "button:Make the table".to_owned(), make.rect);
            if make.clicked() {
                self.start(base);
            }
            if let Some((done, total)) = progress {
                super::job::busy(ui);
                ui.label(format!("{done} of {total} runs"));
                if ui.button("Cancel").clicked()
                    && let Some((job, _)) = &self.making
                {
                    job.cancel.store(true, Ordering::Relaxed);
                }
                super::job::repaint_while_running(ui.ctx(), std::time::Duration::from_millis(100));
            }
            if let Some((_, made)) = &self.table
                && made != base
            {
                ui.label(RichText::new("made at other values than the knobs' now").weak());
            }
        });
        if let Some(e) = &self.error {
            ui.label(RichText::new(e).color(Color32::from_rgb(200, 40, 40)));
        }
        let Some((table, made)) = &self.table else {
            if progress.is_none() {
                ui.label(
                    RichText::new("No table yet: Make the table (every figure of the circuit at once, then pick which to rank by).").weak(),
                );
            }
            return;
        };
        if table.figures.is_empty() {
            return;
        }
        let (ranked, cols) = self.shown(table);
        let mut rank_by = table.figures[ranked].figure.key().to_owned();
        let mut ticked: Vec<String> = cols
            .iter()
            .map(|&c| table.figures[c].figure.key().to_owned())
            .collect();
        ui.horizontal_wrapped(|ui| {
            let label = ui.label("rank by");
            egui::ComboBox::from_id_salt("circuit-sensitivity-figure")
                .selected_text(table.figures[ranked].figure.label())
                .height(400.0)
                .show_ui(ui, |ui| {
                    for f in &table.figures {
                        ui.selectable_value(&mut rank_by, f.figure.key().to_owned(), f.figure.label())
                            .on_hover_text(f.figure.key());
                    }
                })
                .response
                .labelled_by(label.id)
                .on_hover_text("The figure whose |S| orders the rows; its column comes first");
            // Open while figures are ticked, one after another; closed by a click outside it.
            let config = egui::containers::menu::MenuConfig::new()
                .close_behavior(egui::PopupCloseBehavior::CloseOnClickOutside);
            egui::containers::menu::MenuButton::new(format!("figures shown ({})", cols.len()))
                .config(config)
                .ui(ui, |ui| {
                egui::ScrollArea::vertical().max_height(400.0).show(ui, |ui| {
                    for f in &table.figures {
                        let key = f.figure.key();
                        let mut on = ticked.iter().any(|k| k == key);
                        let tick = ui
                            .add_enabled(key != rank_by, egui::Checkbox::new(&mut on, f.figure.label()))
                            .on_hover_text(key);
                        if tick.changed() {
                            if on {
                                ticked.push(key.to_owned());
                            } else {
                                ticked.retain(|k| k != key);
                            }
                        }
                    }
                });
            })
            .0
            .on_hover_text("The figures shown beside the ranked one, a column each: all come from the same runs");
        });
        ticked.retain(|k| *k != rank_by);
        self.rank_by = rank_by;
        self.columns = Some(ticked);
        let (ranked, cols) = self.shown(table);
        let r = &table.figures[ranked];
        ui.label(match r.value {
            Some(v) => format!(
                "A column per figure F, of S = (θ/F)·∂F/∂θ to each parameter θ by central differences at ±{} % on runs at rel_tol {:e} ({} runs for all {} figures): a 1 % larger θ moves F by S %. Ranked by |S| of {} = {} {}.",
                table.relative_step * 100.0,
                table.rel_tol,
                table.solves,
                table.figures.len(),
                r.figure.key(),
                significant(v),
                r.figure.unit()
            ),
            None => format!(
                "The base run does not have {}: nothing to rank by.",
                r.figure.label()
            ),
        });
        let fields = made.numeric_fields();
        egui::ScrollArea::both()
            .id_salt("circuit-sensitivity-rows")
            .show(ui, |ui| {
                egui::Grid::new("circuit-sensitivity-grid")
                    .striped(true)
                    .num_columns(3 + cols.len())
                    .show(ui, |ui| {
                        ui.label(RichText::new("parameter").weak());
                        ui.label(RichText::new("at").weak());
                        for &c in &cols {
                            let f = &table.figures[c];
                            let text = RichText::new(f.figure.key());
                            ui.label(if c == ranked {
                                text.strong()
                            } else {
                                text.weak()
                            })
                            .on_hover_text(f.figure.label());
                        }
                        ui.label(RichText::new("note").weak());
                        ui.end_row();
                        ui.label("");
                        ui.label("");
                        for &c in &cols {
                            let f = &table.figures[c];
                            ui.label(
                                RichText::new(f.value.map_or_else(
                                    || "not in the base run".to_owned(),
                                    |v| format!("F = {} {}", significant(v), f.figure.unit()),
                                ))
                                .weak(),
                            );
                        }
                        ui.end_row();
                        for e in &r.entries {
                            let field = fields.iter().find(|(f, _)| f.key == e.key);
                            let label = ui.label(&e.key);
                            if let Some((f, _)) = field {
                                label.on_hover_text(format!("{}: {}", f.symbol, f.help));
                            }
                            ui.label(field.map_or_else(String::new, |(f, x)| {
                                format!("{}{}", significant(*x), f.unit.suffix())
                            }));
                            let unit = field.map_or("", |(f, _)| f.unit.symbol);
                            for &c in &cols {
                                let f = &table.figures[c];
                                cell_ui(ui, entry(&f.entries, &e.key), &f.figure, &e.key, unit);
                            }
                            let mut note = Vec::new();
                            if e.per_unit {
                                note.push("per unit (the parameter is 0)");
                            }
                            if e.one_sided {
                                note.push("one-sided (at its bound)");
                            }
                            ui.label(RichText::new(note.join(", ")).weak());
                            ui.end_row();
                        }
                    });
            });
    }
}

/// One figure's entry for `key`.
fn entry<'e>(entries: &'e [Entry<String>], key: &str) -> Option<&'e Entry<String>> {
    entries.iter().find(|e| e.key == key)
}

/// A cell of S (or, for a parameter at 0, ∂F/∂θ with its units), its meaning on hover.
fn cell_ui(
    ui: &mut egui::Ui,
    e: Option<&Entry<String>>,
    figure: &CircuitFigure,
    key: &str,
    unit: &str,
) {
    let Some(e) = e else {
        ui.label("—");
        return;
    };
    let per = if unit.is_empty() { "unit" } else { unit };
    let (text, hover) = match e.value {
        None => (
            "—".to_owned(),
            format!(
                "undefined: a run lacks {} or it is 0 in the base run",
                figure.key()
            ),
        ),
        Some(v) if e.per_unit => (
            format!("{} {} per {per}", signed(v), figure.unit()),
            format!(
                "∂F/∂θ: {} moves by {} {} per {per} of {key} (at 0, so S is not defined)",
                figure.key(),
                significant(v),
                figure.unit()
            ),
        ),
        Some(v) => (
            signed(v),
            format!(
                "A 1 % larger {key} moves {} by {} %{}",
                figure.key(),
                significant(v),
                if e.one_sided {
                    " (one-sided: the parameter is at its bound)"
                } else {
                    ""
                }
            ),
        ),
    };
    ui.label(text).on_hover_text(hover);
}

/// Four significant digits, as the command line's table prints them.
fn significant(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    if x.abs() >= 1e6 || x.abs() < 1e-4 {
        return format!("{x:.3e}");
    }
    let digits = (3 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
    format!("{x:.digits$}")
}

/// [`significant`] with its sign.
fn signed(x: f64) -> String {
    if x > 0.0 {
        format!("+{}", significant(x))
    } else {
        significant(x)
    }
}

/// What names a run of a table: the numbers of its preset (a table's runs differ in nothing
/// else), to the bit.
fn run_key(p: &CircuitPreset) -> String {
    let mut key = String::new();
    let numbers = p
        .run
        .iter()
        .chain(&p.fluid)
        .chain(p.nodes.iter().flat_map(|n| &n.values))
        .chain(p.elements.iter().flat_map(|e| &e.numbers));
    for x in numbers {
        let _ = write!(key, "{:x},", x.to_bits());
    }
    key
}

/// The table of `figures` of `base` to `keys` as a job's work (`job.rs`), each run through
/// `runs` in steps of [`RUN_STEPS`] of the solver's; runs counted in `done` as they are
/// answered (from memory or made). Once a run is not made in this pass (a browser's slice is
/// spent) or the table is cancelled, the pass asks for no more runs and ranks nothing: its
/// outcome is not used.
fn sensitivity_work(
    runs: &Runs<Outcome>,
    base: &CircuitPreset,
    keys: &[String],
    figures: Vec<CircuitFigure>,
    done: &AtomicUsize,
    cancel: &AtomicBool,
) -> Result<CircuitSensitivity, SensitivityError> {
    let stop = AtomicBool::new(false);
    let label = base.name.as_str();
    let summary = |p: &CircuitPreset| -> Result<CircuitSummary, SensitivityError> {
        if cancel.load(Ordering::Relaxed) {
            stop.store(true, Ordering::Relaxed);
        }
        if stop.load(Ordering::Relaxed) {
            return Err(SensitivityError::Cancelled);
        }
        let answer = runs.get_in_steps(
            || run_key(p),
            || {
                let c = Circuit::build(p, label).map_err(|e| Err(e.into()))?;
                CircuitSimulation::new(c).map_err(Err)
            },
            |sim| match sim.run_steps(RUN_STEPS) {
                Ok(true) => Some(Ok(Box::new(CircuitSummary::of(sim)))),
                Ok(false) => None,
                Err(e) => Some(Err(e)),
            },
        );
        match answer {
            Some(outcome) => {
                done.fetch_add(1, Ordering::Relaxed);
                Ok(*outcome?)
            }
            None => {
                stop.store(true, Ordering::Relaxed);
                Err(SensitivityError::Cancelled)
            }
        }
    };
    compute_circuit_with(base, label, keys, figures, &summary, &|_, _| {}, &stop)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::job::{pass, start_slice};
    use hydrodrive_core::params::PresetSource;
    use hydrodrive_core::sensitivity::compute_circuit;
    use std::time::Duration;

    /// A circuit's table made in passes with no time for new runs (a zero slice: one step of
    /// one run a pass) is the table made in one go by the core, bit for bit, every figure.
    #[test]
    fn a_circuit_table_in_passes_is_the_table_in_one_go() {
        let mut base = PresetSource::find("circuit-cylinder")
            .and_then(|s| s.resolve_circuit(&[("run.t_end_s".to_owned(), "0.5".to_owned())]))
            .expect("ships");
        base.name = "circuit-cylinder".to_owned();
        let figures = CircuitFigure::all(&Circuit::build(&base, "test").expect("builds"));
        let keys = vec!["pump.feed_lpm".to_owned(), "lift.load_n".to_owned()];
        let one_go = compute_circuit(
            &base,
            &base.name,
            &keys,
            figures.clone(),
            &|_, _| {},
            &AtomicBool::new(false),
        )
        .expect("a table");
        assert_eq!(
            one_go.solves, 5,
            "the base run and two per key, for every figure"
        );
        let (runs, done, cancel) = (Runs::sliced(), AtomicUsize::new(0), AtomicBool::new(false));
        let work = |runs: &Runs<Outcome>, done: &AtomicUsize, cancel: &AtomicBool| {
            sensitivity_work(runs, &base, &keys, figures.clone(), done, cancel)
        };
        let mut passes = 0;
        let sliced = loop {
            passes += 1;
            assert!(passes < 100_000, "no table in {passes} passes");
            start_slice(Duration::ZERO);
            if let Some(out) = pass(&work, &runs, &done, &cancel) {
                break out;
            }
        };
        assert_eq!(sliced.expect("a table in passes"), one_go);
        assert_eq!(runs.remembered(), 5, "each run made once");
        assert!(
            passes > 5 * 10,
            "each run made over many passes, a few steps each: {passes} passes"
        );
    }
}
