//! A circuit preset: elements with ports on named nodes, the nodes' volumes, the working fluid
//! and the run, read from TOML, changed by key, checked, and written back.
//!
//! ```toml
//! [[element]]
//! id = "hose"
//! kind = "line"
//! a = "p1"          # port a on node p1
//! b = "p2"
//! length_m = 20.0
//!
//! [[node]]
//! name = "p1"
//! volume_l = 0.5
//! ```
//!
//! Keys: `run.<field>` and `fluid.<field>` as in the drive's presets (the fluid adds its
//! viscosity), `node.<name>.volume_l` and `node.<name>.p0_mpa`, and `<id>.<field>` for each
//! element's parameters (`hose.length_m`) and word choices (`valve.centre`).

use super::{DEFAULT_NODE_VOLUME_L, TANK};
use crate::model::element::{KINDS, Kind, kind};
use crate::params::table::{self, Range, Row};
use crate::params::units::{self, Unit};
use crate::params::{ParamsError, PresetSource};
use std::fmt::Write as _;

/// The fluid's viscosity, a key of a circuit's `[fluid]` (the drive's model has no friction).
pub static VISCOSITY: Row = Row::element(
    "viscosity_mm2_s",
    units::MM2_PER_S,
    46.0,
    Range::positive(1e5),
    "ν",
    "viscosity",
    "Kinematic viscosity of the oil (46 mm²/s: ISO VG 46 at 40 °C): it sets the lines' friction and where orifices turn laminar.",
);

/// A node's keys: `node.<name>.volume_l`, `node.<name>.p0_mpa`.
pub(crate) static NODE_ROWS: [Row; 2] = [
    Row::element(
        "volume_l",
        units::LITRE,
        DEFAULT_NODE_VOLUME_L,
        Range::closed(0.0, 1e6),
        "V",
        "volume",
        "Volume of the node's passages and fittings, compressed at its pressure.",
    ),
    Row::element(
        "p0_mpa",
        units::MPA,
        0.0,
        Range::closed(-0.09, 1000.0),
        "p0",
        "initial",
        "Pressure of the node at t = 0 (gauge).",
    ),
];

/// Words a circuit gives no element or node, so that every key has one reading.
pub(crate) const RESERVED: [&str; 7] = [
    "run",
    "fluid",
    "node",
    "tank",
    "name",
    "description",
    "lesson",
];

/// One node of the circuit as the preset gives it.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeSpec {
    /// Its name, as the ports name it (`p1`); never `tank`.
    pub name: String,
    /// Volume [l] and initial pressure [MPa].
    pub values: [f64; 2],
    /// Whether the preset declares it in `[[node]]` (not only names it in a port).
    pub declared: bool,
}

/// One element as the preset gives it.
#[derive(Clone, Debug, PartialEq)]
pub struct ElementSpec {
    /// Its `id`: the first part of its keys (`hose.length_m`) and of its columns' names.
    pub id: String,
    /// Its kind, as `kind = "line"` names it.
    pub kind: &'static Kind,
    /// The node on each of the kind's ports.
    pub ports: Vec<String>,
    /// One per row of the kind, in its engineering unit.
    pub numbers: Vec<f64>,
    /// One per word choice of the kind.
    pub words: Vec<String>,
    /// Where the schematic places it, `[column, row]`.
    pub at: Option<[i64; 2]>,
}

impl PartialEq for Kind {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
    }
}

/// A whole circuit preset in engineering units, before it is built.
#[derive(Clone, Debug, PartialEq)]
pub struct CircuitPreset {
    /// The preset's name (its `name` key): how its runs' summaries and recordings label them.
    pub name: String,
    /// One line on what the circuit models, as the preset listing shows it.
    pub description: String,
    /// A short lesson in markdown (what to look at, what to try, what happens and why); empty
    /// when the preset has none.
    pub lesson: String,
    /// One per row of the `run` section of the table.
    pub run: Vec<f64>,
    /// One per row of the `fluid` section of the table, then the viscosity.
    pub fluid: Vec<f64>,
    /// Its `[[node]]` tables, in the order given.
    pub nodes: Vec<NodeSpec>,
    /// Its `[[element]]` tables, in the order given: the circuit's element order.
    pub elements: Vec<ElementSpec>,
}

/// A preset source read as a circuit: here, so that `params` depends on nothing above it.
impl PresetSource {
    /// The circuit this preset describes, with the `(key, value)` overrides applied in order,
    /// checked.
    pub fn resolve_circuit(
        &self,
        overrides: &[(String, String)],
    ) -> Result<CircuitPreset, ParamsError> {
        let mut preset = CircuitPreset::parse(&self.label, &self.text)?;
        let label = if overrides.is_empty() {
            self.label.clone()
        } else {
            format!("{} with overrides", self.label)
        };
        preset.apply(overrides, &label)?;
        preset.validate(&label)?;
        Ok(preset)
    }
}

fn run_rows() -> Vec<&'static Row> {
    table::section_rows("run").collect()
}

fn fluid_rows() -> Vec<&'static Row> {
    table::section_rows("fluid").collect()
}

/// What one numeric key of a circuit is: its row's unit, range and words.
#[derive(Clone, Debug, PartialEq)]
pub struct NumericKey {
    /// The key (`hose.length_m`, `node.p1.volume_l`, `fluid.modulus_mpa`, `run.t_end_s`).
    pub key: String,
    /// The engineering unit its value is in.
    pub unit: Unit,
    /// The values it accepts.
    pub range: Range,
    /// Its symbol (`L`, `Q10`).
    pub symbol: &'static str,
    /// What it does physically, the row's help (a knob's hover text).
    pub help: &'static str,
    /// The span a knob or a sweep over it starts from, if its row has one.
    pub sweep: Option<(f64, f64)>,
    /// Only whole numbers are taken (a line's segments).
    pub whole: bool,
}

use NumericKey as Field;

fn number(value: &toml::Value) -> Option<f64> {
    match value {
        toml::Value::Float(x) => Some(*x),
        #[allow(clippy::cast_precision_loss)]
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn describe(value: &toml::Value) -> String {
    match value {
        toml::Value::String(s) => format!("the text \"{s}\""),
        toml::Value::Boolean(b) => format!("{b}"),
        toml::Value::Array(_) => "a list".to_owned(),
        toml::Value::Table(_) => "a table".to_owned(),
        other => other.to_string(),
    }
}

impl CircuitPreset {
    /// Reads a circuit preset's text; `label` names it in errors.
    pub fn parse(label: &str, text: &str) -> Result<Self, ParamsError> {
        let parse_error = |key: Option<String>, message: String| ParamsError::Parse {
            source_name: label.to_owned(),
            key,
            message,
        };
        let table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| parse_error(None, e.message().to_owned()))?;
        let mut me = Self {
            name: String::new(),
            description: String::new(),
            lesson: String::new(),
            run: run_rows().iter().map(|r| r.default).collect(),
            fluid: fluid_rows()
                .iter()
                .map(|r| r.default)
                .chain([VISCOSITY.default])
                .collect(),
            nodes: Vec::new(),
            elements: Vec::new(),
        };
        for (top, value) in &table {
            match (top.as_str(), value) {
                ("name" | "description" | "lesson", toml::Value::String(s)) => match top.as_str() {
                    "name" => me.name.clone_from(s),
                    "description" => me.description.clone_from(s),
                    _ => me.lesson.clone_from(s),
                },
                ("name" | "description" | "lesson", other) => {
                    return Err(parse_error(
                        Some(top.clone()),
                        format!("{top} must be a string, not {}", describe(other)),
                    ));
                }
                ("run" | "fluid", toml::Value::Table(section)) => {
                    for (field, v) in section {
                        me.set(&format!("{top}.{field}"), v, label)?;
                    }
                }
                ("node", toml::Value::Array(list)) => {
                    for item in list {
                        me.read_node(item, label)?;
                    }
                }
                ("element", toml::Value::Array(list)) => {
                    for item in list {
                        me.read_element(item, label)?;
                    }
                }
                _ => {
                    return Err(parse_error(
                        Some(top.clone()),
                        format!(
                            "unknown key '{top}'; a circuit has name, description, lesson, [run], [fluid], [[node]] and [[element]]"
                        ),
                    ));
                }
            }
        }
        Ok(me)
    }

    fn read_node(&mut self, item: &toml::Value, label: &str) -> Result<(), ParamsError> {
        let refuse = |message: String| ParamsError::Parse {
            source_name: label.to_owned(),
            key: Some("node".to_owned()),
            message,
        };
        let toml::Value::Table(t) = item else {
            return Err(refuse("each [[node]] must be a table".to_owned()));
        };
        let Some(toml::Value::String(name)) = t.get("name") else {
            return Err(refuse(
                "a [[node]] needs its name (name = \"p1\")".to_owned(),
            ));
        };
        check_name(name).map_err(|why| refuse(format!("node '{name}': {why}")))?;
        if name == TANK {
            return Err(refuse(
                "node 'tank' is the reservoir at 0 gauge pressure: it takes no [[node]]".to_owned(),
            ));
        }
        if self.nodes.iter().any(|n| &n.name == name) {
            return Err(refuse(format!("node '{name}' is declared twice")));
        }
        self.nodes.push(NodeSpec {
            name: name.clone(),
            values: [NODE_ROWS[0].default, NODE_ROWS[1].default],
            declared: true,
        });
        for (field, v) in t {
            if field != "name" {
                self.set(&format!("node.{name}.{field}"), v, label)?;
            }
        }
        Ok(())
    }

    fn read_element(&mut self, item: &toml::Value, label: &str) -> Result<(), ParamsError> {
        let toml::Value::Table(t) = item else {
            return Err(ParamsError::Parse {
                source_name: label.to_owned(),
                key: Some("element".to_owned()),
                message: "each [[element]] must be a table".to_owned(),
            });
        };
        let id = match t.get("id") {
            Some(toml::Value::String(id)) => id.clone(),
            _ => {
                return Err(ParamsError::Parse {
                    source_name: label.to_owned(),
                    key: Some("element".to_owned()),
                    message: format!(
                        "element {}: every [[element]] needs an id (id = \"hose\")",
                        self.elements.len() + 1
                    ),
                });
            }
        };
        let refuse = |message: String| element_error(label, &id, None, message);
        check_name(&id).map_err(&refuse)?;
        if id == TANK {
            return Err(refuse(
                "'tank' is the reservoir's node, not an element's id".to_owned(),
            ));
        }
        if self.elements.iter().any(|e| e.id == id) {
            return Err(refuse("two elements have this id".to_owned()));
        }
        let kind_name = match t.get("kind") {
            Some(toml::Value::String(k)) => k.as_str(),
            _ => {
                return Err(refuse(format!(
                    "it needs a kind (kind = \"line\"); the kinds are {}",
                    kind_names()
                )));
            }
        };
        let Some(kind) = kind(kind_name) else {
            return Err(refuse(format!(
                "unknown kind '{kind_name}'; the kinds are {}",
                kind_names()
            )));
        };
        let mut ports = Vec::new();
        for port in kind.ports {
            match t.get(*port) {
                Some(toml::Value::String(node)) => ports.push(node.clone()),
                Some(other) => {
                    return Err(refuse(format!(
                        "port '{port}' must name a node (\"p1\", or \"tank\"), not {}",
                        describe(other)
                    )));
                }
                None => {
                    return Err(refuse(format!(
                        "port '{port}' is not connected: a {} has the ports {} (give {port} = \"node\")",
                        kind.name,
                        kind.ports.join(", ")
                    )));
                }
            }
        }
        let at = match t.get("at") {
            None => None,
            Some(toml::Value::Array(a)) if a.len() == 2 => match (&a[0], &a[1]) {
                (toml::Value::Integer(c), toml::Value::Integer(r)) => Some([*c, *r]),
                _ => {
                    return Err(refuse(
                        "at must be [column, row], two whole numbers".to_owned(),
                    ));
                }
            },
            Some(_) => {
                return Err(refuse(
                    "at must be [column, row], two whole numbers".to_owned(),
                ));
            }
        };
        self.elements.push(ElementSpec {
            id: id.clone(),
            kind,
            ports,
            numbers: kind.rows.iter().map(|r| r.default).collect(),
            words: kind.choices.iter().map(|c| c.words[0].to_owned()).collect(),
            at,
        });
        for (field, v) in t {
            if ["id", "kind", "at"].contains(&field.as_str())
                || kind.ports.contains(&field.as_str())
            {
                continue;
            }
            self.set(&format!("{id}.{field}"), v, label)?;
        }
        Ok(())
    }

    /// Sets one key from a TOML value (a number, or a word for a choice).
    fn set(&mut self, key: &str, value: &toml::Value, label: &str) -> Result<(), ParamsError> {
        let parts: Vec<&str> = key.split('.').collect();
        let bad_type = |unit: &str| ParamsError::Parse {
            source_name: label.to_owned(),
            key: Some(key.to_owned()),
            message: format!("{key} must be a number{unit}, not {}", describe(value)),
        };
        match parts.as_slice() {
            ["run", field] => {
                let rows = run_rows();
                let i = rows
                    .iter()
                    .position(|r| r.field() == *field)
                    .ok_or_else(|| {
                        unknown_key(label, key, rows.iter().map(|r| r.field()).collect())
                    })?;
                self.run[i] = number(value).ok_or_else(|| bad_type(&unit_text(rows[i].unit)))?;
            }
            ["fluid", field] => {
                let rows = fluid_rows();
                let fields: Vec<&str> = rows
                    .iter()
                    .map(|r| r.field())
                    .chain([VISCOSITY.field()])
                    .collect();
                let i = fields
                    .iter()
                    .position(|f| f == field)
                    .ok_or_else(|| unknown_key(label, key, fields.clone()))?;
                let unit = rows.get(i).map_or(VISCOSITY.unit, |r| r.unit);
                self.fluid[i] = number(value).ok_or_else(|| bad_type(&unit_text(unit)))?;
            }
            ["node", name, field] => {
                let fields: Vec<&str> = NODE_ROWS.iter().map(|r| r.field()).collect();
                let i = fields
                    .iter()
                    .position(|f| f == field)
                    .ok_or_else(|| unknown_key(label, key, fields.clone()))?;
                let x = number(value).ok_or_else(|| bad_type(&unit_text(NODE_ROWS[i].unit)))?;
                let Some(node) = self.nodes.iter_mut().find(|n| n.name == *name) else {
                    return Err(ParamsError::Parse {
                        source_name: label.to_owned(),
                        key: Some(key.to_owned()),
                        message: format!("no node '{name}' is declared in [[node]]"),
                    });
                };
                node.values[i] = x;
            }
            [id, field] => {
                let Some(e) = self.elements.iter_mut().find(|e| e.id == *id) else {
                    return Err(ParamsError::Parse {
                        source_name: label.to_owned(),
                        key: Some(key.to_owned()),
                        message: format!(
                            "no element has the id '{id}' (and it is not run or fluid)"
                        ),
                    });
                };
                if let Some(i) = e.kind.rows.iter().position(|r| r.field() == *field) {
                    e.numbers[i] =
                        number(value).ok_or_else(|| bad_type(&unit_text(e.kind.rows[i].unit)))?;
                } else if let Some(i) = e.kind.choices.iter().position(|c| c.field == *field) {
                    let choice = &e.kind.choices[i];
                    match value {
                        toml::Value::String(w) if choice.words.contains(&w.as_str()) => {
                            e.words[i].clone_from(w);
                        }
                        _ => {
                            return Err(element_error(
                                label,
                                id,
                                Some(key),
                                format!(
                                    "{field} must be one of {} ({}), not {}",
                                    choice.words.join(", "),
                                    choice.help,
                                    describe(value)
                                ),
                            ));
                        }
                    }
                } else {
                    let fields: Vec<&str> = e
                        .kind
                        .rows
                        .iter()
                        .map(|r| r.field())
                        .chain(e.kind.choices.iter().map(|c| c.field))
                        .collect();
                    return Err(element_error(
                        label,
                        id,
                        Some(key),
                        format!(
                            "a {} has no parameter '{field}'; its keys are {} (and its ports {})",
                            e.kind.name,
                            fields.join(", "),
                            e.kind.ports.join(", ")
                        ),
                    ));
                }
            }
            _ => {
                return Err(ParamsError::Parse {
                    source_name: label.to_owned(),
                    key: Some(key.to_owned()),
                    message: "a circuit's keys are run.<key>, fluid.<key>, node.<name>.<key> and <element id>.<key>".to_owned(),
                });
            }
        }
        Ok(())
    }

    /// Applies `(key, value)` overrides in order; a value is read as TOML (a number or a word).
    pub fn apply(
        &mut self,
        overrides: &[(String, String)],
        label: &str,
    ) -> Result<(), ParamsError> {
        for (key, raw) in overrides {
            let value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
                .ok()
                .and_then(|mut t| t.remove("v"))
                .unwrap_or_else(|| toml::Value::String(raw.trim().to_owned()));
            match key.as_str() {
                "name" => self.name = raw.clone(),
                "description" => self.description = raw.clone(),
                "lesson" => self.lesson = raw.clone(),
                _ => self.set(key, &value, label)?,
            }
        }
        Ok(())
    }

    /// Every numeric value against its range, the kinds' own rules, and the circuit's shape:
    /// every port connected, no node named once and undeclared, a pressure source.
    pub fn validate(&self, label: &str) -> Result<(), ParamsError> {
        let fields = self.fields();
        for (field, value) in fields.iter().zip(self.values()) {
            if !field.range.contains(value) {
                return Err(ParamsError::OutOfRange {
                    source_name: label.to_owned(),
                    key: field.key.clone(),
                    value,
                    unit: field.unit.symbol,
                    rule: format!("allowed {}", field.range.describe()),
                });
            }
        }
        if self.elements.is_empty() {
            return Err(ParamsError::Parse {
                source_name: label.to_owned(),
                key: None,
                message: "the circuit has no elements".to_owned(),
            });
        }
        for e in &self.elements {
            for (port, node) in e.kind.ports.iter().zip(&e.ports) {
                if node == TANK {
                    continue;
                }
                check_name(node).map_err(|why| {
                    element_error(
                        label,
                        &e.id,
                        None,
                        format!("port '{port}': node '{node}': {why}"),
                    )
                })?;
                let named = self
                    .elements
                    .iter()
                    .flat_map(|o| o.ports.iter())
                    .filter(|n| *n == node)
                    .count();
                let declared = self.nodes.iter().any(|n| &n.name == node && n.declared);
                if named < 2 && !declared {
                    return Err(element_error(
                        label,
                        &e.id,
                        None,
                        format!(
                            "port '{port}' is on node '{node}', which no other port names and no [[node]] declares (a typo?)"
                        ),
                    ));
                }
            }
        }
        for n in self.nodes.iter().filter(|n| n.declared) {
            if !self.elements.iter().any(|e| e.ports.contains(&n.name)) {
                return Err(ParamsError::Parse {
                    source_name: label.to_owned(),
                    key: Some(format!("node.{}", n.name)),
                    message: format!(
                        "node '{}' is declared but no element's port is on it",
                        n.name
                    ),
                });
            }
        }
        let has_source = self.elements.iter().any(|e| e.kind.source)
            || self.nodes.iter().any(|n| n.values[1] > 0.0);
        if !has_source {
            return Err(ParamsError::Parse {
                source_name: label.to_owned(),
                key: None,
                message: "the circuit has no pressure source: add a pump, or give a node an initial pressure (p0_mpa)".to_owned(),
            });
        }
        Ok(())
    }

    /// The numeric keys in order: run, fluid, nodes, elements.
    fn fields(&self) -> Vec<Field> {
        let mut out: Vec<Field> = run_rows()
            .into_iter()
            .chain(fluid_rows())
            .map(|r| Field {
                key: r.key.to_owned(),
                unit: r.unit,
                range: r.range,
                symbol: r.symbol,
                help: r.help,
                sweep: r.sweep,
                whole: false,
            })
            .collect();
        out.push(Field {
            key: format!("fluid.{}", VISCOSITY.field()),
            unit: VISCOSITY.unit,
            range: VISCOSITY.range,
            symbol: VISCOSITY.symbol,
            help: VISCOSITY.help,
            sweep: VISCOSITY.sweep,
            whole: VISCOSITY.whole,
        });
        for n in &self.nodes {
            for r in &NODE_ROWS {
                out.push(Field {
                    key: format!("node.{}.{}", n.name, r.field()),
                    unit: r.unit,
                    range: r.range,
                    symbol: r.symbol,
                    help: r.help,
                    sweep: r.sweep,
                    whole: r.whole,
                });
            }
        }
        for e in &self.elements {
            for r in e.kind.rows {
                out.push(Field {
                    key: format!("{}.{}", e.id, r.field()),
                    unit: r.unit,
                    range: r.range,
                    symbol: r.symbol,
                    help: r.help,
                    sweep: r.sweep,
                    whole: r.whole,
                });
            }
        }
        out
    }

    fn values(&self) -> impl Iterator<Item = f64> + '_ {
        self.run
            .iter()
            .chain(&self.fluid)
            .copied()
            .chain(self.nodes.iter().flat_map(|n| n.values))
            .chain(self.elements.iter().flat_map(|e| e.numbers.iter().copied()))
    }

    /// Every numeric key of the circuit (`hose.length_m`), for sweeps and tables.
    pub fn numeric_keys(&self) -> Vec<String> {
        self.fields().into_iter().map(|f| f.key).collect()
    }

    /// Every numeric key with its row's unit, range and words, and its value, in the order of
    /// [`Self::numeric_keys`].
    pub fn numeric_fields(&self) -> Vec<(NumericKey, f64)> {
        self.fields().into_iter().zip(self.values()).collect()
    }

    /// The value of a numeric key, in its engineering unit.
    pub fn value(&self, key: &str) -> Option<f64> {
        self.fields()
            .iter()
            .zip(self.values())
            .find(|(f, _)| f.key == key)
            .map(|(_, v)| v)
    }

    /// Sets the numeric key `key` to `x` in its engineering unit, unchecked (as a preset's
    /// value is before [`Self::validate`]); an unknown key is refused as `apply` refuses it.
    pub fn set_number(&mut self, key: &str, x: f64, label: &str) -> Result<(), ParamsError> {
        self.set(key, &toml::Value::Float(x), label)
    }

    /// The run's setting `field` (`t_end_s`).
    pub fn run_value(&self, field: &str) -> f64 {
        run_rows()
            .iter()
            .position(|r| r.field() == field)
            .map_or(f64::NAN, |i| self.run[i])
    }

    /// The fluid's value `field` (`density_kg_m3`, `viscosity_mm2_s`) in its engineering unit.
    pub fn fluid_value(&self, field: &str) -> f64 {
        fluid_rows()
            .iter()
            .map(|r| r.field())
            .chain([VISCOSITY.field()])
            .position(|f| f == field)
            .map_or(f64::NAN, |i| self.fluid[i])
    }

    /// The whole circuit as TOML that [`CircuitPreset::parse`] reads back to the same circuit:
    /// every key, each number with its symbol and unit.
    pub fn to_toml(&self) -> String {
        let mut out = String::new();
        let text = |s: &str| toml::Value::from(s).to_string();
        let _ = writeln!(out, "name = {}", text(&self.name));
        let _ = writeln!(out, "description = {}", text(&self.description));
        if !self.lesson.is_empty() {
            let _ = writeln!(out, "lesson = {}", text(&self.lesson));
        }
        let line = |out: &mut String, field: &str, value: f64, symbol: &str, unit: Unit| {
            let assignment = format!("{field} = {}", toml::Value::from(value));
            let _ = writeln!(out, "{assignment:<36} # {symbol}{}", bracket(unit));
        };
        let _ = writeln!(out, "\n[run]");
        for (r, v) in run_rows().iter().zip(&self.run) {
            line(&mut out, r.field(), *v, r.symbol, r.unit);
        }
        let _ = writeln!(out, "\n[fluid]");
        for (r, v) in fluid_rows().iter().zip(&self.fluid) {
            line(&mut out, r.field(), *v, r.symbol, r.unit);
        }
        if let Some(v) = self.fluid.last() {
            line(
                &mut out,
                VISCOSITY.field(),
                *v,
                VISCOSITY.symbol,
                VISCOSITY.unit,
            );
        }
        for n in self.nodes.iter().filter(|n| n.declared) {
            let _ = writeln!(out, "\n[[node]]\nname = {}", text(&n.name));
            for (r, v) in NODE_ROWS.iter().zip(n.values) {
                line(&mut out, r.field(), v, r.symbol, r.unit);
            }
        }
        for e in &self.elements {
            let _ = writeln!(
                out,
                "\n[[element]]\nid = {}\nkind = {}",
                text(&e.id),
                text(e.kind.name)
            );
            for (port, node) in e.kind.ports.iter().zip(&e.ports) {
                let _ = writeln!(out, "{port} = {}", text(node));
            }
            if let Some([c, r]) = e.at {
                let _ = writeln!(out, "at = [{c}, {r}]");
            }
            for (c, w) in e.kind.choices.iter().zip(&e.words) {
                let _ = writeln!(out, "{} = {}", c.field, text(w));
            }
            for (r, v) in e.kind.rows.iter().zip(&e.numbers) {
                line(&mut out, r.field(), *v, r.symbol, r.unit);
            }
        }
        out
    }
}

fn bracket(unit: Unit) -> String {
    if unit.symbol.is_empty() {
        String::new()
    } else {
        format!(" [{}]", unit.symbol)
    }
}

fn unit_text(unit: Unit) -> String {
    bracket(unit)
}

fn kind_names() -> String {
    KINDS.iter().map(|k| k.name).collect::<Vec<_>>().join(", ")
}

/// An error about one element, naming its id (and the key, when it is about one).
pub(crate) fn element_error(
    label: &str,
    id: &str,
    key: Option<&str>,
    message: String,
) -> ParamsError {
    ParamsError::Element {
        source_name: label.to_owned(),
        id: id.to_owned(),
        key: key.map(str::to_owned),
        message,
    }
}

fn unknown_key(label: &str, key: &str, known: Vec<&str>) -> ParamsError {
    let section = key.rsplit_once('.').map_or(key, |(s, _)| s);
    ParamsError::Parse {
        source_name: label.to_owned(),
        key: Some(key.to_owned()),
        message: format!(
            "unknown key '{key}'; the keys of {section} are {}",
            known.join(", ")
        ),
    }
}

/// What a message refusing `key` says of the keys there are: those of the same element (or
/// section) among `keys` when its id is right (`the keys of lift are …`), else a few of them
/// (`its keys are e.g. …`).
pub fn keys_near(keys: &[String], key: &str) -> String {
    let section = key.rsplit_once('.').map_or(key, |(s, _)| s);
    let near: Vec<&str> = keys
        .iter()
        .filter(|k| k.rsplit_once('.').is_some_and(|(s, _)| s == section))
        .map(String::as_str)
        .collect();
    if near.is_empty() {
        let some: Vec<&str> = keys.iter().rev().take(4).map(String::as_str).collect();
        format!("its keys are e.g. {}", some.join(", "))
    } else {
        format!("the keys of {section} are {}", near.join(", "))
    }
}

/// An element id or node name: lower-case letters, digits and `_`, starting with a letter.
fn check_name(name: &str) -> Result<(), String> {
    let ok = name.chars().next().is_some_and(|c| c.is_ascii_lowercase())
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    if !ok {
        return Err(
            "a name is lower-case letters, digits and _, starting with a letter".to_owned(),
        );
    }
    if RESERVED.contains(&name) && name != TANK {
        return Err(format!("'{name}' is a reserved word of presets"));
    }
    Ok(())
}
