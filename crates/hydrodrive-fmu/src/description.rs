//! `modelDescription.xml`, generated from the variables (and so from the parameter table),
//! with a GUID that is a hash of everything else in it: a binary and a description that do not
//! belong together are refused at `fmi2Instantiate`.

use crate::variables::{self, Variable};
use hydrodrive_core::params::table::Range;
use hydrodrive_core::params::{DEFAULT_PRESET, Params};
use std::fmt::Write as _;

/// The model identifier: the shared library's name in `binaries/<platform>/`.
pub const MODEL_IDENTIFIER: &str = "hydrodrive";

pub(crate) fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A number as the XML schema's `xs:double` reads it back exactly.
pub(crate) fn number(x: f64) -> String {
    format!("{x:?}")
}

/// The range as FMI's `min` and `max`, which are inclusive: an open end is written as the
/// nearest double inside it, a value the FMU accepts, so a master that sweeps to the declared
/// bounds is not refused at them. Inside an open end at 0 that is the least normal double, not
/// the subnormal 5e-324 just above 0: C's `strtod` (glibc's) reports a subnormal result as an
/// underflow (ERANGE), which an importer's parser may take for a bad number. [`number`] writes
/// each bound so it reads back as the same double.
pub(crate) fn bounds(r: &Range) -> String {
    let normal = |x: f64| {
        if x != 0.0 && !x.is_normal() {
            f64::MIN_POSITIVE.copysign(x)
        } else {
            x
        }
    };
    let min = if r.min_open {
        normal(r.min.next_up())
    } else {
        r.min
    };
    let max = if r.max_open {
        normal(r.max.next_down())
    } else {
        r.max
    };
    format!(" min=\"{}\" max=\"{}\"", number(min), number(max))
}

pub(crate) fn unit_attr(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" unit=\"{}\"", escape(unit))
    }
}

/// The body of the description with `GUID` in place of the GUID.
fn body() -> String {
    let defaults = Params::default();
    let vars = variables::all();
    let mut units: Vec<&str> = Vec::new();
    let mut mv = String::new();
    let mut outputs = Vec::new();
    for (index, (vr, var)) in vars.iter().enumerate() {
        let name = escape(var.name());
        match var {
            Variable::Preset => {
                let _ = writeln!(
                    mv,
                    "    <ScalarVariable name=\"{name}\" valueReference=\"{vr}\" causality=\"parameter\" variability=\"fixed\" description=\"The shipped preset the parameters start from; the parameters set override it\">\n      <String start=\"{DEFAULT_PRESET}\"/>\n    </ScalarVariable>"
                );
            }
            Variable::Parameter(row) => {
                let unit = row.unit.symbol;
                if !unit.is_empty() && !units.contains(&unit) {
                    units.push(unit);
                }
                let description = format!(
                    "{} {} ({}: {})",
                    row.symbol,
                    row.name,
                    row.origin.word(),
                    row.source
                );
                let _ = writeln!(
                    mv,
                    "    <ScalarVariable name=\"{name}\" valueReference=\"{vr}\" causality=\"parameter\" variability=\"fixed\" description=\"{}\">\n      <Real start=\"{}\"{}{}/>\n    </ScalarVariable>",
                    escape(&description),
                    number(row.value(&defaults)),
                    unit_attr(unit),
                    bounds(&row.range)
                );
            }
            Variable::LoadTorque | Variable::PumpFeed => {
                let (unit, start, description) = if *var == Variable::LoadTorque {
                    (
                        "N·m",
                        defaults.load.torque_nm,
                        "Load torque Mc on the motor shaft; while not set, the preset's law of eq. (12)",
                    )
                } else {
                    (
                        "l/min",
                        defaults.pump.feed_lpm,
                        "Pump geometric feed Q10; while not set, the preset's feed with its ripple, eq. (11)",
                    )
                };
                if !units.contains(&unit) {
                    units.push(unit);
                }
                let _ = writeln!(
                    mv,
                    "    <ScalarVariable name=\"{name}\" valueReference=\"{vr}\" causality=\"input\" variability=\"continuous\" description=\"{description}\">\n      <Real start=\"{}\"{} min=\"0.0\"/>\n    </ScalarVariable>",
                    number(start),
                    unit_attr(unit)
                );
            }
            Variable::Output(signal) => {
                let unit = signal.unit();
                if !units.contains(&unit) {
                    units.push(unit);
                }
                let _ = writeln!(
                    mv,
                    "    <ScalarVariable name=\"{name}\" valueReference=\"{vr}\" causality=\"output\" variability=\"continuous\" description=\"{} {}\">\n      <Real{}/>\n    </ScalarVariable>",
                    signal.name(),
                    escape(signal.description()),
                    unit_attr(unit)
                );
                outputs.push(index + 1);
            }
            Variable::Stage => {
                let _ = writeln!(
                    mv,
                    "    <ScalarVariable name=\"{name}\" valueReference=\"{vr}\" causality=\"output\" variability=\"discrete\" description=\"Stage of the start-up (1 acceleration, 2 valve relieving, 3 run-up, 4 steady); 0 where it is not known\">\n      <Integer/>\n    </ScalarVariable>"
                );
                outputs.push(index + 1);
            }
        }
    }
    document(&Document {
        name: "hydrodrive",
        description: "A gear pump feeding a planetary hydraulic motor with a safety valve; the oil's stiffness depends on pressure and air content. Solved by hydrodrive's own stiff integrator with located events.",
        model_identifier: MODEL_IDENTIFIER,
        warnings: true,
        stop_s: defaults.run.t_end_s,
        tolerance: defaults.run.rel_tol,
        step_s: defaults.run.sample_interval_s,
        units: &units,
        variables: &mv,
        outputs: &outputs,
    })
}

/// What a model description holds: the drive's or a circuit's.
pub(crate) struct Document<'a> {
    /// `modelName`.
    pub name: &'a str,
    pub description: &'a str,
    pub model_identifier: &'a str,
    /// Whether it logs warnings (`logStatusWarning`) besides errors.
    pub warnings: bool,
    /// The default experiment: its stop time [s], tolerance and step [s].
    pub stop_s: f64,
    pub tolerance: f64,
    pub step_s: f64,
    /// The units the variables name, in the order first named.
    pub units: &'a [&'a str],
    /// The `ScalarVariable` elements, a line each.
    pub variables: &'a str,
    /// The outputs' indices (1-based) among the variables.
    pub outputs: &'a [usize],
}

/// The description's XML with `GUID` in place of the GUID: the header, the co-simulation
/// element, the unit definitions, the log categories, the default experiment, the variables
/// and the model structure (the outputs, each an initial unknown too).
pub(crate) fn document(d: &Document<'_>) -> String {
    let mut unit_defs = String::new();
    for u in d.units {
        let _ = writeln!(unit_defs, "    <Unit name=\"{}\"/>", escape(u));
    }
    let warnings = if d.warnings {
        "    <Category name=\"logStatusWarning\" description=\"Warnings: legal values with an outcome a user may not expect\"/>\n"
    } else {
        ""
    };
    let unknowns: String = d
        .outputs
        .iter()
        .map(|i| format!("      <Unknown index=\"{i}\"/>\n"))
        .collect();
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="{name}"
  guid="GUID"
  description="{description}"
  generationTool="hydrodrive-fmu {version}"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
{co_simulation}  <UnitDefinitions>
{unit_defs}  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Errors: a refused value, a wrong call order, a solver failure"/>
{warnings}  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="{stop}" tolerance="{tol}" stepSize="{step}"/>
  <ModelVariables>
{variables}  </ModelVariables>
  <ModelStructure>
    <Outputs>
{unknowns}    </Outputs>
    <InitialUnknowns>
{unknowns}    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#,
        name = escape(d.name),
        description = escape(d.description),
        version = env!("CARGO_PKG_VERSION"),
        co_simulation = co_simulation(d.model_identifier),
        stop = number(d.stop_s),
        tol = number(d.tolerance),
        step = number(d.step_s),
        variables = d.variables,
    )
}

/// FNV-1a, 64 bits, from `seed`.
fn fnv1a(bytes: &[u8], seed: u64) -> u64 {
    bytes.iter().fold(seed, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The GUID: a 128-bit hash of the description's body, written as a GUID.
pub fn guid() -> String {
    guid_of(body().as_bytes())
}

/// A 128-bit hash of `bytes`, written as a GUID.
pub(crate) fn guid_of(bytes: &[u8]) -> String {
    let h1 = fnv1a(bytes, 0xcbf2_9ce4_8422_2325);
    let h2 = fnv1a(bytes, h1 ^ 0x9e37_79b9_7f4a_7c15);
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        h1 >> 32,
        (h1 >> 16) & 0xffff,
        h1 & 0xffff,
        h2 >> 48,
        h2 & 0xffff_ffff_ffff
    )
}

/// The whole `modelDescription.xml`.
pub fn model_description_xml() -> String {
    body().replacen("guid=\"GUID\"", &format!("guid=\"{}\"", guid()), 1)
}

/// The `<CoSimulation>` element of a model description whose library is `model_identifier`:
/// what this FMU's instances can do, the same for the drive's and a circuit's.
pub(crate) fn co_simulation(model_identifier: &str) -> String {
    format!(
        r#"  <CoSimulation
    modelIdentifier="{model_identifier}"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false"/>
"#
    )
}
