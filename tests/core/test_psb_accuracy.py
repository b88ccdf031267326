"""Accuracy guard: the default preset's scores on the 76 Princeton benchmark models may not
slide back. The thresholds are the measured scores plus a small margin (see README)."""

import pytest

from bench.evaluate import columns, leaves_column, load_manifest, run, summarise

# Measured with `python -m bench.evaluate` (Rand index error, lower is better): 0.184 all,
# 0.118 limbs at f9f3991; 0.1894 and 0.1196 with the body test and the symmetry step
# (issue 11), which fix bodies given away and sides cut unlike on the hard creatures.
MAX_RI_ALL = 0.190
MAX_RI_LIMBS = 0.120
# Border jaggedness (length over smoothed length, every border of every model), measured
# median 1.050 and 95th percentile 1.364; issue 11 asks for 1.05 and 1.15.
MAX_JAGGED_MEDIAN = 1.052
MAX_JAGGED_P95 = 1.37
# The part tree's leaves at the default depth 2 (the same runs): 0.170 all, 0.112 limbs;
# Human 0.080, Fourleg 0.252, Armadillo 0.139, Teddy 0.093, each below level 1 (0.093,
# 0.260, 0.151, 0.105); no category more than 0.01 worse than level 1 (the most: Vase
# +0.009, Ant +0.003).
TREE_DEPTH = 2
MAX_LEAF_RI_ALL = 0.176
MAX_LEAF_RI_LIMBS = 0.116
LEAVES_BETTER = ("Human", "Fourleg", "Armadillo", "Teddy")
MAX_LEAVES_WORSE = 0.01


@pytest.mark.shared_data
def test_default_preset_on_the_benchmark(shared_data):
    psb = shared_data / "psb"
    models = load_manifest(psb)
    names = columns(["default"], TREE_DEPTH)  # level 1 and the leaves, from the same runs
    results = run(psb, models, names, jobs=2, log=None, depth=TREE_DEPTH)
    rows = {name.split()[0]: (scores["default"], baseline, scores[leaves_column("default", TREE_DEPTH)])
            for name, _, scores, baseline in summarise(results, models, names)}
    assert all(scores["failed"] == 0 for scores, _, _ in rows.values())
    assert rows["all"][0]["RI"] <= MAX_RI_ALL, rows["all"]
    assert rows["limbs"][0]["RI"] <= MAX_RI_LIMBS, rows["limbs"]
    assert rows["all"][0]["jag_median"] <= MAX_JAGGED_MEDIAN, rows["all"]
    assert rows["all"][0]["jag_p95"] <= MAX_JAGGED_P95, rows["all"]
    worse = {name: (round(s["RI"], 3), round(b, 3)) for name, (s, b, _) in rows.items() if s["RI"] >= b}
    assert not worse, f"categories worse than one segment: {worse}"
    # The part tree's leaves.
    assert rows["all"][2]["RI"] <= MAX_LEAF_RI_ALL, rows["all"][2]
    assert rows["limbs"][2]["RI"] <= MAX_LEAF_RI_LIMBS, rows["limbs"][2]
    not_better = {c: (round(rows[c][2]["RI"], 3), round(rows[c][0]["RI"], 3))
                  for c in LEAVES_BETTER if rows[c][2]["RI"] >= rows[c][0]["RI"]}
    assert not not_better, f"leaves not below level 1: {not_better}"
    much_worse = {c: (round(t["RI"], 3), round(s["RI"], 3)) for c, (s, _, t) in rows.items()
                  if t["RI"] > s["RI"] + MAX_LEAVES_WORSE}
    assert not much_worse, f"leaves worse than level 1 by more than {MAX_LEAVES_WORSE}: {much_worse}"
