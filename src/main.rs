//! The `vsb` binary: see [`vsb::cli`].
fn main() -> std::process::ExitCode {
    vsb::cli::main()
}
