//! The fixed-displacement gear pump: geometric feed minus its losses, eqs. (2)/(4).
//!
//! ```text
//! Q10 = V1/(2π) · ω1 · e · r(t)          geometric feed, r(t) the feed-ripple factor (feed.rs)
//! Q11 = C11 · kL · (p1 − p0')            leakage to the drain
//! Q12 = C12 · kL · (p1 − p0)             flow-over to the suction
//! Q14 = C1 · ω1 / E · (p1 − p2)          compression/deformation flow, C1 a volume
//! ```
//!
//! V1 follows from the rated feed: V1 = 2π·Q10/ω1 at e = 1. The paper gives C11, C12 unitless;
//! kL (the circuit's leakage unit) turns them into conductances (`docs/model.md`). The pump's own
//! cavity (V1 + V10)/2 is part of the compressed volume of the pressure node.
//!
//! Discontinuities: none (the feed ripple's kinks are breakpoints of feed.rs).
//!
//! As an element of a circuit (`kind = "pump"`, ports `in` and `out`) the pump is a flow
//! source: q = Q10·r(t) − CL·(p_out − p_in) − C1·ω1/E·(p_out − p_in), its geometric feed with
//! the ripple of feed.rs, less a leakage back to its inlet and the compression loss of Q14, and
//! its own volume (V1 + V10)/2 compressed at its outlet: with the paper's coefficients
//! (CL = (C11 + C12)·kL) it is eqs. (2)/(4) above.

use super::element::{Ctx, Element, Kind, closed, positive, volume_compliance_slope};
use super::feed::FeedRipple;
use crate::params::table::Row;
use crate::params::units::{CM3, LITRE_PER_MIN, LPM_PER_MPA, NUMBER, RAD_PER_S, SECOND};

/// The gear pump's constants of eqs. (2)/(4), in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pump {
    /// Displacement V1/(2π) [m³/rad].
    pub displacement_m3_per_rad: f64,
    /// Shaft speed ω1 [rad/s].
    pub shaft_speed_rad_s: f64,
    /// Control parameter e.
    pub control: f64,
    /// Compression coefficient C1 [m³].
    pub c1_m3: f64,
    /// Leakage conductance C11·kL [m³/(s·Pa)].
    pub leak_m3_per_s_pa: f64,
    /// Flow-over conductance C12·kL [m³/(s·Pa)].
    pub flow_over_m3_per_s_pa: f64,
    /// Inactive volume V10 [m³].
    pub inactive_volume_m3: f64,
}

impl Pump {
    /// Geometric feed Q10 at ripple factor `r` [m³/s].
    pub fn geometric_feed(&self, r: f64) -> f64 {
        self.displacement_m3_per_rad * self.shaft_speed_rad_s * self.control * r
    }
    /// Leakage Q11 to the drain at p0' [m³/s].
    pub fn leakage(&self, p1_pa: f64, drain_pa: f64) -> f64 {
        self.leak_m3_per_s_pa * (p1_pa - drain_pa)
    }
    /// Flow-over Q12 to the suction at p0 [m³/s].
    pub fn flow_over(&self, p1_pa: f64, suction_pa: f64) -> f64 {
        self.flow_over_m3_per_s_pa * (p1_pa - suction_pa)
    }
    /// Compression/deformation flow Q14 [m³/s].
    pub fn compression_flow(&self, dp_pa: f64, modulus_pa: f64) -> f64 {
        self.c1_m3 * self.shaft_speed_rad_s / modulus_pa * dp_pa
    }
    /// The pump's share of the compressed volume, (V1 + V10)/2 [m³].
    pub fn node_volume_m3(&self) -> f64 {
        0.5 * (std::f64::consts::TAU * self.displacement_m3_per_rad + self.inactive_volume_m3)
    }
}

/// The kind `pump`: a flow source with the feed ripple of eq. (11).
pub(crate) static KIND: Kind = Kind {
    name: "pump",
    summary: "a fixed-displacement pump: its geometric feed with the ripple of eq. (11), less its leakage",
    ports: &["in", "out"],
    rows: &[
        Row::element(
            "feed_lpm",
            LITRE_PER_MIN,
            100.0,
            positive(10_000.0),
            "Q10",
            "feed",
            "Geometric feed at the pump's speed.",
        )
        .with_knob(10.0, 300.0),
        Row::element(
            "leakage_lpm_per_mpa",
            LPM_PER_MPA,
            0.05,
            closed(0.0, 1e3),
            "CL",
            "leakage",
            "Leakage from outlet back to inlet per MPa of pressure rise.",
        ),
        Row::element(
            "ripple_depth",
            NUMBER,
            0.0,
            closed(0.0, 1.0),
            "k",
            "ripple depth",
            "Depth of the feed ripple of eq. (11): 0 a constant feed, 1 the full ripple.",
        )
        .with_knob(0.0, 1.0),
        Row::element(
            "ripple_rad_s",
            RAD_PER_S,
            125.0,
            positive(1e5),
            "Ωf",
            "ripple",
            "Angular frequency of the ripple's half-sines.",
        ),
        Row::element(
            "ripple_shift_s",
            SECOND,
            0.05,
            closed(0.0, 10.0),
            "τ",
            "shift",
            "Shift between the ripple's two half-sines.",
        ),
        Row::element(
            "compression_cm3",
            CM3,
            0.0,
            closed(0.0, 1e6),
            "C1",
            "compression",
            "Compression and deformation coefficient: a loss C1·ω1/E·Δp, as eq. (4)'s Q14.",
        ),
        Row::element(
            "shaft_speed_rad_s",
            RAD_PER_S,
            125.0,
            positive(1e5),
            "ω1",
            "shaft speed",
            "The pump shaft's speed: it scales the compression loss.",
        ),
        Row::element(
            "volume_cm3",
            CM3,
            0.0,
            closed(0.0, 1e6),
            "(V1 + V10)/2",
            "volume",
            "The pump's own volume compressed at its outlet's pressure.",
        ),
    ],
    choices: &[],
    source: true,
    build: |v| {
        Ok(Box::new(PumpElement {
            feed_m3_s: v.si("feed_lpm"),
            leak_m3_per_s_pa: v.si("leakage_lpm_per_mpa"),
            compression_m3_per_rad: v.si("compression_cm3") * v.si("shaft_speed_rad_s"),
            volume_m3: v.si("volume_cm3"),
            rippled: v.si("ripple_depth") > 0.0,
            ripple: FeedRipple::new(
                v.si("ripple_depth"),
                v.si("ripple_rad_s"),
                v.si("ripple_shift_s"),
            ),
        }))
    },
};

/// The pump as a circuit's element, in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PumpElement {
    /// Geometric feed Q10 [m³/s].
    pub feed_m3_s: f64,
    /// Leakage CL [m³/(s·Pa)].
    pub leak_m3_per_s_pa: f64,
    /// C1·ω1 [m³/s]: the compression loss is this over E, times Δp.
    pub compression_m3_per_rad: f64,
    /// The volume it adds to its outlet's node [m³].
    pub volume_m3: f64,
    /// Whether the feed ripples (its depth above zero): the feed is then a law of time.
    pub rippled: bool,
    /// The ripple factor r(t) of eq. (11) the feed Q10 is multiplied by.
    pub ripple: FeedRipple,
}

impl Element for PumpElement {
    fn time_dependent(&self) -> bool {
        self.rippled
    }

    fn compliance(&self, ctx: &Ctx, _: u8, p: &[f64], _: &[f64], c: &mut [f64]) {
        // Most circuits give it no volume of its own: no modulus to evaluate then.
        if self.volume_m3 > 0.0 {
            c[1] = self.volume_m3 / ctx.fluid.bulk_modulus_pa(p[1]);
        }
    }

    fn eval(&self, ctx: &Ctx, _: u8, t: f64, p: &[f64], _: &[f64], q: &mut [f64], _: &mut [f64]) {
        let dp = p[1] - p[0];
        let mut delivery = self.feed_m3_s * self.ripple.factor(t) - self.leak_m3_per_s_pa * dp;
        if self.compression_m3_per_rad > 0.0 {
            delivery -= self.compression_m3_per_rad / ctx.fluid.bulk_modulus_pa(p[1]) * dp;
        }
        q[0] = delivery;
        q[1] = -delivery;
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
        let dp = p[1] - p[0];
        let (mut d_in, mut d_out) = (self.leak_m3_per_s_pa, -self.leak_m3_per_s_pa);
        if self.compression_m3_per_rad > 0.0 {
            let (e, slope) = ctx.fluid.bulk_modulus_and_slope(p[1]);
            let c = self.compression_m3_per_rad;
            d_in += c / e;
            d_out += -c / e + c * dp * slope / (e * e);
        }
        out(0, 0, d_in);
        out(0, 1, d_out);
        out(1, 0, -d_in);
        out(1, 1, -d_out);
        true
    }

    fn compliance_partials(
        &self,
        ctx: &Ctx,
        _: u8,
        p: &[f64],
        _: &[f64],
        out: &mut dyn FnMut(usize, usize, f64),
    ) {
        if self.volume_m3 > 0.0 {
            out(1, 1, volume_compliance_slope(ctx, self.volume_m3, p[1]));
        }
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.ripple.next_kink(t)
    }
}
