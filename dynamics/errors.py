"""The toolkit's exceptions, one module for every layer (the planner and the CLI re-use them).

``ElasticMotionError`` is the base of all of them.

* ``InputError`` marks bad input: a file, joint, value, shape or option the caller has to change,
  named in the message; the ``limit-check`` command maps exactly these to exit status 2.
* ``InfeasibleError``: the request is valid, but no motion of the family keeps the limits (a
  ``ValueError``; ``err.report`` holds the limit report that shows why, or None).
* ``SearchError``: the fastest-feasible search could not narrow its bracket to the tolerance asked
  for (a ``RuntimeError``).
* ``UnknownNameError``: an ``InputError`` (and ``KeyError``) for a name that is not one of the
  valid ones (a joint, a quantity, a robot, a method), which its message lists.

Every other exception is not the caller's fault.  This module imports nothing, so the lowest
layer (robot files) and the command line can both use it without loading Drake.
"""

from __future__ import annotations

__all__ = ["ElasticMotionError", "InputError", "InfeasibleError", "SearchError", "UnknownNameError",
           "unknown_name"]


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


class UnknownNameError(InputError, KeyError):
    """A name (joint, quantity, robot, method, ...) that is not one of the valid ones; the
    message lists them. Both an :class:`InputError` (a ``ValueError``) and a ``KeyError``;
    ``choices`` holds the valid names."""

    def __init__(self, message: str, choices: tuple[str, ...] = ()):
        super().__init__(message)
        self.choices = tuple(choices)

    __str__ = BaseException.__str__  # the message, not KeyError's repr of it


def unknown_name(what: str, name: object, choices, listing: str) -> UnknownNameError:
    """The error for ``name``, not one of ``choices``: "unknown <what> <name>; <listing>
    <choices>", with the closest valid name suggested where one is close."""
    import difflib  # only on this error path

    choices = tuple(str(c) for c in choices)
    message = f"unknown {what} {name!r}; {listing} {', '.join(choices)}"
    close = difflib.get_close_matches(str(name), choices, n=1, cutoff=0.6) if isinstance(name, str) else []
    return UnknownNameError(message + (f" (did you mean {close[0]!r}?)" if close else ""), choices)
