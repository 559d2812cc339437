"""The continuation walker and the location of bifurcations on toy maps with known answers
(independent of the leg): fixed points of a map g(x, p) are zeros of F = g(x) - x, their
multipliers the eigenvalues of dg/dx."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hopleg_pin.analysis import (ArclengthStatus, BifurcationType, BranchPoint, BranchSolver,
                                 CorrectorStatus, PointInfo, PointKind, SimulationFailed,
                                 locate_bifurcations, pseudo_arclength)


def _walk_map(g, Dg, u0, p0, **kw):
    """Walk the fixed points of the map, then locate the bifurcations along the branch."""
    def F(u, p):
        return g(u, p) - u, Dg(u, p) - np.eye(len(u))

    def hook(u, p):
        return PointInfo(tuple(np.linalg.eigvals(Dg(u, p))))

    res = pseudo_arclength(F, np.asarray(u0, dtype=float), p0, hook=hook, **kw)
    solver = BranchSolver(F, hook=hook, p_scale=kw.get("p_scale", 1.0))
    return res, locate_bifurcations([BranchPoint.of(q) for q in res.points], solver)


def test_fold_of_x_squared_equals_p_is_passed_located_and_classified():
    """x -> x + p - x^2: fixed points x = +-sqrt(p), multiplier 1 - 2x; the branch folds at
    p = 0 where the multiplier goes through +1 (stable x > 0 to unstable x < 0)."""
    res, bifs = _walk_map(lambda u, p: u + p - u ** 2, lambda u, p: np.array([[1 - 2 * u[0]]]),
                          [1.0], 1.0, direction=-1, bounds=(-0.5, 1.0),
                          targets=np.arange(-0.45, 1.0, 0.25), ds=0.1, ds_max=0.3)
    # the walk went down the upper half, through the fold, back up the lower half
    assert res.status is ArclengthStatus.LEFT_RANGE, res.message
    assert len(res.folds) == 1
    assert res.points[-1].u[0] < -0.85           # p = 0.8 on the lower half
    for q in res.points:
        assert abs(q.p - q.u[0] ** 2) < 1e-9
    grid = [q for q in res.points if q.kind is PointKind.TARGET]
    assert sorted(round(q.p, 12) for q in grid) == [0.05, 0.05, 0.3, 0.3, 0.55, 0.55, 0.8, 0.8]
    types = sorted(b.type.value for b in bifs)
    assert types == ["branch_fold", "fold"]
    for b in bifs:
        assert b.located and abs(b.value) < 1e-6
    fold = next(b for b in bifs if b.type is BifurcationType.FOLD)
    assert abs(fold.multipliers[0] - 1.0) < 1e-3          # |1 - 2x| with x ~ sqrt(1e-6)
    assert fold.to_dict()["type"] == "fold" and len(fold.to_dict()["multipliers"]) == 1


def test_period_doubling_of_the_logistic_map_at_r_3():
    """x -> r x (1 - x): x* = 1 - 1/r, multiplier 2 - r, through -1 at r = 3."""
    res, bifs = _walk_map(lambda u, r: r * u * (1 - u),
                          lambda u, r: np.array([[r * (1 - 2 * u[0])]]),
                          [1 - 1 / 2.55], 2.55, direction=1, bounds=(2.55, 3.5),
                          targets=np.arange(2.55, 3.5, 0.1), ds=0.1, ds_max=0.3)
    assert res.status is ArclengthStatus.COMPLETED
    (b,) = bifs
    assert b.type is BifurcationType.PERIOD_DOUBLING and b.located
    assert abs(b.value - 3.0) < 1e-6
    assert abs(b.multipliers[0] + 1.0) < 1e-6
    assert b.bracket[0] < 3.0 < b.bracket[1]               # between grid points, not on one


def test_neimark_sacker_of_the_delayed_logistic_map_at_r_2():
    """x_{n+1} = r x_n (1 - x_{n-1}) as (x, y) -> (r x (1 - y), x): x* = y* = 1 - 1/r,
    Jacobian [[1, -(r - 1)], [1, 0]], characteristic polynomial l^2 - l + (r - 1): a complex
    pair of modulus sqrt(r - 1), on the unit circle at r = 2 with l = (1 +- i sqrt 3)/2, so
    cos(theta) = 1/2 (theta = 60 degrees)."""
    def g(u, r):
        return np.array([r * u[0] * (1 - u[1]), u[0]])

    def Dg(u, r):
        return np.array([[r * (1 - u[1]), -r * u[0]], [1.0, 0.0]])

    res, bifs = _walk_map(g, Dg, [1 - 1 / 1.55] * 2, 1.55, direction=1, bounds=(1.55, 2.5),
                          targets=np.arange(1.55, 2.5, 0.1), ds=0.1, ds_max=0.3)
    assert res.status is ArclengthStatus.COMPLETED
    (b,) = bifs
    assert b.type is BifurcationType.NEIMARK_SACKER and b.located
    assert abs(b.value - 2.0) < 1e-6
    assert abs(math.cos(b.angle) - 0.5) < 1e-6
    assert sorted(round(z.imag, 6) for z in b.multipliers) == pytest.approx(
        [-math.sqrt(3) / 2, math.sqrt(3) / 2], abs=1e-6)
    d = b.to_dict()
    assert d["type"] == "neimark_sacker" and abs(d["angle_deg"] - 60.0) < 1e-4


def test_walker_passes_the_two_folds_of_an_s_shaped_branch():
    """x^3 - 3x - p = 0 from x = -2 (p = -2): folds at p = 2 (x = -1) and p = -2 (x = 1);
    natural continuation in p would stop (or jump) at the first."""
    def F(u, p):
        return np.array([u[0] ** 3 - 3 * u[0] - p]), np.array([[3 * u[0] ** 2 - 3]])

    res = pseudo_arclength(F, [-2.0], -2.0, p_end=3.0, bounds=(-3.0, 3.0), ds=0.2,
                           ds_max=0.5)
    assert res.status is ArclengthStatus.COMPLETED, res.message
    assert len(res.folds) == 2
    end = res.end
    assert end.p == 3.0 and end.u[0] > 2.0 and abs(end.u[0] ** 3 - 3 * end.u[0] - 3) < 1e-9
    f1, f2 = res.fold_values
    assert abs(f1 - 2.0) < 0.3 and abs(f2 + 2.0) < 0.3
    # the folds located on the branch (dp/ds = 0) to 1e-6
    bifs = locate_bifurcations(
        [BranchPoint(q.p, q.u, 0.0, (), float(q.tangent[-1])) for q in res.points],
        BranchSolver(F))
    assert sorted(round(b.value, 6) for b in bifs) == [-2.0, 2.0]
    assert all(b.type is BifurcationType.BRANCH_FOLD and b.located for b in bifs)


def test_corrector_gives_up_early_when_it_does_not_contract_and_the_step_is_halved():
    """F = atan(K (x - sin p)): Newton on atan diverges from |K e| > 1.39, so a long step's
    predictor (error ~ ds^2 / 2 curvature) makes the corrector grow its residual; it must give
    up after at most two steps (not 12) and retry shorter."""
    K = 2000.0

    def F(u, p):
        e = K * (u[0] - math.sin(p))
        return np.array([math.atan(e)]), np.array([[K / (1 + e * e)]])

    solver = BranchSolver(F)
    y_far = np.array([math.sin(1.0) + 0.01, 1.0])
    corr = solver.solve_at_p(y_far, 1.0)
    assert corr.status is CorrectorStatus.NOT_CONTRACTING and corr.iterations <= 2
    assert corr.evaluations <= 3
    res = pseudo_arclength(F, [0.0], 0.0, p_end=3.0, ds=0.5, ds_max=0.5, ds_min=1e-5,
                           max_steps=2000, tol=1e-12)
    assert res.status is ArclengthStatus.COMPLETED, res.message
    assert sum(q.failed_steps for q in res.points) > 0
    for q in res.points[1:]:
        assert abs(q.u[0] - math.sin(q.p)) < 1e-12
        # calls of F: the accepted corrector (iterations + 1), the tangent's F_p (one
        # forward difference) and at most max_corrector + 1 per given-up try
        assert q.evaluations <= q.iterations + 1 + 5 * q.failed_steps
        assert q.iterations <= 4


def test_tangent_by_fit_saves_the_dF_dp_calls_and_still_passes_the_folds():
    """The S-shaped branch x^3 - 3x - p = 0 again: with the tangent from the parabola through
    the last three walk points (far from the folds), the walk lands on the same points and
    folds, and dF/dp is taken only near the folds (where the corrector needs it)."""
    def F(u, p):
        return np.array([u[0] ** 3 - 3 * u[0] - p]), np.array([[3 * u[0] ** 2 - 3]])

    kw = dict(p_end=3.0, bounds=(-3.0, 3.0), ds=0.1, ds_max=0.2,
              targets=np.arange(-2.9, 3.0, 0.2))
    exact = pseudo_arclength(F, [-2.0], -2.0, **kw)
    fit = pseudo_arclength(F, [-2.0], -2.0, tangent_by_fit=True, **kw)
    assert exact.status is fit.status is ArclengthStatus.COMPLETED
    assert len(fit.folds) == 2
    grid = lambda r: [(round(q.p, 9), round(q.u[0], 7)) for q in r.points  # noqa: E731
                      if q.kind is PointKind.TARGET]
    assert grid(fit) == grid(exact)
    assert all(abs(q.u[0] ** 3 - 3 * q.u[0] - q.p) < 1e-9 for q in fit.points)
    n_fp = lambda r: sum(q.fp_evaluations for q in r.points)  # noqa: E731
    assert n_fp(fit) < 0.6 * n_fp(exact), (n_fp(fit), n_fp(exact))


@pytest.mark.parametrize("beyond", ["other_events", "no_orbit"])
def test_event_change_is_located_to_1e6_on_a_curved_branch(beyond):
    """Fixed points of x -> (x + sin p) / 2 (x = sin p, multiplier 1/2); the event signature
    changes where x crosses 0.6, i.e. at p* = asin(0.6). Beyond it the orbit either has
    other events (located to 1e-6 in p), or F fails wherever an iterate passes x = 0.6:
    then the last orbit solved, just before p* (the corrector's first iterate overshoots
    the solution by ~1e-5 there, so a solve that would land just below x = 0.6 fails).
    Either within a few tens of solves (a bisection on the chord, not 80 of them)."""
    p_star = math.asin(0.6)

    def F(u, p):
        if beyond == "no_orbit" and u[0] > 0.6 + 1e-3 * (p - p_star):
            raise SimulationFailed("no orbit")
        return (np.array([0.5 * (u[0] + math.sin(p)) - u[0]]), np.array([[-0.5]]))

    def hook(u, p):
        return PointInfo((0.5 + 0j,), ("a",) if u[0] < 0.6 else ("b",))

    a = BranchPoint(0.3, np.array([math.sin(0.3)]), 0.5, ("a",), 1.0, (0.5 + 0j,))
    b = BranchPoint(0.9, np.array([math.sin(0.9)]), 0.5, ("b",), 1.0, (0.5 + 0j,))
    solver = BranchSolver(F, hook=hook)
    (bif,) = locate_bifurcations([a, b], solver)
    assert bif.type is BifurcationType.EVENT_CHANGE and bif.located
    if beyond == "other_events":
        assert abs(bif.value - p_star) < 1e-6, bif.value - p_star
    else:
        assert 0.0 <= p_star - bif.value < 1e-5, bif.value - p_star
        assert math.sin(bif.value) < 0.6
    assert bif.evaluations < 120


@pytest.mark.parametrize("kind", ["grazing_pair", "switch_meets_liftoff", "switch_becomes_liftoff"])
def test_event_change_with_event_times_is_located_in_far_fewer_solves(kind):
    """The same branch x = sin p, its events changing where x crosses 0.6. With the events'
    times in the points' info the locator extrapolates the vanishing events' time gap to
    zero: a grazing pair (two switches at 0.5 -+ sqrt(0.6 - x), gap^2 linear), a switch
    at 0.5 - 0.7 (0.6 - x) meeting the lift-off at 0.5 (gap linear), or the same switch
    becoming the lift-off beyond (a merge of the two into 'liftoff@sw', gap linear).
    Located to 1e-6 like the bisection, in at most half its solves."""
    p_star = math.asin(0.6)

    def F(u, p):
        return (np.array([0.5 * (u[0] + math.sin(p)) - u[0]]), np.array([[-0.5]]))

    def info(u, with_times):
        x = u[0]
        if kind == "grazing_pair":
            if x < 0.6:
                sig, t = ("impact", "sw", "sw", "touchdown"), (0.0, 0.5 - math.sqrt(0.6 - x),
                                                              0.5 + math.sqrt(0.6 - x), 1.0)
            else:
                sig, t = ("impact", "touchdown"), (0.0, 1.0)
        elif x < 0.6:
            sig, t = ("impact", "sw", "liftoff", "touchdown"), (0.0, 0.5 - 0.7 * (0.6 - x),
                                                                0.5, 1.0)
        elif kind == "switch_becomes_liftoff":
            # beyond, the switch itself is the lift-off (a leg's knee switch that would make
            # the ground pull): one event under another name, a merge, gap linear
            sig, t = ("impact", "liftoff@sw", "touchdown"), (0.0, 0.5 - 0.3 * (x - 0.6), 1.0)
        else:
            sig, t = ("impact", "liftoff", "touchdown"), (0.0, 0.5, 1.0)
        return PointInfo((0.5 + 0j,), sig, times=t if with_times else ())

    found = {}
    for with_times in (False, True):
        def hook(u, p, w=with_times):
            return info(u, w)
        ia, ib = info(np.array([math.sin(0.3)]), with_times), \
            info(np.array([math.sin(0.9)]), with_times)
        a = BranchPoint(0.3, np.array([math.sin(0.3)]), 0.5, ia.signature, 1.0, (0.5 + 0j,),
                        ia.times)
        b = BranchPoint(0.9, np.array([math.sin(0.9)]), 0.5, ib.signature, 1.0, (0.5 + 0j,),
                        ib.times)
        (bif,) = locate_bifurcations([a, b], BranchSolver(F, hook=hook))
        assert bif.type is BifurcationType.EVENT_CHANGE and bif.located
        assert abs(bif.value - p_star) < 1e-6, (with_times, bif.value - p_star)
        found[with_times] = bif.evaluations
    assert found[True] <= 0.5 * found[False], found


def test_a_walk_that_crawls_between_two_targets_ends_after_max_extra_points():
    """The branch u = 1 / (0.55 - p) runs off to infinity before the target 0.6: without a
    limit the walk spends its max_steps approaching p = 0.55; with ``max_extra`` it ends
    (CRAWLING) after that many points in a row between two targets."""
    def F(u, p):
        return np.array([u[0] * (0.55 - p) - 1.0]), np.array([[0.55 - p]])

    kw = dict(direction=1.0, bounds=(0.0, 1.0), targets=[0.1 * k for k in range(11)],
              ds=0.1, ds_max=0.4, max_steps=60)
    free = pseudo_arclength(F, np.array([1.0 / 0.55]), 0.0, **kw)
    capped = pseudo_arclength(F, np.array([1.0 / 0.55]), 0.0, max_extra=5, **kw)
    assert free.status is ArclengthStatus.MAX_STEPS
    assert capped.status is ArclengthStatus.CRAWLING
    extra = [q.kind for q in capped.points][-5:]
    assert extra == [PointKind.EXTRA] * 5 and len(capped.points) < len(free.points)
    # the same walk up to where it stopped
    assert [q.p for q in capped.points] == [q.p for q in free.points[:len(capped.points)]]


def test_a_map_locates_only_the_event_changes_across_which_the_stability_differs():
    """event_changes="stability": the event change inside a stable stretch (both ends with
    multiplier 1/2) is not located; with one end unstable it is (and the stability change)."""
    def F(u, p):
        return (np.array([0.5 * (u[0] + math.sin(p)) - u[0]]), np.array([[-0.5]]))

    def hook(u, p):
        return PointInfo((0.5 + 0j,), ("a",) if u[0] < 0.6 else ("b",))

    a = BranchPoint(0.3, np.array([math.sin(0.3)]), 0.5, ("a",), 1.0, (0.5 + 0j,))
    b = BranchPoint(0.9, np.array([math.sin(0.9)]), 0.5, ("b",), 1.0, (0.5 + 0j,))
    assert locate_bifurcations([a, b], BranchSolver(F, hook=hook),
                               event_changes="stability") == ()
    (every,) = locate_bifurcations([a, b], BranchSolver(F, hook=hook))
    assert every.type is BifurcationType.EVENT_CHANGE
    b_unstable = BranchPoint(0.9, b.u, 1.5, ("b",), 1.0, (1.5 + 0j,))
    types = {x.type for x in locate_bifurcations([a, b_unstable], BranchSolver(F, hook=hook),
                                                  event_changes="stability")}
    assert BifurcationType.EVENT_CHANGE in types
    with pytest.raises(ValueError, match="event_changes"):
        locate_bifurcations([a, b], BranchSolver(F, hook=hook), event_changes="some")


def test_a_walk_that_stops_short_is_jumped_past_by_newton_at_a_fixed_parameter():
    """The branch x = sqrt(p - 0.5) walked down from p = 1 ends at p = 0.5 (below it F has
    another branch, x = -(p + 1), far away): the corrector fails down to its smallest step,
    short of p_end = 0. jump_beyond then solves at a fixed p beyond the furthest point
    (toward p_end) and lands on the other branch. A crawl is stopped short too; a completed
    walk is not."""
    from hopleg_pin.analysis import newton_solve
    from hopleg_pin.studies.continuation import jump_beyond, stopped_short

    def F(u, p):
        if p >= 0.5 and u[0] >= 0.0:
            return np.array([u[0] ** 2 - (p - 0.5)]), np.array([[2.0 * u[0]]])
        return np.array([u[0] + p + 1.0]), np.array([[1.0]])

    walk = pseudo_arclength(F, np.array([math.sqrt(0.5)]), 1.0, p_end=0.0, ds=0.1,
                            ds_max=0.2, max_steps=50)
    assert walk.status is ArclengthStatus.STEP_TOO_SMALL and stopped_short(walk)
    assert min(q.p for q in walk.points) >= 0.5

    class Orbit:
        def solve(self, u, p):
            return newton_solve(lambda v: F(v, p)[0], u, jacobian=lambda v: F(v, p)[1])

    p, u = jump_beyond(Orbit(), walk, 0.2, p_end=0.0)
    assert p < min(q.p for q in walk.points) and abs(u[0] + p + 1.0) < 1e-9
    crawl = dataclasses.replace(walk, status=ArclengthStatus.CRAWLING)
    done = dataclasses.replace(walk, status=ArclengthStatus.COMPLETED)
    assert stopped_short(crawl) and not stopped_short(done)


def test_a_long_step_whose_tangent_turns_by_more_than_90_degrees_is_no_fold():
    """u = (1 + 10 p^2) (cos 6p, sin 6p) is a function of p: no fold anywhere. The step
    from p = 0 lands on the target 0.5, where the tangent's u part points nearly opposite
    to the start's (scaled, with p weighed like u at the start). Oriented along the
    previous tangent it had p decreasing: the walk reported a fold, went back and looped
    to max_steps. A step at a held p that went on in p keeps p's direction."""
    from hopleg_pin.analysis import pseudo_arclength

    def F(u, p):
        return u - np.array([np.cos(6 * p), np.sin(6 * p)]) * (1 + 10 * p * p), np.eye(2)

    def F_p(u, p, r):
        c, s, R = np.cos(6 * p), np.sin(6 * p), 1 + 10 * p * p
        return -np.array([-6 * s * R + 20 * p * c, 6 * c * R + 20 * p * s])

    res = pseudo_arclength(F, np.array([1.0, 0.0]), 0.0, direction=1.0, bounds=(-2, 0.6),
                           targets=[0.5], p_scale=None, ds=0.5, ds_max=0.5, F_p=F_p)
    assert res.status is ArclengthStatus.COMPLETED and res.folds == ()
    assert [q.p for q in res.points] == pytest.approx([0.0, 0.5])
    assert res.points[1].tangent[-1] > 0


def test_a_target_on_the_bound_is_polished_when_the_last_step_passes_it():
    """u = 50 tan p toward the target and bound 1.45: the tangent's p component falls
    below 0.1 near it, so the steps do not land on 1.45 and the walk would end one step
    short of it ("reached 1.45" at p = 1.4499 without the requested orbit). The target
    left between the last point and the bound is solved at its exact value."""
    from hopleg_pin.analysis import pseudo_arclength

    def F(u, p):
        return np.array([u[0] - 50 * np.tan(p)]), np.eye(1)

    res = pseudo_arclength(F, np.array([0.0]), 0.0, direction=1.0, bounds=(-1.45, 1.45),
                           targets=[1.45], p_scale=None, ds=0.3, ds_max=0.6,
                           F_p=lambda u, p, r: np.array([-50 / np.cos(p) ** 2]))
    assert res.status is ArclengthStatus.COMPLETED
    last = res.points[-1]
    assert last.kind is PointKind.TARGET and last.p == pytest.approx(1.45, abs=1e-12)
    assert last.u[0] == pytest.approx(50 * np.tan(1.45), rel=1e-9)


def test_targets_are_reported_at_exactly_the_requested_values():
    """The walker works on p / p_scale; converting back costs round-off (a map's column at
    800.0000000000001 instead of 800, which a lookup by value then misses). A point on a
    target carries the target's exact value."""
    from hopleg_pin.analysis import pseudo_arclength

    def F(u, p):
        return np.array([u[0] - 3 * np.sin(p)]), np.eye(1)

    targets = [round(0.1 * k, 12) for k in range(0, 11)]
    res = pseudo_arclength(F, np.array([0.0]), 0.0, direction=1.0, bounds=(0.0, 1.0),
                           targets=targets, p_scale=0.3, ds=0.1, ds_max=0.4,
                           F_p=lambda u, p, r: np.array([-3 * np.cos(p)]))
    assert res.status is ArclengthStatus.COMPLETED
    on = [q.p for q in res.points if q.kind is PointKind.TARGET]
    assert len(on) == 10 and all(p in targets for p in on)


def test_a_period_doubling_beside_an_event_change_is_located_on_its_own_side():
    """Fixed points x = sin p of x -> mu x + (1 - mu) sin p, whose events change where x
    crosses 0.6 (p* = asin 0.6): mu = -1/2 before, mu = -0.8 - 2 (p - p*) beyond, through
    -1 at p* + 0.1. Just beyond the change (0.6 < x < 0.63) F fails, as a corrector does
    next to a kink of the return map. One bracket [0.3, 0.9] holds both: the event change
    is located first and the period doubling on its side of it, to 1e-6, classified."""
    p_star = math.asin(0.6)

    def mu(u, p):
        return -0.5 if u[0] < 0.6 else -0.8 - 2.0 * (p - p_star)

    def F(u, p):
        if 0.6 <= u[0] < 0.63:
            raise SimulationFailed("no orbit next to the kink")
        m = mu(u, p)
        return (np.array([m * u[0] + (1.0 - m) * math.sin(p) - u[0]]), np.array([[m - 1.0]]))

    def hook(u, p):
        return PointInfo((complex(mu(u, p)),), ("a",) if u[0] < 0.6 else ("b",))

    mb = mu([0.9], 0.9)
    a = BranchPoint(0.3, np.array([math.sin(0.3)]), 0.5, ("a",), 1.0, (-0.5 + 0j,))
    b = BranchPoint(0.9, np.array([math.sin(0.9)]), abs(mb), ("b",), 1.0, (complex(mb),))
    bifs = {x.type: x for x in locate_bifurcations([a, b], BranchSolver(F, hook=hook))}
    pd = bifs[BifurcationType.PERIOD_DOUBLING]
    assert pd.located and abs(pd.value - (p_star + 0.1)) < 1e-6, pd.value - p_star - 0.1
    assert pd.bracket == (0.3, 0.9)
    assert bifs[BifurcationType.EVENT_CHANGE].located


def _sqrt_branch():
    """x -> x + p - x^2 walked down from p = 1 to 0.1 on x = sqrt(p), each point's data its
    x: (branch points, solver)."""
    def F(u, p):
        return np.array([p - u[0] ** 2]), np.array([[-2.0 * u[0]]])

    def hook(u, p):
        return PointInfo((complex(1 - 2 * u[0]),), data=float(u[0]))

    res = pseudo_arclength(F, np.array([1.0]), 1.0, hook=hook, direction=-1,
                           bounds=(0.1, 1.0), targets=np.arange(0.1, 1.0, 0.2), ds=0.2,
                           ds_max=0.3)
    return [BranchPoint.of(q) for q in res.points], BranchSolver(F, hook=hook)


def test_a_margin_through_zero_is_located_on_the_branch_with_its_feasible_side():
    """On x = sqrt(p) walked down, the margin x - 0.5 (>= 0 feasible) passes zero at
    p = 0.25, between two grid points; a margin that stays positive gives no crossing."""
    from hopleg_pin.analysis import locate_limit_crossings
    pts, solver = _sqrt_branch()
    assert all(isinstance(q.data, float) for q in pts)

    def margins(x):
        return {"x_above_half": x - 0.5, "x_positive": x}

    (c,) = locate_limit_crossings(pts, solver, margins)
    assert c.name == "x_above_half" and c.located
    assert abs(c.value - 0.25) < 1e-6
    assert c.bracket[1] < 0.25 < c.bracket[0]               # walked downwards
    assert c.feasible_side == "above" and c.evaluations > 0
    assert c.to_dict()["feasible_side"] == "above"


def test_a_point_without_the_margin_is_no_crossing():
    """A margin that is NaN at a point (an indicator the step has no samples for) gives no
    crossing and no failure."""
    from hopleg_pin.analysis import locate_limit_crossings
    pts, solver = _sqrt_branch()
    nan_at = pts[len(pts) // 2].data
    out = locate_limit_crossings(pts, solver,
                                 lambda x: {"m": math.nan if x == nan_at else x - 0.5})
    assert all(c.located and abs(c.value - 0.25) < 1e-6 for c in out)
