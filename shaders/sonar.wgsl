// Sonar: three cones of rays against the walls and the obstacles in reach.
// Twin of src/cpu/sonar.rs. A hit is the fraction t = num * 2^30 / den; each sensor divides
// once, at the end.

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
            h = Hit(max(WH.width - px, 0), dx);
        }
        if (closer(h, best)) {
            best = h;
        }
    }
    if (dy != 0) {
        var h = Hit(max(py, 0), -dy);
        if (dy > 0) {
            h = Hit(max(WH.height - py, 0), dy);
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
    let t = max(along - i32(isqrt_ceil(disc)), 0);
    let h = Hit(t, Q30);
    if (closer(h, best)) {
        return h;
    }
    return best;
}

fn clip_edge(c0: Clip, o: Obstacle, k: u32, px: i32, py: i32, dx: i32, dy: i32) -> Clip {
    var c = c0;
    if (c.miss || k >= o.edge_count) {
        return c;
    }
    let e = edges[o.first_edge + k];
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
    // Unrolled over MAX_POLYGON_VERTICES = 16 edges.
    c = clip_edge(c, o, 0u, px, py, dx, dy); c = clip_edge(c, o, 1u, px, py, dx, dy);
    c = clip_edge(c, o, 2u, px, py, dx, dy); c = clip_edge(c, o, 3u, px, py, dx, dy);
    c = clip_edge(c, o, 4u, px, py, dx, dy); c = clip_edge(c, o, 5u, px, py, dx, dy);
    c = clip_edge(c, o, 6u, px, py, dx, dy); c = clip_edge(c, o, 7u, px, py, dx, dy);
    c = clip_edge(c, o, 8u, px, py, dx, dy); c = clip_edge(c, o, 9u, px, py, dx, dy);
    c = clip_edge(c, o, 10u, px, py, dx, dy); c = clip_edge(c, o, 11u, px, py, dx, dy);
    c = clip_edge(c, o, 12u, px, py, dx, dy); c = clip_edge(c, o, 13u, px, py, dx, dy);
    c = clip_edge(c, o, 14u, px, py, dx, dy); c = clip_edge(c, o, 15u, px, py, dx, dy);
    if (c.miss || (c.has_exit && closer(c.exit, c.enter))) {
        return best;
    }
    if (closer(c.enter, best)) {
        return c.enter;
    }
    return best;
}

fn sense(x: i32, y: i32, heading: u32) -> array<i32, 3> {
    let range = P.sensor_range;
    let reach = P.radius + range;
    let near_walls = x < reach || y < reach || WH.width - x < reach || WH.height - y < reach;
    // The CPU twin keeps a list of the obstacles in reach; here each ray re-tests their boxes,
    // since reading an obstacle at the same index in all invocations is much cheaper on lavapipe
    // than reading it through a per-invocation list. The hits, and their order, are the same.
    var near_any = false;
    for (var i = 0u; i < WH.obstacle_count; i = i + 1u) {
        near_any = near_any || box_near(obstacles[WH.first_obstacle + i], x, y, reach);
    }
    var readings = array<i32, 3>(range, range, range);
    if (!near_walls && !near_any) {
        return readings;
    }
    // The sensors' rays as one loop (sensor s, ray r), so that its body exists once.
    var bests = array<Hit, 3>(Hit(range, Q30), Hit(range, Q30), Hit(range, Q30));
    var best = Hit(range, Q30);
    var s = 0u;
    var r = 0u;
    var px = 0;
    var py = 0;
    var axis = 0u;
    for (var k = 0u; k < 3u * P.rays; k = k + 1u) {
        if (r == 0u) {
            axis = heading + P.sensor_angle[s];
            px = x + mul_q30(P.radius, cos_turn(axis));
            py = y + mul_q30(P.radius, sin_turn(axis));
            best = Hit(range, Q30);
        }
        let angle = axis + P.ray_angle[r];
        let dx = cos_turn(angle);
        let dy = sin_turn(angle);
        if (near_walls) {
            best = hit_walls(px, py, dx, dy, best);
        }
        for (var j = 0u; j < WH.obstacle_count; j = j + 1u) {
            let o = obstacles[WH.first_obstacle + j];
            if (!box_near(o, x, y, reach)) {
                continue;
            }
            if (HAS_POLYGONS && (!HAS_CIRCLES || o.kind != OBSTACLE_CIRCLE)) {
                best = hit_polygon(o, px, py, dx, dy, best);
            } else if (HAS_CIRCLES) {
                best = hit_circle(o, px, py, dx, dy, best);
            }
        }
        r = r + 1u;
        if (r == P.rays) {
            bests[s] = best;
            r = 0u;
            s = s + 1u;
        }
    }
    readings[0] = div_q30(bests[0].num, bests[0].den);
    readings[1] = div_q30(bests[1].num, bests[1].den);
    readings[2] = div_q30(bests[2].num, bests[2].den);
    return readings;
}

