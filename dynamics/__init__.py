"""Elastic-joint robot models and the recursive elastic inverse dynamics of the seed paper."""

from .inverse import InverseDynamicsResult, inverse_dynamics
from .robot import ElasticRobot
from .structure import couplings

__all__ = ["ElasticRobot", "InverseDynamicsResult", "couplings", "inverse_dynamics"]
