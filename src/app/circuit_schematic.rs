//! Any circuit drawn and animated from its trace: each element's ISO 1219-1 symbol on the cell
//! the core's layout (`hydrodrive_core::circuit::layout`) gives it, each node's wire coloured
//! by its pressure on the paper drive's scale (`schematic::pressure_colour`), flow arrows sized
//! by the elements' flows, a motor's shaft turned by the integral of its speed, a distributor's
//! squares shifted by its spool's travel and a cylinder's piston at its position.
//!
//! A pure drawing function of the circuit, its trace and the row shown: the layout is the
//! core's (tested there for crossings and overlaps), this file only scales it into the
//! rectangle and paints. Inside a cell the symbols keep one scale; the channels between
//! columns and the bands between rows stretch to fill the rectangle, so a wide rectangle
//! spreads the drawing rather than blowing the symbols up.

use super::schematic::{pressure_bar, pressure_colour};
use eframe::egui::{
    self, Align2, Color32, FontId, Pos2, Rect, Shape, Stroke, StrokeKind, pos2, vec2,
};
use hydrodrive_core::circuit::layout::{
    self, CIRCLE_R, CYL_HALF_W, Layout, Place, Point, SIDE_X, SIDE_Y, Side, VALVE_HALF_W,
    VALVE_MID_Y,
};
use hydrodrive_core::circuit::preset::ElementSpec;
use hydrodrive_core::circuit::sim::CircuitTrace;
use hydrodrive_core::circuit::{Circuit, Placed};
use hydrodrive_core::model::element::Kind;

/// The flow of a full-size arrow [l/min]; arrows grow with the square root of the flow, so
/// that a pilot's trickle and a pump's delivery are both seen.
pub const FLOW_SCALE_LPM: f64 = 100.0;

/// The height of the legend's strip along the bottom [px].
const LEGEND_H: f32 = 34.0;

/// Room above the top row for its labels [px].
const LABELS_H: f32 = 22.0;

/// The largest scale of a symbol [px per grid unit]: a small circuit in a big rectangle is not
/// blown up past it.
const MAX_SCALE: f32 = 200.0;

/// The height of the distributor's squares (grid units; their width is 2·`VALVE_HALF_W`).
const VALVE_SQ: f64 = 0.16;

/// Draws `circuit` at `row` of `trace` into `rect`: symbols, wires, arrows, labels and the
/// legend. Draws the bare circuit (no colours, no arrows) if the trace is empty.
pub fn circuit_schematic_ui(
    painter: &egui::Painter,
    rect: Rect,
    circuit: &Circuit,
    trace: &CircuitTrace,
    row: usize,
) {
    let painter = painter.with_clip_rect(rect);
    let visuals = painter.ctx().global_style().visuals.clone();
    painter.rect_filled(rect, 4.0, visuals.extreme_bg_color);
    let l = layout::layout(circuit);
    let area = drawing_area(rect);
    let Some(map) = Map::new(&l, area) else {
        return;
    };
    let row = row.min(trace.t_s.len().saturating_sub(1));
    let values = Values { trace, row };
    let d = Draw {
        painter: &painter,
        map: &map,
        ink: visuals.text_color(),
        dim: visuals.weak_text_color(),
        paper: visuals.extreme_bg_color,
        w: (0.022 * map.s).clamp(2.0, 5.0),
        font: FontId::proportional((0.085 * map.s).clamp(10.0, 13.0)),
    };
    let colours = Colours {
        circuit,
        values: &values,
        dim: d.dim,
    };
    wires_and_leads(&d, &l, &colours);
    for (i, (place, e)) in l.places.iter().zip(&circuit.elements).enumerate() {
        let at = ElementAt {
            e,
            spec: circuit.preset.elements.get(i),
            values: &values,
        };
        let s = Sym::new(&d, place);
        let (extent, value) = symbol(&s, &at, place, &colours);
        if e.kind.name == "cylinder" {
            // Beside the barrel: above it the rod travels.
            s.label_beside(&e.id, value.as_deref());
        } else {
            s.label_above(extent, &e.id, value.as_deref());
        }
        port_arrows(&d, place, &at);
    }
    legend(
        &d,
        Rect::from_min_max(pos2(rect.min.x, area.max.y), rect.max),
        trace,
        row,
    );
}

/// The wires in their nodes' colours under the symbols, with their junctions; each element's
/// leads (to the tank thinner, in the tank's colour) and its tanks.
fn wires_and_leads(d: &Draw<'_>, l: &Layout, colours: &Colours<'_>) {
    for w in &l.wires {
        let c = colours.node(w.node);
        for line in &w.polylines {
            d.polyline(line, c, d.w);
        }
        for j in &w.junctions {
            d.painter.circle_filled(d.map.px(*j), d.w * 1.4, c);
        }
    }
    for place in &l.places {
        for port in &place.ports {
            let c = port.node.map_or(colours.tank(), |k| colours.node(k));
            let w = if port.node.is_some() { d.w } else { d.w * 0.7 };
            d.polyline(&port.lead, c, w);
            if port.side == Side::Bottom {
                d.tank(port.anchor());
            }
        }
    }
}

/// An element's symbol drawn at its state in the row shown; the half-height of what it draws
/// above its centre (grid units) for the label to clear, and the value its label shows.
fn symbol(
    s: &Sym<'_>,
    at: &ElementAt<'_>,
    place: &Place,
    colours: &Colours<'_>,
) -> (f64, Option<String>) {
    let flow_lpm = at.col("q").map(|q| q * 60e3);
    let flow_label = || flow_lpm.map(|q| format!("{} l/min", fixed(q, 1)));
    match at.e.kind.name {
        "pump" => {
            s.pump();
            (0.22, flow_label())
        }
        "motor" => {
            let angle = shaft_angle(
                at.values.trace,
                &format!("n_{}_rpm", at.e.id),
                at.values.row,
            );
            s.motor(angle);
            let rpm = at.col("n").map(|w| w * 60.0 / std::f64::consts::TAU);
            (0.3, rpm.map(|n| format!("{} rpm", fixed(n, 0))))
        }
        "relief_valve" => {
            let x = at.col("x").unwrap_or(0.0) * 1e3;
            let stroke: f64 = at.number("stroke_mm").unwrap_or(1.0).max(1e-9);
            let open = x > at.number("overlap_mm").unwrap_or(0.0);
            let pilot = at.pilot();
            s.relief((x / stroke).clamp(0.0, 1.0), open, pilot);
            (
                if pilot { 0.4 } else { 0.22 },
                flow_lpm.map(|q| format!("{} l/min, x {} mm", fixed(q, 1), fixed(x, 1))),
            )
        }
        "throttle" => {
            s.throttle(true);
            (0.12, flow_label())
        }
        "check_valve" => {
            let open = flow_lpm.is_some_and(|q| q > 0.05);
            s.check(at.number("cracking_mpa").is_some_and(|c| c > 0.0), open);
            (0.1, flow_label())
        }
        "line" => {
            s.line([
                colours.port(place, 0),
                at.part("p", "mid")
                    .map_or(colours.dim, |p| pressure_colour(p * 1e-6)),
                colours.port(place, 1),
            ]);
            let len = at.number("length_m").unwrap_or(0.0);
            let dia = at.number("diameter_mm").unwrap_or(0.0);
            (0.08, Some(format!("{len:.0} m × {dia:.0} mm")))
        }
        "accumulator" => {
            let full = at.number("volume_l").unwrap_or(1.0).max(1e-9);
            let oil = at
                .col("vol")
                .map_or(0.0, |v| (v * 1e3 / full).clamp(0.0, 1.0));
            let gas = at.part("p", "gas").map(|p| p * 1e-6);
            s.accumulator(
                oil,
                colours.port(place, 0),
                gas.map_or(colours.dim, pressure_colour),
            );
            (0.2, gas.map(|g| format!("gas {g:.1} MPa")))
        }
        "distributor" => {
            let stroke: f64 = at.number("stroke_mm").unwrap_or(1.0).max(1e-9);
            let u = at
                .col("x")
                .map_or(0.0, |x| (x * 1e3 / stroke).clamp(-1.0, 1.0));
            let centre = at.word("centre").unwrap_or_default();
            s.distributor(u, &centre);
            (0.44, Some(format!("{centre} centre, u {}", fixed(u, 2))))
        }
        "cylinder" => {
            let stroke: f64 = at.number("stroke_mm").unwrap_or(1.0).max(1e-9);
            let x = at.col("x").map_or(0.0, |x| x * 1e3);
            s.cylinder(
                (x / stroke).clamp(0.0, 1.0),
                [colours.port(place, 0), colours.port(place, 1)],
            );
            (0.0, Some(format!("x {} mm", fixed(x, 0))))
        }
        name => {
            s.unknown(name);
            (0.2, None)
        }
    }
}

/// Flow arrows at an element's ports: a through element's one flow at both ends, the others'
/// flow of each port.
fn port_arrows(d: &Draw<'_>, place: &Place, at: &ElementAt<'_>) {
    let kind = at.e.kind;
    let ports = kind.ports.len();
    for (j, port) in place.ports.iter().enumerate().take(ports) {
        let q = match kind.name {
            "line" => at
                .part("q", if j == 0 { "a" } else { "b" })
                .map(|q| if j == 0 { q } else { -q }),
            "distributor" | "cylinder" => at.part("q", kind.ports[j]),
            _ if ports <= 2 => at.col("q").map(|q| if j == 0 { q } else { -q }),
            _ => None,
        };
        if let Some(q) = q {
            d.flow_arrow(port, q * 60e3);
        }
    }
}

/// The symbol of an element of `kind` (its word choices `words`) alone in `rect`, at rest,
/// without leads' colours or labels: what a knob group shows beside its header.
pub fn element_icon(painter: &egui::Painter, rect: Rect, kind: &'static Kind, words: &[String]) {
    let ports = kind.ports.len();
    let part = layout::Part {
        kind,
        ports: (0..ports).map(Some).collect(),
        at: Some([0, 0]),
    };
    let l = layout::layout_parts(ports, &[part]);
    let Some(place) = l.places.first() else {
        return;
    };
    // One cell, grown so that the symbol (under half a cell) fills `rect`; the leads and the
    // cell's margins fall outside it and are clipped.
    let area = Rect::from_center_size(rect.center(), rect.size() * 2.4);
    let Some(map) = Map::new(&l, area) else {
        return;
    };
    let painter = painter.with_clip_rect(rect);
    let visuals = painter.ctx().global_style().visuals.clone();
    let d = Draw {
        painter: &painter,
        map: &map,
        ink: visuals.text_color(),
        dim: visuals.weak_text_color(),
        paper: visuals.panel_fill,
        w: 1.2,
        font: FontId::proportional(8.0),
    };
    let s = Sym::new(&d, place);
    let word = |field: &str| {
        kind.choices
            .iter()
            .position(|c| c.field == field)
            .and_then(|k| words.get(k).cloned())
            .unwrap_or_default()
    };
    let rest = pressure_colour(0.0);
    match kind.name {
        "pump" => s.pump(),
        "motor" => s.motor(0.0),
        "relief_valve" => s.relief(0.0, false, words.iter().any(|w| w == "pilot")),
        "throttle" => s.throttle(true),
        "check_valve" => s.check(true, false),
        "line" => s.line([rest; 3]),
        "accumulator" => s.accumulator(0.3, rest, rest),
        "distributor" => s.distributor(0.0, &word("centre")),
        "cylinder" => s.cylinder(0.3, [rest; 2]),
        other => s.unknown(other),
    }
}

/// Each element's box as [`circuit_schematic_ui`] draws it into `rect` [px], in element order:
/// its symbol, leads and label's cell (empty if the rectangle is too small to draw in).
pub fn symbol_boxes(rect: Rect, circuit: &Circuit) -> Vec<Rect> {
    let l = layout::layout(circuit);
    let Some(map) = Map::new(&l, drawing_area(rect)) else {
        return Vec::new();
    };
    l.places
        .iter()
        .map(|p| {
            let c = p.centre();
            Rect::from_two_pos(
                map.px([c[0] - SIDE_X, c[1] - SIDE_Y]),
                map.px([c[0] + SIDE_X, c[1] + SIDE_Y]),
            )
        })
        .collect()
}

/// Where the circuit goes in `rect`: above the legend's strip, below room for the top row's
/// labels.
fn drawing_area(rect: Rect) -> Rect {
    Rect::from_min_max(
        pos2(rect.min.x + 6.0, rect.min.y + 6.0 + LABELS_H),
        pos2(rect.max.x - 6.0, rect.max.y - LEGEND_H),
    )
}

/// `x` to `digits` decimals, without a "-0.0" for a value that rounds to zero.
fn fixed(x: f64, digits: usize) -> String {
    let text = format!("{x:.digits$}");
    if text
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        text.trim_start_matches('-').to_owned()
    } else {
        text
    }
}

/// The unit suffix of a column's prefix.
fn unit_of(prefix: &str) -> &'static str {
    match prefix {
        "p" => "mpa",
        "q" => "lpm",
        "x" => "mm",
        "n" => "rpm",
        "vol" => "l",
        _ => "",
    }
}

fn port_node(place: &Place, j: usize) -> Option<usize> {
    place.ports.get(j).and_then(|p| p.node)
}

/// The angle of a shaft at `row` [rad]: the trapezoidal integral of its speed column (SI,
/// rad/s) from the trace's start; 0 without the column.
pub fn shaft_angle(trace: &CircuitTrace, column: &str, row: usize) -> f64 {
    let Some(w) = trace.column(column) else {
        return 0.0;
    };
    let end = row
        .min(w.len().saturating_sub(1))
        .min(trace.t_s.len().saturating_sub(1));
    (1..=end)
        .map(|k| 0.5 * (trace.t_s[k] - trace.t_s[k - 1]) * (w[k] + w[k - 1]))
        .sum()
}

/// A trace's values at one row, by column name (SI).
struct Values<'a> {
    trace: &'a CircuitTrace,
    row: usize,
}

impl Values<'_> {
    fn get(&self, name: &str) -> Option<f64> {
        self.trace
            .column(name)
            .and_then(|c| c.get(self.row).copied())
            .filter(|v| v.is_finite())
    }
}

/// The colours of the wires: a node's by its pressure at the row shown (`dim` without it),
/// the tank's at zero.
struct Colours<'a> {
    circuit: &'a Circuit,
    values: &'a Values<'a>,
    dim: Color32,
}

impl Colours<'_> {
    fn node(&self, k: usize) -> Color32 {
        self.circuit
            .nodes
            .get(k)
            .and_then(|n| self.values.get(&format!("p_{}_mpa", n.name)))
            .map_or(self.dim, |pa| pressure_colour(pa * 1e-6))
    }

    fn tank(&self) -> Color32 {
        pressure_colour(0.0)
    }

    /// The colour of the wire at a place's port `j`: its node's, or the tank's.
    fn port(&self, place: &Place, j: usize) -> Color32 {
        port_node(place, j).map_or(self.tank(), |k| self.node(k))
    }
}

/// One element at the row shown: its preset's values by field, its trace's columns.
struct ElementAt<'a> {
    e: &'a Placed,
    spec: Option<&'a ElementSpec>,
    values: &'a Values<'a>,
}

impl ElementAt<'_> {
    /// The preset's value of a numeric field.
    fn number(&self, field: &str) -> Option<f64> {
        self.spec.and_then(|s| {
            self.e
                .kind
                .rows
                .iter()
                .position(|r| r.field() == field)
                .and_then(|k| s.numbers.get(k).copied())
        })
    }

    /// The preset's word for a choice.
    fn word(&self, field: &str) -> Option<String> {
        self.spec.and_then(|s| {
            self.e
                .kind
                .choices
                .iter()
                .position(|c| c.field == field)
                .and_then(|k| s.words.get(k).cloned())
        })
    }

    /// Whether one of its words is "pilot": a relief valve's pilot stage.
    fn pilot(&self) -> bool {
        self.spec
            .is_some_and(|s| s.words.iter().any(|w| w == "pilot"))
    }

    /// Its column of quantity `name` (`q`, `x`, `n`, `vol`, …), SI.
    fn col(&self, name: &str) -> Option<f64> {
        self.values
            .get(&format!("{name}_{}_{}", self.e.id, unit_of(name)))
    }

    /// Its column of quantity `q` at part `p` (a port, a line's middle, an accumulator's gas).
    fn part(&self, q: &str, p: &str) -> Option<f64> {
        self.values
            .get(&format!("{q}_{}_{p}_{}", self.e.id, unit_of(q)))
    }
}

/// From the layout's grid to the rectangle: cells of one size, their symbols at scale `s`, the
/// rest of each cell (the channels, the bands between rows) stretched to fill.
struct Map {
    origin: Pos2,
    first: [i64; 2],
    pitch: [f32; 2],
    s: f32,
}

impl Map {
    fn new(l: &Layout, area: Rect) -> Option<Self> {
        if l.places.is_empty() || area.width() < 10.0 || area.height() < 10.0 {
            return None;
        }
        let cells = l
            .places
            .iter()
            .map(|p| p.at)
            .chain(l.passes.iter().map(|p| p.at));
        let (mut lo, mut hi) = ([i64::MAX; 2], [i64::MIN; 2]);
        for c in cells {
            for k in 0..2 {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        // Wires in a channel left of the first column, if given places make one.
        let [b_lo, _] = l.bounds();
        lo[0] = lo[0].min(b_lo[0].round() as i64);
        let n = [(hi[0] - lo[0] + 1) as f32, (hi[1] - lo[1] + 1) as f32];
        let pitch = [area.width() / n[0], area.height() / n[1]];
        let s = (pitch[0] * 0.85).min(pitch[1] * 0.85).min(MAX_SCALE);
        Some(Self {
            origin: area.min,
            first: lo,
            pitch,
            s,
        })
    }

    /// One axis: the cell's index and the offset in it, the box at scale `s`, the rest of the
    /// cell stretched.
    fn axis(&self, v: f64, k: usize, half_box: f64) -> f32 {
        let cell = v.round();
        let off = v - cell;
        let pitch = self.pitch[k];
        let half = 0.5 * pitch;
        let inside = half_box as f32 * self.s;
        let a = off.abs() as f32;
        let along = if a <= half_box as f32 {
            a * self.s
        } else {
            let band = (half - inside).max(0.0);
            inside + (a - half_box as f32) / (0.5 - half_box as f32) * band
        };
        let centre = ((cell as i64 - self.first[k]) as f32 + 0.5) * pitch;
        centre + along * off.signum() as f32
    }

    fn px(&self, p: Point) -> Pos2 {
        pos2(
            self.origin.x + self.axis(p[0], 0, SIDE_X),
            self.origin.y + self.axis(p[1], 1, SIDE_Y),
        )
    }
}

/// What every symbol draws with.
struct Draw<'a> {
    painter: &'a egui::Painter,
    map: &'a Map,
    ink: Color32,
    dim: Color32,
    paper: Color32,
    /// A wire's width [px].
    w: f32,
    font: FontId,
}

impl Draw<'_> {
    fn polyline(&self, points: &[Point], c: Color32, w: f32) {
        let pts: Vec<Pos2> = points.iter().map(|&p| self.map.px(p)).collect();
        if pts.len() < 2 {
            return;
        }
        self.painter
            .add(Shape::line(pts.clone(), Stroke::new(w, c)));
        // Round the ends, so that a stub meets a trunk without a notch.
        for p in [pts[0], pts[pts.len() - 1]] {
            self.painter.circle_filled(p, w * 0.5, c);
        }
    }

    /// The tank: an open box under `top` (ISO 1219-1's reservoir open to the atmosphere).
    fn tank(&self, top: Point) {
        let p = self.map.px(top);
        let (hw, h) = (0.07 * self.map.s, 0.06 * self.map.s);
        let stroke = Stroke::new((self.w * 0.6).max(1.5), self.ink);
        self.painter.add(Shape::line(
            vec![
                p + vec2(-hw, -h * 0.35),
                p + vec2(-hw, h),
                p + vec2(hw, h),
                p + vec2(hw, -h * 0.35),
            ],
            stroke,
        ));
    }

    /// An arrowhead on a port's wire, just outside its anchor, pointing along the flow
    /// (`q_lpm` > 0: into the element), sized by √|q|.
    fn flow_arrow(&self, port: &layout::Port, q_lpm: f64) {
        if q_lpm.abs() < 0.05 {
            return;
        }
        let out = match port.side {
            Side::Left => vec2(-1.0, 0.0),
            Side::Right => vec2(1.0, 0.0),
            Side::Bottom => vec2(0.0, 1.0),
        };
        let at = if port.side == Side::Bottom {
            // Halfway down the tank line.
            let a = port.anchor();
            self.map.px([a[0], a[1] - 0.12])
        } else {
            self.map.px(port.anchor()) + out * (0.07 * self.map.s)
        };
        let size = (5.0 + 9.0 * (q_lpm.abs() / FLOW_SCALE_LPM).sqrt().min(1.4) as f32)
            * (self.map.s / 150.0).clamp(0.7, 1.2);
        let dir = if q_lpm > 0.0 { -out } else { out };
        let n = vec2(-dir.y, dir.x);
        let tip = at + dir * size * 0.5;
        let back = at - dir * size * 0.5;
        self.painter.add(Shape::convex_polygon(
            vec![tip, back + n * size * 0.45, back - n * size * 0.45],
            Color32::from_rgb(200, 120, 255),
            Stroke::new(1.0, self.paper),
        ));
    }
}

/// One element's symbol: its centre and facing, in the cell's own coordinates.
struct Sym<'a> {
    d: &'a Draw<'a>,
    c: Point,
    m: f64,
    ports: Vec<Point>,
}

impl<'a> Sym<'a> {
    fn new(d: &'a Draw<'a>, place: &Place) -> Self {
        Self {
            d,
            c: place.centre(),
            m: if place.mirrored { -1.0 } else { 1.0 },
            ports: place.ports.iter().map(|p| p.inner).collect(),
        }
    }

    /// A point of the symbol, `dx` along its flow (mirrored with it), `dy` down.
    fn p(&self, dx: f64, dy: f64) -> Pos2 {
        self.d.map.px([self.c[0] + self.m * dx, self.c[1] + dy])
    }

    /// A length in px.
    fn len(&self, l: f64) -> f32 {
        l as f32 * self.d.map.s
    }

    fn stroke(&self) -> Stroke {
        Stroke::new((self.d.w * 0.55).max(1.5), self.d.ink)
    }

    fn thin(&self) -> Stroke {
        Stroke::new((self.d.w * 0.4).max(1.0), self.d.ink)
    }

    fn seg(&self, a: (f64, f64), b: (f64, f64), stroke: Stroke) {
        self.d
            .painter
            .line_segment([self.p(a.0, a.1), self.p(b.0, b.1)], stroke);
    }

    fn poly(&self, pts: &[(f64, f64)], stroke: Stroke) {
        let v: Vec<Pos2> = pts.iter().map(|&(x, y)| self.p(x, y)).collect();
        self.d.painter.add(Shape::line(v, stroke));
    }

    fn fill(&self, pts: &[(f64, f64)], c: Color32) {
        let v: Vec<Pos2> = pts.iter().map(|&(x, y)| self.p(x, y)).collect();
        self.d
            .painter
            .add(Shape::convex_polygon(v, c, Stroke::NONE));
    }

    fn rect(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> Rect {
        Rect::from_two_pos(self.p(x0, y0), self.p(x1, y1))
    }

    /// A spring: a zigzag from `a` to `b` (symbol coordinates), `teeth` times across ±`w`.
    fn spring(&self, a: (f64, f64), b: (f64, f64), w: f64, teeth: usize) {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let l = (dx * dx + dy * dy).sqrt().max(1e-9);
        let (nx, ny) = (-dy / l * w, dx / l * w);
        let mut pts = vec![a];
        for k in 0..teeth * 2 {
            let f = (k as f64 + 0.5) / (teeth * 2) as f64;
            let side = if k % 2 == 0 { 1.0 } else { -1.0 };
            pts.push((a.0 + dx * f + nx * side, a.1 + dy * f + ny * side));
        }
        pts.push(b);
        self.poly(&pts, self.thin());
    }

    /// A filled arrowhead at `tip`, pointing along `dir` (symbol coordinates).
    fn head(&self, tip: (f64, f64), dir: (f64, f64), size: f64, c: Color32) {
        let l = (dir.0 * dir.0 + dir.1 * dir.1).sqrt().max(1e-9);
        let (ux, uy) = (dir.0 / l, dir.1 / l);
        let (nx, ny) = (-uy, ux);
        let back = (tip.0 - ux * size, tip.1 - uy * size);
        self.fill(
            &[
                tip,
                (back.0 + nx * size * 0.45, back.1 + ny * size * 0.45),
                (back.0 - nx * size * 0.45, back.1 - ny * size * 0.45),
            ],
            c,
        );
    }

    /// The slanted arrow of an adjustable element, across the box ±`r`.
    fn adjustable(&self, r: f64) {
        self.seg((-r, r), (r * 0.8, -r * 0.8), self.thin());
        self.head((r, -r), (1.0, -1.0), 0.04, self.d.ink);
    }

    /// Pump: a circle, a filled triangle at its outlet pointing out, its drive shaft.
    fn pump(&self) {
        let r = CIRCLE_R;
        self.d
            .painter
            .circle(self.p(0.0, 0.0), self.len(r), self.d.paper, self.stroke());
        self.fill(
            &[(r - 0.005, 0.0), (r - 0.085, -0.05), (r - 0.085, 0.05)],
            self.d.ink,
        );
        self.shaft(None);
    }

    /// Motor: a circle, a filled triangle at its inlet pointing in, its shaft turning.
    fn motor(&self, angle: f64) {
        let r = CIRCLE_R;
        self.d
            .painter
            .circle(self.p(0.0, 0.0), self.len(r), self.d.paper, self.stroke());
        self.fill(
            &[(-r + 0.085, 0.0), (-r + 0.005, -0.05), (-r + 0.005, 0.05)],
            self.d.ink,
        );
        self.shaft(Some(angle));
    }

    /// A shaft: the double line up from the circle; with an angle, a disc on it turning.
    fn shaft(&self, angle: Option<f64>) {
        let top = -CIRCLE_R;
        let end = -0.2;
        for dx in [-0.012, 0.012] {
            self.seg((dx, top), (dx, end), self.thin());
        }
        if let Some(a) = angle {
            let centre = self.p(0.0, -0.245);
            let r = self.len(0.045);
            self.d
                .painter
                .circle(centre, r, self.d.paper, self.stroke());
            let spoke = vec2(a.cos() as f32, -a.sin() as f32) * r;
            self.d.painter.line_segment(
                [centre - spoke, centre + spoke],
                Stroke::new(self.stroke().width * 1.4, Color32::from_rgb(60, 200, 90)),
            );
            self.d
                .painter
                .circle_filled(centre + spoke, 2.5, Color32::from_rgb(60, 200, 90));
        }
    }

    /// Pressure relief valve: a square, the flow arrow offset from the ports by the spring
    /// (in line when the spool is at its stroke), the spring on top with its adjustment, the
    /// pilot line from the inlet underneath; a pilot-operated valve adds its pilot stage.
    fn relief(&self, travel: f64, open: bool, pilot: bool) {
        let h = 0.12;
        self.d.painter.rect_stroke(
            self.rect(-h, -h, h, h),
            0.0,
            self.stroke(),
            StrokeKind::Middle,
        );
        // The ports' stubs into the square.
        self.seg((-h, 0.0), (-h + 0.03, 0.0), self.stroke());
        self.seg((h - 0.03, 0.0), (h, 0.0), self.stroke());
        let y = 0.065 * (1.0 - travel);
        let c = if open {
            Color32::from_rgb(230, 60, 60)
        } else {
            self.d.ink
        };
        self.seg((-0.085, y), (0.06, y), Stroke::new(self.stroke().width, c));
        self.head((0.09, y), (1.0, 0.0), 0.035, c);
        // Spring above, pushing the arrow off the ports.
        self.spring((0.0, -h), (0.0, -0.2), 0.03, 3);
        self.seg((-0.05, -0.19), (0.04, -0.13), self.thin());
        self.head((0.055, -0.12), (1.0, 0.66), 0.025, self.d.ink);
        // The inlet's pressure on the spool, from below (dashed).
        self.d.painter.add(Shape::dashed_line(
            &[
                self.p(-h - 0.04, 0.0),
                self.p(-h - 0.04, 0.17),
                self.p(0.0, 0.17),
                self.p(0.0, h),
            ],
            self.thin(),
            4.0,
            3.0,
        ));
        if pilot {
            // The pilot stage: a smaller square with its own spring above the main one, fed from
            // the main stage's spring side and draining to the tank.
            let (y0, y1) = (-0.36, -0.24);
            self.d.painter.rect_stroke(
                self.rect(-0.06, y0, 0.06, y1),
                0.0,
                self.thin(),
                StrokeKind::Middle,
            );
            self.seg((-0.03, -0.28), (0.03, -0.32), self.thin());
            self.spring((0.06, -0.3), (0.12, -0.3), 0.015, 2);
            self.d.painter.add(Shape::dashed_line(
                &[
                    self.p(-h, -0.1),
                    self.p(-0.16, -0.1),
                    self.p(-0.16, -0.3),
                    self.p(-0.06, -0.3),
                ],
                self.thin(),
                4.0,
                3.0,
            ));
        }
    }

    /// Throttle: the line narrowed between two arcs; the slanted arrow: adjustable.
    fn throttle(&self, adjustable: bool) {
        self.seg((-0.12, 0.0), (0.12, 0.0), self.stroke());
        for s in [-1.0, 1.0] {
            let pts: Vec<(f64, f64)> = (0..=12)
                .map(|k| {
                    let t = -1.0 + 2.0 * f64::from(k) / 12.0;
                    (0.07 * t, s * (0.018 + 0.045 * t * t))
                })
                .collect();
            self.poly(&pts, self.stroke());
        }
        if adjustable {
            self.adjustable(0.09);
        }
    }

    /// Check valve: a ball on its seat (a V opening downstream), held by its spring; off the
    /// seat while it passes flow.
    fn check(&self, spring: bool, open: bool) {
        let ball = if open { 0.035 } else { 0.015 };
        self.seg((-0.12, 0.0), (-0.05, 0.0), self.stroke());
        self.poly(&[(0.03, -0.06), (-0.05, 0.0), (0.03, 0.06)], self.stroke());
        self.d.painter.circle(
            self.p(ball, 0.0),
            self.len(0.04),
            self.d.paper,
            self.stroke(),
        );
        if spring {
            self.spring((ball + 0.04, 0.0), (0.12, 0.0), 0.025, 2);
        } else {
            self.seg((ball + 0.04, 0.0), (0.12, 0.0), self.stroke());
        }
    }

    /// Line: a long pipe, each third coloured by the pressure there (inlet, middle, outlet).
    fn line(&self, colours: [Color32; 3]) {
        let (x0, x1, h) = (-0.26, 0.26, 0.03);
        let third = (x1 - x0) / 3.0;
        for (k, c) in colours.iter().enumerate() {
            let a = x0 + third * k as f64;
            self.d
                .painter
                .rect_filled(self.rect(a, -h, a + third, h), 0.0, *c);
        }
        self.d.painter.rect_stroke(
            self.rect(x0, -h, x1, h),
            0.0,
            self.thin(),
            StrokeKind::Middle,
        );
    }

    /// Gas-charged accumulator: an upright oval, its separator across at the oil's level, the
    /// oil below in its pressure's colour, the gas above in the gas's and marked with a
    /// triangle.
    fn accumulator(&self, oil: f64, oil_colour: Color32, gas_colour: Color32) {
        let (w, top, bottom) = (0.075, -0.14, 0.16);
        let outline: Vec<(f64, f64)> = (0..=40)
            .map(|k| {
                let a = std::f64::consts::TAU * f64::from(k) / 40.0;
                let mid = 0.5 * (top + bottom);
                (w * a.cos(), mid + 0.5 * (bottom - top) * a.sin())
            })
            .collect();
        let level = bottom - 0.02 - (bottom - top - 0.04) * oil;
        let below: Vec<(f64, f64)> = outline.iter().copied().filter(|p| p.1 >= level).collect();
        let above: Vec<(f64, f64)> = outline.iter().copied().filter(|p| p.1 <= level).collect();
        let half_at = |y: f64| {
            let mid = 0.5 * (top + bottom);
            let r = 0.5 * (bottom - top);
            w * (1.0 - ((y - mid) / r).powi(2)).max(0.0).sqrt()
        };
        let hw = half_at(level);
        let mut oil_poly = vec![(-hw, level), (hw, level)];
        let mut right: Vec<(f64, f64)> = below.iter().copied().filter(|p| p.0 >= 0.0).collect();
        right.sort_by(|a, b| a.1.total_cmp(&b.1));
        let mut left: Vec<(f64, f64)> = below.iter().copied().filter(|p| p.0 < 0.0).collect();
        left.sort_by(|a, b| b.1.total_cmp(&a.1));
        oil_poly.extend(right);
        oil_poly.extend(left);
        let mut gas_poly = vec![(hw, level), (-hw, level)];
        let mut gl: Vec<(f64, f64)> = above.iter().copied().filter(|p| p.0 < 0.0).collect();
        gl.sort_by(|a, b| b.1.total_cmp(&a.1));
        let mut gr: Vec<(f64, f64)> = above.iter().copied().filter(|p| p.0 >= 0.0).collect();
        gr.sort_by(|a, b| a.1.total_cmp(&b.1));
        gas_poly.extend(gl);
        gas_poly.extend(gr);
        self.fill(&oil_poly, oil_colour);
        self.fill(&gas_poly, gas_colour);
        self.poly(&outline, self.stroke());
        self.seg((-hw, level), (hw, level), self.stroke());
        // The gas side's mark: a hollow triangle, apex up.
        let ty = top + 0.05;
        self.poly(
            &[
                (-0.03, ty + 0.03),
                (0.0, ty - 0.02),
                (0.03, ty + 0.03),
                (-0.03, ty + 0.03),
            ],
            self.thin(),
        );
        // Its port: down from the oval to where the lead leaves.
        self.seg((0.0, bottom), (0.0, 0.16), self.stroke());
    }

    /// 4/3 directional valve, turned a quarter: three squares stacked, shifted along by the
    /// spool's travel `u` (1: the P → A square at the ports, −1: P → B), the centre square drawn
    /// per its `centre` word, a centring spring at each end.
    fn distributor(&self, u: f64, centre: &str) {
        // The ports' heights at the valve's edges, from the layout (mirrored or not).
        let y_of = |j: usize| self.ports.get(j).map_or(0.0, |p| p[1] - self.c[1]);
        let (yp, yt, ya, yb) = (y_of(0), y_of(1), y_of(2), y_of(3));
        let x = VALVE_HALF_W;
        let shift = u * VALVE_SQ;
        let stroke = self.stroke();
        let arrow = |from: (f64, f64), to: (f64, f64), dy: f64| {
            let (a, b) = ((from.0, from.1 + dy), (to.0, to.1 + dy));
            let dir = (b.0 - a.0, b.1 - a.1);
            let l = (dir.0 * dir.0 + dir.1 * dir.1).sqrt().max(1e-9);
            let stop = (b.0 - dir.0 / l * 0.03, b.1 - dir.1 / l * 0.03);
            self.seg(a, stop, self.thin());
            self.head(b, dir, 0.03, self.d.ink);
        };
        let block = |from: (f64, f64), dy: f64, inward: f64| {
            let end = (from.0 + inward * 0.035, from.1 + dy);
            self.seg((from.0, from.1 + dy), end, self.thin());
            self.seg((end.0, end.1 - 0.02), (end.0, end.1 + 0.02), self.thin());
        };
        for k in [-1.0, 0.0, 1.0] {
            // Square k's middle, with the spool at u: the P → A square (k = −1) above the
            // centre one comes to the ports at u = 1.
            let mid = VALVE_MID_Y + k * VALVE_SQ + shift;
            let r = self.rect(-x, mid - VALVE_SQ / 2.0, x, mid + VALVE_SQ / 2.0);
            self.d.painter.rect_filled(r, 0.0, self.d.paper);
            self.d
                .painter
                .rect_stroke(r, 0.0, stroke, StrokeKind::Middle);
            let dy = mid - VALVE_MID_Y;
            let (p, t, a, b) = ((-x, yp), (-x, yt), (x, ya), (x, yb));
            if k < 0.0 {
                arrow(p, a, dy);
                arrow(b, t, dy);
            } else if k > 0.0 {
                arrow(p, b, dy);
                arrow(a, t, dy);
            } else {
                match centre {
                    "open" => {
                        let j = (0.0, 0.5 * (yp + yt) + dy);
                        for q in [p, t, a, b] {
                            self.poly(&[(q.0, q.1 + dy), (0.0, q.1 + dy), j], self.thin());
                        }
                        self.d
                            .painter
                            .circle_filled(self.p(j.0, j.1), 2.0, self.d.ink);
                    }
                    "tandem" => {
                        self.poly(
                            &[
                                (p.0, p.1 + dy),
                                (-0.02, p.1 + dy),
                                (-0.02, t.1 + dy),
                                (t.0, t.1 + dy),
                            ],
                            self.thin(),
                        );
                        block(a, dy, -1.0);
                        block(b, dy, -1.0);
                    }
                    _ => {
                        block(p, dy, 1.0);
                        block(t, dy, 1.0);
                        block(a, dy, -1.0);
                        block(b, dy, -1.0);
                    }
                }
            }
        }
        let (top, bottom) = (
            VALVE_MID_Y - 1.5 * VALVE_SQ + shift,
            VALVE_MID_Y + 1.5 * VALVE_SQ + shift,
        );
        self.spring((0.0, top), (0.0, top - 0.05), 0.03, 2);
        self.spring((0.0, bottom), (0.0, bottom + 0.05), 0.03, 2);
        // The ports' stubs at the envelope, where the squares slide past.
        for (j, y) in [(0usize, yp), (1, yt), (2, ya), (3, yb)] {
            let xs = if j < 2 { -x } else { x };
            self.seg((xs, y), (xs + xs.signum() * 0.02, y), self.stroke());
        }
    }

    /// Double-acting cylinder, upright: the barrel, the piston at `travel` of its stroke (0:
    /// retracted, at the bottom), the rod up through the head with the load on it; each
    /// chamber in its port's pressure's colour (`colours`: cap end a, rod end b).
    fn cylinder(&self, travel: f64, colours: [Color32; 2]) {
        let (w, top, bottom) = (CYL_HALF_W, -0.18, 0.18);
        let piston = 0.11 - 0.22 * travel;
        let ph = 0.025;
        let cap = self.rect(-w, piston + ph, w, bottom);
        let rod_side = self.rect(-w, top, w, piston - ph);
        self.d.painter.rect_filled(cap, 0.0, colours[0]);
        self.d.painter.rect_filled(rod_side, 0.0, colours[1]);
        self.d
            .painter
            .rect_filled(self.rect(-w, piston - ph, w, piston + ph), 0.0, self.d.ink);
        let rod_top = piston - 0.3;
        self.d
            .painter
            .rect_filled(self.rect(-0.016, rod_top, 0.016, piston), 0.0, self.d.ink);
        self.d.painter.rect_stroke(
            self.rect(-w, top, w, bottom),
            0.0,
            self.stroke(),
            StrokeKind::Middle,
        );
        // The load on the rod.
        self.d.painter.rect_filled(
            self.rect(-0.055, rod_top - 0.035, 0.055, rod_top),
            1.0,
            Color32::from_rgb(130, 95, 60),
        );
    }

    /// A kind with no symbol of its own: a box with its name.
    fn unknown(&self, name: &str) {
        self.d.painter.rect_stroke(
            self.rect(-0.2, -0.15, 0.2, 0.15),
            0.0,
            self.stroke(),
            StrokeKind::Middle,
        );
        self.d.painter.text(
            self.p(0.0, 0.0),
            Align2::CENTER_CENTER,
            name,
            self.d.font.clone(),
            self.d.dim,
        );
    }

    /// The id and a value, centred above the symbol's top (`extent` above its centre).
    fn label_above(&self, extent: f64, id: &str, value: Option<&str>) {
        let at = self.d.map.px([self.c[0], self.c[1] - extent]) - vec2(0.0, 2.0);
        let gap = self.d.font.size + 1.0;
        let mut y = at.y;
        if let Some(v) = value {
            self.d.painter.text(
                pos2(at.x, y),
                Align2::CENTER_BOTTOM,
                v,
                self.d.font.clone(),
                self.d.dim,
            );
            y -= gap;
        }
        self.d.painter.text(
            pos2(at.x, y),
            Align2::CENTER_BOTTOM,
            id,
            FontId::proportional(self.d.font.size + 1.0),
            self.d.ink,
        );
    }

    /// The id and a value beside the symbol, on the side away from its wires.
    fn label_beside(&self, id: &str, value: Option<&str>) {
        let right = self.m > 0.0;
        let x = CYL_HALF_W + 0.04;
        let at = self.p(x, -0.02);
        let align = if right {
            Align2::LEFT_BOTTOM
        } else {
            Align2::RIGHT_BOTTOM
        };
        self.d.painter.text(
            at,
            align,
            id,
            FontId::proportional(self.d.font.size + 1.0),
            self.d.ink,
        );
        if let Some(v) = value {
            let align = if right {
                Align2::LEFT_TOP
            } else {
                Align2::RIGHT_TOP
            };
            self.d
                .painter
                .text(at, align, v, self.d.font.clone(), self.d.dim);
        }
    }
}

/// The strip along the bottom: the colour scale of the wires, the arrows' meaning, the time.
fn legend(d: &Draw<'_>, strip: Rect, trace: &CircuitTrace, row: usize) {
    let font = FontId::proportional(11.0);
    let bar = Rect::from_min_size(strip.min + vec2(10.0, 6.0), vec2(180.0, 9.0));
    pressure_bar(d.painter, bar);
    for (f, text) in [(0.0, "0"), (0.5, "20"), (1.0, ">= 40 MPa")] {
        let x = bar.left() + f * bar.width();
        let align = if f >= 1.0 {
            Align2::RIGHT_TOP
        } else if f > 0.0 {
            Align2::CENTER_TOP
        } else {
            Align2::LEFT_TOP
        };
        d.painter.text(
            pos2(x, bar.bottom() + 1.0),
            align,
            text,
            font.clone(),
            d.dim,
        );
    }
    d.painter.text(
        bar.right_center() + vec2(8.0, 0.0),
        Align2::LEFT_CENTER,
        "wire colour: its node's pressure",
        font.clone(),
        d.dim,
    );
    let mid = pos2(strip.center().x + 40.0, bar.center().y);
    d.painter.add(Shape::convex_polygon(
        vec![
            mid + vec2(6.0, 0.0),
            mid + vec2(-4.0, -5.0),
            mid + vec2(-4.0, 5.0),
        ],
        Color32::from_rgb(200, 120, 255),
        Stroke::NONE,
    ));
    d.painter.text(
        mid + vec2(10.0, 0.0),
        Align2::LEFT_CENTER,
        format!("flow (size ~ sqrt of q, full at {FLOW_SCALE_LPM:.0} l/min)"),
        font.clone(),
        d.dim,
    );
    if let Some(t) = trace.t_s.get(row) {
        d.painter.text(
            pos2(strip.right() - 10.0, bar.center().y),
            Align2::RIGHT_CENTER,
            format!("t = {t:.3} s"),
            FontId::proportional(13.0),
            d.ink,
        );
    }
}
