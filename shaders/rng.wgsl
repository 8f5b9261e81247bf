// r = H(seed, stream, counter): xxHash32 (seed 0) of the three words, and FNV-1a-32.
// Twin of crates/kernel/src/rng.rs.

const PRIME2: u32 = 0x85EBCA77u;
const PRIME3: u32 = 0xC2B2AE3Du;
const PRIME4: u32 = 0x27D4EB2Fu;
const PRIME5: u32 = 0x165667B1u;

fn xx_round(h: u32, word: u32) -> u32 {
    let v = h + word * PRIME3;
    return ((v << 17u) | (v >> 15u)) * PRIME4;
}

fn draw(seed: u32, stream: u32, counter: u32) -> u32 {
    var h = PRIME5 + 12u;
    h = xx_round(h, seed);
    h = xx_round(h, stream);
    h = xx_round(h, counter);
    h = h ^ (h >> 15u);
    h = h * PRIME2;
    h = h ^ (h >> 13u);
    h = h * PRIME3;
    h = h ^ (h >> 16u);
    return h;
}

fn fnv_word(h: u32, v: u32) -> u32 {
    var x = h;
    x = (x ^ (v & 0xffu)) * 0x01000193u;
    x = (x ^ ((v >> 8u) & 0xffu)) * 0x01000193u;
    x = (x ^ ((v >> 16u) & 0xffu)) * 0x01000193u;
    x = (x ^ (v >> 24u)) * 0x01000193u;
    return x;
}
