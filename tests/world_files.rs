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
    let on_disk = World::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/worlds/rooms.toml"
    )))
    .unwrap();
    let polygons = on_disk
        .shapes
        .iter()
        .filter(|s| matches!(s, amnav::Shape::Polygon { .. }))
        .count();
    assert!(polygons >= 2, "rooms has at least two convex polygons");
}
