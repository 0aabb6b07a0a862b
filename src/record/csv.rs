//! The trace as CSV, one row per sample, in the column order of the contract:
//! `t_s,p1_mpa,m2_nm,n2_rpm,q1_lpm,q2_lpm,q3_lpm,valve_x_mm,e_mpa,mc_nm,stage`.

use hydrodrive_core::circuit::figures::CircuitFigure;
use hydrodrive_core::circuit::sim::CircuitTrace;
use hydrodrive_core::signals::Signal;
use hydrodrive_core::stages::Stages;
use hydrodrive_core::sweep::{CircuitSweepRun, SweepRun, Variation};
use hydrodrive_core::trace::Trace;
use std::io::Write;

/// The columns: time, every signal by its column name (`Signal::column_name`), the stage.
pub fn header() -> Vec<&'static str> {
    std::iter::once("t_s")
        .chain(Signal::ALL.map(Signal::column_name))
        .chain(std::iter::once("stage"))
        .collect()
}

/// Writes the trace with its stage column.
pub fn write_trace(w: &mut dyn Write, trace: &Trace, stages: &Stages) -> std::io::Result<()> {
    let mut out = ::csv::Writer::from_writer(w);
    out.write_record(header())?;
    for i in 0..trace.len() {
        let t = trace.t_s[i];
        let row = std::iter::once(t).chain(Signal::ALL.map(|s| s.value(trace, i)));
        let mut rec: Vec<String> = row.map(|v| v.to_string()).collect();
        rec.push(stages.stage_at(t).to_string());
        out.write_record(&rec)?;
    }
    out.flush()
}

/// Writes a circuit's trace: `t_s`, then every column of the circuit in its engineering unit
/// (`p_<node>_mpa`, `q_<id>_lpm`, …, `Circuit::columns`).
pub fn write_circuit_trace(w: &mut dyn Write, trace: &CircuitTrace) -> std::io::Result<()> {
    let mut out = ::csv::Writer::from_writer(w);
    out.write_record(std::iter::once("t_s").chain(trace.columns.iter().map(|c| c.name.as_str())))?;
    let mut rec: Vec<String> = Vec::with_capacity(trace.columns.len() + 1);
    for (i, t) in trace.t_s.iter().enumerate() {
        rec.clear();
        rec.push(t.to_string());
        for (c, values) in trace.columns.iter().zip(&trace.values) {
            rec.push(c.quantity.from_si(values[i]).to_string());
        }
        out.write_record(&rec)?;
    }
    out.flush()
}

/// The CSV of a sweep: one row per run, the varied values and the summary figures.
pub fn write_sweep(
    w: &mut dyn std::io::Write,
    runs: &[SweepRun],
    vary: &[Variation],
) -> std::io::Result<()> {
    let mut out = csv::Writer::from_writer(w);
    let mut header: Vec<String> = vec!["run".into()];
    header.extend(vary.iter().map(|v| v.key.clone()));
    header.extend(
        [
            "peak_p1_mpa",
            "peak_p1_time_s",
            "t_open_peak_s",
            "t_close_s",
            "t_steady_s",
            "steady_p1_mpa",
            "steady_p1_amplitude_mpa",
            "steady_m2_nm",
            "steady_m2_amplitude_nm",
            "steady_n2_rpm",
            "steady_q2_lpm",
            "peak_q3_lpm",
            "steps",
            "rhs_evals",
            "error",
        ]
        .map(String::from),
    );
    out.write_record(&header)?;
    let opt = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
    for r in runs {
        let mut row = vec![r.label.clone()];
        row.extend(varied_cells(&r.settings, vary));
        match (r.summary(), &r.outcome) {
            (Some(s), _) => row.extend([
                s.peak_p1_mpa.to_string(),
                s.peak_p1_time_s.to_string(),
                opt(s.stages.t_open_peak_s),
                opt(s.stages.t_close_s),
                opt(s.stages.t_steady_s),
                s.steady_p1_mpa.mean.to_string(),
                s.steady_p1_mpa.amplitude.to_string(),
                s.steady_m2_nm.mean.to_string(),
                s.steady_m2_nm.amplitude.to_string(),
                s.steady_n2_rpm.mean.to_string(),
                s.steady_q2_lpm.mean.to_string(),
                s.peak_q3_lpm.to_string(),
                s.solver.steps.to_string(),
                s.solver.rhs_evals.to_string(),
                String::new(),
            ]),
            (None, Err(e)) => {
                row.extend(std::iter::repeat_n(String::new(), 14));
                row.push(e.to_string());
            }
            (None, Ok(_)) => row.extend(std::iter::repeat_n(String::new(), 15)),
        }
        out.write_record(&row)?;
    }
    out.flush()
}

/// A run's value of each varied key, as its settings wrote it (empty where it set none).
fn varied_cells<'a>(
    settings: &'a [(String, String)],
    vary: &'a [Variation],
) -> impl Iterator<Item = String> + 'a {
    vary.iter().map(|v| {
        settings
            .iter()
            .find(|(k, _)| *k == v.key)
            .map(|(_, x)| x.clone())
            .unwrap_or_default()
    })
}

/// The CSV of a circuit's sweep: one row per run, the varied values, then `figures` (every
/// figure of the circuit, `CircuitFigure::all`), then the failure of a run that failed.
pub fn write_circuit_sweep(
    w: &mut dyn Write,
    runs: &[CircuitSweepRun],
    vary: &[Variation],
    figures: &[CircuitFigure],
) -> std::io::Result<()> {
    let mut out = ::csv::Writer::from_writer(w);
    let mut header: Vec<&str> = vec!["run"];
    header.extend(vary.iter().map(|v| v.key.as_str()));
    header.extend(figures.iter().map(CircuitFigure::key));
    header.push("error");
    out.write_record(&header)?;
    for r in runs {
        let mut row = vec![r.label.clone()];
        row.extend(varied_cells(&r.settings, vary));
        match &r.outcome {
            Ok(s) => {
                row.extend(
                    figures
                        .iter()
                        .map(|f| f.of(s).map(|x| x.to_string()).unwrap_or_default()),
                );
                row.push(String::new());
            }
            Err(e) => {
                row.extend(std::iter::repeat_n(String::new(), figures.len()));
                row.push(e.to_string());
            }
        }
        out.write_record(&row)?;
    }
    out.flush()
}
