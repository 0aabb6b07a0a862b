//! The writers: a written `.rrd`, decoded again with the SDK's own decoder (the entities, the
//! `sim_time` timeline, the values against the run's trace, the preset document and the stage
//! marks), and the paper's figures as PNG.

#[path = "common/viewer.rs"]
mod viewer;

use hydrodrive::record::figure::{Curve, line_chart, write_paper_figures};
use hydrodrive::record::rerun::{RunRecord, write_rrd};
use hydrodrive_core::paper::Cases;
use hydrodrive_core::params::PresetSource;
use hydrodrive_core::signals::Signal;
use hydrodrive_core::sim::Simulation;
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use std::collections::BTreeMap;
use std::io::BufReader;
use std::path::Path;
use viewer::silent_viewer;

/// What a recording holds: every temporal scalar row on `sim_time` per entity, sorted by time
/// (t s, value); the entities with static data; the text of every static text document; the
/// static series' names and images' bytes; and every text of the blueprint, by its entity.
struct Decoded {
    series: BTreeMap<String, Vec<(f64, f64)>>,
    statics: Vec<String>,
    documents: BTreeMap<String, String>,
    names: BTreeMap<String, String>,
    images: BTreeMap<String, Vec<u8>>,
    blueprint: BTreeMap<String, Vec<String>>,
}

fn decode(path: &Path) -> Decoded {
    let scalars = rerun::Scalars::descriptor_scalars().component;
    let text = rerun::TextDocument::descriptor_text().component;
    let series_names = rerun::SeriesLines::descriptor_names().component;
    let blob = rerun::EncodedImage::descriptor_blob().component;
    let (mut names, mut images) = (BTreeMap::new(), BTreeMap::new());
    let mut blueprint: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut documents = BTreeMap::new();
    let sim_time = rerun::TimelineName::from("sim_time");
    let mut series: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    let mut static_entities = Vec::new();
    let file = std::fs::File::open(path).expect("the recording exists");
    for msg in DecoderApp::decode_eager(BufReader::new(file)).expect("an rrd") {
        let LogMsg::ArrowMsg(store_id, arrow) = msg.expect("decodes") else {
            continue;
        };
        let chunk = Chunk::from_arrow_msg(&arrow).expect("a chunk");
        let entity = chunk.entity_path().to_string();
        if store_id.is_blueprint() {
            // Every text the layout holds: views' classes, names, origins and contents.
            let texts = blueprint.entry(entity).or_default();
            for d in chunk.components().component_descriptors() {
                let utf8 = chunk
                    .components()
                    .get_array(d.component)
                    .is_some_and(|a| format!("{:?}", a.values().data_type()) == "Utf8");
                if utf8 {
                    for row in chunk.iter_slices::<String>(d.component) {
                        texts.extend(row.iter().map(|s| s.as_str().to_owned()));
                    }
                }
            }
            continue;
        }
        if !store_id.is_recording() {
            continue;
        }
        if chunk.is_static() {
            for texts in chunk.iter_slices::<String>(text) {
                for s in texts {
                    documents.insert(entity.clone(), s.as_str().to_owned());
                }
            }
            for texts in chunk.iter_slices::<String>(series_names) {
                for s in texts {
                    names.insert(entity.clone(), s.as_str().to_owned());
                }
            }
            for bytes in chunk.iter_slices::<&[u8]>(blob) {
                for b in bytes {
                    images.insert(entity.clone(), b.to_vec());
                }
            }
            static_entities.push(entity);
            continue;
        }
        if !chunk.timelines().contains_key(&sim_time) {
            continue;
        }
        let rows = series.entry(entity).or_default();
        for ((t, _), v) in chunk
            .iter_component_indices(sim_time, scalars)
            .zip(chunk.iter_slices::<f64>(scalars))
        {
            rows.push((t.as_i64() as f64 * 1e-9, v[0]));
        }
    }
    for rows in series.values_mut() {
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    Decoded {
        series,
        statics: static_entities,
        documents,
        names,
        images,
        blueprint,
    }
}

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("hydrodrive-rrd-{}-{name}", std::process::id()))
}

#[test]
fn a_written_recording_holds_every_output_on_sim_time() {
    let params = PresetSource::find("paper-160-operating")
        .and_then(|s| s.resolve(&[]))
        .expect("ships");
    let sim = Simulation::run(params).expect("runs");
    let stages = sim.stages();
    let path = temp("run.rrd");
    let record = [RunRecord {
        prefix: String::new(),
        trace: sim.trace(),
        stages: Some(&stages),
        params: sim.params(),
    }];
    write_rrd(&path, "test", &record).expect("written");
    assert!(
        !path
            .with_file_name(format!(
                ".{}.partial",
                path.file_name().expect("name").to_string_lossy()
            ))
            .exists(),
        "no partial file left"
    );

    let Decoded {
        series,
        statics,
        documents,
        ..
    } = decode(&path);
    let tr = sim.trace();
    for s in Signal::ALL {
        let entity = format!("/{}", s.entity_path());
        let rows = series
            .get(&entity)
            .unwrap_or_else(|| panic!("{entity} missing; have {:?}", series.keys()));
        assert_eq!(rows.len(), tr.len(), "{entity}: one row per sample");
        for (i, &(t, v)) in rows.iter().enumerate() {
            assert!(
                (t - tr.t_s[i]).abs() < 1e-9,
                "{entity} row {i}: t = {t} vs {}",
                tr.t_s[i]
            );
            assert!(
                v.to_bits() == s.value(tr, i).to_bits(),
                "{entity} row {i}: {v} vs {}",
                s.value(tr, i)
            );
        }
        assert!(
            statics.contains(&entity),
            "{entity} has its name and colour (static SeriesLines)"
        );
    }
    let marks = series.get("/stages/marks").expect("stage marks");
    assert_eq!(marks.len(), 3, "three boundaries: {marks:?}");
    assert!(
        (marks[1].0 - stages.t_close_s.expect("closes")).abs() < 1e-9,
        "t_close is marked"
    );
    let doc = documents
        .get("/preset")
        .expect("the preset is a static text document");
    let toml = sim.params().to_toml();
    assert!(
        doc.contains(&toml),
        "the document holds the fully resolved preset:\n{doc}"
    );
    let _ = std::fs::remove_file(&path);
}

/// Runs `hydrodrive run --preset <name>` with an `.rrd` and a CSV beside it; returns both
/// decoded, the CSV as its header and rows.
fn record_circuit(name: &str) -> (Decoded, Vec<String>, Vec<Vec<f64>>) {
    let (rrd, csv) = (temp(&format!("{name}.rrd")), temp(&format!("{name}.csv")));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_hydrodrive"))
        .args(["run", "--preset", name, "--rrd"])
        .arg(&rrd)
        .arg("--csv")
        .arg(&csv)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let d = decode(&rrd);
    let text = std::fs::read_to_string(&csv).expect("csv");
    let header: Vec<String> = text
        .lines()
        .next()
        .expect("header")
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().expect("a number")).collect())
        .collect();
    let _ = std::fs::remove_file(&rrd);
    let _ = std::fs::remove_file(&csv);
    (d, header, rows)
}

/// Every shipped circuit's recording: each CSV column under its node or element on `sim_time`
/// with the CSV's very values, its name and unit; no other series; the blueprint's view per
/// quantity family holding that family's columns; the document with every key and value.
#[test]
fn a_circuit_is_recorded_by_node_and_element() {
    use hydrodrive::record::rerun::{FAMILIES, circuit_entity, circuit_series_name};
    use hydrodrive_core::circuit::{Circuit, SHIPPED_CIRCUITS};
    for (name, _) in SHIPPED_CIRCUITS {
        let (d, header, rows) = record_circuit(name);
        let preset = PresetSource::find(name)
            .and_then(|s| s.resolve_circuit(&[]))
            .expect("ships");
        let circuit = Circuit::build(&preset, name).expect("builds");
        let columns = circuit.columns();
        assert_eq!(
            header.len(),
            columns.len() + 1,
            "{name}: t_s and the columns"
        );
        let key = |e: &str| rerun::EntityPath::from(e).to_string();
        let entities: Vec<String> = columns
            .iter()
            .map(|c| key(&circuit_entity(&circuit, c)))
            .collect();
        let scalar_entities: Vec<&String> = d
            .series
            .keys()
            .filter(|e| !e.ends_with("circuit/events"))
            .collect();
        assert_eq!(
            scalar_entities.len(),
            columns.len(),
            "{name}: one series per column, each its own entity: {scalar_entities:?}"
        );
        for ((c, entity), csv_name) in columns.iter().zip(&entities).zip(&header[1..]) {
            assert_eq!(&c.name, csv_name, "{name}: the CSV's column order");
            assert!(
                entity.starts_with("/circuit/"),
                "{name}: {entity} under /circuit"
            );
            let series = d
                .series
                .get(entity)
                .unwrap_or_else(|| panic!("{name}: {entity} missing: {:?}", d.series.keys()));
            let j = header.iter().position(|h| h == csv_name).expect("a column");
            assert_eq!(series.len(), rows.len(), "{name}: {entity}");
            for ((t, v), row) in series.iter().zip(&rows) {
                assert!(
                    (t - row[0]).abs() < 1e-9,
                    "{entity}: t {t} against {}",
                    row[0]
                );
                assert_eq!(
                    v.to_bits(),
                    row[j].to_bits(),
                    "{entity} at t = {t}: {v} against the CSV's {}",
                    row[j]
                );
            }
            let series_name = d.names.get(entity).map_or("", String::as_str);
            assert_eq!(series_name, circuit_series_name(c), "{entity}");
            assert!(
                series_name.contains(csv_name)
                    && series_name.contains(&format!("[{}]", c.quantity.unit())),
                "{entity}: named with its column and unit: {series_name}"
            );
        }
        // The layout: one time-series view per family the circuit has, titled with its unit,
        // holding exactly that family's entities.
        // A view's class, name and origin are on its entity, its contents on a child of it.
        let views: Vec<Vec<String>> = d
            .blueprint
            .iter()
            .filter(|(_, texts)| texts.iter().any(|t| t == "TimeSeries"))
            .map(|(e, texts)| {
                let contents = d.blueprint.get(&format!("{e}/ViewContents"));
                texts
                    .iter()
                    .chain(contents.into_iter().flatten())
                    .cloned()
                    .collect()
            })
            .collect();
        let present: Vec<&(_, &str)> = FAMILIES
            .iter()
            .filter(|(q, _)| columns.iter().any(|c| c.quantity == *q))
            .collect();
        assert_eq!(views.len(), present.len(), "{name}: a view per family");
        for (q, title) in present {
            let view = views
                .iter()
                .find(|texts| texts.iter().any(|t| t == title))
                .unwrap_or_else(|| panic!("{name}: no view {title}: {views:?}"));
            for (c, e) in columns.iter().zip(&entities) {
                let held = view.iter().any(|t| t == &format!("+ {e}"));
                assert_eq!(held, c.quantity == *q, "{name}: {e} in {title}: {view:?}");
            }
        }
        // Beside them: the schematic, the mode changes and the document, each at its entity.
        for (class, what) in [
            ("2D", "/circuit/schematic"),
            ("TextLog", "+ /circuit/events"),
            ("TextDocument", "/circuit/preset"),
        ] {
            let found = d.blueprint.iter().any(|(e, texts)| {
                let contents = d.blueprint.get(&format!("{e}/ViewContents"));
                texts.iter().any(|t| t == class)
                    && texts
                        .iter()
                        .chain(contents.into_iter().flatten())
                        .any(|t| t == what)
            });
            assert!(found, "{name}: a {class} view of {what}: {:?}", d.blueprint);
        }
        // The document: every key of the circuit with its value and unit, then the text.
        let doc = d
            .documents
            .iter()
            .find(|(e, _)| e.ends_with("circuit/preset"))
            .map(|(_, t)| t.clone())
            .expect("the circuit's document");
        for (field, value) in preset.numeric_fields() {
            let cell = format!("| {value}{} | `{}` |", field.unit.suffix(), field.key);
            assert!(doc.contains(&cell), "{name}: {cell} in\n{doc}");
        }
        for e in &preset.elements {
            assert!(
                doc.contains(&format!("### `{}`: {}", e.id, e.kind.name)),
                "{name}: {} has its heading",
                e.id
            );
            for (c, w) in e.kind.choices.iter().zip(&e.words) {
                let cell = format!("| {w} | `{}.{}` |", e.id, c.field);
                assert!(doc.contains(&cell), "{name}: {cell}");
            }
        }
        assert!(doc.contains(&preset.to_toml()), "{name}: the resolved text");
        let events = key("circuit/events");
        if *name == "circuit-cylinder" {
            assert!(
                d.series.contains_key(&events),
                "the mode changes on sim_time: {:?}",
                d.series.keys()
            );
        }
    }
}

/// The schematic, drawn as the explorer draws it at the run's end, is a static PNG of the
/// schematic's size that holds a picture (the wires' colours, the ink), written out here to be
/// looked at.
#[test]
fn a_circuit_recording_holds_its_schematic_as_a_png() {
    use hydrodrive::record::svg::{SCHEMATIC_SCALE, SCHEMATIC_SIZE};
    use resvg::tiny_skia::Pixmap;
    let (d, _, _) = record_circuit("circuit-water-hammer");
    let entity = rerun::EntityPath::from("circuit/schematic").to_string();
    let png = d
        .images
        .get(&entity)
        .unwrap_or_else(|| panic!("no image: {:?}", d.images.keys()));
    assert!(d.statics.contains(&entity), "logged static");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let picture = Pixmap::decode_png(png).expect("a PNG that decodes");
    assert_eq!(
        (picture.width(), picture.height()),
        (
            (SCHEMATIC_SIZE[0] * SCHEMATIC_SCALE) as u32,
            (SCHEMATIC_SIZE[1] * SCHEMATIC_SCALE) as u32
        )
    );
    let mut colours = std::collections::HashSet::new();
    for p in picture.pixels() {
        colours.insert([p.red(), p.green(), p.blue()]);
    }
    assert!(
        colours.len() > 200,
        "a drawing, anti-aliased: {} colours",
        colours.len()
    );
    let keep = std::env::temp_dir().join("hydrodrive-circuit-schematic.png");
    std::fs::write(&keep, png).expect("written");
    eprintln!("the schematic: {}", keep.display());
}

/// `--connect` streams a circuit as it does the drive: without a viewer it stops at once with
/// one line, after the summary.
#[test]
fn a_circuit_connects_without_a_viewer_in_one_line() {
    let started = std::time::Instant::now();
    let url = "rerun+http://127.0.0.1:9/proxy";
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_hydrodrive"))
        .args(["run", "--preset", "circuit-water-hammer", "--connect", url])
        .output()
        .expect("runs");
    let msg = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{msg}");
    assert!(
        msg.contains(&format!("no Rerun viewer is listening at {url}")),
        "{msg}"
    );
    assert_eq!(msg.trim().lines().count(), 1, "{msg}");
    assert!(
        started.elapsed() < std::time::Duration::from_secs(15),
        "no hang: {:?}",
        started.elapsed()
    );
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("circuit"),
        "the run itself still reports: {}",
        String::from_utf8_lossy(&o.stdout)
    );
}

/// A "viewer" that takes the connection and never answers: the circuit's stream gives up with
/// one line after its timeout, as the drive's does.
#[test]
fn a_circuit_gives_up_on_a_silent_viewer_in_one_line() {
    let url = silent_viewer();
    let started = std::time::Instant::now();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_hydrodrive"))
        .args(["run", "--preset", "circuit-water-hammer", "--connect", &url])
        .output()
        .expect("runs");
    let msg = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{msg}");
    assert_eq!(msg.trim().lines().count(), 1, "{msg}");
    assert!(msg.contains(&url), "{msg}");
    assert!(
        started.elapsed() < std::time::Duration::from_secs(25),
        "no hang: {:?}",
        started.elapsed()
    );
}

#[test]
fn a_sweep_puts_each_run_under_its_own_subtree() {
    let path = temp("sweep.rrd");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_hydrodrive"))
        .args([
            "sweep",
            "--vary",
            "fluid.air_content_pct=0,5",
            "--rrd",
            path.to_str().expect("utf-8"),
            "--csv",
        ])
        .arg(temp("sweep.csv"))
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let series = decode(&path).series;
    // The viewer shows `runs/air_content_pct=2/pressure/p1`; written out, '=' is escaped.
    let p1_of =
        |label: &str| rerun::EntityPath::from(format!("runs/{label}/pressure/p1")).to_string();
    for label in ["air_content_pct=0", "air_content_pct=5"] {
        let p1 = series
            .get(&p1_of(label))
            .unwrap_or_else(|| panic!("{label}: {:?}", series.keys()));
        assert_eq!(p1.len(), 3001);
    }
    // Time of the highest sample: softer fluid, the pressure builds later (8 ms → 16 ms).
    let peak_time = |label: &str| {
        series[&p1_of(label)]
            .iter()
            .fold((0.0, f64::MIN), |a, r| if r.1 > a.1 { *r } else { a })
            .0
    };
    assert!(
        peak_time("air_content_pct=5") > peak_time("air_content_pct=0") + 0.005,
        "more air, a later start-up peak"
    );
    let csv = std::fs::read_to_string(temp("sweep.csv")).expect("csv");
    assert_eq!(csv.lines().count(), 3, "a header and one row per run");
    assert!(
        csv.lines()
            .next()
            .expect("header")
            .starts_with("run,fluid.air_content_pct,peak_p1_mpa")
    );
    let _ = std::fs::remove_file(&path);
    let _ = std::fs::remove_file(temp("sweep.csv"));
}

#[test]
fn figures_are_written_as_png_and_svg_with_continuous_curves() {
    use resvg::{tiny_skia::Pixmap, usvg};
    let cases = Cases::run().expect("the paper cases run");
    let dir = std::env::temp_dir().join(format!("hydrodrive-figs-{}", std::process::id()));
    let files = write_paper_figures(&cases, &dir).expect("figures");
    assert_eq!(files.len(), 10, "Figs. 7-11 and 14-18");
    for f in &files {
        let bytes = std::fs::read(f).expect("written");
        assert_eq!(
            &bytes[..8],
            b"\x89PNG\r\n\x1a\n",
            "{} is a PNG",
            f.display()
        );
        assert!(bytes.len() > 10_000, "{} has content", f.display());
        let svg = std::fs::read_to_string(f.with_extension("svg")).expect("an SVG beside it");
        let tree = usvg::Tree::from_str(&svg, &usvg::Options::default())
            .unwrap_or_else(|e| panic!("{} is a valid SVG: {e}", f.display()));
        assert!(tree.root().has_children(), "{} draws", f.display());
        assert!(
            svg.contains("V2 = 160 cm³"),
            "the SVG keeps its legend as text"
        );
    }
    // The 160 cm³ curve of Fig. 14 alone (blue): it oscillates across the whole run, so every
    // pixel column of the plot area holds some of it, with no gaps where it runs steeply.
    let (_, sim) = &cases.operating[0];
    let tr = sim.trace();
    let alone = dir.join("fig14_alone.png");
    let points = (0..tr.len())
        .map(|i| (tr.t_s[i], tr.p1_pa[i] * 1e-6))
        .collect();
    line_chart(
        &alone,
        "Fig. 14",
        "p1, MPa",
        &[Curve {
            label: "160",
            points,
        }],
    )
    .expect("drawn");
    let png = Pixmap::load_png(&alone).expect("decodes");
    let blue = |x: u32| {
        (40..480).any(|y| {
            let c = png.pixel(x, y).expect("inside").demultiply();
            i32::from(c.blue()) > i32::from(c.red()) + 60 && c.blue() > 120
        })
    };
    let gaps: Vec<u32> = (100..870).filter(|&x| !blue(x)).collect();
    assert!(gaps.is_empty(), "columns without the curve: {gaps:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
