"""The 4-D feature vectors [lambda * c'(v), p(v)] (paper Eq. 6-8) and their PCA.

`tick` (optional) is a sign of life between the long steps over all faces: the row-wise
ones run in slices (cores.by_slices), the sums and BLAS products whole (slices would sum
in another order) on a thread while the caller reports (cores.quietly)."""

import numpy as np

from .cores import by_slices, quietly


def principal_axes(points, w, tick=None):
    """(mean, points - mean, principal axes) of points weighted by w (summing to 1): the
    axes are the columns, by ascending variance."""
    mean = quietly(tick, lambda: w @ points)
    centred = by_slices(tick, len(points), lambda rows: points[rows] - mean)
    cov = quietly(tick, lambda: (centred * w[:, None]).T @ centred)
    return mean, centred, np.linalg.eigh(cov)[1]


def principal_frame(points, weight, tick=None):
    """Rotate points into their own (weighted) principal axes, so that the bounding-box
    normalisation of Eq. 6-8 does not depend on how the mesh is oriented in the world."""
    w = weight / weight.sum() if weight.sum() > 0 else np.full(len(points), 1 / len(points))
    _, centred, axes = principal_axes(points, w, tick)
    return quietly(tick, lambda: centred @ axes[:, ::-1])


def normalise_coordinates(points, tick=None):
    """Each coordinate mapped to [0, 1] by its min and max (Eq. 6-8); a flat axis maps to 0."""
    # Column by column (points.min(0) and max(0) over the (m, 3) points took 81 ms at 1.1M
    # faces, the columns' 16 ms; the same extremes).
    lo = np.array([column.min() for column in points.T])
    hi = np.array([column.max() for column in points.T])
    span = hi - lo
    safe = np.where(span > 0, span, 1.0)
    flat = ~(span > 0)

    def scaled(rows):  # np.where(span > 0, (points - lo) / safe, 0.0) without its copies
        out = points[rows] - lo
        out /= safe
        out[:, flat] = 0.0
        return out

    return by_slices(tick, len(points), scaled)


def feature_vectors(centroid, protrusion, lam, area=None, align_axes=False, tick=None):
    """X(v) = [lam * c'(v), p(v)] for every face (dual vertex)."""
    points = principal_frame(centroid, area, tick) if align_axes else centroid
    coordinates = normalise_coordinates(points, tick)
    del points
    return by_slices(tick, len(coordinates), lambda rows: np.column_stack(
        [lam * coordinates[rows], protrusion[rows]]))


def pca(features, tick=None):
    """Principal axes of the features, by decreasing variance, the first one oriented so
    that protrusion loads positively (LAPACK's sign is arbitrary; with a negative loading
    the search for parts would start inside the body)."""
    mean = quietly(tick, features.mean, 0)
    centred = by_slices(tick, len(features), lambda rows: features[rows] - mean)
    cov = quietly(tick, lambda: centred.T @ centred) / max(len(features), 1)
    variance, axes = np.linalg.eigh(cov)
    order = np.argsort(variance)[::-1]
    variance, axes = np.maximum(variance[order], 0.0), axes[:, order]
    # Orient every axis deterministically; the first by its protrusion loading.
    for j in range(axes.shape[1]):
        ref = axes[-1, j] if j == 0 and abs(axes[-1, j]) > 1e-12 else axes[np.argmax(np.abs(axes[:, j])), j]
        if ref < 0:
            axes[:, j] = -axes[:, j]
    total = variance.sum()
    ratio = variance / total if total > 0 else np.zeros_like(variance)
    return quietly(tick, lambda: centred @ axes), ratio, axes
