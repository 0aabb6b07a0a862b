//! The outputs of the model as one table: name, unit, colour, Rerun entity path, and the value
//! in engineering units. The plots, the CSV and the Rerun recordings all read it, so a signal
//! looks and reads the same everywhere.

use crate::model::Outputs;
use crate::trace::{M3_S_TO_LPM, RAD_S_TO_RPM, Trace};

/// One output of the model, as plotted, written to CSV and recorded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Signal {
    /// Line pressure p1 [MPa].
    P1,
    /// Motor torque M2 [N·m].
    M2,
    /// Motor speed n2 = 60·ω2/(2π) [rpm].
    N2,
    /// Pump delivery q1 [l/min].
    Q1,
    /// Flow into the motor q2 [l/min].
    Q2,
    /// Valve flow to the tank Q3 [l/min].
    Q3,
    /// Spool travel x [mm] (the main spool's, with a pilot valve).
    ValveX,
    /// Bulk modulus E(p1) [MPa].
    E,
    /// Resistance moment Mc [N·m].
    Mc,
}

impl Signal {
    /// Every signal, in the order of the CSV's columns after `t_s`.
    pub const ALL: [Self; 9] = [
        Self::P1,
        Self::M2,
        Self::N2,
        Self::Q1,
        Self::Q2,
        Self::Q3,
        Self::ValveX,
        Self::E,
        Self::Mc,
    ];

    /// Short name, as the paper writes it.
    pub fn name(self) -> &'static str {
        match self {
            Self::P1 => "p1",
            Self::M2 => "M2",
            Self::N2 => "n2",
            Self::Q1 => "Q1",
            Self::Q2 => "Q2",
            Self::Q3 => "Q3",
            Self::ValveX => "x",
            Self::E => "E",
            Self::Mc => "Mc",
        }
    }

    /// The engineering unit of its values (`MPa`, `rpm`, …).
    pub fn unit(self) -> &'static str {
        match self {
            Self::P1 | Self::E => "MPa",
            Self::M2 | Self::Mc => "N·m",
            Self::N2 => "rpm",
            Self::Q1 | Self::Q2 | Self::Q3 => "l/min",
            Self::ValveX => "mm",
        }
    }

    /// What it is, for legends and hover texts.
    pub fn description(self) -> &'static str {
        match self {
            Self::P1 => "line pressure",
            Self::M2 => "motor torque",
            Self::N2 => "motor speed",
            Self::Q1 => "pump delivery",
            Self::Q2 => "flow into the motor",
            Self::Q3 => "safety-valve flow",
            Self::ValveX => "valve spool travel",
            Self::E => "fluid bulk modulus",
            Self::Mc => "load moment",
        }
    }

    /// Where it lives in a Rerun recording.
    pub fn entity_path(self) -> &'static str {
        match self {
            Self::P1 => "pressure/p1",
            Self::M2 => "torque/m2",
            Self::N2 => "speed/n2",
            Self::Q1 => "flow/q1",
            Self::Q2 => "flow/q2",
            Self::Q3 => "flow/q3",
            Self::ValveX => "valve/x",
            Self::E => "fluid/e",
            Self::Mc => "load/mc",
        }
    }

    /// sRGB colour.
    pub fn rgb(self) -> [u8; 3] {
        match self {
            Self::P1 => [31, 119, 180],
            Self::M2 => [255, 127, 14],
            Self::N2 => [44, 160, 44],
            Self::Q1 => [148, 103, 189],
            Self::Q2 => [23, 190, 207],
            Self::Q3 => [214, 39, 40],
            Self::ValveX => [140, 86, 75],
            Self::E => [127, 127, 127],
            Self::Mc => [188, 128, 34],
        }
    }

    /// The column's name in a CSV, an FMU's output and `--json`: the name with its unit.
    pub fn column_name(self) -> &'static str {
        match self {
            Self::P1 => "p1_mpa",
            Self::M2 => "m2_nm",
            Self::N2 => "n2_rpm",
            Self::Q1 => "q1_lpm",
            Self::Q2 => "q2_lpm",
            Self::Q3 => "q3_lpm",
            Self::ValveX => "valve_x_mm",
            Self::E => "e_mpa",
            Self::Mc => "mc_nm",
        }
    }

    /// The signal whose column is named `name` (`p1_mpa`, …).
    pub fn by_column(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.column_name() == name)
    }

    /// This signal of the outputs at one instant, in its unit (the same arithmetic as
    /// [`Self::value`], so an instant and a trace row agree to the bit).
    pub fn of(self, o: &Outputs) -> f64 {
        match self {
            Self::P1 => o.p1_pa * 1e-6,
            Self::M2 => o.m2_nm,
            Self::N2 => o.omega2_rad_s * RAD_S_TO_RPM,
            Self::Q1 => o.q1_m3_s * M3_S_TO_LPM,
            Self::Q2 => o.q2_m3_s * M3_S_TO_LPM,
            Self::Q3 => o.q3_m3_s * M3_S_TO_LPM,
            Self::ValveX => o.valve_x_m * 1e3,
            Self::E => o.e_pa * 1e-6,
            Self::Mc => o.mc_nm,
        }
    }

    /// Row `i` of the trace in this signal's unit.
    pub fn value(self, trace: &Trace, i: usize) -> f64 {
        match self {
            Self::P1 => trace.p1_pa[i] * 1e-6,
            Self::M2 => trace.m2_nm[i],
            Self::N2 => trace.n2_rpm(i),
            Self::Q1 => trace.q1_m3_s[i] * M3_S_TO_LPM,
            Self::Q2 => trace.q2_m3_s[i] * M3_S_TO_LPM,
            Self::Q3 => trace.q3_m3_s[i] * M3_S_TO_LPM,
            Self::ValveX => trace.valve_x_m[i] * 1e3,
            Self::E => trace.e_pa[i] * 1e-6,
            Self::Mc => trace.mc_nm[i],
        }
    }

    /// The whole column in this signal's unit.
    pub fn column(self, trace: &Trace) -> Vec<f64> {
        (0..trace.len()).map(|i| self.value(trace, i)).collect()
    }
}
