//! Sweeps: many runs of one preset with some keys varied over lists or ranges, in parallel on
//! all cores, each with its summary figures.
//!
//! A variation is `KEY=a,b,c` (a list) or `KEY=start:stop:count` (`count` evenly spaced values,
//! both ends included). Several variations make their cartesian product. The special key
//! `preset` varies whole presets (`preset=prg22-160,prg22-630`), so coupled values (a motor's
//! size and its load) move together.
//!
//! A circuit of elements is swept over its own numeric keys ([`CircuitPreset::numeric_keys`]:
//! `pipe.length_m`, `node.p1.volume_l`, `fluid.air_content_pct`), each point built before
//! anything runs, each run kept as its [`CircuitSummary`]. `preset` is refused there: circuits
//! differ in their nodes and elements, so the runs of two circuits share neither keys nor
//! figures to tabulate.

use crate::circuit::preset::keys_near;
use crate::circuit::sim::{CircuitError, CircuitSimulation, CircuitSummary};
use crate::circuit::{Circuit, CircuitPreset};
use crate::params::{Params, ParamsError, PresetSource};
use crate::sim::{SimError, Simulation};
use crate::summary::Summary;
use rayon::prelude::*;

/// One varied key and its values (as text, so presets and numbers are alike).
#[derive(Clone, Debug, PartialEq)]
pub struct Variation {
    /// The dotted key (`fluid.air_content_pct`), or `preset`.
    pub key: String,
    /// The values it takes, in the key's unit, or preset names.
    pub values: Vec<String>,
}

/// Why a sweep could not be planned.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A variation is neither `KEY=a,b,c` nor `KEY=start:stop:count` over a known key, or the sweep
    /// has too many runs.
    #[error("variation '{text}': {reason}")]
    BadVary {
        /// The variation as given (`(all)` for the whole sweep).
        text: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A planned point's preset or its overrides were refused.
    #[error(transparent)]
    Params(#[from] ParamsError),
}

/// The most runs one sweep may have.
pub const MAX_RUNS: usize = 100_000;

impl Variation {
    /// Reads `KEY=a,b,c` or `KEY=start:stop:count` over a key of the drive's (or `preset`).
    pub fn parse(text: &str) -> Result<Self, SweepError> {
        Self::parse_with(text, &|key| {
            if key != "preset" && Params::default().value(key).is_none() {
                return Err(format!(
                    "'{key}' is not a numeric preset key (or 'preset'); keys are e.g. fluid.air_content_pct, motor.displacement_cm3"
                ));
            }
            Ok(())
        })
    }

    /// Reads `KEY=a,b,c` or `KEY=start:stop:count` over a numeric key of `circuit`; `preset`
    /// is refused (see the module's documentation).
    pub fn parse_circuit(text: &str, circuit: &CircuitPreset) -> Result<Self, SweepError> {
        let keys = circuit.numeric_keys();
        Self::parse_with(text, &|key| {
            if key == "preset" {
                return Err(format!(
                    "{} is a circuit of elements: its sweep varies its own keys, not whole presets (circuits differ in their nodes and elements, so their runs share no figures)",
                    circuit.name
                ));
            }
            if keys.iter().any(|k| k == key) {
                return Ok(());
            }
            Err(format!(
                "'{key}' is not a numeric key of {}; {}",
                circuit.name,
                keys_near(&keys, key)
            ))
        })
    }

    /// Reads the text; `check` refuses a key the swept preset does not have, with the reason.
    fn parse_with(
        text: &str,
        check: &dyn Fn(&str) -> Result<(), String>,
    ) -> Result<Self, SweepError> {
        let bad = |reason: &str| SweepError::BadVary {
            text: text.to_owned(),
            reason: reason.to_owned(),
        };
        let (key, spec) = text
            .split_once('=')
            .ok_or_else(|| bad("expected KEY=a,b,c or KEY=start:stop:count"))?;
        let (key, spec) = (key.trim(), spec.trim());
        if key.is_empty() || spec.is_empty() {
            return Err(bad("expected KEY=a,b,c or KEY=start:stop:count"));
        }
        check(key).map_err(|reason| bad(&reason))?;
        let values = if let [a, b, n] = spec.split(':').collect::<Vec<_>>()[..] {
            let num = |s: &str| {
                s.trim()
                    .parse::<f64>()
                    .map_err(|_| bad(&format!("'{s}' is not a number")))
            };
            let (a, b) = (num(a)?, num(b)?);
            let n: usize = n
                .trim()
                .parse()
                .map_err(|_| bad(&format!("count '{n}' is not a whole number")))?;
            if !(1..=MAX_RUNS).contains(&n) {
                return Err(bad(&format!("count must be 1 … {MAX_RUNS}")));
            }
            (0..n)
                .map(|i| {
                    if n == 1 {
                        a
                    } else {
                        a + (b - a) * i as f64 / (n - 1) as f64
                    }
                })
                .map(|v| format!("{}", (v * 1e9).round() / 1e9))
                .collect()
        } else {
            let items: Vec<String> = spec.split(',').map(|s| s.trim().to_owned()).collect();
            if items.iter().any(String::is_empty) {
                return Err(bad("an empty item in the list"));
            }
            if key != "preset" {
                for s in &items {
                    s.parse::<f64>()
                        .map_err(|_| bad(&format!("'{s}' is not a number")))?;
                }
            }
            items
        };
        Ok(Self {
            key: key.to_owned(),
            values,
        })
    }
}

/// One point of a sweep: what was set, and how it went.
pub struct SweepRun {
    /// `key=value` pairs (keys without their section), joined by commas: the run's name.
    pub label: String,
    /// The `(key, value)` pairs the point sets, in the order of the variations.
    pub settings: Vec<(String, String)>,
    /// The point's resolved parameters.
    pub params: Params,
    /// The finished run, or why it failed.
    pub outcome: Result<Simulation, SimError>,
}

impl SweepRun {
    /// The run's key figures; `None` if it failed.
    pub fn summary(&self) -> Option<Summary> {
        self.outcome.as_ref().ok().map(Summary::of)
    }
}

/// The keys and values one point of a sweep sets.
pub type Settings = Vec<(String, String)>;

/// Every combination of the variations' values, in the order of the variations (the last one
/// varies fastest); more than [`MAX_RUNS`] is refused.
fn combinations(vary: &[Variation]) -> Result<Vec<Settings>, SweepError> {
    let total: usize = vary.iter().map(|v| v.values.len()).product();
    if total > MAX_RUNS {
        return Err(SweepError::BadVary {
            text: "(all)".into(),
            reason: format!("{total} runs is more than {MAX_RUNS}"),
        });
    }
    let mut combos: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for v in vary {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                v.values
                    .iter()
                    .map(move |val| [c.clone(), vec![(v.key.clone(), val.clone())]].concat())
            })
            .collect();
    }
    Ok(combos)
}

/// Every combination of the variations, as resolved parameters (checked before anything runs).
pub fn plan(
    base: &PresetSource,
    sets: &[(String, String)],
    vary: &[Variation],
) -> Result<Vec<(Settings, Params)>, SweepError> {
    combinations(vary)?
        .into_iter()
        .map(|settings| {
            let preset = settings.iter().find(|(k, _)| k == "preset");
            let source = match preset {
                Some((_, name)) => PresetSource::find(name)?,
                None => base.clone(),
            };
            let mut all_sets = sets.to_vec();
            all_sets.extend(settings.iter().filter(|(k, _)| k != "preset").cloned());
            let params = source.resolve(&all_sets)?;
            Ok((settings, params))
        })
        .collect()
}

/// A run's name from its settings: `air_content_pct=2,displacement_cm3=160`.
pub fn label(settings: &[(String, String)]) -> String {
    if settings.is_empty() {
        return "base".to_owned();
    }
    settings
        .iter()
        .map(|(k, v)| format!("{}={v}", k.rsplit('.').next().unwrap_or(k)))
        .collect::<Vec<_>>()
        .join(",")
}

/// Runs every planned point in parallel; `tick` is called once per finished run.
pub fn run(planned: Vec<(Settings, Params)>, tick: &(dyn Fn() + Sync)) -> Vec<SweepRun> {
    planned
        .into_par_iter()
        .map(|(settings, params)| {
            let outcome = Simulation::run(params.clone());
            tick();
            SweepRun {
                label: label(&settings),
                settings,
                params,
                outcome,
            }
        })
        .collect()
}

/// Every combination of the variations of a circuit's keys, each point's circuit resolved
/// from `base` with `sets` and then the point's settings, and built (so that a value refused
/// only when the elements are built, a line's fractional segments, stops the sweep before
/// anything runs).
pub fn plan_circuit(
    base: &PresetSource,
    sets: &[(String, String)],
    vary: &[Variation],
) -> Result<Vec<(Settings, Circuit)>, SweepError> {
    combinations(vary)?
        .into_iter()
        .map(|settings| {
            let mut all_sets = sets.to_vec();
            all_sets.extend(settings.iter().cloned());
            let preset = base.resolve_circuit(&all_sets)?;
            let circuit = Circuit::build(&preset, &base.label)?;
            Ok((settings, circuit))
        })
        .collect()
}

/// One point of a circuit's sweep: what was set, and how it went.
pub struct CircuitSweepRun {
    /// `key=value` pairs (with the element's id, which says what the field is of), joined by
    /// commas: the run's name.
    pub label: String,
    /// The `(key, value)` pairs the point sets, in the order of the variations.
    pub settings: Settings,
    /// The finished run's figures, or why it failed.
    pub outcome: Result<CircuitSummary, CircuitError>,
}

impl CircuitSweepRun {
    /// The run's key figures; `None` if it failed.
    pub fn summary(&self) -> Option<&CircuitSummary> {
        self.outcome.as_ref().ok()
    }
}

/// A circuit's run's name from its settings: `pipe.length_m=20,valve.switch_time_s=0.1`. The
/// element's id stays: a circuit's fields repeat across elements (`pump.displacement_cm3`,
/// `motor.displacement_cm3`).
pub fn circuit_label(settings: &[(String, String)]) -> String {
    if settings.is_empty() {
        return "base".to_owned();
    }
    settings
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// Runs every planned point of a circuit's sweep in parallel, keeping each run's summary only
/// (a trace per point would hold the whole sweep's samples); `tick` is called once per
/// finished run.
pub fn run_circuit(
    planned: Vec<(Settings, Circuit)>,
    tick: &(dyn Fn() + Sync),
) -> Vec<CircuitSweepRun> {
    planned
        .into_par_iter()
        .map(|(settings, circuit)| {
            // No wall clock here: the core runs on the web page too, where it has none.
            let outcome = CircuitSimulation::run(circuit).map(|sim| CircuitSummary::of(&sim));
            tick();
            CircuitSweepRun {
                label: circuit_label(&settings),
                settings,
                outcome,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_lists_parse() {
        let v = Variation::parse("fluid.air_content_pct=0:2:5").expect("range");
        assert_eq!(v.values, ["0", "0.5", "1", "1.5", "2"]);
        let v = Variation::parse("motor.displacement_cm3=160,630").expect("list");
        assert_eq!(v.values, ["160", "630"]);
        assert!(Variation::parse("fluid.air=1,2").is_err(), "unknown key");
        assert!(
            Variation::parse("fluid.air_content_pct=a,b").is_err(),
            "not numbers"
        );
        assert!(
            Variation::parse("fluid.air_content_pct=0:1:0").is_err(),
            "no points"
        );
    }

    #[test]
    fn plan_is_the_cartesian_product_and_checks_every_point() {
        let base = PresetSource::find("paper-160-ideal").expect("ships");
        let vary = [
            Variation::parse("preset=prg22-160,prg22-630").expect("ok"),
            Variation::parse("fluid.air_content_pct=0:10:3").expect("ok"),
        ];
        let planned = plan(&base, &[], &vary).expect("valid");
        assert_eq!(planned.len(), 6);
        assert!((planned[5].1.motor.displacement_cm3 - 630.0).abs() < 1e-9);
        assert!((planned[5].1.fluid.air_content_pct - 10.0).abs() < 1e-9);
        assert_eq!(label(&planned[5].0), "preset=prg22-630,air_content_pct=10");
        let too_much = [Variation::parse("fluid.air_content_pct=99:100:2").expect("parses")];
        assert!(
            plan(&base, &[], &too_much).is_err(),
            "100 % air is refused before anything runs"
        );
    }
}
