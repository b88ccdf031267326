"""Which way is up, and where the front is, for a picture of a mesh (the batch previews).

Meshes come Z-up (Blender, STL, most of the Princeton benchmark), Y-up (most OBJ and
PLY files, the Stanford and Sumner meshes) or flat (a 2-D cut-out). Blender's importers
turn a Y-up file Z-up, so world +Z is up unless the mesh itself says otherwise:
a mesh standing on its feet rests on a wide base under its centre, and lying on its
side it does not. ``orientation(points)`` weighs that support for the candidate up
axes; a flat mesh (one principal axis of its vertices much shorter than the others)
is seen face-on. Plain numpy and scipy.spatial; no Blender.
"""

import numpy as np

FLAT = 0.02  # thinner than this share of the longest principal extent: a flat mesh
BASE = 0.03  # the base: the vertices within this share of the height above the lowest
# (up, camera direction of the front view) in Blender's frame, Z up, front towards -Y;
CANDIDATES = (((0, 0, 1), (0, -1, 0)),   # Z up (Blender, STL; a Y-up file once imported)
              ((0, 1, 0), (0, 0, 1)))    # Y up (a Y-up file read as it is)
PRIOR = (1.0, 0.8)  # Z up is Blender's convention: Y must do clearly better
MIN_SUPPORT = 0.05  # below this no base is clear enough to overrule the convention
TOPPLES = 0.3  # weight of a base that the footprint's centre misses
MAX_POINTS = 20000


def support(points, up):
    """How well the points stand on a base with `up` upwards: the area of the base's
    convex hull over the area of the whole footprint's bounding box, 0 when the
    centre of the footprint falls outside the base (it would topple) weighs less."""
    from scipy.spatial import ConvexHull, Delaunay, QhullError

    up = np.asarray(up, np.float64)
    a = np.cross(up, [1.0, 0.0, 0.0] if abs(up[0]) < 0.9 else [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(up, a)
    height = points @ up
    flat = np.c_[points @ a, points @ b]
    span = height.max() - height.min()
    box = np.prod(flat.max(axis=0) - flat.min(axis=0))
    if span <= 0 or box <= 0:
        return 0.0
    base = flat[height <= height.min() + BASE * span]
    try:
        hull = ConvexHull(base)
        inside = Delaunay(base[hull.vertices]).find_simplex(flat.mean(axis=0)) >= 0
    except (QhullError, ValueError, IndexError):
        return 0.0
    return float(hull.volume / box) * (1.0 if inside else TOPPLES)  # a 2-D hull's "volume" is its area


def orientation(points):
    """(up, front, flat): unit world vectors for the picture's up and for the direction
    from the mesh towards the front view's camera, and whether the mesh is flat."""
    points = np.asarray(points, np.float64).reshape(-1, 3)
    if len(points) > MAX_POINTS:
        points = points[np.linspace(0, len(points) - 1, MAX_POINTS).astype(np.int64)]
    if len(points) < 3 or np.ptp(points, axis=0).max() <= 0:
        return np.array([0.0, 0.0, 1.0]), np.array([0.0, -1.0, 0.0]), False
    centred = points - points.mean(axis=0)
    # principal axes, longest first
    vt = np.linalg.svd(centred, full_matrices=False)[2]
    thickness = np.ptp(centred @ vt[2])
    if thickness <= FLAT * np.ptp(centred @ vt[0]):
        normal = _snap(vt[2])
        # seen face-on; up: world Z if it lies in the mesh's plane, else Y (a drawing in XY)
        up = np.array([0.0, 0.0, 1.0]) if abs(normal[2]) < 0.5 else np.array([0.0, 1.0, 0.0])
        up = _snap(up - (up @ normal) * normal)
        if normal @ (np.array([0.0, -1.0, 0.0]) if abs(normal[1]) > 0.5 else np.array([0.0, 0.0, 1.0])) < 0:
            normal = -normal
        return up, normal, True
    scores = [prior * support(points, up) for (up, _), prior in zip(CANDIDATES, PRIOR)]
    best = int(np.argmax(scores)) if max(scores) >= MIN_SUPPORT else 0
    up, front = CANDIDATES[best]
    return np.array(up, np.float64), np.array(front, np.float64), False


def _snap(v):
    """v, or the world axis it nearly is (so a slightly tilted mesh is seen square on)."""
    v = np.asarray(v, np.float64)
    v = v / np.linalg.norm(v)
    k = int(np.argmax(np.abs(v)))
    if abs(v[k]) > 0.97:
        axis = np.zeros(3)
        axis[k] = np.sign(v[k])
        return axis
    return v


def views(points):
    """[(label, direction from the mesh towards the camera, camera up)] for the preview:
    front, side, top and three-quarters of a mesh standing on `up`; front, back and
    three-quarters from either side of a flat one (its edge would show nothing)."""
    up, front, flat = orientation(points)
    side = np.cross(up, front)
    side /= np.linalg.norm(side)
    if flat:
        return [("front", front, up), ("back", -front, up),
                ("3/4 left", front - 0.8 * side, up), ("3/4 right", front + 0.8 * side, up)]
    return [("front", front, up), ("side", side, up), ("top", up, -front),
            ("3/4", side + 1.4 * front + 0.8 * up, up)]
