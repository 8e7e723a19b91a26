"""Reading robot files and the values in them (shared by ``robot.py``, ``payload.py``,
``description.py`` and the planner's drive catalogue): YAML within bounds, numbers, physical
rotational inertias, and short quotes of values for messages.

A YAML file is read within bounds before anything is built from it: at most
``MAX_YAML_BYTES``, nested at most ``MAX_YAML_DEPTH`` levels (PyYAML composes recursively: 20,000
levels were a RecursionError; read by libyaml where PyYAML has it, by PyYAML's own parser where
libyaml refuses the text, for its messages), and at most ``MAX_YAML_NODES`` values once its aliases are
expanded (an alias is a reference, but every consumer of the data -- a loop, a message --
expands it: nine aliases per level make a 1.3 KB file 4.3 MB of text in a repr). Messages quote
values through :func:`excerpt`, which never expands more than a few items.
"""

from __future__ import annotations

import math
import os
import reprlib
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .errors import InputError

__all__ = ["DRIVE_RANGE", "MAX_STIFFNESS_CUBIC", "MAX_YAML_BYTES", "MAX_YAML_DEPTH", "MAX_YAML_NODES", "cubic_stiffness",
           "drive_value", "excerpt", "inertia_problem", "number", "read_yaml"]

#: the largest YAML file read [bytes] (a robot of 1,000 joints is about 200 KB)
MAX_YAML_BYTES = 4 * 1024**2
#: the deepest nesting of mappings and lists (a robot file needs 4)
MAX_YAML_DEPTH = 64
#: the most values (scalars, lists, mappings) a YAML document may hold with its aliases expanded
MAX_YAML_NODES = 200_000
#: the longest quote of a value in a message [characters]
EXCERPT = 80
#: the range [low, high] of every drive value in its SI unit (reduction [-], stiffness
#: [Nm/rad], rotor_inertia [kg m^2], the limits [Nm, rad/s, rad], damping [Nm s/rad], a drive's
#: mass [kg]): far beyond any drive on either side, and well inside double precision (a
#: stiffness of 1e-300 Nm/rad gave motor torques of 1e300 % of their limit)
DRIVE_RANGE = (1e-12, 1e12)

_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxtuple, _REPR.maxdict = 2, 4, 4, 4
_REPR.maxstring, _REPR.maxother, _REPR.maxlong = 40, 40, 40


def number(value) -> float | None:
    """A finite float, or None.  Accepts numeric strings: YAML 1.1 reads ``1e-4`` (no dot) as text."""
    if isinstance(value, bool):
        return None
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError):
        return None
    return x if math.isfinite(x) else None


def drive_value(where: str, key: str, value: Any, *, zero: bool = False) -> float:
    """A drive's value ``key`` (robot YAML, drive catalogue): a number (:func:`number`) in
    DRIVE_RANGE, or where ``zero`` allows it in [0, DRIVE_RANGE[1]]; else InputError naming
    ``where``, key and value."""
    x = number(value)
    low, high = DRIVE_RANGE
    if x is None or x < 0 or (x == 0 and not zero):
        raise InputError(f"{where}: '{key}' must be a {'number >= 0' if zero else 'positive number'}, "
                         f"got {excerpt(value)}")
    if x > high or (x < low and not zero):
        limits = f"beyond {high:g}" if zero else f"outside [{low:g}, {high:g}]"
        raise InputError(f"{where}: '{key}' = {x:g} is {limits} (in SI units), the range of any real "
                         f"drive; is the unit wrong?")
    return x


#: the largest cubic spring coefficient K3 [Nm/rad^3] (u = K d + K3 d^3): with K3 d^2 ~ K at the
#: largest deflection d, a stiff drive (K 1e5 Nm/rad) on a motion deflecting it by 1e-5 rad
#: needs 1e15; beyond 1e18 the unit is wrong
MAX_STIFFNESS_CUBIC = 1e18


def cubic_stiffness(where: str, key: str, value: Any) -> float:
    """A cubic spring coefficient K3 [Nm/rad^3] (robot YAML, drive catalogue): a number in
    [0, MAX_STIFFNESS_CUBIC], else InputError naming ``where``, key and value."""
    x = number(value)
    if x is None or x < 0 or x > MAX_STIFFNESS_CUBIC:
        raise InputError(f"{where}: '{key}' must be a number in [0, {MAX_STIFFNESS_CUBIC:g}] [Nm/rad^3] "
                         f"(u = K d + K3 d^3), got {excerpt(value)}")
    return x


def excerpt(value: Any, limit: int = EXCERPT) -> str:
    """A short repr of ``value`` for a message: at most a few items of each list or mapping,
    two levels deep, ``limit`` characters (the rest as '...'), without building the full repr."""
    text = _REPR.repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def inertia_problem(J: np.ndarray) -> str | None:
    """Why a rotational inertia J (3, 3) [kg m^2] is not physical, as a phrase ("must be positive
    semidefinite (...)"), or None: J must be finite, symmetric, positive semidefinite, and its
    principal moments must satisfy the triangle inequality (the two smaller add up to at least
    the largest), each to 1e-9 of the largest entry."""
    J = np.asarray(J, dtype=float)
    if not np.all(np.isfinite(J)):
        return "must be finite"
    scale = max(float(np.max(np.abs(J))), 1e-300)
    if np.max(np.abs(J - J.T)) > 1e-9 * scale:
        return f"must be symmetric, got {excerpt(J.tolist())}"
    moments = np.linalg.eigvalsh((J + J.T) / 2)
    listing = ", ".join(f"{m:.6g}" for m in moments)
    tol = 1e-9 * scale
    if moments[0] < -tol:
        return f"must be positive semidefinite: its principal moments {listing} kg m^2 include a negative one"
    if moments[0] + moments[1] < moments[2] - tol:
        return (f"violates the triangle inequality (principal moments {listing} kg m^2: the two "
                f"smaller must add up to at least the largest)")
    return None


#: PyYAML's safe loader on libyaml (its C parser and composer: 20 times faster) where PyYAML has it
_FAST = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def _within_depth(text: str, where: str, loader: type) -> None:
    """Refuse a document nested more than MAX_YAML_DEPTH levels deep, from its parse events
    alone (the composer is recursive: 20,000 levels were a RecursionError)."""
    events = loader(text)
    try:
        depth = 0
        while events.check_event():
            event = events.get_event()
            if isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
                depth += 1
                if depth > MAX_YAML_DEPTH:
                    raise InputError(f"{where}: nested more than {MAX_YAML_DEPTH} levels deep (line "
                                     f"{event.start_mark.line + 1}); a robot file needs a few")
            elif isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
                depth -= 1
    finally:
        events.dispose()


def _expanded(root: yaml.Node, where: str) -> None:
    """Refuse a document whose aliases expand it beyond MAX_YAML_NODES values (or without end:
    an alias inside its own anchor). Counted per node once (memoised), so the count itself
    stays small."""
    sizes: dict[int, int] = {}
    open_nodes: set[int] = set()

    def size(node: yaml.Node) -> int:
        key = id(node)
        if key in sizes:
            return sizes[key]
        if key in open_nodes:
            raise InputError(f"{where}: an alias refers to a value that contains it (line "
                             f"{node.start_mark.line + 1}): the data would never end")
        open_nodes.add(key)
        children = (node.value if isinstance(node, yaml.SequenceNode) else
                    [n for pair in node.value for n in pair] if isinstance(node, yaml.MappingNode) else [])
        total = 1
        for child in children:
            total += size(child)
            if total > MAX_YAML_NODES:
                raise InputError(f"{where}: its aliases expand it to more than {MAX_YAML_NODES:,} "
                                 f"values (line {node.start_mark.line + 1}); a robot file has a few "
                                 f"hundred")
        open_nodes.discard(key)
        sizes[key] = total
        return total

    size(root)


def _document(text: str, where: str, loader: type) -> Any:
    """The data of the YAML document ``text`` read by ``loader`` within the depth and expansion
    bounds; yaml.YAMLError where it is not YAML."""
    _within_depth(text, where, loader)
    reader = loader(text)
    try:
        root = reader.get_single_node()
        if root is None:
            return None
        _expanded(root, where)
        return reader.construct_document(root)
    finally:
        reader.dispose()


def read_yaml(path: str | os.PathLike, what: str) -> Any:
    """The data of the YAML file ``path`` (``what`` names it: "robot file", "catalogue file"),
    read within the bounds of the module docstring. A missing file is FileNotFoundError; a file
    that is not a regular one (a FIFO, a device: it could block or never end), too large, not
    UTF-8 text, not YAML or beyond the bounds is an InputError naming it."""
    path = Path(path)
    if not path.is_file():
        if path.exists():
            raise InputError(f"{what} '{path}' is not a regular file; give a file on disk")
        raise FileNotFoundError(f"{what} '{path}' not found")
    size = path.stat().st_size
    if size > MAX_YAML_BYTES:
        raise InputError(f"{what} '{path}' has {size:,} bytes, more than the {MAX_YAML_BYTES:,} a "
                         f"YAML file may have")
    try:
        with path.open("rb") as stream:  # read at most the budget, whatever the size said
            raw = stream.read(size + 1)
            if len(raw) > size:  # it grew meanwhile
                raw += stream.read(MAX_YAML_BYTES + 1 - len(raw))
        text = raw.decode("utf-8-sig")
    except OSError as err:
        raise OSError(f"{what} '{path}' cannot be read: {err.strerror or err}") from None
    except UnicodeDecodeError:
        raise InputError(f"{what} '{path}' is not UTF-8 text") from None
    if len(raw) > MAX_YAML_BYTES:
        raise InputError(f"{what} '{path}' has more than the {MAX_YAML_BYTES:,} bytes a YAML file may have")
    try:
        try:
            return _document(text, str(path), _FAST)
        except yaml.YAMLError:  # refused by libyaml: PyYAML's own parser reads it again, for its messages
            return _document(text, str(path), yaml.SafeLoader)
    except yaml.YAMLError as err:
        raise InputError(f"{path}: not valid YAML: {str(err).splitlines()[0][:200]}") from None
