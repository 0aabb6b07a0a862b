//! Sweeps in the explorer: one or two parameters over ranges, run in the background on all
//! cores with progress, shown as a curve family (one curve per value of the second parameter);
//! a click on a point loads that run into the explorer.

use super::job::Job;
use eframe::egui::{self, Color32, RichText};
use egui_plot::{Legend, Line, Plot, PlotPoints, Points};
use hydrodrive_core::params::table::{self, Row};
use hydrodrive_core::params::{Params, PresetSource};
use hydrodrive_core::summary::Summary;
use hydrodrive_core::sweep::{Variation, plan};
use std::sync::LazyLock;

/// The parameters a sweep can vary: the parameter table's rows with a sweep range.
static KEYS: LazyLock<Vec<&'static Row>> = LazyLock::new(|| table::sweep_rows().collect());

/// Where `key` is in [`KEYS`] (the first key if it is not offered).
fn key_index(key: &str) -> usize {
    KEYS.iter().position(|r| r.key == key).unwrap_or(0)
}

/// The range a sweep over the `i`-th key starts from.
fn default_range(i: usize) -> (f64, f64) {
    KEYS[i].sweep.unwrap_or((0.0, 1.0))
}

/// What a sweep's points show.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Metric {
    PeakP1,
    PeakTime,
    TClose,
    SteadyN2,
    ValveHeat,
}

impl Metric {
    const ALL: [Self; 5] = [
        Self::PeakP1,
        Self::PeakTime,
        Self::TClose,
        Self::SteadyN2,
        Self::ValveHeat,
    ];
    fn label(self) -> &'static str {
        match self {
            Self::PeakP1 => "peak p1 [MPa]",
            Self::PeakTime => "time of the peak [s]",
            Self::TClose => "t_close [s]",
            Self::SteadyN2 => "steady n2 [rpm]",
            Self::ValveHeat => "valve heat [kJ]",
        }
    }
    fn of(self, s: &Summary) -> Option<f64> {
        match self {
            Self::PeakP1 => Some(s.peak_p1_mpa),
            Self::PeakTime => Some(s.peak_p1_time_s),
            Self::TClose => s.stages.t_close_s,
            Self::SteadyN2 => Some(s.steady_n2_rpm.mean),
            Self::ValveHeat => Some(s.energy_kj.valve_loss),
        }
    }
}

/// One finished point: the two varied values, its parameters and how it went.
#[derive(Clone)]
pub struct Point {
    pub x: f64,
    pub series: f64,
    pub params: Params,
    pub summary: Option<Summary>,
}

/// The sweep panel's state.
pub struct SweepPanel {
    key: usize,
    from: f64,
    to: f64,
    count: usize,
    /// The second parameter, if any.
    key2: Option<usize>,
    from2: f64,
    to2: f64,
    count2: usize,
    metric: Metric,
    job: super::job::Tracked<Vec<Point>>,
    pub points: Vec<Point>,
    pub error: Option<String>,
    /// Where the result plot drew last: plot coordinates to screen points.
    pub transform: Option<egui_plot::PlotTransform>,
}

impl Default for SweepPanel {
    fn default() -> Self {
        Self {
            key: key_index("fluid.air_content_pct"),
            from: default_range(key_index("fluid.air_content_pct")).0,
            to: default_range(key_index("fluid.air_content_pct")).1,
            count: 11,
            key2: Some(key_index("motor.displacement_cm3")),
            from2: default_range(key_index("motor.displacement_cm3")).0,
            to2: default_range(key_index("motor.displacement_cm3")).1,
            count2: 3,
            metric: Metric::PeakTime,
            job: None,
            points: Vec::new(),
            error: None,
            transform: None,
        }
    }
}

fn values(from: f64, to: f64, count: usize) -> String {
    format!("{from}:{to}:{}", count.max(1))
}

impl SweepPanel {
    /// The value a point shows on the plot.
    pub fn metric_of(&self, p: &Point) -> Option<f64> {
        self.metric.of(p.summary.as_ref()?)
    }

    /// Whether a sweep is running.
    pub fn running(&self) -> bool {
        self.job.is_some()
    }

    /// Starts the sweep on `base` (the explorer's current parameters) in the background.
    pub fn start(&mut self, base: &Params) {
        self.error = None;
        let source = PresetSource {
            label: format!("the explorer's parameters ({})", base.name),
            text: base.to_toml(),
        };
        let mut vary = vec![format!(
            "{}={}",
            KEYS[self.key].key,
            values(self.from, self.to, self.count)
        )];
        if let Some(k2) = self.key2.filter(|k| *k != self.key) {
            vary.push(format!(
                "{}={}",
                KEYS[k2].key,
                values(self.from2, self.to2, self.count2)
            ));
        }
        let planned = vary
            .iter()
            .map(|v| Variation::parse(v))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| e.to_string())
            .and_then(|v| plan(&source, &[], &v).map_err(|e| e.to_string()));
        let planned = match planned {
            Ok(p) => p,
            Err(e) => {
                self.error = Some(e);
                return;
            }
        };
        let (k1, k2) = (KEYS[self.key].key, self.key2.map(|k| KEYS[k].key));
        let total = planned.len();
        let job = Job::spawn(move |runs, done, _| {
            super::job::each_run(runs, done, &planned, |(_, params)| Point {
                x: params.value(k1).unwrap_or(f64::NAN),
                series: k2.and_then(|k| params.value(k)).unwrap_or(0.0),
                summary: Summary::run(params.clone()).ok(),
                params: params.clone(),
            })
        });
        self.points.clear();
        self.job = Some((job, total));
    }

    /// Collects a finished sweep; returns the progress `(done, total)` of a running one.
    pub fn poll(&mut self) -> Option<(usize, usize)> {
        match super::job::poll(&mut self.job)? {
            Err(progress) => return Some(progress),
            Ok(Ok(points)) => self.points = points,
            Ok(Err(_)) => self.error = Some("the sweep's thread failed".to_owned()),
        }
        None
    }

    /// The panel; returns the parameters of a clicked point, to load into the explorer.
    pub fn ui(&mut self, ui: &mut egui::Ui, base: &Params) -> Option<Params> {
        let progress = self.poll();
        egui::Grid::new("sweep-setup")
            .num_columns(5)
            .show(ui, |ui| self.setup_ui(ui, progress.is_none(), base));
        if let Some((done, total)) = progress {
            ui.add(
                egui::ProgressBar::new(done as f32 / total.max(1) as f32)
                    .text(format!("{done} of {total} runs")),
            );
            super::job::repaint_while_running(ui.ctx(), std::time::Duration::from_millis(50));
        }
        if let Some(e) = &self.error {
            ui.label(RichText::new(e).color(Color32::from_rgb(200, 40, 40)));
        }
        if self.points.is_empty() {
            return None;
        }
        ui.label("Click a point to load that run into the explorer.");
        self.result_ui(ui)
    }

    /// The setup's rows: the key varied, its range and points; the second key's, with its
    /// curves; what the points show, and the button that starts the sweep on `base` (`idle`:
    /// none is running).
    fn setup_ui(&mut self, ui: &mut egui::Ui, idle: bool, base: &Params) {
        let pick = |ui: &mut egui::Ui, id: &str, key: &mut usize| {
            egui::ComboBox::from_id_salt(id)
                .selected_text(KEYS[*key].axis_label())
                .show_ui(ui, |ui| {
                    for (i, k) in KEYS.iter().enumerate() {
                        ui.selectable_value(key, i, k.axis_label());
                    }
                });
        };
        ui.label("vary");
        let before = self.key;
        pick(ui, "sweep-key", &mut self.key);
        if self.key != before {
            (self.from, self.to) = default_range(self.key);
        }
        ui.add(egui::DragValue::new(&mut self.from).prefix("from "));
        ui.add(egui::DragValue::new(&mut self.to).prefix("to "));
        ui.add(
            egui::DragValue::new(&mut self.count)
                .range(1..=50)
                .prefix("points "),
        );
        ui.end_row();
        let mut second = self.key2.is_some();
        ui.checkbox(&mut second, "and");
        if second != self.key2.is_some() {
            self.key2 = second.then_some((self.key + 1) % KEYS.len());
        }
        if let Some(mut k2) = self.key2 {
            let before = k2;
            pick(ui, "sweep-key2", &mut k2);
            if k2 != before {
                (self.from2, self.to2) = default_range(k2);
            }
            self.key2 = Some(k2);
            ui.add(egui::DragValue::new(&mut self.from2).prefix("from "));
            ui.add(egui::DragValue::new(&mut self.to2).prefix("to "));
            ui.add(
                egui::DragValue::new(&mut self.count2)
                    .range(1..=12)
                    .prefix("curves "),
            );
        }
        ui.end_row();
        ui.label("show");
        egui::ComboBox::from_id_salt("sweep-metric")
            .selected_text(self.metric.label())
            .show_ui(ui, |ui| {
                for m in Metric::ALL {
                    ui.selectable_value(&mut self.metric, m, m.label());
                }
            });
        let runs = self.count * if self.key2.is_some() { self.count2 } else { 1 };
        if ui
            .add_enabled(idle, egui::Button::new(format!("Run sweep ({runs} runs)")))
            .on_hover_text(if cfg!(target_arch = "wasm32") {
                "Runs every combination from the explorer's current parameters, a few runs at a time between the page's frames (a browser has no threads)"
            } else {
                "Runs every combination from the explorer's current parameters, on all cores, in the background"
            })
            .clicked()
        {
            self.start(base);
        }
        ui.end_row();
    }

    /// The curve family, a curve per value of the second key; the parameters of a point
    /// clicked.
    fn result_ui(&mut self, ui: &mut egui::Ui) -> Option<Params> {
        let mut chosen = None;
        let mut series: Vec<f64> = self.points.iter().map(|p| p.series).collect();
        series.sort_by(f64::total_cmp);
        series.dedup();
        let metric = self.metric;
        let k2 = self.key2.map(|k| KEYS[k].axis_label());
        let shown = Plot::new("sweep-result")
            .legend(Legend::default().position(egui_plot::Corner::RightTop))
            .x_axis_label(KEYS[self.key].axis_label())
            .y_axis_label(metric.label())
            .allow_scroll(false)
            .show(ui, |pu| {
                for (c, s) in series.iter().enumerate() {
                    let pts: Vec<[f64; 2]> = self
                        .points
                        .iter()
                        .filter(|p| p.series.total_cmp(s).is_eq())
                        .filter_map(|p| Some([p.x, metric.of(p.summary.as_ref()?)?]))
                        .collect();
                    let name = k2
                        .as_ref()
                        .map_or_else(|| "runs".to_owned(), |k| format!("{k} = {s}"));
                    let colour = super::PIN_COLOURS[c % super::PIN_COLOURS.len()];
                    pu.line(Line::new(name.clone(), PlotPoints::from(pts.clone())).color(colour));
                    pu.points(
                        Points::new(name, PlotPoints::from(pts))
                            .radius(3.0)
                            .color(colour),
                    );
                }
                (pu.pointer_coordinate(), *pu.transform())
            });
        self.transform = Some(shown.inner.1);
        if shown.response.clicked()
            && let (Some(at), transform) = &shown.inner
        {
            let at_px = transform.position_from_point(at);
            chosen = self
                .points
                .iter()
                .filter_map(|p| {
                    let y = metric.of(p.summary.as_ref()?)?;
                    let px = transform.position_from_point(&egui_plot::PlotPoint::new(p.x, y));
                    Some((px.distance(at_px), p))
                })
                .filter(|(d, _)| *d < 12.0)
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, p)| p.params.clone());
        }
        chosen
    }
}
