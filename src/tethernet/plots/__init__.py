"""Figures of the paper (Botta, Sharf, Misra 2017, Section IV) from a results file.

>>> import tethernet
>>> from tethernet import plots
>>> r = tethernet.load("runs/capture/results.h5")
>>> plots.make_figure("impact-zoom", r, "zoom.png", nodes=[15])
>>> plots.standard_figures(r, "runs/capture")

Every figure function has the signature ``fn(results, out_path, nodes=None, **kw) -> Path``
and writes a PNG; ``nodes`` are the paper's 1-based node numbers.
"""

from __future__ import annotations

import warnings
from pathlib import Path

from ..rundir import CAPTURE_FIGURES, DEPLOYMENT_FIGURES, LINE_FIGURES
from .capture import contact_count, contact_forces, friction, impact_zoom
from .deployment import symmetric_groups, thread_force
from .energy import energy
from .lines import line_names, lines
from .snapshots import snapshots

#: figure name -> function (paper figure): snapshots (Fig. 5, 8), symmetric-groups (Fig. 6),
#: thread-force (Fig. 7), contact-forces (Fig. 11), impact-zoom (Fig. 12), contact-count
#: (Fig. 13), friction (Fig. 14), energy (work-energy balance), lines (the drawstring's and the
#: tether winch's length and tension)
FIGURES = {
    "snapshots": snapshots,
    "symmetric-groups": symmetric_groups,
    "thread-force": thread_force,
    "contact-forces": contact_forces,
    "impact-zoom": impact_zoom,
    "contact-count": contact_count,
    "friction": friction,
    "energy": energy,
    "lines": lines,
}

#: what :func:`standard_figures` writes for a run without debris and with debris


def make_figure(name: str, results, out, nodes=None, **kw) -> Path:
    """Write figure ``name`` of ``results`` to the PNG file ``out``.

    Parameters
    ----------
    name : str
        A key of :data:`FIGURES`.
    results : tethernet.Results
        The run.
    out : str or Path
        PNG file to write.
    nodes : list of int, optional
        Paper (1-based) node numbers, where the figure takes nodes.
    **kw
        Options of the figure function (e.g. ``times=``, ``other=`` for snapshots).

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    ValueError
        Unknown figure name, or node numbers, times or windows the run does not have.
    """
    try:
        fn = FIGURES[name]
    except KeyError:
        raise ValueError(f"unknown figure {name!r}; allowed: {', '.join(sorted(FIGURES))}") \
            from None
    return fn(results, Path(out), nodes=nodes, **kw)


def standard_figures(results, out_dir) -> list[Path]:
    """The figures a run leaves in its output folder, as ``<name>.png``.

    A run without debris (deployment) gets :data:`DEPLOYMENT_FIGURES` (paper Fig. 5, 6, 7),
    one with debris (capture) :data:`CAPTURE_FIGURES` (Fig. 8, 13 and the energy balance
    with the capture events); one with a drawstring or a tether also :data:`LINE_FIGURES`
    (the lines' length and tension). A figure that cannot be drawn (e.g. a run stopped before its
    first sample) is skipped with a warning, so a finished run is never lost to a plot.

    Parameters
    ----------
    results : tethernet.Results
        The run.
    out_dir : str or Path
        Folder for the PNG files.

    Returns
    -------
    list of Path
        The files written.
    """
    names = CAPTURE_FIGURES if results.scenario.debris else DEPLOYMENT_FIGURES
    if line_names(results.scenario):
        names += LINE_FIGURES
    paths = []
    for name in names:
        try:
            paths.append(make_figure(name, results, Path(out_dir) / f"{name}.png"))
        except Exception as exc:  # noqa: BLE001 - a plot must not lose a finished run
            warnings.warn(f"figure {name} not written: {exc}", RuntimeWarning, stacklevel=2)
    return paths


__all__ = ["CAPTURE_FIGURES", "DEPLOYMENT_FIGURES", "FIGURES", "LINE_FIGURES", "make_figure",
           "standard_figures"]
