"""What the commands print says what it means: feasibility beside stability (one rule), one
unit per quantity across commands, enum values as words, located values where a sweep shows
a stability change, a quiet end on a closed pipe, a sweep of a range that does not hold the
case's value (walked into from the case along its branch), and the small things (Fig. 7's
legend, help strings, the wheel warning)."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hopleg_pin.leg.feasibility import feasibility_text, is_feasible
from hopleg_pin.studies.sweep import INDICATORS, SweepPoint, SweepResult

ROOT = Path(__file__).resolve().parent.parent
STUDIES = ROOT / "docs" / "studies"


def hopleg(*args, **kw):
    return subprocess.run([sys.executable, "-m", "hopleg_pin.cli", *args], capture_output=True,
                          text=True, timeout=900, **kw)


def _row_value(text: str, label: str) -> tuple[float, str]:
    """(value, unit) of the row ``label`` of the orbit's human table."""
    m = re.search(rf"^  {re.escape(label)}\s+(\S+) ?(\S*)$", text, re.M)
    assert m, f"no row {label!r} in:\n{text}"
    return float(m.group(1)), m.group(2)


# ------------------------------------------------------------------ the feasibility rule
def test_the_feasibility_rule_and_its_wording():
    assert is_feasible(0.012) and not is_feasible(0.0) and not is_feasible(-0.028)
    assert not is_feasible(math.nan)
    assert feasibility_text(-0.028334) == ("no: the ankle dips 2.8 cm below the ground "
                                           "(min z_B = -0.0283 m)")
    assert feasibility_text(0.0123) == ("yes: the ankle stays 1.2 cm above the ground "
                                        "(min z_B = 0.0123 m)")
    # a sub-millimetre dip does not read as "0.0 cm"
    assert "dips 0.04 cm below" in feasibility_text(-0.0004)
    assert feasibility_text(0.0).startswith("no: the ankle touches the ground")


@pytest.fixture(scope="module")
def orbit_a():
    """Case A's orbit as ``hopleg orbit`` prints it: (JSON, human text)."""
    j = hopleg("orbit", "--case", "A", "--json")
    h = hopleg("orbit", "--case", "A")
    assert j.returncode == 0 and h.returncode == 0, j.stderr + h.stderr
    return json.loads(j.stdout), h.stdout


def test_orbit_prints_feasibility_beside_stability_with_thresholds(orbit_a):
    d, text = orbit_a
    assert isinstance(d["feasible"], bool) and isinstance(d["stable"], bool)
    assert d["feasible"] is is_feasible(d["min_ankle_height"])
    lines = text.splitlines()
    (i,) = [k for k, line in enumerate(lines) if line.startswith("stable: ")]
    verdict = "yes" if d["stable"] else "no"
    relation = "<" if d["stable"] else ">="
    assert lines[i] == (f"stable: {verdict}: "
                        + ("all nontrivial multipliers inside the unit circle" if d["stable"]
                           else "a nontrivial multiplier on or outside the unit circle")
                        + f" (spectral radius {d['spectral_radius']:.6f} {relation} 1)")
    # the next line: the feasibility, with the depth of A's dip read from the JSON
    z = d["min_ankle_height"]
    assert lines[i + 1] == f"feasible: {feasibility_text(z)}"
    assert lines[i + 1].startswith("feasible: no: the ankle dips") == (z < 0)
    assert f"{100 * abs(z):.1f} cm" in lines[i + 1]


# ------------------------------------------------------------------ one unit per quantity
@pytest.mark.slow
def test_one_unit_per_quantity_across_orbit_simulate_and_sweep(orbit_a):
    """Case A's orbit seen by orbit, simulate (its first hop) and sweep (its start point):
    the same T_c/T (a fraction in every JSON, % in every table), the same z_B (metres
    everywhere), ``stable`` and ``feasible`` booleans in every JSON."""
    o, o_text = orbit_a
    s = hopleg("simulate", "--case", "A", "--hops", "1", "--json")
    s_text = hopleg("simulate", "--case", "A", "--hops", "1").stdout
    w = hopleg("sweep", "--case", "A", "--param", "control.Kv", "--from", "0.4", "--to",
               "0.42", "--step", "0.02", "--json", "--workers", "1")
    w_text = hopleg("sweep", "--case", "A", "--param", "control.Kv", "--from", "0.4", "--to",
                    "0.42", "--step", "0.02", "--workers", "1").stdout
    assert s.returncode == 0 and w.returncode == 0, s.stderr + w.stderr
    hop = json.loads(s.stdout)["hops"][0]
    sweep = json.loads(w.stdout)
    (pt,) = [p for p in sweep["points"] if p["direction"] == 0]
    for key in ("cmske_ratio", "min_ankle_height", "flight_fraction"):
        assert hop[key] == pytest.approx(o[key], rel=1e-6, abs=1e-9), key
        assert pt[key] == pytest.approx(o[key], rel=1e-6, abs=1e-9), key
    assert 0 < o["cmske_ratio"] < 1             # a fraction, not a percentage
    for d in (o, pt):
        assert isinstance(d["stable"], bool) and isinstance(d["feasible"], bool)
    assert all(isinstance(p["stable"], bool) for p in sweep["points"])
    assert isinstance(hop["feasible"], bool) and isinstance(json.loads(s.stdout)["feasible"],
                                                            bool)
    assert pt["feasible"] is o["feasible"] is hop["feasible"]

    # the tables: T_c/T in % and z_B in m in all three
    ratio, unit = _row_value(o_text, "T_c / T")
    assert unit == "%" and ratio == pytest.approx(100 * o["cmske_ratio"], rel=1e-4)
    zb, unit = _row_value(o_text, "min ankle height z_B")
    assert unit == "m" and zb == pytest.approx(o["min_ankle_height"], rel=1e-4)

    def table_cell(text: str, header: str, first_col: str) -> float:
        lines = text.splitlines()
        (k,) = [i for i, line in enumerate(lines) if header in line.split()]
        col = lines[k].split().index(header)
        (row,) = [line.split() for line in lines[k + 1:] if line.split()[:1] == [first_col]]
        return float(row[col])

    assert table_cell(s_text, "Tc/T[%]", "0") == pytest.approx(100 * o["cmske_ratio"],
                                                               abs=0.006)
    assert table_cell(s_text, "zBmin[m]", "0") == pytest.approx(o["min_ankle_height"],
                                                                abs=6e-4)
    assert table_cell(w_text, "Tc/T(%)", "0.4") == pytest.approx(100 * o["cmske_ratio"],
                                                                 abs=0.006)
    assert table_cell(w_text, "zB_min(m)", "0.4") == pytest.approx(o["min_ankle_height"],
                                                                   abs=6e-5)
    assert "(cm)" not in w_text and "zB_min(cm)" not in w_text
    # enum values as words
    for text in (o_text, s_text, w_text, s.stdout, w.stdout, s.stderr, w.stderr):
        assert not re.search(r"[A-Z][a-zA-Z]*Status\.", text), text


def test_enum_keys_become_words_in_json():
    from hopleg_pin.analysis import ArclengthStatus, ShootingStatus
    from hopleg_pin.jsonable import jsonable
    d = json.loads(json.dumps(jsonable({ShootingStatus.CONVERGED: ArclengthStatus.COMPLETED,
                                        "s": [ShootingStatus.CONVERGED]})))
    assert d == {"converged": "completed", "s": ["converged"]}


# ------------------------------------------------------------------ located, not interpolated
def _pt(value, stable, radius, zb=-0.01, direction=1):
    ind = {k: 0.0 for k in INDICATORS}
    ind["min_ankle_height"] = zb
    return SweepPoint(value, direction, stable, radius, ind, tuple(0.0 for _ in range(12)))


def test_a_stability_change_shows_the_located_value():
    """One event, one number: where the walker located the period doubling between two
    orbits, the summary and the table give its value; only a change with no bifurcation
    located between its two orbits keeps the interpolated one, labelled as such."""
    from hopleg_pin.cli.sweep import _print_table
    pts = (_pt(0.75, True, 0.95, direction=0), _pt(0.78, False, 1.05),
           _pt(0.80, False, 1.10, zb=0.01), _pt(0.82, True, 0.90, zb=0.02))
    pd = dict(value=0.7732635, type="period_doubling", bracket=[0.75, 0.78], located=True,
              direction="up")
    fold = dict(value=0.811, type="fold", bracket=[0.8, 0.82], located=False, direction="up")
    res = SweepResult("control.Kv", 0.75, pts, {"up": "reached 0.82"},
                      bifurcations=(pd, fold))
    ch = res.summary()["stability_changes"]
    assert [(c["value"], c["how"]) for c in ch] == [(0.7732635, "located"), (0.811, "bracketed")]
    assert res.summary()["feasible_ranges"] == [[0.8, 0.82]]

    lonely = SweepResult("control.Kv", 0.75, pts[:2], {})
    (c,) = lonely.summary()["stability_changes"]
    assert c["how"] == "linear interpolation between neighbouring orbits"
    assert c["value"] == pytest.approx(0.765)          # radius 0.95 -> 1.05 over 0.75 -> 0.78

    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        _print_table(res)
    text = buf.getvalue()
    assert "period_doubling at 0.7732635 (located)" in text
    assert "0.765" not in text and "stability boundaries" not in text
    assert "fold between 0.8 and 0.82 (bracketed" in text
    assert "feasible (min z_B > 0" in text and "in [0.8, 0.82]" in text
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        _print_table(lonely)
    assert "radius = 1 at 0.76500 (linear interpolation between neighbouring orbits" \
        in buf.getvalue()


# ------------------------------------------------------------------ a closed pipe
def test_a_closed_stdout_pipe_ends_the_command_quietly():
    """The reader goes away before the command writes (``... | head`` that has had
    enough): no traceback, exit status 141 (128 + SIGPIPE, as a Unix tool gets)."""
    proc = subprocess.Popen([sys.executable, "-m", "hopleg_pin.cli", "orbit", "--case", "C",
                             "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=600) == 141, err
    assert "Traceback" not in err and "BrokenPipe" not in err and "Exception ignored" not in err


def test_head_on_the_human_output_reads_its_lines_without_a_traceback():
    r = subprocess.run(f"{sys.executable} -m hopleg_pin.cli orbit --case C | head -n 3; "
                       f"echo \"status=${{PIPESTATUS[0]}}\" >&2", shell=True,
                       executable="/bin/bash", capture_output=True, text=True, timeout=600)
    assert len(r.stdout.splitlines()) == 3
    assert "Traceback" not in r.stderr and "BrokenPipe" not in r.stderr
    assert re.search(r"status=(0|141)$", r.stderr.strip())


# ------------------------------------------------------------------ the walk into a range
@pytest.mark.slow
def test_sweep_of_a_range_beyond_the_case_walks_its_branch_into_it(tmp_path):
    """`sweep --case A --from 0.7 --to 0.72`: A's K_v = 0.4 lies outside. The sweep walks
    A's branch to 0.7 first (said on stderr), reports only the range's orbits, and they are
    A's family's: those the stored Fig. 7 sweep from A found at the same K_v."""
    args = ("sweep", "--case", "A", "--param", "control.Kv", "--from", "0.7", "--to", "0.72",
            "--step", "0.01", "--workers", "1", "--out", str(tmp_path / "s"))
    r = hopleg(*args, "--json")
    assert r.returncode == 0, r.stderr
    assert ("sweep: the case's control.Kv = 0.4 is outside [0.7, 0.72]: walking from it to "
            "0.7 first") in r.stderr
    d = json.loads(r.stdout)
    assert d["walk_in"]["start"] == 0.4 and d["walk_in"]["end"] == 0.7
    assert d["walk_in"]["orbits"] > 0
    values = [p["value"] for p in d["points"]]
    assert all(0.7 - 1e-12 <= v <= 0.72 + 1e-12 for v in values)
    assert {round(v, 9) for v in values if p_is_grid(d, v)} == {0.7, 0.71, 0.72}
    with (STUDIES / "kv_sweep_case_A.csv").open(newline="") as fh:
        family = [row for row in csv.DictReader(fh) if abs(float(row["value"]) - 0.7) < 1e-9]
    assert family, "the stored sweep has no orbit at K_v = 0.7"
    (at07,) = [p for p in d["points"] if abs(p["value"] - 0.7) < 1e-12]
    assert at07["mean_velocity"] == pytest.approx(float(family[0]["mean_velocity"]), abs=1e-6)
    assert at07["spectral_radius"] == pytest.approx(float(family[0]["spectral_radius"]),
                                                    abs=1e-6)
    # rerun into the same directory: the walk is not made again
    again = hopleg(*args)
    assert again.returncode == 0, again.stderr
    assert "was made before" in again.stderr and "walked in: from control.Kv = 0.4 to 0.7" \
        in again.stdout


def p_is_grid(d: dict, v: float) -> bool:
    return any(p["value"] == v and p["kind"] == "grid" for p in d["points"])


def test_a_recorded_walk_in_is_reused_and_a_failed_walk_names_where_it_stopped(tmp_path,
                                                                               monkeypatch):
    from hopleg_pin import load_params
    from hopleg_pin.analysis import ArclengthResult, ArclengthStatus
    from hopleg_pin.errors import InputError
    from hopleg_pin.studies import walk_in
    from hopleg_pin.leg.cache import params_digest

    p = load_params().case("A")
    x = tuple(float(i) for i in range(12))
    (tmp_path / walk_in.RECORD).write_text(json.dumps(dict(
        path="control.Kv", start=0.4, end=0.7, touchdown_state=list(x), orbits=30,
        params_digest=params_digest(p))))

    def no_walk(*a, **k):
        raise AssertionError("walked again")
    monkeypatch.setattr(walk_in, "walk_to", no_walk)
    said = []
    q, state, w = walk_in.walk_into_range(p, "control.Kv", 0.7, 0.8, 0.01, np.zeros(12),
                                          who="the case's", command="sweep", out=tmp_path,
                                          progress=said.append)
    assert state == x and q.control.Kv == 0.7 and w.orbits == 30
    assert any("was made before" in m for m in said)
    # inside the range: nothing walked, nothing changed
    q, state, w = walk_in.walk_into_range(p, "control.Kv", 0.3, 0.8, 0.01, x,
                                          who="the case's", command="sweep")
    assert q is p and state == x and w is None

    # a branch that turns back before the range: the error says where the walk stopped
    monkeypatch.undo()

    class Solved:
        converged, u = True, np.zeros(10)

    monkeypatch.setattr(walk_in.OrbitBranch, "solve", lambda self, u, v: Solved())

    def folded(*a, **k):
        from hopleg_pin.analysis import ArclengthPoint, PointKind
        return ArclengthResult(ArclengthStatus.LEFT_RANGE,
                               (ArclengthPoint(0.55, np.zeros(10), PointKind.EXTRA, None),),
                               "turned back")
    monkeypatch.setattr(walk_in, "pseudo_arclength", folded)
    with pytest.raises(InputError, match=r"does not reach 0\.7: the walk stopped at 0\.55 "
                                         r"\(left_range: turned back\)"):
        walk_in.walk_to(p, "control.Kv", 0.7, np.zeros(12), 0.01)


# ------------------------------------------------------------------ small things
def test_fig7_draws_located_bracketed_and_interpolated_limits_in_distinct_styles(tmp_path,
                                                                                monkeypatch):
    pytest.importorskip("matplotlib")
    from hopleg_pin.plots import fig_sweeps
    from hopleg_pin.plots.studies import Limit, load_sweep
    s = load_sweep(STUDIES / "kv_sweep_case_A")
    extra = Limit(0.5, "radius = 1", "interpolated")
    s = dataclasses.replace(s, limits=(*s.limits, extra))
    assert {lim.origin for lim in s.limits} >= {"located", "bracketed", "interpolated"}
    seen = {}
    monkeypatch.setattr(fig_sweeps, "write_figure", lambda fig, *a, **k: seen.update(fig=fig))
    fig_sweeps.fig7(tmp_path, s, svg=False)
    ax = seen["fig"].axes[0]
    styles = {label: h.get_linestyle() for h, label in zip(*ax.get_legend_handles_labels())}
    by = {o: styles[f"stability limits ({o})"] for o in ("located", "bracketed")}
    by["interpolated"] = styles["stability limits (radius = 1, interpolated)"]
    assert len(set(by.values())) == 3, by


def test_no_issue_numbers_in_help_strings():
    from hopleg_pin.cli import build_parser
    ap = build_parser()
    texts = [ap.format_help()]
    sub = next(a for a in ap._actions if a.__class__.__name__ == "_SubParsersAction")
    texts += [sp.format_help() for sp in sub.choices.values()]
    texts += [a.help or "" for a in sub._choices_actions]
    for t in texts:
        assert not re.search(r"\bissues?\b", t, re.I), t


def test_a_wheel_that_turns_more_than_once_in_a_hop_is_warned_about():
    """From rest, A's wheel turns more than once in the first hop: the sensible-range
    warnings say so, naming the hop and its angle range; on the orbit they do not."""
    from hopleg_pin import simulate
    from hopleg_pin.api import ImplausibleRunWarning, implausible
    with pytest.warns(ImplausibleRunWarning, match="wheel angle range"):
        rest = simulate(case="A", hops=1, start="rest")
    h = rest.hops[0]
    deg = math.degrees(h.theta_r_max - h.theta_r_min)
    assert deg > 360, "the standing start of A no longer spins the wheel: choose another run"
    (msg,) = [m for m in implausible(rest) if m.startswith("wheel angle range")]
    assert f"= {deg:.4g} deg at hop 0" in msg and "up to one turn = 360 deg" in msg
    orbit = simulate(case="A", hops=1)
    assert not [m for m in implausible(orbit) if m.startswith("wheel angle range")]
