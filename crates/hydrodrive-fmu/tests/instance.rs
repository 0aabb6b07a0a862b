//! The FMU's safe instance, driven as an importer would: the description it publishes, the
//! unconnected run against `Simulation::run`, an input step, and the refusals of wrong calls.

use hydrodrive_core::params::{Params, ROWS};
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
