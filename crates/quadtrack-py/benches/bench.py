#!/usr/bin/env python3
"""Benchmarks of the Python package (BENCHMARKS.md, "Python"), all in one run:

* ``FlightController.step`` per call (f64, state feedback and both observers), best of 7 rounds of
  20,000 calls;
* ``QuadtrackController.update`` against RotorPy's ``SE3Control.update`` on the same states and
  flat outputs (the paper's vehicle with the Hummingbird's coefficients, a circle), best of 5
  rounds of 2,000 calls, interleaved;
* ``evaluate`` on 100,000 points against a plain Rust loop of the generated step on the same
  points writing the same outputs (``_baseline_loop``), best of 5, interleaved.

    crates/quadtrack-py/.venv/bin/python crates/quadtrack-py/benches/bench.py
"""

from __future__ import annotations

import time

import numpy as np

import quadtrack
from quadtrack import _quadtrack, layout


def best(f, rounds: int, calls: int) -> float:
    out = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(calls):
            f()
        out.append((time.perf_counter() - t0) / calls)
    return min(out)


def points(n: int, seed: int = 1):
    """n states near the paper's helix (position error up to 1 m, |v1| up to 1 m/s, attitude within
    0.3 rad of level, rates up to 1 rad/s), the helix's reference at t in [0, 100] s."""
    rng = np.random.default_rng(seed)
    t = rng.uniform(0, 100, n)
    R = np.zeros((n, layout.r.size))
    R[:, 0], R[:, 1], R[:, 2] = 10 * np.sin(0.01 * t), 10 * np.cos(0.01 * t), 0.1 * t
    R[:, 3], R[:, 4], R[:, 5] = 0.1 * np.cos(0.01 * t), -0.1 * np.sin(0.01 * t), 0.1
    R[:, 6], R[:, 7] = -1e-3 * np.sin(0.01 * t), -1e-3 * np.cos(0.01 * t)
    R[:, 15], R[:, 16] = 0.01 * t, 0.01
    X = np.zeros((n, layout.x.size))
    X[:, 0:3] = R[:, 0:3] + rng.uniform(-1, 1, (n, 3))
    X[:, 3:6] = rng.uniform(-0.6, 0.6, (n, 3))
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1)[:, None]
    ang = rng.uniform(0, 0.3, n)
    X[:, 6] = np.cos(ang / 2)
    X[:, 7:10] = np.sin(ang / 2)[:, None] * axis
    X[:, 10:13] = rng.uniform(-1, 1, (n, 3))
    return X, R


def main() -> None:
    p = quadtrack.Params.paper()
    X, R = points(100_000)
    print("FlightController.step (f64), best of 7 x 20,000 calls:")
    for name, kw in (("state feedback", {}),
                     ("both observers", {"velocity_observer": (20.0, 100.0), "disturbance_observer": (5.0, 20.0),
                                         "compensate_force": True})):
        fc = quadtrack.FlightController(p, 1e-3, **kw)
        x, r = X[0].copy(), R[0].copy()
        us = best(lambda: fc.step(x, r), 7, 20_000) * 1e6
        print(f"  {name}: {us:.2f} us per call")

    print("evaluate on 100,000 points against the Rust loop of the generated step, best of 5, interleaved:")
    ev, base = [], []
    for _ in range(5):
        t0 = time.perf_counter()
        quadtrack.evaluate(X, R, p)
        ev.append(time.perf_counter() - t0)
        base.append(_quadtrack._baseline_loop(X, R, p)[0])
    print(f"  evaluate {min(ev) * 1e3:.2f} ms, Rust loop {min(base) * 1e3:.2f} ms: ratio {min(ev) / min(base):.2f}")

    try:
        from rotorpy.controllers.quadrotor_control import SE3Control
        from rotorpy.vehicles import hummingbird_params
    except ImportError:
        print("RotorPy not installed: the update comparison is skipped")
        return
    import quadtrack.rotorpy as qr

    qp = qr.paper_vehicle(hummingbird_params.quad_params)
    traj = qr.PaperHelix()
    states = []
    for k in range(2000):
        x = X[k]
        q = x[6:10]
        states.append(({"x": x[0:3], "v": x[3:6], "q": np.array([q[1], q[2], q[3], q[0]]), "w": x[10:13],
                        "rotor_speeds": np.full(4, 400.0)}, traj.update(0.01 * k)))
    qt = qr.QuadtrackController(qp, 0.01)
    se3 = SE3Control(qp)
    a, b = [], []
    for _ in range(5):
        qt.reset()
        t0 = time.perf_counter()
        for k, (s, f) in enumerate(states):
            qt.update(0.01 * k, s, f)
        a.append((time.perf_counter() - t0) / len(states))
        t0 = time.perf_counter()
        for k, (s, f) in enumerate(states):
            se3.update(0.01 * k, s, f)
        b.append((time.perf_counter() - t0) / len(states))
    print("QuadtrackController.update against SE3Control.update, best of 5 x 2,000 calls, interleaved:")
    print(f"  QuadtrackController {min(a) * 1e6:.1f} us, SE3Control {min(b) * 1e6:.1f} us: ratio {min(a) / min(b):.2f}")


if __name__ == "__main__":
    main()
