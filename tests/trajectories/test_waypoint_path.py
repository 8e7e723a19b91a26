"""The local waypoint path q(s): through every waypoint, C^m, exact derivatives, no ringing."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from dynamics import taylor
from planner.trajectories.waypoint_path import WaypointPath, smoothstep_taylor

from .shared import central_difference


# ------------------------------------------------------------------ waypoint path

def uneven_waypoints(count, seed):
    """Steps of random direction and of lengths spread over three decades."""
    rng = np.random.default_rng(seed)
    steps = rng.normal(size=(count - 1, 7)) * 10.0 ** rng.uniform(-3, 0, (count - 1, 1))
    return np.cumsum(np.vstack([np.zeros(7), steps]), axis=0)


RANDOM_30 = np.random.default_rng(30).uniform(-2, 2, (30, 7))
PATH_CASES = [(2, "random"), (10, "random"), (26, "random"), (10, "uneven"), (26, "uneven")]


@pytest.fixture(scope="module", params=PATH_CASES, ids=[f"m{m}-{kind}" for m, kind in PATH_CASES])
def local_path(request):
    m, kind = request.param
    return WaypointPath(RANDOM_30 if kind == "random" else uneven_waypoints(25, 5), m)


def path_derivatives(path, s, order, side="right"):
    """q^(k)(s), k = 0..order, from the path's Taylor coefficients; (len(s), order+1, N)."""
    return path.taylor(s, order, side=side) * taylor.factorials(order + 1)[:, None]


def path_scales(path, order):
    """max |q^(k)(s)| over a dense sample, k = 0..order."""
    return np.abs(path_derivatives(path, np.linspace(0, 1, 20001), order)).max(axis=(0, 2))


def test_local_path_passes_through_every_waypoint(local_path):
    for side in ("left", "right"):
        q = local_path.taylor(local_path.parameters, 0, side=side)[:, 0]
        assert np.max(np.abs(q - local_path.points)) < 1e-12, side


def test_local_path_derivatives_continuous_to_order_m(local_path):
    """Left and right Taylor coefficients agree for orders 0..m at the waypoints, orders
    3..m vanish there, and order m+1 does jump where the limiter is active (C^m, not more)."""
    m = local_path.smoothness
    inner = local_path.parameters[1:-1]
    left = path_derivatives(local_path, inner, m + 1, side="left")
    right = path_derivatives(local_path, inner, m + 1, side="right")
    scale = path_scales(local_path, m + 1)
    jump = np.abs(left - right).max(axis=(0, 2)) / scale
    assert np.all(jump[:m + 1] < 1e-9), jump
    assert jump[m + 1] > 1e-3
    assert np.all(np.abs(right[:, 3:m + 1]).max(axis=(0, 2)) < 1e-9 * scale[3:m + 1])


def test_local_path_derivatives_match_finite_differences(local_path):
    """q^(k+1) = 4th-order central difference of q^(k), k = 0..m-1, inside segments."""
    m, b = local_path.smoothness, local_path.parameters
    rng = np.random.default_rng(0)
    segment = rng.integers(0, b.size - 1, 100)
    width = b[segment + 1] - b[segment]
    s = b[segment] + rng.uniform(0.1, 0.9, 100) * width
    fd = central_difference(lambda x: path_derivatives(local_path, x, m), s, 1e-4 * width)
    exact = path_derivatives(local_path, s, m)
    error = np.abs(fd[:, :-1] - exact[:, 1:]).max(axis=(0, 2)) / path_scales(local_path, m)[1:]
    assert np.all(error < 1e-8), error
    # __call__ (what TOPP-RA uses) is the same function
    for order in (0, 1, 2):
        assert np.allclose(local_path(s, order), exact[:, order], rtol=1e-14, atol=0)
    assert local_path(0.3).shape == (7,)


def exact_smoothstep_taylor(m, u, order):
    """S^(k)(u)/k! of S = I_u(m+1, m+1) in exact rationals: S' = (u(1-u))^m / B(m+1, m+1),
    Taylor series of u^m and (1-u)^m multiplied out; S from its Bernstein form."""
    u = Fraction(u)
    n = 2 * m + 1
    value = sum(math.comb(n, j) * u ** j * (1 - u) ** (n - j) for j in range(m + 1, n + 1))
    a = [math.comb(m, i) * u ** (m - i) for i in range(m + 1)]
    b = [math.comb(m, i) * (1 - u) ** (m - i) * (-1) ** i for i in range(m + 1)]
    bump = [sum(a[i] * b[k - i] for i in range(max(0, k - m), min(k, m) + 1))
            for k in range(order)]
    inverse_beta = n * math.comb(2 * m, m)
    return [value] + [bump[k - 1] * inverse_beta / k for k in range(1, order + 1)]


@pytest.mark.parametrize("m", [1, 10, 26, 27])
def test_smoothstep_taylor_coefficients_exact_to_degree_55(m):
    u = [Fraction(k, 64) for k in range(65)] + [Fraction(1, 3), Fraction(1, 1000)]
    order = 2 * m + 2
    reference = np.array([[float(c) for c in exact_smoothstep_taylor(m, x, order)] for x in u])
    computed = smoothstep_taylor(np.array([float(x) for x in u]), m, order).T
    scale = np.abs(reference).max(axis=0)
    assert np.all(reference[:, -1] == 0) and np.all(computed[:, -1] == 0)
    error = np.abs(computed - reference)[:, :-1].max(axis=0) / scale[:-1]
    assert np.all(error < 1e-12), error


def test_local_path_does_not_ring(local_path):
    """Each segment stays in the box spanned by its two waypoints (so the path stays in the
    waypoints' bounding box: here checked with 10 % slack as well as to rounding)."""
    b, points = local_path.parameters, local_path.points
    u = np.linspace(0, 1, 201)
    for i in range(b.size - 1):
        q = local_path(b[i] + u * (b[i + 1] - b[i]))
        low, high = np.minimum(points[i], points[i + 1]), np.maximum(points[i], points[i + 1])
        assert np.all(q >= low - 1e-12) and np.all(q <= high + 1e-12), i
    q = local_path(np.linspace(0, 1, 200 * b.size))
    low, high = points.min(axis=0), points.max(axis=0)
    assert np.all(q >= low - 0.1 * (high - low)) and np.all(q <= high + 0.1 * (high - low))
    assert local_path.overshoot.max() < 1e-12


@pytest.mark.parametrize("order", ["forward", "back_and_forth"])
def test_collinear_waypoints_give_a_straight_path(order):
    rng = np.random.default_rng(4)
    origin, direction = rng.uniform(-1, 1, 7), rng.normal(size=7)
    direction /= np.linalg.norm(direction)
    along = {"forward": [0.0, 0.1, 0.5, 2.0, 2.2, 4.0],
             "back_and_forth": [0.0, 1.0, 3.0, 2.0, 2.5, 5.0, -1.0, 0.3]}[order]
    path = WaypointPath(origin + np.outer(along, direction), 10)
    q = path(np.linspace(0, 1, 20001))
    offset = q - origin
    distance = np.linalg.norm(offset - np.outer(offset @ direction, direction), axis=1)
    assert distance.max() < 1e-14 * (1 + np.abs(along).max())
    if order == "forward":   # in order: the straight line at constant speed
        s = np.linspace(0, 1, 101)
        assert np.allclose(path(s, 1), (along[-1] - along[0]) * direction, rtol=1e-12)
        assert np.abs(path(s, 2)).max() < 1e-10


def test_two_waypoints_give_the_chord():
    path = WaypointPath([[0.0, 1.0], [2.0, -1.0]], 26)
    s = np.linspace(0, 1, 11)
    assert np.allclose(path(s), np.outer(1 - s, [0.0, 1.0]) + np.outer(s, [2.0, -1.0]),
                       rtol=0, atol=1e-15)
    assert np.all(path.taylor(s, 26)[:, 2:] == 0)
