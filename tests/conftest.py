"""Shared test fixtures, and the order of the tests on pytest-xdist workers."""

from __future__ import annotations

import os
import signal

import pytest


@pytest.fixture
def deadline():
    """Fail instead of hanging (or eating the memory) if the test does not end in 30 s:
    for calls that must refuse quickly or end by themselves (a search must not loop)."""
    def expire(*_):
        raise TimeoutError("the call did not return within 30 s")
    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(30)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, previous)


def _unit(item: pytest.Item) -> tuple[str, bool]:
    """The unit of work pytest-xdist's ``--dist loadgroup`` hands one worker, and whether it is
    a group: the item's ``xdist_group`` (a module whose module-scoped fixtures are costly, as a
    Dask cluster or a browser: computed once, on one worker), else the item itself."""
    mark = item.get_closest_marker("xdist_group")
    return (f"group {mark.args[0]}", True) if mark else (item.nodeid, False)


def pytest_collection_modifyitems(config, items):
    """On pytest-xdist workers: the long units of work first -- the groups and the tests marked
    ``slow``, in collection order, each group's items in their order -- then the others, so
    that the longest work starts first and the two workers end together (pyproject's addopts:
    ``--dist loadgroup --no-loadscope-reorder``, so the scheduler keeps this order). A run
    without xdist keeps pytest's order (a module's fixtures set up once)."""
    if not os.environ.get("PYTEST_XDIST_WORKER"):
        return
    first, long = {}, set()
    for index, item in enumerate(items):
        unit, group = _unit(item)
        first.setdefault(unit, index)
        if group or item.get_closest_marker("slow"):
            long.add(unit)
    units = [_unit(item)[0] for item in items]
    order = {id(item): (unit not in long, first[unit], index) for index, (item, unit) in enumerate(zip(items, units))}
    items.sort(key=lambda item: order[id(item)])
