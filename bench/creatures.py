"""Synthetic creatures with known parts: a body and limbs as one closed triangle mesh.

Used by tests, benchmarks and the README demo. Pure numpy/scipy (no bpy).
``make_creature`` builds the easy ones (one curved tube per limb) and, with its keyword
options, harder ones with a ground-truth part tree: limbs of one to three segments bending
at known joints, hands with fingers, a head on a neck, mirror-symmetric bodies, thick and
short limbs; ``hard_creature(i)`` is the i-th of the hard set that issue 11 scores on.

The surface is the zero level set of a smooth implicit function, the smooth-min union of
a slightly lumpy ellipsoid (the body) and one curved tube per limb, extracted by marching
tetrahedra on a Kuhn (Freudenthal) grid and then relaxed tangentially on the true surface.
Marching tetrahedra on a consistent tetrahedralisation gives, by construction, a closed,
consistently oriented, self-intersection-free manifold; the relaxation only evens out the
slivers it produces, and vertices whose move would fold a triangle stay where they were.
"""

from dataclasses import dataclass, replace

import numpy as np
from scipy import sparse

DEFAULT_RESOLUTION = 42
MAX_LIMBS = 8
MIN_RESOLUTION = 16

_BLEND_RATIO = 0.5  # smooth-min width of a limb's fillet, as a fraction of its radius


@dataclass(frozen=True)
class Creature:
    """A generated creature; ``labels[f]`` is 0 for body faces and i for faces of part i.

    ``n_parts`` is the number of parts (limbs, and the head with its neck); every label
    0..n_parts occurs. The finer ground truth is a tree of leaves: leaf 0 is the body,
    every other leaf (a limb segment, a palm, a finger, a neck, a head) has a parent leaf,
    belongs to the part ``leaf_part[leaf]`` and meets its parent around ``joints[leaf]``.
    A mirror-symmetric creature has ``mirror_plane`` = (nx, ny, nz, d), the plane
    n . x = d, and ``mirror_pairs``, the (a, b) part pairs that are each other's images.
    """

    vertices: np.ndarray  # (n, 3) float64
    faces: np.ndarray  # (m, 3) int64, counter-clockwise seen from outside
    labels: np.ndarray  # (m,) int64 in 0..n_parts
    n_parts: int
    leaf_labels: np.ndarray = None  # (m,) int64 leaf of every face
    leaf_parent: np.ndarray = None  # (L,) int64, -1 for the body
    leaf_part: np.ndarray = None  # (L,) int64 level-1 label of every leaf
    leaf_names: tuple = ()
    joints: np.ndarray = None  # (L, 3) joint centres, NaN for the body
    mirror_plane: np.ndarray = None  # (4,) or None
    mirror_pairs: np.ndarray = None  # (k, 2) int64

    @property
    def symmetric(self):
        return self.mirror_plane is not None


@dataclass(frozen=True)
class _Limb:
    """A tube around an axis: straight from a root deep in the body, then a circular arc.

    The arc continues the straight part's tangent, so the tube's surface stays smooth.
    """

    root: np.ndarray  # (3,)
    direction: np.ndarray  # (3,) unit, of the straight part
    bend_side: np.ndarray  # (3,) unit, perpendicular to direction: the way the arc turns
    straight_length: float
    arc_length: float
    bend_angle: float  # radians
    radius: float
    exit_arclength: float  # arc length along the axis where it leaves the body ellipsoid
    blend: float  # smooth-min width joining it to the body
    leaf: int = 0  # the ground-truth leaf its faces belong to

    def sdf(self, points, with_gradient=False):
        return _limb_sdf(points, self, with_gradient)

    @property
    def total_length(self):
        return self.straight_length + self.arc_length

    def axis_points(self, arclength):
        """(k, 3) points of the axis at the given arc lengths from the root."""
        s = np.asarray(arclength, dtype=float)[:, None]
        straight = self.root + np.minimum(s, self.straight_length) * self.direction
        turned = np.maximum(s - self.straight_length, 0.0)
        bend_radius = self.arc_length / max(self.bend_angle, 1e-9)
        angle = turned / bend_radius
        # 2 sin^2(a/2) instead of 1 - cos(a): stays exact for a nearly straight arc
        return (
            straight
            + bend_radius * np.sin(angle) * self.direction
            + bend_radius * 2.0 * np.sin(angle / 2) ** 2 * self.bend_side
        )

    @property
    def box(self):
        """(2, 3) low and high corners of the tube's bounding box."""
        samples = self.axis_points(np.linspace(0.0, self.total_length, 17))
        # the arc's sagitta between samples is far below the margin _field adds to the box
        return np.array([samples.min(axis=0) - self.radius, samples.max(axis=0) + self.radius])


@dataclass(frozen=True)
class _Body:
    rotation: np.ndarray  # (3, 3) columns = ellipsoid axes in world coordinates
    semi_axes: np.ndarray  # (3,)
    lump_waves: np.ndarray  # (k, 3) wave vectors of the lumps, in body coordinates
    lump_phases: np.ndarray  # (k,)
    lumpiness: float


# ---------------------------------------------------------------------------- implicit field


def _row_norm(vectors):
    return np.sqrt(np.einsum("ij,ij->i", vectors, vectors))


def _smooth_min(a, b, k):
    """Polynomial smooth minimum (exact min where |a - b| >= k) and the weight of ``a``.

    The weight is also the derivative with respect to ``a``: grad = w grad(a) + (1-w) grad(b).
    """
    weight = np.clip(0.5 + 0.5 * (b - a) / k, 0.0, 1.0)
    return b * (1.0 - weight) + a * weight - k * weight * (1.0 - weight), weight


def _ellipsoid_sdf(local_points, semi_axes):
    """Approximate signed distance (exact on the surface, gradient ~1 near it) and gradient."""
    scaled = local_points / semi_axes**2
    k0 = np.linalg.norm(local_points / semi_axes, axis=1)
    k1 = np.linalg.norm(scaled, axis=1)
    # the approximation is 0/0 at the centre, whose distance is the smallest semi-axis
    at_centre = k1 < 1e-12
    k0_safe = np.where(at_centre, 1.0, k0)[:, None]
    k1_safe = np.where(at_centre, 1.0, k1)[:, None]
    dist = np.where(at_centre, -semi_axes.min(), k0 * (k0 - 1.0) / k1_safe[:, 0])
    grad_k0 = scaled / k0_safe
    grad_k1 = (scaled / semi_axes**2) / k1_safe
    grad = ((2 * k0_safe - 1) * grad_k0 * k1_safe - k0_safe * (k0_safe - 1) * grad_k1) / k1_safe**2
    return dist, np.where(at_centre[:, None], 0.0, grad)


def _body_sdf(points, body, with_lumps=True, with_gradient=False):
    local = points @ body.rotation
    dist, grad_local = _ellipsoid_sdf(local, body.semi_axes)
    if with_lumps and body.lumpiness > 0:
        phase = local @ body.lump_waves.T + body.lump_phases
        n_waves = len(body.lump_phases)
        dist = dist + body.lumpiness * np.sin(phase).sum(axis=1) / n_waves
        grad_local = grad_local + (body.lumpiness / n_waves) * np.cos(phase) @ body.lump_waves
    return (dist, grad_local @ body.rotation.T) if with_gradient else dist


def _segment_offset(points, start, end):
    """Offset from the closest point of the segment, and that point's position on it (0..1)."""
    direction = end - start
    along = np.clip((points - start) @ direction / (direction @ direction), 0.0, 1.0)
    return points - start - along[:, None] * direction, along


def _limb_sdf(points, limb, with_gradient=False):
    """Signed distance to the tube, and arc length of the closest axis point (or gradient)."""
    joint = limb.root + limb.straight_length * limb.direction
    offset_line, along = _segment_offset(points, limb.root, joint)
    arclength_line = along * limb.straight_length
    if limb.bend_angle < 1e-6:
        tip = joint + limb.arc_length * limb.direction
        offset_arc, along = _segment_offset(points, joint, tip)
        arclength_arc = limb.straight_length + along * limb.arc_length
    else:
        bend_radius = limb.arc_length / limb.bend_angle
        centre = joint + bend_radius * limb.bend_side
        plane_normal = np.cross(limb.direction, limb.bend_side)
        in_plane = points - centre
        in_plane -= (in_plane @ plane_normal)[:, None] * plane_normal
        angle = np.arctan2(in_plane @ limb.direction, -(in_plane @ limb.bend_side))
        radial = _row_norm(in_plane)[:, None]
        on_circle = centre + bend_radius * in_plane / np.maximum(radial, 1e-12)
        tip = limb.axis_points([limb.total_length])[0]
        # off the arc, the nearest point is the end that is nearer in angle
        use_tip = (angle > limb.bend_angle) | (angle < 0.5 * limb.bend_angle - np.pi)
        end = np.where(use_tip[:, None], tip, joint)
        on_arc = ((angle >= 0) & (angle <= limb.bend_angle))[:, None]
        offset_arc = points - np.where(on_arc, on_circle, end)
        arclength_arc = limb.straight_length + bend_radius * np.clip(angle, 0.0, limb.bend_angle)
    dist_line = _row_norm(offset_line)
    dist_arc = _row_norm(offset_arc)
    line_nearer = dist_line <= dist_arc
    dist = np.where(line_nearer, dist_line, dist_arc)
    if with_gradient:
        offset = np.where(line_nearer[:, None], offset_line, offset_arc)
        return dist - limb.radius, offset / np.maximum(dist, 1e-12)[:, None]
    return dist - limb.radius, np.where(line_nearer, arclength_line, arclength_arc)


def _field(points, body, limbs, reach, with_gradient=False):
    """The creature's implicit function (negative inside), optionally with its gradient.

    ``limbs`` are the primitives (tubes, capsules, blobs) joined to the body in turn by a
    smooth minimum. A primitive only changes the field within its box + blend; points
    farther than ``reach`` beyond that skip it, which leaves the field exact within
    ``reach`` of the surface.
    """
    if with_gradient:
        value, grad = _body_sdf(points, body, with_gradient=True)
    else:
        value = _body_sdf(points, body)
    for limb in limbs:
        margin = limb.blend + reach
        low, high = limb.box[0] - margin, limb.box[1] + margin
        # one axis at a time on the survivors: much cheaper than an (n, 3) test per primitive
        near = np.flatnonzero((points[:, 0] > low[0]) & (points[:, 0] < high[0]))
        for axis in (1, 2):
            coordinate = points[near, axis]
            near = near[(coordinate > low[axis]) & (coordinate < high[axis])]
        limb_out = limb.sdf(points[near], with_gradient)
        value[near], weight = _smooth_min(value[near], limb_out[0], limb.blend)
        if with_gradient:
            grad[near] = weight[:, None] * grad[near] + (1.0 - weight)[:, None] * limb_out[1]
    return (value, grad) if with_gradient else value


# ---------------------------------------------------------------------------- random shapes


def _random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def _spread_directions(n, rng):
    """n well-separated unit vectors: a Fibonacci sphere, randomly turned, then repelled."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    phi = i * np.pi * (3.0 - np.sqrt(5.0))
    dirs = np.column_stack([np.sqrt(1 - z**2) * np.cos(phi), np.sqrt(1 - z**2) * np.sin(phi), z])
    dirs = dirs @ _random_rotation(rng).T
    if n > 1:
        # Fibonacci points are unevenly spaced for small n; a short Coulomb relaxation fixes it
        for _ in range(60):
            diff = dirs[:, None, :] - dirs[None, :, :]
            dist = np.linalg.norm(diff, axis=2) + np.eye(n)
            force = (diff / dist[..., None] ** 3).sum(axis=1)
            force -= (force * dirs).sum(axis=1, keepdims=True) * dirs
            dirs = dirs + 0.05 * force / max(1.0, np.abs(force).max())
            dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    dirs = dirs + rng.normal(scale=0.06, size=dirs.shape)
    return dirs / np.linalg.norm(dirs, axis=1, keepdims=True)


def _make_body(rng, lumpiness):
    semi_axes = np.exp(rng.uniform(-0.2, 0.2, size=3))
    semi_axes /= np.prod(semi_axes) ** (1.0 / 3.0)  # body radius (geometric mean) = 1
    n_waves = 3
    waves = rng.normal(size=(n_waves, 3))
    waves *= rng.uniform(1.5, 3.0, size=(n_waves, 1)) / np.linalg.norm(waves, axis=1, keepdims=True)
    return _Body(
        rotation=_random_rotation(rng),
        semi_axes=semi_axes,
        lump_waves=waves,
        lump_phases=rng.uniform(0, 2 * np.pi, size=n_waves),
        lumpiness=float(lumpiness),
    )


def _axis_samples(limb, n=24):
    """Points along the part of the axis outside the body ellipsoid, and their arc lengths."""
    s = np.linspace(limb.exit_arclength, limb.total_length, n)
    return limb.axis_points(s), s


def _limb_clear_of_others(limb, others, body):
    """Whether the tube keeps clear of the other limbs and of the body: a contact would
    add a handle (a loop through two parts), so the surface would no longer be a sphere."""
    points, s = _axis_samples(limb)
    for other in others:
        other_points, _ = _axis_samples(other)
        gap = np.linalg.norm(points[:, None] - other_points[None], axis=2).min()
        if gap < limb.radius + other.radius + max(limb.blend, other.blend) + 0.05:
            return False
    # the tube must not bend back onto the body once it has left it
    far = s >= limb.exit_arclength + 2.0 * limb.radius + limb.blend
    return bool(np.all(_body_sdf(points[far], body) > limb.radius + limb.blend))


def _make_limbs(n_limbs, rng, body, max_bend_degrees):
    if n_limbs == 0:
        return []
    directions = _spread_directions(n_limbs, rng)
    local_dirs = directions @ body.rotation
    axes = body.semi_axes
    attach_local = local_dirs / np.linalg.norm(local_dirs / axes, axis=1, keepdims=True)
    attach = attach_local @ body.rotation.T
    normals = (attach_local / axes**2) @ body.rotation.T
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    spacing = np.linalg.norm(attach[:, None] - attach[None], axis=2) + np.eye(n_limbs) * 1e9
    nearest = spacing.min(axis=1)

    limbs = []
    for i in range(n_limbs):
        # thicker limbs than the neighbours' spacing allows would merge at their roots
        radius_cap = max(0.12, 0.3 * nearest[i]) if n_limbs > 1 else 0.35
        limb = None
        for attempt in range(30):
            radius = min(rng.uniform(0.12, 0.35), radius_cap)
            length = rng.uniform(0.6, 2.0)
            bend_limit = np.radians(max_bend_degrees) if attempt < 20 else 0.0
            bend = rng.uniform(0.0, bend_limit)
            direction = 0.75 * normals[i] + 0.25 * directions[i] + rng.normal(scale=0.08, size=3)
            direction /= np.linalg.norm(direction)
            # root: the deepest point of the chord the axis cuts through the body
            chord = np.linspace(0.1, 1.5, 29)
            depth = chord[np.argmin(_body_sdf(attach[i] - chord[:, None] * direction, body, False))]
            outside = max(length - radius, 0.2)
            bend_at = rng.uniform(0.2, 0.6)
            side = np.cross(direction, rng.normal(size=3))
            candidate = _Limb(
                root=attach[i] - depth * direction,
                direction=direction,
                bend_side=side / np.linalg.norm(side),
                straight_length=float(depth + outside * bend_at),
                arc_length=float(outside * (1.0 - bend_at)),
                bend_angle=float(bend),
                radius=float(radius),
                exit_arclength=float(depth),
                blend=float(_BLEND_RATIO * radius),
            )
            if _limb_clear_of_others(candidate, limbs, body):
                limb = candidate
                break
        if limb is None:
            limb = candidate  # straight by then; straight limbs from spaced roots diverge
        limbs.append(limb)
    return limbs


# ---------------------------------------------------------------------------- marching tetrahedra

# Kuhn tetrahedra of the unit cube: corner 000 to 111 along the three axes in every order.
# Neighbouring cubes agree on their shared faces' diagonals, so the surface closes up.
_PERMUTATIONS = np.array([[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]])
_TET_CORNERS = np.zeros((6, 4, 3), dtype=np.int64)
for _t, _perm in enumerate(_PERMUTATIONS):
    for _step in range(3):
        _TET_CORNERS[_t, _step + 1] = _TET_CORNERS[_t, _step]
        _TET_CORNERS[_t, _step + 1, _perm[_step]] = 1
_TET_EDGES = np.array([[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]])


def _build_case_tables():
    """Per (tetrahedron, inside-corner bitmask): 0/1/2 = nothing/triangle/quad, and its edges.

    Edges are listed counter-clockwise seen from outside (f > 0). The table is oriented with
    the field -1 inside / +1 outside, which is linear over the tetrahedron; the real crossings
    lie in the zero plane of another linear field with the same signs, so the order holds.
    """
    kind = np.zeros((6, 16), dtype=np.int64)
    edges = np.zeros((6, 16, 4), dtype=np.int64)
    edge_index = {tuple(e): n for n, e in enumerate(_TET_EDGES.tolist())}

    def edge_of(a, b):
        return edge_index[(min(a, b), max(a, b))]

    for t in range(6):
        corners = _TET_CORNERS[t].astype(float)
        for case in range(1, 15):
            inside = [v for v in range(4) if case >> v & 1]
            outside = [v for v in range(4) if not case >> v & 1]
            values = np.where([case >> v & 1 for v in range(4)], -1.0, 1.0)
            gradient = np.linalg.solve(corners[1:] - corners[0], values[1:] - values[0])
            if len(inside) == 2:
                (a, b), (c, d) = inside, outside
                ring = [edge_of(a, c), edge_of(a, d), edge_of(b, d), edge_of(b, c)]
            else:
                lone = inside[0] if len(inside) == 1 else outside[0]
                ring = [edge_of(lone, v) for v in range(4) if v != lone]
            points = corners[_TET_EDGES[ring]].mean(axis=1)
            normal = np.cross(points[1] - points[0], points[2] - points[0])
            if normal @ gradient < 0:
                ring = ring[::-1]
            kind[t, case] = len(ring) - 2
            edges[t, case, : len(ring)] = ring
    return kind, edges


_CASE_KIND, _CASE_EDGES = _build_case_tables()


def _marching_tetrahedra(values, origin, spacing):
    """Closed oriented triangle mesh of {values = 0} on a node grid (values > 0 on its border)."""
    values = np.where(values == 0.0, np.finfo(float).tiny, values)  # no node exactly on the surface
    shape = np.array(values.shape)
    inside = values < 0
    n_inside = sum(
        inside[dx : shape[0] - 1 + dx, dy : shape[1] - 1 + dy, dz : shape[2] - 1 + dz].astype(np.int8)
        for dx in (0, 1)
        for dy in (0, 1)
        for dz in (0, 1)
    )
    cube = np.column_stack(np.nonzero((n_inside > 0) & (n_inside < 8)))
    strides = np.array([shape[1] * shape[2], shape[2], 1])
    nodes = (cube @ strides)[:, None, None] + (_TET_CORNERS @ strides)[None]  # (cubes, 6, 4)
    flat_values = values.ravel()
    node_inside = flat_values[nodes] < 0
    case = (node_inside * (1 << np.arange(4))).sum(axis=2)
    tet_type = np.broadcast_to(np.arange(6), case.shape)
    kind = _CASE_KIND[tet_type, case].ravel()
    ring_edges = _CASE_EDGES[tet_type, case].reshape(-1, 4)
    nodes = nodes.reshape(-1, 4)

    def crossing_keys(rows, n_corners):
        ends = nodes[rows[:, None, None], _TET_EDGES[ring_edges[rows, :n_corners]]]
        return ends.min(axis=2) * flat_values.size + ends.max(axis=2)

    tri_rows, quad_rows = np.nonzero(kind == 1)[0], np.nonzero(kind == 2)[0]
    tri_keys, quad_keys = crossing_keys(tri_rows, 3), crossing_keys(quad_rows, 4)
    all_keys = np.concatenate([tri_keys.ravel(), quad_keys.ravel()])
    unique_keys, vertex_of = np.unique(all_keys, return_inverse=True)  # one vertex per crossed edge
    node_a, node_b = np.divmod(unique_keys, flat_values.size)
    value_a, value_b = flat_values[node_a], flat_values[node_b]
    t = value_a / (value_a - value_b)
    pos_a = np.column_stack(np.unravel_index(node_a, values.shape)).astype(float)
    pos_b = np.column_stack(np.unravel_index(node_b, values.shape)).astype(float)
    vertices = origin + spacing * (pos_a + t[:, None] * (pos_b - pos_a))

    triangles = vertex_of[: tri_keys.size].reshape(-1, 3)
    quads = vertex_of[tri_keys.size :].reshape(-1, 4)
    # split each (planar, convex) quad along its shorter diagonal
    diag_ac = np.linalg.norm(vertices[quads[:, 0]] - vertices[quads[:, 2]], axis=1)
    diag_bd = np.linalg.norm(vertices[quads[:, 1]] - vertices[quads[:, 3]], axis=1)
    split_ac = (diag_ac <= diag_bd)[:, None]
    first = np.where(split_ac, quads[:, [0, 1, 2]], quads[:, [0, 1, 3]])
    second = np.where(split_ac, quads[:, [0, 2, 3]], quads[:, [1, 2, 3]])
    faces = np.concatenate([triangles, first, second]).astype(np.int64)
    return vertices, faces


# ---------------------------------------------------------------------------- relaxation


def _face_normals(vertices, faces):
    corners = vertices[faces]
    return np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])


def _relax(vertices, faces, body, limbs, iterations, spacing):
    """Tangential umbrella smoothing, each step projected back onto the implicit surface.

    Vertices whose move would turn a triangle against the surface normal stay where they
    were, so the relaxation never folds the mesh over itself.
    """
    n = len(vertices)
    directed = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    # in a closed oriented mesh every edge appears once per direction: symmetric adjacency
    adjacency = sparse.csr_matrix((np.ones(len(directed)), (directed[:, 0], directed[:, 1])), shape=(n, n))
    degree = np.asarray(adjacency.sum(axis=1)).ravel()
    reach = 3.0 * spacing

    def unit(vectors):
        return vectors / np.maximum(np.linalg.norm(vectors, axis=1, keepdims=True), 1e-300)

    def folded(points, normals):
        return (_face_normals(points, faces) * normals[faces].sum(axis=1)).sum(axis=1) <= 0

    normals = unit(_field(vertices, body, limbs, reach, with_gradient=True)[1])
    was_folded = folded(vertices, normals)
    for _ in range(iterations):
        move = adjacency @ vertices / degree[:, None] - vertices
        move -= (move * normals).sum(axis=1, keepdims=True) * normals
        moved = vertices + 0.5 * move
        value, grad = _field(moved, body, limbs, reach, with_gradient=True)
        newton = value[:, None] * grad / np.maximum((grad**2).sum(axis=1, keepdims=True), 1e-300)
        moved = moved - np.clip(newton, -0.5 * spacing, 0.5 * spacing)
        moved_normals = unit(grad)  # taken a hair off the surface: plenty for a direction
        for _undo in range(20):
            newly_folded = folded(moved, moved_normals) & ~was_folded
            if not newly_folded.any():
                break
            stay = np.unique(faces[newly_folded])
            moved[stay], moved_normals[stay] = vertices[stay], normals[stay]
        else:
            break  # folds keep spreading: the mesh is as relaxed as it safely gets
        vertices, normals = moved, moved_normals
        was_folded = folded(vertices, normals)
    return vertices



# ---------------------------------------------------------------------------- part trees
#
# The harder creatures are built from two more primitives: capsules (a tube between two
# points whose radius changes linearly, with round ends) chained into limbs of one to
# three segments that bend at their joints, and blobs (ellipsoids) for heads and palms.
# Every primitive belongs to one ground-truth leaf; leaves form a tree under the body
# (leaf 0) and each leaf belongs to one level-1 part (a whole limb, the head with its neck).


@dataclass(frozen=True)
class _Capsule:
    start: np.ndarray  # (3,)
    end: np.ndarray  # (3,)
    start_radius: float
    end_radius: float
    blend: float
    leaf: int
    exit_arclength: float = 0.0  # for a limb's first segment: where its axis leaves the body

    @property
    def radius(self):
        return max(self.start_radius, self.end_radius)

    @property
    def box(self):
        ends = np.array([self.start, self.end])
        return np.array([ends.min(axis=0) - self.radius, ends.max(axis=0) + self.radius])

    def sdf(self, points, with_gradient=False):
        """Distance to the tapered tube (exact for equal radii; close for a gentle taper),
        and the arc length of the closest axis point (or the gradient)."""
        offset, along = _segment_offset(points, self.start, self.end)
        dist = _row_norm(offset)
        radius = self.start_radius + along * (self.end_radius - self.start_radius)
        if with_gradient:
            return dist - radius, offset / np.maximum(dist, 1e-12)[:, None]
        return dist - radius, along * np.linalg.norm(self.end - self.start)

    def samples(self, n=12):
        """(n, 3) axis points and (n,) radii."""
        t = np.linspace(0.0, 1.0, n)
        points = self.start + t[:, None] * (self.end - self.start)
        return points, self.start_radius + t * (self.end_radius - self.start_radius)


@dataclass(frozen=True)
class _Blob:
    centre: np.ndarray  # (3,)
    rotation: np.ndarray  # (3, 3) columns = ellipsoid axes
    semi_axes: np.ndarray  # (3,)
    blend: float
    leaf: int
    exit_arclength: float = 0.0

    @property
    def radius(self):
        return float(self.semi_axes.max())

    @property
    def box(self):
        half = np.sqrt((self.rotation**2) @ self.semi_axes**2)
        return np.array([self.centre - half, self.centre + half])

    def sdf(self, points, with_gradient=False):
        dist, grad = _ellipsoid_sdf((points - self.centre) @ self.rotation, self.semi_axes)
        if with_gradient:
            return dist, grad @ self.rotation.T
        return dist, np.zeros(len(points))

    def samples(self, n=12):
        return self.centre[None], np.array([self.semi_axes.max()])


@dataclass(frozen=True)
class _Leaf:
    name: str  # within its part: "segment 2", "palm", "finger 3", "neck", "head"
    parent: int  # leaf index (0 = the body)
    part: int  # level-1 label
    joint: np.ndarray  # (3,) centre of the joint with the parent (NaN for the body)


def _mirror_matrix(normal):
    return np.eye(3) - 2.0 * np.outer(normal, normal)


def _unit(v):
    return v / np.linalg.norm(v)


def _perpendicular(direction, rng, in_plane_normal=None):
    """A random unit vector perpendicular to ``direction`` (and lying in the plane of
    ``in_plane_normal`` when given: a limb on the mirror plane bends within it)."""
    if in_plane_normal is not None:
        side = np.cross(in_plane_normal, direction)
        return _unit(side) * (1.0 if rng.uniform() < 0.5 else -1.0)
    side = np.cross(direction, rng.normal(size=3))
    return _unit(side)


def _rotate_towards(direction, side, angle):
    return np.cos(angle) * direction + np.sin(angle) * side


def _spread_mirrored(n_pairs, n_on_plane, fixed, rng, iterations=80):
    """Well-separated unit directions in body coordinates (mirror plane x = 0): ``n_pairs``
    with x > 0 (their mirror images are the other side's limbs), ``n_on_plane`` with x = 0,
    kept apart from each other, from every mirror image and from the ``fixed`` ones."""
    free = rng.normal(size=(n_pairs + n_on_plane, 3))
    free[:n_pairs, 0] = np.abs(free[:n_pairs, 0]) + 0.3
    free[n_pairs:, 0] = 0.0
    free /= np.linalg.norm(free, axis=1, keepdims=True)
    flip = np.array([-1.0, 1.0, 1.0])
    for _ in range(iterations):
        others = np.concatenate([free, free[:n_pairs] * flip, fixed.reshape(-1, 3)])
        diff = free[:, None, :] - others[None, :, :]
        dist = np.linalg.norm(diff, axis=2)
        dist[np.arange(len(free)), np.arange(len(free))] = np.inf
        force = (diff / np.maximum(dist, 1e-3)[..., None] ** 3).sum(axis=1)
        force -= (force * free).sum(axis=1, keepdims=True) * free
        free = free + 0.05 * force / max(1.0, np.abs(force).max())
        free[n_pairs:, 0] = 0.0
        free[:n_pairs, 0] = np.maximum(free[:n_pairs, 0], 0.15)
        free /= np.linalg.norm(free, axis=1, keepdims=True)
    return free


def _attachment(body, local_direction):
    """Where a ray from the centre along ``local_direction`` (body coordinates) meets the
    body ellipsoid, and the outward normal there, both in world coordinates."""
    axes = body.semi_axes
    local = local_direction / np.linalg.norm(local_direction / axes)
    normal = _unit((local / axes**2) @ body.rotation.T)
    return local @ body.rotation.T, normal


def _root_depth(body, attach, direction):
    chord = np.linspace(0.1, 1.5, 29)
    return chord[np.argmin(_body_sdf(attach - chord[:, None] * direction, body, False))]


def _exit_point(primitive, inside_sdf):
    """First axis point of a capsule (from its start) outside the surface ``inside_sdf``."""
    points, _ = primitive.samples(64)
    outside = np.flatnonzero(inside_sdf(points) >= 0)
    return points[outside[0]] if len(outside) else points[-1]


def _build_limb(rng, body, part, first_leaf, attach, direction, radius, outside_length,
                n_segments, bend, fingers, plane_normal):
    """Capsule chain (and hand) of one limb: (primitives, leaves)."""
    depth = _root_depth(body, attach, direction)
    root = attach - depth * direction
    shares = rng.uniform(0.7, 1.3, size=n_segments)
    lengths = outside_length * shares / shares.sum()
    lengths[0] += depth
    tip_radius = radius * rng.uniform(0.7, 0.9)
    cumulative = np.cumsum(lengths)
    radii = radius + (tip_radius - radius) * np.r_[0.0, cumulative] / cumulative[-1]
    radii[0] = radius  # the root stays at full radius inside the body
    prims, leaves = [], []
    point, heading = root, direction
    for k in range(n_segments):
        if k > 0:  # bend at the joint, about a fresh random axis (within the mirror plane on it)
            angle = bend * rng.uniform(0.5, 1.0)
            heading = _unit(_rotate_towards(heading, _perpendicular(heading, rng, plane_normal), angle))
        end = point + lengths[k] * heading
        leaf = first_leaf + k
        capsule = _Capsule(point, end, float(radii[k]), float(radii[k + 1]),
                           blend=float((_BLEND_RATIO if k == 0 else 0.3) * radii[k]), leaf=leaf,
                           exit_arclength=float(depth) if k == 0 else 0.0)
        joint = _exit_point(capsule, lambda q: _body_sdf(q, body, False)) if k == 0 else point
        prims.append(capsule)
        leaves.append(_Leaf(f"segment {k + 1}", 0 if k == 0 else leaf - 1, part, joint))
        point = end
    if fingers:
        wrist_radius = float(radii[-1])
        finger_radius = max(0.42 * wrist_radius, 0.1)
        gap = 2.6 * finger_radius + 0.05  # centre spacing at the roots: clear of each other
        palm_length = 1.3 * wrist_radius
        palm_width = max(1.2 * wrist_radius, 0.5 * (fingers - 1) * gap / 0.8 + finger_radius)
        across = _perpendicular(heading, rng, plane_normal)
        if plane_normal is not None:  # a hand on the mirror plane spreads across it
            across = _unit(np.cross(heading, across))
        thickness_axis = np.cross(heading, across)
        centre = point + 0.6 * palm_length * heading
        palm = _Blob(centre, np.column_stack([heading, across, thickness_axis]),
                     np.array([palm_length, palm_width, 0.6 * wrist_radius]),
                     blend=0.3 * wrist_radius, leaf=first_leaf + n_segments)
        palm_leaf = first_leaf + n_segments
        prims.append(palm)
        leaves.append(_Leaf("palm", palm_leaf - 1, part, centre - palm_length * heading))
        offsets = np.linspace(-0.8, 0.8, fingers) * (palm_width - finger_radius) if fingers > 1 else np.zeros(1)
        for j, offset in enumerate(offsets):
            fan = 0.5 * offset / max(palm_width, 1e-9)  # fingers splay out a little
            finger_dir = _unit(_rotate_towards(heading, across, fan))
            start = centre + offset * across
            length = palm_length + finger_radius * rng.uniform(2.5, 4.5)
            finger = _Capsule(start, start + length * finger_dir, finger_radius, 0.85 * finger_radius,
                              blend=0.3 * finger_radius, leaf=palm_leaf + 1 + j)
            prims.append(finger)
            joint = _exit_point(finger, lambda q: palm.sdf(q)[0])
            leaves.append(_Leaf(f"finger {j + 1}", palm_leaf, part, joint))
    return prims, leaves


def _build_head(rng, body, part, first_leaf, attach, direction, neck_radius, plane_normal):
    """A neck (a capsule thinner than the head) and an ellipsoidal head on it."""
    depth = _root_depth(body, attach, direction)
    head_radius = rng.uniform(max(1.5 * neck_radius, 0.35), 0.6)
    semi_axes = head_radius * np.array([rng.uniform(1.0, 1.25), 1.0, rng.uniform(0.85, 1.0)])
    neck_length = rng.uniform(0.15, 0.45) + _BLEND_RATIO * neck_radius  # visible, body to head
    centre = attach + (neck_length + semi_axes[0]) * direction
    neck = _Capsule(attach - depth * direction, centre, float(neck_radius), float(neck_radius),
                    blend=float(_BLEND_RATIO * neck_radius), leaf=first_leaf,
                    exit_arclength=float(depth))
    up = _perpendicular(direction, rng, plane_normal)
    rotation = np.column_stack([direction, up, np.cross(direction, up)])
    head = _Blob(centre, rotation, semi_axes, blend=0.35 * neck_radius, leaf=first_leaf + 1)
    neck_joint = _exit_point(neck, lambda q: _body_sdf(q, body, False))
    head_joint = centre - semi_axes[0] * direction
    leaves = [_Leaf("neck", 0, part, neck_joint), _Leaf("head", first_leaf, part, head_joint)]
    return [neck, head], leaves


def _mirrored(prims, leaves, mirror, leaf_shift, part):
    """The mirror image of a limb's primitives and leaves, as a new part."""
    def flip(v):
        return mirror @ v

    new_prims = []
    for p in prims:
        if isinstance(p, _Capsule):
            new_prims.append(_Capsule(flip(p.start), flip(p.end), p.start_radius, p.end_radius,
                                      p.blend, p.leaf + leaf_shift, p.exit_arclength))
        else:
            new_prims.append(_Blob(flip(p.centre), mirror @ p.rotation, p.semi_axes, p.blend,
                                   p.leaf + leaf_shift, p.exit_arclength))
    new_leaves = [_Leaf(leaf.name, leaf.parent + leaf_shift if leaf.parent > 0 else 0, part,
                        flip(leaf.joint)) for leaf in leaves]
    return new_prims, new_leaves


def _limb_samples(prims):
    points, radii = zip(*(p.samples() for p in prims))
    return np.concatenate(points), np.concatenate(radii)


def _tree_clear(prims, leaves, placed, body, first_leaf):
    """Whether a new limb keeps clear of the placed ones, of the body beyond its root and
    of itself (segments two apart; fingers of one hand): any contact would add a handle."""
    points, radii = _limb_samples(prims)
    outside = _body_sdf(points, body, False) > 0
    margin = max(p.blend for p in prims) + 0.05
    for other in placed:
        other_points, other_radii = _limb_samples(other)
        gap = np.linalg.norm(points[outside][:, None] - other_points[None], axis=2)
        if np.any(gap < radii[outside][:, None] + other_radii[None] + margin):
            return False
    root = prims[0]
    far = np.array([], dtype=bool)
    for p in prims:
        pts, rad = p.samples()
        if p is root:
            far = np.linalg.norm(pts - root.start, axis=1) >= root.exit_arclength + 2 * rad + root.blend
            pts, rad = pts[far], rad[far]
        if len(pts) and np.any(_body_sdf(pts, body, False) < rad + p.blend):
            return False
    parent_of = {first_leaf + i: leaf.parent for i, leaf in enumerate(leaves)}
    palms = {p.leaf for p in prims if isinstance(p, _Blob)}
    for i, a in enumerate(prims):
        for b in prims[i + 1:]:
            # A finger starts inside its palm, less than a wrist radius beyond the last
            # segment's end: it meets that segment only inside the palm (without this,
            # every hand failed the check and its limb fell back to straight segments).
            via_palm = {parent_of.get(parent_of.get(x.leaf)) for x in (a, b)
                        if parent_of.get(x.leaf) in palms}
            related = (parent_of.get(a.leaf) == b.leaf or parent_of.get(b.leaf) == a.leaf
                       or a.leaf == b.leaf or a.leaf in via_palm or b.leaf in via_palm)
            siblings = parent_of.get(a.leaf) == parent_of.get(b.leaf)
            if related or isinstance(a, _Blob) or isinstance(b, _Blob):
                continue  # blobs (heads, palms) are checked whole against the other limbs
            pa, ra = a.samples()
            pb, rb = b.samples()
            if siblings:  # fingers touch only inside their palm
                keep_a, keep_b = slice(len(pa) // 3, None), slice(len(pb) // 3, None)
                pa, ra, pb, rb = pa[keep_a], ra[keep_a], pb[keep_b], rb[keep_b]
            gap = np.linalg.norm(pa[:, None] - pb[None], axis=2)
            if np.any(gap < ra[:, None] + rb[None] + 0.5 * margin):
                return False
    return True


def _make_tree(n_limbs, rng, body, head, symmetric, segments, fingers, limb_radius,
               limb_length, max_bend_degrees):
    """Primitives, leaves and mirror pairs of a creature with a part tree."""
    n_pairs, n_on_plane = (n_limbs // 2, n_limbs % 2) if symmetric else (0, 0)
    plane = body.rotation[:, 0] if symmetric else None
    if symmetric:
        head_dir = _unit(np.array([0.0, 1.0, rng.uniform(-0.2, 0.6)])) if head else np.zeros((0, 3))
        fixed = np.asarray(head_dir).reshape(-1, 3)
        dirs = _spread_mirrored(n_pairs, n_on_plane, fixed, rng)
        local_dirs = np.concatenate([fixed, dirs])
    else:
        local_dirs = _spread_directions(n_limbs + int(head), rng) @ body.rotation
    world = [_attachment(body, d) for d in local_dirs]
    attach = np.array([a for a, _ in world])
    # spacing to the nearest other root, mirror images included
    mirror = _mirror_matrix(plane) if symmetric else np.eye(3)
    every_root = np.concatenate([attach, attach @ mirror.T]) if symmetric else attach
    gaps = np.linalg.norm(attach[:, None] - every_root[None], axis=2)
    gaps[gaps < 1e-9] = np.inf
    nearest = gaps.min(axis=1) if len(every_root) > 1 else np.full(len(attach), np.inf)

    prims_of, leaves_of, pairs = [], [], []
    next_leaf, part = 1, 0
    seg_lo, seg_hi = (segments, segments) if np.isscalar(segments) else segments
    fin_lo, fin_hi = (fingers, fingers) if np.isscalar(fingers) else fingers
    for i, (point, normal) in enumerate(world):
        is_head = head and i == 0
        on_plane = symmetric and (is_head or i >= int(head) + n_pairs)
        plane_normal = plane if on_plane else None
        cap = max(0.12, 0.3 * nearest[i])
        candidate = None
        for attempt in range(30):
            straight = attempt >= 20
            noise = rng.normal(scale=0.08, size=3)
            if plane_normal is not None:
                noise -= (noise @ plane_normal) * plane_normal
            direction = _unit(0.75 * normal + 0.25 * _unit(point) + noise)
            part_no = part + 1
            if is_head:
                radius = min(rng.uniform(0.18, 0.32), cap)
                prims, leaves = _build_head(rng, body, part_no, next_leaf, point, direction,
                                            radius, plane_normal)
            else:
                radius = min(rng.uniform(*limb_radius), cap)
                length = rng.uniform(limb_length[0] * radius, max(limb_length[1] * radius,
                                                                 limb_length[0] * radius))
                length = min(length, 2.2)
                n_seg = int(rng.integers(seg_lo, seg_hi + 1))
                n_fing = int(rng.integers(fin_lo, fin_hi + 1))
                bend = 0.0 if straight else np.radians(max_bend_degrees)
                prims, leaves = _build_limb(rng, body, part_no, next_leaf, point, direction, radius,
                                            length, n_seg, bend, n_fing, plane_normal)
            others = list(prims_of)
            mirror_copy = None
            if symmetric and not on_plane:
                mirror_copy = _mirrored(prims, leaves, mirror, len(leaves), part_no + 1)
                others = others + [mirror_copy[0]]
            if _tree_clear(prims, leaves, others, body, next_leaf):
                candidate = (prims, leaves, mirror_copy)
                break
        if candidate is None:
            candidate = (prims, leaves, mirror_copy)  # straight by then: spaced roots diverge
        prims, leaves, mirror_copy = candidate
        prims_of.append(prims)
        leaves_of.append(leaves)
        next_leaf += len(leaves)
        part += 1
        if mirror_copy is not None:
            prims_of.append(mirror_copy[0])
            leaves_of.append(mirror_copy[1])
            next_leaf += len(leaves)
            part += 1
            pairs.append((part - 1, part))
    return ([p for group in prims_of for p in group], [leaf for group in leaves_of for leaf in group],
            pairs)


def _symmetric_body(body):
    """The same body with lumps made mirror-symmetric about its local x = 0 plane: every
    wave gets a twin with its x component negated (x -> -x swaps the two)."""
    twins = body.lump_waves * np.array([-1.0, 1.0, 1.0])
    return _Body(body.rotation, body.semi_axes, np.concatenate([body.lump_waves, twins]),
                 np.concatenate([body.lump_phases, body.lump_phases]), body.lumpiness)


# ---------------------------------------------------------------------------- labels


def _label_faces(vertices, faces, body, primitives):
    """Leaf of every face by the rule in ``make_creature``'s docstring."""
    centroids = vertices[faces].mean(axis=1)
    labels = np.zeros(len(faces), dtype=np.int64)
    if not primitives:
        return labels
    body_dist = _body_sdf(centroids, body)
    dist = np.empty((len(primitives), len(faces)))
    beyond_root = np.empty((len(primitives), len(faces)), dtype=bool)
    for i, primitive in enumerate(primitives):
        dist[i], arclength = primitive.sdf(centroids)
        beyond_root[i] = (primitive.exit_arclength == 0) | (
            arclength > primitive.exit_arclength + 0.5 * primitive.blend)
    nearest = dist.argmin(axis=0)
    columns = np.arange(len(faces))
    in_part = beyond_root[nearest, columns] & (dist[nearest, columns] < body_dist)
    leaf_of = np.array([p.leaf for p in primitives])
    labels[in_part] = leaf_of[nearest[in_part]]
    return labels


# ---------------------------------------------------------------------------- public

# The harder creatures of issue 11 (see hard_creature).
HARD_LIMB_RADIUS = (0.15, 0.5)  # up to half the body's radius
HARD_LIMB_LENGTH = (1.5, 6.0)  # outside the body, in units of the limb's own radius
MAX_RESOLUTION = 80


def make_creature(
    n_limbs=5,
    seed=0,
    resolution=None,
    max_bend_degrees=30.0,
    lumpiness=0.03,
    relax_iterations=10,
    *,
    head=False,
    symmetric=False,
    segments=None,
    fingers=0,
    limb_radius=None,
    limb_length=None,
):
    """A random creature: an ellipsoidal body (radius ~1) with ``n_limbs`` tube limbs.

    Deterministic for a given ``seed``. With only the positional arguments, limbs stick
    out 0.6-2 body radii, have radius 0.12-0.35 (less where neighbours are close), leave
    the body at well-separated directions and curve smoothly by up to ``max_bend_degrees``
    along their outer part. ``resolution`` is the number of grid cells along the longest
    side of the bounding box (default 42 for these); faces grow with its square (~15k-30k
    faces for 2-8 limbs); below ~32 the thinnest limbs may break apart. The other keywords:
    maximum limb curvature, amplitude of the body's lumps (in body radii), and how many
    relaxation steps even out the triangles.

    Any of the keyword-only options builds a creature with a part tree instead:
    ``head`` adds a head (an ellipsoid thicker than its neck) on a neck as one more part;
    ``symmetric`` makes the body and the parts mirror images about a plane through the
    body's centre (pairs of limbs; an odd limb and the head lie on the plane);
    ``segments`` (an int or a (low, high) range) splits each limb into capsules that bend
    by half to all of ``max_bend_degrees`` at every joint; ``fingers`` (an int or range)
    ends each limb in a palm with that many fingers; ``limb_radius`` = (low, high) in body
    radii (default 0.12-0.35) and ``limb_length`` = (low, high), the length outside the
    body in units of the limb's own radius (default 1.5-8, at most 2.2 body radii). The
    default resolution then resolves the thinnest primitive (up to MAX_RESOLUTION).

    Labels: face f belongs to leaf j when, with c the centroid of f, (a) one of leaf j's
    primitives is the one with the smallest signed distance to c, (b) that distance is
    smaller than the (lumpy) body's, and (c) for a primitive rooted in the body, c
    projects onto its axis beyond the point where the axis leaves the body ellipsoid, plus
    a margin of a quarter of the limb radius (the middle of the fillet). Otherwise body (0).
    A limb without a tree is one leaf; ``labels`` is the part of each face's leaf.
    """
    if not 0 <= int(n_limbs) <= MAX_LIMBS:
        raise ValueError(f"n_limbs must be between 0 and {MAX_LIMBS}, got {n_limbs}")
    if resolution is not None and resolution < MIN_RESOLUTION:
        raise ValueError(f"resolution must be at least {MIN_RESOLUTION}, got {resolution}")
    tree = head or symmetric or segments is not None or np.any(fingers) \
        or limb_radius is not None or limb_length is not None
    rng = np.random.default_rng(seed)
    body = _make_body(rng, lumpiness)
    pairs = np.zeros((0, 2), np.int64)
    mirror_plane = None
    if not tree:
        primitives = _make_limbs(int(n_limbs), rng, body, max_bend_degrees)
        primitives = [replace(limb, leaf=i + 1) for i, limb in enumerate(primitives)]
        leaves = [_Leaf("limb", 0, i + 1, limb.axis_points([limb.exit_arclength])[0])
                  for i, limb in enumerate(primitives)]
    else:
        if symmetric:
            body = _symmetric_body(body)
            mirror_plane = np.r_[body.rotation[:, 0], 0.0]
        primitives, leaves, pair_list = _make_tree(
            int(n_limbs), rng, body, bool(head), bool(symmetric), 1 if segments is None else segments,
            fingers, limb_radius or (0.12, 0.35), limb_length or (1.5, 8.0), max_bend_degrees)
        pairs = np.array(pair_list, np.int64).reshape(-1, 2)
    leaves = [_Leaf("body", -1, 0, np.full(3, np.nan))] + leaves

    # bounding box of all primitives, plus a cell or two so the grid border is outside
    half_extent = np.sqrt((body.rotation**2) @ body.semi_axes**2) + lumpiness
    low, high = -half_extent, half_extent
    for primitive in primitives:
        low = np.minimum(low, primitive.box[0])
        high = np.maximum(high, primitive.box[1])
    if resolution is None:
        resolution = DEFAULT_RESOLUTION
        if tree and primitives:
            thinnest = min(min(p.semi_axes.min() if isinstance(p, _Blob) else
                               min(p.start_radius, p.end_radius) for p in primitives), 1.0)
            resolution = int(np.clip(np.ceil((high - low).max() / thinnest),
                                     DEFAULT_RESOLUTION, MAX_RESOLUTION))
    spacing = (high - low).max() / resolution
    low, high = low - 2 * spacing, high + 2 * spacing
    counts = np.ceil((high - low) / spacing).astype(int) + 1
    axes = [low[a] + spacing * np.arange(counts[a]) for a in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    values = _field(grid, body, primitives, reach=3.0 * spacing).reshape(counts)
    # already positive there; forcing it guarantees a closed surface whatever the shape
    for axis in range(3):
        border = np.moveaxis(values, axis, 0)
        border[[0, -1]] = np.maximum(border[[0, -1]], spacing)

    vertices, faces = _marching_tetrahedra(values, low, spacing)
    vertices = _relax(vertices, faces, body, primitives, relax_iterations, spacing)
    leaf_labels = _label_faces(vertices, faces, body, primitives)
    leaf_part = np.array([leaf.part for leaf in leaves], np.int64)
    return Creature(
        vertices=vertices,
        faces=faces,
        labels=leaf_part[leaf_labels],
        n_parts=int(leaf_part.max()),
        leaf_labels=leaf_labels,
        leaf_parent=np.array([leaf.parent for leaf in leaves], np.int64),
        leaf_part=leaf_part,
        leaf_names=tuple(leaf.name for leaf in leaves),
        joints=np.array([leaf.joint for leaf in leaves], np.float64),
        mirror_plane=mirror_plane,
        mirror_pairs=pairs,
    )


def hard_creature(index, resolution=None):
    """The ``index``-th creature of the hard set (issue 11): 2-8 limbs (cycling), limbs
    0.15-0.5 body radii thick and 1.5-6 of their own radii long, one to three segments
    bending up to 50 degrees at their joints, a head on a neck on every other one, and
    mirror-symmetric bodies on three in four."""
    return make_creature(
        n_limbs=2 + index % 7, seed=1000 + index, resolution=resolution, max_bend_degrees=50.0,
        head=index % 2 == 0, symmetric=index % 4 != 3, segments=(1, 3),
        limb_radius=HARD_LIMB_RADIUS, limb_length=HARD_LIMB_LENGTH)
