"""Elastic-joint robot models and the recursive elastic inverse dynamics of the seed paper."""

from .errors import ElasticMotionError, InputError
from .inverse import InverseDynamicsResult, inverse_dynamics
from .model import ChainModel
from .robot import ElasticRobot
from .structure import couplings

__all__ = ["ChainModel", "ElasticMotionError", "ElasticRobot", "FeedForward", "InputError", "InverseDynamicsResult",
           "couplings", "inverse_dynamics"]


def __getattr__(name: str):
    # the compiled kernel (and numba) are imported on first use, not with the package
    if name == "FeedForward":
        from . import kernel

        return getattr(kernel, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
