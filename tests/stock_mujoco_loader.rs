//! Protects the export contract: worlds written by rco (the test track, the proving ground
//! and every town with its actor pool) load in stock MuJoCo 3.17
//! (`mujoco.MjModel.from_xml_path` of the PyPI wheel) with the same bodies, geoms, actuators
//! and sensors as rco's own loader sees.
//!
//! The interpreter comes from `RCO_PYTHON`, which `scripts/test` provisions. Without it the
//! test is skipped with a message, except under CI (`CI` set), where it fails.

use std::process::Command;

fn python() -> Option<String> {
    if let Ok(p) = std::env::var("RCO_PYTHON") {
        return Some(p);
    }
    let local = concat!(env!("CARGO_MANIFEST_DIR"), "/.cache/pyenv/bin/python");
    std::path::Path::new(local)
        .exists()
        .then(|| local.to_owned())
}

#[test]
fn exported_worlds_load_in_stock_mujoco() {
    let Some(py) = python() else {
        assert!(
            std::env::var_os("CI").is_none(),
            "RCO_PYTHON is not set under CI: run scripts/test"
        );
        eprintln!("skipped: no stock MuJoCo Python (run scripts/provision-python or scripts/test)");
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let mut worlds = vec![
        (
            "test_track".to_owned(),
            rco::stage::test_track::build(0.9).source,
        ),
        ("proving_ground".to_owned(), rco::dynamics::proving_ground()),
    ];
    for (name, _) in rco::town::BUILTIN_TOWNS {
        let town = rco::town::Town::load(name).expect("town loads");
        let pool = rco::traffic::Density::Medium.pool(&town);
        let atmosphere = rco::kinds::atmosphere::Atmosphere::new(
            rco::kinds::atmosphere::Weather::HardRain,
            rco::kinds::atmosphere::Daylight::Night,
        );
        worlds.push((name.to_owned(), town.compile(&atmosphere, pool, 1)));
    }
    for (name, source) in worlds {
        let path = dir.path().join(format!("{name}/{name}.xml"));
        source.write_to(&path).expect("writes");
        let ours = source.load().expect("rco loads it");
        let script = "import sys, mujoco\nm = mujoco.MjModel.from_xml_path(sys.argv[1])\nprint(m.nbody, m.ngeom, m.nu, m.nsensor, m.ncam)";
        let out = Command::new(&py)
            .arg("-c")
            .arg(script)
            .arg(&path)
            .output()
            .expect("python runs");
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let counts = String::from_utf8_lossy(&out.stdout).trim().to_owned();
        let expected = format!(
            "{} {} {} {} {}",
            ours.nbody(),
            ours.ngeom(),
            ours.nu(),
            ours.nsensor(),
            ours.ncam()
        );
        assert_eq!(counts, expected, "{name}: stock MuJoCo and rco disagree");
    }
}
