//! `cargo xtask fmu [--out PATH]`: builds the FMU's shared library (profile `fmu-release`:
//! release, stripped) and packs it with its `modelDescription.xml` into
//! `<target dir>/fmu/hydrodrive.fmu`, or `PATH`.
//!
//! The archive holds `modelDescription.xml` and `binaries/<platform>/hydrodrive.<so|dylib|dll>`
//! for the platform it was built on: other platforms need a build there.
//!
//! `cargo xtask web [--out DIR]`: the explorer as a static web page in `<target dir>/web/`, or
//! `DIR` (see [`web`]).

mod web;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

const USAGE: &str = "usage: cargo xtask fmu [--out PATH] | cargo xtask web [--out DIR]";

/// The FMI platform folder and the shared library's file names (cargo's, the FMU's).
fn platform() -> Result<(&'static str, String, String), String> {
    let id = hydrodrive_fmu::MODEL_IDENTIFIER;
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86_64") => Ok(("linux64", "libhydrodrive_fmu.so".into(), format!("{id}.so"))),
        ("macos", _) => Ok((
            "darwin64",
            "libhydrodrive_fmu.dylib".into(),
            format!("{id}.dylib"),
        )),
        ("windows", "x86_64") => Ok(("win64", "hydrodrive_fmu.dll".into(), format!("{id}.dll"))),
        (os, arch) => Err(format!("FMI 2.0 has no platform folder for {os} on {arch}")),
    }
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_owned)
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target"))
}

fn fmu(out: Option<PathBuf>) -> Result<PathBuf, String> {
    let (folder, built_name, packed_name) = platform()?;
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(cargo)
        .current_dir(workspace_root())
        .args([
            "build",
            "--locked",
            "--profile",
            "fmu-release",
            "-p",
            "hydrodrive-fmu",
        ])
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if !status.success() {
        return Err("building the FMU's library failed (see above)".into());
    }
    let library = target_dir().join("fmu-release").join(&built_name);
    let bytes =
        std::fs::read(&library).map_err(|e| format!("cannot read {}: {e}", library.display()))?;
    let out = out.unwrap_or_else(|| target_dir().join("fmu").join("hydrodrive.fmu"));
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let partial = out.with_extension("fmu.partial");
    let write = || -> Result<(), Box<dyn std::error::Error>> {
        let file = std::fs::File::create(&partial)?;
        let mut zip = zip::ZipWriter::new(file);
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        zip.start_file("modelDescription.xml", options)?;
        zip.write_all(hydrodrive_fmu::model_description_xml().as_bytes())?;
        zip.start_file(format!("binaries/{folder}/{packed_name}"), options)?;
        zip.write_all(&bytes)?;
        zip.finish()?.sync_all()?;
        Ok(())
    };
    write().map_err(|e| format!("cannot write {}: {e}", partial.display()))?;
    std::fs::rename(&partial, &out).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    println!(
        "wrote {} ({:.1} MB library, {:.1} MB archive)",
        out.display(),
        bytes.len() as f64 / 1e6,
        std::fs::metadata(&out).map_or(0.0, |m| m.len() as f64 / 1e6)
    );
    Ok(out)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>()
        .as_slice()
    {
        ["fmu"] => fmu(None).map(drop),
        ["fmu", "--out", path] => fmu(Some(PathBuf::from(path))).map(drop),
        ["web"] => web::web(None).map(drop),
        ["web", "--out", dir] => web::web(Some(PathBuf::from(dir))).map(drop),
        _ => Err(USAGE.to_owned()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::from(2)
        }
    }
}
