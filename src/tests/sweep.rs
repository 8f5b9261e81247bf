//! Sweeps: grid parsing, cell expansion, Wilson intervals, and the promises about the output
//! folder: a resumed run, and merged shards, write the bytes of an uninterrupted run; a changed
//! definition is refused.

use crate::report::wilson;
use crate::sweep::grid::{expand, parse_axis};
use crate::sweep::{merge, run, Definition, Options, Overrides, Plan, Shard};
use std::path::{Path, PathBuf};

fn values(text: &str) -> Vec<String> {
    parse_axis(text, "test").expect(text).values
}

#[test]
fn lists_ranges_and_words_parse() {
    assert_eq!(
        values("retreat_distance=0.1,0.2,0.4"),
        ["0.1", "0.2", "0.4"]
    );
    assert_eq!(
        values("memory=hebbian, corrective"),
        ["hebbian", "corrective"]
    );
    // Inclusive, and exact: no 0.30000000000000004.
    assert_eq!(
        values("sensor_range=0.2:0.8:0.1"),
        ["0.2", "0.3", "0.4", "0.5", "0.6", "0.7", "0.8"]
    );
    // A step that does not land on HI stops below it.
    assert_eq!(values("eta=0:1:0.3"), ["0.0", "0.3", "0.6", "0.9"]);
    assert_eq!(values("eta=-0.3:0.3:0.3"), ["-0.3", "0.0", "0.3"]);
    assert_eq!(values("rays=1:5:2"), ["1", "3", "5"]);
    assert_eq!(values("dt=0.02:0.02:0.01"), ["0.02"]);
    assert_eq!(values("k_dir=0.05:0.1:0.025"), ["0.050", "0.075", "0.100"]);
    assert_eq!(values("world=empty,sparse6"), ["empty", "sparse6"]);
}

#[test]
fn bad_axes_are_refused_with_the_reason() {
    for (text, words) in [
        ("sensor_range", "KEY=SPEC"),
        ("speed=1,2", "cannot be swept"),
        ("eta=", "no values"),
        ("eta=0.1,,0.2", "empty value"),
        ("eta=0.1,0.1", "twice"),
        ("eta=0.5:0.1:0.1", "below LO"),
        ("eta=0:1:0", "step must be above 0"),
        ("eta=0:1:-0.1", "step must be above 0"),
        ("eta=0:1", "LO:HI:STEP"),
        ("eta=0:1e1:1", "not a decimal"),
        ("max_decisions=1:100000:1", "more than 10000"),
    ] {
        let e = parse_axis(text, "⟨grid⟩").expect_err(text).to_string();
        assert!(e.starts_with("⟨grid⟩: "), "{e}");
        assert!(e.contains(words), "{text}: {e}");
    }
}

#[test]
fn cells_are_the_product_first_axis_outermost() {
    let a = parse_axis("retreat_distance=0.1,0.2", "t").unwrap();
    let b = parse_axis("sensor_range=0.3:0.5:0.1", "t").unwrap();
    assert_eq!(
        expand(&[a, b]),
        [[0, 0], [0, 1], [0, 2], [1, 0], [1, 1], [1, 2]]
    );
    let def = Definition::build(
        None,
        &Overrides {
            worlds: vec!["empty".into(), "sparse6".into()],
            grid: vec!["preset=default,paper".into(), "eta=0.1,0.3".into()],
            sets: vec!["eta=0.9".into(), "max_decisions=100".into()],
            seeds: Some(3),
            ..Default::default()
        },
    )
    .unwrap();
    let plan = Plan::new(&def).unwrap();
    // Two worlds make an implicit first axis.
    assert_eq!(plan.cells.len(), 2 * 2 * 2);
    let keys: Vec<&str> = plan.axes.iter().map(|a| a.key.as_str()).collect();
    assert_eq!(keys, ["world", "preset", "eta"]);
    let c = &plan.cells[6];
    assert_eq!(c.values, ["sparse6", "paper", "0.1"]);
    assert_eq!(plan.worlds[c.world].name, "sparse6");
    // The preset first, then --set, then the axis.
    assert_eq!(c.params.eta, 0.1);
    assert_eq!(c.params.max_decisions, 100);
    assert_eq!(c.params.retreat_steps, 1, "the paper preset");
    assert_eq!(plan.cells[0].params.retreat_steps, 0, "the default preset");
}

#[test]
fn a_cell_with_an_invalid_value_is_named() {
    let def = Definition::build(
        None,
        &Overrides {
            worlds: vec!["empty".into()],
            grid: vec!["sensor_range=0.1,0.3".into()],
            seeds: Some(1),
            ..Default::default()
        },
    )
    .unwrap();
    // punish_distance 0.15 may not exceed sensor_range 0.1.
    let e = Plan::new(&def).unwrap_err().to_string();
    assert!(e.contains("cell 0 (sensor_range=0.1)"), "{e}");
    assert!(e.contains("punish_distance"), "{e}");
}

#[test]
fn wilson_intervals_match_known_values() {
    let close = |a: f64, b: f64| (a - b).abs() < 5e-5;
    // Published 95% Wilson intervals (z = 1.96).
    for (k, n, lo, hi) in [
        (5, 10, 0.2366, 0.7634),
        (0, 10, 0.0, 0.2775),
        (10, 10, 0.7225, 1.0),
        (50, 100, 0.4038, 0.5962),
        (1, 20, 0.0089, 0.2361),
    ] {
        let (l, h) = wilson(k, n).unwrap();
        assert!(close(l, lo) && close(h, hi), "{k}/{n}: {l} {h}");
    }
    assert_eq!(wilson(0, 0), None);
}

fn small() -> Definition {
    Definition::build(
        None,
        &Overrides {
            worlds: vec!["sparse6".into()],
            grid: vec![
                "retreat_distance=0.1,0.3".into(),
                "sensor_range=0.3:0.5:0.1".into(),
            ],
            sets: vec!["max_decisions=400".into()],
            seeds: Some(5),
            trials: Some(2),
            ..Default::default()
        },
    )
    .unwrap()
}

fn options(out: &Path) -> Options {
    Options {
        out: out.to_path_buf(),
        shard: None,
        engine: amnav_engine::backend::EngineSpec::cpu(),
        // One cell per part.
        chunk: Some(5),
        stop_after: None,
        reporter: None,
        stop: None,
        progress: false,
        force: false,
        then_render: false,
    }
}

fn outputs(dir: &Path) -> (Vec<u8>, Vec<u8>) {
    (
        std::fs::read(dir.join("cells.csv")).unwrap(),
        std::fs::read(dir.join("trials.csv")).unwrap(),
    )
}

#[test]
fn a_resumed_sweep_writes_the_bytes_of_an_uninterrupted_one() {
    let plan = Plan::new(&small()).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    let report = run(&plan, &options(&whole)).unwrap();
    assert!(report.finished);
    assert_eq!((report.cells, report.parts), (6, 6));

    let resumed = tmp.path().join("resumed");
    let first = run(
        &plan,
        &Options {
            stop_after: Some(2),
            reporter: None,
            stop: None,
            ..options(&resumed)
        },
    )
    .unwrap();
    assert!(!first.finished);
    assert_eq!(first.parts, 2);
    let second = run(&plan, &options(&resumed)).unwrap();
    assert!(second.finished);
    assert_eq!((second.skipped, second.parts), (2, 4));
    assert_eq!(outputs(&whole), outputs(&resumed));
    let (cells, trials) = outputs(&whole);
    // A header and 2 trials for each of 6 cells; 5 seeds x 2 trials each.
    assert_eq!(String::from_utf8(cells).unwrap().lines().count(), 1 + 6 * 2);
    assert_eq!(
        String::from_utf8(trials).unwrap().lines().count(),
        1 + 6 * 5 * 2
    );
    // A rerun of a finished sweep runs nothing and writes the same.
    let again = run(&plan, &options(&whole)).unwrap();
    assert_eq!((again.skipped, again.parts), (6, 0));
    assert_eq!(outputs(&whole), outputs(&resumed));
}

#[test]
fn merged_shards_write_the_bytes_of_an_unsharded_run() {
    let plan = Plan::new(&small()).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    run(&plan, &options(&whole)).unwrap();
    let sharded = tmp.path().join("sharded");
    let mut dirs: Vec<PathBuf> = Vec::new();
    for i in 0..3 {
        let shard = Shard::parse(&format!("{i}/3")).unwrap();
        let r = run(
            &plan,
            &Options {
                shard: Some(shard),
                ..options(&sharded)
            },
        )
        .unwrap();
        assert_eq!(r.cells, 2);
        dirs.push(r.dir);
    }
    assert_eq!(dirs[1], sharded.join("shard-1-of-3"));
    let merged = tmp.path().join("merged");
    merge(&dirs, &merged, false).unwrap();
    assert_eq!(outputs(&whole), outputs(&merged));

    // Missing and overlapping shards are refused.
    let e = merge(&dirs[..2], &merged, false).unwrap_err().to_string();
    assert!(
        e.contains("2 of 6 cells are in none of the shards (cells 2, 5)"),
        "{e}"
    );
    let e = merge(&[dirs[0].clone(), dirs[0].clone()], &merged, false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("the shards overlap"), "{e}");
    // So is a shard of another definition.
    let mut other = small();
    other.seeds = 4;
    let r = run(
        &Plan::new(&other).unwrap(),
        &Options {
            shard: Some(Shard::parse("2/3").unwrap()),
            ..options(&tmp.path().join("other"))
        },
    )
    .unwrap();
    let e = merge(&[dirs[0].clone(), dirs[1].clone(), r.dir], &merged, false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("is a shard of another sweep"), "{e}");
}

#[test]
fn a_changed_definition_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("s");
    run(
        &Plan::new(&small()).unwrap(),
        &Options {
            stop_after: Some(1),
            reporter: None,
            stop: None,
            ..options(&out)
        },
    )
    .unwrap();
    let mut changed = small();
    changed.sets.push("eta=0.3".into());
    let e = run(&Plan::new(&changed).unwrap(), &options(&out))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("holds an amnav sweep of another definition"),
        "{e}"
    );
    assert!(e.contains("`set`"), "{e}");
    assert!(e.contains("⟨force⟩ to replace it"), "{e}");
    // The unchanged definition resumes.
    let r = run(&Plan::new(&small()).unwrap(), &options(&out)).unwrap();
    assert_eq!((r.skipped, r.finished), (1, true));
    // --force replaces the folder: nothing of the old sweep is kept.
    let r = run(
        &Plan::new(&changed).unwrap(),
        &Options {
            force: true,
            ..options(&out)
        },
    )
    .unwrap();
    assert_eq!((r.skipped, r.finished), (0, true));
    let fresh = tmp.path().join("fresh");
    run(&Plan::new(&changed).unwrap(), &options(&fresh)).unwrap();
    assert_eq!(outputs(&out), outputs(&fresh));
}

#[test]
fn sweep_files_parse_and_flags_override_them() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("s.toml");
    std::fs::write(
        &file,
        "world = \"sparse6\"\nseeds = 7\ngrid = [\"eta=0.1,0.2\", \"rays=3,5\"]\nset = [\"max_decisions=50\"]\n",
    )
    .unwrap();
    let d = Definition::build(
        Some(&file),
        &Overrides {
            grid: vec!["rays=1:3:1".into()],
            seeds: Some(2),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(d.seeds, 2);
    assert_eq!(d.axes.len(), 2);
    assert_eq!(d.axes[1].values, ["1", "2", "3"]);
    assert_eq!(d.worlds, ["sparse6"]);
    std::fs::write(&file, "world = \"sparse6\"\n\nseedz = 7\n").unwrap();
    let e = Definition::build(Some(&file), &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("s.toml:3"), "{e}");
    assert!(e.contains("seedz"), "{e}");
    let shipped = Definition::build(
        Some(Path::new("sweeps/sensitivity.toml")),
        &Overrides::default(),
    )
    .unwrap();
    let plan = Plan::new(&shipped).unwrap();
    assert!(shipped.axes.iter().all(|a| a.values.len() >= 4));
    assert_eq!(plan.cells.len(), 16);
    assert_eq!(shipped.seeds, 256);
}

#[test]
fn a_sweep_over_a_range_of_worlds_sums_each_cell_over_them() {
    let family = format!("{}/worlds/families/forest.toml", env!("CARGO_MANIFEST_DIR"));
    let definition = Definition::build(
        None,
        &Overrides {
            worlds: vec![family],
            grid: vec!["retreat_distance=0.1,0.4".into()],
            sets: vec!["max_decisions=300".into()],
            seeds: Some(2),
            trials: Some(1),
            world_range: Some("3..9".into()),
            ..Default::default()
        },
    )
    .unwrap();
    let plan = Plan::new(&definition).unwrap();
    assert_eq!(plan.cells.len(), 2);
    assert_eq!(plan.instances_per_cell(), 12);
    assert_eq!(plan.worlds.len(), 6);
    assert_eq!(plan.worlds[0].index, 3);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("forest");
    // Parts of 12 instances: one cell each.
    let report = run(
        &plan,
        &Options {
            chunk: Some(12),
            ..options(&dir)
        },
    )
    .unwrap();
    assert!(report.finished);
    let cells = String::from_utf8(outputs(&dir).0).unwrap();
    let rows: Vec<Vec<&str>> = cells
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 2);
    for r in &rows {
        assert_eq!(r[1], "forest 3..9", "{r:?}");
        assert_eq!(r[5], "12", "instances: 2 seeds in each of 6 worlds");
    }
    let header: Vec<&str> = cells.lines().next().unwrap().split(',').collect();
    assert!(header.contains(&"spl"), "{header:?}");
}

#[test]
fn a_familys_knob_is_an_axis_of_worlds() {
    let family = format!("{}/worlds/families/forest.toml", env!("CARGO_MANIFEST_DIR"));
    let definition = |grid: &str, range: Option<&str>| {
        Definition::build(
            None,
            &Overrides {
                worlds: vec![family.clone()],
                grid: vec![grid.into()],
                sets: vec!["max_decisions=200".into()],
                seeds: Some(2),
                trials: Some(1),
                world_range: range.map(str::to_string),
                ..Default::default()
            },
        )
    };
    let plan = Plan::new(&definition("family.density=0.5,3", Some("0..4")).unwrap()).unwrap();
    assert_eq!(plan.cells.len(), 2);
    // Each density draws its own worlds: 4 of each.
    assert_eq!(plan.worlds.len(), 8);
    let trees = |c: usize| -> usize {
        plan.cells[c]
            .worlds
            .clone()
            .map(|w| plan.worlds[w].shapes.len())
            .sum()
    };
    assert!(trees(1) > 3 * trees(0), "{} against {}", trees(0), trees(1));
    // A knob needs a range of worlds; a bad knob value names the knob.
    let e = Plan::new(&definition("family.density=2", None).unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("⟨worlds A..B⟩"), "{e}");
    let e = Plan::new(&definition("family.size=9", Some("0..2")).unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("family.size") && e.contains("outside 0.1 to 5"),
        "{e}"
    );
    let e = definition("family.colour=2", Some("0..2"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("cannot be swept"), "{e}");
}

#[test]
fn a_robots_axis_summarises_each_cell_over_its_robots() {
    let family = format!("{}/worlds/families/swarm.toml", env!("CARGO_MANIFEST_DIR"));
    let definition = Definition::build(
        None,
        &Overrides {
            worlds: vec![family],
            grid: vec!["robots=1,2,4".into()],
            sets: vec!["max_decisions=300".into()],
            seeds: Some(2),
            trials: Some(1),
            world_range: Some("0..3".into()),
            ..Default::default()
        },
    )
    .unwrap();
    let plan = Plan::new(&definition).unwrap();
    assert_eq!(plan.cells.len(), 3);
    // The most robots of a cell: 4 in each of 3 worlds, 2 seeds.
    assert_eq!(plan.instances_per_cell(), 24);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("swarm");
    // Every cell in one part: its jobs are its own, whatever their place.
    let report = run(
        &plan,
        &Options {
            chunk: Some(1000),
            ..options(&dir)
        },
    )
    .unwrap();
    assert!(report.finished);
    let (cells, trials) = outputs(&dir);
    let cells = String::from_utf8(cells).unwrap();
    let header: Vec<&str> = cells.lines().next().unwrap().split(',').collect();
    let at = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let instances: Vec<(String, String)> = cells
        .lines()
        .skip(1)
        .map(|l| {
            let r: Vec<&str> = l.split(',').collect();
            (r[at("robots")].to_string(), r[at("instances")].to_string())
        })
        .collect();
    assert_eq!(
        instances,
        [("1", "6"), ("2", "12"), ("4", "24")].map(|(a, b)| (a.to_string(), b.to_string()))
    );
    // A row a robot: 6 + 12 + 24, each instance numbered once.
    let trials = String::from_utf8(trials).unwrap();
    let rows: Vec<&str> = trials.lines().skip(1).collect();
    assert_eq!(rows.len(), 42);
    let header: Vec<&str> = trials.lines().next().unwrap().split(',').collect();
    let column = header.iter().position(|h| *h == "instance").unwrap();
    let numbers: std::collections::BTreeSet<&str> = rows
        .iter()
        .map(|r| r.split(',').nth(column).unwrap())
        .collect();
    assert_eq!(numbers.len(), 42);
}

#[test]
fn cells_csv_reads_back_as_its_rows() {
    use crate::schema::{read_csv_records, CellsRow, CELLS_CSV};
    // Whole trials, so that some cells reach the target and some figures are empty.
    let definition = Definition::build(
        None,
        &Overrides {
            worlds: vec!["sparse6".into()],
            grid: vec!["sensor_range=0.2,0.5".into()],
            seeds: Some(4),
            trials: Some(2),
            ..Default::default()
        },
    )
    .unwrap();
    let plan = Plan::new(&definition).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sweep");
    run(&plan, &options(&out)).unwrap();
    let bytes = std::fs::read(out.join(CELLS_CSV)).unwrap();
    let rows = read_csv_records::<CellsRow>(Path::new(CELLS_CSV), &bytes).unwrap();
    let trials = plan.cells[0].params.trials as usize;
    assert_eq!(rows.len(), plan.cells.len() * trials);
    let header: Vec<String> = csv::Reader::from_reader(&bytes[..])
        .headers()
        .unwrap()
        .iter()
        .map(str::to_owned)
        .collect();
    let at = |name: &str| header.iter().position(|h| h == name).unwrap();
    let mut succeeded = 0;
    for (k, (record, row)) in rows.iter().enumerate() {
        // Cell by cell, trial by trial, as written; the figures are the record's fields.
        assert_eq!((row.cell, row.trial as usize), (k / trials, k % trials + 1));
        let reached: f64 = record[at("reached")].parse().unwrap();
        let instances: f64 = record[at("instances")].parse().unwrap();
        let rate = row.success_rate.unwrap();
        assert!(
            (rate - reached / instances).abs() < 1e-6,
            "{rate} {reached}/{instances}"
        );
        assert_eq!(row.improvement_n.to_string(), record[at("improvement_n")]);
        assert_eq!(row.decisions_median.is_some(), reached > 0.0);
        succeeded += reached as usize;
    }
    assert!(succeeded > 0, "no cell reached the target");
    // A row that does not fit is refused with its line and column.
    let text = String::from_utf8(bytes).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let mut fields: Vec<&str> = lines[2].split(',').collect();
    fields[at("improvement_n")] = "many";
    lines[2] = fields.join(",");
    let broken = lines.join("\n");
    let e = read_csv_records::<CellsRow>(Path::new(CELLS_CSV), broken.as_bytes()).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("cells.csv: line 3: column improvement_n: "),
        "{e}"
    );
}
