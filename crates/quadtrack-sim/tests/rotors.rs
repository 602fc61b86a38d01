//! `[rotors]`: the vehicle's own rotor geometry in a scenario. Without saturation or motor lag the
//! applied thrust and moment are the law's, whatever the geometry (the same run bit for bit); with
//! them the rotor forces are the geometry's; the paper's '+' written as a geometry is today's run
//! to rounding; a bad geometry is refused naming `rotors`.

mod common;

use common::*;
use quadtrack_sim::{generated, sim, Scenario, SimError, SimResult};

fn realism_src(seconds: f64) -> String {
    let src = std::fs::read_to_string(scenarios_dir().join("realism.toml")).unwrap();
    edit(&src, "duration = 60.0", &format!("duration = {seconds}"))
}

/// RotorPy 3.0.0's hummingbird (rotorpy/vehicles/hummingbird_params.py): rotors r1..r4 at
/// 0.17 m (front left, front right, rear right, rear left), rotor_directions [1, -1, 1, -1],
/// k_m / k_eta = 1.36e-7 / 5.57e-6.
const X_ROTORS: &str = "\n[rotors]\npositions = [[0.1202081528, 0.1202081528], [0.1202081528, -0.1202081528], [-0.1202081528, -0.1202081528], [-0.1202081528, 0.1202081528]]\nspins = [1, -1, 1, -1]\nratio = 0.024416517055655\n";

/// The paper's '+' with the scenario's L = 0.25 and Ca = 0.05 (ERRATA 10).
const PLUS_ROTORS: &str = "\n[rotors]\npositions = [[0.25, 0.0], [0.0, -0.25], [-0.25, 0.0], [0.0, 0.25]]\nspins = [-1, 1, -1, 1]\nratio = 0.05\n";

fn run(src: &str) -> SimResult {
    sim::run(&parse(src), &generated::factory, None).unwrap()
}

#[test]
fn without_saturation_or_motor_lag_the_geometry_does_not_change_the_flight() {
    // The zoh scenario: the deployable controller, no rotor limits, no motor lag: the applied
    // thrust and moment are the law's (only the reported rotor forces differ).
    let src = std::fs::read_to_string(scenarios_dir().join("zoh.toml")).unwrap();
    let (a, b) = (run(&src), run(&format!("{src}{X_ROTORS}")));
    assert_eq!(a.rows.len(), b.rows.len());
    for (ra, rb) in a.rows.iter().zip(&b.rows) {
        assert_eq!(ra.x, rb.x, "t = {}", ra.t);
        assert_eq!((ra.f, ra.tau), (rb.f, rb.tau));
    }
    let last = b.rows.last().unwrap();
    // The X rotor forces of the applied wrench: f = sum f_i.
    let sum: f64 = last.rotors.iter().sum();
    assert!((sum - last.f).abs() <= 1e-12 * last.f);
    assert_ne!(a.rows.last().unwrap().rotors, last.rotors);
}

#[test]
fn with_saturation_and_motor_lag_the_rotors_are_the_geometrys() {
    let src = realism_src(3.0);
    let plus = run(&src);
    // The '+' written out as a geometry: the matrix inverse instead of (66), equal to rounding,
    // amplified over 3 s of closed loop with motor lag: 1e-9 m.
    let plus_g = run(&format!("{src}{PLUS_ROTORS}"));
    let (pa, pb) = (plus.rows.last().unwrap(), plus_g.rows.last().unwrap());
    assert!(diff13(&pa.x, &pb.x) < 1e-9, "{}", diff13(&pa.x, &pb.x));
    // The X vehicle: its applied thrust and moment are the forward map of its rotor forces
    // (the motor states), f = sum f_i, tau3 = c sum s_i f_i, and it flies (tracks to 0.5 m).
    let x = run(&format!("{src}{X_ROTORS}"));
    let c = 0.024416517055655;
    for row in &x.rows {
        let fi = row.rotors;
        let f: f64 = fi.iter().sum();
        let t3 = c * (fi[0] - fi[1] + fi[2] - fi[3]);
        assert!(
            (row.f - f).abs() <= 1e-12 * f.abs().max(1.0),
            "t = {}",
            row.t
        );
        assert!(
            (row.tau[2] - t3).abs() <= 1e-12 * f.abs().max(1.0),
            "t = {}",
            row.t
        );
    }
    let last = x.rows.last().unwrap();
    assert!(
        quadtrack_sim::math::norm(&last.e_pos) < 0.5,
        "{:?}",
        last.e_pos
    );
    // The same wrench from other rotor forces: unsaturated, the flights agree to rounding (the
    // motor lag is linear in the rotor forces), so the rotor forces are what must part.
    let parted = x
        .rows
        .iter()
        .zip(&plus.rows)
        .map(|(a, b)| {
            (0..4)
                .map(|i| (a.rotors[i] - b.rotors[i]).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    assert!(parted > 1e-3, "{parted}");
}

#[test]
fn a_bad_geometry_is_refused_naming_rotors() {
    let src = format!(
        "{}{}",
        realism_src(1.0),
        X_ROTORS.replace("spins = [1, -1, 1, -1]", "spins = [1, -1, 0.5, -1]")
    );
    match Scenario::from_toml_str(&src, "scenarios/x.toml") {
        Err(SimError::Scenario(e)) => {
            assert_eq!(e.field, "rotors");
            assert!(e.message.contains("rotor 3 spin = 0.5"), "{}", e.message);
        }
        other => panic!("not refused: {other:?}"),
    }
}
