"""Lazy package namespaces (PEP 562): a package lists its public names and the modules that
define them; a name's module is imported on first access. ``import planner`` (and the
``limit-check`` command line) therefore costs nothing until something is used."""

from __future__ import annotations

import importlib
from typing import Any, Callable

__all__ = ["lazy_namespace"]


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
