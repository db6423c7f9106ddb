"""The verdicts of a validation and the rules that assign them.

Every published number gets exactly one :class:`Status`:

* ``reproduced`` — the model, with no parameter fitted to this number, gives it within the
  stated tolerance (:func:`compare`).
* ``identified`` — matched only after identifying parameters the paper leaves out; the entry's
  evidence names the parameters, their values and uncertainty, and the published numbers
  used. A number used for an identification is never also ``reproduced``.
* ``inconsistent`` — no model consistent with the stated geometry and load can produce it; the
  evidence is an equilibrium residual (``residual``, ``unit``, ``equation``) or a symmetry
  argument computed by the library.

``not_reproduced`` exists for honesty, not for use as a verdict of the three-way
classification: a consistent number the model misses without a proof of inconsistency and
without an identification. A validation that ends with one has found a gap to report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar
from enum import Enum

__all__ = ["Status", "Tolerance", "Entry", "compare", "REPRODUCTION"]


class Status(str, Enum):
    REPRODUCED = "reproduced"
    IDENTIFIED = "identified"
    INCONSISTENT = "inconsistent"
    NOT_REPRODUCED = "not_reproduced"

    def __str__(self) -> str:  # pragma: no cover - trivial
        return self.value


@dataclass(frozen=True)
class Tolerance:
    """|model - paper| <= rtol |paper| + atol (``atol`` in the number's unit)."""

    rtol: float
    atol: float
    why: str = ""

    def accepts(self, model: float, paper: float) -> bool:
        return abs(model - paper) <= self.rtol * abs(paper) + self.atol

    def text(self, unit: str = "") -> str:
        u = f" {unit}" if unit else ""
        return f"|model - paper| <= {self.rtol:g} |paper| + {self.atol:.3g}{u}"


#: the reproduction rule of the reports: 0.5 % of the value (the paper's inputs are given to
#: two or three significant digits and g is not stated), plus an absolute floor for printed
#: zeros set per table from its largest entry (round-off of the paper's own solution)
REPRODUCTION = Tolerance(rtol=5e-3, atol=0.0, why=(
    "0.5 % relative: Table 1 gives the inputs to 2-3 significant digits and the paper does not "
    "state g; printed zeros: an absolute floor of 1e-6 of the table's largest entry"))


@dataclass
class Entry:
    """One published number and its verdict. ``evidence`` is a JSON-ready dict."""

    id: str
    paper: float
    model: float | None
    status: Status
    evidence: dict = field(default_factory=dict)
    unit: str = ""
    label: str = ""
    #: |paper| at or below this is a printed zero: no relative difference is shown
    zero_level: float = 0.0

    @property
    def rel_diff(self) -> float | None:
        if self.model is None:
            return None
        if abs(self.paper) <= self.zero_level or self.paper == 0:
            return None
        return (self.model - self.paper) / abs(self.paper)

    def as_dict(self) -> dict:
        d = {"id": self.id, "paper": self.paper, "model": self.model,
             "status": self.status.value, "evidence": _jsonable(self.evidence)}
        d["unit"] = self.unit
        d["rel_diff"] = self.rel_diff
        return d


def compare(model: float, paper: float, tol: Tolerance) -> Status:
    return Status.REPRODUCED if tol.accepts(model, paper) else Status.NOT_REPRODUCED


def _jsonable(x):
    import numpy as np

    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating,)):
        return float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    if isinstance(x, Enum):
        return x.value
    return x


@dataclass
class CaseResult:
    """The result of one validation case: its entries (one per published number), report
    sections (keys starting with ``_`` are internal and left out of the JSON), figures and
    timings. Subclasses set ``CASE``, the case's name in the JSON."""

    CASE: ClassVar[str] = ""
    entries: list
    sections: dict = field(default_factory=dict)
    figures: list = field(default_factory=list)
    timings: dict = field(default_factory=dict)

    def entry(self, id: str) -> Entry:
        for e in self.entries:
            if e.id == id:
                return e
        raise KeyError(id)

    def as_dict(self) -> dict:
        return {"case": self.CASE, "entries": [e.as_dict() for e in self.entries],
                "sections": _jsonable({k: v for k, v in self.sections.items() if not k.startswith("_")}),
                "figures": [str(p) for p in self.figures], "timings_s": self.timings}
