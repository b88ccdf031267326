"""Bilateral symmetry: find a mirror plane among the mesh's own principal planes, and cut
mirrored parts alike.

A mirror-symmetric shape's area-weighted covariance has the mirror plane's normal as one
of its eigenvectors, so the three principal planes through the area-weighted centroid are
the only candidates to test. A plane is accepted when the mirror images of the face
centroids land, on average, within ``tolerance`` (a fraction of the RMS radius) of a face
centroid; a mesh posed asymmetrically (a human walking) is then left alone.
"""

import functools

import numpy as np
from scipy.spatial import cKDTree

from .cores import by_slices, nearest_in_chunks, quietly
from .features import principal_axes

# Accepted when 95 % of the area lies within this many times its own spacing (the
# distance from a face centroid to the nearest other centroid) of the nearest centroid
# once mirrored: the two sides need not be triangulated alike, so a perfect mirror image
# scores about 1. Measured, 95th percentile: symmetric hard creatures 1.01-1.03,
# asymmetric ones 12-23; PSB models 1 0.54, 23 0.98, 242 0.85, 381 1.10, 384 0.99, 141
# 1.14, 321 1.19 (symmetric as modelled) against 383 1.75, 103 1.63, 2 2.45, 364 2.64,
# 161 8.1 (posed or shaped asymmetrically: left alone). A mean-distance test instead let
# a cup with a small one-sided handle through.
MIRROR_TOLERANCE = 1.5


# The planes are ranked on about this many faces before any is tested on all of them, and
# a plane is looked up in full only within this factor of the best (see find_mirror_plane).
SAMPLE_FACES = 2000
SAMPLE_MARGIN = 2.0

# Pairs that agree to within this share of their area are left as they are.
ALIKE = 0.15


def reflect(points, plane):
    """Mirror images of points in the plane (nx, ny, nz, d): n . x = d."""
    normal, offset = plane[:3], plane[3]
    return points - 2.0 * (points @ normal - offset)[:, None] * normal


def find_mirror_plane(centroid, area, tolerance=MIRROR_TOLERANCE, workers=1, tick=None):
    """(plane, mirror) or (None, None): the principal plane whose mirror image of the
    centroids lies nearest to them, if it passes, and for every face the index of the face
    nearest to its mirror image. `workers`: threads for the nearest-neighbour queries;
    `tick()` is called between chunks of them."""
    if len(centroid) < 8 or area.sum() <= 0:
        return None, None
    w = area / area.sum()
    centre, _, axes = principal_axes(centroid, w, tick)
    # Unshrunk nodes split at the middle: built 1.3x faster, the same answers (as for the
    # rig's mirror plane, where far lookups got 3-5x faster).
    tree = quietly(tick, cKDTree, centroid, balanced_tree=False, compact_nodes=False)
    query = functools.partial(nearest_in_chunks, tree, workers=workers, tick=tick)
    planes = [np.r_[normal, normal @ centre] for normal in axes.T]

    # Looking up mirror images that lie far from the surface is slow (0.7-1.1 s a plane on
    # the 99k-face feline, two thirds of the whole run), so a sample of the faces ranks the
    # planes first. Only planes within SAMPLE_MARGIN of the best sampled mean gap are looked
    # up in full (a mirror plane's gap is about the spacing, the others' many times it),
    # and none is when each of those fails the test on the sample by SAMPLE_MARGIN.
    # The spacing of the sample first: an asymmetric mesh stops here, before every face's
    # (1.1M faces: 2 s) is looked up.
    sample = np.arange(0, len(centroid), max(1, len(centroid) // SAMPLE_FACES))
    sample_spacing = _spacing(query, centroid[sample])
    sampled = [_mirror_gap(query, centroid[sample], w[sample], sample_spacing, plane)
               for plane in planes]
    best_mean = min(mean for mean, _ in sampled)
    near = [i for i, (mean, _) in enumerate(sampled) if mean <= SAMPLE_MARGIN * best_mean]
    if all(sampled[i][1] > SAMPLE_MARGIN * tolerance for i in near):
        return None, None
    spacing = _spacing(query, centroid)

    # In full, each face's mirror image is first looked up only within the tolerance (a
    # bounded query is fast however far the image lies), which decides the test; the
    # least mean gap over all faces is then made exact on the planes that pass, and on
    # another only if an approximate lookup (at most twice the true gap) says it could
    # still be less: the plane and the mirror map are those of looking every face up.
    images = {i: by_slices(tick, len(centroid),
                           lambda rows, i=i: reflect(centroid[rows], planes[i])) for i in near}
    gaps, nearest, far = {}, {}, {}
    for i in near:
        gaps[i], nearest[i], far[i] = _mirror_gaps(query, images[i], tolerance * spacing)
    passes = {i: _passes(gaps[i] / spacing, w, tolerance) for i in near}
    if not any(passes.values()):
        return None, None
    for i in near:
        if passes[i]:
            _exact(query, images[i], gaps[i], nearest[i], far[i])
    least = min(w @ gaps[i] for i in near if passes[i])
    mean = {}
    for i in near:
        if far[i].any():
            approx, _ = query(images[i][far[i]], eps=1.0)
            lower = w[~far[i]] @ gaps[i][~far[i]] + 0.5 * (w[far[i]] @ approx)
            if lower > least * (1 + 1e-9):
                mean[i] = np.inf
                continue
            _exact(query, images[i], gaps[i], nearest[i], far[i])
        mean[i] = w @ gaps[i]
    best = min(near, key=lambda i: mean[i])
    if not passes[best]:
        return None, None
    return planes[best], nearest[best]


def _spacing(query, points):
    """Each point's distance to the nearest other centroid (not below 1e-300)."""
    return np.maximum(query(points, k=2)[0][:, 1], 1e-300)


def _mirror_gap(query, points, weight, spacing, plane):
    """(weighted mean gap, area-weighted 95th percentile of gap / spacing) of the points'
    mirror images in plane."""
    gap, _ = query(reflect(points, plane))
    weight = weight / weight.sum()
    return weight @ gap, _p95(gap / spacing, weight)


def _p95(relative, weight):
    """The area-weighted 95th percentile of the relative gaps."""
    order = np.argsort(relative)
    return relative[order][min(np.searchsorted(np.cumsum(weight[order]), 0.95), len(order) - 1)]


def _passes(relative, weight, tolerance):
    """Whether 95 % of the area lies within `tolerance` of its mirror image (relative gaps;
    inf where only known to be beyond the tolerance: the answer is the same)."""
    return bool(_p95(relative, weight) <= tolerance)


def _exact(query, points, gap, index, far):
    """Fill in the exact nearest neighbours of the `far` points (in place)."""
    if far.any():
        gap[far], index[far] = query(points[far])
        far[:] = False


def _mirror_gaps(query, points, within):
    """(gap, index, far): each point's distance to its nearest tree point and that point's
    index where the distance is at most `within` (per point); elsewhere (`far`) inf.
    A mirror image inside a body is about as far from much of the surface, so its exact
    query visits most of the tree (at 300k faces 24 s for three planes, at 1M minutes);
    the tolerance only needs the near ones."""
    gap = np.full(len(points), np.inf)
    index = np.zeros(len(points), np.int64)
    # One bounded query per doubling of the spacing (scipy takes one bound per query).
    group = np.floor(np.log2(within / within.min())).astype(np.int64)
    for g in np.unique(group).tolist():
        rows = np.flatnonzero(group == g)
        gap[rows], index[rows] = query(points[rows], distance_upper_bound=within[rows].max())
    return gap, index, ~np.isfinite(gap)


def symmetrise_parts(labels, area, mirror):
    """Labels where every part and its mirror image are cut alike.

    A part's twin is the part that lies at least half inside its mirror image (or it inside
    the twin's); itself when it lies across the plane. Of a pair,
    the larger side is kept and mirrored onto the other (one arm taken whole at the
    shoulder, the other only as the hand: both become the whole arm), unless the smaller
    is at least 1 - ALIKE of the larger: then both keep only what the other has too
    (their regions differ by where each spilled into the body: the larger side of hard
    creature 25 gave its twin 130 body faces); a part that lies
    across the plane (a head, a tail) gets the union with its own mirror image; a part
    whose mirror image is body (found on one side only) gets a mirrored twin as a new
    part. Only body faces and the pair's own faces change hands, and a pair already cut
    alike (intersection over union of one side and the other's mirror image at least
    1 - ALIKE) is left as it is: the mirror image taken face by face has a ragged border
    (a cup whose two halves matched lost its handle once its border was redrawn that way).
    """
    k = int(labels.max())
    if k == 0:
        return labels
    shared = np.zeros((k + 1, k + 1))
    np.add.at(shared, (labels, labels[mirror]), area)
    part_area = np.bincount(labels, weights=area, minlength=k + 1)
    new = labels.copy()
    done = np.zeros(k + 1, bool)
    done[0] = True
    next_label = k + 1
    for a in np.argsort(-part_area[1:], kind="stable") + 1:
        if done[a]:
            continue
        # its twin: the part that lies mostly inside its mirror image, or it inside the twin's
        overlap = shared[a, 1:] / np.maximum(np.minimum(part_area[a], part_area[1:]), 1e-300)
        b = a if overlap[a - 1] >= 0.5 else int(np.argmax(overlap)) + 1
        if overlap[b - 1] < 0.5:
            b = 0
        image = labels[mirror] == a  # faces whose mirror image is in part a
        done[a] = True
        if b == a:
            if area[image & (labels != a)].sum() > ALIKE * part_area[a]:
                new[image & (new == 0)] = a
        elif b == 0 or done[b]:
            new[image & (new == 0)] = next_label
            next_label += 1
        else:
            done[b] = True
            inter = area[image & (labels == b)].sum()
            union = part_area[b] + area[image].sum() - inter
            if inter < (1.0 - ALIKE) * union:
                if part_area[b] >= (1.0 - ALIKE) * part_area[a]:
                    # Two sides as large as each other differ by where each spilled into
                    # the body: both keep only what the other has too.
                    common = (new == b) & image
                    new[(new == a) & ~(labels[mirror] == b)] = 0
                    new[(new == b) & ~common] = 0
                else:
                    new[(new == b) & ~image] = 0
                    new[image & ((new == 0) | (new == b))] = b
    return new
