"""Run a scenario: validate it, check it against the machine, claim its folder, assemble the
model and hand it to its method's driver (``drivers``), which writes the results file."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

from .drivers import driver
from .drivers.output import IntegrationError, RunInterrupted
from .model.scenario import Scenario, load_scenario
from .model.system import Model, assemble
from .precheck import check_resources, check_time_step
from .results import Results
from .rundir import claimed

__all__ = ["IntegrationError", "RunInterrupted", "run", "run_model"]


def run(scenario: str | Path | Scenario | dict, overrides: dict[str, Any] | None = None,
        out: str | Path = "runs/out", progress: Callable[[float], None] | None = None,
        raise_on_failure: bool = True, force: bool = False,
        compile_progress: Callable[[str], None] | None = None) -> Results:
    """Run a scenario and write ``out/results.h5``.

    Before any work, the run is checked against the machine (memory, disk: see
    :mod:`tethernet.precheck`) and ``out`` is claimed for it (see :mod:`tethernet.rundir`).

    Parameters
    ----------
    scenario
        A built-in name (``tethernet scenarios``), a TOML path, a dict or a Scenario.
    overrides
        Dotted keys, e.g. ``{"net.nodes_per_side": 11, "contact.normal": "lee_wang"}``.
    out
        Output folder.
    progress
        Called with the simulated time, about every ``drivers.compiled.PAUSE_INTERVAL_S`` of
        wall time.
    raise_on_failure
        Raise :class:`IntegrationError` when the integration fails (the file is kept,
        marked ``failed``); otherwise return the partial results.
    force
        Replace a run already in ``out`` (its results, figures and animation); without it
        such a folder raises :class:`tethernet.rundir.RunFolderError`.
    compile_progress
        Called with a line of text where the kernels compile
        (``drivers.compiled.compile_kernels``).

    Raises
    ------
    ScenarioError
        A bad setting, or a run beyond the machine's memory or disk.
    RunFolderError
        ``out`` is not a writable folder, is in use by another run, or holds a run.
    NoSpaceError
        The disk filled during the run (the file is kept up to its last chunk).
    RunInterrupted
        SIGINT or SIGTERM stopped the run, within about ``PAUSE_INTERVAL_S``: the samples so
        far are written and the file is marked ``interrupted``.
    """
    s = load_scenario(scenario, overrides)
    check_resources(s, Path(out))
    return run_model(assemble(s), Path(out), progress, raise_on_failure, force,
                     compile_progress)


def run_model(model: Model, out: Path, progress: Callable[[float], None] | None = None,
              raise_on_failure: bool = True, force: bool = False,
              compile_progress: Callable[[str], None] | None = None) -> Results:
    """Run an assembled model into ``out/results.h5`` (see :func:`run`)."""
    check_time_step(model.scenario, model.net)
    with claimed(Path(out), force) as folder:
        return driver(model.scenario.integrator.method)(
            model, folder / "results.h5", progress, raise_on_failure, compile_progress)
