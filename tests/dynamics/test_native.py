"""The kernels compiled ahead of time (``dynamics/native.py``) against numba's JIT kernels of the
same source: bit-identical results on the arguments the build was made for, a call of other
argument types answered by the JIT kernel (never by compiled code of other types), and a build
key that follows the kernel file. The AOT build is made by ``python -m planner.warm`` (``make``);
where it is absent (no C compiler) the comparisons are skipped and say so.
"""

from __future__ import annotations

import numpy as np
import pytest

import models
from dynamics import compiled, kernel, native
from dynamics.result import check_orders


def aot_or_skip(module: str) -> None:
    if module not in native.native_modules():
        pytest.skip(f"no current AOT build of {module} (run python -m planner.warm)")


@pytest.fixture(scope="module")
def iiwa_inputs():
    """The ID kernel's arguments for iiwa14 (elastic and rigid), 300 samples of random
    derivatives (4 full blocks and 44 singles: both compiled block lengths)."""
    robot = models.load("iiwa14")
    model = robot.model
    cm = compiled.compiled_model(model)
    cases = []
    for rigid in (False, True):
        orders = cm.orders(rigid, check_orders(model, rigid))
        qd = np.random.default_rng(7).normal(size=(300, orders.order + 1, model.num_joints))
        sizes = (model.num_joints, orders.order) + compiled._sizes(orders)
        cases.append((qd, cm.arguments(orders), sizes))
    return cases


def test_the_inverse_dynamics_kernel_gives_the_jit_kernels_bits(iiwa_inputs):
    aot_or_skip("dynamics.kernel")
    assert isinstance(kernel._serial, native.NativeKernel)
    for qd, args, sizes in iiwa_inputs:
        results = []
        for serial, work in ((kernel._serial, kernel._work), (kernel._serial.jit, kernel._work.jit)):
            out = np.full((7, qd.shape[0], qd.shape[2]), np.nan)
            serial(qd, 0, 256, 300, args, work(*sizes, kernel.BLOCK), work(*sizes, 1), out)
            results.append(out)
        assert np.isfinite(results[0]).all()
        assert np.array_equal(results[0], results[1])


def test_the_taylor_shift_gives_the_jit_kernels_bits():
    from planner.trajectories import kernels
    aot_or_skip("planner.trajectories.kernels")
    rng = np.random.default_rng(3)
    coeffs, index, delta = rng.normal(size=(9, 6, 7)), rng.integers(0, 9, 700), rng.uniform(0, 0.3, 700)
    aot = kernels.taylor_shift(coeffs, index, delta, 4)  # through the AOT _taylor_shift
    assert isinstance(kernels._taylor_shift, native.NativeKernel)
    jit = np.empty_like(aot)
    binomial = kernels.taylor.binomials(4, 5)
    kernels._taylor_shift.jit(coeffs, index, delta, 4, binomial, jit, 0, len(index))
    assert np.array_equal(aot, jit)


@pytest.mark.slow
def test_other_argument_types_go_to_the_jit_kernel():
    """A Fortran-ordered coefficient array (another numba type than the build's C arrays) is
    answered by the JIT kernel: the same numbers as the C-ordered call."""
    from planner.trajectories import kernels
    aot_or_skip("planner.trajectories.kernels")
    rng = np.random.default_rng(4)
    coeffs, index, delta = rng.normal(size=(5, 4, 3)), rng.integers(0, 5, 50), rng.uniform(0, 0.2, 50)
    binomial = kernels.taylor.binomials(3, 3)
    results = []
    for array in (coeffs, np.asfortranarray(coeffs)):
        out = np.empty((50, 4, 3))
        kernels._taylor_shift(array, index, delta, 3, binomial, out, 0, 50)
        results.append(out)
    assert np.array_equal(results[0], results[1])
    assert all(spec[0] != native._spec(np.asfortranarray(coeffs)) for spec, _ in kernels._taylor_shift._entries)


def test_the_build_key_follows_the_kernel_file(tmp_path):
    source = tmp_path / "kernel.py"
    source.write_bytes(native.Path(kernel.__file__).read_bytes())
    assert native.key(source) == native.key(native.Path(kernel.__file__))
    source.write_text(source.read_text() + "\n# edited\n")
    assert native.key(source) != native.key(native.Path(kernel.__file__))


def test_the_build_key_holds_the_recipe(monkeypatch):
    """A build made holding the GIL (the recipe of ``HOLDS_GIL``) and one made releasing it have
    different keys: neither is loaded by the other's rule."""
    source = native.Path(kernel.__file__)
    current = native.key(source)
    monkeypatch.setattr(native, "HOLDS_GIL", not native.HOLDS_GIL)
    assert native.key(source) != current


def test_an_aot_kernel_releases_the_gil(iiwa_inputs):
    """While the AOT inverse-dynamics kernel runs (about a second), a Python thread that stamps
    the clock as fast as it can keeps stamping: its longest pause is a small part of the call
    (the kernel releases the GIL, ``native.HOLDS_GIL`` False; one holding it would pause the
    thread for the whole call)."""
    import threading
    import time
    aot_or_skip("dynamics.kernel")
    assert native.concurrent() and not native.HOLDS_GIL
    qd, args, sizes = iiwa_inputs[0]
    qd = np.concatenate([qd] * 60)  # 18000 samples
    out = np.empty((7, qd.shape[0], qd.shape[2]))
    work, work1 = kernel._work(*sizes, kernel.BLOCK), kernel._work(*sizes, 1)
    stamps, done = [], threading.Event()

    def stamp() -> None:
        while not done.is_set():
            stamps.append(time.perf_counter())

    ticker = threading.Thread(target=stamp)
    ticker.start()
    while not stamps:
        time.sleep(0.001)
    start = time.perf_counter()
    kernel._serial(qd, 0, qd.shape[0], qd.shape[0], args, work, work1, out)
    call = time.perf_counter() - start
    done.set()
    ticker.join()
    during = np.array([s for s in stamps if start <= s])
    assert np.diff(np.concatenate([[start], during])).max() < 0.5 * call, call


def test_the_collector_is_paused_while_the_helper_threads_run():
    """split_over_threads runs the chunks on several threads with automatic garbage collection
    off, and leaves the collector as it found it (on, or off)."""
    import gc
    import threading
    if compiled._threads() < 2:
        pytest.skip("one core: no helper threads")
    for enabled in (True, False):
        (gc.enable if enabled else gc.disable)()
        seen = []
        compiled.split_over_threads(lambda a, b: seen.append((threading.get_ident(), gc.isenabled())), 4096)
        assert seen and not any(on for _, on in seen)
        assert gc.isenabled() == enabled
    gc.enable()


def test_concurrent_callers_each_wait_for_their_own_chunks(monkeypatch):
    """Two threads calling split_over_threads at once (a user's thread pool) share the helpers:
    each call returns only when every chunk of its own is done, whatever the other's helpers
    signal meanwhile (three cores here: two helpers, one busy with the first call's slow chunk
    while the other serves the second call)."""
    import threading
    import time

    monkeypatch.setattr(compiled, "_threads", lambda: 3)
    monkeypatch.setattr(compiled, "_HELPERS", [compiled._Helpers(2)])
    monkeypatch.setattr(native, "concurrent", lambda: True)
    slow_started, first = threading.Event(), []

    def slow(start, stop):
        if threading.current_thread().name.startswith("elastic-kernel"):
            slow_started.set()
            time.sleep(0.3)
        else:  # the caller's own chunk: until a helper has taken the other one
            slow_started.wait(5)
        first.append(start)

    def call():
        compiled.split_over_threads(slow, 2, minimum=0, step=1)
        complete.append(len(first) == 2)

    complete = []
    caller = threading.Thread(target=call)
    caller.start()
    assert slow_started.wait(5)
    # the second call's own chunk is slow, its helper's not: the helper's signal comes while
    # only the first call waits
    me = threading.current_thread()
    compiled.split_over_threads(lambda a, b: time.sleep(0.1) if threading.current_thread() is me else None,
                                2, minimum=0, step=1)
    caller.join(5)
    assert complete == [True], "the first call returned before its helper's chunk was done"


MESHCAT_GARBAGE = """
import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams
import models
from dynamics import compiled, kernel, native
robot = models.load("lbr2")
model = robot.model
qd = np.random.default_rng(3).normal(size=(8 * kernel.BLOCK, robot.required_order + 1, 7))
orders = compiled.compiled_model(model).orders(False, model.joint_orders)
args, sizes = compiled.compiled_model(model).arguments(orders), (7, orders.order) + compiled._sizes(orders)
serial = compiled.run(model, qd, orders, parallel=False)

def chunk(start, stop):  # compiled.run's chunk, with garbage-collector pressure on its thread
    pressure = [(k,) for k in range(1000)]
    kernel._serial(qd, start, stop, stop, args, compiled._thread_work(*sizes, kernel.BLOCK),
                   compiled._thread_work(*sizes, 1), out)

for _ in range(8):
    garbage = {"meshcat": Meshcat(MeshcatParams(host="localhost"))}
    garbage["self"] = garbage  # a cycle: only the collector frees it (and the Meshcat)
    del garbage
    for _ in range(10):
        out = np.empty_like(serial)
        compiled.split_over_threads(chunk, qd.shape[0], minimum=0, step=kernel.BLOCK)
        assert np.array_equal(out, serial)
print(sorted(native.native_modules()), native.concurrent())
"""


@pytest.mark.slow
def test_cyclic_garbage_dies_on_its_own_thread_while_the_kernel_runs_on_threads():
    """Drake's Meshcat must be destroyed on the thread that made it (its destructor asserts it
    and the process aborts): left as cyclic garbage while the kernel runs on several threads, it
    is collected on the calling thread, never on a kernel thread (the abort of 2026-12-25:
    without the collector's pause most such runs abort)."""
    import subprocess
    import sys
    pytest.importorskip("pydrake.geometry")
    run = subprocess.run([sys.executable, "-c", MESHCAT_GARBAGE], capture_output=True, text=True, timeout=300,
                         cwd=native.Path(kernel.__file__).parents[1])
    assert run.returncode == 0, run.stderr[-2000:]
    assert "True" in run.stdout


def test_argument_types_are_numbas():
    """The spec of a value is the spec of its numba type (what the build records)."""
    numba = pytest.importorskip("numba")
    values = [np.zeros((3, 4)), np.zeros((3, 4))[:, ::2], np.asfortranarray(np.zeros((3, 4))),
              np.zeros(5, dtype=np.int64), 3, 2.5, True, np.float64(1.0), (1, np.ones(2), (False, 2.0))]
    readonly = np.zeros(3)
    readonly.setflags(write=False)
    for value in values + [readonly]:
        assert native._spec(value) == native._parse(native._numba_spec(numba.typeof(value))), value
