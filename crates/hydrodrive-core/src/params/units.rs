//! The engineering units a preset is written in, each with its conversion to SI. A parameter's
//! row names its unit; [`crate::model::Drive::from_params`] converts through the same unit, so a
//! conversion is written once.

use std::f64::consts::TAU;

/// An engineering unit and how a value in it becomes SI.
#[derive(Clone, Copy, Debug)]
pub struct Unit {
    /// As printed after a value ("mm"); empty for a pure number.
    pub symbol: &'static str,
    /// The SI unit the value converts to ("m").
    pub si_symbol: &'static str,
    to_si: fn(f64) -> f64,
}

impl Unit {
    /// The value `x` (in this unit) in SI.
    pub fn to_si(self, x: f64) -> f64 {
        (self.to_si)(x)
    }

    /// " mm" for a unit, "" for a pure number: what follows a value in a sentence.
    pub fn suffix(self) -> String {
        if self.symbol.is_empty() {
            String::new()
        } else {
            format!(" {}", self.symbol)
        }
    }
}

impl PartialEq for Unit {
    fn eq(&self, other: &Self) -> bool {
        self.symbol == other.symbol && self.si_symbol == other.si_symbol
    }
}

/// A pure number: no unit, unchanged in SI.
pub const NUMBER: Unit = Unit {
    symbol: "",
    si_symbol: "",
    to_si: |x| x,
};
/// Time [s], already SI.
pub const SECOND: Unit = Unit {
    symbol: "s",
    si_symbol: "s",
    to_si: |x| x,
};
/// Frequency [Hz], already SI.
pub const HERTZ: Unit = Unit {
    symbol: "Hz",
    si_symbol: "Hz",
    to_si: |x| x,
};
/// Angular speed [rad/s], already SI.
pub const RAD_PER_S: Unit = Unit {
    symbol: "rad/s",
    si_symbol: "rad/s",
    to_si: |x| x,
};
/// Flow: l/min to m³/s.
pub const LITRE_PER_MIN: Unit = Unit {
    symbol: "l/min",
    si_symbol: "m³/s",
    to_si: |x| x * 1e-3 / 60.0,
};
/// Volume: cm³ to m³.
pub const CM3: Unit = Unit {
    symbol: "cm³",
    si_symbol: "m³",
    to_si: |x| x * 1e-6,
};
/// A motor's working volume per revolution, converted to volume per radian.
pub const CM3_PER_REV: Unit = Unit {
    symbol: "cm³",
    si_symbol: "m³/rad",
    to_si: |x| x * 1e-6 / TAU,
};
/// Length: mm to m.
pub const MM: Unit = Unit {
    symbol: "mm",
    si_symbol: "m",
    to_si: |x| x * 1e-3,
};
/// Spring rate: N/mm to N/m.
pub const N_PER_MM: Unit = Unit {
    symbol: "N/mm",
    si_symbol: "N/m",
    to_si: |x| x * 1e3,
};
/// Viscous damping [N·s/m], already SI.
pub const N_S_PER_M: Unit = Unit {
    symbol: "N·s/m",
    si_symbol: "N·s/m",
    to_si: |x| x,
};
/// Mass [kg], already SI.
pub const KG: Unit = Unit {
    symbol: "kg",
    si_symbol: "kg",
    to_si: |x| x,
};
/// Moment of inertia [kg·m²], already SI.
pub const KG_M2: Unit = Unit {
    symbol: "kg·m²",
    si_symbol: "kg·m²",
    to_si: |x| x,
};
/// Density [kg/m³], already SI.
pub const KG_PER_M3: Unit = Unit {
    symbol: "kg/m³",
    si_symbol: "kg/m³",
    to_si: |x| x,
};
/// Torque [N·m], already SI.
pub const NM: Unit = Unit {
    symbol: "N·m",
    si_symbol: "N·m",
    to_si: |x| x,
};
/// Pressure: MPa to Pa.
pub const MPA: Unit = Unit {
    symbol: "MPa",
    si_symbol: "Pa",
    to_si: |x| x * 1e6,
};
/// A share: per cent to a fraction of 1.
pub const PERCENT: Unit = Unit {
    symbol: "%",
    si_symbol: "",
    to_si: |x| x / 100.0,
};
/// Length [m], already SI.
pub const METRE: Unit = Unit {
    symbol: "m",
    si_symbol: "m",
    to_si: |x| x,
};
/// Volume: litres to m³.
pub const LITRE: Unit = Unit {
    symbol: "l",
    si_symbol: "m³",
    to_si: |x| x * 1e-3,
};
/// Area: mm² to m².
pub const MM2: Unit = Unit {
    symbol: "mm²",
    si_symbol: "m²",
    to_si: |x| x * 1e-6,
};
/// Force [N], already SI.
pub const NEWTON: Unit = Unit {
    symbol: "N",
    si_symbol: "N",
    to_si: |x| x,
};
/// Kinematic viscosity: mm²/s (centistokes) to m²/s.
pub const MM2_PER_S: Unit = Unit {
    symbol: "mm²/s",
    si_symbol: "m²/s",
    to_si: |x| x * 1e-6,
};
/// The leakage unit kL: l/min per MPa, to m³/(s·Pa).
pub const LPM_PER_MPA: Unit = Unit {
    symbol: "l/min per MPa",
    si_symbol: "m³/(s·Pa)",
    to_si: |x| x * (1e-3 / 60.0 / 1e6),
};
