//! The `amnav` binary: parse, run, and print any error as one line with exit code 2.

mod cli;
mod table;

use std::io::Write;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

/// Whether the process was started with no stdout at all (`>&-`), seen before Rust's runtime
/// reopens a missing standard stream on `/dev/null` (after which it cannot be told from a
/// `/dev/null` given on purpose).
static STARTED_WITHOUT_STDOUT: AtomicBool = AtomicBool::new(false);

/// Looks at stdout as the process starts: glibc runs `.init_array` before `main`, and so
/// before Rust's runtime touches the standard streams.
#[cfg(target_os = "linux")]
#[used]
#[link_section = ".init_array"]
static SEE_STDOUT: extern "C" fn() = {
    extern "C" fn see() {
        // SAFETY: fcntl on a plain integer, before any other code runs.
        if unsafe { libc::fcntl(1, libc::F_GETFD) } == -1 {
            STARTED_WITHOUT_STDOUT.store(true, Ordering::Relaxed);
        }
    }
    see
};

fn main() -> ExitCode {
    if STARTED_WITHOUT_STDOUT.load(Ordering::Relaxed) {
        amnav::stdout::started_without_stdout();
    }
    // What the library prints and refuses names an option as its flag.
    amnav::stdout::spell_options_as(cli::flag);
    match cli::run() {
        Ok(code) => code,
        Err(e) => {
            let message = amnav::word(&format!("{e:#}"), &cli::flag);
            // A closed or full stderr loses the message, never the exit code.
            let _ = writeln!(std::io::stderr(), "amnav: error: {message}");
            ExitCode::from(2)
        }
    }
}
