//! Fits of circuits recover what made a recording: a shipped circuit run at known changed
//! values of its elements' keys, its columns sampled from the run's own trace (as `run --csv`
//! writes them), fitted from the preset's defaults; and the refusals of a key or a column the
//! circuit does not have.

use hydrodrive_core::circuit::sim::CircuitSimulation;
use hydrodrive_core::circuit::{Circuit, CircuitPreset, Column};
use hydrodrive_core::fit::{
    CircuitFitResult, DataError, FitError, FitOptions, Measured, circuit_model_at, fit_circuit,
};
use hydrodrive_core::params::PresetSource;
use std::sync::atomic::AtomicBool;

#[path = "../common/noise.rs"]
mod noise;
use noise::Noise;

/// A shipped circuit with `key=value` overrides.
fn preset(name: &str, sets: &[(&str, f64)]) -> CircuitPreset {
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| ((*k).to_owned(), v.to_string()))
        .collect();
    PresetSource::find(name)
        .and_then(|s| s.resolve_circuit(&sets))
        .expect("ships")
}

/// The run of `truth` sampled every `every`-th sample of its trace, the `columns` picked by
/// name in their engineering units, each with Gaussian noise of its σ (0: none).
fn recording(truth: &CircuitPreset, columns: &[(&str, f64)], every: usize) -> Measured<Column> {
    let sim = CircuitSimulation::run(Circuit::build(truth, "truth").expect("builds"))
        .expect("the truth runs");
    let trace = sim.trace();
    let mut noise = Noise(0x5eed_c1c0_17f1_7001);
    let t_s: Vec<f64> = trace.t_s.iter().copied().step_by(every).collect();
    let columns = columns
        .iter()
        .map(|(name, sigma)| {
            let i = trace
                .columns
                .iter()
                .position(|c| c.name == *name)
                .unwrap_or_else(|| panic!("no column {name}"));
            let column = trace.columns[i].clone();
            let values = trace.values[i]
                .iter()
                .step_by(every)
                .map(|v| column.quantity.from_si(*v) + sigma * noise.normal())
                .collect();
            (column, values)
        })
        .collect();
    Measured { t_s, columns }
}

fn fit(base: &CircuitPreset, data: &Measured<Column>, opts: &FitOptions) -> CircuitFitResult {
    fit_circuit(
        base,
        &base.name,
        data,
        opts,
        &|_| {},
        &AtomicBool::new(false),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

fn options(free: &[(&str, f64)], sigma: &[(&str, f64)]) -> FitOptions {
    FitOptions {
        free: free.iter().map(|(k, _)| (*k).to_owned()).collect(),
        sigma: sigma.iter().map(|(c, s)| ((*c).to_owned(), *s)).collect(),
        max_solves: None,
    }
}

/// The fit's model at the preset's own values reads the run as its trace has it: a recording
/// to the run's end gets the same steps, read at the same instants, to the bit.
#[test]
fn the_fits_model_of_a_circuit_is_its_runs_trace() {
    let p = preset("circuit-cylinder", &[("run.t_end_s", 1.0)]);
    // Every 8th of the 1001 samples: the last is the run's end.
    let data = recording(&p, &[("p_pa_mpa", 0.0), ("x_lift_mm", 0.0)], 8);
    assert_eq!(data.t_s.last(), Some(&1.0));
    let model = circuit_model_at(&p, &data).expect("solves");
    for ((c, want), got) in data.columns.iter().zip(&model) {
        assert_eq!(got.len(), want.len(), "{}", c.name);
        assert!(
            got.iter()
                .zip(want)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "{}: the model differs from the trace",
            c.name
        );
    }
}

/// The cylinder lifting 25 kN (not 19.62) against a relief valve set by 2.3 mm of preload (not
/// 2.1), recorded at the fit's tolerance without noise: the fit from the preset's defaults
/// finds both to 1e-7, and with the σ of a plausible sensor stated (0.01 MPa, 0.01 mm) their
/// intervals hold them.
#[test]
fn a_circuit_fit_recovers_a_load_and_a_preload_from_pressure_and_travel() {
    const TRUTH: [(&str, f64); 2] = [("lift.load_n", 25_000.0), ("relief.preload_mm", 2.3)];
    let mut sets = TRUTH.to_vec();
    sets.push(("run.rel_tol", 1e-8));
    let data = recording(
        &preset("circuit-cylinder", &sets),
        &[("p_pa_mpa", 0.0), ("x_lift_mm", 0.0)],
        5,
    );
    let base = preset("circuit-cylinder", &[]);
    let sigma = [("p_pa_mpa", 0.01), ("x_lift_mm", 0.01)];
    let result = fit(&base, &data, &options(&TRUTH, &sigma));
    assert!(result.converged, "{}", result.termination);
    for (f, (key, truth)) in result.fitted.iter().zip(TRUTH) {
        assert_eq!(f.key, key);
        let start = base.value(key).expect("a key of the circuit");
        assert!(
            (f.start - start).abs() < 1e-12,
            "{key} starts at the preset's"
        );
        assert!(
            (f.value / truth - 1.0).abs() < 1e-7,
            "{key}: fitted {} against {truth}",
            f.value
        );
        assert!(
            f.ci95[0] <= truth && truth <= f.ci95[1] && f.ci95[1] - f.ci95[0] < 0.01 * truth,
            "{key}: {truth} against the 95 % interval {:?}",
            f.ci95
        );
        let set = result.params.value(key).expect("fitted preset has it");
        assert!(
            (set - f.value).abs() <= 1e-12 * truth.abs(),
            "{key} in the preset"
        );
    }
    assert!(result.weights.iter().all(|w| !w.estimated));
}

/// The meter-in circuit with a 1.7 mm throttle (not 1.5) and a 15 kN load (not 10), recorded
/// every 10 ms with seeded noise of 0.1 MPa on pa and 0.2 mm on the ram's travel (the noise
/// levels estimated from the data): each fitted value's 95 % interval holds the truth, within
/// 1 % of it, and the estimated noise is the noise added within 25 %.
#[test]
fn a_circuit_fit_from_a_noisy_recording_holds_the_truth_in_its_intervals() {
    const TRUTH: [(&str, f64); 2] = [("meter.diameter_mm", 1.7), ("ram.load_n", 15_000.0)];
    const NOISE: [(&str, f64); 2] = [("p_pa_mpa", 0.1), ("x_ram_mm", 0.2)];
    let mut sets = TRUTH.to_vec();
    sets.push(("run.rel_tol", 1e-8));
    let data = recording(&preset("circuit-meter-in", &sets), &NOISE, 10);
    let result = fit(
        &preset("circuit-meter-in", &[]),
        &data,
        &options(&TRUTH, &[]),
    );
    assert!(result.converged, "{}", result.termination);
    for (f, (key, truth)) in result.fitted.iter().zip(TRUTH) {
        assert!(
            f.ci95[0] <= truth && truth <= f.ci95[1],
            "{key}: {truth} outside the 95 % interval {:?} (fitted {})",
            f.ci95,
            f.value
        );
        assert!(
            (f.value / truth - 1.0).abs() < 0.01,
            "{key}: fitted {} against {truth}",
            f.value
        );
    }
    for (w, (column, sigma)) in result.weights.iter().zip(NOISE) {
        assert_eq!(w.column, column);
        assert!(
            w.estimated && (w.sigma / sigma - 1.0).abs() < 0.25,
            "{column}: estimated noise {} against {sigma}",
            w.sigma
        );
    }
}

/// A key the circuit does not have, one a fit cannot vary, or a column the circuit does not
/// have: refused before anything runs, the message naming it.
#[test]
fn a_circuit_fit_refuses_what_the_circuit_does_not_have() {
    let base = preset("circuit-water-hammer", &[]);
    let circuit = Circuit::build(&base, "circuit-water-hammer").expect("builds");
    let data = Measured::parse_circuit(
        "t_s,p_p2_mpa\n0,0\n0.001,0.1\n0.002,0.2\n",
        "m.csv",
        &circuit,
    )
    .expect("a column of the circuit");
    let refused = |keys: &[&str]| {
        let opts = FitOptions {
            free: keys.iter().map(|k| (*k).to_owned()).collect(),
            ..FitOptions::default()
        };
        let e = fit_circuit(
            &base,
            "circuit-water-hammer",
            &data,
            &opts,
            &|_| panic!("nothing runs"),
            &AtomicBool::new(false),
        )
        .expect_err("refused");
        assert!(matches!(e, FitError::Free { .. }), "{e}");
        e.to_string()
    };
    let e = refused(&["pipe.length_m", "hose.length_m"]);
    assert!(
        e.contains("'hose.length_m'") && e.contains("not a numeric key of circuit-water-hammer"),
        "{e}"
    );
    let e = refused(&["pipe.lenght_m"]);
    assert!(
        e.contains("'pipe.lenght_m'") && e.contains("the keys of pipe are pipe.length_m"),
        "{e}"
    );
    let e = refused(&["pipe.segments"]);
    assert!(
        e.contains("'pipe.segments'") && e.contains("whole numbers"),
        "{e}"
    );
    let e = refused(&["run.t_end_s"]);
    assert!(
        e.contains("'run.t_end_s'") && e.contains("a run's setting"),
        "{e}"
    );
    let e = refused(&["pipe.length_m", "pipe.length_m"]);
    assert!(e.contains("named twice"), "{e}");

    let e = Measured::parse_circuit("t_s,p_p1_mpa,p_p9_mpa\n0,0,0\n", "m.csv", &circuit)
        .expect_err("no node p9");
    assert!(matches!(e, DataError::UnknownColumn { ref name, .. } if name == "p_p9_mpa"));
    let text = e.to_string();
    assert!(
        text.starts_with("m.csv: unknown column 'p_p9_mpa'") && text.contains("p_p2_mpa"),
        "{text}"
    );
    // The drive's columns are not a circuit's.
    let e = Measured::parse_circuit("t_s,p1_mpa\n0,0\n", "m.csv", &circuit).expect_err("drive's");
    assert!(e.to_string().contains("unknown column 'p1_mpa'"), "{e}");
}
