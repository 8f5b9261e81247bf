//! What a hostile but fair user tries: names that look like paths, files edited between two
//! runs, a full stderr, a memory limit, Ctrl-C. Each bug of that probe has its test here, named
//! after it (B1 to B8; B9 is the Python package's, in `python/tests/test_hostile.py`).

use proptest::prelude::*;
use std::collections::BTreeSet;
use std::path::Path;
use std::process::{Command, Output, Stdio};

const FOREST: &str = include_str!("../worlds/families/forest.toml");
const SPARSE6: &str = include_str!("../worlds/sparse6.toml");

fn amnav_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_amnav"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn ok_in(dir: &Path, args: &[&str]) -> Output {
    let o = amnav_in(dir, args);
    assert!(o.status.success(), "{args:?}: {}", text(&o.stderr));
    o
}

/// The command is refused in one line that says `words`, with exit code 2 and no panic.
fn refused_in(dir: &Path, args: &[&str], words: &str) {
    let o = amnav_in(dir, args);
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
    assert!(
        stderr.contains(words),
        "{args:?}: `{stderr}` should say `{words}`"
    );
}

/// A TOML string holding `s` exactly.
fn toml_string(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// Every file below `dir`, relative to it with `/` between folders.
fn files_below(dir: &Path) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut folders = vec![(dir.to_path_buf(), String::new())];
    while let Some((folder, prefix)) = folders.pop() {
        for e in std::fs::read_dir(&folder).into_iter().flatten().flatten() {
            let name = format!("{prefix}{}", e.file_name().to_string_lossy());
            if e.file_type().unwrap().is_dir() {
                folders.push((e.path(), format!("{name}/")));
            } else {
                out.insert(name);
            }
        }
    }
    out
}

fn manifest(dir: &Path) -> Option<serde_json::Value> {
    let text = std::fs::read_to_string(dir.join("manifest.json")).ok()?;
    Some(serde_json::from_str(&text).unwrap())
}

/// A folder that says `complete` holds every file its manifest lists, with the listed bytes.
fn assert_honest(dir: &Path, at: &str) {
    let Some(m) = manifest(dir) else { return };
    if m["state"] != "complete" {
        return;
    }
    for (name, entry) in m["files"].as_object().unwrap() {
        let bytes = std::fs::read(dir.join(name))
            .unwrap_or_else(|_| panic!("{at}: complete, but its {name} is missing"));
        let hash = format!("{:016x}", xxhash_rust::xxh3::xxh3_64(&bytes));
        assert_eq!(
            entry["xxh3"].as_str(),
            Some(hash.as_str()),
            "{at}: complete, but its {name} differs"
        );
    }
}

/// A run in `sandbox/out` whose family or world file holds a hostile name: whether it runs or
/// is refused, every file it writes lies under `out` and is in its manifest, and nothing else
/// in the sandbox changes.
fn run_with_names(family_name: &str, world_name: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let sandbox = tmp.path();
    std::fs::create_dir(sandbox.join("outside")).unwrap();
    std::fs::write(sandbox.join("outside/precious-0.toml"), "precious").unwrap();
    let family = FOREST.replace(
        "family = \"forest\"",
        &format!("family = {}", toml_string(family_name)),
    );
    std::fs::write(sandbox.join("family.toml"), family).unwrap();
    let world = format!("name = {}\n{SPARSE6}", toml_string(world_name));
    std::fs::write(sandbox.join("world.toml"), world).unwrap();
    let before = files_below(sandbox);
    for (input, extra) in [
        ("family.toml", &["--worlds", "0..3"][..]),
        ("world.toml", &["--animate", "--frame-size", "160"][..]),
    ] {
        let mut args = vec![
            "run", "--world", input, "--seeds", "2", "--trials", "1", "--set",
        ];
        args.extend([
            "max_decisions=300",
            "--render",
            "--image-size",
            "200",
            "--backend",
            "cpu",
            "--out",
            "out",
        ]);
        args.extend(extra);
        let o = amnav_in(sandbox, &args);
        let stderr = text(&o.stderr);
        assert!(!stderr.contains("panicked"), "{stderr}");
        let out = sandbox.join("out");
        let after = files_below(sandbox);
        let new: Vec<&String> = after.difference(&before).collect();
        assert!(
            new.iter().all(|f| f.starts_with("out/")),
            "{family_name:?}/{world_name:?}: wrote {new:?}"
        );
        assert_eq!(
            std::fs::read(sandbox.join("outside/precious-0.toml")).unwrap(),
            b"precious"
        );
        match o.status.code() {
            Some(0) => {
                let m = manifest(&out).unwrap();
                assert_eq!(m["state"], "complete");
                let listed: BTreeSet<String> =
                    m["files"].as_object().unwrap().keys().cloned().collect();
                for f in files_below(&out) {
                    assert!(
                        listed.contains(&f) || f == "manifest.json" || f == ".amnav.lock",
                        "{family_name:?}/{world_name:?}: {f} is not in the manifest"
                    );
                }
                assert_honest(&out, input);
            }
            Some(2) => assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}"),
            code => panic!("{input}: exit {code:?}: {stderr}"),
        }
        std::fs::remove_dir_all(&out).ok();
    }
}

#[test]
fn b1_a_familys_name_is_never_written_as_a_path() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let victim = dir.join("victim");
    std::fs::write(dir.join("victim-0.toml"), "precious").unwrap();
    let evil = FOREST.replace(
        "family = \"forest\"",
        &format!("family = {}", toml_string(victim.to_str().unwrap())),
    );
    std::fs::write(dir.join("evil.toml"), evil).unwrap();
    let args = [
        "run",
        "--world",
        "evil.toml",
        "--worlds",
        "0..2",
        "--seeds",
        "2",
        "--trials",
        "1",
        "--render",
        "--image-size",
        "200",
        "--backend",
        "cpu",
        "--out",
        "rabs",
    ];
    ok_in(dir, &args);
    assert_eq!(
        std::fs::read(dir.join("victim-0.toml")).unwrap(),
        b"precious"
    );
    let kept: Vec<String> = files_below(&dir.join("rabs"))
        .into_iter()
        .filter(|f| f.starts_with("worlds/"))
        .collect();
    assert_eq!(kept, ["worlds/world-0.toml", "worlds/world-1.toml"]);
    // A plain name is kept as it is; render redraws the contact sheet from those files.
    std::fs::write(dir.join("forest.toml"), FOREST).unwrap();
    let plain = args.map(|a| match a {
        "evil.toml" => "forest.toml",
        "rabs" => "plain",
        a => a,
    });
    ok_in(dir, &plain);
    assert!(dir.join("plain/worlds/forest-1.toml").exists());
    let o = ok_in(dir, &["render", "plain", "--image-size", "200"]);
    assert!(text(&o.stderr).is_empty(), "{}", text(&o.stderr));
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 12,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Separators, `..`, NUL, Unicode, the empty name and 5,000 characters, in the two fields
    /// of world and family files that name a world.
    #[test]
    fn names_from_input_files_never_leave_the_output_folder(
        family_name in prop_oneof![
            Just(String::new()),
            Just("../../outside/precious".to_string()),
            Just("x".repeat(5000)),
            Just("a\u{0}b".to_string()),
            "[a-z./\\\\\u{e9}\u{4e16}\u{0}-]{0,40}",
        ],
        world_name in prop_oneof![
            Just(String::new()),
            Just("../outside/precious-0".to_string()),
            Just("/".to_string()),
            "[a-z./\\\\\u{e9}\u{0}-]{0,40}",
        ],
    ) {
        run_with_names(&family_name, &world_name);
    }
}

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

/// A sweep over worlds 0..20 of `family` (a file in `dir`), two cells, a part each.
fn family_sweep(dir: &Path, family: &str, out: &str) -> Vec<String> {
    strings(&[
        "sweep",
        "--world",
        family,
        "--worlds",
        "0..20",
        "--grid",
        "eta=0.1,0.2",
        "--seeds",
        "1",
        "--trials",
        "1",
        "--set",
        "max_decisions=300",
        "--chunk",
        "20",
        "--backend",
        "cpu",
        "--out",
    ])
    .into_iter()
    .chain([dir.join(out).display().to_string()])
    .collect()
}

#[test]
fn b2_a_sweep_knows_every_world_it_draws() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let fam = dir.join("famC.toml");
    std::fs::write(&fam, FOREST).unwrap();
    let fam = fam.display().to_string();
    // Killed after its first part; the family is edited; the rerun is another definition.
    let child = crate::folders::hold(&family_sweep(dir, &fam, "fc1"), "part:1").unwrap();
    crate::folders::kill(child);
    std::fs::write(
        dir.join("famC.toml"),
        FOREST.replace("gap = 0.35", "gap = 0.3"),
    )
    .unwrap();
    let args = family_sweep(dir, &fam, "fc1");
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    refused_in(dir, &args, "holds an amnav sweep of another definition");
    // Two families, each recorded with its own worlds' fingerprint.
    std::fs::write(
        dir.join("famD.toml"),
        FOREST.replace("family = \"forest\"", "family = \"forestD\""),
    )
    .unwrap();
    let mut both = family_sweep(dir, &fam, "both");
    both.splice(3..3, ["--world".to_string(), "famD.toml".to_string()]);
    let both: Vec<&str> = both.iter().map(String::as_str).collect();
    ok_in(dir, &both);
    let one = |name: &str, out: &str| {
        let args = family_sweep(dir, name, out);
        ok_in(dir, &args.iter().map(String::as_str).collect::<Vec<_>>());
        manifest(&dir.join(out)).unwrap()["definition"]["worlds"][0].clone()
    };
    let worlds = manifest(&dir.join("both")).unwrap()["definition"]["worlds"].clone();
    assert_eq!(worlds[0], one("famC.toml", "c"));
    assert_eq!(worlds[1], one("famD.toml", "d"));
    assert_ne!(worlds[0]["fingerprint"], worlds[1]["fingerprint"]);
    // The same sweep from another folder, its family named by another path, resumes.
    let sub = dir.join("sub");
    std::fs::create_dir(&sub).unwrap();
    let again = family_sweep(&sub, "../famC.toml", "../c");
    let o = ok_in(&sub, &again.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(
        text(&o.stdout).contains("0 parts, 0 GPU dispatches, 2 cells done before"),
        "{}",
        text(&o.stdout)
    );
}

/// Runs `args` killed at each write it reaches (`rename`, `move` and `remove`, the 1st, 2nd,
/// ... time), each time in a fresh copy of `start` made by `prepare`; after each kill the
/// folder must be honest, and the rerun must give `expected`'s bytes of `names`.
fn kill_everywhere(
    prepare: impl Fn(&Path),
    args: impl Fn(&Path) -> Vec<String>,
    names: &[&str],
    expected: &Path,
    tmp: &Path,
) -> usize {
    std::fs::create_dir_all(tmp).unwrap();
    let mut kills = 0;
    for point in ["rename", "move", "remove"] {
        for k in 1..=40 {
            let out = tmp.join(format!("{point}-{k}"));
            prepare(&out);
            let at = format!("{point}:{k}");
            let Some(child) = crate::folders::hold(&args(&out), &at) else {
                break;
            };
            crate::folders::kill(child);
            assert_honest(&out, &at);
            let again = args(&out);
            ok_in(tmp, &again.iter().map(String::as_str).collect::<Vec<_>>());
            assert_honest(&out, &at);
            for n in names {
                assert!(
                    std::fs::read(out.join(n)).ok() == std::fs::read(expected.join(n)).ok(),
                    "{at}: {n} differs after the rerun"
                );
            }
            kills += 1;
        }
    }
    kills
}

fn copy_dir(from: &Path, to: &Path) {
    let ok = Command::new("cp")
        .arg("-a")
        .arg(from)
        .arg(to)
        .status()
        .unwrap();
    assert!(ok.success());
}

fn sweep_into(out: &Path, grid: &str) -> Vec<String> {
    crate::folders::sweep_args(out, grid)
}

/// The folder tests' run, with its pictures.
fn run_into(out: &Path, seeds: &str) -> Vec<String> {
    let mut args = crate::folders::run_args(out, seeds);
    args.extend(strings(&["--render", "--image-size", "200"]));
    args
}

#[test]
fn b3_a_rerun_or_a_force_never_leaves_a_complete_folder_with_files_gone() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let ok = |args: Vec<String>| ok_in(t, &args.iter().map(String::as_str).collect::<Vec<_>>());
    // The rerun of a finished sweep.
    let finished = t.join("finished");
    ok(sweep_into(&finished, "eta=0.1,0.2"));
    let names = ["cells.csv", "trials.csv"];
    let rerun = kill_everywhere(
        |out| copy_dir(&finished, out),
        |out| sweep_into(out, "eta=0.1,0.2"),
        &names,
        &finished,
        &t.join("rerun"),
    );
    // --force of another grid onto a finished sweep.
    let other = t.join("other");
    ok(sweep_into(&other, "eta=0.3"));
    let forced_sweep = kill_everywhere(
        |out| copy_dir(&finished, out),
        |out| with_force(sweep_into(out, "eta=0.3")),
        &names,
        &other,
        &t.join("force-sweep"),
    );
    // --force of another run onto a finished run: until the new files are in, the old run
    // stays as it was.
    let old = t.join("old");
    ok(run_into(&old, "4"));
    let new = t.join("new");
    ok(run_into(&new, "5"));
    let forced_run = kill_everywhere(
        |out| copy_dir(&old, out),
        |out| with_force(run_into(out, "5")),
        &[
            "trials.csv",
            "world.toml",
            "traces/instance_000004.csv",
            "paths.png",
        ],
        &new,
        &t.join("force-run"),
    );
    // The rerun: its first manifest, the run's, trials.csv, cells.csv and the last manifest.
    assert_eq!(rerun, 5);
    // --force of a sweep: the old manifest says `writing`, 2 x 2 parts and the manifest go,
    // then the new sweep's 7 writes (1 + 2 x 3 for its part, 3 to assemble).
    assert!(forced_sweep >= 12, "{forced_sweep}");
    // --force of a run: its staged files move in after the old ones are removed.
    assert!(forced_run >= 20, "{forced_run}");
}

fn with_force(mut args: Vec<String>) -> Vec<String> {
    args.push("--force".into());
    args
}

#[test]
fn b4_merge_refuses_to_write_into_one_of_its_shards() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    for i in 0..2 {
        let mut args = sweep_into(&t.join("sh"), "eta=0.1,0.2");
        args.extend(["--shard".into(), format!("{i}/2")]);
        ok_in(t, &args.iter().map(String::as_str).collect::<Vec<_>>());
    }
    let before = files_below(&t.join("sh"));
    for out in ["sh/shard-0-of-2", "sh/shard-1-of-2/inner"] {
        let args = [
            "merge",
            "sh/shard-0-of-2",
            "sh/shard-1-of-2",
            "--out",
            out,
            "--force",
        ];
        // It answers at once: a merge that waited on its own lock would never end.
        let mut child = Command::new(env!("CARGO_BIN_EXE_amnav"))
            .args(args)
            .current_dir(t)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if std::time::Instant::now() > deadline {
                child.kill().unwrap();
                panic!("merge into {out} waits on its own lock");
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        };
        let mut stderr = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
        assert_eq!(status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("shard folder sh/shard-"), "{stderr}");
    }
    assert_eq!(
        files_below(&t.join("sh")),
        before,
        "the shards are as they were"
    );
    ok_in(
        t,
        &["merge", "sh/shard-0-of-2", "sh/shard-1-of-2", "--out", "sh"],
    );
}

/// One failing invocation of every command, and the two that write folders run whole.
fn every_command() -> Vec<(Vec<&'static str>, i32)> {
    vec![
        (vec!["run", "--world", "nowhere.toml"], 2),
        (
            vec![
                "run",
                "--world",
                "sparse6",
                "--seeds",
                "3",
                "--trials",
                "1",
                "--backend",
                "cpu",
                "--out",
                "r",
            ],
            0,
        ),
        (vec!["check", "--world", "nowhere.toml"], 2),
        (vec!["bench", "--instances", "0"], 2),
        (vec!["sweep", "--world", "nowhere.toml"], 2),
        (
            vec![
                "sweep",
                "--world",
                "sparse6",
                "--seeds",
                "2",
                "--trials",
                "1",
                "--backend",
                "cpu",
                "--out",
                "s",
            ],
            0,
        ),
        (vec!["merge", "nowhere", "--out", "m"], 2),
        (vec!["render", "nowhere"], 2),
        (vec!["paper", "--seeds", "0"], 2),
        (vec!["world", "check", "nowhere.toml"], 2),
        (vec!["run", "--bogus"], 2),
        (vec!["--help"], 0),
    ]
}

#[test]
fn b5_a_full_stderr_never_panics() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    for (args, code) in every_command() {
        let o = Command::new(env!("CARGO_BIN_EXE_amnav"))
            .args(&args)
            .current_dir(t)
            .stdout(Stdio::null())
            .stderr(std::fs::File::create("/dev/full").unwrap())
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(code),
            "{args:?} with stderr /dev/full"
        );
    }
    // What wrote folders wrote them whole: only the progress lines were lost.
    for dir in ["r", "s"] {
        assert_eq!(
            manifest(&t.join(dir)).unwrap()["state"],
            "complete",
            "{dir}"
        );
        assert_honest(&t.join(dir), dir);
    }
    // A full stdout is an error, --help and --version's too.
    let sparse6 = format!("{}/worlds/sparse6.toml", crate::ROOT);
    for args in [
        &["--help"][..],
        &["--version"],
        &["world", "check", &sparse6],
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_amnav"))
            .args(args)
            .current_dir(t)
            .stdout(std::fs::File::create("/dev/full").unwrap())
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?} with stdout /dev/full");
        assert!(
            text(&o.stderr).contains("cannot write to stdout"),
            "{}",
            text(&o.stderr)
        );
    }
}

/// `args` under an address-space limit of 3 GB.
fn limited(t: &Path, args: &str) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v 3000000 && exec \"$0\" {args}"))
        .arg(env!("CARGO_BIN_EXE_amnav"))
        .current_dir(t)
        .output()
        .unwrap()
}

#[test]
fn b6_bench_check_and_sweep_refuse_what_does_not_fit_before_allocating_it() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    for args in [
        "bench --backend cpu --instances 100000000 --max-decisions 10",
        "check --world dense12 --seeds 5000000 --trials 1 --set max_decisions=1",
        "sweep --world sparse6 --seeds 100000000 --trials 1 --backend cpu --out big",
        "run --world sparse6 --seeds 4000000000 --trials 1 --backend cpu --out huge",
        "run --world worlds/families/forest.toml --train-worlds 0..50 --worlds 50..1000050 --seeds 4000 --out cur",
    ] {
        let args = args.replace("worlds/", &format!("{}/worlds/", crate::ROOT));
        let o = limited(t, &args);
        let stderr = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args}: {stderr}");
        assert!(stderr.contains("needs about") && stderr.contains("GB available"), "{args}: {stderr}");
    }
    let o = limited(
        t,
        "sweep --world sparse6 --grid eta=0.001:2.002:0.001 --grid sensor_range=0.1:1.1:0.001 --out grid",
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr)
            .contains("2002 eta x 1001 sensor_range makes 2004002 cells, more than 1000000"),
        "{}",
        text(&o.stderr)
    );
    assert!(files_below(t).is_empty(), "{:?}", files_below(t));
}

fn curriculum(extra: &[&str]) -> Vec<String> {
    let family = format!("{}/worlds/families/forest.toml", crate::ROOT);
    let mut args = strings(&[
        "run",
        "--world",
        &family,
        "--train-worlds",
        "0..4",
        "--worlds",
        "10..12",
        "--seeds",
        "3",
        "--set",
        "max_decisions=2000",
        "--backend",
        "cpu",
    ]);
    args.extend(strings(extra));
    args
}

#[test]
fn b7_a_curriculum_takes_its_held_out_trials_from_set_as_from_trials() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    for (out, extra) in [("set", ["--set", "trials=2"]), ("flag", ["--trials", "2"])] {
        let mut args = curriculum(&extra);
        args.extend(strings(&["--out", out]));
        ok_in(t, &args.iter().map(String::as_str).collect::<Vec<_>>());
    }
    let set = std::fs::read_to_string(t.join("set/trials.csv")).unwrap();
    assert_eq!(
        set,
        std::fs::read_to_string(t.join("flag/trials.csv")).unwrap()
    );
    // Two held-out trials in each of 2 worlds x 3 seeds, after 4 x 3 training rows.
    assert_eq!(set.lines().count(), 1 + 4 * 3 + 2 * 3 * 2, "{set}");
}

#[test]
fn b8_a_curriculum_refuses_pictures_and_traces_in_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    for extra in [&["--render"][..], &["--animate"], &["--trace", "2"]] {
        let mut args = curriculum(extra);
        args.extend(strings(&["--out", "c"]));
        refused_in(
            t,
            &args.iter().map(String::as_str).collect::<Vec<_>>(),
            &format!("{}: a curriculum writes trials.csv alone", extra[0]),
        );
        assert!(!t.join("c").exists());
    }
    for extra in [
        &["--robots", "2"][..],
        &["--arrived", "leave"],
        &["--shared-memory"],
    ] {
        let mut args = curriculum(extra);
        args.extend(strings(&["--out", "c"]));
        refused_in(
            t,
            &args.iter().map(String::as_str).collect::<Vec<_>>(),
            &format!("{}: a curriculum runs one robot a world", extra[0]),
        );
        assert!(!t.join("c").exists());
    }
    // A family whose file draws several robots a world is refused as plainly.
    let swarm =
        std::fs::read_to_string(format!("{}/worlds/families/swarm.toml", crate::ROOT)).unwrap();
    std::fs::write(t.join("pairs.toml"), format!("{swarm}robots = 2\n")).unwrap();
    let mut args = curriculum(&["--out", "c"]);
    args[2] = t.join("pairs.toml").display().to_string();
    refused_in(
        t,
        &args.iter().map(String::as_str).collect::<Vec<_>>(),
        "holds 2 robots: a curriculum carries one robot's memory from world to world",
    );
    assert!(!t.join("c").exists());
}

#[test]
fn run_stops_on_ctrl_c_within_its_part_with_130() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let dense12 = format!("{}/worlds/dense12.toml", crate::ROOT);
    let (code, rest) = crate::cli::ctrl_c(
        &[
            "run",
            "--world",
            &dense12,
            "--seeds",
            "100000",
            "--trials",
            "3",
            "--backend",
            "cpu",
            "--out",
            "r",
        ],
        tmp.path(),
    );
    assert_eq!(code, Some(130), "{rest:?}");
    assert!(
        rest.iter()
            .any(|l| l.contains("stopped before the batch finished; nothing was written")),
        "{rest:?}"
    );
    assert!(!out.exists(), "a new folder it made is gone");
}

#[test]
fn run_takes_a_shipped_worlds_name_as_sweep_does() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let args = ["--seeds", "3", "--trials", "1", "--backend", "cpu", "--out"];
    let mut by_name = vec!["run", "--world", "sparse6"];
    by_name.extend(args);
    by_name.push("name");
    ok_in(t, &by_name);
    let file = format!("{}/worlds/sparse6.toml", crate::ROOT);
    let mut by_file = vec!["run", "--world", &file];
    by_file.extend(args);
    by_file.push("file");
    ok_in(t, &by_file);
    for f in ["trials.csv", "world.toml"] {
        assert_eq!(
            std::fs::read(t.join("name").join(f)).unwrap(),
            std::fs::read(t.join("file").join(f)).unwrap(),
            "{f}"
        );
    }
}

/// A run folder with its pictures, to damage.
fn pictured_run(t: &Path, out: &str) -> std::path::PathBuf {
    let args = run_into(&t.join(out), "4");
    ok_in(t, &args.iter().map(String::as_str).collect::<Vec<_>>());
    t.join(out)
}

#[test]
fn render_draws_from_what_the_manifest_vouches_for_only() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    // A manifest edited to list nothing vouches for nothing.
    let run = pictured_run(t, "emptied");
    let path = run.join("manifest.json");
    let mut m = manifest(&run).unwrap();
    m["files"] = serde_json::json!({});
    std::fs::write(&path, serde_json::to_string_pretty(&m).unwrap()).unwrap();
    refused_in(
        t,
        &["render", "emptied", "--image-size", "200"],
        "summary.json is not listed in manifest.json: nothing vouches for it",
    );
    // A damaged trials.csv: the trajectory's reason is the damage, not "no instance".
    let run = pictured_run(t, "damaged");
    std::fs::write(run.join("trials.csv"), "instance,trial\n").unwrap();
    let o = ok_in(
        t,
        &["render", "damaged", "--image-size", "200", "--animate"],
    );
    let stderr = text(&o.stderr);
    assert!(
        stderr.contains("trajectory.png not drawn: trials.csv holds"),
        "{stderr}"
    );
    // A curriculum's folder has no picture to draw, and says so.
    let mut args = curriculum(&[]);
    args.extend(strings(&["--out", "cur"]));
    ok_in(t, &args.iter().map(String::as_str).collect::<Vec<_>>());
    refused_in(
        t,
        &["render", "cur"],
        "holds a curriculum, whose trials.csv alone draws no picture",
    );
    refused_in(
        t,
        &["render", "damaged", "--animate", "--swarm", "50"],
        "--swarm: render draws the swarm the run sampled",
    );
}

#[test]
fn messages_name_what_is_wrong() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let root = crate::ROOT;
    std::fs::write(
        t.join("broken.toml"),
        "family = \"f\"\narena = { width = 10.0, height = 10.0\n",
    )
    .unwrap();
    refused_in(
        t,
        &[
            "run",
            "--world",
            "broken.toml",
            "--worlds",
            "0..2",
            "--out",
            "x",
        ],
        "broken.toml:2:",
    );
    let forest = format!("{root}/worlds/families/forest.toml");
    refused_in(
        t,
        &["bench", "--backend", "cpu", "--world", &forest],
        "is a family file: bench measures one world file",
    );
    refused_in(
        t,
        &[
            "bench",
            "--backend",
            "cpu",
            "--instances",
            "10",
            "--max-decisions",
            "100000000",
        ],
        "--max-decisions: parameter `max_decisions`: 100000000 is outside 1 to 10000000",
    );
    refused_in(
        t,
        &[
            "sweep", "--world", "sparse6", "--worlds", "0..5", "--out", "x",
        ],
        "error: --worlds: sparse6 is a shipped world, not a family file",
    );
    std::fs::write(
        t.join("sweep.toml"),
        format!("world = \"{forest}\"\nworlds = \"5..2\"\n"),
    )
    .unwrap();
    refused_in(
        t,
        &["sweep", "sweep.toml", "--out", "x"],
        "sweep.toml: `worlds`: 5..2 is empty",
    );
    for grid in ["eta=0.1,0.10", "eta=0.1,1e-1"] {
        refused_in(
            t,
            &["sweep", "--world", "sparse6", "--grid", grid, "--out", "x"],
            "lists one value twice",
        );
    }
    refused_in(
        t,
        &[
            "world",
            "check",
            &format!("{root}/worlds/sparse6.toml"),
            "--radius",
            "1e308",
        ],
        "--radius: 1e308 is outside 0.01 to 1 m",
    );
    refused_in(
        t,
        &[
            "run",
            "--world",
            "sparse6",
            "--backend",
            "gpu",
            "--gpu-api",
            "metal",
            "--out",
            "x",
        ],
        "through --gpu-api metal (Metal is macOS's): give --gpu-api auto",
    );
    for flag in [
        &["--fps", "30"][..],
        &["--swarm", "10"],
        &["--frame-size", "300"],
    ] {
        let mut args = vec!["run", "--world", "sparse6", "--out", "x"];
        args.extend(flag);
        refused_in(t, &args, "--animate");
    }
    std::fs::write(
        t.join("turned.toml"),
        SPARSE6.replace("heading = 0.0", "heading = 1e30"),
    )
    .unwrap();
    let o = ok_in(t, &["world", "check", "turned.toml"]);
    assert!(
        text(&o.stdout).contains("start (1, 1, 1e30 deg)"),
        "{}",
        text(&o.stdout)
    );
    // A table of one trial says there is no improvement to measure.
    let o = ok_in(
        t,
        &[
            "run",
            "--world",
            "sparse6",
            "--seeds",
            "2",
            "--trials",
            "1",
            "--backend",
            "cpu",
            "--out",
            "one",
        ],
    );
    assert!(text(&o.stdout).contains("improvement: none to measure in one trial"));
    assert!(!t.join("x").exists());
}

#[test]
fn sweep_render_says_complete_once_its_pictures_are_in() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let mut args = sweep_into(&t.join("s"), "eta=0.1,0.2");
    args.extend(strings(&["--render", "--image-size", "200"]));
    // Killed as its pictures move in: not complete, and render finishes it.
    let child = crate::folders::hold(&args, "move:1").unwrap();
    crate::folders::kill(child);
    let m = manifest(&t.join("s")).unwrap();
    assert_eq!(m["state"], "writing");
    ok_in(t, &["render", "s", "--image-size", "200"]);
    let m = manifest(&t.join("s")).unwrap();
    assert_eq!(m["state"], "complete");
    assert!(m["files"].get("cells_success.png").is_some());
    assert_honest(&t.join("s"), "rendered");
}

/// Runs `script` with `sh` as root; false where it cannot (mounting needs root).
fn sh(script: &str) -> bool {
    Command::new("sh")
        .arg("-c")
        .arg(script)
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn merge_reads_shards_on_a_read_only_mount() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    for i in 0..2 {
        let mut args = sweep_into(&t.join("sh"), "eta=0.1,0.2");
        args.extend(["--shard".into(), format!("{i}/2")]);
        ok_in(t, &args.iter().map(String::as_str).collect::<Vec<_>>());
    }
    // One shard without its lock file, as a copy might be.
    std::fs::remove_file(t.join("sh/shard-1-of-2/.amnav.lock")).unwrap();
    std::fs::create_dir(t.join("ro")).unwrap();
    let (sh_dir, ro) = (t.join("sh"), t.join("ro"));
    if !sh(&format!(
        "mount --bind {0} {1} && mount -o remount,ro,bind {1}",
        sh_dir.display(),
        ro.display()
    )) {
        eprintln!("skipped: a read-only bind mount cannot be made here (the test needs root)");
        return;
    }
    let o = amnav_in(
        t,
        &[
            "merge",
            "ro/shard-0-of-2",
            "ro/shard-1-of-2",
            "--out",
            "merged",
        ],
    );
    sh(&format!("umount {}", ro.display()));
    assert!(o.status.success(), "{}", text(&o.stderr));
    ok_in(
        t,
        &["merge", "sh/shard-0-of-2", "sh/shard-1-of-2", "--out", "rw"],
    );
    for f in ["cells.csv", "trials.csv"] {
        assert_eq!(
            std::fs::read(t.join("merged").join(f)).unwrap(),
            std::fs::read(t.join("rw").join(f)).unwrap()
        );
    }
}

#[test]
fn force_onto_a_full_disk_keeps_the_old_run() {
    let tmp = tempfile::tempdir().unwrap();
    let disk = tmp.path().join("disk");
    std::fs::create_dir(&disk).unwrap();
    if !sh(&format!(
        "mount -t tmpfs -o size=2m tmpfs {}",
        disk.display()
    )) {
        eprintln!("skipped: a small tmpfs cannot be mounted here (the test needs root)");
        return;
    }
    let old = disk.join("run");
    let args = run_into(&old, "4");
    ok_in(
        tmp.path(),
        &args.iter().map(String::as_str).collect::<Vec<_>>(),
    );
    let before = files_below(&old);
    let mut fill = 0;
    while std::fs::write(disk.join(format!("filler-{fill}")), [7u8; 4096]).is_ok() {
        fill += 1;
    }
    let args = with_force(run_into(&old, "6"));
    let o = amnav_in(
        tmp.path(),
        &args.iter().map(String::as_str).collect::<Vec<_>>(),
    );
    let stderr = text(&o.stderr);
    let (state, after) = (manifest(&old).unwrap()["state"].clone(), files_below(&old));
    let honest = std::panic::catch_unwind(|| assert_honest(&old, "after the full disk"));
    sh(&format!("umount {}", disk.display()));
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("No space left"), "{stderr}");
    // The old run is as it was: complete, every file in place, nothing staged left.
    assert_eq!(state, "complete");
    assert!(honest.is_ok());
    assert_eq!(after, before);
}

#[test]
fn force_of_another_grid_removes_what_a_full_disk_left_unlisted() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let out = t.join("s");
    let args = sweep_into(&out, "eta=0.1,0.2");
    ok_in(t, &args.iter().map(String::as_str).collect::<Vec<_>>());
    // As a full disk leaves it: cells.csv and trials.csv written, the manifest not.
    let mut m = manifest(&out).unwrap();
    m["state"] = "writing".into();
    for name in ["cells.csv", "trials.csv"] {
        m["files"].as_object_mut().unwrap().remove(name);
    }
    std::fs::write(out.join("manifest.json"), m.to_string()).unwrap();
    // Another grid, forced, killed after its first part: none of the old summaries is there.
    let child =
        crate::folders::hold(&with_force(sweep_into(&out, "eta=0.3,0.4")), "part:1").unwrap();
    crate::folders::kill(child);
    assert!(!out.join("cells.csv").exists() && !out.join("trials.csv").exists());
}

#[test]
fn force_of_a_run_onto_a_sweep_leaves_none_of_the_sweeps_files_or_folders() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let out = t.join("o");
    let sweep = sweep_into(&out, "eta=0.1,0.2");
    ok_in(t, &sweep.iter().map(String::as_str).collect::<Vec<_>>());
    let run = with_force(run_into(&out, "4"));
    ok_in(t, &run.iter().map(String::as_str).collect::<Vec<_>>());
    let fresh = t.join("fresh");
    let run = run_into(&fresh, "4");
    ok_in(t, &run.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(files_below(&out), files_below(&fresh));
    assert!(
        !out.join("cells").exists(),
        "the sweep's cells/ folder is gone"
    );
    assert_honest(&out, "forced");
}

#[test]
fn a_sweeps_pictures_stay_listed_over_a_rerun_and_go_with_a_force() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let out = t.join("s");
    let mut drawn = sweep_into(&out, "eta=0.1,0.2");
    drawn.extend(strings(&["--render", "--image-size", "200"]));
    ok_in(t, &drawn.iter().map(String::as_str).collect::<Vec<_>>());
    // Rerun without --render: the pictures are still the folder's, and verified.
    let again = sweep_into(&out, "eta=0.1,0.2");
    ok_in(t, &again.iter().map(String::as_str).collect::<Vec<_>>());
    let m = manifest(&out).unwrap();
    assert!(m["files"].get("cells_success.png").is_some(), "{m}");
    assert_honest(&out, "rerun");
    // Another grid, forced: nothing of the old sweep stays, its pictures included.
    let other = with_force(sweep_into(&out, "eta=0.3"));
    ok_in(t, &other.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(!out.join("cells_success.png").exists());
    assert!(!out.join("cells_decisions.png").exists());
}
