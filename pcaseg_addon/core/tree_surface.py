"""What the part tree's modules (part_tree.py, limb_profile.py, hands.py) all use: the
mesh's surface as the refinement needs it (_Surface), the joint where a node meets its
parent (Joint), subtree masks and the connected pieces of a node.
"""

import functools
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph

from .cores import by_slices, flatnonzero, no_tick, quietly, take_rows
from .dual_graph import entries_within, kept_entries


@dataclass
class Joint:
    """The ring where a node meets its parent, in input coordinates; normal points into the
    node. ``joint["centre"]`` works as well as ``joint.centre``."""

    node: int
    parent: int
    centre: np.ndarray
    normal: np.ndarray
    radius: float
    # How the node was found: "part" (level 1), "sub-part", "narrowing", "widening",
    # "bend", "length", "finger", "palm" or "waist" (a piece of the body).
    kind: str = "part"

    def __getitem__(self, key):
        return getattr(self, key)

    def as_dict(self):
        return dict(node=self.node, parent=self.parent, centre=self.centre.tolist(),
                    normal=self.normal.tolist(), radius=self.radius, kind=self.kind)


class _Surface:
    """What the refinement needs of the mesh, in input coordinates. tick() is a sign of
    life between the long steps over all faces or edges (it may raise to cancel);
    cores (a cores.Cores) runs the long Dijkstras in a worker while the caller reports."""

    def __init__(self, face_a, face_b, edge_mid, edge_length, centroid, area, tick=None,
                 cores=None):
        self.face_a, self.face_b = face_a, face_b
        self.edge_mid, self.edge_length = edge_mid, edge_length
        self.centroid, self.area = centroid, area
        self.scale = float(np.sqrt(area.sum() / (4 * np.pi)))  # a sphere's radius as big
        self.tick = tick or no_tick
        self.cores = cores

    def gather(self, values, idx):
        """values[idx] (in slices, with a tick between and after)."""
        out = by_slices(self.tick, len(idx), lambda rows: take_rows(values, idx[rows]))
        self.tick()
        return out

    def across(self, flags):
        """Per dual edge, flags[face_a] and flags[face_b] (in slices, with a tick between)."""
        fa, fb = self.face_a, self.face_b
        return (by_slices(self.tick, len(fa), lambda rows: flags[fa[rows]]),
                by_slices(self.tick, len(fb), lambda rows: flags[fb[rows]]))

    def contact(self, own, other):
        """Where the faces `own` touch the faces `other`: (the dual edges between them, the
        `own` face and the `other` face of each), in a fixed order."""
        own_a, own_b = self.across(own)
        other_a, other_b = self.across(other)
        ab, ba = np.flatnonzero(own_a & other_b), np.flatnonzero(own_b & other_a)
        del own_a, own_b, other_a, other_b
        self.tick()
        fa, fb = self.face_a, self.face_b
        return np.r_[ab, ba], np.r_[fa[ab], fb[ba]], np.r_[fb[ab], fa[ba]]

    def border(self, own, blind=None):
        """(m,) the faces of `own` on a dual edge that leaves it, not to a `blind` face."""
        own_a, own_b = self.across(own)
        crossing = own_a != own_b
        del own_a, own_b
        if blind is not None:
            blind_a, blind_b = self.across(blind)
            crossing &= ~blind_a & ~blind_b
            del blind_a, blind_b
        self.tick()
        border = np.zeros(len(own), bool)
        border[self.face_a[crossing]] = True
        border[self.face_b[crossing]] = True
        return border & own

    def restrict(self, idx):
        """matrix[idx][:, idx] for sorted idx (the same arrays), in linear passes over the
        entries with a tick between them: the entries between two faces of idx, in order,
        their columns renumbered."""
        matrix, tick = self.matrix, self.tick
        tick()
        inside = np.zeros(matrix.shape[0], bool)
        inside[idx] = True
        new = np.full(matrix.shape[0], -1, matrix.indices.dtype)
        new[idx] = np.arange(len(idx), dtype=new.dtype)
        keep = entries_within(matrix, inside, tick)
        kept = np.zeros(len(keep) + 1, matrix.indptr.dtype)
        np.cumsum(keep, out=kept[1:])
        tick()
        per_row = kept[matrix.indptr[1:]] - kept[matrix.indptr[:-1]]
        indptr = np.zeros(len(idx) + 1, matrix.indptr.dtype)
        np.cumsum(per_row[idx], out=indptr[1:])
        del per_row, kept
        tick()
        at = flatnonzero(tick, keep)
        del keep
        tick()
        data = by_slices(tick, len(at), lambda rows: matrix.data[at[rows]])
        indices = by_slices(tick, len(at), lambda rows: new[matrix.indices[at[rows]]])
        del at
        tick()
        return sp.csr_matrix((data, indices, indptr), shape=(len(idx), len(idx)))

    def dijkstra(self, graph, **options):
        """csgraph.dijkstra(graph, **options), in a worker when cores are given (it holds
        the GIL: the caller reports meanwhile)."""
        if self.cores is None:
            return csgraph.dijkstra(graph, **options)
        return self.cores.start(csgraph.dijkstra, graph, size=graph.shape[0], **options).result()

    @functools.cached_property
    def step(self):
        """Centroid-to-centroid lengths of the dual edges (only a refinement needs them:
        at depth 1 they are never made)."""
        c, fa, fb = self.centroid, self.face_a, self.face_b
        step = by_slices(self.tick, len(fa),
                         lambda rows: np.linalg.norm(c[fa[rows]] - c[fb[rows]], axis=1))
        return np.maximum(step, 1e-12 * max(float(step.max(initial=0.0)), 1e-300))

    @functools.cached_property
    def matrix(self):
        m = len(self.area)
        fa, fb, step = self.face_a, self.face_b, self.step
        self.tick()
        return quietly(self.tick, lambda: sp.csr_matrix(
            (np.r_[step, step], (np.r_[fa, fb], np.r_[fb, fa])), shape=(m, m)))


def in_subtree(parent, node):
    """(n_nodes,) True for `node` and all its descendants."""
    parent = np.asarray(parent)
    inside = np.zeros(len(parent), bool)
    inside[node] = True
    for n in range(len(parent)):  # parents come before their children
        if parent[n] >= 0 and inside[parent[n]]:
            inside[n] = True
    return inside


def subtree_mask(leaves, parent, node):
    """(m,) True for the faces of `node` and of all its descendants."""
    return in_subtree(parent, node)[leaves]


def _tidy(sub, child, border, tick=None, cores=None):
    """The largest connected piece of `child`; pieces of the rest cut off from the border
    join the child. None when nothing sensible is left on either side. `cores`: for
    _components (a search of 0.3 s at 2M faces)."""
    if child.sum() < 3 or (~child).sum() < 3:
        return None
    comp = _components(sub, child, tick, cores)
    sizes = np.bincount(comp[child])
    keep = comp == int(np.argmax(sizes))
    keep &= child
    rest = ~keep
    (tick or no_tick)()
    comp = _components(sub, rest, tick, cores)
    anchored = np.zeros(int(comp.max()) + 1, bool)
    anchored[comp[rest & border]] = True
    keep |= rest & ~anchored[comp]
    (tick or no_tick)()
    if keep.all() or keep.sum() < 3 or not (~keep & border).any():
        return None
    return keep


def _components(sub, mask, tick=None, cores=None):
    """Component of every face within the faces of `mask` (faces outside: their own).
    Component numbers depend on the partition alone (numbered by their lowest face), so
    the graph of the entries within the mask, both ways, gives them: in linear passes,
    with a tick between; with `cores`, the search (which holds the GIL) in a worker."""
    tick = tick or no_tick
    keep = entries_within(sub, mask, tick)
    tick()
    ones = np.ones(np.count_nonzero(keep))
    tick()
    g = kept_entries(sub, keep, data=ones, tick=tick)
    del keep
    tick()
    if cores is not None:
        return cores.start(csgraph.connected_components, g, directed=False,
                           size=g.shape[0]).result()[1]
    return csgraph.connected_components(g, directed=False)[1]


# --- joints ---------------------------------------------------------------------------------
def _joint(surface, leaves, parent, node, kind):
    """The ring between `node`'s subtree and its parent's own faces (or, if they do not
    touch, anything outside the subtree)."""
    inside = subtree_mask(leaves, parent, node)
    outside = leaves == parent[node]
    inside_a, inside_b = surface.across(inside)
    outside_a, outside_b = surface.across(outside)
    ring = (inside_a & outside_b) | (inside_b & outside_a)
    del outside_a, outside_b
    if not ring.any():
        ring = inside_a != inside_b
    del inside_a, inside_b
    surface.tick()
    area = surface.area[inside]
    node_centre = (area @ surface.centroid[inside]) / max(area.sum(), 1e-300)
    if not ring.any():
        return Joint(int(node), int(parent[node]), node_centre, np.zeros(3), 0.0, kind)
    w = surface.edge_length[ring]
    w = w / w.sum() if w.sum() > 0 else np.full(len(w), 1.0 / len(w))
    mid = surface.edge_mid[ring]
    centre = w @ mid
    rel = mid - centre
    radius = float(w @ np.linalg.norm(rel, axis=1))
    _, axes = np.linalg.eigh((rel * w[:, None]).T @ rel)
    normal = axes[:, 0]
    toward = node_centre - centre
    if normal @ toward < 0:
        normal = -normal
    if len(mid) < 3 or not np.isfinite(normal).all():
        norm = np.linalg.norm(toward)
        normal = toward / norm if norm > 0 else np.zeros(3)
    return Joint(int(node), int(parent[node]), centre, normal, radius, kind)
