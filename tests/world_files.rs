//! Guards world-file validation (SPEC section 1): every refusal names the file, the line and
//! the reason, and the shipped worlds are valid.

use amnav::Error;
use amnav::{World, EMBEDDED_WORLDS};

const HEAD: &str = "arena = { width = 10.0, height = 10.0 }\nstart = { x = 1.0, y = 1.0, heading = 0.0 }\ntarget = { x = 9.0, y = 9.0 }\n";

/// Parses `text` and returns the refusal's line and reason.
fn refusal(text: &str) -> (usize, String) {
    match World::parse(text, "bad.toml", "bad") {
        Err(Error::World { file, line, reason }) => {
            assert_eq!(file, "bad.toml");
            let shown = Error::World {
                file: file.clone(),
                line,
                reason: reason.clone(),
            }
            .to_string();
            assert!(shown.starts_with(&format!("bad.toml:{line}: ")), "{shown}");
            (line, reason)
        }
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("accepted:\n{text}"),
    }
}

fn assert_refused(text: &str, line: usize, words: &str) {
    let (got_line, reason) = refusal(text);
    assert_eq!(got_line, line, "line of `{reason}`");
    assert!(reason.contains(words), "`{reason}` should say `{words}`");
}

#[test]
fn a_number_that_is_not_finite() {
    assert_refused(
        &format!("{HEAD}circles = [\n  {{ x = nan, y = 2.0, r = 0.5 }},\n]\n"),
        5,
        "not finite",
    );
    assert_refused(
        "arena = { width = inf, height = 10.0 }\nstart = { x = 1.0, y = 1.0 }\ntarget = { x = 9.0, y = 9.0 }\n",
        1,
        "not finite",
    );
}

#[test]
fn an_obstacle_not_wholly_inside_the_arena() {
    assert_refused(
        &format!("{HEAD}circles = [\n  {{ x = 9.8, y = 5.0, r = 0.5 }},\n]\n"),
        5,
        "not wholly inside",
    );
    assert_refused(
        &format!(
            "{HEAD}rects = [\n  {{ x_min = 9.0, y_min = 1.0, x_max = 10.5, y_max = 2.0 }},\n]\n"
        ),
        5,
        "not wholly inside",
    );
    assert_refused(
        &format!(
            "{HEAD}polygons = [\n  {{ points = [[5.0, 5.0], [6.0, 5.0], [5.5, -1.0]] }},\n]\n"
        ),
        5,
        "not wholly inside",
    );
}

#[test]
fn a_polygon_that_is_not_convex() {
    // An arrowhead (concave) and a pentagram (every turn to the left, but it winds twice).
    assert_refused(
        &format!("{HEAD}polygons = [\n  {{ points = [[4.0, 4.0], [6.0, 4.0], [5.0, 5.0], [6.0, 6.0], [4.0, 6.0]] }},\n]\n"),
        5,
        "not convex",
    );
    let star: Vec<String> = (0..5)
        .map(|k| {
            let a = (90.0 + 144.0 * k as f64).to_radians();
            format!("[{:.4}, {:.4}]", 5.0 + a.cos(), 5.0 + a.sin())
        })
        .collect();
    assert_refused(
        &format!(
            "{HEAD}polygons = [\n  {{ points = [{}] }},\n]\n",
            star.join(", ")
        ),
        5,
        "not convex",
    );
}

#[test]
fn a_polygon_with_fewer_than_three_distinct_vertices() {
    assert_refused(
        &format!("{HEAD}polygons = [\n  {{ points = [[4.0, 4.0], [5.0, 5.0], [6.0, 6.0], [4.0, 4.0]] }},\n]\n"),
        5,
        "at least 3 distinct vertices",
    );
    assert_refused(
        &format!("{HEAD}\n\npolygons = [ {{ points = [[4.0, 4.0], [4.0, 4.0], [5.0, 4.0]] }} ]\n"),
        6,
        "at least 3 distinct vertices",
    );
}

#[test]
fn either_orientation_and_collinear_vertices_are_accepted() {
    let ccw = World::parse(
        &format!("{HEAD}polygons = [ {{ points = [[4.0, 4.0], [5.0, 4.0], [6.0, 4.0], [6.0, 6.0], [4.0, 6.0], [4.0, 6.0]] }} ]\n"),
        "ok.toml",
        "ok",
    )
    .unwrap();
    let cw = World::parse(
        &format!("{HEAD}polygons = [ {{ points = [[4.0, 6.0], [6.0, 6.0], [6.0, 4.0], [4.0, 4.0]] }} ]\n"),
        "ok.toml",
        "ok",
    )
    .unwrap();
    assert_eq!(
        ccw.obstacles[0].edge_count, 4,
        "the collinear and repeated vertices are dropped"
    );
    assert_eq!(cw.obstacles[0].edge_count, 4);
    let rect = World::parse(
        &format!("{HEAD}rects = [ {{ x_min = 4.0, y_min = 4.0, x_max = 6.0, y_max = 6.0 }} ]\n"),
        "ok.toml",
        "ok",
    )
    .unwrap();
    assert_eq!(
        rect.edges, ccw.edges,
        "a rect is its four edges, counter-clockwise"
    );
}

#[test]
fn a_start_closer_than_the_radius() {
    let near_circle = World::parse(
        &format!("{HEAD}circles = [ {{ x = 1.5, y = 1.0, r = 0.36 }} ]\n"),
        "bad.toml",
        "bad",
    )
    .unwrap();
    let e = near_circle.check_start(0.15).unwrap_err().to_string();
    assert!(
        e.starts_with("bad.toml:2: the start lies closer than the robot's radius"),
        "{e}"
    );
    assert!(
        near_circle.check_start(0.13).is_ok(),
        "0.14 m of clearance suffices for 0.13 m"
    );
    let near_wall = World::parse(
        "arena = { width = 10.0, height = 10.0 }\ntarget = { x = 9.0, y = 9.0 }\nstart = { x = 0.1, y = 1.0 }\n",
        "bad.toml",
        "bad",
    )
    .unwrap();
    let e = near_wall.check_start(0.15).unwrap_err().to_string();
    assert!(e.starts_with("bad.toml:3: the start lies closer"), "{e}");
}

#[test]
fn a_target_inside_an_obstacle() {
    assert_refused(
        &format!("{HEAD}circles = [\n  {{ x = 9.0, y = 8.8, r = 0.5 }},\n]\n"),
        5,
        "target lies inside",
    );
    assert_refused(
        &format!("{HEAD}\nrects = [ {{ x_min = 8.0, y_min = 8.0, x_max = 9.5, y_max = 9.5 }} ]\n"),
        5,
        "target lies inside",
    );
}

#[test]
fn a_start_or_target_outside_the_arena() {
    assert_refused(
        "arena = { width = 10.0, height = 10.0 }\nstart = { x = 11.0, y = 1.0 }\ntarget = { x = 9.0, y = 9.0 }\n",
        2,
        "start lies outside",
    );
    assert_refused(
        "arena = { width = 10.0, height = 10.0 }\nstart = { x = 1.0, y = 1.0 }\ntarget = { x = 9.0, y = -9.0 }\n",
        3,
        "target lies outside",
    );
}

#[test]
fn more_obstacles_than_the_limit() {
    let circles: Vec<String> = (0..65)
        .map(|i| {
            format!(
                "  {{ x = {}, y = {}, r = 0.05 }},",
                2.0 + 0.5 * (i % 13) as f64,
                2.0 + 0.5 * (i / 13) as f64
            )
        })
        .collect();
    assert_refused(
        &format!("{HEAD}circles = [\n{}\n]\n", circles.join("\n")),
        5,
        "more than the limit of 64",
    );
    let ok: Vec<String> = circles[..64].to_vec();
    assert!(World::parse(
        &format!("{HEAD}circles = [\n{}\n]\n", ok.join("\n")),
        "ok.toml",
        "ok"
    )
    .is_ok());
}

#[test]
fn an_arena_larger_than_the_format_allows() {
    assert_refused(
        "arena = { width = 2000.0, height = 10.0 }\nstart = { x = 1.0, y = 1.0 }\ntarget = { x = 9.0, y = 9.0 }\n",
        1,
        "larger than the number format allows",
    );
}

#[test]
fn an_unknown_key() {
    assert_refused(
        &format!("{HEAD}\ncircels = []\n"),
        5,
        "unknown field `circels`",
    );
    assert_refused(
        &format!("{HEAD}circles = [\n  {{ x = 5.0, y = 5.0, radius = 0.5 }},\n]\n"),
        5,
        "unknown field `radius`",
    );
}

#[test]
fn a_syntax_error_names_its_line() {
    assert_refused(
        &format!("{HEAD}circles = [\n  {{ x = 5.0, y = }},\n]\n"),
        5,
        "",
    );
}

#[test]
fn the_shipped_worlds_are_valid() {
    let counts = [
        ("empty", 0),
        ("sparse6", 6),
        ("dense12", 12),
        ("rooms", 5),
        ("trap", 3),
    ];
    for ((name, text), (want_name, count)) in EMBEDDED_WORLDS.iter().zip(counts) {
        assert_eq!(*name, want_name);
        let w = World::parse(text, name, name).unwrap();
        w.check_start(0.15).unwrap();
        assert_eq!(w.obstacles.len(), count, "{name}");
        assert_eq!(
            (w.width, w.height, w.start, w.target),
            (10.0, 10.0, (1.0, 1.0, 0.0), (9.0, 9.0))
        );
    }
    let on_disk = World::load(std::path::Path::new(&format!(
        "{}/worlds/rooms.toml",
        crate::ROOT
    )))
    .unwrap();
    let polygons = on_disk
        .shapes
        .iter()
        .filter(|s| matches!(s, amnav::Shape::Polygon { .. }))
        .count();
    assert!(polygons >= 2, "rooms has at least two convex polygons");
}

#[test]
fn a_point_is_exactly_two_numbers() {
    assert_refused(
        &format!("{HEAD}[[polygons]]\npoints = [[3.0, 3.0], [4.0, 3.0, 1.0], [4.0, 4.0]]\n"),
        4,
        "point 2 of the polygon has 3 numbers; a point is [x, y]",
    );
    assert_refused(
        &format!("{HEAD}[[polygons]]\npoints = [[3.0, 3.0, \"junk\", {{a = 1}}], [4.0, 3.0], [4.0, 4.0]]\n"),
        5,
        "invalid type: string \"junk\", expected f64",
    );
    assert_refused(
        &format!("{HEAD}[[polygons]]\npoints = [[3.0], [4.0, 3.0], [4.0, 4.0]]\n"),
        4,
        "point 1 of the polygon has 1 numbers",
    );
}

#[test]
fn a_polygon_over_the_vertex_limit_says_so_before_convexity() {
    // 10,000 vertices on a circle: convex, but over the limit of 16.
    let points: Vec<String> = (0..10_000)
        .map(|k| {
            let t = k as f64 / 10_000.0 * std::f64::consts::TAU;
            format!("[{:.6}, {:.6}]", 5.0 + 2.0 * t.cos(), 5.0 + 2.0 * t.sin())
        })
        .collect();
    assert_refused(
        &format!("{HEAD}[[polygons]]\npoints = [{}]\n", points.join(", ")),
        4,
        "a polygon may have at most 16 vertices, this one gives 10000",
    );
    // 20 distinct vertices, not collinear: over the limit once the repeats are dropped.
    let points: Vec<String> = (0..20)
        .map(|k| {
            let t = k as f64 / 20.0 * std::f64::consts::TAU;
            format!("[{:.6}, {:.6}]", 5.0 + 2.0 * t.cos(), 5.0 + 2.0 * t.sin())
        })
        .collect();
    assert_refused(
        &format!("{HEAD}[[polygons]]\npoints = [{}]\n", points.join(", ")),
        4,
        "a polygon may have at most 16 vertices, this one has 20",
    );
}

#[test]
fn dotted_keys_are_toml_and_are_accepted() {
    let w = World::parse(
        "arena.width = 10.0\narena.height = 8.0\nstart.x = 1.0\nstart.y = 1.0\ntarget = { x = 9.0, y = 7.0 }\n",
        "dotted.toml",
        "dotted",
    )
    .unwrap();
    assert_eq!((w.width, w.height, w.target), (10.0, 8.0, (9.0, 7.0)));
}

#[test]
fn a_syntax_error_is_one_line() {
    let (line, reason) = refusal("arena = { width = 10.0, height = 10.0 \nstart = 3\n");
    assert_eq!(line, 2);
    assert!(!reason.contains('\n'), "{reason}");
    assert!(reason.contains("expected `,`"), "{reason}");
}

#[test]
fn a_huge_world_file_is_refused_before_it_is_parsed() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("huge.toml");
    let mut text = HEAD.to_string();
    while text.len() <= 2 << 20 {
        text += "[[circles]]\nx = 5.0\ny = 5.0\nr = 0.1\n";
    }
    std::fs::write(&path, &text).unwrap();
    let e = World::load(&path).unwrap_err().to_string();
    assert!(
        e.contains("more than the 1048576 an input file may hold"),
        "{e}"
    );
}

use proptest::prelude::*;

/// Pieces of world files, to be glued into TOML-like text that is mostly wrong.
const PIECES: [&str; 24] = [
    "arena = { width = 10.0, height = 10.0 }\n",
    "start = { x = 1.0, y = 1.0 }\n",
    "target = { x = 9.0, y = 9.0 }\n",
    "[[circles]]\n",
    "x = 5.0\n",
    "y = 5.0\n",
    "r = 0.5\n",
    "[[rects]]\n",
    "x_min = 2.0\nx_max = 3.0\ny_min = 2.0\ny_max = 3.0\n",
    "[[polygons]]\n",
    "points = [[3.0, 3.0], [4.0, 3.0], [4.0, 4.0]]\n",
    "points = [[3.0, 3.0, 1.0], []]\n",
    "name = \"x\"\n",
    "arena.width = 1e308\n",
    "start.heading = nan\n",
    "r = -1.0\n",
    "[",
    "]",
    "{",
    "= =",
    "\"",
    "x = inf\n",
    "\n",
    "polygons = [{ points = [[1.0, 1.0], [1.0, 1.0], [1.0, 1.0]] }]\n",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    /// The world and family parsers never panic on arbitrary bytes: every input is a world
    /// or an error.
    #[test]
    fn the_parsers_never_panic_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = World::parse(&text, "fuzz.toml", "fuzz");
        let _ = amnav::Family::parse(&text, "fuzz.toml");
    }

    /// Nor on TOML-like text glued from the pieces of world files.
    #[test]
    fn the_parsers_never_panic_on_toml_like_text(picks in proptest::collection::vec(0..PIECES.len(), 0..24)) {
        let text: String = picks.iter().map(|&i| PIECES[i]).collect();
        let _ = World::parse(&text, "fuzz.toml", "fuzz");
        let _ = amnav::Family::parse(&text, "fuzz.toml");
    }
}
