"""decompose(): the whole pipeline of the paper, stage by stage, with presets."""

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import ConvexHull, QhullError, cKDTree

from .. import parameters
from . import boolean, boundary, features, hands, labelling, part_tree, protrusion, symmetry
from .cores import Cores, by_slices, flatnonzero, nearest_in_chunks, no_tick, quietly
from .dual_graph import (DualGraph, build_dual_graph, dual_topology, face_edge_pairs,
                         orient_normals, symmetric_matrix, weigh)
from .mesh import MeshError, face_geometry, flatten_faces, prepare_mesh
from .smoothing import smooth_vertices

STAGES = ("smoothing", "dual_graph", "protrusion", "pca", "labelling", "boolean", "boundary",
          "tree")

PRESETS = parameters.PRESETS

# A piece smaller than this share of the largest piece's area takes its nearest neighbour's
# label instead of being decomposed (eyes and teeth are not body parts).
SMALL_PIECE_SHARE = 0.1
# Below this relative variation of mu, nothing protrudes (a sphere): all of it is body.
MIN_PROTRUSION_CONTRAST = 0.05
# A closed piece that fills at least this share of its convex hull has no salient part:
# parts join a body along concave creases (the minima rule), which a convex shape has
# none of. The protrusion still varies on one, by the dual graph's own error (up to 38%
# on a 16x8 UV sphere of quads, whose dual graph is a grid of four neighbours), and the
# labelling found one or two caps on UV spheres of 16x8 to 128x64 faces, on a 32x16 one
# now a cap and now none from noise of 1e-6 (one CPU against another). Measured over
# face centres (python -m bench.evaluate's models and the paper's): UV spheres 1.00-1.10;
# the most convex pieces with parts, the paper's cage-deformed cactus 0.94 and PSB
# Bearings 321-323 0.91, then Mech 341-344 0.78-0.83, every other 0.70 or less.
CONVEX_SHARE = 0.95
# A piece is closed when its faces' vector area sums to under this share of its area
# (exactly 0 on a closed surface); only then is its volume its own.
CLOSED_VECTOR_AREA = 0.01
# The convex hull is taken over at most this many face centres (every k-th), enough to
# tell 0.95 from 0.91 and a few milliseconds at any size.
HULL_POINTS = 20000
# The body test: a body under this share of the largest part's area is the seam where
# regions met, not a body (keep_the_body). Measured: Spot 0.00, the Venus 0.02, the cactus
# 0.11, PSB Glasses, Busts, Vases 362/363, Bearing 344 and Fish 224 0.00-0.07; the
# smallest real body of the PSB models is 0.28 of its largest part (Bird 242, Fish 223).
TINY_BODY = 0.2
# ... and the new body's mean protrusion at most this share of the next large part's:
# Spot 0.49, the Venus 0.67, the cactus 0.58, PSB Vase 363 0.37; alike, and left as they
# are, PSB Glasses 0.98-1.0, Busts 0.86-0.96, Fish 224 0.87, Vase 362 0.80 and Bearing 344
# 0.77 (with them all, the part tree's leaves lost 0.006 and the cut discrepancy 0.003:
# half a pair of glasses, or of a bust, is no body to refine the other half against).
CLEARLY_LESS = 0.7
# A part whose surface faces inwards (score below this) is a hollow, not a salient part.
CAVITY_SCORE = -0.5
# Below this many faces the smoothing and the mirror test run in turn, not on a thread
# beside the topology and the protrusion (a thread costs more than it saves there).
BESIDE_FACES = 20000
# Levels of the part tree decompose() builds unless told (parameters.py says why 2).
DEFAULT_DEPTH = parameters.BY_NAME["depth"].default


class Cancelled(Exception):
    """Raised inside decompose() when the progress callback asks to stop."""


@dataclass
class DecomposeResult:
    labels: np.ndarray
    n_parts: int
    explained_variance_ratio: np.ndarray
    protrusion: np.ndarray
    c1: np.ndarray
    projection: np.ndarray
    face_area: np.ndarray
    parts: list
    stage_seconds: dict
    messages: list
    parameters: dict
    principal_axes: np.ndarray = field(default=None, repr=False)
    # The part tree (core/part_tree.py): the finest node of every face, each node's parent
    # and level (nodes 0..n_parts are the body and the level-1 parts, as in labels; the
    # body's pieces, if any, are children of node 0 at level 2), and per node but the
    # body the ring where it meets its parent.
    leaves: np.ndarray = field(default=None, repr=False)
    parent: np.ndarray = field(default=None, repr=False)
    level: np.ndarray = field(default=None, repr=False)
    joints: list = field(default_factory=list, repr=False)

    @property
    def node_names(self):
        return part_tree.node_names(self.parent, self.level)


def expected_work(n_vertices, n_faces, iterations, n_base, boundary_cleanup, depth=1):
    """Each stage's share of the expected run time, from the sizes that drive it.

    Microseconds per unit, measured on the paper's meshes (4k-100k faces, ``bench``): the
    smoothing costs per vertex and iteration, the protrusion as protrusion.expected_work
    says, the rest per face.
    """
    work = dict(smoothing=0.025 * n_vertices * iterations,
                dual_graph=1.0 * n_faces,
                protrusion=sum(protrusion.expected_work(n_faces, n_base)),
                pca=0.3 * n_faces,
                labelling=1.5 * n_faces,
                boolean=0.1 * n_faces,
                boundary=8.0 * n_faces if boundary_cleanup else 0.0)
    # Each level of the part tree below the first costs about 0.4 of the first (bench:
    # depth 2 takes 1.42x depth 1 at 100k faces).
    work["tree"] = 0.4 * (depth - 1) * sum(work.values())
    total = sum(work.values()) or 1.0
    return {stage: w / total for stage, w in work.items()}


def _preparing(progress):
    def tick():
        if progress(0.0, "preparing") is False:
            raise Cancelled("Cancelled before the smoothing.")
    return tick


class _Progress:
    """Maps per-stage progress to one overall fraction, each stage weighted by its expected
    work so that the bar moves at an even pace; the callback may cancel."""

    def __init__(self, callback, weights):
        self.callback = callback
        self.weights = weights
        self.done = 0.0
        self.seconds = dict.fromkeys(STAGES, 0.0)
        self.last = ("preparing", 0.0)

    def report(self, stage, fraction):
        if self.callback is None:
            return
        self.last = (stage, fraction)
        overall = self.done + self.weights[stage] * min(max(fraction, 0.0), 1.0)
        if self.callback(min(overall, 1.0), stage) is False:
            raise Cancelled(f"Cancelled during {stage}.")

    def beat(self):
        """The last report again: a sign of life (and a chance to cancel) inside a step."""
        self.report(*self.last)

    def run(self, stage, fn, *args, share=1.0, **kwargs):
        self.report(stage, 0.0)
        t0 = time.perf_counter()
        out = fn(*args, **kwargs)
        self.seconds[stage] += time.perf_counter() - t0
        self.done += self.weights[stage] * share
        self.report(stage, 0.0)
        return out


def decompose(vertices, faces, delta=None, iterations=None, lam=None, preset="default",
              n_base=None, persistence=None, boundary_cleanup=None, progress=None,
              face_sizes=None, depth=None, **options):
    """Split a mesh into its main body (label 0) and salient parts (labels 1..K).

    `faces` is an (m, k) index array, a sequence of polygons, or (with `face_sizes`, the
    corner count of each face) one flat array of every face's vertex indices in turn.
    `depth` is the number of levels of the part tree (1: the parts only; 2: also their
    joints and sub-parts; ...): result.leaves, .parent, .level, .joints. `cores` (default:
    all) is how many of the machine's cores it may use; the result does not depend on it.
    The parameters, their ranges and defaults (None: the default or the preset's value)
    are in pcaseg_addon/parameters.py; `options` are that table's options only code sets.
    """
    try:
        params = parameters.resolve(delta=delta, iterations=iterations, lam=lam, preset=preset,
                                    n_base=n_base, persistence=persistence,
                                    boundary_cleanup=boundary_cleanup, depth=depth, **options)
    except parameters.ParameterError as exc:
        raise MeshError(str(exc)) from None
    delta, iterations, depth = params["delta"], params["iterations"], params["depth"]

    if progress is not None and progress(0.0, "preparing") is False:
        raise Cancelled("Cancelled before the smoothing.")
    mesh, valid = prepare_mesh(vertices, faces, face_sizes,
                               tick=None if progress is None else _preparing(progress))
    tracker = _Progress(progress, expected_work(len(mesh.vertices), mesh.n_faces, iterations,
                                                params["n_base"], params["boundary_cleanup"],
                                                depth))
    messages = list(mesh.messages)
    m_in = len(valid)
    cores = Cores(params["cores"], heartbeat=None if progress is None else tracker.beat)

    smoothed, (area, centroid, _), topology, (area_orig, centroid_orig, normal_orig), beside = (
        tracker.run("smoothing", _smooth_beside_topology, mesh, delta, iterations, tracker,
                    cores, params["boundary_cleanup"]))
    if isinstance(topology, DualGraph):
        graph = tracker.run("dual_graph", weigh, topology, smoothed, centroid, tick=tracker.beat)
    else:  # the face pairs (two faces share two edges: their copies go by weight)
        graph = tracker.run("dual_graph", build_dual_graph, mesh, smoothed, centroid,
                            tick=tracker.beat, pairs=topology)
    del topology  # the graph itself, or the pairs it keeps its own (deduplicated) copies of
    if graph.n_nonmanifold_edges:
        messages.append(f"{graph.n_nonmanifold_edges} non-manifold edges: every pair of their "
                        "faces was treated as neighbours.")
    if graph.n_boundary_edges:
        messages.append(f"The surface is open ({graph.n_boundary_edges} boundary edges); "
                        "geodesics run along the surface as it is.")
    tracker.beat()
    # (A search that holds the GIL: in a worker when someone listens, 0.2-0.9 s at 2M.)
    n_pieces, piece = (beside["pieces"] if "pieces" in beside else
                       cores.start(graph.components, size=graph.matrix.shape[0]).result())
    tracker.beat()

    m = mesh.n_faces
    labels = np.zeros(m, np.int64)
    p_all = np.zeros(m)
    projection = np.zeros((m, 4))
    piece_area = np.bincount(piece, weights=area_orig, minlength=n_pieces)
    largest = int(np.argmax(piece_area))
    significant = np.flatnonzero(piece_area >= SMALL_PIECE_SHARE * piece_area[largest])
    significant = significant[np.argsort(-piece_area[significant], kind="stable")]
    share = area_orig[np.isin(piece, significant)].sum()
    tracker.beat()
    ratio_main, axes_main = np.zeros(4), np.eye(4)
    next_label = 1
    # The pieces' outward normals (each piece oriented on its own), for the part tree.
    oriented = normal_orig.copy() if n_pieces > 1 else normal_orig
    for rank, pc in enumerate(significant.tolist()):
        idx = np.flatnonzero(piece == pc)
        tracker.beat()
        sub = _subgraph(graph, idx, m, tracker.beat)
        # One piece (the common case): the arrays themselves, not copies (88 MB at 1M faces).
        own = (lambda a: a) if len(idx) == m else (
            lambda a: by_slices(tracker.beat, len(idx), lambda rows: a[idx[rows]]))
        part_share = own(area_orig).sum() / share
        tracker.beat()
        found = beside if len(idx) == m else {}
        out = _decompose_piece(sub, own(area), own(centroid), own(area_orig),
                               own(centroid_orig), own(normal_orig), mesh.vertices, params,
                               tracker, part_share, messages, cores, found=found)
        if "oriented" in found and n_pieces > 1:
            oriented[idx] = found["oriented"]
        elif "oriented" in found:
            oriented = found["oriented"]
        sub_labels, p_sub, proj, ratio, axes = out
        part_mask = sub_labels > 0
        labels[idx[part_mask]] = sub_labels[part_mask] + next_label - 1
        next_label += int(sub_labels.max()) if len(sub_labels) else 0
        p_all[idx], projection[idx] = p_sub, proj
        tracker.beat()
        if rank == 0:
            ratio_main, axes_main = ratio, axes
    if n_pieces > 1:
        n_small = n_pieces - len(significant)
        text = f"The mesh has {n_pieces} separate pieces"
        if len(significant) > 1:
            text += f"; {len(significant)} large ones were decomposed each on its own"
        if n_small:
            text += (f"; {n_small} small {'one' if n_small == 1 else 'ones'} (under "
                     f"{SMALL_PIECE_SHARE:.0%} of the largest) took the label of the nearest "
                     "large piece")
        messages.append(text + ".")
        small = ~np.isin(piece, significant)
        tracker.beat()
        if small.any():
            # Unshrunk nodes split at the middle: the same answers, looked up 1.7x faster
            # (the 2M-face ogre's 1.15M faces in 43 small pieces, many inside it: 5.5 -> 3.2 s).
            tree = quietly(tracker.beat, cKDTree, centroid_orig[~small], balanced_tree=False,
                           compact_nodes=False)
            tracker.beat()
            _, nearest = nearest_in_chunks(tree, centroid_orig[small], cores.n, tracker.beat)
            big_faces = np.flatnonzero(~small)
            labels[small] = labels[big_faces[nearest]]
            p_all[small] = p_all[big_faces[nearest]]
            projection[small] = projection[big_faces[nearest]]

    tracker.beat()
    labels = _number_by_area(labels, area_orig, centroid_orig, tracker.beat)
    tree = tracker.run("tree", _part_tree, labels, depth, graph, mesh.vertices, area,
                       centroid, area_orig, centroid_orig, oriented, params, tracker, cores,
                       beside.get("costs") if n_pieces == 1 else None, p_all)
    labels = tree.labels
    # Back to the input's faces: degenerate ones take their nearest valid neighbour's values.
    full_labels = np.zeros(m_in, np.int64)
    full_leaves = np.zeros(m_in, np.int64)
    full_p = np.zeros(m_in)
    full_proj = np.zeros((m_in, 4))
    full_labels[valid], full_p[valid], full_proj[valid] = labels, p_all, projection
    full_leaves[valid] = tree.leaves
    if not valid.all():
        input_centroid = _input_centroids(vertices, faces, face_sizes, ~valid)
        _, nearest = cKDTree(centroid_orig).query(input_centroid)
        full_labels[~valid] = labels[nearest]
        full_leaves[~valid] = tree.leaves[nearest]
        full_p[~valid] = p_all[nearest]
        full_proj[~valid] = projection[nearest]
    face_area = np.zeros(m_in)
    face_area[valid] = area_orig
    n_parts = int(full_labels.max())
    if n_parts == 0 and not any("protrude" in msg for msg in messages):
        messages.append("No salient parts were found: the whole mesh is the main body.")
    if progress is not None:
        progress(1.0, "done")
    return DecomposeResult(
        labels=full_labels.astype(np.int32),
        n_parts=n_parts,
        explained_variance_ratio=ratio_main,
        protrusion=full_p,
        c1=full_proj[:, 0].copy(),
        projection=full_proj,
        face_area=face_area,
        parts=part_table(full_labels, face_area, full_p),
        stage_seconds={k: round(v, 6) for k, v in tracker.seconds.items()},
        messages=messages,
        parameters=params,
        principal_axes=axes_main,
        leaves=full_leaves.astype(np.int32),
        parent=tree.parent,
        level=tree.level,
        joints=tree.joints,
    )


def _smooth_beside_topology(mesh, delta, iterations, tracker, cores, boundary_cleanup):
    """(smoothed vertices, their face_geometry, the dual graph's topology (dual_topology(),
    or the face pairs when two faces share two edges), the input's face_geometry, what was
    found beside). With cores to spare the smoothing (sparse products, which release the
    GIL, then the smoothed faces' geometry, whose numpy steps mostly do too) runs on a
    thread while the caller works out everything that depends on the faces and the input
    vertices alone: the dual graph's edges and structure, its components and, for one
    piece (the common case), the outward normals and the clean-up's edge costs, which
    would otherwise be on the way later (found: "pieces", "oriented", "costs"). The
    caller keeps reporting the smoothing's progress meanwhile."""
    if cores.n < 2 or mesh.n_faces < BESIDE_FACES:
        smoothed = smooth_vertices(mesh, delta, iterations,
                                   progress=lambda f: tracker.report("smoothing", f))
        tracker.beat()
        return (smoothed, face_geometry(mesh.with_vertices(smoothed), tracker.beat),
                _topology(mesh, tracker.beat), face_geometry(mesh, tracker.beat), {})

    def seen(fraction):  # on the thread: only noted, the caller reports it
        tracker.last = ("smoothing", fraction)

    def smoothed_and_geometry():
        # The smoothed geometry (0.25-0.4 s at 1M faces) comes after the products wherever
        # it runs; here it is off the caller's path when the caller's work outlasts them
        # (by 0.2-0.3 s in a quiet 1M run; on a busy host the products outlasted it by
        # 0.4-0.7 s, and then it makes no difference).
        smoothed = smooth_vertices(mesh, delta, iterations, progress=seen)
        return smoothed, face_geometry(mesh.with_vertices(smoothed))

    job = cores.beside(smoothed_and_geometry)
    topology = _topology(mesh, tracker.beat)
    area, centroid, normal = geometry = face_geometry(mesh, tracker.beat)
    tracker.beat()
    found = {}
    if isinstance(topology, DualGraph):
        found["pieces"] = n_pieces, _ = topology.components()
        tracker.beat()
        if n_pieces == 1:
            found["oriented"] = orient_normals(topology, normal, centroid, area,
                                               tick=tracker.beat)
            tracker.beat()
            if boundary_cleanup:
                found["costs"] = boundary.edge_cut_costs(topology, mesh.vertices, centroid,
                                                         found["oriented"], tick=tracker.beat)
                tracker.beat()
    smoothed, smoothed_geometry = job.result()
    return smoothed, smoothed_geometry, topology, geometry, found


def _topology(mesh, tick):
    """dual_topology() of the mesh, or its face pairs if two faces share two edges."""
    pairs = face_edge_pairs(mesh, tick)
    tick()
    topology = dual_topology(mesh, pairs, tick)
    return pairs if topology is None else topology


def _part_tree(labels, depth, graph, vertices, area, centroid, area_orig, centroid_orig,
               normal_orig, params, tracker, cores, costs=None, protrusion=None):
    """The part tree below `labels`; its sub-parts come from stages 3-7 run on a node's
    faces with fewer base patches (part_tree.TREE_BASE_PATCHES), under one progress
    stage that can still be cancelled. normal_orig: outward normals; costs: the
    clean-up's edge costs over `graph` if level 1 made them; protrusion: level 1's
    (normalised) protrusion degree per face, for the stub limbs it left in the body."""
    m = len(labels)
    sub_params = dict(params, n_base=min(params["n_base"], part_tree.TREE_BASE_PATCHES))
    # The nodes to refine are not known in advance: the bar moves by one level-1 part's
    # share per node looked at, which is the common case at depth 2.
    expected_nodes = max(int(labels.max()), 1) * max(depth - 1, 1)
    visited = [0]
    inner = _Progress(None if tracker.callback is None else
                      (lambda fraction, stage: tracker.report(
                          "tree", (visited[0] + fraction) / expected_nodes)),
                      dict.fromkeys(STAGES, 0.0))
    silent = _Progress(None, dict.fromkeys(STAGES, 0.0))

    def salient_parts(idx, quiet=False):
        """Labels of the pipeline on the faces idx; `quiet` in a worker: no reports, one
        core (the labels are the same)."""
        if not quiet:
            visited[0] = min(visited[0] + 1, expected_nodes - 1)
        sub = _subgraph(graph, idx, m, None if quiet else tracker.beat)
        out = _decompose_piece(sub, area[idx], centroid[idx], area_orig[idx],
                               centroid_orig[idx], normal_orig[idx], vertices, sub_params,
                               silent if quiet else inner, 0.0, [],
                               Cores(1) if quiet else cores, whole=False)
        return out[0]

    tracker.beat()
    mid = graph.edge_midpoints(vertices)
    length = graph.edge_length(vertices, tracker.beat)
    tracker.beat()
    fingers, digits, pieces = [], [], None
    if depth >= 2:
        before = labels
        labels, fingers, digits, pieces = hands.group_hands(
            labels, graph.face_a, graph.face_b, mid, length, centroid_orig, area_orig,
            tracker.beat, cores)
        tracker.beat()
        # A digit grown back into the palm was cut across the rings' centre line; its new
        # border is cleaned as level 1's are (the plane's cut zigzags through the faces:
        # PSB 183's thumb 1.27, the benchmark's 95th percentile over 1.15).
        grown = [mask for mask in digits if (before[mask] == 0).any()]
        if grown and params["boundary_cleanup"]:
            pieces = None  # the body changes: its waists are measured again (build_tree)
            cost, edge_length = costs or boundary.edge_cut_costs(
                graph, vertices, centroid_orig, normal_orig, tick=tracker.beat)
            labels = labels.copy()
            for mask in grown:
                part = int(labels[mask][0])
                boundary.clean_part_border(labels, part, graph, cost, edge_length,
                                           params["band_width"], tracker.beat)
                mask[:] = labels == part
        labels = _number_by_area(labels, area_orig, centroid_orig, tracker.beat)
        tracker.beat()
    stubs = []
    if depth >= 2 and protrusion is not None:
        stubs = part_tree.stub_limbs(labels, protrusion, graph.face_a, graph.face_b, mid,
                                     length, centroid_orig, area_orig,
                                     params["max_border_ratio"] or np.inf, tracker.beat)
        if stubs:  # a hollow (a cup's inside) sticks out of its rim too: no limb
            as_parts = np.zeros(m, np.int64)
            for i, mask in enumerate(stubs):
                as_parts[mask] = i + 1
            solid = drop_cavities(as_parts, area_orig, centroid_orig, normal_orig)
            stubs = [mask for i, mask in enumerate(stubs) if (solid[mask] == i + 1).all()]
        tracker.beat()
    return part_tree.build_tree(labels, graph.face_a, graph.face_b, mid, length,
                                centroid_orig, area_orig, depth, salient_parts, fingers,
                                digits, pieces, tracker.beat, cores, stubs)


def _decompose_piece(graph, area, centroid, area_orig, centroid_orig, normal_orig,
                     vertices, params, tracker, share, messages, cores, whole=True, found=None):
    """Stages 3-7 on one connected piece; returns its labels (0..K) and features.
    `whole` is False for a node of the part tree, whose sub-parts keep the node's own
    body whatever their size (keep_the_body is for a whole piece of the mesh). `found`:
    the piece's outward normals ("oriented") and edge costs ("costs") if already known."""
    found = {} if found is None else found
    m = len(area)
    mu = tracker.run("protrusion", protrusion.protrusion_mu, graph.matrix, area, centroid,
                     params["n_base"], share=share,
                     progress=lambda f: tracker.report("protrusion", f * share), cores=cores)
    contrast = (mu.max() - mu.min()) / mu.max() if mu.max() > 0 else 0.0
    p = protrusion.normalise_protrusion(mu, params["protrusion_normalisation"])
    del mu
    tracker.beat()
    x = features.feature_vectors(centroid, p, params["lam"], area, params["align_axes"],
                                 tick=tracker.beat)
    proj, ratio, axes = tracker.run("pca", features.pca, x, share=share, tick=tracker.beat)
    del x  # 32 MB at 1M faces, not needed by the labelling and the clean-up
    c1 = proj[:, 0]
    if m < 4 or contrast < MIN_PROTRUSION_CONTRAST:
        if m >= 4:
            messages.append(f"Nothing protrudes (the protrusion degree varies by only "
                            f"{contrast:.1%} over the surface): the whole mesh is the main body.")
        return np.zeros(m, np.int64), p, proj, ratio, axes
    mirror_job = None
    if params["mirror_tolerance"] > 0 and cores.n > 1 and m >= BESIDE_FACES:
        # The mirror test depends on the geometry only: with cores to spare it runs on a
        # thread (cKDTree queries release the GIL) beside the labelling and the
        # normals, whether or not it will be needed; not beside the protrusion, whose
        # Dijkstras already keep every core busy.
        mirror_job = cores.beside(symmetry.find_mirror_plane, centroid_orig, area_orig,
                                  params["mirror_tolerance"])

    def label():
        tracker.report("labelling", 0.0)
        tree = labelling.merge_tree(graph.face_a, graph.face_b, c1, tick=tracker.beat)
        tracker.report("labelling", 0.5 * share)
        kept = labelling.kept_maxima(tree, c1, params["persistence"])
        kept = kept[c1[tree.basin_peak[kept]] > 0]
        if params["cut"] == "zero":
            return labelling.zero_level_neighbourhoods(tree, c1, kept)
        length = graph.edge_length(vertices, tracker.beat)
        tracker.beat()
        # Two meeting regions that would both fail the border test are one part's ridges
        # (labelling.merge_level_neighbourhoods says where it was measured).
        border = ((graph.face_a, graph.face_b, length, area_orig, params["max_border_ratio"])
                  if params["max_border_ratio"] > 0 else None)
        hoods = labelling.merge_level_neighbourhoods(tree, c1, kept, border, tracker.beat)
        tracker.beat()
        if params["cut"] == "neck":
            # A region that spilled into the body (its border is long for its area) is cut
            # back to its neck; regions that already look like limbs are left alone.
            limit = params["max_border_ratio"] or np.inf
            left = area_orig[~np.any(hoods, axis=0)].sum() if hoods else area_orig.sum()
            flooded = params["body_test"] * left if params["body_test"] > 0 else np.inf
            # The body is flooded by one region; when two outgrow what is left (the lenses
            # of a pair of glasses), the body is the small piece that joins them: no cut.
            big = [area_orig[h].sum() > flooded for h in hoods]
            flood = big if sum(big) == 1 else [False] * len(hoods)
            cut = []
            for h, f in zip(hoods, flood):
                tracker.beat()
                cut.append(labelling.neck_cut(h, c1, graph.face_a, graph.face_b, length, area_orig,
                                              tracker.beat)
                           if f or labelling.border_ratio(h, graph.face_a, graph.face_b, length,
                                                          area_orig) > limit
                           else h)
            hoods = cut
        return hoods

    hoods = tracker.run("labelling", label, share=share)
    labels = tracker.run("boolean", boolean.split_body_and_parts, hoods, m, share=share,
                         tick=tracker.beat)
    # Both the clean-up's concavity test and the hollow test need outward normals.
    if found.get("oriented") is not None:
        normal_orig = found["oriented"]
    else:
        normal_orig = found["oriented"] = orient_normals(graph, normal_orig, centroid_orig,
                                                         area_orig, tick=tracker.beat)
    tracker.beat()
    if whole and labels.max() > 0:
        filled = convex_share(area_orig, centroid_orig, normal_orig)
        tracker.beat()
        if filled >= CONVEX_SHARE:
            messages.append(f"The mesh is convex (it fills {min(filled, 1.0):.0%} of its convex "
                            "hull): nothing protrudes, the whole mesh is the main body.")
            return np.zeros(m, np.int64), p, proj, ratio, axes

    costs = found.setdefault("costs", [])  # the clean-up's edge costs, once (and kept)

    def finish(labels):
        """The clean-up, then the unattached parts and the hollows back to the body."""
        if params["boundary_cleanup"] and labels.max() > 0:
            if not costs:
                tracker.beat()
                costs.extend(boundary.edge_cut_costs(graph, vertices, centroid_orig,
                                                     normal_orig, tick=tracker.beat))
            labels = tracker.run("boundary", boundary.clean_boundaries, labels, graph, vertices,
                                 centroid_orig, normal_orig, params["band_width"], share=share,
                                 progress=lambda f: tracker.report("boundary", f * share),
                                 cores=cores, costs=costs)
            labels = boundary.clean_open_borders(labels, graph, vertices, centroid_orig,
                                                 normal_orig, area_orig, params["band_width"],
                                                 costs=costs, tick=tracker.beat)
        tracker.beat()
        if params["max_border_ratio"] > 0 and labels.max() > 0:
            labels = drop_unattached_parts(labels, graph, vertices, area_orig,
                                           params["max_border_ratio"])
            tracker.beat()
        if params["drop_hollows"] and labels.max() > 0:
            labels = drop_cavities(labels, area_orig, centroid_orig, normal_orig)
            tracker.beat()
        return labels

    symmetric = labels
    if params["mirror_tolerance"] > 0 and labels.max() > 0:
        # Mirrored parts cut alike, before the clean-up smooths the borders on both sides.
        if mirror_job is not None:
            plane, mirror = mirror_job.result()
        else:
            plane, mirror = symmetry.find_mirror_plane(centroid_orig, area_orig,
                                                       params["mirror_tolerance"],
                                                       workers=cores.n, tick=tracker.beat)
        tracker.beat()
        if plane is not None:
            symmetric = symmetry.symmetrise_parts(labels, area_orig, mirror)
            tracker.beat()
    if symmetric is labels or np.array_equal(symmetric, labels):
        labels = finish(labels)
    else:
        # Symmetry never costs a part: a mirrored twin the clean-up cannot cut off loses
        # both sides to the border test (Bearing 342 lost its only part that way); then
        # the labels as cut are kept.
        as_cut, symmetric = finish(labels), finish(symmetric)
        labels = symmetric if n_parts(symmetric) >= n_parts(as_cut) else as_cut
    if whole and params["body_test"] > 0 and labels.max() > 0:
        # (In the tree it cost articulated creature 16 a leaf.)
        labels = keep_the_body(labels, area_orig, p)
    return _compact(labels), p, proj, ratio, axes


def convex_share(area, centroid, normal):
    """The share of its convex hull a closed piece fills (its volume over the hull's, about
    1 for a convex one); 0 for an open or flat one. `normal`: unit normals pointing out."""
    vector_area = np.abs((area[:, None] * normal).sum(0)).max()
    total = area.sum()
    if len(area) < 4 or vector_area > CLOSED_VECTOR_AREA * total:
        return 0.0
    # The divergence theorem about the centre: exact for a closed surface of planar faces.
    volume = (area * np.einsum("ij,ij->i", normal, centroid - centroid.mean(0))).sum() / 3
    points = centroid[::max(1, -(-len(centroid) // HULL_POINTS))]
    try:
        hull = ConvexHull(points).volume
    except QhullError:  # all in a plane or a line
        return 0.0
    return volume / hull if hull > 0 else 0.0


def keep_the_body(labels, area, p):
    """Labels where the body is the largest, least protruding piece: a part larger than
    the body whose area-weighted mean protrusion is lower swaps labels with it.

    With few limbs the region of one limb can take the body and leave its own tip as
    "body" (the bunny's and Spot's trunks were a part and the head the body, the Venus's
    bust a part and the head the body); the body test cuts a region that floods the body
    only when little is left, which those pass.

    When what is left for the body is under TINY_BODY of the largest part and protrudes
    less than every large part, it is no body but the seam where regions met, the lowest
    ground (Spot's 0.0 % between its trunk and head, the Venus's 1 % between bust and hips,
    the cactus's 5 %; the bunny's head, 12 %, protrudes more than its trunk and swaps
    with it as above): the least protruding of the parts at least half as large as the
    largest becomes the body and the seam goes with it, if it protrudes clearly less than
    the others (CLEARLY_LESS); two alike (the lenses of a pair of glasses, the halves of
    a bust) stay parts, and the seam between them the body."""
    k = int(labels.max())
    part_area = np.bincount(labels, weights=area, minlength=k + 1)
    mean_p = np.bincount(labels, weights=area * p, minlength=k + 1) / np.maximum(part_area, 1e-300)
    large = np.flatnonzero(part_area >= 0.5 * part_area[1:].max()) if k else []
    if len(large) and part_area[0] < TINY_BODY * part_area[1:].max() \
            and mean_p[0] < mean_p[large].min():
        by_p = large[np.argsort(mean_p[large], kind="stable")]
        if len(by_p) == 1 or mean_p[by_p[0]] <= CLEARLY_LESS * mean_p[by_p[1]]:
            merged = labels.copy()
            merged[labels == by_p[0]] = 0
            return _compact(merged)
        return labels
    core = np.flatnonzero((part_area > part_area[0]) & (mean_p < mean_p[0]))
    if not len(core):
        return labels
    new_body = int(core[np.argmin(mean_p[core])])
    swapped = labels.copy()
    swapped[labels == new_body] = 0
    swapped[labels == 0] = new_body
    return swapped


def n_parts(labels):
    """How many parts (labels above 0) are in use."""
    return int(np.count_nonzero(np.bincount(labels)[1:]))


def drop_cavities(labels, area, centroid, normal):
    """Return to the body every part whose surface faces inwards. The inside of a cup or
    bowl is geodesically far from the rest, so it 'protrudes' in mu, but it is a hollow,
    not a salient part. Score: area-weighted mean of n . (x - x_part) over the part's RMS
    radius: +1 for a sphere, about 0 to +0.8 for limbs (thin curled tentacles near 0),
    about -0.9 for the inside of a cup."""
    k = int(labels.max())
    w = np.maximum(np.bincount(labels, weights=area, minlength=k + 1), 1e-300)
    mean = np.stack([np.bincount(labels, weights=area * centroid[:, i], minlength=k + 1)
                     for i in range(3)], 1) / w[:, None]
    rel = centroid - mean[labels]
    facing = np.bincount(labels, weights=area * np.einsum("ij,ij->i", normal, rel),
                         minlength=k + 1) / w
    spread = np.sqrt(np.bincount(labels, weights=area * (rel ** 2).sum(1), minlength=k + 1) / w)
    hollow = np.flatnonzero(facing < CAVITY_SCORE * spread)
    hollow = hollow[hollow > 0]
    labels = labels.copy()
    labels[np.isin(labels, hollow)] = 0
    return labels


def drop_unattached_parts(labels, graph, vertices, area, max_ratio):
    """Return to the body every part whose border is long for its area (border^2 / area
    above max_ratio). A limb joins the body through a neck (a cylinder of length l and
    radius r scores 2*pi*r/l, a head under 1), while the rim of a cup, a table top's
    corner or a wide shallow bump scores far higher (a flat disc 4*pi)."""
    length = graph.edge_length(vertices)
    la, lb = labels[graph.face_a], labels[graph.face_b]
    k = int(labels.max())
    differs = la != lb
    border = np.bincount(la[differs], weights=length[differs], minlength=k + 1)
    border += np.bincount(lb[differs], weights=length[differs], minlength=k + 1)
    part_area = np.bincount(labels, weights=area, minlength=k + 1)
    ratio = border ** 2 / np.maximum(part_area, 1e-300)
    wide = np.flatnonzero(ratio > max_ratio)
    wide = wide[wide > 0]
    labels = labels.copy()
    labels[np.isin(labels, wide)] = 0
    return labels


def _subgraph(graph, idx, m, tick=None):
    """The dual graph of the faces idx (sorted), renumbered 0..len(idx)-1; `tick()` between
    the passes (the gathers in slices, the matrix by symmetric_matrix: the renumbering keeps
    the edges' order, so the arrays csr_matrix builds from them, without its sort)."""
    if len(idx) == m:
        return graph
    tick = tick or no_tick
    new = np.full(m, -1, np.int64)
    new[idx] = np.arange(len(idx))
    tick()
    new_a = by_slices(tick, len(graph.face_a), lambda rows: new[graph.face_a[rows]])
    new_b = by_slices(tick, len(graph.face_b), lambda rows: new[graph.face_b[rows]])
    keep = flatnonzero(tick, by_slices(tick, len(new_a),
                                       lambda rows: (new_a[rows] >= 0) & (new_b[rows] >= 0)))

    def pick(values):  # values[keep], in slices
        return by_slices(tick, len(keep), lambda rows: values[keep[rows]])

    fa, fb, w = pick(new_a), pick(new_b), pick(graph.weight)
    del new_a, new_b
    lo = by_slices(tick, len(fa), lambda rows: np.minimum(fa[rows], fb[rows]))
    hi = by_slices(tick, len(fa), lambda rows: np.maximum(fa[rows], fb[rows]))
    matrix = symmetric_matrix(lo, hi, w, len(idx), tick)
    return DualGraph(fa, fb, pick(graph.vertex_a), pick(graph.vertex_b), w, matrix,
                     graph.n_nonmanifold_edges, graph.n_boundary_edges, pick(graph.consistent))


def _compact(labels):
    """Renumber labels to 0..K without gaps (a part can vanish in the Boolean step)."""
    present = np.unique(labels[labels > 0])
    lookup = np.zeros(int(labels.max()) + 1, np.int64)
    lookup[present] = np.arange(1, len(present) + 1)
    return lookup[labels]


def _number_by_area(labels, area, centroid, tick=no_tick):
    """Parts numbered 1..K by decreasing area; mirror-image parts of a symmetric mesh tie,
    so ties go by face count, then by where the part lies (x, y, z of its centre), which
    does not depend on the order of the input's faces or vertices. tick() between the
    passes over the faces."""
    labels = _compact(labels)
    k = int(labels.max())
    if k == 0:
        return labels
    tick()
    # Rounded, so that sums in a different order (a few ulps apart) still tie.
    part_area = np.bincount(labels, weights=area, minlength=k + 1)[1:]
    part_area = np.round(part_area / max(part_area.max(), 1e-300), 9)
    part_count = np.bincount(labels, minlength=k + 1)[1:]
    tick()
    # Axis by axis (a column's min, extent and sums are the whole array's, exactly),
    # with a sign of life between them.
    centre = np.empty((k, 3))
    for i in range(3):
        x = centroid[:, i]
        lo = x.min()
        span = x.max() - lo
        tick()
        centre[:, i] = np.bincount(labels, weights=(x - lo) / (span if span > 0 else 1.0),
                                   minlength=k + 1)[1:]
        tick()
    centre /= part_count[:, None]
    centre = np.round(centre, 6)
    order = np.lexsort((np.arange(k), centre[:, 2], centre[:, 1], centre[:, 0],
                        -part_count, -part_area))
    lookup = np.zeros(k + 1, np.int64)
    lookup[order + 1] = np.arange(1, k + 1)
    return lookup[labels]


def part_table(labels, area, p):
    """Per-part statistics, index = label; label 0 is the body."""
    k = int(labels.max()) if len(labels) else 0
    total = area.sum() or 1.0
    count = np.bincount(labels, minlength=k + 1)
    part_area = np.bincount(labels, weights=area, minlength=k + 1)
    p_sum = np.bincount(labels, weights=p, minlength=k + 1)
    return [
        dict(label=i, name="Body" if i == 0 else f"Part {i}", n_faces=int(count[i]),
             area=float(part_area[i]), area_fraction=float(part_area[i] / total),
             mean_protrusion=float(p_sum[i] / count[i]) if count[i] else 0.0)
        for i in range(k + 1)
    ]


def _input_centroids(vertices, faces, face_sizes, mask):
    """Vertex-mean centres of the selected input faces (used for degenerate faces)."""
    v = np.asarray(vertices, np.float64)
    cv, start = flatten_faces(faces, face_sizes)
    sizes = np.diff(start)
    face_of = np.repeat(np.arange(len(sizes)), sizes)
    sums = np.stack([np.bincount(face_of, v[cv, k], minlength=len(sizes)) for k in range(3)], 1)
    return (sums / np.maximum(sizes, 1)[:, None])[mask]
