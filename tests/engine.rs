//! Long live runs: the explorer's engine, in live mode at full speed, for an hour of simulated
//! time. Memory stays bounded by the stated rule (the live trace keeps the last
//! `LIVE_WINDOW_S` = 20 s: past twice that, the oldest samples are dropped down to one window),
//! the steady values do not drift, and the volume books still close.
//!
//! The hour under the operating conditions (feed ripple and load law on) takes about 10 s in a
//! release build and minutes in a debug one, so `cargo test` runs ten minutes of it and the
//! whole hour is one command:
//!
//! ```text
//! cargo test --release --test engine -- --ignored
//! ```

use hydrodrive::app::engine::{Command, Engine, LIVE_WINDOW_S, MAX_CHUNK_S, Rate, RunMode};
use hydrodrive_core::params::{Params, PresetSource};
use hydrodrive_core::trace::Trace;

fn preset(name: &str) -> Params {
    PresetSource::find(name)
        .expect("ships")
        .resolve(&[])
        .expect("valid")
}

/// Mean and half of max − min of p1 [MPa], n2 [rpm] and M2 [N·m] over a window.
type WindowStats = [(f64, f64); 3];

/// [`WindowStats`] over a trace's rows from `from_s`.
fn stats(tr: &Trace, from_s: f64) -> WindowStats {
    let rows: Vec<usize> = (0..tr.len()).filter(|&i| tr.t_s[i] >= from_s).collect();
    let of = |f: &dyn Fn(usize) -> f64| {
        let v: Vec<f64> = rows.iter().map(|&i| f(i)).collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                (l.min(*x), h.max(*x))
            });
        (mean, 0.5 * (hi - lo))
    };
    [
        of(&|i| tr.p1_pa[i] * 1e-6),
        of(&|i| tr.n2_rpm(i)),
        of(&|i| tr.m2_nm[i]),
    ]
}

/// Runs `name` live at full speed to `t_end_s`, checking the memory bound on the way; returns
/// the steady statistics of the first full window after the start-up and of the last one.
fn live_run(name: &str, t_end_s: f64) -> (WindowStats, WindowStats) {
    let p = preset(name);
    let dt = p.run.sample_interval_s;
    let window_rows = (LIVE_WINDOW_S / dt).ceil() as usize;
    let mut engine = Engine::new(p, RunMode::Live).expect("valid");
    let mut out = Vec::new();
    engine.handle(Command::SetRate(Rate::AsFastAsPossible), &mut out);
    let (mut early, mut heap_max, mut rows_max) = (None, 0usize, 0usize);
    // The worker's chunk at full speed.
    let chunk_s = MAX_CHUNK_S;
    while engine.simulation().t_s() < t_end_s - 1e-9 {
        out.clear();
        engine.advance(chunk_s.min(t_end_s - engine.simulation().t_s()), &mut out);
        let sim = engine.simulation();
        assert!(
            sim.trace().len() <= 2 * window_rows + 1,
            "the live trace keeps its bound"
        );
        heap_max = heap_max.max(sim.trace().heap_bytes());
        rows_max = rows_max.max(sim.trace().len());
        // The first window wholly after the start-up: t in [5, 25] s.
        if early.is_none() && sim.t_s() >= 25.0 {
            early = Some(stats(sim.trace(), 5.0));
        }
    }
    let sim = engine.simulation();
    assert!(
        sim.trace().t_s[0] >= t_end_s - 2.0 * LIVE_WINDOW_S,
        "old samples went"
    );
    assert!(
        heap_max <= 2 * (2 * window_rows + 1) * 10 * std::mem::size_of::<f64>(),
        "{name}: {heap_max} bytes held for {rows_max} rows"
    );
    let late = stats(sim.trace(), t_end_s - LIVE_WINDOW_S);
    let v = sim.ledger().volumes;
    assert!(
        v.residual_m3().abs() <= v.tolerance_m3,
        "{name}: after {t_end_s} s the volume books are off by {:.3e} m³ (tolerance {:.3e} m³)",
        v.residual_m3(),
        v.tolerance_m3
    );
    let Some(early) = early else {
        panic!("{name}: the run passed 25 s")
    };
    (early, late)
}

/// The late window's means within 0.1 % of the early window's, amplitudes within `amp_rel` of
/// the early ones (plus 1e-6 of the mean, for signals that barely ripple).
fn assert_no_drift(name: &str, early: WindowStats, late: WindowStats, amp_rel: f64) {
    for (label, (e, l)) in ["p1", "n2", "M2"].iter().zip(early.iter().zip(late.iter())) {
        assert!(
            (l.0 - e.0).abs() <= 1e-3 * e.0.abs(),
            "{name}: mean {label} drifted from {:.6} to {:.6}",
            e.0,
            l.0
        );
        assert!(
            (l.1 - e.1).abs() <= amp_rel * e.1 + 1e-6 * e.0.abs(),
            "{name}: {label} amplitude drifted from {:.6} to {:.6}",
            e.1,
            l.1
        );
    }
}

#[test]
fn an_hour_live_at_full_speed_stays_bounded_and_steady() {
    let (early, late) = live_run("paper-160-ideal", 3600.0);
    assert_no_drift("paper-160-ideal", early, late, 1e-3);
}

#[test]
fn ten_minutes_under_operating_conditions_do_not_drift() {
    let (early, late) = live_run("paper-160-operating", 600.0);
    assert_no_drift("paper-160-operating", early, late, 1e-3);
}

#[test]
#[ignore = "an hour under ripple: about 10 s in release, minutes in debug; run with --ignored"]
fn an_hour_under_operating_conditions_does_not_drift() {
    let (early, late) = live_run("paper-160-operating", 3600.0);
    assert_no_drift("paper-160-operating", early, late, 1e-3);
}

/// `run --change T:KEY=VALUE` is the live engine's knob turned at T: the same steps, the same
/// numbers (the FMU's input step is checked against it by `tests/fmu/check_fmu.py`).
#[test]
fn a_change_at_an_instant_is_the_live_engines_knob_turned_then() {
    let p = preset("paper-160-ideal");
    let mut engine = Engine::new(p.clone(), RunMode::Live).expect("valid");
    let mut out = Vec::new();
    engine.handle(Command::Step(1.0), &mut out);
    let mut heavier = p;
    heavier.load.torque_nm = 500.0;
    engine.handle(Command::SetParams(Box::new(heavier)), &mut out);
    engine.handle(Command::Step(0.5), &mut out);
    let live = engine.simulation().trace();

    let dir = std::env::temp_dir().join(format!("hydrodrive-change-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temp dir");
    let csv = dir.join("change.csv");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_hydrodrive"))
        .args(["run", "--change", "1.0:load.torque_nm=500", "--csv"])
        .arg(&csv)
        .output()
        .expect("runs");
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let text = std::fs::read_to_string(&csv).expect("written");
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().expect("a number")).collect())
        .collect();
    assert_eq!(rows.len(), live.len(), "the same samples");
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row[0].to_bits(), live.t_s[i].to_bits(), "t at row {i}");
        assert_eq!(row[2].to_bits(), live.m2_nm[i].to_bits(), "M2 at row {i}");
        assert_eq!(row[3].to_bits(), live.n2_rpm(i).to_bits(), "n2 at row {i}");
    }
    let last = rows.last().expect("rows");
    assert!(last[2] > 450.0, "M2 carries the heavier load: {}", last[2]);
    let _ = std::fs::remove_dir_all(&dir);
}
