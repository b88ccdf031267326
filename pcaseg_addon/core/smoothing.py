"""Umbrella-operator smoothing (paper Eq. 1-2)."""

import numpy as np
import scipy.sparse as sp

from .cores import quietly
from .mesh import unique_edges


def umbrella_operator(mesh, tick=None):
    """Sparse row-stochastic matrix W with (W v)_i = mean of the neighbours of vertex i.
    With `tick`, its two sorts run on a thread while the caller calls tick()."""
    edges = quietly(tick, unique_edges, mesh)
    n = len(mesh.vertices)
    rows = np.concatenate([edges[:, 0], edges[:, 1]])
    cols = np.concatenate([edges[:, 1], edges[:, 0]])
    degree = np.bincount(rows, minlength=n).astype(np.float64)
    weight = 1.0 / degree[rows]
    return quietly(tick, sp.csr_matrix, (weight, (rows, cols)), shape=(n, n))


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
    w = umbrella_operator(mesh, None if progress is None else (lambda: progress(0.0)))
    if progress is not None:
        progress(0.0)
    # v + delta*(W v - v) = (1-delta) v + delta W v, applied as one sparse operator.
    step = (1.0 - delta) * sp.identity(w.shape[0], format="csr") + delta * w
    if progress is not None:
        progress(0.0)
    for i in range(int(iterations)):
        v = step @ v
        if progress is not None:
            progress((i + 1) / iterations)
    return v
