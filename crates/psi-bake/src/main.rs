//! `psi-bake`: see `psi-bake --help` and the README.

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = psi_bake::cli::Cli::parse();
    match psi_bake::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("psi-bake: error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
