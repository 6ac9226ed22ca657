"""Record the plans of a cold compile on several cores (src/tethernet/drivers/plans/*.json,
drivers/compile_plan.py): each method's kernels compiled serially into an empty cache, in a
process of its own, with every kernel's signatures and callees. Run it after editing the
kernels (tests/test_compile_plan.py says when a plan is older than them):

    python scripts/make_compile_plans.py              # every variant (24, about 40 min)
    python scripts/make_compile_plans.py dopri5 semi-implicit-parallel
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile

METHODS = ("dopri5", "dopri5-rkc", "semi-implicit", "imex")
# every method, serial and on all cores: the paper's net, the capture system's model, and
# that with the other debris shapes
VARIANTS = tuple(f"{m}{p}{s}" for s in ("", "-extended", "-shapes") for p in ("", "-parallel")
                 for m in METHODS)

RECORD = """
from tethernet.drivers.compile_plan import recording, write_plan
from tethernet.drivers.compiled import compile_kernels
with recording() as tasks:
    seconds = compile_kernels({method!r}, {parallel!r}, extended={extended!r},
                              shaped={shaped!r})
path = write_plan({variant!r}, tasks)
print(f"{variant}: {{len(tasks)}} kernels, {{seconds:.1f}} s serial -> {{path}}")
"""


def main() -> None:
    variants = sys.argv[1:] or VARIANTS
    for variant in variants:
        if variant not in VARIANTS:
            raise SystemExit(f"unknown variant {variant!r}: one of {', '.join(VARIANTS)}")
        shaped = variant.endswith("-shapes")
        extended = shaped or variant.endswith("-extended")
        method = variant.removesuffix("-shapes").removesuffix("-extended").removesuffix(
            "-parallel")
        parallel = "-parallel" in variant
        with tempfile.TemporaryDirectory(prefix="tethernet-plan-") as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache, "TETHERNET_CACHE_DIR": "",
                   "TETHERNET_COMPILE_WORKERS": "1"}
            code = RECORD.format(method=method, parallel=parallel, extended=extended,
                                 shaped=shaped, variant=variant)
            subprocess.run([sys.executable, "-c", code], env=env, check=True)


if __name__ == "__main__":
    main()
