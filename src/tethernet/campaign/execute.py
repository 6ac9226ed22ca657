"""Run a campaign: one capture per design point, on a process pool, a Dask cluster or serially.

The campaign folder::

    OUT/campaign.json           the campaign (resolved base scenario, parameters) and its
                                design points, written before the first run
    OUT/rows/run-000012.json    one small file per finished run (ok or failed), written
                                atomically by the parent as each run ends
    OUT/summary.nc, summary.csv the table of every finished run, rebuilt from the rows at the
                                end of each invocation (also after an interruption)
    OUT/runs/run-000012/        the run's results.h5, only with ``keep_runs``

Resuming: a second invocation on the same folder runs only the design points that have no
row file; it refuses a folder whose campaign.json records a different campaign. A run that
fails (a bad sample: ScenarioError; an integration failure: IntegrationError; any other
exception) is a finished run with its error recorded; it is not retried. A worker process
that dies (a crash, the OOM killer) breaks a process pool: the runs it held are retried one at
a time in a fresh single-worker pool, and the one that kills it again is recorded as failed.

Workers run one numba thread each (``NUMBA_NUM_THREADS=1`` in their environment, set before
they import numba) and load the kernels from numba's on-disk cache, filled once by
:func:`tethernet.drivers.compiled.compile_kernels` in the parent before any worker starts.
"""

from __future__ import annotations

import json
import logging
import math
import multiprocessing
import os
import re
import shutil
import signal
import sys
import tempfile
import time
import traceback
from collections import deque
from concurrent.futures import (FIRST_COMPLETED, CancelledError, Executor, Future,
                                ProcessPoolExecutor, wait)
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Callable

from .design import design_points
from .metrics import failed_metrics, run_metrics
from .spec import Campaign, CampaignError, run_overrides

log = logging.getLogger(__name__)

EXECUTORS = ("process", "dask", "serial")
WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
              "MKL_NUM_THREADS": "1"}
MANIFEST = "campaign.json"
ROWS = "rows"
RUNS = "runs"


# -- one run (in a worker) -----------------------------------------------------------------

def run_name(run: int) -> str:
    return f"run-{run:06d}"


_KEPT = re.compile(r" \(results so far kept in .*\)$")


def execute_run(task: dict[str, Any]) -> dict[str, Any]:
    """Worker: run one design point and return its table row (never raises for a bad run)."""
    from ..model.scenario import ScenarioError
    from ..runner import IntegrationError, run

    t0 = time.perf_counter()
    row = {"run": task["run"], "sample": task["sample"], "values": task["values"],
           "overrides": task["overrides"]}
    keep = task.get("keep_dir")
    out = Path(keep) if keep else Path(tempfile.mkdtemp(
        prefix=f"tethernet-{run_name(task['run'])}-"))
    try:
        # a kept folder of an unfinished point (a resumed campaign) is run again
        results = run(task["base"], overrides=task["overrides"], out=out, raise_on_failure=True,
                      force=True)
        row.update(run_metrics(results))
        row["status"], row["error"] = "ok", ""
    except (ScenarioError, IntegrationError) as exc:
        row.update(failed_metrics())
        message = str(exc)
        if not keep:  # the temporary folder is gone; keep the table free of its name
            message = _KEPT.sub(" (results not kept: rerun with --keep-runs)", message)
        row["status"], row["error"] = type(exc).__name__, message
    except Exception as exc:  # a bug or a resource failure: recorded, the campaign goes on
        row.update(failed_metrics())
        row["status"], row["error"] = type(exc).__name__, str(exc) or repr(exc)
        row["traceback"] = traceback.format_exc()
    finally:
        if not keep:
            shutil.rmtree(out, ignore_errors=True)
    row["wall_time_s"] = time.perf_counter() - t0
    return row


def error_row(task: dict[str, Any], exc: BaseException | str, status: str | None = None):
    """The row of a run that produced no row of its own (its worker died, it was killed)."""
    row = {"run": task["run"], "sample": task["sample"], "values": task["values"],
           "overrides": task["overrides"], **failed_metrics()}
    row["status"] = status or type(exc).__name__
    row["error"] = exc if isinstance(exc, str) else (str(exc) or repr(exc))
    row["wall_time_s"] = math.nan
    return row


# -- executors -----------------------------------------------------------------------------

class SerialExecutor(Executor):
    """Runs each task in this process when it is submitted (debugging, tiny campaigns)."""

    def submit(self, fn, /, *args, **kwargs):
        f: Future = Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except Exception as exc:
            f.set_exception(exc)
        return f


@contextmanager
def _environ(values: dict[str, str]):
    old = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _watch_parent(parent: int) -> None:
    """Exit when the parent is gone (killed with SIGKILL: nothing else would stop us, as every
    worker holds the task queue's write end)."""
    while True:
        time.sleep(1.0)
        if os.getppid() != parent:
            os._exit(1)


def _loadable(tasks: list[dict]):
    """The scenarios of the tasks that load (a bad point fails in its own run, not here)."""
    from ..model.scenario import ScenarioError, load_scenario

    for t in tasks:
        try:
            yield load_scenario(t["base"], t["overrides"])
        except ScenarioError:
            continue


def _init_worker(parent: int) -> None:
    """Process-pool initializer: no Ctrl-C tracebacks (the parent stops us), exit with the
    parent, one numba thread (already in the environment, inherited from the parent), kernels
    loaded from the cache."""
    import threading

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True,
                     name="watch-parent").start()
    os.environ.update(WORKER_ENV)
    from ..drivers.compiled import compile_kernels

    compile_kernels()


def _abort_pool(pool: ProcessPoolExecutor) -> None:
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in processes:
        if p.is_alive():
            p.terminate()
    for p in processes:
        p.join(timeout=5)


@contextmanager
def process_executor(workers: int):
    """A spawn-context process pool of ``workers`` single-threaded workers."""
    with _environ(WORKER_ENV):
        pool = ProcessPoolExecutor(max_workers=workers,
                                   mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_init_worker, initargs=(os.getpid(),))
        try:
            yield pool
        except BaseException:
            _abort_pool(pool)
            raise
        pool.shutdown(wait=True)


@contextmanager
def dask_executor(scheduler: str | None, workers: int | None):
    """A ``concurrent.futures`` executor on a Dask cluster (``Client(address).get_executor()``).

    ``scheduler``, else ``DASK_SCHEDULER_ADDRESS``; with neither, a LocalCluster of
    ``workers`` single-threaded worker processes is started for the campaign. Yields
    ``(executor, threads in the cluster)``.
    """
    try:
        import distributed
    except ImportError as exc:
        raise CampaignError("--executor dask needs the optional dependency 'distributed': "
                            "pip install -e \".[dask]\"") from exc
    address = scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS")
    cluster = None
    if not address:
        with _environ(WORKER_ENV):
            cluster = distributed.LocalCluster(n_workers=workers or os.cpu_count() or 1,
                                               threads_per_worker=1, processes=True,
                                               dashboard_address=None)
        address = cluster.scheduler_address
    client = distributed.Client(address)
    executor = client.get_executor(pure=False)
    try:
        yield executor, max(1, sum(client.nthreads().values()))
    except BaseException:
        executor.shutdown(wait=False)
        raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _drain(executor: Executor, tasks: list[dict], window: int, on_row: Callable,
           on_flight: Callable, worker: Callable) -> tuple[list[dict], list[dict]]:
    """Run ``tasks`` with at most ``window`` in flight; ``on_row(row)`` as each ends.

    Returns ``(lost, unsubmitted)``: the tasks in flight when a process pool broke, and those
    not yet submitted then (both empty unless it broke).
    """
    queue = deque(tasks)
    pending: dict[Future, dict] = {}
    lost: list[dict] = []
    broken = False
    while True:
        while not broken and queue and len(pending) < window:
            task = queue.popleft()
            try:
                pending[executor.submit(worker, task)] = task
            except BrokenProcessPool:
                queue.appendleft(task)
                broken = True
        on_flight(len(pending))
        if not pending:
            break
        done, _ = wait(list(pending), return_when=FIRST_COMPLETED)
        for f in done:
            task = pending.pop(f)
            try:
                row = f.result()
            except BrokenProcessPool:
                lost.append(task)
                broken = True
                continue
            except CancelledError:
                lost.append(task)
                continue
            except Exception as exc:  # e.g. distributed's KilledWorker
                row = error_row(task, exc)
            on_row(row)
    return lost, list(queue)


def _run_tasks(tasks: list[dict], kind: str, workers: int | None, scheduler: str | None,
               on_row: Callable, on_flight: Callable[[int, int], None],
               worker: Callable) -> None:
    if kind == "serial":
        _drain(SerialExecutor(), tasks, 1, on_row, lambda n: on_flight(n, 1), worker)
        return
    if kind == "dask":
        with dask_executor(scheduler, workers) as (ex, slots):
            window = workers or len(tasks)
            lost, rest = _drain(ex, tasks, window, on_row, lambda n: on_flight(n, slots), worker)
        if lost or rest:
            log.warning("%d runs were cancelled by the Dask cluster: rerun the campaign to do "
                        "them", len(lost) + len(rest))
        return
    n = max(1, min(workers or os.cpu_count() or 1, len(tasks)))
    _process_tasks(tasks, n, on_row, on_flight, worker)


def _process_tasks(tasks: list[dict], n: int, on_row: Callable, on_flight: Callable,
                   worker: Callable, limit: int = 3) -> None:
    """Run ``tasks`` on a pool of ``n`` processes. When a worker dies (a crash, the OOM
    killer) the pool breaks: the runs it held are rerun one at a time, each in a fresh
    one-worker pool, and a run whose worker dies again is recorded as failed (``WorkerDied``).
    When ``limit`` runs in a row die alone, with no run succeeding in between, the workers die
    whatever they run (their environment): the campaign stops and records none of them."""
    dead: list[dict] = []

    def ran(row: dict) -> None:
        flush()
        on_row(row)

    def flush() -> None:
        for task in dead:
            on_row(error_row(task, "the worker process running it died (twice)",
                             "WorkerDied"))
        dead.clear()

    remaining = tasks
    while remaining:
        with process_executor(n) as pool:
            lost, remaining = _drain(pool, remaining, 2 * n, ran, lambda k: on_flight(k, n),
                                     worker)
        queue = lost
        while queue:
            with process_executor(1) as pool:
                culprit, queue = _drain(pool, queue, 1, ran, lambda k: on_flight(k, 1), worker)
            dead.extend(culprit)
            if len(dead) >= limit:
                raise CampaignError(
                    f"worker processes died on {len(dead)} runs in a row, each run alone in a "
                    "fresh worker: the workers cannot run (try --executor serial to see the "
                    "error); rerun to resume")
    flush()


# -- the campaign --------------------------------------------------------------------------

def _normal(obj):
    """JSON round trip, so comparisons see what a file would hold."""
    return json.loads(json.dumps(obj))


def _write_json(path: Path, obj) -> None:
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    tmp.write_text(json.dumps(obj, indent=1))
    os.replace(tmp, path)


def prepare(campaign: Campaign, out: Path) -> dict[str, Any]:
    """Create (or check, when resuming) ``out/campaign.json``; return the manifest."""
    from .. import __version__

    out.mkdir(parents=True, exist_ok=True)
    (out / ROWS).mkdir(exist_ok=True)
    points = _normal(design_points(campaign))
    identity = _normal(campaign.identity())
    path = out / MANIFEST
    if path.is_file():
        try:
            old = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise CampaignError(f"{path} is unreadable ({exc}): delete the folder to start "
                                "over, or use another --out") from exc
        previous = old.get("campaign", {})
        for key in identity:
            if previous.get(key) != identity[key]:
                raise CampaignError(
                    f"{out} holds a different campaign ({key} differs from {campaign.source}"
                    "): use another --out, or delete the folder to start over")
        if old.get("points") != points:
            log.warning("%s: this installation samples the design differently from the one "
                        "that started the campaign; resuming with the recorded design points",
                        out)
        return old
    manifest = {"format": 1, "name": campaign.name, "description": campaign.description,
                "scenario": campaign.scenario, "source": campaign.source,
                "tethernet_version": __version__, "total_runs": campaign.total_runs,
                "campaign": identity, "parameters": identity["parameters"],
                "text": campaign.text, "points": points}
    _write_json(path, manifest)
    return manifest


def read_rows(out: Path) -> dict[int, dict]:
    """The finished runs' rows of a campaign folder, by run number."""
    rows = {}
    for p in sorted((out / ROWS).glob("run-*.json")):
        try:
            row = json.loads(p.read_text())
        except (OSError, ValueError):
            log.warning("%s is unreadable: the run will be redone", p)
            continue
        rows[int(row["run"])] = row
    return rows


def default_out(campaign: Campaign) -> Path:
    return Path("runs") / "campaigns" / campaign.name


def run_campaign(campaign: Campaign, out: str | Path | None = None, executor: str = "process",
                 workers: int | None = None, scheduler: str | None = None,
                 keep_runs: bool = False, progress: bool | None = None, stream=None,
                 worker: Callable[[dict], dict] = execute_run) -> dict[str, Any]:
    """Run every design point of ``campaign`` that ``out`` has no row for; write the table.

    Parameters
    ----------
    executor
        ``process`` (a local process pool, ``workers`` processes, default one per core),
        ``dask`` (a Dask cluster at ``scheduler`` or ``DASK_SCHEDULER_ADDRESS``; a local one
        of ``workers`` processes when neither is given) or ``serial`` (in this process).
    keep_runs
        Keep each run's results file under ``out/runs/`` (on a remote Dask cluster ``out``
        must then be on a file system the workers share).
    progress
        Show a progress bar (default: when ``stream`` is a terminal).

    Returns
    -------
    dict
        ``out``, ``total``, ``executed`` (runs done by this call), ``ok``, ``failed``,
        ``tables`` (paths), ``elapsed_s``, ``interrupted``.
    """
    if executor not in EXECUTORS:
        raise CampaignError(f"executor = {executor!r} is not allowed: expected one of "
                            + ", ".join(EXECUTORS))
    if workers is not None and workers < 1:
        raise CampaignError(f"workers = {workers} is not allowed: expected an integer >= 1")
    out = Path(out) if out is not None else default_out(campaign)
    manifest = prepare(campaign, out)
    rows = read_rows(out)
    points = manifest["points"]
    todo = [p for p in points if p["run"] not in rows]
    tasks = []
    for p in todo:
        keep_dir = str((out / RUNS / run_name(p["run"])).resolve()) if keep_runs else None
        tasks.append({"run": p["run"], "sample": p["sample"], "values": p["values"],
                      "overrides": run_overrides(campaign, p["values"]),
                      "base": campaign.base, "keep_dir": keep_dir})

    stream = stream if stream is not None else sys.stderr
    if progress is None:
        progress = hasattr(stream, "isatty") and stream.isatty()
    counts = {"ok": sum(r["status"] == "ok" for r in rows.values())}
    counts["failed"] = len(rows) - counts["ok"]
    executed = 0
    from tqdm import tqdm

    bar = tqdm(total=len(points), initial=len(rows), unit="run", desc=campaign.name,
               file=stream, disable=not progress, dynamic_ncols=True, smoothing=0.05)

    flight = {"running": 0}

    def postfix() -> str:
        return f"ok={counts['ok']} failed={counts['failed']} running={flight['running']}"

    def on_row(row: dict) -> None:
        nonlocal executed
        _write_json(out / ROWS / f"{run_name(row['run'])}.json", row)
        rows[row["run"]] = row
        executed += 1
        if row["status"] == "ok":
            counts["ok"] += 1
        else:
            counts["failed"] += 1
            text = f"run {row['run']}: {row['status']}: {row['error']}"
            if progress:
                bar.write(text[:300])
            log.info(text)
        flight["running"] = max(0, flight["running"] - 1)
        bar.set_postfix_str(postfix(), refresh=False)
        bar.update(1)

    def on_flight(in_flight: int, slots: int) -> None:
        flight["running"] = min(in_flight, slots)
        bar.set_postfix_str(postfix(), refresh=True)

    t0 = time.perf_counter()
    interrupted = False
    try:
        stop_on_sigterm = _sigterm_as_interrupt()
    except ValueError:  # not the main thread: leave signals alone
        stop_on_sigterm = None
    try:
        if tasks:
            from ..drivers.compiled import compile_for

            # fill the kernels' cache once, for every method the runs use, before any worker
            compile_for(_loadable(tasks))
            _run_tasks(tasks, executor, workers, scheduler, on_row, on_flight, worker)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if stop_on_sigterm is not None:
            signal.signal(signal.SIGTERM, stop_on_sigterm)
        bar.close()
        tables = write_table_of(manifest, rows, out)
    elapsed = time.perf_counter() - t0
    return {"out": out, "total": len(points), "executed": executed, "ok": counts["ok"],
            "failed": counts["failed"], "done": len(rows), "tables": tables,
            "elapsed_s": elapsed, "interrupted": interrupted}


def _sigterm_as_interrupt():
    """Make SIGTERM stop the campaign as Ctrl-C does (workers stopped, table written); return
    the previous handler."""
    def handler(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    return signal.signal(signal.SIGTERM, handler)


def write_table_of(manifest: dict, rows: dict[int, dict], out: Path) -> list[Path]:
    from .table import write_table

    return write_table(manifest, list(rows.values()), out)
