"""The leg's visual geometry: a viewer URDF built from the leg's own URDF.

The dynamics model (``Leg.model``) is kept as it is; only the ``<visual>`` elements of the
foot, shank, thigh and wheel links are replaced, and Pinocchio builds the visual
``GeometryModel`` from the result (``pin.buildGeomFromUrdfString``). So the geometry hangs
on the model's joints exactly as any URDF visual does, and Pinocchio's
``MeshcatVisualizer`` places it.

Segments are drawn with the human meshes of example-robot-data
(``human_description/meshes``: ``foot_mesh.STL``, ``lowerleg_mesh.STL``,
``upperleg_mesh.STL`` and ``knee_mesh.STL``), each scaled uniformly so that its own joint
points land on the model's points:

* foot: the mesh's ankle joint on B and the front of its sole (toe tip) on the tiptoe A;
* shank: the mesh's knee joint on C and its ankle joint (0.44 m below, as in the human
  URDF) on B, the shin facing forward;
* thigh: the mesh's hip joint on D and its knee joint (0.439 m below) on C.

Where the meshes are not installed (or ``meshes=False``), clean primitives are used: boxes
along the segments. The reaction wheel is a disc behind the leg (as seen from the default
camera on the -y side) with a red spoke from the centre to the rim, so its rotation shows.
Small dark spheres mark the points A, B, C, D on the camera side, joined by thin bars (the
paper's mechanical model) when ``skeleton=True``.

The foot is drawn twice (``foot_flight`` and ``foot_stance``, in two colours); the scene
shows one of them according to the phase.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["human_mesh_dir", "LegGeometry", "leg_geometry", "visual_urdf", "COLORS",
           "MESH_POINTS"]

#: RGBA colours of the drawing (also used by the scene and the HTML overlay)
COLORS = {
    "foot_flight": (0.12, 0.47, 0.71, 1.0),    # blue: flight
    "foot_stance": (0.84, 0.15, 0.16, 1.0),    # red: stance
    "shank": (0.93, 0.78, 0.64, 1.0),
    "thigh": (0.87, 0.70, 0.55, 1.0),
    "knee": (0.87, 0.70, 0.55, 1.0),
    "wheel": (0.55, 0.57, 0.62, 1.0),
    "wheel_mark": (0.85, 0.10, 0.10, 1.0),
    "wheel_hub": (0.25, 0.25, 0.28, 1.0),
    "joint": (0.15, 0.15, 0.17, 1.0),
}

#: Points of the human meshes in their own (unscaled, STL) coordinates: x forward, y up
#: (along the segment), z lateral. Measured from the STL files of example-robot-data 6.0.0
#: (foot: the sole is flat at y = -11.42, its front at x = 30.96) and the joint offsets of
#: ``human_description/robots/human.urdf`` (0.44 m / 0.0066, 0.439 m / 0.0064 and the thigh
#: visual origin -0.05 m / 0.0064).
MESH_POINTS = {
    "foot": {"file": "foot_mesh.STL", "ankle": (0.0, 0.0, 0.0), "toe": (30.960392, -11.42066, 0.0)},
    "lowerleg": {"file": "lowerleg_mesh.STL", "knee": (0.0, 0.0, 0.0),
                 "ankle": (0.0, -0.44 / 0.0066, 0.0), "scale": (0.0063, 0.0066, 0.007)},
    "upperleg": {"file": "upperleg_mesh.STL", "hip": (0.0, 0.05 / 0.0064, 0.0),
                 "knee": (0.0, (0.05 - 0.439) / 0.0064, 0.0), "scale": (0.0062, 0.0064, 0.0069)},
    "knee": {"file": "knee_mesh.STL", "scale": 0.0056},
}

# depth (y) of the drawing layers; the default camera looks from -y
_Y_MARKS = -0.085      # joint spheres and skeleton bars, in front of the meshes
_Y_WHEEL = 0.11        # wheel disc, behind the leg


def human_mesh_dir() -> Path | None:
    """``.../example-robot-data/robots/human_description/meshes`` or None if absent."""
    try:
        import importlib.metadata as md

        root = md.distribution("example-robot-data").locate_file(
            "cmeel.prefix/share/example-robot-data/robots")
    except Exception:  # package not installed
        return None
    d = Path(str(root)) / "human_description" / "meshes"
    files = [MESH_POINTS[k]["file"] for k in ("foot", "lowerleg", "upperleg", "knee")]
    return d if all((d / f).is_file() for f in files) else None


@dataclass
class LegGeometry:
    """The visual GeometryModel and what the scene needs to know about it."""

    visual_model: object                     # pinocchio.GeometryModel
    urdf: str                                # the viewer URDF it was built from
    lengths: tuple                           # (l1, l2, l3) measured on the model [m]
    wheel_radius: float
    uses_meshes: bool
    foot_flight: list = field(default_factory=list)   # geometry names drawn in flight
    foot_stance: list = field(default_factory=list)   # ... in stance


def _rot_to_rpy(R: np.ndarray) -> tuple:
    import pinocchio as pin

    return tuple(float(a) for a in pin.rpy.matrixToRpy(np.asarray(R, dtype=float)))


# mesh axes (x forward, y along the segment/up, z lateral) -> link axes
#   foot link (x from B toward A, z up for a flat foot): x_m -> x, y_m -> z, z_m -> -y
_R_FOOT_BASE = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
#   shank / thigh links (x along the segment toward the proximal joint, -z forward):
#   x_m -> -z, y_m -> x, z_m -> -y
_R_LIMB = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])


def _fmt(v) -> str:
    return " ".join(f"{float(x):.17g}" for x in v)


def _material(name: str) -> ET.Element:
    m = ET.Element("material", name=f"hopleg_{name}")
    ET.SubElement(m, "color", rgba=_fmt(COLORS[name]))
    return m


def _visual(name: str, xyz, rpy, geometry: ET.Element, color: str) -> ET.Element:
    v = ET.Element("visual", name=name)
    ET.SubElement(v, "origin", xyz=_fmt(xyz), rpy=_fmt(rpy))
    g = ET.SubElement(v, "geometry")
    g.append(geometry)
    v.append(_material(color))
    return v


def _box(size) -> ET.Element:
    return ET.Element("box", size=_fmt(size))


def _sphere(r: float) -> ET.Element:
    return ET.Element("sphere", radius=f"{r:.9g}")


def _cylinder(r: float, length: float) -> ET.Element:
    return ET.Element("cylinder", radius=f"{r:.9g}", length=f"{length:.9g}")


def _mesh(path: Path, scale) -> ET.Element:
    return ET.Element("mesh", filename=str(path), scale=_fmt(scale))


def _bar(name: str, x0: float, x1: float, width: float, y: float, color: str) -> ET.Element:
    return _visual(name, (0.5 * (x0 + x1), y, 0.0), (0, 0, 0),
                   _box((abs(x1 - x0), width, width)), color)


def _link_names(model) -> dict[str, str]:
    """URDF link carried by each of the joints foot, ankle, knee, hip (BODY frames)."""
    import pinocchio as pin

    out = {}
    for joint in ("foot", "ankle", "knee", "hip"):
        jid = model.getJointId(joint)
        for f in model.frames:
            if f.type == pin.FrameType.BODY and f.parentJoint == jid:
                out[joint] = f.name
                break
        else:  # pragma: no cover - Leg checks the structure
            raise ValueError(f"viz: no link on joint {joint!r}")
    return out


def _lengths(model) -> tuple[float, float, float]:
    """(l1, l2, l3) from the frame placements: l1 = |AB| (both on the foot link), l2 = |BC|
    (C on the shank, whose joint sits at B), l3 = |CD| (D on the thigh, joint at C)."""
    def t(name):
        return np.array(model.frames[model.getFrameId(name)].placement.translation)

    return (float(np.linalg.norm(t("B") - t("A"))), float(np.linalg.norm(t("C"))),
            float(np.linalg.norm(t("D"))))


def visual_urdf(leg, *, meshes: bool = True, skeleton: bool = True,
                mesh_dir: Path | None = None) -> tuple[str, bool]:
    """The viewer URDF for ``leg`` (text) and whether it uses the human meshes."""
    model = leg.model
    l1, l2, l3 = _lengths(model)
    r = float(getattr(leg.params.body.wheel, "radius", 0.2))
    links = _link_names(model)
    root = ET.fromstring(leg.urdf_text)
    by_name = {e.get("name"): e for e in root.findall("link")}
    for ln in links.values():
        for tag in ("visual", "collision"):
            for e in by_name[ln].findall(tag):
                by_name[ln].remove(e)
    mesh_dir = human_mesh_dir() if (meshes and mesh_dir is None) else mesh_dir
    use_meshes = bool(meshes and mesh_dir is not None)
    foot, shank, thigh, wheel = (by_name[links[j]] for j in ("foot", "ankle", "knee", "hip"))

    if use_meshes:
        mp = MESH_POINTS
        # foot: ankle on B = (-l1, 0, 0), toe tip on A = origin
        toe = np.array(mp["foot"]["toe"])
        beta = math.atan2(-toe[1], toe[0])       # tilt that brings the toe onto the x axis
        s1 = l1 / float(np.linalg.norm(toe))
        R1 = _R_FOOT_BASE @ _rz(beta)
        for phase in ("flight", "stance"):
            foot.append(_visual(f"foot_{phase}", (-l1, 0.0, 0.0), _rot_to_rpy(R1),
                                _mesh(mesh_dir / mp["foot"]["file"], (s1, s1, s1)),
                                f"foot_{phase}"))
        # shank: mesh knee on C = (l2, 0, 0) of the shank link, ankle on B (origin)
        m = mp["lowerleg"]
        f2 = l2 / abs(m["ankle"][1] * m["scale"][1])
        s2 = tuple(f2 * s for s in m["scale"])
        shank.append(_visual("shank", (l2, 0.0, 0.0), _rot_to_rpy(_R_LIMB),
                             _mesh(mesh_dir / m["file"], s2), "shank"))
        k = mp["knee"]["scale"] * f2
        shank.append(_visual("knee", (l2, 0.0, 0.0), _rot_to_rpy(_R_LIMB),
                             _mesh(mesh_dir / mp["knee"]["file"], (k, k, k)), "knee"))
        # thigh: mesh hip on D = (l3, 0, 0) of the thigh link, knee on C (origin)
        m = mp["upperleg"]
        f3 = l3 / abs((m["hip"][1] - m["knee"][1]) * m["scale"][1])
        s3 = tuple(f3 * s for s in m["scale"])
        origin = np.array([l3, 0.0, 0.0]) - _R_LIMB @ (np.array(m["hip"]) * np.array(s3))
        thigh.append(_visual("thigh", origin, _rot_to_rpy(_R_LIMB),
                             _mesh(mesh_dir / m["file"], s3), "thigh"))
    else:
        w = 0.06
        for phase in ("flight", "stance"):
            foot.append(_bar(f"foot_{phase}", 0.0, -l1, w, 0.0, f"foot_{phase}"))
        shank.append(_bar("shank", 0.0, l2, w, 0.0, "shank"))
        thigh.append(_bar("thigh", 0.0, l3, w, 0.0, "thigh"))
        shank.append(_visual("knee", (l2, 0.0, 0.0), (0, 0, 0), _sphere(0.045), "knee"))

    # joint markers and skeleton, in front of the segments
    rj = 0.016
    foot.append(_visual("point_A", (0.0, _Y_MARKS, 0.0), (0, 0, 0), _sphere(rj), "joint"))
    foot.append(_visual("point_B", (-l1, _Y_MARKS, 0.0), (0, 0, 0), _sphere(rj), "joint"))
    shank.append(_visual("point_C", (l2, _Y_MARKS, 0.0), (0, 0, 0), _sphere(rj), "joint"))
    thigh.append(_visual("point_D", (l3, _Y_MARKS, 0.0), (0, 0, 0), _sphere(rj), "joint"))
    if skeleton:
        wb = 0.008
        foot.append(_bar("bar_AB", 0.0, -l1, wb, _Y_MARKS, "joint"))
        shank.append(_bar("bar_BC", 0.0, l2, wb, _Y_MARKS, "joint"))
        thigh.append(_bar("bar_CD", 0.0, l3, wb, _Y_MARKS, "joint"))

    # reaction wheel: a disc behind the leg with a spoke; its link frame turns with thr
    up = (math.pi / 2, 0.0, 0.0)   # cylinder axis (z) -> y
    wheel.append(_visual("wheel_disc", (0.0, _Y_WHEEL, 0.0), up, _cylinder(r, 0.02), "wheel"))
    wheel.append(_visual("wheel_mark", (0.5 * r, _Y_WHEEL - 0.013, 0.0), (0, 0, 0),
                         _box((r, 0.006, 0.035)), "wheel_mark"))
    wheel.append(_visual("wheel_hub", (0.0, _Y_WHEEL - 0.014, 0.0), up,
                         _cylinder(0.03, 0.008), "wheel_hub"))
    return ET.tostring(root, encoding="unicode"), use_meshes


def _rz(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def leg_geometry(leg, *, meshes: bool = True, skeleton: bool = True) -> LegGeometry:
    """Build the visual GeometryModel of ``leg`` (see the module docstring)."""
    import pinocchio as pin

    text, use_meshes = visual_urdf(leg, meshes=meshes, skeleton=skeleton)
    built = pin.buildGeomFromUrdfString(leg.model, text, pin.GeometryType.VISUAL)
    # Pinocchio names visuals "<link>_<k>"; give them the URDF visual names instead.
    rename = {}
    for link in ET.fromstring(text).findall("link"):
        for k, v in enumerate(link.findall("visual")):
            if v.get("name"):
                rename[f"{link.get('name')}_{k}"] = v.get("name")
    gm = pin.GeometryModel()
    for g in built.geometryObjects:
        g = g.copy()
        g.name = rename.get(g.name, g.name)
        gm.addGeometryObject(g)
    names = [g.name for g in gm.geometryObjects]
    flight = [n for n in names if n.startswith("foot_flight")]
    stance = [n for n in names if n.startswith("foot_stance")]
    return LegGeometry(gm, text, _lengths(leg.model),
                       float(getattr(leg.params.body.wheel, "radius", 0.2)), use_meshes,
                       flight, stance)
