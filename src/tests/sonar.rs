//! Guards the sonar against hand-computed distances: a wall ahead, a circle dead ahead and at
//! the left sensor's bearing, a rectangle, and culling that never changes a reading.

use amnav_engine::model::params::Params;
use amnav_engine::model::world::World;
use amnav_kernel::cpu::sonar::{sense, NoiseKey};
use amnav_kernel::cpu::Scene;
use amnav_kernel::fixed::{degrees_to_turn, metres_to_len, Tables};
use proptest::prelude::*;

fn world(obstacles: &str) -> World {
    let text = format!(
        "arena = {{ width = 10.0, height = 10.0 }}\nstart = {{ x = 1.0, y = 1.0 }}\ntarget = {{ x = 9.0, y = 9.0 }}\n{obstacles}\n"
    );
    World::parse(&text, "test.toml", "test").unwrap()
}

fn readings(world: &World, params: &Params, x: f64, y: f64, heading_deg: f64) -> [i32; 3] {
    let tables = Tables::build();
    let fixed = params.to_fixed();
    let scene = Scene {
        world: &world.header,
        obstacles: &world.obstacles,
        edges: &world.edges,
        movers: &world.movers,
        waypoints: &world.waypoints,
        params: &fixed,
        sin: &tables.sin,
        atan: &tables.atan,
    };
    sense::<false>(
        &scene,
        &amnav_kernel::cpu::movers::STILL,
        metres_to_len(x),
        metres_to_len(y),
        degrees_to_turn(heading_deg),
        NoiseKey::default(),
    )
}

/// 0.4 m, the default range, is 26214.4 length units: floor 26214.
const RANGE: i32 = 26214;

#[test]
fn wall_ahead() {
    // Centre at x = 9.65 m (632422 units); the front sensor sits 0.15 m (9830 units) ahead at
    // 642252, and the wall at 10 m is 655360: the axis ray reads 13108 units, 0.2000 m.
    // The side sensors sit at x = 9.725 m; their rays nearest the wall, at +-30 degrees, reach
    // it after 0.275 / cos 30 = 0.31754 m = 20810.9 units.
    let w = world("");
    let r = readings(&w, &Params::default(), 9.65, 5.0, 0.0);
    assert_eq!(r[1], 13108);
    assert!(
        (r[0] - 20811).abs() <= 1 && r[0] == r[2],
        "side readings {r:?}"
    );
}

#[test]
fn wall_at_the_left_sensor() {
    // Heading 30 degrees puts the left sensor's axis at 90 degrees, straight at the top wall.
    // Sensor point: y = 9.6 + 0.15 m; distance 0.25 m = 16384 units (within rounding of the
    // sensor point's table cosine).
    let w = world("");
    let r = readings(&w, &Params::default(), 5.0, 9.6, 30.0);
    assert!((r[0] - 16384).abs() <= 1, "left reading {}", r[0]);
    assert_eq!(r[2], RANGE);
}

#[test]
fn circle_dead_ahead() {
    // Circle at (5.5, 5) of radius 0.1 m; front sensor at 5.15: 0.25 m = 16384 units exactly.
    // The side cones' rays pass at 0.325 m from the centre and miss.
    let w = world("circles = [ { x = 5.5, y = 5.0, r = 0.1 } ]");
    let r = readings(&w, &Params::default(), 5.0, 5.0, 0.0);
    assert_eq!(r, [RANGE, 16384, RANGE]);
}

#[test]
fn circle_at_the_left_sensors_bearing() {
    // A circle 0.5 m from the centre at bearing 60 degrees: 0.5 - 0.15 - 0.1 = 0.25 m to the
    // left sensor, along its axis ray.
    let (cx, cy) = (
        5.0 + 0.5 * 60f64.to_radians().cos(),
        5.0 + 0.5 * 60f64.to_radians().sin(),
    );
    let w = world(&format!("circles = [ {{ x = {cx}, y = {cy}, r = 0.1 }} ]"));
    let r = readings(&w, &Params::default(), 5.0, 5.0, 0.0);
    assert!((r[0] - 16384).abs() <= 2, "left reading {}", r[0]);
    assert_eq!(r[2], RANGE);
}

#[test]
fn rectangle_ahead() {
    // The rect's near face at x = 5.4 m (353894 units); front sensor at 337510: 16384 units.
    let w = world("rects = [ { x_min = 5.4, y_min = 4.0, x_max = 6.0, y_max = 6.0 } ]");
    let r = readings(&w, &Params::default(), 5.0, 5.0, 0.0);
    assert_eq!(r[1], 16384);
}

#[test]
fn triangle_ahead_reads_its_near_vertex_face() {
    // A triangle whose vertical face sits at x = 5.45 m: 0.3 m from the front sensor.
    let w = world("polygons = [ { points = [[5.45, 4.5], [6.0, 5.0], [5.45, 5.5]] } ]");
    let r = readings(&w, &Params::default(), 5.0, 5.0, 0.0);
    assert!(
        (r[1] - metres_to_len(0.3)).abs() <= 1,
        "front reading {}",
        r[1]
    );
}

#[test]
fn single_ray_and_wide_cones() {
    let w = world("circles = [ { x = 5.5, y = 5.0, r = 0.1 } ]");
    let mut p = Params {
        rays: 1,
        ..Params::default()
    };
    assert_eq!(readings(&w, &p, 5.0, 5.0, 0.0), [RANGE, 16384, RANGE]);
    // A 120-degree cone of 15 rays reaches a larger circle from the side sensors too: its ray
    // at 0 degrees passes 0.13 m from the centre, inside the radius of 0.2 m. The front reads
    // 360448 - 337510 - 13107 = 9831 units.
    let w = world("circles = [ { x = 5.5, y = 5.0, r = 0.2 } ]");
    p.rays = 15;
    p.cone = 120.0;
    let r = readings(&w, &p, 5.0, 5.0, 0.0);
    assert_eq!(r[1], 9831);
    assert!(
        r[0] < RANGE && (r[0] - r[2]).abs() <= 1,
        "side readings {r:?}"
    );
    p.cone = 60.0;
    assert_eq!(
        readings(&w, &p, 5.0, 5.0, 0.0)[0],
        RANGE,
        "a 60-degree cone misses it"
    );
}

proptest! {
    /// Culling is an acceleration only: far obstacles added to a world never change a reading.
    #[test]
    fn far_obstacles_never_change_a_reading(x in 1.0f64..9.0, y in 1.0f64..9.0, h in 0.0f64..360.0) {
        let near = world("circles = [ { x = 5.0, y = 5.0, r = 0.3 } ]\nrects = [ { x_min = 2.0, y_min = 2.0, x_max = 2.5, y_max = 3.0 } ]");
        prop_assume!(((x - 5.0f64).powi(2) + (y - 5.0f64).powi(2)).sqrt() > 0.46);
        prop_assume!(!(x > 1.84 && x < 2.66 && y > 1.84 && y < 3.16));
        let p = Params::default();
        let base = readings(&near, &p, x, y, h);
        // The same world with polygons far from the robot (more than radius + range away).
        let mut far = String::new();
        for (fx, fy) in [(0.5, 9.5), (9.5, 0.5), (9.5, 9.5), (0.5, 0.5)] {
            if (x - fx).abs() > 1.0 || (y - fy).abs() > 1.0 {
                far += &format!("{{ points = [[{}, {}], [{}, {}], [{}, {}]] }},", fx - 0.2, fy - 0.2, fx + 0.2, fy - 0.2, fx, fy + 0.2);
            }
        }
        let more = world(&format!("circles = [ {{ x = 5.0, y = 5.0, r = 0.3 }} ]\nrects = [ {{ x_min = 2.0, y_min = 2.0, x_max = 2.5, y_max = 3.0 }} ]\npolygons = [ {far} ]"));
        prop_assert_eq!(readings(&more, &p, x, y, h), base);
    }
}
