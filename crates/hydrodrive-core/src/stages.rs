//! The four stages of a start (section 6 of the paper), computed from a finished trace.
//!
//! 1. start → `t_open_peak`, the first maximum of the valve opening h = max(0, x − xz): the
//!    drive accelerates and the valve actuates;
//! 2. → `t_close`, the first time after which the valve stays shut (Q3 < 0.5 l/min) for at least
//!    0.1 s or to the end of the run;
//! 3. → `t_steady`, the first time after which n2 stays within ±2 % of its mean over the last
//!    10 % of the run (the band is at least ±0.5 rpm, so a shaft at rest has one);
//! 4. steady operation.
//!
//! t_close is interpolated linearly between the two samples around the threshold, so it moves
//! smoothly with the parameters rather than in steps of the sample interval.
//!
//! A boundary that the run never reaches is `None`, and every later stage is then empty. A
//! valve that never opens makes stage 1 empty (`t_open_peak` = 0).

use crate::trace::{FINAL_LEVEL_FRACTION, M3_S_TO_LPM, Trace};

/// Valve flow below which the valve counts as shut [l/min].
pub const SHUT_LPM: f64 = 0.5;
/// How long it must stay shut [s].
pub const SHUT_HOLD_S: f64 = 0.1;
/// Speed band around the final mean that counts as steady, as a fraction of the mean.
pub const STEADY_BAND: f64 = 0.02;
/// The narrowest the band may be, so that a shaft at rest has one [rpm].
pub const STEADY_BAND_MIN_RPM: f64 = 0.5;

/// The ends of the first three stages of a start; `None` for one the run never reaches.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Stages {
    /// End of stage 1 [s].
    pub t_open_peak_s: Option<f64>,
    /// End of stage 2 [s].
    pub t_close_s: Option<f64>,
    /// End of stage 3 [s].
    pub t_steady_s: Option<f64>,
}

impl Stages {
    /// Finds the boundaries in `trace`; `overlap_m` is the valve's xz.
    pub fn from_trace(trace: &Trace, overlap_m: f64) -> Self {
        let n = trace.len();
        if n < 2 {
            return Self::default();
        }
        let h: Vec<f64> = trace
            .valve_x_m
            .iter()
            .map(|x| (x - overlap_m).max(0.0))
            .collect();
        let i1 = match (0..n - 1).find(|&i| h[i] > 0.0 && h[i + 1] < h[i]) {
            Some(i) => i,
            None if h.iter().all(|&v| v <= 0.0) => 0,
            None => n - 1, // still opening at the end of the run
        };
        let t1 = trace.t_s[i1];
        let t_close = {
            let shut_lpm = |i: usize| trace.q3_m3_s[i].abs() * M3_S_TO_LPM;
            let mut start: Option<usize> = None;
            let mut found = None;
            for i in i1..n {
                if shut_lpm(i) < SHUT_LPM {
                    let s = *start.get_or_insert(i);
                    if trace.t_s[i] - trace.t_s[s] >= SHUT_HOLD_S - 1e-9 || i == n - 1 {
                        found = Some(s);
                        break;
                    }
                } else {
                    start = None;
                }
            }
            // Between samples, the crossing of the threshold by linear interpolation.
            found.map(|s| {
                if s == 0 || s <= i1 {
                    return trace.t_s[s];
                }
                let (qa, qb) = (shut_lpm(s - 1), shut_lpm(s));
                let frac = ((qa - SHUT_LPM) / (qa - qb)).clamp(0.0, 1.0);
                trace.t_s[s - 1] + frac * (trace.t_s[s] - trace.t_s[s - 1])
            })
        };
        let t_steady = t_close.and_then(|tc| {
            let tail: Vec<f64> = trace
                .tail_rows(FINAL_LEVEL_FRACTION)
                .map(|i| trace.n2_rpm(i))
                .collect();
            let mean = tail.iter().sum::<f64>() / tail.len().max(1) as f64;
            let band = (STEADY_BAND * mean.abs()).max(STEADY_BAND_MIN_RPM);
            // The last sample outside the band; steady starts at the one after it.
            let last_out = (0..n)
                .rev()
                .find(|&i| (trace.n2_rpm(i) - mean).abs() > band);
            let i_steady = last_out.map_or(0, |i| i + 1);
            (i_steady < n).then(|| trace.t_s[i_steady].max(tc))
        });
        Self {
            t_open_peak_s: Some(t1),
            t_close_s: t_close,
            t_steady_s: t_steady,
        }
    }

    /// The stage (1-4) that time `t_s` is in.
    pub fn stage_at(&self, t_s: f64) -> u8 {
        let before = |b: Option<f64>| b.is_none_or(|tb| t_s < tb);
        if before(self.t_open_peak_s) {
            1
        } else if before(self.t_close_s) {
            2
        } else if before(self.t_steady_s) {
            3
        } else {
            4
        }
    }
}
