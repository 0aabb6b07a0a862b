//! Throttle, check valve, accumulator, cylinder, distributor, pump and relief valve, each
//! against its textbook law.

use super::{at, circuit, col, mean, rel, run};
use hydrodrive_core::model::fluid::P_ATM_PA;

const RHO: f64 = 870.0;

/// A pump feeding a throttle to the tank settles where the orifice passes the feed:
/// Δp = ρ/2·(Q/(Cd·A))² (Merritt's turbulent orifice), within 0.1 %.
#[test]
fn throttle_passes_the_orifice_law_flow() {
    let sim = run(r#"
[run]
t_end_s = 0.5
[[element]]
id = "pump"
kind = "pump"
in = "tank"
out = "p1"
feed_lpm = 10.0
leakage_lpm_per_mpa = 0.0
[[element]]
id = "orifice"
kind = "throttle"
a = "p1"
b = "tank"
diameter_mm = 1.0
discharge_coeff = 0.61
"#);
    let q = 10e-3 / 60.0;
    let area = std::f64::consts::PI * 1e-3 * 1e-3 / 4.0;
    let dp = RHO / 2.0 * (q / (0.61 * area)).powi(2);
    let p1 = *col(&sim, "p_p1_mpa").last().expect("samples");
    assert!(rel(p1, dp) < 1e-3, "p1 {p1} Pa against {dp} Pa");
    let flow = *col(&sim, "q_orifice_lpm").last().expect("samples");
    assert!(rel(flow, q) < 1e-4, "{flow}");
}

/// The throttle at half opening passes half the flow at the same drop: the drop is four times.
#[test]
fn a_half_open_throttle_needs_four_times_the_drop() {
    let text = |opening: f64| {
        format!(
            r#"
[run]
t_end_s = 0.5
[[element]]
id = "pump"
kind = "pump"
in = "tank"
out = "p1"
feed_lpm = 5.0
leakage_lpm_per_mpa = 0.0
[[element]]
id = "orifice"
kind = "throttle"
a = "p1"
b = "tank"
diameter_mm = 1.0
opening_pct = {opening}
"#
        )
    };
    let full = *col(&run(&text(100.0)), "p_p1_mpa").last().expect("samples");
    let half = *col(&run(&text(50.0)), "p_p1_mpa").last().expect("samples");
    assert!(rel(half / full, 4.0) < 1e-3, "{half} / {full}");
}

/// A check valve fed by a pump passes nothing below its cracking pressure, opens as the
/// pressure crosses it, and settles where its opening passes the feed.
#[test]
fn check_valve_cracks_at_its_pressure() {
    let sim = run(r#"
[run]
t_end_s = 1.0
[[node]]
name = "p1"
volume_l = 1.0
[[element]]
id = "pump"
kind = "pump"
in = "tank"
out = "p1"
feed_lpm = 2.0
leakage_lpm_per_mpa = 0.0
[[element]]
id = "check"
kind = "check_valve"
a = "p1"
b = "tank"
diameter_mm = 4.0
cracking_mpa = 1.0
opening_rise_mpa = 2.0
"#);
    let first = sim.mode_changes().first().expect("the valve opens").clone();
    assert_eq!(first.what, "opening");
    let i = at(&sim, first.t_s);
    let p = col(&sim, "p_p1_mpa");
    let q = col(&sim, "q_check_lpm");
    assert!((p[i] - 1e6).abs() < 2e4, "opened at {} Pa", p[i]);
    assert!(
        q[..i.saturating_sub(1)].iter().all(|x| *x == 0.0),
        "flow before cracking"
    );
    // Steady: Q = Cd·s·A·√(2Δp/ρ) with s = (Δp − Δpc)/(Δpo − Δpc), solved by bisection.
    let feed = 2e-3 / 60.0;
    let area = std::f64::consts::PI * 16e-6 / 4.0;
    let flow = |dp: f64| 0.7 * (dp - 1e6) / 2e6 * area * (2.0 * dp / RHO).sqrt();
    let (mut lo, mut hi) = (1e6, 3e6);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if flow(mid) < feed { lo = mid } else { hi = mid }
    }
    let end = *p.last().expect("samples");
    assert!(rel(end, lo) < 2e-3, "steady {end} Pa against {lo} Pa");
}

/// The accumulator's gas: over a slow charge and discharge through a small throttle, the
/// pressure the circuit sees at its port and the volume that went in (the integral of the
/// throttle's flow, less what the node's own volume took) keep (p + patm)·(V0 − V)^n at its
/// precharge value, within 1 %. (The throttle's flow, at a drop of megapascals, is read
/// accurately off the samples; the accumulator's own, at an inlet drop of kilopascals, is not.)
#[test]
fn accumulator_keeps_p_v_to_the_n_over_a_slow_cycle() {
    let sim = run(r#"
[run]
t_end_s = 8.0
sample_interval_s = 1e-3
[[node]]
name = "supply"
volume_l = 100000.0
p0_mpa = 10.0
[[element]]
id = "valve"
kind = "distributor"
p = "supply"
t = "tank"
a = "pa"
b = "tank"
position_from = 1.0
position_to = -1.0
switch_at_s = 4.0
switch_time_s = 0.01
[[element]]
id = "slow"
kind = "throttle"
a = "pa"
b = "p1"
diameter_mm = 1.6
[[element]]
id = "acc"
kind = "accumulator"
a = "p1"
precharge_mpa = 4.0
volume_l = 1.0
polytropic_index = 1.4
"#);
    let t = &sim.trace().t_s;
    let q = col(&sim, "q_slow_lpm");
    let p = col(&sim, "p_p1_mpa");
    let (v0, n, p0): (f64, f64, f64) = (1e-3, 1.4, 4e6);
    let constant = (p0 + P_ATM_PA) * v0.powf(n);
    let mut taken = 0.0;
    let mut checked = 0;
    let mut most = 0.0f64;
    for i in 1..t.len() {
        taken += 0.5 * (q[i] + q[i - 1]) * (t[i] - t[i - 1]);
        most = most.max(taken);
        if p[i] > p0 * 1.05 {
            let node = 0.05e-3 * (p[i] / 1740e6);
            let c = (p[i] + P_ATM_PA) * (v0 - (taken - node)).powf(n);
            assert!(
                rel(c, constant) < 0.01,
                "t {} s: {c} against {constant}",
                t[i]
            );
            checked += 1;
        }
    }
    assert!(checked > 1000, "{checked} samples charged");
    // It took in fluid (to 10 MPa: V = V0·(1 − ((p0+patm)/(p+patm))^(1/n)) ≈ 0.47 l) and gave it back.
    assert!(most > 0.4e-3, "took {most} m³");
    let held = col(&sim, "vol_acc_l");
    assert!(held[held.len() - 1] == 0.0, "empty at the end");
    assert_eq!(sim.mode_changes().last().map(|m| m.what), Some("empty"));
}

fn lifting(load_n: f64) -> String {
    format!(
        r#"
[run]
t_end_s = 2.5
[[node]]
name = "p1"
volume_l = 0.1
[[element]]
id = "pump"
kind = "pump"
in = "tank"
out = "p1"
feed_lpm = 20.0
leakage_lpm_per_mpa = 0.0
[[element]]
id = "relief"
kind = "relief_valve"
in = "p1"
out = "tank"
overlap_mm = 2.0
preload_mm = 2.1
[[element]]
id = "ram"
kind = "cylinder"
a = "p1"
b = "tank"
piston_diameter_mm = 50.0
rod_diameter_mm = 28.0
stroke_mm = 400.0
mass_kg = 100.0
viscous_n_s_per_m = 1000.0
coulomb_n = 200.0
load_n = {load_n}
"#
    )
}

/// The piston's steady speed is the feed over the cap side's area, Q/A, and the pressure
/// holds the load, the viscous and the Coulomb friction: p·A = F_L + b·v + F_c.
#[test]
fn cylinder_moves_at_q_over_a_against_its_load() {
    let sim = run(&lifting(10_000.0));
    let area = std::f64::consts::PI * 0.05 * 0.05 / 4.0;
    let q = 20e-3 / 60.0;
    let v = mean(&sim, "v_ram_m_s", 1.0, 1.5);
    assert!(rel(v, q / area) < 2e-3, "v {v} against {}", q / area);
    let p = mean(&sim, "p_p1_mpa", 1.0, 1.5);
    let want = (10_000.0 + 1000.0 * v + 200.0) / area;
    assert!(rel(p, want) < 5e-3, "p {p} against {want}");
}

/// At the top stop the piston is held, the relief valve passes the feed, and the stop takes
/// what the hydraulic force has beyond the load.
#[test]
fn cylinder_at_its_stop_is_held_and_the_relief_valve_passes_the_feed() {
    let sim = run(&lifting(10_000.0));
    let stop = sim
        .mode_changes()
        .iter()
        .find(|m| m.what == "at the top stop")
        .expect("reaches the top")
        .t_s;
    let area = std::f64::consts::PI * 0.05 * 0.05 / 4.0;
    let q = 20e-3 / 60.0;
    // The stroke at Q/A, with the start-up and the cushion's braking: within 5 %.
    assert!(
        rel(stop, 0.4 / (q / area)) < 0.05,
        "at the stop at {stop} s"
    );
    let i = at(&sim, stop + 0.2);
    assert!((col(&sim, "x_ram_mm")[i] - 0.4).abs() < 1e-12);
    assert!(col(&sim, "v_ram_m_s")[i].abs() < 1e-12);
    let relieved = mean(&sim, "q_relief_lpm", stop + 0.3, 2.5);
    assert!(rel(relieved, q) < 0.01, "relieved {relieved}");
    let force = mean(&sim, "f_ram_kn", stop + 0.3, 2.5);
    let p = mean(&sim, "p_p1_mpa", stop + 0.3, 2.5);
    assert!(rel(force, p * area) < 1e-9);
    assert!(
        force > 10_000.0 + 200.0,
        "the stop takes {} N",
        force - 10_000.0
    );
}

/// The three centres of the 4/3 valve with the spool at centre and supplies on P, A and B:
/// closed passes nothing, tandem passes P → T only, open passes P, A and B to T, each by the
/// orifice law of the centre passage.
#[test]
fn distributor_centres_connect_what_their_symbols_show() {
    let text = |centre: &str| {
        format!(
            r#"
[run]
t_end_s = 0.01
[[node]]
name = "sp"
volume_l = 1000000.0
p0_mpa = 10.0
[[node]]
name = "sa"
volume_l = 1000000.0
p0_mpa = 4.0
[[node]]
name = "sb"
volume_l = 1000000.0
p0_mpa = 2.0
[[element]]
id = "valve"
kind = "distributor"
p = "sp"
t = "tank"
a = "sa"
b = "sb"
centre = "{centre}"
position_from = 0.0
position_to = 0.0
centre_area_mm2 = 5.0
"#
        )
    };
    let gain = 0.7 * 5e-6 * (2.0 / RHO).sqrt();
    let orifice = |dp: f64| gain * dp.sqrt();
    let flows = |centre: &str| {
        let sim = run(&text(centre));
        let last = |c: &str| *col(&sim, c).last().expect("samples");
        [
            last("q_valve_p_lpm"),
            last("q_valve_a_lpm"),
            last("q_valve_b_lpm"),
            -last("q_valve_t_lpm"),
        ]
    };
    assert!(flows("closed").iter().all(|q| *q == 0.0));
    let [p, a, b, t] = flows("tandem");
    assert!(
        rel(p, orifice(10e6)) < 1e-3 && a == 0.0 && b == 0.0,
        "{p} {a} {b}"
    );
    assert!(rel(t, p) < 1e-12);
    let [p, a, b, t] = flows("open");
    assert!(rel(p, orifice(10e6)) < 1e-3, "{p}");
    assert!(rel(a, orifice(4e6)) < 1e-3, "{a}");
    assert!(rel(b, orifice(2e6)) < 1e-3, "{b}");
    assert!(rel(t, p + a + b) < 1e-9);
}

/// Fully shifted, the valve connects P → A and B → T (u = 1), or P → B and A → T (u = −1),
/// through its edges' annular opening π·D·(x_max − x_o).
#[test]
fn distributor_ends_cross_the_ports() {
    let text = |u: f64| {
        format!(
            r#"
[run]
t_end_s = 0.01
[[node]]
name = "sp"
volume_l = 1000000.0
p0_mpa = 10.0
[[node]]
name = "sa"
volume_l = 1000000.0
p0_mpa = 4.0
[[node]]
name = "sb"
volume_l = 1000000.0
p0_mpa = 2.0
[[element]]
id = "valve"
kind = "distributor"
p = "sp"
t = "tank"
a = "sa"
b = "sb"
position_from = {u}
position_to = {u}
"#
        )
    };
    let area = std::f64::consts::PI * 10e-3 * (2e-3 - 0.2e-3);
    let orifice = |dp: f64| 0.7 * area * (2.0 * dp / RHO).sqrt();
    let sim = run(&text(1.0));
    let last = |s: &hydrodrive_core::circuit::sim::CircuitSimulation, c: &str| {
        *col(s, c).last().expect("samples")
    };
    assert!(rel(last(&sim, "q_valve_p_lpm"), orifice(6e6)) < 1e-3);
    assert!(rel(-last(&sim, "q_valve_a_lpm"), orifice(6e6)) < 1e-3);
    assert!(rel(last(&sim, "q_valve_b_lpm"), orifice(2e6)) < 1e-3);
    let sim = run(&text(-1.0));
    assert!(rel(last(&sim, "q_valve_p_lpm"), orifice(8e6)) < 1e-3);
    assert!(rel(last(&sim, "q_valve_a_lpm"), orifice(4e6)) < 1e-3);
    assert!(rel(-last(&sim, "q_valve_b_lpm"), orifice(8e6)) < 1e-3);
}

/// A pump into a closed volume: the pressure rises at E(p)·Q/V (the node's own equation).
#[test]
fn pump_into_a_closed_node_raises_it_at_e_q_over_v() {
    let text = r#"
[run]
t_end_s = 0.2
[fluid]
air_content_pct = 0.0
modulus_slope = 0.0
[[node]]
name = "p1"
volume_l = 10.0
[[element]]
id = "pump"
kind = "pump"
in = "tank"
out = "p1"
feed_lpm = 60.0
leakage_lpm_per_mpa = 0.0
[[element]]
id = "shut"
kind = "throttle"
a = "p1"
b = "tank"
opening_pct = 0.0
"#;
    let sim = run(text);
    let p = *col(&sim, "p_p1_mpa").last().expect("samples");
    let want = 1740e6 * 1e-3 / 10e-3 * 0.2;
    assert!(rel(p, want) < 1e-6, "{p} against {want}");
    assert!(circuit(text).is_ok());
}

/// The energy books: a pump into a node drained by a throttle. What the pump delivers is what
/// the throttle turns to heat plus what the node's fluid stores, V·p²/(2E) at constant E
/// (within 0.1 % of the delivered energy); and the throttle's is about its steady Δp·Q·t.
#[test]
fn the_energy_books_balance_what_the_pump_delivers() {
    let sim = run(r#"
[run]
t_end_s = 1.0
sample_interval_s = 1e-4
[fluid]
air_content_pct = 0.0
modulus_slope = 0.0
[[node]]
name = "p1"
volume_l = 0.05
[[element]]
id = "pump"
kind = "pump"
in = "tank"
out = "p1"
feed_lpm = 10.0
leakage_lpm_per_mpa = 0.0
[[element]]
id = "orifice"
kind = "throttle"
a = "p1"
b = "tank"
diameter_mm = 1.0
"#);
    let [pump, orifice] = sim.energy_j() else {
        panic!("two elements")
    };
    let p = *col(&sim, "p_p1_mpa").last().expect("samples");
    let stored = 0.05e-3 * p * p / (2.0 * 1740e6);
    assert!(*pump < 0.0, "the pump delivers: {pump} J");
    assert!(
        (-pump - orifice - stored).abs() < 1e-3 * -pump,
        "delivered {} J, heat {orifice} J, stored {stored} J",
        -pump
    );
    let q = 10e-3 / 60.0;
    assert!(
        rel(*orifice, p * q * 1.0) < 0.05,
        "{orifice} J against {} J",
        p * q
    );
}
