"""The kernels' cache and the driver's pauses (issues 16 and 21): a fresh cache compiles once
and is loaded after; an edited kernel source never loads a stale entry; processes that save at
once never confuse their entries; nothing writable still runs; a run compiles its own method
only; the stepper comes back to Python on a budget without changing a bit of what it computes;
SIGINT and SIGTERM stop a run at once, keeping its samples; a tiny contact-event log never
stalls a run; the state tuples reach the kernels by reference."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest

import tethernet
from tethernet.drivers import compiled
from tethernet.drivers.buffers import new_memory_and_work, new_samples, new_stepper
from tethernet.kernels import KERNELS_DIR, kernel
from tethernet.kernels.refs import TupleRef, reference
from tethernet.kernels.steppers import drive
from tethernet.model.system import assemble

SRC = Path(tethernet.__file__).resolve().parents[1]

# a child process that compiles one small kernel with a callee in another file
# (verlet.contact_friction calls laws.friction_mu) and prints the compilations it made
COUNT_COMPILATIONS = textwrap.dedent("""
    from numba.core import event
    with event.install_recorder("numba:compile") as rec:
        from tethernet.kernels import CACHE
        from tethernet.kernels.steppers.verlet import contact_friction
        contact_friction(1e-4, 0.01, 1e3, 1.0, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 1.0, 0.3, 0.2, 1e-3)
    print(sum(1 for _, ev in rec.buffer if ev.is_start), CACHE.path)
""")


def _child(code: str, env: dict, path: Path = SRC, timeout: float = 300):
    env = {**os.environ, "PYTHONPATH": str(path), **env}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=timeout)


def _assert_same_events(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def _compilations(cache: Path, path: Path = SRC) -> tuple[int, str]:
    p = _child(COUNT_COMPILATIONS, {"NUMBA_CACHE_DIR": str(cache),
                                    "TETHERNET_CACHE_DIR": ""}, path)
    assert p.returncode == 0, p.stderr
    count, folder = p.stdout.split()
    return int(count), folder


@pytest.mark.slow
def test_fresh_cache_compiles_once_then_loads(tmp_path):
    """An empty cache compiles; a second process loads every kernel from it (no compilation),
    from a folder named by the sources' fingerprint, outside the package."""
    first, folder = _compilations(tmp_path)
    assert first >= 2
    second, again = _compilations(tmp_path)
    assert second == 0 and again == folder
    assert Path(folder).parent == tmp_path and any(Path(folder).glob("*.nbi"))
    assert not Path(folder).is_relative_to(KERNELS_DIR)


@pytest.mark.slow
def test_editing_a_callee_in_another_file_recompiles(tmp_path):
    """numba's own cache keys an entry on its function's file only, so an edit of a callee in
    another file would load a stale entry: here the fingerprint of every kernel source moves
    the cache to a new folder, and the caller compiles again."""
    copy = tmp_path / "src"
    shutil.copytree(SRC / "tethernet", copy / "tethernet",
                    ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "cache"
    assert _compilations(cache, copy)[0] >= 2
    assert _compilations(cache, copy)[0] == 0
    laws = copy / "tethernet" / "kernels" / "laws.py"
    laws.write_text(laws.read_text().replace("def friction_mu(vt, mu_s, mu_k, v_d):",
                                             "def friction_mu(vt, mu_s, mu_k, v_d):  # edited"))
    count, folder = _compilations(cache, copy)
    assert count >= 2
    assert len(list(cache.glob("kernels-*"))) == 2


def _files(folder: Path) -> dict:
    """Every file under ``folder`` and its modification time, but Python's own bytecode (which
    Python writes only where it may: never into a read-only site-packages)."""
    return {p: p.stat().st_mtime_ns for p in folder.rglob("*")
            if p.is_file() and p.suffix != ".pyc"}


@pytest.mark.slow
def test_a_read_only_install_caches_in_the_user_folder_and_writes_nothing_into_it(tmp_path):
    """A non-editable install in a read-only site-packages: a copy of the package made read-only
    (root may write anyway, so what is checked is that nothing is written) compiles into the
    cache folder outside it, a second process loads from there, and no file of the package
    changes or appears (numba's own cache would write ``__pycache__/*.nbi`` beside each
    kernel's source)."""
    site = tmp_path / "site-packages"
    shutil.copytree(SRC / "tethernet", site / "tethernet",
                    ignore=shutil.ignore_patterns("__pycache__"))
    for path in site.rglob("*"):
        path.chmod(0o555 if path.is_dir() else 0o444)
    before = _files(site)
    cache = tmp_path / "cache"
    try:
        first, folder = _compilations(cache, site)
        second, again = _compilations(cache, site)
        assert first >= 2 and second == 0 and again == folder
        assert Path(folder).parent == cache and any(Path(folder).glob("*.nbi"))
        assert _files(site) == before
    finally:
        for path in site.rglob("*"):
            path.chmod(0o755 if path.is_dir() else 0o644)


def test_no_writable_cache_still_runs(tmp_path):
    """Where no cache folder can be made, the kernels compile in the process, and the reason
    and what to set are stated (``CACHE.hint``); ``--version`` does not touch numba at all."""
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    env = {"NUMBA_CACHE_DIR": str(blocker / "cache"), "TETHERNET_CACHE_DIR": "",
           "XDG_CACHE_HOME": str(blocker / "xdg"), "HOME": str(blocker / "home")}
    p = _child("from tethernet.kernels import CACHE\n"
               "from tethernet.kernels.laws import friction_mu\n"
               "print(CACHE.path, friction_mu(0.0, 0.3, 0.2, 1e-3)); print(CACHE.hint)", env)
    assert p.returncode == 0, p.stderr
    first, hint = p.stdout.splitlines()
    assert first == "None 0.3"
    assert "NUMBA_CACHE_DIR" in hint
    p = subprocess.run([sys.executable, "-m", "tethernet", "--version"], capture_output=True,
                       text=True, env={**os.environ, "PYTHONPATH": str(SRC), **env}, timeout=60)
    assert p.returncode == 0 and "tethernet" in p.stdout, p.stderr


# a child process that saves `count` entries of one kernel's cache index, keys (tag, i)
SAVE_ENTRIES = textwrap.dedent("""
    import sys
    from tethernet.kernels import _shared_cache_file_class
    folder, tag, count = sys.argv[1], sys.argv[2], int(sys.argv[3])
    f = _shared_cache_file_class()(cache_path=folder, filename_base="k-1.py311", source_stamp="s")
    for i in range(count):
        f.save((tag, i), ("the code of", tag, i))
""")


def test_processes_that_save_entries_at_once_never_confuse_them(tmp_path):
    """Two processes save 300 entries each into one kernel's cache index at the same time
    (as a planned compile's or a campaign's workers do): every entry is in the index and
    loads its own data. (numba's own index, in one such run, named another entry's data file
    for 22 of the 537 entries it kept, and lost 63: ``kernels._shared_cache_file_class``.)"""
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    children = [subprocess.Popen([sys.executable, "-c", SAVE_ENTRIES, str(tmp_path), tag, "300"],
                                 env=env, stderr=subprocess.PIPE, text=True) for tag in "AB"]
    for child in children:
        assert child.wait(timeout=120) == 0, child.stderr.read()
    from tethernet.kernels import _shared_cache_file_class
    f = _shared_cache_file_class()(cache_path=str(tmp_path), filename_base="k-1.py311",
                                   source_stamp="s")
    index = f._load_index()
    assert sorted(index) == sorted((tag, i) for tag in "AB" for i in range(300))
    assert all(f.load(key) == ("the code of", *key) for key in index)


@pytest.mark.slow
def test_first_run_says_it_compiles_its_own_method_only_then_loads(tmp_path):
    """A first run with an empty cache says at once that it compiles, and compiles dopri5's
    kernels of the paper's net only: no semi-implicit stepper, damping sub-flow, parallel loop,
    contact of the other debris shapes, line, free body's rates or thrust on a body reaches the
    cache (the run's switches are None, and numba prunes those branches before typing). A
    second process then compiles nothing (counted by numba's compile events)."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "TETHERNET_CACHE_DIR": ""}
    p = subprocess.run([sys.executable, "-m", "tethernet", "run", "deployment",
                        "--no-figures", "--set", "duration=0.05", "--out",
                        str(tmp_path / "run")], capture_output=True, text=True, env=env,
                       timeout=900)
    assert p.returncode == 0, p.stderr
    assert p.stderr.startswith("compiling the dopri5 kernels once")
    (folder,) = (tmp_path / "cache").glob("kernels-*")
    cached = {f.name.split("-")[0] for f in folder.glob("*.nbi")}
    assert {"drive.advance", "rhs.rhs"} <= cached
    unused = {name for name in cached
              if name.startswith(("verlet.", "rkc.", "geometry.mesh", "lines."))
              or "parallel" in name or name in {"geometry.shape_contact", "bodies.body_point",
                                                "bodies.free_body_rates",
                                                "bodies.body_kinetic_energy",
                                                "bodies.normalise_orientations"}}
    assert not unused
    code = ("from numba.core import event\n"
            "from tethernet.drivers.compiled import compile_kernels\n"
            "with event.install_recorder('numba:compile') as rec:\n"
            "    compile_kernels('dopri5')\n"
            "print(len(rec.buffer))")
    again = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           env=env, timeout=300)
    assert again.returncode == 0, again.stderr
    assert again.stdout.split() == ["0"]


PAPER_SCENARIOS = ("deployment", "capture", "capture-large", "capture-large-21",
                   "capture-large-41", "capture-large-broadside", "free-flight", "ground-impact")
EXTENDED_SCENARIOS = ("capture-closing", "capture-envisat", "capture-free", "capture-tow",
                      "capture-tow-orbit", "capture-tow-rigid", "capture-tumbling")


def test_only_the_capture_systems_scenarios_compile_its_model():
    """The paper's scenarios run on the kernels of the paper's net (the ``extended`` switch
    None); those with a shape beyond the cylinder, a moving body, the closing mechanism or the
    tether on the capture system's; and so does a paper scenario given any one of these. Only
    those with a sphere, a box or a mesh compile those shapes' contact (``shaped``)."""
    from tethernet.model.scenario import builtin_names, load_scenario

    assert set(PAPER_SCENARIOS) | set(EXTENDED_SCENARIOS) == set(builtin_names())
    assert not any(load_scenario(name).is_extended() for name in PAPER_SCENARIOS)
    assert all(load_scenario(name).is_extended() for name in EXTENDED_SCENARIOS)
    sphere = {"type": "sphere", "center": [0.0, 0.0, -1.0], "radius": 0.5}
    for overrides in ({"closing.enabled": True}, {"tether.enabled": True},
                      {"debris": [sphere]}, {"debris": [{**sphere, "type": "cylinder",
                                                         "height": 1.0, "motion": "free",
                                                         "mass": 100.0}]}):
        assert load_scenario("capture", overrides).is_extended(), overrides
    shaped = {name for name in builtin_names() if load_scenario(name).has_shapes()}
    assert shaped == {"capture-envisat", "capture-tow-rigid"}
    assert load_scenario("capture", {"debris": [sphere]}).has_shapes()


def test_a_system_beyond_its_scenarios_declared_model_is_refused(monkeypatch):
    """A run whose System has lines or moving bodies that its scenario does not declare would
    lose them in the paper's kernels: the switches refuse it before any work."""
    from tethernet.drivers.buffers import model_switches
    from tethernet.model.scenario import Scenario, load_scenario

    model = assemble(load_scenario("capture-tow-rigid"))
    assert model_switches(model)[3:] == (True, True)
    monkeypatch.setattr(Scenario, "has_shapes", lambda self: False)
    with pytest.raises(RuntimeError, match="other than the cylinder"):
        model_switches(model)
    model = assemble(load_scenario("capture-tow"))
    assert model_switches(model)[3:] == (True, None)
    monkeypatch.setattr(Scenario, "is_extended", lambda self: False)
    with pytest.raises(RuntimeError, match="beyond the paper's model"):
        model_switches(model)


@pytest.mark.parametrize("method", ["dopri5", pytest.param("semi-implicit",
                                                            marks=pytest.mark.slow),
                                    pytest.param("imex", marks=pytest.mark.slow)])
def test_pauses_change_nothing(tmp_path, monkeypatch, method):
    """The stepper returning to Python after every few steps (and the samples written at
    each return) gives the same run, bit for bit, as the default pauses: same steps, same
    samples, same contact events."""
    overrides = {"duration": 2.0, "integrator.method": method}
    plain = tethernet.run("capture", overrides, out=tmp_path / "plain")
    monkeypatch.setattr(compiled, "PAUSE_INTERVAL_S", 2e-3)  # hundreds of pauses
    monkeypatch.setattr(compiled, "FLUSH_INTERVAL_S", 0.05)
    paused = tethernet.run("capture", overrides, out=tmp_path / "paused")
    for key in ("steps_accepted", "steps_rejected", "rhs_evaluations", "thread_snaps"):
        assert paused.summary[key] == plain.summary[key], key
    assert paused.summary["events"] == plain.summary["events"]
    np.testing.assert_array_equal(paused.time, plain.time)
    np.testing.assert_array_equal(paused.node_position, plain.node_position)
    np.testing.assert_array_equal(paused.energy, plain.energy)
    _assert_same_events(paused.contact_events, plain.contact_events)


@pytest.mark.slow
def test_a_one_row_event_log_grows_instead_of_stalling(tmp_path, ground_impact_run):
    """``output.event_log_capacity = 1`` with many contacts at once (the net landing flat):
    the log grows (it used to loop forever at its first full flush), and the run is the
    default run (watchdog: a subprocess with a timeout)."""
    out = tmp_path / "one-row"
    p = subprocess.run([sys.executable, "-m", "tethernet", "run", "ground-impact", "-q",
                        "--no-figures", "--out", str(out), "--set",
                        "output.event_log_capacity=1"], capture_output=True, text=True,
                       timeout=240)
    assert p.returncode == 0, p.stderr
    r = tethernet.load(out / "results.h5")
    assert r.summary["steps_accepted"] == ground_impact_run.summary["steps_accepted"]
    _assert_same_events(r.contact_events, ground_impact_run.contact_events)


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_the_run_at_once_and_keeps_its_samples(tmp_path, sig):
    """SIGINT or SIGTERM in the middle of the paper's capture: the run stops within a couple
    of seconds (the stepper pauses about every 0.2 s), exits 128 + the signal's number with one
    line and no traceback, and its file keeps the samples up to that time, marked
    ``interrupted``."""
    out = tmp_path / "capture"
    p = subprocess.Popen([sys.executable, "-m", "tethernet", "run", "capture", "-q",
                          "--no-figures", "--out", str(out)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    results = out / "results.h5"
    deadline = time.monotonic() + 240
    while not results.exists() and time.monotonic() < deadline and p.poll() is None:
        time.sleep(0.05)
    time.sleep(1.5)
    assert p.poll() is None, p.communicate()
    sent = time.monotonic()
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    waited = time.monotonic() - sent
    assert p.returncode == 128 + sig, err
    assert waited < 5.0
    assert "Traceback" not in err and err.strip().count("\n") == 0, err
    assert f"by {signal.Signals(sig).name}" in err
    r = tethernet.load(results)
    assert r.summary["status"] == "interrupted"
    assert 0.0 < r.time[-1] < 8.0
    assert r.summary["simulated_time_s"] >= r.time[-1]
    assert len(r.time) == len(r.node_position) == len(r.energy)


def test_kernels_that_take_the_model_tuples_are_entries_or_internal():
    """The Python-callable kernels that take the model's state tuples are exactly the entries
    of steppers/drive.py, and they refuse a tuple that is not a reference (before numba would
    compile a variant by value); every other such kernel has no Python wrapper and, called
    from Python, raises a TypeError that says so (numba itself would crash)."""
    import importlib
    import pkgutil

    import numpy as np
    from numba.core.registry import CPUDispatcher

    import tethernet.kernels as kernels
    from tethernet.kernels import MODEL_TUPLES
    from tethernet.kernels.rhs import rhs

    entries, internal = set(), set()
    for info in pkgutil.walk_packages(kernels.__path__, "tethernet.kernels."):
        for name, obj in vars(importlib.import_module(info.name)).items():
            if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == info.name:
                code = obj.py_func.__code__
                if MODEL_TUPLES & set(code.co_varnames[:code.co_argcount]):
                    internal_kernel = isinstance(obj, kernels._internal_dispatcher_class())
                    (internal if internal_kernel else entries).add(name)
    assert entries == {"advance", "evaluate", "sample"}
    assert {"rhs", "update_memory", "integrate_to", "record_sample"} <= internal
    with pytest.raises(TypeError, match="compiled code only"):
        rhs(0.0, np.zeros(3), np.zeros(3), None, None, None, None, None, None, None)
    model = assemble(tethernet.load_scenario("capture"))
    mem, work = new_memory_and_work(model)
    y = model.y0.copy()
    with pytest.raises(TypeError, match=r"mem must be a reference.*reference\(mem\)"):
        drive.evaluate(0.0, y, np.zeros_like(y), reference(model.system), mem,
                       reference(work), None, None, None)


class _Scalars(NamedTuple):
    x: float
    y: float


class _Inner(NamedTuple):
    a: np.ndarray
    b: np.ndarray


class _Outer(NamedTuple):
    n: int
    h: float
    values: np.ndarray
    inner: _Inner
    settings: _Scalars


@kernel
def _read_through(st):
    """Internal (``st`` is a model tuple's name): every kind of field, through a reference."""
    st.inner.b[1] = st.values.sum() + st.n + st.h + st.settings.y + st.inner.a[2]
    return st.inner.a.shape[0] + st.values.shape[0]


@kernel(entry=True)
def _entry_with_reference(st):
    return _read_through(st)


def test_a_reference_reads_every_field_and_writes_into_the_arrays():
    """``refs.reference``: the scalars, an array, a nested tuple of arrays (itself read as a
    reference) and one of scalars (by value) read as the tuple holds them, and an element
    written through the reference is written in the caller's array; the entry is compiled for
    the reference, not for the tuple by value. A field of another type is refused, and
    the tuples of the model all pass."""
    st = _Outer(3, 0.5, np.arange(4.0), _Inner(np.array([1.0, 2.0, 4.0]), np.zeros(2)),
                _Scalars(10.0, 20.0))
    assert _entry_with_reference(reference(st)) == 7
    assert st.inner.b[1] == 6.0 + 3 + 0.5 + 20.0 + 4.0 and st.inner.b[0] == 0.0
    (signature,) = _entry_with_reference.signatures
    assert isinstance(signature[0], TupleRef)
    assert signature[0].tuple_type.instance_class is _Outer
    with pytest.raises(TypeError, match="cannot be passed by reference"):
        reference(_Scalars(1.0, True))
    with pytest.raises(TypeError, match="named tuple"):
        reference((np.zeros(2), 1.0))
    model = assemble(tethernet.load_scenario("capture-tumbling",
                                             {"integrator.method": "semi-implicit"}))
    mem, work = new_memory_and_work(model)
    for tup in (model.system, mem, work, new_stepper(model), new_samples(model, 2)):
        assert reference(tup).words.size > len(tup)
