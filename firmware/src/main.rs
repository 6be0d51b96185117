//! The `reckon` binary: arguments and devices are wired in the library (`reckon::cli`).

fn main() -> std::process::ExitCode {
    reckon::cli::main()
}
