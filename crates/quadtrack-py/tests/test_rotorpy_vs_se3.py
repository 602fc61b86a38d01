"""examples/rotorpy_vs_se3.py: its measures (time to recover, status), its reading of a scenario's
[gains] table, and its domain check against the law's conditions."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rotorpy", reason="RotorPy is not installed (.ci/python installs it)")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))

import rotorpy_vs_se3 as vs  # noqa: E402


def run_of(err, status="complete", dt=0.01):
    err = np.asarray(err, dtype=float)
    return {"t": dt * np.arange(len(err)), "error": err, "saturated": 0.25, "status": status}


def test_time_to_recover_is_the_first_time_after_which_the_error_stays_below_the_tolerance():
    # exp(-t) >= 0.1 up to t = ln 10 = 2.3026 s: the last sample at or above is k = 230, so the
    # error stays below from sample 231 on, t = 2.31 s (the samples' spacing, not a fit).
    t = 0.01 * np.arange(1001)
    m = vs.metrics(run_of(np.exp(-t)), tol=0.1)
    assert m["recover"] == pytest.approx(2.31, abs=1e-12)
    assert m["excursion"] == 1.0 and m["final"] == pytest.approx(math.exp(-10.0), rel=1e-12)
    assert m["rms"] == pytest.approx(math.sqrt(np.mean(np.exp(-2 * t))), rel=1e-12)
    assert m["finished"] and m["saturated"] == 0.25
    # A dip below the tolerance that does not last is not a recovery.
    m = vs.metrics(run_of([0.5, 0.05, 0.2, 0.05, 0.01]), tol=0.1)
    assert m["recover"] == pytest.approx(0.03, abs=1e-12)
    # Never above: recovered from the start; ending above, or diverged: never.
    assert vs.metrics(run_of([0.01, 0.02]), tol=0.1)["recover"] == 0.0
    assert math.isnan(vs.metrics(run_of([0.01, 0.2]), tol=0.1)["recover"])
    m = vs.metrics(run_of([0.01, 0.02, 60.0], status="diverged"), tol=0.1)
    assert math.isnan(m["recover"]) and not m["finished"]
    assert not vs.metrics(run_of([0.01, float("nan")]), tol=0.1)["finished"]


def test_gains_are_read_from_a_scenarios_gains_table(tmp_path):
    f = tmp_path / "tuned.toml"
    f.write_text('name = "x"\n[vehicle]\nm = 1.0\n[gains]\nK1 = 0.8\nK2 = [1.0, 1.0, 1.2]\nk3 = 10\nK4 = 20.0\ngamma = 0.5\n')
    assert vs.read_gains(str(f))[0] == {"K1": [0.8] * 3, "K2": [1.0, 1.0, 1.2], "k3": 10.0, "K4": [20.0] * 3,
                                     "gamma": 0.5}
    assert vs.read_gains(str(f))[1] == (5.0, 20.0)
    f.write_text("[gains]\nK1 = 0.8\n[observers]\nKd1 = 10\nKd2 = [40, 40, 50]\n")
    assert vs.read_gains(str(f)) == ({"K1": [0.8] * 3}, (10.0, [40.0, 40.0, 50.0]))
    f.write_text("[gains]\nK1 = 0.8\n[observers]\nKd1 = 10\n")
    with pytest.raises(SystemExit, match="both Kd1 and Kd2"):
        vs.read_gains(str(f))
    f.write_text("[gains]\nK1 = 0.8\nKd1 = 5\n")
    with pytest.raises(SystemExit, match="Kd1"):
        vs.read_gains(str(f))
    f.write_text("[gains]\nK2 = [1.0, 1.0]\n")
    with pytest.raises(SystemExit, match="gains.K2: expected one number or 3 numbers"):
        vs.read_gains(str(f))
    f.write_text("[vehicle]\nm = 1.0\n")
    with pytest.raises(SystemExit, match=r"no \[gains\] table"):
        vs.read_gains(str(f))


def test_domain_check_agrees_with_check_gains_on_known_gains():
    """K1 = K2 = 1, k3 = 10, K4 = 20 (gamma 0.5) pass `quadtrack check-gains`; Omega_3 > 0 fails
    at (K1, K2, gamma) = (1, 2, 0.5) (both measured by check-gains' search, issue 20)."""
    qp = vs.vehicle("hummingbird")
    checks = [vs.trajectory("circle"), vs.hover()]
    ok, what = vs.check_domain(qp, vs.isotropic(vs.KNOWN_GOOD), checks, 15.0)
    assert ok, what
    bad = vs.isotropic({**vs.KNOWN_GOOD, "K2": 2.0})
    ok, what = vs.check_domain(qp, bad, checks, 15.0)
    assert not ok and "Omega_3" in what


def test_upset_rows_name_the_rejoin_plans():
    """A run of the law behind the rejoin reference says how many plans it made; other runs do not."""
    m = vs.metrics(run_of([0.5, 0.05, 0.01]), tol=0.1)
    assert vs.row_of(vs.TUNED, "roll", [{**m, "plans": None}]).endswith("| 25.0 % | finished |")
    assert vs.row_of(vs.REJOIN, "roll", [{**m, "plans": 2}]).endswith("| 25.0 % | finished (2 plans) |")
    assert vs.row_of(vs.REJOIN, "roll", [{**m, "plans": 1}]).endswith("finished (1 plan) |")
    # The rejoin controller's accel is the scenarios' rule at hover (quadtrack.rotorpy.rejoin_accel).
    qp = vs.vehicle("crazyflie")
    c = vs.upset_controllers(qp, 0.01, vs.isotropic(vs.KNOWN_GOOD), vs.DEFAULT_OBSERVER)[vs.REJOIN]()
    assert c.rejoin == {"accel": vs.qr.rejoin_accel(qp)} and c.rejoin_plans == 0
