//! An output folder is amnav's own. Every command that writes a folder (run, sweep, merge,
//! paper, render) goes through [`Folder`]:
//!
//! - **A marker.** `manifest.json` says which command made the folder, with which definition,
//!   whether it is complete, and every file amnav wrote there with its size, row count and
//!   xxh3 content hash. A folder without one is the user's: it is refused unless empty.
//! - **A lock.** `.amnav.lock`, held (an advisory lock) for as long as a command writes; a second
//!   writer waits, saying so, as cargo does on its target folder.
//! - **All at once.** A run is written into `.amnav.staging/` beside its files, then moved in under
//!   a manifest that says `writing`, which says `complete` only once every file is in place. A
//!   sweep writes its parts in place, each recorded with its hash once it is on disk.
//! - **Clean-up.** Claiming a folder removes what an interrupted command left: the staging folder
//!   and temporary files.
//! - **Verified.** A file is trusted only while its bytes match the manifest's hash.
//!
//! Every file goes through [`write_atomic`]: a temporary file, fsynced, renamed, and the folder
//! fsynced after.

use crate::schema::MANIFEST_JSON;
use amnav_engine::error::{Error, Result};
use amnav_engine::stdout::noteln;
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};
use std::collections::BTreeMap;
use std::fs::{File, OpenOptions, TryLockError};
use std::io::Write;
use std::path::{Component, Path, PathBuf};

/// The advisory lock a writer holds.
pub const LOCK: &str = ".amnav.lock";
/// Where a run's files are written before they move in.
pub const STAGING: &str = ".amnav.staging";

/// The manifest's state once every file it lists is in place.
pub const COMPLETE: &str = "complete";
/// The manifest's state while files are written or moved in: the folder is not complete, but
/// every file it lists is amnav's.
pub const WRITING: &str = "writing";

/// The command that made a folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `amnav run` (and the demo).
    Run,
    /// `amnav sweep`, or one shard of it.
    Sweep,
    /// `amnav merge`.
    Merge,
    /// `amnav paper`.
    Paper,
}

impl Kind {
    /// Its name in the manifest.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Run => "run",
            Kind::Sweep => "sweep",
            Kind::Merge => "merge",
            Kind::Paper => "paper",
        }
    }

    fn parse(name: &str) -> Option<Kind> {
        [Kind::Run, Kind::Sweep, Kind::Merge, Kind::Paper]
            .into_iter()
            .find(|k| k.name() == name)
    }
}

/// A file the manifest vouches for.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileEntry {
    /// Its size.
    pub bytes: u64,
    /// Its lines.
    pub rows: u64,
    /// xxh3-64 of its bytes, in hex.
    pub xxh3: String,
}

impl FileEntry {
    /// The entry of these bytes.
    pub fn of(bytes: &[u8]) -> FileEntry {
        FileEntry {
            bytes: bytes.len() as u64,
            rows: bytes.iter().filter(|&&b| b == b'\n').count() as u64,
            xxh3: format!("{:016x}", xxhash_rust::xxh3::xxh3_64(bytes)),
        }
    }

    /// The file's bytes, when they are the ones this entry records; otherwise why not.
    pub fn check(&self, path: &Path) -> std::result::Result<Vec<u8>, String> {
        let bytes = match std::fs::read(path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err("is missing".into()),
            Err(e) => return Err(format!("cannot be read ({e})")),
        };
        let found = FileEntry::of(&bytes);
        if found.bytes != self.bytes {
            Err(format!(
                "holds {} bytes, the manifest says {}",
                found.bytes, self.bytes
            ))
        } else if found.rows != self.rows {
            Err(format!(
                "holds {} rows, the manifest says {}",
                found.rows, self.rows
            ))
        } else if found.xxh3 != self.xxh3 {
            Err("holds other bytes than the manifest records (its content hash differs)".into())
        } else {
            Ok(bytes)
        }
    }
}

/// The files of a manifest, by their path in the folder.
pub type Files = BTreeMap<String, FileEntry>;

/// A folder's `manifest.json`, read.
#[derive(Clone, Debug)]
pub struct Manifest {
    /// The command that made it.
    pub kind: Kind,
    /// `complete` or `writing` (a sweep also says `running`).
    pub state: String,
    /// The files it vouches for.
    pub files: Files,
    /// The whole document.
    pub doc: Map<String, Value>,
}

impl Manifest {
    /// The manifest of `dir`, if it has one; an unreadable or foreign one is an error.
    pub fn read(dir: &Path) -> Result<Option<Manifest>> {
        let path = dir.join(MANIFEST_JSON);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => return Err(Error::Read { path, source }),
        };
        let bad = |reason: String| Error::Folder {
            folder: dir.to_path_buf(),
            reason: format!("{MANIFEST_JSON} {reason}"),
        };
        let doc: Map<String, Value> =
            serde_json::from_str(&text).map_err(|e| bad(format!("is not amnav's: {e}")))?;
        let kind = doc
            .get("kind")
            .and_then(Value::as_str)
            .and_then(Kind::parse)
            .ok_or_else(|| {
                bad("names no kind (run, sweep, merge or paper): it was not written by this version of amnav".into())
            })?;
        let state = doc
            .get("state")
            .and_then(Value::as_str)
            .unwrap_or_default()
            .to_string();
        let files: Files = serde_json::from_value(doc.get("files").cloned().unwrap_or_default())
            .map_err(|e| bad(format!("has a malformed `files`: {e}")))?;
        if let Some(name) = files.keys().find(|n| !is_inside(n)) {
            return Err(bad(format!(
                "lists `{name}`, which is not a path inside the folder"
            )));
        }
        Ok(Some(Manifest {
            kind,
            state,
            files,
            doc,
        }))
    }

    /// Whether every file it lists is in place.
    pub fn complete(&self) -> bool {
        self.state == COMPLETE
    }

    /// A field of the document.
    pub fn get(&self, key: &str) -> Option<&Value> {
        self.doc.get(key)
    }

    /// The listed files that do not hold the bytes the manifest records, with why.
    pub fn problems(&self, dir: &Path) -> Vec<(String, String)> {
        self.files
            .iter()
            .filter_map(|(name, entry)| {
                entry
                    .check(&dir.join(name))
                    .err()
                    .map(|why| (name.clone(), why))
            })
            .collect()
    }

    /// The files below `dir` that the manifest does not list (amnav's own manifest, lock and
    /// staging aside): nothing vouches for them.
    pub fn unlisted(&self, dir: &Path) -> Result<Vec<String>> {
        Ok(files_below(dir)?
            .into_iter()
            .filter(|n| {
                n != MANIFEST_JSON
                    && n != LOCK
                    && !n.starts_with(&format!("{STAGING}/"))
                    && !self.files.contains_key(n)
            })
            .collect())
    }
}

/// The longest name [`plain_name`] keeps.
pub const PLAIN_NAME_MAX: usize = 64;

/// `name` when it can be used as it is as a file name in any folder, on any system: 1 to
/// [`PLAIN_NAME_MAX`] ASCII letters, digits, `-`, `_` and `.`, not beginning with `.` or `-`.
/// A name read from an input file goes into a path only through this.
pub fn plain_name(name: &str) -> Option<&str> {
    let plain = (1..=PLAIN_NAME_MAX).contains(&name.len())
        && !name.starts_with(['.', '-'])
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'-' | b'_' | b'.'));
    plain.then_some(name)
}

/// Whether a manifest's file name stays inside its folder.
fn is_inside(name: &str) -> bool {
    let path = Path::new(name);
    !name.is_empty() && path.components().all(|c| matches!(c, Component::Normal(_)))
}

/// The manifest of a folder amnav wrote, made by one of `kinds`.
fn manifest_of(dir: &Path, kinds: &[Kind]) -> Result<Manifest> {
    let manifest = Manifest::read(dir)?.ok_or_else(|| {
        folder_err(
            dir,
            format!("has no {MANIFEST_JSON}: it is not a folder amnav wrote"),
        )
    })?;
    if !kinds.contains(&manifest.kind) {
        return Err(folder_err(
            dir,
            format!("holds the output of amnav {}", manifest.kind.name()),
        ));
    }
    Ok(manifest)
}

/// What a command asks of the folder it writes.
pub struct Claim<'a> {
    /// The command.
    pub kind: Kind,
    /// Fields of the manifest that must be the same for the folder to be this command's own:
    /// the definition, and for a sweep its shard.
    pub identity: Vec<(&'static str, Value)>,
    /// Replace a folder of another kind or definition, removing amnav's files only.
    pub force: bool,
    /// Entries the folder may hold that are not its own (a merge's shard folders).
    pub allowed: &'a [PathBuf],
}

/// A claimed, locked output folder.
pub struct Folder {
    dir: PathBuf,
    kind: Kind,
    /// The claim's identity fields, written into every manifest of the folder.
    identity: Map<String, Value>,
    /// Held until the folder is dropped (none for a folder read where no lock can be taken).
    _lock: Option<File>,
    /// Opened only to be read ([`Folder::read`]): dropping it removes nothing.
    reading: bool,
    /// The manifest found when the folder was claimed, when it is this command's own.
    pub previous: Option<Manifest>,
    /// The manifest of another command or definition that `force` replaces: its files stay,
    /// and it stays the folder's manifest, until [`Folder::commit`] moves the new files in (or
    /// [`Folder::clear_replaced`] removes them for a command that writes in place).
    replaced: Option<Manifest>,
    /// Whether the claim made the folder: dropped before anything was committed, it goes.
    created: bool,
    /// Whether anything was committed or written in place.
    written: bool,
}

impl Drop for Folder {
    /// A command that fails removes what it staged, and a folder it made and left empty.
    fn drop(&mut self) {
        if self.reading {
            return;
        }
        let _ = std::fs::remove_dir_all(self.dir.join(STAGING));
        if self.created && !self.written {
            let _ = std::fs::remove_file(self.dir.join(LOCK));
            let _ = std::fs::remove_dir(&self.dir);
        }
    }
}

fn folder_err(dir: &Path, reason: String) -> Error {
    Error::Folder {
        folder: dir.to_path_buf(),
        reason,
    }
}

/// The first key whose value differs between two JSON values, in words, named by its path
/// (`worlds.first`).
pub fn first_difference(here: &Value, there: &Value) -> String {
    fn walk(path: &str, here: &Value, there: &Value) -> Option<String> {
        let (Some(a), Some(b)) = (here.as_object(), there.as_object()) else {
            return (here != there).then(|| match path {
                "" => format!("{there} there, {here} here"),
                _ => format!("`{path}` is {there} there, {here} here"),
            });
        };
        let join = |k: &str| {
            if path.is_empty() {
                k.to_string()
            } else {
                format!("{path}.{k}")
            }
        };
        for (k, va) in a {
            match b.get(k) {
                Some(vb) => {
                    if let Some(d) = walk(&join(k), va, vb) {
                        return Some(d);
                    }
                }
                None => return Some(format!("`{}` is missing there", join(k))),
            }
        }
        b.keys()
            .find(|k| !a.contains_key(*k))
            .map(|k| format!("`{}` is set there, not here", join(k)))
    }
    walk("", here, there).unwrap_or_else(|| "they differ".into())
}

/// Takes the advisory lock of `dir`, waiting (and saying so) while another command holds it.
fn lock(dir: &Path) -> Result<File> {
    let path = dir.join(LOCK);
    let file = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|source| Error::Write {
            path: path.clone(),
            source,
        })?;
    match file.try_lock() {
        Ok(()) => {}
        Err(TryLockError::WouldBlock) => {
            noteln!(
                "amnav: waiting for {}: another amnav command is writing it (its lock is {LOCK})",
                dir.display()
            );
            file.lock()
                .map_err(|source| Error::Write { path, source })?;
        }
        Err(TryLockError::Error(source)) => return Err(Error::Write { path, source }),
    }
    Ok(file)
}

/// Whether `name` is one of [`write_atomic`]'s temporary files.
fn is_temporary(name: &str) -> bool {
    name.starts_with('.')
        && name
            .rsplit_once(".tmp")
            .is_some_and(|(_, pid)| !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()))
}

/// Removes what an interrupted command left in `dir`: its staging folder and, in `dir` and the
/// folders below it, temporary files. Only a lock holder calls this.
fn clean_staged(dir: &Path) -> Result<()> {
    let staging = dir.join(STAGING);
    if staging.exists() {
        std::fs::remove_dir_all(&staging).map_err(|source| Error::Write {
            path: staging,
            source,
        })?;
    }
    let mut folders = vec![(dir.to_path_buf(), 0)];
    while let Some((folder, depth)) = folders.pop() {
        let Ok(entries) = std::fs::read_dir(&folder) else {
            continue;
        };
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            let path = entry.path();
            match entry.file_type() {
                Ok(t) if t.is_dir() && depth < 2 => folders.push((path, depth + 1)),
                Ok(t) if t.is_file() && is_temporary(&name) => {
                    std::fs::remove_file(&path).map_err(|source| Error::Write { path, source })?;
                }
                _ => {}
            }
        }
    }
    Ok(())
}

/// The entries of `dir` that are neither amnav's furniture nor `allowed`.
fn foreign_entries(dir: &Path, allowed: &[PathBuf]) -> Result<Vec<String>> {
    let entries = std::fs::read_dir(dir).map_err(|source| Error::Read {
        path: dir.to_path_buf(),
        source,
    })?;
    let allowed: Vec<PathBuf> = allowed
        .iter()
        .filter_map(|p| std::fs::canonicalize(p).ok())
        .collect();
    let mut foreign: Vec<String> = entries
        .flatten()
        .filter(|e| {
            let name = e.file_name();
            name != LOCK
                && name != STAGING
                && !std::fs::canonicalize(e.path()).is_ok_and(|p| allowed.contains(&p))
        })
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    foreign.sort();
    Ok(foreign)
}

/// Removes the files `manifest` lists, the manifest, and the folders they leave empty.
fn remove_listed(dir: &Path, manifest: &Manifest) -> Result<()> {
    remove_files(dir, manifest.files.keys())?;
    remove_if_present(&dir.join(MANIFEST_JSON))
}

/// Removes the files `names` of `dir`, then the folders they leave empty.
fn remove_files<'a>(dir: &Path, names: impl Iterator<Item = &'a String>) -> Result<()> {
    let mut parents = std::collections::BTreeSet::new();
    for name in names {
        remove_if_present(&dir.join(name))?;
        let mut p = Path::new(name).parent();
        while let Some(parent) = p.filter(|p| !p.as_os_str().is_empty()) {
            parents.insert(parent.to_path_buf());
            p = parent.parent();
        }
    }
    // Deepest first; a folder that holds something else stays.
    for parent in parents.iter().rev() {
        let _ = std::fs::remove_dir(dir.join(parent));
    }
    Ok(())
}

fn remove_if_present(path: &Path) -> Result<()> {
    hold("remove");
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::Write {
            path: path.to_path_buf(),
            source: e,
        }),
        _ => Ok(()),
    }
}

/// Every file below `dir`, as paths relative to it with `/` between folders, sorted.
fn files_below(dir: &Path) -> Result<Vec<String>> {
    let mut out = Vec::new();
    let mut folders = vec![(dir.to_path_buf(), String::new())];
    while let Some((folder, prefix)) = folders.pop() {
        let entries = std::fs::read_dir(&folder).map_err(|source| Error::Read {
            path: folder.clone(),
            source,
        })?;
        for entry in entries.flatten() {
            let name = format!("{prefix}{}", entry.file_name().to_string_lossy());
            if entry.file_type().is_ok_and(|t| t.is_dir()) {
                folders.push((entry.path(), format!("{name}/")));
            } else {
                out.push(name);
            }
        }
    }
    out.sort();
    Ok(out)
}

impl Folder {
    /// Claims `dir` for a command: creates it if need be, takes its lock, removes what an
    /// interrupted command staged there, and checks that it is empty or the command's own.
    /// A folder of another kind or definition is refused, or with `force` emptied of amnav's
    /// files; a folder amnav did not make is always refused.
    pub fn claim(dir: &Path, claim: &Claim) -> Result<Folder> {
        let created = !dir.exists();
        std::fs::create_dir_all(dir)
            .map_err(|e| folder_err(dir, format!("cannot create the folder: {e}")))?;
        let had_lock = dir.join(LOCK).exists();
        let lock = lock(dir)?;
        clean_staged(dir)?;
        let kind = claim.kind.name();
        let mut replaced = None;
        let previous = match Manifest::read(dir)? {
            None => {
                let foreign = foreign_entries(dir, claim.allowed)?;
                if let Some(first) = foreign.first() {
                    // The user's folder is left as it was: without the lock file.
                    if !had_lock {
                        let _ = std::fs::remove_file(dir.join(LOCK));
                    }
                    return Err(folder_err(
                        dir,
                        format!(
                            "is not empty ({first}{}) and has no {MANIFEST_JSON}: amnav did not make it, and will not write into it; give a new or empty ⟨out⟩",
                            if foreign.len() > 1 { format!(" and {} more", foreign.len() - 1) } else { String::new() }
                        ),
                    ));
                }
                None
            }
            Some(m) => {
                let mismatch = if m.kind != claim.kind {
                    Some(format!(
                        "holds the output of amnav {}, not of amnav {kind}",
                        m.kind.name()
                    ))
                } else {
                    claim.identity.iter().find_map(|(key, here)| {
                        let there = m.get(key).cloned().unwrap_or(Value::Null);
                        (there != *here).then(|| {
                            format!(
                                "holds an amnav {kind} of another {key} ({})",
                                first_difference(here, &there)
                            )
                        })
                    })
                };
                match mismatch {
                    None => Some(m),
                    Some(reason) if !claim.force => {
                        return Err(folder_err(
                            dir,
                            format!("{reason}; give another ⟨out⟩, or ⟨force⟩ to replace it"),
                        ))
                    }
                    Some(_) => {
                        replaced = Some(m);
                        None
                    }
                }
            }
        };
        Ok(Folder {
            dir: dir.to_path_buf(),
            kind: claim.kind,
            identity: claim
                .identity
                .iter()
                .map(|(k, v)| (k.to_string(), v.clone()))
                .collect(),
            _lock: Some(lock),
            reading: false,
            previous,
            replaced,
            created,
            written: false,
        })
    }

    /// Locks a finished folder of one of `kinds` to add files to it (`amnav render`).
    pub fn reopen(dir: &Path, kinds: &[Kind]) -> Result<Folder> {
        if !dir.is_dir() {
            return Err(folder_err(dir, "is not a folder".into()));
        }
        let lock = lock(dir)?;
        clean_staged(dir)?;
        let manifest = manifest_of(dir, kinds)?;
        Ok(Folder {
            dir: dir.to_path_buf(),
            kind: manifest.kind,
            identity: Map::new(),
            _lock: Some(lock),
            reading: false,
            previous: Some(manifest),
            replaced: None,
            created: false,
            written: true,
        })
    }

    /// Opens a finished folder of one of `kinds` to read it (a shard that `amnav merge` reads):
    /// locked while it is open, so that a command still writing it is waited for, and left as
    /// it is. A folder on a read-only mount is read through a read-only handle on its lock, or
    /// without one where it has none.
    pub fn read(dir: &Path, kinds: &[Kind]) -> Result<Folder> {
        if !dir.is_dir() {
            return Err(folder_err(dir, "is not a folder".into()));
        }
        let lock = match lock(dir) {
            Ok(file) => Some(file),
            Err(Error::Write { source, .. })
                if matches!(
                    source.kind(),
                    std::io::ErrorKind::ReadOnlyFilesystem | std::io::ErrorKind::PermissionDenied
                ) =>
            {
                match File::open(dir.join(LOCK)) {
                    Ok(file) => {
                        file.lock_shared().map_err(|source| Error::Read {
                            path: dir.join(LOCK),
                            source,
                        })?;
                        Some(file)
                    }
                    Err(_) => None,
                }
            }
            Err(e) => return Err(e),
        };
        let manifest = manifest_of(dir, kinds)?;
        Ok(Folder {
            dir: dir.to_path_buf(),
            kind: manifest.kind,
            identity: Map::new(),
            _lock: lock,
            reading: true,
            previous: Some(manifest),
            replaced: None,
            created: false,
            written: true,
        })
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The files the previous manifest vouches for (none for a new folder).
    pub fn previous_files(&self) -> Files {
        self.previous
            .as_ref()
            .map(|m| m.files.clone())
            .unwrap_or_default()
    }

    /// Removes the files of the folder that `force` replaces, for a command that writes in
    /// place (a sweep): first its manifest stops saying `complete`, then its files go, then the
    /// manifest. A command that stages its files leaves this to [`Folder::commit`], so that the
    /// old files stay until the new ones are written.
    pub fn clear_replaced(&mut self) -> Result<()> {
        let Some(m) = self.replaced.take() else {
            return Ok(());
        };
        let mut doc = m.doc.clone();
        doc.insert("state".into(), json!(WRITING));
        self.written = true;
        write_doc(&self.dir.join(MANIFEST_JSON), &Value::Object(doc))?;
        remove_listed(&self.dir, &m)
    }

    /// A fresh, empty staging folder to write a run's files into before [`Folder::commit`].
    pub fn stage(&self) -> Result<PathBuf> {
        let staging = self.dir.join(STAGING);
        clean_staged(&self.dir)?;
        std::fs::create_dir_all(&staging).map_err(|source| Error::Write {
            path: staging.clone(),
            source,
        })?;
        Ok(staging)
    }

    /// Writes the manifest: `fields` (the command's own), the claim's identity (its definition),
    /// the kind, the engine, `state` and `files`.
    pub fn write_manifest(
        &mut self,
        fields: &Map<String, Value>,
        state: &str,
        files: &Files,
    ) -> Result<()> {
        let mut doc = fields.clone();
        doc.extend(self.identity.clone());
        doc.insert("kind".into(), json!(self.kind.name()));
        doc.insert("engine".into(), engine_json());
        doc.insert("state".into(), json!(state));
        doc.insert(
            "files".into(),
            serde_json::to_value(files).unwrap_or_default(),
        );
        self.written = true;
        write_doc(&self.dir.join(MANIFEST_JSON), &Value::Object(doc))
    }

    /// Writes one file in place (a sweep's part) and returns its entry.
    pub fn write_file(&mut self, name: &str, bytes: &[u8]) -> Result<FileEntry> {
        let path = self.dir.join(name);
        self.write_file_with(name, |w| {
            w.write_all(bytes)
                .map_err(|source| Error::Write { path, source })
        })
    }

    /// Writes one file in place from what `fill` writes, never held whole in memory (a
    /// sweep's assembled `trials.csv`), and returns its entry.
    pub fn write_file_with(
        &mut self,
        name: &str,
        fill: impl FnOnce(&mut dyn Write) -> Result<()>,
    ) -> Result<FileEntry> {
        self.written = true;
        write_atomic_with(&self.dir.join(name), fill)
    }

    /// Moves the staged files into the folder under a manifest of `fields`: first a manifest
    /// that says `writing` and lists both the old files and the new, then the old files go
    /// (unless `keep` keeps those that were not restaged) and the new move in, then the
    /// manifest says `complete`. An interruption anywhere leaves a folder that says it is
    /// not complete and whose every amnav file is listed.
    pub fn commit(&mut self, fields: &Map<String, Value>, keep: bool) -> Result<Files> {
        let staging = self.dir.join(STAGING);
        let mut staged = Files::new();
        for name in files_below(&staging)? {
            let path = staging.join(&name);
            let bytes = std::fs::read(&path).map_err(|source| Error::Read { path, source })?;
            staged.insert(name, FileEntry::of(&bytes));
        }
        let mut old = self.previous_files();
        if let Some(replaced) = self.replaced.take() {
            old.extend(replaced.files);
        }
        let mut both = old.clone();
        both.extend(staged.clone());
        self.write_manifest(fields, WRITING, &both)?;
        if !keep {
            remove_files(&self.dir, old.keys().filter(|n| !staged.contains_key(*n)))?;
        }
        let mut touched = std::collections::BTreeSet::new();
        for name in staged.keys() {
            let to = self.dir.join(name);
            let parent = to.parent().unwrap_or(&self.dir).to_path_buf();
            std::fs::create_dir_all(&parent).map_err(|source| Error::Write {
                path: parent.clone(),
                source,
            })?;
            hold("move");
            std::fs::rename(staging.join(name), &to)
                .map_err(|source| Error::Write { path: to, source })?;
            touched.insert(parent);
        }
        for parent in &touched {
            sync_dir(parent).map_err(|source| Error::Write {
                path: parent.clone(),
                source,
            })?;
        }
        let files = if keep { both } else { staged };
        self.write_manifest(fields, COMPLETE, &files)?;
        let _ = std::fs::remove_dir_all(&staging);
        self.previous = Manifest::read(&self.dir)?;
        Ok(files)
    }
}

/// Writes a manifest's document, pretty, with a final newline.
fn write_doc(path: &Path, doc: &Value) -> Result<()> {
    let mut text = serde_json::to_string_pretty(doc).map_err(|e| Error::Write {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    })?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// The git commit the library was built from: empty outside a git checkout, marked when the
/// sources differed from it (`build.rs`).
pub const GIT_COMMIT: &str = env!("AMNAV_GIT_COMMIT");

/// The engine's name, version and (when it was built from a git checkout) commit.
pub fn engine_json() -> Value {
    let commit = GIT_COMMIT;
    json!({
        "name": "amnav",
        "version": env!("CARGO_PKG_VERSION"),
        "git_commit": if commit.is_empty() { Value::Null } else { json!(commit) },
    })
}

fn sync_dir(dir: &Path) -> std::io::Result<()> {
    File::open(dir)?.sync_all()
}

/// Writes `bytes` to `path` all at once: into a temporary file beside it, fsynced, renamed
/// over it, and the folder fsynced. A failure removes the temporary file; a kill leaves it for
/// the next command that claims the folder to remove.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, |w| {
        w.write_all(bytes).map_err(|source| Error::Write {
            path: path.to_path_buf(),
            source,
        })
    })
    .map(|_| ())
}

/// [`write_atomic`] of the bytes `fill` writes as it goes, so that a large file is never held
/// whole in memory; returns the file's entry, counted as it was written.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> Result<()>,
) -> Result<FileEntry> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp: PathBuf = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let write_err = |source| Error::Write {
        path: path.to_path_buf(),
        source,
    };
    let written = (|| {
        std::fs::create_dir_all(dir).map_err(write_err)?;
        let mut file = Counted::new(std::io::BufWriter::new(
            File::create(&tmp).map_err(write_err)?,
        ));
        fill(&mut file)?;
        let entry = file.entry();
        let file = file
            .inner
            .into_inner()
            .map_err(|e| write_err(e.into_error()))?;
        file.sync_all().map_err(write_err)?;
        drop(file);
        hold("rename");
        std::fs::rename(&tmp, path).map_err(write_err)?;
        sync_dir(dir).map_err(write_err)?;
        Ok(entry)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// A writer that counts what passes through it into the [`FileEntry`] of those bytes.
struct Counted<W> {
    inner: W,
    hash: xxhash_rust::xxh3::Xxh3,
    bytes: u64,
    rows: u64,
}

impl<W: Write> Counted<W> {
    fn new(inner: W) -> Counted<W> {
        Counted {
            inner,
            hash: xxhash_rust::xxh3::Xxh3::new(),
            bytes: 0,
            rows: 0,
        }
    }

    fn entry(&self) -> FileEntry {
        FileEntry {
            bytes: self.bytes,
            rows: self.rows,
            xxh3: format!("{:016x}", self.hash.digest()),
        }
    }
}

impl<W: Write> Write for Counted<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.hash.update(&buf[..n]);
        self.bytes += n as u64;
        self.rows += buf[..n].iter().filter(|&&b| b == b'\n').count() as u64;
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// The test hook: with `AMNAV_TEST_HOLD=POINT:N` set, the N-th time the process reaches
/// `POINT` (`rename`: between a file's write and its rename; `move`: before a staged file moves
/// in; `remove`: before a file amnav wrote is removed; `part`: after a sweep's part is
/// recorded) it says so on stderr and waits forever, for
/// the test to kill it there. Without the variable it does nothing.
pub fn hold(point: &str) {
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::OnceLock;
    static SPEC: OnceLock<Option<(String, u64)>> = OnceLock::new();
    static REACHED: AtomicU64 = AtomicU64::new(0);
    let spec = SPEC.get_or_init(|| {
        let text = std::env::var("AMNAV_TEST_HOLD").ok()?;
        let (p, n) = text.split_once(':')?;
        Some((p.to_string(), n.parse().ok()?))
    });
    let Some((at, n)) = spec else { return };
    if at != point {
        return;
    }
    if REACHED.fetch_add(1, Ordering::SeqCst) + 1 == *n {
        noteln!("amnav: test hook: holding at {point} {n}");
        loop {
            std::thread::sleep(std::time::Duration::from_secs(1));
        }
    }
}
