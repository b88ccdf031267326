"""Umbrella-operator smoothing (paper Eq. 1-2)."""

import numpy as np
import scipy.sparse as sp

from .cores import SLICE_ROWS, quietly
from .dual_graph import symmetric_matrix
from .mesh import unique_edges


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
    (Measured at 1M faces: rows split between two threads and float32 were no faster; the
    sparse product is bound by memory reads, 17 ms per step.)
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
    if progress is not None:
        progress(0.0)
    for i in range(int(iterations)):
        v = step @ v
        if progress is not None:
            progress((i + 1) / iterations)
    return v
