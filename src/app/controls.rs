//! The knobs: parameter groups with units, the paper's symbols, a hover text saying what each
//! does physically, and a reset per group. Every knob is a row of the parameter table
//! (`hydrodrive_core::params::table`): its label, unit, hover text and slider range come from
//! there, and every slider stays inside the key's physical range. What the model still refuses
//! (a combination) is shown in the group of the key the refusal names.
//!
//! Hand-made here, fed from the rows: the valve kinds (a pilot-operated valve names its main
//! stage's keys differently and adds its pilot knobs), the motor sizes (a choice of seven), and
//! the two `kind` switches.

use super::calibrate::{FOCUS_ID, FOCUS_OPEN_ID};
use eframe::egui::{self, Color32, RichText};
use egui_plot::{Line, Plot, PlotPoints};
use hydrodrive_core::model::fluid::Fluid;
use hydrodrive_core::params::table::{self, Group, Row, Scale};
use hydrodrive_core::params::{LoadKind, PRG22_SIZES, Params, ParamsError, ValveKind};

/// A refusal of the parameters, and the knob group it belongs in (by the key it names).
#[derive(Clone, Debug)]
pub struct Problem {
    pub message: String,
    pub group: Option<Group>,
}

impl From<&ParamsError> for Problem {
    fn from(e: &ParamsError) -> Self {
        Self {
            message: e.to_string(),
            group: e.group(),
        }
    }
}

/// One slider row of a grid for `row`, labelled `label` with hover text `hover`. Returns
/// whether it moved.
fn knob_as(ui: &mut egui::Ui, p: &mut Params, row: &Row, label: &str, hover: &str) -> bool {
    let Some(knob) = row.knob() else {
        return false;
    };
    // A knob of the paper's drive: its row has a place in `p` (an element kind's has none).
    let mut value = row.value(p);
    if value.is_nan() {
        return false;
    }
    let focused = focus(ui.ctx()) == Some(row.key);
    let text = if focused {
        RichText::new(format!("» {label}"))
            .strong()
            .color(Color32::from_rgb(31, 119, 180))
    } else {
        RichText::new(label)
    };
    let label = ui.label(text).on_hover_text(hover);
    if focused
        && ui
            .ctx()
            .data(|d| d.get_temp::<bool>(egui::Id::unique(FOCUS_OPEN_ID)))
            == Some(false)
    {
        // Its group has just been opened for it: bring it into view, once.
        label.scroll_to_me(Some(egui::Align::Center));
        ui.ctx()
            .data_mut(|d| d.remove::<bool>(egui::Id::unique(FOCUS_OPEN_ID)));
    }
    let mut slider = egui::Slider::new(&mut value, knob.min..=knob.max)
        .clamping(egui::SliderClamping::Always)
        .logarithmic(knob.scale == Scale::Log);
    if !row.unit.symbol.is_empty() {
        slider = slider.suffix(row.unit.suffix());
    }
    let slider = ui.add(slider).labelled_by(label.id).on_hover_text(hover);
    row.set(p, value);
    if super::probe::on() {
        super::probe::widget(ui.ctx(), || format!("knob:{}", row.key), slider.rect);
        super::probe::number(&format!("knob:{}", row.key), row.value(p));
    }
    ui.end_row();
    slider.changed()
}

/// The knob of `row` as the table describes it.
fn knob(ui: &mut egui::Ui, p: &mut Params, row: &Row) -> bool {
    knob_as(ui, p, row, &row.knob_label(), row.help)
}

/// The knobs of every row of `group` that `keep` accepts, in table order.
fn knobs(ui: &mut egui::Ui, p: &mut Params, group: Group, keep: impl Fn(&Row) -> bool) -> bool {
    let mut changed = false;
    for row in table::group_rows(group).filter(|r| r.knob().is_some() && keep(r)) {
        changed |= knob(ui, p, row);
    }
    changed
}

/// Puts every key of `group` back to its value in `base`.
fn reset_group(p: &mut Params, base: &Params, group: Group) {
    for row in table::group_rows(group) {
        row.set(p, row.value(base));
    }
}

fn problem_ui(ui: &mut egui::Ui, problem: Option<&Problem>, group: Group) {
    if let Some(p) = problem.filter(|p| p.group == Some(group)) {
        ui.label(
            RichText::new(format!("Refused: {}", p.message)).color(Color32::from_rgb(200, 40, 40)),
        );
    }
}

/// The knob a click in the Sensitivity view asked for, if any.
fn focus(ctx: &egui::Context) -> Option<&'static str> {
    ctx.data(|d| d.get_temp::<&'static str>(egui::Id::unique(FOCUS_ID)))
}

fn group_ui(
    ui: &mut egui::Ui,
    group: Group,
    open: bool,
    body: impl FnOnce(&mut egui::Ui) -> bool,
) -> bool {
    let title = group.title();
    // A knob asked for opens its group once, and is scrolled into view as it is drawn.
    let open_now = focus(ui.ctx())
        .and_then(table::row)
        .is_some_and(|r| r.group == group)
        && ui
            .ctx()
            .data(|d| d.get_temp::<bool>(egui::Id::unique(FOCUS_OPEN_ID)))
            == Some(true);
    if open_now {
        ui.ctx()
            .data_mut(|d| d.insert_temp(egui::Id::unique(FOCUS_OPEN_ID), false));
    }
    egui::CollapsingHeader::new(RichText::new(title).strong())
        .default_open(open)
        .open(open_now.then_some(true))
        .show(ui, |ui| {
            egui::Grid::new(("knobs", title))
                .num_columns(2)
                .spacing([8.0, 4.0])
                .show(ui, body)
                .inner
        })
        .body_returned
        .unwrap_or(false)
}

/// Every parameter group; `base` is the preset the reset buttons return to. Returns whether any
/// value changed.
pub fn controls_ui(
    ui: &mut egui::Ui,
    p: &mut Params,
    base: &Params,
    problem: Option<&Problem>,
) -> bool {
    let mut changed = false;
    changed |= feed_ui(ui, p, base, problem);
    changed |= load_ui(ui, p, base, problem);
    changed |= valve_ui(ui, p, base, problem);
    changed |= fluid_ui(ui, p, base, problem);
    changed |= motor_ui(ui, p, base, problem);
    changed
}

fn reset_button(ui: &mut egui::Ui, label: &str) -> bool {
    ui.label("");
    let clicked = ui
        .small_button(format!("reset {label}"))
        .on_hover_text("Back to the preset's values")
        .clicked();
    ui.end_row();
    clicked
}

fn feed_ui(ui: &mut egui::Ui, p: &mut Params, base: &Params, problem: Option<&Problem>) -> bool {
    let changed = group_ui(ui, Group::Feed, true, |ui| {
        let mut c = knobs(ui, p, Group::Feed, |_| true);
        if reset_button(ui, "feed") {
            reset_group(p, base, Group::Feed);
            c = true;
        }
        c
    });
    problem_ui(ui, problem, Group::Feed);
    changed
}

fn load_ui(ui: &mut egui::Ui, p: &mut Params, base: &Params, problem: Option<&Problem>) -> bool {
    let changed = group_ui(ui, Group::Load, true, |ui| {
        let mut c = knobs(ui, p, Group::Load, |_| true);
        ui.label("kind").on_hover_text("Reactive: a resistance (friction, cutting) that holds the shaft at rest and never drives it backwards. Active: a hanging load that pulls whatever the shaft does.");
        ui.horizontal(|ui| {
            c |= ui
                .radio_value(&mut p.load.kind, LoadKind::Reactive, "reactive")
                .changed();
            c |= ui
                .radio_value(&mut p.load.kind, LoadKind::Active, "active")
                .changed();
        });
        ui.end_row();
        if reset_button(ui, "load") {
            reset_group(p, base, Group::Load);
            p.load.kind = base.load.kind;
            c = true;
        }
        c
    });
    problem_ui(ui, problem, Group::Load);
    changed
}

/// The valve section of a shipped preset of `kind`: what the kind switch starts from when the
/// loaded preset has the other kind.
fn shipped_valve(kind: ValveKind) -> Option<hydrodrive_core::params::Valve> {
    let name = match kind {
        ValveKind::Direct => "paper-160-ideal",
        ValveKind::Pilot => "paper-160-pilot",
    };
    Params::shipped(name).and_then(Result::ok).map(|p| p.valve)
}

/// Whether a valve key belongs to the pilot stage (its poppet, chamber and orifice).
fn is_pilot_stage(row: &Row) -> bool {
    row.field().starts_with("pilot_") || row.field().starts_with("orifice_")
}

/// What a pilot-operated valve calls the keys its main stage shares with the direct valve:
/// `(key, knob label, hover text)`; keys not listed keep the table's texts.
const MAIN_STAGE: [(&str, &str, &str); 7] = [
    (
        "valve.spring_rate_n_per_mm",
        "km main spring",
        "Main stage's light spring. With x0m and xzm it sets the pressure difference the pilot flow must make across the main spool to open it (km·(x0m + xzm)/Am); its softness is why the valve's pressure barely rises with the flow.",
    ),
    (
        "valve.preload_mm",
        "x0m preload",
        "Main spring's compression at rest.",
    ),
    ("valve.overlap_mm", "xzm overlap", ""),
    ("valve.stroke_mm", "main stroke", ""),
    ("valve.diameter_mm", "dm main spool", ""),
    ("valve.mass_kg", "mm mass", ""),
    (
        "valve.damping_n_s_per_m",
        "bm damping",
        "Viscous damping of the main spool. Too little and the main spool buzzes at its port edge (a limit cycle with the chamber): below about 5000 N·s/m for the shipped valve.",
    ),
];

fn valve_ui(ui: &mut egui::Ui, p: &mut Params, base: &Params, problem: Option<&Problem>) -> bool {
    let changed = group_ui(ui, Group::Valve, false, |ui| {
        let mut c = false;
        ui.label("kind").on_hover_text("Direct: one spring-loaded spool that both senses the pressure and passes the flow. Pilot-operated: a small pilot poppet sets the pressure and a main spool on a light spring passes the flow, so the pressure rises far less with the flow.");
        let mut kind = p.valve.kind;
        ui.horizontal(|ui| {
            ui.radio_value(&mut kind, ValveKind::Direct, "direct");
            ui.radio_value(&mut kind, ValveKind::Pilot, "pilot-operated");
        });
        ui.end_row();
        if kind != p.valve.kind {
            // Start the other kind from a valve of that kind: the loaded preset's if it has one,
            // else the shipped one (same setting).
            p.valve = if base.valve.kind == kind {
                base.valve.clone()
            } else {
                shipped_valve(kind).unwrap_or_else(|| {
                    let mut v = p.valve.clone();
                    v.kind = kind;
                    v
                })
            };
            c = true;
        }
        let pilot = p.valve.kind == ValveKind::Pilot;
        for row in table::group_rows(Group::Valve).filter(|r| r.knob().is_some()) {
            if is_pilot_stage(row) {
                continue;
            }
            let renamed = MAIN_STAGE.iter().find(|(k, _, _)| *k == row.key);
            c |= match renamed {
                Some((_, label, hover)) if pilot => {
                    let hover = if hover.is_empty() { row.help } else { hover };
                    knob_as(ui, p, row, label, hover)
                }
                _ => knob(ui, p, row),
            };
        }
        if pilot {
            c |= knobs(ui, p, Group::Valve, is_pilot_stage);
        }
        let (name, hover, what) = if pilot {
            (
                "p_set",
                "Setting: the inlet pressure where the main port starts to open with the pilot just cracked, kp·x0p/Ap + km·(x0m + xzm)/Am. Derived, not set.",
                "main stage",
            )
        } else {
            (
                "p_crack",
                "Cracking pressure Cs·(x0 + xz)/S: where the port starts to pass flow. Derived, not set.",
                "spool",
            )
        };
        ui.label(name).on_hover_text(hover);
        ui.label(RichText::new(format!("{:.2} MPa", p.cracking_pressure_mpa())).strong())
            .on_hover_text(what);
        ui.end_row();
        if reset_button(ui, "valve") {
            p.valve = base.valve.clone();
            c = true;
        }
        c
    });
    problem_ui(ui, problem, Group::Valve);
    for w in p.warnings() {
        ui.label(RichText::new(format!("Warning: {w}")).color(Color32::from_rgb(190, 120, 0)));
    }
    changed
}

/// E(p) of the current fluid, 0 … 40 MPa, in MPa.
pub fn modulus_curve(p: &Params) -> Vec<[f64; 2]> {
    let f = Fluid::from_params(p);
    (0..=200)
        .map(|i| f64::from(i) * 0.2)
        .map(|mpa| [mpa, f.bulk_modulus_pa(mpa * 1e6) * 1e-6])
        .collect()
}

fn fluid_ui(ui: &mut egui::Ui, p: &mut Params, base: &Params, problem: Option<&Problem>) -> bool {
    let changed = group_ui(ui, Group::Fluid, true, |ui| {
        let mut c = knobs(ui, p, Group::Fluid, |_| true);
        if reset_button(ui, "fluid") {
            reset_group(p, base, Group::Fluid);
            c = true;
        }
        c
    });
    problem_ui(ui, problem, Group::Fluid);
    Plot::new("modulus-of-pressure")
        .height(110.0)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .x_axis_label("p1 [MPa]")
        .y_axis_label("E [MPa]")
        .include_y(0.0)
        .show(ui, |pu| {
            // A plain line strip (not egui_plot's aggregation into bands, which breaks into
            // dots where the software renderer's look draws without feathering).
            pu.line(
                Line::new("E(p1)", PlotPoints::from(modulus_curve(p)))
                    .color(Color32::GRAY)
                    .allow_band(false),
            )
        });
    changed
}

fn motor_ui(ui: &mut egui::Ui, p: &mut Params, base: &Params, problem: Option<&Problem>) -> bool {
    let changed = group_ui(ui, Group::Motor, true, |ui| {
        let mut c = false;
        let size = table::row("motor.displacement_cm3");
        let label = ui
            .label(size.map_or_else(|| "V2 size".to_owned(), Row::knob_label))
            .on_hover_text(size.map_or("", |r| r.help));
        let current = p.motor.displacement_cm3;
        let text = PRG22_SIZES
            .iter()
            .find(|(v, _)| (v - current).abs() < 1e-9)
            .map_or_else(
                || format!("{current:.0} cm³ (custom)"),
                |(v, _)| format!("{v:.0} cm³"),
            );
        egui::ComboBox::from_id_salt("motor-size")
            .selected_text(text)
            .show_ui(ui, |ui| {
                for (v2, mc) in PRG22_SIZES {
                    if ui
                        .selectable_label(
                            (v2 - current).abs() < 1e-9,
                            format!("{v2:.0} cm³ · Mc {mc:.0} N·m"),
                        )
                        .clicked()
                    {
                        p.motor.displacement_cm3 = v2;
                        p.motor.inactive_volume_cm3 = 0.3 * v2;
                        p.load.torque_nm = mc;
                        c = true;
                    }
                }
            })
            .response
            .labelled_by(label.id);
        ui.end_row();
        c |= knobs(ui, p, Group::Motor, |_| true);
        if reset_button(ui, "motor") {
            reset_group(p, base, Group::Motor);
            c = true;
        }
        c
    });
    problem_ui(ui, problem, Group::Motor);
    changed
}
