"""The limit check: admissible ranges, one evaluation per trajectory (elastic and rigid model
from the same derivatives), peak refinement, the report, and the interpolation uncertainty of
motions known from samples (their uncertainty models: interpolation, reconstruction, smoothing).
Names load on first use."""

from __future__ import annotations

from typing import TYPE_CHECKING

from dynamics._lazy import lazy_namespace

if TYPE_CHECKING:
    from .files import check_file
    from .check import MIN_RATE, AtRest, add_rigid_model, check_at_rest, check_grid, check_limits
    from .evaluation import CHUNK, Evaluation, evaluate, signals
    from .peaks import violation_intervals
    from .ranges import QUANTITIES, AdmissibleRange, admissible_ranges, quantity_key
    from .report import VERDICTS, Band, Bands, LimitCheck, LimitReport, Source
    from .uncertainty import UNCERTAINTY, Interpolation, Uncertainty, uncertainty_of

_EXPORTS = {
    "MIN_RATE": "check", "AtRest": "check", "add_rigid_model": "check", "check_at_rest": "check",
    "check_grid": "check", "check_limits": "check", "check_file": "files",
    "CHUNK": "evaluation", "Evaluation": "evaluation", "evaluate": "evaluation", "signals": "evaluation",
    "violation_intervals": "peaks",
    "QUANTITIES": "ranges", "AdmissibleRange": "ranges", "admissible_ranges": "ranges", "quantity_key": "ranges",
    "VERDICTS": "report", "Band": "report", "LimitCheck": "report", "LimitReport": "report",
    "Source": "report", "Bands": "report",
    "UNCERTAINTY": "uncertainty", "Interpolation": "uncertainty",
    "Uncertainty": "uncertainty", "uncertainty_of": "uncertainty",
}
_MODULES = ("check", "evaluation", "files", "logs", "peaks", "ranges", "report",
            "smoothed_logs", "streamed", "uncertainty")
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_namespace(__name__, globals(), _EXPORTS, _MODULES)
