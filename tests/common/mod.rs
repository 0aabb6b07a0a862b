//! Helpers shared by the integration tests.

use hydrodrive_core::params::{Params, PresetSource, parse_override};

/// A shipped preset with `key=value` overrides, resolved and validated.
pub fn preset(name: &str, sets: &[&str]) -> Params {
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|s| parse_override(s).expect("KEY=VALUE"))
        .collect();
    PresetSource::find(name)
        .expect("ships")
        .resolve(&sets)
        .expect("valid")
}
