"""A rig from a part tree: one bone per node, smooth skin weights, mirrored names.

Input: the mesh, the finest node of every face (`leaves`), each node's parent (-1 for the
body, parents numbered before their children or not) and, per node but the body, the
joint where it meets its parent (tree_surface.Joint, or just a centre). Output (`Rig`):

- **Bones**, one per node; node 0 (the body) is the root bone. A node's bone starts at its
  joint's centre and points along the node's centre line (the centres of rings of equal
  geodesic distance from the joint ring) to its tip, or to its one child's joint when that
  child continues it (a forearm after an upper arm): then the child is connected.
- **Rolls**: each bone's Z axis is its parent's carried over (projected off the bone's
  direction), starting from the root, whose X axis is the mirror plane's normal; the
  second of a mirrored pair takes the first's Z reflected, so rolls are mirror images.
- **Names**: the node names; the two nodes of a mirrored pair (found from the mesh's own
  symmetry, `mirror_plane`) both take the lower-numbered one's name with ``.L``/``.R``
  (``.L`` on the side the plane's normal points to, the armature's +X).
- **Weights** (n_vertices, n_nodes), rows summing to 1: every joint gets a blend zone of
  half-width ``blend`` x its ring's radius of geodesic distance on each side of the ring;
  across it the child's share rises from 0 to 1 along a smoothstep. A zone lives only on
  the joint's parent's own faces and the child's own faces; within 2 h of the child's own
  joints the child's share rises to 1, within 2 h of any other border (a sibling, the
  grandparent, another limb touching the child) it fades to 0. So a bone never weighs a
  vertex outside its own part, its parent's and its children's: no weight of one leg on
  the other, nor of one finger on its neighbour.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
from scipy.spatial import cKDTree

from .mesh import MeshError, PolygonMesh, face_geometry, flatten_faces, unique_edges

# Half-width of a joint's blend zone on each side of the ring, in ring radii. Measured by
# bench/rig_pose.py (one limb turned by 60 degrees; creatures 1, 4, 5 and PSB Humans 1, 2)
# the largest edge stretch in the blend zone is, worst mesh / per mesh:
#   0.5: 2.91 / 1.97-2.91    1.0: 2.31 / 1.74-2.31    1.5: 2.65 / 1.72-2.65
# (narrow zones crease at the joint; wide ones reach the next joint and bend its faces too).
DEFAULT_BLEND = 1.0
# A zone is at least this many edges wide on each side.
MIN_ZONE_EDGES = 2.0
# Mirror symmetry: the 90th percentile of the distance from the reflected surface to the
# surface must be under this many mean edge lengths ...
MIRROR_TOLERANCE = 1.5
# ... and two nodes are mirror images when their reflected joint centres are within this
# many joint radii.
PAIR_TOLERANCE = 1.0


@dataclass
class Rig:
    names: list  # (n_nodes,) bone names, unique, with .L/.R on mirrored pairs
    parent: np.ndarray  # (n_nodes,) -1 for the root (the body)
    head: np.ndarray  # (n_nodes, 3)
    tail: np.ndarray  # (n_nodes, 3)
    z_axis: np.ndarray  # (n_nodes, 3) unit, perpendicular to the bone: its roll
    connected: np.ndarray  # (n_nodes,) bool: head is the parent's tail
    weights: np.ndarray  # (n_vertices, n_nodes), rows sum to 1 (0 on loose vertices)
    vertex_node: np.ndarray  # (n_vertices,) node of each vertex (-1 on loose vertices)
    blend_width: np.ndarray  # (n_nodes,) half-width of the zone around the node's joint
    joint_radius: np.ndarray  # (n_nodes,)
    mirror_plane: np.ndarray  # (4,) n, d with n . x = d; None when not symmetric
    mirror_of: np.ndarray  # (n_nodes,) the node's mirror image (itself on the plane), -1 if none
    side: np.ndarray  # (n_nodes,) +1 .L, -1 .R, 0 none

    @property
    def length(self):
        return np.linalg.norm(self.tail - self.head, axis=1)


class _Graph:
    """The vertex graph of a mesh, with edge lengths."""

    def __init__(self, vertices, corner_vertex, face_start):
        mesh = PolygonMesh(vertices, corner_vertex, face_start)
        self.vertices = vertices
        self.edges = unique_edges(mesh)
        a, b = self.edges.T
        self.length = np.linalg.norm(vertices[a] - vertices[b], axis=1)
        n = len(vertices)
        self.matrix = sp.csr_matrix((np.r_[self.length, self.length], (np.r_[a, b], np.r_[b, a])),
                                    shape=(n, n))
        self.face_area, self.face_centroid, _ = face_geometry(mesh)
        self.corner_face = mesh.corner_face
        self.corner_vertex = corner_vertex


def build_rig(vertices, faces, leaves, parent, joints=None, names=None, blend=DEFAULT_BLEND,
              face_sizes=None, mirror=True):
    """The Rig of a mesh whose faces belong to the nodes `leaves` of the tree `parent`.

    joints: per node 1..n-1 (n-1 entries) a centre (3,) or an object/dict with `centre`
    and `radius` (tree_surface.Joint); or (n, 3) centres with row 0 ignored; None measures
    each ring. names: per node (default 'Body', 'Part 1', ...). blend: zone half-width in
    joint radii. mirror: find the mirror plane (False: no .L/.R names).
    """
    vertices = np.asarray(vertices, np.float64)
    corner_vertex, face_start = flatten_faces(faces, face_sizes)
    leaves = np.asarray(leaves, np.int64)
    parent = np.asarray(parent, np.int64)
    n_nodes = len(parent)
    if len(leaves) != len(face_start) - 1:
        raise MeshError(f"leaves has {len(leaves)} entries for {len(face_start) - 1} faces.")
    if n_nodes == 0 or parent[0] != -1 or (parent[1:] < 0).any() or (parent >= n_nodes).any():
        raise MeshError("parent must start with the body (-1) and name a node for every other.")
    if len(leaves) and (leaves.min() < 0 or leaves.max() >= n_nodes):
        raise MeshError("leaves name nodes that the tree does not have.")
    if not np.isfinite(blend) or blend <= 0:
        raise MeshError(f"The blend width must be a positive number, got {blend!r}.")
    order = _topological(parent)
    graph = _Graph(vertices, corner_vertex, face_start)
    vertex_node = _vertex_nodes(graph, leaves, n_nodes, len(vertices))
    below = _subtrees(parent, order)  # below[n, k]: k is n or under n
    centre, radius = _given_joints(joints, n_nodes)

    head = np.zeros((n_nodes, 3))
    line_end = np.zeros((n_nodes, 3))
    own_length = np.zeros(n_nodes)
    tau = np.zeros((n_nodes, len(vertices)))  # soft "in the subtree of n", given its parent
    width = np.zeros(n_nodes)
    for c in range(1, n_nodes):
        ring = _joint_field(graph, vertex_node, below, parent, c)
        if not np.isfinite(centre[c]).all():
            centre[c] = ring.centre
        if not np.isfinite(radius[c]) or radius[c] <= 0:
            radius[c] = ring.radius
        head[c] = centre[c]
        line_end[c], own_length[c] = _centre_line_end(graph, ring, vertex_node == c, head[c])
        # The zone's half-width: blend ring radii, but at least MIN_ZONE_EDGES of the edges
        # across the ring (a coarse mesh still blends).
        width[c] = max(blend * radius[c], MIN_ZONE_EDGES * ring.edge)
        tau[c] = _soft_side(ring, width[c], below[c][np.maximum(vertex_node, 0)] & (vertex_node >= 0))

    weights = _combine(tau, parent, order, vertex_node)
    plane = _mirror_plane(graph, vertex_node) if mirror else None
    mirror_of, side = _mirror_pairs(plane, parent, order, head, radius, graph, vertex_node)
    tail, connected = _tails(parent, head, line_end, own_length, radius)
    head[0], tail[0] = _root_bone(graph, vertex_node, plane)
    connected[0] = False
    z_axis = _rolls(parent, order, head, tail, plane, mirror_of, side)
    bone_names = _bone_names(names, parent, mirror_of, side)
    radius[0] = 0.0
    return Rig(bone_names, parent.copy(), head, tail, z_axis, connected, weights.T.copy(),
               vertex_node, width, radius, plane, mirror_of, side)


# --- the tree ---------------------------------------------------------------------------

def _topological(parent):
    """Nodes with every parent before its children."""
    children = [[] for _ in parent]
    for n in range(1, len(parent)):
        children[parent[n]].append(n)
    order, stack = [], [0]
    while stack:
        n = stack.pop()
        order.append(n)
        stack.extend(reversed(children[n]))
    if len(order) != len(parent):
        raise MeshError("parent is not a tree rooted at the body (a node is its own ancestor).")
    return np.array(order)


def _subtrees(parent, order):
    n = len(parent)
    below = np.eye(n, dtype=bool)
    for node in order[::-1]:
        if parent[node] >= 0:
            below[parent[node]] |= below[node]
    return below


def _vertex_nodes(graph, leaves, n_nodes, n_vertices):
    """Each vertex's node: the one holding most of its surrounding face area."""
    area = graph.face_area + 1e-12 * max(float(graph.face_area.mean()) if len(graph.face_area) else 1, 1e-300)
    corner_node = leaves[graph.corner_face]
    share = sp.csr_matrix((area[graph.corner_face], (graph.corner_vertex, corner_node)),
                          shape=(n_vertices, n_nodes)).toarray()
    node = share.argmax(axis=1)
    node[share.max(axis=1) <= 0] = -1
    return node


def _given_joints(joints, n_nodes):
    centre = np.full((n_nodes, 3), np.nan)
    radius = np.full(n_nodes, np.nan)
    if joints is None:
        return centre, radius
    items = list(joints)
    if len(items) == n_nodes:
        items = items[1:]
    if len(items) != n_nodes - 1:
        raise MeshError(f"{len(items)} joints for a tree of {n_nodes} nodes.")
    for i, joint in enumerate(items, start=1):
        if isinstance(joint, dict) or hasattr(joint, "centre"):
            c = joint["centre"] if isinstance(joint, dict) else joint.centre
            r = joint["radius"] if isinstance(joint, dict) else joint.radius
            radius[i] = float(r)
        else:
            c = joint
        centre[i] = np.asarray(c, np.float64)
    return centre, radius


# --- one joint --------------------------------------------------------------------------

@dataclass
class _Ring:
    signed: np.ndarray  # (n_vertices,) geodesic distance from the ring, + on the child's side
    centre: np.ndarray
    radius: float
    room: np.ndarray  # (n_vertices,) distance to the child's own joints (see below)
    contact: np.ndarray  # (n_vertices,) ... to the nearest border outside subtree and parent
    own_child: np.ndarray  # (n_vertices,) bool
    two: np.ndarray  # (n_vertices,) bool: the child's and the parent's own vertices
    edge: float = 0.0  # mean length of the edges across the ring


def _joint_field(graph, vertex_node, below, parent, c):
    """Signed geodesic distance from the ring between node c's subtree and its parent's own
    faces, over those vertices only."""
    n = len(graph.vertices)
    safe = np.maximum(vertex_node, 0)
    child = below[c][safe] & (vertex_node >= 0)
    region = child | (vertex_node == parent[c])
    a, b = graph.edges.T
    crossing = region[a] & region[b] & (child[a] != child[b])
    if not crossing.any():  # the subtree does not touch its parent's own faces
        region = vertex_node >= 0
        crossing = region[a] & region[b] & (child[a] != child[b])
    signed = np.full(n, np.inf)
    if not crossing.any():
        return _Ring(np.where(child, np.inf, -np.inf), np.full(3, np.nan), 0.0, np.zeros(n),
                     np.full(n, np.inf), vertex_node == c, np.zeros(n, bool))
    idx = np.flatnonzero(region)
    local = np.full(n, -1)
    local[idx] = np.arange(len(idx))
    inner = region[a] & region[b] & ~crossing
    # A virtual source joined to each of the ring's vertices by half its shortest crossing
    # edge (one entry per vertex: a sparse matrix would add up repeated ones).
    half = np.full(n, np.inf)
    np.minimum.at(half, np.r_[a[crossing], b[crossing]], np.tile(0.5 * graph.length[crossing], 2))
    ends = np.flatnonzero(np.isfinite(half))
    src = len(idx)
    rows = np.r_[local[a[inner]], local[b[inner]], np.full(len(ends), src)]
    cols = np.r_[local[b[inner]], local[a[inner]], local[ends]]
    vals = np.r_[graph.length[inner], graph.length[inner], half[ends]]
    m = sp.csr_matrix((vals, (rows, cols)), shape=(src + 1, src + 1))
    d = csgraph.dijkstra(m, directed=True, indices=src)[:src]
    signed[idx] = np.where(child[idx], d, -d)
    signed[~region] = np.where(child[~region], np.inf, -np.inf)

    mid = 0.5 * (graph.vertices[a[crossing]] + graph.vertices[b[crossing]])
    w = graph.length[crossing] / max(graph.length[crossing].sum(), 1e-300)
    centre = w @ mid
    radius = float(w @ np.linalg.norm(mid - centre, axis=1))
    own_child = vertex_node == c
    # Per vertex of the joint's two own regions, geodesic distances over them: `room` to
    # the child's own joints (towards which the child's share rises to 1), `contact` to any
    # border outside the subtree and the parent (a sibling, the grandparent, another limb
    # touching the child: there it fades to 0).
    two = own_child | (vertex_node == parent[c])
    keep = np.flatnonzero(two)
    sub = graph.matrix[keep][:, keep]
    fields = []
    beyond = child & ~own_child  # the child's own children's faces
    for outside in (beyond, ~region):
        foreign = np.zeros(n, bool)
        for u, v in ((a, b), (b, a)):
            foreign[u[two[u] & outside[v]]] = True
        field = np.where(two, np.inf, 0.0)
        if foreign[keep].any():
            field[keep] = csgraph.dijkstra(sub, directed=False,
                                           indices=np.flatnonzero(foreign[keep]), min_only=True)
        fields.append(field)
    return _Ring(signed, centre, radius, fields[0], fields[1], own_child, two,
                 float(graph.length[crossing].mean()))


def _soft_side(ring, h, child):
    """The child's share across the ring: 0 on the parent's side beyond h, 1 on the child's
    beyond h, a smoothstep between; 1 everywhere else in the subtree, 0 outside. Near the
    child's own joints it rises to 1; near any other border (a sibling, the grandparent,
    another limb touching the child: legs at the crotch, fingers side by side) it fades to
    0, so that both sides of such a border stay with the parent instead of one moving with
    each limb. Both within 2 h, along a smoothstep."""
    tau = child.astype(np.float64)
    if h <= 0:
        return tau
    s = ring.signed
    zone = (np.abs(s) < h) & ring.two  # never on the grandchildren's or the grandparent's
    t = (s[zone] + h) / (2 * h)
    tau[zone] = t * t * (3 - 2 * t)
    own = ring.own_child
    inward = _smoothstep(ring.room[own] / (2 * h))
    tau[own] = 1.0 - (1.0 - tau[own]) * inward
    near = zone | own
    tau[near] *= _smoothstep(ring.contact[near] / (2 * h))
    return tau


def _smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def _combine(tau, parent, order, vertex_node):
    """(n_nodes, n_vertices) weights: a node's share of its parent's, less its children's."""
    n_nodes, n_vertices = tau.shape
    share = np.zeros_like(tau)
    share[0] = (vertex_node >= 0).astype(np.float64)
    weights = np.zeros_like(tau)
    children = [[] for _ in range(n_nodes)]
    for n in range(1, n_nodes):
        children[parent[n]].append(n)
    for node in order:
        kids = children[node]
        if not kids:
            weights[node] = share[node]
            continue
        t = tau[kids]
        total = t.sum(axis=0)
        t = t / np.maximum(total, 1.0)  # overlapping sibling zones: shares of one whole
        share[kids] = share[node] * t
        weights[node] = share[node] * (1.0 - t.sum(axis=0))
    return np.clip(weights, 0.0, 1.0)


def _centre_line_end(graph, ring, own, head):
    """The far end of a node's centre line: the centre of its farthest ring of equal
    geodesic distance from the joint ring (bins a fifth of the length wide, the last one
    that holds vertices), and the node's geodesic length."""
    s = ring.signed
    keep = own & np.isfinite(s) & (s >= 0)
    if not keep.any():
        return head.copy(), 0.0
    d = s[keep]
    x = graph.vertices[keep]
    length = float(d.max())
    if length <= 0:
        return x.mean(axis=0), 0.0
    n_bins = 5
    b = np.minimum((d / length * n_bins).astype(np.int64), n_bins - 1)
    last = b == b.max()
    return x[last].mean(axis=0), length


# --- bones --------------------------------------------------------------------------------

def _tails(parent, head, line_end, own_length, radius):
    """Tails and connections: a node with one child that continues it (the child's joint
    lies near the far end of the node's centre line) ends at that child's head."""
    n = len(parent)
    tail = line_end.copy()
    connected = np.zeros(n, bool)
    children = [[] for _ in range(n)]
    for c in range(1, n):
        children[parent[c]].append(c)
    for node in range(1, n):
        kids = children[node]
        if len(kids) == 1:
            k = kids[0]
            reach = max(0.35 * np.linalg.norm(line_end[node] - head[node]), 1.5 * radius[k])
            if np.linalg.norm(head[k] - line_end[node]) <= reach:
                tail[node] = head[k]
                connected[k] = True
        short = np.linalg.norm(tail[node] - head[node]) < 1e-9 * max(1.0, np.abs(head).max())
        if short:
            tail[node] = head[node] + np.array([0.0, 0.0, max(radius[node], 1e-3)])
    return tail, connected


def _root_bone(graph, vertex_node, plane):
    """The body's bone: from the body's centre (on the mirror plane) along the body's long
    axis (within the plane), half the body's extent long, pointing up (+Z) if it can."""
    body = graph.vertices[vertex_node == 0]
    if not len(body):
        body = graph.vertices[vertex_node >= 0]
    if not len(body):
        return np.zeros(3), np.array([0.0, 0.0, 1.0])
    centre = body.mean(axis=0)
    rel = body - centre
    cov = rel.T @ rel
    if plane is not None:
        n = plane[:3]
        centre = centre - (centre @ n - plane[3]) * n
        p = np.eye(3) - np.outer(n, n)
        cov = p @ cov @ p
    axis = np.linalg.eigh(cov)[1][:, -1]
    for k in (2, 1, 0):
        if abs(axis[k]) > 1e-6:
            axis = axis if axis[k] > 0 else -axis
            break
    extent = float(np.ptp(rel @ axis)) if len(rel) else 1.0
    return centre, centre + 0.5 * max(extent, 1e-6) * axis


def _unit(v):
    norm = np.linalg.norm(v)
    return v / norm if norm > 0 else v


def _rolls(parent, order, head, tail, plane, mirror_of, side):
    """Z axes: the root's is perpendicular to the mirror normal (its X axis); a child's is
    its parent's projected off its own direction; an .R bone's is its .L's reflected."""
    n = len(parent)
    z = np.zeros((n, 3))
    reflect = np.eye(3) if plane is None else np.eye(3) - 2 * np.outer(plane[:3], plane[:3])
    # The .R bones after every other: each takes its .L image's Z axis, reflected.
    later = side < 0
    for node in np.r_[order[~later[order]], order[later[order]]]:
        y = _unit(tail[node] - head[node])
        if node == 0:
            x = plane[:3] if plane is not None else _perpendicular(y)
            ref = np.cross(x, y)
        elif side[node] < 0 and mirror_of[node] >= 0:
            ref = reflect @ z[mirror_of[node]]
        else:
            ref = z[parent[node]]
        zz = ref - (ref @ y) * y
        if np.linalg.norm(zz) < 1e-6:
            zz = _perpendicular(y)
        z[node] = _unit(zz)
    return z


def _perpendicular(y):
    helper = np.eye(3)[np.argmin(np.abs(y))]
    return _unit(helper - (helper @ y) * y)


def _bone_names(names, parent, mirror_of, side):
    n = len(parent)
    if names is None:
        from .part_tree import node_names

        names = node_names(parent)
    base = [str(x).strip() or f"Node {i}" for i, x in enumerate(names)]
    if len(base) != n:
        raise MeshError(f"{len(base)} names for a tree of {n} nodes.")
    out = []
    for i in range(n):
        if side[i] != 0 and mirror_of[i] >= 0:
            first = min(i, int(mirror_of[i]))  # the pair takes its first node's name
            out.append(base[first] + (".L" if side[i] > 0 else ".R"))
        else:
            out.append(base[i])
    # Unique, keeping the side suffix last (Blender's ".001" would break mirroring).
    seen = {}
    for i, name in enumerate(out):
        stem, suffix = (name[:-2], name[-2:]) if name.endswith((".L", ".R")) else (name, "")
        key = name
        k = 1
        while key in seen:
            k += 1
            key = f"{stem} {k}{suffix}"
        seen[key] = i
        out[i] = key
    return out


# --- mirror symmetry ------------------------------------------------------------------------

def _mirror_plane(graph, vertex_node, iterations=4, sample=4000):
    """The mesh's mirror plane (n, d) or None. Candidates: the planes through the surface's
    centroid normal to its principal axes (area-weighted moments: exact for a symmetric
    surface however it is triangulated), each refined by a few rounds of reflect-and-match
    (for a posed, nearly symmetric one); the best is kept if the reflected surface lies
    within MIRROR_TOLERANCE mean edge lengths of the surface (90th percentile)."""
    points = graph.vertices[vertex_node >= 0]
    if len(points) < 10 or not len(graph.length) or graph.face_area.sum() <= 0:
        return None
    area, centroid = graph.face_area, graph.face_centroid
    centre = area @ centroid / area.sum()
    rel = centroid - centre
    axes = np.linalg.eigh((rel * area[:, None]).T @ rel)[1]
    probe = points[::max(1, len(points) // sample)]
    # A mirror image far from the surface (the wrong principal planes) visits much of the
    # tree; without shrinking each node's box to its points, and split at the middle, the
    # tree answers the same 3-5 times faster (its 15 lookups at 300k faces: 0.3 s, not 1.1).
    tree = cKDTree(points, balanced_tree=False, compact_nodes=False)
    edge = float(graph.length.mean())

    def score(n, d):
        mirrored = probe - 2 * ((probe @ n) - d)[:, None] * n
        dist, j = tree.query(mirrored)
        return float(np.quantile(dist, 0.9)) / edge, dist, j

    best, best_score = None, np.inf
    for k in range(3):
        n, d = axes[:, k], float(axes[:, k] @ centre)
        for _ in range(iterations + 1):
            value, dist, j = score(n, d)
            if value < best_score:
                best, best_score = (n, d), value
            # Matched pairs x, y: x - y lies along n, (x + y) / 2 on the plane.
            close = dist <= np.quantile(dist, 0.8)
            diff = probe[close] - points[j[close]]
            if len(diff) < 10:
                break
            n_new = np.linalg.eigh(diff.T @ diff)[1][:, -1]
            n = n_new if n_new @ n > 0 else -n_new
            d = float(np.mean(0.5 * (probe[close] + points[j[close]]) @ n))
    if best is None or best_score > MIRROR_TOLERANCE:
        return None
    n, d = best
    # Orient the normal canonically: its largest component positive.
    if n[np.argmax(np.abs(n))] < 0:
        n, d = -n, -d
    return np.r_[n, d]


def _mirror_pairs(plane, parent, order, head, radius, graph, vertex_node):
    """Each node's mirror image (-1 if none) and side (+1 on the normal's side: .L)."""
    n = len(parent)
    mirror_of = np.full(n, -1)
    side = np.zeros(n, np.int64)
    if plane is None:
        return mirror_of, side
    normal, d = plane[:3], plane[3]
    reflected = head - 2 * ((head @ normal) - d)[:, None] * normal
    mirror_of[0] = 0
    for node in order[1:]:
        if mirror_of[node] >= 0:
            continue
        p = parent[node]
        image_parent = mirror_of[p] if mirror_of[p] >= 0 else -2
        candidates = [k for k in range(1, n) if k != node and parent[k] == image_parent
                      and mirror_of[k] < 0]
        offplane = abs(head[node] @ normal - d)
        tol = PAIR_TOLERANCE * radius[node]
        if not candidates or offplane < 0.5 * tol:
            mirror_of[node] = node if offplane < tol else -1
            continue
        dist = np.array([np.linalg.norm(reflected[node] - head[k]) for k in candidates])
        only = [j for j in range(1, n) if parent[j] == p and j != node]
        if image_parent != p and len(candidates) == 1 and not only:
            # The only child of one of a mirrored pair and the only child of the other are
            # images of each other, however the two limbs are posed.
            k = candidates[0]
            mirror_of[node], mirror_of[k] = k, node
            s = 1 if side[p] > 0 else -1
            side[node], side[k] = s, -s
            continue
        k = candidates[int(np.argmin(dist))]
        # ... and node is the nearest of its siblings to k's image too.
        back = np.array([np.linalg.norm(reflected[j] - head[k]) for j in range(1, n)
                         if parent[j] == p and mirror_of[j] < 0 and j not in (k, node)])
        if dist.min() <= PAIR_TOLERANCE * max(radius[node], radius[k]) and \
                (not len(back) or dist.min() <= back.min() + 1e-12):
            mirror_of[node], mirror_of[k] = k, node
            s = 1 if head[node] @ normal - d > 0 else -1
            side[node], side[k] = s, -s
        else:
            mirror_of[node] = node if offplane < tol else -1
    return mirror_of, side
