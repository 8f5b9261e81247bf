//! The kernel of amnav: the fixed-point model that its CPU path and its GPU path share, and
//! nothing heavier than `bytemuck`.
//!
//! - [`layout`]: every struct that crosses to the GPU, with its layout asserted;
//! - [`fixed`]: the fixed-point units, products, square root, sine table and atan2;
//! - [`rng`]: the counter-based random numbers and the FNV-1a hash;
//! - [`cpu`]: one Rust twin per WGSL stage;
//! - [`shaders`]: the WGSL stages themselves (`shaders/` at the top of the repository).

#![warn(missing_docs)]

pub mod cpu;
pub mod fixed;
pub mod layout;
pub mod rng;
pub mod shaders;
