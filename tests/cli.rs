//! The command line as a user runs it: the built binary, its output and its exit status.

#[path = "common/viewer.rs"]
mod viewer;

use std::process::{Command, Output};
use viewer::silent_viewer;

fn hydrodrive(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hydrodrive"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}
fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("hydrodrive-cli-{}-{name}", std::process::id()))
}

#[test]
fn run_prints_a_readable_summary() {
    let o = hydrodrive(&["run"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for needle in [
        "paper-160-ideal",
        "peak p1",
        "MPa",
        "t_close",
        "steady n2",
        "rpm",
        "rhs evaluations",
        "wall time",
    ] {
        assert!(text.contains(needle), "missing '{needle}' in\n{text}");
    }
}

#[test]
fn run_json_is_one_object_with_the_figures() {
    let o = hydrodrive(&["run", "--preset", "paper-630-ideal", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).expect("one JSON object");
    let peak = v["peak_p1_mpa"].as_f64().expect("peak");
    assert!((50.0..70.0).contains(&peak), "{peak}");
    assert!(v["stages"]["t_close_s"].as_f64().is_some());
    assert!(v["solver"]["rhs_evals"].as_u64().expect("count") > 0);
    assert!((v["steady_m2_nm"]["mean"].as_f64().expect("m2") - 1430.0).abs() < 5.0);
}

#[test]
fn csv_has_the_contract_columns_and_one_row_per_sample() {
    let path = temp("trace.csv");
    let o = hydrodrive(&[
        "run",
        "--t-end",
        "0.2",
        "--csv",
        path.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&path).expect("written");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t_s,p1_mpa,m2_nm,n2_rpm,q1_lpm,q2_lpm,q3_lpm,valve_x_mm,e_mpa,mc_nm,stage")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse().expect("numbers")).collect())
        .collect();
    assert_eq!(rows.len(), 401, "0 … 0.2 s every 0.5 ms");
    assert!(rows.iter().all(|r| r.len() == 11));
    let peak = rows.iter().map(|r| r[1]).fold(0.0, f64::max);
    assert!(peak > 70.0, "the start-up peak is in the CSV: {peak} MPa");
    assert!(
        rows.iter().any(|r| (r[10] - 2.0).abs() < 1e-9),
        "stage 2 appears"
    );
    let _ = std::fs::remove_file(&path);
}

#[test]
fn presets_lists_every_shipped_preset() {
    let o = hydrodrive(&["presets"]);
    assert!(o.status.success());
    let text = stdout(&o);
    let shipped = hydrodrive_core::params::SHIPPED_PRESETS
        .iter()
        .chain(hydrodrive_core::circuit::SHIPPED_CIRCUITS);
    for name in shipped.clone().map(|(n, _)| *n) {
        assert!(text.contains(name), "{name} missing");
    }
    assert_eq!(text.lines().count(), shipped.count());
}

#[test]
fn presets_show_reads_back_unchanged() {
    let o = hydrodrive(&[
        "presets",
        "show",
        "paper-630-operating",
        "--set",
        "fluid.air_content_pct=3",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let path = temp("resolved.toml");
    std::fs::write(&path, stdout(&o)).expect("write");
    let again = hydrodrive(&["presets", "show", path.to_str().expect("utf-8")]);
    assert!(again.status.success(), "{}", stderr(&again));
    assert_eq!(stdout(&again), stdout(&o), "byte for byte");
    assert!(stdout(&o).contains("air_content_pct = 3.0"));
    let a = hydrodrive(&["run", "--preset", path.to_str().expect("utf-8"), "--json"]);
    let b = hydrodrive(&[
        "run",
        "--preset",
        "paper-630-operating",
        "--set",
        "fluid.air_content_pct=3",
        "--json",
    ]);
    let strip = |o: &Output| {
        let mut v: serde_json::Value = serde_json::from_str(stdout(o).trim()).expect("json");
        v["wall_time_s"] = serde_json::Value::Null;
        v
    };
    assert_eq!(
        strip(&a),
        strip(&b),
        "the file runs exactly as the preset with --set"
    );
    let _ = std::fs::remove_file(&path);
}

#[test]
fn bad_input_exits_2_with_one_clear_message() {
    let cases: [(&[&str], &[&str]); 5] = [
        (
            &["run", "--set", "valve.spring=3"],
            &["unknown key 'spring'", "[valve]"],
        ),
        (
            &["run", "--set", "fluid.air_content_pct=100"],
            &["fluid.air_content_pct", "100", "%", "allowed"],
        ),
        (
            &["run", "--set", "valve.diameter_mm=wide"],
            &["diameter_mm"],
        ),
        (
            &["run", "--preset", "nosuch"],
            &["unknown preset 'nosuch'", "paper-160-ideal"],
        ),
        (
            &["run", "--preset", "/nonexistent/p.toml"],
            &["/nonexistent/p.toml", "cannot read"],
        ),
    ];
    for (args, needles) in cases {
        let o = hydrodrive(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let msg = stderr(&o);
        assert_eq!(msg.trim().lines().count(), 1, "one line: {msg}");
        for n in needles {
            assert!(msg.contains(n), "{args:?}: '{n}' missing in {msg}");
        }
        assert!(!msg.contains("panicked"), "{msg}");
    }
}

#[test]
fn an_unwritable_csv_is_reported_before_the_run() {
    let o = hydrodrive(&["run", "--csv", "/nonexistent-dir/out.csv"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("/nonexistent-dir/out.csv"),
        "{}",
        stderr(&o)
    );
    assert!(stdout(&o).is_empty(), "nothing was run");
}

#[test]
fn reproduce_passes_and_writes_figures() {
    let dir = temp("figs");
    let o = hydrodrive(&["reproduce", "--out", dir.to_str().expect("utf-8")]);
    assert!(o.status.success(), "{}\n{}", stdout(&o), stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("peak p1") && !text.contains("FAIL"), "{text}");
    assert!(
        text.ends_with('\n'),
        "the last table line ends with its newline"
    );
    assert!(stderr(&o).contains("wrote 10 figures"), "{}", stderr(&o));
    let names: Vec<String> = std::fs::read_dir(&dir)
        .expect("folder")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    for ext in [".png", ".svg"] {
        assert_eq!(
            names.iter().filter(|n| n.ends_with(ext)).count(),
            10,
            "{names:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn without_a_display_the_explorer_says_so_in_one_line() {
    for args in [&[][..], &["gui", "--preset", "paper-630-ideal"][..]] {
        let o = Command::new(env!("CARGO_BIN_EXE_hydrodrive"))
            .args(args)
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .expect("runs");
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let msg = stderr(&o);
        assert_eq!(msg.trim().lines().count(), 1, "one line: {msg}");
        assert!(
            msg.contains("no display") && msg.contains("hydrodrive run"),
            "{msg}"
        );
        assert!(
            !msg.contains("panicked") && !msg.contains("backtrace"),
            "{msg}"
        );
    }
}

#[test]
fn connect_without_a_viewer_fails_at_once_with_one_line() {
    let started = std::time::Instant::now();
    let o = hydrodrive(&["run", "--connect", "rerun+http://127.0.0.1:9/proxy"]);
    assert_eq!(o.status.code(), Some(1));
    let msg = stderr(&o);
    assert!(
        msg.contains("no Rerun viewer is listening at rerun+http://127.0.0.1:9/proxy"),
        "{msg}"
    );
    assert_eq!(msg.trim().lines().count(), 1, "{msg}");
    assert!(
        started.elapsed() < std::time::Duration::from_secs(10),
        "no hang: {:?}",
        started.elapsed()
    );
    assert!(
        stdout(&o).contains("peak p1"),
        "the run itself still reports"
    );
}

/// A "viewer" that takes the connection and never answers: the run still reports, and the
/// stream gives up with one line after its timeout instead of hanging.
#[test]
fn connect_to_a_viewer_that_never_answers_gives_up_with_one_line() {
    let url = silent_viewer();
    let started = std::time::Instant::now();
    let o = hydrodrive(&["run", "--connect", &url]);
    let took = started.elapsed();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let msg = stderr(&o);
    assert_eq!(msg.trim().lines().count(), 1, "{msg}");
    assert!(msg.contains(&url), "{msg}");
    assert!(
        took < std::time::Duration::from_secs(20),
        "no hang: {took:?}"
    );
    assert!(
        stdout(&o).contains("peak p1"),
        "the run itself still reports"
    );
}

/// `--repeat N` solves N times and reports the fastest; the figures are the same run's, and a
/// repeat of 0 is refused as bad input.
#[test]
fn repeat_reports_the_same_run_and_refuses_zero() {
    let once = hydrodrive(&["run", "--json"]);
    let many = hydrodrive(&["run", "--json", "--repeat", "3"]);
    assert!(once.status.success() && many.status.success());
    let a: serde_json::Value = serde_json::from_str(stdout(&once).trim()).expect("json");
    let b: serde_json::Value = serde_json::from_str(stdout(&many).trim()).expect("json");
    assert_eq!(a["peak_p1_mpa"], b["peak_p1_mpa"]);
    assert_eq!(a["solver"], b["solver"]);
    assert!(b["wall_time_s"].as_f64().expect("a time") > 0.0);
    let zero = hydrodrive(&["run", "--repeat", "0"]);
    assert_eq!(zero.status.code(), Some(2), "{}", stderr(&zero));
}

#[test]
fn a_reader_that_goes_away_ends_the_output_quietly() {
    // `hydrodrive sweep … | head -1`: a table far larger than a pipe's buffer, whose reader
    // closes its end at once. No panic, no backtrace, status 0.
    let mut child = Command::new(env!("CARGO_BIN_EXE_hydrodrive"))
        .args([
            "sweep",
            "--vary",
            "fluid.air_content_pct=0:20:1500",
            "--set",
            "run.t_end_s=0.002",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("runs");
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("ends");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "status {:?}: {err}", out.status);
    assert!(
        !err.contains("panicked") && !err.contains("Broken pipe"),
        "stderr: {err}"
    );
}

#[test]
fn a_stalled_drive_reads_as_stalled() {
    // 1750 N·m is far above what the 25.6 MPa valve lets the motor give: the shaft stalls.
    let o = hydrodrive(&["run", "--set", "load.torque_nm=1750"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    // Round-off of a shaft at rest (−3e-20 rpm) is no speed, and prints without a sign.
    assert!(out.contains("steady n2         0.0 rpm"), "{out}");
    // A flat steady window has no spectral peak, only round-off a billionth of its level.
    assert!(out.contains("spectrum peaks    p1 flat, M2 flat"), "{out}");
    assert!(
        stderr(&o).contains("below the 76.4 MPa the load needs"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn sensitivity_ranks_every_parameter_per_figure_with_json() {
    let o = hydrodrive(&["sensitivity", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("one JSON object");
    assert_eq!(v["preset"], "paper-160-ideal");
    let peak = &v["sensitivity"]["peak_p1_mpa"];
    let air = peak["fluid.air_content_pct"].as_f64().expect("a number");
    assert!(
        air < 0.0,
        "air softens the fluid and lowers the peak: S = {air}"
    );
    assert!(v["sensitivity"]["t_close_s"].is_object());
    assert!(
        v["per_unit"]["peak_p1_mpa"]
            .as_array()
            .is_some_and(|a| a.iter().any(|k| k == "load.ripple_nm")),
        "a parameter at 0 is per unit"
    );
    let o = hydrodrive(&["sensitivity", "--top", "3"]);
    let text = stdout(&o);
    assert!(
        o.status.success()
            && text.contains("peak p1 [MPa] = 85.77")
            && text.contains("valve.diameter_mm")
            && text.contains("smaller not shown"),
        "{text}"
    );
}

#[test]
fn fit_recovers_a_value_from_a_recording_and_refuses_bad_data_in_one_line() {
    let data = temp("measured.csv");
    let o = hydrodrive(&[
        "run",
        "--set",
        "fluid.air_content_pct=1.5",
        "--csv",
        data.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = temp("fitted.toml");
    let o = hydrodrive(&[
        "fit",
        "--data",
        data.to_str().expect("utf-8"),
        "--free",
        "fluid.air_content_pct",
        "--json",
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("one JSON object");
    let air = v["fitted"]["fluid.air_content_pct"]["value"]
        .as_f64()
        .expect("a value");
    assert!((air - 1.5).abs() < 1e-3, "{air}");
    let ci = v["fitted"]["fluid.air_content_pct"]["ci95"]
        .as_array()
        .expect("an interval");
    assert!(ci[0].as_f64() <= Some(air) && Some(air) <= ci[1].as_f64());
    assert!(v["rms"]["p1_mpa"].is_number() && v["solves"].as_u64() > Some(1));
    let fitted = hydrodrive_core::params::PresetSource::find(out.to_str().expect("utf-8"))
        .and_then(|s| s.resolve(&[]))
        .expect("the fitted preset reads back");
    assert!((fitted.fluid.air_content_pct - air).abs() < 1e-12);
    assert!(
        (fitted.run.rel_tol - 1e-5).abs() < 1e-18,
        "the preset's own tolerance"
    );

    // A fit stopped before it converges says so, with its best point, and exits 1.
    let o = hydrodrive(&[
        "fit",
        "--data",
        data.to_str().expect("utf-8"),
        "--free",
        "fluid.air_content_pct,valve.damping_n_s_per_m",
        "--max-runs",
        "2",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("did NOT converge") && text.contains("its best point"),
        "{text}"
    );

    for (text, needle) in [
        ("t_s,p1_mpa\n0,1\n0.1,NaN\n", "row 3, column p1_mpa"),
        ("t_s,p1_mpa\n0,1\n0,2\n", "time must increase"),
        ("t_s,pressure\n0,1\n", "unknown column 'pressure'"),
        ("t_s\n0\n1\n", "no column the model has"),
    ] {
        std::fs::write(&data, text).expect("written");
        let o = hydrodrive(&[
            "fit",
            "--data",
            data.to_str().expect("utf-8"),
            "--free",
            "fluid.air_content_pct",
        ]);
        assert_eq!(o.status.code(), Some(2), "{text}");
        let err = stderr(&o);
        assert!(err.contains(needle) && err.lines().count() == 1, "{err}");
    }
    let _ = std::fs::remove_file(&data);
    let _ = std::fs::remove_file(&out);
}

/// A circuit's fit through the binary: a recording made by `run --csv` of the cylinder lifting
/// 25 kN (not 19.62), fitted from the preset's own load; `--out` writes a circuit preset that
/// reloads to the preset with the fitted load, and runs to the recording's run; a key or a
/// column the circuit does not have is refused in one line naming it.
#[test]
fn a_circuit_fit_recovers_a_load_and_writes_a_preset_that_reloads() {
    use hydrodrive_core::params::PresetSource;
    let data = temp("cylinder-measured.csv");
    let data_path = data.to_str().expect("utf-8");
    let run = |sets: &[&str], extra: &[&str]| {
        let mut args = vec![
            "run",
            "--preset",
            "circuit-cylinder",
            "--set",
            "run.t_end_s=1",
        ];
        for s in sets {
            args.extend(["--set", s]);
        }
        args.extend(extra);
        let o = hydrodrive(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        stdout(&o)
    };
    // Recorded at the fit's own tolerance, so that the model at the truth is the recording.
    let truth = run(
        &["lift.load_n=25000", "run.rel_tol=1e-8"],
        &["--csv", data_path, "--json"],
    );
    let out = temp("cylinder-fitted.toml");
    let fit = |free: &str, data: &str, extra: &[&str]| {
        let mut args = vec![
            "fit",
            "--preset",
            "circuit-cylinder",
            "--set",
            "run.t_end_s=1",
            "--data",
            data,
            "--free",
            free,
        ];
        args.extend(extra);
        hydrodrive(&args)
    };
    let o = fit(
        "lift.load_n",
        data_path,
        &["--json", "--out", out.to_str().expect("utf-8")],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("one JSON object");
    let load = &v["fitted"]["lift.load_n"];
    let value = load["value"].as_f64().expect("a value");
    assert!((value / 25_000.0 - 1.0).abs() < 1e-6, "{value}");
    let ci = load["ci95"].as_array().expect("an interval");
    // A recording without noise: its interval is the solver's, about the fitted value.
    assert!(
        ci[0].as_f64() <= Some(value) && Some(value) <= ci[1].as_f64(),
        "{ci:?}"
    );
    assert_eq!(load["start"].as_f64(), Some(19_620.0));
    assert_eq!(load["unit"], "N");
    assert!(
        v["converged"] == true && v["rms"]["p_pa_mpa"].is_number(),
        "{v}"
    );
    let header = std::fs::read_to_string(&data).expect("written");
    let columns = header.lines().next().expect("a header").split(',').count() - 1;
    assert!(
        v["sigma"].as_array().is_some_and(|s| s.len() == columns),
        "every column of the recording weighed: {}",
        v["sigma"]
    );

    let fitted = PresetSource::find(out.to_str().expect("utf-8"))
        .and_then(|s| s.resolve_circuit(&[]))
        .expect("the fitted preset reads back as a circuit");
    let mut want = PresetSource::find("circuit-cylinder")
        .and_then(|s| s.resolve_circuit(&[("run.t_end_s".to_owned(), "1".to_owned())]))
        .expect("ships");
    want.set_number("lift.load_n", value, "want")
        .expect("a key");
    want.description = fitted.description.clone();
    assert!(
        fitted.description.contains("fitted to"),
        "{}",
        fitted.description
    );
    assert_eq!(
        fitted, want,
        "the preset with the fitted load, its own tolerance"
    );
    // Its run is the recording's run (at the recording's tolerance, the fitted load).
    let rerun = hydrodrive(&[
        "run",
        "--preset",
        out.to_str().expect("utf-8"),
        "--set",
        "run.rel_tol=1e-8",
        "--json",
    ]);
    assert!(rerun.status.success(), "{}", stderr(&rerun));
    let peak = |text: &str| -> f64 {
        let v: serde_json::Value = serde_json::from_str(text.trim()).expect("JSON");
        v["nodes"]
            .as_array()
            .and_then(|n| n.iter().find(|n| n["node"] == "pa"))
            .and_then(|n| n["peak_mpa"].as_f64())
            .expect("pa's peak")
    };
    let (a, b) = (peak(&stdout(&rerun)), peak(&truth));
    assert!((a / b - 1.0).abs() < 1e-6, "peak pa {a} against {b} MPa");

    let o = fit("lift.load_n", data_path, &[]);
    let text = stdout(&o);
    assert!(
        o.status.success()
            && text.starts_with("fit of circuit-cylinder to ")
            && text.contains("converged")
            && text.contains("lift.load_n")
            && text.contains("residual RMS: p_p1_mpa"),
        "{text}"
    );

    let bad = temp("cylinder-bad.csv");
    std::fs::write(&bad, "t_s,x_lift_mm,x_ram_mm\n0,0,0\n").expect("written");
    for (free, data, needle) in [
        (
            "lift.load_n,lift.lod_n",
            data_path,
            "free parameter 'lift.lod_n': not a numeric key of circuit-cylinder; the keys of lift are",
        ),
        (
            "lift.load_n",
            bad.to_str().expect("utf-8"),
            "unknown column 'x_ram_mm'",
        ),
    ] {
        let o = fit(free, data, &[]);
        assert_eq!(o.status.code(), Some(2), "{free}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.contains(needle) && err.trim().lines().count() == 1,
            "{err}"
        );
    }
    for f in [&data, &out, &bad] {
        let _ = std::fs::remove_file(f);
    }
}

#[test]
fn a_circuit_runs_with_its_columns_and_its_summary() {
    let path = temp("hammer.csv");
    let o = hydrodrive(&[
        "run",
        "--preset",
        "circuit-water-hammer",
        "--csv",
        path.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for needle in [
        "circuit-water-hammer",
        "peak [MPa]",
        "p2",
        "n_motor_rpm",
        "mode changes",
    ] {
        assert!(text.contains(needle), "missing '{needle}' in\n{text}");
    }
    let csv = std::fs::read_to_string(&path).expect("written");
    let header = csv.lines().next().expect("a header");
    assert!(
        header.starts_with("t_s,p_p1_mpa,p_p2_mpa,p_pa_mpa,q_pump_lpm,q_relief_lpm,x_relief_mm"),
        "{header}"
    );
    for column in [
        "q_pipe_a_lpm",
        "q_pipe_b_lpm",
        "x_valve_mm",
        "n_motor_rpm",
        "m_motor_nm",
    ] {
        assert!(
            header.split(',').any(|c| c == column),
            "{column} in {header}"
        );
    }
    // 1.5 s at 0.2 ms: 7501 rows and the header.
    assert_eq!(csv.lines().count(), 7502);
    let _ = std::fs::remove_file(&path);
    let o = hydrodrive(&["run", "--preset", "circuit-cylinder", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).expect("one JSON object");
    assert_eq!(v["nodes"][0]["node"], "p1");
    assert!(v["events"].as_array().is_some_and(|e| !e.is_empty()));
}

#[test]
fn presets_show_of_a_circuit_reads_back_to_the_same_run() {
    let o = hydrodrive(&[
        "presets",
        "show",
        "circuit-meter-in",
        "--set",
        "meter.diameter_mm=2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let toml = stdout(&o);
    assert!(
        toml.contains("[[element]]") && toml.contains("diameter_mm = 2.0"),
        "{toml}"
    );
    let file = temp("circuit.toml");
    std::fs::write(&file, &toml).expect("written");
    let (a, b) = (temp("a.csv"), temp("b.csv"));
    let o = hydrodrive(&[
        "run",
        "--preset",
        "circuit-meter-in",
        "--set",
        "meter.diameter_mm=2",
        "--csv",
        a.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = hydrodrive(&[
        "run",
        "--preset",
        file.to_str().expect("utf-8"),
        "--csv",
        b.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&a).expect("a"),
        std::fs::read(&b).expect("b"),
        "the shown circuit runs the same"
    );
    for f in [file, a, b] {
        let _ = std::fs::remove_file(f);
    }
}

/// A knob turned in the middle of a circuit's run: the CSV is the unchanged run's up to the
/// change and goes on to the changed circuit's speed (half the throttle, half the speed).
#[test]
fn a_circuit_takes_a_change_in_the_middle_of_its_run() {
    let (a, b) = (temp("whole.csv"), temp("changed.csv"));
    let o = hydrodrive(&[
        "run",
        "--preset",
        "circuit-meter-in",
        "--csv",
        a.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = hydrodrive(&[
        "run",
        "--preset",
        "circuit-meter-in",
        "--change",
        "1.0:meter.opening_pct=50",
        "--csv",
        b.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let read = |f: &std::path::Path| -> Vec<Vec<f64>> {
        let text = std::fs::read_to_string(f).expect("written");
        text.lines()
            .skip(1)
            .map(|l| l.split(',').map(|v| v.parse().expect("a number")).collect())
            .collect()
    };
    let head = std::fs::read_to_string(&a).expect("written");
    let v = head
        .lines()
        .next()
        .expect("a header")
        .split(',')
        .position(|c| c == "v_ram_m_s")
        .expect("v_ram_m_s");
    let (whole, changed) = (read(&a), read(&b));
    assert_eq!(whole.len(), changed.len());
    // 1 ms samples: up to 0.9 s the same; from 1.5 s to 2 s half the speed.
    assert_eq!(whole[..900], changed[..900]);
    let speed = |rows: &[Vec<f64>]| rows.iter().map(|r| r[v]).sum::<f64>() / rows.len() as f64;
    let ratio = speed(&changed[1500..2000]) / speed(&whole[500..900]);
    assert!((ratio - 0.5).abs() < 0.01, "{ratio}");
    for f in [a, b] {
        let _ = std::fs::remove_file(f);
    }
}

#[test]
fn bad_circuits_and_what_takes_no_circuit_exit_2_with_one_line() {
    let file = temp("bad.toml");
    std::fs::write(
        &file,
        "[[element]]\nid = \"pump\"\nkind = \"pump\"\nin = \"tank\"\nout = \"p1\"\n\n\
         [[element]]\nid = \"hose\"\nkind = \"line\"\na = \"p1\"\nb = \"p2\"\n",
    )
    .expect("written");
    let path = file.to_str().expect("utf-8");
    let cases: [(&[&str], &str); 10] = [
        (&["run", "--preset", path], "element 'hose'"),
        (
            &[
                "run",
                "--preset",
                "circuit-water-hammer",
                "--change",
                "0.5:pipe.segments=8",
            ],
            "--change at 0.5 s: pipe.segments=8: it changes the circuit's states",
        ),
        (
            &[
                "run",
                "--preset",
                "circuit-water-hammer",
                "--change",
                "0.5:pipe.length_m=-3",
            ],
            "pipe.length_m = -3 m is out of range",
        ),
        (
            &[
                "run",
                "--preset",
                "circuit-water-hammer",
                "--change",
                "9:pipe.length_m=30",
            ],
            "the run ends at",
        ),
        (
            &[
                "run",
                "--preset",
                "circuit-cylinder",
                "--set",
                "lift.stroke_mm=-1",
            ],
            "lift.stroke_mm = -1 mm is out of range",
        ),
        (
            &[
                "run",
                "--preset",
                "circuit-cylinder",
                "--set",
                "lift.lenght_m=1",
            ],
            "no parameter 'lenght_m'",
        ),
        (
            &[
                "sweep",
                "--preset",
                "circuit-water-hammer",
                "--vary",
                "pipe.lenght_m=1,2",
            ],
            "'pipe.lenght_m' is not a numeric key of circuit-water-hammer",
        ),
        (
            &[
                "sweep",
                "--preset",
                "circuit-cylinder",
                "--vary",
                "preset=circuit-cylinder,circuit-meter-in",
            ],
            "its sweep varies its own keys",
        ),
        (
            &[
                "sensitivity",
                "--preset",
                "circuit-cylinder",
                "--figure",
                "peak_nowhere_mpa",
            ],
            "'peak_nowhere_mpa' is not a figure of circuit-cylinder",
        ),
        (
            &[
                "fit",
                "--preset",
                path,
                "--data",
                "nothing.csv",
                "--free",
                "hose.length_m",
            ],
            "element 'hose'",
        ),
    ];
    for (args, needle) in cases {
        let o = hydrodrive(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
    }
    // The explorer takes a circuit: without a display it stops for the display, not the circuit.
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_hydrodrive"))
        .args(["gui", "--preset", "circuit-cylinder"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("runs");
    let err = stderr(&o);
    assert!(
        err.contains("no display") && !err.contains("circuit of elements"),
        "{err}"
    );
    let _ = std::fs::remove_file(file);
}

/// A circuit's sweep: a row per run with the varied key and each node's peak, every figure in
/// the CSV, the chosen ones with --figure; the water hammer's surge against line length.
#[test]
fn a_circuit_sweeps_over_its_elements_keys_with_a_table_and_a_csv() {
    let path = temp("circuit-sweep.csv");
    let o = hydrodrive(&[
        "sweep",
        "--preset",
        "circuit-water-hammer",
        "--vary",
        "pipe.length_m=20:60:5",
        "--csv",
        path.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2 + 5, "{text}");
    let header: Vec<&str> = lines[0].split_whitespace().collect();
    assert_eq!(
        header,
        ["pipe.length_m", "peak_p1_mpa", "peak_p2_mpa", "peak_pa_mpa"],
        "{text}"
    );
    assert_eq!(lines[1].split_whitespace().next(), Some("m"), "{text}");
    for (line, l) in lines[2..].iter().zip(["20", "30", "40", "50", "60"]) {
        let cells: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(cells[0], l, "{text}");
        let peak: f64 = cells[2].parse().expect("a number");
        assert!(peak > 20.0 && peak < 60.0, "{text}");
    }
    let csv = std::fs::read_to_string(&path).expect("written");
    let mut rows = csv.lines();
    let head: Vec<&str> = rows.next().expect("a header").split(',').collect();
    for column in [
        "run",
        "pipe.length_m",
        "peak_p2_mpa",
        "peak_p2_time_s",
        "end_p_p2_mpa",
        "end_n_motor_rpm",
        "energy_relief_kj",
        "error",
    ] {
        assert!(head.contains(&column), "{column} in {head:?}");
    }
    assert_eq!(rows.count(), 5);
    let _ = std::fs::remove_file(path);

    let o = hydrodrive(&[
        "sweep",
        "--preset",
        "circuit-cylinder",
        "--set",
        "run.t_end_s=1.1",
        "--vary",
        "pump.feed_lpm=20,40",
        "--figure",
        "end_v_lift_m_s",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).expect("a JSON array");
    let speeds: Vec<f64> = v
        .as_array()
        .expect("an array")
        .iter()
        .map(|r| r["figures"]["end_v_lift_m_s"].as_f64().expect("a speed"))
        .collect();
    assert_eq!(speeds.len(), 2);
    assert!((speeds[1] / speeds[0] - 2.0).abs() < 0.1, "{speeds:?}");
}

/// A circuit's sensitivity: the chosen figure ranked against its elements' keys, with JSON.
#[test]
fn a_circuits_sensitivity_ranks_its_elements_keys() {
    let o = hydrodrive(&[
        "sensitivity",
        "--preset",
        "circuit-cylinder",
        "--set",
        "run.t_end_s=1.1",
        "--set",
        "lift.viscous_n_s_per_m=20000",
        "--figure",
        "end_v_lift_m_s",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).expect("one object");
    let s = &v["sensitivity"]["end_v_lift_m_s"];
    let feed = s["pump.feed_lpm"].as_f64().expect("ranked");
    assert!((feed - 1.0).abs() < 0.03, "{feed}");
    let piston = s["lift.piston_diameter_mm"].as_f64().expect("ranked");
    assert!(
        (piston + 2.0).abs() < 0.06,
        "v = Q/A: S = -2 to the bore, {piston}"
    );
    assert!(s.get("run.t_end_s").is_none() && s.get("pipe.segments").is_none());
    let o = hydrodrive(&[
        "sensitivity",
        "--preset",
        "circuit-cylinder",
        "--figure",
        "peak_pa_mpa",
        "--top",
        "3",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("peak pressure of node pa [MPa] ="), "{text}");
    // The peak is the relief valve's: its bore, spring and preload rank first.
    assert!(text.contains("relief.diameter_mm"), "{text}");
}
