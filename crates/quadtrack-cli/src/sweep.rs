//! `quadtrack sweep`: Monte Carlo over initial conditions, to show the "global" (almost global,
//! ERRATA 14) convergence of the law; `quadtrack sweep-merge` combines shards.
//!
//! Run k draws its initial condition from (seed, k) alone, so shards merge to exactly the unsharded
//! result. Ranges (documented in docs/VERIFICATION.md): position error uniform in [-20, 20] m per
//! axis around eta1d(0); velocity of uniform direction and magnitude uniform in [0, 5] m/s; attitude
//! uniform on the unit sphere S^3 (upside down included); body rates uniform in [-3, 3] rad/s per
//! axis. Each run is simulated in continuous control with the adaptive integrator (rtol 1e-8,
//! atol 1e-10) until the convergence test holds at an output row (every 0.1 s):
//! |eta1 - eta1d| < 1e-3 m, |psi - psid| < 1e-3 rad and |omega_e| < 1e-3 rad/s, or the cap is hit.
//!
//! The base scenario's `[realism]` rotor limit `f_max` (commands clamped to `[0, f_max]`) and motor
//! time constant are kept in every run (they act in continuous control as well); measurement noise,
//! drawn at zoh samples only, is refused. Per run, over the output rows: the largest excursion
//! max |eta1 - eta1d|, the fraction of rows with a commanded rotor force outside the rotor limits
//! `[0, f_max]` (`[0, inf)` without a limit: a negative command counts), and the peak commanded
//! rotor force.

use quadtrack::layout::x as lx;
use quadtrack::{State, Vector3, Vector4};
use quadtrack_sim::math::{norm, quat_norm, sub, wrap_angle};
use quadtrack_sim::rng::{splitmix, Rng};
use quadtrack_sim::scenario::{ControlMode, IntegratorConfig};
use quadtrack_sim::{generated, ReferenceTrajectory, Scenario};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The integrator of every sweep run (the adaptive Dormand-Prince of `quadtrack-sim`); the
/// replay files of failed runs carry the same settings, so that they rerun the run exactly.
const RTOL: f64 = 1e-8;
const ATOL: f64 = 1e-10;
const H0: f64 = 1e-3;
const H_MAX: f64 = 0.1;
/// Output rows (where the convergence test is applied), s.
const OUTPUT_INTERVAL: f64 = 0.1;

/// The convergence test's thresholds.
pub const TOL_POSITION: f64 = 1e-3;
/// |psi - psid| threshold (rad).
pub const TOL_YAW: f64 = 1e-3;
/// |omega_e| threshold (rad/s).
pub const TOL_OMEGA_E: f64 = 1e-3;

/// One run of the sweep.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RunRecord {
    /// Run index k.
    pub k: u64,
    /// Initial state [eta1, v1, q, omega] (slots of `layout::x`).
    pub x0: [f64; lx::SIZE],
    /// z0 at t = 0 (52): starts near z0 = 0 are the slow ones (ERRATA 14).
    pub z0_initial: f64,
    /// |eta1(0) - eta1d(0)| (m).
    pub initial_position_error: f64,
    /// Whether the convergence test held before the cap.
    pub converged: bool,
    /// Time at which it first held (s).
    pub t_converge: Option<f64>,
    /// |eta1 - eta1d| at the end of the run (m).
    pub final_position_error: f64,
    /// Simulated time (s).
    pub t_end: f64,
    /// The law's error, if the run stopped on one.
    pub error: Option<String>,
    /// Largest excursion max |eta1 - eta1d| over the output rows (m), against the user's reference.
    pub max_position_error: f64,
    /// Fraction of the output rows with a commanded rotor force outside `[0, f_max]`.
    pub saturated_fraction: f64,
    /// Peak commanded rotor force over the output rows (N).
    pub peak_rotor_force: f64,
    /// Largest speed |v1| over the output rows (m/s).
    #[serde(default)]
    pub max_speed: f64,
    /// With `[rejoin]`: the plans made (replans included).
    #[serde(default)]
    pub rejoin_plans: Option<u32>,
}

/// Everything a sweep (or a merge of shards) knows.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SweepRuns {
    /// Seed.
    pub seed: u64,
    /// Total runs of the unsharded sweep.
    pub runs_total: u64,
    /// Cap (s).
    pub cap: f64,
    /// Scenario the gains and reference come from.
    pub scenario: String,
    /// The scenario's rotor limit `f_max` (N), if on.
    #[serde(default)]
    pub rotor_limit: Option<f64>,
    /// The scenario's motor time constant (s), if on.
    #[serde(default)]
    pub motor_time_constant: Option<f64>,
    /// The runs done, sorted by k.
    pub records: Vec<RunRecord>,
}

/// The initial state of run k (depends on seed, k and eta1d(0) only).
pub fn initial_state(seed: u64, k: u64, eta1d0: &Vector3<f64>) -> State {
    let mut mix = k.wrapping_mul(0xd1b5_4a32_d192_ed03) ^ seed;
    let mut rng = Rng(splitmix(&mut mix));
    let eta1 = Vector3::from_fn(|i, _| eta1d0[i] + 40.0 * (rng.uniform() - 0.5));
    let dir = [rng.gauss(), rng.gauss(), rng.gauss()];
    let n = norm(&dir).max(1e-300);
    let speed = 5.0 * rng.uniform();
    let q = [rng.gauss(), rng.gauss(), rng.gauss(), rng.gauss()];
    let qn = quat_norm(&q).max(1e-300);
    let omega = Vector3::from_fn(|_, _| 6.0 * (rng.uniform() - 0.5));
    State {
        eta1,
        v1: Vector3::from(dir.map(|d| speed * d / n)),
        q: Vector4::from(q.map(|c| c / qn)),
        omega,
    }
}

/// Whether a scenario can be swept: its realism options must act in continuous control.
pub fn check_base(base: &Scenario) -> Result<(), String> {
    if base.realism.noise.is_some() {
        return Err(format!(
            "{}: realism.noise is drawn at zoh samples, and the sweep runs in continuous control: remove it to sweep this scenario",
            base.file
        ));
    }
    Ok(())
}

/// Whether a row's commanded rotor forces leave the rotor limits `[0, f_max]` (`[0, inf)` without
/// a limit).
pub fn saturated(rotors_cmd: &[f64; 4], f_max: Option<f64>) -> bool {
    let hi = f_max.unwrap_or(f64::INFINITY);
    rotors_cmd.iter().any(|&f| !(0.0..=hi).contains(&f))
}

/// Simulates run k of a sweep.
pub fn run_one(base: &Scenario, seed: u64, k: u64, cap: f64) -> RunRecord {
    let reference = base.reference.clone();
    let r0 = reference.sample(0.0);
    let x0 = initial_state(seed, k, &r0.eta1d[0]);
    let mut sc = base.clone();
    sc.initial = x0;
    sc.simulation.duration = cap;
    sc.simulation.control = ControlMode::Continuous;
    sc.simulation.integrator = IntegratorConfig::Adaptive {
        rtol: RTOL,
        atol: ATOL,
        h0: H0,
        h_max: H_MAX,
    };
    sc.simulation.output_interval = OUTPUT_INTERVAL;
    let mut t_conv = None;
    // Errors against the user's reference (with [rejoin] the rows' reference is the one in
    // force, the plan while it runs).
    let user_error = |row: &quadtrack_sim::Row| -> (f64, f64) {
        let u = reference.sample(row.t);
        let e = sub(&row.x.eta1.into(), &u.eta1d[0].into());
        (norm(&e), wrap_angle(row.psi - u.psid[0]))
    };
    let mut stop = |row: &quadtrack_sim::Row| {
        let (e, e_psi) = user_error(row);
        let ok = e < TOL_POSITION && e_psi.abs() < TOL_YAW && norm(&row.diag.omega_e) < TOL_OMEGA_E;
        if ok {
            t_conv = Some(row.t);
        }
        ok
    };
    let res = quadtrack_sim::run_until(&sc, &reference, &generated::factory, &mut stop);
    let (rows, error, plans) = match res {
        Ok(p) => (
            p.result.rows,
            p.error.map(|e| e.to_string()),
            p.result.summary.rejoin_plans,
        ),
        Err(e) => (Vec::new(), Some(e.to_string()), None),
    };
    let z0 = rows.first().map_or(f64::NAN, |r| r.diag.z0);
    let last = rows.last();
    let f_max = base.realism.f_max;
    let n_sat = rows
        .iter()
        .filter(|r| saturated(&r.rotors_cmd, f_max))
        .count();
    RunRecord {
        k,
        x0: x0.to_array(),
        z0_initial: z0,
        initial_position_error: norm(&sub(&x0.eta1.into(), &r0.eta1d[0].into())),
        converged: t_conv.is_some(),
        t_converge: t_conv,
        final_position_error: last.map_or(f64::NAN, |r| user_error(r).0),
        t_end: last.map_or(0.0, |r| r.t),
        error,
        max_position_error: rows
            .iter()
            .map(|r| user_error(r).0)
            .fold(f64::NAN, f64::max),
        max_speed: rows.iter().map(|r| r.x.v1.norm()).fold(f64::NAN, f64::max),
        rejoin_plans: plans,
        saturated_fraction: n_sat as f64 / rows.len().max(1) as f64,
        peak_rotor_force: rows
            .iter()
            .flat_map(|r| r.rotors_cmd)
            .fold(f64::NAN, f64::max),
    }
}

/// Runs the indices k < runs with k % shards == shard, in parallel, with a progress line on a terminal.
pub fn run_sweep(
    base: &Scenario,
    name: &str,
    runs: u64,
    seed: u64,
    shard: (u64, u64),
    cap: f64,
) -> SweepRuns {
    let ks: Vec<u64> = (0..runs).filter(|k| k % shard.1 == shard.0).collect();
    let done = AtomicUsize::new(0);
    let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let total = ks.len();
    let mut records: Vec<RunRecord> = ks
        .par_iter()
        .map(|&k| {
            let r = run_one(base, seed, k, cap);
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            if tty {
                eprint!("\rsweep: {d}/{total} runs");
            }
            r
        })
        .collect();
    if tty {
        eprintln!();
    }
    records.sort_by_key(|r| r.k);
    SweepRuns {
        seed,
        runs_total: runs,
        cap,
        scenario: name.to_string(),
        rotor_limit: base.realism.f_max,
        motor_time_constant: base.realism.motor_time_constant,
        records,
    }
}

/// Merges shard results (same seed, cap, scenario and total); errors name the mismatch.
pub fn merge(parts: Vec<SweepRuns>) -> Result<SweepRuns, String> {
    let mut it = parts.into_iter();
    let mut all = it.next().ok_or("sweep-merge: no inputs")?;
    for p in it {
        if p.seed != all.seed
            || p.cap != all.cap
            || p.scenario != all.scenario
            || p.runs_total != all.runs_total
            || p.rotor_limit != all.rotor_limit
            || p.motor_time_constant != all.motor_time_constant
        {
            return Err(format!(
                "shards differ: seed {} vs {}, cap {} vs {}, scenario {} vs {}, runs {} vs {}, rotor limit {:?} vs {:?}, motor lag {:?} vs {:?}",
                p.seed,
                all.seed,
                p.cap,
                all.cap,
                p.scenario,
                all.scenario,
                p.runs_total,
                all.runs_total,
                p.rotor_limit,
                all.rotor_limit,
                p.motor_time_constant,
                all.motor_time_constant
            ));
        }
        all.records.extend(p.records);
    }
    all.records.sort_by_key(|r| r.k);
    let before = all.records.len();
    all.records.dedup_by_key(|r| r.k);
    if all.records.len() != before {
        return Err("sweep-merge: a run index appears in two shards".into());
    }
    Ok(all)
}

#[derive(Serialize)]
struct Worst {
    k: u64,
    t_converge: Option<f64>,
    z0_initial: f64,
    initial_position_error: f64,
}

/// Times to converge over the converged runs (s).
#[derive(Clone, Debug, Serialize)]
pub struct TimeStats {
    /// Fastest.
    pub min: f64,
    /// Median.
    pub median: f64,
    /// 90th percentile.
    pub p90: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Slowest.
    pub max: f64,
    /// Mean.
    pub mean: f64,
}

/// What a sweep measured, over its runs.
#[derive(Clone, Debug, Serialize)]
pub struct Figures {
    /// Runs that converged.
    pub converged: usize,
    /// Their fraction of the runs.
    pub converged_fraction: f64,
    /// Times to converge (none converged: `None`).
    pub time_to_converge: Option<TimeStats>,
    /// Largest excursion max |eta1 - eta1d| per run (m).
    pub max_position_error: Option<Spread>,
    /// Fraction of time saturated per run.
    pub saturated_fraction: Option<Spread>,
    /// Peak commanded rotor force per run (N).
    pub peak_rotor_force: Option<Spread>,
    /// Largest speed |v1| per run (m/s).
    pub max_speed: Option<Spread>,
}

/// The figures of a sweep's runs.
pub fn figures(s: &SweepRuns) -> Figures {
    let mut times: Vec<f64> = s.records.iter().filter_map(|r| r.t_converge).collect();
    times.sort_by(f64::total_cmp);
    let per_run = |f: fn(&RunRecord) -> f64| Spread::of(s.records.iter().map(f));
    Figures {
        converged: times.len(),
        converged_fraction: times.len() as f64 / s.records.len().max(1) as f64,
        time_to_converge: (!times.is_empty()).then(|| TimeStats {
            min: times[0],
            median: quantile(&times, 0.5),
            p90: quantile(&times, 0.9),
            p99: quantile(&times, 0.99),
            max: times[times.len() - 1],
            mean: times.iter().sum::<f64>() / times.len() as f64,
        }),
        max_position_error: per_run(|r| r.max_position_error),
        saturated_fraction: per_run(|r| r.saturated_fraction),
        peak_rotor_force: per_run(|r| r.peak_rotor_force),
        max_speed: per_run(|r| r.max_speed),
    }
}

/// Largest, median and p99 of a per-run figure over the runs.
#[derive(Clone, Debug, Serialize)]
pub struct Spread {
    /// Median over the runs.
    pub median: f64,
    /// 99th percentile over the runs.
    pub p99: f64,
    /// Largest over the runs.
    pub max: f64,
}

impl Spread {
    /// The spread of `v` (finite entries only; `None` when there is none).
    pub fn of(v: impl Iterator<Item = f64>) -> Option<Spread> {
        let mut v: Vec<f64> = v.filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        Some(Spread {
            median: quantile(&v, 0.5),
            p99: quantile(&v, 0.99),
            max: v[v.len() - 1],
        })
    }
}

#[derive(Serialize)]
struct Summary<'a> {
    runs: usize,
    runs_total: u64,
    complete: bool,
    seed: u64,
    cap: f64,
    scenario: &'a str,
    convergence_test: String,
    initial_ranges: &'static str,
    failures: Vec<u64>,
    rotor_limit: Option<f64>,
    motor_time_constant: Option<f64>,
    #[serde(flatten)]
    figures: Figures,
    worst: Vec<Worst>,
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i]
}

/// Writes DIR/runs.json, DIR/summary.json, DIR/histogram.{png,svg} and each failure's initial
/// condition as DIR/failures/run-K.toml (a scenario `simulate` replays); returns the report text.
pub fn write(dir: &Path, s: &SweepRuns, base_toml: &str) -> Result<String, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let runs_json = serde_json::to_string(s).map_err(|e| e.to_string())?;
    quadtrack_sim::output::write_atomic(&dir.join("runs.json"), runs_json.as_bytes())
        .map_err(|e| e.to_string())?;
    let mut times: Vec<f64> = s.records.iter().filter_map(|r| r.t_converge).collect();
    times.sort_by(f64::total_cmp);
    let failures: Vec<&RunRecord> = s.records.iter().filter(|r| !r.converged).collect();
    let mut worst: Vec<&RunRecord> = s.records.iter().collect();
    worst.sort_by(|a, b| {
        let ta = a.t_converge.unwrap_or(f64::INFINITY);
        let tb = b.t_converge.unwrap_or(f64::INFINITY);
        tb.total_cmp(&ta)
    });
    let summary = Summary {
        runs: s.records.len(),
        runs_total: s.runs_total,
        complete: s.records.len() as u64 == s.runs_total,
        seed: s.seed,
        cap: s.cap,
        scenario: &s.scenario,
        convergence_test: format!(
            "|eta1 - eta1d| < {TOL_POSITION} m, |psi - psid| < {TOL_YAW} rad, |omega_e| < {TOL_OMEGA_E} rad/s at an output row (every 0.1 s)"
        ),
        initial_ranges: "position error U[-20,20] m per axis; |v1| U[0,5] m/s, direction uniform; q uniform on S^3; omega U[-3,3] rad/s per axis",
        failures: failures.iter().map(|r| r.k).collect(),
        rotor_limit: s.rotor_limit,
        motor_time_constant: s.motor_time_constant,
        figures: figures(s),
        worst: worst
            .iter()
            .take(10)
            .map(|r| Worst { k: r.k, t_converge: r.t_converge, z0_initial: r.z0_initial, initial_position_error: r.initial_position_error })
            .collect(),
    };
    let sj = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    quadtrack_sim::output::write_atomic(&dir.join("summary.json"), sj.as_bytes())
        .map_err(|e| e.to_string())?;
    if !times.is_empty() {
        let h = quadtrack_sim::plot::Histogram::new(&times, 30);
        quadtrack_sim::plot::write_histogram(dir, "histogram", &h, "Time to converge", "t [s]")
            .map_err(|e| e.to_string())?;
    }
    if !failures.is_empty() {
        let fdir = dir.join("failures");
        std::fs::create_dir_all(&fdir).map_err(|e| e.to_string())?;
        for r in &failures {
            let text = replay_scenario(base_toml, r, s.cap)?;
            quadtrack_sim::output::write_atomic(
                &fdir.join(format!("run-{}.toml", r.k)),
                text.as_bytes(),
            )
            .map_err(|e| e.to_string())?;
        }
    }
    let mut out = format!(
        "sweep: {} of {} runs converged ({:.1} %), seed {}, cap {} s\n",
        summary.figures.converged,
        summary.runs,
        100.0 * summary.figures.converged_fraction,
        s.seed,
        s.cap
    );
    if let Some(tc) = &summary.figures.time_to_converge {
        out += &format!(
            "  time to converge: min {:.1} s, median {:.1} s, p90 {:.1} s, p99 {:.1} s, max {:.1} s, mean {:.1} s\n",
            tc.min, tc.median, tc.p90, tc.p99, tc.max, tc.mean
        );
    }
    let limits = match (s.rotor_limit, s.motor_time_constant) {
        (None, None) => "no rotor limit, no motor lag".to_string(),
        (f, t) => format!(
            "rotor forces {}, motor lag {}",
            f.map_or("unlimited".into(), |f| format!("clamped to [0, {f}] N")),
            t.map_or("off".into(), |t| format!("T_m = {t} s"))
        ),
    };
    out += &format!("  {limits}\n");
    for (what, sp, unit) in [
        (
            "largest excursion max|eta1 - eta1d|",
            &summary.figures.max_position_error,
            " m",
        ),
        (
            "fraction of time saturated",
            &summary.figures.saturated_fraction,
            "",
        ),
        (
            "peak commanded rotor force",
            &summary.figures.peak_rotor_force,
            " N",
        ),
        ("largest speed |v1|", &summary.figures.max_speed, " m/s"),
    ] {
        if let Some(sp) = sp {
            out += &format!(
                "  {what}: median {:.4}{unit}, p99 {:.4}{unit}, max {:.4}{unit}\n",
                sp.median, sp.p99, sp.max
            );
        }
    }
    out += "  slowest runs (k, time to converge, initial z0):\n";
    for w in summary.worst.iter().take(5) {
        out += &format!(
            "    {:>6}  {:>10}  z0(0) = {:+.3e}\n",
            w.k,
            w.t_converge
                .map_or("not".to_string(), |t| format!("{t:.1} s")),
            w.z0_initial
        );
    }
    for r in &failures {
        out += &format!(
            "  run {} did not converge by {} s (|eta1e| = {:.3e} m, z0(0) = {:+.3e}){}; replay: {}/failures/run-{}.toml\n",
            r.k,
            r.t_end,
            r.final_position_error,
            r.z0_initial,
            r.error.as_ref().map_or(String::new(), |e| format!(", stopped: {e}")),
            dir.display(),
            r.k
        );
    }
    Ok(out)
}

/// The base scenario with run k's initial state and the cap as duration (continuous, adaptive).
fn replay_scenario(base_toml: &str, r: &RunRecord, cap: f64) -> Result<String, String> {
    let mut v: toml::Table = base_toml.parse().map_err(|e| format!("scenario: {e}"))?;
    let arr = |s: &[f64]| toml::Value::Array(s.iter().map(|&x| toml::Value::Float(x)).collect());
    let mut init = toml::Table::new();
    for slot in &lx::SLOTS {
        init.insert(slot.name.into(), arr(&r.x0[slot.range()]));
    }
    v.insert("initial".into(), toml::Value::Table(init));
    // The sweep's own integrator and control; the base scenario's variant is kept.
    let variant = v.get("simulation").and_then(|s| s.get("variant")).cloned();
    let mut sim = toml::Table::new();
    sim.insert("duration".into(), toml::Value::Float(cap));
    sim.insert("integrator".into(), toml::Value::String("adaptive".into()));
    sim.insert("rtol".into(), toml::Value::Float(RTOL));
    sim.insert("atol".into(), toml::Value::Float(ATOL));
    sim.insert("dt".into(), toml::Value::Float(H0));
    sim.insert("h_max".into(), toml::Value::Float(H_MAX));
    sim.insert("control".into(), toml::Value::String("continuous".into()));
    sim.insert(
        "output_interval".into(),
        toml::Value::Float(OUTPUT_INTERVAL),
    );
    if let Some(variant) = variant {
        sim.insert("variant".into(), variant);
    }
    v.insert("simulation".into(), toml::Value::Table(sim));
    v.insert(
        "name".into(),
        toml::Value::String(format!("sweep-run-{}", r.k)),
    );
    v.insert(
        "description".into(),
        toml::Value::String(format!(
            "Initial condition of sweep run {} (did not converge within the cap)",
            r.k
        )),
    );
    let body = toml::to_string(&v).map_err(|e| e.to_string())?;
    Ok(format!("# Written by `quadtrack sweep`: replay with `quadtrack simulate --scenario <this file> --out DIR`.\n{body}"))
}
