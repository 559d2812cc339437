"""The paper's figures from the code (``hopleg plot``): PNG (and SVG), the CSV each figure
was drawn from, and a JSON of the same stem echoing its parameters and source.

=========  ===========================================================  ==================
figure     what                                                         drawn from
=========  ===========================================================  ==================
fig4       stroboscopic leg over one period for A, B, C                 orbits (cache)
fig5       orbit of A in (z_A, theta_r, z_A'), phase planes             orbit of A
fig6       T, U, T + U over one period of A, T_c marked                 orbit of A
fig7       v against K_v at E0 = 1000 J, stability limits               kv_sweep_case_A
fig8       (E0, K_v) stability region, v = 0, feasibility, U_s, A B C   map_E0_Kv
fig9       apex, T_c/T, t_per, t_F/t_per, theta_r range against E0      e0_sweep_case_A/B
fig10      v and T_c/T against x_A - x_G for five E0 levels             map_E0_Kv
slope      A on inclined ground: v, T_c/T, t_F/t_per, radius, limits    slope_sweep_case_A
                                                                        (+ slope_limit_*)
slip       smallest no-slip mu per case, the motion at lower mu         slip_cases
heel       T_c/T, t_F/t_per, v, min z_B of A, B, C with / without heel  (heel_)orbit_case_*
=========  ===========================================================  ==================

The last three go beyond the paper (docs/beyond.md).

A robot description's figures: ``stride`` (:mod:`.robot_stride`: one stride of its
periodic gait drawn as Fig. 4 draws the leg) and ``robot_map`` (:mod:`.robot_map`: the store
of ``hopleg map --config ROBOT.toml`` drawn as Fig. 8), beside ``trajectory``
(:mod:`.robot_trajectory`).

The figures of a ``hopleg tune`` run (``tune_history``: its cost history; ``tune_pareto``:
its Pareto front) are drawn by :mod:`.fig_tune` from the run's output directory.

A study is read from ``source`` (a directory holding it: ``docs/studies`` or the stores of
``hopleg sweep/map --out``) or, without a source, computed into ``store/NAME`` by the same
resumable sweep and map functions the CLI uses (a rerun resumes). Figs. 4-6 solve the
orbits from the cached touchdown states (about a second each); with a source holding an
``orbit.json`` (``hopleg orbit --out``) Figs. 5 and 6 are drawn from that orbit.

matplotlib is an optional extra (``pip install -e '.[plot]'``), imported on first use
(Agg canvas, no pyplot); without it every figure raises :class:`MissingExtra`. Nothing
below this package imports it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from .common import INSTALL_HINT, FigureFiles, MissingExtra, PlotError, require_matplotlib

__all__ = ["FIGURES", "make_figure", "make_all", "FigureFiles", "MissingExtra", "PlotError",
           "INSTALL_HINT", "STUDY_OF", "require_matplotlib"]

FIGURES = ("fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10", "slope", "slip", "heel")

#: the stored study each figure is drawn from (figs. 4-6: an orbit)
STUDY_OF = {"fig7": ("kv_sweep_case_A",), "fig8": ("map_E0_Kv",),
            "fig9": ("e0_sweep_case_A", "e0_sweep_case_B"), "fig10": ("map_E0_Kv",),
            "slope": ("slope_sweep_case_A",), "slip": ("slip_cases",),
            "heel": tuple(f"{k}orbit_case_{c}" for c in "ABC" for k in ("", "heel_"))}

#: drawn when the source holds them (not computed by hopleg plot: scripts/slope_limits.py)
OPTIONAL_OF = {"slope": ("slope_limit_up_case_A", "slope_limit_down_case_A")}


#: what computing each default study costs (2 cores, measured for docs/studies)
_COST = {"kv_sweep_case_A": "about 9 min", "e0_sweep_case_A": "a few minutes",
         "e0_sweep_case_B": "a few minutes", "map_E0_Kv": "about 1.5 h of CPU",
         "slope_sweep_case_A": "a few minutes", "slip_cases": "about 10 min",
         **{f"{k}orbit_case_{c}": "seconds" for c in "ABC" for k in ("", "heel_")}}


def _check_sources(names, source) -> None:
    """With a source, every study the figures need must be there (checked before drawing)."""
    if source is None:
        return
    from .studies import find_study
    for fig in names:
        for study in STUDY_OF.get(fig, ()):
            if find_study(Path(source), study) is None:
                raise PlotError(f"--from {source}: no study {study!r} there (needed by "
                                f"{fig}); allowed: a directory holding {study}.csv (+ .json) "
                                f"or {study}/ (a hopleg sweep/map --out store) or, for the "
                                f"JSON records, {study}.json")


class _Context:
    """Orbits and studies loaded once for several figures of one run."""

    def __init__(self, source, store, progress):
        self.source = Path(source) if source is not None else None
        self.store = Path(store) if store is not None else None
        self.say = progress or (lambda m: None)
        self._orbits: dict = {}
        self._studies: dict = {}

    def cached(self, case: str):
        """The orbit of ``case`` from the cached touchdown state."""
        if case not in self._orbits:
            from .orbits import orbit_period
            self.say(f"plot: orbit of case {case}")
            self._orbits[case] = orbit_period(case, progress=self.say)
        return self._orbits[case]

    def orbit_a(self):
        """Figs. 5-6's orbit: ``source/orbit.json`` when there is one, else A's."""
        f = self.source / "orbit.json" if self.source is not None else None
        if f is None or not f.is_file():
            return self.cached("A")
        if "file" not in self._orbits:
            from .orbits import orbit_period_from_file
            self.say(f"plot: orbit from {f}")
            self._orbits["file"] = orbit_period_from_file(f)
        return self._orbits["file"]

    def optional(self, name: str):
        """(data, where) of a study drawn only when the source holds it, else None."""
        from .studies import find_study, load_record
        if self.source is None or find_study(self.source, name) is None:
            return None
        if name not in self._studies:
            self._studies[name] = (load_record(find_study(self.source, name)),
                                   str(find_study(self.source, name)))
        return self._studies[name]

    def study(self, name: str):
        if name not in self._studies:
            from .studies import get_study
            if self.source is not None:
                self.say(f"plot: study {name} from {self.source}")
            else:
                self.say(f"plot: no --from: computing the study {name} into {self.store} "
                         f"(resumable; {_COST.get(name, '')}; the shipped copies are drawn "
                         f"by --from docs/studies)")
            self._studies[name] = get_study(name, self.source, self.store, progress=self.say)
        return self._studies[name]


def _draw(name: str, out: Path, ctx: _Context, svg: bool, levels) -> FigureFiles:
    from . import fig_map, fig_orbit, fig_sweeps
    if name == "fig4":
        # always the cached orbits of A, B, C (an orbit.json holds one orbit only)
        return fig_orbit.fig4(out, orbits=[ctx.cached(c) for c in ("A", "B", "C")], svg=svg)
    if name == "fig5":
        return fig_orbit.fig5(out, orbit=ctx.orbit_a(), svg=svg)
    if name == "fig6":
        return fig_orbit.fig6(out, orbit=ctx.orbit_a(), svg=svg)
    if name == "fig7":
        s, where = ctx.study("kv_sweep_case_A")
        return fig_sweeps.fig7(out, s, source=where, svg=svg)
    if name == "fig8":
        m, where = ctx.study("map_E0_Kv")
        return fig_map.fig8(out, m, source=where, svg=svg)
    if name == "fig9":
        found, wheres = {}, []
        for case, study in (("A", "e0_sweep_case_A"), ("B", "e0_sweep_case_B")):
            s, where = ctx.study(study)
            if where in wheres:        # --from a single sweep store: one study only
                continue
            found[case] = s
            wheres.append(where)
        return fig_sweeps.fig9(out, found, source="; ".join(wheres), svg=svg)
    if name == "fig10":
        m, where = ctx.study("map_E0_Kv")
        return fig_sweeps.fig10(out, m, source=where, svg=svg, levels=levels)
    if name in ("slope", "slip", "heel"):
        from . import fig_beyond
        if name == "slope":
            s, where = ctx.study("slope_sweep_case_A")
            beyond, wheres = {}, [where]
            for d in ("up", "down"):
                got = ctx.optional(f"slope_limit_{d}_case_A")
                if got is not None:
                    beyond[d], w = got
                    wheres.append(w)
            return fig_beyond.fig_slope(out, s, beyond, source="; ".join(wheres), svg=svg)
        if name == "slip":
            d, where = ctx.study("slip_cases")
            return fig_beyond.fig_slip(out, d, source=where, svg=svg)
        pairs, wheres = {}, []
        for c in "ABC":
            (toe, w1), (heel, w2) = ctx.study(f"orbit_case_{c}"), ctx.study(
                f"heel_orbit_case_{c}")
            pairs[c] = (toe, heel)
            wheres += [w1, w2]
        return fig_beyond.fig_heel(out, pairs, source="; ".join(wheres), svg=svg)
    raise PlotError(f"figure: {name!r} is not a figure; allowed: {', '.join(FIGURES)}, all")


def make_figure(name: str, out: Path, *, source: Path | None = None,
                store: Path | None = None, svg: bool = True, levels=None,
                progress: Callable[[str], None] | None = None,
                _ctx: _Context | None = None) -> FigureFiles:
    """Draw figure ``name`` (fig4 ... fig10, slope, slip, heel) into ``out``. ``source``: a directory holding
    the stored study; without it the study is computed into ``store`` (default
    ``out/studies``)."""
    if name not in FIGURES:
        raise PlotError(f"figure: {name!r} is not a figure; allowed: {', '.join(FIGURES)}, all")
    require_matplotlib()
    from .fig_sweeps import DEFAULT_LEVELS
    out = Path(out)
    ctx = _ctx or _Context(source, store if store is not None else out / "studies", progress)
    return _draw(name, out, ctx, svg, tuple(levels) if levels else DEFAULT_LEVELS)


def make_all(out: Path, *, source: Path | None = None, store: Path | None = None,
             svg: bool = True, levels=None,
             progress: Callable[[str], None] | None = None) -> list[FigureFiles]:
    """All the figures (the paper's seven and the three beyond it), sharing the orbits and
    studies they have in common."""
    require_matplotlib()
    _check_sources(FIGURES, source)
    out = Path(out)
    ctx = _Context(source, store if store is not None else out / "studies", progress)
    return [make_figure(n, out, svg=svg, levels=levels, _ctx=ctx) for n in FIGURES]
