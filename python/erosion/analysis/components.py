"""Connected groups of nodes: the target's body and what is cut off from it.

Below ``analysis`` and ``removal``, which both use it.
"""

from __future__ import annotations

import numpy as np

from .. import core


def graph_components(n: int, i, j) -> np.ndarray:
    """The connected components of the graph of n items with the links (i, j): each item's
    label, the smallest item of its component (scipy.sparse.csgraph, the one place the project
    computes components)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components as _cc

    i = np.asarray(i, dtype=np.int64).ravel()
    j = np.asarray(j, dtype=np.int64).ravel()
    graph = coo_matrix((np.ones(i.size, dtype=np.int8), (i, j)), shape=(n, n))
    _, lab = _cc(graph, directed=False)
    smallest = np.full(lab.max() + 1 if n else 0, n, dtype=np.int64)
    np.minimum.at(smallest, lab, np.arange(n))
    return smallest[lab]


def connected_components(x: np.ndarray, radius: float) -> np.ndarray:
    """Label of the connected group of every particle (particles closer than radius are linked).

    x has shape (dim, n). Labels are the smallest index in each group.
    """
    n = x.shape[1]
    # radius: one for all, or per particle (then pairs closer than the mean of theirs are linked)
    pairs = np.asarray(core.neighbour_pairs(np.asfortranarray(x), np.broadcast_to(np.asarray(radius, dtype=float),
                                                                                     (n,)), 1.0, "cells"))
    pairs = pairs.reshape(-1, 2)
    return graph_components(n, pairs[:, 0], pairs[:, 1])


def main_body(x: np.ndarray, itype: np.ndarray, d) -> np.ndarray:
    """Mask of the target's connected body: the group that holds the fixed layers (d: spacing, or per node)."""
    lab = connected_components(x, 1.5 * d)
    fixed = itype <= 0
    if np.any(fixed):
        vals, counts = np.unique(lab[fixed], return_counts=True)
    else:
        vals, counts = np.unique(lab, return_counts=True)
    return lab == vals[np.argmax(counts)]
