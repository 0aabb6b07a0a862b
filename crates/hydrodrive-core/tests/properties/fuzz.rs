//! Fuzzing the two parsers a user types into: preset files and `--set KEY=VALUE`.
//!
//! Inputs come from proptest generators: arbitrary text, TOML-shaped text built from the schema's
//! own sections and keys, and shipped presets mutated line by line (a number replaced by an odd
//! one, a line dropped, doubled or cut short, a section renamed). For every input the parser
//! either gives valid parameters — every number finite, and a simulation can be made from them —
//! or one error on one line that names where the input came from (the file, or the `--set` text).
//! It never panics.
//!
//! In `cargo test` each generator runs a fixed number of cases. For a longer, time-bounded run:
//!
//! ```text
//! HYDRODRIVE_FUZZ_SECS=300 cargo test --release -p hydrodrive-core --test properties fuzz -- --nocapture
//! ```
//!
//! which keeps drawing new cases from each generator for that many seconds (split evenly) and
//! prints how many it tried.

use hydrodrive_core::params::{Params, ParamsError, PresetSource, parse_overrides};
use hydrodrive_core::sim::Simulation;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

const LABEL: &str = "fuzz.toml";

/// Cases per generator in a plain `cargo test`.
const CASES: u32 = 256;

/// The shipped presets' texts, to mutate.
fn shipped_texts() -> Vec<String> {
    ["paper-160-ideal", "paper-630-operating", "prg22-320"]
        .iter()
        .map(|n| PresetSource::find(n).expect("ships").text)
        .collect()
}

/// Numbers and not-quite-numbers a user or a broken file may hold.
fn odd_value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:?}")),
        any::<i64>().prop_map(|v| v.to_string()),
        (-1e3..1e3f64).prop_map(|v| format!("{v}")),
        Just("nan".to_owned()),
        Just("inf".to_owned()),
        Just("-inf".to_owned()),
        Just("-0.0".to_owned()),
        Just("1e309".to_owned()),
        Just("\"12\"".to_owned()),
        Just("true".to_owned()),
        Just("[]".to_owned()),
        Just("{}".to_owned()),
        Just("0x1F".to_owned()),
        Just("1_000".to_owned()),
        Just("\"reactive\"".to_owned()),
        Just("\"pilot\"".to_owned()),
        "[ -~]{0,12}".prop_map(|s| s),
    ]
}

/// Every `section.key` the schema knows, plus a few it does not.
fn any_key() -> impl Strategy<Value = String> {
    let mut keys: Vec<String> = Params::numeric_keys()
        .iter()
        .map(|k| (*k).to_owned())
        .collect();
    keys.extend(
        [
            "load.kind",
            "valve.kind",
            "name",
            "description",
            "run",
            "pump.",
            ".feed_lpm",
            "pump.feed_lpm.x",
            "pumps.feed_lpm",
            "pump.feed",
            "",
        ]
        .map(str::to_owned),
    );
    proptest::sample::select(keys)
}

/// TOML-shaped text from the schema's sections and keys, with odd values.
fn toml_shaped() -> impl Strategy<Value = String> {
    proptest::collection::vec((any_key(), odd_value(), any::<bool>()), 0..24).prop_map(|lines| {
        let mut out = String::new();
        let mut section = String::new();
        for (key, value, new_section) in lines {
            let (sec, k) = key.split_once('.').unwrap_or(("", key.as_str()));
            if new_section && sec != section {
                section = sec.to_owned();
                out.push_str(&format!("[{section}]\n"));
            }
            out.push_str(&format!("{k} = {value}\n"));
        }
        out
    })
}

/// One edit to one line of a valid preset.
#[derive(Clone, Debug)]
enum Edit {
    ReplaceValue(String),
    Drop,
    Double,
    Truncate(usize),
    RenameSection(String),
    InsertBytes(Vec<u8>),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => odd_value().prop_map(Edit::ReplaceValue),
        1 => Just(Edit::Drop),
        1 => Just(Edit::Double),
        1 => (0usize..40).prop_map(Edit::Truncate),
        1 => "[a-z_]{0,10}".prop_map(Edit::RenameSection),
        1 => proptest::collection::vec(any::<u8>(), 1..6).prop_map(Edit::InsertBytes),
    ]
}

fn mutated_preset() -> impl Strategy<Value = String> {
    let texts = shipped_texts();
    (
        0..texts.len(),
        proptest::collection::vec((any::<prop::sample::Index>(), edit()), 1..5),
    )
        .prop_map(move |(which, edits)| {
            let mut lines: Vec<String> = texts[which].lines().map(str::to_owned).collect();
            for (at, e) in edits {
                if lines.is_empty() {
                    break;
                }
                let i = at.index(lines.len());
                match e {
                    Edit::ReplaceValue(v) => {
                        if let Some((k, _)) = lines[i].split_once('=') {
                            lines[i] = format!("{k}= {v}");
                        }
                    }
                    Edit::Drop => {
                        lines.remove(i);
                    }
                    Edit::Double => lines.insert(i, lines[i].clone()),
                    Edit::Truncate(n) => {
                        let cut = lines[i]
                            .char_indices()
                            .nth(n)
                            .map_or(lines[i].len(), |c| c.0);
                        lines[i].truncate(cut);
                    }
                    Edit::RenameSection(s) => {
                        if lines[i].starts_with('[') {
                            lines[i] = format!("[{s}]");
                        }
                    }
                    Edit::InsertBytes(b) => {
                        let junk = String::from_utf8_lossy(&b).into_owned();
                        let cut = lines[i]
                            .char_indices()
                            .nth(3)
                            .map_or(lines[i].len(), |c| c.0);
                        lines[i].insert_str(cut, &junk);
                    }
                }
            }
            lines.join("\n")
        })
}

fn any_override() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => (any_key(), odd_value()).prop_map(|(k, v)| format!("{k}={v}")),
        1 => (any_key(), odd_value()).prop_map(|(k, v)| format!(" {k} = {v} ")),
        1 => any::<String>(),
        1 => "[ -~]{0,30}".prop_map(|s| s),
    ]
}

/// What every outcome must satisfy; `Ok(true)` if the input was accepted.
fn check(outcome: Result<Params, ParamsError>, origin: &str) -> Result<bool, TestCaseError> {
    let accepted = outcome.is_ok();
    match outcome {
        Ok(p) => {
            for key in Params::numeric_keys() {
                let v = p.value(key).expect("a schema key has a value");
                prop_assert!(v.is_finite(), "{key} = {v} was accepted");
            }
            prop_assert!(
                Simulation::new(p).is_ok(),
                "accepted parameters make a simulation"
            );
        }
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(!msg.contains('\n'), "one line: {msg:?}");
            prop_assert!(
                msg.starts_with(origin),
                "the message names its origin {origin:?}: {msg:?}"
            );
        }
    }
    Ok(accepted)
}

fn source(text: String) -> PresetSource {
    PresetSource {
        label: LABEL.to_owned(),
        text,
    }
}

/// Runs `test` on cases from `strategy`: [`CASES`] of them, or for `HYDRODRIVE_FUZZ_SECS / 4`
/// seconds when that is set. Both outcomes must occur (a generator whose inputs are all
/// refused, or all accepted, would leave half of `check` untested).
fn fuzz<S: Strategy>(
    name: &str,
    strategy: S,
    test: impl Fn(S::Value) -> Result<bool, TestCaseError>,
) where
    S::Value: std::fmt::Debug,
{
    let budget = std::env::var("HYDRODRIVE_FUZZ_SECS")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .map(|s| Duration::from_secs_f64(s / 4.0));
    let batch = if budget.is_some() { 1024 } else { CASES };
    let config = Config {
        cases: batch,
        failure_persistence: None,
        ..Config::default()
    };
    let start = Instant::now();
    let mut tried = 0u64;
    let (accepted, refused) = (AtomicU64::new(0), AtomicU64::new(0));
    let counted = |v: S::Value| {
        let counter = if test(v)? { &accepted } else { &refused };
        counter.fetch_add(1, Ordering::Relaxed);
        Ok(())
    };
    loop {
        // A runner runs its cases once; each batch gets a fresh one, with fresh random inputs.
        if let Err(e) = TestRunner::new(config.clone()).run(&strategy, counted) {
            panic!("{name}: {e}");
        }
        tried += u64::from(batch);
        match budget {
            Some(b) if start.elapsed() < b => continue,
            _ => break,
        }
    }
    let (accepted, refused) = (accepted.into_inner(), refused.into_inner());
    if budget.is_some() {
        println!(
            "{name}: {tried} cases in {:.1} s, no failure ({accepted} accepted, {refused} refused)",
            start.elapsed().as_secs_f64()
        );
    }
    assert!(
        accepted > 0 && refused > 0,
        "{name}: {accepted} accepted, {refused} refused: one outcome went untested"
    );
}

#[test]
fn arbitrary_text_as_a_preset() {
    // Now and then the empty file, which is a valid preset (every key has its default).
    let text = prop_oneof![1 => Just(String::new()), 15 => any::<String>()];
    fuzz("arbitrary text", text, |text| {
        check(source(text).resolve(&[]), LABEL)
    });
}

#[test]
fn toml_shaped_text_as_a_preset() {
    fuzz("TOML-shaped text", toml_shaped(), |text| {
        check(source(text).resolve(&[]), LABEL)
    });
}

#[test]
fn mutated_shipped_presets() {
    fuzz("mutated presets", mutated_preset(), |text| {
        check(source(text).resolve(&[]), LABEL)
    });
}

#[test]
fn set_overrides_on_a_valid_preset() {
    let base = PresetSource::find("paper-160-ideal").expect("ships");
    fuzz(
        "--set",
        proptest::collection::vec(any_override(), 1..4),
        |sets| {
            let outcome = parse_overrides(&sets).and_then(|pairs| base.resolve(&pairs));
            // A bad override is named by its own text; one that parses but leaves the preset
            // invalid is named by the preset it was applied to.
            let origin = match &outcome {
                Err(ParamsError::BadOverride { .. }) => "override '",
                _ => "preset 'paper-160-ideal' with overrides",
            };
            check(outcome, origin)
        },
    );
}
