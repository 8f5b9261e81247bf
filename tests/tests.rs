//! The integration tests, as one test binary: the `amnav` binary end to end, and the public
//! API of the library. The engine's internals are tested in `src/tests/`.

/// The repository's top level, where `worlds/`, `sweeps/` and `docs/` are: the command line's
/// crate is `crates/cli`, two folders down.
const ROOT: &str = env!("AMNAV_ROOT");

mod animate;
mod cli;
mod folders;
mod hostile;
mod paper;
mod probe;
mod render;
mod world_files;
