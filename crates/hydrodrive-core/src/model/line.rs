//! A hydraulic line (pipe or hose) from a to b as a chain of lumped segments, so that pressure
//! waves travel along it at c = √(E/ρ): the wave processes of a long line.
//!
//! ```text
//! n segments of length Δl = L/n, area A = π·d²/4, volume Vs = A·Δl
//! flow in segment i (from point i−1 to point i), i = 1 … n:
//!     ρ·Δl/A · dq_i/dt = p_{i−1} − p_i − Δp_f(q_i)                      inertance ρ·Δl/A
//! pressure at inner point i = 1 … n−1:
//!     Vs/E(p_i) · dp_i/dt = q_i − q_{i+1}                               capacitance Vs/E
//! p_0 = p_a, p_n = p_b; each end adds Vs/2 to its node's volume
//! Δp_f = max(laminar 32·μ·Δl·v/d², Blasius 0.316·Re^(−¼)·(Δl/d)·ρ·v·|v|/2),  v = q/A, Re = |v|·d/ν
//! ```
//!
//! The chain is the lumped-parameter line of the textbooks (Merritt, *Hydraulic Control
//! Systems*, on lumped line models; Manring, *Hydraulic Control Systems*, on line dynamics):
//! inertance and friction on the flows, capacitance on the points between them, half a
//! segment's volume at each end. Its lowest mode
//! rings at the line's own period, 4L/c between a constant-pressure end and a closed one, 2L/c
//! between two closed (or two constant-pressure) ends, and a fast closure at one end raises the
//! pressure there by Joukowsky's ρ·c·Δv.
//!
//! The number of segments: the user's `segments`, or (0) from the highest frequency to resolve:
//! n = ⌈8·L·f_max / c⌉ (8 segments a wavelength of f_max, which keeps the chain's first
//! modes within a few per cent of the line's), c at 10 MPa, between 1 and 30.
//!
//! Assumptions: a rigid wall (no hose expansion: c is the fluid's), steady-flow friction
//! (no frequency-dependent friction: the ringing decays slower than in a real line), the
//! friction law switching from laminar to turbulent where the two meet (Re ≈ 1190; continuous,
//! with a kink). Switches: none.

use super::element::{
    Ctx, Element, Kind, Quantity, Signal, circle_area, closed, positive, volume_compliance_slope,
};
use crate::params::table::Row;
use crate::params::units::{HERTZ, METRE, MM, NUMBER};

/// The most segments a line may have.
pub const MAX_SEGMENTS: usize = 30;

/// The pressure at which the segment rule takes the wave speed [Pa].
pub const RULE_PRESSURE_PA: f64 = 10e6;

/// The kind `line`.
pub(crate) static KIND: Kind = Kind {
    name: "line",
    summary: "a pipe or hose as lumped segments: pressure waves at c = √(E/ρ), friction",
    ports: &["a", "b"],
    rows: &[
        Row::element(
            "length_m",
            METRE,
            10.0,
            positive(10_000.0),
            "L",
            "length",
            "Length of the line: its waves take L/c to run from end to end.",
        )
        .with_knob(0.5, 100.0),
        Row::element(
            "diameter_mm",
            MM,
            20.0,
            positive(1000.0),
            "d",
            "bore",
            "Inner diameter of the line.",
        )
        .with_knob(4.0, 50.0),
        Row::element(
            "segments",
            NUMBER,
            0.0,
            closed(0.0, MAX_SEGMENTS as f64),
            "n",
            "segments",
            "Lumped segments of the line; 0 picks them from the highest frequency to resolve.",
        )
        .whole_only(),
        Row::element(
            "max_frequency_hz",
            HERTZ,
            200.0,
            positive(1e5),
            "fmax",
            "resolve",
            "With segments = 0: the highest frequency the chain resolves (8 segments a wavelength).",
        ),
    ],
    choices: &[],
    source: false,
    build: |v| {
        let length_m = v.si("length_m");
        let diameter_m = v.si("diameter_mm");
        let given = v.si("segments");
        if given.fract() != 0.0 {
            return Err((
                "segments",
                format!("segments must be a whole number, not {given}"),
            ));
        }
        let fluid = v.ctx.fluid;
        let c = (fluid.bulk_modulus_pa(RULE_PRESSURE_PA) / fluid.density_kg_m3).sqrt();
        let segments = if given >= 1.0 {
            given as usize
        } else {
            segments_for(length_m, v.si("max_frequency_hz"), c)
        };
        Ok(Box::new(Line {
            length_m,
            diameter_m,
            segments,
        }))
    },
};

/// The rule for the number of segments: 8 a wavelength of `f_max_hz` at wave speed `c_m_s`.
pub fn segments_for(length_m: f64, f_max_hz: f64, c_m_s: f64) -> usize {
    let n = (8.0 * length_m * f_max_hz / c_m_s).ceil();
    if n.is_finite() {
        (n as usize).clamp(1, MAX_SEGMENTS)
    } else {
        MAX_SEGMENTS
    }
}

/// A line, in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    /// Length L [m].
    pub length_m: f64,
    /// Inner diameter d [m].
    pub diameter_m: f64,
    /// Segments n.
    pub segments: usize,
}

impl Line {
    fn area_m2(&self) -> f64 {
        circle_area(self.diameter_m)
    }

    fn segment_m(&self) -> f64 {
        self.length_m / self.segments as f64
    }

    /// The friction drop over one segment at flow `q` [Pa], signed with the flow.
    pub fn friction_pa(&self, ctx: &Ctx, q_m3_s: f64) -> f64 {
        self.friction_and_slope(ctx, q_m3_s).0
    }

    /// The friction drop [Pa] and its slope ∂Δp_f/∂q [Pa·s/m³]: the laminar law's is constant,
    /// Blasius's, Δp_f ∝ v·|v|^¾, is 7/4 of Δp_f/q.
    fn friction_and_slope(&self, ctx: &Ctx, q_m3_s: f64) -> (f64, f64) {
        let d = self.diameter_m;
        let dl = self.segment_m();
        let a = self.area_m2();
        let v = q_m3_s / a;
        let laminar_per_v = 32.0 * ctx.dynamic_viscosity_pa_s() * dl / (d * d);
        let laminar = laminar_per_v * v;
        let re = v.abs() * d / ctx.viscosity_m2_s;
        if re <= 1.0 {
            return (laminar, laminar_per_v / a);
        }
        let turbulent =
            0.316 / re.sqrt().sqrt() * (dl / d) * ctx.fluid.density_kg_m3 * v * v.abs() / 2.0;
        if turbulent.abs() > laminar.abs() {
            (turbulent, 1.75 * turbulent / q_m3_s)
        } else {
            (laminar, laminar_per_v / a)
        }
    }

    /// Where segment `k`'s flow (k = 1 … n) is among the line's states: the states alternate
    /// q_1, p_1, q_2, p_2, …, q_n, so that each couples only to its neighbours (a narrow band).
    fn flow_at(k: usize) -> usize {
        2 * k - 2
    }

    /// Where inner point `i`'s pressure (i = 1 … n−1) is among the line's states.
    fn pressure_at(i: usize) -> usize {
        2 * i - 1
    }

    /// The local index (ports a, b, then the states) of point `i`'s pressure, 0 = a … n = b.
    fn point_index(&self, i: usize) -> usize {
        match i {
            0 => 0,
            _ if i == self.segments => 1,
            _ => 2 + Self::pressure_at(i),
        }
    }

    /// The pressure at point `i` (0 = a … n = b).
    fn point(&self, p: &[f64], s: &[f64], i: usize) -> f64 {
        match i {
            0 => p[0],
            _ if i == self.segments => p[1],
            _ => s[Self::pressure_at(i)],
        }
    }
}

impl Element for Line {
    fn states(&self) -> usize {
        2 * self.segments - 1
    }

    fn initial(&self, p: &[f64], s: &mut [f64]) -> u8 {
        let n = self.segments;
        for k in 1..=n {
            s[Self::flow_at(k)] = 0.0;
        }
        for i in 1..n {
            s[Self::pressure_at(i)] = p[0] + (p[1] - p[0]) * i as f64 / n as f64;
        }
        0
    }

    fn scale(&self, s: &mut [f64]) {
        let n = self.segments;
        for k in 1..=n {
            s[Self::flow_at(k)] = self.area_m2() * 0.1;
        }
        for i in 1..n {
            s[Self::pressure_at(i)] = 1e6;
        }
    }

    fn compliance(&self, ctx: &Ctx, _: u8, p: &[f64], _: &[f64], c: &mut [f64]) {
        let half = 0.5 * self.area_m2() * self.segment_m();
        c[0] = half / ctx.fluid.bulk_modulus_pa(p[0]);
        c[1] = half / ctx.fluid.bulk_modulus_pa(p[1]);
    }

    fn partials(
        &self,
        ctx: &Ctx,
        _: u8,
        _: f64,
        _: &[f64],
        s: &[f64],
        out: &mut dyn FnMut(usize, usize, f64),
    ) -> bool {
        let n = self.segments;
        let a = self.area_m2();
        let dl = self.segment_m();
        let per_inertance = a / (ctx.fluid.density_kg_m3 * dl);
        let vs = a * dl;
        let flow = |k: usize| 2 + Self::flow_at(k);
        out(0, flow(1), 1.0);
        out(1, flow(n), -1.0);
        for k in 1..=n {
            let row = flow(k);
            out(row, self.point_index(k - 1), per_inertance);
            out(row, self.point_index(k), -per_inertance);
            let (_, slope) = self.friction_and_slope(ctx, s[Self::flow_at(k)]);
            out(row, row, -per_inertance * slope);
        }
        for i in 1..n {
            let row = 2 + Self::pressure_at(i);
            let (e, e_slope) = ctx.fluid.bulk_modulus_and_slope(s[Self::pressure_at(i)]);
            let net = s[Self::flow_at(i)] - s[Self::flow_at(i + 1)];
            out(row, row, e_slope / vs * net);
            out(row, flow(i), e / vs);
            out(row, flow(i + 1), -e / vs);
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
        let half = 0.5 * self.area_m2() * self.segment_m();
        for (port, p) in p.iter().enumerate().take(2) {
            out(port, port, volume_compliance_slope(ctx, half, *p));
        }
    }

    fn eval(&self, ctx: &Ctx, _: u8, _: f64, p: &[f64], s: &[f64], q: &mut [f64], ds: &mut [f64]) {
        let n = self.segments;
        let a = self.area_m2();
        let dl = self.segment_m();
        let per_inertance = a / (ctx.fluid.density_kg_m3 * dl);
        let vs = a * dl;
        for k in 1..=n {
            let qk = s[Self::flow_at(k)];
            let drive = self.point(p, s, k - 1) - self.point(p, s, k) - self.friction_pa(ctx, qk);
            ds[Self::flow_at(k)] = per_inertance * drive;
        }
        for i in 1..n {
            let pi = s[Self::pressure_at(i)];
            let net = s[Self::flow_at(i)] - s[Self::flow_at(i + 1)];
            ds[Self::pressure_at(i)] = ctx.fluid.bulk_modulus_pa(pi) / vs * net;
        }
        q[0] = s[Self::flow_at(1)];
        q[1] = -s[Self::flow_at(n)];
    }

    /// A segment's flow depends on the pressures at its ends and on itself; an inner point's
    /// pressure on itself and the flows on either side; a port on its own pressure and its end
    /// segment's flow. Local indices: ports a = 0, b = 1, then the states.
    fn coupled(&self, row: usize, col: usize) -> bool {
        let n = self.segments;
        let flow = |k: usize| 2 + Self::flow_at(k);
        let deps: [usize; 3] = match row {
            0 => [0, flow(1), flow(1)],
            1 => [1, flow(n), flow(n)],
            r if (r - 2).is_multiple_of(2) => {
                let k = (r - 2) / 2 + 1;
                [self.point_index(k - 1), self.point_index(k), r]
            }
            r => {
                let i = (r - 2).div_ceil(2);
                [r, flow(i), flow(i + 1)]
            }
        };
        deps.contains(&col)
    }

    fn signals(&self) -> &'static [Signal] {
        const SIGNALS: &[Signal] = &[
            Signal::part(Quantity::Flow, "a"),
            Signal::part(Quantity::Flow, "b"),
            Signal::part(Quantity::Pressure, "mid"),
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
        let n = self.segments;
        out[0] = q[0];
        out[1] = -q[1];
        out[2] = if n.is_multiple_of(2) {
            self.point(p, s, n / 2)
        } else {
            0.5 * (self.point(p, s, n / 2) + self.point(p, s, n / 2 + 1))
        };
    }
}
