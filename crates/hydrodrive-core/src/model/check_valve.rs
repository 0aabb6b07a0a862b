//! A check valve from a to b: a spring-loaded poppet that cracks open at Δp_c and is fully open
//! at Δp_o, its opening proportional to the pressure drop between (a static poppet: its
//! motion is fast beside the circuit's).
//!
//! ```text
//! Δp = p_a − p_b,   s = (Δp − Δp_c) / (Δp_o − Δp_c)
//! seated    (Δp ≤ Δp_c):        q = 0
//! opening   (Δp_c < Δp < Δp_o): q = Cd·s·A·√(2/ρ) · Δp / (Δp² + Δp_t²)^¼
//! open      (Δp ≥ Δp_o):        q = Cd·A·√(2/ρ) · Δp / (Δp² + Δp_t²)^¼,   A = π·d²/4
//! ```
//!
//! Switches: the three positions are modes, located by the solver as events (Δp crossing Δp_c
//! or Δp_o), so no step integrates across the kink where the poppet lifts or reaches its stop.
//! Within a mode the formula is extended smoothly past its boundary. Δp_t is the edges'
//! laminar region (1 kPa), far below any cracking pressure. Reverse flow is blocked by the seat:
//! a seated valve passes nothing however high p_b rises (no leakage).

use super::element::{
    Ctx, EDGE_LAMINAR_DP_PA, Element, Kind, circle_area, closed, orifice_flow, orifice_gain,
    orifice_slope, positive, through_flow_partials,
};
use crate::params::table::Row;
use crate::params::units::{MM, MPA, NUMBER};

/// The kind `check_valve`.
pub(crate) static KIND: Kind = Kind {
    name: "check_valve",
    summary: "a spring-loaded poppet passing from a to b only: cracking and full-open pressures",
    ports: &["a", "b"],
    rows: &[
        Row::element(
            "diameter_mm",
            MM,
            10.0,
            positive(200.0),
            "d",
            "seat",
            "Diameter of the fully open passage.",
        ),
        Row::element(
            "cracking_mpa",
            MPA,
            0.1,
            closed(0.0, 100.0),
            "Δpc",
            "cracking",
            "Pressure drop from a to b at which the poppet lifts off its seat.",
        )
        .with_knob(0.0, 2.0),
        Row::element(
            "opening_rise_mpa",
            MPA,
            0.2,
            positive(200.0),
            "Δpo − Δpc",
            "to full open",
            "How far the pressure drop rises past the cracking pressure before the poppet reaches its stop.",
        )
        .with_knob(0.05, 2.0),
        Row::element(
            "discharge_coeff",
            NUMBER,
            0.7,
            closed(0.1, 1.0),
            "Cd",
            "discharge",
            "Discharge coefficient of the open passage.",
        ),
    ],
    choices: &[],
    source: false,
    build: |v| {
        let crack = v.si("cracking_mpa");
        Ok(Box::new(CheckValve {
            diameter_m: v.si("diameter_mm"),
            cracking_pa: crack,
            full_open_pa: crack + v.si("opening_rise_mpa"),
            discharge_coeff: v.si("discharge_coeff"),
        }))
    },
};

/// A check valve, in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CheckValve {
    /// Passage diameter d [m].
    pub diameter_m: f64,
    /// Cracking pressure drop Δp_c [Pa].
    pub cracking_pa: f64,
    /// Full-open pressure drop Δp_o [Pa].
    pub full_open_pa: f64,
    /// Discharge coefficient Cd.
    pub discharge_coeff: f64,
}

/// The poppet on its seat.
pub const SEATED: u8 = 0;
/// Between seat and stop.
pub const OPENING: u8 = 1;
/// On its stop.
pub const OPEN: u8 = 2;

impl CheckValve {
    /// The opening s in `mode` at pressure drop `dp` (extended past the mode's bounds).
    pub fn opening(&self, mode: u8, dp_pa: f64) -> f64 {
        match mode {
            SEATED => 0.0,
            OPENING => (dp_pa - self.cracking_pa) / (self.full_open_pa - self.cracking_pa),
            _ => 1.0,
        }
    }

    /// Flow a → b [m³/s] in `mode` at pressure drop `dp_pa`.
    pub fn flow(&self, ctx: &Ctx, mode: u8, dp_pa: f64) -> f64 {
        let s = self.opening(mode, dp_pa);
        if s == 0.0 {
            return 0.0;
        }
        let k = orifice_gain(
            self.discharge_coeff,
            circle_area(self.diameter_m),
            ctx.fluid.density_kg_m3,
        );
        s * orifice_flow(k, dp_pa, EDGE_LAMINAR_DP_PA)
    }

    /// ∂q/∂Δp [m³/(s·Pa)] in `mode` at pressure drop `dp_pa`: the opening's slope times the
    /// orifice's flow and the opening times the orifice's slope.
    pub fn slope(&self, ctx: &Ctx, mode: u8, dp_pa: f64) -> f64 {
        let k = orifice_gain(
            self.discharge_coeff,
            circle_area(self.diameter_m),
            ctx.fluid.density_kg_m3,
        );
        let s = self.opening(mode, dp_pa);
        let s_slope = if mode == OPENING {
            1.0 / (self.full_open_pa - self.cracking_pa)
        } else {
            0.0
        };
        s_slope * orifice_flow(k, dp_pa, EDGE_LAMINAR_DP_PA)
            + s * orifice_slope(k, dp_pa, EDGE_LAMINAR_DP_PA)
    }
}

impl Element for CheckValve {
    fn max_events(&self) -> usize {
        2
    }

    fn eval(
        &self,
        ctx: &Ctx,
        mode: u8,
        _: f64,
        p: &[f64],
        _: &[f64],
        q: &mut [f64],
        _: &mut [f64],
    ) {
        let flow = self.flow(ctx, mode, p[0] - p[1]);
        q[0] = flow;
        q[1] = -flow;
    }

    fn partials(
        &self,
        ctx: &Ctx,
        mode: u8,
        _: f64,
        p: &[f64],
        _: &[f64],
        out: &mut dyn FnMut(usize, usize, f64),
    ) -> bool {
        through_flow_partials(self.slope(ctx, mode, p[0] - p[1]), out);
        true
    }

    fn events(&self, _: &Ctx, mode: u8, _: f64, p: &[f64], _: &[f64], g: &mut [f64]) -> usize {
        let dp = p[0] - p[1];
        match mode {
            SEATED => {
                g[0] = self.cracking_pa - dp;
                1
            }
            OPENING => {
                g[0] = dp - self.cracking_pa;
                g[1] = self.full_open_pa - dp;
                2
            }
            _ => {
                g[0] = dp - self.full_open_pa;
                1
            }
        }
    }

    fn on_event(&self, index: usize, mode: &mut u8, _: f64, _: &mut [f64]) {
        *mode = match (*mode, index) {
            (SEATED, _) | (OPEN, _) => OPENING,
            (_, 0) => SEATED,
            _ => OPEN,
        };
    }

    fn mode_name(&self, mode: u8) -> &'static str {
        match mode {
            SEATED => "seated",
            OPENING => "opening",
            _ => "fully open",
        }
    }
}
