"""The part tree reports progress (and can be cancelled) between its long steps, and the
slices, threads and workers it uses for that change no bit of its result. Sizes are
made small (slices of a thousand rows, workers for any graph) so that a small mesh takes
the paths a million faces do. No timing here (bench.benchmark)."""

import numpy as np
import pytest

from pcaseg_addon.core import Cancelled, cores, decompose
from pcaseg_addon.core.cores import can_fork


@pytest.fixture(scope="module")
def hands():
    # Creature 21: three arms with hands of three fingers (group_hands and its arm cut,
    # the refinement, the fingers hung below the arms).
    from bench.articulated import articulated_creature

    c = articulated_creature(21)
    return c, decompose(c.vertices, c.faces, depth=3, cores=1)


def _same_tree(a, b):
    assert np.array_equal(a.labels, b.labels) and np.array_equal(a.leaves, b.leaves)
    assert np.array_equal(a.parent, b.parent) and np.array_equal(a.level, b.level)
    assert len(a.joints) == len(b.joints)
    for x, y in zip(a.joints, b.joints):
        assert (x.node, x.parent, x.kind, x.radius) == (y.node, y.parent, y.kind, y.radius)
        assert np.array_equal(x.centre, y.centre) and np.array_equal(x.normal, y.normal)


@pytest.mark.parametrize("n_cores", [1, 2])
def test_tree_reports_in_slices_with_the_same_result(hands, monkeypatch, n_cores):
    c, plain = hands
    monkeypatch.setattr(cores, "SLICE_ROWS", 1000)
    if can_fork():
        monkeypatch.setattr(cores, "MIN_NODES", 100)  # the tree's Dijkstras in workers
    stages = []
    r = decompose(c.vertices, c.faces, depth=3, cores=n_cores,
                  progress=lambda fraction, stage: stages.append(stage))
    _same_tree(r, plain)
    assert stages.count("tree") > 50


def test_cancel_inside_the_tree(hands, monkeypatch):
    c, _ = hands
    monkeypatch.setattr(cores, "SLICE_ROWS", 1000)
    seen = []

    def progress(fraction, stage):
        if stage == "tree":
            seen.append(stage)
        return len(seen) < 20

    with pytest.raises(Cancelled, match="tree"):
        decompose(c.vertices, c.faces, depth=3, cores=1, progress=progress)
    assert len(seen) == 20
