//! End-to-end solver benchmarks: a whole start-up of the paper presets, as `hydrodrive run`
//! does it (validation, solve, sampling into the trace), at the shipped tolerance and one
//! decade looser. `cargo bench --bench solver`.

use criterion::{Criterion, criterion_group, criterion_main};
use hydrodrive::params::PresetSource;
use hydrodrive::sim::Simulation;
use std::hint::black_box;

fn start_up(c: &mut Criterion) {
    let mut group = c.benchmark_group("start-up 1.5 s");
    for preset in [
        "paper-160-ideal",
        "paper-160-operating",
        "paper-630-ideal",
        "paper-630-operating",
    ] {
        for rtol in [1e-6, 1e-5] {
            let params = PresetSource::find(preset)
                .and_then(|s| s.resolve(&[format!("run.rel_tol={rtol}")]))
                .expect("shipped presets resolve");
            group.bench_function(format!("{preset} rtol={rtol:e}"), |b| {
                b.iter(|| Simulation::run(black_box(params.clone())).expect("runs"))
            });
        }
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

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = start_up, live_frame, recording
}
criterion_main!(benches);
