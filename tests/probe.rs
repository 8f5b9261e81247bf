//! The second hostile probe's bugs (N1 to N3; N4 and N5 are the Python package's, in
//! `python/tests/test_probe.py`) and its command-line weak spots, each with the reproduction
//! the probe gave.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// `args` run through `sh` (so that `ulimit` and redirections apply) in `dir`, killed and failed
/// past `limit`: none of these may hang.
fn sh_in(dir: &Path, script: &str, limit: Duration) -> (Output, Duration) {
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!("A=\"$0\"; {script}"))
        .arg(env!("CARGO_BIN_EXE_amnav"))
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > limit {
            let _ = child.kill();
            panic!("`{script}` was still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    (child.wait_with_output().unwrap(), started.elapsed())
}

/// The command was refused in one line that says each of `words`, with exit code 2.
fn assert_refused(o: &Output, script: &str, words: &[&str]) {
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{script}: {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{script}: {stderr}");
    for w in words {
        assert!(stderr.contains(w), "{script}: `{stderr}` should say `{w}`");
    }
}

/// Whether the adapter is missing from the output (and that is allowed here).
fn no_gpu(o: &Output) -> bool {
    if o.status.success() || !text(&o.stderr).contains("no GPU adapter") {
        return false;
    }
    assert_ne!(
        std::env::var("AMNAV_REQUIRE_GPU").as_deref(),
        Ok("1"),
        "AMNAV_REQUIRE_GPU=1 but no GPU adapter"
    );
    eprintln!("skipped: no GPU adapter");
    true
}

const MINUTE: Duration = Duration::from_secs(60);
/// What "at once" allows on a loaded 2-core machine: a refusal that takes longer is a hang
/// (the probe's streams ran until memory ran out, or for ever).
const PROMPTLY: Duration = Duration::from_secs(10);

#[test]
fn n1_check_is_refused_before_either_half_when_it_cannot_fit() {
    let tmp = tempfile::tempdir().unwrap();
    let dense12 = format!("{}/worlds/dense12.toml", crate::ROOT);
    // The probe's two: 2,600,000 seeds aborted in the GPU half, 1,500,000 ran the CPU half and
    // then refused. Both are refused before anything runs, counting each instance once.
    for seeds in ["2600000", "1500000"] {
        let script = format!(
            "ulimit -v 2000000; exec \"$A\" check --world {dense12} --preset default --seeds {seeds} --trials 1 --set max_decisions=1"
        );
        let (o, _) = sh_in(tmp.path(), &script, MINUTE);
        assert_refused(
            &o,
            &script,
            &[
                &format!("a check of {seeds} instances x 1 trial"),
                "needs about",
                "GB available",
            ],
        );
    }
    // What passes the estimate runs to the end under the same limit: it holds what it says.
    let script = format!(
        "ulimit -v 2000000; exec \"$A\" check --world {dense12} --preset default --seeds 200000 --trials 1 --set max_decisions=1"
    );
    let (o, _) = sh_in(tmp.path(), &script, 5 * MINUTE);
    if no_gpu(&o) {
        return;
    }
    assert!(o.status.success(), "{script}: {}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("identical: 200000 instances, 200000 trials"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn n2_a_sweep_holds_one_part_at_a_time_and_its_estimate_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    // The probe's sweep: estimated 0.5 GB, it held 2.5 GB (every row of the part as strings)
    // and aborted under 2 GB, leaving a folder that said `writing`.
    let script = "ulimit -v 2000000; exec \"$A\" sweep --world sparse6 --seeds 2000000 --trials 1 --set max_decisions=1 --out s";
    let (o, _) = sh_in(tmp.path(), script, 5 * MINUTE);
    assert!(o.status.success(), "{script}: {}", text(&o.stderr));
    let trials = std::fs::read(tmp.path().join("s/trials.csv")).unwrap();
    assert_eq!(trials.iter().filter(|&&b| b == b'\n').count(), 2_000_001);
    let manifest = std::fs::read_to_string(tmp.path().join("s/manifest.json")).unwrap();
    assert!(manifest.contains("\"state\": \"complete\""), "{manifest}");
    // Ten times that in one cell does not fit: refused before the folder is made.
    let script = "ulimit -v 2000000; exec \"$A\" sweep --world sparse6 --seeds 20000000 --trials 1 --set max_decisions=1 --out big";
    let (o, _) = sh_in(tmp.path(), script, MINUTE);
    assert_refused(
        &o,
        script,
        &[
            "a sweep of 1 cell whose parts hold 20000000 instances x 1 trial each needs about",
            "GB available: sweep fewer seeds or trials per cell\n",
        ],
    );
    assert!(!tmp.path().join("big").exists());
}

#[test]
fn n3_a_stream_is_read_to_the_limit_and_no_further() {
    let tmp = tempfile::tempdir().unwrap();
    let limit = "more than the 1048576 bytes an input file may hold";
    for script in [
        "exec \"$A\" world check /dev/zero",
        "exec \"$A\" world check /dev/urandom",
        "exec \"$A\" run --world /dev/zero --seeds 1 --out r",
        "exec \"$A\" sweep --world /dev/urandom --seeds 1 --out s",
    ] {
        let (o, took) = sh_in(tmp.path(), script, PROMPTLY);
        assert_refused(&o, script, &[limit]);
        eprintln!("{script}: refused in {took:?}");
    }
    // A FIFO fed without end, and one nobody writes to: neither waits.
    let fifo = tmp.path().join("fifo");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let feeder = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            let Ok(mut f) = std::fs::OpenOptions::new().write(true).open(&fifo) else {
                return;
            };
            let block = vec![b'#'; 1 << 16];
            while f.write_all(&block).is_ok() {}
        })
    };
    // The feeder opens the FIFO first, so that amnav finds a writer there.
    std::thread::sleep(Duration::from_millis(200));
    let script = "exec \"$A\" world check fifo";
    let (o, _) = sh_in(tmp.path(), script, PROMPTLY);
    assert_refused(&o, script, &[limit]);
    feeder.join().unwrap();
    let (o, _) = sh_in(tmp.path(), script, PROMPTLY);
    assert_refused(&o, script, &["fifo", "the stream held nothing"]);
    // A stream that ends in time is read as a file is: a world through a pipe.
    let sparse6 = format!("{}/worlds/sparse6.toml", crate::ROOT);
    let script = format!("cat {sparse6} | \"$A\" world check /dev/stdin");
    let (o, _) = sh_in(tmp.path(), &script, MINUTE);
    assert!(o.status.success(), "{script}: {}", text(&o.stderr));
}

#[test]
fn a_closed_stdout_is_an_error_and_never_a_file() {
    let tmp = tempfile::tempdir().unwrap();
    for script in [
        "exec \"$A\" world check sparse6 >&-",
        "exec \"$A\" run --world sparse6 --seeds 2 --trials 1 --backend cpu --out r >&-",
    ] {
        let (o, _) = sh_in(tmp.path(), script, MINUTE);
        let stderr = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{script}: {stderr}");
        let last = stderr.trim_end().lines().last().unwrap_or_default();
        assert!(
            last.contains("cannot write to stdout: it is closed"),
            "{script}: {stderr}"
        );
    }
    // A stdout sent to /dev/null is not a closed one, written to alone or opened to read and
    // write as well (Python's subprocess.DEVNULL, Rust's Stdio::null).
    let (o, _) = sh_in(
        tmp.path(),
        "exec \"$A\" world check sparse6 >/dev/null",
        MINUTE,
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (o, _) = sh_in(
        tmp.path(),
        "exec \"$A\" world check sparse6 1<>/dev/null",
        MINUTE,
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    // The run's files hold their own bytes, none of the table (which a file opened as the
    // missing stdout's number would have caught).
    for name in ["trials.csv", "summary.json", "manifest.json"] {
        let bytes = text(&std::fs::read(tmp.path().join("r").join(name)).unwrap());
        assert!(
            !bytes.contains("decisions median") && !bytes.contains("improvement:"),
            "{name}: {bytes}"
        );
    }
}

/// A command line's words.
fn words(line: &str) -> Vec<&str> {
    line.split_whitespace().collect()
}

/// `args` in `dir`, with no shell.
fn amnav_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_amnav"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// `args` in `dir` is refused in one line that says each of `words`, with exit code 2.
fn refused(dir: &Path, args: &[&str], words: &[&str]) {
    assert_refused(&amnav_in(dir, args), &args.join(" "), words);
}

#[test]
fn world_check_and_bench_take_a_shipped_name_as_run_does() {
    let tmp = tempfile::tempdir().unwrap();
    let o = amnav_in(tmp.path(), &words("world check sparse6"));
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).starts_with("ok: sparse6: 10 x 10 m, 6 obstacles"));
    let o = amnav_in(
        tmp.path(),
        &words("bench --world sparse6 --instances 10 --max-decisions 10 --backend cpu"),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("\nsparse6                6         10"),
        "{}",
        text(&o.stdout)
    );
    // A file of that name in the folder is the file, as for run.
    std::fs::write(tmp.path().join("sparse6"), "not a world").unwrap();
    refused(tmp.path(), &words("world check sparse6"), &["sparse6:1"]);
}

#[test]
fn input_errors_say_what_is_wrong_where() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    // W6: a broken file without `family` is reported for its TOML, not as "a world file".
    std::fs::write(t.join("bad.toml"), "name = \"x\"\narena = [10, 10\n").unwrap();
    refused(
        t,
        &words("run --world bad.toml --worlds 0..3 --seeds 1"),
        &["bad.toml:2: unclosed array"],
    );
    // W8: a curriculum of more than 100 trials is refused before a world is drawn.
    let forest = format!("{}/worlds/families/forest.toml", crate::ROOT);
    refused(
        t,
        &[
            "run",
            "--world",
            &forest,
            "--train-worlds",
            "0..100",
            "--worlds",
            "100..101",
            "--seeds",
            "2",
        ],
        &["100 training worlds and 1 trial in each held-out world make 101 trials, more than 100"],
    );
    // A sweep's missing world keeps the OS's reason; a cell is named only where there is a grid.
    refused(
        t,
        &words("sweep --world missing.toml --seeds 2 --out s"),
        &["cannot read missing.toml: No such file or directory"],
    );
    refused(
        t,
        &words("sweep --world missing.toml --grid eta=0.1,0.2 --seeds 2 --out s"),
        &["cell 0 (eta=0.1): cannot read missing.toml: No such file or directory"],
    );
    let o = amnav_in(t, &words("sweep --world missing.toml --seeds 2 --out s"));
    assert!(!text(&o.stderr).contains("cell 0"), "{}", text(&o.stderr));
    // Grid values one ulp apart are one setting in fixed point.
    refused(
        t,
        &words("sweep --world sparse6 --grid eta=0.1,0.10000000000000002 --seeds 2 --out s"),
        &["cell 0 (eta=0.1) and cell 1 (eta=0.10000000000000002) are the same setting once in the engine's fixed point"],
    );
    // Pictures' size without pictures.
    refused(
        t,
        &words("run --world sparse6 --image-size 300 --seeds 1 --out r"),
        &["<--render|--animate>"],
    );
    refused(
        t,
        &words("sweep --world sparse6 --image-size 300 --seeds 1 --out s"),
        &["--render"],
    );
    // A GPU API of another system is said so by bench too.
    refused(
        t,
        &words("bench --backend gpu --gpu-api metal --instances 10"),
        &["no GPU adapter was found through --gpu-api metal (Metal is macOS's): give --gpu-api auto"],
    );
    assert!(!t.join("s").exists() && !t.join("r").exists());
}

#[test]
fn a_name_with_a_control_character_or_none_is_refused_where_it_is_set() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let forest =
        std::fs::read_to_string(format!("{}/worlds/families/forest.toml", crate::ROOT)).unwrap();
    let line = forest
        .lines()
        .position(|l| l.starts_with("family"))
        .unwrap()
        + 1;
    for (name, why) in [
        ("\u{1b}[31mred", "holds the control character U+001B"),
        ("two\nlines", "holds the control character U+000A"),
        ("", "`family` is empty"),
    ] {
        let text = forest.replace(
            "family = \"forest\"",
            &format!("family = {}", toml::Value::String(name.into())),
        );
        std::fs::write(t.join("f.toml"), text).unwrap();
        refused(
            t,
            &words("world check f.toml --worlds 0..2"),
            &[&format!("f.toml:{line}: "), why],
        );
    }
    let sparse6 = std::fs::read_to_string(format!("{}/worlds/sparse6.toml", crate::ROOT)).unwrap();
    let line = sparse6.lines().position(|l| l.starts_with("name")).unwrap() + 1;
    let bell = sparse6.replace("name = \"sparse6\"", "name = \"bell\\u0007\"");
    std::fs::write(t.join("w.toml"), bell).unwrap();
    refused(
        t,
        &words("world check w.toml"),
        &[&format!(
            "w.toml:{line}: `name` holds the control character U+0007"
        )],
    );
}

#[test]
fn one_of_anything_is_said_in_the_singular() {
    let tmp = tempfile::tempdir().unwrap();
    let o = amnav_in(
        tmp.path(),
        &words("run --world sparse6 --seeds 1 --trials 1 --backend cpu --out r"),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout)
            .starts_with("amnav run on sparse6, preset default, 1 seed, 1 trial (trials=1)"),
        "{}",
        text(&o.stdout)
    );
    let o = amnav_in(
        tmp.path(),
        &words("sweep --world sparse6 --seeds 1 --trials 1 --out s"),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).starts_with("amnav sweep: 1 cell x 1 seed"),
        "{}",
        text(&o.stdout)
    );
    // A damaged file is said in words that read.
    let trials = tmp.path().join("r/trials.csv");
    let mut bytes = std::fs::read(&trials).unwrap();
    let last = bytes.len() - 2;
    bytes[last] ^= 1;
    std::fs::write(&trials, bytes).unwrap();
    let o = amnav_in(tmp.path(), &words("render r --image-size 200"));
    assert!(
        text(&o.stderr).contains(
            "trials.csv holds other bytes than the manifest records (its content hash differs)"
        ),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn render_says_a_sweep_stopped_after_its_cells_needs_only_a_rerun() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let args = [
        "sweep",
        "--world",
        "sparse6",
        "--grid",
        "eta=0.1,0.2,0.3",
        "--seeds",
        "2",
        "--trials",
        "1",
        "--backend",
        "cpu",
        "--chunk",
        "2",
        "--out",
        "s",
    ];
    // Held after its third (last) part is recorded, and killed there: before the assembly.
    let mut child = Command::new(env!("CARGO_BIN_EXE_amnav"))
        .args(args)
        .current_dir(t)
        .env("AMNAV_TEST_HOLD", "part:3")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = child.stderr.take().unwrap();
    let mut seen = Vec::new();
    let mut buf = [0u8; 256];
    while !text(&seen).contains("holding at part 3") {
        use std::io::Read;
        let n = stderr.read(&mut buf).unwrap();
        assert!(n > 0, "{}", text(&seen));
        seen.extend_from_slice(&buf[..n]);
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let o = amnav_in(t, &words("render s --image-size 200"));
    assert!(
        text(&o.stderr).contains("the sweep was stopped after its 3 cells were done, before cells.csv was written: rerun it to finish"),
        "{}",
        text(&o.stderr)
    );
}
