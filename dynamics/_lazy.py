"""The one lazy-loading mechanism of the toolkit: names imported on first use.

* :func:`lazy_namespace` -- PEP 562 ``__getattr__`` and ``__dir__`` for a package: the package
  lists its public names and the modules that define them; a name's module is imported on its
  first access. Every package ``__init__`` of ``dynamics`` and ``planner`` uses it, so that
  ``import planner`` (and the ``limit-check`` command line) costs nothing until something is used.
* :class:`LazyNamespace` -- the same for an object that is not a package: the library
  ``limit-check`` calls (``planner.cli``), each function imported when a command first uses it.
* :func:`defer_import` -- a third-party module another library imports but our commands never use
  (``matplotlib.pyplot``, imported by ``toppra``) stays unloaded until its first use.
* :func:`deferred_names` -- the same for ``from module import name`` while another library is
  imported (``toppra.interpolator``'s ``from scipy.interpolate import CubicSpline, ...``): that
  library's names stand for the module's until first used; everyone else imports the module.

Where a single function needs a heavy third-party library that its module does not otherwise use
(``scipy.interpolate`` for a pydrake B-spline, ``scipy.optimize.nnls`` for a catalogue drive's
wind-up fit), that function imports it itself: the import sits where the library is used.
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.machinery
import sys
import types
from typing import Any, Callable, Iterator

__all__ = ["LazyNamespace", "defer_import", "deferred_names", "lazy_namespace"]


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
    """Module ``__name__`` in ``sys.modules`` before its code ran: its spec, file and package path
    are set (so that the import system, and imports of its submodules, do not need more), and the
    first attribute it lacks runs its code in place (this very object becomes the module, as
    ``importlib.util.LazyLoader`` does, whose trigger is any attribute, ``__spec__`` included)."""

    def __getattr__(self, name: str) -> Any:
        spec = self.__dict__["__spec__"]
        if getattr(spec, "_deferred_running", False):  # partly run (a cyclic import): as usual
            raise AttributeError(f"partially initialized module {self.__name__!r} has no attribute {name!r}")
        spec._deferred_running = True
        self.__class__ = types.ModuleType  # from now on an ordinary module
        try:
            spec.loader.exec_module(self)
        except BaseException:
            sys.modules.pop(self.__name__, None)
            raise
        return getattr(self, name)


def defer_import(name: str) -> None:
    """Let ``import name`` of a pure-Python module (``matplotlib.pyplot``, which ``toppra``
    imports for plots we never draw) cost nothing until an attribute of it is used (then it runs,
    for anyone). The parent packages are deferred too where they are not imported yet. No-op if
    ``name`` is imported already or not installed."""
    if name in sys.modules:
        return
    parent, _, child = name.rpartition(".")
    if parent:
        defer_import(parent)
        path = getattr(sys.modules.get(parent), "__path__", None)
        if path is None:
            return
        spec = importlib.machinery.PathFinder.find_spec(name, path)
    else:
        spec = importlib.machinery.PathFinder.find_spec(name)
    if spec is None or not isinstance(spec.loader, importlib.machinery.SourceFileLoader):
        return
    stand_in = _Deferred(name)
    stand_in.__spec__, stand_in.__loader__, stand_in.__file__ = spec, spec.loader, spec.origin
    stand_in.__package__ = name if spec.submodule_search_locations is not None else parent
    if spec.submodule_search_locations is not None:
        stand_in.__path__ = list(spec.submodule_search_locations)
    stand_in.__cached__ = spec.cached
    sys.modules[name] = stand_in
    if parent:  # as an import of it would have set it
        setattr(sys.modules[parent], child, stand_in)


class _DeferredName:
    """``module.name`` before ``module`` is imported: a call or an attribute imports it and
    forwards to the real object (a class's constructor or its class methods)."""

    def __init__(self, module: str, name: str) -> None:
        self._module, self._name = module, name

    def _target(self) -> Any:
        return getattr(importlib.import_module(self._module), self._name)

    def __call__(self, *args, **kwargs) -> Any:
        return self._target()(*args, **kwargs)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(self._target(), name)

    def __repr__(self) -> str:
        return f"<deferred {self._module}.{self._name}>"


@contextlib.contextmanager
def deferred_names(module: str, names: tuple[str, ...]) -> Iterator[None]:
    """While the block runs, ``from module import name`` (``name`` in ``names``) gives a stand-in
    (called or asked for an attribute, it imports ``module`` and forwards to the real object);
    afterwards ``module`` is importable as usual (the stand-ins stay only where the block's
    imports put them). For a library that imports names at module level for code paths we do
    not take (toppra's spline paths, which import ``scipy.interpolate``). No-op if ``module`` is
    imported already."""
    if module in sys.modules:
        yield
        return
    stand_in = types.ModuleType(module, f"stand-in for {module} (dynamics._lazy.deferred_names)")
    for name in names:
        setattr(stand_in, name, _DeferredName(module, name))
    sys.modules[module] = stand_in
    try:
        yield
    finally:
        if sys.modules.get(module) is stand_in:
            del sys.modules[module]
