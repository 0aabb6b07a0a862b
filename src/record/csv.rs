//! The trace as CSV, one row per sample, in the column order of the contract:
//! `t_s,p1_mpa,m2_nm,n2_rpm,q1_lpm,q2_lpm,q3_lpm,valve_x_mm,e_mpa,mc_nm,stage`.

use crate::model::stages::Stages;
use crate::trace::{M3_S_TO_LPM, Trace};
use std::io::Write;

pub const HEADER: [&str; 11] = [
    "t_s",
    "p1_mpa",
    "m2_nm",
    "n2_rpm",
    "q1_lpm",
    "q2_lpm",
    "q3_lpm",
    "valve_x_mm",
    "e_mpa",
    "mc_nm",
    "stage",
];

/// Writes the trace with its stage column.
pub fn write_trace(w: &mut dyn Write, trace: &Trace, stages: &Stages) -> std::io::Result<()> {
    let mut out = ::csv::Writer::from_writer(w);
    out.write_record(HEADER)?;
    for i in 0..trace.len() {
        let t = trace.t_s[i];
        let row = [
            t,
            trace.p1_pa[i] * 1e-6,
            trace.m2_nm[i],
            trace.n2_rpm(i),
            trace.q1_m3_s[i] * M3_S_TO_LPM,
            trace.q2_m3_s[i] * M3_S_TO_LPM,
            trace.q3_m3_s[i] * M3_S_TO_LPM,
            trace.valve_x_m[i] * 1e3,
            trace.e_pa[i] * 1e-6,
            trace.mc_nm[i],
        ];
        let mut rec: Vec<String> = row.iter().map(|v| v.to_string()).collect();
        rec.push(stages.stage_at(t).to_string());
        out.write_record(&rec)?;
    }
    out.flush()
}
