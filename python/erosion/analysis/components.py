"""Connected groups of nodes: the target's body and what is cut off from it.

Below ``analysis`` and ``removal``, which both use it.
"""

from __future__ import annotations

import numpy as np

from .. import core


def connected_components(x: np.ndarray, radius: float) -> np.ndarray:
    """Label of the connected group of every particle (particles closer than radius are linked).

    x has shape (dim, n). Labels are the smallest index in each group.
    """
    n = x.shape[1]
    # radius: one for all, or per particle (then pairs closer than the mean of theirs are linked)
    pairs = core.neighbour_pairs(np.asfortranarray(x), np.broadcast_to(np.asarray(radius, dtype=float), (n,)),
                                 1.0, "cells")
    parent = np.arange(n)

    def find(a):
        root = a
        while parent[root] != root:
            root = parent[root]
        while parent[a] != root:
            parent[a], a = root, parent[a]
        return root

    for i, j in pairs:
        ri, rj = find(i), find(j)
        if ri != rj:
            if ri < rj:
                parent[rj] = ri
            else:
                parent[ri] = rj
    return np.array([find(i) for i in range(n)])


def main_body(x: np.ndarray, itype: np.ndarray, d) -> np.ndarray:
    """Mask of the target's connected body: the group that holds the fixed layers (d: spacing, or per node)."""
    lab = connected_components(x, 1.5 * d)
    fixed = itype <= 0
    if np.any(fixed):
        vals, counts = np.unique(lab[fixed], return_counts=True)
    else:
        vals, counts = np.unique(lab, return_counts=True)
    return lab == vals[np.argmax(counts)]
