"""hopleg plot: every figure renders (not blank, axes with units, CSV and JSON beside it)
from the stored studies in docs/studies or tiny stores made here; the figure data checked
by physics where they carry any (the CMSKE is the kinetic energy the impact removes, the
period closes on itself, the tilt of the tiptoe-CoM line follows the direction of hopping);
a missing matplotlib is a one-line error naming the install command. matplotlib is in the
``test`` extra, so these tests run (and fail without it) in CI."""

from __future__ import annotations

import csv
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hopleg_pin.plots import make_figure
from hopleg_pin.plots.studies import find_study, load_map, load_sweep

ROOT = Path(__file__).resolve().parent.parent
STUDIES = ROOT / "docs" / "studies"
UNIT = re.compile(r"\[[^\]]+\]")


# ------------------------------------------------------------------ helpers
def _png_ok(path: Path) -> None:
    from PIL import Image
    img = np.asarray(Image.open(path).convert("RGB"), dtype=float)
    assert img.shape[0] > 200 and img.shape[1] > 200
    ink = np.any(img < 235, axis=2).mean()          # non-background (non-white) pixels
    assert 0.03 < ink < 0.9, f"{path.name}: {ink:.3f} of the pixels are drawn"
    assert img.std() > 20.0, f"{path.name}: pixel standard deviation {img.std():.1f}"


def _rows(path: Path) -> tuple[list[str], list[dict]]:
    with path.open(newline="") as fh:
        r = csv.DictReader(fh)
        rows = list(r)
        return list(r.fieldnames), rows


def _check_files(files, columns: set[str]) -> tuple[list[dict], dict]:
    """PNG not blank, SVG present, CSV with ``columns``, JSON naming the figure, its source,
    its CSV columns and axes whose every label carries a unit."""
    _png_ok(files.png)
    if files.svg is not None:
        assert files.svg.read_bytes().lstrip().startswith((b"<?xml", b"<svg"))
    header, rows = _rows(files.csv)
    assert columns <= set(header), columns - set(header)
    assert rows
    meta = json.loads(files.json.read_text())
    assert meta["figure"] == files.name and meta["source"]
    assert meta["csv_columns"] == header
    assert sorted(p.name for p in files.paths()) == meta["files"]
    labelled = 0
    for ax in meta["axes"]:
        for key in ("x", "y", "z"):
            text = ax.get(key, "")
            if text:
                assert UNIT.search(text), f"{files.name}: axis label {text!r} has no [unit]"
                labelled += 1
    assert labelled >= 2
    return rows, meta


@pytest.fixture(scope="module")
def orbits():
    """Periods of the cached orbits, solved once per case for the whole module."""
    from hopleg_pin.plots.orbits import orbit_period
    cache = {}

    def get(case):
        if case not in cache:
            cache[case] = orbit_period(case)
        return cache[case]
    return get


# ------------------------------------------------------------------ Figs. 4-6
@pytest.mark.slow
def test_fig4_three_cases_tilt_follows_direction(tmp_path, orbits):
    from hopleg_pin.plots.fig_orbit import fig4
    files = fig4(tmp_path, orbits=[orbits(c) for c in "ABC"], svg=False)
    rows, meta = _check_files(files, {"case", "t_s", "xA_m", "zA_m", "xG_m", "zG_m",
                                      "theta_r_rad", "drawn_frame"})
    # at G2F (t = 0) the tiptoe is on the ground; the line A -> G tilts forward for A,
    # backward for C (the paper's statement), and the drawing has frames of each case
    for case in "ABC":
        mine = [r for r in rows if r["case"] == case]
        assert float(mine[0]["t_s"]) == 0.0 and abs(float(mine[0]["zA_m"])) < 1e-9
        assert sum(int(r["drawn_frame"]) for r in mine) >= 8
    tilt = {c: meta["cases"][c]["tiptoe_com_tilt_at_g2f_deg"] for c in "ABC"}
    assert tilt["A"] > 3.0 and tilt["C"] < -3.0 and abs(tilt["B"]) < abs(tilt["A"])


def test_fig5_period_closes_and_impact_jumps(tmp_path, orbits):
    from hopleg_pin.plots.fig_orbit import fig5
    o = orbits("A")
    files = fig5(tmp_path, orbit=o, svg=False)
    rows, meta = _check_files(files, {"t_s", "phase", "z_A_m", "theta_r_rad", "dz_A_m_per_s"})
    q = np.array([[float(r[k]) for k in ("x_A_m", "z_A_m", "theta_1_rad", "theta_12_rad",
                                         "theta_23_rad", "theta_r_rad")] for r in rows])
    # relative periodic: the last sample (G2F again) is the first one moved by the advance
    assert np.allclose(q[-1, 1:], q[0, 1:], atol=1e-6)
    assert q[-1, 0] - q[0, 0] == pytest.approx(o.hop.mean_velocity * o.period, abs=1e-6)
    jump = meta["f2g_velocity_jump"]
    # no inertial coupling of the wheel: thr' does not jump (pre-impact at T vs post-impact
    # at 0: equal up to the orbit's Newton residual, 1e-9)
    assert abs(jump["theta_r"]) < 1e-7
    assert min(abs(jump[k]) for k in ("x_A", "z_A", "theta_1", "theta_12")) > 0.1


def test_fig6_cmske_is_the_kinetic_energy_lost(tmp_path, orbits, system):
    from hopleg_pin.plots.fig_orbit import fig6
    o = orbits("A")
    files = fig6(tmp_path, orbit=o, svg=False)
    rows, meta = _check_files(files, {"t_s", "T_J", "U_J", "E_J"})
    # the drop of T across the impact is T_c of (18) at the touchdown state
    assert meta["cmske_from_energy_drop"] == pytest.approx(o.hop.cmske, rel=1e-6)
    # T + U of the figure is the energy the controller regulates
    for i in (0, o.i_pre, o.i_post, len(o.t) - 1):
        x = np.concatenate([o.q[i], o.v[i]])
        assert float(rows[i]["E_J"]) == pytest.approx(system.energy(x), rel=1e-9)


def test_fig5_from_an_orbit_json(tmp_path, orbits):
    """--from a directory holding the orbit.json of hopleg orbit --out."""
    from hopleg_pin.leg.params import params_to_dict
    o = orbits("A")
    (tmp_path / "orbit.json").write_text(json.dumps(dict(
        converged=True, stable=o.stable, spectral_radius=o.spectral_radius,
        touchdown_state=list(o.hop.touchdown_state), parameters=params_to_dict(o.params))))
    files = make_figure("fig5", tmp_path / "out", source=tmp_path, svg=False)
    rows, meta = _check_files(files, {"t_s", "z_A_m"})
    assert meta["source"].endswith("orbit.json")
    assert meta["period"] == pytest.approx(o.period, rel=1e-9)
    (tmp_path / "orbit.json").write_text(json.dumps(dict(converged=False)))
    from hopleg_pin.plots import PlotError
    with pytest.raises(PlotError, match="orbit.json"):
        make_figure("fig5", tmp_path / "out2", source=tmp_path, svg=False)


# ------------------------------------------------------------------ Figs. 7-10
def test_fig7_from_docs_studies(tmp_path):
    files = make_figure("fig7", tmp_path, source=STUDIES)
    assert files.svg is not None and files.svg.is_file()
    rows, meta = _check_files(files, {"Kv_m", "stable", "spectral_radius",
                                      "mean_velocity_m_per_s"})
    stored = json.loads((STUDIES / "kv_sweep_case_A.json").read_text())
    # the stored sweep is the walker's: its limits are the located bifurcations
    assert meta["limits_from"] == "bifurcations"
    assert [lim["value"] for lim in meta["limits"]] == pytest.approx(
        sorted(b["value"] for b in stored["bifurcations"]))
    assert len(rows) == stored["points"]


def _tiny_sweep_store(d: Path, bifurcations: list | None) -> Path:
    """A sweep store (points.csv, result.json) with a few real orbits of the K_v sweep."""
    header, rows = _rows(STUDIES / "kv_sweep_case_A.csv")
    d.mkdir(parents=True)
    keep = [r for r in rows if -1.0 <= float(r["value"]) <= -0.7 or 0.7 <= float(r["value"]) <= 0.85]
    with (d / "points.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, header)
        w.writeheader()
        w.writerows(keep)
    summary = json.loads((STUDIES / "kv_sweep_case_A.json").read_text())
    if bifurcations is not None:
        summary["bifurcations"] = bifurcations
    (d / "result.json").write_text(json.dumps(summary))
    return d


def test_fig7_reads_located_bifurcations_from_a_sweep_store(tmp_path):
    # the walker's format (analysis/bifurcation.py Bifurcation.to_dict)
    bif = [dict(value=-0.9031, type="period_doubling", multipliers=[[-1.0, 0.0]],
                bracket=[-0.95, -0.9], located=True),
           dict(value=0.7745, type="fold", multipliers=[[1.0, 0.0]], located=False),
           dict(value=0.8, type="event_change", multipliers=[], located=True)]
    store = _tiny_sweep_store(tmp_path / "kv_sweep_case_A", bif)
    files = make_figure("fig7", tmp_path / "out", source=tmp_path, svg=False)
    rows, meta = _check_files(files, {"Kv_m", "stable"})
    assert meta["limits_from"] == "bifurcations"
    assert [(lim["value"], lim["type"], lim["origin"], lim["changes_stability"])
            for lim in meta["limits"]] == [(-0.9031, "period_doubling", "located", True),
                                           (0.7745, "fold", "bracketed", True),
                                           (0.8, "event_change", "located", False)]
    assert len(rows) == len(_rows(store / "points.csv")[1])
    # the store directory itself works as --from too
    assert load_sweep(store).limits[0].type == "period_doubling"
    assert find_study(store, "kv_sweep_case_A") == store


def test_branch_order_keeps_a_fold_in_one_curve():
    from hopleg_pin.plots.studies import branch_order
    rows = [dict(value=v, direction=d) for v, d in
            ((0.0, 0), (0.1, 1), (0.2, 1), (0.15, 1), (-0.1, -1), (-0.2, -1))]
    assert [r["value"] for r in branch_order(rows, "value")] == [-0.2, -0.1, 0.0, 0.1, 0.2,
                                                                  0.15]
    assert [r["value"] for r in branch_order([dict(value="0.3"), dict(value="-1")],
                                              "value")] == ["-1", "0.3"]
    s = load_sweep(STUDIES / "kv_sweep_case_A")      # no fold: branch order is sorted
    assert np.all(np.diff(s.values) > 0)


def test_fig8_and_fig10_from_docs_studies(tmp_path):
    f8 = make_figure("fig8", tmp_path, source=STUDIES, svg=False)
    rows, meta = _check_files(f8, {"kind", "E0_J", "Kv_m", "stable", "spectral_radius",
                                   "min_ankle_height_m"})
    assert meta["U_s"] == pytest.approx(490.4, abs=0.1)
    assert set(meta["cases"]) == {"A", "B", "C"}
    assert sum(r["kind"] == "orbit" for r in rows) == len(_rows(STUDIES / "map_E0_Kv.csv")[1])
    f10 = make_figure("fig10", tmp_path, source=STUDIES, svg=False)
    rows, meta = _check_files(f10, {"E0_J", "toe_ahead_of_com_m", "mean_velocity_m_per_s",
                                    "cmske_ratio"})
    assert len(meta["levels_drawn"]) == 5
    assert len({r["E0_J"] for r in rows}) == 5


def test_fig8_from_a_map_store(tmp_path):
    """The directory layout hopleg map --out writes (map.json, col_NNN/points.csv)."""
    m = load_map(STUDIES / "map_E0_Kv")
    summary = json.loads((STUDIES / "map_E0_Kv.json").read_text())
    store = tmp_path / "map_E0_Kv"
    keep = [k for k, (x, _) in enumerate(m.columns) if x in (700.0, 800.0, 900.0)]
    cols = []
    for j, k in enumerate(keep):
        x, s = m.columns[k]
        d = store / f"col_{j:03d}"
        d.mkdir(parents=True)
        with (d / "points.csv").open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["value", "direction", "stable", "spectral_radius", *s.indicators])
            for i in range(len(s)):
                w.writerow([s.values[i], 0, int(s.stable[i]), s.radius[i],
                            *(s.indicators[c][i] for c in s.indicators)])
        cols.append(next(c for c in summary["columns"] if c["x"] == x))
    (store / "map.json").write_text(json.dumps(dict(summary, columns=cols)))
    files = make_figure("fig8", tmp_path / "out", source=tmp_path, svg=False)
    rows, meta = _check_files(files, {"E0_J", "Kv_m"})
    assert [c["E0"] for c in meta["columns"]] == [700.0, 800.0, 900.0]


def test_fig9_from_docs_studies(tmp_path):
    files = make_figure("fig9", tmp_path, source=STUDIES, svg=False)
    rows, meta = _check_files(files, {"study", "E0_J", "apex_height_m", "cmske_ratio",
                                      "period_s", "flight_fraction", "theta_r_range_deg"})
    assert set(meta["studies"]) == {"A", "B"}
    assert {r["study"] for r in rows} == {"from A", "from B"}


def test_missing_study_is_a_one_line_error(tmp_path):
    from hopleg_pin.plots import PlotError
    with pytest.raises(PlotError, match="no study 'kv_sweep_case_A'"):
        make_figure("fig7", tmp_path, source=tmp_path)
    (tmp_path / "kv_sweep_case_A.csv").write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(PlotError, match="kv_sweep_case_A.csv"):
        make_figure("fig7", tmp_path / "out", source=tmp_path)


# ------------------------------------------------------------------ trajectory
def test_trajectory_from_a_saved_file_and_simulated(tmp_path, orbits, capsys):
    from hopleg_pin import simulate
    from hopleg_pin.cli import main
    from hopleg_pin.plots.trajectory import load_trajectory
    o = orbits("A")
    res = simulate(o.params, hops=1, x0=np.array(o.hop.touchdown_state))
    res.trajectory.save(tmp_path / "trajectory.csv")
    assert len(load_trajectory(tmp_path).t) == len(res.trajectory.t)
    assert main(["plot", "trajectory", "--from", str(tmp_path), "--out",
                 str(tmp_path / "out"), "--no-svg"]) == 0
    files = _files(tmp_path / "out", "trajectory")
    rows, meta = _check_files(files, {"t_s", "phase", "zA", "energy_J", "Fz_N"})
    stance = [r for r in rows if r["phase"] == "stance"]
    assert stance and all(r["Fz_N"] != "" for r in stance)
    assert len(rows) == len(res.trajectory.t)
    # simulated by the command itself (simulate()'s default start)
    assert main(["plot", "trajectory", "--case", "A", "--hops", "1", "--out",
                 str(tmp_path / "sim"), "--no-svg"]) == 0
    meta = json.loads((tmp_path / "sim" / "trajectory.json").read_text())
    assert meta["E0"] == 1000.0 and meta["parameters"]["control"]["Kv"] == 0.4
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n")
    assert main(["plot", "trajectory", "--from", str(tmp_path / "bad.csv"), "--out",
                 str(tmp_path / "x")]) == 2
    assert "not a trajectory" in capsys.readouterr().err


def _files(d: Path, name: str):
    from hopleg_pin.plots import FigureFiles
    svg = d / f"{name}.svg"
    return FigureFiles(name, d / f"{name}.png", d / f"{name}.csv", d / f"{name}.json",
                       svg if svg.exists() else None)


# ------------------------------------------------------------------ the command
def test_cli_plot_from_stored_study(tmp_path, capsys):
    from hopleg_pin.cli import main
    assert main(["plot", "fig7", "--from", str(STUDIES), "--out", str(tmp_path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out[0]["figure"] == "fig7" and len(out[0]["files"]) == 4
    _check_files(_files(tmp_path, "fig7"), {"Kv_m"})
    for argv, word in ((["fig7", "--set", "control.Kv=0.1"], "--set"),
                       (["fig5", "--levels", "700"], "--levels"),
                       (["fig7", "--from", str(tmp_path / "nothing")], "--from")):
        assert main(["plot", *argv, "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and word in err


# ------------------------------------------------------------------ the optional extra
def test_missing_matplotlib_is_a_one_line_error(tmp_path):
    code = ("import sys; sys.modules['matplotlib'] = None\n"
            "from hopleg_pin.cli import main\n"
            f"sys.exit(main(['plot', 'all', '--out', {str(tmp_path / 'figs')!r}]))\n")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=120)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert "pip install -e '.[plot]'" in r.stderr
    assert not (tmp_path / "figs").exists()        # failed before any work


def test_plots_layering_and_lazy_matplotlib():
    """Nothing below plots imports it (only the CLI does), and importing it loads no
    matplotlib until a figure is drawn."""
    from test_layers import PKG, _imports
    for path in PKG.rglob("*.py"):
        if path.is_relative_to(PKG / "plots") or path.is_relative_to(PKG / "cli"):
            continue
        bad = [n for n in _imports(path) if n.startswith("hopleg_pin.plots")]
        assert bad == [], f"{path.relative_to(PKG)} imports {bad}"
    code = ("import sys, hopleg_pin.plots, hopleg_pin.plots.fig_orbit, hopleg_pin.plots.fig_map;"
            " assert 'matplotlib' not in sys.modules, 'matplotlib imported eagerly'")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=60)
    assert r.returncode == 0, r.stderr


def test_all_checks_every_study_before_drawing(tmp_path):
    from hopleg_pin.plots import PlotError, make_all
    src = tmp_path / "src"
    src.mkdir()
    for ext in ("csv", "json"):     # only Fig. 7's study: Fig. 8's is missing
        (src / f"kv_sweep_case_A.{ext}").write_bytes((STUDIES / f"kv_sweep_case_A.{ext}")
                                                     .read_bytes())
    with pytest.raises(PlotError, match="map_E0_Kv.*needed by fig8"):
        make_all(tmp_path / "out", source=src)
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------------------ issue 12: beyond the paper
def test_slope_figure_from_docs_studies(tmp_path):
    files = make_figure("slope", tmp_path, source=STUDIES, svg=False)
    rows, meta = _check_files(files, {"kind", "slope_deg", "stable", "spectral_radius",
                                      "mean_velocity_m_per_s", "cmske_ratio",
                                      "flight_fraction", "min_ankle_height_m"})
    stored = json.loads((STUDIES / "slope_sweep_case_A.json").read_text())
    sweep = [r for r in rows if r["kind"] == "sweep"]
    assert len(sweep) == stored["points"]
    # stable <=> spectral radius < 1 on every orbit drawn
    assert all(int(r["stable"]) == (float(r["spectral_radius"]) < 1.0) for r in rows)
    # the located uphill limit lies between the last stable and the first unstable orbit
    lo, hi = meta["stability_limits"]["up"]["bracket"]
    up = sorted((float(r["slope_deg"]), float(r["spectral_radius"])) for r in rows
                if float(r["slope_deg"]) >= 10.0)
    last_stable = max(s for s, rad in up if rad < 1.0)
    first_unstable = min(s for s, rad in up if rad > 1.0)
    assert last_stable <= lo < hi <= first_unstable and hi - lo <= 0.01
    # downhill: no limit located (an unfinished continuation)
    assert meta["stability_limits"]["down"]["bracket"] is None
    # the feasibility boundary: min z_B changes sign across it
    fb = meta["feasibility_boundaries"][0]
    z = sorted((float(r["slope_deg"]), float(r["min_ankle_height_m"])) for r in sweep)
    below = max(v for v in z if v[0] < fb)
    above = min(v for v in z if v[0] > fb)
    assert below[1] < 0.0 < above[1]


def test_slope_figure_wants_a_slope_sweep(tmp_path):
    from hopleg_pin.plots import PlotError
    from hopleg_pin.plots.fig_beyond import fig_slope, limit_bracket
    with pytest.raises(PlotError, match="ground.slope_deg"):
        fig_slope(tmp_path, load_sweep(STUDIES / "kv_sweep_case_A"))
    assert limit_bracket(dict(status="stability lost between 10.750 and 10.758 deg")) == \
        (10.75, 10.758)
    assert limit_bracket(dict(limit=[-3.5, -3.49])) == (-3.5, -3.49)
    assert limit_bracket(dict(status="bound reached")) is None


def test_slip_figure_from_docs_studies(tmp_path):
    from hopleg_pin.plots.fig_beyond import no_slip_mu
    files = make_figure("slip", tmp_path, source=STUDIES, svg=False)
    rows, meta = _check_files(files, {"case", "kind", "mu", "status", "hops",
                                      "mean_velocity_m_per_s", "slip_time_s", "events"})
    stored = json.loads((STUDIES / "slip_cases.json").read_text())
    assert set(meta["cases"]) == {"A", "B", "C"}
    for c, m in meta["cases"].items():
        nd = stored[c]["needed"]
        assert m["no_slip_mu"] == pytest.approx(max(nd["impulse_ratio"],
                                                    nd["stance_force_ratio_max"]))
        assert no_slip_mu(nd) == m["no_slip_mu"]
        runs = [r for r in rows if r["case"] == c and r["kind"] == "run"]
        assert len(runs) == len(stored[c]["below"])
        for r in runs:
            if r["status"] != "completed":
                continue
            # every completed run slides in each stance (the cone is left before lift-off,
            # F_t stays finite as F_n -> 0); below the no-slip mu for longer than above it
            assert float(r["slip_time_s"]) > 0.0
        above = [float(r["slip_time_s"]) for r in runs if r["status"] == "completed"
                 and float(r["mu"]) >= m["no_slip_mu"]]
        below = [float(r["slip_time_s"]) for r in runs if r["status"] == "completed"
                 and float(r["mu"]) < 0.5 * m["no_slip_mu"]]
        if above and below:
            assert max(above) < min(below)


def test_heel_figure_from_docs_studies(tmp_path):
    files = make_figure("heel", tmp_path, source=STUDIES, svg=False)
    rows, meta = _check_files(files, {"case", "model", "stable", "spectral_radius",
                                      "cmske_ratio", "flight_fraction",
                                      "mean_velocity_m_per_s", "min_ankle_height_m"})
    assert sorted((r["case"], r["model"]) for r in rows) == sorted(
        (c, m) for c in "ABC" for m in ("toe only", "toe + heel"))
    for r in rows:
        assert int(r["stable"]) == (float(r["spectral_radius"]) < 1.0)
        if r["model"] == "toe + heel":
            # the heel holds the ankle on the ground: min z_B >= 0 by construction
            assert float(r["min_ankle_height_m"]) > -1e-9
            assert int(r["heel_impacts_per_hop"]) >= 1
        else:
            assert float(r["min_ankle_height_m"]) < 0.0 and int(r["heel_impacts_per_hop"]) == 0
    # the heel takes case A's stability (reported, not hidden)
    a = meta["cases"]["A"]
    assert a["toe_only"]["stable"] and not a["toe_heel"]["stable"]
    assert a["toe_heel"]["spectral_radius"] > 1.5

# ------------------------------------------------------------------ tune runs
TUNING = ROOT / "docs" / "tuning"


def test_tune_history_from_a_shipped_run(tmp_path):
    """The cost history of docs/tuning/cmske_ratio_A.json: T_c/T in %, the best feasible so
    far never rises, and it ends on the run's best."""
    from hopleg_pin.plots.fig_tune import load_tune, tune_history
    f = tune_history(tmp_path, load_tune(TUNING / "cmske_ratio_A.json"))
    rows, meta = _check_files(f, {"evaluation", "cost", "drawn_value", "best_feasible_drawn"})
    result = json.loads((TUNING / "cmske_ratio_A.json").read_text())
    assert [int(r["evaluation"]) for r in rows] == list(range(1, len(result["history"]) + 1))
    best = [float(r["best_feasible_drawn"]) for r in rows if r["best_feasible_drawn"]]
    assert all(b <= a + 1e-12 for a, b in zip(best, best[1:]))
    assert best[-1] == pytest.approx(100 * result["best"]["cost"], rel=1e-8)
    assert float(rows[0]["drawn_value"]) == pytest.approx(100 * result["baseline"]["cost"],
                                                          rel=1e-8)
    assert meta["cost"] == "cmske_ratio=1" and "%" in meta["axes"][0]["y"]


def test_tune_pareto_from_the_shipped_scan(tmp_path):
    """The shipped front: at least 15 stable orbits, none dominated by another evaluation
    of the scan that meets its constraints."""
    from hopleg_pin.plots.fig_tune import load_tune, tune_pareto
    f = tune_pareto(tmp_path, load_tune(TUNING / "pareto_result.json"))
    rows, meta = _check_files(f, {"kind", "x_drawn", "y_drawn", "spectral_radius"})
    front = [r for r in rows if r["kind"] == "front"]
    cloud = [r for r in rows if r["kind"] == "evaluated" and r["feasible"] == "1"]
    assert len(front) >= 15 and meta["stable_points"] == len(front)
    assert all(float(r["spectral_radius"]) < 0.95 for r in front)
    assert cloud
    for p in front:     # speed maximised (x), T_c/T minimised (y)
        x, y = float(p["x_drawn"]), float(p["y_drawn"])
        assert not any(float(q["x_drawn"]) >= x + 1e-12 and float(q["y_drawn"]) <= y - 1e-12
                       for q in cloud)


def test_tune_figures_need_a_tune_run(tmp_path, capsys):
    from hopleg_pin.cli import main
    for argv, word in ((["tune_history"], "needs --from"),
                       (["tune_history", "--from", str(TUNING / "pareto_result.json")],
                        "no single cost history"),
                       (["tune_pareto", "--from", str(TUNING / "cmske_ratio_A.json")],
                        "not a Pareto scan"),
                       (["tune_pareto", "--from", str(tmp_path)], "no result.json")):
        assert main(["plot", *argv, "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and word in err, err


def test_limits_a_few_thousandths_apart_share_one_label():
    """Fig. 7's labels: A's period doubling, event change and fold at K_v 0.8954-0.8977
    printed over each other; limits closer than 3 % of the axis share one label."""
    from hopleg_pin.plots.fig_sweeps import limit_label, limit_label_groups
    from hopleg_pin.plots.studies import Limit
    lims = [Limit(0.8977259, "fold", "bracketed"), Limit(0.7732635, "period_doubling", "located"),
            Limit(0.8954223, "period_doubling", "located"),
            Limit(0.8954573, "event_change", "located"), Limit(0.9791722, "period_doubling", "located"),
            Limit(-0.903, "radius_1", "interpolated")]
    groups = limit_label_groups(lims, span=2.4)
    assert [[q.value for q in g] for g in groups] == [
        [-0.903], [0.7732635], [0.8954223, 0.8954573, 0.8977259], [0.9791722]]
    assert [limit_label(q) for q in groups[2]] == ["0.895 PD", "0.895 event change", "0.898 fold"]
    assert limit_label(groups[0][0]) == "-0.903"        # interpolated: the value only
    assert len(limit_label_groups(lims, span=0.001)) == len(lims)  # a zoomed axis: one each
