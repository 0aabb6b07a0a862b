//! The planetary hydraulic motor (PRG-22): its flows, eqs. (2)/(4), and its torque, eq. (7).
//!
//! ```text
//! Q20 = V2/(2π) · ω2                     geometric flow
//! Q21 = C21 · kL · (p1 − p0')            leakage to the case (drain)
//! Q22 = C22 · kL · (p1 − p2)             cross-port flow-over
//! Q24 = C2 · |ω2| / E · (p1 − p2)        compression/deformation flow, C2 a volume
//! M2  = V2/(2π) · ηm · (p1 − p2)         shaft torque
//! ```
//!
//! Q24 takes |ω2| so that a shaft driven backwards by an active load still loses, not gains,
//! fluid to compression (the paper writes ω2; the two agree for ω2 ≥ 0). The motor's cavity
//! (V2 + V20)/2 is part of the compressed volume. The shaft's motion and the load are in
//! load.rs and the pressure node in mod.rs.
//!
//! Discontinuities: none here; the shaft at rest is a mode of the load (load.rs).
//!
//! As an element of a circuit (`kind = "motor"`, ports `a` and `b`) the motor carries its shaft
//! and its load: q = V2/(2π)·ω2 + CL·(p_a − p_b) + C2·|ω2|/E·(p_a − p_b),
//! M2 = V2/(2π)·ηm·(p_a − p_b), J·dω2/dt = M2 − Mc(t), with the load law and the shaft's modes of
//! load.rs, and its own volume (V2 + V20)/2 compressed at port a: with the paper's coefficients
//! (CL = (C21 + C22)·kL, b on the tank) it is eqs. (2)/(4) and (7) above.

use super::element::{
    Ctx, Element, ElementChoice, Kind, Quantity, Signal, closed, positive, volume_compliance_slope,
};
use super::load::{Load, ShaftMode};
use crate::params::LoadKind;
use crate::params::table::Row;
use crate::params::units::{CM3, CM3_PER_REV, HERTZ, KG_M2, LPM_PER_MPA, NM, NUMBER, SECOND};

/// The planetary motor's constants of eqs. (2)/(4) and (7), in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motor {
    /// Displacement V2/(2π) [m³/rad].
    pub displacement_m3_per_rad: f64,
    /// Inactive volume V20 [m³].
    pub inactive_volume_m3: f64,
    /// Compression coefficient C2 [m³].
    pub c2_m3: f64,
    /// Case leakage conductance C21·kL [m³/(s·Pa)].
    pub leak_m3_per_s_pa: f64,
    /// Cross-port conductance C22·kL [m³/(s·Pa)].
    pub flow_over_m3_per_s_pa: f64,
    /// Mechanical efficiency ηm.
    pub mech_efficiency: f64,
    /// Inertia of the rotating masses J [kg·m²].
    pub inertia_kg_m2: f64,
}

impl Motor {
    /// Geometric flow Q20 [m³/s].
    pub fn geometric_flow(&self, omega2: f64) -> f64 {
        self.displacement_m3_per_rad * omega2
    }
    /// Case leakage Q21 [m³/s].
    pub fn leakage(&self, p1_pa: f64, drain_pa: f64) -> f64 {
        self.leak_m3_per_s_pa * (p1_pa - drain_pa)
    }
    /// Cross-port flow-over Q22 [m³/s].
    pub fn flow_over(&self, dp_pa: f64) -> f64 {
        self.flow_over_m3_per_s_pa * dp_pa
    }
    /// Compression/deformation flow Q24 [m³/s].
    pub fn compression_flow(&self, omega2: f64, dp_pa: f64, modulus_pa: f64) -> f64 {
        self.c2_m3 * omega2.abs() / modulus_pa * dp_pa
    }
    /// Shaft torque M2 [N·m].
    pub fn torque(&self, dp_pa: f64) -> f64 {
        self.displacement_m3_per_rad * self.mech_efficiency * dp_pa
    }
    /// The motor's share of the compressed volume, (V2 + V20)/2 [m³].
    pub fn node_volume_m3(&self) -> f64 {
        0.5 * (std::f64::consts::TAU * self.displacement_m3_per_rad + self.inactive_volume_m3)
    }
}

/// The kind `motor`: the shaft and its load are the element's.
pub(crate) static KIND: Kind = Kind {
    name: "motor",
    summary: "a hydraulic motor with its shaft and load law (eq. 12, reactive or active)",
    ports: &["a", "b"],
    rows: &[
        Row::element(
            "displacement_cm3",
            CM3_PER_REV,
            160.0,
            positive(1e6),
            "V2",
            "displacement",
            "Working volume per revolution.",
        )
        .with_knob(20.0, 1000.0),
        Row::element(
            "inertia_kg_m2",
            KG_M2,
            3.6,
            positive(1e6),
            "J",
            "inertia",
            "Moment of inertia of the shaft and what it drives.",
        )
        .with_knob(0.1, 20.0),
        Row::element(
            "mech_efficiency",
            NUMBER,
            0.9,
            closed(0.01, 1.0),
            "ηm",
            "efficiency",
            "Mechanical efficiency: the share of the ideal torque the shaft gives.",
        ),
        Row::element(
            "leakage_lpm_per_mpa",
            LPM_PER_MPA,
            0.05,
            closed(0.0, 1e3),
            "CL",
            "leakage",
            "Leakage from a to b past the motor per MPa of pressure drop.",
        ),
        Row::element(
            "load_torque_nm",
            NM,
            365.0,
            closed(0.0, 1e7),
            "Mc0",
            "load",
            "Steady resistance moment of the load, eq. (12).",
        )
        .with_knob(0.0, 3000.0),
        Row::element(
            "load_rise_s",
            SECOND,
            0.0,
            closed(0.0, 100.0),
            "T",
            "rise",
            "Rise time of the load moment (0: a step at t = 0).",
        ),
        Row::element(
            "load_ripple_nm",
            NM,
            0.0,
            closed(0.0, 1e7),
            "Mω",
            "ripple",
            "Amplitude of the load's sinusoidal ripple.",
        ),
        Row::element(
            "load_ripple_hz",
            HERTZ,
            2.0,
            closed(0.0, 1e4),
            "ΩL/2π",
            "ripple frequency",
            "Frequency of the load's ripple.",
        ),
        Row::element(
            "compression_cm3",
            CM3,
            0.0,
            closed(0.0, 1e6),
            "C2",
            "compression",
            "Compression and deformation coefficient: a loss C2·|ω2|/E·Δp, as eq. (4)'s Q24.",
        ),
        Row::element(
            "volume_cm3",
            CM3,
            0.0,
            closed(0.0, 1e6),
            "(V2 + V20)/2",
            "volume",
            "The motor's own volume compressed at port a's pressure.",
        ),
    ],
    choices: &[ElementChoice {
        field: "load",
        words: &["reactive", "active"],
        help: "reactive: a resistance that holds the shaft at rest while |M2| ≤ Mc; active: a hanging load that pulls whatever the shaft does",
    }],
    source: false,
    build: |v| {
        Ok(Box::new(MotorElement {
            motor: Motor {
                displacement_m3_per_rad: v.si("displacement_cm3"),
                inactive_volume_m3: 0.0,
                c2_m3: v.si("compression_cm3"),
                leak_m3_per_s_pa: v.si("leakage_lpm_per_mpa"),
                flow_over_m3_per_s_pa: 0.0,
                mech_efficiency: v.si("mech_efficiency"),
                inertia_kg_m2: v.si("inertia_kg_m2"),
            },
            load: Load {
                kind: if v.word("load") == "active" {
                    LoadKind::Active
                } else {
                    LoadKind::Reactive
                },
                torque_nm: v.si("load_torque_nm"),
                rise_time_s: v.si("load_rise_s"),
                ripple_nm: v.si("load_ripple_nm"),
                ripple_rad_s: std::f64::consts::TAU * v.si("load_ripple_hz"),
            },
            volume_m3: v.si("volume_cm3"),
        }))
    },
};

/// The motor as a circuit's element: its flows, shaft and load, in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorElement {
    /// The flows and torque (leakage a → b in `leak_m3_per_s_pa`).
    pub motor: Motor,
    /// The resistance moment's law on its shaft, eq. (12), and how it acts (reactive, active).
    pub load: Load,
    /// The volume it adds to port a's node [m³].
    pub volume_m3: f64,
}

fn shaft_mode(mode: u8) -> ShaftMode {
    if mode == 1 {
        ShaftMode::Stuck
    } else {
        ShaftMode::Turning
    }
}

fn shaft_code(mode: ShaftMode) -> u8 {
    match mode {
        ShaftMode::Turning => 0,
        ShaftMode::Stuck => 1,
    }
}

impl Element for MotorElement {
    fn states(&self) -> usize {
        1
    }

    fn max_events(&self) -> usize {
        1
    }

    fn initial(&self, _: &[f64], s: &mut [f64]) -> u8 {
        s[0] = 0.0;
        shaft_code(self.load.initial_mode())
    }

    fn scale(&self, s: &mut [f64]) {
        s[0] = 1.0;
    }

    fn time_dependent(&self) -> bool {
        self.load.rise_time_s > 0.0 || self.load.ripple_nm > 0.0
    }

    fn reconcile(&self, mode: &mut u8, s: &mut [f64]) {
        *mode = match self.load.kind {
            LoadKind::Active => shaft_code(ShaftMode::Turning),
            LoadKind::Reactive if s[0] <= 0.0 => {
                s[0] = 0.0;
                shaft_code(ShaftMode::Stuck)
            }
            LoadKind::Reactive => shaft_code(ShaftMode::Turning),
        };
    }

    fn compliance(&self, ctx: &Ctx, _: u8, p: &[f64], _: &[f64], c: &mut [f64]) {
        // Most circuits give it no volume of its own: no modulus to evaluate then.
        if self.volume_m3 > 0.0 {
            c[0] = self.volume_m3 / ctx.fluid.bulk_modulus_pa(p[0]);
        }
    }

    fn eval(
        &self,
        ctx: &Ctx,
        mode: u8,
        t: f64,
        p: &[f64],
        s: &[f64],
        q: &mut [f64],
        ds: &mut [f64],
    ) {
        let dp = p[0] - p[1];
        let mut flow = self.motor.geometric_flow(s[0]) + self.motor.leakage(p[0], p[1]);
        if self.motor.c2_m3 > 0.0 {
            flow += self
                .motor
                .compression_flow(s[0], dp, ctx.fluid.bulk_modulus_pa(p[0]));
        }
        q[0] = flow;
        q[1] = -flow;
        ds[0] = self.load.acceleration(
            shaft_mode(mode),
            self.motor.inertia_kg_m2,
            self.motor.torque(dp),
            self.load.resistance_nm(t),
        );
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
        let m = &self.motor;
        let (dp, omega) = (p[0] - p[1], s[0]);
        let (mut d_a, mut d_b, mut d_w) = (
            m.leak_m3_per_s_pa,
            -m.leak_m3_per_s_pa,
            m.displacement_m3_per_rad,
        );
        if m.c2_m3 > 0.0 {
            let (e, slope) = ctx.fluid.bulk_modulus_and_slope(p[0]);
            let per = m.c2_m3 * omega.abs() / e;
            d_a += per - m.c2_m3 * omega.abs() * dp * slope / (e * e);
            d_b -= per;
            d_w += m.c2_m3 * omega.signum() / e * dp;
        }
        for (col, v) in [(0, d_a), (1, d_b), (2, d_w)] {
            out(0, col, v);
            out(1, col, -v);
        }
        if shaft_mode(mode) == ShaftMode::Turning {
            let per_pa = m.displacement_m3_per_rad * m.mech_efficiency / m.inertia_kg_m2;
            out(2, 0, per_pa);
            out(2, 1, -per_pa);
        }
        true
    }

    fn compliance_partials(
        &self,
        ctx: &Ctx,
        _: u8,
        p: &[f64],
        _: &[f64],
        out: &mut dyn FnMut(usize, usize, f64),
    ) {
        if self.volume_m3 > 0.0 {
            out(0, 0, volume_compliance_slope(ctx, self.volume_m3, p[0]));
        }
    }

    fn events(&self, _: &Ctx, mode: u8, t: f64, p: &[f64], s: &[f64], g: &mut [f64]) -> usize {
        let m2 = self.motor.torque(p[0] - p[1]);
        match self
            .load
            .event(shaft_mode(mode), s[0], m2, || self.load.resistance_nm(t))
        {
            Some(value) => {
                g[0] = value;
                1
            }
            None => 0,
        }
    }

    fn on_event(&self, _: usize, mode: &mut u8, _: f64, s: &mut [f64]) {
        let mut shaft = shaft_mode(*mode);
        self.load.on_event(&mut shaft, &mut s[0]);
        *mode = shaft_code(shaft);
    }

    fn signals(&self) -> &'static [Signal] {
        const SIGNALS: &[Signal] = &[
            Signal::of(Quantity::Speed),
            Signal::of(Quantity::Torque),
            Signal::of(Quantity::Flow),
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
        out[1] = self.motor.torque(p[0] - p[1]);
        out[2] = q[0];
    }

    fn mode_name(&self, mode: u8) -> &'static str {
        if mode == 1 {
            "held by its load"
        } else {
            "turning"
        }
    }
}
