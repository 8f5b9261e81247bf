//! Sets of a world's obstacles, one bit each in [`SET_WORDS`] words (twin of
//! `shaders/sets.wgsl`): the obstacles near a point, and a sensor's circles and polygons in
//! reach. Taking members lowest first visits them in index order on both paths.

use crate::layout::{Obstacle, SET_WORDS};

/// A set of obstacle indices below `32 * SET_WORDS`.
pub type Set = [u32; SET_WORDS as usize];

/// The empty set.
pub const EMPTY: Set = [0; SET_WORDS as usize];

/// `members` with `i` added.
#[inline(always)]
pub fn with_member(members: Set, i: u32) -> Set {
    let mut s = members;
    s[(i / 32) as usize] |= 1 << (i % 32);
    s
}

/// The lowest member of word `word` of a set, taken out of `bits` (that word's bits, not 0).
#[inline(always)]
pub fn take_member(bits: &mut u32, word: u32) -> u32 {
    let i = word * 32 + bits.trailing_zeros();
    *bits &= *bits - 1;
    i
}

/// Whether an obstacle's bounding box meets the square of half-side `reach` about `(x, y)`.
#[inline(always)]
pub fn box_near(o: &Obstacle, x: i32, y: i32, reach: i32) -> bool {
    o.min_x <= x + reach && o.max_x >= x - reach && o.min_y <= y + reach && o.max_y >= y - reach
}
