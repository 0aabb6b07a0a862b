//! The `hydrodrive` binary: everything happens in the library's `cli`. (Built for wasm32 there
//! is no binary to speak of: the web page starts at `app::web::start`.)

#[cfg(not(target_arch = "wasm32"))]
fn main() -> std::process::ExitCode {
    hydrodrive::cli::main()
}

#[cfg(target_arch = "wasm32")]
fn main() {}
