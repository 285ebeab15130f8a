import numpy as np
import pytest

import vision_motion as vm
from vision_motion import plots

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def pattern(rng):
    t = np.linspace(0, 2 * np.pi, vm.N_STEPS)[:, None, None]
    base = rng.normal(size=(1, vm.N_MARKERS, 2))
    return vm.Pattern(points=base + 0.1 * np.sin(t + rng.normal(size=(1, vm.N_MARKERS, 2))), label="walk")


def test_pattern_and_weights_write_png(tmp_path, pattern):
    p = plots.pattern_figure(pattern, tmp_path / "pattern.png")
    assert p.read_bytes()[:8] == PNG
    w = plots.weight_bars({"walk_0": 0.7, "run_0": 0.3}, tmp_path / "w.png", scores={"walk": 0.9, "run": 0.1})
    assert w.read_bytes()[:8] == PNG
    assert sorted(x.name for x in tmp_path.iterdir()) == ["pattern.png", "w.png"]


def test_tracks_on_frame(tmp_path, rng):
    n = 5
    pts = rng.uniform(10, 50, size=(n, vm.N_MARKERS, 2))
    traj = vm.Trajectories(points=pts, visible=np.ones((n, vm.N_MARKERS), bool), fps=25, filled=np.eye(n, vm.N_MARKERS, dtype=bool))
    p = plots.tracks_on_frame(np.zeros((60, 80, 3), np.uint8), traj, 3, tmp_path / "t.png")
    assert p.read_bytes()[:8] == PNG


def test_confusion_counts_in_title(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    seen = {}
    orig = plots._save

    def spy(fig, path):
        seen["title"] = fig.axes[0].get_title()
        seen["texts"] = sorted(t.get_text() for t in fig.axes[0].texts)
        return orig(fig, path)

    plots._save = spy
    try:
        plots.confusion_matrix(["walk", "walk", "run", "run"], ["walk", "run", "run", "unknown"], tmp_path / "c.png")
    finally:
        plots._save = orig
    assert seen["title"] == "confusion matrix (accuracy 50%)"
    # rows run, walk; columns run, walk, unknown
    assert seen["texts"] == sorted(["1", "0", "1", "1", "1", "0"])
    plt.close("all")
