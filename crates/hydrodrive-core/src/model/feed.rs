//! The pump's feed ripple, eq. (11), blended by a depth k.
//!
//! ```text
//! r(t) = (1 − k) + k · (π/4) · ( |sin Ωf·t| + |sin Ωf·(t − τ)| )
//! ```
//!
//! Two rectified half-sinusoids shifted by τ; π/4 keeps the mean of r at 1 so the mean feed is
//! Q10 whatever k. k = 0 is the paper's constant feed ("ideal conditions"), k = 1 eq. (11) in full.
//!
//! Discontinuities: r has a kink wherever either sine crosses zero, at t = nπ/Ωf and
//! t = τ + nπ/Ωf. These are breakpoints: the solver steps onto each one exactly.

use super::trig;
use std::f64::consts::PI;

/// The ripple factor r(t) of eq. (11), by which the geometric feed Q10 is multiplied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeedRipple {
    /// Depth k ∈ [0, 1].
    depth: f64,
    /// Angular frequency Ωf [rad/s].
    omega_rad_s: f64,
    /// Shift τ [s].
    shift_s: f64,
    /// (sin Ωf·τ, cos Ωf·τ), so each evaluation needs one sin/cos pair.
    shift_sin_cos: (f64, f64),
}

impl FeedRipple {
    /// The ripple of depth k, angular frequency Ωf [rad/s] and shift τ [s].
    pub fn new(depth: f64, omega_rad_s: f64, shift_s: f64) -> Self {
        Self {
            depth,
            omega_rad_s,
            shift_s,
            shift_sin_cos: (omega_rad_s * shift_s).sin_cos(),
        }
    }

    /// The ripple depth k, 0 … 1.
    pub fn depth(&self) -> f64 {
        self.depth
    }

    /// The ripple factor r(t), mean 1.
    pub fn factor(&self, t_s: f64) -> f64 {
        self.factor_and_rate(t_s).0
    }

    /// dr/dt [1/s], taken from the right at a kink (where the solver starts its steps).
    pub fn rate(&self, t_s: f64) -> f64 {
        self.factor_and_rate(t_s).1
    }

    /// r(t) and dr/dt [1/s] together, from one sin/cos pair: the second sine by
    /// sin(a − b) = sin a cos b − cos a sin b, its cosine by cos(a − b) = cos a cos b + sin a sin b.
    /// The rate is taken from the right at a kink (where the solver starts its steps).
    ///
    /// The pair is [`trig::sin_cos`], within 1 ulp of `libm::sincos` at about half its
    /// instructions (its reduction is for the phases a law sees, not any double): the solver
    /// asks for the feed some seven times a step.
    pub fn factor_and_rate(&self, t_s: f64) -> (f64, f64) {
        if self.depth <= 0.0 {
            return (1.0, 0.0);
        }
        let w = self.omega_rad_s;
        let (s1, c1) = trig::sin_cos(w * t_s);
        let (sb, cb) = self.shift_sin_cos;
        let (s2, c2) = (s1 * cb - c1 * sb, c1 * cb + s1 * sb);
        // d|sin φ|/dt = sign(sin φ)·cos φ·Ωf, with the sign of cos φ at a zero of sin φ.
        let half_rate = |s: f64, c: f64| {
            let sign = if s.abs() > 1e-9 {
                s.signum()
            } else {
                c.signum()
            };
            sign * c * w
        };
        let k = self.depth * (PI / 4.0);
        (
            (1.0 - self.depth) + k * (s1.abs() + s2.abs()),
            k * (half_rate(s1, c1) + half_rate(s2, c2)),
        )
    }

    /// The first kink of r strictly after `t_s`.
    pub fn next_kink(&self, t_s: f64) -> Option<f64> {
        if self.depth <= 0.0 {
            return None;
        }
        let period = PI / self.omega_rad_s;
        let next_after = |offset: f64| {
            let n = ((t_s - offset) / period).floor() + 1.0;
            let mut tk = offset + n * period;
            // Guard against landing on t itself through rounding.
            if tk <= t_s * (1.0 + 4.0 * f64::EPSILON) + f64::MIN_POSITIVE {
                tk += period;
            }
            tk
        };
        Some(next_after(0.0).min(next_after(self.shift_s)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_factor_is_one() {
        let f = FeedRipple::new(1.0, 125.0, 0.05);
        let n = 200_000;
        let t_end = 100.0 * PI / 125.0;
        let mean: f64 = (0..n)
            .map(|i| f.factor((i as f64 + 0.5) * t_end / n as f64))
            .sum::<f64>()
            / n as f64;
        assert!((mean - 1.0).abs() < 1e-6, "{mean}");
    }

    #[test]
    fn rate_is_the_right_derivative() {
        let f = FeedRipple::new(0.7, 125.0, 0.05);
        for t in [0.0, 0.0123, 0.05, PI / 125.0, 0.3] {
            let dt = 1e-7;
            let fd = (f.factor(t + dt) - f.factor(t)) / dt;
            assert!(
                (f.rate(t) - fd).abs() < 1e-3 * fd.abs().max(1.0),
                "t = {t}: {} vs {fd}",
                f.rate(t)
            );
        }
    }

    #[test]
    fn kinks_are_the_zeros_of_both_sines() {
        let f = FeedRipple::new(0.4, 125.0, 0.05);
        let mut t = 0.0;
        for _ in 0..20 {
            let tk = f.next_kink(t).expect("kinks");
            assert!(tk > t);
            let s1 = (125.0 * tk).sin().abs();
            let s2 = (125.0 * (tk - 0.05)).sin().abs();
            assert!(s1.min(s2) < 1e-9, "t = {tk}: {s1} {s2}");
            t = tk;
        }
        assert!(FeedRipple::new(0.0, 125.0, 0.05).next_kink(0.0).is_none());
    }
}
