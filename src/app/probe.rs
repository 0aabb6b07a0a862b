//! What a test of the web page reads of the app: where named widgets are, and a few values.
//!
//! A browser test can only press and drag at page coordinates and read the page's DOM; egui draws
//! every widget into one canvas. So, when the page is opened with `?probe` in its address, each
//! frame the app lists the widgets a test drives (`knob:<key>`, `preset:<name>`, `button:<text>`,
//! `free:<key>`, …) with their rectangles in CSS pixels, and the values a test checks (the knob's
//! value, the summary's peak p1, the fit's state), and `web.rs` writes them to the canvas's
//! `data-probe` attribute as JSON. Without `?probe`, and on the desktop, [`on`] is false and
//! nothing is kept.

use eframe::egui;
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::fmt::Write;

thread_local! {
    /// `None` when probing is off; else this frame's widgets and values.
    static PROBE: RefCell<Option<Frame>> = const { RefCell::new(None) };
}

/// One frame's widgets (name → [x, y, width, height] in CSS pixels) and values (name → JSON).
#[derive(Default)]
struct Frame {
    widgets: BTreeMap<String, [f32; 4]>,
    values: BTreeMap<String, String>,
}

/// Turns probing on (the page asked for it).
pub fn enable() {
    PROBE.with(|p| *p.borrow_mut() = Some(Frame::default()));
}

/// Whether probing is on.
pub fn on() -> bool {
    PROBE.with(|p| p.borrow().is_some())
}

/// Notes the widget `name` at `rect` (egui points; the page's CSS pixels at `ppp` = 1).
pub fn widget(ctx: &egui::Context, name: impl FnOnce() -> String, rect: egui::Rect) {
    PROBE.with(|p| {
        if let Some(f) = p.borrow_mut().as_mut() {
            let s = ctx.pixels_per_point() / ctx.native_pixels_per_point().unwrap_or(1.0);
            f.widgets.insert(
                name(),
                [
                    rect.min.x * s,
                    rect.min.y * s,
                    rect.width() * s,
                    rect.height() * s,
                ],
            );
        }
    });
}

/// Notes the value `name` (a number; not finite → `null`).
pub fn number(name: &str, v: f64) {
    value(name, || {
        if v.is_finite() {
            format!("{v:?}")
        } else {
            "null".to_owned()
        }
    });
}

/// Notes the value `name` (a text).
pub fn text(name: &str, v: impl FnOnce() -> String) {
    value(name, || json_string(&v()));
}

fn value(name: &str, json: impl FnOnce() -> String) {
    PROBE.with(|p| {
        if let Some(f) = p.borrow_mut().as_mut() {
            f.values.insert(name.to_owned(), json());
        }
    });
}

/// This frame's notes as JSON (`{"widgets":{…},"values":{…}}`), and a fresh frame; `None` when
/// probing is off.
pub fn take_json() -> Option<String> {
    let f = PROBE.with(|p| p.borrow_mut().as_mut().map(std::mem::take))?;
    let mut out = String::from("{\"widgets\":{");
    for (i, (name, [x, y, w, h])) in f.widgets.iter().enumerate() {
        let sep = if i > 0 { "," } else { "" };
        let _ = write!(
            out,
            "{sep}{}:[{x:.1},{y:.1},{w:.1},{h:.1}]",
            json_string(name)
        );
    }
    out.push_str("},\"values\":{");
    for (i, (name, v)) in f.values.iter().enumerate() {
        let sep = if i > 0 { "," } else { "" };
        let _ = write!(out, "{sep}{}:{v}", json_string(name));
    }
    out.push_str("}}");
    Some(out)
}

/// `s` as a JSON string.
fn json_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn notes_come_out_as_json_once_enabled() {
        let ctx = egui::Context::default();
        let rect = egui::Rect::from_min_size(egui::pos2(10.0, 20.0), egui::vec2(30.0, 4.5));
        widget(&ctx, || "knob:a".to_owned(), rect);
        assert!(take_json().is_none(), "off until enabled");
        enable();
        widget(&ctx, || "knob:\"a\"".to_owned(), rect);
        number("peak", 1.5);
        number("nan", f64::NAN);
        text("preset", || "p\\1".to_owned());
        assert_eq!(
            take_json().as_deref(),
            Some(
                "{\"widgets\":{\"knob:\\\"a\\\"\":[10.0,20.0,30.0,4.5]},\
                 \"values\":{\"nan\":null,\"peak\":1.5,\"preset\":\"p\\\\1\"}}"
            )
        );
        assert_eq!(
            take_json().as_deref(),
            Some("{\"widgets\":{},\"values\":{}}")
        );
    }
}
