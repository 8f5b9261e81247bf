//! The pictures against their golden files. (The library's tests check that the GPU counts
//! what the CPU counts, cell for cell; so a picture drawn from either is the same picture.)

use amnav::{Batch, Cpu, Engine, HeatGrids, HeatSpec, Params, RunOptions};
use std::path::Path;

/// The heat map of a small fixed batch, drawn, against `tests/golden/heatmap_sparse6.png`. On a
/// mismatch the actual picture and a difference picture (red where they differ) go under
/// `out/golden/`. `AMNAV_BLESS=1` rewrites the golden picture.
#[test]
fn the_heat_map_matches_its_golden_picture() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let golden = root.join("tests/golden/heatmap_sparse6.png");
    let params = Params {
        trials: 2,
        max_decisions: 2000,
        ..Params::default()
    };
    let world = amnav::embedded("sparse6").unwrap();
    let batch = Batch::grid(vec![world], vec![params], 20);
    let world = &batch.worlds[0];
    let spec = HeatSpec::new(&world.header, 240, 2);
    let options = RunOptions {
        heat: Some(HeatGrids {
            heat: spec,
            contact: None,
            swarm: None,
        }),
        ..RunOptions::default()
    };
    let counts = Cpu.run(&batch.compile().unwrap(), &options).unwrap().heat;
    let out = root.join("out/golden");
    std::fs::create_dir_all(&out).unwrap();
    let actual = out.join("heatmap_sparse6_cpu.png");
    crate::heat::heatmap(&actual, world, &spec, &counts, 500).unwrap();
    let bytes = std::fs::read(&actual).unwrap();
    if std::env::var("AMNAV_BLESS").as_deref() == Ok("1") {
        std::fs::write(&golden, &bytes).unwrap();
    }
    let expected = std::fs::read(&golden).expect("the golden picture (AMNAV_BLESS=1 writes it)");
    if bytes == expected {
        std::fs::remove_file(&actual).unwrap();
        return;
    }
    let a = image::load_from_memory(&bytes).unwrap().to_rgb8();
    let e = image::load_from_memory(&expected).unwrap().to_rgb8();
    let mut diff = image::RgbImage::new(a.width().max(e.width()), a.height().max(e.height()));
    for (x, y, p) in diff.enumerate_pixels_mut() {
        let same = a.get_pixel_checked(x, y) == e.get_pixel_checked(x, y);
        *p = if same {
            image::Rgb([255, 255, 255])
        } else {
            image::Rgb([220, 0, 0])
        };
    }
    let diff_path = out.join("heatmap_sparse6_cpu_difference.png");
    diff.save(&diff_path).unwrap();
    panic!(
        "the heat map differs from {}: see {} and {}",
        golden.display(),
        actual.display(),
        diff_path.display()
    );
}
