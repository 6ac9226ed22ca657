"""Never lose a run (issue 21): one run per output folder, a full disk, checksums, a killed
writer, one-line errors for bad files and folders, and settings that would hang or lie.

Every command runs in a subprocess under a timeout (a watchdog: a hang fails the test)."""

from __future__ import annotations

import os
import resource
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import h5py
import pytest

import tethernet
from tethernet import precheck
from tethernet.model.scenario import builtin_path, load_scenario, parse_override
from tethernet.results import ResultsFileError
from tethernet.rundir import RunFolderError, claimed

pytestmark = pytest.mark.slow  # every failure case in a process of its own

SHORT = ["--set", "duration=0.05", "--no-figures", "-q"]


def cli(*args, timeout=120, **kw):
    return subprocess.run([sys.executable, "-m", "tethernet", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, **kw)


def one_error_line(p) -> str:
    """The single stderr line of a refused command (no traceback)."""
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, p.stderr
    assert lines[0].startswith("error: "), lines[0]
    return lines[0]


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """A short complete deployment run's results.h5 (not to be modified: tests copy it)."""
    folder = tmp_path_factory.mktemp("finished") / "run"
    p = cli("run", "deployment", "--out", folder, *SHORT)
    assert p.returncode == 0, p.stderr
    return folder / "results.h5"


def copy_of(results: Path, tmp_path: Path) -> Path:
    target = tmp_path / "copy" / "results.h5"
    target.parent.mkdir()
    shutil.copy(results, target)
    return target


# -- 1. one run per output folder ---------------------------------------------------------

def test_folder_in_use_is_refused_at_once_naming_the_holder(tmp_path):
    """While another process holds the folder, a run into it refuses with one line naming
    the folder and that process, and touches nothing."""
    folder = tmp_path / "busy"
    with claimed(folder):
        p = cli("run", "deployment", "--out", folder, *SHORT)
        assert p.returncode == 2
        line = one_error_line(p)
        assert str(folder) in line and "in use" in line
        assert f"process {os.getpid()} on {socket.gethostname()}" in line
        assert sorted(f.name for f in folder.iterdir()) == [".lock"]


def test_two_runs_into_one_folder_the_first_survives(tmp_path):
    """The issue's case: a second run started while the first is running is refused, and the
    first completes with a readable file."""
    folder = tmp_path / "capture"
    first = subprocess.Popen([sys.executable, "-m", "tethernet", "run", "capture", "--out",
                              str(folder), "--set", "duration=5", "--no-figures", "-q"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while not (folder / "results.h5").exists():
            assert first.poll() is None and time.monotonic() < deadline, first.stderr.read()
            time.sleep(0.05)
        second = cli("run", "deployment", "--out", folder, *SHORT)
        assert first.poll() is None, "the first run ended too soon for the test to hold"
        assert second.returncode == 2
        assert f"process {first.pid} " in one_error_line(second)
        assert first.wait(timeout=120) == 0, first.stderr.read()
    finally:
        first.kill()
        first.wait()
    r = tethernet.load(folder / "results.h5")
    assert r.status == "complete" and r.time[-1] == pytest.approx(5.0)


def test_stale_lock_of_a_dead_process_does_not_block(tmp_path):
    """A killed run leaves its .lock behind; the kernel released its lock, so it blocks
    nothing."""
    folder = tmp_path / "stale"
    folder.mkdir()
    (folder / ".lock").write_text(f"999999999 on {socket.gethostname()}\n")
    p = cli("run", "deployment", "--out", folder, *SHORT)
    assert p.returncode == 0, p.stderr
    assert tethernet.load(folder / "results.h5").status == "complete"


def test_finished_run_is_kept_without_force_and_replaced_with_it(finished, tmp_path):
    """A folder holding a run is refused (the file is untouched) unless --force; --force
    replaces the results and removes the old figures and animation."""
    folder = copy_of(finished, tmp_path).parent
    before = (folder / "results.h5").read_bytes()
    p = cli("run", "deployment", "--out", folder, *SHORT)
    assert p.returncode == 2
    line = one_error_line(p)
    assert str(folder) in line and "status complete" in line and "--force" in line
    assert (folder / "results.h5").read_bytes() == before
    for stale in ("symmetric-groups.png", "energy.png", "capture.gif"):
        (folder / stale).write_bytes(b"old figure")
    (folder / "notes.txt").write_text("the user's own file")
    p = cli("run", "deployment", "--out", folder, *SHORT, "--force")
    assert p.returncode == 0, p.stderr
    assert sorted(f.name for f in folder.iterdir()) == [".lock", "notes.txt", "results.h5"]
    assert (folder / "results.h5").read_bytes() != before


def test_python_api_refuses_a_finished_folder_unless_forced(finished, tmp_path):
    folder = copy_of(finished, tmp_path).parent
    with pytest.raises(RunFolderError, match="force=True"):
        tethernet.run("deployment", {"duration": 0.05}, out=folder)
    r = tethernet.run("deployment", {"duration": 0.02}, out=folder, force=True)
    assert r.time[-1] == pytest.approx(0.02)


@pytest.mark.parametrize("kind", ["file", "below a file"])
def test_out_that_is_not_a_folder_is_one_line(kind, tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    out = afile if kind == "file" else afile / "sub"
    p = cli("run", "deployment", "--out", out, *SHORT)
    assert p.returncode == 2
    assert str(out) in one_error_line(p)


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into any folder")
def test_unwritable_out_is_one_line(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    p = cli("run", "deployment", "--out", locked / "run", *SHORT)
    assert p.returncode == 2
    assert "Permission denied" in one_error_line(p)


# -- 2. a full disk -----------------------------------------------------------------------

def _file_size_limit(nbytes: int):
    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a failed write, not a killed process
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, nbytes))
    return limit


def test_full_disk_ends_the_run_and_keeps_the_samples(tmp_path):
    """Under a 1.5 MB file-size limit (ulimit -f) the run stops with one line, exit code 3,
    and the file reads back up to the time the message names."""
    folder = tmp_path / "full"
    p = cli("run", "deployment", "--out", folder, "--set", "duration=1", "--set",
            "output.interval=0.001", "--set", "output.chunk_samples=20", "--no-figures", "-q",
            preexec_fn=_file_size_limit(1_500_000))
    assert p.returncode == 3, p.stderr
    line = one_error_line(p)
    assert line.startswith(f"error: no space left on device writing {folder / 'results.h5'}; "
                           "results up to t = ")
    kept = float(line.split(" t = ")[1].split()[0])
    r = tethernet.load(folder / "results.h5")
    assert r.status == "failed" and r.message == line[len("error: "):]
    assert 0.0 < kept < 1.0 and r.time[-1] == pytest.approx(kept)
    assert r.node_position.shape == (len(r.time), r.net["node_mass"].size, 3)


# -- 3. integrity -------------------------------------------------------------------------

def flip_bytes(path: Path, dataset: str, count: int = 64) -> None:
    """Invert ``count`` bytes in the middle of the first stored chunk of ``dataset``."""
    with h5py.File(path, "r") as f:
        info = f[dataset].id.get_chunk_info(0)
    assert info.size > count
    start = info.byte_offset + info.size // 2 - count // 2
    with open(path, "r+b") as fh:
        fh.seek(start)
        flipped = bytes(b ^ 0xFF for b in fh.read(count))
        fh.seek(start)
        fh.write(flipped)


def test_corrupted_samples_are_refused(finished, tmp_path):
    """Flipped bytes inside node_position fail its Fletcher32 checksum: load refuses them,
    and so does `tethernet plot`, with one line."""
    path = copy_of(finished, tmp_path)
    flip_bytes(path, "samples/node_position")
    r = tethernet.load(path)
    assert r.energy.shape[1] == 7  # the other datasets still read
    with pytest.raises(ResultsFileError, match="corrupt: /samples/node_position"):
        r.node_position
    p = cli("plot", path, "--figure", "snapshots", "--out", tmp_path / "s.png")
    assert p.returncode == 2
    assert "corrupt" in one_error_line(p)


def test_killed_run_is_reported_by_summary(tmp_path):
    """A run killed by SIGKILL leaves its file 'running': summary says its process is gone
    and what is kept, --strict exits 1, and the samples so far read back."""
    folder = tmp_path / "killed"
    run = subprocess.Popen([sys.executable, "-m", "tethernet", "run", "capture", "--out",
                            str(folder), "--set", "output.interval=0.001", "--set",
                            "output.chunk_samples=10", "--no-figures", "-q"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    path = folder / "results.h5"
    deadline = time.monotonic() + 60
    while not (path.exists() and path.stat().st_size > 200_000):
        assert run.poll() is None and time.monotonic() < deadline, run.stderr.read()
        time.sleep(0.02)
    run.kill()
    run.wait()
    p = cli("summary", path)
    assert p.returncode == 0, p.stderr
    assert "(running)" in p.stdout
    assert f"process {run.pid} on {socket.gethostname()} is gone" in p.stdout
    assert cli("summary", path, "--strict").returncode == 1
    r = tethernet.load(path)
    assert len(r.time) > 0 and r.node_position.shape[0] == len(r.time)


def test_strict_summary_of_a_complete_run_exits_0(finished):
    assert cli("summary", finished, "--strict").returncode == 0


# -- 4. one-line errors -------------------------------------------------------------------

def _bad_file(kind: str, finished: Path, tmp_path: Path) -> Path:
    path = tmp_path / "bad.h5"
    if kind == "missing":
        return path
    if kind == "folder":
        path.mkdir()
    elif kind == "not hdf5":
        path.write_text("not an HDF5 file\n")
    elif kind == "truncated":
        path.write_bytes(finished.read_bytes()[:4096])
    elif kind == "checksum":
        shutil.copy(finished, path)
        flip_bytes(path, "samples/node_position")
    return path


READERS = [["plot", "--figure", "snapshots", "--out", "out.png"], ["animate", "--out", "out.gif"],
           ["view", "--out", "out.html"], ["export", "--format", "mat", "--out", "out.mat"]]
KINDS = ["missing", "folder", "not hdf5", "truncated", "checksum"]


@pytest.mark.parametrize("command, kind", [
    *((["summary"], kind) for kind in KINDS[:-1]),  # summary reads no sample data
    *((command, kind) for command in READERS for kind in KINDS)])
def test_bad_results_file_is_one_line(command, kind, finished, tmp_path):
    """Every command that takes a results file: one line naming it, exit code 2."""
    path = _bad_file(kind, finished, tmp_path)
    p = cli(command[0], path, *command[1:], cwd=tmp_path)
    assert p.returncode == 2, p.stderr
    assert str(path) in one_error_line(p)


def test_plot_of_a_file_without_samples_is_one_line(finished, tmp_path):
    path = copy_of(finished, tmp_path)
    with h5py.File(path, "r+") as f:
        for ds in f["samples"].values():
            ds.resize(0, axis=0)
    p = cli("plot", path, "--figure", "energy")
    assert p.returncode == 2
    assert "holds no samples to plot" in one_error_line(p)


def test_broken_pipe_exits_quietly(tmp_path):
    """`tethernet run ... | head -1`: the reader is gone; no traceback, exit code 141."""
    p = subprocess.Popen([sys.executable, "-m", "tethernet", "run", "deployment", "--out",
                          str(tmp_path / "pipe"), *SHORT], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    p.stdout.close()  # before the run prints anything
    _, err = p.communicate(timeout=120)
    assert p.returncode == 141 and err == ""
    assert tethernet.load(tmp_path / "pipe" / "results.h5").status == "complete"


def test_scenarios_show_writes_only_the_toml(tmp_path):
    """`tethernet scenarios --show deployment > x.toml` is the scenario file itself."""
    p = cli("scenarios", "--show", "deployment")
    assert p.returncode == 0 and p.stderr == ""
    assert p.stdout == builtin_path("deployment").read_text()
    (tmp_path / "x.toml").write_text(p.stdout)
    assert load_scenario(tmp_path / "x.toml") == load_scenario("deployment")
    assert "deployment" in one_error_line(cli("scenarios", "--show", "nope"))


def test_bracket_index_override_is_the_dotted_one():
    """`--set 'debris.0.center[0]=1'` (the campaign files' syntax) = `debris.0.center.0=1`."""
    brackets = load_scenario("capture", dict([parse_override("debris.0.center[0]=0.25")]))
    dotted = load_scenario("capture", dict([parse_override("debris.0.center.0=0.25")]))
    assert brackets == dotted and brackets.debris[0].center[0] == 0.25


# -- 5. settings that would hang or lie: refused before work ------------------------------

@pytest.mark.parametrize("scenario, settings, expected", [
    ("deployment", ["integrator.max_step=1e-14"],
     "integrator.max_step = 1e-14 is not allowed: expected a number >= integrator.min_step"),
    ("deployment", ["duration=1e300"], "duration = 1e+300 s"),
    ("deployment", ["output.interval=1e-9"], "output.interval = 1e-09 s gives 2.5e+09 samples"),
    ("deployment", ["net.nodes_per_side=10000"], "net.nodes_per_side = 10000 gives"),
    ("deployment", ["output.chunk_samples=1000000000"],
     "output.chunk_samples = 1000000000 buffers that many samples"),
    ("capture", ["integrator.method=semi-implicit",
                 "integrator.semi_implicit.time_step=1e-3"],
     "beyond the semi-implicit stability bound 2 / omega_max = 0.0001434 s"),
])
def test_setting_that_would_hang_or_lie_is_refused(scenario, settings, expected, tmp_path):
    sets = [arg for s in settings for arg in ("--set", s)]
    p = cli("run", scenario, *sets, "--out", tmp_path / "run", "--no-figures", "-q",
            timeout=60)
    assert p.returncode == 2
    assert expected in one_error_line(p)
    assert not (tmp_path / "run").exists()


def test_samples_beyond_the_free_disk_are_refused(monkeypatch, tmp_path):
    """The deployment's 2502 samples of 40 nodes and 64 threads (3176 bytes each) do not fit
    100 kB of disk; 0.02 s of it does."""
    monkeypatch.setattr(precheck, "_free_disk", lambda folder: 100_000)
    with pytest.raises(tethernet.ScenarioError, match=r"about 0\.00795 GB on disk \(2502 samples "
                       r"of 3176 bytes\), more than the 0\.0001 GB free .*output\.interval"):
        precheck.check_resources(load_scenario("deployment"), tmp_path)
    precheck.check_resources(load_scenario("deployment", {"duration": 0.02}), tmp_path)
