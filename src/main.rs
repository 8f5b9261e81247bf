//! The `amnav` binary: parse, run, and print any error as one line with exit code 2.

use std::process::ExitCode;

fn main() -> ExitCode {
    match amnav::cli::run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("amnav: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
