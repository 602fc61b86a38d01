"""The law's inputs slot by slot, as the generated layout declares them (not retyped here).

Four inputs: ``x`` (the state), ``r`` (the reference sample), ``p`` (parameters and gains) and
``F_d_hat`` (a disturbance-force estimate). Each is an :class:`Input` whose slots are
:class:`Slot` objects::

    >>> from quadtrack import layout
    >>> layout.x.size, layout.x["q"].slice
    (13, slice(6, 10, None))
    >>> layout.p["K1"].paper
    (0.5, 0.5, 0.5)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Iterator, Optional, Tuple

from . import _quadtrack

__all__ = ["Slot", "Input", "x", "r", "p", "F_d_hat", "INPUTS", "slot", "OUTPUTS"]


@dataclass(frozen=True)
class Slot:
    """One named part of an input vector."""

    name: str
    """Name, unique over all inputs (as scenario files and ``quadtrack eval`` write it)."""
    input: str
    """The input it belongs to: ``x``, ``r``, ``p`` or ``F_d_hat``."""
    offset: int
    """First entry within the input."""
    size: int
    """Number of entries."""
    unit: str
    """Unit (``1``: dimensionless)."""
    doc: str
    """Meaning, with the paper's equation."""
    group: str
    """Which table of a scenario file holds the slot (``vehicle``, ``gains``; empty otherwise)."""
    min: Optional[float]
    """Lower bound of every entry (None: unbounded)."""
    min_inclusive: bool
    """Whether ``min`` itself is allowed."""
    max: Optional[float]
    """Upper bound of every entry (None: unbounded)."""
    max_inclusive: bool
    """Whether ``max`` itself is allowed."""
    default: Optional[float]
    """Value of every entry where a user omits the slot (None: must be given)."""
    paper: Optional[Tuple[float, ...]]
    """The values of the paper's Section 6, one per entry (None: none given)."""

    @property
    def slice(self) -> slice:
        """The slot's entries within its input: ``x[layout.x["q"].slice]``."""
        return slice(self.offset, self.offset + self.size)

    def admits(self, v: float) -> bool:
        """Whether ``v`` lies in the slot's valid range (NaN never does): the layout's own
        ``Slot::admits`` (an unbounded end admits infinity, which parameter checks refuse apart)."""
        return _quadtrack.slot_admits(self.name, float(v))


@dataclass(frozen=True)
class Input:
    """One input vector of the law: its name, size, meaning and slots in order."""

    name: str
    size: int
    doc: str
    slots: Tuple[Slot, ...]

    def __getitem__(self, name: str) -> Slot:
        for s in self.slots:
            if s.name == name:
                return s
        raise KeyError(f"{self.name} has no slot {name!r} (slots: {', '.join(self.names)})")

    def __contains__(self, name: object) -> bool:
        return any(s.name == name for s in self.slots)

    def __iter__(self) -> Iterator[Slot]:
        return iter(self.slots)

    def __len__(self) -> int:
        return len(self.slots)

    @property
    def names(self) -> Tuple[str, ...]:
        """The slots' names, in order."""
        return tuple(s.name for s in self.slots)


def _input(d: dict) -> Input:
    slots = tuple(
        Slot(
            name=s["name"],
            input=s["input"],
            offset=s["offset"],
            size=s["size"],
            unit=s["unit"],
            doc=s["doc"],
            group=s["group"],
            min=s["min"][0],
            min_inclusive=s["min"][1],
            max=s["max"][0],
            max_inclusive=s["max"][1],
            default=s["default"],
            paper=None if s["paper"] is None else tuple(s["paper"]),
        )
        for s in d["slots"]
    )
    return Input(name=d["name"], size=d["size"], doc=d["doc"], slots=slots)


INPUTS: Dict[str, Input] = {d["name"]: _input(d) for d in _quadtrack.layout_table()}
"""Every input of the law by name."""

x: Input = INPUTS["x"]
"""The state [eta1(3), v1(3), q(4), omega(3)] (q scalar first)."""
r: Input = INPUTS["r"]
"""The reference sample [eta1d, eta1d', eta1d'', eta1d''', eta1d'''', psid, psid', psid'']."""
p: Input = INPUTS["p"]
"""Parameters and gains [m, g, L, Ca, J, K1, K2, k3, K4, gamma, D]."""
F_d_hat: Input = INPUTS["F_d_hat"]
"""The disturbance-force estimate of (75) (earth frame)."""

OUTPUTS: Tuple[Tuple[str, int], ...] = tuple(_quadtrack.output_names())
"""The outputs of :func:`quadtrack.evaluate`, in order, with their sizes."""


def slot(name: str) -> Slot:
    """The slot called ``name``, in whichever input holds it."""
    for inp in INPUTS.values():
        if name in inp:
            return inp[name]
    raise KeyError(f"no input has a slot {name!r}")
