"""Elastic-joint robot models and the recursive elastic inverse dynamics of the seed paper.

The public names are loaded on first use (PEP 562): ``import dynamics.errors`` or
``from dynamics import taylor`` does not load Drake; ``dynamics.ElasticRobot`` does.
``dynamics.__version__`` is the toolkit's version (``dynamics._version``).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .compiled import FeedForward
    from .errors import ElasticMotionError, InfeasibleError, InputError, SearchError, UnknownNameError
    from .inverse import InverseDynamicsResult, inverse_dynamics
    from .model import ChainModel
    from .robot import ElasticRobot
    from .structure import couplings

_EXPORTS = {
    "ChainModel": "model",
    "ElasticMotionError": "errors",
    "ElasticRobot": "robot",
    "FeedForward": "compiled",
    "InfeasibleError": "errors",
    "InputError": "errors",
    "InverseDynamicsResult": "inverse",
    "SearchError": "errors",
    "UnknownNameError": "errors",
    "couplings": "structure",
    "inverse_dynamics": "inverse",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name == "__version__":  # pyproject's version (dynamics._version)
        from ._version import version

        return version()
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__) | {"__version__"})
