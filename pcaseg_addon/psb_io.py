"""The Princeton Segmentation Benchmark's file formats: .off meshes (which Blender has no
importer for) and .seg labels (one per face). Every other mesh format goes through
Blender's own importers (blender/files.py).
"""

import gzip
import os

import numpy as np

_OFF_KEYWORDS = (b"OFF", b"COFF", b"NOFF", b"CNOFF", b"STOFF", b"STCOFF")


class FileFormatError(ValueError):
    """The file cannot be read; the message names it and says why."""


def read_off(path):
    """(vertices (n, 3) float64, faces) of a 3-D .off file: faces is an (m, k) int64 array
    when every face has k corners, else a list of int64 arrays."""
    name = os.path.basename(os.fspath(path))
    try:
        with open(path, "rb") as fh:
            lines = [line.split(b"#", 1)[0].split() for line in fh.read().splitlines()]
    except OSError as exc:
        raise FileFormatError(f"{name}: cannot be read ({exc.strerror or exc}).") from None
    lines = [line for line in lines if line]
    try:
        if lines and lines[0][0] in _OFF_KEYWORDS:
            lines[0] = lines[0][1:] or lines.pop(1)
        n_vertices, n_faces = int(lines[0][0]), int(lines[0][1])
        body = lines[1:]
        if len(body) < n_vertices + n_faces or min(n_vertices, n_faces) < 0:
            raise FileFormatError(f"the file ends early: its header announces {n_vertices} vertices "
                                  f"and {n_faces} faces")
        vertices = _table(body[:n_vertices], np.float64)
        if vertices.shape[1:] != (3,):
            vertices = np.array([row[:3] for row in body[:n_vertices]], np.float64).reshape(-1, 3)
        faces = _table(body[n_vertices:n_vertices + n_faces], np.int64)
        if faces.ndim == 2 and len(faces) and np.all(faces[:, 0] == faces.shape[1] - 1):
            faces = faces[:, 1:]
        else:  # polygons of several sizes (or extra values after the indices): per face
            faces = [np.array(row[1:1 + int(row[0])], np.int64) for row in body[n_vertices:n_vertices + n_faces]]
            if faces and all(len(f) == len(faces[0]) for f in faces):
                faces = np.stack(faces)
        sizes = [faces.shape[1]] * len(faces) if isinstance(faces, np.ndarray) else [len(f) for f in faces]
        if sizes and min(sizes) < 3:
            raise FileFormatError("a face has fewer than 3 corners")
        flat = faces.ravel() if isinstance(faces, np.ndarray) else np.concatenate(faces or [np.zeros(0, np.int64)])
        if flat.size and (flat.min() < 0 or flat.max() >= n_vertices):
            raise FileFormatError(f"a face refers to a vertex the file does not have ({n_vertices} vertices)")
    except FileFormatError as exc:
        raise FileFormatError(f"{name}: not a valid OFF file ({exc}).") from None
    except (ValueError, IndexError) as exc:
        raise FileFormatError(f"{name}: not a valid OFF file ({exc}).") from None
    return vertices, faces


def _table(rows, dtype):
    """Rows of equal length as one array (else a 1-D object array that callers reject)."""
    if rows and all(len(row) == len(rows[0]) for row in rows):
        return np.array(rows).astype(dtype)
    return np.zeros((len(rows),), object)


def write_seg(path, labels):
    """One integer label per line."""
    labels = np.asarray(labels, np.int64).ravel()
    with open(path, "w") as fh:
        fh.write("".join(f"{v}\n" for v in labels.tolist()))


def read_seg(path):
    """The labels of a .seg file (plain or gzip) as an int64 array."""
    with open(path, "rb") as fh:
        data = fh.read()
    if data[:2] == b"\x1f\x8b":
        data = gzip.decompress(data)
    return np.array(data.split(), np.int64)
