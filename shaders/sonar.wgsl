// Sonar: three cones of rays against the walls and the obstacles in reach.
// Twin of crates/kernel/src/cpu/sonar.rs, function for function. A hit is the fraction t = num * 2^30 / den;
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

// The random key of one sensing, for the reading noise: per trial and decision, and the count
// of the trial's punishments (a retreat senses again at the same decision).
struct NoiseKey {
    key: u32,
    counter: u32,
}

fn noise_key(seed: u32, trial: u32, decision: u32, punished: u32) -> NoiseKey {
    return NoiseKey(draw(seed, NOISE_STREAM + trial, decision), punished);
}

// One ray's reading with the noise: a ray that hit something returns nothing with the
// dropout's probability, and otherwise its reading plus sigma z, z an integer normal from two
// draws, kept within [0, range]. A ray that hit nothing reads the range.
fn noisy_reading(noise: NoiseKey, sensor: u32, ray: u32, reading: i32) -> i32 {
    if (reading >= P.sensor_range) {
        return P.sensor_range;
    }
    let n = (sensor * 16u + ray) * 3u;
    if (P.dropout != 0u && draw(noise.key, noise.counter, n) < P.dropout) {
        return P.sensor_range;
    }
    if (P.noise_scale == 0) {
        return reading;
    }
    let a = draw(noise.key, noise.counter, n + 1u);
    let b = draw(noise.key, noise.counter, n + 2u);
    let z = i32((a & 0xffffu) + (a >> 16u) + (b & 0xffffu) + (b >> 16u)) - i32(NOISE_Z_MEAN);
    // The product's high word: floor(noise_scale * z / 2^32).
    let e = bitcast<i32>(mul_wide(P.noise_scale, z).y);
    return clamp(reading + e, 0, P.sensor_range);
}

// One ray against the walls (when near) and the sensor's circles and polygons, each where the
// last `place_movers` put it.
fn hit_ray(px: i32, py: i32, angle: u32, near_walls: bool, circles: vec2<u32>, polygons: vec2<u32>, seen: u32, best0: Hit) -> Hit {
    let dx = cos_turn(angle);
    let dy = sin_turn(angle);
    var best = best0;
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
            let o = obstacle(i);
            let off = offset_of(o);
            best = hit_circle(o, px - off.x, py - off.y, dx, dy, best);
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
            best = hit_polygon(o, px - off.x, py - off.y, dx, dy, best);
        }
    }
    if (ROBOTS) {
        var bits = seen;
        loop {
            if (bits == 0u) {
                break;
            }
            let j = take_member(&bits, 0u);
            best = hit_circle(body(j), px, py, dx, dy, best);
        }
    }
    return best;
}

// The other robots whose bodies are within `reach` of (x, y): bit j.
fn bodies_near(x: i32, y: i32, reach: i32) -> u32 {
    var near = 0u;
    for (var j = 0u; j < MATES; j = j + 1u) {
        if (meets(j) && box_near(body(j), x, y, reach)) {
            near = near | (1u << j);
        }
    }
    return near;
}

// Those of the robots `near` whose bodies a sensor at (px, py) with axis (ax, ay) may hit.
fn bodies_in_cone(near: u32, px: i32, py: i32, ax: i32, ay: i32, range: i32) -> u32 {
    var seen = 0u;
    var bits = near;
    loop {
        if (bits == 0u) {
            break;
        }
        let j = take_member(&bits, 0u);
        if (circle_in_cone(body(j), px, py, ax, ay, range)) {
            seen = seen | (1u << j);
        }
    }
    return seen;
}

// Culling: the obstacles whose boxes come within `reach` of the centre (x, y); nothing
// farther can be hit within range.
fn near_obstacles(x: i32, y: i32, reach: i32) -> vec2<u32> {
    var near = vec2<u32>(0u, 0u);
    for (var i = 0u; i < W.obstacle_count; i = i + 1u) {
        let o = obstacle(i);
        let off = offset_of(o);
        if (box_near(o, x - off.x, y - off.y, reach)) {
            near = with_member(near, i);
        }
    }
    return near;
}

// What `sensor_obstacles` gives: a sensor's circles and polygons.
struct SensorSets {
    circles: vec2<u32>,
    polygons: vec2<u32>,
}

// A sensor's obstacles among the `near` ones, from its position (px, py) along its axis
// (ax, ay): the circles in its cone and every polygon, apart, so that each loop of the rays
// runs the code of one kind only.
fn sensor_obstacles(near: vec2<u32>, px: i32, py: i32, ax: i32, ay: i32, range: i32) -> SensorSets {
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
            let off = offset_of(o);
            if (o.kind != OBSTACLE_CIRCLE) {
                polygons = with_member(polygons, i);
            } else if (circle_in_cone(o, px - off.x, py - off.y, ax, ay, range)) {
                circles = with_member(circles, i);
            }
        }
    }
    return SensorSets(circles, polygons);
}

// The readings (left, front, right) from the pose (x, y, heading), in length units, with the
// movers where the last `place_movers` put them and (with ROBOTS) the other robots where the
// bodies of shaders/robots.wgsl have them; with the
// parameters' noise or dropout, each ray's reading is drawn with `noise`'s key and the sensor
// reads the least of its rays.
fn sense(x: i32, y: i32, heading: u32, noise: NoiseKey) -> array<i32, 3> {
    let range = P.sensor_range;
    let reach = P.radius + range;
    let near_walls = x < reach || y < reach || W.width - x < reach || W.height - y < reach;
    let near = near_obstacles(x, y, reach);
    var near_bodies = 0u;
    if (ROBOTS) {
        near_bodies = bodies_near(x, y, reach);
    }
    var readings = array<i32, 3>(range, range, range);
    if (!near_walls && near.x == 0u && near.y == 0u && near_bodies == 0u) {
        return readings;
    }
    for (var s = 0u; s < 3u; s = s + 1u) {
        let axis = heading + P.sensor_angle[s];
        let ax = cos_turn(axis);
        let ay = sin_turn(axis);
        let px = x + mul_q30(P.radius, ax);
        let py = y + mul_q30(P.radius, ay);
        let sets = sensor_obstacles(near, px, py, ax, ay, range);
        let circles = sets.circles;
        let polygons = sets.polygons;
        let seen = bodies_in_cone(near_bodies, px, py, ax, ay, range);
        var best = Hit(range, Q30);
        var least = range;
        for (var r = 0u; r < P.rays; r = r + 1u) {
            let angle = axis + P.ray_angle[r];
            if (NOISE) {
                let hit = hit_ray(px, py, angle, near_walls, circles, polygons, seen, Hit(range, Q30));
                least = min(least, noisy_reading(noise, s, r, div_q30(hit.num, hit.den)));
            } else {
                best = hit_ray(px, py, angle, near_walls, circles, polygons, seen, best);
            }
        }
        if (NOISE) {
            readings[s] = least;
        } else {
            readings[s] = div_q30(best.num, best.den);
        }
    }
    return readings;
}
