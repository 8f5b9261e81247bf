//! Fixed-point arithmetic shared by both paths: units, wide products, integer square root,
//! the sine table and the CORDIC atan2. Keep in step with `shaders/fixed.wgsl`.
//!
//! Units:
//! - lengths are `i32` in units of 2^-16 m ([`LEN_ONE`]);
//! - headings and bearings are `u32` fractions of a turn (2^32 = 360 degrees);
//! - sines, cosines and unit vectors are Q30 (`1 << 30` = 1.0).

/// One metre in length units.
pub const LEN_ONE: i32 = 1 << 16;
/// 1.0 in Q30.
pub const Q30: i32 = 1 << 30;
/// Entries in a quarter wave of the sine table (plus one for 90 degrees).
pub const SIN_QUARTER: u32 = 4096;
/// Length of the committed-by-construction sine table: sin(k * 90deg / 4096), k = 0..=4096.
pub const SIN_TABLE_LEN: usize = SIN_QUARTER as usize + 1;
/// CORDIC iterations of [`atan2_turn`], and entries of its angle table.
pub const CORDIC_STEPS: usize = 28;
/// Half a turn.
pub const HALF_TURN: u32 = 1 << 31;
/// A quarter turn.
pub const QUARTER_TURN: u32 = 1 << 30;

/// The largest arena side, in metres. Every coordinate difference then fits in 27 bits, which
/// keeps every product below in 64 bits and the CORDIC input in range.
pub const MAX_ARENA_M: f64 = 1000.0;

/// Below this magnitude an `f64` may have a fraction; at and above it every one is whole.
const WHOLE_FROM: f64 = 4_503_599_627_370_496.0; // 2^52

/// `x.round()` (half away from zero) but for the sign of a zero, by integer truncation: on a
/// CPU without SSE4.1 `f64::round` is a call into libm, and an agent's own wheel speeds are
/// converted this way each step. Whole numbers, infinities and NaN pass through.
#[inline]
pub fn round_half_away(x: f64) -> f64 {
    if x.is_nan() || x.abs() >= WHOLE_FROM {
        return x;
    }
    let t = x as i64;
    // Exact: the fraction's bits are x's own. No branch on it, which data would mispredict.
    let fraction = x - t as f64;
    (t + (fraction >= 0.5) as i64 - (fraction <= -0.5) as i64) as f64
}

/// `x.floor()` but for the sign of a zero, by integer truncation ([`round_half_away`]).
#[inline]
pub fn floor_whole(x: f64) -> f64 {
    if x.is_nan() || x.abs() >= WHOLE_FROM {
        return x;
    }
    let t = x as i64;
    (t - (t as f64 > x) as i64) as f64
}

/// Converts metres to length units, rounding half away from zero (host side).
#[inline]
pub fn metres_to_len(m: f64) -> i32 {
    round_half_away(m * LEN_ONE as f64) as i32
}

/// Converts length units to metres, for reports only.
pub fn len_to_metres(l: i64) -> f64 {
    l as f64 / LEN_ONE as f64
}

/// Converts degrees to a turn fraction, wrapping (host side).
#[inline]
pub fn degrees_to_turn(deg: f64) -> u32 {
    let turns = deg / 360.0;
    let frac = turns - floor_whole(turns);
    (round_half_away(frac * 4294967296.0) as u64 & 0xffff_ffff) as u32
}

/// Converts radians to a signed turn fraction, wrapping (host side).
#[inline]
pub fn radians_to_turn(rad: f64) -> u32 {
    degrees_to_turn(rad.to_degrees())
}

/// A turn fraction read as a signed angle in degrees in (-180, 180], for reports only.
pub fn turn_to_degrees_signed(t: u32) -> f64 {
    if t == HALF_TURN {
        180.0
    } else {
        t as i32 as f64 * 360.0 / 4294967296.0
    }
}

/// A turn fraction read as a signed angle in radians in (-pi, pi], for outputs only.
pub fn turn_to_radians_signed(t: u32) -> f64 {
    if t == HALF_TURN {
        std::f64::consts::PI
    } else {
        t as i32 as f64 * (std::f64::consts::PI / 2f64.powi(31))
    }
}

/// `(a * b) >> 30`, rounding toward minus infinity: a Q30 product.
#[inline(always)]
pub fn mul_q30(a: i32, b: i32) -> i32 {
    ((a as i64 * b as i64) >> 30) as i32
}

/// The full 64-bit product of two `i32`. WGSL has no i64: its twin returns a hi/lo pair.
#[inline(always)]
pub fn mul_wide(a: i32, b: i32) -> i64 {
    a as i64 * b as i64
}

/// `floor(sqrt(v))`, exactly, for `v < 2^62`. A floating-point estimate is corrected in
/// integers until `s^2 <= v < (s+1)^2`, so the result never depends on its rounding; it is
/// several times faster than `u64::isqrt`. (The shader takes its square roots bit by bit.)
#[inline(always)]
pub fn isqrt(v: u64) -> u32 {
    let mut s = (v as f64).sqrt() as u64;
    while s * s > v {
        s -= 1;
    }
    while (s + 1) * (s + 1) <= v {
        s += 1;
    }
    s as u32
}

/// `ceil(sqrt(v))`, exactly.
#[inline(always)]
pub fn isqrt_ceil(v: u64) -> u32 {
    let s = isqrt(v) as u64;
    if s * s < v {
        s as u32 + 1
    } else {
        s as u32
    }
}

/// `floor(num * 2^30 / den)` for `0 <= num`, `0 < den` (the shader's `div_q30` takes it bit
/// by bit; the quotient is below 2^20 where the sonar uses it).
#[inline(always)]
pub fn div_q30(num: i32, den: i32) -> i32 {
    ((num as i64) << 30).div_euclid(den as i64) as i32
}

/// The wrapped difference `RD` read as a magnitude in [0, 2^31] turn units.
#[inline(always)]
pub fn abs_turn(t: u32) -> u32 {
    if (t as i32) >= 0 {
        t
    } else if t == HALF_TURN {
        HALF_TURN
    } else {
        t.wrapping_neg()
    }
}

/// Whether a wrapped difference lies in [0, 180] degrees: the paper's "target at left".
#[inline(always)]
pub fn turn_is_left(t: u32) -> bool {
    (t as i32) >= 0 || t == HALF_TURN
}

/// The integer tables both paths read: the sine quarter wave and the CORDIC angles.
#[derive(Clone, Debug)]
pub struct Tables {
    /// sin(k * 90deg / 4096) in Q30, rounded to nearest, k = 0..=4096.
    pub sin: Vec<i32>,
    /// atan(2^-i) as a turn fraction, rounded to nearest, i = 0..CORDIC_STEPS.
    pub atan: Vec<u32>,
}

impl Tables {
    /// Builds both tables with integer arithmetic only, so every machine gets the same bits.
    pub fn build() -> Tables {
        Tables {
            sin: build_sin_table(),
            atan: build_atan_table(),
        }
    }

    /// FNV-1a-32 over both tables as little-endian words; a test pins it.
    pub fn hash(&self) -> u32 {
        let mut h = crate::rng::Fnv1a::new();
        for &v in &self.sin {
            h.write_u32(v as u32);
        }
        for &v in &self.atan {
            h.write_u32(v);
        }
        h.finish()
    }
}

/// sin of a turn fraction, Q30, from the nearest of 16,384 table angles.
#[inline(always)]
pub fn sin_turn(sin: &[i32], angle: u32) -> i32 {
    let index = angle.wrapping_add(1 << 17) >> 18;
    let k = (index & (SIN_QUARTER - 1)) as usize;
    let quadrant = index >> 12;
    // Quadrants 1 and 3 read the wave backwards, 2 and 3 negate it.
    let v = sin[if quadrant & 1 == 1 {
        SIN_QUARTER as usize - k
    } else {
        k
    }];
    if quadrant >= 2 {
        -v
    } else {
        v
    }
}

/// cos of a turn fraction, Q30.
#[inline(always)]
pub fn cos_turn(sin: &[i32], angle: u32) -> i32 {
    sin_turn(sin, angle.wrapping_add(QUARTER_TURN))
}

/// The bearing of `(x, y)` as a turn fraction, by CORDIC vectoring; `(0, 0)` has bearing 0.
///
/// The input is scaled so that its larger component lies in [2^28, 2^29): the output unit is
/// 2^-32 turn and its error is a few times 2^-28 turn (about 1e-6 degrees).
#[inline]
pub fn atan2_turn(atan: &[u32], y: i32, x: i32) -> u32 {
    if x == 0 && y == 0 {
        return 0;
    }
    let m = x.unsigned_abs().max(y.unsigned_abs());
    let shift = m.leading_zeros() as i32 - 3;
    let (mut x, mut y) = if shift >= 0 {
        (x << shift, y << shift)
    } else {
        (x >> -shift, y >> -shift)
    };
    let mut angle: u32 = 0;
    if x < 0 {
        x = -x;
        y = -y;
        angle = HALF_TURN;
    }
    // A fixed trip count, as in the shader, and no branch: each step rotates toward the axis
    // by the sign of y; once y is 0 the vector lies on the axis and nothing moves.
    for (i, &step) in atan.iter().enumerate().take(CORDIC_STEPS) {
        let sign = (y > 0) as i32 - (y < 0) as i32;
        let dx = y >> i;
        let dy = x >> i;
        x += sign * dx;
        y -= sign * dy;
        angle = angle.wrapping_add(step.wrapping_mul(sign as u32));
    }
    angle
}

/// atan(1/n) in Q`q`, by its Taylor series in `i128`.
fn atan_inverse(n: i128, q: u32) -> i128 {
    let mut power = (1i128 << q) / n;
    let mut sum = 0i128;
    let mut k = 0i128;
    while power != 0 {
        let term = power / (2 * k + 1);
        if k % 2 == 0 {
            sum += term;
        } else {
            sum -= term;
        }
        power /= n * n;
        k += 1;
    }
    sum
}

/// pi in Q`q` by Machin's formula, pi/4 = 4 atan(1/5) - atan(1/239).
fn pi_fixed(q: u32) -> i128 {
    4 * (4 * atan_inverse(5, q) - atan_inverse(239, q))
}

fn build_sin_table() -> Vec<i32> {
    const Q: u32 = 60;
    let pi = pi_fixed(Q);
    (0..=SIN_QUARTER as i128)
        .map(|k| {
            let x = pi * k / (2 * SIN_QUARTER as i128);
            let x2 = (x * x) >> Q;
            let mut term = x;
            let mut sum = x;
            let mut n = 1i128;
            while term != 0 {
                term = -((term * x2) >> Q) / ((2 * n) * (2 * n + 1));
                sum += term;
                n += 1;
            }
            ((sum + (1i128 << (Q - 31))) >> (Q - 30)) as i32
        })
        .collect()
}

fn build_atan_table() -> Vec<u32> {
    const Q: u32 = 90;
    let pi = pi_fixed(Q);
    (0..CORDIC_STEPS as u32)
        .map(|i| {
            if i == 0 {
                return 1u32 << 29;
            }
            // atan(2^-i) = sum (-1)^k 2^-i(2k+1) / (2k+1)
            let mut sum = 0i128;
            let mut k = 0u32;
            loop {
                let exp = i * (2 * k + 1);
                if exp >= Q {
                    break;
                }
                let term = (1i128 << (Q - exp)) / (2 * k as i128 + 1);
                if k.is_multiple_of(2) {
                    sum += term;
                } else {
                    sum -= term;
                }
                k += 1;
            }
            // turn fraction = atan / (2 pi) * 2^32 = atan * 2^31 / pi, rounded
            (((sum << 31) + pi / 2) / pi) as u32
        })
        .collect()
}
