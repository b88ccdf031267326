"""Neighbourhood labelling along c1 (core/labelling.py, §2.4) on a chain of faces."""

import numpy as np

from pcaseg_addon.core import labelling

# Faces 0..12 in a chain (face i touches i + 1); c1 has a low peak at 3 and a high one at 9.
C1 = np.array([0, 1, 2, 3, 2, 1, -1, 1, 2, 5, 2, 1, 0], np.float64)
FACE_A = np.arange(len(C1) - 1)
FACE_B = FACE_A + 1


def test_descending_rank_breaks_ties_by_index():
    np.testing.assert_array_equal(labelling.descending_rank(np.array([1.0, 3.0, 1.0, 2.0])), [2, 0, 3, 1])


def test_merge_tree_finds_the_two_peaks_and_their_persistence():
    tree = labelling.merge_tree(FACE_A, FACE_B, C1)
    assert sorted(tree.basin_peak.tolist()) == [3, 9]
    peak = {int(p): i for i, p in enumerate(tree.basin_peak)}
    assert np.all(tree.basin[:6] == peak[3]) and np.all(tree.basin[7:] == peak[9])
    assert tree.persistence[peak[3]] == 3 - (-1)  # dies at the saddle, face 6
    assert np.isinf(tree.persistence[peak[9]])


def test_kept_maxima_filters_by_share_of_the_range():
    tree = labelling.merge_tree(FACE_A, FACE_B, C1)
    span = C1.max() - C1.min()
    assert len(labelling.kept_maxima(tree, C1, 3.9 / span)) == 2
    [kept] = labelling.kept_maxima(tree, C1, 4.1 / span)
    assert tree.basin_peak[kept] == 9


def test_neighbourhoods_stop_where_they_meet_or_at_zero():
    tree = labelling.merge_tree(FACE_A, FACE_B, C1)
    kept = labelling.kept_maxima(tree, C1, 0.1)
    low, high = sorted(labelling.merge_level_neighbourhoods(tree, C1, kept),
                       key=lambda mask: C1[mask].max())
    np.testing.assert_array_equal(np.flatnonzero(low), [0, 1, 2, 3, 4, 5])
    np.testing.assert_array_equal(np.flatnonzero(high), [7, 8, 9, 10, 11, 12])
    zero = labelling.zero_level_neighbourhoods(tree, C1, kept)
    assert sorted(np.flatnonzero(m).tolist() for m in zero) == [[1, 2, 3, 4, 5], [7, 8, 9, 10, 11]]


def test_zero_level_neighbourhoods_of_several_maxima_are_each_ones_alone():
    # merge_level_neighbourhoods takes all its maxima down to zero in one call.
    rng = np.random.default_rng(3)
    c1 = rng.normal(size=400)
    face_a = np.r_[np.arange(399), rng.integers(0, 400, 200)]
    face_b = np.r_[np.arange(1, 400), rng.integers(0, 400, 200)]
    keep = face_a != face_b
    tree = labelling.merge_tree(face_a[keep], face_b[keep], c1)
    kept = labelling.kept_maxima(tree, c1, 0.05)
    assert len(kept) >= 3
    ticks = []
    together = labelling.zero_level_neighbourhoods(tree, c1, kept, lambda: ticks.append(1))
    assert len(ticks) == len(kept) + 1
    for k, mask in zip(kept, together):
        alone = labelling.zero_level_neighbourhoods(tree, c1, np.array([k]))[0]
        np.testing.assert_array_equal(mask, alone)


def test_ticking_is_zip_with_a_tick_every_slice(monkeypatch):
    monkeypatch.setattr(labelling, "TICK_EVERY", 4)
    ticks = []
    a, b = np.arange(10), np.linspace(0, 1, 10)
    rows = list(labelling._ticking(lambda: ticks.append(1), a, b))
    assert rows == list(zip(a.tolist(), b.tolist()))
    assert len(ticks) == 3


def test_neck_cut_and_border_ratio_on_a_tube_that_widens():
    # Faces 0..5 of a chain of 7, c1 falling from face 0: the border is short (a thin
    # tube) for the top three faces, then long (the limb's root widens into the body).
    region = np.r_[np.ones(6, bool), False]
    c1 = np.array([6.0, 5, 4, 3, 2, 1, 0])
    face_a, face_b = np.arange(6), np.arange(1, 7)
    length = np.array([1.0, 1, 1, 10, 10, 10])
    area = np.ones(7)
    shrunk = labelling.neck_cut(region, c1, face_a, face_b, length, area)
    np.testing.assert_array_equal(np.flatnonzero(shrunk), [0, 1, 2])
    assert labelling.border_ratio(shrunk, face_a, face_b, length, area) == 1 / 3
    assert labelling.border_ratio(region, face_a, face_b, length, area) == 100 / 6
    tiny = np.array([True, True, False, False, False, False, False])
    assert labelling.neck_cut(tiny, c1, face_a, face_b, length, area) is tiny


def test_two_ridges_that_are_no_part_alone_are_joined():
    # Faces 0..9 in a chain, two peaks (faces 3 and 5) meeting at face 4 high above zero.
    # The edges around the peaks are long (each peak alone is a half-shell with a long
    # border); the joined region, down to zero, has short borders: one part.
    c1 = np.array([-1, 1, 2, 3, 2.5, 3.2, 2, 1, -1, -2], np.float64)
    face_a = np.arange(len(c1) - 1)
    face_b = face_a + 1
    length = np.array([1.0, 1, 10, 10, 10, 10, 1, 1, 1])
    area = np.ones(len(c1))
    tree = labelling.merge_tree(face_a, face_b, c1)
    kept = labelling.kept_maxima(tree, c1, 0.05)
    assert len(kept) == 2
    apart = labelling.merge_level_neighbourhoods(tree, c1, kept)
    assert sorted(np.flatnonzero(m).tolist() for m in apart) == [[3], [5]]
    border = (face_a, face_b, length, area, 10.0)
    joined = labelling.merge_level_neighbourhoods(tree, c1, kept, border)
    assert sorted(np.flatnonzero(m).tolist() for m in joined) == [[], [1, 2, 3, 4, 5, 6, 7]]
    # Parts on their own (short borders around the peaks) stay apart.
    short = (face_a, face_b, np.ones(len(c1) - 1), area, 10.0)
    assert sorted(np.flatnonzero(m).tolist()
                  for m in labelling.merge_level_neighbourhoods(tree, c1, kept, short)) == [[3], [5]]
    # A joined region that is still no part where it stops gets the regions back.
    long = (face_a, face_b, np.full(len(c1) - 1, 10.0), area, 10.0)
    assert sorted(np.flatnonzero(m).tolist()
                  for m in labelling.merge_level_neighbourhoods(tree, c1, kept, long)) == [[3], [5]]


def _basins_by_sorting(face_a, face_b, rank):
    """steepest_ascent_basins as it was: a lexsort of every uphill step, then np.unique."""
    up, down = rank[face_b] < rank[face_a], rank[face_a] < rank[face_b]
    src, dst = np.r_[face_a[up], face_b[down]], np.r_[face_b[up], face_a[down]]
    parent = np.arange(len(rank))
    order = np.lexsort((rank[dst], src))
    if len(order):
        first = order[np.r_[True, src[order][1:] != src[order][:-1]]]
        parent[src[first]] = dst[first]
    while not np.array_equal(parent[parent], parent):
        parent = parent[parent]
    peaks, basin = np.unique(parent, return_inverse=True)
    return np.asarray(basin).ravel(), peaks


def test_basins_are_those_a_sort_of_the_uphill_steps_gives():
    rng = np.random.default_rng(7)
    for trial in range(100):
        m = int(rng.integers(1, 300))
        d = int(rng.integers(0, 3 * m))
        face_a, face_b = rng.integers(0, m, d), rng.integers(0, m, d)
        values = rng.integers(0, 4, m).astype(float) if trial % 2 else rng.random(m)
        rank = labelling.descending_rank(values)
        basin, peaks = labelling.steepest_ascent_basins(face_a, face_b, rank,
                                                        tick=lambda: None)
        want_basin, want_peaks = _basins_by_sorting(face_a, face_b, rank)
        assert np.array_equal(basin, want_basin) and np.array_equal(peaks, want_peaks)
        assert basin.dtype == want_basin.dtype and peaks.dtype == want_peaks.dtype
