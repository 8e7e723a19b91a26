"""The robot model cache: what ``ElasticRobot`` reads from Drake, stored for the next process.

A robot is read once through Drake (``description.py`` parses the URDF/SDF into a plant,
``model.py`` and ``structure.py`` read the constant operators and the orders off it). The arrays
and the model that reading gives (everything of the robot but its plant) are stored here after the
first successful read, so that a new process builds the same robot without importing Drake
(``limit-check check`` needs the model, not the plant); the plant is built on first use.

* Key: SHA-256 of the robot's inputs (the parsed YAML joint entries, gravity, payloads, name and
  paths), the bytes of the description file, the source of the ``dynamics`` package, and the
  versions of Python, numpy and Drake. A description that includes other files (the word
  ``include`` anywhere in it, as SDF's ``<include>``) is not cached: the files Drake would read
  are not known here.
* An entry is written only after the read succeeded (a parse warning, which the strict parser
  makes an error, leaves none), atomically (a temporary file renamed into place); an entry that
  does not load or holds another key is ignored and rewritten. At most :data:`MAX_ENTRIES` are
  kept (the least recently used go).
* Location: ``$ELASTIC_MOTION_CACHE`` (a directory; ``off`` disables the cache) or the user cache
  directory (``$XDG_CACHE_HOME/elastic-motion``, default ``~/.cache/elastic-motion``), in
  ``robots/``. Entries are pickles, as numba's cache files are: the directory is the user's own.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
import pickle
import platform
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["MAX_ENTRIES", "directory", "key", "load", "store"]

#: entries kept in the cache directory (a random arm of a test run is an entry of its own)
MAX_ENTRIES = 64
_SUFFIX = ".robot.pickle"


def directory() -> Path | None:
    """The cache directory (``robots/`` under ``$ELASTIC_MOTION_CACHE`` or the user cache
    directory); None where ``ELASTIC_MOTION_CACHE=off``."""
    chosen = os.environ.get("ELASTIC_MOTION_CACHE", "")
    if chosen.lower() == "off":
        return None
    if chosen:
        return Path(chosen) / "robots"
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "elastic-motion" / "robots"


def _canonical(value: Any) -> Any:
    """``value`` as JSON-able data that determines it exactly (floats by their hex form, arrays by
    dtype, shape and bytes); TypeError for a value of another kind."""
    if isinstance(value, np.ndarray):
        return ["ndarray", value.dtype.str, list(value.shape), np.ascontiguousarray(value).tobytes().hex()]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return [type(value).__qualname__, {f.name: _canonical(getattr(value, f.name)) for f in dataclasses.fields(value)}]
    if isinstance(value, dict):
        return ["dict", [[_canonical(k), _canonical(v)] for k, v in value.items()]]
    if isinstance(value, (list, tuple)):
        return [_canonical(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return ["float", float(value).hex()]
    if isinstance(value, (str, bool, int)) or value is None:
        return value
    if isinstance(value, Path):
        return ["path", str(value)]
    raise TypeError(f"robot_cache: no canonical form for {type(value).__name__}")


@functools.cache
def _versions() -> str | None:
    """The source of the ``dynamics`` package and the versions of Python, numpy and Drake (its
    distribution's name and its package's files, found without importing it); None without Drake."""
    import importlib.util

    spec = importlib.util.find_spec("pydrake")
    if spec is None or not spec.origin:
        return None
    package = Path(spec.origin).parent
    distributions = sorted(p.name for p in package.parent.glob("drake-*.dist-info"))
    stamps = [(p.name, p.stat().st_size, p.stat().st_mtime_ns) for p in (package / "__init__.py",
                                                                       package / "lib" / "libdrake.so") if p.exists()]
    digest = hashlib.sha256()
    for source in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(source.name.encode() + b"\0" + source.read_bytes() + b"\0")
    return json.dumps([platform.python_version(), np.__version__, str(package), distributions, stamps,
                       digest.hexdigest()])


def key(description: Path, inputs: Any) -> str | None:
    """The cache key of a robot read from the file ``description`` with ``inputs`` (what else its
    reading depends on); None where it is not cached (the cache off, a description that is not a
    regular file or that includes others, an input without a canonical form, no Drake)."""
    if directory() is None or not description.is_file():  # a FIFO would block: load_description refuses it
        return None
    try:
        text = description.read_bytes()
        canonical = json.dumps([_canonical(inputs), _versions()])
    except (OSError, TypeError):
        return None
    if b"include" in text.lower() or _versions() is None:
        return None
    return hashlib.sha256(canonical.encode() + b"\0" + text).hexdigest()


def _entry(cache_key: str) -> Path:
    return directory() / f"{cache_key}{_SUFFIX}"


def load(cache_key: str) -> dict[str, Any] | None:
    """The state stored under ``cache_key``; None where there is none or it does not load."""
    path = _entry(cache_key)
    try:
        with path.open("rb") as stream:
            stored = pickle.load(stream)
    except FileNotFoundError:
        return None
    except Exception:  # noqa: BLE001 (a damaged or foreign entry of any kind: read again, rewritten)
        return None
    if not (isinstance(stored, dict) and stored.get("key") == cache_key and isinstance(stored.get("state"), dict)):
        return None
    try:
        os.utime(path)  # recently used: kept when the oldest entries go
    except OSError:
        pass
    return stored["state"]


def store(cache_key: str, state: dict[str, Any]) -> None:
    """Store ``state`` under ``cache_key`` atomically; a cache that cannot be written is left
    alone (the robot is read through Drake next time too)."""
    import tempfile  # only where an entry is written

    folder = directory()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=folder, suffix=".tmp")
    except OSError:
        return
    try:
        with os.fdopen(handle, "wb") as stream:
            pickle.dump({"key": cache_key, "state": state}, stream, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(temporary, _entry(cache_key))
    except Exception:  # noqa: BLE001 (a full disk, a state that does not pickle: no entry)
        Path(temporary).unlink(missing_ok=True)
        return
    _prune(folder)


def _prune(folder: Path) -> None:
    """Remove the least recently used entries beyond MAX_ENTRIES."""
    try:
        entries = sorted(folder.glob(f"*{_SUFFIX}"), key=lambda p: p.stat().st_mtime_ns)
        for old in entries[:-MAX_ENTRIES]:
            old.unlink(missing_ok=True)
    except OSError:
        pass
