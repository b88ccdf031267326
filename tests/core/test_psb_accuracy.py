"""Accuracy guard: the default preset's scores on the 76 Princeton benchmark models may not
slide back. The thresholds are the measured scores plus a small margin (see README)."""

import pytest

from bench.evaluate import load_manifest, run, summarise

# Measured with `python -m bench.evaluate` (Rand index error, lower is better): 0.184 all,
# 0.118 limbs at f9f3991; 0.1894 and 0.1196 with the body test and the symmetry step
# (issue 11), which fix bodies given away and sides cut unlike on the hard creatures.
MAX_RI_ALL = 0.190
MAX_RI_LIMBS = 0.120
# Border jaggedness (length over smoothed length, every border of every model), measured
# median 1.050 and 95th percentile 1.364; issue 11 asks for 1.05 and 1.15.
MAX_JAGGED_MEDIAN = 1.052
MAX_JAGGED_P95 = 1.37


@pytest.mark.shared_data
def test_default_preset_on_the_benchmark(shared_data):
    psb = shared_data / "psb"
    models = load_manifest(psb)
    results = run(psb, models, ["default"], jobs=2, log=None)
    rows = {name.split()[0]: (scores["default"], baseline)
            for name, _, scores, baseline in summarise(results, models, ["default"])}
    assert all(scores["failed"] == 0 for scores, _ in rows.values())
    assert rows["all"][0]["RI"] <= MAX_RI_ALL, rows["all"]
    assert rows["limbs"][0]["RI"] <= MAX_RI_LIMBS, rows["limbs"]
    assert rows["all"][0]["jag_median"] <= MAX_JAGGED_MEDIAN, rows["all"]
    assert rows["all"][0]["jag_p95"] <= MAX_JAGGED_P95, rows["all"]
    worse = {name: (round(s["RI"], 3), round(b, 3)) for name, (s, b) in rows.items() if s["RI"] >= b}
    assert not worse, f"categories worse than one segment: {worse}"
