"""Elastic-joint robot models and the recursive elastic inverse dynamics of the seed paper.

The public names are loaded on first use (PEP 562): ``import dynamics.errors`` or
``from dynamics import taylor`` does not load Drake; ``dynamics.ElasticRobot`` does.
``dynamics.__version__`` is the toolkit's version (``dynamics._version``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ._lazy import lazy_namespace
from ._version import version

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
__getattr__, __dir__ = lazy_namespace(__name__, globals(), _EXPORTS, (),
                                      {"__version__": version})  # pyproject's (dynamics._version)
