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
