"""Shared test fixtures."""

from __future__ import annotations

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
