//! Protects streaming to a live viewer: an episode streamed over gRPC to a running Rerun
//! server (the `rerun` tool of the same version, saving what it receives with `--save`) and
//! saved to a file at the same time arrives whole: the server's copy has the same rows per
//! entity path as the file, the layout included.
//!
//! The `rerun` binary comes from `RCO_RERUN`, which `scripts/test` provisions
//! (`scripts/provision-rerun`). Without it the test is skipped with a message, except under CI
//! (`CI` set), where it fails.

#![cfg(feature = "record")]

mod support;

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use rco::closed_loop::{RunConfig, run};
use rco::record::RecordConfig;
use support::episodes::doc_short_with_rco;
use support::rrd::stores;

fn rerun_tool() -> Option<String> {
    if let Ok(p) = std::env::var("RCO_RERUN") {
        return Some(p);
    }
    let local = concat!(env!("CARGO_MANIFEST_DIR"), "/.cache/rerun-0.36.3/rerun");
    std::path::Path::new(local)
        .exists()
        .then(|| local.to_owned())
}

/// A free TCP port on the loopback interface.
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port")
}

/// The server, stopped with SIGINT (as Ctrl-C, so it finishes its file) when dropped.
struct Server(Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = Command::new("kill")
            .args(["-INT", &self.0.id().to_string()])
            .status();
        let started = Instant::now();
        while started.elapsed() < Duration::from_secs(10) {
            if let Ok(Some(_)) = self.0.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn an_episode_streamed_to_a_live_server_arrives_whole() {
    let Some(tool) = rerun_tool() else {
        assert!(
            std::env::var_os("CI").is_none(),
            "RCO_RERUN is not set under CI: run scripts/test"
        );
        eprintln!("skipped: no rerun tool (run scripts/provision-rerun or scripts/test)");
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let received = dir.path().join("received.rrd");
    let file = dir.path().join("file.rrd");
    let port = free_port();
    let mut child = Command::new(&tool)
        .args(["--bind", "127.0.0.1", "--port", &port.to_string(), "--save"])
        .arg(&received)
        .env("RERUN_ANALYTICS", "0")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("rerun starts");
    // Wait until it listens.
    let stderr = child.stderr.take().expect("stderr");
    let server = Server(child);
    let mut lines = BufReader::new(stderr).lines();
    let listening = lines
        .by_ref()
        .take(50)
        .map_while(Result::ok)
        .any(|l| l.contains("Listening for gRPC"));
    assert!(listening, "the rerun server did not start");
    std::thread::spawn(move || for _ in lines {});

    let config = RunConfig {
        record: RecordConfig {
            path: Some(file.clone()),
            connect: Some(format!("rerun+http://127.0.0.1:{port}/proxy")),
            flush_every_ticks: 20,
            ..Default::default()
        },
        ..doc_short_with_rco(Some(6.0))
    };
    let r = run(&config, |_, _, _| {}).expect("episode runs");
    assert!((r.game_time_s - 6.0).abs() < 0.1);
    drop(server);

    let saved = stores(&file);
    let live = stores(&received);
    assert!(
        saved
            .recording
            .get("/plots/speed_mps")
            .copied()
            .unwrap_or(0)
            >= 119,
        "{:?}",
        saved.recording
    );
    assert_eq!(live.recording, saved.recording, "the server got other rows");
    assert!(
        live.blueprint.contains_key("/viewport"),
        "{:?}",
        live.blueprint
    );
    assert_eq!(live.activations, 1);
}
