"""A robot description's files as Drake's parser is given them: the one place their XML is rewritten.

- :func:`zero_friction`: every ``<dynamics>`` Coulomb friction set to 0 (Drake's strict parser
  refuses it; the toolkit models it itself, ``drives.py``), line for line, so that Drake's
  messages point at the file's lines.
- :func:`without_transmissions`: the ``<transmission>`` blocks removed (a robot with drives of
  its own, ``verification.soft_drives``).
- :func:`drawable_copy`: a copy of a URDF/SDF that Drake can parse with its geometry (the visual
  scene of ``description.VisualModel``): collision geometry dropped, every visual whose mesh,
  texture, glTF buffer or image, or OBJ material does not resolve inside the description's folder
  tree or the roots of the packages it names (:class:`ModelFiles`) left out with a note, every
  other file reference made absolute. Nothing outside those folders is read, so no unrelated
  local file is inlined into a page that draws the scene.
"""

from __future__ import annotations

import json
import os
import re
import urllib.parse
import xml.etree.ElementTree as ET
from pathlib import Path

from pydrake.multibody.parsing import PackageMap

from .errors import InputError

__all__ = ["ModelFiles", "REMOTE_PACKAGE", "drawable_copy", "without_transmissions", "zero_friction"]

#: the package Drake fetches from the network on demand: never used (nothing is fetched)
REMOTE_PACKAGE = "drake_models"


def zero_friction(text: str) -> str:
    """The description with every <dynamics> Coulomb friction set to 0 (URDF attribute, SDF
    element; the same lines, so Drake's messages point at the file's)."""
    text = re.sub(r"(<dynamics\b[^>]*?\bfriction\s*=\s*[\"'])[^\"']*", r"\g<1>0", text)
    return re.sub(r"<dynamics>.*?</dynamics>", lambda m: re.sub(r"<friction>[^<]*</friction>", "<friction>0</friction>",
                                                            m.group(0)), text, flags=re.S)


def without_transmissions(text: str) -> str:
    """The description without its ``<transmission>`` blocks (whose gear ratio and rotor inertia a
    drive of its own replaces: ``verification.soft_drives``)."""
    return re.sub(r"<transmission\b.*?</transmission>", "", text, flags=re.S)


class ModelFiles:
    """Where the files of a description may come from: its own folder tree and the roots of
    the packages its ``package://`` URIs name (resolved symbolic links and ``..`` included).
    Nothing outside them is read: every file a visual names, and every file a mesh names in
    turn (a glTF's buffers and images, an OBJ's material libraries and their textures), would
    be inlined into the page."""

    def __init__(self, description: Path, text: str, roots: tuple[Path, ...] = ()):
        self.packages = PackageMap()  # what the parser knows: package://drake/...
        self.packages.Remove(REMOTE_PACKAGE)
        self.roots = list(roots) or [Path(os.path.realpath(description.parent))]
        for name in sorted(set(re.findall(r"package://([^/\s\"'<>]+)/", text))):
            if self.packages.Contains(name):
                self.roots.append(Path(os.path.realpath(self.packages.GetPath(name))))
        self.base = description.parent

    def inside(self, path: Path) -> bool:
        real = Path(os.path.realpath(path))
        return any(real == root or root in real.parents for root in self.roots)

    def resolve(self, uri: str) -> tuple[Path | None, str]:
        """(the file, "") or (None, why not: the phrase of a note)."""
        uri = uri.strip()
        if "://" in uri:
            try:
                found = self.packages.ResolveUrl(uri)
            except RuntimeError:
                return None, "not found,"
            found = Path(found) if found else None
        else:
            found = self.base / uri
        if found is None or not found.is_file():
            return None, "not found,"
        if not self.inside(found):
            return None, f"is outside the model's folders ({', '.join(map(str, self.roots))}): not read,"
        return Path(os.path.realpath(found)), ""

    def mesh_problem(self, mesh: Path) -> str | None:
        """Why a mesh cannot be drawn (the phrase of a note): a file it names (relative to the
        mesh) is missing or outside the model's folders, or a glTF is not readable; None for a
        complete mesh."""
        try:
            parts = _mesh_parts(mesh)
        except (OSError, ValueError, AttributeError, TypeError, UnicodeDecodeError):
            return "is not a readable glTF file (JSON with buffers and images);"
        for uri, where, required in parts:
            if uri.startswith("data:"):
                continue
            found = where / urllib.parse.unquote(uri)
            if "://" in uri or (found.exists() and not self.inside(found)):
                return f"names '{uri[:200]}', which is outside the model's folders (not read);"
            if required and not found.is_file():
                return f"names '{uri[:200]}', which is not found;"
        return None


def _mesh_parts(mesh: Path) -> list[tuple[str, Path, bool]]:
    """The files a mesh names: (URI, the folder it is relative to, whether the mesh is not
    drawn without it). glTF (.gltf, .glb): its buffers and images; OBJ: its material libraries
    and the textures they name (Drake draws an OBJ without a missing library)."""
    suffix = mesh.suffix.lower()
    if suffix in (".gltf", ".glb"):
        if suffix == ".glb":  # binary glTF: a 12-byte header, then the JSON chunk
            with mesh.open("rb") as stream:
                head = stream.read(20)
                if len(head) < 20 or head[:4] != b"glTF":
                    raise ValueError("not a binary glTF")
                document = json.loads(stream.read(int.from_bytes(head[12:16], "little")))
        else:
            document = json.loads(mesh.read_text(encoding="utf-8"))
        return [(item["uri"], mesh.parent, True) for key in ("buffers", "images")
                for item in document.get(key, []) if isinstance(item.get("uri"), str)]
    if suffix != ".obj":
        return []
    parts = []
    for line in mesh.read_text(encoding="utf-8", errors="replace").splitlines():
        if line.startswith("mtllib"):
            for name in line.split()[1:]:
                parts.append((name, mesh.parent, False))
                library = mesh.parent / urllib.parse.unquote(name)
                if library.is_file() and library.stat().st_size < 16 * 1024**2:
                    parts += [(words[-1], library.parent, False)
                              for words in (t.split() for t in library.read_text(
                                  encoding="utf-8", errors="replace").splitlines())
                              if len(words) > 1 and (words[0].startswith("map_") or words[0] in _MAPS)]
    return parts


_MAPS = ("bump", "disp", "decal", "refl", "norm")  # an MTL file's texture statements (with map_*)


def drawable_copy(description: Path, scratch: Path, roots: tuple[Path, ...] = ()) -> tuple[Path, list[str]]:
    """A copy of the URDF/SDF in ``scratch`` that Drake can parse with geometry: collision
    geometry dropped (not drawn), Coulomb friction zeroed (:func:`zero_friction`; a model parsed
    from a string cannot name its meshes by path), visuals whose files do not resolve inside the model's folders
    (:class:`ModelFiles`; ``roots``: those of the model that includes this one) dropped (with a
    note), every other file reference made absolute, included models copied so too. Returns
    its path and the notes."""
    try:
        for prefix, namespace in (n for _, n in ET.iterparse(description, events=["start-ns"])):
            ET.register_namespace(prefix, namespace)
        tree = ET.parse(description)
    except ET.ParseError as err:
        raise InputError(f"{description}: not valid XML: {err}") from None
    files = ModelFiles(description, description.read_text(encoding="utf-8", errors="replace"), roots)
    parents = {child: parent for parent in tree.iter() for child in parent}
    notes = []
    for element in list(tree.iter()):
        if element.tag == "collision" and element in parents:
            parents[element].remove(element)
    for visual in [e for e in tree.iter() if e.tag == "visual"]:
        link = parents[visual].get("name", "?")
        for texture in [e for e in visual.iter() if e.tag == "texture" and "filename" in e.attrib]:
            found, why = files.resolve(texture.get("filename"))  # URDF: a missing texture is left out
            if found is None:
                notes.append(f"link '{link}': texture '{texture.get('filename')}' {why.rstrip(',')}; not drawn")
                material = parents[texture]
                material.remove(texture)
                if not len(material):  # a material without color or texture is refused
                    parents[material].remove(material)
            else:
                texture.set("filename", str(found))
        meshes = [(e, "filename") for e in visual.iter() if e.tag == "mesh" and "filename" in e.attrib]
        meshes += [(uri, None) for mesh in visual.iter("mesh") for uri in mesh.iter("uri")]  # SDF
        for element, attribute in meshes:
            uri = (element.get(attribute) if attribute else element.text or "").strip()
            found, why = files.resolve(uri)
            problem = why if found is None else files.mesh_problem(found)
            if problem:  # a missing mesh or part of one: the whole visual is left out
                notes.append(f"link '{link}': mesh '{uri}' {problem} that visual is not drawn")
                parents[visual].remove(visual)
                break
            if attribute:
                element.set(attribute, str(found))
            else:
                element.text = str(found)
    for k, include in enumerate(e for e in tree.iter() if e.tag == "include"):  # SDF: nested models
        for uri in include.iter("uri"):
            found, why = files.resolve(uri.text or "")
            if found is None:  # its links carry joints: the page cannot leave it out
                raise InputError(f"{description}: included model '{(uri.text or '').strip()}' {why.rstrip(',')}; "
                                 f"its visual geometry is drawn from the description's own folders only")
            (scratch / f"include_{k}").mkdir()
            copy, more = drawable_copy(found, scratch / f"include_{k}", tuple(files.roots))
            uri.text, notes = str(copy), notes + more
    copy = scratch / description.name
    tree.write(copy, encoding="utf-8", xml_declaration=True)
    copy.write_text(zero_friction(copy.read_text(encoding="utf-8")), encoding="utf-8")  # parsed from its file
    return copy, notes
