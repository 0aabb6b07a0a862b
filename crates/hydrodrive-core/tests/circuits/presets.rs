//! Circuit presets: the shipped ones load, run, write themselves back and read back to the
//! same run, quote what their runs give; bad circuits are refused naming the element.

use super::{at, circuit, col, mean, rel, run_shipped};
use hydrodrive_core::circuit::sim::CircuitSimulation;
use hydrodrive_core::circuit::{Circuit, CircuitPreset, SHIPPED_CIRCUITS};
use hydrodrive_core::params::{Params, ParamsError, PresetSource};
use hydrodrive_core::sim::Simulation;

#[test]
fn every_shipped_circuit_round_trips_through_its_toml_to_the_same_run() {
    for (name, text) in SHIPPED_CIRCUITS {
        let preset = CircuitPreset::parse(name, text).expect("parses");
        assert_eq!(&preset.name, name);
        let back = CircuitPreset::parse("written", &preset.to_toml()).expect("reads back");
        assert_eq!(back, preset, "{name}");
        let a =
            CircuitSimulation::run(Circuit::build(&preset, name).expect("builds")).expect("runs");
        let b = CircuitSimulation::run(Circuit::build(&back, name).expect("builds")).expect("runs");
        assert_eq!(a.trace(), b.trace(), "{name}");
    }
}

#[test]
fn every_shipped_circuit_has_a_lesson_with_its_parts() {
    for (name, text) in SHIPPED_CIRCUITS {
        let p = CircuitPreset::parse(name, text).expect("parses");
        for part in [
            "## ",
            "**Look at**",
            "**Try**",
            "**What happens, and why.**",
        ] {
            assert!(p.lesson.contains(part), "{name} lacks {part}");
        }
    }
}

#[test]
fn the_drive_paths_refuse_a_circuit_with_one_message() {
    let e = PresetSource::find("circuit-cylinder")
        .and_then(|s| s.resolve(&[]))
        .expect_err("not a drive");
    assert!(matches!(e, ParamsError::IsCircuit { .. }));
    assert!(e.to_string().contains("circuit of elements"), "{e}");
}

/// The water-hammer lesson: the surge at the valve about 7 MPa, between Joukowsky's ρ·c·Δv
/// (6.6 MPa) and that plus the line's friction drop; c ≈ 1.44 km/s, 5.3 m/s, 2L/c ≈ 55 ms; the
/// wave at the pump after L/c and back at the valve after 2L/c; once the relief valve holds p1,
/// a ringing at 1/(4L/c) (about 9 Hz) with c at the pressure then, not at 1/(2L/c).
#[test]
fn water_hammer_lesson_quotes_its_run() {
    let sim = run_shipped("circuit-water-hammer", &[]);
    let before = mean(&sim, "p_p2_mpa", 0.99, 1.0);
    let friction = mean(&sim, "p_p1_mpa", 0.99, 1.0) - before;
    let surge = mean(&sim, "p_p2_mpa", 1.006, 1.03) - before;
    let v = mean(&sim, "q_pipe_b_lpm", 0.99, 1.0) / (std::f64::consts::PI * 1e-4);
    assert!(rel(v, 5.3) < 0.02, "{v} m/s");
    let fluid = &sim.circuit().fluid;
    let c = (fluid.bulk_modulus_pa(10e6) / fluid.density_kg_m3).sqrt();
    assert!(rel(c, 1440.0) < 0.01, "c {c}");
    let joukowsky = fluid.density_kg_m3 * c * v;
    assert!(rel(joukowsky, 6.6e6) < 0.02, "{joukowsky}");
    assert!(rel(surge, 7e6) < 0.05, "surge {} MPa", surge * 1e-6);
    assert!(
        surge > joukowsky && surge < joukowsky + friction,
        "{surge} {joukowsky} {friction}"
    );
    assert!(rel(2.0 * 40.0 / c, 0.055) < 0.02);
    // The front reaches the pump after L/c (1.028 s) and is back at the valve after 2L/c.
    let (p1_before, p2_first) = (
        mean(&sim, "p_p1_mpa", 0.99, 1.0),
        mean(&sim, "p_p2_mpa", 1.01, 1.05),
    );
    assert!(mean(&sim, "p_p1_mpa", 1.005, 1.025) - p1_before < 0.2e6);
    assert!(mean(&sim, "p_p1_mpa", 1.035, 1.05) - p1_before > 5e6);
    assert!(mean(&sim, "p_p2_mpa", 1.06, 1.07) - p2_first > 5e6);
    let relief_opens = sim
        .mode_changes()
        .iter()
        .filter(|m| sim.circuit().elements[m.element].id == "relief" && m.what == "open")
        .map(|m| m.t_s)
        .find(|t| *t > 1.0)
        .expect("the relief valve opens after the closure");
    assert!((relief_opens - 1.09).abs() < 0.01, "{relief_opens}");
    // The ringing after it: the strongest line of p2's spectrum from 1.15 s on, against the
    // quarter-wave frequency at the mean pressure of the line then (a constant-pressure end and
    // a closed one) and the half-wave one (two closed ends). The relief valve is a constant
    // pressure end only as far as its spool follows and its pressure-flow slope allows, which
    // shifts the reflection's phase: the line is 10 % below c/4L, and half of c/2L.
    let (i0, t) = (at(&sim, 1.15), &sim.trace().t_s);
    let p2 = &col(&sim, "p_p2_mpa")[i0..];
    let p_mean = p2.iter().sum::<f64>() / p2.len() as f64;
    let c_then = (fluid.bulk_modulus_pa(p_mean) / fluid.density_kg_m3).sqrt();
    let quarter_wave_hz = c_then / (4.0 * 40.0);
    let n = p2.len() as f64;
    let power = |f_hz: f64| {
        let (mut re, mut im) = (0.0, 0.0);
        for (k, (p, t)) in p2.iter().zip(&t[i0..]).enumerate() {
            let hann = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / (n - 1.0)).cos();
            let (s, c) = (2.0 * std::f64::consts::PI * f_hz * t).sin_cos();
            re += hann * (p - p_mean) * c;
            im += hann * (p - p_mean) * s;
        }
        re * re + im * im
    };
    let strongest = (40..=600)
        .map(|k| f64::from(k) * 0.05)
        .max_by(|a, b| power(*a).total_cmp(&power(*b)))
        .expect("a range of frequencies");
    assert!(
        rel(strongest, quarter_wave_hz) < 0.12 && rel(strongest, 2.0 * quarter_wave_hz) > 0.4,
        "rings at {strongest} Hz, 1/(4L/c) = {quarter_wave_hz} Hz"
    );
    assert!(rel(strongest, 9.0) < 0.05, "{strongest} Hz");
    assert!(
        sim.mode_changes()
            .iter()
            .any(|m| sim.circuit().elements[m.element].id == "relief"
                && m.what == "open"
                && m.t_s > 1.0)
    );
}

/// The cylinder lesson: about 6.3 MPa to lift, about 0.16 m/s, the top stop near 2.1 s, the
/// relief valve's setting about 16.6 MPa.
#[test]
fn cylinder_lesson_quotes_its_run() {
    let sim = run_shipped("circuit-cylinder", &[]);
    let p = mean(&sim, "p_pa_mpa", 1.0, 2.0);
    assert!(rel(p, 6.3e6) < 0.05, "{p}");
    let v = mean(&sim, "v_lift_m_s", 1.0, 2.0);
    assert!(rel(v, 0.16) < 0.03, "{v}");
    let top = sim
        .mode_changes()
        .iter()
        .find(|m| m.what == "at the top stop")
        .expect("reaches the top");
    assert!((top.t_s - 2.1).abs() < 0.05, "{}", top.t_s);
    let setting = mean(&sim, "p_p1_mpa", 2.6, 3.0);
    assert!(rel(setting, 16.6e6) < 0.01, "{setting}");
    let relieved = mean(&sim, "q_relief_lpm", 2.6, 3.0);
    assert!(rel(relieved, mean(&sim, "q_pump_lpm", 2.6, 3.0)) < 0.01);
}

/// The meter-in lesson: about 11 l/min through the throttle, 0.06 m/s, 8 l/min over the relief
/// valve at about 16.2 MPa; on the way back the rod side near vacuum.
#[test]
fn meter_in_lesson_quotes_its_run() {
    let sim = run_shipped("circuit-meter-in", &[]);
    let q = mean(&sim, "q_meter_lpm", 1.0, 2.0) * 60e3;
    assert!(rel(q, 11.0) < 0.05, "{q} l/min");
    let v = mean(&sim, "v_ram_m_s", 1.0, 2.0);
    assert!(rel(v, 0.06) < 0.05, "{v}");
    let relieved = mean(&sim, "q_relief_lpm", 1.0, 2.0) * 60e3;
    assert!(rel(relieved, 8.0) < 0.05, "{relieved}");
    let setting = mean(&sim, "p_p1_mpa", 1.0, 2.0);
    assert!(rel(setting, 16.2e6) < 0.01, "{setting}");
    let energy = |id: &str| {
        let i = sim.circuit().element(id).expect("an element");
        sim.energy_j()[i] * 1e-3
    };
    assert!(rel(-energy("pump"), 18.6) < 0.01, "{}", energy("pump"));
    assert!(rel(energy("relief"), 10.9) < 0.01, "{}", energy("relief"));
    assert!(rel(energy("meter"), 6.0) < 0.01, "{}", energy("meter"));
    assert!(energy("ram") < 1.0, "{}", energy("ram"));
    let pb = col(&sim, "p_pb_mpa")[at(&sim, 3.1)];
    assert!(pb < -0.05e6, "{pb}");
    assert!(sim.mode_changes().iter().any(|m| m.what == "fully open"));
}

fn refusal(text: &str) -> String {
    let e = circuit(text).expect_err("refused");
    let msg = e.to_string();
    assert!(!msg.contains('\n'), "one line: {msg}");
    msg
}

const PUMP: &str = r#"
[[element]]
id = "pump"
kind = "pump"
in = "tank"
out = "p1"
"#;

#[test]
fn bad_circuits_are_refused_naming_the_element_and_the_problem() {
    let msg = refusal(&format!(
        "{PUMP}\n[[element]]\nid = \"x\"\nkind = \"pipe\"\n"
    ));
    assert!(
        msg.contains("element 'x'") && msg.contains("unknown kind 'pipe'") && msg.contains("line"),
        "{msg}"
    );
    let msg = refusal(&format!(
        "{PUMP}\n[[element]]\nid = \"hose\"\nkind = \"line\"\na = \"p1\"\n"
    ));
    assert!(
        msg.contains("element 'hose'") && msg.contains("port 'b' is not connected"),
        "{msg}"
    );
    let msg = refusal(&format!(
        "{PUMP}\n[[element]]\nid = \"hose\"\nkind = \"line\"\na = \"p1\"\nb = \"p2\"\n"
    ));
    assert!(
        msg.contains("element 'hose'") && msg.contains("'p2'") && msg.contains("typo"),
        "{msg}"
    );
    let msg = refusal(&format!(
        "{PUMP}\n[[element]]\nid = \"pump\"\nkind = \"throttle\"\na = \"p1\"\nb = \"tank\"\n"
    ));
    assert!(
        msg.contains("element 'pump'") && msg.contains("two elements"),
        "{msg}"
    );
    let msg = refusal(&format!(
        "{PUMP}\n[[element]]\nid = \"t\"\nkind = \"throttle\"\na = \"p1\"\nb = \"tank\"\nlenght_m = 3\n"
    ));
    assert!(
        msg.contains("element 't'")
            && msg.contains("no parameter 'lenght_m'")
            && msg.contains("diameter_mm"),
        "{msg}"
    );
    let msg = refusal(&format!(
        "{PUMP}\n[[element]]\nid = \"t\"\nkind = \"throttle\"\na = \"p1\"\nb = \"tank\"\ndiameter_mm = -1\n"
    ));
    assert!(
        msg.contains("t.diameter_mm = -1 mm is out of range"),
        "{msg}"
    );
    let msg = refusal(
        "[[element]]\nid = \"t\"\nkind = \"throttle\"\na = \"p1\"\nb = \"tank\"\n[[node]]\nname = \"p1\"\n",
    );
    assert!(msg.contains("no pressure source"), "{msg}");
    let msg = refusal(&format!(
        "{PUMP}\n[[element]]\nid = \"v\"\nkind = \"distributor\"\np = \"p1\"\nt = \"tank\"\na = \"tank\"\nb = \"tank\"\nstroke_mm = 1\noverlap_mm = 2\n"
    ));
    assert!(
        msg.contains("element 'v'") && msg.contains("overlap must be less than the stroke"),
        "{msg}"
    );
    // A declared node with a volume is a legal dead end.
    assert!(
        circuit(&format!(
            "{PUMP}\n[[node]]\nname = \"p1\"\nvolume_l = 1.0\n"
        ))
        .is_ok()
    );
}

#[test]
fn overrides_reach_every_element_key_and_are_checked() {
    let src = PresetSource::find("circuit-water-hammer").expect("ships");
    let set = |k: &str, v: &str| src.resolve_circuit(&[(k.to_owned(), v.to_owned())]);
    let p = set("pipe.length_m", "20").expect("valid");
    assert_eq!(p.value("pipe.length_m"), Some(20.0));
    assert_eq!(
        set("valve.centre", "tandem").expect("valid").elements[3].words[0],
        "tandem"
    );
    let e = set("valve.centre", "sideways").expect_err("no such centre");
    assert!(e.to_string().contains("closed, open, tandem"), "{e}");
    assert_eq!(e.key(), Some("valve.centre"));
    let e = set("pipe.length_m", "-2").expect_err("out of range");
    assert_eq!(e.key(), Some("pipe.length_m"));
    assert!(set("fluid.viscosity_mm2_s", "32").is_ok());
    assert!(set("node.p1.volume_l", "2").is_ok());
    let e = set("node.p9.volume_l", "2").expect_err("no such node");
    assert!(e.to_string().contains("p9"), "{e}");
}

/// One ripple period of the paper's pump (125 rad/s).
const RIPPLE_S: f64 = std::f64::consts::TAU / 125.0;

/// The mean over ripple periods in `[t0, t1]` of each period's peak-to-peak of `p`.
fn ripple(t: &[f64], p: &[f64], t0: f64, t1: f64) -> f64 {
    let periods = ((t1 - t0) / RIPPLE_S).floor() as usize;
    let swing = |a: f64| {
        let (lo, hi) = t
            .iter()
            .zip(p)
            .filter(|(t, _)| **t >= a && **t < a + RIPPLE_S)
            .fold((f64::MAX, f64::MIN), |(lo, hi), (_, p)| {
                (lo.min(*p), hi.max(*p))
            });
        hi - lo
    };
    (0..periods)
        .map(|k| swing(t0 + k as f64 * RIPPLE_S))
        .sum::<f64>()
        / periods as f64
}

/// The first time `w` reaches `level`.
fn reaches(t: &[f64], w: &[f64], level: f64) -> f64 {
    t[w.iter().position(|w| *w >= level).expect("reaches")]
}

/// The time and value of the extreme of `w` in `[t0, t1]`, the largest if `max`.
fn extreme(t: &[f64], w: &[f64], t0: f64, t1: f64, max: bool) -> (f64, f64) {
    let sign = if max { 1.0 } else { -1.0 };
    let (t, w) = t
        .iter()
        .zip(w)
        .filter(|(t, _)| **t >= t0 && **t <= t1)
        .fold((0.0, f64::MIN), |best, (t, w)| {
            if sign * w > best.1 {
                (*t, sign * w)
            } else {
                best
            }
        });
    (t, sign * w)
}

/// The accumulator lesson: the ripple from about 25 MPa to under 1, the start-up's peak from 92
/// to about 31 MPa, half speed at 0.44 s against 0.37 s, the overshoot to about 68 rad/s at
/// 1.2 s, the swing at D/(2π·√(J·C)) (about 0.7 Hz, the oil's own about 6 Hz, the gas's
/// compliance about 9 cm³/MPa and nearly seventy times the oil's), the accumulator empty at 1.53 s; and
/// what its Try list says.
#[test]
fn accumulator_lesson_quotes_its_run() {
    let sim = run_shipped("circuit-accumulator", &[]);
    let mut params = Params::shipped("paper-160-operating")
        .expect("ships")
        .expect("valid");
    params.run.t_end_s = 3.0;
    let drive = Simulation::run(params).expect("runs");
    let d = drive.trace();
    let t = &sim.trace().t_s;
    let (p, w) = (col(&sim, "p_p1_mpa"), col(&sim, "n_motor_rpm"));

    let theirs = ripple(&d.t_s, &d.p1_pa, 2.0, 3.0);
    let ours = ripple(t, p, 2.0, 3.0);
    assert!(rel(theirs, 25e6) < 0.05, "drive's ripple {theirs}");
    assert!(ours < 1e6, "ripple {ours}");
    let peak = sim.peaks()[0].1;
    assert!(rel(peak, 31e6) < 0.02, "peak {peak}");
    let relieving = mean(&sim, "p_p1_mpa", 0.3, 0.9);
    assert!(
        peak > relieving && peak < 1.2 * relieving,
        "{peak} {relieving}"
    );
    assert!(rel(drive.peak_p1().1, 92e6) < 0.01, "{:?}", drive.peak_p1());
    let half = reaches(t, w, 30.0);
    let theirs_half = reaches(&d.t_s, &d.omega2_rad_s, 30.0);
    assert!((half - 0.44).abs() < 0.01 && (theirs_half - 0.37).abs() < 0.01);
    let (t_max, w_max) = extreme(t, w, 0.5, 2.0, true);
    assert!(
        rel(w_max, 68.0) < 0.01 && (t_max - 1.2).abs() < 0.05,
        "{w_max} at {t_max}"
    );
    let (t_min, _) = extreme(t, w, t_max, 3.0, false);
    let swing_hz = 0.5 / (t_min - t_max);

    // The swing against the oscillator of the gas's (and the oil's) compliance and the motor's
    // inertia seen from the line.
    let c = sim.circuit();
    let p_mean = mean(&sim, "p_p1_mpa", 1.0, 3.0);
    let (p0, v0, n) = (12e6, 0.25e-3, 1.4);
    let gas = v0 * (p0 / p_mean).powf(1.0 / n) / (n * p_mean);
    let oil_volume = 0.11e-3 + 51.9e-6 + 104e-6;
    let oil = oil_volume / c.fluid.bulk_modulus_pa(p_mean);
    let (d_rad, j) = (160e-6 / std::f64::consts::TAU, 3.6);
    let f = |compliance: f64| d_rad / (std::f64::consts::TAU * (j * compliance).sqrt());
    assert!(rel(gas * 1e12, 9.0) < 0.05, "{} cm³/MPa", gas * 1e12);
    assert!(rel(gas / oil, 67.0) < 0.05, "{}", gas / oil);
    assert!(rel(f(gas + oil), 0.7) < 0.05, "{} Hz", f(gas + oil));
    assert!(rel(f(oil), 5.7) < 0.05, "{} Hz", f(oil));
    assert!(rel(swing_hz, f(gas + oil)) < 0.15, "swing {swing_hz} Hz");

    let empties: Vec<f64> = sim
        .mode_changes()
        .iter()
        .filter(|m| c.elements[m.element].id == "acc" && m.what == "empty")
        .map(|m| m.t_s)
        .collect();
    assert!((empties[0] - 1.53).abs() < 0.005, "{empties:?}");
    assert!(empties.iter().all(|t| *t < 1.65), "{empties:?}");

    // Try: a litre of gas swings slower and deeper; 8 MPa never empties; a 2 mm inlet lets
    // some of the ripple through.
    let big = run_shipped("circuit-accumulator", &[("acc.volume_l", "1")]);
    let (bt, bw) = (&big.trace().t_s, col(&big, "n_motor_rpm"));
    let (bt_max, bw_max) = extreme(bt, bw, 0.5, 2.5, true);
    let (bt_min, bw_min) = extreme(bt, bw, bt_max, 3.0, false);
    let (_, w_min) = extreme(t, w, t_max, 3.0, false);
    assert!(bt_min - bt_max > t_min - t_max, "{bt_max} {bt_min}");
    assert!(bw_max - bw_min > w_max - w_min, "{bw_max} {bw_min}");
    let low = run_shipped("circuit-accumulator", &[("acc.precharge_mpa", "8")]);
    assert!(
        !low.mode_changes().iter().any(|m| m.what == "empty"),
        "{:?}",
        low.mode_changes()
    );
    let narrow = run_shipped("circuit-accumulator", &[("acc.inlet_diameter_mm", "2")]);
    let through = ripple(&narrow.trace().t_s, col(&narrow, "p_p1_mpa"), 2.0, 3.0);
    assert!(through > 2.0 * ours && through < theirs, "{through}");
}
