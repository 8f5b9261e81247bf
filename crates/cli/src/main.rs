//! The `amnav` binary: parse, run, and print any error as one line with exit code 2.

mod cli;

use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    amnav::stdout::guard();
    match cli::run() {
        Ok(code) => code,
        Err(e) => {
            // A closed or full stderr loses the message, never the exit code.
            let _ = writeln!(std::io::stderr(), "amnav: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
