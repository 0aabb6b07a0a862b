//! Helpers shared by the integration tests.

use hydrodrive_core::params::{Params, PresetSource};

/// A shipped preset with `key=value` overrides, resolved and validated.
pub fn preset(name: &str, sets: &[&str]) -> Params {
    let sets: Vec<String> = sets.iter().map(|s| (*s).to_owned()).collect();
    PresetSource::find(name)
        .expect("ships")
        .resolve(&sets)
        .expect("valid")
}
