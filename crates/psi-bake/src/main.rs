//! `psi-bake`: see `psi-bake --help` and the README.

#![deny(clippy::unwrap_used, clippy::expect_used)]

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = match psi_bake::cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return psi_bake::cli::report_usage_error(&e),
    };
    match psi_bake::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("psi-bake: error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
