//! `CircuitSimulation`: a circuit stepped to a time, sampled at a fixed interval from each
//! step's interpolant, with each node's peak located on the steps and each element's mode
//! changes logged. No wall clock inside: two runs give the same numbers, bit for bit.

use super::{Circuit, CircuitMode, Column, MAX_ELEMENTS, MAX_STATES};
use crate::model::balance::fluid_compliance_integral;
use crate::model::element::MAX_PORTS;
use crate::model::fluid::Fluid;
use crate::params::ParamsError;
use crate::solver::{Checkpoint, Integrator, Options, Segment, SolverError, Stats};
use nalgebra::SVector;
use std::collections::VecDeque;

/// `with_sized!(integ, i => expr)`: `expr` with `i` bound to the integrator of whichever size
/// [`Sized`] holds.
macro_rules! with_sized {
    ($integ:expr, $i:ident => $e:expr) => {
        match $integ {
            Sized::S8($i) => $e,
            Sized::S16($i) => $e,
            Sized::S24($i) => $e,
            Sized::S32($i) => $e,
            Sized::S40($i) => $e,
            Sized::S48($i) => $e,
            Sized::S64($i) => $e,
        }
    };
}

/// Why a circuit's run could not go on.
#[derive(Clone, Debug, thiserror::Error)]
pub enum CircuitError {
    /// The circuit's preset or a value set in it failed validation.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// The integrator stopped (its step collapsed, the state went non-finite, …).
    #[error("the solver stopped: {0} (the trace is kept up to there)")]
    Solver(#[from] SolverError),
    /// A change in the middle of a run that would change the circuit's states, not only values.
    #[error("{0}: it changes the circuit's states, so it can only be set before the run")]
    Structure(String),
    /// A change at an instant the run no longer holds: not reached yet, or further back than
    /// its last steps (or kept in a trace, whose books cannot be taken back).
    #[error("the run cannot change at t = {t_s} s: it is at t = {now_s} s")]
    NotHeld {
        /// The instant asked for [s].
        t_s: f64,
        /// Where the run is [s].
        now_s: f64,
    },
}

/// A circuit's sampled outputs, in SI, a column each ([`Circuit::columns`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CircuitTrace {
    /// What each of `values` is, in order: the nodes' pressures, then each element's signals.
    pub columns: Vec<Column>,
    /// Sample times [s].
    pub t_s: Vec<f64>,
    /// One vector per column, as long as `t_s`.
    pub values: Vec<Vec<f64>>,
    /// Each element's hydraulic power at each sample [W], in element order, as long as `t_s`:
    /// Σ p·q over its ports, what it takes from the circuit (a pump's is negative: it
    /// delivers). Not a column of the CSV: its energy is the summary's.
    pub power_w: Vec<Vec<f64>>,
}

impl CircuitTrace {
    /// The values of the column called `name`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .position(|c| c.name == name)
            .map(|i| self.values[i].as_slice())
    }

    fn push(&mut self, t: f64, row: &[f64], power: &[f64]) {
        self.t_s.push(t);
        for (col, v) in self.values.iter_mut().zip(row) {
            col.push(*v);
        }
        for (col, w) in self.power_w.iter_mut().zip(power) {
            col.push(*w);
        }
    }
}

/// An element's mode change: when, which element, and what it now is.
#[derive(Clone, Debug, PartialEq)]
pub struct ModeChange {
    /// Simulated time of the change [s].
    pub t_s: f64,
    /// The element's index in the circuit's element order.
    pub element: usize,
    /// The new mode, in words ("open", "at the top stop").
    pub what: &'static str,
}

/// How many of its last steps' starts a run keeps, to step again onto an instant it passed
/// ([`CircuitSimulation::set_circuit_at`]): the step that passed it and any before it that the
/// instant could have cut short (a step is cut short only when it would reach 99.9 % of the way,
/// so more than one is rare; eight is ample).
const REWIND: usize = 8;

/// The integrator of one size, the last step it took (the interpolant for instants inside
/// it), and where its last few steps started.
struct Run<const N: usize> {
    integ: Integrator<N, CircuitMode, f64>,
    last: Option<Segment<N, CircuitMode>>,
    starts: VecDeque<Checkpoint<N, CircuitMode, f64>>,
}

impl<const N: usize> Run<N> {
    fn new(integ: Integrator<N, CircuitMode, f64>) -> Box<Self> {
        Box::new(Self {
            integ,
            last: None,
            starts: VecDeque::with_capacity(REWIND),
        })
    }

    /// One step aimed at `horizon`, its start kept.
    fn step(
        &mut self,
        circuit: &Circuit,
        horizon: f64,
    ) -> Result<Segment<N, CircuitMode>, SolverError> {
        if self.starts.len() == REWIND {
            self.starts.pop_front();
        }
        self.starts.push_back(self.integ.checkpoint());
        let seg = self.integ.step(circuit, horizon)?;
        self.last = Some(seg);
        Ok(seg)
    }
}

/// The integrator, sized to the circuit.
enum Sized {
    S8(Box<Run<8>>),
    S16(Box<Run<16>>),
    S24(Box<Run<24>>),
    S32(Box<Run<32>>),
    S40(Box<Run<40>>),
    S48(Box<Run<48>>),
    S64(Box<Run<64>>),
}

fn padded<const N: usize>(y: &[f64]) -> SVector<f64, N> {
    let mut v = SVector::<f64, N>::zeros();
    v.as_mut_slice()[..y.len()].copy_from_slice(y);
    v
}

impl Sized {
    fn new(
        c: &Circuit,
        mode: CircuitMode,
        t: f64,
        y: &[f64],
        o: Options,
    ) -> Result<Self, SolverError> {
        Ok(match c.states {
            0..=8 => Self::S8(Run::new(Integrator::new(c, mode, t, padded(y), o)?)),
            9..=16 => Self::S16(Run::new(Integrator::new(c, mode, t, padded(y), o)?)),
            17..=24 => Self::S24(Run::new(Integrator::new(c, mode, t, padded(y), o)?)),
            25..=32 => Self::S32(Run::new(Integrator::new(c, mode, t, padded(y), o)?)),
            33..=40 => Self::S40(Run::new(Integrator::new(c, mode, t, padded(y), o)?)),
            41..=48 => Self::S48(Run::new(Integrator::new(c, mode, t, padded(y), o)?)),
            _ => Self::S64(Run::new(Integrator::new(c, mode, t, padded(y), o)?)),
        })
    }
}

/// One node's volume books since t = 0 [m³]: what each element's port on it brought in (by
/// trapezoids on the samples), what the node's compliance took up, and the difference (the
/// residual). The compliance C = V/E(p) is booked as its volume V = C·E(p), by trapezoids, times
/// ∫dp/E between the samples' pressures, integrated finely in p: near vacuum 1/E grows by orders
/// of magnitude within a sample, which a trapezoid of C itself would miss.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NodeVolumes {
    /// The element ports on the node: `(element, port)`.
    pub ports: Vec<(usize, usize)>,
    /// What each of them brought into the node, ∫−q dt [m³] (q from the node into the element).
    pub into_m3: Vec<f64>,
    /// What the node's fluid and its ports' compliances took up, ∫C dp [m³].
    pub stored_m3: f64,
}

impl NodeVolumes {
    /// What came in less what was stored [m³]: zero for an exact solution and quadrature.
    pub fn residual_m3(&self) -> f64 {
        self.into_m3.iter().sum::<f64>() - self.stored_m3
    }

    /// The volumes that crossed the node, Σ|∫q| over its ports [m³]: the scale of the residual.
    pub fn turnover_m3(&self) -> f64 {
        self.into_m3.iter().map(|v| v.abs()).sum::<f64>()
    }
}

/// The volume books of every node, and the last sample's flows, compliances and pressures.
#[derive(Clone, Debug, Default)]
struct VolumeLedger {
    nodes: Vec<NodeVolumes>,
    flows: Vec<[f64; MAX_PORTS]>,
    compliance: Vec<f64>,
    pressure: Vec<f64>,
}

impl VolumeLedger {
    fn new(circuit: &Circuit) -> Self {
        let mut nodes = vec![NodeVolumes::default(); circuit.nodes.len()];
        for (i, e) in circuit.elements.iter().enumerate() {
            for (j, port) in e.ports[..e.kind.ports.len()].iter().enumerate() {
                if let Some(k) = port {
                    nodes[*k].ports.push((i, j));
                    nodes[*k].into_m3.push(0.0);
                }
            }
        }
        Self {
            nodes,
            flows: Vec::new(),
            compliance: Vec::new(),
            pressure: Vec::new(),
        }
    }

    /// Books the stretch from the last sample to this one (`dt` after it); the first call only
    /// notes its values.
    fn add(
        &mut self,
        fluid: &Fluid,
        dt: f64,
        flows: &[[f64; MAX_PORTS]],
        compliance: &[f64],
        pressure: &[f64],
    ) {
        if !self.flows.is_empty() {
            for (k, node) in self.nodes.iter_mut().enumerate() {
                for ((e, j), v) in node.ports.iter().zip(node.into_m3.iter_mut()) {
                    *v -= 0.5 * (self.flows[*e][*j] + flows[*e][*j]) * dt;
                }
                let volume = |c: f64, p: f64| c * fluid.bulk_modulus_pa(p);
                node.stored_m3 += 0.5
                    * (volume(self.compliance[k], self.pressure[k])
                        + volume(compliance[k], pressure[k]))
                    * fluid_compliance_integral(fluid, self.pressure[k], pressure[k]);
            }
        }
        self.flows.clear();
        self.flows.extend_from_slice(flows);
        self.compliance.clear();
        self.compliance.extend_from_slice(compliance);
        self.pressure.clear();
        self.pressure.extend_from_slice(pressure);
    }
}

/// A circuit's run.
pub struct CircuitSimulation {
    circuit: Circuit,
    integ: Sized,
    trace: CircuitTrace,
    samples: u64,
    interval_s: f64,
    /// The solver's work before the last [`Self::set_circuit`].
    stats_before: Stats,
    /// Each node's highest pressure and when, located on the steps: `(t s, p Pa)`.
    peaks: Vec<(f64, f64)>,
    changes: Vec<ModeChange>,
    row: Vec<f64>,
    /// Each element's energy taken from the circuit since t = 0 [J] (trapezoids on the samples),
    /// and the last sample's time and powers.
    energy_j: Vec<f64>,
    last_power: (f64, Vec<f64>),
    volumes: VolumeLedger,
    /// Whether the samples and books are kept ([`Self::stop_trace`]).
    keep_trace: bool,
}

impl CircuitSimulation {
    /// A run of a built circuit at t = 0.
    pub fn new(circuit: Circuit) -> Result<Self, CircuitError> {
        let (mode, y) = circuit.initial();
        let opts = Options {
            rtol: circuit.preset.run_value("rel_tol"),
            h_max: (circuit.preset.run_value("t_end_s") / 10.0).clamp(1e-4, 0.05),
            ..Options::default()
        };
        let integ = Sized::new(&circuit, mode, 0.0, &y, opts)?;
        let columns = circuit.columns();
        let volumes = VolumeLedger::new(&circuit);
        let mut me = Self {
            interval_s: circuit.preset.run_value("sample_interval_s"),
            peaks: circuit.nodes.iter().map(|n| (0.0, n.initial_pa)).collect(),
            trace: CircuitTrace {
                values: vec![Vec::new(); columns.len()],
                power_w: vec![Vec::new(); circuit.elements.len()],
                columns,
                t_s: Vec::new(),
            },
            circuit,
            integ,
            samples: 0,
            stats_before: Stats::default(),
            changes: Vec::new(),
            row: Vec::new(),
            energy_j: Vec::new(),
            last_power: (0.0, Vec::new()),
            volumes,
            keep_trace: true,
        };
        me.energy_j = vec![0.0; me.circuit.elements.len()];
        me.last_power = (0.0, vec![0.0; me.circuit.elements.len()]);
        let (mode, y) = me.now();
        me.sample(mode, 0.0, &y);
        Ok(me)
    }

    /// Runs a whole circuit to its `run.t_end_s`.
    pub fn run(circuit: Circuit) -> Result<Self, CircuitError> {
        let mut me = Self::new(circuit)?;
        me.run_to_end()?;
        Ok(me)
    }

    /// Steps to `run.t_end_s`.
    pub fn run_to_end(&mut self) -> Result<(), CircuitError> {
        self.step_to(self.circuit.preset.run_value("t_end_s"))
    }

    /// The circuit in force: the one it started with, or the last [`Self::set_circuit`] gave.
    pub fn circuit(&self) -> &Circuit {
        &self.circuit
    }
    /// The samples so far, in SI.
    pub fn trace(&self) -> &CircuitTrace {
        &self.trace
    }
    /// Every element's mode changes so far, in time order.
    pub fn mode_changes(&self) -> &[ModeChange] {
        &self.changes
    }
    /// Each element's energy taken from the circuit since t = 0 [J], in element order: Σ p·q over
    /// its ports, integrated by trapezoids on the samples (a pump's is negative: it delivers).
    pub fn energy_j(&self) -> &[f64] {
        &self.energy_j
    }

    /// Each node's volume books since t = 0, in node order.
    pub fn volumes(&self) -> &[NodeVolumes] {
        &self.volumes.nodes
    }

    /// Each node's highest pressure since t = 0 and when: `(t s, p Pa)`, in node order.
    pub fn peaks(&self) -> &[(f64, f64)] {
        &self.peaks
    }

    /// Simulated time reached [s].
    pub fn t_s(&self) -> f64 {
        with_sized!(&self.integ, r => r.integ.t())
    }

    /// Solver work so far.
    pub fn stats(&self) -> Stats {
        let mut s = self.stats_before;
        s += with_sized!(&self.integ, r => r.integ.stats());
        s
    }

    /// The current modes and states (the circuit's own, without padding).
    pub fn now(&self) -> (CircuitMode, Vec<f64>) {
        let n = self.circuit.states;
        with_sized!(&self.integ, r => (r.integ.mode(), r.integ.y().as_slice()[..n].to_vec()))
    }

    /// Stops keeping the trace, for good: without it a run's memory does not grow with its
    /// length (a co-simulation's outputs come from [`Self::outputs_at`]). The samples so far
    /// are dropped, and from then on no samples, mode changes, peaks, energy or volume books
    /// are kept: only the state goes on.
    pub fn stop_trace(&mut self) {
        self.keep_trace = false;
        self.trace.t_s = Vec::new();
        for column in &mut self.trace.values {
            *column = Vec::new();
        }
        self.changes = Vec::new();
    }

    /// The modes and states at `t_s`: from the last step's interpolant when `t_s` lies in it
    /// (as the trace's samples are made), else the current ones when the run stands at `t_s`.
    /// `None` for an instant the run no longer holds.
    pub fn state_at(&self, t_s: f64) -> Option<(CircuitMode, Vec<f64>)> {
        let tol = self.interval_s * 1e-6;
        let n = self.circuit.states;
        with_sized!(&self.integ, r => {
            match r.last.as_ref().filter(|s| s.t0 - tol <= t_s && t_s <= s.t1 + tol) {
                Some(seg) => Some((seg.mode, seg.state_at(t_s).as_slice()[..n].to_vec())),
                None if (r.integ.t() - t_s).abs() <= tol => {
                    Some((r.integ.mode(), r.integ.y().as_slice()[..n].to_vec()))
                }
                None => None,
            }
        })
    }

    /// The outputs at `t_s` ([`Self::state_at`]) in SI, in the order of [`Circuit::columns`].
    pub fn outputs_at(&self, t_s: f64) -> Option<Vec<f64>> {
        let (mode, y) = self.state_at(t_s)?;
        let mut out = Vec::with_capacity(self.trace.columns.len());
        let mut power = [0.0; MAX_ELEMENTS];
        let power = &mut power[..self.circuit.elements.len()];
        self.circuit.outputs_into(&mode, t_s, &y, &mut out, power);
        Some(out)
    }

    /// Integrates to `t_s`, sampling on the way; on a solver error the trace holds every
    /// sample up to the time reached.
    pub fn step_to(&mut self, t_s: f64) -> Result<(), CircuitError> {
        self.advance_past(t_s, t_s)
    }

    /// Integrates until the solver's steps have passed `t_s`, each step aimed at `horizon_s`
    /// (≥ `t_s`), so the steps are where the solver wants them whatever `t_s` is: stepping on
    /// to a string of instants gives the same steps as one call to `horizon_s`. With
    /// `horizon_s` = `t_s` it is [`Self::step_to`].
    pub fn advance_past(&mut self, t_s: f64, horizon_s: f64) -> Result<(), CircuitError> {
        let horizon = horizon_s.max(t_s);
        let tol = self.interval_s * 1e-6;
        while self.t_s() < t_s - tol {
            self.one_step(horizon)?;
        }
        Ok(())
    }

    /// Takes up to `steps` more of the solver's steps towards `run.t_end_s`, each aimed at it
    /// as [`Self::run_to_end`] aims them, so that a run made in calls of this is that run, to the
    /// bit (a caller can spread one run over several calls: the web page's tables); whether the
    /// run has reached its end.
    pub fn run_steps(&mut self, steps: usize) -> Result<bool, CircuitError> {
        let end = self.circuit.preset.run_value("t_end_s");
        let tol = self.interval_s * 1e-6;
        for _ in 0..steps {
            if self.t_s() >= end - tol {
                break;
            }
            self.one_step(end)?;
        }
        Ok(self.t_s() >= end - tol)
    }

    /// One of the solver's steps aimed at `horizon`, sampled and booked.
    fn one_step(&mut self, horizon: f64) -> Result<(), CircuitError> {
        with_sized!(&mut self.integ, i => {
            let before = i.integ.mode();
            let seg = i.step(&self.circuit, horizon)?;
            if !self.keep_trace {
                return Ok(());
            }
            let after = i.integ.mode();
            let t_now = i.integ.t();
            Self::book(
                &self.circuit,
                &mut Books {
                    trace: &mut self.trace,
                    peaks: &mut self.peaks,
                    row: &mut self.row,
                    samples: &mut self.samples,
                    energy_j: &mut self.energy_j,
                    last_power: &mut self.last_power,
                    volumes: &mut self.volumes,
                },
                self.interval_s,
                &seg,
            );
            for (k, e) in self.circuit.elements.iter().enumerate() {
                if before.0[k] != after.0[k] {
                    self.changes.push(ModeChange {
                        t_s: t_now,
                        element: k,
                        what: e.model.mode_name(after.0[k]),
                    });
                }
            }
        });
        Ok(())
    }

    /// Puts the run back onto `t_s`, an instant its last steps passed, as though its steps
    /// had been aimed at `t_s` ([`Self::step_to`]): from the first of its last steps' starts
    /// that aiming at `t_s` could have changed ([`Integrator::limit_matters`]) it steps again,
    /// aimed at `t_s`. The steps before that one are those a run aimed at `t_s` takes, so the
    /// state reached is the one [`Self::step_to`] reaches, bit for bit. Only without the
    /// trace: its samples and books past `t_s` could not be taken back.
    fn back_to(&mut self, t_s: f64) -> Result<(), CircuitError> {
        let tol = self.interval_s * 1e-6;
        let now_s = self.t_s();
        if (now_s - t_s).abs() <= tol {
            return Ok(());
        }
        let not_held = CircuitError::NotHeld { t_s, now_s };
        if self.keep_trace || now_s < t_s {
            return Err(not_held);
        }
        with_sized!(&mut self.integ, r => {
            let Some(from) = r
                .starts
                .iter()
                .position(|c| c.t() < t_s - tol && r.integ.limit_matters(&self.circuit, c, t_s))
            else {
                return Err(not_held);
            };
            let start = r.starts[from];
            r.starts.truncate(from);
            r.integ.restore(&start);
            r.last = None;
            while r.integ.t() < t_s - tol {
                r.step(&self.circuit, t_s)?;
            }
        });
        Ok(())
    }

    /// [`Self::set_circuit`] at `t_s`, an instant now or inside the run's last steps (a
    /// co-simulation's communication point its steps went past): the run is put back onto
    /// `t_s` as a run stepped to `t_s` would stand there, and goes on from there with
    /// `circuit`. Only without the trace ([`Self::stop_trace`]).
    pub fn set_circuit_at(
        &mut self,
        t_s: f64,
        circuit: Circuit,
        what: &str,
    ) -> Result<(), CircuitError> {
        if !self.circuit.same_states(&circuit) {
            return Err(CircuitError::Structure(what.to_owned()));
        }
        self.back_to(t_s)?;
        self.set_circuit(circuit, what)
    }

    /// Goes on from now with `circuit`, the same circuit with other values (a knob turned in
    /// the middle of the run): each element's states and mode are brought within its new
    /// parameters, the solver restarts from there, and the trace, peaks, mode changes and energy
    /// books go on. A circuit with other nodes, elements or states (a line's `segments`), or
    /// other run settings (`run.*`), is refused ([`Circuit::same_states`]): `what` names the
    /// change in the error.
    pub fn set_circuit(&mut self, circuit: Circuit, what: &str) -> Result<(), CircuitError> {
        if !self.circuit.same_states(&circuit) {
            return Err(CircuitError::Structure(what.to_owned()));
        }
        let (mut mode, mut y) = self.now();
        for (k, e) in circuit.elements.iter().enumerate() {
            let before = mode.0[k];
            e.model
                .reconcile(&mut mode.0[k], &mut y[e.offset..e.offset + e.states]);
            if mode.0[k] != before {
                self.changes.push(ModeChange {
                    t_s: self.t_s(),
                    element: k,
                    what: e.model.mode_name(mode.0[k]),
                });
            }
        }
        let t = self.t_s();
        let opts = with_sized!(&self.integ, r => r.integ.options());
        let integ = Sized::new(&circuit, mode, t, &y, opts)?;
        self.stats_before += self.stats();
        self.circuit = circuit;
        self.integ = integ;
        Ok(())
    }

    fn sample(&mut self, mode: CircuitMode, t: f64, y: &[f64]) {
        let (t0, power) = &mut self.last_power;
        let mut flows = [[0.0; MAX_PORTS]; MAX_ELEMENTS];
        let flows = &mut flows[..self.circuit.elements.len()];
        self.circuit
            .outputs_and_flows_into(&mode, t, y, &mut self.row, power, flows);
        let mut c = [0.0; MAX_STATES];
        let c = &mut c[..self.circuit.nodes.len()];
        self.circuit.compliances_into(&mode, y, c);
        let p: Vec<f64> = self.circuit.nodes.iter().map(|n| y[n.state]).collect();
        self.volumes.add(&self.circuit.fluid, 0.0, flows, c, &p);
        *t0 = t;
        self.trace.push(t, &self.row, power);
    }

    /// Notes a step's peaks and samples the grid on it.
    fn book<const N: usize>(
        circuit: &Circuit,
        books: &mut Books,
        interval_s: f64,
        seg: &Segment<N, CircuitMode>,
    ) {
        let Books {
            trace,
            peaks,
            row,
            samples,
            energy_j,
            last_power,
            volumes,
        } = books;
        let mut power = [0.0; super::MAX_ELEMENTS];
        for (node, peak) in circuit.nodes.iter().zip(peaks.iter_mut()) {
            let (t, p) = seg.max_of(node.state);
            if p > peak.1 {
                *peak = (t, p);
            }
        }
        let tol = interval_s * 1e-6;
        let mut y = [0.0; MAX_STATES];
        let mut flows = [[0.0; MAX_PORTS]; MAX_ELEMENTS];
        let (mut c, mut p) = ([0.0; MAX_STATES], [0.0; MAX_STATES]);
        loop {
            let k = **samples + 1;
            #[allow(clippy::cast_precision_loss)]
            let tk = k as f64 * interval_s;
            if tk > seg.t1 + tol {
                break;
            }
            let state = seg.state_at(tk);
            y[..circuit.states].copy_from_slice(&state.as_slice()[..circuit.states]);
            let power = &mut power[..circuit.elements.len()];
            let y = &y[..circuit.states];
            let flows = &mut flows[..circuit.elements.len()];
            circuit.outputs_and_flows_into(&seg.mode, tk, y, row, power, flows);
            let (c, p) = (&mut c[..circuit.nodes.len()], &mut p[..circuit.nodes.len()]);
            circuit.compliances_into(&seg.mode, y, c);
            for (p, n) in p.iter_mut().zip(&circuit.nodes) {
                *p = y[n.state];
            }
            let (t_last, p_last) = &mut **last_power;
            volumes.add(&circuit.fluid, tk - *t_last, flows, c, p);
            for ((e, p0), p1) in energy_j.iter_mut().zip(p_last.iter_mut()).zip(power.iter()) {
                *e += 0.5 * (*p0 + *p1) * (tk - *t_last);
                *p0 = *p1;
            }
            *t_last = tk;
            trace.push(tk, row, power);
            **samples = k;
        }
    }
}

/// What booking a step writes to.
struct Books<'a> {
    trace: &'a mut CircuitTrace,
    peaks: &'a mut [(f64, f64)],
    row: &'a mut Vec<f64>,
    samples: &'a mut u64,
    energy_j: &'a mut [f64],
    last_power: &'a mut (f64, Vec<f64>),
    volumes: &'a mut VolumeLedger,
}

/// One node's pressure figures, in engineering units.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct NodeFigures {
    /// The node's name, as the ports name it (`p1`).
    pub node: String,
    /// Highest pressure [MPa], located on the solver's steps.
    pub peak_mpa: f64,
    /// When the highest pressure was reached [s].
    pub peak_t_s: f64,
    /// Pressure at the end of the run [MPa].
    pub end_mpa: f64,
}

/// A signal's value at the end of a run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SignalEnd {
    /// The CSV column (`n_motor_rpm`): the unit is its suffix.
    pub column: String,
    /// Its value at the last sample, in the column's engineering unit.
    pub value: f64,
}

/// One mode change, for the summary: when, which element, what it became.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EventFigure {
    /// Simulated time of the change [s].
    pub t_s: f64,
    /// The element's id.
    pub element: String,
    /// Its new mode, in words ("open", "at the top stop").
    pub what: String,
}

/// A circuit run's key figures, in engineering units.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CircuitSummary {
    /// The preset's name.
    pub preset: String,
    /// Simulated time reached [s].
    pub t_end_s: f64,
    /// Wall time of the solve [s] (set by the caller that timed it; 0 otherwise).
    pub wall_time_s: f64,
    /// The solver's work over the whole run, across changes in the middle of it.
    pub stats: Stats,
    /// Each node's pressure figures, in node order.
    pub nodes: Vec<NodeFigures>,
    /// Every element signal's value at the end of the run, in its column's unit.
    pub end: Vec<SignalEnd>,
    /// Every element's mode changes.
    pub events: Vec<EventFigure>,
    /// Each element's energy taken from the circuit [kJ] (a pump's negative: it delivers).
    pub energy: Vec<ElementEnergy>,
    /// Each node's volume balance.
    pub volumes: Vec<NodeBalance>,
}

/// A node's volume balance over the run, in litres: what each element's port brought in, what
/// the node's compliance took up, and what is left over.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct NodeBalance {
    /// The node's name, as the ports name it (`p1`).
    pub node: String,
    /// What each element's port on the node brought in.
    pub into: Vec<PortVolume>,
    /// What the node's fluid and its ports' compliances took up, ∫C dp [l].
    pub stored_l: f64,
    /// What came in less what was stored [l]: the error the solver and the quadrature leave.
    pub residual_l: f64,
}

/// What one element's port brought into its node [l] (negative: it took out).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PortVolume {
    /// The element's id.
    pub element: String,
    /// The port, as its kind names it (`in`, `a`).
    pub port: String,
    /// What it brought in, ∫−q dt [l].
    pub l: f64,
}

/// An element's energy taken from the circuit over the run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ElementEnergy {
    /// The element's id.
    pub element: String,
    /// Energy taken from the circuit, ∫ Σ p·q dt over its ports [kJ] (a pump's negative).
    pub kj: f64,
}

impl CircuitSummary {
    /// The figures of a run so far.
    pub fn of(sim: &CircuitSimulation) -> Self {
        let c = sim.circuit();
        let tr = sim.trace();
        let last = tr.t_s.len().saturating_sub(1);
        let at_end = |i: usize| tr.values[i].get(last).copied().unwrap_or(f64::NAN);
        Self {
            preset: c.preset.name.clone(),
            t_end_s: sim.t_s(),
            wall_time_s: 0.0,
            stats: sim.stats(),
            nodes: c
                .nodes
                .iter()
                .zip(sim.peaks())
                .enumerate()
                .map(|(k, (n, (t, p)))| NodeFigures {
                    node: n.name.clone(),
                    peak_mpa: p * 1e-6,
                    peak_t_s: *t,
                    end_mpa: at_end(k) * 1e-6,
                })
                .collect(),
            end: tr
                .columns
                .iter()
                .enumerate()
                .skip(c.nodes.len())
                .map(|(i, col)| SignalEnd {
                    column: col.name.clone(),
                    value: col.quantity.from_si(at_end(i)),
                })
                .collect(),
            events: sim
                .mode_changes()
                .iter()
                .map(|m| EventFigure {
                    t_s: m.t_s,
                    element: c.elements[m.element].id.clone(),
                    what: m.what.to_owned(),
                })
                .collect(),
            energy: c
                .elements
                .iter()
                .zip(sim.energy_j())
                .map(|(e, j)| ElementEnergy {
                    element: e.id.clone(),
                    kj: j * 1e-3,
                })
                .collect(),
            volumes: c
                .nodes
                .iter()
                .zip(sim.volumes())
                .map(|(n, v)| NodeBalance {
                    node: n.name.clone(),
                    into: v
                        .ports
                        .iter()
                        .zip(&v.into_m3)
                        .map(|((e, j), m3)| PortVolume {
                            element: c.elements[*e].id.clone(),
                            port: c.elements[*e].kind.ports[*j].to_owned(),
                            l: m3 * 1e3,
                        })
                        .collect(),
                    stored_l: v.stored_m3 * 1e3,
                    residual_l: v.residual_m3() * 1e3,
                })
                .collect(),
        }
    }

    /// The figures as a few lines of text: the nodes' peaks, the signals at the end, the
    /// first mode changes.
    pub fn to_text(&self) -> String {
        use std::fmt::Write as _;
        let mut out = String::new();
        let s = &self.stats;
        let _ = writeln!(
            out,
            "{}: {:.3} s simulated in {:.1} ms, {} steps ({} rejected), {} mode changes",
            self.preset,
            self.t_end_s,
            self.wall_time_s * 1e3,
            s.steps,
            s.rejected,
            s.events
        );
        let _ = writeln!(out, "  node        peak [MPa]   at [s]   end [MPa]");
        for n in &self.nodes {
            let _ = writeln!(
                out,
                "  {:<10} {:>11.3} {:>8.4} {:>11.3}",
                n.node, n.peak_mpa, n.peak_t_s, n.end_mpa
            );
        }
        let energies: Vec<String> = self
            .energy
            .iter()
            .map(|e| format!("{} {:.3}", e.element, e.kj))
            .collect();
        let _ = writeln!(
            out,
            "  energy taken from the circuit [kJ] (a source's negative): {}",
            energies.join(", ")
        );
        let _ = writeln!(
            out,
            "  volumes into each node [l] (by element and port; stored: its compliance's):"
        );
        for n in &self.volumes {
            let into: Vec<String> = n
                .into
                .iter()
                .map(|v| format!("{}.{} {:.4}", v.element, v.port, v.l))
                .collect();
            let _ = writeln!(
                out,
                "    {:<10} {}; stored {:.4}, residual {:.1e}",
                n.node,
                into.join(", "),
                n.stored_l,
                n.residual_l
            );
        }
        let _ = writeln!(out, "  at the end:");
        for e in &self.end {
            let _ = writeln!(out, "    {:<24} {:>12.4}", e.column, e.value);
        }
        const SHOWN: usize = 12;
        if !self.events.is_empty() {
            let _ = writeln!(out, "  mode changes:");
            for e in self.events.iter().take(SHOWN) {
                let _ = writeln!(out, "    {:>8.4} s  {} {}", e.t_s, e.element, e.what);
            }
            if self.events.len() > SHOWN {
                let _ = writeln!(out, "    … and {} more", self.events.len() - SHOWN);
            }
        }
        out
    }
}
