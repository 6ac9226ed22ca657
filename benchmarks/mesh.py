"""The cost of one node's contact query against a mesh, by its triangle count, beside the
analytic sphere's (docs/model.md §14.8):

    python benchmarks/mesh.py [--queries N]

Icospheres of radius 1 m (20 to 81 920 triangles) and the analytic sphere are queried at the
same N points near the surface (within a node radius, 0.0114 m, outside and inside), in one
compiled loop each (compilation excluded); prints nanoseconds per query and the ratio to the
sphere, and the hierarchy's depth and node count. The points are random, each query a full
walk of the tree reading another part of the mesh; "path" is one contact slot carried along
the surface (N steps round it, in and out of contact), as in a run: it searches its list of
nearby triangles, remade when it has moved a node radius.
"""

import argparse
import time

import numba
import numpy as np
import trimesh

from tethernet.kernels import geometry as g
from tethernet.kernels.state import MeshCache, new_mesh_cache
from tethernet.model import shapes

R = 0.0114


@numba.njit(cache=False)
def _mesh_loop(points, tri, normals, lo, hi, nodes, cache):
    acc = 0.0
    for k in range(points.shape[0]):
        delta = g.mesh_contact(points[k, 0], points[k, 1], points[k, 2], R, 0, tri, normals, lo,
                               hi, nodes, cache, 0)[0]
        if delta > -np.inf:
            acc += delta
    return acc


@numba.njit(cache=False)
def _sphere_loop(points):
    acc = 0.0
    for k in range(points.shape[0]):
        acc += g.sphere_contact(points[k, 0], points[k, 1], points[k, 2], R, 0.0, 0.0, 0.0,
                                1.0)[0]
    return acc


def _time(fn, *args, repeat=5):
    fn(*args)  # compile
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(*args)
        best = min(best, time.perf_counter() - t0)
    return best


def _depth(nodes, k=0):
    if nodes[k, 1] > 0:
        return 1
    right = k + 1
    # the second child is the node after the first child's subtree
    return 1 + max(_depth(nodes, right), _depth(nodes, nodes[right, 2]))


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--queries", type=int, default=200_000)
    a = p.parse_args(argv)
    rng = np.random.default_rng(1)
    dirs = rng.normal(size=(a.queries, 3))
    points = dirs / np.linalg.norm(dirs, axis=1)[:, None] * (1.0 + rng.uniform(-R, R,
                                                                               (a.queries, 1)))
    base = _time(_sphere_loop, points) / a.queries
    print(f"analytic sphere: {base * 1e9:8.1f} ns per query")
    # a node's path: along the surface at 0.1 mm a step, in and out of contact
    s = np.linspace(0.0, 1.0, a.queries)
    track = np.c_[np.cos(20 * s), np.sin(20 * s), 0.3 * np.sin(7 * s)]
    track *= ((1.0 + R * np.sin(300 * s)) / np.linalg.norm(track, axis=1))[:, None]
    print(f"{'triangles':>10s} {'tree nodes':>10s} {'depth':>6s} {'ns/query':>9s} "
          f"{'/ sphere':>9s} {'path ns':>9s} {'/ sphere':>9s}")
    import tempfile
    from pathlib import Path

    from tethernet.model.scenario import DebrisConfig

    with tempfile.TemporaryDirectory() as tmp:
        for sub in range(0, 7):
            path = Path(tmp) / f"ico{sub}.stl"
            trimesh.creation.icosphere(subdivisions=sub, radius=1.0).export(path)
            m = shapes.load_mesh(DebrisConfig(type="mesh", mesh=str(path)))
            walk = MeshCache(**new_mesh_cache(1, False))  # the full walk at every query
            cost = _time(_mesh_loop, points, m.triangles, m.normals, m.lo, m.hi, m.nodes,
                         walk) / a.queries
            # one slot moving along a path: its list of nearby triangles, remade as it goes
            listed = MeshCache(**new_mesh_cache(1, True))
            path_cost = _time(_mesh_loop, track, m.triangles, m.normals, m.lo, m.hi, m.nodes,
                              listed) / len(track)
            print(f"{len(m.triangles):10d} {len(m.nodes):10d} {_depth(m.nodes):6d} "
                  f"{cost * 1e9:9.1f} {cost / base:9.1f} {path_cost * 1e9:9.1f} "
                  f"{path_cost / base:9.1f}")


if __name__ == "__main__":
    main()
