//! The circuit drawn and animated from the trace: pump, pressure line, safety valve, motor, load
//! and tank. The line is coloured by p1 on a stated scale, the valve's spool is drawn at its x
//! with the port opening visible, the flow arrows are sized by Q1, Q2 and Q3, and the motor's
//! shaft turns with n2 (its angle is the integral of ω2 over the trace).
//!
//! Drawn in parts: what the row shows (`Instant`), where each part stands in the rectangle
//! (`Places`), and a `Draw` method per symbol group, painted in a fixed order.

use eframe::egui::{
    self, Align2, Color32, FontId, Pos2, Rect, Stroke, StrokeKind, Vec2, pos2, vec2,
};
use egui_plot::{Legend, Line, Plot, PlotPoints, VLine};
use hydrodrive_core::params::{LoadKind, Params, Valve, ValveKind};
use hydrodrive_core::trace::{M3_S_TO_LPM, Trace};
use std::ops::RangeInclusive;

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

/// Draws the circuit at row `i` of `trace` into `rect`.
pub fn schematic_ui(
    ui: &mut egui::Ui,
    rect: Rect,
    trace: &Trace,
    params: &Params,
    i: usize,
    angle: f64,
) {
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 4.0, ui.visuals().extreme_bg_color);
    if trace.is_empty() {
        return;
    }
    let now = Instant::at(trace, i);
    let at = Places::in_rect(rect);
    let d = Draw {
        painter,
        ink: ui.visuals().text_color(),
        dim: Color32::from_gray(120),
        body: ui.visuals().widgets.inactive.bg_fill,
        font: FontId::proportional(13.0),
        line: pressure_colour(now.p1_mpa),
        width: rect.width(),
    };
    d.pressure_line(&at);
    d.tank_and_returns(&at);
    d.pump(at.pump, now.q1_lpm);
    d.motor_and_load(at.motor, params, &now, angle);
    d.safety_valve(at.valve, &params.valve, &now);
    d.pressure_and_scale(&at, &now);
}

/// The drive at one row of its trace, in the units the drawing shows.
struct Instant {
    t_s: f64,
    p1_mpa: f64,
    q1_lpm: f64,
    q2_lpm: f64,
    q3_lpm: f64,
    x_mm: f64,
    n2_rpm: f64,
    mc_nm: f64,
}

impl Instant {
    /// Row `i` of a trace that is not empty (the last row past its end).
    fn at(trace: &Trace, i: usize) -> Self {
        let i = i.min(trace.len() - 1);
        Self {
            t_s: trace.t_s[i],
            p1_mpa: trace.p1_pa[i] * 1e-6,
            q1_lpm: trace.q1_m3_s[i] * M3_S_TO_LPM,
            q2_lpm: trace.q2_m3_s[i] * M3_S_TO_LPM,
            q3_lpm: trace.q3_m3_s[i] * M3_S_TO_LPM,
            x_mm: trace.valve_x_m[i] * 1e3,
            n2_rpm: trace.n2_rpm(i),
            mc_nm: trace.mc_nm[i],
        }
    }

    /// Whether the valve's port is open: the spool past its overlap.
    fn port_open(&self, valve: &Valve) -> bool {
        self.x_mm > valve.overlap_mm
    }
}

/// Where the parts stand in the rectangle: fixed fractions of it, the symbols at a fixed size.
struct Places {
    pump: Pos2,
    junction: Pos2,
    motor: Pos2,
    valve: Pos2,
    tank: Rect,
    /// The x of the valve's drain down to the tank.
    drain_x: f32,
    /// The colour scale's bar, in the top left corner.
    scale: Rect,
}

impl Places {
    fn in_rect(rect: Rect) -> Self {
        let at = |fx: f32, fy: f32| {
            pos2(
                rect.left() + fx * rect.width(),
                rect.top() + fy * rect.height(),
            )
        };
        Self {
            pump: at(0.14, 0.6),
            junction: at(0.5, 0.6),
            motor: at(0.8, 0.6),
            valve: at(0.5, 0.25),
            tank: Rect::from_min_max(at(0.08, 0.86), at(0.92, 0.95)),
            drain_x: rect.left() + 0.64 * rect.width(),
            scale: Rect::from_min_size(at(0.04, 0.06), vec2(0.22 * rect.width(), 10.0)),
        }
    }
}

/// What every part is drawn with.
struct Draw {
    painter: egui::Painter,
    ink: Color32,
    dim: Color32,
    /// The fill of the pump's and the motor's circles.
    body: Color32,
    font: FontId,
    /// The pressure line's colour, p1's: the valve's spool and the pilot's poppet share it.
    line: Color32,
    /// The rectangle's width: the arrows' lengths scale with it.
    width: f32,
}

impl Draw {
    fn text(&self, at: Pos2, align: Align2, text: impl ToString, colour: Color32) {
        self.painter
            .text(at, align, text, self.font.clone(), colour);
    }

    /// The thin stroke of a return to the tank.
    fn ret(&self) -> Stroke {
        Stroke::new(2.0, self.dim)
    }

    /// A flow arrow from `from` along `dir`, its length `q` on the flow scale (at most 1.5 of
    /// it); none for a trickle under a pixel.
    fn flow_arrow(&self, from: Pos2, dir: Vec2, q_lpm: f64, c: Color32) {
        let len = (q_lpm.abs() / FLOW_SCALE_LPM).min(1.5) as f32 * 0.12 * self.width;
        if len < 1.0 {
            return;
        }
        let tip = from + dir * len;
        self.painter.line_segment([from, tip], Stroke::new(3.0, c));
        let n = vec2(-dir.y, dir.x);
        self.painter.add(egui::Shape::convex_polygon(
            vec![tip + dir * 8.0, tip + n * 6.0, tip - n * 6.0],
            c,
            Stroke::NONE,
        ));
    }

    /// The pressure line: pump → junction → motor, and a branch up to the valve.
    fn pressure_line(&self, at: &Places) {
        let stroke = Stroke::new(10.0, self.line);
        self.painter.line_segment([at.pump, at.motor], stroke);
        self.painter
            .line_segment([at.junction, at.valve + vec2(0.0, 40.0)], stroke);
    }

    /// The tank along the bottom, and the returns to it drawn thin.
    fn tank_and_returns(&self, at: &Places) {
        self.painter
            .rect_filled(at.tank, 2.0, Color32::from_rgb(40, 60, 90));
        self.text(at.tank.center(), Align2::CENTER_CENTER, "tank", self.ink);
        let (ret, tank_y, drain_x) = (self.ret(), at.tank.top(), at.drain_x);
        self.painter
            .line_segment([at.pump + vec2(0.0, 30.0), pos2(at.pump.x, tank_y)], ret);
        self.painter
            .line_segment([at.motor + vec2(0.0, 36.0), pos2(at.motor.x, tank_y)], ret);
        self.painter
            .line_segment([at.valve + vec2(60.0, 0.0), pos2(drain_x, at.valve.y)], ret);
        self.painter
            .line_segment([pos2(drain_x, at.valve.y), pos2(drain_x, tank_y)], ret);
    }

    /// The pump: a circle with its delivery arrow.
    fn pump(&self, pump: Pos2, q1_lpm: f64) {
        self.painter
            .circle(pump, 30.0, self.body, Stroke::new(2.0, self.ink));
        self.text(pump, Align2::CENTER_CENTER, "pump", self.ink);
        self.flow_arrow(
            pump + vec2(36.0, -22.0),
            vec2(q1_lpm.signum() as f32, 0.0),
            q1_lpm,
            Color32::from_rgb(148, 103, 189),
        );
        self.text(
            pump + vec2(40.0, -44.0),
            Align2::LEFT_BOTTOM,
            format!("Q1 {q1_lpm:.0} l/min"),
            self.ink,
        );
    }

    /// The motor: a circle with a spoke turned to the shaft's `angle`, its inflow, and the load
    /// on its shaft.
    fn motor_and_load(&self, motor: Pos2, params: &Params, now: &Instant, angle: f64) {
        self.painter
            .circle(motor, 36.0, self.body, Stroke::new(2.0, self.ink));
        let spoke = vec2(angle.cos() as f32, -angle.sin() as f32) * 30.0;
        self.painter.line_segment(
            [motor - spoke, motor + spoke],
            Stroke::new(4.0, Color32::from_rgb(44, 160, 44)),
        );
        self.painter.circle_filled(motor, 4.0, self.ink);
        self.text(
            motor + vec2(0.0, -64.0),
            Align2::CENTER_BOTTOM,
            format!(
                "motor {:.0} cm³  n2 {:.0} rpm",
                params.motor.displacement_cm3, now.n2_rpm
            ),
            self.ink,
        );
        let q2 = now.q2_lpm;
        self.flow_arrow(
            motor + vec2(-150.0, -22.0),
            vec2(q2.signum() as f32, 0.0),
            q2,
            Color32::from_rgb(23, 190, 207),
        );
        self.text(
            motor + vec2(-150.0, -40.0),
            Align2::LEFT_BOTTOM,
            format!("Q2 {q2:.0} l/min"),
            self.ink,
        );
        let load = Rect::from_center_size(motor + vec2(80.0, 0.0), vec2(44.0, 44.0));
        self.painter.line_segment(
            [motor + vec2(36.0, 0.0), load.left_center()],
            Stroke::new(5.0, self.dim),
        );
        self.painter
            .rect_filled(load, 3.0, Color32::from_rgb(110, 80, 50));
        let load_kind = match params.load.kind {
            LoadKind::Reactive => "load",
            LoadKind::Active => "hanging load",
        };
        self.text(
            load.center_bottom() + vec2(0.0, 4.0),
            Align2::CENTER_TOP,
            format!("{load_kind} {:.0} N·m", now.mc_nm),
            self.ink,
        );
    }

    /// The safety valve: body, port on the right (red while open), spool drawn at its travel,
    /// spring above, the pilot stage if it has one; its words and its outflow.
    fn safety_valve(&self, centre: Pos2, valve: &Valve, now: &Instant) {
        let stroke_mm = valve.stroke_mm.max(1e-3);
        let body = Rect::from_center_size(centre, vec2(70.0, 80.0));
        self.painter
            .rect_stroke(body, 3.0, Stroke::new(2.0, self.ink), StrokeKind::Inside);
        let travel = (now.x_mm / stroke_mm).clamp(0.0, 1.0) as f32 * 50.0;
        let spool = Rect::from_min_size(
            pos2(body.left() + 8.0, body.bottom() - 22.0 - travel),
            vec2(54.0, 18.0),
        );
        let port_y =
            body.bottom() - 22.0 - (valve.overlap_mm / stroke_mm).clamp(0.0, 1.0) as f32 * 50.0;
        let open = now.port_open(valve);
        let port = if open {
            Color32::from_rgb(214, 39, 40)
        } else {
            self.dim
        };
        self.painter.line_segment(
            [
                pos2(body.right() - 4.0, port_y),
                pos2(body.right() + 6.0, port_y),
            ],
            Stroke::new(3.0, port),
        );
        self.painter.rect_filled(spool, 2.0, self.line);
        for k in 0..5 {
            let y0 = body.top() + 4.0 + k as f32 * ((spool.top() - body.top() - 8.0) / 5.0);
            let y1 = y0 + (spool.top() - body.top() - 8.0) / 10.0;
            self.painter.line_segment(
                [pos2(centre.x - 12.0, y0), pos2(centre.x + 12.0, y1)],
                Stroke::new(1.5, self.ink),
            );
        }
        if valve.kind == ValveKind::Pilot {
            self.pilot_stage(body);
        }
        let kind = match valve.kind {
            ValveKind::Direct => "direct-acting safety valve",
            ValveKind::Pilot => "pilot-operated safety valve",
        };
        self.text(
            body.left_top() + vec2(-8.0, 0.0),
            Align2::RIGHT_TOP,
            kind,
            self.ink,
        );
        let port = if open {
            format!("open {:.2} mm", now.x_mm - valve.overlap_mm)
        } else {
            "shut".to_owned()
        };
        self.text(
            body.left_center() + vec2(-8.0, 10.0),
            Align2::RIGHT_TOP,
            format!("x {:.2} mm, port {port}", now.x_mm),
            self.ink,
        );
        self.flow_arrow(
            body.right_top() + vec2(12.0, 18.0),
            vec2(1.0, 0.0),
            now.q3_lpm,
            Color32::from_rgb(214, 39, 40),
        );
        self.text(
            body.right_top() + vec2(12.0, 0.0),
            Align2::LEFT_BOTTOM,
            format!("Q3 {:.0} l/min", now.q3_lpm),
            self.ink,
        );
    }

    /// The pilot stage above the main stage's `body`: a small poppet on its stiff spring above
    /// the spring chamber, fed through the balancing orifice (the dashed line) and draining to
    /// the tank.
    fn pilot_stage(&self, body: Rect) {
        let pilot = Rect::from_center_size(body.center_top() + vec2(0.0, -30.0), vec2(34.0, 26.0));
        self.painter
            .rect_stroke(pilot, 2.0, Stroke::new(2.0, self.ink), StrokeKind::Inside);
        self.painter.add(egui::Shape::convex_polygon(
            vec![
                pilot.center_bottom() + vec2(0.0, -2.0),
                pilot.center() + vec2(-6.0, 0.0),
                pilot.center() + vec2(6.0, 0.0),
            ],
            self.line,
            Stroke::NONE,
        ));
        for k in 0..3 {
            let y = pilot.top() + 3.0 + k as f32 * 3.0;
            self.painter.line_segment(
                [
                    pos2(pilot.center().x - 8.0, y),
                    pos2(pilot.center().x + 8.0, y + 2.0),
                ],
                Stroke::new(1.0, self.ink),
            );
        }
        self.painter.add(egui::Shape::dashed_line(
            &[
                body.left_bottom() + vec2(-6.0, -4.0),
                body.left_top() + vec2(-6.0, 0.0),
                pilot.left_center(),
            ],
            Stroke::new(1.5, self.dim),
            4.0,
            3.0,
        ));
        self.painter.line_segment(
            [pilot.right_center(), pilot.right_center() + vec2(20.0, 0.0)],
            self.ret(),
        );
        self.text(
            pilot.right_top() + vec2(6.0, -4.0),
            Align2::LEFT_BOTTOM,
            "pilot",
            self.dim,
        );
    }

    /// The pressure and the time under the junction, and the colour scale the line is drawn
    /// on in the top left corner.
    fn pressure_and_scale(&self, at: &Places, now: &Instant) {
        self.text(
            at.junction + vec2(0.0, 14.0),
            Align2::CENTER_TOP,
            format!("p1 {:.1} MPa  at t = {:.4} s", now.p1_mpa, now.t_s),
            self.ink,
        );
        let bar = at.scale;
        pressure_bar(&self.painter, bar);
        self.text(
            bar.left_bottom() + vec2(0.0, 2.0),
            Align2::LEFT_TOP,
            "0",
            self.dim,
        );
        self.text(
            bar.right_bottom() + vec2(0.0, 2.0),
            Align2::RIGHT_TOP,
            format!(">= {PRESSURE_SCALE_MPA:.0} MPa"),
            self.dim,
        );
        self.text(
            bar.center_top() + vec2(0.0, -2.0),
            Align2::CENTER_BOTTOM,
            "line colour: p1",
            self.dim,
        );
    }
}

/// The pressure colour scale from 0 to `PRESSURE_SCALE_MPA`, left to right across `bar`, in
/// 40 bands.
pub fn pressure_bar(painter: &egui::Painter, bar: Rect) {
    let n = 40;
    for k in 0..n {
        let r = Rect::from_min_size(
            bar.min + vec2(k as f32 * bar.width() / n as f32, 0.0),
            vec2(bar.width() / n as f32 + 0.5, bar.height()),
        );
        painter.rect_filled(
            r,
            0.0,
            pressure_colour(PRESSURE_SCALE_MPA * (f64::from(k) + 0.5) / f64::from(n)),
        );
    }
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
    let times = trace.t_s[0]..=trace.t_s[n - 1];
    let i = if follow_latest {
        n - 1
    } else {
        scrub_t.and_then(|t| trace.index_at(t)).unwrap_or(n - 1)
    };
    let h = (ui.available_height() * 0.58).max(240.0);
    let (rect, resp) = ui.allocate_exact_size(vec2(ui.available_width(), h), egui::Sense::hover());
    schematic_ui(ui, rect, trace, params, i, shaft_angle(trace, i));
    // What the picture shows, in words: for screen readers and the UI tests.
    let words = Instant::at(trace, i).words(&params.valve);
    resp.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Label, true, &words));
    if !follow_latest {
        scrub_slider(ui, times.clone(), scrub_t);
    }
    let hovered = scrub_plot(ui, trace, trace.t_s[i]);
    if !follow_latest && let Some(t) = hovered {
        *scrub_t = Some(t.clamp(*times.start(), *times.end()));
    }
}

impl Instant {
    /// What the schematic shows at this instant, in words.
    fn words(&self, valve: &Valve) -> String {
        let port = if self.port_open(valve) {
            "port open"
        } else {
            "port shut"
        };
        format!(
            "Schematic at t = {:.4} s: p1 {:.1} MPa, spool x {:.2} mm, {port}, Q1 {:.0}, Q2 {:.0}, Q3 {:.0} l/min, n2 {:.0} rpm",
            self.t_s, self.p1_mpa, self.x_mm, self.q1_lpm, self.q2_lpm, self.q3_lpm, self.n2_rpm
        )
    }
}

/// The slider that picks the instant shown on a finished run, over `times` [s].
fn scrub_slider(ui: &mut egui::Ui, times: RangeInclusive<f64>, scrub_t: &mut Option<f64>) {
    let mut t = scrub_t.unwrap_or(*times.end());
    let label = ui.label("scrub time");
    if ui
        .add(
            egui::Slider::new(&mut t, times)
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

/// p1 and Q3 over the whole trace with a line at the instant shown, `t_shown` [s]; the time
/// under the pointer while it hovers over the plot.
fn scrub_plot(ui: &mut egui::Ui, trace: &Trace, t_shown: f64) -> Option<f64> {
    let n = trace.len();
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
            pu.vline(VLine::new("shown", t_shown).color(Color32::from_gray(200)));
            pu.pointer_coordinate()
        });
    // The pointer's coordinate is given wherever the pointer is: only a hover over the plot
    // scrubs.
    shown
        .inner
        .filter(|_| shown.response.hovered())
        .map(|pt| pt.x)
}
