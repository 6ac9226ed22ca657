"""A cold compile on several cores: the kernels of a method compiled in worker processes, each
kernel once its callees are in the cache, by a plan recorded from a serial compile.

numba compiles in one thread (a process-wide lock), and a kernel's callees before the kernel
itself. But the kernels' cache (``kernels.CACHE``) is shared by every process of the user, and
a kernel whose callees are in it types and links them from there, without compiling them
again. So a method's kernels form a graph of tasks: a task compiles one kernel for the
signatures (argument types) the method needs, once the kernels it calls are compiled; tasks
whose callees are done run side by side in worker processes (docs/notes.md, "Compile time").

The signatures are those numba inferred in a serial compile, recorded with the callees of each
(the code libraries it links) in a *plan* per method, shipped with the package
(``plans/<variant>.json``, made by ``scripts/make_compile_plans.py``). The tiny warm-up run's
types are every run's (a run's arrays differ in size, never in type), so one plan serves
every scenario of the method. Whatever the plan leaves out or gets wrong (a kernel edited
since it was recorded) is compiled by the serial pass that always follows (the warm-up run in
``compiled.compile_kernels``), which then loads the rest from the cache: a plan can make a
cold compile faster, never wrong. The compiled code is the same whichever process compiles
it (LLVM is given the same module), so the results are the same bits.
"""

from __future__ import annotations

import base64
import collections
import contextlib
import importlib
import json
import os
import pickle
import subprocess
import sys
import threading
import time
import zlib
from importlib.metadata import version
from pathlib import Path
from typing import Callable

PLANS_DIR = Path(__file__).resolve().parent / "plans"
# the most worker processes: beyond about this many, the graph has no more tasks to run at once
MAX_WORKERS = 8
# TETHERNET_COMPILE_WORKERS=1 compiles in the process itself (no workers), N at most N workers
WORKERS_VARIABLE = "TETHERNET_COMPILE_WORKERS"


def variant_name(method: str, parallel: bool = False, extended: bool = False,
                 shaped: bool = False) -> str:
    """``dopri5``, ``dopri5-parallel``, ``dopri5-extended``, ``dopri5-parallel-shapes``, ...:
    the name of a compiled variant of a method (its cache marker and its plan): on all cores;
    with the capture system's model beyond the paper's net (``-extended``, the ``extended``
    switch, steppers/drive.py), and also the other debris shapes' contact (``-shapes``, the
    ``shaped`` switch)."""
    model = "-shapes" if shaped else "-extended" if extended else ""
    return f"{method}{'-parallel' if parallel else ''}{model}"


def _versions() -> dict:
    return {"numba": version("numba"), "numpy": version("numpy"),
            "python": f"{sys.version_info.major}.{sys.version_info.minor}"}


def available_workers() -> int:
    """The worker processes a planned compile may use: the cores this process may run on (at
    most :data:`MAX_WORKERS`, at most ``$TETHERNET_COMPILE_WORKERS``); 0 where that leaves one
    (the kernels then compile in this process)."""
    from ..model.system import process_cores  # here: a worker's start imports no model

    cores = process_cores()
    limit = os.environ.get(WORKERS_VARIABLE, "").strip()
    if limit:
        try:
            cores = min(cores, int(limit))
        except ValueError:
            raise ValueError(f"{WORKERS_VARIABLE}={limit!r}: an integer number of worker "
                             "processes (1: compile in the process itself)") from None
    workers = min(cores, MAX_WORKERS)
    return workers if workers > 1 else 0


def read_plan(path: Path) -> dict:
    return json.loads(Path(path).read_text())


def usable_plan(variant: str, folder: Path = PLANS_DIR) -> Path | None:
    """The plan file of ``variant`` (:func:`variant_name`), or None where there is none or it
    was recorded with other numba, numpy or Python versions (whose types may not unpickle, and
    whose signatures may differ)."""
    path = Path(folder) / f"{variant}.json"
    if not path.exists():
        return None
    return path if read_plan(path).get("versions") == _versions() else None


# ---------------------------------------------------------------------------------------------
# recording


@contextlib.contextmanager
def compilations():
    """Every compilation numba makes while the block runs, as it ends, into the yielded list:
    ``(dispatcher, argument types, own seconds)``, the seconds exclusive of the kernels it
    compiled in turn (numba's ``numba:compile`` events nest)."""
    from numba.core import event

    stack: list = []
    compiled: list = []

    class Listener(event.Listener):
        def on_start(self, ev):
            stack.append([time.perf_counter(), 0.0])

        def on_end(self, ev):
            t0, inner = stack.pop()
            seconds = time.perf_counter() - t0
            if stack:
                stack[-1][1] += seconds
            compiled.append((ev.data["dispatcher"], tuple(ev.data["args"]), seconds - inner))

    with event.install_listener("numba:compile", Listener()):
        yield compiled


@contextlib.contextmanager
def recording():
    """Record, while the block runs, every kernel of this package that numba compiles: the
    yielded list receives the plan's tasks (:func:`tasks_from`) when the block ends."""
    tasks: list = []
    with compilations() as compiled:
        yield tasks
    tasks.extend(tasks_from(compiled))


def _kernel_name(dispatcher) -> str:
    return f"{dispatcher.py_func.__module__}.{dispatcher.py_func.__qualname__}"


def tasks_from(compiled) -> list[dict]:
    """The plan's tasks from numba's compilations ``(dispatcher, args, own seconds)``, in the
    order they ended: one task per kernel of this package, with its signatures, the tasks of
    the kernels it links (``after``, indices into the list) and its own seconds; in an order
    where every task comes after those it needs."""
    ours = [(d, args, s) for d, args, s in compiled
            if d.py_func.__module__.startswith("tethernet.")]
    library_of = {}
    for d, args, _ in ours:
        result = d.overloads.get(args)
        if result is not None:
            library_of[id(result.library)] = _kernel_name(d)
    kernels: dict = collections.OrderedDict()
    for d, args, seconds in ours:
        task = kernels.setdefault(_kernel_name(d), {"signatures": [], "after": set(),
                                                    "seconds": 0.0})
        task["signatures"].append(tuple(args))
        task["seconds"] += seconds
        result = d.overloads.get(args)
        for library in (result.library._linking_libraries if result is not None else ()):
            callee = library_of.get(id(library))
            if callee is not None and callee != _kernel_name(d):
                task["after"].add(callee)
    # the order numba finished them in is one where callees come first, kernel by kernel; a
    # kernel compiled for two signatures is placed by its last, so sort explicitly
    order: list[str] = []
    placed: set = set()

    def place(name, trail=()):
        if name in placed:
            return
        if name in trail:
            raise ValueError(f"the kernels' calls form a cycle: {' -> '.join(trail + (name,))}")
        for callee in sorted(kernels[name]["after"]):
            place(callee, trail + (name,))
        placed.add(name)
        order.append(name)

    for name in kernels:
        place(name)
    index = {name: i for i, name in enumerate(order)}
    return [{"kernel": name, "signatures": kernels[name]["signatures"],
             "after": sorted(index[c] for c in kernels[name]["after"]),
             "seconds": round(kernels[name]["seconds"], 3)} for name in order]


def write_plan(variant: str, tasks: list[dict], folder: Path = PLANS_DIR) -> Path:
    """Write the plan of ``variant``: its tasks, each signature (a tuple of numba types) an
    index into ``signatures``, the list of them all pickled once (so that the types they share,
    such as the state tuples' references, are written once), compressed and in base64."""
    from ..kernels import source_fingerprint

    signatures = [args for task in tasks for args in task["signatures"]]
    blob = base64.b64encode(zlib.compress(pickle.dumps(signatures, protocol=4), 9)).decode()
    rows, at = [], 0
    for task in tasks:
        count = len(task["signatures"])
        rows.append({**task, "signatures": list(range(at, at + count))})
        at += count
    path = folder / f"{variant}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"variant": variant, "kernels": source_fingerprint(versions=False),
                                "versions": _versions(), "tasks": rows,
                                "signatures": blob}, indent=1) + "\n")
    return path


def plan_signatures(plan: dict) -> list[tuple]:
    """The plan's signatures (tuples of numba types), in the order its tasks index them."""
    return pickle.loads(zlib.decompress(base64.b64decode(plan["signatures"])))


# ---------------------------------------------------------------------------------------------
# compiling by the plan


def _compile_task(kernel: str, signatures: list[tuple]) -> tuple[float, list[str]]:
    """In a worker: compile ``kernel`` (``module.name``) for each of ``signatures`` (into the
    cache); return the seconds and the signatures' failures (a plan older than the kernels)."""
    module, name = kernel.rsplit(".", 1)
    t0 = time.perf_counter()
    failed = []
    try:
        dispatcher = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        return time.perf_counter() - t0, [f"{kernel}: {exc}"]
    for args in signatures:
        try:
            dispatcher.compile(args)
        except Exception as exc:  # noqa: BLE001 -- a stale signature; the serial pass decides
            failed.append(f"{kernel}: {type(exc).__name__}: {str(exc)[:200]}")
    return time.perf_counter() - t0, failed


def serve() -> None:
    """A worker (``python -m tethernet.drivers.compile_plan PLAN``): read task numbers of the
    plan file ``PLAN`` from stdin, one a line; compile each (:func:`_compile_task`) and answer
    on stdout, a line of JSON ``{"seconds": s, "failed": [...]}``."""
    plan = read_plan(Path(sys.argv[1]))
    signatures = plan_signatures(plan)
    for line in sys.stdin:
        task = plan["tasks"][int(line)]
        seconds, failed = _compile_task(task["kernel"],
                                        [signatures[k] for k in task["signatures"]])
        print(json.dumps({"seconds": seconds, "failed": failed}), flush=True)


def _ranks(tasks: list[dict]) -> list[float]:
    """Each task's seconds plus the longest chain of tasks waiting on it (its priority)."""
    waiting_on = collections.defaultdict(list)
    for i, task in enumerate(tasks):
        for j in task["after"]:
            waiting_on[j].append(i)
    rank = [0.0] * len(tasks)
    for i in reversed(range(len(tasks))):
        rank[i] = tasks[i]["seconds"] + max((rank[k] for k in waiting_on[i]), default=0.0)
    return rank


def compile_planned(path: Path, workers: int, cache_root: str,
                    progress: Callable[[str], None] | None = None) -> list[str]:
    """Compile the tasks of the plan file ``path`` in ``workers`` processes (:func:`serve`,
    started as commands of their own, so that nothing of this process's main module runs in
    them) into the cache under ``cache_root``, each task once those it needs are done, the
    longest chains first; returns the failures (a worker that dies fails its task: the serial
    pass that follows compiles whatever failed, module docstring)."""
    tasks = read_plan(path)["tasks"]
    rank = _ranks(tasks)
    needs = [set(task["after"]) for task in tasks]
    waiting_on = collections.defaultdict(list)
    for i, task in enumerate(tasks):
        for j in task["after"]:
            waiting_on[j].append(i)
    ready = [i for i in range(len(tasks)) if not needs[i]]
    state = {"running": 0, "done": 0}
    failed: list[str] = []
    turn = threading.Condition()
    t0 = time.perf_counter()
    env = {**os.environ, "TETHERNET_CACHE_DIR": cache_root}

    def finish(i: int, failures: list[str]) -> None:
        with turn:
            state["running"] -= 1
            state["done"] += 1
            failed.extend(failures)
            for k in waiting_on[i]:
                needs[k].discard(i)
                if not needs[k]:
                    ready.append(k)
            if progress is not None:
                progress(f"  compiled {state['done']} of {len(tasks)} kernels, "
                         f"{time.perf_counter() - t0:.0f} s "
                         f"({tasks[i]['kernel'].rsplit('.', 1)[1]})")
            turn.notify_all()

    def feed(worker: subprocess.Popen) -> None:
        while True:
            with turn:
                while not ready and state["running"]:
                    turn.wait()
                if not ready:
                    return
                ready.sort(key=lambda k: rank[k])
                i = ready.pop()
                state["running"] += 1
            answer = None
            try:
                worker.stdin.write(f"{i}\n")
                worker.stdin.flush()
                answer = json.loads(worker.stdout.readline() or "null")
            except (OSError, ValueError):
                pass
            if answer is None:  # the worker died: this task fails, the others go on
                finish(i, [f"{tasks[i]['kernel']}: the worker process ended"])
                return
            finish(i, answer["failed"])

    processes = [subprocess.Popen([sys.executable, "-m", __name__, str(path)],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                  stderr=subprocess.DEVNULL, text=True, env=env)
                 for _ in range(workers)]
    threads = [threading.Thread(target=feed, args=(p,), daemon=True) for p in processes]
    try:
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
    except BaseException:  # Ctrl-C, or a signal turned into an exception: stop them at once
        for process in processes:
            process.kill()
        raise
    finally:
        for process in processes:
            with contextlib.suppress(OSError):
                process.stdin.close()
        for process in processes:
            try:
                process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
    return failed


if __name__ == "__main__":
    serve()
