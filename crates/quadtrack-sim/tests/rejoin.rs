//! `[rejoin]` in closed loop with the generated law: from a large error the rejoin reference
//! brings the vehicle onto the user's reference much sooner than the law alone; the loader's
//! checks of the settings.

mod common;
use common::{edit, parse, BASE};
use quadtrack_sim::{generated, run_until, ReferenceTrajectory};

/// BASE with tuned gains, a 3 N rotor limit and 20 ms motor lag, a 30 m start error (upright,
/// at rest), 60 s, zoh-free continuous control on RK4 1 ms, rows every 0.1 s.
fn far_start(rejoin: &str) -> String {
    let s = edit(BASE, "K1 = [0.5, 0.5, 0.5]", "K1 = 0.8");
    let s = edit(&s, "K2 = [0.5, 0.5, 0.5]", "K2 = 2.0");
    let s = edit(&s, "k3 = 5.0", "k3 = 10.0");
    let s = edit(&s, "K4 = [10.0, 10.0, 10.0]", "K4 = 20.0");
    let s = edit(&s, "gamma = 0.5", "gamma = 1.0");
    let s = edit(&s, "eta1 = [0.0, 0.0, 2.0]", "eta1 = [20.0, -20.0, 12.0]");
    let s = edit(&s, "duration = 1.0", "duration = 60.0");
    let s = edit(&s, "output_interval = 0.01", "output_interval = 0.1");
    format!("{s}\n[realism]\nf_max = 3.0\nmotor_time_constant = 0.02\n{rejoin}")
}

/// First row time from which |eta1 - eta1d| (the user's hover point) stays below 1e-3 m, and the
/// plans made.
fn time_to_converge(src: &str) -> (Option<f64>, Option<u32>) {
    let sc = parse(src);
    let user = sc.reference.clone();
    let mut first: Option<f64> = None;
    let mut stop = |row: &quadtrack_sim::Row| {
        let d = user.sample(row.t).eta1d[0];
        let e = ((row.x.eta1 - d).norm() < 1e-3).then_some(row.t);
        first = match (first, e) {
            (None, Some(t)) => Some(t),
            (f, Some(_)) => f,
            (_, None) => None,
        };
        false
    };
    let run = run_until(&sc, &sc.reference, &generated::factory, &mut stop).unwrap();
    assert!(run.error.is_none(), "{:?}", run.error);
    (first, run.result.summary.rejoin_plans)
}

#[test]
fn from_30_m_off_the_rejoin_reference_converges_in_a_fraction_of_the_time() {
    let (without, plans) = time_to_converge(&far_start(""));
    assert_eq!(plans, None);
    let (with, plans) = time_to_converge(&far_start("[rejoin]\n"));
    let (without, with) = (
        without.expect("converges without"),
        with.expect("converges with"),
    );
    // Measured: 26.6 s without (a far error closes at about 1 m/s per axis, docs/TUNING.md),
    // 8.2 s with one plan (accel = 0.8 min(g, 4 f_max / m - g) = 7.85 m/s^2 gives
    // T = sqrt(H0_DD 30 m / accel) = 6.0 s from rest, and the law settles behind it).
    assert!(without > 20.0, "{without}");
    assert!(with < 0.4 * without, "{with} vs {without}");
    assert_eq!(plans, Some(1));
}

#[test]
fn rejoin_settings_are_checked_with_the_field_named() {
    let e =
        quadtrack_sim::Scenario::from_toml_str(&far_start("[rejoin]\naccel = 20.0\n"), "x.toml")
            .unwrap_err()
            .to_string();
    assert!(
        e.contains("rejoin.accel") && e.contains("not below the feasible bound 9.81"),
        "{e}"
    );
    let e = quadtrack_sim::Scenario::from_toml_str(
        &far_start("[rejoin]\nengage = 3.0\nreplan = 2.0\n"),
        "x.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("rejoin.replan: must be >= rejoin.engage = 3"),
        "{e}"
    );
    // No rotor limit: accel has no default.
    let no_limit = format!("{BASE}\n[rejoin]\n");
    let e = quadtrack_sim::Scenario::from_toml_str(&no_limit, "x.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("rejoin.accel: required when realism.f_max is not given"),
        "{e}"
    );
}
