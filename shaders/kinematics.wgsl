// Kinematics and collisions: the move, its exact inverse, and the robot's disc against walls
// and obstacles. Twin of crates/kernel/src/cpu/kinematics.rs.

struct Pose {
    x: i32,
    y: i32,
    heading: u32,
}

// How a disc meets one edge of a convex polygon (crates/kernel/src/layout.rs).
const EDGE_INSIDE: u32 = 0u;
const EDGE_OUTSIDE: u32 = 1u;
const EDGE_TOUCH: u32 = 2u;

// The move of action `a` of the parameters.
fn move_of(a: u32) -> Move {
    return Move(P.action_turn[a], P.action_half_turn[a], P.action_distance[a], P.action_path[a]);
}

fn displacement_by(heading: u32, m: Move) -> vec2<i32> {
    let mid = heading + m.half_turn;
    return vec2<i32>(mul_q30(m.distance, cos_turn(mid)), mul_q30(m.distance, sin_turn(mid)));
}

fn displacement(heading: u32, a: u32) -> vec2<i32> {
    return displacement_by(heading, move_of(a));
}

fn step_by(pose: Pose, m: Move) -> Pose {
    let d = displacement_by(pose.heading, m);
    return Pose(pose.x + d.x, pose.y + d.y, pose.heading + m.turn);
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

fn disc_meets_polygon(o: Obstacle, x: i32, y: i32, r: i32) -> bool {
    var touch = false;
    var outside = false;
    for (var k = 0u; k < o.edge_count; k = k + 1u) {
        let c = edge_contact(edge(o.first_edge + k), x, y, r);
        touch = touch || c == EDGE_TOUCH;
        outside = outside || c == EDGE_OUTSIDE;
    }
    return touch || !outside;
}

fn disc_meets_circle(o: Obstacle, x: i32, y: i32, r: i32) -> bool {
    let cx = x - o.cx;
    let cy = y - o.cy;
    let reach = o.radius + r;
    return lt64(add64(mul_wide(cx, cx), mul_wide(cy, cy)), mul_wide(reach, reach));
}

// With the movers where the last `place_movers` put them. The circles are tested in the first
// loop, and the polygons in reach are collected and tested in a second, so that each loop runs
// the code of one kind only. Whether the disc meets any obstacle does not depend on the order.
fn collides(x: i32, y: i32) -> bool {
    let r = P.radius;
    if (x < r || y < r || x > W.width - r || y > W.height - r) {
        return true;
    }
    var hit = false;
    var polygons = vec2<u32>(0u, 0u);
    for (var i = 0u; i < W.obstacle_count; i = i + 1u) {
        let o = obstacle(i);
        let off = offset_of(o);
        if (box_near(o, x - off.x, y - off.y, r)) {
            if (o.kind != OBSTACLE_CIRCLE) {
                polygons = with_member(polygons, i);
            } else if (HAS_CIRCLES) {
                hit = hit || disc_meets_circle(o, x - off.x, y - off.y, r);
            }
        }
    }
    for (var word = 0u; HAS_POLYGONS && word < SET_WORDS; word = word + 1u) {
        var bits = polygons[word];
        loop {
            if (bits == 0u) {
                break;
            }
            let i = take_member(&bits, word);
            let o = obstacle(i);
            let off = offset_of(o);
            hit = hit || disc_meets_polygon(o, x - off.x, y - off.y, r);
        }
    }
    return hit;
}
