//! `solver-peers`: hydrodrive's compiled model (its right-hand side, dense Jacobian, event
//! functions, mode switches and breakpoints) solved by library integrators — diffsol's BDF and
//! SDIRK methods, SUNDIALS CVODE — and by hydrodrive's own Rosenbrock integrator, on the same
//! presets and tolerances, each run measured the same way. One machine-readable row per run.
//!
//! ```text
//! cargo run --release -p hydrodrive-solver-peers -- [--preset NAME]... [--solver NAME]...
//!     [--rtol X]... [--quick] [--repeats N] [--budget S] [--ref-tol X]
//!     [--breakpoints stop|ignore|restart] [--format jsonl|csv] [--trace] [--set KEY=VALUE]...
//! ```
//!
//! Solvers: `hydrodrive`, `diffsol-bdf`, `diffsol-sdirk` (ESDIRK34), `diffsol-tr-bdf2`,
//! `cvode` (default: all but TR-BDF2). CVODE is there when built with `--features cvode` (it
//! links the system's SUNDIALS). Every run uses rtol as given and atol = rtol × the
//! model's size per state (hydrodrive's rule). Each row: the wall time (the best of the
//! repeats), the work (RHS and Jacobian evaluations, steps, rejected steps, events, restarts),
//! peak p1 and its time, t_close (hydrodrive's rule on the trace), and the errors of peak p1,
//! t_close and the p1 trace (RMS over hydrodrive's sampling grid) against hydrodrive at
//! `--ref-tol` (1e-11). With `--format jsonl` a row `"solver": "reference"` per preset comes
//! first; `--trace` adds each run's p1 trace (`p1_mpa`, the grid's values) to its row.
//! `--set KEY=VALUE` overrides a preset key for every run and the reference (as
//! `hydrodrive run --set`), e.g. `run.sample_interval_s=0.01` to see what sampling costs.

#[cfg(feature = "cvode")]
mod cvode;
mod dsol;
mod hd;
mod model;
mod record;

use hydrodrive_core::params::{Params, PresetSource};
use model::Breakpoints;
use record::Outcome;
use serde_json::{Value, json};

const PRESETS: [&str; 2] = ["paper-160-ideal", "paper-160-operating"];
const TOLS: [f64; 7] = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9];
const TOLS_QUICK: [f64; 3] = [1e-3, 1e-5, 1e-7];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Solver {
    Hydrodrive,
    Diffsol(dsol::Method),
    Cvode,
}

impl Solver {
    fn parse(s: &str) -> Result<Self, String> {
        Ok(match s {
            "hydrodrive" => Self::Hydrodrive,
            "diffsol-bdf" => Self::Diffsol(dsol::Method::Bdf),
            "diffsol-sdirk" | "diffsol-esdirk34" => Self::Diffsol(dsol::Method::Esdirk34),
            "diffsol-tr-bdf2" => Self::Diffsol(dsol::Method::TrBdf2),
            "cvode" => Self::Cvode,
            _ => {
                return Err(format!(
                    "--solver {s}: expected hydrodrive, diffsol-bdf, diffsol-sdirk, diffsol-tr-bdf2 or cvode"
                ));
            }
        })
    }

    /// The row's name (bench/compare.py's table and legend).
    fn name(self) -> &'static str {
        match self {
            Self::Hydrodrive => "hydrodrive",
            Self::Diffsol(dsol::Method::Bdf) => "diffsol BDF",
            Self::Diffsol(dsol::Method::Esdirk34) => "diffsol SDIRK",
            Self::Diffsol(dsol::Method::TrBdf2) => "diffsol TR-BDF2",
            Self::Cvode => "CVODE compiled",
        }
    }

    /// The method behind the name.
    fn method(self) -> &'static str {
        match self {
            Self::Hydrodrive => "RODAS (Rosenbrock, order 4(3))",
            Self::Diffsol(dsol::Method::Bdf) => "BDF orders 1-5, Newton, nalgebra LU",
            Self::Diffsol(dsol::Method::Esdirk34) => "ESDIRK34, Newton, nalgebra LU",
            Self::Diffsol(dsol::Method::TrBdf2) => "TR-BDF2, Newton, nalgebra LU",
            Self::Cvode => "SUNDIALS CVODE BDF, Newton, dense LU",
        }
    }

    fn solve(self, params: &Params, rtol: f64, bp: Breakpoints) -> Result<Outcome, String> {
        match self {
            Self::Hydrodrive => hd::solve(params),
            Self::Diffsol(m) => dsol::solve(params, rtol, bp, m),
            #[cfg(feature = "cvode")]
            Self::Cvode => cvode::solve(params, rtol, bp),
            #[cfg(not(feature = "cvode"))]
            Self::Cvode => Err(format!(
                "built without CVODE (rtol {rtol:e}, {bp:?}, preset {}): \
                 cargo build --release -p hydrodrive-solver-peers --features cvode",
                params.name
            )),
        }
    }
}

struct Args {
    presets: Vec<String>,
    solvers: Vec<Solver>,
    tols: Vec<f64>,
    ref_tol: f64,
    repeats: usize,
    budget_s: f64,
    breakpoints: Breakpoints,
    csv: bool,
    trace: bool,
    /// Preset overrides for every run and the reference (`--set KEY=VALUE`).
    sets: Vec<String>,
}

const USAGE: &str = "usage: solver-peers [--preset NAME]... [--solver NAME]... [--rtol X]... \
[--quick] [--repeats N] [--budget S] [--ref-tol X] [--breakpoints stop|ignore|restart] \
[--format jsonl|csv] [--trace] [--set KEY=VALUE]...";

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        presets: Vec::new(),
        solvers: Vec::new(),
        tols: Vec::new(),
        ref_tol: 1e-11,
        repeats: 5,
        budget_s: 0.25,
        breakpoints: Breakpoints::Stop,
        csv: false,
        trace: false,
        sets: Vec::new(),
    };
    let mut quick = false;
    let mut it = std::env::args().skip(1);
    let num = |flag: &str, v: Option<String>| -> Result<f64, String> {
        v.ok_or_else(|| format!("{flag} needs a value"))?
            .parse::<f64>()
            .map_err(|e| format!("{flag}: {e}"))
    };
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--preset" => a
                .presets
                .push(it.next().ok_or("--preset needs a value")?.to_owned()),
            "--solver" => a
                .solvers
                .push(Solver::parse(&it.next().ok_or("--solver needs a value")?)?),
            "--rtol" => a.tols.push(num("--rtol", it.next())?),
            "--ref-tol" => a.ref_tol = num("--ref-tol", it.next())?,
            "--repeats" => a.repeats = num("--repeats", it.next())?.max(1.0) as usize,
            "--budget" => a.budget_s = num("--budget", it.next())?,
            "--breakpoints" => {
                a.breakpoints =
                    Breakpoints::parse(&it.next().ok_or("--breakpoints needs a value")?)?;
            }
            "--format" => match it.next().as_deref() {
                Some("csv") => a.csv = true,
                Some("jsonl") => a.csv = false,
                other => return Err(format!("--format {other:?}: expected jsonl or csv")),
            },
            "--trace" => a.trace = true,
            "--set" => a.sets.push(it.next().ok_or("--set needs KEY=VALUE")?),
            "--quick" => quick = true,
            "-h" | "--help" => return Err(USAGE.to_owned()),
            _ => return Err(format!("unknown argument {arg}\n{USAGE}")),
        }
    }
    if a.presets.is_empty() {
        a.presets = PRESETS.iter().map(|s| (*s).to_owned()).collect();
    }
    if a.solvers.is_empty() {
        a.solvers = vec![
            Solver::Hydrodrive,
            Solver::Diffsol(dsol::Method::Bdf),
            Solver::Diffsol(dsol::Method::Esdirk34),
        ];
        if cfg!(feature = "cvode") {
            a.solvers.push(Solver::Cvode);
        }
    }
    if a.tols.is_empty() {
        a.tols = if quick {
            TOLS_QUICK.to_vec()
        } else {
            TOLS.to_vec()
        };
    }
    if quick {
        a.repeats = a.repeats.min(3);
    }
    Ok(a)
}

fn resolve(preset: &str, rtol: f64, sets: &[String]) -> Result<Params, String> {
    let mut overrides = sets.to_vec();
    overrides.push(format!("run.rel_tol={rtol:e}"));
    PresetSource::find(preset)
        .and_then(|s| s.resolve(&hydrodrive_core::params::parse_overrides(&overrides)?))
        .map_err(|e| e.to_string())
}

/// Runs one case: the first run gives the numbers, then repeats (at least `repeats` within
/// 1.5 s, and as many as fill `budget_s`, up to 1000) give the best wall time.
fn timed(
    solver: Solver,
    params: &Params,
    rtol: f64,
    args: &Args,
) -> Result<(Outcome, usize), String> {
    let mut best = solver.solve(params, rtol, args.breakpoints)?;
    let mut spent = best.wall_s;
    let mut n = 1;
    while (n < args.repeats && spent < 1.5) || (spent < args.budget_s && n < 1000) {
        let again = solver.solve(params, rtol, args.breakpoints)?;
        spent += again.wall_s;
        best.wall_s = best.wall_s.min(again.wall_s);
        n += 1;
    }
    Ok((best, n))
}

fn finite(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

/// The row of a run: `who` is (solver, method).
fn row(
    (solver, method): (&str, &str),
    preset: &str,
    rtol: f64,
    run: &Outcome,
    repeats: usize,
    reference: &Outcome,
    trace: bool,
) -> Value {
    let e = run.errors(reference);
    let mut v = json!({
        "solver": solver,
        "method": method,
        "preset": preset,
        "rtol": rtol,
        "wall_s": run.wall_s,
        "repeats": repeats,
        "rhs_evals": run.rhs_evals,
        "jac_evals": run.jac_evals,
        "steps": run.steps,
        "rejected": run.rejected,
        "events": run.events,
        "restarts": run.restarts,
        "peak_p1_mpa": run.peak.1 * 1e-6,
        "t_peak_s": run.peak.0,
        "t_close_s": run.t_close_s,
        "err_peak_mpa": finite(e.peak_mpa),
        "err_t_close_s": finite(e.t_close_s),
        "err_rms_mpa": finite(e.rms_mpa),
        "samples": run.trace.len(),
    });
    if trace {
        v["p1_mpa"] = json!(run.trace.p1_pa.iter().map(|p| p * 1e-6).collect::<Vec<_>>());
    }
    v
}

const CSV_COLUMNS: [&str; 19] = [
    "solver",
    "preset",
    "rtol",
    "wall_s",
    "repeats",
    "rhs_evals",
    "jac_evals",
    "steps",
    "rejected",
    "events",
    "restarts",
    "peak_p1_mpa",
    "t_peak_s",
    "t_close_s",
    "err_peak_mpa",
    "err_t_close_s",
    "err_rms_mpa",
    "samples",
    "failed",
];

fn emit(v: &Value, csv: bool) {
    if csv {
        let cells: Vec<String> = CSV_COLUMNS
            .iter()
            .map(|k| match &v[*k] {
                Value::Null => String::new(),
                Value::String(s) => s.replace(',', ";"),
                other => other.to_string(),
            })
            .collect();
        println!("{}", cells.join(","));
    } else {
        println!("{v}");
    }
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    if args.csv {
        println!("{}", CSV_COLUMNS.join(","));
    }
    for preset in &args.presets {
        let reference = match resolve(preset, args.ref_tol, &args.sets).and_then(|p| hd::solve(&p))
        {
            Ok(r) => r,
            Err(e) => {
                eprintln!("{preset}: reference: {e}");
                std::process::exit(1);
            }
        };
        if !args.csv {
            let mut v = row(
                ("reference", "hydrodrive"),
                preset,
                args.ref_tol,
                &reference,
                1,
                &reference,
                args.trace,
            );
            v["wall_s"] = Value::Null;
            emit(&v, false);
        }
        for &solver in &args.solvers {
            for &rtol in &args.tols {
                let result =
                    resolve(preset, rtol, &args.sets).and_then(|p| timed(solver, &p, rtol, &args));
                let v = match result {
                    Ok((run, n)) => row(
                        (solver.name(), solver.method()),
                        preset,
                        rtol,
                        &run,
                        n,
                        &reference,
                        args.trace,
                    ),
                    Err(e) => json!({
                        "solver": solver.name(), "method": solver.method(), "preset": preset,
                        "rtol": rtol, "failed": e,
                    }),
                };
                emit(&v, args.csv);
                eprintln!("{preset}: {} rtol {rtol:e} done", solver.name());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every peer, at a tight tolerance, agrees with hydrodrive's reference as the Python peers
    /// do (peak p1, t_close, the p1 trace) and switches modes as often.
    #[test]
    fn peers_agree_with_the_reference_on_the_ideal_start_up() {
        let reference = resolve("paper-160-ideal", 1e-11, &[])
            .and_then(|p| hd::solve(&p))
            .expect("reference");
        let mut solvers = vec![
            Solver::Diffsol(dsol::Method::Bdf),
            Solver::Diffsol(dsol::Method::Esdirk34),
            Solver::Diffsol(dsol::Method::TrBdf2),
        ];
        if cfg!(feature = "cvode") {
            solvers.push(Solver::Cvode);
        }
        for solver in solvers {
            let params = resolve("paper-160-ideal", 1e-8, &[]).expect("preset");
            let run = solver
                .solve(&params, 1e-8, Breakpoints::Stop)
                .expect("solves");
            let e = run.errors(&reference);
            assert!(e.peak_mpa < 1e-4, "{}: {e:?}", solver.name());
            assert!(e.t_close_s < 1e-6, "{}: {e:?}", solver.name());
            assert!(e.rms_mpa < 1e-4, "{}: {e:?}", solver.name());
            assert_eq!(run.events, reference.events, "{}", solver.name());
        }
    }

    #[test]
    fn a_zero_event_function_is_handed_over_as_positive() {
        assert!(model::root_value(0.0) > 0.0);
        assert!(model::root_value(-0.0) > 0.0);
        assert!(model::root_value(-1e-300) < 0.0);
        assert!(model::root_value(2.0) > 1.9);
        // its product with a small negative value does not underflow to 0
        assert!(model::root_value(0.0) * -1e-150 < 0.0);
    }
}
