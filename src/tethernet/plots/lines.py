"""The lines against time (docs/model.md §14.6-14.7): the drawstring's and the tether winch's
length, natural length and tension (with friction at the drawstring's pulleys, each of its
segments' tension), with the capture and closing events marked."""

from __future__ import annotations

from .common import finish_time_axes, new_figure, save, title, window_rows


def line_names(scenario) -> list[str]:
    """The names of a run's lines in the order of ``line_state``: the drawstring
    (``closing.enabled``), then the tether's winch (``tether.enabled``)."""
    return (["drawstring"] if scenario.closing.enabled else []) + (
        ["tether winch"] if scenario.tether.enabled else [])


def lines(results, out_path, nodes=None, *, window=None):
    """Each line's length ``s`` and natural length ``L`` (top) and its tension ``T``
    (bottom) against time, from the samples' ``line_state``: how far the winches have reeled,
    whether the line is slack (``s <= L``, no tension) and the load it carries. A drawstring
    with pulley friction shows each segment's tension (``line_tension``, thin) beside the
    drum's.

    Parameters
    ----------
    results : tethernet.Results
        A run with a drawstring or a tether.
    out_path : str or Path
        PNG file to write.
    nodes : None
        Not used (a line is not a node); giving nodes is an error.
    window : (float, float), optional
        Time window to draw, s (default the whole run); only those rows are read.

    Returns
    -------
    Path
        ``out_path``.
    """
    if nodes is not None:
        raise ValueError("lines shows the drawstring and the tether's winch: it takes no nodes")
    names = line_names(results.scenario)
    if not names:
        raise ValueError("the run has no lines to show: it has neither closing.enabled nor "
                         "tether.enabled")
    rows = window_rows(results.time, window)
    time, state = results.time[rows], results.read("line_state", rows)
    fig, axes = new_figure(2, 1, panel_size=(8.0, 2.8))
    for k, name in enumerate(names):
        line, = axes[0, 0].plot(time, state[:, k, 0], lw=1.2, label=f"{name}: length")
        axes[0, 0].plot(time, state[:, k, 1], lw=1.0, ls="--", color=line.get_color(),
                        label=f"{name}: natural length")
        axes[1, 0].plot(time, state[:, k, 2], lw=1.0, color=line.get_color(), label=name)
    if "line_tension" in results.sample_names:  # the drawstring's segments, from its first node
        segments = results.read("line_tension", rows)
        for j in range(segments.shape[1]):
            axes[1, 0].plot(time, segments[:, j], lw=0.6, alpha=0.7,
                            label=f"drawstring segment {j + 1}")
    axes[0, 0].set_ylabel("length (m)")
    axes[1, 0].set_ylabel("tension (N)")
    finish_time_axes(axes, results)
    title(fig, results, "Lines: length, natural length and tension")
    return save(fig, out_path)
