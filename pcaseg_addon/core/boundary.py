"""Boundary clean-up (paper §3): replace each part's saw-toothed border by a shortest path.

The paper only says "Dijkstra's algorithm ... to determine the shortest path on a graph of
the boundaries". Our reading: around each part's border take a band of faces (the
boundary region); the new border is the shortest closed path along mesh edges inside the
band that still separates the part from the body. Edge lengths are discounted on concave
creases, where people cut shapes into parts. A closed separating path is found by Dijkstra
on a two-sheeted copy of the band's edge graph: a "seam" of faces runs from the part across
the band to the body, each crossing of the seam switches sheet, and the shortest path from
a seam vertex on sheet 0 to itself on sheet 1 crosses the seam an odd number of times, i.e.
goes once around the part. Islands in the band are filled first; a band whose loop still
does not separate is tried again narrower, then left as it was. A border that does not go
round its part (it ends where a third label begins) is redrawn by clean_open_borders as the
shortest path between its two ends.
"""

import functools
import itertools

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
from scipy.spatial import cKDTree

from ..parameters import PRESETS
from .cores import Cores, by_slices, no_tick, quietly, release, take_rows

# Band half-width, in units of the part's radius at its border.
DEFAULT_BAND_WIDTH = PRESETS["default"]["band_width"]
CONCAVITY_DISCOUNT = 8.0
# The band is lopsided: limbs taper, so a loop free to move into the part slides towards
# the tip (a shorter loop) and cuts the limb short. Inside the part the band reaches only
# INWARD_SHARE of the half-width, into the body OUTWARD_SHARE of it, where the limb meets
# the body and the concave crease makes the loop cheap.
INWARD_SHARE = 0.3
OUTWARD_SHARE = 1.75
# The parts' clean-ups search their bands ten to thirty times (the loops' Dijkstras) and
# the part and the body a few times: as many nodes as about four searches of the whole
# graph. Worth workers from about 50k faces (Hand1's 100k: 0.5 s on one core, its largest
# part 0.15-0.2 s).
SEARCHES_PER_FACE = 4
# A band that cannot be cut is tried again this many times, each at half the width.
NARROWER_RETRIES = 2
# With a core free, the half width is tried beside from this many faces up: starting and
# stopping its worker cost the caller 15-20 ms a part at 100k faces (Hand1: twice a run,
# never needed), the full width's attempt there 0.05-0.1 s; 0.5 s at 1.1M.
NARROWER_BESIDE_FACES = 500_000
# An open border's band, as a share of a loop's of the same length. Measured on the PSB
# models (level 1): at 1.0 the Birds lost 0.015 (RI 0.123 -> 0.138; the straight path
# between the ends of a curved wing-root border moves up to 30 % of the wing), at 0.5
# 0.009 (0.132), with the same jaggedness (median 1.047, p95 1.145); at 0.25 Bird 0.139.
CHAIN_BAND = 0.5
# A redrawn open border may move at most this share of the smaller label's area. The
# shortest path between a chain's ends moved 12-14 % of a wing on Birds 243/244, 31 % on
# 242 and 71 % of the small lens rims of Glasses 43/44, whose cut discrepancy rose by 0.04-0.05
# (the whole benchmark's CD 0.307 -> 0.308).
MAX_CHAIN_MOVE = 0.25


def edge_cut_costs(graph, vertices, centroid, normal, tick=None):
    """Cost of cutting along the mesh edge shared by each dual edge: its length, made
    cheaper where the two faces meet in a concave crease."""
    tick = tick or no_tick
    length = graph.edge_length(vertices, tick)
    tick()

    def cost(rows):
        fa, fb = graph.face_a[rows], graph.face_b[rows]
        na = take_rows(normal, fa)
        bend = np.clip(1.0 - np.einsum("ij,ij->i", na, take_rows(normal, fb)), 0.0, 2.0)
        concave = np.einsum("ij,ij->i", take_rows(centroid, fb) - take_rows(centroid, fa),
                            na) > 0
        return np.maximum(length[rows] / (1.0 + CONCAVITY_DISCOUNT * bend * concave), 1e-15)

    return by_slices(tick, len(length), cost), length


def clean_boundaries(labels, graph, vertices, centroid, normal, band_width=DEFAULT_BAND_WIDTH,
                     progress=None, cores=None, costs=None):
    """Return new labels where every part's border to the body is a shortest separating loop.
    `progress(fraction)` is called after each part and between the steps of one. `cores`
    (a core.cores.Cores) cleans the parts side by side; `costs`: edge_cut_costs(...) if
    already known."""
    labels = labels.copy()
    cost, length = edge_cut_costs(graph, vertices, centroid, normal) if costs is None else costs
    n_parts = int(labels.max())
    parts = range(1, n_parts + 1)
    jobs = None
    size = SEARCHES_PER_FACE * len(labels)  # the nodes its Dijkstras visit, about
    if cores is not None and n_parts > 1 and cores.worth(size):
        groups = _near_groups(labels, graph, centroid, length, band_width, n_parts,
                              -(-n_parts // cores.n))
        clean_up = next(_clean_ups)
        jobs = cores.each(_clean_in_turn, [(clean_up, labels, group, graph, cost, length,
                                            band_width) for group in groups], size=size)
        group_of = {part: (g, k) for g, group in enumerate(groups)
                    for k, part in enumerate(group)}
        original = labels.copy()
        bases = [None] * len(groups)  # the labels each group's first part was cleaned on
        results = [None] * len(groups)
    try:
        for part in parts:
            tick = None if progress is None else functools.partial(progress, (part - 1) / n_parts)
            if jobs is None:
                clean_part_border(labels, part, graph, cost, length, band_width, tick,
                                  cores=cores)
                if progress is not None:
                    progress(part / n_parts)
                continue
            g, k = group_of[part]
            later = [jobs[group_of[q][0]] for q in range(part + 1, n_parts + 1)]
            if k == 0 and not jobs[g].ready() and _spoilt(labels, original, part, graph,
                                                          length, band_width, tick):
                # Its result done alone will not do: its group is cleaned here now, not
                # after waiting for it (its worker is stopped).
                jobs[g].release()
                results[g] = False
            if results[g] is False:
                clean_part_border(labels, part, graph, cost, length, band_width, tick,
                                  cores=_idle(cores, later))
            else:
                if results[g] is None:
                    faces, values, results[g] = jobs[g].result()
                    bases[g] = original
                    if len(faces) or len(results[g]) > 1:
                        bases[g] = original.copy()
                        bases[g][faces] = values
                alone = results[g][k]
                _merge_alone(labels, bases[g], part, alone, graph, cost, length, band_width,
                             tick, _idle(cores, later))
                if k + 1 < len(results[g]):
                    bases[g][alone[0]] = alone[1]  # the labels its group's next part saw
            if progress is not None:
                progress(part / n_parts)
    finally:
        release(jobs or [])  # every worker collected before this returns, also on cancel
        if jobs is not None:
            _in_this_process.pop(clean_up, None)  # (its calls ran here: no worker started)
    return labels


def _near_groups(labels, graph, centroid, length, band_width, n_parts, most):
    """The parts in groups (lists, each in turn; the groups by size, largest first) whose
    clean-ups may reach each other's: two parts with border faces closer (straight) than
    their bands' two reaches. Cleaned in turn in one worker, a part of a group sees the
    borders of the group's earlier ones as they will be (the 2M ogre's fingers and legs:
    seven of its twelve parts were spoilt by an earlier one when each was cleaned alone,
    and cleaned again in the caller, in turn). A group of more than `most` parts (a core's
    share) would keep the other cores idle: its parts are cleaned one by one instead (the
    1.1M bunny's body reaches all four parts). Only a schedule: _merge_alone still checks
    each result."""
    la, lb = labels[graph.face_a], labels[graph.face_b]
    edge = np.flatnonzero((la == 0) != (lb == 0))
    part = la[edge] + lb[edge]
    radius = np.bincount(part, weights=length[edge], minlength=n_parts + 1) / (2 * np.pi)
    reach = band_width * radius * max(INWARD_SHARE, OUTWARD_SHARE)
    face = np.where(la[edge] != 0, graph.face_a[edge], graph.face_b[edge])
    points = [centroid[np.unique(face[part == p])] for p in range(n_parts + 1)]
    trees = [cKDTree(x) if len(x) else None for x in points]
    rows, cols = [], []
    for i in range(1, n_parts + 1):
        for j in range(i + 1, n_parts + 1):
            if trees[i] is not None and trees[j] is not None:
                d, _ = trees[j].query(points[i], distance_upper_bound=reach[i] + reach[j])
                if np.isfinite(d).any():
                    rows.append(i - 1)
                    cols.append(j - 1)
    meet = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n_parts, n_parts))
    n_groups, group = csgraph.connected_components(meet, directed=False)
    groups = [np.flatnonzero(group == g) + 1 for g in range(n_groups)]
    groups = [[p] for g in groups if len(g) > most for p in g] + [g for g in groups
                                                                  if len(g) <= most]
    return [list(map(int, g)) for g in sorted(groups, key=len, reverse=True)]


# Per clean-up (a number from _clean_ups), the labels a worker process left after the parts
# it cleaned so far: a worker takes the groups in turn, and each starts from the borders
# its worker's earlier groups drew, nearer to the labels in turn (Hand1: its fourth finger,
# which the first's new border reaches, was cleaned again in the caller when its worker had
# cleaned it on the labelling's labels).
_in_this_process = {}
_clean_ups = itertools.count()


def _clean_in_turn(args):
    """_clean_alone of each part of a group in turn (in a worker), each on the labels the
    parts this process cleaned before it left (the group's and its earlier groups'): the
    faces where the group's first part saw other labels than `labels`, those labels, and
    the parts' results."""
    clean_up, labels, parts, graph, cost, length, band_width = args
    here = _in_this_process.setdefault(clean_up, labels.copy())
    faces = np.flatnonzero(here != labels)
    values = here[faces]
    out = []
    for part in parts:
        alone = _clean_alone((here, part, graph, cost, length, band_width))
        here[alone[0]] = alone[1]
        out.append(alone)
    return faces, values, out


def _clean_alone(args):
    """One part's clean-up on the labels as the labelling left them (in a worker): the faces
    it changed, their new labels, and (packed bits) the faces its outcome depended on."""
    labels, part, graph, cost, length, band_width = args
    cleaned = labels.copy()
    seen = np.zeros(len(labels), bool)
    clean_part_border(cleaned, part, graph, cost, length, band_width, seen=seen)
    changed = np.flatnonzero(cleaned != labels)
    return changed, cleaned[changed], np.packbits(seen)


def _idle(cores, later):
    """`cores` if no later part is still being cleaned in a worker (a core is then free
    for the part cleaned in the caller), else one core: the caller's, whose long searches
    still go to a worker while it waits and reports (Cores.aside)."""
    return cores if all(job.ready() for job in later) else Cores(1, cores.heartbeat)


def _merge_alone(labels, original, part, alone, graph, cost, length, band_width, tick,
                 cores=None):
    """Apply one part's clean-up done alone (_clean_alone) to `labels`, in which the parts
    before it are already cleaned, exactly as clean_part_border would have done it there.

    Its outcome depended only on the faces it saw (its own, those its band's Dijkstras
    reached, the islands off its band) and their neighbours (a face next to one reached
    could have joined it). Where no earlier part changed any of those faces, the result
    done alone is the one done in turn; elsewhere the part is cleaned again here."""
    changed, values, seen_bits = alone
    seen = np.unpackbits(seen_bits, count=len(labels)).view(bool)
    if _changed_near(labels, original, seen, graph):
        clean_part_border(labels, part, graph, cost, length, band_width, tick, cores=cores)
    else:
        labels[changed] = values


def _changed_near(labels, original, seen, graph):
    """Whether `labels` differ from `original` at a face seen or next to one."""
    fa, fb = graph.face_a, graph.face_b
    near = seen.copy()
    near[fa[seen[fb]]] = True
    near[fb[seen[fa]]] = True
    return bool(np.any(labels[near] != original[near]))


def _spoilt(labels, original, part, graph, length, band_width, tick=None):
    """Whether the parts cleaned before `part` changed a face its clean-up done alone
    (on `original`) is sure to see: one of its own or one its band's Dijkstra reaches
    (a part of what _clean_alone's `seen` holds), or a neighbour of one. Then
    _merge_alone would clean it again: known without waiting for its result."""
    if np.array_equal(labels, original):
        return False
    seen = original == part
    reach = _band_distances(original, part, graph, length, band_width, tick)
    if reach is not None:
        seen |= np.isfinite(reach[0])
    return _changed_near(labels, original, seen, graph)


def _band_distances(labels, part, graph, length, band_width, tick=None, cores=None):
    """(distance from the part's border to the body within the band's reach, the faces
    that may move, the reach) of clean_part_border's band, or None if the part has no
    border to the body; `tick()` between the steps. With one core and someone listening
    (`cores`), a large part's search (about as many nodes as its faces) in a worker."""
    tick = tick or no_tick
    fa, fb = graph.face_a, graph.face_b
    la, lb = labels[fa], labels[fb]
    border = ((la == part) & (lb == 0)) | ((la == 0) & (lb == part))
    if not border.any():
        return None
    radius = length[border].sum() / (2 * np.pi)
    movable = (labels == part) | (labels == 0)
    sub = graph.restricted(movable, tick=tick)
    seeds = np.unique(np.r_[fa[border], fb[border]])
    reach = band_width * radius
    tick()
    search = functools.partial(csgraph.dijkstra, sub, directed=True, indices=seeds,
                               min_only=True, limit=reach * max(INWARD_SHARE, OUTWARD_SHARE))
    size = np.count_nonzero(labels == part)
    dist = cores.start(search, size=size).result() if cores and cores.aside(size) else search()
    return dist, movable, reach


def clean_part_border(labels, part, graph, cost, length, band_width, tick=None,
                      retries=NARROWER_RETRIES, seen=None, cores=None):
    """Redraw one part's borders to the body in place; a band whose loop does not
    separate (the band wraps around the body: the head region of PSB 383 reaches along the
    back) is tried again at half the width, `retries` times. `seen` (a boolean array, if
    given) gets every face whose label the outcome depends on, but for their neighbours:
    the part's faces, the faces its band's Dijkstra reaches and the islands off the band.
    `cores` (a core.cores.Cores with a core free) tries the half width at once beside, in
    a worker, on the labels as they are: its result is the retry's when no band of this
    width could be cut (the labels are then as they were), else it is given up. With one
    core and someone listening, a large band's loop search runs in a worker meanwhile."""
    tick = tick or no_tick
    m = len(labels)
    if seen is not None:
        seen |= labels == part
    narrower = None
    if (cores is not None and seen is None and retries > 0 and m >= NARROWER_BESIDE_FACES
            and cores.worth(SEARCHES_PER_FACE * m)):
        narrower = cores.start(_clean_narrower, labels, part, graph, cost, length,
                               0.5 * band_width, retries - 1, size=SEARCHES_PER_FACE * m)
    try:
        _clean_part_border(labels, part, graph, cost, length, band_width, tick, retries, seen,
                           narrower, cores)
    finally:
        if narrower is not None:
            narrower.release()  # its worker collected, also when its result is not needed


def _clean_narrower(labels, part, graph, cost, length, band_width, retries):
    """clean_part_border's retry at `band_width` (in a worker): the faces it changed and
    their new labels."""
    cleaned = labels.copy()
    clean_part_border(cleaned, part, graph, cost, length, band_width, retries=retries)
    changed = np.flatnonzero(cleaned != labels)
    return changed, cleaned[changed]


def _clean_part_border(labels, part, graph, cost, length, band_width, tick, retries, seen,
                       narrower, cores):
    """clean_part_border's work; `narrower`: the half width's attempt started beside (a
    handle whose result() is its (changed faces, new labels)), or None."""
    m = len(labels)
    tick()
    band_distances = _band_distances(labels, part, graph, length, band_width, tick, cores)
    if band_distances is None:
        return
    dist, movable, reach = band_distances
    tick()
    if seen is not None:
        seen |= np.isfinite(dist)
    band = movable & np.where(labels == part, dist <= reach * INWARD_SHARE,
                              dist <= reach * OUTWARD_SHARE)
    inside = (labels == part) & ~band
    outside = ~(labels == part) & ~band
    if not inside.any() or not outside.any():
        return
    tick()
    band, inside, outside, touch = _fill_band_holes(graph, band, inside, outside, movable, m,
                                                    seen, tick)
    tick()
    n_comp, comp = _components(graph.restricted(band, one_way=True, tick=tick), tick)
    tick()
    # Every face outside the band is a component of its own: visit only the band's
    # components with at least two faces (one pass, not one mask per component).
    size = np.bincount(comp[band], minlength=n_comp)
    failed = cut = False
    for c in np.flatnonzero(size >= 2).tolist():
        members = band & (comp == c)
        # Where the part's interior touches the rest, no loop in the band separates them.
        if not touch and _cut_band(labels, part, members, inside, outside, graph, cost, tick,
                                   cores):
            cut = True
        else:
            failed = True
        tick()
    if failed and retries > 0:
        if narrower is not None and not cut:
            changed, values = narrower.result()  # the retry, on these very labels
            labels[changed] = values
        else:
            clean_part_border(labels, part, graph, cost, length, 0.5 * band_width, tick,
                              retries - 1, seen, cores)


def _fill_band_holes(graph, band, inside, outside, movable, m, seen=None, tick=no_tick):
    """(band, inside, outside, touch) with every island off the band (a speck of body
    inside the part's side of the band, a dent of the part out in the body, a stray patch)
    made band.

    The loop must go once around the part between the part's interior and the body; an
    island in the band is a hole in it, and the shortest loop crossing the seam once may
    wind around that hole instead, which separates nothing, and the band was left as cut:
    the head of PSB 383 (a 124-edge border, jaggedness 1.41) and of 381 kept their
    saw-toothed borders that way. Only the largest piece of the part's interior and of
    the rest stay fixed; the islands' faces go to the side of the loop they fall on (other
    parts' faces never move). `touch`: whether the interior and the rest left touch (a
    dual edge between them, off the band).
    """
    off_band = inside | outside
    n_comp, comp = _components(graph.restricted(off_band, one_way=True, tick=tick), tick)
    tick()
    size = [np.bincount(comp[side], minlength=n_comp) for side in (inside, outside)]
    largest = [int(np.argmax(n)) for n in size]
    keep = np.zeros(n_comp, bool)
    keep[largest] = True
    # The two sides are joined off the band where a piece kept holds faces of both.
    touch = bool(size[1][largest[0]] or size[0][largest[1]])
    if seen is not None:
        seen |= off_band & ~keep[comp]
    island = off_band & ~keep[comp] & movable
    if not island.any():
        return band, inside, outside, touch
    return band | island, inside & ~island, outside & ~island, touch


def _components(matrix, tick=no_tick):
    """csgraph.connected_components(matrix, directed=False) on a thread while the caller
    calls tick(): its checks and transpose of the graph release the GIL (the search itself
    mostly holds it), so a million faces' 0.2-0.4 s is no longer silent throughout."""
    return quietly(tick, csgraph.connected_components, matrix, directed=False)


def _shortest_loop(sheets, sources, nv, tick=no_tick):
    """(i, length, predecessors) of the first source whose loop (the path from it on sheet 0
    to itself on sheet 1) is shortest, as argmin over one Dijkstra per source would give.

    Every source's loop is bounded from below twice, and only the sources whose bounds do
    not exceed the best loop so far are searched from. Once, by the side of the seam it
    lies on (_seam_side_bounds). And by each Dijkstra from a source a: d(s, s') >=
    |d(a, s') - d(a, s)| (triangle inequality). The triangle bounds alone left a tenth of
    the sources to search (Hand1: 17 a loop; the 1.1M bunny's largest band: 9 Dijkstras of
    485k nodes, 2.1 s); with the sides' first, that band needs 3.
    """
    n = len(sources)
    loop = np.full(n, np.inf)
    done = np.zeros(n, bool)
    bound = None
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
        if bound is None:
            bound = _seam_side_bounds(sheets, sources, nv, best_len * (1 + 1e-9), tick)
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


def _seam_side_bounds(sheets, sources, nv, limit, tick=no_tick):
    """A lower bound on each source's loop (inf where beyond `limit`): the shortest path to
    its twin on sheet 1 from any source on its side of the seam, itself among them. Each
    seam edge joins the two sides (its two ends; the sides are the two colours of the graph
    of seam edges, told apart by the components of its bipartite double cover), so the
    path from a source's own side must still go round the part: about the best loop plus
    the way along the seam to it, a bound above the best loop for all but the sources
    near the best (the 1.1M bunny's largest band: 2 of 580). One multi-source Dijkstra a
    side, as far as `limit` (the best loop so far): 0.36 s there, 1.5 single searches."""
    n = len(sources)
    position = np.full(sheets.shape[0], -1)
    position[sources] = np.arange(n)
    # The seam edges: sheet 0's entries into sheet 1.
    indptr = sheets.indptr
    row = np.repeat(np.arange(nv), np.diff(indptr[:nv + 1]))
    col = sheets.indices[:indptr[nv]]
    a, b = position[row[col >= nv]], position[col[col >= nv] - nv]
    ends = (a >= 0) & (b >= 0)
    cover = sp.coo_matrix((np.ones(np.count_nonzero(ends)), (a[ends], b[ends] + n)),
                          shape=(2 * n, 2 * n))
    _, component = csgraph.connected_components(cover, directed=False)
    # (Not two colours, if the seam graph has an odd cycle: both sides' bounds stay valid.)
    side = component[:n] > component[n:]
    bound = np.zeros(n)
    for members in (np.flatnonzero(side), np.flatnonzero(~side)):
        if len(members):
            d = csgraph.dijkstra(sheets, directed=True, indices=sources[members],
                                 min_only=True, limit=limit)
            bound[members] = d[sources[members] + nv]
            tick()
    return bound


def _two_sheets(a, b, w, flips, nv):
    """The two-sheeted graph of edges (a, b) with weights w over nodes 0..nv-1: sheet 0 is
    nodes 0..nv-1, sheet 1 is nv..2nv-1, an edge on the seam (`flips`) joins the two.

    Built as blocks [[stay, cross], [cross, stay]] (the (nv, nv) matrices of the edges off
    and on the seam), each from its entries in the order the whole matrix's come in, so
    that repeated entries (a non-manifold edge's) add up alike: the arrays csr_matrix gives
    from all four blocks' entries at once, without a scatter and sort of them all (0.5-1.5
    s of a 1M-face part's clean-up). (Rows of over 16 entries with a pair repeated three
    times or more may add in another order: scipy's sort of a long row is not stable.)"""
    stay = _symmetric(a[~flips], b[~flips], w[~flips], nv)
    cross = _symmetric(a[flips], b[flips], w[flips], nv)
    cross_below = _symmetric(b[flips], a[flips], w[flips], nv)
    return sp.vstack([sp.hstack([stay, cross], format="csr"),
                      sp.hstack([cross_below, stay], format="csr")], format="csr")


def _symmetric(a, b, w, n):
    """The (n, n) CSR matrix with w at (a, b) and at (b, a), entries in that order."""
    return sp.csr_matrix((np.r_[w, w], (np.r_[a, b], np.r_[b, a])), shape=(n, n))


def _renumbered(a, b):
    """(the ids in a and b, sorted without repeats; a and b as positions in them): what
    np.unique(np.r_[a, b], return_inverse=True) gives, by marking the ids (small integers:
    vertex indices) instead of sorting them (0.35 s at 1M faces)."""
    used = np.zeros(max(int(a.max(initial=-1)), int(b.max(initial=-1))) + 1, bool)
    used[a] = True
    used[b] = True
    rank = np.cumsum(used) - 1
    return np.flatnonzero(used), rank[a], rank[b]


def _edges_along(a, b, step_a, step_b, n):
    """Indices of the edges (a, b) that are steps (step_a, step_b) of a path, either way
    round, in order; nodes are below n. Only edges with both ends on the path are
    compared (np.isin over every edge of a million faces took 0.1 s a call)."""
    on_path = np.zeros(n, bool)
    on_path[step_a] = True
    on_path[step_b] = True
    near = np.flatnonzero(on_path[a] & on_path[b])
    a, b = a[near], b[near]
    key = np.minimum(a, b).astype(np.int64) * n + np.maximum(a, b)
    step = np.minimum(step_a, step_b).astype(np.int64) * n + np.maximum(step_a, step_b)
    return near[np.isin(key, step)]


def _cut_band(labels, part, band, inside, outside, graph, cost, tick=no_tick, cores=None):
    fa, fb = graph.face_a, graph.face_b
    m = len(labels)
    region = band | inside | outside
    touches_band = band[fa] | band[fb]
    usable = touches_band & region[fa] & region[fb]
    s_side = usable & (inside[fa] | inside[fb])
    t_side = usable & (outside[fa] | outside[fb])
    if not s_side.any() or not t_side.any():
        return False
    # The seam: a shortest face path from one inside face across the band to the outside.
    starts = np.where(inside[fa[s_side]], fa[s_side], fb[s_side])
    start = int(starts.min())
    walkable = band | outside
    walkable[start] = True
    # The usable edges between two walkable faces (all in the region, one in the band).
    seam_graph = graph.restricted(walkable, either=band, tick=tick)
    tick()
    dist, pred = csgraph.dijkstra(seam_graph, directed=True, indices=start,
                                  return_predecessors=True)
    tick()
    reached_outside = np.flatnonzero(outside & np.isfinite(dist))
    if not len(reached_outside):
        return False
    path = [int(reached_outside[np.argmin(dist[reached_outside])])]
    while path[-1] != start:
        path.append(int(pred[path[-1]]))
    path = np.array(path)
    crossed = _edges_along(fa, fb, path[:-1], path[1:], m)
    tick()

    # Two-sheeted edge graph over the vertices of the band's usable edges.
    ue = np.flatnonzero(usable)
    verts, la, lb = _renumbered(graph.vertex_a[ue], graph.vertex_b[ue])
    tick()
    nv = len(verts)
    flips = np.isin(ue, crossed)
    tick()
    sheets = quietly(tick, _two_sheets, la, lb, cost[ue], flips, nv)
    tick()
    sources = np.unique(np.r_[la[flips], lb[flips]])
    if not len(sources):
        return False
    tick()
    if cores is not None and cores.aside(sheets.shape[0]):
        # One core: a large band's searches (0.2-0.4 s each at 1M faces, holding the GIL)
        # in a worker, the caller reporting meanwhile; a small one's here, between ticks.
        best, best_len, pred = cores.start(_shortest_loop, sheets, sources, nv,
                                           size=sheets.shape[0]).result()
    else:
        best, best_len, pred = _shortest_loop(sheets, sources, nv, tick)
    if not np.isfinite(best_len):
        return False
    node = int(sources[best] + nv)
    loop_nodes = [node]
    while node != sources[best]:
        node = int(pred[node])
        loop_nodes.append(node)
    loop_vertices = np.array(loop_nodes) % nv
    ea, eb = loop_vertices[:-1], loop_vertices[1:]
    cut = np.zeros(len(ue), bool)
    cut[_edges_along(la, lb, ea, eb, nv)] = True
    tick()
    side = _inner_side(band, inside, outside, graph, ue[~cut], tick)
    if side is None:
        return False  # the loop does not separate: leave this band as it was
    labels[band & side] = part
    labels[band & ~side] = 0
    return True


def _inner_side(band, inside, outside, graph, crossable, tick=no_tick):
    """The band's faces still connected to the part's interior without crossing the loop
    (`crossable`: the dual edges with a band face and the other in the band, the interior
    or the outside, less the loop's), or None if the interior still reaches the outside.

    The faces the components of the whole region less the loop gave (0.1-0.2 s a band at
    1M faces), from the band's own components: after _fill_band_holes the interior is one
    piece, not touching the outside (else its `touch`, and no band is cut), so a band
    face joins it when its component touches the interior, and the two sides meet when
    one component touches both."""
    faces, (to_inside, to_outside) = _touching_sides(band, (inside, outside), graph,
                                                     crossable, tick)
    if np.any(to_inside & to_outside):
        return None
    side = np.zeros(len(band), bool)
    side[faces[to_inside]] = True
    return side


def _touching_sides(band, sides, graph, crossable, tick=no_tick):
    """(the band's faces, and for each of `sides` (masks of faces off the band) which of
    them lie in a component of the band, joined by the `crossable` dual edges (each with
    a band face), that a crossable edge joins to that side). `tick()` between the steps
    (the components on a thread meanwhile: 0.27 s silent at 1M faces otherwise)."""
    a, b = graph.face_a[crossable], graph.face_b[crossable]
    faces = np.flatnonzero(band)
    tick()
    n = len(faces)
    position = np.zeros(len(band), np.intp)  # a band face's number among them
    position[faces] = np.arange(n)
    within = band[a] & band[b]
    at_a, at_b = position[a], position[b]
    links = sp.coo_matrix((np.ones(np.count_nonzero(within)), (at_a[within], at_b[within])),
                          shape=(n, n))
    tick()
    n_comp, comp = _components(links, tick)
    tick()
    touches = []
    for side in sides:
        # Each crossable edge has a band face: the other end on this side marks its component.
        reached = np.zeros(n_comp, bool)
        reached[comp[at_b[side[a]]]] = True
        reached[comp[at_a[side[b]]]] = True
        touches.append(reached[comp])
    return faces, touches


def clean_open_borders(labels, graph, vertices, centroid, normal, area,
                       band_width=DEFAULT_BAND_WIDTH, costs=None, tick=None, pairs=None,
                       reach=None):
    """Return new labels where every open border (a chain of edges between two labels that
    ends where a third label begins: a part touching another part, a leg touching the tail)
    is a shortest path between its two ends.

    The loop clean-up redraws a part's border only where it goes all the way round the
    part between the part and the body; a chain that stops at another part stays as the
    labelling left it, saw-toothed (PSB Birds 243/244, Table 143, Glasses 43/44: 1.37-1.57
    before this). Around each such chain a band of the two labels' faces is taken (half-
    width band_width * chain length / 2 pi, lopsided towards the body as for loops), the
    shortest path along mesh edges inside it between the chain's two ends (concave
    creases cheaper, as for loops) is the new border, and the band's faces go to the side
    of it they fall on. Where the path does not split the band in two, or moves more than
    MAX_CHAIN_MOVE of the smaller label's area, the chain is kept. `costs`:
    edge_cut_costs(...) if already known; `tick()` is called between the steps. `pairs`:
    only the chains between these (low, high) label pairs, `reach`: the band's half-width
    (default from the chain's length, as above): a hand edit's border (editing.py).
    """
    tick = tick or no_tick
    labels = labels.copy()
    cost, length = edge_cut_costs(graph, vertices, centroid, normal) if costs is None else costs
    fa, fb = graph.face_a, graph.face_b
    la, lb = labels[fa], labels[fb]
    on_border = np.flatnonzero(la != lb)
    tick()
    if not len(on_border):
        return labels
    k = int(labels.max()) + 1
    lo, hi = np.minimum(la, lb)[on_border], np.maximum(la, lb)[on_border]
    va, vb = graph.vertex_a[on_border], graph.vertex_b[on_border]
    # One node per (vertex, label pair): chains of different pairs meet at a vertex.
    pair = lo.astype(np.int64) * k + hi
    keys = np.r_[va, vb].astype(np.int64) * (k * k) + np.r_[pair, pair]
    node_key, node = np.unique(keys, return_inverse=True)
    node = np.asarray(node).ravel()
    na, nb = node[: len(on_border)], node[len(on_border):]
    n = len(node_key)
    # Non-manifold edges repeat a vertex pair: count each mesh edge once.
    edge_key = np.minimum(na, nb).astype(np.int64) * n + np.maximum(na, nb)
    _, first = np.unique(edge_key, return_index=True)
    chain_graph = sp.coo_matrix((np.ones(len(first)), (na[first], nb[first])), shape=(n, n))
    chain_graph = (chain_graph + chain_graph.T).tocsr()
    degree = np.diff(chain_graph.indptr)
    n_chain, chain = csgraph.connected_components(chain_graph, directed=False)
    # Two ends; a vertex the border passes twice (faces touching at a corner) may be inside.
    ends = np.bincount(chain[degree == 1], minlength=n_chain)
    edge_chain = chain[na]
    for c in np.flatnonzero(ends == 2).tolist():
        in_chain = edge_chain == c
        edges = on_border[in_chain]
        if len(edges) < 4:
            continue
        first = np.flatnonzero(in_chain)[0]
        if pairs is not None and (int(lo[first]), int(hi[first])) not in pairs:
            continue
        end_nodes = np.flatnonzero((chain == c) & (degree == 1))
        end_vertices = node_key[end_nodes] // (k * k)
        tick()
        _redraw_chain(labels, edges, end_vertices, graph, cost, length, area, band_width, tick,
                      reach)
    return labels


def _redraw_chain(labels, edges, end_vertices, graph, cost, length, area, band_width,
                  tick=no_tick, reach=None):
    """Replace one open border (dual edges `edges`) by the shortest path between its end
    vertices inside a band of its two labels' faces, in place.

    All of it on the band and its neighbours, none of it over the whole mesh (the 1.1M
    bunny's three chains: 0.15-0.3 s each before, of the caller's time with any cores)."""
    fa, fb = graph.face_a, graph.face_b
    a_label, b_label = labels[fa[edges[0]]], labels[fb[edges[0]]]
    low, high = min(a_label, b_label), max(a_label, b_label)
    movable = (labels == low) | (labels == high)
    if reach is None:
        reach = CHAIN_BAND * band_width * length[edges].sum() / (2 * np.pi)
    # Towards the body the band reaches further, as for loops; between two parts alike.
    share_low, share_high = (OUTWARD_SHARE, INWARD_SHARE) if low == 0 else (1.0, 1.0)
    seeds = np.unique(np.r_[fa[edges], fb[edges]])
    dist = _distances_within(graph, movable, seeds, reach * max(share_low, share_high), tick)
    tick()
    band = movable & np.where(labels == low, dist <= reach * share_low, dist <= reach * share_high)
    band_a, band_b = band[fa], band[fb]
    inner = band_a & band_b
    ue = np.flatnonzero(inner)
    verts, ea, eb = _renumbered(graph.vertex_a[ue], graph.vertex_b[ue])
    nv = len(verts)
    where = np.searchsorted(verts, end_vertices)
    if np.any(where >= nv) or np.any(verts[np.minimum(where, nv - 1)] != end_vertices):
        return False
    w = cost[ue]
    path_graph = sp.csr_matrix((np.r_[w, w], (np.r_[ea, eb], np.r_[eb, ea])), shape=(nv, nv))
    tick()
    d, pred = csgraph.dijkstra(path_graph, directed=True, indices=int(where[0]),
                               return_predecessors=True)
    tick()
    if not np.isfinite(d[where[1]]):
        return False
    path = [int(where[1])]
    while path[-1] != where[0]:
        path.append(int(pred[path[-1]]))
    path = np.array(path)
    # The band's faces go to the label of the fixed faces their side of the path reaches:
    # the two labels' other borders stay closed, inside the band the old border opens.
    # The components of all the two labels' faces less those borders and the path are
    # told by the band's own: a fixed face is joined to the fixed faces of its label only
    # (the borders are closed off the band), so a band piece reaches a label's fixed faces
    # where it touches them, and a component holding both labels' has a band piece
    # touching both (where its chain of pieces and fixed faces changes label).
    near = np.flatnonzero(band_a | band_b)
    crossable = near[inner[near] | (labels[fa[near]] == labels[fb[near]])]
    crossable = np.setdiff1d(crossable, ue[_edges_along(ea, eb, path[:-1], path[1:], nv)],
                             assume_unique=True)
    tick()
    fixed = movable & ~band
    faces, (to_low, to_high) = _touching_sides(band, (fixed & (labels == low),
                                                      fixed & (labels == high)),
                                               graph, crossable, tick)
    if np.any(to_low & to_high):
        return False  # the path does not split the band: keep the chain
    new = labels[faces]
    new[to_low] = low
    new[to_high] = high
    changed = new != labels[faces]
    moved = area[faces[changed]].sum()
    smaller = min(area[labels == low].sum(), area[labels == high].sum())
    if moved > MAX_CHAIN_MOVE * smaller:
        return False  # a different part, not a smoother border: keep the chain
    labels[faces[changed]] = new[changed]
    return True


def _distances_within(graph, nodes, seeds, limit, tick=no_tick):
    """What csgraph.dijkstra(graph.restricted(nodes), indices=seeds, min_only=True,
    limit=limit) gives, from a search of the seeds' neighbourhood only. A face within
    `limit` among `nodes` is within it in the whole graph too, and all the faces a path
    that short passes are; so the search among the `nodes` faces the whole graph's search
    reached (as far as `limit`) relaxes every edge the restricted search would: the same
    distances, the others infinite as there."""
    reached = csgraph.dijkstra(graph.matrix, directed=True, indices=seeds, min_only=True,
                               limit=limit)
    tick()
    near = nodes & np.isfinite(reached)
    faces = np.flatnonzero(near)
    local = csgraph.dijkstra(graph.among(near), directed=True,
                             indices=np.searchsorted(faces, seeds), min_only=True, limit=limit)
    dist = np.full(len(nodes), np.inf)
    dist[faces] = local
    return dist
