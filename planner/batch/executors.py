"""Many checks on an executor: serial (None), a ``concurrent.futures.Executor`` or a Dask
``distributed.Client``; the rows in completion order (:func:`iter_check_many`) or in input
order (:func:`check_many`, :func:`in_order`); Dask clusters (:func:`local_cluster`,
:func:`connect`, :data:`WORKER_CONFIG`).

Python::

    rows = planner.check_many("lbr2", ["a.csv", "b.npz", step], executor=None)   # serial
    with planner.batch.local_cluster(2) as client:                  # Dask, 2 worker processes
        rows = planner.check_many(robot, files, executor=client, margin=0.1)
    for index, row in planner.iter_check_many(robot, files, client):  # as results arrive
        ...

dask and distributed are imported in one place, :func:`_distributed`, when a cluster is used:
serial and process-pool checks do not load them.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import logging
import os
import time
from types import ModuleType
from typing import Any, Iterable, Iterator, Sequence

from .._commandline import one_line
from .._validate import InputError, integer, margin_fraction, positive_number
from .rows import Outcome, Row, check_task, lost_row, unchecked_row
from .spec import RobotSpec, motion_payloads

__all__ = ["RETRIES", "WORKER_CONFIG", "available_cpus", "check_many", "connect", "in_order",
           "iter_check_many", "local_cluster", "NO_WORKER_PATIENCE", "options", "run_tasks", "tasks"]

#: Dask re-runs a task that raised this many times (a worker that dies is a separate matter:
#: the scheduler re-runs its tasks elsewhere, up to ``distributed.scheduler.allowed-failures``)
RETRIES = 2

#: Dask settings for the workers of :func:`local_cluster` (for workers of your own, see the
#: README: a Dask config file with the same two keys). distributed's nannies start workers
#: with MALLOC_TRIM_THRESHOLD_=65536; setting it turns off glibc's dynamic mmap threshold, so
#: every large temporary array of a check became a fresh mmap with its page faults: 1.4x the
#: CPU time per check (measured on lbr2). None leaves glibc's default. The statistical
#: profiler (a stack sample every 10 ms) costs a few per cent more; it is off.
WORKER_CONFIG = {"distributed.worker.profile.enabled": False,
                 "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}


def _distributed() -> tuple[ModuleType, ModuleType]:
    """(dask, distributed), imported here only: the one place this package loads Dask."""
    import dask
    import distributed

    return dask, distributed


def _is_dask_client(executor: Any) -> bool:
    if type(executor).__module__.split(".")[0] != "distributed":
        return False  # not a Client, and Dask need not be loaded to know it
    return isinstance(executor, _distributed()[1].Client)


#: seconds a Dask cluster may have no worker at all while checks wait for one, before the
#: checks still waiting become error rows (a remote cluster whose workers all died, with no
#: nanny to restart them, would otherwise be waited on forever); the CLI passes --timeout
NO_WORKER_PATIENCE = 60.0


def run_tasks(executor: Any, tasks: Sequence[tuple],
              patience: float = NO_WORKER_PATIENCE) -> Iterator[tuple[int, Outcome]]:
    """Run ``check_task(*task)`` for every task on the executor; yield (index, outcome) as
    they complete (in order when serial). A task the engine loses for good (a worker that
    keeps dying, a cancelled future) gives an internal-error row; on a Dask cluster that has
    had no worker for ``patience`` [s], every task still waiting gives an error row."""
    if executor is None:
        for i, task in enumerate(tasks):
            yield i, check_task(*task)
        return
    if _is_dask_client(executor):
        yield from _run_on_dask(executor, tasks, positive_number("patience", patience, "s"))
        return
    if isinstance(executor, concurrent.futures.Executor):
        index = {executor.submit(check_task, *task): i for i, task in enumerate(tasks)}
        try:
            for future in concurrent.futures.as_completed(index):
                i = index.pop(future)
                try:
                    outcome = future.result()
                except Exception as err:  # e.g. BrokenProcessPool
                    outcome = lost_row(tasks[i][2], err)
                yield i, outcome
        finally:
            for future in index:
                future.cancel()
        return
    raise InputError(f"executor must be None (serial), a concurrent.futures.Executor or a "
                     f"distributed.Client, got {type(executor).__name__}")


def _run_on_dask(client: Any, tasks: Sequence[tuple], patience: float) -> Iterator[tuple[int, Outcome]]:
    """:func:`run_tasks` on a ``distributed.Client``: wait for the next results a second at a
    time; between waits, count the cluster's workers."""
    distributed = _distributed()[1]
    index = {}
    for i, task in enumerate(tasks):
        future = client.submit(check_task, *task, pure=False, retries=RETRIES,
                               key=f"limit-check-{i}-{os.urandom(6).hex()}")
        index[future] = i
    alone_since = None
    try:
        while index:
            try:
                done = distributed.wait(list(index), timeout=1.0, return_when="FIRST_COMPLETED").done
            except TimeoutError:
                done = set()
            for future in done:
                i = index.pop(future)
                try:
                    outcome = future.result()
                except Exception as err:
                    outcome = lost_row(tasks[i][2], err)
                future.release()
                yield i, outcome
            if done or client.scheduler_info(n_workers=0)["n_workers"] > 0:
                alone_since = None
                continue
            alone_since = alone_since if alone_since is not None else time.monotonic()
            if time.monotonic() - alone_since >= patience:
                for future, i in sorted(index.items(), key=lambda item: item[1]):
                    yield i, unchecked_row(tasks[i][2], f"the Dask cluster at {client.scheduler.address} "
                                           f"has had no worker for {patience:g} s")
                return
    finally:
        for future in index:  # stopped early: do not leave work behind
            future.cancel()


def options(margin: float, rate: float) -> tuple[float, float]:
    """Margin and rate validated once, before any task, as ``check_limits`` validates them
    (then no row gets them wrong)."""
    return margin_fraction(margin), positive_number("rate", rate, "Hz")


def tasks(robot: Any, motions: Iterable[Any], executor: Any, margin: float, rate: float,
          detail: bool = False, topic: str | None = None, smooth: bool = False) -> list[tuple]:
    """The ``check_task`` arguments of every motion (margin and rate :func:`options`): serial
    checks use the robot object itself, the others its :class:`RobotSpec`; ``topic`` the
    JointState topic of ROS 2 bags among the files; ``smooth``: check the files smoothed."""
    margin, rate = options(margin, rate)
    serial = executor is None
    spec = robot if serial and hasattr(robot, "joint_names") else RobotSpec.of(robot)
    return [(spec, payload, label, margin, rate, detail, topic, bool(smooth))
            for payload, label in motion_payloads(motions, not serial)]


def iter_check_many(robot: Any, motions: Iterable[Any], executor: Any = None, *,
                    margin: float = 0.0, rate: float = 1000.0, topic: str | None = None,
                    smooth: bool = False) -> Iterator[tuple[int, Row]]:
    """Check every motion; yield ``(index, Row)`` as results arrive (completion order; in
    input order when serial). Arguments as :func:`check_many`."""
    for i, outcome in run_tasks(executor, tasks(robot, motions, executor, margin, rate, topic=topic,
                                                smooth=smooth)):
        yield i, outcome.row


def check_many(robot: Any, motions: Iterable[Any], executor: Any = None, *,
               margin: float = 0.0, rate: float = 1000.0, topic: str | None = None,
               smooth: bool = False) -> list[Row]:
    """Check every motion against the robot's limits; one :class:`Row` per motion, in input
    order, with the verdict ``check_limits`` (and ``limit-check check``) gives it.

    ``robot``: an ElasticRobot (workers reload it from its ``source`` YAML), a bundled name,
    a YAML path or a :class:`RobotSpec`. ``motions``: trajectory file paths (CSV, NPZ, ROS 2
    bags: ``topic`` their JointState topic) and/or trajectory objects (also pydrake, Ruckig and
    TOPP-RA objects, converted here by ``as_trajectory``). ``executor``: None runs the checks one after the other in
    this process (with the robot object itself); a ``concurrent.futures.Executor`` (e.g. a
    ProcessPoolExecutor) or a ``distributed.Client`` (:func:`local_cluster`,
    :func:`connect`) runs them there. ``margin``, ``rate`` as for ``check_limits``; ``smooth``:
    files are checked smoothed (as ``check_file(..., smooth=True)``).
    A motion that cannot be read or checked gives an error row; the others go on."""
    work = tasks(robot, motions, executor, margin, rate, topic=topic, smooth=smooth)
    rows: list[Row | None] = [None] * len(work)
    for i, outcome in run_tasks(executor, work):
        rows[i] = outcome.row
    return rows  # type: ignore[return-value]


def in_order(results: Iterable[tuple[int, Any]]) -> Iterator[tuple[int, Any]]:
    """Re-order (index, value) pairs that arrive in any order: yield each as soon as it and
    every one before it are there."""
    waiting: dict[int, Any] = {}
    following = 0
    for i, value in results:
        waiting[i] = value
        while following in waiting:
            yield following, waiting.pop(following)
            following += 1


# ---------------------------------------------------------------------------------------
# clusters


def _quiet_logs() -> None:
    for name in ("distributed", "tornado", "bokeh"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


def available_cpus() -> int:
    """The CPUs this process may run on (its affinity mask, where the system has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _workers(n_workers: int | None) -> int:
    """The worker count of a local cluster: by default one per available CPU, and never more.
    A check is CPU-bound in one thread and each worker process keeps its own robot (Drake
    plant, compiled kernels, some 300 MB): more workers than CPUs only share the CPUs and add
    memory (``--workers 10000`` would start ten thousand processes)."""
    cpus = available_cpus()
    if n_workers is None:
        return cpus
    n = integer("n_workers (--workers)", n_workers, 1)
    if n > cpus:
        raise InputError(f"{n} workers, but this process may use {cpus} CPU(s): each worker is a "
                         f"single-threaded process with its own robot in memory, so more workers "
                         f"than CPUs only share them; use at most {cpus} (or a cluster of your own, "
                         f"--scheduler, for more)")
    return n


@contextlib.contextmanager
def local_cluster(n_workers: int | None = None) -> Iterator[Any]:
    """A Dask ``LocalCluster`` of ``n_workers`` (default: one per available CPU, at most that:
    :func:`available_cpus`) single-threaded worker processes on 127.0.0.1, each on a CPU of its
    own, no dashboard, logs silenced; yields its Client."""
    workers = _workers(n_workers)
    dask, distributed = _distributed()
    _quiet_logs()
    # for the cluster's whole life (a nanny restarting a killed worker reads it again)
    with dask.config.set(WORKER_CONFIG), \
            distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                     host="127.0.0.1", dashboard_address=None,
                                     silence_logs=logging.CRITICAL) as cluster, \
            distributed.Client(cluster) as client:
        _pin_workers(client)
        yield client


def _pin(cpu: int) -> None:
    os.sched_setaffinity(0, {cpu})


def _pin_workers(client: Any) -> None:
    """Each worker process on a CPU of its own (in turn): a check's compiled kernels run one
    thread per CPU they may use, so unpinned workers would share every CPU among all their
    threads (measured: 2 workers on 2 CPUs, 2.0 checks/s unpinned, 2.9 pinned)."""
    if not hasattr(os, "sched_setaffinity"):
        return
    cpus = sorted(os.sched_getaffinity(0))
    for i, worker in enumerate(sorted(client.scheduler_info()["workers"])):
        client.run(_pin, cpus[i % len(cpus)], workers=[worker])


def _identity(address: str, timeout: float) -> Any:
    """What the server at ``address`` says it is (``{"type": "Scheduler", ...}``), asked within
    ``timeout`` [s] per step (connect, handshake, question, answer), in a thread of its own (a
    caller's event loop is left alone).
    distributed's own connect waits for the handshake without a deadline (a server that accepts
    and never answers hangs it) and reads another server's bytes as a message length (an HTTP
    400 became a 3 EiB allocation): both end here, as InputError."""
    import asyncio

    comm_connect = _distributed()[1].comm.connect

    async def ask() -> Any:  # distributed's own connect deadline (a refused port) comes first
        comm = await asyncio.wait_for(comm_connect(address, timeout=timeout), timeout + 1.0)
        try:
            await asyncio.wait_for(comm.write({"op": "identity", "reply": True}), timeout)
            return await asyncio.wait_for(comm.read(), timeout)
        finally:
            comm.abort()

    pool = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="limit-check-connect")
    try:
        return pool.submit(asyncio.run, ask()).result(3 * timeout + 5.0)
    except (TimeoutError, concurrent.futures.TimeoutError):
        raise InputError(f"the Dask scheduler at {address} did not answer within {timeout:g} s "
                         f"(--timeout)") from None
    except OSError as err:  # refused, unreachable, closed
        raise InputError(f"cannot connect to the Dask scheduler at {address}: {one_line(err)[:200]}") from None
    except Exception as err:  # noqa: BLE001 -- whatever a server that is not one sends back
        raise InputError(f"{address} does not answer as a Dask scheduler ({type(err).__name__}: "
                         f"{one_line(err)[:200]})") from None
    finally:
        pool.shutdown(wait=False)


@contextlib.contextmanager
def connect(address: str, timeout: float = 10.0) -> Iterator[Any]:
    """A Client of the Dask scheduler at ``address`` (e.g. tcp://host:8786), with at least one
    worker. ``timeout`` [s] bounds every step: reaching the server, its answer that it is a
    Dask scheduler, the client's connection, the first worker. An empty address, a server that
    is not a Dask scheduler, or one that does not answer in time is an InputError."""
    if not isinstance(address, str) or not address.strip():
        raise InputError(f"the Dask scheduler's address is empty ({address!r}): give it as "
                         f"tcp://host:8786, or use a local cluster (--workers) instead")
    timeout = positive_number("timeout", timeout, "s")
    _, distributed = _distributed()
    _quiet_logs()
    info = _identity(address, timeout)
    kind = info.get("type") if isinstance(info, dict) else type(info).__name__
    if kind != "Scheduler":
        raise InputError(f"{address} is not a Dask scheduler: it answers as {kind!r} (give the "
                         f"scheduler's address, e.g. tcp://host:8786)")
    try:
        client = distributed.Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as err:
        raise InputError(f"cannot connect to the Dask scheduler at {address}: {one_line(err)}") from None
    with client:
        try:
            client.wait_for_workers(1, timeout=timeout)
        except (TimeoutError, OSError) as err:
            raise InputError(f"the Dask cluster of {address} has no worker (none joined within "
                             f"{timeout:g} s, --timeout): {one_line(err)}") from None
        yield client
