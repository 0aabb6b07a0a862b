//! `cargo xtask web [--out DIR]`: the explorer as a static web page.
//!
//! 1. The `hydrodrive` library built for `wasm32-unknown-unknown` as a `cdylib` (profile
//!    `web-release`). Where rustup has the target's standard library
//!    (`rustup target add wasm32-unknown-unknown`), with the toolchain that runs this. Where it
//!    has not (a machine that cannot reach rustup's servers), with a compiler that carries its
//!    library sources, the standard library built from them (`-Zbuild-std=std,panic_abort`,
//!    allowed on a stable compiler by `RUSTC_BOOTSTRAP=1` in that build only): by default
//!    Debian's `rustc-web`, `cargo-web` and `rust-web-src` (`/usr/bin/rustc`, `/usr/bin/cargo`;
//!    others through `HYDRODRIVE_WEB_RUSTC` and `HYDRODRIVE_WEB_CARGO`), linked by the
//!    toolchain's `rust-lld` or, where that does not run, `wasm-ld-19` or `wasm-ld` (`lld-19`).
//! 2. `wasm-bindgen` (`wasm-bindgen-cli` of the `wasm-bindgen` crate's exact version in
//!    `Cargo.lock`) writes the module and its JS glue; beside them go `assets/web/index.html` and the
//!    icon as `favicon.png`. The folder is written beside the old one and swapped in whole.
//!
//! No `wasm-opt`: Debian's (binaryen 108) breaks the module.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The target the page is built for.
const TARGET: &str = "wasm32-unknown-unknown";
/// The cargo profile of the page (`Cargo.toml`).
const PROFILE: &str = "web-release";
/// What the packages of the build-std route are, for messages.
const DEBIAN_PACKAGES: &str = "apt-get install rustc-web cargo-web rust-web-src lld-19";

/// Builds the page into `out` (default `<target dir>/web`) and returns that folder.
pub fn web(out: Option<PathBuf>) -> Result<PathBuf, String> {
    let root = super::workspace_root();
    let target_dir = super::target_dir();
    let out = out.unwrap_or_else(|| target_dir.join("web"));
    let bindgen_version = locked_version(&root.join("Cargo.lock"), "wasm-bindgen")?;
    let bindgen = wasm_bindgen(&bindgen_version)?;

    let started = std::time::Instant::now();
    let mut build = build_command()?;
    let status = build
        .current_dir(&root)
        .args([
            "rustc",
            "--locked",
            "--target",
            TARGET,
            "--profile",
            PROFILE,
        ])
        .args(["-p", "hydrodrive", "--lib", "--crate-type", "cdylib"])
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if !status.success() {
        return Err("building the explorer for wasm32 failed (see above)".into());
    }
    let built = started.elapsed().as_secs_f64();
    let module = target_dir
        .join(TARGET)
        .join(PROFILE)
        .join("hydrodrive.wasm");

    let partial = PathBuf::from(format!("{}.partial", out.display()));
    if partial.exists() {
        std::fs::remove_dir_all(&partial)
            .map_err(|e| format!("cannot remove {}: {e}", partial.display()))?;
    }
    let status = Command::new(&bindgen)
        .args([
            "--target",
            "web",
            "--out-name",
            "hydrodrive",
            "--no-typescript",
        ])
        // Function names (a fifth of the module) only name the frames of a panic's stack.
        .arg("--remove-name-section")
        .arg("--out-dir")
        .arg(&partial)
        .arg(&module)
        .status()
        .map_err(|e| format!("cannot run {}: {e}", bindgen.display()))?;
    if !status.success() {
        return Err(format!(
            "wasm-bindgen failed on {} (see above)",
            module.display()
        ));
    }
    copy(
        &root.join("assets/web/index.html"),
        &partial.join("index.html"),
    )?;
    copy(&root.join("assets/icon.png"), &partial.join("favicon.png"))?;
    if out.exists() {
        std::fs::remove_dir_all(&out)
            .map_err(|e| format!("cannot remove {}: {e}", out.display()))?;
    }
    std::fs::rename(&partial, &out).map_err(|e| format!("cannot write {}: {e}", out.display()))?;

    let wasm = out.join("hydrodrive_bg.wasm");
    let bytes = std::fs::read(&wasm).map_err(|e| format!("cannot read {}: {e}", wasm.display()))?;
    println!(
        "wrote {} in {built:.0} s: hydrodrive_bg.wasm {:.1} MB ({:.1} MB gzipped), hydrodrive.js, index.html, favicon.png",
        out.display(),
        bytes.len() as f64 / 1e6,
        gzipped_len(&bytes)? as f64 / 1e6,
    );
    println!("serve it with: python3 -m http.server -d {}", out.display());
    Ok(out)
}

/// The cargo command that builds for wasm32, with the toolchain that has its standard library
/// or, failing that, one that can build it from source.
fn build_command() -> Result<Command, String> {
    if rustup_has_target() {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        return Ok(Command::new(cargo));
    }
    let rustc = env_or("HYDRODRIVE_WEB_RUSTC", "/usr/bin/rustc");
    let cargo = env_or("HYDRODRIVE_WEB_CARGO", "/usr/bin/cargo");
    let sysroot = output_of(Command::new(&rustc).args(["--print", "sysroot"])).ok_or_else(|| {
        format!(
            "no {TARGET} standard library: neither `rustup target list --installed` has it nor does {} run; \
             `rustup target add {TARGET}`, or `{DEBIAN_PACKAGES}`",
            rustc.display()
        )
    })?;
    let sources = Path::new(sysroot.trim()).join("lib/rustlib/src/rust/library/std");
    if !sources.is_dir() {
        return Err(format!(
            "{} has no library sources to build the {TARGET} standard library from ({} is missing); `{DEBIAN_PACKAGES}`",
            rustc.display(),
            sources.display()
        ));
    }
    if !cargo.exists() {
        return Err(format!(
            "{} is missing; `{DEBIAN_PACKAGES}`",
            cargo.display()
        ));
    }
    let mut build = Command::new(&cargo);
    build
        .arg("-Zbuild-std=std,panic_abort")
        .env("RUSTC", &rustc)
        .env("RUSTC_BOOTSTRAP", "1");
    if !runs(Command::new("rust-lld").args(["-flavor", "wasm", "--version"])) {
        let linker = ["wasm-ld-19", "wasm-ld"]
            .into_iter()
            .find(|l| runs(Command::new(l).arg("--version")))
            .ok_or_else(|| {
                format!("no wasm linker: neither rust-lld nor wasm-ld-19 nor wasm-ld runs; `{DEBIAN_PACKAGES}`")
            })?;
        build.env("CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_LINKER", linker);
    }
    println!(
        "xtask: no {TARGET} standard library from rustup; building it from the sources of {} with {}",
        rustc.display(),
        cargo.display()
    );
    Ok(build)
}

/// Whether rustup has the wasm32 standard library for the toolchain in use.
fn rustup_has_target() -> bool {
    output_of(Command::new("rustup").args(["target", "list", "--installed"]))
        .is_some_and(|list| list.lines().any(|l| l.trim() == TARGET))
}

/// The `wasm-bindgen` program of `version`, or what to install.
fn wasm_bindgen(version: &str) -> Result<PathBuf, String> {
    let install = format!("cargo install wasm-bindgen-cli --version ={version}");
    let program = PathBuf::from("wasm-bindgen");
    match output_of(Command::new(&program).arg("--version")) {
        Some(v) if v.split_whitespace().nth(1) == Some(version) => Ok(program),
        Some(v) => Err(format!(
            "{} is not the wasm-bindgen crate's version {version} (Cargo.lock); `{install}`",
            v.trim()
        )),
        None => Err(format!(
            "no wasm-bindgen on the PATH; `{install}` (about 10 min)"
        )),
    }
}

/// The version `Cargo.lock` at `lock` pins `package` to.
fn locked_version(lock: &Path, package: &str) -> Result<String, String> {
    let text = std::fs::read_to_string(lock)
        .map_err(|e| format!("cannot read {}: {e}", lock.display()))?;
    let name = format!("name = \"{package}\"");
    let mut lines = text.lines();
    while let Some(line) = lines.next() {
        if line == name
            && let Some(v) = lines.next().and_then(|l| l.strip_prefix("version = \""))
        {
            return Ok(v.trim_end_matches('"').to_owned());
        }
    }
    Err(format!("{} pins no {package}", lock.display()))
}

/// The length of `bytes` gzipped at the default level (what a web server would send).
fn gzipped_len(bytes: &[u8]) -> Result<usize, String> {
    use std::io::Write;
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    gz.write_all(bytes)
        .and_then(|()| gz.finish())
        .map(|v| v.len())
        .map_err(|e| format!("cannot gzip the module: {e}"))
}

fn copy(from: &Path, to: &Path) -> Result<(), String> {
    std::fs::copy(from, to)
        .map(drop)
        .map_err(|e| format!("cannot copy {} to {}: {e}", from.display(), to.display()))
}

fn env_or(var: &str, default: &str) -> PathBuf {
    std::env::var_os(var).map_or_else(|| PathBuf::from(default), PathBuf::from)
}

/// The standard output of `cmd` if it ran and succeeded.
fn output_of(cmd: &mut Command) -> Option<String> {
    let out = cmd.output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Whether `cmd` runs and succeeds.
fn runs(cmd: &mut Command) -> bool {
    output_of(cmd).is_some()
}
