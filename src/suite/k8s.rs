//! The Kubernetes manifest of `rco suite k8s`: an Indexed Job (`completionMode: Indexed`) of
//! N completions, pod i running `rco suite run SUITE --out DIR --shard-count N`, which takes
//! its shard from the `JOB_COMPLETION_INDEX` Kubernetes sets; the results folder is a volume
//! every pod mounts (a persistent volume claim). JSON, which `kubectl apply -f` takes as it
//! takes YAML.

use serde_json::{Value, json};

/// What the manifest needs.
#[derive(Debug, Clone, PartialEq)]
pub struct K8sOptions {
    /// The job's name (a DNS label).
    pub name: String,
    /// The suite as `rco suite run` takes it inside the image (a built-in name or a path).
    pub suite: String,
    /// The results folder inside the pods (the claim is mounted there).
    pub out: String,
    /// Completions (shards).
    pub shards: u32,
    /// Pods at once.
    pub parallelism: u32,
    /// The container image with `rco` on its PATH.
    pub image: String,
    /// The persistent volume claim holding the results folder.
    pub claim: String,
    /// Episode workers per pod.
    pub jobs: usize,
    /// CPUs asked per pod.
    pub cpus: u32,
}

/// A DNS-1123 label from `text`: lower-case letters, digits and `-`, at most 63 characters.
pub fn dns_label(text: &str) -> String {
    let mut s: String = text
        .to_ascii_lowercase()
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .collect();
    s.truncate(63);
    let s = s.trim_matches('-').to_owned();
    if s.is_empty() { "rco-suite".into() } else { s }
}

/// The Indexed Job.
pub fn k8s_job(o: &K8sOptions) -> Value {
    let n = o.shards.max(1);
    json!({
        "apiVersion": "batch/v1",
        "kind": "Job",
        "metadata": {
            "name": dns_label(&o.name),
            "labels": { "app.kubernetes.io/name": "rco-suite" },
        },
        "spec": {
            "completionMode": "Indexed",
            "completions": n,
            "parallelism": o.parallelism.clamp(1, n),
            "backoffLimitPerIndex": 2,
            "template": {
                "spec": {
                    "restartPolicy": "Never",
                    "containers": [{
                        "name": "rco",
                        "image": o.image,
                        "command": [
                            "rco", "suite", "run", o.suite, "--out", o.out,
                            "--shard-count", n.to_string(), "--jobs", o.jobs.max(1).to_string(),
                        ],
                        "resources": {
                            "requests": { "cpu": o.cpus.max(1).to_string() },
                        },
                        "volumeMounts": [{ "name": "results", "mountPath": o.out }],
                    }],
                    "volumes": [{
                        "name": "results",
                        "persistentVolumeClaim": { "claimName": o.claim },
                    }],
                },
            },
        },
    })
}
