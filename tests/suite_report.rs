//! The report's files on a scripted suite with step limits (no rendering, so fast):
//! `report.html` parses as XML and holds the very tables of `report.md` cell by cell, its charts
//! embedded as PNG data URIs equal to the PNG files, nothing fetched from elsewhere; the
//! step-limit Δs (ΔRC, ΔIS, ΔDS against the limit) hand-computed, negative ones included, in the
//! table and in `step_limit.png`.

use rco::suite::{self, Episode, EpisodeRunner, Manifest, Outcome, ResultsDir, RunOptions, Suite};

const STEPS: &str = r#"
name = "steps"
agents = ["aggressive"]
seeds = [0, 1]

[[route_sets]]
name = "set"
routes = ["downtown_05"]

[deficits]
classes = ["pedestrian", "bicycle"]

[[configurations]]
name = "no_deficit"

[[configurations]]
name = "deficit"
deficit = true

[[configurations]]
name = "rco_steps_1"
deficit = true
rco = true
step_limit = 1

[[configurations]]
name = "rco_steps_5"
deficit = true
rco = true
step_limit = 5
"#;

/// RC and IS by configuration (seed 1 adds 2 to RC); DS = RC × IS. Against `deficit`
/// (RC 80, IS 0.75): step limit 1 loses 10 RC and 0.05 IS, step limit 5 gains 10 and 0.15.
fn scores(e: &Episode) -> (f64, f64) {
    let (rc, is) = match e.configuration.as_str() {
        "no_deficit" => (100.0, 1.0),
        "deficit" => (80.0, 0.75),
        "rco_steps_1" => (70.0, 0.7),
        _ => (90.0, 0.9),
    };
    let bicycle = if e.deficit_label() == "bicycle" {
        -5.0
    } else {
        0.0
    };
    (rc + 2.0 * e.seed as f64 + bicycle, is)
}

struct Scripted;

impl EpisodeRunner for Scripted {
    fn run(&self, e: &Episode) -> Outcome {
        let (rc, is) = scores(e);
        let infractions = if is < 1.0 {
            serde_json::json!([{"kind": "collisions_pedestrian", "time": 1.0}])
        } else {
            serde_json::json!([])
        };
        Outcome::Finished(serde_json::json!({
            "route_id": e.route,
            "driving_score": rc * is,
            "route_completion": rc,
            "infraction_score": is,
            "average_speed_mps": 5.0,
            "driving_score_deficit_excluded": rc,
            "progress_m": 10.0 * rc,
            "infractions": infractions,
            "rco": e.rco.as_ref().map(|_| serde_json::json!({
                "plans": 2,
                "speed_control_shares": {"constant_speed": 60.0, "deceleration": 40.0},
            })),
        }))
    }
}

fn run_steps(root: &std::path::Path) -> (Vec<Episode>, suite::Report) {
    let s = Suite::parse(STEPS, "steps.toml", None).expect("parses");
    let e = suite::expand(&s).expect("expands");
    assert_eq!(e.len(), 2 * (1 + 3 * 2));
    let dir =
        ResultsDir::prepare(root, &Manifest::of(&s.file.name, &s.origin, &e)).expect("a folder");
    let summary = suite::run_suite("steps", &e, &dir, &Scripted, RunOptions::default(), &|_| {})
        .expect("runs");
    assert_eq!(summary.finished, e.len());
    let r = suite::report(&dir).expect("a report");
    r.write(root).expect("writes");
    suite::write_charts(&r, root).expect("charts");
    r.write_html(root).expect("html");
    (e, r)
}

fn close(a: Option<f64>, b: f64) -> bool {
    a.is_some_and(|a| (a - b).abs() < 1e-9)
}

#[test]
fn the_step_limit_deltas_are_each_limit_minus_the_deficit_row() {
    let tmp = tempfile::tempdir().expect("scratch");
    let (_, r) = run_steps(tmp.path());
    let d = &r.step_limit;
    assert_eq!(d.len(), 4, "two deficits × two limits: {d:?}");
    let find = |deficit: &str, limit: usize| {
        d.iter()
            .find(|x| x.deficit == deficit && x.step_limit == limit)
            .expect("a delta")
    };
    for deficit in ["pedestrian", "bicycle"] {
        let one = find(deficit, 1);
        assert_eq!(one.baseline, "deficit");
        assert!(close(one.d_rc, -10.0), "{one:?}");
        assert!(close(one.d_is, -0.05), "{one:?}");
        // DS per seed: (70 + 2s + b) × 0.7 − (80 + 2s + b) × 0.75, the mean over s = 0, 1.
        let b = if deficit == "bicycle" { -5.0 } else { 0.0 };
        let ds = (0..2)
            .map(|s| {
                let s = f64::from(s);
                (70.0 + 2.0 * s + b) * 0.7 - (80.0 + 2.0 * s + b) * 0.75
            })
            .sum::<f64>()
            / 2.0;
        assert!(close(one.d_ds, ds), "{one:?} against {ds}");
        let five = find(deficit, 5);
        assert!(close(five.d_rc, 10.0), "{five:?}");
        assert!(close(five.d_is, 0.15), "{five:?}");
    }
    // Ordered by deficit as in the report, then by limit.
    let order: Vec<(String, usize)> = d
        .iter()
        .map(|x| (x.deficit.clone(), x.step_limit))
        .collect();
    assert_eq!(
        order,
        [
            ("pedestrian".to_owned(), 1),
            ("pedestrian".to_owned(), 5),
            ("bicycle".to_owned(), 1),
            ("bicycle".to_owned(), 5)
        ]
    );
    let md = std::fs::read_to_string(tmp.path().join("report.md")).expect("report.md");
    assert!(md.contains("\n## Step limit\n"), "{md}");
    assert!(
        md.contains("| set | aggressive | pedestrian | 1 | deficit | -10.00 | -0.050 |"),
        "{md}"
    );
    assert!(
        md.contains("| set | aggressive | bicycle | 5 | deficit | +10.00 | +0.150 |"),
        "{md}"
    );
    // The figure: three panels (ΔRC, ΔIS, ΔDS) for the one route set × agent.
    let png = std::fs::read(tmp.path().join("step_limit.png")).expect("step_limit.png");
    let decoder = png::Decoder::new(std::io::Cursor::new(&png));
    let reader = decoder.read_info().expect("a PNG");
    let info = reader.info();
    assert_eq!((info.width, info.height), (1000, 900));
}

/// The text of an element, its descendants' included.
fn text_of(node: roxmltree::Node) -> String {
    node.descendants()
        .filter(|n| n.is_text())
        .filter_map(|n| n.text())
        .collect()
}

#[test]
fn the_html_report_holds_the_markdown_tables_and_embeds_its_charts() {
    let tmp = tempfile::tempdir().expect("scratch");
    let (_, r) = run_steps(tmp.path());
    let html = std::fs::read_to_string(tmp.path().join("report.html")).expect("report.html");
    let doc = roxmltree::Document::parse_with_options(
        &html,
        roxmltree::ParsingOptions {
            allow_dtd: true,
            ..Default::default()
        },
    )
    .expect("well-formed");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "html");
    let title = root
        .descendants()
        .find(|n| n.has_tag_name("h1"))
        .map(text_of);
    assert_eq!(title.as_deref(), Some("Suite steps (rco 0.1.0)"));
    // CSS inline, nothing fetched: no stylesheet link, no script, every image a data URI.
    assert!(root.descendants().any(|n| n.has_tag_name("style")));
    assert!(
        !root
            .descendants()
            .any(|n| n.has_tag_name("script") || n.has_tag_name("link"))
    );
    let tables: Vec<roxmltree::Node> = root
        .descendants()
        .filter(|n| n.has_tag_name("table"))
        .collect();
    let expected = r.tables();
    assert_eq!(tables.len(), expected.len());
    assert_eq!(expected.len(), 4, "main, per km, per route, step limit");
    for (node, table) in tables.iter().zip(&expected) {
        let header: Vec<String> = node
            .descendants()
            .filter(|n| n.has_tag_name("th"))
            .map(text_of)
            .collect();
        assert_eq!(header, table.header);
        let rows: Vec<Vec<String>> = node
            .descendants()
            .filter(|n| n.has_tag_name("tr"))
            .skip(1)
            .map(|tr| {
                tr.children()
                    .filter(|n| n.has_tag_name("td"))
                    .map(text_of)
                    .collect()
            })
            .collect();
        let want: Vec<Vec<String>> = table
            .rows
            .iter()
            .map(|row| row.iter().map(|c| c.text.clone()).collect())
            .collect();
        assert_eq!(rows, want);
    }
    // The Markdown shows the same tables.
    let md = std::fs::read_to_string(tmp.path().join("report.md")).expect("report.md");
    for t in &expected {
        assert!(md.contains(&t.markdown()), "{}", t.markdown());
    }
    let images: Vec<(String, String)> = root
        .descendants()
        .filter(|n| n.has_tag_name("img"))
        .map(|n| {
            (
                n.attribute("alt").unwrap_or_default().to_owned(),
                n.attribute("src").unwrap_or_default().to_owned(),
            )
        })
        .collect();
    let names: Vec<&str> = images.iter().map(|(a, _)| a.as_str()).collect();
    assert_eq!(names, ["ds.png", "speed_control.png", "step_limit.png"]);
    for (name, src) in &images {
        let data = src
            .strip_prefix("data:image/png;base64,")
            .unwrap_or_else(|| panic!("{name} is not embedded: {}", &src[..40.min(src.len())]));
        use base64::Engine as _;
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(data)
            .expect("base64");
        let file = std::fs::read(tmp.path().join(name)).expect("the PNG file");
        assert_eq!(bytes, file, "{name}");
    }
}

/// `rco suite report` on two real 4-s episodes: `results.json` is the leaderboard's
/// checkpoint shape, each record's keys and values those of its episode's result, the global
/// record their means, and rco's leaderboard reader accepts it.
#[test]
fn the_merged_results_file_is_leaderboard_shaped() {
    let tmp = tempfile::tempdir().expect("scratch");
    let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let suite = tmp.path().join("two.toml");
    std::fs::write(
        &suite,
        format!(
            "name = \"two\"\nagents = [\"aggressive\", \"cautious\"]\nseeds = [0]\n\
             [[route_sets]]\nname = \"fixture\"\nroutes = [\"{}\"]\n\
             [[configurations]]\nname = \"no_deficit\"\n[run]\nmax_game_s = 4.0\n",
            fixtures.join("doc_short.toml").display()
        ),
    )
    .expect("the suite");
    let out = tmp.path().join("out");
    for args in [
        vec![
            "suite".as_ref(),
            "run".as_ref(),
            suite.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ],
        vec!["suite".as_ref(), "report".as_ref(), out.as_os_str()],
    ] {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_rco"))
            .args(args)
            .output()
            .expect("rco runs");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let read = |p: std::path::PathBuf| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(&p).expect("reads")).expect("JSON")
    };
    let file = read(out.join("results.json"));
    let manifest = read(out.join("suite.json"));
    let records = file["_checkpoint"]["records"].as_array().expect("records");
    assert_eq!(records.len(), 2);
    assert_eq!(file["_checkpoint"]["progress"], serde_json::json!([2, 2]));
    let mut ds = Vec::new();
    for (i, rec) in records.iter().enumerate() {
        let entry = &manifest["episodes"][i];
        let hash = entry["hash"].as_str().expect("a hash");
        let episode = read(out.join("episodes").join(format!("{hash}.json")));
        let res = &episode["result"];
        assert_eq!(rec["index"], i);
        assert!(
            rec["route_id"]
                .as_str()
                .is_some_and(|id| id.starts_with("RouteScenario_")),
            "{}",
            rec["route_id"]
        );
        assert_eq!(rec["status"], res["status"]);
        assert_eq!(rec["scores"]["score_composed"], res["driving_score"]);
        assert_eq!(rec["scores"]["score_route"], res["route_completion"]);
        assert_eq!(rec["scores"]["score_penalty"], res["infraction_score"]);
        assert_eq!(rec["meta"]["route_length"], res["route_length_m"]);
        assert_eq!(rec["meta"]["duration_game"], res["game_time_s"]);
        let kinds = rec["infractions"].as_object().expect("by kind");
        assert_eq!(kinds.len(), 9);
        for (kind, list) in kinds {
            let n = res["infractions"]
                .as_array()
                .expect("a list")
                .iter()
                .filter(|x| x["kind"] == kind.as_str())
                .count();
            assert_eq!(list.as_array().map(Vec::len), Some(n), "{kind}");
        }
        assert_eq!(rec["rco"]["episode_id"], entry["id"]);
        assert_eq!(rec["rco"]["episode_hash"], hash);
        assert_eq!(rec["rco"]["route_id"], "doc_short");
        ds.push(res["driving_score"].as_f64().expect("DS"));
    }
    let global = &file["_checkpoint"]["global_record"];
    let mean = ds.iter().sum::<f64>() / 2.0;
    assert!((global["scores"]["score_composed"].as_f64().expect("a mean") - mean).abs() < 1e-9);
    assert!(global["scores_std_dev"]["score_composed"].is_f64());
    assert_eq!(global["index"], -1);
    assert_eq!(file["values"][0], format!("{mean:.3}"));
    assert_eq!(file["labels"][0], "Avg. driving score");
    assert_eq!(file["entry_status"], "Finished with agent errors");
    assert_eq!(file["rco"]["suite"], "two");
    // rco's reader of leaderboard files (Python's standard library) accepts it.
    let py = std::env::var("RCO_PYTHON").unwrap_or_else(|_| "python3".into());
    match std::process::Command::new(&py)
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scripts/read-leaderboard-results"
        ))
        .arg(out.join("results.json"))
        .output()
    {
        Ok(o) => assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr)),
        Err(e) => {
            assert!(std::env::var_os("CI").is_none(), "no Python under CI");
            eprintln!("skipped the reader: no Python ({e})");
        }
    }
}

/// Which recordings `--record failures` keeps: failed episodes and ones with an infraction
/// other than a route timeout; `all` every one, `none` none.
#[test]
fn the_record_policy_keeps_failures_and_infractions() {
    use suite::RecordPolicy;
    let with = |kind: &str| {
        Outcome::Finished(serde_json::json!({"infractions": [{"kind": kind, "time": 1.0}]}))
    };
    let clean = Outcome::Finished(serde_json::json!({"infractions": []}));
    let failed = Outcome::Failed("no world".into());
    let f = RecordPolicy::Failures;
    assert!(f.keeps(&with("collisions_pedestrian")));
    assert!(f.keeps(&with("red_light")));
    assert!(f.keeps(&failed));
    assert!(!f.keeps(&with("route_timeout")));
    assert!(!f.keeps(&clean));
    assert!(RecordPolicy::All.keeps(&clean));
    assert!(!RecordPolicy::None.keeps(&failed));
    assert!(!RecordPolicy::All.keeps(&Outcome::Interrupted));
}

/// `rco suite run --record all` on two real 4-s episodes keeps a recording per episode and the
/// report links each row's and each route's episodes to them (relative links, in report.md and
/// report.html); `--record failures` on the same clean episodes keeps none and links none.
#[test]
fn recordings_are_kept_by_policy_and_linked_from_the_report() {
    let tmp = tempfile::tempdir().expect("scratch");
    let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let suite = tmp.path().join("rec.toml");
    std::fs::write(
        &suite,
        format!(
            "name = \"rec\"\nagents = [\"aggressive\"]\nseeds = [0, 1]\n\
             [[route_sets]]\nname = \"fixture\"\nroutes = [\"{}\"]\n\
             [[configurations]]\nname = \"no_deficit\"\n[run]\nmax_game_s = 3.0\n",
            fixtures.join("doc_short.toml").display()
        ),
    )
    .expect("the suite");
    let rco = |args: &[&std::ffi::OsStr]| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_rco"))
            .args(args)
            .output()
            .expect("rco runs");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let all = tmp.path().join("all");
    rco(&[
        "suite".as_ref(),
        "run".as_ref(),
        suite.as_os_str(),
        "--out".as_ref(),
        all.as_os_str(),
        "--record".as_ref(),
        "all".as_ref(),
    ]);
    rco(&["suite".as_ref(), "report".as_ref(), all.as_os_str()]);
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(all.join("suite.json")).expect("reads"))
            .expect("JSON");
    let md = std::fs::read_to_string(all.join("report.md")).expect("report.md");
    let html = std::fs::read_to_string(all.join("report.html")).expect("report.html");
    for (seed, e) in manifest["episodes"]
        .as_array()
        .expect("episodes")
        .iter()
        .enumerate()
    {
        let href = format!("recordings/{}.rrd", e["hash"].as_str().expect("a hash"));
        let size = std::fs::metadata(all.join(&href)).map(|m| m.len());
        assert!(size.as_ref().is_ok_and(|n| *n > 1000), "{href}: {size:?}");
        assert!(
            md.contains(&format!("[doc_short/seed{seed}]({href})")),
            "{md}"
        );
        assert!(md.contains(&format!("[seed{seed}]({href})")), "{md}");
        assert!(
            html.contains(&format!("<a href=\"{href}\">doc_short/seed{seed}</a>")),
            "{html}"
        );
    }
    let failures = tmp.path().join("failures");
    rco(&[
        "suite".as_ref(),
        "run".as_ref(),
        suite.as_os_str(),
        "--out".as_ref(),
        failures.as_os_str(),
        "--record".as_ref(),
        "failures".as_ref(),
    ]);
    rco(&["suite".as_ref(), "report".as_ref(), failures.as_os_str()]);
    let kept = std::fs::read_dir(failures.join("recordings"))
        .map(|d| d.count())
        .unwrap_or(0);
    assert_eq!(kept, 0, "clean episodes keep no recording");
    let md = std::fs::read_to_string(failures.join("report.md")).expect("report.md");
    assert!(!md.contains("recordings/"), "{md}");
}
