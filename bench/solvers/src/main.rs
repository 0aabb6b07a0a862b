//! `solver-peers`: hydrodrive's compiled systems — the drive of the paper's presets and circuits
//! of elements (`circuit-water-hammer`) — with their right-hand sides, Jacobians, event
//! functions, mode switches and breakpoints, solved by library integrators (diffsol's BDF and
//! SDIRK methods, SUNDIALS CVODE with a dense or, for a circuit, a band linear solver) and by
//! hydrodrive's own Rosenbrock integrator, on the same presets and tolerances, each run measured
//! the same way. One machine-readable row per run.
//!
//! ```text
//! cargo run --release -p hydrodrive-solver-peers -- [--preset NAME]... [--solver NAME]...
//!     [--rtol X]... [--quick] [--repeats N] [--budget S] [--ref-tol X]
//!     [--breakpoints stop|ignore|restart] [--format jsonl|csv] [--trace] [--set KEY=VALUE]...
//! ```
//!
//! Solvers: `hydrodrive` (as `hydrodrive run` solves a preset: `Simulation`, or
//! `CircuitSimulation` for a circuit), `hydrodrive-loop` (its integrator stepped by the peers'
//! loop and recorder), `diffsol-bdf`, `diffsol-sdirk` (ESDIRK34), `diffsol-tr-bdf2`, `cvode`
//! (dense), `cvode-band` (circuits: the band of `OdeSystem::bandwidth`). Default: hydrodrive,
//! BDF, SDIRK and CVODE, and for a circuit CVODE band too. CVODE is there when built with
//! `--features cvode` (it links the system's SUNDIALS). Every run uses rtol as given and
//! atol = rtol × the system's size per state (hydrodrive's rule). Each row: the wall time (the
//! best of the repeats), the work (RHS evaluations, those inside Jacobians included; Jacobians,
//! LU factorisations, Newton iterations, steps, rejected steps, events, restarts), the measured
//! pressure's located peak (the drive's p1, the circuit's node `p2`), for the drive t_close
//! (hydrodrive's rule on the trace), and the errors against hydrodrive at `--ref-tol` (1e-11
//! for a drive, 1e-10 for a circuit): peak, t_close, the measured pressure's RMS over
//! hydrodrive's sampling grid, and for a circuit every node's RMS error over its range in the
//! reference (the largest). With `--format jsonl` a row `"solver": "reference"` per preset comes
//! first; `--trace` adds each run's measured trace (`p1_mpa` for a drive, `signal_mpa` for a
//! circuit). `--set KEY=VALUE` overrides a preset key for every run and the reference (as
//! `hydrodrive run --set`), e.g. `run.sample_interval_s=0.01` to see what sampling costs.

#[cfg(feature = "cvode")]
mod cvode;
mod dsol;
mod hd;
mod model;
mod record;

use hydrodrive_core::circuit::Circuit;
use hydrodrive_core::model::{Drive, Forcing, Mode};
use hydrodrive_core::params::{Params, PresetSource};
use hydrodrive_core::solver::OdeSystem;
use model::{Breakpoints, System};
use record::Outcome;
use serde_json::{Value, json};

const PRESETS: [&str; 3] = [
    "paper-160-ideal",
    "paper-160-operating",
    "circuit-water-hammer",
];
const TOLS: [f64; 7] = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9];
const TOLS_QUICK: [f64; 3] = [1e-3, 1e-5, 1e-7];
/// The references' tolerances: hydrodrive at 1e-11 for a drive, 1e-10 for a circuit (the water
/// hammer's 1e-11 run takes 9 s and differs from the 1e-10 one by 7e-9 MPa RMS on p2).
const REF_TOL_DRIVE: f64 = 1e-11;
const REF_TOL_CIRCUIT: f64 = 1e-10;

/// A run's time span and sampling grid.
#[derive(Clone, Copy, Debug)]
pub struct RunSpec {
    pub t_end_s: f64,
    pub sample_interval_s: f64,
}

/// A preset at one tolerance, ready to solve.
enum Case {
    Drive(Box<Params>),
    Circuit(Box<Circuit>),
}

impl Case {
    fn run(&self) -> RunSpec {
        match self {
            Self::Drive(p) => RunSpec {
                t_end_s: p.run.t_end_s,
                sample_interval_s: p.run.sample_interval_s,
            },
            Self::Circuit(c) => RunSpec {
                t_end_s: c.preset.run_value("t_end_s"),
                sample_interval_s: c.preset.run_value("sample_interval_s"),
            },
        }
    }

    /// The rel_tol it was built with.
    fn rtol(&self) -> f64 {
        match self {
            Self::Drive(p) => p.run.rel_tol,
            Self::Circuit(c) => c.preset.run_value("rel_tol"),
        }
    }

    /// The name of the pressure the errors measure.
    fn signal(&self) -> String {
        match self {
            Self::Drive(_) => "p1".to_owned(),
            Self::Circuit(c) => c.nodes[model::measured_node(c)].name.clone(),
        }
    }
}

/// `with_size!(states, N => expr)`: `expr` with the const `N` the next size up from `states`
/// that a circuit's integrator is built for (as `CircuitSimulation` sizes it).
macro_rules! with_size {
    ($states:expr, $n:ident => $e:expr) => {
        match $states {
            0..=8 => {
                const $n: usize = 8;
                $e
            }
            9..=16 => {
                const $n: usize = 16;
                $e
            }
            17..=24 => {
                const $n: usize = 24;
                $e
            }
            25..=32 => {
                const $n: usize = 32;
                $e
            }
            33..=40 => {
                const $n: usize = 40;
                $e
            }
            41..=48 => {
                const $n: usize = 48;
                $e
            }
            _ => {
                const $n: usize = 64;
                $e
            }
        }
    };
}

/// `with_drive!(drive, N => expr)`: `expr` with the drive's size (7 with a pilot valve, else 4).
macro_rules! with_drive {
    ($drive:expr, $n:ident => $e:expr) => {
        if $drive.pilot.is_some() {
            const $n: usize = 7;
            $e
        } else {
            const $n: usize = 4;
            $e
        }
    };
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Solver {
    Hydrodrive,
    HydrodriveLoop,
    Diffsol(dsol::Method),
    Cvode,
    CvodeBand,
}

impl Solver {
    fn parse(s: &str) -> Result<Self, String> {
        Ok(match s {
            "hydrodrive" => Self::Hydrodrive,
            "hydrodrive-loop" => Self::HydrodriveLoop,
            "diffsol-bdf" => Self::Diffsol(dsol::Method::Bdf),
            "diffsol-sdirk" | "diffsol-esdirk34" => Self::Diffsol(dsol::Method::Esdirk34),
            "diffsol-tr-bdf2" => Self::Diffsol(dsol::Method::TrBdf2),
            "cvode" => Self::Cvode,
            "cvode-band" => Self::CvodeBand,
            _ => {
                return Err(format!(
                    "--solver {s}: expected hydrodrive, hydrodrive-loop, diffsol-bdf, \
                     diffsol-sdirk, diffsol-tr-bdf2, cvode or cvode-band"
                ));
            }
        })
    }

    /// The row's name (bench/compare.py's table and legend).
    fn name(self) -> &'static str {
        match self {
            Self::Hydrodrive => "hydrodrive",
            Self::HydrodriveLoop => "hydrodrive loop",
            Self::Diffsol(dsol::Method::Bdf) => "diffsol BDF",
            Self::Diffsol(dsol::Method::Esdirk34) => "diffsol SDIRK",
            Self::Diffsol(dsol::Method::TrBdf2) => "diffsol TR-BDF2",
            Self::Cvode => "CVODE compiled",
            Self::CvodeBand => "CVODE band",
        }
    }

    /// The method behind the name.
    fn method(self) -> &'static str {
        match self {
            Self::Hydrodrive => "RODAS (Rosenbrock, order 4(3))",
            Self::HydrodriveLoop => "RODAS, stepped by the peers' loop and recorder",
            Self::Diffsol(dsol::Method::Bdf) => "BDF orders 1-5, Newton, nalgebra LU",
            Self::Diffsol(dsol::Method::Esdirk34) => "ESDIRK34, Newton, nalgebra LU",
            Self::Diffsol(dsol::Method::TrBdf2) => "TR-BDF2, Newton, nalgebra LU",
            Self::Cvode => "SUNDIALS CVODE BDF, Newton, dense LU",
            Self::CvodeBand => "SUNDIALS CVODE BDF, Newton, band LU",
        }
    }

    fn solve(self, case: &Case, rtol: f64, bp: Breakpoints) -> Result<Outcome, String> {
        let run = case.run();
        match case {
            Case::Drive(params) => {
                if self == Self::Hydrodrive {
                    return hd::solve(params);
                }
                let drive = Drive::from_params(params);
                with_drive!(drive, N => self.solve_system::<Drive, N>(&drive, run, rtol, bp))
            }
            Case::Circuit(c) => {
                if self == Self::Hydrodrive {
                    return hd::solve_circuit(c);
                }
                let c: &Circuit = c;
                with_size!(c.states, N => self.solve_system::<Circuit, N>(c, run, rtol, bp))
            }
        }
    }

    fn solve_system<S: System<N>, const N: usize>(
        self,
        sys: &S,
        run: RunSpec,
        rtol: f64,
        bp: Breakpoints,
    ) -> Result<Outcome, String> {
        match self {
            Self::Hydrodrive | Self::HydrodriveLoop => hd::solve_loop(sys, run, rtol),
            Self::Diffsol(m) => dsol::solve(sys, run, rtol, bp, m),
            #[cfg(feature = "cvode")]
            Self::Cvode => cvode::solve(sys, run, rtol, bp, cvode::Linear::Dense),
            #[cfg(feature = "cvode")]
            Self::CvodeBand => cvode::solve(sys, run, rtol, bp, cvode::Linear::Band),
            #[cfg(not(feature = "cvode"))]
            Self::Cvode | Self::CvodeBand => Err(format!(
                "built without CVODE (rtol {rtol:e}, {bp:?}, {} states): \
                 cargo build --release -p hydrodrive-solver-peers --features cvode",
                sys.dimension()
            )),
        }
    }
}

/// The drive's sizes are systems of the peers (a compile-time check of the bounds).
#[allow(dead_code)]
fn _drive_is_a_system<const N: usize>()
where
    Drive: System<N> + OdeSystem<N, Mode = Mode, Forcing = Forcing>,
{
}

struct Args {
    presets: Vec<String>,
    solvers: Vec<Solver>,
    tols: Vec<f64>,
    ref_tol: Option<f64>,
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
        ref_tol: None,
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
            "--ref-tol" => a.ref_tol = Some(num("--ref-tol", it.next())?),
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

/// The solvers run on a preset when none is named: hydrodrive, diffsol's BDF and ESDIRK34,
/// CVODE, and for a circuit CVODE with its band solver.
fn default_solvers(circuit: bool) -> Vec<Solver> {
    let mut v = vec![
        Solver::Hydrodrive,
        Solver::Diffsol(dsol::Method::Bdf),
        Solver::Diffsol(dsol::Method::Esdirk34),
    ];
    if cfg!(feature = "cvode") {
        v.push(Solver::Cvode);
        if circuit {
            v.push(Solver::CvodeBand);
        }
    }
    v
}

/// The preset's own rel_tol (with the `--set` overrides, but none of rel_tol from here).
fn default_rtol(preset: &str, sets: &[String]) -> Result<f64, String> {
    resolve_with(preset, None, sets).map(|c| c.rtol())
}

fn resolve(preset: &str, rtol: f64, sets: &[String]) -> Result<Case, String> {
    resolve_with(preset, Some(rtol), sets)
}

fn resolve_with(preset: &str, rtol: Option<f64>, sets: &[String]) -> Result<Case, String> {
    let source = PresetSource::find(preset).map_err(|e| e.to_string())?;
    if source.is_circuit() {
        let mut overrides =
            hydrodrive_core::params::parse_overrides(sets).map_err(|e| e.to_string())?;
        if let Some(rtol) = rtol {
            overrides.push(("run.rel_tol".to_owned(), format!("{rtol:e}")));
        }
        let p = source
            .resolve_circuit(&overrides)
            .map_err(|e| e.to_string())?;
        let c = Circuit::build(&p, preset).map_err(|e| e.to_string())?;
        return Ok(Case::Circuit(Box::new(c)));
    }
    let mut overrides = sets.to_vec();
    if let Some(rtol) = rtol {
        overrides.push(format!("run.rel_tol={rtol:e}"));
    }
    let overrides =
        hydrodrive_core::params::parse_overrides(&overrides).map_err(|e| e.to_string())?;
    source
        .resolve(&overrides)
        .map(|p| Case::Drive(Box::new(p)))
        .map_err(|e| e.to_string())
}

/// Runs one case: the first run gives the numbers, then repeats (at least `repeats` within
/// 1.5 s, and as many as fill `budget_s`, up to 1000) give the best wall time.
fn timed(solver: Solver, case: &Case, rtol: f64, args: &Args) -> Result<(Outcome, usize), String> {
    let mut best = solver.solve(case, rtol, args.breakpoints)?;
    let mut spent = best.wall_s;
    let mut n = 1;
    while (n < args.repeats && spent < 1.5) || (spent < args.budget_s && n < 1000) {
        let again = solver.solve(case, rtol, args.breakpoints)?;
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
    (preset, case): (&str, &Case),
    rtol: f64,
    run: &Outcome,
    repeats: usize,
    reference: &Outcome,
    trace: bool,
) -> Value {
    let e = run.errors(reference);
    let circuit = matches!(case, Case::Circuit(_));
    let mut v = json!({
        "solver": solver,
        "method": method,
        "preset": preset,
        "rtol": rtol,
        "wall_s": run.wall_s,
        "repeats": repeats,
        "rhs_evals": run.rhs_evals,
        "jac_evals": run.jac_evals,
        "lu": run.lu,
        "newton_iters": run.newton_iters,
        "steps": run.steps,
        "rejected": run.rejected,
        "events": run.events,
        "restarts": run.restarts,
        "signal": case.signal(),
        "peak_mpa": run.peak.1 * 1e-6,
        "t_peak_s": run.peak.0,
        "t_close_s": run.measured.t_close_s,
        "err_peak_mpa": finite(e.peak_mpa),
        "err_t_close_s": finite(e.t_close_s),
        "err_rms_mpa": finite(e.rms_mpa),
        "err_nodes_rel": finite(e.nodes_rel),
        "samples": run.measured.signal_pa.len(),
    });
    if !circuit {
        v["peak_p1_mpa"] = json!(run.peak.1 * 1e-6);
    }
    if trace {
        let key = if circuit { "signal_mpa" } else { "p1_mpa" };
        v[key] = json!(
            run.measured
                .signal_pa
                .iter()
                .map(|p| p * 1e-6)
                .collect::<Vec<_>>()
        );
    }
    v
}

const CSV_COLUMNS: [&str; 23] = [
    "solver",
    "preset",
    "rtol",
    "wall_s",
    "repeats",
    "rhs_evals",
    "jac_evals",
    "lu",
    "newton_iters",
    "steps",
    "rejected",
    "events",
    "restarts",
    "signal",
    "peak_mpa",
    "t_peak_s",
    "t_close_s",
    "err_peak_mpa",
    "err_t_close_s",
    "err_rms_mpa",
    "err_nodes_rel",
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
        let circuit = PresetSource::find(preset).is_ok_and(|s| s.is_circuit());
        let ref_tol = args.ref_tol.unwrap_or(if circuit {
            REF_TOL_CIRCUIT
        } else {
            REF_TOL_DRIVE
        });
        let reference = resolve(preset, ref_tol, &args.sets).and_then(|case| {
            let t0 = std::time::Instant::now();
            let r = Solver::Hydrodrive.solve(&case, ref_tol, args.breakpoints)?;
            eprintln!(
                "{preset}: reference (hydrodrive rtol {ref_tol:e}) {:.2} s",
                t0.elapsed().as_secs_f64()
            );
            Ok((case, r))
        });
        let (ref_case, reference) = match reference {
            Ok(r) => r,
            Err(e) => {
                eprintln!("{preset}: reference: {e}");
                std::process::exit(1);
            }
        };
        if !args.csv {
            let mut v = row(
                ("reference", "hydrodrive"),
                (preset, &ref_case),
                ref_tol,
                &reference,
                1,
                &reference,
                args.trace,
            );
            v["wall_s"] = Value::Null;
            v["default_rtol"] = json!(default_rtol(preset, &args.sets).ok());
            emit(&v, false);
        }
        let solvers = if args.solvers.is_empty() {
            default_solvers(circuit)
        } else {
            args.solvers.clone()
        };
        for &solver in &solvers {
            for &rtol in &args.tols {
                let result = resolve(preset, rtol, &args.sets).and_then(|case| {
                    timed(solver, &case, rtol, &args).map(|(run, n)| (case, run, n))
                });
                let v = match result {
                    Ok((case, run, n)) => row(
                        (solver.name(), solver.method()),
                        (preset, &case),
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
            .and_then(|c| Solver::Hydrodrive.solve(&c, 1e-11, Breakpoints::Stop))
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
            let case = resolve("paper-160-ideal", 1e-8, &[]).expect("preset");
            let run = solver
                .solve(&case, 1e-8, Breakpoints::Stop)
                .expect("solves");
            let e = run.errors(&reference);
            assert!(e.peak_mpa < 1e-4, "{}: {e:?}", solver.name());
            assert!(e.t_close_s < 1e-6, "{}: {e:?}", solver.name());
            assert!(e.rms_mpa < 1e-4, "{}: {e:?}", solver.name());
            assert_eq!(run.events, reference.events, "{}", solver.name());
        }
    }

    /// On the water hammer too, every peer at a tight tolerance agrees with hydrodrive (the
    /// pressure at the distributor, every node), and CVODE switches modes as often; diffsol's
    /// runs count more switches (at the motor's releases, its held shaft's speed a little below
    /// 0 sends it back to rest and out again at the same instant, bench/README.md), never fewer.
    #[test]
    fn peers_agree_with_the_reference_on_the_water_hammer() {
        let preset = "circuit-water-hammer";
        let reference = resolve(preset, 1e-9, &[])
            .and_then(|c| Solver::Hydrodrive.solve(&c, 1e-9, Breakpoints::Stop))
            .expect("reference");
        let own = resolve(preset, 1e-8, &[])
            .and_then(|c| Solver::HydrodriveLoop.solve(&c, 1e-8, Breakpoints::Stop))
            .expect("hydrodrive loop");
        let mut solvers = vec![
            Solver::Diffsol(dsol::Method::Bdf),
            Solver::Diffsol(dsol::Method::Esdirk34),
        ];
        if cfg!(feature = "cvode") {
            solvers.extend([Solver::Cvode, Solver::CvodeBand]);
        }
        for solver in solvers.into_iter().chain([Solver::HydrodriveLoop]) {
            let case = resolve(preset, 1e-8, &[]).expect("preset");
            let run = if solver == Solver::HydrodriveLoop {
                own.clone()
            } else {
                solver
                    .solve(&case, 1e-8, Breakpoints::Stop)
                    .expect("solves")
            };
            let e = run.errors(&reference);
            // p2 peaks at 36.5 MPa; the surge is about 7 MPa
            assert!(e.peak_mpa < 1e-3, "{}: {e:?}", solver.name());
            assert!(e.rms_mpa < 1e-3, "{}: {e:?}", solver.name());
            assert!(e.nodes_rel < 1e-4, "{}: {e:?}", solver.name());
            match solver {
                Solver::Diffsol(_) => assert!(run.events >= reference.events),
                _ => assert_eq!(run.events, reference.events, "{}", solver.name()),
            }
        }
        // the peers' loop and recorder give hydrodrive's own run the same numbers
        let sim = resolve(preset, 1e-8, &[])
            .and_then(|c| Solver::Hydrodrive.solve(&c, 1e-8, Breakpoints::Stop))
            .expect("hydrodrive");
        assert_eq!(sim.measured.signal_pa, own.measured.signal_pa);
        assert_eq!(sim.steps, own.steps);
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
