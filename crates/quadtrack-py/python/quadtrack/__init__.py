"""quadtrack: generated, verified code of K. D. Do's global tracking law for quadrotors.

K. D. Do, "Global tracking control of quadrotor VTOL aircraft in three-dimensional space";
equation numbers are the paper's. This package is a thin layer over quadtrack's Rust crates:

* :mod:`quadtrack.layout`: every input slot of the law (name, size, unit, meaning, range,
  default, Section 6 value), from the generated layout;
* :class:`Params`: the parameter vector p, read and set by slot name, validated;
* :func:`evaluate`: every named output of the law's step at one point or a batch;
* :class:`FlightController`: the deployable controller with its observers (68), (75), rotor
  limits, the vehicle's rotor geometry (:class:`RotorGeometry`) and fallback, one ``step`` per
  control period, optionally with the rejoin reference in front (``rejoin=``, its ``accel`` bound
  by :func:`rejoin_accel_budget`);
* :mod:`quadtrack.rotorpy`: a drop-in RotorPy controller.

Conventions (the law's): q = [q0, q1, q2, q3], scalar first, body to earth; omega the body rate;
earth frame z up; the state ``x`` and the reference ``r`` are laid out as ``layout.x`` and
``layout.r``.
"""

from __future__ import annotations

from typing import Dict, Optional, Union

import numpy as np

from . import layout
from ._quadtrack import (
    QUATERNION_NORM_TOLERANCE,
    FlightController,
    Params,
    PointError,
    RotorGeometry,
    Step,
    rejoin_accel_budget,
)
from ._quadtrack import evaluate as _evaluate

__all__ = [
    "layout",
    "Params",
    "evaluate",
    "FlightController",
    "RotorGeometry",
    "Step",
    "PointError",
    "QUATERNION_NORM_TOLERANCE",
    "rejoin_accel_budget",
]

__version__ = "0.1.0"

ArrayLike = Union[np.ndarray, "list[float]", "tuple[float, ...]"]


def _as_float64(v: ArrayLike, what: str) -> np.ndarray:
    """A NumPy array passes as it is (its dtype is checked by the native layer: float64 only);
    a list or tuple of numbers becomes a float64 array."""
    if isinstance(v, np.ndarray):
        return v
    if isinstance(v, (list, tuple)):
        return np.asarray(v, dtype=np.float64)
    raise TypeError(f"{what}: expected a numpy array of dtype float64 or a list of numbers, got {type(v).__name__}")


def evaluate(
    x: ArrayLike,
    r: ArrayLike,
    params: Params,
    f_d_hat: Optional[ArrayLike] = None,
    variant: str = "exact",
    precision: str = "f64",
) -> Dict[str, Union[float, np.ndarray]]:
    """Every named output of the law's step (as ``quadtrack eval``): ``Omega`` (39), ``f`` (42),
    ``alpha_phi``, ``alpha_theta`` (44)-(45), ``alpha_q`` (36), ``chi`` (50), ``z0``, ``zbar``
    (52), ``alpha_omega`` (59), ``alpha_omega_dot``, ``omega_e`` (48), ``tau`` (63), ``rotors``
    (66), ``eta1e``, ``v1e``, ``alpha_v1`` (17), (21), ``Delta`` (22) and ``det_G1`` (27).

    ``x`` has shape (13,) or (n, 13) (``layout.x``), ``r`` (18,) or (n, 18) (``layout.r``),
    ``f_d_hat`` (3,) or (n, 3) (None: zero); an input of one row is used for every point of a
    batch. float64 arrays (lists are converted; other dtypes raise ``TypeError``, other shapes
    ``ValueError``). A batch is evaluated with the GIL released. For one point, an output of one
    entry is a float and the others 1-D arrays; for a batch, arrays of n rows.

    ``variant``: ``"exact"`` or ``"paper"`` (the literal (62)-(63)); ``precision``: ``"f64"`` or
    ``"f32"`` (the law evaluated in single precision, outputs widened to float64).

    Raises :class:`PointError` (a ``ValueError``) at the first point where the law cannot be
    evaluated: a non-finite input, |q| off 1 by more than ``QUATERNION_NORM_TOLERANCE``,
    Omega_3 <= 0, det G1 <= 0, a non-finite result. Its ``index`` is the point's row (None for a
    single point) and ``field`` the input or quantity (e.g. ``"q"``, ``"eta1d_d2[1]"``,
    ``"Omega_3"``).
    """
    fd = None if f_d_hat is None else _as_float64(f_d_hat, "f_d_hat")
    return _evaluate(_as_float64(x, "x"), _as_float64(r, "r"), params, fd, variant, precision)
