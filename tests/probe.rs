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
        &["a sweep of 1 cell whose parts hold 20000000 instances x 1 trial each needs about", "GB available"],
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
        let (o, took) = sh_in(tmp.path(), script, MINUTE);
        assert_refused(&o, script, &[limit]);
        eprintln!("{script}: refused in {took:?}");
    }
    // A FIFO fed without end, and one nobody writes to: neither waits.
    let fifo = tmp.path().join("fifo");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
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
    let (o, _) = sh_in(tmp.path(), script, MINUTE);
    assert_refused(&o, script, &[limit]);
    feeder.join().unwrap();
    let (o, _) = sh_in(tmp.path(), script, MINUTE);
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
        assert!(last.contains("cannot write to stdout: it is closed"), "{script}: {stderr}");
    }
    // A stdout sent to /dev/null is not a closed one.
    let (o, _) = sh_in(tmp.path(), "exec \"$A\" world check sparse6 >/dev/null", MINUTE);
    assert!(o.status.success(), "{}", text(&o.stderr));
    // The run's files hold their own bytes, none of the table (which a file opened as the
    // missing stdout's number would have caught).
    for name in ["trials.csv", "summary.json", "manifest.json"] {
        let bytes = text(&std::fs::read(tmp.path().join("r").join(name)).unwrap());
        assert!(!bytes.contains("decisions median") && !bytes.contains("improvement:"), "{name}: {bytes}");
    }
}
