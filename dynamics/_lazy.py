"""The one lazy-loading mechanism of the toolkit: names imported on first use.

* :func:`lazy_namespace` -- PEP 562 ``__getattr__`` and ``__dir__`` for a package: the package
  lists its public names and the modules that define them; a name's module is imported on its
  first access. Every package ``__init__`` of ``dynamics`` and ``planner`` uses it, so that
  ``import planner`` (and the ``limit-check`` command line) costs nothing until something is used.
* :class:`LazyNamespace` -- the same for an object that is not a package: the library
  ``limit-check`` calls (``planner.cli``), each function imported when a command first uses it.
* :func:`defer_import` -- a third-party module another library imports but our commands never use
  (``matplotlib.pyplot``, imported by ``toppra``) stays unloaded until its first use.

Where a single function needs a heavy third-party library that its module does not otherwise use
(``scipy.interpolate`` for a pydrake B-spline, ``scipy.optimize`` for locating a jump), that
function imports it itself: the import sits where the library is used.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
import types
from typing import Any, Callable

__all__ = ["LazyNamespace", "defer_import", "lazy_namespace"]


def lazy_namespace(package: str | None, namespace: dict[str, Any], exports: dict[str, str],
                   modules: tuple[str, ...] = (), computed: dict[str, Callable[[], Any]] | None = None,
                   ) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package``: ``exports`` maps a public name to the
    submodule (relative, e.g. ``"check"``; absolute, e.g. ``"dynamics.robot"``, when ``package``
    is None) that defines it; ``modules`` are (sub)modules that are attributes themselves
    (``planner.limits``); ``computed`` maps a name to the function that computes its value on
    first use (``__version__``). ``namespace`` is the package's ``globals()``: a loaded name is
    cached there, so that it can also be replaced (monkeypatched)."""
    computed = computed or {}

    def load(module: str) -> Any:
        return importlib.import_module(module if package is None else f".{module}", package)

    def __getattr__(name: str) -> Any:
        if name in exports:
            value = getattr(load(exports[name]), name)
        elif name in modules:
            value = load(name)
        elif name in computed:
            value = computed[name]()
        else:
            raise AttributeError(f"module {package or 'namespace'!r} has no attribute {name!r}")
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(exports) | set(modules) | set(computed))

    return __getattr__, __dir__


class LazyNamespace:
    """An object whose attributes are :func:`lazy_namespace`'s names (absolute module names):
    ``LazyNamespace({"plan": "planner.planning"}).plan`` imports ``planner.planning`` then."""

    def __init__(self, exports: dict[str, str], modules: tuple[str, ...] = ()) -> None:
        self._load, self._names = lazy_namespace(None, vars(self), exports, modules)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        return self._load(name)

    def __dir__(self) -> list[str]:
        return self._names()

    def __repr__(self) -> str:
        return f"LazyNamespace({len([n for n in self._names() if not n.startswith('_')])} names)"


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
