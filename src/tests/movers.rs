//! Guards the movers: a mover's place at decision `t` is the one its documented arithmetic
//! gives, computed here by hand on each segment, at each turn of a bounce, at a loop's wrap,
//! from a phase, and past `t * step = 2^32`; the engine's is read back through a robot that
//! stands still and watches it with one ray (`probe`, which the GPU suite runs on each API).
//! Bad motions are refused in one line naming the file, the obstacle and the key, and a mover
//! through the start or the target is refused.

use amnav_engine::batch::{Batch, Job};
use amnav_engine::model::params::Params;
use amnav_engine::model::world::World;
use amnav_engine::session::{Session, SessionBackend};
use amnav_kernel::layout::State;

/// A 20 x 10 m arena with one box, x 3..9, y 2..6, moving along `motion`'s keys from its
/// first point (4, 5). The robot stands at (1, 5) facing +x, or at (6.5, 1) facing +y, and
/// its one ray reads the box's near face: x 3 m + dx, or y 2 m + dy.
fn probe_world(motion: &str, facing_y: bool) -> World {
    let (start, target) = if facing_y {
        (
            "{ x = 6.5, y = 1.0, heading = 90.0 }",
            "{ x = 19.0, y = 9.0 }",
        )
    } else {
        (
            "{ x = 1.0, y = 5.0, heading = 0.0 }",
            "{ x = 1.0, y = 1.0 }",
        )
    };
    let text = format!(
        "name = \"probe\"\narena = {{ width = 20.0, height = 10.0 }}\nstart = {start}\n\
         target = {target}\nrects = [\n  {{ x_min = 3.0, y_min = 2.0, x_max = 9.0, y_max = 6.0, \
         path = [[4.0, 5.0], [7.0, 5.0], [7.0, 7.0]], {motion} }},\n]\n"
    );
    World::parse(&text, "probe.toml", "probe").unwrap()
}

/// The motions probed: a bounce at 0.5 m/s, a loop from a quarter of its cycle at 0.5 m/s,
/// and a bounce at 2 m/s (under dt = 0.5 s, a step of 2^16: `t * step` passes 2^32).
const MOTIONS: [&str; 3] = [
    "speed = 0.5, motion = \"bounce\"",
    "speed = 0.5, motion = \"loop\", phase = 0.25",
    "speed = 2.0",
];

/// The decisions at which the probe reads the movers.
pub(crate) const PROBED: [u32; 12] = [
    100, 300, 301, 400, 500, 501, 646, 800, 1000, 1001, 70004, 70009,
];

/// A robot that stands still (both wheels at 0), senses 5 m with one ray and learns nothing.
fn still_robot(dt: f64) -> Params {
    Params {
        v_high: 0.0,
        v_low: 0.0,
        dt,
        sensor_range: 5.0,
        rays: 1,
        learn: false,
        max_decisions: 70_010,
        trials: 1,
        ..Params::default()
    }
}

/// For each motion, each decision of [`PROBED`] (the fast one's last two only, the others'
/// first ten): the box's offset (dx, dy) in length units as the engine placed it, read back
/// from the two robots' front readings.
pub(crate) fn probe(backend: SessionBackend) -> Vec<(usize, u32, (i32, i32))> {
    let mut worlds = Vec::new();
    for motion in MOTIONS {
        worlds.push(probe_world(motion, false));
        worlds.push(probe_world(motion, true));
    }
    let jobs = (0..6)
        .map(|w| Job {
            robot: 0,
            world: w,
            params: (w >= 4) as usize,
            seed: 1,
        })
        .collect();
    let batch = Batch {
        worlds,
        params: vec![still_robot(0.02), still_robot(0.5)],
        jobs,
    };
    let mut session = Session::memory(batch, backend).unwrap();
    // Where the robots sense: x 1 m + radius, and y 1 m + radius.
    let near = 65536 + 9830;
    let mut made = 0;
    let mut seen = Vec::new();
    for t in PROBED {
        // After n steps the readings are those of the look at decision n - 1.
        session.advance(t + 1 - made).unwrap();
        made = t + 1;
        let states: Vec<State> = session.states().unwrap();
        for m in 0..3 {
            if (m == 2) != (t > 10_000) {
                continue;
            }
            let dx = states[2 * m].readings[1] + near - 3 * 65536;
            let dy = states[2 * m + 1].readings[1] + near - 2 * 65536;
            seen.push((m, t, (dx, dy)));
        }
    }
    seen
}

/// The offsets by hand: `s = (phase + t * step) mod cycle`, folded back past the path's end
/// for a bounce, on the segment that holds it.
pub(crate) fn by_hand(m: usize, t: u32) -> (i32, i32) {
    // The path's points from the first, (4, 5): (0, 0), (3 m, 0), (3 m, 2 m).
    let (seg1, seg2) = (3 * 65536u64, 2 * 65536u64);
    let length = seg1 + seg2;
    // The loop's way back, (3 m, 2 m) to (0, 0): sqrt(13) m, rounded to length units.
    let back = (13f64.sqrt() * 65536.0).round() as u64;
    assert_eq!(back, 236293);
    // floor(0.5 m/s * dt): 32768 * round(0.02 * 2^30) / 2^30 = 655.36, so 655; and at 2 m/s
    // under dt = 0.5 s, exactly 65536.
    let step = if m == 2 { 65536 } else { 655 };
    let cycle = if m == 1 { length + back } else { 2 * length };
    let phase = if m == 1 { cycle / 4 } else { 0 };
    let mut s = (phase + t as u64 * step) % cycle;
    if m != 1 && s > length {
        s = cycle - s;
    }
    if s < seg1 {
        (s as i32, 0)
    } else if s < length {
        (seg1 as i32, (s - seg1) as i32)
    } else {
        // Along the way back, from (3 m, 2 m) by the Q30 direction (-3, -2) / sqrt(13).
        let d = (s - length) as i64;
        let q = |v: f64| (v / 13f64.sqrt() * (1u64 << 30) as f64).round() as i64;
        (
            (seg1 as i64 + ((d * q(-3.0)) >> 30)) as i32,
            (seg2 as i64 + ((d * q(-2.0)) >> 30)) as i32,
        )
    }
}

#[test]
fn the_hand_offsets_are_those_of_the_documented_arithmetic() {
    // The bounce: on the first segment, at its end, on the second, past the path's end and
    // back, and back at its start over a cycle.
    assert_eq!(by_hand(0, 100), (65500, 0));
    assert_eq!(by_hand(0, 300), (196500, 0));
    assert_eq!(by_hand(0, 301), (196608, 547));
    assert_eq!(by_hand(0, 500), (196608, 130892));
    assert_eq!(by_hand(0, 501), (196608, 130597));
    assert_eq!(by_hand(0, 800), (131360, 0));
    assert_eq!(by_hand(0, 1001), (295, 0));
    // The loop from a quarter of its cycle (140,993 of 563,973): on its second segment at
    // 100, on its way back to the first point at 400, and wrapped past it at 646.
    assert_eq!(by_hand(1, 100), (196608, 9885));
    assert_eq!(by_hand(1, 400), (196608 - 62665, 131072 - 41777));
    assert_eq!(by_hand(1, 646), (150, 0));
    // Past t * step = 2^32: 70,004 steps of 2^16 are 7,000 cycles and 4 steps.
    assert_eq!(by_hand(2, 70004), (196608, 65536));
    assert_eq!(by_hand(2, 70009), (65536, 0));
}

#[test]
fn the_cpu_path_places_movers_as_by_hand() {
    let seen = probe(SessionBackend::Cpu);
    assert_eq!(seen.len(), 2 * 10 + 2);
    for (m, t, offset) in seen {
        assert_eq!(offset, by_hand(m, t), "motion {m} at decision {t}");
    }
}

/// The first line of the error of a world whose first rect has `keys`.
fn refusal(keys: &str) -> String {
    let text = format!(
        "name = \"bad\"\narena = {{ width = 10.0, height = 10.0 }}\n\
         start = {{ x = 1.0, y = 5.0 }}\ntarget = {{ x = 9.0, y = 5.0 }}\n\
         circles = [ {{ x = 5.0, y = 9.0, r = 0.2 }} ]\n\
         rects = [\n  {{ x_min = 4.0, y_min = 1.0, x_max = 4.5, y_max = 1.5, {keys} }},\n]\n"
    );
    let world = World::parse(&text, "bad.toml", "bad");
    match world.and_then(|w| w.check_start(0.15)) {
        Ok(()) => panic!("`{keys}` was accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_motions_are_refused_naming_the_file_the_obstacle_and_the_key() {
    let cases = [
        (
            "path = [[4.2, 1.2]], speed = 0.3",
            "rect 1: `path`: a path needs at least two points",
        ),
        (
            "path = [[4.2, 1.2], [4.2, 3.0]], speed = 0.0",
            "rect 1: `speed`: 0 is not a speed above 0",
        ),
        (
            "path = [[4.2, 1.2], [4.2, 3.0]], speed = -1.0",
            "rect 1: `speed`: -1 is not a speed",
        ),
        (
            "path = [[4.2, 1.2], [4.2, 3.0]], speed = nan",
            "rect 1: `speed`: NaN is not a speed",
        ),
        (
            "path = [[4.2, 1.2], [4.2, 3.0]], speed = 2.5",
            "at most 2 m/s",
        ),
        (
            "path = [[4.2, 1.2], [4.2, 3.0]]",
            "rect 1: `speed`: a mover needs a speed",
        ),
        (
            "path = [[4.2, 1.2], [4.2, 12.0]], speed = 0.3",
            "rect 1: `path`: point 2 (4.2, 12) lies outside the arena",
        ),
        (
            "path = [[4.2, 1.2], [4.2, 9.9]], speed = 0.3",
            "rect 1: `path`: at point 2 the obstacle is not wholly inside the arena",
        ),
        (
            "path = [[4.2, 1.2], [4.2, 1.2]], speed = 0.3",
            "rect 1: `path`: points 1 and 2 are the same point",
        ),
        ("speed = 0.3", "rect 1: `speed` needs a `path`"),
        (
            "path = [[4.2, 1.2], [4.2, 3.0]], speed = 0.3, phase = 1.0",
            "rect 1: `phase`: 1 is not a fraction",
        ),
        (
            "path = [[4.2, 1.2], [4.2, 3.0]], speed = 0.3, motion = \"zigzag\"",
            "unknown variant `zigzag`",
        ),
        (
            "path = [[4.2, 1.2], [4.2, 3.0]], speed = 0.3, wobble = 1",
            "unknown field `wobble`",
        ),
        (
            "path = [[4.2, 1.2], [1.2, 4.8]], speed = 0.3",
            "rect 1 (mover 1): `path`: it passes within the robot's radius (0.15 m) of the start",
        ),
        (
            "path = [[4.2, 1.2], [8.8, 4.9]], speed = 0.3",
            "of the target",
        ),
    ];
    for (keys, want) in cases {
        let got = refusal(keys);
        assert!(
            got.starts_with("bad.toml:7: ") || got.starts_with("bad.toml:6: "),
            "{keys}: {got}"
        );
        assert!(got.contains(want), "{keys}: {got}");
        assert_eq!(got.lines().count(), 1, "{got}");
    }
    // A mover that starts over the start, or over the target, is named as a mover.
    for (x, end) in [("1.2", "start"), ("8.8", "target")] {
        let text = format!(
            "arena = {{ width = 10.0, height = 10.0 }}\nstart = {{ x = 1.0, y = 5.0 }}\n\
             target = {{ x = 9.0, y = 5.0 }}\ncircles = [\n  {{ x = {x}, y = 5.0, r = 0.3, \
             path = [[{x}, 5.0], [{x}, 9.0]], speed = 0.3 }},\n]\n"
        );
        let got = World::parse(&text, "over.toml", "over")
            .and_then(|w| w.check_start(0.15))
            .unwrap_err()
            .to_string();
        assert!(
            got.starts_with("over.toml:5: circle 1 (mover 1): `path`: it passes within")
                && got.contains(&format!("of the {end}, 0 m from it")),
            "{got}"
        );
    }
    let many: Vec<String> = (0..17).map(|k| format!("[{}.0, 1.0]", k % 2 + 4)).collect();
    let got = refusal(&format!("path = [{}], speed = 0.3", many.join(", ")));
    assert!(
        got.contains("a path may give at most 16 points, this one gives 17"),
        "{got}"
    );
}

#[test]
fn a_world_that_stands_still_compiles_as_before_movers() {
    // Every shipped world but crossing: no mover, no waypoint, and the header's mover words 0,
    // so the tables both paths read are those of before.
    for (name, _) in amnav_engine::model::world::EMBEDDED_WORLDS {
        let w = amnav_engine::model::world::embedded(name).unwrap();
        if *name == "crossing" {
            assert_eq!((w.movers.len(), w.waypoints.len()), (1, 2));
            continue;
        }
        assert!(w.movers.is_empty() && w.waypoints.is_empty(), "{name}");
        assert_eq!((w.header.first_mover, w.header.mover_count), (0, 0));
        assert!(w.obstacles.iter().all(|o| o.mover == 0 && o._pad0 == 0));
    }
}

#[test]
fn the_mover_knobs_turn_a_family_s_movers_and_name_themselves_when_refused() {
    use amnav_engine::model::family::Family;
    let text = include_str!("../../worlds/families/traffic.toml");
    let mut traffic = Family::parse(text, "traffic.toml").unwrap();
    traffic.set("movers", "5").unwrap();
    traffic.set("mover_speed", "0.4").unwrap();
    let worlds = traffic.worlds(0..50, &|| {}).unwrap();
    // Five a world, each at 0.4 m/s (unless no place clear of the ends was found for one).
    assert!(worlds.iter().filter(|g| g.world.movers.len() == 5).count() >= 45);
    for g in &worlds {
        assert!(g.world.motions.iter().flatten().all(|m| m.speed == 0.4));
        g.world.check_start(0.15).unwrap();
        // The world file the family writes (a run folder keeps it) is the world drawn.
        let again = World::parse(&g.world.text, "again.toml", "again").unwrap();
        assert_eq!(again.fingerprint(), g.world.fingerprint());
        // The same motions, but for the lines errors name (a family names its lists').
        let keys = |w: &World| -> Vec<Option<String>> {
            w.motions
                .iter()
                .map(|m| m.as_ref().map(|m| m.keys()))
                .collect()
        };
        assert_eq!(keys(&again), keys(&g.world));
    }
    let bad = |key: &str, value: &str, family: &mut Family| {
        family.set(key, value).unwrap_err().to_string()
    };
    assert!(bad("movers", "2.5", &mut traffic).contains("family.movers"));
    assert!(bad("movers", "17", &mut traffic).contains("outside 0 to 16"));
    assert!(bad("mover_speed", "3", &mut traffic).contains("family.mover_speed"));
    let mut forest = Family::parse(
        include_str!("../../worlds/families/forest.toml"),
        "forest.toml",
    )
    .unwrap();
    let got = bad("mover_speed", "0.2", &mut forest);
    assert!(got.contains("the family `forest` draws no movers"), "{got}");
}

/// Seed 1 in crossing, one trial of the default preset, traced: the robot drives along y = 5
/// towards the target and the mover comes up x = 5 m across its way.
pub(crate) fn crossing_batch() -> Batch {
    let world = amnav_engine::model::world::embedded("crossing").unwrap();
    let params = Params {
        trials: 1,
        ..Params::default()
    };
    Batch::seeds(world, params, [1])
}

#[test]
fn a_mover_across_the_way_is_met_punished_and_retreated_from() {
    use amnav_kernel::layout::{KIND_OBSTACLE, OUTCOME_REACHED};
    let batch = crossing_batch();
    let world = &batch.worlds[0];
    let compiled = batch.compile().unwrap();
    let out = super::run_cpu(
        &compiled,
        &[0],
        &amnav_engine::progress::Progress::silent(),
        super::Setup::default(),
    );
    let trace = &out.traces[&0];
    let m = 65536.0;
    // The first punishment for an obstacle: the only obstacle is the mover, so it is the
    // mover's, met where the hand puts it (x = 5 m, y = 1.5 m + 393 length units a decision).
    let first = trace
        .iter()
        .position(|e| e.kind == KIND_OBSTACLE)
        .expect("punished");
    let e = &trace[first];
    let mover_y = 1.5 + (393 * e.decision) as f64 / m;
    assert_eq!(world.offsets_at(e.decision, 0.02)[0], (0.0, mover_y - 1.5));
    let (x, y) = (e.x as f64 / m, e.y as f64 / m);
    let apart = (x - 5.0).hypot(y - mover_y);
    // Within the sonar's reach of the mover's edge: 0.4 m radius, the robot's 0.15, range 0.4.
    assert!(
        apart < 0.95,
        "decision {}: {apart:.3} m from the mover",
        e.decision
    );
    assert!(
        x > 3.5 && x < 5.0 && (y - 5.0).abs() < 0.3,
        "on its way: ({x:.3}, {y:.3})"
    );
    // It retreats: the next decision starts further back from the mover.
    let next = &trace[first + 1];
    let back = (next.x as f64 / m - 5.0).hypot(next.y as f64 / m - mover_y);
    assert!(
        next.x < e.x && back > apart,
        "retreated: {back:.3} m, from {apart:.3}"
    );
    let record = out.record(0, 0);
    assert!(record.counts.retreats >= 1 && record.counts.obstacle_punishments >= 1);
    assert_eq!(record.outcome, OUTCOME_REACHED);
    // The same world with its mover standing where it starts: no obstacle punishment at all.
    let text = world.text.replace(
        ", path = [[5.0, 1.5], [5.0, 8.5]], speed = 0.3, motion = \"bounce\"",
        "",
    );
    let still = World::parse(&text, "still", "still").unwrap();
    assert!(still.movers.is_empty());
    let batch = Batch::seeds(still, batch.params[0].clone(), [1]);
    let compiled = batch.compile().unwrap();
    let out = super::run_cpu(
        &compiled,
        &[0],
        &amnav_engine::progress::Progress::silent(),
        super::Setup::default(),
    );
    assert_eq!(out.record(0, 0).counts.obstacle_punishments, 0);
}
