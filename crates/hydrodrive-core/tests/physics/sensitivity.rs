//! The sensitivity table against derivatives this test takes itself, at another step, and
//! against the one sensitivity the physics gives exactly: ωn ∝ J^(−1/2).

use crate::common::preset;
use hydrodrive_core::params::{Params, row};
use hydrodrive_core::sensitivity::{Figure, SENSITIVITY_REL_TOL, compute_rows};
use hydrodrive_core::sim::Simulation;
use hydrodrive_core::summary::Summary;
use std::sync::atomic::AtomicBool;

/// (θ/F)·∂F/∂θ by a central difference at a relative step `step`, independently of the module.
fn finite_difference(base: &Params, key: &str, figure: Figure, step: f64) -> f64 {
    let mut tight = base.clone();
    tight.run.rel_tol = SENSITIVITY_REL_TOL;
    let r = row(key).expect("a row");
    let x = r.value(&tight);
    let run = |v: f64| {
        let mut p = tight.clone();
        r.set(&mut p, v);
        let s = Summary::of(&Simulation::run(p).expect("runs"));
        figure.of(&s).expect("the figure")
    };
    let f = run(x);
    let h = step * x;
    x / f * (run(x + h) - run(x - h)) / (2.0 * h)
}

#[test]
fn the_table_agrees_with_an_independent_difference_at_another_step() {
    let base = preset("paper-160-ideal", &[]);
    let keys = [
        "fluid.air_content_pct",
        "load.torque_nm",
        "valve.damping_n_s_per_m",
    ];
    let rows: Vec<_> = keys.iter().map(|k| row(k).expect("a row")).collect();
    let table = compute_rows(&base, &rows, &|_, _| {}, &AtomicBool::new(false)).expect("solves");
    assert_eq!(table.solves, 1 + 2 * keys.len());
    for (figure, key) in [
        (Figure::PeakP1, "fluid.air_content_pct"),
        (Figure::PeakP1, "valve.damping_n_s_per_m"),
        (Figure::SteadyP1, "load.torque_nm"),
        (Figure::NaturalFrequency, "fluid.air_content_pct"),
    ] {
        let s = table
            .of(figure)
            .and_then(|f| f.entries.iter().find(|e| e.key == key))
            .and_then(|e| e.value)
            .expect("an entry");
        let fd = finite_difference(&base, key, figure, 3e-3);
        assert!(
            (s - fd).abs() <= 0.01 * fd.abs(),
            "{} to {key}: table {s}, difference at 3e-3: {fd}",
            figure.key()
        );
    }
    // The steady pressure carries the load: p1 ≈ 2π·Mc/(V2·ηm), so S is close to 1.
    let s = table.of(Figure::SteadyP1).expect("asked").entries[0].clone();
    assert_eq!(
        s.key, "load.torque_nm",
        "the load ranks first for steady p1"
    );
    assert!((s.value.expect("a value") - 1.0).abs() < 0.05, "{s:?}");
}

#[test]
fn the_natural_frequency_goes_as_the_inverse_root_of_the_inertia() {
    let base = preset("paper-630-ideal", &[]);
    let rows = [row("motor.inertia_kg_m2").expect("a row")];
    let table = compute_rows(&base, &rows, &|_, _| {}, &AtomicBool::new(false)).expect("solves");
    let s = table.of(Figure::NaturalFrequency).expect("asked").entries[0]
        .value
        .expect("the 630 cm³ drive oscillates");
    assert!(
        (s + 0.5).abs() <= 0.02 * 0.5,
        "S(f_n, J) = {s}, expected −1/2"
    );
}

#[test]
fn a_zero_parameter_gets_its_derivative_per_unit_and_a_missing_figure_says_so() {
    let base = preset("paper-160-ideal", &[]);
    let rows = [row("load.ripple_nm").expect("a row")];
    let table = compute_rows(&base, &rows, &|_, _| {}, &AtomicBool::new(false)).expect("solves");
    let e = &table.of(Figure::PeakP1).expect("asked").entries[0];
    assert!(e.per_unit && e.one_sided, "{e:?}");
    assert!(
        table.of(Figure::SteadyP1Amplitude).is_none(),
        "no ripple, no amplitude figure"
    );
    // A drive whose valve never shuts has no t_close: nothing is ranked for it.
    let open = preset("paper-160-ideal", &["load.torque_nm=3000"]);
    let table = compute_rows(&open, &rows, &|_, _| {}, &AtomicBool::new(false)).expect("solves");
    let t_close = table.of(Figure::TClose).expect("asked");
    assert!(t_close.value.is_none() && t_close.entries.iter().all(|e| e.value.is_none()));
}
