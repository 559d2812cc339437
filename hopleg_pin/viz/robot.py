"""The viewer of a robot description (``hopleg view --config ROBOT.toml``): a walker drawn
from its URDF, live in Meshcat or as one offline HTML file.

The drawing is Pinocchio's visual geometry of the URDF (``pin.buildGeomFromUrdf``: its
``<visual>`` elements, placed by Pinocchio's ``MeshcatVisualizer``), plus what a URDF of a
walker often leaves out: every leaf frame (a link with no child, such as a contact frame)
that has no visual of its own and lies outside every visual of its joint gets a thin
cylinder from its joint to it. So the rimless wheel's spokes are drawn (its URDF has only
the hub), the compass gait's feet are not drawn twice (they lie on the legs' cylinders).
Visuals without a ``<material>`` are coloured by joint (one colour per moving body).

The scene around it is the leg's (:mod:`.scene`): the ground plane with its slope (stripes
every 0.5 m along it), the CoM (orange), the stance contact (red sphere), each strike's
contact point marked on the ground (red disc) from its instant on, and a side camera from
-y that follows the CoM down the slope. The overlay shows the time and the step.

The walker's state is relabelled at every strike (the strike contact becomes the stance
contact of the description: the compass gait's legs swap, the wheel's angle steps back by
a spoke). The viewer undoes the relabelling, so that each body keeps its identity (and its
colour) from step to step: frame q of step j is drawn as R^-j(q), R the relabelling; that is
the same configuration of a robot the relabelling maps onto itself, which is what makes it
a return map.

The export and the live playback are the leg's (:func:`~.player.write_scene_html`,
:func:`~.player.play_scene`): only the scene differs.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from ..errors import InputError
from .scene import (_rot_x, _translation, camera_x, frame_times, framing_camera,
                    project_points, set_stage)

__all__ = ["RobotFrames", "robot_frames", "robot_geometry", "RobotScene", "RobotRun",
           "simulate_for_view", "export_robot_html", "play_robot", "PALETTE"]

ROOT = "hopleg"
_Y_FRONT = -0.1        # CoM and marks sit a little on the camera side
_Y_STANCE = -0.06      # the stance-contact marker, in front of the links
#: colours of the moving bodies whose visuals name no material (by joint, in model order)
PALETTE = [(0.12, 0.47, 0.71, 1.0), (0.17, 0.63, 0.17, 1.0), (0.58, 0.40, 0.74, 1.0),
           (0.55, 0.34, 0.29, 1.0), (0.09, 0.75, 0.81, 1.0), (0.50, 0.50, 0.50, 1.0)]
STRIKE_RGB = 0xd62728
LEGEND = ('<span style="color:#ff9900">&#9679;</span> CoM &nbsp; '
          '<span style="color:#d62728">&#9679;</span> stance contact, strikes')


# ---------------------------------------------------------------------- frames
@dataclass
class RobotFrames:
    """A walker's simulation resampled for playback: frame k at playback time ``tau[k]``
    shows the configuration ``q[k]`` (Pinocchio q, the relabelling undone) during step
    ``step[k]`` (0-based; ``n_steps`` when the run ended on its last strike)."""

    tau: np.ndarray
    t: np.ndarray
    q: np.ndarray
    step: np.ndarray
    fps: float
    speed: float
    n_steps: int               # the complete steps (each ended by its strike)
    stance_xz: np.ndarray      # (K, 2) the stance contact in frame k
    strikes: list              # (t, (x, z)) of each strike
    ended: str = ""            # the status of a run whose last step did not end in a strike
    phase: np.ndarray | None = None   # a runner's 'flight' / 'stance' in frame k
    legs: tuple = ()           # each step's physical stance leg (the contact_labels' name)

    def __len__(self) -> int:
        return len(self.t)


def _unrelabel(body, q: np.ndarray, times: int) -> np.ndarray:
    S, c = body.relabel_matrix, body.relabel_offset
    for _ in range(times):
        q = S.T @ (q - c)           # S is a signed permutation: S^-1 = S^T
    return q


def robot_frames(system, sim, fps: float = 60.0, speed: float = 1.0) -> RobotFrames:
    """Resample ``sim`` (a :class:`~hopleg_pin.robot.simulate.RobotSimulation` of
    ``system``) at ``fps`` frames per second of playback, the simulated time running
    ``speed`` times as fast as the wall clock; the pre-strike state is inserted at each
    strike, so the run ends exactly on its last strike."""
    if not (fps > 0 and math.isfinite(fps)):
        raise ValueError(f"fps: {fps}; allowed: a positive number")
    if not (speed > 0 and math.isfinite(speed)):
        raise ValueError(f"speed: {speed}; allowed: a positive number (1 = true time scale)")
    body, n = system.body, system.nq
    t = np.asarray(sim.t, dtype=float)
    X = np.asarray(sim.x, dtype=float)
    strikes_t = np.array([float(s["t_strike"]) for s in sim.steps])
    # each sample's step: the strikes at or before it (a sample at a strike is post-strike)
    labels = np.searchsorted(strikes_t, t, side="right")
    # the samples in physical names (the simulation undoes its relabelling), so each leg
    # keeps its identity and colour; the pre-strike states below are undone here
    Q = sim.physical_x(system)[:, :n] if sim.step_of is not None else np.array(
        [_unrelabel(body, X[i, :n], int(labels[i])) for i in range(len(t))]).reshape(-1, n)
    phases = [getattr(m, "phase", "") for m in sim.modes] if len(sim.modes) == len(t) else \
        [""] * len(t)
    if len(sim.pre_strike):
        pre = np.array(sim.pre_strike)
        t = np.concatenate([t, strikes_t])
        X = np.vstack([X, pre])
        Q = np.vstack([Q, [_unrelabel(body, pre[j, :n], j) for j in range(len(pre))]])
        # a runner's strike is a touchdown: the state before it is in flight
        phases += ["flight" if phases and any(phases) else ""] * len(pre)
        labels = np.concatenate([labels, np.arange(len(strikes_t))])
        order = np.lexsort((labels, t))         # at a strike: the pre-strike sample first
        t, X, Q, labels = t[order], X[order], Q[order], labels[order]
        phases = [phases[i] for i in order]
    if len(t) == 0:
        raise InputError("view: the simulation has no samples to draw (it ended at once: "
                         f"{sim.status.value} {sim.message})")
    q = Q
    tau, ts = frame_times(t, speed, fps)
    qs = np.column_stack([np.interp(ts, t, q[:, i]) for i in range(n)])
    step = np.searchsorted(strikes_t, ts, side="right")
    # the stance contact of each step, the strike point of each strike (true labels)
    stance_pts = [body.point(X[0, :n], body.stance)]     # X[0]: the start, labels 0
    strikes = []
    for j, xm in enumerate(sim.pre_strike):
        p = body.point(np.asarray(xm)[:n], body.strike)
        strikes.append((float(strikes_t[j]), p))
        stance_pts.append(p)
    stance_pts = np.array(stance_pts)
    stance_xz = stance_pts[np.minimum(step, len(stance_pts) - 1)]
    ended = "" if sim.status.value == "completed" else sim.status.value
    phase = None
    if any(phases):        # the latest sample at or before each frame (post-event at one)
        idx = np.clip(np.searchsorted(t, ts, side="right") - 1, 0, len(t) - 1)
        phase = np.array(phases)[idx].astype(str)
    legs = tuple(str(r.get("stance_leg", "")) for r in sim.steps)
    return RobotFrames(tau, ts, qs, step, float(fps), float(speed), len(sim.steps),
                       stance_xz, strikes, ended, phase, legs)


# ---------------------------------------------------------------------- geometry
def _local_box(geom_obj):
    """(lo, hi): the visual's bounding box in its own frame (m), or None if unknown."""
    import coal

    g = geom_obj.geometry
    if isinstance(g, (coal.Cylinder, coal.Capsule)):
        r = g.radius
        h = g.halfLength + (g.radius if isinstance(g, coal.Capsule) else 0.0)
        return np.array([-r, -r, -h]), np.array([r, r, h])
    if isinstance(g, coal.Box):
        return -np.asarray(g.halfSide), np.asarray(g.halfSide)
    if isinstance(g, coal.Sphere):
        return np.full(3, -g.radius), np.full(3, g.radius)
    try:       # meshes: Pinocchio loads them scaled; their box is computed on demand
        g.computeLocalAABB()
        box = g.aabb_local
        return np.asarray(box.min_), np.asarray(box.max_)
    except Exception:  # pragma: no cover - a geometry without a bounding box
        return None


def _covered(geom_obj, point: np.ndarray, tol: float = 1e-3) -> bool:
    """Whether ``point`` (in the joint's frame) lies in the visual ``geom_obj``."""
    import coal

    p = geom_obj.placement.actInv(point)
    g = geom_obj.geometry
    if isinstance(g, coal.Cylinder) or isinstance(g, coal.Capsule):
        extra = g.radius if isinstance(g, coal.Capsule) else 0.0
        return abs(p[2]) <= g.halfLength + extra + tol and math.hypot(p[0], p[1]) <= \
            g.radius + tol
    if isinstance(g, coal.Sphere):
        return float(np.linalg.norm(p)) <= g.radius + tol
    box = _local_box(geom_obj)      # boxes, meshes and the rest: their bounding box
    return box is not None and bool(np.all(p >= box[0] - tol) and np.all(p <= box[1] + tol))


def _corners(geom_obj) -> np.ndarray:
    """The 8 corners of the visual's bounding box in its own frame (none if unknown)."""
    box = _local_box(geom_obj)
    if box is None:
        return np.zeros((0, 3))
    lo, hi = box
    return np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]]
                     for i in (0, 1) for j in (0, 1) for k in (0, 1)])


def _material_names(urdf_text: str) -> set[str]:
    """Pinocchio's names (``<link>_<k>``) of the URDF visuals that name a material."""
    out = set()
    for link in ET.fromstring(urdf_text).findall("link"):
        for k, v in enumerate(link.findall("visual")):
            if v.find("material") is not None:
                out.add(f"{link.get('name')}_{k}")
    return out


def visual_urdf(body, *, meshes: bool = True) -> tuple[str, dict]:
    """The URDF text the robot is drawn from and the links drawn with human meshes
    (:mod:`.human`: the description's mapping; none with ``meshes=False`` or where
    example-robot-data is not installed)."""
    from .human import human_urdf, mesh_map
    from .model import human_mesh_dir

    path = Path(body.params.urdf_path)
    text = body.urdf_text if body.urdf_text is not None else path.read_text(encoding="utf-8")
    mapping = mesh_map(body.params) if meshes else {}
    mesh_dir = human_mesh_dir() if mapping else None
    if not mapping or mesh_dir is None:
        return text, {}
    return human_urdf(text, body.model, mapping, mesh_dir, body.params.source), mapping


def robot_geometry(body, *, segment_radius: float = 0.01, meshes: bool = True):
    """The visual ``GeometryModel`` of a :class:`~hopleg_pin.robot.model.RigidModel`: the
    URDF's visuals (the human meshes on the links the description maps to them, unless
    ``meshes=False``), thin cylinders to the leaf frames no visual covers, colours by joint
    where the URDF names none (see the module doc). Returns (geometry model, names of the
    added segments)."""
    import coal
    import pinocchio as pin

    model = body.model
    path = Path(body.params.urdf_path)
    text, meshed = visual_urdf(body, meshes=meshes)
    try:
        if meshed or body.urdf_text is not None:   # a text: generated, or meshes set
            gm = pin.buildGeomFromUrdfString(model, text, pin.GeometryType.VISUAL,
                                             package_dirs=[str(path.parent)])
        else:       # the file itself: its relative mesh paths resolve from its folder
            gm = pin.buildGeomFromUrdf(model, str(path), pin.GeometryType.VISUAL,
                                       package_dirs=[str(path.parent)])
    except (RuntimeError, ValueError) as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise InputError(f"view: the visuals of {str(path)!r} do not load ({first}); "
                         f"allowed: URDF visuals Pinocchio can read (box, cylinder, "
                         f"sphere, mesh files next to the URDF)") from None
    parents = {f.parentFrame for f in model.frames}
    # a meshed link's frames (toe, ankle points) lie on its meshes: no bars for them
    skip = {model.frames[model.getFrameId(link)].parentJoint for link in meshed}
    segments = []
    for i, f in enumerate(model.frames):
        if f.type != pin.FrameType.BODY or f.parentJoint == 0 or i in parents or \
                f.parentJoint in skip:
            continue
        own = [g for g in gm.geometryObjects if g.parentFrame == i]
        p = np.array(f.placement.translation)
        length = float(np.linalg.norm(p))
        if own or length < 1e-6:
            continue
        if any(_covered(g, p) for g in gm.geometryObjects if g.parentJoint == f.parentJoint):
            continue
        R = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), p / length).matrix()
        name = f"{f.name}_segment"
        gm.addGeometryObject(pin.GeometryObject(
            name, f.parentJoint, i, pin.SE3(R, 0.5 * p),
            coal.Cylinder(segment_radius, length)))
        segments.append(name)
    explicit = _material_names(text)
    joints = sorted({g.parentJoint for g in gm.geometryObjects})
    for g in gm.geometryObjects:
        if g.name not in explicit:
            g.meshColor = np.array(PALETTE[joints.index(g.parentJoint) % len(PALETTE)])
    return gm, segments


# ---------------------------------------------------------------------- scene
def _rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    R = np.eye(4)
    R[0, 0], R[0, 2], R[2, 0], R[2, 2] = c, s, -s, c
    return R


class RobotScene:
    """The drawing of a walker's run on a meshcat Visualizer: the same interface as
    :class:`~hopleg_pin.viz.scene.LegScene` (``frames``, ``show(k)``, ``animation()``,
    ``camera``, ``project``), so the leg's player and exporter play it."""

    def __init__(self, vis, system, frames: RobotFrames, *, follow: bool = True,
                 root: str = ROOT, meshes: bool = True,
                 background: tuple | None = ((0.96, 0.96, 0.97), (0.80, 0.83, 0.87))):
        from .static import import_meshcat

        import_meshcat()
        from pinocchio.visualize import MeshcatVisualizer

        self.vis = vis
        self.system = system
        self.body = system.body
        self.frames = frames
        self.root = root
        self.visual_model, self.segments = robot_geometry(self.body, meshes=meshes)
        self.viz = MeshcatVisualizer(self.body.model, None, self.visual_model)
        self.viz.initViewer(viewer=vis)
        self.viz.loadViewerModel(rootNodeName=f"{root}/robot")
        self.slope = float(self.body.ground.slope)
        self._background = background
        self._shown: dict[str, bool] = {}
        self._precompute(follow)
        self._build_static()

    @property
    def link_paths(self) -> list[str]:
        """The meshcat paths of the robot's geometry objects (one animation track each)."""
        prefix = self.viz.viewerVisualGroupName
        return [f"{prefix}/{g.name}" for g in self.visual_model.geometryObjects]

    # ------------------------------------------------------------------ precomputation
    def _precompute(self, follow: bool) -> None:
        import pinocchio as pin

        fr, b = self.frames, self.body
        m, d = b.model, b.data
        self.com = np.array([b.com(q) for q in fr.q])
        tan = math.tan(self.slope)
        lo, hi = 0.0, 0.0
        for q in fr.q:
            pin.framesForwardKinematics(m, d, q)
            xz = np.array([d.oMf[i].translation[[0, 2]] for i in range(1, m.nframes)])
            h = xz[:, 1] - xz[:, 0] * tan          # height above the ground, vertically
            lo, hi = min(lo, float(h.min())), max(hi, float(h.max()))
        g_lo, g_hi, y_min = self._extent()
        lo, hi = min(lo, g_lo), max(hi, g_hi)
        # the markers in front of everything drawn (a torso mesh would hide the CoM)
        self.y_front = min(_Y_FRONT, y_min - 0.04)
        self.y_stance = min(_Y_STANCE, y_min - 0.02)
        z_lo, z_hi = min(-0.15, lo - 0.1), max(hi, 0.5) + 0.15
        self.camera = framing_camera(z_lo, z_hi, 1.25)
        x = self.com[:, 0]
        self.cam_x = camera_x(x, follow, fr.speed, fr.fps)
        self.x_range = (float(np.min(x)) - 3.0, float(np.max(x)) + 3.0)

    def _extent(self) -> tuple[float, float, float]:
        """(lowest, highest) height above the ground of the drawn geometry's bounding
        boxes over the run (every few frames), and its nearest depth y to the camera."""
        import pinocchio as pin

        m, d = self.body.model, self.body.data
        gm = self.visual_model
        gd = gm.createData()
        corners = [_corners(g) for g in gm.geometryObjects]
        tan = math.tan(self.slope)
        lo, hi, y_min = 0.0, 0.0, 0.0
        for q in self.frames.q[::max(1, len(self.frames) // 120)]:
            pin.forwardKinematics(m, d, q)
            pin.updateGeometryPlacements(m, d, gm, gd)
            for oMg, c in zip(gd.oMg, corners):
                if len(c):
                    w = c @ np.asarray(oMg.rotation).T + np.asarray(oMg.translation)
                    h = w[:, 2] - w[:, 0] * tan
                    lo, hi = min(lo, float(h.min())), max(hi, float(h.max()))
                    y_min = min(y_min, float(w[:, 1].min()))
        return lo, hi, y_min

    # ------------------------------------------------------------------ static scene
    def _build_static(self) -> None:
        import meshcat.geometry as mg

        vis, root = self.vis, self.root
        set_stage(vis, self._background, self.camera)
        vis[root].set_transform(self.root_transform(0))
        # the ground plane z = x tan(slope): stripes of 0.5 m along it, top face on it
        c, s = math.cos(self.slope), math.sin(self.slope)
        u0 = math.floor(self.x_range[0] / c / 0.5) * 0.5
        u1 = math.ceil(self.x_range[1] / c / 0.5) * 0.5
        depth, thick = 3.0, 0.04
        tilt = _rot_y(-self.slope)
        ground = vis[f"{root}/ground"]
        for i, u in enumerate(np.arange(u0, u1, 0.5)):
            col = 0xb9bcc2 if i % 2 == 0 else 0xa4a8b0
            uc, off = u + 0.25, -thick / 2 - 0.0005          # along the slope, its normal
            node = ground[f"s{i:03d}"]
            node.set_object(mg.Box([0.5, depth, thick]), mg.MeshLambertMaterial(color=col))
            node.set_transform(_translation(uc * c - off * s, -0.5, uc * s + off * c) @ tilt)
        vis[f"{root}/com"].set_object(mg.Sphere(0.03), mg.MeshLambertMaterial(color=0xff9900))
        vis[f"{root}/stance"].set_object(mg.Sphere(0.022),
                                         mg.MeshLambertMaterial(color=STRIKE_RGB))
        for i, (_, p) in enumerate(self.frames.strikes):
            disc = vis[f"{root}/events/strike{i:03d}"]
            disc.set_object(mg.Cylinder(0.006, 0.045),
                            mg.MeshLambertMaterial(color=STRIKE_RGB))
            disc.set_transform(_translation(p[0], self.y_front, p[1] + 0.003) @ tilt
                               @ _rot_x(math.pi / 2))
        self._shown.clear()

    # ------------------------------------------------------------------ per-frame state
    def visibility(self, k: int) -> dict[str, bool]:
        t = self.frames.t[k]
        return {f"events/strike{i:03d}": bool(t >= ts)
                for i, (ts, _) in enumerate(self.frames.strikes)}

    def com_transform(self, k: int) -> np.ndarray:
        x, z = self.com[k]
        return _translation(x, self.y_front - 0.02, z)

    def stance_transform(self, k: int) -> np.ndarray:
        x, z = self.frames.stance_xz[k]
        return _translation(x, self.y_stance, z)

    def camera_target(self, k: int) -> np.ndarray:
        x = self.cam_x[k]
        return np.array([x, 0.0, x * math.tan(self.slope) + self.camera.z])

    def root_transform(self, k: int) -> np.ndarray:
        """The scene root shifted so that frame k's camera target is at the origin (the
        leg's scene does the same: meshcat's camera looks at the origin)."""
        return _translation(*(-self.camera_target(k)))

    def project(self, xyz: np.ndarray, width: int, height: int, k: int = 0) -> np.ndarray:
        """Pixel coordinates of world points ``xyz`` (N, 3) in frame k's view."""
        return project_points(self.camera, self.camera_target(k), xyz, width, height)

    # ------------------------------------------------------------------ live display
    def show(self, k: int, follow_camera: bool = True) -> None:
        self.viz.display(self.frames.q[k])
        self.vis[f"{self.root}/com"].set_transform(self.com_transform(k))
        self.vis[f"{self.root}/stance"].set_transform(self.stance_transform(k))
        for path, on in self.visibility(k).items():
            if self._shown.get(path) != on:
                self.vis[f"{self.root}/{path}"].set_property("visible", on)
                self._shown[path] = on
        if follow_camera:
            self.vis[self.root].set_transform(self.root_transform(k))

    # ------------------------------------------------------------------ animation
    def animation(self):
        """A ``meshcat.animation.Animation`` of all frames: one placement track per
        geometry object (a keyframe per frame), the CoM, the stance contact, the camera
        target, and the strike marks' visibility."""
        import pinocchio as pin
        from meshcat.animation import Animation

        fr = self.frames
        anim = Animation(default_framerate=fr.fps)
        model, data = self.viz.model, self.viz.data
        gmodel, gdata = self.viz.visual_model, self.viz.visual_data
        paths = self.link_paths
        last: dict[str, bool] = {}
        for k in range(len(fr)):
            with anim.at_frame(self.vis, float(fr.tau[k] * fr.fps)) as f:
                pin.forwardKinematics(model, data, fr.q[k])
                pin.updateGeometryPlacements(model, data, gmodel, gdata)
                for gi, p in enumerate(paths):
                    f[p].set_transform(gdata.oMg[gi].homogeneous)
                f[f"{self.root}/com"].set_transform(self.com_transform(k))
                f[f"{self.root}/stance"].set_transform(self.stance_transform(k))
                f[self.root].set_transform(self.root_transform(k))
                vis_k = self.visibility(k)
                for path, on in vis_k.items():
                    if last.get(path) != on or k == len(fr) - 1:
                        f[f"{self.root}/{path}"].set_property("visible", "boolean", on)
                last = vis_k
        return anim

    def overlay_phases(self) -> list:
        """Change points [playback time, 'step j/N'] of the overlay's text (the last step
        of a run that did not end in a strike: 'step j/j: fell', say)."""
        fr, out = self.frames, []
        total = max(fr.n_steps + (1 if fr.ended else 0), 1)
        for k in range(len(fr)):
            j = min(int(fr.step[k]) + 1, total)
            lab = f"step {j}/{total}" + (f": {fr.ended}" if fr.ended and j == total else "")
            if not out or out[-1][1] != lab:
                out.append([round(float(fr.tau[k]), 6), lab])
        return out


# ---------------------------------------------------------------------- runs
@dataclass(frozen=True)
class RobotRun:
    """What :func:`simulate_for_view` simulated: the system, the simulation, where it
    started (``"gait"`` or ``"start"``) and a sentence saying so."""

    system: object
    sim: object
    source: str
    note: str


def simulate_for_view(params, steps: int, *, orbit: bool = False, from_start: bool = False,
                      progress: Callable[[str], None] | None = None,
                      warn: Callable[[str], None] | None = None) -> RobotRun:
    """``steps`` steps of the robot ``params`` from the post-strike state of its periodic
    gait (found as ``hopleg orbit`` does, :func:`~hopleg_pin.robot.start.start_gait`), else
    (with a warning) from the description's start state; ``from_start``: from the start
    state at once; ``orbit``: the gait or an :class:`InputError`."""
    from ..robot.simulate import simulate_steps
    from ..robot.start import start_gait
    from ..robot.orbit import system_for

    system = system_for(params)
    name = params.model.name
    if from_start:
        return RobotRun(system, simulate_steps(system, steps), "start",
                        "from the description's start state")
    st = start_gait(params, analyse=False, progress=progress)
    if st.converged:
        x0 = system.reset(st.orbit.touchdown_state)
        return RobotRun(system, simulate_steps(system, steps, x0), "gait",
                        "from the periodic gait")
    if orbit:
        raise InputError(f"--orbit: no periodic gait of the {name} found ({st.message}); "
                         f"drop --orbit to watch a simulation from the description's start "
                         f"state")
    if warn is not None:
        warn(f"no periodic gait of the {name} found ({st.message}); simulating from the "
             f"description's start state")
    return RobotRun(system, simulate_steps(system, steps), "start",
                    "from the description's start state (no periodic gait found)")


def export_robot_html(system, sim, path, *, speed: float = 1.0, fps: float = 60.0,
                      loop: bool = True, title: str | None = None, follow: bool = True,
                      meshes: bool = True, return_scene: bool = False):
    """Write ONE self-contained HTML file playing the walker's run ``sim`` (a
    :class:`~hopleg_pin.robot.simulate.RobotSimulation` of ``system``), as
    :func:`~hopleg_pin.viz.player.export_html` does for the leg. Returns the path (and the
    :class:`RobotScene`, if ``return_scene``)."""
    from .player import write_scene_html

    frames = robot_frames(system, sim, fps=fps, speed=speed)
    title = title or f"hopleg: {system.params.model.name}"
    scene = write_scene_html(lambda vis: RobotScene(vis, system, frames, follow=follow,
                                                    meshes=meshes),
                             path, loop=loop, title=title,
                             overlay=lambda sc: {"legend": LEGEND,
                                                 "phases": sc.overlay_phases()})
    path = Path(path)
    return (path, scene) if return_scene else path


def play_robot(system, sim, viewer=None, *, speed: float = 1.0, fps: float = 30.0,
               loop: bool = False, max_loops: int | None = None, wait: bool | None = None,
               wait_timeout: float | None = None, follow: bool = True,
               zmq_url: str | None = None, port: int | None = None, out=None,
               meshes: bool = True):
    """Play the walker's run ``sim`` in a live Meshcat viewer, as
    :func:`~hopleg_pin.viz.player.play` does for the leg. Returns the
    :class:`~hopleg_pin.viz.player.Player`."""
    from .player import play_scene

    frames = robot_frames(system, sim, fps=fps, speed=speed)
    return play_scene(lambda vis: RobotScene(vis, system, frames, follow=follow,
                                             meshes=meshes), viewer,
                      loop=loop, max_loops=max_loops, wait=wait, wait_timeout=wait_timeout,
                      zmq_url=zmq_url, port=port, out=out)
