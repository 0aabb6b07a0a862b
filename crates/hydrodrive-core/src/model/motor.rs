//! The planetary hydraulic motor (PRG-22): its flows, eqs. (2)/(4), and its torque, eq. (7).
//!
//! ```text
//! Q20 = V2/(2π) · ω2                     geometric flow
//! Q21 = C21 · kL · (p1 − p0')            leakage to the case (drain)
//! Q22 = C22 · kL · (p1 − p2)             cross-port flow-over
//! Q24 = C2 · |ω2| / E · (p1 − p2)        compression/deformation flow, C2 a volume
//! M2  = V2/(2π) · ηm · (p1 − p2)         shaft torque
//! ```
//!
//! Q24 takes |ω2| so that a shaft driven backwards by an active load still loses, not gains,
//! fluid to compression (the paper writes ω2; the two agree for ω2 ≥ 0). The motor's cavity
//! (V2 + V20)/2 is part of the compressed volume. The shaft's motion and the load are in
//! load.rs and the pressure node in mod.rs.
//!
//! Discontinuities: none here; the shaft at rest is a mode of the load (load.rs).

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motor {
    /// Displacement V2/(2π) [m³/rad].
    pub displacement_m3_per_rad: f64,
    /// Inactive volume V20 [m³].
    pub inactive_volume_m3: f64,
    /// Compression coefficient C2 [m³].
    pub c2_m3: f64,
    /// Case leakage conductance C21·kL [m³/(s·Pa)].
    pub leak_m3_per_s_pa: f64,
    /// Cross-port conductance C22·kL [m³/(s·Pa)].
    pub flow_over_m3_per_s_pa: f64,
    /// Mechanical efficiency ηm.
    pub mech_efficiency: f64,
    /// Inertia of the rotating masses J [kg·m²].
    pub inertia_kg_m2: f64,
}

impl Motor {
    /// Geometric flow Q20 [m³/s].
    pub fn geometric_flow(&self, omega2: f64) -> f64 {
        self.displacement_m3_per_rad * omega2
    }
    /// Case leakage Q21 [m³/s].
    pub fn leakage(&self, p1_pa: f64, drain_pa: f64) -> f64 {
        self.leak_m3_per_s_pa * (p1_pa - drain_pa)
    }
    /// Cross-port flow-over Q22 [m³/s].
    pub fn flow_over(&self, dp_pa: f64) -> f64 {
        self.flow_over_m3_per_s_pa * dp_pa
    }
    /// Compression/deformation flow Q24 [m³/s].
    pub fn compression_flow(&self, omega2: f64, dp_pa: f64, modulus_pa: f64) -> f64 {
        self.c2_m3 * omega2.abs() / modulus_pa * dp_pa
    }
    /// Shaft torque M2 [N·m].
    pub fn torque(&self, dp_pa: f64) -> f64 {
        self.displacement_m3_per_rad * self.mech_efficiency * dp_pa
    }
    /// The motor's share of the compressed volume, (V2 + V20)/2 [m³].
    pub fn node_volume_m3(&self) -> f64 {
        0.5 * (std::f64::consts::TAU * self.displacement_m3_per_rad + self.inactive_volume_m3)
    }
}
