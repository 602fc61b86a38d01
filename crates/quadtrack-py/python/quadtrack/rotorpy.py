"""A drop-in RotorPy controller flying quadtrack's flight controller, and RotorPy trajectories
with their derivatives checked and corrected.

RotorPy (PyPI ``rotorpy``) is not imported here: a controller is built from a ``quad_params``
dict and called with RotorPy's state and flat-output dicts, so this module needs only NumPy.

Conventions, mapped in one place (:func:`law_state`, :func:`law_reference`):

============== ============================== ==========================================
quantity       RotorPy                        the law (``layout.x``, ``layout.r``)
============== ============================== ==========================================
position       ``state['x']``, world, z up    ``eta1``, earth frame, z up (1)
velocity       ``state['v']``, world          ``v1`` (1)
attitude       ``state['q']`` = [i, j, k, w]  ``q`` = [q0, q1, q2, q3] = [w, i, j, k] (2)
body rate      ``state['w']``, body axes      ``omega``, body axes (2)
reference      ``flat['x']`` .. ``flat['x_ddddot']``   ``eta1d`` .. ``eta1d_d4`` (5)
yaw            ``flat['yaw']``, ``yaw_dot``, ``yaw_ddot``   ``psid``, ``psid_d1``, ``psid_d2``
rotor forces   ``k_eta * rotor_speed**2``     rotor forces of the geometry (3)
============== ============================== ==========================================

Both frames are right-handed with z up and both quaternions map body to world, so the map is
a reordering of the quaternion only. A measured quaternion within 1e-3 of unit norm is
normalised (RotorPy's integrator lets the norm drift slightly); one further off is passed as it
is and the controller falls back, naming ``q``.
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple

import numpy as np

from . import FlightController, Params, PointError, RotorGeometry, evaluate, layout, rejoin_accel_budget

__all__ = [
    "QuadtrackController",
    "params_from_rotorpy",
    "geometry_from_rotorpy",
    "rotor_limits_from_rotorpy",
    "rotor_drag_from_rotorpy",
    "rejoin_accel",
    "REJOIN_ACCEL_MARGIN",
    "law_state",
    "law_reference",
    "derivative_report",
    "corrected",
    "PAPER_GAINS",
    "start_on",
    "fly",
    "rms",
    "paper_vehicle",
    "PaperHelix",
    "PAPER_START",
]

PAPER_GAINS: Dict[str, Any] = {
    name: list(layout.p[name].paper) if layout.p[name].size > 1 else layout.p[name].paper[0]
    for name in ("K1", "K2", "k3", "K4", "gamma")
}
"""The gains of the paper's Section 6, from the layout."""

RP_G = 9.81
"""RotorPy's gravity (its multirotor model fixes g = 9.81 m/s^2)."""

_X, _R = layout.x, layout.r


def _inertia(quad_params: Mapping[str, Any]) -> Tuple[float, float, float]:
    off = [float(quad_params.get(k, 0.0)) for k in ("Ixy", "Iyz", "Ixz")]
    if any(v != 0.0 for v in off):
        raise ValueError(
            "quad_params: the law's model (1) has a diagonal inertia J, but Ixy, Iyz, Ixz = "
            f"{off[0]}, {off[1]}, {off[2]}; rotate the body frame to the principal axes first"
        )
    return float(quad_params["Ixx"]), float(quad_params["Iyy"]), float(quad_params["Izz"])


def geometry_from_rotorpy(quad_params: Mapping[str, Any]) -> RotorGeometry:
    """The vehicle's rotor geometry: ``rotor_pos`` (body x, y of each rotor, in the dict's order
    r1..r4), ``rotor_directions`` (the sign of each rotor's yaw moment) and the torque/thrust
    ratio ``k_m / k_eta``, as RotorPy's allocation ``f_to_TM`` uses them."""
    pos = quad_params["rotor_pos"]
    if int(quad_params.get("num_rotors", len(pos))) != 4 or len(pos) != 4:
        raise ValueError(f"quad_params: the law's allocation has four rotors, not {len(pos)}")
    xy = [[float(p[0]), float(p[1])] for p in pos.values()]
    spins = [float(s) for s in quad_params["rotor_directions"]]
    return RotorGeometry(xy, spins, float(quad_params["k_m"]) / float(quad_params["k_eta"]))


def rotor_limits_from_rotorpy(quad_params: Mapping[str, Any]) -> Tuple[float, float]:
    """Rotor-force limits (N) of the rotor-speed limits: ``k_eta * speed**2``."""
    k = float(quad_params["k_eta"])
    return k * float(quad_params["rotor_speed_min"]) ** 2, k * float(quad_params["rotor_speed_max"]) ** 2


def rotor_drag_from_rotorpy(quad_params: Mapping[str, Any], g: float = RP_G) -> Tuple[float, float, float]:
    """RotorPy's rotor drag (its "H force", ``-omega_i diag(k_d, k_d, k_z) v`` per rotor in the
    body frame) linearised at hover, as the law's earth-frame linear drag D (N s/m): the four
    rotors at the hover speed sqrt(m g / (4 k_eta)) give D = 4 omega_hover diag(k_d, k_d, k_z),
    exact for level flight at hover thrust. RotorPy's parasitic drag, quadratic in the
    airspeed, is left to the disturbance observer."""
    w_hover = math.sqrt(float(quad_params["mass"]) * g / (4.0 * float(quad_params["k_eta"])))
    kd, kz = float(quad_params.get("k_d", 0.0)), float(quad_params.get("k_z", 0.0))
    return 4.0 * w_hover * kd, 4.0 * w_hover * kd, 4.0 * w_hover * kz


REJOIN_ACCEL_MARGIN = 0.8
"""The share of the feasible offset acceleration that :func:`rejoin_accel` takes by default (as a
quadtrack scenario's ``[rejoin] accel`` default, quadtrack-sim's ``REJOIN_ACCEL_MARGIN``)."""


def rejoin_accel(
    quad_params: Mapping[str, Any],
    sup_acc: float = 0.0,
    sup_zdd: float = 0.0,
    margin: float = REJOIN_ACCEL_MARGIN,
) -> float:
    """The rejoin planner's ``accel`` (m/s^2) for a RotorPy vehicle, by the rule of a scenario's
    ``[rejoin]`` default: ``margin`` times the runtime's ``accel_budget``, min(g - sup|zd''|,
    4 f_max / m - g - sup|eta1d''|), with f_max of the rotor-speed limit
    (:func:`rotor_limits_from_rotorpy`) and g = 9.81. ``sup_acc`` = sup |eta1d''| (2-norm) and
    ``sup_zdd`` = sup |zd''| of the user's reference: zero at hover. ``ValueError`` where no plan
    is feasible (the bound is not positive)."""
    p = params_from_rotorpy(quad_params)
    a = rejoin_accel_budget(p, rotor_limits_from_rotorpy(quad_params)[1], sup_acc, sup_zdd, margin)
    if not a > 0.0:
        raise ValueError(
            f"rejoin_accel: no feasible plan, min(g - sup|zd''|, 4 f_max / m - g - sup|eta1d''|) x {margin} = {a} m/s^2"
        )
    return float(a)


def params_from_rotorpy(
    quad_params: Mapping[str, Any],
    gains: Optional[Mapping[str, Any]] = None,
    linear_drag: Any = None,
) -> Params:
    """The law's parameters for a RotorPy vehicle: m, J (diagonal, else ``ValueError``),
    g = 9.81, L = the mean rotor distance and Ca = k_m / k_eta (used by (66) only when the
    geometry is the paper's '+'; the controller allocates with the vehicle's own geometry),
    the gains (``PAPER_GAINS`` where not given) and the law's linear drag D: ``None`` for none
    (the paper's law), ``"rotor"`` for :func:`rotor_drag_from_rotorpy`, or three values."""
    p = Params.defaults()
    p["m"] = float(quad_params["mass"])
    p["g"] = RP_G
    p["J"] = list(_inertia(quad_params))
    p["L"] = float(np.mean([math.hypot(v[0], v[1]) for v in quad_params["rotor_pos"].values()]))
    p["Ca"] = float(quad_params["k_m"]) / float(quad_params["k_eta"])
    for name, v in {**PAPER_GAINS, **dict(gains or {})}.items():
        p[name] = v
    if isinstance(linear_drag, str):
        if linear_drag != "rotor":
            raise ValueError(f'linear_drag: expected None, "rotor" or three values, got {linear_drag!r}')
        p["D"] = list(rotor_drag_from_rotorpy(quad_params))
    elif linear_drag is not None:
        p["D"] = list(linear_drag)
    p.validate()
    return p


def law_state(state: Mapping[str, Any]) -> np.ndarray:
    """The law's state ``x`` (``layout.x``) of a RotorPy state dict."""
    x = np.empty(_X.size)
    x[_X["eta1"].slice] = state["x"]
    x[_X["v1"].slice] = state["v"]
    qi = np.asarray(state["q"], dtype=float)
    q = np.array([qi[3], qi[0], qi[1], qi[2]])
    n = math.sqrt(float(q @ q))
    if abs(n - 1.0) < 1e-3:
        q = q / n
    x[_X["q"].slice] = q
    x[_X["omega"].slice] = state["w"]
    return x


def law_reference(flat: Mapping[str, Any]) -> np.ndarray:
    """The law's reference sample ``r`` (``layout.r``) of a RotorPy flat-output dict (yaw and its
    derivatives default to zero where the trajectory gives none)."""
    r = np.empty(_R.size)
    for slot, key in (
        ("eta1d", "x"),
        ("eta1d_d1", "x_dot"),
        ("eta1d_d2", "x_ddot"),
        ("eta1d_d3", "x_dddot"),
        ("eta1d_d4", "x_ddddot"),
    ):
        r[_R[slot].slice] = flat[key]
    r[_R["psid"].offset] = float(flat.get("yaw", 0.0))
    r[_R["psid_d1"].offset] = float(flat.get("yaw_dot", 0.0))
    r[_R["psid_d2"].offset] = float(flat.get("yaw_ddot", 0.0))
    return r


def _quat_rotorpy(q: np.ndarray) -> np.ndarray:
    return np.array([q[1], q[2], q[3], q[0]])


class QuadtrackController:
    """quadtrack's flight controller as a RotorPy controller.

    Built from a RotorPy ``quad_params`` dict (inertia diagonal), the control ``period`` (s,
    RotorPy's ``t_step``; fixed: a call whose time step differs raises ``ValueError``), the gains
    (slot name to value; the paper's where not given) and the flight controller's options.
    Defaults: the disturbance observers (75) on (Kd1 = 5, Kd2 = 20) compensating the force in
    (39) and the moment, the law's linear drag D of RotorPy's rotor drag at hover
    (``linear_drag="rotor"``, :func:`rotor_drag_from_rotorpy`; ``None`` for the paper's law
    without drag), rotor limits from the vehicle's rotor-speed limits, and the vehicle's own
    rotor geometry.

    ``rejoin``: the rejoin reference in front of the law (``FlightController``'s ``rejoin``
    dict: ``accel`` required, e.g. :func:`rejoin_accel`; ``engage``, ``replan``, ``hold``,
    ``min_duration`` optional). ``None`` (the default): the law tracks the user's reference
    directly. ``rejoin_plans``: the plans made since the last :meth:`reset`. The logging keys
    below are evaluated at the user's reference, not at the plan in force.

    ``update(t, state, flat_output)`` returns RotorPy's command keys. The law flies through
    ``cmd_motor_speeds`` and ``cmd_motor_thrusts`` (the applied rotor forces, within the
    limits) and ``cmd_thrust``/``cmd_moment`` (their total thrust and moment): use the
    multirotor's ``cmd_motor_speeds``, ``cmd_motor_thrusts`` or ``cmd_ctbm`` abstraction. The other
    keys are filled for logging and are **not** the law's command (RotorPy would turn them into
    commands with its own PD loops): ``cmd_q`` the virtual attitude alpha_q (36), ``cmd_w`` the
    virtual angular velocity alpha_omega (59), ``cmd_v`` the virtual velocity alpha_v1 (21),
    ``cmd_acc`` Omega / m (39).

    With the observers on, each call first refines their propagation over the period just ended
    (``FlightController.refine_last_period``): a first-order hold of their inputs between the
    last measurement and this one, which removes the zero-order hold's bias (about Kd1 h / 2
    times m |v1'| in F_d_hat: 4 cm of tracking error at 100 Hz on a 1 m circle at 0.2 Hz, 0.7 mm
    with it, RotorPy's Hummingbird without aerodynamics).

    ``observer_input``: what the observers are propagated with over each period. ``"command"``
    (the default): the applied command, as on a vehicle that measures no rotor speed; a lagging
    motor's shortfall (RotorPy's first-order motor: 72 ms on the Crazyflie) then shows in
    F_d_hat and tau_d_hat, and compensating it tracks better (docs/ROTORPY.md measures both: on
    the Crazyflie the error fed the command is about a quarter of the error fed the rotor
    speeds). ``"rotor_speeds"``: the thrust and moment of the measured rotor speeds
    ``state['rotor_speeds']`` at the period's two ends (trapezoidal mean of the rotor forces),
    so that the estimates are of the external force and moment alone (e.g. to estimate the
    wind).

    ``check_derivatives``: compare each flat output's derivatives with central differences of
    the calls before and warn (``RuntimeWarning``, once per key) where they disagree: the law
    uses snap and yaw'' (SE3Control does not), so a trajectory that hands out wrong ones is
    flown wrong.
    """

    def __init__(
        self,
        quad_params: Mapping[str, Any],
        period: float,
        *,
        gains: Optional[Mapping[str, Any]] = None,
        disturbance_observer: Optional[Tuple[Any, Any]] = (5.0, 20.0),
        compensate_force: bool = True,
        compensate_moment: bool = True,
        velocity_observer: Optional[Tuple[Any, Any]] = None,
        rotor_limits: Optional[Tuple[float, float]] = None,
        geometry: Optional[RotorGeometry] = None,
        observer_input: str = "command",
        linear_drag: Any = "rotor",
        precision: str = "f64",
        variant: str = "exact",
        fallback: str = "hold_last",
        check_derivatives: bool = False,
        log_virtual: bool = True,
        rejoin: Optional[Mapping[str, float]] = None,
    ) -> None:
        if observer_input not in ("rotor_speeds", "command"):
            raise ValueError(f'observer_input: expected "rotor_speeds" or "command", got {observer_input!r}')
        self.params = params_from_rotorpy(quad_params, gains, linear_drag)
        self.geometry = geometry if geometry is not None else geometry_from_rotorpy(quad_params)
        self.rotor_limits = rotor_limits if rotor_limits is not None else rotor_limits_from_rotorpy(quad_params)
        self.period = float(period)
        self.k_eta = float(quad_params["k_eta"])
        self.mass = float(quad_params["mass"])
        self.observer_input = observer_input
        self.check_derivatives = check_derivatives
        self.log_virtual = log_virtual
        self.variant = variant
        self.rejoin = None if rejoin is None else dict(rejoin)
        self._compensate = compensate_force and disturbance_observer is not None
        self._observers = disturbance_observer is not None or velocity_observer is not None
        self._dtype = np.float32 if precision in ("f32", "float32") else np.float64
        self.controller = FlightController(
            self.params,
            self.period,
            variant=variant,
            precision=precision,
            velocity_observer=velocity_observer,
            disturbance_observer=disturbance_observer,
            compensate_force=compensate_force,
            compensate_moment=compensate_moment,
            rotor_limits=self.rotor_limits,
            geometry=self.geometry,
            fallback=fallback,
            rejoin=self.rejoin,
        )
        self.reset()

    @property
    def rejoin_plans(self) -> int:
        """Rejoin plans made since the last :meth:`reset` (0 without the rejoin reference)."""
        return self.controller.rejoin_plans

    def reset(self) -> None:
        """Forget the controller's state (observers, last command, time): the next call starts anew."""
        self.controller.reset()
        self._t: Optional[float] = None
        self._last: Optional[Tuple[np.ndarray, np.ndarray]] = None  # (x, rotor forces) at the last call
        self._flat_hist: list = []
        self._warned: set = set()
        self.last_step = None

    def _check_time(self, t: float) -> None:
        if self._t is not None:
            dt = t - self._t
            if not math.isclose(dt, self.period, rel_tol=1e-6, abs_tol=1e-12):
                raise ValueError(
                    f"QuadtrackController: called at t = {t} s, {dt} s after the last call, but its period "
                    f"is {self.period} s (fixed at construction; call reset() to start a new run)"
                )
        self._t = t

    def _rotor_forces(self, state: Mapping[str, Any]) -> np.ndarray:
        w = np.asarray(state["rotor_speeds"], dtype=float)
        return self.k_eta * w * np.abs(w)

    def _refine(self, x: np.ndarray, state: Mapping[str, Any]) -> None:
        """The observers over the last period: a first-order hold of their inputs between the
        last measurement and this one and, with ``observer_input="rotor_speeds"``, the thrust
        and moment of the rotor forces measured at the period's two ends (trapezoidal mean)."""
        if self._last is None:
            return
        x_prev, f_prev = self._last
        dt = self._dtype
        if self.observer_input == "rotor_speeds" and f_prev is not None and "rotor_speeds" in state:
            f, tau = self.geometry.wrench(0.5 * (f_prev + self._rotor_forces(state)))
            self.controller.refine_last_period(x_prev.astype(dt), x.astype(dt), f, tau)
        else:
            self.controller.refine_last_period(x_prev.astype(dt), x.astype(dt))

    def _derivative_check(self, t: float, flat: Mapping[str, Any]) -> None:
        self._flat_hist.append({k: np.array(v, dtype=float) for k, v in flat.items()})
        if len(self._flat_hist) < 3:
            return
        a, mid, b = self._flat_hist[-3:]
        self._flat_hist = self._flat_hist[-2:]
        for lower, upper, fd, err in _central_differences(a, mid, b, self.period):
            if err > _fd_tolerance(mid[upper]) and upper not in self._warned:
                self._warned.add(upper)
                warnings.warn(
                    f"flat output {upper!r} at t = {t - self.period:.6g} s is {mid[upper]!r}, but the "
                    f"central difference of {lower!r} gives {fd!r}: the trajectory's derivatives are "
                    "not those of its position, and the law uses them (see quadtrack.rotorpy.corrected)",
                    RuntimeWarning,
                    stacklevel=3,
                )

    def update(self, t: float, state: Mapping[str, Any], flat_output: Mapping[str, Any]) -> Dict[str, Any]:
        """One control period at time ``t``: RotorPy's command keys (see the class docs)."""
        self._check_time(float(t))
        x = law_state(state)
        r = law_reference(flat_output)
        if self.check_derivatives:
            self._derivative_check(float(t), flat_output)
        if self._observers:
            self._refine(x, state)
        s = self.controller.step(x.astype(self._dtype), r.astype(self._dtype))
        self.last_step = s
        rotors = s.rotors
        self._last = (x, self._rotor_forces(state) if "rotor_speeds" in state else None)
        speeds = np.sign(rotors) * np.sqrt(np.abs(rotors) / self.k_eta)
        out = {
            "cmd_motor_speeds": speeds,
            "cmd_motor_thrusts": rotors,
            "cmd_thrust": s.f,
            "cmd_moment": s.tau,
        }
        out.update(self._virtual(x, r, s))
        return out

    def _virtual(self, x: np.ndarray, r: np.ndarray, s) -> Dict[str, Any]:
        """The logging keys (not the law's command)."""
        q = x[_X["q"].slice]
        keep = {"cmd_q": _quat_rotorpy(q), "cmd_w": x[_X["omega"].slice].copy(),
                "cmd_v": x[_X["v1"].slice].copy(), "cmd_acc": np.array([0.0, 0.0, RP_G])}
        if not (self.log_virtual and s.ok):
            return keep
        xs = x.copy()
        xs[_X["v1"].slice] = s.v1
        fd = s.f_d_hat if self._compensate else None
        try:
            o = evaluate(xs, r, self.params, fd, variant=self.variant)
        except PointError:
            return keep
        return {
            "cmd_q": _quat_rotorpy(o["alpha_q"]),
            "cmd_w": o["alpha_omega"],
            "cmd_v": o["alpha_v1"],
            "cmd_acc": o["Omega"] / self.mass,
        }


_DERIVATIVE_PAIRS = (
    ("x", "x_dot"),
    ("x_dot", "x_ddot"),
    ("x_ddot", "x_dddot"),
    ("x_dddot", "x_ddddot"),
    ("yaw", "yaw_dot"),
    ("yaw_dot", "yaw_ddot"),
)


def _central_differences(a: Mapping[str, Any], mid: Mapping[str, Any], b: Mapping[str, Any], h: float):
    """For each derivative that flat outputs ``a``, ``mid``, ``b`` (at t - h, t, t + h) hand out:
    (the one below, the derivative, the central difference of the one below at t, the largest
    |difference - derivative|); yaw's difference wrapped to (-pi, pi]."""
    for lower, upper in _DERIVATIVE_PAIRS:
        if lower not in a or upper not in mid:
            continue
        d = np.asarray(b[lower], dtype=float) - np.asarray(a[lower], dtype=float)
        if lower == "yaw":
            d = (d + np.pi) % (2 * np.pi) - np.pi
        fd = d / (2 * h)
        yield lower, upper, fd, float(np.max(np.abs(fd - np.asarray(mid[upper], dtype=float))))


def _fd_tolerance(value: np.ndarray) -> float:
    """Where a central difference and a derivative are said to disagree: 1 % of the value plus
    1e-2 in its unit, far above a central difference's own error h^2/6 |f'''| on the smooth
    trajectories RotorPy ships (about 1e-4 at h = 10 ms) and far below a wrong sign."""
    return 1e-2 * max(1.0, float(np.max(np.abs(value))))


def derivative_report(trajectory, t0: float, t1: float, n: int = 200, h: float = 1e-4) -> Dict[str, Tuple[float, float]]:
    """For each derivative of a trajectory (``x_dot`` .. ``x_ddddot``, ``yaw_dot``, ``yaw_ddot``):
    the largest |central difference of the one below - the value given| over ``n`` times in
    [t0, t1], and the time where it is largest. The central difference's own error is
    h^2/6 |next derivative| (1e-9 for h = 1e-4 on RotorPy's trajectories): anything above 1e-6 is
    a wrong derivative. Stateful yaw helpers (ForwardYaw) are evaluated in time order."""
    worst: Dict[str, Tuple[float, float]] = {}
    for t in np.linspace(t0, t1, n):
        a, mid, b = trajectory.update(t - h), trajectory.update(t), trajectory.update(t + h)
        for _, upper, _, err in _central_differences(a, mid, b, h):
            if err > worst.get(upper, (-1.0, 0.0))[0]:
                worst[upper] = (err, float(t))
    return worst


class corrected:
    """A RotorPy trajectory with the derivatives it gets wrong replaced by the right ones
    (measured with :func:`derivative_report`; docs/ROTORPY.md lists them):

    * ``ThreeDCircularTraj``: the z jerk has the wrong sign (it is +r w^3 cos(w t), the
      derivative of -r w^2 sin(w t) is -r w^3 cos(w t)); with ``yaw_bool`` yaw'' has the wrong
      sign;
    * ``TwoDLissajous`` with ``yaw_bool``: yaw'' is pi^3/4 cos(pi t), the derivative of
      yaw' = pi^2/4 cos(pi t) is -pi^3/4 sin(pi t);
    * ``MinSnap``: after the last keyframe the snap of the last segment is held while the
      position, velocity, acceleration and jerk are held at rest: snap is zero there;
    * ``ForwardYaw`` (``yaw_traj='forward'``): yaw' is a backward difference of the previous
      call and yaw'' is zero; both are replaced by the derivatives of atan2(vy, vx).

    Other trajectories pass through unchanged.
    """

    def __init__(self, trajectory) -> None:
        self.trajectory = trajectory
        self.kind = type(trajectory).__name__
        yaw_traj = getattr(trajectory, "_yaw_traj", None)
        self.forward_yaw = yaw_traj is not None and type(yaw_traj).__name__ == "ForwardYaw"

    def update(self, t: float) -> Dict[str, Any]:
        tr = self.trajectory
        out = dict(tr.update(t))
        custom_yaw = getattr(tr, "_yaw_traj", None) is not None
        if self.kind == "ThreeDCircularTraj":
            w, rad = tr.omega, tr.radius
            jerk = np.array(out["x_dddot"], dtype=float)
            jerk[2] = -rad[2] * w[2] ** 3 * np.cos(w[2] * t)
            out["x_dddot"] = jerk
            if tr.yaw_bool and not custom_yaw:
                out["yaw_ddot"] = -0.8 * 2.5**2 * np.pi / 2 * np.sin(2.5 * t)
        elif self.kind == "TwoDLissajous":
            if tr.yaw_bool and not custom_yaw:
                out["yaw_ddot"] = -(np.pi**3) / 4 * np.sin(np.pi * t)
        elif self.kind == "MinSnap":
            if t >= tr.t_keyframes[-1]:
                out["x_ddddot"] = np.zeros(3)
        if self.forward_yaw:
            v = np.asarray(out["x_dot"], float)
            a = np.asarray(out["x_ddot"], float)
            j = np.asarray(out["x_dddot"], float)
            s2 = v[0] ** 2 + v[1] ** 2
            if s2 > tr._yaw_traj.speed_threshold**2:
                num = v[0] * a[1] - v[1] * a[0]
                dnum = v[0] * j[1] - v[1] * j[0]
                ds2 = 2 * (v[0] * a[0] + v[1] * a[1])
                out["yaw_dot"] = num / s2
                out["yaw_ddot"] = (dnum * s2 - num * ds2) / s2**2
            else:
                out["yaw_dot"], out["yaw_ddot"] = 0.0, 0.0
        return out


# ------------------------------------------------------------------------------------------
# Flying a RotorPy multirotor (needs rotorpy)
# ------------------------------------------------------------------------------------------


def start_on(trajectory, params: Params, t0: float = 0.0) -> Dict[str, np.ndarray]:
    """A RotorPy initial state exactly on the trajectory at ``t0`` for the law: position and
    velocity of the reference, the attitude alpha_q (36) and body rate alpha_omega (59) the law
    asks for there, and the rotor speeds of the law's rotor forces (``rotor_speeds`` are filled
    by :func:`fly`, which knows the vehicle)."""
    flat = trajectory.update(t0)
    r = law_reference(flat)
    x = np.zeros(_X.size)
    x[_X["eta1"].slice] = flat["x"]
    x[_X["v1"].slice] = flat["x_dot"]
    x[_X["q"].slice] = [1.0, 0.0, 0.0, 0.0]
    q = evaluate(x, r, params)["alpha_q"]
    x[_X["q"].slice] = q
    w = evaluate(x, r, params)["alpha_omega"]
    return {
        "x": np.array(flat["x"], dtype=float),
        "v": np.array(flat["x_dot"], dtype=float),
        "q": _quat_rotorpy(q),
        "w": np.array(w),
        "wind": np.zeros(3),
    }


def fly(
    quad_params: Mapping[str, Any],
    controller,
    trajectory,
    t_final: float,
    t_step: float = 0.01,
    *,
    initial_state: Optional[Mapping[str, Any]] = None,
    aero: bool = True,
    instant_motors: bool = False,
    wind=None,
    integrator_kwargs: Optional[Mapping[str, Any]] = None,
    diverged_error: float = 50.0,
    seed: Optional[int] = None,
) -> Dict[str, Any]:
    """Flies ``controller`` (anything with RotorPy's ``update(t, state, flat)``) on RotorPy's
    ``Multirotor`` of ``quad_params`` along ``trajectory`` for ``t_final`` s at ``t_step``, the
    command held over each step (``cmd_motor_speeds`` abstraction). ``initial_state``: a RotorPy
    state dict; by default :func:`start_on` the trajectory, with the law's D of RotorPy's rotor
    drag when ``aero`` (the attitude that flies the reference's acceleration against that drag;
    without it an on-reference start is off by the drag's tilt and the first seconds show a
    transient). ``aero``: RotorPy's
    aerodynamics (parasitic and rotor drag); ``instant_motors``: the rotor speeds are the command
    at once (no motor lag); ``wind``: a RotorPy wind profile (``update(t, x)``). The ground is
    off (references may pass below z = 0). Stops early, ``status = "diverged"``, when the
    position error exceeds ``diverged_error`` m or the state is not finite.

    Returns ``t``, ``x``, ``x_ref``, ``error`` (|x - x_ref| per sample), ``rotor_speeds``,
    ``saturated`` (fraction of steps with a rotor command at a rotor-speed limit), ``status``
    (``"complete"`` or ``"diverged"``) and ``update_time`` (mean seconds per controller call).
    """
    import time

    from rotorpy.vehicles.multirotor import Multirotor

    if seed is not None:
        np.random.seed(seed)
    qp = dict(quad_params)
    if initial_state is None:
        # On the trajectory as this vehicle flies it: with the aerodynamics on, the attitude
        # leans against its rotor drag (D at hover, rotor_drag_from_rotorpy) as well.
        initial_state = start_on(trajectory, params_from_rotorpy(qp, linear_drag="rotor" if aero else None))
    state = {k: np.array(v, dtype=float) for k, v in initial_state.items()}
    state.setdefault("wind", np.zeros(3))
    kwargs = dict(integrator_kwargs or {"method": "RK45"})
    vehicle = Multirotor(qp, initial_state=state, control_abstraction="cmd_motor_speeds",
                         aero=aero, enable_ground=False, integrator_kwargs=kwargs)
    lo, hi = float(qp["rotor_speed_min"]), float(qp["rotor_speed_max"])
    if "rotor_speeds" not in state:
        # The speeds the first command asks for: a start without a motor transient.
        flat = trajectory.update(0.0)
        probe = controller.update(0.0, {**state, "rotor_speeds": np.zeros(4)}, flat)
        state["rotor_speeds"] = np.clip(np.asarray(probe["cmd_motor_speeds"], float), lo, hi)
        if hasattr(controller, "reset"):
            controller.reset()
    n = int(round(t_final / t_step))
    ts, xs, refs, speeds = [], [], [], []
    sat = 0
    spent = 0.0
    status = "complete"
    for k in range(n + 1):
        t = k * t_step
        if wind is not None:
            state["wind"] = np.asarray(wind.update(t, state["x"]), dtype=float)
        flat = trajectory.update(t)
        err = float(np.linalg.norm(state["x"] - flat["x"]))
        ts.append(t)
        xs.append(state["x"].copy())
        refs.append(np.array(flat["x"], dtype=float))
        speeds.append(state["rotor_speeds"].copy())
        if not np.isfinite(err) or err > diverged_error:
            status = "diverged"
            break
        if k == n:
            break
        c0 = time.perf_counter()
        cmd = controller.update(t, state, flat)
        spent += time.perf_counter() - c0
        w_cmd = np.asarray(cmd["cmd_motor_speeds"], dtype=float)
        if np.any(w_cmd <= lo + 1e-9) or np.any(w_cmd >= hi - 1e-9):
            sat += 1
        if instant_motors:
            state = {**state, "rotor_speeds": np.clip(w_cmd, lo, hi)}
        state = vehicle.step(state, {"cmd_motor_speeds": w_cmd}, t_step)
    x = np.array(xs)
    ref = np.array(refs)
    return {
        "t": np.array(ts),
        "x": x,
        "x_ref": ref,
        "error": np.linalg.norm(x - ref, axis=1),
        "rotor_speeds": np.array(speeds),
        "saturated": sat / max(len(ts) - 1, 1),
        "status": status,
        "update_time": spent / max(len(ts) - 1, 1),
    }


def rms(run: Mapping[str, Any], t_from: float) -> float:
    """RMS position error of a run of :func:`fly` from ``t_from`` on."""
    e = run["error"][run["t"] >= t_from]
    return float(np.sqrt(np.mean(e**2))) if len(e) else float("nan")


# ------------------------------------------------------------------------------------------
# The paper's vehicle and reference, for RotorPy
# ------------------------------------------------------------------------------------------


def paper_vehicle(template: Mapping[str, Any]) -> Dict[str, Any]:
    """The paper's Section 6 vehicle (m = 0.5 kg, J = diag(5, 5, 9) 1e-3 kg m^2, the '+' layout
    of (3) with L = 0.25 m and Ca = 0.05 m) as a RotorPy ``quad_params`` dict, with the
    aerodynamic coefficients, thrust coefficient k_eta, motor time constant and rotor-speed
    limits of ``template`` (e.g. RotorPy's ``hummingbird_params``); k_m = Ca k_eta."""
    qp = dict(template)
    p = Params.paper()
    l, ca = float(p["L"][0]), float(p["Ca"][0])
    j = p["J"]
    qp.update(
        mass=float(p["m"][0]),
        Ixx=float(j[0]), Iyy=float(j[1]), Izz=float(j[2]), Ixy=0.0, Iyz=0.0, Ixz=0.0,
        num_rotors=4,
        # (3): rotor 1 at +x, 2 at -y, 3 at -x, 4 at +y; rotors 1 and 3 give -Ca f of yaw moment.
        rotor_pos={
            "r1": np.array([l, 0.0, 0.0]),
            "r2": np.array([0.0, -l, 0.0]),
            "r3": np.array([-l, 0.0, 0.0]),
            "r4": np.array([0.0, l, 0.0]),
        },
        rotor_directions=np.array([-1, 1, -1, 1]),
        k_m=ca * float(template["k_eta"]),
    )
    return qp


class PaperHelix:
    """The paper's Section 6 reference as a RotorPy trajectory: eta1d = [10 sin(0.01 t),
    10 cos(0.01 t), 0.1 t], psid = 0.01 t, with exact derivatives up to snap and yaw''."""

    def __init__(self, radius: float = 10.0, rate: float = 0.01, climb: float = 0.1, yaw_rate: float = 0.01):
        self.radius, self.rate, self.climb, self.yaw_rate = radius, rate, climb, yaw_rate

    def update(self, t: float) -> Dict[str, Any]:
        a, w = self.radius, self.rate
        s, c = math.sin(w * t), math.cos(w * t)
        return {
            "x": np.array([a * s, a * c, self.climb * t]),
            "x_dot": np.array([a * w * c, -a * w * s, self.climb]),
            "x_ddot": np.array([-a * w**2 * s, -a * w**2 * c, 0.0]),
            "x_dddot": np.array([-a * w**3 * c, a * w**3 * s, 0.0]),
            "x_ddddot": np.array([a * w**4 * s, a * w**4 * c, 0.0]),
            "yaw": self.yaw_rate * t,
            "yaw_dot": self.yaw_rate,
            "yaw_ddot": 0.0,
        }


PAPER_START: Dict[str, np.ndarray] = {
    "x": np.array([5.0, 1.0, 1.0]),
    "v": np.zeros(3),
    # The paper's q0 = [0.883, 0.3, -0.2, -0.3] (scalar first), normalised, as [i, j, k, w].
    "q": np.array([0.3, -0.2, -0.3, 0.883]) / np.linalg.norm([0.883, 0.3, -0.2, -0.3]),
    "w": np.zeros(3),
    "wind": np.zeros(3),
}
"""The paper's Section 6 initial state, in RotorPy's convention."""
