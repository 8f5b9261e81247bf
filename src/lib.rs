//! amnav: thousands of simulated mobile robots learning to navigate with an associative
//! memory, after Motlagh et al. (2014). The model lives in [`model`], its fixed-point
//! arithmetic in [`fixed`], the shared GPU structs in [`layout`], the CPU twins of the WGSL
//! stages in [`cpu`], and the drivers in [`batch`], [`report`] and [`cli`].

pub mod backend;
pub mod batch;
pub mod bench;
pub mod cli;
pub mod cpu;
pub mod error;
pub mod fixed;
pub mod gpu;
pub mod layout;
pub mod model;
pub mod paper;
pub mod progress;
pub mod render;
pub mod report;
pub mod rng;
pub mod sweep;

pub use error::{Error, Result};
