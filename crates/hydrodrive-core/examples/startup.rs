//! A shipped preset's start-up, repeated, for instruction counts:
//!
//! ```text
//! cargo build --release -p hydrodrive-core --example startup
//! valgrind --tool=callgrind target/release/examples/startup PRESET REPEATS
//! ```
//!
//! runs PRESET (default `paper-160-operating`) from t = 0 to its `run.t_end_s` REPEATS times
//! (default 1), as `hydrodrive run --repeat` does, and prints the summary of the last run and a
//! digest of its trace. The set-up (parsing, the summary) is the same whatever REPEATS: the
//! difference between 11 repeats and 1, over 10, is what one start-up costs. The digest (every
//! column's sum, to 17 digits) shows whether a change to the model moved the results at all.

use hydrodrive_core::params::PresetSource;
use hydrodrive_core::sim::Simulation;
use hydrodrive_core::summary::Summary;

fn main() {
    let mut args = std::env::args().skip(1);
    let preset = args
        .next()
        .unwrap_or_else(|| "paper-160-operating".to_owned());
    let repeats: u32 = args.next().and_then(|a| a.parse().ok()).unwrap_or(1);
    let params = match PresetSource::find(&preset).and_then(|s| s.resolve(&[])) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("startup: {e}");
            std::process::exit(1);
        }
    };
    let mut last = None;
    for _ in 0..repeats {
        match Simulation::run(std::hint::black_box(params.clone())) {
            Ok(sim) => last = Some(sim),
            Err(e) => {
                eprintln!("startup: {e}");
                std::process::exit(1);
            }
        }
    }
    let Some(sim) = last else {
        eprintln!("startup: no repeats");
        return;
    };
    print!("{}", Summary::of(&sim).to_text());
    let (t_peak, p_peak) = sim.peak_p1();
    println!("peak p1 exact     {p_peak:.17e} Pa at {t_peak:.17e} s");
    let tr = sim.trace();
    let sum = |c: &[f64]| c.iter().sum::<f64>();
    for (name, col) in [
        ("p1", &tr.p1_pa),
        ("m2", &tr.m2_nm),
        ("omega2", &tr.omega2_rad_s),
        ("q1", &tr.q1_m3_s),
        ("q2", &tr.q2_m3_s),
        ("q3", &tr.q3_m3_s),
        ("x", &tr.valve_x_m),
        ("e", &tr.e_pa),
        ("mc", &tr.mc_nm),
    ] {
        println!("digest {name:<7} {:.17e}", sum(col));
    }
}
