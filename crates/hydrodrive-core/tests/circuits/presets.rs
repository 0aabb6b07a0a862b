//! Circuit presets: the shipped ones load, run, write themselves back and read back to the
//! same run, quote what their runs give; bad circuits are refused naming the element.

use super::{at, circuit, col, mean, rel};
use hydrodrive_core::circuit::sim::CircuitSimulation;
use hydrodrive_core::circuit::{Circuit, CircuitPreset, SHIPPED_CIRCUITS};
use hydrodrive_core::params::{ParamsError, PresetSource};

fn shipped(name: &str) -> CircuitSimulation {
    let preset = PresetSource::find(name)
        .and_then(|s| s.resolve_circuit(&[]))
        .expect("ships");
    CircuitSimulation::run(Circuit::build(&preset, name).expect("builds")).expect("runs")
}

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
/// (6.6 MPa) and that plus the line's friction drop; c ≈ 1.44 km/s, 5.3 m/s, 2L/c ≈ 55 ms.
#[test]
fn water_hammer_lesson_quotes_its_run() {
    let sim = shipped("circuit-water-hammer");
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
    let sim = shipped("circuit-cylinder");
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
    let sim = shipped("circuit-meter-in");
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
