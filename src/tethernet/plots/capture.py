"""Capture figures: contact forces (paper Fig. 11), first-impact zoom (Fig. 12), number of
contacts (Fig. 13) and friction on one node (Fig. 14)."""

from __future__ import annotations

import numpy as np

from ..model.net import central_node
from .common import (RUN_COLORS, collect_runs, debris_contacts, finish_time_axes,
                     mark_impact_peaks, new_figure, node_indices, node_name, nodes_per_side,
                     one_node, read_nodes, save, tangent_bases, time_slice, title, window_rows)

FORCE_LABELS = ("$F_n$ (N)", "$F_{t1}$ (N)", "$F_{t2}$ (N)")


def _require_debris(results) -> None:
    if not results.scenario.debris:
        raise ValueError(f"run {results.scenario.name!r} has no debris: no contact to plot")


def contact_forces(results, out_path, nodes=None, *, others=None, label=None, window=None):
    """Normal and tangential components ``(F_n, F_t1, F_t2)`` of the node-debris contact
    force on chosen nodes against time (paper Fig. 11: node 15 on the top face, node 9 on
    the lateral face; linear, Hunt-Crossley and Zhang-Sharf runs overlaid).

    ``t1`` is the frame X axis on the caps and the ground, the body axis on the lateral face;
    ``t2 = n x t1``. Stars mark the event log's peak normal force of every impact, recorded
    at every accepted step: the first impacts last about 0.1 ms and fall between samples.

    Parameters
    ----------
    results : tethernet.Results
        The run.
    out_path : str or Path
        PNG file to write.
    nodes : list of int, optional
        Paper node numbers, one column each; default the central node (15 for Ns = 6).
    others : list of (str, Results), optional
        Further runs to overlay, e.g. other normal contact models.
    label : str, optional
        Legend label of ``results`` (default: its contact models).
    window : (float, float), optional
        Time window to draw, s (default the whole run); only those rows are read.

    Returns
    -------
    Path
        ``out_path``.
    """
    _require_debris(results)
    idx = (node_indices(results, nodes) if nodes is not None
           else [central_node(nodes_per_side(results))])
    runs = collect_runs(results, others, label)
    fig, axes = new_figure(3, len(idx), panel_size=(6.0, 2.0))
    for (lab, r), color in zip(runs, RUN_COLORS):
        rows = window_rows(r.time, window)
        force = read_nodes(r, "contact_force", idx, rows)  # (samples, nodes, 3)
        t = r.time[rows]
        for col, k in enumerate(idx):
            for comp in range(3):
                axes[comp, col].plot(t, force[:, col, comp], color=color, lw=0.8,
                                     label=lab if comp == 0 and len(runs) > 1 else None)
            hits = [h for h in debris_contacts(r, k) if t[0] <= h.peak_time <= t[-1]]
            mark_impact_peaks(axes[0, col], hits, color,
                              "impact peak (event log)" if r is results else None)
    for col, k in enumerate(idx):
        axes[0, col].set_title(node_name(results, k), fontsize=9)
        for comp, name in enumerate(FORCE_LABELS):
            axes[comp, col].set_ylabel(name)
    finish_time_axes(axes, results)
    title(fig, results, "Node-debris contact force (paper Fig. 11)")
    return save(fig, out_path)


def impact_zoom(results, out_path, nodes=None, *, others=None, label=None, impacts=1,
                pad=None):
    """Normal contact force of one node zoomed on its first debris impacts (paper Fig. 12:
    (a) node 15's first impact, about 0.1 ms, with every normal model overlaid; (b) its
    next impacts).

    The window of each panel spans the impact's onset to its end in the contact-event log
    (union over the overlaid runs), padded by ``pad``. The sampled force is drawn where the
    output interval resolves it (a ``[output] windows = [[t0, t1, 1e-6]]`` entry around
    the impact does); the event log's onset, end (shaded) and peak (star) are always drawn.

    Parameters
    ----------
    results : tethernet.Results
        The run.
    out_path : str or Path
        PNG file to write.
    nodes : list of int, optional
        Paper node numbers, one column each; default the central node (15 for Ns = 6).
    others : list of (str, Results), optional
        Further runs to overlay, e.g. every normal contact model.
    label : str, optional
        Legend label of ``results`` (default: its contact models).
    impacts : int
        Number of successive debris contacts of the node to show, one row each.
    pad : float, optional
        Padding of each window, s; default half the impact's duration (at least 20 us).

    Returns
    -------
    Path
        ``out_path``.
    """
    _require_debris(results)
    idx = (node_indices(results, nodes) if nodes is not None
           else [central_node(nodes_per_side(results))])
    if not (isinstance(impacts, int) and impacts >= 1):
        raise ValueError(f"impacts must be an integer >= 1, got {impacts!r}")
    runs = collect_runs(results, others, label)
    contacts = {k: [debris_contacts(r, k) for _, r in runs] for k in idx}
    for k in idx:
        if not any(contacts[k]):
            raise ValueError(f"node {k + 1} never touches the debris in this run "
                             f"(first contact of the run: {results.events['first_contact']})")
    fig, axes = new_figure(impacts, len(idx), sharex=False, panel_size=(5.5, 2.8))
    for col, k in enumerate(idx):
        for row in range(impacts):
            ax = axes[row, col]
            hits = [(lab, r, c[row], color) for (lab, r), c, color
                    in zip(runs, contacts[k], RUN_COLORS) if len(c) > row]
            if not hits:
                ax.text(0.5, 0.5, f"no impact {row + 1} of node {k + 1}", ha="center",
                        transform=ax.transAxes)
                continue
            t0 = min(h[2].onset for h in hits)
            t1 = max(h[2].end for h in hits)
            margin = pad if pad is not None else max(0.5 * (t1 - t0), 2e-5)
            notes = []
            for lab, r, hit, color in hits:
                rows = time_slice(r.time, t0 - margin, t1 + margin)
                t = r.time[rows]
                fn = r.read("contact_force", (rows, k, 0))
                ax.plot((t - t0) * 1e3, fn, ".-", color=color, lw=1.0, ms=3,
                        label=lab if len(hits) > 1 else None)
                ax.axvspan((hit.onset - t0) * 1e3, (hit.end - t0) * 1e3, color=color,
                           alpha=0.12)
                mark_impact_peaks(ax, [hit], color, t_offset=t0, t_scale=1e3,
                                  label=f"peak {hit.peak_force:.4g} N (event log)")
                inside = int(np.count_nonzero((t >= hit.onset) & (t <= hit.end)))
                if inside < 5:
                    dt = np.median(np.diff(r.time)) if len(r.time) > 1 else float("nan")
                    notes.append(f"{lab}: {inside} samples in the "
                                 f"{1e3 * (hit.end - hit.onset):.3g} ms contact "
                                 f"(output interval {1e3 * dt:.3g} ms)")
            if notes:
                ax.text(0.01, 0.02, "\n".join(notes), transform=ax.transAxes, fontsize=6,
                        va="bottom", color="0.3")
            ax.set_xlim(-margin * 1e3, (t1 - t0 + margin) * 1e3)
            ax.set_ylim(bottom=min(0.0, ax.get_ylim()[0]))
            ax.set_xlabel(f"t - {t0:.6f} s (ms)")
            ax.set_ylabel("$F_n$ (N)")
            ax.set_title(f"{node_name(results, k)}, debris contact {row + 1}", fontsize=9)
            ax.legend(fontsize=7, loc="upper right")
    title(fig, results, "Normal contact force, zoom on the impacts (paper Fig. 12)")
    return save(fig, out_path)


def contact_count(results, out_path, nodes=None, *, window=None):
    """Number of simultaneous contacts against time, node-debris and node-node (paper
    Fig. 13: four at the first contact, 1.8 s, twenty at 1.95 s).

    Parameters
    ----------
    results : tethernet.Results
        The run.
    out_path : str or Path
        PNG file to write.
    nodes : None
        Not used (the count is over all nodes); giving nodes is an error.
    window : (float, float), optional
        Time window to draw, s (default the whole run); only those rows are read.

    Returns
    -------
    Path
        ``out_path``.
    """
    if nodes is not None:
        raise ValueError("contact-count counts every node's contacts: it takes no nodes")
    rows = window_rows(results.time, window)
    time, count = results.time[rows], results.read("contact_count", rows)
    fig, axes = new_figure(1, 1, panel_size=(8.0, 3.2))
    ax = axes[0, 0]
    ax.step(time, count[:, 0], where="post", color="tab:blue", label="node-debris")
    ax.step(time, count[:, 1], where="post", color="tab:orange", label="node-node")
    ax.step(time, count.sum(axis=1), where="post", color="k", lw=0.7, label="total")
    ax.set_ylabel("contacts")
    ax.set_ylim(bottom=0)
    ax.yaxis.get_major_locator().set_params(integer=True)
    most = results.summary.get("max_simultaneous_contacts")
    if most is not None:
        ax.set_title(f"sampled; at most {most} at once over all steps, "
                     f"{results.summary.get('contact_count')} contacts in all", fontsize=8)
    finish_time_axes(axes, results)
    title(fig, results, "Number of simultaneous contacts (paper Fig. 13)")
    return save(fig, out_path)


def friction(results, out_path, nodes=None, *, window=None):
    """Friction on one node over a short time window (paper Fig. 14, node 15): (1) stick or
    slip state, (2) friction force magnitude ``|F_t|`` and its limit ``mu F_n`` (``|F_t|
    <= mu F_n``, equal while slipping), (3) directions of the tangential velocity ``v_t``
    and of ``-F_t`` as angles from ``t1`` in the tangent plane (the frame X axis on the
    caps and ground), which coincide while slipping.

    Parameters
    ----------
    results : tethernet.Results
        The run.
    out_path : str or Path
        PNG file to write.
    nodes : list of int, optional
        One paper node number; default the central node (15 for Ns = 6).
    window : (float, float), optional
        Time window, s; default the 0.2 s after the node's first debris contact.

    Returns
    -------
    Path
        ``out_path``.
    """
    _require_debris(results)
    k = one_node(results, nodes, central_node(nodes_per_side(results)))
    hits = debris_contacts(results, k)
    if window is None:
        if not hits:
            raise ValueError(f"node {k + 1} never touches the debris; give window=(t0, t1)")
        window = (hits[0].onset, hits[0].onset + 0.2)
    rows = window_rows(results.time, window)
    time = results.time[rows]
    state = results.read("friction_state", (rows, k))
    limit = results.read("friction_limit", (rows, k))
    ft = results.read("friction_force", (rows, k))
    vt = results.read("tangential_velocity", (rows, k))
    pos = results.read("node_position", (rows, k))
    _, e1, e2 = tangent_bases(results, pos, k, hits[0].debris if hits else 0,
                              np.arange(len(results.time))[rows])
    touching = state >= 0

    def angle(w):
        a = np.degrees(np.arctan2(np.einsum("ij,ij->i", w, e2), np.einsum("ij,ij->i", w, e1)))
        return np.where(touching & (np.linalg.norm(w, axis=1) > 0), a, np.nan)

    fig, axes = new_figure(3, 1, panel_size=(8.0, 2.0))
    ax = axes[0, 0]
    ax.step(time, state, where="post", color="k")
    ax.set_yticks([-1, 0, 1], ["none", "stick", "slip"])
    ax.set_ylim(-1.3, 1.3)
    ax.set_ylabel("state")
    changes = int(np.count_nonzero(np.diff(state[touching]) != 0)) if touching.any() else 0
    ax.set_title(f"{node_name(results, k)}: {changes} stick-slip transitions in contact",
                 fontsize=9, loc="left")
    ax = axes[1, 0]
    ax.plot(time, np.linalg.norm(ft, axis=1), color="tab:blue", lw=1.6, label="$|F_t|$")
    ax.plot(time, np.where(touching, limit, np.nan), color="tab:red", lw=0.9, ls="--",
            label=r"$\mu F_n$")
    ax.set_ylabel("force (N)")
    ax = axes[2, 0]
    ax.plot(time, angle(vt), ".", color="tab:blue", ms=5, label=r"$\theta$ of $v_t$")
    ax.plot(time, angle(-ft), "x", color="tab:red", ms=3, label=r"$\theta$ of $-F_t$")
    ax.set_ylim(-185, 185)
    ax.set_yticks([-180, -90, 0, 90, 180])
    ax.set_ylabel(r"$\theta$ from $t_1$ (deg)")
    finish_time_axes(axes, results)
    axes[0, 0].set_xlim(float(window[0]), min(float(window[1]), float(results.time[-1])))
    title(fig, results, "Friction on one node (paper Fig. 14)")
    return save(fig, out_path)
