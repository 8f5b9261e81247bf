// Sets of a world's obstacles, one bit each (MAX_OBSTACLES = 64 = SET_WORDS words): the
// obstacles near a point, and a sensor's circles and polygons in reach. Twin of
// crates/kernel/src/cpu/sets.rs. Taking members lowest first visits them in index order on both paths.

const SET_WORDS: u32 = 2u;

fn with_member(members: vec2<u32>, i: u32) -> vec2<u32> {
    var s = members;
    s[i / 32u] = s[i / 32u] | (1u << (i % 32u));
    return s;
}

// The lowest member of word `word` of a set, taken out of `bits` (that word's bits, not 0).
fn take_member(bits: ptr<function, u32>, word: u32) -> u32 {
    let i = word * 32u + firstTrailingBit(*bits);
    *bits = *bits & (*bits - 1u);
    return i;
}

fn box_near(o: Obstacle, x: i32, y: i32, reach: i32) -> bool {
    return o.min_x <= x + reach && o.max_x >= x - reach && o.min_y <= y + reach && o.max_y >= y - reach;
}
