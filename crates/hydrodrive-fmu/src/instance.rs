//! One FMU instance in safe Rust: the FMI 2.0 co-simulation state machine around a
//! [`Simulation`] that keeps no trace. The C boundary (`ffi.rs`) only converts arguments and
//! calls these methods; every refusal is an [`FmuError`] whose text reaches the importer's
//! logger.

use crate::variables::Variable;
use hydrodrive_core::model::{Inputs, Outputs};
use hydrodrive_core::params::table::Range;
use hydrodrive_core::params::units::LITRE_PER_MIN;
use hydrodrive_core::params::{DEFAULT_PRESET, Params, PresetSource, row};
use hydrodrive_core::sim::{SimError, Simulation};
use hydrodrive_core::stages::Stages;
use hydrodrive_core::trace::M3_S_TO_LPM;
use std::cell::OnceCell;

/// Where an instance is in the FMI 2.0 co-simulation state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// After `fmi2Instantiate` (and `fmi2SetupExperiment`): parameters may be set, and the
    /// outputs read are those at t = 0 of the parameters set so far.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`: as
    /// `Instantiated`.
    Initialization,
    /// Stepping.
    StepComplete,
    /// After `fmi2Terminate`: only getters, `fmi2Reset` and `fmi2FreeInstance` remain.
    Terminated,
    /// After an error: only getters, `fmi2Reset` and `fmi2FreeInstance` remain.
    Failed,
}

impl Phase {
    /// `call` refused in this phase.
    pub(crate) fn refuse(self, call: &'static str) -> FmuError {
        let phase = match self {
            Phase::Instantiated => "before fmi2EnterInitializationMode",
            Phase::Initialization => "in initialization mode",
            Phase::StepComplete => "while stepping",
            Phase::Terminated => "after fmi2Terminate",
            Phase::Failed => "after an error (call fmi2Reset or fmi2FreeInstance)",
        };
        FmuError::Order {
            call,
            phase: phase.to_owned(),
        }
    }

    /// Where a fixed parameter (or the drive's preset) may be set: before
    /// `fmi2ExitInitializationMode`.
    pub(crate) const BEFORE_STEPPING: &[Phase] = &[Phase::Instantiated, Phase::Initialization];

    /// Where an input may be set: before stepping and while stepping.
    pub(crate) const INPUTS_SETTABLE: &[Phase] = &[
        Phase::Instantiated,
        Phase::Initialization,
        Phase::StepComplete,
    ];

    /// `fmi2EnterInitializationMode`: from instantiated to initialization.
    pub(crate) fn enter_initialization(&mut self) -> Result<(), FmuError> {
        self.require("fmi2EnterInitializationMode", &[Phase::Instantiated])?;
        *self = Phase::Initialization;
        Ok(())
    }

    /// `fmi2Terminate`: from initialization, stepping or a failure to terminated.
    pub(crate) fn terminate(&mut self) -> Result<(), FmuError> {
        self.require(
            "fmi2Terminate",
            &[Phase::StepComplete, Phase::Initialization, Phase::Failed],
        )?;
        *self = Phase::Terminated;
        Ok(())
    }

    /// `call` allowed if this phase is one of `allowed`, else refused.
    pub(crate) fn require(self, call: &'static str, allowed: &[Phase]) -> Result<(), FmuError> {
        if allowed.contains(&self) {
            Ok(())
        } else {
            Err(self.refuse(call))
        }
    }
}

/// Why a call was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FmuError {
    #[error("{call} is not allowed {phase}")]
    Order { call: &'static str, phase: String },
    #[error("no {kind} variable has value reference {vr}")]
    UnknownReference { kind: &'static str, vr: u32 },
    #[error("{name} cannot be set: it is an output")]
    SetOutput { name: String },
    #[error(
        "{name} is a fixed parameter: set it before fmi2ExitInitializationMode (or call fmi2Reset)"
    )]
    Fixed { name: String },
    #[error("{name} = {value}{unit} is refused: {why}")]
    BadValue {
        name: String,
        value: f64,
        unit: String,
        why: String,
    },
    #[error("{0}")]
    Params(String),
    #[error("the simulation failed at t = {t_s} s: {reason}")]
    Solver { t_s: f64, reason: String },
    #[error("fmi2DoStep from t = {given} s, but the FMU is at t = {at} s")]
    Time { given: f64, at: f64 },
    #[error("{what} is not supported by this FMU: {why}")]
    Unsupported {
        what: &'static str,
        why: &'static str,
    },
    #[error("this FMU is for co-simulation; it cannot be instantiated for model exchange")]
    NotCoSimulation,
    #[error(
        "the GUID {given} is not this FMU's ({expected}): the binary and modelDescription.xml do not belong together"
    )]
    Guid { given: String, expected: String },
    #[error("the drive starts cold at t = 0 s; a start time of {0} s is not supported")]
    StartTime(f64),
    #[error(
        "a circuit starts at t = 0 s, at its nodes' initial pressures; a start time of {0} s is not supported"
    )]
    CircuitStartTime(f64),
    #[error("{0}")]
    Resources(String),
}

/// One FMU instance.
pub struct Instance {
    phase: Phase,
    preset: String,
    /// Parameters set by the importer, as `key=value` overrides of the preset.
    overrides: Vec<(&'static str, f64)>,
    tolerance: Option<f64>,
    /// What the importer set the inputs to; `None` follows the preset's law.
    load_torque_nm: Option<f64>,
    pump_feed_lpm: Option<f64>,
    sim: Option<Simulation>,
    /// The communication point reached [s].
    t_s: f64,
    /// The stages of the start-up the preset runs by its own laws, from
    /// `fmi2ExitInitializationMode` on.
    preview: Option<Preview>,
    /// Before `fmi2ExitInitializationMode`, what it will start from, made when first read:
    /// the outputs at t = 0 and the stage preview (a whole run, so made once, not per read).
    /// Every setter forgets them, so a read is always of the values set so far.
    start_outputs: OnceCell<Result<Outputs, FmuError>>,
    start_preview: OnceCell<Result<Option<Preview>, FmuError>>,
}

/// The stages of the start-up the parameters' run goes through by the preset's own laws.
#[derive(Clone, Copy, Debug)]
struct Preview {
    stages: Stages,
    /// The end of the run they were found on [s]: the parameters' `run.t_end_s`, at most
    /// [`PREVIEW_MAX_S`]. Not the experiment's stop time, so a master that gives none sees the
    /// same stages as one that does.
    end_s: f64,
    /// The first instant an input was set [s]: from there on the future is the importer's.
    until_s: f64,
}

impl Preview {
    /// The stage at communication point `t_s`, 0 where it is not known.
    fn stage_at(&self, t_s: f64) -> i32 {
        if t_s > self.until_s {
            return 0;
        }
        // A communication point within the time tolerance of a stage boundary (a sample time
        // of the preview) is at it: a sum of steps is not k·Δt to the bit.
        let tol = TIME_TOLERANCE * t_s.abs().max(1.0);
        let stage = self.stages.stage_at(t_s + tol);
        // Past the previewed run only steady operation is known: the start-up is over and
        // the preset's laws (constant or periodic) go on as they were. A start-up still under
        // way at the run's end could go any way after it.
        if t_s <= self.end_s + tol || stage == 4 {
            i32::from(stage)
        } else {
            0
        }
    }
}

/// Why the simulation stopped, in the FMU's words (it keeps no trace to speak of).
fn solver_reason(e: &SimError) -> String {
    match e {
        SimError::Solver(s) => s.to_string(),
        other => other.to_string(),
    }
}

/// The longest run the stage preview is solved for [s]: a start-up's stages lie in its first
/// seconds, and the preview's trace stays under a few megabytes.
const PREVIEW_MAX_S: f64 = 60.0;

/// Two times closer than this (relative, at least 1 s) are one communication point.
const TIME_TOLERANCE: f64 = 1e-9;

/// A `fmi2DoStep`'s arguments checked: its communication point `t_s` the one reached, `at_s`
/// (within the time tolerance), its step `h_s` finite and not negative.
pub(crate) fn check_step(t_s: f64, h_s: f64, at_s: f64) -> Result<(), FmuError> {
    let tol = TIME_TOLERANCE * t_s.abs().max(1.0);
    if (t_s - at_s).abs() > tol {
        return Err(FmuError::Time {
            given: t_s,
            at: at_s,
        });
    }
    if !(h_s.is_finite() && h_s >= 0.0) {
        return Err(FmuError::BadValue {
            name: "communicationStepSize".into(),
            value: h_s,
            unit: " s".to_owned(),
            why: "a step must be finite and not negative".to_owned(),
        });
    }
    Ok(())
}

/// `fmi2SetupExperiment`'s arguments checked, the same for the drive and a circuit: the start
/// at t = 0 (else `start_refused`), the tolerance inside `rel_tol` (the range of the
/// `run.rel_tol` key), the stop time after the start.
pub(crate) fn check_experiment(
    tolerance: Option<f64>,
    start_time_s: f64,
    stop_time_s: Option<f64>,
    rel_tol: Option<Range>,
    start_refused: fn(f64) -> FmuError,
) -> Result<(), FmuError> {
    if start_time_s != 0.0 {
        return Err(start_refused(start_time_s));
    }
    if let Some(tol) = tolerance
        && !rel_tol.is_some_and(|r| r.contains(tol))
    {
        return Err(FmuError::BadValue {
            name: "tolerance".into(),
            value: tol,
            unit: String::new(),
            why: format!(
                "the solver's relative tolerance must lie in {}",
                rel_tol.map_or_else(String::new, |r| r.describe())
            ),
        });
    }
    if let Some(stop) = stop_time_s
        && !(stop.is_finite() && stop > 0.0)
    {
        return Err(FmuError::BadValue {
            name: "stopTime".into(),
            value: stop,
            unit: " s".to_owned(),
            why: "the stop time must be after the start".to_owned(),
        });
    }
    Ok(())
}

impl Default for Instance {
    fn default() -> Self {
        Self::new()
    }
}

impl Instance {
    pub fn new() -> Self {
        Self {
            phase: Phase::Instantiated,
            preset: DEFAULT_PRESET.to_owned(),
            overrides: Vec::new(),
            tolerance: None,
            load_torque_nm: None,
            pump_feed_lpm: None,
            sim: None,
            t_s: 0.0,
            preview: None,
            start_outputs: OnceCell::new(),
            start_preview: OnceCell::new(),
        }
    }

    /// Checks the arguments of `fmi2Instantiate`.
    pub fn instantiate(co_simulation: bool, guid: &str) -> Result<Self, FmuError> {
        if !co_simulation {
            return Err(FmuError::NotCoSimulation);
        }
        let expected = crate::description::guid();
        if guid != expected {
            return Err(FmuError::Guid {
                given: guid.to_owned(),
                expected,
            });
        }
        Ok(Self::new())
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Forgets what was made from the values set so far (the start's outputs and preview).
    fn changed(&mut self) {
        self.start_outputs = OnceCell::new();
        self.start_preview = OnceCell::new();
    }

    /// Marks the instance failed when `result` is an error, so later calls are refused.
    fn failing<T>(&mut self, result: Result<T, FmuError>) -> Result<T, FmuError> {
        if result.is_err() && self.phase == Phase::StepComplete {
            self.phase = Phase::Failed;
        }
        result
    }

    /// `fmi2SetupExperiment`. The stop time is checked but not used: the solver's steps, the
    /// run's parameters and the stage preview are the same with or without one, so a master
    /// that gives none gets the same results.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time_s: f64,
        stop_time_s: Option<f64>,
    ) -> Result<(), FmuError> {
        self.phase
            .require("fmi2SetupExperiment", &[Phase::Instantiated])?;
        check_experiment(
            tolerance,
            start_time_s,
            stop_time_s,
            row("run.rel_tol").map(|r| r.range),
            FmuError::StartTime,
        )?;
        self.tolerance = tolerance;
        self.changed();
        Ok(())
    }

    pub fn enter_initialization(&mut self) -> Result<(), FmuError> {
        self.phase.enter_initialization()
    }

    /// The parameters the instance runs: the preset with the importer's values and tolerance.
    pub fn params(&self) -> Result<Params, FmuError> {
        let mut sets: Vec<(String, String)> = self
            .overrides
            .iter()
            .map(|(k, v)| ((*k).to_owned(), format!("{v:?}")))
            .collect();
        if let Some(tol) = self.tolerance {
            sets.push(("run.rel_tol".to_owned(), format!("{tol:?}")));
        }
        PresetSource::find(&self.preset)
            .and_then(|s| s.resolve(&sets))
            .map_err(|e| FmuError::Params(e.to_string()))
    }

    fn inputs(&self) -> Inputs {
        Inputs {
            load_torque_nm: self.load_torque_nm,
            feed_m3_s: self.pump_feed_lpm.map(|q| LITRE_PER_MIN.to_si(q)),
        }
    }

    /// The simulation at t = 0 of the values set so far, as stepping starts from it.
    fn start(&self) -> Result<Simulation, FmuError> {
        let mut sim =
            Simulation::new(self.params()?).map_err(|e| FmuError::Params(e.to_string()))?;
        sim.set_keep_trace(false);
        sim.set_inputs_at(0.0, self.inputs())
            .map_err(|e| FmuError::Params(e.to_string()))?;
        Ok(sim)
    }

    /// The outputs at t = 0 of the values set so far (before stepping).
    fn start_outputs(&self) -> Result<Outputs, FmuError> {
        self.start_outputs
            .get_or_init(|| {
                self.start()?.outputs_at(0.0).ok_or(FmuError::Solver {
                    t_s: 0.0,
                    reason: "the state at the start is not held".to_owned(),
                })
            })
            .clone()
    }

    /// The stage preview of the values set so far: the parameters' own run, up to
    /// [`PREVIEW_MAX_S`]. None once an input is set (the future is then the importer's) or
    /// when that run fails.
    fn start_preview(&self) -> Result<Option<Preview>, FmuError> {
        self.start_preview
            .get_or_init(|| {
                let mut params = self.params()?;
                if self.load_torque_nm.is_some() || self.pump_feed_lpm.is_some() {
                    return Ok(None);
                }
                params.run.t_end_s = params.run.t_end_s.min(PREVIEW_MAX_S);
                let end_s = params.run.t_end_s;
                Ok(Simulation::run(params).ok().map(|s| Preview {
                    stages: s.stages(),
                    end_s,
                    until_s: f64::INFINITY,
                }))
            })
            .clone()
    }

    pub fn exit_initialization(&mut self) -> Result<(), FmuError> {
        self.phase
            .require("fmi2ExitInitializationMode", &[Phase::Initialization])?;
        let preview = self.start_preview()?;
        let sim = self.start()?;
        self.preview = preview;
        self.sim = Some(sim);
        self.t_s = 0.0;
        self.phase = Phase::StepComplete;
        Ok(())
    }

    pub fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), FmuError> {
        self.phase.require("fmi2DoStep", &[Phase::StepComplete])?;
        let result = self.step_inner(t_s, h_s);
        self.failing(result)
    }

    fn step_inner(&mut self, t_s: f64, h_s: f64) -> Result<(), FmuError> {
        check_step(t_s, h_s, self.t_s)?;
        let inputs = self.inputs();
        let Some(sim) = self.sim.as_mut() else {
            return Err(self.phase.refuse("fmi2DoStep"));
        };
        if inputs != sim.drive().inputs {
            if let Some(p) = &mut self.preview {
                p.until_s = p.until_s.min(self.t_s);
            }
            sim.set_inputs_at(self.t_s, inputs)
                .map_err(|e| FmuError::Solver {
                    t_s: self.t_s,
                    reason: solver_reason(&e),
                })?;
        }
        let target = self.t_s + h_s;
        // The steps are aimed at the run's end (the parameters' `run.t_end_s`) and, past it, at
        // nothing: where they fall depends neither on the communication points nor on the
        // stop time, so a master with no stop time gets the same results as one with, and a
        // run to t_end ends on a step there, as `hydrodrive run` does.
        let end = sim.params().run.t_end_s;
        let failed = |sim: &Simulation, e: SimError| FmuError::Solver {
            t_s: sim.t_s(),
            reason: solver_reason(&e),
        };
        if target > end && sim.t_s() < end {
            sim.advance_past(end, end).map_err(|e| failed(sim, e))?;
        }
        let horizon = if target <= end { end } else { f64::INFINITY };
        sim.advance_past(target, horizon)
            .map_err(|e| failed(sim, e))?;
        self.t_s = target;
        Ok(())
    }

    pub fn terminate(&mut self) -> Result<(), FmuError> {
        self.phase.terminate()
    }

    /// Back to the state after `fmi2Instantiate`: everything set is forgotten.
    pub fn reset(&mut self) {
        *self = Self::new();
    }

    pub fn set_real(&mut self, vr: u32, value: f64) -> Result<(), FmuError> {
        let var = Variable::real(vr).ok_or(FmuError::UnknownReference { kind: "Real", vr })?;
        self.changed();
        match var {
            Variable::Parameter(r) => {
                self.phase
                    .require("fmi2SetReal on a parameter", Phase::BEFORE_STEPPING)
                    .map_err(|_| FmuError::Fixed { name: r.key.into() })?;
                if !r.range.contains(value) {
                    return Err(FmuError::BadValue {
                        name: r.key.into(),
                        value,
                        unit: r.unit.suffix(),
                        why: format!("allowed {}{}", r.range.describe(), r.unit.suffix()),
                    });
                }
                self.overrides.retain(|(k, _)| *k != r.key);
                self.overrides.push((r.key, value));
                Ok(())
            }
            Variable::LoadTorque | Variable::PumpFeed => {
                self.phase
                    .require("fmi2SetReal on an input", Phase::INPUTS_SETTABLE)?;
                if !(value.is_finite() && value >= 0.0) {
                    return Err(FmuError::BadValue {
                        name: var.name().into(),
                        value,
                        unit: if var == Variable::LoadTorque {
                            " N·m"
                        } else {
                            " l/min"
                        }
                        .to_owned(),
                        why: "an input must be finite and not negative".to_owned(),
                    });
                }
                if var == Variable::LoadTorque {
                    self.load_torque_nm = Some(value);
                } else {
                    self.pump_feed_lpm = Some(value);
                }
                Ok(())
            }
            Variable::Output(_) | Variable::Stage | Variable::Preset => Err(FmuError::SetOutput {
                name: var.name().into(),
            }),
        }
    }

    pub fn get_real(&self, vr: u32) -> Result<f64, FmuError> {
        let var = Variable::real(vr).ok_or(FmuError::UnknownReference { kind: "Real", vr })?;
        match var {
            Variable::Parameter(r) => Ok(match &self.sim {
                Some(sim) => r.value(sim.params()),
                None => self
                    .overrides
                    .iter()
                    .find(|(k, _)| *k == r.key)
                    .map(|(_, v)| *v)
                    .map_or_else(|| self.params().map(|p| r.value(&p)), Ok)?,
            }),
            Variable::LoadTorque => Ok(match (&self.sim, self.load_torque_nm) {
                (_, Some(m)) => m,
                (Some(sim), None) => sim.drive().load_torque_nm(self.t_s),
                (None, None) => self.params()?.load.torque_nm,
            }),
            Variable::PumpFeed => Ok(match (&self.sim, self.pump_feed_lpm) {
                (_, Some(q)) => q,
                (Some(sim), None) => sim.drive().feed_m3_s(self.t_s) * M3_S_TO_LPM,
                (None, None) => self.params()?.pump.feed_lpm,
            }),
            Variable::Output(signal) => {
                // Before stepping (FMI 2.0 lets a master read outputs in initialization mode,
                // and one that observes them does so at once): the start, t = 0.
                let o = match &self.sim {
                    Some(sim) => sim.outputs_at(self.t_s).ok_or(FmuError::Solver {
                        t_s: self.t_s,
                        reason: "the state at the communication point is not held".to_owned(),
                    })?,
                    None => self.start_outputs()?,
                };
                Ok(signal.of(&o))
            }
            Variable::Stage | Variable::Preset => {
                Err(FmuError::UnknownReference { kind: "Real", vr })
            }
        }
    }

    pub fn get_integer(&self, vr: u32) -> Result<i32, FmuError> {
        if vr != crate::variables::VR_STAGE {
            return Err(FmuError::UnknownReference {
                kind: "Integer",
                vr,
            });
        }
        let preview = match &self.sim {
            Some(_) => self.preview,
            None => self.start_preview()?,
        };
        Ok(preview.map_or(0, |p| p.stage_at(self.t_s)))
    }

    pub fn set_integer(&mut self, vr: u32, _value: i32) -> Result<(), FmuError> {
        if vr == crate::variables::VR_STAGE {
            Err(FmuError::SetOutput {
                name: "stage".into(),
            })
        } else {
            Err(FmuError::UnknownReference {
                kind: "Integer",
                vr,
            })
        }
    }

    pub fn get_string(&self, vr: u32) -> Result<&str, FmuError> {
        if vr == crate::variables::VR_PRESET {
            Ok(&self.preset)
        } else {
            Err(FmuError::UnknownReference { kind: "String", vr })
        }
    }

    pub fn set_string(&mut self, vr: u32, value: &str) -> Result<(), FmuError> {
        if vr != crate::variables::VR_PRESET {
            return Err(FmuError::UnknownReference { kind: "String", vr });
        }
        self.phase
            .require("fmi2SetString on preset", Phase::BEFORE_STEPPING)
            .map_err(|_| FmuError::Fixed {
                name: "preset".into(),
            })?;
        PresetSource::find(value).map_err(|e| FmuError::Params(e.to_string()))?;
        value.clone_into(&mut self.preset);
        self.changed();
        Ok(())
    }

    /// After a failure inside a call (a panic caught at the boundary): only getters, reset and
    /// free remain.
    pub fn fail(&mut self) {
        self.phase = Phase::Failed;
    }

    /// The last communication point reached [s].
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    /// Warnings about the parameters (legal values with an outcome a user may not expect).
    pub fn warnings(&self) -> Vec<String> {
        self.params().map(|p| p.warnings()).unwrap_or_default()
    }
}

/// What the C functions call: an instance of the drive ([`Instance`]) or of a circuit
/// ([`crate::circuit::CircuitInstance`]), one state machine of the standard each.
pub trait Slave {
    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time_s: f64,
        stop_time_s: Option<f64>,
    ) -> Result<(), FmuError>;
    fn enter_initialization(&mut self) -> Result<(), FmuError>;
    fn exit_initialization(&mut self) -> Result<(), FmuError>;
    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), FmuError>;
    fn terminate(&mut self) -> Result<(), FmuError>;
    fn reset(&mut self);
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), FmuError>;
    fn get_real(&self, vr: u32) -> Result<f64, FmuError>;
    fn get_integer(&self, vr: u32) -> Result<i32, FmuError>;
    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), FmuError>;
    fn get_string(&self, vr: u32) -> Result<&str, FmuError>;
    fn set_string(&mut self, vr: u32, value: &str) -> Result<(), FmuError>;
    fn fail(&mut self);
    fn time_s(&self) -> f64;
    fn warnings(&self) -> Vec<String>;
}

impl Slave for Instance {
    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time_s: f64,
        stop_time_s: Option<f64>,
    ) -> Result<(), FmuError> {
        Instance::setup_experiment(self, tolerance, start_time_s, stop_time_s)
    }
    fn enter_initialization(&mut self) -> Result<(), FmuError> {
        Instance::enter_initialization(self)
    }
    fn exit_initialization(&mut self) -> Result<(), FmuError> {
        Instance::exit_initialization(self)
    }
    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), FmuError> {
        Instance::do_step(self, t_s, h_s)
    }
    fn terminate(&mut self) -> Result<(), FmuError> {
        Instance::terminate(self)
    }
    fn reset(&mut self) {
        Instance::reset(self);
    }
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), FmuError> {
        Instance::set_real(self, vr, value)
    }
    fn get_real(&self, vr: u32) -> Result<f64, FmuError> {
        Instance::get_real(self, vr)
    }
    fn get_integer(&self, vr: u32) -> Result<i32, FmuError> {
        Instance::get_integer(self, vr)
    }
    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), FmuError> {
        Instance::set_integer(self, vr, value)
    }
    fn get_string(&self, vr: u32) -> Result<&str, FmuError> {
        Instance::get_string(self, vr)
    }
    fn set_string(&mut self, vr: u32, value: &str) -> Result<(), FmuError> {
        Instance::set_string(self, vr, value)
    }
    fn fail(&mut self) {
        Instance::fail(self);
    }
    fn time_s(&self) -> f64 {
        Instance::time_s(self)
    }
    fn warnings(&self) -> Vec<String> {
        Instance::warnings(self)
    }
}
