//! The run's books: every volume that crossed the pressure node and every energy that flowed
//! through the drive since t = 0, integrated along the solver's own steps.
//!
//! ```text
//! volumes [m³]:  ∫Q10 dt = ∫(Q11 + Q12 + Q14) dt + ∫Q20 dt + ∫(Q21 + Q22 + Q24) dt + ∫Q3 dt + ∫S·v dt
//!                          + Vc·∫ dp1/E(p1)                       (fluid compression, from p1 alone)
//! energies [J]:  pump   ∫p1·q1 dt     motor shaft ∫M2·ω2 dt     valve ∫(p1 − p2)·Q3 dt
//!                leakage ∫[(p1 − p0')(Q11 + Q21) + (p1 − p0)·Q12 + (p1 − p2)·Q22] dt
//! ```
//!
//! The first line is eqs. (4)/(5) integrated in time: dp1/dt = E/Vc · net flow, so what the
//! flows leave in the node is Vc·∫dp/E, a function of the pressure reached and nothing else.
//! Computed that way, independently of the flow integrals, its residual measures how well the
//! integrator solved the node. The solver keeps each step's error in p1 within its tolerance
//! (atol + rtol·|p1|, doubled: the error norm is an RMS over the four states); in volume that is
//! Vc/E times as much, which is large where E is small (a cavitating line holds a lot of air).
//! [`Volumes::tolerance_m3`] sums it over the steps; the invariant tests hold the residual to it.
//!
//! Quadrature: two-point Gauss–Legendre on each step's interpolant (the mode is constant on a
//! step and the feed ripple's kinks are step ends, so the integrands are smooth there); the
//! compression term by composite Gauss–Legendre in p1, on panels 5 % of the absolute pressure
//! wide, once per stretch of the run with one set of parameters.

use super::fluid::{Fluid, P_ABS_MIN_PA, P_ATM_PA};
use super::{Drive, Mode, State};
use crate::solver::Segment;

/// Gauss–Legendre nodes and weights on [0, 1], two points (exact for degree 3, as the step's
/// cubic interpolant is): what the flows are integrated with, at two flow evaluations a step.
const GL2: [(f64, f64); 2] = [
    (0.211_324_865_405_187_1, 0.5),
    (0.788_675_134_594_812_9, 0.5),
];

/// Gauss–Legendre nodes and weights on [0, 1], three points (exact for degree 5).
const GL3: [(f64, f64); 3] = [
    (0.112_701_665_379_258_31, 5.0 / 18.0),
    (0.5, 8.0 / 18.0),
    (0.887_298_334_620_741_7, 5.0 / 18.0),
];

/// Width of one Gauss–Legendre panel of the compression integral, as a fraction of the absolute
/// pressure at its low end.
const PANEL_FRACTION: f64 = 0.05;

/// Volumes since t = 0 [m³].
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Volumes {
    /// Geometric pump feed ∫Q10.
    pub pump_geometric_m3: f64,
    /// Pump leakage, flow-over and compression flows ∫(Q11 + Q12 + Q14).
    pub pump_losses_m3: f64,
    /// Geometric motor flow ∫Q20.
    pub motor_geometric_m3: f64,
    /// Motor leakage, flow-over and compression flows ∫(Q21 + Q22 + Q24).
    pub motor_losses_m3: f64,
    /// Through the safety valve ∫Q3.
    pub valve_m3: f64,
    /// Swept by the spool ∫S·v.
    pub spool_swept_m3: f64,
    /// Taken by compressing the fluid in the node, Vc·∫dp1/E.
    pub compression_m3: f64,
    /// The solver's tolerance in these units: Σ over steps of Vc/E·2·(atol + rtol·|p1|).
    pub tolerance_m3: f64,
}

impl Volumes {
    /// What the books fail to account for: the pump's feed minus everything it went to [m³].
    pub fn residual_m3(&self) -> f64 {
        self.pump_geometric_m3
            - self.pump_losses_m3
            - self.motor_geometric_m3
            - self.motor_losses_m3
            - self.valve_m3
            - self.spool_swept_m3
            - self.compression_m3
    }

    /// The size of the books: the sum of every term's magnitude [m³].
    pub fn turnover_m3(&self) -> f64 {
        [
            self.pump_geometric_m3,
            self.pump_losses_m3,
            self.motor_geometric_m3,
            self.motor_losses_m3,
            self.valve_m3,
            self.spool_swept_m3,
            self.compression_m3,
        ]
        .iter()
        .map(|v| v.abs())
        .sum()
    }
}

/// Energies since t = 0 [J].
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Energies {
    /// Hydraulic energy the pump delivered to the line, ∫p1·q1.
    pub pump_j: f64,
    /// Work the motor shaft did on the load and its inertia, ∫M2·ω2.
    pub motor_shaft_j: f64,
    /// Heat the safety valve made of the flow it spilled, ∫(p1 − p2)·Q3.
    pub valve_loss_j: f64,
    /// Heat of the leakages and flow-overs of pump and motor.
    pub leakage_loss_j: f64,
}

/// Flow integrals and energies of a run, kept by [`crate::sim::Simulation`].
///
/// The compression term depends on the pressure alone, so it is not summed step by step: it is
/// taken once per stretch of the run with one drive (an epoch, ended by a parameter change),
/// from the pressure at the epoch's start to the pressure at its end; [`Ledger::with_open_epoch`]
/// adds the running one.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Ledger {
    /// Where the pump's feed went since t = 0 [m³].
    pub volumes: Volumes,
    /// The energies that flowed through the drive since t = 0 [J].
    pub energies: Energies,
    /// p1 where the open epoch started [Pa].
    #[serde(skip)]
    epoch_p1_pa: f64,
}

impl Ledger {
    /// Books one accepted step of `drive` (the drive in force on that step), taken with
    /// tolerances `atol_p1_pa + rtol·|p1|` on the pressure.
    pub fn add_step<const N: usize>(
        &mut self,
        drive: &Drive,
        seg: &Segment<N, Mode>,
        rtol: f64,
        atol_p1_pa: f64,
    ) {
        let h = seg.t1 - seg.t0;
        if h <= 0.0 {
            return;
        }
        let mut v = Volumes::default();
        let mut e = Energies::default();
        let mut e_min = f64::INFINITY;
        for (s, w) in GL2 {
            let t = seg.t0 + s * h;
            let y: State = super::pad(&seg.state_at(t));
            // The books read the flows and M2, never Mc: the feed's law alone is evaluated.
            let f = drive.flows_at(seg.mode, &drive.feed_forcing(t), &y);
            let wh = w * h;
            let p1 = y[super::P1];
            e_min = e_min.min(f.modulus_pa);
            let o = drive.outputs_from(&f, &y);
            v.pump_geometric_m3 += wh * f.q10;
            v.pump_losses_m3 += wh * (f.q11 + f.q12 + f.q14);
            v.motor_geometric_m3 += wh * f.q20;
            v.motor_losses_m3 += wh * (f.q21 + f.q22 + f.q24);
            v.valve_m3 += wh * f.q3;
            v.spool_swept_m3 += wh * f.swept;
            e.pump_j += wh * p1 * o.q1_m3_s;
            e.motor_shaft_j += wh * o.m2_nm * o.omega2_rad_s;
            e.valve_loss_j += wh * (p1 - drive.outlet_pa) * f.q3;
            e.leakage_loss_j += wh * drive.leakage_power_w(p1);
        }
        let p_big = seg.y0[super::P1].abs().max(seg.y1[super::P1].abs());
        v.tolerance_m3 = drive.node_volume_m3() / e_min * 2.0 * (atol_p1_pa + rtol * p_big);
        let (tv, te) = (&mut self.volumes, &mut self.energies);
        tv.pump_geometric_m3 += v.pump_geometric_m3;
        tv.pump_losses_m3 += v.pump_losses_m3;
        tv.motor_geometric_m3 += v.motor_geometric_m3;
        tv.motor_losses_m3 += v.motor_losses_m3;
        tv.valve_m3 += v.valve_m3;
        tv.spool_swept_m3 += v.spool_swept_m3;
        tv.tolerance_m3 += v.tolerance_m3;
        te.pump_j += e.pump_j;
        te.motor_shaft_j += e.motor_shaft_j;
        te.valve_loss_j += e.valve_loss_j;
        te.leakage_loss_j += e.leakage_loss_j;
    }

    /// Ends the epoch of `drive` at pressure `p1_pa`: books its compression, Vc·∫dp/E from the
    /// epoch's start, and starts the next epoch there.
    pub fn close_epoch(&mut self, drive: &Drive, p1_pa: f64) {
        self.volumes.compression_m3 +=
            drive.node_volume_m3() * compliance_integral(drive, self.epoch_p1_pa, p1_pa);
        self.epoch_p1_pa = p1_pa;
    }

    /// The books with the open epoch of `drive` closed at the current pressure `p1_pa`.
    pub fn with_open_epoch(&self, drive: &Drive, p1_pa: f64) -> Self {
        let mut books = *self;
        books.close_epoch(drive, p1_pa);
        books
    }
}

/// ∫ dp/E(p) from `pa` to `pb` [-], composite three-point Gauss–Legendre on panels a fixed
/// fraction of the absolute pressure wide: 1/E changes on the scale of the absolute pressure
/// (the air's volume goes as 1/pabs^(1/K)), so near p1 = 0 the panels are a few kPa.
pub(crate) fn compliance_integral(drive: &Drive, pa: f64, pb: f64) -> f64 {
    fluid_compliance_integral(&drive.fluid, pa, pb)
}

/// [`compliance_integral`] of any fluid.
pub(crate) fn fluid_compliance_integral(fluid: &Fluid, pa: f64, pb: f64) -> f64 {
    let (lo, hi, sign) = if pa < pb {
        (pa, pb, 1.0)
    } else {
        (pb, pa, -1.0)
    };
    let mut sum = 0.0;
    let mut p = lo;
    while p < hi {
        let p_abs = (p + P_ATM_PA).max(P_ABS_MIN_PA);
        let dp = (PANEL_FRACTION * p_abs).min(hi - p);
        for (s, w) in GL3 {
            sum += w * dp / fluid.bulk_modulus_pa(p + s * dp);
        }
        p += dp;
    }
    sign * sum
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    /// The compliance integral against a much finer Simpson sum, from 0 to 90 MPa where 1/E
    /// falls by two orders of magnitude.
    #[test]
    fn compliance_integral_matches_a_fine_sum() {
        let p = Params::default();
        let drive = Drive::from_params(&p);
        let n = 2_000_000;
        let (a, b) = (0.0, 90e6);
        let h = (b - a) / n as f64;
        let c = |p: f64| 1.0 / drive.fluid.bulk_modulus_pa(p);
        let fine: f64 = h / 3.0
            * (0..=n)
                .map(|k| {
                    let w = if k == 0 || k == n {
                        1.0
                    } else if k % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    };
                    w * c(a + k as f64 * h)
                })
                .sum::<f64>();
        let ours = compliance_integral(&drive, a, b);
        assert!(
            ((ours - fine) / fine).abs() < 1e-9,
            "{ours} vs {fine} (relative {})",
            (ours - fine) / fine
        );
        // Additive over a split and odd under reversal.
        let split = compliance_integral(&drive, a, 7e6) + compliance_integral(&drive, 7e6, b);
        assert!(((split - ours) / ours).abs() < 1e-9);
        assert!((compliance_integral(&drive, b, a) + ours).abs() < 1e-12 * ours);
    }
}
