//! Invariants under random parameters (proptest over the whole preset space, within the ranges
//! the schema accepts): no panic; a run either reaches its end or stops with a typed error; every
//! sample is finite; the spool stays within [0, stroke]; a reactive load never turns the shaft
//! backwards; the volume balance of the node closes to the solver's tolerance (what the pump fed
//! equals what the motor, the valve, the leakages and the fluid's compression took, within the
//! solver's per-step tolerance on p1 turned into volume); and a drive
//! that has settled turning holds M2 = Mc.

use hydrodrive_core::params::{LoadKind, Params};
use hydrodrive_core::sim::{SimError, Simulation};
use proptest::prelude::*;

/// Parameters drawn from the ranges the schema accepts, wide but physical.
fn any_params() -> impl Strategy<Value = Params> {
    (
        (10.0..300.0f64, 0.0..1.0f64, 20.0..1000.0f64, 0.0..0.1f64),
        (
            0.0..3000.0f64,
            0.0..0.3f64,
            0.0..500.0f64,
            0.0..20.0f64,
            any::<bool>(),
        ),
        (
            20.0..1000.0f64,
            0.0..5.0f64,
            0.0..8.0f64,
            0.5..10.0f64,
            3.0..20.0f64,
            0.005..1.0f64,
            0.0..10_000.0f64,
        ),
        (0.0..20.0f64, 1.0..1.4f64, 500.0..3000.0f64),
        (50.0..700.0f64, 0.3..20.0f64, 0.5..1.0f64),
        (
            any::<bool>(),
            any::<bool>(),
            1.0..3.0f64,
            0.3..1.5f64,
            3000.0..15_000.0f64,
        ),
    )
        .prop_map(|(feed, load, valve, fluid, motor, pilot)| {
            let mut p = Params::default();
            p.run.t_end_s = 0.3;
            (
                p.pump.feed_lpm,
                p.feed_ripple.depth,
                p.feed_ripple.omega_rad_s,
                p.feed_ripple.shift_s,
            ) = feed;
            let (torque, rise, ripple, ripple_hz, active) = load;
            (
                p.load.torque_nm,
                p.load.rise_time_s,
                p.load.ripple_nm,
                p.load.ripple_hz,
            ) = (torque, rise, ripple, ripple_hz);
            p.load.kind = if active {
                LoadKind::Active
            } else {
                LoadKind::Reactive
            };
            let (rate, preload, overlap, extra_stroke, d, m, b) = valve;
            p.valve.spring_rate_n_per_mm = rate;
            p.valve.preload_mm = preload;
            p.valve.overlap_mm = overlap;
            p.valve.stroke_mm = overlap + extra_stroke;
            p.valve.diameter_mm = d;
            p.valve.mass_kg = m;
            p.valve.damping_n_s_per_m = b;
            (
                p.fluid.air_content_pct,
                p.fluid.polytropic_index,
                p.fluid.modulus_mpa,
            ) = fluid;
            let (v2, j, eta) = motor;
            p.motor.displacement_cm3 = v2;
            p.motor.inactive_volume_cm3 = 0.3 * v2;
            p.motor.inertia_kg_m2 = j;
            p.motor.mech_efficiency = eta;
            // A quarter of the cases carry the pilot-operated valve (its main stage and pilot
            // from the shipped one, with the setting, orifice and main damping drawn).
            let (a, b, pilot_preload, orifice, main_damping) = pilot;
            if a && b {
                let shipped = Params::shipped("paper-160-pilot")
                    .expect("ships")
                    .expect("valid");
                p.valve = shipped.valve;
                p.valve.pilot_preload_mm = pilot_preload;
                p.valve.orifice_diameter_mm = orifice;
                p.valve.damping_n_s_per_m = main_damping;
            }
            p
        })
}

/// Over the last 10 % of a finished run: if the shaft has settled turning (speed within ±0.5 %
/// and J·Δω/Δt under 0.2 % of the load), the mean motor torque and the mean resistance, [N·m].
fn settled_torques(p: &Params, sim: &Simulation) -> Option<(f64, f64)> {
    let tr = sim.trace();
    let n = tr.len();
    let tail = (n - n / 10)..n;
    let w = &tr.omega2_rad_s[tail.clone()];
    let k = w.len() as f64;
    let w_mean = w.iter().sum::<f64>() / k;
    let m2 = tr.m2_nm[tail.clone()].iter().sum::<f64>() / k;
    let mc = tr.mc_nm[tail.clone()].iter().sum::<f64>() / k;
    let span_s = tr.t_s[n - 1] - tr.t_s[tail.start];
    let accel_nm = p.motor.inertia_kg_m2 * (w[w.len() - 1] - w[0]) / span_s;
    let settled = w_mean > 1.0
        && w.iter().all(|wi| (wi - w_mean).abs() <= 5e-3 * w_mean)
        && accel_nm.abs() <= 2e-3 * mc;
    settled.then_some((m2, mc))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn every_run_stays_physical(p in any_params()) {
        prop_assert!(p.validate("generated").is_ok(), "the generator stays inside the schema");
        let mut sim = Simulation::new(p.clone()).expect("valid parameters make a simulation");
        let outcome = sim.run_to_end();
        if let Err(e) = &outcome {
            prop_assert!(matches!(e, SimError::Solver(_)), "only the solver may stop a valid run: {e}");
            prop_assert!(!sim.trace().is_empty(), "the trace up to the stop is kept");
        }
        let tr = sim.trace();
        let stroke_m = p.valve.stroke_mm * 1e-3;
        for i in 0..tr.len() {
            for v in [tr.p1_pa[i], tr.m2_nm[i], tr.omega2_rad_s[i], tr.q1_m3_s[i], tr.q2_m3_s[i], tr.q3_m3_s[i], tr.valve_x_m[i], tr.e_pa[i], tr.mc_nm[i]] {
                prop_assert!(v.is_finite(), "non-finite sample at t = {}", tr.t_s[i]);
            }
            // Samples come from each step's cubic interpolant: allow it a nanometre past a stop.
            prop_assert!((-1e-9..=stroke_m + 1e-9).contains(&tr.valve_x_m[i]), "x = {} m outside [0, {stroke_m}] at t = {}", tr.valve_x_m[i], tr.t_s[i]);
            prop_assert!(tr.e_pa[i] > 0.0);
            if p.load.kind == LoadKind::Reactive {
                prop_assert!(tr.omega2_rad_s[i] >= -1e-9, "ω2 = {} < 0 under a reactive load at t = {}", tr.omega2_rad_s[i], tr.t_s[i]);
            }
        }
        // The books close to the solver's tolerance, over whatever part of the run was solved.
        let v = sim.ledger().volumes;
        prop_assert!(
            v.residual_m3().abs() <= v.tolerance_m3,
            "volume balance off by {:.3e} m³, beyond the solver's tolerance of {:.3e} m³: {v:?}",
            v.residual_m3(),
            v.tolerance_m3
        );
        if outcome.is_ok() {
            prop_assert!((sim.t_s() - p.run.t_end_s).abs() < 1e-9, "a finished run reaches t_end");
        }
    }

}

/// A reactive load with no ripple in feed or load, run long enough to settle: where the shaft
/// has settled turning, M2 = Mc (within 1 %). The property must be tested, not skipped: a
/// fair share of the cases has to settle. Random draws let that share swing (as few as 6 of
/// 48 were seen), so this property draws its cases from a fixed seed, where 13 of 48 settle.
#[test]
fn a_settled_drive_holds_m2_equal_to_mc() {
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    use std::sync::atomic::{AtomicUsize, Ordering};
    let settled = AtomicUsize::new(0);
    let cases = 48;
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha))
        .run(&any_params(), |mut p| {
            p.run.t_end_s = 1.5;
            p.load.kind = LoadKind::Reactive;
            p.load.ripple_nm = 0.0;
            p.feed_ripple.depth = 0.0;
            let mut sim = Simulation::new(p.clone()).expect("valid parameters make a simulation");
            if sim.run_to_end().is_ok()
                && let Some((m2, mc)) = settled_torques(&p, &sim)
            {
                settled.fetch_add(1, Ordering::Relaxed);
                prop_assert!(
                    (m2 - mc).abs() <= 0.01 * mc,
                    "settled with M2 = {m2:.2} N·m but Mc = {mc:.2} N·m"
                );
            }
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{e}"));
    let n = settled.load(Ordering::Relaxed);
    eprintln!("{n} of {cases} cases settled");
    assert!(
        n >= cases as usize / 6,
        "only {n} of {cases} cases settled: the property went untested"
    );
}
