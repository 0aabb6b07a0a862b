//! The pilot-operated safety valve and the active load, as first-class choices.

use crate::common::preset;
use hydrodrive_core::params::{LoadKind, ValveKind};
use hydrodrive_core::sim::Simulation;
use hydrodrive_core::summary::Summary;

/// The static characteristic of a valve: with the motor held (a load it cannot turn), the whole
/// pump flow less the leakages goes through the valve; the settled inlet pressure at each feed
/// gives one point (valve flow l/min, p1 MPa).
fn characteristic(name: &str) -> Vec<(f64, f64)> {
    [40.0, 80.0, 120.0, 160.0, 200.0]
        .iter()
        .map(|feed| {
            let feed = format!("pump.feed_lpm={feed}");
            let p = preset(name, &[&feed, "load.torque_nm=100000", "run.t_end_s=1.0"]);
            let sim = Simulation::run(p).expect("runs");
            let s = Summary::of(&sim);
            assert!(
                s.steady_p1_mpa.amplitude < 1e-3 * s.steady_p1_mpa.mean,
                "{name} at {feed}: the valve settles ({:?})",
                s.steady_p1_mpa
            );
            (s.steady_q3_lpm.mean, s.steady_p1_mpa.mean)
        })
        .collect()
}

/// Least-squares slope dp/dQ [MPa per l/min].
fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (mq, mp) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (q, p)| (a + q / n, b + p / n));
    let num: f64 = points.iter().map(|(q, p)| (q - mq) * (p - mp)).sum();
    let den: f64 = points.iter().map(|(q, _)| (q - mq).powi(2)).sum();
    num / den
}

/// Why pilot-operated valves exist: over the same flow range (about 27 … 187 l/min through the
/// valve) the inlet pressure of the pilot valve rises far less than the direct valve's of the
/// same setting. Measured here: direct 0.0153, pilot 0.00028 MPa per l/min.
#[test]
fn the_pilot_valve_characteristic_is_flatter_than_the_direct_one() {
    let direct = characteristic("paper-160-ideal");
    let pilot = characteristic("paper-160-pilot");
    for (d, p) in direct.iter().zip(&pilot) {
        assert!(
            (d.0 - p.0).abs() < 2.0,
            "the same flow range: {d:?} vs {p:?}"
        );
    }
    let (sd, sp) = (slope(&direct), slope(&pilot));
    assert!(sd > 0.0 && sp > 0.0, "pressure rises with flow: {sd} {sp}");
    assert!(
        sp < 0.1 * sd,
        "pilot {sp:.5} MPa per l/min is not ten times flatter than direct {sd:.5}"
    );
    // Both hold close to their common setting at the smallest flow.
    let setting = preset("paper-160-ideal", &[]).cracking_pressure_mpa();
    assert!((direct[0].1 - setting).abs() < 1.0 && (pilot[0].1 - setting).abs() < 1.0);
}

#[test]
fn the_pilot_presets_share_the_direct_valves_setting_and_run_the_start_up() {
    let direct = preset("paper-160-ideal", &[]).cracking_pressure_mpa();
    for name in ["paper-160-pilot", "paper-630-pilot"] {
        let p = preset(name, &[]);
        assert_eq!(p.valve.kind, ValveKind::Pilot);
        assert!((p.cracking_pressure_mpa() - direct).abs() < 1e-3, "{name}");
        let sim = Simulation::run(p).expect("runs");
        let s = Summary::of(&sim);
        assert!(
            s.peak_p1_mpa > direct,
            "{name}: the start-up overshoots the setting"
        );
        assert!(
            s.stages.t_close_s.is_some() && s.stages.t_steady_s.is_some(),
            "{name}: {s:?}"
        );
        let v = sim.ledger().volumes;
        assert!(v.residual_m3().abs() <= v.tolerance_m3, "{name}: {v:?}");
    }
}

/// A pilot valve's parameters mean nothing to a direct valve: switching the kind back gives the
/// direct valve's run, bit for bit.
#[test]
fn pilot_keys_do_not_touch_a_direct_valve() {
    let plain = Simulation::run(preset("paper-160-ideal", &[])).expect("runs");
    let odd = Simulation::run(preset(
        "paper-160-ideal",
        &["valve.pilot_preload_mm=0.1", "valve.orifice_diameter_mm=3"],
    ))
    .expect("runs");
    assert_eq!(plain.trace().p1_pa, odd.trace().p1_pa);
}

/// The winch: with the active load the drum sags backwards at the start, until the pressure
/// builds; the same load made reactive holds the shaft still instead.
#[test]
fn only_the_active_load_turns_the_shaft_backwards() {
    let active = preset("winch-hoist-active", &[]);
    assert_eq!(active.load.kind, LoadKind::Active);
    let sim = Simulation::run(active).expect("runs");
    let w = &sim.trace().omega2_rad_s;
    let (i_min, w_min) =
        w.iter().enumerate().fold(
            (0, f64::INFINITY),
            |b, (i, v)| if *v < b.1 { (i, *v) } else { b },
        );
    assert!(w_min < -0.1, "the drum sags first: ω2 min = {w_min} rad/s");
    assert!(
        sim.trace().t_s[i_min] < 0.05,
        "at the start, before the pressure holds the load"
    );
    assert!(*w.last().expect("samples") > 30.0, "then it lifts");
    let reactive =
        Simulation::run(preset("winch-hoist-active", &["load.kind=reactive"])).expect("runs");
    assert!(
        reactive.trace().omega2_rad_s.iter().all(|w| *w >= 0.0),
        "a reactive load never turns the shaft backwards"
    );
}
