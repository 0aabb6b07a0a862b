//! A gas-charged accumulator on one port: a gas volume V0 precharged to p0, taking in fluid
//! through its inlet when the port's pressure is above the gas's.
//!
//! ```text
//! state Vf (fluid held) [m³];  gas: (p_g + patm)·(V0 − Vf)^n = (p0 + patm)·V0^n   (polytropic)
//! charged:  dVf/dt = q = Cd·A·√(2/ρ) · (p − p_g) / ((p − p_g)² + Δp_t²)^¼
//! empty:    Vf = 0, q = 0 while p ≤ p0                (the poppet at the gas port shuts)
//! ```
//!
//! The gas follows the polytropic law with index n (1 isothermal, slow cycles; 1.4 adiabatic,
//! fast ones), as in Hopsan's `HydraulicAccumulator` and Manring's treatment of gas-charged
//! accumulators. The inlet is an orifice of the given diameter, with the edges' 1 kPa laminar
//! region so the flow is smooth through zero.
//!
//! Switches, each a mode located as an event: `empty` → `charged` when p rises above p0;
//! `charged` → `empty` when Vf falls to 0 (projected onto 0). Assumptions: an ideal gas, no heat
//! exchange beyond what n says, no inertia of the fluid in the inlet.

use super::element::{
    Ctx, EDGE_LAMINAR_DP_PA, Element, Kind, Quantity, Signal, circle_area, closed, orifice_flow,
    orifice_gain, orifice_slope, positive,
};
use super::fluid::P_ATM_PA;
use crate::params::table::Row;
use crate::params::units::{LITRE, MM, MPA, NUMBER};

/// The kind `accumulator`.
pub(crate) static KIND: Kind = Kind {
    name: "accumulator",
    summary: "a gas-charged accumulator: precharge, gas volume, polytropic index",
    ports: &["a"],
    rows: &[
        Row::element(
            "precharge_mpa",
            MPA,
            5.0,
            positive(100.0),
            "p0",
            "precharge",
            "Gas pressure with no fluid inside: below it the accumulator is empty.",
        )
        .with_knob(0.5, 30.0),
        Row::element(
            "volume_l",
            LITRE,
            1.0,
            positive(1000.0),
            "V0",
            "gas volume",
            "Gas volume at the precharge pressure.",
        )
        .with_knob(0.1, 10.0),
        Row::element(
            "polytropic_index",
            NUMBER,
            1.4,
            closed(1.0, 1.67),
            "n",
            "polytropic",
            "Polytropic index of the gas: 1 isothermal (slow), 1.4 adiabatic (fast).",
        ),
        Row::element(
            "inlet_diameter_mm",
            MM,
            12.0,
            positive(200.0),
            "d",
            "inlet",
            "Diameter of the inlet passage: it sets how fast the accumulator takes fluid.",
        ),
        Row::element(
            "discharge_coeff",
            NUMBER,
            0.7,
            closed(0.1, 1.0),
            "Cd",
            "discharge",
            "Discharge coefficient of the inlet.",
        ),
    ],
    choices: &[],
    source: false,
    build: |v| {
        Ok(Box::new(Accumulator {
            precharge_pa: v.si("precharge_mpa"),
            volume_m3: v.si("volume_l"),
            index: v.si("polytropic_index"),
            inlet_gain: orifice_gain(
                v.si("discharge_coeff"),
                circle_area(v.si("inlet_diameter_mm")),
                v.ctx.fluid.density_kg_m3,
            ),
        }))
    },
};

/// An accumulator, in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Accumulator {
    /// Precharge p0 [Pa gauge].
    pub precharge_pa: f64,
    /// Gas volume at precharge V0 [m³].
    pub volume_m3: f64,
    /// Polytropic index n.
    pub index: f64,
    /// The inlet's orifice gain Cd·A·√(2/ρ).
    pub inlet_gain: f64,
}

/// No fluid inside, the gas port shut.
pub const EMPTY: u8 = 0;
/// Holding fluid.
pub const CHARGED: u8 = 1;

impl Accumulator {
    /// The gas pressure [Pa gauge] with `fluid_m3` of fluid inside.
    pub fn gas_pressure_pa(&self, fluid_m3: f64) -> f64 {
        let gas = (self.volume_m3 - fluid_m3).max(self.volume_m3 * 1e-3);
        (self.precharge_pa + P_ATM_PA) * (self.volume_m3 / gas).powf(self.index) - P_ATM_PA
    }

    /// ∂p_gas/∂V_fluid [Pa/m³]: n·(p0 + p_atm)·(V0/V_gas)^n / V_gas, zero at the gas's floor.
    fn gas_stiffness(&self, fluid_m3: f64) -> f64 {
        let gas = self.volume_m3 - fluid_m3;
        if gas <= self.volume_m3 * 1e-3 {
            return 0.0;
        }
        self.index * (self.precharge_pa + P_ATM_PA) * (self.volume_m3 / gas).powf(self.index) / gas
    }

    fn inflow(&self, mode: u8, p_pa: f64, fluid_m3: f64) -> f64 {
        if mode == EMPTY {
            return 0.0;
        }
        orifice_flow(
            self.inlet_gain,
            p_pa - self.gas_pressure_pa(fluid_m3),
            EDGE_LAMINAR_DP_PA,
        )
    }
}

impl Element for Accumulator {
    fn states(&self) -> usize {
        1
    }

    fn max_events(&self) -> usize {
        1
    }

    fn initial(&self, _: &[f64], s: &mut [f64]) -> u8 {
        s[0] = 0.0;
        EMPTY
    }

    fn scale(&self, s: &mut [f64]) {
        s[0] = self.volume_m3 * 0.01;
    }

    fn reconcile(&self, mode: &mut u8, s: &mut [f64]) {
        // A smaller gas volume than the fluid inside: the gas keeps a thousandth of it.
        s[0] = s[0].clamp(0.0, self.volume_m3 * (1.0 - 1e-3));
        if s[0] <= 0.0 {
            *mode = EMPTY;
        }
    }

    fn eval(&self, _: &Ctx, mode: u8, _: f64, p: &[f64], s: &[f64], q: &mut [f64], ds: &mut [f64]) {
        let flow = self.inflow(mode, p[0], s[0]);
        q[0] = flow;
        ds[0] = flow;
    }

    fn partials(
        &self,
        _: &Ctx,
        mode: u8,
        _: f64,
        p: &[f64],
        s: &[f64],
        out: &mut dyn FnMut(usize, usize, f64),
    ) -> bool {
        if mode == EMPTY {
            return true;
        }
        let g = orifice_slope(
            self.inlet_gain,
            p[0] - self.gas_pressure_pa(s[0]),
            EDGE_LAMINAR_DP_PA,
        );
        let d_fluid = -g * self.gas_stiffness(s[0]);
        // Its port flow and its fluid's rate are the same flow.
        for row in [0, 1] {
            out(row, 0, g);
            out(row, 1, d_fluid);
        }
        true
    }

    fn events(&self, _: &Ctx, mode: u8, _: f64, p: &[f64], s: &[f64], g: &mut [f64]) -> usize {
        g[0] = if mode == EMPTY {
            self.precharge_pa - p[0]
        } else {
            s[0]
        };
        1
    }

    fn on_event(&self, _: usize, mode: &mut u8, _: f64, s: &mut [f64]) {
        if *mode == EMPTY {
            *mode = CHARGED;
        } else {
            s[0] = 0.0;
            *mode = EMPTY;
        }
    }

    fn signals(&self) -> &'static [Signal] {
        const SIGNALS: &[Signal] = &[
            Signal::of(Quantity::Flow),
            Signal::of(Quantity::Volume),
            Signal::part(Quantity::Pressure, "gas"),
        ];
        SIGNALS
    }

    fn signal_values(
        &self,
        _: &Ctx,
        _: u8,
        _: f64,
        _: &[f64],
        s: &[f64],
        q: &[f64],
        out: &mut [f64],
    ) {
        out[0] = q[0];
        out[1] = s[0];
        out[2] = self.gas_pressure_pa(s[0]);
    }

    fn mode_name(&self, mode: u8) -> &'static str {
        if mode == EMPTY { "empty" } else { "charged" }
    }
}
