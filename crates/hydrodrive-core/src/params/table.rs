//! The one table of parameters: a row per numeric preset key, declared once.
//!
//! A row holds everything the program says or checks about a key: its unit (and so its SI
//! conversion), its default (the paper's 160 cm³ ideal case), its physical range, the paper's
//! symbol, a label and a hover text, the explorer group it belongs to, its knob and sweep
//! ranges, and where its value comes from. Parsing, defaults, validation and its messages,
//! `presets show`, `--set`, the explorer's knobs, the sweep keys and the recordings' metadata
//! are all derived from these rows.
//!
//! Adding a parameter: a field in its section struct (`params/mod.rs`), a row here, and its use
//! in the model (`model::Drive::from_params`). The table test (`tests/params`) then checks that
//! the row parses, round-trips, has a control or says it has none, and that its default is in
//! range.

use super::Params;
use super::units::{self, Unit};

/// A closed or open bound pair: the values a key may take.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Lower bound, in the key's unit.
    pub min: f64,
    /// Whether `min` itself is excluded.
    pub min_open: bool,
    /// Upper bound, in the key's unit.
    pub max: f64,
    /// Whether `max` itself is excluded.
    pub max_open: bool,
}

impl Range {
    /// `[min, max]`.
    pub const fn closed(min: f64, max: f64) -> Self {
        Self {
            min,
            min_open: false,
            max,
            max_open: false,
        }
    }

    /// `(0, max]`: a quantity that must be positive.
    pub const fn positive(max: f64) -> Self {
        Self {
            min: 0.0,
            min_open: true,
            max,
            max_open: false,
        }
    }

    /// `(min, max]`.
    pub const fn above(min: f64, max: f64) -> Self {
        Self {
            min,
            min_open: true,
            max,
            max_open: false,
        }
    }

    /// `[min, max)`.
    pub const fn below(min: f64, max: f64) -> Self {
        Self {
            min,
            min_open: false,
            max,
            max_open: true,
        }
    }

    /// Whether `x` is finite and inside.
    pub fn contains(&self, x: f64) -> bool {
        let above_min = if self.min_open {
            x > self.min
        } else {
            x >= self.min
        };
        let below_max = if self.max_open {
            x < self.max
        } else {
            x <= self.max
        };
        x.is_finite() && above_min && below_max
    }

    /// "[1e-12, 0.01]" or "(0, 3600]", as an error message shows it.
    pub fn describe(&self) -> String {
        format!(
            "{}{}, {}{}",
            if self.min_open { "(" } else { "[" },
            bound_text(self.min),
            bound_text(self.max),
            if self.max_open { ")" } else { "]" }
        )
    }
}

/// A value or range bound as a user reads it: 0.01, 3600, and 1e-12 rather than
/// 0.000000000001.
pub fn bound_text(x: f64) -> String {
    if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e7) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// How a knob's slider maps its travel to the value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    /// Equal travel, equal change of value.
    Linear,
    /// Equal travel, equal ratio of values.
    Log,
}

/// The explorer's slider for a key: its range (inside the physical range) and scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Knob {
    /// The slider's lowest value, in the key's unit.
    pub min: f64,
    /// The slider's highest value, in the key's unit.
    pub max: f64,
    /// How the slider's travel maps to the value.
    pub scale: Scale,
}

/// How the explorer lets a user set a key.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Control {
    /// A slider in the key's group.
    Slider(Knob),
    /// A control made by hand for it (the motor size: a choice of the seven PRG-22 sizes).
    Custom,
    /// None: the key is set in a preset file or with `--set` only.
    PresetOnly,
}

const fn linear(min: f64, max: f64) -> Control {
    Control::Slider(Knob {
        min,
        max,
        scale: Scale::Linear,
    })
}

/// Where a key is shown in the explorer: the knob group that holds its knob, or whose panel
/// shows a refusal that names it. `Run` and `Circuit` have no knob group; their refusals show
/// in the status line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Group {
    /// The run's settings: no knob group.
    Run,
    /// The pump's feed and its ripple ("Feed & ripple").
    Feed,
    /// The resistance moment on the motor shaft.
    Load,
    /// The safety valve, both kinds ("Safety valve").
    Valve,
    /// The oil and its undissolved air.
    Fluid,
    /// The motor and the inertia it turns.
    Motor,
    /// The node's volumes, the leakage unit and the pressures around the node: no knob group.
    Circuit,
}

impl Group {
    /// The group's heading in the explorer.
    pub fn title(self) -> &'static str {
        match self {
            Self::Run => "Run",
            Self::Feed => "Feed & ripple",
            Self::Load => "Load",
            Self::Valve => "Safety valve",
            Self::Fluid => "Fluid",
            Self::Motor => "Motor",
            Self::Circuit => "Circuit",
        }
    }
}

/// Where a default value comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Origin {
    /// Given by the paper (section 5, or its equations).
    Paper,
    /// Not given by the paper; chosen so the model meets the paper's figures.
    Calibrated,
    /// Not part of the paper's model: our extension (the pilot-operated valve, flow force).
    Extension,
    /// A setting of the run, not of the drive (duration, sampling, tolerance).
    Setting,
    /// A default of an element kind of the library: a typical value, said in the kind's file.
    Library,
}

impl Origin {
    /// The origin in one word, as preset comments and recordings' metadata write it: `paper`,
    /// `calibrated`, `extension`, `setting` or `library`.
    pub fn word(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Calibrated => "calibrated",
            Self::Extension => "extension",
            Self::Setting => "setting",
            Self::Library => "library",
        }
    }
}

/// One numeric parameter: a key of the paper's drive (in [`ROWS`]) or a parameter of an element
/// kind of the library (in its `Kind::rows`, declared next to its equations). The two are
/// described alike, so every tool that reads a row (the knobs, sweeps, sensitivity, fits, the
/// presets' comments, the recordings' tables) reads both.
#[derive(Clone, Copy, Debug)]
pub struct Row {
    /// The dotted TOML key, `section.field`; of an element kind's row, the field alone
    /// (`length_m`), the key being `<id>.<field>`.
    pub key: &'static str,
    /// The engineering unit the key is written in, and so its conversion to SI.
    pub unit: Unit,
    /// The default: the value of the paper's 160 cm³ ideal case.
    pub default: f64,
    /// The physical range: anything outside is refused.
    pub range: Range,
    /// The paper's symbol (or ours, for keys the paper does not have).
    pub symbol: &'static str,
    /// A word or two after the symbol on a knob ("feed", "preload").
    pub label: &'static str,
    /// What it is, in words, for sweep axes and tables ("valve preload").
    pub name: &'static str,
    /// What it does physically: the knob's hover text.
    pub help: &'static str,
    /// The explorer group that holds its knob or shows its refusals.
    pub group: Group,
    /// How the explorer sets it: a slider, a hand-made control, or not at all.
    pub control: Control,
    /// The range a sweep over this key starts from; `None` if the explorer does not offer it.
    pub sweep: Option<(f64, f64)>,
    /// Where the default comes from: the paper, a calibration, our extension, or a setting.
    pub origin: Origin,
    /// Where the default comes from, in a few words ("section 5", "sets the valve lag").
    pub source: &'static str,
    /// Only whole numbers are taken (a line's segments): no derivative is taken to it.
    pub whole: bool,
    /// Where the paper's drive keeps the value; `None` for an element kind's row, whose values
    /// each element of a circuit keeps.
    place: Option<Place>,
}

/// Where [`Params`] keeps a key's value.
#[derive(Clone, Copy, Debug)]
struct Place {
    get: fn(&Params) -> f64,
    get_mut: fn(&mut Params) -> &mut f64,
}

impl Row {
    /// An element kind's row, without knob or sweep: its field (`length_m`), unit, default,
    /// physical range, symbol, the word or two after the symbol on a knob (also its name on an
    /// axis), and what it does physically.
    pub const fn element(
        field: &'static str,
        unit: Unit,
        default: f64,
        range: Range,
        symbol: &'static str,
        label: &'static str,
        help: &'static str,
    ) -> Self {
        Self {
            key: field,
            unit,
            default,
            range,
            symbol,
            label,
            name: label,
            help,
            group: Group::Circuit,
            control: Control::PresetOnly,
            sweep: None,
            origin: Origin::Library,
            source: "",
            whole: false,
            place: None,
        }
    }

    /// Taking whole numbers only: a sensitivity table leaves it out, since a step of a
    /// thousandth of its value is refused.
    pub const fn whole_only(mut self) -> Self {
        self.whole = true;
        self
    }

    /// With a linear slider over `[min, max]`, which is also its sweep range.
    pub const fn with_knob(mut self, min: f64, max: f64) -> Self {
        self.control = linear(min, max);
        self.sweep = Some((min, max));
        self
    }

    /// The section part of the key (`valve`); an element kind's row has none (`""`).
    pub fn section(&self) -> &'static str {
        self.key.split_once('.').map_or("", |(s, _)| s)
    }

    /// The field part of the key (`preload_mm`).
    pub fn field(&self) -> &'static str {
        self.key.split_once('.').map_or(self.key, |(_, f)| f)
    }

    /// The key's value in `p`, in its engineering unit; NaN for an element kind's row (`p` is
    /// the paper's drive, which has none).
    pub fn value(&self, p: &Params) -> f64 {
        self.place.map_or(f64::NAN, |at| (at.get)(p))
    }

    /// The key's value in `p`, in SI (NaN for an element kind's row).
    pub fn si(&self, p: &Params) -> f64 {
        self.unit.to_si(self.value(p))
    }

    /// Sets the key's value in `p`, in its engineering unit (an element kind's row has no
    /// place in `p`, and sets nothing).
    pub fn set(&self, p: &mut Params, value: f64) {
        if let Some(at) = self.place {
            *(at.get_mut)(p) = value;
        }
    }

    /// The slider, if the explorer has one for this key.
    pub fn knob(&self) -> Option<Knob> {
        match self.control {
            Control::Slider(k) => Some(k),
            Control::Custom | Control::PresetOnly => None,
        }
    }

    /// "x0 preload": the symbol and label, as a knob shows them.
    pub fn knob_label(&self) -> String {
        if self.label.is_empty() {
            self.symbol.to_owned()
        } else {
            format!("{} {}", self.symbol, self.label)
        }
    }

    /// "valve preload x0 [mm]": the name, symbol and unit, as an axis shows them.
    pub fn axis_label(&self) -> String {
        if self.unit.symbol.is_empty() {
            format!("{} {}", self.name, self.symbol)
        } else {
            format!("{} {} [{}]", self.name, self.symbol, self.unit.symbol)
        }
    }
}

/// The row of a dotted key, if it is a numeric key.
pub fn row(key: &str) -> Option<&'static Row> {
    ROWS.iter().find(|r| r.key == key)
}

/// The rows of one section, in table order.
pub fn section_rows(section: &str) -> impl Iterator<Item = &'static Row> + '_ {
    ROWS.iter().filter(move |r| r.section() == section)
}

/// The rows shown in one explorer group, in table order.
pub fn group_rows(group: Group) -> impl Iterator<Item = &'static Row> {
    ROWS.iter().filter(move |r| r.group == group)
}

/// The keys a sweep offers, in table order.
pub fn sweep_rows() -> impl Iterator<Item = &'static Row> {
    ROWS.iter().filter(|r| r.sweep.is_some())
}

/// A row with only its key and accessors given; the table fills in the rest.
macro_rules! row {
    ($section:ident . $field:ident { $($name:ident : $value:expr),* $(,)? }) => {
        Row {
            key: concat!(stringify!($section), ".", stringify!($field)),
            place: Some(Place {
                get: |p| p.$section.$field,
                get_mut: |p| &mut p.$section.$field,
            }),
            $($name: $value,)*
            ..BLANK
        }
    };
}

const BLANK: Row = Row {
    key: "",
    unit: units::NUMBER,
    default: 0.0,
    range: Range::closed(0.0, 0.0),
    symbol: "",
    label: "",
    name: "",
    help: "",
    group: Group::Run,
    control: Control::PresetOnly,
    sweep: None,
    origin: Origin::Paper,
    source: "",
    whole: false,
    place: None,
};

use Group::{Circuit, Feed, Fluid, Load, Motor, Run, Valve};
use Origin::{Calibrated, Extension, Paper, Setting};

/// Every numeric key, section by section; within a group, in the order of its knobs.
// A row that sets every field leaves `..BLANK` with nothing to fill: that is fine.
#[allow(clippy::needless_update)]
pub static ROWS: &[Row] = &[
    // [run]
    row!(run.t_end_s {
        unit: units::SECOND, default: 1.5, range: Range::positive(3600.0),
        symbol: "t_end", name: "duration", group: Run, origin: Setting,
        help: "Simulated duration of a run.",
        source: "the paper's figures span 1.5 s",
    }),
    row!(run.sample_interval_s {
        unit: units::SECOND, default: 5e-4, range: Range::closed(1e-6, 1.0),
        symbol: "Δt", name: "sample interval", group: Run, origin: Setting,
        help: "Interval between the trace's samples (the solver's steps are its own).",
        source: "3001 samples over 1.5 s",
    }),
    row!(run.rel_tol {
        unit: units::NUMBER, default: 1e-5, range: Range::closed(1e-12, 1e-2),
        symbol: "rtol", name: "relative tolerance", group: Run, origin: Setting,
        help: "The integrator's relative error tolerance per step.",
        source: "p1 within 6e-5 MPa RMS of a 1e-10 reference",
    }),
    // [pump]
    row!(pump.feed_lpm {
        unit: units::LITRE_PER_MIN, default: 100.0, range: Range::positive(10_000.0),
        symbol: "Q10", label: "feed", name: "feed", group: Feed, origin: Paper,
        control: linear(10.0, 300.0), sweep: Some((50.0, 150.0)),
        help: "Geometric pump feed at full control (e = 1): how much oil the pump pushes per minute. More feed fills the line faster: a higher, earlier start-up peak and a faster motor.",
        source: "section 5",
    }),
    row!(pump.shaft_speed_rad_s {
        unit: units::RAD_PER_S, default: 125.0, range: Range::positive(2_000.0),
        symbol: "ω1", name: "pump shaft speed", group: Feed, origin: Paper,
        help: "Pump shaft speed; with Q10 it sets the pump's displacement V1 = 2π·Q10/ω1.",
        source: "section 5",
    }),
    row!(pump.control {
        unit: units::NUMBER, default: 1.0, range: Range::closed(0.0, 1.0),
        symbol: "e", name: "pump control", group: Feed, origin: Paper,
        help: "Control parameter: the fraction of full displacement the pump runs at.",
        source: "section 5",
    }),
    row!(pump.c1_cm3 {
        unit: units::CM3, default: 8.5, range: Range::closed(0.0, 1e4),
        symbol: "C1", name: "pump compression coefficient", group: Feed, origin: Paper,
        help: "Pump compression/deformation coefficient: the flow Q14 = C1·ω1/E·(p1 − p2) lost to compressing the oil in the pump's chambers.",
        source: "section 5",
    }),
    row!(pump.c11 {
        unit: units::NUMBER, default: 1.5, range: Range::closed(0.0, 1e4),
        symbol: "C11", name: "pump leakage coefficient", group: Feed, origin: Paper,
        help: "Pump leakage to the drain, Q11 = C11·kL·(p1 − p0').",
        source: "section 5 (times circuit.leak_unit_lpm_per_mpa)",
    }),
    row!(pump.c12 {
        unit: units::NUMBER, default: 3.5, range: Range::closed(0.0, 1e4),
        symbol: "C12", name: "pump flow-over coefficient", group: Feed, origin: Paper,
        help: "Pump flow-over to the suction side, Q12 = C12·kL·(p1 − p0).",
        source: "section 5 (times circuit.leak_unit_lpm_per_mpa)",
    }),
    row!(pump.inactive_volume_cm3 {
        unit: units::CM3, default: 20.0, range: Range::closed(0.0, 1e6),
        symbol: "V10", name: "pump inactive volume", group: Feed, origin: Calibrated,
        help: "The pump's pressure cavity: half of (V1 + V10) is compressed at p1.",
        source: "the pump's pressure cavity (not in the paper)",
    }),
    // [motor]
    row!(motor.displacement_cm3 {
        unit: units::CM3_PER_REV, default: 160.0, range: Range::positive(1e5),
        symbol: "V2", label: "size", name: "motor size", group: Motor, origin: Paper,
        control: Control::Custom, sweep: Some((160.0, 630.0)),
        help: "PRG-22 planetary motor size (working volume per revolution). The explorer picks it from the seven sizes, which also sets V20 = 0.3·V2 and the resistance moment section 5 lists for it.",
        source: "section 5",
    }),
    row!(motor.inactive_volume_cm3 {
        unit: units::CM3, default: 48.0, range: Range::closed(0.0, 1e6),
        symbol: "V20", name: "motor inactive volume", group: Motor, origin: Calibrated,
        help: "The motor's inactive volume: half of (V2 + V20) is compressed at p1.",
        source: "V20 = 0.3·V2, shared by every motor size",
    }),
    row!(motor.c2_cm3 {
        unit: units::CM3, default: 1.0, range: Range::closed(0.0, 1e4),
        symbol: "C2", name: "motor compression coefficient", group: Motor, origin: Paper,
        help: "Motor compression/deformation coefficient: Q24 = C2·ω2/E·(p1 − p2).",
        source: "section 5",
    }),
    row!(motor.c21 {
        unit: units::NUMBER, default: 1.5, range: Range::closed(0.0, 1e4),
        symbol: "C21", name: "motor leakage coefficient", group: Motor, origin: Paper,
        help: "Motor leakage to its case (drain), Q21 = C21·kL·(p1 − p0').",
        source: "section 5 (times circuit.leak_unit_lpm_per_mpa)",
    }),
    row!(motor.c22 {
        unit: units::NUMBER, default: 12.99, range: Range::closed(0.0, 1e4),
        symbol: "C22", name: "motor flow-over coefficient", group: Motor, origin: Paper,
        help: "Motor cross-port flow-over, Q22 = C22·kL·(p1 − p2).",
        source: "section 5 (times circuit.leak_unit_lpm_per_mpa)",
    }),
    row!(motor.inertia_kg_m2 {
        unit: units::KG_M2, default: 3.6, range: Range::positive(1e6),
        symbol: "J", label: "inertia", name: "inertia", group: Motor, origin: Paper,
        control: linear(0.1, 20.0),
        help: "Moment of inertia of everything the motor turns. More inertia: a longer run-up with the valve open.",
        source: "section 5",
    }),
    row!(motor.mech_efficiency {
        unit: units::NUMBER, default: 0.9, range: Range::above(0.0, 1.0),
        symbol: "ηm", label: "efficiency", name: "mechanical efficiency", group: Motor, origin: Paper,
        control: linear(0.5, 1.0),
        help: "Mechanical efficiency: the share of p1·V2/2π that reaches the shaft as torque.",
        source: "section 5",
    }),
    // [load]
    row!(load.torque_nm {
        unit: units::NM, default: 365.0, range: Range::closed(0.0, 1e6),
        symbol: "Mc0", label: "load", name: "load", group: Load, origin: Paper,
        control: linear(0.0, 3000.0), sweep: Some((100.0, 1500.0)),
        help: "Steady resistance moment on the motor shaft. The pressure in steady running is what the motor needs to carry it: p1 = 2π·Mc/(V2·ηm).",
        source: "the Mc of the paper's simulations of the 160 cm³ motor",
    }),
    row!(load.rise_time_s {
        unit: units::SECOND, default: 0.0, range: Range::closed(0.0, 100.0),
        symbol: "T", label: "rise", name: "load rise time", group: Load, origin: Paper,
        control: linear(0.0, 0.5),
        help: "Time constant of the load's exponential rise, eq. (12); 0 is a step load.",
        source: "ideal conditions: a step load",
    }),
    row!(load.ripple_nm {
        unit: units::NM, default: 0.0, range: Range::closed(0.0, 1e6),
        symbol: "Mω", label: "ripple", name: "load ripple", group: Load, origin: Calibrated,
        control: linear(0.0, 1000.0),
        help: "Amplitude of the load's sinusoidal ripple, eq. (12).",
        source: "ideal conditions: no load ripple",
    }),
    row!(load.ripple_hz {
        unit: units::HERTZ, default: 2.0, range: Range::closed(0.0, 1e4),
        symbol: "ΩL/2π", name: "load ripple frequency", group: Load, origin: Calibrated,
        control: linear(0.0, 50.0),
        help: "Frequency of the load ripple.",
        source: "ΩL = 2π·2 Hz; only active with ripple_nm > 0",
    }),
    // [feed_ripple]
    row!(feed_ripple.depth {
        unit: units::NUMBER, default: 0.0, range: Range::closed(0.0, 1.0),
        symbol: "k", label: "ripple depth", name: "ripple depth", group: Feed, origin: Calibrated,
        control: linear(0.0, 1.0), sweep: Some((0.0, 1.0)),
        help: "How uneven the pump feed is: 0 is a constant feed (the paper's ideal conditions), 1 is eq. (11) in full, two rectified half-sines. The ripple shakes the pressure in steady running.",
        source: "ideal conditions: constant feed (k = 0)",
    }),
    row!(feed_ripple.omega_rad_s {
        unit: units::RAD_PER_S, default: 125.0, range: Range::positive(1e5),
        symbol: "Ωf", label: "ripple", name: "feed ripple frequency", group: Feed, origin: Calibrated,
        control: linear(10.0, 1000.0),
        help: "Angular frequency of the feed ripple's half-sines (the pump shaft speed in the paper's operating case).",
        source: "Ωf = ω1; only active with depth > 0",
    }),
    row!(feed_ripple.shift_s {
        unit: units::SECOND, default: 0.05, range: Range::closed(0.0, 10.0),
        symbol: "τ", label: "shift", name: "feed ripple shift", group: Feed, origin: Paper,
        control: linear(0.0, 0.1),
        help: "Time shift between the two half-sines of eq. (11).",
        source: "eq. (11)",
    }),
    // [valve]: the direct valve, or the main stage of the pilot-operated one
    row!(valve.spring_rate_n_per_mm {
        unit: units::N_PER_MM, default: 196.133, range: Range::positive(1e6),
        symbol: "Cs", label: "spring", name: "valve spring rate", group: Valve, origin: Paper,
        control: linear(5.0, 1000.0),
        help: "Spring rate. A stiffer spring raises the cracking pressure and the pressure the valve holds while it relieves.",
        source: "Cs = 200 kgf/cm, section 5",
    }),
    row!(valve.preload_mm {
        unit: units::MM, default: 1.25, range: Range::closed(0.0, 1e3),
        symbol: "x0", label: "preload", name: "valve preload", group: Valve, origin: Paper,
        control: linear(0.0, 20.0), sweep: Some((0.5, 3.0)),
        help: "Spring compression at rest. The spool lifts off its seat when S·p1 exceeds Cs·x0.",
        source: "x0 = 0.125 cm, section 5",
    }),
    row!(valve.overlap_mm {
        unit: units::MM, default: 5.3, range: Range::closed(0.0, 1e3),
        symbol: "xz", label: "overlap", name: "valve overlap", group: Valve, origin: Paper,
        control: linear(0.0, 10.0),
        help: "Positive overlap: how far the spool travels before the port opens. It is the valve's lag: the pressure overshoots while the spool covers it.",
        source: "xz = 0.53 cm, section 5",
    }),
    row!(valve.stroke_mm {
        unit: units::MM, default: 12.0, range: Range::positive(1e3),
        symbol: "xmax", label: "stroke", name: "valve stroke", group: Valve, origin: Calibrated,
        control: linear(1.0, 30.0),
        help: "Stroke stop. It must be longer than the overlap, or the port could never open.",
        source: "the stroke stop",
    }),
    row!(valve.diameter_mm {
        unit: units::MM, default: 8.0, range: Range::positive(1e3),
        symbol: "d", label: "diameter", name: "valve diameter", group: Valve, origin: Calibrated,
        control: linear(2.0, 30.0),
        help: "Spool diameter: the area π·d²/4 the pressure pushes on, and the port's width.",
        source: "with Cs, x0, xz it puts the cracking pressure at 25.6 MPa",
    }),
    row!(valve.mass_kg {
        unit: units::KG, default: 0.05, range: Range::positive(1e3),
        symbol: "m", label: "mass", name: "valve mass", group: Valve, origin: Calibrated,
        control: linear(0.005, 1.0),
        help: "Moving mass of the spool and its spring. Heavier spools react later.",
        source: "the spool and half the spring",
    }),
    row!(valve.damping_n_s_per_m {
        unit: units::N_S_PER_M, default: 2500.0, range: Range::closed(0.0, 1e8),
        symbol: "b", label: "damping", name: "valve damping", group: Valve, origin: Calibrated,
        control: linear(0.0, 20_000.0), sweep: Some((500.0, 10_000.0)),
        help: "Viscous damping of the spool. With the spring it sets the valve's time constant b/Cs and so how far the start-up pressure overshoots.",
        source: "sets the valve lag behind the start-up peak",
    }),
    row!(valve.discharge_coeff {
        unit: units::NUMBER, default: 0.65, range: Range::above(0.0, 1.0),
        symbol: "μ", name: "valve discharge coefficient", group: Valve, origin: Calibrated,
        help: "Discharge coefficient of the valve's port, eq. (3).",
        source: "a sharp-edged port",
    }),
    row!(valve.flow_force_coeff {
        unit: units::NUMBER, default: 0.0, range: Range::closed(0.0, 1.0),
        symbol: "cos θ", name: "valve flow-force coefficient", group: Valve, origin: Extension,
        help: "Steady flow-force coefficient (the cosine of the jet angle; 0 is no flow force). Direct valve only.",
        source: "the paper has no flow force",
    }),
    row!(valve.pilot_spring_rate_n_per_mm {
        unit: units::N_PER_MM, default: 50.0, range: Range::positive(1e6),
        symbol: "kp", label: "pilot spring", name: "pilot spring rate", group: Valve, origin: Extension,
        control: linear(5.0, 500.0),
        help: "The pilot poppet's spring: with its preload it sets the pressure, kp·x0p/Ap.",
        source: "the pilot valve of paper-160-pilot",
    }),
    row!(valve.pilot_preload_mm {
        unit: units::MM, default: 2.36264, range: Range::closed(0.0, 1e3),
        symbol: "x0p", label: "pilot preload", name: "pilot preload", group: Valve, origin: Extension,
        control: linear(0.0, 10.0),
        help: "The pilot spring's compression at rest: the knob that sets the valve's pressure.",
        source: "kp·x0p/Ap sets the pressure",
    }),
    row!(valve.pilot_seat_diameter_mm {
        unit: units::MM, default: 2.5, range: Range::positive(1e3),
        symbol: "dp", label: "pilot seat", name: "pilot seat diameter", group: Valve, origin: Extension,
        control: linear(0.5, 10.0),
        help: "The pilot poppet's seat diameter: a small area, so a small spring holds a high pressure.",
        source: "Ap = π·dp²/4",
    }),
    row!(valve.pilot_stroke_mm {
        unit: units::MM, default: 1.0, range: Range::positive(1e3),
        symbol: "xmaxp", name: "pilot stroke", group: Valve, origin: Extension,
        help: "The pilot poppet's stroke limit.",
        source: "the pilot valve of paper-160-pilot",
    }),
    row!(valve.pilot_mass_kg {
        unit: units::KG, default: 0.005, range: Range::positive(1e3),
        symbol: "mp", name: "pilot mass", group: Valve, origin: Extension,
        help: "The pilot poppet's moving mass.",
        source: "the pilot valve of paper-160-pilot",
    }),
    row!(valve.pilot_damping_n_s_per_m {
        unit: units::N_S_PER_M, default: 40.0, range: Range::closed(0.0, 1e8),
        symbol: "bp", label: "pilot damping", name: "pilot damping", group: Valve, origin: Extension,
        control: linear(0.0, 1000.0),
        help: "Viscous damping of the pilot poppet.",
        source: "the pilot valve of paper-160-pilot",
    }),
    row!(valve.orifice_diameter_mm {
        unit: units::MM, default: 0.8, range: Range::positive(1e3),
        symbol: "do", label: "orifice", name: "balancing orifice diameter", group: Valve, origin: Extension,
        control: linear(0.1, 3.0),
        help: "The balancing orifice from the inlet into the chamber behind the main spool. The pilot flow through it makes the pressure difference that opens the main stage.",
        source: "from p1 into the chamber",
    }),
    row!(valve.pilot_chamber_cm3 {
        unit: units::CM3, default: 2.0, range: Range::positive(1e6),
        symbol: "Vc", label: "chamber", name: "pilot chamber volume", group: Valve, origin: Extension,
        control: linear(0.1, 50.0),
        help: "Volume of the chamber between the stages: its compressibility delays the main spool.",
        source: "between the stages",
    }),
    row!(valve.orifice_discharge_coeff {
        unit: units::NUMBER, default: 0.7, range: Range::above(0.0, 1.0),
        symbol: "μo", name: "orifice discharge coefficient", group: Valve, origin: Extension,
        help: "Discharge coefficient of the balancing orifice.",
        source: "a short orifice",
    }),
    // [fluid]
    row!(fluid.air_content_pct {
        unit: units::PERCENT, default: 0.925, range: Range::below(0.0, 100.0),
        symbol: "m0", label: "air", name: "air content", group: Fluid, origin: Paper,
        control: linear(0.0, 20.0), sweep: Some((0.0, 20.0)),
        help: "Undissolved air by volume at atmospheric pressure. Air makes the oil soft at low pressure: the pressure builds more slowly, the start-up peak drops, the drive gets springier.",
        source: "m0 = 0.925, read as % by volume (docs/model.md)",
    }),
    row!(fluid.polytropic_index {
        unit: units::NUMBER, default: 1.2, range: Range::closed(1.0, 1.4),
        symbol: "K", label: "polytropic", name: "polytropic index", group: Fluid, origin: Paper,
        control: linear(1.0, 1.4),
        help: "Polytropic index of the air: 1 isothermal, 1.4 adiabatic.",
        source: "section 5",
    }),
    row!(fluid.modulus_mpa {
        unit: units::MPA, default: 1740.0, range: Range::closed(100.0, 1e5),
        symbol: "B", label: "oil modulus", name: "oil modulus", group: Fluid, origin: Paper,
        control: linear(500.0, 3000.0),
        help: "Bulk modulus of the air-free oil at zero gauge pressure (it grows by A·p1).",
        source: "section 5",
    }),
    row!(fluid.modulus_slope {
        unit: units::NUMBER, default: 12.62, range: Range::closed(0.0, 100.0),
        symbol: "A", name: "oil modulus slope", group: Fluid, origin: Paper,
        help: "How fast the oil's modulus grows with pressure: Eo = A·p1 + B.",
        source: "section 5",
    }),
    row!(fluid.density_kg_m3 {
        unit: units::KG_PER_M3, default: 870.0, range: Range::closed(100.0, 5000.0),
        symbol: "ρ", name: "oil density", group: Fluid, origin: Calibrated,
        help: "Density of the oil: it sets the flow through the valve's port, eq. (3).",
        source: "a mineral hydraulic oil",
    }),
    // [circuit]
    row!(circuit.line_volume_cm3 {
        unit: units::CM3, default: 100.0, range: Range::closed(0.0, 1e6),
        symbol: "Vline", name: "line volume", group: Circuit, origin: Calibrated,
        help: "Volume of the pressure line between pump, motor and valve.",
        source: "the pressure line",
    }),
    row!(circuit.valve_cavity_cm3 {
        unit: units::CM3, default: 10.0, range: Range::closed(0.0, 1e6),
        symbol: "V3", name: "valve cavity", group: Circuit, origin: Calibrated,
        help: "The valve's inlet cavity, compressed at p1.",
        source: "the valve's inlet cavity",
    }),
    row!(circuit.leak_unit_lpm_per_mpa {
        unit: units::LPM_PER_MPA, default: 0.025, range: Range::closed(0.0, 1e3),
        symbol: "kL", name: "leakage unit", group: Circuit, origin: Calibrated,
        help: "The unit the paper's unitless leakage coefficients C11, C12, C21, C22 are multiplied by.",
        source: "puts the steady state where the paper has it",
    }),
    row!(circuit.suction_mpa {
        unit: units::MPA, default: 0.0, range: Range::closed(-0.09, 10.0),
        symbol: "p0", name: "suction pressure", group: Circuit, origin: Paper,
        help: "Gauge pressure on the pump's suction side.",
        source: "p0 = 0, section 4",
    }),
    row!(circuit.drain_mpa {
        unit: units::MPA, default: 0.0, range: Range::closed(-0.09, 10.0),
        symbol: "p0'", name: "drain pressure", group: Circuit, origin: Paper,
        help: "Gauge pressure of the pump's drain.",
        source: "p0' = 0, section 4",
    }),
    row!(circuit.outlet_mpa {
        unit: units::MPA, default: 0.0, range: Range::closed(-0.09, 50.0),
        symbol: "p2", name: "outlet pressure", group: Circuit, origin: Paper,
        help: "Gauge pressure at the motor's and the valve's outlet.",
        source: "p2 = 0, section 5",
    }),
];
