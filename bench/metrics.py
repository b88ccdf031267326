"""Princeton Segmentation Benchmark metrics (Chen, Golovinskiy, Funkhouser, SIGGRAPH 2009).

The definitions follow the benchmark's evaluation code (``segEval``), with ``labels`` in
the role of its input segmentation and ``ground_truth`` in the role of its reference:

- Rand index error: fraction of face pairs on which the two segmentations disagree
  (one groups the pair, the other separates it); counted over faces, not areas.
- Hamming distance: area-weighted. ``Rm`` (missing rate) sums, over ground-truth
  segments, the area outside their best-overlapping segment of ``labels``; ``Rf``
  (false-alarm rate) the same the other way; ``HD = (Rm + Rf) / 2``.
- GCE / LCE: Martin et al.'s global and local consistency errors, counted in faces.
- Cut discrepancy: geodesic distance along mesh edges from each cut vertex of one
  segmentation to the nearest cut vertex of the other, pooled over both directions
  (sum of all distances / number of cut vertices of both), divided by the mesh's average
  radius (area-weighted mean distance of face centroids to the area-weighted centroid).
  It is undefined (NaN) when either segmentation has no cut.

Everything works on the non-empty cells of the contingency table, so the cost is O(m).
"""

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from pcaseg_addon.core.mesh import PolygonMesh, face_geometry, flatten_faces

__all__ = [
    "rand_index_error",
    "hamming_distance",
    "consistency_errors",
    "cut_discrepancy",
    "evaluate_segmentation",
    "SegmentationEvaluator",
    "METRIC_NAMES",
    "border_jaggedness",
    "mirror_consistency",
]

METRIC_NAMES = ("RI", "HD", "Rm", "Rf", "GCE", "LCE", "CD")


def _contingency(labels, ground_truth, weights=None):
    """Non-empty cells of the overlap table: (row, col, faces, weight per cell, n_rows, n_cols)."""
    labels = np.asarray(labels).ravel()
    ground_truth = np.asarray(ground_truth).ravel()
    if labels.shape != ground_truth.shape:
        raise ValueError(
            f"the segmentations label different numbers of faces ({labels.size} vs {ground_truth.size})."
        )
    if labels.size == 0:
        raise ValueError("the segmentations are empty.")
    _, rows = np.unique(labels, return_inverse=True)
    _, cols = np.unique(ground_truth, return_inverse=True)
    n_rows, n_cols = int(rows.max()) + 1, int(cols.max()) + 1
    cells, cell_of_face, faces_in_cell = np.unique(
        rows.astype(np.int64) * n_cols + cols, return_inverse=True, return_counts=True
    )
    weight = None if weights is None else np.bincount(cell_of_face.ravel(), weights, minlength=cells.size)
    return cells // n_cols, cells % n_cols, faces_in_cell.astype(np.float64), weight, n_rows, n_cols


def _pairs(count):
    return count * (count - 1) / 2.0


def rand_index_error(labels, ground_truth):
    """1 - Rand index over face pairs (0 = identical partitions)."""
    row, col, n_cell, _, n_rows, n_cols = _contingency(labels, ground_truth)
    n = n_cell.sum()
    if n < 2:
        return 0.0
    row_size = np.bincount(row, n_cell, minlength=n_rows)
    col_size = np.bincount(col, n_cell, minlength=n_cols)
    # Pairs together in exactly one of the two segmentations disagree.
    disagree = _pairs(row_size).sum() + _pairs(col_size).sum() - 2.0 * _pairs(n_cell).sum()
    return float(disagree / _pairs(n))


def hamming_distance(labels, ground_truth, face_area):
    """Area-weighted Hamming distance: dict with HD = (Rm + Rf) / 2, Rm and Rf."""
    face_area = np.asarray(face_area, np.float64).ravel()
    row, col, _, area, n_rows, n_cols = _contingency(labels, ground_truth, face_area)
    total = face_area.sum()
    if not total > 0:
        raise ValueError("the mesh has zero total area, so the Hamming distance is undefined.")
    best_for_col = np.zeros(n_cols)
    np.maximum.at(best_for_col, col, area)
    best_for_row = np.zeros(n_rows)
    np.maximum.at(best_for_row, row, area)
    # Clamped: rounding can make "total minus the sum of its parts" a hair negative.
    missing = max(0.0, (total - best_for_col.sum()) / total)
    false_alarm = max(0.0, (total - best_for_row.sum()) / total)
    return {"HD": float((missing + false_alarm) / 2), "Rm": float(missing), "Rf": float(false_alarm)}


def consistency_errors(labels, ground_truth):
    """(GCE, LCE), Martin et al.'s consistency errors counted in faces."""
    row, col, n_cell, _, n_rows, n_cols = _contingency(labels, ground_truth)
    n = n_cell.sum()
    row_size = np.bincount(row, n_cell, minlength=n_rows)[row]
    col_size = np.bincount(col, n_cell, minlength=n_cols)[col]
    # Every face of a cell has the same local refinement error |R1 \ R2| / |R1|.
    error_12 = 1.0 - n_cell / row_size
    error_21 = 1.0 - n_cell / col_size
    gce = min((n_cell * error_12).sum(), (n_cell * error_21).sum()) / n
    lce = (n_cell * np.minimum(error_12, error_21)).sum() / n
    return float(gce), float(lce)


class SegmentationEvaluator:
    """Per-mesh data shared by every comparison on that mesh (edges, graph, areas, radius).

    Distance fields to a segmentation's cuts are cached by label content, so comparing one
    result with many ground truths runs one Dijkstra for the result.
    """

    def __init__(self, vertices, faces, face_area=None):
        self.vertices = np.asarray(vertices, np.float64)
        corner_vertex, face_start = flatten_faces(faces)
        self.mesh = PolygonMesh(self.vertices, corner_vertex, face_start)
        self.n_faces = self.mesh.n_faces
        area, centroid, _ = face_geometry(self.mesh)
        self.face_area = area if face_area is None else np.asarray(face_area, np.float64).ravel()
        if self.face_area.size != self.n_faces:
            raise ValueError(f"face_area has {self.face_area.size} entries for {self.n_faces} faces.")
        self.average_radius = _average_radius(self.vertices, area, centroid)

        n_vertices = len(self.vertices)
        a = corner_vertex
        b = corner_vertex[self.mesh.corner_next]
        key = np.minimum(a, b) * n_vertices + np.maximum(a, b)
        # Corners sorted by edge, so per-edge label ranges come from one reduceat each.
        self._corner_order = np.argsort(key, kind="stable")
        sorted_key = key[self._corner_order]
        first = np.ones(sorted_key.size, bool)
        first[1:] = sorted_key[1:] != sorted_key[:-1]
        self._edge_first_corner = np.flatnonzero(first)
        edge_key = sorted_key[self._edge_first_corner]
        self._corner_face = self.mesh.corner_face
        self.edges = np.stack([edge_key // n_vertices, edge_key % n_vertices], 1)
        length = np.linalg.norm(self.vertices[self.edges[:, 0]] - self.vertices[self.edges[:, 1]], axis=1)
        # Explicit zero-length edges stay edges in a sparse csgraph (coincident vertices).
        self.graph = csr_matrix((length, (self.edges[:, 0], self.edges[:, 1])), shape=(n_vertices, n_vertices))
        self._cache = {}

    def _check(self, labels):
        labels = np.asarray(labels).ravel()
        if labels.size != self.n_faces:
            raise ValueError(f"a segmentation has {labels.size} labels for {self.n_faces} faces.")
        return labels

    def cut_vertices(self, labels):
        """Vertices on an edge whose faces carry different labels."""
        labels = self._check(labels)
        corner_label = labels[self._corner_face][self._corner_order]
        low = np.minimum.reduceat(corner_label, self._edge_first_corner)
        high = np.maximum.reduceat(corner_label, self._edge_first_corner)
        return np.unique(self.edges[low != high].ravel())

    def distance_to_cut(self, labels):
        """(cut vertices, geodesic distance of every vertex to the nearest of them)."""
        labels = self._check(labels)
        key = labels.tobytes()
        if key not in self._cache:
            cut = self.cut_vertices(labels)
            if cut.size:
                distance = dijkstra(self.graph, directed=False, indices=cut, min_only=True)
            else:
                distance = None
            self._cache = {key: (cut, distance)}  # one entry: the next call is usually the same labels
            return cut, distance
        return self._cache[key]

    def border_jaggedness(self, labels, iterations=10):
        """One figure per border (a connected chain of mesh edges between the same two
        labels): its length over its length after smoothing its own points, 1 for a smooth
        loop, about 1.2-1.4 for a saw-tooth one along triangle edges. The smoothing is
        Taubin's (lambda 0.5, mu -0.53, ``iterations`` pairs), which removes the zigzag of
        one edge per step at once but does not shrink a loop of 30 or more edges by more
        than 0.5 %; chain ends (where three labels meet) stay put. Borders of fewer than
        four edges are left out.

        A closed loop of n edges is measured against a regular n-gon, which the same
        smoothing shrinks by a known factor (it is the loop's lowest mode, eigenvalue
        1 - cos(2 pi / n) of the loop's Laplacian): a regular 7-gon loses 23 % of its length
        and scored 1.31 uncorrected, so the thin tentacles of PSB Octopus 124, cut round at
        7-8 edges, ranked among the most jagged borders. Corrected, a circle scores 1 at
        every n (30 edges: 0.995 before)."""
        labels = self._check(labels)
        corner_label = labels[self._corner_face][self._corner_order]
        low = np.minimum.reduceat(corner_label, self._edge_first_corner)
        high = np.maximum.reduceat(corner_label, self._edge_first_corner)
        cut = low != high
        if not cut.any():
            return np.zeros(0)
        _, pair = np.unique(low[cut].astype(np.int64) * (labels.max() + 1) + high[cut], return_inverse=True)
        pair = np.asarray(pair).ravel()
        ends = self.edges[cut]
        keys = ends.astype(np.int64) * (pair.max() + 1) + pair[:, None]
        node_key, node = np.unique(keys.ravel(), return_inverse=True)
        node = np.asarray(node).reshape(-1, 2)
        n = len(node_key)
        points = self.vertices[node_key // (pair.max() + 1)]
        adjacency = csr_matrix((np.ones(2 * len(node)), (node.T.ravel(), node[:, ::-1].T.ravel())), shape=(n, n))
        degree = np.asarray(adjacency.sum(axis=1)).ravel()
        free = (degree == 2)[:, None]
        smooth = points.copy()
        for _ in range(iterations):
            for step in (0.5, -0.53):
                smooth = smooth + step * free * (adjacency @ smooth / degree[:, None] - smooth)
        _, component = connected_components(adjacency, directed=False)
        edge_component = component[node[:, 0]]

        def lengths(p):
            return np.bincount(edge_component, np.linalg.norm(p[node[:, 0]] - p[node[:, 1]], axis=1))

        before, after = lengths(points), lengths(smooth)
        n_edges = np.bincount(edge_component)
        closed = np.bincount(component, degree != 2) == 0
        mode = np.where(n_edges >= 4, 1.0 - np.cos(2.0 * np.pi / np.maximum(n_edges, 1)), 0.0)
        circle = ((1.0 - 0.5 * mode) * (1.0 + 0.53 * mode)) ** iterations
        after = np.where(closed, after / circle, after)
        keep = (n_edges >= 4) & (after > 0)
        return before[keep] / after[keep]

    def cut_discrepancy(self, labels, ground_truth):
        cut_a, dist_a = self.distance_to_cut(labels)
        if cut_a.size == 0:
            return float("nan")
        cut_b = self.cut_vertices(ground_truth)
        if cut_b.size == 0:
            return float("nan")
        dist_b = dijkstra(self.graph, directed=False, indices=cut_b, min_only=True)
        pooled = np.concatenate([dist_a[cut_b], dist_b[cut_a]])
        # Cut vertices in a component the other segmentation never cuts have no distance.
        pooled = pooled[np.isfinite(pooled)]
        if pooled.size == 0 or not self.average_radius > 0:
            return float("nan")
        return float(pooled.mean() / self.average_radius)

    def evaluate(self, labels, ground_truth):
        """Every metric for one (labels, ground truth) pair, as a dict keyed by METRIC_NAMES."""
        labels = self._check(labels)
        ground_truth = self._check(ground_truth)
        result = {"RI": rand_index_error(labels, ground_truth)}
        result.update(hamming_distance(labels, ground_truth, self.face_area))
        result["GCE"], result["LCE"] = consistency_errors(labels, ground_truth)
        result["CD"] = self.cut_discrepancy(labels, ground_truth)
        return result

    def evaluate_mean(self, labels, ground_truths):
        """Each metric averaged over several ground truths (CD over those where it is defined)."""
        rows = [self.evaluate(labels, gt) for gt in ground_truths]
        if not rows:
            raise ValueError("no ground-truth segmentation given.")
        return {name: _nanmean([r[name] for r in rows]) for name in METRIC_NAMES}


def _nanmean(values):
    values = np.asarray(values, np.float64)
    finite = values[np.isfinite(values)]
    return float(finite.mean()) if finite.size else float("nan")


def _average_radius(vertices, area, centroid):
    total = area.sum()
    if total > 0:
        center = (area[:, None] * centroid).sum(0) / total
        return float((area * np.linalg.norm(centroid - center, axis=1)).sum() / total)
    center = vertices.mean(0)
    return float(np.linalg.norm(vertices - center, axis=1).mean())


def cut_discrepancy(vertices, faces, labels, ground_truth):
    """Cut discrepancy (see module docstring); NaN when either side has no cut."""
    return SegmentationEvaluator(vertices, faces).cut_discrepancy(labels, ground_truth)


def evaluate_segmentation(vertices, faces, labels, ground_truth, face_area=None):
    """All benchmark metrics of ``labels`` against one ground truth, or the mean over several.

    ``ground_truth`` is one per-face label array, a list of them or a (k, m) array.
    Returns a dict with RI, HD, Rm, Rf, GCE, LCE, CD (lower is better for all).
    """
    evaluator = SegmentationEvaluator(vertices, faces, face_area)
    several = np.ndim(ground_truth) == 2 if isinstance(ground_truth, np.ndarray) else (
        isinstance(ground_truth, (list, tuple)) and len(ground_truth) > 0 and np.ndim(ground_truth[0]) == 1
    )
    if several:
        return evaluator.evaluate_mean(labels, list(ground_truth))
    return evaluator.evaluate(labels, ground_truth)


def mirror_consistency(labels, area, mirror):
    """Share of the area whose mirror image carries the mirrored label. ``mirror[f]`` is
    the face at the mirror image of face f; a label's mirrored label is the one its mirror
    images carry most (itself for a part across the plane, the twin for a pair); a face
    counts when its label and its image's label are each other's mirrored labels."""
    labels = np.asarray(labels).ravel()
    k = int(labels.max()) + 1
    shared = np.zeros((k, k))
    np.add.at(shared, (labels, labels[mirror]), area)
    twin = shared.argmax(axis=1)
    image = labels[mirror]
    # both ways: a part whose image is body is not consistent just because body maps to body
    consistent = (twin[labels] == image) & (twin[image] == labels)
    return float(area[consistent].sum() / area.sum())
