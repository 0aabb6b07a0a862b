//! What every element of a circuit is to the circuit: ports on hydraulic nodes, a few states of
//! its own, flows out of its ports' nodes, compliance added to them, modes switched at events.
//!
//! ```text
//! node k:     dp_k/dt = Σ q_in,k / C_k(p_k, s),   C_k = V_k/E(p_k) + Σ_elements c_port(p_k, s)
//! element e:  q_port = flow from the port's node into the element [m³/s]
//!             ds_e/dt = f_e(mode_e, t, p_ports, s_e)
//! ```
//!
//! A node's compliance C [m³/Pa] is what its pressure rate divides by: its own volume over
//! E(p) plus what its elements add (half a line segment's volume, a cylinder chamber's
//! volume at the piston's position, an accumulator's gas). Flows are signed into the element at
//! each port, so a node's net inflow is minus the sum of its ports' flows; a two-port element
//! with one through-flow (a throttle, a valve, a pump, a motor) reports the flow entering at its
//! first port. The working fluid (E(p) with entrained air, density, viscosity) is the circuit's.
//!
//! A kind is declared once ([`Kind`]): its name, ports, parameter rows (unit, default, range,
//! symbol, label, help, knob, sweep range), word choices, and the function that builds the
//! element from its values in SI. Adding a kind is its file under `model/` and one entry in
//! [`KINDS`].

use super::fluid::Fluid;
use crate::params::table::{Range, Row};

/// The most ports an element has (the 4/3 distributor's P, T, A, B).
pub const MAX_PORTS: usize = 4;

/// The most states of one element (a line of the most segments: 2·30 − 1).
pub(crate) const MAX_LOCAL_STATES: usize = 64;

/// What an element reads of the circuit besides its ports: the working fluid.
#[derive(Clone, Copy, Debug)]
pub struct Ctx<'a> {
    /// E(p) with entrained air, and the density.
    pub fluid: &'a Fluid,
    /// Kinematic viscosity ν [m²/s].
    pub viscosity_m2_s: f64,
}

impl Ctx<'_> {
    /// Dynamic viscosity μ = ρ·ν [Pa·s].
    pub fn dynamic_viscosity_pa_s(&self) -> f64 {
        self.fluid.density_kg_m3 * self.viscosity_m2_s
    }
}

/// The physical quantity of a signal: its column prefix and engineering unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Pressure, `p_…_mpa`.
    Pressure,
    /// Volume flow, `q_…_lpm`.
    Flow,
    /// Travel of a piston or spool, `x_…_mm`.
    Position,
    /// Linear velocity, `v_…_m_s`.
    Velocity,
    /// Shaft speed, `n_…_rpm`.
    Speed,
    /// Torque, `m_…_nm`.
    Torque,
    /// Force, `f_…_kn`.
    Force,
    /// Fluid volume held, `vol_…_l`.
    Volume,
}

impl Quantity {
    /// The column prefix.
    pub fn prefix(self) -> &'static str {
        match self {
            Self::Pressure => "p",
            Self::Flow => "q",
            Self::Position => "x",
            Self::Velocity => "v",
            Self::Speed => "n",
            Self::Torque => "m",
            Self::Force => "f",
            Self::Volume => "vol",
        }
    }

    /// The column suffix naming the unit.
    pub fn unit_suffix(self) -> &'static str {
        match self {
            Self::Pressure => "mpa",
            Self::Flow => "lpm",
            Self::Position => "mm",
            Self::Velocity => "m_s",
            Self::Speed => "rpm",
            Self::Torque => "nm",
            Self::Force => "kn",
            Self::Volume => "l",
        }
    }

    /// The unit as printed.
    pub fn unit(self) -> &'static str {
        match self {
            Self::Pressure => "MPa",
            Self::Flow => "l/min",
            Self::Position => "mm",
            Self::Velocity => "m/s",
            Self::Speed => "rpm",
            Self::Torque => "N·m",
            Self::Force => "kN",
            Self::Volume => "l",
        }
    }

    /// A value in SI in this quantity's engineering unit.
    pub fn from_si(self, x: f64) -> f64 {
        match self {
            Self::Pressure => x * 1e-6,
            Self::Flow => x * 60e3,
            Self::Position => x * 1e3,
            Self::Velocity | Self::Torque => x,
            Self::Speed => x * 60.0 / std::f64::consts::TAU,
            Self::Force => x * 1e-3,
            Self::Volume => x * 1e3,
        }
    }
}

/// One output of an element: `<prefix>_<id>[_<part>]_<unit>`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Signal {
    /// What it measures: its column's prefix and engineering unit.
    pub quantity: Quantity,
    /// What part of the element it is ("a", "gas"); empty for the element's one value of it.
    pub part: &'static str,
}

impl Signal {
    /// A signal of the element as a whole.
    pub const fn of(quantity: Quantity) -> Self {
        Self { quantity, part: "" }
    }

    /// A signal of one part (a port, the gas).
    pub const fn part(quantity: Quantity, part: &'static str) -> Self {
        Self { quantity, part }
    }

    /// The column name for element `id`.
    pub fn column(&self, id: &str) -> String {
        if self.part.is_empty() {
            format!(
                "{}_{id}_{}",
                self.quantity.prefix(),
                self.quantity.unit_suffix()
            )
        } else {
            format!(
                "{}_{id}_{}_{}",
                self.quantity.prefix(),
                self.part,
                self.quantity.unit_suffix()
            )
        }
    }
}

/// The model of one element, in SI, as the circuit calls it. `p` holds its ports' pressures
/// [Pa gauge] in the order of its kind's ports, `s` its own states.
pub trait Element: Send + Sync + std::fmt::Debug {
    /// How many states of its own it has.
    fn states(&self) -> usize {
        0
    }

    /// The most event functions it has in any mode.
    fn max_events(&self) -> usize {
        0
    }

    /// Its initial states and mode, given its ports' initial pressures.
    fn initial(&self, _p: &[f64], _s: &mut [f64]) -> u8 {
        0
    }

    /// A size for each of its states: the absolute tolerance is `rtol` times this.
    fn scale(&self, _s: &mut [f64]) {}

    /// The compliance it adds to each port's node [m³/Pa].
    fn compliance(&self, _ctx: &Ctx, _mode: u8, _p: &[f64], _s: &[f64], _c: &mut [f64]) {}

    /// The flow from each port's node into it, `q` [m³/s], and its states' rates, `ds`.
    // The arguments are the element's equations' own: fluid, mode, time, port pressures,
    // states in; flows and rates out.
    #[allow(clippy::too_many_arguments)]
    fn eval(
        &self,
        ctx: &Ctx,
        mode: u8,
        t: f64,
        p: &[f64],
        s: &[f64],
        q: &mut [f64],
        ds: &mut [f64],
    );

    /// Writes its event functions in `mode` into `g` and returns how many; an event is due
    /// when its function goes below zero.
    fn events(
        &self,
        _ctx: &Ctx,
        _mode: u8,
        _t: f64,
        _p: &[f64],
        _s: &[f64],
        _g: &mut [f64],
    ) -> usize {
        0
    }

    /// Handles its event `index`: switches the mode and may project its states.
    fn on_event(&self, _index: usize, _mode: &mut u8, _t: f64, _s: &mut [f64]) {}

    /// After its parameters changed in the middle of a run: brings its states within the new
    /// parameters (a piston within a shorter stroke) and its mode in line with them. Modes that
    /// an event function decides are left to the integrator's check at the instant.
    fn reconcile(&self, _mode: &mut u8, _s: &mut [f64]) {}

    /// Whether its flows or rates depend on time itself (a time law: a feed ripple, a spool
    /// moved on a schedule, a load law), so that ∂f/∂t takes its differences only.
    fn time_dependent(&self) -> bool {
        false
    }

    /// The first time after `t` at which its time laws have a kink.
    fn next_breakpoint(&self, _t: f64) -> Option<f64> {
        None
    }

    /// Its outputs. The default is a through-flow element's one: the flow entering its first
    /// port (`q_<id>_lpm`).
    fn signals(&self) -> &'static [Signal] {
        const THROUGH_FLOW: &[Signal] = &[Signal::of(Quantity::Flow)];
        THROUGH_FLOW
    }

    /// The values of its signals in SI, from its port flows `q` (as [`Self::eval`] gives them).
    #[allow(clippy::too_many_arguments)]
    fn signal_values(
        &self,
        _ctx: &Ctx,
        _mode: u8,
        _t: f64,
        _p: &[f64],
        _s: &[f64],
        q: &[f64],
        out: &mut [f64],
    ) {
        out[0] = q[0];
    }

    /// Whether its local quantity `row` depends on its local quantity `col`, counting its ports
    /// first (their flows and compliance as rows, their pressures as columns), then its own
    /// states: the Jacobian's pattern, so that differences can perturb many states at once.
    /// The default, everything on everything, is always right.
    fn coupled(&self, _row: usize, _col: usize) -> bool {
        true
    }

    /// Its partial derivatives at `(t, p, s)` in `mode`, each handed to `out(row, col, value)`
    /// in the local indices of [`Self::coupled`]: rows its port flows (as [`Self::eval`] gives
    /// them) then its states' rates, columns its port pressures then its states. An entry not
    /// handed out is zero; one handed out twice is summed. `false` (the default): it has none,
    /// and the circuit takes differences of [`Self::eval`] for it.
    #[allow(clippy::too_many_arguments)]
    fn partials(
        &self,
        _ctx: &Ctx,
        _mode: u8,
        _t: f64,
        _p: &[f64],
        _s: &[f64],
        _out: &mut dyn FnMut(usize, usize, f64),
    ) -> bool {
        false
    }

    /// The partial derivatives of the compliance it adds at each port ([`Self::compliance`]),
    /// as `out(port, col, value)` with `col` a local column as in [`Self::partials`]. The
    /// default takes forward differences of [`Self::compliance`] (which adds none for most
    /// kinds, and is cheap where it does).
    fn compliance_partials(
        &self,
        ctx: &Ctx,
        mode: u8,
        p: &[f64],
        s: &[f64],
        out: &mut dyn FnMut(usize, usize, f64),
    ) {
        let (np, ns) = (p.len(), s.len());
        let mut c0 = [0.0; MAX_PORTS];
        self.compliance(ctx, mode, p, s, &mut c0[..np]);
        if c0[..np].iter().all(|c| *c == 0.0) {
            return;
        }
        let (mut pp, mut ss) = ([0.0; MAX_PORTS], [0.0; MAX_LOCAL_STATES]);
        pp[..np].copy_from_slice(p);
        ss[..ns].copy_from_slice(s);
        for col in 0..np + ns {
            let x = if col < np {
                &mut pp[col]
            } else {
                &mut ss[col - np]
            };
            let x0 = *x;
            // A pressure's step on the scale of 1 MPa, a state's on its own or 1e-6.
            let floor = if col < np { 1e6 } else { 1e-6 };
            *x += f64::EPSILON.sqrt() * x0.abs().max(floor);
            let dx = *x - x0;
            let mut c1 = [0.0; MAX_PORTS];
            self.compliance(ctx, mode, &pp[..np], &ss[..ns], &mut c1[..np]);
            if col < np {
                pp[col] = x0;
            } else {
                ss[col - np] = x0;
            }
            for port in 0..np {
                let d = (c1[port] - c0[port]) / dx;
                if d != 0.0 {
                    out(port, col, d);
                }
            }
        }
    }

    /// What its mode is called, for the event log ("open", "at its stop").
    fn mode_name(&self, _mode: u8) -> &'static str {
        ""
    }
}

/// A parameter of an element kind whose value is one of a few words.
#[derive(Clone, Copy, Debug)]
pub struct ElementChoice {
    /// The key's field (`centre`).
    pub field: &'static str,
    /// The words it may be; the first is its default.
    pub words: &'static [&'static str],
    /// What each word means.
    pub help: &'static str,
}

/// An element's values as its kind's `build` reads them.
#[derive(Clone, Copy, Debug)]
pub struct Values<'a> {
    /// The kind whose rows and choices `numbers` and `words` follow.
    pub kind: &'static Kind,
    /// The circuit's working fluid.
    pub ctx: Ctx<'a>,
    /// One per row of the kind, in its engineering unit.
    pub numbers: &'a [f64],
    /// One per choice of the kind.
    pub words: &'a [String],
}

impl Values<'_> {
    /// The value of `field` in SI.
    pub fn si(&self, field: &str) -> f64 {
        self.kind
            .rows
            .iter()
            .position(|r| r.field() == field)
            .map_or(f64::NAN, |i| self.kind.rows[i].unit.to_si(self.numbers[i]))
    }

    /// The word chosen for `field`.
    pub fn word(&self, field: &str) -> &str {
        self.kind
            .choices
            .iter()
            .position(|c| c.field == field)
            .map_or("", |i| self.words[i].as_str())
    }
}

/// How a kind builds its element from valid values: the element, or the field to change and
/// why the combination cannot work.
pub type Build = fn(&Values) -> Result<Box<dyn Element>, (&'static str, String)>;

/// An element kind, declared once: everything the circuit, the presets and the outputs need.
#[derive(Debug)]
pub struct Kind {
    /// As a preset names it (`kind = "line"`).
    pub name: &'static str,
    /// What it is, in a line.
    pub summary: &'static str,
    /// Its ports, as a preset names them (`a = "p1"`).
    pub ports: &'static [&'static str],
    /// Its numeric parameters, in the order of an element's numbers.
    pub rows: &'static [Row],
    /// Its parameters that are one of a few words, in the order of an element's words.
    pub choices: &'static [ElementChoice],
    /// Whether it can raise the pressure of a circuit on its own (a pump).
    pub source: bool,
    /// The element from valid values, or why the combination cannot work (naming the field).
    pub build: Build,
}

impl Kind {
    /// The row of `field`.
    pub fn row(&self, field: &str) -> Option<&'static Row> {
        self.rows.iter().find(|r| r.field() == field)
    }
}

/// Every element kind a circuit may use.
pub static KINDS: &[&Kind] = &[
    &super::pump::KIND,
    &super::relief_valve::KIND,
    &super::motor::KIND,
    &super::throttle::KIND,
    &super::check_valve::KIND,
    &super::line::KIND,
    &super::accumulator::KIND,
    &super::distributor::KIND,
    &super::cylinder::KIND,
];

/// The kind called `name`.
pub fn kind(name: &str) -> Option<&'static Kind> {
    KINDS.iter().copied().find(|k| k.name == name)
}

/// Below this pressure drop an edge's orifice law is laminar (linear in Δp) [Pa].
pub(crate) const EDGE_LAMINAR_DP_PA: f64 = 1_000.0;

/// Flow through an orifice of gain `k` = Cd·A·√(2/ρ) [m³/(s·√Pa)] at pressure drop `dp` [Pa],
/// turbulent (k·√|Δp|) above `dp_t` and laminar (linear) below, joined smoothly:
/// q = k·Δp / (Δp² + Δp_t²)^¼. Smooth through Δp = 0, within 1 % of the square-root law for
/// |Δp| > 7·Δp_t.
pub(crate) fn orifice_flow(k: f64, dp: f64, dp_t: f64) -> f64 {
    k * dp / (dp * dp + dp_t * dp_t).sqrt().sqrt()
}

/// The partials of a two-port element whose one flow q enters at port 0 and leaves at port 1
/// (q[0] = q, q[1] = −q) and depends on Δp = p0 − p1 alone with slope `g` = ∂q/∂Δp.
pub(crate) fn through_flow_partials(g: f64, out: &mut dyn FnMut(usize, usize, f64)) {
    out(0, 0, g);
    out(0, 1, -g);
    out(1, 0, -g);
    out(1, 1, g);
}

/// ∂q/∂Δp of [`orifice_flow`]: k·(Δp²/2 + Δp_t²)/(Δp² + Δp_t²)^(5/4).
pub(crate) fn orifice_slope(k: f64, dp: f64, dp_t: f64) -> f64 {
    let r = dp * dp + dp_t * dp_t;
    k * (0.5 * dp * dp + dp_t * dp_t) / (r * r.sqrt().sqrt())
}

/// ∂(V/E(p))/∂p = −V·E'(p)/E(p)² [m³/Pa²]: the slope of the compliance a volume `v_m3` of the
/// working fluid adds at pressure `p_pa`, as every kind with a volume at a port has it.
pub(crate) fn volume_compliance_slope(ctx: &Ctx, v_m3: f64, p_pa: f64) -> f64 {
    let (e, slope) = ctx.fluid.bulk_modulus_and_slope(p_pa);
    -v_m3 * slope / (e * e)
}

/// The orifice gain Cd·A·√(2/ρ) of an opening of area `a_m2`.
pub(crate) fn orifice_gain(cd: f64, a_m2: f64, density_kg_m3: f64) -> f64 {
    cd * a_m2 * (2.0 / density_kg_m3).sqrt()
}

/// The area of a circle of diameter `d_m`.
pub(crate) fn circle_area(d_m: f64) -> f64 {
    std::f64::consts::PI * d_m * d_m / 4.0
}

/// A positive range, open at 0.
pub const fn positive(max: f64) -> Range {
    Range::positive(max)
}

/// A closed range.
pub const fn closed(min: f64, max: f64) -> Range {
    Range::closed(min, max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orifice_is_the_square_root_law_above_the_transition_and_linear_below() {
        let k = 1e-6;
        let dp_t = 1e3;
        let q = orifice_flow(k, 1e6, dp_t);
        assert!((q / (k * 1e3) - 1.0).abs() < 1e-6, "{q}");
        assert!((orifice_flow(k, -1e6, dp_t) + q).abs() < 1e-18);
        // Laminar: slope k/√Δp_t at Δp = 0.
        let slope = orifice_flow(k, 1e-3, dp_t) / 1e-3;
        assert!((slope / (k / dp_t.sqrt()) - 1.0).abs() < 1e-9, "{slope}");
        let q7 = orifice_flow(k, 7.0 * dp_t, dp_t);
        assert!((q7 / (k * (7.0 * dp_t).sqrt()) - 1.0).abs() < 0.01);
    }

    #[test]
    fn every_kind_has_unique_fields_and_defaults_in_range() {
        for k in KINDS {
            for (i, r) in k.rows.iter().enumerate() {
                assert!(r.range.contains(r.default), "{}.{}", k.name, r.field());
                assert!(
                    k.rows[..i].iter().all(|o| o.field() != r.field()),
                    "{}.{} twice",
                    k.name,
                    r.field()
                );
                assert!(!k.ports.contains(&r.field()), "{}.{}", k.name, r.field());
                if let Some(knob) = r.knob() {
                    assert!(r.range.contains(knob.min) && r.range.contains(knob.max));
                }
            }
        }
    }
}
