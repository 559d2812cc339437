"""``hopleg paper-check --json`` under the default reading: today's passes stay passes.

The claims listed in PASSING pass today (docs/paper-comparison.md, "Paper-agreement score");
a change that makes one of them fail fails this test. The others may fail (they are the
known differences from the paper) but must still be reported. The run reuses the cached
orbits of A, B and C and continues B in E0 (a handful of orbits).
"""

from __future__ import annotations

import json

import pytest

from hopleg_pin import load_params
from hopleg_pin.cli import main
from hopleg_pin.studies.paper_check import (CLAIMS, CaseEvidence, ClaimStatus, Evidence,
                                            score)

#: the claims that pass under the default reading today
PASSING = (
    "standing_energy", "stable_A", "stable_B", "stable_C", "trivial_multipliers",
    "direction_A", "direction_B", "direction_C", "v_linear_in_Kv", "tilt_A", "tilt_B",
    "tilt_C", "impact_no_wheel_jump", "cmske_A", "cmske_B", "cmske_C", "cmske_overstriding",
    "narrowing_near_Us", "apex_linear_in_E0",
)
#: the known differences (fail today; listed so that a new claim is placed in one or the
#: other on purpose)
FAILING = (
    "flight_fraction_A", "flight_fraction_B", "wheel_range_A", "wheel_range_B", "feasible_A",
    "feasible_B", "stable_below_Us",
)


def _empty_evidence(us: float) -> Evidence:
    return Evidence(load_params(), {c: CaseEvidence(c, None, "not found") for c in "ABC"},
                    us, None, None, None)


@pytest.mark.parametrize("us, passed", [(490.44, True), (490.50, False)])
def test_missing_orbits_are_not_measured_and_do_not_pass(us, passed):
    """Without orbits every orbit claim is 'not measured' (never passed); the one claim
    that needs no orbit is still judged by its rule."""
    sc = score(_empty_evidence(us))
    by_id = {c.id: c for c in sc.claims}
    assert by_id["standing_energy"].passed is passed
    others = [c for c in sc.claims if c.id != "standing_energy"]
    assert all(c.status is ClaimStatus.NOT_MEASURED and not c.passed for c in others)
    assert sc.passed_count == int(passed) and sc.total == len(CLAIMS)


def test_claim_ids_unique():
    ids = [c.id for c in CLAIMS]
    assert len(ids) == len(set(ids))


def test_bad_set_is_a_one_line_error(capsys):
    assert main(["paper-check", "--set", "control.Kv=9"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "control.Kv" in err[0]


@pytest.fixture(scope="module")
def score_json():
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["paper-check", "--json"])
    assert code == 0
    return json.loads(buf.getvalue())


@pytest.mark.slow
def test_interface(score_json):
    s = score_json
    assert set(s) >= {"claims", "passed_count", "total"}
    assert s["total"] == len(s["claims"]) == len(CLAIMS)
    for c in s["claims"]:
        assert set(c) >= {"id", "claim", "paper", "ours", "passed"}
        assert isinstance(c["passed"], bool)
    assert s["passed_count"] == sum(c["passed"] for c in s["claims"])
    assert [c["id"] for c in s["claims"]] == [c.id for c in CLAIMS]


@pytest.mark.slow
def test_todays_passes_stay_passes(score_json):
    by_id = {c["id"]: c for c in score_json["claims"]}
    assert set(PASSING) <= set(by_id), set(PASSING) - set(by_id)
    regressed = {i: by_id[i]["ours"] for i in PASSING if not by_id[i]["passed"]}
    assert not regressed, regressed


def test_every_claim_is_listed():
    assert sorted(PASSING + FAILING) == sorted(c.id for c in CLAIMS)


@pytest.mark.slow
def test_every_claim_measured(score_json):
    """The default reading has all its orbits: no claim is left unmeasured."""
    assert all(c["status"] != "not measured" for c in score_json["claims"]), \
        [c["id"] for c in score_json["claims"] if c["status"] == "not measured"]
