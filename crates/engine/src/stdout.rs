//! What the commands print to stdout goes through [`write()`]: a closed pipe (`amnav run ... |
//! head -1`) ends the printing quietly, and the command still writes its files and exits as it
//! would, as ripgrep does; any other error (`> /dev/full`) is kept, and [`finish`] turns it into
//! one line and exit code 2 once the command is done.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, OnceLock};

/// How this process's front end spells an option's mark (`⟨seeds⟩`) in what the library
/// prints: set once by the front end ([`spell_options_as`]).
static SPELLING: OnceLock<fn(&str, Option<&str>) -> String> = OnceLock::new();

/// Says how the front end spells an option in the library's printed lines and messages (the
/// command line `--seeds`, Python `seeds=`): [`write()`] and [`note`] word the marks of their
/// text with it ([`crate::error::word`]). The first call wins.
pub fn spell_options_as(spell: fn(&str, Option<&str>) -> String) {
    let _ = SPELLING.set(spell);
}

/// `text` in the front end's words, if it has set its spelling and the text marks an option.
pub fn worded(text: &str) -> std::borrow::Cow<'_, str> {
    match SPELLING.get() {
        Some(spell) if text.contains(crate::error::OPTION_OPEN) => {
            std::borrow::Cow::Owned(crate::error::word(text, spell))
        }
        _ => std::borrow::Cow::Borrowed(text),
    }
}

/// Set once stdout refuses a write: nothing more is printed.
static CLOSED: AtomicBool = AtomicBool::new(false);
/// The first error other than a closed pipe.
static FAILED: Mutex<Option<String>> = Mutex::new(None);

/// Set by [`started_without_stdout`].
static NO_STDOUT: AtomicBool = AtomicBool::new(false);

/// Says that the process was started without a stdout (`>&-`): what it prints to stdout is
/// then an error, once it prints anything (Rust's runtime reopens a missing standard stream
/// on `/dev/null` before `main`, and the text would vanish). The binary sees it before that
/// reopening, and calls this first thing in `main`.
pub fn started_without_stdout() {
    NO_STDOUT.store(true, Ordering::Relaxed);
}

/// Prints `text` to stdout ([`worded`]), keeping any error for [`finish`].
pub fn write(text: &str) {
    let text = &*worded(text);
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

/// Writes `text` to stderr ([`worded`]), ignoring any error: a closed or full stderr costs the command its
/// progress lines and warnings, never its work or its exit code.
pub fn note(text: &str) {
    let text = &*worded(text);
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
