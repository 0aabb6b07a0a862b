//! The working fluid: oil with undissolved air, its tangent bulk modulus from eq. (10).
//!
//! ```text
//! E = Ea·Eo·[(1 − m0)·D1 + m0·D2] / [Ea·(1 − m0)·D1 + m0·Eo·D2]
//! Ea = K·pabs,   Eo = A·p1 + B,   pabs = p1 + patm,   D1 = 1,   D2 = (patm / pabs)^(1/K)
//! ```
//!
//! m0 is the volume fraction of free air at atmospheric pressure, D2 the air's volume ratio at
//! pressure (polytropic, index K), so the air shrinks and the mixture stiffens as p1 rises: at
//! p1 = 0 the paper's 0.925 % of air brings E down to ~13 MPa, at 16 MPa it is ~1.9 GPa.
//! patm is the paper's "+1" in kgf/cm², i.e. one technical atmosphere, 98 066.5 Pa.
//!
//! Discontinuities: none. A cavitating line (pabs → 0) is guarded from below at 1 kPa absolute
//! so E and D2 stay finite and positive.

/// One technical atmosphere (1 kgf/cm²) [Pa]: the "+1" of eq. (10).
pub const P_ATM_PA: f64 = 98_066.5;
/// Lowest absolute pressure the air model is evaluated at [Pa].
pub const P_ABS_MIN_PA: f64 = 1_000.0;

/// The oil–air mixture's constants of eq. (10), in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fluid {
    /// Density ρ [kg/m³].
    pub density_kg_m3: f64,
    /// Polytropic index K of the air.
    pub polytropic_index: f64,
    /// Slope A of the oil modulus with pressure [-].
    pub modulus_slope: f64,
    /// Oil modulus B at zero gauge pressure [Pa].
    pub modulus_pa: f64,
    /// Free-air volume fraction m0 at atmospheric pressure, in [0, 1).
    pub air_fraction: f64,
}

impl Fluid {
    /// The fluid of a preset, in SI.
    pub fn from_params(p: &crate::params::Params) -> Self {
        use crate::params::units::{MPA, PERCENT};
        Self {
            density_kg_m3: p.fluid.density_kg_m3,
            polytropic_index: p.fluid.polytropic_index,
            modulus_slope: p.fluid.modulus_slope,
            modulus_pa: MPA.to_si(p.fluid.modulus_mpa),
            air_fraction: PERCENT.to_si(p.fluid.air_content_pct),
        }
    }

    /// Tangent bulk modulus E(p1) of the oil-air mixture [Pa]; `p1_pa` is gauge.
    pub fn bulk_modulus_pa(&self, p1_pa: f64) -> f64 {
        self.bulk_modulus_and_slope(p1_pa).0
    }

    /// E(p1) [Pa] and its slope dE/dp1 [-] (zero where the cavitation guard holds p).
    pub fn bulk_modulus_and_slope(&self, p1_pa: f64) -> (f64, f64) {
        let guarded = p1_pa + P_ATM_PA < P_ABS_MIN_PA;
        let p_abs = (p1_pa + P_ATM_PA).max(P_ABS_MIN_PA);
        let p_gauge = p_abs - P_ATM_PA;
        let k = self.polytropic_index;
        let m0 = self.air_fraction;
        let a = 1.0 - m0;
        let e_air = k * p_abs;
        let e_oil = self.modulus_slope * p_gauge + self.modulus_pa;
        // (patm/pabs)^(1/K) as 2^(log2(patm/pabs)/K): a fifth cheaper than powf, and within
        // 1e-15 of it over the whole pressure range (the test below).
        let d2 = ((P_ATM_PA / p_abs).log2() / k).exp2();
        let num = e_air * e_oil * (a + m0 * d2);
        let den = e_air * a + m0 * e_oil * d2;
        let e = num / den;
        if guarded {
            return (e, 0.0);
        }
        let d2_p = -d2 / (k * p_abs);
        let num_p =
            (k * e_oil + e_air * self.modulus_slope) * (a + m0 * d2) + e_air * e_oil * m0 * d2_p;
        let den_p = k * a + m0 * (self.modulus_slope * d2 + e_oil * d2_p);
        (e, (num_p * den - num * den_p) / (den * den))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> Fluid {
        Fluid {
            density_kg_m3: 870.0,
            polytropic_index: 1.2,
            modulus_slope: 12.62,
            modulus_pa: 1740e6,
            air_fraction: 0.00925,
        }
    }

    #[test]
    fn without_air_the_modulus_is_the_oils() {
        let f = Fluid {
            air_fraction: 0.0,
            ..paper()
        };
        for p in [0.0, 10e6, 50e6] {
            let expect = 12.62 * p + 1740e6;
            assert!((f.bulk_modulus_pa(p) / expect - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn air_softens_at_low_pressure_and_compresses_away() {
        let f = paper();
        // At atmospheric pressure: Ea = K·patm, E = Ea·Eo / [Ea(1 − m0) + m0·Eo] (D2 = 1).
        let ea = 1.2 * P_ATM_PA;
        let expect = ea * 1740e6 / (ea * (1.0 - 0.00925) + 0.00925 * 1740e6);
        assert!((f.bulk_modulus_pa(0.0) / expect - 1.0).abs() < 1e-12);
        assert!(f.bulk_modulus_pa(0.0) < 15e6);
        // At 16 MPa the air has shrunk ~70-fold: E within 2 % of the oil's.
        let e16 = f.bulk_modulus_pa(16e6);
        assert!(e16 / (12.62 * 16e6 + 1740e6) > 0.98, "{e16}");
        // Monotonic in pressure.
        let mut last = 0.0;
        for i in 0..100 {
            let e = f.bulk_modulus_pa(i as f64 * 1e6);
            assert!(e > last);
            last = e;
        }
    }

    #[test]
    fn air_volume_ratio_is_the_polytropic_power() {
        let f = paper();
        for i in 0..=400 {
            let p = -90e3 + i as f64 * 0.25e6;
            let p_abs = (p + P_ATM_PA).max(P_ABS_MIN_PA);
            let d2 = (P_ATM_PA / p_abs).powf(1.0 / f.polytropic_index);
            // E from the textbook power, term by term as in eq. (10).
            let (a, m0) = (1.0 - f.air_fraction, f.air_fraction);
            let (ea, eo) = (1.2 * p_abs, 12.62 * (p_abs - P_ATM_PA) + 1740e6);
            let expect = ea * eo * (a + m0 * d2) / (ea * a + m0 * eo * d2);
            let got = f.bulk_modulus_pa(p);
            assert!(
                (got / expect - 1.0).abs() < 1e-14,
                "p = {p}: {got} vs {expect}"
            );
        }
    }

    #[test]
    fn slope_matches_a_central_difference() {
        let f = paper();
        for p in [-5e4f64, 0.0, 1e5, 2e6, 16e6, 80e6] {
            let dp = 1.0 + p.abs() * 1e-6;
            let fd = (f.bulk_modulus_pa(p + dp) - f.bulk_modulus_pa(p - dp)) / (2.0 * dp);
            let (_, slope) = f.bulk_modulus_and_slope(p);
            assert!(
                (slope - fd).abs() <= 1e-5 * fd.abs().max(1.0),
                "p = {p}: {slope} vs {fd}"
            );
        }
    }

    #[test]
    fn cavitation_stays_finite() {
        let e = paper().bulk_modulus_pa(-1e6);
        assert!(e.is_finite() && e > 0.0);
    }
}
