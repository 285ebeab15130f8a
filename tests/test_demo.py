import csv
import json

import pytest

from vision_motion import cli, demo

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("style, degree, expected", [("walk", 0.0, "walk"), ("march", 0.0, "walk"), ("march", 0.5, "march"), ("run", 0.0, "run")])
def test_expected_label(style, degree, expected):
    assert demo.expected_label(style, degree) == expected


def test_quick_demo_end_to_end(tmp_path, capsys):
    out = tmp_path / "demo"
    assert cli.main(["demo", "--quick", "-o", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    with open(out / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["true_style"] for r in rows] == ["walk", "run", "limp", "march"]
    assert all(r["error"] == "" for r in rows)
    assert all(r["predicted"] == r["expected"] for r in rows)  # one clip per style, recognised through video
    doc = json.loads((out / "results.json").read_text())
    assert doc["n_correct"] == 4 and doc["accuracy"] == 1.0
    for name in ("tracks", "pattern", "weights", "confusion"):
        assert (out / f"{name}.png").read_bytes()[:8] == PNG
    assert (out / "morph_walk_run.mp4").stat().st_size > 0 and (out / "morph_walk_run.pattern.npz").is_file()
    assert "accuracy: 4/4 = 100%" in text
    for r in rows:
        assert r["clip"] in text


@pytest.mark.slow
def test_demo_renders_when_no_bundled_clips(tmp_path):
    res = demo.run_demo(tmp_path / "demo", clips_dir=tmp_path / "none", quick=True)
    assert res["n_clips"] == 4 and (tmp_path / "demo" / "clips").is_dir()
    assert sorted(p.name for p in (tmp_path / "demo" / "clips").glob("*.mp4")) == sorted(
        r["clip"] for r in res["rows"])
    assert res["n_correct"] == 4
