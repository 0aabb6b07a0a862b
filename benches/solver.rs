//! End-to-end benchmarks, `cargo bench --bench solver`:
//! - a whole start-up of the paper presets, as `hydrodrive run` does it (validation, solve,
//!   sampling into the trace), at the shipped tolerance and one decade tighter;
//! - the explorer's frame budgets: a live frame (1/60 s of simulated time at 1×), and a transient
//!   recompute for every shipped preset together with the plot data the UI thread builds for the
//!   new run and three pinned runs (target: both inside one 16 ms frame);
//! - a sweep of the 7 PRG-22 sizes × 21 air contents (147 runs, target under 1 s on 2 cores);
//! - what a recording costs next to the solve;
//! - calibration: the full sensitivity table of `paper-160-ideal`, and a two-parameter fit of a
//!   1.5 s recording;
//! - the integrator's floor: the step counts of the two paper-160 start-ups at the shipped
//!   tolerance, taken on a model that costs nothing (`hydrodrive_core::solver::floor`).

use criterion::{Criterion, criterion_group, criterion_main};
use hydrodrive_core::params::PresetSource;
use hydrodrive_core::sim::Simulation;
use std::hint::black_box;

fn start_up(c: &mut Criterion) {
    let mut group = c.benchmark_group("start-up 1.5 s");
    for preset in [
        "paper-160-ideal",
        "paper-160-operating",
        "paper-630-ideal",
        "paper-630-operating",
        "paper-160-pilot",
    ] {
        for rtol in [1e-6, 1e-5] {
            let params = PresetSource::find(preset)
                .and_then(|s| s.resolve(&[("run.rel_tol".to_owned(), rtol.to_string())]))
                .expect("shipped presets resolve");
            group.bench_function(format!("{preset} rtol={rtol:e}"), |b| {
                b.iter(|| Simulation::run(black_box(params.clone())).expect("runs"))
            });
        }
    }
    group.finish();
}

fn floor(c: &mut Criterion) {
    // What the integrator's own arithmetic costs for a start-up's step count: W, its LU, six
    // solves, the stage vectors, error norm, controller and event probes, with a free model.
    use hydrodrive_core::solver::floor;
    let mut group = c.benchmark_group("integrator floor");
    for preset in ["paper-160-ideal", "paper-160-operating"] {
        let params = PresetSource::find(preset)
            .and_then(|s| s.resolve(&[]))
            .expect("shipped presets resolve");
        let t_end = params.run.t_end_s;
        let rtol = params.run.rel_tol;
        let steps = Simulation::run(params).expect("runs").stats().steps;
        group.bench_function(format!("{preset}: {steps} steps"), |b| {
            b.iter(|| floor::run(black_box(steps), t_end, rtol).expect("runs"))
        });
    }
    group.finish();
}

fn live_frame(c: &mut Criterion) {
    // One frame of the live explorer at 1× real time: 1/60 s of simulated time, in steady
    // running under feed ripple (the hardest steady case).
    let params = PresetSource::find("paper-160-operating")
        .and_then(|s| s.resolve(&[]))
        .expect("resolves");
    let mut sim = Simulation::new(params).expect("valid");
    sim.step_to(1.0).expect("runs");
    c.bench_function("live frame 1/60 s (paper-160-operating, steady)", |b| {
        b.iter(|| {
            let t = sim.t_s() + 1.0 / 60.0;
            sim.step_to(black_box(t)).expect("runs");
        })
    });
}

fn transient_frame(c: &mut Criterion) {
    // After a slider move in transient mode: the whole start-up again (on the engine's thread)
    // and the plot data of that run and three pins for a 1000-pixel-wide plot (on the UI
    // thread), for every shipped preset.
    use hydrodrive::app::plots::{points, visible_rows};
    use hydrodrive_core::signals::Signal;
    let mut group = c.benchmark_group("transient frame");
    for (name, _) in hydrodrive_core::params::SHIPPED_PRESETS {
        let params = PresetSource::find(name)
            .and_then(|s| s.resolve(&[]))
            .expect("resolves");
        let pins: Vec<_> = ["paper-630-ideal", "paper-160-operating", "paper-160-pilot"]
            .iter()
            .map(|n| {
                let p = PresetSource::find(n)
                    .and_then(|s| s.resolve(&[]))
                    .expect("resolves");
                Simulation::run(p).expect("runs").trace().clone()
            })
            .collect();
        group.bench_function(format!("{name} + 3 pins"), |b| {
            b.iter(|| {
                let sim = Simulation::run(black_box(params.clone())).expect("runs");
                let mut n = 0;
                for tr in std::iter::once(sim.trace()).chain(pins.iter()) {
                    let rows = visible_rows(tr, None);
                    for s in Signal::ALL {
                        n += points(tr, s, rows.clone(), 2000).len();
                    }
                }
                black_box(n)
            })
        });
    }
    group.finish();
}

fn sweep(c: &mut Criterion) {
    // The 7 PRG-22 sizes × 21 air contents, on all cores, as `hydrodrive sweep` runs it.
    use hydrodrive_core::sweep::{Variation, plan, run};
    let vary = [
        Variation::parse(
            "preset=prg22-160,prg22-200,prg22-250,prg22-320,prg22-400,prg22-500,prg22-630",
        )
        .expect("parses"),
        Variation::parse("fluid.air_content_pct=0:20:21").expect("parses"),
    ];
    let base = PresetSource::find("paper-160-ideal").expect("ships");
    let planned = plan(&base, &[], &vary).expect("plans");
    assert_eq!(planned.len(), 147);
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    group.bench_function("7 sizes x 21 air contents (147 runs)", |b| {
        b.iter(|| run(black_box(planned.clone()), &|| {}))
    });
    group.finish();
}

fn recording(c: &mut Criterion) {
    // What a recording costs next to the solve it records: whole columns per signal.
    let params = PresetSource::find("paper-160-ideal")
        .and_then(|s| s.resolve(&[]))
        .expect("resolves");
    let sim = Simulation::run(params.clone()).expect("runs");
    let stages = sim.stages();
    let dir = std::env::temp_dir().join(format!("hydrodrive-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("run.rrd");
    let mut group = c.benchmark_group("recording paper-160-ideal");
    group.bench_function("solve", |b| {
        b.iter(|| Simulation::run(black_box(params.clone())).expect("runs"))
    });
    group.bench_function("write .rrd", |b| {
        b.iter(|| {
            let record = [hydrodrive::record::rerun::RunRecord {
                prefix: String::new(),
                trace: sim.trace(),
                stages: Some(&stages),
                params: sim.params(),
            }];
            hydrodrive::record::rerun::write_rrd(&path, "bench", &record).expect("writes")
        })
    });
    group.bench_function("write CSV", |b| {
        b.iter(|| {
            hydrodrive::record::write_atomically(&dir.join("run.csv"), |w| {
                hydrodrive::record::csv::write_trace(w, sim.trace(), &stages)
            })
            .expect("writes")
        })
    });
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

fn calibration(c: &mut Criterion) {
    use hydrodrive_core::fit::{FitOptions, Measured, fit, model_at};
    use hydrodrive_core::sensitivity::compute;
    use hydrodrive_core::signals::Signal;
    use std::sync::atomic::AtomicBool;
    let base = PresetSource::find("paper-160-ideal")
        .and_then(|s| s.resolve(&[]))
        .expect("resolves");
    let never = AtomicBool::new(false);
    let mut group = c.benchmark_group("calibration paper-160-ideal");
    group.sample_size(10);
    group.bench_function("sensitivity table (every parameter, 7 figures)", |b| {
        b.iter(|| compute(black_box(&base), &|_, _| {}, &never).expect("solves"))
    });
    // A recording of p1 and n2 every 2 ms over 1.5 s, made with two values changed.
    let truth = PresetSource::find("paper-160-ideal")
        .and_then(|s| {
            s.resolve(&[
                ("fluid.air_content_pct".into(), "1.5".into()),
                ("valve.damping_n_s_per_m".into(), "3500".into()),
            ])
        })
        .expect("resolves");
    let mut data = Measured {
        t_s: (0..=750).map(|i| f64::from(i) * 2e-3).collect(),
        columns: vec![(Signal::P1, Vec::new()), (Signal::N2, Vec::new())],
    };
    let clean = model_at(&truth, &data).expect("solves");
    for ((_, col), values) in data.columns.iter_mut().zip(clean) {
        *col = values;
    }
    let opts = FitOptions {
        free: vec![
            "fluid.air_content_pct".into(),
            "valve.damping_n_s_per_m".into(),
        ],
        sigma: vec![("p1_mpa".into(), 0.2), ("n2_rpm".into(), 1.0)],
        ..FitOptions::default()
    };
    group.bench_function("fit of 2 parameters to a 1.5 s recording (p1, n2)", |b| {
        b.iter(|| fit(black_box(&base), &data, &opts, &|_| {}, &never).expect("fits"))
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = start_up, floor, live_frame, transient_frame, sweep, recording, calibration
}
criterion_main!(benches);
