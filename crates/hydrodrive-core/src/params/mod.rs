//! The preset schema: what a TOML preset may say, in engineering units, with the defaults of the
//! paper's 160 cm³ ideal case, and the checks that turn a parsed file into valid parameters.
//!
//! Every numeric key is a row of [`table::ROWS`]: its unit, default, range and texts live there,
//! and parsing, defaults, validation, [`Params::to_toml`] and the explorer's knobs all read
//! them. A preset lists only what differs from the defaults; an unknown key is an error.
//! `--set section.key=value` edits the same keys. Validation names the file, the key, the value,
//! its unit and the allowed range.

pub mod table;
pub mod units;

use std::fmt::Write as _;
use std::path::Path;
pub use table::{Group, Origin, ROWS, Row, row};

macro_rules! shipped {
    ($($name:literal),* $(,)?) => {
        &[$(($name, include_str!(concat!("../../../../presets/", $name, ".toml")))),*]
    };
}

/// The shipped circuit presets, embedded: `(name, TOML text)` ([`PresetSource::is_circuit`]).
pub const SHIPPED_CIRCUITS: &[(&str, &str)] = shipped!(
    "circuit-water-hammer",
    "circuit-cylinder",
    "circuit-meter-in",
    "circuit-accumulator",
);

/// The shipped presets, embedded so the default works anywhere: `(name, TOML text)`.
pub const SHIPPED_PRESETS: &[(&str, &str)] = shipped!(
    "paper-160-ideal",
    "paper-630-ideal",
    "paper-160-operating",
    "paper-630-operating",
    "prg22-160",
    "prg22-200",
    "prg22-250",
    "prg22-320",
    "prg22-400",
    "prg22-500",
    "prg22-630",
    "paper-160-pilot",
    "paper-630-pilot",
    "winch-hoist-active",
    "lesson-overshoot-and-valve-lag",
    "lesson-air-and-stiffness",
    "lesson-motor-size-and-stages",
    "lesson-feed-ripple",
);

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

/// A whole preset: every parameter of a run. The numeric fields' units, defaults and ranges
/// are their rows in [`table::ROWS`]; [`Params::default`] is the paper's 160 cm³ ideal case.
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    /// The preset's name (its `name` key): how summaries, tables and recordings label its runs.
    pub name: String,
    /// One line on what the preset models, as the preset listing shows it.
    pub description: String,
    /// A short lesson (markdown: what to look at, what to try, what happens and why), shown
    /// by the explorer beside the knobs; empty for most presets.
    pub lesson: String,
    /// Duration, sampling interval and solver tolerance of the run (`[run]`).
    pub run: Run,
    /// The gear pump: feed Q10, shaft speed ω1, control e, losses and inactive volume (`[pump]`).
    pub pump: Pump,
    /// The planetary motor: working volume V2, losses, efficiency ηm and inertia J (`[motor]`).
    pub motor: Motor,
    /// The resistance moment on the motor shaft, eq. (12) (`[load]`).
    pub load: Load,
    /// The ripple of the pump's feed, eq. (11) (`[feed_ripple]`).
    pub feed_ripple: FeedRipple,
    /// The safety valve: the direct spool, or the pilot-operated valve's two stages (`[valve]`).
    pub valve: Valve,
    /// The oil and its undissolved air, eq. (10) (`[fluid]`).
    pub fluid: Fluid,
    /// Line volume Vline, valve cavity V3, leakage unit kL, pressures p0, p0', p2 (`[circuit]`).
    pub circuit: Circuit,
}

// The sections' own `Default` is all zeros: it only gives `Params::default` a value to fill
// from the table. A preset's values always come from `Params::default` or a parsed file.

/// The settings of a run, `[run]`: how long, how often sampled, how tightly solved.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Run {
    /// Simulated duration [s].
    pub t_end_s: f64,
    /// Interval between trace samples [s].
    pub sample_interval_s: f64,
    /// The solver's relative tolerance.
    pub rel_tol: f64,
}

/// The gear pump, `[pump]`: its geometric feed and losses, eqs. (2)/(4).
#[derive(Clone, Debug, Default, PartialEq)]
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

/// The planetary motor, `[motor]`: flows, eqs. (2)/(4), torque, eq. (7), and the inertia it turns.
#[derive(Clone, Debug, Default, PartialEq)]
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

/// How the load acts on the motor shaft (`load.kind`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LoadKind {
    /// Opposes rotation and holds the shaft at rest while |M2| ≤ Mc (friction, cutting).
    #[default]
    Reactive,
    /// Acts in one direction whatever the shaft does (a hanging load on a winch).
    Active,
}

/// The resistance moment Mc(t) on the motor shaft, `[load]`, eq. (12).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Load {
    /// Reactive (holds the shaft at rest) or active (pushes whatever the shaft does), `load.kind`.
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

/// The ripple r(t) of the pump's feed, `[feed_ripple]`, eq. (11).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FeedRipple {
    /// Ripple depth k ∈ [0, 1]: 0 is a constant feed, 1 is eq. (11) in full.
    pub depth: f64,
    /// Ripple angular frequency Ωf [rad/s].
    pub omega_rad_s: f64,
    /// Shift τ between the two half-sinusoids [s].
    pub shift_s: f64,
}

/// Which safety valve protects the line (`valve.kind`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ValveKind {
    /// Direct-acting spring-loaded spool.
    #[default]
    Direct,
    /// Pilot-operated: the keys above describe its main stage; the `pilot_*` and `orifice_*`
    /// keys its pilot stage, chamber and balancing orifice.
    Pilot,
}

/// The safety valve, `[valve]`: the spool and its port, eq. (3); with `kind = "pilot"` also the
/// pilot stage.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Valve {
    /// Direct-acting or pilot-operated (`valve.kind`).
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

/// The working fluid, `[fluid]`: oil with undissolved air, its bulk modulus E(p1) from eq. (10).
#[derive(Clone, Debug, Default, PartialEq)]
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

/// The rest of the pressure node, `[circuit]`: the line volume Vline and valve cavity V3, the
/// leakage unit kL, and the pressures p0, p0', p2 around it.
#[derive(Clone, Debug, Default, PartialEq)]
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
        let mut p = Self {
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
        };
        for row in ROWS {
            row.set(&mut p, row.default);
        }
        p
    }
}

/// Other programs keep a preset (the explorer's stored settings) as its TOML text, and read it
/// back through the table like any preset file: checked, with today's defaults for keys it lacks.
impl serde::Serialize for Params {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(&self.to_toml())
    }
}

impl<'de> serde::Deserialize<'de> for Params {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = <String as serde::Deserialize>::deserialize(deserializer)?;
        PresetSource {
            label: "stored preset".to_owned(),
            text,
        }
        .resolve(&[])
        .map_err(serde::de::Error::custom)
    }
}

/// A key whose value is one of a few words, not a number.
struct Choice {
    key: &'static str,
    words: &'static [&'static str],
    help: &'static str,
}

const CHOICES: [Choice; 2] = [
    Choice {
        key: "load.kind",
        words: &["reactive", "active"],
        help: "reactive: a resistance that holds the shaft at rest while |M2| ≤ Mc; active: a hanging load that pulls whatever the shaft does",
    },
    Choice {
        key: "valve.kind",
        words: &["direct", "pilot"],
        help: "direct: one spring-loaded spool; pilot: a pilot poppet sets the pressure, a main spool passes the flow",
    },
];

/// The top-level keys that hold text.
const TEXT_KEYS: [&str; 3] = ["name", "description", "lesson"];

impl Params {
    /// The preset's sections, in the order [`Params::to_toml`] writes them.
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

    /// The keys of one section, as the schema names them (the kind first, where it has one).
    pub fn section_keys(section: &str) -> Option<Vec<&'static str>> {
        Self::SECTIONS.contains(&section).then(|| {
            let choices = CHOICES
                .iter()
                .filter(|c| c.key.split_once('.').is_some_and(|(s, _)| s == section))
                .map(|c| c.key);
            choices
                .chain(table::section_rows(section).map(|r| r.key))
                .filter_map(|k| k.split_once('.').map(|(_, f)| f))
                .collect()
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

    /// Every parameter as TOML, readable back by [`PresetSource::resolve`] unchanged; each
    /// numeric key carries its symbol, unit and the origin of its default as a comment.
    pub fn to_toml(&self) -> String {
        let mut out = String::new();
        for key in TEXT_KEYS {
            let text = self.text(key);
            if key != "lesson" || !text.is_empty() {
                let _ = writeln!(out, "{key} = {}", toml::Value::from(text));
            }
        }
        for section in Self::SECTIONS {
            let _ = writeln!(out, "\n[{section}]");
            for c in CHOICES.iter().filter(|c| c.key.starts_with(section)) {
                let field = c.key.split_once('.').map_or(c.key, |(_, f)| f);
                let _ = writeln!(out, "{field} = \"{}\"", self.choice(c.key));
            }
            for r in table::section_rows(section) {
                let assignment = format!("{} = {}", r.field(), toml::Value::from(r.value(self)));
                let unit = if r.unit.symbol.is_empty() {
                    String::new()
                } else {
                    format!(" [{}]", r.unit.symbol)
                };
                let default = if r.value(self).to_bits() == r.default.to_bits() {
                    String::new()
                } else {
                    format!("default {}, ", toml::Value::from(r.default))
                };
                let _ = writeln!(
                    out,
                    "{assignment:<36} # {}{unit}; {default}{}: {}",
                    r.symbol,
                    r.origin.word(),
                    r.source
                );
            }
        }
        out
    }

    fn text(&self, key: &str) -> &str {
        match key {
            "name" => &self.name,
            "description" => &self.description,
            _ => &self.lesson,
        }
    }

    fn choice(&self, key: &str) -> &'static str {
        match key {
            "load.kind" => match self.load.kind {
                LoadKind::Reactive => "reactive",
                LoadKind::Active => "active",
            },
            _ => match self.valve.kind {
                ValveKind::Direct => "direct",
                ValveKind::Pilot => "pilot",
            },
        }
    }

    fn set_choice(&mut self, key: &str, word: &str) {
        match (key, word) {
            ("load.kind", "active") => self.load.kind = LoadKind::Active,
            ("load.kind", _) => self.load.kind = LoadKind::Reactive,
            (_, "pilot") => self.valve.kind = ValveKind::Pilot,
            _ => self.valve.kind = ValveKind::Direct,
        }
    }

    /// Every numeric key, dotted (`valve.preload_mm`), in table order.
    pub fn numeric_keys() -> Vec<&'static str> {
        ROWS.iter().map(|r| r.key).collect()
    }

    /// Numeric value of a dotted key, for sweeps, tables and the GUI.
    pub fn value(&self, key: &str) -> Option<f64> {
        row(key).map(|r| r.value(self))
    }

    /// Reads a parsed TOML table over the defaults: every key must be known and of its type.
    /// `text` is the table's source, when it has one, so that an error can name its line.
    fn from_table(
        table: &toml::Table,
        label: &str,
        text: Option<&str>,
    ) -> Result<Self, ParamsError> {
        let mut p = Self::default();
        let refuse = |section: Option<&str>, key: &str, message: String| {
            let line = text.and_then(|t| line_of(t, section, key.rsplit('.').next()));
            ParamsError::Parse {
                source_name: label.to_owned(),
                key: Some(key.to_owned()),
                message: match line {
                    Some((n, source)) => format!("line {n} (`{source}`): {message}"),
                    None => message,
                },
            }
        };
        for (top, value) in table {
            if TEXT_KEYS.contains(&top.as_str()) {
                let toml::Value::String(s) = value else {
                    return Err(refuse(
                        None,
                        top,
                        format!("{top} must be a string, not {}", describe(value)),
                    ));
                };
                match top.as_str() {
                    "name" => p.name.clone_from(s),
                    "description" => p.description.clone_from(s),
                    _ => p.lesson.clone_from(s),
                }
                continue;
            }
            let Some(fields) = Self::section_keys(top) else {
                return Err(refuse(
                    None,
                    top,
                    format!(
                        "unknown key '{top}'; a preset has {} and the sections {}",
                        TEXT_KEYS.join(", "),
                        Self::SECTIONS.join(", ")
                    ),
                ));
            };
            let toml::Value::Table(section) = value else {
                return Err(refuse(
                    None,
                    top,
                    format!("'{top}' must be a table ([{top}]), not {}", describe(value)),
                ));
            };
            for (field, value) in section {
                let key = format!("{top}.{field}");
                if let Some(choice) = CHOICES.iter().find(|c| c.key == key) {
                    match value {
                        toml::Value::String(w) if choice.words.contains(&w.as_str()) => {
                            p.set_choice(choice.key, w);
                        }
                        _ => {
                            return Err(refuse(
                                Some(top),
                                &key,
                                format!(
                                    "{key} must be one of {} ({}), not {}",
                                    choice.words.join(", "),
                                    choice.help,
                                    describe(value)
                                ),
                            ));
                        }
                    }
                } else if let Some(r) = row(&key) {
                    let x = match value {
                        toml::Value::Float(x) => *x,
                        // An integer is a number too; presets write `torque_nm = 365`.
                        #[allow(clippy::cast_precision_loss)]
                        toml::Value::Integer(i) => *i as f64,
                        _ => {
                            return Err(refuse(
                                Some(top),
                                &key,
                                format!(
                                    "{key} must be a number{}, not {}",
                                    if r.unit.symbol.is_empty() {
                                        String::new()
                                    } else {
                                        format!(" [{}]", r.unit.symbol)
                                    },
                                    describe(value)
                                ),
                            ));
                        }
                    };
                    r.set(&mut p, x);
                } else {
                    return Err(refuse(
                        Some(top),
                        &key,
                        format!(
                            "unknown key '{field}' in [{top}]; its keys are {}",
                            fields.join(", ")
                        ),
                    ));
                }
            }
        }
        Ok(p)
    }

    /// Checks every value against its physical range and the combinations that cannot work.
    pub fn validate(&self, source_name: &str) -> Result<(), ParamsError> {
        for r in ROWS {
            let value = r.value(self);
            if !r.range.contains(value) {
                return Err(ParamsError::OutOfRange {
                    source_name: source_name.to_owned(),
                    key: r.key.to_owned(),
                    value,
                    unit: r.unit.symbol,
                    rule: format!("allowed {}{}", r.range.describe(), r.unit.suffix()),
                });
            }
        }
        let inconsistent = |key: &'static str, message: String| ParamsError::Inconsistent {
            source_name: source_name.to_owned(),
            key,
            message,
        };
        let v = &self.valve;
        if v.stroke_mm <= v.overlap_mm {
            return Err(inconsistent(
                "valve.stroke_mm",
                format!(
                    "valve.stroke_mm = {} mm is not longer than valve.overlap_mm = {} mm: the valve port could never open",
                    v.stroke_mm, v.overlap_mm
                ),
            ));
        }
        if v.kind == ValveKind::Pilot && v.flow_force_coeff != 0.0 {
            return Err(inconsistent(
                "valve.flow_force_coeff",
                format!(
                    "valve.flow_force_coeff = {} is for the direct valve; the pilot-operated valve's main stage is modelled without flow force (set it to 0)",
                    v.flow_force_coeff
                ),
            ));
        }
        if self.run.sample_interval_s > self.run.t_end_s {
            return Err(inconsistent(
                "run.sample_interval_s",
                format!(
                    "run.sample_interval_s = {} s is longer than run.t_end_s = {} s: the trace would hold no sample after t = 0",
                    self.run.sample_interval_s, self.run.t_end_s
                ),
            ));
        }
        Ok(())
    }

    /// The pressure the steady load needs: p2 + 2π·Mc0/(V2·ηm) [MPa].
    pub fn load_pressure_mpa(&self) -> f64 {
        let m = &self.motor;
        let v2_m3 = m.displacement_cm3 * 1e-6;
        self.circuit.outlet_mpa
            + std::f64::consts::TAU * self.load.torque_nm / (v2_m3 * m.mech_efficiency) * 1e-6
    }
}

/// A TOML value as an error message names it: `the string "abc"`, `a table`.
fn describe(value: &toml::Value) -> String {
    match value {
        toml::Value::String(s) => format!("the string {}", toml::Value::from(s.as_str())),
        toml::Value::Integer(i) => format!("the integer {i}"),
        toml::Value::Float(x) => format!("the number {x}"),
        toml::Value::Boolean(b) => format!("the boolean {b}"),
        toml::Value::Datetime(d) => format!("the date {d}"),
        toml::Value::Array(_) => "an array".to_owned(),
        toml::Value::Table(_) => "a table".to_owned(),
    }
}

/// The line (1-based) and text where `field` is set in `section` of a preset's text, found by
/// reading the text as a person would: the `[section]` header, then `field = …`.
fn line_of<'t>(
    text: &'t str,
    section: Option<&str>,
    field: Option<&str>,
) -> Option<(usize, &'t str)> {
    let field = field?;
    let mut current: Option<&str> = None;
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if let Some(header) = t.strip_prefix('[').and_then(|h| h.split(']').next()) {
            current = Some(header.trim());
            if section.is_none() && current == Some(field) {
                return Some((i + 1, t));
            }
            continue;
        }
        let sets_field = t
            .strip_prefix(field)
            .is_some_and(|rest| rest.trim_start().starts_with('='));
        if sets_field && current == section {
            return Some((i + 1, t));
        }
    }
    None
}

/// Why a preset or an override was refused. Each error names its source (the preset's name or
/// file), and, where it is about one key, the key: see [`ParamsError::key`].
#[derive(Clone, Debug, thiserror::Error)]
pub enum ParamsError {
    /// The text is not valid TOML, or a key in it is unknown or of the wrong type.
    #[error("{source_name}: {message}")]
    Parse {
        /// The preset's name or the file's path, as the message names it.
        source_name: String,
        /// The key the text got wrong, when it is about one.
        key: Option<String>,
        /// What is wrong, with the line it is on when known.
        message: String,
    },
    /// The preset file could not be read.
    #[error("{source_name}: cannot read the file: {reason}")]
    Read {
        /// The path as given.
        source_name: String,
        /// Why the operating system could not read it.
        reason: String,
    },
    /// The name is neither a shipped preset nor a file.
    #[error(
        "unknown preset '{name}'; the shipped presets are: {known}. A path to a .toml file also works"
    )]
    UnknownPreset {
        /// The name as given.
        name: String,
        /// The shipped presets' names, comma-separated.
        known: String,
    },
    /// An override is not `section.key=value` with a known key and a value.
    #[error("override '{text}': {reason}")]
    BadOverride {
        /// The override as given.
        text: String,
        /// The key named, when it could be read.
        key: Option<String>,
        /// What is wrong with it.
        reason: String,
    },
    /// A value lies outside its key's physical range.
    #[error(
        "{source_name}: {key} = {}{}{unit} is out of range: {rule}",
        table::bound_text(*.value),
        if .unit.is_empty() { "" } else { " " }
    )]
    OutOfRange {
        /// The preset's name or the file's path, as the message names it.
        source_name: String,
        /// The dotted key.
        key: String,
        /// The value given, in the key's unit.
        value: f64,
        /// The key's unit symbol (empty for a pure number).
        unit: &'static str,
        /// The allowed range, as the message states it.
        rule: String,
    },
    /// A circuit's element or node is refused.
    #[error("{source_name}: element '{id}': {message}")]
    Element {
        /// The preset's name or the file's path, as the message names it.
        source_name: String,
        /// The element's id (or the node's name).
        id: String,
        /// The key to change, when it is about one.
        key: Option<String>,
        /// What is wrong with it.
        message: String,
    },
    /// The preset is a circuit of elements, given where only the paper's drive is taken.
    #[error(
        "{source_name} is a circuit of elements, not the paper's drive: it has none of the drive's parameters"
    )]
    IsCircuit {
        /// The preset's name or the file's path, as the message names it.
        source_name: String,
    },
    /// Values, each within its range, that cannot work together (a stroke no longer than the
    /// overlap, …).
    #[error("{source_name}: {message}")]
    Inconsistent {
        /// The preset's name or the file's path, as the message names it.
        source_name: String,
        /// The key to change.
        key: &'static str,
        /// What is wrong, with the values involved.
        message: String,
    },
}

impl ParamsError {
    /// The dotted key the error is about, if it is about one.
    pub fn key(&self) -> Option<&str> {
        match self {
            Self::Parse { key, .. } | Self::BadOverride { key, .. } | Self::Element { key, .. } => {
                key.as_deref()
            }
            Self::OutOfRange { key, .. } => Some(key),
            Self::Inconsistent { key, .. } => Some(key),
            Self::Read { .. } | Self::UnknownPreset { .. } | Self::IsCircuit { .. } => None,
        }
    }

    /// The explorer group the error belongs in, if its key has one.
    pub fn group(&self) -> Option<Group> {
        let key = self.key()?;
        row(key)
            .map(|r| r.group)
            .or_else(|| match key.split('.').next() {
                Some("load") => Some(Group::Load),
                Some("valve") => Some(Group::Valve),
                _ => None,
            })
    }
}

/// A preset as text, with the name errors should show for it.
#[derive(Clone, Debug)]
pub struct PresetSource {
    /// The preset's name or the file's path, as errors name it.
    pub label: String,
    /// The preset's TOML text.
    pub text: String,
}

impl PresetSource {
    /// A shipped preset by name, or a file when `name_or_path` ends in `.toml` or names an
    /// existing file.
    pub fn find(name_or_path: &str) -> Result<Self, ParamsError> {
        if let Some((_, text)) = SHIPPED_PRESETS
            .iter()
            .chain(SHIPPED_CIRCUITS)
            .find(|(n, _)| *n == name_or_path)
        {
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
                .chain(SHIPPED_CIRCUITS)
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join(", "),
        })
    }

    /// Whether the preset is a circuit of elements (it has `[[element]]` tables) rather than the
    /// paper's drive.
    pub fn is_circuit(&self) -> bool {
        is_circuit(&self.text)
    }

    /// Parses the text, applies the `key=value` overrides in order, and validates. A circuit
    /// of elements is refused ([`ParamsError::IsCircuit`]): it has no drive's parameters.
    pub fn resolve(&self, overrides: &[(String, String)]) -> Result<Params, ParamsError> {
        if self.is_circuit() {
            return Err(ParamsError::IsCircuit {
                source_name: self.label.clone(),
            });
        }
        let mut table: toml::Table =
            self.text
                .parse()
                .map_err(|e: toml::de::Error| ParamsError::Parse {
                    source_name: self.label.clone(),
                    key: None,
                    message: one_line(&e, &self.text),
                })?;
        for (key, value) in overrides {
            apply_override(&mut table, key, value)?;
        }
        let (label, text) = if overrides.is_empty() {
            (self.label.clone(), Some(self.text.as_str()))
        } else {
            (format!("{} with overrides", self.label), None)
        };
        let params = Params::from_table(&table, &label, text)?;
        params.validate(&label)?;
        Ok(params)
    }
}

/// Whether a preset's text is a circuit of elements (it has `[[element]]` tables).
pub fn is_circuit(text: &str) -> bool {
    text.parse::<toml::Table>()
        .is_ok_and(|t| t.contains_key("element"))
}

/// A TOML syntax error as one line: where it is in the text (line and column) when known, and
/// what.
fn one_line(e: &toml::de::Error, text: &str) -> String {
    match e.span() {
        Some(span) if span.start <= text.len() => {
            let before = &text[..span.start];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            let source_line = text.lines().nth(line - 1).unwrap_or("").trim();
            format!(
                "line {line}, column {column} (`{source_line}`): {}",
                e.message()
            )
        }
        _ => e
            .to_string()
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.contains('|'))
            .collect::<Vec<_>>()
            .join(" "),
    }
}

/// Reads `section.key=value` into the table. The value is read as TOML (a number, a quoted or
/// bare string, a boolean); its type is checked when the table is read into [`Params`].
/// A `KEY=VALUE` text as the `(key, value)` pair [`PresetSource::resolve`] takes, both
/// trimmed; a text without `=`, or with an empty key or value, is refused.
pub fn parse_override(text: &str) -> Result<(String, String), ParamsError> {
    let bad = |key: Option<String>, reason: &str| ParamsError::BadOverride {
        text: text.to_owned(),
        key,
        reason: reason.to_owned(),
    };
    let Some((key, value)) = text.split_once('=') else {
        return Err(bad(
            None,
            "expected KEY=VALUE, e.g. fluid.air_content_pct=5",
        ));
    };
    let (key, value) = (key.trim(), value.trim());
    if key.is_empty() {
        return Err(bad(
            None,
            "expected KEY=VALUE, e.g. fluid.air_content_pct=5",
        ));
    }
    if value.is_empty() {
        return Err(bad(Some(key.to_owned()), "the value is empty"));
    }
    Ok((key.to_owned(), value.to_owned()))
}

/// [`parse_override`] of every text.
pub fn parse_overrides(texts: &[String]) -> Result<Vec<(String, String)>, ParamsError> {
    texts.iter().map(|t| parse_override(t)).collect()
}

fn apply_override(table: &mut toml::Table, key: &str, raw: &str) -> Result<(), ParamsError> {
    let key = key.trim();
    let text = format!("{key}={}", raw.trim());
    let named = (!key.is_empty()).then(|| key.to_owned());
    let bad = |reason: &str| ParamsError::BadOverride {
        text: text.clone(),
        key: named.clone(),
        reason: reason.to_owned(),
    };
    if key.is_empty() {
        return Err(bad("the key is empty"));
    }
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
        [top] if TEXT_KEYS.contains(top) => {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn resolve(text: &str, sets: &[&str]) -> Result<Params, ParamsError> {
        let src = PresetSource {
            label: "test.toml".into(),
            text: text.into(),
        };
        let texts: Vec<String> = sets.iter().map(|s| (*s).to_owned()).collect();
        src.resolve(&parse_overrides(&texts)?)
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
        assert!(e.to_string().contains("line 2"), "{e}");
        assert_eq!(e.key(), Some("valve.spring"));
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
        assert_eq!(e.group(), Some(Group::Fluid));
        let e = resolve("", &["valve.stroke_mm=5"]).expect_err("never opens");
        assert!(e.to_string().contains("could never open"), "{e}");
        assert_eq!(e.group(), Some(Group::Valve));
        let e = resolve("", &["valve.diameter_mm=abc"]).expect_err("wrong type");
        assert!(e.to_string().contains("diameter_mm"), "{e}");
        let e = resolve("[valve]\ndiameter_mm = \"abc\"\n", &[]).expect_err("wrong type");
        assert!(
            e.to_string().contains("line 2") && e.to_string().contains("[mm]"),
            "{e}"
        );
        let e = resolve("[load]\nkind = \"sideways\"\n", &[]).expect_err("no such kind");
        assert!(e.to_string().contains("reactive, active"), "{e}");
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
