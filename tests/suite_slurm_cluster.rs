//! `rco suite slurm` on a real Slurm: the test starts its own single-node cluster on localhost
//! (munged on a socket and key of its own, slurmctld and slurmd with a config, state and spool
//! in a scratch folder, run as the current user, no cgroups), submits the emitted script with
//! `bash FILE` (a 2-task array job, then the report job depending on it), waits for the queue to
//! empty, and checks the report the Slurm jobs wrote equals the report of a local `rco suite run`
//! of the same suite (four 4-s episodes of the fixture route, so the test takes seconds, not the
//! smoke suite's minutes). Every daemon is stopped when the test ends, failed or not. Without
//! Slurm's or munge's binaries on PATH (CI images without `slurm-wlm`) it says so and passes.

mod support;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The binaries the cluster needs.
const NEEDED: [&str; 7] = [
    "munged",
    "slurmctld",
    "slurmd",
    "sbatch",
    "squeue",
    "sinfo",
    "scancel",
];

fn which(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .chain(["/usr/sbin", "/sbin"].map(PathBuf::from))
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

/// A free TCP port on 127.0.0.1 (free when asked; nothing else here takes ports at random).
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port")
}

fn current_user() -> String {
    let o = Command::new("id").arg("-un").output().expect("id runs");
    String::from_utf8_lossy(&o.stdout).trim().to_owned()
}

/// The daemons of the test's cluster: on drop (the test passed or panicked) the jobs left are
/// cancelled and every daemon is killed and reaped.
struct Cluster {
    conf: PathBuf,
    bin: PathBuf,
    daemons: Vec<(&'static str, Child)>,
    logs: PathBuf,
}

impl Cluster {
    fn command(&self, name: &str) -> Command {
        let mut c = Command::new(self.bin.join(name));
        c.env("SLURM_CONF", &self.conf);
        c
    }

    fn spawn(&mut self, name: &'static str, path: &Path, args: &[&str]) {
        let log = std::fs::File::create(self.logs.join(format!("{name}.out"))).expect("a log");
        let err = log.try_clone().expect("a log");
        let child = Command::new(path)
            .args(args)
            .env("SLURM_CONF", &self.conf)
            .stdin(Stdio::null())
            .stdout(log)
            .stderr(err)
            .spawn()
            .unwrap_or_else(|e| panic!("starting {name}: {e}"));
        self.daemons.push((name, child));
    }

    /// The daemons' logs, for a failure's message.
    fn logs(&self) -> String {
        let mut text = String::new();
        for entry in std::fs::read_dir(&self.logs)
            .into_iter()
            .flatten()
            .flatten()
        {
            let body = std::fs::read_to_string(entry.path()).unwrap_or_default();
            let tail: Vec<&str> = body.lines().rev().take(15).collect();
            text += &format!("== {}\n", entry.path().display());
            for l in tail.iter().rev() {
                text += l;
                text.push('\n');
            }
        }
        text
    }

    fn wait_for(&self, what: &str, timeout: Duration, mut ready: impl FnMut() -> bool) {
        let start = Instant::now();
        while !ready() {
            assert!(
                start.elapsed() < timeout,
                "{what} not within {timeout:?}\n{}",
                self.logs()
            );
            std::thread::sleep(Duration::from_millis(200));
        }
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if self.daemons.len() == 3 {
            let _ = self
                .command("scancel")
                .arg("--user")
                .arg(current_user())
                .status();
        }
        for (_, child) in self.daemons.iter_mut().rev() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Starts munged, slurmctld and slurmd in `root` and waits for the node to be idle.
fn start_cluster(root: &Path, bin: &Path) -> Cluster {
    use std::os::unix::fs::PermissionsExt as _;
    let user = current_user();
    let munge = root.join("munge");
    for d in ["munge", "state", "spool", "log"] {
        std::fs::create_dir_all(root.join(d)).expect("mkdir");
    }
    // munged wants its key private and the socket's folders searchable by everyone.
    for d in [root, munge.as_path()] {
        std::fs::set_permissions(d, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    }
    let mut key = vec![0u8; 1024];
    {
        use std::io::Read as _;
        std::fs::File::open("/dev/urandom")
            .and_then(|mut f| f.read_exact(&mut key))
            .expect("random bytes");
    }
    let key_file = munge.join("munge.key");
    std::fs::write(&key_file, key).expect("the key");
    std::fs::set_permissions(&key_file, std::fs::Permissions::from_mode(0o400)).expect("chmod");
    let socket = munge.join("socket");
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let conf = root.join("slurm.conf");
    let r = root.display();
    std::fs::write(
        &conf,
        format!(
            "ClusterName=rcotest
SlurmctldHost=localhost
SlurmctldPort={ctld}
SlurmdPort={d}
SlurmUser={user}
SlurmdUser={user}
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={socket}
StateSaveLocation={r}/state
SlurmdSpoolDir={r}/spool
SlurmctldPidFile={r}/slurmctld.pid
SlurmdPidFile={r}/slurmd.pid
SlurmctldLogFile={r}/log/slurmctld.log
SlurmdLogFile={r}/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
NodeName=localhost NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN
PartitionName=rcotest Nodes=localhost Default=YES MaxTime=INFINITE State=UP
",
            ctld = free_port(),
            d = free_port(),
            socket = socket.display(),
        ),
    )
    .expect("slurm.conf");
    let mut cluster = Cluster {
        conf,
        bin: bin.to_owned(),
        daemons: Vec::new(),
        logs: root.join("log"),
    };
    let munged = which("munged").expect("checked");
    let m = munge.display();
    cluster.spawn(
        "munged",
        &munged,
        &[
            "--foreground",
            "--force",
            &format!("--socket={}", socket.display()),
            &format!("--key-file={}", key_file.display()),
            &format!("--log-file={m}/munged.log"),
            &format!("--pid-file={m}/munged.pid"),
            &format!("--seed-file={m}/munged.seed"),
        ],
    );
    cluster.wait_for("munged's socket", Duration::from_secs(10), || {
        socket.exists()
    });
    let ctld = which("slurmctld").expect("checked");
    cluster.spawn("slurmctld", &ctld, &["-D", "-i"]);
    let slurmd = which("slurmd").expect("checked");
    cluster.spawn("slurmd", &slurmd, &["-D", "-N", "localhost"]);
    let mut states = String::new();
    cluster.wait_for("the node idle", Duration::from_secs(60), || {
        let o = cluster
            .command("sinfo")
            .args(["-h", "-o", "%t"])
            .output()
            .expect("sinfo runs");
        states = String::from_utf8_lossy(&o.stdout).trim().to_owned();
        states == "idle"
    });
    cluster
}

fn suite_file(dir: &Path) -> PathBuf {
    support::suites::write_doc_short_suite(
        dir,
        "slurm_tiny",
        &["aggressive", "cautious"],
        &[0, 1],
        4.0,
    )
}

fn rco(args: &[&std::ffi::OsStr]) -> std::process::Output {
    let o = Command::new(env!("CARGO_BIN_EXE_rco"))
        .args(args)
        .output()
        .expect("rco runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

#[test]
fn a_two_task_array_job_and_its_report_job_equal_a_local_run() {
    let missing: Vec<&str> = NEEDED.into_iter().filter(|n| which(n).is_none()).collect();
    if !missing.is_empty() {
        eprintln!(
            "SKIPPED: no real Slurm test here: {} not on PATH (Debian's slurm-wlm and munge \
             provide them)",
            missing.join(", ")
        );
        return;
    }
    let bin = which("sbatch")
        .and_then(|p| p.parent().map(Path::to_owned))
        .expect("checked");
    let tmp = tempfile::tempdir().expect("scratch");
    let start = Instant::now();
    let cluster = start_cluster(&tmp.path().join("cluster"), &bin);
    let suite = suite_file(tmp.path());
    let out = tmp.path().join("slurm-results");
    let script = tmp.path().join("tiny.sbatch");
    rco(&[
        "suite".as_ref(),
        "slurm".as_ref(),
        suite.as_os_str(),
        "--shards".as_ref(),
        "2".as_ref(),
        "--cpus-per-task".as_ref(),
        "1".as_ref(),
        "--time".as_ref(),
        "00:10:00".as_ref(),
        "--emit".as_ref(),
        script.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let submit = Command::new("bash")
        .arg(&script)
        .env("SLURM_CONF", &cluster.conf)
        .env("PATH", &path)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .expect("bash runs");
    assert!(
        submit.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&submit.stderr),
        cluster.logs()
    );
    let said = String::from_utf8_lossy(&submit.stdout).into_owned();
    assert!(said.contains("submitted array job"), "{said}");
    let mut queue = String::new();
    cluster.wait_for("the queue empty", Duration::from_secs(300), || {
        let o = cluster
            .command("squeue")
            .args(["-h", "-o", "%i %T"])
            .output()
            .expect("squeue runs");
        queue = String::from_utf8_lossy(&o.stdout).trim().to_owned();
        o.status.success() && queue.is_empty()
    });
    let job_logs = || -> String {
        let mut text = String::new();
        for e in std::fs::read_dir(out.join("slurm"))
            .into_iter()
            .flatten()
            .flatten()
        {
            text += &format!(
                "== {}\n{}\n",
                e.file_name().to_string_lossy(),
                std::fs::read_to_string(e.path()).unwrap_or_default()
            );
        }
        text
    };
    let logs = job_logs();
    // Two array tasks, each running its shard, and the report job.
    for shard in ["shard 0/2", "shard 1/2"] {
        assert!(logs.contains(shard), "no task ran {shard}:\n{logs}");
    }
    let slurm_md = std::fs::read_to_string(out.join("report.md"))
        .unwrap_or_else(|e| panic!("the report job wrote no report.md ({e}):\n{logs}"));
    let slurm_csv = std::fs::read_to_string(out.join("report.csv")).expect("report.csv");
    let on_slurm = start.elapsed();

    let local = tmp.path().join("local-results");
    rco(&[
        "suite".as_ref(),
        "run".as_ref(),
        suite.as_os_str(),
        "--out".as_ref(),
        local.as_os_str(),
    ]);
    rco(&["suite".as_ref(), "report".as_ref(), local.as_os_str()]);
    let local_md = std::fs::read_to_string(local.join("report.md")).expect("report.md");
    let local_csv = std::fs::read_to_string(local.join("report.csv")).expect("report.csv");
    assert_eq!(slurm_md, local_md, "the tables of Slurm and of a local run");
    assert_eq!(slurm_csv, local_csv);
    assert!(slurm_md.contains("| fixture | cautious | none | no_deficit | 2/2 |"));
    eprintln!(
        "Slurm: cluster up, 2-task array and report job done in {:.1} s",
        on_slurm.as_secs_f64()
    );
}
