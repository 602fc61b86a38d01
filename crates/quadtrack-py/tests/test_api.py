"""The Python API against the Rust API and CasADi's golden values, and every bad input.

Tolerances: the Python layer adds no arithmetic of its own (it copies float64 values in and out
of the Rust step), so against the Rust API (the `quadtrack eval` command, whose JSON floats
round-trip) the outputs must agree bit for bit; against CasADi's golden values the generated
code's own bound applies, 1e-12 relative (|a - b|_inf / max(|b|_inf, 1), as tests/golden.rs).
"""

from __future__ import annotations

import copy
import json
import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import quadtrack
from quadtrack import layout

ROOT = Path(__file__).resolve().parents[3]
GOLDEN = ROOT / "generated" / "golden" / "golden.json"


@pytest.fixture(scope="module")
def golden():
    return json.loads(GOLDEN.read_text())


def rel_inf(a, b) -> float:
    a, b = np.atleast_1d(np.asarray(a, float)), np.atleast_1d(np.asarray(b, float))
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1.0))


def inputs(pt):
    i = pt["inputs"]
    return (np.array(i["x"]), np.array(i["r"]), np.array(i["p"]), np.array(i["F_d_hat"]))


def hover_point():
    x = np.zeros(layout.x.size)
    x[layout.x["q"].slice] = [1.0, 0.0, 0.0, 0.0]
    return x, np.zeros(layout.r.size)


# ------------------------------------------------------------------------------------------
# layout and Params
# ------------------------------------------------------------------------------------------


def test_layout_is_the_generated_one():
    assert [layout.INPUTS[n].size for n in ("x", "r", "p", "F_d_hat")] == [13, 18, 21, 3]
    assert layout.x.names == ("eta1", "v1", "q", "omega")
    assert layout.x["q"].slice == slice(6, 10)
    k1 = layout.p["K1"]
    assert (k1.size, k1.unit, k1.paper, k1.min, k1.min_inclusive) == (3, "m/s", (0.5,) * 3, 0.0, False)
    assert layout.p["D"].default == 0.0 and layout.p["D"].min_inclusive
    assert "(21)" in k1.doc
    # Slots cover each input without gaps.
    for inp in layout.INPUTS.values():
        assert sum(s.size for s in inp) == inp.size
        assert [s.offset for s in inp] == list(np.cumsum([0] + [s.size for s in inp][:-1]))
    assert sum(n for _, n in layout.OUTPUTS) == 44 and layout.OUTPUTS[0] == ("Omega", 3)
    assert not layout.p["m"].admits(0.0) and layout.p["m"].admits(0.5)
    assert not layout.p["D"].admits(float("nan")) and layout.p["D"].admits(0.0)


def test_params_by_slot_name():
    p = quadtrack.Params.paper()
    paper = np.concatenate([np.asarray(s.paper) for s in layout.p])
    assert np.array_equal(p.to_array(), paper)
    p["K1"] = 0.8
    p.set("J", [1e-3, 2e-3, 3e-3])
    assert np.array_equal(p["K1"], [0.8] * 3) and np.array_equal(p.get("J"), [1e-3, 2e-3, 3e-3])
    q = quadtrack.Params.paper().with_(K1=0.8, J=[1e-3, 2e-3, 3e-3])
    assert q == p and q != quadtrack.Params.paper()
    assert quadtrack.Params.from_array(p.to_array()) == p
    assert copy.deepcopy(p) == p


@pytest.mark.parametrize(
    "name, value, exc, words",
    [
        ("K9", 1.0, KeyError, ["K9", "K1"]),
        ("K1", [1.0, 2.0], ValueError, ["K1", "3"]),
        ("K1", -1.0, ValueError, ["K1[0]", "(0, inf)"]),
        ("m", 0.0, ValueError, ["m", "(0, inf)"]),
        ("J", [1.0, float("nan"), 1.0], ValueError, ["J[1]"]),
        ("D", float("inf"), ValueError, ["D[0]"]),
        ("K1", "fast", TypeError, ["K1"]),
    ],
)
def test_params_refuse_bad_values_naming_the_slot(name, value, exc, words):
    p = quadtrack.Params.paper()
    before = p.to_array()
    with pytest.raises(exc) as e:
        p[name] = value
    assert all(w in str(e.value) for w in words), str(e.value)
    assert np.array_equal(p.to_array(), before)  # nothing changed


def test_params_from_array_refuses_bad_vectors():
    with pytest.raises(ValueError, match=r"shape \(21,\)"):
        quadtrack.Params.from_array(np.zeros(20))
    bad = quadtrack.Params.paper().to_array()
    bad[layout.p["k3"].offset] = 0.0
    with pytest.raises(ValueError, match="k3"):
        quadtrack.Params.from_array(bad)
    with pytest.raises(TypeError, match="float64"):
        quadtrack.Params.from_array(np.zeros(21, dtype=np.int64))
    with pytest.raises(ValueError, match="m"):
        quadtrack.Params.defaults().validate()


# ------------------------------------------------------------------------------------------
# evaluate
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("variant", ["exact", "paper"])
def test_evaluate_reproduces_casadi_golden_values(golden, variant):
    worst = 0.0
    for pt in golden["points"]:
        x, r, p, fd = inputs(pt)
        out = quadtrack.evaluate(x, r, quadtrack.Params.from_array(p), fd, variant=variant)
        gold = pt["outputs"][f"{variant}/step"]
        assert set(gold) == set(out)
        for name, want in gold.items():
            e = rel_inf(out[name], want)
            assert e <= 1e-12, f"point {pt['id']} {name}: {e:e}"
            worst = max(worst, e)
    print(f"evaluate ({variant}) against CasADi, 300 golden points: worst {worst:.1e}")


def cli() -> Path | None:
    env = os.environ.get("QUADTRACK_CLI")
    if env:
        assert Path(env).is_file(), f"QUADTRACK_CLI={env} does not exist"
        return Path(env)
    for c in (ROOT / "target" / "release" / "quadtrack", ROOT / "target" / "debug" / "quadtrack"):
        if c.is_file():
            return c
    return None


@pytest.mark.parametrize("variant", ["exact", "paper"])
def test_evaluate_is_the_rust_api_bit_for_bit(golden, variant, tmp_path):
    """Against `quadtrack eval` (the Rust API through its JSON command; floats round-trip)."""
    exe = cli()
    if exe is None:
        pytest.skip("no quadtrack CLI built (set QUADTRACK_CLI; .ci/run does)")
    by_set: dict = {}
    for pt in golden["points"]:
        by_set.setdefault(pt["param_set"], []).append(pt)
    n = 0
    for set_name, pts in by_set.items():
        p = np.array(pts[0]["inputs"]["p"])
        params = {s.name: list(p[s.slice]) if s.size > 1 else p[s.offset] for s in layout.p}
        doc = {"params": params, "points": []}
        for pt in pts:
            x, r, _, fd = inputs(pt)
            ins = {}
            for inp, v in ((layout.x, x), (layout.r, r), (layout.F_d_hat, fd)):
                for s in inp:
                    ins[s.name] = list(v[s.slice]) if s.size > 1 else v[s.offset]
            doc["points"].append({"id": pt["id"], "inputs": ins})
        src = tmp_path / f"{set_name}.json"
        src.write_text(json.dumps(doc))
        res = subprocess.run(
            [str(exe), "eval", "--input", str(src), "--variant", variant],
            check=True, capture_output=True, text=True,
        )
        rust = {q["id"]: q["outputs"] for q in json.loads(res.stdout)["points"]}
        X = np.array([inputs(pt)[0] for pt in pts])
        R = np.array([inputs(pt)[1] for pt in pts])
        F = np.array([inputs(pt)[3] for pt in pts])
        out = quadtrack.evaluate(X, R, quadtrack.Params.from_array(p), F, variant=variant)
        for k, pt in enumerate(pts):
            for name, want in rust[pt["id"]].items():
                got = np.atleast_1d(out[name][k])
                assert np.array_equal(got.view(np.uint64), np.atleast_1d(np.array(want, float)).view(np.uint64)), (
                    f"point {pt['id']} {name}: {got} != {want}"
                )
                n += 1
    assert n >= 300 * 16


def test_batch_equals_point_by_point(golden):
    pts = [pt for pt in golden["points"] if pt["param_set"] == "heavy"]
    X = np.array([inputs(pt)[0] for pt in pts])
    R = np.array([inputs(pt)[1] for pt in pts])
    F = np.array([inputs(pt)[3] for pt in pts])
    params = quadtrack.Params.from_array(np.array(pts[0]["inputs"]["p"]))
    for precision in ("f64", "f32"):
        batch = quadtrack.evaluate(X, R, params, F, precision=precision)
        for k in range(len(pts)):
            one = quadtrack.evaluate(X[k], R[k], params, F[k], precision=precision)
            for name, v in one.items():
                assert np.array_equal(batch[name][k], v), (k, name)
    # Shapes: one point gives floats and 1-D arrays, a batch n rows.
    assert isinstance(one["f"], float) and one["tau"].shape == (3,)
    assert batch["f"].shape == (len(pts),) and batch["tau"].shape == (len(pts), 3)
    # A one-row input is used for every point of a batch; F_d_hat defaults to zero.
    b = quadtrack.evaluate(X, R[0], params)
    assert np.array_equal(b["eta1e"][:, 0], X[:, 0] - R[0, 0])


def test_evaluate_reads_non_contiguous_arrays(golden):
    pts = golden["points"][:40:2]
    X = np.array([inputs(pt)[0] for pt in pts])
    R = np.array([inputs(pt)[1] for pt in pts])
    params = quadtrack.Params.from_array(np.array(pts[0]["inputs"]["p"]))
    wide = np.zeros((len(pts), 2 * layout.x.size))
    wide[:, ::2] = X
    assert not wide[:, ::2].flags.c_contiguous
    Xf = np.asfortranarray(X)
    a = quadtrack.evaluate(X, R, params)
    for other in (wide[:, ::2], Xf, X[::-1][::-1]):
        b = quadtrack.evaluate(other, R, params)
        assert all(np.array_equal(a[k], b[k]) for k in a)


def test_evaluate_in_f32_is_close_to_f64():
    x, r = hover_point()
    x[0] = 1.0
    a = quadtrack.evaluate(x, r, quadtrack.Params.paper())
    b = quadtrack.evaluate(x, r, quadtrack.Params.paper(), precision="f32")
    # f32 rounding (2^-24 = 6e-8) through the law's condition numbers (docs/F32.md): 1e-4.
    assert rel_inf(b["tau"], a["tau"]) < 1e-4 and a["f"] != b["f"]


@pytest.mark.parametrize(
    "edit, field",
    [
        (lambda x, r, f: x.__setitem__(0, np.nan), "eta1[0]"),
        (lambda x, r, f: x.__setitem__(11, np.inf), "omega[1]"),
        (lambda x, r, f: r.__setitem__(7, -np.inf), "eta1d_d2[1]"),
        (lambda x, r, f: f.__setitem__(2, np.nan), "F_d_hat[2]"),
        (lambda x, r, f: x.__setitem__(6, 1.1), "q"),
        (lambda x, r, f: r.__setitem__(8, -30.0), "Omega_3"),
    ],
)
def test_bad_point_raises_naming_index_and_field(edit, field):
    x, r = hover_point()
    n = 5
    X, R, F = np.tile(x, (n, 1)), np.tile(r, (n, 1)), np.zeros((n, 3))
    # The Omega_3 case: a reference falling at 3 g (breaking (6)) asks for downward thrust.
    edit(X[3], R[3], F[3])
    with pytest.raises(quadtrack.PointError) as e:
        quadtrack.evaluate(X, R, quadtrack.Params.paper(), F)
    assert isinstance(e.value, ValueError)
    assert (e.value.index, e.value.field) == (3, field), str(e.value)
    assert str(e.value).startswith(f"point 3: {field}")
    with pytest.raises(quadtrack.PointError) as e:
        quadtrack.evaluate(X[3], R[3], quadtrack.Params.paper(), F[3])
    assert (e.value.index, e.value.field) == (None, field)


@pytest.mark.parametrize(
    "args, exc, words",
    [
        ((np.zeros(12), np.zeros(18)), ValueError, ["x", "(13,)"]),
        ((np.zeros((2, 13)), np.zeros((3, 18))), ValueError, ["batch sizes differ"]),
        ((np.zeros((2, 2, 13)), np.zeros(18)), ValueError, ["x"]),
        ((np.zeros(13, dtype=np.float32), np.zeros(18)), TypeError, ["x", "float64", "float32"]),
        ((np.zeros(13, dtype=np.int64), np.zeros(18)), TypeError, ["x", "float64"]),
        ((np.zeros(13), "r"), TypeError, ["r"]),
        ((np.zeros(13), np.zeros(18, dtype=complex)), TypeError, ["r"]),
    ],
)
def test_evaluate_refuses_bad_arrays(args, exc, words):
    with pytest.raises(exc) as e:
        quadtrack.evaluate(*args, quadtrack.Params.paper())
    assert all(w in str(e.value) for w in words), str(e.value)


def test_evaluate_refuses_bad_options():
    x, r = hover_point()
    with pytest.raises(ValueError, match="variant"):
        quadtrack.evaluate(x, r, quadtrack.Params.paper(), variant="literal")
    with pytest.raises(ValueError, match="precision"):
        quadtrack.evaluate(x, r, quadtrack.Params.paper(), precision="f16")
    with pytest.raises(ValueError, match="m"):
        quadtrack.evaluate(x, r, quadtrack.Params.defaults())
    assert quadtrack.evaluate(list(x), list(r), quadtrack.Params.paper())["f"] == pytest.approx(0.5 * 9.81, rel=1e-15)


# ------------------------------------------------------------------------------------------
# FlightController
# ------------------------------------------------------------------------------------------


def test_flight_controller_hovers_and_matches_evaluate(golden):
    """Without observers and limits the controller's command is the law's (bit for bit)."""
    for pt in golden["points"][:60]:
        x, r, p, fd = inputs(pt)
        if np.any(fd):
            continue
        params = quadtrack.Params.from_array(p)
        fc = quadtrack.FlightController(params, 0.01, rotor_limits=(-1e6, np.inf))
        s = fc.step(x, r)
        out = quadtrack.evaluate(x, r, params)
        assert s.status == "ok" and s.ok and s.error is None
        assert s.f == out["f"] and np.array_equal(s.tau, out["tau"])
        assert np.array_equal(s.rotors, out["rotors"]) and np.array_equal(s.law_rotors, out["rotors"])


def test_flight_controller_saturates_and_falls_back():
    x, r = hover_point()
    params = quadtrack.Params.paper()
    fc = quadtrack.FlightController(params, 0.01, rotor_limits=(0.0, 1.0), fallback="level_hover")
    s = fc.step(x, r)  # hover needs m g / 4 = 1.226 N per rotor
    assert s.status == "saturated" and np.array_equal(s.rotors, [1.0] * 4) and s.f == 4.0
    assert np.allclose(s.law_rotors, 0.5 * 9.81 / 4, rtol=1e-15)
    fc = quadtrack.FlightController(params, 0.01)
    good = fc.step(x, r)
    for bad, field in (
        (lambda v: v.__setitem__(0, np.nan), "eta1[0]"),
        (lambda v: v.__setitem__(12, np.inf), "omega[2]"),
        (lambda v: v.__setitem__(6, 0.5), "q"),
    ):
        xb = x.copy()
        bad(xb)
        s = fc.step(xb, r)
        assert (s.status, s.error_field, s.ok) == ("fallback", field, False), s
        assert s.f == good.f and np.array_equal(s.rotors, good.rotors)  # held last command
        assert fc.step(x, r).status == "ok"  # still usable
    rb = r.copy()
    rb[15] = np.nan
    assert fc.step(x, rb).error_field == "psid[0]"


def test_flight_controller_refuses_wrong_shape_and_dtype_only():
    x, r = hover_point()
    fc = quadtrack.FlightController(quadtrack.Params.paper(), 0.01)
    for args, exc in (
        ((x[:12], r), ValueError),
        ((x, r[:, None]), ValueError),
        ((x.astype(np.float32), r), TypeError),
        ((list(x), r), TypeError),
        ((x, r.astype(np.int32)), TypeError),
    ):
        with pytest.raises(exc):
            fc.step(*args)
    assert fc.step(x, r).status == "ok"
    assert fc.step(np.repeat(x, 2)[::2], r).status == "ok"  # strided
    f32 = quadtrack.FlightController(quadtrack.Params.paper(), 0.01, precision="f32")
    with pytest.raises(TypeError, match="float32"):
        f32.step(x, r)
    s = f32.step(x.astype(np.float32), r.astype(np.float32))
    assert s.status == "ok" and f32.precision == "f32"
    assert s.f == pytest.approx(0.5 * 9.81, rel=1e-6)


@pytest.mark.parametrize(
    "kw, words",
    [
        ({"period": 0.0}, ["period"]),
        ({"period": float("nan")}, ["period"]),
        ({"velocity_observer": (1.0, -2.0)}, ["K02"]),
        ({"disturbance_observer": ([1.0, 0.0, 1.0], 20.0)}, ["Kd1"]),
        ({"disturbance_observer": (1.0, [1.0, 2.0])}, ["Kd2", "three"]),
        ({"rotor_limits": (2.0, 1.0)}, ["rotor_limits"]),
        ({"fallback": "land"}, ["fallback"]),
        ({"variant": "x"}, ["variant"]),
        ({"initial_velocity_estimate": [0.0, np.nan, 0.0]}, ["initial_velocity_estimate"]),
    ],
)
def test_flight_controller_refuses_bad_options(kw, words):
    args = {"period": 0.01, **kw}
    with pytest.raises(ValueError) as e:
        quadtrack.FlightController(quadtrack.Params.paper(), **args)
    assert all(w in str(e.value) for w in words), str(e.value)


def test_observers_estimate_a_constant_force_and_reset():
    """Disturbance observer (75) with a constant force F_d on a point mass whose thrust is
    vertical (the measured attitude stays level): the estimate converges (rate Kd1 = 5/s; after
    20 s the transient is e^-100) to F_d up to the bias of the zero-order hold: the held velocity
    lags a velocity ramping at F_d/m by h/2, so the estimate is off by Kd1 h / 2 |F_d| = 2.5e-4
    |F_d| in x and y (the ramping axes) and not at all in z (constant velocity there)."""
    params = quadtrack.Params.paper()
    h, kd1 = 1e-3, 5.0
    fc = quadtrack.FlightController(params, h, disturbance_observer=(kd1, 20.0), compensate_force=True)
    m, g = 0.5, 9.81
    fd = np.array([0.1, -0.05, 0.2])
    x, r = hover_point()
    v, pos = np.zeros(3), np.zeros(3)
    e3 = np.array([0.0, 0.0, 1.0])
    for _ in range(20000):
        x[0:3], x[3:6] = pos, v
        s = fc.step(x, r)
        acc = -g * e3 + (s.f * e3 + fd) / m
        pos, v = pos + h * v + 0.5 * h * h * acc, v + h * acc
    err = s.f_d_hat - fd
    assert np.allclose(err[:2], kd1 * h / 2 * fd[:2], rtol=1e-2), err
    assert abs(err[2]) < 1e-6, err  # z: no ramp, only the vertical loop's small transient
    fc.reset()
    s = fc.step(x, r)  # the observers start again at this measurement: (75) starts at zero
    assert np.array_equal(s.f_d_hat, np.zeros(3)) and np.array_equal(s.tau_d_hat, np.zeros(3))


def test_rejoin_reference_starts_at_the_vehicle():
    """With the rejoin reference, a vehicle 20 m off is handed a plan that starts at its own
    position, velocity and yaw (the plan's acceleration, jerk, snap and yaw rates are the user's
    at t0: h0'' = h1'' = 0 at 0, docs/TUNING.md), so the first command is the law's at that
    reference (1e-12: the plan adds and subtracts the offset)."""
    params = quadtrack.Params.paper()
    x, r = hover_point()
    x[0:3] = [20.0, -5.0, 3.0]
    x[3:6] = [0.5, 0.0, -0.2]
    fc = quadtrack.FlightController(params, 0.01, rejoin={"accel": 2.0})
    s = fc.step(x, r)
    assert fc.rejoin_plans == 1 and s.status == "ok"
    rp = r.copy()
    rp[layout.r["eta1d"].slice] = x[0:3]
    rp[layout.r["eta1d_d1"].slice] = x[3:6]
    want = quadtrack.evaluate(x, rp, params)
    assert s.f == pytest.approx(want["f"], rel=1e-12)
    assert np.allclose(s.tau, want["tau"], rtol=1e-10, atol=1e-14)
    plain = quadtrack.FlightController(params, 0.01).step(x, r)
    assert plain.f != pytest.approx(s.f, rel=1e-3)  # without the plan the law sees the 20 m error
    fc.reset()
    assert fc.rejoin_plans == 0
    for bad, words in (({}, ["accel", "required"]), ({"accel": -1.0}, ["rejoin.accel"]),
                       ({"accel": 1.0, "engage": 3.0, "replan": 2.0}, ["replan"]),
                       ({"accel": 1.0, "speed": 2.0}, ["speed"])):
        with pytest.raises(ValueError) as e:
            quadtrack.FlightController(params, 0.01, rejoin=bad)
        assert all(w in str(e.value) for w in words), str(e.value)
