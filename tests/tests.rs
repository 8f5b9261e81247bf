//! The integration tests, as one test binary: the `amnav` binary end to end, and the public
//! API of the library. The engine's internals are tested in `src/tests/`.

mod animate;
mod cli;
mod folders;
mod hostile;
mod paper;
mod render;
mod world_files;
