"""``hopleg view``: simulate the leg and play it in Meshcat, or write one offline HTML file.

Run on its own: ``python -m hopleg_pin.cli view --case A --hops 3``.
Exit codes: 0 done, 2 bad arguments or parameters, 3 viewer/server unavailable,
130 interrupted (Ctrl-C).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import InputError
from ..leg.hybrid.trajectory_io import load_trajectory
from .common import out_file

__all__ = ["add_parser", "build_parser", "main", "run", "studies_orbit_trajectory"]

DESCRIPTION = """\
Simulate the hopping leg from the touchdown state of its periodic orbit (--from-rest: from
the standing start, a transient) and play it in the Meshcat viewer at the true time scale
(--speed scales it). Starts its own Meshcat server on 127.0.0.1 and prints the URL to open
(or use a running server with --zmq-url). With --html FILE, writes instead ONE
self-contained HTML file with the animation, which plays offline in any browser.
Drawn: foot, shank and thigh (human meshes of example-robot-data, scaled to the segment
lengths), the reaction wheel with a red spoke, the ground, the CoM (orange), the tiptoe
path, the phase (foot blue in flight, red in stance) and the impacts (red marks).
With --config ROBOT.toml (a robot description, a [model] table): the walker drawn from its
URDF's visuals (a thin bar to each contact frame no visual covers), N steps (--hops,
default 10) from its periodic gait's post-strike state, else from the description's start
state (--from-rest: from it at once; --orbit: the gait or an error)."""


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--hops", type=int, default=None, metavar="N",
                   help="simulate N hops from the orbit's touchdown state (default 5); with "
                        "--orbit: N periods of the orbit (default 3); a robot description: "
                        "N steps (default 10; with --orbit 3)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--from-rest", action="store_true",
                     help="simulate from rest instead: the standing configuration falling with "
                          "E = E0 (the transient onto the orbit: the first flight of case A "
                          "reaches 2 m)")
    src.add_argument("--orbit", action="store_true",
                     help="play the periodic orbit of the case (found as `hopleg orbit` "
                          "does: from the cached touchdown state, else by homotopy, which "
                          "takes minutes)")
    src.add_argument("--trajectory", type=Path, default=None, metavar="FILE",
                     help="play a saved trajectory (.npz or .csv written by Trajectory.save)")
    p.add_argument("--case", default=None, metavar="NAME",
                   help="named parameter case (A, B, C in the paper's set)")
    p.add_argument("--config", type=Path, default=None, metavar="F",
                   help="parameter TOML file (default: the paper's set)")
    p.add_argument("--set", action="append", metavar="PATH=VALUE",
                   help="override one parameter by dotted path, e.g. control.Kv=0.3 "
                        "(angles as *_deg in degrees); repeatable")
    p.add_argument("--urdf", type=Path, default=None, metavar="F",
                   help="user URDF of the leg (same joint and frame names)")
    p.add_argument("--speed", type=float, default=1.0,
                   help="playback speed, 1 = true time scale (default 1; 0.5 = half speed)")
    p.add_argument("--fps", type=float, default=None,
                   help="frames per second of playback (default 30 live, 60 in --html)")
    p.add_argument("--loop", action="store_true",
                   help="repeat until Ctrl-C (with --html: the file loops; it loops anyway)")
    p.add_argument("--html", type=Path, default=None, metavar="FILE",
                   help="write one self-contained HTML animation instead of a live viewer")
    p.add_argument("--zmq-url", default=None, metavar="URL",
                   help="use the Meshcat server running at URL (e.g. tcp://127.0.0.1:6000)")
    p.add_argument("--port", type=int, default=None,
                   help="web port of the server started here (default: first free from 7000)")
    p.add_argument("--zmq-port", type=int, default=None,
                   help="ZMQ port of the server started here (default: first free from 6000)")
    p.add_argument("--no-wait", action="store_true",
                   help="play at once instead of waiting for a browser to connect")
    p.add_argument("--no-meshes", action="store_true",
                   help="draw the segments as boxes instead of the human meshes")
    p.add_argument("--no-follow", action="store_true",
                   help="fixed camera instead of following the CoM forward")
    p.add_argument("--title", default=None, help="title shown in the HTML page")


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``view`` on an ``argparse`` subparsers object; sets ``func=main``."""
    p = subparsers.add_parser("view", help="play the hopping leg in Meshcat, or write HTML",
                              description=DESCRIPTION,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    _add_arguments(p)
    p.set_defaults(func=main)
    return p


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="hopleg view", description=DESCRIPTION,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    _add_arguments(p)
    return p


class _UsageError(InputError):
    pass


def studies_orbit_trajectory(leg, *, case: str | None = None, periods: int = 3,
                             progress=None):
    """The periodic orbit of ``leg``'s parameters found by the commands' one start policy
    (:func:`hopleg_pin.studies.start.start_orbit`), simulated for ``periods`` hops from
    its touchdown state."""
    from ..leg.hybrid.simulate import simulate
    from ..studies.start import start_orbit

    st = start_orbit(leg.params, case, analyse=False, progress=progress)
    if not st.converged:
        raise _UsageError(f"--orbit: no periodic orbit found ({st.message}); use --hops N "
                          f"to watch a simulation instead")
    return simulate(leg, hops=periods, x0=st.orbit.touchdown_state).trajectory


def _orbit(leg, args, orbit_trajectory, err):
    if orbit_trajectory is not None:
        return orbit_trajectory(leg)
    return studies_orbit_trajectory(
        leg, case=args.case, periods=3 if args.hops is None else args.hops,
        progress=lambda msg: print(msg, file=err, flush=True))


def main(args=None, *, orbit_trajectory=None, out=None, err=None) -> int:
    """Run ``hopleg view``. ``args``: an argparse Namespace (from :func:`add_parser`), a
    list of strings, or None (``sys.argv[1:]``). Returns the exit code; user errors are
    printed as one line (no traceback)."""
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    from ..viz.server import HINT, ViewerError

    if args is None or isinstance(args, (list, tuple)):
        args = build_parser().parse_args(None if args is None else list(args))
    try:
        return _main(args, orbit_trajectory, out, err)
    except ViewerError as e:
        print(f"hopleg view: error: {e}\n{HINT}", file=err)
        return 3
    except InputError as e:   # as hopleg's own CLI does
        print(f"hopleg view: error: {e}", file=err)
        return 2
    except KeyboardInterrupt:
        print("hopleg view: interrupted", file=err)
        return 130


def _leg(args):
    """The Leg of --config, --case, --set and --urdf (as ``hopleg simulate`` reads them)."""
    from ..leg.body.leg import Leg
    from .common import params_from_args

    return Leg(params_from_args(args), args.urdf)


def _main(args, orbit_trajectory, out, err) -> int:
    from ..viz.player import export_html, open_viewer, play
    from ..viz.server import close_visualizer

    if not args.speed > 0:
        raise _UsageError(f"--speed: {args.speed}; allowed: a positive number")
    if args.fps is not None and not args.fps > 0:
        raise _UsageError(f"--fps: {args.fps}; allowed: a positive number")
    hops = 5 if args.hops is None else args.hops
    if hops < 1:
        raise _UsageError(f"--hops: {hops}; allowed: an integer >= 1")
    for opt in ("config", "urdf"):
        f = getattr(args, opt)
        if f is not None and not Path(f).is_file():
            raise _UsageError(f"--{opt} {f}: no such file")
    from ..robot.description import has_model

    if has_model(args.config):
        return _robot_main(args, out, err)
    if args.html is not None:
        out_file(args.html, "--html", "leg.html")

    vis = server = None
    try:
        if args.html is None:        # fail fast, before a possibly long simulation
            vis, server, url = open_viewer(zmq_url=args.zmq_url, port=args.port,
                                           zmq_port=args.zmq_port)
            print(f"Meshcat viewer: {url}", file=out, flush=True)
        leg = _leg(args)
        what = f"case {args.case}" if args.case else "the default parameters"
        if args.trajectory is not None:
            traj = load_trajectory(args.trajectory)
            print(f"trajectory {args.trajectory}: t = {traj.t[0]:.3f} .. {traj.t[-1]:.3f} s",
                  file=out)
        elif args.orbit:
            traj = _orbit(leg, args, orbit_trajectory, err)
            print(f"periodic orbit of {what}", file=out)
        else:
            from ..api import implausible, start_state
            from ..leg.hybrid.simulate import simulate

            st = start_state(leg.params, args.case,
                             start="rest" if args.from_rest else "orbit",
                             progress=lambda msg: print(msg, file=err, flush=True))
            res = simulate(leg, hops=hops, x0=st.state)
            traj = res.trajectory
            start_label = "from rest" if st.source == "rest" else "from the orbit"
            print(f"simulated {what} {st.note}: {len(res.hops)} complete hop(s), "
                  f"t = 0 .. {traj.t[-1]:.3f} s, status {res.status.value}"
                  + (f" ({res.message})" if res.message else ""), file=out, flush=True)
            for msg in implausible(res):
                print(f"hopleg view: warning: {msg}", file=err, flush=True)
        if args.orbit:
            start_label = "periodic orbit"
        elif args.trajectory is not None:
            start_label = f"trajectory {args.trajectory.name}"
        title = args.title or f"hopleg: {what}, {start_label}"
        if args.html is not None:
            path = export_html(traj, args.html, leg=leg, speed=args.speed,
                               fps=args.fps or 60.0, loop=True, title=title,
                               follow=not args.no_follow, meshes=not args.no_meshes)
            return _wrote(path, out)
        player = play(traj, viewer=vis, leg=leg, speed=args.speed, fps=args.fps or 30.0,
                      loop=args.loop, wait=not args.no_wait, follow=not args.no_follow,
                      meshes=not args.no_meshes, out=out)
        return _played(player, out)
    finally:
        if vis is not None:
            close_visualizer(vis)
        if server is not None:
            server.stop()


def _wrote(path: Path, out) -> int:
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB): open it in any browser "
          f"(offline); append #t=0.5 to its URL to pause at 0.5 s", file=out)
    return 0


def _played(player, out) -> int:
    print(f"played {player.frames_shown} frames in {player.wall_time:.1f} s"
          + (f" ({player.frames_dropped} dropped to keep the time scale)"
             if player.frames_dropped else ""), file=out)
    return 0


def _robot_main(args, out, err) -> int:
    """``hopleg view --config ROBOT.toml``: a walker of the robot layer (a TOML file with a
    ``[model]`` table), drawn from its URDF (:mod:`hopleg_pin.viz.robot`)."""
    from ..config import replace_paths
    from ..robot.description import load_robot
    from ..viz.player import open_viewer
    from ..viz.robot import export_robot_html, play_robot, simulate_for_view
    from ..viz.server import close_visualizer
    from .common import set_overrides

    for opt, given in (("--trajectory", args.trajectory is not None),
                       ("--urdf", args.urdf is not None)):
        if given:
            raise _UsageError(f"{opt}: not for a robot description ({args.config} has a "
                              f"[model] table; its URDF is model.urdf); allowed with it: "
                              f"--hops, --orbit, --from-rest, --case, --set, --no-meshes and "
                              f"the viewer options")
    steps = (3 if args.orbit else 10) if args.hops is None else args.hops
    if args.html is not None:
        out_file(args.html, "--html", "walker.html")
    p = load_robot(args.config)
    if args.case:
        p = p.case(args.case)
    p = replace_paths(p, set_overrides(args.set))
    name = p.model.name
    if not args.no_meshes:           # a wrong model.meshes fails before the gait search
        from ..robot.orbit import system_for
        from ..viz.robot import visual_urdf
        visual_urdf(system_for(p).body)
    vis = server = None
    try:
        if args.html is None:        # fail fast, before the gait search
            vis, server, url = open_viewer(zmq_url=args.zmq_url, port=args.port,
                                           zmq_port=args.zmq_port)
            print(f"Meshcat viewer: {url}", file=out, flush=True)
        run = simulate_for_view(
            p, steps, orbit=args.orbit, from_start=args.from_rest,
            progress=lambda msg: print(msg, file=err, flush=True),
            warn=lambda msg: print(f"hopleg view: warning: {msg}", file=err, flush=True))
        sim = run.sim
        ends = [float(sim.t[-1])] if len(sim.t) else [0.0]
        t_end = max(ends + [s["t_strike"] for s in sim.steps[-1:]])   # the last strike
        print(f"simulated the {name} {run.note}: {len(sim.steps)} of {steps} step(s), "
              f"t = 0 .. {t_end:.3f} s, status {sim.status.value}"
              + (f" ({sim.message})" if sim.message else ""), file=out, flush=True)
        title = args.title or f"hopleg: {name}, " + ("periodic gait" if args.orbit
                                                      else run.note)
        if args.html is not None:
            path = export_robot_html(run.system, sim, args.html, speed=args.speed,
                                     fps=args.fps or 60.0, loop=True, title=title,
                                     follow=not args.no_follow, meshes=not args.no_meshes)
            return _wrote(path, out)
        player = play_robot(run.system, sim, viewer=vis, speed=args.speed,
                            fps=args.fps or 30.0, loop=args.loop, wait=not args.no_wait,
                            follow=not args.no_follow, out=out, meshes=not args.no_meshes)
        return _played(player, out)
    finally:
        if vis is not None:
            close_visualizer(vis)
        if server is not None:
            server.stop()


run = main
