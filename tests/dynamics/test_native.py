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
    """A build made with the GIL released (the recipe before ``HOLDS_GIL``) has another key, so
    the rule "AOT kernels on one thread" never loads it."""
    source = native.Path(kernel.__file__)
    held = native.key(source)
    monkeypatch.setattr(native, "HOLDS_GIL", False)
    assert native.key(source) != held


def test_an_aot_kernel_holds_the_gil_and_the_split_runs_in_one_call(iiwa_inputs):
    """While the AOT inverse-dynamics kernel runs, a Python thread that stamps the clock as fast
    as it can stamps nothing: the longest pause between its stamps is at least most of the
    kernel's own time (the kernel holds the GIL: ``native.HOLDS_GIL``; a kernel that released
    it would leave pauses of a switch interval, 5 ms). And ``split_over_threads`` runs the whole
    range in one call on the calling thread."""
    import threading
    import time
    aot_or_skip("dynamics.kernel")
    assert not native.concurrent()
    qd, args, sizes = iiwa_inputs[0]
    qd = np.concatenate([qd] * 12)  # 3600 samples: tens of ms in the kernel
    out = np.empty((7, qd.shape[0], qd.shape[2]))
    work, work1 = kernel._work(*sizes, kernel.BLOCK), kernel._work(*sizes, 1)

    def call() -> float:
        start = time.perf_counter()
        kernel._serial(qd, 0, qd.shape[0], qd.shape[0], args, work, work1, out)
        return time.perf_counter() - start

    alone = min(call() for _ in range(3))
    stamps, done = [], threading.Event()

    def stamp() -> None:
        while not done.is_set():
            stamps.append(time.perf_counter())

    ticker = threading.Thread(target=stamp)
    ticker.start()
    while not stamps:
        time.sleep(0.001)
    call()
    done.set()
    ticker.join()
    assert np.diff(stamps).max() > 0.75 * alone, (alone, np.diff(stamps).max())
    calls = []
    compiled.split_over_threads(lambda a, b: calls.append((a, b, threading.get_ident())), 100_000)
    assert calls == [(0, 100_000, threading.get_ident())]


def test_argument_types_are_numbas():
    """The spec of a value is the spec of its numba type (what the build records)."""
    numba = pytest.importorskip("numba")
    values = [np.zeros((3, 4)), np.zeros((3, 4))[:, ::2], np.asfortranarray(np.zeros((3, 4))),
              np.zeros(5, dtype=np.int64), 3, 2.5, True, np.float64(1.0), (1, np.ones(2), (False, 2.0))]
    readonly = np.zeros(3)
    readonly.setflags(write=False)
    for value in values + [readonly]:
        assert native._spec(value) == native._parse(native._numba_spec(numba.typeof(value))), value
