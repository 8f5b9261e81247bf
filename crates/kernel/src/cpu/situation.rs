//! Situations: the bipolar vector `X = (1, OL, OF, OR, NO, TL, TR)` as a 7-bit mask (bit i set
//! means component i is +1), and its canonical slot (twin of `shaders/situation.wgsl`).

use crate::fixed::turn_is_left;

pub use crate::layout::{X_BIAS, X_NO, X_OF, X_OL, X_OR, X_TL, X_TR};

/// The situation sensed from `readings` (left, front, right) and the rotational difference.
/// While the target is hidden, TL = TR = -1.
#[inline(always)]
pub fn encode(readings: &[i32; 3], range: i32, rd: u32, target_known: bool) -> u32 {
    let mut x = X_BIAS;
    if readings[0] < range {
        x |= X_OL;
    }
    if readings[1] < range {
        x |= X_OF;
    }
    if readings[2] < range {
        x |= X_OR;
    }
    if x == X_BIAS {
        x |= X_NO;
    }
    if target_known {
        x |= if turn_is_left(rd) { X_TL } else { X_TR };
    }
    x
}

/// The canonical slot (0..8, for X1..X8) of what was sensed: the obstacle part is the firing
/// sensor with the shortest reading (ties go front, left, right), or NO; the target part is
/// the side of `rd`.
#[inline(always)]
pub fn canonical_slot(readings: &[i32; 3], range: i32, rd: u32) -> u32 {
    // Obstacle parts in slot order: NO = 0, OR = 1, OF = 2, OL = 3.
    let mut obstacle = 0u32;
    let mut shortest = range;
    if readings[1] < shortest {
        obstacle = 2;
        shortest = readings[1];
    }
    if readings[0] < shortest {
        obstacle = 3;
        shortest = readings[0];
    }
    if readings[2] < shortest {
        obstacle = 1;
    }
    if turn_is_left(rd) {
        obstacle + 4
    } else {
        obstacle
    }
}

/// The situation X(n+1) of canonical slot `n`.
#[inline(always)]
pub fn canonical_situation(n: u32) -> u32 {
    let obstacle = match n & 3 {
        0 => X_NO,
        1 => X_OR,
        2 => X_OF,
        _ => X_OL,
    };
    X_BIAS | obstacle | if n >= 4 { X_TL } else { X_TR }
}

/// Component `i` of a situation, +1 or -1.
#[inline(always)]
pub fn component(x: u32, i: usize) -> i32 {
    if x >> i & 1 == 1 {
        1
    } else {
        -1
    }
}
