//! The `gearvib` binary: a thin layer over the library's command line (src/cli).

use std::process::ExitCode;

fn main() -> ExitCode {
    match gearvib::cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e @ gearvib::cli::CliError::Interrupted(_)) => {
            eprintln!("{e}");
            ExitCode::from(130)
        }
        Err(e) => {
            eprintln!("{e}");
            ExitCode::FAILURE
        }
    }
}
