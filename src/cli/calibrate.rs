//! `hydrodrive sensitivity` and `hydrodrive fit`: which parameter matters, and which values
//! make the model match a recording.

use super::Failure;
use hydrodrive_core::fit::{self, FitOptions, FitResult, Measured};
use hydrodrive_core::params::{DEFAULT_PRESET, PresetSource, parse_overrides, row};
use hydrodrive_core::sensitivity::{self, Entry};
use hydrodrive_core::signals::Signal;
use hydrodrive_core::summary::fixed;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;

#[derive(clap::Args, Debug)]
pub struct SensitivityArgs {
    /// A shipped preset's name or a path to a preset TOML file.
    #[arg(long, default_value = DEFAULT_PRESET)]
    pub preset: String,
    /// Override one key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Print the table as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Parameters shown per figure, largest |S| first (0: all).
    #[arg(long, default_value_t = 10)]
    pub top: usize,
    /// The figures to rank, by name (repeatable or comma-separated): the drive's peak_p1_mpa,
    /// t_close_s, …; a circuit's peak_<node>_mpa, peak_<node>_time_s, end_<column>,
    /// energy_<element>_kj (default: each node's peak pressure). Default for the drive: all.
    #[arg(long = "figure", value_name = "NAME", value_delimiter = ',')]
    pub figures: Vec<String>,
}

#[derive(clap::Args, Debug)]
pub struct FitArgs {
    /// The recording: a CSV with `t_s` and any of the output columns (`p1_mpa`, `n2_rpm`, …; a
    /// circuit's own, `p_<node>_mpa`, `x_<id>_mm`, …), in their units, as `run --csv` writes
    /// them.
    #[arg(long, value_name = "PATH")]
    pub data: PathBuf,
    /// The keys to fit, comma-separated (e.g. fluid.air_content_pct,valve.damping_n_s_per_m; a
    /// circuit's <id>.<field>, node.<name>.<field> or fluid.<field>).
    #[arg(long, value_name = "KEYS", value_delimiter = ',', required = true)]
    pub free: Vec<String>,
    /// The preset the fit starts from (name or path).
    #[arg(long, default_value = DEFAULT_PRESET)]
    pub preset: String,
    /// Override one key before fitting (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// A column's noise level in its unit (repeatable; the others are estimated from the data).
    #[arg(long, value_name = "COLUMN=SIGMA")]
    pub sigma: Vec<String>,
    /// Write the fitted preset as TOML.
    #[arg(long, value_name = "PATH")]
    pub out: Option<PathBuf>,
    /// The most model runs the fit may take (default 400); it stops there, unconverged.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub max_runs: Option<u32>,
    /// Print the result as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// A value with the unit of `key`, as a table shows it.
fn with_unit(key: &str, x: f64) -> String {
    let unit = row(key).map_or(String::new(), |r| r.unit.suffix());
    format!("{}{unit}", significant(x))
}

/// Four significant digits, without a sign on zero.
pub(super) fn significant(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return fixed(x, 0);
    }
    let digits = (3 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
    if x.abs() >= 1e6 || x.abs() < 1e-4 {
        format!("{x:.3e}")
    } else {
        fixed(x, digits)
    }
}

pub(super) fn sensitivity(args: &SensitivityArgs) -> Result<ExitCode, Failure> {
    let source = PresetSource::find(&args.preset)?;
    if source.is_circuit() {
        return circuit_sensitivity(args, &source);
    }
    let params = source.resolve(&parse_overrides(&args.sets)?)?;
    // Checked before the runs, so that a misspelt figure costs nothing.
    for name in &args.figures {
        if !sensitivity::Figure::ALL
            .iter()
            .any(|f| f.key() == name.trim())
        {
            let keys: Vec<&str> = sensitivity::Figure::ALL.iter().map(|f| f.key()).collect();
            return Err(Failure::Input(format!(
                "--figure '{}': the drive's figures are {}",
                name.trim(),
                keys.join(", ")
            )));
        }
    }
    let started = std::time::Instant::now();
    let mut table = sensitivity::compute(&params, &|_, _| {}, &AtomicBool::new(false))
        .map_err(|e| Failure::Run(e.to_string()))?;
    let wall = started.elapsed().as_secs_f64();
    if !args.figures.is_empty() {
        table
            .figures
            .retain(|f| args.figures.iter().any(|n| n.trim() == f.figure.key()));
    }
    let shown = Shown {
        figure: &|f: &sensitivity::Figure| (f.key().to_owned(), f.label().to_owned(), f.unit()),
        unit_of: &|key| row(key).map_or("", |r| r.unit.symbol),
        at: &|key| with_unit(key, row(key).map_or(0.0, |r| r.value(&params))),
    };
    print_table(&table, &shown, args, wall)
}

/// `sensitivity` of a circuit of elements: its figures (`--figure`, default each node's peak
/// pressure) to every numeric key of its elements, nodes and fluid.
fn circuit_sensitivity(args: &SensitivityArgs, source: &PresetSource) -> Result<ExitCode, Failure> {
    use hydrodrive_core::circuit::Circuit;
    use hydrodrive_core::circuit::figures::CircuitFigure;
    let preset = source.resolve_circuit(&parse_overrides(&args.sets)?)?;
    let circuit = Circuit::build(&preset, &source.label)?;
    let figures = if args.figures.is_empty() {
        CircuitFigure::defaults(&circuit)
    } else {
        CircuitFigure::pick(&circuit, &args.figures).map_err(Failure::Input)?
    };
    let keys = sensitivity::circuit_parameters(&preset);
    let started = std::time::Instant::now();
    let table = sensitivity::compute_circuit(
        &preset,
        &source.label,
        &keys,
        figures,
        &|_, _| {},
        &AtomicBool::new(false),
    )
    .map_err(|e| Failure::Run(e.to_string()))?;
    let wall = started.elapsed().as_secs_f64();
    let fields = preset.numeric_fields();
    let field = |key: &str| fields.iter().find(|(f, _)| f.key == key);
    let shown = Shown {
        figure: &|f: &CircuitFigure| (f.key().to_owned(), f.label(), f.unit()),
        unit_of: &|key| field(key).map_or("", |(f, _)| f.unit.symbol),
        at: &|key| {
            field(key).map_or_else(String::new, |(f, x)| {
                format!("{}{}", significant(*x), f.unit.suffix())
            })
        },
    };
    print_table(&table, &shown, args, wall)
}

/// How a table's figures and parameters are named: the drive's or a circuit's.
struct Shown<'a, F> {
    /// The figure's key (as `--json` writes it), its label with unit, its unit.
    figure: &'a dyn Fn(&F) -> (String, String, &'static str),
    /// A parameter's unit symbol.
    unit_of: &'a dyn Fn(&str) -> &'a str,
    /// A parameter's value with its unit.
    at: &'a dyn Fn(&str) -> String,
}

/// Prints a sensitivity table, as text or as one JSON object, the drive's and a circuit's
/// alike.
fn print_table<F, K: AsRef<str>>(
    table: &sensitivity::Sensitivity<F, K>,
    shown: &Shown<'_, F>,
    args: &SensitivityArgs,
    wall: f64,
) -> Result<ExitCode, Failure> {
    if args.json {
        let mut figures = serde_json::Map::new();
        let mut values = serde_json::Map::new();
        let mut per_unit = serde_json::Map::new();
        for f in &table.figures {
            let (key, _, _) = (shown.figure)(&f.figure);
            let entries: serde_json::Map<String, serde_json::Value> = f
                .entries
                .iter()
                .map(|e| (e.key.as_ref().to_owned(), serde_json::json!(e.value)))
                .collect();
            figures.insert(key.clone(), entries.into());
            values.insert(key.clone(), serde_json::json!(f.value));
            let keys: Vec<&str> = f
                .entries
                .iter()
                .filter(|e| e.per_unit)
                .map(|e| e.key.as_ref())
                .collect();
            per_unit.insert(key, serde_json::json!(keys));
        }
        let doc = serde_json::json!({
            "preset": table.preset,
            "sensitivity": figures,
            "figures": values,
            "per_unit": per_unit,
            "rel_tol": table.rel_tol,
            "relative_step": table.relative_step,
            "solves": table.solves,
        });
        outln!("{doc}");
        return Ok(ExitCode::SUCCESS);
    }
    outln!(
        "sensitivity of {}: S = (θ/F)·∂F/∂θ by central differences at ±{} % of each parameter, on runs at rel_tol {:e} ({} runs, {:.2} s)",
        table.preset,
        table.relative_step * 100.0,
        table.rel_tol,
        table.solves,
        wall
    );
    outln!(
        "(a parameter at 0 shows ∂F/∂θ per unit instead, marked *; one-sided differences are marked ¹)"
    );
    for f in &table.figures {
        outln!();
        let (_, label, unit) = (shown.figure)(&f.figure);
        let Some(value) = f.value else {
            outln!("{label}: undefined for this run (nothing to rank)");
            continue;
        };
        outln!(
            "{label} = {} {unit}{}",
            significant(value),
            if f.quantised {
                " (moves in steps of the sample interval: S resolves changes of one sample)"
            } else {
                ""
            }
        );
        let listed: Vec<&Entry<K>> = f
            .entries
            .iter()
            .filter(|e| e.value.is_some_and(|v| v != 0.0))
            .collect();
        let limit = if args.top == 0 {
            listed.len()
        } else {
            args.top.min(listed.len())
        };
        for e in &listed[..limit] {
            let v = e.value.unwrap_or(f64::NAN);
            let key = e.key.as_ref();
            let mark = format!(
                "{}{}",
                if e.per_unit { "*" } else { "" },
                if e.one_sided { "¹" } else { "" }
            );
            let per = if e.per_unit {
                let symbol = (shown.unit_of)(key);
                format!(
                    "  ({unit} per {})",
                    if symbol.is_empty() { "unit" } else { symbol }
                )
            } else {
                String::new()
            };
            outln!(
                "  {:>10}{mark:<3} {:<36} at {}{per}",
                significant(v),
                key,
                (shown.at)(key)
            );
        }
        let zero = f.entries.iter().filter(|e| e.value == Some(0.0)).count();
        let none = f.entries.iter().filter(|e| e.value.is_none()).count();
        let rest = listed.len() - limit;
        let mut notes = Vec::new();
        if rest > 0 {
            notes.push(format!("{rest} smaller not shown (--top 0 shows all)"));
        }
        if zero > 0 {
            notes.push(format!("{zero} with no effect"));
        }
        if none > 0 {
            notes.push(format!("{none} whose perturbed runs lack the figure"));
        }
        if !notes.is_empty() {
            outln!("  ({})", notes.join("; "));
        }
    }
    Ok(ExitCode::SUCCESS)
}

pub(super) fn fit(args: &FitArgs) -> Result<ExitCode, Failure> {
    let source = PresetSource::find(&args.preset)?;
    if source.is_circuit() {
        return circuit_fit(args, &source);
    }
    let base = source.resolve(&parse_overrides(&args.sets)?)?;
    let (source_name, text) = read_recording(args)?;
    let data = Measured::parse(&text, &source_name).map_err(|e| Failure::Input(e.to_string()))?;
    let opts = fit_options(args)?;
    let started = std::time::Instant::now();
    let result =
        fit::fit(&base, &data, &opts, &|_| {}, &AtomicBool::new(false)).map_err(fit_failure)?;
    let wall = started.elapsed().as_secs_f64();
    let mut fitted = result.params.clone();
    fitted.run.rel_tol = base.run.rel_tol;
    fitted.description = format!("{} — fitted to {source_name}", base.description);
    let shown = FitShown {
        preset: &base.name,
        source_name: &source_name,
        samples: data.t_s.len(),
        column_unit: &|c| Signal::by_column(c).map_or("", Signal::unit),
    };
    report_fit(&result, &shown, args, wall, &fitted.to_toml())
}

/// `fit` of a circuit of elements: its elements', nodes' and fluid's keys to a recording of
/// its own columns.
fn circuit_fit(args: &FitArgs, source: &PresetSource) -> Result<ExitCode, Failure> {
    use hydrodrive_core::circuit::Circuit;
    let base = source.resolve_circuit(&parse_overrides(&args.sets)?)?;
    let circuit = Circuit::build(&base, &source.label)?;
    let (source_name, text) = read_recording(args)?;
    let data = Measured::parse_circuit(&text, &source_name, &circuit)
        .map_err(|e| Failure::Input(e.to_string()))?;
    let opts = fit_options(args)?;
    let started = std::time::Instant::now();
    let result = fit::fit_circuit(
        &base,
        &source.label,
        &data,
        &opts,
        &|_| {},
        &AtomicBool::new(false),
    )
    .map_err(fit_failure)?;
    let wall = started.elapsed().as_secs_f64();
    let mut fitted = result.params.clone();
    fitted
        .set_number("run.rel_tol", base.run_value("rel_tol"), &source.label)
        .map_err(|e| Failure::Run(e.to_string()))?;
    fitted.description = format!("{} — fitted to {source_name}", base.description);
    let units: Vec<(String, &'static str)> = data
        .columns
        .iter()
        .map(|(c, _)| (c.name.clone(), c.quantity.unit()))
        .collect();
    let shown = FitShown {
        preset: &base.name,
        source_name: &source_name,
        samples: data.t_s.len(),
        column_unit: &|c| {
            units
                .iter()
                .find(|(name, _)| name == c)
                .map_or("", |(_, u)| u)
        },
    };
    report_fit(&result, &shown, args, wall, &fitted.to_toml())
}

/// The recording's name (its path) and text; a file that cannot be read is refused.
fn read_recording(args: &FitArgs) -> Result<(String, String), Failure> {
    let source_name = args.data.display().to_string();
    let text = std::fs::read_to_string(&args.data)
        .map_err(|e| Failure::Input(format!("{source_name}: cannot read the file: {e}")))?;
    Ok((source_name, text))
}

/// The fit's keys, noise levels and run limit from the arguments; `--out` checked writable
/// before anything runs.
fn fit_options(args: &FitArgs) -> Result<FitOptions, Failure> {
    let mut sigma = Vec::new();
    for s in &args.sigma {
        let bad = |why: &str| Failure::Input(format!("--sigma '{s}': {why}"));
        let (c, v) = s
            .split_once('=')
            .ok_or_else(|| bad("expected COLUMN=SIGMA, e.g. p1_mpa=0.2"))?;
        let v: f64 = v
            .trim()
            .parse()
            .map_err(|_| bad("the noise level must be a number"))?;
        sigma.push((c.trim().to_owned(), v));
    }
    if let Some(path) = &args.out {
        crate::record::check_writable(path).map_err(|e| Failure::Input(e.to_string()))?;
    }
    Ok(FitOptions {
        free: args.free.iter().map(|k| k.trim().to_owned()).collect(),
        sigma,
        max_solves: args.max_runs.map(|n| n as usize),
    })
}

/// A fit's error as the exit status it earns: a run that fails 1, what was asked 2.
fn fit_failure(e: fit::FitError) -> Failure {
    match e {
        fit::FitError::Start(_) | fit::FitError::Cancelled { .. } => Failure::Run(e.to_string()),
        _ => Failure::Input(e.to_string()),
    }
}

/// What a fit's report names: the preset, the recording, and each column's unit.
struct FitShown<'a> {
    preset: &'a str,
    source_name: &'a str,
    samples: usize,
    column_unit: &'a dyn Fn(&str) -> &'a str,
}

/// A value with its unit symbol, as the fit's table shows it.
fn with_symbol(x: f64, unit: &str) -> String {
    if unit.is_empty() {
        significant(x)
    } else {
        format!("{} {unit}", significant(x))
    }
}

/// Prints a fit's result, as text or as one JSON object, the drive's and a circuit's alike;
/// writes the fitted preset's `toml` to `--out`; exit 0 when it converged, else 1.
fn report_fit<P, K: AsRef<str> + serde::Serialize>(
    result: &FitResult<P, K>,
    shown: &FitShown<'_>,
    args: &FitArgs,
    wall: f64,
    toml: &str,
) -> Result<ExitCode, Failure> {
    if args.json {
        let values: serde_json::Map<String, serde_json::Value> = result
            .fitted
            .iter()
            .map(|f| (f.key.as_ref().to_owned(), serde_json::json!({"value": f.value, "ci95": f.ci95, "unit": f.unit, "start": f.start})))
            .collect();
        let rms: serde_json::Map<String, serde_json::Value> = result
            .rms
            .iter()
            .map(|(c, v)| (c.as_ref().to_owned(), serde_json::json!(v)))
            .collect();
        let doc = serde_json::json!({
            "fitted": values,
            "rms": rms,
            "solves": result.solves,
            "converged": result.converged,
            "termination": result.termination,
            "correlation": result.correlation,
            "sigma": result.weights,
        });
        outln!("{doc}");
    } else {
        let columns: Vec<&str> = result.weights.iter().map(|w| w.column.as_ref()).collect();
        outln!(
            "fit of {} to {} ({} samples of {}): {} after {} runs ({:.2} s)",
            shown.preset,
            shown.source_name,
            shown.samples,
            columns.join(", "),
            if result.converged {
                "converged"
            } else {
                "did NOT converge"
            },
            result.solves,
            wall
        );
        for f in &result.fitted {
            outln!(
                "  {:<34} {:>14}   95 % [{}, {}]   (start {})",
                f.key.as_ref(),
                with_symbol(f.value, f.unit),
                significant(f.ci95[0]),
                significant(f.ci95[1]),
                with_symbol(f.start, f.unit)
            );
        }
        if result.fitted.len() > 1 && !result.correlation.is_empty() {
            outln!("correlation of the free parameters:");
            for (i, r) in result.correlation.iter().enumerate() {
                let cells: Vec<String> = r.iter().map(|c| format!("{c:>6.2}")).collect();
                outln!(
                    "  {:<34} {}",
                    result.fitted[i].key.as_ref(),
                    cells.join(" ")
                );
            }
            for (a, b, r) in &result.confounded {
                outln!(
                    "  ! {} and {} cannot be told apart by this recording (r = {r:.3}): fix one, or record more",
                    result.fitted[*a].key.as_ref(),
                    result.fitted[*b].key.as_ref()
                );
            }
        }
        let rms: Vec<String> = result
            .rms
            .iter()
            .zip(&result.weights)
            .map(|((c, v), w)| {
                let unit = (shown.column_unit)(c.as_ref());
                format!(
                    "{} {} {unit} (σ {} {unit}, {})",
                    c.as_ref(),
                    significant(*v),
                    significant(w.sigma),
                    if w.estimated { "estimated" } else { "given" }
                )
            })
            .collect();
        outln!("residual RMS: {}", rms.join("; "));
        if !result.converged {
            outln!(
                "the optimiser stopped ({}); the values above are its best point",
                result.termination
            );
        }
    }
    if let Some(path) = &args.out {
        crate::record::write_atomically(path, |w| w.write_all(toml.as_bytes()))
            .map_err(|e| Failure::Run(e.to_string()))?;
        eprintln!("wrote the fitted preset to {}", path.display());
    }
    Ok(if result.converged {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
