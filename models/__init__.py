"""Bundled elastic-joint robot models and random arm and tree generators.

A bundled robot ``<name>`` is ``models/<name>/<name>.yaml`` (drivetrain data) plus the URDF/SDF
that the YAML's ``description`` names, relative to the YAML file.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from .random_arm import random_arm
from .random_tree import random_tree

if TYPE_CHECKING:
    from dynamics import ElasticRobot

__all__ = ["names", "path", "locate", "load", "random_arm", "random_tree"]

_ROOT = Path(__file__).resolve().parent


def names() -> list[str]:
    """Sorted names of the bundled robots (``models/<name>/<name>.yaml``)."""
    return sorted(p.stem for p in _ROOT.glob("*/*.yaml") if p.stem == p.parent.name)


def path(name: str) -> Path:
    """Path of the bundled robot's YAML file; an unknown name raises
    ``dynamics.errors.UnknownNameError`` (a ValueError and KeyError) listing the bundled ones."""
    bundled = names()
    if name not in bundled:
        from dynamics.errors import unknown_name  # imports nothing heavy

        raise unknown_name("robot", name, bundled, "bundled robots:")
    return _ROOT / name / f"{name}.yaml"


def locate(robot: str | os.PathLike) -> Path:
    """The robot YAML file that ``robot`` names: a bundled model's name, or a path to a robot
    YAML file (ending in .yaml or .yml, or existing; returned as given). For neither,
    ``dynamics.errors.UnknownNameError`` (an InputError) listing the bundled models, with the
    closest one suggested ("did you mean 'iiwa14'?")."""
    text = os.fspath(robot)
    bundled = names()
    if text in bundled:
        return path(text)
    candidate = Path(text)
    if candidate.suffix.lower() in (".yaml", ".yml") or candidate.exists():
        return candidate
    from dynamics.errors import unknown_name  # imports nothing heavy

    raise unknown_name("robot", text, bundled, "neither a robot YAML file (.yaml, .yml) nor a bundled "
                       "robot:")


def load(robot: str | os.PathLike) -> ElasticRobot:
    """The ``dynamics.ElasticRobot`` that ``robot`` names: a bundled model's name or a robot
    YAML file's path (:func:`locate`; an unknown name suggests the closest bundled one)."""
    import dynamics  # lazily: the model data does not need the dynamics code

    return dynamics.ElasticRobot.from_file(locate(robot))
