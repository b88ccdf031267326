"""The dual graph: one node per face, an edge between faces that share a mesh edge."""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph

from .cores import by_slices, flatnonzero, no_tick, quietly, take_rows

# csgraph drops explicit zeros, which would silently disconnect faces at zero-length edges;
# zero-length dual edges get this share of the longest one.
MIN_EDGE_WEIGHT = 1e-12
# From this many faces up, DualGraph.restricted cuts a sub-graph out of the matrix instead
# of building it from its edges (measured: faster at 300k-1M faces, slower at 100k).
CUT_OUT_FACES = 200_000


@dataclass
class DualGraph:
    # The dual edges are sorted by (lower face, higher face), each pair of faces once.
    face_a: np.ndarray  # (d,) first face of each dual edge
    face_b: np.ndarray  # (d,) second face
    vertex_a: np.ndarray  # (d,) the shared mesh edge's vertices
    vertex_b: np.ndarray
    weight: np.ndarray  # (d,) centroid -> shared-edge midpoint -> centroid
    matrix: sp.csr_matrix  # symmetric (m, m) weighted adjacency
    n_nonmanifold_edges: int
    n_boundary_edges: int
    consistent: np.ndarray = None  # (d,) True where both faces run the shared edge oppositely

    def components(self):
        return csgraph.connected_components(self.matrix, directed=False)

    def restricted(self, nodes, either=None, blocked=None, one_way=False, tick=None):
        """The matrix with only the entries between two `nodes` faces (with `either`: of
        which at least one is an `either` face), less the dual edges `blocked` (a mask over
        them); `one_way`: its upper triangle only (each edge once: the same components for
        half the entries). The arrays csr_matrix would build from those dual edges (the
        face pairs are unique, the rows sorted), cut out of the matrix in linear passes
        instead of a sort of every entry (0.2-0.5 s a matrix at 1M faces, most of it first
        touches of memory); on smaller graphs (CUT_OUT_FACES) or for a few faces (under a
        quarter) built from their edges, which come sorted (upper_matrix, symmetric_matrix:
        at 100k faces the clean-up took 6 % longer cutting out, 5 % longer with csr_matrix's
        sort of the edges). `tick()` between the passes."""
        tick = tick or no_tick
        shape = self.matrix.shape
        if len(nodes) < CUT_OUT_FACES or 4 * np.count_nonzero(nodes) < len(nodes):
            fa, fb = self.face_a, self.face_b
            keep = nodes[fa] & nodes[fb]
            if either is not None:
                keep &= either[fa] | either[fb]
            if blocked is not None:
                keep &= ~blocked
            lo, hi = self._ends()
            lo, hi, w = lo[keep], hi[keep], self.weight[keep]
            if one_way:
                return upper_matrix(lo, hi, w, shape[0])
            return symmetric_matrix(lo, hi, w, shape[0], None)
        indptr, indices = self.matrix.indptr, self.matrix.indices
        degree = np.diff(indptr)
        keep = entries_within(self.matrix, nodes, tick)
        tick()
        if either is not None:
            keep &= np.repeat(either, degree) | either[indices]
            tick()
        if one_way:
            keep &= self._upper()
            tick()
        if blocked is not None and blocked.any():
            rows = np.r_[self.face_a[blocked], self.face_b[blocked]]
            cols = np.r_[self.face_b[blocked], self.face_a[blocked]]
            # The entries of the blocked edges' rows, and among them the blocked columns.
            at, count = row_entries(self.matrix, rows)
            keep[at[indices[at] == np.repeat(cols, count)]] = False
            tick()
        return kept_entries(self.matrix, keep, tick=tick)

    def among(self, nodes):
        """The matrix's entries between two `nodes` faces (a mask), renumbered by their
        order among them: cut out of those faces' rows alone (a band of tens of thousands
        of faces, not a pass over the million faces' entries as restricted() makes)."""
        indices = self.matrix.indices
        faces = np.flatnonzero(nodes)
        at, count = row_entries(self.matrix, faces)
        keep = nodes[indices[at]]
        at = at[keep]
        row = np.repeat(np.arange(len(faces)), count)[keep]
        rank = np.cumsum(nodes) - 1  # a face's number among them
        local_indptr = np.zeros(len(faces) + 1, np.int64)
        np.cumsum(np.bincount(row, minlength=len(faces)), out=local_indptr[1:])
        return sp.csr_matrix((self.matrix.data[at], rank[indices[at]], local_indptr),
                             shape=(len(faces), len(faces)))

    def _ends(self):
        """(lower, higher) face of each dual edge (kept: asked for often)."""
        ends = self.__dict__.get("_edge_ends")
        if ends is None:
            ends = self._edge_ends = (np.minimum(self.face_a, self.face_b),
                                      np.maximum(self.face_a, self.face_b))
        return ends

    def _upper(self):
        """Which of the matrix's entries lie above its diagonal (kept: asked for often)."""
        upper = self.__dict__.get("_upper_entries")
        if upper is None:
            indptr = self.matrix.indptr
            row = np.repeat(np.arange(len(indptr) - 1, dtype=indptr.dtype), np.diff(indptr))
            upper = self.matrix.indices > row
            self._upper_entries = upper
        return upper

    def edge_length(self, vertices, tick=None):
        """(d,) length of the mesh edge each dual edge crosses, with these vertices (kept
        for the last vertices asked about: the clean-up, the neck cut, the unattached-part
        test and the part tree all ask with the mesh's own)."""
        cached = self.__dict__.get("_edge_length")
        if cached is not None and cached[0] is vertices:
            return cached[1]
        a, b = self.vertex_a, self.vertex_b
        length = by_slices(tick, len(a), lambda rows: np.linalg.norm(
            take_rows(vertices, a[rows]) - take_rows(vertices, b[rows]), axis=1))
        length.flags.writeable = False
        self._edge_length = (vertices, length)
        return length

    def edge_midpoints(self, vertices):
        """The midpoint of the mesh edge each dual edge crosses, with these vertices, as
        `EdgeMidpoints`: indexed like the (d, 3) array, each asked-for row computed then."""
        return EdgeMidpoints(self.vertex_a, self.vertex_b, vertices)


class EdgeMidpoints:
    """(vertices[vertex_a] + vertices[vertex_b]) * 0.5, each row computed when it is asked
    for (`[edges]`: an index array or a mask over the dual edges), the same floats. The
    part tree asks for its borders' and rings' edges only: all 1.6M rows at 1.1M faces took
    0.17-0.32 s."""

    def __init__(self, vertex_a, vertex_b, vertices):
        self.vertex_a, self.vertex_b, self.vertices = vertex_a, vertex_b, vertices

    def __getitem__(self, edges):
        return (take_rows(self.vertices, self.vertex_a[edges])
                + take_rows(self.vertices, self.vertex_b[edges])) * 0.5



def face_edge_pairs(mesh, tick=None):
    """For every pair of faces sharing a mesh edge: (face_a, face_b, vertex_a, vertex_b,
    consistent), consistent meaning the faces are oriented alike across the edge.

    On a non-manifold edge (three or more faces) every pair of its faces is connected.
    """
    tick = tick or no_tick
    cv, after = mesh.corner_vertex, mesh.corner_next
    n = len(cv)

    def rows_of(fn):  # a row-wise step over the corners, in slices with a tick between
        return by_slices(tick, n, fn)

    a = cv
    b = rows_of(lambda rows: cv[after[rows]])
    lo = rows_of(lambda rows: np.minimum(a[rows], b[rows]))
    hi = rows_of(lambda rows: np.maximum(a[rows], b[rows]))
    del b
    key = rows_of(lambda rows: lo[rows] * np.int64(len(mesh.vertices)) + hi[rows])
    tick()
    # One long sort: on a thread, while the caller reports (without a tick, in the caller).
    order = quietly(tick, np.argsort, key, kind="stable")
    tick()
    key_sorted = rows_of(lambda rows: key[order[rows]])
    del key
    sizes = mesh.face_size
    if len(sizes) and np.all(sizes == sizes[0]):
        size = int(sizes[0])
        face_sorted = rows_of(lambda rows: order[rows] // size)  # the corner's face
    else:
        face_sorted = rows_of(lambda rows: mesh.corner_face[order[rows]])
    tick()
    changes = by_slices(tick, max(n - 1, 0),
                        lambda rows: key_sorted[1:][rows] != key_sorted[:-1][rows])
    group_start = flatnonzero(tick, changes, offset=1, lead=[0])
    del changes
    tick()
    n_keys = len(key_sorted)

    def sizes_of(rows):  # np.diff(np.r_[group_start, n_keys]), row-wise
        here = group_start[rows]
        after = group_start[rows.start + 1:rows.start + 1 + len(here)]
        return np.r_[after, n_keys][:len(here)] - here

    group_size = by_slices(tick, len(group_start), sizes_of)
    tick()
    n_boundary = int((group_size == 1).sum())
    n_nonmanifold = int((group_size > 2).sum())
    tick()
    if n_nonmanifold == 0:
        # Every edge in at most two faces: the pairs are the groups of two.
        first = group_start if n_boundary == 0 else group_start[group_size == 2]
        tick()
        second = by_slices(tick, len(first), lambda rows: first[rows] + 1)
    else:
        # Pair each corner-edge with every later one in its group.
        size_of = np.repeat(group_size, group_size)
        pos_in_group = np.arange(len(key_sorted)) - np.repeat(group_start, group_size)
        later = size_of - pos_in_group - 1
        first = np.repeat(np.arange(len(key_sorted)), later)
        offset = np.arange(len(first)) - np.repeat(np.cumsum(later) - later, later)
        second = first + 1 + offset
    tick()
    fa = by_slices(tick, len(first), lambda rows: face_sorted[first[rows]])
    fb = by_slices(tick, len(second), lambda rows: face_sorted[second[rows]])
    keep = fa != fb
    if not keep.all():
        first, second, fa, fb = first[keep], second[keep], fa[keep], fb[keep]
    tick()
    c1 = by_slices(tick, len(first), lambda rows: order[first[rows]])
    c2 = by_slices(tick, len(second), lambda rows: order[second[rows]])
    tick()
    consistent = by_slices(tick, len(c1), lambda rows: (a[c1[rows]] == lo[c1[rows]])
                           != (a[c2[rows]] == lo[c2[rows]]))
    tick()
    lo_all, hi_all = lo, hi
    lo = by_slices(tick, len(c1), lambda rows: lo_all[c1[rows]])
    hi = by_slices(tick, len(c1), lambda rows: hi_all[c1[rows]])
    tick()
    return fa, fb, lo, hi, consistent, n_boundary, n_nonmanifold



def entries_within(matrix, mask, tick=None):
    """Per stored entry of a CSR matrix, whether its row and its column are both in `mask`
    (the columns in slices, with a tick between)."""
    keep = np.repeat(mask, np.diff(matrix.indptr))
    keep &= by_slices(tick, len(matrix.indices), lambda rows: mask[matrix.indices[rows]])
    return keep


def row_entries(matrix, rows):
    """(the positions of the stored entries of a CSR matrix's `rows`, row after row, and
    each row's number of entries)."""
    first = matrix.indptr[rows]
    count = matrix.indptr[rows + 1] - first
    return np.repeat(first - (np.cumsum(count) - count), count) + np.arange(count.sum()), count


def kept_entries(matrix, keep, data=None, tick=None):
    """The CSR matrix of the entries where `keep` (a mask over the stored entries), with
    their values or `data`: the rows' order stays, so no sort. `tick()` between the passes."""
    tick = tick or no_tick
    kept = np.zeros(len(keep) + 1, matrix.indptr.dtype)
    np.cumsum(keep, out=kept[1:])
    tick()
    values = matrix.data[keep] if data is None else data
    tick()
    indices = matrix.indices[keep]
    tick()
    out = sp.csr_matrix((values, indices, kept[matrix.indptr]), shape=matrix.shape)
    out.has_sorted_indices = matrix.has_sorted_indices
    return out

def build_dual_graph(mesh, vertices, centroid, tick=None, pairs=None):
    """Dual graph weighted by centroid -> shared-edge midpoint -> centroid lengths;
    `tick()` is called between the steps. `pairs`: face_edge_pairs(mesh) if already
    known (decompose() finds them while the vertices are being smoothed)."""
    tick = tick or no_tick
    if pairs is None:
        pairs = face_edge_pairs(mesh, tick)
    graph = dual_topology(mesh, pairs, tick)
    if graph is not None:
        return weigh(graph, vertices, centroid, tick)
    # Rare (faces sharing two edges): each pair's copies ordered by weight too.
    fa, fb, va, vb = pairs[:4]
    weight = by_slices(tick, len(fa), lambda rows: _centroid_to_centroid(
        vertices, centroid, fa[rows], fb[rows], va[rows], vb[rows]))
    graph = dual_topology(mesh, pairs, tick, weight)
    return weigh(graph, vertices, centroid, tick, scale=float(np.max(weight)))


def _centroid_to_centroid(vertices, centroid, fa, fb, va, vb):
    mid = 0.5 * (take_rows(vertices, va) + take_rows(vertices, vb))
    weight = np.linalg.norm(take_rows(centroid, fa) - mid, axis=1)
    weight += np.linalg.norm(mid - take_rows(centroid, fb), axis=1)
    return weight


def dual_topology(mesh, pairs, tick=None, weight=None):
    """The dual graph without its weights (`weight` and the matrix's values are filled in
    by weigh()): every pair of neighbouring faces once, and the matrix's structure, its
    entries numbered by their dual edge (number + 1). All of it depends on the faces
    alone, so decompose() makes it while the vertices are being smoothed; its components,
    the orientation of the normals and the clean-up's edge costs only need this. None
    when two faces share two edges (unless `weight`, over the pairs: their copies are then
    told apart by it and the shorter kept)."""
    tick = tick or no_tick
    fa, fb, va, vb, consistent, n_boundary, n_nonmanifold = pairs
    lo = by_slices(tick, len(fa), lambda rows: np.minimum(fa[rows], fb[rows]))
    hi = by_slices(tick, len(fa), lambda rows: np.maximum(fa[rows], fb[rows]))
    tick()
    m = mesh.n_faces
    pair = lo * np.int64(m) + hi
    order = quietly(tick, np.argsort, pair, kind="stable")
    tick()
    pair_key = pair[order]
    tick()
    if len(order) > 1 and np.any(pair_key[1:] == pair_key[:-1]):
        if weight is None:
            return None
        order = np.lexsort((np.maximum(weight, _least(weight)), pair))
        pair_key = pair[order]
    first = order[np.r_[True, pair_key[1:] != pair_key[:-1]]] if len(order) else order
    del pair, pair_key, order
    tick()

    def pick(values):  # values[first], in slices with a tick between
        return by_slices(tick, len(first), lambda rows: values[first[rows]])

    fa, fb, va, vb, consistent = pick(fa), pick(fb), pick(va), pick(vb), pick(consistent)
    number = np.arange(1, len(first) + 1, dtype=np.float64)
    matrix = symmetric_matrix(pick(lo), pick(hi), number, m, tick)
    return DualGraph(fa, fb, va, vb, None, matrix, n_nonmanifold, n_boundary, consistent)


def _least(weight, scale=None):
    """The least weight a dual edge gets: MIN_EDGE_WEIGHT of the longest (of `scale`)."""
    scale = (float(np.max(weight)) if len(weight) else 0.0) if scale is None else scale
    return MIN_EDGE_WEIGHT * scale if scale > 0 else MIN_EDGE_WEIGHT


def weigh(graph, vertices, centroid, tick=None, scale=None):
    """The dual_topology() graph with its weights, centroid -> shared-edge midpoint ->
    centroid with these vertices and face centroids (at least MIN_EDGE_WEIGHT of the
    longest, or of `scale`), in the matrix too: the same graph as built in one go."""
    tick = tick or no_tick
    fa, fb, va, vb = graph.face_a, graph.face_b, graph.vertex_a, graph.vertex_b
    weight = by_slices(tick, len(fa), lambda rows: _centroid_to_centroid(
        vertices, centroid, fa[rows], fb[rows], va[rows], vb[rows]))
    tick()
    least = _least(weight, scale)
    tick()
    weight = by_slices(tick, len(weight), lambda rows: np.maximum(weight[rows], least))
    tick()
    matrix = graph.matrix
    number = matrix.data
    matrix.data = by_slices(tick, len(number), lambda rows: weight[number[rows].astype(np.int64) - 1])
    del number
    graph.weight = weight
    return graph


def upper_matrix(lo, hi, weight, m, maxval=None):
    """The (m, m) CSR matrix with `weight` at (lo, hi), for pairs sorted by (lo, hi) without
    repeats: the arrays csr_matrix((weight, (lo, hi))) gives, without its sort."""
    indptr = np.zeros(m + 1, np.int64)
    np.cumsum(np.bincount(lo, minlength=m), out=indptr[1:])
    index = sp._sputils.get_index_dtype(maxval=max(m, len(weight)) if maxval is None else maxval)
    return sp.csr_matrix((weight, hi.astype(index), indptr.astype(index)), shape=(m, m))


def symmetric_matrix(lo, hi, weight, m, tick):
    """The (m, m) CSR matrix with `weight` at (lo, hi) and (hi, lo), for pairs sorted by
    (lo, hi) without repeats: the same arrays as csr_matrix((w, (rows, cols))) (sorted
    rows, no duplicates), in linear passes with a tick between them instead of one sort
    of every entry (0.9 s at 1M faces without a sign of life)."""
    upper = upper_matrix(lo, hi, weight, m, maxval=max(m, 2 * len(weight)))
    tick = tick or no_tick
    tick()
    # A counting pass (each row's columns come out in order), on a thread likewise.
    lower = quietly(tick, upper.T.tocsr)
    tick()
    # A merge of sorted rows (no entry is in both), on a thread while the caller ticks.
    return quietly(tick, upper.__add__, lower)


def orient_normals(graph, normal, centroid, area, tick=None):
    """Face normals flipped where needed so that neighbours agree, pointing outwards.

    Orientation is propagated along a breadth-first tree of the dual graph: a face is
    flipped when the parity of inconsistent edges on its path to the root is odd (summed
    by pointer jumping, so no per-face loop). One connected piece is expected.
    """
    m = len(normal)
    tick = tick or no_tick
    if m < 2 or graph.consistent is None:
        return normal
    # The matrix is symmetric: directed=True visits the same neighbours in the same order
    # without scipy adding the transpose.
    _, parent = csgraph.breadth_first_order(graph.matrix, 0, directed=True,
                                            return_predecessors=True)
    tick()
    parent = np.where(parent < 0, np.arange(m), parent)
    # Whether the tree edge to the parent is inconsistent, by looking the edge up.
    fa, fb = graph.face_a, graph.face_b
    key = by_slices(tick, len(fa), lambda rows: np.minimum(fa[rows], fb[rows]) * np.int64(m)
                    + np.maximum(fa[rows], fb[rows]))
    tick()
    increasing = by_slices(tick, max(len(key) - 1, 0),
                           lambda rows: key[1:][rows] > key[:-1][rows]).all()
    order = None if increasing else np.argsort(key, kind="stable")
    sorted_key = key if order is None else key[order]
    tick()
    child = flatnonzero(tick, by_slices(tick, m, lambda rows: parent[rows] != np.arange(
        rows.start, min(rows.stop, m))))
    tick()
    wanted = by_slices(tick, len(child), lambda rows: np.minimum(
        child[rows], parent[child[rows]]) * np.int64(m) + np.maximum(child[rows],
                                                                      parent[child[rows]]))
    tick()
    at = np.searchsorted(sorted_key, wanted)
    edge = at if order is None else order[at]
    tick()
    parity = np.zeros(m, bool)
    parity[child] = ~graph.consistent[edge]
    # A root is its own parent with parity False, so adding its parity changes nothing.
    while True:
        tick()
        grand = parent[parent]
        parity ^= parity[parent]
        if np.array_equal(grand, parent):
            break
        parent = grand
    oriented = by_slices(tick, m, lambda rows: np.where(parity[rows, None], -normal[rows],
                                                        normal[rows]))
    tick()
    # Outwards: a closed surface's signed volume sum(c . n * area) / 3 is then positive
    # (one sum over all faces, on a thread while the caller ticks).
    if quietly(tick, lambda: np.einsum("ij,ij,i->", centroid - centroid.mean(0), oriented,
                                       area)) < 0:
        tick()
        inwards = oriented
        oriented = by_slices(tick, m, lambda rows: -inwards[rows])
    return oriented
