//! Records the git commit the engine was built from (empty outside a git checkout), for the
//! manifests of sweeps and the report of `amnav paper`, marked when the sources differ from it.

use std::path::Path;
use std::process::Command;

fn main() {
    let commit = Command::new("git")
        .args(["rev-parse", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    // Built from sources that differ from the commit: say so.
    let dirty = !commit.is_empty()
        && Command::new("git")
            .args([
                "status",
                "--porcelain",
                "--untracked-files=no",
                "--",
                "src",
                "crates",
                "shaders",
                "Cargo.toml",
                "build.rs",
            ])
            .output()
            .is_ok_and(|o| o.status.success() && !o.stdout.is_empty());
    let commit = if dirty {
        format!("{commit} (with uncommitted changes)")
    } else {
        commit
    };
    println!("cargo:rustc-env=AMNAV_GIT_COMMIT={commit}");
    println!("cargo:rerun-if-changed=build.rs");
    for path in [
        ".git/HEAD",
        ".git/refs/heads",
        ".git/packed-refs",
        ".git/index",
        "src",
        "crates",
        "shaders",
    ] {
        if Path::new(path).exists() {
            println!("cargo:rerun-if-changed={path}");
        }
    }
}
