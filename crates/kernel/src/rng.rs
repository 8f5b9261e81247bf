//! The counter-based random numbers `r = H(seed, stream, counter)` and the FNV-1a hash of
//! memory codes. H is xxHash32 (seed 0) over the 12 bytes of the three words, little-endian.
//! Keep in step with `shaders/rng.wgsl`.

// The constants are xxHash32's and FNV-1a's, named as in `shaders/rng.wgsl`.
#![allow(missing_docs)]

pub const PRIME2: u32 = 0x85EB_CA77;
pub const PRIME3: u32 = 0xC2B2_AE3D;
pub const PRIME4: u32 = 0x27D4_EB2F;
pub const PRIME5: u32 = 0x1656_67B1;

/// xxHash32 of the little-endian bytes of `[seed, stream, counter]`, with hash seed 0.
#[inline]
pub fn draw(seed: u32, stream: u32, counter: u32) -> u32 {
    let mut h = PRIME5.wrapping_add(12);
    for word in [seed, stream, counter] {
        h = h.wrapping_add(word.wrapping_mul(PRIME3));
        h = h.rotate_left(17).wrapping_mul(PRIME4);
    }
    h ^= h >> 15;
    h = h.wrapping_mul(PRIME2);
    h ^= h >> 13;
    h = h.wrapping_mul(PRIME3);
    h ^= h >> 16;
    h
}

/// FNV-1a, 32 bits.
#[derive(Clone, Copy, Debug)]
pub struct Fnv1a(u32);

impl Fnv1a {
    pub const fn new() -> Self {
        Fnv1a(0x811C_9DC5)
    }

    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u32;
            self.0 = self.0.wrapping_mul(0x0100_0193);
        }
    }

    pub fn write_u32(&mut self, v: u32) {
        self.write(&v.to_le_bytes());
    }

    pub fn finish(&self) -> u32 {
        self.0
    }
}

impl Default for Fnv1a {
    fn default() -> Self {
        Self::new()
    }
}
