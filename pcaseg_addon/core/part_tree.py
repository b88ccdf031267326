"""The part tree: level-1 parts split at their joints and into their own salient parts.

Level 1 is the paper's decomposition (body 0, parts 1..K). Every node below the requested
depth is then refined once, and its children in turn:

- **Along its length** (a tube: an arm, a leg, a finger): limb_profile.py.
- **Into salient parts** (a hand's fingers, a head's ears), when it has no joint: the same
  pipeline runs on the node's faces with the node in the role of the body. A part found
  there is kept only if it is salient at this scale: it does not touch the node's border
  (that is where the node itself sticks out of its parent), it is at least
  MIN_SUBPART_SHARE of the node's area, and its neck is under SUBPART_NECK_RATIO of the
  node's widest ring (the tip of a plain tube is cut off by a whole cross-section, a finger
  of a palm by a fraction of it).

- **Hands** (depth >= 2, after the tree is grown): hands.py.

- **The body at its waists** (depth >= 2): limb_profile.py.

Modules: this one grows the tree (build_tree, stub_limbs, the refinement of one node,
its salient sub-parts); limb_profile.py reads the rings along a node and the joints in
them (and the body's waists); hands.py groups level-1 parts into hands and cuts palms
and fingers; tree_surface.py holds what all three use (_Surface, Joint, the subtree masks,
a node's connected pieces).

Thresholds were set on the PSB development models (Hand 181-184, Human 1-4, Fourleg,
Armadillo, Teddy, Ant, Octopus) and the articulated creatures of bench/articulated.py;
`python -m bench.evaluate --depth N` and `python -m bench.articulated` measure them.
"""

import functools
from dataclasses import dataclass

import numpy as np
import scipy.sparse.csgraph as csgraph

from . import labelling
from .cores import no_tick
from .hands import ARM_BIN_RADII, _before_ring, _hang_finger, _rings_from, _split_palms
from .limb_profile import (MIN_NODE_FACES, _bent_stub, _jointed, _profile, _split_at_joint,
                           _split_body)
from .tree_surface import _Surface, _joint, subtree_mask

# A node's refinement runs the pipeline on its faces: about as much work as this many
# Dijkstras over them (Hand1's level-1 parts, 52k faces: 0.41 s, a search 0.02 s), so
# its nodes are refined side by side from about 10k faces (cores.MIN_NODES / this).
PIPELINE_SEARCHES = 20
# Salient sub-parts: at least this share of the node's area ...
MIN_SUBPART_SHARE = 0.02
# ... and of the whole mesh's: a piece under a thousandth of the figure's surface is a
# speck, no limb, finger or segment (the generator's smallest true leaf is about 0.005 of
# its creature). Measured (every sub-part found): on the 30 articulated creatures two
# under it, a sliver of 12 faces (0.00024) between creature 18's palm and a finger level
# 1 found and a 52-face piece of creature 15 (0.00096), the next 0.0024; on the 76 PSB
# models one, 27 faces of Fish 221 (0.00054), the next 0.0035.
MIN_SUBPART_MESH_SHARE = 0.001
# ... and a neck under this share of the node's widest ring: the tip of a plain tube is
# cut off by a whole cross-section (0.8-1), a finger of a palm by a part of it (0.2-0.4).
# (Against the median ring instead, the PSB leaves lose 0.002: Glasses' and Teddy's
# wide-based sub-parts go.)
SUBPART_NECK_RATIO = 0.6
# The body's pieces hang below it at level 2, not 1: level 1 is what `labels` holds (the
# paper's parts, depth 1 unchanged), and a piece of the body refines the body as a
# segment refines a limb. A waist's pieces are not refined further; a stub limb's node
# (stub_limbs, below) is, as a limb.
BODY_PIECE_LEVEL = 2
# A stub limb (depth >= 2): a maximum of level 1's protrusion field in the body that gave
# no level-1 part (level 1 labels along c1, the first principal component, whose maxima
# must persist PERSISTENCE of its range: the articulated creatures 2 and 10's stubs of two
# segments, 1.5-1.7% of the mesh, persist 0.09 and 0.04 there) is a body sub-part when its
# maximum persists STUB_PERSISTENCE of the protrusion's range (the stubs: 0.094 and
# 0.041), its region (down to where it meets a higher one; cut back to its neck where its
# border is long for its area, as level 1's) touches no level-1 part and sticks out of
# its rim's ring by at least STUB_LENGTH_RADII of the ring's radius (the stubs 3.3 and
# 1.9; a bump or a wide hump is
# lower: on the 76 PSB models every such region that is no hollow reaches 1.37 at most,
# Airplane 61's, then Octopus 123's mantle 1.30), faces outwards (the pipeline's hollow
# test: a cup's inside reaches 1.2-2.2) and is no larger than the largest level-1 part (a
# limb level 1 missed is no larger than those it found: the stubs, PSB Armadillo 281's
# tail and an ear, 284's, Fish 221's fin, Vase 361's knob, Bird 244's head 0.04-0.12 of
# it; Vase 363's bowl, the body's round end, 2.0).
STUB_PERSISTENCE = 0.02
STUB_LENGTH_RADII = 1.5
# Such a region ends where its protrusion meets the body's, aslant (on the creatures
# across the stub's elbow, a third to two thirds of its first segment left in the body);
# the stub reaches on down, as far as the rings of equal geodesic distance from its tip
# stay under STUB_BASE_WIDENING over the limb's median ring (the creatures' stubs end
# where they have widened by 1.1-1.3, rings from the tip tilted at the elbow).
STUB_BASE_WIDENING = 0.25
# Protrusion inside a node with fewer base patches than level 1 (a sub-part only has to
# stand out from its node; 32 keeps mu within 1-3%).
TREE_BASE_PATCHES = 32


@dataclass
class PartTree:
    leaves: np.ndarray  # (m,) finest node of each face
    parent: np.ndarray  # (n_nodes,) -1 for the body
    level: np.ndarray  # (n_nodes,)
    joints: list  # Joint per node 1..n_nodes-1
    labels: np.ndarray = None  # (m,) level 1 (group_hands may have joined fingers to arms)


def build_tree(labels, face_a, face_b, edge_mid, edge_length, centroid, area, depth,
               salient_parts, fingers=(), digits=(), pieces=None, tick=None, cores=None,
               stubs=()):
    """The tree below the level-1 `labels` (0 = body), down to level `depth`.

    face_a/face_b: dual edges; edge_mid/edge_length: their shared mesh edge's midpoint and
    length (edge_mid indexed by dual edges: an array, or dual_graph.EdgeMidpoints);
    centroid/area: per face, input coordinates. salient_parts(idx) returns the
    labels 0..k of the pipeline run on the faces idx (one connected piece) as a body.
    fingers: face masks of nodes already known below a level-1 part (group_hands): each
    hangs below the node of its part's chain it touches most (as deep as `depth` allows)
    and is refined after that chain. digits: face masks of level-1 parts that are a
    hand's fingers (group_hands): they are not cut at their bends (knuckles). pieces:
    the body's pieces beyond its waists if known (group_hands). stubs: face masks of
    limbs level 1 left in the body (stub_limbs): nodes below the body, refined as limbs
    are. tick() is
    called between the long steps (it may raise to cancel); `cores` (a cores.Cores) runs
    the long Dijkstras in a worker.
    """
    tick = tick or no_tick
    surface = _Surface(face_a, face_b, edge_mid, edge_length, centroid, area, tick, cores)
    leaves = np.asarray(labels, np.int64).copy()
    k = int(leaves.max()) if len(leaves) else 0
    parent = [-1] + [0] * k
    level = [0] + [1] * k
    kinds = ["body"] + ["part"] * k
    premade = []
    not_border = np.zeros(len(leaves), bool)  # the fingers' roots are no node's border
    digit_parts = {int(leaves[mask][0]) for mask in digits if mask.any()}
    hand_parts = {int(leaves[mask][0]) for mask in fingers if mask.any()}
    for mask in fingers:
        premade.append(len(parent))
        parent.append(int(leaves[mask][0]))
        level.append(2)
        kinds.append("finger")
        leaves[mask] = premade[-1]
        not_border |= mask
    stub_nodes = []
    for mask in stubs:
        tick()
        mask = mask | _stub_base(surface, leaves, mask)
        stub_nodes.append(len(parent))
        parent.append(0)
        level.append(BODY_PIECE_LEVEL)
        kinds.append("sub-part")
        leaves[mask & (leaves == 0)] = stub_nodes[-1]

    def blind_and_bends(node):
        top = node
        while top not in premade and level[top] > 1:
            top = parent[top]
        # Inside a finger its own faces make borders again.
        blind = not_border & ~subtree_mask(leaves, parent, top) if top in premade \
            else not_border
        if level[node] == 1:
            # A level-1 part meets its parent, the body, where it leaves it; where it
            # touches another part (three fingers level 1 made one part beside the
            # arm they sit on, an ant's leg on its thorax-and-head part) is no border:
            # a profile from both makes no rings of the limb. Measured: articulated
            # creature 18 29 leaves of 34 against 24 (its arm was not split at all),
            # PSB leaves 0.1450 against 0.1480 at depth 2 (Ant 81 0.017 against 0.052:
            # its head cut where the neck widens; Bust 304 0.119 against 0.191,
            # Bearing 344 0.024 against 0.118, Vase 362 0.123 against 0.143;
            # Armadillo 284 +0.0005).
            blind = blind | ((leaves != 0) & (leaves != node))
        return blind, top not in digit_parts and top not in premade, level[node] == 1, \
            level[node] == 1 and node in hand_parts, node in stub_nodes

    def grow(queue):
        # Generation by generation, as a queue would take them: a node's refinement reads
        # only which faces are its own and which are blind, and its siblings' children
        # leave both as they were, so a generation's nodes may be refined side by side.
        while queue:
            batch = [node for node in queue if level[node] < depth]
            queue = []
            tick()
            found = _refine_each(surface, leaves, batch, salient_parts,
                                 [blind_and_bends(node) for node in batch])
            tick()
            for node, children in zip(batch, found):
                for mask, kind in children:
                    child = len(parent)
                    leaves[mask] = child
                    kinds.append(kind)
                    parent.append(node)
                    level.append(level[node] + 1)
                    queue.append(child)

    grow(list(range(1, k + 1)) + stub_nodes)
    for finger in premade:
        tick()
        _hang_finger(surface, leaves, parent, level, finger, depth, not_border)
    grow([f for f in premade if level[f] < depth])
    if depth >= 2:
        _split_palms(surface, leaves, parent, level, kinds, depth)
        tick()
        for mask in _split_body(surface, leaves, labels) if pieces is None else pieces:
            tick()
            leaves[mask & (leaves == 0)] = len(parent)
            kinds.append("waist")
            parent.append(0)
            level.append(BODY_PIECE_LEVEL)
    # Parents before their children, level by level (already so without fingers).
    order = np.argsort(np.array(level), kind="stable")
    new_id = np.empty(len(order), np.int64)
    new_id[order] = np.arange(len(order))
    parent = np.array([-1 if parent[o] < 0 else new_id[parent[o]] for o in order], np.int64)
    level = np.array(level, np.int64)[order]
    kinds = [kinds[o] for o in order]
    tick()
    leaves = new_id[leaves]
    joints = []
    for n in range(1, len(parent)):
        tick()
        joints.append(_joint(surface, leaves, parent, n, kinds[n]))
    return PartTree(leaves, parent, level, joints, np.asarray(labels, np.int64))


def stub_limbs(labels, protrusion, face_a, face_b, edge_mid, edge_length, centroid, area,
               max_border_ratio=np.inf, tick=None):
    """Face masks of the limbs level 1 left in the body whose protrusion maximum sticks
    out of it (STUB_PERSISTENCE, STUB_LENGTH_RADII; the caller drops hollows), possibly
    none: each becomes a node below the body. A region whose border is long for its area
    (over max_border_ratio, the pipeline's test) is cut back to its neck, as level 1's."""
    tick = tick or no_tick
    tree = labelling.merge_tree(face_a, face_b, protrusion, tick)
    kept = labelling.kept_maxima(tree, protrusion, STUB_PERSISTENCE)
    in_body = labels[tree.basin_peak[kept]] == 0
    if not in_body.any() or labels.max() == 0:
        return []
    largest = float(np.bincount(labels, area)[1:].max())
    tick()
    regions = labelling.merge_level_neighbourhoods(tree, protrusion, kept, tick=tick)
    tick()
    body = labels == 0
    stubs = []
    for region, inside in zip(regions, in_body.tolist()):
        if not inside:
            continue
        ratio = labelling.border_ratio(region, face_a, face_b, edge_length, area)
        if ratio > max_border_ratio:
            region = labelling.neck_cut(region, protrusion, face_a, face_b, edge_length, area,
                                        tick)
        tick()
        rim = region[face_a] != region[face_b]
        if not rim.any() or not (body[face_a[rim]] & body[face_b[rim]]).all():
            continue  # it is (or touches) a level-1 part
        if area[region].sum() > largest:
            continue  # a limb level 1 missed is no larger than those it found
        w = edge_length[rim]
        a = area[region]
        if not (np.isfinite(w.sum()) and w.sum() > 0 and a.sum() > 0):
            continue  # a degenerate mesh
        ring = w @ edge_mid[rim] / w.sum()
        radius = w.sum() / (2 * np.pi)
        outward = a @ centroid[region] / a.sum() - ring
        norm = np.linalg.norm(outward)
        if not norm > 0:
            continue
        height = float(((centroid[region] - ring) @ (outward / norm)).max())
        if height >= STUB_LENGTH_RADII * radius:
            stubs.append(region)
    return stubs


def _stub_base(surface, leaves, stub):
    """(m,) the body's faces below a stub limb's region (stub_limbs' region ends where its
    protrusion meets the body's, aslant: on the articulated creatures across the limb's
    elbow): the rings of equal geodesic distance from its tip (the face farthest from
    its rim) go round the limb down past the rim until they widen into the body, by
    STUB_BASE_WIDENING over the limb's median ring; cut before that ring across their
    centre line, as a hand's arm is (_before_ring)."""
    none = np.zeros(len(leaves), bool)
    s_idx = np.flatnonzero(stub)
    rim = surface.border(stub)
    if not rim.any() or rim[s_idx].all():
        return none
    s_sub = surface.restrict(s_idx)
    from_rim = surface.dijkstra(s_sub, indices=np.flatnonzero(rim[s_idx]), min_only=True)
    tip = int(np.argmax(np.where(np.isfinite(from_rim), from_rim, -1.0)))
    across = surface.dijkstra(s_sub, indices=tip)
    surface.tick()
    idx = np.flatnonzero(leaves == 0)
    own = stub[idx]
    area = surface.area[idx]
    reach = float(across[np.isfinite(across)].max())
    radius = float(area[own].sum()) / (2 * np.pi * max(reach, 1e-300))
    if not (np.isfinite(radius) and radius > 0):
        return none  # a degenerate mesh
    width = ARM_BIN_RADII * radius
    d, near, perimeter, line = _rings_from(surface, surface.restrict(idx), idx,
                                           np.searchsorted(idx, s_idx[tip:tip + 1]), width)
    first = int(np.ceil(radius / width))  # past the tip's cap
    at_rim = d[own & rim[idx]]
    at_rim = at_rim[np.isfinite(at_rim)]
    if not len(at_rim):
        return none  # a degenerate mesh: the rim out of reach
    start = int(at_rim.min() / width)  # where the rim starts
    limb = float(np.median(perimeter[first:max(first + 1, start)]))
    wide = np.flatnonzero(perimeter[start:] >= (1.0 + STUB_BASE_WIDENING) * limb)
    if not len(wide):
        return none
    base = _before_ring(surface, d, near, surface.gather(surface.centroid, idx), line,
                        max(0, start + int(wide[0]) - 1), width, radius)
    if base is not None:
        none[idx[base & ~own]] = True
    return none


def node_names(parent, level=None):
    """'Body', 'Part 2', 'Part 2.1', 'Part 2.1.1', 'Body.1': a node's number among its
    siblings (in node order) appended to its parent's name; the level-1 parts are 'Part N',
    the body's pieces (below the body, deeper than level 1) 'Body.N'."""
    names = ["Body"]
    count = {}
    for n in range(1, len(parent)):
        p = int(parent[n])
        key = (p, p == 0 and level is not None and level[n] > 1)
        count[key] = count.get(key, 0) + 1
        names.append(f"Part {count[key]}" if key == (0, False) else f"{names[p]}.{count[key]}")
    return names


# --- refinement of one node ---------------------------------------------------------------
def _refine_each(surface, leaves, nodes, salient_parts, blind_and_bends):
    """_refine of each of `nodes` (with its (blind faces, bends, short neck)), in order: side by side
    in workers when cores are to spare, each worth PIPELINE_SEARCHES searches of its faces."""
    cores = surface.cores
    size = PIPELINE_SEARCHES * int(np.isin(leaves, nodes).sum()) if nodes else 0
    if cores is None or len(nodes) < 2 or not cores.worth(size):
        out = []
        for node, flags in zip(nodes, blind_and_bends):
            out.append(_refine(surface, leaves, node, salient_parts, *flags))
            surface.tick()
        return out
    surface.matrix  # built once, before the workers are forked
    return cores.map(_refine_alone, [(surface, leaves, node, salient_parts, *flags)
                                     for node, flags in zip(nodes, blind_and_bends)],
                     size=size)


def _refine_alone(args):
    """_refine in a worker: no reports (the caller reports while it waits) and no workers
    of its own; salient_parts(idx, quiet=True) likewise."""
    surface, leaves, node, salient_parts, *flags = args
    surface.tick, surface.cores = no_tick, None
    return _refine(surface, leaves, node, functools.partial(salient_parts, quiet=True),
                   *flags)


def _refine(surface, leaves, node, salient_parts, not_border, bends=True, short_neck=False,
            hand_arm=False, stub=False):
    """Face masks of the children of `node` (possibly none). The faces of `not_border`
    (fingers) make no border of the node where it touches them; without `bends` (a
    finger's knuckles) the node is not cut at a bend; with `short_neck` (a level-1 part)
    it may be cut where it widens past a neck shorter than MIN_SEGMENT_RADII; with
    `hand_arm` (a level-1 part that is an arm with its fingers) it is profiled as a limb up
    to its hand (see SHORT_NECK_RADII); a `stub` (stub_limbs) with no joint along its rings
    may be bent where its pieces' axes turn (_bent_stub)."""
    own = leaves == node
    idx = np.flatnonzero(own)
    if len(idx) < MIN_NODE_FACES:
        return []
    border = surface.border(own, not_border)
    sub = surface.restrict(idx)
    surface.tick()
    profile = _profile(surface, sub, idx, border[idx]) if border.any() else None
    surface.tick()
    if profile is not None and hand_arm:
        profile.hand = _hand_bin(surface, own, idx, not_border, profile)
    if profile is not None and _jointed(profile, surface.scale):
        split = _split_at_joint(surface, sub, idx, border[idx], profile, bends, short_neck)
        if split is None and stub and bends:
            split = _bent_stub(surface, sub, idx, border[idx], profile)
        surface.tick()
        if split is not None:
            child, kind = split
            mask = np.zeros(len(leaves), bool)
            mask[idx[child]] = True
            return [(mask, kind)]
    return _salient_children(surface, leaves, sub, idx, border, profile, salient_parts)


def _hand_bin(surface, own, idx, fingers, profile):
    """The bin of the first ring of a hand's arm that its fingers (the faces `fingers`)
    leave, or None."""
    _, root, _ = surface.contact(own, fingers)
    if not len(root):
        return None
    pos = np.full(len(own), -1, np.int64)
    pos[idx] = np.arange(len(idx))
    return int(profile.distance[pos[root]].min() / profile.width)


def _salient_children(surface, leaves, sub, idx, border, profile, salient_parts):
    """The node's own salient parts, as face masks over all faces."""
    comp = csgraph.connected_components(sub, directed=False)[1]
    main = comp == np.argmax(np.bincount(comp))
    if main.sum() < 20:
        return []
    piece = idx[main]
    surface.tick()
    sub_labels = np.asarray(salient_parts(piece))
    surface.tick()
    k = int(sub_labels.max()) if len(sub_labels) else 0
    if k == 0:
        return []
    node_area = surface.area[idx].sum()
    speck = MIN_SUBPART_MESH_SHARE * 4 * np.pi * surface.scale ** 2  # the mesh's area
    widest = float(profile.perimeter.max()) if profile is not None else np.inf
    in_piece = np.full(len(leaves), -1, np.int64)
    in_piece[piece] = sub_labels
    length = surface.edge_length
    la, lb = surface.across(in_piece)
    children = []
    for j in range(1, k + 1):
        surface.tick()
        mask = in_piece == j
        if (mask & border).any():
            continue  # where the node itself sticks out of its parent
        if surface.area[mask].sum() < max(MIN_SUBPART_SHARE * node_area, speck):
            continue
        neck = length[(la == j) != (lb == j)].sum()
        if neck >= SUBPART_NECK_RATIO * widest:
            continue  # cut off by a whole cross-section: the node's own tip
        children.append(mask)
    # Siblings by decreasing area (ties by face count), as level 1 numbers its parts.
    children.sort(key=lambda mk: (-round(float(surface.area[mk].sum()), 12), -int(mk.sum())))
    return [(mask, "sub-part") for mask in children]
