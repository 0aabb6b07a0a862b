//! A circuit's FMU through its safe instance, as an importer drives it: every shipped circuit
//! against the CLI's run (`CircuitSimulation`), an input of each kind of law against the same
//! change made with `set_circuit` at that instant (`run --change`), parameters against
//! `--set`, the outputs at t = 0 before stepping, no stop time, and the description.

mod common;

use common::declared_bounds;
use hydrodrive_core::circuit::sim::{CircuitSimulation, CircuitTrace};
use hydrodrive_core::circuit::{Circuit, SHIPPED_CIRCUITS};
use hydrodrive_core::params::PresetSource;
use hydrodrive_fmu::circuit::{VR_INPUTS, VR_OUTPUTS};
use hydrodrive_fmu::{CircuitInstance, CircuitModel, FmuError, Phase, Slave};

/// Of each output's range over the reference run.
const TOLERANCE: f64 = 1e-6;

fn model(name: &str) -> CircuitModel {
    let text = PresetSource::find(name).expect("ships").text;
    CircuitModel::from_text(name, &text).expect("a circuit's FMU")
}

fn instance(name: &str) -> CircuitInstance {
    let m = model(name);
    CircuitInstance::instantiate(true, &m.guid, name, &m.text).expect("instantiates")
}

fn vr(fmu: &CircuitInstance, name: &str) -> u32 {
    fmu.model()
        .vr_of(name)
        .unwrap_or_else(|| panic!("{name} is a variable"))
}

/// `(key, value)` as `--set` and `--change` take them.
fn kv(pairs: &[(&str, f64)]) -> Vec<(String, String)> {
    pairs
        .iter()
        .map(|(k, v)| ((*k).to_owned(), format!("{v:?}")))
        .collect()
}

fn circuit(name: &str, sets: &[(String, String)]) -> Circuit {
    let source = PresetSource::find(name).expect("ships");
    Circuit::build(&source.resolve_circuit(sets).expect("valid"), name).expect("builds")
}

/// The CLI's run of `name` with `sets`, and each change `(t, keys)` applied at `t` as
/// `hydrodrive run --change` applies it: stepped to `t`, then `set_circuit` with every change so
/// far.
fn reference(
    name: &str,
    sets: &[(String, String)],
    changes: &[(f64, Vec<(String, String)>)],
) -> CircuitTrace {
    let mut sim = CircuitSimulation::new(circuit(name, sets)).expect("starts");
    let mut upto = sets.to_vec();
    for (t, keys) in changes {
        upto.extend(keys.iter().cloned());
        sim.step_to(*t).expect("runs");
        sim.set_circuit(circuit(name, &upto), "a change")
            .expect("the same circuit");
    }
    sim.run_to_end().expect("runs");
    sim.trace().clone()
}

fn outputs(fmu: &CircuitInstance) -> Vec<f64> {
    (0..fmu.model().outputs.len() as u32)
        .map(|i| fmu.get_real(VR_OUTPUTS + i).expect("an output"))
        .collect()
}

/// Each column's range over the trace, in its engineering unit (at least 1e-12).
fn spans(tr: &CircuitTrace) -> Vec<f64> {
    tr.columns
        .iter()
        .zip(&tr.values)
        .map(|(c, v)| {
            let (lo, hi) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, u), x| {
                    let x = c.quantity.from_si(*x);
                    (l.min(x), u.max(x))
                });
            (hi - lo).max(1e-12)
        })
        .collect()
}

/// Steps `fmu` over the reference's sample times (its communication points), calling
/// `before(k, fmu)` ahead of the step from sample k, and returns the worst error of an output
/// against the reference, as a fraction of its range, with the column and row.
fn worst_against(
    fmu: &mut CircuitInstance,
    tr: &CircuitTrace,
    before: impl FnMut(usize, &mut CircuitInstance),
) -> (f64, String, usize) {
    worst_split(fmu, tr, tr, usize::MAX, before)
}

/// [`worst_against`] with rows up to `split` against `first` and the later ones against
/// `then` (both on the same sample times).
fn worst_split(
    fmu: &mut CircuitInstance,
    first: &CircuitTrace,
    then: &CircuitTrace,
    split: usize,
    mut before: impl FnMut(usize, &mut CircuitInstance),
) -> (f64, String, usize) {
    let names: Vec<&str> = fmu
        .model()
        .outputs
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    let ref_names: Vec<&str> = first.columns.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ref_names, "the outputs are the CSV's columns");
    assert_eq!(first.t_s, then.t_s);
    let spans = (spans(first), spans(then));
    let mut worst = (0.0, String::new(), 0);
    for k in 0..first.t_s.len() {
        // The communication points are the samples' k·Δt, as FMPy's are.
        if k > 0 {
            before(k - 1, fmu);
            let t = first.t_s[k - 1];
            fmu.do_step(t, first.t_s[k] - t).expect("steps");
        }
        assert_eq!(fmu.time_s().to_bits(), first.t_s[k].to_bits(), "row {k}");
        let (tr, spans) = if k <= split {
            (first, &spans.0)
        } else {
            (then, &spans.1)
        };
        for (i, got) in outputs(fmu).iter().enumerate() {
            let c = &tr.columns[i];
            let err = (got - c.quantity.from_si(tr.values[i][k])).abs() / spans[i];
            // A NaN is the worst of all.
            if err.is_nan() || err > worst.0 {
                worst = (err, c.name.clone(), k);
            }
        }
    }
    worst
}

fn started(name: &str, stop_s: Option<f64>) -> CircuitInstance {
    let mut fmu = instance(name);
    fmu.setup_experiment(None, 0.0, stop_s).expect("setup");
    fmu.enter_initialization().expect("init");
    fmu.exit_initialization().expect("valid");
    fmu
}

#[test]
fn every_shipped_circuit_reproduces_the_cli_run_at_its_sample_interval() {
    for (name, _) in SHIPPED_CIRCUITS {
        let tr = reference(name, &[], &[]);
        let mut fmu = started(name, Some(tr.t_s[tr.t_s.len() - 1]));
        let (err, column, row) = worst_against(&mut fmu, &tr, |_, _| {});
        eprintln!("{name}: worst {column} at row {row}: {err:.1e} of its range");
        assert!(
            err < TOLERANCE,
            "{name}: {column} at row {row}: {err:e} of its range"
        );
    }
}

/// One input of each kind of law, set at a communication point, against the change the CLI
/// makes there: `(circuit, input, t s, value, the keys the change sets)`.
/// `(circuit, input, t s, value, the keys the change sets)`.
type Step = (
    &'static str,
    &'static str,
    f64,
    f64,
    &'static [(&'static str, f64)],
);

const STEPS: &[Step] = &[
    (
        "circuit-water-hammer",
        "valve_position",
        0.5,
        0.5,
        &[("valve.position_from", 0.5), ("valve.position_to", 0.5)],
    ),
    (
        "circuit-cylinder",
        "lift_load_n",
        1.0,
        30_000.0,
        &[("lift.load_n", 30_000.0)],
    ),
    (
        "circuit-accumulator",
        "motor_load_torque_nm",
        1.0,
        500.0,
        &[
            ("motor.load_torque_nm", 500.0),
            ("motor.load_rise_s", 0.0),
            ("motor.load_ripple_nm", 0.0),
        ],
    ),
    (
        "circuit-meter-in",
        "pump_feed_lpm",
        1.0,
        30.0,
        &[("pump.feed_lpm", 30.0), ("pump.ripple_depth", 0.0)],
    ),
];

#[test]
fn an_input_set_at_a_communication_point_acts_as_run_change_there() {
    for (name, input, at, value, keys) in STEPS {
        let tr = reference(name, &[], &[(*at, kv(keys))]);
        let unchanged = reference(name, &[], &[]);
        let mut fmu = started(name, None);
        let u = vr(&fmu, input);
        let start = fmu.get_real(u).expect("an input");
        let k_at = tr
            .t_s
            .iter()
            .position(|t| (t - at).abs() < 1e-9)
            .expect("a sample at the change");
        // Up to the change's instant the FMU cannot know of it: its outputs there are the run
        // without the change (the CLI's run with it lands a step on the instant, so its samples
        // just before it differ by the solver's tolerance). From the instant on they are
        // `run --change`'s.
        let (err, column, row) = worst_split(&mut fmu, &unchanged, &tr, k_at, |k, fmu| {
            if k == k_at {
                fmu.set_real(u, *value).expect("in range");
            }
        });
        eprintln!("{name}: {input} = {value} at {at} s: worst {column} at row {row}: {err:.1e}");
        assert!(
            err < TOLERANCE,
            "{name}: {column} at row {row}: {err:e} of its range"
        );
        assert_eq!(
            fmu.get_real(u).expect("an input").to_bits(),
            value.to_bits()
        );
        assert!(
            start.to_bits() != value.to_bits(),
            "{name}: the input changes"
        );
        // The change is seen: the run differs from the one without it after the change.
        let moved = tr
            .values
            .iter()
            .zip(&unchanged.values)
            .any(|(a, b)| a[k_at + 1..] != b[k_at + 1..]);
        assert!(moved, "{name}: the change moves the run");
    }
}

#[test]
fn coarse_communication_steps_give_the_same_samples_and_change() {
    // Ten samples a communication step: the solver's steps pass several points between two
    // calls, and the change at 1 s is made on a step taken in an earlier call.
    for (name, input, at, value, keys) in [STEPS[1], STEPS[2]] {
        let unchanged = reference(name, &[], &[]);
        let tr = reference(name, &[], &[(at, kv(keys))]);
        let mut fmu = started(name, None);
        let u = vr(&fmu, input);
        let spans = spans(&tr);
        let mut worst = 0.0f64;
        for k in (0..tr.t_s.len()).step_by(10) {
            let t = tr.t_s[k];
            if k > 0 {
                fmu.do_step(tr.t_s[k - 10], t - tr.t_s[k - 10])
                    .expect("steps");
            }
            let r = if t <= at + 1e-9 { &unchanged } else { &tr };
            for (i, got) in outputs(&fmu).iter().enumerate() {
                let c = &r.columns[i];
                worst = worst.max((got - c.quantity.from_si(r.values[i][k])).abs() / spans[i]);
            }
            if (t - at).abs() < 1e-9 {
                fmu.set_real(u, value).expect("in range");
            }
        }
        assert!(worst < TOLERANCE, "{name}: {worst:e} of the range");
    }
}

#[test]
fn an_input_set_before_the_run_starts_acts_as_run_set() {
    let (name, input, _, value, keys) = STEPS[2];
    let tr = reference(name, &kv(keys), &[]);
    let mut fmu = instance(name);
    fmu.enter_initialization().expect("init");
    fmu.set_real(vr(&fmu, input), value).expect("in range");
    fmu.exit_initialization().expect("valid");
    let (err, column, row) = worst_against(&mut fmu, &tr, |_, _| {});
    assert!(err < TOLERANCE, "{column} at row {row}: {err:e}");
}

#[test]
fn parameters_change_the_run_as_run_set_does() {
    let name = "circuit-water-hammer";
    let sets = [
        ("pipe.length_m", 20.0),
        ("fluid.air_content_pct", 3.0),
        ("node.p1.volume_l", 0.4),
        ("run.rel_tol", 1e-5),
    ];
    let tr = reference(name, &kv(&sets), &[]);
    let mut fmu = instance(name);
    fmu.setup_experiment(None, 0.0, None).expect("setup");
    for (k, v) in sets {
        fmu.set_real(vr(&fmu, k), v).expect("in range");
    }
    fmu.enter_initialization().expect("init");
    fmu.exit_initialization().expect("valid");
    for (k, v) in sets {
        assert_eq!(
            fmu.get_real(vr(&fmu, k)).expect("a parameter").to_bits(),
            v.to_bits()
        );
    }
    let (err, column, row) = worst_against(&mut fmu, &tr, |_, _| {});
    assert!(err < TOLERANCE, "{column} at row {row}: {err:e}");
    // The tolerance of fmi2SetupExperiment is run.rel_tol.
    let tr = reference(name, &kv(&[("run.rel_tol", 1e-5)]), &[]);
    let mut fmu = instance(name);
    fmu.setup_experiment(Some(1e-5), 0.0, None).expect("setup");
    fmu.enter_initialization().expect("init");
    fmu.exit_initialization().expect("valid");
    let (err, column, row) = worst_against(&mut fmu, &tr, |_, _| {});
    assert!(err < TOLERANCE, "tolerance: {column} at row {row}: {err:e}");
}

#[test]
fn outputs_are_read_from_instantiation_on_and_no_stop_time_is_the_same() {
    let name = "circuit-cylinder";
    let first = |tr: &CircuitTrace| -> Vec<u64> {
        tr.columns
            .iter()
            .zip(&tr.values)
            .map(|(c, v)| c.quantity.from_si(v[0]).to_bits())
            .collect()
    };
    let bits = |v: Vec<f64>| -> Vec<u64> { v.iter().map(|x| x.to_bits()).collect() };
    let mut fmu = instance(name);
    assert_eq!(
        bits(outputs(&fmu)),
        first(&reference(name, &[], &[])),
        "after fmi2Instantiate"
    );
    let air = [("fluid.air_content_pct", 3.0), ("node.p1.p0_mpa", 2.0)];
    for (k, v) in air {
        fmu.set_real(vr(&fmu, k), v).expect("in range");
    }
    fmu.enter_initialization().expect("init");
    let in_init = bits(outputs(&fmu));
    assert_eq!(
        in_init,
        first(&reference(name, &kv(&air), &[])),
        "the values set so far"
    );
    fmu.exit_initialization().expect("valid");
    assert_eq!(bits(outputs(&fmu)), in_init, "the same start");
    // Stop times at the end, past it, and none: the same outputs, bit for bit.
    let stops = [Some(3.0), Some(100.0), None];
    let mut fmus: Vec<CircuitInstance> = stops.iter().map(|s| started(name, *s)).collect();
    let h = 1e-3;
    for _ in 0..3500 {
        for fmu in &mut fmus {
            fmu.do_step(fmu.time_s(), h).expect("steps");
        }
        let first = bits(outputs(&fmus[0]));
        for (fmu, stop) in fmus.iter().zip(stops).skip(1) {
            assert_eq!(
                bits(outputs(fmu)),
                first,
                "stop time {stop:?}, t = {} s",
                fmu.time_s()
            );
        }
    }
}

#[test]
fn the_description_declares_every_key_and_the_guid_follows_the_circuit() {
    let mut guids = Vec::new();
    for (name, text) in SHIPPED_CIRCUITS {
        let m = model(name);
        let xml = m.model_description_xml();
        let preset = PresetSource::find(name)
            .expect("ships")
            .resolve_circuit(&[])
            .expect("valid");
        for key in preset.numeric_keys() {
            assert!(xml.contains(&format!("name=\"{key}\"")), "{name}: {key}");
        }
        for c in &m.outputs {
            assert!(
                xml.contains(&format!("name=\"{}\"", c.name)),
                "{name}: {}",
                c.name
            );
        }
        assert!(xml.contains(&format!("guid=\"{}\"", m.guid)));
        assert!(xml.contains(&format!("modelIdentifier=\"{}\"", m.model_identifier)));
        assert_eq!(model(name).guid, m.guid, "the same circuit, the same GUID");
        guids.push(m.guid.clone());
        // A word changed (not a number: not a variable) is another circuit, another GUID.
        if text.contains("centre = \"closed\"") {
            let other = text.replacen("centre = \"closed\"", "centre = \"open\"", 1);
            let o = CircuitModel::from_text(name, &other).expect("valid");
            assert_ne!(o.guid, m.guid, "{name}: another centre");
        }
        // Every parameter and input at its declared bounds is accepted.
        let mut fmu = instance(name);
        let bounds = declared_bounds(xml, |v| v.contains(" min=\""));
        assert_eq!(bounds.len(), m.parameters.len() + m.inputs.len());
        for (vr, var, min, max) in bounds {
            for value in [min, max] {
                if let Err(e) = fmu.set_real(vr, value) {
                    panic!("{name}: {var} = {value:?}: {e}");
                }
            }
            assert!(
                fmu.set_real(vr, max.next_up()).is_err(),
                "{name}: {var} past its max"
            );
        }
    }
    guids.sort();
    guids.dedup();
    assert_eq!(guids.len(), SHIPPED_CIRCUITS.len(), "a GUID per circuit");
}

#[test]
fn wrong_calls_and_values_are_refused_with_their_reason() {
    let name = "circuit-water-hammer";
    let m = model(name);
    assert!(matches!(
        CircuitInstance::instantiate(true, "{not-this-one}", name, &m.text),
        Err(FmuError::Guid { .. })
    ));
    assert!(matches!(
        CircuitInstance::instantiate(false, &m.guid, name, &m.text),
        Err(FmuError::NotCoSimulation)
    ));
    let other = model("circuit-cylinder");
    assert!(
        CircuitInstance::instantiate(true, &m.guid, name, &other.text).is_err(),
        "a circuit that is not the description's"
    );
    let e = CircuitModel::from_text("broken", "[[element]]\nid = \"x\"\nkind = \"nothing\"\n")
        .expect_err("no such kind");
    assert!(e.contains("unknown kind"), "{e}");
    let mut fmu = instance(name);
    let length = vr(&fmu, "pipe.length_m");
    let e = fmu.set_real(length, -1.0).expect_err("out of range");
    assert!(e.to_string().contains("pipe.length_m"), "{e}");
    let e = fmu
        .set_real(vr(&fmu, "valve_position"), 2.0)
        .expect_err("out of range");
    assert!(e.to_string().contains("valve_position"), "{e}");
    assert!(fmu.set_real(VR_OUTPUTS, 1.0).is_err(), "an output");
    assert!(fmu.get_real(VR_INPUTS + 99).is_err());
    assert!(fmu.get_integer(0).is_err());
    assert!(
        fmu.setup_experiment(None, 1.0, None).is_err(),
        "starts at 0"
    );
    assert!(fmu.do_step(0.0, 0.1).is_err(), "not initialised");
    let mut fmu = started(name, None);
    let e = fmu.set_real(length, 30.0).expect_err("fixed");
    assert!(e.to_string().contains("fixed parameter"), "{e}");
    fmu.do_step(0.0, 0.01).expect("steps");
    assert!(fmu.do_step(0.5, 0.1).is_err(), "not at 0.5 s");
    assert_eq!(fmu.phase(), Phase::Failed);
    fmu.reset();
    assert_eq!(fmu.phase(), Phase::Instantiated);
}
