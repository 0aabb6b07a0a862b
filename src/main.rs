//! The `hydrodrive` binary: everything happens in the library's `cli`.

fn main() -> std::process::ExitCode {
    hydrodrive::cli::main()
}
