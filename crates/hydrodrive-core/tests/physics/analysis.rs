//! Seeing why: the linearised drive's natural frequency against the loss-free formula
//! and against the oscillation of the 630 cm³ start-up, and the steady spectrum's peaks against
//! the ripples that cause them.

use crate::common::preset;
use hydrodrive_core::analysis::{SteadySpectra, linearise, linearise_now};
use hydrodrive_core::model::load::ShaftMode;
use hydrodrive_core::model::relief_valve::SpoolMode;
use hydrodrive_core::model::{Drive, Mode, State};
use hydrodrive_core::sim::Simulation;

/// No leakage, no compression flows: at the equilibrium (p1 carrying the load, ω2 = Q10/D)
/// the line's fluid spring E/Vc against the inertia gives ωn² = (E/Vc)·D²·ηm/J, undamped.
#[test]
fn a_loss_free_drive_oscillates_at_the_analytic_frequency() {
    let p = preset(
        "paper-630-ideal",
        &[
            "circuit.leak_unit_lpm_per_mpa=0",
            "pump.c1_cm3=0",
            "motor.c2_cm3=0",
        ],
    );
    let drive = Drive::from_params(&p);
    let d = drive.motor.displacement_m3_per_rad;
    let p1 = p.load.torque_nm / (d * drive.motor.mech_efficiency);
    let omega = drive.pump.geometric_feed(1.0) / d;
    let mut y = State::zeros();
    (y[0], y[1]) = (p1, omega);
    let mode = Mode {
        spool: SpoolMode::Seated,
        pilot: SpoolMode::Seated,
        shaft: ShaftMode::Turning,
    };
    let l = linearise(&drive, mode, 1.0, &y);
    let e = drive.fluid.bulk_modulus_pa(p1);
    let expect_hz = (e / drive.node_volume_m3() * d * d * drive.motor.mech_efficiency
        / drive.motor.inertia_kg_m2)
        .sqrt()
        / std::f64::consts::TAU;
    let got = l.natural_frequency_hz.expect("an oscillating pair");
    assert!(
        (got / expect_hz - 1.0).abs() < 1e-9,
        "{got} Hz vs {expect_hz} Hz"
    );
    assert!(
        l.damping_ratio.expect("ζ").abs() < 1e-9,
        "loss-free: undamped"
    );
}

/// The 630 cm³ start-up rings after its valve shuts: the period between successive pressure
/// minima is the damped period 2π/Im λ of the drive linearised where it settles.
#[test]
fn the_630_start_up_rings_at_the_linearised_frequency() {
    let sim = Simulation::run(preset("paper-630-ideal", &[])).expect("runs");
    let l = linearise_now(&sim);
    let (wn, zeta) = (
        l.natural_frequency_hz.expect("a pair") * std::f64::consts::TAU,
        l.damping_ratio.expect("ζ"),
    );
    let damped_period = std::f64::consts::TAU / (wn * (1.0 - zeta * zeta).sqrt());
    let tr = sim.trace();
    let t_close = sim.stages().t_close_s.expect("the valve shuts");
    let minima: Vec<f64> = (1..tr.len() - 1)
        .filter(|&i| tr.t_s[i] > t_close)
        .filter(|&i| tr.p1_pa[i] < tr.p1_pa[i - 1] && tr.p1_pa[i] <= tr.p1_pa[i + 1])
        .map(|i| tr.t_s[i])
        .take(3)
        .collect();
    assert_eq!(minima.len(), 3, "it rings: {minima:?}");
    for w in minima.windows(2) {
        let period = w[1] - w[0];
        assert!(
            (period / damped_period - 1.0).abs() < 0.05,
            "trace period {period:.4} s vs linearised {damped_period:.4} s"
        );
    }
}

/// Where the ripple puts the peak: the feed ripple alone at Ωf/π (the rectified sines repeat
/// every π/Ωf), the load ripple alone at its own frequency; within one bin (2 Hz).
#[test]
fn the_steady_spectrum_peaks_where_the_ripple_puts_it() {
    let feed = Simulation::run(preset("paper-160-operating", &["load.ripple_nm=0"])).expect("runs");
    let s = SteadySpectra::of(&feed);
    let at = s.feed_ripple_hz.expect("the feed ripples");
    assert!((at - 125.0 / std::f64::consts::PI).abs() < 1e-12);
    let bin = s.p1_mpa.frequency_hz[1];
    for (name, spectrum) in [("p1", &s.p1_mpa), ("M2", &s.m2_nm)] {
        let peak = spectrum.peak_hz(bin).expect("a peak");
        assert!(
            (peak - at).abs() <= bin,
            "{name}: peak {peak} Hz, feed ripple {at} Hz"
        );
    }
    assert!(s.load_ripple_hz.is_none());

    let load = Simulation::run(preset(
        "paper-160-operating",
        &["feed_ripple.depth=0", "load.ripple_hz=6"],
    ))
    .expect("runs");
    let s = SteadySpectra::of(&load);
    let at = s.load_ripple_hz.expect("the load ripples");
    let peak = s.m2_nm.peak_hz(bin).expect("a peak");
    assert!(
        (peak - at).abs() <= bin,
        "M2: peak {peak} Hz, load ripple {at} Hz"
    );
}
