"""The toolkit's exceptions, one module for every layer (the planner and the CLI re-use them).

``ElasticMotionError`` is the base.  ``InputError`` marks bad input: a file, joint, value, shape
or option the caller has to change, named in the message; the CLI maps exactly these to exit
status 2.  Other exceptions are not the caller's fault.
"""

from __future__ import annotations

__all__ = ["ElasticMotionError", "InputError"]


class ElasticMotionError(Exception):
    """Base class of the toolkit's own exceptions."""


class InputError(ElasticMotionError, ValueError):
    """Bad input: the message names the file, joint, value or option and what was expected."""
