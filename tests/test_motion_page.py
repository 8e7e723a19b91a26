"""The motion page (planner/motion_page.py): its content read back from the HTML, and the
page itself in headless Chromium (console, network, cursor, seeking, a screenshot)."""

from __future__ import annotations

import base64
import json
import re
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest

import dynamics
import models
import planner
from planner import motion_page
from planner.io import outputs
from planner.motion_page import frame_positions, frame_times, write_motion_page

from . import browser

ROBOT = "lbr2"
# one pytest-xdist worker runs this module: the page and the chromium that shows it (module
# fixtures) are made once, not on each worker
pytestmark = pytest.mark.xdist_group("motion_page")
DURATION = 1.5  # [s] of the step; the report adds a 0.3 s tail
FPS = 30.0
# http(s) strings in Meshcat's own script that are never fetched when the page is viewed:
# XML namespaces, links in comments and messages, WebXR controller profiles (VR mode only)
NOT_FETCHED = {"www.w3.org", "developer.mozilla.org", "beej.us", "immersiveweb.dev",
               "cdn.jsdelivr.net"}


@pytest.fixture(scope="module")
def robot():
    return models.load(ROBOT)


@pytest.fixture(scope="module")
def step(robot):
    return planner.filtered_step([0.0] * robot.num_joints, [1.2] * robot.num_joints,
                                 order=16, duration=DURATION)


@pytest.fixture(scope="module")
def report(robot, step):
    return planner.check_limits(robot, step, margin=0.1)


@pytest.fixture(scope="module")
def page(robot, report, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("page") / "motion.html"
    assert write_motion_page(path, robot, report, title="lbr2 <step>", frame_rate=FPS) == path
    return path


@pytest.fixture(scope="module")
def text(page) -> str:
    return page.read_text(encoding="utf-8")


def embedded_data(text: str) -> dict:
    found = re.search(r'<script type="application/json" id="motion-page-data">(.*?)</script>',
                      text, re.S)
    assert found, "the page has no embedded data"
    return json.loads(found.group(1))


# ---------------------------------------------------------------------------------------
# the file


def test_page_is_one_offline_file(page, text):
    assert [p.name for p in page.parent.iterdir()] == ["motion.html"]  # no partial file left
    assert "<title>lbr2 &lt;step&gt;</title>" in text
    # nothing is loaded from elsewhere: no element, url() or fetch of an http(s) address ...
    for pattern in (r"""<(?:script|link|img|iframe|source|embed|object|video|audio)\b[^>]*"""
                    r"""\b(?:src|href|data)\s*=\s*["']?\s*(?:https?:)?//""",
                    r"""url\(\s*["']?\s*(?:https?:)?//""",
                    r"""fetch\(\s*["'`]\s*https?:""", r"""import\(\s*["'`]\s*https?:"""):
        assert not re.search(pattern, text, re.I), pattern
    # ... and the only http(s) strings are known never to be fetched (the browser test
    # below records every request the page makes)
    hosts = set(re.findall(r"https?://([A-Za-z0-9.-]+)", text))
    assert hosts <= NOT_FETCHED, hosts - NOT_FETCHED
    # Meshcat's script is inline, and the scene and its animation are data: URLs
    assert '<script type="text/javascript">/*! For license information' in text
    assert {c["type"] for c in meshcat_commands(text)} >= {"set_object", "set_animation"}


def test_embedded_data_is_the_reports_utilization(robot, report, text):
    data = embedded_data(text)
    assert data["title"] == "lbr2 <step>" and data["joints"] == robot.joint_names
    assert data["feasible"] == report.feasible and data["summary"] == report.summary()
    np.testing.assert_allclose(data["t"], report.t, atol=1e-6)
    # independent recomputation from the report and the robot's limits
    lower, upper = robot.joint_lower, robot.joint_upper
    expected = {
        "motor_torque": np.abs(report.elastic.tau) / robot.max_motor_torque,
        "motor_velocity": np.abs(report.elastic.theta_dot) / robot.max_motor_velocity,
        "spring_torque": np.abs(report.elastic.u) / robot.max_joint_torque,
        "deflection": np.abs(report.elastic.deflection) / robot.max_deflection,
        "position": np.abs(report.q - 0.5 * (lower + upper)) / (0.5 * (upper - lower)),
    }
    shown = set()
    for quantity in data["quantities"]:
        allowed = 100.0 if quantity["quantity"] == "position" else 90.0
        assert quantity["allowed_percent"] == pytest.approx(allowed)
        for series in quantity["series"]:
            j = robot.joint_names.index(series["joint"])
            assert series["index"] == j
            np.testing.assert_allclose(series["percent"], 100 * expected[quantity["quantity"]][:, j],
                                       atol=6e-4, rtol=0)
            check = report.check(series["joint"], quantity["quantity"])
            assert series["peak_percent"] == pytest.approx(100 - check.margin_percent, abs=1e-4)
            assert series["time"] == check.time
            assert series["violations"] == [list(v) for v in check.violations]
            shown.add((series["joint"], quantity["quantity"]))
    assert shown == {(c.joint, c.quantity) for c in report.checks}
    assert data["frames"] == len(frame_times(report.t[-1], FPS)) and data["frame_rate"] == FPS
    # every moving link is tinted by the joint that moves it (the flange by a7: welded)
    links = {link["path"]: link["joint"] for link in data["links"]}
    assert links == {**{f"/drake/visualizer/lbr2/link{k}": k - 1 for k in range(1, 8)},
                     "/drake/visualizer/lbr2/flange": 6}


def test_long_reports_keep_their_peaks(robot, report, monkeypatch):
    monkeypatch.setattr(motion_page, "MAX_PLOT_POINTS", 100)
    data = motion_page.page_data(robot, report)
    assert len(data["t"]) == 100
    rho = np.abs(report.elastic.theta_dot) / robot.max_motor_velocity
    velocity = next(q for q in data["quantities"] if q["quantity"] == "motor_velocity")
    for series in velocity["series"]:
        assert len(series["percent"]) == 100
        assert max(series["percent"]) == pytest.approx(100 * rho[:, series["index"]].max(), abs=6e-4)


def test_recording_plays_q_of_t(robot, report, step, text):
    """The recorded animation read back from the page: one key per frame, body poses that
    are the forward kinematics of q(k / fps), on the robot's own plant (root welded)."""
    animation = next(c for c in meshcat_commands(text) if c["type"] == "set_animation")
    tracks = {(a["path"], t["name"]): t for a in animation["animations"] for t in a["clip"]["tracks"]}
    frames = frame_times(report.t[-1], FPS)
    assert len(frames) == int(np.ceil((DURATION + report.tail) * FPS - 1e-9)) + 1
    assert {a["clip"]["fps"] for a in animation["animations"]} == {FPS}
    plant = robot.plant
    context = plant.CreateDefaultContext()
    grid = {round(t, 9): i for i, t in enumerate(report.t)}
    for k in (0, 3, 17, 30, 44, len(frames) - 1):
        q = frame_positions(report, [frames[k]])[0]
        # the frame shows q(t): the trajectory itself, within the report grid's linear
        # interpolation, and exactly the report's sample where a frame time is on its grid
        t = min(frames[k], report.t[-1])
        np.testing.assert_allclose(q, step.derivatives(np.array([t]), 0)[0, 0], atol=1e-5)
        if round(t, 9) in grid:
            np.testing.assert_array_equal(q, report.q[grid[round(t, 9)]])
        x = np.zeros(plant.num_positions())
        x[robot.position_index] = q
        plant.SetPositions(context, x)
        for body in ("link1", "link4", "link7", "flange"):
            X = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName(body))
            path = f"/drake/visualizer/lbr2/{body}"
            position, quaternion = tracks[(path, ".position")], tracks[(path, ".quaternion")]
            assert [key["time"] for key in position["keys"]] == list(range(len(frames)))
            np.testing.assert_allclose(position["keys"][k]["value"], X.translation(), atol=1e-12)
            w, x, y, z = X.rotation().ToQuaternion().wxyz()
            recorded = np.array(quaternion["keys"][k]["value"])  # three.js order x, y, z, w
            assert min(np.abs(recorded - [x, y, z, w]).max(),
                       np.abs(recorded + [x, y, z, w]).max()) < 1e-12


def test_frames():
    np.testing.assert_allclose(frame_times(1.0, 30.0), np.arange(31) / 30)
    assert frame_times(1.01, 30.0)[-1] == pytest.approx(31 / 30)
    assert list(frame_times(0.0, 30.0)) == [0.0]


def test_geometry_that_cannot_be_found_is_skipped_with_a_note(report, tmp_path, caplog):
    """A description whose mesh files are missing or in an unknown package: those visuals
    (and all collision geometry) are left out, the primitives drawn, the page says so and a
    warning is logged for each."""
    source = Path(models.path(ROBOT)).parent
    urdf = (source / "lbr2.urdf").read_text()
    bad = ('<visual><geometry><mesh filename="package://no_such_package/link1.obj"/></geometry></visual>'
           '<visual><geometry><mesh filename="meshes/missing.gltf"/></geometry></visual>'
           '<collision><geometry><mesh filename="meshes/missing.obj"/></geometry></collision>')
    urdf = urdf.replace('<link name="link1">', f'<link name="link1">{bad}', 1)
    texture = '<material name="skin"><texture filename="textures/missing.png"/></material>'
    urdf = urdf.replace('<geometry><cylinder radius="0.065" length="0.2"/></geometry>',
                        f'<geometry><cylinder radius="0.065" length="0.2"/></geometry>{texture}', 1)
    assert bad in urdf and texture in urdf
    (tmp_path / "lbr2.urdf").write_text(urdf)
    shutil.copy(source / "lbr2.yaml", tmp_path / "lbr2.yaml")
    robot = dynamics.ElasticRobot.from_file(tmp_path / "lbr2.yaml")
    path = write_motion_page(tmp_path / "broken.html", robot, report)
    notes = embedded_data(path.read_text())["notes"]
    assert any("package://no_such_package/link1.obj" in n and "link1" in n for n in notes), notes
    assert any("meshes/missing.gltf" in n for n in notes), notes
    assert any("textures/missing.png" in n for n in notes), notes
    assert [r.getMessage() for r in caplog.records if r.name == "planner.motion_page"] == \
        [f"motion page: {n}" for n in notes]
    objects = [c["path"] for c in meshcat_commands(path.read_text()) if c["type"] == "set_object"]
    assert sum("/drake/visualizer/lbr2/" in p for p in objects) == 9  # the 9 cylinders


def _missing_buffer(gltf: Path) -> str:
    buffer = json.loads(gltf.read_text())["buffers"][0]["uri"]
    (gltf.parent / buffer).unlink()
    return f"names '{buffer}', which is not found; that visual is not drawn"


def _unreadable(gltf: Path) -> str:
    gltf.write_text("not a glTF")
    return "is not a readable glTF file (JSON with buffers and images); that visual is not drawn"


@pytest.mark.parametrize("damage", [_missing_buffer, _unreadable], ids=["missing buffer", "unreadable"])
def test_a_gltf_whose_buffer_is_missing_is_skipped_with_a_note(tmp_path, damage):
    """Drake parses a glTF whose .bin is missing and Meshcat then draws nothing for it (only a
    log line): such a visual is left out and the page names the missing file (an unreadable
    glTF likewise, saying so); the other meshes of the robot are still drawn."""
    name = next(m for m in MESH_ROBOTS if m in models.names())
    source = Path(models.path(name)).parent
    shutil.copytree(source, tmp_path / name)
    gltf = sorted((tmp_path / name / "meshes").glob("*.gltf"))[0]
    why = damage(gltf)
    robot = dynamics.ElasticRobot.from_file(tmp_path / name / f"{name}.yaml")
    n = robot.num_joints
    report = planner.check_limits(robot, planner.filtered_step([0.0] * n, [0.5] * n, order=
                                  max(16, robot.required_order + 1), duration=0.5), refine=False)
    text = write_motion_page(tmp_path / "page.html", robot, report).read_text()
    skipped = [n for n in embedded_data(text)["notes"] if n not in report.notes]
    assert skipped and all(n.endswith(f"mesh 'meshes/{gltf.name}' {why}") for n in skipped), skipped
    assert len(skipped) == Path(robot.description).read_text().count(f"meshes/{gltf.name}")
    intact = write_motion_page(tmp_path / "intact.html", models.load(name), report).read_text()

    def drawn(page):
        return [c["path"] for c in meshcat_commands(page) if c["type"] == "set_object"
                and "/drake/visualizer/" in c["path"] and "gltf" in json.dumps(c["object"])]
    assert len(drawn(text)) == len(drawn(intact)) - len(skipped)


SECRET = bytes(range(256)) * 3  # a local file no page may carry


def _triangle_gltf(path: Path, buffer_uri: str, image_uri: str | None = None) -> None:
    """A glTF of one triangle whose buffer (and image) are the files these URIs name."""
    document = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
                "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
                "buffers": [{"uri": buffer_uri, "byteLength": 36}],
                "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}],
                "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                               "min": [0, 0, 0], "max": [0.1, 0.1, 0]}]}
    if image_uri is not None:
        document["images"] = [{"uri": image_uri}]
    path.write_text(json.dumps(document))


def _outside_buffer(model: Path, secret: Path) -> tuple[str, str]:
    _triangle_gltf(model / "meshes" / "tri.gltf", str(secret))
    return "meshes/tri.gltf", f"names '{secret}', which is outside the model's folders (not read);"


def _escaping_image(model: Path, secret: Path) -> tuple[str, str]:
    _triangle_gltf(model / "meshes" / "tri.gltf", "tri.bin", "../../secret.bin")
    return "meshes/tri.gltf", "names '../../secret.bin', which is outside the model's folders (not read);"


def _outside_material(model: Path, secret: Path) -> tuple[str, str]:
    (model / "meshes" / "tri.obj").write_text("mtllib ../../secret.bin\nv 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\n")
    return "meshes/tri.obj", "names '../../secret.bin', which is outside the model's folders (not read);"


def _outside_mesh(model: Path, secret: Path) -> tuple[str, str]:
    outside = secret.with_name("outside.obj")
    outside.write_bytes(b"v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\n# " + SECRET.hex().encode() + b"\n")
    return str(outside), f"is outside the model's folders ({model}): not read,"


def _linked_mesh(model: Path, secret: Path) -> tuple[str, str]:
    outside = secret.with_name("outside.gltf")
    _triangle_gltf(outside, "model/meshes/tri.bin")
    (model / "meshes" / "link.gltf").symlink_to(outside)
    return "meshes/link.gltf", f"is outside the model's folders ({model}): not read,"


@pytest.mark.parametrize("damage", [_outside_buffer, _escaping_image, _outside_material, _outside_mesh,
                                    _linked_mesh])
def test_files_outside_the_models_folders_never_enter_the_page(report, tmp_path, damage):
    """A glTF buffer or image, an OBJ's material library or the mesh itself outside the model's
    folder tree (an absolute path, ../.., a symbolic link) was inlined into the page (base64):
    such a visual is left out with a note and no byte of the file is in the page; the same
    mesh with its files inside is drawn."""
    secret = tmp_path / "secret.bin"
    secret.write_bytes(SECRET)
    model = tmp_path / "model"
    shutil.copytree(Path(models.path(ROBOT)).parent, model)
    (model / "meshes").mkdir()
    (model / "meshes" / "tri.bin").write_bytes(struct.pack("<9f", 0, 0, 0, 0.1, 0, 0, 0, 0.1, 0))
    mesh, why = damage(model, secret)
    urdf = model / "lbr2.urdf"
    visual = f'<visual><geometry><mesh filename="{mesh}"/></geometry></visual>'
    urdf.write_text(urdf.read_text().replace('<link name="link1">', f'<link name="link1">{visual}', 1))
    text = write_motion_page(tmp_path / "page.html", dynamics.ElasticRobot.from_file(model / "lbr2.yaml"),
                             report).read_text()
    notes = [n for n in embedded_data(text)["notes"] if n not in report.notes]
    assert notes == [f"link 'link1': mesh '{mesh}' {why} that visual is not drawn"], notes
    for start in range(3):
        assert base64.b64encode(SECRET[start:start + 96]).decode() not in text
    assert SECRET.hex()[:64] not in text
    _triangle_gltf(model / "meshes" / "tri.gltf", "tri.bin")  # inside: drawn
    urdf.write_text(urdf.read_text().replace(f'filename="{mesh}"', 'filename="meshes/tri.gltf"'))
    text = write_motion_page(tmp_path / "inside.html", dynamics.ElasticRobot.from_file(model / "lbr2.yaml"),
                             report).read_text()
    assert [n for n in embedded_data(text)["notes"] if n not in report.notes] == []
    assert base64.b64encode((model / "meshes" / "tri.bin").read_bytes()).decode() in text


MESH_ROBOTS = ("iiwa14", "panda", "ur3e")  # glTF meshes


def mesh_robot(name: str):
    if name not in models.names():
        pytest.skip(f"models/{name} has no drivetrain YAML in this checkout (not bundled yet)")
    return models.load(name)


@pytest.mark.parametrize("name", MESH_ROBOTS)
def test_meshes_of_real_models_are_inlined(name, tmp_path):
    robot = mesh_robot(name)
    n = robot.num_joints
    report = planner.check_limits(robot, planner.filtered_step([0.0] * n, [0.5] * n, order=
                                  max(16, robot.required_order + 1), duration=0.5), refine=False)
    text = write_motion_page(tmp_path / f"{name}.html", robot, report).read_text()
    assert embedded_data(text)["notes"] == report.notes  # every mesh was found
    meshes = [c for c in meshcat_commands(text) if c["type"] == "set_object"
              and "/drake/visualizer/" in c["path"] and "gltf" in json.dumps(c["object"])]
    assert len(meshes) >= n  # at least one glTF mesh per moving link
    referenced = set(re.findall(r"cas-v1/[0-9a-f]{64}", json.dumps([m["object"] for m in meshes])))
    assert referenced and all(f'casAssets["{uri}"]' in text for uri in referenced)  # all inline
    if name == next(m for m in MESH_ROBOTS if m in models.names()) and browser.executable():
        with browser.Page((tmp_path / f"{name}.html").as_uri()) as view:
            view.wait_for(f"window.motionPage && motionPage.loaded() && motionPage.meshCount() >= {n}")
            assert view.errors == []
            assert all(u.startswith(("data:", "blob:", "file:")) for u in view.requests)


def test_the_file_appears_only_when_complete(robot, report, tmp_path, monkeypatch):
    path = tmp_path / "motion.html"
    path.write_text("old")

    def interrupted(*_):
        raise OSError("interrupted")

    monkeypatch.setattr(outputs.os, "replace", interrupted)  # the written file is not renamed
    with pytest.raises(OSError, match="interrupted"):
        write_motion_page(path, robot, report)
    assert path.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["motion.html"]


def test_the_scene_dies_on_the_writing_thread(robot, report, tmp_path):
    """pydrake ties a Diagram and its builder in a reference cycle, so the page's Meshcat dies in
    a garbage collection, and Drake's Meshcat aborts the process when destroyed on another thread
    than its own (a collection started on a kernel's helper thread did, in CI): after the page is
    written, no Drake diagram is left for a later collection (on whatever thread) to destroy."""
    import gc

    from pydrake.systems.framework import Diagram, DiagramBuilder

    enabled = gc.isenabled()
    gc.collect()
    gc.disable()  # nothing collected by chance: only what write_motion_page collects itself
    try:
        write_motion_page(tmp_path / "motion.html", robot, report)
        gc.set_debug(gc.DEBUG_SAVEALL)
        gc.collect()
        left = [type(o).__name__ for o in gc.garbage if isinstance(o, (Diagram, DiagramBuilder))]
    finally:
        gc.set_debug(0)
        gc.garbage.clear()
        if enabled:
            gc.enable()
    assert not left, left


def test_bad_input(robot, report, tmp_path):
    with pytest.raises(planner.InputError, match=r"\.html"):
        write_motion_page(tmp_path / "motion.png", robot, report)
    with pytest.raises(planner.InputError, match="frame_rate"):
        write_motion_page(tmp_path / "motion.html", robot, report, frame_rate=0)
    other = models.load("planar2")
    with pytest.raises(planner.InputError, match="not of this robot"):
        write_motion_page(tmp_path / "motion.html", other, report)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        write_motion_page(tmp_path / "no" / "motion.html", robot, report)
    assert not list(tmp_path.iterdir())



def test_a_second_motion_with_the_planned_one_ghosted(robot, report, step, text, tmp_path):
    """motion= plays another motion (the step 0.2 s late, as a simulated arm might lag) and
    ghost= the planned one beside it, a second copy of the robot ("ghost::lbr2", drawn
    translucent by the page): the recorded poses are the forward kinematics of each, only the
    arm is tinted; in the browser the ghost's meshes are see-through, the arm's are not."""
    late = step.derivatives(np.clip(report.t - 0.2, 0.0, None), 0)[:, 0]
    path = tmp_path / "ghost.html"
    write_motion_page(path, robot, report, frame_rate=FPS, motion=(report.t, late), ghost=(report.t, report.q))
    page = path.read_text(encoding="utf-8")
    data = embedded_data(page)
    assert data["ghost"] == "/drake/visualizer/ghost" and embedded_data(text)["ghost"] is None
    assert data["links"] == embedded_data(text)["links"]  # the arm's links only
    animation = next(c for c in meshcat_commands(page) if c["type"] == "set_animation")
    tracks = {(a["path"], t["name"]): t for a in animation["animations"] for t in a["clip"]["tracks"]}
    frames = frame_times(report.t[-1], FPS)
    plant = robot.plant
    context = plant.CreateDefaultContext()
    for k in (0, 12, 25, len(frames) - 1):
        for prefix, q in (("lbr2", late), ("ghost/lbr2", report.q)):
            x = np.zeros(plant.num_positions())
            x[robot.position_index] = [np.interp(frames[k], report.t, q[:, j]) for j in range(7)]
            plant.SetPositions(context, x)
            expected = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("link7")).translation()
            recorded = tracks[(f"/drake/visualizer/{prefix}/link7", ".position")]["keys"][k]["value"]
            np.testing.assert_allclose(recorded, expected, atol=1e-12)
    with pytest.raises(planner.InputError, match="ghost must be finite"):
        write_motion_page(tmp_path / "bad.html", robot, report, ghost=(report.t, report.q[:, :3]))
    if browser.executable() is None:
        return
    with browser.Page(path.as_uri()) as view:
        view.wait_for("window.motionPage && motionPage.loaded() && motionPage.meshCount() >= 18")
        opacity = ("(p => { const o = []; viewer.scene_tree.find(p).object.traverse(m => { if (m.isMesh)"
                   " o.push(m.material.transparent ? m.material.opacity : 1); }); return o; })")
        view.wait_for(f"{opacity}(['drake', 'visualizer', 'ghost']).every(x => x < 0.5)")
        assert view.evaluate(f"{opacity}(['drake', 'visualizer', 'lbr2'])") == [1] * 9
        assert view.errors == []

# ---------------------------------------------------------------------------------------
# in the browser

NO_BROWSER = ("Debian's chromium is not installed and could not be installed here "
              "(`make browser` runs apt-get install chromium)")


@pytest.fixture(scope="module")
def view(page):
    if browser.executable() is None:
        pytest.skip(NO_BROWSER)
    with browser.Page(page.as_uri(), width=1200, height=800) as opened:
        opened.wait_for("window.motionPage && motionPage.loaded() && motionPage.meshCount() >= 9")
        yield opened


NEXT_FRAME = "new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => r(%s))))"


def test_page_loads_without_errors_or_requests(view, page):
    assert view.errors == []
    assert all(u.startswith(("data:", "blob:")) or u == page.as_uri() for u in view.requests), \
        [u[:80] for u in view.requests if not u.startswith(("data:", "blob:"))]
    assert view.evaluate("document.querySelectorAll('#motion-panel polyline').length") == 7 * 5
    assert view.evaluate("viewer.animator.actions.length") == 9  # base, link1..7, flange


def test_the_cursor_follows_playback_and_plots_seek(view, report):
    end = float(report.t[-1])
    # playing (slowed down 20 times, so that a loaded machine whose page stalls for many
    # seconds does not see it end): the cursor stands where the animation time is
    view.evaluate("viewer.animator.mixer.timeScale = 0.05, viewer.animator.reset(), viewer.animator.play()")
    first = view.evaluate(NEXT_FRAME % "[motionPage.time(), motionPage.cursorX()]")
    view.wait_for(f"motionPage.time() > {first[0]} + 0.05")
    later = view.evaluate(NEXT_FRAME % "[motionPage.time(), motionPage.cursorX(), viewer.animator.playing]")
    view.evaluate("viewer.animator.pause(), viewer.animator.mixer.timeScale = 1")
    assert later[0] > first[0] and later[1] > first[1] and later[2]
    assert later[0] < end
    for time, x in (first, later[:2]):
        expected = view.evaluate(f"motionPage.xOf({time})")
        assert abs(x - expected) < 1.0  # within a frame or two of playback
    # paused, a click into a plot seeks the animation there, and the robot moves
    target = 0.5
    box = view.evaluate("(() => { const r = document.querySelector('#motion-panel svg').getBoundingClientRect();"
                        " return [r.left, r.top, r.width, r.height]; })()")
    x = box[0] + view.evaluate(f"motionPage.xOf({target})") / 400 * box[2]
    for kind in ("mousePressed", "mouseReleased"):
        view.call("Input.dispatchMouseEvent", type=kind, x=x, y=box[1] + box[3] / 2,
                  button="left", clickCount=1)
    time, cursor = view.evaluate(NEXT_FRAME % "[motionPage.time(), motionPage.cursorX()]")
    assert time == pytest.approx(target, abs=end / 360)  # a pixel of the plot
    assert cursor == pytest.approx(view.evaluate(f"motionPage.xOf({time})"), abs=0.01)
    actions = view.evaluate("viewer.animator.actions.map(a => a.time)")
    assert actions == pytest.approx([time] * len(actions), abs=1e-9)
    view.evaluate("motionPage.seek(0.5)")
    shown = view.evaluate(NEXT_FRAME % "(() => { const p = new MeshCat.THREE.Vector3();"
                          " viewer.scene_tree.find(['drake','visualizer','lbr2','link7']).object"
                          ".getWorldPosition(p); return [p.x, p.y, p.z]; })()")
    plant = models.load(ROBOT).plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, frame_positions(report, [0.5])[0])
    p = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("link7")).translation()
    assert shown == pytest.approx([p[0], p[2], -p[1]], abs=1e-6)  # three.js is y up
    assert view.errors == []


def test_screenshot_shows_the_robot_and_the_plots(view, tmp_path, text):
    """The 3D view shows the robot in its tint colors (links by their joint's peak
    utilization), the panel its plots; the PNG is decoded by matplotlib."""
    from matplotlib.colors import rgb_to_hsv
    from matplotlib.image import imread

    view.evaluate("motionPage.seek(1.0), document.getElementById('motion-colors').value = 'peak',"
                  " document.getElementById('motion-colors').dispatchEvent(new Event('change'))")
    view.evaluate(NEXT_FRAME % "0")
    image = imread(view.screenshot(tmp_path / "motion_page.png"))[:, :, :3]
    assert image.shape[:2] == (800, 1200)
    canvas, panel = image[:, 450:], image[:, :430]
    background = np.array(motion_page.BACKGROUND)
    differs = np.abs(canvas - background).max(axis=2) > 0.1
    assert differs.mean() > 0.01, "the 3D view is blank"
    hsv = rgb_to_hsv(np.clip(canvas, 0, 1))
    colored = hsv[..., 1] > 0.35
    data = embedded_data(text)
    for joint in range(7):  # each link's tint (hue) is there, at the peak mode's ratio
        ratio = max(s["peak_percent"] / q["allowed_percent"] for q in data["quantities"]
                    for s in q["series"] if s["index"] == joint)
        hue = (1 - min(ratio, 1)) / 3
        near = colored & (np.abs(hsv[..., 0] - hue) < 0.035)
        assert near.sum() > 20, f"no pixel of link {joint + 1}'s color (hue {360 * hue:.0f})"
    for color in ("#1f77b4", "#ff7f0e", "#2ca02c"):  # the first joints' curves in the plots
        rgb = np.array([int(color[k:k + 2], 16) / 255 for k in (1, 3, 5)])
        assert (np.abs(panel - rgb).max(axis=2) < 0.12).sum() > 50, color
    # "model colors" gives every tinted mesh its own color back
    view.evaluate("(s => (s.value = 'own', s.dispatchEvent(new Event('change'))))"
                  "(document.getElementById('motion-colors'))")
    same, other = view.evaluate(NEXT_FRAME % """(() => { let same = 0, other = 0;
        viewer.scene.traverse(o => { const state = o.userData.motionPage; if (!state) return;
          (Array.isArray(o.material) ? o.material : [o.material]).forEach((m, k) => {
            if (m.color.equals(state.own[k])) same++; else other++; }); });
        return [same, other]; })()""")
    assert same == 8 and other == 0  # link1..7 and the flange
    assert view.errors == []


# ---------------------------------------------------------------------------------------
# Meshcat's recorded commands: msgpack in data: URLs


def meshcat_commands(text: str) -> list[dict]:
    return [_unpack(memoryview(base64.b64decode(m)), 0)[0] for m in re.findall(
        r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]*)"\)', text)]


_FIXED = {0xca: ">f", 0xcb: ">d", 0xcc: ">B", 0xcd: ">H", 0xce: ">I", 0xcf: ">Q",
          0xd0: ">b", 0xd1: ">h", 0xd2: ">i", 0xd3: ">q"}
_SIZED = {0xc4: (">B", "bin"), 0xc5: (">H", "bin"), 0xc6: (">I", "bin"), 0xd9: (">B", "str"),
          0xda: (">H", "str"), 0xdb: (">I", "str"), 0xdc: (">H", "array"), 0xdd: (">I", "array"),
          0xde: (">H", "map"), 0xdf: (">I", "map"), 0xc7: (">B", "ext"), 0xc8: (">H", "ext"),
          0xc9: (">I", "ext")}


def _unpack(b: memoryview, i: int):
    """One msgpack value at b[i:] and the index after it (the subset Meshcat writes)."""
    c = b[i]
    i += 1
    if c <= 0x7f or c >= 0xe0:
        return (c if c <= 0x7f else c - 0x100), i
    if c in (0xc0, 0xc2, 0xc3):
        return {0xc0: None, 0xc2: False, 0xc3: True}[c], i
    if c in _FIXED:
        return struct.unpack_from(_FIXED[c], b, i)[0], i + struct.calcsize(_FIXED[c])
    if 0x80 <= c <= 0x9f:
        kind, n = ("map" if c < 0x90 else "array"), c & 0x0f
    elif 0xa0 <= c <= 0xbf:
        kind, n = "str", c & 0x1f
    elif c in _SIZED:
        size, kind = _SIZED[c]
        n = struct.unpack_from(size, b, i)[0]
        i += struct.calcsize(size)
    elif 0xd4 <= c <= 0xd8:
        kind, n = "ext", 1 << (c - 0xd4)
    else:
        raise ValueError(f"msgpack type 0x{c:02x}")
    if kind in ("bin", "str"):
        raw = bytes(b[i:i + n])
        return (raw.decode() if kind == "str" else raw), i + n
    if kind == "ext":
        return ("ext", b[i], bytes(b[i + 1:i + 1 + n])), i + 1 + n
    out: list | dict = [] if kind == "array" else {}
    for _ in range(n):
        if kind == "array":
            value, i = _unpack(b, i)
            out.append(value)
        else:
            key, i = _unpack(b, i)
            out[key], i = _unpack(b, i)
    return out, i
