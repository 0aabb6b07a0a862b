//! The line's wave processes against theory: its period between a constant-pressure end and
//! a closed one (4L/c) and between two closed ends (2L/c), with c = √(E/ρ), and Joukowsky's
//! surge ρ·c·Δv for a closure faster than 2L/c.

use super::{at, col, mean, rel, run};

/// An air-free oil of constant modulus (E = B = 1740 MPa) and low viscosity, so that the
/// wave speed is one number, c = √(E/ρ) = 1414 m/s, and friction hardly damps the waves.
const FLUID: &str = r#"
[fluid]
air_content_pct = 0.0
modulus_slope = 0.0
viscosity_mm2_s = 1.0
"#;

fn wave_speed() -> f64 {
    (1740e6f64 / 870.0).sqrt()
}

/// The times at which `x` crosses `level` upwards, interpolated between samples.
fn upward_crossings(t: &[f64], x: &[f64], level: f64) -> Vec<f64> {
    (1..x.len())
        .filter(|&i| x[i - 1] < level && x[i] >= level)
        .map(|i| t[i - 1] + (level - x[i - 1]) / (x[i] - x[i - 1]) * (t[i] - t[i - 1]))
        .collect()
}

fn period(t: &[f64], x: &[f64], level: f64) -> f64 {
    let c = upward_crossings(t, x, level);
    assert!(c.len() >= 4, "{} crossings", c.len());
    (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64
}

/// A line from a reservoir at 10 MPa to a closed end at 0, let go: the closed end's pressure
/// rings about the reservoir's at the quarter-wave period 4L/c (within 0.5 %).
#[test]
fn a_line_from_a_reservoir_to_a_closed_end_rings_at_4l_over_c() {
    let sim = run(&format!(
        r#"
[run]
t_end_s = 1.5
sample_interval_s = 1e-4
{FLUID}
[[node]]
name = "supply"
volume_l = 1000000.0
p0_mpa = 10.0
[[node]]
name = "end"
volume_l = 0.0
[[element]]
id = "pipe"
kind = "line"
a = "supply"
b = "end"
length_m = 100.0
diameter_mm = 20.0
segments = 20
"#
    ));
    let got = period(&sim.trace().t_s, col(&sim, "p_end_mpa"), 10e6);
    let want = 4.0 * 100.0 / wave_speed();
    assert!(
        rel(got, want) < 5e-3,
        "period {got} s against 4L/c = {want} s"
    );
}

/// The same line between two closed ends, one at 10 MPa and one at 0: the oil sloshes from
/// end to end at the half-wave period 2L/c (within 0.5 %).
#[test]
fn a_line_between_two_closed_ends_rings_at_2l_over_c() {
    let sim = run(&format!(
        r#"
[run]
t_end_s = 1.0
sample_interval_s = 1e-4
{FLUID}
[[node]]
name = "left"
volume_l = 0.0
p0_mpa = 10.0
[[node]]
name = "right"
volume_l = 0.0
[[element]]
id = "pipe"
kind = "line"
a = "left"
b = "right"
length_m = 100.0
diameter_mm = 20.0
segments = 20
"#
    ));
    let got = period(&sim.trace().t_s, col(&sim, "p_right_mpa"), 5e6);
    let want = 2.0 * 100.0 / wave_speed();
    assert!(
        rel(got, want) < 5e-3,
        "period {got} s against 2L/c = {want} s"
    );
}

/// A valve at the end of a line from a reservoir shuts in 1 ms, far less than 2L/c = 141 ms:
/// the pressure at the valve rises by Joukowsky's ρ·c·v0 (within 3 %), and holds until the
/// wave reflected at the reservoir comes back.
#[test]
fn a_fast_closure_raises_the_pressure_by_joukowskys_rho_c_v() {
    let closing = 1.5;
    let sim = run(&format!(
        r#"
[run]
t_end_s = 1.6
sample_interval_s = 1e-4
{FLUID}
[[node]]
name = "supply"
volume_l = 1000000.0
p0_mpa = 10.0
[[element]]
id = "pipe"
kind = "line"
a = "supply"
b = "end"
length_m = 100.0
diameter_mm = 25.0
segments = 20
[[element]]
id = "valve"
kind = "distributor"
p = "end"
t = "tank"
a = "tank"
b = "tank"
spool_diameter_mm = 5.0
stroke_mm = 1.0
overlap_mm = 0.1
position_from = 1.0
position_to = 0.0
switch_at_s = {closing}
switch_time_s = 0.001
"#
    ));
    let area = std::f64::consts::PI * 0.025 * 0.025 / 4.0;
    let v0 = mean(&sim, "q_pipe_b_lpm", closing - 0.02, closing) / area;
    let before = mean(&sim, "p_end_mpa", closing - 0.02, closing);
    let after = mean(&sim, "p_end_mpa", closing + 0.006, closing + 0.05);
    let joukowsky = 870.0 * wave_speed() * v0;
    assert!(v0 > 1.0, "v0 = {v0} m/s");
    assert!(
        rel(after - before, joukowsky) < 0.03,
        "surge {} MPa against ρ·c·v0 = {} MPa",
        (after - before) * 1e-6,
        joukowsky * 1e-6
    );
    // The valve's end is shut: no flow leaves the line there any more.
    let i = at(&sim, closing + 0.01);
    assert!(col(&sim, "q_valve_p_lpm")[i] == 0.0);
}
