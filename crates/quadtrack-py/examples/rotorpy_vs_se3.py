#!/usr/bin/env python3
"""The law against RotorPy's SE3Control on RotorPy's own vehicles, one table (Markdown) per vehicle.

    python crates/quadtrack-py/examples/rotorpy_vs_se3.py --out results/rotorpy-se3.md
    python crates/quadtrack-py/examples/rotorpy_vs_se3.py --quick --out results/rotorpy-se3-quick.md

Needs the package with RotorPy: ``pip install "crates/quadtrack-py[rotorpy]"``.

What is flown, on RotorPy's ``Multirotor`` with its aerodynamics (parasitic and rotor drag), its
first-order motors (``tau_m``) and its rotor-speed limits, 100 Hz, the command held over each step
(``quadtrack.rotorpy.fly``):

* vehicles: RotorPy's ``hummingbird_params``, ``crazyflie_params`` (the brushed Crazyflie 2.x) and
  ``px4_sihsim_quadx_params``;
* trajectories (``rotorpy_compare.trajectory``, derivatives corrected by
  ``quadtrack.rotorpy.corrected``), each started exactly on the reference (``fly``'s default:
  ``quadtrack.rotorpy.start_on`` with the vehicle's rotor drag, the same start for every
  controller): RotorPy's ``ThreeDCircularTraj`` (1 m radius at 0.2 Hz, 0.3 m
  in z at 0.1 Hz), ``TwoDLissajous`` (A = B = 1 m, a = 0.5, b = 1 rad/s) and ``MinSnap`` through
  five waypoints at 0.8 m/s;
* wind: none, and RotorPy's ``DrydenGust`` (``rotorpy.wind.dryden_winds``) with zero mean wind at
  2 m altitude and ``sig_wind`` = [64, 64, 42]. RotorPy's discrete gust filter does not scale its
  noise with the time step: at 100 Hz its output's standard deviation is 0.033 sig_wind per axis
  (measured over 5 seeds x 600 s), so this setting gives 2.1, 2.1 and 1.4 m/s, the low-altitude
  *moderate* turbulence intensities of MIL-F-8785C (sigma_u = sigma_v = 2.12 m/s, sigma_w =
  1.4 m/s, as tabulated by Beard and McLain, Small Unmanned Aircraft, Table 4.1). Seeds 0 ..
  n-1 (``numpy.random.seed``: every controller flies the same gusts for a seed);
* upsets at a hover set point (1 m up, RotorPy's ``HoverTraj``): a 175 deg roll about body x, and
  a level start tumbling at 3 rad/s about the body axis (1, 1, 1)/sqrt(3).

Controllers: the law with this vehicle's tuned gains and the disturbance observers (75)
(``QuadtrackController`` defaults otherwise: Kd1 = 5, Kd2 = 20 compensating force and moment, D
of RotorPy's rotor drag at hover, the vehicle's own rotor geometry and rotor limits); the law with
the paper's gains and the same defaults; the paper's law alone (paper gains, no observers, D = 0);
SE3Control with RotorPy's default gains. On the upsets also the law with the tuned gains and
observers behind the rejoin reference (``QuadtrackController(..., rejoin=...)``: the planner's
defaults, engage 1 m, replan 2 m, hold 1 s, shortest plan 2 s, and ``accel`` =
``quadtrack.rotorpy.rejoin_accel``, 0.8 of the runtime's ``accel_budget`` at hover,
0.8 min(g, 4 f_max / m - g), the default of a quadtrack scenario's ``[rejoin]`` table).

Tuned gains: ``--gains VEHICLE=FILE`` reads the ``[gains]`` table of a quadtrack scenario TOML.
Without it, the gains are chosen by this script's search in RotorPy (``search_gains``): the
paper's gains, K1 = K2 = 1, k3 = 10, K4 = 20 (gamma 0.5), and a handful of seeded draws in a box
(``gain_box``: k3 and K4 capped by the motor time constant), each first checked against the law's own domain (``check_domain``:
``quadtrack.evaluate`` at seeded points of check-gains' search box must not raise PointError, which
it does where Omega_3 <= 0 or det G1 <= 0), then flown on the three trajectories without wind and in
Dryden wind of seed 100 (not a table's seed) and on the two upsets; the best mean RMS tracking
error among the candidates that finish both upsets wins. The draws also draw the disturbance
observers' gains Kd1, Kd2 (``OBSERVER_BOX``), and the best candidate flies again with Kd1 twice
and four times as large (at most 40). This is a choice made in RotorPy, not a certificate.

Measures per run: RMS and final position error, time to recover (the first time after which the
position error stays below ``--recover-tol``, 0.1 m by default; "-" when it never does), largest
excursion (the largest position error), saturated fraction (steps with a rotor command at a
rotor-speed limit) and the run's status: finished, or diverged (position error above 50 m or a
non-finite state: ``quadtrack.rotorpy.fly``); with the rejoin reference, the plans it made.
With wind: the mean over the seeds, and the spread (min - max) of the RMS error.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import types
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

import quadtrack
import quadtrack.rotorpy as qr
from rotorpy_compare import trajectory, vehicle, write_atomic

VEHICLES = ("hummingbird", "crazyflie", "px4")
VEHICLE_FILES = {"hummingbird": "`hummingbird_params`", "crazyflie": "`crazyflie_params`, the brushed Crazyflie 2.x",
                 "px4": "`px4_sihsim_quadx_params`"}
TRAJECTORIES = ("circle", "lissajous", "minsnap")
HOVER_POINT = np.array([0.0, 0.0, 1.0])
WIND_SIG = np.array([64.0, 64.0, 42.0])
"""``sig_wind`` of RotorPy's DrydenGust at 100 Hz for 2.1, 2.1, 1.4 m/s of gust (module docs)."""
WIND_ALTITUDE = 2.0
TUMBLE_AXIS = np.ones(3) / math.sqrt(3.0)
GAIN_BOX = {"K1": (0.5, 1.2), "K2": (0.5, 2.0), "k3": (5.0, 30.0), "K4": (10.0, 60.0), "gamma": (0.5, 2.0)}
"""The search box of ``search_gains`` (isotropic K1, K2, K4). K1 <= 1.2 keeps G1 invertible
(|K1|_2 3 sqrt(6)/16 < 1 needs K1 < 1.257 per axis); Omega_3 > 0 is checked per candidate.
k3 and K4 are capped per vehicle by ``gain_box``."""
OBSERVER_BOX = {"Kd1": (5.0, 40.0), "Kd2": (20.0, 80.0)}
"""The disturbance observers' gains (75) of the search's draws (log-uniform; the paper's gains and
KNOWN_GOOD keep the controller's defaults Kd1 = 5, Kd2 = 20). Measured on the Hummingbird's circle
in Dryden wind: Kd1 = 5, 10, 20, 40 give 0.16, 0.12, 0.094, 0.084 m RMS."""
DEFAULT_OBSERVER = (5.0, 20.0)
SEARCH_WIND_SEED = 100
"""The wind seed of the search's flights: not one of the tables' seeds 0 .. n-1."""
MOTOR_MARGIN = 0.75
"""k3 and K4 at most MOTOR_MARGIN / tau_m: the attitude loop (59), (63) well inside the motors'
bandwidth. Measured: on the Crazyflie (tau_m = 72 ms, 1/tau_m = 14 /s) K4 = 20 and K4 = 13.7
(k3 = 12.5) diverge on the circle, k3 = K4 = 10 flies it."""


def gain_box(qp: Mapping[str, Any]) -> Dict[str, Tuple[float, float]]:
    """``GAIN_BOX`` with k3 and K4 capped at MOTOR_MARGIN / tau_m (lower ends at most half the cap)."""
    cap = MOTOR_MARGIN / float(qp["tau_m"])
    box = dict(GAIN_BOX)
    for k in ("k3", "K4"):
        lo, hi = GAIN_BOX[k]
        hi = min(hi, cap)
        box[k] = (min(lo, hi / 2), hi)
    return box
KNOWN_GOOD = {"K1": 1.0, "K2": 1.0, "k3": 10.0, "K4": 20.0, "gamma": 0.5}
"""Gains that pass ``quadtrack check-gains`` (issue 20), always a candidate."""


# ------------------------------------------------------------------------------------------
# Wind
# ------------------------------------------------------------------------------------------


def dryden_gust_class():
    """RotorPy's ``DrydenGust``. Its module imports torch at import time for its batched
    classes (the class used here is NumPy only); where torch is absent a stand-in module lets
    those class definitions load (their default arguments call ``torch.tensor``) and is removed
    again at once: the batched classes stay unusable, as without torch."""
    try:
        import torch  # noqa: F401
    except ImportError:
        stub = types.ModuleType("torch")
        stub.tensor = lambda *a, **k: None  # type: ignore[attr-defined]
        sys.modules["torch"] = stub
        try:
            from rotorpy.wind.dryden_winds import DrydenGust
        finally:
            del sys.modules["torch"]
        return DrydenGust
    from rotorpy.wind.dryden_winds import DrydenGust

    return DrydenGust


class RecordedWind:
    """A wind profile that keeps what it handed out (for the realised gust's RMS)."""

    def __init__(self, inner) -> None:
        self.inner, self.samples = inner, []

    def update(self, t: float, x: np.ndarray) -> np.ndarray:
        w = np.asarray(self.inner.update(t, x), dtype=float)
        self.samples.append(w)
        return w


# ------------------------------------------------------------------------------------------
# Gains
# ------------------------------------------------------------------------------------------


def read_gains(path: str) -> Tuple[Dict[str, Any], Tuple[Any, Any]]:
    """The ``[gains]`` table of a quadtrack scenario TOML (scalars or 3-lists, as the scenario
    loader reads them; the law's slots are validated by ``Params`` when the controller is built)
    and the disturbance observers' ``Kd1``, ``Kd2`` of its ``[observers]`` table (both or
    neither; default 5, 20)."""
    try:
        import tomllib
    except ImportError:  # Python < 3.11
        try:
            import tomli as tomllib  # type: ignore[no-redef]
        except ImportError:
            raise SystemExit(f"--gains {path}: reading TOML needs Python >= 3.11 or the package tomli") from None
    try:
        with open(path, "rb") as f:
            doc = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise SystemExit(f"--gains {path}: {e}") from None
    gains = doc.get("gains")
    if not isinstance(gains, dict) or not gains:
        raise SystemExit(f"--gains {path}: no [gains] table")
    known = set(qr.PAPER_GAINS)
    unknown = sorted(set(gains) - known)
    if unknown:
        raise SystemExit(f"--gains {path}: [gains] has {', '.join(unknown)}; the law's gains are {', '.join(sorted(known))}")
    obs = doc.get("observers", {})
    kd = [obs.get(k) for k in ("Kd1", "Kd2")] if isinstance(obs, dict) else [None, None]
    if (kd[0] is None) != (kd[1] is None):
        raise SystemExit(f"--gains {path}: [observers] needs both Kd1 and Kd2 or neither")
    observer = DEFAULT_OBSERVER if kd[0] is None else tuple(_diag(f"observers.{k}", v, path) for k, v in zip(("Kd1", "Kd2"), kd))
    return {k: _slot_value(k, v, path) for k, v in gains.items()}, observer


def _diag(what: str, v: Any, path: str) -> Any:
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return float(v)
    if isinstance(v, list) and len(v) == 3 and all(isinstance(e, (int, float)) for e in v):
        return [float(e) for e in v]
    raise SystemExit(f"--gains {path}: {what}: expected one number or 3 numbers, got {v!r}")


def _slot_value(name: str, v: Any, path: str) -> Any:
    size = quadtrack.layout.p[name].size
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return float(v) if size == 1 else [float(v)] * size
    if isinstance(v, list) and len(v) == size and all(isinstance(e, (int, float)) for e in v):
        return [float(e) for e in v]
    raise SystemExit(f"--gains {path}: gains.{name}: expected one number or {size} numbers, got {v!r}")


def isotropic(g: Mapping[str, float]) -> Dict[str, Any]:
    """Scalar gains as the law's slots (a 3-vector slot gets the value on every axis)."""
    return {k: (float(v) if quadtrack.layout.p[k].size == 1 else [float(v)] * 3) for k, v in g.items()}


def gains_text(g: Mapping[str, Any], observer: Optional[Tuple[Any, Any]] = None) -> str:
    def one(v):
        if isinstance(v, (list, tuple, np.ndarray)):
            return f"{v[0]:.3g}" if len(set(float(e) for e in v)) == 1 else "[" + ", ".join(f"{e:.3g}" for e in v) + "]"
        return f"{v:.3g}"

    text = ", ".join(f"{k} = {one(g[k])}" for k in ("K1", "K2", "k3", "K4", "gamma") if k in g)
    if observer is not None:
        text += f"; observers Kd1 = {one(observer[0])}, Kd2 = {one(observer[1])}"
    return text


def check_domain(qp: Mapping[str, Any], gains: Mapping[str, Any], trajectories: Sequence[Any], horizon: float,
                 n: int = 4000, seed: int = 7) -> Tuple[bool, str]:
    """The law's domain at seeded points (q level, F_d_hat = 0, t uniform in [0, horizon], on
    each trajectory): ``quadtrack.evaluate`` raises PointError where Omega_3 <= 0 or det G1 <= 0.
    Twice: the paper's law (D = 0) over check-gains' search box (eta1e in [-100, 100]^3 m scaled
    by 10^U(-2, 0), |v1| <= 20 m/s), and the law with D of RotorPy's rotor drag over the same
    positions and |v1| <= 5 m/s (with D, Omega_3 falls with the descent speed: on the Hummingbird
    it is negative at 20 m/s down whatever the gains, so the box with D is the flights' envelope,
    <= 1.6 m/s on the trajectories, with margin). Returns (passed, what: the smallest Omega_3 and
    det G1, or the failing field). A sample, not check-gains' pattern search."""
    rng = np.random.default_rng(seed)
    lx = quadtrack.layout.x
    omega3, det = math.inf, math.inf
    for drag, v_max in ((None, 20.0), ("rotor", 5.0)):
        params = qr.params_from_rotorpy(qp, gains, drag)
        for traj in trajectories:
            ts = rng.uniform(0.0, horizon, n)
            r = np.array([qr.law_reference(traj.update(t)) for t in ts])
            scale = 10.0 ** (-2.0 * rng.uniform(size=(n, 1)))
            e = scale * 100.0 * rng.uniform(-1.0, 1.0, (n, 3))
            d = rng.normal(size=(n, 3))
            v = v_max * rng.uniform(size=(n, 1)) * d / np.linalg.norm(d, axis=1, keepdims=True)
            x = np.zeros((n, lx.size))
            x[:, lx["eta1"].slice] = r[:, quadtrack.layout.r["eta1d"].slice] + e
            x[:, lx["v1"].slice] = v
            x[:, lx["q"].offset] = 1.0
            try:
                o = quadtrack.evaluate(x, r, params)
            except quadtrack.PointError as err:
                return False, f"PointError at {err.field} ({'D = 0' if drag is None else 'with D'})"
            omega3 = min(omega3, float(np.min(o["Omega"][:, 2])))
            det = min(det, float(np.min(o["det_G1"])))
    return True, f"min Omega_3 = {omega3:.3g} N, min det G1 = {det:.3g}"


# ------------------------------------------------------------------------------------------
# Runs
# ------------------------------------------------------------------------------------------


def metrics(run: Mapping[str, Any], tol: float) -> Dict[str, Any]:
    """The table's numbers of one run of ``quadtrack.rotorpy.fly``."""
    err, t = run["error"], run["t"]
    finished = run["status"] == "complete" and bool(np.all(np.isfinite(err)))
    above = np.nonzero(err >= tol)[0]
    if not finished or (len(above) and above[-1] == len(err) - 1):
        recover = math.nan
    else:
        recover = 0.0 if not len(above) else float(t[above[-1] + 1])
    return {
        "rms": qr.rms(run, 0.0),
        "final": float(err[-1]),
        "recover": recover,
        "excursion": float(np.max(err)),
        "saturated": float(run["saturated"]),
        "finished": finished,
    }


def upset_state(kind: str) -> Dict[str, np.ndarray]:
    if kind == "roll175":
        a = math.radians(175.0) / 2
        q, w = np.array([math.sin(a), 0.0, 0.0, math.cos(a)]), np.zeros(3)
    elif kind == "tumble3":
        q, w = np.array([0.0, 0.0, 0.0, 1.0]), 3.0 * TUMBLE_AXIS
    else:
        raise ValueError(kind)
    return {"x": HOVER_POINT.copy(), "v": np.zeros(3), "q": q, "w": w, "wind": np.zeros(3)}


def hover():
    from rotorpy.trajectories.hover_traj import HoverTraj

    return HoverTraj(x0=HOVER_POINT.copy())


class Bench:
    """Flies and measures; counts the flights and their time."""

    def __init__(self, period: float, duration: float, upset_duration: float, tol: float) -> None:
        self.period, self.duration, self.upset_duration, self.tol = period, duration, upset_duration, tol
        self.flights, self.seconds = 0, 0.0
        self.gust = dryden_gust_class()
        self.wind_rms: List[np.ndarray] = []

    def fly(self, qp, make: Callable[[], Any], case: Tuple[str, Optional[int]]) -> Dict[str, Any]:
        """``case``: (trajectory name or upset kind, wind seed or None)."""
        name, seed = case
        c0 = time.perf_counter()
        wind = None
        if name in TRAJECTORIES:
            traj, init, dur = trajectory(name), None, self.duration
        else:
            traj, init, dur = hover(), upset_state(name), self.upset_duration
        if seed is not None:  # qr.fly seeds NumPy's generator with it before the first draw
            wind = RecordedWind(self.gust(dt=self.period, avg_wind=np.zeros(3), sig_wind=WIND_SIG,
                                          altitude=WIND_ALTITUDE))
        ctrl = make()
        run = qr.fly(qp, ctrl, traj, dur, self.period, initial_state=init, aero=True, wind=wind, seed=seed)
        if wind is not None and wind.samples:
            self.wind_rms.append(np.sqrt(np.mean(np.array(wind.samples) ** 2, axis=0)))
        self.flights += 1
        self.seconds += time.perf_counter() - c0
        m = metrics(run, self.tol)
        m["plans"] = ctrl.rejoin_plans if getattr(ctrl, "rejoin", None) is not None else None
        return m


TUNED = "law, tuned gains + observers"
REJOIN = "law, tuned gains + observers + rejoin"
SE3 = "SE3Control, RotorPy defaults"


def controllers(qp, period: float, tuned: Mapping[str, Any], observer: Tuple[Any, Any]) -> Dict[str, Callable[[], Any]]:
    from rotorpy.controllers.quadrotor_control import SE3Control

    return {
        TUNED: lambda: qr.QuadtrackController(qp, period, gains=tuned, disturbance_observer=observer),
        "law, paper gains + observers": lambda: qr.QuadtrackController(qp, period),
        "law, paper gains alone": lambda: qr.QuadtrackController(qp, period, disturbance_observer=None,
                                                                  linear_drag=None),
        SE3: lambda: SE3Control(qp),
    }


def upset_controllers(qp, period: float, tuned: Mapping[str, Any], observer: Tuple[Any, Any]) -> Dict[str, Callable[[], Any]]:
    """Flown on the upsets only: the tuned law behind the rejoin reference (module docs). On the
    trajectories, started on the reference, it would never plan (engage 1 m) and fly as the
    tuned law, bit for bit."""
    accel = qr.rejoin_accel(qp)
    return {REJOIN: lambda: qr.QuadtrackController(qp, period, gains=tuned, disturbance_observer=observer,
                                                   rejoin={"accel": accel})}


def search_gains(bench: Bench, qp, name: str, trajs: Sequence[str], upsets: Sequence[str], candidates: int,
                 seed: int, log: Callable[[str], None]) -> Tuple[Dict[str, Any], Tuple[Any, Any], List[str], Dict]:
    """This script's gain choice in RotorPy (module docs): each candidate inside the law's domain
    (``check_domain``) flies every trajectory without wind and in Dryden wind of seed
    SEARCH_WIND_SEED, and every upset, and the best of them again with Kd1 x 2 and x 4 (at most
    OBSERVER_BOX's 40); the best mean RMS error over those trajectory flights, among the
    candidates that finish every upset (if none does, among all), wins. Returns the
    gains, the observers' gains, the search's log lines (for the tables' notes) and the
    no-wind runs of the chosen candidate (reused by the tables)."""
    rng = np.random.default_rng(seed)
    box = gain_box(qp)
    # (gains, observers, the domain check's text: None until checked)
    pool = [(dict(qr.PAPER_GAINS), DEFAULT_OBSERVER, None), (isotropic(KNOWN_GOOD), DEFAULT_OBSERVER, None)]
    drawn, rejected = 0, []
    horizon = bench.duration
    checks = [trajectory(t) for t in trajs] + [hover()]
    while len(pool) < candidates + 2 and drawn < 20 * candidates:
        drawn += 1
        g = isotropic({k: float(rng.uniform(*box[k])) for k in ("K1", "K2", "k3", "K4", "gamma")})
        obs = tuple(float(math.exp(rng.uniform(math.log(lo), math.log(hi)))) for lo, hi in OBSERVER_BOX.values())
        ok, what = check_domain(qp, g, checks, horizon)
        if ok:
            pool.append((g, obs, what))
        else:
            rejected.append(f"{gains_text(g)}: {what}")
    lines = ["box: " + ", ".join(f"{k} in [{lo:.3g}, {hi:.3g}]" for k, (lo, hi) in {**box, **OBSERVER_BOX}.items())
             + f" (seed {seed}; {drawn} draws, {len(rejected)} outside the domain); wind seed {SEARCH_WIND_SEED}"]
    scored: list = []

    def score(i, g, obs, what):
        make = lambda: qr.QuadtrackController(qp, bench.period, gains=g, disturbance_observer=obs)  # noqa: E731
        cases = [(t, None) for t in list(trajs) + list(upsets)] + [(t, SEARCH_WIND_SEED) for t in trajs]
        runs = {c: bench.fly(qp, make, c) for c in cases}
        track = float(np.mean([runs[c]["rms"] for c in cases if c[0] in trajs]))
        upsets_ok = all(runs[(u, None)]["finished"] for u in upsets)
        scored.append((not upsets_ok, track, i, g, obs, runs))
        line = (f"candidate {i} ({gains_text(g, obs)}): {what}; mean RMS {track:.4g} m; upsets "
                f"{'finished' if upsets_ok else 'diverged'}")
        lines.append(line)
        log(f"  {name}: {line}")

    for i, (g, obs, what) in enumerate(pool):
        ok = what is not None  # a draw is in the pool only inside the domain
        if not ok:
            ok, what = check_domain(qp, g, checks, horizon)
        if not ok:
            lines.append(f"candidate {i} ({gains_text(g, obs)}): outside the domain, {what}")
            continue
        score(i, g, obs, what)
    # The best so far with a faster force observer (Kd1 x 2, x 4 up to the box's 40): in wind
    # the error is the gust force not yet estimated (module docs of OBSERVER_BOX).
    scored.sort(key=lambda s: (s[0], s[1]))
    _, _, i0, g0, obs0, _ = scored[0]
    for f in (2.0, 4.0):
        kd1 = min(float(np.max(obs0[0])) * f, OBSERVER_BOX["Kd1"][1])
        if kd1 > float(np.max(obs0[0])):
            score(f"{i0}, Kd1 x {f:g}", g0, (kd1, obs0[1]), "as candidate " + str(i0))
    for r in rejected:
        lines.append(f"rejected draw ({r})")
    scored.sort(key=lambda s: (s[0], s[1]))
    _, _, best_i, best, obs, runs = scored[0]
    lines.append(f"chosen: candidate {best_i}")
    return best, obs, lines, {c: m for c, m in runs.items() if c[1] is None}


# ------------------------------------------------------------------------------------------
# Tables
# ------------------------------------------------------------------------------------------


def fmt(v: float, unit: str = "") -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.3g}{unit}"


def row_of(controller: str, case: str, ms: Sequence[Mapping[str, Any]]) -> str:
    """One table row: one run, or the mean over seeds with the RMS spread."""
    if len(ms) == 1:
        m = ms[0]
        rms = fmt(m["rms"])
        status = "finished" if m["finished"] else "**diverged**"
        if m.get("plans") is not None:
            status += f" ({m['plans']} plan{'' if m['plans'] == 1 else 's'})"
        rec = fmt(m["recover"], " s")
    else:
        r = [m["rms"] for m in ms]
        rms = f"{np.mean(r):.3g} ({min(r):.3g} - {max(r):.3g})"
        nd = sum(not m["finished"] for m in ms)
        status = f"{len(ms) - nd}/{len(ms)} finished" if nd else "finished"
        recs = [m["recover"] for m in ms]
        rec = "-" if any(math.isnan(x) for x in recs) else f"{np.mean(recs):.3g} s"
    mean = lambda k: float(np.mean([m[k] for m in ms]))  # noqa: E731
    return (f"| {case} | {controller} | {rms} | {fmt(mean('final'))} | {rec} | {fmt(mean('excursion'))} | "
            f"{100 * mean('saturated'):.1f} % | {status} |")


HEADER = ("| case | controller | RMS error (m) | final error (m) | time to recover | largest excursion (m) "
          "| saturated | run |\n|---|---|---:|---:|---:|---:|---:|---|")


def case_label(case: str, seeds: int) -> Tuple[str, str]:
    names = {"circle": "circle", "lissajous": "Lissajous", "minsnap": "minimum snap",
             "roll175": "175 deg roll at hover", "tumble3": "tumbling at 3 rad/s"}
    return names[case] + ", no wind", names[case] + f", Dryden wind ({seeds} seeds)"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--vehicles", nargs="+", default=list(VEHICLES), choices=VEHICLES)
    ap.add_argument("--trajectories", nargs="+", default=list(TRAJECTORIES), choices=TRAJECTORIES)
    ap.add_argument("--seeds", type=int, default=5, help="Dryden wind seeds 0 .. n-1 (0: no wind runs)")
    ap.add_argument("--duration", type=float, default=15.0, help="trajectory flights (s)")
    ap.add_argument("--upset-duration", type=float, default=20.0, help="upset flights (s)")
    ap.add_argument("--period", type=float, default=0.01, help="control period and RotorPy step (s)")
    ap.add_argument("--recover-tol", type=float, default=0.1, help="position error of 'recovered' (m)")
    ap.add_argument("--no-upsets", action="store_true")
    ap.add_argument("--gains", action="append", default=[], metavar="VEHICLE=FILE",
                    help="tuned gains of a vehicle: the [gains] table of a quadtrack scenario TOML "
                         "(default: this script's search)")
    ap.add_argument("--candidates", type=int, default=4, help="random candidates of the gain search "
                    "(besides the paper's gains and K1 = K2 = 1, k3 = 10, K4 = 20)")
    ap.add_argument("--search-seed", type=int, default=20)
    ap.add_argument("--out", default=None, help="Markdown file for the tables (written atomically)")
    ap.add_argument("--quick", action="store_true",
                    help="CI smoke run: hummingbird, circle, 1 seed, 5 s, roll upset 5 s, 1 candidate")
    a = ap.parse_args(argv)
    if a.quick:
        a.vehicles, a.trajectories, a.seeds, a.duration, a.upset_duration, a.candidates = (
            ["hummingbird"], ["circle"], 1, 5.0, 5.0, 1)
    given: Dict[str, Tuple[Dict[str, Any], Tuple[Any, Any]]] = {}
    for item in a.gains:
        veh, sep, path = item.partition("=")
        if not sep or veh not in VEHICLES:
            raise SystemExit(f"--gains {item!r}: expected VEHICLE=FILE with VEHICLE one of {', '.join(VEHICLES)}")
        given[veh] = read_gains(path)
    upsets = [] if a.no_upsets else (["roll175"] if a.quick else ["roll175", "tumble3"])
    bench = Bench(a.period, a.duration, a.upset_duration, a.recover_tol)
    log = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    t_start = time.perf_counter()
    sections, verdicts = [], []
    for name in a.vehicles:
        qp = vehicle(name)
        if name in given:
            (tuned, observer), how, reuse = given[name], ["from the file given by --gains"], {}
        else:
            log(f"{name}: gain search")
            tuned, observer, how, reuse = search_gains(bench, qp, name, a.trajectories, upsets, a.candidates, a.search_seed, log)
        ctrls = controllers(qp, a.period, tuned, observer)
        upset_ctrls = upset_controllers(qp, a.period, tuned, observer) if upsets else {}
        results: Dict[Tuple[str, str, Optional[int]], Dict[str, Any]] = {}
        for ctrl, make in {**ctrls, **upset_ctrls}.items():
            for case in (upsets if ctrl in upset_ctrls else list(a.trajectories) + upsets):
                seeds: List[Optional[int]] = [None]
                if case in a.trajectories:
                    seeds += list(range(a.seeds))
                for s in seeds:
                    if ctrl == TUNED and (case, s) in reuse:
                        results[(ctrl, case, s)] = reuse[(case, s)]
                    else:
                        results[(ctrl, case, s)] = bench.fly(qp, make, (case, s))
            log(f"{name}: {ctrl} done ({bench.flights} flights, {bench.seconds:.0f} s)")
        lines = [f"### {name} (RotorPy's {VEHICLE_FILES[name]})", "",
                 f"Tuned gains: {gains_text(tuned, observer)} ({'; '.join(how) if name in given else 'chosen in RotorPy by this script’s search'}).",
                 "", HEADER]
        for case in list(a.trajectories) + upsets:
            calm, windy = case_label(case, a.seeds)
            order = list(ctrls) if case in a.trajectories else [TUNED, *upset_ctrls, *list(ctrls)[1:]]
            for ctrl in order:
                lines.append(row_of(ctrl, calm, [results[(ctrl, case, None)]]))
            if case in a.trajectories and a.seeds:
                for ctrl in ctrls:
                    lines.append(row_of(ctrl, windy, [results[(ctrl, case, s)] for s in range(a.seeds)]))
        lines += ["", "Target (tuned law's RMS <= 0.5 x SE3Control's, on the reference, wind: mean over the seeds):", ""]
        for case in a.trajectories:
            for seeds, label in (([None], "no wind"), (list(range(a.seeds)), "wind")):
                if not seeds:
                    continue
                law = float(np.mean([results[(TUNED, case, s)]["rms"] for s in seeds]))
                se3 = float(np.mean([results[(SE3, case, s)]["rms"] for s in seeds]))
                ratio = law / se3
                met = "met" if ratio <= 0.5 else "**missed**"
                lines.append(f"- {case}, {label}: {law:.3g} / {se3:.3g} m = {ratio:.3g} x: {met}")
                verdicts.append((name, case, label, ratio))
        if upsets:
            lines += ["", "Upsets (target: no diverged run; time to recover, largest excursion):", ""]
            for case in upsets:
                parts = []
                for ctrl, short in ((TUNED, "tuned law"), (REJOIN, "with rejoin"), (SE3, "SE3Control")):
                    m = results[(ctrl, case, None)]
                    parts.append(f"{short} {fmt(m['recover'], ' s')}, {fmt(m['excursion'])} m, "
                                 f"{'finished' if m['finished'] else '**diverged**'}")
                lines.append(f"- {case_label(case, a.seeds)[0].split(',')[0]}: " + "; ".join(parts))
        if name not in given:
            lines += ["", "<details><summary>gain search</summary>", ""] + [f"- {h}" for h in how] + ["", "</details>"]
        sections.append("\n".join(lines))
        log(sections[-1])
    wind = np.mean(bench.wind_rms, axis=0) if bench.wind_rms else None
    head = [
        f"Runs: {', '.join(a.trajectories)} for {a.duration:g} s, upsets for {a.upset_duration:g} s, "
        f"{1 / a.period:g} Hz, RotorPy's aerodynamics, motor lag and rotor-speed limits on. Time to recover: "
        f"the first time after which the position error stays below {a.recover_tol:g} m. Largest excursion: "
        f"the largest position error. Diverged: position error above 50 m or a non-finite state. Wind "
        f"rows: the mean over seeds 0 .. {a.seeds - 1}, the RMS error as mean (min - max). Upsets also with "
        "the tuned law behind the rejoin reference (accel 0.8 min(g, 4 f_max / m - g), the planner's "
        "other defaults; its plans in the run column).",
    ]
    if wind is not None:
        head.append(f"Dryden gust actually flown (RMS per axis, mean over the wind runs): "
                    f"{wind[0]:.2f}, {wind[1]:.2f}, {wind[2]:.2f} m/s.")
    elapsed = time.perf_counter() - t_start
    tail = [f"{bench.flights} flights in {elapsed:.0f} s."]
    text = "\n\n".join([" ".join(head)] + sections + tail) + "\n"
    print(text)
    if a.out:
        os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
        write_atomic(a.out, text.encode())
        log(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
