//! The sampled outputs of a run: one column per signal, in SI, at a fixed interval.

use crate::model::Outputs;

/// One column per output of the model; `t_s[i]` is the time of row i.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Sample time [s].
    pub t_s: Vec<f64>,
    /// Line pressure p1 [Pa].
    pub p1_pa: Vec<f64>,
    /// Motor torque M2 [N·m].
    pub m2_nm: Vec<f64>,
    /// Motor speed ω2 [rad/s].
    pub omega2_rad_s: Vec<f64>,
    /// Pump delivery q1 [m³/s].
    pub q1_m3_s: Vec<f64>,
    /// Flow into the motor q2 [m³/s].
    pub q2_m3_s: Vec<f64>,
    /// Valve flow to the tank q3 [m³/s].
    pub q3_m3_s: Vec<f64>,
    /// Spool travel x [m] (the main spool's, with a pilot valve).
    pub valve_x_m: Vec<f64>,
    /// Bulk modulus E(p1) [Pa].
    pub e_pa: Vec<f64>,
    /// Resistance moment Mc [N·m].
    pub mc_nm: Vec<f64>,
}

/// Samples on their way to a trace: held, then handed over together, column by column
/// ([`Trace::extend_rows`]), at most [`RowBatch::MAX`] at a time. A solver that samples its steps
/// pushes here and flushes before the trace is read.
#[derive(Clone, Debug, Default)]
pub struct RowBatch {
    rows: Vec<(f64, Outputs)>,
}

impl RowBatch {
    /// Rows held at most (80 bytes each).
    pub const MAX: usize = 256;

    /// Holds the row (`t_s`, `o`), first handing the held ones to `trace` if there are
    /// [`Self::MAX`] of them.
    pub fn push(&mut self, trace: &mut Trace, t_s: f64, o: Outputs) {
        if self.rows.len() >= Self::MAX {
            self.flush(trace);
        }
        self.rows.push((t_s, o));
    }

    /// Hands every held row to `trace`.
    pub fn flush(&mut self, trace: &mut Trace) {
        trace.extend_rows(&self.rows);
        self.rows.clear();
    }
}

/// m³/s → l/min.
pub const M3_S_TO_LPM: f64 = 60_000.0;
/// rad/s → rpm.
pub const RAD_S_TO_RPM: f64 = 60.0 / std::f64::consts::TAU;

/// The steady window: the last third of a run, by time (the last 0.5 s of the paper's 1.5 s
/// runs). Every "steady" figure reads it: the summary's means and amplitudes, the spectra, the
/// sweeps' and the paper table's steady values.
pub const STEADY_WINDOW_FRACTION: f64 = 1.0 / 3.0;

/// The final level: the last tenth of a run, by time. Its mean n2 is the level whose ±2 % band
/// the stage boundary t_steady waits for (`stages`); it is not a steady window.
pub const FINAL_LEVEL_FRACTION: f64 = 0.1;

impl Trace {
    /// The rows of the last `fraction` of the run by time: those with
    /// t ≥ t_end − fraction·(t_end − t_0).
    pub(crate) fn tail_rows(&self, fraction: f64) -> std::ops::Range<usize> {
        let from = self.tail_from_s(fraction);
        let first = self.t_s.partition_point(|&t| t < from);
        first..self.len()
    }

    /// Where the last `fraction` of the run begins [s].
    pub(crate) fn tail_from_s(&self, fraction: f64) -> f64 {
        let t_end = self.t_s.last().copied().unwrap_or(0.0);
        let t0 = self.t_s.first().copied().unwrap_or(0.0);
        t_end - fraction * (t_end - t0)
    }

    /// The rows of the steady window ([`STEADY_WINDOW_FRACTION`]).
    pub(crate) fn steady_rows(&self) -> std::ops::Range<usize> {
        self.tail_rows(STEADY_WINDOW_FRACTION)
    }

    /// Number of rows (samples).
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// Whether the trace holds no row.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// Drops every row, keeping the columns' memory.
    pub fn clear(&mut self) {
        for c in self.columns_mut() {
            c.clear();
        }
    }

    /// Appends one row: the outputs `o` at time `t_s` [s].
    pub fn push(&mut self, t_s: f64, o: &Outputs) {
        self.t_s.push(t_s);
        self.p1_pa.push(o.p1_pa);
        self.m2_nm.push(o.m2_nm);
        self.omega2_rad_s.push(o.omega2_rad_s);
        self.q1_m3_s.push(o.q1_m3_s);
        self.q2_m3_s.push(o.q2_m3_s);
        self.q3_m3_s.push(o.q3_m3_s);
        self.valve_x_m.push(o.valve_x_m);
        self.e_pa.push(o.e_pa);
        self.mc_nm.push(o.mc_nm);
    }

    /// Appends `rows` (time, outputs), column by column: each column grows once for them all
    /// (a push per value checks the room of every column for every row). A simulation hands
    /// over the samples of each stepping call so.
    pub(crate) fn extend_rows(&mut self, rows: &[(f64, Outputs)]) {
        self.t_s.extend(rows.iter().map(|r| r.0));
        self.p1_pa.extend(rows.iter().map(|r| r.1.p1_pa));
        self.m2_nm.extend(rows.iter().map(|r| r.1.m2_nm));
        self.omega2_rad_s
            .extend(rows.iter().map(|r| r.1.omega2_rad_s));
        self.q1_m3_s.extend(rows.iter().map(|r| r.1.q1_m3_s));
        self.q2_m3_s.extend(rows.iter().map(|r| r.1.q2_m3_s));
        self.q3_m3_s.extend(rows.iter().map(|r| r.1.q3_m3_s));
        self.valve_x_m.extend(rows.iter().map(|r| r.1.valve_x_m));
        self.e_pa.extend(rows.iter().map(|r| r.1.e_pa));
        self.mc_nm.extend(rows.iter().map(|r| r.1.mc_nm));
    }

    /// Reserves room for `n` more samples in every column.
    pub fn reserve(&mut self, n: usize) {
        for c in self.columns_mut() {
            c.reserve(n);
        }
    }

    /// Every column, in the order of the struct (time first).
    pub fn columns(&self) -> [&Vec<f64>; 10] {
        [
            &self.t_s,
            &self.p1_pa,
            &self.m2_nm,
            &self.omega2_rad_s,
            &self.q1_m3_s,
            &self.q2_m3_s,
            &self.q3_m3_s,
            &self.valve_x_m,
            &self.e_pa,
            &self.mc_nm,
        ]
    }

    fn columns_mut(&mut self) -> [&mut Vec<f64>; 10] {
        [
            &mut self.t_s,
            &mut self.p1_pa,
            &mut self.m2_nm,
            &mut self.omega2_rad_s,
            &mut self.q1_m3_s,
            &mut self.q2_m3_s,
            &mut self.q3_m3_s,
            &mut self.valve_x_m,
            &mut self.e_pa,
            &mut self.mc_nm,
        ]
    }

    /// Rows `range` as a trace of their own.
    pub fn slice(&self, range: std::ops::Range<usize>) -> Self {
        let r = || range.clone();
        Self {
            t_s: self.t_s[r()].to_vec(),
            p1_pa: self.p1_pa[r()].to_vec(),
            m2_nm: self.m2_nm[r()].to_vec(),
            omega2_rad_s: self.omega2_rad_s[r()].to_vec(),
            q1_m3_s: self.q1_m3_s[r()].to_vec(),
            q2_m3_s: self.q2_m3_s[r()].to_vec(),
            q3_m3_s: self.q3_m3_s[r()].to_vec(),
            valve_x_m: self.valve_x_m[r()].to_vec(),
            e_pa: self.e_pa[r()].to_vec(),
            mc_nm: self.mc_nm[r()].to_vec(),
        }
    }

    /// Appends every row of `other`.
    pub fn extend(&mut self, other: &Self) {
        for (mine, theirs) in self.columns_mut().into_iter().zip(other.columns()) {
            mine.extend_from_slice(theirs);
        }
    }

    /// Drops the oldest `n` rows.
    pub fn drop_front(&mut self, n: usize) {
        let n = n.min(self.len());
        for c in self.columns_mut() {
            c.drain(..n);
        }
    }

    /// Bytes held by the sample buffers (capacity, not length).
    pub fn heap_bytes(&self) -> usize {
        self.columns()
            .iter()
            .map(|c| c.capacity() * std::mem::size_of::<f64>())
            .sum()
    }

    /// Motor speed n2 [rpm] at row i.
    pub fn n2_rpm(&self, i: usize) -> f64 {
        self.omega2_rad_s[i] * RAD_S_TO_RPM
    }

    /// The row nearest to `t_s`.
    pub fn index_at(&self, t_s: f64) -> Option<usize> {
        if self.is_empty() {
            return None;
        }
        let i = self.t_s.partition_point(|&t| t < t_s);
        if i == 0 {
            return Some(0);
        }
        if i >= self.len() {
            return Some(self.len() - 1);
        }
        Some(
            if (self.t_s[i] - t_s).abs() < (t_s - self.t_s[i - 1]).abs() {
                i
            } else {
                i - 1
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outputs(i: usize) -> Outputs {
        let x = i as f64;
        Outputs {
            p1_pa: 1e6 * x,
            m2_nm: 2.0 * x,
            omega2_rad_s: 3.0 * x,
            q1_m3_s: 4e-4 * x,
            q2_m3_s: 5e-4 * x,
            q3_m3_s: 6e-4 * x,
            valve_x_m: 7e-4 * x,
            e_pa: 8e8 * x,
            mc_nm: 9.0 * x,
        }
    }

    #[test]
    fn a_batch_holds_its_rows_until_it_is_full_or_flushed() {
        let mut trace = Trace::default();
        let mut batch = RowBatch::default();
        for i in 0..=RowBatch::MAX {
            batch.push(&mut trace, i as f64, outputs(i));
        }
        assert_eq!(
            trace.len(),
            RowBatch::MAX,
            "the full batch went over, the last row waits"
        );
        batch.flush(&mut trace);
        assert_eq!(trace.len(), RowBatch::MAX + 1);
        let mut pushed = Trace::default();
        for i in 0..=RowBatch::MAX {
            pushed.push(i as f64, &outputs(i));
        }
        assert_eq!(trace, pushed, "in order, each value in its place");
        batch.flush(&mut trace);
        assert_eq!(trace.len(), RowBatch::MAX + 1, "a flushed batch is empty");
    }

    #[test]
    fn rows_appended_together_are_the_rows_pushed_one_by_one() {
        let rows: Vec<(f64, Outputs)> = (0..7).map(|i| (i as f64 * 5e-4, outputs(i))).collect();
        let mut pushed = Trace::default();
        for (t, o) in &rows {
            pushed.push(*t, o);
        }
        let mut appended = Trace::default();
        appended.extend_rows(&rows[..3]);
        appended.extend_rows(&[]);
        appended.extend_rows(&rows[3..]);
        assert_eq!(appended, pushed);
        assert_eq!(appended.len(), 7);
        let o = outputs(6);
        let row6: Vec<u64> = appended.columns().iter().map(|c| c[6].to_bits()).collect();
        let want: Vec<u64> = [
            rows[6].0,
            o.p1_pa,
            o.m2_nm,
            o.omega2_rad_s,
            o.q1_m3_s,
            o.q2_m3_s,
            o.q3_m3_s,
            o.valve_x_m,
            o.e_pa,
            o.mc_nm,
        ]
        .iter()
        .map(|v| v.to_bits())
        .collect();
        assert_eq!(row6, want, "each value in its own column");
    }
}
