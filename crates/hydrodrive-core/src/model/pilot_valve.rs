//! The indirect-acting (pilot-operated) safety valve: a main stage that passes the flow and a
//! small direct-acting pilot stage that sets the pressure, joined by a chamber.
//!
//! ```text
//!  p1 ──┬──────────────[ main spool, area Am ]── Qm ──► tank (p2)
//!       │                   ▲ Am·(p1 − pc)      (light spring km, preload x0m, overlap xzm)
//!       └─[ orifice Qo ]─► chamber pc, volume Vc ──[ pilot poppet, seat Ap ]── Qp ──► tank
//!
//! main:    mm·dvm/dt = Am·(p1 − pc) − km·(x0m + xm) − bm·vm,        0 ≤ xm ≤ xmax_m
//! pilot:   mp·dvp/dt = Ap·(pc − p2) − kp·(x0p + xp) − bp·vp,        0 ≤ xp ≤ xmax_p
//! chamber: dpc/dt = E(pc)/Vc · (Qo + Am·vm − Qp − Ap·vp)
//! Qm = μ·π·dm·max(0, xm − xzm)·sqrt(2·(p1 − p2)/ρ)                  (eq. 3 of the main port)
//! Qp = μ·π·dp·xp·sqrt(2·(pc − p2)/ρ)                                (the poppet's annulus, no overlap)
//! Qo = Cdo·(π/4)·do²·sqrt(2/ρ) · Δp / (Δp² + Δpt²)^¼,   Δp = p1 − pc (turbulent, laminar near 0)
//! ```
//!
//! How it works (Merritt, *Hydraulic Control Systems*, 1967, §4.9 on two-stage relief valves;
//! the Hopsan component library's pilot-operated pressure relief valve, and Simscape Fluids'
//! "Pressure Relief Valve (IL)" pilot variant, document the same arrangement): below the pilot's
//! setting the chamber follows p1 through the balancing orifice, so the main spool, pressed by
//! equal pressures on both faces, is held shut by its light spring alone. When pc reaches the
//! pilot's cracking pressure kp·x0p/Ap the poppet opens; the small pilot flow through the orifice
//! makes p1 − pc, and once Am·(p1 − pc) beats the light spring the main spool lifts and opens its
//! port. The pressure that holds the main spool open is set by the *light* main spring, not by
//! the stiff pilot spring, so the inlet pressure rises little with the flow: a flatter
//! characteristic than a direct valve of the same setting, which is why such valves exist.
//!
//! Assumptions: both moving parts are rigid bodies with viscous damping and inelastic hard
//! stops (the direct valve's seat/overlap/stop modes, `relief_valve.rs`, reused for each
//! stage); the main stage carries no steady flow force; the chamber is compressible with the
//! same two-phase fluid law, eq. (10), at its own pressure pc; the pilot drains to the tank at
//! p2. The orifice law turns laminar below Δpt = 50 kPa so its slope stays finite when p1 = pc.
//! The setting (what the GUI shows as p_crack) is the inlet pressure at which the main port
//! starts to open with the pilot just cracked: kp·x0p/Ap + km·(x0m + xzm)/Am above p2.

use super::relief_valve::{ReliefValve, SpoolMode};

/// Below this pressure difference the balancing orifice turns laminar [Pa].
pub const ORIFICE_TRANSITION_PA: f64 = 50e3;

/// The pilot stage, the chamber and the balancing orifice (the main stage is the drive's
/// [`ReliefValve`], seen across p1 − pc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PilotStage {
    /// The pilot poppet: seat diameter, spring, preload, stroke, mass, damping (no overlap).
    pub poppet: ReliefValve,
    /// Orifice gain Cdo·(π/4)·do²·sqrt(2/ρ) [m³/s per √Pa].
    pub orifice_gain: f64,
    /// Chamber volume Vc [m³].
    pub chamber_volume_m3: f64,
}

impl PilotStage {
    /// Flow through the balancing orifice from p1 into the chamber at `dp` = p1 − pc [m³/s].
    pub fn orifice_flow(&self, dp_pa: f64) -> f64 {
        let t2 = ORIFICE_TRANSITION_PA * ORIFICE_TRANSITION_PA;
        self.orifice_gain * dp_pa / (dp_pa * dp_pa + t2).powf(0.25)
    }

    /// The pilot's cracking pressure kp·x0p/Ap above p2 [Pa].
    pub fn pilot_cracking_pa(&self) -> f64 {
        self.poppet.cracking_pressure_pa()
    }

    /// The valve's setting: the inlet pressure above p2 at which the main port starts to open
    /// with the pilot just cracked [Pa].
    pub fn setting_pa(&self, main: &ReliefValve) -> f64 {
        self.pilot_cracking_pa() + main.cracking_pressure_pa()
    }

    /// Pilot flow to the tank [m³/s].
    pub fn pilot_flow(&self, mode: SpoolMode, xp_m: f64, dpc_pa: f64, density: f64) -> f64 {
        let h = self.poppet.opening_m(mode, xp_m);
        self.poppet.flow(h, dpc_pa, density)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stage() -> PilotStage {
        PilotStage {
            poppet: ReliefValve {
                spring_rate_n_per_m: 50e3,
                preload_m: 2.476e-3,
                overlap_m: 0.0,
                stroke_m: 1e-3,
                diameter_m: 2.5e-3,
                mass_kg: 0.005,
                damping_n_s_per_m: 40.0,
                discharge_coeff: 0.65,
                flow_force_coeff: 0.0,
            },
            orifice_gain: 0.7 * std::f64::consts::PI / 4.0
                * (0.8e-3f64).powi(2)
                * (2.0 / 870.0f64).sqrt(),
            chamber_volume_m3: 2e-6,
        }
    }

    /// Turbulent far from zero (the square-root law), linear through zero, odd.
    #[test]
    fn the_orifice_is_turbulent_far_from_zero_and_smooth_through_it() {
        let s = stage();
        let dp: f64 = 5e6;
        let turbulent = s.orifice_gain * dp.sqrt();
        assert!((s.orifice_flow(dp) / turbulent - 1.0).abs() < 1e-4);
        assert!((s.orifice_flow(-dp) + s.orifice_flow(dp)).abs() < 1e-18);
        let slope0 = s.orifice_flow(1.0) - s.orifice_flow(-1.0);
        assert!(slope0.is_finite() && slope0 > 0.0);
        assert!(s.orifice_flow(0.0).abs() < 1e-18);
    }

    #[test]
    fn the_pilot_cracks_where_its_spring_says() {
        let s = stage();
        let area = std::f64::consts::PI * 2.5e-3 * 2.5e-3 / 4.0;
        assert!((s.pilot_cracking_pa() - 50e3 * 2.476e-3 / area).abs() < 1.0);
    }
}
