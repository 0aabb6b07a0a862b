//! The stacked trace plots: p1, M2 (with Mc), n2, the three flows, the spool travel and E,
//! on one linked time axis, with the four stages shaded and labelled, pinned runs overlaid
//! and a hover readout in units.

use super::canvas;
use eframe::egui::{self, Color32, Id};
use egui_plot::{Legend, Line, LineStyle, Plot, PlotPoints, Span, VLine};
use hydrodrive_core::fit::Measured;
use hydrodrive_core::signals::Signal;
use hydrodrive_core::stages::Stages;
use hydrodrive_core::trace::Trace;
#[cfg(not(target_arch = "wasm32"))]
use rayon::prelude::*;
use std::sync::Arc;

/// Most points drawn per curve; longer traces are thinned to the min and max of each bucket,
/// so spikes survive. The plots ask for two per pixel column of their width, no more.
const MAX_POINTS: usize = 3000;

/// A run drawn on the plots.
pub struct Run<'a> {
    pub label: &'a str,
    pub trace: &'a Trace,
    /// `None` draws each signal in its own colour (the current run).
    pub colour: Option<Color32>,
}

/// The colour of a measured recording drawn over the plots (dashed, light on the dark plots).
pub const MEASURED_COLOUR: Color32 = Color32::from_rgb(235, 235, 235);

pub fn colour(rgb: [u8; 3]) -> Color32 {
    Color32::from_rgb(rgb[0], rgb[1], rgb[2])
}

/// The rows of one plot.
struct Panel {
    title: &'static str,
    unit: &'static str,
    signals: &'static [Signal],
    /// The least height the y axis shows, in the unit: a settled signal is drawn flat, not
    /// its round-off (1e-12 MPa) blown up to the full height of the plot.
    min_span: f64,
}

const PANELS: [Panel; 6] = [
    Panel {
        title: "p1",
        unit: "MPa",
        signals: &[Signal::P1],
        min_span: 1.0,
    },
    Panel {
        title: "M2, Mc",
        unit: "N·m",
        signals: &[Signal::M2, Signal::Mc],
        min_span: 20.0,
    },
    Panel {
        title: "n2",
        unit: "rpm",
        signals: &[Signal::N2],
        min_span: 10.0,
    },
    Panel {
        title: "Q1 Q2 Q3",
        unit: "l/min",
        signals: &[Signal::Q1, Signal::Q2, Signal::Q3],
        min_span: 5.0,
    },
    Panel {
        title: "x",
        unit: "mm",
        signals: &[Signal::ValveX],
        min_span: 0.5,
    },
    Panel {
        title: "E",
        unit: "MPa",
        signals: &[Signal::E],
        min_span: 100.0,
    },
];

/// The rows of `trace` inside `[a, b]` (one more on each side so the curve reaches the edges);
/// all rows without a range.
pub fn visible_rows(trace: &Trace, x_range: Option<(f64, f64)>) -> std::ops::Range<usize> {
    let n = trace.len();
    match x_range {
        None => 0..n,
        Some((a, b)) => {
            let lo = trace.t_s.partition_point(|&t| t < a).saturating_sub(1);
            let hi = (trace.t_s.partition_point(|&t| t <= b) + 1).min(n);
            lo..hi.max(lo)
        }
    }
}

/// The points of one signal over `rows`, thinned to at most `max_points` (2 … [`MAX_POINTS`]):
/// the lowest and the highest sample of each bucket, in time order.
pub fn points(
    trace: &Trace,
    signal: Signal,
    rows: std::ops::Range<usize>,
    max_points: usize,
) -> Vec<[f64; 2]> {
    thinned(rows, max_points, |i| [trace.t_s[i], signal.value(trace, i)])
}

/// The points `at(i)` = `[t, value]` for `i` in `rows`, thinned as [`points`] thins a signal.
pub fn thinned(
    rows: std::ops::Range<usize>,
    max_points: usize,
    at: impl Fn(usize) -> [f64; 2],
) -> Vec<[f64; 2]> {
    let (start, n) = (rows.start, rows.len());
    let max_points = max_points.clamp(2, MAX_POINTS);
    if n <= max_points {
        return rows.map(at).collect();
    }
    let buckets = max_points / 2;
    let mut out = Vec::with_capacity(max_points + 2);
    for b in 0..buckets {
        let lo = start + b * n / buckets;
        let hi = (start + (b + 1) * n / buckets).max(lo + 1);
        let (mut lowest, mut highest) =
            ((lo, [0.0, f64::INFINITY]), (lo, [0.0, f64::NEG_INFINITY]));
        for i in lo..hi {
            let p = at(i);
            if p[1] < lowest.1[1] {
                lowest = (i, p);
            }
            if p[1] > highest.1[1] {
                highest = (i, p);
            }
        }
        let (first, second) = if lowest.0 <= highest.0 {
            (lowest, highest)
        } else {
            (highest, lowest)
        };
        out.push(first.1);
        if second.0 != first.0 {
            out.push(second.1);
        }
    }
    out
}

/// The next step of the 1-2-5 series (… 0.1, 0.2, 0.5, 1, 2, 5 …) at or above `x`.
fn nice_step(x: f64) -> f64 {
    let e = 10f64.powf(x.abs().max(f64::MIN_POSITIVE).log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * e)
        .find(|s| *s >= x.abs() * (1.0 - 1e-9))
        .unwrap_or(10.0 * e)
}

/// Value-axis grid lines at a 1-2-5 step and its 5- and 10-fold, so 0 … 90 MPa is labelled
/// every 20 (egui_plot's default decades leave such an axis with a single label).
fn nice_grid() -> Box<dyn Fn(egui_plot::GridInput) -> Vec<egui_plot::GridMark>> {
    egui_plot::uniform_grid_spacer(|input| {
        // Nested levels (every coarse line is also a finer one).
        let s0 = nice_step(input.base_step_size);
        [s0, 5.0 * s0, 10.0 * s0]
    })
}

/// A tick's label with as many decimals as its step needs: egui_plot's default rounds
/// −log10(step), which gives 0.5- and 2.5-steps no decimal and labels 15.5 and 16.0 both "16".
fn tick_label(mark: egui_plot::GridMark, _range: &std::ops::RangeInclusive<f64>) -> String {
    // The fewest decimals that write the step exactly (0.5 → 1, 2.5 → 1, 0.25 → 2, 20 → 0).
    let decimals = (0..=9)
        .find(|&d| {
            let scaled = mark.step_size * 10f64.powi(d);
            (scaled - scaled.round()).abs() <= 1e-6 * scaled.max(1.0)
        })
        .unwrap_or(9) as usize;
    egui::emath::format_with_decimals_in_range(mark.value, decimals..=decimals)
}

/// Stage names as the paper describes them (section 6).
pub const STAGE_NAMES: [&str; 4] = [
    "1 start, valve acts",
    "2 valve closing",
    "3 run-up ends",
    "4 steady",
];

/// The stages as `(index, start, end)`; a boundary the run never reached ends its stage at
/// the end of the trace and leaves the later stages out.
fn stage_spans(stages: &Stages, t_end: f64) -> Vec<(usize, f64, f64)> {
    let ends = [
        stages.t_open_peak_s,
        stages.t_close_s,
        stages.t_steady_s,
        Some(t_end),
    ];
    let mut spans = Vec::new();
    let mut start = 0.0;
    for (k, end) in ends.into_iter().enumerate() {
        let end = end.unwrap_or(t_end).min(t_end);
        if end > start {
            spans.push((k, start, end));
        }
        if ends[k].is_none() || end >= t_end {
            break;
        }
        start = end;
    }
    spans
}

/// The stacked plots' time axis: `x_range` fixes it (live mode, the start-up zoom), `None`
/// fits it to the runs and leaves it to the user's pan and zoom; `reset_view` forgets that pan
/// and zoom (the time axis has changed kind).
#[derive(Clone, Copy, Debug, Default)]
pub struct TimeAxis {
    pub x_range: Option<(f64, f64)>,
    pub reset_view: bool,
}

/// One curve of a stacked plot.
pub struct Series {
    /// Its legend entry (pinned runs' curves share their run's).
    pub name: String,
    pub colour: Color32,
    /// Stroke width [points].
    pub width: f32,
    /// A pinned run's: drawn into the layer kept between frames ([`canvas::Layer`]).
    pub pinned: bool,
    pub points: Vec<[f64; 2]>,
}

/// What one stacked plot shows.
pub struct PanelContent {
    pub title: String,
    pub unit: &'static str,
    /// The least height the value axis shows, in the unit: a settled signal is drawn flat.
    pub min_span: f64,
    /// Shaded time spans: `(legend label, from, to, fill)`.
    pub bands: Vec<(&'static str, f64, f64, Color32)>,
    /// The curves, the current run's first.
    pub series: Vec<Series>,
    /// Dashed curves egui_plot draws itself (a measured recording): `(legend label, points)`.
    pub dashed: Vec<(String, Vec<[f64; 2]>)>,
    /// Dotted vertical marks at these times [s] (the valve's closing, an element's event).
    pub marks: Vec<f64>,
}

/// The room each of `panels` stacked plots gets: its height [points] and the most points a
/// curve needs (two per pixel column show every extreme, which the canvas strokes).
pub fn stack_room(ui: &egui::Ui, panels: usize) -> (f32, usize) {
    let height = ((ui.available_height() - 8.0) / panels.max(1) as f32).max(60.0);
    let max_points = (2.0 * ui.available_width()).max(200.0) as usize;
    (height, max_points)
}

/// Draws the stacked plots in the space left; `axis.x_range` fixes the time axis (live mode, the
/// start-up zoom), `None` fits it to the runs and leaves it to the user's pan and zoom;
/// `reset_view` forgets that pan and zoom (the time axis has changed kind). Each value axis
/// fits what is drawn, never narrower than its panel's least span. Returns each panel's
/// bounds as drawn, `(x, y)` ranges. `scrolling` (Live: the curves move every frame) thins every
/// curve as a pinned run always is, to the extremes of every two pixel columns.
pub fn traces_ui(
    ui: &mut egui::Ui,
    runs: &[Run],
    measured: Option<&Measured>,
    stages: Option<&Stages>,
    axis: TimeAxis,
    scrolling: bool,
    path: canvas::RenderPath,
) -> Vec<PanelBounds> {
    let x_range = axis.x_range;
    let (height, max_points) = stack_room(ui, PANELS.len());
    let t_end = runs
        .first()
        .and_then(|r| r.trace.t_s.last().copied())
        .unwrap_or(0.0);
    let spans = stages.map(|s| stage_spans(s, t_end)).unwrap_or_default();
    let panels = PANELS
        .iter()
        .enumerate()
        .map(|(k, panel)| {
            let bands = spans
                .iter()
                .map(|&(stage, a, b)| {
                    let fill = if stage % 2 == 0 {
                        Color32::from_rgba_unmultiplied(120, 120, 160, 22)
                    } else {
                        Color32::from_rgba_unmultiplied(120, 160, 120, 22)
                    };
                    let label = if k == 0 { STAGE_NAMES[stage] } else { "" };
                    (label, a, b, fill)
                })
                .collect();
            let mut series = Vec::new();
            for (r, run) in runs.iter().enumerate() {
                let rows = visible_rows(run.trace, x_range);
                for &signal in panel.signals {
                    // A pinned run (drawn 1 pt wide), and every curve while they scroll, keeps
                    // the extremes of every two pixel columns: half the points to stroke, the
                    // same envelope.
                    let budget = if run.colour.is_some() || scrolling {
                        max_points / 2
                    } else {
                        max_points
                    };
                    let (c, width) = match run.colour {
                        None => (colour(signal.rgb()), 1.2),
                        Some(c) => (c, 1.0),
                    };
                    // A pinned run's curves share one legend entry (its label).
                    let name = if r == 0 && run.colour.is_none() {
                        format!("{} {}", signal.name(), signal.description())
                    } else {
                        run.label.to_owned()
                    };
                    series.push(Series {
                        name,
                        colour: c,
                        width: if signal == Signal::Mc { 1.0 } else { width },
                        pinned: run.colour.is_some(),
                        points: points(run.trace, signal, rows.clone(), budget),
                    });
                }
            }
            let mut dashed = Vec::new();
            if let Some(m) = measured {
                for (signal, values) in &m.columns {
                    if !panel.signals.contains(signal) {
                        continue;
                    }
                    let rows = match x_range {
                        Some((a, b)) => {
                            m.t_s.partition_point(|t| *t < a)..m.t_s.partition_point(|t| *t <= b)
                        }
                        None => 0..m.t_s.len(),
                    };
                    let pts = thinned(rows, max_points, |i| [m.t_s[i], values[i]]);
                    dashed.push((format!("measured {}", signal.name()), pts));
                }
            }
            let marks = match stages {
                Some(s) if k == 0 => [s.t_close_s, s.t_steady_s].into_iter().flatten().collect(),
                _ => Vec::new(),
            };
            PanelContent {
                title: panel.title.to_owned(),
                unit: panel.unit,
                min_span: panel.min_span,
                bands,
                series,
                dashed,
                marks,
            }
        })
        .collect();
    stacked_ui(ui, "trace-plot", panels, height, axis, path)
}

/// Draws `panels` stacked on one linked time axis, each `height` high, their plots' memory
/// under `id_salt`, their images made for the window's `path`, on the time `axis`. Returns each
/// panel's bounds as drawn.
pub fn stacked_ui(
    ui: &mut egui::Ui,
    id_salt: &'static str,
    panels: Vec<PanelContent>,
    height: f32,
    axis: TimeAxis,
    path: canvas::RenderPath,
) -> Vec<PanelBounds> {
    let n_panels = panels.len();
    let mut drawn = Vec::with_capacity(n_panels);
    let mut canvases = Vec::with_capacity(n_panels);
    let ppp = ui.ctx().pixels_per_point();
    let group = Id::unique("hydrodrive-time-axis");
    for (k, panel) in panels.into_iter().enumerate() {
        let (pending, bounds) =
            plot_panel(ui, (id_salt, k, n_panels), panel, height, axis, group, ppp);
        canvases.push(pending);
        drawn.push(bounds);
    }
    draw_images(ui, &canvases, path, ppp);
    drawn
}

/// The `k`th of `n_panels` stacked plots (their memory under `id_salt`): egui_plot's axes, legend, hover and
/// items, and what its image is to be drawn from ([`draw_images`]). Returns that and the
/// plot's bounds as drawn.
fn plot_panel(
    ui: &mut egui::Ui,
    (id_salt, k, n_panels): (&'static str, usize, usize),
    panel: PanelContent,
    height: f32,
    axis: TimeAxis,
    group: Id,
    ppp: f32,
) -> (Pending, PanelBounds) {
    let plot_id = ui.make_persistent_id((id_salt, k));
    let plot = panel_plot(
        Plot::new((id_salt, k)).id(plot_id),
        &panel,
        k + 1 == n_panels,
        height,
        axis,
        group,
    );
    // The data layer (background, grid, stage bands, curves) is drawn on the CPU into one
    // image per plot (see canvas.rs); its slot comes before the plot so that the labels,
    // legend and hover marks lie on top of it.
    let slot = ui.painter().add(egui::Shape::Noop);
    let shown = plot.show(ui, |plot_ui| {
        if let Some((a, b)) = axis.x_range {
            plot_ui.set_plot_bounds_x(a..=b);
        }
        let bands = band_items(plot_ui, &panel.bands);
        let mut values = (f64::INFINITY, f64::NEG_INFINITY);
        let (curves, pinned) = curve_items(plot_ui, panel.series, &mut values);
        measured_lines(plot_ui, panel.dashed, &mut values);
        fit_value_axis(plot_ui, plot_id, values, panel.min_span);
        for &t in &panel.marks {
            plot_ui.vline(
                VLine::new("", t)
                    .color(Color32::from_gray(140))
                    .style(LineStyle::dotted_dense()),
            );
        }
        (bands, curves, pinned)
    });
    let (bands, curves, pinned) = shown.inner;
    // Curves and stages hidden from the legend stay hidden in the canvas.
    let hidden = egui_plot::PlotMemory::load(ui.ctx(), plot_id)
        .map(|m| m.hidden_items)
        .unwrap_or_default();
    let mut curves = shown_items(curves, &hidden);
    let pinned_from = curves.len();
    curves.extend(shown_items(pinned, &hidden));
    let pending = Pending {
        slot,
        id: plot_id.with("canvas"),
        grid: grid_lines(ui, &shown.transform, ppp),
        transform: shown.transform,
        bands: shown_items(bands, &hidden),
        curves,
        pinned_from,
    };
    let b = shown.transform.bounds();
    let bounds = PanelBounds {
        x: (b.min()[0], b.max()[0]),
        y: (b.min()[1], b.max()[1]),
    };
    (pending, bounds)
}

/// `plot` set up as a stacked panel: no background or grid of egui_plot's (the canvas paints
/// both into its image, and each coat of paint is what a software renderer pays for, see
/// ARCHITECTURE.md), the value axis and the hover in the panel's unit, the time axis linked in
/// `group` and labelled on the `last` panel only, the time range and reset of `axis`.
fn panel_plot<'a>(
    plot: Plot<'a>,
    panel: &PanelContent,
    last: bool,
    height: f32,
    axis: TimeAxis,
    group: Id,
) -> Plot<'a> {
    let unit = panel.unit;
    let mut plot = plot
        .show_background(false)
        .show_grid(false)
        .height(height)
        .link_axis(group, [true, false])
        .link_cursor(group, [true, false])
        .y_axis_label(format!("{} [{unit}]", panel.title))
        .y_axis_min_width(56.0)
        .y_grid_spacer(nice_grid())
        .y_axis_formatter(tick_label)
        .x_axis_formatter(tick_label)
        .legend(Legend::default().position(egui_plot::Corner::RightTop))
        .label_formatter(move |hover| match hover {
            egui_plot::HoverPosition::NearDataPoint {
                plot_name,
                position,
                ..
            } => Some(format!(
                "{plot_name}\nt = {:.4} s\n{:.3} {unit}",
                position.x, position.y
            )),
            egui_plot::HoverPosition::Elsewhere { position } => {
                Some(format!("t = {:.4} s\n{:.3} {unit}", position.x, position.y))
            }
        })
        .allow_scroll(false);
    if last {
        plot = plot.x_axis_label("t [s]");
    } else {
        plot = plot.show_axes([false, true]);
    }
    if let Some((a, b)) = axis.x_range {
        plot = plot.default_x_bounds(a, b);
    }
    if axis.reset_view {
        plot = plot.reset();
    }
    plot
}

/// The shaded spans: egui_plot keeps each band's label and legend entry; the band itself is
/// the canvas's, returned by its item. (A span with neither fill nor border colour would get a
/// colour of egui_plot's choosing; the border's, at no width, is the legend's.)
fn band_items(
    plot_ui: &mut egui_plot::PlotUi<'_>,
    bands: &[(&'static str, f64, f64, Color32)],
) -> Vec<(egui_plot::ItemId, canvas::Band)> {
    let mut items = Vec::with_capacity(bands.len());
    for &(label, a, b, fill) in bands {
        items.push((
            egui_plot::ItemId::new(label),
            canvas::Band {
                from: a,
                to: b,
                fill,
            },
        ));
        plot_ui.span(
            Span::new(label, a..=b)
                .fill(Color32::TRANSPARENT)
                .border_color(fill)
                .border_width(0.0),
        );
    }
    items
}

/// A curve's items for the canvas by its egui_plot item: the current run's, and the pinned
/// runs'.
type CurveItems = Vec<(egui_plot::ItemId, canvas::Curve)>;

/// The curves: egui_plot gets each without a width, and without the aggregation of dense
/// points into bands it would do for drawing it (its legend and hover read it); the canvas
/// draws it, returned by its item, the current run's and the pinned runs' apart. `values`
/// grows to the least and greatest value drawn.
fn curve_items(
    plot_ui: &mut egui_plot::PlotUi<'_>,
    series: Vec<Series>,
    values: &mut (f64, f64),
) -> (CurveItems, CurveItems) {
    let (mut curves, mut pinned) = (Vec::new(), Vec::new());
    for s in series {
        for p in &s.points {
            *values = (values.0.min(p[1]), values.1.max(p[1]));
        }
        let curve = (
            egui_plot::ItemId::new(&s.name),
            canvas::Curve {
                points: s.points.clone(),
                colour: s.colour,
                width: s.width,
            },
        );
        if s.pinned {
            pinned.push(curve);
        } else {
            curves.push(curve);
        }
        plot_ui.line(
            Line::new(s.name, PlotPoints::from(s.points))
                .color(s.colour)
                .width(0.0)
                .allow_band(false),
        );
    }
    (curves, pinned)
}

/// The dashed curves of a measured recording, drawn by egui_plot itself; `values` grows to
/// their least and greatest value.
fn measured_lines(
    plot_ui: &mut egui_plot::PlotUi<'_>,
    dashed: Vec<(String, Vec<[f64; 2]>)>,
    values: &mut (f64, f64),
) {
    for (name, pts) in dashed {
        for p in &pts {
            *values = (values.0.min(p[1]), values.1.max(p[1]));
        }
        plot_ui.line(
            Line::new(name, PlotPoints::from(pts))
                .color(MEASURED_COLOUR)
                .style(LineStyle::dashed_dense())
                .width(1.2),
        );
    }
}

/// The value axis fitted to `(lo, hi)` every frame (egui_plot's own fit is switched off for
/// good by the first explicit bound, and a knob that moves a settled signal would leave it
/// off-screen), in steps while anything is dragged (see `steady_value_range`), afresh
/// otherwise; the range kept in the plot's memory.
fn fit_value_axis(
    plot_ui: &mut egui_plot::PlotUi<'_>,
    plot_id: Id,
    (lo, hi): (f64, f64),
    min_span: f64,
) {
    let axis_id = plot_id.with("value axis");
    let dragging = plot_ui.ctx().dragged_id().is_some();
    let kept = plot_ui
        .ctx()
        .data(|d| d.get_temp::<(f64, f64)>(axis_id))
        .filter(|_| dragging);
    if let Some(y) = steady_value_range(kept, lo, hi, min_span) {
        plot_ui.ctx().data_mut(|d| d.insert_temp(axis_id, y));
        plot_ui.set_plot_bounds_y(y.0..=y.1);
    }
}

/// The plots' images, drawn on both cores, then put in their slots (see [`canvas`]).
fn draw_images(ui: &mut egui::Ui, canvases: &[Pending], path: canvas::RenderPath, ppp: f32) {
    // The plots' images, drawn on both cores, then put in their slots. The pinned runs' layer
    // of each plot is kept while its curves, bounds and size stay (a knob drag), and made once
    // the same key has come twice in a row, so that a moving view (Live) does not pay for it.
    let background = ui.visuals().extreme_bg_color;
    // On an egui texture (the web page, the tests) a plot whose picture is the one its texture
    // already holds is neither drawn nor uploaded again: a frame that changes no data (a hover,
    // a job's progress) costs the browser no texture upload, its slowest call. (The window's
    // own canvas takes a new image every frame: no key is made for it.)
    let on_textures = path.on_textures();
    let keys: Vec<Option<u64>> = canvases
        .iter()
        .map(|c| on_textures.then(|| scene_key(c, background, ppp)))
        .collect();
    let kept: Vec<Option<Kept>> = canvases
        .iter()
        .map(|c| {
            ui.ctx()
                .data(|d| d.get_temp::<Kept>(c.id.with("pinned layer")))
        })
        .collect();
    // (Not before the pinned runs' layer is made: the picture is then that layer's.)
    let unchanged: Vec<bool> = canvases
        .iter()
        .zip(&keys)
        .zip(&kept)
        .map(|((c, key), kept)| {
            let layer_pending =
                c.pinned_from < c.curves.len() && !matches!(kept, Some(Kept::Layer(_)));
            !layer_pending && key.is_some_and(|key| canvas::texture_holds(ui.ctx(), c.id, key))
        })
        .collect();
    let targets: Vec<_> = canvases
        .iter()
        .zip(&unchanged)
        .map(|(c, same)| {
            (!same).then(|| {
                canvas::target(
                    ui.ctx(),
                    c.id,
                    canvas::size_in_pixels(*c.transform.frame(), ppp),
                    path,
                )
            })
        })
        .collect();

    // On both cores natively; in a browser, which gives the page one thread, one after another.
    #[cfg(not(target_arch = "wasm32"))]
    let each = canvases.par_iter().zip(targets).zip(kept);
    #[cfg(target_arch = "wasm32")]
    let each = canvases.iter().zip(targets).zip(kept);
    let drawn_images: Vec<_> = each
        .map(|((c, target), kept)| {
            let Some(target) = target else {
                return (None, kept);
            };
            let frame = *c.transform.frame();
            // The image's first pixel is the one egui_wgpu's viewport starts at (rounded).
            let origin = (frame.min.to_vec2() * ppp).round();
            let to_px = |p: [f64; 2]| {
                let s = c
                    .transform
                    .position_from_point(&egui_plot::PlotPoint::new(p[0], p[1]));
                [s.x * ppp - origin.x, s.y * ppp - origin.y]
            };
            let (current, pinned) = c.curves.split_at(c.pinned_from);
            let key = layer_key(&c.transform, pinned, target.size_px, ppp);
            let layer = match kept {
                _ if pinned.is_empty() => None,
                Some(Kept::Layer(layer)) if layer.key == key => Some(layer),
                Some(Kept::Seen(seen)) if seen == key => {
                    canvas::Layer::new(key, target.size_px, target.order, ppp, to_px, pinned)
                        .map(Arc::new)
                }
                _ => None,
            };
            let scene = canvas::Scene {
                background,
                grid: &c.grid,
                bands: &c.bands,
                curves: if layer.is_some() { current } else { &c.curves },
                over: layer.as_deref(),
            };
            let image = canvas::rasterise(target, ppp, to_px, &scene);
            let kept = match layer {
                Some(layer) => Kept::Layer(layer),
                None => Kept::Seen(key),
            };
            (image, Some(kept))
        })
        .collect();
    for (k, (((c, (image, kept)), key), same)) in canvases
        .iter()
        .zip(drawn_images)
        .zip(keys)
        .zip(unchanged)
        .enumerate()
    {
        super::probe::widget(ui.ctx(), || format!("plot:{k}"), *c.transform.frame());
        if let Some(kept) = kept {
            ui.ctx()
                .data_mut(|d| d.insert_temp(c.id.with("pinned layer"), kept));
        }
        if same {
            canvas::show_held(ui, c.slot, c.id, *c.transform.frame());
        } else if let Some(image) = image {
            canvas::show(ui, c.slot, c.id, *c.transform.frame(), image, key, path);
        }
    }
}

/// What a plot's whole picture depends on: its background, grid, bands and every curve, its
/// bounds, frame, size in pixels and the pixels per point.
fn scene_key(c: &Pending, background: Color32, ppp: f32) -> u64 {
    let size = canvas::size_in_pixels(*c.transform.frame(), ppp);
    let mut seed = vec![
        layer_key(&c.transform, &[], size, ppp),
        u64::from(u32::from_ne_bytes(background.to_array())),
        c.pinned_from as u64,
    ];
    for g in &c.grid {
        seed.push(u64::from(g.vertical));
        seed.push(u64::from(g.at_px as u32));
        seed.push(u64::from(u32::from_ne_bytes(g.colour.to_array())));
    }
    for b in &c.bands {
        seed.extend([b.from.to_bits(), b.to.to_bits()]);
        seed.push(u64::from(u32::from_ne_bytes(b.fill.to_array())));
    }
    canvas::fingerprint(&seed, &c.curves)
}

/// The items whose id (the one egui_plot gives an item of that name) the legend has not hidden.
fn shown_items<T>(items: Vec<(egui_plot::ItemId, T)>, hidden: &egui_plot::ItemIdSet) -> Vec<T> {
    items
        .into_iter()
        .filter(|(id, _)| !hidden.contains(id))
        .map(|(_, item)| item)
        .collect()
}

/// A plot's data layer waiting to be drawn.
struct Pending {
    slot: egui::layers::ShapeIdx,
    id: Id,
    transform: egui_plot::PlotTransform,
    grid: Vec<canvas::GridLine>,
    bands: Vec<canvas::Band>,
    /// The current run's curves, then from `pinned_from` on the pinned runs', which are kept
    /// between frames as a layer ([`canvas::Layer`]).
    curves: Vec<canvas::Curve>,
    pinned_from: usize,
}

/// egui_plot's grid for this plot, as its own painting would draw it: the marks of the time
/// axis's decades and of [`nice_grid`] on the value axis, each level fading in with its spacing
/// (8 to 300 points), one pixel wide on a pixel column or row, the strongest on top.
fn grid_lines(
    ui: &egui::Ui,
    transform: &egui_plot::PlotTransform,
    ppp: f32,
) -> Vec<canvas::GridLine> {
    const SPACING: egui::Rangef = egui::Rangef {
        min: 8.0,
        max: 300.0,
    };
    let bounds = transform.bounds();
    let frame = transform.frame();
    let spacers = [egui_plot::log_grid_spacer(10), nice_grid()];
    let mut lines = Vec::new();
    for (axis, spacer) in spacers.iter().enumerate() {
        let input = egui_plot::GridInput {
            bounds: (bounds.min()[axis], bounds.max()[axis]),
            base_step_size: transform.dvalue_dpos()[axis].abs() * f64::from(SPACING.min),
        };
        for mark in spacer(input) {
            let spacing = (transform.dpos_dvalue()[axis] * mark.step_size).abs() as f32;
            if spacing <= SPACING.min {
                continue;
            }
            let strength = egui::emath::remap_clamp(spacing, SPACING, 0.0..=1.0);
            let (pos, origin) = if axis == 0 {
                (transform.position_from_point_x(mark.value), frame.min.x)
            } else {
                (transform.position_from_point_y(mark.value), frame.min.y)
            };
            lines.push((
                strength,
                canvas::GridLine {
                    vertical: axis == 0,
                    // egui puts a 1-point horizontal or vertical line on a pixel's centre.
                    at_px: ((pos * ppp - 0.5).round() - (origin * ppp).round()) as i32,
                    colour: egui_plot::color_from_strength(ui, strength),
                },
            ));
        }
    }
    lines.sort_by(|a, b| a.0.total_cmp(&b.0));
    lines.into_iter().map(|(_, l)| l).collect()
}

/// A trace panel's bounds as drawn: time and value ranges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PanelBounds {
    pub x: (f64, f64),
    pub y: (f64, f64),
}

/// A plot's pinned-runs layer as kept between frames, or the key it would have had.
#[derive(Clone)]
enum Kept {
    Layer(Arc<canvas::Layer>),
    Seen(u64),
}

/// What a plot's pinned-runs layer depends on: its curves, the plot's bounds, its frame on the
/// screen (where its pixels fall), its size in pixels and the pixels per point.
fn layer_key(
    transform: &egui_plot::PlotTransform,
    pinned: &[canvas::Curve],
    size_px: [u32; 2],
    ppp: f32,
) -> u64 {
    let (b, f) = (transform.bounds(), transform.frame());
    let [f0, f1, f2, f3] = [f.min.x, f.min.y, f.max.x, f.max.y].map(f32::to_bits);
    let seed = [
        b.min()[0].to_bits(),
        b.min()[1].to_bits(),
        b.max()[0].to_bits(),
        b.max()[1].to_bits(),
        u64::from(f0),
        u64::from(f1),
        u64::from(f2),
        u64::from(f3),
        u64::from(size_px[0]),
        u64::from(size_px[1]),
        u64::from(ppp.to_bits()),
    ];
    canvas::fingerprint(&seed, pinned)
}

/// The value axis for data `lo … hi`: the one `kept` from the last frame while it still holds
/// the data and is not much wider than a fresh fit (by 30 %), else a fresh fit
/// ([`value_range`]). Used while anything is dragged (a knob, in practice), so that the axis
/// moves in steps, not every frame: the picture holds still where it can, and the pinned runs'
/// layer stays valid. Once the drag ends the axis fits afresh.
fn steady_value_range(
    kept: Option<(f64, f64)>,
    lo: f64,
    hi: f64,
    min_span: f64,
) -> Option<(f64, f64)> {
    let fit = value_range(lo, hi, min_span)?;
    let fit = (*fit.start(), *fit.end());
    Some(match kept {
        Some((a, b)) if a <= lo && hi <= b && b - a <= 1.3 * (fit.1 - fit.0) => (a, b),
        _ => fit,
    })
}

/// The value axis for data from `lo` to `hi`: a 5 % margin either side, as egui_plot's own fit,
/// or `min_span` centred on the data when that is wider. `None` without data.
fn value_range(lo: f64, hi: f64, min_span: f64) -> Option<std::ops::RangeInclusive<f64>> {
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    let mid = 0.5 * (lo + hi);
    let half = (0.55 * (hi - lo)).max(0.5 * min_span);
    Some(mid - half..=mid + half)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_value_axis_fits_the_data_with_a_margin_and_a_least_span() {
        // A torque that jumped to 617 and a load of 1750 N·m: both on the axis.
        let r = super::value_range(617.0, 1750.0, 20.0).expect("data");
        assert!(*r.start() < 617.0 && *r.end() > 1750.0, "{r:?}");
        assert!((r.end() - r.start() - 1.1 * 1133.0).abs() < 1e-9);
        // A settled signal: the least span, centred.
        let r = super::value_range(15.93, 15.93, 1.0).expect("data");
        assert!((*r.start() - 15.43).abs() < 1e-12 && (*r.end() - 16.43).abs() < 1e-12);
        assert!(super::value_range(f64::INFINITY, f64::NEG_INFINITY, 1.0).is_none());
    }

    #[test]
    fn the_value_axis_holds_still_while_the_data_stays_in_it() {
        let fresh = super::steady_value_range(None, 10.0, 20.0, 1.0).expect("data");
        assert_eq!(fresh, (9.5, 20.5));
        // Data that moves a little inside it: the same axis.
        assert_eq!(
            super::steady_value_range(Some(fresh), 10.2, 19.6, 1.0),
            Some(fresh)
        );
        // Data past it, or in a much narrower band: a fresh fit.
        let wider = super::steady_value_range(Some(fresh), 10.0, 21.0, 1.0).expect("data");
        assert!(wider.1 > 21.0 && wider != fresh, "{wider:?}");
        let narrow = super::steady_value_range(Some(fresh), 14.0, 16.0, 1.0).expect("data");
        assert!((narrow.0 - 13.9).abs() < 1e-12 && (narrow.1 - 16.1).abs() < 1e-12);
        assert_eq!(
            super::steady_value_range(Some(fresh), f64::NAN, 1.0, 1.0),
            None
        );
    }

    #[test]
    fn tick_labels_carry_the_decimals_their_step_needs() {
        let label = |value: f64, step_size: f64| {
            super::tick_label(egui_plot::GridMark { value, step_size }, &(0.0..=1.0))
        };
        // A 1 MPa span around a settled 15.93 MPa has ticks every 0.5: two distinct labels.
        assert_eq!(label(15.5, 0.5), "15.5");
        assert_eq!(label(16.0, 0.5), "16.0");
        assert_eq!(label(0.3, 0.1), "0.3");
        assert_eq!(label(0.05, 0.01), "0.05");
        assert_eq!(label(0.25, 0.05), "0.25");
        assert_eq!(label(40.0, 20.0), "40");
        assert_eq!(label(1500.0, 500.0), "1500");
        assert_eq!(label(2.0, 1.0), "2");
        assert_eq!(label(2.5, 2.5), "2.5");
        assert_eq!(label(0.75, 0.25), "0.75");
    }

    #[test]
    fn only_visible_rows_are_drawn_and_thinning_keeps_spikes() {
        let mut tr = hydrodrive_core::trace::Trace::default();
        for i in 0..10_000 {
            let t = f64::from(i) * 1e-3;
            let o = hydrodrive_core::model::Outputs {
                p1_pa: if i == 5_123 { 90e6 } else { 1e6 },
                ..Default::default()
            };
            tr.push(t, &o);
        }
        let rows = super::visible_rows(&tr, Some((2.0, 4.0)));
        assert_eq!((rows.start, rows.end), (1_999, 4_002));
        let all = super::points(
            &tr,
            hydrodrive_core::signals::Signal::P1,
            super::visible_rows(&tr, None),
            super::MAX_POINTS,
        );
        assert!(all.len() <= super::MAX_POINTS);
        assert!(
            all.iter().any(|p| (p[1] - 90.0).abs() < 1e-9),
            "the one-sample spike survives thinning"
        );
    }

    #[test]
    fn the_canvas_hides_what_the_legend_hides() {
        // The canvas keys its curves and bands by ItemId::new(name): the id egui_plot gives a
        // line or span of that name, which is what its legend puts in the hidden set.
        use super::{STAGE_NAMES, shown_items};
        use egui_plot::{ItemId, ItemIdSet, Line, PlotItem, Span};
        let line = Line::new("p1 line pressure", vec![[0.0, 1.0], [1.0, 2.0]]);
        let span = Span::new(STAGE_NAMES[1], 0.0..=1.0);
        assert_eq!(PlotItem::id(&line), ItemId::new("p1 line pressure"));
        assert_eq!(PlotItem::id(&span), ItemId::new(STAGE_NAMES[1]));
        let mut hidden = ItemIdSet::default();
        hidden.insert(PlotItem::id(&span));
        let items = vec![
            (ItemId::new(STAGE_NAMES[0]), "stage 1"),
            (ItemId::new(STAGE_NAMES[1]), "stage 2"),
        ];
        assert_eq!(shown_items(items, &hidden), vec!["stage 1"]);
    }

    #[test]
    fn steps_follow_one_two_five() {
        let got: Vec<f64> = [0.07, 0.1, 0.11, 0.3, 4.0, 1300.0]
            .into_iter()
            .map(super::nice_step)
            .collect();
        assert_eq!(got, [0.1, 0.1, 0.2, 0.5, 5.0, 2000.0]);
    }
}
