//! The model as a user states it: worlds from their files, parameters and presets, and their
//! one-time conversion to the fixed-point structs of [`crate::layout`].

pub mod family;
pub mod params;
pub mod paths;
pub mod world;
