//! Bakes an rpath to the MuJoCo library directory (`MUJOCO_DYNAMIC_LINK_DIR`, as for the
//! `rco` binary: see the repository's `build.rs`) into the extension, so that `import
//! rco._native` finds `libmujoco.so` without `LD_LIBRARY_PATH`.

fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    match std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        Ok(dir) => println!("cargo::rustc-cdylib-link-arg=-Wl,-rpath,{dir}"),
        Err(_) => println!(
            "cargo::warning=MUJOCO_DYNAMIC_LINK_DIR is not set: run scripts/provision-mujoco first"
        ),
    }
}
