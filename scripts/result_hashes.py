"""The proof that a change changes no result: run named cases and record, per case, the run
summary (accepted and rejected steps, right-hand sides, events, energy balance, ...) and the
SHA-256 of every dataset of its results file; then compare two such records.

    python scripts/result_hashes.py record before.json              # every case
    python scripts/result_hashes.py record after.json deployment capture-hc
    python scripts/result_hashes.py compare before.json after.json

Run ``record`` once at the commit before the change and once after it, on the same machine,
each with an empty kernel cache (``TETHERNET_CACHE_DIR=$(mktemp -d)``), for example the
commit before in a ``git worktree`` with ``PYTHONPATH=<worktree>/src``. ``compare`` prints
what differs and exits 1 if anything does. The cases are the benchmark cases of the paper's
net and the capture system's scenarios, cut short where a whole run takes minutes
(docs/notes.md keeps the proofs made with it).
"""

from __future__ import annotations

import hashlib
import json
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

CASES: dict[str, tuple[str, dict]] = {
    "deployment": ("deployment", {}),
    "capture-hc": ("capture", {}),
    "capture-hc-nofriction": ("capture", {"contact.friction": "none"}),
    "capture-hc-rkc": ("capture", {"integrator.method": "dopri5-rkc"}),
    "capture-hc-semi": ("capture", {"integrator.method": "semi-implicit"}),
    "capture-hc-imex": ("capture", {"integrator.method": "imex"}),
    "capture-free": ("capture-free", {}),
    "capture-tumbling": ("capture-tumbling", {}),
    "capture-linear": ("capture", {"contact.normal": "linear"}),
    "capture-tow": ("capture-tow", {"duration": 10.0}),
    "capture-tow-orbit": ("capture-tow-orbit", {"duration": 6.0}),
    "capture-tow-rigid": ("capture-tow-rigid", {"duration": 20.0}),
    "capture-envisat": ("capture-envisat", {"duration": 2.2}),
    "capture-closing": ("capture-closing", {"duration": 5.0}),
    "capture-closing-pulleys": ("capture-closing", {"duration": 5.0,
                                                    "closing.pulley_friction": 0.2}),
}
# summary entries that are timings, not results
TIMINGS = ("wall_time_s", "compile_time_s")


def dataset_hashes(path: Path) -> dict[str, str]:
    """The SHA-256 of every dataset's bytes in the HDF5 file ``path``, by its name."""
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                value = obj[()]
                data = (np.ascontiguousarray(value).tobytes() if isinstance(value, np.ndarray)
                        else repr(value).encode())
                out[name] = hashlib.sha256(data).hexdigest()
        f.visititems(visit)
    return out


def record(path: Path, names: list[str]) -> None:
    from tethernet.runner import run

    unknown = [n for n in names if n not in CASES]
    if unknown:
        raise SystemExit(f"unknown case(s) {', '.join(unknown)}: one of {', '.join(CASES)}")
    cases = {}
    for name in names or list(CASES):
        scenario, overrides = CASES[name]
        with tempfile.TemporaryDirectory() as folder:
            t0 = time.perf_counter()
            summary = run(scenario, overrides, out=Path(folder) / "run").summary
            cases[name] = {
                "summary": {k: v for k, v in summary.items() if k not in TIMINGS},
                "datasets": dataset_hashes(Path(folder) / "run" / "results.h5")}
        print(f"{name}: {summary['steps_accepted']} / {summary['steps_rejected']} steps, "
              f"{summary['rhs_evaluations']} right-hand sides, "
              f"{len(cases[name]['datasets'])} datasets ({time.perf_counter() - t0:.1f} s)",
              flush=True)
        path.write_text(json.dumps(cases, indent=1, default=str) + "\n")


def compare(before: Path, after: Path) -> int:
    a, b = json.loads(before.read_text()), json.loads(after.read_text())
    differ = 0
    for name in sorted(set(a) | set(b)):
        if name not in a or name not in b:
            print(f"{name}: only in {after if name in b else before}")
            differ += 1
            continue
        sa, sb = a[name]["summary"], b[name]["summary"]
        summary = sorted(k for k in set(sa) | set(sb) if sa.get(k) != sb.get(k))
        da, db = a[name]["datasets"], b[name]["datasets"]
        datasets = sorted(k for k in set(da) | set(db) if da.get(k) != db.get(k))
        same = not summary and not datasets
        print(f"{name}: {'the same' if same else 'DIFFERENT'} ({sb.get('steps_accepted')} / "
              f"{sb.get('steps_rejected')} steps, {len(db)} datasets)"
              + (f"; summary: {', '.join(summary)}" if summary else "")
              + (f"; datasets: {', '.join(datasets)}" if datasets else ""))
        differ += not same
    print("all the same" if not differ else f"{differ} case(s) differ")
    return int(bool(differ))


def main(argv: list[str]) -> int:
    if len(argv) >= 2 and argv[0] == "record":
        record(Path(argv[1]), argv[2:])
        return 0
    if len(argv) == 3 and argv[0] == "compare":
        return compare(Path(argv[1]), Path(argv[2]))
    raise SystemExit(__doc__)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
