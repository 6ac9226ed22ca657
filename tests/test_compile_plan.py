"""The cold compile on several cores (issue 16; drivers/compile_plan.py): the shipped plans are
those of the current kernels, every task comes after the kernels it calls, a plan compiles in
worker processes into the shared cache (a stale signature fails alone, the serial pass then
compiles it), and the number of workers obeys TETHERNET_COMPILE_WORKERS."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from numba import types

from tethernet.drivers import compile_plan
from tethernet.drivers.compile_plan import (PLANS_DIR, WORKERS_VARIABLE, available_workers,
                                            compile_planned, plan_signatures, read_plan,
                                            usable_plan, write_plan)
from tethernet.kernels import source_fingerprint

VARIANTS = tuple(f"{m}{p}{s}" for s in ("", "-extended", "-shapes") for p in ("", "-parallel")
                 for m in ("dopri5", "dopri5-rkc", "semi-implicit", "imex"))


@pytest.mark.parametrize("method", VARIANTS)
def test_each_method_has_a_plan_of_the_current_kernels(method):
    """A plan recorded from other kernels would still compile correctly (the serial pass
    compiles what it misses) but not on the cores: it must be recorded again."""
    plan = read_plan(PLANS_DIR / f"{method}.json")
    assert plan["variant"] == method
    assert plan["kernels"] == source_fingerprint(versions=False), (
        f"the {method} plan is older than the kernels: python scripts/make_compile_plans.py")


@pytest.mark.parametrize("method", VARIANTS)
def test_every_task_comes_after_the_kernels_it_calls(method):
    assert (PLANS_DIR / f"{method}.json").exists()
    path = usable_plan(method)
    if path is None:
        pytest.skip("the plan was recorded with other numba, numpy or Python versions")
    plan = read_plan(path)
    signatures = plan_signatures(plan)
    names = [task["kernel"] for task in plan["tasks"]]
    assert len(set(names)) == len(names)
    assert "tethernet.kernels.steppers.drive.advance" in names
    assert "tethernet.kernels.rhs.rhs" in names
    used = []
    for i, task in enumerate(plan["tasks"]):
        assert all(j < i for j in task["after"]), task["kernel"]
        used.extend(task["signatures"])
    assert sorted(used) == list(range(len(signatures)))
    assert all(isinstance(t, types.Type) for args in signatures for t in args)
    rhs = names.index("tethernet.kernels.rhs.rhs")
    advance = plan["tasks"][names.index("tethernet.kernels.steppers.drive.advance")]
    assert advance["after"] and names.index("tethernet.kernels.steppers.drive.advance") > rhs


def test_a_plan_compiles_in_workers_and_a_stale_signature_fails_alone(tmp_path):
    """Two tasks, the second after the first; the first also with a signature that no longer
    types (as in a plan older than its kernels): the workers compile the rest into the cache
    under the given root, and report the failure instead of raising."""
    f64 = types.float64
    tasks = [{"kernel": "tethernet.kernels.laws.friction_mu", "after": [], "seconds": 1.0,
              "signatures": [(f64, f64, f64, f64), (types.unicode_type,)]},
             {"kernel": "tethernet.kernels.laws.tangential_law", "after": [0], "seconds": 1.0,
              "signatures": [(types.int64, f64, f64, f64, f64, f64)]}]
    path = write_plan("toy", tasks, tmp_path / "plans")
    assert usable_plan("toy", tmp_path / "plans") == path
    assert [len(t["signatures"]) for t in read_plan(path)["tasks"]] == [2, 1]
    assert plan_signatures(read_plan(path))[2] == tasks[1]["signatures"][0]
    lines = []
    failed = compile_planned(path, 2, str(tmp_path / "cache"), lines.append)
    assert len(failed) == 1 and "friction_mu" in failed[0]
    assert lines[-1].startswith("  compiled 2 of 2 kernels")
    (folder,) = (tmp_path / "cache").glob("kernels-*")
    cached = {p.name.split("-")[0] for p in folder.glob("*.nbi")}
    assert {"laws.friction_mu", "laws.tangential_law"} <= cached


def test_the_workers_obey_the_variable(monkeypatch):
    monkeypatch.setenv(WORKERS_VARIABLE, "1")
    assert available_workers() == 0
    monkeypatch.setenv(WORKERS_VARIABLE, "two")
    with pytest.raises(ValueError, match=WORKERS_VARIABLE):
        available_workers()
    monkeypatch.setenv(WORKERS_VARIABLE, "64")
    assert available_workers() <= compile_plan.MAX_WORKERS


def _processes_with(variable: str, value: str) -> list[int]:
    """The processes whose environment has ``variable=value`` (Linux /proc)."""
    from pathlib import Path

    found = []
    for environ in Path("/proc").glob("[0-9]*/environ"):
        try:
            if f"{variable}={value}".encode() in environ.read_bytes().split(b"\0"):
                found.append(int(environ.parent.name))
        except OSError:
            continue
    return found


@pytest.mark.skipif(not os.path.isdir("/proc/self") or len(os.sched_getaffinity(0)) < 2,
                    reason="reads /proc; needs two cores for two workers")
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_the_workers_compile_stops_them_and_the_run(tmp_path, sig):
    """Ctrl-C or SIGTERM during a cold compile on the cores: the command stops within seconds
    (exit 130, "interrupted"), and no worker process is left compiling."""
    cache = str(tmp_path / "cache")
    env = {**os.environ, "NUMBA_CACHE_DIR": cache, "TETHERNET_CACHE_DIR": "",
           WORKERS_VARIABLE: "2"}
    # a shell starts a background job with SIGINT ignored, and Python keeps an ignored SIGINT:
    # the command gets the disposition a terminal gives it, whatever started the suite
    p = subprocess.Popen([sys.executable, "-m", "tethernet", "run", "deployment", "-q",
                          "--no-figures", "--out", str(tmp_path / "run")], env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 60
    while len(_processes_with("NUMBA_CACHE_DIR", cache)) < 3 and time.monotonic() < deadline:
        time.sleep(0.2)  # the command and its two workers
    assert p.poll() is None
    time.sleep(2.0)
    p.send_signal(sig)
    _, err = p.communicate(timeout=30)
    assert p.returncode == 130, err
    assert "interrupted" in err
    time.sleep(0.5)
    assert _processes_with("NUMBA_CACHE_DIR", cache) == []
