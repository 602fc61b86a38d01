//! The campaign: every check family on every mutant, and the scores.

use crate::interp::InterpError;
use crate::law::ExportLaw;
use quadtrack_independent as ind;
use quadtrack_verify::domain::{self, Point};
use quadtrack_verify::law::{Fd, Law, P, R, X};
use quadtrack_verify::{Config as VerifyConfig, Section, Sigma};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

/// The golden tolerance (tests/golden.rs, tests/independent.rs): `|a - b|_inf <= 1e-12
/// max(|b|_inf, 1)` per output. A mutant within it of the unchanged law at every point is
/// *equivalent*.
pub const GOLDEN_TOL: f64 = 1e-12;

/// The check families, in report order.
pub const FAMILIES: [Family; 6] = [
    Family::FiniteDifferences,
    Family::Autodiff,
    Family::ClosedLoop,
    Family::Properties,
    Family::Golden,
    Family::Independent,
];

/// A family of checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// quadtrack-verify's finite-difference rows.
    FiniteDifferences,
    /// Its dual-number rows.
    Autodiff,
    /// Its closed-loop identities and convergence.
    ClosedLoop,
    /// Its properties and errata rows.
    Properties,
    /// Reference: the unchanged law's outputs at the golden tolerance.
    Golden,
    /// Reference: quadtrack-independent's `step` at the golden tolerance.
    Independent,
}

impl Family {
    /// Short name for tables.
    pub fn name(self) -> &'static str {
        match self {
            Family::FiniteDifferences => "FD",
            Family::Autodiff => "dual",
            Family::ClosedLoop => "identities",
            Family::Properties => "properties",
            Family::Golden => "golden",
            Family::Independent => "independent",
        }
    }

    fn section(self) -> Option<Section> {
        match self {
            Family::FiniteDifferences => Some(Section::FiniteDifferences),
            Family::Autodiff => Some(Section::Autodiff),
            Family::ClosedLoop => Some(Section::ClosedLoop),
            Family::Properties => Some(Section::Properties),
            Family::Golden | Family::Independent => None,
        }
    }
}

/// What became of one mutant.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    /// The generator could not build it (its message).
    FailedToDerive(String),
    /// Within [`GOLDEN_TOL`] of the unchanged law at every campaign point.
    Equivalent,
    /// Its checks did not finish within the time budget (seconds): the closed loop of a mutant
    /// can be so stiff that the Dormand-Prince integration at `rtol` crawls.
    TimedOut(f64),
    /// Different from the unchanged law somewhere: the families that killed it, in
    /// [`FAMILIES`] order, and the rows that failed.
    Live {
        /// `killed[i]`: family `FAMILIES[i]` has a row not as expected.
        killed: [bool; 6],
        /// The verify rows not as expected (verdict: check).
        rows: Vec<String>,
        /// Largest golden difference.
        golden: f64,
    },
}

/// One mutant and its outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// `m0000`...
    pub id: String,
    /// `derivation` or `model`.
    pub level: String,
    /// The quantity changed (a hook of `model.HOOKS`).
    pub target: String,
    /// What was changed: `instruction k (op): kind, what`.
    pub change: String,
    /// The outcome.
    pub status: Status,
    /// `exact::step` of the mutant disagrees with its single-stage functions (a generator bug if
    /// ever true; the largest difference is in `note`).
    pub inconsistent: bool,
    /// Remarks.
    pub note: String,
    /// The closed-loop runs of verify that failed, as verify reports them: the step bound
    /// (`quadtrack_verify::Config::max_steps`) reached, a step-size underflow, or a law not finite
    /// at the initial state; such a mutant fails every closed-loop row (identities).
    pub unfinished: Option<String>,
    /// Seconds its checks took (the worker's wall time; 0 where not measured).
    pub seconds: f64,
}

impl Outcome {
    /// Killed by one of the specification families (FD, dual, identities, properties).
    pub fn killed_by_spec(&self) -> bool {
        matches!(&self.status, Status::Live { killed, .. } if killed[..4].iter().any(|k| *k))
    }
    /// Killed by FD, dual or identities alone (the goal for derivation-level mutants).
    pub fn killed_by_derivative_checks(&self) -> bool {
        matches!(&self.status, Status::Live { killed, .. } if killed[..3].iter().any(|k| *k))
    }
}

/// The campaign's settings.
#[derive(Clone, Debug)]
pub struct Config {
    /// Domain points of the golden, independent and equivalence comparisons.
    pub points: usize,
    /// Seed of those points.
    pub seed: u64,
    /// What `quadtrack_verify::run_with` runs on each mutant.
    pub verify: VerifyConfig,
    /// Only this mutant (by id), and no baseline run (the worker of one mutant).
    pub only: Option<String>,
}

/// The relative error `|a - b|_inf / max(|b|_inf, 1)`, NaN where either is not finite (unless
/// both are equally non-finite).
fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
    let mut e = 0.0_f64;
    for (x, y) in a.iter().zip(b) {
        if !x.is_finite() || !y.is_finite() {
            if x.to_bits() != y.to_bits() && !(x.is_nan() && y.is_nan()) {
                return f64::NAN;
            }
            continue;
        }
        e = e.max((x - y).abs() / scale);
    }
    e
}

/// The largest per-output relative error between two flat `step` outputs (NaN sticky).
fn step_diff(law: &ExportLaw, a: &[f64], b: &[f64]) -> f64 {
    let mut off = 0;
    let mut worst = 0.0_f64;
    for (_, n) in &law.step.outputs {
        let e = rel(&a[off..off + n], &b[off..off + n]);
        if e.is_nan() {
            return f64::NAN;
        }
        worst = worst.max(e);
        off += n;
    }
    worst
}

/// The independent implementation at these inputs (converted by meaning), its outputs in the order
/// of `exact::step`.
fn independent_step(x: &X<f64>, r: &R<f64>, p: &P<f64>, fd: &Fd<f64>, sigma: Sigma) -> Vec<f64> {
    let sig = match sigma {
        Sigma::Tanh => ind::Sigma::Tanh,
        Sigma::Algebraic => ind::Sigma::Algebraic,
    };
    let i = quadtrack_verify::independent::inputs(x, r, p, fd);
    quadtrack_verify::independent::flat(&i.step(ind::Variant::Exact, sig))
}

/// `exact::step` against the law's single-stage functions (f, chi, alpha_omega', tau): the largest
/// relative difference over `pts`.
fn self_consistency(law: &ExportLaw, pts: &[Point]) -> f64 {
    let mut worst = 0.0_f64;
    let idx = |name: &str| {
        let mut off = 0;
        for (n, s) in &law.step.outputs {
            if n == name {
                return off..off + s;
            }
            off += s;
        }
        panic!("exact::step has no output {name}")
    };
    let (fi, ci, ai, ti) = (idx("f"), idx("chi"), idx("alpha_omega_dot"), idx("tau"));
    for pt in pts {
        let r = pt.r();
        let s = law.step_flat(&pt.x, &r, pt.p(), &pt.fd);
        let pairs = [
            (
                &s[fi.clone()],
                vec![law.thrust(&pt.x, &r, pt.p(), &pt.fd).f],
            ),
            (&s[ci.clone()], law.chi(&pt.x, &r, pt.p(), &pt.fd).to_vec()),
            (
                &s[ai.clone()],
                law.alpha_omega_dot(&pt.x, &r, pt.p(), &pt.fd).to_vec(),
            ),
            (&s[ti.clone()], law.tau(&pt.x, &r, pt.p(), &pt.fd).to_vec()),
        ];
        for (a, b) in pairs {
            let e = rel(a, &b);
            worst = if e.is_nan() {
                f64::INFINITY
            } else {
                worst.max(e)
            };
        }
    }
    worst
}

/// The campaign's reference: the unchanged law (the generator's `original.json`) and its outputs at
/// the campaign points.
pub struct Reference {
    /// The unchanged law, interpreted.
    pub law: ExportLaw,
    /// The campaign points (the unchanged law's valid domain).
    pub points: Vec<Point>,
    /// Its `exact::step` at each point.
    pub step: Vec<Vec<f64>>,
    /// quadtrack-independent's `step` at each point.
    pub independent: Vec<Vec<f64>>,
}

impl Reference {
    /// The reference of `original` at `config.points` points.
    pub fn new(original: ExportLaw, config: &Config) -> Self {
        let points = domain::sample(&original, config.points, config.seed);
        let step = points
            .iter()
            .map(|pt| original.step_flat(&pt.x, &pt.r(), pt.p(), &pt.fd))
            .collect();
        let independent = points
            .iter()
            .map(|pt| independent_step(&pt.x, &pt.r(), pt.p(), &pt.fd, original.sigma()))
            .collect();
        Self {
            law: original,
            points,
            step,
            independent,
        }
    }

    /// The largest golden and independent differences of `law` over the points.
    pub fn diffs(&self, law: &ExportLaw) -> (f64, f64) {
        let (mut g, mut i) = (0.0_f64, 0.0_f64);
        for (k, pt) in self.points.iter().enumerate() {
            let s = law.step_flat(&pt.x, &pt.r(), pt.p(), &pt.fd);
            let (eg, ei) = (
                step_diff(law, &s, &self.step[k]),
                step_diff(law, &s, &self.independent[k]),
            );
            g = if eg.is_nan() {
                f64::INFINITY
            } else {
                g.max(eg)
            };
            i = if ei.is_nan() {
                f64::INFINITY
            } else {
                i.max(ei)
            };
        }
        (g, i)
    }
}

/// Runs every family on one mutant law.
///
/// Returns the status, the largest difference of `exact::step` from the single-stage functions,
/// and the closed-loop runs that did not finish (see [`Outcome::unfinished`]).
pub fn evaluate(
    law: &ExportLaw,
    reference: &Reference,
    config: &Config,
) -> (Status, f64, Option<String>) {
    let (golden, independent) = reference.diffs(law);
    let consistency = self_consistency(law, &reference.points);
    if golden <= GOLDEN_TOL {
        return (Status::Equivalent, consistency, None);
    }
    let report = quadtrack_verify::run_with(law, &config.verify);
    // verify's closed-loop rows name a failed integration in their note ("INTEGRATION FAILED
    // (run): why; ..."); the first row that does has them all.
    let unfinished = report.rows.iter().find_map(|r| {
        let parts: Vec<&str> = r
            .note
            .split("; ")
            .filter(|p| p.starts_with("INTEGRATION FAILED"))
            .collect();
        (!parts.is_empty()).then(|| parts.join("; "))
    });
    let mut killed = [false; 6];
    for (k, fam) in FAMILIES.iter().enumerate() {
        killed[k] = match fam.section() {
            Some(sec) => report
                .rows
                .iter()
                .any(|r| r.section == sec && !r.as_expected()),
            None if *fam == Family::Golden => true,
            None => independent > GOLDEN_TOL,
        };
    }
    let rows = report
        .unexpected()
        .map(|r| format!("{}: {}", r.verdict(), r.check))
        .collect();
    (
        Status::Live {
            killed,
            rows,
            golden,
        },
        consistency,
        unfinished,
    )
}

/// Reads the generator's folder (`manifest.json`, `original.json`, one export per mutant) and runs
/// the campaign. `progress` is called after each mutant.
///
/// # Errors
///
/// A missing or unreadable file, a manifest of another shape, an export the interpreter rejects,
/// or an unchanged law that does not pass every check (the campaign would then mean nothing).
pub fn run(
    dir: &Path,
    config: &Config,
    mut progress: impl FnMut(&Outcome),
) -> Result<(Value, Vec<Outcome>), String> {
    let read = |name: &str| {
        std::fs::read_to_string(dir.join(name))
            .map_err(|e| format!("{}: {e}", dir.join(name).display()))
    };
    let manifest: Value =
        serde_json::from_str(&read("manifest.json")?).map_err(|e| format!("manifest.json: {e}"))?;
    let original = ExportLaw::from_text("unchanged law (original.json)", &read("original.json")?)
        .map_err(|e: InterpError| format!("original.json: {e}"))?;
    if config.only.is_none() {
        let baseline = quadtrack_verify::run_with(&original, &config.verify);
        if !baseline.ok() {
            return Err(format!(
                "the unchanged law does not pass the checks the campaign runs:\n{baseline}"
            ));
        }
    }
    let reference = Reference::new(original, config);
    let mutants = manifest["mutants"]
        .as_array()
        .ok_or("manifest.json: no \"mutants\" list")?;
    let mut out = Vec::with_capacity(mutants.len());
    for m in mutants {
        if config
            .only
            .as_ref()
            .is_some_and(|id| m["id"].as_str() != Some(id))
        {
            continue;
        }
        let s = |k: &str| m[k].as_str().unwrap_or("?").to_owned();
        let change = format!(
            "instruction {} ({}): {}, {}",
            m["instruction"],
            s("op"),
            s("kind"),
            s("change")
        );
        let mut o = Outcome {
            id: s("id"),
            level: s("level"),
            target: s("target"),
            change,
            status: Status::FailedToDerive(String::new()),
            inconsistent: false,
            note: String::new(),
            unfinished: None,
            seconds: 0.0,
        };
        if let Some(e) = m["derive_error"].as_str() {
            o.status = Status::FailedToDerive(e.to_owned());
        } else {
            let file = m["export"]
                .as_str()
                .ok_or("manifest.json: a mutant has no export")?;
            let law =
                ExportLaw::from_text(&o.id, &read(file)?).map_err(|e| format!("{file}: {e}"))?;
            let start = std::time::Instant::now();
            let (status, consistency, unfinished) = evaluate(&law, &reference, config);
            o.seconds = start.elapsed().as_secs_f64();
            o.unfinished = unfinished;
            o.status = status;
            o.inconsistent = consistency > GOLDEN_TOL;
            if o.inconsistent {
                o.note = format!("step vs single-stage functions: {consistency:.2e}");
            }
        }
        progress(&o);
        out.push(o);
    }
    Ok((manifest, out))
}

/// Counts of one level.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tally {
    /// Mutants drawn.
    pub total: usize,
    /// Failed to derive.
    pub failed: usize,
    /// Equivalent.
    pub equivalent: usize,
    /// Timed out.
    pub timed_out: usize,
    /// Live (non-equivalent).
    pub live: usize,
    /// Killed per family, in [`FAMILIES`] order.
    pub killed: [usize; 6],
    /// Killed by FD, dual or identities.
    pub derivative_checks: usize,
    /// Killed by a specification family (FD, dual, identities, properties).
    pub spec: usize,
}

/// The tally of the mutants of `level`.
pub fn tally(outcomes: &[Outcome], level: &str) -> Tally {
    let mut t = Tally::default();
    for o in outcomes.iter().filter(|o| o.level == level) {
        t.total += 1;
        match &o.status {
            Status::FailedToDerive(_) => t.failed += 1,
            Status::Equivalent => t.equivalent += 1,
            Status::TimedOut(_) => t.timed_out += 1,
            Status::Live { killed, .. } => {
                t.live += 1;
                for (k, v) in killed.iter().enumerate() {
                    t.killed[k] += usize::from(*v);
                }
                t.derivative_checks += usize::from(o.killed_by_derivative_checks());
                t.spec += usize::from(o.killed_by_spec());
            }
        }
    }
    t
}

fn pct(n: usize, d: usize) -> String {
    if d == 0 {
        "-".into()
    } else {
        format!("{:.1} %", 100.0 * n as f64 / d as f64)
    }
}

/// The plain-text summary: per level the counts and the kill rate of each family over the live
/// mutants, then every live mutant that no specification family killed.
pub fn summary(outcomes: &[Outcome]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<11} {:>5} {:>7} {:>6} {:>8} {:>5}  {}",
        "level",
        "drawn",
        "failed",
        "equiv",
        "timeout",
        "live",
        FAMILIES
            .iter()
            .map(|f| format!("{:>12}", f.name()))
            .collect::<String>()
            + "  FD|dual|ident   any spec"
    );
    for level in ["derivation", "model"] {
        let t = tally(outcomes, level);
        let fams: String = t
            .killed
            .iter()
            .map(|k| format!("{:>12}", format!("{k} {}", pct(*k, t.live))))
            .collect();
        let _ = writeln!(
            s,
            "{level:<11} {:>5} {:>7} {:>6} {:>8} {:>5}  {fams}  {:>13} {:>10}",
            t.total,
            t.failed,
            t.equivalent,
            t.timed_out,
            t.live,
            format!(
                "{} {}",
                t.derivative_checks,
                pct(t.derivative_checks, t.live)
            ),
            format!("{} {}", t.spec, pct(t.spec, t.live)),
        );
    }
    let survivors: Vec<&Outcome> = outcomes
        .iter()
        .filter(|o| matches!(o.status, Status::Live { .. }) && !o.killed_by_spec())
        .collect();
    let _ = writeln!(
        s,
        "\nlive mutants no specification family killed: {}",
        survivors.len()
    );
    for o in survivors {
        if let Status::Live { golden, killed, .. } = &o.status {
            let _ = writeln!(
                s,
                "  {} {} {}: {} (golden diff {golden:.2e}, independent {})",
                o.id,
                o.level,
                o.target,
                o.change,
                if killed[5] { "kills" } else { "does not kill" }
            );
        }
    }
    let unfinished: Vec<&Outcome> = outcomes.iter().filter(|o| o.unfinished.is_some()).collect();
    let _ = writeln!(
        s,
        "\nmutants whose closed-loop runs failed (verify's step bound, a step-size underflow or a non-finite law; every closed-loop row fails): {}",
        unfinished.len()
    );
    for o in unfinished {
        let _ = writeln!(
            s,
            "  {} {} {}: {}, {:.1} s: {}",
            o.id,
            o.level,
            o.target,
            o.change,
            o.seconds,
            o.unfinished.as_deref().unwrap_or("")
        );
    }
    if let Some(o) = outcomes
        .iter()
        .filter(|o| !matches!(o.status, Status::TimedOut(_)))
        .max_by(|a, b| a.seconds.total_cmp(&b.seconds))
    {
        let _ = writeln!(
            s,
            "\nslowest mutant that finished: {} ({:.1} s)",
            o.id, o.seconds
        );
    }
    let bad: Vec<&Outcome> = outcomes.iter().filter(|o| o.inconsistent).collect();
    if !bad.is_empty() {
        let _ = writeln!(
            s,
            "\nINCONSISTENT mutants (step vs single-stage functions):"
        );
        for o in bad {
            let _ = writeln!(s, "  {} {}", o.id, o.note);
        }
    }
    s
}

/// One line per mutant.
pub fn line(o: &Outcome) -> String {
    let what = match &o.status {
        Status::FailedToDerive(e) => format!("failed to derive: {e}"),
        Status::Equivalent => "equivalent".to_owned(),
        Status::TimedOut(s) => format!("timed out after {s:.0} s"),
        Status::Live { killed, golden, .. } => {
            let by: Vec<&str> = FAMILIES
                .iter()
                .zip(killed)
                .filter(|(_, k)| **k)
                .map(|(f, _)| f.name())
                .collect();
            format!("live (golden {golden:.1e}), killed by {}", by.join(", "))
        }
    };
    format!(
        "{} {:<10} {:<15} {:<48} {what}",
        o.id, o.level, o.target, o.change
    )
}

/// The outcomes as JSON (for docs and later analysis).
pub fn to_json(manifest: &Value, config: &Config, outcomes: &[Outcome]) -> Value {
    let list: Vec<Value> = outcomes.iter().map(outcome_json).collect();
    serde_json::json!({
        "seed": manifest["seed"], "count": manifest["count"], "candidates": manifest["candidates"],
        "points": config.points, "points_seed": config.seed,
        "verify": { "points": config.verify.points, "seed": config.verify.seed,
                    "t_end": config.verify.t_end, "rtol": config.verify.rtol,
                    "trajectory_points": config.verify.trajectory_points,
                    "max_steps": config.verify.max_steps },
        "mutants": list,
    })
}

/// One outcome as JSON (what the worker of one mutant prints).
pub fn outcome_json(o: &Outcome) -> Value {
    let (status, killed, rows, golden) = match &o.status {
        Status::FailedToDerive(e) => ("failed", vec![], vec![e.clone()], None),
        Status::Equivalent => ("equivalent", vec![], vec![], None),
        Status::TimedOut(_) => ("timeout", vec![], vec![], None),
        Status::Live {
            killed,
            rows,
            golden,
        } => (
            "live",
            FAMILIES
                .iter()
                .zip(killed)
                .filter(|(_, k)| **k)
                .map(|(f, _)| f.name().to_owned())
                .collect(),
            rows.clone(),
            Some(*golden),
        ),
    };
    serde_json::json!({
        "id": o.id, "level": o.level, "target": o.target, "change": o.change,
        "status": status, "killed_by": killed, "rows": rows,
        "golden_diff": golden.map(|g| if g.is_finite() { g } else { f64::MAX }),
        "inconsistent": o.inconsistent, "note": o.note,
        "unfinished": o.unfinished, "seconds": o.seconds,
        "timeout_s": if let Status::TimedOut(t) = o.status { Some(t) } else { None },
    })
}

/// The outcome of [`outcome_json`]'s JSON.
pub fn outcome_from_json(v: &Value) -> Option<Outcome> {
    let s = |k: &str| v[k].as_str().map(str::to_owned);
    let rows: Vec<String> = v["rows"]
        .as_array()?
        .iter()
        .filter_map(|r| r.as_str().map(str::to_owned))
        .collect();
    let status = match v["status"].as_str()? {
        "failed" => Status::FailedToDerive(rows.join("; ")),
        "equivalent" => Status::Equivalent,
        "timeout" => Status::TimedOut(v["timeout_s"].as_f64()?),
        "live" => {
            let by: Vec<&str> = v["killed_by"]
                .as_array()?
                .iter()
                .filter_map(Value::as_str)
                .collect();
            Status::Live {
                killed: FAMILIES.map(|f| by.contains(&f.name())),
                rows,
                golden: v["golden_diff"].as_f64()?,
            }
        }
        _ => return None,
    };
    Some(Outcome {
        id: s("id")?,
        level: s("level")?,
        target: s("target")?,
        change: s("change")?,
        status,
        inconsistent: v["inconsistent"].as_bool()?,
        note: s("note").unwrap_or_default(),
        unfinished: s("unfinished"),
        seconds: v["seconds"].as_f64().unwrap_or(0.0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_outcome_survives_the_workers_json() {
        // The worker of one mutant prints outcome_json; the runner reads it back.
        let mut killed = [false; 6];
        killed[2] = true;
        let o = Outcome {
            id: "m0007".into(),
            level: "derivation".into(),
            target: "tau".into(),
            change: "instruction 3 (mul): swap-op, a * b -> a / b".into(),
            status: Status::Live {
                killed,
                rows: vec!["NOT MEASURED: (24) eta1e' = ...".into()],
                golden: 0.25,
            },
            inconsistent: false,
            note: String::new(),
            unfinished: Some(
                "INTEGRATION FAILED (paper): integration did not finish: 50000 steps".into(),
            ),
            seconds: 4.5,
        };
        assert_eq!(outcome_from_json(&outcome_json(&o)), Some(o.clone()));
        let t = Outcome {
            status: Status::TimedOut(20.0),
            unfinished: None,
            ..o
        };
        assert_eq!(outcome_from_json(&outcome_json(&t)), Some(t));
    }
}
