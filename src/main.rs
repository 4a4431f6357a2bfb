//! The `s40` binary: everything lives in the `s40` library beside it.
fn main() -> std::process::ExitCode {
    s40::main()
}
