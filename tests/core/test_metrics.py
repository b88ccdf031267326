"""PSB segmentation metrics against hand-worked cases, brute force and the published baseline."""

import csv
import math
import re

import numpy as np
import pytest

from bench.metrics import (
    METRIC_NAMES,
    SegmentationEvaluator,
    consistency_errors,
    cut_discrepancy,
    evaluate_segmentation,
    hamming_distance,
    rand_index_error,
)

# ---------------------------------------------------------------------------------------
# Small meshes


def square_two_triangles():
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    return v, np.array([[0, 1, 2], [0, 2, 3]])


def strip(n_cells):
    """Unit squares [i, i+1] x [0, 1] in a row, two triangles each; faces 2i, 2i+1 in cell i."""
    v = np.array([[x, y, 0.0] for x in range(n_cells + 1) for y in (0, 1)])
    faces = []
    for i in range(n_cells):
        a, b, c, d = 2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1  # (i,0) (i+1,0) (i+1,1) (i,1)
        faces += [[a, b, c], [a, c, d]]
    return v, np.array(faces)


def subdivided_cube():
    """Unit cube, each side a 2x2 grid of squares split by diagonals through the side's centre.

    26 vertices, 48 congruent triangles. Every triangle centroid is at distance sqrt(14)/6
    from the cube centre (offset (1/6, 1/3) in the side plane plus 1/2 out of it:
    1/36 + 1/9 + 1/4 = 14/36), so the average radius is sqrt(14)/6 exactly.
    """
    points, faces = {}, []

    def vid(p):
        return points.setdefault(tuple(p), len(points))

    for axis in range(3):
        for side in (0.0, 1.0):
            u_axis, w_axis = [a for a in range(3) if a != axis]
            for cu in (0.0, 0.5):
                for cw in (0.0, 0.5):
                    corners = []
                    for du, dw in ((0, 0), (0.5, 0), (0.5, 0.5), (0, 0.5)):
                        p = [0.0] * 3
                        p[axis], p[u_axis], p[w_axis] = side, cu + du, cw + dw
                        corners.append(vid(p))
                    # The diagonal through the side's centre (0.5, 0.5) and a cube corner.
                    centre_corner = [(cu + du, cw + dw) for du, dw in ((0, 0), (0.5, 0), (0.5, 0.5), (0, 0.5))]
                    k = centre_corner.index((0.5, 0.5))
                    q = corners[k:] + corners[:k]
                    faces += [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
    v = np.array(sorted(points, key=points.get))
    return v, np.array(faces)


def brute_force(labels, truth, area):
    """Every metric but CD from its definition, with O(m^2) loops, for cross-checking."""
    labels, truth = np.asarray(labels), np.asarray(truth)
    m = labels.size
    disagree = sum((labels[i] == labels[j]) != (truth[i] == truth[j]) for i in range(m) for j in range(i + 1, m))
    ri = disagree / (m * (m - 1) / 2) if m > 1 else 0.0
    e12, e21 = np.zeros(m), np.zeros(m)
    for i in range(m):
        r1 = set(np.flatnonzero(labels == labels[i]))
        r2 = set(np.flatnonzero(truth == truth[i]))
        e12[i] = len(r1 - r2) / len(r1)
        e21[i] = len(r2 - r1) / len(r2)
    gce = min(e12.sum(), e21.sum()) / m
    lce = np.minimum(e12, e21).sum() / m
    total = area.sum()

    def directional(a, b):  # area of each b-segment outside its best-overlapping a-segment
        missed = 0.0
        for s in np.unique(b):
            overlaps = [area[(b == s) & (a == t)].sum() for t in np.unique(a)]
            missed += area[b == s].sum() - max(overlaps)
        return missed / total

    rm, rf = directional(labels, truth), directional(truth, labels)
    return {"RI": ri, "GCE": gce, "LCE": lce, "Rm": rm, "Rf": rf, "HD": (rm + rf) / 2}


# ---------------------------------------------------------------------------------------
# Hand-worked cases


def test_four_faces_hand_computed():
    labels, truth = [0, 0, 1, 1], [0, 1, 1, 1]
    # Rand index: 6 face pairs. Together in labels: (0,1), (2,3); in truth: (1,2), (1,3),
    # (2,3). Disagreeing pairs: (0,1), (1,2), (1,3) -> 3/6.
    # Contingency formula: C(2,2)+C(2,2) + C(1,2)+C(3,2) - 2*(C(1,2)+C(1,2)+C(2,2)) = 2+3-2 = 3.
    assert rand_index_error(labels, truth) == pytest.approx(0.5)
    # GCE/LCE, E(S1,S2,f) = |R1(f) \ R2(f)| / |R1(f)|:
    #   face 0: R1={0,1}, R2={0}       E12 = 1/2, E21 = 0
    #   face 1: R1={0,1}, R2={1,2,3}   E12 = 1/2, E21 = 2/3
    #   face 2: R1={2,3}, R2={1,2,3}   E12 = 0,   E21 = 1/3
    #   face 3: same as face 2         E12 = 0,   E21 = 1/3
    # GCE = min(1, 4/3) / 4 = 0.25; LCE = (0 + 1/2 + 0 + 0) / 4 = 0.125.
    assert consistency_errors(labels, truth) == pytest.approx((0.25, 0.125))
    # Hamming, equal areas (total 4): overlaps (label, truth): (0,0)=1, (0,1)=1, (1,1)=2.
    # Rm = (4 - [max over truth 0: 1] - [truth 1: 2]) / 4 = 0.25; Rf = (4 - 1 - 2) / 4 = 0.25.
    assert hamming_distance(labels, truth, np.ones(4)) == pytest.approx({"HD": 0.25, "Rm": 0.25, "Rf": 0.25})
    # Areas 1, 2, 3, 4 (total 10): overlaps (0,0)=1, (0,1)=2, (1,1)=7.
    # Rm = (10 - 1 - 7) / 10 = 0.2; Rf = (10 - 2 - 7) / 10 = 0.1; HD = 0.15.
    assert hamming_distance(labels, truth, [1, 2, 3, 4]) == pytest.approx({"HD": 0.15, "Rm": 0.2, "Rf": 0.1})


def test_two_triangle_square():
    v, f = square_two_triangles()
    labels, truth = [0, 1], [5, 5]
    result = evaluate_segmentation(v, f, labels, truth)
    # One pair, split by labels but not by truth: RI = 1.
    assert result["RI"] == pytest.approx(1.0)
    # labels refine truth, so both consistency errors vanish.
    assert result["GCE"] == 0 and result["LCE"] == 0
    # Areas 1/2 each. Truth's one segment best overlaps a label segment of area 1/2:
    # Rm = (1 - 1/2) / 1 = 0.5; each label segment lies inside truth's segment: Rf = 0.
    assert result["Rm"] == pytest.approx(0.5) and result["Rf"] == 0 and result["HD"] == pytest.approx(0.25)
    # truth has no cut, so the cut discrepancy is undefined (as in the benchmark).
    assert math.isnan(result["CD"])


def test_cube_split_in_halves_cut_discrepancy():
    v, f = subdivided_cube()
    assert v.shape == (26, 3) and f.shape == (48, 3)
    centroid = v[f].mean(1)
    lower = (centroid[:, 2] < 0.5).astype(int)  # cut: the 8-vertex ring z = 1/2
    left = (centroid[:, 0] < 0.5).astype(int)  # cut: the ring x = 1/2
    evaluator = SegmentationEvaluator(v, f)
    assert evaluator.average_radius == pytest.approx(math.sqrt(14) / 6)
    assert len(evaluator.cut_vertices(lower)) == 8
    # Ring z=1/2 to ring x=1/2 along edges: the 2 shared vertices (1/2, 0|1, 1/2) are at 0;
    # the 4 cube-edge midpoints (0|1, 0|1, 1/2) are one 1/2-edge away; the 2 side centres
    # (0|1, 1/2, 1/2) need two 1/2-edges (diagonals are longer). Mean = (0*2 + 0.5*4 + 1*2)/8
    # = 0.5 both ways by symmetry; CD = 0.5 / (sqrt(14)/6) = 3 / sqrt(14).
    assert cut_discrepancy(v, f, lower, left) == pytest.approx(3 / math.sqrt(14))
    assert cut_discrepancy(v, f, lower, lower) == 0


def test_cut_discrepancy_pools_both_directions():
    v, f = strip(4)  # x from 0 to 4
    cell = np.arange(len(f)) // 2
    one_cut = (cell >= 1).astype(int)  # cut vertices (1,0), (1,1)
    two_cuts = (cell >= 1).astype(int) + (cell >= 3)  # cuts at x = 1 and x = 3
    evaluator = SegmentationEvaluator(v, f)
    # one_cut -> two_cuts: both x=1 vertices at 0. two_cuts -> one_cut: x=1 at 0, x=3 at 2.
    # The benchmark pools: (0 + 0 + 0 + 0 + 2 + 2) / 6 = 2/3 (not the mean of 0 and 1).
    # Average radius of the strip: area-weighted centroid (2, 1/2, 0); computed independently:
    centroid = v[f].mean(1)
    radius = np.linalg.norm(centroid - [2, 0.5, 0], axis=1).mean()
    assert evaluator.average_radius == pytest.approx(radius)
    assert evaluator.cut_discrepancy(one_cut, two_cuts) == pytest.approx((2 / 3) / radius)
    assert evaluator.cut_discrepancy(two_cuts, one_cut) == pytest.approx((2 / 3) / radius)


def test_identical_segmentations_score_zero_and_names_do_not_matter():
    v, f = subdivided_cube()
    rng = np.random.default_rng(0)
    labels = rng.integers(0, 4, len(f))
    renamed = np.array([7, 3, 9, 1])[labels]
    result = evaluate_segmentation(v, f, labels, renamed)
    assert set(result) == set(METRIC_NAMES)
    assert all(result[name] == pytest.approx(0, abs=1e-12) for name in METRIC_NAMES)


def test_one_segment_has_zero_consistency_error():
    rng = np.random.default_rng(1)
    truth = rng.integers(0, 5, 300)
    assert consistency_errors(np.zeros(300), truth) == (0.0, 0.0)
    assert consistency_errors(np.arange(300), truth) == (0.0, 0.0)  # every face its own segment


def test_metrics_equal_brute_force_on_random_segmentations():
    rng = np.random.default_rng(2)
    for _ in range(40):
        m = int(rng.integers(1, 40))
        labels = rng.integers(0, rng.integers(1, 6), m)
        truth = rng.integers(0, rng.integers(1, 6), m) * 3 - 4  # negative and sparse labels
        area = rng.random(m) + 0.01
        expected = brute_force(labels, truth, area)
        assert rand_index_error(labels, truth) == pytest.approx(expected["RI"])
        assert rand_index_error(truth, labels) == pytest.approx(expected["RI"])  # symmetric
        assert consistency_errors(labels, truth) == pytest.approx((expected["GCE"], expected["LCE"]))
        hd = hamming_distance(labels, truth, area)
        assert hd == pytest.approx({k: expected[k] for k in ("HD", "Rm", "Rf")})


def test_mean_over_ground_truths_skips_undefined_cut_discrepancy():
    v, f = strip(4)
    cell = np.arange(len(f)) // 2
    labels = (cell >= 2).astype(int)
    truths = [np.zeros(len(f), int), (cell >= 2).astype(int), (cell >= 1).astype(int)]
    evaluator = SegmentationEvaluator(v, f)
    single = [evaluator.evaluate(labels, t) for t in truths]
    mean = evaluate_segmentation(v, f, labels, truths)
    assert evaluate_segmentation(v, f, labels, np.array(truths)) == pytest.approx(mean, nan_ok=True)
    assert math.isnan(single[0]["CD"])
    assert mean["CD"] == pytest.approx((single[1]["CD"] + single[2]["CD"]) / 2)
    assert mean["RI"] == pytest.approx(np.mean([s["RI"] for s in single]))


def test_polygon_faces_are_accepted():
    v = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [0, 1, 0]], float)
    quads = [[0, 1, 4, 5], [1, 2, 3, 4]]
    evaluator = SegmentationEvaluator(v, quads)
    np.testing.assert_allclose(evaluator.face_area, [1, 1])
    np.testing.assert_array_equal(evaluator.cut_vertices([0, 1]), [1, 4])


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="different numbers"):
        rand_index_error([0, 1], [0, 1, 2])
    v, f = square_two_triangles()
    with pytest.raises(ValueError, match="labels for 2 faces"):
        evaluate_segmentation(v, f, [0, 1, 1], [0, 1])


# ---------------------------------------------------------------------------------------
# The published one-segment baseline on the 76 PSB development models


def _peer_one_segment_scores(path):
    """{category: (RI, HD)} from the 'one segment' columns of peer-scores.md."""
    scores = {}
    for line in path.read_text().splitlines():
        cells = [c.strip().strip("*") for c in line.strip().strip("|").split("|")]
        if len(cells) == 7 and re.match(r"^[\d.]+$", cells[5]):
            scores[cells[0]] = (float(cells[5]), float(cells[6]))
    return scores


@pytest.mark.shared_data
@pytest.mark.slow
def test_one_segment_baseline_matches_peer_scores(shared_data):
    from pcaseg_addon.psb_io import read_off, read_seg

    psb = shared_data / "psb"
    expected = _peer_one_segment_scores(psb / "peer-scores.md")
    with open(psb / "MANIFEST.tsv", newline="") as fh:
        models = list(csv.DictReader(fh, delimiter="\t"))
    per_category = {}
    for row in models:
        v, f = read_off(psb / "off" / f"{row['model_id']}.off")
        area = 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)
        one = np.zeros(len(f), int)
        scores = []
        for seg in sorted((psb / "seg" / row["model_id"]).glob("*.seg.gz")):
            truth = read_seg(seg)
            scores.append((rand_index_error(one, truth), hamming_distance(one, truth, area)["HD"]))
        per_category.setdefault(row["category"], []).append(np.mean(scores, 0))
    for category, values in per_category.items():
        ri, hd = np.mean(values, 0)
        assert (round(ri, 3), round(hd, 3)) == expected[category], category
    overall = np.mean([x for values in per_category.values() for x in values], 0)
    # The table says 0.654 / 0.255; the exact mean RI is 0.65454..., a rounding hair away.
    assert overall == pytest.approx(expected["all 76"], abs=6e-4)


# ---------------------------------------------------------------------------------------
# The benchmark command, on a made-up benchmark folder (no shared data needed)


def _fake_benchmark(tmp_path):
    """Two cube 'models' in categories Human (a limb category) and Cup, two truths each."""
    from pcaseg_addon.psb_io import write_seg

    v, f = subdivided_cube()
    centroid = v[f].mean(1)
    halves = (centroid[:, 2] < 0.5).astype(int)
    sides = (centroid[:, 0] < 0.5).astype(int)
    rows = ["model_id\tcategory\tfaces\tn_gt_segmentations"]
    for model_id, category in ((1, "Human"), (21, "Cup")):
        (tmp_path / "off").mkdir(exist_ok=True)
        lines = ["OFF", f"{len(v)} {len(f)} 0"] + [" ".join(map(str, p)) for p in v]
        lines += ["3 " + " ".join(map(str, t)) for t in f]
        (tmp_path / "off" / f"{model_id}.off").write_text("\n".join(lines) + "\n")
        (tmp_path / "seg" / str(model_id)).mkdir(parents=True)
        write_seg(tmp_path / "seg" / str(model_id) / f"{model_id}_0.seg", halves)
        write_seg(tmp_path / "seg" / str(model_id) / f"{model_id}_1.seg", sides)
        rows.append(f"{model_id}\t{category}\t{len(f)}\t2")
    (tmp_path / "MANIFEST.tsv").write_text("\n".join(rows) + "\n")
    return halves, sides


def test_evaluate_model_with_a_stand_in_segmenter(tmp_path):
    from bench.evaluate import ONE_SEGMENT, evaluate_model, segment

    halves, sides = _fake_benchmark(tmp_path)

    def stand_in(vertices, faces, preset):
        if preset == "broken":
            raise RuntimeError("no luck")
        return (halves, 1) if preset == "halves" else segment(vertices, faces, preset)

    result = evaluate_model(tmp_path, 1, ["halves", ONE_SEGMENT, "broken"], segmenter=stand_in)
    assert result["n_faces"] == 48 and result["n_truths"] == 2
    halves_scores = result["presets"]["halves"]
    # Against the truth equal to itself everything is 0, so the mean is half the other score.
    against_sides = evaluate_segmentation(*subdivided_cube(), halves, sides)
    for name in METRIC_NAMES:
        assert halves_scores[name] == pytest.approx(against_sides[name] / 2)
    assert halves_scores["n_parts"] == 1 and halves_scores["error"] == ""
    one = result["presets"][ONE_SEGMENT]
    assert one["RI"] == pytest.approx(result["one_segment_RI"])
    assert one["GCE"] == 0 and math.isnan(one["CD"])
    assert result["presets"]["broken"]["error"] == "RuntimeError: no luck"
    assert math.isnan(result["presets"]["broken"]["RI"])


def test_benchmark_command_end_to_end(tmp_path, capsys):
    from bench.evaluate import main, parse_model_ids

    assert parse_model_ids("1,2, 21-24,") == [1, 2, 21, 22, 23, 24]
    _fake_benchmark(tmp_path)
    out_csv = tmp_path / "scores.csv"
    assert main(["--psb", str(tmp_path), "--presets", "one-segment", "--jobs", "2", "--csv", str(out_csv)]) == 0
    printed = capsys.readouterr().out
    table = [line for line in printed.splitlines() if line.startswith("|")]
    assert table[0].split("|")[1:-1] == [
        " category ", " models ", " one-segment RI ", " HD ", " GCE ", " LCE ", " CD ",
        " parts </=/> human ", " jagged med ", " jagged p95 ", " one-segment RI "]
    names = [line.split("|")[1].strip() for line in table[2:]]
    assert names == ["Human", "Cup", "**all 2**", "**limbs 1**"]
    # Both truths of a cube split it into equal halves: one segment disagrees on the pairs
    # across the cut, 24*24 of C(48,2) = 1128 -> 0.5106; HD = (0 + 1/2) / 2 = 0.25.
    human = table[2].split("|")[3:-1]
    # one segment against the humans' two: below the median; no border, so no jaggedness
    assert [c.strip() for c in human] == ["0.511", "0.250", "0.000", "0.000", "n/a", "1/0/0", "n/a", "n/a",
                                          "0.511"]
    with open(out_csv, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["model_id"] for r in rows] == ["1", "21"] and float(rows[0]["RI"]) == pytest.approx(576 / 1128)


def test_benchmark_command_rejects_unknown_presets_and_models(tmp_path):
    from bench.evaluate import main

    _fake_benchmark(tmp_path)
    with pytest.raises(SystemExit):
        main(["--psb", str(tmp_path), "--presets", "nonsense"])
    with pytest.raises(SystemExit):
        main(["--psb", str(tmp_path), "--presets", "one-segment", "--models", "7"])


def _cylinder(n_around=48, n_along=30):
    """An open tube of triangles (radius 1, height 3) and each face's ring index."""
    angle = np.arange(n_around) * 2 * np.pi / n_around
    z = np.linspace(0.0, 3.0, n_along + 1)
    vertices = np.array([[np.cos(a), np.sin(a), h] for h in z for a in angle])
    faces, ring = [], []
    for k in range(n_along):
        for i in range(n_around):
            a, b = k * n_around + i, k * n_around + (i + 1) % n_around
            faces += [[a, b, b + n_around], [a, b + n_around, a + n_around]]
            ring += [k, k]
    return vertices, np.array(faces), np.array(ring)


def test_jaggedness_of_a_straight_and_of_a_saw_tooth_border():
    from bench.metrics import SegmentationEvaluator

    vertices, faces, ring = _cylinder()
    evaluator = SegmentationEvaluator(vertices, faces)
    straight = (ring >= 15).astype(np.int64)
    assert np.allclose(evaluator.border_jaggedness(straight), 1.0, atol=0.005)
    # every other triangle of the border ring sticks out: a saw-tooth loop
    teeth = straight.copy()
    teeth[(ring == 14) & (np.arange(len(faces)) % 4 == 1)] = 1
    assert evaluator.border_jaggedness(teeth)[0] > 1.15
    assert len(evaluator.border_jaggedness(np.zeros(len(faces), np.int64))) == 0


@pytest.mark.parametrize("n_around", [6, 8, 40])
def test_a_round_loop_scores_one_however_few_its_edges(n_around):
    from bench.metrics import SegmentationEvaluator

    vertices, faces, ring = _cylinder(n_around=n_around)
    evaluator = SegmentationEvaluator(vertices, faces)
    assert np.allclose(evaluator.border_jaggedness((ring >= 15).astype(np.int64)), 1.0, atol=0.005)


def test_mirror_consistency_counts_swapped_pairs_as_consistent():
    from bench.metrics import mirror_consistency

    labels = np.array([0, 1, 2, 0, 3])
    mirror = np.array([3, 2, 1, 0, 4])  # faces 1 and 2 are each other's images, 4 its own
    area = np.ones(5)
    assert mirror_consistency(labels, area, mirror) == 1.0
    assert mirror_consistency(np.array([0, 1, 0, 0, 3]), area, mirror) == 0.6
