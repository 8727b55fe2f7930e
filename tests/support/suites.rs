//! Small suite files as the suite tests write them: the `doc_short` fixture route, the
//! no-deficit configuration, a few seconds of game time.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The text of a suite `name` running `agents` × `seeds` on `doc_short` without deficit, each
/// episode capped at `max_game_s`.
pub fn doc_short_suite(name: &str, agents: &[&str], seeds: &[u64], max_game_s: f64) -> String {
    let route = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/doc_short.toml");
    let agents: Vec<String> = agents.iter().map(|a| format!("\"{a}\"")).collect();
    let seeds: Vec<String> = seeds.iter().map(u64::to_string).collect();
    format!(
        r#"
name = "{name}"
agents = [{}]
seeds = [{}]
[[route_sets]]
name = "fixture"
routes = ["{}"]
[[configurations]]
name = "no_deficit"
[run]
max_game_s = {max_game_s:?}
"#,
        agents.join(", "),
        seeds.join(", "),
        route.display()
    )
}

/// [`doc_short_suite`] written to `dir/NAME.toml`; its path.
pub fn write_doc_short_suite(
    dir: &Path,
    name: &str,
    agents: &[&str],
    seeds: &[u64],
    max_game_s: f64,
) -> PathBuf {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, doc_short_suite(name, agents, seeds, max_game_s))
        .expect("writes the suite");
    path
}
