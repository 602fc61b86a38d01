#!/usr/bin/env python3
"""Fly quadtrack's law and RotorPy's SE3Control on the same RotorPy vehicle, trajectory and
start, print the tracking errors as a table (Markdown) and save a plot.

    python crates/quadtrack-py/examples/rotorpy_compare.py --out results/rotorpy
    python crates/quadtrack-py/examples/rotorpy_compare.py --vehicle crazyflie --trajectory circle

Needs the package with RotorPy: ``pip install "crates/quadtrack-py[rotorpy]" matplotlib``.
The default is the case of docs/ROTORPY.md: the paper's vehicle (laid out as (3)) with the
aerodynamics, thrust coefficient, motor time constant and rotor-speed limits of RotorPy's
Hummingbird, the paper's reference and start, 60 s at 100 Hz.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile

import numpy as np

import quadtrack.rotorpy as qr


def vehicle(name: str):
    from rotorpy.vehicles import (
        crazyflie_params,
        crazyfliebrushless_params,
        hummingbird_params,
        px4_sihsim_quadx_params,
    )

    files = {
        "hummingbird": hummingbird_params,
        "crazyflie": crazyflie_params,
        "crazyfliebrushless": crazyfliebrushless_params,
        "px4": px4_sihsim_quadx_params,
    }
    if name == "paper-hummingbird":
        return qr.paper_vehicle(hummingbird_params.quad_params)
    return dict(files[name].quad_params)


def trajectory(name: str):
    from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
    from rotorpy.trajectories.lissajous_traj import TwoDLissajous
    from rotorpy.trajectories.minsnap import MinSnap

    if name == "helix":
        return qr.PaperHelix()
    if name == "circle":
        return qr.corrected(ThreeDCircularTraj(center=np.array([0.0, 0.0, 1.0]), radius=np.array([1.0, 1.0, 0.3]),
                                               freq=np.array([0.2, 0.2, 0.1])))
    if name == "lissajous":
        return qr.corrected(TwoDLissajous(A=1.0, B=1.0, a=0.5, b=1.0, height=1.0))
    if name == "minsnap":
        pts = np.array([[0, 0, 1], [1.5, 0, 1.5], [1.5, 1.5, 1], [0, 1.5, 1.5], [0, 0, 1]], dtype=float)
        return qr.corrected(MinSnap(points=pts, v_avg=0.8, verbose=False))
    raise SystemExit(f"unknown trajectory {name!r}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--vehicle", default="paper-hummingbird",
                    choices=["paper-hummingbird", "hummingbird", "crazyflie", "crazyfliebrushless", "px4"])
    ap.add_argument("--trajectory", default="helix", choices=["helix", "circle", "lissajous", "minsnap"])
    ap.add_argument("--start", default=None, choices=["paper", "on"],
                    help="paper: Section 6's start (default for the helix); on: on the trajectory")
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--period", type=float, default=0.01)
    ap.add_argument("--no-aero", action="store_true", help="RotorPy's aerodynamics off")
    ap.add_argument("--observer-input", default="command", choices=["command", "rotor_speeds"],
                    help="what the observers of the first two quadtrack rows are fed (QuadtrackController's observer_input)")
    ap.add_argument("--out", default=None, help="folder for table.md and rotorpy_compare.png")
    ap.add_argument("--quick", action="store_true", help="10 s (a smoke test)")
    a = ap.parse_args(argv)
    from rotorpy.controllers.quadrotor_control import SE3Control

    qp = vehicle(a.vehicle)
    duration = 10.0 if a.quick else a.duration
    traj = trajectory(a.trajectory)
    start = a.start or ("paper" if a.trajectory == "helix" else "on")
    init = dict(qr.PAPER_START) if start == "paper" else None
    controllers = {
        "quadtrack (defaults: observers (75), D of rotor drag)": lambda: qr.QuadtrackController(
            qp, a.period, observer_input=a.observer_input),
        "quadtrack, observers (75) on, D = 0": lambda: qr.QuadtrackController(
            qp, a.period, linear_drag=None, observer_input=a.observer_input),
        "quadtrack, the paper's law alone (no observers, D = 0)": lambda: qr.QuadtrackController(
            qp, a.period, disturbance_observer=None, linear_drag=None),
        "SE3Control (RotorPy defaults)": lambda: SE3Control(qp),
    }
    rows, runs = [], {}
    for name, make in controllers.items():
        run = qr.fly(qp, make(), traj, duration, a.period, initial_state=init, aero=not a.no_aero)
        runs[name] = run
        half = run["t"][-1] / 2
        rows.append((name, run["status"], run["error"][-1], qr.rms(run, half), float(np.max(run["error"])),
                     run["saturated"], run["update_time"] * 1e6))
    title = (f"{a.vehicle}, {a.trajectory}, start {start}, {duration:g} s at {1 / a.period:g} Hz, "
             f"aerodynamics {'off' if a.no_aero else 'on'}, RotorPy motor lag on, observers fed the "
             f"{'measured rotor speeds' if a.observer_input == 'rotor_speeds' else 'command'}")
    lines = [f"{title}", "",
             "| controller | run | final error (m) | RMS error, second half (m) | largest error (m) | saturated | update (us) |",
             "|---|---|---:|---:|---:|---:|---:|"]
    for n, st, fin, r, mx, sat, us in rows:
        lines.append(f"| {n} | {st} | {fin:.3g} | {r:.3g} | {mx:.3g} | {100 * sat:.1f} % | {us:.1f} |")
    table = "\n".join(lines) + "\n"
    print(table)
    if a.out:
        os.makedirs(a.out, exist_ok=True)
        write_atomic(os.path.join(a.out, "table.md"), table.encode())
        plot(runs, title, os.path.join(a.out, "rotorpy_compare.png"))
        print(f"wrote {a.out}/table.md and {a.out}/rotorpy_compare.png")
    return 0


def _umask_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def write_atomic(path: str, data: bytes) -> None:
    """Written to a temporary name in the same folder, then renamed: complete or absent."""
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path) or ".", prefix=".tmp-")
    with os.fdopen(fd, "wb") as f:
        f.write(data)
    os.chmod(tmp, _umask_mode())
    os.replace(tmp, path)


def plot(runs, title: str, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for name, run in runs.items():
        ax.semilogy(run["t"], np.maximum(run["error"], 1e-12), label=name)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("|position error| (m)")
    ax.set_title(title, fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path) or ".", prefix=".tmp-", suffix=".png")
    os.close(fd)
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    os.chmod(tmp, _umask_mode())
    os.replace(tmp, path)


if __name__ == "__main__":
    sys.exit(main())
