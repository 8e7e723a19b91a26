"""The toolkit's exceptions, one module for every layer (the planner and the CLI re-use them).

``ElasticMotionError`` is the base of all of them.

* ``InputError`` marks bad input: a file, joint, value, shape or option the caller has to change,
  named in the message; the ``limit-check`` command maps exactly these to exit status 2.
* ``InfeasibleError``: the request is valid, but no motion of the family keeps the limits (a
  ``ValueError``; ``err.report`` holds the limit report that shows why, or None).
* ``SearchError``: the fastest-feasible search could not narrow its bracket to the tolerance asked
  for (a ``RuntimeError``).

Every other exception is not the caller's fault.  This module imports nothing, so the lowest
layer (robot files) and the command line can both use it without loading Drake.
"""

from __future__ import annotations

__all__ = ["ElasticMotionError", "InputError", "InfeasibleError", "SearchError"]


class ElasticMotionError(Exception):
    """Base class of the toolkit's own exceptions."""


class InputError(ElasticMotionError, ValueError):
    """Bad input: the message names the file, joint, value or option and what was expected."""


class InfeasibleError(ElasticMotionError, ValueError):
    """No trajectory of the family satisfies the limits; ``report`` (a ``planner.LimitReport``
    or None) shows why."""

    def __init__(self, message: str, report: object | None = None):
        super().__init__(message)
        self.report = report


class SearchError(ElasticMotionError, RuntimeError):
    """The search did not narrow the bracket to within the tolerance (evaluation cap, or the
    bracket cannot be narrowed further in floating point)."""
