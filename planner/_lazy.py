"""Lazy package namespaces (PEP 562): a package lists its public names and the modules that
define them; a name's module is imported on first access. ``import planner`` (and the
``limit-check`` command line) therefore costs nothing until something is used."""

from __future__ import annotations

import importlib
import importlib.util
import sys
import types
from typing import Any, Callable

__all__ = ["defer_import", "lazy_namespace"]


def lazy_namespace(package: str, namespace: dict[str, Any], exports: dict[str, str],
                   modules: tuple[str, ...] = ()) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package``: ``exports`` maps a public name to the
    submodule (relative, e.g. ``"check"``) that defines it; ``modules`` are submodules that are
    attributes themselves (``planner.limits``). ``namespace`` is the package's ``globals()``:
    a loaded name is cached there, so that it can also be replaced (monkeypatched)."""

    def __getattr__(name: str) -> Any:
        if name in exports:
            value = getattr(importlib.import_module(f".{exports[name]}", package), name)
        elif name in modules:
            value = importlib.import_module(f".{name}", package)
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(exports) | set(modules))

    return __getattr__, __dir__


class _Deferred(types.ModuleType):
    """A stand-in for module ``__name__`` in ``sys.modules``: the first attribute it lacks
    imports the real module (the stand-in leaves ``sys.modules``) and is read from it."""

    def __getattr__(self, name: str) -> Any:
        real = sys.modules.get(self.__name__)
        if real is None or real is self:
            sys.modules.pop(self.__name__, None)
            real = importlib.import_module(self.__name__)
        return getattr(real, name)


def defer_import(name: str) -> None:
    """Let ``import name`` (e.g. ``matplotlib.pyplot``, which ``toppra`` imports for plots we
    never draw) cost nothing until an attribute of it is used. No-op if it is imported already
    or not installed; the parent package is still imported by an ``import name`` statement."""
    if name in sys.modules:
        return
    spec = importlib.util.find_spec(name)
    if spec is None:
        return
    stand_in = _Deferred(name)
    stand_in.__spec__, stand_in.__file__ = spec, spec.origin
    sys.modules[name] = stand_in
