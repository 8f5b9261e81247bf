//! Output folders are amnav's own: a command refuses a folder it did not make, or one made for
//! another command or definition; a run appears all at once; a sweep killed at any write
//! resumes to the bytes of an uninterrupted one; corrupted parts are recomputed; a second
//! writer waits; a full disk and a closed stdout leave nothing that looks complete.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

fn amnav(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_amnav"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn world(name: &str) -> String {
    format!("{}/worlds/{name}.toml", crate::ROOT)
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// `head`, on the CPU path, into `out`.
fn on_cpu(head: &[&str], out: &Path) -> Vec<String> {
    let mut args: Vec<String> = head.iter().map(|s| s.to_string()).collect();
    args.extend(["--backend", "cpu", "--out"].map(String::from));
    args.push(out.display().to_string());
    args
}

pub fn run_args(out: &Path, seeds: &str) -> Vec<String> {
    let world = world("sparse6");
    on_cpu(
        &[
            "run",
            "--world",
            &world,
            "--seeds",
            seeds,
            "--trials",
            "2",
            "--trace",
            "2",
            "--set",
            "max_decisions=600",
        ],
        out,
    )
}

pub fn sweep_args(out: &Path, ranges: &str) -> Vec<String> {
    on_cpu(
        &[
            "sweep",
            "--world",
            "sparse6",
            "--grid",
            ranges,
            "--seeds",
            "3",
            "--trials",
            "2",
            "--set",
            "max_decisions=400",
            "--chunk",
            "3",
        ],
        out,
    )
}

const RANGES: &str = "sensor_range=0.2,0.3,0.4";

/// The part the corruption test damages.
const PART: &str = "cells/000001.trials.csv";

fn ok(args: &[String]) -> Output {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = amnav(&args);
    assert!(o.status.success(), "{args:?}: {}", text(&o.stderr));
    o
}

fn refused(args: &[String], words: &str) -> String {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = amnav(&args);
    assert_eq!(o.status.code(), Some(2), "{args:?}");
    let stderr = text(&o.stderr);
    assert!(stderr.contains(words), "`{stderr}` should say `{words}`");
    stderr
}

fn with(mut args: Vec<String>, extra: &[&str]) -> Vec<String> {
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}

fn manifest(dir: &Path) -> Option<serde_json::Value> {
    let text = std::fs::read_to_string(dir.join("manifest.json")).ok()?;
    Some(serde_json::from_str(&text).unwrap())
}

fn complete(dir: &Path) -> bool {
    manifest(dir).is_some_and(|m| m["state"] == "complete")
}

/// Every file below `dir` whose name marks it temporary or staged.
fn leftovers(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut folders = vec![dir.to_path_buf()];
    while let Some(folder) = folders.pop() {
        for e in std::fs::read_dir(&folder).into_iter().flatten().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.contains(".tmp") || name == ".amnav.staging" {
                found.push(e.path());
            } else if e.path().is_dir() {
                folders.push(e.path());
            }
        }
    }
    found
}

fn read(dir: &Path, names: &[&str]) -> Vec<Vec<u8>> {
    names
        .iter()
        .map(|n| std::fs::read(dir.join(n)).unwrap_or_else(|_| panic!("{n} in {dir:?}")))
        .collect()
}

/// Starts `args` with the test hook at `point`; returns the child once it holds there (to be
/// killed), or `None` when it finished without reaching it.
pub fn hold(args: &[String], point: &str) -> Option<Child> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_amnav"))
        .args(args)
        .env("AMNAV_TEST_HOLD", point)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    for line in BufReader::new(stderr).lines() {
        if line.unwrap().contains("test hook: holding at") {
            return Some(child);
        }
    }
    child.wait().unwrap();
    None
}

/// SIGKILL.
pub fn kill(mut child: Child) {
    child.kill().unwrap();
    child.wait().unwrap();
}

#[test]
fn a_folder_amnav_did_not_make_or_made_for_another_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    // A user's folder: refused, --force or not, and left as it was.
    let user = tmp.path().join("user");
    std::fs::create_dir(&user).unwrap();
    std::fs::write(user.join("trials.csv"), "mine").unwrap();
    for extra in [&[][..], &["--force"][..]] {
        refused(
            &with(run_args(&user, "4"), extra),
            "has no manifest.json: amnav did not make it",
        );
    }
    assert_eq!(std::fs::read(user.join("trials.csv")).unwrap(), b"mine");
    assert_eq!(std::fs::read_dir(&user).unwrap().count(), 1);

    // A run's folder: the same definition writes again; another is refused, and --force
    // replaces it, removing the old run's files (its traces and pictures) only.
    let run = tmp.path().join("run");
    ok(&with(
        run_args(&run, "6"),
        &["--render", "--image-size", "400"],
    ));
    ok(&with(
        run_args(&run, "6"),
        &["--render", "--image-size", "400"],
    ));
    let e = refused(
        &with(run_args(&run, "4"), &["--render", "--image-size", "400"]),
        "holds an amnav run of another definition",
    );
    assert!(e.contains("`seeds.count` is 6 there, 4 here"), "{e}");
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    std::fs::write(run.join("notes.txt"), "mine").unwrap();
    ok(&with(run_args(&run, "4"), &["--force"]));
    assert!(
        !run.join("paths.png").exists(),
        "the old run's pictures are gone"
    );
    assert_eq!(std::fs::read(run.join("notes.txt")).unwrap(), b"mine");
    let fresh = tmp.path().join("fresh");
    ok(&run_args(&fresh, "4"));
    let names = ["trials.csv", "world.toml", "traces/instance_000001.csv"];
    assert_eq!(read(&run, &names), read(&fresh, &names));

    // Commands do not write each other's folders.
    refused(
        &sweep_args(&run, RANGES),
        "holds the output of amnav run, not of amnav sweep",
    );
    let sweep = tmp.path().join("sweep");
    ok(&sweep_args(&sweep, RANGES));
    refused(
        &run_args(&sweep, "4"),
        "holds the output of amnav sweep, not of amnav run",
    );
    let merge = |dirs: &[&Path], out: &Path| {
        let mut args = vec!["merge".to_string()];
        args.extend(dirs.iter().map(|d| d.display().to_string()));
        args.extend(["--out".into(), out.display().to_string()]);
        args
    };
    let shards: Vec<PathBuf> = (0..2)
        .map(|i| {
            let args = with(
                sweep_args(&tmp.path().join("sharded"), RANGES),
                &["--shard"],
            );
            ok(&with(args, &[&format!("{i}/2")]));
            tmp.path().join("sharded").join(format!("shard-{i}-of-2"))
        })
        .collect();
    let shard_refs: Vec<&Path> = shards.iter().map(PathBuf::as_path).collect();
    refused(&merge(&shard_refs, &shards[0]), "is the shard folder");
    refused(
        &merge(&shard_refs, &sweep),
        "holds the output of amnav sweep, not of amnav merge",
    );
    refused(&merge(&shard_refs, &user), "amnav did not make it");
    // The shards still resume, and merge into the folder that holds them.
    ok(&with(
        with(
            sweep_args(&tmp.path().join("sharded"), RANGES),
            &["--shard"],
        ),
        &["0/2"],
    ));
    ok(&merge(&shard_refs, &tmp.path().join("sharded")));
    let outputs = ["cells.csv", "trials.csv"];
    assert_eq!(
        read(&tmp.path().join("sharded"), &outputs),
        read(&sweep, &outputs)
    );
}

/// Runs the command `args` gives into a fresh folder per kill point, killed the 1st, 2nd, ...
/// time it reaches each of `points` (up to its most, or until it no longer reaches it). After
/// each kill the folder must not say it is complete and `amnav render` must refuse it, and
/// `after_kill` checks it further; then the command reruns to the end and must write the
/// reference's bytes of `names`, leaving nothing staged. Returns the points killed at.
fn kill_at_every_write(
    tmp: &Path,
    args: impl Fn(&Path) -> Vec<String>,
    points: &[(&str, usize)],
    names: &[&str],
    after_kill: impl Fn(&Path, &str),
) -> Vec<String> {
    let reference = tmp.join("reference");
    ok(&args(&reference));
    let expected = read(&reference, names);
    let mut killed = Vec::new();
    for &(point, most) in points {
        for k in 1..=most {
            let at = format!("{point}:{k}");
            let out = tmp.join(format!("{point}-{k}"));
            let Some(child) = hold(&args(&out), &at) else {
                break;
            };
            kill(child);
            assert!(!complete(&out), "{at}: the folder says it is complete");
            let o = amnav(&["render", out.to_str().unwrap()]);
            assert_eq!(o.status.code(), Some(2), "{at}: render draws it");
            after_kill(&out, &at);
            ok(&args(&out));
            assert!(complete(&out), "{at}");
            assert!(read(&out, names) == expected, "{at}: other bytes");
            assert!(leftovers(&out).is_empty(), "{at}: {:?}", leftovers(&out));
            killed.push(at);
        }
    }
    killed
}

#[test]
fn a_run_killed_at_any_write_leaves_no_folder_that_looks_complete() {
    let tmp = tempfile::tempdir().unwrap();
    let names = [
        "trials.csv",
        "world.toml",
        "traces/instance_000000.csv",
        "traces/instance_000001.csv",
    ];
    let points = kill_at_every_write(
        tmp.path(),
        |out| run_args(out, "5"),
        &[("rename", 12), ("move", 8)],
        &names,
        |_, _| {},
    );
    // Five files and two manifests are renamed into place; five files move in.
    assert_eq!(points.len(), 7 + 5, "{points:?}");
}

#[test]
fn a_sweep_killed_at_any_write_resumes_to_the_bytes_of_an_uninterrupted_one() {
    let tmp = tempfile::tempdir().unwrap();
    let reference = tmp.path().join("reference");
    let points = kill_at_every_write(
        tmp.path(),
        |out| sweep_args(out, RANGES),
        &[("rename", 20), ("part", 5)],
        &["cells.csv", "trials.csv"],
        |out, at| {
            // A cells.csv is written only once every cell is done: it is never partial.
            if let Ok(cells) = std::fs::read(out.join("cells.csv")) {
                let whole = std::fs::read(reference.join("cells.csv")).unwrap();
                assert!(cells == whole, "{at}: a partial cells.csv");
            }
        },
    );
    // The first manifest, three per part (two parts and the manifest), and trials.csv,
    // cells.csv and the last manifest; a hold after each of the three parts.
    assert_eq!(points.len(), 1 + 3 * 3 + 3 + 3, "{points:?}");
}

#[test]
fn corrupted_truncated_and_swapped_parts_are_recomputed() {
    let tmp = tempfile::tempdir().unwrap();
    let reference = tmp.path().join("reference");
    ok(&sweep_args(&reference, RANGES));
    let outputs = ["cells.csv", "trials.csv"];
    let expected = read(&reference, &outputs);
    type Damage = fn(&Path);
    let damages: [(&str, Damage, &[usize]); 7] = [
        (
            "truncated",
            |d| {
                let b = std::fs::read(d.join(PART)).unwrap();
                std::fs::write(d.join(PART), &b[..b.len() / 2]).unwrap();
            },
            &[1],
        ),
        (
            "zeroed",
            |d| {
                let n = std::fs::read(d.join(PART)).unwrap().len();
                std::fs::write(d.join(PART), vec![0u8; n]).unwrap();
            },
            &[1],
        ),
        (
            "edited",
            |d| {
                let t = std::fs::read_to_string(d.join(PART)).unwrap();
                let i = t.find(|c: char| c.is_ascii_digit() && c != '9').unwrap();
                let mut b = t.into_bytes();
                b[i] += 1;
                std::fs::write(d.join(PART), b).unwrap();
            },
            &[1],
        ),
        (
            "swapped",
            |d| {
                let other = d.join("cells/000002.trials.csv");
                let (a, b) = (
                    std::fs::read(d.join(PART)).unwrap(),
                    std::fs::read(&other).unwrap(),
                );
                std::fs::write(d.join(PART), b).unwrap();
                std::fs::write(other, a).unwrap();
            },
            &[1, 2],
        ),
        (
            "not UTF-8",
            |d| {
                let mut b = std::fs::read(d.join(PART)).unwrap();
                b[0] = 0xff;
                std::fs::write(d.join(PART), b).unwrap();
            },
            &[1],
        ),
        (
            "missing",
            |d| std::fs::remove_file(d.join(PART)).unwrap(),
            &[1],
        ),
        (
            "its cells part missing",
            |d| std::fs::remove_file(d.join("cells/000001.cells.csv")).unwrap(),
            &[1],
        ),
    ];
    for (what, damage, cells) in damages {
        let out = tmp.path().join(what);
        ok(&sweep_args(&out, RANGES));
        damage(&out);
        let o = ok(&sweep_args(&out, RANGES));
        let stderr = text(&o.stderr);
        for c in cells {
            assert!(
                stderr.contains(&format!("recomputing cell {c}")),
                "{what}: {stderr}"
            );
        }
        assert!(
            stderr.contains(&format!(
                "0 GPU dispatches, {} cells done before",
                3 - cells.len()
            )) || text(&o.stdout).contains(&format!("{} cells done before", 3 - cells.len())),
            "{what}: {}",
            text(&o.stdout)
        );
        assert!(read(&out, &outputs) == expected, "{what}: other bytes");
    }
}

#[test]
fn a_second_writer_waits_for_the_first() {
    let tmp = tempfile::tempdir().unwrap();
    let reference = tmp.path().join("reference");
    ok(&sweep_args(&reference, RANGES));
    let out = tmp.path().join("shared");
    // The first sweep holds the folder's lock after its first part.
    let first = hold(&sweep_args(&out, RANGES), "part:1").expect("the first sweep holds");
    let waiting = |args: &[String]| {
        let mut child = Command::new(env!("CARGO_BIN_EXE_amnav"))
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
        let line = lines.next().unwrap().unwrap();
        assert!(line.contains("waiting for"), "{line}");
        assert!(
            line.contains("another amnav command is writing it"),
            "{line}"
        );
        (child, lines)
    };
    // A sweep of another definition waits, then is refused once the lock is free.
    let (mut other, lines) = waiting(&sweep_args(&out, "sensor_range=0.5,0.6"));
    kill(first);
    let rest: Vec<String> = lines.map(Result::unwrap).collect();
    assert_eq!(other.wait().unwrap().code(), Some(2));
    assert!(
        rest.iter()
            .any(|l| l.contains("holds an amnav sweep of another definition")),
        "{rest:?}"
    );
    // The same sweep twice at once: the second waits, then finds every cell done.
    let first = hold(&sweep_args(&out, RANGES), "part:1").expect("the first sweep holds");
    let (mut second, lines) = waiting(&sweep_args(&out, RANGES));
    kill(first);
    let _: Vec<String> = lines.map(Result::unwrap).collect();
    assert!(second.wait().unwrap().success());
    let outputs = ["cells.csv", "trials.csv"];
    assert!(read(&out, &outputs) == read(&reference, &outputs));
}

/// Fills `disk` with 4 KiB blocks until it is full, then frees `free` of them.
fn fill(disk: &Path, free: usize) {
    use std::io::Write;
    let mut blocks = 0;
    loop {
        let path = disk.join(format!("filler-{blocks}"));
        let written = std::fs::File::create(&path).and_then(|mut f| {
            f.write_all(&[7u8; 4096])?;
            f.sync_all()
        });
        if written.is_err() {
            let _ = std::fs::remove_file(&path);
            break;
        }
        blocks += 1;
    }
    for k in 0..free.min(blocks) {
        std::fs::remove_file(disk.join(format!("filler-{}", blocks - 1 - k))).unwrap();
    }
}

#[test]
fn a_full_disk_leaves_no_folder_that_looks_complete() {
    let tmp = tempfile::tempdir().unwrap();
    let disk = tmp.path().join("disk");
    std::fs::create_dir(&disk).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=1m", "tmpfs"])
        .arg(&disk)
        .output()
        .is_ok_and(|o| o.status.success());
    if !mounted {
        eprintln!("skipped: a small tmpfs cannot be mounted here (the test needs root)");
        return;
    }
    let mut seen = Vec::new();
    for (name, args) in [
        ("run", run_args(&disk.join("run"), "6")),
        ("sweep", sweep_args(&disk.join("sweep"), RANGES)),
    ] {
        for free in [1, 2, 3, 5] {
            fill(&disk, free);
            let o = amnav(&args.iter().map(String::as_str).collect::<Vec<_>>());
            let stderr = text(&o.stderr);
            let out = disk.join(name);
            seen.push((
                name,
                free,
                o.status.code(),
                stderr.lines().last().unwrap_or("").to_string(),
                leftovers(&disk),
                complete(&out),
                out.join("cells.csv").exists(),
            ));
            for e in std::fs::read_dir(&disk).unwrap().flatten() {
                if e.file_name().to_string_lossy().starts_with("filler-") {
                    std::fs::remove_file(e.path()).unwrap();
                }
            }
            let _ = std::fs::remove_dir_all(&out);
        }
    }
    let _ = Command::new("umount").arg(&disk).status();
    for (name, free, code, last, left, complete, cells) in seen {
        assert_eq!(code, Some(2), "{name} with {free} blocks free: {last}");
        assert!(
            last.starts_with("amnav: error:") && last.contains("No space left"),
            "{name}: {last}"
        );
        assert!(
            left.is_empty(),
            "{name} with {free} blocks free: {left:?} remain"
        );
        assert!(
            !complete,
            "{name} with {free} blocks free says it is complete"
        );
        assert!(!cells, "{name} with {free} blocks free left a cells.csv");
    }
}

#[test]
fn a_closed_stdout_ends_quietly_and_dev_full_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let piped = tmp.path().join("piped");
    let mut child = Command::new(env!("CARGO_BIN_EXE_amnav"))
        .args(run_args(&piped, "4"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(!text(&o.stderr).contains("panicked"), "{}", text(&o.stderr));
    assert!(complete(&piped));

    let full = tmp.path().join("full");
    let o = Command::new(env!("CARGO_BIN_EXE_amnav"))
        .args(run_args(&full, "4"))
        .stdout(std::fs::File::create("/dev/full").unwrap())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let stderr = text(&o.stderr);
    assert!(
        stderr.contains("amnav: error: cannot write to stdout"),
        "{stderr}"
    );
    assert!(complete(&full), "the files are written first");
}

#[test]
fn render_names_what_it_cannot_draw() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    ok(&with(
        run_args(&run, "4"),
        &["--render", "--image-size", "400"],
    ));
    std::fs::remove_file(run.join("traces/instance_000000.csv")).unwrap();
    let o = ok(&[
        "render".into(),
        run.display().to_string(),
        "--image-size".into(),
        "400".into(),
    ]);
    let stderr = text(&o.stderr);
    for f in ["paths.png", "distance.png", "direction.png", "wheels.png"] {
        assert!(
            stderr.contains(&format!(
                "{f} not drawn: traces/instance_000000.csv is missing"
            )),
            "{stderr}"
        );
    }
    assert!(
        text(&o.stdout).contains("drew 3 pictures"),
        "{}",
        text(&o.stdout)
    );
    // The heat map's grid is the run's: a new size says so.
    let o = ok(&[
        "render".into(),
        run.display().to_string(),
        "--image-size".into(),
        "600".into(),
    ]);
    assert!(
        text(&o.stderr).contains("keep the run's 400 pixels"),
        "{}",
        text(&o.stderr)
    );
    // An interrupted sweep draws nothing, and says why.
    let sweep = tmp.path().join("sweep");
    let child = hold(&sweep_args(&sweep, RANGES), "part:1").unwrap();
    kill(child);
    let e = refused(
        &["render".into(), sweep.display().to_string()],
        "drew no picture",
    );
    assert!(
        e.contains("the sweep is not finished (1 of 3 cells done)"),
        "{e}"
    );
}
