"""The limit report: one :class:`LimitCheck` per joint and limited quantity, and the grid data.

A "check" in this toolkit is always the limit check of a trajectory: ``check_limits`` makes a
:class:`LimitReport`, whose :meth:`LimitReport.check` is the entry of one joint and quantity.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

import numpy as np

from .._validate import UnknownNameError, unknown_name
from .evaluation import signals_of
from .ranges import LIMIT_ATTRIBUTE, QUANTITIES, quantity_key

if TYPE_CHECKING:
    from dynamics.inverse import InverseDynamicsResult

__all__ = ["VERDICTS", "worst_verdict", "Band", "Bands", "LimitCheck", "LimitReport", "Source"]

#: the verdicts of a check, and the exit status the command line gives each
VERDICTS = {"feasible": 0, "violated": 1, "undecided": 4}
_SEVERITY = ("violated", "undecided")  # the verdicts worse than feasible, the worst first
SHOWN_JUMPS = 3  # jumps the table lists (the JSON has every one)


def worst_verdict(verdicts: Iterable[str]) -> str:
    """The worst of some verdicts (keys of VERDICTS): violated before undecided before
    feasible; "feasible" for none."""
    given = set(verdicts)
    unknown = given - set(VERDICTS)
    if unknown:
        raise ValueError(f"unknown verdict(s) {sorted(unknown)}; expected {', '.join(VERDICTS)}")
    return next((v for v in _SEVERITY if v in given), "feasible")


@dataclass(frozen=True)
class LimitCheck:
    """One joint and quantity: peak, its time [s], the limit, headroom and violations.

    ``peak`` is the signed value where the utilization is largest, in ``unit``; ``limit`` is
    the nominal magnitude (for positions: the bound on the side of the peak);
    ``margin_percent`` = 100 (1 - rho_peak) is the headroom to the nominal limit;
    ``allowed_percent`` = 100 (1 - margin) (100 for positions); ``violations`` are the
    intervals ``[t0, t1]`` [s] where the allowed utilization is exceeded; ``rigid_peak`` is the
    rigid model's peak of the same quantity (None where the rigid model was not evaluated);
    ``friction_share`` is the motor friction's part of a motor-torque peak (tau_f / tau at the
    peak; None for other quantities and robots without motor friction).
    """

    joint: str
    quantity: str
    unit: str
    peak: float
    time: float
    limit: float
    margin_percent: float
    allowed_percent: float
    violations: list[tuple[float, float]]
    rigid_peak: float | None
    friction_share: float | None = None

    def __repr__(self) -> str:
        verdict = (f"{self.margin_percent:.1f} % headroom, feasible" if self.feasible else
                   f"{100 - self.margin_percent:.1f} % of it, VIOLATED in {len(self.violations)} interval(s)")
        return (f"LimitCheck({self.joint} {self.quantity}: peak {self.peak:.4g} {self.unit} at "
                f"{self.time:.4g} s, limit {self.limit:.4g}, {verdict})")

    @property
    def utilization(self) -> float:
        """Peak utilization relative to the allowed value (> 1: violated)."""
        return (100.0 - self.margin_percent) / self.allowed_percent

    @property
    def feasible(self) -> bool:
        return not self.violations

    def to_dict(self) -> dict[str, Any]:
        """The JSON entry: every field but ``allowed_percent`` (and ``friction_share`` where None),
        violations as [t0, t1] lists."""
        data = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "allowed_percent"}
        if self.friction_share is None:
            del data["friction_share"]
        data["violations"] = [[t0, t1] for t0, t1 in self.violations]
        return data


@dataclass(frozen=True)
class Source:
    """Where a checked motion came from (a file): ``file``, its ``samples``, how it was made
    into the checked trajectory (``interpolation``), the ``smoothing_time`` [s] ``--smooth``
    added (0 without), and that ``trajectory`` (what an export of the check writes)."""

    file: str
    samples: int
    interpolation: str
    smoothing_time: float = 0.0
    trajectory: Any = field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict[str, Any]:
        data = {"file": self.file, "samples": self.samples, "interpolation": self.interpolation}
        if self.smoothing_time:
            data["smoothing_time"] = self.smoothing_time
        return data


@dataclass(frozen=True)
class Band:
    """The uncertainty band of one peak of a motion known from samples (utilizations: fractions
    of the nominal limit): the reported ``peak``, the band [``lo``, ``hi``] that contains the
    exact peak, the ``allowed`` utilization (1 - margin), the times [``t_lo``, ``t_hi``] [s]
    where the exact peak may lie, and ``variance_share`` (the part of the band at the peak that
    is the noise's rather than the reconstruction's bias)."""

    joint: str
    quantity: str
    peak: float
    lo: float
    hi: float
    allowed: float
    t_lo: float
    t_hi: float
    variance_share: float = 0.0

    @property
    def verdict(self) -> str:
        """The one verdict table (VERDICTS): feasible below, violated above, else undecided."""
        if self.hi <= self.allowed:
            return "feasible"
        return "violated" if self.lo > self.allowed else "undecided"

    def to_dict(self) -> dict[str, Any]:
        return {"joint": self.joint, "quantity": self.quantity, "peak_percent": 100 * self.peak,
                "band_percent": [100 * self.lo, 100 * self.hi], "time_band": [self.t_lo, self.t_hi],
                "allowed_percent": 100 * self.allowed, "verdict": self.verdict}


@dataclass(frozen=True)
class Bands:
    """What an uncertainty model adds to a report: a :class:`Band` per check, the jumps the
    samples show (one line each), notes, the noise model (one line) and what would decide an
    undecided verdict (one line, or None)."""

    bands: list[Band]
    jumps: list[str]
    notes: list[str]
    noise: str | None = None
    decide: str | None = None


@dataclass(frozen=True)
class LimitReport:
    """Result of ``check_limits`` (frozen: a changed report is a new one, ``dataclasses.replace``).

    ``t`` (T,) [s] is the check grid; ``motion`` (T, 3, N) holds q, q_dot, q_ddot there;
    ``elastic`` and ``rigid`` are the inverse-dynamics results on it (``rigid`` None when the
    rigid model was not evaluated: ``check_limits(..., rigid=False)``); ``samples`` counts the
    elastic samples including the peak refinement. ``tail`` [s] was evaluated after
    ``duration`` [s], on a grid of at least ``rate`` [Hz]; ``margin`` is the fraction of each
    motor/spring limit held back. A motion known from samples (a file) also has
    ``uncertainty`` (its model, :mod:`planner.limits.uncertainty`), ``bands`` (one
    :class:`Band` per check), ``jumps`` (one line per jump its samples show), ``noise`` (its
    noise model, one line), ``decide`` (what would decide an undecided verdict, one line) and
    ``source`` (the file: :class:`Source`, set by :func:`planner.check_file`).
    """

    robot: str
    joints: list[str]
    duration: float
    tail: float
    rate: float
    margin: float
    checks: list[LimitCheck]
    t: np.ndarray
    motion: np.ndarray
    elastic: InverseDynamicsResult
    rigid: InverseDynamicsResult | None
    samples: int = 0
    notes: list[str] = field(default_factory=list)
    uncertainty: Any = None
    bands: list[Band] | None = None
    jumps: list[str] = field(default_factory=list)
    noise: str | None = None
    decide: str | None = None
    source: Source | None = None

    @property
    def reconstruction(self) -> Any:
        """The reconstruction of a log (its uncertainty model), else None."""
        return self.uncertainty if getattr(self.uncertainty, "kind", None) == "reconstruction" else None

    @property
    def exit_status(self) -> int:
        """The command line's exit status of the verdict (VERDICTS)."""
        return VERDICTS[self.verdict]

    @property
    def verdict(self) -> str:
        """"feasible", "violated" or "undecided" (a band straddles a limit); a jump in a
        derivative the robot needs continuous is "violated"."""
        if self.jumps or not all(c.feasible for c in self.checks) and self.bands is None:
            return "violated"
        if self.bands is None:
            return "feasible"
        return worst_verdict(b.verdict for b in self.bands)

    @property
    def q(self) -> np.ndarray:
        """Joint positions (T, N) [rad] on :attr:`t`."""
        return self.motion[:, 0]

    def signals(self, model: str = "elastic") -> dict[str, np.ndarray]:
        """{quantity: (T, N)} on :attr:`t` of the ``"elastic"`` or ``"rigid"`` model
        (``ranges.QUANTITIES``: motor torque [Nm], motor velocity [rad/s], spring torque [Nm],
        deflection [rad], joint position [rad])."""
        if model not in ("elastic", "rigid"):
            raise unknown_name("model", model, ("elastic", "rigid"), "the models are")
        result = getattr(self, model)
        if result is None:
            raise ValueError(f"the report has no {model} model (check_limits(..., rigid=False))")
        return signals_of(result, self.q)

    @property
    def feasible(self) -> bool:
        return self.verdict == "feasible"

    @property
    def worst(self) -> LimitCheck:
        """The check with the largest utilization relative to its allowed value."""
        return max(self.checks, key=lambda c: c.utilization)

    @property
    def violated(self) -> list[LimitCheck]:
        return [c for c in self.checks if not c.feasible]

    def check(self, joint: str, quantity: str) -> LimitCheck:
        """The entry of ``joint`` and ``quantity``: a key of ``QUANTITIES`` or its label
        ("motor_torque" or "motor torque"). An unknown joint or quantity, or one without a
        limit, raises :class:`~dynamics.errors.UnknownNameError` (a ``KeyError`` and
        ``ValueError``) that lists the valid names."""
        if joint not in self.joints:
            raise unknown_name("joint", joint, self.joints, f"robot {self.robot} has the joints")
        key = quantity_key(quantity)
        for c in self.checks:
            if c.joint == joint and c.quantity == key:
                return c
        checked = [c.quantity for c in self.checks if c.joint == joint]
        why = (f"no {LIMIT_ATTRIBUTE[key]} in the robot's YAML" if key in LIMIT_ATTRIBUTE
               else "its joint range is unbounded")
        raise UnknownNameError(f"joint {joint} has no {key} check ({why}); its checks: "
                               f"{', '.join(checked)}", tuple(checked))

    def to_dict(self) -> dict[str, Any]:
        return {
            "feasible": self.feasible,
            "robot": self.robot,
            "duration": self.duration,
            "tail": self.tail,
            "rate": self.rate,
            "margin": self.margin,
            "joints": list(self.joints),
            "checks": [c.to_dict() for c in self.checks],
            "notes": list(self.notes),
            "verdict": self.verdict,
            "bands": None if self.bands is None else [b.to_dict() for b in self.bands],
            "jumps": list(self.jumps),
            "noise": self.noise,
            "decide": self.decide,
            "trajectory": None if self.source is None else self.source.to_dict(),
        }

    def summary(self) -> str:
        """One line: feasible, or the worst violation."""
        if self.jumps:
            return f"NOT SMOOTH ({len(self.jumps)} jump(s)): " + self.jumps[0]
        if self.bands is not None and self.verdict != "violated":
            w = max(self.bands, key=lambda b: b.hi / b.allowed)
            return (f"{self.verdict.upper()}: highest band {100 * w.lo:.2f}..{100 * w.hi:.2f} % of the "
                    f"limit ({w.joint} {QUANTITIES[w.quantity][1]}, allowed {100 * w.allowed:.3g} %)")
        if self.bands is not None:
            parts = [f"{b.joint} {QUANTITIES[b.quantity][1]} {100 * b.lo:.1f}..{100 * b.hi:.1f} % "
                     f"of limit" for b in self.bands if b.verdict == "violated"]
            return f"VIOLATED ({len(parts)} of {len(self.bands)} checks): " + "; ".join(parts)
        if self.feasible:
            w = self.worst
            return (f"FEASIBLE: smallest headroom {w.margin_percent:.1f} % "
                    f"({w.joint} {QUANTITIES[w.quantity][1]})")
        parts = [f"{c.joint} {QUANTITIES[c.quantity][1]} {100 - c.margin_percent:.1f} % of limit "
                 f"at {c.time:.4f} s" for c in self.violated]
        return f"VIOLATED ({len(parts)} of {len(self.checks)} checks): " + "; ".join(parts)

    def table(self) -> str:
        """Readable table: one row per joint and quantity."""
        head = (f"robot {self.robot}: trajectory {self.duration:.4g} s (+{self.tail:.3g} s tail), "
                f"grid {self.rate:.0f} Hz + peak refinement, margin {100 * self.margin:.3g} %"
                + (f" (violation: above {100 * (1 - self.margin):.3g} % of a motor/spring limit)"
                   if self.margin else ""))
        bands = {(b.joint, b.quantity): b for b in self.bands or []}
        friction = any(c.friction_share is not None for c in self.checks)
        columns = ("joint", "quantity", "peak", "at [s]", "limit", "headroom", "rigid peak",
                   "violations") + (("friction",) if friction else ()) + (("band [% of limit]",) if bands else ())
        rows = [columns] + [
            (c.joint, QUANTITIES[c.quantity][1], f"{c.peak:.5g} {c.unit}", f"{c.time:.4f}",
             f"{c.limit:.5g}", f"{c.margin_percent:.1f} %",
             "-" if c.rigid_peak is None else f"{c.rigid_peak:.5g}",
             _format_intervals(c.violations) if c.violations else "-")
            + (("-" if c.friction_share is None else f"{100 * c.friction_share:.1f} %",) if friction else ())
            + ((f"{100 * bands[(c.joint, c.quantity)].lo:.2f}..{100 * bands[(c.joint, c.quantity)].hi:.2f}",)
               if bands else ())
            for c in self.checks]
        widths = [max(len(r[k]) for r in rows) for k in range(len(columns))]
        lines = ["  ".join(s.ljust(w) for s, w in zip(r, widths)).rstrip() for r in rows]
        lines.insert(1, "  ".join("-" * w for w in widths))
        jumps = self.jumps[:SHOWN_JUMPS] + ([f"... and {len(self.jumps) - SHOWN_JUMPS} more jump(s) (--json "
                                              f"lists every one)"] if len(self.jumps) > SHOWN_JUMPS else [])
        noise = [self.noise] if self.noise else []  # the noise model of a file: stated in every report
        return "\n".join([head, *noise, *self.notes, *jumps, "", *lines, "", self.summary()])

    def __str__(self) -> str:
        return self.table()

    def __repr__(self) -> str:
        verdict = ("feasible" if self.feasible else f"{self.verdict.upper()} ({len(self.violated)} of "
                   f"{len(self.checks)} checks)")
        worst = ""
        if self.checks:
            w = self.worst
            worst = (f", worst {w.joint} {QUANTITIES[w.quantity][1]} "
                     + (f"{w.margin_percent:.1f} % headroom" if w.feasible else
                        f"at {100 - w.margin_percent:.1f} % of its limit"))
        quantities = len({c.quantity for c in self.checks})
        models = "elastic + rigid" if self.rigid is not None else "elastic"
        return (f"LimitReport({self.robot!r}, {verdict}{worst}, {len(self.joints)} joints x {quantities} "
                f"quantities, {self.duration:.4g} s + {self.tail:.3g} s tail, {len(self.t)} samples, {models})")


def _format_intervals(intervals: list[tuple[float, float]], shown: int = 3) -> str:
    text = ", ".join(f"[{a:.4f}, {b:.4f}]" for a, b in intervals[:shown])
    return text + (f" +{len(intervals) - shown} more" if len(intervals) > shown else "")
