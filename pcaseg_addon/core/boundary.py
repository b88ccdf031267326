"""Boundary clean-up (paper §3): replace each part's saw-toothed border by a shortest path.

The paper only says "Dijkstra's algorithm ... to determine the shortest path on a graph of
the boundaries". Our reading: around each part's border take a band of faces (the
boundary region); the new border is the shortest closed path along mesh edges inside the
band that still separates the part from the body. Edge lengths are discounted on concave
creases, where people cut shapes into parts. A closed separating path is found by Dijkstra
on a two-sheeted copy of the band's edge graph: a "seam" of faces runs from the part across
the band to the body, each crossing of the seam switches sheet, and the shortest path from
a seam vertex on sheet 0 to itself on sheet 1 crosses the seam an odd number of times, i.e.
goes once around the part. If anything about a band is not an annulus, that band is left
as it was.
"""

import functools

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph

from ..parameters import PRESETS

# Band half-width, in units of the part's radius at its border.
DEFAULT_BAND_WIDTH = PRESETS["default"]["band_width"]
CONCAVITY_DISCOUNT = 8.0
# The band is lopsided: limbs taper, so a loop free to move into the part slides towards
# the tip (a shorter loop) and cuts the limb short. Inside the part the band reaches only
# INWARD_SHARE of the half-width, into the body OUTWARD_SHARE of it, where the limb meets
# the body and the concave crease makes the loop cheap.
INWARD_SHARE = 0.3
OUTWARD_SHARE = 1.75


def edge_cut_costs(graph, vertices, centroid, normal):
    """Cost of cutting along the mesh edge shared by each dual edge: its length, made
    cheaper where the two faces meet in a concave crease."""
    length = np.linalg.norm(vertices[graph.vertex_a] - vertices[graph.vertex_b], axis=1)
    na, nb = normal[graph.face_a], normal[graph.face_b]
    bend = np.clip(1.0 - np.einsum("ij,ij->i", na, nb), 0.0, 2.0)
    towards_b = centroid[graph.face_b] - centroid[graph.face_a]
    concave = np.einsum("ij,ij->i", towards_b, na) > 0
    return np.maximum(length / (1.0 + CONCAVITY_DISCOUNT * bend * concave), 1e-15), length


def clean_boundaries(labels, graph, vertices, centroid, normal, band_width=DEFAULT_BAND_WIDTH,
                     progress=None):
    """Return new labels where every part's border to the body is a shortest separating loop.
    `progress(fraction)` is called after each part and between the steps of one."""
    labels = labels.copy()
    cost, length = edge_cut_costs(graph, vertices, centroid, normal)
    n_parts = int(labels.max())
    for part in range(1, n_parts + 1):
        tick = None if progress is None else functools.partial(progress, (part - 1) / n_parts)
        clean_part_border(labels, part, graph, cost, length, band_width, tick)
        if progress is not None:
            progress(part / n_parts)
    return labels


def clean_part_border(labels, part, graph, cost, length, band_width, tick=None):
    tick = tick or _no_tick
    fa, fb = graph.face_a, graph.face_b
    m = len(labels)
    la, lb = labels[fa], labels[fb]
    border = ((la == part) & (lb == 0)) | ((la == 0) & (lb == part))
    if not border.any():
        return
    radius = length[border].sum() / (2 * np.pi)
    movable = (labels == part) | (labels == 0)
    keep = movable[fa] & movable[fb]
    sub = sp.csr_matrix(
        (np.r_[graph.weight[keep], graph.weight[keep]],
         (np.r_[fa[keep], fb[keep]], np.r_[fb[keep], fa[keep]])),
        shape=(m, m),
    )
    seeds = np.unique(np.r_[fa[border], fb[border]])
    reach = band_width * radius
    tick()
    dist = csgraph.dijkstra(sub, directed=True, indices=seeds, min_only=True,
                            limit=reach * max(INWARD_SHARE, OUTWARD_SHARE))
    tick()
    band = movable & np.where(labels == part, dist <= reach * INWARD_SHARE,
                              dist <= reach * OUTWARD_SHARE)
    inside = (labels == part) & ~band
    outside = ~(labels == part) & ~band
    if not inside.any() or not outside.any():
        return
    n_comp, comp = csgraph.connected_components(_face_subgraph(graph, band, m), directed=False)
    tick()
    # Every face outside the band is a component of its own: visit only the band's
    # components with at least two faces (one pass, not one mask per component).
    size = np.bincount(comp[band], minlength=n_comp)
    for c in np.flatnonzero(size >= 2).tolist():
        members = band & (comp == c)
        _cut_band(labels, part, members, inside, outside, graph, cost, tick)
        tick()


def _no_tick():
    pass


def _shortest_loop(sheets, sources, nv, tick=_no_tick):
    """(i, length, predecessors) of the first source whose loop (the path from it on sheet 0
    to itself on sheet 1) is shortest, as argmin over one Dijkstra per source would give.

    Each Dijkstra from a source a also bounds every other source's loop from below,
    d(s, s') >= |d(a, s') - d(a, s)| (triangle inequality), so only the sources whose bound
    does not exceed the best loop so far are searched from: typically a tenth of them.
    """
    n = len(sources)
    loop = np.full(n, np.inf)
    done = np.zeros(n, bool)
    bound = np.zeros(n)
    best_len, preds = np.inf, {}
    i = n // 2
    while True:
        d, p = csgraph.dijkstra(sheets, directed=True, indices=int(sources[i]),
                                return_predecessors=True)
        tick()
        done[i] = True
        loop[i] = d[sources[i] + nv]
        if loop[i] < best_len:
            best_len, preds = loop[i], {i: p}
        elif loop[i] == best_len:
            preds[i] = p
        with np.errstate(invalid="ignore"):
            lower = np.abs(d[sources + nv] - d[sources])
        lower[np.isnan(lower)] = 0.0  # both unreachable from here: no bound
        np.maximum(bound, lower, out=bound)
        # A margin for rounding: a source is skipped only when clearly longer.
        todo = np.flatnonzero(~done & ~(bound > best_len * (1 + 1e-9)))
        if not len(todo):
            break
        i = int(todo[np.argmin(bound[todo])])
    best = int(np.argmin(loop))
    return best, loop[best], preds.get(best)


def _face_subgraph(graph, mask, m, blocked=None):
    keep = mask[graph.face_a] & mask[graph.face_b]
    if blocked is not None:
        keep &= ~blocked
    a, b = graph.face_a[keep], graph.face_b[keep]
    return sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(m, m)).tocsr()


def _cut_band(labels, part, band, inside, outside, graph, cost, tick=_no_tick):
    fa, fb = graph.face_a, graph.face_b
    m = len(labels)
    region = band | inside | outside
    touches_band = band[fa] | band[fb]
    usable = touches_band & region[fa] & region[fb]
    s_side = usable & (inside[fa] | inside[fb])
    t_side = usable & (outside[fa] | outside[fb])
    if not s_side.any() or not t_side.any():
        return
    # The seam: a shortest face path from one inside face across the band to the outside.
    starts = np.where(inside[fa[s_side]], fa[s_side], fb[s_side])
    start = int(starts.min())
    walkable = band | outside
    walkable[start] = True
    seam_edges = usable & walkable[fa] & walkable[fb]
    seam_graph = sp.csr_matrix(
        (np.r_[graph.weight[seam_edges], graph.weight[seam_edges]],
         (np.r_[fa[seam_edges], fb[seam_edges]], np.r_[fb[seam_edges], fa[seam_edges]])),
        shape=(m, m),
    )
    tick()
    dist, pred = csgraph.dijkstra(seam_graph, directed=True, indices=start,
                                  return_predecessors=True)
    tick()
    reached_outside = np.flatnonzero(outside & np.isfinite(dist))
    if not len(reached_outside):
        return
    path = [int(reached_outside[np.argmin(dist[reached_outside])])]
    while path[-1] != start:
        path.append(int(pred[path[-1]]))
    path = np.array(path)
    keys = np.minimum(fa, fb).astype(np.int64) * m + np.maximum(fa, fb)
    step_keys = np.minimum(path[:-1], path[1:]).astype(np.int64) * m + np.maximum(path[:-1], path[1:])
    crossed = np.flatnonzero(np.isin(keys, step_keys))
    tick()

    # Two-sheeted edge graph over the vertices of the band's usable edges.
    ue = np.flatnonzero(usable)
    va, vb = graph.vertex_a[ue], graph.vertex_b[ue]
    verts, local = np.unique(np.r_[va, vb], return_inverse=True)
    local = np.asarray(local).ravel()
    la, lb = local[: len(ue)], local[len(ue):]
    nv = len(verts)
    flips = np.isin(ue, crossed)
    w = cost[ue]
    # Sheet 0 is nodes 0..nv-1, sheet 1 is nv..2nv-1; a seam edge joins the two sheets.
    b0 = np.where(flips, lb + nv, lb)
    b1 = np.where(flips, lb, lb + nv)
    rows = np.r_[la, b0, la + nv, b1]
    cols = np.r_[b0, la, b1, la + nv]
    sheets = sp.csr_matrix((np.r_[w, w, w, w], (rows, cols)), shape=(2 * nv, 2 * nv))
    sources = np.unique(np.r_[la[flips], lb[flips]])
    if not len(sources):
        return
    tick()
    best, best_len, pred = _shortest_loop(sheets, sources, nv, tick)
    if not np.isfinite(best_len):
        return
    node = int(sources[best] + nv)
    loop_nodes = [node]
    while node != sources[best]:
        node = int(pred[node])
        loop_nodes.append(node)
    loop_vertices = np.array(loop_nodes) % nv
    ea, eb = loop_vertices[:-1], loop_vertices[1:]
    loop_keys = np.minimum(ea, eb).astype(np.int64) * nv + np.maximum(ea, eb)
    edge_keys = np.minimum(la, lb).astype(np.int64) * nv + np.maximum(la, lb)
    cut = np.zeros(len(fa), bool)
    cut[ue[np.isin(edge_keys, loop_keys)]] = True

    tick()
    # Faces still connected to the part's interior without crossing the loop join the part.
    n_comp, comp = csgraph.connected_components(
        _face_subgraph(graph, region, m, blocked=cut), directed=False)
    part_comps = np.unique(comp[inside])
    side = np.isin(comp, part_comps) & region
    if (side & outside).any():
        return  # the loop does not separate: leave this band as it was
    labels[band & side] = part
    labels[band & ~side] = 0
