"""Shared fixtures of the physics test suite.

Every simulation the suite needs is run once per session (session-scoped fixtures) into a
temporary folder, so the whole suite stays within a few minutes on two cores. The first use
compiles the numba kernels (about 40 s from a cold cache; later sessions load the cache).
"""

from __future__ import annotations

import numpy as np
import pytest

import tethernet
from tethernet.model.net import corner_signs
from tethernet.model.scenario import load_scenario
from tethernet.drivers.compiled import compile_kernels

CORNER_SIGNS = tuple(corner_signs())


def node_image(i: int, op: str, ns: int) -> int:
    """0-based node index that the square's symmetry ``op`` maps node ``i`` onto.

    ``op``: ``"x"`` (x -> -x), ``"y"`` (y -> -y) or ``"d"`` (x <-> y). Net node ``i`` sits in
    column ``i mod Ns``, row ``i div Ns`` (docs/model.md §2); corner mass ``Ns^2 + k`` has the
    corner signs of :func:`tethernet.model.net.corner_signs`.
    """
    n2 = ns * ns
    if i < n2:
        c, r = i % ns, i // ns
        if op == "x":
            c = ns - 1 - c
        elif op == "y":
            r = ns - 1 - r
        else:
            c, r = r, c
        return r * ns + c
    sx, sy = CORNER_SIGNS[i - n2]
    if op == "x":
        sx = -sx
    elif op == "y":
        sy = -sy
    else:
        sx, sy = sy, sx
    return n2 + CORNER_SIGNS.index((sx, sy))


SYMMETRY_MATRICES = {
    "x": np.diag([-1.0, 1.0, 1.0]),
    "y": np.diag([1.0, -1.0, 1.0]),
    "d": np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
}


def mirror_error(position: np.ndarray, ns: int) -> dict[str, np.ndarray]:
    """Per-sample max |r_image(i) - M r_i| (m) for each symmetry of the square."""
    n = position.shape[1]
    out = {}
    for op, m in SYMMETRY_MATRICES.items():
        perm = [node_image(i, op, ns) for i in range(n)]
        out[op] = np.max(np.abs(position[:, perm, :] - position @ m.T), axis=(1, 2))
    return out


@pytest.fixture(scope="session")
def symmetry():
    """Helpers for the square's reflections: ``node_image`` and ``mirror_error``."""
    return {"node_image": node_image, "mirror_error": mirror_error}


@pytest.fixture(scope="session", autouse=True)
def _compiled():
    """Compile (or load) the kernels once, before any test times anything."""
    compile_kernels()


def _run(tmp_path_factory, name, overrides, label):
    out = tmp_path_factory.mktemp(label)
    return tethernet.run(load_scenario(name, overrides), out=out)


@pytest.fixture(scope="session")
def deployment_run(tmp_path_factory):
    """The paper's deployment in 0 g, 2.5 s (docs/model.md §11), default settings."""
    return _run(tmp_path_factory, "deployment", None, "deployment")


@pytest.fixture(scope="session")
def free_flight_run(tmp_path_factory):
    """Free flight (spinning, drifting deployed net), 0.3 s, with thread damping."""
    return _run(tmp_path_factory, "free-flight", {"duration": 0.3}, "free-flight")


@pytest.fixture(scope="session")
def free_flight_undamped_run(tmp_path_factory):
    """Free flight, 0.3 s, ``net.beta = 0`` (no dissipation anywhere)."""
    return _run(tmp_path_factory, "free-flight", {"duration": 0.3, "net.beta": 0.0},
                "free-flight-undamped")


@pytest.fixture(scope="session")
def ground_impact_run(tmp_path_factory):
    """The deployed net falling 1 m onto the ground under 1 g, 2 s (docs/model.md §11), default
    contact models (Hunt-Crossley, damped bristle)."""
    return _run(tmp_path_factory, "ground-impact", None, "ground-impact")


@pytest.fixture(scope="session")
def ground_impact_frictionless_run(tmp_path_factory):
    """Ground impact, Hunt-Crossley without friction."""
    return _run(tmp_path_factory, "ground-impact", {"contact.friction": "none"},
                "ground-impact-none")


@pytest.fixture(scope="session")
def capture_short_run(tmp_path_factory):
    """Capture (docs/model.md §11), Hunt-Crossley without friction, shortened to 2.0 s."""
    return _run(tmp_path_factory, "capture", {"duration": 2.0, "contact.friction": "none"},
                "capture-short-none")


@pytest.fixture(scope="session")
def capture_short_bristle_run(tmp_path_factory):
    """Capture, Hunt-Crossley with the damped bristle, shortened to 2.0 s."""
    return _run(tmp_path_factory, "capture", {"duration": 2.0, "contact.friction": "bristle"},
                "capture-short-bristle")


@pytest.fixture(scope="session")
def capture_full_run(tmp_path_factory):
    """The full 8 s capture, Hunt-Crossley without friction (about 10 s of wall time)."""
    return _run(tmp_path_factory, "capture", {"contact.friction": "none"}, "capture-full")


@pytest.fixture(scope="session")
def paper_net():
    """The paper's net (Ns = 6) built from the deployment scenario."""
    from tethernet.model.net import build_net

    s = load_scenario("deployment")
    return build_net(s.net, s.material_table())


@pytest.fixture
def system_angular_momentum():
    """``h(results, model) -> (h, c_s)``: the angular momentum (K, 3) of every node and of the
    first debris, a free body, about the system's centre of mass ``c_s`` (K, 3) at each sample,
    ``sum m (x - c_s) x v + M (c - c_s) x V + R I omega`` (docs/model.md §14.3)."""
    from tethernet.model.rigid import rotation_matrix

    def h(r, model):
        m, big = model.net.node_mass, model.system.debris_mass[0]
        inertia = model.system.debris_inertia[0]
        x, v = r.node_position, r.node_velocity
        c, cv = r.body_position[:, 0], r.body_velocity[:, 0]
        cs = (np.einsum("i,kij->kj", m, x) + big * c) / (m.sum() + big)
        out = np.einsum("i,kij->kj", m, np.cross(x - cs[:, None], v)) + big * np.cross(c - cs,
                                                                                       cv)
        for k, q in enumerate(r.body_orientation[:, 0]):
            turn = rotation_matrix(q)
            out[k] += turn @ inertia @ turn.T @ r.body_angular_velocity[k, 0]
        return out, cs

    return h

