//! The knobs: parameter groups with units, the paper's symbols, a hover text saying what each
//! does physically, and a reset per group. Every slider stays inside a physical range; what the
//! model still refuses (a combination) is shown next to the group it concerns.

use crate::model::fluid::Fluid;
use crate::params::{LoadKind, PRG22_SIZES, Params, ValveKind};
use eframe::egui::{self, Color32, RichText};
use egui_plot::{Line, Plot, PlotPoints};
use std::ops::RangeInclusive;

/// One slider row of a grid: the paper's symbol, the value with its unit, a hover text.
/// Returns whether it moved.
fn knob(
    ui: &mut egui::Ui,
    value: &mut f64,
    range: RangeInclusive<f64>,
    symbol: &str,
    unit: &str,
    hover: &str,
) -> bool {
    let label = ui.label(symbol).on_hover_text(hover);
    let mut slider = egui::Slider::new(value, range).clamping(egui::SliderClamping::Always);
    if !unit.is_empty() {
        slider = slider.suffix(format!(" {unit}"));
    }
    let changed = ui
        .add(slider)
        .labelled_by(label.id)
        .on_hover_text(hover)
        .changed();
    ui.end_row();
    changed
}

/// A problem the parameters have, shown in the group of the key it names.
pub struct Problem<'a> {
    pub message: &'a str,
}

impl Problem<'_> {
    fn concerns(&self, sections: &[&str]) -> bool {
        sections
            .iter()
            .any(|s| self.message.contains(&format!("{s}.")))
    }
}

fn problem_ui(ui: &mut egui::Ui, problem: Option<&Problem>, sections: &[&str]) {
    if let Some(p) = problem.filter(|p| p.concerns(sections)) {
        ui.label(
            RichText::new(format!("Refused: {}", p.message)).color(Color32::from_rgb(200, 40, 40)),
        );
    }
}

fn group(
    ui: &mut egui::Ui,
    title: &str,
    open: bool,
    body: impl FnOnce(&mut egui::Ui) -> bool,
) -> bool {
    egui::CollapsingHeader::new(RichText::new(title).strong())
        .default_open(open)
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
    let changed = group(ui, "Feed & ripple", true, |ui| {
        let mut c = false;
        c |= knob(
            ui,
            &mut p.pump.feed_lpm,
            10.0..=300.0,
            "Q10 feed",
            "l/min",
            "Geometric pump feed at full control (e = 1): how much oil the pump pushes per minute. More feed fills the line faster: a higher, earlier start-up peak and a faster motor.",
        );
        c |= knob(
            ui,
            &mut p.feed_ripple.depth,
            0.0..=1.0,
            "k ripple depth",
            "",
            "How uneven the pump feed is: 0 is a constant feed (the paper's ideal conditions), 1 is eq. (11) in full, two rectified half-sines. The ripple shakes the pressure in steady running.",
        );
        c |= knob(
            ui,
            &mut p.feed_ripple.omega_rad_s,
            10.0..=1000.0,
            "Ωf ripple",
            "rad/s",
            "Angular frequency of the feed ripple's half-sines (the pump shaft speed in the paper's operating case).",
        );
        c |= knob(
            ui,
            &mut p.feed_ripple.shift_s,
            0.0..=0.1,
            "τ shift",
            "s",
            "Time shift between the two half-sines of eq. (11).",
        );
        if reset_button(ui, "feed") {
            p.pump.feed_lpm = base.pump.feed_lpm;
            p.feed_ripple = base.feed_ripple.clone();
            c = true;
        }
        c
    });
    problem_ui(ui, problem, &["pump", "feed_ripple"]);
    changed
}

fn load_ui(ui: &mut egui::Ui, p: &mut Params, base: &Params, problem: Option<&Problem>) -> bool {
    let changed = group(ui, "Load", true, |ui| {
        let mut c = false;
        c |= knob(
            ui,
            &mut p.load.torque_nm,
            0.0..=3000.0,
            "Mc0 load",
            "N·m",
            "Steady resistance moment on the motor shaft. The pressure in steady running is what the motor needs to carry it: p1 = 2π·Mc/(V2·ηm).",
        );
        c |= knob(
            ui,
            &mut p.load.rise_time_s,
            0.0..=0.5,
            "T rise",
            "s",
            "Time constant of the load's exponential rise, eq. (12); 0 is a step load.",
        );
        c |= knob(
            ui,
            &mut p.load.ripple_nm,
            0.0..=1000.0,
            "Mω ripple",
            "N·m",
            "Amplitude of the load's sinusoidal ripple, eq. (12).",
        );
        c |= knob(
            ui,
            &mut p.load.ripple_hz,
            0.0..=50.0,
            "ΩL/2π",
            "Hz",
            "Frequency of the load ripple.",
        );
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
            p.load = base.load.clone();
            c = true;
        }
        c
    });
    problem_ui(ui, problem, &["load"]);
    changed
}

/// The valve section of a shipped preset of `kind`: what the kind switch starts from when the
/// loaded preset has the other kind.
fn shipped_valve(kind: ValveKind) -> Option<crate::params::Valve> {
    let name = match kind {
        ValveKind::Direct => "paper-160-ideal",
        ValveKind::Pilot => "paper-160-pilot",
    };
    Params::shipped(name).and_then(Result::ok).map(|p| p.valve)
}

fn valve_ui(ui: &mut egui::Ui, p: &mut Params, base: &Params, problem: Option<&Problem>) -> bool {
    let changed = group(ui, "Safety valve", false, |ui| {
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
        let v = &mut p.valve;
        let (sym, what) = if pilot {
            (
                [
                    "km main spring",
                    "x0m preload",
                    "xzm overlap",
                    "main stroke",
                    "dm main spool",
                    "mm mass",
                    "bm damping",
                ],
                "main stage",
            )
        } else {
            (
                [
                    "Cs spring",
                    "x0 preload",
                    "xz overlap",
                    "xmax stroke",
                    "d diameter",
                    "m mass",
                    "b damping",
                ],
                "spool",
            )
        };
        c |= knob(
            ui,
            &mut v.spring_rate_n_per_mm,
            5.0..=1000.0,
            sym[0],
            "N/mm",
            if pilot {
                "Main stage's light spring. With x0m and xzm it sets the pressure difference the pilot flow must make across the main spool to open it (km·(x0m + xzm)/Am); its softness is why the valve's pressure barely rises with the flow."
            } else {
                "Spring rate. A stiffer spring raises the cracking pressure and the pressure the valve holds while it relieves."
            },
        );
        c |= knob(
            ui,
            &mut v.preload_mm,
            0.0..=20.0,
            sym[1],
            "mm",
            if pilot {
                "Main spring's compression at rest."
            } else {
                "Spring compression at rest. The spool lifts off its seat when S·p1 exceeds Cs·x0."
            },
        );
        c |= knob(
            ui,
            &mut v.overlap_mm,
            0.0..=10.0,
            sym[2],
            "mm",
            "Positive overlap: how far the spool travels before the port opens. It is the valve's lag: the pressure overshoots while the spool covers it.",
        );
        c |= knob(
            ui,
            &mut v.stroke_mm,
            1.0..=30.0,
            sym[3],
            "mm",
            "Stroke stop. It must be longer than the overlap, or the port could never open.",
        );
        c |= knob(
            ui,
            &mut v.diameter_mm,
            2.0..=30.0,
            sym[4],
            "mm",
            "Spool diameter: the area π·d²/4 the pressure pushes on, and the port's width.",
        );
        c |= knob(
            ui,
            &mut v.mass_kg,
            0.005..=1.0,
            sym[5],
            "kg",
            "Moving mass of the spool and its spring. Heavier spools react later.",
        );
        c |= knob(
            ui,
            &mut v.damping_n_s_per_m,
            0.0..=20_000.0,
            sym[6],
            "N·s/m",
            if pilot {
                "Viscous damping of the main spool. Too little and the main spool buzzes at its port edge (a limit cycle with the chamber): below about 5000 N·s/m for the shipped valve."
            } else {
                "Viscous damping of the spool. With the spring it sets the valve's time constant b/Cs and so how far the start-up pressure overshoots."
            },
        );
        if pilot {
            c |= knob(
                ui,
                &mut v.pilot_spring_rate_n_per_mm,
                5.0..=500.0,
                "kp pilot spring",
                "N/mm",
                "The pilot poppet's spring: with its preload it sets the pressure, kp·x0p/Ap.",
            );
            c |= knob(
                ui,
                &mut v.pilot_preload_mm,
                0.0..=10.0,
                "x0p pilot preload",
                "mm",
                "The pilot spring's compression at rest: the knob that sets the valve's pressure.",
            );
            c |= knob(
                ui,
                &mut v.pilot_seat_diameter_mm,
                0.5..=10.0,
                "dp pilot seat",
                "mm",
                "The pilot poppet's seat diameter: a small area, so a small spring holds a high pressure.",
            );
            c |= knob(
                ui,
                &mut v.pilot_damping_n_s_per_m,
                0.0..=1000.0,
                "bp pilot damping",
                "N·s/m",
                "Viscous damping of the pilot poppet.",
            );
            c |= knob(
                ui,
                &mut v.orifice_diameter_mm,
                0.1..=3.0,
                "do orifice",
                "mm",
                "The balancing orifice from the inlet into the chamber behind the main spool. The pilot flow through it makes the pressure difference that opens the main stage.",
            );
            c |= knob(
                ui,
                &mut v.pilot_chamber_cm3,
                0.1..=50.0,
                "Vc chamber",
                "cm³",
                "Volume of the chamber between the stages: its compressibility delays the main spool.",
            );
        }
        let (name, hover) = if pilot {
            (
                "p_set",
                "Setting: the inlet pressure where the main port starts to open with the pilot just cracked, kp·x0p/Ap + km·(x0m + xzm)/Am. Derived, not set.",
            )
        } else {
            (
                "p_crack",
                "Cracking pressure Cs·(x0 + xz)/S: where the port starts to pass flow. Derived, not set.",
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
    problem_ui(ui, problem, &["valve"]);
    for w in p.warnings() {
        ui.label(RichText::new(format!("Warning: {w}")).color(Color32::from_rgb(190, 120, 0)));
    }
    changed
}

/// E(p) of the current fluid, 0 … 40 MPa, in MPa.
pub fn modulus_curve(p: &Params) -> Vec<[f64; 2]> {
    let f = Fluid {
        density_kg_m3: p.fluid.density_kg_m3,
        polytropic_index: p.fluid.polytropic_index,
        modulus_slope: p.fluid.modulus_slope,
        modulus_pa: p.fluid.modulus_mpa * 1e6,
        air_fraction: p.fluid.air_content_pct / 100.0,
    };
    (0..=200)
        .map(|i| f64::from(i) * 0.2)
        .map(|mpa| [mpa, f.bulk_modulus_pa(mpa * 1e6) * 1e-6])
        .collect()
}

fn fluid_ui(ui: &mut egui::Ui, p: &mut Params, base: &Params, problem: Option<&Problem>) -> bool {
    let changed = group(ui, "Fluid", true, |ui| {
        let mut c = false;
        c |= knob(
            ui,
            &mut p.fluid.air_content_pct,
            0.0..=20.0,
            "m0 air",
            "%",
            "Undissolved air by volume at atmospheric pressure. Air makes the oil soft at low pressure: the pressure builds more slowly, the start-up peak drops, the drive gets springier.",
        );
        c |= knob(
            ui,
            &mut p.fluid.polytropic_index,
            1.0..=1.4,
            "K polytropic",
            "",
            "Polytropic index of the air: 1 isothermal, 1.4 adiabatic.",
        );
        c |= knob(
            ui,
            &mut p.fluid.modulus_mpa,
            500.0..=3000.0,
            "B oil modulus",
            "MPa",
            "Bulk modulus of the air-free oil at zero gauge pressure (it grows by A·p1).",
        );
        if reset_button(ui, "fluid") {
            p.fluid = base.fluid.clone();
            c = true;
        }
        c
    });
    problem_ui(ui, problem, &["fluid"]);
    Plot::new("modulus-of-pressure")
        .height(110.0)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .x_axis_label("p1 [MPa]")
        .y_axis_label("E [MPa]")
        .include_y(0.0)
        .show(ui, |pu| {
            pu.line(Line::new("E(p1)", PlotPoints::from(modulus_curve(p))).color(Color32::GRAY))
        });
    changed
}

fn motor_ui(ui: &mut egui::Ui, p: &mut Params, base: &Params, problem: Option<&Problem>) -> bool {
    let changed = group(ui, "Motor", true, |ui| {
        let mut c = false;
        let label = ui.label("V2 size").on_hover_text("PRG-22 planetary motor size (working volume). Picking one also sets its inactive volume (0.3·V2) and the resistance moment section 5 lists for it.");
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
        c |= knob(
            ui,
            &mut p.motor.inertia_kg_m2,
            0.1..=20.0,
            "J inertia",
            "kg·m²",
            "Moment of inertia of everything the motor turns. More inertia: a longer run-up with the valve open.",
        );
        c |= knob(
            ui,
            &mut p.motor.mech_efficiency,
            0.5..=1.0,
            "ηm efficiency",
            "",
            "Mechanical efficiency: the share of p1·V2/2π that reaches the shaft as torque.",
        );
        if reset_button(ui, "motor") {
            p.motor = base.motor.clone();
            c = true;
        }
        c
    });
    problem_ui(ui, problem, &["motor"]);
    changed
}
