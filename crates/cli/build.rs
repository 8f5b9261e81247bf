//! Gives the tests of the top level's `tests/` (this crate's integration tests) the
//! repository's top level, as `AMNAV_ROOT`: the worlds, sweeps and docs they read are there.

fn main() {
    let manifest = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default();
    let root = std::path::Path::new(&manifest).join("../..");
    let root = root.canonicalize().unwrap_or(root);
    println!("cargo:rustc-env=AMNAV_ROOT={}", root.display());
    println!("cargo:rerun-if-changed=build.rs");
}
