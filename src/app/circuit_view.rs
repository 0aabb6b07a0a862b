//! A circuit of elements in the explorer: its knobs a group per element, fed from the element
//! kind's rows; its run recomputed from t = 0 whenever a knob moves (Transient), off the UI's
//! thread where there are threads; its signals stacked a plot per quantity family, ticked in a
//! list; its elements' events marked on the time axis.
//!
//! The paper's drive keeps its own pieces (`controls.rs`, `plots::traces_ui`, `schematic.rs`):
//! a circuit shares the stacked plots' drawing ([`plots::stacked_ui`]) and nothing else, so the
//! drive's look cannot change through it.

use super::clock::Instant;
use super::plots::{self, PanelContent, Series};
use eframe::egui::{self, Color32, RichText};
use hydrodrive_core::circuit::preset::VISCOSITY;
use hydrodrive_core::circuit::sim::{CircuitSimulation, CircuitSummary, ModeChange};
use hydrodrive_core::circuit::{Circuit, CircuitPreset, Column};
use hydrodrive_core::model::element::Quantity;
use hydrodrive_core::params::table::{self, Range, Row, Scale};
use std::collections::BTreeSet;

/// The quantity families, a plot each, in the order they are stacked.
pub const FAMILIES: [Quantity; 8] = [
    Quantity::Pressure,
    Quantity::Flow,
    Quantity::Position,
    Quantity::Velocity,
    Quantity::Speed,
    Quantity::Torque,
    Quantity::Force,
    Quantity::Volume,
];

/// A family's plot title.
fn family_title(q: Quantity) -> &'static str {
    match q {
        Quantity::Pressure => "pressure",
        Quantity::Flow => "flow",
        Quantity::Position => "travel",
        Quantity::Velocity => "velocity",
        Quantity::Speed => "speed",
        Quantity::Torque => "torque",
        Quantity::Force => "force",
        Quantity::Volume => "volume",
    }
}

/// The least span a family's value axis shows, in its unit (a settled signal drawn flat).
fn family_min_span(q: Quantity) -> f64 {
    match q {
        Quantity::Pressure => 1.0,
        Quantity::Flow => 5.0,
        Quantity::Position => 0.5,
        Quantity::Velocity => 0.01,
        Quantity::Speed => 10.0,
        Quantity::Torque => 20.0,
        Quantity::Force => 1.0,
        Quantity::Volume => 0.01,
    }
}

/// Colours of a family's curves, in column order (Tableau's ten, which stay apart on a dark
/// plot).
pub const PALETTE: [Color32; 10] = [
    Color32::from_rgb(31, 119, 180),
    Color32::from_rgb(255, 127, 14),
    Color32::from_rgb(44, 160, 44),
    Color32::from_rgb(214, 39, 40),
    Color32::from_rgb(148, 103, 189),
    Color32::from_rgb(140, 86, 75),
    Color32::from_rgb(227, 119, 194),
    Color32::from_rgb(188, 189, 34),
    Color32::from_rgb(23, 190, 207),
    Color32::from_rgb(127, 127, 127),
];

/// A column's legend entry: its name without the quantity's prefix and unit (`p_p1_mpa` → `p1`,
/// `q_pipe_a_lpm` → `pipe a`).
pub fn signal_label(c: &Column) -> String {
    let q = c.quantity;
    let name = c.name.as_str();
    let inner = name
        .strip_prefix(q.prefix())
        .and_then(|s| s.strip_prefix('_'))
        .and_then(|s| s.strip_suffix(q.unit_suffix()))
        .and_then(|s| s.strip_suffix('_'))
        .unwrap_or(name);
    inner.replace('_', " ")
}

/// One finished run of a circuit, with what it was made from.
pub struct CircuitRun {
    /// The circuit the run was made with (its preset: the knobs' values at the time).
    pub circuit: Circuit,
    pub trace: hydrodrive_core::circuit::sim::CircuitTrace,
    pub changes: Vec<ModeChange>,
    pub summary: CircuitSummary,
    /// Why the solver stopped before the end, if it did (the trace is kept up to there).
    pub stopped: Option<String>,
    /// Wall time of the solve [s].
    pub compute_s: f64,
}

/// Solves `circuit` from t = 0 to its end.
fn solve(circuit: Circuit) -> Result<CircuitRun, String> {
    let start = Instant::now();
    let mut sim = CircuitSimulation::new(circuit.clone()).map_err(|e| e.to_string())?;
    let stopped = sim.run_to_end().err().map(|e| e.to_string());
    let mut summary = CircuitSummary::of(&sim);
    let compute_s = start.elapsed().as_secs_f64();
    summary.wall_time_s = compute_s;
    Ok(CircuitRun {
        circuit,
        trace: sim.trace().clone(),
        changes: sim.mode_changes().to_vec(),
        summary,
        stopped,
        compute_s,
    })
}

/// Where a circuit's runs are made: in the frame (tests, the web page) or on a thread of their
/// own that takes only the latest circuit asked for and wakes the window when it has a run.
enum Worker {
    Inline(Option<Box<Circuit>>),
    #[cfg(not(target_arch = "wasm32"))]
    Thread {
        to: std::sync::mpsc::Sender<Circuit>,
        /// Each answer, with how many of the circuits sent it answers (the newest of a burst
        /// is run; those before it are dropped unrun).
        from: std::sync::mpsc::Receiver<(usize, Result<CircuitRun, String>)>,
        /// Circuits sent and not yet answered.
        waiting: usize,
    },
}

impl Worker {
    #[cfg(not(target_arch = "wasm32"))]
    fn thread(wake: egui::Context) -> Self {
        let (to, jobs) = std::sync::mpsc::channel::<Circuit>();
        let (done, from) = std::sync::mpsc::channel();
        std::thread::Builder::new()
            .name("hydrodrive-circuit".to_owned())
            .spawn(move || {
                while let Ok(mut c) = jobs.recv() {
                    // Only the latest circuit matters: a knob dragged asks for many.
                    let mut answered = 1;
                    while let Ok(next) = jobs.try_recv() {
                        c = next;
                        answered += 1;
                    }
                    if done.send((answered, solve(c))).is_err() {
                        return;
                    }
                    wake.request_repaint();
                }
            })
            .map_or(Self::Inline(None), |_| Self::Thread {
                to,
                from,
                waiting: 0,
            })
    }

    fn submit(&mut self, c: Circuit) {
        match self {
            Self::Inline(next) => *next = Some(Box::new(c)),
            #[cfg(not(target_arch = "wasm32"))]
            Self::Thread { to, waiting, .. } => {
                if to.send(c).is_ok() {
                    *waiting += 1;
                }
            }
        }
    }

    /// The newest run made since the last call.
    fn poll(&mut self) -> Option<Result<CircuitRun, String>> {
        match self {
            Self::Inline(next) => next.take().map(|c| solve(*c)),
            #[cfg(not(target_arch = "wasm32"))]
            Self::Thread { from, waiting, .. } => {
                let mut newest = None;
                while let Ok((answered, r)) = from.try_recv() {
                    *waiting = waiting.saturating_sub(answered);
                    newest = Some(r);
                }
                newest
            }
        }
    }

    fn busy(&self) -> bool {
        match self {
            Self::Inline(next) => next.is_some(),
            #[cfg(not(target_arch = "wasm32"))]
            Self::Thread { waiting, .. } => *waiting > 0,
        }
    }
}

/// The explorer's circuits: the one open (the drive's fields then wait, unshown, for a drive
/// preset), and what is kept across them and across restarts.
#[derive(Default)]
pub struct Circuits {
    /// The circuit on screen, when a circuit preset is open.
    pub open: Option<CircuitPanel>,
    /// The signals unticked per circuit preset.
    pub hidden_signals: std::collections::BTreeMap<String, BTreeSet<String>>,
    /// The window to wake when a run made on a thread is ready (`None`: runs are made in the
    /// frame, as tests and the web page need).
    pub wake: Option<egui::Context>,
    /// What the Spectrum view analyses.
    pub spectrum: SpectrumChoice,
    /// Runs kept on the plots (across circuits: a pin shows the signals it shares).
    pub pins: Vec<CircuitPin>,
}

impl Circuits {
    /// None open, with the signals unticked per circuit as stored.
    pub fn new(hidden_signals: std::collections::BTreeMap<String, BTreeSet<String>>) -> Self {
        Self {
            hidden_signals,
            ..Self::default()
        }
    }
}

/// A circuit's run kept on the plots for comparison: with later runs of its circuit, or of
/// another circuit, on the signals they share (by column name).
pub struct CircuitPin {
    pub label: String,
    pub colour: Color32,
    pub trace: std::sync::Arc<hydrodrive_core::circuit::sim::CircuitTrace>,
}

/// A refusal of the knobs' values: the message, and the group it is shown in (an element's id,
/// `fluid` or `node`).
#[derive(Clone, Debug)]
struct Refusal {
    group: String,
    message: String,
}

/// The circuit the explorer shows: its preset, its knobs, its run and the signals ticked.
pub struct CircuitPanel {
    /// The preset's name or path, as the preset list and the title show it.
    pub label: String,
    /// The knobs' values.
    pub preset: CircuitPreset,
    /// The preset as loaded: what the reset buttons return to.
    pub base: CircuitPreset,
    refusal: Option<Refusal>,
    /// The run on screen.
    pub run: Option<CircuitRun>,
    /// The columns not shown (by name): what the user unticked.
    pub hidden: BTreeSet<String>,
    worker: Worker,
    /// Not drawn yet: the plots start from their own bounds, not another circuit's zoom.
    fresh: bool,
    /// The Sweep view's setup, job and result.
    pub sweep: super::circuit_sweep::CircuitSweep,
    /// The Sensitivity view's table.
    pub sensitivity: super::circuit_sensitivity::CircuitSensitivityPanel,
}

impl CircuitPanel {
    /// The panel on `preset` (checked), its first run asked for; `wake`: the window to wake
    /// when a run made on a thread is ready (`None`: runs are made in the frame).
    pub fn new(label: &str, preset: CircuitPreset, wake: Option<egui::Context>) -> Self {
        let worker = match wake {
            #[cfg(not(target_arch = "wasm32"))]
            Some(ctx) => Worker::thread(ctx),
            _ => Worker::Inline(None),
        };
        let sweep = super::circuit_sweep::CircuitSweep::for_preset(&preset);
        let mut me = Self {
            label: label.to_owned(),
            base: preset.clone(),
            preset,
            refusal: None,
            run: None,
            hidden: BTreeSet::new(),
            worker,
            fresh: true,
            sweep,
            sensitivity: super::circuit_sensitivity::CircuitSensitivityPanel::default(),
        };
        me.apply(me.preset.clone());
        me
    }

    /// New knob values: a run asked for, or refused with the reason beside the knob's group.
    pub fn apply(&mut self, preset: CircuitPreset) {
        let label = "this setting";
        self.preset = preset;
        match Circuit::build(&self.preset, label) {
            Ok(c) => {
                self.refusal = None;
                self.worker.submit(c);
            }
            Err(e) => {
                let group = e
                    .key()
                    .and_then(|k| k.split('.').next())
                    .unwrap_or_default()
                    .to_owned();
                self.refusal = Some(Refusal {
                    group,
                    message: e.to_string(),
                });
            }
        }
    }

    /// Takes the run made since the last frame, if any.
    pub fn poll(&mut self) {
        match self.worker.poll() {
            Some(Ok(run)) => self.run = Some(run),
            Some(Err(e)) => {
                self.refusal = Some(Refusal {
                    group: String::new(),
                    message: e,
                });
            }
            None => {}
        }
    }

    /// Whether a run is being made.
    pub fn busy(&self) -> bool {
        self.worker.busy()
    }

    /// Why the knobs' values were refused, if they were.
    pub fn problem(&self) -> Option<&str> {
        self.refusal.as_ref().map(|r| r.message.as_str())
    }

    /// The refusal shown in `group`'s knobs (or, with no group of its own, at the top).
    fn refusal_ui(&self, ui: &mut egui::Ui, group: &str) {
        if let Some(r) = self.refusal.as_ref().filter(|r| r.group == group) {
            ui.label(
                RichText::new(format!("Refused: {}", r.message))
                    .color(Color32::from_rgb(200, 40, 40)),
            );
        }
    }

    /// The knobs: the fluid's group, then a group per element, each with a reset. Returns
    /// whether a value moved (and then a run was asked for).
    pub fn knobs_ui(&mut self, ui: &mut egui::Ui) -> bool {
        let mut p = self.preset.clone();
        let mut changed = false;
        if self
            .refusal
            .as_ref()
            .is_some_and(|r| r.group.is_empty() || !self.has_group(&r.group))
        {
            self.refusal_ui(
                ui,
                &self
                    .refusal
                    .as_ref()
                    .map(|r| r.group.clone())
                    .unwrap_or_default(),
            );
        }
        let fluid_rows: Vec<_> = table::section_rows("fluid").collect();
        egui::CollapsingHeader::new(RichText::new("Fluid").strong())
            .id_salt("circuit-fluid")
            .default_open(false)
            .show(ui, |ui| {
                egui::Grid::new("circuit-fluid-grid")
                    .num_columns(2)
                    .show(ui, |ui| {
                        for (i, row) in fluid_rows.iter().enumerate() {
                            let Some(knob) = row.knob() else { continue };
                            let spec = KnobSpec {
                                key: row.key.to_owned(),
                                label: row.knob_label(),
                                help: row.help,
                                unit: row.unit.suffix(),
                                range: row.range,
                                slider: Some((knob.min, knob.max, knob.scale)),
                            };
                            changed |= value_ui(ui, &spec, &mut p.fluid[i]);
                        }
                        let i = fluid_rows.len();
                        changed |=
                            value_ui(ui, &KnobSpec::element("fluid", &VISCOSITY), &mut p.fluid[i]);
                    });
                self.refusal_ui(ui, "fluid");
                if reset_button(ui, "Reset fluid") {
                    p.fluid.clone_from(&self.base.fluid);
                    changed = true;
                }
            });
        for (i, e) in p.elements.iter_mut().enumerate() {
            let kind = e.kind;
            // The header: the open/close button, the kind's symbol, the id and the kind.
            let id = ui.make_persistent_id(("circuit-element", i));
            let state = egui::collapsing_header::CollapsingState::load_with_default_open(
                ui.ctx(),
                id,
                true,
            );
            let words = e.words.clone();
            let title = format!("{}  ·  {}", e.id, kind.name.replace('_', " "));
            let header = state.show_header(ui, |ui| {
                let (rect, _) =
                    ui.allocate_exact_size(egui::vec2(40.0, 26.0), egui::Sense::hover());
                super::circuit_schematic::element_icon(ui.painter(), rect, kind, &words);
                ui.label(RichText::new(title).strong())
                    .on_hover_text(kind.summary);
            });
            header.body(|ui| {
                ui.label(RichText::new(kind.summary).weak());
                egui::Grid::new(("circuit-element-grid", i))
                    .num_columns(2)
                    .show(ui, |ui| {
                        for (r, row) in kind.rows.iter().enumerate() {
                            changed |=
                                value_ui(ui, &KnobSpec::element(&e.id, row), &mut e.numbers[r]);
                        }
                        for (c, choice) in kind.choices.iter().enumerate() {
                            ui.label(choice.field.replace('_', " "))
                                .on_hover_text(choice.help);
                            let mut word = e.words[c].clone();
                            egui::ComboBox::from_id_salt(("circuit-choice", i, c))
                                .selected_text(word.clone())
                                .show_ui(ui, |ui| {
                                    for w in choice.words {
                                        ui.selectable_value(&mut word, (*w).to_owned(), *w);
                                    }
                                });
                            if word != e.words[c] {
                                e.words[c] = word;
                                changed = true;
                            }
                            ui.end_row();
                        }
                    });
                self.refusal_ui(ui, &e.id);
                let base = self.base.elements.get(i);
                if reset_button(ui, &format!("Reset {}", e.id))
                    && let Some(b) = base
                {
                    e.numbers.clone_from(&b.numbers);
                    e.words.clone_from(&b.words);
                    changed = true;
                }
            });
        }
        if changed {
            self.apply(p);
        }
        changed
    }

    fn has_group(&self, group: &str) -> bool {
        group == "fluid" || self.preset.elements.iter().any(|e| e.id == group)
    }

    /// The signal list: a tick per column of the run, by family. Returns whether one changed.
    pub fn signals_ui(&mut self, ui: &mut egui::Ui) -> bool {
        let Some(run) = &self.run else {
            return false;
        };
        let mut changed = false;
        for q in FAMILIES {
            let cols: Vec<&Column> = run
                .trace
                .columns
                .iter()
                .filter(|c| c.quantity == q)
                .collect();
            if cols.is_empty() {
                continue;
            }
            ui.label(RichText::new(format!("{} [{}]", family_title(q), q.unit())).weak());
            ui.horizontal_wrapped(|ui| {
                for c in cols {
                    let mut on = !self.hidden.contains(&c.name);
                    if ui
                        .checkbox(&mut on, signal_label(c))
                        .on_hover_text(format!("column {}", c.name))
                        .changed()
                    {
                        if on {
                            self.hidden.remove(&c.name);
                        } else {
                            self.hidden.insert(c.name.clone());
                        }
                        changed = true;
                    }
                }
            });
        }
        changed
    }

    /// The run on screen as a pin labelled `#n` with the circuit's name and the values that
    /// differ from its preset's (three at most), or `None` before its first run.
    pub fn pin(&self, n: usize, colour: Color32) -> Option<CircuitPin> {
        let run = self.run.as_ref()?;
        let made = &run.circuit.preset;
        let diffs: Vec<String> = made
            .numeric_keys()
            .into_iter()
            .filter_map(|k| {
                let (a, b) = (made.value(&k)?, self.base.value(&k)?);
                ((a - b).abs() > 1e-12 * b.abs().max(1.0)).then(|| format!("{k}={a:.4}"))
            })
            .collect();
        let mut label = format!("#{n} {}", made.name);
        if !diffs.is_empty() {
            label.push(' ');
            label.push_str(&diffs.iter().take(3).cloned().collect::<Vec<_>>().join(" "));
            if diffs.len() > 3 {
                label.push_str(&format!(" (+{})", diffs.len() - 3));
            }
        }
        Some(CircuitPin {
            label,
            colour,
            trace: std::sync::Arc::new(run.trace.clone()),
        })
    }

    /// The run's events, in time order, as a list.
    pub fn events_ui(&self, ui: &mut egui::Ui) {
        let Some(run) = &self.run else { return };
        if run.changes.is_empty() {
            ui.label(RichText::new("No element changed mode.").weak());
            return;
        }
        egui::ScrollArea::vertical()
            .id_salt("circuit-events")
            .max_height(160.0)
            .show(ui, |ui| {
                for m in &run.changes {
                    let id = run
                        .circuit
                        .elements
                        .get(m.element)
                        .map_or("?", |e| e.id.as_str());
                    ui.label(format!("{:.4} s  {id} {}", m.t_s, m.what));
                }
            });
    }

    /// The stacked plots of the ticked signals, a plot per family that has one, the events
    /// marked on every plot.
    pub fn traces_ui(
        &mut self,
        ui: &mut egui::Ui,
        path: super::canvas::RenderPath,
        pins: &[CircuitPin],
    ) -> Vec<plots::PanelBounds> {
        let Some(run) = &self.run else {
            ui.label("Computing the circuit's run…");
            return Vec::new();
        };
        let families: Vec<Quantity> = FAMILIES
            .into_iter()
            .filter(|q| {
                run.trace
                    .columns
                    .iter()
                    .any(|c| c.quantity == *q && !self.hidden.contains(&c.name))
            })
            .collect();
        if families.is_empty() {
            ui.label("No signal ticked: tick one in the signal list on the left.");
            return Vec::new();
        }
        let reset_view = std::mem::take(&mut self.fresh);
        let (height, max_points) = plots::stack_room(ui, families.len());
        let rows = 0..run.trace.t_s.len();
        let marks = event_marks(&run.changes, run.summary.t_end_s);
        let panels = families
            .into_iter()
            .map(|q| {
                let shown: Vec<(usize, &Column, &Vec<f64>)> = run
                    .trace
                    .columns
                    .iter()
                    .zip(&run.trace.values)
                    .filter(|(c, _)| c.quantity == q)
                    .enumerate()
                    .filter(|(_, (c, _))| !self.hidden.contains(&c.name))
                    .map(|(k, (c, v))| (k, c, v))
                    .collect();
                let mut series: Vec<Series> = shown
                    .iter()
                    .map(|&(k, c, v)| Series {
                        name: signal_label(c),
                        colour: PALETTE[k % PALETTE.len()],
                        width: 1.2,
                        pinned: false,
                        points: plots::thinned(rows.clone(), max_points, |i| {
                            [run.trace.t_s[i], q.from_si(v[i])]
                        }),
                    })
                    .collect();
                // Each pin's run of the signals shown that it has too (a pin of another circuit:
                // those they share), thinner, in the pin's colour, one legend entry a pin.
                for pin in pins {
                    let tr = &pin.trace;
                    for &(_, c, _) in &shown {
                        let Some(v) = tr.column(&c.name) else {
                            continue;
                        };
                        series.push(Series {
                            name: pin.label.clone(),
                            colour: pin.colour,
                            width: 1.0,
                            pinned: true,
                            points: plots::thinned(0..tr.t_s.len(), max_points / 2, |i| {
                                [tr.t_s[i], q.from_si(v[i])]
                            }),
                        });
                    }
                }
                PanelContent {
                    title: family_title(q).to_owned(),
                    unit: q.unit(),
                    min_span: family_min_span(q),
                    bands: Vec::new(),
                    series,
                    dashed: Vec::new(),
                    marks: marks.clone(),
                }
            })
            .collect();
        let axis = plots::TimeAxis {
            x_range: None,
            reset_view,
        };
        plots::stacked_ui(ui, "circuit-plot", panels, height, axis, path)
    }

    /// The schematic view: the circuit drawn from its elements at one instant, picked on a
    /// slider or by hovering over the plot of its node pressures below it.
    pub fn schematic_ui(&self, ui: &mut egui::Ui, scrub_t: &mut Option<f64>) {
        let Some(run) = &self.run else {
            ui.label("Computing the circuit's run…");
            return;
        };
        let tr = &run.trace;
        let n = tr.t_s.len();
        if n == 0 {
            return;
        }
        let (t0, t_end) = (tr.t_s[0], tr.t_s[n - 1]);
        let t = scrub_t.unwrap_or(t_end).clamp(t0, t_end);
        let i = tr.t_s.partition_point(|s| *s < t).min(n - 1);
        let h = (ui.available_height() * 0.62).max(260.0);
        let (rect, resp) =
            ui.allocate_exact_size(egui::vec2(ui.available_width(), h), egui::Sense::hover());
        super::circuit_schematic::circuit_schematic_ui(ui.painter(), rect, &run.circuit, tr, i);
        // What the picture shows, in words: for screen readers and the UI tests.
        let pressures: Vec<String> = tr
            .columns
            .iter()
            .zip(&tr.values)
            .filter(|(c, _)| c.quantity == Quantity::Pressure && c.element.is_none())
            .map(|(c, v)| format!("{} {:.1} MPa", signal_label(c), v[i] * 1e-6))
            .collect();
        let words = format!(
            "Schematic at t = {:.4} s: {}",
            tr.t_s[i],
            pressures.join(", ")
        );
        resp.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Label, true, &words));
        let mut shown_t = tr.t_s[i];
        let label = ui.label("scrub time");
        if ui
            .add(
                egui::Slider::new(&mut shown_t, t0..=t_end)
                    .suffix(" s")
                    .max_decimals(4),
            )
            .labelled_by(label.id)
            .on_hover_text("Pick the instant the schematic shows; or hover over the plot below.")
            .changed()
        {
            *scrub_t = Some(shown_t);
        }
        let rows = 0..n;
        let max_points = (2.0 * ui.available_width()).max(200.0) as usize;
        let shown = egui_plot::Plot::new("circuit-schematic-scrub")
            .height(ui.available_height().max(80.0))
            .legend(egui_plot::Legend::default().position(egui_plot::Corner::RightTop))
            .x_axis_label("t [s]")
            .y_axis_label("pressure [MPa]")
            .allow_scroll(false)
            .show(ui, |pu| {
                let nodes = tr
                    .columns
                    .iter()
                    .zip(&tr.values)
                    .filter(|(c, _)| c.quantity == Quantity::Pressure && c.element.is_none());
                for (k, (c, v)) in nodes.enumerate() {
                    let pts =
                        plots::thinned(rows.clone(), max_points, |j| [tr.t_s[j], v[j] * 1e-6]);
                    pu.line(
                        egui_plot::Line::new(signal_label(c), egui_plot::PlotPoints::from(pts))
                            .color(PALETTE[k % PALETTE.len()]),
                    );
                }
                pu.vline(egui_plot::VLine::new("shown", tr.t_s[i]).color(Color32::from_gray(200)));
                pu.pointer_coordinate()
            });
        // The pointer's coordinate is given wherever the pointer is: only a hover scrubs.
        if let Some(pt) = shown.inner.filter(|_| shown.response.hovered()) {
            *scrub_t = Some(pt.x.clamp(t0, t_end));
        }
    }

    /// The Energy view: each element's power over the run and the energy it took from the
    /// circuit (a pump's negative: it delivers), and every node's volume balance.
    pub fn energy_ui(&self, ui: &mut egui::Ui) {
        let Some(run) = &self.run else {
            ui.label("Computing the circuit's run…");
            return;
        };
        let s = &run.summary;
        let delivered: f64 = s.energy.iter().map(|e| (-e.kj).max(0.0)).sum();
        ui.horizontal_wrapped(|ui| {
            ui.label(RichText::new("Energy over the run").strong())
                .on_hover_text("∫ Σ p·q dt over each element's ports: what it took from the circuit; a source's is negative (it delivers). The share is of what the sources delivered.");
            for e in &s.energy {
                let share = 100.0 * e.kj / delivered.max(f64::MIN_POSITIVE);
                let text = if e.kj < 0.0 {
                    format!("{} delivered {:.3} kJ", e.element, -e.kj)
                } else {
                    format!("{} {:.3} kJ ({share:.0} %)", e.element, e.kj)
                };
                ui.label(text);
            }
        });
        egui::CollapsingHeader::new(RichText::new("Volume balance of every node").strong())
            .id_salt("circuit-volume-balance")
            .default_open(true)
            .show(ui, |ui| {
                egui::Grid::new("circuit-volume-grid")
                    .striped(true)
                    .num_columns(4)
                    .show(ui, |ui| {
                        ui.label(RichText::new("node").weak());
                        ui.label(RichText::new("brought in by each port [l]").weak());
                        ui.label(RichText::new("stored ∫C dp [l]").weak());
                        ui.label(RichText::new("residual [l]").weak())
                            .on_hover_text("What came in less what was stored: the error the solver and the samples' quadrature leave");
                        ui.end_row();
                        for v in &s.volumes {
                            ui.label(&v.node);
                            let ports: Vec<String> = v
                                .into
                                .iter()
                                .map(|p| format!("{}.{} {:+.4}", p.element, p.port, p.l))
                                .collect();
                            ui.label(ports.join(", "));
                            ui.label(format!("{:.5}", v.stored_l));
                            ui.label(format!("{:.1e}", v.residual_l));
                            ui.end_row();
                        }
                    });
            });
        let tr = &run.trace;
        let rows = 0..tr.t_s.len();
        let max_points = (2.0 * ui.available_width()).max(200.0) as usize;
        egui_plot::Plot::new("circuit-power")
            .legend(egui_plot::Legend::default().position(egui_plot::Corner::RightTop))
            .x_axis_label("t [s]")
            .y_axis_label("power taken from the circuit [kW]")
            .allow_scroll(false)
            .show(ui, |pu| {
                for (k, (e, w)) in run.circuit.elements.iter().zip(&tr.power_w).enumerate() {
                    let pts =
                        plots::thinned(rows.clone(), max_points, |j| [tr.t_s[j], w[j] * 1e-3]);
                    pu.line(
                        egui_plot::Line::new(e.id.clone(), egui_plot::PlotPoints::from(pts))
                            .color(PALETTE[k % PALETTE.len()])
                            .width(1.2),
                    );
                }
            });
    }

    /// The Spectrum view: the amplitude spectrum of a node's pressure from an instant to the
    /// run's end (by default its second half, past the start-up, as the drive's steady window
    /// is), the node picked from a list, the instant on a slider.
    pub fn spectrum_ui(&self, ui: &mut egui::Ui, choice: &mut SpectrumChoice) {
        let Some(run) = &self.run else {
            ui.label("Computing the circuit's run…");
            return;
        };
        let tr = &run.trace;
        let nodes: Vec<(&Column, &Vec<f64>)> = tr
            .columns
            .iter()
            .zip(&tr.values)
            .filter(|(c, _)| c.quantity == Quantity::Pressure && c.element.is_none())
            .collect();
        if nodes.is_empty() || tr.t_s.len() < 8 {
            ui.label("No node pressure to analyse.");
            return;
        }
        let node = choice.node.min(nodes.len() - 1);
        let n = tr.t_s.len();
        let t_end = tr.t_s[n - 1];
        let mut from = choice.from_s.unwrap_or(tr.t_s[n / 2]).clamp(0.0, t_end);
        ui.horizontal(|ui| {
            let label = ui.label("node");
            let mut picked = node;
            egui::ComboBox::from_id_salt("circuit-spectrum-node")
                .selected_text(signal_label(nodes[node].0))
                .show_ui(ui, |ui| {
                    for (k, (c, _)) in nodes.iter().enumerate() {
                        ui.selectable_value(&mut picked, k, signal_label(c));
                    }
                })
                .response
                .labelled_by(label.id);
            choice.node = picked;
            let label = ui.label("from");
            if ui
                .add(egui::Slider::new(&mut from, 0.0..=t_end).suffix(" s"))
                .labelled_by(label.id)
                .on_hover_text("The spectrum is of the pressure from this instant to the run's end: after a switch, to see its ringing; in steady running, to see a ripple")
                .changed()
            {
                choice.from_s = Some(from);
            }
        });
        let (c, v) = nodes[choice.node.min(nodes.len() - 1)];
        let half = tr
            .t_s
            .partition_point(|t| *t < from)
            .min(n.saturating_sub(8));
        let dt = tr.t_s[1] - tr.t_s[0];
        let mpa: Vec<f64> = v[half..].iter().map(|p| p * 1e-6).collect();
        let spectrum = hydrodrive_core::analysis::Spectrum::of(&mpa, dt);
        let peak = spectrum.peak(1.0);
        ui.label(match peak {
            Some((f, a)) => format!(
                "{} from {:.3} s to {:.3} s: the highest peak above 1 Hz at {f:.1} Hz, {a:.4} MPa (bins {:.2} Hz apart)",
                signal_label(c),
                tr.t_s[half],
                tr.t_s[tr.t_s.len() - 1],
                spectrum.frequency_hz.get(1).copied().unwrap_or(0.0)
            ),
            None => "Too short to analyse.".to_owned(),
        });
        let pts: Vec<[f64; 2]> = spectrum
            .frequency_hz
            .iter()
            .zip(&spectrum.amplitude)
            .map(|(f, a)| [*f, *a])
            .collect();
        egui_plot::Plot::new("circuit-spectrum")
            .x_axis_label("f [Hz]")
            .y_axis_label(format!("amplitude of p {} [MPa]", signal_label(c)))
            .allow_scroll(false)
            .show(ui, |pu| {
                pu.line(
                    egui_plot::Line::new(signal_label(c), egui_plot::PlotPoints::from(pts))
                        .color(PALETTE[0]),
                );
                if let Some((f, _)) = peak {
                    pu.vline(
                        egui_plot::VLine::new(format!("peak {f:.1} Hz"), f)
                            .color(Color32::from_gray(160)),
                    );
                }
            });
    }

    /// The run's key figures in one line: time, solve, each node's peak, the events.
    pub fn summary_ui(&self, ui: &mut egui::Ui, reproducible: bool) {
        ui.horizontal_wrapped(|ui| {
            let Some(run) = &self.run else {
                ui.label(RichText::new("computing…").weak());
                return;
            };
            let s = &run.summary;
            ui.label(RichText::new("circuit").weak());
            ui.label(RichText::new(&s.preset).strong());
            ui.separator();
            ui.label(format!("{:.3} s simulated", s.t_end_s));
            if !reproducible {
                ui.label(RichText::new(format!("in {:.0} ms", 1e3 * run.compute_s)).weak());
            }
            ui.separator();
            for n in &s.nodes {
                ui.label(RichText::new(format!("peak {}", n.node)).weak())
                    .on_hover_text(format!("The highest pressure of node {}, and when", n.node));
                ui.label(format!("{:.2} MPa at {:.4} s", n.peak_mpa, n.peak_t_s));
            }
            ui.separator();
            ui.label(format!("{} mode changes", s.events.len()));
            if let Some(why) = &run.stopped {
                ui.label(RichText::new(why).color(Color32::from_rgb(200, 40, 40)));
            }
        });
    }
}

/// The times of `changes` marked on the plots: an element's event at least a 50th of the run
/// after its last marked one, so a valve that chatters (dozens of lifts in a few milliseconds)
/// marks the start of its chatter, not a comb over it; the Events list has them all.
pub fn event_marks(changes: &[ModeChange], t_end_s: f64) -> Vec<f64> {
    let gap = t_end_s / 50.0;
    let mut last: Vec<(usize, f64)> = Vec::new();
    let mut marks = Vec::new();
    for m in changes {
        match last.iter_mut().find(|(e, _)| *e == m.element) {
            Some((_, t)) if m.t_s - *t < gap => {}
            Some((_, t)) => {
                *t = m.t_s;
                marks.push(m.t_s);
            }
            None => {
                last.push((m.element, m.t_s));
                marks.push(m.t_s);
            }
        }
    }
    marks
}

/// What a circuit's Spectrum view analyses: a node (its index among the nodes) from an instant
/// (`None`: the run's second half).
#[derive(Clone, Copy, Debug, Default)]
pub struct SpectrumChoice {
    pub node: usize,
    pub from_s: Option<f64>,
}

/// A value's control, as [`value_ui`] draws it.
struct KnobSpec {
    key: String,
    label: String,
    help: &'static str,
    unit: String,
    range: Range,
    /// A slider's travel, when the row has one; a drag value within the range otherwise.
    slider: Option<(f64, f64, Scale)>,
}

impl KnobSpec {
    fn element(id: &str, row: &Row) -> Self {
        Self {
            key: format!("{id}.{}", row.field()),
            label: if row.label.is_empty() {
                row.symbol.to_owned()
            } else {
                format!("{} {}", row.symbol, row.label)
            },
            help: row.help,
            unit: row.unit.suffix(),
            range: row.range,
            slider: row.knob().map(|k| (k.min, k.max, k.scale)),
        }
    }
}

/// One labelled control in a two-column grid: a slider over the row's knob travel, or a drag
/// value kept inside its physical range. Returns whether it moved.
fn value_ui(ui: &mut egui::Ui, spec: &KnobSpec, value: &mut f64) -> bool {
    let hover = format!("{}\n\nkey {}", spec.help, spec.key);
    let label = ui.label(&spec.label).on_hover_text(&hover);
    let before = *value;
    let response = match spec.slider {
        Some((min, max, scale)) => ui.add(
            egui::Slider::new(value, min..=max)
                .clamping(egui::SliderClamping::Always)
                .logarithmic(scale == Scale::Log)
                .suffix(&spec.unit),
        ),
        None => {
            let speed = (before.abs() * 0.005).max(1e-3);
            let lo = if spec.range.min.is_finite() {
                spec.range.min
            } else {
                f64::MIN
            };
            let hi = if spec.range.max.is_finite() {
                spec.range.max
            } else {
                f64::MAX
            };
            ui.add(
                egui::DragValue::new(value)
                    .speed(speed)
                    .range(lo..=hi)
                    .suffix(&spec.unit),
            )
        }
    };
    let response = response.labelled_by(label.id).on_hover_text(&hover);
    if super::probe::on() {
        super::probe::widget(ui.ctx(), || format!("knob:{}", spec.key), response.rect);
        super::probe::number(&format!("knob:{}", spec.key), *value);
    }
    ui.end_row();
    // A drag value may rest on an open bound (a positive quantity at 0): the check refuses it
    // with its reason, so the change is passed on as it is.
    response.changed() && value.to_bits() != before.to_bits()
}

fn reset_button(ui: &mut egui::Ui, label: &str) -> bool {
    ui.small_button(label)
        .on_hover_text("Back to the preset's values")
        .clicked()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chattering_valve_marks_the_start_of_its_chatter_only() {
        let at = |t_s: f64, element: usize| ModeChange {
            t_s,
            element,
            what: "open",
        };
        // A relief valve lifting every 4 ms, a distributor switching once among its lifts.
        let mut changes: Vec<ModeChange> = (0..30).map(|k| at(0.004 * f64::from(k), 0)).collect();
        changes.insert(10, at(0.039, 1));
        let marks = event_marks(&changes, 1.5);
        // The gap is 30 ms: the relief's at 0, 32 and 64 ms …, the distributor's once.
        assert_eq!(marks.len(), 1 + 4, "{marks:?}");
        assert!(marks.contains(&0.039));
        assert!(marks.windows(2).all(|w| w[0] <= w[1]));
    }

    #[test]
    fn a_signals_label_is_its_column_without_quantity_and_unit() {
        let col = |name: &str, quantity| Column {
            name: name.to_owned(),
            quantity,
            element: None,
        };
        assert_eq!(signal_label(&col("p_p1_mpa", Quantity::Pressure)), "p1");
        assert_eq!(signal_label(&col("q_pipe_a_lpm", Quantity::Flow)), "pipe a");
        assert_eq!(signal_label(&col("v_ram_m_s", Quantity::Velocity)), "ram");
        assert_eq!(signal_label(&col("vol_acc_l", Quantity::Volume)), "acc");
        assert_eq!(
            signal_label(&col("p_acc_gas_mpa", Quantity::Pressure)),
            "acc gas"
        );
    }
}
