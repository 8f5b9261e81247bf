//! Guards the `amnav` binary end to end: `run` writes trials.csv, summary.json and traces into
//! a fresh folder; bad input gives one line naming what is wrong, exit code 2, and no folder.

use std::path::Path;
use std::process::{Command, Output};

fn amnav(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_amnav"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

fn world(name: &str) -> String {
    format!("{}/worlds/{name}.toml", crate::ROOT)
}

#[test]
fn run_writes_its_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let o = amnav(
        &[
            "run",
            "--world",
            &world("sparse6"),
            "--seeds",
            "20",
            "--trials",
            "2",
            "--out",
            out.to_str().unwrap(),
            "--trace",
            "2",
            "--backend",
            "cpu",
        ],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("improvement of trial 2 over trial 1"),
        "{stdout}"
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        stderr.lines().count(),
        2,
        "one start line and one end line off a terminal: {stderr}"
    );

    let csv = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert_eq!(
        header,
        "world,instance,seed,trial,outcome,decisions,obstacle_punishments,target_punishments,stall_punishments,rewards,collisions,retreats,path_length_m,final_distance_m,first_punishment_decision,memory_code"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 40);
    assert_eq!(
        (rows[3][0], rows[3][1], rows[3][2], rows[3][3]),
        ("0", "1", "1", "2")
    );
    for r in &rows {
        assert!(r[4] == "reached" || r[4] == "timeout");
        if r[4] == "reached" {
            assert!(
                r[13].parse::<f64>().unwrap() < 0.15,
                "a reached trial ends within target_radius"
            );
        }
    }

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["trials"].as_array().unwrap().len(), 2);
    assert_eq!(summary["trials"][0]["instances"], 20);
    let reached = rows
        .iter()
        .filter(|r| r[3] == "1" && r[4] == "reached")
        .count();
    assert_eq!(summary["trials"][0]["reached"], reached);
    assert_eq!(summary["seeds"]["count"], 20);
    assert_eq!(summary["parameters"]["trials"], 2);
    assert_eq!(summary["parameters"]["memory"], "corrective");
    assert_eq!(summary["world"]["name"], "sparse6");
    assert_eq!(summary["backend"]["name"], "cpu");
    assert!(summary["improvement"]["n"].as_u64().unwrap() <= 20);

    for i in 0..2 {
        let trace =
            std::fs::read_to_string(out.join(format!("traces/instance_{i:06}.csv"))).unwrap();
        let decisions: usize = rows
            .iter()
            .filter(|r| r[1] == i.to_string())
            .map(|r| r[5].parse::<usize>().unwrap())
            .sum();
        assert_eq!(
            trace.lines().count(),
            decisions + 1,
            "a trace row per decision"
        );
    }
    assert!(!out.join("traces/instance_000002.csv").exists());
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.starts_with('.') && name != ".amnav.lock"
        })
        .collect();
    assert!(leftovers.is_empty(), "no temporary files remain");
    // The manifest vouches for every file, and says the folder is complete.
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["kind"], "run");
    assert_eq!(manifest["state"], "complete");
    let files = manifest["files"].as_object().unwrap();
    for name in [
        "summary.json",
        "trials.csv",
        "world.toml",
        "traces/instance_000000.csv",
        "traces/instance_000001.csv",
    ] {
        let bytes = std::fs::read(out.join(name)).unwrap();
        assert_eq!(files[name]["bytes"], bytes.len() as u64, "{name}");
        assert_eq!(
            files[name]["xxh3"],
            format!("{:016x}", xxhash_rust::xxh3::xxh3_64(&bytes)),
            "{name}"
        );
    }
    assert_eq!(files.len(), 5);
}

#[test]
fn the_same_command_writes_the_same_records() {
    let tmp = tempfile::tempdir().unwrap();
    let mut csvs = Vec::new();
    for (name, threads) in [("a", "1"), ("b", "2")] {
        let out = tmp.path().join(name);
        let o = amnav(
            &[
                "run",
                "--world",
                &world("dense12"),
                "--seeds",
                "12",
                "--preset",
                "paper",
                "--set",
                "max_decisions=3000",
                "--threads",
                threads,
                "--backend",
                "cpu",
                "--out",
                out.to_str().unwrap(),
            ],
            tmp.path(),
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        csvs.push(std::fs::read(out.join("trials.csv")).unwrap());
    }
    assert_eq!(csvs[0], csvs[1]);
}

fn assert_refused(args: &[&str], words: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let mut all: Vec<&str> = args.to_vec();
    all.extend(["--out", "never"]);
    let o = amnav(&all, tmp.path());
    assert_eq!(o.status.code(), Some(2), "{args:?}");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
    assert!(stderr.contains(words), "`{stderr}` should say `{words}`");
    assert!(
        !tmp.path().join("never").exists(),
        "no output folder is left behind"
    );
}

#[test]
fn bad_input_is_one_line_with_exit_code_2() {
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("bad.toml");
    std::fs::write(&bad, "arena = { width = 10.0, height = 10.0 }\nstart = { x = 1.0, y = 1.0 }\ntarget = { x = 9.0, y = 9.0 }\ncircles = [\n  { x = 9.9, y = 5.0, r = 0.5 },\n]\n").unwrap();
    let bad = bad.to_str().unwrap();
    assert_refused(
        &["run", "--world", bad],
        "bad.toml:5: the circle is not wholly inside the arena",
    );
    assert_refused(
        &["run", "--world", &world("empty"), "--set", "eta=3"],
        "parameter `eta`: 3 is outside -1 to 1",
    );
    assert_refused(
        &["run", "--world", &world("empty"), "--set", "etta=0.1"],
        "parameter `etta`: unknown key",
    );
    assert_refused(
        &["run", "--world", &world("empty"), "--set", "tie=stored"],
        "parameter `tie`",
    );
    assert_refused(
        &[
            "run",
            "--world",
            &world("empty"),
            "--set",
            "punish_distance=0.5",
        ],
        "larger than sensor_range",
    );
    assert_refused(
        &["run", "--world", &world("empty"), "--preset", "lazy"],
        "invalid value 'lazy' for '--preset <PRESET>' [possible values: default, paper, expert]",
    );
    assert_refused(
        &["run", "--world", "missing.toml"],
        "cannot read missing.toml",
    );
    assert_refused(&["paper", "--seeds", "0"], "--seeds: must be at least 1");
    assert_refused(
        &["paper", "--image-size", "50"],
        "--image-size: 50 is outside 200 to 8000 pixels",
    );
    let tight = tmp.path().join("tight.toml");
    std::fs::write(&tight, "arena = { width = 10.0, height = 10.0 }\ntarget = { x = 9.0, y = 9.0 }\nstart = { x = 0.3, y = 1.0 }\n").unwrap();
    assert_refused(
        &[
            "run",
            "--world",
            tight.to_str().unwrap(),
            "--set",
            "radius=0.5",
        ],
        "tight.toml:3: the start lies closer than the robot's radius (0.5 m)",
    );
}

#[test]
fn world_check_prints_a_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let o = amnav(&["world", "check", &world("rooms")], tmp.path());
    assert!(o.status.success());
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).trim(),
        "ok: rooms: 10 x 10 m, 5 obstacles (0 circles, 2 rects, 3 polygons), start (1, 1, 0 deg), target (9, 9); shortest path 11.53 m (radius 0.15 m)"
    );
}

#[test]
fn world_check_of_a_family_counts_its_redraws_and_paths() {
    let tmp = tempfile::tempdir().unwrap();
    let family = format!("{}/worlds/families/forest.toml", crate::ROOT);
    let o = amnav(
        &["world", "check", &family, "--worlds", "0..50"],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 3, "{out}");
    assert!(
        lines[0].starts_with("ok: family forest, worlds 0..50: 50 worlds, "),
        "{out}"
    );
    assert!(lines[1].starts_with("shortest path (m): min "), "{out}");
    // The straight line from (1, 1) to within 0.15 m of (9, 9) is 8 sqrt 2 - 0.15 = 11.16 m:
    // no path is shorter, and some forest of the first 50 leaves it clear.
    let min: f64 = lines[1]
        .split_whitespace()
        .nth(4)
        .unwrap()
        .trim_end_matches(',')
        .parse()
        .unwrap();
    assert_eq!(min, 11.16, "{out}");
}

#[test]
fn bad_worlds_ranges_are_refused() {
    let family = format!("{}/worlds/families/forest.toml", crate::ROOT);
    assert_refused(
        &["run", "--world", &family, "--worlds", "5..5"],
        "--worlds: 5..5 is empty",
    );
    assert_refused(
        &["run", "--world", &family, "--worlds", "0..x"],
        "--worlds: `x` is not a whole number",
    );
    assert_refused(
        &["run", "--world", &family],
        "is a family: say which of its worlds, as --worlds A..B",
    );
    assert_refused(
        &["run", "--world", &world("empty"), "--worlds", "0..2"],
        "a family of one world: only --worlds 0..1",
    );
    assert_refused(
        &[
            "run",
            "--world",
            &family,
            "--train-worlds",
            "0..10",
            "--worlds",
            "5..20",
        ],
        "--worlds: the held-out worlds 5..20 overlap the training worlds 0..10",
    );
    assert_refused(
        &[
            "run",
            "--world",
            &world("empty"),
            "--train-worlds",
            "0..2",
            "--worlds",
            "5..9",
        ],
        "is a world file: a curriculum needs a family file",
    );
    assert_refused(
        &["run", "--world", &world("empty"), "--frozen"],
        "the following required arguments were not provided: --train-worlds",
    );
}

#[test]
fn a_run_over_many_worlds_writes_each_worlds_index() {
    let tmp = tempfile::tempdir().unwrap();
    let family = format!("{}/worlds/families/mixed.toml", crate::ROOT);
    let out = tmp.path().join("mixed");
    let o = amnav(
        &[
            "run",
            "--world",
            &family,
            "--worlds",
            "10..14",
            "--seeds",
            "3",
            "--trials",
            "1",
            "--set",
            "max_decisions=400",
            "--render",
            "--image-size",
            "400",
            "--out",
            out.to_str().unwrap(),
        ],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    let worlds: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(
        worlds,
        ["10", "10", "10", "11", "11", "11", "12", "12", "12", "13", "13", "13"]
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["worlds"]["first"], 10);
    assert_eq!(summary["worlds"]["count"], 4);
    assert_eq!(summary["world"]["name"], "mixed-10");
    assert!(summary["trials"][0]["spl"].is_number());
    assert!(out.join("family.toml").exists());
    // The contact sheet: a tile a world, each world kept in the folder; no heat map (it
    // pictures one world); `amnav render` draws the same bytes from the folder alone.
    let sheet = summary["worlds"]["sheet"].as_array().unwrap();
    assert_eq!(sheet.len(), 4);
    assert_eq!(sheet[2]["world"], "mixed-12");
    assert_eq!(sheet[2]["instance"], 6);
    assert!(out.join("worlds/mixed-12.toml").exists());
    assert!(!out.join("heatmap.png").exists());
    let before = std::fs::read(out.join("contact.png")).unwrap();
    std::fs::remove_file(out.join("contact.png")).unwrap();
    let o = amnav(
        &["render", out.to_str().unwrap(), "--image-size", "400"],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(out.join("contact.png")).unwrap(), before);
}

#[test]
fn the_gpu_backend_writes_the_cpu_backends_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let mut csvs = Vec::new();
    for backend in ["cpu", "gpu"] {
        let out = tmp.path().join(backend);
        let o = amnav(
            &[
                "run",
                "--world",
                &world("sparse6"),
                "--seeds",
                "24",
                "--trials",
                "2",
                "--backend",
                backend,
                "--out",
                out.to_str().unwrap(),
            ],
            tmp.path(),
        );
        if backend == "gpu"
            && !o.status.success()
            && String::from_utf8_lossy(&o.stderr).contains("no GPU adapter")
        {
            assert_ne!(
                std::env::var("AMNAV_REQUIRE_GPU").as_deref(),
                Ok("1"),
                "AMNAV_REQUIRE_GPU=1 but no GPU adapter"
            );
            eprintln!("skipped: no GPU adapter");
            return;
        }
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        csvs.push(std::fs::read(out.join("trials.csv")).unwrap());
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["backend"]["name"], backend);
    }
    assert_eq!(csvs[0], csvs[1]);
}

#[test]
fn sweep_and_merge_from_the_command_line() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sweep");
    let out = out.to_str().unwrap();
    let args = |shard: Option<&str>| {
        let mut a = vec![
            "sweep",
            "--world",
            "sparse6",
            "--grid",
            "eta=0.1,0.2,0.3",
            "--seeds",
            "3",
            "--trials",
            "2",
            "--set",
            "max_decisions=200",
            "--backend",
            "cpu",
            "--out",
            out,
        ];
        if let Some(s) = shard {
            a.extend(["--shard", s]);
        }
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let whole = args(None);
    let o = amnav(&strs(&whole), tmp.path());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let printed = String::from_utf8_lossy(&o.stdout);
    assert!(
        printed.contains("amnav sweep: 3 cells x 3 seeds"),
        "{printed}"
    );
    for f in ["cells.csv", "trials.csv", "manifest.json"] {
        assert!(Path::new(out).join(f).exists(), "{f}");
    }
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(Path::new(out).join("manifest.json")).unwrap())
            .unwrap();
    assert_eq!(manifest["cells"].as_array().unwrap().len(), 3);
    assert_eq!(manifest["runs"][0]["backend"]["name"], "cpu");
    assert!(
        manifest["runs"][0]["decisions_per_second"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    for i in 0..2 {
        let o = amnav(&strs(&args(Some(&format!("{i}/2")))), tmp.path());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let merged = tmp.path().join("merged");
    let o = amnav(
        &[
            "merge",
            &format!("{out}/shard-0-of-2"),
            &format!("{out}/shard-1-of-2"),
            "--out",
            merged.to_str().unwrap(),
        ],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["cells.csv", "trials.csv"] {
        assert_eq!(
            std::fs::read(Path::new(out).join(f)).unwrap(),
            std::fs::read(merged.join(f)).unwrap(),
            "{f}"
        );
    }
    // A bad grid names the flag and the reason, and exits 2.
    let o = amnav(
        &["sweep", "--world", "sparse6", "--grid", "eta=1:0:0.1"],
        tmp.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("--grid: `eta=1:0:0.1`: HI is below LO"), "{e}");
}

#[test]
fn the_parameter_reference_lists_every_parameter_as_the_table_declares_it() {
    let readme = std::fs::read_to_string(format!("{}/docs/parameters.md", crate::ROOT)).unwrap();
    let table = amnav::markdown_table();
    assert!(
        readme.contains(&table),
        "docs/parameters.md's parameter table differs from the declarations in crates/engine/src/model/params.rs; it should read:\n{table}"
    );
}

/// Refused with one line and exit code 2, leaving nothing behind; `args` as given.
fn assert_refused_as_is(args: &[&str], words: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let o = amnav(args, tmp.path());
    assert_eq!(o.status.code(), Some(2), "{args:?}");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
    assert!(stderr.contains(words), "`{stderr}` should say `{words}`");
    assert_eq!(
        std::fs::read_dir(tmp.path()).unwrap().count(),
        0,
        "{args:?} left files"
    );
}

#[test]
fn the_inputs_the_probe_found_are_refused() {
    let empty = world("empty");
    for radius in ["nan", "-1", "0", "inf"] {
        assert_refused_as_is(
            &["world", "check", &empty, &format!("--radius={radius}")],
            "--radius",
        );
    }
    assert_refused_as_is(
        &["bench", "--instances", "0"],
        "--instances: must be at least 1",
    );
    assert_refused_as_is(
        &["run", "--world", &empty, "--threads", "100000"],
        "--threads: 100000 is more than",
    );
    assert_refused(
        &[
            "run", "--world", &empty, "--seeds", "50000000", "--trials", "100",
        ],
        "a batch of 50000000 instances x 100 trials needs about",
    );
    assert_refused_as_is(
        &["run", "--bogus"],
        "unexpected argument '--bogus' found (see amnav --help)",
    );
    assert_refused(
        &[
            "sweep",
            "--world",
            "sparse6",
            "--grid",
            "eta=0.1,0.2",
            "--grid",
            "eta=0.3",
        ],
        "--grid: `eta` is swept twice",
    );
    assert_refused(
        &["sweep", "--world", "sparse6", "--world", "sparse6"],
        "the world sparse6 is given twice",
    );
    assert_refused(
        &["sweep", "--world", "sparse6", "--world", &world("sparse6")],
        "are both named sparse6",
    );
}

#[test]
fn a_sweep_files_worlds_are_found_beside_it() {
    let tmp = tempfile::tempdir().unwrap();
    let folder = tmp.path().join("data");
    std::fs::create_dir(&folder).unwrap();
    std::fs::copy(world("sparse6"), folder.join("mine.toml")).unwrap();
    std::fs::write(
        folder.join("s.toml"),
        "world = \"mine.toml\"\nseeds = 2\ntrials = 1\ngrid = [\"eta=0.1,0.2\"]\nset = [\"max_decisions=200\"]\n",
    )
    .unwrap();
    // Run from another folder, as a pod mounting the data volume would.
    let o = amnav(
        &[
            "sweep",
            folder.join("s.toml").to_str().unwrap(),
            "--backend",
            "cpu",
            "--out",
            folder.join("out").to_str().unwrap(),
        ],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cells = std::fs::read_to_string(folder.join("out/cells.csv")).unwrap();
    assert!(
        cells.lines().nth(1).unwrap().contains(",sparse6,"),
        "{cells}"
    );
}

/// Runs `args` in `dir`, sends it SIGINT once it says it started, and returns its exit code
/// and what it said on stderr after that.
pub fn ctrl_c(args: &[&str], dir: &Path) -> (Option<i32>, Vec<String>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_amnav"))
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufRead::lines(std::io::BufReader::new(child.stderr.take().unwrap()));
    let first = lines.next().unwrap().unwrap();
    assert!(first.contains("started"), "{first}");
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let rest: Vec<String> = lines.map(Result::unwrap).collect();
    (child.wait().unwrap().code(), rest)
}

#[test]
fn ctrl_c_stops_a_sweep_within_its_part() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("s");
    // One part of 20,000 instances: many seconds of work.
    let (code, rest) = ctrl_c(
        &[
            "sweep",
            "--world",
            "dense12",
            "--seeds",
            "20000",
            "--trials",
            "3",
            "--backend",
            "cpu",
            "--out",
            "s",
        ],
        tmp.path(),
    );
    assert_eq!(code, Some(130), "{rest:?}");
    assert!(
        rest.iter()
            .any(|l| l.contains("stopped before every cell was done")),
        "{rest:?}"
    );
    assert!(!out.join("cells.csv").exists());
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["state"], "writing");
    assert_eq!(manifest["runs"][0]["finished"], false);
}

#[test]
fn the_session_rows_refuse_the_flags_of_other_rows() {
    let tmp = tempfile::tempdir().unwrap();
    for flag in [
        &["--instances", "10"][..],
        &["--max-decisions", "10"],
        &["--world", "w.toml"],
    ] {
        let mut args = vec!["bench", "--rows", "session", "--backend", "cpu"];
        args.extend(flag);
        let o = amnav(&args, tmp.path());
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
        assert!(
            stderr.contains("--rows session: runs its own rows"),
            "{stderr}"
        );
    }
}

/// A shipped family's name works from any folder (it is embedded, as the shipped worlds are),
/// for a run, a sweep, a curriculum and `world check`; with a range of worlds `rooms` is the
/// family, without one the world; a file of that name in the folder wins over both; a name
/// that is neither is refused with the names there are.
#[test]
fn a_shipped_familys_name_works_from_an_empty_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let ok = |args: &[&str]| {
        let o = amnav(args, t);
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    // Each command with two seeds of one short trial on the CPU.
    let small = |args: &[&str]| {
        let base = [
            "--seeds",
            "2",
            "--trials",
            "1",
            "--backend",
            "cpu",
            "--set",
            "max_decisions=2000",
        ];
        ok(&[args, &base[..]].concat());
    };
    small(&[
        "run", "--world", "forest", "--worlds", "0..10", "--out", "forest",
    ]);
    let shipped = format!("{}/worlds/families/forest.toml", crate::ROOT);
    let written = std::fs::read_to_string(t.join("forest/family.toml")).unwrap();
    assert_eq!(written, std::fs::read_to_string(shipped).unwrap());
    small(&[
        "run",
        "--world",
        "rooms",
        "--worlds",
        "0..2",
        "--out",
        "rooms-family",
    ]);
    assert!(t.join("rooms-family/family.toml").exists());
    small(&["run", "--world", "rooms", "--out", "rooms-world"]);
    assert!(!t.join("rooms-world/family.toml").exists());
    small(&[
        "sweep",
        "--world",
        "swarm",
        "--worlds",
        "0..3",
        "--grid",
        "eta=0.1,0.2",
        "--out",
        "sweep",
    ]);
    small(&[
        "run",
        "--world",
        "forest",
        "--train-worlds",
        "0..2",
        "--worlds",
        "5..7",
        "--out",
        "curriculum",
    ]);
    ok(&["world", "check", "traffic", "--worlds", "0..2"]);
    // A file in the folder wins over the name (and the folder `forest`, a run's, does not).
    let o = amnav(&["run", "--world", "traffic", "--out", "no"], t);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("traffic is a family: say which of its worlds")
    );
    std::fs::write(
        t.join("traffic"),
        std::fs::read_to_string(world("empty")).unwrap(),
    )
    .unwrap();
    small(&["run", "--world", "traffic", "--out", "a-file"]);
    assert!(t.join("a-file/world.toml").exists() && !t.join("a-file/family.toml").exists());
    let o = amnav(
        &[
            "run", "--world", "forestt", "--worlds", "0..3", "--out", "no",
        ],
        t,
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("forestt: no such file, and no shipped world or family of that name (worlds: empty, sparse6, dense12, rooms, trap, crossing; families: forest, dense-forest, mixed, rooms, swarm, traffic)"),
        "{stderr}"
    );
    assert!(!t.join("no").exists());
}
