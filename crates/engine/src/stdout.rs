//! What the commands print to stdout goes through [`write()`]: a closed pipe (`amnav run ... |
//! head -1`) ends the printing quietly, and the command still writes its files and exits as it
//! would, as ripgrep does; any other error (`> /dev/full`) is kept, and [`finish`] turns it into
//! one line and exit code 2 once the command is done.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// Set once stdout refuses a write: nothing more is printed.
static CLOSED: AtomicBool = AtomicBool::new(false);
/// The first error other than a closed pipe.
static FAILED: Mutex<Option<String>> = Mutex::new(None);

/// Set by [`guard`] when the process was started with no stdout at all (`>&-`).
static NO_STDOUT: AtomicBool = AtomicBool::new(false);

/// Called first thing in `main`: notes whether the process was started without a stdout
/// (`>&-`). Rust's runtime reopens a missing standard stream on `/dev/null`, read-write, before
/// `main` (so no file the command opens can take its number), and writes to it then vanish;
/// such a stdout is known by that mode, which no shell redirection (`>/dev/null` is
/// write-only) gives. A missing stdout then counts as an error once something is printed.
pub fn guard() {
    #[cfg(unix)]
    {
        // SAFETY: fcntl, fstat and stat on plain integers, zeroed structs and a NUL-terminated
        // literal.
        let reopened = unsafe {
            let flags = libc::fcntl(1, libc::F_GETFL);
            let mut out: libc::stat = std::mem::zeroed();
            let mut null: libc::stat = std::mem::zeroed();
            flags != -1
                && flags & libc::O_ACCMODE == libc::O_RDWR
                && libc::fstat(1, &mut out) == 0
                && libc::stat(c"/dev/null".as_ptr(), &mut null) == 0
                && out.st_mode & libc::S_IFMT == libc::S_IFCHR
                && out.st_rdev == null.st_rdev
        };
        NO_STDOUT.store(reopened, Ordering::Relaxed);
    }
}

/// Prints `text` to stdout, keeping any error for [`finish`].
pub fn write(text: &str) {
    if CLOSED.load(Ordering::Relaxed) {
        return;
    }
    if NO_STDOUT.load(Ordering::Relaxed) {
        CLOSED.store(true, Ordering::Relaxed);
        if let Ok(mut failed) = FAILED.lock() {
            failed.get_or_insert("it is closed (the command was started with >&-)".into());
        }
        return;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        CLOSED.store(true, Ordering::Relaxed);
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            if let Ok(mut failed) = FAILED.lock() {
                failed.get_or_insert(e.to_string());
            }
        }
    }
}

/// The error stdout gave, other than a closed pipe, if any.
pub fn finish() -> Option<String> {
    FAILED.lock().ok().and_then(|f| f.clone())
}

/// Writes `text` to stderr, ignoring any error: a closed or full stderr costs the command its
/// progress lines and warnings, never its work or its exit code.
pub fn note(text: &str) {
    let mut err = std::io::stderr().lock();
    let _ = err.write_all(text.as_bytes()).and_then(|()| err.flush());
}

/// `print!` through [`stdout::write`](crate::stdout::write).
#[macro_export]
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::stdout::write(&format!($($arg)*))
    };
}

/// `println!` through [`stdout::write`](crate::stdout::write).
#[macro_export]
macro_rules! sayln {
    () => {
        $crate::stdout::write("\n")
    };
    ($($arg:tt)*) => {
        $crate::stdout::write(&format!("{}\n", format!($($arg)*)))
    };
}

/// `eprintln!` through [`stdout::note`](crate::stdout::note): never panics.
#[macro_export]
macro_rules! noteln {
    ($($arg:tt)*) => {
        $crate::stdout::note(&format!("{}\n", format!($($arg)*)))
    };
}

pub use crate::{noteln, say, sayln};

/// `n` and its noun, plural but for one: `1 trial`, `3 trials`.
pub fn count(n: u64, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}
