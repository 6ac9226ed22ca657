"""The ``tethernet`` command (``python -m tethernet``): scenarios, run, summary, impact, drag,
and its handling of bad input (exit code 2, one line naming the field)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow  # the command in a process of its own

SUMMARY_KEYS = {"simulated_time_s", "wall_time_s", "compile_time_s", "steps_accepted",
                "steps_rejected", "rhs_evaluations", "momentum_drift", "energy_balance_error",
                "events"}


def cli(*args, cwd=None, timeout=300):
    return subprocess.run([sys.executable, "-m", "tethernet", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=timeout)


def test_scenarios_lists_builtins():
    """``tethernet scenarios`` lists the four built-in scenarios with their descriptions."""
    p = cli("scenarios")
    assert p.returncode == 0, p.stderr
    names = [line.split()[0] for line in p.stdout.splitlines() if line.strip()]
    for name in ("deployment", "capture", "ground-impact", "free-flight"):
        assert name in names


def test_scenarios_show():
    """``tethernet scenarios --show NAME`` prints that scenario's TOML."""
    p = cli("scenarios", "--show", "capture")
    assert p.returncode == 0, p.stderr
    assert "[[debris]]" in p.stdout and 'type = "cylinder"' in p.stdout


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli-run")
    p = cli("run", "deployment", "--set", "duration=0.05", "--out", str(out / "tmp"),
            "--no-figures", "-q", cwd=out)
    return p, out / "tmp"


def test_run_writes_results(short_run):
    """``tethernet run deployment --set duration=0.05 --out DIR --no-figures`` runs and
    writes DIR/results.h5."""
    p, folder = short_run
    assert p.returncode == 0, p.stderr
    assert (folder / "results.h5").is_file()
    assert "results.h5" in p.stdout


def test_summary_json_keys(short_run):
    """``tethernet summary --json`` has the run's figures: simulated and wall time, compile
    time, steps accepted/rejected, rhs evaluations, momentum drift, energy balance, events."""
    _, folder = short_run
    p = cli("summary", str(folder / "results.h5"), "--json")
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    assert SUMMARY_KEYS <= set(s), SUMMARY_KEYS - set(s)
    assert s["simulated_time_s"] == pytest.approx(0.05)
    assert s["steps_accepted"] > 0 and s["rhs_evaluations"] >= 6 * s["steps_accepted"]
    assert s["status"] == "complete"
    assert set(s["events"]) == {"first_contact", "closure", "reopen", "closing_started",
                                "mouth_closed", "closing_locked"}
    assert s["energy_balance_error"] < 1e-4
    assert s["momentum_drift"] < 1e-10


def test_summary_text(short_run):
    """``tethernet summary`` (text) prints the figures in a few lines."""
    _, folder = short_run
    p = cli("summary", str(folder / "results.h5"))
    assert p.returncode == 0, p.stderr
    assert "energy balance" in p.stdout and "deployment" in p.stdout


@pytest.mark.parametrize("args, field", [
    (["--set", "net.nodes_per_side=1"], "net.nodes_per_side"),
    (["--set", "duration=-1"], "duration"),
    (["--set", "bogus=3"], "bogus"),
    (["--set", "contact.normal=hertz"], "contact.normal"),
    (["--set", "net.material=steel"], "net.material"),
    (["--set", "integrator.dopri5.rtol=0"], "integrator.dopri5.rtol"),
    (["--set", "integrator.semi_implicit.time_step=1e-4"], "integrator.semi_implicit.time_step"),
    (["--set", "integrator.method=scipy", "--set", "contact.self_contact=true"],
     "contact.self_contact = true"),
    (["--set", "duration"], "duration"),
])
def test_bad_input_exits_2_with_one_line(args, field, tmp_path):
    """Bad input: exit code 2 and one line on stderr naming the field (no traceback, no run)."""
    p = cli("run", "deployment", *args, "--out", str(tmp_path / "x"), "--no-figures", "-q",
            cwd=tmp_path)
    assert p.returncode == 2, (p.returncode, p.stderr)
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, p.stderr
    assert field in lines[0]
    assert not (tmp_path / "x" / "results.h5").exists()


def test_deprecated_key_warns_in_one_line(tmp_path):
    """A flat method option of earlier versions (``integrator.rtol``) still works: one line
    ``warning: ...`` naming its new form, then the run (here refused, as rtol = 0)."""
    p = cli("run", "deployment", "--set", "integrator.rtol=0", "--out", str(tmp_path / "x"),
            "--no-figures", "-q", cwd=tmp_path)
    assert p.returncode == 2, (p.returncode, p.stderr)
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert len(lines) == 2, p.stderr
    assert lines[0].startswith("warning: integrator.rtol is deprecated")
    assert "integrator.dopri5.rtol" in lines[0]
    assert lines[1].startswith("error: integrator.dopri5.rtol = 0.0")


def test_bad_override_path_exits_2(tmp_path):
    """BUG (reported): an override through a scalar (``--set duration.x=1``) must exit with
    code 2 and one line; today model/scenario.py::_set_path raises TypeError (traceback,
    exit code 1)."""
    p = cli("run", "deployment", "--set", "duration.x=1", "--no-figures", "-q", cwd=tmp_path)
    assert p.returncode == 2, (p.returncode, p.stderr[-300:])
    assert len([line for line in p.stderr.splitlines() if line.strip()]) == 1


def test_unknown_scenario_exits_2(tmp_path):
    """A scenario that is neither built in nor a file: exit code 2, one line."""
    p = cli("run", "no-such-scenario", "--no-figures", "-q", cwd=tmp_path)
    assert p.returncode == 2
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "no-such-scenario" in lines[0]


def test_impact_json():
    """``tethernet impact --json``: the single-impact bench's figures."""
    p = cli("impact", "--model", "zhang_sharf", "--speed", "2", "--json")
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert {"model", "speed_m_s", "body", "against", "restitution", "nominal_restitution",
            "v0_m_s", "peak_force_N", "duration_s", "max_penetration_m"} <= set(r)
    assert r["model"] == "zhang_sharf" and r["speed_m_s"] == 2.0
    # docs/model.md §7: ZS restitution is 1 - alpha_c v0 (Al-Kevlar alpha_c = 0.05)
    assert r["restitution"] == pytest.approx(0.9, abs=1e-3)


def test_impact_bad_speed_exits_2():
    """``tethernet impact --speed -1``: exit code 2, one line."""
    p = cli("impact", "--speed", "-1")
    assert p.returncode == 2
    assert len([line for line in p.stderr.splitlines() if line.strip()]) == 1


def test_drag_json():
    """``tethernet drag --json``: the friction bench's figures."""
    p = cli("drag", "--json")
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert {"friction", "rate_N_s", "breakaway_force_N", "sliding_force_N", "mu_s_Fn",
            "mu_k_Fn", "max_friction_ratio"} <= set(r)
    assert r["breakaway_force_N"] == pytest.approx(r["mu_s_Fn"], rel=1e-2)
