//! `amnav paper --quick`: the report's structure and the values that do not depend on its
//! scale (the paper's Table 2 weights, the 16 combinations of Table 3, the atlas's counts).

use amnav_paper::{run, Options};

fn section<'a>(report: &'a str, heading: &str) -> &'a str {
    let start = report
        .find(heading)
        .unwrap_or_else(|| panic!("no section `{heading}`"));
    let rest = &report[start + heading.len()..];
    &rest[..rest.find("\n## ").unwrap_or(rest.len())]
}

#[test]
fn the_quick_report_holds_every_section_and_the_exact_values() {
    let dir = tempfile::tempdir().unwrap();
    let path = run(&Options {
        out: dir.path().to_path_buf(),
        seeds: 10_000,
        engine: amnav::EngineSpec::cpu(),
        quick: true,
        image_size: 400,
        force: false,
    })
    .unwrap();
    let report = std::fs::read_to_string(&path).unwrap();

    // The run is named.
    for needle in [
        "| engine | amnav ",
        "| git commit | ",
        "| backend | CPU",
        "| wall time | ",
    ] {
        assert!(report.contains(needle), "no `{needle}`");
    }
    let headings = [
        "## 1. The expert memories",
        "## 2. Generalisation",
        "## 3. Learning over trials",
        "## 4. The paper's plots",
        "## 5. The presets side by side",
        "## 6. The policy atlas",
        "## 7. The dead end",
        "## 8. Unknown environments",
        "## 9. Moving worlds",
    ];
    let mut at = 0;
    for h in headings {
        let found = report[at..]
            .find(h)
            .unwrap_or_else(|| panic!("`{h}` missing or out of order"));
        at += found + h.len();
    }

    // Section 1: the paper's Table 2 weights, Table 3 reaching sparse6 as in the engine's demo.
    let s1 = section(&report, "## 1.");
    assert!(s1.contains(
        "The engine's Wᵀ rows are [8, -4, -4, -4, -4, 0, 0], [0, 0, 0, 0, 0, -8, 8], [0, 0, 0, 0, 0, 8, -8]: identical."
    ));
    assert!(s1.contains("| **TL** | 0 | -8 | 8 |"));
    assert!(
        s1.contains("| Table 3 | sparse6 | reached | 3291 |"),
        "{s1}"
    );
    assert!(s1.contains("Recall of Table 2's canonical situations (8 of 8 exact)"));

    // Section 2: 16 rows, 8 of them outside X1..X8, with Table 3's sums.
    let s2 = section(&report, "## 2.");
    let rows: Vec<&str> = s2
        .lines()
        .filter(|l| l.starts_with("| X") || l.starts_with("| **outside**"))
        .collect();
    assert_eq!(rows.len(), 16, "{s2}");
    assert_eq!(
        rows.iter()
            .filter(|l| l.starts_with("| **outside**"))
            .count(),
        8
    );
    assert!(s2.contains("| X1 | NO·TR | +1 -1 -1 -1 +1 -1 +1 | 2, -6 | (+,-) turn right |"));
    assert!(s2.contains("| X3 | OF·TR | +1 -1 +1 -1 -1 -1 +1 | -6, -14 | (-,-) slow forward |"));
    assert!(s2.contains(
        "| **outside** | OL·OF·OR·TL | +1 +1 +1 +1 -1 +1 -1 | -6, 2 | (-,+) turn left |"
    ));

    // Section 3: six trials, each with a row, and the paper's figures beside ours.
    let s3 = section(&report, "## 3.");
    for t in 1..=6 {
        assert!(s3.contains(&format!("\n| {t} | ")), "trial {t}");
    }
    assert!(s3.contains("2565 → 1755"));

    // Section 6: every table in every world, as one batch.
    let s6 = section(&report, "## 6.");
    assert!(s6.contains("as one batch of 262144 instances"));
    for w in ["empty", "sparse6", "dense12", "rooms"] {
        assert!(s6.contains(&format!("| {w} | 65536 | ")), "{w}");
    }
    assert!(s6.contains("(8100 of 65536"));
    assert!(s6.contains("at most 300 decisions each"));
    // Tables of one policy moved alike in every world (the report checks every record).
    assert!(s6.contains("distinct policies over the 16 situations"));
    assert!(s6.contains(": they do, for all "), "{s6}");

    // Section 8: the quick scale's held-out worlds, training counts and densities, every row
    // with a success and an SPL, and the fixed memories beside them.
    let s8 = section(&report, "## 8.");
    assert!(
        s8.contains("worlds 1000..1024 (24 of them, one an instance)"),
        "{s8}"
    );
    for preset in ["default", "paper", "hebbian-verified"] {
        for n in [0, 1, 3] {
            let row = s8
                .lines()
                .find(|l| l.starts_with(&format!("| {preset} | {n} | ")))
                .unwrap_or_else(|| panic!("no row for {preset} with {n} training worlds"));
            // | preset | n | k% | spl |
            let cells: Vec<&str> = row.split('|').map(str::trim).collect();
            assert!(cells[3].ends_with('%'), "{row}");
            let spl: f64 = cells[4].parse().unwrap();
            assert!((0.0..=1.0).contains(&spl), "{row}");
        }
    }
    assert!(s8.contains("| a fresh random memory, fixed | "));
    assert!(s8.contains("| Table 3 (the expert preset) | "));
    assert!(
        s8.lines().any(|l| l.starts_with("| 0.5 | "))
            && s8.lines().any(|l| l.starts_with("| 2 | "))
    );
    for figure in [
        "unknown_training.png",
        "unknown_density.png",
        "unknown_worlds.png",
    ] {
        assert!(s8.contains(figure), "{figure}");
    }

    // Section 9: a row per speed and per mover count under each preset, each trial 1 -> 3, and
    // its two figures.
    let s9 = section(&report, "## 9.");
    for (values, preset) in [(["0.1", "0.3", ""], "default"), (["0", "2", "4"], "paper")] {
        for v in values.iter().filter(|v| !v.is_empty()) {
            let row = s9
                .lines()
                .find(|l| l.starts_with(&format!("| {v} | {preset} | ")))
                .unwrap_or_else(|| panic!("no row for {v} under {preset}"));
            let cells: Vec<&str> = row.split('|').map(str::trim).collect();
            assert!(
                cells[3].contains("% -> ") && cells[3].ends_with('%'),
                "{row}"
            );
            assert!(cells[5].contains(" -> "), "{row}");
        }
    }
    for figure in ["moving_speed.png", "moving_count.png"] {
        assert!(s9.contains(figure), "{figure}");
    }
    assert!(s9.contains("cells trial 3 beats trial 1 in success or SPL"));

    // Section 10: a row per robot count and memory, each trial 1 -> 3, its figure, and the
    // robots' contacts counted.
    let s10 = section(&report, "## 10.");
    for (robots, memory) in [
        ("1", "own"),
        ("2", "own"),
        ("2", "shared"),
        ("4", "own"),
        ("4", "shared"),
    ] {
        let row = s10
            .lines()
            .find(|l| l.starts_with(&format!("| {robots} | {memory} | ")))
            .unwrap_or_else(|| panic!("no row for {robots} robots, {memory} memories"));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        assert!(
            cells[3].contains("% -> ") && cells[4].contains("% -> "),
            "{row}"
        );
        if robots == "1" {
            // A robot alone: every world's robots arrived when it did, and it meets no one.
            assert_eq!(cells[3], cells[4], "{row}");
            assert_eq!(cells[6], "0.00 -> 0.00", "{row}");
        }
    }
    assert!(s10.contains("robots_count.png"));
    assert!(report.contains("- Many robots (swarm): with 4 robots a world"));

    // Every figure the report names exists as a PNG, and nothing half-written is left.
    let mut figures = 0;
    for line in report.lines().filter(|l| l.starts_with("![")) {
        let name = &line[line.find("](").unwrap() + 2..line.len() - 1];
        let bytes = std::fs::read(dir.path().join(name)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{name}");
        figures += 1;
    }
    // 6 expert paths, 2 learning figures, 3 plots, the atlas histogram, 4 dead-end paths (the
    // quick atlas's bound is too short for any table to reach, so it draws no best paths).
    // Section 8 adds its curves, its density curve and its sheet of held-out worlds.
    assert!(figures >= 19, "{figures} figures");
    for entry in walk(dir.path()) {
        let name = entry.file_name().unwrap().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp"), "left behind: {name}");
    }
}

fn walk(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}
