// Fixed-point arithmetic: wide products as (lo, hi) pairs, exact integer square roots and
// quotients, the sine table and the CORDIC atan2. Twin of crates/kernel/src/fixed.rs.
//
// Every loop here that could run long is unrolled into guarded calls, because lavapipe stops
// all loops of an invocation after 65,535 iterations (GPU-NOTES).

const Q30: i32 = 1073741824;
const HALF_TURN: u32 = 0x80000000u;
const QUARTER_TURN: u32 = 0x40000000u;
const SIN_QUARTER: u32 = 4096u;
const CORDIC_STEPS: u32 = 28u;
const ATAN_OFFSET: u32 = 4097u;

// A 64-bit two's-complement integer: x is the low word, y the high word.
fn umul_wide(a: u32, b: u32) -> vec2<u32> {
    let a0 = a & 0xffffu;
    let a1 = a >> 16u;
    let b0 = b & 0xffffu;
    let b1 = b >> 16u;
    let p0 = a0 * b0;
    let p1 = a0 * b1;
    let p2 = a1 * b0;
    let p3 = a1 * b1;
    let mid = (p0 >> 16u) + (p1 & 0xffffu) + (p2 & 0xffffu);
    return vec2<u32>((p0 & 0xffffu) | (mid << 16u), p3 + (p1 >> 16u) + (p2 >> 16u) + (mid >> 16u));
}

// The full product of two i32 (Rust: `a as i64 * b as i64`).
fn mul_wide(a: i32, b: i32) -> vec2<u32> {
    var r = umul_wide(u32(a), u32(b));
    if (a < 0) {
        r.y = r.y - u32(b);
    }
    if (b < 0) {
        r.y = r.y - u32(a);
    }
    return r;
}

fn add64(a: vec2<u32>, b: vec2<u32>) -> vec2<u32> {
    let lo = a.x + b.x;
    return vec2<u32>(lo, a.y + b.y + select(0u, 1u, lo < a.x));
}

fn sub64(a: vec2<u32>, b: vec2<u32>) -> vec2<u32> {
    return vec2<u32>(a.x - b.x, a.y - b.y - select(0u, 1u, a.x < b.x));
}

fn lt64(a: vec2<u32>, b: vec2<u32>) -> bool {
    let ah = bitcast<i32>(a.y);
    let bh = bitcast<i32>(b.y);
    return ah < bh || (ah == bh && a.x < b.x);
}

fn le64(a: vec2<u32>, b: vec2<u32>) -> bool {
    return !lt64(b, a);
}

fn negative64(a: vec2<u32>) -> bool {
    return bitcast<i32>(a.y) < 0;
}

fn ule64(a: vec2<u32>, b: vec2<u32>) -> bool {
    return a.y < b.y || (a.y == b.y && a.x <= b.x);
}

// `(a >> s) as i32` for 0 < s < 32: an arithmetic shift, keeping the low 32 bits.
fn sar64(a: vec2<u32>, s: u32) -> i32 {
    return bitcast<i32>((a.y << (32u - s)) | (a.x >> s));
}

fn mul_q30(a: i32, b: i32) -> i32 {
    return sar64(mul_wide(a, b), 30u);
}

fn isqrt_step(v: vec2<u32>, s: u32, bit: u32) -> u32 {
    let c = s | (1u << bit);
    if (ule64(umul_wide(c, c), v)) {
        return c;
    }
    return s;
}

// floor(sqrt(v)) of a non-negative 64-bit value, one result bit a step.
fn isqrt(v: vec2<u32>) -> u32 {
    var s = 0u;
    s = isqrt_step(v, s, 31u); s = isqrt_step(v, s, 30u); s = isqrt_step(v, s, 29u); s = isqrt_step(v, s, 28u);
    s = isqrt_step(v, s, 27u); s = isqrt_step(v, s, 26u); s = isqrt_step(v, s, 25u); s = isqrt_step(v, s, 24u);
    s = isqrt_step(v, s, 23u); s = isqrt_step(v, s, 22u); s = isqrt_step(v, s, 21u); s = isqrt_step(v, s, 20u);
    s = isqrt_step(v, s, 19u); s = isqrt_step(v, s, 18u); s = isqrt_step(v, s, 17u); s = isqrt_step(v, s, 16u);
    s = isqrt_step(v, s, 15u); s = isqrt_step(v, s, 14u); s = isqrt_step(v, s, 13u); s = isqrt_step(v, s, 12u);
    s = isqrt_step(v, s, 11u); s = isqrt_step(v, s, 10u); s = isqrt_step(v, s, 9u); s = isqrt_step(v, s, 8u);
    s = isqrt_step(v, s, 7u); s = isqrt_step(v, s, 6u); s = isqrt_step(v, s, 5u); s = isqrt_step(v, s, 4u);
    s = isqrt_step(v, s, 3u); s = isqrt_step(v, s, 2u); s = isqrt_step(v, s, 1u); s = isqrt_step(v, s, 0u);
    return s;
}

fn isqrt32_step(v: u32, s: u32, bit: u32) -> u32 {
    let c = s | (1u << bit);
    if (c * c <= v) {
        return c;
    }
    return s;
}

// floor(sqrt(v)) of a 32-bit value.
fn isqrt32(v: u32) -> u32 {
    var s = 0u;
    s = isqrt32_step(v, s, 15u); s = isqrt32_step(v, s, 14u); s = isqrt32_step(v, s, 13u); s = isqrt32_step(v, s, 12u);
    s = isqrt32_step(v, s, 11u); s = isqrt32_step(v, s, 10u); s = isqrt32_step(v, s, 9u); s = isqrt32_step(v, s, 8u);
    s = isqrt32_step(v, s, 7u); s = isqrt32_step(v, s, 6u); s = isqrt32_step(v, s, 5u); s = isqrt32_step(v, s, 4u);
    s = isqrt32_step(v, s, 3u); s = isqrt32_step(v, s, 2u); s = isqrt32_step(v, s, 1u); s = isqrt32_step(v, s, 0u);
    return s;
}

// ceil(sqrt(v)) of a non-negative 64-bit value; the 32-bit path when no circle is large.
fn isqrt_ceil(v: vec2<u32>) -> u32 {
    if (!LARGE_CIRCLES) {
        let s = isqrt32(v.x);
        return select(s, s + 1u, s * s < v.x);
    }

    let s = isqrt(v);
    if (!ule64(v, umul_wide(s, s))) {
        return s + 1u;
    }
    return s;
}

fn div_step(n: vec2<u32>, den: i32, q: u32, bit: u32) -> u32 {
    let c = q | (1u << bit);
    if (le64(mul_wide(i32(c), den), n)) {
        return c;
    }
    return q;
}

// floor(num * 2^30 / den) for 0 <= num, 0 < den, when the quotient is below 2^20.
fn div_q30(num: i32, den: i32) -> i32 {
    let n = vec2<u32>(u32(num) << 30u, u32(num) >> 2u);
    var q = 0u;
    q = div_step(n, den, q, 19u); q = div_step(n, den, q, 18u); q = div_step(n, den, q, 17u); q = div_step(n, den, q, 16u);
    q = div_step(n, den, q, 15u); q = div_step(n, den, q, 14u); q = div_step(n, den, q, 13u); q = div_step(n, den, q, 12u);
    q = div_step(n, den, q, 11u); q = div_step(n, den, q, 10u); q = div_step(n, den, q, 9u); q = div_step(n, den, q, 8u);
    q = div_step(n, den, q, 7u); q = div_step(n, den, q, 6u); q = div_step(n, den, q, 5u); q = div_step(n, den, q, 4u);
    q = div_step(n, den, q, 3u); q = div_step(n, den, q, 2u); q = div_step(n, den, q, 1u); q = div_step(n, den, q, 0u);
    return i32(q);
}

fn abs_turn(t: u32) -> u32 {
    if (bitcast<i32>(t) >= 0) {
        return t;
    } else if (t == HALF_TURN) {
        return HALF_TURN;
    }
    return 0u - t;
}

fn turn_is_left(t: u32) -> bool {
    return bitcast<i32>(t) >= 0 || t == HALF_TURN;
}

fn sin_turn(angle: u32) -> i32 {
    let index = (angle + (1u << 17u)) >> 18u;
    let k = index & (SIN_QUARTER - 1u);
    let quadrant = index >> 12u;
    // Quadrants 1 and 3 read the wave backwards, 2 and 3 negate it: one table read.
    let v = bitcast<i32>(table(select(k, SIN_QUARTER - k, (quadrant & 1u) == 1u)));
    return select(v, -v, quadrant >= 2u);
}

fn cos_turn(angle: u32) -> i32 {
    return sin_turn(angle + QUARTER_TURN);
}

fn unsigned_abs(v: i32) -> u32 {
    return select(u32(v), 0u - u32(v), v < 0);
}

// The bearing of (x, y) as a turn fraction, by CORDIC vectoring; (0, 0) has bearing 0.
fn atan2_turn(y0: i32, x0: i32) -> u32 {
    if (x0 == 0 && y0 == 0) {
        return 0u;
    }
    let m = max(unsigned_abs(x0), unsigned_abs(y0));
    let shift = i32(countLeadingZeros(m)) - 3;
    var x: i32;
    var y: i32;
    if (shift >= 0) {
        x = x0 << u32(shift);
        y = y0 << u32(shift);
    } else {
        x = x0 >> u32(-shift);
        y = y0 >> u32(-shift);
    }
    var angle = 0u;
    if (x < 0) {
        x = -x;
        y = -y;
        angle = HALF_TURN;
    }
    // A fixed trip count (no early exit), so the compiler unrolls it and every table read has
    // the same index in all invocations. Once y is 0 the vector lies on the axis: nothing moves.
    for (var i = 0u; i < CORDIC_STEPS; i = i + 1u) {
        let sign = select(0, 1, y > 0) - select(0, 1, y < 0);
        let dx = y >> i;
        let dy = x >> i;
        x = x + sign * dx;
        y = y - sign * dy;
        angle = angle + table(ATAN_OFFSET + i) * u32(sign);
    }
    return angle;


}
