//! `quadtrack tune`: gains for a vehicle, with a certificate (method: docs/TUNING.md).
//!
//! 1. Candidates: a fixed grid of isotropic gains (K1 = k1 I, K2 = k2 I, gamma; (k3, K4 = k4 I)
//!    with k4 T_m <= 2 when the motors lag by T_m).
//! 2. Domain: for each (k1, k2, gamma), the law's conditions on gains and reference: G1
//!    invertible with margin (ERRATA 9), (6), and Omega_3 > 0 by check-gains' numerical search
//!    over its box, with margin. Failing candidates are dropped, with the reason.
//! 3. Ranking: the local time constants (crate::tuning); the `candidates` fastest are swept.
//! 4. Selection sweep: `candidate_runs` seeded runs each, with the vehicle's rotor limit and motor
//!    lag. Admissible: every run converges and the p99 saturated fraction is at most
//!    `max_saturated`. Chosen: the least p99 time to converge (then the least median).
//! 5. Certificate: a sweep of `runs` runs with seed + 1 (runs not used for the choice), then the
//!    domain search again over a box covering that sweep's envelope (its largest excursion and
//!    speed), the time constants, the structural caps; written as JSON with the gains table.

use crate::sweep;
use quadtrack::conditions;
use quadtrack::params::slot;
use quadtrack::{Controller, Params};
use quadtrack_cli::check_gains::{self, SearchBox, DEFAULT_BOX};
use quadtrack_cli::shipped;
use quadtrack_cli::tuning::{self, TimeConstants};
use quadtrack_sim::{ReferenceTrajectory, Scenario};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// Least accepted G1 margin 1 - |K1|_2 3 sqrt6 / 16.
pub const G1_MIN_MARGIN: f64 = 0.05;
/// Least accepted min Omega_3 found, as a share of m g.
pub const OMEGA3_MIN_SHARE: f64 = 0.1;
/// The grid of step 1.
pub const K1_GRID: [f64; 4] = [0.6, 0.8, 1.0, 1.15];
/// k2 of the grid.
pub const K2_GRID: [f64; 4] = [0.5, 1.0, 2.0, 3.0];
/// gamma of the grid.
pub const GAMMA_GRID: [f64; 3] = [0.25, 0.5, 1.0];
/// (k3, k4) of the grid.
pub const ATTITUDE_GRID: [(f64, f64); 4] = [(2.5, 5.0), (5.0, 10.0), (10.0, 20.0), (20.0, 40.0)];
/// Largest k4 T_m: the rate loop (64) behind a first-order motor lag, T_m s^2 + s + k4 = 0, has
/// damping 1 / (2 sqrt(k4 T_m)) >= 0.35 (docs/TUNING.md).
pub const MAX_K4_TM: f64 = 2.0;
/// Seed of the domain search (as check-gains).
const SEARCH_SEED: u64 = 1;

/// The command's settings.
pub struct TuneArgs<'a> {
    /// Scenario name or file: vehicle, reference, `[realism] f_max`, motor time constant.
    pub scenario: &'a str,
    /// Runs of the certificate sweep.
    pub runs: u64,
    /// Runs of each selection sweep.
    pub candidate_runs: u64,
    /// Candidates swept.
    pub candidates: usize,
    /// Seed (selection); the certificate uses seed + 1.
    pub seed: u64,
    /// Cap per run (s).
    pub cap: f64,
    /// Largest admissible p99 saturated fraction.
    pub max_saturated: f64,
    /// Output folder.
    pub out: &'a Path,
}

/// Isotropic gains of the grid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Gains {
    /// K1 = k1 I.
    pub k1: f64,
    /// K2 = k2 I.
    pub k2: f64,
    /// gamma.
    pub gamma: f64,
    /// k3.
    pub k3: f64,
    /// K4 = k4 I.
    pub k4: f64,
}

impl Gains {
    fn params(&self, base: &Params) -> Result<Params, String> {
        let mut p = *base;
        for (name, v) in [
            ("K1", self.k1),
            ("K2", self.k2),
            ("k3", self.k3),
            ("K4", self.k4),
            ("gamma", self.gamma),
        ] {
            let s = slot(name).ok_or_else(|| format!("the law has no slot {name}"))?;
            p = p.with(s, &vec![v; s.size]).map_err(|e| e.to_string())?;
        }
        Ok(p)
    }

    /// The `[gains]` table of a scenario.
    pub fn toml(&self) -> String {
        format!(
            "[gains]\nK1 = {}\nK2 = {}\nk3 = {}\nK4 = {}\ngamma = {}\n",
            self.k1, self.k2, self.k3, self.k4, self.gamma
        )
    }

    fn time_constants(&self, ref_speed: f64) -> TimeConstants {
        tuning::time_constants(
            [self.k1; 3],
            [self.k2; 3],
            self.k3,
            [self.k4; 3],
            self.gamma,
            ref_speed,
        )
    }
}

/// (k1, k2, gamma): the gains Omega_3 (39) depends on.
type PositionGains = (f64, f64, f64);

/// The law's domain conditions for one set of gains.
#[derive(Clone, Debug, Serialize)]
pub struct Domain {
    /// The box of the Omega_3 search, t in [0, horizon].
    pub search_box: SearchBox,
    /// Horizon of the search (s).
    pub horizon: f64,
    /// 1 - |K1|_2 3 sqrt6 / 16: the infimum of det G1 over every state (ERRATA 9).
    pub det_g1_infimum: f64,
    /// (6): g - sup |zd''| (sampled).
    pub condition_6_margin: f64,
    /// (28) as printed (informative: it is sufficient, not necessary).
    pub condition_28_margin: f64,
    /// The least Omega_3 found by the search (N).
    pub min_omega3: f64,
    /// Where: eta1e (m), v1 (m/s), t (s).
    pub min_omega3_at: ([f64; 3], [f64; 3], f64),
    /// Whether every condition holds with the tune's margins.
    pub holds: bool,
    /// What the search is.
    pub method: &'static str,
}

/// The domain conditions for `p` over the box `bx` and the reference over t in [0, horizon].
fn domain(sc: &Scenario, p: &Params, bx: &SearchBox, horizon: f64) -> Result<Domain, String> {
    let ctrl = Controller::new(*p, sc.simulation.variant).map_err(|e| e.to_string())?;
    let rf = |t: f64| sc.reference.sample(t).to_array();
    let b = check_gains::sampled_bounds(&rf, horizon);
    let (m, e, v, t) =
        check_gains::search_min_omega3_box(&ctrl, &rf, horizon, SEARCH_SEED, bx, &mut |_| {});
    let g1 = conditions::g1_invertibility_margin(p);
    let c6 = conditions::condition_6(p, &b);
    Ok(Domain {
        search_box: *bx,
        horizon,
        det_g1_infimum: g1,
        condition_6_margin: c6,
        condition_28_margin: conditions::condition_28(p),
        min_omega3: m,
        min_omega3_at: (e, v, t),
        holds: g1 >= G1_MIN_MARGIN && c6 > 0.0 && m >= OMEGA3_MIN_SHARE * p.m() * p.g(),
        method: "det G1: exact infimum over all states (ERRATA 9); (6): sup |zd''| sampled at 20,001 points of [0, horizon]; Omega_3: check-gains' seeded search (20,000 starts, pattern search from the 10 best) over the box, a numerical estimate, not a proof",
    })
}

/// One candidate's selection sweep.
#[derive(Clone, Debug, Serialize)]
pub struct Candidate {
    /// The gains.
    pub gains: Gains,
    /// Slowest local time constant (s).
    pub slowest_time_constant: f64,
    /// The selection sweep's figures (None: not swept).
    pub sweep: Option<sweep::Figures>,
    /// Why it was dropped, if it was.
    pub rejected: Option<String>,
}

/// The structural caps (docs/TUNING.md) for the chosen gains.
#[derive(Clone, Debug, Serialize)]
pub struct Caps {
    /// Closing speed of a far error on one axis, s = k1 / (1 + s^2/2) + atanh(gamma / k2) (m/s).
    pub closing_speed_one_axis: f64,
    /// The same with all three axes far, s = k1 / (1 + 3 s^2/2) + atanh(gamma / k2) (m/s).
    pub closing_speed_three_axes: f64,
    /// Per certificate run, max_i |eta1e_i(0)| / closing_speed_one_axis: the far-field time of
    /// its largest axis error at the one-axis closing speed (an estimate: start transients and the
    /// final approach are not in it); its median, p99, max over the runs (s).
    pub far_error_floor: sweep::Spread,
    /// z0 at a 175 degree roll at hover.
    pub z0_175_roll: f64,
    /// Time for z0 to reach 1/sqrt2 from there with omega_e = 0 (s).
    pub flip_time_175_roll: f64,
    /// The drop during that flip at 2 g: g t^2 (m).
    pub flip_drop_175_roll: f64,
}

/// The certificate (`certificate.json`).
#[derive(Serialize)]
pub struct Certificate {
    /// The command that produced it.
    pub command: String,
    /// Scenario (vehicle, reference, rotor limit, motor lag).
    pub scenario: String,
    /// Vehicle: m (kg), J (kg m^2), L, Ca (m), g.
    pub vehicle: serde_json::Value,
    /// Rotor limit f_max (N): commands clamped to [0, f_max].
    pub rotor_limit: f64,
    /// Motor time constant (s), if any.
    pub motor_time_constant: Option<f64>,
    /// The objective.
    pub objective: String,
    /// The gains chosen.
    pub gains: Gains,
    /// The law's domain conditions, over a box covering the certificate sweep's envelope.
    pub domain: Domain,
    /// The largest excursion and speed of the certificate sweeps, and that the box covers them
    /// (always: the box is widened to contain them).
    pub envelope_covered: (f64, f64, bool),
    /// Local closed-loop time constants at the origin of (65).
    pub time_constants: TimeConstants,
    /// Structural caps of the law for these gains.
    pub caps: Caps,
    /// The certificate sweep: runs, seed, cap, envelope of the initial conditions, figures (with
    /// the scenario's `[rejoin]` when it has one).
    pub sweep: serde_json::Value,
    /// With `[rejoin]` in the scenario: the same runs with the rejoin reference off (the law
    /// alone), its figures beside the structural caps.
    pub sweep_without_rejoin: Option<sweep::Figures>,
    /// The rejoin settings, when on.
    pub rejoin: Option<serde_json::Value>,
    /// What the sweep is evidence of.
    pub evidence: &'static str,
    /// Every candidate considered.
    pub candidates: Vec<Candidate>,
}

fn grid(motor: Option<f64>) -> Vec<Gains> {
    let mut v = Vec::new();
    for &k1 in &K1_GRID {
        for &k2 in &K2_GRID {
            for &gamma in &GAMMA_GRID {
                for &(k3, k4) in &ATTITUDE_GRID {
                    if motor.is_some_and(|tm| k4 * tm > MAX_K4_TM) {
                        continue;
                    }
                    v.push(Gains {
                        k1,
                        k2,
                        gamma,
                        k3,
                        k4,
                    });
                }
            }
        }
    }
    v
}

fn with_gains(base: &Scenario, g: &Gains) -> Result<Scenario, String> {
    let mut sc = base.clone();
    sc.params = g.params(&base.params)?;
    sc.plant = g.params(&base.plant)?;
    Ok(sc)
}

/// Runs the tune; returns the report text and whether the certificate has every domain
/// condition holding over a box covering its sweeps, and every certificate run converged.
pub fn run(a: &TuneArgs, command: String) -> Result<(String, bool), String> {
    let base = shipped::load(a.scenario)?;
    sweep::check_base(&base)?;
    let f_max = base.realism.f_max.ok_or_else(|| {
        format!(
            "{}: tune needs the vehicle's rotor limit, [realism] f_max (N)",
            base.file
        )
    })?;
    let motor = base.realism.motor_time_constant;
    let rf = |t: f64| base.reference.sample(t).to_array();
    let horizon = base.simulation.duration.max(1.0);
    let ref_speed = check_gains::sampled_bounds(&rf, horizon).rho1;
    let mut report = String::new();
    let _ = writeln!(
        report,
        "quadtrack tune: {} (m = {} kg, f_max = {f_max} N, motor lag {})",
        base.file,
        base.params.m(),
        motor.map_or("off".into(), |t| format!("{t} s"))
    );

    // Steps 1-3.
    // Omega_3 depends on K1, K2, gamma only: one domain check per (k1, k2, gamma).
    let mut domains: Vec<(PositionGains, Result<Domain, String>)> = Vec::new();
    let mut candidates: Vec<Candidate> = Vec::new();
    for g in grid(motor) {
        let key = (g.k1, g.k2, g.gamma);
        if !domains.iter().any(|(k, _)| *k == key) {
            let d = g
                .params(&base.params)
                .and_then(|p| domain(&base, &p, &DEFAULT_BOX, horizon));
            domains.push((key, d));
        }
        let d = &domains.iter().find(|(k, _)| *k == key).unwrap().1;
        let rejected = match d {
            Err(e) => Some(e.clone()),
            Ok(d) if !d.holds => Some(format!(
                "domain: det G1 inf {:.4} (need >= {G1_MIN_MARGIN}), (6) margin {:.3}, min Omega_3 {:.4} N (need >= {:.4})",
                d.det_g1_infimum,
                d.condition_6_margin,
                d.min_omega3,
                OMEGA3_MIN_SHARE * base.params.m() * base.params.g()
            )),
            Ok(_) => None,
        };
        candidates.push(Candidate {
            gains: g,
            slowest_time_constant: g.time_constants(ref_speed).slowest,
            sweep: None,
            rejected,
        });
    }
    let mut order: Vec<usize> = (0..candidates.len())
        .filter(|&i| candidates[i].rejected.is_none())
        .collect();
    order.sort_by(|&i, &j| {
        let (a, b) = (&candidates[i], &candidates[j]);
        a.slowest_time_constant
            .total_cmp(&b.slowest_time_constant)
            .then(b.gains.k3.total_cmp(&a.gains.k3))
            .then(b.gains.k1.total_cmp(&a.gains.k1))
    });
    let _ = writeln!(
        report,
        "  {} candidates, {} inside the law's domain; sweeping the {} with the shortest local time constants ({} runs each, seed {})",
        candidates.len(),
        order.len(),
        a.candidates.min(order.len()),
        a.candidate_runs,
        a.seed
    );

    // Step 4.
    let mut best: Option<(usize, f64, f64)> = None;
    for &i in order.iter().take(a.candidates) {
        let sc = with_gains(&base, &candidates[i].gains)?;
        let runs = sweep::run_sweep(&sc, a.scenario, a.candidate_runs, a.seed, (0, 1), a.cap);
        let f = sweep::figures(&runs);
        let sat = f.saturated_fraction.as_ref().map_or(0.0, |s| s.p99);
        let (p99, med) = f
            .time_to_converge
            .as_ref()
            .map_or((f64::INFINITY, f64::INFINITY), |t| (t.p99, t.median));
        let g = candidates[i].gains;
        let _ = writeln!(
            report,
            "    k1 {:<4} k2 {:<3} gamma {:<4} k3 {:<2} k4 {:<2}: converged {:>5.1} %, median {:>6.1} s, p99 {:>6.1} s, saturated p99 {:.4}",
            g.k1, g.k2, g.gamma, g.k3, g.k4,
            100.0 * f.converged_fraction, med, p99, sat
        );
        if f.converged_fraction < 1.0 {
            candidates[i].rejected = Some("not every selection run converged".into());
        } else if sat > a.max_saturated {
            candidates[i].rejected = Some(format!(
                "p99 saturated fraction {sat:.4} > {}",
                a.max_saturated
            ));
        } else if best.is_none_or(|(_, bp, bm)| (p99, med) < (bp, bm)) {
            best = Some((i, p99, med));
        }
        candidates[i].sweep = Some(f);
    }
    let Some((win, _, _)) = best else {
        return Err(format!(
            "{report}no candidate is admissible (every run converging, p99 saturated fraction <= {}): see the lines above",
            a.max_saturated
        ));
    };
    let gains = candidates[win].gains;

    // Step 5.
    let sc = with_gains(&base, &gains)?;
    let cert_seed = a.seed.wrapping_add(1);
    let runs = sweep::run_sweep(&sc, a.scenario, a.runs, cert_seed, (0, 1), a.cap);
    let fig = sweep::figures(&runs);
    let tc = gains.time_constants(ref_speed);
    let s1 = tuning::closing_speed(gains.k1, gains.k2, gains.gamma, 1);
    let r0 = base.reference.sample(0.0).eta1d[0];
    let floors = runs.records.iter().map(|r| {
        let e = (0..3).map(|i| (r.x0[i] - r0[i]).abs()).fold(0.0, f64::max);
        e / s1
    });
    let z0 = tuning::z0_of_roll(175.0);
    let t_flip = tuning::flip_time(gains.k3, z0);
    let caps = Caps {
        closing_speed_one_axis: s1,
        closing_speed_three_axes: tuning::closing_speed(gains.k1, gains.k2, gains.gamma, 3),
        far_error_floor: sweep::Spread::of(floors).ok_or("no certificate runs")?,
        z0_175_roll: z0,
        flip_time_175_roll: t_flip,
        flip_drop_175_roll: base.params.g() * t_flip * t_flip,
    };
    let dir = a.out;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let (base_text, _) = shipped::text(a.scenario)?;
    let sweep_dir = dir.join("sweep");
    let sweep_text = tuned_scenario(&base_text, &gains)?;
    let sweep_report = sweep::write(&sweep_dir, &runs, &sweep_text)?;
    let without = match sc.rejoin {
        None => None,
        Some(_) => {
            let mut alone = sc.clone();
            alone.rejoin = None;
            let r = sweep::run_sweep(&alone, a.scenario, a.runs, cert_seed, (0, 1), a.cap);
            let text = sweep::write(&dir.join("sweep-without-rejoin"), &r, &sweep_text)?;
            Some((sweep::figures(&r), text, r))
        }
    };
    // The box covers the envelope of every certificate sweep (with and without rejoin), and the
    // search's time every instant a certificate run flies (its last output row).
    let largest = |f: &sweep::Figures| {
        (
            f.max_position_error.as_ref().map_or(0.0, |s| s.max),
            f.max_speed.as_ref().map_or(0.0, |s| s.max),
        )
    };
    let last_row = |r: &sweep::SweepRuns| r.records.iter().map(|x| x.t_end).fold(0.0, f64::max);
    let (mut exc, mut vmax) = largest(&fig);
    let mut flown = last_row(&runs);
    if let Some((f, _, r)) = &without {
        let (e, v) = largest(f);
        (exc, vmax, flown) = (exc.max(e), vmax.max(v), flown.max(last_row(r)));
    }
    let bx = SearchBox {
        eta1e_max: DEFAULT_BOX.eta1e_max.max(exc.ceil()),
        v1_max: DEFAULT_BOX.v1_max.max(vmax.ceil()),
    };
    let cert_horizon = horizon.max(flown.ceil());
    // On the default box and horizon the winner's domain is the one steps 1-3 already searched.
    let cached = domains
        .iter()
        .find(|(k, _)| *k == (gains.k1, gains.k2, gains.gamma))
        .and_then(|(_, d)| d.as_ref().ok());
    let dom = match cached {
        Some(d) if bx == DEFAULT_BOX && cert_horizon == horizon => d.clone(),
        _ => domain(&base, &gains.params(&base.params)?, &bx, cert_horizon)?,
    };
    let p = &base.params;
    let cert = Certificate {
        command,
        scenario: base.file.clone(),
        vehicle: serde_json::json!({
            "m": p.m(), "J": p.j().as_slice(), "L": [p.l()], "Ca": [p.ca()], "g": p.g()
        }),
        rotor_limit: f_max,
        motor_time_constant: motor,
        objective: format!(
            "least p99 time to converge of {} seeded runs (seed {}), among gains inside the law's domain whose runs all converge with a p99 saturated fraction <= {}",
            a.candidate_runs, a.seed, a.max_saturated
        ),
        gains,
        domain: dom.clone(),
        envelope_covered: (exc, vmax, true),
        time_constants: tc.clone(),
        caps: caps.clone(),
        sweep: serde_json::json!({
            "runs": a.runs, "seed": cert_seed, "cap": a.cap,
            "initial_ranges": "position error U[-20,20] m per axis; |v1| U[0,5] m/s, direction uniform; q uniform on S^3; omega U[-3,3] rad/s per axis",
            "convergence_test": format!("|eta1 - eta1d| < {} m, |psi - psid| < {} rad, |omega_e| < {} rad/s at an output row (every 0.1 s)", sweep::TOL_POSITION, sweep::TOL_YAW, sweep::TOL_OMEGA_E),
            "figures": fig,
        }),
        sweep_without_rejoin: without.as_ref().map(|w| w.0.clone()),
        rejoin: sc.rejoin.map(|c| serde_json::json!({
            "engage": c.engage, "replan": c.replan, "hold": c.hold, "accel": c.accel, "min_duration": c.min_duration
        })),
        evidence: "With rotor limits and motor lag the plant is not the one of the paper's proof: the sweep is empirical evidence, not a proof (seeded starts of its envelope). The domain conditions are exact (det G1) or sampled/searched (condition (6), Omega_3 over the stated box), numerical estimates, not bounds.",
        candidates,
    };
    let json = serde_json::to_string_pretty(&cert).map_err(|e| e.to_string())?;
    quadtrack_sim::output::write_atomic(&dir.join("certificate.json"), json.as_bytes())
        .map_err(|e| e.to_string())?;
    quadtrack_sim::output::write_atomic(&dir.join("gains.toml"), gains.toml().as_bytes())
        .map_err(|e| e.to_string())?;
    quadtrack_sim::output::write_atomic(&dir.join("scenario.toml"), sweep_text.as_bytes())
        .map_err(|e| e.to_string())?;

    let _ = writeln!(report, "\n{}", gains.toml());
    let _ = writeln!(
        report,
        "certificate ({}):",
        dir.join("certificate.json").display()
    );
    let _ = writeln!(
        report,
        "  domain over eta1e in [-{b}, {b}]^3 m, |v1| <= {v} m/s, t in [0, {h}] s: det G1 >= {:.4}, (6) margin {:.3} m/s^2, min Omega_3 = {:.4} N (numerical search): {}",
        dom.det_g1_infimum,
        dom.condition_6_margin,
        dom.min_omega3,
        if dom.holds { "holds" } else { "FAILS" },
        b = bx.eta1e_max,
        v = bx.v1_max,
        h = dom.horizon
    );
    let _ = writeln!(
        report,
        "  the certificate sweeps' envelope: largest excursion {exc:.2} m, speed {vmax:.2} m/s, last row at {flown:.1} s: inside the box and the horizon"
    );
    let _ = writeln!(
        report,
        "  local time constants: position {:.3} s (x), attitude 2/k3 = {:.3} s, rate 1/k4 = {:.3} s; slowest {:.3} s",
        tc.position[0].time_constant, tc.attitude, tc.rate[0], tc.slowest
    );
    let _ = writeln!(
        report,
        "  caps: a far error closes at {s1:.3} m/s (one axis; {:.3} m/s on three); far-field time per run median {:.1} s, p99 {:.1} s; flip from a 175 deg roll {:.2} s (drop about {:.1} m)",
        caps.closing_speed_three_axes,
        caps.far_error_floor.median,
        caps.far_error_floor.p99,
        t_flip,
        caps.flip_drop_175_roll
    );
    let rejoin_note = if sc.rejoin.is_some() {
        ", rejoin reference on"
    } else {
        ""
    };
    let _ = writeln!(report, "  certificate sweep (seed {cert_seed}, rotor limits and motor lag on{rejoin_note}; empirical evidence, not a proof):");
    for l in sweep_report.lines().take(8) {
        let _ = writeln!(report, "  {l}");
    }
    if let Some((_, text, _)) = &without {
        let _ = writeln!(
            report,
            "  the same runs with the rejoin reference off (the law alone):"
        );
        for l in text.lines().take(8) {
            let _ = writeln!(report, "  {l}");
        }
    }
    let all_converged = fig.converged_fraction == 1.0
        && without
            .as_ref()
            .is_none_or(|w| w.0.converged_fraction == 1.0);
    Ok((report, dom.holds && all_converged))
}

/// The base scenario's text with its `[gains]` table replaced (comments are not kept).
fn tuned_scenario(base_toml: &str, g: &Gains) -> Result<String, String> {
    let mut v: toml::Table = base_toml.parse().map_err(|e| format!("scenario: {e}"))?;
    let gains: toml::Table = g.toml().parse().map_err(|e| format!("gains: {e}"))?;
    v.insert("gains".into(), gains["gains"].clone());
    let body = toml::to_string(&v).map_err(|e| e.to_string())?;
    Ok(format!(
        "# Written by `quadtrack tune`: the base scenario with the tuned [gains].\n{body}"
    ))
}
