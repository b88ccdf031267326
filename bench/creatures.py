"""Synthetic creatures with known parts: a body and limbs as one closed triangle mesh.

Used by tests, benchmarks and the README demo. Pure numpy/scipy (no bpy).

The surface is the zero level set of a smooth implicit function, the smooth-min union of
a slightly lumpy ellipsoid (the body) and one curved tube per limb, extracted by marching
tetrahedra on a Kuhn (Freudenthal) grid and then relaxed tangentially on the true surface.
Marching tetrahedra on a consistent tetrahedralisation gives, by construction, a closed,
consistently oriented, self-intersection-free manifold; the relaxation only evens out the
slivers it produces, and vertices whose move would fold a triangle stay where they were.
"""

from dataclasses import dataclass

import numpy as np
from scipy import sparse

DEFAULT_RESOLUTION = 42
MAX_LIMBS = 8
MIN_RESOLUTION = 16

_BLEND_RATIO = 0.5  # smooth-min width of a limb's fillet, as a fraction of its radius


@dataclass(frozen=True)
class Creature:
    """A generated creature; ``labels[f]`` is 0 for body faces and i for faces of limb i.

    ``n_parts`` is the number of limbs; every label 0..n_parts occurs.
    """

    vertices: np.ndarray  # (n, 3) float64
    faces: np.ndarray  # (m, 3) int64, counter-clockwise seen from outside
    labels: np.ndarray  # (m,) int64 in 0..n_parts
    n_parts: int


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

    A limb only changes the field within its radius + blend of its axis; points farther than
    ``reach`` beyond that skip it, which leaves the field exact within ``reach`` of the surface.
    """
    if with_gradient:
        value, grad = _body_sdf(points, body, with_gradient=True)
    else:
        value = _body_sdf(points, body)
    for limb in limbs:
        margin = limb.radius + limb.blend + reach
        near = np.all((points > limb.box[0] - margin) & (points < limb.box[1] + margin), axis=1)
        near = np.nonzero(near)[0]
        limb_out = _limb_sdf(points[near], limb, with_gradient)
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


# ---------------------------------------------------------------------------- labels


def _label_faces(vertices, faces, body, limbs):
    """Face labels by the rule in ``make_creature``'s docstring."""
    centroids = vertices[faces].mean(axis=1)
    labels = np.zeros(len(faces), dtype=np.int64)
    if not limbs:
        return labels
    body_dist = _body_sdf(centroids, body)
    limb_dist = np.empty((len(limbs), len(faces)))
    beyond_root = np.empty((len(limbs), len(faces)), dtype=bool)
    for i, limb in enumerate(limbs):
        limb_dist[i], arclength = _limb_sdf(centroids, limb)
        beyond_root[i] = arclength > limb.exit_arclength + 0.5 * limb.blend
    nearest = limb_dist.argmin(axis=0)
    columns = np.arange(len(faces))
    is_limb = beyond_root[nearest, columns] & (limb_dist[nearest, columns] < body_dist)
    labels[is_limb] = nearest[is_limb] + 1
    return labels


# ---------------------------------------------------------------------------- public


def make_creature(
    n_limbs=5,
    seed=0,
    resolution=DEFAULT_RESOLUTION,
    max_bend_degrees=30.0,
    lumpiness=0.03,
    relax_iterations=10,
):
    """A random creature: an ellipsoidal body (radius ~1) with ``n_limbs`` tube limbs.

    Deterministic for a given ``seed``. Limbs stick out 0.6-2 body radii, have radius
    0.12-0.35 (less where neighbours are close), leave the body at well-separated directions
    and curve by up to ``max_bend_degrees`` along their outer part. ``resolution`` is the
    number of grid cells along the longest side of the bounding box; faces grow with its
    square (the default gives ~15k-30k faces for 2-8 limbs); below ~32 the thinnest limbs
    may break apart. The other keywords: maximum limb curvature, amplitude of the body's
    lumps (in body radii), and how many relaxation steps even out the triangles.

    Labels: face f belongs to limb i (label i, numbered in generation order from 1) when,
    with c the centroid of f, (a) limb i is the limb whose tube has the smallest signed
    distance to c, (b) that distance is smaller than the (lumpy) body's, and (c) c projects
    onto limb i's axis beyond the point where the axis leaves the body ellipsoid, plus a
    margin of a quarter of the limb radius (the middle of the fillet). Otherwise body (0).
    """
    if not 0 <= int(n_limbs) <= MAX_LIMBS:
        raise ValueError(f"n_limbs must be between 0 and {MAX_LIMBS}, got {n_limbs}")
    if resolution < MIN_RESOLUTION:
        raise ValueError(f"resolution must be at least {MIN_RESOLUTION}, got {resolution}")
    rng = np.random.default_rng(seed)
    body = _make_body(rng, lumpiness)
    limbs = _make_limbs(int(n_limbs), rng, body, max_bend_degrees)

    # bounding box of all primitives, plus a cell or two so the grid border is outside
    half_extent = np.sqrt((body.rotation**2) @ body.semi_axes**2) + lumpiness
    low, high = -half_extent, half_extent
    for limb in limbs:
        low = np.minimum(low, limb.box[0])
        high = np.maximum(high, limb.box[1])
    spacing = (high - low).max() / resolution
    low, high = low - 2 * spacing, high + 2 * spacing
    counts = np.ceil((high - low) / spacing).astype(int) + 1
    axes = [low[a] + spacing * np.arange(counts[a]) for a in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    values = _field(grid, body, limbs, reach=3.0 * spacing).reshape(counts)
    # already positive there; forcing it guarantees a closed surface whatever the shape
    for axis in range(3):
        border = np.moveaxis(values, axis, 0)
        border[[0, -1]] = np.maximum(border[[0, -1]], spacing)

    vertices, faces = _marching_tetrahedra(values, low, spacing)
    vertices = _relax(vertices, faces, body, limbs, relax_iterations, spacing)
    labels = _label_faces(vertices, faces, body, limbs)
    return Creature(vertices=vertices, faces=faces, labels=labels, n_parts=len(limbs))
