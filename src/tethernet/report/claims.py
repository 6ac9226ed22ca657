"""Every number the paper reports (docs/model.md §13), as data, and the one place that judges it.

A :class:`Claim` is one line of the report's summary table: what the paper says, where it
says it, which measure function of :mod:`tethernet.report.measure` gives our numbers, and the
:class:`Check` s that decide whether ours reproduce it. :func:`outcome` turns a claim and its
measurement into a verdict; the report, and the tests that check the paper's claims, both
call it, so each claim has one tolerance.

Paper: Botta, Sharf and Misra, J. Guidance, Control, and Dynamics 40(1), 2017; "Sec. IV.A"
is its deployment results, "Sec. IV.B" its capture results.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import compare as cmp

HC = cmp.REFERENCE                      # hunt_crossley-bristle
HC_NONE = "hunt_crossley-none"
LINEAR = "linear-bristle"
LW = "lee_wang-bristle"
LN = "lankarani_nikravesh-bristle"

# outcomes
REPRODUCED = "reproduced"
PARTLY = "partly"
NOT_REPRODUCED = "not reproduced"
NOT_MEASURED = "not measured"
NO_VERDICT = "no verdict"

# kinds of check
ABSOLUTE = "absolute"      # |ours - paper| <= tolerance
RELATIVE = "relative"      # |ours - paper| <= tolerance |paper|
RANGE = "within range"     # low <= ours <= high
OBSERVED = "observed"      # no number to compare: measured is all it takes


@dataclass(frozen=True)
class Check:
    """Our quantity ``name`` (a key of the claim's measurement) against the paper's value.

    ``tolerance`` is a number, or for :data:`ABSOLUTE` the name of a measured quantity (the
    events' integration spread), or for :data:`RANGE` the pair (low, high); ``paper`` is the
    paper's number (a pair for a span), or None where it gives none.
    """

    name: str
    kind: str
    paper: Any = None
    tolerance: Any = None


def within(name: str, paper: float, tolerance: float | str) -> Check:
    """|ours - paper| <= tolerance (a number, or the name of a measured quantity)."""
    return Check(name, ABSOLUTE, paper, tolerance)


def relative(name: str, paper: float, tolerance: float) -> Check:
    """|ours / paper - 1| <= tolerance."""
    return Check(name, RELATIVE, paper, tolerance)


def between(name: str, low: float, high: float, paper: Any = None) -> Check:
    """low <= ours <= high."""
    return Check(name, RANGE, paper, (low, high))


def observed(name: str, paper: Any = None) -> Check:
    """The paper gives no number to compare with (or one from another machine): ours only has
    to be measured."""
    return Check(name, OBSERVED, paper)


@dataclass(frozen=True)
class Claim:
    """One statement of the paper and how the report judges ours against it.

    ``measure`` names the function of :mod:`tethernet.report.measure` whose result holds the
    checks' quantities; ``if_failed`` is the outcome when a check fails; a claim with a
    ``no_verdict`` reason is measured and shown but not judged. ``section`` is the part of
    the report that discusses it beyond the summary table: deployment (2), capture (3),
    sensitivity (4) or cost (5).
    """

    id: str
    section: str
    quantity: str
    paper: str
    source: str
    measure: str
    checks: tuple[Check, ...]
    if_failed: str = NOT_REPRODUCED
    no_verdict: str = ""


OTHER_MACHINE = "a different machine, language and year (section 5)"
INF = math.inf

CLAIMS: tuple[Claim, ...] = (
    Claim("deployment.first_peak", "deployment", "Deployment: tension peak on nodes 37 and 1",
          "0.36 s", "Sec. IV.A, Fig. 7", "deployment",
          # the paper's last digit: 0.36 s is 0.355-0.365 s
          (within("first_peak_37", 0.36, 0.005), within("first_peak_1", 0.36, 0.005))),
    Claim("deployment.second_peak", "deployment",
          "Deployment: a second peak on node 1 (threads 1 and 2 taut)", "visible, no time given",
          "Sec. IV.A, Fig. 7", "deployment", (observed("second_peak_1"),)),
    Claim("deployment.inward", "deployment",
          "Deployment: tension then reaches node 8, then node 15", "8, then 15",
          "Sec. IV.A, Fig. 7", "deployment",
          (between("delay_37_to_8", 0.0, INF), between("delay_8_to_15", 0.0, INF))),
    Claim("deployment.symmetry", "deployment",
          "Deployment: the symmetric groups stay symmetric",
          "yes, up to accumulated numerical error", "Sec. IV.A, Fig. 6", "deployment",
          (within("mirror_error", 0.0, 1e-3),)),
    Claim("deployment.matlab_time", "cost", "Deployment: Matlab time for 2.5 s", "44 s",
          "Sec. IV.A, text", "deployment", (observed("wall_time_s", 44.0),),
          no_verdict=OTHER_MACHINE),
    Claim("capture.first_contact", "capture", "Capture: first contact",
          "about 1.8 s, the same in every model", "Sec. IV.B, Fig. 10(b), p. 25",
          "first_contact", (within("mean", 1.8, 0.05), within("spread", 0.0, 1e-3))),
    Claim("capture.closure", "capture", "Capture: closure",
          "about 4.7 s: 4.72 s (LW, earliest) to 4.75 s (linear, latest)",
          "Sec. IV.B, Fig. 10(b), pp. 25-26", "closure",
          # on average the middle of the paper's span, give or take the span itself
          (within("mean", 4.735, 0.03), observed("earliest", 4.72), observed("latest", 4.75))),
    Claim("capture.reopen_without_friction", "sensitivity",
          "Capture: re-opening, HC without friction", "6.0 s (the earliest)",
          "Sec. IV.B, Fig. 10(b)", "reopening",
          (observed("without_friction", 6.0), observed("with_friction")),
          no_verdict="see the next line"),
    Claim("capture.reopen_with_friction", "sensitivity",
          "Capture: re-opening, HC with friction", "6.8 s (the latest)",
          "Sec. IV.B, Fig. 10(b)", "reopening",
          # within the integration's own spread of the re-opening, and after HC without
          # friction as in the paper
          (within("with_friction", 6.8, "spread"), between("friction_delay", 0.0, INF),
           observed("without_friction"))),
    Claim("capture.corner_collision", "capture", "Capture: the corner masses hit each other",
          "near 5 s", "Sec. IV.B, Fig. 8", "corner_collision", (within("time", 5.0, 0.25),)),
    Claim("capture.node15_peak", "capture",
          "Capture: node 15's first impact (top face), peak normal force", "about 1200 N",
          "Sec. IV.B, Fig. 11", "node15", (relative("peak", 1200.0, 0.1),)),
    Claim("capture.node15_duration", "capture", "Capture: node 15's first impact, duration",
          "about 0.1 ms", "Sec. IV.B, Fig. 12(a)", "node15",
          (between("duration", 0.05e-3, 0.2e-3, 1e-4),)),
    Claim("capture.node15_rest", "capture", "Capture: node 15 then rests on the top face",
          "about 2 N", "Sec. IV.B, Fig. 12(b)", "node15", (within("resting_force", 2.0, 1.0),)),
    Claim("capture.contacts_first_impact", "capture",
          "Capture: contacts at the first impact (1.8 s)", "4", "Sec. IV.B, Fig. 13",
          "contacts", (within("at_first_impact", 4, 0),)),
    Claim("capture.contacts_195", "capture", "Capture: contacts at about 1.95 s",
          "20 (the 4 on the top face and 16 new on the lateral face)", "Sec. IV.B, Fig. 13",
          "contacts", (within("most_near_195", 20, 2),)),
    Claim("capture.contacts_later", "capture", "Capture: later, simultaneous contacts",
          "often more than 8, up to 20", "Sec. IV.B, Fig. 13", "contacts",
          # "up to 20": at least 18 at once; "often more than 8": in a fifth of the samples
          (between("later_most", 18, INF, 20), between("later_share_over_8", 0.2, 1.0))),
    Claim("capture.linear_deficit", "capture",
          "Capture: the linear model's first-impact force below HC's", "about 25 %",
          "Sec. IV.B, Fig. 11", "linear_deficit", (within("deficit", 0.25, 0.05),)),
    Claim("capture.low_restitution", "capture",
          "Capture: new contacts with restitution below 0.7 (HC)", "about 4 %",
          "Sec. IV.B, text", "restitution", (within("all", 0.04, 0.015),)),
    Claim("capture.friction_motion", "capture",
          "Capture: friction changes little of the overall motion",
          "little; the configurations part after the corner masses collide",
          "Sec. IV.B, Fig. 9", "friction_motion", (observed("rms_before_collision"),)),
    Claim("cost.capture_hc_none", "cost", "Cost: Matlab time of the 8 s capture, HC, no friction",
          "11 min", "Sec. IV.B, Fig. 10(a)", "wall_times", (observed(HC_NONE, (11.0, 11.0)),),
          no_verdict=OTHER_MACHINE),
    Claim("cost.capture_hc", "cost", "Cost: Matlab time of the 8 s capture, HC, friction",
          "24-26 min", "Sec. IV.B, Fig. 10(a)", "wall_times", (observed(HC, (24.0, 26.0)),),
          no_verdict=OTHER_MACHINE),
    Claim("cost.capture_lw", "cost", "Cost: Matlab time of the 8 s capture, LW, friction",
          "24-26 min", "Sec. IV.B, Fig. 10(a)", "wall_times", (observed(LW, (24.0, 26.0)),),
          no_verdict=OTHER_MACHINE),
    Claim("cost.capture_ln", "cost", "Cost: Matlab time of the 8 s capture, LN, friction",
          "55 min", "Sec. IV.B, Fig. 10(a)", "wall_times", (observed(LN, (55.0, 55.0)),),
          no_verdict=OTHER_MACHINE),
    Claim("cost.friction_factor", "cost", "Cost: friction's factor (HC with / without)",
          "24-26 / 11 = 2.2-2.4 (\"doubles the computational cost\")",
          "Sec. IV.B, Fig. 10(a) and text", "cost",
          (between("evaluation_ratio", 1.6, INF, (2.2, 2.4)),), if_failed=PARTLY),
    Claim("cost.ln_slowest", "cost", "Cost: LN the slowest, about twice HC and LW",
          "55 vs 24-26 min", "Sec. IV.B, Fig. 10(a)", "cost",
          (between("ln_evaluation_ratio", 1.6, INF, 2.0),)),
)

BY_ID = {c.id: c for c in CLAIMS}


def paper_value(claim_id: str, name: str) -> Any:
    """The paper's number in claim ``claim_id`` for quantity ``name``."""
    return next(c.paper for c in BY_ID[claim_id].checks if c.name == name)


def is_measured(v: Any) -> bool:
    """A number (not None, not NaN)."""
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) \
        and not math.isnan(v)


def passes(check: Check, measured: dict[str, Any]) -> bool | None:
    """Whether ``measured[check.name]`` meets ``check``; None when a quantity it needs is not
    measured."""
    v = measured.get(check.name)
    tol = measured.get(check.tolerance) if isinstance(check.tolerance, str) else check.tolerance
    if not is_measured(v) or (check.kind == ABSOLUTE and not is_measured(tol)):
        return None
    if check.kind == OBSERVED:
        return True
    if check.kind == ABSOLUTE:
        return abs(v - check.paper) <= tol
    if check.kind == RELATIVE:
        return abs(v - check.paper) <= tol * abs(check.paper)
    if check.kind == RANGE:
        return tol[0] <= v <= tol[1]
    raise ValueError(f"unknown kind of check {check.kind!r}")


def outcome(claim: Claim, measured: dict[str, Any]) -> str:
    """The verdict on ``claim`` from its measurement (the result of its measure function):
    :data:`NOT_MEASURED` if any check lacks its quantity, else :data:`NO_VERDICT` for a claim
    that is not judged, else :data:`REPRODUCED` if every check passes, else
    ``claim.if_failed``."""
    results = [passes(c, measured) for c in claim.checks]
    if any(r is None for r in results):
        return NOT_MEASURED
    if claim.no_verdict:
        return NO_VERDICT
    return REPRODUCED if all(results) else claim.if_failed


def judge(measurements: dict[str, dict[str, Any]]) -> dict[str, str]:
    """The outcome of every claim, by id, from the measurements by measure function name."""
    return {c.id: outcome(c, measurements[c.measure]) for c in CLAIMS}
