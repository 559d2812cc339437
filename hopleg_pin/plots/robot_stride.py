"""A robot's stride drawn as the paper draws its leg (Fig. 4): ``hopleg plot stride --config
ROBOT.toml``. The periodic gait is solved as ``hopleg orbit`` solves it, two steps (one
stride: the legs' relabelling undone, so that the left leg stays the left leg) are
simulated from its touchdown, and drawn as stick figures at evenly spaced times with the
contacts' paths, the CoM path, the ground and the touchdowns and lift-offs; below, the
ground's vertical force in body weights over the stride.

The stick figure is the model's kinematic tree, read from the Pinocchio model (no frame
names assumed): every link (a URDF link, a point frame on a fixed joint included) is a
point, joined to its parent link; the base sliders (the translation joints) are not drawn;
links that coincide at every sample are one point, named after the point frame among them
(``hip``, ``knee_point_l``, ...). The edges on the way from the stance contact to the root
are that leg's (blue), those to the strike contact the other leg's (orange); a leaf frame
named ``*_com`` marks the middle of its segment (the biped's torso: hip to torso_com and as
far again above it).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .common import COLORS, FigureFiles, PlotError, new_figure, write_figure

__all__ = ["Skeleton", "skeleton", "stride_figure", "LEG_COLORS"]

#: the stance contact's leg at the start (the biped's left) and the other leg
LEG_COLORS = {"stance": COLORS["A"], "strike": COLORS["C"], "body": "0.15"}


@dataclass(frozen=True)
class Skeleton:
    """The drawn points of a robot (frame ids, names) and the segments between them."""

    names: tuple[str, ...]
    frames: tuple[int, ...]
    edges: tuple[tuple[int, int], ...]      # (parent point, child point)
    leg: tuple[str, ...]                    # per edge: 'stance', 'strike' or 'body'
    extend: tuple[bool, ...]                # per edge: drawn out to twice (a *_com leaf)

    def positions(self, body, Q) -> np.ndarray:
        """World (x, z) of every point at every configuration of ``Q``: (N, points, 2)."""
        return _frame_positions(body, Q, self.frames)


def _frame_positions(body, Q, frames) -> np.ndarray:
    import pinocchio as pin
    m, d = body.model, body.model.createData()
    out = np.empty((len(Q), len(frames), 2))
    for i, q in enumerate(Q):
        pin.framesForwardKinematics(m, d, q)
        for k, f in enumerate(frames):
            out[i, k] = d.oMf[f].translation[[0, 2]]
    return out


def skeleton(body, Q, *, tol: float = 1e-9) -> Skeleton:
    """The kinematic tree of ``body`` (a :class:`~..robot.model.RigidModel`) as points and
    segments, points closer than ``tol`` [m] at every configuration of ``Q`` merged."""
    import pinocchio as pin
    m = body.model
    F = m.frames
    BODY, FIXED = pin.FrameType.BODY, pin.FrameType.FIXED_JOINT
    trans = {m.getJointId(n) for n in body.params.model.translation}
    # an intermediate slider: a translation joint's link carrying another translation joint
    slider = {j for j in trans if any(m.parents[k] == j for k in trans)}
    links = [i for i, f in enumerate(F) if f.type == BODY and f.parentJoint not in
             ({0} | slider)]
    kept = set(links)

    def parent_link(i):
        g = F[F[i].parentFrame].parentFrame if F[i].parentFrame < len(F) else None
        return g if g in kept and g != i else None

    parent = {i: parent_link(i) for i in links}
    children = {i: [c for c in links if parent[c] == i] for i in links}
    point = {i: F[F[i].parentFrame].type == FIXED and not children[i] for i in links}
    P = _frame_positions(body, Q, links)
    col = {f: k for k, f in enumerate(links)}
    # merge a link into its parent where they coincide everywhere (a joint at zero offset)
    rep = {i: i for i in links}

    def root(i):
        while rep[i] != i:
            i = rep[i]
        return i
    for i in links:
        g = parent[i]
        if g is not None and np.max(np.linalg.norm(P[:, col[i]] - P[:, col[g]], axis=1)) < tol:
            rep[root(i)] = root(g)
    groups: dict[int, list[int]] = {}
    for i in links:
        groups.setdefault(root(i), []).append(i)
    heads = sorted(groups)                       # one point per group, in frame order
    name_of = {}
    for h in heads:
        pts = [i for i in groups[h] if point[i]]
        name_of[h] = F[(pts or groups[h])[0]].name
    index = {h: k for k, h in enumerate(heads)}
    pid = {i: index[root(i)] for i in links}
    edges = []
    for i in links:
        g = parent[i]
        if g is not None and pid[g] != pid[i] and (pid[g], pid[i]) not in edges:
            edges.append((pid[g], pid[i]))
    up = {c: p for p, c in edges}

    def path(i):
        k, out = pid[i], set()
        while k in up:
            out.add((up[k], k))
            k = up[k]
        return out
    on_stance, on_strike = path(body.stance), path(body.strike)
    leg = tuple("stance" if e in on_stance and e not in on_strike else
                "strike" if e in on_strike and e not in on_stance else "body" for e in edges)
    leaves = {c for _, c in edges} - {p for p, _ in edges}
    names = tuple(name_of[h] for h in heads)
    extend = tuple(c in leaves and names[c].endswith("_com") for _, c in edges)
    frames = tuple(next((i for i in groups[h] if point[i]), h) for h in heads)
    return Skeleton(names, frames, tuple(edges), leg, extend)


def _stride(params, progress):
    """(the gait's start, the system, the two-step simulation) of ``params``."""
    from ..robot.orbit import system_for
    from ..robot.simulate import simulate_steps
    from ..robot.start import start_gait
    st = start_gait(params, progress=progress)
    if not st.converged:
        raise PlotError(f"stride: no periodic gait of {params.source} ({st.message}); "
                        f"allowed: a description whose gait hopleg orbit finds")
    system = system_for(params)
    sim = simulate_steps(system, 2, system.reset(st.orbit.touchdown_state), sample_dt=2e-3)
    if len(sim.steps) < 2:
        raise PlotError(f"stride: the gait of {params.source} does not repeat for two steps "
                        f"({sim.status.value}: {sim.message})")
    return st, system, sim


def stride_figure(out: Path, params, *, svg: bool = True, name: str = "stride",
                  figures_per_step: int = 6, progress=None) -> FigureFiles:
    """One stride (two steps) of the periodic gait of ``params`` (a robot description),
    drawn as Fig. 4 draws the leg."""
    from matplotlib.lines import Line2D
    say = progress or (lambda m: None)
    st, system, sim = _stride(params, say)
    b = system.body
    d = params.model
    n = b.nq
    X = sim.physical_x(system)
    Q = X[:, :n]
    t = sim.t
    sk = skeleton(b, Q)
    P = sk.positions(b, Q)
    com = np.array([b.com(q) for q in Q])
    weight = b.total_mass * float(np.linalg.norm(b.model.gravity.linear))
    force = np.array([system.contact_force(x, m) for x, m in zip(sim.x, sim.modes)])
    runner = d.shape == "runner"
    flight = np.array([runner and m[0] == "flight" for m in sim.modes])
    force[flight] = 0.0
    contacts = (d.stance, d.strike)
    label = {c: dict(d.contact_labels).get(c, c) for c in contacts}
    # the physical contact of each sample ("" in flight): step k's stance contact is the
    # record's, the other contact is the other one
    recs = sim.steps
    contact = []
    for k, m in zip(sim.step_of, sim.modes):
        if runner and m[0] == "flight":
            contact.append("")
            continue
        own = recs[int(k)]["stance_contact"]
        c = m[1] if runner else d.stance
        contact.append(own if c == d.stance else next(x for x in contacts if x != own))
    contact = np.array(contact)
    pt = {c: sk.names.index(b.model.frames[f].name) for c, f in
          ((d.stance, b.stance), (d.strike, b.strike))}
    # touchdowns (each step's first sample; the stride's end from its last pre-strike
    # state) and lift-offs (the first flight sample of each step)
    events = []
    for k, r in enumerate(recs):
        i0 = int(np.argmax(sim.step_of == k))
        c = r["stance_contact"]
        events.append(("touchdown", float(t[i0]), c, *P[i0, pt[c]]))
        fl = np.flatnonzero((sim.step_of == k) & flight)
        if len(fl):
            events.append(("lift-off", float(t[fl[0]]), c, *P[fl[0], pt[c]]))
    other = next(x for x in contacts if x != recs[-1]["stance_contact"])
    events.append(("touchdown", float(recs[-1]["t_strike"]), other,
                   *b.point(sim.pre_strike[-1][:n], b.strike)))
    T = float(recs[-1]["t_strike"])
    shown = sorted({int(np.argmin(np.abs(t - x))) for x in
                    np.linspace(0.0, T, 2 * figures_per_step, endpoint=False)})

    fig = new_figure(12.5, 7.4)
    gs = fig.add_gridspec(2, 1, height_ratios=[1.9, 1.0])
    ax = fig.add_subplot(gs[0])
    colour = {d.stance: LEG_COLORS["stance"], d.strike: LEG_COLORS["strike"]}
    for i in shown:
        for (a, c), leg, ext in zip(sk.edges, sk.leg, sk.extend):
            p0, p1 = P[i, a], P[i, c]
            if ext:
                p1 = p0 + 2.0 * (p1 - p0)
            stance = leg != "body" and contact[i] == contacts[leg == "strike"]
            ax.plot([p0[0], p1[0]], [p0[1], p1[1]], "-", color=LEG_COLORS[leg],
                    lw=(2.4 if stance else 1.3) if leg != "body" else 2.0,
                    alpha=0.9, solid_capstyle="round", zorder=3)
        ax.plot(*P[i].T, "o", color="0.2", ms=1.8, zorder=4)
        ax.plot(*com[i], "o", color="k", mfc="white", ms=4.5, mew=1.2, zorder=5)
    for c in contacts:
        ax.plot(P[:, pt[c], 0], P[:, pt[c], 1], "--", color=colour[c], lw=0.9, zorder=2)
    ax.plot(com[:, 0], com[:, 1], ":", color="k", lw=1.3, zorder=2)
    # touchdown: a filled triangle pointing down onto the contact; lift-off: a hollow one
    # pointing up from below it; their times under the ground
    for kind, te, c, x, z in events:
        td = kind == "touchdown"
        ax.plot(x, z + (0.05 if td else -0.05), "v" if td else "^", color=colour[c], ms=7,
                mfc=colour[c] if td else "white", mew=1.3, zorder=6)
        ax.text(x, z - (0.11 if td else 0.17), f"{'TD' if td else 'LO'} {te:.3f} s",
                ha="center", va="center", fontsize=6.5, color=colour[c])
    lo = min(P[..., 0].min(), com[:, 0].min()) - 0.2
    hi = max(P[..., 0].max(), com[:, 0].max()) + 0.2
    g = b.ground
    ax.plot([lo * g.tangent[0], hi * g.tangent[0]], [lo * g.tangent[1], hi * g.tangent[1]],
            "-", color="0.35", lw=1.2, zorder=1)
    ax.set_xlim(lo, hi)
    ax.set_ylim(min(float(P[..., 1].min()), 0.0) - 0.24, float(P[..., 1].max()) + 0.45)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    o = st.orbit
    step = o.step or recs[0]
    stab = ("stable" if o.stable else "unstable") if o.stable is not None else "stability ?"
    radius = f", spectral radius {o.spectral_radius:.3f}" if o.spectral_radius else ""
    ax.set_title(f"{d.name}: one stride (two steps) of the periodic gait, {stab}{radius}; "
                 f"step {step['period']:.3f} s, {step['step_length']:.3f} m, "
                 f"{step['speed']:.2f} m/s", fontsize=9)
    handles = [Line2D([], [], color=colour[c], lw=2.0, label=f"{label[c]} leg ({c}; thick: "
                      f"in stance)") for c in contacts]
    if any(leg == "body" for leg in sk.leg):
        handles.append(Line2D([], [], color=LEG_COLORS["body"], lw=2.0, label="torso / body"))
    handles += [Line2D([], [], color="0.3", ls="--", label="contact (toe) paths"),
                Line2D([], [], color="k", ls=":", marker="o", mfc="white", ms=4.5,
                       label="CoM path (CoM at each figure)"),
                Line2D([], [], color="0.3", marker="v", ls="", ms=7, label="touchdown"),
                Line2D([], [], color="0.3", marker="^", mfc="white", ls="", ms=7,
                       label="lift-off"),
                Line2D([], [], color="0.35", lw=1.2, label="ground")]
    ax.legend(handles=handles, loc="upper left", fontsize=7, ncols=4, framealpha=0.9)

    ax2 = fig.add_subplot(gs[1])
    fz, fx = force[:, 1] / weight, force[:, 0] / weight
    for k, r in enumerate(recs):
        t0 = 0.0 if k == 0 else recs[k - 1]["t_strike"]
        lift = [e[1] for e in events if e[0] == "lift-off" and t0 <= e[1] < r["t_strike"]]
        ax2.axvspan(t0, lift[0] if lift else r["t_strike"], color=colour[r["stance_contact"]],
                    alpha=0.12, lw=0)
    for c in contacts:
        on = contact == c
        ax2.plot(t, np.where(on, fz, np.nan), "-", color=colour[c], lw=1.8,
                 label=f"vertical, {label[c]} {c}")
    ax2.plot(t, np.where(contact != "", fx, np.nan), "-", color="0.45", lw=0.9,
             label="horizontal (> 0: forward)")
    ax2.plot(t, np.where(flight, 0.0, np.nan), "-", color="0.6", lw=1.0, label="flight (0)")
    for kind, te, c, *_ in events:
        ax2.axvline(te, color=colour[c], ls="-" if kind == "touchdown" else "--", lw=0.9)
    ax2.axhline(1.0, color="0.4", ls=":", lw=0.8)
    ax2.set_xlim(0.0, T)
    ax2.set_xlabel("t [s] (t = 0 at the touchdown of the first step; solid lines: touchdown, "
                   "dashed: lift-off)")
    ax2.set_ylabel("ground force [body weights]")
    ax2.set_title(f"ground force on the stance contact in body weights ({weight:.0f} N); "
                  f"peak {fz.max():.2f}", fontsize=9)
    ax2.legend(loc="upper right", fontsize=7)

    fr = set(shown)
    cols = ["t_s", "step", "phase", "stance_contact", "com_x_m", "com_z_m",
            *(f"{nm}_{a}_m" for nm in sk.names for a in "xz"), "force_x_bw", "force_z_bw",
            "force_z_N", "drawn_frame"]
    rows = [[t[i], int(sim.step_of[i]), "flight" if flight[i] else "stance", contact[i],
             *com[i], *P[i].ravel(), fx[i], fz[i], force[i, 1], int(i in fr)]
            for i in range(len(t))]
    com_advance = float(com[-1, 0] - com[0, 0])
    steps_meta = [dict(index=int(r["index"]), stance_contact=r["stance_contact"],
                       stance_leg=label[r["stance_contact"]], t_start=0.0 if k == 0 else
                       float(recs[k - 1]["t_strike"]), t_end=float(r["t_strike"]),
                       **{key: r[key] for key in ("period", "step_length", "speed",
                                                  "stance_time", "flight_time",
                                                  "peak_vertical_force_bw") if key in r})
                  for k, r in enumerate(recs)]
    return write_figure(fig, out, name, columns=cols, rows=rows, svg=svg, meta=dict(
        title="one stride of a robot's periodic gait: stick figures, contact and CoM paths, "
              "touchdowns and lift-offs; the ground's vertical force in body weights",
        paper="after Fig. 4 (the leg's stroboscopic drawing)", robot=d.name,
        source=params.source, route=st.route,
        orbit=dict(stable=o.stable, spectral_radius=o.spectral_radius,
                   period=step["period"], step_length=step["step_length"],
                   speed=step["speed"]),
        steps=steps_meta, stride_time=T, com_advance=com_advance,
        events=[dict(kind=k, t=te, contact=c, leg=label[c], x=x, z=z)
                for k, te, c, x, z in events],
        skeleton=dict(points=list(sk.names), edges=[[sk.names[a], sk.names[c]]
                                                    for a, c in sk.edges],
                      legs=list(sk.leg)),
        body_weight_N=weight, drawn_times=[float(t[i]) for i in shown],
        notes="samples every 2 ms with the legs' relabelling undone (the stance contact of "
              "the first step stays its leg); forces: the ground's on the stance contact, "
              "zero in flight"))
