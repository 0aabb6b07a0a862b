//! A circuit of elements (`hydrodrive_core::circuit`) as an FMU: one shared library for every
//! circuit, the circuit's preset text in the archive's `resources/circuit.toml`, read at
//! `fmi2Instantiate`. The variables are generated from that text: every numeric key of the
//! circuit as a fixed parameter, the time laws a master would drive from outside as inputs,
//! and the CSV's columns as outputs. The GUID hashes the description and the text, so an
//! archive whose description and circuit do not belong together is refused.
//!
//! The run is `hydrodrive run`'s: its steps are aimed at `run.t_end_s` (then at nothing), so
//! they are where the solver wants them whatever the communication points; the outputs at a
//! communication point come from the step's interpolant, as the CSV's samples do. An input set
//! at a communication point acts from there on, as `hydrodrive run --change` does: the run is
//! put back onto that instant as a run stepped to it would stand there
//! ([`CircuitSimulation::set_circuit_at`]) and goes on with the new values.

use crate::description::{Document, bounds, document, escape, guid_of, number, unit_attr};
use crate::instance::{FmuError, Phase, Slave, check_experiment, check_step};
use hydrodrive_core::circuit::preset::NumericKey;
use hydrodrive_core::circuit::sim::{CircuitError, CircuitSimulation};
use hydrodrive_core::circuit::{Circuit, CircuitPreset, Column};
use hydrodrive_core::model::element::Quantity;
use hydrodrive_core::params::PresetSource;
use std::cell::OnceCell;
use std::fmt::Write as _;
use std::sync::Arc;

/// The circuit's file inside the archive's `resources/`.
pub const RESOURCE: &str = "circuit.toml";
/// The first input's value reference; the inputs follow in element order.
pub const VR_INPUTS: u32 = 100_000;
/// The first output's value reference; the outputs follow in the CSV's column order.
pub const VR_OUTPUTS: u32 = 200_000;

/// The circuit preset `name_or_path`, a shipped circuit's name or a TOML file, as
/// `cargo xtask fmu --preset` packs it: `(label, text)`. A drive's preset is refused: the
/// drive's FMU takes it as its `preset` parameter.
pub fn circuit_source(name_or_path: &str) -> Result<(String, String), String> {
    let source = PresetSource::find(name_or_path).map_err(|e| e.to_string())?;
    if !source.is_circuit() {
        return Err(format!(
            "{} is a preset of the drive, not a circuit: the drive's FMU (without --preset) takes it as its `preset` parameter",
            source.label
        ));
    }
    Ok((source.label, source.text))
}

/// The FMU's file name for a circuit: `hydrodrive-<name>.fmu`, the name kept to letters,
/// digits, `-` and `_`.
pub fn file_name(model: &CircuitModel) -> String {
    let name: String = model_name(&model.preset)
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect();
    format!("hydrodrive-{name}.fmu")
}

/// A time law of an element kind that a master may drive from outside instead.
struct Law {
    kind: &'static str,
    /// The input's name after the element's id (`valve_position`).
    name: &'static str,
    /// The keys that take the input's value; the first gives its unit, range and start.
    fields: &'static [&'static str],
    /// The law's other keys, held at these values once the input is set, so that the input is
    /// the whole law (no ripple or rise on top of it, as the drive's FMU's inputs).
    rest: &'static [(&'static str, f64)],
    what: &'static str,
}

const LAWS: &[Law] = &[
    Law {
        kind: "pump",
        name: "feed_lpm",
        fields: &["feed_lpm"],
        rest: &[("ripple_depth", 0.0)],
        what: "Geometric feed Q10, without ripple,",
    },
    Law {
        kind: "distributor",
        name: "position",
        fields: &["position_from", "position_to"],
        rest: &[],
        what: "Spool position u (1 P to A, 0 centre, -1 P to B)",
    },
    Law {
        kind: "motor",
        name: "load_torque_nm",
        fields: &["load_torque_nm"],
        rest: &[("load_rise_s", 0.0), ("load_ripple_nm", 0.0)],
        what: "Load moment Mc on the shaft, without rise or ripple,",
    },
    Law {
        kind: "cylinder",
        name: "load_n",
        fields: &["load_n"],
        rest: &[],
        what: "Load force FL against extension",
    },
];

/// One input of a circuit's FMU: an element's time law, replaced by the master's value.
#[derive(Clone, Debug)]
pub struct Input {
    /// As the importer sees it: `<id>_<law>` (`valve_position`).
    pub name: String,
    /// The key whose row gives its unit and range, and whose preset value is its start.
    pub key: NumericKey,
    /// Its value while not set: the preset's value of [`Self::key`].
    pub start: f64,
    /// What it sets, in the description's words.
    pub description: String,
    /// The keys that take its value, and the law's others with the values they are held at.
    fields: Vec<String>,
    rest: Vec<(String, f64)>,
}

impl Input {
    /// The `(key, value)` overrides the input at `value` makes, as `--set` or `--change`
    /// take them.
    pub fn overrides(&self, value: f64) -> Vec<(String, String)> {
        self.fields
            .iter()
            .map(|k| (k.clone(), format!("{value:?}")))
            .chain(self.rest.iter().map(|(k, v)| (k.clone(), format!("{v:?}"))))
            .collect()
    }
}

/// A circuit's FMU: its preset, variables and description, all from the preset's text.
#[derive(Clone, Debug)]
pub struct CircuitModel {
    /// The preset's text, as the archive's `resources/circuit.toml` holds it.
    pub text: String,
    /// The preset, parsed and checked.
    pub preset: CircuitPreset,
    /// Every numeric key with its start value: the parameters, value reference = index.
    pub parameters: Vec<(NumericKey, f64)>,
    /// The inputs, value reference [`VR_INPUTS`] + index.
    pub inputs: Vec<Input>,
    /// The outputs, the CSV's columns, value reference [`VR_OUTPUTS`] + index.
    pub outputs: Vec<Column>,
    /// The shared library's name in the archive, `hydrodrive_<preset name>`.
    pub model_identifier: String,
    /// The GUID: a hash of the description's body and of the text.
    pub guid: String,
    xml: String,
}

/// The model name: the preset's `name`, or `circuit` when it has none.
fn model_name(preset: &CircuitPreset) -> &str {
    if preset.name.trim().is_empty() {
        "circuit"
    } else {
        preset.name.trim()
    }
}

/// `hydrodrive_` and the model name as a C identifier (FMI's rule for a model identifier).
fn identifier(name: &str) -> String {
    let tail: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    format!("hydrodrive_{tail}")
}

fn quantity_words(q: Quantity) -> &'static str {
    match q {
        Quantity::Pressure => "Pressure",
        Quantity::Flow => "Flow",
        Quantity::Position => "Position",
        Quantity::Velocity => "Velocity",
        Quantity::Speed => "Speed",
        Quantity::Torque => "Torque",
        Quantity::Force => "Force",
        Quantity::Volume => "Volume",
    }
}

impl CircuitModel {
    /// The FMU of the circuit preset `text`; `label` names it in errors.
    pub fn from_text(label: &str, text: &str) -> Result<Self, String> {
        let preset = CircuitPreset::parse(label, text).map_err(|e| e.to_string())?;
        let circuit = Circuit::build(&preset, label).map_err(|e| e.to_string())?;
        let parameters = preset.numeric_fields();
        let mut inputs = Vec::new();
        for e in &preset.elements {
            let Some(law) = LAWS.iter().find(|l| l.kind == e.kind.name) else {
                continue;
            };
            let key = |field: &str| format!("{}.{field}", e.id);
            let first = key(law.fields[0]);
            let Some((field, start)) = parameters.iter().find(|(k, _)| k.key == first) else {
                return Err(format!("{label}: {first} is not a key of the circuit"));
            };
            let fields: Vec<String> = law.fields.iter().map(|f| key(f)).collect();
            let rest: Vec<(String, f64)> = law.rest.iter().map(|(f, v)| (key(f), *v)).collect();
            let mut held = fields.join(" and ");
            for (k, v) in &rest {
                let _ = write!(held, ", {k} = {v}");
            }
            inputs.push(Input {
                name: format!("{}_{}", e.id, law.name),
                key: field.clone(),
                start: *start,
                description: format!(
                    "{} of {} '{}': from the communication point it is set at on, a constant in place of the preset's law (it sets {held}, as run --change does); until set, the preset's law",
                    law.what, e.kind.name, e.id
                ),
                fields,
                rest,
            });
        }
        let outputs = circuit.columns();
        let mut names: Vec<&str> = parameters.iter().map(|(k, _)| k.key.as_str()).collect();
        names.extend(inputs.iter().map(|i| i.name.as_str()));
        names.extend(outputs.iter().map(|c| c.name.as_str()));
        let mut sorted = names.clone();
        sorted.sort_unstable();
        if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
            return Err(format!(
                "{label}: two of the FMU's variables would be named {}: rename an element",
                w[0]
            ));
        }
        let mut me = Self {
            text: text.to_owned(),
            model_identifier: identifier(model_name(&preset)),
            preset,
            parameters,
            inputs,
            outputs,
            guid: String::new(),
            xml: String::new(),
        };
        let body = me.body(&circuit);
        let mut hashed = body.clone().into_bytes();
        hashed.push(0);
        hashed.extend_from_slice(text.as_bytes());
        me.guid = guid_of(&hashed);
        me.xml = body.replacen("guid=\"GUID\"", &format!("guid=\"{}\"", me.guid), 1);
        Ok(me)
    }

    /// `modelDescription.xml`.
    pub fn model_description_xml(&self) -> &str {
        &self.xml
    }

    /// The value reference of the variable called `name`.
    pub fn vr_of(&self, name: &str) -> Option<u32> {
        if let Some(i) = self.parameters.iter().position(|(k, _)| k.key == name) {
            return u32::try_from(i).ok();
        }
        if let Some(i) = self.inputs.iter().position(|i| i.name == name) {
            return u32::try_from(i).ok().map(|i| VR_INPUTS + i);
        }
        self.outputs
            .iter()
            .position(|c| c.name == name)
            .and_then(|i| u32::try_from(i).ok())
            .map(|i| VR_OUTPUTS + i)
    }

    fn output_description(&self, circuit: &Circuit, c: &Column) -> String {
        let words = quantity_words(c.quantity);
        let Some(e) = c.element.and_then(|i| circuit.elements.get(i)) else {
            let node = c
                .name
                .strip_prefix("p_")
                .and_then(|n| n.strip_suffix("_mpa"))
                .unwrap_or(&c.name);
            return format!("{words} at node {node} (gauge)");
        };
        let part = c
            .name
            .strip_prefix(&format!("{}_{}_", c.quantity.prefix(), e.id))
            .and_then(|rest| rest.strip_suffix(&format!("_{}", c.quantity.unit_suffix())));
        match part {
            Some(p) if e.kind.ports.contains(&p) => {
                format!("{words} at port {p} of {} '{}'", e.kind.name, e.id)
            }
            Some(p) => format!("{words} of {} '{}' ({p})", e.kind.name, e.id),
            None => format!("{words} of {} '{}'", e.kind.name, e.id),
        }
    }

    /// The description with `GUID` in place of the GUID.
    fn body(&self, circuit: &Circuit) -> String {
        let mut units: Vec<&str> = Vec::new();
        let mut note = |u: &'static str| {
            if !u.is_empty() && !units.contains(&u) {
                units.push(u);
            }
        };
        let mut mv = String::new();
        for (vr, (key, value)) in self.parameters.iter().enumerate() {
            note(key.unit.symbol);
            let description = if key.symbol.is_empty() {
                key.help.to_owned()
            } else {
                format!("{}: {}", key.symbol, key.help)
            };
            let _ = writeln!(
                mv,
                "    <ScalarVariable name=\"{}\" valueReference=\"{vr}\" causality=\"parameter\" variability=\"fixed\" description=\"{}\">\n      <Real start=\"{}\"{}{}/>\n    </ScalarVariable>",
                escape(&key.key),
                escape(&description),
                number(*value),
                unit_attr(key.unit.symbol),
                bounds(&key.range)
            );
        }
        for (i, input) in self.inputs.iter().enumerate() {
            note(input.key.unit.symbol);
            let _ = writeln!(
                mv,
                "    <ScalarVariable name=\"{}\" valueReference=\"{}\" causality=\"input\" variability=\"continuous\" description=\"{}\">\n      <Real start=\"{}\"{}{}/>\n    </ScalarVariable>",
                escape(&input.name),
                VR_INPUTS as usize + i,
                escape(&input.description),
                number(input.start),
                unit_attr(input.key.unit.symbol),
                bounds(&input.key.range)
            );
        }
        let first_output = self.parameters.len() + self.inputs.len() + 1;
        for (i, c) in self.outputs.iter().enumerate() {
            note(c.quantity.unit());
            let _ = writeln!(
                mv,
                "    <ScalarVariable name=\"{}\" valueReference=\"{}\" causality=\"output\" variability=\"continuous\" description=\"{}\">\n      <Real{}/>\n    </ScalarVariable>",
                escape(&c.name),
                VR_OUTPUTS as usize + i,
                escape(&self.output_description(circuit, c)),
                unit_attr(c.quantity.unit())
            );
        }
        let p = &self.preset;
        let outputs: Vec<usize> = (0..self.outputs.len()).map(|i| first_output + i).collect();
        document(&Document {
            name: model_name(p),
            description: &format!(
                "A circuit of hydrodrive's elements: {}. Solved by hydrodrive's own stiff integrator with located events.",
                p.description.trim().trim_end_matches('.')
            ),
            model_identifier: &self.model_identifier,
            warnings: false,
            stop_s: p.run_value("t_end_s"),
            tolerance: p.run_value("rel_tol"),
            step_s: p.run_value("sample_interval_s"),
            units: &units,
            variables: &mv,
            outputs: &outputs,
        })
    }
}

/// What a variable's value reference names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Var {
    Parameter(usize),
    Input(usize),
    Output(usize),
}

/// One instance of a circuit's FMU.
pub struct CircuitInstance {
    model: Arc<CircuitModel>,
    phase: Phase,
    /// Each parameter's value: the preset's, or the one set.
    values: Vec<f64>,
    /// The parameters the importer set, in the order set last: the run's `--set`s.
    set: Vec<usize>,
    tolerance: Option<f64>,
    /// What the importer set each input to; `None` follows the preset's law.
    inputs: Vec<Option<f64>>,
    /// The inputs the run goes on with: those set when it last went on.
    applied: Vec<Option<f64>>,
    sim: Option<CircuitSimulation>,
    /// The communication point reached [s].
    t_s: f64,
    /// The outputs at the communication point reached (before stepping: at t = 0 of the values
    /// set so far), in the columns' engineering units; made when first read, forgotten when
    /// anything they depend on changes.
    outputs: OnceCell<Result<Vec<f64>, FmuError>>,
}

fn solver(t_s: f64, e: &CircuitError) -> FmuError {
    FmuError::Solver {
        t_s,
        reason: match e {
            CircuitError::Solver(s) => s.to_string(),
            other => other.to_string(),
        },
    }
}

/// `fmi2DoStep` without a run to step: its run starts at `fmi2ExitInitializationMode`.
fn no_run() -> FmuError {
    FmuError::Order {
        call: "fmi2DoStep",
        phase: "before fmi2ExitInitializationMode".to_owned(),
    }
}

impl CircuitInstance {
    /// An instance after `fmi2Instantiate`.
    pub fn new(model: Arc<CircuitModel>) -> Self {
        let n = model.inputs.len();
        Self {
            values: model.parameters.iter().map(|(_, v)| *v).collect(),
            model,
            phase: Phase::Instantiated,
            set: Vec::new(),
            tolerance: None,
            inputs: vec![None; n],
            applied: vec![None; n],
            sim: None,
            t_s: 0.0,
            outputs: OnceCell::new(),
        }
    }

    /// Checks the arguments of `fmi2Instantiate` against the circuit's text (the archive's
    /// `resources/circuit.toml`); `label` names the text in errors.
    pub fn instantiate(
        co_simulation: bool,
        guid: &str,
        label: &str,
        text: &str,
    ) -> Result<Self, FmuError> {
        if !co_simulation {
            return Err(FmuError::NotCoSimulation);
        }
        let model = CircuitModel::from_text(label, text).map_err(FmuError::Resources)?;
        if guid != model.guid {
            return Err(FmuError::Guid {
                given: guid.to_owned(),
                expected: model.guid,
            });
        }
        Ok(Self::new(Arc::new(model)))
    }

    /// The circuit this instance runs.
    pub fn model(&self) -> &CircuitModel {
        &self.model
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    fn var(&self, vr: u32) -> Option<Var> {
        let index = |base: u32, len: usize| {
            let i = (vr - base) as usize;
            (i < len).then_some(i)
        };
        if vr >= VR_OUTPUTS {
            index(VR_OUTPUTS, self.model.outputs.len()).map(Var::Output)
        } else if vr >= VR_INPUTS {
            index(VR_INPUTS, self.model.inputs.len()).map(Var::Input)
        } else {
            index(0, self.model.parameters.len()).map(Var::Parameter)
        }
    }

    fn name(&self, var: Var) -> String {
        match var {
            Var::Parameter(i) => self.model.parameters[i].0.key.clone(),
            Var::Input(i) => self.model.inputs[i].name.clone(),
            Var::Output(i) => self.model.outputs[i].name.clone(),
        }
    }

    /// The `(key, value)` overrides of the preset: the parameters set (as `--set`), the
    /// tolerance, then the inputs `inputs` (each law's keys).
    fn overrides(&self, inputs: &[Option<f64>]) -> Vec<(String, String)> {
        let mut out: Vec<(String, String)> = self
            .set
            .iter()
            .map(|&i| {
                (
                    self.model.parameters[i].0.key.clone(),
                    format!("{:?}", self.values[i]),
                )
            })
            .collect();
        if let Some(tol) = self.tolerance {
            out.push(("run.rel_tol".to_owned(), format!("{tol:?}")));
        }
        for (input, value) in self.model.inputs.iter().zip(inputs) {
            if let Some(v) = value {
                out.extend(input.overrides(*v));
            }
        }
        out
    }

    /// The circuit of the values set so far, with the inputs `inputs`.
    fn circuit(&self, inputs: &[Option<f64>]) -> Result<Circuit, FmuError> {
        let label = format!(
            "circuit '{}' with the values set",
            model_name(&self.model.preset)
        );
        let mut preset = self.model.preset.clone();
        preset
            .apply(&self.overrides(inputs), &label)
            .and_then(|()| preset.validate(&label))
            .and_then(|()| Circuit::build(&preset, &label))
            .map_err(|e| FmuError::Params(e.to_string()))
    }

    /// The run at t = 0 of the values set so far, as stepping starts from it.
    fn start(&self) -> Result<CircuitSimulation, FmuError> {
        let mut sim = CircuitSimulation::new(self.circuit(&self.inputs)?)
            .map_err(|e| FmuError::Params(e.to_string()))?;
        sim.stop_trace();
        Ok(sim)
    }

    /// Forgets the outputs made from the values set so far (before stepping).
    fn changed(&mut self) {
        if self.sim.is_none() {
            self.outputs = OnceCell::new();
        }
    }

    fn outputs(&self) -> Result<&[f64], FmuError> {
        self.outputs
            .get_or_init(|| {
                let (si, t) = match &self.sim {
                    Some(sim) => (sim.outputs_at(self.t_s), self.t_s),
                    None => (self.start()?.outputs_at(0.0), 0.0),
                };
                let si = si.ok_or(FmuError::Solver {
                    t_s: t,
                    reason: "the state at the communication point is not held".to_owned(),
                })?;
                Ok(si
                    .iter()
                    .zip(&self.model.outputs)
                    .map(|(v, c)| c.quantity.from_si(*v))
                    .collect())
            })
            .as_ref()
            .map(Vec::as_slice)
            .map_err(Clone::clone)
    }

    fn step_inner(&mut self, t_s: f64, h_s: f64) -> Result<(), FmuError> {
        check_step(t_s, h_s, self.t_s)?;
        // The master's clock from here on: its communication points are k·Δt to the bit
        // (a sum of steps is not), and a time law's switch at one of them falls on the same
        // side of it as in the CLI's samples at k·Δt.
        self.t_s = t_s;
        if self.inputs != self.applied {
            let circuit = self.circuit(&self.inputs)?;
            let what = format!("an input set at t = {} s", self.t_s);
            let at = self.t_s;
            let Some(sim) = self.sim.as_mut() else {
                return Err(no_run());
            };
            sim.set_circuit_at(at, circuit, &what)
                .map_err(|e| solver(at, &e))?;
            self.applied.clone_from(&self.inputs);
        }
        let Some(sim) = self.sim.as_mut() else {
            return Err(no_run());
        };
        let target = self.t_s + h_s;
        // The steps are aimed at the run's end and, past it, at nothing, as in the drive's
        // FMU: where they fall depends neither on the communication points nor on the stop
        // time, and a run to t_end ends on a step there, as `hydrodrive run` does.
        let end = sim.circuit().preset.run_value("t_end_s");
        if target > end && sim.t_s() < end {
            sim.advance_past(end, end)
                .map_err(|e| solver(sim.t_s(), &e))?;
        }
        let horizon = if target <= end { end } else { f64::INFINITY };
        sim.advance_past(target, horizon)
            .map_err(|e| solver(sim.t_s(), &e))?;
        self.t_s = target;
        self.outputs = OnceCell::new();
        Ok(())
    }
}

impl Slave for CircuitInstance {
    /// The stop time is checked but not used: the steps are the same with or without one.
    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time_s: f64,
        stop_time_s: Option<f64>,
    ) -> Result<(), FmuError> {
        self.phase
            .require("fmi2SetupExperiment", &[Phase::Instantiated])?;
        let rel_tol = self
            .model
            .parameters
            .iter()
            .find(|(k, _)| k.key == "run.rel_tol")
            .map(|(k, _)| k.range);
        check_experiment(
            tolerance,
            start_time_s,
            stop_time_s,
            rel_tol,
            FmuError::CircuitStartTime,
        )?;
        self.tolerance = tolerance;
        self.changed();
        Ok(())
    }

    fn enter_initialization(&mut self) -> Result<(), FmuError> {
        self.phase.enter_initialization()
    }

    /// The run starts from the parameters and inputs set so far: an input set before now
    /// acts from t = 0, as the same keys given to `--set` do.
    fn exit_initialization(&mut self) -> Result<(), FmuError> {
        self.phase
            .require("fmi2ExitInitializationMode", &[Phase::Initialization])?;
        let sim = self.start()?;
        self.sim = Some(sim);
        self.applied.clone_from(&self.inputs);
        self.t_s = 0.0;
        self.outputs = OnceCell::new();
        self.phase = Phase::StepComplete;
        Ok(())
    }

    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), FmuError> {
        self.phase.require("fmi2DoStep", &[Phase::StepComplete])?;
        let result = self.step_inner(t_s, h_s);
        if result.is_err() {
            self.phase = Phase::Failed;
        }
        result
    }

    fn terminate(&mut self) -> Result<(), FmuError> {
        self.phase.terminate()
    }

    fn reset(&mut self) {
        *self = Self::new(Arc::clone(&self.model));
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), FmuError> {
        let var = self
            .var(vr)
            .ok_or(FmuError::UnknownReference { kind: "Real", vr })?;
        let refuse = |key: &NumericKey| FmuError::BadValue {
            name: self.name(var),
            value,
            unit: key.unit.suffix(),
            why: format!("allowed {}{}", key.range.describe(), key.unit.suffix()),
        };
        match var {
            Var::Parameter(i) => {
                self.phase
                    .require("fmi2SetReal on a parameter", Phase::BEFORE_STEPPING)
                    .map_err(|_| FmuError::Fixed {
                        name: self.name(var),
                    })?;
                let key = &self.model.parameters[i].0;
                if !key.range.contains(value) {
                    return Err(refuse(key));
                }
                self.values[i] = value;
                self.set.retain(|k| *k != i);
                self.set.push(i);
            }
            Var::Input(i) => {
                self.phase
                    .require("fmi2SetReal on an input", Phase::INPUTS_SETTABLE)?;
                let key = &self.model.inputs[i].key;
                if !key.range.contains(value) {
                    return Err(refuse(key));
                }
                self.inputs[i] = Some(value);
            }
            Var::Output(_) => {
                return Err(FmuError::SetOutput {
                    name: self.name(var),
                });
            }
        }
        self.changed();
        Ok(())
    }

    fn get_real(&self, vr: u32) -> Result<f64, FmuError> {
        match self
            .var(vr)
            .ok_or(FmuError::UnknownReference { kind: "Real", vr })?
        {
            Var::Parameter(i) => Ok(match self.tolerance {
                Some(tol) if self.model.parameters[i].0.key == "run.rel_tol" => tol,
                _ => self.values[i],
            }),
            Var::Input(i) => Ok(self.inputs[i].unwrap_or(self.model.inputs[i].start)),
            Var::Output(i) => self.outputs().map(|o| o[i]),
        }
    }

    fn get_integer(&self, vr: u32) -> Result<i32, FmuError> {
        Err(FmuError::UnknownReference {
            kind: "Integer",
            vr,
        })
    }

    fn set_integer(&mut self, vr: u32, _value: i32) -> Result<(), FmuError> {
        Err(FmuError::UnknownReference {
            kind: "Integer",
            vr,
        })
    }

    fn get_string(&self, vr: u32) -> Result<&str, FmuError> {
        Err(FmuError::UnknownReference { kind: "String", vr })
    }

    fn set_string(&mut self, vr: u32, _value: &str) -> Result<(), FmuError> {
        Err(FmuError::UnknownReference { kind: "String", vr })
    }

    fn fail(&mut self) {
        self.phase = Phase::Failed;
    }

    fn time_s(&self) -> f64 {
        self.t_s
    }

    fn warnings(&self) -> Vec<String> {
        Vec::new()
    }
}
