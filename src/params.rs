//! The preset schema: what a TOML preset may say, in engineering units, with the defaults of the
//! paper's 160 cm³ ideal case, and the checks that turn a parsed file into valid parameters.
//!
//! Every key carries its unit in its name. A preset lists only what differs from the defaults;
//! an unknown key is an error. `--set section.key=value` edits the same keys. Validation names
//! the key, the value, its unit and the allowed range.

use serde::{Deserialize, Serialize};
use std::path::Path;

/// The shipped presets, embedded so the default works anywhere: `(name, TOML text)`.
pub const SHIPPED_PRESETS: &[(&str, &str)] = &[
    (
        "paper-160-ideal",
        include_str!("../presets/paper-160-ideal.toml"),
    ),
    (
        "paper-630-ideal",
        include_str!("../presets/paper-630-ideal.toml"),
    ),
    (
        "paper-160-operating",
        include_str!("../presets/paper-160-operating.toml"),
    ),
    (
        "paper-630-operating",
        include_str!("../presets/paper-630-operating.toml"),
    ),
    ("prg22-160", include_str!("../presets/prg22-160.toml")),
    ("prg22-200", include_str!("../presets/prg22-200.toml")),
    ("prg22-250", include_str!("../presets/prg22-250.toml")),
    ("prg22-320", include_str!("../presets/prg22-320.toml")),
    ("prg22-400", include_str!("../presets/prg22-400.toml")),
    ("prg22-500", include_str!("../presets/prg22-500.toml")),
    ("prg22-630", include_str!("../presets/prg22-630.toml")),
    (
        "paper-160-pilot",
        include_str!("../presets/paper-160-pilot.toml"),
    ),
    (
        "paper-630-pilot",
        include_str!("../presets/paper-630-pilot.toml"),
    ),
    (
        "winch-hoist-active",
        include_str!("../presets/winch-hoist-active.toml"),
    ),
    (
        "lesson-overshoot-and-valve-lag",
        include_str!("../presets/lesson-overshoot-and-valve-lag.toml"),
    ),
    (
        "lesson-air-and-stiffness",
        include_str!("../presets/lesson-air-and-stiffness.toml"),
    ),
    (
        "lesson-motor-size-and-stages",
        include_str!("../presets/lesson-motor-size-and-stages.toml"),
    ),
    (
        "lesson-feed-ripple",
        include_str!("../presets/lesson-feed-ripple.toml"),
    ),
];

/// The preset a run uses when none is named.
pub const DEFAULT_PRESET: &str = "paper-160-ideal";

/// The PRG-22 motor sizes of section 5 and the resistance moment the paper lists for each:
/// `(V2 [cm³], Mc [N·m])`.
pub const PRG22_SIZES: [(f64, f64); 7] = [
    (160.0, 360.0),
    (200.0, 450.0),
    (250.0, 560.0),
    (320.0, 715.0),
    (400.0, 900.0),
    (500.0, 1120.0),
    (630.0, 1430.0),
];

/// A whole preset: every parameter of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub name: String,
    pub description: String,
    /// A short lesson (markdown: what to look at, what to try, what happens and why), shown
    /// by the explorer beside the knobs; empty for most presets.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub lesson: String,
    pub run: Run,
    pub pump: Pump,
    pub motor: Motor,
    pub load: Load,
    pub feed_ripple: FeedRipple,
    pub valve: Valve,
    pub fluid: Fluid,
    pub circuit: Circuit,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Run {
    /// Simulated duration [s].
    pub t_end_s: f64,
    /// Interval between trace samples [s].
    pub sample_interval_s: f64,
    /// The solver's relative tolerance.
    pub rel_tol: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Pump {
    /// Geometric feed Q10 at e = 1 [l/min]; sets the displacement V1 = 2π·Q10/ω1.
    pub feed_lpm: f64,
    /// Shaft speed ω1 [rad/s].
    pub shaft_speed_rad_s: f64,
    /// Control parameter e (fraction of full displacement).
    pub control: f64,
    /// Compression/deformation coefficient C1 [cm³].
    pub c1_cm3: f64,
    /// Leakage coefficient C11 (times the leakage unit kL).
    pub c11: f64,
    /// Flow-over coefficient C12 (times kL).
    pub c12: f64,
    /// Inactive volume V10 [cm³].
    pub inactive_volume_cm3: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Motor {
    /// Working volume V2 [cm³ per revolution].
    pub displacement_cm3: f64,
    /// Inactive volume V20 [cm³].
    pub inactive_volume_cm3: f64,
    /// Compression/deformation coefficient C2 [cm³].
    pub c2_cm3: f64,
    /// Leakage coefficient C21 (times kL).
    pub c21: f64,
    /// Cross-port flow-over coefficient C22 (times kL).
    pub c22: f64,
    /// Mechanical efficiency ηm.
    pub mech_efficiency: f64,
    /// Moment of inertia of the rotating masses J [kg·m²].
    pub inertia_kg_m2: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LoadKind {
    /// Opposes rotation and holds the shaft at rest while |M2| ≤ Mc (friction, cutting).
    Reactive,
    /// Acts in one direction whatever the shaft does (a hanging load on a winch).
    Active,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Load {
    pub kind: LoadKind,
    /// Steady resistance moment Mc0 [N·m].
    pub torque_nm: f64,
    /// Rise time T of the exponential load law, eq. (12) [s]; 0 is a step.
    pub rise_time_s: f64,
    /// Load ripple amplitude Mω [N·m].
    pub ripple_nm: f64,
    /// Load ripple frequency ΩL/2π [Hz].
    pub ripple_hz: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FeedRipple {
    /// Ripple depth k ∈ [0, 1]: 0 is a constant feed, 1 is eq. (11) in full.
    pub depth: f64,
    /// Ripple angular frequency Ωf [rad/s].
    pub omega_rad_s: f64,
    /// Shift τ between the two half-sinusoids [s].
    pub shift_s: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ValveKind {
    /// Direct-acting spring-loaded spool.
    Direct,
    /// Pilot-operated: the keys above describe its main stage; the `pilot_*` and `orifice_*`
    /// keys its pilot stage, chamber and balancing orifice.
    Pilot,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Valve {
    pub kind: ValveKind,
    /// Spring rate Cs [N/mm].
    pub spring_rate_n_per_mm: f64,
    /// Spring preload compression x0 [mm].
    pub preload_mm: f64,
    /// Positive overlap xz: travel before the port opens [mm].
    pub overlap_mm: f64,
    /// Stroke limit xmax [mm].
    pub stroke_mm: f64,
    /// Seat/ram diameter d [mm].
    pub diameter_mm: f64,
    /// Moving mass m [kg].
    pub mass_kg: f64,
    /// Viscous damping b [N·s/m].
    pub damping_n_s_per_m: f64,
    /// Discharge (flow) coefficient μ.
    pub discharge_coeff: f64,
    /// Steady flow-force coefficient (cos of the jet angle; 0 = no flow force). Direct valve only.
    pub flow_force_coeff: f64,
    /// Pilot poppet's spring rate kp [N/mm] (pilot valve).
    pub pilot_spring_rate_n_per_mm: f64,
    /// Pilot spring preload compression x0p [mm].
    pub pilot_preload_mm: f64,
    /// Pilot seat diameter dp [mm].
    pub pilot_seat_diameter_mm: f64,
    /// Pilot poppet's stroke limit [mm].
    pub pilot_stroke_mm: f64,
    /// Pilot poppet's moving mass [kg].
    pub pilot_mass_kg: f64,
    /// Pilot poppet's viscous damping [N·s/m].
    pub pilot_damping_n_s_per_m: f64,
    /// Volume of the chamber between the stages, behind the main spool [cm³].
    pub pilot_chamber_cm3: f64,
    /// Balancing orifice diameter do, from the inlet into the chamber [mm].
    pub orifice_diameter_mm: f64,
    /// Balancing orifice discharge coefficient.
    pub orifice_discharge_coeff: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Fluid {
    /// Density ρ [kg/m³].
    pub density_kg_m3: f64,
    /// Polytropic index K of the air.
    pub polytropic_index: f64,
    /// Slope A of the oil's modulus with pressure.
    pub modulus_slope: f64,
    /// Oil modulus B at zero gauge pressure [MPa].
    pub modulus_mpa: f64,
    /// Undissolved air m0 at atmospheric pressure [% by volume].
    pub air_content_pct: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Circuit {
    /// Volume of the pressure line Vline [cm³].
    pub line_volume_cm3: f64,
    /// Valve cavity V3 [cm³].
    pub valve_cavity_cm3: f64,
    /// Leakage unit kL multiplying C11, C12, C21, C22 [l/min per MPa].
    pub leak_unit_lpm_per_mpa: f64,
    /// Suction pressure p0 [MPa gauge].
    pub suction_mpa: f64,
    /// Drain pressure p0' [MPa gauge].
    pub drain_mpa: f64,
    /// Motor outlet / valve outlet pressure p2 [MPa gauge].
    pub outlet_mpa: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            name: DEFAULT_PRESET.to_owned(),
            description: "The paper's 160 cm³ PRG-22 motor under ideal conditions (Figs. 7-11)"
                .to_owned(),
            lesson: String::new(),
            run: Run::default(),
            pump: Pump::default(),
            motor: Motor::default(),
            load: Load::default(),
            feed_ripple: FeedRipple::default(),
            valve: Valve::default(),
            fluid: Fluid::default(),
            circuit: Circuit::default(),
        }
    }
}

impl Default for Run {
    fn default() -> Self {
        Self {
            t_end_s: 1.5,
            sample_interval_s: 5e-4,
            rel_tol: 1e-5,
        }
    }
}

impl Default for Pump {
    fn default() -> Self {
        Self {
            feed_lpm: 100.0,
            shaft_speed_rad_s: 125.0,
            control: 1.0,
            c1_cm3: 8.5,
            c11: 1.5,
            c12: 3.5,
            inactive_volume_cm3: 20.0,
        }
    }
}

impl Default for Motor {
    fn default() -> Self {
        Self {
            displacement_cm3: 160.0,
            inactive_volume_cm3: 48.0,
            c2_cm3: 1.0,
            c21: 1.5,
            c22: 12.99,
            mech_efficiency: 0.9,
            inertia_kg_m2: 3.6,
        }
    }
}

impl Default for Load {
    fn default() -> Self {
        Self {
            kind: LoadKind::Reactive,
            torque_nm: 365.0,
            rise_time_s: 0.0,
            ripple_nm: 0.0,
            ripple_hz: 2.0,
        }
    }
}

impl Default for FeedRipple {
    fn default() -> Self {
        Self {
            depth: 0.0,
            omega_rad_s: 125.0,
            shift_s: 0.05,
        }
    }
}

impl Default for Valve {
    fn default() -> Self {
        Self {
            kind: ValveKind::Direct,
            spring_rate_n_per_mm: 196.133,
            preload_mm: 1.25,
            overlap_mm: 5.3,
            stroke_mm: 12.0,
            diameter_mm: 8.0,
            mass_kg: 0.05,
            damping_n_s_per_m: 2500.0,
            discharge_coeff: 0.65,
            flow_force_coeff: 0.0,
            pilot_spring_rate_n_per_mm: 50.0,
            pilot_preload_mm: 2.36264,
            pilot_seat_diameter_mm: 2.5,
            pilot_stroke_mm: 1.0,
            pilot_mass_kg: 0.005,
            pilot_damping_n_s_per_m: 40.0,
            pilot_chamber_cm3: 2.0,
            orifice_diameter_mm: 0.8,
            orifice_discharge_coeff: 0.7,
        }
    }
}

impl Default for Fluid {
    fn default() -> Self {
        Self {
            density_kg_m3: 870.0,
            polytropic_index: 1.2,
            modulus_slope: 12.62,
            modulus_mpa: 1740.0,
            air_content_pct: 0.925,
        }
    }
}

impl Default for Circuit {
    fn default() -> Self {
        Self {
            line_volume_cm3: 100.0,
            valve_cavity_cm3: 10.0,
            leak_unit_lpm_per_mpa: 0.025,
            suction_mpa: 0.0,
            drain_mpa: 0.0,
            outlet_mpa: 0.0,
        }
    }
}

/// Why a preset or an override was refused.
#[derive(Debug, thiserror::Error)]
pub enum ParamsError {
    #[error("{source_name}: {message}")]
    Parse {
        source_name: String,
        message: String,
    },
    #[error("{source_name}: cannot read the file: {reason}")]
    Read { source_name: String, reason: String },
    #[error(
        "unknown preset '{name}'; the shipped presets are: {known}. A path to a .toml file also works"
    )]
    UnknownPreset { name: String, known: String },
    #[error("--set '{text}': {reason}")]
    BadOverride { text: String, reason: String },
    #[error(
        "{source_name}: {key} = {}{}{unit} is out of range: {rule}",
        bound_text(*.value),
        if .unit.is_empty() { "" } else { " " }
    )]
    OutOfRange {
        source_name: String,
        key: String,
        value: f64,
        unit: &'static str,
        rule: String,
    },
    #[error("{source_name}: {message}")]
    Inconsistent {
        source_name: String,
        message: String,
    },
}

/// A value or range bound as a user reads it: 0.01, 3600, and 1e-12 rather than
/// 0.000000000001.
fn bound_text(x: f64) -> String {
    if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e7) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A preset as text, with the name errors should show for it.
#[derive(Clone, Debug)]
pub struct PresetSource {
    /// The preset's name or the file's path, as errors name it.
    pub label: String,
    pub text: String,
}

impl PresetSource {
    /// A shipped preset by name, or a file when `name_or_path` ends in `.toml` or names an
    /// existing file.
    pub fn find(name_or_path: &str) -> Result<Self, ParamsError> {
        if let Some((_, text)) = SHIPPED_PRESETS.iter().find(|(n, _)| *n == name_or_path) {
            return Ok(Self {
                label: format!("preset '{name_or_path}'"),
                text: (*text).to_owned(),
            });
        }
        let path = Path::new(name_or_path);
        if path.exists() || name_or_path.ends_with(".toml") || name_or_path.contains('/') {
            let text = std::fs::read_to_string(path).map_err(|e| ParamsError::Read {
                source_name: name_or_path.to_owned(),
                reason: e.to_string(),
            })?;
            return Ok(Self {
                label: name_or_path.to_owned(),
                text,
            });
        }
        Err(ParamsError::UnknownPreset {
            name: name_or_path.to_owned(),
            known: SHIPPED_PRESETS
                .iter()
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join(", "),
        })
    }

    /// Parses the text, applies the `key=value` overrides in order, and validates.
    pub fn resolve(&self, overrides: &[String]) -> Result<Params, ParamsError> {
        let mut table: toml::Table =
            self.text
                .parse()
                .map_err(|e: toml::de::Error| ParamsError::Parse {
                    source_name: self.label.clone(),
                    message: one_line(&e, Some(&self.text)),
                })?;
        for text in overrides {
            apply_override(&mut table, text)?;
        }
        let label = if overrides.is_empty() {
            self.label.clone()
        } else {
            format!("{} with --set", self.label)
        };
        // Straight from the text when nothing was overridden, so an error has a line and column.
        let params: Params = if overrides.is_empty() {
            toml::from_str(&self.text).map_err(|e| ParamsError::Parse {
                source_name: label.clone(),
                message: one_line(&e, Some(&self.text)),
            })?
        } else {
            toml::Value::Table(table)
                .try_into()
                .map_err(|e: toml::de::Error| ParamsError::Parse {
                    source_name: label.clone(),
                    message: one_line(&e, None),
                })?
        };
        params.validate(&label)?;
        Ok(params)
    }
}

/// A TOML error as one line: where it is in the text (line and column) when known, and what.
fn one_line(e: &toml::de::Error, text: Option<&str>) -> String {
    let full = e.to_string();
    let what: Vec<&str> = full
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.contains('|'))
        .collect();
    let what = what.join(" ");
    match (e.span(), text) {
        (Some(span), Some(text)) if span.start <= text.len() => {
            let before = &text[..span.start];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            let source_line = text.lines().nth(line - 1).unwrap_or("").trim();
            format!(
                "line {line}, column {column} (`{source_line}`): {}",
                e.message()
            )
        }
        _ => what,
    }
}

/// Reads `section.key=value` into the table. The value is read as TOML (a number, a quoted or
/// bare string, a boolean); the key's existence and type are checked when the table is
/// deserialised.
fn apply_override(table: &mut toml::Table, text: &str) -> Result<(), ParamsError> {
    let bad = |reason: &str| ParamsError::BadOverride {
        text: text.to_owned(),
        reason: reason.to_owned(),
    };
    let (key, raw) = text
        .split_once('=')
        .ok_or_else(|| bad("expected KEY=VALUE, e.g. fluid.air_content_pct=5"))?;
    let key = key.trim();
    let raw = raw.trim();
    if raw.is_empty() {
        return Err(bad("the value is empty"));
    }
    let value: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t
            .remove("v")
            .ok_or_else(|| bad("the value could not be read"))?,
        Err(_) => toml::Value::String(raw.to_owned()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    match parts.as_slice() {
        [top] if matches!(*top, "name" | "description" | "lesson") => {
            table.insert((*top).to_owned(), value);
        }
        [section, field] if !section.is_empty() && !field.is_empty() => {
            let Some(known) = Params::section_keys(section) else {
                return Err(bad(&format!(
                    "unknown section '{section}'; sections are {}",
                    Params::SECTIONS.join(", ")
                )));
            };
            if !known.contains(field) {
                return Err(bad(&format!(
                    "unknown key '{field}' in [{section}]; its keys are {}",
                    known.join(", ")
                )));
            }
            let entry = table
                .entry((*section).to_owned())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            let toml::Value::Table(sec) = entry else {
                return Err(bad(&format!("'{section}' in the preset is not a table")));
            };
            sec.insert((*field).to_owned(), value);
        }
        _ => {
            return Err(bad(
                "the key must be section.key (e.g. valve.preload_mm), or name, or description",
            ));
        }
    }
    Ok(())
}

/// One range rule for one key.
struct Rule {
    key: &'static str,
    unit: &'static str,
    min: f64,
    min_open: bool,
    max: f64,
    max_open: bool,
}

const fn closed(key: &'static str, unit: &'static str, min: f64, max: f64) -> Rule {
    Rule {
        key,
        unit,
        min,
        min_open: false,
        max,
        max_open: false,
    }
}
const fn positive(key: &'static str, unit: &'static str, max: f64) -> Rule {
    Rule {
        key,
        unit,
        min: 0.0,
        min_open: true,
        max,
        max_open: false,
    }
}

impl Params {
    pub const SECTIONS: [&'static str; 8] = [
        "run",
        "pump",
        "motor",
        "load",
        "feed_ripple",
        "valve",
        "fluid",
        "circuit",
    ];

    /// The keys of one section, as the schema names them.
    pub fn section_keys(section: &str) -> Option<&'static [&'static str]> {
        Some(match section {
            "run" => &["t_end_s", "sample_interval_s", "rel_tol"],
            "pump" => &[
                "feed_lpm",
                "shaft_speed_rad_s",
                "control",
                "c1_cm3",
                "c11",
                "c12",
                "inactive_volume_cm3",
            ],
            "motor" => &[
                "displacement_cm3",
                "inactive_volume_cm3",
                "c2_cm3",
                "c21",
                "c22",
                "mech_efficiency",
                "inertia_kg_m2",
            ],
            "load" => &["kind", "torque_nm", "rise_time_s", "ripple_nm", "ripple_hz"],
            "feed_ripple" => &["depth", "omega_rad_s", "shift_s"],
            "valve" => &[
                "kind",
                "spring_rate_n_per_mm",
                "preload_mm",
                "overlap_mm",
                "stroke_mm",
                "diameter_mm",
                "mass_kg",
                "damping_n_s_per_m",
                "discharge_coeff",
                "flow_force_coeff",
                "pilot_spring_rate_n_per_mm",
                "pilot_preload_mm",
                "pilot_seat_diameter_mm",
                "pilot_stroke_mm",
                "pilot_mass_kg",
                "pilot_damping_n_s_per_m",
                "pilot_chamber_cm3",
                "orifice_diameter_mm",
                "orifice_discharge_coeff",
            ],
            "fluid" => &[
                "density_kg_m3",
                "polytropic_index",
                "modulus_slope",
                "modulus_mpa",
                "air_content_pct",
            ],
            "circuit" => &[
                "line_volume_cm3",
                "valve_cavity_cm3",
                "leak_unit_lpm_per_mpa",
                "suction_mpa",
                "drain_mpa",
                "outlet_mpa",
            ],
            _ => return None,
        })
    }

    /// The shipped preset `name`, resolved; `None` if no such preset ships.
    pub fn shipped(name: &str) -> Option<Result<Self, ParamsError>> {
        SHIPPED_PRESETS
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(n, text)| {
                PresetSource {
                    label: format!("preset '{n}'"),
                    text: (*text).to_owned(),
                }
                .resolve(&[])
            })
    }

    /// Every parameter as TOML, readable back by [`PresetSource::resolve`] unchanged.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# cannot serialise: {e}\n"))
    }

    /// Every numeric key, dotted (`valve.preload_mm`), in schema order.
    pub fn numeric_keys() -> Vec<&'static str> {
        Self::default()
            .numeric_fields()
            .into_iter()
            .map(|(k, _)| k)
            .collect()
    }

    /// Numeric value of a dotted key, for sweeps, tables and the GUI.
    pub fn value(&self, key: &str) -> Option<f64> {
        self.numeric_fields()
            .into_iter()
            .find(|(k, _)| *k == key)
            .map(|(_, v)| v)
    }

    fn numeric_fields(&self) -> Vec<(&'static str, f64)> {
        let (r, p, m, l, f, v, fl, c) = (
            &self.run,
            &self.pump,
            &self.motor,
            &self.load,
            &self.feed_ripple,
            &self.valve,
            &self.fluid,
            &self.circuit,
        );
        vec![
            ("run.t_end_s", r.t_end_s),
            ("run.sample_interval_s", r.sample_interval_s),
            ("run.rel_tol", r.rel_tol),
            ("pump.feed_lpm", p.feed_lpm),
            ("pump.shaft_speed_rad_s", p.shaft_speed_rad_s),
            ("pump.control", p.control),
            ("pump.c1_cm3", p.c1_cm3),
            ("pump.c11", p.c11),
            ("pump.c12", p.c12),
            ("pump.inactive_volume_cm3", p.inactive_volume_cm3),
            ("motor.displacement_cm3", m.displacement_cm3),
            ("motor.inactive_volume_cm3", m.inactive_volume_cm3),
            ("motor.c2_cm3", m.c2_cm3),
            ("motor.c21", m.c21),
            ("motor.c22", m.c22),
            ("motor.mech_efficiency", m.mech_efficiency),
            ("motor.inertia_kg_m2", m.inertia_kg_m2),
            ("load.torque_nm", l.torque_nm),
            ("load.rise_time_s", l.rise_time_s),
            ("load.ripple_nm", l.ripple_nm),
            ("load.ripple_hz", l.ripple_hz),
            ("feed_ripple.depth", f.depth),
            ("feed_ripple.omega_rad_s", f.omega_rad_s),
            ("feed_ripple.shift_s", f.shift_s),
            ("valve.spring_rate_n_per_mm", v.spring_rate_n_per_mm),
            ("valve.preload_mm", v.preload_mm),
            ("valve.overlap_mm", v.overlap_mm),
            ("valve.stroke_mm", v.stroke_mm),
            ("valve.diameter_mm", v.diameter_mm),
            ("valve.mass_kg", v.mass_kg),
            ("valve.damping_n_s_per_m", v.damping_n_s_per_m),
            ("valve.discharge_coeff", v.discharge_coeff),
            ("valve.flow_force_coeff", v.flow_force_coeff),
            (
                "valve.pilot_spring_rate_n_per_mm",
                v.pilot_spring_rate_n_per_mm,
            ),
            ("valve.pilot_preload_mm", v.pilot_preload_mm),
            ("valve.pilot_seat_diameter_mm", v.pilot_seat_diameter_mm),
            ("valve.pilot_stroke_mm", v.pilot_stroke_mm),
            ("valve.pilot_mass_kg", v.pilot_mass_kg),
            ("valve.pilot_damping_n_s_per_m", v.pilot_damping_n_s_per_m),
            ("valve.pilot_chamber_cm3", v.pilot_chamber_cm3),
            ("valve.orifice_diameter_mm", v.orifice_diameter_mm),
            ("valve.orifice_discharge_coeff", v.orifice_discharge_coeff),
            ("fluid.density_kg_m3", fl.density_kg_m3),
            ("fluid.polytropic_index", fl.polytropic_index),
            ("fluid.modulus_slope", fl.modulus_slope),
            ("fluid.modulus_mpa", fl.modulus_mpa),
            ("fluid.air_content_pct", fl.air_content_pct),
            ("circuit.line_volume_cm3", c.line_volume_cm3),
            ("circuit.valve_cavity_cm3", c.valve_cavity_cm3),
            ("circuit.leak_unit_lpm_per_mpa", c.leak_unit_lpm_per_mpa),
            ("circuit.suction_mpa", c.suction_mpa),
            ("circuit.drain_mpa", c.drain_mpa),
            ("circuit.outlet_mpa", c.outlet_mpa),
        ]
    }

    const RULES: &'static [Rule] = &[
        positive("run.t_end_s", "s", 3600.0),
        closed("run.sample_interval_s", "s", 1e-6, 1.0),
        closed("run.rel_tol", "", 1e-12, 1e-2),
        positive("pump.feed_lpm", "l/min", 10_000.0),
        positive("pump.shaft_speed_rad_s", "rad/s", 2_000.0),
        closed("pump.control", "", 0.0, 1.0),
        closed("pump.c1_cm3", "cm³", 0.0, 1e4),
        closed("pump.c11", "", 0.0, 1e4),
        closed("pump.c12", "", 0.0, 1e4),
        closed("pump.inactive_volume_cm3", "cm³", 0.0, 1e6),
        positive("motor.displacement_cm3", "cm³", 1e5),
        closed("motor.inactive_volume_cm3", "cm³", 0.0, 1e6),
        closed("motor.c2_cm3", "cm³", 0.0, 1e4),
        closed("motor.c21", "", 0.0, 1e4),
        closed("motor.c22", "", 0.0, 1e4),
        Rule {
            key: "motor.mech_efficiency",
            unit: "",
            min: 0.0,
            min_open: true,
            max: 1.0,
            max_open: false,
        },
        positive("motor.inertia_kg_m2", "kg·m²", 1e6),
        closed("load.torque_nm", "N·m", 0.0, 1e6),
        closed("load.rise_time_s", "s", 0.0, 100.0),
        closed("load.ripple_nm", "N·m", 0.0, 1e6),
        closed("load.ripple_hz", "Hz", 0.0, 1e4),
        closed("feed_ripple.depth", "", 0.0, 1.0),
        positive("feed_ripple.omega_rad_s", "rad/s", 1e5),
        closed("feed_ripple.shift_s", "s", 0.0, 10.0),
        positive("valve.spring_rate_n_per_mm", "N/mm", 1e6),
        closed("valve.preload_mm", "mm", 0.0, 1e3),
        closed("valve.overlap_mm", "mm", 0.0, 1e3),
        positive("valve.stroke_mm", "mm", 1e3),
        positive("valve.diameter_mm", "mm", 1e3),
        positive("valve.mass_kg", "kg", 1e3),
        closed("valve.damping_n_s_per_m", "N·s/m", 0.0, 1e8),
        Rule {
            key: "valve.discharge_coeff",
            unit: "",
            min: 0.0,
            min_open: true,
            max: 1.0,
            max_open: false,
        },
        closed("valve.flow_force_coeff", "", 0.0, 1.0),
        positive("valve.pilot_spring_rate_n_per_mm", "N/mm", 1e6),
        closed("valve.pilot_preload_mm", "mm", 0.0, 1e3),
        positive("valve.pilot_seat_diameter_mm", "mm", 1e3),
        positive("valve.pilot_stroke_mm", "mm", 1e3),
        positive("valve.pilot_mass_kg", "kg", 1e3),
        closed("valve.pilot_damping_n_s_per_m", "N·s/m", 0.0, 1e8),
        positive("valve.pilot_chamber_cm3", "cm³", 1e6),
        positive("valve.orifice_diameter_mm", "mm", 1e3),
        Rule {
            key: "valve.orifice_discharge_coeff",
            unit: "",
            min: 0.0,
            min_open: true,
            max: 1.0,
            max_open: false,
        },
        closed("fluid.density_kg_m3", "kg/m³", 100.0, 5000.0),
        closed("fluid.polytropic_index", "", 1.0, 1.4),
        closed("fluid.modulus_slope", "", 0.0, 100.0),
        closed("fluid.modulus_mpa", "MPa", 100.0, 1e5),
        Rule {
            key: "fluid.air_content_pct",
            unit: "%",
            min: 0.0,
            min_open: false,
            max: 100.0,
            max_open: true,
        },
        closed("circuit.line_volume_cm3", "cm³", 0.0, 1e6),
        closed("circuit.valve_cavity_cm3", "cm³", 0.0, 1e6),
        closed("circuit.leak_unit_lpm_per_mpa", "l/min per MPa", 0.0, 1e3),
        closed("circuit.suction_mpa", "MPa", -0.09, 10.0),
        closed("circuit.drain_mpa", "MPa", -0.09, 10.0),
        closed("circuit.outlet_mpa", "MPa", -0.09, 50.0),
    ];

    /// Checks every value against its physical range and the combinations that cannot work.
    pub fn validate(&self, source_name: &str) -> Result<(), ParamsError> {
        for (key, value) in self.numeric_fields() {
            let Some(rule) = Self::RULES.iter().find(|r| r.key == key) else {
                continue;
            };
            let below = if rule.min_open {
                value <= rule.min
            } else {
                value < rule.min
            };
            let above = if rule.max_open {
                value >= rule.max
            } else {
                value > rule.max
            };
            if !value.is_finite() || below || above {
                let lo = if rule.min_open { "(" } else { "[" };
                let hi = if rule.max_open { ")" } else { "]" };
                let unit = if rule.unit.is_empty() {
                    String::new()
                } else {
                    format!(" {}", rule.unit)
                };
                return Err(ParamsError::OutOfRange {
                    source_name: source_name.to_owned(),
                    key: key.to_owned(),
                    value,
                    unit: rule.unit,
                    rule: format!(
                        "allowed {lo}{}, {}{hi}{unit}",
                        bound_text(rule.min),
                        bound_text(rule.max)
                    ),
                });
            }
        }
        let v = &self.valve;
        if v.stroke_mm <= v.overlap_mm {
            return Err(ParamsError::Inconsistent {
                source_name: source_name.to_owned(),
                message: format!(
                    "valve.stroke_mm = {} mm is not longer than valve.overlap_mm = {} mm: the valve port could never open",
                    v.stroke_mm, v.overlap_mm
                ),
            });
        }
        if v.kind == ValveKind::Pilot && v.flow_force_coeff != 0.0 {
            return Err(ParamsError::Inconsistent {
                source_name: source_name.to_owned(),
                message: format!(
                    "valve.flow_force_coeff = {} is for the direct valve; the pilot-operated valve's main stage is modelled without flow force (set it to 0)",
                    v.flow_force_coeff
                ),
            });
        }
        if self.run.sample_interval_s > self.run.t_end_s {
            return Err(ParamsError::Inconsistent {
                source_name: source_name.to_owned(),
                message: format!(
                    "run.sample_interval_s = {} s is longer than run.t_end_s = {} s: the trace would hold no sample after t = 0",
                    self.run.sample_interval_s, self.run.t_end_s
                ),
            });
        }
        Ok(())
    }

    /// Legal combinations whose outcome a user may not expect, in plain words.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        let crack_mpa = self.cracking_pressure_mpa();
        let load_mpa = self.load_pressure_mpa();
        if crack_mpa <= load_mpa {
            out.push(format!(
                "the valve cracks at {crack_mpa:.1} MPa, below the {load_mpa:.1} MPa the load needs: the relief valve takes the pump's flow and the motor never reaches its speed"
            ));
        }
        out
    }

    /// The valve's setting [MPa gauge]: for the direct valve p_crack = Cs·(x0 + xz)/S; for the
    /// pilot valve the inlet pressure at which its main port starts to open with the pilot
    /// just cracked, kp·x0p/Ap + km·(x0m + xzm)/Am (`model/pilot_valve.rs`). Both above p2.
    pub fn cracking_pressure_mpa(&self) -> f64 {
        crate::model::Drive::from_params(self).valve_setting_pa() * 1e-6 + self.circuit.outlet_mpa
    }

    /// The pressure the steady load needs: p2 + 2π·Mc0/(V2·ηm) [MPa].
    pub fn load_pressure_mpa(&self) -> f64 {
        let m = &self.motor;
        let v2_m3 = m.displacement_cm3 * 1e-6;
        self.circuit.outlet_mpa
            + std::f64::consts::TAU * self.load.torque_nm / (v2_m3 * m.mech_efficiency) * 1e-6
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn resolve(text: &str, sets: &[&str]) -> Result<Params, ParamsError> {
        let src = PresetSource {
            label: "test.toml".into(),
            text: text.into(),
        };
        src.resolve(&sets.iter().map(|s| (*s).to_owned()).collect::<Vec<_>>())
    }

    #[test]
    fn default_preset_file_equals_the_defaults() {
        let p = Params::shipped(DEFAULT_PRESET)
            .expect("ships")
            .expect("valid");
        assert_eq!(p, Params::default());
    }

    #[test]
    fn every_shipped_preset_resolves_and_round_trips() {
        for (name, _) in SHIPPED_PRESETS {
            let p = Params::shipped(name)
                .expect("ships")
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(&p.name, name, "the name key matches the file");
            let back = resolve(&p.to_toml(), &[]).expect("round trip");
            assert_eq!(back, p, "{name}");
        }
    }

    #[test]
    fn unknown_keys_are_refused_with_their_name() {
        let e = resolve("[valve]\nspring = 3\n", &[]).expect_err("unknown key");
        assert!(e.to_string().contains("spring"), "{e}");
        let e = resolve("", &["valve.spring=3"]).expect_err("unknown key");
        assert!(e.to_string().contains("unknown key 'spring'"), "{e}");
    }

    #[test]
    fn overrides_apply_and_ranges_name_key_value_unit() {
        let p = resolve("", &["fluid.air_content_pct=5", "load.kind=active"]).expect("valid");
        assert!((p.fluid.air_content_pct - 5.0).abs() < 1e-12);
        assert_eq!(p.load.kind, LoadKind::Active);
        let e = resolve("", &["fluid.air_content_pct=100"]).expect_err("foam");
        let msg = e.to_string();
        assert!(
            msg.contains("fluid.air_content_pct") && msg.contains("100") && msg.contains('%'),
            "{msg}"
        );
        let e = resolve("", &["valve.stroke_mm=5"]).expect_err("never opens");
        assert!(e.to_string().contains("could never open"), "{e}");
        let e = resolve("", &["valve.diameter_mm=abc"]).expect_err("wrong type");
        assert!(e.to_string().contains("diameter_mm"), "{e}");
    }

    #[test]
    fn cracking_pressure_is_spring_force_over_area() {
        // 196.133 N/mm × 6.55 mm / (π·8²/4 mm²) = 25.56 MPa
        let p = Params::default();
        assert!(
            (p.cracking_pressure_mpa() - 25.560).abs() < 0.01,
            "{}",
            p.cracking_pressure_mpa()
        );
        assert!(p.warnings().is_empty());
        let low = resolve("", &["valve.preload_mm=0", "valve.overlap_mm=0.5"]).expect("legal");
        assert_eq!(
            low.warnings().len(),
            1,
            "a valve below the load pressure warns"
        );
    }
}
