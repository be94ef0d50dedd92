//! Puts `link/memory.x` where the linker finds it first (OUT_DIR), and refuses a stray
//! `memory.x` in the crate root, which the linker would silently prefer over it.

use std::{env, fs, path::PathBuf};

fn main() {
    let manifest = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let stray = manifest.join("memory.x");
    if stray.exists() {
        panic!(
            "{} would override link/memory.x; remove it (the budget lives in link/memory.x)",
            stray.display()
        );
    }
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets it"));
    fs::copy(manifest.join("link/memory.x"), out.join("memory.x"))
        .expect("copy link/memory.x to OUT_DIR");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=link/memory.x");
    println!("cargo:rerun-if-changed=memory.x");
}
