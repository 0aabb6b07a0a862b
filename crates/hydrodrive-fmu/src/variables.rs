//! The FMU's variables, generated from the parameter table and the signals: every numeric
//! preset key as a fixed parameter, the preset's name as a string parameter, two inputs and the
//! outputs of the CSV. Nothing here is written by hand a second time.

use hydrodrive_core::params::table::{ROWS, Row};
use hydrodrive_core::signals::Signal;

/// The load-torque input's value reference.
pub const VR_LOAD_TORQUE: u32 = 100_000;
/// The pump-feed input's value reference.
pub const VR_PUMP_FEED: u32 = 100_001;
/// The first output's value reference; the signals follow in `Signal::ALL`'s order.
pub const VR_OUTPUTS: u32 = 200_000;
/// The stage output (Integer).
pub const VR_STAGE: u32 = 300_000;
/// The preset's name (String).
pub const VR_PRESET: u32 = 400_000;

/// What a value reference names.
#[derive(Clone, Copy, Debug)]
pub enum Variable {
    /// A row of the parameter table (Real, fixed parameter).
    Parameter(&'static Row),
    /// The load torque Mc [N·m] (Real input).
    LoadTorque,
    /// The pump's geometric feed Q10 [l/min] (Real input).
    PumpFeed,
    /// A signal, as the CSV column of the same name (Real output).
    Output(Signal),
    /// The stage of the start-up, 1–4, or 0 where it is not known (Integer output).
    Stage,
    /// The preset the parameters start from (String parameter).
    Preset,
}

/// Two variables are the same when they have the same name (names are unique).
impl PartialEq for Variable {
    fn eq(&self, other: &Self) -> bool {
        self.name() == other.name()
    }
}

impl Variable {
    /// The variable of Real value reference `vr`.
    pub fn real(vr: u32) -> Option<Self> {
        match vr {
            VR_LOAD_TORQUE => Some(Self::LoadTorque),
            VR_PUMP_FEED => Some(Self::PumpFeed),
            _ if vr >= VR_OUTPUTS => Signal::ALL
                .get((vr - VR_OUTPUTS) as usize)
                .map(|s| Self::Output(*s)),
            _ => ROWS.get(vr as usize).map(Self::Parameter),
        }
    }

    /// The name an importer sees.
    pub fn name(self) -> &'static str {
        match self {
            Self::Parameter(r) => r.key,
            Self::LoadTorque => "load_torque_nm",
            Self::PumpFeed => "pump_feed_lpm",
            Self::Output(s) => s.column_name(),
            Self::Stage => "stage",
            Self::Preset => "preset",
        }
    }
}

/// Every variable with its value reference, in the order of `modelDescription.xml`.
pub fn all() -> Vec<(u32, Variable)> {
    let mut v: Vec<(u32, Variable)> = vec![(VR_PRESET, Variable::Preset)];
    v.extend(
        ROWS.iter()
            .enumerate()
            .map(|(i, r)| (i as u32, Variable::Parameter(r))),
    );
    v.push((VR_LOAD_TORQUE, Variable::LoadTorque));
    v.push((VR_PUMP_FEED, Variable::PumpFeed));
    v.extend(
        Signal::ALL
            .iter()
            .enumerate()
            .map(|(i, s)| (VR_OUTPUTS + i as u32, Variable::Output(*s))),
    );
    v.push((VR_STAGE, Variable::Stage));
    v
}
