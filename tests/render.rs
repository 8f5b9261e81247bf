//! Pictures: every figure of a run draws for the edge cases (one instance, one trial, no
//! successes), and `amnav render` on a saved folder draws the bytes the run drew.

use std::path::Path;
use std::process::Command;

const FIGURES: [&str; 7] = [
    "contact.png",
    "heatmap.png",
    "paths.png",
    "distance.png",
    "direction.png",
    "wheels.png",
    "learning.png",
];

/// Runs `amnav` from the repository's top level, where `worlds/` is.
pub(crate) fn amnav(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_amnav"))
        .args(args)
        .current_dir(crate::ROOT)
        .output()
        .expect("the binary runs")
}

pub(crate) fn run_rendered(out: &Path, extra: &[&str]) {
    let world = format!("{}/worlds/sparse6.toml", crate::ROOT);
    let mut args = vec![
        "run",
        "--world",
        &world,
        "--backend",
        "cpu",
        "--render",
        "--image-size",
        "400",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = amnav(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn pictures(dir: &Path) -> Vec<Vec<u8>> {
    FIGURES
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap_or_else(|_| panic!("{f} in {dir:?}")))
        .collect()
}

#[test]
fn figures_draw_for_the_edge_cases() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, extra) in [
        ("one_instance", &["--seed", "3"][..]),
        ("one_trial", &["--seeds", "4", "--trials", "1"][..]),
        (
            "no_successes",
            &["--seeds", "3", "--set", "max_decisions=5"][..],
        ),
    ] {
        let out = tmp.path().join(name);
        run_rendered(&out, extra);
        for (f, bytes) in FIGURES.iter().zip(pictures(&out)) {
            let img = image::load_from_memory(&bytes).unwrap_or_else(|e| panic!("{name} {f}: {e}"));
            let long = img.width().max(img.height());
            assert_eq!(long, 400, "{name} {f}");
            // Something was drawn: the picture is not one colour.
            let rgb = img.to_rgb8();
            let first = rgb.get_pixel(0, 0);
            assert!(rgb.pixels().any(|p| p != first), "{name} {f} is blank");
        }
    }
}

#[test]
fn render_redraws_the_bytes_of_the_run() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    run_rendered(&out, &["--seeds", "6"]);
    let drawn = pictures(&out);
    for f in FIGURES {
        std::fs::remove_file(out.join(f)).unwrap();
    }
    let o = amnav(&["render", out.to_str().unwrap(), "--image-size", "400"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(pictures(&out) == drawn, "amnav render drew other bytes");
    // A folder that is not a run's is refused with its name.
    let o = amnav(&["render", tmp.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("has no manifest.json"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn sweep_pictures_draw_for_one_two_and_three_keys() {
    use amnav::{
        run_sweep as run, SweepDefinition as Definition, SweepOptions as Options,
        SweepOverrides as Overrides, SweepPlan as Plan,
    };
    let tmp = tempfile::tempdir().unwrap();
    for (name, grid) in [
        ("one_cell", vec!["eta=0.2"]),
        ("one_key", vec!["eta=0.1,0.2,0.3"]),
        ("two_keys", vec!["eta=0.1,0.2", "rays=3,5"]),
        (
            "three_keys",
            vec!["eta=0.1,0.2", "rays=3,5", "preset=default,paper"],
        ),
    ] {
        let def = Definition::build(
            None,
            &Overrides {
                worlds: vec!["sparse6".into()],
                grid: grid.iter().map(|g| g.to_string()).collect(),
                sets: vec!["max_decisions=300".into()],
                seeds: Some(3),
                trials: Some(2),
                ..Default::default()
            },
        )
        .unwrap();
        let out = tmp.path().join(name);
        run(
            &Plan::new(&def).unwrap(),
            &Options {
                out: out.clone(),
                shard: None,
                engine: amnav::EngineSpec::cpu(),
                chunk: None,
                stop_after: None,
                reporter: None,
                stop: None,
                progress: false,
                force: false,
                then_render: false,
            },
        )
        .unwrap();
        let written = amnav_render::render_folder(&out, 400, None)
            .unwrap()
            .written;
        assert_eq!(written.len(), 2, "{name}");
        let first: Vec<Vec<u8>> = written.iter().map(|p| std::fs::read(p).unwrap()).collect();
        for bytes in &first {
            let img = image::load_from_memory(bytes).unwrap();
            assert_eq!(img.width(), 400, "{name}");
        }
        // Drawn again, the same bytes.
        amnav_render::render_folder(&out, 400, None).unwrap();
        let again: Vec<Vec<u8>> = written.iter().map(|p| std::fs::read(p).unwrap()).collect();
        assert!(first == again, "{name}");
    }
}
