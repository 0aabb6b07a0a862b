//! The lessons shipped with presets: there are at least four, each says what to look
//! at, what to try and what happens and why, ties itself to the paper's figures — and the
//! numbers it quotes are what the model gives.

use hydrodrive_core::params::{Params, PresetSource, SHIPPED_PRESETS};
use hydrodrive_core::sim::Simulation;
use hydrodrive_core::summary::Summary;

fn run(name: &str, sets: &[&str]) -> Summary {
    Summary::of(&Simulation::run(crate::common::preset(name, sets)).expect("runs"))
}

fn near(got: f64, quoted: f64, rel: f64) -> bool {
    (got / quoted - 1.0).abs() <= rel
}

#[test]
fn four_lessons_ship_with_their_parts() {
    let lessons: Vec<Params> = SHIPPED_PRESETS
        .iter()
        .filter_map(|(n, _)| Params::shipped(n).and_then(Result::ok))
        .filter(|p| !p.lesson.is_empty())
        .collect();
    assert!(lessons.len() >= 4, "{} lessons", lessons.len());
    for p in &lessons {
        for part in [
            "## ",
            "**Look at**",
            "**Try**",
            "**What happens, and why.**",
        ] {
            assert!(p.lesson.contains(part), "{}: no '{part}'", p.name);
        }
        assert!(
            p.lesson.contains("Fig") || p.lesson.contains("eq."),
            "{}: tied to the paper",
            p.name
        );
        // Round trip through `presets show`'s TOML keeps the lesson.
        let back = PresetSource {
            label: "round trip".into(),
            text: p.to_toml(),
        }
        .resolve(&[])
        .expect("valid");
        assert_eq!(&back, p);
    }
}

#[test]
fn the_overshoot_lesson_quotes_the_model() {
    let base = run("lesson-overshoot-and-valve-lag", &[]);
    assert!(near(base.peak_p1_mpa, 86.0, 0.02) && near(base.peak_p1_time_s, 0.010, 0.05));
    let soft = run(
        "lesson-overshoot-and-valve-lag",
        &["valve.damping_n_s_per_m=500"],
    );
    assert!(near(soft.peak_p1_mpa, 47.0, 0.02) && near(soft.peak_p1_time_s, 0.006, 0.05));
    let stiff = run(
        "lesson-overshoot-and-valve-lag",
        &["valve.damping_n_s_per_m=10000"],
    );
    assert!(near(stiff.peak_p1_mpa, 138.0, 0.02) && near(stiff.peak_p1_time_s, 0.017, 0.05));
    let short = run(
        "lesson-overshoot-and-valve-lag",
        &["valve.overlap_mm=1", "valve.preload_mm=5.55"],
    );
    assert!((short.cracking_pressure_mpa - base.cracking_pressure_mpa).abs() < 0.01);
    assert!(near(short.peak_p1_mpa, 58.0, 0.02));
}

#[test]
fn the_air_lesson_quotes_the_model() {
    for (air, at_s) in [(0.0, 0.013), (0.925, 0.016), (5.0, 0.031), (15.0, 0.070)] {
        let set = format!("fluid.air_content_pct={air}");
        let s = run("lesson-air-and-stiffness", &[&set]);
        assert!(
            near(s.peak_p1_time_s, at_s, 0.05),
            "{air} %: peak at {}",
            s.peak_p1_time_s
        );
    }
    let dry = run("lesson-air-and-stiffness", &["fluid.air_content_pct=0"]);
    let foamy = run("lesson-air-and-stiffness", &["fluid.air_content_pct=15"]);
    let f = |s: &Summary| s.linearised.natural_frequency_hz.expect("a pair");
    assert!(near(f(&dry), 14.5, 0.01) && near(f(&foamy), 13.0, 0.01));
}

#[test]
fn the_stages_lesson_quotes_the_model() {
    let small = run("lesson-motor-size-and-stages", &[]);
    let large = run(
        "lesson-motor-size-and-stages",
        &[
            "motor.displacement_cm3=630",
            "motor.inactive_volume_cm3=189",
            "load.torque_nm=1430",
        ],
    );
    assert!(near(small.stages.t_close_s.expect("closes"), 0.85, 0.02));
    assert!(near(large.stages.t_close_s.expect("closes"), 0.057, 0.03));
    assert!(
        near(small.steady_n2_rpm.mean, 573.0, 0.01) && near(large.steady_n2_rpm.mean, 146.0, 0.01)
    );
    let share = |s: &Summary| s.energy_kj.valve_loss / s.energy_kj.pump;
    assert!(near(share(&small), 0.29, 0.04) && share(&large) < 0.025);
    assert!(near(
        large.linearised.natural_frequency_hz.expect("a pair"),
        14.0,
        0.05
    ));
}

#[test]
fn the_ripple_lesson_quotes_the_model() {
    let s = run("lesson-feed-ripple", &[]);
    assert!(near(s.steady_p1_mpa.amplitude, 13.6, 0.02));
    assert!(near(s.spectrum.p1_peak_hz.expect("a peak"), 40.0, 0.05));
    let none = run("lesson-feed-ripple", &["feed_ripple.depth=0"]);
    assert!(near(none.steady_p1_mpa.amplitude, 1.5, 0.05));
    let full = run("lesson-feed-ripple", &["feed_ripple.depth=1"]);
    assert!(near(full.steady_p1_mpa.amplitude, 33.0, 0.02));
    assert!(near(
        full.stages.t_close_s.expect("closes late"),
        1.48,
        0.02
    ));
    assert!(
        near(full.energy_kj.valve_loss, 26.0, 0.03) && near(s.energy_kj.valve_loss, 14.5, 0.03)
    );
}
