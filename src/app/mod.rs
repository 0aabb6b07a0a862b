//! The explorer (eframe/egui): pick a preset, turn the knobs, watch the traces answer.
//!
//! Layout: a toolbar (preset, Open…/Save as…, Live/Transient, rate, pause/step/restart, Pin),
//! a summary strip of the key figures, the knobs on the left, the stacked plots in the middle,
//! a status line at the bottom. The simulation runs in [`engine::Engine`] on a worker thread;
//! the UI only reads the updates it sends, so it never waits on the solver.
//!
//! The same app is a web page (wasm32, `web.rs`). What a browser cannot do is left out there and
//! says why where it would be: the engine runs inline (no threads), Stream to Rerun is off
//! ([`NO_RERUN_IN_BROWSER`]), Open… and Open measured… use the browser's file picker and Save
//! as… and Save CSV… its downloads (`browser_files.rs`), and sweeps, sensitivity tables and fits
//! run in slices across frames (`job.rs`). The knobs are kept in the browser's local storage,
//! through eframe's, as the desktop keeps them on disk. A test of the page finds widgets through
//! `probe.rs`.

#[cfg(target_arch = "wasm32")]
pub mod browser_files;
pub mod calibrate;
pub mod canvas;
pub mod circuit_schematic;
pub mod circuit_sensitivity;
pub mod circuit_sweep;
pub mod circuit_view;
pub mod clock;
pub mod controls;
pub mod engine;
pub mod job;
#[cfg(not(target_arch = "wasm32"))]
pub mod painter;
pub mod plots;
pub mod probe;
pub mod schematic;
#[cfg(not(target_arch = "wasm32"))]
pub mod stream;
pub mod sweep_view;
pub mod views;
#[cfg(target_arch = "wasm32")]
pub mod web;

use crate::record::write_atomically;
use eframe::egui::{self, Color32, RichText};
use engine::{Backend, Command, Engine, Rate, RunMode, Status, Update};
use hydrodrive_core::params::{
    DEFAULT_PRESET, Params, ParamsError, PresetSource, SHIPPED_CIRCUITS, SHIPPED_PRESETS,
};
use hydrodrive_core::stages::Stages;
use hydrodrive_core::summary::{Summary, fixed};
use hydrodrive_core::trace::Trace;
use std::collections::{BTreeMap, BTreeSet};
use std::time::Duration;
use views::{View, ViewButton};
#[cfg(not(target_arch = "wasm32"))]
use {
    clock::Instant,
    stream::{StreamMsg, Streamer},
};

/// A recomputed start-up goes to Rerun once the knobs have rested this long (a dragged slider
/// would otherwise make a recording per frame).
#[cfg(not(target_arch = "wasm32"))]
const STREAM_SETTLE: Duration = Duration::from_millis(300);

/// Why Stream to Rerun is off in the web page.
pub const NO_RERUN_IN_BROWSER: &str = "Not in a browser: the Rerun SDK does not log from a browser. Stream from the desktop explorer, or write a recording with `hydrodrive run --rrd`.";
/// Why a circuit has no Live mode in the explorer.
const CIRCUIT_TRANSIENT_ONLY: &str = "A circuit of elements runs as a transient from t = 0 here; `hydrodrive run --change T:KEY=VALUE` changes a value in the middle of its run.";

/// The drive's view buttons, in the toolbar's order.
const DRIVE_VIEWS: &[ViewButton] = &[
    ViewButton::TRACES,
    ViewButton::on(
        View::Schematic,
        "The circuit, animated: line coloured by p1, the spool at its travel, flows as arrows, the shaft turning",
    ),
    ViewButton::on(
        View::Energy,
        "Power of the pump, the motor shaft, the valve and the leakages, and the energy each took over the run",
    ),
    ViewButton::on(
        View::Sweep,
        "Vary one or two parameters over ranges, in the background, and compare the runs",
    ),
    ViewButton::on(
        View::Spectrum,
        "Spectra of steady p1 and M2, with the feed- and load-ripple frequencies marked",
    ),
    ViewButton::on(
        View::Sensitivity,
        "Which parameter matters: each key figure's sensitivity to every parameter, recomputed as the knobs move",
    ),
];

/// A circuit's view buttons, in the toolbar's order.
const CIRCUIT_VIEWS: &[ViewButton] = &[
    ViewButton::TRACES,
    ViewButton::on(
        View::Schematic,
        "The circuit drawn from its elements, animated at the instant picked",
    ),
    ViewButton::on(
        View::Energy,
        "Each element's power and the energy it took from the circuit; every node's volume balance",
    ),
    ViewButton::on(
        View::Spectrum,
        "The spectrum of a node's pressure from a chosen instant (the run's second half to start with) to its end",
    ),
    ViewButton::on(
        View::Sweep,
        "Vary one of the circuit's keys over a range, in the background, and draw a figure against it",
    ),
    ViewButton::on(
        View::Sensitivity,
        "Which parameter matters: every key figure's sensitivity to every parameter of the circuit, in one table made in the background",
    ),
];

/// Simulated time the web page's inline engine advances in its first frame at 1× [s]; then
/// the time since the last frame (`web.rs`).
#[cfg(target_arch = "wasm32")]
const WEB_SIM_DT_PER_FRAME_S: f64 = 1.0 / 60.0;

/// Key of the persisted settings in eframe's storage.
const STORAGE_KEY: &str = "hydrodrive-explorer";
/// Simulated time shown at once in live mode [s].
const LIVE_VIEW_S: f64 = 2.0;
/// Pin colours, in order.
const PIN_COLOURS: [Color32; 6] = [
    Color32::from_rgb(230, 85, 13),
    Color32::from_rgb(49, 130, 189),
    Color32::from_rgb(117, 107, 177),
    Color32::from_rgb(49, 163, 84),
    Color32::from_rgb(222, 45, 38),
    Color32::from_rgb(99, 99, 99),
];

/// What survives a restart of the program.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Settings {
    pub params: Params,
    pub preset: String,
    pub run_mode: RunMode,
    pub rate: Rate,
    /// The circuit on screen, as its preset's text (its knobs' values), when one is.
    #[serde(default)]
    pub circuit: Option<String>,
    /// The signals the user unticked, per circuit preset.
    #[serde(default)]
    pub hidden_signals: BTreeMap<String, BTreeSet<String>>,
}

/// The most runs kept pinned at once; pinning one more lets the oldest go.
pub const MAX_PINS: usize = 12;

/// A run kept on the plots for comparison.
pub struct Pin {
    pub label: String,
    pub colour: Color32,
    pub trace: Trace,
    /// The parameters its run was made with.
    pub made: engine::MadeWith,
}

/// What the file dialog is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum DialogKind {
    OpenPreset,
    SavePreset,
    OpenMeasured,
    /// The run as CSV: in a browser only (a download; the desktop has `run --csv`).
    #[cfg(target_arch = "wasm32")]
    SaveCsv,
}

/// The Open…/Save as…/Open measured… dialog.
struct FileDialog {
    kind: DialogKind,
    path: String,
    error: Option<String>,
}

pub struct ExplorerApp {
    backend: Backend,
    /// The knobs' values (what the user set).
    params: Params,
    /// The preset loaded last: what the reset buttons return to.
    base: Params,
    preset: String,
    /// Why the knobs' values were refused, if they were.
    problem: Option<controls::Problem>,
    run_mode: RunMode,
    rate: Rate,
    paused: bool,
    /// The run on screen, as the engine sent it.
    trace: Trace,
    /// The parameters it was made with (the knobs may have moved since).
    made: engine::MadeWith,
    stages: Option<Stages>,
    summary: Option<Summary>,
    status: Status,
    pins: Vec<Pin>,
    /// Pins made so far, for labels.
    pins_made: usize,
    /// The file dialog and what a file the browser picked could not be.
    files: Files,
    /// Stream to Rerun.
    #[cfg(not(target_arch = "wasm32"))]
    stream: StreamPanel,
    /// What the trace plots and the schematic show of the run.
    plots: PlotState,
    /// Traces, schematic, energy or spectrum in the central panel.
    view: views::View,
    /// The sweep view's setup, job and result.
    sweep: sweep_view::SweepPanel,
    /// The Sensitivity view's table, recomputed in the background.
    sensitivity: calibrate::SensitivityPanel,
    /// A measured recording, drawn over the plots, and fitting to it.
    fit: calibrate::FitPanel,
    /// The frame rate and CPU time the status line shows.
    frame: FrameClock,
    /// The circuits of elements: the one open, if any, and what is kept across them.
    circuits: circuit_view::Circuits,
    /// How the window's pixels are made, chosen once at the start.
    render: canvas::RenderPath,
    /// Driven inline for tests and screenshots: no wall-clock figures (fps, compute time),
    /// since frames must be reproducible, and the background painted, since a test harness
    /// clears to transparent. (The web page runs its engine inline too, but is a real window.)
    reproducible: bool,
}

/// The file dialog, and why a file the browser picked could not be opened.
#[derive(Default)]
struct Files {
    dialog: Option<FileDialog>,
    /// Shown until dismissed.
    error: Option<String>,
}

/// Stream to Rerun: where it sends to, the stream when it is on, and a recomputed start-up
/// waiting to be streamed (and since when).
#[cfg(not(target_arch = "wasm32"))]
struct StreamPanel {
    url: String,
    streamer: Option<Streamer>,
    pending: Option<Instant>,
}

/// What the trace plots and the schematic show of the run.
#[derive(Default)]
struct PlotState {
    /// Transient mode: show only the first 60 ms (the overshoot and the valve's lag).
    zoom_start_up: bool,
    /// The kind of time axis the trace plots last had (run mode, fixed range?).
    axis: Option<(RunMode, bool)>,
    /// Each trace panel's bounds as last drawn.
    bounds: Vec<plots::PanelBounds>,
    /// The instant the schematic shows on a finished run [s] (`None`: its end).
    scrub_t: Option<f64>,
}

/// The window's frame timing, smoothed.
#[derive(Default)]
struct FrameClock {
    /// The app's own CPU time per frame [s] (eframe's `cpu_usage`: the UI pass and
    /// tessellation, not the renderer's acquire and present).
    cpu_s: f32,
    /// Time between frames [s] (the fps shown is its inverse).
    dt_s: f32,
}

/// The start-up view's time span [s].
const START_UP_VIEW_S: f64 = 0.06;

impl ExplorerApp {
    /// The app with the engine on a worker thread that wakes `ctx` when it has news (in a
    /// browser: inline, a frame's worth of simulated time each frame).
    /// `live`: open in Live mode at 1×, whatever was stored.
    /// `preset`: the preset to open (checked), the drive's or a circuit's; `None`: what was
    /// open last.
    pub fn new(cc: &eframe::CreationContext<'_>, preset: Option<&str>, live: bool) -> Self {
        let source = preset.and_then(|name| PresetSource::find(name).ok().map(|s| (name, s)));
        let (preset, circuit_name) = match source {
            Some((name, src)) if src.is_circuit() => (None, Some(name)),
            Some((_, src)) => (src.resolve(&[]).ok(), None),
            None => (None, None),
        };
        let stored: Option<Settings> = cc.storage.and_then(|s| eframe::get_value(s, STORAGE_KEY));
        let stored_hidden = stored
            .as_ref()
            .map(|s| s.hidden_signals.clone())
            .unwrap_or_default();
        let mut settings = match (preset, stored) {
            (Some(p), _) => Settings {
                preset: p.name.clone(),
                params: p,
                run_mode: RunMode::Transient,
                rate: Rate::RealTime,
                circuit: None,
                hidden_signals: stored_hidden,
            },
            (None, Some(s)) if s.params.validate("stored settings").is_ok() => s,
            (None, _) => default_settings(),
        };
        if live {
            settings.run_mode = RunMode::Live;
            settings.rate = Rate::RealTime;
        }
        // In a browser eframe paints with WebGL2 (glow), and the plots' images go up as egui
        // textures, as under kittest: the canvas's BGRA texture and the lean painter are wgpu
        // pipelines for a native window (and lavapipe), and egui's own look stays.
        #[cfg(not(target_arch = "wasm32"))]
        let render = canvas::RenderPath::install(&cc.egui_ctx, cc.wgpu_render_state.as_ref());
        #[cfg(target_arch = "wasm32")]
        let render = canvas::RenderPath::EguiTextures;
        let make = |s: &Settings| Engine::new(s.params.clone(), s.run_mode);
        let (engine, settings) = match make(&settings) {
            Ok(e) => (e, settings),
            Err(_) => {
                let d = default_settings();
                (make(&d).unwrap_or_else(|_| unreachable_engine()), d)
            }
        };
        #[cfg(not(target_arch = "wasm32"))]
        let backend = {
            let ctx = cc.egui_ctx.clone();
            Backend::spawn(engine, move || ctx.request_repaint())
        };
        // No threads in a browser: the engine runs in the page's, a frame's worth at a time.
        #[cfg(target_arch = "wasm32")]
        let backend = Backend::inline(engine, WEB_SIM_DT_PER_FRAME_S);
        let circuit = settings.circuit.clone();
        let mut app = Self::with_backend(backend, settings, false).with_render_path(render);
        #[cfg(not(target_arch = "wasm32"))]
        {
            app.circuits.wake = Some(cc.egui_ctx.clone());
        }
        // The circuit asked for, or the one that was open with its knobs as they were; a stored
        // text this build cannot read leaves the drive on screen.
        if let Some(name) = circuit_name {
            let _ = app.load_preset(name);
        } else if let Some(text) = circuit {
            let label = app.preset.clone();
            let _ = app.load_preset_text(&label, text);
        }
        app
    }

    /// The app with an inline engine advanced `sim_dt_per_frame` per frame: for tests and
    /// screenshots, where every frame must show the same thing every time.
    pub fn new_inline(params: Params, run_mode: RunMode, sim_dt_per_frame: f64) -> Self {
        let settings = Settings {
            preset: params.name.clone(),
            params,
            run_mode,
            rate: Rate::RealTime,
            circuit: None,
            hidden_signals: BTreeMap::new(),
        };
        let engine =
            Engine::new(settings.params.clone(), run_mode).unwrap_or_else(|_| unreachable_engine());
        Self::with_backend(Backend::inline(engine, sim_dt_per_frame), settings, true)
    }

    /// The app drawing by `path` (what its window's renderer was set up for).
    pub fn with_render_path(mut self, path: canvas::RenderPath) -> Self {
        self.render = path;
        self
    }

    /// The app on `backend`; `reproducible`: for tests and screenshots (no wall-clock figures).
    fn with_backend(mut backend: Backend, s: Settings, reproducible: bool) -> Self {
        let made = engine::MadeWith::new(s.params.clone());
        backend.send(Command::SetRate(s.rate));
        let base = PresetSource::find(&s.preset)
            .and_then(|src| src.resolve(&[]))
            .unwrap_or_else(|_| s.params.clone());
        Self {
            backend,
            params: s.params,
            base,
            preset: s.preset,
            problem: None,
            run_mode: s.run_mode,
            rate: s.rate,
            paused: false,
            trace: Trace::default(),
            made,
            stages: None,
            summary: None,
            status: Status::default(),
            pins: Vec::new(),
            pins_made: 0,
            files: Files::default(),
            #[cfg(not(target_arch = "wasm32"))]
            stream: StreamPanel {
                url: rerun::DEFAULT_CONNECT_URL.to_owned(),
                streamer: None,
                pending: None,
            },
            plots: PlotState::default(),
            view: views::View::Traces,
            sweep: sweep_view::SweepPanel::default(),
            sensitivity: calibrate::SensitivityPanel::default(),
            fit: calibrate::FitPanel::default(),
            frame: FrameClock::default(),
            circuits: circuit_view::Circuits::new(s.hidden_signals),
            render: canvas::RenderPath::EguiTextures,
            reproducible,
        }
    }

    /// Shows only the first 60 ms of a transient (or the whole run again).
    /// The sweep view's state.
    pub fn sweep_panel(&mut self) -> &mut sweep_view::SweepPanel {
        &mut self.sweep
    }

    /// The Sensitivity view's state.
    pub fn sensitivity_panel(&mut self) -> &mut calibrate::SensitivityPanel {
        &mut self.sensitivity
    }

    /// The measured recording and the fit.
    pub fn fit_panel(&mut self) -> &mut calibrate::FitPanel {
        &mut self.fit
    }

    /// Shows `view` in the central panel.
    pub fn set_view(&mut self, view: views::View) {
        self.view = view;
    }

    /// The instant the schematic shows on a finished run [s].
    pub fn scrub_t(&self) -> Option<f64> {
        self.plots.scrub_t
    }

    pub fn set_zoom_start_up(&mut self, on: bool) {
        self.plots.zoom_start_up = on;
    }

    // --- what tests and the UI both use ---------------------------------------------------

    pub fn params(&self) -> &Params {
        &self.params
    }
    /// The parameters the run on screen was made with.
    pub fn made(&self) -> &engine::MadeWith {
        &self.made
    }
    pub fn trace(&self) -> &Trace {
        &self.trace
    }
    pub fn pins(&self) -> &[Pin] {
        &self.pins
    }
    /// Each trace panel's bounds as last drawn (time and value ranges), top to bottom.
    pub fn plot_bounds(&self) -> &[plots::PanelBounds] {
        &self.plots.bounds
    }
    pub fn run_mode(&self) -> RunMode {
        self.run_mode
    }
    pub fn status(&self) -> &Status {
        &self.status
    }
    pub fn problem(&self) -> Option<&str> {
        self.problem.as_ref().map(|p| p.message.as_str())
    }
    pub fn summary(&self) -> Option<&Summary> {
        self.summary.as_ref()
    }

    /// Applies new knob values: refused with the reason if the model would refuse them.
    pub fn apply_params(&mut self, p: Params) {
        match p.validate("this setting") {
            Ok(()) => {
                self.problem = None;
                self.params = p.clone();
                self.backend.send(Command::SetParams(Box::new(p)));
            }
            Err(e) => {
                self.problem = Some(controls::Problem::from(&e));
                self.params = p;
            }
        }
    }

    /// Loads a preset (shipped name or path) as the new base.
    pub fn load_preset(&mut self, name_or_path: &str) -> Result<(), ParamsError> {
        let source = PresetSource::find(name_or_path)?;
        self.load_source(name_or_path, &source)
    }

    /// Loads a preset from its text, `label` naming it (a file the browser read).
    pub fn load_preset_text(&mut self, label: &str, text: String) -> Result<(), ParamsError> {
        let source = PresetSource {
            label: label.to_owned(),
            text,
        };
        self.load_source(label, &source)
    }

    /// Opens `source`, named `name`: a circuit, or the drive's new base.
    fn load_source(&mut self, name: &str, source: &PresetSource) -> Result<(), ParamsError> {
        if source.is_circuit() {
            let c = source.resolve_circuit(&[])?;
            self.open_circuit(name, c);
            return Ok(());
        }
        let p = source.resolve(&[])?;
        self.close_circuit();
        self.preset = name.to_owned();
        self.base = p.clone();
        self.apply_params(p);
        Ok(())
    }

    /// Shows the circuit `preset` (checked), named `label`, with the signals the user unticked
    /// for it before.
    fn open_circuit(&mut self, label: &str, preset: hydrodrive_core::circuit::CircuitPreset) {
        self.keep_hidden_signals();
        let mut panel = circuit_view::CircuitPanel::new(label, preset, self.circuits.wake.clone());
        panel.hidden = self
            .circuits
            .hidden_signals
            .get(label)
            .cloned()
            .unwrap_or_default();
        self.preset = label.to_owned();
        self.circuits.open = Some(panel);
        if !matches!(
            self.view,
            views::View::Traces
                | views::View::Schematic
                | views::View::Energy
                | views::View::Spectrum
                | views::View::Sweep
                | views::View::Sensitivity
        ) {
            self.view = views::View::Traces;
        }
    }

    /// Back to the drive's fields (a drive preset is being opened).
    fn close_circuit(&mut self) {
        self.keep_hidden_signals();
        self.circuits.open = None;
    }

    /// Remembers the open circuit's unticked signals under its preset's name.
    fn keep_hidden_signals(&mut self) {
        if let Some(c) = &self.circuits.open {
            if c.hidden.is_empty() {
                self.circuits.hidden_signals.remove(&c.label);
            } else {
                self.circuits
                    .hidden_signals
                    .insert(c.label.clone(), c.hidden.clone());
            }
        }
    }

    /// The open circuit, if a circuit preset is open.
    pub fn circuit(&self) -> Option<&circuit_view::CircuitPanel> {
        self.circuits.open.as_ref()
    }

    /// The open circuit, to change (tests).
    pub fn circuit_mut(&mut self) -> Option<&mut circuit_view::CircuitPanel> {
        self.circuits.open.as_mut()
    }

    /// What Save as… writes: the open circuit's preset or the drive's parameters, and the file's
    /// name.
    fn preset_file(&self) -> (String, String) {
        match &self.circuits.open {
            Some(c) => (format!("{}.toml", c.preset.name), c.preset.to_toml()),
            None => (format!("{}.toml", self.params.name), self.params.to_toml()),
        }
    }

    /// The run on screen as `run --csv` writes it (the stage column from its summary; all 1 for
    /// a live run, which is no start-up).
    #[cfg(target_arch = "wasm32")]
    fn trace_csv(&self) -> std::io::Result<Vec<u8>> {
        let mut out = Vec::new();
        if let Some(run) = self.circuits.open.as_ref().and_then(|c| c.run.as_ref()) {
            crate::record::csv::write_circuit_trace(&mut out, &run.trace)?;
            return Ok(out);
        }
        crate::record::csv::write_trace(&mut out, &self.trace, &self.stages.unwrap_or_default())?;
        Ok(out)
    }

    /// What a file button does: on the desktop its path dialog opens; in a browser the file
    /// picker opens, or the file goes to the downloads.
    fn file_action(&mut self, kind: DialogKind, ctx: &egui::Context) {
        #[cfg(not(target_arch = "wasm32"))]
        {
            let _ = ctx;
            let path = match kind {
                DialogKind::SavePreset => self.preset_file().0,
                DialogKind::OpenPreset | DialogKind::OpenMeasured => String::new(),
            };
            self.files.dialog = Some(FileDialog {
                kind,
                path,
                error: None,
            });
        }
        #[cfg(target_arch = "wasm32")]
        {
            let done = match kind {
                DialogKind::OpenPreset => browser_files::pick(kind, ".toml", ctx),
                DialogKind::OpenMeasured => browser_files::pick(kind, ".csv", ctx),
                DialogKind::SavePreset => {
                    let (name, text) = self.preset_file();
                    browser_files::download(&name, "application/toml", text.as_bytes())
                }
                DialogKind::SaveCsv => {
                    self.trace_csv().map_err(|e| e.to_string()).and_then(|csv| {
                        browser_files::download(
                            &format!("{}.csv", self.params.name),
                            "text/csv",
                            &csv,
                        )
                    })
                }
            };
            if let Err(e) = done {
                self.files.error = Some(e);
            }
        }
    }

    /// Opens the files the browser has read since the last frame.
    #[cfg(target_arch = "wasm32")]
    fn open_picked_files(&mut self) {
        for picked in browser_files::take() {
            let opened = picked.text.and_then(|text| match picked.kind {
                DialogKind::OpenPreset => self
                    .load_preset_text(&picked.name, text)
                    .map_err(|e| e.to_string()),
                DialogKind::OpenMeasured => self.fit.load_text(&picked.name, &text),
                DialogKind::SavePreset | DialogKind::SaveCsv => Ok(()),
            });
            if let Err(e) = opened {
                self.files.error = Some(e);
            }
        }
    }

    /// What a test of the web page reads of the app (`probe.rs`).
    fn probe_values(&self) {
        probe::text("preset", || self.preset.clone());
        if let Some(run) = self.circuits.open.as_ref().and_then(|c| c.run.as_ref()) {
            probe::text("circuit.preset", || run.summary.preset.clone());
            if let Some(n) = run.summary.nodes.first() {
                probe::text("circuit.first_node", || n.node.clone());
                probe::number("circuit.first_node_peak_mpa", n.peak_mpa);
            }
        }
        if let Some(c) = &self.circuits.open {
            c.sensitivity.probe();
        }
        probe::text("run_mode", || format!("{:?}", self.run_mode));
        probe::number("pins", self.pins.len() as f64);
        probe::number("trace.samples", self.trace.len() as f64);
        probe::number("busy", f64::from(u8::from(self.backend.has_pending_work())));
        if let Some(s) = &self.summary {
            probe::number("summary.peak_p1_mpa", s.peak_p1_mpa);
            probe::text("summary.preset", || s.preset.clone());
        }
        if let Some(e) = &self.files.error {
            probe::text("file_error", || e.clone());
        }
        self.fit.probe();
        probe::number(
            "sensitivity.running",
            f64::from(u8::from(self.sensitivity.running())),
        );
        if let Some((p, table)) = &self.sensitivity.result {
            probe::number(
                "sensitivity.current",
                f64::from(u8::from(*p == self.params)),
            );
            probe::number("sensitivity.figures", table.figures.len() as f64);
        }
    }

    /// Why a picked file was refused, in a window until dismissed.
    fn file_error_ui(&mut self, ctx: &egui::Context) {
        let Some(e) = &self.files.error else {
            return;
        };
        let mut dismissed = false;
        egui::Window::new("The file was not opened")
            .collapsible(false)
            .resizable(false)
            .show(ctx, |ui| {
                ui.label(RichText::new(e).color(Color32::from_rgb(200, 40, 40)));
                dismissed = ui.button("OK").clicked();
            });
        if dismissed {
            self.files.error = None;
        }
    }

    pub fn set_run_mode(&mut self, m: RunMode) {
        self.run_mode = m;
        self.backend.send(Command::SetRunMode(m));
    }

    pub fn pin_current(&mut self) {
        if self.circuits.open.is_some() {
            self.pin_circuit();
            return;
        }
        self.pins_made += 1;
        let label = format!("#{} {}", self.pins_made, self.describe_params());
        let colour = PIN_COLOURS[(self.pins_made - 1) % PIN_COLOURS.len()];
        #[cfg(not(target_arch = "wasm32"))]
        if let Some(s) = &mut self.stream.streamer {
            s.send(StreamMsg::Pin {
                label: label.clone(),
                params: Box::new(self.made.last().clone()),
                trace: Box::new(self.trace.clone()),
            });
        }
        if self.pins.len() >= MAX_PINS {
            // The oldest makes way: a pin keeps a whole run (a live one up to 6.4 MB).
            self.pins.remove(0);
        }
        self.pins.push(Pin {
            label,
            colour,
            trace: self.trace.clone(),
            made: self.made.clone(),
        });
    }

    /// Pins the open circuit's run (the oldest pin makes way past [`MAX_PINS`]).
    pub fn pin_circuit(&mut self) {
        let n = self.pins_made + 1;
        let colour = PIN_COLOURS[(n - 1) % PIN_COLOURS.len()];
        let Some(pin) = self.circuits.open.as_ref().and_then(|c| c.pin(n, colour)) else {
            return;
        };
        self.pins_made = n;
        if self.circuits.pins.len() >= MAX_PINS {
            self.circuits.pins.remove(0);
        }
        self.circuits.pins.push(pin);
    }

    /// The circuits' pinned runs.
    pub fn circuit_pins(&self) -> &[circuit_view::CircuitPin] {
        &self.circuits.pins
    }

    /// The list of a circuit's pinned runs, each with a remove button.
    fn circuit_pins_ui(&mut self, ui: &mut egui::Ui) {
        let pins = self
            .circuits
            .pins
            .iter()
            .map(|p| (p.label.as_str(), p.colour));
        if let Some(i) = pins_list_ui(ui, pins) {
            self.circuits.pins.remove(i);
        }
    }

    /// Removes the newest pin, if any.
    pub fn unpin_last(&mut self) {
        if self.circuits.open.is_some() {
            self.circuits.pins.pop();
            return;
        }
        self.pins.pop();
    }

    /// Turns "Stream to Rerun" on (to `stream_url`) or off.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn set_streaming(&mut self, on: bool) {
        if on {
            let mut s = Streamer::start(&self.stream.url);
            s.send(self.begin_msg());
            self.stream.streamer = Some(s);
        } else {
            self.stream.streamer = None;
        }
    }

    #[cfg(not(target_arch = "wasm32"))]
    pub fn streamer(&self) -> Option<&Streamer> {
        self.stream.streamer.as_ref()
    }

    /// Whether a stream is on or a run waits to go to it (the window then wakes up to send it).
    #[cfg(not(target_arch = "wasm32"))]
    fn streaming(&self) -> bool {
        self.stream.pending.is_some() || self.stream.streamer.is_some()
    }

    /// Whether a stream is on: never in a browser ([`NO_RERUN_IN_BROWSER`]).
    #[cfg(target_arch = "wasm32")]
    fn streaming(&self) -> bool {
        false
    }

    #[cfg(not(target_arch = "wasm32"))]
    fn begin_msg(&self) -> StreamMsg {
        StreamMsg::Begin {
            name: self.made.last().name.clone(),
            params: Box::new(self.made.last().clone()),
            trace: Box::new(self.trace.clone()),
            stages: self.stages.filter(|_| self.run_mode == RunMode::Transient),
        }
    }

    pub fn unpin(&mut self, i: usize) {
        if i < self.pins.len() {
            self.pins.remove(i);
        }
    }

    /// The parameters of the run on screen in a few words: the preset and what differs from it.
    fn describe_params(&self) -> String {
        let base = &self.base;
        let params = self.made.last();
        let diffs: Vec<String> = Params::numeric_keys()
            .iter()
            .filter_map(|k| {
                let (a, b) = (params.value(k)?, base.value(k)?);
                ((a - b).abs() > 1e-12 * b.abs().max(1.0))
                    .then(|| format!("{}={a:.4}", k.split('.').nth(1).unwrap_or(k)))
            })
            .collect();
        let mut d = params.name.clone();
        if !diffs.is_empty() {
            let n = diffs.len();
            d.push(' ');
            d.push_str(&diffs.into_iter().take(3).collect::<Vec<_>>().join(" "));
            if n > 3 {
                d.push_str(" …");
            }
        }
        d
    }

    /// Takes what the engine sent since the last frame.
    pub fn drain_updates(&mut self) {
        let mut reset = false;
        for u in self.backend.poll() {
            match u {
                Update::Reset {
                    trace,
                    summary,
                    params,
                } => {
                    self.made = engine::MadeWith::new(*params);
                    self.trace = *trace;
                    self.summary = summary.map(|s| *s);
                    reset = true;
                    #[cfg(not(target_arch = "wasm32"))]
                    if self.stream.streamer.is_some() {
                        self.stream.pending = Some(Instant::now());
                    }
                }
                Update::Append(samples) => {
                    #[cfg(not(target_arch = "wasm32"))]
                    if let (Some(s), None) = (&mut self.stream.streamer, self.stream.pending) {
                        s.send(StreamMsg::Samples(samples.clone()));
                    }
                    self.trace.extend(&samples);
                    reset = true;
                }
                Update::Params { t_s, params } => self.made.push(t_s, *params),
                Update::Status(s) => self.status = s,
            }
        }
        if reset {
            // The live view keeps a bounded window too.
            if self.run_mode == RunMode::Live {
                let dt = self.params.run.sample_interval_s;
                let keep = (engine::LIVE_WINDOW_S / dt).ceil() as usize;
                if self.trace.len() > 2 * keep {
                    self.trace.drop_front(self.trace.len() - keep);
                }
                if let Some(&t0) = self.trace.t_s.first() {
                    self.made.drop_before(t0);
                }
            }
            // Stages are shown for a finished start-up, and come with its summary.
            self.stages = self.summary.as_ref().map(|s| s.stages);
        }
        #[cfg(not(target_arch = "wasm32"))]
        self.stream_if_settled();
    }

    /// A new run goes to Rerun as a recording of its own: at once when live (its samples
    /// follow), once the knobs rest when transient.
    #[cfg(not(target_arch = "wasm32"))]
    fn stream_if_settled(&mut self) {
        let settle = if self.run_mode == RunMode::Live {
            Duration::ZERO
        } else {
            STREAM_SETTLE
        };
        if self.stream.pending.is_some_and(|t| t.elapsed() >= settle) {
            self.stream.pending = None;
            let msg = self.begin_msg();
            if let Some(s) = &mut self.stream.streamer {
                s.send(msg);
            }
        }
    }

    // --- the UI ------------------------------------------------------------------------------

    /// The preset lists: the drive's presets, and the circuits of elements.
    fn preset_choice_ui(&mut self, ui: &mut egui::Ui) {
        let mut chosen = None;
        let open = self.preset.clone();
        let list = |ui: &mut egui::Ui, label: &str, shown: String, names: &[(&str, &str)]| {
            let mut chosen = None;
            let combo = egui::ComboBox::from_label(label)
                .selected_text(shown)
                .width(170.0)
                .show_ui(ui, |ui| {
                    for (name, _) in names {
                        let item = ui.selectable_label(open == *name, *name);
                        // Only where it can be clicked: the list scrolls.
                        let shown = item.rect.intersect(ui.clip_rect());
                        if shown.height() >= 0.5 * item.rect.height() {
                            probe::widget(ui.ctx(), || format!("preset:{name}"), shown);
                        }
                        if item.clicked() {
                            chosen = Some((*name).to_owned());
                        }
                    }
                });
            (combo.response.rect, chosen)
        };
        let circuit_open = self.circuits.open.is_some();
        let drive_text = if circuit_open {
            "—".to_owned()
        } else {
            open.clone()
        };
        let (rect, c) = list(ui, "Preset", drive_text, SHIPPED_PRESETS);
        probe::widget(ui.ctx(), || "preset".to_owned(), rect);
        chosen = chosen.or(c);
        let circuit_text = if circuit_open {
            open.clone()
        } else {
            "—".to_owned()
        };
        let (rect, c) = list(ui, "Circuit", circuit_text, SHIPPED_CIRCUITS);
        probe::widget(ui.ctx(), || "circuit".to_owned(), rect);
        chosen = chosen.or(c);
        if let Some(name) = chosen
            && let Err(e) = self.load_preset(&name)
        {
            self.problem = Some(controls::Problem::from(&e));
        }
    }

    /// The toolbar's start, the drive's and a circuit's: the name, the preset lists, Open…,
    /// Save as… (`save_hover` saying what it writes) and, in a browser, Save CSV….
    fn presets_and_files_ui(&mut self, ui: &mut egui::Ui, save_hover: &str) {
        ui.label(RichText::new("hydrodrive").strong().size(16.0));
        ui.separator();
        self.preset_choice_ui(ui);
        let ctx = ui.ctx().clone();
        if file_button(ui, "Open…", "Load a preset TOML file") {
            self.file_action(DialogKind::OpenPreset, &ctx);
        }
        if file_button(ui, "Save as…", save_hover) {
            self.file_action(DialogKind::SavePreset, &ctx);
        }
        #[cfg(target_arch = "wasm32")]
        if file_button(
            ui,
            "Save CSV…",
            "Download the run on the plots as CSV (the columns of `hydrodrive run --csv`)",
        ) {
            self.file_action(DialogKind::SaveCsv, &ctx);
        }
    }

    /// The toolbar while a circuit is open: what applies to a circuit, the rest off with why.
    fn circuit_toolbar_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            self.presets_and_files_ui(ui, "Write the circuit with the current knobs as a preset TOML file");
            ui.separator();
            let mut live = false;
            ui.add_enabled(false, egui::Checkbox::new(&mut live, "Live"))
                .on_disabled_hover_text(CIRCUIT_TRANSIENT_ONLY);
            ui.label("Transient").on_hover_text("Every change recomputes the whole run from t = 0, so dragging a knob sweeps the curves.");
            ui.separator();
            views::view_buttons_ui(ui, &mut self.view, CIRCUIT_VIEWS);
            ui.separator();
            let pin = ui.button("Pin").on_hover_text("Keep the current run on the plots for comparison (with other runs of this circuit, or another circuit's on the signals they share)");
            probe::widget(ui.ctx(), || "button:Pin".to_owned(), pin.rect);
            if pin.clicked() {
                self.pin_circuit();
            }
        });
    }

    fn toolbar_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            self.presets_and_files_ui(ui, "Write the current parameters as a preset TOML file");
            let ctx = ui.ctx().clone();
            if file_button(ui, "Open measured…", "Draw a recording (CSV: t_s and any of p1_mpa, n2_rpm, …) over the plots, to fit the model to it") {
                self.file_action(DialogKind::OpenMeasured, &ctx);
            }
            let fit = ui.add_enabled(self.fit.measured.is_some(), egui::Button::new("Fit…"))
                .on_hover_text("Fit free parameters to the measured recording");
            probe::widget(ui.ctx(), || "button:Fit…".to_owned(), fit.rect);
            if fit.clicked() {
                self.fit.open = true;
            }
            ui.separator();
            let mut mode = self.run_mode;
            let live = ui.selectable_value(&mut mode, RunMode::Live, "Live")
                .on_hover_text("The plant runs in simulated time; a knob acts from the current instant, like on a running machine.");
            probe::widget(ui.ctx(), || "button:Live".to_owned(), live.rect);
            let transient = ui.selectable_value(&mut mode, RunMode::Transient, "Transient")
                .on_hover_text("Every change recomputes the whole start-up from t = 0, so dragging a knob sweeps the curves.");
            probe::widget(ui.ctx(), || "button:Transient".to_owned(), transient.rect);
            if mode != self.run_mode {
                self.set_run_mode(mode);
            }
            if self.run_mode == RunMode::Live {
                let mut rate = self.rate;
                egui::ComboBox::from_label("rate").selected_text(rate.label()).width(60.0).show_ui(ui, |ui| {
                    for r in Rate::ALL {
                        ui.selectable_value(&mut rate, r, r.label());
                    }
                });
                if rate != self.rate {
                    self.rate = rate;
                    self.backend.send(Command::SetRate(rate));
                }
                let pause_label = if self.paused { "Run" } else { "Pause" };
                if ui.button(pause_label).clicked() {
                    self.paused = !self.paused;
                    self.backend.send(Command::SetPaused(self.paused));
                }
                if ui.add_enabled(self.paused, egui::Button::new("Step")).on_hover_text("Advance 10 ms of simulated time").clicked() {
                    self.backend.send(Command::Step(0.01));
                }
            }
            if self.run_mode == RunMode::Transient {
                ui.selectable_value(&mut self.plots.zoom_start_up, false, "Whole run");
                ui.selectable_value(&mut self.plots.zoom_start_up, true, "Start-up 0–60 ms")
                    .on_hover_text("The first 60 ms: the pressure overshoot while the valve's spool still covers its port");
            }
            ui.separator();
            views::view_buttons_ui(ui, &mut self.view, DRIVE_VIEWS);
            ui.separator();
            if ui.button("Restart").on_hover_text("Back to t = 0 with the current knobs").clicked() {
                self.backend.send(Command::Restart);
            }
            ui.separator();
            let pin = ui.button("Pin").on_hover_text("Keep the current run on the plots for comparison");
            probe::widget(ui.ctx(), || "button:Pin".to_owned(), pin.rect);
            if pin.clicked() {
                self.pin_current();
            }
            ui.separator();
            #[cfg(target_arch = "wasm32")]
            {
                let mut off = false;
                ui.add_enabled(false, egui::Checkbox::new(&mut off, "Stream to Rerun"))
                    .on_disabled_hover_text(NO_RERUN_IN_BROWSER);
                ui.label(RichText::new("(not in a browser)").weak()).on_hover_text(NO_RERUN_IN_BROWSER);
            }
            #[cfg(not(target_arch = "wasm32"))]
            let mut on = self.stream.streamer.is_some();
            #[cfg(not(target_arch = "wasm32"))]
            if ui
                .checkbox(&mut on, "Stream to Rerun")
                .on_hover_text("Send every run to a Rerun viewer at the address on the right (one is started if none runs and `rerun` is on the PATH)")
                .changed()
            {
                self.set_streaming(on);
            }
            #[cfg(not(target_arch = "wasm32"))]
            ui.add_enabled(self.stream.streamer.is_none(), egui::TextEdit::singleline(&mut self.stream.url).desired_width(230.0))
                .on_hover_text("The viewer's address");
        });
    }

    fn summary_ui(&self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            let fmt_t = |t: Option<f64>| t.map_or_else(|| "—".to_owned(), |t| format!("{t:.3} s"));
            match (&self.summary, self.run_mode) {
                (Some(s), RunMode::Transient) => {
                    let item = |ui: &mut egui::Ui, name: &str, value: String, hover: &str| {
                        ui.label(RichText::new(name).weak()).on_hover_text(hover);
                        ui.label(RichText::new(value).strong().monospace());
                        ui.add_space(10.0);
                    };
                    item(ui, "peak p1", format!("{:.1} MPa at {:.4} s", s.peak_p1_mpa, s.peak_p1_time_s), "The start-up overshoot: the valve lags behind the rising pressure.");
                    item(ui, "t_close", fmt_t(s.stages.t_close_s), "The valve shuts for good: end of stage 2.");
                    item(ui, "t_steady", fmt_t(s.stages.t_steady_s), "n2 stays within ±2 % of its final value: end of stage 3.");
                    item(ui, "steady p1", format!("{} MPa", fixed(s.steady_p1_mpa.mean, 2)), "Mean over the last third of the run.");
                    item(ui, "M2", format!("{} N·m", fixed(s.steady_m2_nm.mean, 0)), "Steady motor torque.");
                    item(ui, "n2", format!("{} rpm", fixed(s.steady_n2_rpm.mean, 1)), "Steady motor speed.");
                    item(ui, "Q2", format!("{} l/min", fixed(s.steady_q2_lpm.mean, 1)), "Steady flow into the motor.");
                    item(ui, "p_crack", format!("{:.1} MPa", s.cracking_pressure_mpa), "The valve's cracking pressure (a pilot valve's setting).");
                    if let (Some(f), Some(z)) = (s.linearised.natural_frequency_hz, s.linearised.damping_ratio) {
                        item(ui, "f_n", format!("{f:.1} Hz ζ {z:.2}"), "Hydraulic natural frequency and damping ratio: the line's fluid spring (E/Vc) against the motor's inertia, from the drive linearised where the run ends. Less air or a bigger motor raise it; leakage and the valve damp it.");
                    }
                    item(ui, "valve heat", format!("{:.1} kJ ({:.0} %)", s.energy_kj.valve_loss, 100.0 * s.energy_kj.valve_loss / s.energy_kj.pump.max(f64::MIN_POSITIVE)), "Energy the safety valve burnt over the run, and its share of what the pump delivered.");
                }
                _ => {
                    let i = self.trace.len().saturating_sub(1);
                    if !self.trace.is_empty() {
                        ui.label(RichText::new("now").weak());
                        ui.label(
                            RichText::new(format!(
                                "p1 {} MPa   M2 {} N·m   n2 {} rpm   Q3 {} l/min   x {} mm",
                                fixed(self.trace.p1_pa[i] * 1e-6, 2),
                                fixed(self.trace.m2_nm[i], 0),
                                fixed(self.trace.n2_rpm(i), 1),
                                fixed(self.trace.q3_m3_s[i] * hydrodrive_core::trace::M3_S_TO_LPM, 1),
                                fixed(self.trace.valve_x_m[i] * 1e3, 2)
                            ))
                            .monospace()
                            .strong(),
                        );
                    }
                }
            }
        });
    }

    fn status_ui(&self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            painter_refusals_ui(ui);
            self.frame_rate_ui(ui);
            ui.label(format!("t = {:.3} s", self.status.t_s));
            match (
                self.run_mode,
                self.status.realtime_factor,
                self.status.compute_s,
            ) {
                (RunMode::Live, Some(f), _) if !self.paused => {
                    ui.label(format!("· {f:.2}× real time"));
                }
                (RunMode::Live, _, _) if self.paused => {
                    ui.label("· paused");
                }
                (RunMode::Transient, _, Some(c)) if !self.reproducible => {
                    ui.label(format!("· start-up computed in {:.1} ms", c * 1e3));
                }
                _ => {}
            }
            #[cfg(not(target_arch = "wasm32"))]
            if let Some(s) = &self.stream.streamer {
                ui.separator();
                ui.label(s.status_text());
            }
            if let Some(e) = &self.status.error {
                ui.label(
                    RichText::new(format!("Solver: {e}")).color(Color32::from_rgb(200, 40, 40)),
                );
            } else if let Some(p) = &self.problem {
                ui.label(
                    RichText::new(format!("Not applied: {}", p.message))
                        .color(Color32::from_rgb(200, 40, 40)),
                );
            }
        });
    }

    fn pins_ui(&mut self, ui: &mut egui::Ui) {
        let pins = self.pins.iter().map(|p| (p.label.as_str(), p.colour));
        if let Some(i) = pins_list_ui(ui, pins) {
            self.unpin(i);
        }
    }

    fn dialog_ui(&mut self, ctx: &egui::Context) {
        let Some(mut d) = self.files.dialog.take() else {
            return;
        };
        let mut keep = true;
        let title = match d.kind {
            DialogKind::SavePreset => "Save parameters as a preset",
            DialogKind::OpenPreset => "Open a preset file",
            DialogKind::OpenMeasured => "Open a measured recording",
            #[cfg(target_arch = "wasm32")]
            DialogKind::SaveCsv => "Save the run as CSV",
        };
        egui::Window::new(title)
            .collapsible(false)
            .resizable(false)
            .show(ctx, |ui| {
                let label = ui.label(if d.kind == DialogKind::OpenMeasured {
                    "Path of the CSV file (t_s and any of p1_mpa, m2_nm, n2_rpm, q1_lpm, …):"
                } else {
                    "Path of the TOML file:"
                });
                ui.text_edit_singleline(&mut d.path).labelled_by(label.id);
                if let Some(e) = &d.error {
                    ui.label(RichText::new(e).color(Color32::from_rgb(200, 40, 40)));
                }
                ui.horizontal(|ui| {
                    let ok = if d.kind == DialogKind::SavePreset {
                        "Save"
                    } else {
                        "Open"
                    };
                    if ui.button(ok).clicked() {
                        let result = match d.kind {
                            DialogKind::SavePreset => {
                                let text = self.preset_file().1;
                                write_atomically(std::path::Path::new(&d.path), |w| {
                                    w.write_all(text.as_bytes())
                                })
                                .map_err(|e| e.to_string())
                            }
                            DialogKind::OpenPreset => {
                                self.load_preset(&d.path.clone()).map_err(|e| e.to_string())
                            }
                            DialogKind::OpenMeasured => self.fit.load(&d.path),
                            // Not a dialog of the desktop's.
                            #[cfg(target_arch = "wasm32")]
                            DialogKind::SaveCsv => Ok(()),
                        };
                        match result {
                            Ok(()) => keep = false,
                            Err(e) => d.error = Some(e),
                        }
                    }
                    if ui.button("Cancel").clicked() {
                        keep = false;
                    }
                });
            });
        if keep {
            self.files.dialog = Some(d);
        }
    }

    /// The window while a circuit is open: its toolbar and key figures, its lesson, signal
    /// list, events and knobs on the left, its traces or schematic in the middle.
    fn circuit_panels_ui(&mut self, ui: &mut egui::Ui, style: &egui::Style) {
        if let Some(c) = &mut self.circuits.open {
            c.poll();
        }
        egui::Panel::top("toolbar")
            .frame(bare(egui::Frame::side_top_panel(style)))
            .show(ui, |ui| {
                self.circuit_toolbar_ui(ui);
                ui.separator();
                if let Some(c) = &self.circuits.open {
                    c.summary_ui(ui, self.reproducible);
                }
            });
        egui::Panel::bottom("status")
            .frame(bare(egui::Frame::side_top_panel(style)))
            .show(ui, |ui| ui.horizontal(|ui| self.circuit_status_ui(ui)));
        knobs_panel(style).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| self.circuit_knobs_ui(ui));
        });
        self.circuit_central_ui(ui, style);
    }

    /// The window's frame rate and CPU time a frame, for a status line (not in a reproducible
    /// window: the tests' pictures).
    fn frame_rate_ui(&self, ui: &mut egui::Ui) {
        if !self.reproducible {
            ui.label(format!(
                "{:.0} fps · {:.1} ms CPU",
                fps_of(self.frame.dt_s),
                self.frame.cpu_s * 1e3
            ))
            .on_hover_text("Frames per second of this window");
            ui.separator();
        }
    }

    /// A circuit's status line: the frame rate, what the painter refused, the run's span and
    /// steps or that it is computing, and a value not applied.
    fn circuit_status_ui(&self, ui: &mut egui::Ui) {
        self.frame_rate_ui(ui);
        painter_refusals_ui(ui);
        let Some(c) = &self.circuits.open else { return };
        if c.busy() {
            ui.label("computing the run…");
        } else if let Some(run) = &c.run {
            ui.label(format!(
                "t = 0 … {:.3} s · {} steps",
                run.summary.t_end_s, run.summary.stats.steps
            ));
        }
        if let Some(p) = c.problem() {
            ui.label(
                RichText::new(format!("Not applied: {p}")).color(Color32::from_rgb(200, 40, 40)),
            );
        }
    }

    /// A circuit's left panel: the pins, its lesson, the signal list, the events and the knobs.
    fn circuit_knobs_ui(&mut self, ui: &mut egui::Ui) {
        self.circuit_pins_ui(ui);
        let Some(c) = &mut self.circuits.open else {
            return;
        };
        lesson_header_ui(ui, &c.preset.lesson);
        egui::CollapsingHeader::new(RichText::new("Signals").strong())
            .id_salt("circuit-signals")
            .default_open(true)
            .show(ui, |ui| {
                c.signals_ui(ui);
            });
        egui::CollapsingHeader::new(RichText::new("Events").strong())
            .id_salt("circuit-events-header")
            .default_open(false)
            .show(ui, |ui| c.events_ui(ui));
        ui.separator();
        c.knobs_ui(ui);
    }

    /// A circuit's central panel: the view picked in the toolbar.
    fn circuit_central_ui(&mut self, ui: &mut egui::Ui, style: &egui::Style) {
        let view = self.view;
        let Some(c) = &mut self.circuits.open else {
            return;
        };
        egui::CentralPanel::default()
            .frame(bare(egui::Frame::central_panel(style)))
            .show(ui, |ui| {
                probe::widget(ui.ctx(), || "view".to_owned(), ui.max_rect());
                match view {
                    views::View::Schematic => c.schematic_ui(ui, &mut self.plots.scrub_t),
                    views::View::Energy => c.energy_ui(ui),
                    views::View::Sweep => {
                        let base = c.preset.clone();
                        c.sweep.ui(ui, &base);
                    }
                    views::View::Sensitivity => {
                        let base = c.preset.clone();
                        c.sensitivity.ui(ui, &base);
                    }
                    views::View::Spectrum => c.spectrum_ui(ui, &mut self.circuits.spectrum),
                    _ => {
                        self.plots.bounds = c.traces_ui(ui, self.render, &self.circuits.pins);
                    }
                }
            });
    }

    /// The drive's left panel: its lesson, the pins and the knobs.
    fn knobs_panel_ui(&mut self, ui: &mut egui::Ui, style: &egui::Style) {
        knobs_panel(style).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                lesson_header_ui(ui, &self.params.lesson);
                self.pins_ui(ui);
                let mut p = self.params.clone();
                if controls::controls_ui(ui, &mut p, &self.base, self.problem.as_ref()) {
                    self.apply_params(p);
                }
            });
        });
    }

    /// The drive's central panel: the view picked in the toolbar.
    fn central_ui(&mut self, ui: &mut egui::Ui, style: &egui::Style) {
        egui::CentralPanel::default()
            .frame(bare(egui::Frame::central_panel(style)))
            .show(ui, |ui| {
                probe::widget(ui.ctx(), || "view".to_owned(), ui.max_rect());
                let current_label = self.params.name.clone();
                let mut runs = vec![plots::Run {
                    label: &current_label,
                    trace: &self.trace,
                    colour: None,
                }];
                for pin in &self.pins {
                    runs.push(plots::Run {
                        label: &pin.label,
                        trace: &pin.trace,
                        colour: Some(pin.colour),
                    });
                }
                let x_range = match self.run_mode {
                    RunMode::Live => {
                        let t = self.trace.t_s.last().copied().unwrap_or(0.0);
                        Some(((t - LIVE_VIEW_S).max(0.0), t.max(LIVE_VIEW_S)))
                    }
                    RunMode::Transient if self.plots.zoom_start_up => Some((0.0, START_UP_VIEW_S)),
                    RunMode::Transient => None,
                };
                match self.view {
                    views::View::Traces => {
                        // A new kind of time axis (live window, start-up zoom, whole run) starts
                        // from its own bounds, not from the pan and zoom of the last one.
                        let axis = (self.run_mode, x_range.is_some());
                        let reset_view = self.plots.axis.is_some_and(|a| a != axis);
                        self.plots.axis = Some(axis);
                        self.plots.bounds = plots::traces_ui(
                            ui,
                            &runs,
                            self.fit.measured.as_ref().map(|(_, m)| m),
                            self.stages
                                .as_ref()
                                .filter(|_| self.run_mode == RunMode::Transient),
                            plots::TimeAxis {
                                x_range,
                                reset_view,
                            },
                            self.run_mode == RunMode::Live,
                            self.render,
                        );
                    }
                    views::View::Schematic => schematic::schematic_view_ui(
                        ui,
                        &self.trace,
                        self.made.last(),
                        self.run_mode == RunMode::Live,
                        &mut self.plots.scrub_t,
                    ),
                    views::View::Energy => {
                        views::energy_ui(ui, &self.trace, &self.made, self.summary.as_ref())
                    }
                    views::View::Spectrum => {
                        views::spectrum_ui(ui, &self.trace, self.made.last());
                    }
                    views::View::Sensitivity => {
                        if let Some(key) = self.sensitivity.ui(ui, &self.params) {
                            calibrate::focus_knob(ui.ctx(), key);
                        }
                    }
                    views::View::Sweep => {
                        if let Some(p) = self.sweep.ui(ui, &self.params) {
                            self.apply_params(p);
                            self.view = views::View::Traces;
                        }
                    }
                }
            });
    }

    /// What the drive's window and a circuit's share after their panels: the file dialog, the
    /// files a browser's picker read, a file's error, and the probe's values for a test of the
    /// page.
    fn files_and_probe_ui(&mut self, ctx: &egui::Context) {
        self.dialog_ui(ctx);
        #[cfg(target_arch = "wasm32")]
        self.open_picked_files();
        self.file_error_ui(ctx);
        if probe::on() {
            self.probe_values();
        }
    }

    /// The whole window.
    pub fn explorer_ui(&mut self, ui: &mut egui::Ui) {
        let _drawing = job::Drawing::begin();
        self.drain_updates();
        let dt = ui.ctx().input(|i| i.unstable_dt).max(1e-4);
        self.frame.dt_s = smoothed_frame_interval(self.frame.dt_s, dt);
        let ctx = ui.ctx().clone();
        // One coat for the whole window: the panels are not filled, the window is cleared to
        // the plots' colour ([`eframe::App::clear_color`]), and in a test harness, which
        // clears to transparent, one rectangle stands in for the clear.
        feathering_for(&ctx, self.view);
        let style = ctx.global_style();
        if self.reproducible {
            ui.painter()
                .rect_filled(ctx.content_rect(), 0.0, style.visuals.extreme_bg_color);
        }
        if self.circuits.open.is_some() {
            self.circuit_panels_ui(ui, &style);
            self.files_and_probe_ui(&ctx);
            // An inline run (the web page) is made at the next frame, which nothing else would
            // ask for; tests step their frames themselves.
            if !self.reproducible && self.circuits.open.as_ref().is_some_and(|c| c.busy()) {
                ctx.request_repaint();
            }
            return;
        }
        egui::Panel::top("toolbar")
            .frame(bare(egui::Frame::side_top_panel(&style)))
            .show(ui, |ui| {
                self.toolbar_ui(ui);
                ui.separator();
                self.summary_ui(ui);
            });
        egui::Panel::bottom("status")
            .frame(bare(egui::Frame::side_top_panel(&style)))
            .show(ui, |ui| self.status_ui(ui));
        self.knobs_panel_ui(ui, &style);
        self.central_ui(ui, &style);
        self.files_and_probe_ui(&ctx);
        if let Some(p) = self.fit.window_ui(&ctx, &self.params) {
            self.apply_params(p);
        }
        if self.run_mode == RunMode::Live && !self.paused {
            ctx.request_repaint();
        } else if self.streaming() {
            ctx.request_repaint_after(Duration::from_millis(200));
        }
        // An inline engine in a real window (the web page) computes a changed start-up at the
        // next frame, which nothing else would ask for; tests step their frames themselves.
        if !self.reproducible && self.backend.has_pending_work() {
            ctx.request_repaint();
        }
    }
}

fn default_settings() -> Settings {
    let params = Params::shipped(DEFAULT_PRESET)
        .and_then(Result::ok)
        .unwrap_or_default();
    Settings {
        preset: DEFAULT_PRESET.to_owned(),
        params,
        run_mode: RunMode::Transient,
        rate: Rate::RealTime,
        circuit: None,
        hidden_signals: BTreeMap::new(),
    }
}

/// The default preset always builds an engine (a test checks it); this is the fallback's fallback.
fn unreachable_engine() -> Engine {
    match Engine::new(Params::default(), RunMode::Transient) {
        Ok(e) => e,
        Err(e) => panic!("the built-in defaults are invalid: {e}"),
    }
}

impl eframe::App for ExplorerApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        if let Some(cpu) = frame.info().cpu_usage {
            self.frame.cpu_s = if self.frame.cpu_s > 0.0 {
                0.9 * self.frame.cpu_s + 0.1 * cpu
            } else {
                cpu
            };
        }
        self.explorer_ui(ui);
    }

    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        visuals.extreme_bg_color.to_normalized_gamma_f32()
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.keep_hidden_signals();
        let s = Settings {
            params: self.params.clone(),
            preset: self.preset.clone(),
            run_mode: self.run_mode,
            rate: self.rate,
            circuit: self.circuits.open.as_ref().map(|c| c.preset.to_toml()),
            hidden_signals: self.circuits.hidden_signals.clone(),
        };
        eframe::set_value(storage, STORAGE_KEY, &s);
    }
}

/// The running mean of the frame interval [s] after one more frame `dt` apart. The mean of the
/// intervals, not of their inverses: a few very short frames (a second pass, a frame the
/// renderer drops) would otherwise read as a high rate. A gap of over half a second is an idle
/// window waiting for input, not a frame: the mean starts afresh with the next frame.
fn smoothed_frame_interval(mean_s: f32, dt_s: f32) -> f32 {
    if dt_s > 0.5 {
        0.0
    } else if mean_s <= 0.0 {
        dt_s
    } else {
        0.9 * mean_s + 0.1 * dt_s
    }
}

/// Frames per second from a mean frame interval (0 before the first frame).
fn fps_of(frame_dt_s: f32) -> f32 {
    if frame_dt_s > 0.0 {
        1.0 / frame_dt_s
    } else {
        0.0
    }
}

/// The window's title.
pub const TITLE: &str = "hydrodrive — hydraulic drive transients";

/// Why the explorer's window could not open.
#[cfg(not(target_arch = "wasm32"))]
#[derive(Debug, thiserror::Error)]
pub enum ExplorerError {
    #[error(
        "no display to open the explorer on (neither DISPLAY nor WAYLAND_DISPLAY is set); run headless with `hydrodrive run --preset paper-160-ideal`"
    )]
    NoDisplay,
    #[error("cannot open the explorer window: {0}; run headless with `hydrodrive run`")]
    Window(#[from] eframe::Error),
}

/// Opens the explorer window. Without a display it says so in one line (the error).
#[cfg(not(target_arch = "wasm32"))]
pub fn run_explorer(preset: Option<String>, live: bool) -> Result<(), ExplorerError> {
    #[cfg(target_os = "linux")]
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        return Err(ExplorerError::NoDisplay);
    }
    let icon = eframe::icon_data::from_png_bytes(include_bytes!("../../assets/icon.png")).ok();
    let mut viewport = egui::ViewportBuilder::default()
        .with_title(TITLE)
        .with_inner_size([1400.0, 900.0])
        .with_min_inner_size([900.0, 600.0]);
    if let Some(icon) = icon {
        viewport = viewport.with_icon(icon);
    }
    let options = eframe::NativeOptions {
        viewport,
        ..Default::default()
    };
    eframe::run_native(
        "hydrodrive",
        options,
        Box::new(move |cc| Ok(Box::new(ExplorerApp::new(cc, preset.as_deref(), live)))),
    )
    .map_err(ExplorerError::from)
}

/// A toolbar button that reads or writes a file, with `hover` saying what it does (in a browser,
/// through its file picker or downloads). Whether it was clicked.
/// The pinned runs as a list (`(label, colour)` each), each with a remove button; nothing when
/// there are none. Returns the one whose button was pressed.
fn pins_list_ui<'a>(
    ui: &mut egui::Ui,
    pins: impl ExactSizeIterator<Item = (&'a str, Color32)>,
) -> Option<usize> {
    if pins.len() == 0 {
        return None;
    }
    ui.label(RichText::new("Pinned runs").strong());
    let mut remove = None;
    for (i, (label, colour)) in pins.enumerate() {
        ui.horizontal(|ui| {
            let (rect, _) = ui.allocate_exact_size(egui::vec2(12.0, 12.0), egui::Sense::hover());
            ui.painter().rect_filled(rect, 2.0, colour);
            ui.label(label);
            if ui
                .small_button("remove")
                .on_hover_text("Remove this pin")
                .clicked()
            {
                remove = Some(i);
            }
        });
    }
    ui.separator();
    remove
}

/// A panel's frame unfilled: the window is cleared once to the plots' colour, so that a
/// software renderer pays for one coat.
fn bare(frame: egui::Frame) -> egui::Frame {
    frame.fill(Color32::TRANSPARENT)
}

/// The left panel of the knobs, the drive's or a circuit's.
fn knobs_panel(style: &egui::Style) -> egui::Panel {
    egui::Panel::left("knobs")
        .frame(bare(egui::Frame::side_top_panel(style)))
        .resizable(true)
        .default_size(330.0)
}

/// A preset's lesson at the top of the left panel, open, with a separator under it; nothing
/// without a lesson.
fn lesson_header_ui(ui: &mut egui::Ui, lesson: &str) {
    if lesson.is_empty() {
        return;
    }
    let header = egui::CollapsingHeader::new("Lesson")
        .default_open(true)
        .show(ui, |ui| views::lesson_ui(ui, lesson));
    probe::widget(
        ui.ctx(),
        || "lesson".to_owned(),
        header.header_response.rect,
    );
    ui.separator();
}

/// What the software renderer's painter could not draw in the last frame, in red, if anything.
fn painter_refusals_ui(ui: &mut egui::Ui) {
    #[cfg(not(target_arch = "wasm32"))]
    {
        let refused = painter::refused(ui.ctx());
        if !refused.is_empty() {
            ui.label(
                RichText::new(format!(
                    "The software renderer cannot draw {} thing(s) here (red boxes; see stderr)",
                    refused.len()
                ))
                .color(Color32::from_rgb(220, 40, 40)),
            )
            .on_hover_text(refused.join("\n"));
            ui.separator();
        }
    }
    #[cfg(target_arch = "wasm32")]
    let _ = ui;
}

fn file_button(ui: &mut egui::Ui, text: &str, hover: &str) -> bool {
    let hover = if cfg!(target_arch = "wasm32") {
        format!("{hover}: in a browser through its file picker, or as a download")
    } else {
        hover.to_owned()
    };
    let r = ui.button(text).on_hover_text(hover);
    probe::widget(ui.ctx(), || format!("button:{text}"), r.rect);
    r.clicked()
}

/// The look on a software renderer (Mesa's lavapipe on a machine without a GPU): square corners,
/// and no feathering in the Traces view (see [`feathering_for`]). A rounded widget is about a
/// hundred thin triangles and feathering rings every edge with more; a CPU rasterises each of
/// them (ARCHITECTURE.md, bench/README.md). On a GPU egui's own look stays.
pub fn software_renderer_style(ctx: &egui::Context) {
    ctx.data_mut(|d| d.insert_temp(software_look_id(), true));
    ctx.all_styles_mut(|s| {
        let square = egui::CornerRadius::ZERO;
        let w = &mut s.visuals.widgets;
        for state in [
            &mut w.noninteractive,
            &mut w.inactive,
            &mut w.hovered,
            &mut w.active,
            &mut w.open,
        ] {
            state.corner_radius = square;
        }
        s.visuals.window_corner_radius = square;
        s.visuals.menu_corner_radius = square;
    });
}

fn software_look_id() -> egui::Id {
    egui::Id::unique("hydrodrive-software-look")
}

/// Feathering for `view` under the software renderer's look: off in the Traces view, whose
/// curves are all drawn anti-aliased by the canvas (what egui still draws there is text,
/// rectangles and straight rules), on elsewhere, where egui's own thin lines (the sweep and
/// spectrum plots, the schematic) would break into dots without it.
fn feathering_for(ctx: &egui::Context, view: views::View) {
    if ctx.data(|d| d.get_temp::<bool>(software_look_id()).unwrap_or(false)) {
        let feathering = view != views::View::Traces;
        if ctx.tessellation_options(|t| t.feathering) != feathering {
            ctx.tessellation_options_mut(|t| t.feathering = feathering);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{fps_of, smoothed_frame_interval};

    #[test]
    fn the_frame_rate_counts_intervals_not_their_inverses() {
        // Frames 5 ms and 95 ms apart, by turns: 20 a second, not the ~105 a mean of 1/dt says.
        let mut mean = 0.0;
        for k in 0..400 {
            mean = smoothed_frame_interval(mean, if k % 2 == 0 { 0.005 } else { 0.095 });
        }
        let fps = fps_of(mean);
        assert!((fps - 20.0).abs() < 1.5, "{fps}");
        // A window idle for 3 s and then drawn at 60 fps reads 60 at once, not a fraction.
        let mut mean = smoothed_frame_interval(mean, 3.0);
        for _ in 0..3 {
            mean = smoothed_frame_interval(mean, 1.0 / 60.0);
        }
        assert!((fps_of(mean) - 60.0).abs() < 0.5, "{}", fps_of(mean));
        assert!(fps_of(0.0).abs() < f32::EPSILON, "no frame yet reads 0 fps");
    }
}
