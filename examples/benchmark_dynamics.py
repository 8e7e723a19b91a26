"""Benchmark: the compiled elastic inverse dynamics against Python loops over rigid inverse dynamics.

    .venv/bin/python examples/benchmark_dynamics.py [--samples 2000] [--repeat 7] [--quick]

1. lbr2 at its full required order (10), 2000 samples: the compiled kernel
   (``dynamics.inverse_dynamics``), the numpy reference (``implementation="numpy"``), a Python loop
   over Drake's rigid ``CalcInverseDynamics`` (gravity included) on the same states and, when
   ``pin`` is installed (``pip install '.[bench]'``), a Python loop over Pinocchio's rigid
   ``rnea`` on the same robot built from the same URDF; their ratios, from this one run.
2. One sample (T = 1) online: ``dynamics.FeedForward`` on the derivatives of a 1 kHz trajectory,
   median and 99th percentile over 10,000 calls (Python call included), and ``ff.at(trajectory, t)``.
3. The cost against joints (random arms of 2..12 joints at their required orders) and samples
   (1 .. 10,000), beside the Drake loop and the Pinocchio loop.
4. The largest difference between the compiled and the numpy reference on these cases (relative
   to each output column's largest magnitude).

Times are medians of interleaved rounds (wall clock; each round runs every candidate once, so that
they share the machine's load; ratios are medians of the rounds' ratios).  The kernel runs one
thread per core from two blocks of 64 samples per core on, the loops one thread.  A script, not a test: the figures depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time

import numpy as np

import dynamics
import models

OUTPUTS = ("tau", "theta", "theta_dot", "theta_ddot", "u", "deflection")

try:  # the optional Pinocchio comparison (pip install pin)
    import pinocchio
except ImportError:  # pragma: no cover - depends on the installation
    pinocchio = None


def median_time(fn, repeat: int) -> float:
    """Median wall time [s] of ``repeat`` calls after one warm-up call."""
    fn()
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def interleaved(fns: dict, repeat: int) -> tuple[dict, list[dict]]:
    """Each function once per round, ``repeat`` rounds after a warm-up: the candidates share the
    machine's load of the moment, so their per-round ratios are fair even on a busy machine.
    Returns the median time [s] of each and the rounds' times."""
    for fn in fns.values():
        fn()
    rounds = []
    for _ in range(repeat):
        times = {}
        for name, fn in fns.items():
            start = time.perf_counter()
            fn()
            times[name] = time.perf_counter() - start
        rounds.append(times)
    return {name: float(np.median([r[name] for r in rounds])) for name in fns}, rounds


def ratio(rounds: list[dict], a: str, b: str) -> float:
    """Median over the rounds of time a / time b."""
    return float(np.median([r[a] / r[b] for r in rounds]))


def states(n: int, order: int, samples: int, seed: int = 0) -> np.ndarray:
    """Random states (T, order+1, n): positions in [-pi, pi], derivatives of unit size."""
    rng = np.random.default_rng(seed)
    qd = rng.normal(size=(samples, order + 1, n))
    qd[:, 0] = rng.uniform(-np.pi, np.pi, (samples, n))
    return qd


def largest_difference(robot, qd, **kwargs) -> float:
    """max over output columns of max |compiled - numpy| / max |numpy|."""
    a = dynamics.inverse_dynamics(robot, qd, **kwargs)
    b = dynamics.inverse_dynamics(robot, qd, implementation="numpy", **kwargs)
    worst = 0.0
    for name in OUTPUTS:
        x, y = getattr(a, name), getattr(b, name)
        scale = np.max(np.abs(y), axis=0)
        diff = np.max(np.abs(x - y), axis=0)
        worst = max(worst, float(np.max(np.where(diff == 0, 0.0, diff / np.where(scale == 0, np.inf, scale)))))
    return worst


class PinocchioLoop:
    """A Python loop over Pinocchio's rigid ``rnea`` (gravity included) for the robot's URDF."""

    def __init__(self, robot):
        self.model = pinocchio.buildModelFromUrdf(str(robot.description))
        self.model.gravity.linear = np.asarray(robot.gravity, dtype=float)
        self.data = self.model.createData()
        # our joint order -> Pinocchio's configuration indices (revolute: one coordinate each)
        self.index = np.array([self.model.idx_qs[self.model.getJointId(name)] for name in robot.joint_names])
        if self.model.nq != robot.num_joints:
            raise ValueError(f"Pinocchio sees {self.model.nq} coordinates, the robot has {robot.num_joints}")

    def __call__(self, q, qdot, qddot) -> np.ndarray:
        nq, index = self.model.nq, self.index
        Q, V, A = (np.zeros((len(q), nq)) for _ in range(3))
        Q[:, index], V[:, index], A[:, index] = q, qdot, qddot
        out = np.empty((len(q), nq))
        for t in range(len(q)):  # Pinocchio's Python API is per state
            out[t] = pinocchio.rnea(self.model, self.data, Q[t], V[t], A[t])
        return out[:, index]


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    import numba

    return f"{cpu}, {os.cpu_count()} cores, numba {numba.__version__}, numpy {np.__version__}"


def lbr2_case(args, report: dict) -> None:
    robot = models.load("lbr2")
    T, K = args.samples, robot.required_order
    qd = states(7, K, T)
    orders = dynamics.compiled.compiled_model(robot.model).orders(False, robot.model.joint_orders)
    fns = {
        "compiled": lambda: dynamics.inverse_dynamics(robot, qd),
        "one thread": lambda: dynamics.compiled.run(robot.model, qd, orders, parallel=False),
        "rigid": lambda: dynamics.inverse_dynamics(robot, qd, rigid=True),
        "drake": lambda: robot.rigid_joint_torque(qd[:, 0], qd[:, 1], qd[:, 2]),
    }
    if pinocchio is not None:
        pin = PinocchioLoop(robot)
        fns["pinocchio"] = lambda: pin(qd[:, 0], qd[:, 1], qd[:, 2])
    t, rounds = interleaved(fns, args.repeat)
    numpy_ref = median_time(lambda: dynamics.inverse_dynamics(robot, qd, implementation="numpy"), 3)
    print(f"lbr2, {T} samples, required_order {K} (generic {robot.generic_order}); medians of {args.repeat} "
          f"interleaved rounds:")
    print(f"  compiled inverse_dynamics (elastic)      {t['compiled'] * 1e3:8.2f} ms")
    print(f"  compiled, one thread                     {t['one thread'] * 1e3:8.2f} ms")
    print(f"  compiled, rigid=True                     {t['rigid'] * 1e3:8.2f} ms")
    print(f"  numpy reference (implementation=numpy)   {numpy_ref * 1e3:8.2f} ms")
    print(f"  Python loop, Drake rigid ID              {t['drake'] * 1e3:8.2f} ms")
    print(f"  ratio compiled / Drake loop              {ratio(rounds, 'compiled', 'drake'):8.3f}   "
          f"(one thread: {ratio(rounds, 'one thread', 'drake'):.3f}; target <= 0.5)")
    print(f"  speed-up compiled / numpy reference      {numpy_ref / t['compiled']:8.1f} x")
    if pinocchio is not None:
        check = np.max(np.abs(pin(qd[:50, 0], qd[:50, 1], qd[:50, 2])
                              - robot.rigid_joint_torque(qd[:50, 0], qd[:50, 1], qd[:50, 2])))
        print(f"  Python loop, Pinocchio rigid rnea        {t['pinocchio'] * 1e3:8.2f} ms   (equals Drake's to {check:.1e} Nm)")
        print(f"  ratio compiled / Pinocchio loop          {ratio(rounds, 'compiled', 'pinocchio'):8.3f}   "
              f"(one thread: {ratio(rounds, 'one thread', 'pinocchio'):.3f}; goal <= 1)")
    else:
        print("  (Pinocchio loop: pip install pin, or .venv/bin/pip install '.[bench]')")
    report["lbr2"] = largest_difference(robot, qd)
    report["lbr2 rigid"] = largest_difference(robot, qd, rigid=True)


def latency_case(args) -> None:
    import planner

    robot = models.load("lbr2")
    ff = dynamics.FeedForward(robot)
    step = planner.filtered_step(np.zeros(7), np.full(7, 2.0), order=16, duration=2.5)
    calls = args.calls
    t = np.arange(calls) * 1e-3 % 3.0  # a 1 kHz stream over the motion and its rest
    qd = step.derivatives(t, ff.order)
    ff(qd[0])
    times = np.empty(calls)
    for i in range(calls):
        start = time.perf_counter()
        ff(qd[i])
        times[i] = time.perf_counter() - start
    print(f"\nFeedForward(lbr2), one sample (T = 1, K = {ff.order}), {calls} calls on a 1 kHz stream of a filtered step:")
    print(f"  ff(qd)            median {np.median(times) * 1e6:6.1f} us   99th percentile "
          f"{np.percentile(times, 99) * 1e6:6.1f} us   (target <= 50 us)")
    n_at = min(calls, 2000)
    times = np.empty(n_at)
    for i in range(n_at):
        start = time.perf_counter()
        ff.at(step, t[i])
        times[i] = time.perf_counter() - start
    print(f"  ff.at(step, t)    median {np.median(times) * 1e6:6.1f} us   99th percentile "
          f"{np.percentile(times, 99) * 1e6:6.1f} us   (includes the trajectory's own derivatives)")


def table_case(args, report: dict) -> None:
    sizes = (1, 10, 100, 1000, 10000) if not args.quick else (1, 100, 1000)
    print("\ncost against joints and samples: random arms (general axes) at their required order K;")
    print("compiled elastic / Drake loop" + (" / Pinocchio loop" if pinocchio is not None else "") + " [ms], median of runs")
    header = "   N   K " + "".join(f"{f'T={T}':>28s}" for T in sizes)
    print(header)
    with tempfile.TemporaryDirectory() as directory:
        for n in range(2, 13):
            arm = dynamics.ElasticRobot.from_file(models.random_arm(n, seed=n, directory=directory))
            pin = PinocchioLoop(arm) if pinocchio is not None else None
            if pin is not None:  # the same robot: Pinocchio's rnea equals Drake's inverse dynamics
                x = states(n, 2, 20, seed=1)
                gap = np.max(np.abs(pin(x[:, 0], x[:, 1], x[:, 2]) - arm.rigid_joint_torque(x[:, 0], x[:, 1], x[:, 2])))
                report["pinocchio vs drake"] = max(report.get("pinocchio vs drake", 0.0), float(gap))
            cells = []
            for T in sizes:
                qd = states(n, arm.required_order, T, seed=T)
                fns = {"compiled": lambda: dynamics.inverse_dynamics(arm, qd),
                       "drake": lambda: arm.rigid_joint_torque(qd[:, 0], qd[:, 1], qd[:, 2])}
                if pin is not None:
                    fns["pinocchio"] = lambda: pin(qd[:, 0], qd[:, 1], qd[:, 2])
                t, _ = interleaved(fns, 9 if T <= 100 else 3 if T < 10000 else 1)
                cells.append("/".join(f"{t[name] * 1e3:.3g}" for name in fns))
                report[f"random{n} T={T}"] = largest_difference(arm, qd[:300])
            print(f"  {n:2d}  {arm.required_order:2d} " + "".join(f"{c:>28s}" for c in cells))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--samples", type=int, default=2000)
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--calls", type=int, default=10000, help="FeedForward calls for the latency")
    parser.add_argument("--quick", action="store_true", help="fewer sample counts in the table")
    args = parser.parse_args()

    start = time.perf_counter()
    from dynamics import compiled  # noqa: F401  (numba, and the compiled code from its cache)

    robot = models.load("planar2")
    first = time.perf_counter()
    dynamics.inverse_dynamics(robot, states(2, robot.required_order, 300))
    dynamics.FeedForward(robot)(states(2, robot.required_order, 1)[0])
    print(f"start: import of the kernel {first - start:.2f} s, first calls (serial, threaded, one sample) "
          f"{time.perf_counter() - first:.2f} s (compiles on a machine's first run, else loads the cache)\n")

    report: dict = {}
    lbr2_case(args, report)
    latency_case(args)
    table_case(args, report)
    gap = report.pop("pinocchio vs drake", None)
    worst = max(report, key=report.get)
    print(f"\nlargest compiled-vs-numpy difference over {len(report)} cases (per output column, relative to "
          f"its largest magnitude): {report[worst]:.1e} ({worst})")
    if gap is not None:
        print(f"Pinocchio's rnea equals Drake's inverse dynamics on every arm of the table to {gap:.1e} Nm")
    print(f"machine: {machine()}")


if __name__ == "__main__":
    main()
