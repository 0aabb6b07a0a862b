//! Runs as Rerun recordings: a file (`.rrd`) or a stream to a running viewer, one logging code.
//!
//! Layout of a recording (timeline `sim_time`, a duration):
//!
//! ```text
//! {prefix}pressure/p1  torque/m2  torque/mc ... (one entity per output, see signals.rs)
//! {prefix}stages/marks         the stage boundaries, as points on the p1 curve
//! {prefix}stages/log           the same boundaries, named, in a text log
//! {prefix}preset               the fully resolved preset (TOML), static
//! ```
//!
//! where `prefix` is empty for one run and `runs/<label>/` for each run of a sweep. A circuit of
//! elements is logged by node and element instead (`circuit/node/<name>/p`,
//! `circuit/<id>/<quantity>`, `circuit/events`, `circuit/preset` its parameter table and text,
//! `circuit/schematic` its picture), laid out by quantity family. Every
//! series is named with its unit and coloured as in the GUI (logged static), and whole columns
//! go out at once (`send_columns`), so writing costs little next to solving. A blueprint lays
//! the viewer out: one time-series view per quantity in a two-column grid, the flows together,
//! the stage log and the preset in tabs beside it.

use hydrodrive_core::circuit::sim::CircuitSimulation;
use hydrodrive_core::circuit::{Circuit, Column};
use hydrodrive_core::model::element::Quantity;
use hydrodrive_core::params::{Params, ROWS};
use hydrodrive_core::signals::Signal;
use hydrodrive_core::stages::Stages;
use hydrodrive_core::trace::Trace;
use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    Blueprint, BlueprintPanel, Grid, Horizontal, SelectionPanel, Spatial2DView, Tabs,
    TextDocumentView, TextLogView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::{RecordingStream, RecordingStreamBuilder, TimeColumn};
use std::path::Path;

/// The application id recordings carry.
pub const APP_ID: &str = "hydrodrive";
/// The timeline every sample is on.
pub const TIMELINE: &str = "sim_time";

#[derive(Debug, thiserror::Error)]
pub enum RerunError {
    #[error("Rerun: {0}")]
    Stream(#[from] rerun::RecordingStreamError),
    #[error("Rerun: cannot encode the data: {0}")]
    Serialize(#[from] rerun::SerializationError),
    #[error("cannot write {path}: {reason}")]
    Write { path: String, reason: String },
    #[error("cannot draw the circuit's schematic: {reason}")]
    Image { reason: String },
    #[error(
        "no Rerun viewer is listening at {url}; start one with `rerun` (pip install \"rerun-sdk==0.36.3\")"
    )]
    NoViewer { url: String },
    #[error("the Rerun viewer at {url} did not take the data: {reason}")]
    ViewerGone { url: String, reason: String },
    #[error("no Rerun viewer answers at {url}")]
    NotAnswering { url: String },
    #[error(
        "no Rerun viewer at {url}, and none could be started ({reason}); install one with pip install \"rerun-sdk==0.36.3\""
    )]
    NotStarted { url: String, reason: String },
    #[error("started a Rerun viewer, but nothing answers at {url} after 10 s")]
    StartedSilent { url: String },
}

/// One run to log: where it goes in the tree, its samples, stages and parameters.
pub struct RunRecord<'a> {
    /// `""` for a single run, `"runs/<label>/"` in a sweep.
    pub prefix: String,
    pub trace: &'a Trace,
    pub stages: Option<&'a Stages>,
    pub params: &'a Params,
}

/// The layout a recording opens in: the six quantities of the GUI's stacked plots as time
/// series in a grid of two columns (the flows together, the load with the motor torque), and
/// beside it the stage log and the preset in tabs. The blueprint, selection and time panels
/// start collapsed, so the plots get the window.
pub fn blueprint(prefixes: &[String]) -> Blueprint {
    let view = |title: &str, group: &str| {
        let mut contents: Vec<String> = prefixes
            .iter()
            .map(|p| format!("+ /{p}{group}/**"))
            .collect();
        match group {
            "pressure" => contents.extend(prefixes.iter().map(|p| format!("+ /{p}stages/marks"))),
            "torque" => contents.extend(prefixes.iter().map(|p| format!("+ /{p}load/**"))),
            _ => {}
        }
        TimeSeriesView::new(title).with_contents(contents).into()
    };
    let first = prefixes.first().cloned().unwrap_or_default();
    let series = Grid::new([
        view("pressure p1 [MPa]", "pressure"),
        view("torque M2, load Mc [N·m]", "torque"),
        view("speed n2 [rpm]", "speed"),
        view("flows Q1 Q2 Q3 [l/min]", "flow"),
        view("valve spool x [mm]", "valve"),
        view("bulk modulus E [MPa]", "fluid"),
    ])
    .with_grid_columns(2)
    .with_name("time series");
    let notes = Tabs::new([
        TextLogView::new("stages")
            .with_contents(prefixes.iter().map(|p| format!("+ /{p}stages/log")))
            .into(),
        TextDocumentView::new("preset")
            .with_origin(format!("/{first}preset"))
            .into(),
    ])
    .with_name("stages and preset");
    Blueprint::new(Horizontal::new([series.into(), notes.into()]).with_column_shares([3.0, 1.2]))
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
        .with_time_panel(TimePanel::new().with_state(PanelState::Collapsed))
}

/// The entity of a signal; M2 and Mc share the torque group, as in the GUI.
fn entity(prefix: &str, s: Signal) -> String {
    format!("{prefix}{}", s.entity_path())
}

/// Logs the static description of a run: series names, units and colours, and the preset.
pub fn log_run_header(rec: &RecordingStream, run: &RunRecord) -> Result<(), RerunError> {
    for s in Signal::ALL {
        let name = format!("{} [{}] {}", s.name(), s.unit(), s.description());
        let width = if s == Signal::Mc { 1.0 } else { 1.6 };
        rec.log_static(
            entity(&run.prefix, s),
            &rerun::SeriesLines::new()
                .with_names([name])
                .with_colors([s.rgb()])
                .with_widths([width]),
        )?;
    }
    rec.log_static(
        format!("{}stages/marks", run.prefix),
        &rerun::SeriesPoints::new()
            .with_names(["stage boundary"])
            .with_colors([[20, 20, 20]])
            .with_markers([rerun::components::MarkerShape::Diamond])
            .with_marker_sizes([6.0f32]),
    )?;
    let toml = run.params.to_toml();
    rec.log_static(
        format!("{}preset", run.prefix),
        &rerun::TextDocument::from_markdown(format!(
            "# {}\n\n{}\n\n{}\nThe fully resolved preset this run was made with:\n\n```toml\n{toml}```\n",
            run.params.name,
            run.params.description,
            parameter_table(run.params)
        )),
    )?;
    Ok(())
}

/// The run's parameters as a markdown table, from the parameter table's rows: symbol, value
/// with its unit, key, and where the default comes from (a value set away from the default is
/// marked).
fn parameter_table(p: &Params) -> String {
    let mut out = String::from("| symbol | value | key | default from |\n|---|---|---|---|\n");
    for row in ROWS {
        let value = row.value(p);
        let changed = if value.to_bits() == row.default.to_bits() {
            String::new()
        } else {
            format!(" (set; default {})", row.default)
        };
        out.push_str(&format!(
            "| {} | {value}{} | `{}` | {}: {}{changed} |\n",
            row.symbol,
            row.unit.suffix(),
            row.key,
            row.origin.word(),
            row.source
        ));
    }
    out
}

/// Sends rows `from..` of the trace as whole columns.
pub fn log_samples(
    rec: &RecordingStream,
    prefix: &str,
    trace: &Trace,
    from: usize,
) -> Result<(), RerunError> {
    if from >= trace.len() {
        return Ok(());
    }
    let times = || TimeColumn::new_duration_secs(TIMELINE, trace.t_s[from..].iter().copied());
    for s in Signal::ALL {
        let values: Vec<f64> = (from..trace.len()).map(|i| s.value(trace, i)).collect();
        rec.send_columns(
            entity(prefix, s),
            [times()],
            rerun::Scalars::new(values).columns_of_unit_batches()?,
        )?;
    }
    Ok(())
}

/// The stage boundaries: points on the p1 curve and named lines in a text log.
pub fn log_stages(
    rec: &RecordingStream,
    prefix: &str,
    trace: &Trace,
    stages: &Stages,
) -> Result<(), RerunError> {
    let names = [
        "stage 2 begins: valve fully open, closing from here (first maximum of the opening)",
        "stage 3 begins: t_close, the valve shuts for good",
        "stage 4 begins: t_steady, n2 within ±2 %",
    ];
    let bounds = [stages.t_open_peak_s, stages.t_close_s, stages.t_steady_s];
    let (mut times, mut p1, mut texts) = (Vec::new(), Vec::new(), Vec::new());
    for (t, name) in bounds.iter().zip(names) {
        let Some(t) = *t else { continue };
        let Some(i) = trace.index_at(t) else { continue };
        times.push(t);
        p1.push(trace.p1_pa[i] * 1e-6);
        texts.push(format!("t = {t:.4} s: {name}"));
    }
    if times.is_empty() {
        return Ok(());
    }
    rec.send_columns(
        format!("{prefix}stages/marks"),
        [TimeColumn::new_duration_secs(
            TIMELINE,
            times.iter().copied(),
        )],
        rerun::Scalars::new(p1).columns_of_unit_batches()?,
    )?;
    rec.send_columns(
        format!("{prefix}stages/log"),
        [TimeColumn::new_duration_secs(
            TIMELINE,
            times.iter().copied(),
        )],
        rerun::TextLog::update_fields()
            .with_many_text(texts)
            .columns_of_unit_batches()?,
    )?;
    Ok(())
}

/// Logs whole runs: header, samples, stages.
pub fn log_runs(rec: &RecordingStream, runs: &[RunRecord]) -> Result<(), RerunError> {
    for run in runs {
        log_run_header(rec, run)?;
        log_samples(rec, &run.prefix, run.trace, 0)?;
        if let Some(st) = run.stages {
            log_stages(rec, &run.prefix, run.trace, st)?;
        }
    }
    Ok(())
}

/// Writes `runs` as an `.rrd` with the default layout: whole or not at all (into a temporary
/// file beside it, renamed when the recording is complete).
pub fn write_rrd(path: &Path, recording_name: &str, runs: &[RunRecord]) -> Result<(), RerunError> {
    let prefixes: Vec<String> = runs.iter().map(|r| r.prefix.clone()).collect();
    save_rrd(path, recording_name, blueprint(&prefixes), |rec| {
        log_runs(rec, runs)
    })
}

/// Writes what `log` logs as an `.rrd` laid out by `layout`: whole or not at all.
fn save_rrd(
    path: &Path,
    recording_name: &str,
    layout: Blueprint,
    log: impl FnOnce(&RecordingStream) -> Result<(), RerunError>,
) -> Result<(), RerunError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.partial"));
    let fail = |reason: String| RerunError::Write {
        path: path.display().to_string(),
        reason,
    };
    let result = (|| {
        let rec = RecordingStreamBuilder::new(APP_ID)
            .recording_name(recording_name)
            .with_blueprint(layout)
            .save(&tmp)?;
        log(&rec)?;
        rec.flush_blocking().map_err(|e| fail(e.to_string()))?;
        // Dropping the last handle closes the file sink, which writes the footer.
        drop(rec);
        Ok::<(), RerunError>(())
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        fail(e.to_string())
    })
}

/// The entity of a circuit's column: `/circuit/node/<name>/p` for a node's pressure,
/// `/circuit/<id>/<quantity>[_<part>]` for an element's signal (`/circuit/pipe/q_a`).
pub fn circuit_entity(circuit: &Circuit, column: &Column) -> String {
    let q = column.quantity;
    let unit = format!("_{}", q.unit_suffix());
    let stem = column.name.strip_suffix(&unit).unwrap_or(&column.name);
    match column.element {
        None => {
            let node = stem.strip_prefix("p_").unwrap_or(stem);
            format!("circuit/node/{node}/p")
        }
        Some(i) => {
            let id = &circuit.elements[i].id;
            let rest = stem
                .strip_prefix(&format!("{}_{id}", q.prefix()))
                .unwrap_or("");
            format!("circuit/{id}/{}{rest}", q.prefix())
        }
    }
}

/// The entity of the circuit's schematic, an image logged once.
pub const CIRCUIT_SCHEMATIC: &str = "circuit/schematic";
/// The entity of the circuit's parameter table and resolved text.
pub const CIRCUIT_DOCUMENT: &str = "circuit/preset";
/// The entity of the elements' mode changes.
pub const CIRCUIT_EVENTS: &str = "circuit/events";

/// The quantity families of a circuit's signals, as the blueprint groups them: one view each,
/// titled with its unit.
pub const FAMILIES: [(Quantity, &str); 8] = [
    (Quantity::Pressure, "pressures [MPa]"),
    (Quantity::Flow, "flows [l/min]"),
    (Quantity::Position, "travels [mm]"),
    (Quantity::Velocity, "velocities [m/s]"),
    (Quantity::Speed, "speeds [rpm]"),
    (Quantity::Torque, "torques [N·m]"),
    (Quantity::Force, "forces [kN]"),
    (Quantity::Volume, "volumes [l]"),
];

/// A circuit's layout: a time-series view per quantity family it has, in a grid of two
/// columns; beside it the schematic above, and the elements' mode changes and the circuit's
/// document in tabs below.
pub fn circuit_blueprint(circuit: &Circuit) -> Blueprint {
    let columns = circuit.columns();
    let views: Vec<_> = FAMILIES
        .iter()
        .filter(|(q, _)| columns.iter().any(|c| c.quantity == *q))
        .map(|(q, title)| {
            TimeSeriesView::new(*title)
                .with_contents(
                    columns
                        .iter()
                        .filter(|c| c.quantity == *q)
                        .map(|c| format!("+ /{}", circuit_entity(circuit, c))),
                )
                .into()
        })
        .collect();
    let series = Grid::new(views)
        .with_grid_columns(2)
        .with_name("time series");
    let notes = Tabs::new([
        TextLogView::new("mode changes")
            .with_contents([format!("+ /{CIRCUIT_EVENTS}")])
            .into(),
        TextDocumentView::new("circuit")
            .with_origin(format!("/{CIRCUIT_DOCUMENT}"))
            .into(),
    ])
    .with_name("mode changes and circuit");
    let side = Vertical::new([
        Spatial2DView::new("schematic")
            .with_origin(format!("/{CIRCUIT_SCHEMATIC}"))
            .into(),
        notes.into(),
    ])
    .with_row_shares([1.0, 1.6]);
    Blueprint::new(Horizontal::new([series.into(), side.into()]).with_column_shares([3.0, 1.6]))
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
        .with_time_panel(TimePanel::new().with_state(PanelState::Collapsed))
}

/// A series' name in a circuit's recording: what the explorer's legend calls it, its unit,
/// and its CSV column, so that the two can be read side by side.
pub fn circuit_series_name(column: &Column) -> String {
    format!(
        "{} [{}] ({})",
        crate::app::circuit_view::signal_label(column),
        column.quantity.unit(),
        column.name
    )
}

/// A markdown table cell: no line breaks, no column bars.
fn cell(text: &str) -> String {
    text.replace('|', "\\|").replace('\n', " ")
}

/// The circuit's parameters as the drive's preset document has them: per element (id and
/// kind) each parameter's symbol, value and unit, key, and what it does (a value set away from
/// the kind's default is marked); the nodes' and the fluid's values; then the resolved TOML.
pub fn circuit_document(circuit: &Circuit) -> String {
    use std::fmt::Write as _;
    let preset = &circuit.preset;
    let fields = preset.numeric_fields();
    let mut out = format!("# {}\n\n{}\n\n", preset.name, preset.description);
    if !preset.lesson.is_empty() {
        let _ = write!(out, "{}\n\n", preset.lesson.trim_end());
    }
    out.push_str("## Elements\n\n");
    for e in &preset.elements {
        let ports: Vec<String> = e
            .kind
            .ports
            .iter()
            .zip(&e.ports)
            .map(|(port, node)| format!("{port} on `{node}`"))
            .collect();
        let _ = write!(
            out,
            "### `{}`: {}\n\n{}; ports {}.\n\n| symbol | value | key | what it is |\n|---|---|---|---|\n",
            e.id,
            e.kind.name,
            cell(e.kind.summary),
            ports.join(", ")
        );
        for (c, word) in e.kind.choices.iter().zip(&e.words) {
            let _ = writeln!(
                out,
                "| | {word} | `{}.{}` | {} (one of {}) |",
                e.id,
                c.field,
                cell(c.help),
                c.words.join(", ")
            );
        }
        for (r, v) in e.kind.rows.iter().zip(&e.numbers) {
            let set = if v.to_bits() == r.default.to_bits() {
                String::new()
            } else {
                format!(" (set; default {}{})", r.default, r.unit.suffix())
            };
            let _ = writeln!(
                out,
                "| {} | {v}{} | `{}.{}` | {}{set} |",
                r.symbol,
                r.unit.suffix(),
                e.id,
                r.field(),
                cell(r.help)
            );
        }
        out.push('\n');
    }
    out.push_str(
        "## Nodes\n\n| node | symbol | value | key | what it is |\n|---|---|---|---|---|\n",
    );
    for n in &preset.nodes {
        for (f, v) in fields
            .iter()
            .filter(|(f, _)| f.key.starts_with(&format!("node.{}.", n.name)))
        {
            let _ = writeln!(
                out,
                "| `{}` | {} | {v}{} | `{}` | {} |",
                n.name,
                f.symbol,
                f.unit.suffix(),
                f.key,
                cell(f.help)
            );
        }
    }
    for (title, section) in [("Fluid", "fluid."), ("Run", "run.")] {
        let _ = write!(
            out,
            "\n## {title}\n\n| symbol | value | key | default from |\n|---|---|---|---|\n"
        );
        for (f, v) in fields.iter().filter(|(f, _)| f.key.starts_with(section)) {
            // The drive's rows say where their defaults come from; the viscosity, the circuits'
            // own key, says what it does.
            let origin = hydrodrive_core::params::row(&f.key).map_or_else(
                || cell(f.help),
                |r| {
                    let set = if v.to_bits() == r.default.to_bits() {
                        String::new()
                    } else {
                        format!(" (set; default {})", r.default)
                    };
                    format!("{}: {}{set}", r.origin.word(), cell(r.source))
                },
            );
            let _ = writeln!(
                out,
                "| {} | {v}{} | `{}` | {origin} |",
                f.symbol,
                f.unit.suffix(),
                f.key
            );
        }
    }
    let _ = write!(
        out,
        "\nThe whole circuit this run was made with, resolved:\n\n```toml\n{}```\n",
        preset.to_toml()
    );
    out
}

/// Logs a circuit's run: each column as a named, coloured series under its node or element,
/// the elements' mode changes as a text log, the circuit's document, and its schematic as the
/// explorer draws it at the run's last sample (logged static: an image of where the run ended,
/// its wires in their final pressures' colours).
pub fn log_circuit(rec: &RecordingStream, sim: &CircuitSimulation) -> Result<(), RerunError> {
    let circuit = sim.circuit();
    let trace = sim.trace();
    let times = || TimeColumn::new_duration_secs(TIMELINE, trace.t_s.iter().copied());
    for (k, (column, values)) in trace.columns.iter().zip(&trace.values).enumerate() {
        let entity = circuit_entity(circuit, column);
        // The explorer's colour: the column's place among its family's, in its palette.
        let nth = trace.columns[..k]
            .iter()
            .filter(|c| c.quantity == column.quantity)
            .count();
        let colour =
            crate::app::circuit_view::PALETTE[nth % crate::app::circuit_view::PALETTE.len()];
        rec.log_static(
            entity.as_str(),
            &rerun::SeriesLines::new()
                .with_names([circuit_series_name(column)])
                .with_colors([[colour.r(), colour.g(), colour.b()]])
                .with_widths([1.6f32]),
        )?;
        let scaled: Vec<f64> = values.iter().map(|v| column.quantity.from_si(*v)).collect();
        rec.send_columns(
            entity.as_str(),
            [times()],
            rerun::Scalars::new(scaled).columns_of_unit_batches()?,
        )?;
    }
    let changes = sim.mode_changes();
    if !changes.is_empty() {
        rec.send_columns(
            CIRCUIT_EVENTS,
            [TimeColumn::new_duration_secs(
                TIMELINE,
                changes.iter().map(|c| c.t_s),
            )],
            rerun::TextLog::update_fields()
                .with_many_text(changes.iter().map(|c| {
                    format!(
                        "t = {:.4} s: {} {}",
                        c.t_s, circuit.elements[c.element].id, c.what
                    )
                }))
                .columns_of_unit_batches()?,
        )?;
    }
    rec.log_static(
        CIRCUIT_DOCUMENT,
        &rerun::TextDocument::from_markdown(circuit_document(circuit)),
    )?;
    let last = trace.t_s.len().saturating_sub(1);
    let png = super::svg::circuit_schematic_png(circuit, trace, last)
        .map_err(|reason| RerunError::Image { reason })?;
    rec.log_static(
        CIRCUIT_SCHEMATIC,
        &rerun::EncodedImage::from_file_contents(png)
            .with_media_type(rerun::components::MediaType::PNG),
    )?;
    Ok(())
}

/// Writes a circuit's run as an `.rrd` laid out by quantity family: whole or not at all.
pub fn write_circuit_rrd(path: &Path, sim: &CircuitSimulation) -> Result<(), RerunError> {
    let circuit = sim.circuit();
    save_rrd(
        path,
        &circuit.preset.name,
        circuit_blueprint(circuit),
        |rec| log_circuit(rec, sim),
    )
}

/// Streams a circuit's run to the viewer at `url`, with the same logging and layout as its
/// `.rrd`, and the same probe and timeout as [`stream_runs`].
pub fn stream_circuit(url: &str, sim: &CircuitSimulation) -> Result<(), RerunError> {
    let circuit = sim.circuit();
    stream(
        url,
        &circuit.preset.name,
        circuit_blueprint(circuit),
        |rec| log_circuit(rec, sim),
    )
}

/// `host:port` of a viewer URL such as `rerun+http://127.0.0.1:9876/proxy`.
pub fn viewer_address(url: &str) -> Option<String> {
    let rest = url.split_once("://").map_or(url, |(_, r)| r);
    let host_port = rest.split('/').next()?;
    (!host_port.is_empty()).then(|| host_port.to_owned())
}

/// Whether anything accepts connections at the viewer's address (within `timeout`).
pub fn viewer_listening(url: &str, timeout: std::time::Duration) -> bool {
    use std::net::ToSocketAddrs;
    let Some(addr) = viewer_address(url) else {
        return false;
    };
    let Ok(addrs) = addr.to_socket_addrs() else {
        return false;
    };
    addrs
        .into_iter()
        .any(|a| std::net::TcpStream::connect_timeout(&a, timeout).is_ok())
}

/// How long a stream may take to reach the viewer before it counts as gone.
pub const VIEWER_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(7);

/// Streams whole runs to the viewer at `url` and waits until it has them. A viewer that is not
/// there, or stops answering, is an error after at most [`VIEWER_TIMEOUT`], never a hang.
pub fn stream_runs(url: &str, recording_name: &str, runs: &[RunRecord]) -> Result<(), RerunError> {
    let prefixes: Vec<String> = runs.iter().map(|r| r.prefix.clone()).collect();
    stream(url, recording_name, blueprint(&prefixes), |rec| {
        log_runs(rec, runs)
    })
}

/// Streams what `log` logs, laid out by `layout`, to the viewer at `url`, and waits until it
/// has it: refused at once if nothing listens there, given up after [`VIEWER_TIMEOUT`] if it
/// stops answering.
fn stream(
    url: &str,
    recording_name: &str,
    layout: Blueprint,
    log: impl FnOnce(&RecordingStream) -> Result<(), RerunError>,
) -> Result<(), RerunError> {
    if !viewer_listening(url, std::time::Duration::from_secs(1)) {
        return Err(RerunError::NoViewer {
            url: url.to_owned(),
        });
    }
    let rec = RecordingStreamBuilder::new(APP_ID)
        .recording_name(recording_name)
        .with_blueprint(layout)
        .connect_grpc_opts(url)?;
    if let Err(e) = log(&rec) {
        // As below: a stream that may be stuck on its queue is let go, not dropped.
        std::mem::forget(rec);
        return Err(e);
    }
    match rec.flush_with_timeout(VIEWER_TIMEOUT) {
        Ok(()) => Ok(()),
        Err(e) => {
            // Dropping a stream whose viewer never answered can block on its queue: let it go.
            std::mem::forget(rec);
            Err(RerunError::ViewerGone {
                url: url.to_owned(),
                reason: e.to_string(),
            })
        }
    }
}
