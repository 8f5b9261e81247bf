//! The engine of amnav: the model as a user states it (worlds, families, parameters and
//! presets), batches compiled to the flat arrays both paths read, the CPU engine, the GPU
//! driver, the stepping session an agent drives ([`session::Session`]), and the opening of an
//! engine ([`backend::EngineSpec::open`]). It runs on the kernel
//! (`amnav-kernel`): the fixed-point model, the GPU structs and the CPU twins of the WGSL
//! stages.

#![warn(missing_docs)]

pub mod backend;
pub mod batch;
pub mod choice;
pub mod error;
pub mod gpu;
pub mod model;
pub mod progress;
pub mod session;
pub mod stdout;

// The kernel's modules keep the kernel's name (`amnav_kernel::layout`, ...): code shows where
// it crosses a crate.
pub use error::{Error, Result};
