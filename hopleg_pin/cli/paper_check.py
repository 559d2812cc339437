"""``hopleg paper-check``: score a parameter set (any reading) against the paper's claims."""

from __future__ import annotations

import json

from .common import add_common, jsonable, params_from_args, say

__all__ = ["add_parser", "run", "score_summary"]


def add_parser(sub) -> None:
    sp = sub.add_parser(
        "paper-check", help="solve A, B, C and the paper's E0/K_v points; list each "
                            "measurable claim of the paper with its value, ours, pass/fail",
        description="Solve cases A, B and C (the --set overrides apply to all three), "
                    "continue B in E0 down to 400 J and sweep K_v at E0 = 500 J, then score "
                    "every measurable claim of the paper (docs/paper-comparison.md).")
    add_common(sp, case=False)
    sp.add_argument("--no-points", action="store_true",
                    help="only the three cases (skip the E0 branch and the K_v sweep; their "
                         "claims are then not measured)")
    sp.set_defaults(func=run)


def score_summary(sc) -> dict:
    from ..leg.params import params_to_dict
    ev = sc.evidence
    cases = {}
    for name, c in ev.cases.items():
        o = c.orbit
        cases[name] = dict(converged=o is not None, route=c.route) if o is None else dict(
            converged=True, route=c.route, stable=o.stable, spectral_radius=o.spectral_radius,
            touchdown_state=[float(x) for x in o.touchdown_state])
    return dict(claims=[c.as_dict() for c in sc.claims], passed_count=sc.passed_count,
                total=sc.total, passed_ids=list(sc.passed_ids()), cases=cases,
                seconds=ev.seconds, parameters=params_to_dict(ev.params))


def run(args) -> int:
    from ..studies.paper_check import paper_check
    p = params_from_args(args)
    sc = paper_check(p, points=not args.no_points, progress=say)
    summary = score_summary(sc)
    if args.json:
        print(json.dumps(jsonable(summary), indent=2))
    else:
        print(table(summary))
    return 0


def table(summary: dict) -> str:
    """The score as a Markdown table."""
    lines = ["| id | claim | paper | ours | rule | pass |", "|---|---|---|---|---|---|"]
    for c in summary["claims"]:
        mark = "**pass**" if c["passed"] else ("n/a" if c["status"] == "not measured"
                                               else "fail")
        cells = [c[k].replace("|", "\\|") for k in ("claim", "paper", "ours", "rule")]
        lines.append(f"| `{c['id']}` | " + " | ".join(cells) + f" | {mark} |")
    lines.append(f"\npassed {summary['passed_count']} of {summary['total']} claims "
                 f"({summary['seconds']:.1f} s)")
    return "\n".join(lines)
