"""Fixing a decomposition by hand: merge, assign, split, move a cut, re-decompose a part.

Every edit takes a part tree -- the finest node of every face (`leaves`), each node's
parent (-1 for the body, parents before their children) and the nodes' names -- and
returns a new one, renumbered by ``tidy``: the body 0, the level-1 parts 1..K (so that the
level-1 label of a face is what pcaseg_part holds), then the deeper nodes, parents before
children, empty nodes gone, each surviving node with its name. The Blender layer writes
the result through the same code as Decompose.

The body may have pieces of its own below it (the part tree's waists, ``body_piece``):
children of node 0 at level 2, numbered after the level-1 parts, their faces body (0) in
the level-1 labels.

Cuts move along rings of equal geodesic distance from a part's border (``Rings``), the
same construction the part tree uses for its joints; a split made at a point is snapped
to the shortest closed loop nearby by the automatic clean-up (boundary.py).
"""

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse.csgraph as csgraph

from . import boundary
from .dual_graph import build_dual_graph, orient_normals
from .mesh import MeshError, PolygonMesh, face_geometry, flatten_faces


@dataclass
class Tree:
    leaves: np.ndarray  # (m,) finest node of every face
    parent: np.ndarray  # (n,) -1 for the body
    names: list  # (n,) str
    # (n,) the node each node was before the edit (-1: new); its joint and user data follow.
    origin: np.ndarray = field(default=None)
    # (n,) True for the body's pieces (children of the body below level 1); None: none.
    body_piece: np.ndarray = field(default=None)

    def pieces(self, n=None):
        """body_piece as a (n,) array (default: one per node), False for nodes past it."""
        n = len(self.parent) if n is None else n
        out = np.zeros(n, bool)
        if self.body_piece is not None:
            given = np.asarray(self.body_piece, bool)[:n]
            out[:len(given)] = given
        return out

    @property
    def level(self):
        return levels(self.parent, self.pieces())

    @property
    def labels(self):
        """(m,) the level-1 part of every face (0: the body), as pcaseg_part holds it."""
        return level_one(self.parent, self.pieces())[self.leaves]

    @property
    def n_parts(self):
        return int(np.count_nonzero((self.parent == 0) & ~self.pieces()))


def body_pieces(parent, level):
    """(n,) True for the body's pieces: children of the body deeper than level 1."""
    return (np.asarray(parent) == 0) & (np.asarray(level) > 1)


def levels(parent, body_piece=None):
    """(n,) each node's level: its parent's plus one, 2 for the body's pieces."""
    level = np.zeros(len(parent), np.int64)
    for n in range(1, len(parent)):
        level[n] = level[parent[n]] + 1
        if body_piece is not None and body_piece[n] and parent[n] == 0:
            level[n] = 2
    return level


def level_one(parent, body_piece=None):
    """(n,) the level-1 ancestor of every node (0 for the body and its pieces)."""
    top = np.zeros(len(parent), np.int64)
    for n in range(1, len(parent)):
        piece = body_piece is not None and body_piece[n]
        top[n] = (0 if piece else n) if parent[n] == 0 else top[parent[n]]
    return top


def in_subtree(parent, node):
    inside = np.zeros(len(parent), bool)
    inside[node] = True
    for n in range(node + 1, len(parent)):
        if parent[n] >= 0 and inside[parent[n]]:
            inside[n] = True
    return inside


def subtree_faces(tree, node):
    """(m,) True for the faces of `node` and its descendants (the body: its own faces)."""
    if node == 0:
        return tree.leaves == 0
    return in_subtree(tree.parent, node)[tree.leaves]


def tidy(leaves, parent, names, origin=None, body_piece=None):
    """The tree renumbered as the module docstring says. `origin` (n,) says which node
    each was before the edit (default: itself); nodes with no face in their subtree go.
    `body_piece` (n,): the body's pieces (a node no longer below the body is none)."""
    leaves = np.asarray(leaves, np.int64)
    parent = np.asarray(parent, np.int64)
    n = len(parent)
    origin = np.arange(n) if origin is None else np.asarray(origin, np.int64)
    piece = np.zeros(n, bool) if body_piece is None else np.asarray(body_piece, bool) & (parent == 0)
    # Parents may have moved after their children (a re-parented node): order by depth.
    depth = np.zeros(n, np.int64)
    for _ in range(n):
        new = np.where(parent >= 0, depth[np.maximum(parent, 0)] + 1, 0)
        if np.array_equal(new, depth):
            break
        depth = new
    used = np.bincount(leaves, minlength=n) > 0
    for node in np.argsort(-depth, kind="stable"):  # children before parents
        if parent[node] >= 0 and used[node]:
            used[parent[node]] = True
    used[0] = True
    # By level, keeping the old order within a level (as part_tree numbers its nodes):
    # parents come before their children, the level-1 parts are 1..K (the body's pieces,
    # and so their children, a level deeper than their place below the body).
    level = depth + _below_piece(parent, piece, depth)
    keep = np.flatnonzero(used)
    order = keep[np.lexsort((keep, level[keep]))]
    new_of = np.full(n, -1, np.int64)
    new_of[order] = np.arange(len(order))
    new_parent = np.where(parent[order] >= 0, new_of[np.maximum(parent[order], 0)], -1)
    new_parent[0] = -1
    piece = piece[order]
    return Tree(new_of[leaves], new_parent, [names[i] for i in order], origin[order],
                piece if piece.any() else None)


def _below_piece(parent, piece, depth):
    """(n,) 1 for the body's pieces and their descendants, else 0."""
    below = piece.astype(np.int64)
    for node in np.argsort(depth, kind="stable"):  # parents before children
        if parent[node] > 0 and below[parent[node]]:
            below[node] = 1
    return below


def _fresh_name(names, parent):
    """'Part N' (or '<parent>.N') not yet taken."""
    stem = "Part " if parent == 0 else f"{names[parent]}."
    k = 1
    while f"{stem}{k}" in names:
        k += 1
    return f"{stem}{k}"


def _with_node(tree, parent_node):
    """The tree's arrays with one more node under parent_node (its index is the last)."""
    parent = np.r_[tree.parent, parent_node]
    names = list(tree.names) + [_fresh_name(tree.names, parent_node)]
    origin = np.r_[tree.origin if tree.origin is not None else np.arange(len(tree.parent)), -1]
    return parent, names, origin


# --- merge and assign ---------------------------------------------------------------------

def merge(tree, nodes):
    """The nodes become one: the one nearest the root (the lowest number) keeps its name
    and takes the others' faces and children. One node alone merges into its parent."""
    nodes = sorted({int(n) for n in nodes})
    if not nodes or min(nodes) < 0 or max(nodes) >= len(tree.parent):
        raise MeshError("Choose parts of this result to merge.")
    if len(nodes) == 1:
        if nodes[0] == 0:
            raise MeshError("The body has no parent to merge into; choose a part.")
        nodes = [int(tree.parent[nodes[0]]), nodes[0]]
    target, others = nodes[0], nodes[1:]
    leaves, parent = tree.leaves.copy(), tree.parent.copy()
    gone = np.zeros(len(parent), bool)
    gone[others] = True
    leaves[gone[leaves]] = target
    moved = gone[np.maximum(parent, 0)] & (parent >= 0)
    parent[moved] = target
    parent[gone] = 0  # empty now: tidy drops them
    return tidy(leaves, parent, tree.names, tree.origin, tree.pieces() & ~moved)


def assign(tree, faces, node=None, surface=None):
    """The faces (bool (m,) or indices) go to `node`'s own faces; node None: to a new part
    under the body. Nodes left without faces go. With `surface` (a Surface of the mesh) the
    borders the edit made are re-smoothed near it (smooth_new_borders)."""
    faces = np.asarray(faces)
    faces = faces if faces.dtype == bool else np.isin(np.arange(len(tree.leaves)), faces)
    if not faces.any():
        raise MeshError("Select the faces to assign first.")
    leaves, parent, names, origin = tree.leaves.copy(), tree.parent, tree.names, tree.origin
    if node is None or node < 0:
        parent, names, origin = _with_node(tree, 0)
        node = len(parent) - 1
    elif node >= len(parent):
        raise MeshError("That part is not in this result.")
    leaves[faces] = node
    if surface is not None:
        leaves = smooth_new_borders(surface, tree.leaves, leaves, node)
    return tidy(leaves, parent, names, origin, tree.pieces(len(parent)))


# A hand edit's border is redrawn in a band SMOOTH_BAND face steps (the median dual edge)
# either side of it, wide enough to take a face selection's saw-teeth out and too narrow
# to undo the selection; it meets the untouched border SMOOTH_REACH steps from the edit.
SMOOTH_BAND = 1.5
SMOOTH_REACH = 4.0


def near_faces(surface, faces, reach):
    """(m,) the faces within geodesic distance `reach` of the faces `faces` (bool)."""
    d = csgraph.dijkstra(surface.graph.matrix, directed=False, indices=np.flatnonzero(faces),
                         min_only=True, limit=reach)
    return np.isfinite(d)


def smooth_new_borders(surface, before, after, node):
    """(m,) leaves `after` (faces of `before` given to node `node`) with the borders between
    the node and the nodes that lost faces redrawn by the automatic clean-up (boundary.py)
    in a narrow band, only near the moved faces: a face selection's outline is saw-toothed,
    the border it leaves should not be. Faces farther than SMOOTH_REACH face steps from the
    moved ones keep their node. A border that goes all round near the edit (a new part
    inside another) is a loop for clean_part_border; one that runs into the untouched
    border or a third part is a chain between two fixed ends for clean_open_borders."""
    moved = before != after
    if not moved.any():
        return after
    g, mesh = surface.graph, surface.mesh
    step = float(np.median(g.weight))
    near = near_faces(surface, moved, SMOOTH_REACH * step)
    corner_face = np.repeat(np.arange(surface.n_faces), np.diff(mesh.face_start))
    after = after.copy()
    for owner in np.unique(before[moved]).tolist():
        # Labels 1, 2 for the two sides near the edit, 0 for the fixed rest.
        local = np.zeros(len(after), np.int64)
        local[near & (after == node)], local[near & (after == owner)] = 1, 2
        crossing = local[g.face_a] * local[g.face_b] == 2
        if not crossing.any():
            continue
        fixed = np.zeros(len(mesh.vertices), bool)
        fixed[mesh.corner_vertex[local[corner_face] == 0]] = True
        if not (fixed[g.vertex_a[crossing]] | fixed[g.vertex_b[crossing]]).any():
            # A loop all round the node's faces near the edit (a new part inside another):
            # its band lopsided outwards as for parts, SMOOTH_BAND steps wide outside.
            radius = surface.length[crossing].sum() / (2 * np.pi)
            width = SMOOTH_BAND * step / (boundary.OUTWARD_SHARE * radius)
            loop = np.where(local == 1, 1, np.where(local == 2, 0, -1))
            boundary.clean_part_border(loop, 1, g, surface.cost, surface.length, width)
            local = np.where(loop == 1, 1, np.where(loop == 0, 2, 0))
        else:
            # A chain between fixed ends (where the untouched border or another part
            # begins), with a band alike on both sides.
            local = boundary.clean_open_borders(local, g, mesh.vertices, surface.centroid,
                                                surface.normal, surface.area,
                                                costs=(surface.cost, surface.length),
                                                pairs={(1, 2)}, reach=SMOOTH_BAND * step)
        after[local == 1] = node
        after[local == 2] = owner
    return after
    g = surface.graph
    step = float(np.median(g.weight))
    near = near_faces(surface, moved, SMOOTH_REACH * step)
    after = after.copy()
    for owner in np.unique(before[moved]).tolist():
        mine, theirs = near & (after == node), near & (after == owner)
        crossing = (after[g.face_a] == node) & (after[g.face_b] == owner)
        crossing |= (after[g.face_a] == owner) & (after[g.face_b] == node)
        if not crossing.any():
            continue
        if (near[g.face_a[crossing]] & near[g.face_b[crossing]]).all():
            # The whole border is new: the loop round whichever side lies within reach,
            # its band (lopsided outwards, as for parts) SMOOTH_BAND steps wide outside.
            enclosed = mine if not (after == node)[~near].any() else theirs
            local = np.full(len(after), -1, np.int64)
            local[mine | theirs] = 0
            local[enclosed] = 1
            radius = surface.length[crossing].sum() / (2 * np.pi)
            width = SMOOTH_BAND * step / (boundary.OUTWARD_SHARE * radius)
            boundary.clean_part_border(local, 1, g, surface.cost, surface.length, width)
            inner, outer = (node, owner) if enclosed is mine else (owner, node)
            after[(mine | theirs) & (local == 1)] = inner
            after[(mine | theirs) & (local == 0)] = outer
        else:
            # Labels 1, 2 for the two sides (a band alike on both), 0 for the fixed rest.
            local = np.zeros(len(after), np.int64)
            local[mine], local[theirs] = 1, 2
            local = boundary.clean_open_borders(local, g, surface.mesh.vertices,
                                                surface.centroid, surface.normal,
                                                surface.area, pairs={(1, 2)},
                                                reach=SMOOTH_BAND * step)
            after[near & (local == 1)] = node
            after[near & (local == 2)] = owner
    return after


# --- the surface, and rings of equal geodesic distance ------------------------------------

class Surface:
    """What the cutting edits need of a mesh: its dual graph (every face, as Blender has
    them), edge cut costs and face geometry."""

    def __init__(self, vertices, faces, face_sizes=None):
        vertices = np.asarray(vertices, np.float64)
        corner_vertex, face_start = flatten_faces(faces, face_sizes)
        mesh = PolygonMesh(vertices, corner_vertex, face_start)
        self.mesh = mesh
        self.area, self.centroid, normal = face_geometry(mesh)
        self.graph = build_dual_graph(mesh, vertices, self.centroid)
        self.normal = orient_normals(self.graph, normal, self.centroid, self.area)
        self.cost, self.length = boundary.edge_cut_costs(self.graph, vertices, self.centroid,
                                                          self.normal)
        self.n_faces = len(self.area)

    def touching(self, a, b):
        """(m,) faces in mask a that share an edge with a face in mask b."""
        g = self.graph
        out = np.zeros(self.n_faces, bool)
        hit = a[g.face_a] & b[g.face_b]
        out[g.face_a[hit]] = True
        hit = a[g.face_b] & b[g.face_a]
        out[g.face_b[hit]] = True
        return out


@dataclass
class Rings:
    """Signed geodesic position of faces along a node: + inside the node's subtree (the
    distance from its border with its parent), - in the parent's own faces (minus the
    distance from that border), nan elsewhere; `radius` is the border's as a ring."""

    node: int
    position: np.ndarray
    radius: float
    inside: np.ndarray  # (m,) bool: the node's subtree
    outside: np.ndarray  # (m,) bool: the parent's own faces


def rings(surface, tree, node):
    """Rings of node `node` (not the body)."""
    if node <= 0 or node >= len(tree.parent):
        raise MeshError("Choose a part in the list: the body has no border of its own.")
    inside = subtree_faces(tree, node)
    outside = tree.leaves == tree.parent[node]
    g = surface.graph
    crossing = (inside[g.face_a] & outside[g.face_b]) | (outside[g.face_a] & inside[g.face_b])
    if not crossing.any():
        raise MeshError(f"{tree.names[node]} does not touch {tree.names[tree.parent[node]]}.")
    radius = surface.length[crossing].sum() / (2 * np.pi)
    position = np.full(surface.n_faces, np.nan)
    for mask, sign in ((inside, 1.0), (outside, -1.0)):
        seeds = np.flatnonzero(surface.touching(mask, ~mask & (inside | outside)))
        d = csgraph.dijkstra(surface.graph.restricted(mask), directed=True, indices=seeds,
                             min_only=True)
        # Each seed face lies half a step from the border.
        half = 0.5 * np.median(g.weight[crossing])
        position[mask] = sign * (d[mask] + half)
    position[~np.isfinite(position)] = np.nan
    return Rings(node, position, float(radius), inside, outside)


def cut_leaves(tree, ring, offset):
    """The leaves with node ring.node's border moved by `offset` ring radii along the node:
    + towards its tip (its faces nearer the border go to the parent), - into the parent
    (the parent's faces that near go to the node). Not renumbered: the cheap step of a
    live slider (the numbering can change only when a node loses all its faces)."""
    shift = float(offset) * ring.radius
    leaves = tree.leaves.copy()
    with np.errstate(invalid="ignore"):
        if shift >= 0:
            leaves[ring.inside & (ring.position < shift)] = tree.parent[ring.node]
        else:
            leaves[ring.outside & (ring.position > shift)] = ring.node
    return leaves


def move_cut(tree, ring, offset):
    """cut_leaves as a tidy tree."""
    return tidy(cut_leaves(tree, ring, offset), tree.parent, tree.names, tree.origin,
                tree.pieces())


# --- split ----------------------------------------------------------------------------

def split_at_point(surface, tree, node, point, band_width=boundary.DEFAULT_BAND_WIDTH):
    """Node `node` split across itself at the ring through the face nearest `point`: the
    tip side becomes a new child of the node; the cut is snapped to the shortest closed
    loop nearby by the clean-up of the automatic borders."""
    ring = rings(surface, tree, node)
    own = tree.leaves == node
    idx = np.flatnonzero(own)
    if not len(idx):
        raise MeshError(f"{tree.names[node]} has no faces of its own to split.")
    nearest = idx[np.argmin(np.linalg.norm(surface.centroid[idx] - np.asarray(point), axis=1))]
    t = ring.position[nearest]
    if not np.isfinite(t):
        raise MeshError("The 3D cursor is not over that part.")
    tip = own & (ring.position >= t)
    if tip.all() or not tip.any() or tip.sum() == own.sum():
        raise MeshError("Put the 3D cursor inside the part, away from its border.")
    # The clean-up's own setting: the child is 'the part', the node's rest 'the body'.
    local = np.full(surface.n_faces, -1, np.int64)
    local[own] = 0
    local[tip] = 1
    boundary.clean_part_border(local, 1, surface.graph, surface.cost, surface.length,
                               band_width)
    return _split(surface, tree, node, local == 1)


def split_along_edges(surface, tree, node, edge_vertices):
    """Node `node` split along selected mesh edges ((k, 2) vertex pairs): the side away
    from the node's border (for the body: the smaller side) becomes a new child."""
    own = tree.leaves == node
    g = surface.graph
    n = len(surface.mesh.vertices)
    e = np.sort(np.asarray(edge_vertices, np.int64).reshape(-1, 2), axis=1)
    keys = e[:, 0] * n + e[:, 1]
    dual = np.minimum(g.vertex_a, g.vertex_b) * n + np.maximum(g.vertex_a, g.vertex_b)
    blocked = np.isin(dual, keys)
    n_comp, comp = csgraph.connected_components(
        g.restricted(own, blocked=blocked, one_way=True), directed=False)
    pieces = np.unique(comp[own])
    if len(pieces) < 2:
        raise MeshError("The selected edges do not cut the part in two; select a closed loop "
                        "around it.")
    if node == 0:
        area = np.bincount(comp[own], weights=surface.area[own], minlength=n_comp)[pieces]
        keep_piece = pieces[np.argmax(area)]
    else:
        border = surface.touching(own, ~own & (tree.leaves == tree.parent[node]))
        at_border = np.unique(comp[border]) if border.any() else pieces[:1]
        area = np.bincount(comp[own], weights=surface.area[own], minlength=n_comp)
        keep_piece = at_border[np.argmax(area[at_border])]
    tip = own & (comp != keep_piece)
    return _split(surface, tree, node, tip)


def _split(surface, tree, node, tip):
    """A new child of node over the faces tip; node's children that hang off the tip
    side move under the new child."""
    parent, names, origin = _with_node(tree, node)
    child = len(parent) - 1
    leaves = tree.leaves.copy()
    rest = leaves == node
    rest &= ~tip
    for c in np.flatnonzero(tree.parent == node):
        below = subtree_faces(tree, int(c))
        to_tip = surface.touching(below, tip).sum()
        to_rest = surface.touching(below, rest).sum()
        if to_tip > to_rest:
            parent[c] = child
    leaves[tip] = child
    return tidy(leaves, parent, names, origin, tree.pieces(len(parent)))


# --- re-decompose ---------------------------------------------------------------------

def sub_mesh(vertices, corner_vertex, face_start, faces):
    """(vertices, corner_vertex, face_sizes) of the faces `faces` (bool mask) alone."""
    sizes = np.diff(face_start)
    corner_face = np.repeat(np.arange(len(sizes)), sizes)
    corners = corner_vertex[faces[corner_face]]
    used, local = np.unique(corners, return_inverse=True)
    return np.asarray(vertices)[used], np.asarray(local).ravel(), sizes[faces]


def graft(tree, node, faces, sub_leaves, sub_parent):
    """The tree with node's subtree replaced by a decomposition of its faces: the sub-result's
    body is the node, its parts become the node's descendants."""
    sub = tidy(sub_leaves, sub_parent, [""] * len(sub_parent))  # only nodes with faces
    sub_leaves, sub_parent = sub.leaves, sub.parent
    leaves, parent = tree.leaves.copy(), tree.parent.copy()
    names = list(tree.names)
    origin = np.asarray(tree.origin if tree.origin is not None else np.arange(len(parent)))
    if node:  # (the body's descendants are every part: those stay)
        inside = in_subtree(parent, node)
        inside[node] = False
        parent[inside] = 0  # the old descendants: emptied below, dropped by tidy
    k = len(sub_parent)
    new_of = np.r_[node, len(parent) + np.arange(k - 1)]
    parent = np.r_[parent, new_of[sub_parent[1:]]]
    origin = np.r_[origin, np.full(k - 1, -1)]
    for j in range(1, k):
        names.append(_fresh_name(names, int(new_of[sub_parent[j]])))
    leaves[faces] = new_of[sub_leaves]
    # (The old descendants of the node, put below the body to be dropped, are no pieces.)
    return tidy(leaves, parent, names, origin,
                tree.pieces(len(parent)) & ~np.r_[in_subtree(tree.parent, node) if node
                                                   else np.zeros(len(tree.parent), bool),
                                                   np.zeros(k - 1, bool)])


def redecompose(vertices, faces, face_sizes, tree, node, progress=None, **params):
    """(tree, result): node `node`'s faces (with its sub-parts; the body: its own faces)
    decomposed again on their own with `params` (core.decompose's), the node in the role of
    the body; the parts found replace its sub-parts. As in the part tree, a part found in
    a part is kept only if it is salient there: at least part_tree.MIN_SUBPART_SHARE of
    the node's area and clear of the node's borders (where the node itself sticks out of
    its parent; for the body, where its parts are); the others stay the node's own faces."""
    from .part_tree import MIN_SUBPART_SHARE
    from .pipeline import decompose

    corner_vertex, face_start = flatten_faces(faces, face_sizes)
    mask = subtree_faces(tree, node)
    if not mask.any():
        raise MeshError(f"{tree.names[node]} has no faces.")
    v, cv, sizes = sub_mesh(vertices, corner_vertex, face_start, mask)
    result = decompose(v, cv, face_sizes=sizes, progress=progress, **params)
    leaves = np.asarray(result.leaves, np.int64).copy()
    parent = np.asarray(result.parent, np.int64)
    surface = Surface(vertices, corner_vertex, np.diff(face_start))
    border = surface.touching(mask, ~mask)[mask]
    area = np.asarray(result.face_area)
    # The sub-result's body pieces (and what hangs below one: a stub limb's segments) stay
    # the node's own faces (its body).
    piece = body_pieces(parent, result.level)
    for n in range(1, len(parent)):  # parents before their children
        piece[n] |= parent[n] > 0 and piece[parent[n]]
    leaves[piece[leaves]] = 0
    top = level_one(parent)[leaves]
    for part in np.flatnonzero((parent == 0) & ~piece):
        faces_of = top == part
        if area[faces_of].sum() < MIN_SUBPART_SHARE * area.sum() or border[faces_of].any():
            leaves[faces_of] = 0
    return graft(tree, node, mask, leaves, parent), result
