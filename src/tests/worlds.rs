//! Guards the world families and the shortest path: world `w` of a family is a pure function
//! of (family, w), whatever range it is drawn in; every generated world is a valid world with a
//! path; an unsolvable family is redrawn and then refused, naming the family and the
//! constraint; a bad generator key is refused at its line; the shortest path matches
//! hand-computed lengths; and SPL is the mean of `S l / max(p, l)`.

use crate::report::summarise;
use crate::tests::grid::{grid_shortest_path, CELL};
use amnav_engine::model::family::Family;
use amnav_engine::model::paths::shortest_path;
use amnav_engine::model::paths::shortest_route;
use amnav_engine::model::world::{embedded, World};
use amnav_kernel::layout::{TrialRecord, OUTCOME_REACHED, OUTCOME_TIMEOUT};
use std::f64::consts::PI;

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

/// A 10 m square world from (1, 5) to (9, 5) with the obstacles given (TOML lines).
fn across(obstacles: &str) -> World {
    World::parse(
        &format!("arena = {{ width = 10.0, height = 10.0 }}\nstart = {{ x = 1.0, y = 5.0 }}\ntarget = {{ x = 9.0, y = 5.0 }}\n{obstacles}\n"),
        "across.toml",
        "across",
    )
    .unwrap()
}

/// The length of a path that leaves `from` along the tangent to a disc of `r` about `corner`,
/// wraps it, and goes on level (as over a box's top, or a circle's): the tangent's length and
/// the arc from the tangent's heading to level.
fn tangent_and_arc(from: (f64, f64), corner: (f64, f64), r: f64) -> f64 {
    let (dx, dy) = (corner.0 - from.0, corner.1 - from.1);
    let d = dx.hypot(dy);
    let heading = dy.abs().atan2(dx.abs()) + (r / d).asin();
    (d * d - r * r).sqrt() + r * heading
}

#[test]
fn exact_shortest_paths_of_hand_made_worlds() {
    let (r, tr) = (0.15, 0.15);
    let near = |world: &World, hand: f64, what: &str| {
        let l = shortest_path(world, r, tr).unwrap();
        assert!(
            (l - hand).abs() < 1e-9,
            "{what}: {l} against {hand} by hand"
        );
    };
    // The walls only: the straight line from (1, 1) to within 0.15 m of (9, 9).
    near(&embedded("empty").unwrap(), 8.0 * 2f64.sqrt() - tr, "empty");
    // A circle of 1 m at (5, 5), grown to 1.15 m: a tangent, the arc over its top, a tangent.
    let circle = across("circles = [ { x = 5.0, y = 5.0, r = 1.0 } ]");
    near(
        &circle,
        2.0 * tangent_and_arc((1.0, 5.0), (5.0, 5.0), 1.15) - tr,
        "circle",
    );
    // A 2 m box at (4..6, 4..6): over its corner (4, 6), along its top pushed out by r, and
    // down past (6, 6); mirror images.
    let square = across("rects = [ { x_min = 4.0, y_min = 4.0, x_max = 6.0, y_max = 6.0 } ]");
    near(
        &square,
        2.0 * tangent_and_arc((1.0, 5.0), (4.0, 6.0), r) + 2.0 - tr,
        "box",
    );
    // A diamond across the line: over its top vertex (5, 6.5) alone, whose sector holds the
    // tangents (its edges are at 45 degrees, the tangents at about 22).
    let diamond =
        across("polygons = [ { points = [[5.0, 3.5], [6.5, 5.0], [5.0, 6.5], [3.5, 5.0]] } ]");
    near(
        &diamond,
        2.0 * tangent_and_arc((1.0, 5.0), (5.0, 6.5), r) - tr,
        "diamond",
    );
    // A wall from the floor to y = 9 at x = 4.9..5.1, from (1, 1) to (9, 1): up over its top.
    let wall_to = |top: f64| {
        World::parse(
            &format!("arena = {{ width = 10.0, height = 10.0 }}\nstart = {{ x = 1.0, y = 1.0 }}\ntarget = {{ x = 9.0, y = 1.0 }}\nrects = [ {{ x_min = 4.9, y_min = 0.0, x_max = 5.1, y_max = {top} }} ]\n"),
            "wall.toml",
            "wall",
        )
        .unwrap()
    };
    let wall = 2.0 * tangent_and_arc((1.0, 1.0), (4.9, 9.0), r) + 0.2 - tr;
    near(&wall_to(9.0), wall, "wall");
    // A gap of 0.2 m under the ceiling stops a disc of 0.3 m.
    assert_eq!(shortest_path(&wall_to(9.8), r, tr), None, "closed wall");
    // A target whose disc a grown tree covers in part: the path wraps the tree and stops where
    // its rim meets the target's disc, at (9 + 0.035 / 0.6, 5 + sqrt(0.0225 - (0.035 / 0.6)^2)).
    let tree = across("circles = [ { x = 8.85, y = 5.0, r = 0.1 } ]");
    let (c, rho) = ((8.85f64, 5.0f64), 0.25);
    let meet = (
        9.0 + 0.035 / 0.6,
        5.0 + (0.0225 - (0.035f64 / 0.6).powi(2)).sqrt(),
    );
    let d = c.0 - 1.0;
    let leave = PI - (rho / d).acos();
    let arrive = (meet.1 - c.1).atan2(meet.0 - c.0);
    near(
        &tree,
        (d * d - rho * rho).sqrt() + rho * (leave - arrive),
        "tree by the target",
    );
    // Every shipped world has a path, the dead end too.
    for name in ["empty", "sparse6", "dense12", "rooms", "trap"] {
        assert!(
            shortest_path(&embedded(name).unwrap(), r, tr).is_some(),
            "{name}"
        );
    }
}

#[test]
fn a_world_keeps_its_first_path_and_computes_others() {
    let w = embedded("dense12").unwrap();
    let first = w.shortest_path(0.15, 0.15);
    assert_eq!(first, shortest_path(&w, 0.15, 0.15));
    let copy = w.clone();
    assert_eq!(copy.shortest_path(0.15, 0.15), first);
    for (r, tr) in [(0.3, 0.15), (0.15, 0.5), (0.05, 0.15)] {
        assert_eq!(w.shortest_path(r, tr), shortest_path(&w, r, tr), "{r} {tr}");
        assert_ne!(w.shortest_path(r, tr), first, "{r} {tr}");
    }
}

#[test]
fn drawing_worlds_does_not_depend_on_the_thread_count() {
    let family = shipped("mixed");
    let draw = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| family.worlds(0..300, &none).unwrap())
            .into_iter()
            .map(|g| (g.world.text, g.shortest_path.to_bits(), g.redraws))
            .collect::<Vec<_>>()
    };
    assert_eq!(draw(1), draw(3));
}

/// The width of the doorway of a world of one wall (two rectangles in a line), or infinity.
fn door_width(world: &World) -> f64 {
    use amnav_engine::model::world::Shape;
    match world.shapes.as_slice() {
        [Shape::Rect {
            x_min: a0,
            y_min: b0,
            x_max: a1,
            y_max: b1,
        }, Shape::Rect {
            x_min: c0,
            y_min: d0,
            x_max: c1,
            y_max: d1,
        }] => [c0 - a1, a0 - c1, d0 - b1, b0 - d1]
            .into_iter()
            .fold(f64::NEG_INFINITY, f64::max),
        _ => f64::INFINITY,
    }
}

/// Every attempt the family draws for worlds `range`, as (world, attempt, world file), that
/// starts clear of the obstacles (the first half of the solvability rule).
fn attempts(family: &Family, range: std::ops::Range<u32>) -> Vec<(u32, u32, World)> {
    let mut all = Vec::new();
    for w in range {
        let kept = family
            .world(w)
            .map_or(amnav_engine::model::family::MAX_ATTEMPTS - 1, |g| g.redraws);
        for a in 0..=kept {
            let world = World::parse(&family.draw_world(w, a), "attempt", "attempt").unwrap();
            if world.check_start(family.robot_radius).is_ok() {
                all.push((w, a, world));
            }
        }
    }
    all
}

#[test]
fn the_exact_path_is_never_longer_than_the_grid_and_within_its_error() {
    use rayon::prelude::*;
    let narrow = Family::parse(&WALLED.replace("DOOR", "[0.2, 0.45]"), "walled.toml").unwrap();
    let mut families: Vec<(String, Family, u32)> = ["forest", "dense-forest", "rooms", "mixed"]
        .iter()
        .map(|n| (n.to_string(), shipped(n), 2000))
        .collect();
    families.push(("walled (doors 0.2-0.45 m)".into(), narrow, 200));
    for (name, family, worlds) in &families {
        let tried = attempts(family, 0..*worlds);
        let r = family.robot_radius;
        // (world, attempt, exact (length, segments), grid length)
        type Found = (u32, u32, Option<(f64, usize)>, Option<f64>);
        let found: Vec<Found> = tried
            .par_iter()
            .map(|(w, a, world)| {
                let exact = shortest_route(world, r, 0.15).map(|e| (e.length, e.segments));
                (*w, *a, exact, grid_shortest_path(world, r, 0.15))
            })
            .collect();
        let mut missed = Vec::new();
        let mut worst = 0f64;
        for &(w, a, exact, grid) in &found {
            match (exact, grid) {
                (Some((l, segments)), Some(g)) => {
                    // The grid's stated error: 2.7% for its 16 directions, and a cell's
                    // diagonal for each end and for each corner or tree the path wraps.
                    let error = 0.027 * l + CELL * 2f64.sqrt() * (segments + 1) as f64;
                    assert!(
                        l <= g + 1e-9 && g <= l + error,
                        "{name} world {w} attempt {a}: exact {l}, grid {g}, {segments} segments"
                    );
                    worst = worst.max((g - l) / error);
                }
                (None, None) => {}
                (Some((l, _)), None) => {
                    // The grid may miss a passage narrower than the disc plus a cell or two.
                    let door = door_width(&tried.iter().find(|t| (t.0, t.1) == (w, a)).unwrap().2);
                    assert!(
                        (2.0 * r..2.0 * r + 2.0 * CELL).contains(&door),
                        "{name} world {w} attempt {a}: a door of {door} m"
                    );
                    missed.push(format!(
                        "world {w} attempt {a} (door {door:.3} m, path {l:.3} m)"
                    ));
                }
                (None, Some(g)) => panic!("{name} world {w} attempt {a}: grid {g}, exact none"),
            }
        }
        println!(
            "{name}: {} attempts of {worlds} worlds; the grid's excess at most {:.0}% of its stated error; it missed the narrow passage of {}: {}",
            found.len(),
            100.0 * worst,
            missed.len(),
            missed.join(", ")
        );
        if !name.starts_with("walled") {
            assert!(missed.is_empty(), "{name}: {missed:?}");
        }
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
    use amnav_engine::batch::RunOptions;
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
        params: amnav_engine::model::params::Params {
            max_decisions: 3000,
            ..Default::default()
        },
        seeds: (0..8).collect(),
        eval_trials: 1,
        frozen: true,
        paired: false,
    };
    let options = RunOptions::default();
    let trained = crate::curriculum::run(
        &amnav_engine::backend::Cpu,
        &curriculum(worlds(0..4)),
        &options,
    )
    .unwrap();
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
    let fresh = crate::curriculum::run(
        &amnav_engine::backend::Cpu,
        &curriculum(Vec::new()),
        &options,
    )
    .unwrap();
    assert!(fresh.train.is_empty());
    assert_eq!(fresh.first_eval_trial, 0);
    assert_ne!(fresh.eval, trained.eval);
}
