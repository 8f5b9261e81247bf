//! Guards the world families and the shortest path: world `w` of a family is a pure function
//! of (family, w), whatever range it is drawn in; every generated world is a valid world with a
//! path; an unsolvable family is redrawn and then refused, naming the family and the
//! constraint; a bad generator key is refused at its line; the shortest path matches
//! hand-computed lengths; and SPL is the mean of `S l / max(p, l)`.

use crate::layout::{TrialRecord, OUTCOME_REACHED, OUTCOME_TIMEOUT};
use crate::model::family::Family;
use crate::model::paths::shortest_path;
use crate::model::world::{embedded, World};
use crate::report::summarise;

fn shipped(name: &str) -> Family {
    let path = format!("{}/worlds/families/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Family::load(std::path::Path::new(&path)).unwrap()
}

fn none() {}

#[test]
fn world_w_is_the_same_whatever_range_draws_it() {
    for name in ["forest", "dense-forest", "rooms", "mixed"] {
        let family = shipped(name);
        let alone = family.world(7).unwrap();
        let among = family.worlds(3..12, &none).unwrap();
        assert_eq!(among[4].world.index, 7);
        assert_eq!(alone.world.text, among[4].world.text, "{name} world 7");
        assert_ne!(
            among[0].world.text, among[1].world.text,
            "{name}: worlds differ"
        );
    }
}

#[test]
fn generated_worlds_are_valid_and_have_a_path() {
    for name in ["forest", "dense-forest", "rooms", "mixed"] {
        let family = shipped(name);
        for g in family.worlds(0..40, &none).unwrap() {
            let w = &g.world;
            // The text it keeps parses to the same world.
            let again = World::parse(&w.text, "again", "again").unwrap();
            assert_eq!(again.obstacles, w.obstacles, "{}", w.name);
            w.check_start(family.robot_radius).unwrap();
            let l = shortest_path(w, family.robot_radius, 0.15).unwrap();
            assert_eq!(l, g.shortest_path, "{}", w.name);
            assert!((0.0..40.0).contains(&l), "{}: {l}", w.name);
        }
    }
}

#[test]
fn the_density_knob_scales_the_obstacles() {
    let text = std::fs::read_to_string(format!(
        "{}/worlds/families/forest.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let count = |density: &str| -> usize {
        let t = text.replace("density = 1.0", &format!("density = {density}"));
        let f = Family::parse(&t, "forest.toml").unwrap();
        f.worlds(0..30, &none)
            .unwrap()
            .iter()
            .map(|g| g.world.shapes.len())
            .sum()
    };
    let (sparse, dense) = (count("0.5"), count("2.0"));
    assert!(
        dense > 3 * sparse,
        "density 0.5: {sparse} trees, 2.0: {dense}"
    );
}

const WALLED: &str = r#"
family = "walled"
arena = { width = 10.0, height = 10.0 }
start = { x = 1.0, y = 1.0 }
target = { x = 9.0, y = 9.0 }
clearance = 0.5
rooms = { walls = [1, 1], thickness = 0.2, door = DOOR }
"#;

#[test]
fn worlds_without_a_path_are_redrawn_and_a_family_without_any_is_refused() {
    // Doors of 0.2 to 0.45 m: a disc of 0.3 m passes only the widest, so some attempts are
    // dropped, and every world kept has a path.
    let f = Family::parse(&WALLED.replace("DOOR", "[0.2, 0.45]"), "walled.toml").unwrap();
    let worlds = f.worlds(0..40, &none).unwrap();
    assert!(
        worlds.iter().any(|g| g.redraws > 0),
        "some world was redrawn"
    );
    for g in &worlds {
        assert!(shortest_path(&g.world, 0.15, 0.15).is_some());
    }
    // Doors of at most 0.25 m: no attempt has a path.
    let f = Family::parse(&WALLED.replace("DOOR", "[0.1, 0.25]"), "walled.toml").unwrap();
    let e = f.world(0).unwrap_err().to_string();
    assert!(
        e.contains("family `walled`")
            && e.contains("no collision-free path")
            && e.contains("64 attempts"),
        "{e}"
    );
}

#[test]
fn bad_generator_keys_are_refused_at_their_line() {
    let base = std::fs::read_to_string(format!(
        "{}/worlds/families/mixed.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let refuse = |from: &str, to: &str, words: &str| {
        let text = base.replace(from, to);
        assert_ne!(text, base, "{from}");
        let e = Family::parse(&text, "mixed.toml").unwrap_err().to_string();
        assert!(e.starts_with("mixed.toml:") && e.contains(words), "{e}");
    };
    refuse(
        "vertices = [3, 8]",
        "vertices = [2, 8]",
        "`polygons.vertices`",
    );
    refuse(
        "radius = [0.2, 0.5]",
        "radius = [0.5, 0.2]",
        "`circles.radius`",
    );
    refuse("gap = 0.4", "gap = -1.0", "`gap`");
    refuse("clearance = 0.7", "clearance = 0.1", "`clearance`");
    refuse("count = [1, 4]", "count = [1, 99]", "`rects.count`");
    refuse(
        "gap = 0.4",
        "gap = 0.4\nwobble = 1",
        "unknown field `wobble`",
    );
    let e = Family::parse(
        &base.replace("irregularity = 0.4", "irregularity = 3.0"),
        "mixed.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("mixed.toml:12:") && e.contains("`polygons.irregularity`"),
        "{e}"
    );
}

#[test]
fn shortest_paths_of_known_worlds() {
    // The walls only: the straight line from (1, 1) to within 0.15 m of (9, 9), 8 sqrt 2 - 0.15.
    let straight = 8.0 * 2f64.sqrt() - 0.15;
    let empty = shortest_path(&embedded("empty").unwrap(), 0.15, 0.15).unwrap();
    assert!(
        empty >= straight - 0.1 && empty <= straight * 1.03 + 0.1,
        "empty: {empty} against {straight}"
    );
    // A wall across the arena from y = 0 to 9 at x = 5, the start's side: around its top end.
    // A wall across the arena from y = 0 up to `top`, between (1, 1) and (9, 1).
    let wall_to = |top: f64| {
        World::parse(
            &format!("arena = {{ width = 10.0, height = 10.0 }}\nstart = {{ x = 1.0, y = 1.0 }}\ntarget = {{ x = 9.0, y = 1.0 }}\nrects = [ {{ x_min = 4.9, y_min = 0.0, x_max = 5.1, y_max = {top} }} ]\n"),
            "wall.toml",
            "wall",
        )
        .unwrap()
    };
    let wall = wall_to(9.0);
    // Up to the corner cleared by the radius, (4.75, 9.15), and down again to (9, 1) less 0.15.
    let corner = (4.75f64 - 1.0).hypot(9.15 - 1.0) + (9.0f64 - 5.25).hypot(1.0 - 9.15);
    let l = shortest_path(&wall, 0.15, 0.15).unwrap();
    assert!(
        l >= corner - 0.25 && l <= corner * 1.03 + 0.1,
        "wall: {l} against {corner}"
    );
    // A wall with no gap: no path.
    let closed = wall_to(9.8);
    assert_eq!(
        shortest_path(&closed, 0.15, 0.15),
        None,
        "a gap of 0.2 m stops a disc of 0.3 m"
    );
    // Every shipped world has a path, the dead end too.
    for name in ["empty", "sparse6", "dense12", "rooms", "trap"] {
        assert!(
            shortest_path(&embedded(name).unwrap(), 0.15, 0.15).is_some(),
            "{name}"
        );
    }
}

#[test]
fn spl_is_the_mean_of_success_weighted_by_path_length() {
    let record = |reached: bool, path_m: f64| {
        let units = (path_m * 65536.0) as u64;
        let mut r = TrialRecord {
            outcome: if reached {
                OUTCOME_REACHED
            } else {
                OUTCOME_TIMEOUT
            },
            decisions: 100,
            ..TrialRecord::default()
        };
        r.counts.path_lo = units as u32;
        r.counts.path_hi = (units >> 32) as u32;
        r
    };
    // l = 10 m for all: a path of 10 m counts 1, of 20 m counts 0.5, a failure 0; the fourth
    // instance's world has no known path and is left out.
    let records = [
        record(true, 10.0),
        record(true, 20.0),
        record(false, 5.0),
        record(true, 10.0),
    ];
    let shortest = [Some(10.0), Some(10.0), Some(10.0), None];
    let s = summarise(&records, 1, &[0, 1, 2, 3], 1, &shortest);
    let spl = s.trials[0].spl.unwrap();
    assert!((spl - 0.5).abs() < 1e-4, "{spl}");
    assert_eq!(summarise(&records, 1, &[0, 1], 1, &[]).trials[0].spl, None);
}

#[test]
fn a_curriculum_carries_the_memory_from_world_to_world() {
    use crate::batch::RunOptions;
    let family = shipped("forest");
    let worlds = |r| -> Vec<World> {
        family
            .worlds(r, &none)
            .unwrap()
            .into_iter()
            .map(|g| g.world)
            .collect()
    };
    let curriculum = |train: Vec<World>| crate::curriculum::Curriculum {
        train,
        eval: worlds(100..103),
        params: crate::model::params::Params {
            max_decisions: 3000,
            ..Default::default()
        },
        seeds: (0..8).collect(),
        eval_trials: 1,
        frozen: true,
        paired: false,
    };
    let options = RunOptions::default();
    let trained =
        crate::curriculum::run(&crate::backend::Cpu, &curriculum(worlds(0..4)), &options).unwrap();
    assert_eq!(trained.train.len(), 8 * 4);
    assert_eq!(trained.first_eval_trial, 4);
    // Trained and frozen, the memory is the last training trial's in every held-out world.
    for e in 0..3 {
        for s in 0..8 {
            assert_eq!(
                trained.eval[e * 8 + s].memory_code,
                trained.train[s * 4 + 3].memory_code,
                "seed {s} in held-out world {e}"
            );
        }
    }
    // Without training, the evaluation starts from each seed's fresh memory.
    let fresh =
        crate::curriculum::run(&crate::backend::Cpu, &curriculum(Vec::new()), &options).unwrap();
    assert!(fresh.train.is_empty());
    assert_eq!(fresh.first_eval_trial, 0);
    assert_ne!(fresh.eval, trained.eval);
}
