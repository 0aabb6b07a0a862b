//! The integrator's floor (`hydrodrive_core::solver::floor`) for instruction counts:
//!
//! ```text
//! cargo build --release -p hydrodrive-core --example floor
//! valgrind --tool=callgrind target/release/examples/floor STEPS REPEATS
//! ```
//!
//! integrates the free system over 1.5 s in STEPS steps (default 3336, `paper-160-operating`'s
//! count at rtol 1e-5), REPEATS times (default 20), and prints the statistics of one solve.

fn main() {
    let mut args = std::env::args().skip(1);
    let steps: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(3336);
    let repeats: u32 = args.next().and_then(|a| a.parse().ok()).unwrap_or(20);
    let mut last = None;
    for _ in 0..repeats {
        last = Some(hydrodrive_core::solver::floor::run(
            std::hint::black_box(steps),
            1.5,
            1e-5,
        ));
    }
    match last {
        Some(Ok(stats)) => println!("{stats:?}"),
        Some(Err(e)) => {
            eprintln!("floor: {e}");
            std::process::exit(1);
        }
        None => eprintln!("floor: no repeats"),
    }
}
