"""Neighbourhood labelling along the first principal component (paper §2.4).

The faces are taken in descending c1, the paper's sorted sequence; a neighbourhood grows
from each local maximum downward. Most local maxima are noise, so they are filtered by
topological persistence: a maximum dies when its growing region merges into one with a
higher maximum, and its persistence is its height above that merge level.

Everything here works on basins (the faces that climb to the same maximum by steepest
ascent), which gives exactly the same merge tree as face-by-face union-find while the only
Python loop runs over basin adjacencies, not faces.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph

from .cores import SLICE_ROWS, by_slices, flatnonzero, no_tick, quietly

# The Python loops over basin adjacencies call tick() after this many (a 2M-face mesh's
# smoothed protrusion has about a million basins: each loop 1-2 s).
TICK_EVERY = 1 << 14


@dataclass
class MergeTree:
    basin: np.ndarray  # (m,) index of each face's basin
    basin_peak: np.ndarray  # (B,) the face at the top of each basin
    persistence: np.ndarray  # (B,) c1 height of the peak above the level where it dies
    edge_a: np.ndarray  # basin adjacencies (a, b) and their saddle level, highest first
    edge_b: np.ndarray
    saddle: np.ndarray


def descending_rank(values, tick=None):
    """Rank 0 for the highest value; ties broken by index so the order is total (the sort
    on a thread while tick() reports)."""
    order = quietly(tick, np.argsort, -values, kind="stable")
    rank = np.empty(len(values), np.int64)
    rank[order] = np.arange(len(values))
    return rank


def steepest_ascent_basins(face_a, face_b, rank, tick=None):
    """Basin of every face: follow the highest higher neighbour until a local maximum."""
    tick = tick or no_tick
    m = len(rank)
    # The uphill steps over each dual edge both ways (a to b, then b to a), gathered
    # without first joining every edge's two directions (0.2 s at 1M faces, no tick).
    uphill_ab = by_slices(tick, len(face_a), lambda rows: rank[face_b[rows]] < rank[face_a[rows]])
    uphill_ba = by_slices(tick, len(face_a), lambda rows: rank[face_a[rows]] < rank[face_b[rows]])
    tick()
    a_up, b_up = face_a[uphill_ab], face_b[uphill_ab]
    tick()
    b_down, a_down = face_b[uphill_ba], face_a[uphill_ba]
    del uphill_ab, uphill_ba
    tick()
    src = np.r_[a_up, b_down]
    tick()
    dst = np.r_[b_up, a_down]
    del a_up, b_up, b_down, a_down
    tick()
    parent = np.arange(m)
    dst_rank = by_slices(tick, len(dst), lambda rows: rank[dst[rows]])
    # Each face's highest higher neighbour: the least rank among its uphill steps (ranks
    # are distinct, so one), by a scatter-minimum in O(d) instead of a sort of every step.
    highest = np.full(m, m, np.int64)
    for at in range(0, len(src), SLICE_ROWS):
        np.minimum.at(highest, src[at:at + SLICE_ROWS], dst_rank[at:at + SLICE_ROWS])
        tick()
    del dst_rank
    climbs = flatnonzero(tick, highest < m)
    face_of_rank = np.empty(m, np.int64)  # rank is a permutation
    face_of_rank[rank] = np.arange(m)
    tick()
    parent[climbs] = face_of_rank[highest[climbs]]
    del highest, face_of_rank
    while True:  # pointer jumping: O(log m) vectorised rounds
        tick()
        grand = parent[parent]
        if np.array_equal(grand, parent):
            break
        parent = grand
    # Every face now points at its peak (a face that is its own parent): the peaks in
    # order and each face's basin, as np.unique(parent, return_inverse=True), by marking.
    is_peak = parent == np.arange(m)
    peaks = flatnonzero(tick, is_peak)
    basin_of = np.cumsum(is_peak)
    basin_of -= 1
    tick()
    return by_slices(tick, m, lambda rows: basin_of[parent[rows]]), peaks



def find_root(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


def merge_tree(face_a, face_b, c1, tick=None):
    """Basins, their adjacencies by saddle level, and the persistence of every maximum;
    `tick()` is called between the steps."""
    tick = tick or no_tick
    rank = descending_rank(c1, tick)
    tick()
    basin, peaks = steepest_ascent_basins(face_a, face_b, rank, tick)
    ba = by_slices(tick, len(face_a), lambda rows: basin[face_a[rows]])
    bb = by_slices(tick, len(face_b), lambda rows: basin[face_b[rows]])
    tick()
    cross = ba != bb
    ba, bb = ba[cross], bb[cross]
    tick()
    # The saddle of an adjacency is its lower face; keep the highest saddle per basin pair.
    lower = np.maximum(rank[face_a[cross]], rank[face_b[cross]])
    lo, hi = np.minimum(ba, bb), np.maximum(ba, bb)
    tick()
    pair = lo * np.int64(len(peaks)) + hi
    order = quietly(tick, np.lexsort, (lower, pair))
    key = pair[order]
    del pair
    first = order[np.r_[True, key[1:] != key[:-1]]] if len(order) else order
    ea, eb, saddle_rank = lo[first], hi[first], lower[first]
    tick()
    by_level = quietly(tick, np.argsort, saddle_rank, kind="stable")
    ea, eb, saddle_rank = ea[by_level], eb[by_level], saddle_rank[by_level]
    tick()
    order_desc = np.empty_like(rank)  # face of each rank: rank is a permutation
    order_desc[rank] = np.arange(len(rank))
    tick()
    saddle = c1[order_desc[saddle_rank]] if len(saddle_rank) else np.zeros(0)

    peak_value = c1[peaks]
    peak_rank = rank[peaks]
    persistence = np.full(len(peaks), np.inf)
    parent = list(range(len(peaks)))
    top = list(range(len(peaks)))  # the highest peak of each component
    for a, b, level in _ticking(tick, ea, eb, saddle):
        ra, rb = find_root(parent, a), find_root(parent, b)
        if ra == rb:
            continue
        ta, tb = top[ra], top[rb]
        young, old = (ta, tb) if peak_rank[ta] > peak_rank[tb] else (tb, ta)
        persistence[young] = peak_value[young] - level
        parent[rb] = ra
        top[ra] = old
    return MergeTree(basin, peaks, persistence, ea, eb, saddle)


def _ticking(tick, *columns):
    """zip(*columns) of arrays as Python numbers, converted TICK_EVERY rows at a time
    with tick() after each."""
    for at in range(0, len(columns[0]), TICK_EVERY):
        yield from zip(*(column[at:at + TICK_EVERY].tolist() for column in columns))
        tick()


def kept_maxima(tree, c1, threshold):
    """Basins whose peak persists at least `threshold` times the range of c1."""
    span = float(c1.max() - c1.min())
    return np.flatnonzero(tree.persistence >= threshold * span)


def merge_level_neighbourhoods(tree, c1, kept, border=None, tick=None):
    """For every kept maximum, its region just before it first merges with a region that
    holds another kept maximum. A maximum that never meets another stops at c1 = 0 (the
    paper's level). Returns a list of boolean face masks, one per kept maximum.

    `border` (face_a, face_b, edge_length, area, max_ratio), if given, joins two kept
    regions that meet while neither is a part on its own, as the pipeline would treat it:
    cut back to its neck, its border^2 / area is still above max_ratio (the border test,
    pipeline.drop_unattached_parts, would return it to the body). Such maxima are two
    ridges of one part, not two parts: PSB Bearing 341 and 343's thin shaft end rises in
    two ridges on opposite sides, each region a half-shell of the shaft (16-23 after the
    neck cut), and both went back to the body, which left the shaft no part at all (RI
    error 0.72 / 0.70; joined, the shaft is one part down to its step: 0.30 / 0.29). The
    younger maximum is dropped (its mask empty) and the joined region grows on under the
    older one; if where it stops it is still no part (Mech 324's bolt: joined with its
    neighbours in turn it took 90 % of the mesh), every maximum in it gets back the region
    it had without the join. Two fingers meeting at the palm, two lenses at the bridge,
    two flukes at a tail are parts on their own there and stay apart. `tick()` is called
    between the steps."""
    tick = tick or no_tick
    n_basins = len(tree.basin_peak)
    is_kept = np.zeros(n_basins, bool)
    is_kept[kept] = True
    parent = list(range(n_basins))
    members = [[b] for (b,) in _ticking(tick, np.arange(n_basins))]
    live_kept = np.where(is_kept, np.arange(n_basins), -1).tolist()
    has_kept = is_kept.tolist()
    frozen = {}
    joined = {}  # a live maximum: the maxima it absorbed
    unjoined = {}  # each joined maximum: the region it had had it stopped at the join

    def region(level, basins):
        in_region = np.zeros(n_basins, bool)
        in_region[basins] = True
        return in_region[tree.basin] & (c1 > level)

    def no_part_alone(mask):
        face_a, face_b, edge_length, area, max_ratio = border
        if border_ratio(mask, face_a, face_b, edge_length, area) <= max_ratio:
            return False
        mask = neck_cut(mask, c1, face_a, face_b, edge_length, area, tick)
        return border_ratio(mask, face_a, face_b, edge_length, area) > max_ratio

    tick()
    for a, b, level in _ticking(tick, tree.edge_a, tree.edge_b, tree.saddle):
        ra, rb = find_root(parent, a), find_root(parent, b)
        if ra == rb:
            continue
        ka, kb = live_kept[ra], live_kept[rb]
        if has_kept[ra] and has_kept[rb]:
            alone = {}
            if border is not None and ka >= 0 and kb >= 0:
                alone = {ka: (level, np.array(members[ra])), kb: (level, np.array(members[rb]))}
                if not all(no_part_alone(region(*alone[k])) for k in (ka, kb)):
                    alone = {}
            if alone:
                older, younger = (ka, kb) if c1[tree.basin_peak[ka]] >= c1[tree.basin_peak[kb]] \
                    else (kb, ka)
                for k in (ka, kb):
                    unjoined.setdefault(k, alone[k])
                joined[older] = joined.get(older, []) + [younger] + joined.pop(younger, [])
                ka, kb = older, -1
            else:
                if ka >= 0:
                    frozen[ka] = (level, np.array(members[ra]))
                if kb >= 0:
                    frozen[kb] = (level, np.array(members[rb]))
                ka = kb = -1
        if len(members[ra]) < len(members[rb]):
            ra, rb = rb, ra
        parent[rb] = ra
        members[ra].extend(members[rb])
        members[rb] = []
        live_kept[ra] = ka if ka >= 0 else kb
        has_kept[ra] = has_kept[ra] or has_kept[rb]
    masks = {}
    at_zero = []  # down to c1 = 0: one search of the regions above zero for them all
    for k in kept.tolist():
        if k in frozen:
            masks[k] = region(*frozen[k])
            tick()
        elif k not in unjoined or k in joined:
            at_zero.append(k)
    if at_zero:
        masks.update(zip(at_zero, zero_level_neighbourhoods(tree, c1, np.array(at_zero), tick)))
    for older, younger in joined.items():
        if no_part_alone(masks[older]):
            for k in [older] + younger:
                masks[k] = region(*unjoined[k])
                tick()
    empty = np.zeros(len(c1), bool)
    return [masks.get(k, empty) for k in kept.tolist()]


def zero_level_neighbourhoods(tree, c1, kept, tick=None):
    """The paper's reading: from each kept maximum down to c1 = 0 (the mean of the
    projection). Maxima in the same region above zero get the same neighbourhood; each
    mask depends on its maximum alone. `tick()` between the masks."""
    tick = tick or no_tick
    n_basins = len(tree.basin_peak)
    above = tree.saddle > 0
    graph = sp.coo_matrix(
        (np.ones(int(above.sum())), (tree.edge_a[above], tree.edge_b[above])),
        shape=(n_basins, n_basins),
    )
    _, region = csgraph.connected_components(graph, directed=False)
    tick()
    positive = c1 > 0
    region_of = region[tree.basin]
    masks = []
    for k in kept.tolist():
        masks.append((region_of == region[k]) & positive)
        tick()
    return masks


def neck_cut(region, c1, face_a, face_b, edge_length, area, tick=None):
    """Shrink a neighbourhood to its faces above the level where it meets the body.

    Going down from the peak, a limb's superlevel region grows in area while its border
    stays about as long (a tube); past the limb's root the border lengthens quickly.
    The cut is the level where border^2 / area is smallest, computed for every level at
    once: each dual edge is on the border for a range of ranks, added by a difference array.
    `tick()` between the steps.
    """
    tick = tick or no_tick
    faces = np.flatnonzero(region)
    if len(faces) < 3:
        return region
    order = faces[quietly(tick, np.argsort, -c1[faces], kind="stable")]
    rank = np.full(len(c1), -1, np.int64)
    rank[order] = np.arange(len(order))
    tick()
    ra = by_slices(tick, len(face_a), lambda rows: rank[face_a[rows]])
    rb = by_slices(tick, len(face_b), lambda rows: rank[face_b[rows]])
    touching = (ra >= 0) | (rb >= 0)
    ra, rb, length = ra[touching], rb[touching], edge_length[touching]
    tick()
    inner = (ra >= 0) & (rb >= 0)
    n = len(order)
    # An inner edge is on the border from the rank of its higher face until its lower
    # face joins; an edge to the outside from its inside face's rank on.
    start = np.where(inner, np.minimum(ra, rb), np.maximum(ra, rb))
    stop = np.where(inner, np.maximum(ra, rb), n)
    change = np.bincount(start, length, minlength=n + 1) - np.bincount(stop, length, minlength=n + 1)
    border = np.cumsum(change)[:n]
    grown = np.cumsum(area[order])
    score = border ** 2 / np.maximum(grown, 1e-300)
    best = int(np.argmin(score))
    shrunk = np.zeros_like(region)
    shrunk[order[: best + 1]] = True
    return shrunk


def border_ratio(region, face_a, face_b, edge_length, area):
    """border length^2 / area of a set of faces (4*pi for a flat disc, 2*pi*r/l for a tube)."""
    on_border = region[face_a] != region[face_b]
    return edge_length[on_border].sum() ** 2 / max(area[region].sum(), 1e-300)
