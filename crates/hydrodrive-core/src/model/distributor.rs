//! A 4/3 directional valve (distributor): ports P, T, A, B, a spool whose position follows a
//! time law, each metering edge an orifice of the spool's opening.
//!
//! ```text
//! u(t) = u_from → u_to, linearly from t_s over Δt (a step when Δt = 0);  x = u·x_max
//! u > 0: P → A and B → T open,  h = max(0, x − x_o);   u < 0: P → B and A → T, h = max(0, −x − x_o)
//! q_edge = Cd·π·D·h·√(2/ρ) · Δp / (Δp² + Δp_t²)^¼                  each edge an orifice
//! centre (|x| < x_o), passages of area A_c·(1 − |x|/x_o):
//!     closed: none;   open: P, A, B → T;   tandem: P → T (A, B blocked)
//! ```
//!
//! The edges are those of Merritt's critical-centre and overlapped spool valves (*Hydraulic
//! Control Systems*, ch. 5), full-annulus ports (area gradient π·D), and the centre positions
//! those of ISO 1219-1's 4/3 valves. u = 1 is the spool fully to the P → A side.
//!
//! Switches: none as modes. The openings have kinks where |x| passes x_o (an edge starts to
//! open, the centre passages close) and 0, and the time law at its start and end: all are known
//! times of the law, so they are breakpoints the solver steps onto. Assumptions: no spool
//! dynamics (the law is the spool's position), no flow forces, no leakage past a covered edge
//! (a closed centre blocks A and B completely).

use super::element::{
    Ctx, EDGE_LAMINAR_DP_PA, Element, ElementChoice, Kind, Quantity, Signal, closed, orifice_flow,
    orifice_gain, orifice_slope, positive,
};
use crate::params::table::Row;
use crate::params::units::{MM, MM2, NUMBER, SECOND};

/// The kind `distributor`.
pub(crate) static KIND: Kind = Kind {
    name: "distributor",
    summary: "a 4/3 directional valve (P, T, A, B), closed, open or tandem centre, spool on a time law",
    ports: &["p", "t", "a", "b"],
    rows: &[
        Row::element(
            "spool_diameter_mm",
            MM,
            10.0,
            positive(200.0),
            "D",
            "spool",
            "Spool diameter: each edge opens a full annulus, area π·D·h.",
        ),
        Row::element(
            "stroke_mm",
            MM,
            2.0,
            positive(100.0),
            "xmax",
            "stroke",
            "Spool travel from centre to either end.",
        ),
        Row::element(
            "overlap_mm",
            MM,
            0.2,
            closed(0.0, 100.0),
            "xo",
            "overlap",
            "Travel from centre before an edge starts to open (the centre passages shut over it).",
        ),
        Row::element(
            "centre_area_mm2",
            MM2,
            20.0,
            closed(0.0, 1e5),
            "Ac",
            "centre",
            "Area of each centre passage at centre (open and tandem centres).",
        ),
        Row::element(
            "discharge_coeff",
            NUMBER,
            0.7,
            closed(0.1, 1.0),
            "Cd",
            "discharge",
            "Discharge coefficient of the metering edges.",
        ),
        Row::element(
            "position_from",
            NUMBER,
            1.0,
            closed(-1.0, 1.0),
            "u0",
            "from",
            "Spool position before the switch: 1 P to A, 0 centre, −1 P to B.",
        )
        .with_knob(-1.0, 1.0),
        Row::element(
            "position_to",
            NUMBER,
            0.0,
            closed(-1.0, 1.0),
            "u1",
            "to",
            "Spool position after the switch.",
        )
        .with_knob(-1.0, 1.0),
        Row::element(
            "switch_at_s",
            SECOND,
            1.0,
            closed(0.0, 1e6),
            "ts",
            "at",
            "When the spool starts to move.",
        )
        .with_knob(0.0, 5.0),
        Row::element(
            "switch_time_s",
            SECOND,
            0.005,
            closed(0.0, 1e3),
            "Δt",
            "in",
            "How long the spool takes from one position to the other (0: a step).",
        )
        .with_knob(0.0, 0.1),
    ],
    choices: &[ElementChoice {
        field: "centre",
        words: &["closed", "open", "tandem"],
        help: "closed: every port blocked at centre; open: P, A and B to T; tandem: P to T, A and B blocked",
    }],
    source: false,
    build: |v| {
        let centre = match v.word("centre") {
            "open" => Centre::Open,
            "tandem" => Centre::Tandem,
            _ => Centre::Closed,
        };
        let stroke_m = v.si("stroke_mm");
        let overlap_m = v.si("overlap_mm");
        if overlap_m >= stroke_m {
            return Err((
                "overlap_mm",
                "the overlap must be less than the stroke, or the valve never opens".to_owned(),
            ));
        }
        if centre != Centre::Closed && overlap_m <= 0.0 {
            return Err((
                "overlap_mm",
                "an open or tandem centre needs an overlap over which its passages shut".to_owned(),
            ));
        }
        let mut d = Distributor {
            centre,
            edge_gain_per_m: orifice_gain(
                v.si("discharge_coeff"),
                std::f64::consts::PI * v.si("spool_diameter_mm"),
                v.ctx.fluid.density_kg_m3,
            ),
            centre_gain: orifice_gain(
                v.si("discharge_coeff"),
                v.si("centre_area_mm2"),
                v.ctx.fluid.density_kg_m3,
            ),
            stroke_m,
            overlap_m,
            from: v.si("position_from"),
            to: v.si("position_to"),
            at_s: v.si("switch_at_s"),
            duration_s: v.si("switch_time_s"),
            kinks: [f64::INFINITY; 5],
        };
        d.kinks = d.law_kinks();
        Ok(Box::new(d))
    },
};

/// What the centre position connects.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Centre {
    /// Every port blocked.
    Closed,
    /// P, A and B to T.
    Open,
    /// P to T, A and B blocked.
    Tandem,
}

/// A 4/3 valve, in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Distributor {
    /// What its centre position connects while |x| < x_o.
    pub centre: Centre,
    /// Cd·π·D·√(2/ρ): an edge's orifice gain per metre of opening.
    pub edge_gain_per_m: f64,
    /// Cd·A_c·√(2/ρ): a centre passage's gain at centre.
    pub centre_gain: f64,
    /// Travel x_max [m].
    pub stroke_m: f64,
    /// Overlap x_o [m].
    pub overlap_m: f64,
    /// Spool position u0 before the switch, in [−1, 1] (1: fully to the P → A side).
    pub from: f64,
    /// Spool position u1 after the switch, in [−1, 1].
    pub to: f64,
    /// Time t_s at which the spool starts to move from u0 [s].
    pub at_s: f64,
    /// Time Δt the spool takes from u0 to u1 [s] (0: a step).
    pub duration_s: f64,
    /// The law's kinks in time, ascending (infinity past the last).
    kinks: [f64; 5],
}

impl Distributor {
    /// The spool position u(t) in [−1, 1] and its rate [1/s].
    pub fn position(&self, t_s: f64) -> (f64, f64) {
        if t_s < self.at_s {
            (self.from, 0.0)
        } else if t_s >= self.at_s + self.duration_s {
            (self.to, 0.0)
        } else {
            let rate = (self.to - self.from) / self.duration_s;
            (self.from + rate * (t_s - self.at_s), rate)
        }
    }

    fn law_kinks(&self) -> [f64; 5] {
        let mut k = [f64::INFINITY; 5];
        k[0] = self.at_s;
        k[1] = self.at_s + self.duration_s;
        let du = self.to - self.from;
        if self.duration_s > 0.0 && du != 0.0 {
            let o = self.overlap_m / self.stroke_m;
            for (slot, u) in k[2..].iter_mut().zip([-o, 0.0, o]) {
                let t = self.at_s + (u - self.from) / du * self.duration_s;
                if t > self.at_s && t < self.at_s + self.duration_s {
                    *slot = t;
                }
            }
        }
        k.sort_by(f64::total_cmp);
        k
    }

    /// The four edges' openings (P→A and B→T, P→B and A→T) and the centre passages' share.
    fn openings(&self, t_s: f64) -> (f64, f64, f64) {
        let x = self.position(t_s).0 * self.stroke_m;
        let plus = (x - self.overlap_m).max(0.0);
        let minus = (-x - self.overlap_m).max(0.0);
        let centre = if self.overlap_m > 0.0 {
            (1.0 - x.abs() / self.overlap_m).max(0.0)
        } else {
            0.0
        };
        (plus, minus, centre)
    }
}

impl Element for Distributor {
    fn time_dependent(&self) -> bool {
        (self.from - self.to).abs() > 0.0
    }

    fn eval(&self, _: &Ctx, _: u8, t: f64, p: &[f64], _: &[f64], q: &mut [f64], _: &mut [f64]) {
        let (pp, pt, pa, pb) = (p[0], p[1], p[2], p[3]);
        let (plus, minus, centre) = self.openings(t);
        let edge = |h: f64, dp: f64| {
            if h > 0.0 {
                orifice_flow(self.edge_gain_per_m * h, dp, EDGE_LAMINAR_DP_PA)
            } else {
                0.0
            }
        };
        let q_pa = edge(plus, pp - pa);
        let q_bt = edge(plus, pb - pt);
        let q_pb = edge(minus, pp - pb);
        let q_at = edge(minus, pa - pt);
        let passage = |dp: f64| {
            if centre > 0.0 {
                orifice_flow(self.centre_gain * centre, dp, EDGE_LAMINAR_DP_PA)
            } else {
                0.0
            }
        };
        let (c_pt, c_at, c_bt) = match self.centre {
            Centre::Closed => (0.0, 0.0, 0.0),
            Centre::Tandem => (passage(pp - pt), 0.0, 0.0),
            Centre::Open => (passage(pp - pt), passage(pa - pt), passage(pb - pt)),
        };
        q[0] = q_pa + q_pb + c_pt;
        q[1] = -(q_bt + q_at + c_pt + c_at + c_bt);
        q[2] = -q_pa + q_at + c_at;
        q[3] = -q_pb + q_bt + c_bt;
    }

    fn partials(
        &self,
        _: &Ctx,
        _: u8,
        t: f64,
        p: &[f64],
        _: &[f64],
        out: &mut dyn FnMut(usize, usize, f64),
    ) -> bool {
        let (plus, minus, centre) = self.openings(t);
        // Each open passage from port i to port j: q[i] += f(p_i − p_j), q[j] −= f.
        let mut edge = |gain: f64, i: usize, j: usize| {
            if gain > 0.0 {
                let g = orifice_slope(gain, p[i] - p[j], EDGE_LAMINAR_DP_PA);
                out(i, i, g);
                out(i, j, -g);
                out(j, i, -g);
                out(j, j, g);
            }
        };
        let (pp, tt, aa, bb) = (0, 1, 2, 3);
        let (edge_plus, edge_minus) = (self.edge_gain_per_m * plus, self.edge_gain_per_m * minus);
        edge(edge_plus, pp, aa);
        edge(edge_plus, bb, tt);
        edge(edge_minus, pp, bb);
        edge(edge_minus, aa, tt);
        let passage = self.centre_gain * centre;
        match self.centre {
            Centre::Closed => {}
            Centre::Tandem => edge(passage, pp, tt),
            Centre::Open => {
                edge(passage, pp, tt);
                edge(passage, aa, tt);
                edge(passage, bb, tt);
            }
        }
        true
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.kinks.iter().copied().find(|&k| k > t && k.is_finite())
    }

    fn signals(&self) -> &'static [Signal] {
        const SIGNALS: &[Signal] = &[
            Signal::of(Quantity::Position),
            Signal::of(Quantity::Velocity),
            Signal::part(Quantity::Flow, "p"),
            Signal::part(Quantity::Flow, "t"),
            Signal::part(Quantity::Flow, "a"),
            Signal::part(Quantity::Flow, "b"),
        ];
        SIGNALS
    }

    fn signal_values(
        &self,
        _: &Ctx,
        _: u8,
        t: f64,
        _: &[f64],
        _: &[f64],
        q: &[f64],
        out: &mut [f64],
    ) {
        let (u, rate) = self.position(t);
        out[0] = u * self.stroke_m;
        out[1] = rate * self.stroke_m;
        out[2..6].copy_from_slice(&q[..4]);
    }
}
