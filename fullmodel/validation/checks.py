"""One comparison of the model with a published reference, as data a report is written from.

A ``Check`` is one number: the reference (a measurement, a table, a closed form), the model's
value, and the admissible distance between them (absolute, in the check's unit). A check
without a tolerance is information only (a reading of a curve, an assumed geometry). A
``Comparison`` groups the checks of one source with its citation and its target in words.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field


@dataclass(frozen=True)
class Check:
    """One compared number. ``tolerance`` bounds |model - reference| (same unit); None: no
    target. ``model`` None: the model gave no answer (the reason in ``note``)."""

    id: str
    label: str
    unit: str
    reference: float
    model: float | None
    tolerance: float | None
    note: str = ""

    @property
    def error(self) -> float | None:
        return None if self.model is None else self.model - self.reference

    @property
    def passed(self) -> bool | None:
        if self.tolerance is None:
            return None
        return self.model is not None and bool(abs(self.model - self.reference) <= self.tolerance)

    def to_dict(self) -> dict:
        return asdict(self) | {"error": self.error, "passed": self.passed}


def overshoot(model, error, tolerance) -> float:
    """How far a check's error goes into (< 1) or past (> 1) its tolerance; no answer, or a
    zero tolerance, is infinitely far."""
    return math.inf if model is None or tolerance == 0 else abs(error) / tolerance


def within(rel: float, atol: float = 0.0):
    """The tolerance ``max(rel |reference|, atol)`` as a function of the reference."""
    return lambda ref: max(rel * abs(ref), atol)


@dataclass
class Comparison:
    """The checks of one published source. ``quick``: part of ``tpjb validate all --quick``
    (the same computation as in the full report, so its numbers are the full report's)."""

    key: str
    title: str
    source: str
    target: str
    detail: str  # the command that prints more of it
    checks: list[Check] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    seconds: float = 0.0
    skipped: str | None = None  # why it did not run

    def add(self, id_, label, unit, reference, model, tolerance, note=""):
        tol = tolerance(reference) if callable(tolerance) else tolerance
        tol = None if tol is None else float(tol)
        value = None if model is None or not math.isfinite(model) else float(model)
        self.checks.append(Check(id_, label, unit, float(reference), value, tol, note))

    @property
    def n_targets(self) -> int:
        return sum(c.tolerance is not None for c in self.checks)

    @property
    def n_passed(self) -> int:
        return sum(bool(c.passed) for c in self.checks)

    @property
    def worst(self) -> Check | None:
        """The check farthest outside (or least inside) its tolerance."""
        scored = [c for c in self.checks if c.tolerance is not None]
        if not scored:
            return None
        return max(scored, key=lambda c: overshoot(c.model, c.error, c.tolerance))

    def to_dict(self) -> dict:
        return {"key": self.key, "title": self.title, "source": self.source,
                "target": self.target, "detail": self.detail, "seconds": self.seconds,
                "skipped": self.skipped, "notes": list(self.notes),
                "n_checks": len(self.checks), "n_targets": self.n_targets,
                "n_passed": self.n_passed, "checks": [c.to_dict() for c in self.checks]}
