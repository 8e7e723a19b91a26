"""Driving the compiled kernel (``kernel.py``): the model as flat arrays, threads, one sample.

Per model, ``compiled_model`` derives once the flat arrays the kernel reads (parent array,
children of every link as CSR arrays, the operators, signed-permutation forms of the fixed
rotations) and caches them while the ``ChainModel`` lives; the per-call orders (theta lengths
o_j + 1, force lengths max o along the path + 1) are cached on it per (rigid, joint_orders).
Large batches are spread over one Python thread per core (the kernels release the GIL, numba's
JIT ones and the AOT build alike), which take chunks of blocks in turn, the garbage collector
paused meanwhile; one sample runs the scalar B = 1 code on the calling thread.

``FeedForward`` is the online entry point: built once per robot, it evaluates one sample's
derivatives in one compiled call (``kernel._one``): on lbr2 12-16 us on the machine of the
README's kernel figures (measured with the earlier, slower call), 23-47 us on the slower machine
of its later runs.
"""

from __future__ import annotations

import contextlib
import gc
import itertools
import os
import queue
import threading
import weakref
from typing import Callable, NamedTuple

import numpy as np

from . import native, taylor
from .errors import InputError
from .kernel import BLOCK, _one, _serial, _singles, _work
from .model import ChainModel
from .result import InverseDynamicsResult, check_orders

__all__ = ["FeedForward", "compiled_model", "run", "split_over_threads"]

PARALLEL_MIN_BLOCKS = 2  # blocks per thread, at least, to run on several threads
CHUNK_BLOCKS = 2  # blocks a thread takes at a time
SINGLE_MAX = 16  # at most this many samples past the last full block run one at a time
#: the per-joint drive parameters (ChainModel fields, drives.py), the rows of the kernel's ``drives``
DRIVE_ROWS = ("reduction", "stiffness", "rotor_inertia", "damping", "stiffness_cubic", "motor_viscous",
              "motor_coulomb", "motor_stribeck", "joint_coulomb", "joint_stribeck")


# ---------------------------------------------------------------------------------------------
# the model as flat arrays, cached per ChainModel
# ---------------------------------------------------------------------------------------------


class _Orders(NamedTuple):
    order: int  # K: derivatives of q used
    rigid: bool
    th_len: np.ndarray  # (N,) coefficients of theta_j: o_j + 1 (rigid: 3)
    f_len: np.ndarray  # (N,) coefficients of f_i: max o along the path to the base + 1 (rigid: 1)


class CompiledModel:
    """The arrays the kernel reads, derived once from a ``ChainModel`` (which is not changed)."""

    def __init__(self, model: ChainModel):
        n = model.num_joints
        self.num_joints = n
        self.parent = np.ascontiguousarray(model.parent, dtype=np.int64)
        children = [model.children(i) for i in range(n)]
        self.child_ptr = np.cumsum([0] + [len(c) for c in children]).astype(np.int64)
        self.child_idx = np.array([j for c in children for j in c], dtype=np.int64)
        self.paths = [model.path_to_base(i) for i in range(n)]
        f64 = lambda x: np.ascontiguousarray(x, dtype=np.float64)  # noqa: E731
        self.E, self.r, self.inertia, self.axis = f64(model.E), f64(model.r), f64(model.inertia), f64(model.rotor_axis)
        self.drives = f64([getattr(model, name) for name in DRIVE_ROWS])  # (10, N): one array to pass
        self.gravity = f64(model.base_acceleration)
        # E_i that are signed permutations (exact zeros and +-1, as for axes along the frame
        # axes): perm[i, c] the column of row c's entry, perm[i, 3 + d] the row of column d's;
        # -1 for a general rotation.  Skipping exact zeros gives the same numbers.
        self.perm = np.full((n, 6), -1, dtype=np.int64)
        for i, E in enumerate(self.E):
            if np.all((E == 0) | (np.abs(E) == 1)) and np.all((E != 0).sum(axis=0) == 1) and np.all((E != 0).sum(axis=1) == 1):
                self.perm[i, :3] = np.argmax(E != 0, axis=1)
                self.perm[i, 3:] = np.argmax(E != 0, axis=0)
        self._orders: dict = {}

    def orders(self, rigid: bool, joint_orders: np.ndarray) -> _Orders:
        """Per-joint truncation as ``inverse._inboard`` has it, for validated ``joint_orders``."""
        key = (bool(rigid), tuple(int(o) for o in joint_orders))
        hit = self._orders.get(key)
        if hit is None:
            o = np.zeros(self.num_joints, dtype=np.int64) if rigid else np.asarray(key[1], dtype=np.int64)
            f_len = np.array([max(o[k] for k in path) + 1 for path in self.paths], dtype=np.int64)
            th_len = np.full(self.num_joints, 3, dtype=np.int64) if rigid else o + 1
            hit = self._orders[key] = _Orders(2 if rigid else int(o.max()) + 2, bool(rigid), th_len, f_len)
        return hit

    def arguments(self, orders: _Orders) -> tuple:
        """The kernel's model arguments, in its order."""
        return (orders.order, orders.rigid, self.parent, self.child_ptr, self.child_idx, orders.th_len,
                orders.f_len, self.E, self.r, self.inertia, self.axis, self.drives, self.gravity,
                taylor.factorials(orders.order + 1), self.perm)


_MODELS: dict[int, tuple[weakref.ref, CompiledModel]] = {}


def compiled_model(model: ChainModel) -> CompiledModel:
    """The ``CompiledModel`` of ``model``, built on first use and kept while the model lives."""
    key = id(model)
    hit = _MODELS.get(key)
    if hit is not None and hit[0]() is model:
        return hit[1]
    compiled = CompiledModel(model)

    def forget(ref, key=key):
        if _MODELS.get(key, (None,))[0] is ref:
            del _MODELS[key]

    _MODELS[key] = (weakref.ref(model, forget), compiled)
    return compiled


def _sizes(orders: _Orders) -> tuple[int, int]:
    return int(orders.f_len.max()), int(orders.th_len.max())


def _threads() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


_LOCAL = threading.local()


class _Helpers:
    """The kernel's helper threads (one per core but the caller's), started on first use. A
    helper waits for a job in C (``queue.SimpleQueue``) and after the job signals in C and waits
    again: past its signal it allocates no Python object, so a garbage collection can start on
    it only while a job runs, and :func:`split_over_threads` pauses the collector then."""

    def __init__(self, count: int) -> None:
        self.jobs: queue.SimpleQueue = queue.SimpleQueue()  # (job, the caller's own done queue)
        self.count = count
        for k in range(count):
            threading.Thread(target=self._serve, name=f"elastic-kernel-{k}", daemon=True).start()

    def _serve(self) -> None:
        jobs = self.jobs
        while True:
            job, done = jobs.get()  # each caller waits on its own queue: two callers' signals never mix
            try:
                job()
            except BaseException as error:  # handed to the caller, which raises it
                done.put(error)
            else:
                done.put(None)


_HELPERS: list[_Helpers] = []
_HELPERS_LOCK = threading.Lock()
_GC_LOCK = threading.Lock()
_GC_STATE = [0, False]  # sections running, whether the collector was enabled before the first


def _helpers() -> _Helpers:
    with _HELPERS_LOCK:
        if not _HELPERS:
            _HELPERS.append(_Helpers(max(1, _threads() - 1)))
    return _HELPERS[0]


@contextlib.contextmanager
def _collector_paused():
    """No automatic garbage collection while the helper threads run Python: a collection started
    on a helper would destroy cyclic garbage there, and some objects must die on the thread that
    made them (Drake's ``Meshcat``: its destructor asserts the main thread, else the process
    aborts)."""
    with _GC_LOCK:
        if _GC_STATE[0] == 0:
            _GC_STATE[1] = gc.isenabled()
            gc.disable()
        _GC_STATE[0] += 1
    try:
        yield
    finally:
        with _GC_LOCK:
            _GC_STATE[0] -= 1
            if _GC_STATE[0] == 0 and _GC_STATE[1]:
                gc.enable()


def split_over_threads(work: Callable[[int, int], None], count: int, minimum: int = 512,
                       step: int | None = None) -> None:
    """Run ``work(start, stop)`` over ``range(count)`` in chunks of ``step`` (default: two
    chunks per thread), taken in turn by one thread per core (the kernel's helper threads and
    the calling thread, so that a core busy with other work takes fewer) when ``count`` >=
    ``minimum``, else in one call; in one call too while ``native.concurrent()`` says no.
    ``work`` must release the GIL (a ``nogil`` kernel) and treat its samples independently: the
    result then does not depend on how the range was split. The garbage collector is paused
    while the helpers run (:func:`_collector_paused`)."""
    threads = _threads() if count >= minimum and native.concurrent() else 1  # (affinity: a system call)
    if threads < 2:
        work(0, count)
        return
    step = step or -(-count // (2 * threads))
    chunks, counter = -(-count // step), itertools.count()

    def worker() -> None:
        while (c := next(counter)) < chunks:  # itertools.count is atomic under the GIL
            work(c * step, min(c * step + step, count))

    helpers, done = _helpers(), queue.SimpleQueue()
    used = min(threads - 1, helpers.count)
    with _collector_paused():
        for _ in range(used):
            helpers.jobs.put((worker, done))
        try:
            worker()
        finally:
            errors = [error for error in (done.get() for _ in range(used)) if error is not None]
    if errors:
        raise errors[0]


def _thread_work(n: int, order: int, Lmax: int, TLmax: int, B: int) -> tuple:
    """Work arrays of this thread for these sizes, allocated once and reused (a thread runs one
    block at a time)."""
    cache = getattr(_LOCAL, "work", None)
    if cache is None or len(cache) > 16:
        cache = _LOCAL.work = {}
    key = (n, order, Lmax, TLmax, B)
    if key not in cache:
        cache[key] = _work(n, order, Lmax, TLmax, B)
    return cache[key]


def run(model: ChainModel, qd: np.ndarray, orders: _Orders, *, parallel: bool | None = None) -> np.ndarray:
    """The kernel on validated derivatives ``qd`` (T, >= order+1, N): (7, T, N) tau, theta,
    theta_dot, theta_ddot, u, deflection, motor_friction.  ``parallel``: spread the blocks over one thread per
    core (None: when there are at least ``PARALLEL_MIN_BLOCKS`` blocks per core and the model is
    elastic: the rigid kernel, K = 2, takes about 1 ms for 2000 lbr2 samples, no more than waking
    the helper threads on a loaded machine).  The threads
    take chunks of ``CHUNK_BLOCKS`` blocks in turn, so that a core busy with other work takes
    fewer; every block is computed alike wherever it runs, so the results do not depend on it."""
    cm = compiled_model(model)
    qd = np.ascontiguousarray(qd[:, : orders.order + 1], dtype=np.float64)
    T, n = qd.shape[0], cm.num_joints
    out = np.empty((7, T, n))
    args = cm.arguments(orders)
    sizes = (n, orders.order) + _sizes(orders)
    rest = T % BLOCK  # samples past the last full block: one at a time if few, else a padded block
    split = T - rest if rest < SINGLE_MAX else T
    blocks = -(-split // BLOCK)
    threads = min(_threads(), blocks)
    if parallel is None:
        parallel = threads > 1 and blocks >= PARALLEL_MIN_BLOCKS * threads and not orders.rigid
    work1 = _thread_work(*sizes, 1)
    if not parallel or threads < 2:
        _serial(qd, 0, split, T, args, _thread_work(*sizes, BLOCK if split else 1), work1, out)
        return out

    def chunk(start: int, stop: int) -> None:  # whole blocks, with this thread's work arrays
        _serial(qd, start, stop, stop, args, _thread_work(*sizes, BLOCK), _thread_work(*sizes, 1), out)

    split_over_threads(chunk, split, minimum=0, step=CHUNK_BLOCKS * BLOCK)
    _singles(qd, split, T, args, work1, out)
    return out


# ---------------------------------------------------------------------------------------------
# the online API
# ---------------------------------------------------------------------------------------------


class FeedForward:
    """The elastic (or rigid) inverse dynamics of one sample at a time, for online use.

    Built once per robot (``model``: a ``ChainModel`` or an ``ElasticRobot``), it fixes the
    orders and converts the model; a call is one compiled step on the calling thread (the
    finiteness check, a one-sample block's work arrays, the scalar B = 1 kernel): on lbr2 a
    median of 14-22 us on the machine of the README's current kernel figures, 29-47 us on a
    slower one (README, "Benchmark").

        ff = dynamics.FeedForward(robot)          # rigid=False, joint_orders=None as inverse_dynamics
        s = ff(qd)                                # qd (K+1, N): q and its derivatives at one instant
        s.tau, s.theta, s.theta_dot, s.u          # each (N,) [Nm, rad, rad/s, Nm]: InverseDynamicsResult
        s = ff.at(trajectory, t)                  # ff(trajectory.derivatives([t], ff.order)[0])

    ``ff.order`` is the K needed (``robot.required_order``; 2 for ``rigid=True``); more rows of
    ``qd`` are ignored.  The kernel and its operations per sample are those of ``inverse_dynamics``
    (tested equal).  Each call returns new arrays.
    """

    def __init__(self, model, *, rigid: bool = False, joint_orders=None):
        model = getattr(model, "model", model)
        self.model = model
        self.rigid = bool(rigid)
        self._orders = compiled_model(model).orders(rigid, check_orders(model, rigid, joint_orders))
        self.order = self._orders.order
        self.num_joints = model.num_joints
        self._args = compiled_model(model).arguments(self._orders)
        self._sizes = _sizes(self._orders)

    def __call__(self, qd) -> InverseDynamicsResult:
        qd = np.ascontiguousarray(qd, dtype=np.float64)  # one compiled layout
        if qd.ndim != 2 or qd.shape[1] != self.num_joints or qd.shape[0] <= self.order:
            raise InputError(f"qd must have shape (K+1, {self.num_joints}) with K >= {self.order}; "
                             f"got shape {qd.shape}")
        finite, out = _one(qd, self._args, *self._sizes)
        if not finite:
            raise InputError("qd contains NaN or inf")
        return InverseDynamicsResult(*out, rigid=self.rigid)

    def at(self, trajectory, t: float) -> InverseDynamicsResult:
        """The sample of ``trajectory`` (anything with ``derivatives(times, order)``) at time t [s]."""
        return self(trajectory.derivatives(np.array([float(t)]), self.order)[0])

    def __repr__(self) -> str:
        kind = "rigid" if self.rigid else "elastic"
        return f"FeedForward({kind}, {self.num_joints} joints, order {self.order})"
