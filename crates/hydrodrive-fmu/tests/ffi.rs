//! The FMU through its C functions, as an importer calls them: two instances in one process,
//! with different presets, parameters, tolerances and stop times, stepped in turn, each give
//! what the same instance gives alone.

// The test calls the library's exported C functions, which is what `unsafe` is for here.
#![allow(unsafe_code)]

use hydrodrive_core::signals::Signal;
use hydrodrive_fmu::guid;
use hydrodrive_fmu::variables::{VR_LOAD_TORQUE, VR_OUTPUTS, VR_PRESET, VR_STAGE};
use std::ffi::{CStr, CString, c_char, c_int, c_uint, c_void};

const OK: c_int = 0;
const CO_SIMULATION: c_int = 1;

/// `fmi2CallbackFunctions` with no logger and no memory functions: the FMU needs neither.
#[repr(C)]
struct Callbacks {
    logger: *const c_void,
    allocate_memory: *const c_void,
    free_memory: *const c_void,
    step_finished: *const c_void,
    component_environment: *mut c_void,
}

unsafe extern "C" {
    fn fmi2Instantiate(
        instance_name: *const c_char,
        fmu_type: c_int,
        guid: *const c_char,
        resource_location: *const c_char,
        functions: *const Callbacks,
        visible: c_int,
        logging_on: c_int,
    ) -> *mut c_void;
    fn fmi2FreeInstance(c: *mut c_void);
    fn fmi2SetupExperiment(
        c: *mut c_void,
        tolerance_defined: c_int,
        tolerance: f64,
        start_time: f64,
        stop_time_defined: c_int,
        stop_time: f64,
    ) -> c_int;
    fn fmi2EnterInitializationMode(c: *mut c_void) -> c_int;
    fn fmi2ExitInitializationMode(c: *mut c_void) -> c_int;
    fn fmi2Terminate(c: *mut c_void) -> c_int;
    fn fmi2SetReal(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *const f64) -> c_int;
    fn fmi2GetReal(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *mut f64) -> c_int;
    fn fmi2GetInteger(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *mut c_int) -> c_int;
    fn fmi2SetString(
        c: *mut c_void,
        vr: *const c_uint,
        nvr: usize,
        value: *const *const c_char,
    ) -> c_int;
    fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, no_set_state_prior: c_int) -> c_int;
}

/// `fmi2Instantiate` for co-simulation, with no callbacks, not visible, not logging; `resources`
/// the `resources/` folder's URI (a circuit's), if any.
fn instantiate(name: &CStr, guid: &CStr, resources: Option<&CStr>) -> *mut c_void {
    let callbacks = Callbacks {
        logger: std::ptr::null(),
        allocate_memory: std::ptr::null(),
        free_memory: std::ptr::null(),
        step_finished: std::ptr::null(),
        component_environment: std::ptr::null_mut(),
    };
    // SAFETY: NUL-terminated strings and a callback struct alive for the call.
    unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            CO_SIMULATION,
            guid.as_ptr(),
            resources.map_or(std::ptr::null(), CStr::as_ptr),
            &callbacks,
            0,
            0,
        )
    }
}

/// What an instance is set up with.
struct Setup {
    name: &'static str,
    preset: &'static str,
    sets: &'static [(&'static str, f64)],
    tolerance: Option<f64>,
    stop_s: Option<f64>,
    h_s: f64,
    /// A load torque set at a communication point: (t s, N·m).
    load_at: Option<(f64, f64)>,
}

const A: Setup = Setup {
    name: "a",
    preset: "paper-160-ideal",
    sets: &[("valve.preload_mm", 1.5), ("motor.inertia_kg_m2", 5.0)],
    tolerance: Some(1e-6),
    stop_s: Some(1.0),
    h_s: 2e-3,
    load_at: None,
};

const B: Setup = Setup {
    name: "b",
    preset: "paper-160-operating",
    sets: &[("fluid.air_content_pct", 2.5), ("pump.feed_lpm", 120.0)],
    tolerance: None,
    stop_s: None,
    h_s: 2.5e-3,
    load_at: Some((0.5, 500.0)),
};

/// The communication points of a run.
const STEPS: usize = 400;

/// One instance behind the C functions.
struct Fmu {
    c: *mut c_void,
    setup: &'static Setup,
    k: usize,
    /// Every communication point's outputs and stage, as bits.
    seen: Vec<Vec<u64>>,
}

fn vr_of(key: &str) -> c_uint {
    hydrodrive_core::params::ROWS
        .iter()
        .position(|r| r.key == key)
        .expect("a row") as c_uint
}

impl Fmu {
    fn new(setup: &'static Setup) -> Self {
        let name = CString::new(setup.name).expect("a name");
        let guid = CString::new(guid()).expect("a GUID");
        let c = instantiate(&name, &guid, None);
        assert!(!c.is_null(), "{}: instantiated", setup.name);
        Self {
            c,
            setup,
            k: 0,
            seen: Vec::new(),
        }
    }

    fn check(&self, status: c_int, call: &str) {
        assert_eq!(status, OK, "{}: {call}", self.setup.name);
    }

    fn set_real(&self, vr: c_uint, value: f64) {
        // SAFETY: one value reference and one value.
        self.check(
            unsafe { fmi2SetReal(self.c, &vr, 1, &value) },
            "fmi2SetReal",
        );
    }

    /// fmi2SetupExperiment, the preset and the parameters, and initialization.
    fn initialise(&mut self) {
        let s = self.setup;
        // SAFETY: an instance from fmi2Instantiate, not freed.
        self.check(
            unsafe {
                fmi2SetupExperiment(
                    self.c,
                    c_int::from(s.tolerance.is_some()),
                    s.tolerance.unwrap_or(0.0),
                    0.0,
                    c_int::from(s.stop_s.is_some()),
                    s.stop_s.unwrap_or(0.0),
                )
            },
            "fmi2SetupExperiment",
        );
        // SAFETY: as above.
        self.check(
            unsafe { fmi2EnterInitializationMode(self.c) },
            "fmi2EnterInitializationMode",
        );
        let preset = CString::new(s.preset).expect("a name");
        let p = preset.as_ptr();
        // SAFETY: one value reference and one string.
        self.check(
            unsafe { fmi2SetString(self.c, &VR_PRESET, 1, &p) },
            "fmi2SetString",
        );
        for (key, value) in s.sets {
            self.set_real(vr_of(key), *value);
        }
        // SAFETY: as above.
        self.check(
            unsafe { fmi2ExitInitializationMode(self.c) },
            "fmi2ExitInitializationMode",
        );
        self.read();
    }

    /// The outputs and the stage at the communication point reached.
    fn read(&mut self) {
        let vrs: Vec<c_uint> = (0..Signal::ALL.len() as c_uint)
            .map(|i| VR_OUTPUTS + i)
            .collect();
        let mut values = vec![f64::NAN; vrs.len()];
        let mut stage: c_int = -1;
        // SAFETY: arrays of `vrs.len()` elements, and one for the stage.
        self.check(
            unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) },
            "fmi2GetReal",
        );
        // SAFETY: one value reference and one place for its value.
        self.check(
            unsafe { fmi2GetInteger(self.c, &VR_STAGE, 1, &mut stage) },
            "fmi2GetInteger",
        );
        let mut row: Vec<u64> = values.iter().map(|v| v.to_bits()).collect();
        row.push(stage as u64);
        self.seen.push(row);
    }

    fn step(&mut self) {
        let h = self.setup.h_s;
        let t = self.k as f64 * h;
        if let Some((at, load)) = self.setup.load_at
            && (t - at).abs() < h / 2.0
        {
            self.set_real(VR_LOAD_TORQUE, load);
        }
        // SAFETY: an instance from fmi2Instantiate, not freed.
        self.check(unsafe { fmi2DoStep(self.c, t, h, 1) }, "fmi2DoStep");
        self.k += 1;
        self.read();
    }

    fn finish(self) -> Vec<Vec<u64>> {
        // SAFETY: an instance from fmi2Instantiate, freed once here.
        unsafe {
            self.check(fmi2Terminate(self.c), "fmi2Terminate");
            fmi2FreeInstance(self.c);
        }
        self.seen
    }
}

fn alone(setup: &'static Setup) -> Vec<Vec<u64>> {
    let mut fmu = Fmu::new(setup);
    fmu.initialise();
    for _ in 0..STEPS {
        fmu.step();
    }
    fmu.finish()
}

#[test]
fn two_instances_in_one_process_share_nothing() {
    let (lone_a, lone_b) = (alone(&A), alone(&B));
    assert_ne!(lone_a, lone_b, "the two setups give two runs");
    // Both instantiated before either is set up, set up in turn, stepped in turn.
    let mut a = Fmu::new(&A);
    let mut b = Fmu::new(&B);
    b.initialise();
    a.initialise();
    for _ in 0..STEPS {
        a.step();
        b.step();
    }
    let (a, b) = (a.finish(), b.finish());
    for (name, together, lone) in [("a", &a, &lone_a), ("b", &b, &lone_b)] {
        assert_eq!(together.len(), STEPS + 1);
        if let Some(k) = (0..lone.len()).find(|&k| together[k] != lone[k]) {
            panic!("{name}: communication point {k} differs from the instance alone");
        }
    }
    let stages: Vec<u64> = b.iter().map(|r| r[Signal::ALL.len()]).collect();
    assert!(
        stages.iter().any(|s| *s != 0),
        "b has stages before its input"
    );
}

/// A circuit's FMU behind the C functions: its `resources/circuit.toml` in a folder of its own,
/// given to `fmi2Instantiate` as a `file:` URI (with a space, percent-encoded, in the path).
struct CircuitFmu {
    c: *mut c_void,
    outputs: Vec<c_uint>,
    input: Option<(c_uint, usize, f64)>,
    k: usize,
    h: f64,
    seen: Vec<Vec<u64>>,
}

impl CircuitFmu {
    fn new(name: &str, input: Option<Step>, h: f64) -> Self {
        let text = hydrodrive_core::params::PresetSource::find(name)
            .expect("ships")
            .text;
        let model = hydrodrive_fmu::CircuitModel::from_text(name, &text).expect("a circuit");
        let dir = std::env::temp_dir().join(format!(
            "hydrodrive-fmu-test {}-{name}-{}",
            std::process::id(),
            input.is_some()
        ));
        std::fs::create_dir_all(&dir).expect("a folder");
        std::fs::write(dir.join("circuit.toml"), &text).expect("written");
        let uri = format!("file://{}", dir.display()).replace(' ', "%20");
        let (uri, guid, iname) = (
            CString::new(uri).expect("a URI"),
            CString::new(model.guid.clone()).expect("a GUID"),
            CString::new(name).expect("a name"),
        );
        let c = instantiate(&iname, &guid, Some(&uri));
        assert!(!c.is_null(), "{name}: instantiated from {}", dir.display());
        // The circuit is read at fmi2Instantiate: the folder may go.
        let _ = std::fs::remove_dir_all(&dir);
        let outputs = (0..model.outputs.len() as c_uint)
            .map(|i| hydrodrive_fmu::circuit::VR_OUTPUTS + i)
            .collect();
        let input = input.map(|(n, k, v)| (model.vr_of(n).expect("an input"), k, v));
        // SAFETY: an instance from fmi2Instantiate, not freed.
        unsafe {
            assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(fmi2EnterInitializationMode(c), OK);
            assert_eq!(fmi2ExitInitializationMode(c), OK);
        }
        let mut me = Self {
            c,
            outputs,
            input,
            k: 0,
            h,
            seen: Vec::new(),
        };
        me.read();
        me
    }

    fn read(&mut self) {
        let mut values = vec![f64::NAN; self.outputs.len()];
        // SAFETY: arrays of `outputs.len()` elements.
        let status = unsafe {
            fmi2GetReal(
                self.c,
                self.outputs.as_ptr(),
                self.outputs.len(),
                values.as_mut_ptr(),
            )
        };
        assert_eq!(status, OK);
        self.seen.push(values.iter().map(|v| v.to_bits()).collect());
    }

    fn step(&mut self) {
        if let Some((vr, k, v)) = self.input
            && k == self.k
        {
            // SAFETY: one value reference and one value.
            assert_eq!(unsafe { fmi2SetReal(self.c, &vr, 1, &v) }, OK);
        }
        let t = self.k as f64 * self.h;
        // SAFETY: an instance from fmi2Instantiate, not freed.
        assert_eq!(unsafe { fmi2DoStep(self.c, t, self.h, 1) }, OK);
        self.k += 1;
        self.read();
    }

    fn finish(self) -> Vec<Vec<u64>> {
        // SAFETY: an instance from fmi2Instantiate, freed once here.
        unsafe {
            assert_eq!(fmi2Terminate(self.c), OK);
            fmi2FreeInstance(self.c);
        }
        self.seen
    }
}

/// An input set before a communication step: (input, step, value).
type Step = (&'static str, usize, f64);

#[test]
fn two_circuits_in_one_process_share_nothing() {
    const N: usize = 1500;
    let setups: [(&str, Option<Step>, f64); 2] = [
        (
            "circuit-water-hammer",
            Some(("valve_position", 500, 0.5)),
            2e-4,
        ),
        (
            "circuit-cylinder",
            Some(("lift_load_n", 700, 30_000.0)),
            2e-3,
        ),
    ];
    let alone: Vec<Vec<Vec<u64>>> = setups
        .iter()
        .map(|(name, input, h)| {
            let mut f = CircuitFmu::new(name, *input, *h);
            for _ in 0..N {
                f.step();
            }
            f.finish()
        })
        .collect();
    let mut both: Vec<CircuitFmu> = setups
        .iter()
        .map(|(name, input, h)| CircuitFmu::new(name, *input, *h))
        .collect();
    for _ in 0..N {
        for f in &mut both {
            f.step();
        }
    }
    for ((together, lone), (name, ..)) in both
        .into_iter()
        .map(CircuitFmu::finish)
        .zip(&alone)
        .zip(&setups)
    {
        assert_eq!(together.len(), N + 1);
        if let Some(k) = (0..lone.len()).find(|&k| together[k] != lone[k]) {
            panic!("{name}: communication point {k} differs from the instance alone");
        }
    }
}
