//! Guards the fixed-point primitives both paths share: the integer-built tables (by hash), the
//! counter-based hash H, the CORDIC atan2, and moves that invert exactly.

use amnav_engine::model::params::Params;
use amnav_kernel::cpu::kinematics::{step, undo, Pose};
use amnav_kernel::cpu::Scene;
use amnav_kernel::fixed::{atan2_turn, cos_turn, sin_turn, Tables, Q30, SIN_TABLE_LEN};
use amnav_kernel::layout::{FixedParams, WorldHeader};
use amnav_kernel::rng::draw;
use proptest::prelude::*;

#[test]
fn tables_are_pinned() {
    let t = Tables::build();
    assert_eq!(t.sin.len(), SIN_TABLE_LEN);
    assert_eq!(t.sin[0], 0);
    assert_eq!(t.sin[4096], Q30, "sin 90 degrees is exactly 1");
    assert_eq!(
        t.sin[2048], 759_250_125,
        "sin 45 degrees = round(2^30 / sqrt 2)"
    );
    assert_eq!(t.atan[0], 1 << 29, "atan 1 is an eighth of a turn");
    assert_eq!(
        t.hash(),
        0x3531_c997,
        "table hash; it changes only with a commit that says why"
    );
}

#[test]
fn sine_table_matches_the_floating_point_sine() {
    let t = Tables::build();
    for (k, &v) in t.sin.iter().enumerate() {
        let exact = (k as f64 * std::f64::consts::FRAC_PI_2 / 4096.0).sin() * Q30 as f64;
        assert!(
            (v as f64 - exact).abs() <= 0.5 + 1e-6,
            "entry {k}: {v} vs {exact}"
        );
    }
}

#[test]
fn hash_is_xxhash32_of_the_three_words() {
    for (seed, stream, counter) in [
        (0u32, 0u32, 0u32),
        (1, 2, 3),
        (0xdead_beef, 7, 65535),
        (u32::MAX, 100, 9),
    ] {
        let mut bytes = Vec::new();
        for w in [seed, stream, counter] {
            bytes.extend_from_slice(&w.to_le_bytes());
        }
        assert_eq!(
            draw(seed, stream, counter),
            xxhash_rust::xxh32::xxh32(&bytes, 0)
        );
    }
}

proptest! {
    #[test]
    fn atan2_is_within_a_millionth_of_a_degree(x in -(1i32 << 26)..(1i32 << 26), y in -(1i32 << 26)..(1i32 << 26)) {
        prop_assume!(x != 0 || y != 0);
        let t = Tables::build();
        let got = atan2_turn(&t.atan, y, x) as i32 as f64 * 360.0 / 4294967296.0;
        let want = (y as f64).atan2(x as f64).to_degrees();
        let mut diff = (got - want).abs();
        if diff > 180.0 { diff = 360.0 - diff; }
        prop_assert!(diff < 1e-5, "atan2({y}, {x}) = {got}, want {want}");
    }

    #[test]
    fn a_step_then_its_inverse_returns_the_same_bits(
        x in 1_000_000i32..60_000_000, y in 1_000_000i32..60_000_000, heading in any::<u32>(),
        actions in proptest::collection::vec(0u32..4, 1..200),
        v_low in -2.0f64..2.0, v_high in -2.0f64..2.0, dt in 0.001f64..0.5,
    ) {
        let params = Params { v_low, v_high, dt, ..Params::default() };
        let fixed = params.to_fixed();
        let tables = Tables::build();
        let world: WorldHeader = bytemuck::Zeroable::zeroed();
        let scene = scene(&world, &fixed, &tables);
        let start = Pose { x, y, heading };
        let mut pose = start;
        for &a in &actions { pose = step(&scene, pose, a); }
        for &a in actions.iter().rev() { pose = undo(&scene, pose, a); }
        prop_assert_eq!(pose, start);
    }
}

fn scene<'a>(world: &'a WorldHeader, params: &'a FixedParams, tables: &'a Tables) -> Scene<'a> {
    Scene {
        world,
        obstacles: &[],
        edges: &[],
        movers: &[],
        waypoints: &[],
        params,
        sin: &tables.sin,
        atan: &tables.atan,
    }
}

#[test]
fn cosine_is_the_sine_a_quarter_turn_on() {
    let t = Tables::build();
    assert_eq!(cos_turn(&t.sin, 0), Q30);
    assert_eq!(sin_turn(&t.sin, 1 << 30), Q30);
    assert_eq!(cos_turn(&t.sin, 1 << 31), -Q30);
    assert_eq!(sin_turn(&t.sin, 3 << 30), -Q30);
}

proptest! {
    #[test]
    fn isqrt_is_the_exact_floor(v in 0u64..(1u64 << 62)) {
        let s = amnav_kernel::fixed::isqrt(v) as u64;
        prop_assert!(s * s <= v && (s + 1) * (s + 1) > v);
        prop_assert_eq!(s, v.isqrt());
        let c = amnav_kernel::fixed::isqrt_ceil(v) as u64;
        prop_assert!(c * c >= v && (c == 0 || (c - 1) * (c - 1) < v));
    }
}

#[test]
fn isqrt_at_perfect_squares_and_their_neighbours() {
    for s in [
        0u64,
        1,
        2,
        3,
        65535,
        65536,
        1 << 26,
        (1 << 31) - 1,
        (1 << 31) + 7,
    ] {
        for v in [s * s, (s * s).saturating_sub(1), s * s + 1] {
            assert_eq!(
                amnav_kernel::fixed::isqrt(v) as u64,
                v.isqrt(),
                "isqrt({v})"
            );
        }
    }
}

/// A length as `trials.csv` reads back, computed in integers, is the value its text parses
/// to: over every length of the first 30 m (with every tie of the seventh decimal among them)
/// and lengths drawn across the range a trial's path may reach.
#[test]
fn a_length_as_written_is_its_texts_value() {
    let as_text = |l: i64| -> f64 {
        let text = format!("{:.6}", amnav_kernel::fixed::len_to_metres(l));
        text.parse().unwrap()
    };
    let drawn = (0..200_000u32).map(|k| (draw(3, k, 0) as i64) << (draw(3, k, 1) % 18));
    for l in (0..2_000_000).chain(drawn) {
        assert_eq!(
            crate::report::metres_as_written(l).to_bits(),
            as_text(l).to_bits(),
            "{l} units"
        );
    }
}

/// The rounding the host's conversions use without libm gives `f64::round` and `f64::floor`
/// value for value (the sign of a zero aside, which no conversion keeps): at the halves
/// either side of zero, at the edge of the whole numbers, and over every exponent.
#[test]
fn rounding_by_truncation_is_std_rounding() {
    use amnav_kernel::fixed::{floor_whole, round_half_away};
    let same = |x: f64| {
        let (r, f) = (round_half_away(x), floor_whole(x));
        assert!(
            r == x.round() || (r.is_nan() && x.is_nan()),
            "round({x:e}): {r:e}, not {:e}",
            x.round()
        );
        assert!(
            f == x.floor() || (f.is_nan() && x.is_nan()),
            "floor({x:e}): {f:e}, not {:e}",
            x.floor()
        );
    };
    let edge = 4_503_599_627_370_496.0_f64;
    for x in [
        0.0,
        -0.0,
        0.5,
        -0.5,
        1.5,
        -1.5,
        2.5,
        -2.5,
        0.49999999999999994,
        -0.49999999999999994,
    ] {
        same(x);
    }
    for x in [
        edge,
        -edge,
        edge - 0.5,
        0.5 - edge,
        edge * 2.0,
        f64::MAX,
        f64::INFINITY,
        f64::NAN,
    ] {
        same(x);
        same(-x);
    }
    for k in 0..200_000u32 {
        // Random bits of every exponent, then values near a half.
        let bits = (draw(0xF100, k, 0) as u64) << 32 | draw(0xF100, k, 1) as u64;
        same(f64::from_bits(bits));
        let near = (draw(0xF100, k, 2) as i32 as f64) / 65_536.0;
        same(near + 0.5);
        same(near - 0.5);
        same(f64::from_bits((near + 0.5).to_bits() + 1));
        same(f64::from_bits((near + 0.5).to_bits() - 1));
    }
}
