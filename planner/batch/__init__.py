"""Many limit checks (of one robot: a motion library, a duty cycle) on an executor -- serial,
a process pool or a Dask cluster -- and drive sizing built on them. Names load on first use.

Modules, one job each: ``spec`` (what travels to a worker: RobotSpec, the per-process robot
cache, the motions), ``rows`` (one motion's check and its Row), ``executors`` (running the
checks, check_many, Dask clusters), ``catalogue`` (the drive catalogue), ``sizing``
(size_drives), ``output`` (tables, CSV, JSON, output files, progress) and ``commands``
(limit-check's ``batch`` and ``size``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dynamics._lazy import lazy_namespace

if TYPE_CHECKING:
    from .catalogue import OBJECTIVES, Candidate, Catalogue
    from .executors import (RETRIES, WORKER_CONFIG, available_cpus, check_many, connect, in_order,
                            iter_check_many, local_cluster)
    from .rows import DRIVE_QUANTITIES, FIELDS, VERDICTS, Row, check_task
    from .sizing import JointChoice, SizingResult, Trial, size_drives
    from .spec import RobotSpec, load_robot

_EXPORTS = {
    "OBJECTIVES": "catalogue", "Candidate": "catalogue", "Catalogue": "catalogue",
    "RETRIES": "executors", "WORKER_CONFIG": "executors", "available_cpus": "executors", "check_many": "executors",
    "connect": "executors", "in_order": "executors", "iter_check_many": "executors",
    "local_cluster": "executors",
    "DRIVE_QUANTITIES": "rows", "FIELDS": "rows", "VERDICTS": "rows", "Row": "rows", "check_task": "rows",
    "JointChoice": "sizing", "SizingResult": "sizing", "Trial": "sizing", "size_drives": "sizing",
    "RobotSpec": "spec", "load_robot": "spec",
}
_MODULES = ("catalogue", "commands", "executors", "output", "rows", "sizing", "spec")
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_namespace(__name__, globals(), _EXPORTS, _MODULES)
