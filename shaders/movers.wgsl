// Movers: where each moving obstacle stands at decision t of a trial, a pure function of t.
// Twin of crates/kernel/src/cpu/movers.rs, which says the arithmetic: s(t) = (phase + t * step)
// mod cycle in 32-bit words, a bounce's way back past its path's end, and the place on the
// segment that holds s. A point tested against a moved obstacle is shifted back by the
// obstacle's offset instead (`offset_of`), which gives the same bits.

// Every obstacle's offset at the decision the last `place_movers` placed them: entry 0 is
// (0, 0), that of the obstacles that stand still; entry 1 + i is mover i's.
var<private> PLACES: array<vec2<i32>, MAX_MOVERS + 1u>;

fn mover_step(m: Mover) -> u32 {
    return u32(sar64(mul_wide(m.speed, i32(P.dt)), 30u));
}

fn mover_along(m: Mover, t: u32) -> u32 {
    let wide = umul_wide(t, mover_step(m));
    let walked = (wide.y * m.wrap + wide.x % m.cycle) % m.cycle;
    var s = walked + m.phase;
    if (s >= m.cycle) {
        s = s - m.cycle;
    }
    if (s > m.length) {
        s = m.cycle - s;
    }
    return s;
}

fn mover_offset(m: Mover, t: u32) -> vec2<i32> {
    let s = mover_along(m, t);
    // The segment that holds s: the last whose first waypoint is at s or before.
    let last = m.first_point + m.point_count - 2u;
    var k = m.first_point;
    loop {
        if (k >= last || waypoint(k + 1u).along > s) {
            break;
        }
        k = k + 1u;
    }
    let w = waypoint(k);
    let d = i32(s - w.along);
    return vec2<i32>(w.x + mul_q30(d, w.ux), w.y + mul_q30(d, w.uy));
}

// The offset of obstacle o at the placed decision.
fn offset_of(o: Obstacle) -> vec2<i32> {
    if (!MOVERS) {
        return vec2<i32>(0, 0);
    }
    return PLACES[o.mover];
}

// Whether mover m's box over its whole path meets the square of half-side reach about (x, y).
fn mover_near(m: Mover, x: i32, y: i32, reach: i32) -> bool {
    return m.min_x <= x + reach && m.max_x >= x - reach && m.min_y <= y + reach && m.max_y >= y - reach;
}

// Places at decision t the world's movers that may come within reach of (x, y); the others
// AWAY.
fn place_movers(t: u32, x: i32, y: i32, reach: i32) {
    if (!MOVERS) {
        return;
    }
    PLACES[0] = vec2<i32>(0, 0);
    for (var i = 0u; i < W.mover_count; i = i + 1u) {
        let m = mover(i);
        if (mover_near(m, x, y, reach)) {
            PLACES[i + 1u] = mover_offset(m, t);
        } else {
            PLACES[i + 1u] = vec2<i32>(MOVER_AWAY, MOVER_AWAY);
        }
    }
}
