//! The FMU's safe instance, driven as an importer would: the description it publishes, the
//! unconnected run against `Simulation::run`, an input step, and the refusals of wrong calls.

mod common;

use common::declared_bounds;
use hydrodrive_core::params::{Params, PresetSource, ROWS};
use hydrodrive_core::signals::Signal;
use hydrodrive_core::sim::Simulation;
use hydrodrive_fmu::variables::{VR_LOAD_TORQUE, VR_OUTPUTS, VR_PRESET, VR_PUMP_FEED, VR_STAGE};
use hydrodrive_fmu::{FmuError, Instance, Phase, guid, model_description_xml};

fn started(preset: &str, stop_s: f64) -> Instance {
    let mut fmu = Instance::instantiate(true, &guid()).expect("instantiates");
    fmu.setup_experiment(None, 0.0, Some(stop_s))
        .expect("setup");
    fmu.enter_initialization().expect("init");
    fmu.set_string(VR_PRESET, preset).expect("a shipped preset");
    fmu.exit_initialization().expect("valid");
    fmu
}

fn outputs(fmu: &Instance) -> Vec<f64> {
    (0..Signal::ALL.len() as u32)
        .map(|i| fmu.get_real(VR_OUTPUTS + i).expect("an output"))
        .collect()
}

#[test]
fn the_description_lists_every_row_and_its_guid_is_stable() {
    let xml = model_description_xml();
    for row in ROWS {
        assert!(
            xml.contains(&format!("name=\"{}\"", row.key)),
            "{} is a parameter",
            row.key
        );
    }
    for s in Signal::ALL {
        assert!(xml.contains(&format!("name=\"{}\"", s.column_name())));
    }
    assert!(xml.contains(&guid()));
    assert_eq!(guid(), guid());
    assert!(Instance::instantiate(true, "{not-this-fmu}").is_err());
    assert_eq!(
        Instance::instantiate(false, &guid()).err(),
        Some(FmuError::NotCoSimulation)
    );
}

#[test]
fn unconnected_it_reproduces_the_run_at_every_communication_point() {
    for preset in ["paper-160-ideal", "paper-160-pilot"] {
        let reference =
            Simulation::run(Params::shipped(preset).expect("ships").expect("valid")).expect("runs");
        let tr = reference.trace();
        let stages = reference.stages();
        let mut fmu = started(preset, 1.5);
        let h = 5e-4;
        let spans: Vec<f64> = Signal::ALL
            .iter()
            .map(|s| {
                let c = s.column(tr);
                let (lo, hi) = c
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, u), x| {
                        (l.min(*x), u.max(*x))
                    });
                (hi - lo).max(1e-12)
            })
            .collect();
        for i in 0..tr.len() {
            if i > 0 {
                fmu.do_step(fmu.time_s(), h).expect("steps");
            }
            let got = outputs(&fmu);
            for (k, s) in Signal::ALL.iter().enumerate() {
                // The same steps as the run: only the communication point's rounding (a sum of
                // steps against k·Δt) differs.
                let err = (got[k] - s.value(tr, i)).abs() / spans[k];
                assert!(
                    err < 1e-9,
                    "{preset}: {} at row {i}: {err:e} of its range",
                    s.column_name()
                );
            }
            assert_eq!(
                fmu.get_integer(VR_STAGE).expect("stage"),
                i32::from(stages.stage_at(tr.t_s[i])),
                "{preset}: stage at row {i}"
            );
        }
    }
}

#[test]
fn an_input_replaces_the_law_from_the_instant_it_is_set() {
    let mut fmu = started("paper-160-ideal", 3.0);
    let h = 1e-3;
    let mut t = 0.0;
    while t < 1.0 - 1e-9 {
        fmu.do_step(t, h).expect("steps");
        t += h;
    }
    let before = outputs(&fmu);
    assert_eq!(
        fmu.get_real(VR_LOAD_TORQUE).expect("law").to_bits(),
        365.0f64.to_bits()
    );
    fmu.set_real(VR_LOAD_TORQUE, 600.0).expect("an input");
    while t < 3.0 - 1e-9 {
        fmu.do_step(t, h).expect("steps");
        t += h;
    }
    let after = outputs(&fmu);
    let mc = Signal::ALL
        .iter()
        .position(|s| *s == Signal::Mc)
        .expect("mc");
    let m2 = Signal::ALL
        .iter()
        .position(|s| *s == Signal::M2)
        .expect("m2");
    assert_eq!(after[mc].to_bits(), 600.0f64.to_bits());
    assert!(
        (after[m2] - 600.0).abs() < 15.0,
        "M2 settles on the new load: {}",
        after[m2]
    );
    assert!(after[m2] > before[m2] + 200.0);
    assert_eq!(
        fmu.get_integer(VR_STAGE).expect("stage"),
        0,
        "the future is the importer's"
    );
    fmu.set_real(VR_PUMP_FEED, 120.0).expect("an input");
    fmu.do_step(t, h).expect("steps");
}

#[test]
fn wrong_calls_and_values_are_refused_with_their_reason() {
    let mut fmu = Instance::instantiate(true, &guid()).expect("instantiates");
    let preload = ROWS
        .iter()
        .position(|r| r.key == "valve.preload_mm")
        .expect("a row") as u32;
    let e = fmu.set_real(preload, -1.0).expect_err("out of range");
    assert!(
        e.to_string().contains("valve.preload_mm") && e.to_string().contains("mm"),
        "{e}"
    );
    assert!(fmu.do_step(0.0, 0.1).is_err(), "not initialised");
    assert!(
        fmu.setup_experiment(None, 1.0, None).is_err(),
        "the drive starts at 0"
    );
    assert!(fmu.set_string(VR_PRESET, "no-such-preset").is_err());
    assert!(fmu.set_real(VR_OUTPUTS, 1.0).is_err(), "an output");
    assert!(fmu.get_real(9_999).is_err());
    let mut fmu = started("paper-160-ideal", 1.0);
    let e = fmu.set_real(preload, 1.5).expect_err("fixed");
    assert!(e.to_string().contains("fixed parameter"), "{e}");
    assert!(fmu.do_step(0.5, 0.1).is_err(), "not at 0.5 s");
    assert_eq!(
        fmu.phase(),
        Phase::Failed,
        "a refused step fails the instance"
    );
    let mut fmu = started("paper-160-ideal", 1.0);
    fmu.do_step(0.0, 0.01).expect("steps");
    fmu.terminate().expect("terminates");
    let e = fmu.do_step(0.01, 0.01).expect_err("terminated");
    assert!(e.to_string().contains("after fmi2Terminate"), "{e}");
    fmu.reset();
    assert_eq!(fmu.phase(), Phase::Instantiated);
}

#[test]
fn a_runaway_input_is_a_solver_failure_not_a_crash() {
    let mut fmu = started("paper-160-ideal", 1.0);
    fmu.do_step(0.0, 0.01).expect("steps");
    fmu.set_real(VR_PUMP_FEED, 1e300).expect("a legal input");
    let e = fmu.do_step(0.01, 0.01).expect_err("the pressure runs away");
    assert!(e.to_string().contains("the simulation failed"), "{e}");
}

/// The value reference of the parameter `key` (a parameter's is its row).
fn vr_of(key: &str) -> u32 {
    ROWS.iter().position(|r| r.key == key).expect("a row") as u32
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// The outputs at t = 0 of `preset` with `sets`, from the core's own run (its first sample).
fn core_outputs_at_start(preset: &str, sets: &[(&str, f64)]) -> Vec<f64> {
    let sim = Simulation::new(resolved(preset, sets)).expect("valid");
    Signal::ALL
        .iter()
        .map(|s| s.value(sim.trace(), 0))
        .collect()
}

fn resolved(preset: &str, sets: &[(&str, f64)]) -> Params {
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| ((*k).to_owned(), format!("{v:?}")))
        .collect();
    PresetSource::find(preset)
        .and_then(|s| s.resolve(&sets))
        .expect("valid")
}

#[test]
fn outputs_are_read_in_initialization_mode_as_they_start() {
    let preset = "paper-160-operating";
    let feed = ("pump.feed_lpm", 120.0);
    let air = ("fluid.air_content_pct", 2.5);
    let load = ("load.torque_nm", 500.0);
    let mut fmu = Instance::instantiate(true, &guid()).expect("instantiates");
    fmu.setup_experiment(None, 0.0, Some(1.5)).expect("setup");
    fmu.set_string(VR_PRESET, preset).expect("a shipped preset");
    fmu.set_real(vr_of(feed.0), feed.1).expect("in range");
    // Already after fmi2Instantiate: the start of the parameters set so far.
    let instantiated = outputs(&fmu);
    assert_eq!(
        bits(&instantiated),
        bits(&core_outputs_at_start(preset, &[feed]))
    );
    fmu.enter_initialization().expect("init");
    for (k, v) in [air, load] {
        fmu.set_real(vr_of(k), v).expect("in range");
    }
    let in_init = outputs(&fmu);
    let stage_in_init = fmu.get_integer(VR_STAGE).expect("stage");
    let expected = core_outputs_at_start(preset, &[feed, air, load]);
    assert_eq!(bits(&in_init), bits(&expected), "the core's first sample");
    // The parameters set reach the outputs: the preset's own start is another.
    let plain = core_outputs_at_start(preset, &[]);
    for name in ["q1_lpm", "e_mpa"] {
        let k = Signal::ALL
            .iter()
            .position(|s| s.column_name() == name)
            .expect("a signal");
        assert!(
            (in_init[k] - plain[k]).abs() > 1e-3 * plain[k].abs().max(1.0),
            "{name}: {} against the preset's {}",
            in_init[k],
            plain[k]
        );
    }
    let reference = Simulation::run(resolved(preset, &[feed, air, load])).expect("runs");
    assert_eq!(
        stage_in_init,
        i32::from(reference.stages().stage_at(0.0)),
        "the stage of the start-up at t = 0"
    );
    fmu.exit_initialization().expect("valid");
    assert_eq!(bits(&outputs(&fmu)), bits(&in_init), "the same start");
    assert_eq!(fmu.get_integer(VR_STAGE).expect("stage"), stage_in_init);
    // A parameter set after a read is taken: the next read is of the new start.
    let mut fmu = Instance::instantiate(true, &guid()).expect("instantiates");
    fmu.enter_initialization().expect("init");
    let before = outputs(&fmu);
    fmu.set_real(vr_of(air.0), air.1).expect("in range");
    let after = outputs(&fmu);
    assert_eq!(
        bits(&before),
        bits(&core_outputs_at_start("paper-160-ideal", &[]))
    );
    assert_eq!(
        bits(&after),
        bits(&core_outputs_at_start("paper-160-ideal", &[air]))
    );
    assert_ne!(bits(&before), bits(&after), "the air content moves E");
    fmu.set_real(VR_LOAD_TORQUE, 400.0).expect("an input");
    let mc = Signal::ALL
        .iter()
        .position(|s| *s == Signal::Mc)
        .expect("mc");
    assert_eq!(
        outputs(&fmu)[mc].to_bits(),
        400.0f64.to_bits(),
        "the input set"
    );
}

#[test]
fn without_a_stop_time_it_gives_the_same_run_and_stages() {
    let preset = "paper-160-ideal";
    let end = 2.0;
    let h = 1e-3;
    // Stop times at the last point, past the stage preview's reach, past run.t_end_s's range,
    // and none.
    let stops = [Some(end), Some(100.0), Some(7200.0), None];
    let mut fmus: Vec<Instance> = stops
        .iter()
        .map(|stop| {
            let mut fmu = Instance::instantiate(true, &guid()).expect("instantiates");
            fmu.setup_experiment(None, 0.0, *stop).expect("setup");
            fmu.enter_initialization().expect("init");
            fmu.set_string(VR_PRESET, preset).expect("a shipped preset");
            fmu.exit_initialization().expect("valid");
            fmu
        })
        .collect();
    let params = Params::shipped(preset).expect("ships").expect("valid");
    let t_end = params.run.t_end_s;
    let reference = Simulation::run(params).expect("runs").stages();
    assert!(
        reference.t_steady_s.is_some_and(|t| t < t_end),
        "{reference:?}"
    );
    let mut seen = [0usize; 5];
    for k in 0..=(end / h).round() as usize {
        if k > 0 {
            for fmu in &mut fmus {
                fmu.do_step(fmu.time_s(), h).expect("steps");
            }
        }
        let t = fmus[0].time_s();
        let first = bits(&outputs(&fmus[0]));
        let stage = fmus[0].get_integer(VR_STAGE).expect("stage");
        for (fmu, stop) in fmus.iter().zip(stops).skip(1) {
            assert_eq!(bits(&outputs(fmu)), first, "stop time {stop:?}, t = {t} s");
            assert_eq!(
                fmu.get_integer(VR_STAGE).expect("stage"),
                stage,
                "stop time {stop:?}, t = {t} s"
            );
        }
        // The stages of the preset's run, and steady operation after it.
        let expected = if t < t_end - 1e-9 {
            reference.stage_at(t + 1e-9 * t.max(1.0))
        } else {
            4
        };
        assert_eq!(stage, i32::from(expected), "t = {t} s");
        seen[stage as usize] += 1;
    }
    assert!(seen[1..].iter().all(|n| *n > 0), "every stage: {seen:?}");
}

#[test]
fn every_parameter_is_accepted_at_its_declared_bounds_and_refused_past_them() {
    let bounds = declared_bounds(&model_description_xml(), |v| {
        v.contains("causality=\"parameter\"") && v.contains("<Real")
    });
    assert_eq!(bounds.len(), ROWS.len(), "a Real parameter per row");
    let mut fmu = Instance::instantiate(true, &guid()).expect("instantiates");
    for (vr, name, min, max) in bounds {
        for (at, value) in [("min", min), ("max", max)] {
            if let Err(e) = fmu.set_real(vr, value) {
                panic!("{name} at its declared {at} {value:?}: {e}");
            }
        }
        // No subnormal in the text: C's strtod reads one as an underflow.
        for value in [min, max] {
            assert!(value == 0.0 || value.is_normal(), "{name}: {value:?}");
        }
        // The declared bounds are the last values accepted: the next doubles out are refused.
        // An open end at 0 is declared as the least normal double; below it, 0 is refused.
        let below = if min.to_bits() == f64::MIN_POSITIVE.to_bits() {
            0.0
        } else {
            min.next_down()
        };
        for value in [below, max.next_up()] {
            assert!(
                fmu.set_real(vr, value).is_err(),
                "{name} = {value:?} is outside [{min:?}, {max:?}]"
            );
        }
    }
    for vr in [VR_LOAD_TORQUE, VR_PUMP_FEED] {
        fmu.set_real(vr, 0.0).expect("an input at its declared min");
    }
}
