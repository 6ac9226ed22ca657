"""Two bodies that pass through each other (docs/model.md §14.9, model/clearance.py): the
solids' signed distances by hand, the surface samples, and the run summary that names the pair,
from when and how deep, where contact between two bodies is not modelled."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tethernet import runner
from tethernet.model.clearance import overlaps, signed_distance, surface_samples
from tethernet.model.scenario import DebrisConfig, load_scenario
from tethernet.model.system import assemble


def _body(**kw) -> DebrisConfig:
    return load_scenario({"name": "x", "debris": [kw]}).debris[0]


def test_signed_distances_by_hand():
    """Negative inside, the distance to the surface outside: the cylinder (R = 1, H = 2) -1 at
    its centre, 1 beside its side, sqrt(2) and ``hypot(2 sqrt 2 - 1, 1)`` beyond its rim, -0.1
    under its top; the box (2 x 2 x 2) -1, 1, sqrt(2) off an edge, sqrt(3) off a corner; the
    sphere |p| - R; the ground its height over the plane."""
    cyl = _body(type="cylinder", radius=1.0, height=2.0)
    box = _body(type="box", size=[2.0, 2.0, 2.0])
    sph = _body(type="sphere", radius=0.5)
    ground = _body(type="ground")
    p = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 0.0, 2.0], [2.0, 2.0, 2.0],
                  [0.0, 0.0, 0.9]])
    beyond = math.hypot(2.0 * math.sqrt(2.0) - 1.0, 1.0)  # (2, 2, 2): past the rim
    assert signed_distance(cyl, p) == pytest.approx([-1.0, 1.0, math.sqrt(2.0), beyond, -0.1],
                                                    abs=1e-15)
    assert signed_distance(box, p) == pytest.approx([-1.0, 1.0, math.sqrt(2.0), math.sqrt(3.0),
                                                     -0.1], abs=1e-15)
    assert signed_distance(sph, p) == pytest.approx(np.linalg.norm(p, axis=1) - 0.5, abs=1e-15)
    assert np.array_equal(signed_distance(ground, p), p[:, 2])


def test_a_meshs_signed_distance_is_its_solids(tmp_path):
    """A box written as a triangle mesh: its signed distance at 200 points in and around it is
    the analytic box's, to 1e-12 m."""
    import trimesh

    trimesh.creation.box(extents=[1.0, 2.0, 3.0]).export(tmp_path / "box.stl")
    mesh = load_scenario({"name": "x", "debris": [{"type": "mesh", "mesh": str(
        tmp_path / "box.stl")}]}).debris[0]
    box = _body(type="box", size=[1.0, 2.0, 3.0])
    p = np.random.default_rng(3).uniform(-2.5, 2.5, (200, 3))
    assert np.allclose(signed_distance(mesh, p), signed_distance(box, p), rtol=0.0, atol=1e-12)


@pytest.mark.parametrize("kind", [dict(type="cylinder", radius=0.7, height=1.2),
                                  dict(type="sphere", radius=0.4),
                                  dict(type="box", size=[1.0, 0.5, 2.0])])
def test_surface_samples_lie_on_the_surface_a_tenth_of_the_reach_apart(kind):
    """Every sample on the solid's surface (signed distance 0 to 1e-12 m), and every point of
    the surface within a tenth of the body's reach of a sample (tested at 400 points of it)."""
    from tethernet.model.shapes import reach, surface

    d = _body(**kind)
    p = surface_samples(d)
    assert np.max(np.abs(signed_distance(d, p))) < 1e-12
    v, f = surface(d)
    w = np.random.default_rng(0).dirichlet(np.ones(3), 400)
    tri = f[np.random.default_rng(1).integers(0, len(f), 400)]
    q = np.einsum("kj,kjc->kc", w, v[tri])
    nearest = np.min(np.linalg.norm(q[:, None, :] - p[None, :, :], axis=2), axis=1)
    assert nearest.max() < reach(d) / 10.0


def _pass(debris, duration=2.0, gravity=(0.0, 0.0, 0.0)):
    s = load_scenario({"name": "pass", "duration": duration,
                       "net": {"nodes_per_side": 3, "mesh_length": 0.5,
                               "corner_thread_length": 0.70711},
                       "initial": {"center": [0.0, 30.0, 30.0]},
                       "environment": {"gravity": list(gravity)},
                       "debris": debris, "output": {"interval": 0.01}})
    return s


def test_two_bodies_that_pass_through_each_other_are_named_in_the_summary(tmp_path):
    """Two 1 m cubes flying at each other at 1 m/s each, their faces 3 m apart: they touch at
    1.5 s, and the summary says that they pass through each other from the next sample, 1.51
    s, half a cube deep at the most; the same cubes flying apart are not named."""
    cube = {"type": "box", "size": [1.0, 1.0, 1.0], "motion": "prescribed",
            "material": "aluminium"}
    s = _pass([{**cube, "center": [-2.0, 0.0, 0.0], "velocity": [1.0, 0.0, 0.0]},
               {**cube, "center": [2.0, 0.0, 0.0], "velocity": [-1.0, 0.0, 0.0]}])
    r = runner.run_model(assemble(s), tmp_path / "in")
    assert r.summary["message"].startswith(
        "debris[0] and debris[1] pass through each other from t = 1.51 s (up to 0.5 m deep")
    assert "contact between two bodies is not modelled" in r.summary["message"]
    apart = _pass([{**cube, "center": [-2.0, 0.0, 0.0], "velocity": [-1.0, 0.0, 0.0]},
                   {**cube, "center": [2.0, 0.0, 0.0], "velocity": [1.0, 0.0, 0.0]}])
    assert runner.run_model(assemble(apart), tmp_path / "apart").summary["message"] == ""


def test_a_free_body_falling_through_the_ground_is_named(tmp_path):
    """A free sphere of radius 0.5 m dropped from 1 m above the ground under 9.81 m/s^2 reaches
    it at ``sqrt(2 * 0.5 / 9.81)`` = 0.319 s: the summary names the pair from the next sample,
    0.32 s. A box resting on the ground (its face on the plane) touches it and is not named."""
    ground = {"type": "ground", "center": [0.0, 0.0, 0.0], "axis": [0.0, 0.0, 1.0]}
    ball = {"type": "sphere", "radius": 0.5, "center": [0.0, 0.0, 1.0], "motion": "free",
            "mass": 10.0, "material": "aluminium"}
    r = runner.run_model(assemble(_pass([ground, ball], 0.5, (0.0, 0.0, -9.81))), tmp_path)
    assert r.summary["message"].startswith(
        "debris[0] and debris[1] pass through each other from t = 0.32 s")
    s = _pass([ground, {"type": "box", "size": [1.0, 1.0, 1.0], "center": [0.0, 0.0, 0.5],
                        "material": "aluminium"}])
    assert overlaps(s, np.array([0.0])) == ([], None)


def test_the_overlap_test_keeps_to_its_time_budget_and_says_where_it_stopped():
    """With no time left the test stops at the first close sample and says so; with its
    budget it tests them all."""
    from tethernet.model.clearance import overlap_notes

    cube = {"type": "box", "size": [1.0, 1.0, 1.0], "motion": "prescribed",
            "material": "aluminium"}
    s = _pass([{**cube, "center": [0.0, 0.0, 0.0]}, {**cube, "center": [1.5, 0.0, 0.0]}])
    times = np.linspace(0.0, 1.0, 11)
    centers = np.broadcast_to(np.array([[0.0, 0.0, 0.0], [1.5, 0.0, 0.0]]), (11, 2, 3))
    turns = np.broadcast_to(np.array([1.0, 0.0, 0.0, 0.0]), (11, 2, 4))
    assert overlaps(s, times, centers, turns) == ([], None)
    assert overlap_notes(s, times, centers, turns, budget=-1.0) == [
        "bodies passing through each other were looked for up to t = 0 s only (the test's "
        "-1 s budget ran out)"]


def test_a_failing_overlap_test_costs_the_run_nothing(tmp_path, monkeypatch):
    """Where the test itself fails (here: made to raise), the run still completes and writes
    its summary, whose message says that the test failed."""
    import tethernet.drivers.output as output

    def broken(*args, **kwargs):
        raise ModuleNotFoundError("No module named 'rtree'")

    monkeypatch.setattr(output, "overlap_notes", broken)
    cube = {"type": "box", "size": [1.0, 1.0, 1.0], "motion": "prescribed",
            "material": "aluminium"}
    s = _pass([{**cube, "center": [-2.0, 0.0, 0.0]}, {**cube, "center": [2.0, 0.0, 0.0]}], 0.1)
    r = runner.run_model(assemble(s), tmp_path)
    assert r.summary["status"] == "complete"
    assert r.summary["message"] == ("the test for bodies passing through each other failed "
                                    "(ModuleNotFoundError(\"No module named 'rtree'\"))")
