"""Work-energy balance against time, with the capture events marked (the paper's
validation check of Section IV.A; docs/model.md §13)."""

from __future__ import annotations

from ..model.outputs import ENERGY_TERMS
from ..results import energy_total
from .common import finish_time_axes, new_figure, save, title, window_rows



def energy(results, out_path, nodes=None, *, window=None):
    """Energy terms against time (kinetic, thread and contact elastic, energy dissipated in
    the threads and the contacts, external work) and the balance residual
    ``E_kin + E_el + E_diss - W_ext - W_reset - E_0``, with first contact, closure and re-opening
    marked. The paper validates its simulator with this balance (Section IV.A). Terms that
    are zero throughout (no contact, no external force) are left out.

    Parameters
    ----------
    results : tethernet.Results
        The run.
    out_path : str or Path
        PNG file to write.
    nodes : None
        Not used (the energies are totals); giving nodes is an error.
    window : (float, float), optional
        Time window to draw, s (default the whole run); only those rows are read.

    Returns
    -------
    Path
        ``out_path``.
    """
    if nodes is not None:
        raise ValueError("energy shows whole-system totals: it takes no nodes")
    rows = window_rows(results.time, window)
    time, e = results.time[rows], results.read("energy", rows)
    fig, axes = new_figure(2, 1, panel_size=(8.0, 2.8))
    ax = axes[0, 0]
    for j, name in enumerate(ENERGY_TERMS):
        if j > 0 and not e[:, j].any():
            continue  # e.g. no contact energy in a run without contacts, no external work
        ax.plot(time, e[:, j], lw=1.2, label=name, ls="--" if j >= 5 else "-")
    ax.set_ylabel("energy (J)")
    total = energy_total(e)
    ax = axes[1, 0]
    e0 = energy_total(results.read("energy", slice(0, 1)))[0]
    ax.plot(time, total - e0, color="k", lw=0.9, label="balance residual")
    ax.set_ylabel("residual (J)")
    error = results.summary.get("energy_balance_error")
    if error is not None:
        ax.set_title(f"relative balance error {error:.2e}", fontsize=8)
    finish_time_axes(axes, results)
    title(fig, results, "Energy terms and work-energy balance")
    return save(fig, out_path)
