// Kinematics and collisions: the move, its exact inverse, and the robot's disc against walls
// and obstacles. Twin of src/cpu/kinematics.rs.

struct Pose {
    x: i32,
    y: i32,
    heading: u32,
}

const EDGE_INSIDE: u32 = 0u;
const EDGE_OUTSIDE: u32 = 1u;
const EDGE_TOUCH: u32 = 2u;

fn displacement(heading: u32, a: u32) -> vec2<i32> {
    let mid = heading + P.action_half_turn[a];
    let dist = P.action_distance[a];
    return vec2<i32>(mul_q30(dist, cos_turn(mid)), mul_q30(dist, sin_turn(mid)));
}

fn step(pose: Pose, a: u32) -> Pose {
    let d = displacement(pose.heading, a);
    return Pose(pose.x + d.x, pose.y + d.y, pose.heading + P.action_turn[a]);
}

fn undo(pose: Pose, a: u32) -> Pose {
    let heading = pose.heading - P.action_turn[a];
    let d = displacement(heading, a);
    return Pose(pose.x - d.x, pose.y - d.y, heading);
}

fn edge_contact(e: Edge, x: i32, y: i32, r: i32) -> u32 {
    let rx = x - e.ax;
    let ry = y - e.ay;
    if (lt64(add64(mul_wide(rx, rx), mul_wide(ry, ry)), mul_wide(r, r))) {
        return EDGE_TOUCH;
    }
    let s = sar64(add64(mul_wide(e.nx, rx), mul_wide(e.ny, ry)), 30u);
    if (s <= 0) {
        return EDGE_INSIDE;
    }
    if (s < r) {
        let along = add64(mul_wide(rx, e.ex), mul_wide(ry, e.ey));
        if (!negative64(along) && le64(along, add64(mul_wide(e.ex, e.ex), mul_wide(e.ey, e.ey)))) {
            return EDGE_TOUCH;
        }
    }
    return EDGE_OUTSIDE;
}

// Folds one edge's contact into (touch, outside).
fn contact_edge(acc: vec2<bool>, o: Obstacle, k: u32, x: i32, y: i32, r: i32) -> vec2<bool> {
    if (k >= o.edge_count) {
        return acc;
    }
    let c = edge_contact(edges[o.first_edge + k], x, y, r);
    return vec2<bool>(acc.x || c == EDGE_TOUCH, acc.y || c == EDGE_OUTSIDE);
}

fn disc_meets_polygon(o: Obstacle, x: i32, y: i32, r: i32) -> bool {
    // Unrolled over MAX_POLYGON_VERTICES = 16 edges.
    var acc = vec2<bool>(false, false);
    acc = contact_edge(acc, o, 0u, x, y, r); acc = contact_edge(acc, o, 1u, x, y, r);
    acc = contact_edge(acc, o, 2u, x, y, r); acc = contact_edge(acc, o, 3u, x, y, r);
    acc = contact_edge(acc, o, 4u, x, y, r); acc = contact_edge(acc, o, 5u, x, y, r);
    acc = contact_edge(acc, o, 6u, x, y, r); acc = contact_edge(acc, o, 7u, x, y, r);
    acc = contact_edge(acc, o, 8u, x, y, r); acc = contact_edge(acc, o, 9u, x, y, r);
    acc = contact_edge(acc, o, 10u, x, y, r); acc = contact_edge(acc, o, 11u, x, y, r);
    acc = contact_edge(acc, o, 12u, x, y, r); acc = contact_edge(acc, o, 13u, x, y, r);
    acc = contact_edge(acc, o, 14u, x, y, r); acc = contact_edge(acc, o, 15u, x, y, r);
    return acc.x || !acc.y;
}

fn disc_meets_obstacle(o: Obstacle, x: i32, y: i32, r: i32) -> bool {
    if (HAS_CIRCLES && (!HAS_POLYGONS || o.kind == OBSTACLE_CIRCLE)) {

        let cx = x - o.cx;
        let cy = y - o.cy;
        let reach = o.radius + r;
        return lt64(add64(mul_wide(cx, cx), mul_wide(cy, cy)), mul_wide(reach, reach));
    }
    return disc_meets_polygon(o, x, y, r);
}

fn box_near(o: Obstacle, x: i32, y: i32, reach: i32) -> bool {
    return o.min_x <= x + reach && o.max_x >= x - reach && o.min_y <= y + reach && o.max_y >= y - reach;
}

fn collides(x: i32, y: i32) -> bool {
    let r = P.radius;
    if (x < r || y < r || x > WH.width - r || y > WH.height - r) {
        return true;
    }
    for (var i = 0u; i < WH.obstacle_count; i = i + 1u) {
        let o = obstacles[WH.first_obstacle + i];
        if (box_near(o, x, y, r) && disc_meets_obstacle(o, x, y, r)) {
            return true;
        }
    }
    return false;
}
