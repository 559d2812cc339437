"""Human meshes for a robot description's links (``hopleg view --config ROBOT.toml``).

A mapping from link names to human parts replaces the links' URDF visuals by the meshes of
example-robot-data's ``human_description`` (the ones the leg's viewer draws), scaled to the
robot's segments:

    thigh_l = "thigh"                          # hip on the link's joint, knee on its child joint
    foot_l = { part = "foot", to = "toe_l" }   # ankle on the joint, the toe tip on frame toe_l
    torso = { part = "upper_body", rgba = [0.87, 0.70, 0.55, 1.0] }

Each part has two anchor points in its meshes' own model (``human.urdf``): a proximal one,
which lands on the link's origin (or on frame ``from``), and a distal one, which lands on
frame ``to`` (default: the link's only child joint, else its farthest frame). The part is
turned about the link's y axis (the plane of motion is x-z) so that the anchors line up,
and scaled by the ratio of their distances: a limb along its length as the leg's viewer
does (``model.MESH_POINTS``). ``upper_body`` (pelvis, abdomen, thorax, neck and head) has
no second point on a torso link that carries two legs; without ``to`` it takes the
subject's scale, the mean of the thigh's and shank's factors, upright in the link's frame.
Colours: ``rgba``, else the link's own URDF material, else the viewer's palette.

The mapping is the description's ``model.meshes`` (the running biped's TOMLs carry one);
a description without it is drawn from its URDF's own visuals.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from ..errors import InputError

__all__ = ["PARTS", "MeshSpec", "mesh_map", "human_urdf"]

# human.urdf's frames: x forward, y up (along a limb, toward its proximal joint), z lateral
_HIP = np.array([0.023, -0.1, 0.0])       # mid hip joint centre in middle_pelvis
_NECK = np.array([0.0, 0.473, 0.0])        # cervical joint: lumbar 0, thoracic 0.223, +0.25


@dataclass(frozen=True)
class Piece:
    file: str
    origin: tuple            # m, in the part's frame (proximal anchor at 0)
    scale: tuple             # human.urdf's mesh scale


@dataclass(frozen=True)
class Part:
    pieces: tuple
    distal: tuple            # m: the distal anchor in the part's frame
    sets_scale: bool = False  # its factor enters the subject's scale


def _up(p) -> tuple:
    return tuple(float(x) for x in np.asarray(p, dtype=float) - _HIP)


#: the parts, measured from human.urdf (example-robot-data 6.0.0): its joint offsets and
#: visual origins; the foot's toe tip is the front of its sole in the STL (as MESH_POINTS)
PARTS = {
    "thigh": Part((Piece("upperleg_mesh.STL", (0.0, -0.05, 0.0), (0.0062, 0.0064, 0.0069)),),
                  (0.0, -0.439, 0.0), sets_scale=True),
    "shank": Part((Piece("lowerleg_mesh.STL", (0.0, 0.0, 0.0), (0.0063, 0.0066, 0.007)),
                   Piece("knee_mesh.STL", (0.0, 0.0, 0.0), (0.0056,) * 3)),
                  (0.0, -0.44, 0.0), sets_scale=True),
    "foot": Part((Piece("foot_mesh.STL", (0.0, 0.0, 0.0), (0.0067,) * 3),),
                 (30.960392 * 0.0067, -11.42066 * 0.0067, 0.0)),
    "upper_body": Part((
        Piece("pelvis_mesh.STL", _up((0.0, -0.05, 0.0)), (0.00643, 0.005897, 0.005897)),
        Piece("abdomen_mesh.STL", _up((0.0, 0.0, 0.0)), (0.0074,) * 3),
        Piece("torso_mesh.STL", _up((0.0, 0.223 - 0.3596, 0.0)), (0.005783, 0.009093, 0.005783)),
        Piece("neck_mesh.STL", _up(_NECK), (0.005,) * 3),
        Piece("head_mesh.STL", _up(_NECK), (0.0056,) * 3)), _up(_NECK)),
}

# human axes -> a planar robot's link axes: x forward stays, up (y) -> z, lateral z -> -y
_R0 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


@dataclass(frozen=True)
class MeshSpec:
    part: str
    to: str = ""
    from_: str = ""
    rgba: tuple | None = None


def _spec(link: str, v, src: str) -> MeshSpec:
    where = f"{src}: model.meshes.{link}"
    allowed = (f"allowed: a part ({', '.join(PARTS)}) or {{ part = ..., to = frame, "
               f"from = frame, rgba = [r, g, b, a] }}")
    if isinstance(v, str):
        v = {"part": v}
    if not isinstance(v, Mapping) or set(v) - {"part", "to", "from", "rgba"} or \
            v.get("part") not in PARTS:
        raise InputError(f"{where}: got {v!r}; {allowed}")
    for key in ("to", "from"):
        if not isinstance(v.get(key, ""), str):
            raise InputError(f"{where}.{key}: got {v[key]!r}; allowed: a frame name")
    rgba = v.get("rgba")
    if rgba is not None:
        ok = isinstance(rgba, (list, tuple)) and len(rgba) == 4 and all(
            isinstance(c, (int, float)) and not isinstance(c, bool) and 0 <= c <= 1
            for c in rgba)
        if not ok:
            raise InputError(f"{where}.rgba: got {rgba!r}; allowed: four numbers in [0, 1]")
        rgba = tuple(float(c) for c in rgba)
    return MeshSpec(v["part"], v.get("to", ""), v.get("from", ""), rgba)


def mesh_map(params) -> dict[str, MeshSpec]:
    """The links to draw with human meshes: the description's ``model.meshes`` (none
    without it)."""
    raw = params.model.meshes
    if not raw:
        return {}
    return {link: _spec(link, v, params.source) for link, v in raw.items()}


# ---------------------------------------------------------------------- placement
def _neutral_frames(model):
    import pinocchio as pin

    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    return data


def _anchor_points(model, data, link: str, spec: MeshSpec, where: str):
    """(a, b): the proximal and distal anchors in the link's frame at the neutral
    configuration; b is None when the part has no distal frame to land on."""
    import pinocchio as pin

    if not model.existFrame(link):
        raise InputError(f"{where}: no link {link!r} in the URDF; allowed: one of its links")
    fid = model.getFrameId(link)
    oMl = data.oMf[fid]

    def at(name: str) -> np.ndarray:
        if not model.existFrame(name):
            raise InputError(f"{where}: no frame {name!r} in the URDF; allowed: a frame "
                             f"(link) of it")
        return np.array(oMl.actInv(data.oMf[model.getFrameId(name)].translation))

    a = at(spec.from_) if spec.from_ else np.zeros(3)
    if spec.to:
        return a, at(spec.to)
    if spec.part == "upper_body":
        return a, None
    j = model.frames[fid].parentJoint
    children = [c for c in range(1, model.njoints) if model.parents[c] == j]
    if len(children) == 1:
        return a, np.array(oMl.actInv(data.oMi[children[0]].translation))
    if children:
        raise InputError(f"{where}: the link has {len(children)} child joints; allowed: "
                         f"name the distal frame with to = \"...\"")
    pts = [np.array(oMl.actInv(data.oMf[i].translation)) for i, f in enumerate(model.frames)
           if f.parentJoint == j and f.type == pin.FrameType.BODY and i != fid]
    if not pts:
        raise InputError(f"{where}: the link has no frame beyond its joint; allowed: name "
                         f"the distal frame with to = \"...\"")
    return a, max(pts, key=lambda p: float(np.linalg.norm(p - a)))


def _about_y(u: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The rotation about y taking direction u onto w (both projected on the x-z plane)."""
    phi = math.atan2(u[2] * w[0] - u[0] * w[2], u[0] * w[0] + u[2] * w[2])
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _link_rgba(root: ET.Element, link: ET.Element) -> tuple | None:
    """The colour of the link's first visual's material (inline or named at the top)."""
    for v in link.findall("visual"):
        m = v.find("material")
        if m is None:
            continue
        c = m.find("color")
        if c is None and m.get("name"):
            top = next((e for e in root.findall("material") if e.get("name") == m.get("name")),
                       None)
            c = top.find("color") if top is not None else None
        if c is not None and c.get("rgba"):
            return tuple(float(x) for x in c.get("rgba").split())
    return None


def _fmt(v) -> str:
    return " ".join(f"{float(x):.12g}" for x in v)


def human_urdf(urdf_text: str, model, mapping: Mapping[str, MeshSpec], mesh_dir: Path,
               source: str = "") -> str:
    """``urdf_text`` with the visuals of the mapped links replaced by their parts' meshes
    (files in ``mesh_dir``), placed and scaled on ``model`` (the Pinocchio model of the
    same URDF) as the module doc says."""
    import pinocchio as pin

    data = _neutral_frames(model)
    root = ET.fromstring(urdf_text)
    links = {e.get("name"): e for e in root.findall("link")}
    placed = {}
    for link, spec in mapping.items():
        where = f"{source}: model.meshes.{link}"
        a, b = _anchor_points(model, data, link, spec, where)
        d = np.array(PARTS[spec.part].distal)
        if b is None:
            placed[link] = (a, _R0, None)
            continue
        if np.linalg.norm((b - a)[[0, 2]]) < 1e-9:
            raise InputError(f"{where}: its anchors coincide; allowed: a frame away from "
                             f"the link's joint (to = \"...\")")
        u = _R0 @ d
        R = _about_y(u, b - a) @ _R0
        placed[link] = (a, R, float(np.linalg.norm((b - a)[[0, 2]]) / np.linalg.norm(u[[0, 2]])))
    factors = [f for link, (_, _, f) in placed.items()
               if f is not None and PARTS[mapping[link].part].sets_scale]
    subject = float(np.mean(factors)) if factors else 1.0
    for link, (a, R, f) in placed.items():
        spec = mapping[link]
        f = subject if f is None else f
        el = links[link]
        rgba = spec.rgba or _link_rgba(root, el)
        for e in el.findall("visual"):
            el.remove(e)
        rpy = pin.rpy.matrixToRpy(R)
        for piece in PARTS[spec.part].pieces:
            v = ET.SubElement(el, "visual")
            ET.SubElement(v, "origin", xyz=_fmt(a + f * (R @ np.array(piece.origin))),
                          rpy=_fmt(rpy))
            g = ET.SubElement(v, "geometry")
            ET.SubElement(g, "mesh", filename=str(Path(mesh_dir) / piece.file),
                          scale=_fmt(f * np.array(piece.scale)))
            if rgba is not None:
                m = ET.SubElement(v, "material", name=f"human_{link}")
                ET.SubElement(m, "color", rgba=_fmt(rgba))
    return ET.tostring(root, encoding="unicode")
