"""Sphere-sphere contact detection among all nodes with a uniform hash grid (docs/model.md §6).

Cells have the size of the largest sphere diameter, so two touching spheres lie in the same
or in neighbouring cells; nodes are bucketed by a hash of their cell with a counting sort, so
the cost grows with the number of nodes, not with its square.
"""

import math

import numpy as np
from . import kernel


@kernel
def _cell_hash(cx, cy, cz, mask):
    return ((cx * 73856093) ^ (cy * 19349663) ^ (cz * 83492791)) & mask


@kernel
def table_size(node_count):
    """Power of two >= 2 N, the hash table length."""
    t = 1
    while t < 2 * node_count:
        t *= 2
    return t


@kernel
def find_contacts(pos, radius, reach, cell_size, node_cell, node_hash, bucket_start,
                  bucket_nodes, out_i, out_j):
    """Write every pair ``i < j`` with ``|r_j - r_i| < reach (R_i + R_j)`` into
    ``out_i, out_j`` (``cell_size`` must be at least ``2 reach max R``; ``reach = 1`` finds
    the spheres that touch).

    Returns the number of pairs found, which may exceed ``len(out_i)`` (then only the first
    ``len(out_i)`` are written and the caller reports the overflow).
    """
    n = pos.shape[0]
    tsize = bucket_start.shape[0] - 1
    mask = tsize - 1
    inv = 1.0 / cell_size
    for b in range(tsize + 1):
        bucket_start[b] = 0
    for i in range(n):
        cx = int(math.floor(pos[i, 0] * inv))
        cy = int(math.floor(pos[i, 1] * inv))
        cz = int(math.floor(pos[i, 2] * inv))
        node_cell[i, 0] = cx
        node_cell[i, 1] = cy
        node_cell[i, 2] = cz
        h = _cell_hash(cx, cy, cz, mask)
        node_hash[i] = h
        bucket_start[h + 1] += 1
    for b in range(tsize):
        bucket_start[b + 1] += bucket_start[b]
    # counting sort: fill the buckets, advancing each start, then shift the starts back
    for i in range(n):
        h = node_hash[i]
        bucket_nodes[bucket_start[h]] = i
        bucket_start[h] += 1
    for b in range(tsize, 0, -1):
        bucket_start[b] = bucket_start[b - 1]
    bucket_start[0] = 0
    capacity = out_i.shape[0]
    count = 0
    for i in range(n):
        cx = node_cell[i, 0]
        cy = node_cell[i, 1]
        cz = node_cell[i, 2]
        for ox in range(-1, 2):
            for oy in range(-1, 2):
                for oz in range(-1, 2):
                    qx = cx + ox
                    qy = cy + oy
                    qz = cz + oz
                    h = _cell_hash(qx, qy, qz, mask)
                    for b in range(bucket_start[h], bucket_start[h + 1]):
                        j = bucket_nodes[b]
                        if j <= i:
                            continue
                        # a bucket holds every cell with this hash: keep only cell q
                        if node_cell[j, 0] != qx or node_cell[j, 1] != qy or node_cell[j, 2] != qz:
                            continue
                        dx = pos[j, 0] - pos[i, 0]
                        dy = pos[j, 1] - pos[i, 1]
                        dz = pos[j, 2] - pos[i, 2]
                        r = reach * (radius[i] + radius[j])
                        if dx * dx + dy * dy + dz * dz < r * r:
                            if count < capacity:
                                out_i[count] = i
                                out_j[count] = j
                            count += 1
    return count


def find_contacts_all_pairs(pos, radius, reach=1.0):
    """Reference all-pairs search (numpy, O(N^2)), for tests: sorted list of (i, j)."""
    d = np.linalg.norm(pos[None, :, :] - pos[:, None, :], axis=2)
    r = reach * (radius[None, :] + radius[:, None])
    i, j = np.nonzero(np.triu(d < r, k=1))
    return sorted(zip(i.tolist(), j.tolist()))
