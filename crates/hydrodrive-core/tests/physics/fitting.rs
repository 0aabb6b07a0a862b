//! Fitting recovers what made a recording: data made from a preset with changed air content,
//! valve damping and leakage, with seeded noise, fitted from the default preset.

use crate::common::preset;
use hydrodrive_core::fit::{DataError, FitOptions, Measured, fit, model_at};
use hydrodrive_core::params::Params;
use hydrodrive_core::signals::Signal;
use std::sync::atomic::AtomicBool;

#[path = "../common/noise.rs"]
mod noise;
use noise::Noise;

const TRUTH: [(&str, f64); 3] = [
    ("fluid.air_content_pct", 1.5),
    ("valve.damping_n_s_per_m", 3500.0),
    ("circuit.leak_unit_lpm_per_mpa", 0.03),
];

/// The drive of TRUTH sampled every 2 ms over 1.5 s, with 0.2 MPa of noise on p1 and 1 rpm on
/// n2; `columns` picks which.
fn recording(columns: &[Signal]) -> Measured {
    let sets: Vec<String> = TRUTH.iter().map(|(k, v)| format!("{k}={v}")).collect();
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    let truth = preset("paper-160-ideal", &sets);
    let t_s: Vec<f64> = (0..=750).map(|i| f64::from(i) * 2e-3).collect();
    let mut grid = Measured {
        t_s: t_s.clone(),
        columns: columns.iter().map(|s| (*s, Vec::new())).collect(),
    };
    let clean = model_at(&truth, &grid).expect("the truth solves");
    let mut noise = Noise(0x5eed_1234_abcd_0001);
    for ((s, col), values) in grid.columns.iter_mut().zip(clean) {
        let sigma = if *s == Signal::P1 { 0.2 } else { 1.0 };
        *col = values.iter().map(|v| v + sigma * noise.normal()).collect();
    }
    grid
}

fn recovers(data: &Measured) {
    let base = Params::default();
    let opts = FitOptions {
        free: TRUTH.iter().map(|(k, _)| (*k).to_owned()).collect(),
        sigma: Vec::new(),
        ..FitOptions::default()
    };
    let result = fit(&base, data, &opts, &|_| {}, &AtomicBool::new(false)).expect("fits");
    assert!(result.converged, "{}", result.termination);
    for (f, (key, truth)) in result.fitted.iter().zip(TRUTH) {
        assert_eq!(f.key, key);
        assert!(
            f.ci95[0] <= truth && truth <= f.ci95[1],
            "{key}: {truth} outside the 95 % interval {:?} (fitted {})",
            f.ci95,
            f.value
        );
        assert!(
            (f.value - truth).abs() <= 0.05 * truth,
            "{key}: fitted {} against {truth}",
            f.value
        );
    }
    for w in &result.weights {
        let given = if w.column == "p1_mpa" { 0.2 } else { 1.0 };
        assert!(
            (w.sigma / given - 1.0).abs() < 0.25,
            "{}: estimated noise {} against {given}",
            w.column,
            w.sigma
        );
    }
}

#[test]
fn a_fit_recovers_air_damping_and_leakage_from_pressure_and_speed() {
    recovers(&recording(&[Signal::P1, Signal::N2]));
}

#[test]
fn a_fit_recovers_them_from_the_pressure_alone() {
    recovers(&recording(&[Signal::P1]));
}

#[test]
fn bad_recordings_are_refused_with_one_clear_reason() {
    let bad = |text: &str| Measured::parse(text, "m.csv").expect_err("refused");
    assert!(matches!(
        bad("t_s,p1_mpa\n0,1\n0.1,2\n0.1,3\n"),
        DataError::TimeNotIncreasing { row: 4, .. }
    ));
    assert!(matches!(
        bad("t_s,p1_mpa\n0,1\n0.1,NaN\n"),
        DataError::NotANumber { row: 3, .. }
    ));
    assert!(matches!(
        bad("t_s,pressure\n0,1\n"),
        DataError::UnknownColumn { .. }
    ));
    assert!(matches!(
        bad("t_s\n0\n0.1\n"),
        DataError::NoUsableColumn { .. }
    ));
    assert!(matches!(
        bad("time,p1_mpa\n0,1\n"),
        DataError::NoTime { .. }
    ));
    let two = Measured::parse("t_s,p1_mpa\n0,0\n0.1,20\n", "m.csv").expect("legal");
    let opts = FitOptions {
        free: TRUTH.iter().map(|(k, _)| (*k).to_owned()).collect(),
        sigma: Vec::new(),
        ..FitOptions::default()
    };
    let e = fit(
        &Params::default(),
        &two,
        &opts,
        &|_| {},
        &AtomicBool::new(false),
    )
    .expect_err("two rows, three unknowns");
    assert!(e.to_string().contains("more rows than unknowns"), "{e}");
    let e = Measured::parse("t_s,p1_mpa\n0,1\n0.1,x\n", "m.csv").expect_err("refused");
    assert!(
        e.to_string().starts_with("m.csv: row 3, column p1_mpa"),
        "{e}"
    );
}
