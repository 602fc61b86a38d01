//! A small seeded `quadtrack tune`: the certificate's figures are those of its own parts (the
//! gains' time constants, the caps' equations, the sweep's runs), the files are complete, and the
//! tuned scenario loads.

use quadtrack_cli::tuning;
use std::path::PathBuf;
use std::process::Command;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("quadtrack-tune-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn a_small_tune_writes_a_consistent_certificate() {
    let out = dir("paper-tuned");
    // paper-tuned with a 10 s flight: the certificate's search horizon must still cover every
    // certificate run, which fly longer (they stop at convergence or the cap, not at 10 s).
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper-tuned.toml"
    ))
    .unwrap();
    assert!(text.contains("duration = 60.0"));
    std::fs::create_dir_all(&out).unwrap();
    let scenario = out.join("short.toml");
    std::fs::write(
        &scenario,
        text.replace("duration = 60.0", "duration = 10.0"),
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_quadtrack"))
        .args([
            "tune",
            "--scenario",
            scenario.to_str().unwrap(),
            "--runs",
            "6",
            "--candidate-runs",
            "3",
            "--candidates",
            "2",
            "--seed",
            "4",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{text}");
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("certificate.json")).unwrap())
            .unwrap();
    let g = &c["gains"];
    let (k1, k2, k3, k4, gamma) = (
        g["k1"].as_f64().unwrap(),
        g["k2"].as_f64().unwrap(),
        g["k3"].as_f64().unwrap(),
        g["k4"].as_f64().unwrap(),
        g["gamma"].as_f64().unwrap(),
    );
    // Inside the exact G1 limit k1 < 16 / (9 sqrt 2) = 1.257 with the tune's 0.05 margin:
    // 1 - sqrt3 k1 3 sqrt6 / 16 >= 0.05.
    let g1 = c["domain"]["det_g1_infimum"].as_f64().unwrap();
    assert!((g1 - (1.0 - 3f64.sqrt() * k1 * 3.0 * 6f64.sqrt() / 16.0)).abs() < 1e-12);
    assert!(g1 >= 0.05 && c["domain"]["holds"] == true);
    assert!(c["domain"]["min_omega3"].as_f64().unwrap() >= 0.1 * 0.5 * 9.81);
    // Motor lag 20 ms: k4 T_m <= 2.
    assert!(k4 * 0.02 <= 2.0);
    // The time constants are the formulas' (helix speed sqrt(0.1^2 + 0.1^2) m/s, constant, so the
    // sampled sup is it to rounding; JSON round-trips f64).
    let tc = tuning::time_constants([k1; 3], [k2; 3], k3, [k4; 3], gamma, 0.02f64.sqrt());
    let slowest = c["time_constants"]["slowest"].as_f64().unwrap();
    assert!(
        (slowest - tc.slowest).abs() < 1e-12 * tc.slowest,
        "{slowest} vs {}",
        tc.slowest
    );
    assert!((c["time_constants"]["attitude"].as_f64().unwrap() - 2.0 / k3).abs() < 1e-15);
    // The caps solve their equations.
    let s1 = c["caps"]["closing_speed_one_axis"].as_f64().unwrap();
    assert!((s1 - k1 / (1.0 + 0.5 * s1 * s1) - (gamma / k2).atanh()).abs() < 1e-12);
    let tf = c["caps"]["flip_time_175_roll"].as_f64().unwrap();
    let y0 = (87.5f64.to_radians().cos()).powi(2);
    assert!((tf - ((1.0 - y0) / y0).ln() / k3).abs() < 1e-12);
    // The certificate sweep is the runs of sweep/runs.json (seed 4 + 1), all converged.
    let runs: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep/runs.json")).unwrap())
            .unwrap();
    assert_eq!(runs["seed"], 5);
    let recs = runs["records"].as_array().unwrap();
    assert_eq!(recs.len(), 6);
    let fig = &c["sweep"]["figures"];
    assert_eq!(fig["converged_fraction"], 1.0);
    let max_t = recs
        .iter()
        .map(|r| r["t_converge"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert_eq!(fig["time_to_converge"]["max"].as_f64().unwrap(), max_t);
    // paper-tuned has [rejoin]: the law alone is swept too, and is slower at its slowest.
    let alone = c["sweep_without_rejoin"]["time_to_converge"]["max"]
        .as_f64()
        .unwrap();
    assert!(alone > max_t, "{alone} vs {max_t}");
    // The search horizon is the last row any certificate run flies (with and without rejoin),
    // rounded up, and no shorter than the scenario's 10 s.
    let last_row = |path: &str| -> f64 {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join(path)).unwrap()).unwrap();
        v["records"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["t_end"].as_f64().unwrap())
            .fold(0.0, f64::max)
    };
    let flown = last_row("sweep/runs.json").max(last_row("sweep-without-rejoin/runs.json"));
    assert!(flown > 10.0, "{flown}");
    assert_eq!(
        c["domain"]["horizon"].as_f64().unwrap(),
        flown.ceil().max(10.0)
    );
    assert!(c["evidence"]
        .as_str()
        .unwrap()
        .contains("empirical evidence, not a proof"));
    // The tuned scenario loads with these gains; no temporary file is left.
    let sc = quadtrack_sim::Scenario::load(out.join("scenario.toml")).unwrap();
    assert_eq!(sc.params.k3(), k3);
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.starts_with('.'), "left over: {name}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_vehicle_without_a_rotor_limit_is_refused() {
    let out = dir("nolimit");
    let o = Command::new(env!("CARGO_BIN_EXE_quadtrack"))
        .args([
            "tune",
            "--scenario",
            "paper",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        !o.status.success()
            && err.contains("tune needs the vehicle's rotor limit, [realism] f_max"),
        "{err}"
    );
}
