//! Every preset in `tests/physics/regressions/` is a failure a property test once found, shrunk and kept:
//! each must now run to its end within the physical bounds the invariants demand.

use hydrodrive_core::params::{LoadKind, PresetSource};
use hydrodrive_core::sim::Simulation;

#[test]
fn every_kept_regression_case_stays_physical() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/physics/regressions");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("the folder")
        .map(|e| e.expect("entry").path())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "the regression cases are there");
    for path in files {
        let p = PresetSource::find(path.to_str().expect("utf-8"))
            .and_then(|s| s.resolve(&[]))
            .expect("a valid preset");
        let sim = Simulation::run(p.clone()).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let tr = sim.trace();
        let stroke_m = p.valve.stroke_mm * 1e-3;
        for i in 0..tr.len() {
            assert!(
                (-1e-9..=stroke_m + 1e-9).contains(&tr.valve_x_m[i]),
                "{}: x = {} at t = {}",
                path.display(),
                tr.valve_x_m[i],
                tr.t_s[i]
            );
            if p.load.kind == LoadKind::Reactive {
                assert!(
                    tr.omega2_rad_s[i] >= -1e-9,
                    "{}: ω2 = {} at t = {}",
                    path.display(),
                    tr.omega2_rad_s[i],
                    tr.t_s[i]
                );
            }
        }
    }
}
