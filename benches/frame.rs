//! The explorer's own cost per frame, independent of the renderer, `cargo bench --bench frame`:
//! one UI pass of the whole window and its tessellation into triangles, at 1400 × 900 points, as
//! the window on a software renderer runs it (see `window_context`),
//! in Live mode at 1× on `paper-160-operating` with a full window of data (target: under
//! 4 ms), and in Transient with three pinned runs. Each case prints its triangle count, what a
//! software renderer pays for.

use criterion::{Criterion, criterion_group, criterion_main};
use eframe::egui::{self, epaint::Primitive};
use hydrodrive::app::ExplorerApp;
use hydrodrive::app::engine::RunMode;
use hydrodrive_core::params::PresetSource;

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

/// A context as the window on a software renderer has it: the plots hand their images to the
/// window's pipeline (BGRA paint callbacks; the copy to the GPU is the renderer's, outside the
/// frame as the vertex buffers' upload is), and the look is the software renderer's.
fn window_context() -> egui::Context {
    let ctx = egui::Context::default();
    hydrodrive::app::canvas::GpuCanvas::assume_installed(&ctx);
    hydrodrive::app::software_renderer_style(&ctx);
    ctx
}

fn explorer_frame(c: &mut Criterion) {
    let params = PresetSource::find("paper-160-operating")
        .and_then(|s| s.resolve(&[]))
        .expect("the shipped preset resolves");
    let mut group = c.benchmark_group("explorer frame 1400x900");

    // Live at 1×: 1/60 s of simulated time per frame; six seconds fill the live window. The
    // plots hand their images over as in the window (see `window_context`).
    let ctx = window_context();
    let mut live = ExplorerApp::new_inline(params.clone(), RunMode::Live, 1.0 / 60.0);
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
    let mut transient = ExplorerApp::new_inline(params, RunMode::Transient, 1.0 / 60.0);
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
    group.finish();
}

criterion_group!(benches, explorer_frame);
criterion_main!(benches);
