//! sin and cos together for the time laws' phases (feed.rs, load.rs).
//!
//! ```text
//! x = n·π/2 + r,   |r| ≲ π/4,   n = rint(x·2/π)          Cody–Waite: π/2 in 33-bit pieces
//! sin r ≈ r + r³·S(r²),   cos r ≈ 1 − r²/2 + r⁴·C(r²)      minimax, degree 13 and 14
//! (sin x, cos x) = the pair rotated by n quarter turns
//! ```
//!
//! The phases are Ω·t with t a few seconds and Ω some hundreds of rad/s, so |x| stays far below
//! 2^20·π/2 (1.6e6), where π/2 split in 33-bit pieces reduces exactly enough: n·(π/2)₁ is exact
//! for |n| < 2^20, and a second and third piece are subtracted only when x lies so close to a
//! multiple of π/2 that the first leaves too few bits. Larger or non-finite arguments go to
//! `libm::sincos`. The polynomials are fdlibm's minimax kernels (those of musl and of the `libm`
//! crate), within 1 ulp; the reduction is fdlibm's medium case, so the pair agrees with
//! `libm::sincos` to the last bit or one ulp off (the test below). What this saves over
//! `libm::sincos` (121 instructions a pair) is its general-purpose dispatch: the size ladder
//! before the reduction, the saturating conversion of n, the call, and r² taken once for both
//! polynomials: about 90 instructions out of line. Inlined into the two laws, it takes the
//! start-up of `paper-160-operating` from 34.1 M instructions to 32.1 M (callgrind,
//! `examples/startup.rs`).

/// 2/π rounded to 53 bits.
const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
/// 1.5·2^52: adding and subtracting it rounds a double below 2^51 to the nearest integer.
const ROUND_TO_INT: f64 = 6_755_399_441_055_744.0;
/// π/2 in three 33-bit pieces, each with the rest of π/2 after it to 53 bits: (π/2)₁ + t₁ is π/2
/// to 86 bits, (π/2)₁ + (π/2)₂ + t₂ to 119, the three pieces and t₃ to 152.
const PIO2_1: f64 = f64::from_bits(0x3ff9_21fb_5440_0000);
const PIO2_1T: f64 = f64::from_bits(0x3dd0_b461_1a62_6331);
const PIO2_2: f64 = f64::from_bits(0x3dd0_b461_1a60_0000);
const PIO2_2T: f64 = f64::from_bits(0x3ba3_198a_2e03_7073);
const PIO2_3: f64 = f64::from_bits(0x3ba3_198a_2e00_0000);
const PIO2_3T: f64 = f64::from_bits(0x397b_839a_2520_49c1);
/// The high word of 2^20·π/2: at and above it (and for Inf and NaN) the reduction by pieces is
/// no longer exact, and `libm::sincos` is asked instead.
const REDUCED_LIMIT_HIGH_WORD: u32 = 0x4139_21fb;

/// sin r ≈ r + S1·r³ + … + S6·r¹³ on |r| ≤ π/4 (fdlibm's minimax coefficients).
const S1: f64 = f64::from_bits(0xbfc5_5555_5555_5549);
const S2: f64 = f64::from_bits(0x3f81_1111_1110_f8a6);
const S3: f64 = f64::from_bits(0xbf2a_01a0_19c1_61d5);
const S4: f64 = f64::from_bits(0x3ec7_1de3_57b1_fe7d);
const S5: f64 = f64::from_bits(0xbe5a_e5e6_8a2b_9ceb);
const S6: f64 = f64::from_bits(0x3de5_d93a_5acf_d57c);
/// cos r ≈ 1 − r²/2 + C1·r⁴ + … + C6·r¹⁴ on |r| ≤ π/4 (fdlibm's minimax coefficients).
const C1: f64 = f64::from_bits(0x3fa5_5555_5555_554c);
const C2: f64 = f64::from_bits(0xbf56_c16c_16c1_5177);
const C3: f64 = f64::from_bits(0x3efa_01a0_19cb_1590);
const C4: f64 = f64::from_bits(0xbe92_7e4f_809c_52ad);
const C5: f64 = f64::from_bits(0x3e21_ee9e_bdb4_b1c4);
const C6: f64 = f64::from_bits(0xbda8_fae9_be88_38d4);

/// (sin x, cos x), within 1 ulp (of `libm::sincos` and so of the exact values). Always
/// inlined: a call costs the laws 0.8 M instructions a start-up more (the spills around it).
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let high = (x.to_bits() >> 32) as u32 & 0x7fff_ffff;
    if high >= REDUCED_LIMIT_HIGH_WORD {
        return far(x);
    }
    let (n, r, r_tail) = reduce(x, high);
    let (s, c) = kernels(r, r_tail);
    match n & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// The arguments the reduction by pieces does not cover.
#[cold]
fn far(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// x = n·π/2 + (r + r_tail), |r| ≲ π/4, r + r_tail to at least 85 bits beyond its own leading
/// bit; `high` is the high word of |x|.
#[inline]
fn reduce(x: f64, high: u32) -> (i32, f64, f64) {
    let exponent = |v: f64| ((v.to_bits() >> 52) & 0x7ff) as i32;
    let shifted = x * FRAC_2_PI + ROUND_TO_INT;
    let n_f = shifted - ROUND_TO_INT;
    // n in two's complement is the low word of the shifted sum (its unit in the last place is
    // 1): cheaper than the saturating `n_f as i32`.
    let n = shifted.to_bits() as i32;
    // n_f·(π/2)₁ is exact (|n| < 2^20, 33 bits of π/2), and so is x minus it.
    let mut r = x - n_f * PIO2_1;
    let mut w = n_f * PIO2_1T;
    let mut head = r - w;
    // Bits lost to cancellation: more than 16 leave fewer than 85 − 16 of the remainder good.
    let x_exponent = (high >> 20) as i32;
    if x_exponent - exponent(head) > 16 {
        let t = r;
        w = n_f * PIO2_2;
        r = t - w;
        w = n_f * PIO2_2T - ((t - r) - w);
        head = r - w;
        if x_exponent - exponent(head) > 49 {
            let t = r;
            w = n_f * PIO2_3;
            r = t - w;
            w = n_f * PIO2_3T - ((t - r) - w);
            head = r - w;
        }
    }
    (n, head, (r - head) - w)
}

/// (sin, cos) of r + r_tail on |r| ≲ π/4, the tail entering to first order (sin: + r_tail·cos r
/// ≈ r_tail·(1 − r²/2), cos: − r·r_tail); r² is shared.
#[inline]
fn kernels(r: f64, r_tail: f64) -> (f64, f64) {
    let z = r * r;
    let z2 = z * z;
    let sin_rest = S2 + z * (S3 + z * S4) + z * z2 * (S5 + z * S6);
    let r3 = z * r;
    let sin = r - ((z * (0.5 * r_tail - r3 * sin_rest) - r_tail) - r3 * S1);
    let cos_rest = z * (C1 + z * (C2 + z * C3)) + z2 * z2 * (C4 + z * (C5 + z * C6));
    let half_z = 0.5 * z;
    let one_minus = 1.0 - half_z;
    // 1 − z/2 rounded, plus what its rounding lost, plus the rest.
    let cos = one_minus + (((1.0 - one_minus) - half_z) + (z * cos_rest - r * r_tail));
    (sin, cos)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// |got − want| in units of the last place of `want`.
    fn ulps(got: f64, want: f64) -> f64 {
        let a = want.abs();
        let ulp = f64::from_bits(a.to_bits() + 1) - a;
        (got - want).abs() / ulp
    }

    /// Against `libm::sincos` on the phases the laws see (|x| up to 1e4: Ω up to hundreds of
    /// rad/s over seconds), on a uniform spread, on the products Ω·t the solver forms, on both
    /// sides of every multiple of π/2 up to 1e4 (where the reduction cancels), and past the
    /// range (where it is libm's own).
    #[test]
    fn within_one_ulp_of_libm() {
        let mut args: Vec<f64> = Vec::new();
        // A uniform spread over ±1e4 (a fixed linear congruential sequence).
        let mut state: u64 = 0x2545_f491_4f6c_dd1d;
        for _ in 0..400_000 {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            args.push((2.0 * u - 1.0) * 1e4);
        }
        // Ω·t on a 10 µs grid over 3 s, for the feed's and the load's frequencies.
        for omega in [125.0, std::f64::consts::TAU * 2.0, 314.159, 600.0] {
            args.extend((0..300_000).map(|i| omega * (i as f64 * 1e-5)));
        }
        // Neighbours of n·π/2, to ±8 ulps.
        for n in 1..=6_400 {
            let m = n as f64 * std::f64::consts::FRAC_PI_2;
            let mut below = m;
            let mut above = m;
            args.push(m);
            for _ in 0..8 {
                below = below.next_down();
                above = above.next_up();
                args.extend([below, above, -below, -above]);
            }
        }
        // Small, and beyond the reduced range.
        args.extend([
            0.0, -0.0, 1e-300, 1e-9, 0.5, 0.785, 0.786, -0.786, 2e6, -3e7, 1e300,
        ]);
        let (mut worst_sin, mut worst_cos, mut differ) = (0.0f64, 0.0f64, 0usize);
        for &x in &args {
            let (s, c) = sin_cos(x);
            let (ls, lc) = libm::sincos(x);
            let (es, ec) = (ulps(s, ls), ulps(c, lc));
            if es > worst_sin {
                worst_sin = es;
            }
            if ec > worst_cos {
                worst_cos = ec;
            }
            if s.to_bits() != ls.to_bits() || c.to_bits() != lc.to_bits() {
                differ += 1;
            }
        }
        eprintln!(
            "sin_cos against libm::sincos over {} arguments: sin within {worst_sin} ulp, cos \
             within {worst_cos} ulp, {differ} pairs not bit-identical",
            args.len()
        );
        assert!(worst_sin <= 1.0, "sin off by {worst_sin} ulp");
        assert!(worst_cos <= 1.0, "cos off by {worst_cos} ulp");
    }

    #[test]
    fn non_finite_arguments_give_nan() {
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan(), "{x}: {s} {c}");
        }
    }
}
