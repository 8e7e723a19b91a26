"""Robots shared by the file and export tests."""

from __future__ import annotations

import pytest

import models

from .shared import GOALS


@pytest.fixture(scope="module")
def robots():
    return {name: models.load(name) for name in GOALS}
