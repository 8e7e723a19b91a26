"""Robot files describe a physical robot, and are read within bounds (issue 20).

Invalid link physics in a URDF (a negative principal moment, the triangle inequality violated,
a negative mass): Drake would warn and put values of its own in their place, and a verdict would
be given for another robot; every such file is refused naming the link and the value, and any
warning of Drake's parser is an error. Drive values far outside any real drive (a stiffness of
1e-300 Nm/rad) and payloads far out of scale are refused by their owners. A robot YAML of
nested aliases or deep nesting is refused before it is expanded, and messages quote a value
in a few dozen characters."""

from __future__ import annotations

import shutil
import time

import numpy as np
import pytest
import yaml

import dynamics
import models
from dynamics.values import MAX_YAML_DEPTH, MAX_YAML_NODES
from planner import cli


@pytest.fixture
def planar2(tmp_path):
    """A writable copy of the bundled planar2 model: (yaml path, urdf path)."""
    source = models.path("planar2").parent
    for f in source.iterdir():
        shutil.copy(f, tmp_path / f.name)
    return tmp_path / "planar2.yaml", tmp_path / "planar2.urdf"


LINK1 = '<inertia ixx="0.0012" ixy="0" ixz="0" iyy="0.0422667" iyz="0" izz="0.0422667"/>'


@pytest.mark.parametrize("old, new, words", [
    (LINK1, LINK1.replace('ixx="0.0012"', 'ixx="-0.0012"'),
     ["link 'link1'", "ixx=-0.0012", "principal moments -0.0012, 0.0422667, 0.0422667", "negative"]),
    (LINK1, LINK1.replace('ixx="0.0012"', 'ixx="0.1"'),
     ["link 'link1'", "ixx=0.1", "violates the triangle inequality", "0.0422667, 0.0422667, 0.1"]),
    ('<mass value="2"/>', '<mass value="-2"/>', ["link 'link1' has mass -2 kg", ">= 0"]),
    ('<mass value="2"/>', '<mass value="0"/>', ["link 'link1'", "the link's mass is 0"]),
    ('<mass value="2"/>', '<mass value="nan"/>', ["link 'link1' has mass nan kg"]),
    # within our tolerance, beyond Drake's: its parser warns, which is an error too
    (LINK1, LINK1.replace('ixx="0.0012"', f'ixx="{0.0845334 + 1e-12!r}"'),
     ["Drake cannot parse it: link 'link1'", "triangle inequality"]),
])
def test_invalid_link_physics_is_refused_naming_the_link_and_value(planar2, capsys, old, new, words):
    """Exit 2 with the link and the value, where Drake alone would substitute its own inertia
    and the check would give a verdict (exit 0) for a robot that is not the one described."""
    path, urdf = planar2
    text = urdf.read_text()
    assert text.count(old) >= 1
    urdf.write_text(text.replace(old, new, 1) if old == LINK1 else text.replace(old, new, 1))
    with pytest.raises(dynamics.InputError) as refused:
        dynamics.ElasticRobot.from_file(path)
    for word in words:
        assert word in str(refused.value), refused.value
    assert cli.main(["plan", "--robot", str(path), "--goal", "1,1", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("limit-check: error: ") and err.count("\n") == 1 and words[0] in err, err


def test_the_bundled_models_are_physical():
    """Strict parsing and the link checks accept every bundled model as before."""
    for name in models.names():
        models.load(name)


@pytest.mark.parametrize("key, value, words", [
    ("stiffness", 1e-300, ["'stiffness' = 1e-300 is outside [1e-12, 1e+12]"]),
    ("stiffness", 1e300, ["'stiffness' = 1e+300 is outside"]),
    ("rotor_inertia", 1e-200, ["'rotor_inertia' = 1e-200 is outside"]),
    ("reduction", 1e20, ["'reduction' = 1e+20 is outside"]),
    ("damping", 1e200, ["'damping' = 1e+200 is beyond 1e+12"]),
])
def test_drive_values_far_beyond_any_drive_are_refused(planar2, capsys, key, value, words):
    """A stiffness of 1e-300 Nm/rad made motor torques of 1e300 % of their limit (exit 1 with
    a 300-digit table); now exit 2 naming the joint, key and value."""
    path, _ = planar2
    data = yaml.safe_load(path.read_text())
    data["joints"][0][key] = value
    path.write_text(yaml.safe_dump(data))
    assert cli.main(["plan", "--robot", str(path), "--goal", "1,1", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "joint 1 'j1'" in err and all(w in err for w in words) and err.count("\n") == 1, err


@pytest.mark.parametrize("payload, words", [
    ("1,1e300,0,0", "payload 'com' (1e+300, 0.0, 0.0) is 1e+300 m from its frame"),
    ("1e300", "payload 'mass' 1e+300 kg is more than"),
])
def test_payloads_far_out_of_scale_are_refused(capsys, payload, words):
    """A payload centre of mass at 1e300 m was an IndexError (exit 3) deep in the check."""
    assert cli.main(["plan", "--robot", "planar2", "--goal", "1,1", "--payload", payload, "--quiet"]) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1 and "internal error" not in err, err


def test_gravity_far_out_of_scale_is_refused(planar2):
    path, _ = planar2
    data = yaml.safe_load(path.read_text())
    data["gravity"] = [0.0, 0.0, -1e300]
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(dynamics.InputError, match="'gravity' .* has magnitude 1e\\+300 m/s\\^2"):
        dynamics.ElasticRobot.from_file(path)


# ---------------------------------------------------------------------------------------
# YAML within bounds


def alias_bomb(levels: int, width: int = 9) -> str:
    """Nested aliases: ``width`` references per level, width**levels values expanded."""
    lines = ["a0: &a0 [" + ", ".join(["x"] * width) + "]"]
    lines += [f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * width) + "]" for k in range(1, levels + 1)]
    return "\n".join(lines) + "\n"


def test_a_yaml_of_nested_aliases_is_refused_before_it_is_expanded(planar2, capsys, deadline):
    """1 KB of nested aliases (9 per level, 9^8 = 43 million values): refused at once, with a
    one-line message (it was 4.3 MB of message at x9 per level)."""
    path, _ = planar2
    text = path.read_text().replace("joints:", alias_bomb(8) + "joints:", 1)
    path.write_text(text)
    assert len(text) < 2000
    start = time.perf_counter()
    assert cli.main(["plan", "--robot", str(path), "--goal", "1,1"]) == 2
    err = capsys.readouterr().err
    assert time.perf_counter() - start < 10 and len(err) < 300, err
    assert f"its aliases expand it to more than {MAX_YAML_NODES:,} values" in err, err


def test_a_message_quotes_at_most_a_short_excerpt(planar2, capsys):
    """A value of 9^5 = 59,049 expanded items (within the expansion bound) in a message: quoted
    in a few dozen characters."""
    path, _ = planar2
    levels = ["&a0 [" + ", ".join(["x"] * 9) + "]"]
    levels += [f"&a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]" for k in range(1, 5)]
    path.write_text(path.read_text().replace("stiffness: 2.0e+3", f"stiffness: [{', '.join(levels)}]", 1))
    assert cli.main(["plan", "--robot", str(path), "--goal", "1,1"]) == 2
    err = capsys.readouterr().err
    assert "'stiffness' must be a positive number, got [['x', 'x'" in err and len(err) < 300, err


def test_deep_nesting_is_refused_not_a_recursion_error(planar2, capsys):
    """20,000 levels of [[[...]]] were a RecursionError (exit 3)."""
    path, _ = planar2
    path.write_text("description: planar2.urdf\njoints: " + "[" * 20_000 + "]" * 20_000 + "\n")
    assert cli.main(["plan", "--robot", str(path), "--goal", "1,1"]) == 2
    err = capsys.readouterr().err
    assert f"nested more than {MAX_YAML_DEPTH} levels deep" in err and "internal error" not in err, err
    path.write_text("description: planar2.urdf\njoints: &j [*j]\n")  # an alias in its own anchor
    assert cli.main(["plan", "--robot", str(path), "--goal", "1,1"]) == 2
    assert "refers to a value that contains it" in capsys.readouterr().err


def test_the_catalogue_is_read_within_the_same_bounds(tmp_path, capsys):
    (tmp_path / "drives.yaml").write_text(alias_bomb(8) + "joints: {a1: *a8}\n")
    np.savetxt(tmp_path / "m.csv", np.column_stack([np.arange(3) / 100, np.zeros((3, 7))]), delimiter=",",
               header="t,a1,a2,a3,a4,a5,a6,a7", comments="")
    assert cli.main(["size", "--robot", "lbr2", "--motions", str(tmp_path / "m.csv"), "--catalogue",
                     str(tmp_path / "drives.yaml"), "--workers", "0", "--quiet"]) == 2
    assert "its aliases expand it to more than" in capsys.readouterr().err


def test_catalogue_drives_are_held_to_the_same_range():
    """A candidate drive is a robot YAML's joint entry: the same range, refused when read."""
    from planner.batch import Catalogue

    drive = {"name": "soft", "reduction": 100, "rotor_inertia": 1e-5, "max_motor_torque": 1,
             "max_motor_velocity": 100, "stiffness": 1e-300}
    with pytest.raises(dynamics.InputError, match=r"joint a1\[0\] 'soft': 'stiffness' = 1e-300 is outside "
                                                  r"\[1e-12, 1e\+12\]"):
        Catalogue.from_data({"joints": {"a1": [drive]}})
