//! Bakes an rpath to the MuJoCo library directory into every binary of the package, so that
//! `rco` and the test binaries run without `LD_LIBRARY_PATH`.
//!
//! The directory comes from `MUJOCO_DYNAMIC_LINK_DIR` (set by `.cargo/config.toml` to the
//! project's cache, or by the user), the same variable mujoco-rs links against.

use std::path::PathBuf;

fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") else {
        println!(
            "cargo::warning=MUJOCO_DYNAMIC_LINK_DIR is not set: run scripts/provision-mujoco first"
        );
        return;
    };
    let dir = PathBuf::from(dir);
    if !dir.join("libmujoco.so").exists() {
        println!(
            "cargo::error=MuJoCo is not provisioned: {} has no libmujoco.so. Run scripts/provision-mujoco (or set MUJOCO_DYNAMIC_LINK_DIR to the lib/ folder of MuJoCo 3.17.0).",
            dir.display()
        );
        return;
    }
    let dir = dir.canonicalize().unwrap_or(dir);
    println!("cargo::rustc-link-arg=-Wl,-rpath,{}", dir.display());
    println!("cargo::rustc-env=RCO_MUJOCO_LIB_DIR={}", dir.display());
}
