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

/// The paper's scenario with a rotor limit and motor lag (`[realism]`), written next to the runs.
fn limited_scenario(d: &Path, f_max: f64) -> PathBuf {
    let paper = include_str!("../../../scenarios/paper.toml");
    let text = format!("{paper}\n[realism]\nf_max = {f_max}\nmotor_time_constant = 0.02\n");
    std::fs::create_dir_all(d).unwrap();
    let p = d.join("limited.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Columns of a trajectory.csv by header name.
fn csv_columns(p: &Path, names: &[&str]) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let idx: Vec<usize> = names
        .iter()
        .map(|n| header.iter().position(|h| h == n).unwrap())
        .collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    idx.iter()
        .map(|&i| rows.iter().map(|r| r[i]).collect())
        .collect()
}

#[test]
fn sweep_reports_excursion_saturation_and_peak_force_as_the_replayed_trajectory_shows() {
    let d = dir("limits");
    let f_max = 1.6;
    let sc = limited_scenario(&d, f_max);
    // 8 s: too short to converge, so every run is written as a replay, whose trajectory.csv has
    // the same output rows (every 0.1 s, same integrator): the sweep's per-run figures are
    // recomputed from that file's columns, independently of the sweep's code.
    let out = d.join("sweep");
    let (ok, text) = quadtrack(&[
        "sweep",
        "--runs",
        "2",
        "--seed",
        "3",
        "--cap",
        "8",
        "--scenario",
        s(&sc),
        "--out",
        s(&out),
    ]);
    assert!(!ok, "{text}");
    assert!(
        text.contains("rotor forces clamped to [0, 1.6] N, motor lag T_m = 0.02 s"),
        "{text}"
    );
    let runs: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("runs.json")).unwrap()).unwrap();
    assert_eq!(runs["rotor_limit"], 1.6);
    assert_eq!(runs["motor_time_constant"], 0.02);
    for k in 0..2 {
        let rec = &runs["records"][k];
        let r = d.join(format!("replay-{k}"));
        let replay = out.join(format!("failures/run-{k}.toml"));
        let (ok, text) = quadtrack(&["simulate", "--scenario", s(&replay), "--out", s(&r)]);
        assert!(ok, "{text}");
        let c = csv_columns(
            &r.join("trajectory.csv"),
            &[
                "ex", "ey", "ez", "f1", "f2", "f3", "f4", "f1_cmd", "f2_cmd", "f3_cmd", "f4_cmd",
            ],
        );
        let n = c[0].len();
        let exc = (0..n)
            .map(|i| (c[0][i].powi(2) + c[1][i].powi(2) + c[2][i].powi(2)).sqrt())
            .fold(0.0, f64::max);
        let cmd = |i: usize| [c[7][i], c[8][i], c[9][i], c[10][i]];
        let sat = (0..n)
            .filter(|&i| cmd(i).iter().any(|&f| !(0.0..=f_max).contains(&f)))
            .count() as f64
            / n as f64;
        let peak = (0..n).flat_map(cmd).fold(f64::NEG_INFINITY, f64::max);
        // The same rows from the same run: equal to the rounding of the norm (a few ulp).
        let near = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
        assert!(
            near(rec["max_position_error"].as_f64().unwrap(), exc),
            "{rec} vs {exc}"
        );
        assert_eq!(rec["saturated_fraction"].as_f64().unwrap(), sat, "{rec}");
        assert!(
            near(rec["peak_rotor_force"].as_f64().unwrap(), peak),
            "{rec} vs {peak}"
        );
        // Random starts (upside down, 3 rad/s) drive the commands past the 1.6 N limit, and the
        // applied forces stay inside it (motor lag from a clamped target).
        assert!(sat > 0.0 && peak > f_max, "{rec}");
        let applied_max = (0..n)
            .flat_map(|i| [c[3][i], c[4][i], c[5][i], c[6][i]])
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(applied_max <= f_max * (1.0 + 1e-9), "{applied_max}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let recs = runs["records"].as_array().unwrap();
    let max_exc = recs
        .iter()
        .map(|r| r["max_position_error"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert_eq!(
        summary["max_position_error"]["max"].as_f64().unwrap(),
        max_exc
    );
}

#[test]
fn a_scenario_with_noise_is_refused_by_the_sweep() {
    let d = dir("noise");
    let (ok, out) = quadtrack(&[
        "sweep",
        "--runs",
        "1",
        "--scenario",
        "realism",
        "--out",
        s(&d),
    ]);
    assert!(
        !ok && out.contains("realism.noise is drawn at zoh samples"),
        "{out}"
    );
}
