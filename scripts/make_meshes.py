"""Build the triangle meshes shipped with the package (src/tethernet/meshes), made by this
project from boxes (MIT, as the package):

* ``envisat-like.stl``: a satellite shaped after ESA's Envisat, the standard target of
  active-debris-removal studies: a 10 x 4 x 4 m bus, a 2 m boom of 0.4 x 0.4 m from the
  middle of its -z end, and a 14 x 5 m solar array, 0.1 m thick, beyond it in the bus's x-z
  plane; 26 m long in all, as Envisat. Body frame: z along the bus, the array's face normal
  along y. The three parts are separate closed boxes 2 cm apart (each closed and outward, so
  the whole is too), in metres.

``python scripts/make_meshes.py`` writes them; ``tests/test_shapes.py`` checks that the
shipped files are what this script makes.
"""

from pathlib import Path

import numpy as np
import trimesh

MESHES = Path(__file__).resolve().parents[1] / "src" / "tethernet" / "meshes"
GAP = 0.02  # m between the parts


def envisat_like() -> trimesh.Trimesh:
    bus = trimesh.creation.box(extents=[4.0, 4.0, 10.0])
    boom = trimesh.creation.box(extents=[0.4, 0.4, 2.0])
    boom.apply_translation([0.0, 0.0, -5.0 - GAP - 1.0])
    array = trimesh.creation.box(extents=[5.0, 0.1, 14.0])
    array.apply_translation([0.0, 0.0, -5.0 - GAP - 2.0 - GAP - 7.0])
    whole = trimesh.util.concatenate([bus, boom, array])
    # its bounding box centred on the origin (the body frame is set by the centroid at load)
    whole.apply_translation(-0.5 * (whole.bounds[0] + whole.bounds[1]))
    return whole


BUILDERS = {"envisat-like.stl": envisat_like}


def build(name: str) -> bytes:
    """The binary STL of mesh ``name``."""
    return BUILDERS[name]().export(file_type="stl")


if __name__ == "__main__":
    MESHES.mkdir(exist_ok=True)
    for name in BUILDERS:
        (MESHES / name).write_bytes(build(name))
        tm = trimesh.load(MESHES / name, force="mesh")
        print(f"{name}: {len(tm.faces)} triangles, {tm.volume:.2f} m^3, extents "
              f"{np.round(tm.extents, 3).tolist()} m, watertight {tm.is_watertight}")
