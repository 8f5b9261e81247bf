// Sonar: three cones of rays against the walls and the obstacles in reach.
// Twin of src/cpu/sonar.rs, function for function. A hit is the fraction t = num * 2^30 / den;
// each sensor divides once, at the end.

struct Hit {
    num: i32,
    den: i32,
}

struct Clip {
    enter: Hit,
    exit: Hit,
    has_exit: bool,
    miss: bool,
}

fn closer(a: Hit, b: Hit) -> bool {
    return lt64(mul_wide(a.num, b.den), mul_wide(b.num, a.den));
}

fn hit_walls(px: i32, py: i32, dx: i32, dy: i32, best0: Hit) -> Hit {
    var best = best0;
    if (dx != 0) {
        var h = Hit(max(px, 0), -dx);
        if (dx > 0) {
            h = Hit(max(W.width - px, 0), dx);
        }
        if (closer(h, best)) {
            best = h;
        }
    }
    if (dy != 0) {
        var h = Hit(max(py, 0), -dy);
        if (dy > 0) {
            h = Hit(max(W.height - py, 0), dy);
        }
        if (closer(h, best)) {
            best = h;
        }
    }
    return best;
}

fn hit_circle(o: Obstacle, px: i32, py: i32, dx: i32, dy: i32, best: Hit) -> Hit {
    let cx = o.cx - px;
    let cy = o.cy - py;
    let r2 = mul_wide(o.radius, o.radius);
    if (le64(add64(mul_wide(cx, cx), mul_wide(cy, cy)), r2)) {
        return Hit(0, Q30);
    }
    let along = sar64(add64(mul_wide(cx, dx), mul_wide(cy, dy)), 30u);
    if (along < 0) {
        return best;
    }
    let across = sar64(sub64(mul_wide(cx, dy), mul_wide(cy, dx)), 30u);
    let disc = sub64(r2, mul_wide(across, across));
    if (negative64(disc)) {
        return best;
    }
    // t >= along - R, since sqrt(disc) <= R: a ray that cannot beat `best` needs no root.
    if (!closer(Hit(max(along - o.radius, 0), Q30), best)) {
        return best;
    }
    let t = max(along - i32(isqrt_ceil(disc)), 0);
    let h = Hit(t, Q30);
    if (closer(h, best)) {
        return h;
    }
    return best;
}

fn clip_edge(c0: Clip, e: Edge, px: i32, py: i32, dx: i32, dy: i32) -> Clip {
    var c = c0;
    if (c.miss) {
        return c;
    }
    let s = sar64(add64(mul_wide(e.nx, px - e.ax), mul_wide(e.ny, py - e.ay)), 30u);
    let den = sar64(add64(mul_wide(e.nx, dx), mul_wide(e.ny, dy)), 30u);
    if (den == 0) {
        if (s > 0) {
            c.miss = true;
        }
    } else if (den < 0) {
        let h = Hit(s, -den);
        if (closer(c.enter, h)) {
            c.enter = h;
        }
    } else {
        let h = Hit(-s, den);
        if (!c.has_exit || closer(h, c.exit)) {
            c.exit = h;
            c.has_exit = true;
        }
    }
    return c;
}

fn hit_polygon(o: Obstacle, px: i32, py: i32, dx: i32, dy: i32, best: Hit) -> Hit {
    var c = Clip(Hit(0, Q30), Hit(0, 0), false, false);
    for (var k = 0u; k < o.edge_count; k = k + 1u) {
        c = clip_edge(c, edge(o.first_edge + k), px, py, dx, dy);
    }
    if (c.miss || (c.has_exit && closer(c.exit, c.enter))) {
        return best;
    }
    if (closer(c.enter, best)) {
        return c.enter;
    }
    return best;
}

// Whether a circle can be hit by a ray of this sensor: within range, and not wholly behind it.
fn circle_in_cone(o: Obstacle, px: i32, py: i32, ax: i32, ay: i32, range: i32) -> bool {
    let cx = o.cx - px;
    let cy = o.cy - py;
    let far = o.radius + range;
    let ahead = sar64(add64(mul_wide(cx, ax), mul_wide(cy, ay)), 30u);
    // far < 2^31 (radius and range are at most a few metres), so far^2 fits 64 bits.
    return lt64(add64(mul_wide(cx, cx), mul_wide(cy, cy)), mul_wide(far, far)) && ahead >= -o.radius;
}

// The readings (left, front, right) from the pose (x, y, heading), in length units.
fn sense(x: i32, y: i32, heading: u32) -> array<i32, 3> {
    let range = P.sensor_range;
    let reach = P.radius + range;
    let near_walls = x < reach || y < reach || W.width - x < reach || W.height - y < reach;
    // Culling: nothing farther than `reach` from the centre can be hit within range.
    var near = vec2<u32>(0u, 0u);
    for (var i = 0u; i < W.obstacle_count; i = i + 1u) {
        if (box_near(obstacle(i), x, y, reach)) {
            near = with_member(near, i);
        }
    }
    var readings = array<i32, 3>(range, range, range);
    if (!near_walls && near.x == 0u && near.y == 0u) {
        return readings;
    }
    for (var s = 0u; s < 3u; s = s + 1u) {
        let axis = heading + P.sensor_angle[s];
        let ax = cos_turn(axis);
        let ay = sin_turn(axis);
        let px = x + mul_q30(P.radius, ax);
        let py = y + mul_q30(P.radius, ay);
        // This sensor's obstacles, circles and polygons apart so that each loop below runs the
        // code of one kind only.
        var circles = vec2<u32>(0u, 0u);
        var polygons = vec2<u32>(0u, 0u);
        for (var word = 0u; word < SET_WORDS; word = word + 1u) {
            var bits = near[word];
            loop {
                if (bits == 0u) {
                    break;
                }
                let i = take_member(&bits, word);
                let o = obstacle(i);
                if (o.kind != OBSTACLE_CIRCLE) {
                    polygons = with_member(polygons, i);
                } else if (circle_in_cone(o, px, py, ax, ay, range)) {
                    circles = with_member(circles, i);
                }
            }
        }
        var best = Hit(range, Q30);
        for (var r = 0u; r < P.rays; r = r + 1u) {
            let angle = axis + P.ray_angle[r];
            let dx = cos_turn(angle);
            let dy = sin_turn(angle);
            if (near_walls) {
                best = hit_walls(px, py, dx, dy, best);
            }
            for (var word = 0u; HAS_CIRCLES && word < SET_WORDS; word = word + 1u) {
                var bits = circles[word];
                loop {
                    if (bits == 0u) {
                        break;
                    }
                    let i = take_member(&bits, word);
                    best = hit_circle(obstacle(i), px, py, dx, dy, best);
                }
            }
            for (var word = 0u; HAS_POLYGONS && word < SET_WORDS; word = word + 1u) {
                var bits = polygons[word];
                loop {
                    if (bits == 0u) {
                        break;
                    }
                    let i = take_member(&bits, word);
                    best = hit_polygon(obstacle(i), px, py, dx, dy, best);
                }
            }
        }
        readings[s] = div_q30(best.num, best.den);
    }
    return readings;
}
