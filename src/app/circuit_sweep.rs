//! A circuit's Sweep view: one of its keys over a range (the key's own sweep span to start
//! with), a run per value made in the background as the drive's sweeps are (`job.rs`: a thread
//! whose parallel parts run on the jobs' pool, or passes between a browser's frames), and a
//! figure of the circuit (`circuit::figures`: a node's peak, a signal's end value, an element's
//! energy) drawn against the key.

use super::job::{Job, JobFailed};
use eframe::egui::{self, RichText};
use hydrodrive_core::circuit::figures::CircuitFigure;
use hydrodrive_core::circuit::preset::NumericKey;
use hydrodrive_core::circuit::sim::{CircuitSimulation, CircuitSummary};
use hydrodrive_core::circuit::{Circuit, CircuitPreset};

/// One point of a circuit's sweep: the key's value and the run's summary (`None`: refused or
/// stopped).
#[derive(Clone)]
pub struct Point {
    pub x: f64,
    pub summary: Option<CircuitSummary>,
}

/// The view's setup, its job and its result.
pub struct CircuitSweep {
    /// The key swept, as `numeric_keys` names it.
    pub key: String,
    pub from: f64,
    pub to: f64,
    pub count: usize,
    /// The figure drawn, by its key (`peak_p2_mpa`).
    pub figure: String,
    job: super::job::Tracked<Vec<Point>>,
    /// The points of the last sweep that ended, in the key's order.
    pub points: Vec<Point>,
    /// The circuit's figures when the points were made, to pick from.
    figures: Vec<CircuitFigure>,
    pub error: Option<String>,
}

impl CircuitSweep {
    /// The setup for `preset`: its first key with a sweep span, over that span, 7 runs; its
    /// first node's peak.
    pub fn for_preset(preset: &CircuitPreset) -> Self {
        let first = preset
            .numeric_fields()
            .into_iter()
            .find_map(|(k, _)| k.sweep.map(|(a, b)| (k.key, a, b)));
        let (key, from, to) = first.unwrap_or_else(|| (String::new(), 0.0, 1.0));
        Self {
            key,
            from,
            to,
            count: 7,
            figure: String::new(),
            job: None,
            points: Vec::new(),
            figures: Vec::new(),
            error: None,
        }
    }

    /// Whether a sweep is running.
    pub fn running(&self) -> bool {
        self.job.is_some()
    }

    /// Starts the sweep from `base` (the circuit with the knobs' values).
    pub fn start(&mut self, base: &CircuitPreset) {
        self.error = None;
        let n = self.count.clamp(2, 200);
        let values: Vec<f64> = (0..n)
            .map(|i| self.from + (self.to - self.from) * i as f64 / (n - 1) as f64)
            .collect();
        let mut planned = Vec::with_capacity(n);
        for x in &values {
            let mut p = base.clone();
            let label = format!("the sweep's {}={x}", self.key);
            let built = p
                .set_number(&self.key, *x, &label)
                .and_then(|()| Circuit::build(&p, &label));
            match built {
                Ok(c) => planned.push((*x, c)),
                Err(e) => {
                    self.error = Some(e.to_string());
                    return;
                }
            }
        }
        if let Some((_, c)) = planned.first() {
            self.figures = CircuitFigure::all(c);
            if !self.figures.iter().any(|f| f.key() == self.figure) {
                self.figure = CircuitFigure::defaults(c)
                    .first()
                    .map(|f| f.key().to_owned())
                    .unwrap_or_default();
            }
        }
        let job = Job::spawn(move |runs, done, _| {
            super::job::each_run(runs, done, &planned, |(x, c)| Point {
                x: *x,
                summary: CircuitSimulation::run(c.clone())
                    .ok()
                    .map(|s| CircuitSummary::of(&s)),
            })
        });
        self.points.clear();
        self.job = Some((job, n));
    }

    /// Collects a finished sweep; returns the progress `(done, total)` of a running one.
    pub fn poll(&mut self) -> Option<(usize, usize)> {
        match super::job::poll(&mut self.job)? {
            Err(progress) => return Some(progress),
            Ok(Ok(points)) => self.points = points,
            Ok(Err(JobFailed)) => self.error = Some("the sweep's work stopped".to_owned()),
        }
        None
    }

    /// The view: the key, its range and the number of runs, the button, the figure, the plot.
    pub fn ui(&mut self, ui: &mut egui::Ui, base: &CircuitPreset) {
        let progress = self.poll();
        let keys: Vec<_> = base.numeric_fields();
        ui.horizontal_wrapped(|ui| self.setup_ui(ui, progress, base, &keys));
        if let Some(e) = &self.error {
            ui.label(RichText::new(e).color(egui::Color32::from_rgb(200, 40, 40)));
        }
        if self.points.is_empty() {
            ui.label(
                RichText::new("No sweep yet: pick a key and its range, then Run sweep.").weak(),
            );
            return;
        }
        self.figure_ui(ui, &unit_of(&keys, &self.key));
    }

    /// The setup's row: the key varied (one of `keys`, the circuit's numeric keys, the run's
    /// not offered), its range and the number of runs, and the button that starts the sweep on
    /// `base`; a running sweep's `progress`.
    fn setup_ui(
        &mut self,
        ui: &mut egui::Ui,
        progress: Option<(usize, usize)>,
        base: &CircuitPreset,
        keys: &[(NumericKey, f64)],
    ) {
        let label = ui.label("vary");
        let mut picked = self.key.clone();
        egui::ComboBox::from_id_salt("circuit-sweep-key")
            .selected_text(picked.clone())
            .height(400.0)
            .show_ui(ui, |ui| {
                for (k, _) in keys.iter().filter(|(k, _)| !k.key.starts_with("run.")) {
                    ui.selectable_value(&mut picked, k.key.clone(), &k.key)
                        .on_hover_text(k.help);
                }
            })
            .response
            .labelled_by(label.id);
        if picked != self.key {
            if let Some((k, v)) = keys.iter().find(|(k, _)| k.key == picked) {
                (self.from, self.to) = k.sweep.unwrap_or((0.5 * v, 1.5 * v));
            }
            self.key = picked;
        }
        let unit = unit_of(keys, &self.key);
        let (speed_from, speed_to) = (self.from.abs() * 0.01 + 1e-3, self.to.abs() * 0.01 + 1e-3);
        let label = ui.label("from");
        ui.add(
            egui::DragValue::new(&mut self.from)
                .speed(speed_from)
                .suffix(&unit),
        )
        .labelled_by(label.id);
        let label = ui.label("to");
        ui.add(
            egui::DragValue::new(&mut self.to)
                .speed(speed_to)
                .suffix(&unit),
        )
        .labelled_by(label.id);
        let label = ui.label("runs");
        ui.add(egui::DragValue::new(&mut self.count).range(2..=200))
            .labelled_by(label.id);
        let text = format!("Run sweep ({} runs)", self.count.clamp(2, 200));
        if ui
            .add_enabled(progress.is_none(), egui::Button::new(text))
            .on_hover_text("A run of the circuit at each value, in the background")
            .clicked()
        {
            self.start(base);
        }
        if let Some((done, total)) = progress {
            super::job::busy(ui);
            ui.label(format!("{done} of {total} runs"));
            super::job::repaint_while_running(ui.ctx(), std::time::Duration::from_millis(50));
        }
    }

    /// The figure's choice and its plot against the key (in `unit`), the runs that have none
    /// said and left out.
    fn figure_ui(&mut self, ui: &mut egui::Ui, unit: &str) {
        ui.horizontal(|ui| {
            let label = ui.label("figure");
            egui::ComboBox::from_id_salt("circuit-sweep-figure")
                .selected_text(self.figure.clone())
                .height(400.0)
                .show_ui(ui, |ui| {
                    for f in &self.figures {
                        ui.selectable_value(&mut self.figure, f.key().to_owned(), f.label());
                    }
                })
                .response
                .labelled_by(label.id);
        });
        let Some(figure) = self.figures.iter().find(|f| f.key() == self.figure) else {
            return;
        };
        let pts: Vec<[f64; 2]> = self
            .points
            .iter()
            .filter_map(|p| Some([p.x, figure.of(p.summary.as_ref()?)?]))
            .collect();
        let refused = self.points.len() - pts.len();
        if refused > 0 {
            ui.label(format!(
                "{refused} of the runs stopped or were refused: left out"
            ));
        }
        let x_label = format!("{} [{}]", self.key, unit.trim());
        egui_plot::Plot::new("circuit-sweep-plot")
            .x_axis_label(x_label)
            .y_axis_label(format!("{} [{}]", figure.key(), figure.unit()))
            .allow_scroll(false)
            .show(ui, |pu| {
                pu.line(
                    egui_plot::Line::new(figure.label(), egui_plot::PlotPoints::from(pts.clone()))
                        .color(super::circuit_view::PALETTE[0])
                        .width(1.5),
                );
                pu.points(
                    egui_plot::Points::new(figure.label(), egui_plot::PlotPoints::from(pts))
                        .radius(3.0)
                        .color(super::circuit_view::PALETTE[0]),
                );
            });
    }
}

/// The unit suffix of `key` among `keys` (`" m"`), empty for one not there.
fn unit_of(keys: &[(NumericKey, f64)], key: &str) -> String {
    keys.iter()
        .find(|(k, _)| k.key == key)
        .map_or(String::new(), |(k, _)| k.unit.suffix())
}
