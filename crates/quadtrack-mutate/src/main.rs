//! `quadtrack-mutate DIR [options]`: runs the mutation campaign on the mutants that
//! `python -m quadtrack_codegen.mutate --out DIR` wrote (docs/VERIFICATION.md, "Mutation campaign").
//!
//! Options: `--points N` (golden/independent/equivalence points, default 300), `--verify-points N`
//! (domain points of verify's checks per mutant, default 200), `--trajectory-points N` (default 16),
//! `--seed S` (seed of both samples, default verify's), `--json FILE` (the outcomes, written
//! atomically), `--require-derivation-kills` (exit 1 if a live derivation-level mutant survives
//! FD, dual numbers and the identities), `--report ID` (print verify's whole report on mutant ID at
//! the same settings, and exit), `--require-model-kills` (exit 1 if a live model-level
//! mutant survives every specification check: none is classed as an alternative valid law, so
//! such a survivor is an unexplained gap), `--max-steps N` (verify's bound on the Dormand-Prince
//! steps of one closed-loop run, default verify's), `--timeout S` (seconds per mutant, default 60).
//!
//! Each mutant is checked by a worker process (this program with `--single ID`). A mutant whose
//! closed loop is too stiff to integrate within verify's step bound fails the closed-loop rows
//! ("integration did not finish"); the timeout is a safety net beyond that, and a mutant stopped
//! by it is counted apart ("timeout").

use quadtrack_mutate::campaign::{self, Config, Outcome, Status};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("quadtrack-mutate: {e}");
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<ExitCode, String> {
    let mut args = std::env::args().skip(1);
    let mut dir = None;
    let mut json = None;
    let mut require = false;
    let mut require_model = false;
    let mut verify = quadtrack_verify::Config {
        points: 200,
        trajectory_points: 16,
        ..Default::default()
    };
    let mut points = 300;
    let mut single = None;
    let mut report_of = None;
    let mut timeout = 60.0;
    let num = |v: Option<String>, name: &str| -> Result<u64, String> {
        v.ok_or(format!("{name} needs a value"))?
            .parse()
            .map_err(|e| format!("{name}: {e}"))
    };
    while let Some(a) = args.next() {
        match a.as_str() {
            "--points" => points = num(args.next(), "--points")? as usize,
            "--verify-points" => verify.points = num(args.next(), "--verify-points")? as usize,
            "--trajectory-points" => {
                verify.trajectory_points = num(args.next(), "--trajectory-points")? as usize
            }
            "--seed" => verify.seed = num(args.next(), "--seed")?,
            "--json" => json = Some(PathBuf::from(args.next().ok_or("--json needs a file")?)),
            "--require-derivation-kills" => require = true,
            "--require-model-kills" => require_model = true,
            "--max-steps" => verify.max_steps = num(args.next(), "--max-steps")? as usize,
            "--single" => single = Some(args.next().ok_or("--single needs a mutant id")?),
            "--report" => report_of = Some(args.next().ok_or("--report needs a mutant id")?),
            "--timeout" => timeout = num(args.next(), "--timeout")? as f64,
            "-h" | "--help" => {
                println!("usage: quadtrack-mutate DIR [--points N] [--verify-points N] [--trajectory-points N] [--seed S] [--max-steps N] [--timeout S] [--json FILE] [--require-derivation-kills] [--require-model-kills] [--report ID]");
                return Ok(ExitCode::SUCCESS);
            }
            s if s.starts_with('-') => return Err(format!("unknown option {s}")),
            s => dir = Some(PathBuf::from(s)),
        }
    }
    let dir = dir.ok_or("give the folder of quadtrack_codegen.mutate's mutants")?;
    if let Some(id) = report_of {
        // verify's whole report on one mutant (what the campaign's kill table is made of).
        let manifest = read_manifest(&dir)?;
        let m = manifest["mutants"]
            .as_array()
            .and_then(|ms| ms.iter().find(|m| m["id"].as_str() == Some(id.as_str())))
            .ok_or(format!("manifest.json: no mutant {id}"))?;
        let file = m["export"]
            .as_str()
            .ok_or(format!("{id} has no export (failed to derive)"))?;
        let text = std::fs::read_to_string(dir.join(file)).map_err(|e| format!("{file}: {e}"))?;
        let law = quadtrack_mutate::ExportLaw::from_text(&id, &text).map_err(|e| e.to_string())?;
        print!("{}", quadtrack_verify::run_with(&law, &verify));
        return Ok(ExitCode::SUCCESS);
    }
    let config = Config {
        points,
        seed: verify.seed,
        verify,
        only: single.clone(),
    };
    if single.is_some() {
        let (_, outcomes) = campaign::run(&dir, &config, |_| ())?;
        let o = outcomes.first().ok_or("no mutant of that id")?;
        println!("{}", campaign::outcome_json(o));
        return Ok(ExitCode::SUCCESS);
    }
    let start = std::time::Instant::now();
    let manifest = read_manifest(&dir)?;
    check_baseline(&dir, &config)?;
    let mut outcomes = vec![];
    for m in manifest["mutants"]
        .as_array()
        .ok_or("manifest.json: no mutants")?
    {
        let id = m["id"]
            .as_str()
            .ok_or("manifest.json: a mutant has no id")?;
        let o = worker(&dir, id, m, &config, timeout)?;
        println!("{}", campaign::line(&o));
        outcomes.push(o);
    }
    println!(
        "\nquadtrack-mutate: {} mutants of seed {} ({} campaign points, verify at {} domain + {} trajectory points, seed {}, at most {} steps per closed-loop run, {timeout} s per mutant at most), {:.1} s\n",
        outcomes.len(),
        manifest["seed"],
        config.points,
        config.verify.points,
        config.verify.trajectory_points,
        config.seed,
        config.verify.max_steps,
        start.elapsed().as_secs_f64()
    );
    print!("{}", campaign::summary(&outcomes));
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&campaign::to_json(&manifest, &config, &outcomes))
            .map_err(|e| e.to_string())?;
        let tmp = path.with_extension("json.tmp");
        std::fs::write(&tmp, text + "\n").map_err(|e| format!("{}: {e}", tmp.display()))?;
        std::fs::rename(&tmp, &path).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    let inconsistent = outcomes.iter().any(|o| o.inconsistent);
    let survivors = outcomes.iter().any(|o| {
        o.level == "derivation"
            && matches!(o.status, Status::Live { .. })
            && !o.killed_by_derivative_checks()
    });
    if inconsistent {
        eprintln!(
            "quadtrack-mutate: a mutant's step disagrees with its own single-stage functions"
        );
        return Ok(ExitCode::FAILURE);
    }
    if require && survivors {
        eprintln!("quadtrack-mutate: a live derivation-level mutant survived FD, dual numbers and the identities");
        return Ok(ExitCode::FAILURE);
    }
    let model_survivors = outcomes.iter().any(|o| {
        o.level == "model" && matches!(o.status, Status::Live { .. }) && !o.killed_by_spec()
    });
    if require_model && model_survivors {
        eprintln!("quadtrack-mutate: a live model-level mutant survived every specification check (an unexplained gap)");
        return Ok(ExitCode::FAILURE);
    }
    Ok(ExitCode::SUCCESS)
}

fn read_manifest(dir: &Path) -> Result<serde_json::Value, String> {
    let path = dir.join("manifest.json");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The unchanged law must pass every check the campaign runs (else the kills mean nothing).
fn check_baseline(dir: &Path, config: &Config) -> Result<(), String> {
    let text = std::fs::read_to_string(dir.join("original.json")).map_err(|e| e.to_string())?;
    let law = quadtrack_mutate::ExportLaw::from_text("unchanged law (original.json)", &text)
        .map_err(|e| e.to_string())?;
    let report = quadtrack_verify::run_with(&law, &config.verify);
    if report.ok() {
        Ok(())
    } else {
        Err(format!(
            "the unchanged law does not pass the campaign's checks:\n{report}"
        ))
    }
}

/// One mutant checked by a worker process, stopped after `timeout` seconds.
fn worker(
    dir: &Path,
    id: &str,
    m: &serde_json::Value,
    config: &Config,
    timeout: f64,
) -> Result<Outcome, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let mut child = Command::new(exe)
        .arg(dir)
        .args(["--single", id])
        .args(["--points", &config.points.to_string()])
        .args(["--verify-points", &config.verify.points.to_string()])
        .args([
            "--trajectory-points",
            &config.verify.trajectory_points.to_string(),
        ])
        .args(["--seed", &config.seed.to_string()])
        .args(["--max-steps", &config.verify.max_steps.to_string()])
        .stdout(Stdio::piped())
        .spawn()
        .map_err(|e| format!("worker of {id}: {e}"))?;
    let start = Instant::now();
    loop {
        if child.try_wait().map_err(|e| e.to_string())?.is_some() {
            break;
        }
        if start.elapsed().as_secs_f64() > timeout {
            child.kill().map_err(|e| e.to_string())?;
            child.wait().map_err(|e| e.to_string())?;
            let s = |k: &str| m[k].as_str().unwrap_or("?").to_owned();
            return Ok(Outcome {
                id: id.to_owned(),
                level: s("level"),
                target: s("target"),
                change: format!(
                    "instruction {} ({}): {}, {}",
                    m["instruction"],
                    s("op"),
                    s("kind"),
                    s("change")
                ),
                status: Status::TimedOut(timeout),
                inconsistent: false,
                note: String::new(),
                unfinished: None,
                seconds: timeout,
            });
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().map_err(|e| e.to_string())?;
    if !out.status.success() {
        return Err(format!("worker of {id} failed ({})", out.status));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let v: serde_json::Value =
        serde_json::from_str(text.trim()).map_err(|e| format!("worker of {id}: {e}"))?;
    campaign::outcome_from_json(&v).ok_or(format!("worker of {id}: unreadable outcome {text}"))
}
