// Situations X = (1, OL, OF, OR, NO, TL, TR) as a 7-bit mask, and canonical slots.
// Twin of crates/kernel/src/cpu/situation.rs.

const X_BIAS: u32 = 1u;
const X_OL: u32 = 2u;
const X_OF: u32 = 4u;
const X_OR: u32 = 8u;
const X_NO: u32 = 16u;
const X_TL: u32 = 32u;
const X_TR: u32 = 64u;

fn encode(readings: array<i32, 3>, range: i32, rd: u32, target_known: bool) -> u32 {
    var x = X_BIAS;
    if (readings[0] < range) {
        x = x | X_OL;
    }
    if (readings[1] < range) {
        x = x | X_OF;
    }
    if (readings[2] < range) {
        x = x | X_OR;
    }
    if (x == X_BIAS) {
        x = x | X_NO;
    }
    if (target_known) {
        x = x | select(X_TR, X_TL, turn_is_left(rd));
    }
    return x;
}

fn canonical_slot(readings: array<i32, 3>, range: i32, rd: u32) -> u32 {
    var obstacle = 0u;
    var shortest = range;
    if (readings[1] < shortest) {
        obstacle = 2u;
        shortest = readings[1];
    }
    if (readings[0] < shortest) {
        obstacle = 3u;
        shortest = readings[0];
    }
    if (readings[2] < shortest) {
        obstacle = 1u;
    }
    return select(obstacle, obstacle + 4u, turn_is_left(rd));
}

fn canonical_situation(n: u32) -> u32 {
    var obstacle = X_OL;
    switch (n & 3u) {
        case 0u: { obstacle = X_NO; }
        case 1u: { obstacle = X_OR; }
        case 2u: { obstacle = X_OF; }
        default: {}
    }
    return X_BIAS | obstacle | select(X_TR, X_TL, n >= 4u);
}

fn component(x: u32, i: u32) -> i32 {
    return select(-1, 1, ((x >> i) & 1u) == 1u);
}
