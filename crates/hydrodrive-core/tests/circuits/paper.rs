//! The paper's drive as a circuit of the library's elements: the pump, the safety valve and the
//! motor with the paper's coefficients on one node give what the drive's own model gives
//! (`Simulation` of the drive presets), within 1e-5 of each signal's range (measured: 3e-6).

use super::{circuit, col, rel};
use hydrodrive_core::circuit::SHIPPED_CIRCUITS;
use hydrodrive_core::circuit::sim::CircuitSimulation;
use hydrodrive_core::params::Params;
use hydrodrive_core::sim::Simulation;

/// `circuit-accumulator` without its accumulator, its ripple and load law set as `preset`'s.
fn paper_circuit(operating: bool) -> String {
    let (_, text) = SHIPPED_CIRCUITS
        .iter()
        .find(|(n, _)| *n == "circuit-accumulator")
        .expect("ships");
    let without = text
        .split("\n[[element]]\nid = \"acc\"")
        .next()
        .expect("text")
        .replace("t_end_s = 3.0", "t_end_s = 1.5");
    if operating {
        without
    } else {
        without
            .replace("ripple_depth = 0.4", "ripple_depth = 0.0")
            .replace("load_rise_s = 0.05", "load_rise_s = 0.0")
            .replace("load_ripple_nm = 36.5", "load_ripple_nm = 0.0")
    }
}

fn compare(name: &str, operating: bool) {
    let drive =
        Simulation::run(Params::shipped(name).expect("ships").expect("valid")).expect("runs");
    let c = circuit(&paper_circuit(operating)).expect("builds");
    let sim = CircuitSimulation::run(c).expect("runs");
    let theirs = drive.trace();
    assert_eq!(sim.trace().t_s.len(), theirs.t_s.len());
    for (ours, theirs, what) in [
        (col(&sim, "p_p1_mpa"), &theirs.p1_pa, "p1"),
        (col(&sim, "n_motor_rpm"), &theirs.omega2_rad_s, "ω2"),
        (col(&sim, "x_valve_mm"), &theirs.valve_x_m, "x"),
    ] {
        let range = theirs.iter().fold(f64::MIN, |a, b| a.max(*b))
            - theirs.iter().fold(f64::MAX, |a, b| a.min(*b));
        let worst = ours
            .iter()
            .zip(theirs)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-5 * range,
            "{name} {what}: {worst} of a range {range}"
        );
    }
    let (_, peak) = drive.peak_p1();
    assert!(
        rel(sim.peaks()[0].1, peak) < 1e-5,
        "{name}: peak {} against {peak}",
        sim.peaks()[0].1
    );
}

#[test]
fn the_paper_ideal_drive_as_a_circuit_is_the_drive() {
    compare("paper-160-ideal", false);
}

#[test]
fn the_paper_operating_drive_as_a_circuit_is_the_drive() {
    compare("paper-160-operating", true);
}
