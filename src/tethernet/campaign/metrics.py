"""Capture metrics of one run: did the net close, does it enclose the debris, and how well.

Definitions (target: the first body among the debris that is not the ground, the one the
closure event uses, at its pose at the end of the run where it moves):

``closed``
    The closure event occurred (``results.events["closure"]`` is not None): all four corner
    masses came within ``Rcyl/2`` of the debris axis (docs/model.md §12, the paper's closure).
``enclosed``
    At the end of the run the debris' centre lies inside the convex hull of the net's nodes
    (every lumped mass: the ``Ns^2`` net nodes and the four corner masses), i.e. on the inner
    side of every facet plane of :class:`scipy.spatial.ConvexHull` (``A c + b <= 0``).
``captured``
    ``closed and enclosed``. Closure alone is an instant: the mouth can re-open and let the
    debris go (the paper's re-opening, docs/model.md §12); enclosure alone can be a net draped over
    the top that never closed below. Both together are the outcome a capture campaign counts.
``held``
    ``captured`` and no re-opening event by the end: the stricter outcome for a net without a
    closing mechanism, whose mouth may open again after closure (the paper's capture
    re-opens at 6.0-6.8 s; its re-opened net still holds the debris inside its hull).
``capture_index``
    The fraction of the debris' volume that lies inside the net's convex hull at the end,
    ``vol(debris & hull) / vol(debris)`` in ``[0, 1]``, estimated exactly the same way in every
    run on fixed points of the body: for a cylinder 1024, one at the centre of each of
    8 x 16 x 8 equal-volume cells in ``(r^2, phi, z)``; for a sphere, a box or a mesh the
    centres of the 12 x 12 x 12 cells of its bounding box that lie inside
    (``shapes.interior_points``). It is the volume term of the modified capture
    quality index (MCQI) of Endo, Kojima and Trivailo, "New formulation for evaluating status
    of space debris capture using tether-net", Advances in Space Research 70(10), 2976-3002,
    2022, doi:10.1016/j.asr.2022.09.024, which replaced the earlier capture quality index (CQI)
    because it rated partly wrapped debris as fully wrapped; the MCQI's other terms (the net's
    opening, the hull's distance to the debris vertices) are left out here, as they need net
    mouth-closing hardware and polyhedral debris this model does not have. The index ranks
    runs that all count as captured (1 = the hull holds all of the debris) and runs that do
    not (0 = the hull holds none of it), where the booleans cannot.
``centre_depth_m``
    How deep the debris' centre lies inside the hull (m): ``-max(A c + b)`` over its facets;
    positive inside, negative outside, where its magnitude is a lower bound of the distance
    to the hull (how far the net missed). Continuous even when nothing is enclosed.
``hull_volume_ratio``
    The hull's volume over the debris' volume: how tightly the net wraps (near 1 tight, large
    loose).
``opening_ratio``
    The net's mouth at the end: the largest distance of the four corner masses from the
    debris axis, over the closure radius (the cylinder's radius; docs/model.md §14.8 for the
    other shapes; closure is all four below 0.5, re-opening all four above 1). The MCQI's
    "degree of net opening", in the closure event's own terms.

Caveat: a convex hull does not see concavity. A net still in flight over the debris is a
bowl whose hull already holds the debris (``enclosed``, a high ``capture_index``) though
nothing holds it yet, which is why Endo et al. added the opening term, and why ``captured``
also needs ``closed``. Read ``enclosed`` and ``capture_index`` at the end of a full capture
(the paper's 8 s), next to ``closed`` and ``opening_ratio``.

A flat (coplanar) net has no volume: its hull is taken with Qhull's joggle (``QJ``), so it
encloses nothing and ``centre_depth_m`` still measures the miss.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

METRIC_COLUMNS = ("first_contact_s", "closure_s", "reopen_s", "closed", "enclosed", "captured",
                  "held",
                  "capture_index", "centre_depth_m", "hull_volume_ratio", "opening_ratio",
                  "peak_thread_tension_N", "peak_tether_tension_N", "chaser_distance_m",
                  "mouth_closed_s", "peak_drawstring_tension_N",
                  "peak_contact_force_N", "peak_self_contact_force_N",
                  "contact_count", "steps_accepted", "simulated_time_s",
                  "energy_balance_error", "integration_time_s", "compile_time_s")
BOOL_COLUMNS = ("closed", "enclosed", "captured", "held")
INT_COLUMNS = ("contact_count", "steps_accepted")


def _basis(axis) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    helper = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(a, helper)
    e1 /= np.linalg.norm(e1)
    return a, e1, np.cross(a, e1)


def cylinder_points(center, axis, radius: float, height: float, nr: int = 8, nphi: int = 16,
                    nz: int = 8) -> np.ndarray:
    """Centres of ``nr x nphi x nz`` equal-volume cells of the cylinder, ``(n, 3)``."""
    a, e1, e2 = _basis(axis)
    r = radius * np.sqrt((np.arange(nr) + 0.5) / nr)
    phi = 2 * math.pi * (np.arange(nphi) + 0.5) / nphi
    z = height * ((np.arange(nz) + 0.5) / nz - 0.5)
    rr, pp, zz = np.meshgrid(r, phi, z, indexing="ij")
    rr, pp, zz = rr.ravel(), pp.ravel(), zz.ravel()
    return (np.asarray(center, float)[None, :] + (rr * np.cos(pp))[:, None] * e1
            + (rr * np.sin(pp))[:, None] * e2 + zz[:, None] * a)


def _hull(points: np.ndarray):
    from scipy.spatial import ConvexHull, QhullError

    try:
        return ConvexHull(points)
    except QhullError:
        return ConvexHull(points, qhull_options="QJ")


def body_points(d) -> tuple[np.ndarray, float]:
    """The fixed points of the posed debris ``d`` (world frame) on which ``capture_index`` is
    counted, and its volume (m^3): the cylinder's :func:`cylinder_points`, the other shapes'
    ``shapes.interior_points`` turned and moved to the body's pose."""
    from ..model import shapes
    from ..model.rigid import orientation_of, rotation_matrix

    if d.type == "cylinder":
        return (cylinder_points(d.center, d.axis, d.radius, d.height),
                math.pi * d.radius ** 2 * d.height)
    turn = rotation_matrix(orientation_of(d.axis, d.x_axis))
    pts = np.asarray(d.center, float) + shapes.interior_points(d) @ turn.T
    return pts, shapes.volume_and_area(d)[0]


def enclosure(points, center, inside_points, volume: float) -> dict[str, Any]:
    """``enclosed``, ``capture_index``, ``centre_depth_m`` and ``hull_volume_ratio`` of a body
    (its ``center``, the points spread through it, :func:`body_points`, and its ``volume``) in
    the convex hull of ``points`` ``(n, 3)``."""
    pts = np.asarray(points, float)
    nan = {"enclosed": False, "capture_index": math.nan, "centre_depth_m": math.nan,
           "hull_volume_ratio": math.nan}
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 4 or not np.all(np.isfinite(pts)):
        return nan
    try:
        hull = _hull(pts)
    except Exception:  # fewer than 4 distinct points, even joggled
        return nan
    a, b = hull.equations[:, :3], hull.equations[:, 3]
    c = np.asarray(center, float)
    depth = float(-np.max(a @ c + b))
    inside = np.max(np.asarray(inside_points, float) @ a.T + b, axis=1) <= 0.0
    return {"enclosed": bool(depth >= 0.0), "capture_index": float(np.mean(inside)),
            "centre_depth_m": depth, "hull_volume_ratio": float(hull.volume / volume)}


def opening_ratio(corner_points, center, axis, radius: float) -> float:
    """Largest distance of ``corner_points`` ``(k, 3)`` from the axis line, over ``radius``."""
    a, _, _ = _basis(axis)
    w = np.asarray(corner_points, float) - np.asarray(center, float)[None, :]
    r = np.linalg.norm(w - (w @ a)[:, None] * a[None, :], axis=1)
    return float(np.max(r) / radius)


def target_body(scenario):
    """The capture's target among the debris (``Scenario.target_index``), or None."""
    k = scenario.target_index()
    return None if k is None else scenario.debris[k]


def _peak(results, name: str, columns: tuple = (), block: int = 256) -> float:
    """Largest value of a sampled dataset, or of the ``columns`` of each sample (an index
    tuple after the sample axis), read in blocks of samples (large nets); nan where the
    dataset is not written or empty."""
    if name not in results.sample_names:
        return math.nan
    n = len(results.read("time", slice(None)))
    peak = -math.inf
    for start in range(0, n, block):
        chunk = results.read(name, slice(start, start + block))[(slice(None), *columns)]
        if chunk.size:
            peak = max(peak, float(np.max(chunk)))
    return peak if math.isfinite(peak) else math.nan


def _none_nan(v) -> float:
    return math.nan if v is None else float(v)


def run_metrics(results) -> dict[str, Any]:
    """Every metric column of :data:`METRIC_COLUMNS` from a finished run's Results."""
    s = results.summary
    ev = results.events
    out: dict[str, Any] = {"first_contact_s": _none_nan(ev["first_contact"]),
                           "closure_s": _none_nan(ev["closure"]),
                           "reopen_s": _none_nan(ev["reopen"])}
    out["closed"] = ev["closure"] is not None
    scenario = results.scenario
    target = target_body(scenario)
    last = results.read("node_position", -1)
    from ..results import debris_at, net_nodes

    own, corners, chaser = net_nodes(results)
    if target is not None:
        from ..model.shapes import closure_radius

        posed = debris_at(results, -1)[scenario.debris.index(target)]
        center, axis = posed.center, posed.axis
        out.update(enclosure(last[:own], center, *body_points(posed)))
        out["opening_ratio"] = opening_ratio(last[corners], center, axis,
                                             closure_radius(target))
    else:
        out.update({"enclosed": False, "capture_index": math.nan, "centre_depth_m": math.nan,
                    "hull_volume_ratio": math.nan, "opening_ratio": math.nan})
    out["captured"] = bool(out["closed"] and out["enclosed"])
    out["held"] = bool(out["captured"] and ev["reopen"] is None)
    out["peak_thread_tension_N"] = _peak(results, "thread_tension")
    out["peak_tether_tension_N"] = out["chaser_distance_m"] = math.nan
    if scenario.tether.enabled:  # the tether's threads and its winch line (the last line)
        threads = int(np.asarray(results.net["net_thread_count"]).reshape(-1)[0])
        tension = [_peak(results, "thread_tension", (slice(threads, None),)),
                   _peak(results, "line_state", (-1, 2))]
        out["peak_tether_tension_N"] = float(np.nanmax(tension))
        if target is not None:  # from the chaser's node, or a rigid chaser's centre
            at = (last[chaser] if chaser is not None
                  else debris_at(results, -1)[scenario.chaser.body].center)
            out["chaser_distance_m"] = float(np.linalg.norm(np.subtract(at, center)))
    out["mouth_closed_s"] = _none_nan(ev["mouth_closed"])
    out["peak_drawstring_tension_N"] = math.nan
    if scenario.closing.enabled:  # its first line; with pulley friction, its every segment
        out["peak_drawstring_tension_N"] = (
            _peak(results, "line_tension") if "line_tension" in results.sample_names
            else _peak(results, "line_state", (0, 2)))
    events = results.contact_events
    force, debris = events["peak_normal_force"], events["debris"]
    out["peak_contact_force_N"] = float(np.max(force[debris >= 0], initial=0.0))
    out["peak_self_contact_force_N"] = float(np.max(force[debris < 0], initial=0.0))
    out["contact_count"] = int(s["contact_count"] or 0)
    out["steps_accepted"] = int(s["steps_accepted"] or 0)
    out["simulated_time_s"] = _none_nan(s["simulated_time_s"])
    out["energy_balance_error"] = _none_nan(s["energy_balance_error"])
    out["integration_time_s"] = _none_nan(s["wall_time_s"])
    out["compile_time_s"] = _none_nan(s["compile_time_s"])
    return out


def failed_metrics() -> dict[str, Any]:
    """The metric columns of a run that did not finish: NaN, False, or -1 for counts."""
    out: dict[str, Any] = {k: math.nan for k in METRIC_COLUMNS}
    out.update({k: False for k in BOOL_COLUMNS})
    out.update({k: -1 for k in INT_COLUMNS})
    return out
