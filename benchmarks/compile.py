"""Where a cold compile goes: the kernels of one method compiled with an empty cache, and the
seconds each took, exclusive of the kernels it compiled in turn (numba's ``numba:compile``
events), with LLVM's share (optimisation and machine code, per code library).

    python benchmarks/compile.py                  # dopri5
    python benchmarks/compile.py --method semi-implicit --top 30
    python benchmarks/compile.py --extended       # the capture system's variant (--shapes)

The cache is a fresh temporary folder, so the figures are those of a first run on a new
machine; nothing of the user's cache is read or written (docs/notes.md, "Compile time"). The
kernels compile in this process (``TETHERNET_COMPILE_WORKERS=1``), so that every compilation
is seen and timed here, as the plans of a compile on several cores are recorded.
"""

from __future__ import annotations

import argparse
import collections
import os
import tempfile
import time


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--method", default="dopri5",
                   help="integrator.method: dopri5, dopri5-rkc or semi-implicit")
    p.add_argument("--parallel", action="store_true", help="the parallel variant")
    p.add_argument("--extended", action="store_true",
                   help="the capture system's variant (moving bodies, lines)")
    p.add_argument("--shapes", action="store_true",
                   help="the capture system's variant with the other debris shapes")
    p.add_argument("--top", type=int, default=20, help="kernels listed (default 20)")
    args = p.parse_args()
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="tethernet-compile-")
    os.environ.pop("TETHERNET_CACHE_DIR", None)
    os.environ["TETHERNET_COMPILE_WORKERS"] = "1"

    from numba.core import codegen

    llvm = collections.defaultdict(float)
    for name in ("_optimize_functions", "_optimize_final_module", "_finalize_final_module"):
        original = getattr(codegen.CPUCodeLibrary, name)

        def timed(self, *a, _original=original, _name=name, **k):
            t0 = time.perf_counter()
            try:
                return _original(self, *a, **k)
            finally:
                llvm[_name] += time.perf_counter() - t0

        setattr(codegen.CPUCodeLibrary, name, timed)

    t0 = time.perf_counter()
    from tethernet.drivers.compile_plan import compilations
    from tethernet.drivers.compiled import compile_kernels
    imported = time.perf_counter() - t0
    with compilations() as compiled:
        total = compile_kernels(args.method, args.parallel, extended=args.extended or args.shapes,
                                shaped=args.shapes)
    own: dict = collections.defaultdict(float)
    count: dict = collections.defaultdict(int)
    for dispatcher, _, seconds in compiled:
        f = dispatcher.py_func
        name = f"{f.__module__.rsplit('.', 1)[-1]}.{f.__name__}"
        own[name] += seconds
        count[name] += 1
    print(f"{args.method}{' parallel' if args.parallel else ''}: import {imported:.1f} s, "
          f"compile {total:.1f} s, {len(own)} kernels, {sum(count.values())} compilations; "
          f"LLVM {sum(llvm.values()):.1f} s (per-function passes "
          f"{llvm['_optimize_functions']:.1f} s, whole-module passes "
          f"{llvm['_optimize_final_module']:.1f} s, machine code "
          f"{llvm['_finalize_final_module']:.1f} s)")
    for name, seconds in sorted(own.items(), key=lambda kv: -kv[1])[:args.top]:
        times = f" x{count[name]}" if count[name] > 1 else ""
        print(f"{seconds:7.2f} s  {name}{times}")


if __name__ == "__main__":
    main()
