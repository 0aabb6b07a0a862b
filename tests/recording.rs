//! The writers: a written `.rrd`, decoded again with the SDK's own decoder (the entities, the
//! `sim_time` timeline, the values against the run's trace, the preset document and the stage
//! marks), and the paper's figures as PNG.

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

/// What a recording holds: every temporal scalar row on `sim_time` per entity, sorted by time
/// (t s, value); the entities with static data; the text of every static text document.
struct Decoded {
    series: BTreeMap<String, Vec<(f64, f64)>>,
    statics: Vec<String>,
    documents: BTreeMap<String, String>,
}

fn decode(path: &Path) -> Decoded {
    let scalars = rerun::Scalars::descriptor_scalars().component;
    let text = rerun::TextDocument::descriptor_text().component;
    let mut documents = BTreeMap::new();
    let sim_time = rerun::TimelineName::from("sim_time");
    let mut series: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    let mut static_entities = Vec::new();
    let file = std::fs::File::open(path).expect("the recording exists");
    for msg in DecoderApp::decode_eager(BufReader::new(file)).expect("an rrd") {
        let LogMsg::ArrowMsg(store_id, arrow) = msg.expect("decodes") else {
            continue;
        };
        if !store_id.is_recording() {
            continue;
        }
        let chunk = Chunk::from_arrow_msg(&arrow).expect("a chunk");
        let entity = chunk.entity_path().to_string();
        if chunk.is_static() {
            for texts in chunk.iter_slices::<String>(text) {
                for s in texts {
                    documents.insert(entity.clone(), s.as_str().to_owned());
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

/// A circuit's recording: every column under its node or element on `sim_time`, the same
/// values as its CSV, the mode changes as a log, the whole circuit as a document.
#[test]
fn a_circuit_is_recorded_by_node_and_element() {
    let (rrd, csv) = (temp("circuit.rrd"), temp("circuit.csv"));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_hydrodrive"))
        .args(["run", "--preset", "circuit-cylinder", "--rrd"])
        .arg(&rrd)
        .arg("--csv")
        .arg(&csv)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let d = decode(&rrd);
    let text = std::fs::read_to_string(&csv).expect("csv");
    let header: Vec<&str> = text.lines().next().expect("header").split(',').collect();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().expect("a number")).collect())
        .collect();
    for (entity, column) in [
        ("circuit/node/p1/p", "p_p1_mpa"),
        ("circuit/node/pa/p", "p_pa_mpa"),
        ("circuit/lift/x", "x_lift_mm"),
        ("circuit/lift/q_a", "q_lift_a_lpm"),
        ("circuit/relief/q", "q_relief_lpm"),
    ] {
        let key = rerun::EntityPath::from(entity).to_string();
        let series = d
            .series
            .get(&key)
            .unwrap_or_else(|| panic!("{entity}: {:?}", d.series.keys()));
        let j = header.iter().position(|h| *h == column).expect("a column");
        assert_eq!(series.len(), rows.len(), "{entity}");
        for ((t, v), row) in series.iter().zip(&rows) {
            assert!(
                (t - row[0]).abs() < 1e-9,
                "{entity}: t {t} against {}",
                row[0]
            );
            assert!(
                (v - row[j]).abs() <= 1e-12 * row[j].abs().max(1.0),
                "{entity}: {v} against {}",
                row[j]
            );
        }
    }
    let events = rerun::EntityPath::from("circuit/events").to_string();
    assert!(
        d.series.contains_key(&events),
        "the mode changes on sim_time: {:?}",
        d.series.keys()
    );
    let preset = d
        .documents
        .iter()
        .find(|(e, _)| e.ends_with("circuit/preset"))
        .map(|(_, t)| t.clone())
        .expect("the preset document");
    assert!(
        preset.contains("[[element]]") && preset.contains("kind = \"cylinder\""),
        "{preset}"
    );
    let _ = std::fs::remove_file(&rrd);
    let _ = std::fs::remove_file(&csv);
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
