//! The explorer's own cost per frame, independent of the renderer, `cargo bench --bench frame`:
//! one UI pass of the whole window and its tessellation into triangles, at 1400 × 900 points, as
//! the window on a software renderer runs it (see `window_context`),
//! in Live mode at 1× on `paper-160-operating` with a full window of data (target: under
//! 4 ms), and in Transient with three pinned runs, idle and while a sweep runs in the
//! background (on rayon's global pool, and as the explorer's jobs run). Each case prints its
//! triangle count, what a software renderer pays for.

use criterion::{Criterion, criterion_group, criterion_main};
use eframe::egui::{self, epaint::Primitive};
use hydrodrive::app::ExplorerApp;
use hydrodrive::app::canvas::RenderPath;
use hydrodrive::app::engine::RunMode;
use hydrodrive_core::params::PresetSource;
use hydrodrive_core::summary::Summary;
use rayon::prelude::*;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// The default window of a fresh profile, in points.
const WINDOW: egui::Vec2 = egui::vec2(1400.0, 900.0);

fn input() -> egui::RawInput {
    egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, WINDOW)),
        ..Default::default()
    }
}

/// One frame: the UI pass and the tessellation; returns the triangle count.
fn frame(ctx: &egui::Context, app: &mut ExplorerApp) -> usize {
    let out = ctx.run_ui(input(), |ui| app.explorer_ui(ui));
    ctx.tessellate(out.shapes, out.pixels_per_point)
        .iter()
        .map(|p| match &p.primitive {
            Primitive::Mesh(m) => m.indices.len() / 3,
            Primitive::Callback(_) => 0,
        })
        .sum()
}

/// A context as the window on a software renderer has it: the look is the software
/// renderer's; the app is made to hand the plots' images to the window's pipeline
/// ([`window_app`]).
fn window_context() -> egui::Context {
    let ctx = egui::Context::default();
    hydrodrive::app::software_renderer_style(&ctx);
    ctx
}

/// The explorer as the window on a software renderer draws it: the plots hand their images to
/// the window's pipeline (BGRA paint callbacks; the copy to the GPU is the renderer's, outside
/// the frame as the vertex buffers' upload is).
fn window_app(params: hydrodrive_core::params::Params, mode: RunMode) -> ExplorerApp {
    ExplorerApp::new_inline(params, mode, 1.0 / 60.0).with_render_path(RenderPath::Canvas)
}

fn explorer_frame(c: &mut Criterion) {
    let params = PresetSource::find("paper-160-operating")
        .and_then(|s| s.resolve(&[]))
        .expect("the shipped preset resolves");
    let mut group = c.benchmark_group("explorer frame 1400x900");

    // Live at 1×: 1/60 s of simulated time per frame; six seconds fill the live window. The
    // plots hand their images over as in the window (see `window_context`).
    let ctx = window_context();
    let mut live = window_app(params.clone(), RunMode::Live);
    for _ in 0..360 {
        frame(&ctx, &mut live);
    }
    eprintln!(
        "live, full window: {} triangles per frame",
        frame(&ctx, &mut live)
    );
    group.bench_function("live 1x, full window", |b| {
        b.iter(|| frame(&ctx, &mut live))
    });

    // Transient with three pins: the view a knob drag redraws.
    let ctx = window_context();
    let mut transient = window_app(params, RunMode::Transient);
    for _ in 0..3 {
        for _ in 0..5 {
            frame(&ctx, &mut transient);
        }
        transient.pin_current();
    }
    for _ in 0..5 {
        frame(&ctx, &mut transient);
    }
    eprintln!(
        "transient, three pins: {} triangles per frame",
        frame(&ctx, &mut transient)
    );
    group.bench_function("transient, three pins", |b| {
        b.iter(|| frame(&ctx, &mut transient))
    });

    // The same frame while a sweep runs without end in the background: on rayon's global pool,
    // which the plots draw on (as the explorer's jobs ran before they had a pool of their own),
    // and as the explorer's jobs run now (`job::Job`: their own pool, at the least priority).
    // Each case counts the runs the sweep makes, for what giving way to the frames costs it.
    let runs_made = Arc::new(AtomicUsize::new(0));
    let sweep = |stop: &AtomicBool, made: &AtomicUsize| {
        let base = PresetSource::find("paper-160-ideal")
            .and_then(|s| s.resolve(&[]))
            .expect("ships");
        while !stop.load(Ordering::Relaxed) {
            let runs: Vec<_> = (0..16)
                .into_par_iter()
                .map(|k| {
                    let mut p = base.clone();
                    p.fluid.air_content_pct = 0.5 + 0.25 * f64::from(k);
                    Summary::run(p).ok()
                })
                .collect();
            made.fetch_add(runs.len(), Ordering::Relaxed);
            std::hint::black_box(runs);
        }
    };
    let rate = |made: &AtomicUsize, since: std::time::Instant, what: &str| {
        let runs = made.swap(0, Ordering::Relaxed);
        eprintln!(
            "{what}: the sweep made {:.0} runs/s",
            runs as f64 / since.elapsed().as_secs_f64()
        );
    };
    let stop = Arc::new(AtomicBool::new(false));
    let background = {
        let (stop, made) = (Arc::clone(&stop), Arc::clone(&runs_made));
        std::thread::spawn(move || sweep(&stop, &made))
    };
    let since = std::time::Instant::now();
    group.bench_function("transient, three pins, a sweep on the global pool", |b| {
        b.iter(|| frame(&ctx, &mut transient))
    });
    rate(&runs_made, since, "on the global pool, beside the frames");
    stop.store(true, Ordering::Relaxed);
    let _ = background.join();
    let stop = Arc::new(AtomicBool::new(false));
    let job = {
        let (stop, made) = (Arc::clone(&stop), Arc::clone(&runs_made));
        hydrodrive::app::job::Job::spawn::<()>(move |_, _, _| sweep(&stop, &made))
    };
    let since = std::time::Instant::now();
    std::thread::sleep(std::time::Duration::from_secs(3));
    rate(&runs_made, since, "as the explorer's job, no frames");
    let since = std::time::Instant::now();
    group.bench_function(
        "transient, three pins, a sweep as the explorer's job",
        |b| b.iter(|| frame(&ctx, &mut transient)),
    );
    rate(
        &runs_made,
        since,
        "as the explorer's job, beside back-to-back frames",
    );
    stop.store(true, Ordering::Relaxed);
    let _ = job.join();
    group.finish();
}

criterion_group!(benches, explorer_frame);
criterion_main!(benches);
