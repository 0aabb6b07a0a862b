//! A throttle: a fixed or adjustable sharp-edged orifice between ports a and b.
//!
//! ```text
//! q = Cd·A·√(2/ρ) · Δp / (Δp² + Δp_t²)^¼,   A = s·π·d²/4,   Δp = p_a − p_b
//! Δp_t = ρ/2 · (Re_t·ν / (Cd·d))²            the drop at which the jet's Reynolds number is Re_t
//! ```
//!
//! Above Δp_t the flow is the turbulent orifice law Cd·A·√(2|Δp|/ρ) (Merritt, *Hydraulic
//! Control Systems*, §2.8); below, it turns laminar (linear in Δp, as an orifice is at low
//! Reynolds numbers), so the flow is smooth through Δp = 0 and its slope finite there. s is the
//! opening (a needle valve's setting), 0 … 100 %. Re_t = 100 (Merritt's transition region).
//!
//! Assumptions: a fixed discharge coefficient, no cavitation. Switches: none.

use super::element::{
    Ctx, Element, Kind, circle_area, closed, orifice_flow, orifice_gain, orifice_slope, positive,
    through_flow_partials,
};
use crate::params::table::Row;
use crate::params::units::{MM, NUMBER, PERCENT};

/// The jet Reynolds number at which the law turns from laminar to turbulent.
pub const RE_TRANSITION: f64 = 100.0;

/// The kind `throttle`.
pub(crate) static KIND: Kind = Kind {
    name: "throttle",
    summary: "a fixed or adjustable orifice, turbulent with a laminar region near Δp = 0",
    ports: &["a", "b"],
    rows: &[
        Row::element(
            "diameter_mm",
            MM,
            2.0,
            positive(200.0),
            "d",
            "diameter",
            "Diameter of the orifice at full opening.",
        )
        .with_knob(0.3, 10.0),
        Row::element(
            "opening_pct",
            PERCENT,
            100.0,
            closed(0.0, 100.0),
            "s",
            "opening",
            "How far the throttle is open: its area is this share of the full orifice's.",
        )
        .with_knob(0.0, 100.0),
        Row::element(
            "discharge_coeff",
            NUMBER,
            0.61,
            closed(0.1, 1.0),
            "Cd",
            "discharge",
            "Discharge coefficient of the orifice (0.61 for a sharp edge).",
        ),
    ],
    choices: &[],
    source: false,
    build: |v| {
        let d = v.si("diameter_mm");
        let cd = v.si("discharge_coeff");
        Ok(Box::new(Throttle {
            diameter_m: d,
            opening: v.si("opening_pct"),
            discharge_coeff: cd,
        }))
    },
};

/// An orifice, in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Throttle {
    /// Diameter at full opening d [m].
    pub diameter_m: f64,
    /// Opening s in [0, 1].
    pub opening: f64,
    /// Discharge coefficient Cd.
    pub discharge_coeff: f64,
}

impl Throttle {
    /// Flow from a to b [m³/s] at pressure drop `dp_pa` = p_a − p_b.
    pub fn flow(&self, ctx: &Ctx, dp_pa: f64) -> f64 {
        let rho = ctx.fluid.density_kg_m3;
        let k = orifice_gain(
            self.discharge_coeff,
            self.opening * circle_area(self.diameter_m),
            rho,
        );
        orifice_flow(k, dp_pa, self.transition_dp_pa(ctx))
    }

    /// ∂q/∂Δp [m³/(s·Pa)] at pressure drop `dp_pa`.
    pub fn slope(&self, ctx: &Ctx, dp_pa: f64) -> f64 {
        let rho = ctx.fluid.density_kg_m3;
        let k = orifice_gain(
            self.discharge_coeff,
            self.opening * circle_area(self.diameter_m),
            rho,
        );
        orifice_slope(k, dp_pa, self.transition_dp_pa(ctx))
    }

    /// The pressure drop Δp_t at which the jet turns turbulent [Pa].
    pub fn transition_dp_pa(&self, ctx: &Ctx) -> f64 {
        let v = RE_TRANSITION * ctx.viscosity_m2_s / (self.discharge_coeff * self.diameter_m);
        0.5 * ctx.fluid.density_kg_m3 * v * v
    }
}

impl Element for Throttle {
    fn eval(&self, ctx: &Ctx, _: u8, _: f64, p: &[f64], _: &[f64], q: &mut [f64], _: &mut [f64]) {
        let flow = self.flow(ctx, p[0] - p[1]);
        q[0] = flow;
        q[1] = -flow;
    }

    fn partials(
        &self,
        ctx: &Ctx,
        _: u8,
        _: f64,
        p: &[f64],
        _: &[f64],
        out: &mut dyn FnMut(usize, usize, f64),
    ) -> bool {
        through_flow_partials(self.slope(ctx, p[0] - p[1]), out);
        true
    }
}
