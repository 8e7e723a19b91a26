"""Elastic-joint robot models and the recursive elastic inverse dynamics of the seed paper."""

from .errors import ElasticMotionError, InputError
from .inverse import InverseDynamicsResult, inverse_dynamics
from .model import ChainModel
from .robot import ElasticRobot
from .structure import couplings

__all__ = ["ChainModel", "ElasticMotionError", "ElasticRobot", "InputError", "InverseDynamicsResult",
           "couplings", "inverse_dynamics"]
