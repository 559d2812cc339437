"""``hopleg paper-check --json`` under the default reading: today's passes stay passes.

The claims listed in PASSING pass today (docs/paper-comparison.md, "Paper-agreement score");
a change that makes one of them fail fails this test. The others may fail (they are the
known differences from the paper) but must still be reported. The run reuses the cached
orbits of A, B and C and continues B in E0 (a handful of orbits).
"""

from __future__ import annotations

import json

import pytest

from hopleg_pin.cli import main
from hopleg_pin.studies.paper_check import CLAIMS

pytestmark = pytest.mark.slow

#: the claims that pass under the default reading today
PASSING = (
    "standing_energy", "stable_A", "stable_B", "stable_C", "trivial_multipliers",
    "direction_A", "direction_B", "direction_C", "v_linear_in_Kv", "tilt_A", "tilt_B",
    "tilt_C", "impact_no_wheel_jump", "wheel_range_B_PLACEHOLDER",
)


@pytest.fixture(scope="module")
def score_json():
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["paper-check", "--json"])
    assert code == 0
    return json.loads(buf.getvalue())


def test_interface(score_json):
    s = score_json
    assert set(s) >= {"claims", "passed_count", "total"}
    assert s["total"] == len(s["claims"]) == len(CLAIMS)
    for c in s["claims"]:
        assert set(c) >= {"id", "claim", "paper", "ours", "passed"}
        assert isinstance(c["passed"], bool)
    assert s["passed_count"] == sum(c["passed"] for c in s["claims"])
    assert [c["id"] for c in s["claims"]] == [c.id for c in CLAIMS]


def test_todays_passes_stay_passes(score_json):
    by_id = {c["id"]: c for c in score_json["claims"]}
    assert set(PASSING) <= set(by_id), set(PASSING) - set(by_id)
    regressed = {i: by_id[i]["ours"] for i in PASSING if not by_id[i]["passed"]}
    assert not regressed, regressed


def test_every_claim_measured(score_json):
    """The default reading has all its orbits: no claim is left unmeasured."""
    assert all(c["status"] != "not measured" for c in score_json["claims"]), \
        [c["id"] for c in score_json["claims"] if c["status"] == "not measured"]
