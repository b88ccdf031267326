"""The rings along a node of the part tree (part_tree.py) and the joints read from them.

- **Along its length** (a tube: an arm, a leg, a finger). Faces are binned by their
  geodesic distance t from the node's border (the ring where it meets its parent); each
  bin is a ring around the limb. A ring's perimeter is dA/dt (the bin's area over its
  width: exact for a geodesic distance) and its centre the bin's area-weighted centroid.
  A *narrowing* (wrist, ankle) is a perimeter minimum with the limb at least NARROWING
  wider on both sides; a *widening* (a neck's end under a head) is where a limb as thin as
  it has been since the border starts to widen by WIDENING; a *bend* (elbow, knee) is a
  corner of the centre line (of its Douglas-Peucker simplification, so that short upper
  arms and forearms are measured only along themselves) that turns by at least
  BEND_DEGREES, or whose straight pieces do where the corner is a kink (the pieces
  straight, STRAIGHT_DEGREES, or the corner holding KINK_SHARE of the centre line's
  turning; a steady curl, a tentacle's, is none). Only rings that are one loop count
  (not the fingers of a palm, not the two arms of a mug's handle). A straight tube
  LENGTH_RADII long up to its first narrowing is cut halfway first (a straight elbow or
  knee). The first joint from the border splits the node: the node keeps the part before
  it, a child takes the rest (so a limb is a chain, as bones are: upper arm -> forearm ->
  hand).

- **The body at its waists** (depth >= 2): where the body is a chain of tubes (an ant's
  head and thorax), the same profile from one end of its longest geodesic path splits it
  at every narrowing (BODY_TUBE_RATIO, BODY_NARROWING, BODY_MIN_SHARE); the body keeps its
  largest piece, the others are level-2 nodes below it (BODY_PIECE_LEVEL: level 1 is the
  paper's parts, `labels` unchanged), numbered after the level-1 parts. A piece that
  carries two or more level-1 parts at its far end is an arm instead (ARM_CARRIED_SHARE):
  a level-1 part with those parts as its fingers.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph

from .cores import by_slices, no_tick, quietly
from .tree_surface import _components, _tidy

# A ring is a narrowing when the limb's perimeter within JOINT_REACH radii on both sides
# exceeds the ring's by this share (wrists and ankles: 25-60%, PSB elbows and knees
# 10-20%, the noise of a 10k-face limb's profile about 5%).
NARROWING = 0.15
# A neck ends where the perimeter, after staying within WIDENING_START of its thinnest
# ring since the border, rises to WIDENING more within JOINT_REACH radii (a head's rings
# are 1.4-3 times its neck's: the articulated creatures' from 1.4, so 0.5 missed some;
# a forearm widens to an elbow by 10-20%; 0.35 against 0.5: creatures' leaf count right
# on 10 against 7, PSB leaves the same but Glasses 0.154 against 0.145).
WIDENING = 0.35
WIDENING_START = 0.1
# ... and stays that wide for WIDE_RADII neck radii (a head does; the bulge of the rings on
# the outside of a sharp bend, up to 60% on a tube bent round 1.2 radii, is shorter).
WIDE_RADII = 1.0
# A kink of the centre line by at least this angle is a joint (the generator's joints
# 30-60 degrees, measured 25-55 after the centre line's smoothing; bent elbows and knees
# of the PSB humans 40-80; a straight arm's elbow under 10).
BEND_DEGREES = 25.0
# A narrowing is the smallest ring within NARROWING_WINDOW radii on each side, and the
# limb is compared with it up to JOINT_REACH radii away (a foot widens over 2-4 ankle
# radii). The centre line's turn is measured over BEND_REACH radii on each side.
NARROWING_WINDOW = 1.0
JOINT_REACH = 4.0
BEND_REACH = 2.5
# The centre line's corners are those of its simplification to within CORNER_TOLERANCE
# radii; the turn at one is measured up to its neighbours, at least MIN_BEND_REACH radii.
CORNER_TOLERANCE = 0.25
# ... or SHORT_CORNER_SHARE of the node's length, if that is less, where the node's border
# is a clean cross-section (_corner_tolerance).
SHORT_CORNER_SHARE = 0.05
# A bend's straight pieces are fitted to the centre line from KINK_CLEARANCE radii away
# from its corner (where the rings round it off).
KINK_CLEARANCE = 1.0
MIN_BEND_REACH = 1.0
# Where a part meets its parent its rings may be no cross-sections of it: the level-1 cut
# lies on the fillet where the limb flares into the body, aslant where the limb leaves it
# aslant (measured on the articulated creatures: rings up to 60% wider than the limb's,
# their centres up to a radius off its axis, for up to 2 radii). The centre line's
# corners are searched from the first ring within a radius of the border that is a clean
# cross-section (within CROSS_SECTION_EXCESS of the thinnest over the next
# CROSS_SECTION_RADII: a short upper arm's elbow 1.5-2 radii from the border is a corner
# then), else from a radius from the border. (From the border or a radius in, nothing
# between: creature 7's border ring was 14% wider, its ring 0.4 radii in 9%, and its elbow
# 2 radii out had no room for a corner.) (From the first ring within 10% of the thinnest
# ahead, wherever it is: a tapering Fourleg leg started 9.7 radii in and lost its bends, leaves 0.2263
# against 0.2207 on PSB 382.) Alike, the rings within a radius of the border are no
# wider side of a narrowing (between the fillet and the bulge on the outside of a bend,
# rings 15-25% thinner than both made false wrists on creatures 13, 14 and 23).
CROSS_SECTION_EXCESS = 0.1
CROSS_SECTION_RADII = 2.0
# A bend is a joint when it is local: over half the reach the centre line turns at least
# this share of its turn over the whole reach. On a kink between straight pieces of 3-4
# radii the iso-distance rings spread the turn over a radius or two: 0.45-0.65 measured on
# the articulated creatures (with the fixed reach and 0.7, 59 of the 94 joints of those
# without hands were found; with the corners and 0.4, 77); a perfectly
# steady curl gives 0.5, so it is the corners' BEND_DEGREES that keeps a tentacle whole
# (the PSB Octopus leaves 0.051, level 1 0.050).
BEND_LOCALITY = 0.4
# Where the chords turn less than BEND_DEGREES (the rings round an elbow off over a radius,
# so the generator's 30 degrees read 22-25), the angle between the straight pieces fitted a
# radius clear of the corner (as _kink fits them) counts, if each piece is straight: its
# halves' chords turn by under STRAIGHT_DEGREES. A kink is a turn within a radius of the
# corner; a curling tentacle turns all along (the PSB Octopus': 25-35 degrees between
# pieces every 3-5 radii), so its pieces bend too. Measured: 3 -> articulated leaf count
# right on 13 of 30 (12 without; creature 1 right), PSB leaves as before but Ant 84 0.0206
# against 0.0194; 4 -> Octopus 121 and 122 cut once more each (Octopus leaves 0.062 against
# 0.059); 7 -> 13 of 30 too, more joints found (84 of 94 against 81) but Octopus cut more.
STRAIGHT_DEGREES = 3.0
# ... or where the corner holds KINK_SHARE of the whole centre line's turning (the angle
# between its directions TANGENT_RADII before and after each ring, summed from the first
# cross-section to a radius from the tip) within KINK_CLEARANCE radii of it: a limb turns
# at its one to three joints, a tentacle all along.
KINK_SHARE = 0.25
TANGENT_RADII = 0.5
# A tube at least this many radii long from its border to its first narrowing is cut
# halfway first (straight elbows and knees).
LENGTH_RADII = 8.0
# Both pieces of a split limb are at least this many ring radii long (a hand beyond its
# wrist is ~3, a finger's last phalanx ~2; a shorter piece is the limb's rounded tip).
MIN_SEGMENT_RADII = 1.5
# ... but what level 1 left of a head's neck in its part may be shorter: a level-1 part
# may be cut where it widens past a neck at least SHORT_NECK_RADII of its radius there
# long (a neck shorter than it is thick is a collar). Measured (a probe of the widenings
# this allows): articulated creature 12's head 1.28 radii past the border, 0's arm 1.45;
# on PSB the pieces it would cut are 0.91-0.998 radii long (Ant 82-84's waist before the
# abdomen, Bust 301's shoulders, Vase 364's foot), which the human segmentations do not
# cut (PSB leaves 0.1394 with them against 0.1389).
SHORT_NECK_RADII = 1.0
# ... and on a hand's arm (a level-1 part group_hands made of an arm and its fingers) a
# bend may leave a bone of SHORT_NECK_RADII before it too: that part's border is where
# the rings rise into the shoulder (`_arm`), on the upper arm, no fillet, and a bone as
# long as it is thick is a bone. Its centre line's corners are sought up to the first ring
# its fingers leave (`_hand_bin`; beyond, the rings over the palm and the fingers' stubs
# swing to the longest finger), with the finer tolerance of a short limb on that length
# (SHORT_CORNER_SHARE). Measured (session 10): creature 24's first arm (upper arm 1.2
# radii from the generator's shoulder, 0.9 of them in its part; forearm 0.7) had its one
# corner at the palm, 2.3 radii out (0.77 radius off the chord), and was cut through the
# palm; up to its fingers (2.7 radii) its elbow is a corner 1.005 radii out, 0.145 radius
# off the chord (tolerance 0.136), turning 26.4 degrees: cut there (joint error 0.30 ->
# 0.027 of the limb's length). No PSB model has a grouped hand.
# Profile bins are at least BIN_RADII of the part's mean radius wide, and the perimeter is
# smoothed over SMOOTHING_RADII (a Gaussian's sigma): what is left of a 10k-face limb's
# noise is 2-5%, of a regular tube's rows under 1%.
BIN_RADII = 0.2
SMOOTHING_RADII = 0.4
MAX_BINS = 240
# Rings of several loops (fingers beyond a palm, both sides of a handle) are no joints:
# the largest piece on each side of the ring must hold this share of that side's area.
SINGLE_LOOP_SHARE = 0.9
# A node of fewer faces is not refined: its rings are a handful of faces, too coarse to
# show a joint or a part of its own (the PSB limbs have 600-4,000 faces).
MIN_NODE_FACES = 100
# A limb thinner than MIN_JOINT_SCALE of the mesh's size (the radius of a sphere of its
# area; its median ring radius) is not split along its length: no joint is salient at
# that scale (it may still have sub-parts). Measured radii of the limbs split: PSB Ant
# legs 0.068-0.089, Octopus tentacles 0.01-0.07, Fourleg lower legs 0.05-0.08, Human
# arms 0.08-0.10 and legs 0.15-0.18, the articulated creatures' limbs 0.13-0.36. With it
# the PSB leaves score 0.164 against 0.166 (Ant 0.076 against 0.078, Glasses 0.103
# against 0.154, Octopus 0.059 against 0.054: its tentacles' tips become sub-parts).
MIN_JOINT_SCALE = 0.08
# ... unless it is a stubby limb, down to SHORT_LIMB_SCALE of the mesh's size and at most
# SHORT_LIMB_RADII of its radii long (from its border to its tip): a thin limb that long is
# a whip (an insect's leg 16-21 radii, a tentacle 21-30, a horse's lower leg 15-18 on the
# PSB), bending or narrowing along its length where nobody cuts it; a short one bends at
# an elbow (the articulated creatures' small limbs: 0.079-0.080 of the mesh's size, 6-11
# radii long). Measured on the 76 PSB models: no limb between the two scales at most 12
# radii long has a joint candidate (the nearest: Armadillo 283's 0.075 and 12.3 radii).
SHORT_LIMB_SCALE = 0.075
SHORT_LIMB_RADII = 12.0
# The body (at depth >= 2) is split only where it is a chain of tubes (an ant's head and
# thorax when level 1 made the abdomen a part): the length L of its longest geodesic path
# must be long for its area A, L^2 / A >= BODY_TUBE_RATIO (a sphere: 0.79; a cylinder of
# radius R: L / (2 pi R)), and a ring of equal geodesic distance from one end of that
# path must be narrower than the body on both sides by BODY_NARROWING (the limbs' joint
# finder and threshold). Measured L^2 / A: PSB Ant 82-84 2.18-2.35, Teddy 161 1.11,
# Human 1 1.47, Hand 181 1.45, the quad cube with four limbs of the Blender tests 1.13
# (with a ratio in ring radii instead, 4 of them, its 180-face body read 6-8 radii long
# and was split). On the PSB development models only Ant 82-84 are split (head from
# thorax; leaves 0.016, 0.079, 0.020 against 0.077, 0.120, 0.057); the PSB hands' palm
# and wrist have no ring even 10% narrower than both sides.
BODY_TUBE_RATIO = 1.8
BODY_NARROWING = 0.15
# A piece beyond a waist is a node only with this share of the body's area (the ants'
# head and thorax: 30-45%; a thin band of a body, traced from one point along itself,
# narrows and bends every few faces: slivers).
BODY_MIN_SHARE = 0.1
# Bends (the centre line's corners) are no body joints: with them a cup's and a table's body
# split and a hand's palm bends at the thumb (PSB development subset of 34: leaves 0.171
# against 0.154; Cup 0.420, Table 0.398, Hand 0.170 against 0.127, 0.128, 0.142).
BODY_KINDS = ("narrowing",)
# A stub limb is short (the creatures' two: 3.0 and 3.9 of their radii past the body) and
# its first segment mostly in the body's fillet, its seam aslant across its rings: the ring
# centres average the elbow's turn away (10's stub: 0.03 radius off its chord, 14 degrees
# between the tip's rings' pieces, against a true 49). Its segments' surfaces say it: a
# tube's normals are square to its axis, so the axis of a piece of tube is the direction
# its faces' normals least point along (the eigenvector of the least eigenvalue of their
# area-weighted n n^T; on the creatures' true segments within 4-8 degrees of the
# generator's axes, 1.5 radii long or more). A stub node no longer than STUB_BEND_RADII
# of its radii, with no joint along its rings, is bent at its elbow when the pieces on
# each side of the ring halfway from its tip are tubes (the least eigenvalue under
# TUBE_NORMAL_SPREAD of the middle one: a ball's 1, a cylinder's 0; 10's pieces 0.24 and
# 0.31) whose axes turn by BEND_DEGREES (10's 36). It is cut where the axes meet, across
# their bisector (as at a kink, _kink).
STUB_BEND_RADII = 5.0
TUBE_NORMAL_SPREAD = 0.5


def _jointed(profile, scale):
    """Whether the node is thick enough for a joint along its length to be salient
    (MIN_JOINT_SCALE, or SHORT_LIMB_SCALE for a stubby limb)."""
    radius = float(np.median(profile.radius))
    if radius >= MIN_JOINT_SCALE * scale:
        return True
    length = len(profile.radius) * profile.width
    return radius >= SHORT_LIMB_SCALE * scale and length <= SHORT_LIMB_RADII * radius


@dataclass
class _Profile:
    distance: np.ndarray  # (n,) from the border, per face of the node
    width: float  # of a bin
    perimeter: np.ndarray  # (B,) smoothed
    centre: np.ndarray  # (B, 3)
    radius: np.ndarray  # (B,)
    graph: sp.csr_matrix  # the node's dual graph
    area: np.ndarray  # (n,)
    tick: object = no_tick  # a sign of life between long steps
    hand: int = None  # on a hand's arm: the bin of the first ring its fingers leave

    def one_loop(self, i):
        """Whether the ring at bin i is one loop: the faces before it and the faces beyond
        it are each (SINGLE_LOOP_SHARE of their area) one connected piece. Beyond the
        palm the fingers are several pieces; a handle's two ends are two pieces before."""
        level = i * self.width
        for side in (self.distance < level, self.distance >= level):
            if not side.any():
                return False
            comp = _components(self.graph, side, self.tick)
            share = np.bincount(comp[side], self.area[side])
            self.tick()
            if share.max() < SINGLE_LOOP_SHARE * share.sum():
                return False
        return True


def _profile(surface, sub, idx, border):
    """Rings of equal geodesic distance from the border, binned."""
    d = surface.dijkstra(sub, directed=True, indices=np.flatnonzero(border), min_only=True)
    surface.tick()
    finite = np.isfinite(d)
    if not finite.any():
        return None
    d = np.where(finite, d, d[finite].max())
    length = float(d.max())
    surface.tick()
    typical_step = float(np.median(sub.data)) if sub.nnz else 0.0
    surface.tick()
    if length <= 0 or typical_step <= 0:
        return None
    area = surface.area[idx]
    x = surface.centroid[idx]
    # Bins a fraction of the limb's radius wide, whatever the triangles' size (smoothing
    # takes care of a coarse mesh's rows).
    spread = float(area.sum() / (2 * np.pi * length))  # the radius of a cylinder as big
    n_bins = int(np.clip(np.ceil(length / (BIN_RADII * spread)), 8, MAX_BINS))
    width = length / n_bins
    b = np.minimum((d / width).astype(np.int64), n_bins - 1)
    bin_area = np.bincount(b, area, n_bins)
    safe = np.where(bin_area > 0, bin_area, 1.0)
    centre = np.stack([np.bincount(b, area * x[:, j], n_bins) for j in range(3)], 1) / safe[:, None]
    surface.tick()
    off = by_slices(surface.tick, len(b),
                    lambda rows: np.linalg.norm(x[rows] - centre[b[rows]], axis=1))
    radius = np.bincount(b, area * off, n_bins) / safe
    surface.tick()
    # Near the tip the rings shrink to a point; joints are measured with radii no smaller
    # than half the typical one.
    radius = np.maximum(radius, 0.5 * float(np.median(radius)))
    sigma = max(1.0, SMOOTHING_RADII * float(np.median(radius)) / width)
    perimeter = _smooth(bin_area / width, sigma)
    # The centre line, smoothed alike (area-weighted, so that thin bins count less).
    weight = _smooth(bin_area, sigma)
    centre = np.stack([_smooth(bin_area * centre[:, j], sigma) for j in range(3)], 1) \
        / np.maximum(weight, 1e-300)[:, None]
    return _Profile(d, width, perimeter, centre, radius, sub, area, surface.tick)


def _smooth(values, sigma):
    """Gaussian smoothing of a 1-D profile, edges reflected."""
    half = int(np.ceil(3 * sigma))
    kernel = np.exp(-0.5 * (np.arange(-half, half + 1) / sigma) ** 2)
    kernel /= kernel.sum()
    padded = np.pad(values, half, mode="reflect") if len(values) > half else \
        np.pad(values, half, mode="edge")
    return np.convolve(padded, kernel, mode="valid")


def joint_candidates(profile, first=False, narrowing=NARROWING, bends=True, short_neck=False):
    """(bin, kind) of every joint of a profile (or only the first), nearest the border
    first; kind is 'narrowing', 'bend' (only with `bends`) or 'widening'. With
    `short_neck` (a level-1 part, cut from the body by level 1) a widening may leave a
    piece shorter than MIN_SEGMENT_RADII before it (SHORT_NECK_RADII): level 1 cuts a head's part somewhere
    on its neck, and what it leaves of the neck may be a radius long (creature 12: 1.2).
    Below a widening a node starts where its rings widen already, so no deeper node
    gets that (a head cut again in a band next to its neck: creatures 8, 16). On a hand's
    arm (`profile.hand` set) a bend may leave SHORT_NECK_RADII before it too, and corners
    are sought up to its fingers."""
    p, c, r, w = profile.perimeter, profile.centre, profile.radius, profile.width
    n = len(p)
    window = np.maximum(1, np.round(NARROWING_WINDOW * r / w)).astype(np.int64)
    reach = np.maximum(1, np.round(JOINT_REACH * r / w)).astype(np.int64)
    bend_reach = np.maximum(1, np.round(BEND_REACH * r / w)).astype(np.int64)
    t = (np.arange(n) + 0.5) * w
    length = n * w
    corners = _corners(c, p, r, w, t, length, bend_reach, profile.hand) if bends else {}
    kink_share = _kink_share(c, p, r, w, t, length, profile.hand) if corners else None
    start = int(np.searchsorted(t, r[0]))
    found = []
    for i in range(1, n - 1):
        short = t[i] < MIN_SEGMENT_RADII * r[i]
        # (a hand's arm: its upper arm starts on the shoulder's rise, no fillet)
        short_bone = short and not (profile.hand is not None and t[i] >= SHORT_NECK_RADII * r[i])
        if length - t[i] < MIN_SEGMENT_RADII * r[i] or \
                (short and not (short_neck and t[i] >= SHORT_NECK_RADII * r[i])):
            continue
        lo, hi = max(0, i - window[i]), min(n, i + window[i] + 1)
        kind = None
        if short:
            pass
        elif p[i] <= p[lo:hi].min() and p[i] > 0:
            lo, hi = max(start, i - reach[i]), min(n, i + reach[i] + 1)
            if lo < i and min(p[lo:i].max(), p[i + 1:hi].max()) / p[i] - 1.0 >= narrowing:
                kind = "narrowing"
        if kind is None and not short_bone and i in corners:
            # A corner of the centre line that turns enough, as a kink rather than a
            # steady curl.
            a = corners[i]
            turn = _turn(c, i, a)
            if turn >= BEND_DEGREES and _turn(c, i, max(1, a // 2)) >= BEND_LOCALITY * turn:
                kind = "bend"
            elif _straight_turn(c, r, w, i, a, kink_share(i)) >= BEND_DEGREES:
                kind = "bend"
        if kind is None and i >= start:
            # The end of a neck: the limb is as thin as it ever was since the border up to
            # here and widens beyond by WIDENING within JOINT_REACH radii (a head on its
            # neck has no wider ring before it to make a narrowing).
            thinnest = p[start:i + 1].min()
            wide = p[i + 1:min(n, i + reach[i] + 1)] >= (1.0 + WIDENING) * thinnest
            if p[i] <= (1.0 + WIDENING_START) * thinnest < p[i + 1] \
                    and _longest_run(wide) * w >= WIDE_RADII * r[i]:
                kind = "widening"
        if kind is None:
            continue
        # The centre line only means something where the rings are one loop.
        # (Within a radius of the border, the faces before a ring are a ragged strip.)
        a = corners[i] if kind == "bend" else 0
        first_ring = int(np.searchsorted(t, r[i]))
        if all(profile.one_loop(j) for j in {max(first_ring, i - a), i, min(n - 1, i + a)}):
            found.append((i, kind))
            if first:
                break
    return found


def _longest_run(flags):
    """Length of the longest run of True in a 1-D boolean array."""
    if not flags.any():
        return 0
    edges = np.diff(np.r_[0, flags.astype(np.int8), 0])
    return int((np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)).max())


def _cross_section_start(perimeter, radius, width):
    """The first bin within a radius of the node's border whose ring is a clean
    cross-section of it (within CROSS_SECTION_EXCESS of the thinnest over the next
    CROSS_SECTION_RADII), else the bin a radius from the border (the fillet's rings are no
    cross-sections)."""
    ahead = max(1, int(round(CROSS_SECTION_RADII * radius[0] / width)))
    last = min(len(perimeter) - 1, int(radius[0] / width))
    for j in range(last):
        if perimeter[j] <= (1.0 + CROSS_SECTION_EXCESS) * perimeter[j:j + ahead + 1].min():
            return j
    return last


def _corner_span(perimeter, radius, width, t, length, hand=None):
    """(first, last) bin where the centre line's corners are sought: from its first
    cross-section (_cross_section_start) to a radius from the tip, or on a hand's arm to
    the first ring its fingers leave (`hand`)."""
    last = int(np.searchsorted(t, length - radius[-1])) - 1
    if hand is not None:
        last = min(last, hand)
    return _cross_section_start(perimeter, radius, width), last


def _corners(centre, perimeter, radius, width, t, length, reach, hand=None):
    """{bin: reach} of the corners of the centre line between its first cross-section
    (_cross_section_start) and a radius from the tip: the vertices of its Douglas-Peucker simplification with a
    tolerance of CORNER_TOLERANCE radii. A corner's reach is the distance to its
    neighbouring corners (at most `reach`), so the turn at an elbow is measured along
    the upper arm and the forearm only, however short they are."""
    lo, hi = _corner_span(perimeter, radius, width, t, length, hand)
    if hi - lo < 2:
        return {}
    tolerance = _corner_tolerance(lo, radius, length if hand is None else t[hi])
    kept = {lo, hi}
    stack = [(lo, hi)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        chord = centre[b] - centre[a]
        norm = np.linalg.norm(chord)
        rel = centre[a + 1:b] - centre[a]
        if norm > 0:
            off = rel - np.outer(rel @ chord / norm ** 2, chord)
        else:
            off = rel
        dev = np.linalg.norm(off, axis=1)
        k = int(np.argmax(dev))
        if dev[k] > tolerance:
            m = a + 1 + k
            kept.add(m)
            stack += [(a, m), (m, b)]
    order = sorted(kept)
    corners = {}
    for before, i, after in zip(order, order[1:], order[2:]):
        a = min(i - before, after - i, int(reach[i]))
        if a >= max(1, round(MIN_BEND_REACH * radius[i] / width)):
            corners[i] = a
    return corners


def _corner_tolerance(first, radius, length):
    """How far (in the node's units) the centre line may stray from a chord of its
    simplification: CORNER_TOLERANCE radii, or SHORT_CORNER_SHARE of the node's length
    when that is less and the node's border ring is itself a clean cross-section
    (`first`, the corner span's first bin, is 0). A limb a few radii long bent at its
    elbow strays less than a quarter radius from its chord (creature 28's: 4.4 radii
    long, 0.24 radius off), while a border cut aslant below an elbow (rings 11-16%
    wider) tilts the rings of its end cap, whose false corners a finer tolerance finds
    (creatures 1, 10 and 25)."""
    median = float(np.median(radius))
    tolerance = CORNER_TOLERANCE * median
    if first == 0:
        tolerance = min(tolerance, SHORT_CORNER_SHARE * length)
    return tolerance


def _turn(centre, i, a):
    """Angle (degrees) between the centre line's direction before and after bin i."""
    if i - a < 0 or i + a >= len(centre):
        return 0.0
    before, after = centre[i] - centre[i - a], centre[i + a] - centre[i]
    norm = np.linalg.norm(before) * np.linalg.norm(after)
    if norm <= 0:
        return 0.0
    return float(np.degrees(np.arccos(np.clip(before @ after / norm, -1.0, 1.0))))


def _pieces(c, r, w, i, a):
    """The straight pieces on each side of bin i: lines fitted to the centre line from
    KINK_CLEARANCE radii to `a` bins away, as (mean, axis) each, and each piece's own turn
    (degrees, the angle between its halves' chords); None when a side is too short."""
    n = len(c)
    clear = max(1, int(round(KINK_CLEARANCE * r[i] / w)))
    pieces = [c[max(0, i - a):max(0, i - clear + 1)], c[min(n, i + clear):min(n, i + a + 1)]]
    if min(len(q) for q in pieces) < 2:
        return None
    axes, own = [], []
    for q in pieces:
        mean = q.mean(axis=0)
        _, _, vt = np.linalg.svd(q - mean, full_matrices=False)
        axis = vt[0] if vt[0] @ (q[-1] - q[0]) >= 0 else -vt[0]
        axes.append((mean, axis))
        m = len(q) // 2
        own.append(_turn(q, m, min(m, len(q) - 1 - m)) if len(q) >= 3 else 0.0)
    return axes, own


def _kink_share(centre, perimeter, radius, width, t, length, hand=None):
    """share(i): the part of the centre line's whole turning (between its first
    cross-section and a radius from the tip, as _corners searches) that lies within
    KINK_CLEARANCE radii of bin i. The turning is the angle between the centre line's
    directions over TANGENT_RADII on each side, bin to bin."""
    n = len(centre)
    lo, hi = _corner_span(perimeter, radius, width, t, length, hand)
    h = max(1, int(round(TANGENT_RADII * float(np.median(radius)) / width)))
    j = np.arange(n)
    tangent = centre[np.minimum(j + h, n - 1)] - centre[np.maximum(j - h, 0)]
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1), 1e-300)[:, None]
    turning = np.zeros(n)
    turning[:-1] = np.degrees(np.arccos(np.clip((tangent[:-1] * tangent[1:]).sum(1), -1.0, 1.0)))
    turning[:lo] = 0.0
    turning[max(hi, 0):] = 0.0
    total = float(turning.sum())

    def share(i):
        clear = max(1, int(round(KINK_CLEARANCE * radius[i] / width)))
        return float(turning[max(0, i - clear):i + clear].sum()) / total if total > 0 else 0.0
    return share


def _straight_turn(c, r, w, i, a, share=0.0):
    """Angle (degrees) between the straight pieces on each side of bin i, 0 unless the
    bend is a kink between straight bones, not a steady curl: both pieces straight (their
    own turn under STRAIGHT_DEGREES) or the corner holding KINK_SHARE of the centre
    line's whole turning (`share`, from _kink_share). At a kink the angle between the
    pieces' halves next to the corner counts too: creature 19's forearm tapers and curves
    back, its pieces 22 degrees apart, their near halves 26 (the PSB Octopus' corners
    hold 0.04-0.20 of their tentacle's turning: no kinks)."""
    found = _pieces(c, r, w, i, a)
    if found is None:
        return 0.0
    ((_, u), (_, v)), own = found
    if max(own) >= STRAIGHT_DEGREES and share < KINK_SHARE:
        return 0.0
    turn = float(np.degrees(np.arccos(np.clip(u @ v, -1.0, 1.0))))
    if share >= KINK_SHARE:
        # A kink's forearm may taper and curve back beyond it: the turn is where it leaves
        # the elbow, between the pieces' halves next to the corner.
        n = len(c)
        clear = max(1, int(round(KINK_CLEARANCE * r[i] / w)))
        before = c[max(0, i - a):max(0, i - clear + 1)]
        after = c[min(n, i + clear):min(n, i + a + 1)]
        near = (before[-1] - before[len(before) // 2], after[len(after) // 2] - after[0])
        norm = np.linalg.norm(near[0]) * np.linalg.norm(near[1])
        if norm > 0:
            turn = max(turn, float(np.degrees(np.arccos(np.clip(near[0] @ near[1] / norm, -1.0, 1.0)))))
    return turn


def _split_at_joint(surface, sub, idx, border, profile, bends=True, short_neck=False):
    """Mask (over idx) of the node's part beyond its first joint (a bend only with
    `bends`; a widening past a short neck only with `short_neck`), or None."""
    found = joint_candidates(profile, first=True, bends=bends, short_neck=short_neck)
    if not found:
        return None
    i, kind = found[0]
    c, r, w = profile.centre, profile.radius, profile.width
    n = len(c)
    bend_reach = max(1, int(round(BEND_REACH * r[i] / w)))
    if kind == "narrowing" and _turn(c, i, min(bend_reach, i, n - 1 - i)) < BEND_DEGREES:
        # A straight arm up to its wrist (a leg up to its ankle) is two bones: a long
        # tube before the first narrowing is cut halfway along first (unless the
        # narrowing is a bent elbow's inner side).
        mid = i // 2
        thick = float(np.median(r[:i + 1]))
        if (i + 0.5) * w >= LENGTH_RADII * thick and mid * w >= MIN_SEGMENT_RADII * r[mid] \
                and profile.one_loop(mid):
            i, kind = mid, "length"
    a = max(1, int(round(BEND_REACH * r[i] / w)))
    direction = c[min(n - 1, i + a)] - c[max(0, i - a)]
    norm = np.linalg.norm(direction)
    if norm <= 0:
        return None
    direction /= norm
    point = c[i]
    if kind == "bend":
        point, direction, i = _kink(profile, i, point, direction)
    level = (i + 0.5) * w
    d = profile.distance
    # Across the joint the cut is the plane through the ring's centre, perpendicular to
    # the centre line (an iso-distance ring would copy the slant of the node's border).
    band = np.abs(d - level) <= r[i]
    side = (surface.centroid[idx] - point) @ direction > 0
    child = np.where(band, side, d > level)
    surface.tick()
    child = _tidy(sub, child, border, surface.tick, surface.cores)
    if child is None:
        return None
    return child, kind


def _face_normals(surface, idx):
    """(n, 3) unit normals (up to sign) of the faces idx, from the midpoints of their three
    edges (the triangle they make is parallel to the face); zero where a face has not
    three dual edges (a mesh's open border)."""
    own = np.zeros(len(surface.area), bool)
    own[idx] = True
    edges = np.flatnonzero(own[surface.face_a] | own[surface.face_b])
    faces = np.r_[surface.face_a[edges], surface.face_b[edges]]
    mids = np.r_[surface.edge_mid[edges], surface.edge_mid[edges]]
    keep = own[faces]
    faces, mids = faces[keep], mids[keep]
    order = np.argsort(faces, kind="stable")
    faces, mids = faces[order], mids[order]
    pos = np.searchsorted(idx, faces)
    count = np.bincount(pos, minlength=len(idx))
    normals = np.zeros((len(idx), 3))
    whole = np.flatnonzero(count == 3)
    if len(whole):
        start = np.r_[0, np.cumsum(count)[:-1]][whole]
        m0, m1, m2 = mids[start], mids[start + 1], mids[start + 2]
        n = np.cross(m1 - m0, m2 - m0)
        norm = np.linalg.norm(n, axis=1)
        ok = norm > 0
        normals[whole[ok]] = n[ok] / norm[ok, None]
    return normals


def _tube_axis(normals, area):
    """(axis, spread) of a piece of tube: the direction its faces' normals least point
    along and the least eigenvalue of their area-weighted n n^T over the middle one (a
    cylinder's 0, a ball's 1)."""
    weight = area / max(float(area.sum()), 1e-300)
    values, vectors = np.linalg.eigh((normals * weight[:, None]).T @ normals)
    return vectors[:, 0], float(values[0] / max(values[1], 1e-300))


def _bent_stub(surface, sub, idx, border, profile):
    """(mask over idx of the stub's part beyond its elbow, 'bend') or None: a stub no
    longer than STUB_BEND_RADII whose pieces on each side of the ring halfway from its tip
    are tubes (TUBE_NORMAL_SPREAD) whose axes turn by BEND_DEGREES. Cut where the axes
    (through each piece's centroid) meet, across their bisector."""
    radius = float(np.median(profile.radius))
    if len(profile.radius) * profile.width > STUB_BEND_RADII * radius:
        return None
    tip = int(np.argmax(profile.distance))
    from_tip = surface.dijkstra(sub, indices=tip)
    surface.tick()
    if not np.isfinite(from_tip).all():
        return None
    near = from_tip < 0.5 * float(from_tip.max())
    normals = _face_normals(surface, idx)
    x, area = surface.centroid[idx], surface.area[idx]
    lines = []
    for side in (~near, near):  # the base's piece first, then the tip's
        if not area[side].sum() > 0:
            return None
        axis, spread = _tube_axis(normals[side], area[side])
        if spread > TUBE_NORMAL_SPREAD:
            return None
        centroid = area[side] @ x[side] / area[side].sum()
        lines.append((centroid, axis))
    (p1, u), (p2, v) = lines
    u = u if (p2 - p1) @ u >= 0 else -u  # both towards the tip
    tip_point = x[tip]
    v = v if (tip_point - p2) @ v >= 0 else -v
    if np.degrees(np.arccos(np.clip(u @ v, -1.0, 1.0))) < BEND_DEGREES:
        return None
    cross = 1.0 - (u @ v) ** 2
    w0 = p1 - p2
    s1 = ((u @ v) * (v @ w0) - (u @ w0)) / cross
    s2 = ((v @ w0) - (u @ v) * (u @ w0)) / cross
    elbow = 0.5 * ((p1 + s1 * u) + (p2 + s2 * v))
    bisector = (u + v) / np.linalg.norm(u + v)
    child = (x - elbow) @ bisector > 0
    surface.tick()
    child = _tidy(sub, child, border, surface.tick, surface.cores)
    if child is None or not child[tip]:
        return None
    return child, "bend"


def _kink(profile, i, point, direction):
    """Where the straight pieces on each side of the bend at bin i meet: the centre line
    rounds the corner off and its corner lies a third to half a radius beyond the true
    one (measured on the articulated creatures), so the cut goes through the point
    nearest both pieces' axes (lines fitted to the centre line between the neighbouring
    corners, a radius clear of the bend), across their bisector. (point, direction, bin)."""
    c, r, w = profile.centre, profile.radius, profile.width
    n = len(c)
    t = (np.arange(n) + 0.5) * w
    reach = np.maximum(1, np.round(BEND_REACH * r / w)).astype(np.int64)
    a = _corners(c, profile.perimeter, r, w, t, n * w, reach, profile.hand).get(i, int(reach[i]))
    found = _pieces(c, r, w, i, a)
    if found is None:
        return point, direction, i
    (p1, u), (p2, v) = found[0]
    cross = 1.0 - (u @ v) ** 2
    if cross < 1e-6:
        return point, direction, i
    w0 = p1 - p2
    s1 = ((u @ v) * (v @ w0) - (u @ w0)) / cross
    s2 = ((v @ w0) - (u @ v) * (u @ w0)) / cross
    kink = 0.5 * ((p1 + s1 * u) + (p2 + s2 * v))
    if np.linalg.norm(kink - point) > 2 * r[i]:
        return point, direction, i
    bisector = u + v
    bisector /= np.linalg.norm(bisector)
    j = int(np.argmin(np.linalg.norm(c - kink, axis=1)))
    return kink, bisector, j


# --- the body at its waists ----------------------------------------------------------------
def _split_body(surface, leaves, labels):
    """Face masks of the pieces of the body beyond its waists (possibly none): the body
    keeps its largest piece."""
    own = leaves == 0
    idx = np.flatnonzero(own)
    if len(idx) < MIN_NODE_FACES:
        return []
    sub = surface.restrict(idx)
    surface.tick()
    comp = quietly(surface.tick, csgraph.connected_components, sub, directed=False)[1]
    main = comp == np.argmax(np.bincount(comp))
    surface.tick()
    # A body that meets one level-1 part (a bearing's shaft beyond its pin) is profiled
    # from there, as a limb is from its parent, and needs no tube test (a stem is no blob
    # whose rings from a far end narrow anywhere).
    stem = _one_part_border(surface, labels, own)
    if stem is not None:
        border = stem[idx]
    else:
        # One end of the body's longest geodesic path (two sweeps).
        seed = int(np.flatnonzero(main)[0])
        d = surface.dijkstra(sub, indices=seed)
        d[~np.isfinite(d)] = -1
        end = int(np.argmax(d))
        border = np.zeros(len(idx), bool)
        border[end] = True
    surface.tick()
    profile = _profile(surface, sub, idx, border)
    if profile is None:
        return []
    length = len(profile.perimeter) * profile.width
    if stem is None and length ** 2 < BODY_TUBE_RATIO * float(surface.area[idx].sum()):
        return []
    found = [i for i, kind in joint_candidates(profile, narrowing=BODY_NARROWING)
             if kind in BODY_KINDS]
    if not found:
        return []
    c, r, w = profile.centre, profile.radius, profile.width
    n = len(c)
    piece = np.zeros(len(idx), np.int64)
    for i in found:
        a = max(1, int(round(BEND_REACH * r[i] / w)))
        direction = c[min(n - 1, i + a)] - c[max(0, i - a)]
        norm = np.linalg.norm(direction)
        if norm <= 0:
            continue
        level = (i + 0.5) * w
        band = np.abs(profile.distance - level) <= r[i]
        side = (surface.centroid[idx] - c[i]) @ (direction / norm) > 0
        piece += np.where(band, side, profile.distance > level)
        surface.tick()
    piece[~main] = -1
    area = surface.area[idx]
    pieces = []
    for k in range(1, int(piece.max()) + 1):
        inside = piece == k
        if not inside.any():
            continue
        part = _components(sub, inside, surface.tick)
        sizes = np.bincount(part[inside], area[inside])
        keep = inside & (part == int(np.argmax(sizes)))
        pieces.append(keep)
    pieces.append(piece == 0)
    pieces = [q for q in pieces if area[q].sum() >= BODY_MIN_SHARE * area.sum()]
    if len(pieces) < 2:
        return []
    return _all_but_largest(pieces, area, idx, len(leaves))  # the body keeps the largest


def _one_part_border(surface, labels, own):
    """The body's faces (over all faces) where it meets its level-1 part when it meets
    exactly one, else None: such a body is profiled from there like a limb."""
    labels = np.asarray(labels, np.int64)
    la, lb = surface.across(labels)
    # The labels across the body's border only (a sort of every body edge took 0.4 s at 1M).
    body_a, body_b = la == 0, lb == 0
    surface.tick()
    touching = np.unique(np.r_[lb[body_a & ~body_b], la[body_b & ~body_a]])
    if len(touching[touching > 0]) != 1:
        return None
    border = surface.border(own)
    return border if border.any() else None


def _all_but_largest(pieces, area, idx, n_faces):
    """Masks over all n_faces of the pieces (masks over idx) but the one of most area,
    largest first."""
    pieces = sorted(pieces, key=lambda q: -float(area[q].sum()))
    out = []
    for q in pieces[1:]:
        mask = np.zeros(n_faces, bool)
        mask[idx[q]] = True
        out.append(mask)
    return out
