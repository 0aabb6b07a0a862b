//! The direct-acting safety (relief) valve: a spring-loaded spool with positive overlap.
//!
//! ```text
//! m · dv/dt = S·(p1 − p2) − Cs·(x0 + x) − b·v − Fflow,   dx/dt = v,   0 ≤ x ≤ xmax
//! h  = max(0, x − xz)                                      port opening past the overlap
//! Q3 = μ·π·d·h · sqrt(2·|p1 − p2|/ρ) · sign(p1 − p2)       eq. (3), orifice flow
//! Fflow = kf · 2·μ·π·d·h·|p1 − p2|                         steady flow force (kf = cos θ; 0 in the paper)
//! S = π·d²/4,   p_crack = Cs·(x0 + xz)/S
//! ```
//!
//! The spool lifts off the seat at S·Δp = Cs·x0 but passes no flow until it has travelled the
//! overlap xz: the port opens at the cracking pressure. Its motion sweeps a volume S·v out of the
//! pressure node (the last term of eq. 5).
//!
//! Discontinuities, each a mode of the spool located by the solver as an event:
//! - `Seated` (x = 0, v = 0): held while the net force presses it on the seat; leaves when
//!   S·Δp − Cs·x0 turns positive.
//! - `Covered` (0 < x < xz, port shut, h = 0): free motion; lands on the seat when x reaches 0
//!   (an inelastic stop: v is set to 0), uncovers the port when x reaches xz.
//! - `Open` (xz < x < xmax): free motion with flow; covers the port again at x = xz, hits the
//!   stroke stop at xmax (inelastic).
//! - `AtStop` (x = xmax, v = 0): held while the net force presses it on the stop.
//!
//! Within `Open` the opening is extended linearly past xz (h = x − xz may dip below zero inside
//! a step) so the right-hand side stays smooth; the event ends the step where h = 0. The orifice
//! root is regularised below |Δp| = 1 kPa (laminar, linear in Δp) so its slope stays finite at
//! Δp = 0; above that it is exactly eq. (3).
//!
//! As an element of a circuit (`kind = "relief_valve"`, ports `in` and `out`) the same spool
//! sees Δp = p_in − p_out; the volume its motion sweeps, S·v, leaves the inlet's node and reaches
//! the outlet's (the spring chamber drains there).

use super::element::{Ctx, Element, Kind, Quantity, Signal, closed, positive};
use crate::params::table::Row;
use crate::params::units::{KG, MM, N_PER_MM, N_S_PER_M, NUMBER};

/// Below this pressure drop the orifice law turns laminar (linear) [Pa].
pub const LAMINAR_DP_PA: f64 = 1_000.0;

/// A direct-acting safety valve's spool, spring and port, in SI; also the main stage of a
/// pilot-operated valve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReliefValve {
    /// Spring rate Cs [N/m].
    pub spring_rate_n_per_m: f64,
    /// Preload compression x0 [m].
    pub preload_m: f64,
    /// Positive overlap xz [m].
    pub overlap_m: f64,
    /// Stroke limit xmax [m].
    pub stroke_m: f64,
    /// Seat diameter d [m].
    pub diameter_m: f64,
    /// Moving mass m [kg].
    pub mass_kg: f64,
    /// Viscous damping b [N·s/m].
    pub damping_n_s_per_m: f64,
    /// Discharge coefficient μ.
    pub discharge_coeff: f64,
    /// Flow-force coefficient kf.
    pub flow_force_coeff: f64,
}

/// Where the spool is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpoolMode {
    /// On the seat, x = 0, v = 0: held while the net force presses it there.
    Seated,
    /// Off the seat with the port still shut, 0 < x < xz (h = 0): free motion.
    Covered,
    /// Past the overlap, xz < x < xmax: free motion with flow Q3 through h = x − xz.
    Open,
    /// On the stroke stop, x = xmax, v = 0: held while the net force presses it there.
    AtStop,
}

impl ReliefValve {
    /// Effective area S = π d²/4 [m²].
    pub fn area_m2(&self) -> f64 {
        std::f64::consts::PI * self.diameter_m * self.diameter_m / 4.0
    }

    /// Cracking pressure above the outlet, Cs·(x0 + xz)/S [Pa].
    pub fn cracking_pressure_pa(&self) -> f64 {
        self.spring_rate_n_per_m * (self.preload_m + self.overlap_m) / self.area_m2()
    }

    /// Port opening h in a mode [m].
    pub fn opening_m(&self, mode: SpoolMode, x_m: f64) -> f64 {
        match mode {
            SpoolMode::Seated | SpoolMode::Covered => 0.0,
            SpoolMode::Open | SpoolMode::AtStop => x_m - self.overlap_m,
        }
    }

    /// Valve flow Q3 through opening `h` at pressure drop `dp` [m³/s].
    pub fn flow(&self, h_m: f64, dp_pa: f64, density_kg_m3: f64) -> f64 {
        if h_m == 0.0 {
            // A shut port (most of a run): no flow, and no square roots to take.
            return 0.0;
        }
        self.flow_and_slopes(h_m, dp_pa, density_kg_m3).0
    }

    /// Q3 [m³/s] and its slopes ∂Q3/∂h [m²/s] and ∂Q3/∂Δp [m³/(s·Pa)].
    pub fn flow_and_slopes(&self, h_m: f64, dp_pa: f64, density_kg_m3: f64) -> (f64, f64, f64) {
        let (root, root_slope) = if dp_pa.abs() >= LAMINAR_DP_PA {
            let r = dp_pa.abs().sqrt();
            (dp_pa.signum() * r, 0.5 / r)
        } else {
            let s = 1.0 / LAMINAR_DP_PA.sqrt();
            (dp_pa * s, s)
        };
        let gain = self.discharge_coeff
            * std::f64::consts::PI
            * self.diameter_m
            * (2.0 / density_kg_m3).sqrt();
        (gain * h_m * root, gain * root, gain * h_m * root_slope)
    }

    /// Flow force per unit opening and pressure drop, kf·2·μ·π·d [m].
    fn flow_force_gain_m(&self) -> f64 {
        self.flow_force_coeff * 2.0 * self.discharge_coeff * std::f64::consts::PI * self.diameter_m
    }

    /// Net opening force on a free spool: pressure − spring − damping − flow force [N].
    pub fn net_force_n(&self, x_m: f64, v_m_s: f64, h_m: f64, dp_pa: f64) -> f64 {
        let flow_force = self.flow_force_gain_m() * h_m * dp_pa.abs();
        self.area_m2() * dp_pa
            - self.spring_rate_n_per_m * (self.preload_m + x_m)
            - self.damping_n_s_per_m * v_m_s
            - flow_force
    }

    /// `(dx/dt, dv/dt)` in a mode.
    pub fn motion(&self, mode: SpoolMode, x_m: f64, v_m_s: f64, dp_pa: f64) -> (f64, f64) {
        match mode {
            SpoolMode::Seated | SpoolMode::AtStop => (0.0, 0.0),
            SpoolMode::Covered | SpoolMode::Open => {
                let h = self.opening_m(mode, x_m);
                (v_m_s, self.net_force_n(x_m, v_m_s, h, dp_pa) / self.mass_kg)
            }
        }
    }

    /// Slopes of dv/dt with respect to Δp, x and v in a mode (all zero on a stop).
    pub fn acceleration_slopes(&self, mode: SpoolMode, x_m: f64, dp_pa: f64) -> (f64, f64, f64) {
        match mode {
            SpoolMode::Seated | SpoolMode::AtStop => (0.0, 0.0, 0.0),
            SpoolMode::Covered | SpoolMode::Open => {
                let h = self.opening_m(mode, x_m);
                let h_slope = if mode == SpoolMode::Open { 1.0 } else { 0.0 };
                let k = self.flow_force_gain_m();
                let d_dp = self.area_m2() - k * h * dp_pa.signum();
                let d_x = -self.spring_rate_n_per_m - k * h_slope * dp_pa.abs();
                (
                    d_dp / self.mass_kg,
                    d_x / self.mass_kg,
                    -self.damping_n_s_per_m / self.mass_kg,
                )
            }
        }
    }

    /// The mode's event functions (a switch is due when one turns negative), written to `g`.
    pub fn events(&self, mode: SpoolMode, x_m: f64, dp_pa: f64, g: &mut [f64]) -> usize {
        match mode {
            SpoolMode::Seated => {
                g[0] = -self.net_force_n(0.0, 0.0, 0.0, dp_pa);
                1
            }
            SpoolMode::Covered => {
                g[0] = x_m;
                g[1] = self.overlap_m - x_m;
                2
            }
            SpoolMode::Open => {
                g[0] = x_m - self.overlap_m;
                g[1] = self.stroke_m - x_m;
                2
            }
            SpoolMode::AtStop => {
                g[0] = self.net_force_n(self.stroke_m, 0.0, self.stroke_m - self.overlap_m, dp_pa);
                1
            }
        }
    }

    /// Switches the mode at event `index`, projecting the spool onto a stop it hits.
    pub fn on_event(&self, index: usize, mode: &mut SpoolMode, x_m: &mut f64, v_m_s: &mut f64) {
        let stop_at = |x: &mut f64, v: &mut f64, at: f64| {
            *x = at;
            *v = 0.0;
        };
        *mode = match (*mode, index) {
            (SpoolMode::Seated, _) => {
                stop_at(x_m, v_m_s, 0.0);
                SpoolMode::Covered
            }
            (SpoolMode::Covered, 0) => {
                stop_at(x_m, v_m_s, 0.0);
                SpoolMode::Seated
            }
            (SpoolMode::Covered, _) => SpoolMode::Open,
            (SpoolMode::Open, 0) => SpoolMode::Covered,
            (SpoolMode::Open, _) => {
                stop_at(x_m, v_m_s, self.stroke_m);
                SpoolMode::AtStop
            }
            (SpoolMode::AtStop, _) => {
                stop_at(x_m, v_m_s, self.stroke_m);
                SpoolMode::Open
            }
        };
    }
}

/// The kind `relief_valve`: the direct-acting valve above between two nodes.
pub(crate) static KIND: Kind = Kind {
    name: "relief_valve",
    summary: "a direct-acting pressure relief (safety) valve: a spring-loaded spool with overlap",
    ports: &["in", "out"],
    rows: &[
        Row::element(
            "spring_rate_n_per_mm",
            N_PER_MM,
            196.133,
            positive(1e6),
            "Cs",
            "spring",
            "Spring rate: with the preload it sets the cracking pressure.",
        )
        .with_knob(5.0, 1000.0),
        Row::element(
            "preload_mm",
            MM,
            1.25,
            closed(0.0, 1e3),
            "x0",
            "preload",
            "Spring compression with the spool seated.",
        )
        .with_knob(0.0, 20.0),
        Row::element(
            "overlap_mm",
            MM,
            5.3,
            closed(0.0, 1e3),
            "xz",
            "overlap",
            "Spool travel before the port starts to open.",
        ),
        Row::element(
            "stroke_mm",
            MM,
            12.0,
            positive(1e3),
            "xmax",
            "stroke",
            "Spool travel to its stop.",
        ),
        Row::element(
            "diameter_mm",
            MM,
            8.0,
            positive(1e3),
            "d",
            "diameter",
            "Spool and port diameter.",
        ),
        Row::element(
            "mass_kg",
            KG,
            0.05,
            positive(1e3),
            "m",
            "mass",
            "Moving mass of the spool.",
        ),
        Row::element(
            "damping_n_s_per_m",
            N_S_PER_M,
            2500.0,
            closed(0.0, 1e8),
            "b",
            "damping",
            "Viscous damping of the spool: it sets the valve's lag.",
        )
        .with_knob(0.0, 20_000.0),
        Row::element(
            "discharge_coeff",
            NUMBER,
            0.65,
            closed(0.01, 1.0),
            "μ",
            "discharge",
            "Discharge coefficient of the port.",
        ),
        Row::element(
            "flow_force_coeff",
            NUMBER,
            0.0,
            closed(0.0, 1.0),
            "kf",
            "flow force",
            "Steady flow force coefficient (cos of the jet angle; 0 leaves it out).",
        ),
    ],
    choices: &[],
    source: false,
    build: |v| {
        let valve = ReliefValve {
            spring_rate_n_per_m: v.si("spring_rate_n_per_mm"),
            preload_m: v.si("preload_mm"),
            overlap_m: v.si("overlap_mm"),
            stroke_m: v.si("stroke_mm"),
            diameter_m: v.si("diameter_mm"),
            mass_kg: v.si("mass_kg"),
            damping_n_s_per_m: v.si("damping_n_s_per_m"),
            discharge_coeff: v.si("discharge_coeff"),
            flow_force_coeff: v.si("flow_force_coeff"),
        };
        if valve.overlap_m >= valve.stroke_m {
            return Err((
                "overlap_mm",
                "the overlap must be less than the stroke, or the valve could never open"
                    .to_owned(),
            ));
        }
        Ok(Box::new(valve))
    },
};

/// The mode of a spool at travel `x` within `[0, stroke]` with port overlap `overlap`,
/// projecting `x` (and stopping it) onto a stop it is past.
pub(crate) fn project_spool(
    mode: SpoolMode,
    x: &mut f64,
    v: &mut f64,
    overlap_m: f64,
    stroke_m: f64,
) -> SpoolMode {
    if *x <= 0.0 {
        *x = 0.0;
        if mode == SpoolMode::Seated || *v <= 0.0 {
            *v = 0.0;
            SpoolMode::Seated
        } else {
            SpoolMode::Covered
        }
    } else if *x >= stroke_m {
        *x = stroke_m;
        *v = 0.0;
        SpoolMode::AtStop
    } else if *x < overlap_m {
        SpoolMode::Covered
    } else {
        SpoolMode::Open
    }
}

fn spool_mode(mode: u8) -> SpoolMode {
    match mode {
        0 => SpoolMode::Seated,
        1 => SpoolMode::Covered,
        2 => SpoolMode::Open,
        _ => SpoolMode::AtStop,
    }
}

fn spool_code(mode: SpoolMode) -> u8 {
    match mode {
        SpoolMode::Seated => 0,
        SpoolMode::Covered => 1,
        SpoolMode::Open => 2,
        SpoolMode::AtStop => 3,
    }
}

impl Element for ReliefValve {
    fn states(&self) -> usize {
        2
    }

    fn max_events(&self) -> usize {
        2
    }

    fn scale(&self, s: &mut [f64]) {
        s[0] = self.stroke_m * 0.01;
        s[1] = self.stroke_m;
    }

    fn eval(
        &self,
        ctx: &Ctx,
        mode: u8,
        _: f64,
        p: &[f64],
        s: &[f64],
        q: &mut [f64],
        ds: &mut [f64],
    ) {
        let m = spool_mode(mode);
        let dp = p[0] - p[1];
        let flow = self.flow(self.opening_m(m, s[0]), dp, ctx.fluid.density_kg_m3);
        let swept = if matches!(m, SpoolMode::Covered | SpoolMode::Open) {
            self.area_m2() * s[1]
        } else {
            0.0
        };
        q[0] = flow + swept;
        q[1] = -flow - swept;
        let (dx, dv) = self.motion(m, s[0], s[1], dp);
        ds[0] = dx;
        ds[1] = dv;
    }

    fn partials(
        &self,
        ctx: &Ctx,
        mode: u8,
        _: f64,
        p: &[f64],
        s: &[f64],
        out: &mut dyn FnMut(usize, usize, f64),
    ) -> bool {
        let m = spool_mode(mode);
        let dp = p[0] - p[1];
        // Local columns: p_in 0, p_out 1, x 2, v 3; rows: q_in 0, q_out 1, dx/dt 2, dv/dt 3.
        let (mut d_dp, mut d_x, mut d_v) = (0.0, 0.0, 0.0);
        if matches!(m, SpoolMode::Open | SpoolMode::AtStop) {
            let h = self.opening_m(m, s[0]);
            let (_, f_h, f_dp) = self.flow_and_slopes(h, dp, ctx.fluid.density_kg_m3);
            (d_dp, d_x) = (f_dp, f_h);
        }
        if matches!(m, SpoolMode::Covered | SpoolMode::Open) {
            d_v = self.area_m2();
            out(2, 3, 1.0);
            let (a_dp, a_x, a_v) = self.acceleration_slopes(m, s[0], dp);
            out(3, 0, a_dp);
            out(3, 1, -a_dp);
            out(3, 2, a_x);
            out(3, 3, a_v);
        }
        for (col, v) in [(0, d_dp), (1, -d_dp), (2, d_x), (3, d_v)] {
            out(0, col, v);
            out(1, col, -v);
        }
        true
    }

    fn events(&self, _: &Ctx, mode: u8, _: f64, p: &[f64], s: &[f64], g: &mut [f64]) -> usize {
        ReliefValve::events(self, spool_mode(mode), s[0], p[0] - p[1], g)
    }

    fn reconcile(&self, mode: &mut u8, s: &mut [f64]) {
        let (mut x, mut v) = (s[0], s[1]);
        let m = project_spool(
            spool_mode(*mode),
            &mut x,
            &mut v,
            self.overlap_m,
            self.stroke_m,
        );
        (s[0], s[1]) = (x, v);
        *mode = spool_code(m);
    }

    fn on_event(&self, index: usize, mode: &mut u8, _: f64, s: &mut [f64]) {
        let mut m = spool_mode(*mode);
        let (mut x, mut v) = (s[0], s[1]);
        ReliefValve::on_event(self, index, &mut m, &mut x, &mut v);
        (s[0], s[1]) = (x, v);
        *mode = spool_code(m);
    }

    fn signals(&self) -> &'static [Signal] {
        const SIGNALS: &[Signal] = &[
            Signal::of(Quantity::Flow),
            Signal::of(Quantity::Position),
            Signal::of(Quantity::Velocity),
        ];
        SIGNALS
    }

    fn signal_values(
        &self,
        _: &Ctx,
        _: u8,
        _: f64,
        _: &[f64],
        s: &[f64],
        q: &[f64],
        out: &mut [f64],
    ) {
        out[0] = q[0];
        out[1] = s[0];
        out[2] = s[1];
    }

    fn mode_name(&self, mode: u8) -> &'static str {
        match spool_mode(mode) {
            SpoolMode::Seated => "seated",
            SpoolMode::Covered => "lifted, port covered",
            SpoolMode::Open => "open",
            SpoolMode::AtStop => "at its stop",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> ReliefValve {
        ReliefValve {
            spring_rate_n_per_m: 196_133.0,
            preload_m: 1.25e-3,
            overlap_m: 5.3e-3,
            stroke_m: 12e-3,
            diameter_m: 8e-3,
            mass_kg: 0.05,
            damping_n_s_per_m: 2500.0,
            discharge_coeff: 0.65,
            flow_force_coeff: 0.0,
        }
    }

    #[test]
    fn orifice_flow_is_eq_3() {
        // Q = μ π d h sqrt(2 Δp / ρ): 0.65·π·8 mm·0.4 mm·sqrt(2·27 MPa/870) = 1.6281e-3 m³/s.
        let q = paper().flow(0.4e-3, 27e6, 870.0);
        let expect = 0.65 * std::f64::consts::PI * 8e-3 * 0.4e-3 * (2.0 * 27e6 / 870.0f64).sqrt();
        assert!((q / expect - 1.0).abs() < 1e-12);
        assert!(
            (q * 60_000.0 - 97.68).abs() < 0.01,
            "{} l/min",
            q * 60_000.0
        );
        assert!(paper().flow(0.4e-3, -27e6, 870.0) < 0.0, "reverse flow");
        // Continuous across the laminar regularisation.
        let v = paper();
        let a = v.flow(1e-3, LAMINAR_DP_PA * (1.0 - 1e-9), 870.0);
        let b = v.flow(1e-3, LAMINAR_DP_PA * (1.0 + 1e-9), 870.0);
        assert!((a / b - 1.0).abs() < 1e-8);
    }

    #[test]
    fn seat_holds_until_preload_and_port_opens_at_cracking() {
        let v = paper();
        let lift_pa = v.spring_rate_n_per_m * v.preload_m / v.area_m2();
        let mut g = [0.0; 2];
        v.events(SpoolMode::Seated, 0.0, lift_pa * 0.999, &mut g);
        assert!(g[0] > 0.0, "still seated below the preload");
        v.events(SpoolMode::Seated, 0.0, lift_pa * 1.001, &mut g);
        assert!(g[0] < 0.0, "lifts above it");
        // In static equilibrium at the overlap the pressure is the cracking pressure.
        let f = v.net_force_n(v.overlap_m, 0.0, 0.0, v.cracking_pressure_pa());
        assert!(f.abs() < 1e-9, "{f}");
        assert!((v.cracking_pressure_pa() / 1e6 - 25.56).abs() < 0.01);
    }
}
