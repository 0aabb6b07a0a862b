//! A circuit's values changed in the middle of a run (`CircuitSimulation::set_circuit`, the
//! CLI's `--change`): the run goes on from where it was, reaches what the changed circuit
//! reaches, brings states within the new parameters, and refuses a change of the states.

use super::{at, col, mean, rel, shipped_circuit};
use hydrodrive_core::circuit::sim::{CircuitError, CircuitSimulation};

/// The meter-in throttle half shut at 1 s: before, the run is the unchanged one's; after, the
/// piston settles at the speed of a run with the throttle half shut from the start, half the
/// speed of the open one.
#[test]
fn a_throttle_turned_mid_run_reaches_the_speed_of_that_throttle() {
    let whole = CircuitSimulation::run(shipped_circuit("circuit-meter-in", &[])).expect("runs");
    let half = CircuitSimulation::run(shipped_circuit(
        "circuit-meter-in",
        &[("meter.opening_pct", "50")],
    ))
    .expect("runs");
    let mut turned =
        CircuitSimulation::new(shipped_circuit("circuit-meter-in", &[])).expect("starts");
    turned.step_to(1.0).expect("runs");
    turned
        .set_circuit(
            shipped_circuit("circuit-meter-in", &[("meter.opening_pct", "50")]),
            "meter.opening_pct",
        )
        .expect("same circuit");
    turned.run_to_end().expect("runs");
    assert_eq!(turned.trace().t_s.len(), whole.trace().t_s.len());

    let before = at(&whole, 0.9);
    assert_eq!(
        col(&turned, "v_ram_m_s")[..before],
        col(&whole, "v_ram_m_s")[..before]
    );
    let (v_half, v_turned, v_whole) = (
        mean(&half, "v_ram_m_s", 2.0, 2.8),
        mean(&turned, "v_ram_m_s", 2.0, 2.8),
        mean(&whole, "v_ram_m_s", 0.5, 0.9),
    );
    assert!(rel(v_turned, v_half) < 0.01, "{v_turned} against {v_half}");
    // The relief valve holds p1 and the load holds the cap side: the same drop over half the
    // area passes half the flow.
    assert!(
        rel(v_half / v_whole, 0.5) < 0.02,
        "{v_half} against {v_whole}"
    );
    assert!(turned.stats().steps > 0);
}

/// The lift's stroke cut to 100 mm while the piston is past it: the piston is put at its new
/// top and held there, and stays within the stroke to the end.
#[test]
fn a_shorter_stroke_mid_run_puts_the_piston_at_its_new_stop() {
    let mut sim = CircuitSimulation::new(shipped_circuit("circuit-cylinder", &[])).expect("starts");
    let mut t = 0.5;
    loop {
        sim.step_to(t).expect("runs");
        if col(&sim, "x_lift_mm").last().copied().unwrap_or(0.0) > 0.12 || t > 5.0 {
            break;
        }
        t += 0.1;
    }
    let (_, y) = sim.now();
    let lift = sim.circuit().element("lift").expect("an element");
    let offset = sim.circuit().elements[lift].offset;
    assert!(y[offset] > 0.12, "the piston at {} m", y[offset]);
    sim.set_circuit(
        shipped_circuit("circuit-cylinder", &[("lift.stroke_mm", "100")]),
        "lift.stroke_mm",
    )
    .expect("same circuit");
    let (mode, y) = sim.now();
    assert!((y[offset] - 0.1).abs() < 1e-12, "{}", y[offset]);
    assert_eq!(
        sim.circuit().elements[lift].model.mode_name(mode.0[lift]),
        "at the top stop"
    );
    sim.run_to_end().expect("runs");
    let x = col(&sim, "x_lift_mm");
    assert!(
        x[at(&sim, t) + 1..].iter().all(|x| *x <= 0.1 + 1e-9),
        "past the stop"
    );
}

/// A line's segments are states: changing them mid-run is refused, naming the change.
#[test]
fn a_change_of_the_states_is_refused() {
    let mut sim =
        CircuitSimulation::new(shipped_circuit("circuit-water-hammer", &[])).expect("starts");
    sim.step_to(0.1).expect("runs");
    let e = sim
        .set_circuit(
            shipped_circuit("circuit-water-hammer", &[("pipe.segments", "8")]),
            "pipe.segments",
        )
        .expect_err("other states");
    assert!(matches!(e, CircuitError::Structure(_)));
    assert!(
        e.to_string().starts_with("pipe.segments: it changes"),
        "{e}"
    );
    let e = sim
        .set_circuit(
            shipped_circuit("circuit-water-hammer", &[("run.rel_tol", "1e-6")]),
            "run.rel_tol",
        )
        .expect_err("other run settings");
    assert!(matches!(e, CircuitError::Structure(_)));
    sim.run_to_end().expect("the run goes on unchanged");
}

/// A run that steps past an instant (aimed at its end, as a co-simulation's are) and is
/// changed there afterwards (`set_circuit_at`) goes on from the state a run stepped to that
/// instant has, bit for bit: the same as `step_to` then `set_circuit`, for instants at
/// communication points a few samples apart and for one that many steps have passed.
#[test]
fn a_change_at_an_instant_passed_is_made_as_if_stepped_to_it() {
    let name = "circuit-water-hammer";
    let change = [("valve.position_from", "0.5"), ("valve.position_to", "0.5")];
    for (at, h) in [(0.5, 2e-4), (0.25, 5e-3), (1.2, 1e-3)] {
        let mut cli = CircuitSimulation::new(shipped_circuit(name, &[])).expect("starts");
        cli.step_to(at).expect("runs");
        cli.set_circuit(shipped_circuit(name, &change), "the valve")
            .expect("same circuit");
        let mut cosim = CircuitSimulation::new(shipped_circuit(name, &[])).expect("starts");
        cosim.stop_trace();
        let end = cosim.circuit().preset.run_value("t_end_s");
        let mut t = 0.0;
        while t < at - 1e-12 {
            t += h;
            cosim.advance_past(t, end).expect("runs");
        }
        assert!(
            cosim.t_s() >= at,
            "the steps passed {at} s: {}",
            cosim.t_s()
        );
        cosim
            .set_circuit_at(at, shipped_circuit(name, &change), "the valve")
            .expect("held");
        assert_eq!(cosim.now(), cli.now(), "{at} s");
        assert_eq!(cosim.t_s().to_bits(), cli.t_s().to_bits());
        // A change of the states, or at an instant not reached, is refused.
        assert!(matches!(
            cosim.set_circuit_at(at + 1.0, shipped_circuit(name, &change), "not yet"),
            Err(CircuitError::NotHeld { .. })
        ));
    }
    let mut kept = CircuitSimulation::new(shipped_circuit(name, &[])).expect("starts");
    kept.advance_past(0.5, 1.5).expect("runs");
    assert!(
        matches!(
            kept.set_circuit_at(0.4, shipped_circuit(name, &change), "kept"),
            Err(CircuitError::NotHeld { .. })
        ),
        "a run that keeps its trace cannot go back"
    );
}

/// A run made a few of the solver's steps at a time (`run_steps`, as the web page's tables
/// make it between frames) is the whole run, bit for bit: its trace, peaks, mode changes,
/// energy and steps.
#[test]
fn a_run_made_in_steps_is_the_whole_run() {
    for name in ["circuit-cylinder", "circuit-water-hammer"] {
        let whole = CircuitSimulation::run(shipped_circuit(name, &[])).expect("runs");
        let mut stepped = CircuitSimulation::new(shipped_circuit(name, &[])).expect("starts");
        let mut calls = 1;
        while !stepped.run_steps(7).expect("runs") {
            calls += 1;
        }
        assert!(stepped.run_steps(7).expect("at its end"), "{name}");
        assert_eq!(stepped.trace(), whole.trace(), "{name}");
        assert_eq!(stepped.peaks(), whole.peaks(), "{name}");
        assert_eq!(stepped.mode_changes(), whole.mode_changes(), "{name}");
        assert_eq!(stepped.energy_j(), whole.energy_j(), "{name}");
        assert_eq!(stepped.stats().steps, whole.stats().steps, "{name}");
        assert_eq!(calls, whole.stats().steps.div_ceil(7) as usize, "{name}");
    }
}
