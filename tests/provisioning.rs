//! Protects MuJoCo provisioning: the script is idempotent, honours a user's
//! `MUJOCO_DYNAMIC_LINK_DIR`, and says what is wrong when that folder has no library; the
//! binaries carry an rpath so they run without `LD_LIBRARY_PATH`.

use std::process::Command;

fn script() -> Command {
    Command::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scripts/provision-mujoco"
    ))
}

#[test]
fn provisioning_is_idempotent_and_reports_the_library_folder() {
    let first = script()
        .env_remove("MUJOCO_DYNAMIC_LINK_DIR")
        .output()
        .expect("runs");
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let second = script()
        .env_remove("MUJOCO_DYNAMIC_LINK_DIR")
        .output()
        .expect("runs");
    assert_eq!(first.stdout, second.stdout);
    let dir = String::from_utf8_lossy(&first.stdout).trim().to_owned();
    assert!(
        std::path::Path::new(&dir)
            .join("libmujoco.so.3.17.0")
            .is_file(),
        "{dir}"
    );
}

#[test]
fn a_wrong_user_folder_is_a_clear_error() {
    let out = script()
        .env("MUJOCO_DYNAMIC_LINK_DIR", "/nonexistent/mujoco/lib")
        .output()
        .expect("runs");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("has no libmujoco.so") && stderr.contains("3.17.0"),
        "{stderr}"
    );
}

#[test]
fn binaries_run_without_ld_library_path() {
    let out = Command::new(env!("CARGO_BIN_EXE_rco"))
        .arg("--version")
        .env_remove("LD_LIBRARY_PATH")
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
