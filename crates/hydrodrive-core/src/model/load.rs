//! The load on the motor shaft: the law of eq. (12) and the shaft's motion, eqs. (6)-(8).
//!
//! ```text
//! Mc(t) = max(0, Mc0 · (1 − exp(−t/T)) + Mω · sin(ΩL·t))      T = 0: a step
//! J · dω2/dt = M2 − Mc(t)                                      shaft turning (or active load)
//! ```
//!
//! A **reactive** load (friction, a cutting force) opposes the motion: the shaft is held at rest
//! while M2 ≤ Mc and never turns backwards because of it. This is a mode: `Stuck` (ω2 = 0,
//! dω2/dt = 0) until M2 − Mc turns positive, `Turning` until ω2 reaches 0 from above. A drive
//! that would turn backwards under a reactive load (M2 < −Mc, i.e. p1 below the outlet) is held
//! too: the start-up the model is for only turns forwards.
//!
//! An **active** load (a hanging mass on a winch) pushes with Mc whatever the shaft does: there
//! are no modes, and the shaft turns backwards while M2 < Mc.
//!
//! Discontinuities: the stick/slip switch is located by the solver as an event (functions
//! ω2 when turning, Mc − M2 when stuck); the clamp at Mc ≥ 0 only binds with Mω > Mc0.

use super::trig;
use crate::params::LoadKind;

/// The load on the motor shaft, in SI: the law of eq. (12) and how it acts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Load {
    /// Reactive (holds the shaft at rest) or active (pushes whatever the shaft does).
    pub kind: LoadKind,
    /// Steady resistance moment Mc0 [N·m].
    pub torque_nm: f64,
    /// Rise time T [s]; 0 is a step.
    pub rise_time_s: f64,
    /// Ripple amplitude Mω [N·m].
    pub ripple_nm: f64,
    /// Ripple angular frequency ΩL [rad/s].
    pub ripple_rad_s: f64,
}

/// Whether a reactive load holds the shaft.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShaftMode {
    /// Turning (always, for an active load).
    Turning,
    /// Held at rest by a reactive load.
    Stuck,
}

impl Load {
    /// The resistance moment Mc(t) [N·m].
    pub fn resistance_nm(&self, t_s: f64) -> f64 {
        self.resistance_and_rate(t_s).0
    }

    /// dMc/dt [N·m/s] (zero while the clamp at 0 holds).
    pub fn resistance_rate(&self, t_s: f64) -> f64 {
        self.resistance_and_rate(t_s).1
    }

    /// Mc(t) [N·m] and dMc/dt [N·m/s] together, from one exponential and one sin/cos pair
    /// ([`trig::sin_cos`], as the feed's: feed.rs).
    pub fn resistance_and_rate(&self, t_s: f64) -> (f64, f64) {
        let (rise, rise_rate) = if self.rise_time_s > 0.0 {
            let decay = (-t_s / self.rise_time_s).exp();
            (1.0 - decay, self.torque_nm * decay / self.rise_time_s)
        } else {
            (1.0, 0.0)
        };
        let (ripple, ripple_rate) = if self.ripple_nm > 0.0 {
            let (s, c) = trig::sin_cos(self.ripple_rad_s * t_s);
            (self.ripple_nm * s, self.ripple_nm * self.ripple_rad_s * c)
        } else {
            (0.0, 0.0)
        };
        let mc = self.torque_nm * rise + ripple;
        if mc < 0.0 {
            return (0.0, 0.0);
        }
        (mc, rise_rate + ripple_rate)
    }

    /// Shaft acceleration dω2/dt [rad/s²] for motor torque `m2` and load `mc`.
    pub fn acceleration(&self, mode: ShaftMode, inertia_kg_m2: f64, m2_nm: f64, mc_nm: f64) -> f64 {
        match mode {
            ShaftMode::Stuck => 0.0,
            ShaftMode::Turning => (m2_nm - mc_nm) / inertia_kg_m2,
        }
    }

    /// The mode the shaft starts in at rest.
    pub fn initial_mode(&self) -> ShaftMode {
        match self.kind {
            LoadKind::Reactive => ShaftMode::Stuck,
            LoadKind::Active => ShaftMode::Turning,
        }
    }

    /// The event function of the current mode: `Some(g)`, the switch due when g < 0. The load
    /// `mc_nm` is asked for only by a held shaft (a turning one waits for ω2 = 0), so the law's
    /// exponential and sine are not evaluated at the solver's event checks while it turns.
    pub fn event(
        &self,
        mode: ShaftMode,
        omega2: f64,
        m2_nm: f64,
        mc_nm: impl FnOnce() -> f64,
    ) -> Option<f64> {
        match (self.kind, mode) {
            (LoadKind::Active, _) => None,
            (LoadKind::Reactive, ShaftMode::Turning) => Some(omega2),
            (LoadKind::Reactive, ShaftMode::Stuck) => Some(mc_nm() - m2_nm),
        }
    }

    /// Switches the mode at its event, projecting ω2 onto rest when the shaft stops.
    pub fn on_event(&self, mode: &mut ShaftMode, omega2: &mut f64) {
        *mode = match *mode {
            ShaftMode::Turning => {
                *omega2 = 0.0;
                ShaftMode::Stuck
            }
            ShaftMode::Stuck => ShaftMode::Turning,
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn load_law_of_eq_12() {
        let l = Load {
            kind: LoadKind::Reactive,
            torque_nm: 365.0,
            rise_time_s: 0.05,
            ripple_nm: 0.0,
            ripple_rad_s: 1.0,
        };
        assert!(l.resistance_nm(0.0).abs() < 1e-12);
        assert!((l.resistance_nm(0.05) - 365.0 * (1.0 - (-1.0f64).exp())).abs() < 1e-9);
        let step = Load {
            rise_time_s: 0.0,
            ..l
        };
        assert!((step.resistance_nm(0.0) - 365.0).abs() < 1e-12);
        let rippled = Load {
            ripple_nm: 500.0,
            ripple_rad_s: 10.0,
            ..step
        };
        assert!(
            rippled.resistance_nm(3.0 * std::f64::consts::PI / 20.0) >= 0.0,
            "clamped at 0"
        );
    }
}
