//! The `rptam` command-line tool.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    cli::interrupt::install();
    let args = cli::Cli::parse();
    match cli::run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            if let Some(code) = cli::interrupt::exit_code() {
                return ExitCode::from(code);
            }
            ExitCode::FAILURE
        }
    }
}
