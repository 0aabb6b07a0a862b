//! The explorer's other views of the current run: where the energy goes, and the spectrum of
//! the steady running.

use super::engine::MadeWith;
use super::plots::{colour, thinned};
use super::probe;
use eframe::egui::{self, Color32, RichText};
use egui_plot::{Legend, Line, LineStyle, Plot, PlotPoints, VLine};
use hydrodrive_core::analysis::SteadySpectra;
use hydrodrive_core::model::Drive;
use hydrodrive_core::params::Params;
use hydrodrive_core::summary::Summary;
use hydrodrive_core::trace::Trace;

/// Which view the central panel shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum View {
    Traces,
    Schematic,
    Energy,
    Spectrum,
    Sweep,
    Sensitivity,
}

impl View {
    /// The name on its button.
    pub fn label(self) -> &'static str {
        match self {
            View::Traces => "Traces",
            View::Schematic => "Schematic",
            View::Energy => "Energy",
            View::Spectrum => "Spectrum",
            View::Sweep => "Sweep",
            View::Sensitivity => "Sensitivity",
        }
    }
}

/// A view's button in a toolbar (the drive's or a circuit's).
pub struct ViewButton {
    view: View,
    /// What its hover says of the view (none for the traces).
    hover: Option<&'static str>,
    /// Why the view is not here (in a browser): the button is off and its hover says why.
    off: Option<&'static str>,
}

impl ViewButton {
    /// The traces' button: no hover, the view everyone starts on.
    pub const TRACES: Self = Self {
        view: View::Traces,
        hover: None,
        off: None,
    };

    /// The button of a view that is here, `hover` saying what it shows.
    pub const fn on(view: View, hover: &'static str) -> Self {
        Self {
            view,
            hover: Some(hover),
            off: None,
        }
    }

    /// The button of a view that is not here, off, `why` its hover.
    pub const fn off(view: View, why: &'static str) -> Self {
        Self {
            view,
            hover: None,
            off: Some(why),
        }
    }
}

/// A toolbar's view buttons in their order, the view shown selected; each noted as
/// `button:<label>` for a test of the web page.
pub fn view_buttons_ui(ui: &mut egui::Ui, view: &mut View, buttons: &[ViewButton]) {
    for b in buttons {
        let label = b.view.label();
        let response = match b.off {
            Some(why) => ui
                .add_enabled(false, egui::Button::new(label))
                .on_disabled_hover_text(why),
            None => {
                let r = ui.selectable_value(view, b.view, label);
                match b.hover {
                    Some(hover) => r.on_hover_text(hover),
                    None => r,
                }
            }
        };
        probe::widget(ui.ctx(), || format!("button:{label}"), response.rect);
    }
}

/// Power of the pump, the motor shaft, the valve and the leakages [kW], each thinned to
/// `max_points` as the trace plots are (a live window holds 40 000 samples); each sample's from
/// the parameters its run was made with at its instant (a Live knob change rewrites no past).
pub fn power_traces(trace: &Trace, made: &MadeWith, max_points: usize) -> [Vec<[f64; 2]>; 4] {
    let sets: Vec<(f64, Drive)> = made
        .sets()
        .map(|(t, p)| (t, Drive::from_params(p)))
        .collect();
    let kw = 1e-3;
    let power = |k: usize, i: usize| {
        let t = trace.t_s[i];
        let drive = &sets[sets
            .partition_point(|(from, _)| *from <= t)
            .saturating_sub(1)]
        .1;
        let p1 = trace.p1_pa[i];
        match k {
            0 => p1 * trace.q1_m3_s[i],
            1 => trace.m2_nm[i] * trace.omega2_rad_s[i],
            2 => (p1 - drive.outlet_pa) * trace.q3_m3_s[i],
            _ => drive.leakage_power_w(p1),
        }
    };
    std::array::from_fn(|k| {
        thinned(0..trace.len(), max_points, |i| {
            [trace.t_s[i], power(k, i) * kw]
        })
    })
}

const POWER_NAMES: [(&str, [u8; 3]); 4] = [
    ("pump p1·Q1", [31, 119, 180]),
    ("motor shaft M2·ω2", [255, 127, 14]),
    ("valve heat p1·Q3", [214, 39, 40]),
    ("leakage heat", [148, 103, 189]),
];

/// Power traces and the energy books of the run.
pub fn energy_ui(ui: &mut egui::Ui, trace: &Trace, made: &MadeWith, summary: Option<&Summary>) {
    if let Some(s) = summary {
        let e = &s.energy_kj;
        let share = |v: f64| 100.0 * v / e.pump.max(f64::MIN_POSITIVE);
        ui.horizontal_wrapped(|ui| {
            ui.label(RichText::new("Energy over the run").strong());
            ui.label(format!("pump {:.2} kJ", e.pump));
            ui.label(format!("motor shaft {:.2} kJ ({:.0} %)", e.motor_shaft, share(e.motor_shaft)));
            ui.label(
                RichText::new(format!("valve heat {:.2} kJ ({:.0} %)", e.valve_loss, share(e.valve_loss)))
                    .color(Color32::from_rgb(214, 39, 40)),
            )
            .on_hover_text("What the safety valve burns while it relieves the start-up: the pump's flow it spills, at the pressure it holds.");
            ui.label(format!("leakage heat {:.2} kJ ({:.0} %)", e.leakage_loss, share(e.leakage_loss)));
        });
        let v = &s.volume_balance_l;
        ui.label(format!(
            "Volume balance: fed {:.4} l = motor {:.4} + valve {:.4} + losses {:.4} + compression {:.5} l; residual {:.1e} l (solver tolerance {:.1e} l)",
            v.pump_geometric, v.motor_geometric, v.valve, v.pump_losses + v.motor_losses + v.spool_swept, v.compression, v.residual, v.tolerance
        ));
    }
    // Two points per pixel column, as the trace plots.
    let traces = power_traces(
        trace,
        made,
        (2.0 * ui.available_width()).max(200.0) as usize,
    );
    Plot::new("power")
        .legend(Legend::default().position(egui_plot::Corner::RightTop))
        .x_axis_label("t [s]")
        .y_axis_label("power [kW]")
        .allow_scroll(false)
        .show(ui, |plot_ui| {
            for ((name, rgb), pts) in POWER_NAMES.iter().zip(traces) {
                plot_ui.line(
                    Line::new(*name, PlotPoints::from(pts))
                        .color(colour(*rgb))
                        .width(1.2),
                );
            }
        });
}

/// Spectra of steady p1 and M2 with the feed and load ripple frequencies marked.
pub fn spectrum_ui(ui: &mut egui::Ui, trace: &Trace, params: &Params) {
    let s = SteadySpectra::of_trace(trace, params);
    let bin = s.p1_mpa.frequency_hz.get(1).copied().unwrap_or(0.0);
    ui.label(format!(
        "Amplitude spectra over the last third of the run (resolution {bin:.1} Hz). Marked: the feed ripple's fundamental Ωf/π{} and the load ripple{}.",
        s.feed_ripple_hz.map_or(" (off)".to_owned(), |f| format!(" = {f:.1} Hz")),
        s.load_ripple_hz.map_or(" (off)".to_owned(), |f| format!(" = {f:.1} Hz")),
    ));
    let height = (ui.available_height() - 8.0) / 2.0;
    for (k, (title, unit, spectrum, rgb)) in [
        ("p1", "MPa", &s.p1_mpa, [31, 119, 180]),
        ("M2", "N·m", &s.m2_nm, [255, 127, 14]),
    ]
    .into_iter()
    .enumerate()
    {
        let pts: Vec<[f64; 2]> = spectrum
            .frequency_hz
            .iter()
            .zip(&spectrum.amplitude)
            .skip(1)
            .map(|(f, a)| [*f, *a])
            .collect();
        // 0 … 200 Hz holds the ripples and their first harmonics; zoom out for the rest.
        let mut plot = Plot::new(("spectrum", k))
            .height(height.max(80.0))
            .default_x_bounds(0.0, 200.0)
            .link_axis(egui::Id::unique("spectrum-frequency"), [true, false])
            .legend(Legend::default().position(egui_plot::Corner::RightTop))
            .y_axis_label(format!("{title} [{unit}]"))
            .allow_scroll(false);
        if k == 1 {
            plot = plot.x_axis_label("f [Hz]");
        }
        plot.show(ui, |plot_ui| {
            plot_ui.line(
                Line::new(format!("{title} amplitude"), PlotPoints::from(pts))
                    .color(colour(rgb))
                    .width(1.2),
            );
            if let Some(f) = s.feed_ripple_hz {
                plot_ui.vline(
                    VLine::new("feed ripple Ωf/π", f)
                        .color(Color32::from_rgb(44, 160, 44))
                        .style(LineStyle::dashed_dense()),
                );
            }
            if let Some(f) = s.load_ripple_hz {
                plot_ui.vline(
                    VLine::new("load ripple", f)
                        .color(Color32::from_rgb(148, 103, 189))
                        .style(LineStyle::dashed_dense()),
                );
            }
        });
    }
}

/// A preset's lesson, from its small markdown: `## ` headings, `- ` bullets, `**strong**`,
/// `*emphasis*` and `` `code` `` within a paragraph; paragraphs are separated by blank lines.
pub fn lesson_ui(ui: &mut egui::Ui, lesson: &str) {
    let mut paragraph = String::new();
    let flush = |ui: &mut egui::Ui, text: &mut String| {
        if !text.trim().is_empty() {
            ui.label(inline_markdown(ui, text.trim()));
        }
        text.clear();
    };
    for line in lesson.lines() {
        let l = line.trim_end();
        if let Some(h) = l.strip_prefix("## ") {
            flush(ui, &mut paragraph);
            ui.label(RichText::new(h).strong().size(15.0));
        } else if let Some(b) = l.strip_prefix("- ") {
            flush(ui, &mut paragraph);
            paragraph.push_str("• ");
            paragraph.push_str(b);
            flush(ui, &mut paragraph);
        } else if l.is_empty() {
            flush(ui, &mut paragraph);
        } else {
            if !paragraph.is_empty() {
                paragraph.push(' ');
            }
            paragraph.push_str(l.trim_start());
        }
    }
    flush(ui, &mut paragraph);
}

/// One paragraph with `**strong**`, `*emphasis*` and `` `code` `` (in the monospace font, the
/// stars in it kept) as a layout job.
fn inline_markdown(ui: &egui::Ui, text: &str) -> egui::text::LayoutJob {
    use egui::text::{LayoutJob, TextFormat};
    let style = ui.style();
    let font = egui::TextStyle::Body.resolve(style);
    let mono = egui::FontId::monospace(font.size);
    let normal = ui.visuals().text_color();
    let strong = ui.visuals().strong_text_color();
    let mut job = LayoutJob::default();
    job.wrap.max_width = ui.available_width();
    let (mut bold, mut italic, mut code) = (false, false, false);
    let mut rest = text;
    while !rest.is_empty() {
        let marks: &[char] = if code { &['`'] } else { &['*', '`'] };
        let next = rest.find(marks).unwrap_or(rest.len());
        if next > 0 {
            job.append(
                &rest[..next],
                0.0,
                TextFormat {
                    font_id: if code { mono.clone() } else { font.clone() },
                    color: if bold { strong } else { normal },
                    italics: italic && !code,
                    ..Default::default()
                },
            );
        }
        rest = &rest[next..];
        if let Some(r) = rest.strip_prefix('`') {
            code = !code;
            rest = r;
        } else if let Some(r) = rest.strip_prefix("**") {
            bold = !bold;
            rest = r;
        } else if let Some(r) = rest.strip_prefix('*') {
            italic = !italic;
            rest = r;
        }
    }
    job
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lessons_code_is_monospace_with_its_stars_and_no_backticks() {
        let ctx = egui::Context::default();
        let mut job = None;
        let mut out = ctx.run_ui(egui::RawInput::default(), |ui| {
            job = Some(inline_markdown(
                ui,
                "the `a*b` line, **strong** and *slanted*",
            ));
        });
        out.textures_delta.clear();
        let job = job.expect("one pass");
        let parts: Vec<(&str, bool, bool)> = job
            .sections
            .iter()
            .map(|s| {
                let text = &job.text[s.byte_range.start.0..s.byte_range.end.0];
                let mono = s.format.font_id.family == egui::FontFamily::Monospace;
                (text, mono, s.format.italics)
            })
            .collect();
        assert_eq!(
            parts,
            [
                ("the ", false, false),
                ("a*b", true, false),
                (" line, ", false, false),
                ("strong", false, false),
                (" and ", false, false),
                ("slanted", false, true),
            ]
        );
        assert!(!job.text.contains('`'));
    }
}
