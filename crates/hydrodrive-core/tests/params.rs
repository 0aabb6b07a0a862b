//! The parameter table walked row by row: every row parses from a preset and from `--set`,
//! round-trips through `presets show` (`Params::to_toml`), is refused out of range with its key
//! and unit, has a control or says it has none, and has its default inside its range.

use hydrodrive_core::params::table::{Control, Group, ROWS, Row, sweep_rows};
use hydrodrive_core::params::{DEFAULT_PRESET, Params, ParamsError, PresetSource, parse_overrides};

fn resolve(text: &str, sets: &[String]) -> Result<Params, ParamsError> {
    PresetSource {
        label: "table-test.toml".to_owned(),
        text: text.to_owned(),
    }
    .resolve(&parse_overrides(sets)?)
}

/// A legal value other than the default: ±10 % of it, or the middle of the range for a
/// default of zero.
fn other_value(row: &Row) -> f64 {
    let d = row.default;
    let candidates = if d.abs() < f64::MIN_POSITIVE {
        vec![0.5 * (row.range.min.max(-1.0) + row.range.max.min(1.0))]
    } else {
        vec![d * 1.1, d * 0.9]
    };
    candidates
        .into_iter()
        .find(|&v| v.to_bits() != d.to_bits() && row.range.contains(v))
        .unwrap_or_else(|| panic!("{}: no other legal value near {d}", row.key))
}

#[test]
fn every_default_lies_inside_its_range_and_is_the_default_preset() {
    let defaults = Params::default();
    let shipped = Params::shipped(DEFAULT_PRESET)
        .expect("ships")
        .expect("valid");
    for row in ROWS {
        assert!(
            row.range.contains(row.default),
            "{}: default {} outside {}",
            row.key,
            row.default,
            row.range.describe()
        );
        assert_eq!(
            row.value(&defaults).to_bits(),
            row.default.to_bits(),
            "{}",
            row.key
        );
        assert_eq!(
            row.value(&shipped).to_bits(),
            row.default.to_bits(),
            "{}: the default preset file says otherwise",
            row.key
        );
    }
}

#[test]
fn every_row_parses_from_a_file_and_from_set_and_round_trips() {
    for row in ROWS {
        let v = other_value(row);
        let text = format!("[{}]\n{} = {v:?}\n", row.section(), row.field());
        let from_file = resolve(&text, &[]).unwrap_or_else(|e| panic!("{}: {e}", row.key));
        assert_eq!(row.value(&from_file).to_bits(), v.to_bits(), "{}", row.key);
        let from_set = resolve("", &[format!("{}={v:?}", row.key)])
            .unwrap_or_else(|e| panic!("{}: {e}", row.key));
        assert_eq!(from_set, from_file, "{}: --set and the file agree", row.key);
        let shown = from_file.to_toml();
        let back = resolve(&shown, &[]).unwrap_or_else(|e| panic!("{}: {e}\n{shown}", row.key));
        assert_eq!(back, from_file, "{}: presets show round-trips", row.key);
        assert!(
            shown.contains(&format!("{} = ", row.field())) && shown.contains(row.symbol),
            "{}: presets show lists it with its symbol",
            row.key
        );
    }
}

#[test]
fn every_row_refuses_bad_values_naming_key_and_unit() {
    for row in ROWS {
        let e = resolve("", &[format!("{}=abc", row.key)]).expect_err("not a number");
        assert_eq!(e.key(), Some(row.key), "{e}");
        let outside = if row.range.max_open {
            row.range.max
        } else {
            row.range.max * 2.0 + 1.0
        };
        let e = resolve("", &[format!("{}={outside:?}", row.key)]).expect_err("out of range");
        let msg = e.to_string();
        assert_eq!(e.key(), Some(row.key), "{msg}");
        assert!(
            msg.contains(row.key) && msg.contains(row.unit.symbol) && msg.contains("allowed"),
            "{msg}"
        );
    }
}

#[test]
fn every_row_has_a_control_or_says_it_has_none() {
    for row in ROWS {
        match row.control {
            Control::Slider(k) => {
                assert!(k.min < k.max, "{}", row.key);
                assert!(
                    row.range.contains(k.min) && row.range.contains(k.max),
                    "{}: the knob's range lies inside the physical range",
                    row.key
                );
                assert!(
                    (k.min..=k.max).contains(&row.default),
                    "{}: the knob reaches the default",
                    row.key
                );
                assert!(
                    !matches!(row.group, Group::Run | Group::Circuit),
                    "{}: a knob needs a knob group",
                    row.key
                );
                assert!(!row.help.is_empty(), "{}: a knob has a hover text", row.key);
            }
            Control::Custom => assert_eq!(row.key, "motor.displacement_cm3", "hand-made controls"),
            Control::PresetOnly => {}
        }
        assert!(
            !row.symbol.is_empty() && !row.name.is_empty() && !row.source.is_empty(),
            "{}: symbol, name and source",
            row.key
        );
    }
}

#[test]
fn every_unit_is_the_one_its_key_names() {
    let suffixes = [
        ("_lpm_per_mpa", "l/min per MPa"),
        ("_n_per_mm", "N/mm"),
        ("_n_s_per_m", "N·s/m"),
        ("_kg_m2", "kg·m²"),
        ("_kg_m3", "kg/m³"),
        ("_rad_s", "rad/s"),
        ("_lpm", "l/min"),
        ("_cm3", "cm³"),
        ("_mpa", "MPa"),
        ("_pct", "%"),
        ("_mm", "mm"),
        ("_kg", "kg"),
        ("_nm", "N·m"),
        ("_hz", "Hz"),
        ("_s", "s"),
    ];
    for row in ROWS {
        let expected = suffixes
            .iter()
            .find(|(s, _)| row.key.ends_with(s))
            .map_or("", |(_, u)| *u);
        assert_eq!(row.unit.symbol, expected, "{}", row.key);
    }
}

#[test]
fn every_row_reads_and_writes_its_own_field() {
    let mut p = Params::default();
    for (i, row) in ROWS.iter().enumerate() {
        row.set(&mut p, 1000.0 + i as f64);
    }
    for (i, row) in ROWS.iter().enumerate() {
        assert_eq!(
            row.value(&p).to_bits(),
            (1000.0 + i as f64).to_bits(),
            "{}",
            row.key
        );
    }
    let mut keys: Vec<_> = ROWS.iter().map(|r| r.key).collect();
    keys.sort_unstable();
    keys.dedup();
    assert_eq!(keys.len(), ROWS.len(), "every key once");
}

#[test]
fn the_sweep_ranges_lie_inside_the_physical_ranges() {
    let keys: Vec<_> = sweep_rows().map(|r| r.key).collect();
    assert_eq!(keys.len(), 7, "{keys:?}");
    for row in sweep_rows() {
        let (lo, hi) = row.sweep.expect("a sweep row");
        assert!(
            lo < hi && row.range.contains(lo) && row.range.contains(hi),
            "{}",
            row.key
        );
    }
}
