//! The command line (clap): `run`, `presets`, `reproduce`, and the explorer (`gui`, or no
//! command at all). Exit status 0 on success, 1 when a run fails or a reproduction row fails,
//! 2 for bad input (a preset, an override, a path), with one message on stderr.

use crate::params::{DEFAULT_PRESET, PresetSource, SHIPPED_PRESETS};
use crate::record::{self, csv};
use crate::reproduce::{Cases, table_text};
use crate::sim::{SimError, Simulation};
use crate::summary::Summary;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "hydrodrive",
    version,
    about = "Start-up transients of a pump / planetary motor / safety-valve hydraulic drive"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run one preset headless and print its key figures.
    Run(RunArgs),
    /// List the shipped presets, or print one fully resolved.
    Presets {
        #[command(subcommand)]
        action: Option<PresetsAction>,
    },
    /// Run the paper's cases, print the reproduction table (exit 1 if a row fails), write figures.
    Reproduce {
        /// Folder for the figures (PNG); none are written without it.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print the table as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Open the explorer.
    Gui {
        #[arg(long, default_value = DEFAULT_PRESET)]
        preset: String,
    },
}

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// A shipped preset's name or a path to a preset TOML file.
    #[arg(long, default_value = DEFAULT_PRESET)]
    pub preset: String,
    /// Override one key, e.g. --set fluid.air_content_pct=5 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Simulated duration [s]; the same as --set run.t_end_s=S.
    #[arg(long, value_name = "S")]
    pub t_end: Option<f64>,
    /// Write the trace as CSV.
    #[arg(long, value_name = "PATH")]
    pub csv: Option<PathBuf>,
    /// Print the summary as one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Subcommand, Debug)]
pub enum PresetsAction {
    /// Print a preset with every key, as TOML that --preset PATH reads back unchanged.
    Show {
        name: String,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
}

/// A failure and the exit status it earns.
enum Failure {
    Input(String),
    Run(String),
}

impl From<crate::params::ParamsError> for Failure {
    fn from(e: crate::params::ParamsError) -> Self {
        Self::Input(e.to_string())
    }
}

/// Parses the arguments and runs; the binary's whole `main`.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(code) => code,
        Err(Failure::Input(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
        Err(Failure::Run(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(1)
        }
    }
}

fn dispatch(cli: Cli) -> Result<ExitCode, Failure> {
    match cli.command {
        None => explorer(DEFAULT_PRESET),
        Some(Command::Gui { preset }) => explorer(&preset),
        Some(Command::Run(args)) => run(args),
        Some(Command::Presets { action: None }) => {
            for (name, _) in SHIPPED_PRESETS {
                let desc = crate::params::Params::shipped(name)
                    .and_then(Result::ok)
                    .map(|p| p.description)
                    .unwrap_or_default();
                println!("{name:<22} {desc}");
            }
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Presets {
            action: Some(PresetsAction::Show { name, sets }),
        }) => {
            let params = PresetSource::find(&name)?.resolve(&sets)?;
            print!("{}", params.to_toml());
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Reproduce { out, json }) => reproduce(out, json),
    }
}

fn explorer(preset: &str) -> Result<ExitCode, Failure> {
    PresetSource::find(preset)?.resolve(&[])?;
    eprintln!(
        "hydrodrive: the interactive explorer is not built yet; run a preset headless with\n  hydrodrive run --preset {preset}"
    );
    Ok(ExitCode::SUCCESS)
}

fn run(args: RunArgs) -> Result<ExitCode, Failure> {
    let mut sets = args.sets.clone();
    if let Some(t) = args.t_end {
        sets.push(format!("run.t_end_s={t}"));
    }
    let params = PresetSource::find(&args.preset)?.resolve(&sets)?;
    if let Some(path) = &args.csv {
        record::check_writable(path).map_err(|e| Failure::Input(e.to_string()))?;
    }
    for w in params.warnings() {
        eprintln!("warning: {w}");
    }
    let started = std::time::Instant::now();
    let mut sim = Simulation::new(params).map_err(|e| Failure::Input(e.to_string()))?;
    let failure = sim.run_to_end().err();
    let wall = started.elapsed().as_secs_f64();
    let mut summary = Summary::of(&sim);
    summary.wall_time_s = wall;
    if let Some(path) = &args.csv {
        let stages = sim.stages();
        record::write_atomically(path, |w| csv::write_trace(w, sim.trace(), &stages))
            .map_err(|e| Failure::Run(e.to_string()))?;
    }
    if args.json {
        let mut value = serde_json::to_value(&summary).map_err(|e| Failure::Run(e.to_string()))?;
        if let (Some(e), Some(obj)) = (&failure, value.as_object_mut()) {
            obj.insert("error".into(), serde_json::Value::String(e.to_string()));
        }
        println!("{value}");
    } else {
        print!("{}", summary.to_text());
    }
    match failure {
        None => Ok(ExitCode::SUCCESS),
        Some(e @ SimError::Solver(_)) => Err(Failure::Run(e.to_string())),
        Some(e) => Err(Failure::Input(e.to_string())),
    }
}

fn reproduce(out: Option<PathBuf>, json: bool) -> Result<ExitCode, Failure> {
    let cases = Cases::run().map_err(|e| Failure::Run(e.to_string()))?;
    let rows = cases.table();
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&rows).map_err(|e| Failure::Run(e.to_string()))?
        );
    } else {
        print!("{}", table_text(&rows));
    }
    if let Some(dir) = out {
        let files = cases.write_figures(&dir).map_err(Failure::Run)?;
        eprintln!("wrote {} figures to {}", files.len(), dir.display());
    }
    let failed = rows.iter().filter(|r| !r.pass).count();
    if failed > 0 {
        eprintln!("{failed} of {} rows fail", rows.len());
        return Ok(ExitCode::from(1));
    }
    eprintln!("all {} rows pass", rows.len());
    Ok(ExitCode::SUCCESS)
}
