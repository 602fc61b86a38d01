//! A small sweep inside `cargo test`: every run converges, and shards merge to exactly the
//! unsharded result (run k draws from (seed, k) alone).

use std::path::{Path, PathBuf};
use std::process::Command;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "quadtrack-sweep-test-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn quadtrack(args: &[&str]) -> (bool, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_quadtrack"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr),
    )
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn small_sweep_converges_and_shards_merge_exactly() {
    let (all, a, b, m) = (dir("all"), dir("a"), dir("b"), dir("merged"));
    let common = ["sweep", "--runs", "6", "--seed", "7", "--cap", "600"];
    let (ok, out) = quadtrack(&[&common[..], &["--out", s(&all)]].concat());
    assert!(ok, "{out}");
    assert!(out.contains("6 of 6 runs converged"), "{out}");
    assert!(quadtrack(&[&common[..], &["--shard", "0/2", "--out", s(&a)]].concat()).0);
    assert!(quadtrack(&[&common[..], &["--shard", "1/2", "--out", s(&b)]].concat()).0);
    let (ok, out) = quadtrack(&["sweep-merge", "--out", s(&m), s(&a), s(&b)]);
    assert!(ok, "{out}");
    let read = |d: &Path, f: &str| std::fs::read_to_string(d.join(f)).unwrap();
    assert_eq!(read(&all, "runs.json"), read(&m, "runs.json"));
    assert_eq!(read(&all, "summary.json"), read(&m, "summary.json"));
    let summary: serde_json::Value = serde_json::from_str(&read(&all, "summary.json")).unwrap();
    assert_eq!(summary["runs"], 6);
    assert_eq!(summary["converged"], 6);
    assert_eq!(summary["failures"].as_array().unwrap().len(), 0);
    assert!(all.join("histogram.png").exists() && all.join("histogram.svg").exists());
}

#[test]
fn a_run_that_hits_the_cap_is_a_failure_with_a_replayable_scenario() {
    let d = dir("cap");
    // 5 s is far too short for 20 m starts: every run fails, and each failure is written as a scenario.
    let (ok, out) = quadtrack(&[
        "sweep",
        "--runs",
        "2",
        "--seed",
        "3",
        "--cap",
        "5",
        "--out",
        s(&d),
    ]);
    assert!(!ok, "a sweep with failures exits non-zero: {out}");
    let replay = d.join("failures/run-0.toml");
    assert!(replay.exists(), "{out}");
    assert!(d.join("failures/run-1.toml").exists(), "{out}");
    let r = dir("replay");
    let (ok, out) = quadtrack(&["simulate", "--scenario", s(&replay), "--out", s(&r)]);
    assert!(ok, "{out}");
    // The replay is the same run: same integrator settings, so the same final error (up to
    // the last digits JSON keeps).
    let json = |p: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let swept = json(&d.join("runs.json"))["records"][0]["final_position_error"]
        .as_f64()
        .unwrap();
    let replayed = json(&r.join("summary.json"))["final_position_error"]
        .as_f64()
        .unwrap();
    assert!(
        (swept - replayed).abs() <= 1e-12 * swept.abs(),
        "sweep {swept} vs replay {replayed}"
    );
}

#[test]
fn bad_shard_is_rejected() {
    let out_dir = dir("bad-shard");
    let (ok, out) = quadtrack(&[
        "sweep",
        "--runs",
        "2",
        "--shard",
        "2/2",
        "--out",
        s(&out_dir),
    ]);
    assert!(!ok && out.contains("0 <= I < K"), "{out}");
}
