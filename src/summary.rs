//! The key figures of a run, in engineering units: what `hydrodrive run` prints, what
//! `--json` writes and what the reproduction table compares with the paper.

use crate::model::stages::Stages;
use crate::sim::Simulation;
use crate::solver::Stats;
use crate::trace::{M3_S_TO_LPM, Trace};

/// The share of the run at its end that counts as "steady" for means and amplitudes: the last
/// third, i.e. the last 0.5 s of the paper's 1.5 s runs.
pub const STEADY_WINDOW_FRACTION: f64 = 1.0 / 3.0;

/// Mean and amplitude (half of max − min) of one signal over the steady window.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Steady {
    pub mean: f64,
    pub amplitude: f64,
}

#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Summary {
    pub preset: String,
    /// Simulated time reached [s].
    pub t_end_s: f64,
    pub peak_p1_mpa: f64,
    pub peak_p1_time_s: f64,
    pub stages: Stages,
    /// Start of the steady window [s].
    pub steady_from_s: f64,
    pub steady_p1_mpa: Steady,
    pub steady_m2_nm: Steady,
    pub steady_n2_rpm: Steady,
    pub steady_q2_lpm: Steady,
    pub steady_q3_lpm: Steady,
    pub peak_q3_lpm: f64,
    pub cracking_pressure_mpa: f64,
    pub samples: usize,
    pub solver: Stats,
    /// Wall time of the solve [s]; filled in by the caller that timed it.
    pub wall_time_s: f64,
}

fn steady(t: &[f64], v: impl Iterator<Item = f64>, from: f64) -> Steady {
    let mut n = 0usize;
    let (mut sum, mut lo, mut hi) = (0.0, f64::INFINITY, f64::NEG_INFINITY);
    for (ti, vi) in t.iter().zip(v) {
        if *ti >= from {
            n += 1;
            sum += vi;
            lo = lo.min(vi);
            hi = hi.max(vi);
        }
    }
    if n == 0 {
        return Steady::default();
    }
    Steady {
        mean: sum / n as f64,
        amplitude: 0.5 * (hi - lo),
    }
}

impl Summary {
    pub fn of(sim: &Simulation) -> Self {
        let tr: &Trace = sim.trace();
        let t_end = tr.t_s.last().copied().unwrap_or(0.0);
        let t0 = tr.t_s.first().copied().unwrap_or(0.0);
        let from = t_end - STEADY_WINDOW_FRACTION * (t_end - t0);
        let (peak_time, peak) = sim.peak_p1();
        Self {
            preset: sim.params().name.clone(),
            t_end_s: sim.t_s(),
            peak_p1_mpa: peak * 1e-6,
            peak_p1_time_s: peak_time,
            stages: sim.stages(),
            steady_from_s: from,
            steady_p1_mpa: steady(&tr.t_s, tr.p1_pa.iter().map(|p| p * 1e-6), from),
            steady_m2_nm: steady(&tr.t_s, tr.m2_nm.iter().copied(), from),
            steady_n2_rpm: steady(&tr.t_s, (0..tr.len()).map(|i| tr.n2_rpm(i)), from),
            steady_q2_lpm: steady(&tr.t_s, tr.q2_m3_s.iter().map(|q| q * M3_S_TO_LPM), from),
            steady_q3_lpm: steady(&tr.t_s, tr.q3_m3_s.iter().map(|q| q * M3_S_TO_LPM), from),
            peak_q3_lpm: tr
                .q3_m3_s
                .iter()
                .fold(0.0f64, |a, q| a.max(q * M3_S_TO_LPM)),
            cracking_pressure_mpa: sim.params().cracking_pressure_mpa(),
            samples: tr.len(),
            solver: sim.stats(),
            wall_time_s: 0.0,
        }
    }

    /// The summary as lines a person reads.
    pub fn to_text(&self) -> String {
        let opt =
            |v: Option<f64>| v.map_or_else(|| "not reached".to_owned(), |t| format!("{t:.4} s"));
        let s = &self.stages;
        let mut out = String::new();
        let mut line = |l: String| {
            out.push_str(&l);
            out.push('\n');
        };
        line(format!("preset            {}", self.preset));
        line(format!(
            "simulated         0 … {:.4} s, {} samples",
            self.t_end_s, self.samples
        ));
        line(format!(
            "peak p1           {:.2} MPa at t = {:.4} s",
            self.peak_p1_mpa, self.peak_p1_time_s
        ));
        line(format!(
            "cracking pressure {:.2} MPa (valve setting)",
            self.cracking_pressure_mpa
        ));
        line(format!("peak Q3           {:.1} l/min", self.peak_q3_lpm));
        line(format!(
            "stage 1 → 2       {} (first maximum of the valve opening)",
            opt(s.t_open_peak_s)
        ));
        line(format!(
            "stage 2 → 3       {} (t_close: valve shut for good)",
            opt(s.t_close_s)
        ));
        line(format!(
            "stage 3 → 4       {} (t_steady: n2 within ±2 %)",
            opt(s.t_steady_s)
        ));
        let st = |name: &str, v: &Steady, unit: &str, prec: usize| {
            format!(
                "steady {name:<10} {:.prec$} {unit} (± {:.prec$} {unit})",
                v.mean, v.amplitude
            )
        };
        line(format!(
            "steady window     from t = {:.4} s",
            self.steady_from_s
        ));
        line(st("p1", &self.steady_p1_mpa, "MPa", 2));
        line(st("M2", &self.steady_m2_nm, "N·m", 1));
        line(st("n2", &self.steady_n2_rpm, "rpm", 1));
        line(st("Q2", &self.steady_q2_lpm, "l/min", 2));
        let sv = &self.solver;
        line(format!(
            "solver            {} steps ({} rejected), {} rhs evaluations, {} Jacobians, {} events",
            sv.steps, sv.rejected, sv.rhs_evals, sv.jacobians, sv.events
        ));
        line(format!(
            "wall time         {:.2} ms",
            self.wall_time_s * 1e3
        ));
        out
    }
}
