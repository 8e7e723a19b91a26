"""Smooth trajectories, elastic limit checks and fastest feasible plans for elastic-joint robots."""

from ._checks import InputError
from .trajectory import Trajectory
from .filtered_step import filtered_step
from .ruckig_profile import ruckig_trajectory
from .toppra_path import toppra_trajectory
from .limits import LimitReport, check_limits
from .search import InfeasibleError, Plan, SearchError, plan
from .batch import RobotSpec, check_many, iter_check_many  # batch checks (serial, process pool, Dask)
from .sizing import size_drives  # drive sizing from a catalogue
