"""Small meshes with a known up and front, for the preview tests (numpy only):
a standing figure made of boxes and a flat cut-out of it."""

import numpy as np


def _boxes(boxes):
    """One mesh of closed boxes [(x0, y0, z0, x1, y1, z1)]: (vertices, quads)."""
    corners = np.array([(i & 1, i >> 1 & 1, i >> 2 & 1) for i in range(8)], float)
    quads = np.array([(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)])
    vertices, faces = [], []
    for k, box in enumerate(boxes):
        lo, hi = np.array(box[:3]), np.array(box[3:])
        vertices.append(lo + corners * (hi - lo))
        faces.append(quads + 8 * k)
    return np.concatenate(vertices), np.concatenate(faces)


def mannequin():
    """A figure standing on its feet, Z up, facing -Y: feet, legs, torso, arms, head."""
    return _boxes([(-0.3, -0.25, 0, -0.1, 0.1, 0.1), (0.1, -0.25, 0, 0.3, 0.1, 0.1),      # feet
                   (-0.3, -0.1, 0.1, -0.1, 0.1, 1.0), (0.1, -0.1, 0.1, 0.3, 0.1, 1.0),    # legs
                   (-0.35, -0.15, 1.0, 0.35, 0.15, 1.8),                                  # torso
                   (-0.55, -0.1, 1.0, -0.37, 0.1, 1.75), (0.37, -0.1, 1.0, 0.55, 0.1, 1.75),  # arms
                   (-0.15, -0.15, 1.85, 0.15, 0.15, 2.15)])                               # head


def cut_out(cell=0.05):
    """A flat figure (a 2-D cut-out) in the XY plane, Y up: a grid of quads."""
    xs, ys = np.meshgrid(np.arange(-0.55, 0.55 + 1e-9, cell), np.arange(0, 2.15 + 1e-9, cell))
    inside = lambda x, y: (((abs(x) > 0.1) & (abs(x) < 0.3) & (y < 1.0)) | ((abs(x) < 0.35) & (y >= 1.0)
                           & (y < 1.8)) | ((abs(x) > 0.37) & (y > 1.0) & (y < 1.75)) | ((abs(x) < 0.15) & (y > 1.85)))
    ny, nx = xs.shape
    index = np.arange(nx * ny).reshape(ny, nx)
    quads = np.stack([index[:-1, :-1], index[:-1, 1:], index[1:, 1:], index[1:, :-1]], -1).reshape(-1, 4)
    centres = np.c_[xs.ravel(), ys.ravel()][quads].mean(axis=1)
    quads = quads[inside(centres[:, 0], centres[:, 1])]
    used, quads = np.unique(quads, return_inverse=True)
    vertices = np.c_[xs.ravel(), ys.ravel(), np.zeros(xs.size)][used]
    return vertices, quads.reshape(-1, 4)


def write_obj(path, vertices, faces):
    with open(path, "w") as fh:
        np.savetxt(fh, vertices, fmt="v %.6f %.6f %.6f")
        np.savetxt(fh, np.asarray(faces) + 1, fmt="f" + " %d" * np.shape(faces)[1])
