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

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = start_up, live_frame
}
criterion_main!(benches);
