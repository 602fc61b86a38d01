//! `quadtrack`: the command line of the quadtrack toolkit.
//!
//! * `eval`: evaluate the generated law at points given as JSON;
//! * `simulate`: run a scenario (the paper's Section 6 by default) and write CSV, summary and plots;
//! * `check-gains`: the paper's conditions (28), (6), (41) and the exact G1 condition, with margins;
//! * `sweep`: Monte Carlo over initial conditions;
//! * `tune`: gains for a vehicle with a certificate (docs/TUNING.md).

mod eval;
mod sweep;
mod tune;

use clap::{Parser, Subcommand, ValueEnum};
use quadtrack::Variant;
use quadtrack_cli::{check_gains, shipped};
use quadtrack_sim::scenario::{ControlMode, IntegratorConfig};
use quadtrack_sim::{ReferenceTrajectory, Scenario};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "quadtrack",
    version,
    about = "Generated, verified quadrotor tracking control (K. D. Do's law)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum ControlArg {
    /// The law at every integrator stage (the paper's continuous-time setting).
    Continuous,
    /// The law sampled every --control-period and held (what a flight computer does).
    Zoh,
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
enum IntegratorArg {
    /// Fixed-step RK4 (step --dt).
    Rk4,
    /// Dormand-Prince 5(4) with error control (--rtol, --atol).
    Adaptive,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate the generated law at points given as JSON (see the README for the schema).
    Eval {
        /// Input JSON file.
        #[arg(long)]
        input: PathBuf,
        /// Output JSON file (written atomically); standard output when absent.
        #[arg(long)]
        output: Option<PathBuf>,
        /// Which alpha_omega' the moment uses.
        #[arg(long, default_value = "exact", value_parser = parse_variant)]
        variant: Variant,
    },
    /// Simulate a scenario; writes DIR/trajectory.csv, DIR/summary.json and Figures 1 and 2 (PNG, SVG).
    Simulate {
        /// A shipped scenario by name (`paper`, Section 6; `drag`, `realism`, ...: the files of
        /// scenarios/, built in) or a scenario TOML file (schema: docs/SCENARIOS.md).
        #[arg(long, default_value = "paper")]
        scenario: String,
        /// Output folder (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Override the scenario's variant.
        #[arg(long, value_parser = parse_variant)]
        variant: Option<Variant>,
        /// Override the control mode.
        #[arg(long, value_enum)]
        control: Option<ControlArg>,
        /// Hold period in `zoh` (s; default 1e-3).
        #[arg(long)]
        control_period: Option<f64>,
        /// Override the integrator.
        #[arg(long, value_enum)]
        integrator: Option<IntegratorArg>,
        /// RK4 step (s; default 1e-3).
        #[arg(long)]
        dt: Option<f64>,
        /// Relative tolerance of the adaptive integrator.
        #[arg(long)]
        rtol: Option<f64>,
        /// Absolute tolerance of the adaptive integrator.
        #[arg(long)]
        atol: Option<f64>,
        /// Simulated time (s).
        #[arg(long)]
        duration: Option<f64>,
    },
    /// Verify the generated law: finite differences, autodiff through the generated primal functions,
    /// closed-loop identities; prints a table, exit status 1 when a check fails.
    Verify {
        /// Which generated variant to check (`paper` fails (64), as ERRATA 6 says).
        #[arg(long, default_value = "exact", value_parser = parse_variant)]
        variant: Variant,
        /// Seeded points of the valid domain.
        #[arg(long, default_value_t = 1000)]
        points: usize,
        /// Seed of the domain sample.
        #[arg(long, default_value_t = 20261213)]
        seed: u64,
        /// Also print why each tolerance is what it is.
        #[arg(long)]
        explain: bool,
    },
    /// Monte Carlo over initial conditions (ranges in docs/VERIFICATION.md) until each run converges
    /// or hits the cap; writes DIR/summary.json, runs.json, histogram.{png,svg}, failures/*.toml.
    Sweep {
        /// Number of runs (of the whole, unsharded sweep).
        #[arg(long, default_value_t = 1000)]
        runs: u64,
        /// Seed: run k draws from (seed, k) alone.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Run only the k with k % K == I (0 <= I < K), written `I/K`.
        #[arg(long, value_parser = parse_shard)]
        shard: Option<(u64, u64)>,
        /// Simulated-time cap per run (s).
        #[arg(long, default_value_t = 1500.0)]
        cap: f64,
        /// A shipped scenario by name (built in) or a scenario TOML file: gains, reference, realism.
        #[arg(long, default_value = "paper")]
        scenario: String,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// Merge the runs.json of sweep shards into one sweep (identical to the unsharded one).
    SweepMerge {
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Shard folders (each holding a runs.json).
        #[arg(required = true)]
        shards: Vec<PathBuf>,
    },
    /// Gains for a vehicle (the scenario's [vehicle], reference, [realism] f_max and motor lag),
    /// with a certificate: writes DIR/certificate.json, gains.toml, scenario.toml, sweep/
    /// (method: docs/TUNING.md).
    Tune {
        /// A shipped scenario by name or a scenario TOML file (needs [realism] f_max).
        #[arg(long)]
        scenario: String,
        /// Runs of the certificate sweep (seed + 1).
        #[arg(long, default_value_t = 200)]
        runs: u64,
        /// Runs of each candidate's selection sweep (seed).
        #[arg(long, default_value_t = 48)]
        candidate_runs: u64,
        /// Candidates swept (those with the shortest local time constants).
        #[arg(long, default_value_t = 8)]
        candidates: usize,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Simulated-time cap per run (s).
        #[arg(long, default_value_t = 600.0)]
        cap: f64,
        /// Largest admissible p99 over the runs of the fraction of time saturated.
        #[arg(long, default_value_t = 0.05)]
        max_saturated: f64,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// Evaluate the paper's conditions on gains and reference, each with its margin.
    CheckGains {
        /// A shipped scenario by name (built in) or a scenario TOML file.
        #[arg(long, default_value = "paper")]
        scenario: String,
    },
}

fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let (i, k) = s.split_once('/').ok_or("shard must be I/K, e.g. 0/4")?;
    let (i, k): (u64, u64) = (
        i.parse().map_err(|_| "shard I must be an integer")?,
        k.parse().map_err(|_| "shard K must be an integer")?,
    );
    if k == 0 || i >= k {
        return Err(format!("shard {i}/{k}: need 0 <= I < K"));
    }
    Ok((i, k))
}

fn parse_variant(s: &str) -> Result<Variant, String> {
    s.parse().map_err(|e: &str| e.to_string())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let res = match cli.command {
        Command::Eval {
            input,
            output,
            variant,
        } => run_eval(&input, output.as_deref(), variant),
        Command::Simulate {
            scenario,
            out,
            variant,
            control,
            control_period,
            integrator,
            dt,
            rtol,
            atol,
            duration,
        } => {
            let ov = Overrides {
                variant,
                control,
                control_period,
                integrator,
                dt,
                rtol,
                atol,
                duration,
            };
            run_simulate(&scenario, &out, &ov)
        }
        Command::CheckGains { scenario } => run_check_gains(&scenario),
        Command::Verify {
            variant,
            points,
            seed,
            explain,
        } => {
            let report = quadtrack_verify::run(&quadtrack_verify::Config {
                variant,
                points,
                seed,
                ..quadtrack_verify::Config::default()
            });
            print!("{report}");
            if explain {
                println!("\n{}", quadtrack_verify::tolerance_reasoning());
            }
            Ok(report.ok())
        }
        Command::Sweep {
            runs,
            seed,
            shard,
            cap,
            scenario,
            out,
        } => run_sweep(runs, seed, shard.unwrap_or((0, 1)), cap, &scenario, &out),
        Command::SweepMerge { out, shards } => run_sweep_merge(&out, &shards),
        Command::Tune {
            scenario,
            runs,
            candidate_runs,
            candidates,
            seed,
            cap,
            max_saturated,
            out,
        } => run_tune(&tune::TuneArgs {
            scenario: &scenario,
            runs,
            candidate_runs,
            candidates,
            seed,
            cap,
            max_saturated,
            out: &out,
        }),
    };
    match res {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(msg) => {
            eprintln!("quadtrack: error: {msg}");
            ExitCode::FAILURE
        }
    }
}

fn run_eval(input: &Path, output: Option<&Path>, variant: Variant) -> Result<bool, String> {
    let text = std::fs::read_to_string(input).map_err(|e| format!("{}: {e}", input.display()))?;
    let out = eval::eval_str(&text, variant).map_err(|e| format!("{}: {e}", input.display()))?;
    match output {
        Some(p) => {
            quadtrack_sim::output::write_atomic(p, out.as_bytes()).map_err(|e| e.to_string())?
        }
        None => {
            use std::io::Write;
            std::io::stdout()
                .write_all(out.as_bytes())
                .map_err(|e| format!("stdout: {e}"))?
        }
    }
    Ok(true)
}

fn scenario_text(name: &str) -> Result<String, String> {
    shipped::text(name).map(|(t, _)| t)
}

fn run_sweep(
    runs: u64,
    seed: u64,
    shard: (u64, u64),
    cap: f64,
    name: &str,
    out: &Path,
) -> Result<bool, String> {
    if !(cap.is_finite() && cap > 0.0) {
        return Err(format!("--cap must be > 0, got {cap}"));
    }
    let sc = load_scenario(name)?;
    sweep::check_base(&sc)?;
    let text = scenario_text(name)?;
    let started = std::time::Instant::now();
    let res = sweep::run_sweep(&sc, name, runs, seed, shard, cap);
    let report = sweep::write(out, &res, &text)?;
    print!("{report}");
    println!(
        "  {} runs in {:.1} s wall; wrote {}/summary.json",
        res.records.len(),
        started.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(res.records.iter().all(|r| r.converged))
}

fn run_sweep_merge(out: &Path, shards: &[PathBuf]) -> Result<bool, String> {
    let mut parts = Vec::new();
    for d in shards {
        let p = d.join("runs.json");
        let t = std::fs::read_to_string(&p).map_err(|e| format!("{}: {e}", p.display()))?;
        parts.push(
            serde_json::from_str::<sweep::SweepRuns>(&t)
                .map_err(|e| format!("{}: {e}", p.display()))?,
        );
    }
    let all = sweep::merge(parts)?;
    let text = scenario_text(&all.scenario)?;
    print!("{}", sweep::write(out, &all, &text)?);
    Ok(all.records.iter().all(|r| r.converged))
}

fn load_scenario(name: &str) -> Result<Scenario, String> {
    shipped::load(name)
}

struct Overrides {
    variant: Option<Variant>,
    control: Option<ControlArg>,
    control_period: Option<f64>,
    integrator: Option<IntegratorArg>,
    dt: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
    duration: Option<f64>,
}

fn positive(name: &str, v: Option<f64>) -> Result<Option<f64>, String> {
    match v {
        Some(x) if !(x.is_finite() && x > 0.0) => {
            Err(format!("--{name} must be a finite number > 0, got {x}"))
        }
        other => Ok(other),
    }
}

fn apply(sc: &mut Scenario, ov: &Overrides) -> Result<(), String> {
    let sim = &mut sc.simulation;
    if let Some(v) = ov.variant {
        sim.variant = v;
    }
    if let Some(d) = positive("duration", ov.duration)? {
        sim.duration = d;
    }
    let period = positive("control-period", ov.control_period)?;
    match (ov.control, period) {
        (Some(ControlArg::Continuous), Some(_)) => {
            return Err("--control-period needs --control zoh".into())
        }
        (Some(ControlArg::Continuous), None) => sim.control = ControlMode::Continuous,
        (Some(ControlArg::Zoh), p) => {
            sim.control = ControlMode::Zoh {
                period: p.unwrap_or(1e-3),
            }
        }
        (None, Some(p)) => match sim.control {
            ControlMode::Zoh { .. } => sim.control = ControlMode::Zoh { period: p },
            ControlMode::Continuous => return Err("--control-period needs --control zoh".into()),
        },
        (None, None) => {}
    }
    let (dt, rtol, atol) = (
        positive("dt", ov.dt)?,
        positive("rtol", ov.rtol)?,
        positive("atol", ov.atol)?,
    );
    let kind = ov.integrator.unwrap_or(match sim.integrator {
        IntegratorConfig::Rk4 { .. } => IntegratorArg::Rk4,
        IntegratorConfig::Adaptive { .. } => IntegratorArg::Adaptive,
    });
    sim.integrator = match (kind, sim.integrator) {
        (IntegratorArg::Rk4, IntegratorConfig::Rk4 { dt: old }) => IntegratorConfig::Rk4 {
            dt: dt.unwrap_or(old),
        },
        (IntegratorArg::Rk4, _) => IntegratorConfig::Rk4 {
            dt: dt.unwrap_or(1e-3),
        },
        (
            IntegratorArg::Adaptive,
            IntegratorConfig::Adaptive {
                rtol: r,
                atol: a,
                h0,
                h_max,
            },
        ) => IntegratorConfig::Adaptive {
            rtol: rtol.unwrap_or(r),
            atol: atol.unwrap_or(a),
            h0: dt.unwrap_or(h0),
            h_max,
        },
        (IntegratorArg::Adaptive, _) => IntegratorConfig::Adaptive {
            rtol: rtol.unwrap_or(1e-8),
            atol: atol.unwrap_or(1e-10),
            h0: dt.unwrap_or(1e-3),
            h_max: f64::INFINITY,
        },
    };
    if kind == IntegratorArg::Rk4 && (rtol.is_some() || atol.is_some()) {
        return Err(
            "--rtol/--atol drive the adaptive integrator: add --integrator adaptive".into(),
        );
    }
    Ok(())
}

fn run_simulate(name: &str, out: &Path, ov: &Overrides) -> Result<bool, String> {
    let mut sc = load_scenario(name)?;
    apply(&mut sc, ov)?;
    let tty = std::io::stderr().is_terminal();
    let mut last = -1i64;
    let mut bar = |p: quadtrack_sim::Progress| {
        let pct = (p.fraction() * 100.0).floor() as i64;
        if pct != last {
            last = pct;
            let n = (pct / 4) as usize;
            eprint!(
                "\r[{:<25}] {pct:3}%  t = {:.1} / {:.1} s",
                "#".repeat(n),
                p.t,
                p.duration
            );
        }
    };
    let started = std::time::Instant::now();
    let progress: Option<&mut dyn FnMut(quadtrack_sim::Progress)> =
        if tty { Some(&mut bar) } else { None };
    let run = quadtrack_sim::run_partial(
        &sc,
        &sc.reference,
        &quadtrack_sim::generated::factory,
        progress,
    )
    .map_err(|e| e.to_string())?;
    if tty {
        eprintln!();
    }
    let result = run.result;
    let files = quadtrack_sim::output::write_outputs(out, &result).map_err(|e| e.to_string())?;
    let figs = quadtrack_sim::plot::write_figures(out, &result).map_err(|e| e.to_string())?;
    let s = &result.summary;
    println!(
        "scenario {} ({}): variant {}, control {}, integrator {}",
        s.scenario, s.file, s.variant, s.control, s.integrator
    );
    for n in &s.notes {
        println!("  note: {n}");
    }
    println!(
        "  simulated {:.3} s in {:.2} s wall, {} law evaluations",
        s.t_final,
        started.elapsed().as_secs_f64(),
        s.law_evaluations
    );
    println!(
        "  final |eta1 - eta1d| = {:.3e} m, final |psi - psid| = {:.3e} rad, max |eta1e| = {:.3} m",
        s.final_position_error, s.final_yaw_error, s.max_position_error
    );
    println!(
        "  min Omega_3 = {:.4} N, min det G1 = {:.4}",
        s.min_omega3, s.min_det_g1
    );
    println!(
        "  rotor forces in [{:.4}, {:.4}] N{}",
        s.min_rotor_force,
        s.max_rotor_force,
        if s.negative_rotor_rows > 0 {
            format!(
                ", NEGATIVE in {} rows ({:.2} s)",
                s.negative_rotor_rows, s.negative_rotor_time
            )
        } else {
            String::new()
        }
    );
    match s.omega_e_identity_error_rel {
        Some(r) => println!("  (64) omega_e(t) = expm(-K4 t) omega_e(0): max error {:.3e} rad/s ({:.3e} of |omega_e(0)|)", s.omega_e_identity_error, r),
        None => println!("  (64) omega_e(t) = expm(-K4 t) omega_e(0): max error {:.3e} rad/s", s.omega_e_identity_error),
    }
    println!(
        "  wrote {}, {}, {}, {}",
        files.trajectory.display(),
        files.summary.display(),
        figs.figure1[0].display(),
        figs.figure2[0].display()
    );
    match run.error {
        Some(e) => Err(format!(
            "the simulation stopped early: {e} (the files hold the run up to that time)"
        )),
        None => Ok(true),
    }
}

fn run_check_gains(name: &str) -> Result<bool, String> {
    let sc = load_scenario(name)?;
    let ctrl = sc.controller().map_err(|e| e.to_string())?;
    let rf = |t: f64| sc.reference.sample(t).to_array();
    let horizon = sc.simulation.duration.max(1.0);
    let (text, ok) =
        check_gains::report(&ctrl, &rf, horizon, &format!("{} ({})", sc.name, sc.file));
    print!("{text}");
    Ok(ok)
}

fn run_tune(a: &tune::TuneArgs) -> Result<bool, String> {
    if !(a.cap.is_finite() && a.cap > 0.0) {
        return Err(format!("--cap must be > 0, got {}", a.cap));
    }
    if a.runs == 0 || a.candidate_runs == 0 || a.candidates == 0 {
        return Err("--runs, --candidate-runs and --candidates must be >= 1".into());
    }
    if !(0.0..=1.0).contains(&a.max_saturated) {
        return Err(format!(
            "--max-saturated must be in [0, 1], got {}",
            a.max_saturated
        ));
    }
    let command = format!(
        "quadtrack tune --scenario {} --runs {} --candidate-runs {} --candidates {} --seed {} --cap {} --max-saturated {}",
        a.scenario, a.runs, a.candidate_runs, a.candidates, a.seed, a.cap, a.max_saturated
    );
    let started = std::time::Instant::now();
    let (report, ok) = tune::run(a, command)?;
    print!("{report}");
    println!(
        "  tuned in {:.1} s wall; wrote {}/certificate.json, gains.toml, scenario.toml, sweep/",
        started.elapsed().as_secs_f64(),
        a.out.display()
    );
    Ok(ok)
}
