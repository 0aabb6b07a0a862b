//! The circuit drawn and animated from the trace: pump, pressure line, safety valve, motor, load
//! and tank. The line is coloured by p1 on a stated scale, the valve's spool is drawn at its x
//! with the port opening visible, the flow arrows are sized by Q1, Q2 and Q3, and the motor's
//! shaft turns with n2 (its angle is the integral of ω2 over the trace).

use eframe::egui::{
    self, Align2, Color32, FontId, Pos2, Rect, Stroke, StrokeKind, Vec2, pos2, vec2,
};
use egui_plot::{Legend, Line, Plot, PlotPoints, VLine};
use hydrodrive_core::params::{Params, ValveKind};
use hydrodrive_core::trace::{M3_S_TO_LPM, Trace};

/// Full scale of the line's colour [MPa]: blue at 0, red at this and above.
pub const PRESSURE_SCALE_MPA: f64 = 40.0;
/// Flow for a full-length arrow [l/min].
const FLOW_SCALE_LPM: f64 = 150.0;

/// The colour of pressure `p_mpa` on the line's scale.
pub fn pressure_colour(p_mpa: f64) -> Color32 {
    let s = (p_mpa / PRESSURE_SCALE_MPA).clamp(0.0, 1.0) as f32;
    // Blue → green → yellow → red.
    let stops = [
        (0.0, [40, 90, 220]),
        (0.33, [40, 180, 120]),
        (0.66, [230, 200, 40]),
        (1.0, [220, 40, 40]),
    ];
    let k = stops.windows(2).position(|w| s <= w[1].0).unwrap_or(2);
    let (a, b) = (stops[k], stops[k + 1]);
    let f = (s - a.0) / (b.0 - a.0);
    let mix = |i: usize| (a.1[i] as f32 + f * (b.1[i] as f32 - a.1[i] as f32)) as u8;
    Color32::from_rgb(mix(0), mix(1), mix(2))
}

/// The shaft angle at row `i` [rad]: the trapezoidal integral of ω2 from the trace's start.
pub fn shaft_angle(trace: &Trace, i: usize) -> f64 {
    (1..=i.min(trace.len().saturating_sub(1)))
        .map(|k| {
            0.5 * (trace.t_s[k] - trace.t_s[k - 1])
                * (trace.omega2_rad_s[k] + trace.omega2_rad_s[k - 1])
        })
        .sum()
}

fn arrow(p: &egui::Painter, from: Pos2, dir: Vec2, len: f32, c: Color32) {
    if len < 1.0 {
        return;
    }
    let tip = from + dir * len;
    p.line_segment([from, tip], Stroke::new(3.0, c));
    let n = vec2(-dir.y, dir.x);
    p.add(egui::Shape::convex_polygon(
        vec![tip + dir * 8.0, tip + n * 6.0, tip - n * 6.0],
        c,
        Stroke::NONE,
    ));
}

/// Draws the circuit at row `i` of `trace` into `rect`.
pub fn schematic_ui(
    ui: &mut egui::Ui,
    rect: Rect,
    trace: &Trace,
    params: &Params,
    i: usize,
    angle: f64,
) {
    let p = ui.painter_at(rect);
    let text = ui.visuals().text_color();
    let dim = Color32::from_gray(120);
    let font = FontId::proportional(13.0);
    p.rect_filled(rect, 4.0, ui.visuals().extreme_bg_color);
    if trace.is_empty() {
        return;
    }
    let i = i.min(trace.len() - 1);
    let (p1, q1, q2, q3) = (
        trace.p1_pa[i] * 1e-6,
        trace.q1_m3_s[i] * M3_S_TO_LPM,
        trace.q2_m3_s[i] * M3_S_TO_LPM,
        trace.q3_m3_s[i] * M3_S_TO_LPM,
    );
    let (x_mm, n2) = (trace.valve_x_m[i] * 1e3, trace.n2_rpm(i));
    let at = |fx: f32, fy: f32| {
        pos2(
            rect.left() + fx * rect.width(),
            rect.top() + fy * rect.height(),
        )
    };
    let line_c = pressure_colour(p1);
    let line_w = 10.0;
    // The pressure line: pump → junction → motor, and a branch up to the valve.
    let (pump, junction, motor, valve) = (at(0.14, 0.6), at(0.5, 0.6), at(0.8, 0.6), at(0.5, 0.25));
    p.line_segment([pump, motor], Stroke::new(line_w, line_c));
    p.line_segment(
        [junction, valve + vec2(0.0, 40.0)],
        Stroke::new(line_w, line_c),
    );
    // Tank along the bottom, the returns drawn thin.
    let tank = Rect::from_min_max(at(0.08, 0.86), at(0.92, 0.95));
    p.rect_filled(tank, 2.0, Color32::from_rgb(40, 60, 90));
    p.text(
        tank.center(),
        Align2::CENTER_CENTER,
        "tank",
        font.clone(),
        text,
    );
    let ret = Stroke::new(2.0, dim);
    p.line_segment([pump + vec2(0.0, 30.0), pos2(pump.x, tank.top())], ret);
    p.line_segment([motor + vec2(0.0, 36.0), pos2(motor.x, tank.top())], ret);
    p.line_segment(
        [
            valve + vec2(60.0, 0.0),
            pos2(rect.left() + 0.64 * rect.width(), valve.y),
        ],
        ret,
    );
    p.line_segment(
        [
            pos2(rect.left() + 0.64 * rect.width(), valve.y),
            pos2(rect.left() + 0.64 * rect.width(), tank.top()),
        ],
        ret,
    );
    // Pump: a circle with its delivery arrow.
    p.circle(
        pump,
        30.0,
        ui.visuals().widgets.inactive.bg_fill,
        Stroke::new(2.0, text),
    );
    p.text(pump, Align2::CENTER_CENTER, "pump", font.clone(), text);
    let flow_len = |q: f64| (q.abs() / FLOW_SCALE_LPM).min(1.5) as f32 * 0.12 * rect.width();
    arrow(
        &p,
        pump + vec2(36.0, -22.0),
        vec2(q1.signum() as f32, 0.0),
        flow_len(q1),
        Color32::from_rgb(148, 103, 189),
    );
    p.text(
        pump + vec2(40.0, -44.0),
        Align2::LEFT_BOTTOM,
        format!("Q1 {q1:.0} l/min"),
        font.clone(),
        text,
    );
    // Motor: a circle with a spoke turning with the shaft, and the load.
    p.circle(
        motor,
        36.0,
        ui.visuals().widgets.inactive.bg_fill,
        Stroke::new(2.0, text),
    );
    let spoke = vec2(angle.cos() as f32, -angle.sin() as f32) * 30.0;
    p.line_segment(
        [motor - spoke, motor + spoke],
        Stroke::new(4.0, Color32::from_rgb(44, 160, 44)),
    );
    p.circle_filled(motor, 4.0, text);
    p.text(
        motor + vec2(0.0, -64.0),
        Align2::CENTER_BOTTOM,
        format!(
            "motor {:.0} cm³  n2 {n2:.0} rpm",
            params.motor.displacement_cm3
        ),
        font.clone(),
        text,
    );
    arrow(
        &p,
        motor + vec2(-150.0, -22.0),
        vec2(q2.signum() as f32, 0.0),
        flow_len(q2),
        Color32::from_rgb(23, 190, 207),
    );
    p.text(
        motor + vec2(-150.0, -40.0),
        Align2::LEFT_BOTTOM,
        format!("Q2 {q2:.0} l/min"),
        font.clone(),
        text,
    );
    let load = Rect::from_center_size(motor + vec2(80.0, 0.0), vec2(44.0, 44.0));
    p.line_segment(
        [motor + vec2(36.0, 0.0), load.left_center()],
        Stroke::new(5.0, dim),
    );
    p.rect_filled(load, 3.0, Color32::from_rgb(110, 80, 50));
    let load_kind = match params.load.kind {
        hydrodrive_core::params::LoadKind::Reactive => "load",
        hydrodrive_core::params::LoadKind::Active => "hanging load",
    };
    p.text(
        load.center_bottom() + vec2(0.0, 4.0),
        Align2::CENTER_TOP,
        format!("{load_kind} {:.0} N·m", trace.mc_nm[i]),
        font.clone(),
        text,
    );
    // Safety valve: body, port on the right, spool drawn at its travel, spring above.
    let stroke_mm = params.valve.stroke_mm.max(1e-3);
    let body = Rect::from_center_size(valve, vec2(70.0, 80.0));
    p.rect_stroke(body, 3.0, Stroke::new(2.0, text), StrokeKind::Inside);
    let travel = (x_mm / stroke_mm).clamp(0.0, 1.0) as f32 * 50.0;
    let spool = Rect::from_min_size(
        pos2(body.left() + 8.0, body.bottom() - 22.0 - travel),
        vec2(54.0, 18.0),
    );
    let port_y =
        body.bottom() - 22.0 - (params.valve.overlap_mm / stroke_mm).clamp(0.0, 1.0) as f32 * 50.0;
    let open = x_mm > params.valve.overlap_mm;
    p.line_segment(
        [
            pos2(body.right() - 4.0, port_y),
            pos2(body.right() + 6.0, port_y),
        ],
        Stroke::new(
            3.0,
            if open {
                Color32::from_rgb(214, 39, 40)
            } else {
                dim
            },
        ),
    );
    p.rect_filled(spool, 2.0, line_c);
    for k in 0..5 {
        let y0 = body.top() + 4.0 + k as f32 * ((spool.top() - body.top() - 8.0) / 5.0);
        let y1 = y0 + (spool.top() - body.top() - 8.0) / 10.0;
        p.line_segment(
            [pos2(valve.x - 12.0, y0), pos2(valve.x + 12.0, y1)],
            Stroke::new(1.5, text),
        );
    }
    let kind = match params.valve.kind {
        ValveKind::Direct => "direct-acting safety valve",
        ValveKind::Pilot => "pilot-operated safety valve",
    };
    if params.valve.kind == ValveKind::Pilot {
        // The pilot stage: a small poppet on its stiff spring above the main stage's spring
        // chamber, fed through the balancing orifice (the dashed line) and draining to the tank.
        let pilot = Rect::from_center_size(body.center_top() + vec2(0.0, -30.0), vec2(34.0, 26.0));
        p.rect_stroke(pilot, 2.0, Stroke::new(2.0, text), StrokeKind::Inside);
        p.add(egui::Shape::convex_polygon(
            vec![
                pilot.center_bottom() + vec2(0.0, -2.0),
                pilot.center() + vec2(-6.0, 0.0),
                pilot.center() + vec2(6.0, 0.0),
            ],
            line_c,
            Stroke::NONE,
        ));
        for k in 0..3 {
            let y = pilot.top() + 3.0 + k as f32 * 3.0;
            p.line_segment(
                [
                    pos2(pilot.center().x - 8.0, y),
                    pos2(pilot.center().x + 8.0, y + 2.0),
                ],
                Stroke::new(1.0, text),
            );
        }
        p.add(egui::Shape::dashed_line(
            &[
                body.left_bottom() + vec2(-6.0, -4.0),
                body.left_top() + vec2(-6.0, 0.0),
                pilot.left_center(),
            ],
            Stroke::new(1.5, dim),
            4.0,
            3.0,
        ));
        p.line_segment(
            [pilot.right_center(), pilot.right_center() + vec2(20.0, 0.0)],
            ret,
        );
        p.text(
            pilot.right_top() + vec2(6.0, -4.0),
            Align2::LEFT_BOTTOM,
            "pilot",
            font.clone(),
            dim,
        );
    }
    p.text(
        body.left_top() + vec2(-8.0, 0.0),
        Align2::RIGHT_TOP,
        kind,
        font.clone(),
        text,
    );
    p.text(
        body.left_center() + vec2(-8.0, 10.0),
        Align2::RIGHT_TOP,
        format!(
            "x {x_mm:.2} mm, port {}",
            if open {
                format!("open {:.2} mm", x_mm - params.valve.overlap_mm)
            } else {
                "shut".to_owned()
            }
        ),
        font.clone(),
        text,
    );
    arrow(
        &p,
        body.right_top() + vec2(12.0, 18.0),
        vec2(1.0, 0.0),
        flow_len(q3),
        Color32::from_rgb(214, 39, 40),
    );
    p.text(
        body.right_top() + vec2(12.0, 0.0),
        Align2::LEFT_BOTTOM,
        format!("Q3 {q3:.0} l/min"),
        font.clone(),
        text,
    );
    // The pressure, and the colour scale it is drawn on.
    p.text(
        junction + vec2(0.0, 14.0),
        Align2::CENTER_TOP,
        format!("p1 {p1:.1} MPa  at t = {:.4} s", trace.t_s[i]),
        font.clone(),
        text,
    );
    let bar = Rect::from_min_size(at(0.04, 0.06), vec2(0.22 * rect.width(), 10.0));
    let n = 40;
    for k in 0..n {
        let r = Rect::from_min_size(
            bar.min + vec2(k as f32 * bar.width() / n as f32, 0.0),
            vec2(bar.width() / n as f32 + 0.5, bar.height()),
        );
        p.rect_filled(
            r,
            0.0,
            pressure_colour(PRESSURE_SCALE_MPA * (k as f64 + 0.5) / n as f64),
        );
    }
    p.text(
        bar.left_bottom() + vec2(0.0, 2.0),
        Align2::LEFT_TOP,
        "0",
        font.clone(),
        dim,
    );
    p.text(
        bar.right_bottom() + vec2(0.0, 2.0),
        Align2::RIGHT_TOP,
        format!(">= {PRESSURE_SCALE_MPA:.0} MPa"),
        font.clone(),
        dim,
    );
    p.text(
        bar.center_top() + vec2(0.0, -2.0),
        Align2::CENTER_BOTTOM,
        "line colour: p1",
        font,
        dim,
    );
}

/// The schematic view: the circuit at one instant above a p1/Q3 plot that picks it. Live, the
/// instant is the newest sample; on a finished run it is the plot's cursor or the slider.
pub fn schematic_view_ui(
    ui: &mut egui::Ui,
    trace: &Trace,
    params: &Params,
    follow_latest: bool,
    scrub_t: &mut Option<f64>,
) {
    if trace.is_empty() {
        return;
    }
    let n = trace.len();
    let (t0, t_end) = (trace.t_s[0], trace.t_s[n - 1]);
    let i = if follow_latest {
        n - 1
    } else {
        scrub_t.and_then(|t| trace.index_at(t)).unwrap_or(n - 1)
    };
    let h = (ui.available_height() * 0.58).max(240.0);
    let (rect, resp) = ui.allocate_exact_size(vec2(ui.available_width(), h), egui::Sense::hover());
    schematic_ui(ui, rect, trace, params, i, shaft_angle(trace, i));
    // What the picture shows, in words: for screen readers and the UI tests.
    let x_mm = trace.valve_x_m[i] * 1e3;
    let port = if x_mm > params.valve.overlap_mm {
        "port open"
    } else {
        "port shut"
    };
    let words = format!(
        "Schematic at t = {:.4} s: p1 {:.1} MPa, spool x {x_mm:.2} mm, {port}, Q1 {:.0}, Q2 {:.0}, Q3 {:.0} l/min, n2 {:.0} rpm",
        trace.t_s[i],
        trace.p1_pa[i] * 1e-6,
        trace.q1_m3_s[i] * M3_S_TO_LPM,
        trace.q2_m3_s[i] * M3_S_TO_LPM,
        trace.q3_m3_s[i] * M3_S_TO_LPM,
        trace.n2_rpm(i)
    );
    resp.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Label, true, &words));
    if !follow_latest {
        let mut t = scrub_t.unwrap_or(t_end);
        let label = ui.label("scrub time");
        if ui
            .add(
                egui::Slider::new(&mut t, t0..=t_end)
                    .suffix(" s")
                    .max_decimals(4),
            )
            .labelled_by(label.id)
            .on_hover_text("Pick the instant the schematic shows; or hover over the plot below.")
            .changed()
        {
            *scrub_t = Some(t);
        }
    }
    let t_i = trace.t_s[i];
    let p1: Vec<[f64; 2]> = (0..n)
        .map(|k| [trace.t_s[k], trace.p1_pa[k] * 1e-6])
        .collect();
    let q3: Vec<[f64; 2]> = (0..n)
        .map(|k| [trace.t_s[k], trace.q3_m3_s[k] * M3_S_TO_LPM])
        .collect();
    let shown = Plot::new("schematic-scrub")
        .height(ui.available_height().max(80.0))
        .legend(Legend::default().position(egui_plot::Corner::RightTop))
        .x_axis_label("t [s]")
        .allow_scroll(false)
        .show(ui, |pu| {
            pu.line(
                Line::new("p1 [MPa]", PlotPoints::from(p1)).color(Color32::from_rgb(31, 119, 180)),
            );
            pu.line(
                Line::new("Q3 [l/min]", PlotPoints::from(q3)).color(Color32::from_rgb(214, 39, 40)),
            );
            pu.vline(VLine::new("shown", t_i).color(Color32::from_gray(200)));
            pu.pointer_coordinate()
        });
    // The pointer's coordinate is given wherever the pointer is: only a hover over the plot
    // scrubs.
    let hovered = shown.inner.filter(|_| shown.response.hovered());
    if !follow_latest && let Some(pt) = hovered {
        *scrub_t = Some(pt.x.clamp(t0, t_end));
    }
}
