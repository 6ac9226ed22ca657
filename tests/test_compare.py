"""The model comparison (tethernet.compare) end to end on a shortened capture, its figures
(tethernet.plots.comparison) and the validation report (tethernet.report) on that study."""

from __future__ import annotations

import csv
import io
import re
import math
import warnings

import pytest

from tethernet import compare as cmp
from tethernet import report
from tethernet.plots.comparison import comparison_figures
from tethernet.report import claims, measure
from tethernet.results import load

pytestmark = pytest.mark.slow  # the model comparison's whole runs

CONFIGS = tuple(c for c in cmp.CONFIGS if c.name in ("hunt_crossley-none", "linear-bristle"))
# first contact is at 1.8225 s: node 15's first impact (0.13 ms) is over well before 1.9 s
SHORT = dict(report.QUICK_OVERRIDES)  # the report resumes exactly this study
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
NUMBER_COLUMNS = ("wall_time_s", "steps_accepted", "steps_rejected", "rhs_evaluations",
                  "first_contact_s", "node15_peak_force_N", "node15_impact_duration_s",
                  "max_simultaneous_contacts", "contact_count", "low_restitution_share",
                  "energy_balance_error")


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    log = io.StringIO()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # figures of absent configurations
        result = cmp.compare(out, jobs=2, overrides=SHORT, configs=CONFIGS,
                             sensitivity=False, figures=True, stream=log)
    return out, result, log.getvalue()


def test_every_configuration_ran_and_is_reported(study):
    out, result, log = study
    assert [r["config"] for r in result["rows"]] == [c.name for c in CONFIGS]
    for c in CONFIGS:
        assert re.search(rf"\[queued\]\s+{c.name}", log)
        assert (out / c.name / "results.h5").is_file()
    assert "[complete]" in log


def test_table_columns_are_filled(study):
    _, result, _ = study
    for r in result["rows"]:
        assert set(r) == set(cmp.COLUMNS)
        assert r["status"] == "complete"
        for key in NUMBER_COLUMNS:
            assert isinstance(r[key], (int, float)) and math.isfinite(r[key]), key
        # too short for closure and re-opening: present, but None
        assert r["closure_s"] is None and r["reopen_s"] is None
        assert r["first_contact_s"] == pytest.approx(1.8225, abs=2e-3)
        assert 0.0 < r["node15_impact_duration_s"] < 1e-3
        assert r["node15_peak_force_N"] > 100.0
    hc, lin = result["rows"]
    assert lin["node15_peak_force_N"] < hc["node15_peak_force_N"]  # the paper: ~25 % lower


def test_csv_and_markdown(study):
    out, result, _ = study
    csv_path, md_path = result["tables"]
    assert csv_path == out / "comparison.csv" and md_path == out / "comparison.md"
    with open(csv_path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(CONFIGS)
    assert list(rows[0]) == list(cmp.COLUMNS)
    assert rows[0]["closure_s"] == ""
    md = md_path.read_text().splitlines()
    assert len(md) == 2 + len(CONFIGS)
    assert md[0].count("|") == len(cmp.COLUMNS)  # every column but the config name, + 1
    assert "HC, no friction" in md_path.read_text()


def test_comparison_figures_of_a_short_study(study):
    out, result, _ = study
    names = [p.name for p in result["figures"]]
    # what two configurations without Hunt-Crossley-with-friction allow; the rest is skipped
    assert names == ["fig10a.png", "fig10b.png", "fig12.png", "fig12b.png"]
    for p in result["figures"]:
        assert p.parent == out / "figures"
        assert p.read_bytes()[:8] == PNG_MAGIC


def test_missing_inputs_are_skipped_with_a_warning(study, tmp_path):
    out, result, _ = study
    paths = {c.name: out / c.name / "results.h5" for c in cmp.CONFIGS}  # 5 of 7 missing
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        written = comparison_figures(result["rows"], paths, tmp_path)
        assert comparison_figures([], {}, tmp_path / "none") == []
    assert {p.name for p in written} == {"fig10a.png", "fig10b.png", "fig12.png",
                                         "fig12b.png"}
    messages = [str(w.message) for w in caught]
    assert all(w.category is RuntimeWarning for w in caught)
    for name in ("fig08", "fig09", "fig11", "fig13", "fig14"):
        assert any(m.startswith(f"{name}.png not written: no results for") for m in messages)
    assert "fig10a.png not written: no rows" in messages


def test_rerun_resumes(study):
    out, _, _ = study
    files = [out / c.name / "results.h5" for c in CONFIGS]
    before = [p.stat().st_mtime_ns for p in files]
    log = io.StringIO()
    result = cmp.compare(out, jobs=2, overrides=SHORT, configs=CONFIGS, sensitivity=False,
                         figures=False, stream=log)
    text = log.getvalue()
    for c in CONFIGS:
        assert f"[done]    {c.name}" in text
    assert "[queued]" not in text
    assert [p.stat().st_mtime_ns for p in files] == before
    assert len(result["rows"]) == len(CONFIGS)


# the claims of docs/model.md §13 that a capture to 1.9 s settles, and that the model reproduces
SHORT_STUDY_CLAIMS = ("capture.first_contact", "capture.node15_duration",
                      "capture.contacts_first_impact")


@pytest.mark.parametrize("claim_id", SHORT_STUDY_CLAIMS)
def test_short_study_reproduces_the_paper(study, claim_id):
    """The validation report's claims and tolerances (tethernet.report.claims), on the
    short study (Hunt-Crossley without friction standing in for HC with friction)."""
    out, result, _ = study
    claim = claims.BY_ID[claim_id]
    inp = measure.Inputs(rows={r["config"]: r for r in result["rows"]},
                         runs={c.name: load(out / c.name / "results.h5") for c in CONFIGS})
    measured = measure.measure_claim(claim, inp)
    got = {c.name: measured.get(c.name) for c in claim.checks}
    assert claims.outcome(claim, measured) == claims.REPRODUCED, got


def test_event_spread():
    rows = [{"first_contact_s": 1.0, "closure_s": 4.8, "reopen_s": None},
            {"first_contact_s": 1.0, "closure_s": 4.9, "reopen_s": 6.1}]
    spread = cmp.event_spread(rows)
    assert spread["first_contact_s"] == 0.0
    assert spread["closure_s"] == pytest.approx(0.1)
    assert math.isnan(spread["reopen_s"])


def test_analytic_restitution():
    # docs/model.md §7: Hunt-Crossley at 4 m/s with alpha_c = 0.05 gives 0.8329; Zhang-Sharf exactly
    # 0.8
    assert report.analytic_bench_restitution("hunt_crossley", 0.05, 4.0, 0.106) == \
        pytest.approx(0.8329, abs=1e-4)
    assert report.analytic_bench_restitution("zhang_sharf", 0.05, 4.0, 0.106) == \
        pytest.approx(0.8, abs=1e-9)
    assert report.analytic_restitution(0.0) == 1.0


def test_report_on_the_short_study(study, tmp_path):
    out, _, _ = study
    docs = tmp_path / "docs"
    log = io.StringIO()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        path = report.generate(out, docs, quick=True, jobs=2, stream=log)
    assert path == docs / "validation.md"
    text = path.read_text()
    assert "Shortened study" in text
    for needle in ("| quantity | paper | ours | difference |", "Ground impact",
                   "Friction check", "os.cpu_count()"):
        assert needle in text, needle
    for claim in claims.CLAIMS:  # a line for every claim, with the paper's value
        assert f"| {claim.quantity} | {claim.paper} |" in text, claim.id
    # every figure the report links is in docs/figures
    for name in ("fig07.png", "fig10a.png", "fig12.png"):
        assert f"figures/{name}" in text
        assert (docs / "figures" / name).read_bytes()[:8] == PNG_MAGIC
    # the capture runs were kept, not redone
    assert "[done]" in log.getvalue()
    assert "[queued]" not in log.getvalue()
