"""Why a short two-segment limb of an articulated creature is not cut at its elbow.

    python -m bench.short_limb_probe CREATURE [--depth 4]

For the smallest node of the tree (bench/articulated.py's creature, at `depth`) that
held the bulk of two true segments of one limb when it was refined (and its children,
if any): the true turn between the
segments (joint to joint, joint to tip) and their lengths in the tip segment's radii; the
node's profile from its border (per bin: the ring's perimeter over the median ring's, the
share of the first segment's faces); the corners `_corners` finds and what
`joint_candidates` makes of them; the centre line of the rings from the node's tip (the
face farthest from its border) and the turn between its pieces on each side of every bin;
and a two-line fit of the node's faces (each side of a ring, from the tip and from the
border: the split leaving the least area-weighted squared distance from each side's
principal axis, and the angle between those axes). A probe (docs/part-tree.md, session
10), not part of the core: it wraps `part_tree._refine` to see the nodes as refined.
"""

import argparse

import numpy as np

from bench.articulated import articulated_creature
from pcaseg_addon.core import decompose
from pcaseg_addon.core import limb_profile as lp
from pcaseg_addon.core import part_tree as pt


def _axis(points):
    mu = points.mean(0)
    v = np.linalg.svd(points - mu, full_matrices=False)[2][0]
    return v if v @ (points[-1] - points[0]) >= 0 else -v


def _two_lines(x, area, dist, radius):
    """(split distance, residual share of one line's, degrees between the axes, near side mask)
    of the best split of the faces at a ring of `dist`."""
    def fit(m):
        w = area[m]
        mu = w @ x[m] / w.sum()
        y = x[m] - mu
        axis = np.linalg.eigh((y * w[:, None]).T @ y)[1][:, 2]
        y = y - np.outer(y @ axis, axis)
        return axis, float(w @ (y * y).sum(1))
    _, whole = fit(np.ones(len(x), bool))
    best = None
    for s in np.arange(0.5, dist.max() / radius - 0.5, 0.25):
        near = dist < s * radius
        if near.sum() < 10 or (~near).sum() < 10:
            continue
        (u, a), (v, b) = fit(near), fit(~near)
        if best is None or a + b < best[1]:
            best = (s, a + b, float(np.degrees(np.arccos(min(1.0, abs(u @ v))))), near)
    return best[0], best[1] / whole, best[2], best[3]


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m bench.short_limb_probe")
    parser.add_argument("creature", type=int)
    parser.add_argument("--depth", type=int, default=4)
    args = parser.parse_args(argv)
    c = articulated_creature(args.creature)
    truth = c.leaf_labels
    seen = []
    refine = pt._refine

    def recording(surface, leaves, node, salient_parts, not_border, *rest):
        out = refine(surface, leaves, node, salient_parts, not_border, *rest)
        seen.append((surface, leaves == node, not_border, out))
        return out

    pt._refine = recording
    try:
        decompose(c.vertices, c.faces, depth=args.depth)
    finally:
        pt._refine = refine
    found = []
    for surface, own, not_border, children in seen:
        inner = [leaf for leaf in range(1, len(c.leaf_parent)) if c.leaf_parent[leaf] > 0
                 and own[truth == leaf].mean() > 0.5 and own[truth == c.leaf_parent[leaf]].mean() > 0.5]
        if inner:
            found.append((int(own.sum()), inner[0], surface, own, not_border, children))
    if not found:
        print("no node holds two segments of a limb")
        return
    # The smallest such node: the one nearest the two segments alone.
    _, second, surface, own, not_border, children = min(found, key=lambda row: row[0])
    first = int(c.leaf_parent[second])
    x_all = c.vertices[c.faces].mean(1)
    tip_faces = x_all[truth == second]
    j1, j2 = c.joints[first], c.joints[second]
    tip_point = tip_faces[np.argmax(np.linalg.norm(tip_faces - j2, axis=1))]
    along = (tip_point - j2) / np.linalg.norm(tip_point - j2)
    rel = tip_faces - j2
    true_radius = float(np.median(np.linalg.norm(rel - np.outer(rel @ along, along), axis=1)))
    u, v = j2 - j1, tip_point - j2
    print(f"creature {args.creature}: leaves {first} and {second}; true turn "
          f"{np.degrees(np.arccos(u @ v / np.linalg.norm(u) / np.linalg.norm(v))):.0f} degrees, "
          f"segments {np.linalg.norm(u) / true_radius:.2f} (joint to joint) and "
          f"{np.linalg.norm(v) / true_radius:.2f} (joint to tip) radii")

    idx = np.flatnonzero(own)
    sub = surface.restrict(idx)
    border = surface.border(own, not_border)[idx]
    tr = truth[idx]
    x, area = surface.centroid[idx], surface.area[idx]
    prof = lp._profile(surface, sub, idx, border)
    r, w = prof.radius, prof.width
    med = float(np.median(r))
    n = len(r)
    t = (np.arange(n) + 0.5) * w
    print(f"node: {len(idx)} faces ({', '.join(f'{(tr == k).sum()} of leaf {k}' for k in np.unique(tr))}), "
          f"median radius {med / surface.scale:.3f} of the mesh's size, {n * w / med:.2f} radii long")
    b = np.minimum((prof.distance / w).astype(np.int64), n - 1)
    print("from the border: bin, radii out, perimeter / median ring's, share of the first segment")
    for j in range(n):
        m = b == j
        share = (tr[m] == first).mean() if m.any() else float("nan")
        print(f"  {j:3d} {t[j] / med:5.2f} {prof.perimeter[j] / (2 * np.pi * med):5.2f} {share:5.2f}")
    lo, hi = lp._corner_span(prof.perimeter, r, w, t, n * w)
    reach = np.maximum(1, np.round(lp.BEND_REACH * r / w)).astype(np.int64)
    chord = prof.centre[hi] - prof.centre[lo]
    off = prof.centre[lo:hi + 1] - prof.centre[lo]
    off = off - np.outer(off @ chord / (chord @ chord), chord)
    print(f"corner span bins {lo}-{hi}, tolerance "
          f"{lp._corner_tolerance(lo, r, n * w) / med:.3f} radius, the centre line at most "
          f"{np.linalg.norm(off, axis=1).max() / med:.3f} radius off its chord; corners "
          f"{lp._corners(prof.centre, prof.perimeter, r, w, t, n * w, reach)}; joints "
          f"{lp.joint_candidates(prof)}")

    d_rim = surface.dijkstra(sub, indices=np.flatnonzero(border), min_only=True)
    tip = int(np.argmax(np.where(np.isfinite(d_rim), d_rim, -1.0)))
    from_tip = surface.dijkstra(sub, indices=tip)
    step = lp.BIN_RADII * med
    bins = int(np.ceil(from_tip.max() / step))
    k = np.minimum((from_tip / step).astype(np.int64), bins - 1)
    bin_area = np.bincount(k, area, bins)
    sigma = max(1.0, lp.SMOOTHING_RADII / lp.BIN_RADII)
    weight = lp._smooth(bin_area, sigma)
    centre = np.stack([lp._smooth(np.bincount(k, area * x[:, j], bins), sigma) for j in range(3)], 1) \
        / np.maximum(weight, 1e-300)[:, None]
    half = max(2, int(round(1.0 / lp.BIN_RADII)))  # a radius each side
    rim = from_tip[border].min() / med
    print(f"from the tip (rings {lp.BIN_RADII} radius apart, the rim from {rim:.2f} radii): "
          "bin, radii, share of the first segment, turn between the centre line's pieces "
          "a radius each side (degrees)")
    for j in range(bins):
        m = k == j
        share = (tr[m] == first).mean() if m.any() else float("nan")
        turn = float("nan")
        if half <= j < bins - half:
            turn = np.degrees(np.arccos(np.clip(_axis(centre[j - half:j + 1]) @ _axis(centre[j:j + half + 1]), -1, 1)))
        print(f"  {j:3d} {(j + 0.5) * lp.BIN_RADII:5.2f} {share:5.2f} {turn:5.1f}")
    normals = lp._face_normals(surface, idx)
    for lab in (first, second):
        axis, spread = lp._tube_axis(normals[tr == lab], area[tr == lab])
        true_axis = u if lab == first else v
        print(f"leaf {lab}'s axis by its normals {np.degrees(np.arccos(min(1.0, abs(axis @ true_axis) / np.linalg.norm(true_axis)))):.0f} "
              f"degrees from the generator's, spread {spread:.2f}")
    near = from_tip < 0.5 * from_tip.max()
    (a, sa), (b2, sb) = (lp._tube_axis(normals[m], area[m]) for m in (~near, near))
    print(f"pieces each side of the ring halfway from the tip (_bent_stub): spreads {sa:.2f} "
          f"(base) and {sb:.2f} (tip), axes {np.degrees(np.arccos(min(1.0, abs(a @ b2)))):.0f} degrees apart")
    for mask, kind in children:
        got = mask[idx]
        print(f"child ({kind}): {got.sum()} faces ({', '.join(f'{(tr[got] == k).sum()} of leaf {k}' for k in np.unique(tr[got]))})")
    for name, dist in (("tip", from_tip), ("border", prof.distance)):
        s, share, angle, near = _two_lines(x, area, dist, med)
        print(f"two lines from the {name}: split {s:.2f} radii out, residual {share:.2f} of one "
              f"line's, axes {angle:.0f} degrees apart; leaf {second}'s faces near / beyond "
              f"{(tr[near] == second).sum()} / {(tr[~near] == second).sum()}")


if __name__ == "__main__":
    main()
