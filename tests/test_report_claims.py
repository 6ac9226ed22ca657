"""The validation report's claims table (tethernet.report.claims): the one judgement of a
claim from its measurement, and a table every part of the report agrees on. No runs."""

from __future__ import annotations

import math

import pytest

from tethernet.report import claims, measure, render
from tethernet.report.claims import Claim, between, observed, outcome, relative, within


def claim(*checks, **kw) -> Claim:
    return Claim("x", "capture", "X", "about 1", "nowhere", "first_contact", checks, **kw)


@pytest.mark.parametrize("check, value, passed", [
    (within("q", 1.0, 0.1), 1.05, True),
    (within("q", 1.0, 0.1), 0.85, False),
    (relative("q", 200.0, 0.1), 219.0, True),
    (relative("q", 200.0, 0.1), 179.0, False),
    (between("q", 0.5, 2.0), 2.0, True),
    (between("q", 0.5, 2.0), 0.4, False),
    (between("q", 0.0, math.inf), 1e9, True),
    (observed("q", 5.0), -1.0, True),
])
def test_each_kind_of_check(check, value, passed):
    assert claims.passes(check, {"q": value}) is passed
    assert outcome(claim(check), {"q": value}) == (claims.REPRODUCED if passed
                                                   else claims.NOT_REPRODUCED)


def test_a_tolerance_can_be_a_measured_quantity():
    c = claim(within("q", 6.8, "spread"))
    assert outcome(c, {"q": 6.3, "spread": 0.65}) == claims.REPRODUCED
    assert outcome(c, {"q": 6.3, "spread": 0.1}) == claims.NOT_REPRODUCED
    assert outcome(c, {"q": 6.3}) == claims.NOT_MEASURED


@pytest.mark.parametrize("value", [None, math.nan])
def test_a_missing_quantity_is_not_measured(value):
    c = claim(within("q", 1.0, 0.1), observed("r"))
    assert outcome(c, {"q": 1.0, "r": value}) == claims.NOT_MEASURED
    assert outcome(c, {"q": 1.0}) == claims.NOT_MEASURED


def test_failure_outcome_and_no_verdict():
    assert outcome(claim(within("q", 1.0, 0.1), if_failed=claims.PARTLY),
                   {"q": 2.0}) == claims.PARTLY
    unjudged = claim(observed("q"), no_verdict="another machine")
    assert outcome(unjudged, {"q": 2.0}) == claims.NO_VERDICT
    assert outcome(unjudged, {}) == claims.NOT_MEASURED


def test_the_table_is_consistent():
    """Unique ids; each claim's measure function exists and the renderer writes its line;
    every comparison has the paper's value; known kinds and sections."""
    ids = [c.id for c in claims.CLAIMS]
    assert len(ids) == len(set(ids)) == len(claims.BY_ID)
    assert set(render.ROWS) == set(ids)
    kinds = {claims.ABSOLUTE, claims.RELATIVE, claims.RANGE, claims.OBSERVED}
    for c in claims.CLAIMS:
        assert c.measure in measure.MEASURES, c.id
        assert c.section in ("deployment", "capture", "sensitivity", "cost"), c.id
        assert c.checks and c.paper and c.source, c.id
        for k in c.checks:
            assert k.kind in kinds, c.id
            if k.kind in (claims.ABSOLUTE, claims.RELATIVE):
                assert k.paper is not None, (c.id, k.name)
