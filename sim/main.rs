//! The `s40` binary: everything lives in `s40-cli`.
fn main() -> std::process::ExitCode {
    s40_cli::main()
}
