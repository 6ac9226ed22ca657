"""The validation report: every number the paper reports (docs/model.md §13) beside ours, from fresh
runs.

* :mod:`.claims`: the paper's claims as data (value, source, tolerance, measure function) and
  the one function that judges them;
* :mod:`.measure`: the measure functions, pure functions of the runs' results and benches;
* :mod:`.render`: the Markdown, section by section, from measurements and verdicts;
* :mod:`.run`: running the study and the command line (:func:`generate`, ``tethernet
  report``, ``python -m tethernet.report``).
"""

from .measure import analytic_bench_restitution, analytic_restitution
from .run import QUICK_CONFIGS, QUICK_OVERRIDES, add_cli, generate, main

__all__ = ["QUICK_CONFIGS", "QUICK_OVERRIDES", "add_cli", "analytic_bench_restitution",
           "analytic_restitution", "generate", "main"]
