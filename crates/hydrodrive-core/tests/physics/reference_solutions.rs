//! Analytic cases the model must meet exactly (to the solver's tolerance): each names where its
//! expected value comes from.

use hydrodrive_core::model::fluid::Fluid;
use hydrodrive_core::model::{Drive, OMEGA2, P1};
use hydrodrive_core::params::{Params, PresetSource, parse_overrides};
use hydrodrive_core::sim::Simulation;

fn params(sets: &[&str]) -> Params {
    let src = PresetSource::find("paper-160-ideal").expect("ships");
    let sets: Vec<String> = sets.iter().map(|s| (*s).to_owned()).collect();
    src.resolve(&parse_overrides(&sets).expect("KEY=VALUE"))
        .expect("valid")
}

/// A closed volume filled at constant flow: no leaks, the motor held by its load and the valve
/// held on its seat, so dp/dt = E(p)·Q/Vc and the time to reach p is t(p) = Vc/Q · ∫₀ᵖ dp/E(p),
/// integrated here by Simpson's rule on 20 000 panels.
#[test]
fn pressure_builds_up_in_a_closed_volume_as_the_air_model_says() {
    let p = params(&[
        "pump.c1_cm3=0",
        "pump.c11=0",
        "pump.c12=0",
        "motor.c21=0",
        "motor.c22=0",
        "load.torque_nm=1000000",
        "valve.preload_mm=20",
        "valve.stroke_mm=40",
        "run.t_end_s=0.2",
        "run.sample_interval_s=0.0001",
        "run.rel_tol=1e-8",
    ]);
    let drive = Drive::from_params(&p);
    let q = drive.pump.geometric_feed(1.0);
    let vc = drive.node_volume_m3();
    let fluid: Fluid = drive.fluid;
    let time_to = |p_target: f64| {
        let n = 20_000;
        let h = p_target / f64::from(n);
        let g = |x: f64| 1.0 / fluid.bulk_modulus_pa(x);
        let mut s = g(0.0) + g(p_target);
        for k in 1..n {
            s += if k % 2 == 1 { 4.0 } else { 2.0 } * g(f64::from(k) * h);
        }
        vc / q * s * h / 3.0
    };
    let mut sim = Simulation::new(p).expect("valid");
    for p_target in [1e6, 5e6, 20e6, 60e6] {
        let t = time_to(p_target);
        sim.step_to(t).expect("runs");
        let got = sim.state()[P1];
        assert!(
            (got / p_target - 1.0).abs() < 1e-5,
            "p1({t:.5} s) = {got:.1} Pa, expected {p_target} Pa"
        );
        assert!(sim.state()[OMEGA2].abs() < 1e-12, "the motor is held");
    }
    // The air makes the first MPa slow: it takes longer than the stiffer next 4 MPa.
    assert!(time_to(1e6) > time_to(5e6) - time_to(1e6));
}

/// A small feed into a relief valve with everything else shut: in steady state the spool sits
/// at xz + h with S·p = Cs·(x0 + xz + h) and Q3 = μ·π·d·h·sqrt(2p/ρ) = Q10. Solved here by
/// bisection on h; the pressure is just above the cracking pressure Cs·(x0 + xz)/S.
#[test]
fn relief_valve_settles_at_its_cracking_pressure() {
    let p = params(&[
        "pump.feed_lpm=2",
        "pump.c1_cm3=0",
        "pump.c11=0",
        "pump.c12=0",
        "motor.c21=0",
        "motor.c22=0",
        "load.torque_nm=1000000",
        "run.t_end_s=2",
    ]);
    let drive = Drive::from_params(&p);
    let v = drive.valve;
    let q = drive.pump.geometric_feed(1.0);
    let p_of_h = |h: f64| v.spring_rate_n_per_m * (v.preload_m + v.overlap_m + h) / v.area_m2();
    let (mut lo, mut hi) = (0.0, 1e-3);
    for _ in 0..200 {
        let h = 0.5 * (lo + hi);
        if v.flow(h, p_of_h(h), drive.fluid.density_kg_m3) < q {
            lo = h
        } else {
            hi = h
        }
    }
    let expected = p_of_h(lo);
    let sim = Simulation::run(p).expect("runs");
    let got = sim.state()[P1];
    assert!(
        (got / expected - 1.0).abs() < 1e-4,
        "p1 = {got} Pa, expected {expected} Pa"
    );
    assert!(
        (expected / v.cracking_pressure_pa() - 1.0).abs() < 0.01,
        "a small flow settles near p_crack"
    );
}

/// In steady state the motor turns at the net flow over its displacement and its torque
/// balances the load: ω2 = (Q10 − Q11 − Q12 − Q14 − Q21 − Q22 − Q24)/(V2/2π), M2 = Mc.
#[test]
fn steady_state_speed_is_net_flow_over_displacement_and_torque_balances_the_load() {
    for preset in ["paper-160-ideal", "paper-630-ideal", "prg22-320"] {
        let p = PresetSource::find(preset)
            .expect("ships")
            .resolve(&[("run.rel_tol".to_owned(), "1e-8".to_owned())])
            .expect("valid");
        let sim = Simulation::run(p).expect("runs");
        let drive = sim.drive();
        let y = sim.state();
        let f = drive.flows(sim.mode(), sim.t_s(), &y);
        let net = f.q10 - f.q11 - f.q12 - f.q14 - f.q21 - f.q22 - f.q24 - f.q3;
        let omega = net / drive.motor.displacement_m3_per_rad;
        assert!(
            (y[OMEGA2] / omega - 1.0).abs() < 1e-6,
            "{preset}: ω2 = {} vs {omega}",
            y[OMEGA2]
        );
        assert!(
            (f.m2_nm / f.mc_nm - 1.0).abs() < 1e-6,
            "{preset}: M2 = {} vs Mc = {}",
            f.m2_nm,
            f.mc_nm
        );
        assert!(f.q3.abs() < 1e-9, "{preset}: the valve is shut");
    }
}
