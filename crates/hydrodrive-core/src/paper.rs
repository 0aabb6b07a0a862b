//! The paper's cases against its reproduction table (`docs/model.md`), and the extra
//! direct-against-pilot valve table: what `hydrodrive reproduce` prints. The figures it draws
//! are the binary's (`record::figure`).

use crate::params::Params;
use crate::sim::{SimError, Simulation};
use crate::summary::Summary;

/// How a model value is judged against the paper's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tolerance {
    /// Within ± this fraction of the paper's value.
    Relative(f64),
    /// At most this value.
    AtMost(f64),
    /// Inside `[lo, hi]`.
    Within(f64, f64),
}

impl Tolerance {
    fn passes(self, paper: f64, model: f64) -> bool {
        match self {
            Self::Relative(f) => (model - paper).abs() <= f * paper.abs(),
            Self::AtMost(v) => model <= v,
            Self::Within(lo, hi) => (lo..=hi).contains(&model),
        }
    }
    fn describe(self, unit: &str) -> String {
        match self {
            Self::Relative(f) => format!("±{:.0} %", f * 100.0),
            Self::AtMost(v) => format!("≤ {v} {unit}"),
            Self::Within(lo, hi) => format!("{lo}–{hi} {unit}"),
        }
    }
}

/// One row of the table for one motor.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Row {
    /// `ideal` (Figs. 7–11) or `operating` (Figs. 14–18).
    pub conditions: &'static str,
    /// What is compared, in words (`peak p1`, `t_close`, …).
    pub quantity: &'static str,
    /// The motor's working volume V2 [cm³].
    pub motor_cm3: u32,
    /// The unit of `paper` and `model`.
    pub unit: &'static str,
    /// The value the paper gives, in `unit`.
    pub paper: f64,
    /// The tolerance in words (`±10 %`, `≤ 0.02 s`, …).
    pub tolerance: String,
    /// `None` when the run never reached the quantity (a stage boundary not crossed).
    pub model: Option<f64>,
    /// Whether the model's value is within the tolerance.
    pub pass: bool,
}

/// The four paper cases, each run to its end.
pub struct Cases {
    /// The ideal start-ups (Figs. 7–11), each as (V2 [cm³], the finished run), 160 cm³ first.
    pub ideal: [(u32, Simulation); 2],
    /// The start-ups under operating conditions (Figs. 14–18), likewise.
    pub operating: [(u32, Simulation); 2],
}

fn run_shipped(name: &str) -> Result<Simulation, SimError> {
    let params = Params::shipped(name).ok_or_else(|| {
        SimError::Params(crate::params::ParamsError::UnknownPreset {
            name: name.to_owned(),
            known: String::new(),
        })
    })??;
    Simulation::run(params)
}

impl Cases {
    /// Runs the four shipped paper presets to their end.
    pub fn run() -> Result<Self, SimError> {
        Ok(Self {
            ideal: [
                (160, run_shipped("paper-160-ideal")?),
                (630, run_shipped("paper-630-ideal")?),
            ],
            operating: [
                (160, run_shipped("paper-160-operating")?),
                (630, run_shipped("paper-630-operating")?),
            ],
        })
    }

    /// The reproduction table of `docs/model.md` with the model's column.
    pub fn table(&self) -> Vec<Row> {
        let mut rows = Vec::new();
        let mut push =
            |conditions, quantity, motor, unit, paper, tol: Tolerance, model: Option<f64>| {
                rows.push(Row {
                    conditions,
                    quantity,
                    motor_cm3: motor,
                    unit,
                    paper,
                    tolerance: tol.describe(unit),
                    model,
                    pass: model.is_some_and(|m| tol.passes(paper, m)),
                });
            };
        for (motor, sim) in &self.ideal {
            let s = Summary::of(sim);
            let big = *motor == 630;
            let ideal = "ideal";
            push(
                ideal,
                "peak p1",
                *motor,
                "MPa",
                if big { 63.0 } else { 84.0 },
                Tolerance::Relative(0.10),
                Some(s.peak_p1_mpa),
            );
            push(
                ideal,
                "time of the peak",
                *motor,
                "s",
                0.02,
                Tolerance::AtMost(0.02),
                Some(s.peak_p1_time_s),
            );
            if !big {
                let p04 = sim
                    .trace()
                    .index_at(0.4)
                    .map(|i| sim.trace().p1_pa[i] * 1e-6);
                push(
                    ideal,
                    "p1 at t = 0.4 s",
                    *motor,
                    "MPa",
                    27.0,
                    Tolerance::Relative(0.08),
                    p04,
                );
            }
            let (tc_tol, ts_tol) = if big {
                (Tolerance::Within(0.03, 0.08), Tolerance::AtMost(0.35))
            } else {
                (Tolerance::Relative(0.15), Tolerance::Relative(0.15))
            };
            push(
                ideal,
                "t_close",
                *motor,
                "s",
                if big { 0.05 } else { 0.78 },
                tc_tol,
                s.stages.t_close_s,
            );
            push(
                ideal,
                "t_steady",
                *motor,
                "s",
                if big { 0.3 } else { 0.9 },
                ts_tol,
                s.stages.t_steady_s,
            );
            push(
                ideal,
                "steady p1",
                *motor,
                "MPa",
                16.0,
                Tolerance::Relative(0.03),
                Some(s.steady_p1_mpa.mean),
            );
            push(
                ideal,
                "steady M2",
                *motor,
                "N·m",
                if big { 1430.0 } else { 365.0 },
                Tolerance::Relative(0.03),
                Some(s.steady_m2_nm.mean),
            );
            push(
                ideal,
                "steady n2",
                *motor,
                "rpm",
                if big { 150.0 } else { 600.0 },
                Tolerance::Relative(0.06),
                Some(s.steady_n2_rpm.mean),
            );
            push(
                ideal,
                "steady Q2",
                *motor,
                "l/min",
                98.0,
                Tolerance::Relative(0.03),
                Some(s.steady_q2_lpm.mean),
            );
        }
        for (motor, sim) in &self.operating {
            let s = Summary::of(sim);
            let big = *motor == 630;
            let op = "operating";
            push(
                op,
                "peak p1",
                *motor,
                "MPa",
                if big { 57.0 } else { 88.0 },
                Tolerance::Relative(0.12),
                Some(s.peak_p1_mpa),
            );
            if !big {
                push(
                    op,
                    "steady p1 amplitude",
                    *motor,
                    "MPa",
                    15.0,
                    Tolerance::Relative(0.35),
                    Some(s.steady_p1_mpa.amplitude),
                );
            }
            push(
                op,
                "mean steady M2",
                *motor,
                "N·m",
                if big { 1450.0 } else { 370.0 },
                Tolerance::Relative(0.05),
                Some(s.steady_m2_nm.mean),
            );
            push(
                op,
                "steady M2 amplitude",
                *motor,
                "N·m",
                if big { 1000.0 } else { 300.0 },
                Tolerance::Relative(0.40),
                Some(s.steady_m2_nm.amplitude),
            );
        }
        rows
    }
}

/// One row of the extra table the paper does not have: the same start-up protected by the
/// direct valve and by the pilot-operated one of the same setting.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ValveRow {
    /// The motor's working volume V2 [cm³].
    pub motor_cm3: u32,
    /// `direct` or `pilot`.
    pub valve: &'static str,
    /// The shipped preset run.
    pub preset: &'static str,
    /// The valve's setting: p_crack, or where the pilot valve's main port starts to open [MPa].
    pub setting_mpa: f64,
    /// Peak line pressure p1 [MPa].
    pub peak_p1_mpa: f64,
    /// When p1 peaked [s].
    pub peak_time_s: f64,
    /// Peak p1 above the setting, as a share of the setting [%].
    pub overshoot_pct: f64,
    /// p1 at 0.4 s [MPa] (the 160 cm³ drive is still relieving there).
    pub p1_at_0_4_s_mpa: f64,
    /// End of stage 2, t_close [s]; `None` if the run never reached it.
    pub t_close_s: Option<f64>,
    /// End of stage 3, t_steady [s]; `None` if the run never reached it.
    pub t_steady_s: Option<f64>,
    /// Energy the valve burnt over the run [kJ].
    pub valve_heat_kj: f64,
}

/// Direct against pilot-operated, for both paper motors under ideal conditions.
pub fn valve_comparison() -> Result<Vec<ValveRow>, SimError> {
    let cases = [
        (160, "direct", "paper-160-ideal"),
        (160, "pilot", "paper-160-pilot"),
        (630, "direct", "paper-630-ideal"),
        (630, "pilot", "paper-630-pilot"),
    ];
    cases
        .iter()
        .map(|&(motor_cm3, valve, preset)| {
            let sim = run_shipped(preset)?;
            let s = Summary::of(&sim);
            let tr = sim.trace();
            let at = tr.index_at(0.4).map_or(f64::NAN, |i| tr.p1_pa[i] * 1e-6);
            Ok(ValveRow {
                motor_cm3,
                valve,
                preset,
                setting_mpa: s.cracking_pressure_mpa,
                peak_p1_mpa: s.peak_p1_mpa,
                peak_time_s: s.peak_p1_time_s,
                overshoot_pct: 100.0 * (s.peak_p1_mpa / s.cracking_pressure_mpa - 1.0),
                p1_at_0_4_s_mpa: at,
                t_close_s: s.stages.t_close_s,
                t_steady_s: s.stages.t_steady_s,
                valve_heat_kj: s.energy_kj.valve_loss,
            })
        })
        .collect()
}

/// The valve comparison as aligned text.
pub fn valve_table_text(rows: &[ValveRow]) -> String {
    let opt = |v: Option<f64>| v.map_or_else(|| "—".to_owned(), |t| format!("{t:.3}"));
    let mut out = String::from(
        "Not in the paper: the same ideal start-ups with a pilot-operated safety valve of the same setting\n",
    );
    out.push_str(&format!(
        "{:>5}  {:<7} {:>11} {:>11} {:>9} {:>11} {:>13} {:>10} {:>11} {:>13}\n",
        "V2",
        "valve",
        "setting MPa",
        "peak p1 MPa",
        "at s",
        "overshoot",
        "p1(0.4 s) MPa",
        "t_close s",
        "t_steady s",
        "valve heat kJ"
    ));
    for r in rows {
        out.push_str(&format!(
            "{:>5}  {:<7} {:>11.2} {:>11.2} {:>9.4} {:>9.0} % {:>13.2} {:>10} {:>11} {:>13.2}\n",
            r.motor_cm3,
            r.valve,
            r.setting_mpa,
            r.peak_p1_mpa,
            r.peak_time_s,
            r.overshoot_pct,
            r.p1_at_0_4_s_mpa,
            opt(r.t_close_s),
            opt(r.t_steady_s),
            r.valve_heat_kj
        ));
    }
    out
}

/// The table as aligned text.
pub fn table_text(rows: &[Row]) -> String {
    let mut out = format!(
        "{:<10} {:<21} {:>5}  {:>9}  {:<12} {:>10}  {}\n",
        "conditions", "quantity", "V2", "paper", "tolerance", "model", "result"
    );
    for r in rows {
        let model = r
            .model
            .map_or_else(|| "—".to_owned(), |m| format!("{m:.3}"));
        out.push_str(&format!(
            "{:<10} {:<21} {:>5}  {:>9} {:<5} {:<12} {:>10}  {}\n",
            r.conditions,
            r.quantity,
            r.motor_cm3,
            r.paper,
            r.unit,
            r.tolerance,
            model,
            if r.pass { "pass" } else { "FAIL" }
        ));
    }
    out
}
