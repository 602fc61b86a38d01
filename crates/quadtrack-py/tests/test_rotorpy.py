"""quadtrack.rotorpy: conventions against RotorPy's own model, the adapter's checks, the derivative
report and its corrections, and flights on RotorPy's multirotor for each of its vehicle files."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

rotorpy = pytest.importorskip("rotorpy", reason="RotorPy is not installed (.ci/python installs it)")

from rotorpy.controllers.quadrotor_control import SE3Control  # noqa: E402
from rotorpy.trajectories.circular_traj import ThreeDCircularTraj  # noqa: E402
from rotorpy.trajectories.hover_traj import HoverTraj  # noqa: E402
from rotorpy.trajectories.lissajous_traj import TwoDLissajous  # noqa: E402
from rotorpy.trajectories.minsnap import MinSnap  # noqa: E402
from rotorpy.vehicles import (  # noqa: E402
    crazyflie_params,
    crazyfliebrushless_params,
    hummingbird_params,
    px4_sihsim_quadx_params,
)
from rotorpy.vehicles.multirotor import Multirotor  # noqa: E402

import quadtrack  # noqa: E402
import quadtrack.rotorpy as qr  # noqa: E402

VEHICLES = {
    "hummingbird": hummingbird_params.quad_params,
    "crazyflie": crazyflie_params.quad_params,
    "crazyfliebrushless": crazyfliebrushless_params.quad_params,
    "px4_sihsim_quadx": px4_sihsim_quadx_params.quad_params,
    "paper (hummingbird aero)": qr.paper_vehicle(hummingbird_params.quad_params),
}


def circle():
    return ThreeDCircularTraj(center=np.array([0.0, 0.0, 1.0]), radius=np.array([1.0, 1.0, 0.3]),
                              freq=np.array([0.2, 0.2, 0.1]))


def lissajous():
    return TwoDLissajous(A=1.0, B=1.0, a=0.5, b=1.0, height=1.0)


def minsnap():
    pts = np.array([[0, 0, 1], [1.5, 0, 1.5], [1.5, 1.5, 1], [0, 1.5, 1.5], [0, 0, 1]], dtype=float)
    return MinSnap(points=pts, v_avg=0.8, verbose=False)


# ------------------------------------------------------------------------------------------
# Conventions
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", list(VEHICLES))
def test_geometry_is_rotorpys_allocation(name):
    """The geometry built from quad_params is RotorPy's own f_to_TM (up to rounding: 1e-15
    relative) and its inverse TM_to_f."""
    qp = VEHICLES[name]
    geo = qr.geometry_from_rotorpy(qp)
    veh = Multirotor(qp)
    rng = np.random.default_rng(7)
    for _ in range(20):
        f = rng.uniform(0.0, 1.0, 4) * qr.rotor_limits_from_rotorpy(qp)[1]
        thrust, tau = geo.wrench(f)
        tm = veh.f_to_TM @ f
        assert np.allclose([thrust, *tau], tm, rtol=1e-13, atol=1e-15 * np.max(np.abs(tm)))
        assert np.allclose(geo.forces(thrust, tau), veh.TM_to_f @ tm, rtol=1e-10, atol=1e-12 * np.max(f))


def test_state_and_reference_mapping():
    yaw = 0.7
    state = {"x": np.array([1.0, 2.0, 3.0]), "v": np.array([0.1, 0.2, 0.3]),
             "q": np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)]), "w": np.array([0.4, 0.5, 0.6])}
    x = qr.law_state(state)
    L = quadtrack.layout.x
    assert np.array_equal(x[L["eta1"].slice], state["x"]) and np.array_equal(x[L["omega"].slice], state["w"])
    assert np.allclose(x[L["q"].slice], [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)], rtol=0, atol=1e-16)
    # A norm drift within 1e-3 is normalised; a bad quaternion is passed on for the controller to refuse.
    state["q"] = state["q"] * (1 + 5e-4)
    assert abs(np.linalg.norm(qr.law_state(state)[L["q"].slice]) - 1) < 1e-15
    state["q"] = state["q"] * 1.1
    assert abs(np.linalg.norm(qr.law_state(state)[L["q"].slice]) - 1.1 * (1 + 5e-4)) < 1e-12
    flat = qr.PaperHelix().update(3.0)
    r = qr.law_reference(flat)
    R = quadtrack.layout.r
    assert np.array_equal(r[R["eta1d_d4"].slice], flat["x_ddddot"]) and r[R["psid"].offset] == 0.03
    del flat["yaw_ddot"]
    assert qr.law_reference(flat)[R["psid_d2"].offset] == 0.0


def test_hover_command_is_rotorpys_hover():
    """On a set point at hover the law asks each rotor for m g / 4 (RotorPy's g = 9.81)."""
    qp = VEHICLES["crazyflie"]
    c = qr.QuadtrackController(qp, 0.01, disturbance_observer=None)
    state = {"x": np.zeros(3), "v": np.zeros(3), "q": np.array([0, 0, 0, 1.0]), "w": np.zeros(3),
             "rotor_speeds": np.zeros(4)}
    flat = {k: np.zeros(3) for k in ("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot")}
    out = c.update(0.0, state, {**flat, "yaw": 0.0, "yaw_dot": 0.0, "yaw_ddot": 0.0})
    mg4 = qp["mass"] * 9.81 / 4
    assert np.allclose(out["cmd_motor_thrusts"], mg4, rtol=1e-14)
    assert np.allclose(out["cmd_motor_speeds"], np.sqrt(mg4 / qp["k_eta"]), rtol=1e-14)
    assert out["cmd_thrust"] == pytest.approx(4 * mg4, rel=1e-14) and np.allclose(out["cmd_moment"], 0, atol=1e-18)
    assert set(out) >= {"cmd_motor_speeds", "cmd_motor_thrusts", "cmd_thrust", "cmd_moment",
                        "cmd_q", "cmd_w", "cmd_v", "cmd_acc"}
    assert np.allclose(out["cmd_q"], [0, 0, 0, 1], atol=1e-15)


def test_adapter_refuses_what_it_cannot_fly():
    qp = dict(VEHICLES["hummingbird"], Ixy=1e-5)
    with pytest.raises(ValueError, match="diagonal"):
        qr.QuadtrackController(qp, 0.01)
    c = qr.QuadtrackController(VEHICLES["hummingbird"], 0.01)
    traj = qr.PaperHelix()
    st = qr.start_on(traj, c.params)
    st["rotor_speeds"] = np.zeros(4)
    c.update(0.0, st, traj.update(0.0))
    c.update(0.01, st, traj.update(0.01))
    with pytest.raises(ValueError, match="period"):
        c.update(0.03, st, traj.update(0.03))
    c.reset()
    c.update(5.0, st, traj.update(5.0))  # a new run after reset
    with pytest.raises(ValueError, match="observer_input"):
        qr.QuadtrackController(VEHICLES["hummingbird"], 0.01, observer_input="imu")
    # A non-finite measurement is the controller's fallback, not an exception.
    bad = dict(st, x=np.array([np.nan, 0.0, 0.0]))
    c.update(5.01, bad, traj.update(5.01))
    assert c.last_step.status == "fallback" and c.last_step.error_field == "eta1[0]"


def test_derivative_check_warns_on_wrong_derivatives_only():
    qp = VEHICLES["hummingbird"]
    # The circle's z jerk has the wrong sign: the jerk disagrees with the difference of the
    # acceleration, and the snap with the difference of the (wrong) jerk; one warning each.
    for traj, expect in ((circle(), ["x_dddot", "x_ddddot"]), (qr.corrected(circle()), [])):
        c = qr.QuadtrackController(qp, 0.01, check_derivatives=True)
        st = qr.start_on(traj, c.params)
        st["rotor_speeds"] = np.zeros(4)
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            for k in range(300):
                c.update(k * 0.01, st, traj.update(k * 0.01))
        msgs = [str(m.message) for m in w if issubclass(m.category, RuntimeWarning)]
        assert [m.split("'")[1] for m in msgs] == expect, msgs


# ------------------------------------------------------------------------------------------
# RotorPy's trajectories
# ------------------------------------------------------------------------------------------


def wrong(report, limit=1e-6):
    return {k: v for k, v in report.items() if v[0] > limit}


def test_derivative_report_finds_rotorpys_errors_and_corrected_fixes_them():
    """Central differences at h = 1e-4 s: their own error is h^2/6 |next derivative| < 1e-8 on
    these trajectories, so a derivative off by more than 1e-6 is wrong."""
    ms = minsnap()
    end = float(ms.t_keyframes[-1])
    cases = [
        ("circle", circle(), ["x_dddot", "x_ddddot"]),
        ("circle yaw_bool", ThreeDCircularTraj(yaw_bool=True), ["x_dddot", "x_ddddot", "yaw_ddot"]),
        ("lissajous", lissajous(), []),
        ("lissajous yaw_bool", TwoDLissajous(yaw_bool=True), ["yaw_ddot"]),
        ("minsnap, after its end", ms, ["x_ddddot"]),
    ]
    for name, traj, bad in cases:
        t0, t1 = (end + 0.5, end + 3.0) if "after" in name else (0.5, 9.5)
        assert sorted(wrong(qr.derivative_report(traj, t0, t1))) == sorted(bad), name
        assert wrong(qr.derivative_report(qr.corrected(traj), t0, t1)) == {}, name
    # Inside its duration MinSnap's derivatives are right (at the keyframes, where its piecewise
    # polynomials join, the central difference straddles two pieces: stay 1e-3 s away).
    inner = qr.derivative_report(ms, 0.05, end - 0.05, n=97)
    assert wrong(inner, 1e-5) == {}, inner
    fwd = ThreeDCircularTraj(radius=np.array([1.0, 1.0, 0.0]), yaw_traj="forward")
    assert "yaw_ddot" in wrong(qr.derivative_report(fwd, 0.5, 9.5))
    assert wrong(qr.derivative_report(qr.corrected(
        ThreeDCircularTraj(radius=np.array([1.0, 1.0, 0.0]), yaw_traj="forward")), 0.5, 9.5)) == {}


# ------------------------------------------------------------------------------------------
# Flights
# ------------------------------------------------------------------------------------------

# RotorPy's default solve_ivp tolerances (rtol 1e-3) would dominate the exact case: tight ones.
TIGHT = {"method": "DOP853", "rtol": 1e-11, "atol": 1e-12}


@pytest.mark.parametrize("name", list(VEHICLES))
def test_exact_model_flight_stays_on_the_reference(name):
    """No aerodynamics, instant motors, a trajectory with right derivatives (the corrected circle,
    1 m at 0.05 Hz), started on it: the plant is the law's model and the feedforward is exact,
    so the only error is the zero-order hold of the 100 Hz command; the position error stays
    <= 1e-4 m over 10 s (measured 8.8e-6 m on every vehicle; the hold's error grows about as the
    cube of the frequency: 8.1e-5 m at 0.1 Hz, 6e-4 m at 0.2 Hz). No aerodynamics: no drag in
    the law either (linear_drag=None)."""
    qp = VEHICLES[name]
    traj = qr.corrected(ThreeDCircularTraj(center=np.array([0.0, 0.0, 1.0]), radius=np.array([1.0, 1.0, 0.3]),
                                           freq=np.array([0.05, 0.05, 0.025])))
    c = qr.QuadtrackController(qp, 0.01, linear_drag=None)
    run = qr.fly(qp, c, traj, 10.0, 0.01, aero=False, instant_motors=True, integrator_kwargs=TIGHT)
    assert run["status"] == "complete"
    print(f"{name}: largest error {run['error'].max():.2e} m")
    assert run["error"].max() <= 1e-4


@pytest.mark.parametrize("name", list(VEHICLES))
@pytest.mark.parametrize("tname", ["circle", "lissajous", "minsnap"])
def test_flight_with_aerodynamics_and_motor_lag(name, tname):
    """RotorPy's aerodynamics and motor lag on: the run completes; its RMS error over the second
    half is printed (docs/ROTORPY.md has the table) and bounded by 3 cm, 1.5 times the largest
    measured (1.93e-2 m, the brushless Crazyflie's circle): RotorPy's integrator and the law are
    deterministic, so the margin only covers other platforms' libm."""
    qp = VEHICLES[name]
    traj = qr.corrected({"circle": circle, "lissajous": lissajous, "minsnap": minsnap}[tname]())
    run = qr.fly(qp, qr.QuadtrackController(qp, 0.01), traj, 16.0, 0.01)
    assert run["status"] == "complete"
    r = qr.rms(run, 8.0)
    print(f"{name} {tname}: RMS error over the second half {r:.2e} m")
    assert r < 3e-2


def test_rejoin_accel_is_the_scenarios_rule_at_hover():
    """0.8 min(g, 4 f_max / m - g) at hover (sup |eta1d''| = sup |zd''| = 0), f_max = k_eta
    speed_max^2: condition (6) binds on the Hummingbird (thrust-to-weight 10.2), the rotors on the
    Crazyflie (1.95). Floating-point rounding only: 1e-12 relative."""
    hb, cf = VEHICLES["hummingbird"], VEHICLES["crazyflie"]
    assert qr.rejoin_accel(hb) == pytest.approx(0.8 * qr.RP_G, rel=1e-12)
    f_max = cf["k_eta"] * cf["rotor_speed_max"] ** 2
    assert qr.rejoin_accel(cf) == pytest.approx(0.8 * (4 * f_max / cf["mass"] - qr.RP_G), rel=1e-12)
    # sup |eta1d''| of the reference comes off the rotors' share, sup |zd''| off g.
    assert qr.rejoin_accel(cf, sup_acc=1.0, margin=1.0) == pytest.approx(4 * f_max / cf["mass"] - qr.RP_G - 1.0,
                                                                         rel=1e-12)
    assert qr.rejoin_accel(hb, sup_zdd=2.0, margin=1.0) == pytest.approx(qr.RP_G - 2.0, rel=1e-12)
    with pytest.raises(ValueError, match="no feasible plan"):
        qr.rejoin_accel(cf, sup_acc=10.0)


def test_rejoin_reference_closes_a_far_start_along_its_plan():
    """The Hummingbird 10 m off a hover point, level and at rest, on the law's own model (no
    aerodynamics, instant motors, D = 0). With the rejoin reference the planner makes one plan at
    the first sample, e(tau) = e0 h0(tau / T) (e1 = 0), and the vehicle flies it: its error is
    10 h0(t / T_b) m with T_b = sqrt(H0_DD |e0| / accel) (rejoin.rs, "Feasibility": with e1 = 0 the
    bound is the peak of |e''| itself, so no shorter T is certified and the plan keeps T_b) to 1e-2 m (measured 7.9e-3 m: the 100 Hz hold
    of a reference accelerating at up to accel = 7.85 m/s^2). Without it the law closes a far
    error at its bounded speed (docs/TUNING.md, "Closing speed of a far error": with the paper's
    gains, gamma = k2, about k1 + ln(4 k2 t) / 2 <= 1.47 m/s up to T_b = 3.46 s, so at most 5.1 m of
    the 10): more than 5 m are left at T_b (measured 8.12 m). Rejoin off and never engaged (the
    circle, started on it): the flight is bit for bit the one without the option."""
    qp = VEHICLES["hummingbird"]
    hover = np.array([0.0, 0.0, 1.0])
    start = {"x": hover + [10.0, 0.0, 0.0], "v": np.zeros(3), "q": np.array([0.0, 0.0, 0.0, 1.0]),
             "w": np.zeros(3)}
    accel = qr.rejoin_accel(qp)
    t_b = max(np.sqrt(9.37197622 * 10.0 / accel), 2.0)  # H0_DD; min_duration 2 s
    h0 = np.polynomial.Polynomial([1.0, 0.0, 0.0, 0.0, 0.0, -126.0, 420.0, -540.0, 315.0, -70.0])
    runs = {}
    for name, rejoin in (("plain", None), ("rejoin", {"accel": accel})):
        c = qr.QuadtrackController(qp, 0.01, linear_drag=None, rejoin=rejoin)
        run = qr.fly(qp, c, HoverTraj(x0=hover), 6.0, 0.01, initial_state=start, aero=False,
                     instant_motors=True, integrator_kwargs=TIGHT)
        assert run["status"] == "complete"
        runs[name] = (run, c.rejoin_plans)
    (plain, n_plain), (rj, n_rj) = runs["plain"], runs["rejoin"]
    assert n_plain == 0 and n_rj == 1
    plan = 10.0 * h0(np.clip(rj["t"] / t_b, 0.0, 1.0))
    print(f"rejoin: largest |error - plan| {np.max(np.abs(rj['error'] - plan)):.2e} m; "
          f"plain: error at T_b {np.interp(t_b, plain['t'], plain['error']):.3g} m")
    assert np.max(np.abs(rj["error"] - plan)) <= 1e-2
    assert np.interp(t_b, plain["t"], plain["error"]) > 5.0
    # Never engaged: identical to the controller without the option.
    traj = qr.corrected(circle())
    a = qr.fly(qp, qr.QuadtrackController(qp, 0.01), traj, 3.0, 0.01)
    c = qr.QuadtrackController(qp, 0.01, rejoin={"accel": accel})
    b = qr.fly(qp, c, traj, 3.0, 0.01)
    assert c.rejoin_plans == 0
    assert np.array_equal(a["x"], b["x"]) and np.array_equal(a["rotor_speeds"], b["rotor_speeds"])


def test_se3control_flies_through_fly():
    """The comparison's baseline runs through the same loop."""
    qp = VEHICLES["hummingbird"]
    run = qr.fly(qp, SE3Control(qp), qr.corrected(circle()), 5.0, 0.01)
    assert run["status"] == "complete" and qr.rms(run, 2.5) < 0.2
