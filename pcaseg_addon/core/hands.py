"""Hands and fingers in the part tree (part_tree.py).

- **Hands** (depth >= 2, after the tree is grown): below a node with fingers (children
  of kind finger or sub-part), the palm is cut off the forearm where the rings from the
  fingers' roots have narrowed into the arm (PALM_WIDENING, PALM_CUT); a finger level 1
  left in the palm (MISSED_FINGER_*) and a second finger in a finger's part become finger
  nodes of their own.
"""

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph

from .cores import by_slices, quietly
from .limb_profile import MIN_NODE_FACES, _all_but_largest, _smooth, _split_body
from .tree_surface import _Surface, _components, _joint, _tidy, in_subtree

# Hands (at depth >= 2): level-1 parts are the fingers of one hand when at least
# HAND_MIN_FINGERS of them (a hand's 3-5, of which level 1 finds as few as two on some
# creatures; two ears on a head on a neck would be grouped alike: head and neck one part,
# the ears below; 3 against 2: creatures' leaf RI 0.060 against 0.042, PSB the same) have the rings
# where they leave the body within FINGER_SPACING ring radii of the next one (fingers of a
# palm: 2.5-8 on the generator's, whose palms are up to twice as wide as the fingers
# need; limbs of a body: 3.3 at the closest the generator makes, mostly 5-20), whose radii
# are within FINGER_RADII_RATIO of each other, and which point within FINGER_SPREAD
# degrees of their mean direction ... (10, not 8: where level 1 left a middle finger in
# the palm, its neighbours are two spacings apart, 8.1 radii on creature 12; limbs closer
# than that are told from fingers by the arm below them, not by their spacing.
# Measured with ARM_MIN_RADII 2: articulated leaf count right on 15 of 30 against 14, PSB
# leaves unchanged, nothing grouped there.)
HAND_MIN_FINGERS = 2
FINGER_SPACING = 10.0
FINGER_SPREAD = 60.0
FINGER_RADII_RATIO = 2.0
# ... and the body around them is an arm: the rings of equal geodesic distance from the
# fingers' roots stay a tube (past the palm, at least ARM_MIN_RADII of its thinnest radius
# long) until they widen by ARM_WIDENING into the body's (a shoulder: 2-6 times an arm's
# perimeter; an elbow's or a palm's bulge after a wrist: under 1.6). The arm is cut where
# its rings start to rise into the shoulder: back from that widening, the last ring that
# is within ARM_WIDENING_START of the thinnest over the ARM_RISE_RADII before it or grows
# by at most ARM_RISE_SLOPE of radius per length along the arm. (The width alone cut
# upper arms that are cones, thickening towards the shoulder at 0.13-0.2 from the elbow
# on, in their middle: creature 3's 5 bins into 23, 15's two; the shoulder's fillet
# rises at 0.2-0.3 at the true joint and steeper beyond. The slope alone cuts the other
# arms 2-5 bins earlier, 12 and 6 a leaf each.) And the arm is at most ARM_MAX_SHARE of
# the body's area. The arm is measured from past the palm's
# first rings to where the rise into the shoulder starts, so it reads short: a stubby
# two-bone arm (creature 24's: upper arm and forearm 1.6 radii each) reads 2.5 radii, a
# forearm alone is 3-4. (3 before: the hands of 12 and 24 were not grouped, their arms
# stayed in the body; with 2, 24 gets every leaf, leaf RI 0.011 against 0.104, and 12
# 11 of 16; PSB leaves unchanged at depth 2 and 4.)
ARM_WIDENING = 1.0
ARM_WIDENING_START = 0.2
ARM_RISE_SLOPE = 0.2
ARM_MIN_RADII = 2.0
ARM_MAX_SHARE = 0.4
ARM_RISE_RADII = 2.0
# The arm's profile is binned at ARM_BIN_RADII of a finger's radius and smoothed over
# ARM_SMOOTHING_RADII of it, out to ARM_MAX_BINS bins.
ARM_BIN_RADII = 0.25
ARM_SMOOTHING_RADII = 1.0
ARM_MAX_BINS = 600
# A hand's palm (after the tree is grown, below the node that a hand's fingers leave): the
# rings of equal geodesic distance from the fingers' roots are at least PALM_WIDENING wider
# than the arm's thinnest ring before they reach the node's border (the generator's
# palms: 1.3-1.7 times the wrist), and narrow into the arm; the palm is cut where they
# have come down to PALM_CUT of the way from the arm's ring to the widest ring at the
# roots (the generator's true wrists: 0.27-0.4 of the way, the rings narrow smoothly
# through them), if the arm beyond is at least PALM_MIN_ARM_RADII of its radius long (else
# the node is the palm already). No PSB model has such a node (PSB leaves unchanged).
PALM_WIDENING = 0.25
PALM_CUT = 0.35
PALM_MIN_ARM_RADII = 1.0
# A finger level 1 left in the palm: a piece of the palm beyond the found fingers' roots
# (seen from the wrist) by MISSED_FINGER_BEYOND finger radii that reaches
# MISSED_FINGER_LENGTH radii beyond them, at least MISSED_FINGER_SHARE of the smallest
# found finger's area; it is cut where the found fingers' roots are (their median).
MISSED_FINGER_BEYOND = 1.0
MISSED_FINGER_LENGTH = 2.0
MISSED_FINGER_SHARE = 0.3
# Digits: at least DIGIT_COUNT level-1 parts that pass the hands' tests (spacing, radii,
# direction) but have no arm below them (a hand's five fingers on a PSB hand, whose palm
# and wrist are the body) are a hand's fingers, and a finger bends at its knuckles without
# being cut there (the bend rule is off inside a digit): of the PSB Hand's 49 human
# segmentations 41 have the fingers whole, 3 cut them at every knuckle. Four alike parts
# are a body's limbs as often (the PSB Humans' arms and legs, the Armadillos', a chair's
# legs pass the hands' tests as four), never five (an ant's six legs and an octopus'
# tentacles pass as digits, thinner than MIN_JOINT_SCALE: they are not cut anyway). A
# grouped hand's fingers (kind finger) are not cut at a bend either (session 10: before
# `_palm` cut the palms off, a bend where a finger's part reached into the palm was the
# palm's edge, and as digits creature 24 lost two of its 15 leaves; since, it cut 24's
# two fingers, whole capsules, 22-25% along, one leaf too many each).
DIGIT_COUNT = 5
# A digit under DIGIT_SHORT of its hand's median digit area was cut short by level 1 (its
# base left in the palm: PSB 183's thumb, 0.43 of the median, 35% of its human segment);
# it is grown back to where its rings widen into the palm, as an arm is cut from the
# body (_arm: cut where the rise starts). The other PSB hands' shortest digits (their
# thumbs or little fingers) are 0.6-0.72 of their median.
DIGIT_SHORT = 0.5
# A piece of the body beyond a waist that carries level-1 parts at its far end is an arm
# whose hand level 1 did not group (creature 18: only its outer fingers found, four
# spacings apart): at least HAND_MIN_FINGERS parts touch it, each meets the body only on
# the piece (ARM_CARRIED_SHARE of its rim) beyond half its length from the waist. The
# piece and the parts become one level-1 part, the parts its fingers (found 28 of 18's 28
# joints, 21 before; leaves 35 of 34, 29 before). The PSB pieces carry none so: an ant's
# thorax carries legs from 0.2-0.3 of its length (82, 83), 84's head an antenna at its
# waist, a bearing's shaft one pin (341, 342): PSB unchanged.
ARM_CARRIED_SHARE = 0.9


def _hang_finger(surface, leaves, parent, level, finger, depth, fingers):
    """Move `finger` below the node of its part's subtree that it shares the longest
    border with (a hand's palm), or that node's nearest ancestor shallow enough."""
    own = leaves == finger
    inside = in_subtree(np.array(parent), parent[finger])[leaves] & ~fingers
    edges, _, other = surface.contact(own, inside)
    across, weight = leaves[other], surface.edge_length[edges]
    if not len(across):
        return
    node = int(np.argmax(np.bincount(across, weight)))
    while level[node] + 1 > depth:
        node = parent[node]
    parent[finger] = node
    level[finger] = level[node] + 1


def group_hands(labels, face_a, face_b, edge_mid, edge_length, centroid, area, tick=None,
                cores=None):
    """Level-1 `labels` with each hand's fingers joined to the arm they sit on, the
    fingers' face masks (nodes below the arm, for build_tree's `fingers`), the face
    masks of the level-1 parts that are a hand's fingers with no arm found below them
    (DIGIT_COUNT of them: build_tree's `digits`) and the body's pieces beyond its waists
    (build_tree's `pieces`; None when not measured). A piece that carries level-1 parts
    at its far end is an arm too (_arms_beyond_waists), those parts its fingers.

    Level 1 makes every finger of a hand a part of its own and leaves the arm in the body
    (the arm does not stick out of the body as far as the fingers stick out of it). At
    depth >= 2 the fingers of one hand (see HAND_MIN_FINGERS) are grouped and the arm is
    cut from the body where its rings widen into the body's (ARM_WIDENING): the arm
    becomes the level-1 part, its joints and fingers the nodes below it. `labels`
    unchanged (and no masks) when nothing is a hand; numbers may have gaps afterwards.
    tick and cores as for build_tree.
    """
    labels = np.asarray(labels, np.int64)
    k = int(labels.max()) if len(labels) else 0
    if k < HAND_MIN_FINGERS:
        return labels, [], [], None
    surface = _Surface(face_a, face_b, edge_mid, edge_length, centroid, area, tick, cores)
    tree_parent = np.zeros(k + 1, np.int64)
    tree_parent[0] = -1
    rings = [_joint(surface, labels, tree_parent, n, "part") for n in range(1, k + 1)]
    surface.tick()
    centre = np.array([j.centre for j in rings])
    radius = np.array([j.radius for j in rings])
    # A finger's direction: from its root's centre to its own (the root ring's normal tips
    # over where level 1 cut it aslant).
    count = np.maximum(np.bincount(labels, surface.area, k + 1), 1e-300)
    inner = np.stack([np.bincount(labels, surface.area * centroid[:, j], k + 1) for j in range(3)],
                     1)[1:] / count[1:, None]
    normal = inner - centre
    normal /= np.maximum(np.linalg.norm(normal, axis=1), 1e-300)[:, None]
    gap = np.linalg.norm(centre[:, None] - centre[None], axis=2)
    small, large = np.minimum(radius[:, None], radius[None]), np.maximum(radius[:, None], radius[None])
    near = (gap <= FINGER_SPACING * small) & (large <= FINGER_RADII_RATIO * small) & (small > 0)
    np.fill_diagonal(near, False)
    _, hand = csgraph.connected_components(sp.csr_matrix(near), directed=False)
    out = labels.copy()
    body = labels == 0
    masks, digits = [], []
    for h in range(int(hand.max()) + 1):
        members = np.flatnonzero(hand == h)
        if len(members) < HAND_MIN_FINGERS:
            continue
        mean = normal[members].sum(0)
        if np.linalg.norm(mean) <= 0:
            continue
        mean /= np.linalg.norm(mean)
        members = members[normal[members] @ mean >= np.cos(np.radians(FINGER_SPREAD))]
        if len(members) < HAND_MIN_FINGERS:
            continue
        parts = members + 1
        surface.tick()
        arm = _arm(surface, labels, body, parts, centre[members], float(np.median(radius[members])))
        surface.tick()
        if arm is None:
            if len(parts) >= DIGIT_COUNT:
                digits += [labels == p for p in parts]
                for p, stump in _short_digits(surface, labels, body, parts, centre[members],
                                              radius[members]):
                    out[stump] = p
                    body &= ~stump
                    digits[-len(parts) + list(parts).index(p)] |= stump
            continue
        k += 1
        masks += [labels == p for p in parts]
        out[arm | np.isin(labels, parts)] = k
        body &= ~arm
    surface.tick()
    out, carried, pieces = _arms_beyond_waists(surface, out)
    # A digit an arm carries is a finger of that arm, no level-1 part.
    digits = [d for d in digits if not any((d & c).any() for c in carried)]
    return out, masks + carried, digits, pieces


def _arms_beyond_waists(surface, labels):
    """(labels, finger masks, body pieces): each piece of the body beyond a waist that is
    an arm (_carried) joined with the level-1 parts at its far end into one level-1 part,
    those parts' face masks (build_tree's `fingers`), and the masks of the other pieces
    (build_tree's `pieces`: the body's waists, measured once). Numbers may have gaps
    afterwards."""
    pieces = _split_body(surface, labels, labels)
    if not pieces or labels.max() < 1:
        return labels, [], pieces
    out, fingers, rest = labels.copy(), [], []
    body_area = float(surface.area[labels == 0].sum())
    k = int(labels.max())
    for piece in pieces:
        parts = _carried(surface, labels, piece)
        if not parts or surface.area[piece].sum() > ARM_MAX_SHARE * body_area:
            rest.append(piece)
            continue
        k += 1
        fingers += [labels == p for p in parts]
        out[piece | np.isin(labels, parts)] = k
    return out, fingers, rest


def _carried(surface, labels, piece):
    """The level-1 parts that a piece of the body beyond a waist carries at its far end
    when it is an arm whose hand was not grouped: at least HAND_MIN_FINGERS parts touch
    it, each meets the body only there (ARM_CARRIED_SHARE of its rim) with its root
    beyond half the piece's length from the waist. Else [] (an ant's thorax carries its
    legs along it, a bearing's shaft one pin)."""
    idx = np.flatnonzero(piece)
    if len(idx) < MIN_NODE_FACES:
        return []
    edges, own, other = surface.contact(piece, labels > 0)
    which = labels[other]
    if len(np.unique(which)) < HAND_MIN_FINGERS:
        return []
    sub = surface.restrict(idx)
    waist = surface.border(piece, labels > 0)[idx]
    if not waist.any():
        return []
    d = surface.dijkstra(sub, directed=True, indices=np.flatnonzero(waist), min_only=True)
    d = np.where(np.isfinite(d), d, 0.0)
    length = float(d.max())
    pos = np.full(len(labels), -1, np.int64)
    pos[idx] = np.arange(len(idx))
    ring = surface.edge_length[edges]
    parts = [int(p) for p in np.unique(which)]
    for p in parts:
        mine = which == p
        rim = float(surface.edge_length[surface.contact(labels == p, labels == 0)[0]].sum())
        if rim <= 0 or ring[mine].sum() < ARM_CARRIED_SHARE * rim \
                or np.average(d[pos[own[mine]]], weights=ring[mine]) < 0.5 * length:
            return []
    return parts


def _short_digits(surface, labels, body, parts, roots, radii):
    """(part, mask of the body's faces that are its base) of each digit of `parts` cut
    short by level 1 (under DIGIT_SHORT of the digits' median area: its base is in the
    palm): the base reaches from its root to where its rings widen into the palm, as a
    hand's arm does into the body (_arm)."""
    area = np.array([surface.area[labels == p].sum() for p in parts])
    out = []
    for j in np.flatnonzero(area < DIGIT_SHORT * np.median(area)):
        stump = _arm(surface, labels, body, parts[j:j + 1], roots[j:j + 1], float(radii[j]))
        if stump is not None:
            out.append((int(parts[j]), stump))
    return out


def _arm(surface, labels, body, parts, roots, finger_radius):
    """(m,) mask of the body's faces that are the arm below the fingers `parts` (whose
    roots' centres are `roots`), or None when the body there is no arm."""
    fingers = np.isin(labels, parts)
    fa, fb = surface.face_a, surface.face_b
    finger_a, finger_b = surface.across(fingers)
    body_a, body_b = surface.across(body)
    source = np.zeros(len(labels), bool)
    source[fb[finger_a & body_b]] = True
    source[fa[finger_b & body_a]] = True
    del finger_a, finger_b, body_a, body_b
    surface.tick()
    idx = np.flatnonzero(body)
    if not source.any() or finger_radius <= 0:
        return None
    pos = np.full(len(labels), -1, np.int64)
    pos[idx] = np.arange(len(idx))
    surface.tick()
    sub = surface.restrict(idx)
    width = ARM_BIN_RADII * finger_radius
    n_bins = ARM_MAX_BINS
    d, near, perimeter, line = _rings_from(surface, sub, idx, pos[source], width)
    x = surface.gather(surface.centroid, idx)
    # Past the palm's first rings (where those round each finger's root have merged).
    spread = float(np.linalg.norm(roots - roots.mean(0), axis=1).max())
    start = min(n_bins - 1, int(np.ceil(spread / width)))
    thinnest = np.minimum.accumulate(np.maximum(perimeter[start:], 1e-300))
    wide = perimeter[start:] >= (1.0 + ARM_WIDENING) * thinnest
    # Wide for an arm's radius on end (not the bulge of an elbow's outer side).
    run = max(1, int(round(thinnest[-1] / (2 * np.pi) / width)))
    hits = np.flatnonzero(np.convolve(wide, np.ones(run), "valid") >= run)
    if not len(hits):
        return None
    i = int(hits[0])
    # Where the rise into the body starts: a ring is in it when it is ARM_WIDENING_START
    # over the thinnest of the ARM_RISE_RADII before it and grows by more than
    # ARM_RISE_SLOPE per length along the arm; the cut is at the last ring that is not.
    span = max(1, int(round(ARM_RISE_RADII * thinnest[i] / (2 * np.pi) / width)))
    p = np.maximum(perimeter[start:start + i + 1], 1e-300)
    floor = np.array([p[max(0, j - span):j + 1].min() for j in range(i + 1)])
    slope = np.gradient(np.maximum(perimeter, 1e-300))[start:start + i + 1] / (2 * np.pi * width)
    low = np.flatnonzero((p <= (1.0 + ARM_WIDENING_START) * floor) | (slope <= ARM_RISE_SLOPE))
    c = start + int(low[-1])
    arm_radius = float(thinnest[c - start]) / (2 * np.pi)
    if (c + 0.5) * width - spread < ARM_MIN_RADII * arm_radius:
        return None
    arm = _before_ring(surface, d, near, x, line, c, width, arm_radius)
    if arm is None:
        return None
    # The piece at the fingers, with whatever it cuts off from the rest of the body.
    comp = _components(sub, arm, surface.tick, surface.cores)
    surface.tick()
    keep = arm & np.isin(comp, np.unique(comp[pos[source][arm[pos[source]]]]))
    rest = ~keep
    surface.tick()
    comp = _components(sub, rest, surface.tick, surface.cores)
    surface.tick()
    sizes = np.bincount(comp[rest], surface.area[idx][rest])
    keep |= rest & (comp != int(np.argmax(sizes)))
    surface.tick()
    body_area = surface.area[idx].sum()
    if not keep.any() or surface.area[idx][keep].sum() > ARM_MAX_SHARE * body_area:
        return None
    out = np.zeros(len(labels), bool)
    out[idx[keep]] = True
    return out


def _rings_from(surface, sub, idx, sources, width):
    """Rings of equal geodesic distance from the faces `sources` (positions in idx) over
    the faces idx (dual graph `sub`), binned `width` wide out to ARM_MAX_BINS bins and
    smoothed over ARM_SMOOTHING_RADII / ARM_BIN_RADII bins: (distance, reached, perimeter,
    centre line). Ticks between the steps over all of idx."""
    n_bins = ARM_MAX_BINS
    surface.tick()
    d = surface.dijkstra(sub, directed=True, indices=sources, min_only=True,
                         limit=n_bins * width)
    surface.tick()
    near = np.isfinite(d)
    b = by_slices(surface.tick, len(idx), lambda rows: np.minimum(
        (np.where(near[rows], d[rows], 0.0) / width).astype(np.int64), n_bins - 1))
    a = by_slices(surface.tick, len(idx), lambda rows: np.where(near[rows],
                                                                 surface.area[idx[rows]], 0.0))
    surface.tick()
    x = surface.gather(surface.centroid, idx)
    sigma = ARM_SMOOTHING_RADII / ARM_BIN_RADII
    bin_area = np.bincount(b, a, n_bins)
    perimeter = _smooth(bin_area / width, sigma)
    weight = np.maximum(_smooth(bin_area, sigma), 1e-300)
    surface.tick()
    line = []
    for j in range(3):
        line.append(_smooth(np.bincount(b, a * x[:, j], n_bins), sigma))
        surface.tick()
    line = np.stack(line, 1) / weight[:, None]
    return d, near, perimeter, line


def _before_ring(surface, d, near, x, line, c, width, radius):
    """Faces (reached) before the ring of bin c of _rings_from, cut within `radius` of
    it across the centre line (a ring of equal distance copies the slant of the roots), or
    None."""
    level = (c + 0.5) * width
    reach = max(1, int(round(radius / width)))
    direction = line[min(len(line) - 1, c + reach)] - line[max(0, c - reach)]
    norm = np.linalg.norm(direction)
    if norm <= 0:
        return None
    direction /= norm
    band = by_slices(surface.tick, len(d), lambda rows: near[rows] & (np.abs(d[rows] - level)
                                                                       <= radius))
    surface.tick()
    # One product over the faces (a BLAS call: on a thread while the caller reports).
    toward = quietly(surface.tick, lambda: (x - line[c]) @ direction < 0)
    surface.tick()
    before = by_slices(surface.tick, len(d), lambda rows: near[rows] & np.where(
        band[rows], toward[rows], d[rows] < level))
    surface.tick()
    return before


def _split_palms(surface, leaves, parent, level, kinds, depth):
    """Cut each hand's palm off the arm it ends (a node of its own below the node it was
    in, the fingers below it as far as `depth` allows). A hand is a node's children of
    kind finger or sub-part, at least HAND_MIN_FINGERS; its palm is in the node their
    roots touch most. Edits leaves, parent, level and kinds in place."""
    fa, fb = surface.face_a, surface.face_b
    for x in range(len(parent)):
        fingers = [f for f in range(len(parent))
                   if parent[f] == x and kinds[f] in ("finger", "sub-part")]
        if len(fingers) < HAND_MIN_FINGERS:
            continue
        tree_parent = np.array(parent)
        finger_faces = np.zeros(len(leaves), bool)
        for f in fingers:
            finger_faces |= in_subtree(tree_parent, f)[leaves]
        inside = in_subtree(tree_parent, x)[leaves] & ~finger_faces
        edges, _, other = surface.contact(finger_faces, inside)
        if not len(edges):
            continue
        across, weight = leaves[other], surface.edge_length[edges]
        hand = int(np.argmax(np.bincount(across, weight)))
        childless = [f for f in fingers if f not in parent]
        palm = _palm(surface, leaves, hand, finger_faces) if level[hand] < depth else None
        holder = x  # the new fingers' parent: their siblings'
        if palm is not None:
            node = len(parent)
            leaves[palm] = node
            parent.append(hand)
            level.append(level[hand] + 1)
            kinds.append("palm")
            if level[node] + 1 <= depth:
                holder = node
                for f in childless:
                    parent[f] = node
                    level[f] = level[node] + 1
            hand = node
        if all(kinds[f] != "finger" for f in fingers):
            # Sub-parts only (level 1 found no fingers there): a head's ears, a teddy's
            # muzzle are no fingers (with these looks PSB Teddy 0.092, Vase 0.260 against
            # 0.089, 0.253).
            continue
        rims = [surface.edge_length[(leaves[fa] == f) != (leaves[fb] == f)].sum()
                for f in fingers]
        finger_radius = float(np.median(rims)) / (2 * np.pi)
        found = [mask for f in childless
                 for mask in _fingers_in_one(surface, leaves, f, finger_faces, finger_radius)]
        for mask in found + _missed_fingers(surface, leaves, hand, finger_faces):
            leaves[mask] = len(parent)
            parent.append(holder)
            level.append(level[holder] + 1)
            kinds.append("finger")


def _fingers_in_one(surface, leaves, node, fingers, radius):
    """Face masks of the fingers beyond the first one in the finger `node` (level 1 made
    two fingers one part): the rings from its root split into pieces that each reach
    MISSED_FINGER_LENGTH finger radii (`radius`: the hand's median) further, each at
    least MISSED_FINGER_SHARE of the smallest finger; the node keeps its root and its
    largest piece."""
    own = leaves == node
    idx = np.flatnonzero(own)
    if len(idx) < MIN_NODE_FACES:
        return []
    border = surface.border(own)[idx]
    if not border.any() or radius <= 0:
        return []
    sub = surface.restrict(idx)
    d = surface.dijkstra(sub, directed=True, indices=np.flatnonzero(border), min_only=True)
    d = np.where(np.isfinite(d), d, 0.0)
    area = surface.area[idx]
    finger_area = np.bincount(leaves[fingers], surface.area[fingers])
    smallest = float(finger_area[finger_area > 0].min())
    for level in np.arange(radius, d.max() - MISSED_FINGER_LENGTH * radius, 0.5 * radius):
        beyond = d > level
        comp = _components(sub, beyond)
        pieces = [beyond & (comp == k) for k in np.unique(comp[beyond])]
        pieces = [q for q in pieces if area[q].sum() >= MISSED_FINGER_SHARE * smallest
                  and d[q].max() >= level + MISSED_FINGER_LENGTH * radius]
        if len(pieces) < 2:
            continue
        return _all_but_largest(pieces, area, idx, len(leaves))
    return []


def _missed_fingers(surface, leaves, node, fingers):
    """Face masks of the fingers level 1 left in the palm `node` (a middle finger between
    two found ones, its part merged into the palm): pieces of the node that stick out past
    the found fingers' roots, seen from the node's border (the wrist)."""
    own = leaves == node
    idx = np.flatnonzero(own)
    if len(idx) < MIN_NODE_FACES:
        return []
    edges, root_face, other = surface.contact(own, fingers)
    if not len(edges):
        return []
    which = leaves[other]
    border = surface.border(own, fingers)[idx]
    if not border.any():
        return []
    sub = surface.restrict(idx)
    d = surface.dijkstra(sub, directed=True, indices=np.flatnonzero(border), min_only=True)
    d = np.where(np.isfinite(d), d, -1.0)
    pos = np.full(len(leaves), -1, np.int64)
    pos[idx] = np.arange(len(idx))
    root_face = pos[root_face]
    _, finger = np.unique(which, return_inverse=True)
    ring = surface.edge_length[edges]
    finger_radius = float(np.median(np.bincount(finger, ring))) / (2 * np.pi)
    root_level = np.bincount(finger, d[root_face]) / np.bincount(finger)
    beyond = d > root_level.max() + MISSED_FINGER_BEYOND * finger_radius
    if not beyond.any():
        return []
    comp = _components(sub, beyond)
    area = surface.area[idx]
    finger_area = np.bincount(leaves[fingers], surface.area[fingers])
    smallest = float(finger_area[finger_area > 0].min())
    base = _components(sub, d > float(np.median(root_level)))
    out = []
    for k in np.unique(comp[beyond]):
        piece = beyond & (comp == k)
        if d[piece].max() < root_level.max() + MISSED_FINGER_LENGTH * finger_radius:
            continue
        grown = base == base[np.flatnonzero(piece)[0]]
        if area[grown].sum() < MISSED_FINGER_SHARE * smallest or \
                area[grown].sum() > 0.5 * area.sum():
            continue
        mask = np.zeros(len(leaves), bool)
        mask[idx[grown]] = True
        out.append(mask)
    return out


def _palm(surface, leaves, node, fingers):
    """(m,) mask of `node`'s faces that are a palm below the faces `fingers` (the arm
    keeps the rest), or None when the rings from the fingers' roots do not narrow into
    an arm."""
    own = leaves == node
    idx = np.flatnonzero(own)
    if len(idx) < MIN_NODE_FACES:
        return None
    edges, root_face, other = surface.contact(own, fingers)
    if not len(edges):
        return None
    which, ring, mid = leaves[other], surface.edge_length[edges], surface.edge_mid[edges]
    _, finger = np.unique(which, return_inverse=True)
    perimeters = np.bincount(finger, ring)
    finger_radius = float(np.median(perimeters)) / (2 * np.pi)
    roots = np.stack([np.bincount(finger, ring * mid[:, j]) for j in range(3)], 1) \
        / np.maximum(perimeters, 1e-300)[:, None]
    source = np.zeros(len(leaves), bool)
    source[root_face] = True
    pos = np.full(len(leaves), -1, np.int64)
    pos[idx] = np.arange(len(idx))
    sub = surface.restrict(idx)
    width = ARM_BIN_RADII * finger_radius
    if width <= 0:
        return None
    d, near, perimeter, line = _rings_from(surface, sub, idx, pos[source], width)
    border = surface.border(own, fingers)[idx]
    if not (border & near).any():
        return None
    far = float(d[near].max())
    spread = float(np.linalg.norm(roots - roots.mean(0), axis=1).max())
    start = int(np.ceil(spread / width))
    # Up to the first ring that reaches the node's border, less the smoothing's reach
    # (beyond, the rings are cut by the border's slant).
    reach = 2 * ARM_SMOOTHING_RADII * finger_radius
    first = float(d[border & near].min())
    end = min(len(perimeter), int((first - reach) / width))
    if end - start < 3:
        # A short node (a forearm whose palm's rings fill it): the smoothing's reach of
        # one radius only, where the border's slant weighs a sixth of a ring.
        end = min(len(perimeter), int((first - reach / 2) / width))
    if end - start < 3:
        # Shorter still (creature 24's first forearm, 0.7 of its radius long beyond its
        # elbow: the rings reach the border at bin 17.7, the fingers' spread ends at
        # 13.8): up to the border's first ring. The palm's rings narrow into the wrist
        # before it (6.65 to 3.93 of the thinnest; cut at bin 13, the true palm to 13.9).
        end = min(len(perimeter), int(first / width))
    if end - start < 3:
        return None
    p = perimeter[:end]
    thinnest = float(p[start:].min())
    widest = float(p[:start + 1].max())
    if widest < (1.0 + PALM_WIDENING) * thinnest:
        return None
    c = int(np.flatnonzero(p <= thinnest + PALM_CUT * (widest - thinnest))[0])
    arm_radius = thinnest / (2 * np.pi)
    if far - (c + 0.5) * width < PALM_MIN_ARM_RADII * arm_radius:
        return None
    palm = _before_ring(surface, d, near, surface.gather(surface.centroid, idx), line, c, width,
                        arm_radius)
    if palm is None:
        return None
    palm = _tidy(sub, palm, border, surface.tick, surface.cores)
    if palm is None:
        return None
    out = np.zeros(len(leaves), bool)
    out[idx[palm]] = True
    return out
