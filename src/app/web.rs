//! The explorer as a web page (wasm32): eframe's web runner on the page's `<canvas>`, started
//! when the module loads. `cargo xtask web` builds it and writes the page (`target/web/`).
//!
//! The page (`assets/web/index.html`) holds the canvas [`CANVAS_ID`] and a line [`LOADING_ID`] that
//! says it is loading; once the first frame is drawn the line goes, and the canvas carries the
//! time since the page was opened in `data-first-frame-ms` (what the browser test reads). If the
//! app cannot start, the line says why. Opened with `?probe` in its address, the page also
//! writes, each frame, where the widgets a test drives are and what it checks to the canvas's
//! `data-probe` attribute (`probe.rs`).

use super::ExplorerApp;
use super::engine::Backend;
use eframe::egui;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::wasm_bindgen;

/// The id of the `<canvas>` the app draws on.
pub const CANVAS_ID: &str = "hydrodrive";
/// The id of the page's loading line.
pub const LOADING_ID: &str = "loading";

/// Starts the explorer on the page's canvas; called by the JS glue once the module is loaded.
#[wasm_bindgen(start)]
pub fn start() {
    // Warnings and errors to the browser's console (a second call would fail: ignored).
    let _ = eframe::WebLogger::init(log::LevelFilter::Warn);
    let asks_probe = web_sys::window()
        .and_then(|w| w.location().search().ok())
        .is_some_and(|q| {
            q.trim_start_matches('?')
                .split('&')
                .any(|kv| kv == "probe" || kv.starts_with("probe="))
        });
    if asks_probe {
        super::probe::enable();
    }
    wasm_bindgen_futures::spawn_local(async {
        if let Err(why) = run().await {
            log::error!("hydrodrive: {why}");
            set_loading_text(&format!("hydrodrive could not start: {why}"));
        }
    });
}

/// Finds the canvas and runs the app on it.
async fn run() -> Result<(), String> {
    let document = web_sys::window()
        .and_then(|w| w.document())
        .ok_or("the page has no document")?;
    let canvas = document
        .get_element_by_id(CANVAS_ID)
        .ok_or_else(|| format!("the page has no element with id \"{CANVAS_ID}\""))?
        .dyn_into::<web_sys::HtmlCanvasElement>()
        .map_err(|_| format!("the element \"{CANVAS_ID}\" is not a <canvas>"))?;
    without_multisampling(&canvas);
    eframe::WebRunner::new()
        .start(
            canvas,
            eframe::WebOptions::default(),
            Box::new(|cc| {
                // The jobs' pump wakes the window when a job ends (`job.rs`).
                super::job::pump::wake(&cc.egui_ctx);
                Ok(Box::new(WebApp {
                    app: ExplorerApp::new(cc, None, false),
                    first_frame_marked: false,
                    frames: 0,
                }))
            }),
        )
        .await
        .map_err(|e| {
            e.as_string()
                .unwrap_or_else(|| format!("the web runner refused to start ({e:?})"))
        })
}

/// The explorer, and what the page learns of its first frame.
struct WebApp {
    app: ExplorerApp,
    first_frame_marked: bool,
    /// Frames drawn so far (the page's `data-frames`, what a test counts the app's frames by).
    frames: u64,
}

impl eframe::App for WebApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        // Live runs against the wall clock, as the desktop's worker thread does: a frame
        // advances the simulated time by the time since the last one (at most 0.1 s, as there).
        if let Backend::Inline {
            sim_dt_per_frame, ..
        } = &mut self.app.backend
        {
            *sim_dt_per_frame = f64::from(ui.ctx().input(|i| i.unstable_dt).clamp(0.0, 0.1));
        }
        let began = super::clock::Instant::now();
        self.app.ui(ui, frame);
        let ui_ms = began.elapsed().as_secs_f64() * 1e3;
        self.frames += 1;
        if let Some(canvas) = web_sys::window()
            .and_then(|w| w.document())
            .and_then(|d| d.get_element_by_id(CANVAS_ID))
        {
            let _ = canvas.set_attribute("data-frames", &self.frames.to_string());
            let _ = canvas.set_attribute("data-ui-ms", &format!("{ui_ms:.1}"));
            if let Some(json) = super::probe::take_json() {
                let _ = canvas.set_attribute("data-probe", &json);
            }
        }
        if !self.first_frame_marked {
            self.first_frame_marked = true;
            mark_first_frame();
        }
    }

    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        self.app.clear_color(visuals)
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.app.save(storage);
    }
}

/// Makes the canvas's WebGL2 context without multisampling, before eframe asks for it (a
/// canvas has one context of a kind; eframe's later `getContext("webgl2")` gets this one). The
/// browser's default is 4× multisampling, which egui does not need (it feathers its edges, the
/// plots are images) and which, on a software renderer (SwiftShader), cost the page nearly half
/// its frame rate while a knob is dragged (bench/README.md).
fn without_multisampling(canvas: &web_sys::HtmlCanvasElement) {
    let options = js_sys::Object::new();
    let _ = js_sys::Reflect::set(&options, &"antialias".into(), &false.into());
    if canvas
        .get_context_with_context_options("webgl2", &options)
        .ok()
        .flatten()
        .is_none()
    {
        log::warn!("hydrodrive: no WebGL2 context without multisampling; eframe chooses");
    }
}

/// Removes the loading line and stamps the canvas with the time since the page opened [ms].
fn mark_first_frame() {
    let Some(window) = web_sys::window() else {
        return;
    };
    let Some(document) = window.document() else {
        return;
    };
    if let Some(line) = document.get_element_by_id(LOADING_ID) {
        line.remove();
    }
    if let (Some(canvas), Some(performance)) =
        (document.get_element_by_id(CANVAS_ID), window.performance())
    {
        let _ = canvas.set_attribute("data-first-frame-ms", &format!("{:.0}", performance.now()));
    }
}

/// Says `text` in the page's loading line.
fn set_loading_text(text: &str) {
    if let Some(line) = web_sys::window()
        .and_then(|w| w.document())
        .and_then(|d| d.get_element_by_id(LOADING_ID))
    {
        line.set_text_content(Some(text));
    }
}
