//! A double-acting hydraulic cylinder: cap-side chamber on port a, rod-side chamber on port b,
//! a piston carrying its moving mass against a load force, with end stops and cushioning.
//!
//! ```text
//! A_a = π·D²/4,  A_b = π·(D² − d²)/4,  F_h = p_a·A_a − p_b·A_b
//! m·dv/dt = F_h − F_L − b·v − F_c·tanh(v/v_s) − b_c·(e/l_c)²·v,   dx/dt = v,   0 ≤ x ≤ x_max
//! q_a = A_a·v + C_L·(p_a − p_b),   q_b = −A_b·v − C_L·(p_a − p_b)     (into the cylinder)
//! chambers: V_a = V_0 + A_a·x on node a, V_b = V_0 + A_b·(x_max − x) on node b
//! ```
//!
//! e is how far the piston is inside a cushion (the last l_c of travel at either end): the
//! cushion's damping grows as its square, so the force is smooth where the piston enters it.
//! The chambers' changing volumes are compliance of the port nodes (V/E(p)); what the piston
//! sweeps is the flow A·v. F_L > 0 opposes extension (a lifted weight is m·g). The Coulomb
//! friction is smoothed over v_s = 1 mm/s, as Hopsan's cylinder and most lumped models do.
//!
//! Switches, each a mode located as an event: `free`; `at the bottom` (x = 0) and `at the top`
//! (x = x_max), where the piston is held (x and v fixed, the stop takes the force) while the
//! net force F_h − F_L presses it on the stop with more than F_c, and leaves when it no longer
//! does. Hitting a stop is inelastic (v is set to 0): what the cushion has not taken, the stop
//! does. Sources: Merritt's and Manring's double-acting actuator; Hopsan's
//! `HydraulicCylinderC`.

use super::element::{
    Ctx, Element, Kind, Quantity, Signal, circle_area, closed, positive, volume_compliance_slope,
};
use crate::params::table::Row;
use crate::params::units::{CM3, KG, LPM_PER_MPA, MM, N_S_PER_M, NEWTON};

/// The velocity over which the Coulomb friction is smoothed [m/s].
pub const COULOMB_SMOOTHING_M_S: f64 = 1e-3;

/// The kind `cylinder`.
pub(crate) static KIND: Kind = Kind {
    name: "cylinder",
    summary: "a double-acting cylinder: moving mass, friction, load force, end stops with cushions",
    ports: &["a", "b"],
    rows: &[
        Row::element(
            "piston_diameter_mm",
            MM,
            63.0,
            positive(2000.0),
            "D",
            "piston",
            "Piston (bore) diameter: the cap side's area.",
        )
        .with_knob(20.0, 200.0),
        Row::element(
            "rod_diameter_mm",
            MM,
            36.0,
            closed(0.0, 2000.0),
            "d",
            "rod",
            "Rod diameter: the rod side's area is the annulus.",
        ),
        Row::element(
            "stroke_mm",
            MM,
            500.0,
            positive(1e5),
            "xmax",
            "stroke",
            "Travel between the end stops.",
        )
        .with_knob(50.0, 2000.0),
        Row::element(
            "dead_volume_cm3",
            CM3,
            50.0,
            closed(0.0, 1e6),
            "V0",
            "dead volume",
            "Fluid in each chamber and its port with the piston at that chamber's end.",
        ),
        Row::element(
            "leakage_lpm_per_mpa",
            LPM_PER_MPA,
            0.0,
            closed(0.0, 1e3),
            "CL",
            "leakage",
            "Leakage across the piston, from a to b, per MPa of pressure difference.",
        ),
        Row::element(
            "mass_kg",
            KG,
            200.0,
            positive(1e7),
            "m",
            "mass",
            "Moving mass: piston, rod and what they carry.",
        )
        .with_knob(10.0, 5000.0),
        Row::element(
            "viscous_n_s_per_m",
            N_S_PER_M,
            2000.0,
            closed(0.0, 1e9),
            "b",
            "viscous",
            "Viscous friction of seals and guides.",
        ),
        Row::element(
            "coulomb_n",
            NEWTON,
            100.0,
            closed(0.0, 1e8),
            "Fc",
            "Coulomb",
            "Coulomb (dry) friction of the seals.",
        ),
        Row::element(
            "load_n",
            NEWTON,
            0.0,
            closed(-1e9, 1e9),
            "FL",
            "load",
            "Load force against extension (a lifted weight is m·g).",
        )
        .with_knob(0.0, 50_000.0),
        Row::element(
            "position_mm",
            MM,
            0.0,
            closed(0.0, 1e5),
            "x0",
            "start",
            "Piston position at t = 0 (0 fully retracted).",
        ),
        Row::element(
            "cushion_mm",
            MM,
            20.0,
            closed(0.0, 1e4),
            "lc",
            "cushion",
            "Length of the cushion at each end of the stroke.",
        ),
        Row::element(
            "cushion_n_s_per_m",
            N_S_PER_M,
            1e5,
            closed(0.0, 1e10),
            "bc",
            "cushioning",
            "Damping of a cushion with the piston at its end.",
        ),
    ],
    choices: &[],
    source: false,
    build: |v| {
        let piston = v.si("piston_diameter_mm");
        let rod = v.si("rod_diameter_mm");
        if rod >= piston {
            return Err((
                "rod_diameter_mm",
                "the rod must be thinner than the piston".to_owned(),
            ));
        }
        let stroke = v.si("stroke_mm");
        let start = v.si("position_mm");
        if start > stroke {
            return Err((
                "position_mm",
                "the piston must start within its stroke".to_owned(),
            ));
        }
        let cushion = v.si("cushion_mm");
        if 2.0 * cushion > stroke {
            return Err((
                "cushion_mm",
                "the two cushions must fit in the stroke".to_owned(),
            ));
        }
        Ok(Box::new(Cylinder {
            cap_area_m2: circle_area(piston),
            rod_area_m2: circle_area(piston) - circle_area(rod),
            stroke_m: stroke,
            dead_volume_m3: v.si("dead_volume_cm3"),
            leakage_m3_per_s_pa: v.si("leakage_lpm_per_mpa"),
            mass_kg: v.si("mass_kg"),
            viscous_n_s_per_m: v.si("viscous_n_s_per_m"),
            coulomb_n: v.si("coulomb_n"),
            load_n: v.si("load_n"),
            start_m: start,
            cushion_m: cushion,
            cushion_n_s_per_m: v.si("cushion_n_s_per_m"),
        }))
    },
};

/// A cylinder, in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    /// Cap-side area A_a [m²].
    pub cap_area_m2: f64,
    /// Rod-side (annulus) area A_b [m²].
    pub rod_area_m2: f64,
    /// Stroke x_max [m].
    pub stroke_m: f64,
    /// Dead volume of each chamber V_0 [m³].
    pub dead_volume_m3: f64,
    /// Leakage across the piston C_L [m³/(s·Pa)].
    pub leakage_m3_per_s_pa: f64,
    /// Moving mass m [kg].
    pub mass_kg: f64,
    /// Viscous friction b [N·s/m].
    pub viscous_n_s_per_m: f64,
    /// Coulomb friction F_c [N].
    pub coulomb_n: f64,
    /// Load force F_L [N], against extension.
    pub load_n: f64,
    /// Position at t = 0 [m].
    pub start_m: f64,
    /// Cushion length l_c [m].
    pub cushion_m: f64,
    /// Cushion damping at full depth b_c [N·s/m].
    pub cushion_n_s_per_m: f64,
}

/// Moving, or at rest between the stops.
pub const FREE: u8 = 0;
/// Held on the bottom stop (x = 0).
pub const AT_BOTTOM: u8 = 1;
/// Held on the top stop (x = x_max).
pub const AT_TOP: u8 = 2;

impl Cylinder {
    /// The hydraulic force F_h [N].
    pub fn hydraulic_force_n(&self, p: &[f64]) -> f64 {
        p[0] * self.cap_area_m2 - p[1] * self.rod_area_m2
    }

    /// The cushions' damping at position `x` [N·s/m].
    fn cushion_damping(&self, x: f64) -> f64 {
        if self.cushion_m <= 0.0 {
            return 0.0;
        }
        let depth = (self.cushion_m - x).max(0.0) + (x - (self.stroke_m - self.cushion_m)).max(0.0);
        let share = depth / self.cushion_m;
        self.cushion_n_s_per_m * share * share
    }

    /// ∂(cushion damping)/∂x [N·s/m²].
    fn cushion_damping_slope(&self, x: f64) -> f64 {
        if self.cushion_m <= 0.0 {
            return 0.0;
        }
        let (low, high) = (self.cushion_m - x, x - (self.stroke_m - self.cushion_m));
        let depth = low.max(0.0) + high.max(0.0);
        let depth_slope = if low > 0.0 { -1.0 } else { 0.0 } + if high > 0.0 { 1.0 } else { 0.0 };
        2.0 * self.cushion_n_s_per_m * depth * depth_slope / (self.cushion_m * self.cushion_m)
    }

    /// The net force on the moving mass while it is free [N].
    pub fn net_force_n(&self, p: &[f64], x: f64, v: f64) -> f64 {
        self.hydraulic_force_n(p)
            - self.load_n
            - self.viscous_n_s_per_m * v
            - self.coulomb_n * (v / COULOMB_SMOOTHING_M_S).tanh()
            - self.cushion_damping(x) * v
    }
}

impl Element for Cylinder {
    fn states(&self) -> usize {
        2
    }

    fn max_events(&self) -> usize {
        2
    }

    fn initial(&self, _: &[f64], s: &mut [f64]) -> u8 {
        s[0] = self.start_m;
        s[1] = 0.0;
        if self.start_m <= 0.0 {
            AT_BOTTOM
        } else if self.start_m >= self.stroke_m {
            AT_TOP
        } else {
            FREE
        }
    }

    fn scale(&self, s: &mut [f64]) {
        s[0] = self.stroke_m * 0.01;
        s[1] = 0.1;
    }

    fn compliance(&self, ctx: &Ctx, _: u8, p: &[f64], s: &[f64], c: &mut [f64]) {
        let x = s[0];
        c[0] = (self.dead_volume_m3 + self.cap_area_m2 * x) / ctx.fluid.bulk_modulus_pa(p[0]);
        c[1] = (self.dead_volume_m3 + self.rod_area_m2 * (self.stroke_m - x))
            / ctx.fluid.bulk_modulus_pa(p[1]);
    }

    fn eval(&self, _: &Ctx, mode: u8, _: f64, p: &[f64], s: &[f64], q: &mut [f64], ds: &mut [f64]) {
        let (x, v) = (s[0], s[1]);
        let leak = self.leakage_m3_per_s_pa * (p[0] - p[1]);
        q[0] = self.cap_area_m2 * v + leak;
        q[1] = -self.rod_area_m2 * v - leak;
        if mode == FREE {
            ds[0] = v;
            ds[1] = self.net_force_n(p, x, v) / self.mass_kg;
        } else {
            ds[0] = 0.0;
            ds[1] = 0.0;
        }
    }

    fn partials(
        &self,
        _: &Ctx,
        mode: u8,
        _: f64,
        _: &[f64],
        s: &[f64],
        out: &mut dyn FnMut(usize, usize, f64),
    ) -> bool {
        // Local columns: pa 0, pb 1, x 2, v 3; rows: q_a 0, q_b 1, dx/dt 2, dv/dt 3.
        let (x, v) = (s[0], s[1]);
        let cl = self.leakage_m3_per_s_pa;
        for (row, sign) in [(0, 1.0), (1, -1.0)] {
            out(row, 0, sign * cl);
            out(row, 1, -sign * cl);
        }
        out(0, 3, self.cap_area_m2);
        out(1, 3, -self.rod_area_m2);
        if mode == FREE {
            let m = self.mass_kg;
            let sech = 1.0 / (v / COULOMB_SMOOTHING_M_S).cosh();
            out(2, 3, 1.0);
            out(3, 0, self.cap_area_m2 / m);
            out(3, 1, -self.rod_area_m2 / m);
            out(3, 2, -self.cushion_damping_slope(x) * v / m);
            out(
                3,
                3,
                -(self.viscous_n_s_per_m
                    + self.coulomb_n * sech * sech / COULOMB_SMOOTHING_M_S
                    + self.cushion_damping(x))
                    / m,
            );
        }
        true
    }

    fn compliance_partials(
        &self,
        ctx: &Ctx,
        _: u8,
        p: &[f64],
        s: &[f64],
        out: &mut dyn FnMut(usize, usize, f64),
    ) {
        let x = s[0];
        let va = self.dead_volume_m3 + self.cap_area_m2 * x;
        let vb = self.dead_volume_m3 + self.rod_area_m2 * (self.stroke_m - x);
        out(0, 0, volume_compliance_slope(ctx, va, p[0]));
        out(0, 2, self.cap_area_m2 / ctx.fluid.bulk_modulus_pa(p[0]));
        out(1, 1, volume_compliance_slope(ctx, vb, p[1]));
        out(1, 2, -self.rod_area_m2 / ctx.fluid.bulk_modulus_pa(p[1]));
    }

    fn events(&self, _: &Ctx, mode: u8, _: f64, p: &[f64], s: &[f64], g: &mut [f64]) -> usize {
        let push = self.hydraulic_force_n(p) - self.load_n;
        match mode {
            FREE => {
                g[0] = s[0];
                g[1] = self.stroke_m - s[0];
                2
            }
            AT_BOTTOM => {
                g[0] = self.coulomb_n - push;
                1
            }
            _ => {
                g[0] = push + self.coulomb_n;
                1
            }
        }
    }

    fn reconcile(&self, mode: &mut u8, s: &mut [f64]) {
        let x = s[0].clamp(0.0, self.stroke_m);
        let at = if x <= 0.0 {
            AT_BOTTOM
        } else if x >= self.stroke_m {
            AT_TOP
        } else {
            FREE
        };
        if at != FREE || *mode != FREE {
            s[1] = 0.0;
        }
        s[0] = x;
        *mode = at;
    }

    fn on_event(&self, index: usize, mode: &mut u8, _: f64, s: &mut [f64]) {
        *mode = match (*mode, index) {
            (FREE, 0) => {
                s[0] = 0.0;
                s[1] = 0.0;
                AT_BOTTOM
            }
            (FREE, _) => {
                s[0] = self.stroke_m;
                s[1] = 0.0;
                AT_TOP
            }
            _ => FREE,
        };
    }

    fn signals(&self) -> &'static [Signal] {
        const SIGNALS: &[Signal] = &[
            Signal::of(Quantity::Position),
            Signal::of(Quantity::Velocity),
            Signal::part(Quantity::Flow, "a"),
            Signal::part(Quantity::Flow, "b"),
            Signal::of(Quantity::Force),
        ];
        SIGNALS
    }

    fn signal_values(
        &self,
        _: &Ctx,
        _: u8,
        _: f64,
        p: &[f64],
        s: &[f64],
        q: &[f64],
        out: &mut [f64],
    ) {
        out[0] = s[0];
        out[1] = s[1];
        out[2] = q[0];
        out[3] = q[1];
        out[4] = self.hydraulic_force_n(p);
    }

    fn mode_name(&self, mode: u8) -> &'static str {
        match mode {
            FREE => "free",
            AT_BOTTOM => "at the bottom stop",
            _ => "at the top stop",
        }
    }
}
