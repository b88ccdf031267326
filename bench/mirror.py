"""Mirror-symmetric versions of meshes, and how alike a segmentation cuts the two sides.

    python -m bench.mirror [--psb DIR] [--categories Human,Fourleg,Armadillo] [--jobs 2]
    python -m bench.mirror --creatures 40

For every PSB model of the categories, the half on the positive side of its best
principal plane (the one whose mirror image of the surface lies nearest the surface) is
kept, its triangles clipped at the plane, and mirrored; the two halves share the vertices
on the plane, so the result is one closed surface when the input was. The default preset
segments it and the score is the share of the area whose mirror image carries the
mirrored label (bench.metrics.mirror_consistency). ``--creatures N`` scores the
mirror-symmetric ones among the first N hard creatures instead.
"""

import os

if __name__ == "__main__":
    for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_var, "1")

import argparse
import multiprocessing
import sys

import numpy as np
from scipy.spatial import cKDTree

from bench.evaluate import DEFAULT_PSB, load_manifest
from bench.metrics import mirror_consistency
from pcaseg_addon.core.mesh import face_geometry, prepare_mesh
from bench.meshes import read_mesh
from pcaseg_addon.core.symmetry import find_mirror_plane, reflect


def mirror_half(vertices, faces, plane):
    """(vertices, faces): the part of a triangle mesh with n . x >= d, clipped at the plane,
    joined to its mirror image."""
    vertices = np.asarray(vertices, np.float64)
    faces = np.asarray(faces, np.int64)
    side = vertices @ plane[:3] - plane[3]
    scale = np.abs(side).max() or 1.0
    side = np.where(np.abs(side) < 1e-9 * scale, 0.0, side)
    keep = side >= 0
    n_keep = keep[faces].sum(1)
    whole = faces[n_keep == 3]
    # clipped triangles, rotated so that the corner on its own side comes first
    odd_one = np.where(n_keep == 1, np.argmax(keep[faces], 1), np.argmin(keep[faces], 1))
    cut = np.flatnonzero((n_keep == 1) | (n_keep == 2))
    roll = (np.arange(3)[None] + odd_one[cut, None]) % 3
    tri = faces[cut[:, None], roll]
    a, b, c = tri.T
    new_points, keys = [], []

    def crossing(p, q):
        t = side[p] / (side[p] - side[q])
        key = np.minimum(p, q) * len(vertices) + np.maximum(p, q)
        keys.append(key)
        new_points.append(vertices[p] + t[:, None] * (vertices[q] - vertices[p]))
        return len(keys) - 1

    crossing(a, b)
    crossing(a, c)
    _, first, inverse = np.unique(np.concatenate(keys), return_index=True, return_inverse=True)
    points = np.concatenate(new_points)[first]
    ab = len(vertices) + inverse[: len(cut)]
    ac = len(vertices) + inverse[len(cut):]
    one = n_keep[cut] == 1
    tris = [whole, np.column_stack([a, ab, ac])[one],
            np.column_stack([ab, b, c])[~one], np.column_stack([ab, c, ac])[~one]]
    vertices = np.concatenate([vertices, points])
    half = np.concatenate(tris)
    on_plane = np.r_[side == 0.0, np.ones(len(points), bool)]
    # mirror: vertices on the plane are shared, the others get a twin
    twin = np.where(on_plane, np.arange(len(vertices)), np.arange(len(vertices)) + len(vertices))
    all_vertices = np.concatenate([vertices, reflect(vertices, plane)])
    all_faces = np.concatenate([half, twin[half][:, ::-1]])
    used = np.unique(all_faces)
    lookup = np.full(len(all_vertices), -1, np.int64)
    lookup[used] = np.arange(len(used))
    return all_vertices[used], lookup[all_faces]


def mirror_of_faces(vertices, faces, plane):
    """For every face, the face whose centroid is nearest to its centroid's mirror image."""
    mesh, _ = prepare_mesh(vertices, faces)
    _, centroid, _ = face_geometry(mesh)
    return cKDTree(centroid).query(reflect(centroid, plane))[1]


def best_plane(vertices, faces):
    mesh, _ = prepare_mesh(vertices, faces)
    area, centroid, _ = face_geometry(mesh)
    return find_mirror_plane(centroid, area, tolerance=np.inf)[0]


def score_psb_model(args):
    from pcaseg_addon.core import decompose

    psb, model_id = args
    vertices, faces = read_mesh(os.path.join(psb, "off", f"{model_id}.off"))
    plane = best_plane(vertices, faces)
    vertices, faces = mirror_half(vertices, faces, plane)
    result = decompose(vertices, faces)
    mirror = mirror_of_faces(vertices, faces, plane)
    return model_id, len(faces), result.n_parts, mirror_consistency(result.labels, result.face_area, mirror)


def score_creature(index):
    from bench.creatures import hard_creature
    from pcaseg_addon.core import decompose

    c = hard_creature(index)
    if not c.symmetric:
        return None
    result = decompose(c.vertices, c.faces)
    mirror = mirror_of_faces(c.vertices, c.faces, c.mirror_plane)
    return index, len(c.faces), result.n_parts, mirror_consistency(result.labels, result.face_area, mirror)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m bench.mirror", description=__doc__.split("\n\n")[0])
    parser.add_argument("--psb", default=str(DEFAULT_PSB))
    parser.add_argument("--categories", default="Human,Fourleg,Armadillo")
    parser.add_argument("--creatures", type=int, default=0, help="score the first N hard creatures instead")
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args(argv)
    if args.creatures:
        tasks, fn = list(range(args.creatures)), score_creature
    else:
        wanted = set(args.categories.split(","))
        tasks = [(args.psb, m["model_id"]) for m in load_manifest(args.psb) if m["category"] in wanted]
        fn = score_psb_model
    with multiprocessing.get_context().Pool(args.jobs) as pool:
        rows = [r for r in pool.map(fn, tasks) if r is not None]
    print("| mesh | faces | parts | mirrored-consistent area |\n|---|---|---|---|")
    for name, n_faces, n_parts, share in rows:
        print(f"| {name} | {n_faces} | {n_parts} | {share:.3f} |")
    shares = np.array([r[3] for r in rows])
    print(f"\n{len(rows)} meshes: mean {shares.mean():.3f}, min {shares.min():.3f}, "
          f"{int((shares >= 0.95).sum())} at or above 0.95")
    return 0


if __name__ == "__main__":
    sys.exit(main())
