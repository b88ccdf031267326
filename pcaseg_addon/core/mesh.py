"""Input checking and face geometry for meshes made of polygons of any size."""

from dataclasses import dataclass, field

import numpy as np

from .cores import by_slices, flatnonzero, no_tick, take_rows


class MeshError(ValueError):
    """The mesh cannot be decomposed; the message says why in words a user understands."""


@dataclass
class PolygonMesh:
    """Polygons stored flat: face f uses corners face_start[f] .. face_start[f+1]-1."""

    vertices: np.ndarray  # (n, 3) float64
    corner_vertex: np.ndarray  # (c,) int64
    face_start: np.ndarray  # (m + 1,) int64
    messages: list = field(default_factory=list)

    @property
    def n_faces(self):
        return len(self.face_start) - 1

    @property
    def face_size(self):
        return np.diff(self.face_start)

    @property
    def corner_face(self):
        return _corner_face(self.face_start)

    @property
    def corner_next(self):
        """Index of the next corner around the same face (wrapping to the face's first)."""
        return _corner_next(self.face_start)

    def with_vertices(self, vertices):
        return PolygonMesh(vertices, self.corner_vertex, self.face_start, self.messages)


def _uniform_size(face_start):
    """k when every face has k corners, else None."""
    sizes = np.diff(face_start)
    return int(sizes[0]) if len(sizes) and sizes[0] > 0 and np.all(sizes == sizes[0]) else None


def _corner_face(face_start):
    """The face of every corner."""
    k = _uniform_size(face_start)
    if k is not None:
        return np.arange(face_start[-1]) // k
    return np.repeat(np.arange(len(face_start) - 1), np.diff(face_start))


def _corner_next(face_start):
    """The next corner around the same face, wrapping to the face's first."""
    nxt = np.arange(1, face_start[-1] + 1)
    k = _uniform_size(face_start)
    if k is not None:
        nxt[k - 1::k] -= k
    else:
        nxt[face_start[1:] - 1] = face_start[:-1]
    return nxt


def flatten_faces(faces, face_sizes=None):
    """(corner_vertex, face_start) from an (m, k) int array, a sequence of index sequences,
    or a flat corner array with the number of corners of each face in `face_sizes`."""
    if face_sizes is not None:
        sizes = np.asarray(face_sizes, dtype=np.int64).ravel()
        flat = np.asarray(faces).ravel()
        if (sizes.size and sizes.min() < 0) or sizes.sum() != flat.size:
            raise MeshError("The face sizes do not add up to the number of face corners.")
        face_start = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        if flat.size and not np.issubdtype(flat.dtype, np.integer):
            raise MeshError("Face indices must be whole numbers.")
        return flat.astype(np.int64), face_start
    if isinstance(faces, np.ndarray) and faces.ndim == 2:
        if faces.shape[0] and not np.issubdtype(faces.dtype, np.integer):
            if not np.all(np.isfinite(faces)) or np.any(faces != np.round(faces)):
                raise MeshError("Face indices must be whole numbers.")
        m, k = faces.shape
        return faces.astype(np.int64).ravel(), np.arange(m + 1, dtype=np.int64) * k
    try:
        polys = [np.asarray(p).ravel() for p in faces]
    except TypeError as exc:
        raise MeshError("Faces must be a list of vertex-index lists.") from exc
    sizes = np.fromiter((len(p) for p in polys), dtype=np.int64, count=len(polys))
    face_start = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    if not len(polys):
        return np.zeros(0, np.int64), face_start
    flat = np.concatenate(polys)
    if flat.size and not np.issubdtype(flat.dtype, np.integer):
        try:
            as_float = flat.astype(np.float64)
        except (TypeError, ValueError) as exc:
            raise MeshError("Face indices must be whole numbers.") from exc
        if not np.all(np.isfinite(as_float)) or np.any(as_float != np.round(as_float)):
            raise MeshError("Face indices must be whole numbers.")
    return flat.astype(np.int64), face_start


def prepare_mesh(vertices, faces, face_sizes=None, tick=None):
    """Check the input and return a welded PolygonMesh for the analysis, and per-face validity.

    Faces with fewer than 3 distinct vertices are kept out of the analysis (``valid`` False);
    they get the label of the nearest valid face afterwards. Vertices at identical positions
    are welded for the analysis only, so that triangle soups become connected surfaces.
    `tick()` is called between the steps.
    """
    tick = tick or no_tick
    try:
        vertices = np.asarray(vertices, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise MeshError("Vertex coordinates must be numbers.") from exc
    if vertices.ndim != 2 or (vertices.size and vertices.shape[1] != 3):
        raise MeshError(f"Vertices must be an (n, 3) array, got shape {vertices.shape}.")
    corner_vertex, face_start = flatten_faces(faces, face_sizes)
    tick()
    m = len(face_start) - 1
    if m == 0:
        raise MeshError("The mesh has no faces: there is nothing to decompose.")
    if np.any(np.diff(face_start) == 0):
        raise MeshError("Some faces have no vertices.")
    if len(vertices) == 0:
        raise MeshError("The mesh has faces but no vertices.")
    if corner_vertex.size and (corner_vertex.min() < 0 or corner_vertex.max() >= len(vertices)):
        raise MeshError(
            f"Some faces refer to vertices that do not exist (indices must be 0..{len(vertices) - 1})."
        )
    tick()
    messages = []
    used = np.zeros(len(vertices), bool)
    used[corner_vertex] = True
    bad_coords = ~np.all(np.isfinite(vertices), axis=1)
    if bad_coords[used].any():
        raise MeshError(
            f"{int(bad_coords[used].sum())} vertices have NaN or infinite coordinates; "
            "fix or delete them before decomposing."
        )
    loose = int((~used).sum())
    if loose:
        messages.append(f"{loose} loose vertices (in no face) were ignored.")

    # Weld coincident vertices (exact positions), for the analysis only.
    tick()
    used_idx = np.flatnonzero(used)
    unique_pos, inverse = unique_rows(take_rows(vertices, used_idx), tick)
    tick()
    welded_of = np.full(len(vertices), -1, np.int64)
    welded_of[used_idx] = inverse
    n_welded = len(used_idx) - len(unique_pos)
    if n_welded:
        messages.append(
            f"{n_welded} duplicate vertices at identical positions were welded for the analysis "
            "(the mesh itself is unchanged)."
        )
    corners = by_slices(tick, len(corner_vertex), lambda at: welded_of[corner_vertex[at]])
    tick()

    # Drop repeated consecutive corners (a-a-b-c), then faces left with fewer than 3 corners.
    k = _uniform_size(face_start)
    if k is not None:
        # All faces alike (triangles): row-wise, without an index array per corner (the
        # same masks; 0.5 s less at 1M faces), in slices of faces with a tick between.
        rows = corners.reshape(-1, k)
        keep_corner = by_slices(tick, m, lambda at: rows[at] != np.roll(rows[at], -1, axis=1))
        tick()
        kept_sizes = by_slices(tick, m, lambda at: np.count_nonzero(keep_corner[at], axis=1))
    else:
        corner_face = _corner_face(face_start)
        tick()
        keep_corner = corners != corners[_corner_next(face_start)]
        tick()
        kept_sizes = np.bincount(corner_face[keep_corner], minlength=m)
    valid = kept_sizes >= 3
    n_degenerate = int((~valid).sum())
    if n_degenerate:
        messages.append(
            f"{n_degenerate} faces with fewer than 3 distinct vertices were left out of the "
            "analysis and labelled like their nearest neighbour."
        )
    if not valid.any():
        raise MeshError("Every face is degenerate (fewer than 3 distinct vertices).")
    if k is not None:
        keep_corner &= valid[:, None]
        keep_corner = keep_corner.ravel()
    else:
        keep_corner &= valid[corner_face]
    tick()
    new_start = np.zeros(np.count_nonzero(valid) + 1, np.int64)
    np.cumsum(kept_sizes if valid.all() else kept_sizes[valid], out=new_start[1:])
    tick()
    # Usually every corner stays: then the corners themselves, not a copy through the mask.
    kept = corners if keep_corner.all() else corners[keep_corner]
    tick()
    mesh = PolygonMesh(unique_pos, canonical_rotation(kept, new_start, tick), new_start, messages)
    tick()
    return mesh, valid


# Faces rotated at a time between two ticks (about 0.1 s at 2M faces on a loaded machine).
ROTATION_CHUNK = 1 << 18


def canonical_rotation(corner_vertex, face_start, tick=None):
    """Each face's corners rotated to start at its lowest vertex index (the welded vertices
    are numbered by position), so that float sums over a face do not depend on which corner
    the input happened to list first: on a mirror-symmetric mesh those last-bit
    differences would otherwise decide ties."""
    sizes = np.diff(face_start)
    if not len(sizes):
        return corner_vertex
    (tick or no_tick)()
    k = _uniform_size(face_start)
    (tick or no_tick)()
    if k is not None:
        # All faces alike (triangles): a roll of each row, the same corners as below.
        rows = corner_vertex.reshape(-1, k)
        # The earliest lowest corner (in slices with a tick between, when ticking).
        first = by_slices(tick, len(rows), lambda at: np.argmin(rows[at], axis=1))
        if tick is None:
            return np.take_along_axis(rows, (first[:, None] + np.arange(k)) % k, 1).ravel()
        out = np.empty_like(rows)
        for at in range(0, len(rows), ROTATION_CHUNK):  # in chunks, with a sign of life
            tick()
            part = slice(at, at + ROTATION_CHUNK)
            out[part] = np.take_along_axis(rows[part], (first[part, None] + np.arange(k)) % k, 1)
        return out.ravel()
    face_of = np.repeat(np.arange(len(sizes)), sizes)
    lowest = np.minimum.reduceat(corner_vertex, face_start[:-1])
    pos = np.arange(len(corner_vertex)) - face_start[face_of]
    first = np.zeros(len(sizes), np.int64)
    at_lowest = np.flatnonzero(corner_vertex == lowest[face_of])
    first[face_of[at_lowest[::-1]]] = pos[at_lowest[::-1]]  # earliest such corner wins
    source = face_start[face_of] + (pos + first[face_of]) % sizes[face_of]
    return corner_vertex[source]


def _cross(x, y):
    """np.cross of (n, 3) arrays, the same arithmetic without its axis shuffling."""
    out = np.empty_like(x)
    np.subtract(x[:, 1] * y[:, 2], x[:, 2] * y[:, 1], out=out[:, 0])
    np.subtract(x[:, 2] * y[:, 0], x[:, 0] * y[:, 2], out=out[:, 1])
    np.subtract(x[:, 0] * y[:, 1], x[:, 1] * y[:, 0], out=out[:, 2])
    return out


def face_geometry(mesh, tick=None):
    """Per-face areas, centroids (area-weighted over a triangle fan) and unit normals;
    `tick()` is called between the steps (triangles: row-wise, in slices)."""
    from .cores import SLICE_ROWS, by_slices, no_tick

    tick = tick or no_tick
    v = mesh.vertices
    cv = mesh.corner_vertex
    start = mesh.face_start
    if np.all(mesh.face_size == 3):
        tri = cv.reshape(-1, 3)
        m = len(tri)
        area, centroid, vector_area = np.empty(m), np.empty((m, 3)), np.empty((m, 3))
        # Row by row, so in slices of SLICE_ROWS faces with a tick between them.
        for at in range(0, m, SLICE_ROWS):
            rows = slice(at, at + SLICE_ROWS)
            a, b, c = (take_rows(v, tri[rows, k]) for k in range(3))
            cross = _cross(b - a, c - a)
            area[rows] = 0.5 * np.linalg.norm(cross, axis=1)
            centroid[rows] = (a + b + c) / 3.0
            vector_area[rows] = 0.5 * cross
            tick()
    else:
        # Fan triangles (first, i, i+1) for every corner i that is neither first nor last.
        corner_face = mesh.corner_face
        pos_in_face = np.arange(len(cv)) - start[corner_face]
        inner = (pos_in_face >= 1) & (pos_in_face <= mesh.face_size[corner_face] - 2)
        i = np.flatnonzero(inner)
        f = corner_face[i]
        a, b, c = v[cv[start[f]]], v[cv[i]], v[cv[i + 1]]
        cross = _cross(b - a, c - a)
        tri_area = 0.5 * np.linalg.norm(cross, axis=1)
        m = mesh.n_faces
        area = np.bincount(f, tri_area, minlength=m)
        weighted = np.stack(
            [np.bincount(f, tri_area * (a + b + c)[:, k] / 3.0, minlength=m) for k in range(3)], 1
        )
        vertex_mean = np.stack(
            [np.bincount(corner_face, v[cv, k], minlength=m) for k in range(3)], 1
        ) / mesh.face_size[:, None]
        with np.errstate(invalid="ignore", divide="ignore"):
            centroid = np.where(area[:, None] > 0, weighted / area[:, None], vertex_mean)
        vector_area = 0.5 * np.stack([np.bincount(f, cross[:, k], minlength=m) for k in range(3)], 1)
    tick()

    def unit(rows):
        va = vector_area[rows]
        norm = np.linalg.norm(va, axis=1, keepdims=True)
        return np.divide(va, norm, out=np.zeros_like(va), where=norm > 0)

    normal = by_slices(tick, len(vector_area), unit)
    return area, centroid, normal


def unique_rows(points, tick=None):
    """(unique rows in lexicographic order, inverse): what np.unique(points, axis=0,
    return_inverse=True) returns, by one lexicographic sort of the rows (np.unique with an axis
    sorts a structured view, several times slower on a million rows)."""
    from .cores import quietly

    # One long sort: on a thread, while the caller reports (without a tick, in the caller).
    order = quietly(tick, lexicographic_order, points)
    tick = tick or no_tick
    # The gathers in slices, with a tick between them (see cores.by_slices).
    ordered = by_slices(tick, len(order), lambda at: take_rows(points, order[at]))
    tick()
    new = np.ones(len(points), bool)
    if len(points) > 1:
        new[1:] = by_slices(tick, len(points) - 1,
                            lambda at: np.any(ordered[1:][at] != ordered[:-1][at], axis=1))
    tick()
    inverse = np.empty(len(points), np.int64)
    rank = np.cumsum(new)
    rank -= 1
    tick()
    inverse[order] = rank
    del rank
    tick()
    first = flatnonzero(tick, new)
    return by_slices(tick, len(first), lambda at: take_rows(ordered, first[at])), inverse


def lexicographic_order(points):
    """np.lexsort(points.T[::-1]) of an (n, k) array (rows by their first column, then the
    next, ...; ties by index): one stable sort of the first column, then a lexsort of the
    rows tied in it only: a third of the time on a scan, whose coordinates rarely repeat
    (a grid's do: then one lexsort of everything)."""
    order = np.argsort(points[:, 0], kind="stable")
    if points.shape[1] < 2 or len(order) < 2:
        return order
    first = points[order, 0]
    tied = np.zeros(len(order), bool)
    same = first[1:] == first[:-1]
    tied[1:] = same
    tied[:-1] |= same
    at = np.flatnonzero(tied)
    if 2 * len(at) > len(order):
        return np.lexsort(points.T[::-1])
    if len(at):
        run = np.cumsum(np.r_[True, ~same])[at]  # the tied runs, in order
        rows = order[at]
        keys = [points[rows, j] for j in range(points.shape[1] - 1, 0, -1)]
        order[at] = rows[np.lexsort(keys + [run])]
    return order


def unique_edges(mesh):
    """Undirected vertex edges (e, 2), sorted pairs, each once."""
    cv = mesh.corner_vertex
    a, b = cv, cv[mesh.corner_next]
    n = np.int64(max(len(mesh.vertices), 1))
    key = np.unique(np.minimum(a, b) * n + np.maximum(a, b))
    return np.stack([key // n, key % n], 1)
