"""Umbrella-operator smoothing (paper Eq. 1-2)."""

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph

from .cores import SLICE_ROWS, quietly
from .dual_graph import symmetric_matrix
from .mesh import unique_edges

# The vertices are renumbered for the products when there are this many or more: the
# welded vertices come sorted by x, so a row's neighbours lie up to thousands of rows apart,
# and beyond the caches that makes each product wait on memory. Measured (CPU s of 100
# products): the bunny x16's 556k vertices 2.12-2.25 as numbered, 1.10-1.16 renumbered; Hand1's
# 50k 0.12-0.15 either way (its vertices fit in the caches) ...
LOCAL_ORDER_VERTICES = 200_000
# ... and the products are at least this many, twice what the renumbering costs in
# products' gain (at 556k vertices 0.03 s for the order, 0.1-0.12 s for the matrix).
LOCAL_ORDER_ITERATIONS = 30


def umbrella_operator(mesh, tick=None):
    """Sparse row-stochastic matrix W with (W v)_i = mean of the neighbours of vertex i.
    With `tick`, the edges' sort runs on a thread while the caller calls tick(). The
    edges are sorted pairs without repeats, so the matrix is built in linear passes
    (dual_graph.symmetric_matrix), not by a second sort of every entry: the arrays
    csr_matrix((1 / degree[rows], (rows, cols))) gives."""
    edges = quietly(tick, unique_edges, mesh)
    n = len(mesh.vertices)
    w = symmetric_matrix(edges[:, 0], edges[:, 1], np.ones(len(edges)), n, tick)
    degree = np.diff(w.indptr)
    share = 1.0 / np.maximum(degree, 1)
    if tick is None:
        w.data = np.repeat(share, degree)
        return w
    # Row by row, in blocks of rows with a tick between (6M entries at 2M faces).
    tick()
    for at in range(0, n, SLICE_ROWS):
        rows = slice(at, at + SLICE_ROWS)
        w.data[w.indptr[at]:w.indptr[min(at + SLICE_ROWS, n)]] = np.repeat(share[rows],
                                                                             degree[rows])
        tick()
    return w


def smooth_vertices(mesh, delta, iterations, progress=None):
    """Return a smoothed copy of the vertex positions: v <- v + delta * L(v), `iterations` times.

    L(v) is the umbrella operator, mean(neighbours) - v. The input array is never modified.
    (Measured at 1M faces: float32 and the products into one reused array were no faster,
    one coordinate at a time no faster renumbered (and slower at 100k); the sparse product
    is bound by memory reads, 17-22 ms a product as numbered, 11 ms renumbered:
    _local_order. Rows shared with a second thread: 1.3x faster alone, but with two cores
    the caller's work beside the smoothing (pipeline._smooth_beside_topology) takes longer
    than the products at 1M, and at 100k it gained nothing: 0.31-0.34 s against 0.34-0.45.)
    """
    v = np.array(mesh.vertices, dtype=np.float64, copy=True)
    if iterations <= 0 or delta == 0:
        return v
    if progress is not None:
        progress(0.0)
    tick = None if progress is None else (lambda: progress(0.0))
    w = umbrella_operator(mesh, tick)
    if progress is not None:
        progress(0.0)
    # v + delta*(W v - v) = (1-delta) v + delta W v, applied as one sparse operator (built
    # on a thread while the caller reports: scipy's sparse sums release the GIL).
    step = quietly(tick, lambda: (1.0 - delta) * sp.identity(w.shape[0], format="csr")
                   + delta * w)
    del w
    if progress is not None:
        progress(0.0)
    # Renumbered for the products (where they pay for it), numbered back at the end.
    order = quietly(tick, _local_order, step, iterations)
    if order is not None:
        step = quietly(tick, _renumbered, step, order)
        v = v[order]
        if progress is not None:
            progress(0.0)
    for i in range(int(iterations)):
        v = step @ v
        if progress is not None:
            progress((i + 1) / iterations)
    if order is not None:
        renumbered, v = v, np.empty_like(v)
        v[order] = renumbered
    return v


def _local_order(step, iterations):
    """An order of the vertices in which neighbours are near in memory, or None where the
    products would not pay for it: breadth first from vertex 0 (the matrix is symmetric,
    so directed=True follows the same edges without a transpose). Not on a mesh of
    several pieces, which that does not reach: reverse Cuthill-McKee orders each piece,
    but it holds the GIL (0.14 s at 556k vertices), and on the 2M ogre's pieces the caller
    was silent for 0.26 s with one core and 0.35 s with two."""
    n = step.shape[0]
    if n < LOCAL_ORDER_VERTICES or iterations < LOCAL_ORDER_ITERATIONS:
        return None
    order = csgraph.breadth_first_order(step, 0, directed=True, return_predecessors=False)
    return order.astype(np.int64) if len(order) == n else None


def _renumbered(step, order):
    """step with its rows and columns renumbered, vertex order[r] becoming r: each row's
    entries kept in their stored order (so not sorted by column any more), whose products
    sum in that order, so every product is the same, bit for bit, renumbered."""
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    counts = np.diff(step.indptr)[order]
    indptr = np.zeros(len(order) + 1, step.indptr.dtype)
    np.cumsum(counts, out=indptr[1:])
    source = np.repeat(step.indptr[order] - indptr[:-1], counts)
    source += np.arange(indptr[-1])
    indices = rank.astype(step.indices.dtype)[step.indices[source]]
    out = sp.csr_matrix((step.data[source], indices, indptr), shape=step.shape)
    out.has_sorted_indices = False
    return out
