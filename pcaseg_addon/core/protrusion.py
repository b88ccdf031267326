"""Protrusion degree (paper Eq. 3-5, after Hilaga et al.) from geodesics on the dual graph.

Up to FINE_MAX_FACES faces, the k base patches' Dijkstras run on the dual graph itself
(max relative error of mu against the exact all-pairs sum 0.3-0.7% at k = 128). Above,
k Dijkstras over a million faces would take a minute, so they run on a patch graph: the
dual graph clustered into about PATCH_CELLS geodesic Voronoi cells (one multi-source
search per grid), whose edges are true dual-graph path lengths between neighbouring
cell seeds; mu is then interpolated back to the faces, linearly within each cell. A path
through cell seeds is a few per cent longer than the dual graph's own shortest path,
almost uniformly: one Dijkstra on the dual graph measures the factor and divides it out.
What is left, measured by ``python -m bench.benchmark --exact`` against the exact sum at
100k-1M faces: mu within about 2% (0.3-0.6% on average), p = (mu - min) / (max - min)
within about 2% (0.3-0.7% on average). On the PSB models subdivided to 13k-204k faces
the segmentations are as good as with the dual graph (Rand index error 0.174 both); for
scale, going from 128 to 112 or 144 base patches moves the PSB error by 0.006-0.008.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph

from ..parameters import PRESETS
from .cores import Cores, by_slices, no_tick, quietly, release, take_rows
from .dual_graph import row_entries
from .features import principal_axes

DEFAULT_BASE_PATCHES = PRESETS["default"]["n_base"]
# Up to this many faces, geodesics run on the dual graph itself (the PSB models, up to
# 51k faces, and the test meshes are all below it).
FINE_MAX_FACES = 60000
# Above it, about this many cells of the patch graph.
PATCH_CELLS = 10000
# Grids of cells (a second one, shifted by half a box, halves the error).
GRIDS = 2
# A grid's cells (its seeds, Voronoi cells and their edges) cost about as much as this many
# Dijkstras over the faces (Hand1, CPU: 0.067 s a grid, 0.033 s one search from a face), the
# size by which Cores.worth weighs the second grid's worker.
GRID_SEARCHES = 2
# Expected cost in microseconds (measured on the paper's meshes, 4k-100k faces): one base
# patch's Dijkstra per node of the graph it runs on, and building the patch graph per face.
US_PER_PATCH_NODE = 0.2
US_PER_FACE_PATCH_GRAPH = 5.0
# With a core to spare, choosing the bases by Dijkstras that stop early takes about this
# many full rows' work per base (0.043 s against 0.30 s for 128 rows on Hand1's 13k-node
# patch graph): the worker that does it computes that many fewer rows than the caller.
SAMPLING_ROWS = 0.14
# Per node, in rows of the patch graph's Dijkstras per patch node: the scale row's Dijkstra
# over the dual graph and the interpolation back to the faces (at 1.1M faces, 14.8k patch
# nodes, CPU seconds: 4.8-5.8 ms a patch row, 0.29-0.34 s the scale row, 0.07-0.10 s the
# interpolation). The worker that computes the last rows then computes the scale row while
# the caller interpolates: the caller takes (DUAL_NODE_ROWS - INTERPOLATION_FACE_ROWS)
# * faces / patch nodes / 2 rows more (23 at 1.1M faces: 96 of 128).
DUAL_NODE_ROWS = 0.8
INTERPOLATION_FACE_ROWS = 0.2


def expected_work(n_faces, k, fine_max_faces=FINE_MAX_FACES):
    """(building the patch graph, the k base patches' Dijkstras), in expected microseconds."""
    if n_faces <= fine_max_faces:
        return 0.0, US_PER_PATCH_NODE * k * n_faces
    return US_PER_FACE_PATCH_GRAPH * n_faces, US_PER_PATCH_NODE * k * PATCH_CELLS * GRIDS


def geodesic_rows(matrix, sources):
    """Dijkstra distances (len(sources), m) on a symmetric weighted adjacency matrix."""
    return csgraph.dijkstra(matrix, directed=True, indices=np.asarray(sources))


def _distances_to(matrix, source, targets):
    """Dijkstra distances from `source` to `targets` (from a worker, only they come back:
    15k values instead of the 1.1M of the row at 1M faces)."""
    return geodesic_rows(matrix, [source])[0][targets]


def first_base(area, centroid):
    """The face farthest (in space) from the area-weighted centre."""
    centre = (area[:, None] * centroid).sum(0) / max(area.sum(), 1e-300)
    return int(np.argmax(np.einsum("ij,ij->i", centroid - centre, centroid - centre)))


def _farthest_point_rows(matrix, base, k, progress=None, cores=None, then=None):
    """Bases, distance rows and each face's nearest base (its Voronoi patch), by
    farthest-point sampling from `base` (_farthest_first).

    With a core to spare (`cores`), a worker chooses all k bases by Dijkstras that stop
    early, then computes the last rows; meanwhile the caller computes the first rows in
    full, which choose the same first bases (at 100k faces the sampling no longer runs
    before the split: 0.02-0.04 s less on the critical path).

    `then`: (fn, args, size, rows), one more call whose result the caller takes after this
    returns (the scale row); `rows` is its expected cost less the caller's own work before
    it takes the result, in rows of this graph. With the worker, the call runs there after
    the last rows (no second worker beside the two: one busy process a core) and the
    caller computes rows / 2 rows more; without, cores.start runs it. Returns also its
    handle (None without `then`), for the caller to take or release."""
    m = matrix.shape[0]
    extra = max(then[3], 0.0) if then is not None else 0.0
    first = min(k, int(np.ceil((k * (1 + SAMPLING_ROWS) + extra) / 2)))  # the caller's rows
    if cores is None or first == k or not cores.worth((k - first) * m):
        later = None if then is None else (cores or Cores()).start(then[0], *then[1],
                                                                    size=then[2])
        try:
            return (*_farthest_first(matrix, base, k, progress), later)
        except BaseException:
            release([later] if later is not None else [])  # its worker collected on cancel
            raise
    calls = [(_bases_and_last_rows, (matrix, base, k, first))] + ([then[:2]] if then else [])
    jobs = cores.in_turn(calls, size=(k - first) * m)
    try:
        _, first_rows, _ = _farthest_first(matrix, base, first, progress)
        bases, owner, last_rows = jobs[0].result()
    except BaseException:
        release(jobs)  # their worker collected, also on cancel
        raise
    return bases, np.concatenate([first_rows, last_rows]), owner, (jobs[1] if then else None)


def _farthest_first(matrix, base, k, progress=None, limited=False):
    """The first k bases by farthest-point sampling from `base`, the rows (none when
    `limited`) and each face's nearest base, kept up to date row by row (the first base
    wins ties, as an argmin over the rows would give).

    `limited`: each Dijkstra stops at the distance of the node farthest from the bases so
    far (no node beyond comes closer to the new base, and a node within it gets the
    distance a full search gives: its path's nodes are nearer still), a seventh of the
    work for the same bases and patches."""
    m = matrix.shape[0]
    bases = np.empty(k, np.int64)
    rows = np.empty((0 if limited else k, m), np.float64)
    nearest = np.full(m, np.inf)
    owner = np.zeros(m, np.int64)
    for i in range(k):
        bases[i] = base
        row = csgraph.dijkstra(matrix, directed=True, indices=base,
                               limit=nearest.max() if limited else np.inf)
        if not limited:
            rows[i] = row
        closer = row < nearest
        owner[closer] = i
        nearest[closer] = row[closer]
        base = int(np.argmax(nearest))
        if progress is not None:
            progress((i + 1) / k)
    return bases, rows, owner


def _bases_and_last_rows(matrix, base, k, first):
    """In a worker: the k bases, the faces' nearest bases, and the rows from `first` on."""
    bases, _, owner = _farthest_first(matrix, base, k, limited=True)
    return bases, owner, geodesic_rows(matrix, bases[first:])


def protrusion_mu(matrix, area, centroid, k=DEFAULT_BASE_PATCHES, progress=None,
                  fine_max_faces=None, cores=None):
    """mu(v) = sum_i g(v, b_i) * area(P_i) over k base patches (Eq. 4).

    The patches P_i are the geodesic Voronoi regions of the base faces, so their areas add
    up to the whole surface and sample it evenly. Above `fine_max_faces` faces (default
    FINE_MAX_FACES) the geodesics run on a patch graph and mu is interpolated back.
    `cores` (a core.cores.Cores) runs the patch graph's Dijkstras side by side.
    """
    cores = cores or Cores()
    m = matrix.shape[0]
    limit = FINE_MAX_FACES if fine_max_faces is None else fine_max_faces
    if m <= limit:
        return _sampled_mu(matrix, area, centroid, k, progress, cores=cores)[0]
    build, sample = expected_work(m, k, limit)
    split = build / (build + sample)  # the share of the progress that building takes
    cells = patch_graph(matrix, area, centroid, PATCH_CELLS, GRIDS,
                        progress=None if progress is None else lambda f: progress(split * f),
                        cores=cores)
    if cells is None:  # not one connected piece (decompose() passes one at a time)
        return _sampled_mu(matrix, area, centroid, k, progress, cores=cores)[0]
    # Paths through seeds are a few per cent longer than the dual graph's, nearly uniformly:
    # one Dijkstra on the dual graph from the first base measures the factor (in the
    # worker that computes the last rows, after them, while the caller interpolates). (p,
    # the normalised protrusion, does not depend on it; mu itself then does not either.)
    first = first_base(cells.area, cells.centroid)
    rows = (DUAL_NODE_ROWS - INTERPOLATION_FACE_ROWS) * m / cells.matrix.shape[0]
    mu_cells, row, exact = _sampled_mu(
        cells.matrix, cells.area, cells.centroid, k,
        None if progress is None else lambda f: progress(split + (1 - split) * f),
        cores=cores, then=(_distances_to, (matrix, cells.seed[first], cells.seed), m, rows))
    try:
        mu = cells.interpolate(mu_cells, centroid,
                               tick=None if progress is None else lambda: progress(1.0))
        exact_row = exact.result()
    finally:
        exact.release()  # its worker collected, also on cancel
    scale = float(cells.area @ exact_row) / max(float(cells.area @ row), 1e-300)
    return mu * scale


def _sampled_mu(matrix, area, centroid, k, progress=None, cores=None, then=None):
    """(mu, the first base's row, the handle of `then`, see _farthest_point_rows)."""
    m = matrix.shape[0]
    k = int(max(1, min(k, m)))
    bases, rows, owner, later = _farthest_point_rows(matrix, first_base(area, centroid), k,
                                                     progress, cores, then)
    patch_area = np.bincount(owner, weights=area, minlength=k)
    return patch_area @ rows, rows[0], later


@dataclass
class PatchGraph:
    """The dual graph clustered into connected cells, one node per cell, over one or more
    grids of cells (their nodes numbered one grid after the other)."""

    matrix: sp.csr_matrix  # (C, C) dual-graph path lengths between neighbouring seeds
    area: np.ndarray  # (C,) cell areas, shared equally between the grids
    centroid: np.ndarray  # (C, 3) area-weighted cell centroids
    seed: np.ndarray  # (C,) the seed face of each cell
    cells: list  # per grid: (m,) node of each face
    edges: list  # per grid: (a, b) its neighbouring nodes, each pair once

    def interpolate(self, values, face_centroid, tick=None):
        """Per-face values from per-node values at the seeds: in each grid, each cell's
        linear fit (least squares over its neighbours' seeds, in 3-D with a little ridge
        for the normal direction) evaluated at the face; then the mean over the grids."""
        tick = tick or (lambda: None)
        c = len(values)
        anchor = face_centroid[self.seed]
        out = np.zeros(len(face_centroid))
        for cell, (a, b) in zip(self.cells, self.edges):
            dx = anchor[b] - anchor[a]
            dv = values[b] - values[a]
            normal_eq = np.zeros((c, 3, 3))
            rhs = np.zeros((c, 3))
            for i in range(3):
                rhs[:, i] = np.bincount(a, dx[:, i] * dv, c) + np.bincount(b, dx[:, i] * dv, c)
                for j in range(i, 3):
                    s = (np.bincount(a, dx[:, i] * dx[:, j], c)
                         + np.bincount(b, dx[:, i] * dx[:, j], c))
                    normal_eq[:, i, j] = normal_eq[:, j, i] = s
            ridge = 1e-3 * np.trace(normal_eq, axis1=1, axis2=2) + 1e-300
            normal_eq += ridge[:, None, None] * np.eye(3)
            gradient = np.linalg.solve(normal_eq, rhs[:, :, None])[:, :, 0]
            tick()
            out += by_slices(tick, len(cell), lambda rows, cell=cell, gradient=gradient: (
                _linear_fit_at(values, gradient, anchor, cell[rows], face_centroid[rows])))
            tick()
        return out / len(self.cells)


def _linear_fit_at(values, gradient, anchor, cell, point):
    """Each point's value by its cell's linear fit (rows gathered by take_rows: at 1.1M
    faces, 0.034 s a grid against 0.062 s indexed)."""
    return values[cell] + np.einsum("ij,ij->i", take_rows(gradient, cell),
                                    point - take_rows(anchor, cell))


def _shortest_per_pair(a, b, length, n, tick=None):
    """For each distinct (a, b), the shortest length: (a, b, length), sorted by (a, b);
    `tick()` between the steps (the sort on a thread while the caller ticks)."""
    pair = a * np.int64(n) + b
    order = _stable_order(a, b, n, tick)
    tick = tick or (lambda: None)
    ordered = pair[order]
    tick()
    start = np.flatnonzero(np.r_[True, ordered[1:] != ordered[:-1]]) if len(order) else order
    tick()
    first = order[start]
    shortest = np.minimum.reduceat(length[order], start) if len(order) else length[:0]
    tick()
    return a[first], b[first], shortest


def _stable_order(a, b, n, tick=None):
    """np.argsort(a * n + b, kind="stable") for a, b in range(n): for n up to 65,536 by two
    stable radix sorts of 16-bit keys, b's then a's (at 1.1M faces, the cross-grid pairs:
    0.03 s against 0.06 s; in the caller's thread, whose freed memory goes back to the
    system: sorted on a thread, its arena kept up to 35 MB more at 1.1M faces); above, the
    one sort on a thread while the caller ticks."""
    if n > 1 << 16:
        return _stable_argsort(a * np.int64(n) + b, tick)
    by_b = _stable_argsort(b.astype(np.uint16))
    return by_b[_stable_argsort(a[by_b].astype(np.uint16))]


def _stable_argsort(key, tick=None):
    """np.argsort(key, kind="stable"): for keys of up to 16 bits a radix sort (0.01 s at
    1.1M faces) in the caller's thread, longer ones on a thread while the caller ticks."""
    if key.itemsize <= 2:
        return np.argsort(key, kind="stable")
    return quietly(tick, np.argsort, key, kind="stable")


def _grid_seeds(frame, side, g, area, centroid, tick=None):
    """The seed faces of grid `g`: per occupied box, the face nearest its area-weighted
    centre (the first such face)."""
    m = len(area)
    tick = tick or (lambda: None)
    # Boxes symmetric about the centre: the same grid whichever way an axis points.
    shift = (0.5, 0.0, 0.25, 0.75)[g % 4]
    # Boxes counted from the lowest. floor(x / side + shift) does not decrease with x, so
    # the lowest and highest boxes are those of the frame's extremes, per column (box.min(0)
    # and box.max(0) over the (m, 3) boxes took 0.11 s of the grids' 0.31 s at 1M faces).
    def box_of_point(x):
        return np.floor(x / side + shift).astype(np.int64)

    low = box_of_point(np.array([column.min() for column in frame.T]))
    span = box_of_point(np.array([column.max() for column in frame.T])) - low + 1
    box = by_slices(tick, m, lambda rows: box_of_point(frame[rows]) - low)
    key = by_slices(tick, m, lambda rows: (box[rows, 0] * span[1] + box[rows, 1]) * span[2]
                    + box[rows, 2])
    n_keys = int(span[0]) * int(span[1]) * int(span[2])
    if n_keys <= 4 * m + 1024:
        # The rank of each occupied box among the occupied ones: np.unique's inverse in
        # O(m), without its sort (which held the GIL for most of a second at 1M faces).
        occupied = np.zeros(n_keys, bool)
        occupied[key] = True
        tick()
        box_of = (np.cumsum(occupied) - 1)[key]
    else:
        _, box_of = quietly(tick, np.unique, key, return_inverse=True)
        box_of = np.asarray(box_of).ravel()
    tick()
    n_box = int(box_of.max()) + 1
    box_area = np.bincount(box_of, area, n_box)
    box_centre = np.stack([np.bincount(box_of, centroid[:, j] * area, n_box)
                           for j in range(3)], 1)
    box_centre /= np.where(box_area > 0, box_area, 1.0)[:, None]
    tick()

    def squared_gap(rows):
        gap = centroid[rows] - take_rows(box_centre, box_of[rows])
        return np.einsum("ij,ij->i", gap, gap)

    gap = by_slices(tick, m, squared_gap)
    return _first_least(box_of, gap, n_box, tick)


def _first_least(group, value, n_groups, tick=None):
    """Per group (0..n_groups-1, none empty), the first index at the group's least value
    (what a lexsort would pick): the indices ordered by group by a stable sort, a radix
    sort on up to 65,536 groups, the least values per run of a group. At 1.1M faces and
    7.4k boxes, 0.027 s against 0.084 s for np.minimum.at and a second pass."""
    tick = tick or (lambda: None)
    order = _stable_argsort(group.astype(np.min_scalar_type(n_groups - 1)), tick)
    count = np.bincount(group, minlength=n_groups)
    start = np.cumsum(count) - count
    ordered = value[order]
    tick()
    least = np.minimum.reduceat(ordered, start)
    at_least = np.flatnonzero(ordered == np.repeat(least, count))
    tick()
    group_at = np.searchsorted(start, at_least, side="right")  # the group + 1, ascending
    return order[at_least[np.r_[True, group_at[1:] != group_at[:-1]]]]


def _voronoi(matrix_and_seed, tick=None, cores=None):
    """(distance to the nearest seed, that seed) of every node, as a multi-source Dijkstra
    (min_only, with its sources) gives them, -9999 where no seed reaches.

    At 1.1M faces and 7,400 seeds, the Dijkstra took 0.64-0.74 s a grid (a heap holding
    every cell's front); rounds of relaxations over the nodes improved in the last round
    take 0.28-0.30 s (26 rounds, each edge relaxed 1.04 times on average). The distances
    are the same floats: each is the least over paths of the path's sum taken from the
    seed on, whatever the order (rounding is monotone). The sources are the same unless
    a node has two shortest predecessors from different seeds, which the Dijkstra's heap
    order decides: then (no such tie on the benchmark meshes) it runs instead, in a
    worker where `cores` (a core.cores.Cores) would put it. `tick()` after each round."""
    matrix, seed = matrix_and_seed
    dist, source = _relaxed_voronoi(matrix, seed, tick)
    if _tied(matrix, seed, dist, source):
        job = (cores or Cores()).start(_dijkstra_voronoi, matrix, seed, size=len(dist))
        try:
            return job.result()
        finally:
            job.release()  # its worker collected, also on cancel
    return dist, source


def _dijkstra_voronoi(matrix, seed):
    dist, _, source = csgraph.dijkstra(matrix, directed=True, indices=seed, min_only=True,
                                       return_predecessors=True)
    return dist, source


def _relaxed_voronoi(matrix, seed, tick=None):
    """Multi-source shortest distances and a nearest seed of each node (its source as the
    dijkstra's int32 sources, -9999 unreached), by label correcting: each round relaxes
    the edges out of the nodes whose distance dropped in the round before."""
    tick = tick or (lambda: None)
    m = matrix.shape[0]
    dist = np.full(m, np.inf)
    dist[seed] = 0.0
    source = np.full(m, -9999, np.int32)
    source[seed] = seed
    dropped = np.zeros(m, bool)
    active = np.unique(seed)
    while len(active):
        edge, count = row_entries(matrix, active)
        head = matrix.indices[edge]
        reach = np.repeat(dist[active], count) + matrix.data[edge]
        shorter = np.flatnonzero(reach < dist[head])
        head, reach = head[shorter], reach[shorter]
        np.minimum.at(dist, head, reach)
        best = np.flatnonzero(reach == dist[head])  # one of them for each improved node
        source[head[best]] = np.repeat(source[active], count)[shorter[best]]
        dropped[head] = True
        active = np.flatnonzero(dropped)
        dropped[active] = False
        tick()
    return dist, source


def _tied(matrix, seed, dist, source):
    """Whether a node other than a seed has a shortest predecessor (dist[u] + w(u, v) ==
    dist[v]) whose source is not its own: where the Dijkstra's choice could differ."""
    head = matrix.indices
    across = np.flatnonzero(np.repeat(source, np.diff(matrix.indptr)) != source[head])
    tail = np.searchsorted(matrix.indptr, across, side="right") - 1
    head = head[across]
    shortest = dist[tail] + matrix.data[across] == dist[head]
    is_seed = np.zeros(len(dist), bool)
    is_seed[seed] = True
    return bool(np.any(shortest & ~is_seed[head]))


def _grid_cells(args, tick=None, cores=None):
    """Grid g's seeds, each face's cell (numbered from 0 in the grid) and distance to its
    seed, and the edges (a, b, length) between the cells, a < b, sorted (see patch_graph);
    None if some face is reached from no seed. `args`: (matrix, its tocoo, frame, side, g,
    area, centroid)."""
    matrix, coo, frame, side, g, area, centroid = args
    tick = tick or no_tick
    m = matrix.shape[0]
    seed = _grid_seeds(frame, side, g, area, centroid, tick)
    tick()
    dist, source = _voronoi((matrix, seed), tick, cores)
    if np.any(source < 0):
        return None
    node_of_seed = np.full(m, -1, np.int64)
    node_of_seed[seed] = np.arange(len(seed))
    cell = node_of_seed[source]
    tick()
    u, v = coo.row, coo.col
    cu = by_slices(tick, len(u), lambda rows: cell[u[rows]])
    cv = by_slices(tick, len(v), lambda rows: cell[v[rows]])
    cross = np.flatnonzero(cu < cv)
    tick()
    length = by_slices(tick, len(cross), lambda rows: dist[u[cross[rows]]]
                       + coo.data[cross[rows]] + dist[v[cross[rows]]])
    tick()
    return seed, cell, dist, _shortest_per_pair(cu[cross], cv[cross], length, len(seed), tick)


def patch_graph(matrix, area, centroid, n_cells=PATCH_CELLS, grids=GRIDS, progress=None,
                cores=None):
    """About n_cells connected cells of roughly equal area, and the graph between them.

    Seeds: the face nearest the area-weighted centre of each occupied box of a grid laid in
    the surface's own principal frame (so the cells do not depend on how the mesh is placed,
    turned or scaled), box side sqrt(area / n_cells). Cells: the geodesic Voronoi regions of
    the seeds (one multi-source search, _voronoi), connected by construction. Two cells are
    neighbours when a dual edge joins them; their edge weight is the shortest dual-graph
    path between their seeds that crosses from one cell into the other, d(u) + w(u, v) +
    d(v) over the dual edges (u, v) between them (Mehlhorn's construction), a true path
    length, never shorter than the graph's own distance. With two grids (the second shifted
    by half a box) the seeds of each also link to the seeds of the other's cells they
    overlap, through the face minimising the sum of the two seed distances: paths then have
    twice the directions to choose from and stretch half as much. Returns None when some
    face is reached from no seed (a graph of several pieces). `progress(fraction)` is
    called after each grid.
    """
    m = matrix.shape[0]
    done = [0.0]  # the share of the building done: reported again by tick()
    tick = (lambda: None) if progress is None else (lambda: progress(done[0]))
    reports = None if progress is None else tick
    total = float(area.sum())
    weight = area / total if total > 0 else np.full(m, 1.0 / m)
    # The reductions and BLAS products over all faces run whole (slices would sum in
    # another order), on a thread while the caller reports (BLAS releases the GIL).
    _, centred, axes = principal_axes(centroid, weight, reports)
    tick()
    frame = quietly(reports, lambda: centred @ axes)
    del centred
    side = np.sqrt(grids * total / max(n_cells, 1)) if total > 0 else 1.0
    coo = quietly(reports, matrix.tocoo)
    tick()
    # The grids, each from its seeds to its cells' edges: the first in the caller (which
    # reports between the steps), the others meanwhile in workers when there are cores to
    # spare (at 1.1M faces, 0.55 s a grid; at Hand1's 100k, 0.045-0.067 s).
    grid_args = [(matrix, coo, frame, side, g, area, centroid) for g in range(grids)]
    cores = cores or Cores()
    size = GRID_SEARCHES * m
    aside = cores.each(_grid_cells, grid_args[1:], size=size) if cores.worth(size) else []
    try:
        found = [_grid_cells(args, reports, cores) for args in grid_args[:grids - len(aside)]]
        done[0] = len(found) / (grids + 1)
        found += [job.result() for job in aside]
    finally:
        release(aside)  # their workers collected, also on cancel
    if any(grid is None for grid in found):
        return None  # a face no seed reaches: the graph is not connected
    seeds, cells, dists, parts = [], [], [], []
    offset = 0
    for seed, cell, dist, (a, b, length) in found:  # the grids' nodes one after the other
        seeds.append(seed)
        cells.append(by_slices(tick, m, lambda rows, cell=cell, offset=offset:
                               cell[rows] + offset))
        dists.append(dist)
        parts.append((a + offset, b + offset, length))
        offset += len(seed)
    done[0] = grids / (grids + 1)
    tick()
    c = offset
    edges = [(a, b) for a, b, _ in parts]
    for g in range(grids):
        for h in range(g + 1, grids):
            parts.append(_shortest_per_pair(cells[g], cells[h], dists[g] + dists[h], c, reports))
            done[0] = grids / (grids + 1)
            tick()
    a = np.concatenate([p[0] for p in parts])
    b = np.concatenate([p[1] for p in parts])
    w = np.concatenate([p[2] for p in parts])
    tick()
    graph = sp.csr_matrix((np.r_[w, w], (np.r_[a, b], np.r_[b, a])), shape=(c, c))
    seed = np.concatenate(seeds)
    cell_area = np.zeros(c)
    cell_centroid = np.zeros((c, 3))
    for cell in cells:
        cell_area += np.bincount(cell, area, c) / grids
        cell_centroid += np.stack([np.bincount(cell, centroid[:, j] * area, c)
                                   for j in range(3)], 1) / grids
        tick()
    cell_centroid /= np.where(cell_area > 0, cell_area, 1.0)[:, None]
    empty = cell_area <= 0
    cell_centroid[empty] = centroid[seed[empty]]
    return PatchGraph(graph, cell_area, cell_centroid, seed, cells, edges)


def exact_mu(matrix, area):
    """The all-pairs sum mu(v) = sum_u g(v, u) * area(u); O(m^2 log m), for checking only."""
    mu = np.zeros(matrix.shape[0])
    for chunk in np.array_split(np.arange(matrix.shape[0]), max(1, matrix.shape[0] // 256)):
        mu[chunk] = geodesic_rows(matrix, chunk) @ area
    return mu


def normalise_protrusion(mu, divide_by="range"):
    """p = (mu - min) / (max - min), in [0, 1] as the paper's text says.

    Eq. 5 as printed divides by max(mu) instead; `divide_by="max"` keeps that for comparison.
    """
    lo, hi = float(mu.min()), float(mu.max())
    span = (hi - lo) if divide_by == "range" else hi
    if span <= 0:
        return np.zeros_like(mu)
    return (mu - lo) / span
