//! The key figures of a run, in engineering units: what `hydrodrive run` prints, what
//! `--json` writes and what the reproduction table compares with the paper.

use crate::params::Params;
use crate::sim::{SimError, Simulation};
use crate::solver::Stats;
use crate::stages::Stages;
use crate::trace::{M3_S_TO_LPM, STEADY_WINDOW_FRACTION, Trace};
use std::ops::Range;

/// Mean and amplitude (half of max − min) of one signal over the steady window.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Steady {
    /// Mean over the steady window, in the signal's unit.
    pub mean: f64,
    /// Half of max − min over the steady window, in the signal's unit.
    pub amplitude: f64,
}

/// The key figures of one run, in engineering units.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Summary {
    /// The preset's name.
    pub preset: String,
    /// Simulated time reached [s].
    pub t_end_s: f64,
    /// Highest line pressure p1 since t = 0, located on the solver's steps [MPa].
    pub peak_p1_mpa: f64,
    /// When p1 peaked [s].
    pub peak_p1_time_s: f64,
    /// The ends of the start's first three stages.
    pub stages: Stages,
    /// Start of the steady window [s].
    pub steady_from_s: f64,
    /// Line pressure p1 over the steady window [MPa].
    pub steady_p1_mpa: Steady,
    /// Motor torque M2 over the steady window [N·m].
    pub steady_m2_nm: Steady,
    /// Motor speed n2 over the steady window [rpm].
    pub steady_n2_rpm: Steady,
    /// Flow into the motor Q2 over the steady window [l/min].
    pub steady_q2_lpm: Steady,
    /// Valve flow to the tank Q3 over the steady window [l/min].
    pub steady_q3_lpm: Steady,
    /// Highest sampled valve flow to the tank Q3 [l/min].
    pub peak_q3_lpm: f64,
    /// The valve's setting: the direct valve's p_crack, or where a pilot valve's main port starts
    /// to open [MPa gauge].
    pub cracking_pressure_mpa: f64,
    /// Energy each element has taken since t = 0 [kJ].
    pub energy_kj: EnergyKj,
    /// The node's volume balance since t = 0 [l].
    pub volume_balance_l: VolumeBalanceL,
    /// The drive linearised where the run ended: eigenvalues, natural frequency, damping.
    pub linearised: crate::analysis::Linearisation,
    /// Where the steady spectra of p1 and M2 peak, and the ripples that may cause it.
    pub spectrum: SpectrumPeaks,
    /// Rows in the trace.
    pub samples: usize,
    /// The solver's work since the last restart.
    pub solver: Stats,
    /// Wall time of the solve [s]; filled in by the caller that timed it.
    pub wall_time_s: f64,
}

/// [`crate::model::balance::Energies`] in kJ.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct EnergyKj {
    /// Delivered by the pump to the line, ∫p1·q1.
    pub pump: f64,
    /// Given by the motor shaft to the load and its inertia, ∫M2·ω2.
    pub motor_shaft: f64,
    /// Burnt as heat in the safety valve, ∫(p1 − p2)·Q3.
    pub valve_loss: f64,
    /// Burnt as heat in the leakages and flow-overs.
    pub leakage_loss: f64,
}

/// [`crate::model::balance::Volumes`] in litres: what the pump fed and where it went.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct VolumeBalanceL {
    /// Geometric pump feed ∫Q10 [l].
    pub pump_geometric: f64,
    /// Pump leakage, flow-over and compression flows ∫(Q11 + Q12 + Q14) [l].
    pub pump_losses: f64,
    /// Geometric motor flow ∫Q20 [l].
    pub motor_geometric: f64,
    /// Motor leakage, flow-over and compression flows ∫(Q21 + Q22 + Q24) [l].
    pub motor_losses: f64,
    /// Through the safety valve ∫Q3 [l].
    pub valve: f64,
    /// Swept by the spool ∫S·v [l].
    pub spool_swept: f64,
    /// Taken by compressing the fluid in the node, Vc·∫dp1/E [l].
    pub compression: f64,
    /// Fed minus taken: what the books miss (the solver's error).
    pub residual: f64,
    /// The solver's tolerance in the same unit.
    pub tolerance: f64,
}

/// The peaks of the steady spectra (above the first bin) [Hz].
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct SpectrumPeaks {
    /// Frequency of the p1 spectrum's highest bin [Hz].
    pub p1_peak_hz: Option<f64>,
    /// The p1 peak's amplitude [MPa]: tiny where the run holds steady and only settles.
    pub p1_peak_amplitude_mpa: Option<f64>,
    /// Frequency of the M2 spectrum's highest bin [Hz].
    pub m2_peak_hz: Option<f64>,
    /// The M2 peak's amplitude [N·m].
    pub m2_peak_amplitude_nm: Option<f64>,
    /// The spectra's resolution [Hz].
    pub resolution_hz: f64,
    /// The feed ripple's fundamental Ωf/π [Hz], if the feed ripples.
    pub feed_ripple_hz: Option<f64>,
    /// The load ripple's frequency ΩL/2π [Hz], if the load ripples.
    pub load_ripple_hz: Option<f64>,
}

/// Mean and amplitude of `value(i)` over the rows of the steady window.
fn steady(rows: Range<usize>, value: impl Fn(usize) -> f64) -> Steady {
    let mut n = 0usize;
    let (mut sum, mut lo, mut hi) = (0.0, f64::INFINITY, f64::NEG_INFINITY);
    for vi in rows.map(value) {
        n += 1;
        sum += vi;
        lo = lo.min(vi);
        hi = hi.max(vi);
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
    /// The summary of a whole run of `p`, solved (the run itself is not kept).
    pub fn run(p: Params) -> Result<Self, SimError> {
        Simulation::run(p).map(|sim| Self::of(&sim))
    }

    /// The summary of `sim` where it stands: its trace, books and stages, and the drive linearised
    /// at its last state; `wall_time_s` is left 0.
    pub fn of(sim: &Simulation) -> Self {
        let tr: &Trace = sim.trace();
        let from = tr.tail_from_s(STEADY_WINDOW_FRACTION);
        let rows = tr.steady_rows();
        let (peak_time, peak) = sim.peak_p1();
        let books = sim.ledger();
        Self {
            preset: sim.params().name.clone(),
            t_end_s: sim.t_s(),
            peak_p1_mpa: peak * 1e-6,
            peak_p1_time_s: peak_time,
            stages: sim.stages(),
            steady_from_s: from,
            steady_p1_mpa: steady(rows.clone(), |i| tr.p1_pa[i] * 1e-6),
            steady_m2_nm: steady(rows.clone(), |i| tr.m2_nm[i]),
            steady_n2_rpm: steady(rows.clone(), |i| tr.n2_rpm(i)),
            steady_q2_lpm: steady(rows.clone(), |i| tr.q2_m3_s[i] * M3_S_TO_LPM),
            steady_q3_lpm: steady(rows, |i| tr.q3_m3_s[i] * M3_S_TO_LPM),
            peak_q3_lpm: tr
                .q3_m3_s
                .iter()
                .fold(0.0f64, |a, q| a.max(q * M3_S_TO_LPM)),
            cracking_pressure_mpa: sim.params().cracking_pressure_mpa(),
            energy_kj: {
                let e = &books.energies;
                EnergyKj {
                    pump: e.pump_j * 1e-3,
                    motor_shaft: e.motor_shaft_j * 1e-3,
                    valve_loss: e.valve_loss_j * 1e-3,
                    leakage_loss: e.leakage_loss_j * 1e-3,
                }
            },
            volume_balance_l: {
                let v = &books.volumes;
                VolumeBalanceL {
                    pump_geometric: v.pump_geometric_m3 * 1e3,
                    pump_losses: v.pump_losses_m3 * 1e3,
                    motor_geometric: v.motor_geometric_m3 * 1e3,
                    motor_losses: v.motor_losses_m3 * 1e3,
                    valve: v.valve_m3 * 1e3,
                    spool_swept: v.spool_swept_m3 * 1e3,
                    compression: v.compression_m3 * 1e3,
                    residual: v.residual_m3() * 1e3,
                    tolerance: v.tolerance_m3 * 1e3,
                }
            },
            linearised: crate::analysis::linearise_now(sim),
            spectrum: {
                let sp = crate::analysis::SteadySpectra::of(sim);
                let bin = sp.p1_mpa.frequency_hz.get(1).copied().unwrap_or(0.0);
                SpectrumPeaks {
                    p1_peak_hz: sp.p1_mpa.peak(bin).map(|p| p.0),
                    p1_peak_amplitude_mpa: sp.p1_mpa.peak(bin).map(|p| p.1),
                    m2_peak_hz: sp.m2_nm.peak(bin).map(|p| p.0),
                    m2_peak_amplitude_nm: sp.m2_nm.peak(bin).map(|p| p.1),
                    resolution_hz: bin,
                    feed_ripple_hz: sp.feed_ripple_hz,
                    load_ripple_hz: sp.load_ripple_hz,
                }
            },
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
                "steady {name:<10} {} {unit} (± {:.prec$} {unit})",
                fixed(v.mean, prec),
                v.amplitude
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
        let e = &self.energy_kj;
        line(format!(
            "energy            pump {:.2} kJ → motor shaft {:.2} kJ, valve heat {:.2} kJ ({:.0} %), leakage heat {:.2} kJ",
            e.pump,
            e.motor_shaft,
            e.valve_loss,
            100.0 * e.valve_loss / e.pump.max(f64::MIN_POSITIVE),
            e.leakage_loss
        ));
        let vb = &self.volume_balance_l;
        line(format!(
            "volume balance    fed {:.4} l = motor {:.4} + valve {:.4} + losses {:.4} + compression {:.5} l; residual {:.1e} l (tolerance {:.1e} l)",
            vb.pump_geometric,
            vb.motor_geometric,
            vb.valve,
            vb.pump_losses + vb.motor_losses + vb.spool_swept,
            vb.compression,
            vb.residual,
            vb.tolerance
        ));
        let l = &self.linearised;
        if let (Some(f), Some(z)) = (l.natural_frequency_hz, l.damping_ratio) {
            line(format!(
                "natural frequency {f:.2} Hz, damping ratio {z:.3} (linearised at t = {:.4} s)",
                l.at_s
            ));
        }
        let hz = |v: Option<f64>| v.map_or_else(|| "none".to_owned(), |f| format!("{f:.1} Hz"));
        let sp = &self.spectrum;
        // A peak a billionth of the signal's level is round-off of a flat signal, not a tone.
        let at = |f: Option<f64>, a: Option<f64>, level: f64, unit: &str| match (f, a) {
            (Some(_), Some(a)) if a <= 1e-9 * level.abs() => "flat".to_owned(),
            (Some(f), Some(a)) => format!("{f:.1} Hz ({a:.2e} {unit})"),
            _ => "none".to_owned(),
        };
        line(format!(
            "spectrum peaks    p1 {}, M2 {} (± {:.1} Hz; feed ripple {}, load ripple {})",
            at(
                sp.p1_peak_hz,
                sp.p1_peak_amplitude_mpa,
                self.steady_p1_mpa.mean,
                "MPa"
            ),
            at(
                sp.m2_peak_hz,
                sp.m2_peak_amplitude_nm,
                self.steady_m2_nm.mean,
                "N·m"
            ),
            sp.resolution_hz,
            hz(sp.feed_ripple_hz),
            hz(sp.load_ripple_hz)
        ));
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

/// `x` with `decimals` decimals, a value that rounds to zero without a sign (a stalled shaft's
/// −3e-20 rpm of round-off reads "0.0", not "-0.0").
pub fn fixed(x: f64, decimals: usize) -> String {
    let scale = 10f64.powi(decimals.min(15) as i32);
    let x = if (x * scale).round() == 0.0 { 0.0 } else { x };
    format!("{x:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::fixed;

    #[test]
    fn a_value_that_rounds_to_zero_prints_without_a_sign() {
        assert_eq!(fixed(-3.5e-20, 1), "0.0");
        assert_eq!(fixed(-0.04, 1), "0.0");
        assert_eq!(fixed(-0.06, 1), "-0.1");
        assert_eq!(fixed(15.93, 2), "15.93");
        assert_eq!(fixed(-0.4, 0), "0");
    }
}
