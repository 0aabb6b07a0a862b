//! The explorer as a user sees and drives it, headless (egui_kittest on wgpu, software
//! rendered by Mesa). The engine runs inline, advanced a fixed 1/60 s of simulated time per
//! frame, so every snapshot is the same on every machine with the same renderer.
//!
//! Snapshots live in `tests/snapshots/`; `UPDATE_SNAPSHOTS=1 cargo test --test ui` rewrites
//! them. The threshold is kittest's default (0.6 per-pixel colour distance, no failed pixels
//! allowed): the same Mesa renderer gives identical pixels.

use eframe::egui;
use egui_kittest::kittest::Queryable;
use egui_kittest::{Harness, SnapshotOptions};
use hydrodrive::app::ExplorerApp;
use hydrodrive::app::canvas::RenderPath;
use hydrodrive::app::engine::RunMode;
use hydrodrive_core::params::{Params, PresetSource};

const SIZE: [f32; 2] = [1280.0, 820.0];

fn preset(name: &str) -> Params {
    PresetSource::find(name)
        .and_then(|s| s.resolve(&[]))
        .expect("shipped preset")
}

fn harness(name: &str, mode: RunMode) -> Harness<'static, ExplorerApp> {
    harness_of_size(name, mode, SIZE)
}

fn harness_of_size(name: &str, mode: RunMode, size: [f32; 2]) -> Harness<'static, ExplorerApp> {
    let params = preset(name);
    let mut h = Harness::builder()
        .with_size(size)
        .with_max_steps(400)
        .wgpu()
        .build_eframe(move |_cc| ExplorerApp::new_inline(params, mode, 1.0 / 60.0));
    h.run_steps(4);
    h
}

/// A real pointer click at a screen point: hover, press, release.
fn press_at(h: &mut Harness<'_, ExplorerApp>, at: egui::Pos2) {
    h.hover_at(at);
    h.run_steps(1);
    h.drag_at(at);
    h.run_steps(1);
    h.drop_at(at);
    h.run_steps(4);
}

fn snapshot(h: &mut Harness<'_, ExplorerApp>, name: &str) {
    h.snapshot_options(name, &SnapshotOptions::new());
}

#[test]
fn default_window() {
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    let s = h
        .state()
        .summary()
        .expect("the start-up is computed")
        .clone();
    assert!(
        (s.peak_p1_mpa - 85.77).abs() < 0.05,
        "the same peak as the CLI: {}",
        s.peak_p1_mpa
    );
    assert!(h.state().trace().len() == 3001);
    h.get_by_label("Pin");
    snapshot(&mut h, "default_window");
}

/// `paper-160-ideal` in Transient on a wgpu harness with the software renderer's style, after
/// `setup` has seen the creation context (to install the window's own pipelines).
fn software_window(
    setup: impl FnOnce(&eframe::CreationContext<'_>) -> RenderPath + 'static,
) -> Harness<'static, ExplorerApp> {
    let params = preset("paper-160-ideal");
    Harness::builder()
        .with_size(SIZE)
        .with_max_steps(400)
        .wgpu()
        .build_eframe(move |cc| {
            hydrodrive::app::software_renderer_style(&cc.egui_ctx);
            let path = setup(cc);
            ExplorerApp::new_inline(params, RunMode::Transient, 1.0 / 60.0).with_render_path(path)
        })
}

/// The look on a software renderer (square corners, no feathering in the Traces view), which the
/// window takes when its adapter is a CPU: the same window as `default_window`, to compare.
#[test]
fn the_software_renderer_look() {
    let mut h = software_window(|_| RenderPath::EguiTextures);
    h.run_steps(4);
    let style = h.ctx.global_style();
    assert_eq!(
        style.visuals.widgets.inactive.corner_radius,
        egui::CornerRadius::ZERO
    );
    assert!(
        !h.ctx.tessellation_options(|t| t.feathering),
        "the Traces view draws without feathering"
    );
    snapshot(&mut h, "software_renderer_look");
    // Views whose thin lines egui draws itself keep the feathering.
    h.get_by_label("Spectrum").click();
    h.run_steps(3);
    assert!(h.ctx.tessellation_options(|t| t.feathering));
}

#[test]
fn operating_630() {
    let mut h = harness("paper-630-operating", RunMode::Transient);
    let s = h.state().summary().expect("computed").clone();
    assert!(
        (s.steady_m2_nm.mean - 1427.4).abs() < 1.0,
        "{}",
        s.steady_m2_nm.mean
    );
    snapshot(&mut h, "operating_630");
}

#[test]
fn comparison_of_two_pins() {
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    h.get_by_label("Pin").click();
    h.run_steps(2);
    h.state_mut().load_preset("paper-630-ideal").expect("ships");
    h.run_steps(4);
    h.get_by_label("Pin").click();
    h.run_steps(2);
    h.state_mut()
        .load_preset("paper-160-operating")
        .expect("ships");
    h.run_steps(4);
    let pins = h.state().pins();
    assert_eq!(pins.len(), 2);
    assert!(
        pins[0].label.contains("paper-160-ideal") && pins[1].label.contains("paper-630-ideal"),
        "{} / {}",
        pins[0].label,
        pins[1].label
    );
    let peak = |tr: &hydrodrive_core::trace::Trace| tr.p1_pa.iter().copied().fold(0.0, f64::max);
    assert!(
        peak(&pins[0].trace) > peak(&pins[1].trace) + 10e6,
        "the 160 cm³ start-up peaks higher than the 630"
    );
    snapshot(&mut h, "comparison_two_pins");
}

#[test]
fn valve_group_shows_cracking_pressure() {
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    h.get_by_label("Safety valve").click();
    h.run_steps(3);
    h.get_by_label("25.56 MPa");
    snapshot(&mut h, "valve_group");
}

#[test]
fn pin_keeps_the_current_run_and_unpin_removes_it() {
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    h.get_by_label("Pin").click();
    h.run_steps(2);
    assert_eq!(h.state().pins().len(), 1);
    assert_eq!(
        h.state().pins()[0].trace,
        *h.state().trace(),
        "the pin holds the run on screen"
    );
    h.get_by_label("remove").click();
    h.run_steps(2);
    assert!(h.state().pins().is_empty());
}

#[test]
fn moving_the_air_slider_recomputes_the_transient() {
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    let before = h.state().summary().expect("computed").clone();
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "m0 air")
        .set_value_accesskit(5.0);
    h.run_steps(4);
    let app = h.state();
    assert!(
        (app.params().fluid.air_content_pct - 5.0).abs() < 1e-9,
        "{}",
        app.params().fluid.air_content_pct
    );
    let after = app.summary().expect("recomputed");
    // Softer fluid: the pressure builds more slowly, the peak comes later (9.7 → 16.4 ms).
    assert!(
        after.peak_p1_time_s > before.peak_p1_time_s + 0.005,
        "{} → {} s",
        before.peak_p1_time_s,
        after.peak_p1_time_s
    );
    assert!(after.peak_p1_mpa < before.peak_p1_mpa, "and a little lower");
}

#[test]
fn an_impossible_combination_is_refused_next_to_its_control() {
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    h.get_by_label("Safety valve").click();
    h.run_steps(2);
    let applied = h.state().summary().expect("computed").peak_p1_mpa;
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "xmax stroke")
        .set_value_accesskit(3.0);
    h.run_steps(3);
    let problem = h.state().problem().expect("refused").to_owned();
    assert!(problem.contains("could never open"), "{problem}");
    h.get_by_label_contains("Refused: ");
    // The run on screen is still the last valid one.
    assert!((h.state().summary().expect("kept").peak_p1_mpa - applied).abs() < 1e-12);
}

#[test]
fn switching_to_live_runs_in_simulated_time() {
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    h.get_by_label("Live").click();
    h.run_steps(30);
    let app = h.state();
    assert_eq!(app.run_mode(), RunMode::Live);
    let t = app.status().t_s;
    // 1× real time, 1/60 s per frame: about half a second after 30 frames.
    assert!((0.3..=0.6).contains(&t), "t = {t}");
    assert!(
        app.trace().len() > 500,
        "the live trace grows: {}",
        app.trace().len()
    );
    // A knob turned on the running plant acts from now on: more load, more pressure.
    let mut p = app.params().clone();
    p.load.torque_nm = 700.0;
    h.state_mut().apply_params(p);
    h.run_steps(60);
    let tr = h.state().trace();
    let m2_end = *tr.m2_nm.last().expect("samples");
    assert!(
        m2_end > 400.0,
        "the motor answers the heavier load: M2 = {m2_end}"
    );
    assert!(
        tr.t_s.windows(2).all(|w| w[1] > w[0]),
        "one continuous run, no restart"
    );
}

#[test]
fn picking_a_preset_changes_the_model() {
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    h.get_by_role_and_label(egui::accesskit::Role::ComboBox, "Preset")
        .click();
    h.run_steps(2);
    h.get_by_label("prg22-400").click();
    h.run_steps(4);
    let app = h.state();
    assert!((app.params().motor.displacement_cm3 - 400.0).abs() < 1e-9);
    let s = app.summary().expect("computed");
    assert!(
        (s.steady_m2_nm.mean - 900.0).abs() < 5.0,
        "M2 balances the 900 N·m of prg22-400: {}",
        s.steady_m2_nm.mean
    );
}

/// The README's pictures, kept in `screenshots/` and compared like the snapshots; regenerate
/// them with `UPDATE_SNAPSHOTS=1 cargo test --test ui readme_screenshots`.
#[test]
fn readme_screenshots() {
    let shots = SnapshotOptions::new().output_path("screenshots");
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    h.snapshot_options("main_window", &shots);

    h.get_by_label("Pin").click();
    h.run_steps(2);
    h.state_mut().load_preset("paper-630-ideal").expect("ships");
    h.run_steps(4);
    h.snapshot_options("comparison_160_630", &shots);

    h.get_by_label("Start-up 0–60 ms").click();
    h.run_steps(3);
    h.snapshot_options("start_up_zoom", &shots);

    // One harness for all the pictures (kittest merges a test's snapshot results per harness).
    h.get_by_label("Whole run").click();
    h.state_mut().load_preset("paper-160-ideal").expect("ships");
    h.run_steps(4);
    h.get_by_label("Energy").click();
    h.run_steps(3);
    h.snapshot_options("energy_view", &shots);

    h.get_by_label("Schematic").click();
    h.run_steps(2);
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "scrub time")
        .set_value_accesskit(0.012);
    h.run_steps(3);
    h.snapshot_options("schematic", &shots);

    h.state_mut()
        .load_preset("paper-160-operating")
        .expect("ships");
    h.run_steps(4);
    h.get_by_label("Spectrum").click();
    h.run_steps(3);
    h.snapshot_options("spectrum_view", &shots);

    h.state_mut().load_preset("paper-160-ideal").expect("ships");
    h.run_steps(4);
    h.get_by_label("Sweep").click();
    h.run_steps(2);
    h.get_by_label("Run sweep (33 runs)").click();
    for _ in 0..600 {
        h.run_steps(1);
        if !h.state_mut().sweep_panel().running() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    h.run_steps(3);
    h.snapshot_options("sweep_view", &shots);

    // A circuit of elements: the water hammer's traces, and its schematic just after the
    // distributor has shut.
    open_circuit(&mut h, "circuit-water-hammer");
    h.get_by_label("Traces").click();
    h.run_steps(3);
    h.snapshot_options("circuit_traces", &shots);
    h.get_by_label("Schematic").click();
    h.run_steps(2);
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "scrub time")
        .set_value_accesskit(1.008);
    h.run_steps(3);
    h.snapshot_options("circuit_schematic", &shots);
}

#[test]
fn streaming_to_a_missing_viewer_stops_with_a_status_line_and_the_explorer_goes_on() {
    use hydrodrive::app::stream::{StreamState, Streamer};
    // 127.0.0.2 is loopback but not "local" to the streamer, so it never tries to start a viewer.
    let mut s = Streamer::start("rerun+http://127.0.0.2:9/proxy");
    let started = std::time::Instant::now();
    while matches!(s.state(), StreamState::Connecting)
        && started.elapsed() < std::time::Duration::from_secs(10)
    {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    match s.state() {
        StreamState::Stopped(why) => assert!(why.contains("no Rerun viewer answers"), "{why}"),
        other => panic!("expected a stop, got {other:?}"),
    }
    assert!(
        s.status_text().starts_with("Rerun: stopped"),
        "{}",
        s.status_text()
    );
    // Sending after the stop neither blocks nor panics.
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    s.send(hydrodrive::app::stream::StreamMsg::Samples(Box::new(
        h.state().trace().clone(),
    )));
    h.get_by_label("Pin").click();
    h.run_steps(2);
    assert_eq!(h.state().pins().len(), 1, "the explorer goes on");
}

/// Open… on a broken file: the dialog says what is wrong (the file, the key, the value, its unit
/// and range), and the parameters and the run on screen stay as they were. Save as… to a place
/// that cannot be written says so too, and leaves nothing half-written.
#[test]
fn a_broken_preset_file_is_refused_in_the_dialog_and_the_run_is_kept() {
    let dir = std::env::temp_dir().join(format!("hydrodrive-ui-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let out_of_range = dir.join("hot.toml");
    std::fs::write(&out_of_range, "[fluid]\nair_content_pct = 120.0\n").expect("write");
    let malformed = dir.join("broken.toml");
    std::fs::write(&malformed, "[valve\nspring_rate_n_per_mm = 1\n").expect("write");
    let missing = dir.join("nowhere.toml");
    let cases = [
        (&out_of_range, "fluid.air_content_pct = 120"),
        (&malformed, "broken.toml"),
        (&missing, "cannot read the file"),
    ];
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    let before = h.state().params().clone();
    let peak = h.state().summary().expect("computed").peak_p1_mpa;
    for (path, expected) in cases {
        h.get_by_label("Open…").click();
        h.run_steps(2);
        h.get_by_role_and_label(egui::accesskit::Role::TextInput, "Path of the TOML file:")
            .set_text_value_accesskit(path.to_str().expect("utf-8"));
        h.run_steps(2);
        h.get_by_label("Open").click();
        h.run_steps(3);
        let shown = h.get_by_label_contains(expected);
        let text = format!("{shown:?}");
        assert!(
            text.contains(path.file_name().and_then(|n| n.to_str()).expect("name")),
            "the message names the file: {text}"
        );
        assert_eq!(
            h.state().params(),
            &before,
            "the previous parameters are kept"
        );
        let s = h.state().summary().expect("still computed");
        assert!(
            (s.peak_p1_mpa - peak).abs() < 1e-12,
            "the run on screen is kept"
        );
        h.get_by_label("Cancel").click();
        h.run_steps(2);
    }
    // Save as… into a folder that does not exist.
    let nowhere = dir.join("no/such/dir/out.toml");
    h.get_by_label("Save as…").click();
    h.run_steps(2);
    h.get_by_role_and_label(egui::accesskit::Role::TextInput, "Path of the TOML file:")
        .set_text_value_accesskit(nowhere.to_str().expect("utf-8"));
    h.run_steps(2);
    h.get_by_label("Save").click();
    h.run_steps(3);
    h.get_by_label_contains("out.toml");
    assert!(!nowhere.exists());
    std::fs::remove_dir_all(&dir).ok();
}

/// The valve group switches kind: the pilot-operated valve shows its own knobs and its setting,
/// starts from the shipped pilot valve of the same setting, and the start-up is recomputed with
/// it (a lower overshoot); switching back restores the direct valve.
#[test]
fn the_valve_group_switches_between_direct_and_pilot() {
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    h.get_by_label("Safety valve").click();
    h.run_steps(2);
    let direct_peak = h.state().summary().expect("computed").peak_p1_mpa;
    h.get_by_label("pilot-operated").click();
    h.run_steps(4);
    let app = h.state();
    assert_eq!(
        app.params().valve.kind,
        hydrodrive_core::params::ValveKind::Pilot
    );
    assert!(
        (app.params().cracking_pressure_mpa() - 25.56).abs() < 0.01,
        "same setting"
    );
    let pilot_peak = app.summary().expect("recomputed").peak_p1_mpa;
    assert!(
        pilot_peak < direct_peak - 5.0,
        "{pilot_peak} vs {direct_peak}"
    );
    h.get_by_label("p_set");
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "x0p pilot preload");
    snapshot(&mut h, "valve_group_pilot");
    h.get_by_label("direct").click();
    h.run_steps(4);
    assert_eq!(h.state().params().valve, preset("paper-160-ideal").valve);
    assert!((h.state().summary().expect("recomputed").peak_p1_mpa - direct_peak).abs() < 1e-9);
}

/// The energy view: power traces and the run's books, opened from the toolbar.
#[test]
fn the_energy_view_shows_where_the_start_up_energy_goes() {
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    h.get_by_label("Energy").click();
    h.run_steps(3);
    let e = h.state().summary().expect("computed").energy_kj;
    assert!(
        e.valve_loss > 0.2 * e.pump,
        "the 160 cm³ start-up burns a lot in the valve"
    );
    h.get_by_label_contains("valve heat 15.50 kJ");
    h.get_by_label_contains("Volume balance");
    snapshot(&mut h, "energy_view");
}

/// The spectrum view: the steady p1 and M2 spectra with the ripple frequencies marked.
#[test]
fn the_spectrum_view_marks_the_ripples() {
    let mut h = harness("paper-160-operating", RunMode::Transient);
    h.get_by_label("Spectrum").click();
    h.run_steps(3);
    h.get_by_label_contains("Ωf/π = 39.8 Hz");
    h.get_by_label_contains("load ripple = 2.0 Hz");
    let s = h.state().summary().expect("computed").spectrum;
    assert!((s.p1_peak_hz.expect("a peak") - 39.8).abs() <= s.resolution_hz);
    snapshot(&mut h, "spectrum_view");
}

/// A preset with a lesson shows it beside the knobs.
#[test]
fn a_lesson_preset_shows_its_lesson() {
    let mut h = harness("lesson-overshoot-and-valve-lag", RunMode::Transient);
    h.get_by_label_contains("The start-up overshoot and the valve's lag");
    h.get_by_label_contains("the valve's lag, not its setting");
    snapshot(&mut h, "lesson");
}

/// The schematic follows the scrub time on a finished run: at the start-up peak the line is at
/// its hottest colour and the valve's port is open; at the end the port is shut.
#[test]
fn the_schematic_shows_the_instant_the_user_scrubs_to() {
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    h.get_by_label("Schematic").click();
    h.run_steps(3);
    h.get_by_label_contains("port shut");
    let peak_t = h.state().summary().expect("computed").peak_p1_time_s;
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "scrub time")
        .set_value_accesskit(0.012);
    h.run_steps(3);
    let got = h.state().scrub_t();
    assert!(
        got.is_some_and(|t| (t - 0.012).abs() < 1e-9),
        "scrubbed to {got:?}"
    );
    assert!(peak_t < 0.012);
    h.get_by_label_contains("port open");
    snapshot(&mut h, "schematic");
}

/// Live, the schematic follows the newest sample: its shaft angle moves with the run.
#[test]
fn the_schematic_follows_a_live_run() {
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    h.get_by_label("Live").click();
    h.get_by_label("Schematic").click();
    h.run_steps(40);
    let t = h.state().trace().t_s.last().copied().expect("samples");
    h.get_by_label_contains(&format!("at t = {t:.4} s"));
}

/// The sweep view: air content × motor size from the current parameters, run in the background
/// with progress, shown as a curve family; each point is the run the CLI would make.
#[test]
fn a_sweep_runs_in_the_background_and_draws_a_curve_family() {
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    h.get_by_label("Sweep").click();
    h.run_steps(2);
    h.get_by_label("Run sweep (33 runs)").click();
    h.run_steps(1);
    assert!(
        h.state_mut().sweep_panel().running(),
        "it runs in the background"
    );
    for _ in 0..600 {
        if !h.state_mut().sweep_panel().running() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.run_steps(1);
    }
    h.run_steps(2);
    let panel = h.state_mut().sweep_panel();
    assert!(
        !panel.running() && panel.error.is_none(),
        "{:?}",
        panel.error
    );
    assert_eq!(panel.points.len(), 33);
    // A point is the same run as made directly: 5 % air on the 630 cm³ motor.
    let p = panel
        .points
        .iter()
        .find(|p| (p.x - 6.0).abs() < 1e-9 && (p.series - 630.0).abs() < 1e-9)
        .expect("the point");
    let direct = hydrodrive_core::sim::Simulation::run(p.params.clone()).expect("runs");
    let s = p.summary.as_ref().expect("ran");
    assert!((s.peak_p1_time_s - direct.peak_p1().0).abs() < 1e-12);
    h.get_by_label_contains("Click a point");
    snapshot(&mut h, "sweep_view");

    // Click that point on the plot: its run is loaded into the explorer.
    let panel = h.state_mut().sweep_panel();
    let p = panel
        .points
        .iter()
        .find(|p| (p.x - 6.0).abs() < 1e-9 && (p.series - 630.0).abs() < 1e-9)
        .expect("the point");
    let y = panel.metric_of(p).expect("a value");
    let at = panel
        .transform
        .as_ref()
        .expect("drawn")
        .position_from_point(&egui_plot::PlotPoint::new(p.x, y));
    press_at(&mut h, at);
    let app = h.state();
    assert!(
        (app.params().fluid.air_content_pct - 6.0).abs() < 1e-9,
        "air {}",
        app.params().fluid.air_content_pct
    );
    assert!((app.params().motor.displacement_cm3 - 630.0).abs() < 1e-9);
    let s = app.summary().expect("recomputed");
    assert!(
        (s.peak_p1_time_s - direct.peak_p1().0).abs() < 1e-12,
        "the clicked run is on the plots"
    );
}

/// The schematic draws the pilot-operated valve with its pilot stage.
#[test]
fn the_schematic_draws_the_pilot_valve() {
    let mut h = harness("paper-160-pilot", RunMode::Transient);
    h.get_by_label("Schematic").click();
    h.run_steps(2);
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "scrub time")
        .set_value_accesskit(0.02);
    h.run_steps(3);
    h.get_by_label_contains("port open");
    snapshot(&mut h, "schematic_pilot");
}

#[test]
fn the_plots_follow_a_knob_and_a_change_of_mode() {
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    h.get_by_label("Live").click();
    // Four seconds of live running: the 2 s window shows the settled drive only, so the torque
    // panel has its least span.
    h.run_steps(240);
    let y = h.state().plot_bounds()[1].y;
    assert!(
        y.1 - y.0 < 25.0 && y.0 < 365.0 && y.1 > 365.0,
        "settled M2 = Mc = 365 N·m on a narrow axis: {y:?}"
    );
    // A far heavier load: the valve limits M2 near 617 N·m and the shaft stalls. Both curves
    // must stay on screen (the axis fits them again, not the span it had).
    let mut p = h.state().params().clone();
    p.load.torque_nm = 1750.0;
    h.state_mut().apply_params(p);
    h.run_steps(90);
    let app = h.state();
    let m2 = *app.trace().m2_nm.last().expect("samples");
    let mc = *app.trace().mc_nm.last().expect("samples");
    let y = app.plot_bounds()[1].y;
    assert!(m2 > 500.0 && mc > 1700.0, "M2 {m2}, Mc {mc}");
    for v in [m2, mc] {
        assert!(y.0 < v && v < y.1, "{v} N·m off the torque axis {y:?}");
    }
    // Back to the whole start-up: the time axis shows 0 … 1.5 s, not the live window it had.
    h.get_by_label("Transient").click();
    h.run_steps(6);
    let x = h.state().plot_bounds()[0].x;
    assert!(x.0 <= 0.0 && x.1 >= 1.5 && x.1 < 2.0, "time axis {x:?}");
}

/// Waits (in real time, at most a minute) until `busy` says the background work is done.
fn wait_for(h: &mut Harness<'_, ExplorerApp>, busy: impl Fn(&mut ExplorerApp) -> bool) {
    for _ in 0..3000 {
        h.run_steps(1);
        if !busy(h.state_mut()) {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    h.run_steps(3);
}

/// The Sensitivity view: the table computed in the background, the largest first, and a click
/// on a bar opens that knob.
#[test]
fn the_sensitivity_view_ranks_the_parameters_and_a_bar_opens_its_knob() {
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    h.get_by_label("Sensitivity").click();
    h.run_steps(1);
    assert!(
        h.state_mut().sensitivity_panel().running(),
        "in the background"
    );
    wait_for(&mut h, |app| app.sensitivity_panel().running());
    let panel = h.state_mut().sensitivity_panel();
    assert!(panel.error.is_none(), "{:?}", panel.error);
    let bars = panel.bars.clone();
    assert!(bars.len() >= 8, "{bars:?}");
    assert!(
        bars.windows(2).all(|w| w[0].1.abs() >= w[1].1.abs()),
        "ranked by |S|: {bars:?}"
    );
    let (_, table) = panel.result.as_ref().expect("computed");
    let peak = table
        .of(hydrodrive_core::sensitivity::Figure::PeakP1)
        .expect("asked");
    assert_eq!(bars[0].0, peak.entries[0].key, "the chart shows the table");
    h.snapshot_options(
        "sensitivity_view",
        &SnapshotOptions::new().output_path("screenshots"),
    );

    // Click the largest bar, the valve's diameter: the valve group (closed until now) opens
    // and its knob is marked.
    let panel = h.state_mut().sensitivity_panel();
    let n = panel.bars.len();
    let (i, (_, s)) = panel
        .bars
        .iter()
        .enumerate()
        .find(|(_, (k, _))| *k == "valve.diameter_mm")
        .expect("the valve's diameter ranks in the top twelve");
    let at = panel
        .transform
        .as_ref()
        .expect("drawn")
        .position_from_point(&egui_plot::PlotPoint::new(s * 0.5, (n - 1 - i) as f64));
    press_at(&mut h, at);
    h.get_by_role_and_label(egui::accesskit::Role::Label, "» d diameter");
}

/// A measured recording drawn over the plots and fitted: the knob lands on the value that made
/// the recording, with its interval shown.
#[test]
fn a_measured_recording_is_drawn_over_the_plots_and_fitted() {
    use hydrodrive_core::fit::{Measured, model_at};
    use hydrodrive_core::signals::Signal;
    let truth = PresetSource::find("paper-160-ideal")
        .and_then(|s| s.resolve(&[("fluid.air_content_pct".to_owned(), "1.6".to_owned())]))
        .expect("valid");
    let mut grid = Measured {
        t_s: (0..=300).map(|i| f64::from(i) * 5e-3).collect(),
        columns: vec![(Signal::P1, Vec::new()), (Signal::N2, Vec::new())],
    };
    let values = model_at(&truth, &grid).expect("solves");
    for ((_, col), v) in grid.columns.iter_mut().zip(values) {
        *col = v;
    }
    let mut text = String::from("t_s,p1_mpa,n2_rpm\n");
    for (i, t) in grid.t_s.iter().enumerate() {
        text += &format!("{t},{},{}\n", grid.columns[0].1[i], grid.columns[1].1[i]);
    }
    let dir = std::env::temp_dir().join(format!("hydrodrive-ui-fit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("measured.csv");
    std::fs::write(&path, text).expect("written");

    let mut h = harness("paper-160-ideal", RunMode::Transient);
    h.get_by_label("Open measured…").click();
    h.run_steps(2);
    h.get_by_role_and_label(
        egui::accesskit::Role::TextInput,
        "Path of the CSV file (t_s and any of p1_mpa, m2_nm, n2_rpm, q1_lpm, …):",
    )
    .set_text_value_accesskit(&path.display().to_string());
    h.run_steps(2);
    h.get_by_label("Open").click();
    h.run_steps(2);
    assert!(h.state_mut().fit_panel().measured.is_some(), "loaded");
    h.get_by_label("Fit…").click();
    h.run_steps(2);
    h.get_by_label("m0 air content").click();
    h.run_steps(2);
    assert_eq!(
        h.state_mut().fit_panel().free().collect::<Vec<_>>(),
        ["fluid.air_content_pct"],
        "ticked"
    );
    h.get_by_label("Fit").click();
    h.run_steps(1);
    assert!(h.state_mut().fit_panel().running(), "in the background");
    wait_for(&mut h, |app| app.fit_panel().running());
    h.run_steps(4);
    let air = h.state().params().fluid.air_content_pct;
    assert!(
        (air - 1.6).abs() < 1e-3,
        "the knob is set to the fit: {air}"
    );
    let r = h.state_mut().fit_panel().result.clone().expect("a result");
    let f = &r.fitted[0];
    assert!(
        r.converged && f.ci95[0] <= f.value && f.value <= f.ci95[1],
        "{f:?}"
    );
    h.snapshot_options(
        "fitted_overlay",
        &SnapshotOptions::new().output_path("screenshots"),
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Any clicking leaves the explorer working: seeded random events (clicks on every button,
/// checkbox, radio and combo box, drags across knobs and plots, slider values, Escape, mode, view
/// and preset switches, pins, Live runs paused and restarted), then no panic, every drawn value
/// finite and memory bounded. `HYDRODRIVE_CLICKS=50000 cargo test --release --test ui clicking`
/// runs a longer one.
#[test]
fn any_clicking_leaves_the_explorer_working() {
    use egui::accesskit::Role;
    use egui_kittest::kittest::NodeT;
    use hydrodrive::app::views::View;
    let events: usize = std::env::var("HYDRODRIVE_CLICKS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2500);
    let params = preset("paper-160-ideal");
    // No renderer: the UI logic alone, so thousands of frames take seconds.
    let mut h = Harness::builder()
        .with_size(SIZE)
        .with_max_steps(4)
        .build_eframe(move |_cc| ExplorerApp::new_inline(params, RunMode::Transient, 1.0 / 60.0));
    h.run_steps(2);
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    // What a click may not do in a test: write files into the tree, or start a Rerun viewer.
    let harmless = |label: &str| !matches!(label, "Save" | "Stream to Rerun");
    let views = [
        View::Traces,
        View::Schematic,
        View::Energy,
        View::Spectrum,
        View::Sweep,
        View::Sensitivity,
    ];
    // The drive's presets and the circuits of elements alike.
    let presets: Vec<&str> = hydrodrive_core::params::SHIPPED_PRESETS
        .iter()
        .chain(hydrodrive_core::params::SHIPPED_CIRCUITS)
        .map(|(n, _)| *n)
        .collect();
    for _ in 0..events {
        let r = next();
        match r % 12 {
            0..=3 => {
                let roles = [
                    Role::Button,
                    Role::CheckBox,
                    Role::RadioButton,
                    Role::ComboBox,
                ];
                let role = roles[(r >> 8) as usize % roles.len()];
                let nodes: Vec<_> = h
                    .query_all_by_role(role)
                    .filter(|n| harmless(n.accesskit_node().label().as_deref().unwrap_or("")))
                    .collect();
                if !nodes.is_empty() {
                    nodes[(r >> 16) as usize % nodes.len()].click();
                }
            }
            4 | 5 => {
                let at = |v: u64| {
                    egui::pos2(
                        (v % SIZE[0] as u64) as f32,
                        ((v >> 20) % SIZE[1] as u64) as f32,
                    )
                };
                let (a, b) = (at(r >> 4), at(next()));
                h.hover_at(a);
                h.drag_at(a);
                h.run_steps(1);
                h.hover_at(b);
                h.run_steps(1);
                h.drop_at(b);
            }
            6 => {
                let sliders: Vec<_> = h.query_all_by_role(Role::Slider).collect();
                if !sliders.is_empty() {
                    let s = &sliders[(r >> 16) as usize % sliders.len()];
                    let node = s.accesskit_node();
                    let (lo, hi) = (
                        node.min_numeric_value().unwrap_or(0.0),
                        node.max_numeric_value().unwrap_or(1.0),
                    );
                    let f = ((r >> 24) % 1001) as f64 / 1000.0;
                    s.set_value_accesskit(lo + f * (hi - lo));
                }
            }
            7 => h.key_press(egui::Key::Escape),
            8 => h
                .state_mut()
                .set_view(views[(r >> 8) as usize % views.len()]),
            9 => {
                let mode = if r & 0x100 == 0 {
                    RunMode::Live
                } else {
                    RunMode::Transient
                };
                h.state_mut().set_run_mode(mode);
            }
            10 => {
                let name = presets[(r >> 8) as usize % presets.len()];
                h.state_mut().load_preset(name).expect("ships");
            }
            _ => {
                if r & 0x100 == 0 {
                    h.state_mut().pin_current();
                } else {
                    h.state_mut().unpin_last();
                }
            }
        }
        h.run_steps(1);
    }
    h.run_steps(3);
    let app = h.state_mut();
    let tr = app.trace();
    for c in tr.columns() {
        assert!(
            c.iter().all(|x| x.is_finite()),
            "every drawn value is finite"
        );
    }
    let window_rows = 2 * (hydrodrive::app::engine::LIVE_WINDOW_S / 5e-4) as usize + 1000;
    assert!(
        tr.len() <= window_rows,
        "the trace stays bounded: {} rows",
        tr.len()
    );
    assert!(
        app.pins().len() <= hydrodrive::app::MAX_PINS
            && app.circuit_pins().len() <= hydrodrive::app::MAX_PINS,
        "pins are bounded: {} and {}",
        app.pins().len(),
        app.circuit_pins().len()
    );
    for pin in app.pins() {
        assert!(pin.trace.len() <= window_rows);
    }
    if let Some(s) = app.summary() {
        assert!(s.peak_p1_mpa.is_finite() && s.steady_n2_rpm.mean.is_finite());
    }
    if let Some(run) = app.circuit().and_then(|c| c.run.as_ref()) {
        for column in &run.trace.values {
            assert!(
                column.iter().all(|x| x.is_finite()),
                "every value drawn is finite"
            );
        }
    }
}

/// On a software renderer the window paints egui's meshes through a lean pipeline of its own
/// (`painter.rs`), and the plots' images through another (`canvas.rs`, a texture stored column
/// by column). The same window drawn by egui's renderer with the images as egui textures, then
/// with the images through the window's pipeline, then with egui's meshes through the lean
/// one: the same picture each time, but for the glyphs' filtering (the harness's egui renderer
/// filters by hand, for reproducible snapshots).
#[test]
fn the_windows_own_pipelines_draw_what_egui_draws() {
    let render = |canvas: bool, lean: bool| {
        let mut h = software_window(move |cc| {
            let rs = cc.wgpu_render_state.as_ref().expect("a wgpu harness");
            if canvas {
                hydrodrive::app::canvas::GpuCanvas::install(rs);
            }
            if lean {
                assert!(hydrodrive::app::painter::LeanPainter::install(
                    &cc.egui_ctx,
                    rs
                ));
            }
            match (canvas, lean) {
                (_, true) => RenderPath::Lean,
                (true, false) => RenderPath::Canvas,
                (false, false) => RenderPath::EguiTextures,
            }
        });
        h.run_steps(4);
        // With the lean painter the window's whole output is its one paint callback.
        let shapes = h.output().shapes.len();
        assert!(
            !lean || shapes == 1,
            "{shapes} shapes handed to egui's renderer"
        );
        h.render().expect("the harness renders")
    };
    let by_egui = render(false, false);
    for (canvas, lean) in [(true, false), (true, true)] {
        let ours = render(canvas, lean);
        assert_eq!(by_egui.dimensions(), ours.dimensions());
        let pixels = by_egui.as_raw().chunks(4).zip(ours.as_raw().chunks(4));
        let (mut total, mut apart, mut sum) = (0usize, 0usize, 0u64);
        for (a, b) in pixels {
            let d = a
                .iter()
                .zip(b)
                .map(|(x, y)| x.abs_diff(*y))
                .max()
                .unwrap_or(0);
            total += 1;
            sum += u64::from(d);
            if d > 32 {
                apart += 1;
            }
        }
        let mean = sum as f64 / total as f64;
        // Identical on this machine's Mesa; a pipeline that lost or dimmed its meshes moves half
        // the window (the lean shader at half strength: 47 % of the pixels, mean 54).
        assert!(
            apart * 1000 <= total && mean < 0.1,
            "canvas {canvas}, lean {lean}: {apart} of {total} pixels apart by more than 32 \
             levels, mean difference {mean:.3}"
        );
    }
}

/// The explorer on a shipped circuit of elements, opened from the drive's default window as a
/// user picks it from the preset list.
fn circuit_harness(name: &str) -> Harness<'static, ExplorerApp> {
    let mut h = harness("paper-160-ideal", RunMode::Transient);
    open_circuit(&mut h, name);
    h
}

/// Opens circuit `name` from the Circuit list.
fn open_circuit(h: &mut Harness<'_, ExplorerApp>, name: &str) {
    h.get_by_role_and_label(egui::accesskit::Role::ComboBox, "Circuit")
        .click();
    h.run_steps(2);
    h.get_by_label(name).click();
    h.run_steps(4);
    assert!(
        h.state().circuit().is_some(),
        "{name} opens: {:?} {:?}",
        h.state().problem(),
        h.state().params().name
    );
}

#[test]
fn every_shipped_circuit_opens_with_its_traces() {
    use hydrodrive_core::circuit::sim::CircuitSimulation;
    use hydrodrive_core::circuit::{Circuit, SHIPPED_CIRCUITS};
    // One harness for all the pictures (kittest merges a test's snapshot results per harness),
    // smaller than the drive's window: four dense pictures stay small files.
    let mut h = harness_of_size("paper-160-ideal", RunMode::Transient, [1100.0, 700.0]);
    for (name, _) in SHIPPED_CIRCUITS {
        open_circuit(&mut h, name);
        let app = h.state();
        let panel = app.circuit().expect("the circuit is open");
        let run = panel.run.as_ref().expect("its run is made");
        // The run on screen is the core's run of the same preset, as `hydrodrive run` makes it.
        let preset = PresetSource::find(name)
            .and_then(|s| s.resolve_circuit(&[]))
            .expect("ships");
        let alone =
            CircuitSimulation::run(Circuit::build(&preset, name).expect("builds")).expect("runs");
        assert_eq!(
            run.trace,
            *alone.trace(),
            "{name}: the same trace as the CLI's"
        );
        assert!(
            !run.summary.nodes.is_empty(),
            "{name}: a node's figures in the summary strip"
        );
        // A plot per quantity family the circuit has, each legend entry a column.
        let families: std::collections::BTreeSet<_> = run
            .trace
            .columns
            .iter()
            .map(|c| c.quantity.prefix())
            .collect();
        assert_eq!(app.plot_bounds().len(), families.len(), "{name}");
        h.get_by_label_contains("mode changes");
        snapshot(&mut h, &format!("circuit_{name}"));
        // Its schematic, at an instant picked on the slider: the words under the picture name
        // the nodes' pressures there, as the run has them.
        h.get_by_label("Schematic").click();
        h.run_steps(2);
        h.get_by_role_and_label(egui::accesskit::Role::Slider, "scrub time")
            .set_value_accesskit(0.5);
        h.run_steps(3);
        let run = &h.state().circuit().expect("open").run;
        let tr = &run.as_ref().expect("computed").trace;
        let i = tr.t_s.partition_point(|t| *t < 0.5);
        let first = &tr.columns[0];
        let words = format!(
            "Schematic at t = {:.4} s: {} {:.1} MPa",
            tr.t_s[i],
            first.name.trim_start_matches("p_").trim_end_matches("_mpa"),
            tr.values[0][i] * 1e-6
        );
        h.get_by_label_contains(&words);
        if *name == "circuit-water-hammer" {
            snapshot(&mut h, "circuit_schematic_view");
        }
        // Its Energy view: each element's energy as the summary has it.
        h.get_by_label("Energy").click();
        h.run_steps(2);
        let summary = h
            .state()
            .circuit()
            .expect("open")
            .run
            .as_ref()
            .expect("run")
            .summary
            .clone();
        let pump = summary
            .energy
            .iter()
            .find(|e| e.kj < 0.0)
            .expect("a source delivers");
        h.get_by_label_contains(&format!("{} delivered {:.3} kJ", pump.element, -pump.kj));
        // Every node's balance: what each port brought in, in a row of its own.
        for v in &summary.volumes {
            let ports: Vec<String> = v
                .into
                .iter()
                .map(|p| format!("{}.{} {:+.4}", p.element, p.port, p.l))
                .collect();
            h.get_by_label(&ports.join(", "));
        }
        // Its Spectrum view names the highest peak of its first node's pressure.
        h.get_by_label("Spectrum").click();
        h.run_steps(2);
        h.get_by_label_contains("the highest peak above 1 Hz at");
        // From an instant picked on its slider: the words name the window analysed.
        h.get_by_role_and_label(egui::accesskit::Role::Slider, "from")
            .set_value_accesskit(1.02);
        h.run_steps(3);
        h.get_by_label_contains("from 1.020 s to");
        h.get_by_label("Traces").click();
        h.run_steps(2);
    }
}

#[test]
fn a_knob_of_each_element_kind_changes_the_circuits_run() {
    use egui::accesskit::Role;
    use egui_kittest::kittest::NodeT;
    use hydrodrive_core::circuit::SHIPPED_CIRCUITS;
    for kind in [
        "pump",
        "relief_valve",
        "motor",
        "line",
        "throttle",
        "check_valve",
        "accumulator",
        "distributor",
        "cylinder",
    ] {
        let (name, preset) = SHIPPED_CIRCUITS
            .iter()
            .map(|(n, _)| {
                let p = PresetSource::find(n)
                    .and_then(|s| s.resolve_circuit(&[]))
                    .expect("ships");
                (*n, p)
            })
            .find(|(_, p)| p.elements.iter().any(|e| e.kind.name == kind))
            .expect("a shipped circuit has every kind");
        let at = preset
            .elements
            .iter()
            .position(|e| e.kind.name == kind)
            .expect("found");
        let e = &preset.elements[at];
        let (r, row) = e
            .kind
            .rows
            .iter()
            .enumerate()
            .find(|(_, r)| r.knob().is_some())
            .expect("every kind has a knob");
        let knob = row.knob().expect("knob");
        // The element groups are open and the fluid's closed: the sliders come in element
        // order, each element's in its rows' order.
        let before: usize = preset.elements[..at]
            .iter()
            .map(|e| e.kind.rows.iter().filter(|r| r.knob().is_some()).count())
            .sum();
        let mut h = circuit_harness(name);
        let old_trace = h
            .state()
            .circuit()
            .and_then(|c| c.run.as_ref())
            .expect("computed")
            .trace
            .clone();
        let old = e.numbers[r];
        let new = if (old - knob.max).abs() > (old - knob.min).abs() {
            knob.min + 0.8 * (knob.max - knob.min)
        } else {
            knob.min + 0.2 * (knob.max - knob.min)
        };
        let slider = h
            .query_all_by_role(Role::Slider)
            .nth(before)
            .expect("the element's slider");
        let label = slider.accesskit_node().label().unwrap_or_default();
        assert_eq!(
            label,
            format!("{} {}", row.symbol, row.label).trim(),
            "{kind}: the slider of {}.{}",
            e.id,
            row.field()
        );
        slider.set_value_accesskit(new);
        h.run_steps(4);
        let panel = h.state().circuit().expect("open");
        let key = format!("{}.{}", e.id, row.field());
        let set = panel.preset.value(&key).expect("a key of the circuit");
        assert!(
            (set - new).abs() <= 1e-9 * new.abs().max(1.0),
            "{key}: {set} against {new}"
        );
        let trace = &panel.run.as_ref().expect("recomputed").trace;
        let moved = trace.values.iter().zip(&old_trace.values).any(|(a, b)| {
            let scale = b.iter().fold(0.0f64, |m, y| m.max(y.abs()));
            a.len() != b.len() || a.iter().zip(b).any(|(x, y)| (x - y).abs() > 1e-6 * scale)
        });
        assert!(
            moved,
            "{key}: {old} → {new} changes the run by more than round-off"
        );
    }
}

#[test]
fn a_live_knob_change_leaves_the_energy_views_past_as_it_was() {
    use hydrodrive::app::views::power_traces;
    use hydrodrive_core::model::Drive;
    let mut h = harness("paper-160-operating", RunMode::Live);
    h.run_steps(30);
    let all = 1_000_000; // more than the samples: every sample drawn (or thinned alike)
    let past = power_traces(h.state().trace(), h.state().made(), all);
    let samples_before = h.state().trace().len();
    // The pump leaks three times as much from now on.
    let mut p = h.state().params().clone();
    p.pump.c11 *= 3.0;
    let new_drive = Drive::from_params(&p);
    h.state_mut().apply_params(p);
    h.run_steps(30);
    let app = h.state();
    assert!(app.trace().len() > samples_before, "the run went on");
    let now_past = power_traces(&app.trace().slice(0..samples_before), app.made(), all);
    assert!(
        past[3] == now_past[3],
        "the leakage heat of the {samples_before} samples before the change is kept"
    );
    let now = power_traces(app.trace(), app.made(), all);
    // After it, each sample's leakage heat is the new parameters' at its pressure.
    let tr = app.trace();
    let last = tr.len() - 1;
    let expected = new_drive.leakage_power_w(tr.p1_pa[last]) * 1e-3;
    let got = now[3].last().expect("samples")[1];
    assert!(
        (got - expected).abs() <= 1e-12 * expected.abs(),
        "{got} against {expected} kW"
    );
    // And the old parameters' would differ: the test can tell the two apart.
    let old_drive = Drive::from_params(app.made().at(0.0));
    let old = old_drive.leakage_power_w(tr.p1_pa[last]) * 1e-3;
    assert!(
        (old - expected).abs() > 0.1 * expected.abs(),
        "{old} against {expected}"
    );
}

#[test]
fn a_pinned_circuit_run_stays_on_the_plots_and_another_circuit_shows_what_it_shares() {
    let mut h = harness_of_size("paper-160-ideal", RunMode::Transient, [1100.0, 700.0]);
    open_circuit(&mut h, "circuit-water-hammer");
    h.get_by_label("Pin").click();
    h.run_steps(2);
    let pin = &h.state().circuit_pins()[0];
    assert_eq!(pin.label, "#1 circuit-water-hammer");
    let pinned_p1 = pin.trace.column("p_p1_mpa").expect("p1").to_vec();
    // A shorter line: the run moves, the pin stays, labelled with what differs from it.
    let mut p = h.state().circuit().expect("open").preset.clone();
    let pipe = p
        .elements
        .iter()
        .position(|e| e.id == "pipe")
        .expect("a pipe");
    let length = p.elements[pipe]
        .kind
        .rows
        .iter()
        .position(|r| r.field() == "length_m")
        .expect("a length");
    p.elements[pipe].numbers[length] = 20.0;
    h.state_mut().circuit_mut().expect("open").apply(p);
    h.run_steps(3);
    h.get_by_label("Pin").click();
    h.run_steps(2);
    let app = h.state();
    assert_eq!(app.circuit_pins().len(), 2);
    assert_eq!(
        app.circuit_pins()[1].label,
        "#2 circuit-water-hammer pipe.length_m=20.0000"
    );
    assert_eq!(
        app.circuit_pins()[0].trace.column("p_p1_mpa").expect("p1"),
        pinned_p1.as_slice()
    );
    let now = app.circuit().and_then(|c| c.run.as_ref()).expect("run");
    assert_ne!(
        now.trace.column("p_p1_mpa").expect("p1"),
        pinned_p1.as_slice()
    );
    // Each pin has its legend entry on the plots (and its line in the list of pins).
    assert!(h.query_all_by_label("#1 circuit-water-hammer").count() >= 2);
    // Another circuit: the pins are drawn on the signals the circuits share (p1, the pump's and
    // the relief valve's), and only there.
    open_circuit(&mut h, "circuit-cylinder");
    h.run_steps(2);
    assert!(h.query_all_by_label("#1 circuit-water-hammer").count() >= 2);
    let shared = h
        .state()
        .circuit()
        .and_then(|c| c.run.as_ref())
        .expect("run")
        .trace
        .columns
        .iter()
        .filter(|c| h.state().circuit_pins()[0].trace.column(&c.name).is_some())
        .count();
    assert!(shared >= 3, "{shared} columns shared");
}

#[test]
fn a_circuits_sweep_runs_in_the_background_and_each_point_is_the_direct_run() {
    use hydrodrive_core::circuit::Circuit;
    use hydrodrive_core::circuit::sim::{CircuitSimulation, CircuitSummary};
    let mut h = harness_of_size("paper-160-ideal", RunMode::Transient, [1100.0, 700.0]);
    open_circuit(&mut h, "circuit-water-hammer");
    h.get_by_label("Sweep").click();
    h.run_steps(2);
    {
        let sweep = &mut h.state_mut().circuit_mut().expect("open").sweep;
        sweep.key = "pipe.length_m".to_owned();
        (sweep.from, sweep.to, sweep.count) = (20.0, 60.0, 3);
    }
    h.run_steps(2);
    h.get_by_label("Run sweep (3 runs)").click();
    h.run_steps(1);
    for _ in 0..600 {
        if !h.state_mut().circuit_mut().expect("open").sweep.running() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.run_steps(1);
    }
    h.run_steps(2);
    let panel = h.state().circuit().expect("open");
    let sweep = &panel.sweep;
    assert!(sweep.error.is_none(), "{:?}", sweep.error);
    assert_eq!(sweep.points.len(), 3);
    assert_eq!(
        sweep.figure, "peak_p1_mpa",
        "the first node's peak to start with"
    );
    // Each point is the circuit run at that length, as `run --set pipe.length_m=…` makes it.
    for (p, length) in sweep.points.iter().zip([20.0, 40.0, 60.0]) {
        assert!((p.x - length).abs() < 1e-12);
        let preset = PresetSource::find("circuit-water-hammer")
            .and_then(|s| s.resolve_circuit(&[("pipe.length_m".to_owned(), format!("{length}"))]))
            .expect("resolves");
        let direct = CircuitSummary::of(
            &CircuitSimulation::run(Circuit::build(&preset, "direct").expect("builds"))
                .expect("runs"),
        );
        let got = p.summary.as_ref().expect("ran");
        assert_eq!(got.nodes, direct.nodes, "at {length} m");
    }
    // A shorter line, a higher peak at the pump (40.1, 32.4 and … MPa: `sweep` on the CLI).
    let peaks: Vec<f64> = sweep
        .points
        .iter()
        .map(|p| p.summary.as_ref().expect("ran").nodes[0].peak_mpa)
        .collect();
    assert!(peaks[0] > peaks[1], "{peaks:?}");
    h.get_by_label_contains("figure");
}

#[test]
fn a_circuits_sensitivity_table_ranks_any_figure_and_each_value_is_two_direct_runs() {
    use hydrodrive_core::circuit::Circuit;
    use hydrodrive_core::circuit::figures::CircuitFigure;
    use hydrodrive_core::circuit::sim::{CircuitSimulation, CircuitSummary};
    use hydrodrive_core::sensitivity::{RELATIVE_STEP, SENSITIVITY_REL_TOL, circuit_parameters};
    let mut h = harness_of_size("paper-160-ideal", RunMode::Transient, [1100.0, 700.0]);
    open_circuit(&mut h, "circuit-cylinder");
    h.get_by_label("Sensitivity").click();
    h.run_steps(2);
    h.get_by_label("Make the table").click();
    h.run_steps(1);
    assert!(
        h.state_mut()
            .circuit_mut()
            .expect("open")
            .sensitivity
            .running(),
        "in the background"
    );
    for _ in 0..1500 {
        if !h
            .state_mut()
            .circuit_mut()
            .expect("open")
            .sensitivity
            .running()
        {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.run_steps(1);
    }
    h.run_steps(2);
    let shipped = PresetSource::find("circuit-cylinder")
        .and_then(|s| s.resolve_circuit(&[]))
        .expect("ships");
    {
        let panel = &h.state().circuit().expect("open").sensitivity;
        assert!(panel.error.is_none(), "{:?}", panel.error);
        let (table, _) = panel.table.as_ref().expect("made");
        // Every figure of the circuit, all from one pair of runs per parameter.
        let all = CircuitFigure::all(&Circuit::build(&shipped, "test").expect("builds"));
        assert_eq!(table.figures.len(), all.len());
        assert_eq!(table.solves, 1 + 2 * circuit_parameters(&shipped).len());
    }
    // Rank by the energy the relief valve turns to heat (against the end stop), and show the
    // lift's force at the end beside it: picked in the view, no new runs.
    h.get_by_role_and_label(egui::accesskit::Role::ComboBox, "rank by")
        .click();
    h.run_steps(2);
    h.get_by_label("energy taken by relief [kJ]").scroll_to_me();
    h.run_steps(3);
    h.get_by_label("energy taken by relief [kJ]").click();
    h.run_steps(2);
    h.get_by_label_contains("figures shown").click();
    h.run_steps(2);
    h.get_by_label("f_lift_kn at the end [kN]").scroll_to_me();
    h.run_steps(3);
    h.get_by_label("f_lift_kn at the end [kN]").click();
    h.run_steps(2);
    for node in ["p1", "pb"] {
        let peak = format!("peak pressure of node {node} [MPa]");
        h.get_by_label(&peak).scroll_to_me();
        h.run_steps(3);
        h.get_by_label(&peak).click();
        h.run_steps(2);
    }
    h.key_press(egui::Key::Escape);
    h.run_steps(2);
    assert!(!h.state().circuit().expect("open").sensitivity.running());
    let (energy, force) = {
        let panel = &h.state().circuit().expect("open").sensitivity;
        assert_eq!(panel.rank_by, "energy_relief_kj");
        assert_eq!(
            panel.columns.as_deref(),
            Some(&["peak_pa_mpa".to_owned(), "end_f_lift_kn".to_owned()][..]),
            "the figures shown beside it"
        );
        let (table, _) = panel.table.as_ref().expect("made");
        let of = |key: &str| {
            table
                .figures
                .iter()
                .find(|f| f.figure.key() == key)
                .unwrap_or_else(|| panic!("no {key}"))
                .clone()
        };
        (of("energy_relief_kj"), of("end_f_lift_kn"))
    };
    h.get_by_label("energy_relief_kj");
    h.get_by_label("end_f_lift_kn");
    // The rows in the ranked figure's order, by |S|: the first two drawn one above the other.
    let (first, second) = (&energy.entries[0], &energy.entries[1]);
    assert!(first.value.expect("S").abs() >= second.value.expect("S").abs());
    assert!(
        h.get_by_label(&first.key).rect().top() < h.get_by_label(&second.key).rect().top(),
        "{} ranks above {}",
        first.key,
        second.key
    );
    h.get_by_label("F = 7.156 kJ");
    // Each S is the central difference of two runs made here, at the key ± the table's step
    // and its tolerance, each figure read from the run's summary as `hydrodrive run` makes it.
    let run = |key: &str, x: f64| -> CircuitSummary {
        let p = PresetSource::find("circuit-cylinder")
            .and_then(|src| {
                src.resolve_circuit(&[
                    (key.to_owned(), format!("{x}")),
                    ("run.rel_tol".to_owned(), format!("{SENSITIVITY_REL_TOL}")),
                ])
            })
            .expect("resolves");
        CircuitSummary::of(
            &CircuitSimulation::run(Circuit::build(&p, "direct").expect("builds")).expect("runs"),
        )
    };
    let relief_kj = |s: &CircuitSummary| {
        s.energy
            .iter()
            .find(|e| e.element == "relief")
            .expect("relief")
            .kj
    };
    let lift_kn = |s: &CircuitSummary| {
        s.end
            .iter()
            .find(|e| e.column == "f_lift_kn")
            .expect("f_lift_kn")
            .value
    };
    let x = shipped.value(&first.key).expect("a numeric key");
    let step = RELATIVE_STEP * x.abs();
    let (up, centre, down) = (
        run(&first.key, x + step),
        run(&first.key, x),
        run(&first.key, x - step),
    );
    for (figure, read) in [
        (&energy, &relief_kj as &dyn Fn(&CircuitSummary) -> f64),
        (&force, &lift_kn),
    ] {
        let direct = x / read(&centre) * (read(&up) - read(&down)) / (2.0 * step);
        let e = figure
            .entries
            .iter()
            .find(|e| e.key == first.key)
            .expect("an entry");
        assert!(!e.per_unit && !e.one_sided, "{e:?}");
        let s = e.value.expect("S");
        assert!(
            (s - direct).abs() <= 1e-6 * direct.abs().max(1e-3),
            "{}: S to {} {s}, two direct runs {direct}",
            figure.figure.key(),
            first.key
        );
        // The base value the view shows is the direct run's.
        assert_eq!(figure.value, Some(read(&centre)));
    }
    snapshot(&mut h, "circuit_sensitivity_view");
}
