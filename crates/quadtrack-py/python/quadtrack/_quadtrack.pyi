"""Type stubs of the native module (the public API is re-exported by ``quadtrack``)."""

from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

QUATERNION_NORM_TOLERANCE: float
"""Largest accepted deviation of |q| from 1 (1e-6)."""

Values = Union[float, Sequence[float], npt.NDArray[np.float64]]
Gains = Tuple[Values, Values]

class PointError(ValueError):
    """A point of ``evaluate`` where the law cannot be evaluated."""

    index: Optional[int]
    """The point's row in the batch (None for a single point)."""
    field: str
    """The input or quantity at fault, e.g. ``"q"``, ``"eta1d_d2[1]"``, ``"Omega_3"``."""

def layout_table() -> List[Dict[str, Any]]:
    """Every input of the law with its slots, as dicts (wrapped by ``quadtrack.layout``)."""

def slot_admits(name: str, v: float) -> bool:
    """Whether ``v`` lies in the valid range of the slot called ``name``."""

def output_names() -> List[Tuple[str, int]]:
    """The outputs of ``evaluate`` in order, with their sizes."""

def evaluate(
    x: npt.NDArray[np.float64],
    r: npt.NDArray[np.float64],
    params: "Params",
    f_d_hat: Optional[npt.NDArray[np.float64]] = None,
    variant: str = "exact",
    precision: str = "f64",
) -> Dict[str, Union[float, npt.NDArray[np.float64]]]:
    """Every named output of the law's step (see ``quadtrack.evaluate``)."""

def rejoin_accel_budget(
    params: "Params", f_max: float, sup_acc: float = 0.0, sup_zdd: float = 0.0, margin: float = 1.0
) -> float:
    """The largest offset acceleration ``accel`` (m/s^2) of the rejoin planner that keeps a plan
    feasible, times ``margin`` (``quadtrack::rejoin::accel_budget``): min(g - sup_zdd,
    4 f_max / m - g - sup_acc), condition (6) along the plan and the feedforward thrust within
    the four rotors' total 4 f_max (N per rotor); ``sup_acc`` = sup |eta1d''| (2-norm) and
    ``sup_zdd`` = sup |zd''| of the user's reference. Not positive: no feasible plan."""

class Params:
    """The law's parameter vector p (vehicle and gains), read and set by slot name.

    Setting refuses an unknown slot (``KeyError``), a wrong number of values and a value out of
    the slot's range (``ValueError`` naming the slot and entry); nothing is changed then.
    """

    @staticmethod
    def paper() -> "Params":
        """The paper's Section 6 (slots without a Section 6 value at their defaults)."""
    @staticmethod
    def defaults() -> "Params":
        """Every slot at its default; slots without one are unset until set."""
    @staticmethod
    def from_array(p: npt.NDArray[np.float64]) -> "Params":
        """The parameters of a whole vector p (``layout.p.size`` float64 entries), validated."""
    @staticmethod
    def names() -> List[str]:
        """The slot names of p, in order."""
    def set(self, name: str, values: Values) -> None:
        """Sets slot ``name``: one number for every entry, or one per entry."""
    def get(self, name: str) -> npt.NDArray[np.float64]:
        """The entries of slot ``name``."""
    def __getitem__(self, name: str) -> npt.NDArray[np.float64]: ...
    def __setitem__(self, name: str, values: Values) -> None: ...
    def with_(self, **slots: Values) -> "Params":
        """A copy with the given slots set, e.g. ``Params.paper().with_(K1=0.8, k3=10)``."""
    def to_array(self) -> npt.NDArray[np.float64]:
        """The whole vector p, in the layout's order."""
    def validate(self) -> None:
        """Checks every entry against its slot's range (``ValueError`` naming the first bad one)."""
    def __eq__(self, other: object) -> bool: ...

class RotorGeometry:
    """Four rotors' body positions, spin directions and torque/thrust ratio: the allocation
    (3)/(66) generalised to any layout, with its exact inverse."""

    def __init__(self, positions: Sequence[Sequence[float]], spins: Sequence[float], ratio: float) -> None:
        """``positions``: 4 rows of body (x, y) (m; x forward, y left, z up); ``spins``: +1 or -1,
        the sign of each rotor's yaw moment per newton of thrust; ``ratio``: yaw moment per
        newton (m; the paper's Ca, RotorPy's k_m / k_eta). A singular or badly conditioned
        geometry raises ``ValueError``."""
    @staticmethod
    def plus(l: float, ca: float) -> "RotorGeometry":
        """The paper's '+' layout of (3): rotor 1 at +x, 2 at -y, 3 at -x, 4 at +y."""
    def wrench(self, forces: Sequence[float]) -> Tuple[float, npt.NDArray[np.float64]]:
        """Total thrust (N) and body moment (N m) of four rotor forces, (3)."""
    def forces(self, f: float, tau: Sequence[float]) -> npt.NDArray[np.float64]:
        """The four rotor forces of a thrust and moment, the exact inverse (66)."""

class Step:
    """What one step of the flight controller did, and the command to apply."""

    status: str
    """``"ok"``, ``"saturated"`` (a rotor force clamped) or ``"fallback"``."""
    ok: bool
    """Whether the law's own command is applied (``"ok"`` or ``"saturated"``)."""
    error: Optional[str]
    """Why the step fell back (None otherwise)."""
    error_field: Optional[str]
    """The input or quantity at fault on a fallback, e.g. ``"q"``, ``"eta1[0]"``, ``"Omega_3"``."""
    f: float
    """Applied total thrust (N)."""
    tau: npt.NDArray[np.float64]
    """Applied body moment (N m)."""
    rotors: npt.NDArray[np.float64]
    """Applied rotor forces (N), within the limits."""
    law_rotors: npt.NDArray[np.float64]
    """The law's rotor forces before clamping (the fallback's on a failed step)."""
    v1: npt.NDArray[np.float64]
    """The velocity the law used (measured, or v1_hat of (68))."""
    eta1_hat: npt.NDArray[np.float64]
    """eta1_hat of (68) at this sample (the measured eta1 when the velocity observer is off)."""
    f_d_hat: npt.NDArray[np.float64]
    """F_d_hat of (75) (zero when off)."""
    tau_d_hat: npt.NDArray[np.float64]
    """tau_d_hat of (75) (zero when off)."""

class FlightController:
    """The deployable flight controller: the law with the observers of Section 5, rotor limits
    and a fallback, one ``step`` per control period, in float64 or float32."""

    period: float
    """The control period (s)."""
    precision: str
    """``"f64"`` or ``"f32"``."""
    rejoin_plans: int
    """Rejoin plans made so far (0 without the rejoin reference)."""

    def __init__(
        self,
        params: Params,
        period: float,
        *,
        variant: str = "exact",
        precision: str = "f64",
        velocity_observer: Optional[Gains] = None,
        disturbance_observer: Optional[Gains] = None,
        compensate_force: bool = False,
        compensate_moment: bool = False,
        initial_velocity_estimate: Optional[Values] = None,
        rotor_limits: Tuple[float, float] = (0.0, float("inf")),
        geometry: Optional[RotorGeometry] = None,
        fallback: str = "hold_last",
        rejoin: Optional[Mapping[str, float]] = None,
    ) -> None:
        """Options as the Rust ``flight::Options``: ``velocity_observer=(K01, K02)`` of (68)
        (output feedback), ``disturbance_observer=(Kd1, Kd2)`` of (75) (each a number for every
        axis or three), ``compensate_force`` (F_d_hat in (39)), ``compensate_moment`` (tau_d_hat
        subtracted from (63)), ``rotor_limits`` (N), ``geometry`` (None: the paper's '+' of L and
        Ca), ``fallback`` (``"hold_last"`` or ``"level_hover"``), ``rejoin`` (the rejoin
        reference in front of the controller, ``quadtrack::rejoin::RejoinFlight``: a dict of
        ``engage`` (m, default 1), ``replan`` (m, default 2), ``hold`` (s, default 1), ``accel``
        (m/s^2, required: the bound on the planned offset's acceleration, below
        min(g - sup|zd''|, 4 f_max / m - g - sup|eta1d''|)) and ``min_duration`` (s, default 2);
        its clock is the step count times the period). A bad option raises ``ValueError`` naming
        it."""
    def step(self, x: npt.NDArray[Any], r: npt.NDArray[Any]) -> Step:
        """One control period from the measured state ``x`` (shape (13,), ``layout.x``) and the
        reference sample ``r`` (shape (18,), ``layout.r``), both of the controller's dtype
        (float64, or float32 for ``precision="f32"``): a wrong shape raises ``ValueError``, a wrong
        dtype ``TypeError``; a bad measurement is a ``"fallback"`` status."""
    def refine_last_period(
        self,
        x_prev: npt.NDArray[Any],
        x_next: npt.NDArray[Any],
        f: Optional[float] = None,
        tau: Optional[Sequence[float]] = None,
    ) -> None:
        """Refines the observers' propagation over the last period once the next measurement is
        known: a first-order hold of the disturbance observers' (75) inputs (thrust direction,
        velocity, body rate) between ``x_prev`` (the measurement the last ``step`` was given)
        and ``x_next`` instead of the zero-order hold (whose bias is about Kd h / 2 times their
        change per period), and, with ``f`` and ``tau``, the thrust and moment actually applied
        (e.g. of measured rotor speeds) instead of the command. Call once per period, before the
        next ``step``; no effect when the observers are off or the last step could not use its
        measurement."""
    def reset(self) -> None:
        """Forgets the observers' state: the next good measurement starts them again."""
    def eta1_hat(self) -> npt.NDArray[np.float64]:
        """eta1_hat of (68) for the next sample."""
