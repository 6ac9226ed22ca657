"""Deployment figures: symmetric node groups (paper Fig. 6) and thread forces (Fig. 7)."""

from __future__ import annotations

from .common import (NODE_STYLES, corner_nodes, diagonal_nodes, finish_time_axes,
                     inner_corner_nodes, new_figure, node_indices, node_name, nodes_per_side,
                     read_nodes, save, title, window_rows)


def default_groups(ns: int) -> list[list[int]]:
    """0-based symmetric groups of Fig. 6: the four corner nodes (1, 6, 31, 36 for Ns = 6)
    and the four nodes one in from the corners along the diagonals (8, 11, 26, 29)."""
    groups = [corner_nodes(ns)]
    if ns >= 4:
        groups.append(inner_corner_nodes(ns))
    return groups


def symmetric_groups(results, out_path, nodes=None, *, window=None):
    """x- and z-coordinates against time of groups of nodes that the square's reflections
    map onto each other (paper Fig. 6): within a group the z curves coincide and the x
    curves coincide pairwise up to sign, as long as the motion stays symmetric.

    Parameters
    ----------
    results : tethernet.Results
        The run (deployment, docs/model.md §11).
    out_path : str or Path
        PNG file to write.
    nodes : list of int, optional
        One group of paper node numbers; default :func:`default_groups`.
    window : (float, float), optional
        Time window to draw, s (default the whole run); only those rows are read.

    Returns
    -------
    Path
        ``out_path``.
    """
    groups = ([node_indices(results, nodes)] if nodes is not None
              else default_groups(nodes_per_side(results)))
    rows = window_rows(results.time, window)
    time = results.time[rows]
    fig, axes = new_figure(len(groups), 2)
    for row, group in enumerate(groups):
        pos = read_nodes(results, "node_position", group, rows)  # (samples, group, 3)
        for col, (comp, name) in enumerate(((0, "x"), (2, "z"))):
            ax = axes[row, col]
            for j, k in enumerate(group):
                ax.plot(time, pos[:, j, comp], label=f"node {k + 1}",
                        **NODE_STYLES[j % len(NODE_STYLES)])
            ax.set_ylabel(f"{name} (m)")
            ax.set_title(f"{name}, nodes {', '.join(str(k + 1) for k in group)}", fontsize=9)
    finish_time_axes(axes, results, legend_cols=2)
    title(fig, results, "Coordinates of symmetric node groups (paper Fig. 6)")
    return save(fig, out_path)


def thread_force(results, out_path, nodes=None, *, window=None):
    """Magnitude of the resultant thread force on nodes against time (paper Fig. 7: nodes
    37, 1, 8 and 15 on a diagonal, the tension snapping from the corner mass inwards).

    The peak-hold series ``node_thread_force_peak`` (maximum over the accepted steps since
    the previous sample) is drawn, so that a snap load shorter than the output interval
    is not missed; files without it fall back to the sampled ``node_thread_force``.

    Parameters
    ----------
    results : tethernet.Results
        The run.
    out_path : str or Path
        PNG file to write.
    nodes : list of int, optional
        Paper node numbers, one panel each; default the first corner mass and the
        diagonal nodes from the corner inwards (37, 1, 8, 15 for Ns = 6).
    window : (float, float), optional
        Time window to draw, s (default the whole run); only those rows are read.

    Returns
    -------
    Path
        ``out_path``.
    """
    ns = nodes_per_side(results)
    idx = node_indices(results, nodes) if nodes is not None else [ns * ns] + diagonal_nodes(ns, 3)
    name = ("node_thread_force_peak" if "node_thread_force_peak" in results.sample_names
            else "node_thread_force")
    rows = window_rows(results.time, window)
    force = read_nodes(results, name, idx, rows)
    time = results.time[rows]
    fig, axes = new_figure(len(idx), 1, panel_size=(7.5, 1.7))
    for j, k in enumerate(idx):
        ax = axes[j, 0]
        ax.plot(time, force[:, j], color="k", lw=0.9)
        ax.set_ylabel("|F| (N)")
        ax.set_title(node_name(results, k), fontsize=9, loc="left")
    finish_time_axes(axes, results)
    what = "peak since previous sample" if name.endswith("peak") else "sampled"
    title(fig, results, f"Resultant thread force on nodes, {what} (paper Fig. 7)")
    return save(fig, out_path)
