//! `rco suite slurm`: the sbatch array script's text (array size, the shard of each task, the
//! report job after the array, quoting), checked by bash's parser, and its two paths run with
//! stand-ins for `sbatch` and `rco` on PATH (no Slurm needed; `suite_slurm_cluster.rs` runs it
//! on a real one): on a login node it submits itself as the array and then the report job
//! depending on it; as array task 1 of 2 it runs `rco suite run SUITE --out DIR --shard 1/2`. Also the command line of `rco suite`.

use std::path::Path;
use std::process::Command;

use rco::suite::{SlurmOptions, slurm_script};

fn options() -> SlurmOptions {
    SlurmOptions {
        suite: "smoke".into(),
        out: "/scratch/my results".into(),
        shards: 2,
        rco: "/opt/rco/bin/rco".into(),
        jobs: 1,
        cpus_per_task: 2,
        time: "02:00:00".into(),
        partition: Some("cpu".into()),
    }
}

#[test]
fn the_script_text_is_an_array_with_a_report_after_it() {
    let text = slurm_script(&options());
    for line in [
        "#!/bin/bash",
        "#SBATCH --array=0-1",
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --time=02:00:00",
        "#SBATCH --partition=cpu",
        "#SBATCH --output=/scratch/my results/slurm/%A_%a.out",
        "RCO=/opt/rco/bin/rco",
        "SUITE=smoke",
        "OUT='/scratch/my results'",
        "SHARDS=2",
        "exec \"$RCO\" suite run \"$SUITE\" --out \"$OUT\" --shard \"$SLURM_ARRAY_TASK_ID/$SHARDS\" --jobs 1",
    ] {
        assert!(
            text.lines().any(|l| l == line),
            "missing {line:?} in\n{text}"
        );
    }
    assert!(text.contains("--dependency=afterany:\"$array\""), "{text}");
    let status = Command::new("bash")
        .arg("-n")
        .arg("-c")
        .arg(&text)
        .status()
        .expect("bash runs");
    assert!(status.success(), "bash -n accepts the script");
}

fn write_exe(path: &Path, text: &str) {
    std::fs::write(path, text).expect("writes");
    use std::os::unix::fs::PermissionsExt as _;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).expect("chmod");
}

#[test]
fn the_script_submits_itself_and_runs_its_shard() {
    let tmp = tempfile::tempdir().expect("scratch");
    let bin = tmp.path().join("bin");
    std::fs::create_dir(&bin).expect("mkdir");
    let log = tmp.path().join("calls.log");
    write_exe(
        &bin.join("sbatch"),
        &format!(
            "#!/bin/bash\necho \"sbatch $*\" >> '{}'\necho 4242\n",
            log.display()
        ),
    );
    let fake_rco = bin.join("rco");
    write_exe(
        &fake_rco,
        &format!("#!/bin/bash\necho \"rco $*\" >> '{}'\n", log.display()),
    );
    let out = tmp.path().join("results");
    let script = tmp.path().join("smoke.sbatch");
    let made = Command::new(env!("CARGO_BIN_EXE_rco"))
        .args(["suite", "slurm", "smoke", "--shards", "2", "--emit"])
        .arg(&script)
        .arg("--out")
        .arg(&out)
        .arg("--rco-bin")
        .arg(&fake_rco)
        .output()
        .expect("rco runs");
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    let text = std::fs::read_to_string(&script).expect("the script");
    assert!(text.contains("#SBATCH --array=0-1"));
    assert!(text.contains(&format!("OUT={}", out.display())));
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let submit = Command::new("bash")
        .arg(&script)
        .env("PATH", &path)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .expect("bash runs");
    assert!(
        submit.status.success(),
        "{}",
        String::from_utf8_lossy(&submit.stderr)
    );
    let task = Command::new("bash")
        .arg(&script)
        .env("PATH", &path)
        .env("SLURM_ARRAY_TASK_ID", "1")
        .output()
        .expect("bash runs");
    assert!(
        task.status.success(),
        "{}",
        String::from_utf8_lossy(&task.stderr)
    );
    let calls = std::fs::read_to_string(&log).expect("the log");
    let lines: Vec<&str> = calls.lines().collect();
    assert_eq!(lines.len(), 3, "{calls}");
    assert_eq!(lines[0], format!("sbatch --parsable {}", script.display()));
    assert!(
        lines[1].starts_with(
            "sbatch --parsable --job-name=rco-suite-report --dependency=afterany:4242"
        ),
        "{}",
        lines[1]
    );
    assert!(
        lines[1].contains(&format!("suite report {}", out.display())),
        "{}",
        lines[1]
    );
    assert_eq!(
        lines[2],
        format!(
            "rco suite run smoke --out {} --shard 1/2 --jobs 1",
            out.display()
        )
    );
    assert!(out.join("slurm").is_dir());
}

#[test]
fn the_command_line_lists_expands_and_refuses() {
    let rco = env!("CARGO_BIN_EXE_rco");
    let list = Command::new(rco)
        .args(["suite", "list"])
        .output()
        .expect("runs");
    let text = String::from_utf8_lossy(&list.stdout);
    for name in [
        "smoke",
        "table1",
        "ablation",
        "step_limit",
        "speed_control",
        "plan_vs_tick",
    ] {
        assert!(text.contains(name), "{text}");
    }
    let shard = Command::new(rco)
        .args(["suite", "episodes", "smoke", "--shard", "1/2"])
        .output()
        .expect("runs");
    assert!(shard.status.success());
    let lines = String::from_utf8_lossy(&shard.stdout).lines().count();
    assert_eq!(lines, 3, "half of the six smoke episodes");
    let schema = Command::new(rco)
        .args(["suite", "schema"])
        .output()
        .expect("runs");
    let value: serde_json::Value = serde_json::from_slice(&schema.stdout).expect("JSON");
    assert!(value["properties"]["configurations"].is_object());
    let bad = Command::new(rco)
        .args(["suite", "run", "nosuch", "--out", "/tmp/never"])
        .output()
        .expect("runs");
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("unknown suite \"nosuch\""), "{err}");
    let env_shard = Command::new(rco)
        .args(["suite", "run", "smoke", "--out", "/tmp/never-made"])
        .env("JOB_COMPLETION_INDEX", "0")
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&env_shard.stderr);
    assert!(err.contains("--shard-count"), "{err}");
}

/// The Kubernetes Indexed Job: N completions, the shard from JOB_COMPLETION_INDEX (which
/// `rco suite run --shard-count N` reads), the results folder on the claim. Checked as JSON
/// by its fields (no Kubernetes client library is kept here).
#[test]
fn the_kubernetes_manifest_is_an_indexed_job() {
    let o = Command::new(env!("CARGO_BIN_EXE_rco"))
        .args([
            "suite",
            "k8s",
            "table1",
            "--out",
            "/results",
            "--shards",
            "50",
            "--image",
            "example.org/rco:0.1",
            "--parallelism",
            "10",
            "--jobs",
            "2",
        ])
        .output()
        .expect("rco runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let job: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    assert_eq!(job["apiVersion"], "batch/v1");
    assert_eq!(job["kind"], "Job");
    assert_eq!(job["metadata"]["name"], "rco-suite-table1");
    let spec = &job["spec"];
    assert_eq!(spec["completionMode"], "Indexed");
    assert_eq!(spec["completions"], 50);
    assert_eq!(spec["parallelism"], 10);
    let pod = &spec["template"]["spec"];
    assert_eq!(pod["restartPolicy"], "Never");
    let c = &pod["containers"][0];
    assert_eq!(c["image"], "example.org/rco:0.1");
    let command: Vec<&str> = c["command"]
        .as_array()
        .expect("a command")
        .iter()
        .filter_map(|v| v.as_str())
        .collect();
    assert_eq!(
        command,
        [
            "rco",
            "suite",
            "run",
            "table1",
            "--out",
            "/results",
            "--shard-count",
            "50",
            "--jobs",
            "2"
        ]
    );
    assert!(
        c.get("env").is_none(),
        "llvmpipe keeps its own threads: {c}"
    );
    assert_eq!(c["volumeMounts"][0]["mountPath"], "/results");
    assert_eq!(
        pod["volumes"][0]["persistentVolumeClaim"]["claimName"],
        "rco-results"
    );
    assert_eq!(
        rco::suite::dns_label("rco-suite-My_Suite"),
        "rco-suite-my-suite"
    );
    // The pod's command takes its shard from the index Kubernetes sets.
    let tmp = tempfile::tempdir().expect("scratch");
    let shard = Command::new(env!("CARGO_BIN_EXE_rco"))
        .args(["suite", "run", "smoke", "--shard-count", "7", "--out"])
        .arg(tmp.path())
        .env("JOB_COMPLETION_INDEX", "9")
        .output()
        .expect("rco runs");
    let err = String::from_utf8_lossy(&shard.stderr);
    assert!(
        !shard.status.success() && err.contains("shard 9/7"),
        "{err}"
    );
}

/// `rco suite run --jobs N`: the environment is left alone (`LP_NUM_THREADS` is reported as
/// the user set it, and not set otherwise), and with several workers each episode draws its
/// cameras one after another, with one at once. An empty shard, so nothing renders.
#[test]
fn several_workers_draw_cameras_in_turn_and_leave_llvmpipe_alone() {
    let tmp = tempfile::tempdir().expect("scratch");
    let suite = tmp.path().join("one.toml");
    std::fs::write(
        &suite,
        "name = \"one\"\nagents = [\"aggressive\"]\nseeds = [0]\n[[route_sets]]\n\
         name = \"s\"\nroutes = [\"downtown_05\"]\n[[configurations]]\nname = \"no_deficit\"\n",
    )
    .expect("the suite");
    let run = |jobs: &str, user: Option<&str>| -> (serde_json::Value, String) {
        let mut c = Command::new(env!("CARGO_BIN_EXE_rco"));
        c.args(["suite", "run"])
            .arg(&suite)
            .arg("--out")
            .arg(tmp.path().join("out"))
            .args(["--shard", "1/2", "--jobs", jobs]);
        match user {
            Some(v) => c.env("LP_NUM_THREADS", v),
            None => c.env_remove("LP_NUM_THREADS"),
        };
        let o = c.output().expect("rco runs");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        (
            serde_json::from_slice(&o.stdout).expect("a JSON summary"),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (two, said) = run("2", None);
    assert_eq!(two["in_shard"], 0);
    assert!(two["lp_num_threads"].is_null(), "{two}");
    assert_eq!(
        two["render_threads"], 1,
        "cameras one after another beside other workers"
    );
    assert_eq!(
        two["render_threads_own"], 0,
        "the renderer of its own draws at once in its one context"
    );
    assert!(said.contains("2 worker(s), into"), "{said}");
    let (theirs, said) = run("2", Some("4"));
    assert_eq!(theirs["lp_num_threads"], "4", "the user's value stays");
    assert!(said.contains("2 worker(s) (LP_NUM_THREADS=4)"), "{said}");
    let (one, said) = run("1", None);
    assert!(one["lp_num_threads"].is_null(), "{one}");
    assert_eq!(
        one["render_threads"], 0,
        "one worker draws its cameras at once"
    );
    assert!(!said.contains("LP_NUM_THREADS"), "{said}");
}
