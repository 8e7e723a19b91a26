"""The compiled kernel (``dynamics/kernel.py``) equals the numpy reference (``dynamics/inverse.py``).

Every output column (tau, theta, theta_dot, theta_ddot, u, deflection of each joint) of the
compiled ``inverse_dynamics`` is compared with ``implementation="numpy"`` to 1e-12 relative to the
column's largest magnitude, elastic and rigid, on every bundled robot, random arms of 2..12
joints (general, orthogonal and parallel axes), a branched tree, soft heavy drives (where every
order of theta matters), viscous damping, the untruncated orders 2N, and sample counts that hit
every path of the kernel: one sample, one sample with more derivatives than needed, a partial
block, a padded block, blocks on several threads plus single samples.  ``FeedForward`` (one
sample at a time) equals the batch call.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

import dynamics
import models
from dynamics import compiled, kernel, verification

OUTPUTS = ("tau", "theta", "theta_dot", "theta_ddot", "u", "deflection", "motor_friction")
SOFT = verification.SOFT_DRIVE
TOL = 1e-12
# one sample; a partial block (singles); a padded block; several blocks (threads) + singles
SAMPLES = (1, 7, kernel.BLOCK - 3, 2 * compiled.PARALLEL_MIN_BLOCKS * kernel.BLOCK + 5)


def column_errors(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """max |a - b| per column over max |b| per column (0/0 counts as 0)."""
    diff = np.max(np.abs(a - b), axis=0)
    scale = np.max(np.abs(b), axis=0)
    return np.where(diff == 0, 0.0, diff / np.where(scale == 0, np.inf, scale))


def assert_equal_to_reference(model, qd, label, **kwargs) -> float:
    compiled = dynamics.inverse_dynamics(model, qd, **kwargs)
    reference = dynamics.inverse_dynamics(model, qd, implementation="numpy", **kwargs)
    assert compiled.rigid == reference.rigid
    worst = 0.0
    for name in OUTPUTS:
        a, b = getattr(compiled, name), getattr(reference, name)
        assert a.shape == b.shape == (qd.shape[0], qd.shape[2]), (label, name)
        assert np.all(np.isfinite(a)), (label, name)
        err = column_errors(a, b)
        assert np.all(err <= TOL), (label, name, err.tolist())
        worst = max(worst, float(err.max()))
    return worst


def random_states(n: int, order: int, samples: int, seed: int) -> np.ndarray:
    """Random positions in [-pi, pi] and random derivatives of unit size, (T, order+1, n)."""
    rng = np.random.default_rng(seed)
    qd = rng.normal(size=(samples, order + 1, n))
    qd[:, 0] = rng.uniform(-np.pi, np.pi, (samples, n))
    return qd


soft_copy = verification.soft_drives


# --- a branched robot: a torso joint carrying a 3-joint and a 2-joint arm ---------------------

def _link(name: str, mass: float, com: str, ixx: float, iyy: float, izz: float) -> str:
    small = 0.1 * min(ixx, iyy, izz)  # products of inertia, a tilted inertial frame
    return (f'  <link name="{name}"><inertial><origin xyz="{com}" rpy="0.1 -0.2 0.3"/><mass value="{mass}"/>'
            f'<inertia ixx="{ixx}" ixy="{small}" ixz="{-small}" iyy="{iyy}" iyz="{small / 2}" izz="{izz}"/>'
            f'</inertial></link>\n')


def _joint(name: str, parent: str, child: str, xyz: str, rpy: str, axis: str) -> str:
    return (f'  <joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
            f'<limit lower="-3" upper="3" effort="100" velocity="5"/></joint>\n')


TREE_JOINTS = [  # name, parent link, child link, origin, rpy, axis: base to tip
    ("torso", "base", "chest", "0 0 0.3", "0 0 0", "0 0 1"),
    ("l1", "chest", "l_upper", "0 0.2 0.4", "0.3 0 0", "0 1 0"),
    ("l2", "l_upper", "l_fore", "0.3 0 0", "0 0 0.2", "0 1 0"),
    ("l3", "l_fore", "l_hand", "0.25 0 0", "0 0.4 0", "1 0 0"),
    ("r1", "chest", "r_upper", "0 -0.2 0.4", "-0.3 0 0", "0 1 0"),
    ("r2", "r_upper", "r_fore", "0.3 0.02 0", "0 0 -0.2", "0.6 0.8 0"),
]


def tree_robot(directory: Path, soft: bool = False) -> dynamics.ElasticRobot:
    links = [("base", 5.0, "0 0 0.1", 0.05, 0.05, 0.05), ("chest", 8.0, "0.02 0 0.25", 0.2, 0.18, 0.1),
             ("l_upper", 2.0, "0.15 0.01 0", 0.01, 0.03, 0.03), ("l_fore", 1.5, "0.12 0 0.01", 0.008, 0.02, 0.02),
             ("l_hand", 0.5, "0.04 0 0", 0.002, 0.002, 0.002), ("r_upper", 2.0, "0.15 -0.01 0", 0.01, 0.03, 0.03),
             ("r_fore", 1.5, "0.12 0 -0.01", 0.008, 0.02, 0.02)]
    urdf = '<?xml version="1.0"?>\n<robot name="tree">\n'
    urdf += "".join(_link(*link) for link in links) + "".join(_joint(*joint) for joint in TREE_JOINTS)
    urdf += "</robot>\n"
    (directory / "tree.urdf").write_text(urdf)
    drive = SOFT if soft else {"reduction": 100.0, "stiffness": 3.0e3, "rotor_inertia": 5.0e-5}
    joints = [{"name": j[0], **drive, "max_motor_torque": 2.0, "max_motor_velocity": 600.0} for j in TREE_JOINTS]
    joints[3]["rotor_axis"] = [0.0, 0.6, 0.8]  # a rotor off its joint axis
    path = directory / ("soft_tree.yaml" if soft else "tree.yaml")
    path.write_text(yaml.safe_dump({"description": "tree.urdf", "joints": joints}))
    return dynamics.ElasticRobot.from_file(path)


RANDOM_ARMS = [(n, 40 + n, ("general", "orthogonal", "parallel")[n % 3]) for n in range(2, 13)]


@pytest.fixture(scope="module")
def robots(tmp_path_factory):
    """name -> ElasticRobot: the bundled robots, random arms of 2..12 joints, the tree, and
    soft-drive copies of lbr2, a random 5-joint arm and the tree."""
    d = tmp_path_factory.mktemp("kernel_robots")
    out = {name: models.load(name) for name in models.names()}
    for n, seed, axes in RANDOM_ARMS:
        out[f"random{n}"] = dynamics.ElasticRobot.from_file(models.random_arm(n, seed, d, axes=axes))
    out["tree"] = tree_robot(d)
    out["soft_lbr2"] = soft_copy(models.path("lbr2"), d)
    out["soft_random5"] = soft_copy(models.random_arm(5, 7, d, axes="general"), d)
    out["soft_tree"] = tree_robot(d, soft=True)
    return out


def test_the_tree_branches(robots):
    """The tree really is one: the torso link carries both arms."""
    model = robots["tree"].model
    assert model.parent.tolist() == [-1, 0, 1, 2, 0, 4]
    assert model.children(0) == [1, 4]


@pytest.mark.parametrize("rigid", [False, True], ids=["elastic", "rigid"])
def test_compiled_equals_reference_on_every_robot(robots, rigid):
    for name, robot in robots.items():
        order = 2 if rigid else robot.required_order
        for samples in SAMPLES:
            qd = random_states(robot.num_joints, order, samples, seed=samples + robot.num_joints)
            assert_equal_to_reference(robot.model, qd, (name, samples), rigid=rigid)


def test_more_derivatives_than_needed(robots):
    """K larger than the model needs: the extra derivatives are ignored, T = 1 and T > 1."""
    for name in ("lbr2", "tree", "random4"):
        robot = robots[name]
        for samples in (1, 100):
            qd = random_states(robot.num_joints, robot.required_order + 3, samples, seed=3)
            assert_equal_to_reference(robot.model, qd, (name, samples))
            assert_equal_to_reference(robot.model, qd, (name, samples), rigid=True)


def test_untruncated_orders(robots):
    """joint_orders = 2N (the generic, untruncated computation) in both implementations."""
    for name in ("lbr2", "planar2", "arm3", "tree", "soft_tree", "soft_lbr2", "random6"):
        robot = robots[name]
        n = robot.num_joints
        qd = random_states(n, 2 * n + 2, 70, seed=n)
        assert_equal_to_reference(robot.model, qd, name, joint_orders=np.full(n, 2 * n))
        # per-joint orders between the model's and the generic ones
        mixed = np.maximum(robot.joint_orders, np.arange(n) + 3)
        assert_equal_to_reference(robot.model, qd, (name, "mixed"), joint_orders=mixed)


def test_damping(robots):
    """Viscous joint damping: u_i = H^T f_i + d_i qdot_i, theta from it, in both."""
    for name in ("lbr2", "tree", "soft_random5", "random3"):
        model = robots[name].model
        damped = dataclasses.replace(model, damping=np.linspace(0.5, 3.0, model.num_joints))
        qd = random_states(model.num_joints, model.required_order, 90, seed=5)
        assert_equal_to_reference(damped, qd, name)
        assert_equal_to_reference(damped, qd, name, rigid=True)
        plain = dynamics.inverse_dynamics(model, qd)
        assert np.max(np.abs(dynamics.inverse_dynamics(damped, qd).u - plain.u)) > 1e-3  # it acts


def with_drive_terms(model, qd):
    """The model with every term of drives.py, sized from its frictionless solution of qd (the
    cubic term as large as the linear one at the largest deflection, friction ~10 % of tau)."""
    res = dynamics.inverse_dynamics(model, qd)
    d, u, tau, w = (np.abs(x).max(axis=0) for x in (res.deflection, res.u, res.tau, res.theta_dot))
    n = model.num_joints
    return dataclasses.replace(model, stiffness_cubic=model.stiffness / d**2, motor_viscous=0.05 * tau / w,
                               motor_coulomb=0.1 * tau, motor_stribeck=np.full(n, 0.5), joint_coulomb=0.05 * u,
                               joint_stribeck=np.full(n, 0.2))


def test_drive_terms(robots):
    """Motor friction, hardening springs, link-side friction (drives.py): both implementations
    alike, elastic and rigid, blocks and single samples, untruncated orders, FeedForward."""
    for name in ("lbr2", "iiwa14", "tree", "soft_lbr2", "soft_random5", "random4"):
        model = robots[name].model
        n = model.num_joints
        for samples in SAMPLES:
            qd = random_states(n, 2 * n + 2, samples, seed=samples)
            terms = with_drive_terms(model, qd[:, : model.required_order + 1])
            assert_equal_to_reference(terms, qd, (name, samples))
            assert_equal_to_reference(terms, qd, (name, samples), rigid=True)
        assert_equal_to_reference(terms, qd, (name, "full"), joint_orders=np.full(n, 2 * n))
        ff = dynamics.FeedForward(terms)
        batch = dynamics.inverse_dynamics(terms, qd)
        for out in OUTPUTS:
            assert np.all(column_errors(getattr(ff(qd[3]), out)[None], getattr(batch, out)[3][None]) <= TOL)
        assert np.max(np.abs(batch.tau - dynamics.inverse_dynamics(model, qd).tau)) > 1e-3  # they act


def test_soft_drives_on_smooth_motions(robots):
    """Soft heavy drives on sinusoidal motions, where the elastic terms are as large as the
    solution: the compiled per-joint truncation equals the reference and the untruncated one."""
    for name in ("soft_lbr2", "soft_random5", "soft_tree"):
        robot = robots[name]
        n = robot.num_joints
        rng = np.random.default_rng(n)
        a, w, p = rng.uniform(0.2, 0.6, n), rng.uniform(0.5, 1.2, n), rng.uniform(0, 2 * np.pi, n)
        t = np.linspace(0.0, 2.0, 133)[:, None, None]
        k = np.arange(2 * n + 3)[None, :, None]
        qd = a * w**k * np.sin(w * t + p + k * np.pi / 2)
        assert_equal_to_reference(robot.model, qd, name)
        truncated = dynamics.inverse_dynamics(robot.model, qd[:, : robot.required_order + 1])
        full = dynamics.inverse_dynamics(robot.model, qd, joint_orders=np.full(n, 2 * n))
        for out in OUTPUTS:
            assert np.all(column_errors(getattr(truncated, out), getattr(full, out)) <= TOL), (name, out)


def test_results_do_not_depend_on_blocks_or_threads(robots):
    """Serial and threaded runs, and any split of the samples, give the same numbers."""
    robot = robots["lbr2"]
    model = robot.model
    qd = random_states(7, robot.required_order, 3 * kernel.BLOCK + 11, seed=9)
    orders = compiled.compiled_model(model).orders(False, model.joint_orders)
    serial = compiled.run(model, qd, orders, parallel=False)
    threaded = compiled.run(model, qd, orders, parallel=True)
    pieces = np.concatenate([compiled.run(model, qd[a:b], orders) for a, b in ((0, 1), (1, 70), (70, 203))], axis=1)
    assert np.array_equal(serial, threaded)
    assert np.array_equal(serial, pieces)


@pytest.mark.parametrize("rigid", [False, True], ids=["elastic", "rigid"])
def test_feed_forward_equals_the_batch_call(robots, rigid):
    for name in ("lbr2", "arm3", "tree", "soft_random5"):
        robot = robots[name]
        ff = dynamics.FeedForward(robot, rigid=rigid)
        assert ff.order == (2 if rigid else robot.required_order)
        qd = random_states(robot.num_joints, ff.order + 2, 40, seed=11)
        batch = dynamics.inverse_dynamics(robot, qd, rigid=rigid)
        for t in range(len(qd)):
            sample = ff(qd[t])
            for out in OUTPUTS:
                assert np.all(column_errors(getattr(sample, out)[None], getattr(batch, out)[t][None]) <= TOL)
        first = ff(qd[0])
        kept = first.tau.copy()
        ff(qd[1])
        assert np.array_equal(first.tau, kept)  # a result is not overwritten by the next call


def test_feed_forward_at_a_trajectory_time(robots):
    import planner

    robot = robots["lbr2"]
    step = planner.filtered_step(np.zeros(7), np.full(7, 1.0), order=16, duration=1.5)
    ff = dynamics.FeedForward(robot)
    times = np.array([0.0, 0.2, 0.55, 1.3])
    batch = dynamics.inverse_dynamics(robot, step.derivatives(times, robot.required_order))
    for i, t in enumerate(times):
        sample = ff.at(step, t)
        assert np.all(column_errors(sample.tau[None], batch.tau[i][None]) <= TOL)
        assert np.all(column_errors(sample.theta_dot[None], batch.theta_dot[i][None]) <= TOL)


def test_feed_forward_with_untruncated_orders(robots):
    robot = robots["soft_tree"]
    n = robot.num_joints
    ff = dynamics.FeedForward(robot.model, joint_orders=np.full(n, 2 * n))
    qd = random_states(n, 2 * n + 2, 5, seed=2)
    batch = dynamics.inverse_dynamics(robot.model, qd, joint_orders=np.full(n, 2 * n), implementation="numpy")
    for t in range(len(qd)):
        assert np.all(column_errors(ff(qd[t]).u[None], batch.u[t][None]) <= TOL)


def test_bad_input_is_refused_alike(robots):
    robot = robots["lbr2"]
    qd = random_states(7, robot.required_order, 3, seed=1)
    for implementation in ("compiled", "numpy"):
        with pytest.raises(dynamics.InputError, match="order 10"):
            dynamics.inverse_dynamics(robot, qd[:, :9], implementation=implementation)
        bad = qd.copy()
        bad[1, 4, 2] = np.nan
        with pytest.raises(dynamics.InputError, match="NaN"):
            dynamics.inverse_dynamics(robot, bad, implementation=implementation)
        with pytest.raises(dynamics.InputError, match="joint_orders"):
            dynamics.inverse_dynamics(robot, qd, joint_orders=[1] * 7, implementation=implementation)
    with pytest.raises(dynamics.InputError, match="implementation"):
        dynamics.inverse_dynamics(robot, qd, implementation="fortran")
    ff = dynamics.FeedForward(robot)
    with pytest.raises(dynamics.InputError, match="shape"):
        ff(qd[0, :5])
    with pytest.raises(dynamics.InputError, match="NaN"):
        ff(np.full((11, 7), np.inf))
    with pytest.raises(dynamics.InputError, match="joint_orders"):
        dynamics.FeedForward(robot, joint_orders=[0] * 7)


def test_compiled_model_is_cached_per_model_and_not_kept_alive(robots):
    import gc
    import weakref

    model = robots["arm3"].model
    assert compiled.compiled_model(model) is compiled.compiled_model(model)
    copy = dataclasses.replace(model, damping=np.ones(3))
    assert compiled.compiled_model(copy) is not compiled.compiled_model(model)
    ref = weakref.ref(copy)
    key = id(copy)
    del copy
    gc.collect()
    assert ref() is None and key not in compiled._MODELS


def test_a_second_process_loads_the_compiled_code_from_the_cache():
    """After one process has compiled (and cached) the JIT kernel, a new process compiles
    nothing: every compiled function it calls comes from numba's on-disk cache. (Both with
    ``ELASTIC_MOTION_JIT=1``: numba's kernels, not the warm step's AOT build, dynamics/native.py.)"""
    import os
    import subprocess
    import sys

    script = (
        "import numpy as np, dynamics, models\n"
        "from dynamics import kernel\n"
        "robot = models.load('planar2')\n"
        "qd = np.random.default_rng(0).normal(size=(300, robot.required_order + 1, 2))\n"
        "dynamics.inverse_dynamics(robot, qd)\n"
        "dynamics.FeedForward(robot)(qd[0])\n"
        "for f in (kernel._serial, kernel._singles, kernel._work):\n"
        "    print(f.__name__, sum(f.stats.cache_hits.values()), sum(f.stats.cache_misses.values()))\n"
    )
    env = {**os.environ, "ELASTIC_MOTION_JIT": "1"}
    for _ in range(2):  # the first one compiles what is not cached yet
        done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=600,
                              check=True, env=env)
    rows = [line.split() for line in done.stdout.split("\n") if line.strip()]
    assert [row[0] for row in rows] == ["_serial", "_singles", "_work"], done.stdout
    for name, hits, misses in rows:
        assert int(hits) >= 1 and int(misses) == 0, (name, hits, misses)
