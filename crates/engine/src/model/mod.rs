//! The model as a user states it: worlds from their files, parameters and presets, and their
//! one-time conversion to the fixed-point structs of [`amnav_kernel::layout`].

pub mod family;
pub mod motion;
pub mod params;
pub mod paths;
pub mod robots;
pub mod world;

use crate::error::{Error, Result};
use std::path::Path;

/// The most bytes an input file (a world, family or sweep file) may hold: a world has at most
/// 64 obstacles, so a real one is a few kilobytes, and a huge file is refused before parsing.
pub const MAX_INPUT_BYTES: u64 = 1 << 20;

/// What a world argument (`--world`, `world=`) names: one world, or a family whose worlds are
/// drawn by range.
#[derive(Clone, Debug)]
pub enum Input {
    /// A world file, or a shipped world.
    World(world::World),
    /// A family file.
    Family(family::Family),
}

/// Resolves a world argument, reading it once (a stream cannot be read twice): the file at
/// `path` when there is one, otherwise the shipped world of that name; a file that sets
/// `family` is a family file, any other a world file, and its errors are said as such.
pub fn resolve(path: &Path) -> Result<Input> {
    resolve_as(path, false)
}

/// [`resolve`], where a name that is no file is a shipped family's before a shipped world's
/// when `family_first` (a range of worlds was asked for: `rooms` is a world and a family). A
/// file always wins over a name; a name that is neither is refused with the names there are.
pub fn resolve_as(path: &Path, family_first: bool) -> Result<Input> {
    if !is_input(path) {
        if let Some(name) = path.to_str().filter(|n| is_name(n)) {
            let world = || world::embedded(name).map(Input::World);
            let family = || family::Family::shipped(name).map(Input::Family);
            let found = match family_first {
                true => family().or_else(world),
                false => world().or_else(family),
            };
            return found.ok_or_else(|| unknown_name(name));
        }
    }
    let text = read_input(path)?;
    if family::is_family(&text) {
        let file = path.display().to_string();
        return Ok(Input::Family(family::Family::parse(&text, &file)?));
    }
    Ok(Input::World(world::World::parse_file(&text, path)?))
}

/// Whether something that is not a folder lies at `path` (a file, a stream): it wins over a
/// shipped name (a run's folder named after its family does not).
pub fn is_input(path: &Path) -> bool {
    path.exists() && !path.is_dir()
}

/// Whether `text` is a bare name (`forest`), not a path: no folder, no extension.
fn is_name(text: &str) -> bool {
    !text.is_empty() && !text.contains(['/', '\\', '.'])
}

/// The refusal of a name that is neither a file nor a shipped world or family.
fn unknown_name(name: &str) -> Error {
    let worlds: Vec<&str> = world::EMBEDDED_WORLDS.iter().map(|(n, _)| *n).collect();
    let families: Vec<&str> = family::EMBEDDED_FAMILIES.iter().map(|(n, _)| *n).collect();
    Error::Input {
        path: name.into(),
        reason: format!(
            "no such file, and no shipped world or family of that name (worlds: {}; families: {})",
            worlds.join(", "),
            families.join(", ")
        ),
    }
}

/// How long a stream (a pipe, a FIFO, a device) may send nothing before its reading is given
/// up: a file given as input is expected at once, and the wait never hangs a command.
pub const STREAM_SILENCE: std::time::Duration = std::time::Duration::from_secs(10);

/// A number as messages echo it: as written for everyday sizes, in exponent form (`1e308`)
/// beyond them, so that no message prints 309 digits.
pub fn number(x: f64) -> String {
    if x == 0.0 || (x.is_finite() && (1e-4..1e9).contains(&x.abs())) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Reads a world, family or sweep file as UTF-8 text; the error names the file and keeps the
/// OS's reason. At most [`MAX_INPUT_BYTES`] are read, from any kind of file: a regular file
/// larger than that is refused before it is read, and a stream (`/dev/zero`, a pipe, a FIFO)
/// once it has sent one byte more. The file is opened without waiting for a writer, so a FIFO
/// that nobody writes to reads as empty, and a stream that sends nothing for
/// [`STREAM_SILENCE`] is refused: reading an input never blocks a command, or Ctrl-C.
pub fn read_input(path: &Path) -> Result<String> {
    read_input_until(path, &std::sync::atomic::AtomicBool::new(false))
}

/// [`read_input`], giving up with [`Error::Interrupted`] once `stop` is set while a stream keeps
/// it waiting (Ctrl-C from Python).
pub fn read_input_until(path: &Path, stop: &std::sync::atomic::AtomicBool) -> Result<String> {
    let read_err = |source| Error::Read {
        path: path.to_path_buf(),
        source,
    };
    let input = |reason: String| Error::Input {
        path: path.display().to_string(),
        reason,
    };
    let file = open_without_waiting(path).map_err(read_err)?;
    let meta = file.metadata().map_err(read_err)?;
    if meta.is_file() && meta.len() > MAX_INPUT_BYTES {
        return Err(input(format!(
            "the file holds {} bytes, more than the {MAX_INPUT_BYTES} an input file may hold",
            meta.len()
        )));
    }
    let data = match read_limited(&file, MAX_INPUT_BYTES + 1, stop) {
        Ok(data) => data,
        Err(Waited::Failed(source)) => return Err(read_err(source)),
        Err(Waited::Stopped) => return Err(Error::Interrupted),
        Err(Waited::Silent) => {
            return Err(input(format!(
            "the stream sent nothing for {} s: give a file, or a stream that is written at once",
            STREAM_SILENCE.as_secs()
        )))
        }
    };
    if data.len() as u64 > MAX_INPUT_BYTES {
        return Err(input(format!(
            "the stream holds more than the {MAX_INPUT_BYTES} bytes an input file may hold"
        )));
    }
    if data.is_empty() && !meta.is_file() {
        return Err(input(
            "the stream held nothing (a FIFO is read as far as its writer has written when amnav opens it)".into(),
        ));
    }
    String::from_utf8(data).map_err(|e| {
        input(format!(
            "not UTF-8 text (byte {})",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// Why a stream's reading ended early.
enum Waited {
    /// The OS refused.
    Failed(std::io::Error),
    /// It sent nothing for [`STREAM_SILENCE`].
    Silent,
    /// The caller's stop flag was set.
    Stopped,
}

/// Opens `path` for reading; on Unix without waiting for a FIFO's writer.
fn open_without_waiting(path: &Path) -> std::io::Result<std::fs::File> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    options.open(path)
}

/// At most `limit` bytes of `file`, waiting while a stream has nothing yet (until it has been
/// silent for [`STREAM_SILENCE`], or `stop` is set).
fn read_limited(
    file: &std::fs::File,
    limit: u64,
    stop: &std::sync::atomic::AtomicBool,
) -> std::result::Result<Vec<u8>, Waited> {
    use std::io::Read;
    let mut data = Vec::new();
    let mut buf = [0u8; 64 * 1024];
    let mut quiet_since = std::time::Instant::now();
    let mut reader = file;
    while (data.len() as u64) < limit {
        let want = buf.len().min((limit - data.len() as u64) as usize);
        match reader.read(&mut buf[..want]) {
            Ok(0) => break,
            Ok(n) => {
                data.extend_from_slice(&buf[..n]);
                quiet_since = std::time::Instant::now();
            }
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                if stop.load(std::sync::atomic::Ordering::Relaxed) {
                    return Err(Waited::Stopped);
                }
                if quiet_since.elapsed() > STREAM_SILENCE {
                    return Err(Waited::Silent);
                }
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
            Err(e) => return Err(Waited::Failed(e)),
        }
    }
    Ok(data)
}

/// Why `name` (the value of `key`) cannot name a world or family, if it cannot: a name is
/// printed in tables, messages and file lists, so it is neither empty nor holds a control
/// character (an escape code or a newline would rewrite the terminal or split a line).
pub fn name_problem(key: &str, name: &str) -> Option<String> {
    if name.trim().is_empty() {
        return Some(format!("`{key}` is empty: give it a name"));
    }
    name.chars().find(|c| c.is_control()).map(|c| {
        format!(
            "`{key}` holds the control character U+{:04X}: a name is printed in tables and messages, so it may not",
            c as u32
        )
    })
}

/// The line of `text` (from 1) where `key = ` is set at the top level, if a line sets it.
pub fn key_line(text: &str, key: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            l.trim_start()
                .strip_prefix(key)
                .is_some_and(|rest| rest.trim_start().starts_with('='))
        })
        .map(|i| i + 1)
}

/// [`key_line`], or line 1 where no line sets `key`.
pub fn line_of_key(text: &str, key: &str) -> usize {
    key_line(text, key).unwrap_or(1)
}

/// A TOML error's message on one line.
pub fn toml_reason(e: &toml::de::Error) -> String {
    e.message()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}
