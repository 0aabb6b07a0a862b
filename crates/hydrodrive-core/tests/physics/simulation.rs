//! The `Simulation` API: stepping in pieces, parameter changes mid-run, restart, determinism.

use hydrodrive_core::model::P1;
use hydrodrive_core::params::{Params, PresetSource};
use hydrodrive_core::sim::Simulation;
use hydrodrive_core::stages::Stages;

fn preset(name: &str) -> Params {
    PresetSource::find(name)
        .expect("ships")
        .resolve(&[])
        .expect("valid")
}

/// Everything a run's CSV is made of, to the bit: every column of the trace, and the stages.
fn csv_bytes(sim: &Simulation) -> (Vec<u64>, Stages) {
    let bits = sim
        .trace()
        .columns()
        .iter()
        .flat_map(|c| c.iter().map(|x| x.to_bits()))
        .collect();
    (bits, sim.stages())
}

#[test]
fn two_runs_give_the_same_bytes() {
    for name in ["paper-160-ideal", "paper-630-operating"] {
        let a = Simulation::run(preset(name)).expect("runs");
        let b = Simulation::run(preset(name)).expect("runs");
        assert_eq!(csv_bytes(&a), csv_bytes(&b), "{name}");
    }
}

#[test]
fn restart_reproduces_the_first_run() {
    let mut sim = Simulation::run(preset("paper-160-operating")).expect("runs");
    let first = csv_bytes(&sim);
    let first_stats = sim.stats();
    sim.restart().expect("restarts");
    assert_eq!(sim.trace().len(), 1, "the trace starts again at t = 0");
    assert!(sim.t_s().abs() < 1e-15);
    sim.step_to(1.5).expect("runs");
    assert_eq!(csv_bytes(&sim), first);
    assert_eq!(sim.stats(), first_stats);
}

#[test]
fn stepping_in_frames_matches_one_run_within_tolerance() {
    let whole = Simulation::run(preset("paper-160-ideal")).expect("runs");
    let mut framed = Simulation::new(preset("paper-160-ideal")).expect("valid");
    let mut t = 0.0f64;
    while t < 1.5 {
        t = (t + 1.0 / 60.0).min(1.5);
        framed.step_to(t).expect("runs");
    }
    let (a, b) = (whole.trace(), framed.trace());
    assert_eq!(a.len(), b.len(), "the same samples");
    assert_eq!(a.t_s, b.t_s, "at the same times");
    let worst = a
        .p1_pa
        .iter()
        .zip(&b.p1_pa)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    // Each is within a few rtol of the truth, relative to pressures up to 86 MPa.
    let rtol = whole.params().run.rel_tol;
    assert!(worst < 10.0 * rtol * 86e6, "largest difference {worst} Pa");
}

#[test]
fn a_parameter_change_mid_run_continues_from_the_current_state() {
    let mut sim = Simulation::new(preset("paper-160-ideal")).expect("valid");
    sim.step_to(1.2).expect("runs");
    let before = sim.state();
    let n_before = sim.trace().len();
    let mut p = sim.params().clone();
    p.load.torque_nm = 500.0;
    sim.set_params(p).expect("valid");
    assert_eq!(sim.state(), before, "the state carries over");
    assert!((sim.t_s() - 1.2).abs() < 1e-12, "the clock carries over");
    sim.step_to(2.5).expect("runs");
    let tr = sim.trace();
    assert!(tr.len() > n_before, "the trace goes on");
    // Pressure is continuous across the change...
    let i = tr.index_at(1.2).expect("sample");
    assert!(
        (tr.p1_pa[i + 1] - tr.p1_pa[i]).abs() < 0.5e6,
        "no jump in p1"
    );
    // ...and settles where the new load needs it: M2 = 500 N·m.
    let m2_end = *tr.m2_nm.last().expect("samples");
    assert!(
        (m2_end / 500.0 - 1.0).abs() < 2e-3,
        "M2 settles at the new load: {m2_end}"
    );
    assert!(
        tr.p1_pa[tr.len() - 1] > before[P1],
        "more load, more pressure"
    );
}

#[test]
fn a_smaller_valve_stroke_mid_run_projects_the_spool_into_it() {
    let mut sim = Simulation::new(preset("paper-160-ideal")).expect("valid");
    sim.step_to(0.0097).expect("runs"); // near the peak: the spool is far open
    let x = sim.state()[hydrodrive_core::model::X];
    let mut p = sim.params().clone();
    p.valve.stroke_mm = (x * 1e3 * 0.9).max(p.valve.overlap_mm + 0.1);
    sim.set_params(p.clone()).expect("valid");
    assert!(sim.state()[hydrodrive_core::model::X] <= p.valve.stroke_mm * 1e-3 + 1e-12);
    let n_before = sim.trace().len();
    sim.step_to(0.3).expect("runs on");
    let stroke_m = p.valve.stroke_mm * 1e-3;
    let after = &sim.trace().valve_x_m[n_before..];
    assert!(
        after.iter().all(|&x| (0.0..=stroke_m + 1e-12).contains(&x)),
        "the spool stays within the new stroke"
    );
    assert!(
        after.iter().any(|&x| (x - stroke_m).abs() < 1e-9),
        "and rests on the new stop while the pressure is high"
    );
}

#[test]
fn advancing_frame_by_frame_takes_the_steps_and_samples_of_one_call() {
    // The explorer's live run: each frame advances past its instant, every step aimed at the
    // run's end. The samples of a call reach the trace when it returns, in batches in a long
    // call: the trace must be the one call's, bit for bit, whatever the batching.
    for name in ["paper-160-ideal", "paper-160-operating"] {
        let whole = Simulation::run(preset(name)).expect("runs");
        let mut framed = Simulation::new(preset(name)).expect("valid");
        let mut t = 0.0f64;
        while t < 1.5 {
            t = (t + 1.0 / 60.0).min(1.5);
            framed.advance_past(t, 1.5).expect("runs");
            assert!(
                framed
                    .trace()
                    .t_s
                    .last()
                    .is_some_and(|&last| last > t - 5e-4),
                "{name}: the samples up to {t} s are in the trace when the call returns"
            );
        }
        assert_eq!(csv_bytes(&framed), csv_bytes(&whole), "{name}");
        assert_eq!(framed.stats(), whole.stats(), "{name}");
    }
}

#[test]
fn a_start_up_trace_holds_in_a_quarter_megabyte() {
    // 3001 samples × 10 columns × 8 B = 240 kB, and the buffers are reserved once for the run.
    let sim = Simulation::run(preset("paper-160-operating")).expect("runs");
    let bytes = sim.trace().heap_bytes();
    assert_eq!(sim.trace().len(), 3001);
    assert!(bytes >= 3001 * 10 * 8, "{bytes} B cannot hold the samples");
    assert!(
        bytes <= 3003 * 10 * 8,
        "{bytes} B: the buffers grew past their reservation"
    );
}

/// The node's books: what the pump fed equals what the motor, the valve, the leakages and the
/// fluid's compression took, to the solver's tolerance; and tighter tolerances close them
/// tighter (the residual is the integrator's error, not a modelling gap).
#[test]
fn the_volume_balance_closes_and_tightens_with_the_tolerance() {
    for name in ["paper-160-ideal", "paper-160-operating", "paper-630-ideal"] {
        let mut residuals = Vec::new();
        for rtol in [1e-4, 1e-6, 1e-8] {
            let mut p = preset(name);
            p.run.rel_tol = rtol;
            let v = Simulation::run(p).expect("runs").ledger().volumes;
            assert!(
                v.residual_m3().abs() <= v.tolerance_m3,
                "{name} at {rtol:e}: {v:?}"
            );
            residuals.push(v.residual_m3().abs());
        }
        assert!(
            residuals[2] < residuals[0] * 1e-2,
            "{name}: residuals {residuals:?} do not shrink with the tolerance"
        );
    }
}

/// The energy books of the paper's two ideal start-ups: the 160 cm³ drive, whose valve stays open
/// for most of a second, burns far more of the pump's energy in the valve than the 630 cm³ one.
#[test]
fn the_small_motor_burns_more_of_its_start_up_in_the_valve() {
    let share = |name: &str| {
        let e = Simulation::run(preset(name))
            .expect("runs")
            .ledger()
            .energies;
        assert!(e.pump_j > 0.0 && e.motor_shaft_j > 0.0 && e.leakage_loss_j > 0.0);
        assert!(
            e.motor_shaft_j + e.valve_loss_j + e.leakage_loss_j <= e.pump_j,
            "{name}: no element takes more than the pump gave: {e:?}"
        );
        e.valve_loss_j / e.pump_j
    };
    let (small, large) = (share("paper-160-ideal"), share("paper-630-ideal"));
    assert!(
        small > 0.2 && large < 0.05,
        "valve heat share 160 cm³ {small:.3}, 630 cm³ {large:.3}"
    );
}

/// The books stay closed across parameter changes mid-run (a bigger motor changes the node's
/// volume, more air its compliance): each stretch's compression is taken with its own drive.
#[test]
fn the_volume_balance_closes_across_parameter_changes() {
    let mut sim = Simulation::new(preset("paper-160-ideal")).expect("valid");
    sim.step_to(0.3).expect("runs");
    let mut p = sim.params().clone();
    p.motor.displacement_cm3 = 400.0;
    p.motor.inactive_volume_cm3 = 120.0;
    sim.set_params(p.clone()).expect("valid");
    sim.step_to(0.8).expect("runs");
    p.fluid.air_content_pct = 5.0;
    sim.set_params(p).expect("valid");
    sim.step_to(1.5).expect("runs");
    let v = sim.ledger().volumes;
    assert!(v.residual_m3().abs() <= v.tolerance_m3, "{v:?}");
    assert!(v.residual_m3().abs() < 1e-6 * v.turnover_m3(), "{v:?}");
}
