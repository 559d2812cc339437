"""simulate(): hop the leg from a touchdown state; a trajectory and a per-hop record.

A *hop* runs from one touchdown to the next: impact, stance, lift-off, flight. The run
starts with the impact of the given pre-impact touchdown state and stops after ``hops``
further touchdowns (that last impact applied), or earlier with a failure status.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..body.coords import GAMMA_Q, NQ, NX, XA, ZA
from ..body.impact import cmske, friction_needed
from ..body.leg import Leg, load_leg
from ...errors import InputError
from ..params import Params
from ...hybrid.engine import EventRecord, HybridRun, RunStatus, run_hybrid
from .held_energy import leg_system
from .leg_system import FLIGHT, LegHybridSystem, is_stance

__all__ = ["default_touchdown_state", "simulate", "SimulationResult", "Trajectory", "Hop",
           "HOP_KEYS", "hops_of_run"]


def default_touchdown_state(leg: Leg) -> np.ndarray:
    """The documented default start: the standing configuration (rest angles, G above A,
    wheel at 0) with the tiptoe on the ground, falling as a rigid body straight down with
    the speed that makes E = E0 (E0 above the standing energy), pre-impact."""
    q = leg.standing_configuration()
    E0 = leg.params.control.E0
    U = leg.potential_energy(q)
    if E0 <= U:
        raise InputError(f"control.E0: {E0} J is not above the standing energy {U:.1f} J; "
                         f"allowed for the default touchdown state: E0 > {U:.1f} J "
                         f"(pass x0 for lower energies)")
    v = np.zeros(6)
    v[ZA] = -math.sqrt(2.0 * (E0 - U) / leg.mass)
    return np.concatenate([q, v])


@dataclass(frozen=True)
class Hop:
    """One hop: touchdown k to touchdown k+1 (SI units; states in paper coordinates)."""

    index: int
    t_touchdown: float             # s
    touchdown_state: tuple         # pre-impact [q, v]
    energy_before_impact: float    # J
    kinetic_energy_before: float   # J, T at touchdown
    cmske: float                   # J, T_c (18)
    cmske_ratio: float             # T_c / T
    effective_mass: float          # kg, 2 T_c / |v_A|^2: the mass the tiptoe stops
    stance_time: float             # s
    flight_time: float             # s
    period: float                  # s
    flight_fraction: float         # t_F / t_per
    apex_height: float             # m, max height of A above the ground in the flight
    apex_com_height: float         # m, max z_G in the flight
    mean_velocity: float           # m/s, (x_A at next touchdown - x_A here) / period
    min_ankle_height: float        # m, min height of B above the ground over the hop
    toe_ahead_of_com: float        # m, x_A - x_G at touchdown
    friction_needed: float         # (15) at touchdown
    impulse_ratio: float           # |P_x / P_z| of the impact impulse
    stance_force_ratio_max: float  # max |F_x / F_z| while F_z >= 5 % of its stance peak
    peak_vertical_force: float     # N
    pull_duration: float           # s the ground pulls at the start of stance (F_z < 0)
    min_vertical_force: float      # N (negative: pulling)
    sign_switches: int             # sgn switches of the ground law in stance
    theta_r_min: float             # rad
    theta_r_max: float             # rad
    # slip and heel (defaults: the paper's model, nothing of it happens)
    impact_slipped: bool = False   # the touchdown impulse left the friction cone
    slip_time: float = 0.0         # s the tiptoe slid in the stance
    slip_distance: float = 0.0     # m the tiptoe moved along the ground in the stance
    heel_impacts: tuple = ()       # s after the touchdown: the heel's touchdowns (impacts)
    heel_liftoffs: tuple = ()      # s after the touchdown: the heel's lift-offs
    heel_time: float = 0.0         # s the heel was on the ground
    heel_impact_loss: float = 0.0  # J, kinetic energy the heel's impacts absorb


HOP_KEYS = tuple(f.name for f in Hop.__dataclass_fields__.values())


@dataclass
class Trajectory:
    """Dense samples of a run: times, states, phase labels, energy, contact force."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    phase: np.ndarray          # 'flight' / 'stance'
    energy: np.ndarray         # J
    contact_force: np.ndarray  # (N, 2) [F_x, F_z] in stance, NaN in flight
    events: list = field(default_factory=list)  # (t, name)

    def save(self, path: str | Path) -> Path:
        """Write CSV (by suffix .csv) or NPZ; returns the path written."""
        path = Path(path)
        tmp = path.with_name(path.name + ".part")
        if path.suffix == ".csv":
            names = ["t", "xA", "zA", "th1", "th12", "th23", "thr", "dxA", "dzA", "dth1",
                     "dth12", "dth23", "dthr", "energy", "Fx", "Fz", "phase"]
            with open(tmp, "w") as f:
                f.write(",".join(names) + "\n")
                for i in range(len(self.t)):
                    row = [self.t[i], *self.q[i], *self.v[i], self.energy[i],
                           *self.contact_force[i]]
                    f.write(",".join(f"{x:.12g}" for x in row) + f",{self.phase[i]}\n")
        else:
            with open(tmp, "wb") as f:
                np.savez(f, t=self.t, q=self.q, v=self.v, phase=self.phase,
                         energy=self.energy, contact_force=self.contact_force,
                         event_t=np.array([e[0] for e in self.events]),
                         event_name=np.array([e[1] for e in self.events]))
        tmp.replace(path)
        return path


@dataclass
class SimulationResult:
    status: RunStatus
    message: str
    hops: list[Hop]
    trajectory: Trajectory
    run: HybridRun
    params: Params

    def hops_as_dicts(self) -> list[dict]:
        return [asdict(h) for h in self.hops]


def simulate(config: Params | Leg | str | Path | None = None, *, case: str | None = None,
             hops: int = 10, x0: np.ndarray | None = None, sample_dt: float = 1e-3,
             t_max: float | None = None,
             progress: Callable[[int, int], None] | None = None) -> SimulationResult:
    """Simulate ``hops`` hops from the pre-impact touchdown state ``x0`` (default:
    :func:`default_touchdown_state`, the standing start; :func:`hopleg_pin.simulate`
    starts on the orbit instead). ``config``: a Params, a Leg, a TOML path or None (the
    paper); ``case`` applies a named case (A, B, C); ``progress(done, hops)`` is called at
    every touchdown."""
    leg = _leg(config, case)
    system = leg_system(leg)
    x0 = default_touchdown_state(leg) if x0 is None else np.asarray(x0, dtype=float)
    if x0.shape != (12,) or not np.all(np.isfinite(x0)):
        raise InputError(f"x0: got shape {x0.shape}; allowed: 12 finite numbers [q, v]")
    if abs(x0[ZA]) > 1e-9:
        raise InputError(f"x0: zA = {x0[ZA]} m; allowed: a touchdown state with zA = 0")
    lim = leg.params.limits
    x_plus = system.impact(system.engine_state(x0))
    key = system.stance_after_impact(x0)
    first = EventRecord("touchdown", 0.0, FLIGHT, key, x0.copy(), x_plus)
    count = [0]

    def stop(ev: EventRecord) -> bool:
        if ev.name == "touchdown":
            count[0] += 1
            if progress is not None:
                progress(count[0], hops)
        return count[0] >= hops

    if t_max is None:
        t_max = hops * (lim.max_flight_time + lim.max_stance_time) + 1.0
    run = run_hybrid(system, key, x_plus, t_max=t_max, stop=stop if hops > 0 else None,
                     rtol=lim.rtol, atol=lim.atol)
    if hops == 0:
        run = HybridRun(RunStatus.COMPLETED, [], [])
    run.events.insert(0, first)
    traj = _trajectory(system, run, sample_dt)
    hop_list = _hops(system, run, traj)
    return SimulationResult(run.status, run.message, hop_list, traj, run, leg.params)


def hops_of_run(system: LegHybridSystem, run: HybridRun, x0: np.ndarray,
                sample_dt: float = 1e-3) -> tuple[list[Hop], Trajectory]:
    """Per-hop records and trajectory of a run that started just after the impact of the
    pre-impact touchdown state ``x0`` (as simulate() and the orbit solver make them)."""
    first = EventRecord("touchdown", 0.0, FLIGHT, run.arcs[0].mode, np.array(x0, dtype=float),
                        run.arcs[0].x[0].copy())
    full = HybridRun(run.status, run.arcs, [first, *run.events], run.message)
    traj = _trajectory(system, full, sample_dt)
    return _hops(system, full, traj), traj


def _leg(config, case) -> Leg:
    if isinstance(config, Leg):
        leg = config
        if case is not None:
            leg = Leg(leg.params.case(case), leg.urdf_path)
        return leg
    leg = load_leg(config)
    return Leg(leg.params.case(case), None) if case is not None else leg


def _trajectory(system: LegHybridSystem, run: HybridRun, dt: float) -> Trajectory:
    ts, xs, ph, Fs = [], [], [], []
    for arc in run.arcs:
        grid = np.arange(arc.t_start, arc.t_end, dt)
        times = np.unique(np.concatenate([grid, arc.t]))
        # the engine's whole state (a held law energy is the 13th number: the contact
        # force depends on it); the trajectory keeps the leg's 12
        X = arc.sample(times, system.state_dim)
        stance = is_stance(arc.mode)
        for ti, xi in zip(times, X):
            ts.append(ti)
            xs.append(xi)
            ph.append("stance" if stance else "flight")
            Fs.append(system.contact_force(xi, arc.mode) if stance else (np.nan, np.nan))
    X = np.array(xs).reshape(-1, system.state_dim)
    E = np.array([system.energy(x) for x in X])
    X = X[:, :NX]
    return Trajectory(np.array(ts), X[:, :6], X[:, 6:], np.array(ph, dtype="<U6"), E,
                      np.array(Fs, dtype=float).reshape(-1, 2),
                      [(e.t, e.name) for e in run.events])


def _hops(system: LegHybridSystem, run: HybridRun, traj: Trajectory) -> list[Hop]:
    leg = system.leg
    tds = [e for e in run.events if e.name == "touchdown"]
    lifts = [e for e in run.events if e.name == "liftoff"]
    out = []
    for k in range(len(tds) - 1):
        e0, e1 = tds[k], tds[k + 1]
        lo = [e for e in lifts if e0.t < e.t < e1.t]
        if not lo:
            continue
        t_lo = lo[0].t
        x = e0.x_minus[:NX]
        q, v = x[:NQ], x[NQ:]
        H = leg.mass_matrix(q)
        gnd = system.ground
        # gamma_q rows along the ground's tangent and normal (flat: [xA, zA]) for (15)
        gamma_tn = np.vstack([gnd.tangent @ GAMMA_Q, gnd.normal @ GAMMA_Q])
        T = 0.5 * float(v @ H @ v)
        Tc = cmske(H, v)
        P = system.impulse(x)
        # the sample at e1.t belongs to the next stance (post-impact): exclude it
        in_hop = (traj.t >= e0.t) & (traj.t < e1.t)
        st = in_hop & (traj.phase == "stance")
        fl = in_hop & (traj.phase == "flight")
        Fz = traj.contact_force[st, 1]
        Fx = traj.contact_force[st, 0]
        push = Fz > 0
        firm = Fz >= 0.05 * Fz.max() if push.any() else push
        tst = traj.t[st]
        pulling = np.nonzero(~push)[0]
        first_push = np.argmax(push) if push.any() else len(push)
        # heights above the ground (along its normal; flat: z)
        zB = np.array([gnd.distance(*leg.points(qi)["B"]) for qi in traj.q[in_hop]])
        zA = np.array([gnd.distance(*qi[:2]) for qi in traj.q[fl]])
        zG = np.array([leg.com(qi)[1] for qi in traj.q[fl]]) if fl.any() else np.array([0.0])
        period = e1.t - e0.t
        switches = sum(1 for e in run.events if e0.t < e.t < t_lo and e.name.startswith("switch"))
        thr = traj.q[in_hop, 5]
        arcs = [a for a in run.arcs if e0.t <= a.t_start < t_lo]
        slid = [a for a in arcs if len(a.mode) > 4 and is_stance(a.mode)]
        x_lo = lo[0].x_minus
        heel = [a for a in arcs if is_stance(a.mode) and len(a.mode) > 3 and
                "heel" in a.mode[3]]
        out.append(Hop(
            index=k, t_touchdown=e0.t, touchdown_state=tuple(float(a) for a in x),
            energy_before_impact=system.energy(x), kinetic_energy_before=T, cmske=Tc,
            cmske_ratio=Tc / T if T > 0 else math.nan,
            effective_mass=2 * Tc / float(v[XA] ** 2 + v[ZA] ** 2) if (v[XA] or v[ZA])
            else math.nan,
            stance_time=t_lo - e0.t,
            flight_time=e1.t - t_lo, period=period, flight_fraction=(e1.t - t_lo) / period,
            apex_height=float(zA.max()) if fl.any() else 0.0,
            apex_com_height=float(zG.max()),
            mean_velocity=(e1.x_minus[XA] - e0.x_minus[XA]) / period,
            min_ankle_height=float(zB.min()),
            toe_ahead_of_com=float(q[XA] - leg.com(q)[0]),
            friction_needed=friction_needed(H, gamma_tn), impulse_ratio=abs(P[0] / P[1]),
            # F_x / F_z diverges where F_z -> 0 at lift-off (F_x need not vanish with it)
            stance_force_ratio_max=float(np.max(np.abs(Fx[firm] / Fz[firm]))) if push.any()
            else math.nan,
            peak_vertical_force=float(Fz.max()) if Fz.size else math.nan,
            pull_duration=float(tst[first_push] - tst[0]) if first_push and pulling.size else 0.0,
            min_vertical_force=float(Fz.min()) if Fz.size else math.nan,
            sign_switches=switches, theta_r_min=float(thr.min()), theta_r_max=float(thr.max()),
            impact_slipped=bool(arcs and arcs[0] in slid),
            slip_time=float(sum(a.t_end - a.t_start for a in slid)),
            slip_distance=float(gnd.tangent @ (x_lo[:2] - e0.x_plus[:2])),
            heel_impacts=tuple(e.t - e0.t for e in run.events
                               if e.name == "touchdown_heel" and e0.t < e.t < e1.t),
            # a lift-off, or an impact after which the heel separates at once (it would
            # have to pull): the heel leaves the ground at that instant
            heel_liftoffs=tuple(e.t - e0.t for e in run.events if e0.t < e.t < e1.t and (
                e.name == "liftoff_heel" or (e.name == "touchdown_heel" and not (
                    is_stance(e.mode_after) and len(e.mode_after) > 3 and
                    "heel" in e.mode_after[3])))),
            heel_time=float(sum(a.t_end - a.t_start for a in heel)),
            heel_impact_loss=float(sum(
                leg.kinetic_energy(e.x_minus[:6], e.x_minus[6:NX]) -
                leg.kinetic_energy(e.x_plus[:6], e.x_plus[6:NX]) for e in run.events
                if e.name == "touchdown_heel" and e0.t < e.t < e1.t))))
    return out
